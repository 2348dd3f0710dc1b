"""Cable-force allocation (SPEC §3.2): exact wrench, bounds, angle, separation, fallbacks.

Frames: payload body FRD; cables pull the payload upwards, so F_iz < 0.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import qpsolvers

from multilift_mj.constants import CABLE_TENSION_MAX_N, GRAVITY
from multilift_mj.control.allocation import (
    AllocationStatus,
    AllocatorSettings,
    CableForceAllocator,
    predicted_helicopter_positions_body,
    solve_full_qp,
    tension_polyhedron,
)
from multilift_mj.geometry import attachment_points, geometry_matrix

ALPHA_37 = math.radians(37.0)


def hover_wrench(mass_kg: float) -> np.ndarray:
    """(6,) body-frame wrench holding a level payload: the cables carry −m g on the down axis."""
    return np.array([0.0, 0.0, -mass_kg * GRAVITY, 0.0, 0.0, 0.0])


def near_hover_wrenches(mass_kg: float, count: int, rng: np.random.Generator, tilt_deg: float = 5.0) -> list[np.ndarray]:
    """Hover wrenches seen from a payload tilted up to ``tilt_deg``, ±3 % force and ±1 % m g·1 m moment."""
    mg = mass_kg * GRAVITY
    out = []
    for _ in range(count):
        roll, pitch = np.deg2rad(rng.uniform(-tilt_deg, tilt_deg, 2))
        # Gravity-balancing force (NED up, −m g e_D) expressed in the tilted body frame.
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        up_body = -mg * np.array([-sp, sr * cp, cr * cp])
        force = up_body + 0.03 * mg * rng.uniform(-1.0, 1.0, 3)
        moment = 0.01 * mg * rng.uniform(-1.0, 1.0, 3)
        out.append(np.concatenate([force, moment]))
    return out


def cable_angles_deg(forces: np.ndarray) -> np.ndarray:
    """(N,) angle between each cable force and the payload's −z axis."""
    return np.degrees(np.arccos(-forces[:, 2] / np.linalg.norm(forces, axis=1)))


def min_predicted_separation(attachments: np.ndarray, forces: np.ndarray, settings: AllocatorSettings) -> float:
    r = predicted_helicopter_positions_body(attachments, forces, settings.cable_length_m, settings.cable_stiffness_N_per_m)
    return min(float(np.linalg.norm(r[i] - r[j])) for i, j in itertools.combinations(range(len(r)), 2))


def assert_tension_bounds(tensions: np.ndarray, settings: AllocatorSettings) -> None:
    assert np.all(np.isfinite(tensions))
    assert tensions.max() <= settings.tension_max_N, tensions
    assert tensions.min() >= settings.tension_min_N * (1.0 - 1e-9), tensions


# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [3, 4, 6, 8])
@pytest.mark.parametrize("mass_kg", [2000.0, 6500.0])
def test_wrench_is_exact_and_tensions_bounded_near_hover(n: int, mass_kg: float) -> None:
    g = attachment_points(n)
    settings = AllocatorSettings(cable_length_m=65.0 if n >= 6 else 50.0)
    alloc = CableForceAllocator(g, settings)
    G = geometry_matrix(g)
    rng = np.random.default_rng(100 * n + int(mass_kg))
    feasible = 0
    for w in near_hover_wrenches(mass_kg, 60, rng):
        res = alloc.allocate(w, ALPHA_37)
        assert res.forces_body.shape == (n, 3)
        assert np.all(np.isfinite(res.forces_body))
        assert_tension_bounds(res.tensions, settings)
        np.testing.assert_allclose(res.tensions, np.linalg.norm(res.forces_body, axis=1), rtol=1e-12)
        np.testing.assert_allclose(res.wrench_achieved, G @ res.forces_body.ravel(), rtol=0, atol=1e-9 * np.linalg.norm(w))
        if res.feasible:
            feasible += 1
            assert res.status == AllocationStatus.OK
            assert np.linalg.norm(G @ res.forces_body.ravel() - w) <= 1e-9 * np.linalg.norm(w)
    # Three cables at 6500 kg are near capacity; everything else must be all feasible.
    assert feasible >= (40 if (n, mass_kg) == (3, 6500.0) else 60)


def test_tension_polyhedron_is_inside_the_ball_and_tight_near_the_cable() -> None:
    normals, offsets = tension_polyhedron(8, (12.0, 30.0, 55.0, 90.0, 135.0))
    assert normals.shape == (48, 3)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    rng = np.random.default_rng(0)
    u = rng.standard_normal((20000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    proj = u @ normals.T
    # Radial extent of the polyhedron along each direction.
    extent = np.min(np.where(proj > 1e-12, offsets / np.where(proj > 1e-12, proj, 1.0), np.inf), axis=1)
    assert extent.max() <= 1.0 + 1e-12  # inner: |F| ≤ T_max guaranteed
    polar = np.degrees(np.arccos(np.clip(u[:, 0], -1.0, 1.0)))
    assert extent[polar <= 10.0].min() >= 0.993
    assert extent[polar <= 30.0].min() >= 0.97
    assert extent[polar <= 60.0].min() >= 0.91


def test_upper_tension_bound_binds_and_holds() -> None:
    # 10 t on four cables: 30.7 kN each at 37°, beyond capacity; steeper cables fit.
    g = attachment_points(4)
    settings = AllocatorSettings()
    alloc = CableForceAllocator(g, settings)
    w = hover_wrench(10000.0)
    first = alloc.allocate(w, ALPHA_37)
    assert first.iterations > 0  # the unconstrained optimum broke a row: ProxSuite ran
    for _ in range(4):
        res = alloc.allocate(w, ALPHA_37)
    assert res.status == AllocationStatus.OK
    assert res.tensions.max() <= CABLE_TENSION_MAX_N
    assert res.tensions.max() >= 0.98 * CABLE_TENSION_MAX_N  # close to capacity, not far inside
    assert np.linalg.norm(res.wrench_achieved - w) <= 1e-9 * np.linalg.norm(w)
    assert np.all(cable_angles_deg(res.forces_body) < 36.0)


@pytest.mark.parametrize("n", [3, 4, 6, 8])
@pytest.mark.parametrize("alpha_deg", [30.0, 37.0, 39.0])
def test_steady_hover_holds_the_commanded_cable_angle(n: int, alpha_deg: float) -> None:
    # Cables long enough that separation does not bind (at 30° and 50 m, neighbours 45°
    # apart in azimuth, as in the six- and eight-cable layouts, would be 19.6 m apart).
    settings = AllocatorSettings(cable_length_m=80.0 if n >= 6 else 50.0)
    alloc = CableForceAllocator(attachment_points(n), settings)
    for _ in range(5):
        res = alloc.allocate(hover_wrench(2000.0 if n < 6 else 6500.0), math.radians(alpha_deg))
    assert res.feasible
    np.testing.assert_allclose(cable_angles_deg(res.forces_body), alpha_deg, atol=0.5)
    # Every cable spreads outwards, (nearly) along its attachment azimuth.
    g = attachment_points(n)
    radial = np.einsum("ij,ij->i", res.forces_body[:, :2], g[:, :2] / np.linalg.norm(g[:, :2], axis=1)[:, None])
    assert np.all(radial >= 0.99 * np.linalg.norm(res.forces_body[:, :2], axis=1))


@pytest.mark.parametrize(
    ("n", "mass_kg", "cable_length_m", "alpha_deg"),
    [(6, 9500.0, 65.0, 20.0), (4, 6500.0, 28.0, 37.0), (3, 2000.0, 25.0, 30.0)],
)
def test_separation_constraint_binds_and_is_resolved(n: int, mass_kg: float, cable_length_m: float, alpha_deg: float) -> None:
    g = attachment_points(n)
    w = hover_wrench(mass_kg)
    alpha = math.radians(alpha_deg)
    free = AllocatorSettings(cable_length_m=cable_length_m, enforce_separation=False)
    res_free = CableForceAllocator(g, free).allocate(w, alpha)
    assert min_predicted_separation(g, res_free.forces_body, free) < 26.0 - 0.5

    settings = AllocatorSettings(cable_length_m=cable_length_m)
    alloc = CableForceAllocator(g, settings)
    history = [alloc.allocate(w, alpha) for _ in range(10)]
    res = history[-1]
    assert all(r.status == AllocationStatus.OK for r in history)
    assert min_predicted_separation(g, res.forces_body, settings) >= 26.0 - 1e-3
    assert np.linalg.norm(res.wrench_achieved - w) <= 1e-9 * np.linalg.norm(w)
    assert_tension_bounds(res.tensions, settings)


def test_infeasible_lift_falls_back_to_best_wrench_inside_bounds() -> None:
    n = 4
    settings = AllocatorSettings()
    alloc = CableForceAllocator(attachment_points(n), settings)
    w = np.array([0.0, 0.0, -1.2 * n * CABLE_TENSION_MAX_N, 0.0, 0.0, 0.0])  # more than N·T_max
    res = alloc.allocate(w, ALPHA_37)
    assert not res.feasible
    assert res.status == AllocationStatus.LEAST_SQUARES
    assert np.all(np.isfinite(res.forces_body))
    assert_tension_bounds(res.tensions, settings)
    # Least squares inside the bounds: (nearly) every cable at capacity, vertically.
    assert -res.wrench_achieved[2] >= 0.98 * n * CABLE_TENSION_MAX_N
    np.testing.assert_allclose(res.wrench_achieved[[0, 1, 3, 4, 5]], 0.0, atol=1e-3 * n * CABLE_TENSION_MAX_N)
    # While it stays out of reach, the cheap least-squares QP answers first: the main
    # QP (which ProxSuite runs to max_iter before giving up) is not tried again.
    for _ in range(3):
        again = alloc.allocate(w, ALPHA_37)
        assert again.status == AllocationStatus.LEAST_SQUARES
        assert again.iterations < res.iterations / 3
        np.testing.assert_allclose(again.forces_body, res.forces_body, rtol=1e-6, atol=1e-3)
    # A feasible wrench afterwards is exact again.
    w_ok = hover_wrench(2000.0)
    res_ok = [alloc.allocate(w_ok, ALPHA_37) for _ in range(3)][-1]
    assert res_ok.feasible
    assert np.linalg.norm(res_ok.wrench_achieved - w_ok) <= 1e-9 * np.linalg.norm(w_ok)


@pytest.mark.parametrize(
    "wrench",
    [
        np.zeros(6),  # cables cannot push: nothing holds Σ F_z = 0 with every F_iz ≤ −T_min
        np.array([0.0, 0.0, 5e4, 0.0, 0.0, 0.0]),  # pushing the payload down
        np.array([np.nan, 0.0, -2e4, 0.0, 0.0, 0.0]),
        np.array([0.0, np.inf, -2e4, 0.0, 0.0, 0.0]),
    ],
)
def test_impossible_or_invalid_wrenches_give_finite_flagged_answers(wrench: np.ndarray) -> None:
    settings = AllocatorSettings()
    alloc = CableForceAllocator(attachment_points(4), settings)
    res = alloc.allocate(wrench, ALPHA_37)
    assert not res.feasible
    assert res.status != AllocationStatus.OK
    assert np.all(np.isfinite(res.forces_body)) and np.all(np.isfinite(res.wrench_achieved))
    assert_tension_bounds(res.tensions, settings)


def test_invalid_cable_angle_is_flagged_not_raised() -> None:
    alloc = CableForceAllocator(attachment_points(4), AllocatorSettings())
    first = alloc.allocate(hover_wrench(2000.0), ALPHA_37)
    for alpha in (0.0, math.pi / 2, float("nan"), -0.3):
        res = alloc.allocate(hover_wrench(2000.0), alpha)
        assert res.status == AllocationStatus.INVALID_INPUT and not res.feasible
        np.testing.assert_array_equal(res.forces_body, first.forces_body)  # repeats the last answer


def _cross_check_cases() -> list[tuple[int, float, np.ndarray, AllocatorSettings, bool]]:
    """(N, α deg, wrench, settings, whether some constraint is active so ProxSuite must run)."""
    rng = np.random.default_rng(7)
    return [
        (4, 37.0, near_hover_wrenches(6500.0, 1, rng)[0], AllocatorSettings(), False),
        (6, 37.0, near_hover_wrenches(9500.0, 1, rng)[0], AllocatorSettings(cable_length_m=65.0), False),
        (3, 37.0, near_hover_wrenches(2000.0, 1, rng)[0], AllocatorSettings(), False),
        (4, 37.0, hover_wrench(10000.0), AllocatorSettings(), True),  # tension facets
        (6, 20.0, hover_wrench(9500.0), AllocatorSettings(cable_length_m=65.0), True),  # separation
        (8, 37.0, near_hover_wrenches(6500.0, 1, rng)[0], AllocatorSettings(), True),  # separation
    ]


@pytest.mark.parametrize("case", range(len(_cross_check_cases())))
def test_null_space_answer_equals_full_variable_qp(case: int) -> None:
    n, alpha_deg, w, settings, constrained = _cross_check_cases()[case]
    g = attachment_points(n)
    alpha = math.radians(alpha_deg)
    alloc = CableForceAllocator(g, settings)
    # First call: both linearise about the attachment azimuths.
    ref = solve_full_qp(g, w, alpha, settings, solver="proxqp")
    res = alloc.allocate(w, alpha)
    assert res.feasible
    assert (res.iterations > 0) == constrained  # ProxSuite ran exactly when a row is active
    assert np.abs(res.forces_body - ref).max() <= 1e-6 * np.abs(ref).max()
    # Later calls: both linearise about the allocator's previous answer.
    for _ in range(3):
        ref = solve_full_qp(g, w, alpha, settings, solver="proxqp", linearisation_forces=alloc.linearisation_forces_body)
        res = alloc.allocate(w, alpha)
        assert res.feasible
        assert np.abs(res.forces_body - ref).max() <= 1e-6 * np.abs(ref).max()
    # The reference meets its own equality exactly too.
    assert np.linalg.norm(geometry_matrix(g) @ ref.ravel() - w) <= 1e-7 * np.linalg.norm(w)


OTHER_SOLVERS = [s for s in ("quadprog", "clarabel", "osqp", "piqp", "cvxopt", "daqp", "highs") if s in qpsolvers.available_solvers]


@pytest.mark.parametrize("solver", OTHER_SOLVERS or [pytest.param("none", marks=pytest.mark.skip(reason="no QP solver besides proxqp installed"))])
def test_full_qp_agrees_across_solvers(solver: str) -> None:
    for n, alpha_deg, w, settings, _ in _cross_check_cases():
        g = attachment_points(n)
        ref = solve_full_qp(g, w, math.radians(alpha_deg), settings, solver="proxqp")
        other = solve_full_qp(g, w, math.radians(alpha_deg), settings, solver=solver)
        assert np.abs(other - ref).max() <= 1e-6 * np.abs(ref).max()


def test_shortcut_and_proxsuite_every_call_agree() -> None:
    g = attachment_points(4)
    fast = CableForceAllocator(g, AllocatorSettings())
    strict = CableForceAllocator(g, AllocatorSettings(unconstrained_shortcut=False, relinearisation_tol=0.0))
    rng = np.random.default_rng(3)
    for w in near_hover_wrenches(6500.0, 30, rng):
        a, b = fast.allocate(w, ALPHA_37), strict.allocate(w, ALPHA_37)
        assert a.feasible and b.feasible
        # Different linearisation lags (≤ 0.1 % of each force) and solver tolerance only.
        assert np.abs(a.forces_body - b.forces_body).max() <= 2e-3 * np.abs(b.forces_body).max()


def test_active_set_certificate_is_the_qp_optimum() -> None:
    """A binding sequence (10 t on four cables: tension facets active): after one
    ProxSuite solve the remembered active set answers the next calls without ProxSuite
    (iterations 0), equal to ProxSuite-every-call to its tolerance, inside every row."""
    g = attachment_points(4)
    cert = CableForceAllocator(g, AllocatorSettings())
    strict = CableForceAllocator(g, AllocatorSettings(active_set_shortcut=False))
    rng = np.random.default_rng(5)
    w0 = hover_wrench(10000.0)
    certified = 0
    for k in range(40):
        w = w0 * (1.0 + 0.002 * rng.standard_normal(6))
        a, b = cert.allocate(w, ALPHA_37), strict.allocate(w, ALPHA_37)
        assert a.status == b.status == "ok"
        assert b.iterations > 0  # a constraint binds on every call
        certified += a.iterations == 0
        np.testing.assert_allclose(a.forces_body, b.forces_body, rtol=0, atol=1e-5 * CABLE_TENSION_MAX_N)
        F_hat = a.forces_body.reshape(-1) / CABLE_TENSION_MAX_N
        # certified: to round-off; ProxSuite: to its tolerance (eps_abs 1e-9 of T_max)
        assert np.all(cert._R @ F_hat <= cert._rhs + (1e-11 if a.iterations == 0 else 2e-9))
        np.testing.assert_allclose(a.wrench_achieved, w, rtol=0, atol=1e-9 * np.abs(w).max())
    assert certified >= 30


def test_warm_started_identical_calls_repeat_and_reset_reproduces() -> None:
    g = attachment_points(6)
    settings = AllocatorSettings(cable_length_m=65.0)
    w = near_hover_wrenches(9500.0, 1, np.random.default_rng(11))[0]
    alloc = CableForceAllocator(g, settings)
    first_run = [alloc.allocate(w, ALPHA_37).forces_body for _ in range(15)]
    # Converged: the answer no longer changes from call to call.
    np.testing.assert_array_equal(first_run[-1], first_run[-2])
    # reset() forgets the warm start and the linearisation: the same sequence again.
    alloc.reset()
    second_run = [alloc.allocate(w, ALPHA_37).forces_body for _ in range(15)]
    for a, b in zip(first_run, second_run):
        np.testing.assert_array_equal(a, b)
    # A fresh allocator too (no hidden global state).
    fresh = CableForceAllocator(g, settings)
    np.testing.assert_array_equal(fresh.allocate(w, ALPHA_37).forces_body, first_run[0])


def test_three_cables_have_a_three_dimensional_null_space() -> None:
    alloc = CableForceAllocator(attachment_points(3), AllocatorSettings())
    assert alloc._null.shape == (9, 3)
    np.testing.assert_allclose(geometry_matrix(attachment_points(3)) @ alloc._null, 0.0, atol=1e-12)
    np.testing.assert_allclose(alloc._null.T @ alloc._null, np.eye(3), atol=1e-12)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("tension_min_N", 0.0),
        ("tension_min_N", 30000.0),
        ("angle_weight", -1.0),
        ("cable_stiffness_N_per_m", 0.0),
        ("polyhedron_azimuths", 2),
        ("polyhedron_ring_polar_deg", (30.0, 20.0)),
        ("eps_abs", float("nan")),
        ("relinearisation_tol", -1e-3),
    ],
)
def test_bad_settings_name_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        AllocatorSettings(**{field: value})


def test_bad_attachments_raise() -> None:
    with pytest.raises(ValueError, match="shape"):
        CableForceAllocator(np.zeros((2, 3)))
    collinear = np.array([[1.0, 0.0, -1.0], [2.0, 0.0, -1.0], [3.0, 0.0, -1.0]])
    with pytest.raises(ValueError, match="rank"):
        CableForceAllocator(collinear)
