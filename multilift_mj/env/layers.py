"""The layers an agent can take over: names, action bounds, observation shapes, and the
stand-ins that put an action in the place of a layer behind that layer's interface
(see `multilift_mj.env` for the tables)."""

from __future__ import annotations

import math

import numpy as np

from multilift_mj.config import Scenario
from multilift_mj.constants import GRAVITY, HELI_MASS_KG
from multilift_mj.control.allocation import AllocationResult
from multilift_mj.control.helicopter import HelicopterCommands
from multilift_mj.control.payload import PayloadCommand, PayloadController, PayloadState
from multilift_mj.control.trajectory import DesiredState
from multilift_mj.geometry import cross_rows, geometry_matrix

WRENCH, CABLE_FORCES, HELICOPTER_COMMANDS = "wrench", "cable_forces", "helicopter_commands"
LAYERS = (WRENCH, CABLE_FORCES, HELICOPTER_COMMANDS)
E_DOWN = np.array([0.0, 0.0, 1.0])
#: Cable-force actions whose wrench G·F misses the top layer's by more than this
#: fraction of T_max (N, N·m) count as saturated: the top layer's integrators hold, as
#: they do when the project's allocator reports a fallback.
WRENCH_MATCH_TOL = 1e-6
#: Helicopter command tilt bound: this multiple of control.heli_max_tilt_deg, at most 85°.
COMMAND_TILT_FACTOR = 2.0
COMMAND_TILT_CAP_DEG = 85.0
#: Thrust bound: this multiple of m_h g + T_max (*estimate*, see the module docstring).
COMMAND_THRUST_FACTOR = 2.0


# --- stand-ins: the action in the place of a layer, behind that layer's interface ------


class _TopLayerFromAction:
    """Stands in for the PayloadController inside ``Simulation.control``.

    Returns ``wrench_body`` (what the middle layer is asked for) and, for the formation
    in ``formation_reference = "measured"`` mode, the accelerations that ``applied``
    (the wrench the action really puts on the payload) implies through m and J.
    ``hold_integrators`` (set by Simulation.control from the allocation) reaches the
    real top layer, which keeps computing the reference.
    """

    def __init__(self, reference: PayloadController) -> None:
        self.reference = reference
        self.wrench_body = np.zeros(6)
        self.applied = np.zeros(6)

    @property
    def hold_integrators(self) -> bool:
        return self.reference.hold_integrators

    @hold_integrators.setter
    def hold_integrators(self, value: bool) -> None:
        self.reference.hold_integrators = value

    def update(self, des: DesiredState, st: PayloadState, R_frame: np.ndarray | None = None) -> PayloadCommand:
        R = st.R if R_frame is None else R_frame
        ref = self.reference
        force_ned = R @ self.applied[:3]
        moment = self.applied[3:].copy()
        acc = force_ned / ref.m + GRAVITY * E_DOWN
        wdot = (moment - cross_rows(st.omega, ref.J * st.omega)) / ref.J
        return PayloadCommand(force_ned, moment, self.wrench_body.copy(), acc, wdot)


class _MiddleLayerFromAction:
    """Stands in for the CableForceAllocator: returns the action's cable forces.

    ``feasible`` (which releases the top layer's integrators) holds while G·F meets the
    wrench asked for within WRENCH_MATCH_TOL·T_max.
    """

    def __init__(self, attachments: np.ndarray, tension_max_N: float) -> None:
        self.G = geometry_matrix(attachments)
        self.tol = WRENCH_MATCH_TOL * tension_max_N
        self.forces = np.zeros((attachments.shape[0], 3))

    def achieved(self, forces: np.ndarray) -> np.ndarray:
        return self.G @ forces.reshape(-1)

    def allocate(self, wrench_body: np.ndarray, cable_angle_rad: float | np.ndarray) -> AllocationResult:
        F = self.forces.copy()
        w = self.achieved(F)
        ok = bool(np.max(np.abs(w - wrench_body)) <= self.tol)
        return AllocationResult(F, np.linalg.norm(F, axis=1), w, ok, "ok" if ok else "action_misses_wrench", 0)


class _BottomLayerCapture:
    """Stands in for the HelicopterController to collect its inputs (the layers above).

    Returns zero commands and has no lead, so ``Simulation.control`` leaves exactly the
    step's command noise in d.ctrl (0 + n = n in IEEE arithmetic).
    """

    lead = None

    def __init__(self, n: int) -> None:
        self.n = n
        self.inputs: dict[str, np.ndarray] = {}

    def update(self, ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, psi_cmd) -> HelicopterCommands:
        self.inputs = {"heli_cable_force_ff": np.array(cable_force_ned, float), "heli_heading_ref": np.array(psi_cmd, float)}
        z = np.zeros(self.n)
        return HelicopterCommands(z, z.copy(), z.copy(), z.copy())


# --- spaces -----------------------------------------------------------------------------


def action_bounds(sc: Scenario, layer: str, attachments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(minimum, maximum) of the layer's action box (module docstring)."""
    n = sc.helicopters.count
    t_max = sc.control.tension_max_N
    if layer == WRENCH:
        f, mom = n * t_max, n * t_max * float(np.linalg.norm(attachments, axis=1).max())
        return np.array([-f, -f, -f, -mom, -mom, -mom]), np.array([f, f, 0.0, mom, mom, mom])
    if layer == CABLE_FORCES:
        return np.tile([-t_max, -t_max, -t_max], (n, 1)), np.tile([t_max, t_max, 0.0], (n, 1))
    tilt = math.radians(min(COMMAND_TILT_FACTOR * sc.control.heli_max_tilt_deg, COMMAND_TILT_CAP_DEG))
    thrust = COMMAND_THRUST_FACTOR * (HELI_MASS_KG * GRAVITY + t_max)
    return np.tile([-math.pi, -tilt, -tilt, 0.0], (n, 1)), np.tile([math.pi, tilt, tilt, thrust], (n, 1))


def observation_shapes(n: int, layer: str) -> dict[str, tuple[int, ...]]:
    """Observation names → shapes, in observation order (module docstring)."""
    shapes: dict[str, tuple[int, ...]] = {}
    for name in ("payload_pos", "payload_vel", "payload_euler", "payload_omega"):
        shapes[name] = (3,)
    for name in ("pos", "vel", "acc", "euler", "euler_rate", "euler_acc"):
        shapes[f"payload_{name}_des"] = (3,)
    shapes.update(heli_pos=(n, 3), heli_vel=(n, 3), heli_air_vel=(n, 3), cable_tension=(n,), cable_direction=(n, 3), wind=(3,), wrench_frame=(3, 3), wrench_ref=(6,))
    if layer == HELICOPTER_COMMANDS:
        shapes.update(cable_force_ref=(n, 3), heli_pos_ref=(n, 3), heli_vel_ref=(n, 3), heli_acc_ref=(n, 3), heli_heading_ref=(n,), heli_cable_force_ff=(n, 3))
    return shapes


