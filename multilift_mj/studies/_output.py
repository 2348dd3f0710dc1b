"""Output formats shared by the geometry and controllability studies, written with the
atomic helpers of `multilift_mj.storage`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Sequence

from multilift_mj.storage import write_csv, write_text

#: Resolution of the studies' PNG figures, dpi.
FIGURE_DPI = 130


def write_table(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """CSV with floats to 10 significant digits ("\\n" line ends)."""
    write_csv(path, header, ([f"{v:.10g}" if isinstance(v, float) else v for v in row] for row in rows))


def write_summary(path: Path, obj: dict) -> None:
    """The study's summary as indented JSON (plain json.dumps: non-finite values stay
    NaN/Infinity)."""
    write_text(path, json.dumps(obj, indent=2) + "\n")
