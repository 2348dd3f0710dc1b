"""Sweep run records (SPEC §6): their identity, their checks, quarantine; the folder lock.

A record (``runs/<run_id>.json``) carries its run's full identity: run id, cell,
replicate, the cell's values (in grid order), the derived seed and the sha256 of the
run's resolved scenario (`plan.run_config_hash`). A record is used only when all of
them match the plan's task for that run id and it is complete (status "failed", or
"ok" with every metric in its summary). Anything else — bytes that do not decode, a
record of another sweep or of other settings, an "ok" without a summary — is moved to
``quarantine/`` with one line on standard error naming the file and why, and its run
is done again: no record can put one run's numbers on another run's row, and no bad
record blocks the rest.

One sweep at a time per folder: `sweep_lock` holds an exclusive lock on
``<out>/.sweep.lock`` for the whole sweep, so a second sweep on the same ``--out``
is refused instead of interleaving or deleting the first one's records.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from multilift_mj.config import ConfigError
from multilift_mj.sweep.plan import RunTask, SweepPlan, _jsonable
from multilift_mj.sweep.report import METRICS

QUARANTINE_DIR = "quarantine"
LOCK_FILE = ".sweep.lock"


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_path(out_dir: Path, rid: str) -> Path:
    return Path(out_dir) / "runs" / f"{rid}.json"


def record_problem(rec: Any, task: RunTask) -> str | None:
    """Why `rec` is not a complete record of `task` (one phrase), or None."""
    if not isinstance(rec, dict):
        return "not a JSON object"
    for key, mine in (("run_id", task.run_id), ("cell", task.cell), ("replicate", task.replicate), ("seed", task.seed)):
        if rec.get(key) != mine:
            return f"{key} {json.dumps(rec.get(key))} is not this sweep's {json.dumps(mine)}"
    values = rec.get("values")
    if not isinstance(values, dict) or json.dumps(list(values.items())) != json.dumps(list(_jsonable(task.values).items())):
        return f"values {json.dumps(values)} are not this cell's {json.dumps(_jsonable(task.values))}"
    if rec.get("config_sha256") != task.config_sha256:
        return "its resolved scenario (config_sha256) is not this sweep's"
    status = rec.get("status")
    if status not in ("ok", "failed"):
        return f"status {json.dumps(status)} is neither \"ok\" nor \"failed\""
    if status == "ok":
        summary = rec.get("summary")
        missing = [m for m in METRICS if not isinstance(summary, dict) or m not in summary]
        if missing:
            return f"status \"ok\" without {'a summary' if not isinstance(summary, dict) or not summary else ', '.join(missing)}"
    return None


def quarantine(out_dir: Path, path: Path, why: str) -> Path:
    """Move `path` into <out_dir>/quarantine/ (never overwriting) and say so on stderr."""
    qdir = Path(out_dir) / QUARANTINE_DIR
    qdir.mkdir(parents=True, exist_ok=True)
    dest = qdir / path.name
    if os.path.lexists(dest):
        dest = qdir / f"{path.stem}.{time.strftime('%Y%m%dT%H%M%S')}.{os.getpid()}{path.suffix}"
    os.replace(path, dest)
    try:
        rel = path.relative_to(out_dir)
    except ValueError:
        rel = path
    _stderr(f"multilift: {Path(out_dir) / rel}: {why}; moved to {dest} (that run is done again)")
    return dest


def read_record(path: Path) -> tuple[Any, str | None]:
    """(parsed JSON, None), or (None, why it cannot be read)."""
    try:
        return json.loads(path.read_bytes().decode("utf-8")), None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        return None, f"unreadable ({type(e).__name__}: {' '.join(str(e).split())[:160]})"


def load_records(out_dir: str | Path, plan: SweepPlan, set_aside: bool = False) -> dict[str, dict[str, Any]]:
    """The complete records of `plan` in out_dir, by run id. Others are skipped, or with
    `set_aside` moved to quarantine/ (see module docstring)."""
    out_dir = Path(out_dir)
    found: dict[str, dict[str, Any]] = {}
    for t in plan.tasks:
        p = run_path(out_dir, t.run_id)
        if not p.is_file():
            continue
        rec, why = read_record(p)
        if why is None:
            why = record_problem(rec, t)
        if why is None:
            found[t.run_id] = rec
        elif set_aside:
            quarantine(out_dir, p, why)
    return found


def read_manifest(path: Path) -> tuple[dict[str, Any] | None, str | None]:
    """(manifest, None) or (None, why not); (None, None) when there is none."""
    if not path.is_file():
        return None, None
    data, why = read_record(path)
    if why is None and not isinstance(data, dict):
        why = "not a JSON object"
    return (data, None) if why is None else (None, why)


@contextmanager
def sweep_lock(out_dir: Path) -> Iterator[None]:
    """Hold <out_dir>/.sweep.lock exclusively (flock) while the body runs; ConfigError
    at once when another process holds it. Creates out_dir."""
    try:
        import fcntl
    except ImportError:  # no flock on this platform: no lock
        yield
        return
    out_dir = Path(out_dir)
    made = [p for p in (out_dir, *out_dir.parents) if not p.exists()]  # the folders this lock creates
    had_lock = (out_dir / LOCK_FILE).exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    fh = open(out_dir / LOCK_FILE, "a+", encoding="utf-8")
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            raise ConfigError(
                f"--out {out_dir}: another sweep is running in this folder ({holder}); wait for it to finish or give another --out"
            ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%dT%H:%M:%S%z')}\n")
        fh.flush()
        try:
            yield
        except BaseException:
            _leave_nothing(out_dir, made, had_lock)  # a failure before anything was written leaves no trace
            raise
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
    finally:
        fh.close()


def _leave_nothing(out_dir: Path, made: list[Path], had_lock: bool) -> None:
    """Remove the lock file this process made, and the folders it made, when nothing
    else was written beside it (a sweep that failed before its first run)."""
    try:
        if had_lock or sorted(os.listdir(out_dir)) != [LOCK_FILE]:
            return
        os.unlink(out_dir / LOCK_FILE)
        for p in made:  # deepest first
            os.rmdir(p)
    except OSError:
        pass
