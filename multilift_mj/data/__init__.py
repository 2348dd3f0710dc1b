"""Data shipped inside the package, found through `importlib.resources`.

    scenarios/*.toml             the shipped scenarios: every .toml file here is a scenario
                                 (`multilift scenarios` lists them; they ship in the wheel)
    aero/conex_coefficients.csv  the container's aerodynamic table (format: aero/README.md)

A scenario is named by path, or by its file name (with or without .toml) in a
scenario folder: first the user's folders — ``--scenario-dir DIR`` on the command
line, or ``$MULTILIFT_SCENARIO_PATH`` (folders separated by ``os.pathsep``) — then
the shipped one. A user's file of the same name shadows the shipped scenario.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

#: Environment variable naming the user's scenario folders (``os.pathsep``-separated).
SCENARIO_PATH_ENV = "MULTILIFT_SCENARIO_PATH"


def _here() -> Path:
    # pip installs wheels unpacked, so the package's files are plain files on disk.
    return Path(str(resources.files(__name__)))


#: The shipped scenario folder and container aero table.
SCENARIO_DIR = _here() / "scenarios"
AERO_TABLE = _here() / "aero" / "conex_coefficients.csv"


def user_scenario_dirs() -> list[Path]:
    """The folders named by $MULTILIFT_SCENARIO_PATH, in order (empty entries skipped)."""
    return [Path(p).expanduser() for p in os.environ.get(SCENARIO_PATH_ENV, "").split(os.pathsep) if p.strip()]


def scenario_dirs() -> list[Path]:
    """Where scenario names are looked up, in order: the user's folders, then the shipped one."""
    return [*user_scenario_dirs(), SCENARIO_DIR]


def find_scenario(name: str | os.PathLike[str]) -> Path | None:
    """A scenario file by path, or by name (with or without .toml) in `scenario_dirs()`."""
    p = Path(name)
    if p.is_file():
        return p
    for d in scenario_dirs():
        for cand in (d / p.name, d / f"{p.name}.toml"):
            if cand.is_file():
                return cand
    return None


def known_scenarios() -> dict[str, Path]:
    """Every scenario name in `scenario_dirs()` → its file (the first folder wins), sorted by name."""
    found: dict[str, Path] = {}
    for d in scenario_dirs():
        if d.is_dir():
            for p in sorted(d.glob("*.toml")):
                found.setdefault(p.stem, p)
    return dict(sorted(found.items()))
