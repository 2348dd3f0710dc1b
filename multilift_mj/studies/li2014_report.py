"""report.md and the figures of the li2014 study, drawn from its document
(`multilift_mj.studies.li2014_compare.study_document`, which study.json stores).

Figures (``figures/`` of the study folder, headless Agg):

    cable_angle_{stability,pos_err,att_err}.png   published | each design, one colour scale
    stiffness_{stability,pos_err,att_err}.png     each design (no published tables)
    step_gust_pos_err.png                         payload position error against time
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from multilift_mj import storage
from multilift_mj.studies.li2014_compare import SUSPECT_CELLS, TABLES, THRESHOLD, _arr, stability_pattern

#: The marker of what a person must write (grep for it).
PLACEHOLDER = "TO BE WRITTEN BY A PERSON"

#: What the project measured about the two designs (README "Two controller designs"); written
#: by people from runs, not generated from this study's numbers. Re-read it against the
#: tables above whenever the designs change.
PHYSICS = (
    "What we measured (written by the developers, not generated; README: *Two controller designs*):",
    "",
    "* **anchored**: its formation is built around the *desired* pose, so the stretched cables hold the payload "
    "with a passive stiffness of ~7.3 kN/m horizontally, ~23 kN·m/rad in roll/pitch and ~9–10 kN·m/rad in yaw at the "
    "hover equilibrium: 90–300× what the payload PID supplies. Errors stay at centimetres, every run is stable, and "
    "errors *fall* with cable stiffness. This is why it misses the study's losses at high wind and stiffness: the "
    "cables, not the middle layer, hold the load.",
    "* **li2014**: the formation is built around the *measured* state, so nothing passive holds the payload; the "
    "rule's gains (helicopter crossover = 4 rad/s filters / 3, payload crossover = that / 1.25) hold it with "
    "m ω_p² ≈ 537 N/m, and the payload PID's rate term is what damps its roll/pitch rocking on the cables "
    "(README: the rule). It is stable in every cell of the cable-angle study with 0.3–0.4 m mean position error. "
    "Two disagreements with the study follow from physics we can state. (1) **33° is not unstable here**, in "
    "either design: with α < α_g = 35° the cable lines meet 7 cm below the CG, which makes the payload an inverted "
    "pendulum only against cable directions fixed in the world. li2014's formation rotates with the measured "
    "attitude, so the lines of action move with the body and the cables' moment about the CG is the allocated "
    "one (gravity acts at the CG); the anchored formation's passive roll/pitch stiffness (~23 kN·m/rad) is 17× "
    "the W·0.07 m ≈ 1.4 kN·m/rad the geometry takes away. At α = α_g tension differences make no roll/pitch "
    "moment and the sign of that coupling flips below it; an allocation that leans on it (a linearised or "
    "pseudo-inverse null space) becomes singular there — our cone allocator solves the equality exactly and "
    "does not; that the study's losses at 33° come from its allocation is a hypothesis, not a measurement. "
    "(2) **Errors grow little with wind here** (0.30 → 0.39 m from 2 to 20 m/s at 37°; published 0.20 → 0.69 m "
    "from 2 to 12 m/s, losses beyond): the turbulence intensity is the SPEC's fixed W20 = 15 m/s at every "
    "wind, so only the mean drag and the gusts' frequency grow with V, and the integrator takes the drag; "
    "the container's aerodynamic coefficients are our engineering estimate (README), and its destabilising "
    "yaw moment, which grows with V², is likely larger in the measured CONEX data the study used.",
    "",
    f"<!-- {PLACEHOLDER}: cell-by-cell arguments for the table above, checked by runs. -->",
)
_STEMS = {"stability_mean": "stability", "mean_pos_err_m_mean": "pos_err", "mean_att_err_deg_mean": "att_err"}
_COL_LABELS = {"cable.youngs_modulus_mpa": "E (MPa)", "cable.angle_deg": "α (°)"}


def _short(v: float, digits: int = 4) -> str:
    """`digits` significant digits, but never an exponent for |v| >= 1 (1000, not 1e+03)."""
    return f"{v:.0f}" if abs(v) >= 10 ** (digits - 1) else f"{v:.{digits}g}"


def _num(v: Any, fmt: str | None = None) -> str:
    """A cell: — for no value, yes/no for a flag, else `fmt` (default `_short`)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if not isinstance(v, (int, float)):
        return str(v)
    return fmt.format(v) if fmt else _short(v)


def _published(v: Any, reads: str | None) -> str:
    """A published value as the source states it: "< 2" (below), "≈ 23500" (about), or plain."""
    return {"below": "< ", "about": "≈ "}.get(reads or "", "") + _num(v)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header), *("| " + " | ".join(r) + " |" for r in rows)]


def _g(v: Any) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


# --------------------------------------------------------------------------- sections


def _timing(doc: dict[str, Any], head: dict[str, Any]) -> list[str]:
    rows = []
    for exp, per in doc["experiments"].items():
        for d, e in per.items():
            n = e.get("n_runs", 1)
            kept = e.get("n_skipped", int(bool(e.get("skipped"))))
            per_run = e.get("mean_run_wall_s", e.get("run_wall_s"))
            rows.append([exp, d, str(n), str(n - kept), str(kept), _num(e["wall_s"], "{:.1f}"), _num(e.get("run_wall_s"), "{:.1f}"), _num(per_run, "{:.2f}")])
    return [
        "## Timing",
        "",
        "Wall time of this invocation per experiment and design (runs kept from an earlier invocation cost nothing now); "
        "Σ run wall time adds the runs' own wall times (one worker's work), whenever they ran; a worker's first run "
        "includes numba's compilation when its cache is cold (after any edit of the package's sources).",
        "",
        *_table(["experiment", "design", "runs", "run now", "kept", "wall time (s)", "Σ run wall time (s)", "per run (s)"], rows),
        "",
        f"Total wall time: {head['wall_time_s']:.1f} s.",
    ]


def _cable_summary(ca: dict[str, Any]) -> list[str]:
    rows = []
    for d, mine in ca["designs"].items():
        ag = mine["agreement"]
        st = ag["stability"]
        cells = [d, f"{_num(st['fraction'], '{:.2f}')} ({st['agree']}/{st['compared']})",
                 f"{st['ours_unstable_published_stable']} / {st['ours_stable_published_unstable']}"]  # fmt: skip
        for metric in ("mean_pos_err_m", "mean_att_err_deg"):
            for part in ("all_cells", "both_stable"):
                s = ag[metric][part]
                cells.append(f"{_num(s['median'], '{:.3g}')} / {_num(s['geometric_mean'], '{:.3g}')} / {_num(s['within_2x'], '{:.2f}')} (n {s['n']})")
        rows.append(cells)
    return _table(["design", "stability pattern agrees", "we unstable only / published unstable only",
                   "pos. err. ratio, all cells", "pos. err. ratio, both stable", "att. err. ratio, all cells", "att. err. ratio, both stable"], rows)  # fmt: skip


def _cable_angle(ca: dict[str, Any], figures: dict[str, str]) -> list[str]:
    designs = list(ca["designs"])
    rows, cols = ca["rows_wind_speed_mps"], ca["columns_cable_angle_deg"]
    seeds = {d: m.get("seeds") for d, m in ca["designs"].items()}
    out = [
        "## Cable-angle Monte Carlo (published: Figures 5.4–5.6)",
        "",
        f"Published: means over 20 seeds; ours: means over {', '.join(f'{_num(s)} ({d})' for d, s in seeds.items())} seeds per cell. "
        f"A cell is *unstable* when its mean stability code is ≥ {THRESHOLD:g}. Our error means count an unstable run "
        "(code 1) as 1000, the published convention. Ratios are ours / published; each summary gives median / geometric "
        "mean / fraction within a factor of 2, over all cells and over the cells both call stable. — marks a cell we did not run.",
        "",
        *_cable_summary(ca),
    ]
    for key, _metric, label, unit, fmt in TABLES:
        pub = _arr(ca["published"][key])
        mine = {d: _arr(ca["designs"][d][key]) for d in designs}
        pat = stability_pattern(pub)
        notes = []
        table_rows = []
        for i, v in enumerate(rows):
            cells = [_g(v)]
            for j, a in enumerate(cols):
                parts = [_num(pub[i, j], fmt) + ("†" if (key, v, a) in SUSPECT_CELLS else "")]
                for d in designs:
                    mark = ""
                    if key == "stability_mean" and math.isfinite(mine[d][i, j]) and stability_pattern(mine[d][i : i + 1, j : j + 1])[0, 0] != pat[i, j]:
                        mark = "*"
                    parts.append(_num(mine[d][i, j], fmt) + mark)
                cells.append(" / ".join(parts))
            table_rows.append(cells)
        for (k, v, a), why in SUSPECT_CELLS.items():
            if k == key:
                notes.append(f"† V = {v} m/s, α = {a}°: {why}.")
        title = f"{label} ({unit})" if unit else label
        out += ["", f"### {title[0].upper() + title[1:]}", "", f"Cells: published / {' / '.join(designs)}"
                + (f"; * marks a design whose pattern (≥ {THRESHOLD:g}: unstable) is not the published one." if key == "stability_mean" else ".")]  # fmt: skip
        out += ["", *_table(["V (m/s)", *(f"{_g(a)}°" for a in cols)], table_rows)]
        if key != "stability_mean":
            ratios = {d: _arr(ca["designs"][d]["agreement"][_metric]["ratios"]) for d in designs}
            ratio_rows = [[_g(v), *(" / ".join(_num(ratios[d][i, j], "{:.3g}") for d in designs) for j in range(len(cols)))] for i, v in enumerate(rows)]
            out += ["", f"Ours / published ({' / '.join(designs)}):", "", *_table(["V (m/s)", *(f"{_g(a)}°" for a in cols)], ratio_rows)]
        out += ["", *notes] if notes else []
        if key in figures:
            out += ["", f"![{label}: published and ours]({figures[key]})"]
    return out


def _stiffness(st: dict[str, Any], figures: dict[str, str]) -> list[str]:
    designs = list(st["designs"])
    out = ["## Stiffness Monte Carlo (published tables not provided: ours only)", ""]
    if not designs:
        return out
    first = st["designs"][designs[0]]
    col_label = _COL_LABELS.get(first["col_keys"][0], first["col_keys"][0]) if len(first["col_keys"]) == 1 else ", ".join(first["col_keys"])
    out.append(f"Rows: wind speed V (m/s); columns: {col_label}; cells: {' / '.join(designs)} (means; each sweep folder's "
               "tables.md has the standard deviations). Unstable runs count as 1000 in the error means.")  # fmt: skip
    for key, _metric, label, unit, fmt in TABLES:
        mine = {d: _arr(st["designs"][d][key]) for d in designs}
        rows = [[_g(v), *(" / ".join(_num(mine[d][i, j], fmt) for d in designs) for j in range(len(first["columns"])))] for i, v in enumerate(first["rows"])]
        title = f"{label} ({unit})" if unit else label
        out += ["", f"### {title[0].upper() + title[1:]}", "", *_table(["V (m/s)", *(", ".join(_g(x) for x in c) for c in first["columns"])], rows)]
        if key in figures:
            out += ["", f"![{label}, stiffness sweep]({figures[key]})"]
    return out


def _runs(runs: dict[str, Any], designs: Sequence[str], figure: str | None) -> list[str]:
    out: list[str] = []
    for exp, entry in runs.items():
        pub, per = entry["published"], entry["designs"]
        ds = [d for d in designs if d in per]
        failed = [f"{d}: failed ({per[d]['error']})" for d in ds if per[d]["status"] != "ok"]
        if pub is not None:
            out += ["", f"## {exp}: published vs ours", ""]
            ok = [d for d in ds if "comparison" in per[d]]
            rows = []
            if ok:
                for n, row in enumerate(per[ok[0]]["comparison"]):
                    cells = [row["label"], _published(row["published"], row["published_reads"])]
                    for d in ok:
                        r = per[d]["comparison"][n]
                        verdict = f"ratio {_num(r['ratio'], '{:.3g}')}" if r["ratio"] is not None and r["agrees"] is None else _num(r["agrees"])
                        cells += [_num(r["ours"]), verdict]
                    rows.append(cells)
            head = ["quantity", "published"] + [x for d in ok for x in (d, f"{d} vs published")]
            out += _table(head, rows) if rows else ["No finished run."]
            out += (
                [
                    "",
                    "Stability code: "
                    + ", ".join(f"{d} {_num(per[d]['summary'].get('stability_code'))} ({per[d]['summary'].get('stability_reason', '')})" for d in ok),
                ]
                if ok
                else []
            )
        else:
            out += ["", f"## {exp} (no published numbers: ours only)", ""]
            keys = (
                "stability_code",
                "mean_pos_err_m",
                "max_pos_err_m",
                "mean_att_err_deg",
                "max_att_err_deg",
                "max_tension_N",
                "min_tension_N",
                "min_separation_m",
            )
            ok = [d for d in ds if per[d]["status"] == "ok"]
            out += _table(["quantity", *ok], [[k, *(_num(per[d]["summary"].get(k)) for d in ok)] for k in keys]) if ok else ["No finished run."]
            if figure and exp == "step_gust_4heli":
                out += ["", f"![payload position error through the step gust]({figure})"]
        out += ["", *failed] if failed else []
        out += ["", "Run folders: " + ", ".join(f"`{per[d]['folder']}`" for d in ds)]
    return out


def _disagreements(rows: list[dict[str, Any]]) -> list[str]:
    out = [
        "## Disagreements and their physics",
        "",
        "The largest disagreements, found automatically: per design every cable-angle cell whose stability pattern is not the "
        "published one (largest |Δ| first, at most ten), the error cells more than a factor of 2 from the published value "
        "(furthest first, at most ten per table), and the transport checks that do not hold.",
        "",
    ]
    table = [
        [
            r["design"],
            r["what"],
            _num(r["wind_speed_mps"]),
            _num(r["cable_angle_deg"]),
            _published(r["published"], r.get("published_reads")),
            _num(r["ours"]),
            r["measure"],
        ]
        for r in rows
    ]
    out += _table(["design", "what", "V (m/s)", "α (°)", "published", "ours", "measure"], table) if table else ["None found."]
    out += [
        "",
        *PHYSICS,
    ]
    return out


def _figures_of(figures: dict[str, str], experiment: str) -> dict[str, str]:
    return {k.split(":", 1)[1]: v for k, v in figures.items() if k.startswith(experiment + ":")}


def report_markdown(head: dict[str, Any], doc: dict[str, Any], figures: dict[str, str]) -> str:
    """report.md: header, timing, the cable-angle comparison, the stiffness tables, the
    transports and the step gust, the disagreements. `figures`: key (see `write_figures`)
    → path relative to the study folder."""
    designs = head["designs"]
    out = [
        "# The li2014 study: published values and this simulator's",
        "",
        f"Source: {doc['source']}",
        "",
        f"Designs (control.design): {', '.join(designs)}. Seeds per Monte Carlo cell: {_num(head['seeds']) if head['seeds'] else 'the scenarios’ (20, as published)'}. "
        f"Overrides: {', '.join(f'`{k}={v}`' for k, v in head['overrides'].items()) or 'none'}"
        + (f"; reduced grids: {', '.join(f'{k}: {v}' for k, v in head['grids'].items())}" if head.get("grids") else "")
        + f". Finished {head['finished_at']}; multilift_mj {head['versions']['multilift_mj']}, MuJoCo {head['versions']['mujoco']}. "
        f"Published values: `{head['published_file']}`.",
    ]
    if doc.get("designs_identical"):
        out += ["", "> **Note**: the li2014 and anchored designs gave identical numbers in every experiment: this version may not "
                "yet build the li2014 design from `control.design` (both ran the same controller)."]  # fmt: skip
    out += ["", *_timing(doc, head)]
    if "cable_angle" in doc:
        out += ["", *_cable_angle(doc["cable_angle"], _figures_of(figures, "cable_angle"))]
    if "stiffness" in doc:
        out += ["", *_stiffness(doc["stiffness"], _figures_of(figures, "stiffness"))]
    out += _runs(doc["runs"], designs, figures.get("step_gust"))
    out += ["", *_disagreements(doc["disagreements"])]
    out += ["", "## Published notes", "", *(f"- {n}" for n in doc.get("published_notes", []))]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- figures


def _heatmaps(path: Path, panels: list[tuple[str, np.ndarray]], rows: Sequence, cols: Sequence, label: str, log: bool, xlabel: str) -> Path:
    """Panels side by side on one colour scale (stability 0…1 with two decimals; errors
    with three digits, log-scaled when they span 100×)."""
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.figure import Figure

    finite = np.concatenate([p[np.isfinite(p)] for _, p in panels]) if panels else np.array([])
    if not log:
        norm = Normalize(0.0, 1.0)
    elif finite.size and finite.min() > 0 and finite.max() / finite.min() > 100:
        norm = LogNorm(finite.min(), finite.max())
    else:
        norm = Normalize(float(finite.min()) if finite.size else 0.0, float(finite.max()) if finite.size else 1.0)
    C, R = len(cols), len(rows)
    fig = Figure(figsize=(1.2 + len(panels) * (0.75 * C + 0.6), 1.4 + 0.4 * R), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    im = None
    for ax, (title, data) in zip(axes, panels):
        im = ax.imshow(np.ma.masked_invalid(data), aspect="auto", origin="lower", cmap="viridis", norm=norm)
        for i in range(R):
            for j in range(C):
                if np.isfinite(data[i, j]):
                    r, g, b, _ = im.cmap(norm(data[i, j]))
                    ax.text(
                        j,
                        i,
                        _short(data[i, j], 3) if log else f"{data[i, j]:.2f}",
                        ha="center",
                        va="center",
                        fontsize=6,
                        color="k" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "w",
                    )
        ax.set_title(title, fontsize=9)
        ax.set_xticks(range(C), [_g(c) for c in cols], fontsize=7)
        ax.set_yticks(range(R), [_g(v) for v in rows], fontsize=7)
        ax.set_xlabel(xlabel, fontsize=8)
    axes[0].set_ylabel("V (m/s)", fontsize=8)
    fig.colorbar(im, ax=list(axes), label=label)
    return storage.save_figure(fig, path, dpi=110, close=False)


def _step_gust_figure(path: Path, runs: dict[str, Any]) -> Path | None:
    per = runs.get("step_gust_4heli", {}).get("designs", {})
    series = []
    for d, mine in per.items():
        ts = Path(mine["folder"]) / "timeseries.npz"
        if mine["status"] == "ok" and ts.is_file():
            z = storage.load_timeseries(mine["folder"])
            series.append((d, z["t"], np.linalg.norm(z["payload_pos"] - z["payload_pos_des"], axis=1)))
    if not series:
        return None
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 3.2), layout="constrained")
    ax = fig.add_subplot()
    for d, t, e in series:
        ax.plot(t, e, lw=1, label=d)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("payload position error (m)")
    ax.set_title("step_gust_4heli: 10 m/s step gust at 20 s", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return storage.save_figure(fig, path, dpi=110, close=False)


def write_figures(fig_dir: Path, doc: dict[str, Any]) -> dict[str, Path]:
    """The study's figures; keys "cable_angle:<table key>", "stiffness:<table key>", "step_gust"."""
    fig_dir.mkdir(parents=True, exist_ok=True)
    out: dict[str, Path] = {}
    ca = doc.get("cable_angle")
    for key, _metric, label, unit, fmt in TABLES:
        log = key != "stability_mean"
        lab = f"{label} ({unit})" if unit else label
        if ca and ca["designs"]:
            panels = [("published", _arr(ca["published"][key]))] + [(d, _arr(m[key])) for d, m in ca["designs"].items()]
            out[f"cable_angle:{key}"] = _heatmaps(fig_dir / f"cable_angle_{_STEMS[key]}.png", panels, ca["rows_wind_speed_mps"],
                                                  ca["columns_cable_angle_deg"], lab, log, "α (°)")  # fmt: skip
        st = doc.get("stiffness")
        if st and st["designs"]:
            first = next(iter(st["designs"].values()))
            cols = [c[0] if len(c) == 1 else ",".join(map(_g, c)) for c in first["columns"]]
            panels = [(d, _arr(m[key])) for d, m in st["designs"].items()]
            xlabel = _COL_LABELS.get(first["col_keys"][0], "") if len(first["col_keys"]) == 1 else ""
            out[f"stiffness:{key}"] = _heatmaps(fig_dir / f"stiffness_{_STEMS[key]}.png", panels, first["rows"], cols, lab,
                                                log, xlabel)  # fmt: skip
    gust = _step_gust_figure(fig_dir / "step_gust_pos_err.png", doc.get("runs", {}))
    if gust is not None:
        out["step_gust"] = gust
    return out
