"""The li2014 gain rule, measured: the linear analysis and the rocking-mode kicks.

`control.li2014_design` states the rule (helicopter crossover = the 4 rad/s command filters /
``control.li2014_bottom_separation``, payload crossover = that / ``li2014_top_separation``)
and its linear analysis; the payload's roll and pitch rocking modes are not in that
analysis (their realisation couples tensions and azimuths), so they are measured here in
the simulation: the scenario's payload and cables hovering with no wind, turbulence or
noise, the helicopters kicked 1 cm antiphase (front/rear pairs up/down for pitch,
left/right for roll), and the growth rate of the antiphase vertical tracking error read
off its RMS over 5–15 s and 45–55 s.

    multilift analyze li2014-rule [--scenario S] [--out DIR]
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from multilift_mj.config import Scenario, load_scenario
from multilift_mj.control.li2014_design import analyze, design_gains
from multilift_mj.studies._output import write_summary

#: The payload separations the study sweeps around the rule's value (the README's table).
TOP_SEPARATIONS = (4.0, 2.0, 1.5, 1.25, 1.0)
#: Kick size (m) and the two RMS windows (s) of `rocking_growth`.
KICK_M = 0.01
EARLY_S, LATE_S, WINDOW_S = 5.0, 45.0, 10.0


def calm_hover(sc: Scenario, **control: float) -> Scenario:
    """The scenario's team, payload and cables in a 60 s li2014 hover at its start point with
    no wind, turbulence or noise; `control` overrides `control.*` keys (e.g. the rule's)."""
    over = {"control.design": "li2014", "trajectory.kind": "hover", "noise.enabled": False, "wind.turbulence": False,
            "wind.speed_mps": 0.0, "sim.duration_s": LATE_S + WINDOW_S + 5.0}  # fmt: skip
    over.update({f"control.{k}": v for k, v in control.items()})
    return dataclasses.replace(sc, faults=type(sc.faults)()).replace(**over)


def _side(d: np.ndarray) -> np.ndarray:
    """±1 for the helicopters on either side of the mode's axis, 0 for those on it (offsets
    within 1e-6 of the largest: round-off, e.g. the six-point layout's x = ±4e-14 m)."""
    return np.where(np.abs(d) > 1e-6 * np.abs(d).max(), np.sign(d), 0.0)


def rocking_growth(sc: Scenario, axis: str) -> float:
    """Growth rate (1/s; < 0 decays) of the `axis` ("roll" or "pitch") rocking mode of the
    li2014 hover `sc` (`calm_hover`) after a 1 cm antiphase kick of the helicopters;
    +inf when the payload is lost before the late window ends."""
    from multilift_mj.run import Simulation

    if axis not in ("roll", "pitch"):
        raise ValueError(f"axis must be 'roll' or 'pitch', got {axis!r}")
    sim = Simulation(sc)
    q = sim.data.qpos
    col = 0 if axis == "pitch" else 1  # MuJoCo world x north, y west (frames): the lever of the mode
    side = _side(q[sim.heli_q[:, col]] - q[sim.heli_q[:, col]].mean())
    q[sim.heli_q[:, 2]] += KICK_M * side  # MuJoCo z up
    ts = sim.run().timeseries
    t = ts["t"]
    rel = _side(ts["heli_pos"][0, :, col] - ts["payload_pos"][0, col])
    w = rel / max(1.0, float(np.abs(rel).sum()))
    m = (ts["heli_pos"][:, :, 2] - ts["heli_pos_des"][:, :, 2]) @ w

    def rms(a: float) -> float:
        i = (t >= a) & (t < a + WINDOW_S)
        return float(np.sqrt(np.mean(m[i] ** 2))) if i.any() else math.nan

    late = rms(LATE_S)
    if not math.isfinite(late):  # the run stopped (stability check) before the late window: it grew
        return math.inf
    return math.log(late / rms(EARLY_S)) / (LATE_S - EARLY_S)


def rule_study(out_dir: Path, scenario: str = "transport_4heli") -> dict:
    """The rule's gains and linear analysis for `scenario`'s case, and the rocking growth
    rates at the rule's payload separation and around it; writes li2014_rule.json."""
    sc = load_scenario(scenario)
    k = sc.control
    gains = design_gains(k.li2014_bottom_separation, k.li2014_top_separation)
    lay = sc.formation_layout()
    case = dict(payload_mass_kg=sc.payload.mass_kg, n_cables=sc.helicopters.count, cable_angle_deg=float(np.degrees(lay.angles_rad.mean())),
                cable_length_m=sc.cable.length_m, cable_stiffness_N_per_m=sc.cable.stiffness_n_per_m(),
                cable_damping_Ns_per_m=sc.cable.damping(sc.payload.mass_kg), dt=sc.sim.control_dt_s)  # fmt: skip
    tops = sorted({*TOP_SEPARATIONS, k.li2014_top_separation}, reverse=True)
    rocking = {
        f"{top:g}": {ax: rocking_growth(calm_hover(sc, li2014_bottom_separation=k.li2014_bottom_separation, li2014_top_separation=top), ax)
                     for ax in ("roll", "pitch")}
        for top in tops
    }  # fmt: skip
    res = {
        "scenario": scenario,
        "rule": gains.rule,
        "li2014_bottom_separation": k.li2014_bottom_separation,
        "li2014_top_separation": k.li2014_top_separation,
        "analysis": analyze(gains, **case),
        "rocking_growth_per_s_by_top_separation": rocking,
        "note": "growth rate of the antiphase vertical tracking error after a 1 cm kick, noiseless hover; < 0 decays",
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    write_summary(out_dir / "li2014_rule.json", res)
    return res
