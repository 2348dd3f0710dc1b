"""Recovery figures of a faulted run for summary.json (issue 18).

Per fault, over the window from the fault to the next fault (or the end of the run),
from the recorded samples: peak position and attitude errors, the time to return for
good within `RECOVERY_POS_M` and `RECOVERY_ATT_DEG` of the reference, the peak tension
of every cable still in service against its capacity, the least separation of the
helicopters still in the team (whole window, and from `RESPACE_S` after detection on),
and a `recovered` flag: not diverged, returned within both bounds, every tension within
its capacity from `SETTLE_S` after the fault on, separation at least
control.min_separation_m after re-spacing.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from multilift_mj import frames
from multilift_mj.faults import usable_tension_N

if TYPE_CHECKING:
    from multilift_mj.run.simulation import Simulation

#: The recovery bounds (issue 18): within 1 m and 2° of the reference.
RECOVERY_POS_M = 1.0
RECOVERY_ATT_DEG = 2.0
#: Time after detection granted for re-spacing before separation counts, s (project
#: choice: the formation moves at ≤ 5 m/s and settles in a few of the helicopters' 0.5 s).
RESPACE_S = 20.0
#: The tensions count against capacity from this long after the fault on, s: the load a
#: lost cable carried lands on the others as a step, and a step load on an elastic
#: cable overshoots to about twice the static increment before the cable damping and
#: the formation take it (the transient peak is reported too).
SETTLE_S = 10.0

#: Which design handles which fault kind (measured on the shipped fault scenarios, README
#: "Faults in flight"); written into every faulted run's summary.
DESIGN_HANDLES = {
    "anchored": "helicopter_loss: recovers for a corner or a mid-side helicopter of six (fault_heli_loss_6heli: "
    "helicopters 1, 3, 5 at 200 s, and helicopter 3 anywhere from 110 to 420 s with the speed rule, stability 0, back "
    "within 1 m and 2° in 1.2–2.5 s; two cables overshoot capacity for ~2 s right after the loss, within it from 10 s "
    "on); cable_break of a corner of four: recovers "
    "(fault_cable_break_4heli: cable 3 held, the container hangs from the line of cables 2 and 4, back within 1 m and "
    "2° 11.9 s after the break); thrust_degradation: at 0.9 of a helicopter's thrust stays within 1 m, 2° and every "
    "capacity throughout (fault_thrust_degradation_6heli); at 0.85 and 0.8 stable, one cable over capacity",
    "li2014": "thrust_degradation: recovers at 0.9 of a helicopter's thrust (fault_thrust_degradation_6heli: "
    "stability 0, every tension within capacity also in the transient, peak error 1.16 m and 2.6°); cable_break of a "
    "corner of four: does not diverge but does not return within 1 m and 2° (peak error 4.9 m and 14.6°; cable 3 "
    "goes slack again and again, 9–35 % of each 10 s); "
    "helicopter_loss of a corner of six: diverges (fault_heli_loss_6heli: attitude error above 45° 10 s after the loss)",
}


def _fin(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def recovery_time(t: np.ndarray, ok: np.ndarray, t0: float) -> float | None:
    """Time from t0 until `ok` holds at every later sample of (t, ok); None if the last does not."""
    if not len(ok) or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return 0.0 if not bad.size else max(0.0, float(t[bad[-1] + 1] - t0))  # the last sample is ok: bad[-1] + 1 exists


def fault_summaries(sim: "Simulation", ts: dict[str, np.ndarray], diverged: bool) -> list[dict[str, Any]]:
    """One dict per fault of `sim.faults` (module docstring)."""
    runner = sim.faults
    t = ts["t"]
    pos_err = np.linalg.norm(ts["payload_pos_des"] - ts["payload_pos"], axis=1)
    att_err = np.degrees(np.linalg.norm(frames.wrap_angle(ts["payload_euler_des"] - ts["payload_euler"]), axis=1))
    required = float(sim.sc.control.min_separation_m)
    t_max = float(sim.sc.control.tension_max_N)
    records = runner.records
    out = []
    for k, rec in enumerate(records):
        f = rec.fault
        entry: dict[str, Any] = {"t_s": f.t_s, "kind": f.kind, ("cable" if f.kind == "cable_break" else "helicopter"): f.index + 1,
                                 "label": f.label(), "t_applied_s": _fin(rec.t_applied), "t_detected_s": _fin(rec.t_detected)}  # fmt: skip
        if f.kind == "thrust_degradation":
            entry["factor"] = f.factor
        if f.detection_delay_s:
            entry["detection_delay_s"] = f.detection_delay_s
        if not math.isfinite(rec.t_applied):
            entry["recovered"] = False
            out.append(entry)
            continue
        t_end = min((r.t_applied for r in records[k + 1 :] if math.isfinite(r.t_applied)), default=math.inf)
        w = (t >= rec.t_applied) & (t < t_end) & np.isfinite(pos_err)
        tw = t[w]
        pe, ae = pos_err[w], att_err[w]
        ok = (pe <= RECOVERY_POS_M) & (ae <= RECOVERY_ATT_DEG)
        rt = recovery_time(tw, ok, rec.t_applied)
        active = ts["cable_active"][w]
        in_team = active[-1] if len(active) else np.zeros(sim.n, bool)
        bounds = np.full(sim.n, t_max)
        for r in records[: k + 1]:
            if r.fault.kind == "thrust_degradation":
                bounds[r.fault.index] = min(bounds[r.fault.index], usable_tension_N(r.fault.factor, t_max))
        tension = ts["tension"][w]
        peak = [(_fin(np.nanmax(tension[:, i])) if in_team[i] and len(tension) else None) for i in range(sim.n)]
        settled = tw >= rec.t_applied + SETTLE_S
        peak_settled = [(_fin(np.nanmax(tension[settled, i])) if in_team[i] and settled.any() else None) for i in range(sim.n)]
        hp = ts["heli_pos"][w]
        team = np.flatnonzero(in_team)
        seps = [np.linalg.norm(hp[:, i] - hp[:, j], axis=1) for a, i in enumerate(team) for j in team[a + 1 :]]
        sep = np.min(np.vstack(seps), axis=0) if seps else np.full(len(tw), np.nan)
        t_det = rec.t_detected if math.isfinite(rec.t_detected) else rec.t_applied
        late = tw >= t_det + RESPACE_S
        within = bool(settled.any()) and all(p is None or p <= b for p, b in zip(peak_settled, bounds))
        sep_after = _fin(np.nanmin(sep[late])) if late.any() else None
        entry.update(
            peak_pos_err_m=_fin(np.nanmax(pe)) if len(pe) else None,
            peak_att_err_deg=_fin(np.nanmax(ae)) if len(ae) else None,
            recovery_time_s=rt,
            recovery_bounds={"pos_m": RECOVERY_POS_M, "att_deg": RECOVERY_ATT_DEG},
            peak_tension_N=peak,
            peak_tension_settled_N=peak_settled,
            capacity_N=[float(b) if in_team[i] else None for i, b in enumerate(bounds)],
            transient_within_capacity=bool(all(p is None or p <= b for p, b in zip(peak, bounds))),
            tensions_within_capacity=bool(within),
            min_separation_m=_fin(np.nanmin(sep)) if np.isfinite(sep).any() else None,
            min_separation_after_respacing_m=sep_after,
            cable_angle_deg_after=runner.cable_angle_deg,
            attitude_trim_deg=[float(x) for x in np.degrees(runner.trim_rad)],
            schedule_delay_s=rec.schedule_delay_s,
        )
        entry["recovered"] = bool(not diverged and rt is not None and within and (required <= 0 or (sep_after is not None and sep_after >= required)))
        out.append(entry)
    return out
