"""control.design = "li2014" in the run loop: the study's components fly together."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multilift_mj.config import ConfigError, load_scenario
from multilift_mj.control.cone import ConeAllocator
from multilift_mj.control.incremental import IncrementalInversion
from multilift_mj.control.li2014_design import design_gains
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


def test_rl_environment_flies_li2014():
    """The environments fly the li2014 design (once refused): its incremental inversion
    is the bottom layer the agent's reference comes from (the bit-for-bit reproduction of
    `multilift run` at every layer: tests/test_one_step.py)."""
    from multilift_mj import env

    e = env.load("hover_mc_cable_angle", "helicopter_commands", {"control.design": "li2014", "sim.duration_s": 0.2})
    ts, policy = e.reset(), env.project_policy(e)
    assert e.task.simulation.li2014 and len(e.task.bottom_layer_inputs) == 10  # + filtered commands, accelerations
    while not ts.last():
        ts = e.step(policy(ts))
    assert e.task.exit_status.name == "COMPLETED"


# --------------------------------------------------------------------------------------
# The gain rule in the closed loop (control/li2014_design.py: the rocking modes)
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("axis", ["roll", "pitch"])
def test_rule_damps_the_rocking_modes_the_slower_rule_lets_grow(axis):
    """The rule's top_separation = 1.25 is the slowest payload loop at which both rocking
    modes decay faster than 0.03/s; with the factor-4 separation of the bottom layer applied
    one level up as well, the roll mode grows (the formation on the measured attitude answers
    it with > 180° of lag; only the payload PID's rate term damps it)."""
    from multilift_mj.studies.li2014_rule import calm_hover, rocking_growth

    sc = load_scenario("hover_mc_cable_angle")
    assert sc.control.li2014_top_separation == 1.25
    assert rocking_growth(calm_hover(sc), axis) < -0.03
    if axis == "roll":
        assert rocking_growth(calm_hover(sc, li2014_top_separation=4.0), axis) > 0.03


def test_rule_factors_are_validated_settings():
    with pytest.raises(ConfigError, match="control.li2014_top_separation"):
        load_scenario("hover_mc_cable_angle", {"control.li2014_top_separation": 0.0})
    sim = Simulation(load_scenario("hover_mc_cable_angle", {"control.design": "li2014", "control.li2014_top_separation": 2.0}))
    assert sim.payload_ctrl.kp_p == pytest.approx(design_gains(3.0, 2.0).pos_omega ** 2)


@pytest.mark.parametrize(
    "name, pos_m, att_deg, tension_n, separation_m",
    [("transport_4heli", 2.0, 2.0, 23.5e3, 43.5), ("transport_6heli", 1.5, 2.0, 24.0e3, 31.0)],
)
def test_li2014_flies_the_transports_as_the_study_reports(name, pos_m, att_deg, tension_n, separation_m):
    """Issue 15's targets: errors below the study's bounds, the peak tension and the smallest
    separation within 10 % of its published values; the cone equality on every feasible step."""
    sim = Simulation(load_scenario(name, {"control.design": "li2014"}))
    r = sim.run()
    s = r.summary
    assert s["stability_code"] == 0.0
    assert s["sim_time_s"] == pytest.approx(sim.sc.sim.duration_s)
    assert s["max_pos_err_m"] < pos_m and s["max_att_err_deg"] < att_deg
    assert abs(s["max_tension_N"] - tension_n) <= 0.1 * tension_n
    assert abs(s["min_separation_m"] - separation_m) <= 0.1 * separation_m
    F = r.timeseries["cable_force_cmd"]
    angle = np.degrees(np.arctan2(np.hypot(F[..., 0], F[..., 1]), -F[..., 2]))
    ok = r.timeseries["alloc_feasible"]
    assert ok.mean() > 0.99
    assert np.abs(angle[ok] - sim.sc.cable.angle_deg).max() < 0.01


def test_rocking_growth_of_a_lost_hover_is_infinite():
    """A kick that loses the payload (the ISO container's roll at the factor-4 separation)
    reads +inf, not NaN."""
    from multilift_mj.studies.li2014_rule import calm_hover, rocking_growth

    assert rocking_growth(calm_hover(load_scenario("transport_8heli"), li2014_top_separation=4.0), "roll") == math.inf


@pytest.mark.parametrize(
    "args, words",
    [
        (["run", "hover_mc_cable_angle", "--set", "control.li2014_top_separation=0"], "control.li2014_top_separation"),
        (["run", "hover_mc_cable_angle", "--set", "control.li2014_bottom_separation=abc"], "control.li2014_bottom_separation"),
        (["analyze", "li2014-rule", "--scenario", "nonesuch"], "nonesuch"),
    ],
)
def test_bad_rule_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, args, words):
    from multilift_mj.cli import main

    out = tmp_path / "o"
    assert main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err
    assert not out.exists()
