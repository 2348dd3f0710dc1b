"""`multilift compile`: build numba's disk cache of the run loop ahead of the first run.

numba compiles the compiled loop (`run.compiled`) and the kernels it calls the first
time a run needs them, once per installation and source version (the cache is keyed on
a hash of every source file, `multilift_mj.jit`). A 0.2 s hover of the shipped
cable-angle scenario triggers exactly that compile; every scenario shares its types, so
later runs of any scenario load it from the disk cache. The environments' stepped step
(`run.handoff`: the same kernels, cut at the layer boundaries) is compiled beside it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

#: The scenario and simulated time of the warm-up: the shortest run that reaches the
#: compiled loop (step 0 runs in Python, steps 1… compiled).
WARMUP_SCENARIO = "hover_mc_cable_angle"
WARMUP_DURATION_S = 0.2


@dataclass(frozen=True)
class WarmUp:
    seconds: float  # wall time of the whole warm-up
    compiled: bool  # False: the cache was already there (or numba is off)
    cache_dir: Path | None
    numba: bool  # numba available and enabled


def warm_up() -> WarmUp:
    """Run the warm-up hover (nothing written); the compile, if any, is announced on stderr."""
    from multilift_mj import jit
    from multilift_mj.config import load_scenario
    from multilift_mj.run.compiled import compile_expected
    from multilift_mj.run.simulation import Simulation

    t0 = time.perf_counter()
    sc = load_scenario(WARMUP_SCENARIO, {"sim.duration_s": WARMUP_DURATION_S})
    sim = Simulation(sc)
    cold = sim.uses_compiled_loop() and compile_expected()
    sim.run()
    if sim.uses_compiled_loop():  # the environments' stepped step (run.handoff), same kernels
        from multilift_mj.run.handoff import warm_up as warm_up_stepped

        warm_up_stepped(Simulation(sc), int(round(WARMUP_DURATION_S / sc.sim.control_dt_s)))
    return WarmUp(time.perf_counter() - t0, cold, jit.CACHE_DIR, jit.AVAILABLE and sim.uses_compiled_loop())
