"""Scenario values from TOML to the types of the scenario's dataclass fields (`config`).

Kept apart from `config` for its size; `coerce` raises the `error` class it is given
(config's `ConfigError`) with a one-line message naming the file, the key and the value.
"""

from __future__ import annotations

import typing
from typing import Any


def coerce(where: str, key: str, value: Any, typ: Any, ConfigError: type[Exception]) -> Any:  # noqa: N803 (the error class)
    origin = typing.get_origin(typ)
    bad = ConfigError(f"{where}: {key} = {value!r}: expected {getattr(typ, '__name__', str(typ))}")
    if typ is bool:
        if not isinstance(value, bool):
            raise bad
        return value
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad
        return value
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad
        try:
            return float(value)
        except OverflowError:  # an int beyond any float
            raise ConfigError(f"{where}: {key} = {value!r}: must be finite") from None
    if typ is str:
        if not isinstance(value, str):
            raise bad
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)) or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in value
        ):
            raise ConfigError(f"{where}: {key} = {value!r}: expected a list of numbers")
        try:
            return tuple(float(v) for v in value)
        except OverflowError:
            raise ConfigError(f"{where}: {key} = {value!r}: must be finite numbers") from None
    if typ is dict or origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: {key} = {value!r}: expected a table")
        return dict(value)
    raise bad
