"""A baseline that learns, with numpy only (a slow case: `make test-slow`, CI): the
cross-entropy method on a linear residual policy (examples/cem_residual.py) beats its
starting policy — the project's own controller — by a stated margin, on its training
seeds and on seeds it never saw."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Required improvement of the return (an error-time integral, < 0) over the starting policy.
TRAIN_MARGIN = 0.20
HELD_OUT_MARGIN = 0.15


def _example(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # 120 episodes: ~45 s on 2 shared cores (make test-slow, CI)
def test_cem_learns_a_residual_that_beats_the_project_controller():
    cem = _example("cem_residual")
    out = cem.run(iterations=5, population=12, elite=4, sigma0=0.7, seed=0, verbose=False)  # ~20 s on 2 cores
    curve = np.array(out["curve"])
    assert np.all(curve < 0)
    # The start is the project's controller (gains 0); 5 iterations cut its error integral by ≥ 20 %
    # (measured: -0.160 -> -0.117, 27 %).
    assert curve[-1] >= (1 - TRAIN_MARGIN) * curve[0]
    assert curve[-1] == curve.max()
    # Not an over-fit to the training seeds' gusts and noise: held-out seeds gain ≥ 15 % each
    # (measured: 28 % and 32 %).
    for start, learnt in zip(out["test_start"], out["test_learnt"]):
        assert learnt >= (1 - HELD_OUT_MARGIN) * start
    # What it learnt is physical: stiffer position feedback along the gust's axis (x, north).
    assert out["gains"][0] > 0.5


def test_ppo_example_parses_and_needs_only_the_rl_extra():
    source = (ROOT / "examples" / "train_ppo.py").read_text()
    compile(source, "train_ppo.py", "exec")
    assert "stable_baselines3" in source and "multilift/StepGust4-v0" in source
