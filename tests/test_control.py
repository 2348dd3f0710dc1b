"""Control stack end to end: layers compose, the wrench is realised, hover holds, any N hovers."""

import math

import numpy as np
import pytest

from multilift_mj import frames
from multilift_mj.config import load_scenario
from multilift_mj.control.helicopter import invert_thrust, thrust_vector
from multilift_mj.control.trajectory import SmoothMove, make_trajectory
from multilift_mj.geometry import geometry_matrix, ring_cable_length
from multilift_mj.run import Simulation

CALM = {"noise.enabled": False, "wind.speed_mps": 0.0, "wind.turbulence": False}


def test_thrust_inversion_round_trip():
    rng = np.random.default_rng(3)
    f = rng.normal(size=(50, 3)) * 1e4
    f[:, 2] -= 4e4
    psi = rng.uniform(-np.pi, np.pi, 50)
    phi, theta, T = invert_thrust(f, psi)
    assert np.allclose(thrust_vector(phi, theta, psi, T), f, rtol=1e-12, atol=1e-8)


def test_smooth_move_limits_and_continuity():
    mv = SmoothMove(3225.0, 15.0, 0.3)
    t = np.linspace(-1, mv.duration + 1, 20001)
    s = np.array([mv.sample(x) for x in t])
    assert s[-1, 0] == pytest.approx(3225.0) and s[0, 0] == 0.0
    assert s[:, 1].max() <= 15.0 + 1e-9 and np.abs(s[:, 2]).max() <= 0.3 + 1e-9
    assert np.abs(np.diff(s[:, 2])).max() < 1e-3  # acceleration continuous
    # velocity is the derivative of position, acceleration of velocity
    assert np.allclose(np.gradient(s[:, 0], t), s[:, 1], atol=1e-3)
    assert np.allclose(np.gradient(s[:, 1], t), s[:, 2], atol=1e-3)
    short = SmoothMove(10.0, 15.0, 0.3)  # too short to reach cruise speed
    assert short.speed == pytest.approx(math.sqrt(0.3 * 10 / 2))


def test_transport_trajectory_profile():
    tr = make_trajectory(load_scenario("transport_4heli").trajectory)
    end = tr.sample(tr.duration + 1)
    assert np.allclose(end.pos, [3225.0, 0.0, -250.0])
    assert math.degrees(end.euler[2]) == pytest.approx(45.0)
    ts = np.arange(0, tr.duration, 0.5)
    vel = np.array([tr.sample(t).vel for t in ts])
    yaw_rate = np.array([tr.sample(t).euler_rate[2] for t in ts])
    assert -vel[:, 2].max() <= 3.0 + 1e-9 and vel[:, 0].max() <= 15.0 + 1e-9
    assert np.degrees(np.abs(yaw_rate)).max() <= 2.0 + 1e-9


@pytest.fixture(scope="module")
def calm_hover():
    sim = Simulation(load_scenario("hover_mc_cable_angle", {**CALM, "sim.duration_s": 20.0}))
    return sim, sim.run()


def test_calm_hover_holds_angle_and_position(calm_hover):
    """Issue 3: the commanded cable angle within 0.5°, the payload within 5 cm."""
    sim, res = calm_hover
    ts = res.timeseries
    alpha = sim.sc.cable.angle_deg
    # measured cable angle, from the helicopter and attachment positions (body frame)
    R = frames.euler_to_dcm(ts["payload_euler"])
    att = ts["payload_pos"][:, None, :] + np.einsum("kij,nj->kni", R, sim.g)
    u_ned = ts["heli_pos"] - att
    u_body = np.einsum("kji,knj->kni", R, u_ned)
    ang = np.degrees(np.arccos(-u_body[..., 2] / np.linalg.norm(u_body, axis=2)))
    assert np.abs(ang - alpha).max() < 0.5
    assert np.linalg.norm(ts["payload_pos"] - ts["payload_pos_des"], axis=1).max() < 0.05
    assert res.summary["stability_code"] == 0.0


def test_logged_cable_forces_add_up_to_logged_wrench(calm_hover):
    sim, res = calm_hover
    ts = res.timeseries
    G = geometry_matrix(sim.g)
    F = ts["cable_force_cmd"].reshape(len(ts["t"]), -1)
    w = ts["wrench_cmd"]
    assert np.abs(F @ G.T - w).max() <= 1e-9 * np.abs(w).max()


def test_tension_never_negative_and_summary_contract(calm_hover):
    _, res = calm_hover
    assert np.all(res.timeseries["tension"] >= 0)
    for key in ("scenario", "seed", "n_helicopters", "sim_time_s", "wall_time_s", "realtime_factor", "stability_code", "stability_reason", "tension_lost", "diverged", "mean_pos_err_m", "max_pos_err_m", "mean_att_err_deg", "max_att_err_deg", "max_tension_N", "min_tension_N", "max_tension_per_cable_N", "min_separation_m", "allocation_fallback_steps", "config"):
        assert key in res.summary, key


@pytest.mark.parametrize("n", [3, 5, 8])
def test_any_n_hovers_stably(n):
    """Generated layouts, noise and turbulence on; cables long enough for the 26 m ring."""
    L0 = ring_cable_length(n, math.radians(37.0), 26.0)
    sc = load_scenario("hover_mc_cable_angle", {"helicopters.count": n, "cable.length_m": L0, "sim.duration_s": 20.0})
    s = Simulation(sc).run().summary
    assert s["stability_code"] == 0.0, s["stability_reason"]
    assert s["max_pos_err_m"] < 1.0 and s["max_att_err_deg"] < 3.0
    assert s["min_separation_m"] >= 26.0 - 0.5


def test_yaw_disturbance_is_damped():
    """A 1° payload yaw kick in calm air dies out: the attitude modes are actively damped."""
    sim = Simulation(load_scenario("transport_4heli", {**CALM, "trajectory.kind": "hover", "sim.duration_s": 20.0}))
    sim.data.qpos[3:7] = frames.euler_ned_to_mj_quat([0.0, 0.0, math.radians(1.0)])
    ts = sim.run().timeseries
    yaw = np.degrees(ts["payload_euler"][:, 2])
    assert np.abs(yaw[-100:]).max() < 0.05


def test_same_seed_same_numbers_and_noise_is_seeded():
    sc = load_scenario("hover_mc_cable_angle", {"sim.duration_s": 3.0})
    a = Simulation(sc).run().timeseries
    b = Simulation(sc).run().timeseries
    c = Simulation(sc, seed=99).run().timeseries
    assert np.array_equal(a["qpos"], b["qpos"])
    assert not np.allclose(a["qpos"][-1], c["qpos"][-1])


def test_unstable_run_is_a_result_not_a_crash():
    """Thresholds tightened so a normal run counts as unstable: code 1 with a reason."""
    sc = load_scenario("hover_mc_cable_angle", {"sim.duration_s": 5.0, "stability.max_att_err_deg": 1e-6})
    res = Simulation(sc).run()
    assert res.summary["stability_code"] == 1.0
    assert res.summary["diverged"] is True and "attitude" in res.summary["stability_reason"]


@pytest.mark.slow
@pytest.mark.parametrize("name,max_pos", [("transport_4heli", 2.0), ("transport_6heli", 1.5)])
def test_transport_flies_the_whole_profile(name, max_pos):
    """Issue 3 done-when: whole profile with noise and wind."""
    res = Simulation(load_scenario(name)).run()
    s, ts = res.summary, res.timeseries
    assert s["stability_code"] == 0.0
    assert s["max_pos_err_m"] < max_pos and s["max_att_err_deg"] < 2.0
    assert s["max_tension_N"] <= 26703.0 and s["min_separation_m"] >= 26.0
    assert ts["payload_pos"][-1, 0] == pytest.approx(3225.0, abs=max_pos)
    assert math.degrees(ts["payload_euler"][-1, 2]) == pytest.approx(45.0, abs=2.0)


@pytest.mark.parametrize("name", ["transport_4heli", "transport_6heli"])
def test_transport_scenarios_end_with_the_profile(name):
    sc = load_scenario(name)
    assert sc.sim.duration_s == pytest.approx(make_trajectory(sc.trajectory).duration)


@pytest.mark.parametrize("overrides", [{"cable.angle_deg": 20.0}, {"cable.angle_deg": 60.0}, {"cable.length_m": 30.0}, {"cable.length_m": 80.0}, {"payload.mass_kg": 1000.0, "payload.inertia_kgm2": []}])
def test_gains_hold_away_from_the_tuning_point(overrides):
    """One set of gains for the study's range and well beyond (noise, turbulence, 12 m/s wind)."""
    sc = load_scenario("hover_mc_cable_angle", {"sim.duration_s": 30.0, "wind.speed_mps": 12.0, **overrides})
    s = Simulation(sc).run().summary
    assert s["stability_code"] == 0.0, s["stability_reason"]
    assert s["max_pos_err_m"] < 0.5 and s["max_att_err_deg"] < 3.0


def test_noise_hold_holds_each_draw_for_its_steps():
    """noise.hold_s = 3 control steps: the command noise changes every third step only,
    with the same draws (in order) as the unheld run's first steps; the default (one
    control step) is the unheld sequence itself."""
    import numpy as np

    from multilift_mj.config import load_scenario
    from multilift_mj.run.step import NormalBlocks, add_command_noise

    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    held, plain = NormalBlocks(rng_a, 8, hold_steps=3), NormalBlocks(rng_b, 8)
    std = np.array([1.0, 2.0, 3.0, 4.0])
    rows_h, rows_p = [], []
    for _ in range(9):
        for blocks, rows in ((held, rows_h), (plain, rows_p)):
            cmds = np.zeros((2, 4))
            blocks.ensure()
            add_command_noise(cmds, blocks.kernel_state(), std)
            rows.append(cmds.copy())
    for k in range(9):
        np.testing.assert_array_equal(rows_h[k], rows_p[k // 3])
    assert not np.array_equal(rows_p[0], rows_p[1])
    sc = load_scenario("hover_mc_cable_angle")
    assert sc.noise.hold_steps(sc.sim.control_dt_s) == 1
    assert sc.replace(**{"noise.hold_s": 0.1}).noise.hold_steps(0.02) == 5


def test_noise_hold_must_be_a_multiple_of_the_control_step():
    import pytest

    from multilift_mj.config import ConfigError, load_scenario

    with pytest.raises(ConfigError, match="noise.hold_s"):
        load_scenario("hover_mc_cable_angle", {"noise.hold_s": 0.03})


def test_slack_is_loss_turns_a_slack_cable_into_code_1():
    """A helicopter kicked down at 15 m/s at t = 2 s: its cable goes slack and the team
    recovers (code 0.5). With stability.slack_is_loss the same run is code 1."""
    from multilift_mj.config import load_scenario
    from multilift_mj.run import Simulation

    def run(sc):
        sim = Simulation(sc, loop="python")
        kicked = []

        def progress(t):
            if t >= 2.0 and not kicked:
                sim.data.qvel[sim.idx.heli_qvel[0] + 2] = -15.0  # MuJoCo z up: towards the payload
                kicked.append(t)

        return sim.run(progress).summary

    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 8.0})
    soft = run(sc)
    assert soft["tension_lost"] and soft["stability_code"] == 0.5, soft["stability_reason"]
    strict = run(sc.replace(**{"stability.slack_is_loss": True}))
    assert strict["tension_lost"] and strict["stability_code"] == 1.0 and "slack_is_loss" in strict["stability_reason"]
    assert strict["max_pos_err_m"] == soft["max_pos_err_m"]  # the flag changes the verdict only


def test_step_gust_sets_in_at_its_time_and_is_rejected():
    """step_gust_4heli: calm until 20 s, then 10 m/s from the north (−10, 0, 0) NED at the
    payload and the helicopters; the payload stays within 0.5 m and is back within its
    pre-gust error band (+50 %) by the end."""
    import numpy as np

    from multilift_mj.config import load_scenario
    from multilift_mj.run import run_scenario

    r = run_scenario(load_scenario("step_gust_4heli", {"sim.duration_s": 90.0}))
    ts = r.timeseries
    t, wind = ts["t"], ts["wind"]
    np.testing.assert_array_equal(wind[t < 20.0 - 1e-9], 0.0)
    np.testing.assert_allclose(wind[t >= 20.0], np.broadcast_to([-10.0, 0.0, 0.0], wind[t >= 20.0].shape), atol=1e-12)
    e = np.linalg.norm(ts["payload_pos"] - ts["payload_pos_des"], axis=1)
    assert r.summary["stability_code"] == 0.0 and e.max() < 0.5
    assert e[t > 75.0].max() < 1.5 * e[t < 20.0].max() + 0.02


def test_step_gust_keys_are_validated():
    import pytest

    from multilift_mj.config import ConfigError, load_scenario

    for bad, key in (({"wind.gust_start_s": 500.0}, "wind.gust_start_s"), ({"wind.gust_speed_mps": -1.0}, "wind.gust_speed_mps"),
                     ({"wind.gust_from_deg": 400.0}, "wind.gust_from_deg")):  # fmt: skip
        with pytest.raises(ConfigError, match=key):
            load_scenario("step_gust_4heli", bad)
