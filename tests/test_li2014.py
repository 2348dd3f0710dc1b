"""`control.design = "li2014"` components (issue 15): incremental inversion, hard-cone
allocation, formation from the measured payload state, gain rule and linear analysis.

Frames: NED inertial, FRD payload body; cable forces act on the payload (F_iz < 0).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from multilift_mj import frames
from multilift_mj.config import ControlConfig
from multilift_mj.constants import GRAVITY, HELI_MASS_KG, MIN_SEPARATION_M, box_inertia
from multilift_mj.control.allocation import AllocatorSettings, predicted_helicopter_positions_body
from multilift_mj.control.cone import ConeAllocator, ConeStatus, cone_allocate
from multilift_mj.control.helicopter import invert_thrust
from multilift_mj.control.incremental import (
    CommandFilterModel,
    IncrementalInversion,
    incremental_gains,
    thrust_force,
    thrust_jacobian,
)
from multilift_mj.control.li2014_design import analyze, bottom_loop, bottom_step_response, design_gains, loop_margins
from multilift_mj.control.li2014_formation import MeasuredFormation
from multilift_mj.control.payload import PayloadController, PayloadState
from multilift_mj.control.trajectory import DesiredState
from multilift_mj.geometry import attachment_points, geometry_matrix

ALPHA_37 = math.radians(37.0)
E_DOWN = np.array([0.0, 0.0, 1.0])


# --------------------------------------------------------------------------------------
# Bottom layer: incremental outer-loop inversion (eqs 5.6–5.8)
# --------------------------------------------------------------------------------------


def test_thrust_jacobian_equals_finite_difference_of_f() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        phi, theta = np.radians(rng.uniform(-40, 40, 2))
        psi = rng.uniform(-math.pi, math.pi)
        T = rng.uniform(5e3, 5e4)
        L = thrust_jacobian(phi, theta, psi, T)
        fd = np.empty((3, 3))
        for k, h in enumerate((1e-6, 1e-6, 1e-3)):
            x = np.array([phi, theta, T])
            xp, xm = x.copy(), x.copy()
            xp[k] += h
            xm[k] -= h
            fd[:, k] = (thrust_force(xp[0], xp[1], psi, xp[2]) - thrust_force(xm[0], xm[1], psi, xm[2])) / (2 * h)
        assert np.allclose(L, fd, rtol=1e-7, atol=1e-6 * T * 1e-3), (L, fd)
        # Row 2, column 1 (the printed typo): ∂f_E/∂φ = T (sφ sθ sψ + cφ cψ); the angle columns carry T.
        assert L[1, 0] == pytest.approx(T * (math.sin(phi) * math.sin(theta) * math.sin(psi) + math.cos(phi) * math.cos(psi)), rel=1e-12)
        # The columns are orthogonal with norms T, T cos φ, 1: L⁻¹ = diag(1/T², 1/(T cφ)², 1) Lᵀ.
        Linv = np.diag([1 / T**2, 1 / (T * math.cos(phi)) ** 2, 1.0]) @ L.T
        assert np.allclose(Linv @ L, np.eye(3), atol=1e-10), np.abs(Linv @ L - np.eye(3)).max()


def _hover_filtered(psi: float, thrust: float, phi: float = 0.0, theta: float = 0.0) -> np.ndarray:
    return np.array([[psi, theta, phi, thrust]])


def test_commanded_acceleration_step_produces_the_predicted_increment() -> None:
    ctrl = IncrementalInversion(1, design_gains().incremental)
    m, k_d = HELI_MASS_KG, ctrl.gains.k_d
    psi, T = math.radians(30.0), 40000.0
    z = np.zeros((1, 3))
    da = np.array([0.5, -0.3, 0.2])
    a0 = np.array([[0.1, 0.2, -0.05]])
    for tilt in ((0.0, 0.0), (math.radians(5.0), math.radians(-3.0))):
        filt = _hover_filtered(psi, T, *tilt)
        out = ctrl.update(z, z, a0 + da, z, z, z, z, np.array([psi]), filt, acc=a0)
        du = np.array([out.phi[0] - tilt[0], out.theta[0] - tilt[1], out.thrust[0] - T])
        L = thrust_jacobian(tilt[0], tilt[1], psi, T)
        # L Δu = K_D Δa exactly; with K_D = m_h the force increment is m_h Δa.
        assert np.allclose(L @ du, k_d * da, rtol=1e-12, atol=1e-9)
        assert k_d == pytest.approx(m)
        # and the thrust force changes by m Δa up to a second-order remainder (halving Δa quarters it).
        rem = []
        for scale in (1.0, 0.5):
            o = ctrl.update(z, z, a0 + scale * da, z, z, z, z, np.array([psi]), filt, acc=a0)
            df = thrust_force(o.phi[0], o.theta[0], psi, o.thrust[0]) - thrust_force(tilt[0], tilt[1], psi, T)
            rem.append(np.linalg.norm(df - m * scale * da))
        assert rem[0] < 0.05 * m * np.linalg.norm(da)
        assert rem[0] / rem[1] == pytest.approx(4.0, rel=0.1)
    # Closed form at level trim: in heading axes Δθ = −m Δa_x'/T, Δφ = m Δa_y'/T, ΔT = −m Δa_z.
    filt = _hover_filtered(psi, T)
    out = ctrl.update(z, z, a0 + da, z, z, z, z, np.array([psi]), filt, acc=a0)
    ax = math.cos(psi) * da[0] + math.sin(psi) * da[1]
    ay = -math.sin(psi) * da[0] + math.cos(psi) * da[1]
    assert out.theta[0] == pytest.approx(-m * ax / T, rel=1e-12)
    assert out.phi[0] == pytest.approx(m * ay / T, rel=1e-12)
    assert out.thrust[0] - T == pytest.approx(-m * da[2], rel=1e-12)
    assert out.psi[0] == psi


def test_model_acceleration_makes_the_law_a_newton_step_of_the_full_inversion() -> None:
    """acc=None: a from the filter state, the measured cable force and drag; with K_D = m_h
    the command is the full inversion (`invert_thrust`) of the same PD to first order."""
    rng = np.random.default_rng(4)
    n = 6
    ctrl = IncrementalInversion(n, design_gains().incremental)
    m = HELI_MASS_KG
    kp, kd = ctrl.gains.k_i / m, ctrl.gains.k_p / m  # position and velocity gains per unit mass
    psi = rng.uniform(-math.pi, math.pi, n)
    cable = np.column_stack([rng.normal(0, 2e3, (n, 2)), rng.uniform(4e3, 8e3, n)])
    v_air = rng.normal(0, 5, (n, 3))
    ref_p, pos = rng.normal(0, 0.2, (n, 3)), rng.normal(0, 0.2, (n, 3))
    ref_v, vel = rng.normal(0, 0.2, (n, 3)), rng.normal(0, 0.2, (n, 3))
    ref_a = rng.normal(0, 0.1, (n, 3))
    drag = -0.5 * 1.225 * 1.9 * np.linalg.norm(v_air, axis=1, keepdims=True) * v_air
    f_des = m * (ref_a + kd * (ref_v - vel) + kp * (ref_p - pos)) - m * GRAVITY * E_DOWN + cable - drag
    phi_full, theta_full, t_full = invert_thrust(f_des, psi)
    # Filter state near (but not at) that answer: the increment is small.
    filt = np.column_stack([psi, theta_full + 0.01, phi_full - 0.01, t_full * 1.01])
    out = ctrl.update(ref_p, ref_v, ref_a, pos, vel, cable, v_air, psi, filt)
    assert np.allclose(out.phi, phi_full, atol=2e-4)
    assert np.allclose(out.theta, theta_full, atol=2e-4)
    assert np.allclose(out.thrust, t_full, rtol=2e-4)


def _simulate_helicopter(ctrl: IncrementalInversion, ref: np.ndarray, seconds: float, dt: float = 0.02, sub: int = 20) -> np.ndarray:
    """Free point-mass helicopter with the SPEC §2.3 filters (RK4 at dt/sub), hover start,
    the incremental law every dt with the measured acceleration. Returns positions (K+1, 3)."""
    from multilift_mj.constants import ATTITUDE_FILTER_OMEGA, FILTER_ZETA, THRUST_TIME_CONSTANT_S, YAW_FILTER_OMEGA

    om = np.array([YAW_FILTER_OMEGA, ATTITUDE_FILTER_OMEGA, ATTITUDE_FILTER_OMEGA])
    m = HELI_MASS_KG
    # x = [p(3), v(3), angles ψ θ φ (3), rates (3), T]
    x = np.zeros(13)
    x[12] = m * GRAVITY

    def deriv(x: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        d = np.zeros(13)
        d[0:3] = x[3:6]
        d[3:6] = thrust_force(x[8], x[7], x[6], x[12]) / m + GRAVITY * E_DOWN
        d[6:9] = x[9:12]
        d[9:12] = -2 * FILTER_ZETA * om * x[9:12] - om**2 * (x[6:9] - cmd[:3])
        d[12] = (cmd[3] - x[12]) / THRUST_TIME_CONSTANT_S
        return d

    z = np.zeros((1, 3))
    steps = int(round(seconds / dt))
    out = np.empty((steps + 1, 3))
    out[0] = x[:3]
    h = dt / sub
    for k in range(steps):
        filt = np.array([[x[6], x[7], x[8], x[12]]])
        acc = deriv(x, np.zeros(4))[3:6][None, :]  # the acceleration does not depend on the command
        c = ctrl.update(ref[None, :], z, z, x[None, :3], x[None, 3:6], z, z, np.array([0.0]), filt, acc=acc)
        cmd = np.array([0.0, c.theta[0], c.phi[0], c.thrust[0]])
        for _ in range(sub):
            k1 = deriv(x, cmd)
            k2 = deriv(x + 0.5 * h * k1, cmd)
            k3 = deriv(x + 0.5 * h * k2, cmd)
            k4 = deriv(x + h * k3, cmd)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = x[:3]
    return out


def test_closed_loop_step_response_matches_the_linear_analysis() -> None:
    ctrl = IncrementalInversion(1, design_gains().incremental)
    step = 0.5
    p = _simulate_helicopter(ctrl, np.array([step, 0.0, step]), 15.0)
    n = p.shape[0] - 1
    north = bottom_step_response(ctrl.gains, "horizontal", step, n)
    down = bottom_step_response(ctrl.gains, "vertical", step, n)
    assert np.abs(p[:, 0] - north).max() < 2e-3 * step
    assert np.abs(p[:, 2] - down).max() < 2e-3 * step
    assert abs(p[-1, 0] - step) < 0.02 * step and abs(p[-1, 2] - step) < 0.02 * step


def test_command_filter_model_is_the_exact_filter() -> None:
    """The internal filter model reaches 1 − e^(−t/τ) on the thrust and the second-order
    step response on the angles."""
    fm = CommandFilterModel(1, 0.02, np.array([[0.0, 0.0, 0.0, 0.0]]))
    cmd = np.array([[0.0, 0.1, -0.1, 1000.0]])
    for _ in range(25):  # 0.5 s
        out = fm.step(cmd)
    assert out[0, 3] == pytest.approx(1000.0 * (1 - math.exp(-0.5 / 0.25)), rel=1e-12)
    om, ze, t = 4.0, 0.9, 0.5
    wd = om * math.sqrt(1 - ze**2)
    y = 1 - math.exp(-ze * om * t) * (math.cos(wd * t) + ze / math.sqrt(1 - ze**2) * math.sin(wd * t))
    assert out[0, 1] == pytest.approx(0.1 * y, rel=1e-10)
    assert out[0, 2] == pytest.approx(-0.1 * y, rel=1e-10)


def test_commands_are_limited() -> None:
    ctrl = IncrementalInversion(2, design_gains().incremental, max_tilt_deg=20.0)
    z = np.zeros((2, 3))
    ref = np.array([[500.0, -500.0, 0.0], [0.0, 0.0, -1e5]])
    filt = np.array([[0.0, 0.0, 0.0, 2e4], [0.0, 0.0, 0.0, 2e4]])
    out = ctrl.update(ref, z, z, z, z, z, z, np.zeros(2), filt, acc=z)
    assert np.all(np.abs(out.phi) <= math.radians(20.0) + 1e-15) and np.all(np.abs(out.theta) <= math.radians(20.0) + 1e-15)
    assert np.all(out.thrust >= 0.0)


# --------------------------------------------------------------------------------------
# Gain rule and linear analysis
# --------------------------------------------------------------------------------------


def test_design_rule_gains() -> None:
    g = design_gains()
    assert g.heli_crossover == pytest.approx(4.0 / 3.0)  # 4 rad/s filters / 3
    assert g.heli_omega == pytest.approx(4.0 / 3.0 / math.sqrt(2 + math.sqrt(5)))
    assert g.incremental.k_d == pytest.approx(HELI_MASS_KG)
    assert g.incremental == incremental_gains(g.heli_omega, 1.0)
    assert g.payload_crossover == pytest.approx(4.0 / 3.0 / 1.25)
    assert g.pos_omega == pytest.approx(g.heli_omega / 1.25) and g.att_omega == g.pos_omega
    assert g.pos_integral_tau_s == pytest.approx(4.0 / g.pos_omega)
    assert set(g.control_overrides()) <= {f.name for f in dataclasses.fields(ControlConfig)}


def test_margin_tool_on_a_known_loop() -> None:
    """L(s) = 1/(s(0.5 s + 1)) behind a ZOH at 20 ms: crossover 0.910 rad/s, phase margin
    65.5° less the hold's half-step delay (0.5°)."""
    import scipy.signal

    dt = 0.02
    num, den = [1.0], [0.5, 1.0, 0.0]
    A, B, C, D = scipy.signal.tf2ss(num, den)
    Ad, Bd, Cd, _, _ = scipy.signal.cont2discrete((A, B, C, D), dt, method="zoh")
    m = loop_margins(Ad, Bd, -Cd, dt)  # u = −y: negative feedback of L
    wc = math.sqrt((-1 + math.sqrt(2)) / 0.5)
    assert m["crossover_radps"] == pytest.approx(wc, rel=2e-3)
    pm = 180 - 90 - math.degrees(math.atan(0.5 * wc)) - math.degrees(wc * dt / 2)
    assert m["phase_margin_deg"] == pytest.approx(pm, abs=0.1)
    assert m["stable"]


def test_linear_analysis_margins_of_the_rule() -> None:
    """What the rule keeps (control/li2014_design.py): the bottom loop ≥ 12 dB / ≥ 40° through
    the filters, the vertical chain ≥ 12 dB / ≥ 45°, the yaw chain stable with its thin
    ≈ 2.3 dB (2000 kg) – 2.6 dB (6500 kg) of gain margin; and the horizontal reduction's
    known pessimism (unstable in the one-axis model, stable in the 3-D simulation:
    tests/test_li2014_loop.py)."""
    for case in ({}, {"payload_mass_kg": 6500.0, "cable_stiffness_N_per_m": 38604.0, "cable_damping_Ns_per_m": 19009.0}):
        r = analyze(**case)
        for axis, b in r["bottom"].items():
            assert b["stable"], (axis, b)
            assert b["gain_margin_db"] > 12.0 and b["phase_margin_deg"] > 40.0, (axis, b)
            assert b["crossover_radps"] == pytest.approx(4.0 / 3.0, rel=0.1)
        v, yaw = r["chain"]["vertical"], r["chain"]["yaw"]
        assert v["stable"] and v["gain_margin_db"] > 12.0 and v["phase_margin_deg"] > 45.0 and v["lower_gain_margin_db"] > 6.0, v
        assert yaw["stable"] and 2.0 < yaw["gain_margin_db"] < 3.0 and yaw["phase_margin_deg"] > 30.0, yaw
        assert not r["chain"]["horizontal"]["stable"]
    # a payload loop faster than the helicopters' (separation 0.75) loses the yaw chain
    fast_top = analyze(design_gains(bottom_separation=4.0, top_separation=0.75))["chain"]["yaw"]
    assert not fast_top["stable"] and fast_top["gain_margin_db"] < 0.0


def test_analysis_detects_a_loop_too_fast_for_the_filters() -> None:
    fast = design_gains(bottom_separation=0.5)  # crossover 8 rad/s, above the 4 rad/s filters
    assert not bottom_loop(fast.incremental, "horizontal")["stable"]


# --------------------------------------------------------------------------------------
# Top layer: the existing PayloadController in the measured frame is eqs 3.16/3.19
# --------------------------------------------------------------------------------------


def test_top_layer_rotates_the_force_with_the_measured_dcm() -> None:
    g = design_gains()
    cfg = dataclasses.replace(ControlConfig(), **g.control_overrides(), formation_reference="measured")
    pc = PayloadController(2000.0, box_inertia(2000.0), cfg, 0.02)
    z = np.zeros(3)
    des = DesiredState(np.array([1.0, -2.0, -10.0]), np.array([0.5, 0.0, 0.0]), np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.0, 0.3]), z, z)
    euler = np.radians([3.0, -2.0, 20.0])
    R = frames.euler_to_dcm_one(euler)
    st = PayloadState(np.array([0.8, -2.1, -10.2]), np.array([0.4, 0.1, 0.0]), R, euler, np.array([0.01, -0.02, 0.03]))
    cmd = pc.update(des, st)  # R_frame None: the measured DCM
    assert np.allclose(cmd.wrench_body[:3], R.T @ cmd.force_ned, rtol=1e-13, atol=1e-9)
    assert cmd.force_ned[2] < -0.9 * 2000.0 * GRAVITY  # carries the weight


# --------------------------------------------------------------------------------------
# Middle layer: hard cable-angle allocation
# --------------------------------------------------------------------------------------


def _settings(n: int, **kw) -> AllocatorSettings:
    return AllocatorSettings(cable_length_m=65.0 if n == 6 else (80.0 if n >= 8 else 50.0), **kw)


def _wrench_run(mass_kg: float, steps: int, rng: np.random.Generator, dt: float = 0.02, noise: float = 0.002) -> np.ndarray:
    """(steps, 6) body wrenches of a hover in gusts: weight ±5 %, horizontal forces to 5 % m g,
    moments to 1 % m g·1 m, smooth plus white noise of `noise` m g (0.3 of it on moments)."""
    mg = mass_kg * GRAVITY
    t = np.arange(steps) * dt
    w = np.column_stack([
        0.05 * mg * np.sin(0.3 * t), 0.03 * mg * np.cos(0.2 * t), -mg * (1 + 0.05 * np.sin(t)),
        0.01 * mg * np.sin(0.5 * t), 0.01 * mg * np.sin(0.7 * t), 0.005 * mg * np.cos(0.4 * t),
    ])  # fmt: skip
    return w + rng.normal(0, noise * mg, (steps, 6)) * np.array([1, 1, 1, 0.3, 0.3, 0.3])


def _cable_angles(F: np.ndarray) -> np.ndarray:
    return np.arctan2(np.hypot(F[:, 0], F[:, 1]), -F[:, 2])


def _optimal_tensions(g: np.ndarray, w: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """T*: the solution of the three wrench equations that involve tensions alone on the
    cones (equal g_z; see `control.cone`) least in Σ c_i T_i² / max c (c = cos α; the plain
    least-norm solution at a common angle)."""
    c = np.cos(alpha)
    A = np.vstack([c, g[:, 1] * c, g[:, 0] * c])
    gz = g[0, 2]
    b = np.array([-w[2], -(w[3] + gz * w[1]), w[4] - gz * w[0]])
    winv = c.max() / c
    return winv * (A.T @ np.linalg.solve((A * winv) @ A.T, b))


def _min_separation(g: np.ndarray, F: np.ndarray, s: AllocatorSettings) -> float:
    r = predicted_helicopter_positions_body(g, F, s.cable_length_m, s.cable_stiffness_N_per_m)
    return min(float(np.linalg.norm(r[i] - r[j])) for i, j in itertools.combinations(range(len(r)), 2))


@pytest.mark.parametrize("n", [3, 4, 6, 8])
def test_cone_allocation_meets_wrench_angle_and_bounds_along_a_run(n: int) -> None:
    g = attachment_points(n)
    s = _settings(n)
    alloc = ConeAllocator(g, s)
    G = geometry_matrix(g)
    mass = 2000.0 if n <= 4 else 6500.0
    for w in _wrench_run(mass, 300, np.random.default_rng(n)):
        r = alloc.allocate(w, ALPHA_37)
        assert r.status == ConeStatus.OK and r.feasible
        F = r.forces_body
        assert np.abs(G @ F.reshape(-1) - w).max() <= 1e-9 * np.abs(w).max()  # round-off
        theta = _cable_angles(F)
        assert np.degrees(np.abs(theta - ALPHA_37)).max() < 1e-6  # far inside the 0.01° asked
        assert r.angle_residual_deg == pytest.approx(np.degrees(np.abs(theta - ALPHA_37)).max(), abs=1e-12)
        assert np.allclose(r.cable_angles_deg, np.degrees(theta))
        assert np.all(r.tensions <= s.tension_max_N) and np.all(r.tensions >= s.tension_min_N)
        assert _min_separation(g, F, s) >= MIN_SEPARATION_M * (1 - 1e-8)
        assert 1 <= r.iterations <= 6


@pytest.mark.parametrize("n", [4, 6])
def test_cone_tensions_are_the_closed_form_optimum(n: int) -> None:
    """The minimum of Σ T² on the cones is |T*|² (an (N−3)-dimensional family of force sets
    attains it); the allocator's tensions are T* and the selection term costs < 1e-7."""
    g = attachment_points(n)
    alloc = ConeAllocator(g, _settings(n))
    for w in _wrench_run(6500.0, 200, np.random.default_rng(10 + n)):
        r = alloc.allocate(w, ALPHA_37)
        assert r.feasible
        t_star = _optimal_tensions(g, w, np.full(n, ALPHA_37))
        assert np.allclose(r.tensions, t_star, rtol=1e-5)
        assert (r.tensions @ r.tensions - t_star @ t_star) / (t_star @ t_star) < 1e-7


def test_cone_per_cable_angles_carry_equal_tensions_in_hover() -> None:
    """Two rings at their own angles (transport_8heli's layout): the cost weights each
    cable's T² by cos α_i / max cos α, so a level hover loads every cable with the same
    tension W / Σ cos α_i, where plain Σ T² (T ∝ cos α) would load the steep ring
    cos 25.75° / cos 48.25° = 1.35 × the flat one; along a gusty run the tensions are the
    weighted closed form (`_optimal_tensions`)."""
    from multilift_mj.config import load_scenario

    sc = load_scenario("transport_8heli", {"control.design": "li2014"})
    lay = sc.formation_layout()
    g, alpha = lay.attachments, lay.angles_rad
    assert np.ptp(np.degrees(alpha)) > 20.0  # two rings
    mg = sc.payload.mass_kg * GRAVITY
    alloc = ConeAllocator(g, AllocatorSettings(enforce_separation=False))
    r = alloc.allocate(np.array([0.0, 0.0, -mg, 0.0, 0.0, 0.0]), alpha)
    assert r.feasible
    equal = mg / np.cos(alpha).sum()
    assert np.allclose(r.tensions, equal, rtol=1e-6)
    c = np.cos(alpha)
    plain_peak = (c * mg / (c @ c)).max()  # least-norm T of Σ c_i T_i = W alone
    assert plain_peak > 1.12 * equal  # 21.1 kN against 18.8 kN
    wt = c / c.max()
    for w in _wrench_run(sc.payload.mass_kg, 100, np.random.default_rng(8)):
        r = alloc.allocate(w, alpha)
        assert r.feasible
        t_star = _optimal_tensions(g, w, alpha)
        # the selection term (ε = 0.1) trades tension for azimuth in proportion to ε, cost
        # in ε² (measured 1.1e-3 / 3.8e-7 here, 1.1e-4 / 3.9e-9 at ε = 0.01)
        assert np.abs(r.tensions - t_star).max() < 2e-3 * t_star.max()
        assert (wt @ r.tensions**2 - wt @ t_star**2) / (wt @ t_star**2) < 1e-6


def _brute_force(g, w, alpha, t_min, t_max, eps, b0, starts=24, seed=0):
    """Multi-start SLSQP over (T_i, β_i), F_i = T_i (sα cβ, sα sβ, −cα): min Σ w T² (1 + eps sα²|ĥ − b|²),
    w_i = cos α_i / max cos α (the equal-tension weights), subject to G F = w (to 1e-10
    relative) and T in bounds; the best feasible answer."""
    n = g.shape[0]
    G = geometry_matrix(g)
    sa, ca = np.sin(alpha), np.cos(alpha)
    wt = ca / ca.max()
    scale_w = np.abs(w).max()
    t0 = -w[2] / (n * ca.mean())

    def forces(x):
        T, b = x[:n], x[n:]
        return (T[:, None] * np.column_stack([sa * np.cos(b), sa * np.sin(b), -ca])).reshape(-1)

    def cost(x):
        T, b = x[:n], x[n:]
        dev = (np.cos(b) - b0[:, 0]) ** 2 + (np.sin(b) - b0[:, 1]) ** 2
        return float(np.sum(wt * T**2 * (1 + eps * sa**2 * dev))) / t0**2

    def cost_grad(x):
        T, b = x[:n], x[n:]
        dev = (np.cos(b) - b0[:, 0]) ** 2 + (np.sin(b) - b0[:, 1]) ** 2
        ddev = 2 * (np.cos(b) - b0[:, 0]) * -np.sin(b) + 2 * (np.sin(b) - b0[:, 1]) * np.cos(b)
        return np.concatenate([2 * wt * T * (1 + eps * sa**2 * dev), wt * T**2 * eps * sa**2 * ddev]) / t0**2

    def jac(x):
        T, b = x[:n], x[n:]
        J = np.zeros((3 * n, 2 * n))
        for i in range(n):
            J[3 * i : 3 * i + 3, i] = [sa[i] * np.cos(b[i]), sa[i] * np.sin(b[i]), -ca[i]]
            J[3 * i : 3 * i + 3, n + i] = [-T[i] * sa[i] * np.sin(b[i]), T[i] * sa[i] * np.cos(b[i]), 0.0]
        return G @ J / scale_w

    cons = {"type": "eq", "fun": lambda x: (G @ forces(x) - w) / scale_w, "jac": jac}
    rng = np.random.default_rng(seed)
    beta0 = np.arctan2(b0[:, 1], b0[:, 0])
    best = None
    for k in range(starts):
        spread = 0.2 if k < starts // 2 else 1.5
        x0 = np.concatenate([t0 * rng.uniform(0.8, 1.2, n), beta0 + rng.uniform(-spread, spread, n)])
        res = minimize(cost, x0, jac=cost_grad, method="SLSQP", constraints=[cons],
                       bounds=[(t_min, t_max)] * n + [(None, None)] * n, options={"ftol": 1e-15, "maxiter": 1000})  # fmt: skip
        if np.abs(cons["fun"](res.x)).max() < 1e-10 and (best is None or res.fun < best.fun):
            best = res
    assert best is not None
    return forces(best.x).reshape(n, 3), best.fun * t0**2


@pytest.mark.parametrize(
    "n, alpha_deg, t_max",
    [(3, (37, 37, 37), None), (4, (37, 37, 37, 37), None), (4, (35, 37, 39, 36), None), (4, (37, 37, 37, 37), 6600.0)],
)
def test_cone_allocation_matches_a_brute_force_optimum(n, alpha_deg, t_max) -> None:
    g = attachment_points(n)
    s = AllocatorSettings(enforce_separation=False, **({} if t_max is None else {"tension_max_N": t_max}))
    alloc = ConeAllocator(g, s)
    alpha = np.radians(alpha_deg)
    mg = 2000.0 * GRAVITY
    w = np.array([0.03 * mg, -0.02 * mg, -mg, 0.004 * mg, -0.006 * mg, 0.003 * mg])
    r = alloc.allocate(w, alpha)
    assert r.feasible, r.status
    assert r.angle_residual_deg < 0.01
    b0 = g[:, :2] / np.hypot(g[:, 0], g[:, 1])[:, None]
    eps = alloc.cone_settings.azimuth_weight
    F_bf, _ = _brute_force(g, w, alpha, s.tension_min_N, s.tension_max_N, eps, b0)
    # the same optimum of the allocator's cost (unique thanks to the selection term)
    assert np.allclose(r.forces_body, F_bf, rtol=0, atol=1e-4 * mg)
    # and the (weighted) total cable force is the brute-force minimum of eq 5.22 alone
    _, cost0 = _brute_force(g, w, alpha, s.tension_min_N, s.tension_max_N, 0.0, b0, seed=1)
    wt = np.cos(alpha) / np.cos(alpha).max()
    assert (wt @ r.tensions**2 - cost0) / cost0 < 1e-7
    if t_max is not None:
        assert r.tensions.max() == pytest.approx(t_max, rel=1e-6)  # the bound binds


@pytest.mark.slow
def test_cone_allocation_is_the_global_optimum_of_random_cases() -> None:
    """Exhaustive version: random wrenches and per-cable cone angles (30–45°), 64 starts each.
    With angles this far apart the radial selection term costs up to ~6e-7 of Σ T² (ε²-scaled)."""
    rng = np.random.default_rng(11)
    g = attachment_points(4)
    s = AllocatorSettings(enforce_separation=False)
    b0 = g[:, :2] / np.hypot(g[:, 0], g[:, 1])[:, None]
    mg = 2000.0 * GRAVITY
    for _ in range(8):
        alloc = ConeAllocator(g, s)
        alpha = np.radians(rng.uniform(30.0, 45.0, 4))
        w = np.concatenate([rng.uniform(-0.05, 0.05, 2) * mg, [-mg * rng.uniform(0.9, 1.1)], rng.uniform(-0.008, 0.008, 3) * mg])
        r = alloc.allocate(w, alpha)
        assert r.feasible, r.status
        F_bf, _ = _brute_force(g, w, alpha, s.tension_min_N, s.tension_max_N, alloc.cone_settings.azimuth_weight, b0, starts=64, seed=2)
        assert np.allclose(r.forces_body, F_bf, rtol=0, atol=1e-4 * mg)
        _, cost0 = _brute_force(g, w, alpha, s.tension_min_N, s.tension_max_N, 0.0, b0, starts=64, seed=3)
        wt = np.cos(alpha) / np.cos(alpha).max()  # the cost's equal-tension weights (per-cable angles)
        assert -1e-9 < (wt @ r.tensions**2 - cost0) / cost0 < 1e-6


def test_cone_warm_call_with_an_unchanged_wrench_takes_one_iteration() -> None:
    g = attachment_points(4)
    alloc = ConeAllocator(g)
    w = np.array([300.0, -200.0, -2000.0 * GRAVITY, 40.0, -30.0, 20.0])
    first = alloc.allocate(w, ALPHA_37)
    again = alloc.allocate(w, ALPHA_37)
    # within the convergence tolerance of the first answer (its last step ≤ step_tol T_max)
    tol = alloc.cone_settings.step_tol * alloc.settings.tension_max_N
    assert again.iterations == 1 and np.allclose(again.forces_body, first.forces_body, rtol=0, atol=tol)


def test_cone_separation_rows_are_the_soft_allocators_linearisation() -> None:
    """The separation rows (in Δf) equal CableForceAllocator's reference rows mapped through Ñ."""
    try:
        from multilift_mj.control.allocation.constraints import _separation_rows
    except ImportError:  # pragma: no cover - the reference moved
        pytest.skip("allocation reference rows not importable")
    from multilift_mj.control.cone import kernels as cone_mod

    n = 6
    g = attachment_points(n)
    s = AllocatorSettings(cable_length_m=45.0)
    alloc = ConeAllocator(g, s)
    w = np.array([500.0, -300.0, -6500.0 * GRAVITY, 200.0, -100.0, 50.0])
    alloc.allocate(w, ALPHA_37)
    st = alloc.kernel_state()
    cone_mod._begin(st, w)
    cone_mod._linearise(st, 0)
    F0 = st.work.F.reshape(n, 3)
    rows, rhs = _separation_rows(F0, g, s)
    wk = st.work
    for p in range(rows.shape[0]):
        if not wk.row_on[2 * n + p]:
            continue
        assert np.allclose(wk.E[3 * n + p], rows[p] @ st.null, atol=1e-9)
        assert wk.e[3 * n + p] == pytest.approx(rhs[p] - rows[p] @ F0.reshape(-1), abs=1e-9)


def test_cone_allocation_enforces_separation_by_staggering_azimuths() -> None:
    """Six cables of 45 m at 37°: the radial formation puts the 45°-neighbours 20.7 m apart;
    the allocator keeps 26 m (working set / ProxSuite), the cables on their cones, the
    tensions optimal (azimuths are free along the optimal family)."""
    n = 6
    g = attachment_points(n)
    s = AllocatorSettings(cable_length_m=45.0)
    alloc = ConeAllocator(g, s)
    G = geometry_matrix(g)
    radial = _min_separation(g, np.column_stack([np.sin(ALPHA_37) * g[:, :2] / np.hypot(g[:, 0], g[:, 1])[:, None], -np.cos(ALPHA_37) * np.ones(n)]) * 1e4, s)
    assert radial < 22.0
    statuses = []
    for w in _wrench_run(6500.0, 100, np.random.default_rng(7)):
        r = alloc.allocate(w, ALPHA_37)
        statuses.append(r.status)
        assert r.feasible, r.status
        assert np.abs(G @ r.forces_body.reshape(-1) - w).max() <= 1e-9 * np.abs(w).max()
        assert r.angle_residual_deg < 1e-6
        assert _min_separation(g, r.forces_body, s) >= MIN_SEPARATION_M * (1 - 1e-8)
        # With a separation row binding, the radial selection term pulls against it and
        # costs a little tension: within 0.5 % of T* (the ε → 0 optimum).
        t_star = _optimal_tensions(g, w, np.full(n, ALPHA_37))
        assert np.allclose(r.tensions, t_star, rtol=5e-3)
    assert alloc.kernel_state().n_active[0] > 0  # separation rows bind


def test_cone_allocation_falls_back_and_flags_when_the_wrench_is_out_of_reach() -> None:
    g = attachment_points(4)
    alloc = ConeAllocator(g, AllocatorSettings())
    G = geometry_matrix(g)
    mg = 2000.0 * GRAVITY
    ok = np.array([0.0, 0.0, -mg, 0.0, 0.0, 0.0])
    assert alloc.allocate(ok, ALPHA_37).feasible
    # A horizontal force beyond tan α × weight cannot be made on 37° cones.
    r = alloc.allocate(np.array([1.2 * mg, 0.0, -mg, 0.0, 0.0, 0.0]), ALPHA_37)
    assert not r.feasible and r.status != ConeStatus.OK
    assert np.all(np.isfinite(r.forces_body)) and math.isfinite(r.angle_residual_deg)
    # non-finite input
    bad = alloc.allocate(np.array([np.nan, 0, -mg, 0, 0, 0]), ALPHA_37)
    assert bad.status == ConeStatus.INVALID_INPUT and not bad.feasible and np.all(np.isfinite(bad.forces_body))
    assert alloc.allocate(ok, math.radians(95.0)).status == ConeStatus.INVALID_INPUT
    # and it recovers
    r = alloc.allocate(ok, ALPHA_37)
    assert r.feasible and r.angle_residual_deg < 1e-6
    assert np.abs(G @ r.forces_body.reshape(-1) - ok).max() < 1e-9 * mg


def _snapshot(st) -> dict:
    return {k: v.copy() for k, v in st._asdict().items() if isinstance(v, np.ndarray)}


def _restore(st, snap: dict) -> None:
    for k, v in snap.items():
        getattr(st, k)[...] = v


@pytest.mark.parametrize("length_m", [65.0, 45.0])  # 45 m: separation binds, ProxSuite steps in
def test_cone_kernel_and_allocate_give_identical_numbers(length_m: float) -> None:
    """From the same state, the compiled kernel (here capped at one iteration, so it hands
    off often) followed by `allocate` where it returns False gives bit for bit the answer
    of `allocate` alone: the kernel leaves the state untouched when it hands off."""
    n = 6
    g = attachment_points(n)
    alloc = ConeAllocator(g, AllocatorSettings(cable_length_m=length_m))
    st = alloc.kernel_state()
    capped = st._replace(max_iter=1)
    alpha = np.full(n, ALPHA_37)
    handoffs = 0
    out = np.empty((n, 3))
    run = _wrench_run(6500.0, 61, np.random.default_rng(3))
    alloc.allocate(run[0], ALPHA_37)  # the first call starts from the soft allocator (its own state)
    for w in run[1:]:
        snap = _snapshot(st)
        fa = alloc.allocate(w, ALPHA_37).forces_body
        after = _snapshot(st)
        _restore(st, snap)
        if cone_allocate(capped, w, alpha, out):
            fb = out.copy()
        else:
            handoffs += 1
            fb = alloc.allocate(w, ALPHA_37).forces_body
        assert np.array_equal(fa, fb)
        assert all(np.array_equal(after[k], v) for k, v in _snapshot(st).items() if k not in ("work",))
    assert handoffs > 0


def test_cone_reset_forgets_the_previous_answer() -> None:
    g = attachment_points(4)
    alloc = ConeAllocator(g)
    w = np.array([100.0, -50.0, -2000.0 * GRAVITY, 10.0, 5.0, -3.0])
    first = alloc.allocate(w, ALPHA_37).forces_body
    alloc.allocate(w * 1.05, ALPHA_37)
    alloc.reset()
    assert np.allclose(alloc.allocate(w, ALPHA_37).forces_body, first, rtol=0, atol=1e-6)
    with pytest.raises(ValueError):
        alloc.allocate(np.zeros(5), ALPHA_37)
    with pytest.raises(ValueError):
        alloc.allocate(w, np.full(3, ALPHA_37))


# --------------------------------------------------------------------------------------
# Formation from the measured payload state (eqs 2.18–2.22)
# --------------------------------------------------------------------------------------


def _payload_run(t: np.ndarray):
    """A smooth payload motion: position, velocity (NED), Euler angles and body rates."""
    p = np.column_stack([2.0 * np.sin(0.2 * t), 1.0 - np.cos(0.3 * t), -10.0 - 0.5 * np.sin(0.4 * t)])
    v = np.column_stack([0.4 * np.cos(0.2 * t), 0.3 * np.sin(0.3 * t), -0.2 * np.cos(0.4 * t)])
    eul = np.column_stack([0.03 * np.sin(0.7 * t), 0.02 * np.cos(0.5 * t), 0.2 * np.sin(0.1 * t)])
    eul_d = np.column_stack([0.021 * np.cos(0.7 * t), -0.01 * np.sin(0.5 * t), 0.02 * np.cos(0.1 * t)])
    R = np.array([frames.euler_to_dcm_one(e) for e in eul])
    w = np.array([frames.euler_rates_to_body_rates(e, d) for e, d in zip(eul, eul_d)])
    return p, v, R, w


def test_formation_velocity_is_the_derivative_of_position_up_to_the_swing_term() -> None:
    """Along a run (smooth payload motion, cone-allocated forces of a hover in gusts at 10 ms):
    dr_i/dt = v_i + R l_i u̇_i, the last term being what eq 2.21 leaves out; its size is
    reported (≈ 0.1–1 m/s here: the azimuth changes with which the hard cones make the
    horizontal forces and yaw moments, on 50 m cables)."""
    n, dt, steps = 4, 0.01, 2000
    g = attachment_points(n)
    s = AllocatorSettings()
    alloc = ConeAllocator(g, s)
    rng = np.random.default_rng(5)
    t = np.arange(steps) * dt
    wrench = _wrench_run(2000.0, steps, rng, dt, noise=0.0)
    forces = np.array([alloc.allocate(w, ALPHA_37).forces_body for w in wrench])
    p, v, R, w = _payload_run(t)
    form = MeasuredFormation(g, s.cable_length_m, s.cable_stiffness_N_per_m, dt, stretch_rate_tau_s=0.0)
    z = np.zeros(3)
    r_pos, r_vel, lengths, dirs = [], [], [], []
    for k in range(steps):
        ref = form.update(forces[k], p[k], v[k], R[k], w[k], z, z)
        r_pos.append(ref.pos)
        r_vel.append(ref.vel)
        T = np.linalg.norm(forces[k], axis=1)
        lengths.append(s.cable_length_m + T / s.cable_stiffness_N_per_m)
        dirs.append(forces[k] / T[:, None])
    r_pos, r_vel, lengths, dirs = map(np.array, (r_pos, r_vel, lengths, dirs))
    k = np.arange(2, steps - 1)
    dr = (r_pos[k + 1] - r_pos[k - 1]) / (2 * dt)
    u_dot = (dirs[k + 1] - dirs[k - 1]) / (2 * dt)
    swing = np.einsum("kij,knj->kni", R[k], lengths[k][:, :, None] * u_dot)
    # l̇ is the backward difference of the commanded lengths, the derivative here central:
    # they differ by l̈ dt/2 (below 0.1 mm/s in this run).
    resid = dr - r_vel[k] - swing
    assert np.abs(resid).max() < 5e-4
    size = np.linalg.norm(swing, axis=2)
    assert 0.05 < size.max() < 5.0  # the left-out term is not negligible
    assert np.abs(dr - r_vel[k]).max() == pytest.approx(np.abs(swing).max(), rel=0.05)


def test_formation_is_exact_for_a_rigid_formation() -> None:
    """Constant cable forces (u̇ = l̇ = 0) on a payload rotating at a constant rate: the
    omitted terms vanish, so v_i = dr_i/dt and a_i = dv_i/dt (to the O(dt²) of the check)."""
    n, dt = 4, 1e-3
    g = attachment_points(n)
    s = AllocatorSettings()
    F = ConeAllocator(g, s).allocate(np.array([200.0, -100.0, -2000.0 * GRAVITY, 30.0, -20.0, 10.0]), ALPHA_37).forces_body
    form = MeasuredFormation(g, s.cable_length_m, s.cable_stiffness_N_per_m, dt)
    omega = np.array([0.02, -0.01, 0.05])
    acc = np.array([0.1, 0.0, -0.05])
    R0 = frames.euler_to_dcm_one(np.array([0.02, -0.01, 0.3]))
    W = np.array([[0, -omega[2], omega[1]], [omega[2], 0, -omega[0]], [-omega[1], omega[0], 0]])
    import scipy.linalg

    refs = []
    for k in range(3):
        tk = (k - 1) * dt
        Rk = R0 @ scipy.linalg.expm(W * tk)  # constant body rate
        pk = 0.5 * acc * tk**2
        refs.append(form.update(F, pk, acc * tk, Rk, omega, acc, np.zeros(3)))
    dr = (refs[2].pos - refs[0].pos) / (2 * dt)
    dv = (refs[2].vel - refs[0].vel) / (2 * dt)
    assert np.allclose(dr, refs[1].vel, atol=1e-6)
    assert np.allclose(dv, refs[1].acc, atol=1e-6)
    # positions: |r_i − attachment_i| = l_i along u_i
    r_cg = refs[1].r_cg_body
    T = np.linalg.norm(F, axis=1)
    assert np.allclose(np.linalg.norm(r_cg - g, axis=1), s.cable_length_m + T / s.cable_stiffness_N_per_m)


def test_force_budget_of_the_hover_case() -> None:
    """README (li2014 status): with the rule's payload crossover, the PID holds the 2000 kg
    payload with m ω_p² ≈ 537 N/m, so 1 cm of coherent vertical tracking error by the four
    helicopters (4 × 96.5 N × cos 37° ≈ 308 N) is worth ≈ 0.57 m of payload offset (the
    factor-4 rule before it: 29.5 N/m, 10.4 m)."""
    from multilift_mj.control.li2014_design import analyze

    b = analyze()["force_budget"]
    w = design_gains().pos_omega
    assert b["payload_loop_stiffness_N_per_m"] == pytest.approx(2000.0 * w * w, rel=1e-12)
    assert b["payload_loop_stiffness_N_per_m"] == pytest.approx(537.2, abs=0.1)
    assert b["tension_error_per_cm_of_tracking_N"] == pytest.approx(96.51, rel=1e-9)
    assert b["vertical_force_per_cm_of_tracking_N"] == pytest.approx(4 * 96.51 * math.cos(math.radians(37.0)), rel=1e-12)
    assert b["payload_offset_per_cm_of_tracking_m"] == pytest.approx(0.574, abs=0.001)
    old = analyze(design_gains(bottom_separation=4.0, top_separation=4.0))["force_budget"]
    assert old["payload_offset_per_cm_of_tracking_m"] == pytest.approx(10.45, abs=0.01)
