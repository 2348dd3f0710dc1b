"""Applying a scenario's faults to a running `Simulation` (issue 18; the events are
parsed and checked in `multilift_mj.faults`).

Every fault is two events at control-step boundaries, before that step's `mj_step1`, so
both loops apply it at the same step (the compiled loop returns `CODE_EVENT` there):

* the *physical* event, at the first step at or after `t_s`: a cable that breaks or is
  released stops transmitting force at once — its tendon's stiffness is set to 0 in
  the model and the force hook's `active` entry is cleared (no damping, tension reads
  exactly 0) — and is hidden in the live model; a lost helicopter starts to peel away
  (`control.faulted.EscapeState`); a degraded helicopter's thrust actuator is limited to
  `factor × HELI_MAX_THRUST_N`;
* the *detection* event, `detection_delay_s` later (the same step when 0): the
  controller learns of it. The allocator is rebuilt over the cables still in service
  (`control.faulted.ReducedAllocator`), with each one's tension bound (a degraded
  helicopter's: `faults.usable_tension_N`), separation rows over the remaining pairs (the
  formation re-spaces), and the commanded cable angle set by `post_fault_cable_angle`; a
  helicopter whose cable broke starts to peel away; the remaining helicopters' references
  blend from the old formation to the new over `control.faulted.FORMATION_BLEND_S`
  (except under the line-support rule, whose formation stays in place).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from multilift_mj import frames
from multilift_mj.constants import GRAVITY
from multilift_mj.control.allocation import CableForceAllocator
from multilift_mj.control.cone import ConeAllocator
from multilift_mj.control.faulted import TRIM_RAMP_S, LineSupport, PullFloor, ReducedAllocator, TrimmedTrajectory, held_tension, level_pulls, line_allocate
from multilift_mj.control.formation import cable_geometry
from multilift_mj.control.speed_hold import WarpState, plan_time_warp, warp_time
from multilift_mj.control.trajectory import KIND_HOVER, sample_into
from multilift_mj.faults import HELI_MAX_THRUST_N, Fault, usable_tension_N
from multilift_mj.run.assembly import allocator_settings

if TYPE_CHECKING:
    from multilift_mj.run.simulation import Simulation

#: Ratio of the measured peak cable tension to the allocator's hover tension that the
#: post-fault cable angle is chosen for: issue 18 measured five helicopters on the
#: 9500 kg transport peaking at 1.16 × (37°) and 1.17 × (30°) the hover share in
#: turbulence; 1.25 keeps a margin on top (the measured tension overshoots the
#: allocator's bound).
PEAK_TO_HOVER_TENSION = 1.25
#: Smallest cable angle the rule may command, deg (below it the cables lose the
#: horizontal authority that holds the payload's position and yaw).
MIN_FAULT_CABLE_ANGLE_DEG = 20.0
#: The attitude trim (`balancing_trim`) keeps every cable's hover pull at least this, N:
#: room for the closed loop above the lower bound (project choice; the pull of a cable
#: that hangs on the trim moves ~1.4 N per newton of horizontal force command on the
#: 2000 kg hover).
TRIM_PULL_N = 2000.0
#: A support left on a line (`FaultRunner._line_rule`): the held cable's vertical pull,
#: as a fraction of the weight's share per cable before the fault (W/N), ramped (1 − cos)
#: from HOLD_START to HOLD_SHARE over HOLD_RAMP_S from detection. Project choices,
#: measured on fault_cable_break_4heli (2000 kg, 10 m/s turbulent wind; README):
#: HOLD_SHARE = 0.5 holds 2.45 kN of pull along the payload's down axis (3.3 kN of tension
#: at the trimmed body-frame cable angle, ≈ 41.5°), 16 σ above slack for the
#: σ = 0.2 kN between measured and commanded tension in that hover, for a trim of 4.5°
#: (1.0, the pull it had, trimmed 9.6° and swung to 12°, recovering no sooner); it
#: starts at 0.2 (1 kN: the two line cables swing 1.6 m sideways at detection to balance
#: its horizontal pull, instead of 8 m at the full share), its helicopter moving
#: 0.5 m in along its cable; the ramp is slow against the helicopters' ~0.5 s.
HOLD_SHARE = 0.5
HOLD_START = 0.2
HOLD_RAMP_S = 8.0
#: Fixed-point passes of trim → trimmed cable angles → held direction → trim (the
#: coupling is weak: three passes settle it to < 1e-6 rad).
HOLD_TRIM_ITERATIONS = 3
#: The first trim's pulls sit this fraction above T_min.
FIRST_TRIM_MARGIN = 0.05
#: The allocator's lower tension bound after a fault, N (project choice, below the
#: scenario's control.tension_min_N): the cable a lost corner leaves hanging on the
#: payload's tilt must reach an answer with a small first step of the trim.
FAULT_TENSION_MIN_N = 300.0
#: Added to control.min_separation_m in the allocator after a fault, m (project choice:
#: the separation rows hold the *predicted* positions, and the re-spaced formation sat
#: 0.2 m inside them in turbulence, where the nominal ones keep clear of the bound).
FAULT_SEPARATION_MARGIN_M = 1.5


@dataclass
class FaultRecord:
    """One fault as it happened: the times its events were applied (s; nan = not yet)."""

    fault: Fault
    t_applied: float = math.nan
    t_detected: float = math.nan
    #: The lag of the reference behind the scenario's schedule once back on its speed, as
    #: the speed rule planned it at this detection (`control.speed_hold`), s.
    schedule_delay_s: float = 0.0
    #: What this fault's detection set, recorded then (a later fault changes the runner's):
    #: the commanded cable angle, deg, and the attitude trim (roll, pitch, yaw), deg.
    cable_angle_deg: float = math.nan
    trim_deg: tuple[float, ...] | None = None


@dataclass(order=True)
class _Event:
    step: int
    order: int
    action: str = field(compare=False)  # "apply" or "detect" fault k
    k: int = field(compare=False, default=0)


def _step_of(t_s: float, dt: float) -> int:
    return int(math.ceil(t_s / dt - 1e-9))


def hover_wrench(weight_N: float, trim: np.ndarray, aero_body: np.ndarray) -> np.ndarray:
    """(6,) the wrench the cables must supply in a steady hover at attitude trim (roll,
    pitch, 0) rad: the weight's body components, less the aero force and moment
    aero_body (6,) FRD (taken at the level attitude)."""
    f_body = frames.euler_to_dcm_one(trim).T @ np.array([0.0, 0.0, -weight_N])
    return np.concatenate([f_body, np.zeros(3)]) - aero_body


def _hover(allocator, wrench: np.ndarray, alpha_rad: float):
    """The allocator's answer to a steady hover wrench (6,)."""
    res = None
    for _ in range(3):  # let the separation linearisation settle (as `assembly.equilibrium`)
        res = allocator.allocate(wrench, alpha_rad)
    return res


def _score(res, bounds_N: np.ndarray) -> float:
    """max_i PEAK_TO_HOVER_TENSION·T_i / bound_i of a hover answer (inf without one); ≤ 1 meets the rule."""
    return float(np.max(res.tensions * PEAK_TO_HOVER_TENSION / bounds_N)) if res.feasible else math.inf


def balancing_trim(attachments: np.ndarray, weight_N: float, alpha_rad: float | np.ndarray, bounds_N: np.ndarray, pull_min_N: float,
                   aero_body: np.ndarray, peak: float = 1.0) -> np.ndarray | None:  # fmt: skip
    """The smallest payload tilt (roll, pitch, 0) rad at which the remaining cables can
    hold the payload within the rule, or None when no tilt can.

    Why a tilt: horizontal cable forces at the common attachment height h above the CG
    make no roll or pitch moment without a net horizontal force, so in a level hover the
    vertical pulls V_i alone balance the weight about the CG. After a fault that may have
    no answer within the bounds — the CG on the line through two points with a third off
    it (a corner of four lost: the third must pull 0), or a lopsided support (a corner of
    six lost: two cables at capacity). Tilted by (φ, θ), the weight has body components
    W (u, −v) with u = sinθ, v = sinφ cosθ, and the moment balance of the pulls becomes
    Σ x_i V_i = h f_x + m_y, Σ y_i V_i = h f_y − m_x, Σ V_i = −f_z (f, m: the wrench
    `hover_wrench`, aero included). The LP finds the smallest max(|u|, |v|) with every
    pull in [pull_min_N, bound_i cos α / peak] (cables near their commanded angle α); the
    tilt follows from (u, v)."""
    from scipy.optimize import linprog

    g = np.asarray(attachments, dtype=float)
    m = g.shape[0]
    h = float(-np.mean(g[:, 2]))
    fa, ma = aero_body[:3], aero_body[3:]
    # variables: V (m), u, v, t; the aero force and moment are opposed by the cables
    cost = np.zeros(m + 3)
    cost[-1] = 1.0
    A_eq = np.zeros((3, m + 3))
    A_eq[0, :m] = 1.0
    A_eq[1, :m], A_eq[1, m] = g[:, 0], -h * weight_N
    A_eq[2, :m], A_eq[2, m + 1] = g[:, 1], h * weight_N
    b_eq = np.array([weight_N + fa[2], -h * fa[0] - ma[1], -h * fa[1] + ma[0]])
    A_ub = np.zeros((4, m + 3))
    for r, (j, sign) in enumerate(((m, 1.0), (m, -1.0), (m + 1, 1.0), (m + 1, -1.0))):
        A_ub[r, j], A_ub[r, -1] = sign, -1.0
    cos_a = np.broadcast_to(np.cos(alpha_rad), (m,))  # one angle, or one per cable
    bounds = [(pull_min_N, b * ca / peak) for b, ca in zip(bounds_N, cos_a)] + [(-0.5, 0.5), (-0.5, 0.5), (0.0, None)]
    if any(b[0] > b[1] for b in bounds[:m]):
        return None
    sol = linprog(cost, A_ub=A_ub, b_ub=np.zeros(4), A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    if sol.status != 0:
        return None
    u, v = sol.x[m], sol.x[m + 1]
    if max(abs(u), abs(v)) < 1e-7:  # level (round-off of the LP)
        return np.zeros(3)
    theta = math.asin(u)
    return np.array([math.asin(v / math.cos(theta)), theta, 0.0])


def pendulum_trim(line: LineSupport, weight_N: float, aero_body: np.ndarray) -> np.ndarray | None:
    """The payload's attitude (roll, pitch, 0) rad at which it hangs in equilibrium from a
    support left on a line (`LineSupport`, its held tension after the ramp), tilted about
    the line alone; None when no tilt up to 60° does.

    Hanging from the two cables of the line the container is a pendulum about it (its CG
    h below the line); the held cable lifts its corner and the weight's body component
    across the line balances it: in a still hover sin φ = c·V / (h·W) (c the held
    attachment's distance from the line, V its vertical pull). Solved here with the aero
    load: the tilt s (the weight's body-horizontal component / W, across the line) at
    which the line rule's answer to the hover wrench `hover_wrench` makes its moment
    about the line as well (the one component the rule leaves to the pendulum)."""
    from scipy.optimize import brentq

    from multilift_mj.geometry import geometry_matrix

    g = line.g
    e = g[line.idx[1], :2] - g[line.idx[0], :2]
    e = e / np.linalg.norm(e)
    n = np.array([-e[1], e[0]])
    G = geometry_matrix(g)
    clock = float(line.clock[0])
    line.clock[0] = line.t0[0] + line.ramp_s[0]  # after the ramp

    def euler(s: float) -> np.ndarray:
        theta = math.asin(-s * n[0])
        return np.array([math.asin(s * n[1] / math.cos(theta)), theta, 0.0])

    def residual(s: float) -> float:
        w = hover_wrench(weight_N, euler(s), aero_body)
        F = np.zeros((3, 3))
        line_allocate(line, w, F)
        return float((w - G @ F.reshape(-1))[3:5] @ e)

    lim = math.sin(math.radians(60.0))
    try:
        if residual(-lim) * residual(lim) > 0.0:
            return None
        return euler(brentq(residual, -lim, lim, xtol=1e-12))
    finally:
        line.clock[0] = clock


def trimmed_cable_angles(attachments: np.ndarray, alpha_rad: np.ndarray, trim: np.ndarray) -> np.ndarray:
    """(M,) rad the cable angles in the body frame of a payload trimmed by `trim` (roll,
    pitch, 0) rad that keep each cable's direction in the world as it was level, at
    angle alpha_rad (M,) in the vertical plane of its attachment's azimuth: the allocator
    asks for its cable angle in the body frame, and the formation is placed around the
    desired (trimmed) pose, so an untrimmed angle would swing the whole formation by
    the trim (50 m cables × 10° = 9 m). The azimuths follow freely (the allocator
    takes them from its last answer)."""
    g = np.asarray(attachments, dtype=float)
    a = np.asarray(alpha_rad, dtype=float)
    beta = np.arctan2(g[:, 1], g[:, 0])
    d = np.column_stack([np.sin(a) * np.cos(beta), np.sin(a) * np.sin(beta), -np.cos(a)])
    d_body = d @ frames.euler_to_dcm_one(np.asarray(trim, dtype=float))  # rows Rᵀ d_i
    return np.arccos(np.clip(-d_body[:, 2], -1.0, 1.0))


def post_fault_cable_angle(make, attachments: np.ndarray, alpha_deg: float, weight_N: float, bounds_N: np.ndarray,
                           tension_min_N: float, aero_body: np.ndarray, offsets_rad: np.ndarray | float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:  # fmt: skip
    """The rule for the commanded cable angle after a fault, deg, and the payload's
    attitude trim at it (`balancing_trim`), (angle, first trim, trim):

    * the angle: the largest ≤ the scenario's, in whole degrees down to
      `MIN_FAULT_CABLE_ANGLE_DEG`, at which the new allocator's hover answer at the trim
      keeps every cable at or below its bound / `PEAK_TO_HOVER_TENSION`, each pull at
      least `TRIM_PULL_N` (the best angle tried when none does);
    * the trim: the smallest tilt that allows that;
    * the first trim: the smallest tilt with any answer at the scenario's angle (pulls
      ≥ T_min, tensions within the bounds): at detection the angle steps to the rule's
      and the trim to the first, which ramps on to the trim over
      `control.faulted.TRIM_RAMP_S` — a step of the whole trim swings the payload about
      its support line and slackens the cable that hangs on the trim.

    `make()` builds a fresh allocator of the remaining cables (attachments (M, 3)), lower
    bound tension_min_N; bounds_N (M,) their upper bounds, N; aero_body (6,) the
    container's aero load now (FRD, level); offsets_rad (M,) each cable's angle less the
    scenario's (a formation layout's per-cable angles), kept as the angle moves."""
    angle, best = alpha_deg, None
    for angle in np.arange(alpha_deg, MIN_FAULT_CABLE_ANGLE_DEG - 1e-9, -1.0):
        a = math.radians(angle) + np.asarray(offsets_rad, dtype=float)
        trim = balancing_trim(attachments, weight_N, a, bounds_N, max(TRIM_PULL_N, tension_min_N), aero_body, PEAK_TO_HOVER_TENSION)
        if trim is None:
            continue
        score = _score(_hover(make(), hover_wrench(weight_N, trim, aero_body), a), bounds_N)
        if best is None or score < best[2]:
            best = (float(angle), trim, score)
        if score <= 1.0:
            break
    if best is None:  # no tilt helps: level, at the scenario's angle (the allocator falls back)
        return alpha_deg, np.zeros(3), np.zeros(3)
    angle, trim, _ = best
    first = balancing_trim(attachments, weight_N, math.radians(alpha_deg) + np.asarray(offsets_rad, dtype=float), bounds_N, tension_min_N * (1.0 + FIRST_TRIM_MARGIN), aero_body)
    return angle, (trim if first is None else first), trim


class FaultRunner:
    """The scenario's fault events for one Simulation, applied by step (module docstring)."""

    def __init__(self, sim: "Simulation") -> None:
        self.sim = sim
        # What the faults change in the simulation, to put back (`undo`).
        self._model_saved: list[tuple[np.ndarray, tuple, np.ndarray]] = []
        self._sim_saved = (sim.allocator, sim.alpha, sim.trajectory)
        self._plan()

    def _plan(self) -> None:
        sim = self.sim
        self.records = [FaultRecord(f) for f in sim.sc.faults]
        dt = sim.dt_c
        events = []
        for k, f in enumerate(sim.sc.faults):
            events.append(_Event(_step_of(f.t_s, dt), 2 * k, "apply", k))
            events.append(_Event(_step_of(f.t_s + f.detection_delay_s, dt), 2 * k + 1, "detect", k))
        self.events = sorted(events)
        n = sim.n
        #: What the controller knows: cables in service, each one's tension bound (N).
        self.known_active = np.ones(n, dtype=bool)
        self.bounds_N = np.full(n, float(sim.sc.control.tension_max_N))
        self.cable_angle_deg = float(sim.sc.cable.angle_deg)
        self.trim_rad = np.zeros(3)
        #: The cable (0-based, of the whole team) the line-support rule holds, or None.
        self._held_cable: int | None = None
        self._aero = np.zeros(6)

    @property
    def next_step(self) -> int:
        """The step of the next event (a large number when none is left)."""
        return self.events[0].step if self.events else 1 << 62

    def apply_due(self, step: int) -> bool:
        """Apply every event due at `step` (before its mj_step1); whether any was."""
        applied = False
        while self.events and self.events[0].step <= step:
            ev = self.events.pop(0)
            (self._detect if ev.action == "detect" else self._apply)(ev.k)
            applied = True
        return applied

    def undo(self) -> None:
        """Put the model and the simulation's parts back as they were before any fault and
        plan the events afresh (a simulation that is run again from its start)."""
        sim = self.sim
        for arr, where, value in reversed(self._model_saved):
            arr[where] = value
        self._model_saved.clear()
        sim.hook.active[:] = True
        sim.escape.on[:] = False
        sim.escape.blend[:] = False
        sim.attitude_trim.on[0] = False
        sim.time_warp = WarpState.none()
        sim.line_support.on[0] = False
        sim.allocator, sim.alpha, sim.trajectory = self._sim_saved
        self._plan()

    def _set_model(self, arr: np.ndarray, where, value) -> None:
        self._model_saved.append((arr, where, np.array(arr[where], copy=True)))
        arr[where] = value

    # --- the physics ----------------------------------------------------------------
    def _apply(self, k: int) -> None:
        sim, rec = self.sim, self.records[k]
        f, i = rec.fault, rec.fault.index
        m, idx = sim.model, sim.idx
        rec.t_applied = float(sim.data.time)
        if f.removes_cable:
            cid = int(idx.cable[i])
            self._set_model(m.tendon_stiffness, cid, 0.0)
            self._set_model(m.tendon_damping, cid, 0.0)
            self._set_model(m.tendon_rgba, (cid, 3), 0.0)
            sim.hook.active[i] = False
        if f.kind == "helicopter_loss":  # the vehicle itself leaves, whatever the team knows
            self._escape(i)
        if f.kind == "thrust_degradation":
            a = int(idx.thrust_act[i])
            self._set_model(m.actuator_ctrllimited, a, 1)
            self._set_model(m.actuator_ctrlrange, a, [0.0, f.factor * HELI_MAX_THRUST_N])

    def _escape(self, i: int) -> None:
        sim = self.sim
        if sim.escape.on[i]:
            return
        pos, _, _, _, _, heli_pos, _ = sim.observe_state()
        t = float(sim.data.time)
        sim.escape.start(i, t, heli_pos[i], pos, sim.trajectory.sample(t).pos)

    # --- the controller ---------------------------------------------------------------
    def _detect(self, k: int) -> None:
        sim, rec = self.sim, self.records[k]
        f, i = rec.fault, rec.fault.index
        rec.t_detected = float(sim.data.time)
        if f.removes_cable:
            self.known_active[i] = False
            self._escape(i)
        else:
            self.bounds_N[i] = min(self.bounds_N[i], usable_tension_N(f.factor, sim.sc.control.tension_max_N))
        self._reallocate()
        rec.cable_angle_deg = float(self.cable_angle_deg)
        rec.trim_deg = tuple(float(x) for x in np.degrees(self.trim_rad))
        if not sim.line_support.on[0]:  # the formation re-spaces (angle, trim, azimuths): blend to it
            sim.escape.blend[0] = True
        self._hold_speed(rec)
        if sim.ground is not None:  # the ground phases' shares over the cables left, or the lift aborted
            sim.ground.after_fault(self, rec)

    def _hold_speed(self, rec: FaultRecord) -> None:
        """The speed rule (`control.speed_hold`): from this detection the reference does
        not speed up while the team re-forms (a warp already running goes on from where it
        is); nothing for a hover."""
        sim = self.sim
        if sim.trajectory.kind == KIND_HOVER:
            return
        t = float(sim.data.time)
        tau, sig, _ = warp_time(sim.time_warp, t)
        sampler = sample_into if sim.ground is None else sim.trajectory.warp_sampler()  # a ground mission's own profile
        ws = sim.time_warp = plan_time_warp(sampler, int(sim.trajectory.kind), sim.trajectory.params, t, tau, sig, sim.dt_c)
        if not isinstance(sim.trajectory, TrimmedTrajectory):
            sim.trajectory = TrimmedTrajectory(sim.trajectory, sim.attitude_trim)
        sim.trajectory.warp = ws
        rec.schedule_delay_s = float(ws.delay[0])

    def _reallocate(self) -> None:
        """The allocator over the cables in service, the cable angle by the rule."""
        sim = self.sim
        keep = np.flatnonzero(self.known_active)
        g = sim.g[keep]
        t_max = float(sim.sc.control.tension_max_N)
        bounds = self.bounds_N[keep]
        scale = None if np.all(bounds >= t_max) else bounds / t_max
        base = allocator_settings(sim.sc)
        settings = dataclasses.replace(base, tension_min_N=min(FAULT_TENSION_MIN_N, base.tension_min_N),
                                       min_separation_m=base.min_separation_m + (FAULT_SEPARATION_MARGIN_M if base.min_separation_m > 0 else 0.0))  # fmt: skip

        def make():
            return ConeAllocator(g, settings, tension_scale=scale) if sim.li2014 else CableForceAllocator(g, settings, scale)

        weight = sim.mass * GRAVITY
        aero = self._aero = self._aero_now()
        alpha_sc = math.radians(float(sim.sc.cable.angle_deg))
        alpha0 = np.asarray(self._sim_saved[1], dtype=float) * np.ones(sim.n)  # the layout's angles (N,)
        line = self._line_rule(keep, g, alpha0[keep], bounds, settings.tension_min_N, weight, aero, float(base.tension_min_N))
        if line is not None:
            self.cable_angle_deg, (line_angles, trim) = float(sim.sc.cable.angle_deg), line
            first, floor, ramp = trim, None, 0.0
        else:
            self.cable_angle_deg, first, trim = post_fault_cable_angle(make, g, float(sim.sc.cable.angle_deg), weight, bounds, settings.tension_min_N, aero,
                                                                       alpha0[keep] - alpha_sc)  # fmt: skip
            floor, ramp = (PullFloor(g, settings.tension_min_N) if keep.size == 3 else None), TRIM_RAMP_S
        # Every cable's angle moves by the rule's change (a layout keeps its staggering);
        # on a line support, by the trim's tilt (`trimmed_cable_angles`).
        sim.alpha = alpha0 + (math.radians(self.cable_angle_deg) - alpha_sc)
        if line is not None:
            sim.alpha[keep] = line_angles
        held = sim.line_support if line is not None else None
        sim.allocator = ReducedAllocator(make(), keep, sim.n, floor, held)
        self.make_allocator = lambda: ReducedAllocator(make(), keep, sim.n, floor, held)  # a fresh one (the ground phases' shares)
        self.trim_rad = trim
        self._start_trim(first, trim, ramp)
        self._reseed_formation_rates(lambda: ReducedAllocator(make(), np.arange(keep.size), keep.size, floor, held), hover_wrench(weight, first, aero), keep)

    def _line_rule(self, keep: np.ndarray, g: np.ndarray, alpha: np.ndarray, bounds: np.ndarray, t_min: float, weight: float, aero: np.ndarray,
                   level_min_N: float) -> tuple[np.ndarray, np.ndarray] | None:  # fmt: skip
        """The rule for a support left on a line (`control.faulted.LineSupport`): with three
        cables whose still, level hover leaves one of them below the scenario's lower
        tension bound `level_min_N` (the CG on or near the line of the other two), that
        cable's force is held: its vertical pull ramped from `HOLD_START` to `HOLD_SHARE` ×
        the weight / N (N the team's size before any fault) over `HOLD_RAMP_S`, along its
        commanded direction, and the payload trimmed about the line by statics
        (`pendulum_trim`), the cable angles compensated for the trim. Turns
        `sim.line_support` on and returns (the cable angles (3,) rad, the trim), or None (off).
        The trim steps in at detection (the cable angles are those of the trim: a ramp of
        it would swing the formation by the difference)."""
        sim = self.sim
        ls = sim.line_support
        now = float(sim.data.time)
        # a later fault that keeps the same held cable continues from its tension now
        held_now = held_tension(ls, now) if ls.on[0] else None
        ls.on[0] = False
        if g.shape[0] != 3:
            self._held_cable = None
            return None
        held = int(np.argmin(level_pulls(g, weight)))
        if level_pulls(g, weight)[held] >= level_min_N:
            self._held_cable = None
            return None
        same = held_now is not None and self._held_cable == int(keep[held])
        self._held_cable = int(keep[held])
        share = weight / sim.n
        lims = np.column_stack([np.full(3, t_min), bounds])
        trim = np.zeros(3)
        for _ in range(HOLD_TRIM_ITERATIONS):  # the angles follow the trim, the held direction the angles
            a = trimmed_cable_angles(g, alpha, trim)
            start = held_now if same else HOLD_START * share / math.cos(a[held])
            ls.set(g, held, a, lims, (start, HOLD_SHARE * share / math.cos(a[held])), now, HOLD_RAMP_S)
            trim = pendulum_trim(ls, weight, aero)
            if trim is None:
                ls.on[0] = False
                return None
        return a, trim

    def _aero_now(self) -> np.ndarray:
        """(6,) FRD the container's aero load at the desired velocity in the mean wind,
        level at the desired heading (zeros without aero)."""
        sim = self.sim
        if sim.aero is None:
            return np.zeros(6)
        des = sim.trajectory.sample(float(sim.data.time))
        R = frames.euler_to_dcm_one(np.array([0.0, 0.0, des.euler[2]]))
        F, M = sim.aero.force_moment_body(R.T @ (des.vel - sim.wind.mean_ned))
        return np.concatenate([F, M])

    def _start_trim(self, first: np.ndarray, trim: np.ndarray, ramp_s: float) -> None:
        """Step the desired attitude's trim to `first`, then ramp it to `trim` over ramp_s."""
        sim = self.sim
        if not sim.attitude_trim.on[0] and not np.any(trim) and not np.any(first):
            return
        ts = sim.attitude_trim = sim.attitude_trim._replace(ramp_s=float(ramp_s))
        if isinstance(sim.trajectory, TrimmedTrajectory):
            sim.trajectory.trim = ts
        ts.start[:] = first
        ts.target[:] = trim
        ts.t0[0] = float(sim.data.time)
        ts.on[0] = True
        if not isinstance(sim.trajectory, TrimmedTrajectory):
            sim.trajectory = TrimmedTrajectory(sim.trajectory, ts)

    def _reseed_formation_rates(self, make, wrench: np.ndarray, keep: np.ndarray) -> None:
        """Start the formation-rate derivative from the new allocator's hover geometry, so
        that the jump of the allocation at a fault is not differentiated into a kick of
        the helicopters (rates restart from zero)."""
        sim = self.sim
        if sim.rcg_diff is None or not sim.rcg_diff.started[0]:
            return
        res = _hover(make(), wrench, (np.asarray(sim.alpha, dtype=float) * np.ones(sim.n))[keep])
        forces = np.zeros((sim.n, 3))
        forces[keep] = res.forces_body
        r_cg = cable_geometry(forces, sim.g, sim.cable_length_m, sim.k)[0]
        sim.rcg_diff.prev[:] = r_cg
        sim.rcg_diff.rate[:] = 0.0
        sim.rcg_diff.acc[:] = 0.0
