"""Run plots (plots.py): every SPEC §5 figure is written, also for a run that stopped early."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from multilift_mj import plots
from multilift_mj import storage as io
from multilift_mj.config import load_scenario
from multilift_mj.run import run_scenario

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: SPEC §5 plots (and the file each one is in).
REQUIRED = {
    "payload desired state": "payload_desired_state.png",
    "payload state errors": "payload_state_errors.png",
    "cable tensions with the capacity line": "cable_tensions.png",
    "helicopter pairwise distances with the 26 m line": "heli_separation.png",
    "wind and payload airspeed": "wind_airspeed.png",
    "helicopter position errors": "heli_position_errors.png",
    "cable force components": "cable_force_cmd.png",
}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A 3 s hover run folder."""
    d = tmp_path_factory.mktemp("hover_run")
    io.write_run(d, run_scenario(load_scenario("hover_mc_cable_angle", {"sim.duration_s": 3.0})))
    return d


def _check_pngs(paths, folder):
    assert len(paths) >= 7
    assert {p.name for p in paths} >= set(REQUIRED.values())
    for p in paths:
        assert p.parent == folder
        data = p.read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, p.name
    # atomic writes leave no temporary files behind
    assert sorted(x.name for x in folder.iterdir()) == sorted(p.name for p in paths)


def test_plot_run_writes_all_figures(run_dir):
    paths = plots.plot_run(run_dir)
    _check_pngs(paths, run_dir / "plots")


def test_plot_run_handles_a_run_that_stopped_early(run_dir, tmp_path):
    """Unstable runs end in non-finite rows and carry stability code 1: still plotted."""
    d = tmp_path / "unstable"
    shutil.copytree(run_dir, d, ignore=shutil.ignore_patterns("plots"))
    ts = io.load_timeseries(d)
    for key, v in ts.items():
        if v.dtype.kind == "f" and key != "t":
            v[-20:] = np.nan
    ts["tension"][-40:-20, 0] = 0.0  # a slack cable
    io.write_npz(d / "timeseries.npz", ts)
    summary = json.loads((d / "summary.json").read_text())
    summary.update(stability_code=1.0, stability_reason="non-finite state", max_pos_err_m=None, mean_pos_err_m=None)
    (d / "summary.json").write_text(json.dumps(summary))
    _check_pngs(plots.plot_run(d), d / "plots")


def test_plot_run_without_summary_or_extras(run_dir, tmp_path):
    """Only the SPEC §5 timeseries keys and no summary.json: still every figure."""
    d = tmp_path / "bare"
    d.mkdir()
    ts = io.load_timeseries(run_dir)
    keep = ("t", "payload_pos", "payload_pos_des", "payload_vel", "payload_euler", "payload_euler_des", "heli_pos", "heli_pos_des", "tension", "cable_force_cmd", "wrench_cmd", "wind", "qpos")
    io.write_npz(d / "timeseries.npz", {k: ts[k] for k in keep})
    _check_pngs(plots.plot_run(d), d / "plots")


def test_not_a_run_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="timeseries.npz"):
        plots.plot_run(tmp_path)
