"""report.md and the figures of the li2014 study, drawn from its document
(`multilift_mj.studies.li2014_compare.study_document`, which study.json stores).

Figures (``figures/`` of the study folder, headless Agg):

    cable_angle_{stability,pos_err,att_err}.png   published | each design, one colour scale
    stiffness_{stability,pos_err,att_err}.png     published | each design, one colour scale
    step_gust_pos_err.png                         payload position error against time
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from multilift_mj import storage
from multilift_mj.studies.li2014_compare import SUSPECT_CELLS, TABLES, THRESHOLD, _arr, stability_pattern
from multilift_mj.studies.li2014_findings import findings
from multilift_mj.studies.li2014_mix import PUBLISHED_RUNS

#: The marker of text left for a person to write: no report carries it (every statement of the
#: Disagreements section is generated from a computation or a run; tests grep for it).
PLACEHOLDER = "TO BE WRITTEN BY A PERSON"

_STEMS = {"stability_mean": "stability", "mean_pos_err_m_mean": "pos_err", "mean_att_err_deg_mean": "att_err"}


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


def _summary(st: dict[str, Any]) -> list[str]:
    pm = st["published_mix"]["totals"]
    rows = [["published", "—", "—", "—", "—", "—", "—", f"{pm['stable']} / {pm['slack']} / {pm['lost']}"]]
    for d, mine in st["designs"].items():
        ag, tot = mine["agreement"], mine["mix_totals"]
        s = ag["stability"]
        cells = [
            d,
            f"{_num(s['fraction'], '{:.2f}')} ({s['agree']}/{s['compared']})",
            f"{s['ours_unstable_published_stable']} / {s['ours_stable_published_unstable']}",
        ]
        for metric in ("mean_pos_err_m", "mean_att_err_deg"):
            for part in ("all_cells", "both_stable"):
                x = ag[metric][part]
                cells.append(
                    f"{_num(x['median'], '{:.3g}')} / {_num(x['geometric_mean'], '{:.3g}')} / "
                    f"{_num(x['within_2x'], '{:.2f}')} (n {x['n']})"
                )
        rows.append(cells + [f"{tot['stable']} / {tot['slack']} / {tot['lost']}"])
    return _table(
        [
            "design",
            "stability pattern agrees",
            "we unstable only / published unstable only",
            "pos. err. ratio, all cells",
            "pos. err. ratio, both stable",
            "att. err. ratio, all cells",
            "att. err. ratio, both stable",
            "runs stable / slack / lost",
        ],
        rows,
    )


def _mix_table(st: dict[str, Any], designs: list[str]) -> list[str]:
    rows, cols = st["rows_wind_speed_mps"], st["columns"]
    pm = st["published_mix"]
    form = pm["std_form"]
    check = pm["lost_matches_error_mean"]
    table = [
        [
            _g(v),
            *(
                " / ".join([pm["mix"][i][j] or "?"] + [st["designs"][d]["mix"][i][j] or "—" for d in designs])
                for j in range(len(cols))
            ),
        ]
        for i, v in enumerate(rows)
    ]
    return [
        "",
        "### Run mix (stable/slack/lost runs)",
        "",
        f"Cells: published / {' / '.join(designs)}. The published mix is decoded from the cell's mean and "
        "standard deviation over "
        f"{PUBLISHED_RUNS} runs (`multilift_mj.studies.li2014_mix`: codes 0 / 0.5 / 1, exhaustive over the "
        "mixes): with the "
        f"{form['form']} standard deviation every cell decodes to exactly one mix "
        f"({form['decoded']['sample']} of {form['cells']} "
        f"cells with the sample form, {form['decoded']['population']} with the population form); its lost "
        "runs reproduce the "
        f"1000s of the published position-error mean in {check['cells']} of {check['of']} cells. Ours are "
        "counted from the runs.",
        "",
        *_table(["V (m/s)", *(_col(st, c) for c in cols)], table),
    ]


def _col(st: dict[str, Any], c: Any) -> str:
    return f"{_g(c)}°" if st["column_key"] == "cable.angle_deg" else _g(c)


def _study(st: dict[str, Any], figures: dict[str, str], title: str) -> list[str]:
    designs = list(st["designs"])
    rows, cols = st["rows_wind_speed_mps"], st["columns"]
    seeds = {d: m.get("seeds") for d, m in st["designs"].items()}
    out = [
        f"## {title}",
        "",
        f"Rows: wind speed V (m/s); columns: {st['column_label']}. Published: means over {PUBLISHED_RUNS} "
        "runs; ours: means over "
        f"{', '.join(f'{_num(s)} ({d})' for d, s in seeds.items()) or 'no'} seeds per cell. "
        f"A cell is *unstable* when its mean stability code is ≥ {THRESHOLD:g}. Our error means count an unstable run "
        "(code 1) as 1000, the published convention. Ratios are ours / published; each summary gives median / geometric "
        "mean / fraction within a factor of 2, over all cells and over the cells both call stable. — marks a cell we did not run.",
        "",
        *_summary(st),
    ]
    for key, _metric, label, unit, fmt in TABLES:
        pub = _arr(st["published"][key])
        mine = {d: _arr(st["designs"][d][key]) for d in designs}
        pat = stability_pattern(pub)
        table_rows = []
        for i, v in enumerate(rows):
            cells = [_g(v)]
            for j, a in enumerate(cols):
                suspect = st["column_key"] == "cable.angle_deg" and (key, v, a) in SUSPECT_CELLS
                parts = [_num(pub[i, j], fmt) + ("†" if suspect else "")]
                for d in designs:
                    flip = (
                        key == "stability_mean"
                        and math.isfinite(mine[d][i, j])
                        and stability_pattern(mine[d][i : i + 1, j : j + 1])[0, 0] != pat[i, j]
                    )
                    parts.append(_num(mine[d][i, j], fmt) + ("*" if flip else ""))
                cells.append(" / ".join(parts))
            table_rows.append(cells)
        notes = [
            f"† V = {v} m/s, α = {a}°: {why}."
            for (k, v, a), why in SUSPECT_CELLS.items()
            if k == key and st["column_key"] == "cable.angle_deg"
        ]
        title_t = f"{label} ({unit})" if unit else label
        out += ["", f"### {title_t[0].upper() + title_t[1:]}", "", f"Cells: published / {' / '.join(designs)}"
                + (f"; * marks a design whose pattern (≥ {THRESHOLD:g}: unstable) is not the published one." if key == "stability_mean" else ".")]  # fmt: skip
        out += ["", *_table(["V (m/s)", *(_col(st, a) for a in cols)], table_rows)]
        if key == "stability_mean":
            out += _mix_table(st, designs)
        else:
            ratios = {d: _arr(st["designs"][d]["agreement"][_metric]["ratios"]) for d in designs}
            ratio_rows = [[_g(v), *(" / ".join(_num(ratios[d][i, j], "{:.3g}") for d in designs) for j in range(len(cols)))] for i, v in enumerate(rows)]
            head = ["V (m/s)", *(_col(st, a) for a in cols)]
            out += ["", f"Ours / published ({' / '.join(designs)}):", "", *_table(head, ratio_rows)]
        out += ["", *notes] if notes else []
        if key in figures:
            out += ["", f"![{label}: published and ours]({figures[key]})"]
    return out


def _column_check(cc: dict[str, Any] | None) -> list[str]:
    if not cc:
        return []
    e, a = cc["stiffness_column_mpa"], cc["cable_angle_column_deg"]
    out = [
        "## The same case twice: the stiffness study's 15 GPa column and the cable-angle study's 37° column",
        "",
        f"Both studies fly E = {e} MPa at α = {a}° (Tables A.3, A.4). Published: "
        + "; ".join(
            f"{label} equal in {cc['published'][key]['rows_equal']} of {cc['published'][key]['rows']} rows"
            for key, _m, label, *_ in TABLES
        )
        + ".",
    ]
    for d, per in cc["designs"].items():
        out.append(
            f"Ours ({d}; the two sweeps draw other seeds, so they differ by seed noise): "
            + "; ".join(
                f"{label} largest |difference| {_num(per[key]['max_abs_diff'], '{:.3g}')} over "
                f"{per[key]['rows_compared']} rows"
                for key, _m, label, *_ in TABLES
            )
            + "."
        )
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


def _disagreements(doc: dict[str, Any]) -> list[str]:
    rows = doc["disagreements"]
    out = [
        "## Disagreements and their physics",
        "",
        "The largest disagreements, found automatically: per study and design every cell whose stability "
        "pattern is not the "
        "published one (largest |Δ| first, at most ten), the error cells more than a factor of 2 from the published value "
        "(furthest first, at most ten per table), and the transport checks that do not hold.",
        "",
    ]
    table = [
        [
            r["design"],
            r["study"],
            r["what"],
            _num(r["wind_speed_mps"]),
            (f"{r['column_label']} = {_g(r['column'])}" if r["column"] is not None else "—"),
            _published(r["published"], r.get("published_reads")),
            _num(r["ours"]),
            r["measure"],
        ]
        for r in rows
    ]
    out += (
        _table(["design", "study", "what", "V (m/s)", "cell", "published", "ours", "measure"], table)
        if table
        else ["None found."]
    )
    out += [
        "",
        "What the study computes and measures about them (each statement names the computation or the runs "
        "it "
        "comes from; what no computation or run here measures is marked *hypothesis*):",
        "",
        *findings(doc),
    ]
    return out


def _figures_of(figures: dict[str, str], experiment: str) -> dict[str, str]:
    return {k.split(":", 1)[1]: v for k, v in figures.items() if k.startswith(experiment + ":")}


def report_markdown(head: dict[str, Any], doc: dict[str, Any], figures: dict[str, str]) -> str:
    """report.md: header, timing, both published Monte Carlo studies cell by cell (means, run
    mixes, agreement), the 15 GPa / 37° column check, the transports and the step gust, the
    disagreements with the computations and runs behind each statement. `figures`: key (see `write_figures`)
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
    titles = {
        "cable_angle": "Cable-angle Monte Carlo (published: Figures 5.4–5.6)",
        "stiffness": "Stiffness Monte Carlo (published: Figures 5.8–5.10)",
    }
    for exp, title in titles.items():
        if exp in doc:
            out += ["", *_study(doc[exp], _figures_of(figures, exp), title)]
    out += ["", *_column_check(doc.get("column_check"))]
    out += _runs(doc["runs"], designs, figures.get("step_gust"))
    out += ["", *_disagreements(doc)]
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
    for key, _metric, label, unit, fmt in TABLES:
        log = key != "stability_mean"
        lab = f"{label} ({unit})" if unit else label
        for exp in ("cable_angle", "stiffness"):
            st = doc.get(exp)
            if st and st["designs"]:
                panels = [("published", _arr(st["published"][key]))] + [
                    (d, _arr(m[key])) for d, m in st["designs"].items()
                ]
                out[f"{exp}:{key}"] = _heatmaps(
                    fig_dir / f"{exp}_{_STEMS[key]}.png",
                    panels,
                    st["rows_wind_speed_mps"],
                    st["columns"],
                    lab,
                    log,
                    st["column_label"],
                )
    gust = _step_gust_figure(fig_dir / "step_gust_pos_err.png", doc.get("runs", {}))
    if gust is not None:
        out["step_gust"] = gust
    return out
