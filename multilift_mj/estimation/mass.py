"""An online estimate of the payload's mass (issue 29, `[model_error]`).

The payload's translational dynamics, m a = m g + F_cables + F_aero (NED, g = (0, 0, +g)),
give a regression linear in the mass::

    y_k = φ_k m + e_k,   y_k = ½ (F_k + F_{k−1}),   φ_k = (v_k − v_{k−1}) / dt − g

with F the summed cable forces on the payload as the hook load cells and hook-angle
sensors read them: with `estimation.mode = "team"` the readings the team filter reads
(`team.team_sense`: its noise and the cells' scale errors), with `"payload_ins"` the same
sensor model with its own draws (`sensors.LoadCells`: `sensors.load_cell_std_frac`,
`load_cell_bias_frac`, `cable_dir_std_deg`), in `truth` mode (the study's perfect sensing)
and with `sensors.noiseless` the exact cable forces; φ the specific force over the
step: with `estimation.mode = "payload_ins"` the payload IMU's (its increment rotated by
the estimated attitude, the estimated bias removed), else the true velocity's difference
(an ideal accelerometer at the CG); the trapezoid on F centres both on the same half step, and e the unmodelled aerodynamic force and the
discretisation error. Recursive least squares with exponential forgetting λ (Ljung and
Söderström, "Theory and Practice of Recursive Identification", 1983, §2.6), one scalar
parameter and a three-row measurement::

    P⁻ = P / λ,   K = P⁻ φᵀ / (σ² + P⁻ φᵀφ),   m ← m + K (y − φ m),   P ← (1 − K φ) P⁻

started at the controller's belief with a prior 1σ of half of it; σ = 1 % of the
believed weight (an estimate; it sets only how fast the prior is forgotten). The
top layer (`control.payload.PayloadController.m`) flies on the estimate from the step
after each update.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from multilift_mj.constants import GRAVITY
from multilift_mj.estimation.belief import believed_mass
from multilift_mj.estimation.sensors import LoadCells


class MassEstimator:
    """RLS on the payload's mass (module docstring); `mass` (steps + 1,) the estimate at every control step."""

    def __init__(self, believed_kg: float, memory_s: float, dt: float, n_steps: int, cells: Any = None) -> None:
        """cells: what reads the cable forces — None (exact), a `sensors.LoadCells`, or a
        `team.TeamEstimator` (the readings its filter took at the same step)."""
        self.cells = cells
        self.dt = float(dt)
        self.lam = 1.0 - self.dt / float(memory_s)
        self.m = float(believed_kg)
        self.P = (0.5 * self.m) ** 2
        self.var = (0.01 * self.m * GRAVITY) ** 2
        self.prev_vel: np.ndarray | None = None
        self.prev_force = np.zeros(3)
        self.mass = np.full(n_steps + 1, np.nan)
        self.last_step = -1

    def update(self, k: int, vel: np.ndarray, cable_force_ned: np.ndarray, spec_force: np.ndarray | None = None) -> float:
        """The estimate after control step k's measurements (payload velocity (3,), cable forces (N, 3);
        spec_force (3,): the IMU's specific force over the step, NED, in place of the velocity's difference).
        The cable forces are the true ones; what the estimator uses is their reading (`self.cells`)."""
        force = self.read_forces(k, cable_force_ned).sum(axis=0)
        if self.prev_vel is not None:
            if spec_force is None:
                phi = (vel - self.prev_vel) / self.dt
                phi[2] -= GRAVITY
            else:
                phi = np.array(spec_force, dtype=float)
            y = 0.5 * (force + self.prev_force)
            P = self.P / self.lam
            gain = P / (self.var + P * float(phi @ phi))
            self.m += gain * float(phi @ (y - phi * self.m))
            self.P = (1.0 - gain * float(phi @ phi)) * P
        self.prev_vel, self.prev_force = np.array(vel, dtype=float), force
        self.mass[k] = self.m
        self.last_step = k
        return self.m


    def read_forces(self, k: int, cable_force_ned: np.ndarray) -> np.ndarray:
        """(N, 3) NED: the cable forces of step k as the load cells read them."""
        if self.cells is None:
            return np.asarray(cable_force_ned)
        if isinstance(self.cells, LoadCells):
            return self.cells.forces(k, cable_force_ned)
        ts = self.cells.team  # the team filter's readings of this step (`team_sense` ran first)
        return ts.T[:, None] * ts.u


def make_mass_estimator(sc, dt: float, seed: int = 0, estimator: Any = None) -> MassEstimator | None:
    """The scenario's mass estimator (`model_error.mass_estimator = "rls"`), else None; it
    reads the load cells (module docstring) of the run seed's draws, or `estimator`'s
    (the `team` filter's)."""
    me = sc.model_error
    if me.mass_estimator == "off":
        return None
    n_steps = int(round(sc.sim.duration_s / dt))
    cells = None
    if sc.estimation.mode == "team":
        cells = estimator
    elif sc.estimation.mode != "truth" and not sc.sensors.noiseless:
        cells = LoadCells(sc.sensors, seed, sc.helicopters.count, n_steps + 1)
    return MassEstimator(believed_mass(sc), me.mass_rls_memory_s, dt, n_steps, cells)


def mass_summary(sc, est: MassEstimator | None, rows: np.ndarray, t: np.ndarray) -> dict:
    """The `model_error` figures of a run: the plant's and believed mass, the estimate at the end
    and its largest error after 30 s (percent of the plant's)."""
    plant = sc.payload.mass_kg
    out = {"plant_mass_kg": plant, "believed_mass_kg": believed_mass(sc), "mass_estimator": sc.model_error.mass_estimator}
    if est is None or rows.size == 0:
        return out
    m = est.mass[rows]
    err = 100.0 * np.abs(m - plant) / plant
    late = err[t >= 30.0]
    fin = lambda x: float(x) if math.isfinite(x) else None  # noqa: E731
    out.update(mass_estimate_final_kg=fin(m[-1]), mass_error_final_pct=fin(err[-1]),
               mass_error_max_after_30s_pct=fin(late.max()) if late.size else None)  # fmt: skip
    return out
