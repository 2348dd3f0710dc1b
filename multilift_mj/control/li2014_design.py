"""Gains of `control.design = "li2014"` from a stated design rule, and the linear analysis
that checks them (issue 15). The source study gives no gains, rates or run lengths; the
published Monte Carlo tables were not used to choose anything here.

Design rule
-----------
1. **Command filters** (SPEC §2.3, fixed): roll/pitch ω_f = 4 rad/s, ζ = 0.9; thrust lag
   τ_T = 0.25 s, i.e. 1/τ_T = 4 rad/s. Their common bandwidth ω_f = 4 rad/s is the ceiling.
2. **Bottom layer** (incremental inversion, `control.incremental`): K_D = m_h (κ = 1: the
   measured acceleration cancels the filter state, so the acceleration loop *is* the command
   filter), K_P = 2ζ_h ω_h m_h, K_I = ω_h² m_h with ζ_h = 1. ω_h is set so that the crossover
   of the position loop without filters, |(2ζω s + ω²)/s²| = 1 at s = jω_c, lies a factor
   ``bottom_separation`` = 3 below ω_f: ω_c = 1.33 rad/s, ω_h = ω_c/√(2ζ² + √(4ζ⁴ + 1))
   = 0.648 rad/s. (The usual factor 3–5 between a loop and the actuator bandwidth; 3 keeps
   ≥ 40° of phase and ≥ 12 dB of gain margin through the filters, `analyze()["bottom"]`.)
3. **Top layer** (payload PID, `control.payload.PayloadController` with the measured frame):
   crossover a factor ``top_separation`` = 1.25 below the helicopters' ω_c: 1.07 rad/s,
   ζ = 1, so ω_p = 1.07/2.058 = 0.518 rad/s for position and attitude alike (both are
   realised by moving the helicopters); integral time τ_i = 4/ω_p (the integrator's corner
   a factor 4 below ω_p costs ≈ 7° of phase at the crossover).

Why the top layer sits so close to the bottom one (no factor-4 separation): the formation
feeds the payload's *commanded* acceleration forward to every helicopter (eq 2.22), so the
helicopters realise the payload loop's commands without their own loop having to be faster;
what they must not be is the only damping of the payload's rocking modes. With the formation
built on the *measured* attitude (eqs 2.18–2.21: every payload rotation moves the helicopter
references on a 50 m lever) the payload's roll and pitch modes on the stiff cables
(1.3–1.6 s periods here) are answered by the helicopters with more than 180° of lag through
their loop and the command filters, which pumps energy into them; only the payload PID's rate
term damps them. Measured in the noiseless 2000 kg hover after a 1 cm antiphase kick of the
helicopters (growth rate of the antiphase vertical error, 1/s; README):

    top_separation        4        2        1.5      1.25     1
    roll  (bottom 3)    +0.078   +0.054   +0.003   −0.048   −0.142
    pitch (bottom 3)    +0.039   −0.010   −0.048   −0.084   −0.144
    roll  (bottom 4)    +0.075   +0.032   −0.005   −0.039   −0.096

and a payload loop faster than the helicopters' (top_separation < 1) loses the yaw chain's
gain margin (`analyze()["chain"]["yaw"]`: −1.1 dB at 0.75) and the payload in yaw within
30–50 s of a transport. 1.25 is the largest separation (the slowest payload loop) at which
both rocking modes decay faster than 0.03/s (a 30 s envelope time constant), and keeps ≈ 2.3 dB of yaw gain margin (thin; stated).
Neither the published Monte Carlo tables nor the transports' published errors entered the
choice (README: the sensitivity of the transports to this factor is reported there).

The linear analysis (`analyze`) then reports, for these gains:

- ``bottom``: the helicopter's outer position loop through the command filters, exact ZOH
  discretisation at the control step, loop broken at the filter input (force units) —
  crossover, phase margin, gain margin, delay margin — for the horizontal axes (attitude
  filter) and the vertical axis (thrust lag), helicopter free;
- ``chain``: the whole li2014 chain per axis (payload PID → allocation → formation from the
  *measured* payload state → incremental inversion → filters → helicopter → cable →
  payload), one cable's share, linearised about hover, loop broken at the payload force
  (or moment) command. Axes: ``vertical`` (cable stretch k cos²α, thrust lag, the l̇ term of
  eq 2.21 through a filtered difference), ``horizontal`` (the hard-cone allocation makes a
  horizontal force by azimuth alone, so the helicopter moves tangentially against the
  pendulum stiffness T/L; attitude filter; eq 2.21 has no rate term for it) and ``yaw`` (the
  same tangential mechanism, effective mass J_z/(N r_g r_h), r_h the helicopters' ring
  radius). The gated cable damping enters as c/2 (its describing-function gain for a
  sinusoidal stretch rate). Roll and pitch are not analysed (their realisation couples
  tensions and azimuths): the rocking kicks above, measured in the 3-D simulation, stand in
  for them (tests/test_li2014.py repeats them).

The ``horizontal`` reduction is pessimistic: at the rule's gains it reports an unstable loop
(phase margin ≈ −19°) where the simulated hover and both transports are stable, because the
cone allocation also makes horizontal force by opposite tension changes (a stretch on
k = 9651 N/m, not a swing against T/L ≈ 120 N/m), which the one-axis model leaves out. It is
reported, not used for the choice; the simulation's horizontal kick is the check.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.linalg

from multilift_mj.constants import (
    ATTITUDE_FILTER_OMEGA,
    FILTER_ZETA,
    GRAVITY,
    HELI_MASS_KG,
    LI2014_BOTTOM_SEPARATION,
    LI2014_TOP_SEPARATION,
    THRUST_TIME_CONSTANT_S,
    box_inertia,
)
from multilift_mj.control.incremental import IncrementalGains, incremental_gains

__all__ = ["Li2014Gains", "analyze", "bottom_loop", "bottom_step_response", "chain_loop", "design_gains", "force_budget", "loop_margins"]

#: The command filters' common bandwidth, rad/s (SPEC §2.3: ω = 4 rad/s, 1/τ_T = 4 rad/s).
FILTER_BANDWIDTH_RADPS = min(ATTITUDE_FILTER_OMEGA, 1.0 / THRUST_TIME_CONSTANT_S)


def pd_crossover_factor(zeta: float) -> float:
    """ω_c/ω of |(2ζω s + ω²)/s²| = 1: √(2ζ² + √(4ζ⁴ + 1)) (2.058 for ζ = 1)."""
    return math.sqrt(2.0 * zeta**2 + math.sqrt(4.0 * zeta**4 + 1.0))


@dataclass(frozen=True)
class Li2014Gains:
    """The li2014 gains and the numbers of the rule that produced them.

    The payload fields carry `config.ControlConfig`'s names (`control_overrides`).
    """

    heli_omega: float  # rad/s, ω_h of the incremental outer loop
    heli_zeta: float
    heli_crossover: float  # rad/s, the rule's target ω_c
    incremental: IncrementalGains
    pos_omega: float
    pos_zeta: float
    pos_integral_tau_s: float
    att_omega: float
    att_zeta: float
    att_integral_tau_s: float
    payload_crossover: float  # rad/s
    rule: str

    def control_overrides(self) -> dict[str, float]:
        """`--set control.KEY=VALUE` pairs for the top layer (ControlConfig names)."""
        keys = ("pos_omega", "pos_zeta", "pos_integral_tau_s", "att_omega", "att_zeta", "att_integral_tau_s")
        return {k: getattr(self, k) for k in keys}


def design_gains(
    bottom_separation: float = LI2014_BOTTOM_SEPARATION,
    top_separation: float = LI2014_TOP_SEPARATION,
    heli_zeta: float = 1.0,
    payload_zeta: float = 1.0,
    integral_factor: float = 4.0,
    heli_mass_kg: float = HELI_MASS_KG,
    filter_bandwidth: float = FILTER_BANDWIDTH_RADPS,
) -> Li2014Gains:
    """The gains of the design rule (module docstring); every argument is a rule parameter."""
    for name, v in (("bottom_separation", bottom_separation), ("top_separation", top_separation), ("heli_zeta", heli_zeta),
                    ("payload_zeta", payload_zeta), ("integral_factor", integral_factor), ("filter_bandwidth", filter_bandwidth)):  # fmt: skip
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"design_gains: {name} must be finite and > 0, got {v}")
    wc_h = filter_bandwidth / bottom_separation
    w_h = wc_h / pd_crossover_factor(heli_zeta)
    wc_p = wc_h / top_separation
    w_p = wc_p / pd_crossover_factor(payload_zeta)
    rule = (f"heli: crossover = filter bandwidth {filter_bandwidth:g} rad/s / {bottom_separation:g}, zeta {heli_zeta:g}, K_D = m_h; "
            f"payload: crossover = heli crossover / {top_separation:g}, zeta {payload_zeta:g}, tau_i = {integral_factor:g}/omega")  # fmt: skip
    return Li2014Gains(
        heli_omega=w_h, heli_zeta=heli_zeta, heli_crossover=wc_h, incremental=incremental_gains(w_h, heli_zeta, heli_mass_kg),
        pos_omega=w_p, pos_zeta=payload_zeta, pos_integral_tau_s=integral_factor / w_p,
        att_omega=w_p, att_zeta=payload_zeta, att_integral_tau_s=integral_factor / w_p,
        payload_crossover=wc_p, rule=rule,
    )  # fmt: skip


# --------------------------------------------------------------------------------------
# Frequency-domain margins of a discrete loop
# --------------------------------------------------------------------------------------


def _discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Φ, Γ) of ẋ = A x + B u."""
    n, m = A.shape[0], B.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n], aug[:n, n:] = A, B
    e = scipy.linalg.expm(aug * dt)
    return e[:n, :n], e[:n, n:]


def loop_margins(A: np.ndarray, B: np.ndarray, C: np.ndarray, dt: float, n_freq: int = 6000) -> dict[str, Any]:
    """Margins of the discrete loop x⁺ = A x + B u, y = C x closed by u = y (single input).

    The loop transfer in the negative-feedback convention is L(z) = −C (zI − A)⁻¹ B. Returns
    the first gain crossover (rad/s) and its phase margin (deg), the delay margin (s), the
    smallest gain margin (dB) at a phase crossover above that crossover (inf if none), a
    lower gain margin (dB, reducing the gain by this much destabilises; None if no phase
    crossover below the crossover) and the closed-loop spectral radius (stable if < 1).
    """
    nyq = math.pi / dt
    w = np.logspace(-4.0, math.log10(0.999 * nyq), n_freq)
    z = np.exp(1j * w * dt)
    n = A.shape[0]
    I = np.eye(n)
    Lw = np.array([-(C @ np.linalg.solve(zk * I - A, B)).item() for zk in z])
    mag = np.abs(Lw)
    phase = np.unwrap(np.angle(Lw))
    # Reference the phase to (−360°, 0] at the lowest frequency.
    phase -= 2.0 * math.pi * math.ceil(phase[0] / (2.0 * math.pi))
    rho = float(np.max(np.abs(np.linalg.eigvals(A + B @ C))))
    out: dict[str, Any] = {"closed_loop_spectral_radius": rho, "stable": rho < 1.0}
    above = mag >= 1.0
    idx = np.flatnonzero(above[:-1] & ~above[1:])
    if idx.size == 0:
        out.update(crossover_radps=None, phase_margin_deg=None, delay_margin_s=None, gain_margin_db=None, lower_gain_margin_db=None)
        return out
    k = int(idx[0])
    t = (0.0 - math.log(mag[k])) / (math.log(mag[k + 1]) - math.log(mag[k]))
    wc = float(w[k] * (w[k + 1] / w[k]) ** t)
    ph_c = float(phase[k] + t * (phase[k + 1] - phase[k]))
    pm = math.degrees(ph_c) + 180.0
    pm = (pm + 180.0) % 360.0 - 180.0
    out["crossover_radps"] = wc
    out["phase_margin_deg"] = pm
    out["delay_margin_s"] = math.radians(pm) / wc if pm > 0 else 0.0
    # Phase crossovers: phase through −180° − 360° m.
    shifted = (phase + math.pi) / (2.0 * math.pi)
    cross = np.flatnonzero(np.floor(shifted[:-1]) != np.floor(shifted[1:]))
    upper, lower = [], []
    for j in cross:
        gm = -20.0 * math.log10(max(0.5 * (mag[j] + mag[j + 1]), 1e-300))
        (upper if w[j] > wc else lower).append(gm)
    out["gain_margin_db"] = float(min(upper)) if upper else math.inf
    # Below the crossover |L| > 1: the gain may be lowered by this much before instability.
    out["lower_gain_margin_db"] = float(-max(lower)) if lower else None
    return out


# --------------------------------------------------------------------------------------
# The helicopter's outer loop, free
# --------------------------------------------------------------------------------------


def _filter_plant(axis: str, mass: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Continuous (A, B) of filter + point mass with state [filter states…, v, p]; input the
    filter command (force along the axis). Returns (A, B, number of filter states)."""
    if axis == "horizontal":
        om, ze = ATTITUDE_FILTER_OMEGA, FILTER_ZETA
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[1, 0], A[1, 1] = -om * om, -2.0 * ze * om
        A[2, 0] = 1.0 / mass
        A[3, 2] = 1.0
        B = np.array([[0.0], [om * om], [0.0], [0.0]])
        return A, B, 2
    if axis == "vertical":
        A = np.zeros((3, 3))
        A[0, 0] = -1.0 / THRUST_TIME_CONSTANT_S
        A[1, 0] = 1.0 / mass
        A[2, 1] = 1.0
        B = np.array([[1.0 / THRUST_TIME_CONSTANT_S], [0.0], [0.0]])
        return A, B, 1
    raise ValueError(f"axis must be 'horizontal' or 'vertical', got {axis!r}")


def bottom_loop(gains: IncrementalGains, axis: str, dt: float = 0.02, mass_kg: float = HELI_MASS_KG) -> dict[str, Any]:
    """Margins of one helicopter's incremental position loop, free, along one axis.

    In force units along the axis (L L⁻¹ = I at the trim): u = f_c + K_D(a_r − a) +
    K_P(v_r − v) + K_I(p_r − p), f_c the filter output, a = f_c/m measured. Loop broken at u.
    """
    A, B, nf = _filter_plant(axis, mass_kg)
    Phi, Gam = _discretise(A, B, dt)
    n = A.shape[0]
    C = np.zeros((1, n))
    C[0, 0] = 1.0 - gains.k_d / mass_kg  # f_c − K_D f_c/m
    C[0, nf] = -gains.k_p
    C[0, nf + 1] = -gains.k_i
    return loop_margins(Phi, Gam, C, dt)


def bottom_step_response(gains: IncrementalGains, axis: str, step_m: float, n_steps: int, dt: float = 0.02, mass_kg: float = HELI_MASS_KG) -> np.ndarray:
    """Positions (n_steps + 1,) of the linear discrete loop of `bottom_loop` after a step of
    the position reference (v_r = a_r = 0), from rest: the prediction the nonlinear
    component is tested against."""
    A, B, nf = _filter_plant(axis, mass_kg)
    Phi, Gam = _discretise(A, B, dt)
    n = A.shape[0]
    K = np.zeros(n)
    K[0] = 1.0 - gains.k_d / mass_kg
    K[nf] = -gains.k_p
    K[nf + 1] = -gains.k_i
    x = np.zeros(n)
    out = np.empty(n_steps + 1)
    out[0] = x[nf + 1]
    for k in range(n_steps):
        u = K @ x + gains.k_i * step_m
        x = Phi @ x + Gam[:, 0] * u
        out[k + 1] = x[nf + 1]
    return out


# --------------------------------------------------------------------------------------
# The li2014 chain, one axis, one cable's share
# --------------------------------------------------------------------------------------


def chain_loop(
    gains: Li2014Gains,
    axis: str,
    share_mass_kg: float,
    axis_stiffness_N_per_m: float,
    axis_damping_Ns_per_m: float,
    pid: tuple[float, float, float],
    dt: float = 0.02,
    rate_filter_tau_s: float = 0.05,
    length_rate_tau_s: float = 0.1,
    with_length_rate: bool = False,
    heli_mass_kg: float = HELI_MASS_KG,
) -> dict[str, Any]:
    """Margins of the li2014 chain along one axis (module docstring), loop broken at the
    payload PID's force command F (per cable, along the axis).

    Coordinates η along the axis: payload share m_s, helicopter m_h, cable force on the
    payload k(η_h − η_p) + c(η̇_h − η̇_p). PID (gains (ω², 2ζω, ω²/τ_i) per unit mass, the
    velocity through the `rate_filter_tau_s` low-pass, integral updated before use as in
    `control.payload`): F = m_s(−K_d v_f − K_p η_p + K_i I). Formation from the measured
    payload: η_ref = η_p + F/k, v_ref = v_p (+ the filtered rate of F/k if
    `with_length_rate`), a_ref = F/m_s. Incremental law with the measured helicopter
    acceleration. The filter is the thrust lag for ``axis="vertical"`` and the attitude
    filter otherwise.
    """
    m_s, m_h, k, c = share_mass_kg, heli_mass_kg, axis_stiffness_N_per_m, axis_damping_Ns_per_m
    kp_p, kd_p, ki_p = pid
    ig = gains.incremental
    # Plant: [η_p, v_p, η_h, v_h, filter states…]
    filt = "vertical" if axis == "vertical" else "horizontal"
    nf = 1 if filt == "vertical" else 2
    npl = 4 + nf
    A = np.zeros((npl, npl))
    A[0, 1] = 1.0
    A[2, 3] = 1.0
    # cable force on payload: k(η_h − η_p) + c(v_h − v_p)
    A[1, 0], A[1, 1], A[1, 2], A[1, 3] = -k / m_s, -c / m_s, k / m_s, c / m_s
    A[3, 0], A[3, 1], A[3, 2], A[3, 3] = k / m_h, c / m_h, -k / m_h, -c / m_h
    A[3, 4] = 1.0 / m_h
    Bp = np.zeros((npl, 1))
    if filt == "vertical":
        A[4, 4] = -1.0 / THRUST_TIME_CONSTANT_S
        Bp[4, 0] = 1.0 / THRUST_TIME_CONSTANT_S
    else:
        om, ze = ATTITUDE_FILTER_OMEGA, FILTER_ZETA
        A[4, 5] = 1.0
        A[5, 4], A[5, 5] = -om * om, -2.0 * ze * om
        Bp[5, 0] = om * om
    Phi, Gam = _discretise(A, Bp, dt)
    # Full state X = [plant (npl), I_old, vf_old, prev_l, rate_l]
    iI, iV, iP, iR = npl, npl + 1, npl + 2, npl + 3
    nx = npl + 4
    ar = 1.0 if rate_filter_tau_s <= 0 else 1.0 - math.exp(-dt / rate_filter_tau_s)
    al = 1.0 if length_rate_tau_s <= 0 else 1.0 - math.exp(-dt / length_rate_tau_s)

    def row(**entries: float) -> np.ndarray:
        r = np.zeros(nx + 1)  # last column: u_F
        for name, v in entries.items():
            r[{"eta_p": 0, "v_p": 1, "eta_h": 2, "v_h": 3, "y": 4, "I": iI, "vf": iV, "prev": iP, "rate": iR, "u": nx}[name]] += v
        return r

    # Updated PID states (functions of X(k)): vf = (1−ar) vf_old + ar v_p; I = I_old − η_p dt.
    vf_new = row(vf=1.0 - ar, v_p=ar)
    I_new = row(I=1.0, eta_p=-dt)
    y_F = m_s * (-kd_p * vf_new - kp_p * row(eta_p=1.0) + ki_p * I_new)
    # Formation: l = u/k; rate = rate_old + al((l − prev_old)/dt − rate_old)
    l_row = row(u=1.0 / k)
    rate_new = row(rate=1.0 - al) + al / dt * (l_row - row(prev=1.0))
    eta_ref = row(eta_p=1.0) + l_row
    v_ref = row(v_p=1.0) + (rate_new if with_length_rate else 0.0)
    a_ref = row(u=1.0 / m_s)
    # Measured helicopter acceleration: (y − k(η_h − η_p) − c(v_h − v_p))/m_h
    a_h = row(y=1.0 / m_h, eta_h=-k / m_h, eta_p=k / m_h, v_h=-c / m_h, v_p=c / m_h)
    u_f = row(y=1.0) + ig.k_d * (a_ref - a_h) + ig.k_p * (v_ref - row(v_h=1.0)) + ig.k_i * (eta_ref - row(eta_h=1.0))
    # X(k+1) = M [X(k); u_F(k)]
    M = np.zeros((nx, nx + 1))
    M[:npl, :npl] = Phi
    M[:npl, :] += Gam @ u_f[None, :]
    M[iI] = I_new
    M[iV] = vf_new
    M[iP] = l_row
    M[iR] = rate_new
    Ax, Bx = M[:, :nx], M[:, nx:]
    return loop_margins(Ax, Bx, y_F[None, :nx], dt)


def analyze(
    gains: Li2014Gains | None = None,
    payload_mass_kg: float = 2000.0,
    n_cables: int = 4,
    cable_angle_deg: float = 37.0,
    cable_length_m: float = 50.0,
    cable_stiffness_N_per_m: float = 9651.0,
    cable_damping_Ns_per_m: float = 5272.1,
    attachment_radius_m: float = 0.6582,
    dt: float = 0.02,
    rate_filter_tau_s: float = 0.05,
    length_rate_tau_s: float = 0.1,
) -> dict[str, Any]:
    """The gains and the margins of the bottom loop and the chain (module docstring).

    Defaults: the hover Monte Carlo case (SPEC §4: 2000 kg, four 50 m cables of d = 6.4 mm,
    E = 15 GPa: k = 9651 N/m, c = 5272.1 N·s/m; α = 37°; control step 20 ms).
    """
    g = design_gains() if gains is None else gains
    alpha = math.radians(cable_angle_deg)
    ca, sa = math.cos(alpha), math.sin(alpha)
    tension = payload_mass_kg * GRAVITY / (n_cables * ca)
    Jz = float(box_inertia(payload_mass_kg)[2])
    ring = cable_length_m * sa + attachment_radius_m
    pos_pid = (g.pos_omega**2, 2.0 * g.pos_zeta * g.pos_omega, g.pos_omega**2 / g.pos_integral_tau_s)
    att_pid = (g.att_omega**2, 2.0 * g.att_zeta * g.att_omega, g.att_omega**2 / g.att_integral_tau_s)
    pendulum = tension / cable_length_m
    common = dict(dt=dt, rate_filter_tau_s=rate_filter_tau_s, length_rate_tau_s=length_rate_tau_s)
    chain = {
        "vertical": chain_loop(g, "vertical", payload_mass_kg / n_cables, cable_stiffness_N_per_m * ca * ca,
                               0.5 * cable_damping_Ns_per_m * ca * ca, pos_pid, with_length_rate=True, **common),
        "horizontal": chain_loop(g, "horizontal", 2.0 * payload_mass_kg / n_cables, pendulum, 0.0, pos_pid, **common),
        "yaw": chain_loop(g, "yaw", Jz / (n_cables * attachment_radius_m * ring), pendulum, 0.0, att_pid, **common),
    }  # fmt: skip
    gd = asdict(g)
    gd["incremental"] = g.incremental._asdict()
    return {
        "gains": gd,
        "case": {
            "payload_mass_kg": payload_mass_kg,
            "n_cables": n_cables,
            "cable_angle_deg": cable_angle_deg,
            "cable_length_m": cable_length_m,
            "cable_stiffness_N_per_m": cable_stiffness_N_per_m,
            "cable_damping_Ns_per_m": cable_damping_Ns_per_m,
            "hover_tension_N": tension,
            "dt_s": dt,
        },
        "bottom": {axis: bottom_loop(g.incremental, axis, dt) for axis in ("horizontal", "vertical")},
        "chain": chain,
        "force_budget": force_budget(g, payload_mass_kg, n_cables, cable_angle_deg, cable_stiffness_N_per_m),
    }


def force_budget(g: Li2014Gains, payload_mass_kg: float, n_cables: int, cable_angle_deg: float, cable_stiffness_N_per_m: float) -> dict[str, float]:
    """What centimetres of helicopter tracking cost in this design (README: li2014 status).

    With the formation around the *measured* payload state nothing passive holds the
    payload: a steady force error is held only by the payload PID, whose stiffness is
    m ω_p² (position loop, N/m). A helicopter that errs by 1 cm along its cable changes
    its tension by k · 1 cm; all N erring together move the payload, in steady state, by
    N k cos α · 1 cm / (m ω_p²) vertically."""
    stiffness = payload_mass_kg * g.pos_omega**2
    per_cm = cable_stiffness_N_per_m * 0.01
    vertical = n_cables * per_cm * math.cos(math.radians(cable_angle_deg))
    return {
        "payload_loop_stiffness_N_per_m": stiffness,
        "tension_error_per_cm_of_tracking_N": per_cm,
        "vertical_force_per_cm_of_tracking_N": vertical,
        "payload_offset_per_cm_of_tracking_m": vertical / stiffness,
    }
