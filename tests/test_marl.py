"""The PettingZoo environment (multilift_mj.marl): PettingZoo's own API test, one agent per
helicopter on its bottom layer, zero actions = `multilift run`, each agent's residual moves
its own helicopter, seeding."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from multilift_mj import marl
from multilift_mj.config import load_scenario
from multilift_mj.constants import GRAVITY
from multilift_mj.run import run_scenario

HOVER = "hover_mc_cable_angle"


def test_parallel_api_test_passes_without_a_warning():
    env = marl.parallel_env(sim__duration_s=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=1000)  # two full episodes of random residuals


def test_every_argument_has_a_default_and_agents_are_the_helicopters():
    env = marl.parallel_env()
    assert env.possible_agents == ["heli_0", "heli_1", "heli_2", "heli_3"]
    six = marl.parallel_env("transport_6heli", sim__duration_s=1.0)
    assert len(six.possible_agents) == 6
    obs, infos = six.reset(seed=0)
    assert set(obs) == set(six.agents) == set(infos) == set(six.possible_agents)
    for agent in six.agents:
        assert obs[agent] in six.observation_space(agent) and obs[agent].shape == (marl.OBS_SIZE,)
        assert six.action_space(agent).shape == (4,)


def test_zero_actions_reproduce_multilift_run_and_observations_are_each_agents_own():
    ov = {"sim.duration_s": 1.0}
    env = marl.parallel_env(HOVER, ov)
    obs, _ = env.reset(seed=4)
    qpos, history = [env.task.simulation.data.qpos.copy()], [obs]
    while env.agents:
        last = env.agents
        obs, rewards, terms, truncs, _ = env.step({a: np.zeros(4, np.float32) for a in env.agents})
        qpos.append(env.task.simulation.data.qpos.copy())
        history.append(obs)
    assert all(truncs.values()) and not any(terms.values()) and set(truncs) == set(last)
    assert len(set(rewards.values())) == 1  # one team reward
    ref = run_scenario(load_scenario(HOVER, ov), 4).timeseries
    np.testing.assert_array_equal(np.array(qpos), ref["qpos"])
    # agent i sees its own cable: tension / T_max at entry 12, its reference's position error at 0:3
    t_max = env.task.scenario.control.tension_max_N
    k = 40  # a control step (the run's last sample has no reference)
    for i in range(4):
        o = history[k][f"heli_{i}"]
        assert o[12] == pytest.approx(ref["tension"][k, i] / t_max, rel=1e-6)
        np.testing.assert_allclose(o[0:3], ref["heli_pos_des"][k, i] - ref["heli_pos"][k, i], rtol=1e-5, atol=1e-6)


def test_an_agents_thrust_residual_lifts_its_own_helicopter_most():
    """+T on heli_0 alone: heli_0 climbs against the zero-action flight (NED z falls) by more
    than any other helicopter; an agent left out of `actions` flies the project's command."""
    ov = {"sim.duration_s": 2.0}
    zero, pushed = marl.parallel_env(HOVER, ov), marl.parallel_env(HOVER, ov)
    zero.reset(seed=1), pushed.reset(seed=1)
    up = np.array([0, 0, 0, 1], np.float32)
    for _ in range(25):  # 0.5 s
        zero.step({})
        pushed.step({"heli_0": up})
    rise = zero.task.simulation.observe_state()[5][:, 2] - pushed.task.simulation.observe_state()[5][:, 2]
    # +0.1·(m_h g + W/N) of extra thrust on 2720.6 kg: at most ½·a·t² of free climb
    a = 0.1 * (2720.6 * GRAVITY + 2000 * GRAVITY / 4) / 2720.6
    assert 0.02 < rise[0] < 0.5 * a * 0.5**2
    assert rise[0] > 3 * np.max(np.abs(rise[1:]))


def test_seeding_and_bad_input():
    env = marl.parallel_env(HOVER, sim__duration_s=1.0)
    runs = []
    for seed in (7, 7, 8):
        env.reset(seed=seed)
        rng = np.random.default_rng(0)
        rewards = [env.step({a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents})[1]["heli_0"] for _ in range(20)]
        runs.append(rewards)
    assert runs[0] == runs[1] and runs[0] != runs[2]
    with pytest.raises(ValueError, match="heli_9"):
        env.step({"heli_9": np.zeros(4)})
    capped = marl.parallel_env(HOVER, max_cycles=5)
    capped.reset(seed=0)
    for k in range(5):
        assert capped.agents
        _, _, terms, truncs, _ = capped.step({})
    assert all(truncs.values()) and not any(terms.values()) and capped.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        capped.step({})
    with pytest.raises(ValueError, match="max_cycles"):
        marl.parallel_env(max_cycles=0)
    with pytest.raises(ValueError, match="render_mode"):
        marl.parallel_env(render_mode="human")
