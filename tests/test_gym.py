"""The Gymnasium environments (multilift_mj.gym): Gymnasium's own checker without a warning,
zero residual = `multilift run` bit for bit, exact seeding, the residual's physical units,
vector environments equal to their single environments, rendering, bad input."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AsyncVectorEnv, SyncVectorEnv

import multilift_mj.gym as mgym
from multilift_mj import frames
from multilift_mj.config import ConfigError, load_scenario
from multilift_mj.constants import GRAVITY
from multilift_mj.gym import MultiliftEnv
from multilift_mj.run import run_scenario

ROOT = Path(__file__).resolve().parents[1]
HOVER = "hover_mc_cable_angle"  # wind, Dryden turbulence and command noise: every RNG draw matters
SHORT = {"sim.duration_s": 1.0}
LAYERS = ("wrench", "cable_forces", "helicopter_commands")


def _episode(env, actions):
    """Step `actions` (or until the end); returns (observations, rewards, qpos)."""
    obs, rewards, qpos = [], [], [env.unwrapped.task.simulation.data.qpos.copy()]
    for a in actions:
        o, r, terminated, truncated, _ = env.step(a)
        obs.append(o)
        rewards.append(r)
        qpos.append(env.unwrapped.task.simulation.data.qpos.copy())
        if terminated or truncated:
            break
    return np.array(obs), np.array(rewards), np.array(qpos)


# --- Gymnasium's checker ----------------------------------------------------------------------


@pytest.mark.parametrize(("layer", "observation"), [(layer, "features") for layer in LAYERS] + [("wrench", "dict")])
def test_check_env_passes_without_a_warning(layer, observation):
    env = gymnasium.make("multilift/Hover-v0", layer=layer, observation=observation, render_size=(160, 120), **SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        check_env(env.unwrapped)  # also makes it with render_mode="rgb_array" and renders
    env.close()


def test_every_registered_id_makes_an_environment_of_its_scenario():
    assert set(mgym.ENV_IDS) <= set(gymnasium.registry)
    for env_id, scenario in mgym.ENV_IDS.items():
        env = gymnasium.make(env_id, layer="cable_forces", sim__duration_s=25.0)  # (the gust starts at 20 s)
        n = load_scenario(scenario).helicopters.count
        assert env.unwrapped.scenario.scenario.name == scenario
        assert env.action_space.shape == (3 * n,) and env.action_space.dtype == np.float32
        obs, info = env.reset(seed=0)
        assert obs in env.observation_space and info["episode_seed"] == 0
        env.close()
    # "module:id" imports the package itself
    env = gymnasium.make("multilift_mj.gym:multilift/Hover-v0", sim__duration_s=0.2)
    assert env.unwrapped.scenario.sim.duration_s == 0.2


def test_importing_the_package_does_not_import_gymnasium():
    code = "import sys, multilift_mj, multilift_mj.run; assert 'gymnasium' not in sys.modules and 'pettingzoo' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# --- zero residual = the project's controller -----------------------------------------------------


@pytest.mark.parametrize("layer", LAYERS)
def test_zero_action_reproduces_multilift_run_bit_for_bit(layer):
    env = gymnasium.make("multilift/Hover-v0", layer=layer, **SHORT)
    for seed in (3, 8):
        env.reset(seed=seed)
        zero = np.zeros(env.action_space.shape, np.float32)
        obs, rewards, qpos = _episode(env, [zero] * 1000)
        ref = run_scenario(load_scenario(HOVER, SHORT), seed).timeseries
        assert qpos.shape == ref["qpos"].shape  # 50 control steps, truncated at the duration
        np.testing.assert_array_equal(qpos, ref["qpos"])
        # the features are the documented physical quantities
        n = 4
        p_err = ref["payload_pos_des"][-1] - ref["payload_pos"][-1]
        R = frames.euler_to_dcm_one(ref["payload_euler_des"][-1])  # the desired frame (default formation_reference)
        np.testing.assert_allclose(obs[-1][0:3], R.T @ p_err, rtol=1e-5, atol=1e-7)
        t_max = env.unwrapped.scenario.control.tension_max_N
        np.testing.assert_allclose(obs[-1][15 : 15 + n], ref["tension"][-1] / t_max, rtol=1e-6)
    env.close()


def test_dict_observation_is_the_dm_env_observation_with_the_reference_command():
    env = MultiliftEnv(HOVER, "wrench", SHORT, observation="dict")
    obs, _ = env.reset(seed=2)
    assert obs in env.observation_space
    assert obs["payload_pos"].dtype == np.float64
    np.testing.assert_array_equal(obs["action_ref"], obs["wrench_ref"])  # zero action = the top layer's wrench
    assert obs["wrench_ref"][2] == pytest.approx(-env.scenario.payload.mass_kg * GRAVITY, rel=0.05)  # the cables hold the weight


# --- the residual's units ----------------------------------------------------------------------


def test_residual_scales_are_the_documented_physical_units():
    sc = load_scenario(HOVER)
    w = sc.payload.mass_kg * GRAVITY
    env = MultiliftEnv(HOVER, "wrench", SHORT)
    np.testing.assert_allclose(env.action_scale, 0.1 * np.concatenate([[w] * 3, sc.payload.inertia()]))
    env = MultiliftEnv(HOVER, "cable_forces", SHORT, residual_scale=0.2)
    np.testing.assert_allclose(env.action_scale, np.full(12, 0.2 * w / 4))
    env = MultiliftEnv(HOVER, "helicopter_commands", SHORT)
    tilt = np.radians(2 * sc.control.heli_max_tilt_deg)
    np.testing.assert_allclose(env.action_scale[:4], 0.1 * np.array([tilt, tilt, tilt, 2720.6 * GRAVITY + w / 4]))


def test_an_upward_force_residual_lifts_the_payload():
    """+F_z residual is downward in FRD: a = −1 on F_z must raise the payload (NED z falls)
    against the zero action: by less than free motion at 0.1 g, ½·(0.1 g)·t² (the force reaches
    the payload through the allocation, the helicopters and the cables), but by centimetres."""
    zero, up = MultiliftEnv(HOVER, "wrench", {"sim.duration_s": 2.0}), MultiliftEnv(HOVER, "wrench", {"sim.duration_s": 2.0})
    zero.reset(seed=1), up.reset(seed=1)
    a_up = np.zeros(6, np.float32)
    a_up[2] = -1.0
    rises = []
    for _ in range(50):  # 1 s
        zero.step(np.zeros(6, np.float32))
        up.step(a_up)
        rises.append(zero.task.simulation.observe_state()[0][2] - up.task.simulation.observe_state()[0][2])
    assert np.all(np.diff(rises[10:]) > 0)  # climbing away from the zero-action flight
    rise = zero.task.simulation.observe_state()[0][2] - up.task.simulation.observe_state()[0][2]  # NED: z down
    assert 0.01 < rise < 0.5 * 0.1 * GRAVITY * 1.0**2


def test_actions_beyond_the_box_are_clipped_to_it():
    big, unit = MultiliftEnv(HOVER, "cable_forces", SHORT), MultiliftEnv(HOVER, "cable_forces", SHORT)
    big.reset(seed=4), unit.reset(seed=4)
    a = np.linspace(-1.0, 1.0, 12).astype(np.float32)
    for _ in range(3):
        o_big = big.step(5 * a)[0]
        o_unit = unit.step(np.clip(5 * a, -1, 1))[0]
    np.testing.assert_array_equal(o_big, o_unit)


# --- seeding ---------------------------------------------------------------------------------


def test_same_seed_same_episode_and_different_seeds_differ():
    env = gymnasium.make("multilift/Hover-v0", layer="wrench", sim__duration_s=3.0)
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, (100, 6)).astype(np.float32)
    runs = {}
    for key, seed in (("a", 11), ("b", 11), ("c", 12)):
        obs0, info = env.reset(seed=seed)
        assert info["episode_seed"] == seed
        obs, rewards, _ = _episode(env, actions)
        assert len(rewards) == 100
        runs[key] = (obs0, obs, rewards)
    for x, y in zip(runs["a"], runs["b"]):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(runs["a"][1], runs["c"][1]) and not np.array_equal(runs["a"][2], runs["c"][2])
    # the seeds drive the turbulence: the wind feature differs by more than round-off
    assert np.max(np.abs(runs["a"][1][:, 12:15] - runs["c"][1][:, 12:15])) > 1e-3


def test_unseeded_resets_are_reproducible_and_do_not_replay_other_seeds():
    env = MultiliftEnv(HOVER, "wrench", SHORT)
    assert env.reset()[1]["episode_seed"] == load_scenario(HOVER).sim.seed  # never seeded: the scenario's seed
    env.reset(seed=5)
    after_5 = [env.reset()[1]["episode_seed"] for _ in range(3)]
    env.reset(seed=6)
    after_6 = [env.reset()[1]["episode_seed"] for _ in range(3)]
    env.reset(seed=5)
    assert [env.reset()[1]["episode_seed"] for _ in range(3)] == after_5
    assert len(set(after_5) | set(after_6) | {5, 6}) == 8  # no episode flown twice


# --- vector environments -----------------------------------------------------------------------


@pytest.mark.parametrize(("vector", "n"), [(SyncVectorEnv, 2), (SyncVectorEnv, 4), (AsyncVectorEnv, 2), (AsyncVectorEnv, 4)])
def test_vector_env_steps_each_copy_as_its_single_environment(vector, n):
    """Each sub-environment i, seeded s + i, gives what one environment reset with s + i gives."""
    steps = 30
    make = lambda: MultiliftEnv(HOVER, "wrench", {"sim.duration_s": 0.4})  # 20 steps: autoreset inside
    actions = np.random.default_rng(1).uniform(-0.5, 0.5, (steps, n, 6)).astype(np.float32)
    venv = vector([make] * n)
    try:
        obs0, info = venv.reset(seed=20)
        np.testing.assert_array_equal(info["episode_seed"], 20 + np.arange(n))
        v_obs, v_rew, v_end = [], [], []
        for a in actions:
            o, r, terminated, truncated, _ = venv.step(a)
            v_obs.append(o), v_rew.append(r), v_end.append(terminated | truncated)
    finally:
        venv.close()
    v_obs, v_rew, v_end = np.array(v_obs), np.array(v_rew), np.array(v_end)
    assert v_end[19].all() and not v_end[:19].any()  # truncated at 0.4 s in every copy
    single = make()
    for i in range(n):
        o, _ = single.reset(seed=20 + i)
        np.testing.assert_array_equal(obs0[i], o)
        for k in range(20):
            o, r, *_ = single.step(actions[k, i])
            np.testing.assert_array_equal(v_obs[k, i], o)
            assert v_rew[k, i] == r
    assert not np.array_equal(v_obs[:19, 0], v_obs[:19, 1])  # the copies fly different seeds


# --- rendering and bad input -----------------------------------------------------------------------


def test_rgb_array_render_draws_the_scene():
    env = MultiliftEnv(HOVER, "wrench", SHORT, render_mode="rgb_array", render_size=(160, 120))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # not a blank image: sky, ground, container, helicopters
    env.step(np.zeros(6, np.float32))
    assert env.render().shape == (120, 160, 3)
    env.close()
    assert MultiliftEnv(HOVER, "wrench", SHORT).render() is None  # render_mode None


def test_bad_arguments_are_one_clear_error():
    with pytest.raises(ValueError, match="layer"):
        MultiliftEnv(HOVER, "rotor_rpm")
    with pytest.raises(ValueError, match="observation"):
        MultiliftEnv(HOVER, observation="pixels")
    with pytest.raises(ValueError, match="render_mode"):
        MultiliftEnv(HOVER, render_mode="human")
    with pytest.raises(ValueError, match="residual_scale"):
        MultiliftEnv(HOVER, residual_scale=0.0)
    with pytest.raises(ConfigError, match="sim.duraton_s"):
        MultiliftEnv(HOVER, sim__duraton_s=2.0)
    env = MultiliftEnv(HOVER, "wrench", SHORT)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(7, np.float32))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(6, np.nan, np.float32))
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)


def test_throughput_example_runs_and_a_reset_costs_far_less_than_a_rebuild():
    spec = importlib.util.spec_from_file_location("rl_throughput", ROOT / "examples" / "rl_throughput.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.single_steps_per_s(20) > 0
    resets, builds = example.resets_per_s(10)
    assert resets > 3 * builds  # measured ~15×: Simulation.reset keeps the compiled MuJoCo model
