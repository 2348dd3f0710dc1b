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
from multilift_mj.geometry import geometry_matrix

WRENCH, CABLE_FORCES, HELICOPTER_COMMANDS = "wrench", "cable_forces", "helicopter_commands"
LAYERS = (WRENCH, CABLE_FORCES, HELICOPTER_COMMANDS)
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


class _MiddleLayerFromAction:
    """The action's cable forces in the place of the CableForceAllocator's answer.

    The project's allocation runs first (the agent's reference F_ref, feasible or not).
    The action F is then the answer: the top layer's command moves by what it changes,
    w + G·(F − F_ref) (exactly w, bit for bit, when F is the project's answer), and
    ``feasible`` (which releases the top layer's integrators) holds while the project's
    answer was feasible and G·F stays within WRENCH_MATCH_TOL·T_max of G·F_ref.
    """

    def __init__(self, attachments: np.ndarray, tension_max_N: float) -> None:
        self.G = geometry_matrix(attachments)
        self.tol = WRENCH_MATCH_TOL * tension_max_N

    def result(self, forces: np.ndarray, forces_ref: np.ndarray, ref_feasible: bool,
               wrench_body: np.ndarray) -> tuple[AllocationResult, np.ndarray]:  # fmt: skip
        """(the action's forces as the allocation's answer, the command that goes with them)."""
        F = np.array(forces, dtype=np.float64)
        change = self.G @ (F - forces_ref).reshape(-1)
        ok = bool(ref_feasible) and bool(np.max(np.abs(change)) <= self.tol)
        res = AllocationResult(F, np.linalg.norm(F, axis=1), self.G @ F.reshape(-1), ok, "ok" if ok else "action_misses_wrench", 0)
        return res, wrench_body + change


class _BottomLayerCapture:
    """Stands in for the HelicopterController to collect its inputs (the layers above).

    Returns zero commands and has no lead, so ``Simulation.control`` leaves exactly the
    step's command noise in d.ctrl (0 + n = n in IEEE arithmetic).
    """

    lead = None

    def __init__(self, n: int) -> None:
        self.n = n
        self.inputs: dict[str, np.ndarray] = {}
        self.args: tuple = ()

    def update(self, ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, psi_cmd, *extra) -> HelicopterCommands:
        self.inputs = {"heli_cable_force_ff": np.array(cable_force_ned, float), "heli_heading_ref": np.array(psi_cmd, float)}
        #: Every input, exact, in the bottom layer's order (li2014: + filtered commands, accelerations).
        self.args = tuple(np.array(x, float) for x in (ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, psi_cmd, *extra))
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


