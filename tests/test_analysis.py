"""Attachment-geometry conditioning and hover controllability (SPEC §7)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from multilift_mj import studies as an
from multilift_mj.constants import ATTACHMENTS_6, GRAVITY
from multilift_mj.geometry import geometry_matrix

G4 = ATTACHMENTS_6[:4]


def hand_condition(a: float, b: float, c: float) -> float:
    """cond G for (±a, ±b, c), derived by hand.

    Σ G_i G_iᵀ = 4 [[I, −[cẑ]×], [[cẑ]×, diag(b²+c², a²+c², a²+b²)]] decouples into
    (F_x, M_y): [[1, c], [c, a²+c²]], (F_y, M_x): [[1, −c], [−c, b²+c²]], F_z: 1 and
    M_z: a²+b². A 2×2 block [[1, ±c], [±c, s²+c²]] has trace 1+s²+c², det s².
    """
    eig = [1.0, a * a + b * b]
    for s in (a, b):
        t = 1.0 + s * s + c * c
        r = math.sqrt(t * t - 4.0 * s * s)
        eig += [(t + r) / 2.0, (t - r) / 2.0]
    return math.sqrt(max(eig) / min(eig))


# --- geometry -----------------------------------------------------------------------


def test_condition_of_square_in_cg_plane_is_sqrt2():
    # (±1, ±1, 0): GGᵀ = 4 diag(1, 1, 1, 1, 1, 2), so cond = √2 exactly.
    assert an.pseudo_inverse_condition(an.symmetric_attachments(1.0, 1.0, 0.0)) == pytest.approx(math.sqrt(2.0), rel=1e-12)


@pytest.mark.parametrize("a, b, c", [(0.5, 0.3, -0.94), (0.4654, 0.4654, -0.94), (2.9, 1.1, -1.295), (0.2, 0.9, 0.4)])
def test_condition_matches_hand_derivation(a, b, c):
    assert an.pseudo_inverse_condition(an.symmetric_attachments(a, b, c)) == pytest.approx(hand_condition(a, b, c), rel=1e-10)


def test_spec_points_condition():
    assert an.pseudo_inverse_condition(G4) == pytest.approx(4.278970067, rel=1e-8)
    assert an.pseudo_inverse_condition(G4) == pytest.approx(np.linalg.cond(geometry_matrix(G4)), rel=1e-10)


@pytest.mark.parametrize("points", [G4, ATTACHMENTS_6, an.symmetric_attachments(1.1, 0.3, -0.7)])
def test_least_norm_map_is_right_inverse_and_pseudo_inverse(points):
    G = geometry_matrix(points)
    P = an.least_norm_map(points)
    assert P.shape == (3 * len(points), 6)
    np.testing.assert_allclose(G @ P, np.eye(6), rtol=0, atol=1e-12)
    np.testing.assert_allclose(P, np.linalg.pinv(G), rtol=0, atol=1e-12)


def test_axis_layout_is_singular():
    assert an.pseudo_inverse_condition(an.symmetric_attachments(0.0, 0.5, -0.94)) == math.inf
    with pytest.raises(ValueError):
        an.symmetric_condition_grid(np.array([0.0, 0.5]), np.array([0.5]), -0.94)


def test_condition_depends_on_length_unit_unless_moments_are_scaled():
    g = an.symmetric_attachments(0.6, 0.4, -0.5)
    ell = 3.0
    assert an.pseudo_inverse_condition(g * ell) != pytest.approx(an.pseudo_inverse_condition(g), rel=1e-3)
    assert an.pseudo_inverse_condition(g * ell, moment_scale_m=ell) == pytest.approx(an.pseudo_inverse_condition(g), rel=1e-12)


def test_grid_agrees_with_single_evaluation():
    gx, gy = np.array([0.3, 0.9, 1.2]), np.array([0.2, 0.94])
    grid = an.symmetric_condition_grid(gx, gy, -0.94)
    for i, x in enumerate(gx):
        for j, y in enumerate(gy):
            assert grid[i, j] == pytest.approx(hand_condition(x, y, -0.94), rel=1e-10)


# --- controllability ----------------------------------------------------------------


def test_cable_direction_convention():
    alpha, beta = np.deg2rad(30.0), np.deg2rad(20.0)
    u = an.cable_directions(alpha, beta)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(-u[:, 2], np.cos(alpha), atol=1e-15)  # α from the payload −z axis
    radial = an.cable_directions(alpha, 0.0)
    az = np.arctan2(G4[:, 1], G4[:, 0])
    np.testing.assert_allclose(np.arctan2(radial[:, 1], radial[:, 0]), az, atol=1e-12)
    # mirror pattern: the horizontal lean is swung by +β, −β, +β, −β
    swing = np.angle(np.exp(1j * (np.arctan2(u[:, 1], u[:, 0]) - az)))
    np.testing.assert_allclose(swing, beta * np.array([1, -1, 1, -1]), atol=1e-12)


@pytest.mark.parametrize("alpha_deg, beta_deg", [(20.0, 0.0), (37.0, 45.0), (60.0, -120.0)])
def test_equal_tensions_trim_hover(alpha_deg, beta_deg):
    m = 2000.0
    w = an.hover_trim_wrench(np.deg2rad(alpha_deg), np.deg2rad(beta_deg), mass_kg=m)
    np.testing.assert_allclose(w, [0, 0, -m * GRAVITY, 0, 0, 0], atol=1e-9 * m * GRAVITY)


def test_tension_det_vanishes_when_cables_lie_along_attachment_vectors():
    alpha_g = float(np.mean(an.attachment_angle()))
    assert np.rad2deg(alpha_g) == pytest.approx(35.0, abs=0.01)  # SPEC §2.1
    u = an.cable_directions(alpha_g, 0.0)
    np.testing.assert_allclose(u, G4 / np.linalg.norm(G4, axis=1, keepdims=True), atol=1e-15)
    np.testing.assert_allclose(np.cross(G4, u), 0.0, atol=1e-15)  # no moment at all
    typical = an.tension_controllability_det(np.deg2rad(37.0), np.deg2rad(45.0))
    assert typical > 100.0
    assert an.tension_controllability_det(alpha_g, 0.0) == 0.0  # rank loss, to round-off


def test_tension_det_clearly_positive_off_the_degenerate_lines():
    alphas = np.deg2rad(np.arange(5.0, 81.0, 5.0))
    betas = np.deg2rad(np.concatenate([np.arange(-170.0, -9.0, 10.0), np.arange(10.0, 171.0, 10.0)]))
    det = np.array([[an.tension_controllability_det(a, b) for b in betas] for a in alphas])
    assert det.min() > 1e-3
    assert np.median(det) > 1e2


def test_radial_lean_is_degenerate_at_every_alpha():
    # β = 0: the alternating tension pattern is self-equilibrated, so the radial
    # configuration along g_i is one point of a degenerate line (documented).
    for alpha in np.deg2rad([15.0, 50.0, 70.0]):
        for beta in (0.0, np.pi):
            u = an.cable_directions(alpha, beta)
            dT = np.array([1.0, -1.0, 1.0, -1.0])
            wrench = np.concatenate([(dT[:, None] * u).sum(0), (dT[:, None] * np.cross(G4, u)).sum(0)])
            np.testing.assert_allclose(wrench, 0.0, atol=1e-14)
            assert an.tension_controllability_det(alpha, beta) == 0.0
    assert an.tension_controllability_det(0.0, 0.3) == 0.0  # vertical cables: no yaw, no horizontal force


def test_tension_det_is_dimensionless():
    a, b = np.deg2rad(37.0), np.deg2rad(-45.0)
    ref = an.tension_controllability_det(a, b, mass_kg=2000.0)
    assert an.tension_controllability_det(a, b, mass_kg=6500.0) == pytest.approx(ref, rel=1e-9)
    # the same payload 3× larger in every length, measured against a 3× longer ℓ
    k, J = 3.0, np.array([1178.1, 1689.9, 1689.9])
    scaled = an.tension_controllability_det(a, b, G4 * k, mass_kg=2000.0, inertia_kg_m2=J * k * k, length_m=1.88 * k)
    unscaled = an.tension_controllability_det(a, b, G4, mass_kg=2000.0, inertia_kg_m2=J, length_m=1.88)
    assert scaled == pytest.approx(unscaled, rel=1e-9)


def test_gravity_coupling_tilts_the_trim_force():
    from scipy.linalg import expm

    from multilift_mj.geometry import skew

    theta = 1e-4 * np.array([1.0, -2.0, 3.0])  # small roll, pitch, yaw (rad)
    up = np.array([0.0, 0.0, -1.0])  # body-fixed trim force / (m g), FRD at level hover
    dv = expm(skew(theta)) @ up - up  # NED acceleration change / g
    A = an.hover_state_matrix(gravity_coupling=True)
    np.testing.assert_allclose(A[3:6, 6:9] @ theta, dv, atol=1e-3 * np.linalg.norm(theta))
    assert not np.any(an.hover_state_matrix(gravity_coupling=False)[3:6, 6:9])


def test_controllable_subspace_dimensions():
    B = an.normalised_input_matrix(G4, 2000.0 * GRAVITY * an.cable_directions(0.6, 0.7), 2000.0,
                                   np.array([1178.1, 1689.9, 1689.9]), 1.88)
    double_integrator = an.controllability_matrix(an.hover_state_matrix(False), B)
    coupled = an.controllability_matrix(an.hover_state_matrix(True), B)
    assert np.linalg.matrix_rank(double_integrator) == 8  # span(B) in positions and velocities
    assert np.linalg.matrix_rank(coupled) == 12  # tilt coupling reaches all 12 states, as for a quadrotor
    assert an.tension_controllability_det(0.6, 0.7, gravity_coupling=True) > 0.0


def test_direction_input_forces_are_derivatives_of_cable_force():
    alpha, beta, m, h = 0.6, 0.3, 2000.0, 1e-6
    T = m * GRAVITY / (4 * np.cos(alpha))
    f = an.direction_input_forces(alpha, beta, G4, m)
    d_alpha = T * (an.cable_directions(alpha + h, beta) - an.cable_directions(alpha - h, beta)) / (2 * h)
    np.testing.assert_allclose(f[:4], d_alpha, atol=1e-6 * T)
    # azimuth derivative, per cable, in the direction its own ψ_i grows
    sign = np.sign(G4[:, 0] * G4[:, 1])[:, None]
    d_beta = T * (an.cable_directions(alpha, beta + h) - an.cable_directions(alpha, beta - h)) / (2 * h)
    np.testing.assert_allclose(f[4:], sign * d_beta, atol=1e-6 * T)


def test_direction_logdet_grows_with_cable_spread():
    alphas = np.deg2rad(np.arange(10.0, 61.0, 2.0))
    logdet = np.array([an.direction_controllability_logdet(a) for a in alphas])
    assert np.all(np.isfinite(logdet))
    assert np.all(np.diff(logdet) > 0.0)
    assert logdet[-1] - logdet[0] > 10.0
    assert an.direction_controllability_logdet(0.0) == -math.inf  # vertical cables: azimuth inputs do nothing


# --- studies ------------------------------------------------------------------------


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_geometry_study_writes_csv_and_plots(tmp_path):
    out = an.geometry_study(tmp_path, n_grid=6, g_z_fractions=np.array([0.0, 0.5]))
    header, rows = read_csv(tmp_path / "geometry.csv")
    assert header == ["container", "g_x", "g_y", "g_z", "cond"]
    assert len(rows) == 2 * 3 * 36  # top face (fraction 1) is always added
    assert {r[0] for r in rows} == {"conex", "iso_20ft"}
    values = np.array([[float(v) for v in r[1:]] for r in rows])
    assert np.all(np.isfinite(values)) and np.all(values[:, 3] >= 1.0)
    for name in ("geometry_min_cond.png", "geometry_map.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("*.tmp"))
    assert out["spec_4_point_cond"] == pytest.approx(4.278970067, rel=1e-8)
    conex = out["containers"]["conex"]["top_face_min"]
    assert conex["min_cond"] <= conex["grid_min_cond"]
    assert conex["min_cond"] == pytest.approx(hand_condition(conex["g_x"], conex["g_y"], -0.94), rel=1e-10)
    assert conex["min_cond"] < out["spec_4_point_cond"]


def test_controllability_study_writes_csvs_and_plots(tmp_path):
    out = an.controllability_study(
        tmp_path,
        alphas_deg=np.array([10.0, 40.0, 70.0]),
        betas_deg=np.array([-90.0, 0.0, 45.0]),
        direction_alphas_deg=np.array([10.0, 30.0, 50.0]),
    )
    header, rows = read_csv(tmp_path / "controllability_tension.csv")
    assert header == ["alpha_deg", "beta_deg", "det"]
    assert len(rows) == 4 * 3  # α_g is added to the α grid
    assert np.all(np.isfinite(np.array(rows, dtype=float)))
    header, rows = read_csv(tmp_path / "controllability_direction.csv")
    assert header == ["alpha_deg", "beta_deg", "logdet"]
    logdet = np.array(rows, dtype=float)[:, 2]
    assert np.all(np.isfinite(logdet)) and np.all(np.diff(logdet) > 0)
    for name in ("controllability_tension.png", "controllability_direction.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out["tension"]["det_cables_along_g"] == 0.0 < out["tension"]["det_max"]
    assert out["direction"]["monotonic_in_alpha"]
