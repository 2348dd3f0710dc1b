"""Reliability (issue 17): the bad-input contract everywhere, run folders written as a
whole, sweep records that cannot be mixed or mislabelled, output targets written
through, signals.

The contract (README): bad input prints one line naming the file/option, key and value,
exits 2 and writes nothing. Most checks here validate without simulating; the few runs
are fractions of a second of simulated hover.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from multilift_mj import storage, toml_text
from multilift_mj.cli import main
from multilift_mj.config import ConfigError, load_scenario, max_helicopters
from multilift_mj.sweep import plan_sweep, read_records, run_sweep
from multilift_mj.sweep import records as sweep_records

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "hover_mc_cable_angle"
SHORT = ["--set", "sim.duration_s=0.1", "--no-plots"]


def _cli(capsys, *args: str) -> tuple[int, list[str], str]:
    """main(args) in this process: (exit status, non-blank stderr lines, stdout)."""
    rc = main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, [ln for ln in cap.err.splitlines() if ln.strip()], cap.out


def _assert_bad_input(rc: int, err: list[str], *words: str) -> None:
    assert rc == 2, err
    assert len(err) == 1 and err[0].startswith("multilift: error: "), err
    assert "Traceback" not in err[0] and all(w in err[0] for w in words), err


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "overrides, words",
    [
        ({"sim.duration_s": float("inf")}, ["sim.duration_s = inf", "finite"]),
        ({"payload.mass_kg": float("inf")}, ["payload.mass_kg = inf"]),
        ({"trajectory.start_ned_m": [float("nan"), 0.0, -10.0]}, ["trajectory.start_ned_m = [nan, 0.0, -10.0]"]),
        ({"sim.physics_dt_s": 1e-300}, ["sim.physics_dt_s = 1e-300"]),  # passed the integer-ratio check and hung
        ({"wind.from_deg": float("inf")}, ["wind.from_deg = inf"]),
        ({"wind.from_deg": 1e9}, ["wind.from_deg = 1000000000.0"]),
        ({"wind.speed_mps": 1e6}, ["wind.speed_mps"]),
        ({"trajectory.yaw_deg": float("nan")}, ["trajectory.yaw_deg = nan"]),
        ({"trajectory.altitude_m": 1e300}, ["trajectory.altitude_m"]),
        ({"cable.damping_ns_per_m": float("inf")}, ["cable.damping_ns_per_m = inf"]),
        ({"control.pos_omega": float("nan")}, ["control.pos_omega = nan"]),
        ({"stability.max_pos_err_m": float("inf")}, ["stability.max_pos_err_m = inf"]),
        ({"sim.duration_s": 1e9}, ["sim.duration_s", "GiB", "record_every"]),
        ({"sim.duration_s": 0.01}, ["sim.duration_s = 0.01", "one control step"]),
        ({"cable.length_m": 10.0}, ["helicopters.count = 4", "min_separation_m"]),  # 26 m apart on 10 m cables: never
        ({"helicopters.count": 32, "cable.length_m": 20.0}, ["helicopters.count = 32"]),
        ({"payload.mass_kg": 20000.0}, ["payload.mass_kg = 20000.0", "cables can carry"]),
        ({"scenario.name": "../../etc"}, ["scenario.name"]),
        ({"scenario.name": ""}, ["scenario.name"]),
        ({"sim.seed": 2**64}, ["sim.seed"]),
        ({"payload.mass_kg": 10**400}, ["payload.mass_kg", "finite"]),  # float() overflow
    ],
)
def test_bad_values_are_config_errors(overrides, words):
    with pytest.raises(ConfigError) as e:
        load_scenario(SCENARIO, overrides)
    msg = str(e.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


def test_absent_means_nan_only_where_the_default_is_nan():
    sc = load_scenario(SCENARIO, {"cable.damping_ns_per_m": float("nan")})  # nan = the SPEC formula
    assert sc.cable.damping(sc.payload.mass_kg) > 0
    for name in ("hover_mc_cable_angle", "hover_mc_stiffness", "transport_4heli", "transport_6heli"):
        load_scenario(name)  # the shipped scenarios stay valid


def test_separation_bound_is_geometric():
    assert max_helicopters(50.0, 26.0) >= 32 > max_helicopters(20.0, 26.0)
    assert max_helicopters(10.0, 26.0) == 1 and max_helicopters(10.0, 0.0) > 1000


@pytest.mark.parametrize(
    "sets, words",
    [
        (["sim.duration_s=inf"], ["sim.duration_s = inf"]),
        (["trajectory.start_ned_m=[nan,0,-10]"], ["trajectory.start_ned_m"]),
        (["sim.physics_dt_s=1e-300"], ["sim.physics_dt_s"]),
        (["payload.mass_kg=inf"], ["payload.mass_kg = inf"]),
    ],
)
def test_cli_run_bad_value_exit_2_nothing_written(capsys, tmp_path, sets, words):
    out = tmp_path / "run"
    rc, err, _ = _cli(capsys, "run", SCENARIO, "--out", out, "--no-plots", *[x for s in sets for x in ("--set", s)])
    _assert_bad_input(rc, err, *words)
    assert not out.exists()


def _bad_table(tmp_path: Path, kind: str) -> Path:
    p = tmp_path / f"{kind}.csv"
    if kind == "bytes":
        p.write_bytes(b"alpha_deg,beta_deg,CX,CY,CZ,Cl,Cm,Cn\n\xff\xfe\x00garbage\n")
    else:
        p.write_text("alpha_deg,beta_deg,CX,CY,CZ,Cl,Cm,Cn\n0,0,1,0,0,0,0,0\n")  # not a full grid
    return p


@pytest.mark.parametrize("kind", ["bytes", "grid"])
def test_bad_aero_table_found_before_any_work(capsys, tmp_path, kind):
    table = _bad_table(tmp_path, kind)
    out = tmp_path / "run"
    rc, err, _ = _cli(capsys, "run", SCENARIO, "--out", out, "--set", f"aero.table='{table}'", *SHORT)
    _assert_bad_input(rc, err, "aero.table", str(table))
    assert not out.exists()
    with pytest.raises(ConfigError, match="aero.table"):
        plan_sweep(SCENARIO, grid={"wind.speed_mps": [2]}, seeds=1, overrides={"aero.table": str(table)})


def test_bad_out_targets_found_before_the_simulation(capsys, tmp_path):
    a_file = tmp_path / "file.txt"
    a_file.write_text("keep me")
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("keep me too")
    for out, words in ((a_file, ["exists and is not a folder"]), (a_file / "sub", ["is not a folder"]), (foreign, ["thesis.tex", "not part of a run"])):
        t0 = time.perf_counter()
        rc, err, _ = _cli(capsys, "run", SCENARIO, "--out", out, "--set", "sim.duration_s=600", "--no-plots")
        _assert_bad_input(rc, err, str(out), *words)
        assert time.perf_counter() - t0 < 20  # refused up front, not after a 600 s simulation
    assert a_file.read_text() == "keep me" and (foreign / "thesis.tex").read_text() == "keep me too"
    assert sorted(p.name for p in foreign.iterdir()) == ["thesis.tex"]
    rc, err, _ = _cli(capsys, "model", SCENARIO, "-o", tmp_path)
    _assert_bad_input(rc, err, "is a folder")
    with pytest.raises(ConfigError, match="exists and is not a folder"):
        run_sweep(SCENARIO, out_dir=a_file, grid={"wind.speed_mps": [2]}, seeds=1, progress=False)


def test_other_commands_check_their_options(capsys, tmp_path):
    run_dir = tmp_path / "no_run"
    run_dir.mkdir()
    cases = [
        (["bench", "--repeats", "0"], ["--repeats = 0"]),
        (["bench", "--out", tmp_path], ["--out", "is a folder"]),
        (["bench", "--sweep-runs", "-1"], ["--sweep-runs = -1"]),
        (["bench", "--workers", "0"], ["--workers = 0"]),
        (["wind", "--dt", "inf"], ["--dt = inf"]),
        (["wind", "--duration", "nan"], ["--duration = nan"]),
        (["wind", "--W20", "-1"], ["--W20 = -1.0"]),
        (["wind", "--duration", "1e7", "--dt", "1e-3"], ["samples"]),
        (["wind", "--out", tmp_path / "f"], ["--out"]),
        (["plot", run_dir], ["not a run folder"]),
        (["render", run_dir], ["not a run folder"]),
        (["analyze", "moment-response", "--scenario", "nope"], ["nope"]),
        (["validate", "--out", tmp_path / "f"], ["--out"]),
    ]
    (tmp_path / "f").write_text("")
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    (damaged / "timeseries.npz").write_bytes(b"PK\x03\x04 not a zip")
    cases += [(["plot", damaged], ["timeseries.npz: unreadable"]), (["render", damaged], ["timeseries.npz: unreadable"])]
    cases += [(["sweep", SCENARIO, "--seeds", "100000000", "--out", tmp_path / "sw"], ["--seeds = 100000000", "at most"])]
    for args, words in cases:
        rc, err, _ = _cli(capsys, *args)
        _assert_bad_input(rc, err, *words)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("rel") / "run"
    assert main(["run", SCENARIO, "--out", str(out), *SHORT]) == 0
    return out


def test_render_options_checked(capsys, run_dir, tmp_path):
    for args, words in (
        (["--fps", "0"], ["--fps = 0"]),
        (["--speed", "inf"], ["--speed = inf"]),
        (["--speed", "nan"], ["--speed = nan"]),
        (["--size", "20000x20000"], ["--size"]),
        (["-o", tmp_path], ["is a folder"]),
        (["-o", "-"], ["standard output"]),
    ):
        rc, err, _ = _cli(capsys, "render", run_dir, *args)
        _assert_bad_input(rc, err, *words)
    assert not list(run_dir.glob("*.mp4"))


def test_missing_gl_library_is_named_before_any_simulation(capsys, tmp_path, monkeypatch, run_dir):
    import ctypes.util

    real = ctypes.util.find_library
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None if name == "OSMesa" else real(name))
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    rc, err, _ = _cli(capsys, "render", run_dir)
    _assert_bad_input(rc, err, "MUJOCO_GL=osmesa", "libosmesa6", "MUJOCO_GL=egl")
    out = tmp_path / "run"
    rc, err, _ = _cli(capsys, "run", SCENARIO, "--out", out, "--video", *SHORT)
    _assert_bad_input(rc, err, "MUJOCO_GL=osmesa")
    assert not out.exists()


# --------------------------------------------------------------------------- run folders


def _fake_result(tag: str) -> SimpleNamespace:
    return SimpleNamespace(model_xml=f"<mujoco model='{tag}'/>\n", timeseries={"t": np.arange(3.0)}, summary={"tag": tag})


def _old_run(path: Path) -> dict[str, bytes]:
    storage.write_run(path, _fake_result("old"))
    (path / "plots").mkdir()
    (path / "plots" / "tension.png").write_bytes(b"png")
    (path / "video.mp4").write_bytes(b"mp4")
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def _hidden_siblings(path: Path) -> list[str]:
    return sorted(p.name for p in path.parent.iterdir() if p.name.startswith(f".{path.name}."))


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_rerun_replaces_the_whole_folder(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(storage, "_exchange", lambda a, b: False)
    out = tmp_path / "run"
    _old_run(out)
    storage.write_run(out, _fake_result("new"))
    assert sorted(p.name for p in out.iterdir()) == ["model.xml", "summary.json", "timeseries.npz"]  # no stale plots, video
    assert "new" in (out / "model.xml").read_text() and storage.load_summary(out) == {"tag": "new"}
    assert _hidden_siblings(out) == []


def test_failed_write_leaves_the_old_folder_untouched(tmp_path, monkeypatch):
    out = tmp_path / "run"
    before = _old_run(out)

    def full_disk(path, arrays):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(storage, "write_npz", full_disk)
    with pytest.raises(OSError, match="No space"):
        storage.write_run(out, _fake_result("new"))
    after = {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    assert after == before and _hidden_siblings(out) == []


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_leftovers_of_killed_writers_are_cleaned_by_the_next_write(tmp_path):
    out = tmp_path / "run"
    storage.write_run(out, _fake_result("old"))
    dead = _dead_pid()
    stale_dir = tmp_path / f".run.{dead}.abcd.new"
    stale_dir.mkdir()
    (stale_dir / "model.xml").write_text("half")
    stale_file = out / f".summary.json.{dead}.xyz.tmp"
    stale_file.write_text("half")
    mine = tmp_path / f".run.{os.getpid()}.live.new"  # a live writer's (this process's) temp stays
    mine.mkdir()
    storage.write_run(out, _fake_result("new"))
    assert not stale_dir.exists() and not stale_file.exists() and mine.exists()
    other = tmp_path / "plain.txt"
    storage.write_text(other, "a")
    stale = tmp_path / f".plain.txt.{dead}.q.tmp"
    stale.write_text("half")
    storage.write_text(other, "b")
    assert not stale.exists() and other.read_text() == "b"


def test_run_folder_with_foreign_files_is_refused(tmp_path):
    out = tmp_path / "run"
    _old_run(out)
    (out / "my_notes.txt").write_text("mine")
    with pytest.raises(storage.OutputError, match="my_notes.txt"):
        storage.write_run(out, _fake_result("new"))
    assert (out / "my_notes.txt").read_text() == "mine" and storage.load_summary(out) == {"tag": "old"}


def test_cli_rerun_with_no_plots_drops_the_old_plots(capsys, tmp_path):
    out = tmp_path / "run"
    _old_run(out)
    rc, err, _ = _cli(capsys, "run", SCENARIO, "--out", out, "--overwrite", *SHORT)  # without it: out-2 (test_first_hour)
    assert rc == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["model.xml", "summary.json", "timeseries.npz"]
    assert storage.load_summary(out)["scenario"] == SCENARIO


# --------------------------------------------------------------------------- -o targets


def test_symlink_and_fifo_targets_are_written_through(tmp_path):
    real = tmp_path / "real.xml"
    real.write_text("old")
    link = tmp_path / "link.xml"
    link.symlink_to(real)
    storage.write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    storage.write_text(fifo, "through the pipe")
    reader.join(10)
    assert got == [b"through the pipe"] and fifo.is_fifo()


def test_devices_are_written_into_not_replaced():
    assert storage.is_stream("/dev/null")  # so the write below goes into the device
    storage.write_text("/dev/null", "discarded")
    assert Path("/dev/null").is_char_device()


def test_dev_stdout_works(capfd):
    assert main(["model", SCENARIO, "-o", "/dev/stdout"]) == 0
    assert capfd.readouterr().out.startswith("<mujoco")


def test_dash_writes_text_to_stdout(capsys, monkeypatch):
    rc, err, out = _cli(capsys, "model", SCENARIO, "-o", "-")
    assert rc == 0 and out.startswith("<mujoco") and not Path("-").exists()
    import multilift_mj.bench

    monkeypatch.setattr(multilift_mj.bench, "run_bench", lambda repeats, quick, **kw: {"targets_met": True})
    rc, err, out = _cli(capsys, "bench", "-o", "-", "--repeats", "1")
    assert rc == 0 and json.loads(out) == {"targets_met": True} and not Path("-").exists()


# --------------------------------------------------------------------------- sweeps

#: Keys the scenario's [sweep] table does not have come after its own, in the order given.
GRID = {"cable.angle_deg": [37], "wind.speed_mps": [2], "payload.mass_kg": [1000, 3000], "wind.W20_mps": [5, 15]}
REORDERED = {"cable.angle_deg": [37], "wind.speed_mps": [2], "wind.W20_mps": [5, 15], "payload.mass_kg": [1000, 3000]}
SWEEP_SET = {"sim.duration_s": 0.2}


def _fake_sweep(out: Path, grid=GRID) -> object:
    """A sweep folder as a finished sweep leaves it (manifest and records), no runs."""
    from multilift_mj.sweep.execute import _base_record, _manifest

    plan = plan_sweep(SCENARIO, grid=grid, seeds=1, overrides=SWEEP_SET)
    storage.write_json(out / "sweep.json", _manifest(plan, status="complete"))
    for t in plan.tasks:
        rec = _base_record(t)
        rec["summary"] = {m: 1.0 for m in sweep_records.METRICS}
        storage.write_json(out / "runs" / f"{t.run_id}.json", rec)
    return plan


def test_resume_with_reordered_grid_is_refused(tmp_path):
    out = tmp_path / "sweep"
    _fake_sweep(out)
    before = {p.name: p.read_bytes() for p in (out / "runs").iterdir()}
    with pytest.raises(ConfigError) as e:
        run_sweep(SCENARIO, out_dir=out, grid=REORDERED, seeds=1, overrides=SWEEP_SET, resume=True, progress=False)
    msg = str(e.value)
    assert "\n" not in msg and "key order differs" in msg and "--grid payload.mass_kg=1000.0,3000.0 --grid wind.W20_mps=5.0,15.0" in msg, msg
    assert {p.name: p.read_bytes() for p in (out / "runs").iterdir()} == before


def test_records_of_other_cells_are_never_used(tmp_path):
    """Run ids match but the values (another grid order) or the settings do not."""
    out = tmp_path / "sweep"
    _fake_sweep(out, grid=REORDERED)
    plan = plan_sweep(SCENARIO, grid=GRID, seeds=1, overrides=SWEEP_SET)
    assert plan.tasks[1].values["payload.mass_kg"] == 1000.0 and plan.tasks[1].values["wind.W20_mps"] == 15.0
    # c001 was 3000 kg at W20 = 5 in the other order: never taken for this c001.
    assert read_records(out, plan) == {}
    other = plan_sweep(SCENARIO, grid=GRID, seeds=1, overrides={"sim.duration_s": 0.4})
    assert read_records(out, other) == {}  # same ids and seeds, other settings


def test_second_sweep_on_one_folder_is_refused(tmp_path):
    out = tmp_path / "sweep"
    plan = _fake_sweep(out)
    before = {p.name: p.read_bytes() for p in (out / "runs").iterdir()}
    with sweep_records.sweep_lock(out):  # a sweep in progress
        for kw in ({"resume": True}, {"overwrite": True}):
            with pytest.raises(ConfigError, match="another sweep is running"):
                run_sweep(SCENARIO, out_dir=out, grid=GRID, seeds=1, overrides=SWEEP_SET, progress=False, **kw)
    assert {p.name: p.read_bytes() for p in (out / "runs").iterdir()} == before
    assert len(plan.tasks) == 4


@pytest.mark.slow  # three sweeps with worker processes: ~13 s on 2 shared cores (make test-slow, CI)
def test_bad_records_are_set_aside_and_rerun(tmp_path, capfd):
    out = tmp_path / "sweep"
    grid = {"cable.angle_deg": [37], "wind.speed_mps": [2, 6, 10]}
    first = run_sweep(SCENARIO, out_dir=out, grid=grid, seeds=1, overrides=SWEEP_SET, workers=1, progress=False)
    assert first.n_ok == 3
    (out / "runs" / "c000_r00.json").write_bytes(b'{"run_id": "c000_r00", \xff\xfe}')  # undecodable
    rec = json.loads((out / "runs" / "c001_r00.json").read_text())
    rec["summary"] = {}
    (out / "runs" / "c001_r00.json").write_text(json.dumps(rec))  # "ok" without a summary
    good = (out / "runs" / "c002_r00.json").read_bytes()
    capfd.readouterr()
    again = run_sweep(SCENARIO, out_dir=out, grid=grid, seeds=1, overrides=SWEEP_SET, workers=1, progress=False, resume=True)
    err = capfd.readouterr().err
    assert (again.n_ok, again.n_skipped) == (3, 1)
    assert "c000_r00.json: unreadable (UnicodeDecodeError" in err and "c001_r00.json: status \"ok\" without a summary" in err
    assert sorted(p.name for p in (out / "quarantine").iterdir()) == ["c000_r00.json", "c001_r00.json"]
    assert (out / "runs" / "c002_r00.json").read_bytes() == good
    recs = read_records(out, plan_sweep(SCENARIO, grid=grid, seeds=1, overrides=SWEEP_SET))
    assert all(r["summary"]["mean_pos_err_m"] is not None for r in recs.values()) and len(recs) == 3


# --------------------------------------------------------------------------- semantics


def test_separation_violation_is_flagged_not_called_stable():
    from multilift_mj.run import run_scenario

    ok = run_scenario(load_scenario(SCENARIO, {"sim.duration_s": 0.1})).summary
    assert ok["separation_violated"] is False and ok["separation_required_m"] == 26.0 and ok["min_separation_m"] > 26.0
    close = run_scenario(load_scenario(SCENARIO, {"sim.duration_s": 0.1, "control.min_separation_m": 60.0, "formation.layout": "ring"})).summary
    assert close["min_separation_m"] < 60.0 and close["separation_violated"] is True
    assert close["stability_code"] in (0.0, 0.5, 1.0)  # its meaning unchanged
    from multilift_mj.sweep import build_tables

    rows = [{"wind.speed_mps": 2.0, "stability_code": 0.0, "mean_pos_err_m": 0.1, "mean_att_err_deg": 0.1, "status": "ok", "separation_violated": v} for v in (True, False)]
    assert "1 came closer than control.min_separation_m" in build_tables(rows, {"wind.speed_mps": [2.0]})


# --------------------------------------------------------------------------- signals


def _popen(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "multilift_mj", *args], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_ctrl_c_in_render_exits_130_without_partial_video(run_dir):
    from multilift_mj import render

    try:
        render.select_gl_backend()
    except render.RenderError as e:
        pytest.skip(str(e))
    video = run_dir / "slow.mp4"
    proc = _popen("render", str(run_dir), "-o", str(video), "--size", "160x120", "--speed", "0.001")
    try:
        deadline = time.monotonic() + 90
        while not list(run_dir.glob(".slow.mp4.*")):  # frames are being written
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.poll() is not None else "no frames"
            time.sleep(0.1)
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "internal error" not in err
    assert not video.exists() and not list(run_dir.glob(".slow.mp4.*"))


# --------------------------------------------------------------------------- property


#: No [sweep] grid to validate per value: ~2 ms a load.
PROP_SCENARIO = "transport_4heli"
#: Every key of the scenario, with values a user might type or mistype.
_SPECIAL = [float("nan"), float("inf"), float("-inf"), 0, 0.0, -1, -1e-9, 1e300, -1e300, 2**70, True, "x", "", [], [1, 2], {"a": 1}]


def _key_values(key: str, default):
    near = []
    if isinstance(default, bool):
        near = [not default]
    elif isinstance(default, (int, float)) and default == default:
        near = [default, default * 2, default / 2, default + 1]
    elif isinstance(default, (tuple, list)):
        near = [list(default), [float("nan")] * 3, [1e300, 0, 0], [0, 0]]
    elif isinstance(default, str):
        near = [default, "desired", "measured", "hover", "transport"]
    return st.sampled_from(near + _SPECIAL)


def _scenario_keys() -> dict[str, object]:
    from multilift_mj.config import sc_to_raw

    raw = sc_to_raw(load_scenario(PROP_SCENARIO))
    return {f"{sec}.{k}": v for sec, body in raw.items() if sec != "sweep" for k, v in body.items() if k != "table"}


KEYS = _scenario_keys()
_SLOW_KEYS = {"sim.duration_s", "sim.physics_dt_s", "sim.control_dt_s", "helicopters.count", "sim.compiled_loop"}
overrides_st = st.sampled_from(sorted(KEYS)).flatmap(lambda k: st.tuples(st.just(k), _key_values(k, KEYS[k])))


@settings(max_examples=150, deadline=None)
@given(st.lists(overrides_st, min_size=1, max_size=3))
def test_property_any_override_is_valid_or_one_line_config_error(items):
    try:
        load_scenario(PROP_SCENARIO, dict(items))
    except ConfigError as e:
        assert "\n" not in str(e) and str(e)


def _outcome_ok(rc: int, err: list[str], out: Path, made: list[Path]) -> None:
    if rc == 2:
        assert len(err) == 1 and err[0].startswith("multilift: error: ") and "Traceback" not in err[0], err
        assert not any(p.exists() for p in made), "bad input must write nothing"
    else:
        assert rc == 0, err


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(overrides_st.filter(lambda kv: kv[0] not in _SLOW_KEYS), min_size=1, max_size=2))
def test_property_cli_run_is_a_valid_run_or_exit_2(capsys, items):
    """`multilift run` with drawn values (0.1 s of hover): a complete run folder, or exit 2,
    one line, nothing written."""
    sets = [x for k, v in items for x in ("--set", f"{k}={toml_text.value(v)}")]
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run"
        rc, err, _ = _cli(capsys, "run", PROP_SCENARIO, "--out", out, *sets, *SHORT)
        _outcome_ok(rc, err, out, [out])
        if rc == 0:
            assert sorted(p.name for p in out.iterdir()) == ["model.xml", "summary.json", "timeseries.npz"]


_toml_scalar = st.one_of(st.floats(), st.integers(-(2**63), 2**63 - 1), st.booleans(), st.text(max_size=8), st.lists(st.floats(), max_size=4))
_toml_doc = st.dictionaries(
    st.sampled_from(["sim", "payload", "helicopters", "cable", "wind", "noise", "trajectory", "control", "stability", "sweep", "bogus"]),
    st.dictionaries(st.sampled_from(sorted({k.split(".")[1] for k in KEYS} | {"grid", "seeds", "zzz"})), _toml_scalar, max_size=4),
    max_size=4,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(_toml_doc.map(toml_text.dumps), st.text(max_size=60), st.binary(max_size=60)))
def test_property_random_scenario_files(capsys, doc):
    """A random scenario file for `multilift model`: the MJCF, or exit 2, one line, nothing written."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "s.toml"
        path.write_bytes(doc if isinstance(doc, bytes) else doc.encode("utf-8", "surrogatepass"))
        xml = Path(d) / "out" / "m.xml"
        rc, err, _ = _cli(capsys, "model", path, "-o", xml)
        _outcome_ok(rc, err, xml, [xml, xml.parent])
        if rc == 0:
            assert xml.read_text().startswith("<mujoco")
