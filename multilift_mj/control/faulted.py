"""The control side of a fault (issue 18): allocation over the cables that are left, and
the reference of a helicopter that leaves the formation.

`ReducedAllocator` wraps an allocator (either design's) built on the attachment points
of the cables still in service, with their own tension bounds, and answers for all N
cables: a failed cable's force is exactly 0 and the others meet G·F = w on their own,
because the inner allocator *is* an (N − k)-cable allocator. So a fault at t = 0 gives
the same allocation as a scenario built with those cables from the start.

`EscapeState` / `escape_references`: a helicopter without its cable peels away from the
team: it keeps following the payload's desired motion, offset from where it was when it
left by `ESCAPE_OUT_M` outwards (horizontally, away from the payload) and `ESCAPE_UP_M`
up, reached along a smooth (1 − cos) ramp of `ESCAPE_RAMP_S`. The rows of the formation
references of such helicopters are replaced; the others are untouched (a no-op when no
helicopter left).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from multilift_mj.jit import njit

#: Where a helicopter that lost its cable goes, relative to where it was — project
#: choices: well clear of the remaining team (the team flies within L0 + |g| of the
#: payload; 40 m outwards and 30 m up put the escapee > 45 m from any of them on the
#: 50–65 m cables of the shipped scenarios), in 20 s (under 0.2 g of lateral acceleration).
ESCAPE_OUT_M = 40.0
ESCAPE_UP_M = 30.0
ESCAPE_RAMP_S = 20.0
#: Time over which the payload's attitude trim after a fault is brought in, s (project
#: choice: slow against the payload's swing about its support line, ~3.6 rad/s on the
#: 2000 kg hover, which a step of the trim excites; 0 = a step).
TRIM_RAMP_S = 8.0


class ReducedAllocator:
    """`inner`, an allocator over the cables `active_idx` (their attachment points, in
    that order), answering for all `n` cables (zeros for the others).

    `allocate(wrench, angle)` as the wrapped allocator's, with two guards for the edge of
    the bounds a fault can leave the team at (the fallbacks' least-squares answer ignores
    the cable angle: it swings the formation by tens of metres in one step, and it
    leaves the allocator's linearisation at that answer):

    * three cables: their vertical pulls are fixed by the wrench (`PullFloor`); where one
      would fall below the lower bound, the wrench's horizontal force is moved, least
      in norm, until it does not (priority to the vertical force and the moments);
    * a fallback all the same: the forces of the last answer that had one are repeated
      (status and `feasible` stay the fallback's: the top layer holds its integrators). `kernel_state()`, `soft` and
    `cable_angle_rad` are the wrapped allocator's (the compiled loop runs its kernels,
    which answer only inside the bounds, and scatters the answer with `active_idx`)."""

    def __init__(self, inner, active_idx: np.ndarray, n: int, floor: "PullFloor | None" = None) -> None:
        self.inner = inner
        self.floor = floor
        self.active_idx = np.ascontiguousarray(active_idx, dtype=np.int64)
        self.n_cables = int(n)
        self.soft = getattr(inner, "soft", inner)
        self._last_ok: np.ndarray | None = None

    @property
    def cable_angle_rad(self):
        return self.inner.cable_angle_rad

    def kernel_state(self):
        return self.inner.kernel_state()

    def reset(self) -> None:
        self.inner.reset()

    @property
    def python_solves(self) -> int:
        """The wrapped cone allocator's count of Python SQP solves (li2014)."""
        return self.inner.python_solves

    def allocate(self, wrench_body: np.ndarray, cable_angle_rad):
        """cable_angle_rad: one angle, or (N,) per cable (those of the cables left are used)."""
        a = np.asarray(cable_angle_rad, dtype=float)
        if a.ndim == 1 and a.shape[0] == self.n_cables:
            cable_angle_rad = a[self.active_idx]
        w = wrench_body if self.floor is None else self.floor.project(wrench_body)
        res = self.inner.allocate(w, cable_angle_rad)
        sub = res.forces_body
        if res.feasible:
            self._last_ok = sub.copy()
        elif self._last_ok is not None:
            sub = self._last_ok.copy()
        forces = np.zeros((self.n_cables, 3))
        forces[self.active_idx] = sub
        tensions = np.zeros(self.n_cables)
        tensions[self.active_idx] = np.sqrt(np.einsum("ij,ij->i", sub, sub))
        extra = {}
        if hasattr(res, "cable_angles_deg"):  # the cone design's per-cable angles
            angles = np.zeros(self.n_cables)
            angles[self.active_idx] = res.cable_angles_deg
            extra["cable_angles_deg"] = angles
        return dataclasses.replace(res, forces_body=forces, tensions=tensions, **extra)


class PullFloor:
    """Three cables' vertical pulls V (3,) under a wrench, and the least change of its
    horizontal force that keeps them at or above a floor.

    With the attachments (x_i, y_i, −h) at a common height h above the CG, the pulls
    V_i = −F_iz meet Σ V_i = −f_z, Σ x_i V_i = h f_x + m_y, Σ y_i V_i = h f_y − m_x
    whatever the horizontal cable forces are (`run.faults.balancing_trim`): for three
    cables that fixes them, V = A⁻¹ b(w). Wrenches whose pulls all reach the floor pass
    unchanged (so the compiled loop, whose allocation answers only those, agrees)."""

    def __init__(self, attachments: np.ndarray, floor_N: float) -> None:
        g = np.asarray(attachments, dtype=float)
        self.h = float(-np.mean(g[:, 2]))
        self.Ainv = np.linalg.inv(np.vstack([np.ones(3), g[:, 0], g[:, 1]]))
        self.floor = float(floor_N)
        # dV/d(f_x, f_y) (3, 2): b = (−f_z, h f_x + m_y, h f_y − m_x)
        self.B = self.Ainv[:, 1:] * self.h

    def pulls(self, w: np.ndarray) -> np.ndarray:
        return self.Ainv @ np.array([-w[2], self.h * w[0] + w[4], self.h * w[1] - w[3]])

    def project(self, wrench_body: np.ndarray) -> np.ndarray:
        w = np.array(wrench_body, dtype=float)
        V = self.pulls(w)
        if not np.all(np.isfinite(V)) or V.min() >= self.floor:
            return wrench_body
        target = self.floor * (1.0 + PULL_FLOOR_MARGIN)
        for _ in range(3):  # one violated pull at a time: min-norm step onto its floor
            i = int(np.argmin(V))
            if V[i] >= self.floor:
                break
            b = self.B[i]
            w[:2] += (target - V[i]) * b / (b @ b)
            V = self.pulls(w)
        return w


#: Where `PullFloor` puts a pull it lifts: this fraction above the floor (clear of the
#: allocator's bound, whose rows sit 1e-7·T_max inside it).
PULL_FLOOR_MARGIN = 1e-3


@njit
def scatter_forces(sub, idx, forces):
    """forces (N, 3) = 0 but rows idx (M,) = sub (M, 3)."""
    for i in range(forces.shape[0]):
        for j in range(3):
            forces[i, j] = 0.0
    for k in range(idx.shape[0]):
        for j in range(3):
            forces[idx[k], j] = sub[k, j]


class EscapeState(NamedTuple):
    """Helicopters that left the formation and where they go (module docstring)."""

    on: np.ndarray  # (N,) bool
    start_pos: np.ndarray  # (N, 3) NED, m: where it was when it left
    start_des: np.ndarray  # (N, 3) NED, m: the payload's desired position then
    offset: np.ndarray  # (N, 3) NED, m: outwards and up
    t0: np.ndarray  # (N,) s
    ramp_s: float

    @staticmethod
    def none(n: int) -> "EscapeState":
        return EscapeState(np.zeros(n, dtype=np.bool_), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), ESCAPE_RAMP_S)

    def start(self, i: int, t: float, heli_pos: np.ndarray, payload_pos: np.ndarray, des_pos: np.ndarray) -> None:
        """Helicopter i (0-based) leaves at time t from heli_pos (3,) NED."""
        out = np.asarray(heli_pos[:2], dtype=float) - np.asarray(payload_pos[:2], dtype=float)
        nrm = math.hypot(out[0], out[1])
        out = out / nrm if nrm > 1e-6 else np.array([1.0, 0.0])
        self.offset[i] = [ESCAPE_OUT_M * out[0], ESCAPE_OUT_M * out[1], -ESCAPE_UP_M]
        self.start_pos[i] = heli_pos
        self.start_des[i] = des_pos
        self.t0[i] = t
        self.on[i] = True


@njit
def escape_references(es, t, des_pos, des_vel, des_acc, ref_p, ref_v, ref_a):
    """Replace the reference rows (N, 3) NED of the helicopters that left (in place)."""
    for i in range(es.on.shape[0]):
        if not es.on[i]:
            continue
        tau = min(max(t - es.t0[i], 0.0), es.ramp_s)
        w = math.pi / es.ramp_s
        s = 0.5 * (1.0 - math.cos(w * tau))
        sd = 0.5 * w * math.sin(w * tau) if tau < es.ramp_s else 0.0
        sdd = 0.5 * w * w * math.cos(w * tau) if tau < es.ramp_s else 0.0
        for j in range(3):
            ref_p[i, j] = es.start_pos[i, j] + des_pos[j] - es.start_des[i, j] + s * es.offset[i, j]
            ref_v[i, j] = des_vel[j] + sd * es.offset[i, j]
            ref_a[i, j] = des_acc[j] + sdd * es.offset[i, j]


class TrimState(NamedTuple):
    """The desired attitude's trim after a fault (`run.faults.balancing_trim`): from
    `start` to `target` (3,) rad along a (1 − cos) ramp of `ramp_s` from `t0[0]`; off
    until `on[0]`."""

    on: np.ndarray  # (1,) bool
    start: np.ndarray  # (3,) rad
    target: np.ndarray  # (3,) rad
    t0: np.ndarray  # (1,) s
    ramp_s: float

    @staticmethod
    def none() -> "TrimState":
        return TrimState(np.zeros(1, dtype=np.bool_), np.zeros(3), np.zeros(3), np.zeros(1), TRIM_RAMP_S)


@njit
def trim_desired(des, ts, t):
    """Add the trim to a desired state's Euler rows (des (6, 3): pos, vel, acc, euler,
    euler_rate, euler_acc) in place; nothing while it is off (runs without one keep
    their numbers bit for bit)."""
    if not ts.on[0]:
        return
    if ts.ramp_s <= 0.0:  # a step
        for j in range(3):
            des[3, j] += ts.target[j]
        return
    tau = min(max(t - ts.t0[0], 0.0), ts.ramp_s)
    w = math.pi / ts.ramp_s
    s = 0.5 * (1.0 - math.cos(w * tau))
    sd = 0.5 * w * math.sin(w * tau) if tau < ts.ramp_s else 0.0
    sdd = 0.5 * w * w * math.cos(w * tau) if tau < ts.ramp_s else 0.0
    for j in range(3):
        d = ts.target[j] - ts.start[j]
        des[3, j] += ts.start[j] + s * d
        des[4, j] += sd * d
        des[5, j] += sdd * d


class TrimmedTrajectory:
    """`base` with the attitude trim of `trim` (a TrimState, read at every sample) added
    to its desired attitude. `kind` and `params` are the base's (the compiled loop
    samples those and adds the trim with `trim_desired`)."""

    def __init__(self, base, trim: TrimState) -> None:
        self.base, self.trim = base, trim
        self.kind, self.params, self.duration = base.kind, base.params, base.duration

    def sample(self, t: float):
        des = self.base.sample(t)
        rows = np.array([des.pos, des.vel, des.acc, des.euler, des.euler_rate, des.euler_acc])
        trim_desired(rows, self.trim, float(t))
        des.euler, des.euler_rate, des.euler_acc = rows[3].copy(), rows[4].copy(), rows[5].copy()
        return des
