"""What the controllers believe vs the plant (issue 29, `[model_error]`): the payload's CG,
inertia, the cables' length and stiffness, and the RLS mass estimate on the hook load
cells as sensed (`estimation.belief`, `estimation.mass`, `estimation.sensors.LoadCells`).

Fast: the default section leaves a run bit-identical; each belief changes the controllers'
number and not the plant's; the fixed beliefs (but the cable length) fly compiled, equal
to the Python loop; the RLS on noisy load cells converges within 2 % in 30 s; bad values
are one-line config errors naming the key.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from multilift_mj.config import ConfigError, load_scenario, scenario_from_dict
from multilift_mj.estimation.mass import MassEstimator
from multilift_mj.estimation.sensors import LoadCells
from multilift_mj.estimation.settings import ModelErrorConfig, python_loop_only
from multilift_mj.physics import native
from multilift_mj.run.simulation import Simulation

HOVER = "hover_mc_cable_angle"  # 4 helicopters, 2000 kg CONEX
CG = {"model_error.payload_cg_offset_m": [0.05, -0.04, 0.1]}
INERTIA = {"model_error.payload_inertia_factor": 1.5, "model_error.payload_inertia_axis_factors": [1.0, 0.8, 1.2]}
STIFF = {"model_error.cable_stiffness_factor": 0.8}
LENGTH = {"model_error.cable_length_factor": 1.02}


def _hover(seconds: float, **over):
    return load_scenario(HOVER, {"sim.duration_s": seconds, **over})


def _plant(sim: Simulation) -> dict[str, np.ndarray]:
    """The plant's numbers: the payload body's mass, inertia and CG (MuJoCo), the cables'
    spring length and stiffness (the model's tendons and the force hook)."""
    m, b = sim.model, mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, "payload")
    return {"mass": m.body_mass[b].copy(), "inertia": m.body_inertia[b].copy(), "ipos": m.body_ipos[b].copy(),
            "springlength": m.tendon_lengthspring.copy(), "hook": np.array([sim.hook.L0, sim.hook.k]),
            "sites": m.site_pos.copy()}  # fmt: skip


def _controllers(sim: Simulation) -> dict[str, np.ndarray]:
    """The controllers' numbers: the top layer's mass and inertia, the allocator's and the
    formations' attachments, cable length and stiffness."""
    alloc = sim.allocator.soft if sim.li2014 else sim.allocator
    f = sim.li_formation.kernel_state()
    return {"m": np.array(sim.payload_ctrl.m), "J": sim.payload_ctrl.J.copy(), "alloc_g": alloc.attachments_body.copy(),
            "g": sim.g.copy(), "L": np.array(sim.cable_length_m), "k": np.array(sim.k), "li_g": f.attachments.copy(),
            "li_Lk": np.array([f.length_m, f.stiffness])}  # fmt: skip


def _same_run(a, b) -> None:
    assert a.timeseries.keys() == b.timeseries.keys()
    for key, x in a.timeseries.items():
        assert np.array_equal(x, b.timeseries[key], equal_nan=True), key
    assert a.summary["max_pos_err_m"] == b.summary["max_pos_err_m"]


def test_default_model_error_leaves_a_run_bit_identical():
    """Every key of [model_error] written out at its default: the same run, bit for bit, as
    the scenario without the section (the same dict form, the same compiled choice)."""
    sc = _hover(3.0)
    raw = sc.to_dict()
    assert "model_error" not in raw
    explicit = scenario_from_dict({**raw, "model_error": {k: (list(v) if isinstance(v, tuple) else v)
                                                          for k, v in ModelErrorConfig().__dict__.items()}})  # fmt: skip
    assert explicit.to_dict() == raw and explicit.model_error == ModelErrorConfig()
    a, b = Simulation(sc, loop="python"), Simulation(explicit, loop="python")
    assert a.uses_compiled_loop() is b.uses_compiled_loop() is False
    _same_run(a.run(), b.run())
    assert a.hook.k == a.k and a.cable_length_m == sc.cable.length_m and a.g is not a.layout.attachments
    np.testing.assert_array_equal(a.g, a.layout.attachments)


@pytest.mark.parametrize("design", ["anchored", "li2014"])
@pytest.mark.parametrize("over, changed", [
    (CG, {"alloc_g", "g", "li_g"}),
    (INERTIA, {"J"}),
    (STIFF, {"k", "li_Lk"}),
    (LENGTH, {"L", "li_Lk"}),
    ({"model_error.payload_mass_factor": 0.8}, {"m"}),
])  # fmt: skip
def test_each_belief_changes_the_controllers_number_and_not_the_plants(design, over, changed):
    base = Simulation(_hover(1.0, **{"control.design": design}), loop="python")
    sim = Simulation(_hover(1.0, **{"control.design": design, **over}), loop="python")
    for key, v in _plant(base).items():  # the plant: the scenario's truth
        np.testing.assert_array_equal(_plant(sim)[key], v, err_msg=key)
    c0, c1 = _controllers(base), _controllers(sim)
    assert {k for k in c0 if not np.array_equal(c0[k], c1[k])} == changed
    me = sim.sc.model_error
    if "alloc_g" in changed:  # attachments from the believed CG: g − c
        np.testing.assert_allclose(c1["alloc_g"], sim.layout.attachments - np.array(me.payload_cg_offset_m), rtol=0, atol=1e-15)
    if "J" in changed:
        np.testing.assert_allclose(c1["J"], c0["J"] * 1.5 * np.array([1.0, 0.8, 1.2]), rtol=1e-15)
    if "k" in changed:
        assert c1["k"] == pytest.approx(0.8 * c0["k"], rel=1e-15) and sim.hook.k == base.hook.k
    if "L" in changed:
        assert c1["L"] == pytest.approx(1.02 * c0["L"], rel=1e-15) and sim.hook.L0 == base.hook.L0
    # The plant starts in its own equilibrium (the believed geometry does not move the start).
    np.testing.assert_allclose(sim.init.heli_pos, base.init.heli_pos, rtol=0, atol=1e-9)


def test_a_belief_flies_what_it_believes():
    """The beliefs reach the loop: each run differs from the exact model's; a cable believed
    twice as stiff has the first step's formation stand the helicopters off by half the
    stretch T/k (≈ 0.6 m on the hover's cables), and the payload then sags (the real cables
    stretch what the belief left out) until the position loop recovers it."""
    exact = Simulation(_hover(2.0), loop="python").run().timeseries
    summaries = {}
    for over in (CG, INERTIA, STIFF, LENGTH):
        r = Simulation(_hover(2.0, **over), loop="python").run()
        assert not np.array_equal(r.timeseries["heli_pos_des"][1:], exact["heli_pos_des"][1:]), over
        summaries.update(r.summary["estimation"]["model_error"])
    assert summaries["believed_cg_offset_m"] == [0.05, -0.04, 0.1]
    assert summaries["believed_inertia_kgm2"] == pytest.approx(np.array(summaries["plant_inertia_kgm2"]) * [1.5, 1.2, 1.8], rel=1e-15)
    assert summaries["believed_cable_length_m"] == 51.0 and summaries["plant_cable_length_m"] == 50.0
    assert summaries["believed_cable_stiffness_n_per_m"] == pytest.approx(0.8 * summaries["plant_cable_stiffness_n_per_m"], rel=1e-15)
    soft = Simulation(_hover(2.0, **{"model_error.cable_stiffness_factor": 2.0}), loop="python").run().timeseries
    spread = lambda ts: np.linalg.norm(ts["heli_pos_des"][1] - ts["payload_pos"][1], axis=1)  # noqa: E731
    assert np.all((spread(exact) - spread(soft) > 0.25) & (spread(exact) - spread(soft) < 0.4))
    assert soft["payload_pos"][-1, 2] > exact["payload_pos"][-1, 2] + 0.05  # NED: lower


@pytest.mark.skipif(not native.AVAILABLE, reason="numba not available")
def test_fixed_beliefs_through_a_cable_break_compiled_equal_to_the_python_loop():
    """The fault's re-allocation over the cables left uses the believed attachments too
    (`run.faults`: `Simulation.g`), in both loops alike."""
    sc = load_scenario("fault_cable_break_4heli", {"sim.duration_s": 40.0, **CG, **STIFF, **INERTIA})
    _same_run(Simulation(sc, loop="compiled").run(), Simulation(sc, loop="python").run())


@pytest.mark.skipif(not native.AVAILABLE, reason="numba not available")
def test_a_cable_length_belief_flies_compiled_equal_to_the_python_loop():
    """The believed length is the compiled formation's too (`loop_parts`: `sim.cable_length_m`)."""
    sc = _hover(2.0, **LENGTH)
    assert not python_loop_only(sc) and Simulation(sc).uses_compiled_loop()
    _same_run(Simulation(sc, loop="compiled").run(), Simulation(sc, loop="python").run())


@pytest.mark.skipif(not native.AVAILABLE, reason="numba not available")
@pytest.mark.parametrize("design", ["anchored", "li2014"])
def test_fixed_beliefs_fly_compiled_equal_to_the_python_loop(design):
    """CG, inertia, stiffness and mass beliefs are numbers in the controllers' own states
    (`run.compiled.loop_parts` reads them there): the compiled loop flies them, bit for bit
    the Python loop's run (40 s of the transport: the climb and the turn onto the track)."""
    over = {**CG, **INERTIA, **STIFF, "model_error.payload_mass_factor": 0.9, "control.design": design}
    sc = load_scenario("transport_4heli", {"sim.duration_s": 40.0, **over})
    assert not python_loop_only(sc)
    fast, slow = Simulation(sc, loop="compiled"), Simulation(sc, loop="python")
    assert fast.uses_compiled_loop() and not slow.uses_compiled_loop()
    a, b = fast.run(), slow.run()
    assert a.status is b.status
    _same_run(a, b)
    exact = Simulation(load_scenario("transport_4heli", {"sim.duration_s": 40.0, "control.design": design}), loop="compiled").run()
    assert not np.array_equal(a.timeseries["payload_pos"], exact.timeseries["payload_pos"])


def test_load_cells_read_noise_and_scale_error_from_the_run_seed():
    sc = _hover(1.0, **{"estimation.mode": "payload_ins", "sensors.load_cell_bias_frac": 0.01})
    f = np.array([[100.0, 0.0, -5000.0], [0.0, 0.0, 0.0], [-50.0, 20.0, -6000.0], [0.0, 30.0, -5500.0]])
    a, b = LoadCells(sc.sensors, 7, 4, 3), LoadCells(sc.sensors, 7, 4, 3)
    np.testing.assert_array_equal(a.forces(2, f), b.forces(2, f))  # the seed's draws
    read = a.forces(2, f)
    T, Tr = np.linalg.norm(f, axis=1), np.linalg.norm(read, axis=1)
    assert Tr[1] == 0.0 and 0 < np.abs(Tr - T)[[0, 2, 3]].max() < 0.06 * T.max()
    np.testing.assert_allclose(Tr[[0, 2, 3]] / T[[0, 2, 3]], (1 + a.bias[[0, 2, 3]]) * (1 + 0.01 * a.noise[2, [0, 2, 3], 0]), rtol=1e-12)
    assert not np.array_equal(LoadCells(sc.sensors, 8, 4, 3).bias, a.bias) and np.all(a.bias != 0)
    sharp = _hover(1.0, **{"estimation.mode": "payload_ins", "sensors.noiseless": True})
    np.testing.assert_array_equal(LoadCells(sharp.sensors, 7, 4, 3).forces(2, f), f)


def test_rls_on_noisy_load_cells_within_2_percent_after_30_s():
    """The hover, the top layer believing 1600 kg of 2000 kg, payload_ins: the RLS reads the
    load cells with their 1 % noise and a 0.5 % scale error per cell, and the payload IMU;
    its estimate is within 2 % of the plant's mass from 30 s on (and not the exact reading's)."""
    over = {"estimation.mode": "payload_ins", "model_error.payload_mass_factor": 0.8, "model_error.mass_estimator": "rls",
            "sensors.load_cell_bias_frac": 0.005}  # fmt: skip
    sim = Simulation(_hover(32.0, **over), loop="python")
    assert isinstance(sim.mass_estimator.cells, LoadCells)
    r = sim.run()
    m, t = r.timeseries["est_payload_mass"], r.timeseries["t"]
    assert m[0] == 1600.0 and np.abs(m[t >= 30.0] - 2000.0).max() < 0.02 * 2000.0
    assert r.summary["estimation"]["model_error"]["mass_error_max_after_30s_pct"] < 2.0
    assert r.summary["stability_code"] == 0.0
    # the readings are the sensor's, not the exact forces
    est = MassEstimator(1600.0, 10.0, sim.dt_c, 3, sim.mass_estimator.cells)
    f = np.tile([0.0, 0.0, -5000.0], (4, 1))
    assert not np.array_equal(est.read_forces(1, f), f)


def test_rls_in_team_mode_reads_the_team_filters_load_cells():
    """One sensor, one reading: with `team` the mass estimator reads the load cells and hook
    angles the team filter read at the same step (noise and scale error), not the exact forces."""
    over = {"estimation.mode": "team", "model_error.mass_estimator": "rls", "sensors.load_cell_bias_frac": 0.01}
    sim = Simulation(_hover(0.5, **over), loop="python")
    assert sim.mass_estimator.cells is sim.estimator
    sim.run()
    ts = sim.estimator.team
    np.testing.assert_array_equal(ts.cell_bias, LoadCells(sim.sc.sensors, sim.seed, 4, 1).bias)
    exact = sim.observe().cable_force_ned
    read = sim.mass_estimator.read_forces(sim.mass_estimator.last_step, exact)
    np.testing.assert_array_equal(read, ts.T[:, None] * ts.u)
    assert 0 < np.abs(np.linalg.norm(read, axis=1) / np.linalg.norm(exact, axis=1) - 1).max() < 0.08


@pytest.mark.parametrize("key, value, words", [
    ("model_error.payload_cg_offset_m", [0.3, 0.0], "must be 3 finite numbers"),
    ("model_error.payload_cg_offset_m", [2.0, 0.0, 0.0], "must lie inside the payload"),
    ("model_error.payload_inertia_factor", 0.0, "must be in [0.2, 5]"),
    ("model_error.payload_inertia_axis_factors", [1.0, -1.0, 1.0], "must be 3 numbers in [0.2, 5]"),
    ("model_error.payload_inertia_factor", 4.0, "times payload_inertia_axis_factors"),
    ("model_error.cable_length_factor", 1.5, "must be in [0.8, 1.25]"),
    ("model_error.cable_stiffness_factor", -2.0, "must be in [0.2, 5]"),
    ("sensors.load_cell_bias_frac", -0.01, "must be >= 0"),
])  # fmt: skip
def test_bad_beliefs_are_config_errors_naming_the_key(key, value, words):
    over = {key: value}
    if key == "model_error.payload_inertia_factor" and value == 4.0:
        over["model_error.payload_inertia_axis_factors"] = [1.0, 1.0, 1.5]
    with pytest.raises(ConfigError) as exc:
        load_scenario(HOVER, over)
    msg = str(exc.value)
    assert f"{key} = " in msg and words in msg and HOVER in msg and "\n" not in msg, msg


def test_cli_bad_belief_in_a_scenario_file_exit_2_one_line_nothing_written(tmp_path, capsys):
    from multilift_mj.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text("[model_error]\ncable_length_factor = 3.0\n")
    out = tmp_path / "o"
    assert main(["run", str(bad), "--out", str(out)]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "model_error.cable_length_factor = 3.0" in err[0] and str(bad) in err[0], err
    assert not out.exists()
