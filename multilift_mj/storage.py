"""Run folders and atomic file writes (text, JSON, NPZ, CSV, figures) (SPEC §5, §11).

Every file is written to a temporary name in its destination folder and moved into
place with os.replace, so an interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import csv
import io as _stdio
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import numpy as np


@contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path next to `path` (same filesystem, so the final os.replace
    is atomic); on success it replaces `path` with mode 0644, on error it is removed.
    `suffix` lets tools that go by the extension (ffmpeg) see the right one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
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
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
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


def write_run(run_dir: str | Path, result: Any) -> Path:
    """Write summary.json, timeseries.npz and model.xml of a RunResult into run_dir."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_text(run_dir / "model.xml", result.model_xml)
    write_npz(run_dir / "timeseries.npz", result.timeseries)
    write_json(run_dir / "summary.json", result.summary)  # last: its presence means "complete"
    return run_dir
