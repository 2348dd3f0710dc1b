"""TOML text from plain values (the standard library reads TOML but does not write it).

Enough for scenarios: tables of scalars, lists and inline tables, arrays of tables
(a list of dicts, ``[[faults]]``); `tomllib.loads` of
`dumps(d)` gives `d` back (tuples as lists, NaN as NaN).
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def key(k: str) -> str:
    """A key, quoted unless it is a bare key."""
    return k if _BARE_KEY.fullmatch(k) else string(k)


def string(s: str) -> str:
    """A basic string (JSON's escapes are TOML's; DEL must be escaped too)."""
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def value(v: Any) -> str:
    """One TOML value: bool, int, float (inf, nan), str, list/tuple, dict (inline table)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{key(str(k))} = {value(x)}" for k, x in v.items()) + " }" if v else "{}"
    raise TypeError(f"no TOML form for {type(v).__name__}: {v!r}")


def dumps(tables: dict[str, dict[str, Any]], header: str = "") -> str:
    """A document of [section] tables of key = value lines; `header` lines become comments."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for name, body in tables.items():
        # An array of tables ([[name]] per entry) or one table.
        for entry, header_line in ((b, f"[[{key(name)}]]") for b in body) if isinstance(body, list) else ((body, f"[{key(name)}]"),):
            if lines:
                lines.append("")
            lines.append(header_line)
            lines.extend(f"{key(k)} = {value(v)}" for k, v in entry.items())
    return "\n".join(lines) + "\n"
