"""No command writes over its own input (issue 32).

Every command names its output targets and the files it reads; before any work,
`refuse_inputs` compares them after resolving links (and, where both exist, by device
and inode, so a hard link counts as well): an output that *is* one of the inputs, a
folder replaced as a whole that holds one, or a folder written into whose files would
land on one, is refused with one line (OutputError, exit 2). The writability of each
target is probed in `storage.check_output_dir` / `check_output_file`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

from multilift_mj.storage import OutputError

#: The files of a run folder that the commands reading it take as input.
RUN_INPUTS = ("timeseries.npz", "summary.json", "model.xml")


def _real(p: str | Path) -> Path:
    return Path(os.path.realpath(os.path.abspath(p)))


def _same(a: Path, b: Path) -> bool:
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def run_inputs(run_dir: str | Path) -> list[Path]:
    """The files a command that reads run folder `run_dir` takes as input."""
    return [Path(run_dir) / name for name in RUN_INPUTS]


def refuse_inputs(
    output: str | Path | None,
    inputs: Iterable[str | Path | None],
    what: str = "-o",
    *,
    folder: str = "",
    writes: Iterable[str] = (),
) -> None:
    """OutputError if writing `output` would replace one of `inputs` (None entries and
    standard output "-" are skipped).

    folder="": `output` is a file; "replaced": a folder replaced as a whole (a run
    folder): no input may lie inside it; "written": a folder the command writes the
    entries `writes` (names, a folder's name covers what is under it) into."""
    if output is None or str(output) == "-":
        return
    out = _real(output)
    for item in inputs:
        if item is None or str(item) in ("", "-"):
            continue
        src = _real(item)
        if folder == "replaced":
            clash = _inside(src, out) or _same(src, out)
        elif folder == "written":
            clash = _same(src, out) or any(
                _inside(src, out / name) or _same(src, out / name) for name in writes
            )
        else:
            clash = _same(src, out) or _inside(out, src) and src.is_file()
        if clash:
            raise OutputError(
                f"{what} {output}: would write over {item}, an input of this command; "
                "give another output path"
            )


def scenario_inputs(name: str | Path, sc: object) -> list[Path | None]:
    """The files a command that takes scenario `name` (built as `sc`) reads: the
    scenario file and its aero table."""
    from multilift_mj.config import resolve_path

    table = getattr(getattr(sc, "aero", None), "table", "")
    return [resolve_path(name), Path(table) if table else None]


#: What a sweep writes into its folder (`multilift_mj.sweep`).
SWEEP_WRITES = (
    "sweep.json",
    "results.csv",
    "results.parquet",
    "tables.md",
    "runs",
    "quarantine",
    ".sweep.lock",
)


def refuse_sweep_inputs(out: str | Path, scenario_path: str | Path, tables: Iterable[str]) -> None:
    """`refuse_inputs` for a sweep folder: its scenario file and aero tables."""
    refuse_inputs(
        out, [scenario_path, *(t for t in tables if t)], "--out", folder="written", writes=SWEEP_WRITES
    )
