"""Cable-force allocation: the middle control layer (SPEC §3.2).

Least-norm solution plus a null-space correction from a persistent ProxSuite QP (fuel,
soft cable angle, tension bounds, helicopter separation); the method, the cost, the
constraints, the shortcuts and the fallbacks are described in :mod:`.allocator`.

Modules, by concern:

- :mod:`.settings`: `AllocatorSettings`, the one place of the allocator's defaults,
  their reasons and their checks (the scenario configuration takes them from there);
- :mod:`.constraints`: tension polyhedron and rows, cable frames, the separation
  linearisation, attachment checks (shared by the allocator and the reference QP);
- :mod:`.kernels`: the compiled (numba) hot path on an `AllocatorKernelState`:
  relinearisation, unconstrained and certified active-set shortcuts, `compiled_allocate`
  (and the FLAG_* indices of the allocator's per-call flags);
- :mod:`.allocator`: `CableForceAllocator`, `AllocationResult`, `AllocationStatus`;
- :mod:`.reference`: `solve_full_qp`, the same QP in all 3N variables through qpsolvers.

The names below are imported from their modules on first use, so that importing the
settings alone (as `multilift_mj.config` does) does not load numba, ProxSuite or
qpsolvers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from multilift_mj.lazy import lazy_exports

if TYPE_CHECKING:
    from multilift_mj.control.allocation.allocator import AllocationResult, AllocationStatus, CableForceAllocator
    from multilift_mj.control.allocation.constraints import predicted_helicopter_positions_body, tension_polyhedron
    from multilift_mj.control.allocation.kernels import AllocatorKernelState, compiled_allocate
    from multilift_mj.control.allocation.reference import AllocationInfeasibleError, solve_full_qp
    from multilift_mj.control.allocation.settings import AllocatorSettings

#: Public name → the module (of this package) that defines it.
_EXPORTS = {
    "AllocatorSettings": "settings",
    "predicted_helicopter_positions_body": "constraints",
    "tension_polyhedron": "constraints",
    "AllocatorKernelState": "kernels",
    "compiled_allocate": "kernels",
    "AllocationResult": "allocator",
    "AllocationStatus": "allocator",
    "CableForceAllocator": "allocator",
    "AllocationInfeasibleError": "reference",
    "solve_full_qp": "reference",
}

__all__ = [
    "AllocationInfeasibleError",
    "AllocationResult",
    "AllocationStatus",
    "AllocatorKernelState",
    "AllocatorSettings",
    "CableForceAllocator",
    "compiled_allocate",
    "predicted_helicopter_positions_body",
    "solve_full_qp",
    "tension_polyhedron",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())  # later look-ups skip __getattr__

