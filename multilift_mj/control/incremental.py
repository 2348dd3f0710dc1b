"""Bottom layer of `control.design = "li2014"`: the study's incremental outer-loop inversion
(Li 2014, eqs 5.6–5.8; SPEC §3.4).

Contract: ``IncrementalInversion.update(ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned,
v_air_ned, psi_cmd, filtered, acc=None) -> HelicopterCommands`` (vectorised over N), the
interface of `HelicopterController.update` plus the two signals an incremental law needs:
the command-filter state and the helicopter acceleration.

Law (per helicopter, NED)::

    [φ_cmd, θ_cmd, T_cmd] = [φ_c, θ_c, T_c] + L⁻¹ C,
    C = K_P ė + K_I e + K_D ë,   e = p_cmd − p, ė = v_cmd − v, ë = a_cmd − a,

with L = ∂f/∂(φ, θ, T) of the thrust force f = −T [cφ sθ cψ + sφ sψ, cφ sθ sψ − sφ cψ, cφ cθ]
at the *filtered* state (φ_c, θ_c, ψ_c, T_c). ψ_cmd (eq 5.9, heading into the direction of
travel) is the caller's, as for the full inversion.

Where the filtered state comes from
-----------------------------------
``filtered`` (N, 4) holds (ψ_c, θ_c, φ_c, T_c), the outputs of the SPEC §2.3 command filters,
in the column order of the run loop's commands. In the MuJoCo model these are *states of
the model*: the rotor's yaw, pitch and roll hinge angles (``qpos[rotor_qpos + 0, 1, 2]``,
which are the NED 3-2-1 Euler angles, see `model`) and the thrust actuator's activation
(``act[thrust_actadr]``, MuJoCo's exact first-order filter). Reading them is what "at the
filtered state" means, and they include the held command noise. Where they are not
available (tests, a reduced model) `CommandFilterModel` integrates the same filters exactly
on the commands.

The acceleration a
------------------
``acc`` (N, 3) NED is the measured helicopter acceleration (in MuJoCo the slide joints'
``qacc`` of the last physics step, through `frames`). Then the law is sensor-based: the
cable force, drag and gravity are in the measurement, not in a model. With ``acc=None`` the
acceleration is predicted from the model instead, a = (f(u_c) − F_cable − ½ρ f_e|v_a|v_a)/m
+ g e_D, with the measured cable force; with K_D = m the law is then one Newton step of the
full inversion of `control.helicopter` (equal to first order in the increment).

Derivation of L (and the two corrections to the printed matrix)
----------------------------------------------------------------
Differentiating f column by column::

    ∂f/∂φ = T [ sφ sθ cψ − cφ sψ,   sφ sθ sψ + cφ cψ,   sφ cθ ]ᵀ
    ∂f/∂θ = T [ −cφ cθ cψ,          −cφ cθ sψ,           cφ sθ ]ᵀ
    ∂f/∂T =   [ −(cφ sθ cψ + sφ sψ), −(cφ sθ sψ − sφ cψ), −cφ cθ ]ᵀ

so L = [∂f/∂φ  ∂f/∂θ  ∂f/∂T] (rows: N, E, D).

What the source prints (Li 2014, ``/work/shared/source/li2014_thesis.txt``, Sec. 5.1.1) and
the reading taken here:

* **eq 5.6** as printed is ``[φ_cmd, θ_cmd, T_cmd] = L⁻¹ C(s) + [φ_c, θ_c, 0]``: the angles are
  incremental, the thrust is not (T_cmd = (L⁻¹C)₃ alone). Read literally that commands zero
  thrust whenever the errors are zero (C = 0 in a steady hover), so a hovering helicopter
  would fall; C (eq 5.8) holds only error terms, no weight or cable-force feed-forward that
  could make (L⁻¹C)₃ the whole thrust. The code takes **T_cmd = T_c + (L⁻¹C)₃**, the
  increment on the filtered thrust, like the two angle rows: the only reading under which
  the printed law hovers, and the one that makes eq 5.6 one Newton step of the inversion
  (above). This is a reading, not what is printed.
* **eq 5.7** as printed carries T_c in *every* entry of the two angle columns (rows 1–3;
  the down row's T_c Sφ Cθ and T_c Cφ Sθ included), as the derivation gives; it is not
  where the printed "0" is (an earlier version of this docstring, written without the
  source, said it was). Row 2, column 1 is printed ``−T_c(−Sφ Sθ Sψ − Cθ Cψ`` (a bracket
  unclosed and Cθ where the derivative has Cφ): the code takes the derivative,
  T(sφ sθ sψ + cφ cψ). Every other entry is the derivative as printed. A test checks L
  against a finite-difference Jacobian of f.

The three columns are mutually orthogonal (in heading axes f' = −T(cφ sθ, −sφ, cφ cθ) and
the columns are T(sφ sθ, cφ, sφ cθ), −T cφ(cθ, 0, −sθ), −(cφ sθ, −sφ, cφ cθ)), with norms T,
T cφ and 1, hence the exact, cheap inverse L⁻¹ = diag(1/T², 1/(T cφ)², 1) Lᵀ, regular for
T > 0 and |φ| < 90°. The thrust in L is floored at ``thrust_floor_N`` and the roll at the
tilt limit, so L⁻¹ stays bounded.

Saturation and anti-windup: the commanded angles are limited to ±max_tilt and the thrust to
[0, thrust_max]; there is no integrator state to wind up: the filter state itself
integrates the increments (in steady state u_cmd = u_c, hence C = 0 and e = 0), and it
cannot move past a limited command.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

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
from multilift_mj.control.helicopter import HelicopterCommands
from multilift_mj.jit import njit

__all__ = [
    "CommandFilterModel",
    "FilterModelState",
    "IncrementalGains",
    "IncrementalInversion",
    "IncrementalState",
    "incremental_commands",
    "incremental_gains",
    "model_acceleration",
    "thrust_force",
    "thrust_jacobian",
]


class IncrementalGains(NamedTuple):
    """Gains of C = K_P ė + K_I e + K_D ë: N/(m/s), N/m, N/(m/s²)."""

    k_p: float
    k_i: float
    k_d: float


def incremental_gains(omega_radps: float, zeta: float = 1.0, mass_kg: float = HELI_MASS_KG, acceleration_gain: float = 1.0) -> IncrementalGains:
    """The gains of the design rule (`control.li2014_design`): K_D = κ m, K_P = 2ζω m, K_I = ω² m.

    With κ = 1 the measured acceleration cancels the filter state in the increment (the
    incremental law then asks the command filters for exactly the force m a_cmd + m(2ζω ė +
    ω² e) plus what the measured acceleration says the cable, drag and gravity take), so the
    closed loop is a critically damped (ζ = 1) position loop at ω behind the command filters.
    κ ≠ 1 scales the inner acceleration loop (κ < 1 slows it by κ for the thrust lag).
    """
    if not (omega_radps > 0.0 and zeta > 0.0 and mass_kg > 0.0 and acceleration_gain > 0.0):
        raise ValueError(f"incremental_gains: omega, zeta, mass and acceleration_gain must be > 0, got {omega_radps}, {zeta}, {mass_kg}, {acceleration_gain}")
    return IncrementalGains(2.0 * zeta * omega_radps * mass_kg, omega_radps**2 * mass_kg, acceleration_gain * mass_kg)


class IncrementalState(NamedTuple):
    """An IncrementalInversion's constants for compiled code (`incremental_commands`)."""

    m: float  # kg, helicopter mass
    k_p: float
    k_i: float
    k_d: float
    max_tilt: float  # rad, limit on the commanded φ and θ
    thrust_floor: float  # N, floor of T_c inside L (L is singular at T = 0)
    thrust_max: float  # N, limit on the commanded thrust (inf: none)
    half_rho_fe: float  # ½ ρ f_e, N/(m/s)², for `model_acceleration`


@njit
def thrust_force(phi: float, theta: float, psi: float, thrust: float) -> np.ndarray:
    """f = −T [cφ sθ cψ + sφ sψ, cφ sθ sψ − sφ cψ, cφ cθ], (3,) NED."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array((-thrust * (cf * st * cp + sf * sp), -thrust * (cf * st * sp - sf * cp), -thrust * cf * ct))


@njit
def thrust_jacobian(phi: float, theta: float, psi: float, thrust: float) -> np.ndarray:
    """L = ∂f/∂(φ, θ, T), (3, 3) (module docstring)."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    L = np.empty((3, 3))
    L[0, 0] = thrust * (sf * st * cp - cf * sp)
    L[1, 0] = thrust * (sf * st * sp + cf * cp)
    L[2, 0] = thrust * sf * ct
    L[0, 1] = -thrust * cf * ct * cp
    L[1, 1] = -thrust * cf * ct * sp
    L[2, 1] = thrust * cf * st
    L[0, 2] = -(cf * st * cp + sf * sp)
    L[1, 2] = -(cf * st * sp - sf * cp)
    L[2, 2] = -cf * ct
    return L


@njit
def model_acceleration(filtered, cable_force_ned, v_air_ned, m, half_rho_fe):
    """Predicted helicopter accelerations (N, 3) NED: (f(u_c) − F_cable − ½ρ f_e|v_a|v_a)/m + g e_D.

    filtered (N, 4) (ψ_c, θ_c, φ_c, T_c); cable_force_ned (N, 3): force of each cable on the
    payload (the helicopter feels −F); v_air_ned (N, 3): helicopter velocity relative to the air.
    """
    n = filtered.shape[0]
    a = np.empty((n, 3))
    for i in range(n):
        f = thrust_force(filtered[i, 2], filtered[i, 1], filtered[i, 0], filtered[i, 3])
        va = math.sqrt(v_air_ned[i, 0] ** 2 + v_air_ned[i, 1] ** 2 + v_air_ned[i, 2] ** 2)
        for j in range(3):
            a[i, j] = (f[j] - cable_force_ned[i, j] - half_rho_fe * va * v_air_ned[i, j]) / m
        a[i, 2] += GRAVITY
    return a


@njit
def incremental_commands(st, ref_pos, ref_vel, ref_acc, pos, vel, acc, filtered):
    """The incremental law (module docstring) → (φ_cmd, θ_cmd, T_cmd), each (N,).

    ref_*, pos, vel, acc (N, 3) NED; filtered (N, 4) (ψ_c, θ_c, φ_c, T_c).
    """
    n = pos.shape[0]
    phi = np.empty(n)
    theta = np.empty(n)
    thrust = np.empty(n)
    lim = st.max_tilt
    for i in range(n):
        psi_c, theta_c, phi_c, t_c = filtered[i, 0], filtered[i, 1], filtered[i, 2], filtered[i, 3]
        # L at the filtered state, with T floored and φ held inside the tilt limit.
        t_l = max(t_c, st.thrust_floor)
        phi_l = min(lim, max(-lim, phi_c))
        L = thrust_jacobian(phi_l, theta_c, psi_c, t_l)
        c0 = st.k_p * (ref_vel[i, 0] - vel[i, 0]) + st.k_i * (ref_pos[i, 0] - pos[i, 0]) + st.k_d * (ref_acc[i, 0] - acc[i, 0])
        c1 = st.k_p * (ref_vel[i, 1] - vel[i, 1]) + st.k_i * (ref_pos[i, 1] - pos[i, 1]) + st.k_d * (ref_acc[i, 1] - acc[i, 1])
        c2 = st.k_p * (ref_vel[i, 2] - vel[i, 2]) + st.k_i * (ref_pos[i, 2] - pos[i, 2]) + st.k_d * (ref_acc[i, 2] - acc[i, 2])
        # L⁻¹ = diag(1/T², 1/(T cφ)², 1) Lᵀ (orthogonal columns).
        n_phi = t_l * t_l
        n_theta = n_phi * math.cos(phi_l) ** 2
        d_phi = (L[0, 0] * c0 + L[1, 0] * c1 + L[2, 0] * c2) / n_phi
        d_theta = (L[0, 1] * c0 + L[1, 1] * c1 + L[2, 1] * c2) / n_theta
        d_t = L[0, 2] * c0 + L[1, 2] * c1 + L[2, 2] * c2
        phi[i] = min(lim, max(-lim, phi_c + d_phi))
        theta[i] = min(lim, max(-lim, theta_c + d_theta))
        thrust[i] = min(st.thrust_max, max(0.0, t_c + d_t))
    return phi, theta, thrust


class IncrementalInversion:
    """The li2014 bottom layer for N helicopters (module docstring).

    gains: `IncrementalGains` (the design rule's: `control.li2014_design.design_gains().incremental`).
    max_tilt_deg: limit on the commanded roll and pitch. thrust_floor_N: floor of the
    filtered thrust inside L (default 0.1 m g). thrust_max_N: limit on the commanded thrust.
    """

    def __init__(
        self,
        n: int,
        gains: IncrementalGains,
        mass_kg: float = HELI_MASS_KG,
        max_tilt_deg: float = 30.0,
        thrust_floor_N: float | None = None,
        thrust_max_N: float = math.inf,
    ) -> None:
        if n < 1:
            raise ValueError(f"IncrementalInversion: n must be >= 1, got {n}")
        if not 0.0 < max_tilt_deg < 90.0:
            raise ValueError(f"IncrementalInversion: max_tilt_deg must be in (0, 90), got {max_tilt_deg}")
        self.n = int(n)
        self.gains = IncrementalGains(*(float(g) for g in gains))
        floor = 0.1 * mass_kg * GRAVITY if thrust_floor_N is None else float(thrust_floor_N)
        self._state = IncrementalState(
            float(mass_kg), self.gains.k_p, self.gains.k_i, self.gains.k_d, math.radians(max_tilt_deg), floor,
            float(thrust_max_N), 0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2,
        )  # fmt: skip

    def kernel_state(self) -> IncrementalState:
        """Constants for compiled code (the law has no state of its own: see the module docstring)."""
        return self._state

    def update(self, ref_pos, ref_vel, ref_acc, pos, vel, cable_force_ned, v_air_ned, psi_cmd, filtered, acc=None) -> HelicopterCommands:
        """All (N, 3) NED except psi_cmd (N,) rad and filtered (N, 4) (ψ_c, θ_c, φ_c, T_c).

        acc (N, 3) NED: measured helicopter acceleration; None: predicted from the filter
        state, the measured cable force and the drag (`model_acceleration`).
        """
        c = np.ascontiguousarray
        filt = c(filtered, dtype=float)
        st = self._state
        if acc is None:
            acc = model_acceleration(filt, c(cable_force_ned, dtype=float), c(v_air_ned, dtype=float), st.m, st.half_rho_fe)
        f = lambda a: c(a, dtype=float)  # noqa: E731
        phi, theta, thrust = incremental_commands(st, f(ref_pos), f(ref_vel), f(ref_acc), f(pos), f(vel), f(acc), filt)
        return HelicopterCommands(phi, theta, np.array(psi_cmd, dtype=float), thrust)


# --------------------------------------------------------------------------------------
# An exact model of the SPEC §2.3 command filters, for when the run loop does not read them
# --------------------------------------------------------------------------------------


class FilterModelState(NamedTuple):
    """A CommandFilterModel's transition matrices and state, for compiled code (`filter_model_step`).

    phi2 (3, 2, 2), gam2 (3, 2): exact ZOH step of the second-order filters of (ψ, θ, φ);
    a_thrust: 1 − e^(−dt/τ_T). x (N, 3, 2): (angle, rate) per filter; thrust (N,).
    """

    phi2: np.ndarray
    gam2: np.ndarray
    a_thrust: float
    x: np.ndarray
    thrust: np.ndarray


@njit
def filter_model_step(fs, cmds):
    """Advance the filters one control step with the commands (N, 4) (ψ, θ, φ, T) held."""
    n = cmds.shape[0]
    for i in range(n):
        for k in range(3):
            y, r = fs.x[i, k, 0], fs.x[i, k, 1]
            u = cmds[i, k]
            fs.x[i, k, 0] = fs.phi2[k, 0, 0] * y + fs.phi2[k, 0, 1] * r + fs.gam2[k, 0] * u
            fs.x[i, k, 1] = fs.phi2[k, 1, 0] * y + fs.phi2[k, 1, 1] * r + fs.gam2[k, 1] * u
        fs.thrust[i] += fs.a_thrust * (cmds[i, 3] - fs.thrust[i])


class CommandFilterModel:
    """The command filters of SPEC §2.3 integrated exactly over a control step dt (commands
    held): φ̈ + 2ζω φ̇ + ω²(φ − φ_cmd) = 0 (ω = 4 rad/s for φ, θ; 1 rad/s for ψ; ζ = 0.9),
    τ_T Ṫ + T − T_cmd = 0. `filtered` (N, 4) is (ψ_c, θ_c, φ_c, T_c), the layout
    `IncrementalInversion.update` reads.
    """

    def __init__(self, n: int, dt: float, initial: np.ndarray | None = None) -> None:
        self.dt = float(dt)
        phi2 = np.empty((3, 2, 2))
        gam2 = np.empty((3, 2))
        for k, om in enumerate((YAW_FILTER_OMEGA, ATTITUDE_FILTER_OMEGA, ATTITUDE_FILTER_OMEGA)):
            aug = np.zeros((3, 3))
            aug[0, 1] = 1.0
            aug[1, 0], aug[1, 1], aug[1, 2] = -om * om, -2.0 * FILTER_ZETA * om, om * om
            e = scipy.linalg.expm(aug * self.dt)
            phi2[k], gam2[k] = e[:2, :2], e[:2, 2]
        self._phi2, self._gam2 = phi2, gam2
        self._a = 1.0 - math.exp(-self.dt / THRUST_TIME_CONSTANT_S)
        self.x = np.zeros((n, 3, 2))
        self.thrust = np.zeros(n)
        if initial is not None:
            self.reset(initial)

    def reset(self, filtered: np.ndarray) -> None:
        """Start at rest at (N, 4) (ψ, θ, φ, T)."""
        v = np.asarray(filtered, dtype=float)
        self.x[:, :, 0] = v[:, :3]
        self.x[:, :, 1] = 0.0
        self.thrust[:] = v[:, 3]

    @property
    def filtered(self) -> np.ndarray:
        """(N, 4) (ψ_c, θ_c, φ_c, T_c), a fresh array."""
        return np.column_stack([self.x[:, :, 0], self.thrust])

    def kernel_state(self) -> FilterModelState:
        return FilterModelState(self._phi2, self._gam2, self._a, self.x, self.thrust)

    def step(self, cmds: np.ndarray) -> np.ndarray:
        """Advance one control step with the commands (N, 4) (ψ, θ, φ, T); returns `filtered`."""
        filter_model_step(self.kernel_state(), np.ascontiguousarray(cmds, dtype=float))
        return self.filtered
