"""One loader for a run folder (issue 32): every command and `load_run` read a run
folder through `load_run_folder`, which checks it as a whole before any work — the
file readable, every array of the SPEC §5 contract present, each array along the time
axis with as many rows as ``t`` and the per-helicopter / per-cable widths the same in
all of them, summary.json a mapping — and raises RunFolderError naming the file and
what is wrong (the CLI: one line, exit 2).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

#: Arrays every run folder holds (SPEC §5; `run.recorder.TIMESERIES_KEYS`).
REQUIRED = (
    "t",
    "payload_pos",
    "payload_pos_des",
    "payload_vel",
    "payload_euler",
    "payload_euler_des",
    "heli_pos",
    "heli_pos_des",
    "tension",
    "cable_force_cmd",
    "wrench_cmd",
    "wind",
    "qpos",
)
#: Shape of one sample of each known array: numbers, "N" (helicopters = cables) or
#: None (any width, e.g. qpos's nq, which model.xml fixes).
SAMPLE_SHAPES: dict[str, tuple[Any, ...]] = {
    "payload_pos": (3,),
    "payload_pos_des": (3,),
    "payload_vel": (3,),
    "payload_euler": (3,),
    "payload_euler_des": (3,),
    "heli_pos": ("N", 3),
    "heli_pos_des": ("N", 3),
    "tension": ("N",),
    "cable_force_cmd": ("N", 3),
    "wrench_cmd": (6,),
    "wind": (3,),
    "qpos": (None,),
    "payload_omega": (3,),
    "heli_vel": ("N", 3),
    "alloc_feasible": (),
    "aero_force_body": (3,),
    "cable_active": ("N",),
}


class RunFolderError(ValueError):
    """A run folder that cannot be used; str(err) is the one line shown to the user."""


def _one_line(e: Exception) -> str:
    return f"{type(e).__name__}: {' '.join(str(e).split())[:120]}"


def _load_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception as e:  # truncated, not a zip, pickled objects: a damaged file is bad input
        raise RunFolderError(f"{path}: unreadable ({_one_line(e)})") from None


def check_timeseries(ts: dict[str, np.ndarray], where: str | Path, need: tuple[str, ...] = ()) -> None:
    """RunFolderError unless `ts` holds every array of `REQUIRED` and `need`, with
    consistent shapes (module docstring)."""
    missing = [k for k in (*REQUIRED, *need) if k not in ts]
    if missing:
        raise RunFolderError(
            f"{where}: no {', '.join(missing)} (every run folder written by `multilift run` has them)"
        )
    t = ts["t"]
    if t.ndim != 1 or t.size == 0 or not np.issubdtype(t.dtype, np.floating):
        raise RunFolderError(
            f"{where}: t has shape {t.shape} and dtype {t.dtype}; "
            "expected a non-empty one-dimensional float array"
        )
    n_heli = ts["heli_pos"].shape[1] if ts["heli_pos"].ndim == 3 else None
    for name, arr in ts.items():
        shape = SAMPLE_SHAPES.get(name)
        if shape is None:
            continue
        want = tuple(n_heli if d == "N" else d for d in shape)
        ok = (
            arr.ndim == 1 + len(want)
            and arr.shape[0] == t.size
            and all(w is None or w == s for w, s in zip(want, arr.shape[1:]))
        )
        if not ok or (shape and "N" in shape and (n_heli is None or n_heli < 1)):
            expect = ", ".join(
                str(x) for x in (t.size, *("N" if d == "N" else "k" if d is None else d for d in shape))
            )
            raise RunFolderError(
                f"{where}: {name} has shape {arr.shape}; expected ({expect}) with t's {t.size} samples"
                f"{f' and N = {n_heli} helicopters' if n_heli else ''}"
            )
        if arr.dtype.kind not in "fbiu":
            raise RunFolderError(f"{where}: {name} has dtype {arr.dtype}; expected numbers")


def load_summary_file(path: Path) -> dict[str, Any]:
    """summary.json as a dict ({} when absent); RunFolderError when it is not a JSON object."""
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        return {}
    except (OSError, UnicodeDecodeError) as e:
        raise RunFolderError(f"{path}: unreadable ({_one_line(e)})") from None
    try:
        obj = json.loads(text)
    except ValueError as e:
        raise RunFolderError(f"{path}: not valid JSON ({_one_line(e)})") from None
    if not isinstance(obj, dict):
        raise RunFolderError(f"{path}: a {type(obj).__name__}, expected a JSON object (the run's summary)")
    check_summary(obj, path)
    return obj


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_count(v: Any, n: int | None) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1 and (n is None or v <= n)


#: The entries of summary.json the commands read (plots, render, view, export), with what
#: each must be when present: a hand-edited or damaged one is refused naming the entry.
_CONTROL_NUMBERS = ("tension_max_N", "tension_min_N", "min_separation_m")


def check_summary(obj: dict[str, Any], path: str | Path, n: int | None = None) -> None:
    """RunFolderError unless the entries of summary `obj` that the commands read have
    their types (None allowed where a run writes null); `n`: the helicopters of the run,
    which every helicopter / cable number in `faults` must lie within (from 1)."""

    def bad(key: str, want: str) -> RunFolderError:
        return RunFolderError(f"{path}: {key} = {_short(key, obj)}; expected {want}")

    def _short(key: str, root: Any) -> str:
        v: Any = root
        for part in key.replace("]", "").replace("[", ".").split("."):
            v = v[int(part)] if isinstance(v, list) else v[part]
        return " ".join(json.dumps(v).split())[:60]

    cfg = obj.get("config")
    if cfg is not None and not isinstance(cfg, dict):
        raise bad("config", "an object (the resolved scenario)")
    if cfg and "control" in cfg and not isinstance(cfg["control"], dict):
        raise bad("config.control", "an object")
    ctrl = (cfg or {}).get("control") or {}
    for k in _CONTROL_NUMBERS:  # a run writes each as a number (tension_min_N may be null)
        if k in ctrl and not (_is_number(ctrl[k]) or (ctrl[k] is None and k == "tension_min_N")):
            raise bad(f"config.control.{k}", "a number")
    if "stability_code" in obj and not _is_number(obj["stability_code"]):  # every run writes one
        raise bad("stability_code", "a number")
    fallback = obj.get("allocation_fallback_steps")
    if fallback is not None and not _is_number(fallback):
        raise bad("allocation_fallback_steps", "a number or null")
    heli = obj.get("n_helicopters")
    if heli is not None and not (_is_count(heli, None) and (n is None or heli == n)):
        raise bad("n_helicopters", f"{n}, the helicopters of timeseries.npz" if n else "an integer >= 1")
    if obj.get("seed") is not None and not (
        isinstance(obj["seed"], int) and not isinstance(obj["seed"], bool)
    ):
        raise bad("seed", "an integer")
    faults = obj.get("faults")
    if faults is None:
        return
    if not isinstance(faults, list):
        raise bad("faults", "a list (one object per fault)")
    for i, f in enumerate(faults):
        if not isinstance(f, dict):
            raise bad(f"faults[{i}]", "an object")
        if f.get("t_applied_s") is not None and not _is_number(f["t_applied_s"]):
            raise bad(f"faults[{i}].t_applied_s", "a number of seconds or null")
        for k in ("label", "kind"):
            if f.get(k) is not None and not isinstance(f[k], str):
                raise bad(f"faults[{i}].{k}", "a string")
        if f.get("kind") == "helicopter_loss" and "helicopter" not in f:
            raise RunFolderError(f"{path}: faults[{i}] is a helicopter_loss without its helicopter")
        for k in ("helicopter", "cable"):
            if k in f and not _is_count(f[k], n):
                raise bad(f"faults[{i}].{k}", f"a {k} number from 1{f' to {n}' if n else ''}")


def load_run_folder(
    path: str | Path, need: tuple[str, ...] = ()
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(the arrays of timeseries.npz, summary.json) of run folder `path` (or of its
    timeseries.npz), checked (module docstring); `need`: arrays beyond the contract's."""
    folder = Path(path)
    if folder.name == "timeseries.npz" and folder.is_file():
        folder = folder.parent
    npz = folder / "timeseries.npz"
    if not npz.is_file():
        raise RunFolderError(f"{folder}: not a run folder (no timeseries.npz; make one with `multilift run`)")
    ts = _load_npz(npz)
    check_timeseries(ts, npz, need)
    summary = load_summary_file(folder / "summary.json")
    check_summary(summary, folder / "summary.json", ts["heli_pos"].shape[1])
    if "qpos" in need and not (folder / "model.xml").is_file():
        raise RunFolderError(f"{folder}: no model.xml (replaying qpos needs the model it was recorded with)")
    return ts, summary
