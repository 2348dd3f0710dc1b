"""multilift_mj: cooperative multi-helicopter slung-load transport in MuJoCo.

Frames: every public function speaks NED (inertial) and FRD (payload body);
`multilift_mj.frames` is the only module that converts to MuJoCo's z-up world.

Results as data (imported on first use, so `import multilift_mj` stays light):
`load_run(run_dir)` → xarray.Dataset, `load_sweep(sweep_dir)` → pandas.DataFrame
(`multilift_mj.results`).

ProxSuite (the allocator's QP solver) is loaded as its portable build, for runs that
repeat bit for bit (`multilift_mj.qp_build`).

`SPEC §n` in docstrings refers to docs/SPEC.md; docs/architecture.md maps the modules.
"""

from multilift_mj.lazy import lazy_exports
from multilift_mj.qp_build import prefer_portable

prefer_portable()  # ProxSuite's portable build: allocations repeatable bit for bit (`qp_build`)

__version__ = "0.1.0"

__getattr__, __dir__ = lazy_exports(__name__, {"load_run": "results", "load_sweep": "results"}, globals())
__all__ = ["__version__", "load_run", "load_sweep"]
