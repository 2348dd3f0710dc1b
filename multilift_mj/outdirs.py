"""Where a new result goes: never over an earlier one without being asked.

A run, sweep or video whose target already holds an earlier result goes to the first
free sibling instead — ``renders/NAME-2``, ``renders/NAME-3``, … (``video-2.mp4`` for a
video) — and one line on stderr says so; ``--overwrite`` keeps the target and replaces
what is there. The CLI calls these before any work, so the line comes first.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

#: Files whose presence makes a folder hold an earlier run (SPEC §5).
RUN_MARKERS = ("summary.json", "timeseries.npz")
#: Files whose presence makes a folder hold an earlier sweep (SPEC §6).
SWEEP_MARKERS = ("sweep.json", "results.csv", "runs")
#: Highest suffix tried; beyond it the folder is refused (a runaway script).
MAX_SUFFIX = 10_000


def holds_run(path: Path) -> bool:
    return path.is_dir() and any((path / m).exists() for m in RUN_MARKERS)


def holds_sweep(path: Path) -> bool:
    return path.is_dir() and any((path / m).exists() for m in SWEEP_MARKERS)


def holds_video(path: Path) -> bool:
    """An earlier video: a regular file (a symlink, FIFO or device is written through, and a
    folder is refused by the output checks)."""
    return path.is_file() and not path.is_symlink()


def numbered(path: Path, k: int) -> Path:
    """``renders/NAME`` → ``renders/NAME-k``; ``video.mp4`` → ``video-k.mp4``."""
    return path.with_name(f"{path.stem}-{k}{path.suffix}")


def choose(
    path: str | Path, taken: Callable[[Path], bool], overwrite: bool = False, what: str = "run"
) -> Path:
    """`path`, or, where `taken(path)` (it holds an earlier result) and not `overwrite`,
    the first numbered sibling that is neither taken nor otherwise in use (said on stderr)."""
    path = Path(path)
    if overwrite or not taken(path):
        return path
    for k in range(2, MAX_SUFFIX):
        cand = numbered(path, k)
        if not cand.exists():
            print(
                f"multilift: {path} holds an earlier {what}; writing {cand} "
                "(--overwrite replaces the earlier one)",
                file=sys.stderr,
                flush=True,
            )
            return cand
    from multilift_mj.storage import OutputError

    raise OutputError(f"{path}: {MAX_SUFFIX} earlier {what}s beside it; give --out or --overwrite")
