"""The ground phases in the run (issue 30): trajectory, initial state, control of the
force-driven phases, per-phase tracking and the summary's ``ground`` block.

`Simulation` builds a `GroundPhases` when ``ground.enabled``; its per-step math is the
kernels of `control.ground_phases` on its `GroundKernel` (`ground_control`,
`phase_references`, `ground_track`, `set_contact`, `ground_sample_into`) and the contact
force of MuJoCo's touch sensor (`physics.contact.contact_force`). The compiled step
(`run.step_parts.run_stages`) calls the same kernels on the same arrays: both loops fly a
ground mission bit for bit.

The scenario's ``trajectory.start_ned_m`` gives the start's north and east; its down is
replaced by the resting height of the container on the ground plane (the plane passes
through the world origin). The transport profile (climb to ``altitude_m``, cruise, yaw,
hold) starts after take-up; then the descent to the destination's resting height.

Faults (`[[faults]]`, `run.faults`) work in every phase: at a detection the force-driven
phases' shares are planned afresh over the cables left, or a lift they cannot carry is
aborted before lift-off (`run.ground_faults`); the helicopters that left and the blend to
the re-spaced formation run in the force-driven phases too (`escape_references`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any, NamedTuple

import mujoco
import numpy as np

from multilift_mj import frames
from multilift_mj.constants import GRAVITY, HELI_MASS_KG
from multilift_mj.control import ground_phases as gp
from multilift_mj.control.faulted import escape_references
from multilift_mj.control.formation import HelicopterReference
from multilift_mj.control.helicopter import drag_ned, invert_thrust
from multilift_mj.control.trajectory import DesiredState, SmoothMove, TransportTrajectory
from multilift_mj.ground import slope_normal_mj
from multilift_mj.model import InitialState
from multilift_mj.physics.contact import contact_force

if TYPE_CHECKING:
    from multilift_mj.run.simulation import Simulation

KIND_GROUND = gp.KIND_GROUND


def up_normal_ned(g) -> np.ndarray:
    n = slope_normal_mj(g)
    return np.array([n[0], -n[1], -n[2]])  # MuJoCo (x N, y W, z up) → NED


def resting_pose(sc, north: float, east: float, yaw_rad: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(position NED, Euler) of the container resting on the plane at (north, east), yaw
    yaw_rad (default trajectory.yaw_deg)."""
    n = up_normal_ned(sc.ground)
    down_ground = -(n[0] * north + n[1] * east) / n[2]  # the plane n·p = 0
    half = 0.5 * float(sc.payload.size_m()[2])
    pos = np.array([north, east, down_ground]) + half * n
    yaw = math.radians(sc.trajectory.yaw_deg) if yaw_rad is None else float(yaw_rad)
    R_yaw = frames.euler_to_dcm(np.array([0.0, 0.0, yaw]))
    return pos, frames.dcm_to_euler(resting_tilt(n) @ R_yaw)


def resting_tilt(n: np.ndarray) -> np.ndarray:
    """(3, 3) the rotation that turns the body's down axis onto −n (n: the plane's up normal, NED)."""
    z = np.array([0.0, 0.0, 1.0])  # body down → −n
    axis = np.cross(z, -n)
    s, c = float(np.linalg.norm(axis)), float(z @ -n)
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


class GroundTrajectory:
    """The mission's desired payload state: rest → profile → descent → creep, frozen at touchdown."""

    kind = KIND_GROUND

    def __init__(self, sc) -> None:
        g, t = sc.ground, sc.trajectory
        self.rest_pos, self.rest_euler = resting_pose(sc, t.start_ned_m[0], t.start_ned_m[1])
        self.dest_pos, _ = resting_pose(sc, t.start_ned_m[0] + t.distance_north_m, t.start_ned_m[1])
        self.transport = TransportTrajectory(dataclasses.replace(t, start_ned_m=tuple(float(x) for x in self.rest_pos)))
        self.t_takeup = g.hookup_s
        self.t_profile = g.hookup_s + g.slack_m / g.take_up_climb_mps + (1.0 / g.take_up_rate_per_s if g.take_up_rate_per_s > 0 else 0.0)
        self.t_descent = self.t_profile + self.transport.duration
        target = self.dest_pos[2] - g.approach_m  # NED down of the creep's start
        self.descent = SmoothMove(target - (-t.altitude_m), t.climb_rate_mps, t.accel_mps2)
        self.t_creep = self.t_descent + self.descent.duration + t.settle_s
        self.params = self.transport.params
        self.gparams = np.array([self.t_profile, self.t_descent, *self.descent.params, self.t_creep, g.touchdown_speed_mps, math.inf])
        self.duration = self.t_creep + g.approach_m / g.touchdown_speed_mps  # nominal touchdown
        self._out = np.zeros((6, 3))

    def freeze(self, t: float) -> None:
        self.gparams[9] = t

    def warp_sampler(self):
        """`sample_into(kind, params, τ, out)` of this mission, for the speed rule's plan (`control.speed_hold`)."""
        return lambda kind, params, tau, out: gp.ground_sample_into(self.params, self.gparams, float(tau), out)

    def sample(self, t: float) -> DesiredState:
        gp.ground_sample_into(self.params, self.gparams, float(t), self._out)
        o = self._out
        return DesiredState(o[0].copy(), o[1].copy(), o[2].copy(), o[3].copy(), o[4].copy(), o[5].copy())


def mission_duration(sc) -> float:
    """The nominal mission, s: touchdown (nominal), unload, the climb down to slack, release."""
    g = sc.ground
    return GroundTrajectory(sc).duration + 1.0 / g.unload_rate_per_s + g.slack_m / g.take_up_climb_mps + g.release_s


class PhaseAllocation(NamedTuple):
    """What a force-driven phase hands the recorder in place of an allocation."""

    forces_body: np.ndarray
    feasible: bool = True
    iterations: int = 0


class PhaseCommand(NamedTuple):
    wrench_body: np.ndarray


class GroundPhases:
    """The ground phases of one run (`Simulation.ground`)."""

    def __init__(self, sim: "Simulation") -> None:
        sc, self.sim = sim.sc, sim
        g = sc.ground
        self.n = sim.n
        traj: GroundTrajectory = sim.trajectory
        R = frames.euler_to_dcm(traj.rest_euler)
        f_aero_b = np.zeros(3)
        if sim.aero is not None:
            f_aero_b = sim.aero.force_moment_body(R.T @ (-sim.wind.mean_ned))[0]
        weight = sc.payload.mass_kg * GRAVITY
        wrench = np.concatenate([R.T @ (-weight * np.array([0.0, 0.0, 1.0]) - R @ f_aero_b), np.zeros(3)])
        self._f_aero_b = f_aero_b
        share = sim.allocator.allocate(wrench, sim.alpha).forces_body.copy()
        params = np.zeros(gp.N_PARAMS)
        params[[gp.P_SLACK, gp.P_CLIMB, gp.P_RATE, gp.P_UNLOAD]] = g.slack_m, g.take_up_climb_mps, g.take_up_rate_per_s, g.unload_rate_per_s
        params[[gp.P_T_TAKEUP, gp.P_WEIGHT, gp.P_LIFT_FRAC, gp.P_TD_FRAC]] = g.hookup_s, weight, g.liftoff_force_fraction, g.touchdown_force_fraction
        params[[gp.P_T_DESCENT, gp.P_DT, gp.P_L, gp.P_K]] = traj.t_descent, sim.dt_c, sim.cable_length_m, sim.k
        anchor = np.concatenate([traj.rest_pos, traj.rest_euler])
        self.state = gp.phase_state(params, share, anchor, weight)  # resting with slack cables: the contact carries the weight
        self.weight = weight
        n_steps = int(round(sc.sim.duration_s / sim.dt_c)) + 1
        self.phase_log = np.full(n_steps, -1, np.int64)  # phase of each control step
        self.contact_log = np.full(n_steps, np.nan)  # contact normal force, N, at each control step
        self.peak = np.zeros((len(gp.PHASES), self.n))  # per phase, per cable: the physics-step tension peak
        self.low = np.full((len(gp.PHASES), self.n), np.inf)  # ... and minimum
        n_up = up_normal_ned(g)
        rest = np.concatenate([n_up, [0.5 * float(sc.payload.size_m()[2])], resting_tilt(n_up).ravel()])
        #: What the control step reads and writes (both loops: `control.ground_phases`).
        self.kernel = gp.GroundKernel(self.state, traj.gparams, self.phase_log, self.contact_log, self.peak, self.low, rest)
        self._buf = {k: np.zeros((self.n, 3)) for k in ("f", "p", "v", "a", "r")}
        #: Why the lift was aborted after a fault (`after_fault`), and when; None / nan: not.
        self.abort_reason: str | None = None
        self.abort_time_s = math.nan
        self.fault_shares: list[dict[str, Any]] = []  # per detection in the ground phases: what the shares became

    def initial_state(self) -> InitialState:
        """The container resting, the helicopters above it with slack cables, thrust = weight + mean-wind drag."""
        traj, b, n = self.sim.trajectory, self._buf, self.n
        R = frames.euler_to_dcm(traj.rest_euler)
        gp.phase_references(self.state, self.sim.g, R, b["f"], b["p"], b["v"], b["a"], b["r"])
        drag = drag_ned(np.broadcast_to(-self.sim.wind.mean_ned, (n, 3)))
        f_thrust = -HELI_MASS_KG * GRAVITY * np.broadcast_to(np.array([0.0, 0.0, 1.0]), (n, 3)) - drag
        psi = np.full(n, traj.rest_euler[2])
        phi, theta, thrust = invert_thrust(f_thrust, psi)
        return InitialState(traj.rest_pos.copy(), traj.rest_euler.copy(), b["p"].copy(), np.column_stack([phi, theta, psi]), thrust)

    @property
    def phase(self) -> int:
        return int(self.state.phase[0])

    def control(self, obs, des: DesiredState) -> dict[str, Any] | None:
        """Advance the phase (`gp.ground_control`); in a force-driven phase, the cable forces
        and the helicopter commands (d.ctrl) and the step's outputs; else None (the layers fly the step)."""
        p = obs.payload
        ph = gp.ground_control(self.kernel, obs.t, self.sim.dt_c, obs.tension, p.pos, p.vel, p.euler, self.sim.attitude_trim.on)
        if not gp.force_driven(ph):
            return None
        return self._force_driven_step(obs, des)

    def _force_driven_step(self, obs, des: DesiredState) -> dict[str, Any]:
        sim, b = self.sim, self._buf
        f = self.state.fstate
        R = frames.euler_to_dcm_one(f[gp.F_ANCHOR + 3 : gp.F_ANCHOR + 6])
        gp.phase_references(self.state, sim.g, R, b["f"], b["p"], b["v"], b["a"], b["r"])
        forces, ref_p, ref_v, ref_a = b["f"].copy(), b["p"].copy(), b["v"].copy(), b["a"].copy()
        # helicopters that left (faults) and the blend to a re-spaced formation; else only remembered
        escape_references(sim.escape, obs.t, des.pos, des.vel, des.acc, ref_p, ref_v, ref_a)
        sim.drive_helicopters(obs, des, ref_p, ref_v, ref_a, forces, R)  # the bottom layer, as control_bottom calls it
        return {"des": des, "cmd": PhaseCommand(np.zeros(6)), "alloc": PhaseAllocation(forces), "ref": HelicopterReference(ref_p, ref_v, ref_a, b["r"].copy())}

    def after_fault(self, fr, rec) -> None:
        """A fault's detection (`run.faults.FaultRunner`): the shares over the cables left, or the lift aborted."""
        from multilift_mj.run.ground_faults import after_fault

        after_fault(self, fr, rec)

    def after_physics(self) -> None:
        """After a control step's physics: the contact normal force for the next phase update."""
        gp.set_contact(self.state, contact_force(self.sim.data, self.sim.model))

    def track(self, tension: np.ndarray) -> None:
        """Per-physics-step tension peak and minimum of the current phase."""
        gp.ground_track(self.kernel, tension, self.sim.hook.active)

    def tension_lost(self) -> bool:
        """A cable in service slack (≤ 0 N) in a phase that does not plan slack."""
        keep = [i for i in range(len(gp.PHASES)) if i not in gp.SLACK_PHASES]
        return bool(np.any(self.low[keep] <= 0.0))

    def summary(self, ts: dict[str, np.ndarray]) -> dict[str, Any]:
        from multilift_mj.run.ground_summary import ground_summary

        return ground_summary(self, ts)


def contact_force_now(sim: "Simulation") -> float:
    """The contact normal force of sim's data after a fresh mj_forward on a copy (tests, the initial state)."""
    d = mujoco.MjData(sim.model)
    d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = sim.data.qpos, sim.data.qvel, sim.data.act, sim.data.ctrl
    d.xfrc_applied[:] = sim.data.xfrc_applied
    mujoco.mj_forward(sim.model, d)
    return contact_force(d, sim.model)
