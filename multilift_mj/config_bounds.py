"""Bounds on the scenario's numbers that reach the numerics, and on its name (issue 32).

`config.validate` checks signs, ratios and the relations between keys; this table adds
the lower and upper bound of every number it leaves open, each with its reason, so that
no value reaches MuJoCo, numba or the allocator where it overflows, underflows or makes
a run meaningless (``noise.hold_s = 1e308``: an int overflow; ``payload.mass_kg =
1e-300``: below MuJoCo's mjMINVAL; ``control.tension_max_N = 1e308``: the allocator's
QP scaled to nothing). `bound_problem` returns the first value outside its bounds.
"""

from __future__ import annotations

import math
from typing import Any

#: The longest scenario name, bytes of UTF-8: a file name holds 255 (NAME_MAX), and the
#: writers add a hidden temporary name around it (".NAME.PID.RANDOM.new", ~25 bytes) and a
#: "-2" for a fresh run folder.
MAX_NAME_BYTES = 200
#: Heaviest helicopter sling load of record, N (Mi-26: 20 t on its hook), times 5: no
#: cable tension, commanded or noise, beyond it describes a helicopter.
MAX_FORCE_N = 5 * 20_000.0 * 9.81
#: The longest run, s (~11.6 days): float64 time keeps 1e-10 s resolution, and the
#: recorder's memory bound (config.MAX_RECORD_BYTES) applies before it in practice.
MAX_DURATION_S = 1e6

#: key → (lowest, highest, reason). Inclusive bounds; NaN ("absent") is handled by config.
BOUNDS: dict[str, tuple[float, float, str]] = {
    "sim.duration_s": (0.0, MAX_DURATION_S, "float time resolution and the recorder's memory"),
    "payload.mass_kg": (
        1.0,
        1e6,
        "a slung load of at least 1 kg (MuJoCo's body masses must stay far above mjMINVAL = 1e-15), "
        "at most 1000 t",
    ),
    "cable.damping_ns_per_m": (
        0.0,
        1e9,
        "beyond 1e9 N s/m the explicit cable damping is unstable at any physics step",
    ),
    "noise.thrust_std_N": (
        0.0,
        MAX_FORCE_N,
        "five times the heaviest helicopter sling load of record (Mi-26, 20 t)",
    ),
    "control.tension_max_N": (
        0.0,
        MAX_FORCE_N,
        "five times the heaviest helicopter sling load of record (Mi-26, 20 t)",
    ),
    "control.tension_min_N": (
        0.0,
        MAX_FORCE_N,
        "five times the heaviest helicopter sling load of record (Mi-26, 20 t)",
    ),
    "control.min_separation_m": (0.0, 1e4, "cables are at most 10 km long (cable.length_m)"),
    "control.angle_weight": (0.0, 1e9, "a weight beyond 1e9 swamps the allocator's tension cost (round-off)"),
    "trajectory.climb_rate_mps": (0.0, 100.0, "no helicopter climbs faster than 100 m/s"),
    "trajectory.cruise_speed_mps": (0.0, 150.0, "above any helicopter's never-exceed speed (~90 m/s)"),
    "trajectory.accel_mps2": (0.0, 50.0, "5 g, beyond any helicopter with a slung load"),
    "trajectory.yaw_rate_dps": (0.0, 360.0, "a turn a second"),
    "trajectory.hold_s": (0.0, MAX_DURATION_S, "the longest run (float time resolution)"),
    "trajectory.settle_s": (0.0, MAX_DURATION_S, "the longest run (float time resolution)"),
    "stability.max_pos_err_m": (0.0, 1e6, "the largest distance of a scenario (config.MAX_DISTANCE_M)"),
    "stability.max_att_err_deg": (0.0, 180.0, "an attitude error is at most 180 degrees"),
    "stability.tension_loss_after_s": (0.0, MAX_DURATION_S, "the longest run (float time resolution)"),
}


def _get(sc: Any, key: str) -> Any:
    sec, name = key.split(".")
    return getattr(getattr(sc, sec), name)


def name_problem(name: str) -> str | None:
    """Why `name` cannot name an output folder (printable, at most MAX_NAME_BYTES), or None."""
    if not name.isprintable():
        return (
            "must be printable characters only "
            "(it names the output folder: no newline, tab or control character)"
        )
    if len(name.encode("utf-8")) > MAX_NAME_BYTES:
        return (
            f"is {len(name.encode('utf-8'))} bytes long, at most {MAX_NAME_BYTES} "
            "(it names the output folder; a file name holds 255)"
        )
    return None


def bound_problem(sc: Any) -> tuple[str, Any, str] | None:
    """The first value of scenario `sc` outside `BOUNDS` (or a name `name_problem`
    refuses, or a noise hold longer than the run) as (key, value, reason), or None."""
    why = name_problem(sc.scenario.name)
    if why is not None:
        return "scenario.name", sc.scenario.name, why
    for key, (lo, hi, reason) in BOUNDS.items():
        v = _get(sc, key)
        if isinstance(v, float) and math.isnan(v):
            continue  # absent (config checks where NaN may stand for it)
        if not lo <= v <= hi:
            return key, v, f"must be in [{lo:g}, {hi:g}] ({reason})"
    hold, run = sc.noise.hold_s, sc.sim.duration_s
    if not math.isnan(hold) and hold > max(run, sc.sim.control_dt_s):
        return (
            "noise.hold_s",
            hold,
            f"must be <= sim.duration_s = {run:g} s (one draw held over the whole run is the longest hold)",
        )
    inertia = sc.payload.inertia_kgm2
    if inertia and not all(1e-6 <= x <= 1e12 for x in inertia):
        return (
            "payload.inertia_kgm2",
            list(inertia),
            "each must be in [1e-06, 1e+12] kg m2 (MuJoCo's mjMINVAL; 1000 t at 1 km)",
        )
    return None


def settings_problem(raw: dict[str, Any]) -> str | None:
    """Why a scenario file's parsed TOML `raw` cannot be run, or None: a file that sets
    nothing (empty, or only a [scenario] table) would run every default under some name,
    which is never what was meant."""
    body = {k: v for k, v in raw.items() if k != "scenario"}
    if not any(v for v in body.values()):
        return (
            "sets nothing (no section beyond [scenario]); "
            "a scenario states what differs from the defaults, e.g. [sim] duration_s = 10"
        )
    return None
