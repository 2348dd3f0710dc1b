"""The statements of the li2014 report's *Disagreements* section, generated from the study
document: every number comes from a computation the study performs
(`multilift_mj.studies.li2014_physics`, through ``doc["physics"]``), from the published or
our tables, from the study's error-budget runs (``doc["error_budget"]``), or from the runs
of ``--sensitivity`` (``doc["sensitivity"]``, when that folder
has been run); a statement no computation or run here measures says *hypothesis*.
"""

from __future__ import annotations

from typing import Any


def _k(x: float) -> str:
    return "0" if abs(x) < 50 else f"{x / 1000:+.1f}"


def _mix(t: dict[str, int] | None) -> str:
    return f"{t['stable']} stable / {t['slack']} slack / {t['lost']} lost" if t else "not run"


def _angle_statement(doc: dict[str, Any]) -> list[str]:
    ph = doc["physics"]
    rows = {int(r["cable_angle_deg"]): r for r in ph["stiffness"]}
    if 33 not in rows:
        return []
    r33, r_hi = rows[33], rows[max(rows)]
    ours = (
        "; ".join(f"{d} {_mix(per.get('33'))}" for d, per in ph.get("ours_by_column", {}).items())
        or "not run"
    )
    pub = _mix(ph.get("published_by_column", {}).get("33"))
    return [
        f"* **α = 33° (below α_g = {ph['alpha_g_deg']:.1f}°).** Published runs at 33°: {pub}; ours: {ours}. "
        "Computation `li2014_physics.stiffness_table` (static, tensions held at the hover trim, payload "
        "turned about its CG): "
        f"the cables' roll stiffness is {_k(r33['roll_world_fixed_Nm_per_rad'])} kN·m/rad with world-fixed "
        "cable directions "
        f"(restoring; pitch {_k(r33['pitch_world_fixed_Nm_per_rad'])}, and "
        f"{_k(r_hi['roll_world_fixed_Nm_per_rad'])} at "
        f"{r_hi['cable_angle_deg']:g}°) and {_k(r33['roll_body_fixed_Nm_per_rad'])} with body-fixed "
        "directions (the li2014 "
        "formation's: no passive moment at any angle); the vertex term W·h of a payload pivoting about the "
        "cable lines' vertex "
        f"{100 * r33['vertex_below_cg_m']:.1f} cm below the CG is {r33['vertex_term_Nm_per_rad'] / 1000:.2f} "
        "kN·m/rad. So neither "
        "reading of the cable directions makes the payload an inverted pendulum about its CG at 33°: the "
        "source's argument "
        "(Sec. 5.2.1, Fig. 5.7) is the vertex term alone. *Hypothesis* (not measured: the li2014 design "
        "flies the source's control laws with this project's gain rule, as the source gives no gains, "
        "nor every detail of its allocation): the source's losses at 33° come from its gains or from "
        "implementation details it does not print.",
    ]


def _alpha_g_statement(doc: dict[str, Any]) -> list[str]:
    ph = doc["physics"]
    rows = {int(r["cable_angle_deg"]): r for r in ph["stiffness"]}
    if 35 not in rows or 33 not in rows:
        return []
    cone = [r["cone_tension_and_azimuth_m"] for r in ph["stiffness"]]
    through = ph.get("published_alpha_g_stable_through_mps")
    return [
        "* **α = α_g.** Computation `li2014_physics.allocation_conditioning` (smallest singular value of "
        "the roll/pitch rows "
        "of the map from cable inputs to the payload wrench, m): with the directions on the radial lines "
        "and tensions only it "
        f"is {rows[33]['radial_tension_only_m']:.3f} m at 33°, {rows[35]['radial_tension_only_m']:.3f} m at "
        "35° (every cable line "
        f"through the CG: singular) and {rows[max(rows)]['radial_tension_only_m']:.3f} m at {max(rows)}°; on "
        "the cones with free "
        f"azimuth (eq 5.23, and this project's allocator) it is {min(cone):.3f}–{max(cone):.3f} m over "
        f"{min(rows)}–{max(rows)}°: no singularity at α_g. A singularity at α_g would predict trouble at "
        "35°; the published 35° "
        + (
            f"column is stable in every run up to {through:g} m/s (decoded mixes)."
            if through
            else "column has losses (decoded mixes)."
        ),
    ]


_BUDGET_LABELS = (
    ("default", "default"),
    ("noise_off", "command noise off"),
    ("turbulence_off", "turbulence off"),
)


def _by_wind(label: str, by_v: dict[str, float]) -> str:
    vs = sorted(by_v, key=float)
    lo, hi = vs[0], vs[-1]
    return f"{label} {by_v[lo]:.3f} → {by_v[hi]:.3f} m from {float(lo):g} to {float(hi):g} m/s"


def _study_budget_text(budget: dict[str, Any]) -> str:
    """The study's own error budget (`li2014._run_error_budget`), per design."""
    parts = []
    for design, b in budget.items():
        runs = [_by_wind(lab, b[n]) for n, lab in _BUDGET_LABELS if b.get(n)]
        top = max((v for v in b.get("default") or {}), key=float, default=None)
        drop = [
            f"{lab} lowers it by {b['default'][top] - b[n][top]:+.3f} m"
            for n, lab in _BUDGET_LABELS[1:]
            if top is not None and top in (b.get(n) or {})
        ]
        parts.append(
            f"`{design}` (runs `{b['folder']}`, α = {b['cable_angle_deg']:g}°, "
            f"{b['seeds']} seeds per cell; "
            f"default: the study's own sweep, {b['default_seeds']} seeds): "
            + "; ".join(runs)
            + (f"; at {float(top):g} m/s " + ", ".join(drop) if drop else "")
        )
    return "Error budget, mean position error of the runs not lost: " + ". ".join(parts) + "."


def _budget_text(doc: dict[str, Any]) -> str:
    if doc.get("error_budget"):
        return _study_budget_text(doc["error_budget"])
    sens = doc.get("sensitivity")
    budget = (sens or {}).get("error_budget")
    if not budget:
        return (
            "*Hypothesis* (not measured by this run of the study: it ran no cable-angle sweep; "
            "`multilift study li2014 --sensitivity` "
            "measures it with noise off and turbulence off): command noise, not turbulence, dominates our "
            "errors."
        )
    parts = [_by_wind(label, budget[name]) for name, label in _BUDGET_LABELS if budget.get(name)]
    return (
        f"Runs (`--sensitivity`, `{sens.get('folder', 'sensitivity/')}`, li2014, {sens.get('seeds')} seeds, "
        "cable-angle cells "
        f"{sens.get('cells', {}).get('cable_angle', '')}): mean position error of the runs not lost, "
        + "; ".join(parts)
        + "."
    )


def _wind_statement(doc: dict[str, Any]) -> list[str]:
    ph = doc["physics"]
    gf = ph.get("gust_force") or []
    if not gf:
        return []
    lo, hi = gf[0], gf[-1]
    return [
        "* **Errors against wind.** Computation `li2014_physics.gust_force_std`: at h = 10 m, W20 = 15 m/s "
        "(Table A.3 fixes "
        "W20 = 15 m/s as this study does, so that is no difference from the source) σ_u = "
        f"{lo['sigma_u_mps']:.2f} m/s at every "
        "wind, and the along-wind gust force, linearised about the mean drag, ρ S C_X V σ_u, grows with "
        "V·u′ from "
        f"{lo['gust_force_std_N']:.0f} N at {lo['wind_speed_mps']:g} m/s to {hi['gust_force_std_N']:.0f} N "
        "at "
        f"{hi['wind_speed_mps']:g} m/s, beside the mean drag (∝ V²). " + _budget_text(doc),
    ]


def _aero_statement(doc: dict[str, Any]) -> list[str]:
    sens = doc.get("sensitivity") or {}
    meas = [r for r in sens.get("readings", []) if r.get("factor") == "aero_moment_scale"]
    if meas:
        txt = "; ".join(
            f"×{r['value']:g}: stability pattern agrees in "
            + ", ".join(
                f"{_pct(r['agreement'].get(s))} of the {s} cells" for s in ("cable_angle", "stiffness")
            )
            for r in meas
        )
        return [
            "* **The container's aerodynamic moments** are an engineering estimate "
            "(`multilift_mj/data/aero/README.md`). "
            f"Runs (`--sensitivity`, the table's moment coefficients scaled): {txt} (default: "
            + _agreement(next((r for r in sens.get("readings", []) if r.get("name") == "default"), None))
            + ")."
        ]
    return [
        "* **The container's aerodynamic moments** are an engineering estimate "
        "(`multilift_mj/data/aero/README.md`). "
        "*Hypothesis* (not measured by this run; `--sensitivity` scales the table's moment coefficients): "
        "the measured CONEX "
        "moments the source used differ from it."
    ]


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.0f} %"


def _agreement(r: dict[str, Any] | None) -> str:
    if not r:
        return "not run"
    return ", ".join(f"{_pct(r['agreement'].get(s))} {s}" for s in ("cable_angle", "stiffness"))


def _readings_statement(doc: dict[str, Any]) -> list[str]:
    """What each reading of ``--sensitivity`` changes in our run mixes against the default."""
    sens = doc.get("sensitivity") or {}
    rs = [r for r in sens.get("readings") or [] if r.get("mixes")]
    default = next((r for r in rs if r["name"] == "default"), None)
    if default is None:
        return []
    changed, same = [], []
    for r in rs:
        if r["name"] == "default" or r["factor"] == "error_budget":
            continue
        diffs = [
            f"{exp} {c}: {'/'.join(map(str, m))} (default {'/'.join(map(str, default['mixes'][exp][c]))})"
            for exp, cols in r["mixes"].items()
            for c, m in cols.items()
            if c in default["mixes"].get(exp, {}) and default["mixes"][exp][c] != m
        ]
        if diffs:
            changed.append(f"`{r['name']}` {'; '.join(diffs)} (agreement {_agreement(r)})")
        else:
            same.append(f"`{r['name']}`")
    cells = "; ".join(f"{exp} {grid}" for exp, grid in (sens.get("cells") or {}).items())
    return [
        "* **The readings the source leaves open.** Runs (`--sensitivity`, "
        f"`{sens.get('folder', 'sensitivity/')}`, li2014, {sens.get('seeds')} seeds per cell; cells {cells}; "
        "our stable/slack/lost runs per column, summed over the winds), against the default (agreement "
        f"{_agreement(default)}): "
        + (". ".join(changed) if changed else "no reading changes a column's mix")
        + (f". No column's mix changes with {', '.join(same)}." if same else ".")
    ]


def findings(doc: dict[str, Any]) -> list[str]:
    """The section's statements, one markdown bullet each (module docstring)."""
    if "physics" not in doc:
        return []
    return [
        *_angle_statement(doc),
        *_alpha_g_statement(doc),
        *_wind_statement(doc),
        *_aero_statement(doc),
        *_readings_statement(doc),
    ]
