"""One step for every entry point: the environments fly what `multilift run` flies.

dm_env (each layer, the project's own controller as the policy), Gymnasium and
PettingZoo (zero residuals) reproduce `multilift run --seed s` bit for bit on scenarios
with faults (the fault applied inside the episode) and with the `li2014` design; the
compiled step of the wrench layer (`run.handoff.SteppedLoop`) equals the readable
Python step under any action.
"""

from __future__ import annotations

import numpy as np
import pytest

from multilift_mj import env as menv
from multilift_mj import marl
from multilift_mj.config import load_scenario
from multilift_mj.gym import MultiliftEnv
from multilift_mj.run import run_scenario

# Faults early in short runs: each fault's reconfiguration happens inside the episode.
CABLE_BREAK = ("fault_cable_break_4heli", {"sim.duration_s": 2.0, "faults.1.t_s": 0.7, "sweep.grid": {}})
HELI_LOSS = ("fault_heli_loss_6heli", {"sim.duration_s": 2.0, "faults.1.t_s": 0.7, "sweep.grid": {}})
LI2014 = ("hover_mc_cable_angle", {"sim.duration_s": 2.0, "control.design": "li2014"})
CASES = {"cable_break": CABLE_BREAK, "heli_loss": HELI_LOSS, "li2014": LI2014}


def _reference(name, overrides, seed):
    return run_scenario(load_scenario(name, overrides), seed)


def _dm_episode(env, policy):
    ts = env.reset()
    qpos = [env.physics.data.qpos.copy()]
    while not ts.last():
        ts = env.step(policy(ts))
        qpos.append(env.physics.data.qpos.copy())
    return np.array(qpos)


FAULT_STEP = 35  # 0.7 s / 20 ms


def _boxed(env, policy):
    """The policy, and a list of the steps where its action left the action box."""
    spec, outside = env.action_spec(), []

    def boxed(ts):
        a = policy(ts)
        if np.any(a < spec.minimum) or np.any(a > spec.maximum):
            outside.append(len(outside_steps))
        outside_steps.append(a)
        return a

    outside_steps: list = []
    return boxed, outside


@pytest.mark.parametrize("layer", menv.LAYERS)
@pytest.mark.parametrize("case", sorted(CASES))
def test_dm_env_project_policy_reproduces_multilift_run(case, layer):
    name, ov = CASES[case]
    ref = _reference(name, ov, 5)
    env = menv.load(name, layer, ov, seed=5)
    policy, outside = _boxed(env, menv.project_policy(env))
    qpos = _dm_episode(env, policy)
    if case != "li2014":  # the fault happened inside the episode
        assert ref.summary["faults"][0]["t_s"] == pytest.approx(0.7)
    if layer == "helicopter_commands" and case != "li2014":
        # The project's own commands leave the action box at the fault step (the
        # command-filter lead differentiates the inversion's jump: ~11 rad of tilt for
        # one step), where the environment clips every action: equal up to there.
        assert outside and outside[0] == FAULT_STEP
        np.testing.assert_array_equal(qpos[: FAULT_STEP + 1], ref.timeseries["qpos"][: FAULT_STEP + 1])
        return
    assert not outside
    np.testing.assert_array_equal(qpos, ref.timeseries["qpos"])


@pytest.mark.parametrize("case", sorted(CASES))
def test_gymnasium_zero_residual_reproduces_multilift_run(case):
    name, ov = CASES[case]
    ref = _reference(name, ov, 7)
    env = MultiliftEnv(name, "wrench", ov)
    env.reset(seed=7)
    qpos = [env.task.simulation.data.qpos.copy()]
    zero = np.zeros(env.action_space.shape, np.float32)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(zero)
        qpos.append(env.task.simulation.data.qpos.copy())
        done = terminated or truncated
    assert truncated and not terminated
    np.testing.assert_array_equal(np.array(qpos), ref.timeseries["qpos"])
    env.close()


@pytest.mark.parametrize("case", ["li2014"])
def test_pettingzoo_zero_actions_reproduce_multilift_run(case):
    name, ov = CASES[case]
    ref = _reference(name, ov, 4)
    env = marl.parallel_env(name, ov)
    env.reset(seed=4)
    qpos = [env.task.simulation.data.qpos.copy()]
    while env.agents:
        env.step({a: np.zeros(4, np.float32) for a in env.agents})
        qpos.append(env.task.simulation.data.qpos.copy())
    np.testing.assert_array_equal(np.array(qpos), ref.timeseries["qpos"])


@pytest.mark.parametrize("layer", menv.LAYERS)
@pytest.mark.parametrize("case", ["hover", "cable_break", "li2014"])
def test_compiled_step_equals_the_python_step_under_random_actions(case, layer):
    name, ov = {"hover": ("hover_mc_cable_angle", {"sim.duration_s": 2.0}), **CASES}[case]
    runs = []
    for compiled in (True, False):
        env = MultiliftEnv(name, layer, {**ov, "sim.compiled_loop": compiled})
        rng = np.random.default_rng(3)
        actions = rng.uniform(-0.3, 0.3, (100, env.action_space.shape[0])).astype(np.float32)
        obs, _ = env.reset(seed=11)
        trace = [obs]
        for a in actions:
            obs, r, terminated, truncated, _ = env.step(a)
            trace.append(np.append(obs, r))
            if terminated or truncated:
                break
        assert (env.task._ep.stepper is not None) == compiled
        runs.append((np.concatenate(trace), env.task.simulation.data.qpos.copy()))
        env.close()
    if layer == "cable_forces":
        # The action is a residual on the project's allocation, which the compiled
        # allocator and the Python one (`CableForceAllocator.allocate`) give equal to
        # round-off, not bit for bit, once constraints bind (`tests/test_compiled_loop.py`).
        np.testing.assert_allclose(runs[0][0], runs[1][0], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(runs[0][1], runs[1][1], rtol=1e-8, atol=1e-9)
    else:
        np.testing.assert_array_equal(runs[0][0], runs[1][0])
        np.testing.assert_array_equal(runs[0][1], runs[1][1])
