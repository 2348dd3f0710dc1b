"""The `[sensors]` and `[estimation]` scenario sections (issue 29): keys, defaults, checks.

Layer 1 (beside `config`, which declares the sections from here): plain dataclasses and
one check, `estimation_problem` (all three sections, `[model_error]` included), returning
(key, value, why) as `config._check` takes it.

Defaults are the sensor grade of docs/estimation.md, each number with its source:

* IMU, tactical grade: Honeywell HG1700 (Honeywell brochure N61-1619-000-001, 1σ values as
  transcribed in NavToolkit's `hg1700_model`): gyro bias 1 °/h, angle random walk
  0.125 °/√h; accelerometer bias 1 mg, velocity random walk 0.065 ft/s/√h = 0.0198 m/s/√h.
  Output rate 600 Hz: an estimate (the IMU's increments are summed over a control step,
  so the rate changes no statistics here; it must be a multiple of the control rate).
  Bias random walk: an estimate — the in-run bias figure reached after one hour
  (σ_rw = bias / √3600 s).
* GNSS, RTK grade: Unicore UM980 (its manual's RTK accuracy: horizontal 0.8 cm + 1 ppm
  RMS; the ppm term neglected at a short base line). Vertical 1.5 cm, velocity 0.03 m/s,
  dual-antenna heading 0.2°, 10 Hz and a latency of 20 ms: estimates (typical of RTK
  receivers; not read from a datasheet).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

#: Values of estimation.mode. "team" is declared by the issue and refused until built.
MODES = ("truth", "payload_ins", "team")
#: Modes that run (the others are refused by `estimation_problem`).
BUILT_MODES = ("truth", "payload_ins", "team")
#: Longest meaningful GNSS latency, s.
MAX_LATENCY_S = 1.0


@dataclass(frozen=True)
class SensorsConfig:
    """The payload's GNSS receiver and IMU (defaults: module docstring)."""

    #: True: every sensor reads the exact state (no noise, no bias), while the filter
    #: keeps its noise model — the convergence check.
    noiseless: bool = False
    #: GNSS fixes per second (must divide the control rate). Estimate (typical RTK output).
    gps_rate_hz: float = 10.0
    #: GNSS horizontal position noise 1σ per axis (Unicore UM980 manual: RTK 0.8 cm + 1 ppm).
    gps_pos_std_m: float = 0.008
    #: GNSS vertical position noise 1σ (UM980 manual: RTK 1.5 cm + 1 ppm).
    gps_alt_std_m: float = 0.015
    #: GNSS velocity noise 1σ per axis. Estimate (typical of RTK receivers).
    gps_vel_std_mps: float = 0.03
    #: Dual-antenna heading noise 1σ. Estimate (typical of a ~1 m baseline).
    gps_heading_std_deg: float = 0.2
    #: Age of a fix when it reaches the filter (rounded to control steps). Estimate.
    gps_latency_s: float = 0.02
    #: A GNSS outage: no fixes in [start, start + duration) s (absent: none).
    gps_outage_start_s: float = math.nan
    #: The outage's length (0: none).
    gps_outage_s: float = 0.0
    #: IMU output rate (a whole multiple of the control rate; its increments are summed
    #: over each control step). Estimate.
    imu_rate_hz: float = 600.0
    #: Gyro angle random walk (Honeywell HG1700, tactical grade, as in NavToolkit's hg1700_model).
    gyro_arw_deg_rthr: float = 0.125
    #: Gyro bias 1σ; it walks to about this in an hour (HG1700).
    gyro_bias_deg_hr: float = 1.0
    #: Accelerometer velocity random walk, 0.065 ft/s/√h (HG1700).
    accel_vrw_mps_rthr: float = 0.0198
    #: Accelerometer bias 1σ, milli-g; it walks to about this in an hour (HG1700).
    accel_bias_mg: float = 1.0
    #: `team`: the hook load cell's 1σ as a fraction of its reading, every control step.
    #: Estimate (crane load links are sold as ±0.5–1 % of full scale; not read from a datasheet).
    load_cell_std_frac: float = 0.01
    #: The hook load cell's scale-factor error 1σ, a fraction of the reading, drawn once per
    #: cell from the run seed (`team` and the mass estimator). 0 by default: the 1 % noise
    #: figure above taken as the cell's whole error (an estimate; a calibrated link's
    #: calibration error is of the order of its ±0.5 % accuracy class).
    load_cell_bias_frac: float = 0.0
    #: `team`: the hook-angle sensor's 1σ per tangent axis of the cable direction, every
    #: control step. Estimate (a two-axis hook inclinometer; cable vibration not modelled).
    cable_dir_std_deg: float = 0.1


@dataclass(frozen=True)
class EstimationConfig:
    """What the controllers read: the truth (default) or an estimate."""

    #: "truth": the controllers read MuJoCo's exact payload state; "payload_ins": the
    #: estimate of an error-state EKF on the payload's GNSS and IMU; "team": of an EKF on
    #: the helicopters' hook fixes, load cells and cable directions (`estimation.team`).
    mode: str = "truth"
    #: The filter's initial 1σ errors (the initial estimate is drawn from them): estimates.
    init_pos_std_m: float = 0.05
    init_vel_std_mps: float = 0.05
    init_att_std_deg: float = 0.5
    #: `team`: the initial body-rate 1σ (an estimate).
    init_omega_std_dps: float = 0.5
    #: `team`: white acceleration PSD of the payload model (the unmodelled aerodynamic
    #: force), m²/s³. Estimate (tuned on the 2000 kg hover's NEES, docs/estimation.md).
    team_accel_psd: float = 3e-4
    #: `team`: white angular-acceleration PSD (the unmodelled aerodynamic moment), rad²/s³. Estimate.
    team_ang_accel_psd: float = 3e-6
    #: `team`: the disturbance acceleration's random-walk PSD, m²/s⁵, and its initial 1σ, m/s²
    #: (the aerodynamic force over the mass: a steady wind's drag and its slow changes). Estimates.
    team_dist_psd: float = 1e-4
    team_dist_init_std_mps2: float = 0.3


#: Values of model_error.mass_estimator.
MASS_ESTIMATORS = ("off", "rls")


@dataclass(frozen=True)
class ModelErrorConfig:
    """What the controllers believe of the payload where it differs from the plant."""

    #: The payload mass the top layer believes, as a multiple of the plant's (1 = exact).
    payload_mass_factor: float = 1.0
    #: "rls": the believed mass replaced every control step by a recursive least-squares
    #: estimate from the hook load cells and the payload's measured acceleration
    #: (`estimation.mass`); "off": the belief stays.
    mass_estimator: str = "off"
    #: The estimator's memory (forgetting factor λ = 1 − control_dt / memory), s: an estimate.
    mass_rls_memory_s: float = 10.0
    #: Where the controllers believe the payload's CG, relative to the plant's, body FRD, m:
    #: the allocation and the formations use the attachments g_i − c (`estimation.belief`).
    payload_cg_offset_m: tuple[float, ...] = (0.0, 0.0, 0.0)
    #: The principal inertia the top layer believes, as a multiple of the plant's (all axes) ...
    payload_inertia_factor: float = 1.0
    #: ... times these per axis (x, y, z FRD).
    payload_inertia_axis_factors: tuple[float, ...] = (1.0, 1.0, 1.0)
    #: The unstretched cable length the controllers believe, as a multiple of the plant's.
    cable_length_factor: float = 1.0
    #: The cable stiffness the controllers believe, as a multiple of the plant's.
    cable_stiffness_factor: float = 1.0


#: The sections this module declares; absent from a scenario's dict forms while at their defaults.
SECTIONS = {"sensors": SensorsConfig, "estimation": EstimationConfig, "model_error": ModelErrorConfig}


def python_loop_only(sc: Any) -> bool:
    """Whether the scenario needs the Python loop: the `team` filter, the RLS mass estimate,
    or a believed cable length (the compiled step's anchored formation reads the plant's
    length, `run.compiled.loop_parts`). `payload_ins` and the other fixed beliefs (mass, CG,
    inertia, stiffness) are numbers in the controllers' own states and run compiled."""
    me = sc.model_error
    return sc.estimation.mode == "team" or me.mass_estimator != "off"


def estimation_or_model_error(sc: Any) -> bool:
    """Whether the scenario has an estimator or a `[model_error]` (its outputs are written)."""
    return sc.estimation.mode != "truth" or sc.model_error != ModelErrorConfig()


def drop_default_sections(d: dict[str, Any]) -> dict[str, Any]:
    """Remove the sections of `SECTIONS` that hold their defaults (so scenarios that do
    not use them keep their dict forms, hashes and summaries unchanged)."""
    for name, cls in SECTIONS.items():
        body = d.get(name)
        if isinstance(body, dict) and _same(body, cls()):
            d.pop(name)
    return d


def _same(body: dict[str, Any], default: Any) -> bool:
    for key, v in body.items():
        dv = getattr(default, key)
        both_nan = isinstance(v, float) and isinstance(dv, float) and math.isnan(v) and math.isnan(dv)
        if not both_nan and (v != dv or type(v) is not type(dv)):
            return False
    return True


_NONNEGATIVE = (
    "gps_pos_std_m",
    "gps_alt_std_m",
    "gps_vel_std_mps",
    "gps_heading_std_deg",
    "gps_latency_s",
    "gps_outage_s",
    "gyro_arw_deg_rthr",
    "gyro_bias_deg_hr",
    "accel_vrw_mps_rthr",
    "accel_bias_mg",
    "load_cell_std_frac",
    "load_cell_bias_frac",
    "cable_dir_std_deg",
)

#: Bounds of the `[model_error]` factors: a belief off by more than 5× is no model.
FACTOR_RANGE = (0.2, 5.0)
#: Bounds of the believed cable length: a cable believed 20 % longer or shorter than it is
#: is not a measurement error (a 50 m cable is measured to centimetres).
LENGTH_FACTOR_RANGE = (0.8, 1.25)


def model_error_problem(me: ModelErrorConfig, half_size_m: Any = None) -> tuple[str, Any, str] | None:
    """(key, value, why) of the first bad `[model_error]` setting, or None."""
    f = me.payload_mass_factor
    if not (math.isfinite(f) and 0.2 <= f <= 5.0):
        return "model_error.payload_mass_factor", f, "must be in [0.2, 5] (a multiple of the plant's mass)"
    if me.mass_estimator not in MASS_ESTIMATORS:
        return "model_error.mass_estimator", me.mass_estimator, f"must be one of {', '.join(MASS_ESTIMATORS)}"
    if not (math.isfinite(me.mass_rls_memory_s) and me.mass_rls_memory_s > 0):
        return "model_error.mass_rls_memory_s", me.mass_rls_memory_s, "must be > 0 s"
    return belief_problem(me, half_size_m)


def belief_problem(me: ModelErrorConfig, half_size_m: Any = None) -> tuple[str, Any, str] | None:
    """(key, value, why) of a bad believed CG, inertia or cable; half_size_m (3,): the
    payload box's half sizes (the believed CG must lie inside it), None: unchecked."""
    c = me.payload_cg_offset_m
    if len(c) != 3 or not all(math.isfinite(x) for x in c):
        return "model_error.payload_cg_offset_m", list(c), "must be 3 finite numbers (x, y, z FRD, m)"
    if half_size_m is not None and any(abs(x) > h for x, h in zip(c, half_size_m)):
        return "model_error.payload_cg_offset_m", list(c), f"must lie inside the payload (|x, y, z| <= {', '.join(f'{h:g}' for h in half_size_m)} m)"
    lo, hi = FACTOR_RANGE
    axes = me.payload_inertia_axis_factors
    if len(axes) != 3 or not all(math.isfinite(x) and lo <= x <= hi for x in axes):
        return "model_error.payload_inertia_axis_factors", list(axes), f"must be 3 numbers in [{lo:g}, {hi:g}] (x, y, z)"
    for key in ("payload_inertia_factor", "cable_stiffness_factor"):
        v = getattr(me, key)
        if not (math.isfinite(v) and lo <= v <= hi):
            return f"model_error.{key}", v, f"must be in [{lo:g}, {hi:g}] (a multiple of the plant's)"
    J = [me.payload_inertia_factor * x for x in axes]
    if not all(lo <= x <= hi for x in J):
        return "model_error.payload_inertia_factor", me.payload_inertia_factor, f"times payload_inertia_axis_factors must stay in [{lo:g}, {hi:g}]"
    lo, hi = LENGTH_FACTOR_RANGE
    if not (math.isfinite(me.cable_length_factor) and lo <= me.cable_length_factor <= hi):
        return "model_error.cable_length_factor", me.cable_length_factor, f"must be in [{lo:g}, {hi:g}] (a multiple of the plant's)"
    return None


def estimation_problem(sc: Any, control_dt_s: float) -> tuple[str, Any, str] | None:
    """(key, value, why) of the first bad setting of the scenario's `[sensors]`,
    `[estimation]` and `[model_error]`, or None."""
    bad = model_error_problem(sc.model_error, 0.5 * sc.payload.size_m())
    if bad is not None:
        return bad
    sensors, est = sc.sensors, sc.estimation
    if est.mode not in MODES:
        return "estimation.mode", est.mode, f"must be one of {', '.join(MODES)}"
    if est.mode not in BUILT_MODES:
        return "estimation.mode", est.mode, f"not built yet (issue 29); built: {', '.join(BUILT_MODES)}"
    for key in ("init_pos_std_m", "init_vel_std_mps", "init_att_std_deg", "init_omega_std_dps", "team_accel_psd", "team_ang_accel_psd",
                "team_dist_psd", "team_dist_init_std_mps2"):
        if getattr(est, key) < 0:
            return f"estimation.{key}", getattr(est, key), "must be >= 0"
    for key in _NONNEGATIVE:
        if getattr(sensors, key) < 0:
            return f"sensors.{key}", getattr(sensors, key), "must be >= 0 (a standard deviation, a time)"
    if est.mode == "truth":
        return None
    control_hz = 1.0 / control_dt_s
    g = sensors.gps_rate_hz
    if not g > 0 or g > control_hz * (1 + 1e-9):
        return "sensors.gps_rate_hz", g, f"must be in (0, {control_hz:g}] Hz (the control rate: the filter takes at most one fix a step)"
    ratio = control_hz / g
    if abs(ratio - round(ratio)) > 1e-6:
        return "sensors.gps_rate_hz", g, f"must divide the control rate {control_hz:g} Hz (a fix every whole number of control steps)"
    ratio = sensors.imu_rate_hz / control_hz
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
        return (
            "sensors.imu_rate_hz",
            sensors.imu_rate_hz,
            f"must be a whole multiple of the control rate {control_hz:g} Hz (the filter predicts every control step)",
        )
    if sensors.gps_latency_s > MAX_LATENCY_S:
        return "sensors.gps_latency_s", sensors.gps_latency_s, f"must be <= {MAX_LATENCY_S:g} s"
    if not math.isnan(sensors.gps_outage_start_s) and sensors.gps_outage_start_s < 0:
        return "sensors.gps_outage_start_s", sensors.gps_outage_start_s, "must be >= 0 (or absent)"
    for key in ("gps_pos_std_m", "gps_alt_std_m", "gps_vel_std_mps", "gps_heading_std_deg"):
        if getattr(sensors, key) <= 0:
            return f"sensors.{key}", getattr(sensors, key), "must be > 0 with an estimator on (the filter's measurement noise)"
    return None
