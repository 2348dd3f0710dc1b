"""control.design = "li2014" in the run loop: the study's components fly together."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multilift_mj.config import ConfigError, load_scenario
from multilift_mj.control.cone import ConeAllocator
from multilift_mj.control.incremental import IncrementalInversion
from multilift_mj.geometry import geometry_matrix
from multilift_mj.run import Simulation


@pytest.fixture(scope="module")
def li_run():
    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 10.0, "control.design": "li2014", "wind.speed_mps": 4.0})
    sim = Simulation(sc)
    return sim, sim.run()


def test_li2014_builds_the_studys_components(li_run):
    sim, _ = li_run
    assert isinstance(sim.allocator, ConeAllocator) and isinstance(sim.heli_ctrl, IncrementalInversion)
    assert not sim.desired_frame and sim.rcg_diff is None  # measured-state formation, no rate feed-forward
    assert sim.uses_compiled_loop()  # the compiled loop carries both designs (equality: test_compiled_loop)


def test_li2014_commanded_forces_meet_the_wrench_on_the_cone(li_run):
    """Every recorded step the allocator called feasible: G·F = w to round-off and each
    cable at the commanded angle from −z to < 0.01° (eq 5.23); no cable pushes."""
    sim, res = li_run
    ts = res.timeseries
    G = geometry_matrix(sim.g)
    ok = ts["alloc_feasible"][:-1]
    F = ts["cable_force_cmd"][:-1][ok]
    W = ts["wrench_cmd"][:-1][ok]
    assert ok.mean() > 0.95
    scale = np.abs(W).max()
    np.testing.assert_allclose(np.einsum("ij,kj->ki", G, F.reshape(len(F), -1)), W, atol=1e-9 * scale)
    t = np.linalg.norm(F, axis=2)
    angle = np.degrees(np.arccos(np.clip(-F[:, :, 2] / t, -1, 1)))
    assert np.abs(angle - sim.sc.cable.angle_deg).max() < 0.01
    assert (t > 0).all()


def test_li2014_hover_is_a_result(li_run):
    _, res = li_run
    s = res.summary
    assert s["stability_code"] in (0.0, 0.5, 1.0) and math.isfinite(s["max_pos_err_m"])
    assert s["config"]["control"]["design"] == "li2014"


def test_design_is_validated():
    with pytest.raises(ConfigError, match="control.design"):
        load_scenario("hover_mc_cable_angle", {"control.design": "li2015"})


def test_rl_environment_refuses_li2014_clearly():
    from multilift_mj import env

    with pytest.raises(ValueError, match="anchored"):
        env.load("hover_mc_cable_angle", overrides={"control.design": "li2014"})
