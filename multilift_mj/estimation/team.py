"""`team`: the payload's state from the helicopters' sensors alone (issue 29).

No sensor on the payload. Each helicopter i measures (`team_sense`):

* its hook position h_i (the helicopter's GPS/INS: the GNSS grade of `[sensors]`, the
  lever arm antenna → hook taken exact; the helicopters here are point bodies whose hook
  is at the body origin), a fix every `every` control steps, no latency;
* the cable tension T_i (a load cell at the hook, 1σ a fraction of the reading), every step;
* the cable direction u_i payload → hook (a two-axis hook-angle sensor, 1σ per tangent
  axis), every step.

The filter is an error-state EKF on p, v (NED), attitude q (FRD→NED), body rates ω and a
disturbance acceleration d (the unmodelled aerodynamic force over the mass, a random walk);
the error state (15) δx = [δp, δv, δθ, δω, δd] with R = R̂ Exp(δθ).

Predict (control step k−1 → k, the rigid-body model driven by the measured cable forces
F_i = T_i u_i and gravity; J the payload's inertia about its CG, r_i the attachments FRD)::

    a = ½ (ΣF_{k−1} + ΣF_k) / m + g + d
    p ← p + v dt + ½ a dt²,   v ← v + a dt
    q ← q ⊗ q{ω dt},   ω ← ω + dt J⁻¹ (Σ r_i × R̂ᵀ F_{i,k−1} − ω × J ω)
    P ← F P Fᵀ + Q

Q holds the load cells' and angle sensors' noise as it enters the forces and torques, and
a white acceleration and angular acceleration (`estimation.team_accel_psd`,
`team_ang_accel_psd`) and the disturbance's walk (`team_dist_psd`), all estimates.

Correct (a hook fix, each taut cable): the attachment point from the cable geometry

    z_i = h_i − (L0 + T_i / k) u_i   (the cable straight, stretched by its tension)
    h(x) = p + R r_i,   H_i = [I, 0, −R̂ [r_i]×, 0]
    R_i = diag(σ_gps²) + L_i² σ_u² (I − u_i u_iᵀ) + (σ_T / k)² u_i u_iᵀ

Joseph form and the attitude's reset Jacobian, as `ins.ins_correct`. A slack cable
(T = 0) gives no direction and no measurement.

Every function is an @njit kernel on a `TeamState` (a NamedTuple of arrays).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj import frames
from multilift_mj.constants import GRAVITY
from multilift_mj.estimation.ins import _compose, _right_jacobian, _skew, quat_dcm
from multilift_mj.estimation.sensors import so3_exp, so3_log
from multilift_mj.jit import njit

#: SeedSequence spawn key of the sensors' noise (as `estimator.SPAWN_KEY`: the run seed's third child).
SPAWN_KEY = (2,)
#: Dimension of the team filter's error state: δp, δv, δθ, δω, δd.
N_TEAM = 15
#: Of which have a truth to compare with (the disturbance d has none): δp, δv, δθ, δω.
N_TRUTH = 12
#: Standard normals per helicopter and control step: tension 1, direction 3, hook fix 3, its velocity 3.
NOISE_PER_HELI = 10


class TeamState(NamedTuple):
    dt: float
    mass: float
    J: np.ndarray  # (3,) principal inertia about the CG, FRD, kg m²
    attach: np.ndarray  # (N, 3) attachments FRD from the CG, m
    L0: float  # unstretched cable length, m
    k: float  # cable stiffness, N/m
    c: float  # cable damping, N s/m (gated: only while stretched and extending)
    noiseless: bool
    every: int  # control steps per hook fix
    pos_std: np.ndarray  # (3,) hook fix 1σ N, E, D
    vel_std: float  # hook velocity 1σ per axis
    tension_frac: float  # load cell 1σ / reading
    dir_std: float  # hook-angle sensor 1σ per tangent axis, rad
    q_acc: float  # white acceleration PSD, m²/s³
    q_ang: float  # white angular acceleration PSD, rad²/s³
    q_dist: float  # the disturbance acceleration's random walk PSD, m²/s⁵
    noise: np.ndarray  # (steps, N * 7) standard normals
    p: np.ndarray  # (3,)
    v: np.ndarray  # (3,)
    q: np.ndarray  # (4,)
    omega: np.ndarray  # (3,)
    d: np.ndarray  # (3,) the disturbance acceleration (NED, m/s²): the unmodelled aerodynamic force / m
    P: np.ndarray  # (15, 15)
    T: np.ndarray  # (N,) the step's measured tensions
    u: np.ndarray  # (N, 3) measured directions
    h: np.ndarray  # (N, 3) measured hook positions (valid at a fix)
    hv: np.ndarray  # (N, 3) measured hook velocities (valid at a fix)
    T_prev: np.ndarray  # (N,) the previous step's
    u_prev: np.ndarray  # (N, 3)
    cell_bias: np.ndarray  # (N,) each load cell's scale error (`sensors.load_cell_biases`)


@njit
def team_sense(ts, k, hook_pos, hook_vel, tension, force_ned):
    """Step k's load cells, hook-angle sensors and (if due) hook fixes from the truth into
    ts.T, ts.u, ts.h. Returns whether a hook fix is due."""
    n = ts.T.shape[0]
    fix = k % ts.every == 0
    for i in range(n):
        T = tension[i]
        row = ts.noise[k, i * NOISE_PER_HELI : (i + 1) * NOISE_PER_HELI]
        if T > 0.0:
            u = force_ned[i] / T
            if not ts.noiseless:
                nd = row[1:4]
                d = nd - (nd @ u) * u
                u = u + ts.dir_std * d
                u = u / math.sqrt(u @ u)
                T = T * (1.0 + ts.cell_bias[i]) * (1.0 + ts.tension_frac * row[0])
            ts.u[i] = u
        else:
            ts.u[i] = 0.0
        ts.T[i] = max(T, 0.0)
        for j in range(3):
            ts.h[i, j] = hook_pos[i, j] + (0.0 if ts.noiseless else ts.pos_std[j] * row[4 + j])
            ts.hv[i, j] = hook_vel[i, j] + (0.0 if ts.noiseless else ts.vel_std * row[7 + j])
    return fix


@njit
def _force_cov(T, u, frac, dir_std):
    """Covariance (3, 3) of a measured cable force T u (load cell along u, angle across)."""
    C = np.empty((3, 3))
    a, b = (frac * T) ** 2, (T * dir_std) ** 2
    for r in range(3):
        for c in range(3):
            uu = u[r] * u[c]
            C[r, c] = a * uu + b * ((1.0 if r == c else 0.0) - uu)
    return C


@njit
def team_transition(ts, R):
    """F (15, 15) and Q (15, 15) of the step's prediction from attitude R (the estimate at k−1)."""
    dt, n = ts.dt, ts.T.shape[0]
    Jv = ts.J * ts.omega
    wdt = ts.omega * dt
    F = np.eye(N_TEAM)
    Q = np.zeros((N_TEAM, N_TEAM))
    A = np.zeros((3, 3))  # ∂τ/∂δθ
    for i in range(n):
        fb = R.T @ (ts.T_prev[i] * ts.u_prev[i])
        A += _skew(ts.attach[i]) @ _skew(fb)
    B = _skew(ts.omega) * ts.J - _skew(Jv)  # ∂(ω × J ω)/∂ω, J diagonal (columns scaled)
    for r in range(3):
        F[r, 3 + r] = dt
        F[r, 12 + r] = 0.5 * dt * dt
        F[3 + r, 12 + r] = dt
        for c in range(3):
            F[9 + r, 6 + c] = dt * A[r, c] / ts.J[r]
            F[9 + r, 9 + c] -= dt * B[r, c] / ts.J[r]
    F[6:9, 6:9] = so3_exp(wdt).T
    F[6:9, 9:12] = dt * _right_jacobian(wdt)
    Cv = np.zeros((3, 3))
    Cw = np.zeros((3, 3))
    for i in range(n):
        Cv += 0.25 * (_force_cov(ts.T_prev[i], ts.u_prev[i], ts.tension_frac, ts.dir_std)
                      + _force_cov(ts.T[i], ts.u[i], ts.tension_frac, ts.dir_std))  # fmt: skip
        G = _skew(ts.attach[i]) @ R.T
        Cw += G @ _force_cov(ts.T_prev[i], ts.u_prev[i], ts.tension_frac, ts.dir_std) @ G.T
    m2 = ts.mass * ts.mass
    for r in range(3):
        for c in range(3):
            qv = dt * dt * Cv[r, c] / m2
            Q[r, c] = 0.25 * dt * dt * qv
            Q[r, 3 + c] = Q[3 + r, c] = 0.5 * dt * qv
            Q[3 + r, 3 + c] = qv
            Q[9 + r, 9 + c] = dt * dt * Cw[r, c] / (ts.J[r] * ts.J[c])
        Q[r, r] += ts.q_acc * dt**3 / 3.0
        Q[r, 3 + r] += ts.q_acc * dt * dt / 2.0
        Q[3 + r, r] += ts.q_acc * dt * dt / 2.0
        Q[3 + r, 3 + r] += ts.q_acc * dt
        Q[9 + r, 9 + r] += ts.q_ang * dt
        Q[12 + r, 12 + r] += ts.q_dist * dt
    return F, Q


@njit
def team_predict(ts):
    """Propagate the estimate over step k−1 → k (the measured forces of both ends: ts.T_prev,
    ts.u_prev and ts.T, ts.u); then the step's measurements become the previous ones."""
    dt, n = ts.dt, ts.T.shape[0]
    R = quat_dcm(ts.q)
    F, Q = team_transition(ts, R)
    a = np.zeros(3)
    tau = np.zeros(3)
    for i in range(n):
        f0 = ts.T_prev[i] * ts.u_prev[i]
        a += 0.5 * (f0 + ts.T[i] * ts.u[i]) / ts.mass
        tau += np.cross(ts.attach[i], R.T @ f0)
    a[2] += GRAVITY
    a += ts.d
    Jw = ts.J * ts.omega
    wdot = (tau - np.cross(ts.omega, Jw)) / ts.J
    for j in range(3):
        ts.p[j] += ts.v[j] * dt + 0.5 * a[j] * dt * dt
        ts.v[j] += a[j] * dt
    ts.q[:] = _compose(ts.q, ts.omega * dt)
    for j in range(3):
        ts.omega[j] += wdot[j] * dt
    ts.P[:, :] = F @ ts.P @ F.T + Q
    ts.T_prev[:] = ts.T
    ts.u_prev[:, :] = ts.u


@njit
def team_measurement(ts):
    """(y, H, Rm) of the hook fix over the taut cables: y (3m,) the attachment points from the
    geometry less the predicted ones, H (3m, 12), Rm (3m, 3m); m = 0 when all are slack."""
    n = ts.T.shape[0]
    m = 0
    for i in range(n):
        if ts.T[i] > 0.0:
            m += 1
    y, H, Rm = np.zeros(3 * m), np.zeros((3 * m, N_TEAM)), np.zeros((3 * m, 3 * m))
    R = quat_dcm(ts.q)
    row = 0
    for i in range(n):
        if not ts.T[i] > 0.0:
            continue
        u, ri = ts.u[i], ts.attach[i]
        L = ts.L0 + ts.T[i] / ts.k
        w = np.cross(ts.omega, ri)
        ldot = u @ (ts.hv[i] - ts.v - R @ w)  # the cable's extension rate
        g = ts.c / ts.k if ldot > 0.0 else 0.0  # the damping's share of the tension, T_d = c l̇
        pred = ts.p + R @ ri - g * ldot * u
        Hr = -(R @ _skew(ri))
        a_th = u @ (R @ _skew(w))  # ∂l̇/∂δθ
        a_w = u @ (R @ _skew(ri))  # ∂l̇/∂δω
        sl = (ts.tension_frac * ts.T[i] / ts.k) ** 2 + (g * ts.vel_std) ** 2
        sd = (L * ts.dir_std) ** 2
        for r in range(3):
            y[row + r] = ts.h[i, r] - L * u[r] - pred[r]
            H[row + r, r] = 1.0
            for c in range(3):
                H[row + r, 3 + c] = g * u[r] * u[c]
                H[row + r, 6 + c] = Hr[r, c] - g * u[r] * a_th[c]
                H[row + r, 9 + c] = -g * u[r] * a_w[c]
                uu = u[r] * u[c]
                Rm[row + r, row + c] = sl * uu + sd * ((1.0 if r == c else 0.0) - uu)
            Rm[row + r, row + r] += ts.pos_std[r] ** 2
        row += 3
    return y, H, Rm


@njit
def team_correct(ts):
    """Correct with step k's hook fix (ts.h) and geometry; returns the NIS (0 with no taut cable)."""
    y, H, Rm = team_measurement(ts)
    if y.shape[0] == 0:
        return 0.0
    PHt = ts.P @ H.T
    S = H @ PHt + Rm
    K = np.linalg.solve(S, PHt.T).T
    dx = K @ y
    IKH = np.eye(N_TEAM) - K @ H
    P = IKH @ ts.P @ IKH.T + K @ Rm @ K.T
    G = np.eye(N_TEAM)
    G[6:9, 6:9] -= 0.5 * _skew(dx[6:9])
    ts.P[:, :] = G @ P @ G.T
    for j in range(3):
        ts.p[j] += dx[j]
        ts.v[j] += dx[3 + j]
        ts.omega[j] += dx[9 + j]
        ts.d[j] += dx[12 + j]
    ts.q[:] = _compose(ts.q, dx[6:9])
    return float(y @ np.linalg.solve(S, y))


@njit
def team_error(ts, pos, vel, R, omega, err):
    """truth − estimate (12,) into err (attitude Log(R̂ᵀR)); returns the NEES of these 12
    (the marginal covariance P[:12, :12]; the disturbance has no truth)."""
    th = so3_log(quat_dcm(ts.q).T @ R)
    for j in range(3):
        err[j] = pos[j] - ts.p[j]
        err[3 + j] = vel[j] - ts.v[j]
        err[6 + j] = th[j]
        err[9 + j] = omega[j] - ts.omega[j]
    P = np.ascontiguousarray(ts.P[:N_TRUTH, :N_TRUTH])
    return float(err @ np.linalg.solve(P, err))


@njit
def team_step(ts, k, hook_pos, hook_vel, tension, force_ned):
    """The team filter's step at control step k ≥ 1: sense, predict, correct at a fix.
    Returns whether a fix corrected the estimate."""
    fix = team_sense(ts, k, hook_pos, hook_vel, tension, force_ned)
    team_predict(ts)
    if fix:
        team_correct(ts)
    return fix


class TeamRecord(NamedTuple):
    """The team filter and its time series (the names `report.state_outputs` reads)."""

    team: TeamState
    est_pos: np.ndarray  # (steps, 3)
    est_vel: np.ndarray
    est_euler: np.ndarray
    est_omega: np.ndarray
    err: np.ndarray  # (steps, 12) truth − estimate: δp, δv, δθ, δω
    sigma: np.ndarray  # (steps, 12) their 1σ
    dist: np.ndarray  # (steps, 3) the disturbance estimate d, m/s²
    nees: np.ndarray  # (steps,)
    fix: np.ndarray  # (steps,) bool


@njit
def team_record(es, k, pos, vel, R, omega, fixed):
    """Row k of the time series; returns R̂."""
    s = es.team
    R_hat = quat_dcm(s.q)
    for j in range(3):
        es.est_pos[k, j] = s.p[j]
        es.est_vel[k, j] = s.v[j]
        es.est_omega[k, j] = s.omega[j]
    es.est_euler[k, 0] = math.atan2(R_hat[2, 1], R_hat[2, 2])
    es.est_euler[k, 1] = -math.asin(min(1.0, max(-1.0, R_hat[2, 0])))
    es.est_euler[k, 2] = math.atan2(R_hat[1, 0], R_hat[0, 0])
    es.nees[k] = team_error(s, pos, vel, R, omega, es.err[k])
    for j in range(3):
        es.dist[k, j] = s.d[j]
    for j in range(N_TRUTH):
        es.sigma[k, j] = math.sqrt(max(s.P[j, j], 0.0))
    es.fix[k] = fixed
    return R_hat


class TeamEstimator:
    """`team`: the helicopters' hook fixes, load cells and hook-angle sensors through the cable
    geometry, fused with the payload's rigid-body model (module docstring)."""

    def __init__(self, sc, seed: int, dt: float) -> None:
        from multilift_mj.estimation.belief import controller_belief
        from multilift_mj.estimation.sensors import load_cell_biases

        sn, est = sc.sensors, sc.estimation
        bel = controller_belief(sc)  # the payload and cables the filter's model believes (`[model_error]`)
        n = sc.helicopters.count
        self.dt = dt
        self.n_steps = int(round(sc.sim.duration_s / dt))
        steps = self.n_steps + 1
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=SPAWN_KEY))
        self.init_draw = rng.standard_normal(N_TRUTH)
        noise = rng.standard_normal((steps, n * NOISE_PER_HELI))
        rad = math.radians
        self.init_std = np.array([est.init_pos_std_m] * 3 + [est.init_vel_std_mps] * 3 + [rad(est.init_att_std_deg)] * 3
                                 + [rad(est.init_omega_std_dps)] * 3)  # fmt: skip
        P0 = np.diag(np.concatenate([self.init_std**2, [est.team_dist_init_std_mps2**2] * 3]))
        z3, zn3 = np.zeros(3), np.zeros((n, 3))
        self.team = TeamState(
            dt, float(bel.mass_kg), np.array(bel.inertia_kgm2, dtype=float),
            np.ascontiguousarray(bel.attachments, dtype=float), float(bel.cable_length_m),
            float(bel.stiffness_n_per_m), float(sc.cable.damping(sc.payload.mass_kg)), bool(sn.noiseless),
            int(round(1.0 / (sn.gps_rate_hz * dt))), np.array([sn.gps_pos_std_m, sn.gps_pos_std_m, sn.gps_alt_std_m]),
            float(sn.gps_vel_std_mps), float(sn.load_cell_std_frac),
            rad(sn.cable_dir_std_deg), float(est.team_accel_psd), float(est.team_ang_accel_psd),
            float(est.team_dist_psd), noise, z3.copy(), z3.copy(), np.array([1.0, 0, 0, 0]), z3.copy(), z3.copy(), P0,
            np.zeros(n), zn3.copy(), zn3.copy(), zn3.copy(), np.zeros(n), zn3.copy(), load_cell_biases(sn, seed, n),
        )  # fmt: skip
        nan = lambda *shape: np.full((steps, *shape), np.nan)  # noqa: E731
        self.state = TeamRecord(self.team, nan(3), nan(3), nan(3), nan(3), nan(N_TRUTH), nan(N_TRUTH), nan(3), np.full(steps, np.nan),
                                np.zeros(steps, dtype=np.bool_))  # fmt: skip
        self.last_step = -1

    def kernel_state(self) -> TeamRecord:
        return self.state

    def specific_force(self) -> None:
        """No payload IMU: the mass estimator reads the true acceleration (`mass.MassEstimator`)."""
        return None

    def start(self, obs) -> None:
        """Step 0: the initial estimate, the truth plus an error drawn from the initial covariance;
        the first measurements; a fix if one is due (step 0's is)."""
        s, e, p = self.team, self.init_draw * self.init_std, obs.payload
        s.p[:] = p.pos - e[0:3]
        s.v[:] = p.vel - e[3:6]
        s.q[:] = frames.dcm_to_quat(p.R @ so3_exp(np.ascontiguousarray(-e[6:9])))
        s.omega[:] = p.omega - e[9:12]
        fixed = team_sense(s, 0, obs.heli_pos, obs.heli_vel, obs.tension, obs.cable_force_ned)
        s.T_prev[:] = s.T
        s.u_prev[:, :] = s.u
        if fixed:
            team_correct(s)
        team_record(self.state, 0, p.pos, p.vel, p.R, p.omega, fixed)

    def observe(self, k: int, obs):
        """The payload's estimate at control step k (k = 0 starts the filter) from an `Observation`."""
        from multilift_mj.control.payload import PayloadState

        p = obs.payload
        if k == 0:
            self.start(obs)
            R_hat = quat_dcm(self.team.q)
        else:
            fixed = team_step(self.team, k, obs.heli_pos, obs.heli_vel, obs.tension, obs.cable_force_ned)
            R_hat = team_record(self.state, k, p.pos, p.vel, p.R, p.omega, fixed)
        self.last_step = k
        s = self.team
        return PayloadState(pos=s.p.copy(), vel=s.v.copy(), R=R_hat, euler=self.state.est_euler[k].copy(), omega=s.omega.copy())
