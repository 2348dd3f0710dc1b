"""The command line end to end: a run folder's contract, and Ctrl-C keeps the run so far."""

import json
import os
import signal
import subprocess
import sys
import time
from typing import Any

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


def _read_until(fd: int, pattern: Any, timeout: float) -> str:
    """Read a pty until `pattern` matches what came (or EOF / timeout); returns the text."""
    import select

    text, deadline = "", time.monotonic() + timeout
    while time.monotonic() < deadline and not pattern.search(text):
        ready, _, _ = select.select([fd], [], [], 0.5)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:  # EIO: the child closed its end
                break
            if not chunk:
                break
            text += chunk.decode("utf-8", "replace")
    return text


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_ctrl_c_keeps_the_run_so_far(tmp_path, signum):
    """Ctrl-C, and SIGTERM the same way (a batch system's stop). stderr is a terminal, so
    the progress bar says when the run is simulating; the signal comes after 2 s simulated."""
    import pty
    import re

    out = tmp_path / "run"
    import fcntl
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))  # tqdm draws in 120 columns
    proc = subprocess.Popen(
        [sys.executable, "-m", "multilift_mj", "run", "hover_mc_cable_angle", "--out", str(out), "--set", "sim.duration_s=36000", "--set", "sim.record_every=50", "--no-plots"],
        stdout=subprocess.PIPE,
        stderr=slave,
        text=True,
    )
    os.close(slave)
    try:
        seen = _read_until(master, re.compile(r"\b([2-9]|\d\d+)/36000 sim s"), timeout=300)
        assert proc.poll() is None, seen
        proc.send_signal(signum)
        proc.communicate(timeout=60)
        err = seen + _read_until(master, re.compile(r"multilift: interrupted"), timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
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
