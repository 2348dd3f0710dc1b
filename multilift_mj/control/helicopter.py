"""Bottom layer: per-helicopter outer-loop dynamic inversion (SPEC §3.4).

Contract: ``HelicopterController.update(...) -> HelicopterCommands`` (vectorised over N).

Model inverted (NED): m_h r̈ = f_thrust − ½ρ f_e |v_a| v_a − F_cable + m_h g e_D, so
f_thrust = m_h (a_cmd − g e_D) + F_cable + ½ρ f_e |v_a| v_a with
a_cmd = a_ref + K_d (v_ref − v) + K_p (r_ref − r) (K_p = ω², K_d = 2ζω) and
F_cable the *measured* cable force on the payload (the helicopter feels −F).
The thrust vector f_thrust = −T R(φ, θ, ψ) e_z is then inverted at the commanded
heading ψ: in heading axes f' = R_z(ψ)ᵀ f = −T (cos φ sin θ, −sin φ, cos φ cos θ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from multilift_mj.config import ControlConfig
from multilift_mj.constants import (
    AIR_DENSITY,
    ATTITUDE_FILTER_OMEGA,
    FILTER_ZETA,
    GRAVITY,
    HELI_FLAT_PLATE_AREA_M2,
    HELI_MASS_KG,
    THRUST_TIME_CONSTANT_S,
    YAW_FILTER_OMEGA,
)
from multilift_mj.control.filters import DerivativeState, FilteredDerivative, disabled_state
from multilift_mj.jit import njit


@dataclass
class HelicopterCommands:
    phi: np.ndarray  # (N,) rad
    theta: np.ndarray  # (N,) rad
    psi: np.ndarray  # (N,) rad
    thrust: np.ndarray  # (N,) N


@njit
def invert_thrust(f_ned: np.ndarray, psi: np.ndarray, max_tilt_rad: float = np.pi / 2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Thrust vectors (N,3) NED at headings ψ (N,) → (φ, θ, T), tilt limited."""
    n = f_ned.shape[0]
    phi = np.empty(n)
    theta = np.empty(n)
    thrust = np.empty(n)
    lim = max_tilt_rad
    for i in range(n):
        c, s = math.cos(psi[i]), math.sin(psi[i])
        fx = c * f_ned[i, 0] + s * f_ned[i, 1]
        fy = -s * f_ned[i, 0] + c * f_ned[i, 1]
        fz = f_ned[i, 2]
        t = math.sqrt(fx * fx + fy * fy + fz * fz)
        thrust[i] = t
        p = math.asin(min(1.0, max(-1.0, fy / max(t, 1e-9))))
        q = math.atan2(-fx, -fz)
        phi[i] = min(lim, max(-lim, p))
        theta[i] = min(lim, max(-lim, q))
    return phi, theta, thrust


def thrust_vector(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray, thrust: np.ndarray) -> np.ndarray:
    """f = −T R(φ, θ, ψ) e_z, (N,3) NED — the forward model of `invert_thrust`."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return -thrust[:, None] * np.column_stack([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct])


def drag_ned(v_air_ned: np.ndarray, rho: float = AIR_DENSITY, f_e: float = HELI_FLAT_PLATE_AREA_M2) -> np.ndarray:
    """Helicopter drag force −½ρ f_e |v_a| v_a, (N,3) NED (f_e is an estimate, SPEC §2.3)."""
    return -0.5 * rho * f_e * np.linalg.norm(v_air_ned, axis=-1, keepdims=True) * v_air_ned


@njit
def _thrust_demand(ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, m, kp, kd, half_rho_fe):
    """m (a_ref + K_d e_v + K_p e_p − g e_D) + F_cable + ½ρ f_e |v_a| v_a, (N,3) NED."""
    n = pos.shape[0]
    f = np.empty((n, 3))
    for i in range(n):
        va = math.sqrt(v_air_ned[i, 0] ** 2 + v_air_ned[i, 1] ** 2 + v_air_ned[i, 2] ** 2)
        for j in range(3):
            a = ref_acc[i, j] + kd * (ref_vel[i, j] - vel[i, j]) + kp * (ref_pos[i, j] - pos[i, j])
            f[i, j] = m * a + cable_force_ned[i, j] + half_rho_fe * va * v_air_ned[i, j]
        f[i, 2] -= m * GRAVITY
    return f


class LeadState(NamedTuple):
    """A CommandFilterInverse for compiled code; `on` False: no lead (a stand-in)."""

    on: bool
    c1: np.ndarray  # (1, 3) 2ζ/ω per (ψ, θ, φ)
    c2: np.ndarray  # (1, 3) 1/ω²
    diff: DerivativeState  # filtered rates of the desired (ψ, θ, φ, T)


class HelicopterState(NamedTuple):
    """A HelicopterController's constants for compiled code (`invert_commands`)."""

    m: float
    kp: float
    kd: float
    max_tilt: float
    half_rho_fe: float
    lead: LeadState


@njit
def lead_terms(out, c1, c2, rate, acc):
    """out (N, 4) += the lead of the command filters, from the filtered rates (in place)."""
    for i in range(out.shape[0]):
        for j in range(3):
            out[i, j] += c1[0, j] * rate[i, j] + c2[0, j] * acc[i, j]
        out[i, 3] += THRUST_TIME_CONSTANT_S * rate[i, 3]


@njit
def invert_commands(hs, ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, psi_cmd):
    """The controller's math: thrust vectors, then (φ, θ, T) at the headings ψ (N,)."""
    f = _thrust_demand(ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, hs.m, hs.kp, hs.kd, hs.half_rho_fe)
    return invert_thrust(f, psi_cmd, hs.max_tilt)


class CommandFilterInverse:
    """Lead that cancels the known command filters (SPEC §2.3) on a desired signal.

    For the attitude filters y'' + 2ζω y' + ω² y = ω² u, the command
    u = y_d + (2ζ/ω) ẏ_d + ÿ_d/ω² makes y follow y_d; for the thrust filter
    u = T_d + τ Ṫ_d. The derivatives are filtered differences of successive desired
    values (first-order low-pass, time constant `tau_s`), so the lead stops short of
    amplifying noise above ~1/tau_s.
    """

    def __init__(self, n: int, dt: float, tau_s: float) -> None:
        om = np.array([YAW_FILTER_OMEGA, ATTITUDE_FILTER_OMEGA, ATTITUDE_FILTER_OMEGA])
        self.c1 = (2 * FILTER_ZETA / om)[None, :]  # per (ψ, θ, φ)
        self.c2 = (1.0 / om**2)[None, :]
        self.diff = FilteredDerivative((n, 4), dt, tau_s, angle_columns=(0,))

    def __call__(self, cmd: np.ndarray) -> np.ndarray:
        """cmd (N, 4) desired (ψ, θ, φ, T) → filter inputs (N, 4)."""
        rate, acc = self.diff(cmd)
        out = np.array(cmd, dtype=float)
        lead_terms(out, self.c1, self.c2, rate, acc)
        return out

    def kernel_state(self) -> LeadState:
        return LeadState(True, self.c1, self.c2, self.diff.kernel_state())

    @staticmethod
    def disabled_state(n: int) -> LeadState:
        return LeadState(False, np.zeros((1, 3)), np.zeros((1, 3)), disabled_state((n, 4)))


#: Placeholder lead of the constants `HelicopterController.update` passes (`invert_commands` reads no lead).
_NO_LEAD = CommandFilterInverse.disabled_state(1)


class HelicopterController:
    def __init__(self, n: int, cfg: ControlConfig, mass_kg: float = HELI_MASS_KG, dt: float = 0.02) -> None:
        self.n = n
        self.m = mass_kg
        self.kp = cfg.heli_omega**2
        self.kd = 2 * cfg.heli_zeta * cfg.heli_omega
        self.max_tilt = np.deg2rad(cfg.heli_max_tilt_deg)
        self.lead = CommandFilterInverse(n, dt, cfg.heli_lead_tau_s) if cfg.heli_lead_tau_s > 0 else None
        self._inversion = HelicopterState(float(self.m), float(self.kp), float(self.kd), float(self.max_tilt), 0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2, _NO_LEAD)

    def kernel_state(self, with_lead: bool = True) -> HelicopterState:
        """Constants (and the lead's state, after its first call; off with `with_lead`
        False) for compiled code."""
        lead = self.lead.kernel_state() if self.lead is not None and with_lead else CommandFilterInverse.disabled_state(self.n)
        return self._inversion._replace(lead=lead)

    def thrust_demand(self, ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned) -> np.ndarray:
        """Required thrust vectors (N,3) NED."""
        return _thrust_demand(ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, self.m, self.kp, self.kd, 0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2)

    def update(self, ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, psi_cmd) -> HelicopterCommands:
        """All (N,3) NED except psi_cmd (N,) rad."""
        phi, theta, thrust = invert_commands(self._inversion, ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, np.ascontiguousarray(psi_cmd, dtype=float))
        return HelicopterCommands(phi, theta, psi_cmd.copy(), thrust)

