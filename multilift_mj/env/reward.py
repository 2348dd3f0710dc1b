"""The per-control-step reward (`multilift_mj.env` module docstring, "Reward"), compiled:
the one definition the dm_env task (`env.task.MultiliftTask.after_step`) and the vector
environment (`gym.vector`) both call."""

from __future__ import annotations

import math

import numpy as np

from multilift_mj.jit import njit


@njit
def wrapped(a: float) -> float:
    """An angle wrapped to (−π, π] (`frames.wrap_angle` of one number)."""
    return -((-a + math.pi) % (2.0 * math.pi) - math.pi)


@njit
def step_reward(des_pos: np.ndarray, pos: np.ndarray, des_euler: np.ndarray, euler: np.ndarray, t: float,
                tension: np.ndarray, sub_min: np.ndarray, constants: np.ndarray) -> tuple[float, int]:
    """(reward, slack cables) of a control step at the state reached. constants (8,): Δt_c,
    e_p,max (m), e_η,max (rad), pos_scale, att_scale, slack_penalty, and
    stability.tension_loss_after_s (`reward_constants`). A non-finite error reads as its
    threshold; a cable counts slack when its lowest tension at the step's hook
    evaluations (`sub_min`, and `tension` at the control step) is not > 0."""
    dt, pos_max, att_max, pos_scale, att_scale, penalty, loss_after = constants[:7]
    e_p = 0.0
    e_a = 0.0
    for j in range(3):
        e = des_pos[j] - pos[j]
        e_p += e * e
        a = wrapped(des_euler[j] - euler[j])
        e_a += a * a
    e_p = math.sqrt(e_p)
    e_a = math.sqrt(e_a)
    e_p = pos_max if not e_p <= pos_max else e_p  # NaN → the threshold
    e_a = att_max if not e_a <= att_max else e_a
    slack = 0
    if t > loss_after:
        for i in range(tension.shape[0]):
            if not (sub_min[i] > 0.0 and tension[i] > 0.0):  # = not np.minimum(…) > 0 (NaN: slack)
                slack += 1
    return -dt * (e_p / pos_scale + e_a / att_scale + penalty * slack), slack


def reward_constants(dt: float, stability, reward) -> np.ndarray:
    """`step_reward`'s constants from the control step, `[stability]` and a RewardConfig."""
    return np.array([dt, stability.max_pos_err_m, math.radians(stability.max_att_err_deg), reward.pos_scale_m,
                     reward.att_scale_rad, reward.slack_penalty, stability.tension_loss_after_s, 0.0])  # fmt: skip
