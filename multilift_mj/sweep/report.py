"""The results of a sweep (SPEC §6): results.csv and results.parquet, tables.md and the heat maps.

All of them are rebuilt from the run records (see multilift_mj.sweep.execute) at the
end of every invocation of run_sweep. results.parquet holds the rows of results.csv,
typed (`COLUMN_TYPES`; a swept key's type follows its values), empty text as null;
`multilift_mj.load_sweep` reads either into a DataFrame.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from multilift_mj import storage
from multilift_mj.sweep.plan import SweepPlan

#: Metrics copied from each run's summary into results.csv, in this order.
METRICS = ("stability_code", "mean_pos_err_m", "mean_att_err_deg", "max_tension_N", "min_separation_m", "wall_time_s", "separation_violated",
           "capacity_exceeded")
#: Columns after the swept keys (SPEC §6).
RESULT_COLUMNS = ("seed",) + METRICS + ("status", "error")
#: Arrow types of the result columns in results.parquet (other metrics: inferred from their values).
COLUMN_TYPES = {"seed": "int64", "stability_code": "float64", "mean_pos_err_m": "float64", "mean_att_err_deg": "float64",
                "max_tension_N": "float64", "min_separation_m": "float64", "wall_time_s": "float64",
                "separation_violated": "bool", "status": "string", "error": "string"}  # fmt: skip
#: SPEC §5: in the tables an unstable run (stability code 1) carries this as its average errors.
UNSTABLE_ERROR_VALUE = 1000.0
#: Row key of the tables when it is swept (SPEC §6: rows of wind speed).
ROW_KEY = "wind.speed_mps"

_KEY_LABELS = {"wind.speed_mps": "V (m/s)", "cable.angle_deg": "α (°)", "cable.youngs_modulus_mpa": "E (MPa)"}
_TABLES = (  # (file stem, metric, table heading, heat-map label, number format)
    ("stability", "stability_code", "Stability (mean stability code: 0 stable, 0.5 a cable went slack, 1 unstable)", "stability code", "{:.2f}"),
    ("pos_err", "mean_pos_err_m", "Average position error (m)", "position error (m)", "{:.3f}"),
    ("att_err", "mean_att_err_deg", "Average attitude error (deg)", "attitude error (deg)", "{:.3f}"),
)


def result_rows(plan: SweepPlan, records: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """results.csv rows (dicts) for the recorded runs, in (cell, replicate) order."""
    rows = []
    for t in plan.tasks:  # tasks are in (cell, replicate) order
        rec = records.get(t.run_id)
        if rec is None:
            continue
        summary = rec.get("summary") or {}
        row: dict[str, Any] = {k: t.values[k] for k in plan.grid}
        row["seed"] = t.seed
        for m in METRICS:
            row[m] = summary.get(m)
        row["status"] = rec["status"]
        row["error"] = rec.get("error", "")
        rows.append(row)
    return rows


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)  # shortest exact round trip
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def write_results_csv(path: Path, keys: Sequence[str], rows: list[dict[str, Any]]) -> Path:
    """results.csv and, beside it (same stem), results.parquet: the same rows, each file atomic."""
    cols = list(keys) + list(RESULT_COLUMNS)
    storage.write_csv(path, cols, ([_csv_cell(row.get(c)) for c in cols] for row in rows))
    storage.write_parquet(Path(path).with_suffix(".parquet"), results_table(keys, rows))
    return path


def column_type(values: Sequence[Any], name: str = "") -> str:
    """Arrow type name of a results column: `COLUMN_TYPES`, else from the values (None
    skipped): bool, int64, float64 (ints and floats), list (tuples), string; float64 if
    all are None."""
    if name in COLUMN_TYPES:
        return COLUMN_TYPES[name]
    vals = [v for v in values if v is not None and v != ""]
    if not vals:
        return "float64"
    if all(isinstance(v, bool) for v in vals):
        return "bool"
    if all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        return "int64"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return "float64"
    if all(isinstance(v, (list, tuple)) for v in vals):
        return "list"
    return "string"


def results_table(keys: Sequence[str], rows: list[dict[str, Any]], types: dict[str, str] | None = None, columns: Sequence[str] | None = None) -> Any:
    """The rows as a pyarrow Table: swept keys, then `RESULT_COLUMNS` (or `columns`); ""
    and None are null. `types` (column → `column_type` name) overrides the inferred
    types; the swept keys are listed in the schema metadata (``multilift_mj.grid_keys``)."""
    import json

    import pyarrow as pa

    cols = list(columns) if columns is not None else list(keys) + list(RESULT_COLUMNS)
    arrays = []
    for c in cols:
        values = [None if row.get(c) == "" else row.get(c) for row in rows]
        kind = (types or {}).get(c) or column_type(values, c)
        if kind == "string":
            values = [None if v is None else _csv_cell(v) for v in values]
        arrays.append(pa.array(values, type=None if kind == "list" else pa.type_for_alias(kind)))
    return pa.table(arrays, names=cols, metadata={"multilift_mj.grid_keys": json.dumps(list(keys))})


# --------------------------------------------------------------------------- tables


@dataclass
class TableStats:
    """Per-cell statistics of one metric, laid out rows × columns (SPEC §6)."""

    row_key: str | None
    row_values: list
    col_keys: list[str]
    col_values: list[tuple]
    mean: np.ndarray  # (R, C), nan where no ok run
    std: np.ndarray  # (R, C), sample std (n − 1), nan where fewer than two runs
    count: np.ndarray  # (R, C) ok runs per cell


def _layout(grid: dict[str, list]) -> tuple[str | None, list[str]]:
    keys = list(grid)
    if not keys:
        return None, []
    row = ROW_KEY if ROW_KEY in grid else keys[0]
    return row, [k for k in keys if k != row]


def _index(values: list, v: Any) -> int:
    try:
        return values.index(v)  # 33 == 33.0: integer-valued rows match float grid values
    except ValueError:
        raise ValueError(f"{v!r} is not a grid value ({values})") from None


def table_stats(rows: list[dict[str, Any]], grid: dict[str, list], metric: str) -> TableStats:
    """Mean and std of `metric` per cell over ok runs; unstable runs count as 1000 in error metrics."""
    row_key, col_keys = _layout(grid)
    row_values = list(grid[row_key]) if row_key else ["all"]
    col_values = list(itertools.product(*(grid[k] for k in col_keys))) if col_keys else [()]
    R, C = len(row_values), len(col_values)
    samples: list[list[list[float]]] = [[[] for _ in range(C)] for _ in range(R)]
    for row in rows:
        if row.get("status") != "ok":
            continue
        i = _index(row_values, row[row_key]) if row_key else 0
        j = col_values.index(tuple(grid[k][_index(grid[k], row[k])] for k in col_keys)) if col_keys else 0
        v = row.get(metric)
        if metric != "stability_code" and row.get("stability_code") == 1:
            v = UNSTABLE_ERROR_VALUE
        samples[i][j].append(math.nan if v is None else float(v))
    mean = np.full((R, C), np.nan)
    std = np.full((R, C), np.nan)
    count = np.zeros((R, C), dtype=int)
    for i in range(R):
        for j in range(C):
            x = np.array(samples[i][j], dtype=float)
            x = x[np.isfinite(x)]
            count[i, j] = x.size
            if x.size:
                mean[i, j] = x.mean()
            if x.size >= 2:
                std[i, j] = x.std(ddof=1)
    return TableStats(row_key, row_values, col_keys, col_values, mean, std, count)


def _value_label(key: str, v: Any) -> str:
    """A grid value as tables.md and the heat maps label it: 6 significant digits where
    they give the value back exactly, else the CSV's shortest exact repr (two values
    never share a label: 1.0000001 and 1.0000002 are not both "1")."""
    s = (f"{v:g}" if float(f"{v:g}") == v else repr(v)) if isinstance(v, float) else str(v)
    return f"{s}°" if key.endswith("_deg") else s


def _col_label(col_keys: list[str], combo: tuple) -> str:
    if not col_keys:
        return "all"
    if len(col_keys) == 1:
        return _value_label(col_keys[0], combo[0])
    return ", ".join(f"{_short_key(k)}={_value_label(k, v)}" for k, v in zip(col_keys, combo))


def _short_key(key: str) -> str:
    """A swept key in a column label: its field for SECTION.FIELD ("angle_deg"), the whole
    key for a fault's field ("faults.1.t_s", not "1")."""
    return key.split(".", 1)[1] if key.count(".") == 1 else key


def _markdown_table(st: TableStats, fmt: str) -> str:
    head = _KEY_LABELS.get(st.row_key, st.row_key) if st.row_key else "runs"
    cols = [_col_label(st.col_keys, c) for c in st.col_values]
    lines = ["| " + " | ".join([head, "stat"] + cols) + " |", "|" + "---|" * (len(cols) + 2)]
    cell = lambda x: "—" if not np.isfinite(x) else fmt.format(x)  # noqa: E731
    for i, rv in enumerate(st.row_values):
        label = _value_label(st.row_key, rv) if st.row_key else "all"
        lines.append("| " + " | ".join([label, "Mean"] + [cell(x) for x in st.mean[i]]) + " |")
        lines.append("| " + " | ".join([label, "Std"] + [cell(x) for x in st.std[i]]) + " |")
    return "\n".join(lines)


def build_tables(rows: list[dict[str, Any]], grid: dict[str, list], *, title: str = "Sweep", n_runs: int | None = None) -> str:
    """tables.md text: stability, average position error, average attitude error.

    Rows: wind speed (or the first swept key), one Mean and one Std line each;
    columns: the values of the other swept key(s). Failed runs are left out and
    counted in the note; unstable runs count as 1000 in the error tables (SPEC §5).
    """
    n_ok = sum(r.get("status") == "ok" for r in rows)
    n_failed = sum(r.get("status") == "failed" for r in rows)
    n_total = len(rows) if n_runs is None else n_runs
    n_missing = n_total - n_ok - n_failed
    n_unstable = sum(r.get("status") == "ok" and r.get("stability_code") == 1 for r in rows)
    n_close = sum(r.get("status") == "ok" and r.get("separation_violated") is True for r in rows)
    n_heavy = sum(r.get("status") == "ok" and r.get("capacity_exceeded") is True for r in rows)
    note = [f"{n_total} runs: {n_ok} ok, {n_failed} failed"]
    if n_missing:
        note.append(f"{n_missing} not run yet (partial sweep)")
    if n_close:  # whatever their stability code says
        note.append(f"{n_close} came closer than control.min_separation_m (separation_violated)")
    if n_heavy:  # whatever their stability code says
        note.append(f"{n_heavy} pulled a cable above a helicopter's load capacity (capacity_exceeded)")
    parts = [
        f"# {title}",
        "",
        "; ".join(note) + ".",
        "",
        f"Statistics are over the ok runs of each cell; failed runs ({n_failed}) are excluded. "
        f"In the error tables an unstable run (stability code 1; {n_unstable} here) counts as "
        f"{UNSTABLE_ERROR_VALUE:g} (SPEC §5). Std is the sample standard deviation (n − 1); "
        "— marks a cell with too few runs.",
    ]
    for _, metric, heading, _, fmt in _TABLES:
        parts += ["", f"## {heading}", "", _markdown_table(table_stats(rows, grid, metric), fmt)]
    return "\n".join(parts) + "\n"


def write_heatmaps(out_dir: Path, rows: list[dict[str, Any]], grid: dict[str, list]) -> list[Path]:
    """One PNG per table (cell means; rows × columns as in tables.md). Headless (Agg)."""
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    paths = []
    for stem, metric, _, label, fmt in _TABLES:
        st = table_stats(rows, grid, metric)
        R, C = st.mean.shape
        fig = Figure(figsize=(max(4.0, 1.0 + 0.9 * C), max(3.0, 1.2 + 0.45 * R)), layout="constrained")
        ax = fig.add_subplot()
        data = np.ma.masked_invalid(st.mean)
        finite = st.mean[np.isfinite(st.mean)]
        norm = None
        if metric != "stability_code" and finite.size and finite.min() > 0 and finite.max() / finite.min() > 100:
            norm = LogNorm(vmin=finite.min(), vmax=finite.max())  # 1000s of unstable runs beside cm errors
        kw = {"vmin": 0.0, "vmax": 1.0} if metric == "stability_code" else {}
        im = ax.imshow(data, aspect="auto", origin="lower", cmap="viridis", norm=norm, **({} if norm else kw))
        fig.colorbar(im, ax=ax, label=label)
        for i in range(R):
            for j in range(C):
                if np.isfinite(st.mean[i, j]):
                    r, g, b, _ = im.cmap(im.norm(st.mean[i, j]))
                    ink = "k" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "w"  # readable on the cell
                    ax.text(j, i, fmt.format(st.mean[i, j]), ha="center", va="center", fontsize=7, color=ink)
        ax.set_xticks(range(C), [_col_label(st.col_keys, c) for c in st.col_values], rotation=45 if C > 8 else 0, fontsize=8)
        ax.set_yticks(range(R), [_value_label(st.row_key, v) if st.row_key else "all" for v in st.row_values], fontsize=8)
        ax.set_ylabel(_KEY_LABELS.get(st.row_key, st.row_key) if st.row_key else "")
        ax.set_xlabel(", ".join(_KEY_LABELS.get(k, k) for k in st.col_keys))
        ax.set_title(f"Mean {label} over replicates" + (" (unstable = 1000)" if metric != "stability_code" else ""), fontsize=9)
        path = out_dir / f"heatmap_{stem}.png"
        storage.save_figure(fig, path, dpi=110, close=False)  # a pyplot-free Figure: nothing to close
        paths.append(path)
    return paths
