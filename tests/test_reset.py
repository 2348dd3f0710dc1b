"""`Simulation.reset`: bit-identical to a fresh build (sweep workers and RL environments reuse
one simulation; sweep rows are checked exactly against standalone runs from their seeds)."""

from __future__ import annotations

import numpy as np
import pytest

from multilift_mj.config import load_scenario
from multilift_mj.model import build_spec, model_key, model_xml
from multilift_mj.run import Simulation


def _short(design: str = "anchored", **over):
    sc = load_scenario("hover_mc_cable_angle")  # turbulence and command noise on: seeds matter
    return sc.replace(**{"sim.duration_s": 6.0, "control.design": design, **over})


def _same(a, b) -> None:
    assert a.status == b.status
    assert a.timeseries.keys() == b.timeseries.keys()
    for k in a.timeseries:
        np.testing.assert_array_equal(a.timeseries[k], b.timeseries[k], err_msg=k)
    skip = {"wall_time_s", "realtime_factor"}
    assert {k: v for k, v in a.summary.items() if k not in skip} == {k: v for k, v in b.summary.items() if k not in skip}
    assert a.model_xml == b.model_xml


@pytest.mark.parametrize("design", ["anchored", "li2014"])
@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_reset_seed_equals_fresh_build(design, loop):
    sc = _short(design)
    sim = Simulation(sc, seed=3, loop=loop)
    first = sim.run()
    model = sim.model
    again = sim.reset(seed=7).run()
    assert sim.model is model  # the model was kept
    _same(again, Simulation(sc, seed=7, loop=loop).run())
    back = sim.reset(seed=3).run()
    _same(back, first)
    assert not np.array_equal(first.timeseries["payload_pos"], again.timeseries["payload_pos"])  # seeds differ


def test_reset_to_other_scenario_reuses_model_when_it_can():
    sc = _short()
    sim = Simulation(sc, seed=1)
    sim.run()
    model = sim.model
    # Wind, noise and gains do not change the model: kept, with a new initial state.
    windy = sc.replace(**{"wind.speed_mps": 16.0, "control.pos_omega": 0.22})
    _same(sim.reset(seed=5, scenario=windy).run(), Simulation(windy, seed=5).run())
    assert sim.model is model
    # A new cable angle moves the cameras (and the equilibrium): a new model.
    steep = sc.replace(**{"cable.angle_deg": 33.0})
    _same(sim.reset(seed=5, scenario=steep).run(), Simulation(steep, seed=5).run())
    assert sim.model is not model
    # A new team size: a new model with new index arrays.
    six = sc.replace(**{"helicopters.count": 3})
    _same(sim.reset(seed=2, scenario=six).run(), Simulation(six, seed=2).run())


def test_earlier_result_keeps_its_model_xml():
    sc = _short()
    sim = Simulation(sc, seed=1)
    first = sim.run()
    sim.reset(seed=1, scenario=sc.replace(**{"wind.speed_mps": 4.0})).run()
    assert first.model_xml == Simulation(sc, seed=1).run().model_xml


@pytest.mark.parametrize(
    "override",
    [
        {"wind.speed_mps": 17.0},
        {"wind.turbulence": False},
        {"noise.enabled": False},
        {"sim.duration_s": 33.0},
        {"sim.seed": 99},
        {"control.design": "li2014"},
        {"control.pos_omega": 0.3},
        {"stability.max_pos_err_m": 3.0},
        {"aero.enabled": False},
    ],
)
def test_model_key_covers_what_the_model_reads(override):
    """Sections outside `model_key` leave the compiled model unchanged (same initial state)."""
    sc = _short()
    other = sc.replace(**override)
    init = Simulation(sc).init
    assert model_key(other) == model_key(sc)
    assert model_xml(build_spec(other, init)) == model_xml(build_spec(sc, init))


@pytest.mark.parametrize("override", [{"cable.angle_deg": 30.0}, {"payload.mass_kg": 2500.0}, {"sim.physics_dt_s": 0.004},
                                      {"cable.youngs_modulus_mpa": 30000.0}])  # fmt: skip
def test_model_key_changes_with_the_model(override):
    sc = _short()
    other = sc.replace(**override)
    init = Simulation(sc).init
    assert model_key(other) != model_key(sc)
    assert model_xml(build_spec(other, init)) != model_xml(build_spec(sc, init))


def test_model_key_follows_the_layout_the_separation_picks():
    """An eight-helicopter ring on 50 m cables is ~21 m apart: with 26 m required `auto`
    picks two rings (other attachment points, another model); with 20 m it keeps the ring."""
    sc = _short(**{"helicopters.count": 8})
    loose = sc.replace(**{"control.min_separation_m": 20.0})
    assert sc.formation_layout().kind != loose.formation_layout().kind
    assert model_key(sc) != model_key(loose)
    init = Simulation(sc).init
    assert model_xml(build_spec(sc, init)) != model_xml(build_spec(loose, init))


@pytest.mark.slow
def test_sweep_bench_section_is_consistent():
    """`multilift bench`'s sweep section on the 70-cell grid (30 s runs): every run done,
    and its ratios are the stated quotients of its own timings."""
    from multilift_mj.bench import sweep_bench

    r = sweep_bench(runs=70, workers=2, quick=True)
    assert r["runs"] == r["runs_ok"] == r["baseline_runs"] == 70
    serial = r["single_run_wall_mean_s"] * r["runs"]
    assert r["sweep_overhead_ratio"] == pytest.approx(r["sweep_wall_s"] / (serial / 2), rel=1e-12)
    assert r["sweep_floor_ratio"] == pytest.approx(r["sweep_wall_s"] / (70 * r["physics_only_wall_s"] / 2), rel=1e-12)
    assert r["per_run_fixed_cost_s"] == pytest.approx((r["sweep_wall_s"] * 2 - serial) / 70, rel=1e-9)
    assert r["runs_per_s"] == pytest.approx(70 / r["sweep_wall_s"], rel=1e-12)
    assert all(r[k] > 0 for k in ("sweep_wall_s", "single_run_wall_mean_s", "physics_only_wall_s"))


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_reset_after_a_faulted_run_equals_fresh_builds(loop):
    """A fault changes the model a reset keeps (a broken tendon's stiffness, a degraded
    actuator's range): a reset puts it back, both to a scenario without faults and to the
    faulted one again."""
    sc = _short(**{"sim.duration_s": 3.0})
    faulted = sc.replace(**{"faults.1.t_s": 1.0, "faults.1.kind": "cable_break", "faults.1.cable": 2,
                            "faults.2.t_s": 0.5, "faults.2.kind": "thrust_degradation", "faults.2.helicopter": 1, "faults.2.factor": 0.9})  # fmt: skip
    assert model_key(faulted) == model_key(sc)
    sim = Simulation(faulted, seed=4, loop=loop)
    first = sim.run()
    assert (first.timeseries["tension"][-1, 1] == 0.0) and first.timeseries["tension"][-1, 0] > 0.0
    _same(sim.reset(seed=4, scenario=sc).run(), Simulation(sc, seed=4, loop=loop).run())
    _same(sim.reset(seed=4, scenario=faulted).run(), first)
