"""The statements of the li2014 report's *Disagreements* section, generated from the study
document: every number comes from a computation the study performs
(`multilift_mj.studies.li2014_physics`, through ``doc["physics"]``), from the published or
our tables, or from the runs of ``--sensitivity`` (``doc["sensitivity"]``, when that folder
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
        "(Sec. 5.2.1, Fig. 5.7) is the vertex term alone. *Hypothesis* (no run here flies the source's "
        "controller, whose gains "
        "and allocation details the source does not give): the source's losses at 33° come from its "
        "controller.",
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


def _budget_text(sens: dict[str, Any] | None) -> str:
    budget = (sens or {}).get("error_budget")
    if not budget:
        return (
            "*Hypothesis* (not measured by this run of the study; `multilift study li2014 --sensitivity` "
            "measures it with "
            "noise off and turbulence off): command noise, not turbulence, dominates our errors."
        )
    parts = []
    for name, label in (
        ("default", "default"),
        ("noise_off", "command noise off"),
        ("turbulence_off", "turbulence off"),
    ):
        by_v = budget.get(name) or {}
        if by_v:
            vs = sorted(by_v, key=float)
            parts.append(
                f"{label} {by_v[vs[0]]:.3f} → {by_v[vs[-1]]:.3f} m from {float(vs[0]):g} to "
                f"{float(vs[-1]):g} m/s"
            )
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
        f"{hi['wind_speed_mps']:g} m/s, beside the mean drag (∝ V²). " + _budget_text(doc.get("sensitivity")),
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
            f"Runs (`--sensitivity`, the table's moment coefficients scaled): {txt} (default: see the "
            "sensitivity table)."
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


def findings(doc: dict[str, Any]) -> list[str]:
    """The section's statements, one markdown bullet each (module docstring)."""
    if "physics" not in doc:
        return []
    return [*_angle_statement(doc), *_alpha_g_statement(doc), *_wind_statement(doc), *_aero_statement(doc)]
