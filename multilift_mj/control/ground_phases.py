"""Ground phases of a mission (issue 30): the kernels both loops can call.

Phases (`PHASES`, codes = index): ``hook_up`` (the helicopters hover above the resting
container, cables slack by ``ground.slack_m``), ``take_up`` (climb at
``take_up_climb_mps`` until the cables are just taut, then each cable's tension ramped
to its share of the weight at ``take_up_rate_per_s`` of the share per second),
``lift_off`` (the top layer and the allocator take over, holding the resting pose until
the profile's climb lifts the container: ends when the contact force falls below
``liftoff_force_fraction`` of the weight), ``profile`` (the transport profile),
``descent`` (down to ``approach_m`` above the destination's resting height, then a creep
at ``touchdown_speed_mps``; ends at the first contact), ``touchdown`` (until the contact
force exceeds ``touchdown_force_fraction`` of the weight), ``unload`` (tensions ramped
down at ``unload_rate_per_s``, then the helicopters descend ``slack_m`` to slacken the
cables) and ``release`` (holding above the resting container with slack cables).

In the phases that plan slack (`SLACK_PHASES`: hook_up, take_up, unload, release) the
phase sets the cable forces itself (`phase_references`: the share of the weight times
the ramp, zero when slack: the lower tension bound there is 0) and the top layer and the
allocator are not called; a slack cable there is not a loss of stability.

The cable geometry of a force-driven phase: cable i runs along its share's direction u_i
(the hover allocation's force direction) with length L + e + s·|F_i|/k: e ≤ 0 is the
slack (m), s ∈ [0, 1] the tension fraction. Rates ė, ṡ are the stated ones.

State: `PhaseState` (NamedTuple of arrays, `phase_state`), updated in place by
`phase_update` once per control step; `ground_sample_into` is the desired payload state
(the transport profile shifted to after take-up, the descent and creep appended, frozen
at touchdown).

`GroundKernel` is what one control step of the ground phases reads and writes: both loops
call `ground_control` after the stability check (the phase, its log, the trajectory frozen
at touchdown, the anchor settled flat), `phase_references` in a force-driven phase,
`ground_track` at every hook evaluation and `set_contact` after the physics, so the
Python loop and the compiled step fly the same numbers.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.control.trajectory import KIND_TRANSPORT, _move_sample, sample_into
from multilift_mj.frames import euler_to_dcm_one
from multilift_mj.jit import njit

#: `Trajectory.kind` of a ground mission (`ground_sample_into`; not a `sample_into` kind).
KIND_GROUND = 2

PHASES = ("hook_up", "take_up", "lift_off", "profile", "descent", "touchdown", "unload", "release")
HOOK_UP, TAKE_UP, LIFT_OFF, PROFILE, DESCENT, TOUCHDOWN, UNLOAD, RELEASE = range(len(PHASES))
#: Phases that plan slack cables: the phase sets the cable forces (top layer and allocator idle).
SLACK_PHASES = (HOOK_UP, TAKE_UP, UNLOAD, RELEASE)

# fstate fields
F_S, F_E, F_SDOT, F_EDOT, F_T_LIFT, F_T_CONTACT, F_T_UNLOAD, F_T_RELEASE, F_V_TOUCH, F_CONTACT = range(10)
F_ANCHOR = 10  # 6 numbers: anchor position NED (3) and Euler angles (3) of the force-driven phases
N_FSTATE = 16
# params fields
(P_SLACK, P_CLIMB, P_RATE, P_UNLOAD, P_T_TAKEUP, P_WEIGHT, P_LIFT_FRAC, P_TD_FRAC, P_T_DESCENT, P_DT, P_L, P_K) = range(12)
N_PARAMS = 12


class PhaseState(NamedTuple):
    """The ground phases' state: phase (1,) int64; fstate (N_FSTATE,) float (fields F_*);
    params (N_PARAMS,) (fields P_*); share_body (N, 3) FRD: each cable's share of the
    weight (the hover allocation); share_norm (N,) N."""

    phase: np.ndarray
    fstate: np.ndarray
    params: np.ndarray
    share_body: np.ndarray
    share_norm: np.ndarray


class GroundKernel(NamedTuple):
    """One run's ground phases as the control step reads and writes them (module docstring).

    gparams: the mission trajectory's own (`ground_sample_into`; index 9 the freeze time);
    phase_log (S,) int64 and contact_log (S,) N: per control step; peak, low (phases, N):
    per phase and cable, the hook evaluations' highest and lowest tension; rest (13,): the
    ground plane's up normal (NED, 3), the container's half height, and the tilt (3, 3,
    row-major) of a container resting on it (`settle_anchor`)."""

    ps: PhaseState
    gparams: np.ndarray
    phase_log: np.ndarray
    contact_log: np.ndarray
    peak: np.ndarray
    low: np.ndarray
    rest: np.ndarray


def phase_state(params: np.ndarray, share_body: np.ndarray, anchor: np.ndarray, contact_n: float) -> PhaseState:
    """Initial state: hook_up, slack e = −slack_m, s = 0, the anchor (6,) = resting pose."""
    f = np.zeros(N_FSTATE)
    f[F_E] = -params[P_SLACK]
    f[F_T_LIFT] = f[F_T_CONTACT] = f[F_T_UNLOAD] = f[F_T_RELEASE] = f[F_V_TOUCH] = math.nan
    f[F_CONTACT] = contact_n
    f[F_ANCHOR : F_ANCHOR + 6] = anchor
    share = np.ascontiguousarray(share_body, dtype=float)
    return PhaseState(np.zeros(1, np.int64), f, np.asarray(params, float), share, np.sqrt((share**2).sum(axis=1)))


@njit
def _ramp(x: float, target: float, rate: float, dt: float) -> tuple[float, float]:
    """x moved toward target at rate (0 = at once); (new x, its rate)."""
    if rate <= 0.0:
        return target, 0.0
    step = rate * dt
    if abs(target - x) <= step:
        return target, (target - x) / dt
    sign = 1.0 if target > x else -1.0
    return x + sign * step, sign * rate


@njit
def phase_update(ps: PhaseState, t: float, tension: np.ndarray, pos: np.ndarray, vel: np.ndarray, euler: np.ndarray) -> int:
    """Advance the phase at control time t (the contact force: ps.fstate[F_CONTACT], set by
    `set_contact`); measured tensions (N,), payload pos, vel (3,) NED, euler (3,). Returns the phase."""
    f, p = ps.fstate, ps.params
    ph = ps.phase[0]
    dt, weight, contact = p[P_DT], p[P_WEIGHT], f[F_CONTACT]
    f[F_SDOT] = 0.0
    f[F_EDOT] = 0.0
    if ph == HOOK_UP and t >= p[P_T_TAKEUP] - 1e-9:
        ph = TAKE_UP
    if ph == TAKE_UP:
        if f[F_E] < 0.0:
            f[F_E], f[F_EDOT] = _ramp(f[F_E], 0.0, p[P_CLIMB], dt)
        else:
            f[F_S], f[F_SDOT] = _ramp(f[F_S], 1.0, p[P_RATE], dt)
            if f[F_S] >= 1.0:
                ph = LIFT_OFF
    elif ph == LIFT_OFF and contact < p[P_LIFT_FRAC] * weight:
        ph = PROFILE
        f[F_T_LIFT] = t
    elif ph == PROFILE and t >= p[P_T_DESCENT]:
        ph = DESCENT
    elif ph == DESCENT and contact > 0.0:
        ph = TOUCHDOWN
        f[F_T_CONTACT] = t
        f[F_V_TOUCH] = math.sqrt(vel[0] ** 2 + vel[1] ** 2 + vel[2] ** 2)
    elif ph == TOUCHDOWN and contact > p[P_TD_FRAC] * weight:
        ph = UNLOAD
        f[F_T_UNLOAD] = t
        frac, m = 0.0, 0
        for i in range(tension.shape[0]):
            if ps.share_norm[i] > 0.0:  # a cable a fault took has no share
                frac += tension[i] / ps.share_norm[i]
                m += 1
        f[F_S] = min(1.0, max(0.0, frac / max(m, 1)))
        f[F_E] = 0.0
        for j in range(3):
            f[F_ANCHOR + j] = pos[j]
            f[F_ANCHOR + 3 + j] = euler[j]
    elif ph == UNLOAD:
        if f[F_S] > 0.0:
            f[F_S], f[F_SDOT] = _ramp(f[F_S], 0.0, p[P_UNLOAD], dt)
        else:
            f[F_E], f[F_EDOT] = _ramp(f[F_E], -p[P_SLACK], p[P_CLIMB], dt)
            if f[F_E] <= -p[P_SLACK]:
                ph = RELEASE
                f[F_T_RELEASE] = t
    ps.phase[0] = ph
    return ph


@njit
def force_driven(phase: int) -> bool:
    """Whether the phase sets the cable forces (the slack-planning phases)."""
    return phase == HOOK_UP or phase == TAKE_UP or phase == UNLOAD or phase == RELEASE


@njit
def phase_references(ps: PhaseState, attachments, R, forces_body, ref_p, ref_v, ref_a, r_cg) -> None:
    """Cable forces (N,3) FRD and the helicopter references (N,3) NED of a force-driven phase:
    cable i along u_i with length L + e + s·|F_i|/k from attachment i of the anchor pose
    (R (3,3) FRD→NED of the anchor's Euler angles)."""
    f, p = ps.fstate, ps.params
    s, e, sdot, edot = f[F_S], f[F_E], f[F_SDOT], f[F_EDOT]
    L, k = p[P_L], p[P_K]
    for i in range(attachments.shape[0]):
        fn = ps.share_norm[i]
        inv = 1.0 / max(fn, 1e-9)
        length = L + e + s * fn / k
        rate = edot + sdot * fn / k
        for j in range(3):
            u = ps.share_body[i, j] * inv
            forces_body[i, j] = s * ps.share_body[i, j]
            r_cg[i, j] = attachments[i, j] + length * u
        for j in range(3):
            ref_p[i, j] = f[F_ANCHOR + j]
            ref_v[i, j] = 0.0
            ref_a[i, j] = 0.0
            for m in range(3):
                ref_p[i, j] += R[j, m] * r_cg[i, m]
                ref_v[i, j] += R[j, m] * ps.share_body[i, m] * inv * rate


@njit
def settle_anchor(gk: GroundKernel, north: float, east: float, yaw: float) -> None:
    """The anchor at the resting pose on the plane at (north, east), heading yaw (rad)."""
    f, r = gk.ps.fstate, gk.rest
    down = -(r[0] * north + r[1] * east) / r[2]  # the plane n·p = 0
    f[F_ANCHOR] = north + r[3] * r[0]
    f[F_ANCHOR + 1] = east + r[3] * r[1]
    f[F_ANCHOR + 2] = down + r[3] * r[2]
    R_yaw = euler_to_dcm_one(np.array([0.0, 0.0, yaw]))
    M = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                M[i, j] += r[4 + 3 * i + k] * R_yaw[k, j]
    f[F_ANCHOR + 3] = math.atan2(M[2, 1], M[2, 2])
    f[F_ANCHOR + 4] = -math.asin(min(1.0, max(-1.0, M[2, 0])))
    f[F_ANCHOR + 5] = math.atan2(M[1, 0], M[0, 0])


@njit
def ground_control(gk: GroundKernel, t: float, dt: float, tension: np.ndarray, pos: np.ndarray, vel: np.ndarray,
                   euler: np.ndarray, trim_on: np.ndarray) -> int:
    """The ground phases' part of a control step, after the stability check: the phase
    advanced (`phase_update`) and logged; at the start of unload the mission's reference
    frozen, and a fault's attitude trim (trim_on[0]) dropped with the anchor settled flat
    under the container (a container set down in a trim tips flat on the ground: an anchor
    at the tilted pose would stretch the cables on the side that goes down). Returns the phase."""
    before = gk.ps.phase[0]
    ph = phase_update(gk.ps, t, tension, pos, vel, euler)
    step = int(round(t / dt))
    if 0 <= step < gk.phase_log.shape[0]:
        gk.phase_log[step] = ph
        gk.contact_log[step] = gk.ps.fstate[F_CONTACT]
    if ph == UNLOAD and before != UNLOAD:
        gk.gparams[9] = t  # `GroundTrajectory.freeze`
        if trim_on[0]:
            settle_anchor(gk, pos[0], pos[1], euler[2])
            trim_on[0] = False
    return ph


@njit
def ground_track(gk: GroundKernel, tension: np.ndarray, active: np.ndarray) -> None:
    """The current phase's per-cable tension peak and minimum (a cable a fault took, not
    `active`, is not a slack one)."""
    ph = gk.ps.phase[0]
    for i in range(tension.shape[0]):
        gk.peak[ph, i] = max(gk.peak[ph, i], tension[i])
        if active[i]:
            gk.low[ph, i] = min(gk.low[ph, i], tension[i])


@njit
def ground_references(gk: GroundKernel, attachments: np.ndarray, R: np.ndarray, forces_body: np.ndarray):
    """A force-driven phase's cable forces (into forces_body) and helicopter references
    (p, v, a) from the anchor pose R (`phase_references`)."""
    n = attachments.shape[0]
    ref_p, ref_v, ref_a, r_cg = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    phase_references(gk.ps, attachments, R, forces_body, ref_p, ref_v, ref_a, r_cg)
    return ref_p, ref_v, ref_a


@njit
def set_contact(ps: PhaseState, contact_n: float) -> None:
    """The container's contact normal force, N, for the next `phase_update`."""
    ps.fstate[F_CONTACT] = contact_n


@njit
def ground_sample_into(tparams: np.ndarray, gparams: np.ndarray, t: float, out: np.ndarray) -> None:
    """Desired payload state at t into out (6, 3) (as `trajectory.sample_into`): the
    transport profile (tparams) started at gparams[0] (after take-up), the descent move
    (gparams[2:7]: distance down, a, speed, t_acc, duration) from gparams[1], the creep at
    gparams[8] m/s from gparams[7]; everything frozen from gparams[9] (touchdown; inf before)."""
    tt = min(t, gparams[9])
    sample_into(KIND_TRANSPORT, tparams, tt - gparams[0], out)
    h, hd, hdd = _move_sample(gparams[2], gparams[3], gparams[4], gparams[5], gparams[6], tt - gparams[1])
    out[0, 2] += h
    out[1, 2] += hd
    out[2, 2] += hdd
    if tt > gparams[7]:
        out[0, 2] += gparams[8] * (tt - gparams[7])
        out[1, 2] += gparams[8]
    if t > gparams[9]:
        out[1:3, :] = 0.0
        out[4:6, :] = 0.0
