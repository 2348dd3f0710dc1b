"""The vector environment (`multilift_mj.gym.vector`): K copies in one compiled call equal
K single `MultiliftEnv`s step by step — observations, rewards, terminated, truncated,
autoreset — through resets, faults, ProxSuite hand-offs and failed checks."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import multilift_mj.gym  # noqa: F401  (registers the ids)
from multilift_mj.gym import MultiliftEnv
from multilift_mj.gym.vector import FAST, MultiliftVectorEnv


def _singles_step(envs, actions, done):
    """K single environments stepped with Gymnasium's next-step autoreset."""
    out = []
    for k, env in enumerate(envs):
        if done[k]:
            o, _ = env.reset()
            out.append((o, 0.0, False, False))
        else:
            o, r, te, tr, _ = env.step(actions[k])
            out.append((o, r, te, tr))
    return out


def _compare(scenario, over, K, steps, amplitude, seed=5):
    vec = MultiliftVectorEnv(K, scenario, **over)
    singles = [MultiliftEnv(scenario, **over) for _ in range(K)]
    rng = np.random.default_rng(0)
    seen = {"fast": 0, "ends": 0, "terminated": 0}
    try:
        obs, info = vec.reset(seed=seed)
        for k, env in enumerate(singles):
            o, i = env.reset(seed=seed + k)
            np.testing.assert_array_equal(obs[k], o)
            assert info["episode_seed"][k] == i["episode_seed"] == seed + k
        done = np.zeros(K, bool)
        for _ in range(steps):
            a = rng.uniform(-amplitude, amplitude, vec.action_space.shape).astype(np.float32)
            seen["fast"] += int(np.sum(vec._mode == FAST))
            obs, rew, term, trunc, info = vec.step(a)
            for k, (o, r, te, tr) in enumerate(_singles_step(singles, a, done)):
                np.testing.assert_array_equal(obs[k], o)
                assert rew[k] == r and term[k] == te and trunc[k] == tr
                assert info["episode_seed"][k] == singles[k].task.episode_seed
            done = term | trunc
            seen["ends"] += int(done.sum())
            seen["terminated"] += int(term.sum())
    finally:
        vec.close()
        for env in singles:
            env.close()
    return seen


def test_vector_env_equals_single_environments_through_autoresets():
    """Hover, 3 copies, 1 s episodes: 150 steps cross two autoresets per copy."""
    seen = _compare("hover_mc_cable_angle", {"sim.duration_s": 1.0}, 3, 150, 0.3)
    assert seen["ends"] >= 6 and seen["fast"] > 300  # the compiled call did the steps


def test_vector_env_equals_single_environments_through_a_fault():
    """fault_cable_break_4heli: the break (a hand-off event) flown in every copy, as singles fly it."""
    over = {"sim.duration_s": 32.0, "faults": [{"t_s": 30.5, "kind": "cable_break", "cable": 1}]}
    seen = _compare("fault_cable_break_4heli", over, 2, 1620, 0.05)
    assert seen["ends"] == 2


def test_vector_env_equals_single_environments_when_copies_fail():
    """Full-scale residuals: allocations that need ProxSuite and episodes that end unstable."""
    seen = _compare("hover_mc_cable_angle", {"sim.duration_s": 4.0, "stability.max_att_err_deg": 3.0}, 2, 300, 1.0)
    assert seen["terminated"] >= 1


def test_make_vec_uses_the_vector_entry_point():
    env = gymnasium.make_vec("multilift/Hover-v0", 2, vectorization_mode="vector_entry_point", sim__duration_s=0.5)
    try:
        assert isinstance(env.unwrapped, MultiliftVectorEnv) and env.num_envs == 2
        obs, _ = env.reset(seed=1)
        assert obs.shape == (2, env.single_observation_space.shape[0]) and obs.dtype == np.float32
        obs, rew, term, trunc, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        assert rew.shape == (2,) and np.all(rew <= 0.0) and not term.any()
    finally:
        env.close()


def test_vector_env_refuses_what_it_does_not_step():
    with pytest.raises(ValueError, match="wrench"):
        MultiliftVectorEnv(2, layer="cable_forces")
    with pytest.raises(ValueError, match="num_envs"):
        MultiliftVectorEnv(0)
    env = MultiliftVectorEnv(1, **{"sim.duration_s": 0.2})
    try:
        with pytest.raises(RuntimeError, match="reset"):
            env.step(np.zeros((1, 6)))
        env.reset(seed=0)
        with pytest.raises(ValueError, match="shape"):
            env.step(np.zeros(6))
        with pytest.raises(ValueError, match="non-finite"):
            env.step(np.full((1, 6), np.nan))
    finally:
        env.close()
