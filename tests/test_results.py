"""Results as data (multilift_mj.results): a run folder as an xarray Dataset, its
exports (netCDF, CSV, Parquet), a sweep as a DataFrame and its results.parquet, and
the example that draws a sweep's heat map with pandas."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import xarray as xr

import multilift_mj
from multilift_mj import storage
from multilift_mj.cli import main
from multilift_mj.results import VARIABLES, load_run, run_config, run_summary, run_table
from multilift_mj.sweep import FAIL_ENV, RESULT_COLUMNS, run_sweep
from multilift_mj.sweep.report import _csv_cell

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "hover_mc_cable_angle"
GRID = {"cable.angle_deg": [35, 37], "wind.speed_mps": [2, 6]}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from multilift_mj.config import load_scenario
    from multilift_mj.run import run_scenario

    out = tmp_path_factory.mktemp("run") / "hover"
    storage.write_run(out, run_scenario(load_scenario(SCENARIO, {"sim.duration_s": 2.0})))
    return out


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    """2 × 2 cells × 1 seed of 1 s; run c001_r00 fails (an error text beside empty ones)."""
    out = tmp_path_factory.mktemp("sweep") / "sweep"
    old = os.environ.get(FAIL_ENV)
    os.environ[FAIL_ENV] = "c001_r00"
    try:
        run_sweep(SCENARIO, grid=GRID, seeds=1, overrides={"sim.duration_s": 1.0}, workers=2, out_dir=out, progress=False)
    finally:
        if old is None:
            os.environ.pop(FAIL_ENV, None)
        else:
            os.environ[FAIL_ENV] = old
    return out


# --------------------------------------------------------------------------- runs


def test_load_run_matches_the_npz_with_named_dims_and_units(run_dir):
    ds = multilift_mj.load_run(run_dir)  # the lazy export of the package root
    assert multilift_mj.load_run is load_run and "load_sweep" in dir(multilift_mj)
    npz = storage.load_timeseries(run_dir)
    assert set(ds.data_vars) == set(npz) - {"t"}
    for name, arr in npz.items():
        var = ds["time"] if name == "t" else ds[name]
        assert var.dtype == arr.dtype and var.shape == arr.shape, name
        assert np.array_equal(var.values, arr, equal_nan=True), name
        assert var.attrs["units"], name
        if name in VARIABLES:
            assert var.dims == ("time", *VARIABLES[name][0]), name
    n = npz["heli_pos"].shape[1]
    assert ds.sizes["helicopter"] == ds.sizes["cable"] == n == ds.attrs["n_helicopters"]
    assert list(ds.axis.values) == ["N", "E", "D"] and list(ds.angle.values) == ["phi", "theta", "psi"]
    assert list(ds.body_axis.values) == ["F", "R", "D"] and list(ds.helicopter.values) == list(range(1, n + 1))
    assert ds.payload_pos.attrs["units"] == "m" and ds.payload_pos.attrs["frame"] == "NED"
    assert ds.payload_euler.attrs["units"] == "rad" and ds.tension.attrs["units"] == "N"
    assert ds.cable_force_cmd.dims == ("time", "cable", "body_axis") and "FRD" in ds.cable_force_cmd.attrs["frame"]
    assert ds.qpos.dims == ("time", "qpos_index") and "MuJoCo" in ds.qpos.attrs["frame"]
    assert ds.time.attrs["units"] == "s"
    # Selecting by label: helicopter 2's down position is column (1, 2) of the npz array.
    assert np.array_equal(ds.heli_pos.sel(helicopter=2, axis="D").values, npz["heli_pos"][:, 1, 2])
    summary = storage.load_summary(run_dir)
    assert run_config(ds) == json.loads(json.dumps(summary["config"]))
    assert run_summary(ds) == {k: v for k, v in summary.items() if k != "config"}
    assert ds.attrs["scenario"] == SCENARIO and int(ds.attrs["seed"]) == summary["seed"]
    assert all(isinstance(v, (str, int, np.integer)) for v in ds.attrs.values())  # netCDF-writable


def test_load_run_keeps_arrays_it_does_not_know(tmp_path, run_dir):
    npz = storage.load_timeseries(run_dir)
    k = len(npz["t"])
    storage.write_npz(tmp_path / "timeseries.npz", {**npz, "extra": np.arange(2 * k).reshape(k, 2), "const": np.ones(5)})
    ds = load_run(tmp_path / "timeseries.npz")  # the file, without summary.json
    assert ds.extra.dims == ("time", "extra_dim1") and ds.const.dims == ("const_dim0",)
    assert np.array_equal(ds.extra.values, np.arange(2 * k).reshape(k, 2)) and run_summary(ds) == {}


def test_export_netcdf_reads_back_identical(run_dir, tmp_path, capsys):
    out = tmp_path / "run.nc"
    assert main(["export", str(run_dir), "--format", "netcdf", "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    with xr.open_dataset(out, engine="h5netcdf") as back:
        xr.testing.assert_identical(back.load(), load_run(run_dir))


def test_export_csv_and_parquet_are_one_wide_table(run_dir, tmp_path):
    ds = load_run(run_dir)
    table = run_table(ds)
    n = ds.sizes["helicopter"]
    assert table.shape[0] == ds.sizes["time"] and table.columns[0] == "time"
    assert {"payload_pos_N", "payload_euler_psi", f"heli_pos_{n}_D", "cable_force_cmd_1_F", "wrench_cmd_Mz", "qpos_0", "alloc_feasible"} <= set(table.columns)
    assert np.array_equal(table[f"heli_pos_{n}_D"], ds.heli_pos.values[:, n - 1, 2])
    assert main(["export", str(run_dir), "--format", "csv"]) == 0  # default: RUN_DIR/timeseries.csv
    back = pd.read_csv(run_dir / "timeseries.csv")
    assert list(back.columns) == list(table.columns)
    assert np.array_equal(back.to_numpy(float), table.to_numpy(float), equal_nan=True)  # exact: shortest round-trip floats
    assert main(["export", str(run_dir), "--format", "parquet", "-o", str(tmp_path / "ts.parquet")]) == 0
    pt = pq.read_table(tmp_path / "ts.parquet")
    pd.testing.assert_frame_equal(pt.to_pandas(), table)
    meta = pt.schema.field("heli_pos_1_N").metadata
    assert meta[b"units"] == b"m" and meta[b"frame"] == b"NED" and meta[b"variable"] == b"heli_pos"
    assert pt.schema.field("payload_pos_des_D").metadata[b"variable"] == b"payload_pos_des"
    assert json.loads(pt.schema.metadata[b"multilift_mj.config"])["scenario"]["name"] == SCENARIO
    # The exports are part of the run folder: a new run may replace it as a whole.
    storage.check_run_dir(run_dir)


def test_export_to_stdout_and_bad_input(run_dir, tmp_path, capfd):
    assert main(["export", str(run_dir), "--format", "csv", "-o", "-"]) == 0
    out = capfd.readouterr().out
    assert out.startswith("time,payload_pos_N,") and len(out.splitlines()) == load_run(run_dir).sizes["time"] + 1
    assert main(["export", str(tmp_path), "--format", "netcdf"]) == 2
    err = capfd.readouterr().err
    assert "not a run folder" in err and len(err.strip().splitlines()) == 1
    (tmp_path / "timeseries.npz").write_bytes(b"not a zip")
    assert main(["export", str(tmp_path)]) == 2 and "unreadable" in capfd.readouterr().err
    assert main(["export", str(run_dir), "-o", str(tmp_path)]) == 2 and "is a folder" in capfd.readouterr().err


# --------------------------------------------------------------------------- sweeps


def _csv_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_results_parquet_reads_back_equal_to_the_csv(sweep_dir):
    header, rows = _csv_rows(sweep_dir / "results.csv")
    table = pq.read_table(sweep_dir / "results.parquet")
    assert table.column_names == header == list(GRID) + list(RESULT_COLUMNS)
    assert table.num_rows == len(rows) == 4
    for j, name in enumerate(header):
        assert [_csv_cell(v) for v in table.column(name).to_pylist()] == [r[j] for r in rows], name
    errors = table.column("error").to_pylist()
    assert errors[0] is None and errors[1].startswith("RuntimeError: forced failure")  # empty text is null
    assert table.column("mean_pos_err_m").to_pylist()[1] is None  # the failed run has no metrics
    assert str(table.schema.field("separation_violated").type) == "bool" and str(table.schema.field("seed").type) == "int64"


def test_load_sweep_one_row_per_run_grid_keys_as_typed_columns(sweep_dir):
    df = multilift_mj.load_sweep(sweep_dir)
    _, rows = _csv_rows(sweep_dir / "results.csv")
    assert len(df) == len(rows) and list(df.columns[:2]) == list(GRID)
    assert df.attrs["grid_keys"] == list(GRID) and df.attrs["sweep"]["seeds"] == 1
    assert df.attrs["source"].endswith("results.parquet")
    assert str(df["cable.angle_deg"].dtype) == "float64" and str(df["seed"].dtype) == "int64"
    assert str(df["mean_pos_err_m"].dtype) == "float64" and str(df["separation_violated"].dtype) == "boolean"
    assert str(df["status"].dtype) == "string" and list(df.status) == ["ok", "failed", "ok", "ok"]
    assert df.error.isna().tolist() == [True, False, True, True]
    assert df.groupby("cable.angle_deg").size().to_dict() == {35.0: 2, 37.0: 2}
    # results.csv (an older sweep, or pointed at) gives the same frame.
    from_csv = multilift_mj.load_sweep(sweep_dir / "results.csv")
    pd.testing.assert_frame_equal(from_csv, df)
    assert from_csv.attrs["grid_keys"] == list(GRID)


def test_load_sweep_without_parquet_or_manifest(sweep_dir, tmp_path):
    (tmp_path / "results.csv").write_bytes((sweep_dir / "results.csv").read_bytes())  # no sweep.json beside it
    df = multilift_mj.load_sweep(tmp_path)
    pd.testing.assert_frame_equal(df, multilift_mj.load_sweep(sweep_dir))
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="not a sweep folder"):
        multilift_mj.load_sweep(tmp_path / "empty")
    with pytest.raises(ValueError, match="no such file"):
        multilift_mj.load_sweep(tmp_path / "nothing.parquet")


def test_sweep_heatmap_example_runs_on_a_tiny_sweep(sweep_dir, tmp_path):
    png = tmp_path / "heatmap.png"
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "sweep_heatmap.py"), str(sweep_dir), str(png)],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"wrote {png}" in p.stdout
    assert "cable.angle_deg" in p.stdout  # the pivoted table is printed
