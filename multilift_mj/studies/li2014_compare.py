"""The li2014 study's comparison with the published values: the agreement measures and
study.json's body (`multilift_mj.studies.li2014` runs the study,
`multilift_mj.studies.li2014_report` writes report.md and the figures from the body).

Agreement (cable-angle Monte Carlo, cell by cell on the published 10 × 7 grid):

* stability pattern: a cell is "unstable" when its mean stability code is
  >= `THRESHOLD` (0.5); the agreement is the fraction of the cells we have whose
  pattern is the published one;
* errors: ours / published per cell, our means taken with the published convention
  (an unstable run counts as 1000: `multilift_mj.sweep.table_stats` does that), summed
  up as median, geometric mean and the fraction within a factor of two, over all cells
  and over the cells both call stable.

Everything the report shows is in the document `study_document` returns (numpy arrays
that study.json stores as nested lists, NaN — null there — where a cell has no run), so
the report and the figures are drawn from it alone.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from multilift_mj.studies.li2014_mix import (
    FORMS,
    PUBLISHED_RUNS,
    Mix,
    decode_table,
    mix_counts,
    mix_totals,
    std_form,
)

#: A cell is "unstable" when its mean stability code is at least this.
THRESHOLD = 0.5
#: Published table key, our metric, label, unit, number format (None: 4 significant digits).
TABLES = (
    ("stability_mean", "stability_code", "stability (mean code)", "", "{:.2f}"),
    ("mean_pos_err_m_mean", "mean_pos_err_m", "average position error", "m", None),
    ("mean_att_err_deg_mean", "mean_att_err_deg", "average attitude error", "deg", None),
)
#: Published cells the source's notes doubt: (table key, V, α) → why.
SUSPECT_CELLS = {("mean_att_err_deg_mean", 18, 37): "as printed it repeats the V = 16 m/s value; likely a typesetting slip (published notes)"}
#: Transport quantities: summary key, label, published key, how the published value reads.
TRANSPORT_QUANTITIES = (
    ("max_pos_err_m", "max position error (m)", "max_pos_err_m_below", "below"),
    ("max_att_err_deg", "max attitude error (deg)", "max_att_err_deg_below", "below"),
    ("max_tension_N", "max cable tension (N)", "max_tension_N_about", "about"),
    ("min_separation_m", "min helicopter separation (m)", "min_separation_m_about", "about"),
)
#: Summary keys kept for the single runs.
RUN_KEYS = ("stability_code", "stability_reason", "mean_pos_err_m", "max_pos_err_m", "mean_att_err_deg", "max_att_err_deg", "max_tension_N",
            "min_tension_N", "max_tension_per_cable_N", "min_separation_m", "separation_violated", "sim_time_s", "wall_time_s")  # fmt: skip


def _arr(x: Any) -> np.ndarray:
    return np.array([[np.nan if v is None else v for v in row] for row in x], dtype=float)


# --------------------------------------------------------------------------- agreement


def stability_pattern(mean: Any, threshold: float = THRESHOLD) -> np.ndarray:
    """1.0 where a cell is unstable (mean >= threshold), 0.0 where stable, NaN where no data."""
    m = _arr(mean)
    return np.where(np.isfinite(m), (m >= threshold).astype(float), np.nan)


def stability_agreement(published: Any, ours: Any, threshold: float = THRESHOLD) -> dict[str, Any]:
    """How far our stability pattern is the published one, over the cells we have."""
    p, o = stability_pattern(published, threshold), stability_pattern(ours, threshold)
    have = np.isfinite(p) & np.isfinite(o)
    n = int(have.sum())
    agree = have & (p == o)
    return {
        "threshold": threshold,
        "cells": int(p.size),
        "compared": n,
        "agree": int(agree.sum()),
        "fraction": float(agree.sum() / n) if n else None,
        "both_stable": int((have & (p == 0) & (o == 0)).sum()),
        "both_unstable": int((have & (p == 1) & (o == 1)).sum()),
        "ours_unstable_published_stable": int((have & (p == 0) & (o == 1)).sum()),
        "ours_stable_published_unstable": int((have & (p == 1) & (o == 0)).sum()),
    }


def error_ratios(published: Any, ours: Any) -> np.ndarray:
    """ours / published per cell; NaN where we have no value or the published one is not positive."""
    p, o = _arr(published), _arr(ours)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.isfinite(o) & np.isfinite(p) & (p > 0), o / p, np.nan)


def ratio_summary(ratios: Any, mask: Any = None) -> dict[str, Any]:
    """n, median, geometric mean, min, max and the fraction within a factor of 2 of the finite positive ratios (under mask)."""
    r = _arr(ratios)
    keep = np.isfinite(r) & (r > 0)
    if mask is not None:
        keep &= np.asarray(mask, dtype=bool)
    x = r[keep]
    if not x.size:
        return {"n": 0, "median": None, "geometric_mean": None, "min": None, "max": None, "within_2x": None}
    return {
        "n": int(x.size),
        "median": float(np.median(x)),
        "geometric_mean": float(np.exp(np.mean(np.log(x)))),
        "min": float(x.min()),
        "max": float(x.max()),
        "within_2x": float(np.mean((x >= 0.5) & (x <= 2.0))),
    }


def on_grid(stats: Any, row_values: Sequence[float], col_values: Sequence[float]) -> dict[str, np.ndarray]:
    """A sweep's TableStats (rows: wind speed; one column key) laid on another grid: mean, std, count (NaN / 0 where not run)."""
    R, C = len(row_values), len(col_values)
    out = {"mean": np.full((R, C), np.nan), "std": np.full((R, C), np.nan), "count": np.zeros((R, C), dtype=int)}
    for i, v in enumerate(row_values):
        for j, a in enumerate(col_values):
            if v in stats.row_values and (a,) in stats.col_values:
                si, sj = stats.row_values.index(v), stats.col_values.index((a,))
                if stats.count[si, sj]:
                    out["mean"][i, j], out["std"][i, j], out["count"][i, j] = stats.mean[si, sj], stats.std[si, sj], stats.count[si, sj]
    return out


# --------------------------------------------------------------------------- the document


#: The two published Monte Carlo studies: experiment, published key, its column list, our swept
#: column key, label.
STUDIES = (
    ("cable_angle", "cable_angle_sweep", "columns_cable_angle_deg", "cable.angle_deg", "α (°)"),
    ("stiffness", "stiffness_sweep", "columns_youngs_modulus_mpa", "cable.youngs_modulus_mpa", "E (MPa)"),
)


def mix_grid(
    codes: Sequence[Sequence[float]], rows: Sequence[float], cols: Sequence[float]
) -> list[list[str | None]]:
    """Our runs' mix per published cell from (V, column value, code) triples: "stable/slack/lost"
    text, None where no run."""
    cells: dict[tuple[int, int], list[float]] = {}
    for v, c, code in codes:
        if v in rows and c in cols and code is not None:
            cells.setdefault((list(rows).index(v), list(cols).index(c)), []).append(code)
    return [
        [mix_counts(cells[i, j]).text() if (i, j) in cells else None for j in range(len(cols))]
        for i in range(len(rows))
    ]


def _totals(mixes: list[list[Any]]) -> dict[str, int]:
    got = [Mix(*map(int, x.split("/"))) if isinstance(x, str) else x for row in mixes for x in row]
    return mix_totals([[x for x in got]])


def published_mixes(pub: dict[str, Any]) -> dict[str, Any]:
    """The published cells' mixes (decoded from mean and std over 20 runs, li2014_mix), their
    totals, the std form, and the check that the lost runs reproduce the error means' 1000s."""
    form = std_form([(pub["stability_mean"], pub["stability_std"])])
    mixes = decode_table(
        pub["stability_mean"],
        pub["stability_std"],
        PUBLISHED_RUNS,
        form["form"] if form["form"] in FORMS else "sample",
    )
    err = _arr(pub["mean_pos_err_m_mean"])
    # an unstable run carries 1000 in the error mean, a stable one < 10 m:
    # the lost count is round(20 mean / 1000)
    lost_from_err = np.rint(PUBLISHED_RUNS * err / 1000.0)
    agree = sum(
        int(m is not None and m.lost == lost_from_err[i, j])
        for i, row in enumerate(mixes)
        for j, m in enumerate(row)
    )
    return {
        "mix": [[m.text() if m else None for m in row] for row in mixes],
        "totals": mix_totals(mixes),
        "std_form": form,
        "lost_matches_error_mean": {"cells": agree, "of": int(err.size)},
    }


def _study(
    exp: str, published: dict[str, Any], sweeps: dict[str, Any], designs: Sequence[str]
) -> dict[str, Any]:
    """One published Monte Carlo study, cell by cell: published means, std and mixes, each design's."""
    _e, pkey, ckey, our_key, label = next(s for s in STUDIES if s[0] == exp)
    pub = published[pkey]
    rows, cols = pub["rows_wind_speed_mps"], pub[ckey]
    doc: dict[str, Any] = {
        "rows_wind_speed_mps": rows,
        "columns": cols,
        "column_key": our_key,
        "column_label": label,
        "threshold": THRESHOLD,
        "published": {k: pub[k] for key, *_ in TABLES for k in (key, key.replace("_mean", "_std"))},
        "published_mix": published_mixes(pub),
        "designs": {},
    }
    if exp == "cable_angle":
        doc["columns_cable_angle_deg"] = cols
    pub_stable = stability_pattern(pub["stability_mean"]) == 0
    for d in designs:
        entry = sweeps.get(d)
        if entry is None:
            continue
        mine: dict[str, Any] = {"seeds": entry.get("seeds"), "agreement": {}}
        for key, metric, *_ in TABLES:
            g = on_grid(entry["stats"][metric], rows, cols)
            mine[key], mine[key.replace("_mean", "_std")], mine["count"] = g["mean"], g["std"], g["count"]
        mine["mix"] = mix_grid(entry.get("codes", []), rows, cols)
        mine["mix_totals"] = _totals(mine["mix"])
        mine["agreement"]["stability"] = stability_agreement(pub["stability_mean"], mine["stability_mean"])
        both_stable = pub_stable & (stability_pattern(mine["stability_mean"]) == 0)
        for key, metric, *_ in TABLES[1:]:
            r = error_ratios(pub[key], mine[key])
            mine["agreement"][metric] = {"ratios": r, "all_cells": ratio_summary(r), "both_stable": ratio_summary(r, both_stable)}
        doc["designs"][d] = mine
    return doc


def column_check(doc: dict[str, Any], published: dict[str, Any]) -> dict[str, Any] | None:
    """The stiffness study's 15 GPa column against the cable-angle study's 37° column (the same
    case: the source's are identical): per table the rows equal in the published tables, and
    for each design that ran both the largest difference of ours (different seeds: seed noise)."""
    st = published["stiffness_sweep"]
    ca = published["cable_angle_sweep"]
    j_e, j_a = (
        st["columns_youngs_modulus_mpa"].index(15000),
        ca["columns_cable_angle_deg"].index(st["cable_angle_deg"]),
    )
    out: dict[str, Any] = {
        "stiffness_column_mpa": 15000,
        "cable_angle_column_deg": st["cable_angle_deg"],
        "published": {},
        "designs": {},
    }
    for key, *_ in TABLES:
        a, b = _arr(st[key])[:, j_e], _arr(ca[key])[:, j_a]
        out["published"][key] = {"rows_equal": int(np.sum(a == b)), "rows": int(a.size)}
    both = [
        d
        for d in doc.get("cable_angle", {}).get("designs", {})
        if d in doc.get("stiffness", {}).get("designs", {})
    ]
    for d in both:
        per = {}
        for key, *_ in TABLES:
            a, b = (
                _arr(doc["stiffness"]["designs"][d][key])[:, j_e],
                _arr(doc["cable_angle"]["designs"][d][key])[:, j_a],
            )
            have = np.isfinite(a) & np.isfinite(b)
            per[key] = {
                "rows_compared": int(have.sum()),
                "max_abs_diff": float(np.max(np.abs(a - b)[have])) if have.any() else None,
                "stiffness_column": a,
                "cable_angle_column": b,
            }
        out["designs"][d] = per
    return out


def transport_comparison(pub: dict[str, Any], summary: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows quantity | published | ours | agreement for one transport run."""
    rows = []
    for key, label, pkey, how in TRANSPORT_QUANTITIES:
        ours, ref = summary.get(key), pub.get(pkey)
        ok = isinstance(ours, (int, float)) and isinstance(ref, (int, float)) and math.isfinite(ours)
        row = {"quantity": key, "label": label, "published": ref, "published_reads": how, "ours": ours, "ratio": ours / ref if ok and ref else None}
        row["agrees"] = (ours < ref) if ok and how == "below" else None  # "about": the ratio says it
        rows.append(row)
    per_cable = summary.get("max_tension_per_cable_N") or []
    heli = int(np.argmax(per_cable)) + 1 if per_cable else None
    rows.append({"quantity": "max_tension_on_helicopter", "label": "most loaded cable: helicopter # (1-based)", "published": pub.get("max_tension_on_helicopter"),
                 "published_reads": "equal", "ours": heli, "ratio": None, "agrees": None if heli is None else heli == pub.get("max_tension_on_helicopter")})  # fmt: skip
    cap, t = pub.get("capacity_N"), summary.get("max_tension_N")
    below = bool(t < cap) if isinstance(t, (int, float)) and cap else None
    rows.append({"quantity": "below_capacity", "label": f"max tension below capacity ({cap} N)", "published": True, "published_reads": "equal",
                 "ours": below, "ratio": None, "agrees": below})  # fmt: skip
    return rows


def _runs(published: dict[str, Any], runs: dict[str, Any], designs: Sequence[str]) -> dict[str, Any]:
    doc: dict[str, Any] = {}
    for exp, per in runs.items():
        pub = published.get(exp)
        doc[exp] = {"published": pub, "designs": {}}
        for d in designs:
            if d not in per:
                continue
            e = per[d]
            s = {k: e["summary"].get(k) for k in RUN_KEYS if k in e["summary"]}
            mine = {"status": e["status"], "error": e["error"], "folder": e["folder"], "summary": s}
            if pub is not None and e["status"] == "ok":
                mine["comparison"] = transport_comparison(pub, s)
            doc[exp]["designs"][d] = mine
    return doc


def disagreements(studies: dict[str, Any], runs: dict[str, Any], most: int = 10) -> list[dict[str, Any]]:
    """The largest disagreements per study and design: stability-pattern mismatches (by
    |ours − published|), error ratios furthest from 1 (by |log ratio|), and transport checks that fail."""
    out: list[dict[str, Any]] = []
    for exp, study in studies.items():
        rows, cols, pub = study["rows_wind_speed_mps"], study["columns"], study["published"]
        at = {"study": exp, "column_label": study["column_label"]}
        for d, mine in study["designs"].items():
            p, o = _arr(pub["stability_mean"]), _arr(mine["stability_mean"])
            pp, op = stability_pattern(p), stability_pattern(o)
            pm = study["published_mix"]["mix"]
            cells = [
                (abs(o[i, j] - p[i, j]), i, j)
                for i in range(len(rows))
                for j in range(len(cols))
                if np.isfinite(op[i, j]) and op[i, j] != pp[i, j]
            ]
            for _, i, j in sorted(cells, reverse=True)[:most]:
                out.append(
                    {
                        **at,
                        "design": d,
                        "what": "stability pattern (mix stable/slack/lost)",
                        "wind_speed_mps": rows[i],
                        "column": cols[j],
                        "published": f"{p[i, j]:.3g} ({pm[i][j]})",
                        "ours": f"{o[i, j]:.3g} ({mine['mix'][i][j]})",
                        "measure": f"Δ = {o[i, j] - p[i, j]:+.2f}",
                    }
                )
            for key, metric, label, *_ in TABLES[1:]:
                r = _arr(mine["agreement"][metric]["ratios"])
                cells = [
                    (abs(math.log(r[i, j])), i, j)
                    for i in range(len(rows))
                    for j in range(len(cols))
                    if np.isfinite(r[i, j]) and r[i, j] > 0
                ]
                for score, i, j in sorted(cells, reverse=True)[:most]:
                    if score > math.log(2):
                        out.append(
                            {
                                **at,
                                "design": d,
                                "what": label,
                                "wind_speed_mps": rows[i],
                                "column": cols[j],
                                "published": _arr(pub[key])[i, j],
                                "ours": _arr(mine[key])[i, j],
                                "measure": f"ratio {r[i, j]:.3g}",
                            }
                        )
    for exp, entry in runs.items():
        for d, mine in entry["designs"].items():
            for row in mine.get("comparison", []):
                if row["agrees"] is False:
                    where = {"study": exp, "column_label": "", "wind_speed_mps": None, "column": None}
                    out.append({**where, "design": d, "what": row["label"],
                                "published": row["published"], "published_reads": row["published_reads"], "ours": row["ours"],
                                "measure": "does not hold"})  # fmt: skip
    return out


def physics_document(doc: dict[str, Any]) -> dict[str, Any]:
    """The computations the Disagreements section states (`multilift_mj.studies.li2014_physics`,
    no runs), and the facts it takes from the published and our tables."""
    from multilift_mj.studies import li2014_physics as ph

    ca = doc.get("cable_angle", {})
    angles = ca.get("columns") or list(range(33, 40))
    winds = ca.get("rows_wind_speed_mps") or list(range(2, 21, 2))
    out: dict[str, Any] = {
        "alpha_g_deg": ph.attachment_angle_deg(ph.hover_case(37.0)[0]),
        "stiffness": ph.stiffness_table(angles),
        "gust_force": ph.gust_force_std(winds),
    }
    if ca:
        mix = ca["published_mix"]["mix"]
        j = angles.index(35) if 35 in angles else None
        if j is not None:  # the highest wind up to which every published run at α = α_g is stable
            stable = [
                winds[i]
                for i in range(len(winds))
                if all(mix[k][j] == f"{PUBLISHED_RUNS}/0/0" for k in range(i + 1))
            ]
            out["published_alpha_g_stable_through_mps"] = max(stable) if stable else None
        out["ours_by_column"] = {
            d: {str(c): _totals([[row[j]] for row in m["mix"]]) for j, c in enumerate(angles)}
            for d, m in ca["designs"].items()
        }
        out["published_by_column"] = {
            str(c): _totals([[row[j]] for row in mix]) for j, c in enumerate(angles)
        }
    return out


def study_document(published: dict[str, Any], collected: dict[str, Any], designs: Sequence[str]) -> dict[str, Any]:
    """study.json's body (less the header): timing, every comparison, our numbers."""
    sweeps, runs = collected["sweeps"], collected["runs"]
    doc: dict[str, Any] = {"source": published["source"], "published_notes": published.get("notes", [])}
    big = ("stats", "summary", "codes")
    doc["experiments"] = {exp: {d: {k: v for k, v in e.items() if k not in big} for d, e in per.items()}
                          for exp, per in {**sweeps, **runs}.items()}  # fmt: skip
    doc["timing"] = {exp: {"wall_s": sum(e["wall_s"] for e in per.values()), "run_wall_s": sum(e.get("run_wall_s") or 0.0 for e in per.values())}
                     for exp, per in doc["experiments"].items()}  # fmt: skip
    for exp, *_ in STUDIES:
        if exp in sweeps:
            doc[exp] = _study(exp, published, sweeps[exp], designs)
    doc["column_check"] = column_check(doc, published)
    doc["runs"] = _runs(published, runs, designs)
    doc["disagreements"] = disagreements(
        {exp: doc[exp] for exp, *_ in STUDIES if exp in doc},
        {k: v for k, v in doc["runs"].items() if v["published"]},
    )
    doc["physics"] = physics_document(doc)
    doc["designs_identical"] = _identical(doc, designs)
    return doc


def _identical(doc: dict[str, Any], designs: Sequence[str]) -> bool | None:
    """Whether the li2014 and anchored designs gave the very same numbers (as when a
    design is not wired into the run loop); None unless both ran."""
    if not {"li2014", "anchored"} <= set(designs):
        return None
    pairs = []
    ca = doc.get("cable_angle", {}).get("designs", {})
    if {"li2014", "anchored"} <= set(ca):
        pairs += [(_arr(ca["li2014"][key]), _arr(ca["anchored"][key])) for key, *_ in TABLES]
    for entry in doc["runs"].values():
        ds = entry["designs"]
        if {"li2014", "anchored"} <= set(ds):
            a, b = ({k: v for k, v in ds[d]["summary"].items() if k != "wall_time_s"} for d in ("li2014", "anchored"))
            pairs.append((a, b))
    if not pairs:
        return None
    return all(np.array_equal(a, b, equal_nan=True) if isinstance(a, np.ndarray) else a == b for a, b in pairs)
