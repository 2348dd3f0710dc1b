"""Learn a linear residual on the project's top layer with the cross-entropy method (numpy only).

The task: ``multilift/StepGust4-v0`` (4 helicopters, 6500 kg) at the ``wrench`` layer,
with the 10 m/s step gust from the north moved to t = 0.5 s and 4 s episodes. The
policy is linear in the environment's features with a diagonal structure — 12 gains, one
per axis and error::

    a_F = k_p ⊙ pos_err + k_v ⊙ vel_err        (force residual, allocation frame)
    a_M = k_η ⊙ att_err − k_ω ⊙ omega           (moment residual, body frame)

clipped to [−1, 1]; gains 0 are the project's own controller. CEM: a Gaussian over the
gains (mean 0, σ₀ per gain), each iteration `population` samples are scored by their mean
return over the training seeds, the mean and σ are refitted to the `elite` best. The
learnt mean is then flown on held-out seeds. Headless; run it as

    python examples/cem_residual.py --iterations 8

or call :func:`run` (the learning test does: 43–60 s measured on a shared 2-core machine,
about 10 s with a core to itself).
"""

from __future__ import annotations

import argparse
import time
from typing import Any, Sequence

import numpy as np

from multilift_mj.gym import MultiliftEnv

N_GAINS = 12


def residual_action(gains: np.ndarray, features: np.ndarray) -> np.ndarray:
    """(6,) normalised wrench residual from the 12 gains and the features (module docstring)."""
    x = features.astype(np.float64)
    a = np.empty(6)
    a[:3] = gains[0:3] * x[0:3] + gains[6:9] * x[3:6]  # pos_err, vel_err
    a[3:] = gains[3:6] * x[6:9] - gains[9:12] * x[9:12]  # att_err, omega
    return np.clip(a, -1.0, 1.0)


def episode_return(env: MultiliftEnv, gains: np.ndarray, seed: int) -> float:
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, _ = env.step(residual_action(gains, obs))
        total += reward
        if terminated or truncated:
            return total


def make_env(duration_s: float = 4.0, gust_start_s: float = 0.5) -> MultiliftEnv:
    return MultiliftEnv("step_gust_4heli", "wrench", {"sim.duration_s": duration_s, "wind.gust_start_s": gust_start_s})


def run(
    iterations: int = 5,
    population: int = 12,
    elite: int = 4,
    sigma0: float = 0.7,
    seed: int = 0,
    train_seeds: Sequence[int] = (1, 2),
    test_seeds: Sequence[int] = (3, 4),
    duration_s: float = 4.0,
    verbose: bool = True,
) -> dict[str, Any]:
    """CEM on the gains; returns the learning curve (mean training return of the mean
    gains before and after each iteration), the gains, and the held-out returns of the
    starting policy (gains 0: the project's controller) and of the learnt one."""
    env = make_env(duration_s)
    rng = np.random.default_rng(seed)
    mean, sigma = np.zeros(N_GAINS), np.full(N_GAINS, float(sigma0))

    def score(gains: np.ndarray) -> float:
        return float(np.mean([episode_return(env, gains, s) for s in train_seeds]))

    t0 = time.perf_counter()
    curve = [score(mean)]
    for it in range(iterations):
        samples = mean + sigma * rng.standard_normal((population, N_GAINS))
        scores = np.array([score(g) for g in samples])
        best = samples[np.argsort(-scores)[:elite]]
        mean, sigma = best.mean(axis=0), best.std(axis=0) + 0.02  # floor: keep exploring
        curve.append(score(mean))
        if verbose:
            print(f"iteration {it + 1}: training return {curve[-1]:.4f} (best sample {scores.max():.4f}), {time.perf_counter() - t0:.1f} s", flush=True)
    start_test = [episode_return(env, np.zeros(N_GAINS), s) for s in test_seeds]
    learnt_test = [episode_return(env, mean, s) for s in test_seeds]
    env.close()
    out = {"curve": curve, "gains": mean, "test_start": start_test, "test_learnt": learnt_test, "wall_s": time.perf_counter() - t0}
    if verbose:
        print(f"training return {curve[0]:.4f} -> {curve[-1]:.4f}; held-out {np.mean(start_test):.4f} -> {np.mean(learnt_test):.4f}; {out['wall_s']:.1f} s")
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--iterations", type=int, default=5)
    p.add_argument("--population", type=int, default=12)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    run(iterations=a.iterations, population=a.population, seed=a.seed)


if __name__ == "__main__":
    main()
