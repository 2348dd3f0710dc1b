"""Top layer: payload trajectory following → desired wrench at the CG (SPEC §3.1).

Contract: ``PayloadController.update(desired, state) -> PayloadCommand``.

Force (NED):  F = m (a_d + K_d e_v + K_p e_p + K_i ∫e_p) − m g e_D
Moment (FRD): M = J (ω̇_d + K_d e_ω + K_p e_η + K_i ∫e_η) + ω × J ω
with K_p = ω_n², K_d = 2ζω_n, K_i = K_p/τ_i per loop; e_η is the Euler-angle error
mapped to body axes; velocity and rate errors use low-passed measurements (the
payload's fast cable modes must not reach the helicopter references). The cables must carry the weight, hence −m g on the down
axis. Anti-windup: the integrators are clamped, and they freeze while the
allocation below reports saturation (``hold_integrators``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from multilift_mj.config import ControlConfig
from multilift_mj.constants import GRAVITY
from multilift_mj.control.trajectory import DesiredState
from multilift_mj.frames import euler_rates_to_body_rates
from multilift_mj.jit import njit

E_DOWN = np.array([0.0, 0.0, 1.0])


@dataclass
class PayloadState:
    """Observed payload state: pos, vel (3,) NED; R (3,3) FRD→NED; euler (3,) rad; omega (3,) FRD rad/s."""

    pos: np.ndarray
    vel: np.ndarray
    R: np.ndarray
    euler: np.ndarray
    omega: np.ndarray


@dataclass
class PayloadCommand:
    force_ned: np.ndarray  # (3,) N, desired net cable force at the CG
    moment_body: np.ndarray  # (3,) N·m, FRD
    wrench_body: np.ndarray  # (6,) [Rᵀ F; M], what the allocator must realise
    acc_ned: np.ndarray  # (3,) commanded payload acceleration (gravity and cable force only)
    omega_dot_body: np.ndarray  # (3,) commanded angular acceleration, FRD


@njit
def _pid_step(p_d, v_d, a_d, eta_d, etad_d, etadd_d, p, v, eta, w, R, vel_f, omega_f, int_p, int_a, alpha, dt, integrate,
              m, J, kp_p, kd_p, ki_p, kp_a, kd_a, ki_a, lim_p, lim_a):
    """One PID step (see the module docstring); updates the filter and integrator states in place."""
    for j in range(3):
        vel_f[j] += alpha * (v[j] - vel_f[j])
        omega_f[j] += alpha * (w[j] - omega_f[j])
    d_eta = np.empty(3)
    for j in range(3):
        x = eta_d[j] - eta[j]
        d_eta[j] = x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))
    e_eta = euler_rates_to_body_rates(eta, d_eta)
    w_d = euler_rates_to_body_rates(eta_d, etad_d)
    wdot_d = euler_rates_to_body_rates(eta_d, etadd_d)
    acc = np.empty(3)
    wdot = np.empty(3)
    force = np.empty(3)
    moment = np.empty(3)
    for j in range(3):
        e_p = p_d[j] - p[j]
        if integrate:
            int_p[j] = min(lim_p, max(-lim_p, int_p[j] + e_p * dt))
            int_a[j] = min(lim_a, max(-lim_a, int_a[j] + e_eta[j] * dt))
        acc[j] = a_d[j] + kd_p * (v_d[j] - vel_f[j]) + kp_p * e_p + ki_p * int_p[j]
        wdot[j] = wdot_d[j] + kd_a * (w_d[j] - omega_f[j]) + kp_a * e_eta[j] + ki_a * int_a[j]
        force[j] = m * acc[j]
    force[2] -= m * GRAVITY
    Jw0, Jw1, Jw2 = J[0] * w[0], J[1] * w[1], J[2] * w[2]
    moment[0] = J[0] * wdot[0] + w[1] * Jw2 - w[2] * Jw1
    moment[1] = J[1] * wdot[1] + w[2] * Jw0 - w[0] * Jw2
    moment[2] = J[2] * wdot[2] + w[0] * Jw1 - w[1] * Jw0
    wrench = np.empty(6)
    for j in range(3):
        wrench[j] = R[0, j] * force[0] + R[1, j] * force[1] + R[2, j] * force[2]
        wrench[3 + j] = moment[j]
    return force, moment, wrench, acc, wdot


class PidState(NamedTuple):
    """A PayloadController's gains and state arrays for compiled code (`pid_update`)."""

    m: float
    J: np.ndarray
    kp_p: float
    kd_p: float
    ki_p: float
    kp_a: float
    kd_a: float
    ki_a: float
    lim_p: float
    lim_a: float
    rate_alpha: float  # low-pass coefficient after the first step
    dt: float
    vel_f: np.ndarray
    omega_f: np.ndarray
    int_p: np.ndarray
    int_a: np.ndarray
    hold: np.ndarray  # (1,) bool: integrators frozen
    started: np.ndarray  # (1,) bool: the rate filters have their first value


@njit
def pid_update(ps, p_d, v_d, a_d, eta_d, etad_d, etadd_d, p, v, eta, w, R, alpha):
    """`_pid_step` on a PidState, the rate filters' coefficient `alpha`; the first update
    starts the filters on the measured rates (coefficient 0), whichever loop runs it."""
    if not ps.started[0]:
        ps.vel_f[:] = v
        ps.omega_f[:] = w
        ps.started[0] = True
        alpha = 0.0
    return _pid_step(p_d, v_d, a_d, eta_d, etad_d, etadd_d, p, v, eta, w, R, ps.vel_f, ps.omega_f, ps.int_p, ps.int_a,
                     alpha, ps.dt, not ps.hold[0], ps.m, ps.J, ps.kp_p, ps.kd_p, ps.ki_p, ps.kp_a, ps.kd_a, ps.ki_a,
                     ps.lim_p, ps.lim_a)  # fmt: skip


class PayloadController:
    def __init__(self, mass_kg: float, inertia_kgm2: np.ndarray, cfg: ControlConfig, dt: float) -> None:
        self.m = float(mass_kg)
        self.J = np.asarray(inertia_kgm2, float)
        self.dt = float(dt)
        self.kp_p, self.kd_p = cfg.pos_omega**2, 2 * cfg.pos_zeta * cfg.pos_omega
        self.ki_p = self.kp_p / cfg.pos_integral_tau_s
        self.kp_a, self.kd_a = cfg.att_omega**2, 2 * cfg.att_zeta * cfg.att_omega
        self.ki_a = self.kp_a / cfg.att_integral_tau_s
        self.lim_p = cfg.pos_integral_limit_mps2 / self.ki_p  # integral-state limits
        self.lim_a = cfg.att_integral_limit_radps2 / self.ki_a
        # First-order low-pass on the rate feedback (exact discretisation); 0 = off.
        tau = cfg.rate_filter_tau_s
        self.rate_alpha = 1.0 if tau <= 0 else 1.0 - float(np.exp(-self.dt / tau))
        self.hold = np.zeros(1, dtype=np.bool_)  # hold_integrators, as an array the compiled loop shares
        self.reset()

    @property
    def hold_integrators(self) -> bool:
        """Freeze the integrators (set while the allocation reports saturation)."""
        return bool(self.hold[0])

    @hold_integrators.setter
    def hold_integrators(self, value: bool) -> None:
        self.hold[0] = bool(value)

    def reset(self) -> None:
        self.int_p = np.zeros(3)
        self.int_a = np.zeros(3)
        self.vel_f = np.zeros(3)  # the rate filters (`pid_update` starts them on the first update)
        self.omega_f = np.zeros(3)
        self.started = np.zeros(1, dtype=np.bool_)

    def preload(self, force_ned: np.ndarray, moment_body: np.ndarray) -> None:
        """Start the integrators holding a known constant disturbance (equilibrium start)."""
        self.int_p = np.clip(-np.asarray(force_ned) / (self.m * self.ki_p), -self.lim_p, self.lim_p)
        self.int_a = np.clip(-np.asarray(moment_body) / (self.J * self.ki_a), -self.lim_a, self.lim_a)

    def update(self, des: DesiredState, st: PayloadState, R_frame: np.ndarray | None = None) -> PayloadCommand:
        """One control step. R_frame (3,3) FRD→NED is the body frame the force is
        expressed in for allocation: the measured attitude by default, the desired
        one when the helicopter formation is built around the desired pose (the
        allocated body-frame forces must be rotated back with the same matrix)."""
        a = self.rate_alpha
        R = st.R if R_frame is None else R_frame
        force, moment, wrench, acc, wdot = pid_update(
            self.kernel_state(), des.pos, des.vel, des.acc, des.euler, des.euler_rate, des.euler_acc,
            st.pos, st.vel, st.euler, st.omega, np.ascontiguousarray(R), a,
        )  # fmt: skip
        return PayloadCommand(force, moment, wrench, acc, wdot)

    def kernel_state(self) -> PidState:
        """Gains and the state arrays (shared, updated in place)."""
        return PidState(self.m, self.J, self.kp_p, self.kd_p, self.ki_p, self.kp_a, self.kd_a, self.ki_a, self.lim_p,
                        self.lim_a, float(self.rate_alpha), self.dt, self.vel_f, self.omega_f, self.int_p, self.int_a,
                        self.hold, self.started)  # fmt: skip
