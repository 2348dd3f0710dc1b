"""Assembly of a simulation from a scenario: the parts, and the equilibrium start.

Every part is built here from the resolved scenario (SPEC §2, §4), so the loops
(`run.simulation`, `run.compiled`) and the environments only ever see built parts.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from multilift_mj import frames
from multilift_mj.config import Scenario
from multilift_mj.constants import CONTAINER_SIZES_M, GRAVITY, HELI_MASS_KG
from multilift_mj.control.allocation import AllocatorSettings, CableForceAllocator
from multilift_mj.control.formation import helicopter_reference
from multilift_mj.control.helicopter import drag_ned, invert_thrust
from multilift_mj.control.payload import PayloadController
from multilift_mj.control.trajectory import DesiredState
from multilift_mj.estimation.belief import geometry_belief_differs
from multilift_mj.model import InitialState
from multilift_mj.physics.aero import ContainerAero
from multilift_mj.physics.wind import WindModel

E_DOWN = np.array([0.0, 0.0, 1.0])


def make_aero(sc: Scenario) -> ContainerAero | None:
    """The container's aerodynamic table (None when `aero.enabled` is off)."""
    if not sc.aero.enabled:
        return None
    if sc.aero.table:
        return ContainerAero.from_csv(sc.aero.table)
    # The shipped CONEX table; for another payload scaled by its face areas (an estimate).
    return ContainerAero.default() if sc.payload.kind == "conex" else _scaled_default(sc.payload.kind)


_SCALED: dict[str, ContainerAero] = {}


def _scaled_default(kind: str) -> ContainerAero:
    """The shipped table scaled to the payload kind's box, built once per process."""
    if kind not in _SCALED:
        _SCALED[kind] = ContainerAero.default().scaled_to(CONTAINER_SIZES_M[kind])
    return _SCALED[kind]


def make_wind(sc: Scenario, seed: int) -> WindModel:
    w = sc.wind
    model = WindModel(speed_mps=w.speed_mps, from_deg=w.from_deg, W20_mps=w.W20_mps, turbulence=w.turbulence, seed=seed, apply_to_helicopters=sc.helicopters.wind_on_drag)
    if not math.isnan(w.gust_start_s):
        model.set_gust(w.gust_speed_mps, w.from_deg if math.isnan(w.gust_from_deg) else w.gust_from_deg, w.gust_start_s)
    return model


def allocator_settings(sc: Scenario) -> AllocatorSettings:
    """The allocator's settings of a scenario."""
    return AllocatorSettings.from_scenario(sc)


def equilibrium(
    des: DesiredState,
    wind_ned: np.ndarray,
    aero: ContainerAero | None,
    mass_kg: float,
    payload_ctrl: PayloadController,
    allocator: CableForceAllocator,
    attachments: np.ndarray,
    cable_length_m: float,
    stiffness: float,
    cable_angle_rad: float | np.ndarray,
) -> InitialState:
    """Hover equilibrium at the trajectory start: payload at rest in the mean wind,
    cables stretched to carry weight and mean-wind drag, helicopters at their
    references, thrust and attitude balancing weight, cable and drag. Preloads the top
    layer's integrators with the mean aero load and settles the allocator.
    cable_angle_rad: the commanded cable angle(s), one or (N,) per cable."""
    n = attachments.shape[0]
    R = frames.euler_to_dcm(des.euler)
    f_aero_b, m_aero_b = np.zeros(3), np.zeros(3)
    if aero is not None:
        f_aero_b, m_aero_b = aero.force_moment_body(R.T @ (-wind_ned))
    # Cables must carry the weight and cancel the mean aero load.
    f_ned = -mass_kg * GRAVITY * E_DOWN - R @ f_aero_b
    wrench = np.concatenate([R.T @ f_ned, -m_aero_b])
    payload_ctrl.preload(R @ f_aero_b, m_aero_b)
    res = None
    for _ in range(5):  # let the separation linearisation settle
        res = allocator.allocate(wrench, cable_angle_rad)
    forces_b = res.forces_body
    z = np.zeros(3)
    ref = helicopter_reference(forces_b, attachments, cable_length_m, stiffness, des.pos, z, R, z, z, z)
    f_cable_ned = forces_b @ R.T
    heli_drag = drag_ned(np.broadcast_to(-wind_ned, (n, 3)))
    f_thrust = f_cable_ned - HELI_MASS_KG * GRAVITY * E_DOWN - heli_drag
    psi = np.full(n, des.euler[2])
    phi, theta, thrust = invert_thrust(f_thrust, psi)
    return InitialState(des.pos, des.euler, ref.pos, np.column_stack([phi, theta, psi]), thrust)


def initial_state(sim, settings: AllocatorSettings) -> InitialState:
    """The start of a run: the hover equilibrium at the trajectory's start, which settles the
    controllers' allocator and preloads their integrators on their belief; where the
    believed cable geometry differs from the plant's (`[model_error]`), the plant's own
    equilibrium (`plant_equilibrium`) is where the helicopters start."""
    des = sim.trajectory.sample(0.0)
    init = equilibrium(des, sim.wind.mean_ned, sim.aero, sim.mass, sim.payload_ctrl, sim.allocator, sim.g, sim.cable_length_m,
                       sim.k, sim.alpha)  # fmt: skip
    return plant_equilibrium(sim, des, settings) if geometry_belief_differs(sim.sc) else init


def plant_equilibrium(sim, des: DesiredState, settings: AllocatorSettings) -> InitialState:
    """The hover equilibrium of the plant's own geometry (attachments from the true CG, the
    true cable length and stiffness; `[model_error]`): where the team would hang the load
    before its controllers act on their belief. Solved on copies of the controllers, so
    theirs keep the state `equilibrium` gave them (on the belief)."""
    sc = sim.sc
    alloc = type(sim.allocator)(sim.layout.attachments, settings)
    ctrl = copy.deepcopy(sim.payload_ctrl)
    return equilibrium(des, sim.wind.mean_ned, sim.aero, sim.mass, ctrl, alloc, sim.layout.attachments, sc.cable.length_m,
                       sim.plant_k, sim.alpha)  # fmt: skip


def command_noise_std(sc: Scenario) -> np.ndarray:
    """(σ_ψ, σ_θ, σ_φ, σ_T) of the command noise, rad and N (SPEC §2.3)."""
    return np.array([math.radians(sc.noise.angle_std_deg)] * 3 + [sc.noise.thrust_std_N])
