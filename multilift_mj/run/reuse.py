"""Built simulations kept for reuse: a sweep worker runs hundreds of scenarios that share
one model structure, and resets a kept `Simulation` instead of building a new one
(`Simulation.reset`: bit-identical to a fresh build)."""

from __future__ import annotations

import threading
from collections import OrderedDict

from multilift_mj.config import Scenario
from multilift_mj.model import model_key
from multilift_mj.run.recorder import RunResult
from multilift_mj.run.simulation import Simulation


class SimulationCache:
    """Up to `size` simulations by `model.model_key`, least recently used dropped first.

    `get(sc, seed)` returns a simulation in the state of `Simulation(sc, seed)`: a kept
    one reset to (sc, seed), or a new one. One cache serves one thread at a time.
    """

    def __init__(self, size: int = 4) -> None:
        self.size = size
        self._sims: OrderedDict[tuple, Simulation] = OrderedDict()
        self.built = self.reused = 0

    def get(self, sc: Scenario, seed: int | None = None) -> Simulation:
        key = model_key(sc)
        sim = self._sims.pop(key, None)
        if sim is None:
            sim = Simulation(sc, seed)
            self.built += 1
        else:
            sim.reset(seed, sc)
            self.reused += 1
        self._sims[key] = sim
        while len(self._sims) > self.size:
            self._sims.popitem(last=False)
        return sim

    def run(self, sc: Scenario, seed: int | None = None) -> RunResult:
        """`Simulation(sc, seed).run()`, on a kept simulation where one fits. A run that
        raises drops its simulation (nothing half-run is reused)."""
        sim = self.get(sc, seed)
        try:
            return sim.run()
        except BaseException:
            self._sims.pop(model_key(sc), None)
            raise


_local = threading.local()


def thread_cache() -> SimulationCache:
    """This thread's cache (Dask workers may run tasks on several threads)."""
    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = SimulationCache()
    return cache
