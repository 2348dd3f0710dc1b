"""The vocabulary of one control step: what is not a layer's own math (SPEC §3, §5).

A control step, as data (docs/architecture.md draws it)::

    MjData ─observe→ payload and helicopter states, tensions (NED)
      wind_step → set_hook_wind → force hook
      trajectory ─→ desired state ─check_state→ stop?
      ─top layer (payload PID)→ wrench, in the allocation frame (`allocation_frame`)
      ─middle layer (allocator)→ cable forces (body)
      ─formation (`cable_geometry`, `limited_rates`, `formation_references`)→ helicopter references
      ─`hold_heading`, `cable_feedforward`, `store_commanded_forces`
      ─bottom layer (helicopter inversion)→ (φ, θ, ψ, T) ─`pack_commands`, lead,
      `add_command_noise`, `write_controls`→ d.ctrl ─→ recorder ─→ physics sub-steps

Every function here is a compiled kernel (`multilift_mj.jit.njit`) that the Python loop
(`run.simulation`), the compiled loop (`run.compiled`) and the dm_control environment
(`env`) all call: only the order of the calls appears in more than one place.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from multilift_mj import frames
from multilift_mj.control.formation import _reference_kinematics
from multilift_mj.control.payload import PayloadState
from multilift_mj.jit import njit

#: Below this desired horizontal speed the helicopters hold their last heading (SPEC §3.4).
HEADING_HOLD_SPEED_MPS = 0.5
#: Limits on the formation-rate feed-forward per helicopter (project choice: about a
#: K-MAX's comfortable manoeuvre envelope with a load).
FORMATION_RATE_LIMIT_MPS = 5.0
FORMATION_ACC_LIMIT_MPS2 = 2.0


class ExitStatus(enum.Enum):
    """Why a run ended. Anything but COMPLETED means stability code 1."""

    COMPLETED = "completed"
    NONFINITE = "non-finite state"
    MUJOCO_WARNING = "MuJoCo warning"
    POSITION_ERROR = "position error above threshold"
    ATTITUDE_ERROR = "attitude error above threshold"
    #: Ctrl-C during `multilift run`: the run so far is kept (not a stability verdict).
    INTERRUPTED = "interrupted"


#: `check_state` codes → ExitStatus.
CHECK_STATUS = (ExitStatus.COMPLETED, ExitStatus.NONFINITE, ExitStatus.MUJOCO_WARNING, ExitStatus.POSITION_ERROR, ExitStatus.ATTITUDE_ERROR)


@dataclass
class Observation:
    """Observed state at a control step, NED/FRD SI."""

    t: float
    payload: PayloadState
    heli_pos: np.ndarray  # (N, 3)
    heli_vel: np.ndarray  # (N, 3)
    tension: np.ndarray  # (N,) N
    cable_force_ned: np.ndarray  # (N, 3) force of each cable on the payload


class NoiseState(NamedTuple):
    """Pre-drawn standard normals (`buf`) and the next index (`pos[0]`); the draw held
    over `hold` control steps (`held`, steps since it was drawn `age[0]`)."""

    buf: np.ndarray
    pos: np.ndarray
    held: np.ndarray
    age: np.ndarray
    hold: int


class NormalBlocks:
    """Standard normals from `rng`, drawn in blocks of `block_steps` steps of `per_step`
    numbers: the same sequence as one draw per step, in an array the compiled loop
    reads too (`kernel_state`)."""

    def __init__(self, rng: np.random.Generator, per_step: int, block_steps: int = 1024, hold_steps: int = 1) -> None:
        self.rng = rng
        self.per_step = int(per_step)
        self.buf = np.empty(self.per_step * block_steps)
        self.pos = np.array([self.buf.size], dtype=np.int64)  # empty: the first use draws
        self.held = np.zeros(self.per_step)
        self.age = np.zeros(1, dtype=np.int64)  # 0: the next use draws
        self.hold = int(hold_steps)

    def kernel_state(self) -> NoiseState:
        return NoiseState(self.buf, self.pos, self.held, self.age, self.hold)

    def needs_refill(self) -> bool:
        return bool(noise_needs_refill(self.kernel_state(), self.per_step))

    def ensure(self) -> None:
        """Draw the next block when fewer than one step's numbers are left."""
        if self.needs_refill():
            self.rng.standard_normal(out=self.buf)
            self.pos[0] = 0

    def take(self) -> np.ndarray:
        self.ensure()
        k = int(self.pos[0])
        self.pos[0] = k + self.per_step
        return self.buf[k : k + self.per_step]


# --- kernels -----------------------------------------------------------------------------


@njit
def noise_needs_refill(noise, per_step):
    """Fewer than `per_step` normals left in the block."""
    return noise.pos[0] + per_step > noise.buf.size


@njit
def errors(p_d, p, e_d, e):
    """Position error norm (m) and Euler-angle error norm (rad, wrapped), SPEC §5."""
    sp = 0.0
    sa = 0.0
    for j in range(3):
        sp += (p_d[j] - p[j]) ** 2
        x = e_d[j] - e[j]
        x -= 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))
        sa += x * x
    return math.sqrt(sp), math.sqrt(sa)


@njit
def check_state(qpos, qvel, warning, des_pos, des_euler, pos, euler, max_pos_err_m, max_att_err_deg):
    """Stability code 1 conditions (SPEC §5), as a `CHECK_STATUS` index (0: go on)."""
    if not (math.isfinite(qpos.sum()) and math.isfinite(qvel.sum())):
        return 1
    if warning.any():
        return 2
    pos_err, att_err = errors(des_pos, pos, des_euler, euler)
    if pos_err > max_pos_err_m:
        return 3
    if math.degrees(att_err) > max_att_err_deg:
        return 4
    return 0


@njit
def clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    """Rows of (N, 3) scaled down to at most `limit` in norm."""
    out = v.copy()
    for i in range(v.shape[0]):
        nrm = math.sqrt(v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
        if nrm > limit:
            out[i] *= limit / nrm
    return out


@njit
def limited_rates(rate, acc):
    """The formation-rate feed-forward, clipped to what a helicopter can fly (a jump of
    the allocation, a constraint becoming active, must not become a violent command)."""
    return clip_norm(rate, FORMATION_RATE_LIMIT_MPS), clip_norm(acc, FORMATION_ACC_LIMIT_MPS2)


@njit
def set_hook_wind(wind_ned, heli_wind_ned, wind_payload_mj, wind_heli_mj):
    """The control step's wind into the force hook's arrays (MuJoCo world frame)."""
    frames.ned_to_mj_into(wind_ned, wind_payload_mj)
    frames.ned_to_mj_into(heli_wind_ned, wind_heli_mj)


@njit
def allocation_frame(desired_frame, des_euler, R):
    """The body frame the wrench is expressed in and the forces come back in: R(η_d)
    for a formation around the desired pose, the measured R otherwise."""
    if desired_frame:
        return frames.euler_to_dcm_one(des_euler)
    return R.copy()


@njit
def formation_references(desired_frame, r_cg, des_pos, des_vel, des_acc, des_euler, des_euler_rate, des_euler_acc,
                         R_frame, pos, vel, omega, acc_cmd, wdot_cmd, rate, racc):  # fmt: skip
    """Helicopter references (p, v, a) (N, 3) NED around the desired pose (its rates
    from the trajectory) or the measured one (the commanded accelerations)."""
    if desired_frame:
        w_d = frames.euler_rates_to_body_rates(des_euler, des_euler_rate)
        wd_d = frames.euler_rates_to_body_rates(des_euler, des_euler_acc)
        return _reference_kinematics(r_cg, des_pos, des_vel, R_frame, w_d, des_acc, wd_d, rate, racc)
    return _reference_kinematics(r_cg, pos, vel, R_frame, omega, acc_cmd, wdot_cmd, rate, racc)


@njit
def hold_heading(des_vel, heading):
    """Heading into the direction of travel (payload desired velocity), held when slow."""
    if math.hypot(des_vel[0], des_vel[1]) > HEADING_HOLD_SPEED_MPS:
        hd = math.atan2(des_vel[1], des_vel[0])
        for i in range(heading.shape[0]):
            heading[i] = hd


@njit
def cable_forces_ned(tension, direction_ned):
    """Measured force of each cable on the payload (N, 3) NED: T_i u_i (`Observation.cable_force_ned`)."""
    n = tension.shape[0]
    f = np.empty((n, 3))
    for i in range(n):
        for j in range(3):
            f[i, j] = tension[i] * direction_ned[i, j]
    return f


@njit
def cable_feedforward(measured, has_cmd_force, cable_force_ned, cmd_force):
    """The cable force each helicopter feeds forward (N, 3) NED: the observed one, or
    the previous step's command (the first step: observed)."""
    if measured or not has_cmd_force[0]:
        return cable_force_ned.copy()
    return cmd_force.copy()


@njit
def store_commanded_forces(forces_body, R_frame, cmd_force, has_cmd_force):
    """This step's commanded cable forces in NED, for the next step's feed-forward."""
    for i in range(forces_body.shape[0]):
        for j in range(3):
            cmd_force[i, j] = forces_body[i, 0] * R_frame[j, 0] + forces_body[i, 1] * R_frame[j, 1] + forces_body[i, 2] * R_frame[j, 2]
    has_cmd_force[0] = True


@njit
def pack_commands(psi, theta, phi, thrust):
    """(N, 4) in the actuators' order (ψ, θ, φ, T)."""
    n = psi.shape[0]
    cmds = np.empty((n, 4))
    for i in range(n):
        cmds[i, 0], cmds[i, 1], cmds[i, 2], cmds[i, 3] = psi[i], theta[i], phi[i], thrust[i]
    return cmds


@njit
def add_command_noise(cmds, noise, std):
    """Held command noise (SPEC §2.3): normals × (σ_ψ, σ_θ, σ_φ, σ_T), in place; a new
    draw every `noise.hold` control steps (`noise.hold_s`), held in between. The block
    must hold one step's numbers (`NormalBlocks.ensure`)."""
    n = cmds.shape[0]
    if noise.age[0] == 0:
        k0 = noise.pos[0]
        for k in range(4 * n):
            noise.held[k] = noise.buf[k0 + k]
        noise.pos[0] = k0 + 4 * n
    noise.age[0] = (noise.age[0] + 1) % noise.hold
    for i in range(n):
        for j in range(4):
            cmds[i, j] = cmds[i, j] + noise.held[4 * i + j] * std[j]


@njit
def write_controls(ctrl, servo_act, thrust_act, cmds):
    """(N, 4) commands into d.ctrl: the attitude servos and the thrust actuators."""
    for i in range(cmds.shape[0]):
        for j in range(3):
            ctrl[servo_act[i, j]] = cmds[i, j]
        ctrl[thrust_act[i]] = cmds[i, 3]


@njit
def filtered_commands(qpos, act, rotor_qpos, thrust_actadr):
    """The command filters' outputs (N, 4) (ψ_c, θ_c, φ_c, T_c): the rotor's yaw, pitch and
    roll hinge angles (the NED 3-2-1 Euler angles, see `model`) and the thrust actuator's
    activation (its first-order filter state)."""
    n = rotor_qpos.shape[0]
    out = np.empty((n, 4))
    for i in range(n):
        for j in range(3):
            out[i, j] = qpos[rotor_qpos[i] + j]
        out[i, 3] = act[thrust_actadr[i]]
    return out


@njit
def helicopter_acceleration(qacc, heli_v):
    """Measured helicopter accelerations (N, 3) NED: the slide joints' qacc of the last
    physics step (MuJoCo world → NED)."""
    n = heli_v.shape[0]
    a_mj = np.empty((n, 3))
    for i in range(n):
        for j in range(3):
            a_mj[i, j] = qacc[heli_v[i, j]]
    out = np.empty((n, 3))
    frames.ned_to_mj_into(a_mj, out)  # D is an involution: MuJoCo → NED
    return out


@njit
def replace_wrench(force_ned, moment, wrench, acc, wdot, action, R_frame, mass, inertia):
    """An agent's wrench (6,) (allocation frame) in place of the top layer's command, in
    place: the command moves by the difference, so the accelerations the formation feeds
    forward are the ones the action implies through m and J (a zero difference leaves the
    top layer's command bit for bit)."""
    for j in range(3):
        df = 0.0
        for k in range(3):
            df += R_frame[j, k] * (action[k] - wrench[k])
        force_ned[j] += df
        acc[j] += df / mass
        dm = action[3 + j] - wrench[3 + j]
        moment[j] += dm
        wdot[j] += dm / inertia[j]
    for j in range(6):
        wrench[j] = action[j]
