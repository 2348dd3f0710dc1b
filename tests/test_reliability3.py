"""Reliability, round 3 (issue 32): no command writes over its own input, every output
target is probed before the work, every fault figure is its own (and numbered from 1),
one seed rule, one run-folder loader, bounds on every number that reaches the
numerics, exact grid labels, a Dask address that fails in seconds, bit-reproducible
faults; property tests over the fault schema and the run-folder loader.
"""

from __future__ import annotations

import hashlib
import http.server
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from multilift_mj.cli import main
from multilift_mj.config import ConfigError, load_scenario
from multilift_mj.config_bounds import BOUNDS, MAX_NAME_BYTES
from multilift_mj.faults import KINDS, fault_problem, parse_faults
from multilift_mj.run import run_scenario
from multilift_mj.run.recorder import TIMESERIES_KEYS
from multilift_mj.run_folder import REQUIRED, SAMPLE_SHAPES, RunFolderError, load_run_folder
from multilift_mj.seeds import SEED_END, SeedError, check_seed

SCENARIO = "hover_mc_cable_angle"
SHORT = ["--set", "sim.duration_s=0.1", "--no-plots"]


def _cli(capsys, *args) -> tuple[int, list[str]]:
    rc = main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, [ln for ln in cap.err.splitlines() if ln.strip()]


def _bad(rc: int, err: list[str], *words: str) -> None:
    assert rc == 2, err
    assert len(err) == 1 and err[0].startswith("multilift: error: ") and "Traceback" not in err[0], err
    assert all(w in err[0] for w in words), err


def _digest(folder: Path) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir()) if p.is_file()
    }


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rel3") / "run"
    assert main(["run", SCENARIO, "--out", str(out), *SHORT]) == 0
    return out


def _copy_run(run_dir: Path, dest: Path, **changes) -> Path:
    """A copy of run_dir whose npz has `changes` (name → array, None deletes)."""
    dest.mkdir()
    for name in ("model.xml", "summary.json"):
        (dest / name).write_bytes((run_dir / name).read_bytes())
    with np.load(run_dir / "timeseries.npz") as z:
        arrays = {k: z[k] for k in z.files}
    for k, v in changes.items():
        arrays.pop(k) if v is None else arrays.__setitem__(k, v)
    np.savez(dest / "timeseries.npz", **arrays)
    return dest


# --------------------------------------------------------------------------- 1. inputs


def test_export_never_writes_over_the_run_it_reads(capsys, run_dir, tmp_path):
    before = _digest(run_dir)
    for target in ("timeseries.npz", "summary.json", "model.xml"):
        rc, err = _cli(capsys, "export", run_dir, "--format", "csv", "-o", run_dir / target)
        _bad(rc, err, target, "input")
    link = tmp_path / "link.csv"
    link.symlink_to(run_dir / "timeseries.npz")
    _bad(*_cli(capsys, "export", run_dir, "--format", "csv", "-o", link), "input")
    _bad(*_cli(capsys, "render", run_dir, "-o", run_dir / "model.xml"), "input")
    assert _digest(run_dir) == before  # nothing replaced
    assert main(["export", str(run_dir), "--format", "csv"]) == 0  # the default, beside the inputs, is fine
    (run_dir / "timeseries.csv").unlink()


def test_model_never_writes_over_its_scenario_file(capsys, tmp_path):
    mine = tmp_path / "mine.toml"
    mine.write_text("[sim]\nduration_s = 5.0\n")
    link = tmp_path / "link.xml"
    link.symlink_to(mine)
    hard = tmp_path / "hard.xml"
    os.link(mine, hard)
    for out in (mine, link, hard):
        _bad(*_cli(capsys, "model", mine, "-o", out), "would write over", "input")
    assert mine.read_text() == "[sim]\nduration_s = 5.0\n"


def test_run_refuses_a_run_folder_that_holds_its_scenario(capsys, tmp_path):
    mine = tmp_path / "mine.toml"
    mine.write_text("[sim]\nduration_s = 0.1\n")
    _bad(*_cli(capsys, "run", mine, "--out", tmp_path, "--no-plots"), "--out")
    assert mine.read_text() == "[sim]\nduration_s = 0.1\n"
    # a sweep folder whose runs/ (or results.csv, …) would land on the scenario or its aero table
    (tmp_path / "sw" / "runs").mkdir(parents=True)
    inside = tmp_path / "sw" / "runs" / "mine.toml"
    inside.write_text("[sim]\nduration_s = 0.1\n")
    table = tmp_path / "sw" / "results.csv"
    shipped = sorted((Path(__file__).parents[1] / "multilift_mj" / "data" / "aero").glob("*.csv"))[0]
    table.write_bytes(shipped.read_bytes())  # a valid aero table, named like a sweep's results
    for scen, extra in ((inside, []), (SCENARIO, ["--set", f"aero.table={table}"])):
        sweep = ["sweep", scen, "--grid", "wind.speed_mps=1", "--seeds", "1", "--out", tmp_path / "sw"]
        _bad(*_cli(capsys, *sweep, *extra), "--out", "would write over")
    assert inside.read_text() == "[sim]\nduration_s = 0.1\n" and table.read_bytes() == shipped.read_bytes()
    assert sorted(p.name for p in (tmp_path / "sw").iterdir()) == ["results.csv", "runs"]  # no lock


# --------------------------------------------------------------------------- 2. writability


def test_unwritable_targets_are_refused_before_any_work(capsys, run_dir, tmp_path):
    t0 = time.perf_counter()
    _bad(
        *_cli(capsys, "run", SCENARIO, "--out", "/proc/multilift_x", "--no-plots"),
        "/proc/multilift_x",
        "cannot write",
    )
    assert time.perf_counter() - t0 < 5.0  # refused before the 120 s simulation
    _bad(*_cli(capsys, "export", run_dir, "-o", "/proc/multilift_x.nc"), "/proc/multilift_x.nc")
    _bad(*_cli(capsys, "model", SCENARIO, "-o", "/proc/multilift_x.xml"), "/proc/multilift_x.xml")
    _bad(*_cli(capsys, "wind", "--duration", "1", "--out", "/proc/multilift_wind"), "/proc/multilift_wind")
    others = (  # every other command with an output: refused before its work
        ["study", "li2014", "--out", "/proc/multilift_x"],
        ["analyze", "geometry", "--out", "/proc/multilift_x"],
        ["validate", "--quick", "--out", "/proc/multilift_x"],
        ["bench", "--quick", "-o", "/proc/multilift_x.json"],
        ["view", SCENARIO, "--out", "/proc/multilift_x"],
        ["sweep", SCENARIO, "--grid", "wind.speed_mps=1", "--seeds", "1", "--out", "/proc/multilift_x"],
        ["render", run_dir, "-o", "/proc/multilift_x.mp4"],
        ["export", run_dir, "--format", "csv", "-o", "/sys/multilift_x.csv"],
    )
    for cmd in others:
        t0 = time.perf_counter()
        _bad(*_cli(capsys, *cmd), "multilift_x", "cannot write")
        assert time.perf_counter() - t0 < 5.0, cmd
    plots_file = _copy_run(run_dir, tmp_path / "r")
    (plots_file / "plots").write_text("not a folder")
    _bad(*_cli(capsys, "plot", plots_file), "plots", "not a folder")
    assert not list(Path("/proc").glob(".multilift-probe*"))


def _long_run(run_dir: Path, dest: Path, repeats: int) -> Path:
    """A copy of run_dir whose series are `repeats` times as long (t keeps increasing)."""
    with np.load(run_dir / "timeseries.npz") as z:
        arrays = {k: z[k] for k in z.files}
    t = arrays["t"]
    step = float(t[-1] - t[0]) + float(t[1] - t[0])
    longer = {k: np.concatenate([a] * repeats) for k, a in arrays.items() if k != "t"}
    longer["t"] = np.concatenate([t + i * step for i in range(repeats)])
    return _copy_run(run_dir, dest, **longer)


def test_a_fifo_whose_reader_closes_is_bad_output(capsys, run_dir, tmp_path):
    """The reader takes one byte and closes while the writer is blocked on a full pipe
    (the CSV is far larger than the 64 KiB pipe buffer): a broken pipe, every time."""
    big = _long_run(run_dir, tmp_path / "big", 200)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    got = []

    def reader():
        with open(fifo, "rb") as fh:
            got.append(fh.read(1))  # then close: the writer meets a broken pipe

    th = threading.Thread(target=reader)
    th.start()
    _bad(*_cli(capsys, "export", big, "--format", "csv", "-o", fifo), str(fifo), "reader closed")
    th.join(5)
    assert got == [b"t"] and not th.is_alive()  # the CSV's first byte, and the reader is done
    assert sorted(p.name for p in big.iterdir()) == ["model.xml", "summary.json", "timeseries.npz"]


def test_a_physics_step_longer_than_the_run_is_refused(capsys, tmp_path):
    """sim.physics_dt_s > sim.duration_s (an earlier round's case): one line naming the
    key, nothing written."""
    out = tmp_path / "out"
    rc, err = _cli(
        capsys, "run", SCENARIO, "--set", "sim.physics_dt_s=0.02", "--set", "sim.duration_s=0.01",
        "--no-plots", "--out", out,
    )  # fmt: skip
    _bad(rc, err, "sim.duration_s = 0.01", "one control step")
    assert not out.exists()


# --------------------------------------------------------------------------- 3. faults


def _faults(*tables) -> tuple:
    return parse_faults(list(tables), "t", ConfigError)


def test_fault_schema_takes_faults_in_time_order_and_refuses_repeats_and_lost_targets():
    loss = {"t_s": 5.0, "kind": "helicopter_loss", "helicopter": 2}
    degrade = {"t_s": 8.0, "kind": "thrust_degradation", "helicopter": 2, "factor": 0.8}
    assert fault_problem(_faults(loss, degrade), 6, 20.0, 0.02)[0] == "faults.2.helicopter"
    assert (
        fault_problem(_faults(degrade, loss), 6, 20.0, 0.02)[0] == "faults.1.helicopter"
    )  # listed first, happens later
    assert (
        fault_problem(_faults({**degrade, "t_s": 1.0}, loss), 6, 20.0, 0.02) is None
    )  # degraded, then lost: fine
    key, _, why = fault_problem(_faults(loss, dict(loss)), 6, 20.0, 0.02)
    assert key == "faults.2" and "repeats faults.1" in why
    brk = {"t_s": 5.0, "kind": "cable_break", "cable": 2}
    assert "already lost" in fault_problem(_faults(brk, loss), 6, 20.0, 0.02)[2]


def test_faults_can_be_cleared_shortened_and_swept_from_the_command_line():
    sc = load_scenario("fault_heli_loss_6heli", {"faults": []})
    assert sc.faults == ()
    short = load_scenario(
        "fault_heli_loss_6heli", {"sim.duration_s": 5.0, "faults.1.t_s": 2.0}
    )  # the unused grid is not checked
    assert short.faults[0].t_s == 2.0
    from multilift_mj.sweep import plan_sweep

    plan = plan_sweep(
        "fault_heli_loss_6heli", grid={"faults.1.t_s": [1.0, 2.0]}, seeds=1, overrides={"sim.duration_s": 5.0}
    )
    assert [c["faults.1.t_s"] for c in plan.cells] == [1.0, 2.0]
    made = {"faults.1.kind": "cable_break", "faults.1.cable": 1}
    plan = plan_sweep(
        SCENARIO, grid={"faults.1.t_s": [0.5, 1.0]}, seeds=1, overrides={"sim.duration_s": 2.0, **made}
    )
    assert {t.scenario["faults"][0]["t_s"] for t in plan.tasks} == {0.5, 1.0}
    assert all(t.scenario["faults"][0]["t_s"] == t.values["faults.1.t_s"] for t in plan.tasks)


def _numbers_from_one(obj, n: int, path: str = "") -> list[str]:
    """Paths in a summary whose cable / helicopter numbers are not in 1..n."""
    bad = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            here = f"{path}.{k}"
            numbered = k in ("cable", "helicopter", "fault") or k.endswith(("_cables", "_helicopters"))
            if numbered and k != "config":
                vals = v if isinstance(v, list) else [v]
                bad += [here for x in vals if not (isinstance(x, int) and 1 <= x <= max(n, 1))]
            elif k != "config":
                bad += _numbers_from_one(v, n, here)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            bad += _numbers_from_one(v, n, f"{path}[{i}]")
    return bad


_THRUST = {"t_s": 1.0, "kind": "thrust_degradation", "helicopter": 1, "factor": 0.9}
_LOSS = {"t_s": 3.0, "kind": "helicopter_loss", "helicopter": 4}


@pytest.fixture(scope="module")
def two_faults():
    """A thrust fault listed after the helicopter loss it precedes, on a short 6-helicopter
    transport, the loss 3 s before the end (its settled window cannot be measured)."""
    sc = load_scenario(
        "fault_thrust_degradation_6heli", {"sim.duration_s": 6.0, "faults": [_LOSS, _THRUST]}
    )  # listed out of time order
    assert [f.kind for f in sc.faults] == ["helicopter_loss", "thrust_degradation"]
    return sc, run_scenario(sc)


def test_each_fault_reports_its_own_window_and_settings(two_faults):
    sc, res = two_faults
    first, second = res.summary["faults"]
    assert (first["kind"], first["fault"], second["kind"], second["fault"]) == (
        "thrust_degradation",
        2,
        "helicopter_loss",
        1,
    )
    assert first["t_applied_s"] == pytest.approx(1.0) and second["t_applied_s"] == pytest.approx(3.0)
    # the thrust fault's figures come from 1..3 s: measured, not the loss's
    t = res.timeseries["t"]
    w = (t >= first["t_applied_s"]) & (t < second["t_applied_s"])
    pos_err = np.linalg.norm(res.timeseries["payload_pos_des"][w] - res.timeseries["payload_pos"][w], axis=1)
    assert first["peak_pos_err_m"] == pytest.approx(float(pos_err.max()), rel=1e-12)
    assert all(p is not None for p in first["peak_tension_N"])
    # the angle and trim each detection set (the issue: the thrust fault reported the
    # loss's 20° and trim): as in a run with the thrust fault alone
    alone = load_scenario("fault_thrust_degradation_6heli", {"sim.duration_s": 6.0, "faults": [_THRUST]})
    ref = run_scenario(alone).summary["faults"][0]
    assert (first["cable_angle_deg_after"], first["attitude_trim_deg"]) == (
        ref["cable_angle_deg_after"],
        ref["attitude_trim_deg"],
    )
    assert second["cable_angle_deg_after"] < first["cable_angle_deg_after"]  # the five take a new angle
    assert any(abs(x) > 1.0 for x in second["attitude_trim_deg"]) and not any(first["attitude_trim_deg"])
    assert second["peak_tension_N"][3] is None and second["capacity_N"][3] is None  # helicopter 4 left
    # seconds above capacity: per cable, never more than the window
    for f, span in ((first, 2.0), (second, 3.0)):
        assert all(s is None or 0.0 <= s <= span + 1e-9 for s in f["time_above_capacity_s"])


def test_faults_at_the_same_time_each_have_their_figures():
    """Two faults at the same t_s (the issue: the first one's figures were all null) share
    one window: both measured, both over the same samples."""
    sc = load_scenario(
        "fault_thrust_degradation_6heli",
        {
            "sim.duration_s": 3.0,
            "faults": [
                {"t_s": 1.0, "kind": "thrust_degradation", "helicopter": 2, "factor": 0.9},
                {"t_s": 1.0, "kind": "cable_break", "cable": 5},
            ],
        },
    )
    a, b = run_scenario(sc).summary["faults"]
    assert {a["fault"], b["fault"]} == {1, 2} and a["t_applied_s"] == b["t_applied_s"] == pytest.approx(1.0)
    for key in ("peak_pos_err_m", "peak_att_err_deg", "peak_tension_N", "time_above_capacity_s"):
        assert a[key] is not None and a[key] == b[key], key
    for f in (a, b):  # cable 5 broke in the window: out of the team; the other five measured
        assert f["peak_tension_N"][4] is None and all(
            p is not None for i, p in enumerate(f["peak_tension_N"]) if i != 4
        )
        assert f["cable_angle_deg_after"] is not None
        assert f["capacity_N"][1] < f["capacity_N"][0]  # the degraded helicopter's bound holds in both


def test_unmeasured_fault_figures_are_null_not_false(two_faults):
    _, res = two_faults
    late = res.summary["faults"][1]  # 3 s before the end: no sample 10 s after it
    assert all(p is None for p in late["peak_tension_settled_N"])
    assert late["tensions_within_capacity"] is None and late["time_above_capacity_settled_s"] == [None] * 6
    assert late["recovered"] is None or res.summary["diverged"]


def test_every_cable_and_helicopter_number_in_a_summary_counts_from_one(two_faults, tmp_path):
    sc, res = two_faults
    from multilift_mj import storage

    storage.write_run(tmp_path / "r", res)
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert _numbers_from_one(summary, sc.helicopters.count) == []
    from multilift_mj.run.recorder import capacity_summary

    tension = np.full((4, 3), 20_000.0)
    tension[:, 1] = 41_100.0  # the 41.1 kN peak on cable 2
    assert capacity_summary(np.arange(4.0), tension, tension.max(axis=0), 1.0)[
        "capacity_exceeded_cables"
    ] == [2]


# --------------------------------------------------------------------------- 6. reproducible


@pytest.mark.parametrize(
    "kind, target",
    [("cable_break", "cable"), ("helicopter_loss", "helicopter"), ("thrust_degradation", "helicopter")],
)
def test_every_fault_kind_repeats_bit_for_bit(kind, target):
    fault = {"t_s": 1.0, "kind": kind, target: 1, **({"factor": 0.8} if kind == "thrust_degradation" else {})}
    sc = load_scenario("fault_thrust_degradation_6heli", {"sim.duration_s": 3.0, "faults": [fault]})
    a, b = run_scenario(sc), run_scenario(sc)
    for key in a.timeseries:
        assert a.timeseries[key].tobytes() == b.timeseries[key].tobytes(), key


_THRUST_RUN = """
import hashlib, sys
from multilift_mj.config import load_scenario
from multilift_mj.run import run_scenario
sc = load_scenario("fault_thrust_degradation_6heli", {"sim.duration_s": 2.2, "faults.1.t_s": 2.0})
ts = run_scenario(sc).timeseries
print(hashlib.sha256(b"".join(ts[k].tobytes() for k in sorted(ts))).hexdigest())
"""


def test_thrust_degradation_repeats_bit_for_bit_across_processes():
    """The issue's case: separate processes (their heaps laid out differently, as the hash
    seed does) gave ProxSuite answers ~1e-9 N apart from the fault step on."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    digests = set()
    for hash_seed in ("0", "1", "2", "3", "4", "5"):  # the six repeats
        env = {**os.environ, "PYTHONHASHSEED": hash_seed, "PYTHONPATH": str(root)}
        out = subprocess.run(
            [sys.executable, "-c", _THRUST_RUN],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
            check=True,
        )
        digests.add(out.stdout.strip().splitlines()[-1])
    assert len(digests) == 1, digests


# --------------------------------------------------------------------------- 9. seeds


def test_one_seed_rule_everywhere(capsys):
    assert check_seed(np.int64(7)) == 7 and type(check_seed(np.uint8(3))) is int
    for bad in (-1, SEED_END, 2**64, True, 1.0, "3"):
        with pytest.raises(SeedError, match=r"must be an integer in \[0, 2\*\*63\)"):
            check_seed(bad)
    _bad(*_cli(capsys, "run", SCENARIO, "--seed", str(2**63), *SHORT), "--seed", "2**63")
    for bad in (-1, 2**63, 2**64):  # one error, whichever check meets it first
        with pytest.raises(ConfigError, match=rf"sim\.seed = {bad}: must be an integer in \[0, 2\*\*63\)"):
            load_scenario(SCENARIO, {"sim.seed": bad})
    from multilift_mj.env import load

    with pytest.raises(SeedError):
        load(SCENARIO, "wrench", {"sim.duration_s": 0.1}, seed=2**63)


def test_gymnasium_and_pettingzoo_take_numpy_seeds_and_refuse_too_large_ones():
    pytest.importorskip("gymnasium")
    from multilift_mj.gym import MultiliftEnv
    from multilift_mj.marl import parallel_env

    env = MultiliftEnv(SCENARIO, overrides={"sim.duration_s": 0.1})
    o1, info1 = env.reset(seed=np.int64(7))
    o2, info2 = env.reset(seed=7)
    assert np.array_equal(o1, o2) and info1["episode_seed"] == info2["episode_seed"] == 7
    with pytest.raises(SeedError):
        env.reset(seed=2**63)
    env.close()
    penv = parallel_env(SCENARIO, {"sim.duration_s": 0.1})
    penv.reset(seed=np.int64(3))
    with pytest.raises(SeedError):
        penv.reset(seed=2**63)
    agent = penv.possible_agents[1]
    with pytest.raises(ValueError, match=rf"action of '{agent}': shape \(2, 2\)"):
        penv.step({agent: np.zeros((2, 2))})


# --------------------------------------------------------------------------- 8. damaged folders


def test_every_command_refuses_a_damaged_run_folder_naming_the_file(capsys, run_dir, tmp_path):
    with np.load(run_dir / "timeseries.npz") as z:
        t = z["t"]
    cases = {
        "no_tension": ({"tension": None}, "tension"),
        "no_qpos": ({"qpos": None}, "qpos"),
        "short_t": ({"t": t[:-1]}, "expected"),
    }
    for name, (changes, word) in cases.items():
        folder = _copy_run(run_dir, tmp_path / name, **changes)
        for cmd in (
            ["plot", folder],
            ["render", folder],
            ["export", folder, "--format", "csv"],
            ["view", folder, "--max-frames", "1"],
        ):
            _bad(*_cli(capsys, *cmd), "timeseries.npz", word)
        assert not (folder / "timeseries.csv").exists() and not (folder / "plots").exists()
    listed = _copy_run(run_dir, tmp_path / "listed")
    (listed / "summary.json").write_text("[1, 2, 3]")
    for cmd in (["plot", listed], ["export", listed]):
        _bad(*_cli(capsys, *cmd), "summary.json", "JSON object")
    for name, text, words in (
        ("corrupt", "{bad", ("summary.json", "not valid JSON")),
        (
            "typed",
            '{"config": {"control": {"tension_max_N": "x"}}}',
            ("config.control.tension_max_N", "number"),
        ),
        ("lost9", '{"faults": [{"kind": "helicopter_loss", "helicopter": 9}]}', ("faults[0].helicopter",)),
    ):
        folder = _copy_run(run_dir, tmp_path / name)
        (folder / "summary.json").write_text(text)
        for cmd in (
            ["plot", folder],
            ["render", folder],
            ["export", folder],
            ["view", folder, "--max-frames", "1"],
        ):
            _bad(*_cli(capsys, *cmd), "summary.json", *words)
        assert sorted(p.name for p in folder.iterdir()) == ["model.xml", "summary.json", "timeseries.npz"]
    truncated = _copy_run(run_dir, tmp_path / "truncated")
    data = (truncated / "timeseries.npz").read_bytes()
    (truncated / "timeseries.npz").write_bytes(data[: len(data) // 2])
    for cmd in (["plot", truncated], ["view", truncated, "--max-frames", "1"], ["export", truncated]):
        _bad(*_cli(capsys, *cmd), "timeseries.npz", "unreadable")


def test_the_loader_knows_every_array_the_recorder_writes(run_dir):
    assert REQUIRED == TIMESERIES_KEYS
    ts, summary = load_run_folder(run_dir)
    assert set(ts) <= set(SAMPLE_SHAPES) | {"t"} and isinstance(summary, dict)


_SCALAR = st.none() | st.booleans() | st.integers(-3, 12) | st.floats(allow_nan=False) | st.text(max_size=3)
_JSON = (
    _SCALAR
    | st.lists(_SCALAR, max_size=3)
    | st.dictionaries(st.text(max_size=3), _SCALAR | st.lists(_SCALAR, max_size=2), max_size=3)
)
_FAULT_ENTRY = st.fixed_dictionaries(
    {},
    optional={k: _JSON for k in ("t_applied_s", "label", "kind", "helicopter", "cable")}
    | {"kind": st.sampled_from(["helicopter_loss", "cable_break", "thrust_degradation"])},
)
_SUMMARY = st.fixed_dictionaries(
    {},
    optional={
        "config": st.fixed_dictionaries(
            {},
            optional={
                "control": st.fixed_dictionaries(
                    {}, optional={k: _JSON for k in ("tension_max_N", "tension_min_N", "min_separation_m")}
                )
                | _JSON
            },
        )
        | _JSON,
        "faults": st.lists(_FAULT_ENTRY | _JSON, max_size=3) | _JSON,
        **{
            k: _JSON
            for k in ("n_helicopters", "stability_code", "seed", "scenario", "allocation_fallback_steps")
        },
    },
)


@settings(max_examples=150, deadline=None)
@given(_SUMMARY)
def test_a_summary_the_loader_accepts_is_one_every_reader_can_use(run_dir, summary):
    """Whatever summary.json holds, the loader refuses it naming summary.json, or what the
    plots, render and view read from it is usable (no exception of theirs: exit 1)."""
    import tempfile

    from multilift_mj.plots import _Run

    folder = Path(tempfile.mkdtemp(dir=run_dir.parent))
    for name in ("model.xml", "timeseries.npz"):
        (folder / name).symlink_to(run_dir / name)
    (folder / "summary.json").write_text(json.dumps(summary))
    try:
        load_run_folder(folder)
    except RunFolderError as e:
        assert str(folder / "summary.json") in str(e) and "\n" not in str(e)
        return
    run = _Run(folder)  # the plots' reading: numbers, the subtitle, the fault marks
    assert run.subtitle() and isinstance(run.stopped_early, bool)
    assert isinstance(run.tension_max, float) and isinstance(run.min_sep, float)
    n = run.ts["heli_pos"].shape[1]
    for f in run.summary.get("faults") or []:
        str(f.get("label", f.get("kind", "fault")))
        t_f = f.get("t_applied_s")
        assert t_f is None or isinstance(t_f, (int, float))
        if f.get("kind") == "helicopter_loss" and "helicopter" in f:
            assert 1 <= int(f["helicopter"]) <= n  # render peels this helicopter's geoms away


# --------------------------------------------------------------------------- 7. bounds


def test_every_bound_refuses_beyond_it_and_accepts_at_it():
    import dataclasses

    from multilift_mj.config_bounds import bound_problem

    sc = load_scenario(SCENARIO)

    def with_value(key: str, v: float):
        sec, name = key.split(".")
        return dataclasses.replace(sc, **{sec: dataclasses.replace(getattr(sc, sec), **{name: v})})

    for key, (lo, hi, reason) in BOUNDS.items():
        for beyond in (hi * 1.001 + 1e-9, lo - 1e-3):
            got = bound_problem(with_value(key, beyond))
            assert got is not None and got[0] == key and reason in got[2], (key, beyond, got)
            with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
                load_scenario(SCENARIO, {key: beyond})
        for at in (lo, hi):
            got = bound_problem(with_value(key, at))
            assert got is None or got[0] != key, (key, at, got)
    cases = {"noise.hold_s": 1e308, "payload.mass_kg": 1e-300, "control.tension_max_N": 1e308}
    for key, v in cases.items():
        with pytest.raises(ConfigError, match=key):
            load_scenario(SCENARIO, {key: v})
    with pytest.raises(ConfigError, match="noise.hold_s = 1e\\+300"):
        load_scenario(SCENARIO, {"noise.hold_s": 1e300})


def test_names_are_printable_and_fit_a_file_name(tmp_path):
    for name in ("a\nb", "tab\there", "x" * (MAX_NAME_BYTES + 1), "é" * (MAX_NAME_BYTES // 2 + 1)):
        with pytest.raises(ConfigError, match="scenario.name"):
            load_scenario(SCENARIO, {"scenario.name": name})
    assert (
        load_scenario(SCENARIO, {"scenario.name": "x" * MAX_NAME_BYTES}).scenario.name == "x" * MAX_NAME_BYTES
    )


def test_a_scenario_file_that_sets_nothing_is_refused(capsys, tmp_path):
    for text in ("", "[scenario]\n", '[scenario]\nname = "x"\n\n[sim]\n'):
        p = tmp_path / "empty.toml"
        p.write_text(text)
        _bad(*_cli(capsys, "run", p, "--no-plots", "--out", tmp_path / "out"), "empty.toml", "sets nothing")
        assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- 4. sweep tables


def test_tables_md_prints_two_close_grid_values_as_two_columns():
    """The issue's case: a sweep over faults.1.t_s = 1.0000001, 1.0000002 printed both
    columns of tables.md as "1"."""
    from multilift_mj.sweep.report import build_tables

    grid = {"wind.speed_mps": [0.0], "faults.1.t_s": [1.0000001, 1.0000002]}
    rows = [
        {"status": "ok", "wind.speed_mps": 0.0, "faults.1.t_s": t, "stability_code": 0,
         "mean_pos_err_m": err, "mean_att_err_deg": 0.5}
        for t, err in ((1.0000001, 0.25), (1.0000002, 0.75))
    ]  # fmt: skip
    text = build_tables(rows, grid)
    head = [ln for ln in text.splitlines() if ln.startswith("| ") and "stat" in ln][0]
    assert head.split(" | ")[2:] == ["1.0000001", "1.0000002 |"], head
    assert "| 0.250 | 0.750 |" in text  # each cell under its own value
    grid = {"wind.speed_mps": [0.0], "cable.angle_deg": [37.0], "faults.1.t_s": [1.0000001, 1.0000002]}
    text = build_tables([{**r, "cable.angle_deg": 37.0} for r in rows], grid)
    head = [ln for ln in text.splitlines() if ln.startswith("| ") and "stat" in ln][0]
    assert head.split(" | ")[2:] == [
        "angle_deg=37°, faults.1.t_s=1.0000001",
        "angle_deg=37°, faults.1.t_s=1.0000002 |",
    ], head  # a fault's field is named in full (it read "1=…")


def test_sweep_tables_tell_close_grid_values_apart():
    from multilift_mj.sweep.report import _value_label

    assert _value_label("faults.1.t_s", 1.0000001) != _value_label("faults.1.t_s", 1.0000002)
    assert float(_value_label("faults.1.t_s", 1.0000001)) == 1.0000001
    assert _value_label("cable.angle_deg", 37.0) == "37°" and _value_label("wind.speed_mps", 0.1) == "0.1"


# --------------------------------------------------------------------------- 5. Dask


def test_a_scheduler_that_is_not_dask_is_refused_in_seconds_leaving_nothing(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    from multilift_mj.sweep import run_sweep

    srv = http.server.HTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    monkeypatch.setenv("MULTILIFT_DASK_CONNECT_TIMEOUT_S", "1")
    bad_file = tmp_path / "sched.json"
    bad_file.write_text("{not json")
    with socket.socket() as closed:  # a port nothing listens on
        closed.bind(("127.0.0.1", 0))
        free_port = closed.getsockname()[1]
    cases = [
        (f"tcp://127.0.0.1:{srv.server_port}", "within 1 s"),
        (f"tcp://127.0.0.1:{free_port}", "cannot connect"),
        (str(bad_file), "not a Dask scheduler file"),
        (str(tmp_path / "missing.json"), "no such scheduler file"),
    ]
    try:
        for sched, words in cases:
            out = tmp_path / "sweep"
            t0 = time.perf_counter()
            with pytest.raises(ConfigError, match=words):
                run_sweep(
                    SCENARIO,
                    grid={"wind.speed_mps": [1.0]},
                    seeds=1,
                    overrides={"sim.duration_s": 0.1},
                    scheduler=sched,
                    out_dir=out,
                    progress=False,
                )
            assert time.perf_counter() - t0 < 10.0 and not out.exists()  # no lock, no folder
    finally:
        srv.shutdown()
    monkeypatch.setenv("MULTILIFT_DASK_CONNECT_TIMEOUT_S", "inf")
    from multilift_mj.sweep.dask_connect import connect_timeout_s

    with pytest.raises(ConfigError, match="MULTILIFT_DASK_CONNECT_TIMEOUT_S"):
        connect_timeout_s()


def test_the_cli_refuses_an_http_server_as_scheduler_in_seconds_and_honours_ctrl_c(tmp_path):
    """The issue's hang, as the user meets it: `multilift sweep … --scheduler tcp://HTTP`
    with the default timeout is one line, exit 2, in seconds; with a long timeout,
    Ctrl-C during the wait exits 130 at once. Neither leaves a folder or a lock."""
    pytest.importorskip("distributed")
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    cmd = [
        sys.executable,
        "-m",
        "multilift_mj",
        "sweep",
        SCENARIO,
        "--grid",
        "wind.speed_mps=1",
        "--seeds",
        "1",
    ]
    cmd += ["--set", "sim.duration_s=0.1", "--scheduler", f"tcp://127.0.0.1:{srv.server_port}"]
    env = {k: v for k, v in os.environ.items() if k != "MULTILIFT_DASK_CONNECT_TIMEOUT_S"}
    try:
        t0 = time.perf_counter()
        done = subprocess.run(
            [*cmd, "--out", str(tmp_path / "a")], env=env, capture_output=True, text=True, timeout=60
        )
        took = time.perf_counter() - t0
        err = [ln for ln in done.stderr.splitlines() if ln.strip()]
        _bad(done.returncode, err, f"tcp://127.0.0.1:{srv.server_port}", "no Dask scheduler answered", "5 s")
        assert took < 30.0 and not (tmp_path / "a").exists()  # 5 s and the start-up; it hung > 180 s
        env["MULTILIFT_DASK_CONNECT_TIMEOUT_S"] = "300"
        proc = subprocess.Popen(
            [*cmd, "--out", str(tmp_path / "b")], env=env, stderr=subprocess.PIPE, text=True
        )
        for _ in range(300):  # until it waits on the server's handshake
            time.sleep(0.1)
            if proc.poll() is not None or _connected(srv.server_port, proc.pid):
                break
        assert proc.poll() is None, proc.stderr.read()
        t1 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        err = proc.communicate(timeout=30)[1]
        assert proc.returncode == 130 and "interrupted" in err, err
        assert time.perf_counter() - t1 < 5.0 and not (tmp_path / "b").exists()
    finally:
        srv.shutdown()


def _connected(port: int, pid: int) -> bool:
    """Whether process `pid` holds a TCP connection to 127.0.0.1:`port` (/proc/net/tcp)."""
    try:
        inodes = {os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")}
        rows = Path("/proc/net/tcp").read_text().splitlines()[1:]
    except OSError:
        return False
    remote = f"0100007F:{port:04X}"
    return any(r.split()[2] == remote and f"socket:[{r.split()[9]}]" in inodes for r in rows)


# --------------------------------------------------------------------------- 10. properties

_FAULT = st.fixed_dictionaries(
    {"t_s": st.one_of(st.floats(-1.0, 25.0), st.just(math.nan)), "kind": st.sampled_from([*KINDS, "meteor"])},
    optional={
        "cable": st.integers(-1, 8),
        "helicopter": st.integers(-1, 8),
        "factor": st.floats(0.0, 1.2),
        "detection_delay_s": st.floats(-1.0, 30.0),
    },
)


@settings(max_examples=200, deadline=None)
@given(st.lists(_FAULT, max_size=5), st.integers(3, 7))
def test_fault_schema_property(tables, n):
    """Every list of faults is refused with a named key, or is a schedule that can happen:
    targets present at their time, no repeats, at least three cables left at the end."""
    faults = _faults(*tables)
    problem = fault_problem(faults, n, 20.0, 0.02)
    if problem is not None:
        key, _, why = problem
        assert key.startswith("faults.") and why
        return
    lost: set[int] = set()
    seen = set()
    for f in sorted(faults, key=lambda f: f.t_s):
        assert 0.0 <= f.t_s < 20.0 and 0 <= f.index < n and f.index not in lost
        assert (f.t_s, f.kind, f.index) not in seen
        seen.add((f.t_s, f.kind, f.index))
        if f.removes_cable:
            lost.add(f.index)
    assert n - len(lost) >= 3


_ARRAYS = st.dictionaries(
    st.sampled_from([*REQUIRED, "cable_active", "extra"]),
    st.tuples(st.integers(0, 4), st.integers(0, 4), st.integers(0, 2), st.sampled_from(["f8", "i4", "U1"])),
    max_size=len(REQUIRED) + 2,
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(_ARRAYS, st.sampled_from(['{"scenario": "x"}', "[1]", "{bad", "", None]), st.booleans())
def test_run_folder_loader_property(tmp_path, spec, summary, truncate):
    """Whatever a folder holds, the loader returns arrays that satisfy the contract or
    raises RunFolderError naming a file of the folder — never another exception."""
    import tempfile

    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    arrays = {}
    for name, (rows, width, extra_dims, dtype) in spec.items():
        shape = (rows,) if name == "t" else (rows, width, 3)[: 1 + extra_dims]
        arrays[name] = np.zeros(shape, dtype=dtype)
    np.savez(folder / "timeseries.npz", **arrays)
    if truncate:
        data = (folder / "timeseries.npz").read_bytes()
        (folder / "timeseries.npz").write_bytes(data[: len(data) // 2])
    if summary is not None:
        (folder / "summary.json").write_text(summary)
    try:
        ts, summ = load_run_folder(folder)
    except RunFolderError as e:
        assert str(folder) in str(e)
        return
    assert isinstance(summ, dict) and set(REQUIRED) <= set(ts)
    n_t = ts["t"].shape[0]
    assert all(a.shape[0] == n_t for k, a in ts.items() if k in SAMPLE_SHAPES)
