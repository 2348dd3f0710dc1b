"""Lazy re-exports for packages: a name is imported from its submodule on first use, so
importing a package does not pull in what its other modules need (matplotlib, MuJoCo,
ProxSuite, numba kernels)."""

from __future__ import annotations

import importlib
from typing import Any, Callable, Mapping


def lazy_exports(package: str, exports: Mapping[str, str], namespace: dict[str, Any], listed: Mapping[str, str] | None = None) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """(__getattr__, __dir__) for `package`: `exports` maps a name to the submodule that
    defines it; a loaded name is cached in `namespace` (the package's globals()), so later
    look-ups skip __getattr__. `listed`: the names __dir__ shows (default `exports`)."""
    shown = exports if listed is None else listed

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *shown})

    return __getattr__, __dir__
