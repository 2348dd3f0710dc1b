"""Monte Carlo sweeps (SPEC §6): seeding, grid parsing, tables, executor independence,
failure isolation, interrupt and resume.

The physics runs are short (2–6 s of simulated hover) on a 2 × 2 grid so the file
stays well under a minute and a half on two cores.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from multilift_mj import load_sweep
from multilift_mj.config import ConfigError
from multilift_mj.constants import CABLE_TENSION_MAX_N
from multilift_mj.sweep import (
    CRASH_ENV,
    FAIL_ENV,
    RESULT_COLUMNS,
    UNSTABLE_ERROR_VALUE,
    build_tables,
    derive_seed,
    parse_grid_arg,
    plan_sweep,
    run_sweep,
    table_stats,
)

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "hover_mc_cable_angle"
GRID = {"cable.angle_deg": [35, 37], "wind.speed_mps": [2, 6]}
OVERRIDES = {"sim.duration_s": 2.0}
SEEDS = 2
HEADER = ["cable.angle_deg", "wind.speed_mps", *RESULT_COLUMNS]
#: Everything in results.csv but the timing must not depend on how the runs were executed.
DETERMINISTIC = [c for c in HEADER if c != "wall_time_s"]


def _sweep(out: Path, **kw):
    kw.setdefault("grid", GRID)
    kw.setdefault("seeds", SEEDS)
    kw.setdefault("overrides", OVERRIDES)
    return run_sweep(SCENARIO, out_dir=out, progress=False, **kw)


def _read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


def _snapshot(run_dir: Path) -> dict[str, tuple[int, bytes]]:
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(run_dir.glob("*.json"))}


@pytest.fixture(scope="module")
def parallel(tmp_path_factory):
    """The reference sweep: 2 × 2 cells × 2 seeds on 2 local worker processes."""
    return _sweep(tmp_path_factory.mktemp("parallel") / "sweep", workers=2)


# --------------------------------------------------------------------------- pure parts


def test_parse_grid_arg_types_and_errors():
    assert parse_grid_arg("cable.angle_deg=33,35") == ("cable.angle_deg", [33.0, 35.0])
    key, vals = parse_grid_arg(" wind.speed_mps = 2, 4.5 ,20")
    assert key == "wind.speed_mps" and vals == [2.0, 4.5, 20.0] and all(type(v) is float for v in vals)
    assert parse_grid_arg("helicopters.count=3,4") == ("helicopters.count", [3, 4])
    assert parse_grid_arg("noise.enabled=true,false") == ("noise.enabled", [True, False])
    for bad in (
        "cable.angle_deg",
        "=33,35",
        "cable.angle_deg=",
        "cable.angle_deg=33,,35",
        "cable.angle_dg=33",
        "cabel.angle_deg=33",
        "angle_deg=33",
        "cable.angle_deg=abc",
        "trajectory.start_ned_m=1,2",
        "sweep.seeds=1,2",
    ):
        with pytest.raises(ConfigError) as e:
            parse_grid_arg(bad)
        assert "\n" not in str(e.value) and "--grid" in str(e.value)


def test_seeds_derive_from_scenario_seed_cell_and_replicate():
    plan = plan_sweep(SCENARIO, grid=GRID, seeds=3, overrides=OVERRIDES)
    assert plan.scenario_seed == 1 and plan.n_runs == 4 * 3
    # Row-major cells (last key fastest), replicates innermost.
    assert [t.run_id for t in plan.tasks[:4]] == ["c000_r00", "c000_r01", "c000_r02", "c001_r00"]
    assert plan.tasks[3].values == {"cable.angle_deg": 35.0, "wind.speed_mps": 6.0}
    assert plan.tasks[3].overrides == {"sim.duration_s": 2.0, "cable.angle_deg": 35.0, "wind.speed_mps": 6.0}
    for t in plan.tasks:
        expected = int(np.random.SeedSequence([1, t.cell, t.replicate]).generate_state(1)[0])
        assert t.seed == expected == derive_seed(1, t.cell, t.replicate)
    assert len({t.seed for t in plan.tasks}) == plan.n_runs
    other = plan_sweep(SCENARIO, grid=GRID, seeds=3, overrides={**OVERRIDES, "sim.seed": 2})
    assert all(a.seed != b.seed for a, b in zip(plan.tasks, other.tasks))
    # The scenario's own [sweep] table: 7 angles × 10 winds × 20 seeds; --grid replaces key by key.
    full = plan_sweep(SCENARIO)
    assert (len(full.cells), full.seeds, full.n_runs) == (70, 20, 1400)
    narrowed = plan_sweep(SCENARIO, grid={"wind.speed_mps": [4]}, seeds=1)
    assert narrowed.grid == {"cable.angle_deg": [33.0, 34.0, 35.0, 36.0, 37.0, 38.0, 39.0], "wind.speed_mps": [4.0]}


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"grid": {"cable.angle_deg": [35, 95]}}, ["cable.angle_deg", "95"]),
        ({"grid": {"wind.speed_mps": [-1]}}, ["wind.speed_mps", "-1"]),
        ({"grid": {"cable.angle_deg": []}}, ["cable.angle_deg", "non-empty"]),
        ({"grid": {"cable.angle_deg": [35, 35]}}, ["repeat"]),
        ({"grid": {"sim.seed": [1, 2]}}, ["--seeds"]),
        ({"overrides": {"cable.angle_deg": 36}}, ["--set cable.angle_deg", "swept"]),
        ({"overrides": {"sim.duration_s": -2}}, ["sim.duration_s"]),
        ({"seeds": 0}, ["--seeds"]),
        ({"workers": 0}, ["--workers"]),
    ],
)
def test_bad_input_raises_before_anything_is_written(tmp_path, kwargs, words):
    out = tmp_path / "sweep"
    with pytest.raises(ConfigError) as e:
        _sweep(out, **kwargs)
    msg = str(e.value)
    assert "\n" not in msg and all(w in msg for w in words), msg
    assert not out.exists()


def _synthetic_rows():
    """A 2-wind × 3-angle sweep with known numbers (no physics)."""
    rows = []
    pos = {(2.0, 33.0): [0.1, 0.3], (2.0, 35.0): [0.2, 0.2], (2.0, 37.0): [0.4, 0.6], (4.0, 33.0): [1.0, 2.0], (4.0, 35.0): [0.5, 0.7], (4.0, 37.0): [0.9, 1.1]}
    for (v, a), errs in pos.items():
        for rep, e in enumerate(errs):
            rows.append({"wind.speed_mps": v, "cable.angle_deg": a, "stability_code": 0.0, "mean_pos_err_m": e, "mean_att_err_deg": 10 * e, "status": "ok"})
    # (V = 4, 33°): the second replicate went unstable (its own errors are tiny: the 1000 rule must win)
    # and a third one failed (excluded from every statistic, counted in the note).
    rows[7].update(stability_code=1.0, mean_pos_err_m=0.01, mean_att_err_deg=0.02)
    rows.append({"wind.speed_mps": 4.0, "cable.angle_deg": 33.0, "stability_code": None, "mean_pos_err_m": None, "status": "failed", "error": "RuntimeError: boom"})
    # (V = 2, 37°): one replicate lost a cable (0.5).
    rows[5]["stability_code"] = 0.5
    return rows


def test_table_statistics_and_the_1000_rule():
    grid = {"cable.angle_deg": [33.0, 35.0, 37.0], "wind.speed_mps": [2.0, 4.0]}
    rows = _synthetic_rows()
    pos = table_stats(rows, grid, "mean_pos_err_m")
    assert pos.row_key == "wind.speed_mps" and pos.col_keys == ["cable.angle_deg"]  # wind rows even when listed second
    assert pos.row_values == [2.0, 4.0] and pos.col_values == [(33.0,), (35.0,), (37.0,)]
    np.testing.assert_allclose(pos.mean[0], [0.2, 0.2, 0.5])
    assert pos.mean[1, 0] == pytest.approx((1.0 + UNSTABLE_ERROR_VALUE) / 2)
    assert pos.std[1, 0] == pytest.approx(np.std([1.0, UNSTABLE_ERROR_VALUE], ddof=1))
    assert pos.count[1, 0] == 2  # the failed run is not counted
    att = table_stats(rows, grid, "mean_att_err_deg")
    assert att.mean[1, 0] == pytest.approx((10.0 + 1000.0) / 2)
    stab = table_stats(rows, grid, "stability_code")
    np.testing.assert_allclose(stab.mean, [[0, 0, 0.25], [0.5, 0, 0]])
    # Wind not swept: the first key gives the rows, one column.
    one = table_stats([r for r in rows if r["wind.speed_mps"] == 2.0], {"cable.angle_deg": grid["cable.angle_deg"]}, "mean_pos_err_m")
    assert one.row_key == "cable.angle_deg" and one.mean.shape == (3, 1)


def test_tables_markdown_shape():
    grid = {"cable.angle_deg": [33.0, 35.0, 37.0], "wind.speed_mps": [2.0, 4.0]}
    text = build_tables(_synthetic_rows(), grid, title="Synthetic")
    assert "13 runs: 12 ok, 1 failed" in text and "1000" in text
    blocks = [b for b in text.split("\n## ")[1:]]
    assert len(blocks) == 3
    assert [b.splitlines()[0] for b in blocks] == [
        "Stability (mean stability code: 0 stable, 0.5 a cable went slack, 1 unstable)",
        "Average position error (m)",
        "Average attitude error (deg)",
    ]
    for block in blocks:
        lines = [ln for ln in block.splitlines() if ln.startswith("|")]
        cells = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]
        assert cells[0] == ["V (m/s)", "stat", "33°", "35°", "37°"]
        body = cells[2:]
        assert [r[:2] for r in body] == [["2", "Mean"], ["2", "Std"], ["4", "Mean"], ["4", "Std"]]
        assert all(len(r) == 5 for r in body)
    pos_rows = [ln for ln in blocks[1].splitlines() if ln.startswith("| 4 | Mean")]
    assert pos_rows[0].split("|")[3].strip() == f"{(1.0 + 1000.0) / 2:.3f}"


# --------------------------------------------------------------------------- sweeps


def test_parallel_sweep_writes_every_output(parallel):
    r = parallel
    assert (r.n_runs, r.n_ok, r.n_failed, r.n_skipped) == (8, 8, 0, 0)
    header, rows = _read_csv(r.results_csv)
    assert header == HEADER
    assert len(rows) == 8
    plan = plan_sweep(SCENARIO, grid=GRID, seeds=SEEDS, overrides=OVERRIDES)
    for row, task in zip(rows, plan.tasks):  # sorted by (cell, replicate)
        assert float(row["cable.angle_deg"]) == task.values["cable.angle_deg"]
        assert float(row["wind.speed_mps"]) == task.values["wind.speed_mps"]
        assert int(row["seed"]) == task.seed
        assert row["status"] == "ok" and row["error"] == ""
        # A 2 s hover at equilibrium: stable, cables taut and under capacity, the 26 m separation kept.
        assert float(row["stability_code"]) == 0.0
        assert 2000 * 9.81 / 4 < float(row["max_tension_N"]) < CABLE_TENSION_MAX_N
        assert float(row["min_separation_m"]) > 26.0
        assert 0 < float(row["mean_pos_err_m"]) < 1.0
    # Replicates of one cell differ: the derived seeds reach the noise and the turbulence.
    assert rows[0]["mean_pos_err_m"] != rows[1]["mean_pos_err_m"]
    runs = sorted(p.name for p in (r.out_dir / "runs").glob("*.json"))
    assert runs == [f"c{c:03d}_r{k:02d}.json" for c in range(4) for k in range(2)]
    rec = json.loads((r.out_dir / "runs" / "c002_r01.json").read_text())
    assert rec["values"] == {"cable.angle_deg": 37.0, "wind.speed_mps": 2.0}
    assert rec["seed"] == derive_seed(1, 2, 1) == rec["summary"]["seed"]
    assert rec["status"] == "ok" and "config" not in rec["summary"]
    assert not list((r.out_dir / "runs").glob(".*.tmp"))
    manifest = json.loads(r.manifest.read_text())
    assert manifest["status"] == "complete" and manifest["seeds"] == 2 and manifest["overrides"] == OVERRIDES
    assert manifest["grid"] == {"cable.angle_deg": [35.0, 37.0], "wind.speed_mps": [2.0, 6.0]}
    assert manifest["counts"] == {"runs": 8, "ok": 8, "failed": 0, "missing": 0, "skipped": 0}
    text = r.tables.read_text()
    assert text.count("| V (m/s) | stat | 35° | 37° |") == 3
    for stem in ("stability", "pos_err", "att_err"):
        assert (r.out_dir / f"heatmap_{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_records_equal_standalone_runs_from_their_seeds(parallel):
    """Workers reset kept simulations (`run.reuse`): every record equals a fresh build of
    its task's scenario and seed, bit for bit (JSON round trip of the summary)."""
    from multilift_mj.run import run_scenario
    from multilift_mj.sweep.plan import task_scenario

    plan = plan_sweep(SCENARIO, grid=GRID, seeds=SEEDS, overrides=OVERRIDES)
    for task in plan.tasks:
        rec = json.loads((parallel.out_dir / "runs" / f"{task.run_id}.json").read_text())
        fresh = run_scenario(task_scenario(task), seed=task.seed).summary
        fresh = json.loads(json.dumps({k: v for k, v in fresh.items() if k not in ("config", "wall_time_s", "realtime_factor")}))
        got = {k: v for k, v in rec["summary"].items() if k not in ("wall_time_s", "realtime_factor")}
        assert got == fresh, task.run_id


def _columns(rows, cols):
    return [[row[c] for c in cols] for row in rows]


def test_one_worker_gives_the_same_results(parallel, tmp_path):
    serial = _sweep(tmp_path / "serial", workers=1)
    _, a = _read_csv(parallel.results_csv)
    _, b = _read_csv(serial.results_csv)
    assert _columns(a, DETERMINISTIC) == _columns(b, DETERMINISTIC)


@pytest.mark.slow  # a Dask LocalCluster starts in ~10 s on 2 shared cores (make test-slow, CI)
def test_dask_local_cluster_gives_the_same_results(parallel, tmp_path):
    pytest.importorskip("distributed")
    dask = _sweep(tmp_path / "dask", workers=2, scheduler="local")
    assert dask.n_ok == 8
    assert "Dask LocalCluster" in json.loads(dask.manifest.read_text())["executor"]
    _, a = _read_csv(parallel.results_csv)
    _, b = _read_csv(dask.results_csv)
    assert _columns(a, DETERMINISTIC) == _columns(b, DETERMINISTIC)


def test_resume_refuses_a_different_sweep(parallel):
    out = parallel.out_dir
    before = _snapshot(out / "runs")
    for kwargs, word in (
        ({"seeds": 3}, "seeds"),
        ({"overrides": {"sim.duration_s": 3.0}}, "overrides"),
        ({"grid": {"cable.angle_deg": [35, 36], "wind.speed_mps": [2, 6]}}, "grid"),
    ):
        with pytest.raises(ConfigError, match=f"cannot resume: {word} differs"):
            _sweep(out, resume=True, **kwargs)
    with pytest.raises(ConfigError, match="already holds a sweep"):
        _sweep(out)  # a fresh sweep must not silently overwrite finished runs
    again = _sweep(out, resume=True)  # the same sweep: nothing left to run
    assert (again.n_skipped, again.n_ok) == (8, 8)
    assert _snapshot(out / "runs") == before


@pytest.mark.slow  # two sweeps with worker processes: ~15 s on 2 shared cores (make test-slow, CI)
def test_failing_run_is_isolated_and_retried_on_resume(tmp_path, monkeypatch):
    out = tmp_path / "sweep"
    monkeypatch.setenv(FAIL_ENV, "c001_r00")
    r = _sweep(out, seeds=1, workers=2)
    assert (r.n_runs, r.n_ok, r.n_failed) == (4, 3, 1)
    _, rows = _read_csv(r.results_csv)
    assert [row["status"] for row in rows] == ["ok", "failed", "ok", "ok"]
    assert rows[1]["error"].startswith("RuntimeError: forced failure of c001_r00")
    assert rows[1]["mean_pos_err_m"] == "" and rows[0]["mean_pos_err_m"] != ""
    rec = json.loads((out / "runs" / "c001_r00.json").read_text())
    assert rec["status"] == "failed" and "Traceback" in rec["traceback"]
    assert "4 runs: 3 ok, 1 failed" in r.tables.read_text()
    # Resume retries the failed run only; the finished ones are left untouched.
    monkeypatch.delenv(FAIL_ENV)
    ok_before = {k: v for k, v in _snapshot(out / "runs").items() if k != "c001_r00.json"}
    again = _sweep(out, seeds=1, workers=2, resume=True)
    assert (again.n_skipped, again.n_ok, again.n_failed) == (3, 4, 0)
    after = _snapshot(out / "runs")
    assert {k: after[k] for k in ok_before} == ok_before
    _, rows = _read_csv(again.results_csv)
    assert [row["status"] for row in rows] == ["ok"] * 4


def test_worker_crash_is_isolated(tmp_path, monkeypatch):
    monkeypatch.setenv(CRASH_ENV, "c002_r00")
    r = _sweep(tmp_path / "sweep", seeds=1, workers=1)
    assert (r.n_ok, r.n_failed) == (3, 1)
    _, rows = _read_csv(r.results_csv)
    assert [row["status"] for row in rows] == ["ok", "ok", "failed", "ok"]
    assert rows[2]["error"].startswith("WorkerCrash")


_CHILD = """
import json, sys
from pathlib import Path
from multilift_mj.sweep import run_sweep
kw = json.loads(sys.argv[1])
try:
    run_sweep(kw.pop("scenario"), out_dir=Path(kw.pop("out")), progress=False, **kw)
except KeyboardInterrupt:
    sys.exit(130)
"""


# SIGTERM takes the same path as SIGINT after the handler: ~20 s each, the second in make test-slow.
@pytest.mark.parametrize(
    "signum", [signal.SIGINT, pytest.param(signal.SIGTERM, marks=pytest.mark.slow)], ids=["SIGINT", "SIGTERM"]
)
def test_killed_sweep_resumes_without_loss_or_duplicates(tmp_path, signum):
    out = tmp_path / "sweep"
    grid = {"cable.angle_deg": [35, 37, 39], "wind.speed_mps": [2, 6]}
    kw = {"grid": grid, "seeds": 2, "overrides": {"sim.duration_s": 6.0}}
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    args = json.dumps({"scenario": SCENARIO, "out": str(out), "workers": 1, **kw})
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, args], cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while len(list((out / "runs").glob("c*.json"))) < 2:
            assert proc.poll() is None and time.monotonic() < deadline, "sweep did not start"
            time.sleep(0.05)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "--resume" in err and f"--out {out}" in err
    finished = _snapshot(out / "runs")
    assert 2 <= len(finished) < 12, "the sweep should have been stopped part-way"
    assert not list((out / "runs").glob(".*.tmp"))
    assert json.loads((out / "sweep.json").read_text())["status"] == "interrupted"
    _, rows = _read_csv(out / "results.csv")
    assert len(rows) == len(finished) and all(r["status"] == "ok" for r in rows)
    assert len(load_sweep(out / "results.parquet")) == len(rows)  # written beside the CSV, also when interrupted

    resumed = run_sweep(SCENARIO, out_dir=out, workers=2, resume=True, progress=False, **kw)
    assert (resumed.n_runs, resumed.n_ok, resumed.n_skipped) == (12, 12, len(finished))
    after = _snapshot(out / "runs")
    assert {k: after[k] for k in finished} == finished  # finished runs not re-run nor rewritten
    _, rows = _read_csv(resumed.results_csv)
    assert load_sweep(out)["seed"].tolist() == [int(r["seed"]) for r in rows]
    plan = plan_sweep(SCENARIO, **kw)
    assert [int(r["seed"]) for r in rows] == [t.seed for t in plan.tasks]  # one row per run, in order
    assert len({(r["cable.angle_deg"], r["wind.speed_mps"], r["seed"]) for r in rows}) == 12
