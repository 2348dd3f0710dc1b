"""Which ProxSuite build the allocator solves with: the portable one, for reproducible runs.

ProxSuite's Python package ships three builds of the same solver (portable, AVX2, AVX-512)
and loads the widest the CPU runs. The vectorised builds give answers that depend on where
in memory the solver's workspace lands (measured here, 2026-12-22: two identical hover
environments driven by the same actions at the wrench layer differed by 4e-17 in the reward
at their first ProxSuite fallback in 23 of 40 trials with the AVX2 build, in 0 of 40 with the
portable build): `multilift run --seed s` would not be bit-for-bit repeatable whenever a
constrained allocation is solved. So importing `multilift_mj` makes the portable build the
one ProxSuite loads, unless ProxSuite was imported first or ``MULTILIFT_PROXSUITE_SIMD=1``
(the allocator's problems are 12–18 variables: the vector units buy nothing measurable).

How: ProxSuite's package picks its build with `proxsuite.instructionset`; a stand-in of
that module saying "no AVX" is put in ``sys.modules`` before ProxSuite is first imported.
`loaded_build()` says which build is in use (tests, ``multilift bench``).
"""

from __future__ import annotations

import os
import sys
import types

#: Environment variable: "1" leaves ProxSuite's own choice (the widest vector build).
SIMD_ENV = "MULTILIFT_PROXSUITE_SIMD"
_STAND_IN = "proxsuite.instructionset"


def prefer_portable() -> None:
    """Make ProxSuite load its portable build when it is first imported (module docstring)."""
    if os.environ.get(SIMD_ENV) == "1" or "proxsuite" in sys.modules or _STAND_IN in sys.modules:
        return
    stand_in = types.ModuleType(_STAND_IN)
    stand_in.__doc__ = "multilift_mj.qp_build: ProxSuite's portable build (no AVX2/AVX-512 build chosen)"
    stand_in.has_AVX512F = stand_in.has_AVX2 = lambda: False
    sys.modules[_STAND_IN] = stand_in


def loaded_build() -> str | None:
    """The name of the ProxSuite build loaded (``proxsuite_pywrap`` = portable), None if not yet."""
    mod = sys.modules.get("proxsuite")
    sub = getattr(mod, "_submodule", None) if mod is not None else None
    return None if sub is None else sub.__name__.rpartition(".")[2]
