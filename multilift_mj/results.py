"""Runs and sweeps as data: a run folder as an xarray Dataset, a sweep as a pandas
DataFrame, and the exports of `multilift export` (netCDF, CSV, Parquet).

    import multilift_mj as ml
    ds = ml.load_run("renders/transport_4heli")        # xarray.Dataset
    ds.heli_pos.sel(helicopter=2, axis="D")             # one helicopter's down position
    df = ml.load_sweep("renders/sweeps/hover_mc_cable_angle")   # pandas.DataFrame

`load_run`: every array of timeseries.npz, unchanged (same values, same dtype), with
named dimensions: ``time`` (the coordinate is the npz's ``t``, s), ``helicopter`` and
``cable`` (1…N; cable i hangs from helicopter i), ``axis`` (N, E, D: the NED inertial
frame), ``angle`` (phi, theta, psi: 3-2-1 Euler angles), ``body_axis`` (F, R, D: the payload's
FRD body frame), ``wrench`` (Fx, Fy, Fz, Mx, My, Mz) and ``qpos_index`` (into MuJoCo's generalised
positions, its z-up world: x North, y West, z Up). Each variable's attrs give
``units``, ``frame`` and ``long_name``. The dataset's attrs hold summary.json
(``summary``, without the scenario) and the resolved scenario (``config``) as JSON
strings, so the dataset writes to netCDF as it is; `run_summary` and `run_config`
decode them. An npz array this module does not know keeps its data under generic
dimension names (``time``, then ``<name>_dim<k>``).

`load_sweep`: one row per finished run, one column per swept key (in grid order), then
seed, the metrics, status and error, typed as in results.parquet
(`multilift_mj.sweep.report.COLUMN_TYPES`): floats, nullable booleans, strings with
<NA> for empty text. It reads results.parquet where it is at least as new as
results.csv, else results.csv (older sweeps) with the same types.
"""

from __future__ import annotations

import ast
import csv
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from multilift_mj import storage

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr

#: Labels of the named dimensions (helicopter, cable and qpos are numbered instead).
DIM_LABELS = {
    "axis": ("N", "E", "D"),
    "angle": ("phi", "theta", "psi"),  # ASCII: column names a user types (roll, pitch, yaw)
    "body_axis": ("F", "R", "D"),
    "wrench": ("Fx", "Fy", "Fz", "Mx", "My", "Mz"),
}
DIM_ATTRS = {
    "time": {"units": "s", "long_name": "simulated time"},
    "axis": {"long_name": "NED inertial axes (North, East, Down)"},
    "angle": {"long_name": "3-2-1 Euler angles (roll phi, pitch theta, yaw psi), NED to the FRD body frame"},
    "body_axis": {"long_name": "payload FRD body axes (Forward, Right, Down)"},
    "wrench": {"long_name": "force (Fx, Fy, Fz) and moment (Mx, My, Mz) components"},
    "helicopter": {"long_name": "helicopter number (1..N)"},
    "cable": {"long_name": "cable number (1..N); cable i hangs from helicopter i"},
    "qpos_index": {"long_name": "index into MuJoCo's qpos (model.xml)"},
}
_MJ = "MuJoCo world (x North, y West, z Up)"
_BODY = "payload FRD body frame (the allocation frame: measured or desired attitude, per control.formation_reference)"
#: npz name → (dimensions after time, units, frame, long_name).
VARIABLES: dict[str, tuple[tuple[str, ...], str, str, str]] = {
    "payload_pos": (("axis",), "m", "NED", "payload position"),
    "payload_pos_des": (("axis",), "m", "NED", "desired payload position"),
    "payload_vel": (("axis",), "m/s", "NED", "payload velocity"),
    "payload_euler": (("angle",), "rad", "NED to FRD", "payload attitude (3-2-1 Euler angles)"),
    "payload_euler_des": (("angle",), "rad", "NED to FRD", "desired payload attitude (3-2-1 Euler angles)"),
    "heli_pos": (("helicopter", "axis"), "m", "NED", "helicopter positions"),
    "heli_pos_des": (("helicopter", "axis"), "m", "NED", "helicopter reference positions (formation)"),
    "tension": (("cable",), "N", "", "cable tensions"),
    "cable_force_cmd": (("cable", "body_axis"), "N", _BODY, "commanded cable forces on the payload (allocation)"),
    "wrench_cmd": (("wrench",), "N (Fx, Fy, Fz), N m (Mx, My, Mz)", _BODY, "commanded payload wrench (top layer)"),
    "wind": (("axis",), "m/s", "NED", "wind velocity at the payload"),
    "qpos": (("qpos_index",), "m (positions), 1 (quaternions w, x, y, z), rad (hinges)", _MJ, "MuJoCo generalised positions (for replay)"),
    "payload_omega": (("body_axis",), "rad/s", "payload FRD body frame", "payload angular velocity"),
    "heli_vel": (("helicopter", "axis"), "m/s", "NED", "helicopter velocities"),
    "alloc_feasible": ((), "1", "", "the cable-force allocation was feasible (no fallback)"),
    "aero_force_body": (("body_axis",), "N", "payload FRD body frame", "container aerodynamic force"),
    "cable_active": (("cable",), "1", "", "the cable transmits force (False once a fault broke or released it)"),
}
#: Default file names of `export` (in the run folder; `storage.RUN_FILES` lists them).
EXPORT_NAMES = {"netcdf": "timeseries.nc", "csv": "timeseries.csv", "parquet": "timeseries.parquet"}


class ResultsError(ValueError):
    """A run or sweep folder that cannot be read; str(err) is one line."""


# --------------------------------------------------------------------------- runs


def _dims(name: str, arr: np.ndarray, n_time: int) -> tuple[str, ...]:
    known = VARIABLES.get(name)
    if known is not None and arr.ndim == 1 + len(known[0]) and arr.shape[:1] == (n_time,):
        return ("time", *known[0])
    first = ("time",) if arr.ndim and arr.shape[0] == n_time else (f"{name}_dim0",)
    return first + tuple(f"{name}_dim{k}" for k in range(1, arr.ndim))


def load_run(path: str | os.PathLike) -> "xr.Dataset":
    """A run folder (or its timeseries.npz) as an xarray Dataset (see the module docstring)."""
    import xarray as xr

    from multilift_mj import __version__
    from multilift_mj.run_folder import RunFolderError, load_run_folder

    folder = Path(path)
    if folder.name == "timeseries.npz":
        folder = folder.parent
    try:
        ts, summary = load_run_folder(folder)  # checked as a whole: arrays, shapes, summary
    except RunFolderError as e:
        raise ResultsError(str(e)) from None
    t = ts["t"]
    data_vars = {}
    sizes: dict[str, int] = {}
    for name, arr in ts.items():
        if name == "t":
            continue
        dims = _dims(name, arr, len(t))
        sizes.update(zip(dims, arr.shape))
        _, units, frame, long_name = VARIABLES.get(name, ((), "", "", ""))
        attrs = {"long_name": long_name or name, "units": units, "frame": frame, "npz_name": name}
        data_vars[name] = xr.Variable(dims, arr, attrs=attrs)
    coords: dict[str, Any] = {"time": xr.Variable("time", t, attrs=DIM_ATTRS["time"] | {"npz_name": "t"})}
    for dim, size in sizes.items():
        if dim in DIM_LABELS and len(DIM_LABELS[dim]) == size:
            coords[dim] = xr.Variable(dim, np.array(DIM_LABELS[dim]), attrs=DIM_ATTRS[dim])
        elif dim in ("helicopter", "cable"):
            coords[dim] = xr.Variable(dim, np.arange(1, size + 1), attrs=DIM_ATTRS[dim])
        elif dim == "qpos_index":
            coords[dim] = xr.Variable(dim, np.arange(size), attrs=DIM_ATTRS[dim])
    config = summary.get("config", {}) if isinstance(summary, dict) else {}
    rest = {k: v for k, v in summary.items() if k != "config"} if isinstance(summary, dict) else {}
    attrs = {
        "title": f"multilift_mj run {rest.get('scenario', folder.name)}",
        "scenario": str(rest.get("scenario", "")),
        "n_helicopters": int(rest.get("n_helicopters", sizes.get("helicopter", 0))),
        "summary": json.dumps(rest),
        "config": json.dumps(config),
        "frames": "NED inertial, FRD payload body, 3-2-1 Euler angles (SI units, radians); qpos in " + _MJ,
        "source": str(folder.resolve()),
        "multilift_mj_version": __version__,
    }
    if isinstance(rest.get("seed"), int) and 0 <= rest["seed"] < 2**63:
        attrs["seed"] = np.int64(rest["seed"])
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def run_summary(ds: "xr.Dataset") -> dict[str, Any]:
    """summary.json of a `load_run` dataset (without the scenario), as a dict."""
    return json.loads(ds.attrs.get("summary", "{}"))


def run_config(ds: "xr.Dataset") -> dict[str, Any]:
    """The resolved scenario of a `load_run` dataset, as a dict."""
    return json.loads(ds.attrs.get("config", "{}"))


def _labels(ds: "xr.Dataset", dim: str) -> list[str]:
    if dim in ds.coords:
        return [str(v) for v in ds.coords[dim].values]
    return [str(k) for k in range(ds.sizes[dim])]


def run_table(ds: "xr.Dataset") -> "pd.DataFrame":
    """A `load_run` dataset as one wide table: a row per sample, ``time`` then one column
    per component, named ``<variable>_<label>…`` (``heli_pos_2_D``, ``payload_euler_psi``).
    Variables not along time are left out. Column attrs (``df.attrs["units"]``) hold units."""
    import itertools

    import pandas as pd

    cols: dict[str, np.ndarray] = {"time": ds["time"].values}
    units = {"time": "s"}
    n = ds.sizes.get("time", 0)
    for name, var in ds.data_vars.items():
        if not var.dims or var.dims[0] != "time":
            continue
        flat = var.values.reshape(n, -1)
        combos = list(itertools.product(*(_labels(ds, d) for d in var.dims[1:])))
        for j, combo in enumerate(combos):
            col = "_".join([str(name), *combo])
            cols[col] = flat[:, j]
            units[col] = var.attrs.get("units", "")
    df = pd.DataFrame(cols)
    df.attrs["units"] = units
    return df


def export_run(run_dir: str | os.PathLike, fmt: str, output: str | os.PathLike | None = None) -> Path | None:
    """Write a run folder as netCDF (the Dataset, h5netcdf), CSV or Parquet (`run_table`;
    Parquet with each column's units and frame in its field metadata, the summary and
    scenario in the file's). Default output: RUN_DIR/timeseries.{nc,csv,parquet}; "-" is
    standard output (returns None). Atomic, like every file the package writes."""
    if fmt not in EXPORT_NAMES:
        raise ValueError(f"--format {fmt!r}: one of {', '.join(EXPORT_NAMES)}")
    ds = load_run(run_dir)
    to_stdout = str(output) == "-"
    out = Path(run_dir) / EXPORT_NAMES[fmt] if output is None else Path(output)
    suffix = {"netcdf": ".tmp.nc", "csv": ".tmp.csv", "parquet": ".tmp.parquet"}[fmt]

    def write(tmp: Path) -> None:
        if fmt == "netcdf":
            ds.to_netcdf(tmp, engine="h5netcdf")
        elif fmt == "csv":
            run_table(ds).to_csv(tmp, index=False, float_format=None, lineterminator="\n")
        else:
            _write_parquet_table(ds, tmp)

    if to_stdout:
        import sys
        import tempfile

        with tempfile.TemporaryDirectory(prefix="multilift.") as d:
            tmp = Path(d) / f"export{suffix}"
            write(tmp)
            sys.stdout.flush()
            with open(tmp, "rb") as fh:
                data = fh.read()
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
        return None
    with storage.atomic_path(out, suffix=suffix) as tmp:
        write(tmp)
    return out


def _write_parquet_table(ds: "xr.Dataset", path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    df = run_table(ds)
    table = pa.Table.from_pandas(df, preserve_index=False)
    fields = []
    for f in table.schema:
        var = "time" if f.name == "time" else _variable_of(ds, f.name)
        attrs = ds[var].attrs if var in ds.variables else {}
        meta = {"units": df.attrs["units"].get(f.name, ""), "frame": attrs.get("frame", ""), "variable": var}
        fields.append(f.with_metadata({k: str(v) for k, v in meta.items()}))
    meta = {"multilift_mj.summary": ds.attrs.get("summary", "{}"), "multilift_mj.config": ds.attrs.get("config", "{}")}
    table = pa.Table.from_arrays(table.columns, schema=pa.schema(fields, metadata=meta))
    pq.write_table(table, path)


def _variable_of(ds: "xr.Dataset", column: str) -> str:
    """The data variable a `run_table` column comes from (the longest name it starts with)."""
    best = ""
    for name in ds.data_vars:
        if (column == name or column.startswith(f"{name}_")) and len(str(name)) > len(best):
            best = str(name)
    return best


# --------------------------------------------------------------------------- sweeps


def _read_manifest(folder: Path) -> dict[str, Any]:
    try:
        data = json.loads((folder / "sweep.json").read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _parse_cell(text: str, kind: str) -> Any:
    """A results.csv cell back to its value (the inverse of report's CSV formatting)."""
    if text == "":
        return None
    if kind == "bool":
        return {"true": True, "false": False}.get(text.lower(), text)
    if kind == "int64":
        return int(text)
    if kind == "float64":
        return float(text)
    if kind == "list":
        return list(ast.literal_eval(text))
    return text


def _text_kind(values: list[str]) -> str:
    """A column's type from its CSV text alone (a metric `COLUMN_TYPES` does not list)."""
    vals = [v for v in values if v != ""]
    if not vals:
        return "float64"
    if all(v.lower() in ("true", "false") for v in vals):
        return "bool"
    for kind, parse in (("int64", int), ("float64", float)):
        try:
            for v in vals:
                parse(v)
        except ValueError:
            continue
        return kind
    return "string"


def _csv_table(path: Path, manifest: dict[str, Any]) -> Any:
    """results.csv as the table `report.results_table` writes to results.parquet: the
    swept keys typed by their values in the manifest, the result columns by
    `COLUMN_TYPES`, anything else by its text."""
    from multilift_mj.sweep.report import COLUMN_TYPES, column_type, results_table

    with open(path, newline="", encoding="utf-8") as fh:
        rows_text = list(csv.reader(fh))
    header, body = (rows_text[0], rows_text[1:]) if rows_text else ([], [])
    if "seed" not in header:
        raise ResultsError(f"{path}: not a sweep's results.csv (no seed column)")
    if any(len(r) != len(header) for r in body):
        raise ResultsError(f"{path}: rows of unequal length (a damaged file)")
    keys = header[: header.index("seed")]
    grid = manifest.get("grid") if isinstance(manifest.get("grid"), dict) else {}
    kinds = {}
    for j, col in enumerate(header):
        if col in COLUMN_TYPES:
            kinds[col] = COLUMN_TYPES[col]
        elif col in grid and isinstance(grid[col], list):
            kinds[col] = column_type(grid[col])
        else:
            kinds[col] = _text_kind([r[j] for r in body])
    rows = [{c: _parse_cell(v, kinds[c]) for c, v in zip(header, r)} for r in body]
    return results_table(keys, rows, types=kinds, columns=header)


def _frame(table: Any) -> "pd.DataFrame":
    """A results table as a DataFrame: numpy floats and ints (nullable Int64 where a
    value is missing), nullable booleans, strings with <NA>."""
    import pandas as pd
    import pyarrow as pa

    cols = {}
    for name, col in zip(table.column_names, table.columns):
        t = col.type
        if pa.types.is_boolean(t) or pa.types.is_null(t):
            cols[name] = pd.array(col.to_pylist(), dtype="boolean")
        elif pa.types.is_string(t) or pa.types.is_large_string(t):
            cols[name] = pd.array(col.to_pylist(), dtype="string")
        elif pa.types.is_integer(t):
            cols[name] = pd.array(col.to_pylist(), dtype="Int64") if col.null_count else col.to_numpy()
        elif pa.types.is_floating(t):
            cols[name] = col.to_numpy()
        else:
            cols[name] = pd.Series(col.to_pylist(), dtype=object)
    return pd.DataFrame(cols)


def load_sweep(path: str | os.PathLike) -> "pd.DataFrame":
    """A sweep folder, its results.parquet or its results.csv as a DataFrame (see the
    module docstring). ``df.attrs``: ``grid_keys`` (the swept keys, in grid order),
    ``sweep`` (sweep.json, the manifest, where there is one) and ``source``."""
    import pyarrow.parquet as pq

    p = Path(path)
    folder = p if p.is_dir() else p.parent
    if p.is_dir():
        csv_path, pq_path = p / "results.csv", p / "results.parquet"
        if pq_path.is_file() and (not csv_path.is_file() or pq_path.stat().st_mtime_ns >= csv_path.stat().st_mtime_ns):
            p = pq_path
        elif csv_path.is_file():
            p = csv_path
        else:
            raise ResultsError(f"{folder}: not a sweep folder (no results.csv; make one with `multilift sweep`)")
    if not p.is_file():
        raise ResultsError(f"{p}: no such file")
    manifest = _read_manifest(folder)
    try:
        table = pq.read_table(p) if p.suffix == ".parquet" else _csv_table(p, manifest)
    except ResultsError:
        raise
    except Exception as e:
        raise ResultsError(f"{p}: unreadable ({type(e).__name__}: {' '.join(str(e).split())[:120]})") from None
    meta = table.schema.metadata or {}
    keys = json.loads(meta.get(b"multilift_mj.grid_keys", b"[]"))
    df = _frame(table)
    df.attrs.update(grid_keys=keys, sweep=manifest, source=str(p))
    return df
