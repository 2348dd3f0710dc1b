"""The command line end to end: a run folder's contract, and Ctrl-C keeps the run so far."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from multilift_mj.run.recorder import TIMESERIES_KEYS


def test_run_writes_the_contract_files(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run(
        [sys.executable, "-m", "multilift_mj", "run", "hover_mc_cable_angle", "--out", str(out), "--set", "sim.duration_s=2", "--no-plots"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "hover_mc_cable_angle" and abs(summary["sim_time_s"] - 2.0) < 1e-9
    with np.load(out / "timeseries.npz", allow_pickle=False) as z:
        assert set(TIMESERIES_KEYS) <= set(z.files)
        K, n = z["tension"].shape
        assert z["heli_pos"].shape == (K, n, 3) and z["cable_force_cmd"].shape == (K, n, 3) and z["wrench_cmd"].shape == (K, 6)
    assert (out / "model.xml").read_text().startswith("<mujoco")
    assert not list(out.glob(".*.tmp"))


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_ctrl_c_keeps_the_run_so_far(tmp_path, signum):
    """Ctrl-C, and SIGTERM the same way (a batch system's stop)."""
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "multilift_mj", "run", "hover_mc_cable_angle", "--out", str(out), "--set", "sim.duration_s=36000", "--set", "sim.record_every=50", "--no-plots"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(10.0)  # imports, numba cache load or compile, then some simulated seconds
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["exit_status"] == "INTERRUPTED"
    assert 0 < summary["sim_time_s"] < 36000
    with np.load(out / "timeseries.npz", allow_pickle=False) as z:
        assert np.isfinite(z["payload_pos"]).all() and z["t"][-1] == summary["sim_time_s"]
        assert np.allclose(np.diff(z["t"][:-1]), 1.0)  # every 50th 20 ms control step


def test_record_every_thins_the_time_series(tmp_path):
    from multilift_mj.config import load_scenario
    from multilift_mj.run import run_scenario

    sc = load_scenario("hover_mc_cable_angle", {"sim.duration_s": 2.0, "sim.record_every": 10})
    ts = run_scenario(sc).timeseries
    assert len(ts["t"]) == 11 and np.allclose(ts["t"], np.arange(11) * 0.2)
