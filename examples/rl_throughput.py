"""Throughput of the Gymnasium environment: aggregate control steps per second of 1, 2 and 4
copies (one process; SyncVectorEnv; AsyncVectorEnv, one subprocess each) and episode resets
per second (`Simulation.reset`, the model kept) against building a new environment.

    python examples/rl_throughput.py --steps 2000

Random residual actions (uniform in [−0.2, 0.2]) at the ``wrench`` layer of
``multilift/Hover-v0``; every figure is the best of `repeats` timings (the machine is shared).
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np
from gymnasium.vector import AsyncVectorEnv, SyncVectorEnv

from multilift_mj.gym import MultiliftEnv

SCENARIO = "hover_mc_cable_angle"


def _make(layer: str = "wrench") -> MultiliftEnv:
    return MultiliftEnv(SCENARIO, layer)


def single_steps_per_s(steps: int, layer: str = "wrench") -> float:
    env = _make(layer)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (steps, env.action_space.shape[0])).astype(np.float32)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t0)


def vector_steps_per_s(vector: type, n: int, steps: int) -> float:
    """Aggregate: n × steps control steps over the wall time of `steps` vector steps."""
    venv = vector([_make] * n)
    try:
        rng = np.random.default_rng(0)
        venv.reset(seed=0)
        venv.step(np.zeros((n, 6), np.float32))  # warm (subprocess start-up outside the timing)
        actions = rng.uniform(-0.2, 0.2, (steps, n, 6)).astype(np.float32)
        t0 = time.perf_counter()
        for a in actions:
            venv.step(a)
        return n * steps / (time.perf_counter() - t0)
    finally:
        venv.close()


def resets_per_s(count: int) -> tuple[float, float]:
    """(resets/s with Simulation.reset, builds/s of a fresh environment + its first reset)."""
    env = _make()
    env.reset(seed=0)
    t0 = time.perf_counter()
    for k in range(count):
        env.reset(seed=k + 1)
    reset_rate = count / (time.perf_counter() - t0)
    n_build = max(count // 10, 3)
    t0 = time.perf_counter()
    for k in range(n_build):
        _make().reset(seed=k)
    return reset_rate, n_build / (time.perf_counter() - t0)


def run(steps: int = 2000, resets: int = 200, repeats: int = 2, verbose: bool = True) -> dict[str, float]:
    best = lambda f: max(f() for _ in range(repeats))
    out = {"single_wrench": best(lambda: single_steps_per_s(steps))}
    out["single_helicopter_commands"] = best(lambda: single_steps_per_s(steps, "helicopter_commands"))
    for vector in (SyncVectorEnv, AsyncVectorEnv):
        for n in (1, 2, 4):
            out[f"{vector.__name__}_{n}"] = best(lambda: vector_steps_per_s(vector, n, steps // n))
    rates = [resets_per_s(resets) for _ in range(repeats)]
    out["resets_per_s"] = max(r for r, _ in rates)
    out["builds_per_s"] = max(b for _, b in rates)
    if verbose:
        for k, v in out.items():
            print(f"{k:>28}: {v:8.0f} /s")
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--resets", type=int, default=200)
    p.add_argument("--repeats", type=int, default=2)
    a = p.parse_args()
    run(a.steps, a.resets, a.repeats)


if __name__ == "__main__":
    main()
