"""Hand-written reference dynamics of the multi-lift system, in plain numpy (SPEC §8).

This is the *independent* second implementation that `multilift_mj.validation`
compares with MuJoCo. It shares with the MuJoCo path only

* parameters (the `Scenario` and `constants`),
* the container aerodynamic coefficient function (`physics.aero.ContainerAero`),
* the wind signal (passed in by the caller),

and writes out on its own everything else: the payload's 6-DOF rigid-body
equations in NED with 3-2-1 Euler angles and FRD body rates, the helicopters' point-
mass equations with their command filters, and the cable law of SPEC §2.2. It uses
no MuJoCo, no `frames` conversions (it never leaves NED/FRD) and nothing of
`model`, `physics.hooks` or `sim`.

Equations (NED inertial, FRD body, SI)::

    payload   ṗ = v
              m v̇ = Σ F_i + R F_aero + m g e_D
              (φ̇, θ̇, ψ̇) = E(φ, θ) ω
              J ω̇ + ω × Jω = Σ g_i × (Rᵀ F_i) + M_aero            (J diagonal)
    cable i   a_i = p + R g_i,  d_i = r_i − a_i,  l_i = |d_i|,  u_i = d_i / l_i
              l̇_i = u_i · (ṙ_i − v − R (ω × g_i))
              T_i = k max(l_i − L0, 0) + [l_i > L0 and l̇_i > 0] c l̇_i,  F_i = T_i u_i
    heli i    m_h r̈_i = −T_c,i R(φ_c, θ_c, ψ_c) e_z − ½ρ f_e |v_a| v_a − F_i + m_h g e_D
              φ̈_c + 2ζω φ̇_c + ω²(φ_c − φ_cmd) = 0    (θ likewise; ψ with ω_ψ)
              τ_T Ṫ_c + T_c − T_cmd = 0

F_i is the force cable i exerts on the payload (towards helicopter i); the helicopter
feels −F_i. R = R(φ, θ, ψ) = Rz(ψ) Ry(θ) Rx(φ) maps body → NED.

State vector (flat, length 12 + 13 N; see `StateLayout`)::

    [ p (3) | v (3) | φ θ ψ (3) | ω (3) |
      r (N×3) | ṙ (N×3) | φ_c θ_c ψ_c (N×3) | φ̇_c θ̇_c ψ̇_c (N×3) | T_c (N) ]

Commands, held over a control step: (N, 4) rows (φ_cmd, θ_cmd, ψ_cmd, T_cmd), rad, N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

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

__all__ = [
    "ReferenceParams",
    "StateLayout",
    "body_rates_to_euler_rates",
    "cable_state",
    "cable_tension",
    "derivative",
    "dop853_integrate",
    "energy_terms",
    "euler_dcm",
    "rk4_integrate",
    "rk4_step",
    "total_energy",
]


# --- parameters -----------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceParams:
    """Physical parameters of the reference model (all SI; vectors FRD).

    attachments_body: (N, 3) attachment points g_i, payload body frame FRD, m.
    payload_inertia: (3,) principal inertia (Jx, Jy, Jz), kg·m² (diagonal J).
    aero: object with ``force_moment_body(v_air_body) -> (F (3,), M (3,))`` FRD
        (`physics.aero.ContainerAero`), or None for no container aerodynamics.
    heli_drag_area_m2: equivalent flat-plate area f_e, m² (0 = no helicopter drag).
    """

    attachments_body: np.ndarray
    payload_mass: float
    payload_inertia: np.ndarray
    cable_length: float
    cable_stiffness: float
    cable_damping: float
    heli_mass: float = HELI_MASS_KG
    gravity: float = GRAVITY
    air_density: float = AIR_DENSITY
    heli_drag_area_m2: float = HELI_FLAT_PLATE_AREA_M2
    attitude_omega: float = ATTITUDE_FILTER_OMEGA
    yaw_omega: float = YAW_FILTER_OMEGA
    filter_zeta: float = FILTER_ZETA
    thrust_tau: float = THRUST_TIME_CONSTANT_S
    aero: Any = None
    # derived (filled in __post_init__)
    n: int = field(init=False)
    _omega2: np.ndarray = field(init=False, repr=False)
    _two_zeta_omega: np.ndarray = field(init=False, repr=False)
    _attach_skew: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        g = np.array(self.attachments_body, dtype=float)
        if g.ndim != 2 or g.shape[1] != 3 or g.shape[0] < 1:
            raise ValueError(f"attachments_body must be (N, 3), got shape {g.shape}")
        J = np.array(self.payload_inertia, dtype=float)
        if J.shape != (3,) or np.any(J <= 0):
            raise ValueError(f"payload_inertia must be 3 positive numbers, got {J.tolist()}")
        if not self.payload_mass > 0 or not self.heli_mass > 0:
            raise ValueError(f"masses must be > 0, got payload {self.payload_mass}, heli {self.heli_mass}")
        if not (self.cable_length > 0 and self.cable_stiffness >= 0 and self.cable_damping >= 0):
            raise ValueError("cable_length must be > 0, cable_stiffness and cable_damping >= 0")
        if not self.thrust_tau > 0:
            raise ValueError(f"thrust_tau must be > 0, got {self.thrust_tau}")
        object.__setattr__(self, "attachments_body", g)
        object.__setattr__(self, "payload_inertia", J)
        object.__setattr__(self, "n", g.shape[0])
        w = np.array([self.attitude_omega, self.attitude_omega, self.yaw_omega])  # (φ, θ, ψ)
        object.__setattr__(self, "_omega2", w * w)
        object.__setattr__(self, "_two_zeta_omega", 2.0 * self.filter_zeta * w)
        object.__setattr__(self, "_attach_skew", np.array([_skew(gi) for gi in g]))  # (N, 3, 3) [g_i]×

    @classmethod
    def from_scenario(cls, sc: Any, *, aero: Any = None, heli_drag: bool = True, **overrides: Any) -> "ReferenceParams":
        """Parameters of a `config.Scenario`; `overrides` replace any field (e.g. gravity=0)."""
        kw: dict[str, Any] = dict(
            attachments_body=sc.formation_layout().attachments.copy(),
            payload_mass=float(sc.payload.mass_kg),
            payload_inertia=np.asarray(sc.payload.inertia(), dtype=float),
            cable_length=float(sc.cable.length_m),
            cable_stiffness=float(sc.cable.stiffness_n_per_m()),
            cable_damping=float(sc.cable.damping(sc.payload.mass_kg)),
            aero=aero,
            heli_drag_area_m2=HELI_FLAT_PLATE_AREA_M2 if heli_drag else 0.0,
        )
        kw.update(overrides)
        return cls(**kw)

    def with_changes(self, **changes: Any) -> "ReferenceParams":
        return replace(self, **changes)


@dataclass(frozen=True)
class StateLayout:
    """Slices of the flat state vector for N helicopters (see module docstring)."""

    n: int

    @property
    def size(self) -> int:
        return 12 + 13 * self.n

    @property
    def pos(self) -> slice:
        return slice(0, 3)

    @property
    def vel(self) -> slice:
        return slice(3, 6)

    @property
    def euler(self) -> slice:
        return slice(6, 9)

    @property
    def omega(self) -> slice:
        return slice(9, 12)

    def _block(self, k: int, width: int = 3) -> slice:
        start = 12 + 3 * self.n * k
        return slice(start, start + width * self.n)

    @property
    def heli_pos(self) -> slice:
        return self._block(0)

    @property
    def heli_vel(self) -> slice:
        return self._block(1)

    @property
    def heli_att(self) -> slice:
        return self._block(2)

    @property
    def heli_att_rate(self) -> slice:
        return self._block(3)

    @property
    def thrust(self) -> slice:
        start = 12 + 12 * self.n
        return slice(start, start + self.n)

    def pack(
        self,
        pos: np.ndarray,
        vel: np.ndarray,
        euler: np.ndarray,
        omega: np.ndarray,
        heli_pos: np.ndarray,
        heli_vel: np.ndarray,
        heli_att: np.ndarray,
        heli_att_rate: np.ndarray,
        thrust: np.ndarray,
    ) -> np.ndarray:
        """Flat state from its parts: payload (3,) each; helicopters (N, 3) each; thrust (N,).

        heli_att rows are (φ_c, θ_c, ψ_c), heli_att_rate their time derivatives.
        """
        x = np.empty(self.size)
        x[self.pos], x[self.vel], x[self.euler], x[self.omega] = pos, vel, euler, omega
        x[self.heli_pos] = np.reshape(heli_pos, -1)
        x[self.heli_vel] = np.reshape(heli_vel, -1)
        x[self.heli_att] = np.reshape(heli_att, -1)
        x[self.heli_att_rate] = np.reshape(heli_att_rate, -1)
        x[self.thrust] = thrust
        return x

    def unpack(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Views of the parts of x: same names as `pack`; helicopter blocks (N, 3)."""
        n = self.n
        return {
            "pos": x[self.pos],
            "vel": x[self.vel],
            "euler": x[self.euler],
            "omega": x[self.omega],
            "heli_pos": x[self.heli_pos].reshape(n, 3),
            "heli_vel": x[self.heli_vel].reshape(n, 3),
            "heli_att": x[self.heli_att].reshape(n, 3),
            "heli_att_rate": x[self.heli_att_rate].reshape(n, 3),
            "thrust": x[self.thrust],
        }


# --- kinematics, written out ----------------------------------------------------------


def euler_dcm(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(ψ) Ry(θ) Rx(φ): FRD body → NED, (3, 3)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ]
    )


def _thrust_axes(att: np.ndarray) -> np.ndarray:
    """Third columns R(φ_c, θ_c, ψ_c) e_z (rotor FRD z axis in NED) for (N, 3) rows (φ, θ, ψ)."""
    cf, sf = np.cos(att[:, 0]), np.sin(att[:, 0])
    ct, st = np.cos(att[:, 1]), np.sin(att[:, 1])
    cp, sp = np.cos(att[:, 2]), np.sin(att[:, 2])
    return np.column_stack([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct])


def body_rates_to_euler_rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """(φ̇, θ̇, ψ̇) from FRD body rates (p, q, r) for 3-2-1 angles (singular at θ = ±90°)."""
    sf, cf = math.sin(euler[0]), math.cos(euler[0])
    ct = math.cos(euler[1])
    tt = math.tan(euler[1])
    p, q, r = omega
    a = q * sf + r * cf
    return np.array([p + a * tt, q * cf - r * sf, a / ct])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b for (..., 3) arrays."""
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


# --- cable law (SPEC §2.2) ------------------------------------------------------------


def cable_tension(length: np.ndarray, length_rate: np.ndarray, rest_length: float, stiffness: float, damping: float) -> np.ndarray:
    """T = k max(Δl, 0) + c l̇ if (Δl > 0 and l̇ > 0), Δl = l − L0; never negative.

    Args:
        length, length_rate: (N,) cable lengths l, m, and their rates l̇, m/s.
        rest_length, stiffness, damping: L0 (m), k (N/m), c (N·s/m).

    Returns:
        (N,) tension, N (≥ 0 for k, c ≥ 0): slack cables carry nothing, and damping acts
        only while stretched *and* extending.
    """
    length = np.asarray(length, dtype=float)
    length_rate = np.asarray(length_rate, dtype=float)
    stretch = length - rest_length
    taut = stretch > 0.0
    spring = np.where(taut, stiffness * stretch, 0.0)
    damper = np.where(taut & (length_rate > 0.0), damping * length_rate, 0.0)
    return spring + damper


def _skew(v: np.ndarray) -> np.ndarray:
    """[v]× with [v]× w = v × w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def cable_state(p: ReferenceParams, x: np.ndarray) -> dict[str, np.ndarray]:
    """Cable geometry and tension of state x.

    Returns dict with R (3, 3) body → NED; attach (N, 3) NED attachment points, m;
    direction (N, 3) NED unit vectors payload → helicopter; length (N,), m;
    length_rate (N,), m/s; tension (N,), N; force (N, 3) NED, N, on the payload.
    """
    n = p.n
    R = euler_dcm(x[6], x[7], x[8])
    g = p.attachments_body
    # attachment point a_i = p + R g_i and its velocity v + R (ω × g_i) = v + R [ω]× g_i
    attach = x[0:3] + g @ R.T
    attach_vel = x[3:6] + g @ (R @ _skew(x[9:12])).T
    d = x[12 : 12 + 3 * n].reshape(n, 3) - attach
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    u = d / np.maximum(length, 1e-12)[:, None]
    length_rate = np.einsum("ij,ij->i", u, x[12 + 3 * n : 12 + 6 * n].reshape(n, 3) - attach_vel)
    T = cable_tension(length, length_rate, p.cable_length, p.cable_stiffness, p.cable_damping)
    return {"R": R, "attach": attach, "direction": u, "length": length, "length_rate": length_rate, "tension": T, "force": T[:, None] * u}


# --- the right-hand side --------------------------------------------------------------


def derivative(
    p: ReferenceParams,
    x: np.ndarray,
    commands: np.ndarray,
    wind_payload_ned: np.ndarray,
    wind_heli_ned: np.ndarray | None = None,
) -> np.ndarray:
    """ẋ = f(x, u, wind) of the full system.

    Args:
        p: parameters.
        x: (12 + 13N,) state (module docstring).
        commands: (N, 4) rows (φ_cmd, θ_cmd, ψ_cmd, T_cmd), rad and N.
        wind_payload_ned: (3,) wind at the payload, NED, m/s.
        wind_heli_ned: (N, 3) or (3,) wind the helicopters' drag sees, NED, m/s (None = 0).

    Returns:
        (12 + 13N,) time derivative of x.
    """
    n = p.n
    cs = cable_state(p, x)
    R, F = cs["R"], cs["force"]
    vel, euler, omega = x[3:6], x[6:9], x[9:12]
    m, J = p.payload_mass, p.payload_inertia

    # payload: m v̇ = Σ F_i + R F_aero + m g e_D;  moment Σ g_i × (Rᵀ F_i) + M_aero (body)
    force = F.sum(axis=0)
    moment = np.einsum("ijk,ik->j", p._attach_skew, F @ R)
    if p.aero is not None:
        F_b, M_b = p.aero.force_moment_body(R.T @ (vel - wind_payload_ned))
        force = force + R @ F_b
        moment = moment + M_b
    acc = force / m
    acc[2] += p.gravity

    # J ω̇ = M − ω × Jω, diagonal J, written per axis
    wx, wy, wz = omega
    Jx, Jy, Jz = J
    omega_dot = np.array(
        [
            (moment[0] - (Jz - Jy) * wy * wz) / Jx,
            (moment[1] - (Jx - Jz) * wz * wx) / Jy,
            (moment[2] - (Jy - Jx) * wx * wy) / Jz,
        ]
    )

    # helicopters: m_h r̈ = −T_c R_c e_z − ½ρ f_e |v_a| v_a − F_i + m_h g e_D
    hv = x[12 + 3 * n : 12 + 6 * n].reshape(n, 3)
    att = x[12 + 6 * n : 12 + 9 * n].reshape(n, 3)
    att_rate = x[12 + 9 * n : 12 + 12 * n]
    thrust = x[12 + 12 * n : 12 + 13 * n]
    cmd = np.asarray(commands, dtype=float).reshape(n, 4)
    f_heli = -thrust[:, None] * _thrust_axes(att) - F
    if p.heli_drag_area_m2 > 0.0:
        va = hv if wind_heli_ned is None else hv - wind_heli_ned
        speed = np.sqrt(np.einsum("ij,ij->i", va, va))
        f_heli -= (0.5 * p.air_density * p.heli_drag_area_m2) * speed[:, None] * va
    heli_acc = f_heli * (1.0 / p.heli_mass)
    heli_acc[:, 2] += p.gravity
    # command filters: φ̈ = ω²(φ_cmd − φ) − 2ζω φ̇ (θ alike, ψ with ω_ψ); τ Ṫ = T_cmd − T
    att_acc = p._omega2 * (cmd[:, :3] - att) - p._two_zeta_omega * att_rate.reshape(n, 3)

    xd = np.empty_like(x)
    xd[0:3] = vel
    xd[3:6] = acc
    xd[6:9] = body_rates_to_euler_rates(euler, omega)
    xd[9:12] = omega_dot
    xd[12 : 12 + 3 * n] = hv.ravel()
    xd[12 + 3 * n : 12 + 6 * n] = heli_acc.ravel()
    xd[12 + 6 * n : 12 + 9 * n] = att_rate
    xd[12 + 9 * n : 12 + 12 * n] = att_acc.ravel()
    xd[12 + 12 * n :] = (cmd[:, 3] - thrust) * (1.0 / p.thrust_tau)
    return xd


# --- integrators ----------------------------------------------------------------------


def rk4_step(p: ReferenceParams, x: np.ndarray, h: float, commands: np.ndarray, wind_payload_ned: np.ndarray, wind_heli_ned: np.ndarray | None = None) -> np.ndarray:
    """One classical fixed-step RK4 step of length h (commands and wind held)."""
    k1 = derivative(p, x, commands, wind_payload_ned, wind_heli_ned)
    k2 = derivative(p, x + 0.5 * h * k1, commands, wind_payload_ned, wind_heli_ned)
    k3 = derivative(p, x + 0.5 * h * k2, commands, wind_payload_ned, wind_heli_ned)
    k4 = derivative(p, x + h * k3, commands, wind_payload_ned, wind_heli_ned)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_integrate(
    p: ReferenceParams,
    x: np.ndarray,
    duration: float,
    h: float,
    commands: np.ndarray,
    wind_payload_ned: np.ndarray,
    wind_heli_ned: np.ndarray | None = None,
) -> np.ndarray:
    """Advance x by `duration` with fixed RK4 steps of (about) h; duration/h is rounded
    to an integer number of steps (exact when it is one, as for control/physics steps)."""
    steps = max(1, int(round(duration / h)))
    hh = duration / steps
    for _ in range(steps):
        x = rk4_step(p, x, hh, commands, wind_payload_ned, wind_heli_ned)
    return x


def dop853_integrate(
    p: ReferenceParams,
    x: np.ndarray,
    duration: float,
    commands: np.ndarray,
    wind_payload_ned: np.ndarray,
    wind_heli_ned: np.ndarray | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
) -> np.ndarray:
    """Advance x by `duration` with scipy's adaptive DOP853 at tight tolerance.

    The right-hand side has kinks (cable slack/damping gates, aero table cells), so an
    adaptive solver takes many rejected steps near them; fixed-step RK4 at a small step
    is usually faster for the same accuracy.
    """
    from scipy.integrate import solve_ivp

    sol = solve_ivp(
        lambda _t, y: derivative(p, y, commands, wind_payload_ned, wind_heli_ned),
        (0.0, duration),
        x,
        method="DOP853",
        rtol=rtol,
        atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"DOP853 failed: {sol.message}")
    return sol.y[:, -1]


# --- energy ---------------------------------------------------------------------------


def energy_terms(p: ReferenceParams, x: np.ndarray) -> dict[str, float]:
    """Kinetic, elastic and gravitational potential energy of state x, J (altitude = −D).

    The helicopters' command-filter states carry no physical energy (the rotor is
    massless in this model) and are not counted.
    """
    n = p.n
    vel, omega = x[3:6], x[9:12]
    hv = x[12 + 3 * n : 12 + 6 * n].reshape(n, 3)
    hp = x[12 : 12 + 3 * n].reshape(n, 3)
    stretch = np.maximum(cable_state(p, x)["length"] - p.cable_length, 0.0)
    return {
        "kinetic": 0.5 * p.payload_mass * float(vel @ vel) + 0.5 * float(omega @ (p.payload_inertia * omega)) + 0.5 * p.heli_mass * float(np.sum(hv * hv)),
        "elastic": 0.5 * p.cable_stiffness * float(stretch @ stretch),
        "potential": -p.gravity * (p.payload_mass * float(x[2]) + p.heli_mass * float(hp[:, 2].sum())),
    }


def total_energy(p: ReferenceParams, x: np.ndarray) -> float:
    """Kinetic + elastic + gravitational potential energy, J (see `energy_terms`)."""
    return sum(energy_terms(p, x).values())
