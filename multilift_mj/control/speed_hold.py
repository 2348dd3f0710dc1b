"""The speed rule after a fault (issue 18): the remaining team does not speed up while it
re-forms; the payload's reference keeps its path and falls behind its schedule.

Why (measured, README): losing a corner helicopter of `fault_heli_loss_6heli` leaves the
five with three cables at their bound for the first seconds (no level answer within the
bounds, the attitude trim not yet reached). In the cruise that is survived; during the
acceleration to cruise speed (0.2–0.3 m/s² from 140 to 180 s) the forward force it asks
for falls on exactly those cables, the allocator can meet it only by swinging the one
cable left nearly slack towards the horizontal, its helicopter's reference jumps tens
of metres, and the payload is lost (losses at 140, 150, 160, 170 and 180 s; 130 and
190 s recover). A heavy-lift crew would stop accelerating too.

The rule is a time warp of the scenario's trajectory p(τ): from the detection at t0 the
reference is p(τ(t)) with velocity p'(τ) σ and acceleration p''(τ) σ² + p'(τ) σ̇, σ = τ̇:

* hold, for `HOLD_S` after detection (the formation blend and the trim ramp, the time
  the team takes to re-form): no tangential acceleration while the profile speeds up
  (σ̇ = −a_t σ² / |p'|, a_t = p''·p'/|p'| > 0), the profile followed at the rate σ where
  it slows down (σ never above 1: never faster than the plan), so the path and its end
  point stay those of the scenario;
* return: σ rises back to 1 at `RETURN_RATE` per second at most, with the reference's
  tangential acceleration a_t σ² + |p'| σ̇ at most `RETURN_ACC_MPS2` until it is back on
  its schedule's speed (σ = 1; it keeps holding while the profile alone would exceed that);
* afterwards τ = t − delay, the delay (the schedule's lag) reported per fault.

Below `MIN_SPEED_MPS` of planned speed (a hover, the start of a climb) nothing is held
(σ̇ = 0). The warp is planned once at detection, one entry per control step, and both
loops read the same table (`warp_time`), so they give the same desired state bit for bit;
with no fault the warp is off and nothing changes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.jit import njit

#: How long the team re-forms after a detection: the formation blend (4 s) and the
#: attitude trim's ramp (8 s) of `control.faulted` (project choice: the hold covers both).
HOLD_S = 12.0
#: σ's largest rate back to 1 after the hold, 1/s (project choice: from σ = 0.6 in 8 s at best).
RETURN_RATE = 0.05
#: Largest tangential acceleration of the reference until it is back on its schedule's
#: speed, m/s² (project choice: a third of the transport profile's peak, 0.3 m/s²).
RETURN_ACC_MPS2 = 0.1
#: Planned speed below which nothing is held, m/s.
MIN_SPEED_MPS = 0.1
#: Longest warp planned, s (then σ steps to 1; the shipped transports return within
#: ~150 s: (1 − σ) |p'| / RETURN_ACC_MPS2 at cruise speed).
MAX_WARP_S = 400.0


class WarpState(NamedTuple):
    """The planned time warp (module docstring): off until ``on[0]``; entry k is the
    control step at t0 + k·dt; after the last entry τ = t − delay[0]."""

    on: np.ndarray  # (1,) bool
    t0: np.ndarray  # (1,) s
    dt: float
    tau: np.ndarray  # (K,) s
    sig: np.ndarray  # (K,)
    sigd: np.ndarray  # (K,) 1/s
    delay: np.ndarray  # (1,) s

    @staticmethod
    def none() -> "WarpState":
        return WarpState(np.zeros(1, dtype=np.bool_), np.zeros(1), 1.0, np.zeros(1), np.ones(1), np.zeros(1), np.zeros(1))


@njit
def warp_time(ws, t):
    """(τ, σ, σ̇) at time t: (t, 1, 0) while the warp is off or before it starts."""
    if not ws.on[0] or t < ws.t0[0] - 0.5 * ws.dt:
        return t, 1.0, 0.0
    k = int(math.floor((t - ws.t0[0]) / ws.dt + 0.5))
    if k < ws.tau.shape[0]:
        return ws.tau[k], ws.sig[k], ws.sigd[k]
    return t - ws.delay[0], 1.0, 0.0


@njit
def warp_desired(des, sig, sigd):
    """Scale a desired state sampled at τ (des (6, 3): pos, vel, acc, euler, euler_rate,
    euler_acc) to the warped time, in place; nothing at σ = 1, σ̇ = 0."""
    if sig == 1.0 and sigd == 0.0:
        return
    s2 = sig * sig
    for r in (1, 4):
        for j in range(3):
            d = des[r, j]
            des[r, j] = d * sig
            des[r + 1, j] = des[r + 1, j] * s2 + d * sigd


def plan_time_warp(sample_into, kind: int, params: np.ndarray, t0: float, tau0: float, sig0: float, dt: float) -> WarpState:
    """The warp from detection at t0, starting at τ = tau0 with rate sig0 (a warp that
    was already running goes on from where it is). `sample_into(kind, params, τ, out)`
    samples the scenario's trajectory (`control.trajectory.sample_into`)."""
    out = np.zeros((6, 3))
    n_max = int(math.ceil(MAX_WARP_S / dt))
    tau_l, sig_l, sigd_l = [], [], []
    tau, sig = float(tau0), float(sig0)
    v_held = math.nan  # the warped speed the hold keeps (set once the plan moves)

    def speed_at(x: float) -> tuple[float, float]:
        sample_into(kind, params, x, out)
        v, a = out[1], out[2]
        sp = math.sqrt(float(v @ v))
        return sp, (float(a @ v) / sp if sp > MIN_SPEED_MPS else 0.0)

    speed, a_t = speed_at(tau)
    for k in range(n_max):
        held = k * dt < HOLD_S
        if not held and sig >= 1.0:
            break
        moving = speed > MIN_SPEED_MPS
        if held:  # σ̇ = −a_t σ²/|p'| while speeding up: zero tangential acceleration
            sigd = min(0.0, -a_t * sig * sig / speed) if moving else 0.0
            if moving and math.isnan(v_held):
                v_held = sig * speed
        else:
            sigd = min(RETURN_RATE, (RETURN_ACC_MPS2 - a_t * sig * sig) / speed) if moving else RETURN_RATE
        tau_l.append(tau)
        sig_l.append(sig)
        sigd_l.append(sigd)
        tau += sig * dt
        speed, a_t = speed_at(tau)
        if held and not math.isnan(v_held) and speed > MIN_SPEED_MPS:
            sig = min(sig, v_held / speed)  # the held speed exactly (Euler would drift)
        else:
            sig = min(1.0, sig + sigd * dt)
    count = len(tau_l)
    t_end = t0 + count * dt
    return WarpState(np.ones(1, dtype=np.bool_), np.array([float(t0)]), float(dt), np.array(tau_l), np.array(sig_l), np.array(sigd_l),
                     np.array([t_end - tau]))  # fmt: skip
