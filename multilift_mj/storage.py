"""Run folders and atomic file writes (text, JSON, NPZ, CSV, Parquet, figures) (SPEC §5, §11).

Every file is written to a temporary name in its destination folder and moved into
place with os.replace, so an interrupted run never leaves a half-written file. The
temporary names carry the writer's process id (``.NAME.PID.XXXX.tmp``); the next write
of NAME removes those whose process is gone (a killed writer's leftovers).

A target that is a symlink is written through (its target is replaced, the link
kept); one that is a device, FIFO or socket is written to directly (``-o /dev/stdout``,
``-o /dev/null``), never replaced.

A run folder is written as a whole (`write_run`): into a hidden sibling folder that
then takes the old folder's place (an atomic exchange where the OS has one), so no
file of an earlier run ever sits beside the new data and a kill or a full disk leaves
the old folder as it was.
"""

from __future__ import annotations

import csv
import errno
import io as _stdio
import json
import os
import re
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import numpy as np


class OutputError(ValueError):
    """An output target that cannot be written (exists as a file, not writable, holds
    foreign files); str(err) is the one line shown to the user (exit 2)."""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


#: Temporary names of this module: .NAME.PID.RANDOM then .tmp[.ext] (files) or .new/.old (folders).
_TEMP_NAME = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[A-Za-z0-9_]+(?:\.tmp(?:\.\w+)?|\.new|\.old)$")


def remove_stale_temps(folder: Path, name: str | None = None) -> None:
    """Remove the temporary files and folders in `folder` (of target `name`, or of any)
    whose writer process is gone: what a killed write left behind."""
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for e in entries:
        m = _TEMP_NAME.match(e.name)
        if m is None or (name is not None and m["name"] != name):
            continue
        pid = int(m["pid"])
        if pid == os.getpid() or _pid_alive(pid):
            continue
        try:
            if e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path, ignore_errors=True)
            else:
                os.unlink(e.path)
        except OSError:
            pass


def is_stream(path: str | Path) -> bool:
    """Whether `path` is written to, never replaced: a device, FIFO or socket (after
    symlinks), or anything existing under /dev or /proc (/dev/stdout may be a file)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)) or os.path.abspath(path).startswith(("/dev/", "/proc/"))


@contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path next to `path` (same filesystem, so the final os.replace
    is atomic); on success it replaces `path` with mode 0644, on error it is removed.
    `suffix` lets tools that go by the extension (ffmpeg) see the right one.

    A symlink is followed (its target is replaced); a device, FIFO or socket gets the
    finished bytes written into it (the temporary file then lives in the temp folder)."""
    path = Path(path)
    if not is_stream(path) and path.is_symlink():
        path = Path(os.path.realpath(path))
    if is_stream(path):
        fd, tmp = tempfile.mkstemp(prefix="multilift.", suffix=suffix)
        os.close(fd)
        try:
            yield Path(tmp)
            with open(tmp, "rb") as src, open(path, "wb") as dst:
                shutil.copyfileobj(src, dst)
        except BrokenPipeError:  # a FIFO whose reader went away: bad target, not a crash
            raise OutputError(f"{path}: its reader closed it before the output was written") from None
        finally:
            os.unlink(tmp)
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(path.parent, path.name)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files; outputs are meant to be shared
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_text(path: str | Path, text: str) -> None:
    """`text` as UTF-8 with "\n" line ends (whatever the platform or locale), atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())  # NaN inside an array → null too
    if isinstance(o, np.generic):
        return _finite(o.item())
    if isinstance(o, float) and not np.isfinite(o):
        return None
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _finite(o: Any) -> Any:
    """NaN/inf → None so the JSON is standard."""
    if isinstance(o, float) and not np.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    return o


def write_bytes(path: str | Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def save_figure(fig: Any, path: str | Path, dpi: int = 110, close: bool = True) -> Path:
    """A matplotlib figure as PNG at `path`, atomically; the figure is closed afterwards
    (also when saving fails) unless `close` is False."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return Path(path)


def write_csv(path: str | Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """A CSV file (header row, then `rows`, "\n" line ends), atomically."""
    buf = _stdio.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(header))
    w.writerows(rows)
    write_text(path, buf.getvalue())
    return Path(path)


def write_parquet(path: str | Path, table: Any) -> Path:
    """A pyarrow Table as a Parquet file, atomically."""
    import pyarrow.parquet as pq

    with atomic_path(path, suffix=".tmp.parquet") as tmp:
        pq.write_table(table, tmp)
    return Path(path)


def write_json(path: str | Path, obj: Any) -> None:
    write_text(path, json.dumps(_finite(obj), indent=2, default=_json_default) + "\n")


def write_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)


def load_timeseries(run_dir: str | Path) -> dict[str, np.ndarray]:
    with np.load(Path(run_dir) / "timeseries.npz", allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def load_summary(run_dir: str | Path) -> dict[str, Any]:
    return json.loads((Path(run_dir) / "summary.json").read_text())


#: What a run folder may hold (`write_run` replaces a folder only if it holds nothing else):
#: the run's files, its plots, its exports (`multilift export`), videos rendered into it,
#: hidden temporary files.
RUN_FILES = ("model.xml", "timeseries.npz", "summary.json", "plots", "timeseries.nc", "timeseries.csv", "timeseries.parquet")


def _nearest_existing(p: Path) -> Path:
    p = Path(os.path.abspath(p))
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def probe_writable(base: Path, target: str | Path, what: str) -> None:
    """OutputError naming `target` unless a file can be created (and removed) in the
    folder `base`: access bits do not tell of /proc, /sys, a full or read-only mount or
    an ACL, so the folder is tried before any work (the probe's name is a temporary one
    of this module: a killed probe is cleaned up like a killed write)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=base, prefix=f".multilift-probe.{os.getpid()}.", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise OutputError(f"{what} {target}: cannot write in {base} ({e.strerror or type(e).__name__})") from None


def check_output_dir(path: str | Path, what: str = "--out") -> None:
    """OutputError unless `path` is a folder, or can be made one, that this process may
    write (a file is created and removed in it, or in its nearest existing parent)."""
    p = Path(path)
    if os.path.lexists(p) and not p.is_dir():
        raise OutputError(f"{what} {p}: exists and is not a folder")
    base = p if p.is_dir() else _nearest_existing(p)
    if not base.is_dir():
        raise OutputError(f"{what} {p}: {base} is not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {p}: {base} is not writable")
    probe_writable(base, p, what)


def check_output_file(path: str | Path, what: str = "-o") -> None:
    """OutputError unless `path` can be written as a file ("-" = standard output is fine)."""
    if str(path) == "-":
        return
    p = Path(path)
    if p.is_dir():
        raise OutputError(f"{what} {p}: is a folder (give a file name)")
    if is_stream(p):
        if not os.access(p, os.W_OK):
            raise OutputError(f"{what} {p}: not writable")
        return
    parent = (Path(os.path.realpath(p)) if p.is_symlink() else Path(os.path.abspath(p))).parent
    base = _nearest_existing(parent)
    if not base.is_dir():
        raise OutputError(f"{what} {p}: {base} is not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {p}: {base} is not writable")
    probe_writable(base, p, what)


def _foreign_entries(run_dir: Path) -> list[str]:
    try:
        names = os.listdir(run_dir)
    except FileNotFoundError:
        return []
    return sorted(n for n in names if n not in RUN_FILES and not n.startswith(".") and not n.endswith(".mp4"))


def check_run_dir(run_dir: str | Path, what: str = "--out") -> None:
    """OutputError unless `run_dir` can take a run folder: absent, empty, or an earlier
    run folder (nothing in it but `RUN_FILES`, videos and hidden temporary files)."""
    check_output_dir(run_dir, what)
    p = Path(os.path.realpath(run_dir))
    if p.is_dir():
        check_output_dir(p.parent, what)
        foreign = _foreign_entries(p)
        if foreign:
            raise OutputError(
                f"{what} {run_dir}: holds files that are not part of a run folder ({', '.join(foreign[:3])}{', …' if len(foreign) > 3 else ''}); "
                "a run replaces its folder as a whole: give another --out or empty it"
            )


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def replace_dir(new: Path, target: Path) -> None:
    """Put folder `new` in the place of `target` (absent or a folder) and delete the old one."""
    if not os.path.lexists(target):
        os.rename(new, target)
        return
    if _exchange(new, target):
        shutil.rmtree(new, ignore_errors=True)  # now the old folder
        return
    old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.{os.getpid()}.", suffix=".old"))
    os.rename(target, old / "run")
    os.rename(new, target)
    shutil.rmtree(old, ignore_errors=True)


def write_run(run_dir: str | Path, result: Any) -> Path:
    """Write summary.json, timeseries.npz and model.xml of a RunResult as the folder run_dir.

    The files go to a hidden sibling folder that replaces run_dir only when all three are
    written (`replace_dir`), so an earlier run's files (plots, video) never remain beside
    the new data and a failed or killed write leaves the old folder untouched; leftovers
    of killed writers are removed first. OutputError if run_dir holds foreign files.
    """
    run_dir = Path(run_dir)
    if run_dir.is_symlink():
        run_dir = Path(os.path.realpath(run_dir))
    check_run_dir(run_dir)
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(run_dir.parent, run_dir.name)
    tmp = Path(tempfile.mkdtemp(dir=run_dir.parent, prefix=f".{run_dir.name}.{os.getpid()}.", suffix=".new"))
    try:
        write_text(tmp / "model.xml", result.model_xml)
        write_npz(tmp / "timeseries.npz", result.timeseries)
        write_json(tmp / "summary.json", result.summary)
        os.chmod(tmp, 0o755)  # mkdtemp makes 0700 folders; outputs are meant to be shared
        replace_dir(tmp, run_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return run_dir
