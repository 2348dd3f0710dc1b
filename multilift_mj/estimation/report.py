"""The estimation outputs of a run (issue 29): timeseries.npz keys and summary.json figures.

Time series (rows = the recorder's samples; new keys only, SPEC §5's fixed keys untouched):

    est_payload_pos, est_payload_vel, est_payload_euler, est_payload_omega  (K, 3)
        the estimate the controllers read (NED m, m/s; rad; FRD rad/s)
    est_error (K, 15)  truth − estimate: δp (m), δv (m/s), δθ (rad, local: R = R̂ Exp δθ),
                       δb_g (rad/s), δb_a (m/s²)
    est_sigma (K, 15)  the filter's 1σ of the same (√diag P)
    est_nees  (K,)     normalised estimation error squared, δxᵀ P⁻¹ δx (χ² with 15 dof
                       when the filter is consistent)
    est_gps_fix (K,)   a GNSS fix corrected the estimate at that sample
    est_payload_mass (K,)  the online mass estimate the top layer flies on, kg
                       (`model_error.mass_estimator = "rls"`)

Summary (`estimation`): RMS and peak position, velocity and attitude errors, the mean
NEES and the fraction of samples inside the two-sided 95 % χ²(15) interval of one run;
with a `[model_error]`, its `model_error` figures (`mass.mass_summary`, and the plant's and
believed numbers of each other belief, `belief.belief_summary`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.stats import chi2

from multilift_mj.estimation.belief import belief_summary
from multilift_mj.estimation.mass import mass_summary
from multilift_mj.estimation.settings import ModelErrorConfig, estimation_or_model_error


def recorded_steps(last_step: int, every: int) -> np.ndarray:
    """The control steps the recorder keeps: every `every`-th and the last (`Recorder.record`)."""
    steps = np.arange(0, last_step + 1, every)
    return steps if last_step % every == 0 else np.append(steps, last_step)


def nees_bounds(dof: int, runs: int = 1, level: float = 0.95) -> tuple[float, float]:
    """Two-sided `level` interval of the NEES averaged over `runs` runs (Bar-Shalom,
    Li, Kirubarajan, "Estimation with Applications to Tracking and Navigation", 2001, §5.4.2)."""
    a = 0.5 * (1.0 - level)
    return float(chi2.ppf(a, dof * runs) / runs), float(chi2.ppf(1.0 - a, dof * runs) / runs)


def estimation_outputs(sim: Any, every: int) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
    """(timeseries keys, summary dict) of a run's estimators (`sim.estimator`, the payload's
    state; `sim.mass_estimator`, its mass); None where neither runs and the model is exact."""
    est, mass = getattr(sim, "estimator", None), getattr(sim, "mass_estimator", None)
    sc = sim.sc
    if est is None and mass is None and not estimation_or_model_error(sc):
        return None
    ts: dict[str, np.ndarray] = {}
    summary: dict[str, Any] = {"mode": sc.estimation.mode}
    if est is not None:
        ts, summary = state_outputs(est, every, sc.estimation.mode)
    if sc.model_error != ModelErrorConfig():
        last = mass.last_step if mass is not None else -1
        rows = recorded_steps(last, every) if last >= 0 else np.zeros(0, dtype=np.int64)
        if mass is not None:
            ts["est_payload_mass"] = mass.mass[rows]
        summary["model_error"] = {**mass_summary(sc, mass, rows, rows * sim.dt_c), **belief_summary(sc)}
    return ts, summary


def state_outputs(estimator: Any, every: int, mode: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(timeseries keys, summary dict) of the payload's state estimator."""
    es = estimator.kernel_state()
    rows = recorded_steps(estimator.last_step, every) if estimator.last_step >= 0 else np.zeros(0, dtype=np.int64)
    ts = {
        "est_payload_pos": es.est_pos[rows],
        "est_payload_vel": es.est_vel[rows],
        "est_payload_euler": es.est_euler[rows],
        "est_payload_omega": es.est_omega[rows],
        "est_error": es.err[rows],
        "est_sigma": es.sigma[rows],
        "est_nees": es.nees[rows],
        "est_gps_fix": es.fix[rows],
    }
    return ts, estimation_summary(ts, mode)


def estimation_summary(ts: dict[str, np.ndarray], mode: str) -> dict[str, Any]:
    err, nees = ts["est_error"], ts["est_nees"]
    fin = lambda x: float(x) if np.isfinite(x) else None  # noqa: E731
    out: dict[str, Any] = {"mode": mode, "samples": int(nees.size)}
    if nees.size == 0:
        return out
    for name, cols, scale, unit in (("pos", slice(0, 3), 1.0, "m"), ("vel", slice(3, 6), 1.0, "mps"), ("att", slice(6, 9), 180.0 / math.pi, "deg")):
        norm = np.linalg.norm(err[:, cols], axis=1) * scale
        out[f"rms_{name}_err_{unit}"] = fin(np.sqrt(np.nanmean(norm**2)))
        out[f"max_{name}_err_{unit}"] = fin(np.nanmax(norm))
    dof = err.shape[1]  # 15 (payload_ins), 12 (team)
    lo, hi = nees_bounds(dof)
    out.update(
        nees_dof=dof,
        nees_mean=fin(np.nanmean(nees)),
        nees_95_bounds=[lo, hi],
        nees_fraction_in_95=fin(np.mean((nees >= lo) & (nees <= hi))),
        gps_fixes=int(np.sum(ts["est_gps_fix"])),
    )
    return out
