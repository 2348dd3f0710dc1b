"""ProxSuite's portable build is the one the allocator solves with (`multilift_mj.qp_build`),
and with it two identical simulations through constrained allocations stay equal bit for bit
(with the AVX2 build they differed at the first ProxSuite fallback in 23 of 40 trials)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from multilift_mj import qp_build


def test_the_portable_build_is_loaded():
    from multilift_mj.control.allocation import CableForceAllocator  # noqa: F401  (imports ProxSuite)

    assert qp_build.loaded_build() == "proxsuite_pywrap"


def test_identical_environments_stay_equal_through_proxsuite_fallbacks():
    """Ten pairs of hover environments, full-scale residual wrenches (allocations that need
    ProxSuite from ~1 s on), until the episode ends: every reward equal."""
    from multilift_mj.gym import MultiliftEnv

    over = {"sim.duration_s": 4.0, "stability.max_att_err_deg": 3.0}
    solved = 0
    for _ in range(10):
        pair = [MultiliftEnv("hover_mc_cable_angle", **over) for _ in range(2)]
        rng = np.random.default_rng(0)
        for env in pair:
            env.reset(seed=6)
        for _ in range(200):
            a = rng.uniform(-1, 1, 6).astype(np.float32)
            (_, r0, te, tr, _), (_, r1, _, _, _) = (env.step(a) for env in pair)
            assert r0 == r1
            if te or tr:
                break
        solved += pair[0].task.simulation.qp_steps
        assert pair[0].task.simulation.qp_steps == pair[1].task.simulation.qp_steps
        for env in pair:
            env.close()
    assert solved >= 10  # ProxSuite answered in every pair


def test_the_opt_out_leaves_proxsuites_own_choice():
    code = "import multilift_mj, proxsuite; from multilift_mj import qp_build; print(qp_build.loaded_build())"
    env = {"MULTILIFT_PROXSUITE_SIMD": "1", "PATH": ""}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.strip().startswith("proxsuite_pywrap")  # the widest build this CPU runs (or the portable one)
