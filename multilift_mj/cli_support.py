"""What the CLI says and where it writes, for a newcomer's first hour (issue 31).

* where a result goes (`run_folder`, `sweep_folder`: an earlier one is never replaced
  silently, `multilift_mj.outdirs`);
* how a realtime factor is printed (`fmt_factor`) and a study's result summarised
  (`short_summary`: the full result is a JSON file in the study's folder);
* `multilift compile` (`cmd_compile`: numba's cache built ahead of the first run);
* the `--overwrite` options (`add_overwrite`, `add_out`), a video's target (`video_target`) and
  a study's folder (`result_folder`).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

#: Default output root: renders/ under the current directory (never the installation).
RENDERS = Path("renders")
#: The JSON file each `multilift analyze` study leaves in its folder.
ANALYZE_JSON = {
    "geometry": "geometry_summary.json",
    "controllability": "controllability_summary.json",
    "li2014-rule": "li2014_rule.json",
    "moment-response": "moment_response.json",
}


def fmt_factor(v: Any) -> str:
    """A realtime factor: whole numbers from 10 up, 2 significant digits below (0.054 → "0.054")."""
    if not isinstance(v, (int, float)):
        return "n/a"
    return f"{v:.0f}" if v >= 10 else f"{v:.2g}"


def run_folder(out: str | None, scenario: str, overwrite: bool) -> Path:
    """The run's folder: --out, else ./renders/<the scenario file's stem>/ (a copy saved
    as mine.toml writes renders/mine/, whatever its scenario.name); a folder holding an
    earlier run gives way to NAME-2, NAME-3, … unless --overwrite (`outdirs`)."""
    from multilift_mj import outdirs
    from multilift_mj.config import resolve_path

    path = Path(out) if out else RENDERS / resolve_path(scenario).stem
    return outdirs.choose(path, outdirs.holds_run, overwrite, "run")


def sweep_folder(a: argparse.Namespace) -> Path:
    """--out as given (an earlier sweep there is refused unless --resume or --overwrite);
    else ./renders/sweeps/<the scenario file's stem>/, where an earlier sweep gives way to
    NAME-2, … (`outdirs`) unless --resume or --overwrite name it."""
    if a.out:
        return Path(a.out)
    from multilift_mj import outdirs
    from multilift_mj.config import resolve_path
    from multilift_mj.sweep.execute import DEFAULT_SWEEP_ROOT

    default = DEFAULT_SWEEP_ROOT / resolve_path(a.scenario).stem
    return (
        default if a.resume or a.overwrite else outdirs.choose(default, outdirs.holds_sweep, False, "sweep")
    )


def video_target(output: str | Path | None, run_dir: Path, overwrite: bool) -> Path:
    """Where `multilift render` writes: -o, else RUN/video.mp4; an earlier video there stays
    (video-2.mp4, … unless --overwrite; `outdirs`). Called after every other check."""
    from multilift_mj import outdirs

    return outdirs.choose(Path(output or run_dir / "video.mp4"), outdirs.holds_video, overwrite, "video")


def result_folder(a: argparse.Namespace, default: str, marker: str, what: str) -> Path:
    """A study's folder (`wind`, `analyze`, `validate`): --out, else ./renders/<default>/; one
    that holds an earlier result of the same kind (its `marker` file) gives way to NAME-2, …
    unless --overwrite (`outdirs`)."""
    from multilift_mj import outdirs

    path = Path(a.out) if a.out else RENDERS / default
    return outdirs.choose(path, lambda p: p.is_dir() and (p / marker).exists(), a.overwrite, what)


def add_out(p: argparse.ArgumentParser, default: str) -> None:
    """--out and --overwrite of a study command (`result_folder`)."""
    p.add_argument(
        "--out", help=f"folder (default ./renders/{default}/; NAME-2, … if it holds an earlier one)"
    )
    add_overwrite(p, "result in the folder", "NAME-2, NAME-3, …")


def add_overwrite(p: argparse.ArgumentParser, what: str, default: str) -> None:
    p.add_argument(
        "--overwrite", action="store_true", help=f"replace an earlier {what} (default: write {default})"
    )


def register_compile(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compile", help="compile the run loop with numba now (once per installation; later runs load it)"
    )
    p.set_defaults(func=cmd_compile)


def cmd_compile(a: argparse.Namespace) -> int:  # noqa: ARG001
    from multilift_mj.run.warmup import warm_up

    w = warm_up()
    if w.numba:
        _warm_up_vector()
    if not w.numba:
        print(
            "multilift: numba is off (MULTILIFT_NO_NUMBA) or unavailable: runs use the Python loop, "
            "nothing to compile"
        )
    elif w.compiled:
        print(f"compiled the run loop in {w.seconds:.1f} s; cached in {w.cache_dir}")
    else:
        print(f"the run loop is compiled already (loaded from {w.cache_dir} in {w.seconds:.1f} s)")
    return 0


def _warm_up_vector() -> None:
    """The vector environment's compiled step (`gym.vector`), when the ``rl`` extras are installed."""
    try:
        from multilift_mj.gym.vector import warm_up
    except ImportError:  # no gymnasium / dm_control: nothing to warm up
        return
    warm_up()


def analysis_report(study: str, out: Path, res: dict[str, Any]) -> str:
    """What `multilift analyze` prints: a short summary and where the full JSON is (written
    here for moment-response; the other studies write theirs)."""
    path = out / ANALYZE_JSON[study]
    if study == "moment-response":
        from multilift_mj.storage import write_text

        write_text(path, json.dumps(res, indent=2, default=str) + "\n")
    return "\n".join([*short_summary(res), f"wrote {out} (everything: {path})"])


def short_summary(res: Any, prefix: str = "", depth: int = 0, limit: int = 12) -> list[str]:
    """A study's result in a few lines: its scalars (to 4 significant digits) by dotted
    name, two levels deep; lists are counted, not printed (they are in the JSON file)."""
    lines: list[str] = []
    items = res.items() if isinstance(res, dict) else []
    for k, v in items:
        name = f"{prefix}{k}"
        if isinstance(v, bool) or v is None or isinstance(v, str):
            lines.append(f"  {name}: {v}")
        elif isinstance(v, (int, float)):
            lines.append(f"  {name}: {v:.4g}")
        elif isinstance(v, dict) and depth < 1:
            lines.extend(short_summary(v, f"{name}.", depth + 1, limit))
        elif isinstance(v, (list, tuple, dict)):
            lines.append(f"  {name}: {len(v)} entries")
    if depth == 0 and len(lines) > limit:
        lines = [*lines[:limit], f"  … {len(lines) - limit} more"]
    return lines


def gl_problem() -> str | None:
    """Why MuJoCo cannot load the GL backend MUJOCO_GL names (its library is missing), or None.

    MuJoCo loads that backend when it is imported; without its library the import itself
    fails deep inside PyOpenGL ("'NoneType' object has no attribute 'glGetError'")."""
    gl = os.environ.get("MUJOCO_GL", "").strip().lower()
    libs = {"osmesa": ("OSMesa", "libosmesa6", "egl"), "egl": ("EGL", "libegl1 libgl1-mesa-dri", "osmesa")}
    if gl not in libs:
        return None
    import ctypes.util

    lib, pkg, other = libs[gl]
    if ctypes.util.find_library(lib) is not None:
        return None
    return f"MUJOCO_GL={gl}: lib{lib} is not installed, so MuJoCo cannot render; install it (apt-get install {pkg}), or set MUJOCO_GL={other}, or unset MUJOCO_GL"
