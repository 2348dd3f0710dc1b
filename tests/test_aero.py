"""Container aerodynamics table and helicopter drag (SPEC §2.3, §2.5)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from multilift_mj.constants import (
    AIR_DENSITY,
    CONTAINER_REF_AREA_M2,
    CONTAINER_REF_LENGTH_M,
    HELI_FLAT_PLATE_AREA_M2,
)
from multilift_mj.physics.aero import (
    COLUMNS,
    DEFAULT_TABLE,
    ContainerAero,
    flow_angles,
    generate_table,
    helicopter_drag_ned,
    model_coefficients,
)

A_X = 1.88 * 1.88  # m², face normal to body x
A_Y = A_Z = 2.57 * 1.88  # m²
Q20 = 0.5 * AIR_DENSITY * 20.0**2  # Pa


@pytest.fixture(scope="module")
def aero() -> ContainerAero:
    return ContainerAero.default()


def test_default_table_location() -> None:
    """Package data (it ships in the wheel), found through importlib.resources."""
    assert DEFAULT_TABLE == Path(__file__).resolve().parents[1] / "multilift_mj" / "data" / "aero" / "conex_coefficients.csv"
    assert DEFAULT_TABLE.is_file()


@pytest.mark.parametrize(
    "axis, area",
    [(0, A_X), (1, A_Y), (2, A_Z)],
)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_face_on_drag_at_20_mps(aero: ContainerAero, axis: int, area: float, sign: float) -> None:
    v = np.zeros(3)
    v[axis] = 20.0 * sign
    F, M = aero.force_moment_body(v)
    expected = np.zeros(3)
    expected[axis] = -sign * Q20 * 1.05 * area  # drag opposes the motion through the air
    np.testing.assert_allclose(F, expected, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(M, 0.0, atol=1e-6)


def test_zero_airspeed_gives_zero_load(aero: ContainerAero) -> None:
    F, M = aero.force_moment_body(np.zeros(3))
    assert np.all(F == 0.0) and np.all(M == 0.0)
    F, M = aero.force_moment_body(np.array([1e-12, 0.0, 0.0]))
    assert np.all(np.abs(F) < 1e-20) and np.all(np.abs(M) < 1e-20)


def test_flow_reversal_flips_forces_keeps_moments(aero: ContainerAero) -> None:
    rng = np.random.default_rng(0)
    for v in rng.normal(0.0, 10.0, (200, 3)):
        F, M = aero.force_moment_body(v)
        Fr, Mr = aero.force_moment_body(-v)
        scale = Q20 * CONTAINER_REF_AREA_M2 * (np.dot(v, v) / 400.0)
        np.testing.assert_allclose(Fr, -F, atol=1e-9 * scale)
        # the Munk-type moment is quadratic in the flow direction: even under reversal
        np.testing.assert_allclose(Mr, M, atol=1e-9 * scale)


def _grid_lookup(aero: ContainerAero):
    index_a = {round(a, 6): i for i, a in enumerate(aero.alpha_deg)}
    index_b = {round(b, 6): j for j, b in enumerate(aero.beta_deg)}

    def at(alpha: float, beta: float) -> np.ndarray:
        alpha = (alpha + 180.0) % 360.0 - 180.0
        return aero.coefficients[index_a[round(alpha, 6)], index_b[round(beta, 6)]]

    return at


# parity of (CX, CY, CZ, Cl, Cm, Cn) under each reflection of the box (see multilift_mj/data/aero/README.md)
SYMMETRIES = {
    "v -> -v (beta -> -beta)": (lambda a, b: (a, -b), np.array([1, -1, 1, -1, 1, -1])),
    "w -> -w (alpha -> -alpha)": (lambda a, b: (-a, b), np.array([1, 1, -1, -1, -1, 1])),
    "u -> -u (alpha -> 180 - alpha)": (lambda a, b: (180.0 - a, b), np.array([-1, 1, 1, 1, -1, -1])),
}


@pytest.mark.parametrize("name", list(SYMMETRIES))
def test_table_has_the_box_symmetries(aero: ContainerAero, name: str) -> None:
    mapping, parity = SYMMETRIES[name]
    at = _grid_lookup(aero)
    for alpha in aero.alpha_deg:
        for beta in aero.beta_deg:
            a2, b2 = mapping(alpha, beta)
            np.testing.assert_allclose(at(a2, b2), parity * at(alpha, beta), atol=2e-8, err_msg=f"{alpha}, {beta}")
    assert np.all(aero.coefficients[..., 3] == 0.0)  # Cl ≡ 0


def test_table_is_consistent_where_angles_alias(aero: ContainerAero) -> None:
    c = aero.coefficients
    np.testing.assert_allclose(c[0], c[-1], atol=1e-12)  # alpha = -180 and 180
    np.testing.assert_allclose(c[:, 0] - c[0, 0], 0.0, atol=2e-8)  # beta = -90: same flow for all alpha
    np.testing.assert_allclose(c[:, -1] - c[0, -1], 0.0, atol=2e-8)


def test_model_is_invariant_under_a_90_degree_roll() -> None:
    """Square 1.88 × 1.88 m section: rotating the flow by 90° about x rotates the loads."""
    R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # e_y → e_z, e_z → −e_y
    rng = np.random.default_rng(1)
    v = rng.normal(size=(500, 3))
    c = model_coefficients(*flow_angles(v))
    c_rot = model_coefficients(*flow_angles(v @ R.T))
    np.testing.assert_allclose(c_rot[:, :3], c[:, :3] @ R.T, atol=1e-12)
    np.testing.assert_allclose(c_rot[:, 3:], c[:, 3:] @ R.T, atol=1e-12)


def test_static_moments_turn_the_long_axis_broadside(aero: ContainerAero) -> None:
    q_sl = Q20 * CONTAINER_REF_AREA_M2 * CONTAINER_REF_LENGTH_M
    for beta_deg in (2.0, 10.0, 30.0):
        b = math.radians(beta_deg)
        _, M = aero.force_moment_body(20.0 * np.array([math.cos(b), math.sin(b), 0.0]))
        # β > 0 → nose-left moment; nose left (ψ decreasing) increases β = χ − ψ
        assert M[2] < 0.0
        assert M[2] / q_sl == pytest.approx(-0.10 * math.sin(2 * b), abs=2e-3)
        _, Mneg = aero.force_moment_body(20.0 * np.array([math.cos(b), -math.sin(b), 0.0]))
        assert Mneg[2] == pytest.approx(-M[2], rel=1e-9)
        a = b  # pitch: α > 0 (air from below) → nose-up moment, increasing α = θ − γ
        _, M = aero.force_moment_body(20.0 * np.array([math.cos(a), 0.0, math.sin(a)]))
        assert M[1] > 0.0


def test_yaw_divergence_in_a_free_yaw_simulation(aero: ContainerAero) -> None:
    """Free yaw about z in a steady stream: a small sideslip grows towards broadside."""
    J_z, speed, dt = 1689.9, 15.0, 0.01  # 2000 kg container (SPEC §2.1)
    air_velocity_ned = np.array([speed, 0.0, 0.0])  # container moving north through still air
    psi, r = math.radians(-2.0), 0.0  # nose 2° left of the track: β = +2°
    for _ in range(3000):
        c, s = math.cos(psi), math.sin(psi)
        v_body = np.array([c * air_velocity_ned[0], -s * air_velocity_ned[0], 0.0])
        _, M = aero.force_moment_body(v_body)
        r += M[2] / J_z * dt
        psi += r * dt
    beta = math.degrees(math.atan2(-math.sin(psi), math.cos(psi)))
    assert beta > 45.0  # the quasi-steady model has no damping: it swings to and past broadside


def test_interpolation_exact_at_nodes_and_close_between(aero: ContainerAero) -> None:
    rng = np.random.default_rng(2)
    nodes_a = rng.choice(aero.alpha_deg, 300)
    nodes_b = rng.choice(aero.beta_deg[1:-1], 300)
    speed = 17.0
    q = 0.5 * AIR_DENSITY * speed**2
    scale = np.array([1.0, 1.0, 1.0, CONTAINER_REF_LENGTH_M, CONTAINER_REF_LENGTH_M, CONTAINER_REF_LENGTH_M])
    for a, b in zip(np.radians(nodes_a), np.radians(nodes_b)):
        v = speed * np.array([math.cos(b) * math.cos(a), math.sin(b), math.cos(b) * math.sin(a)])
        F, M = aero.force_moment_body(v)
        expected = q * CONTAINER_REF_AREA_M2 * scale * model_coefficients(a, b)
        np.testing.assert_allclose(np.concatenate([F, M]), expected, atol=1e-8 * q * CONTAINER_REF_AREA_M2 * 2)
    # between nodes: bilinear error ≤ h²/8 (max|f_αα| + max|f_ββ|) = 0.0076/8 · (2.87 + 2.87)
    # ≈ 0.0055 for 5° steps (CY, CZ = −1.435 x|x|, second derivatives ≤ 2·1.435)
    v = rng.normal(size=(2000, 3)) * 12.0
    got = np.array([np.concatenate(aero.force_moment_body(x)) for x in v])
    q = 0.5 * AIR_DENSITY * np.sum(v**2, axis=1, keepdims=True)
    coef = got / (q * CONTAINER_REF_AREA_M2 * scale)
    err = np.abs(coef - model_coefficients(*flow_angles(v)))
    assert err.max() < 6e-3, err.max(axis=0)
    assert err.max() > 1e-5  # it is interpolating, not evaluating the model
    np.testing.assert_allclose(aero.coefficients_at(*np.degrees(flow_angles(v))), coef, atol=1e-10)


def test_shipped_table_is_what_the_generator_writes(tmp_path) -> None:
    """Staleness: regenerate with `python -m multilift_mj.physics.aero` if this fails."""
    fresh = generate_table(tmp_path / "fresh.csv").read_text(encoding="utf-8").splitlines()
    shipped = DEFAULT_TABLE.read_text(encoding="utf-8").splitlines()
    assert len(fresh) == len(shipped), "shipped table is stale: run python -m multilift_mj.physics.aero"
    for new, old in zip(fresh, shipped):
        if new.startswith("#") or new.startswith("alpha"):
            assert new == old, "shipped table header is stale: run python -m multilift_mj.physics.aero"
        else:
            np.testing.assert_allclose(
                np.array(new.split(","), float), np.array(old.split(","), float), rtol=0, atol=2e-8
            )
    assert not list(tmp_path.glob(".*tmp"))  # atomic write left no temp file


def _write_table(path: Path, alphas, betas, rows_filter=None, header=",".join(COLUMNS), shuffle=False) -> Path:
    A, B = np.meshgrid(alphas, betas, indexing="ij")
    coef = model_coefficients(np.radians(A), np.radians(B)).reshape(-1, 6)
    table = np.column_stack([A.ravel(), B.ravel(), coef])
    if rows_filter is not None:
        table = rows_filter(table)
    if shuffle:
        table = table[np.random.default_rng(3).permutation(len(table))]
    lines = ["# a measured table would go here", header] + [",".join(f"{x:.10g}" for x in row) for row in table]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_from_csv_accepts_another_regular_grid_in_any_row_order(tmp_path) -> None:
    path = _write_table(tmp_path / "coarse.csv", np.arange(-180, 181, 10.0), np.arange(-90, 91, 15.0), shuffle=True)
    aero = ContainerAero.from_csv(path)
    assert aero.coefficients.shape == (37, 13, 6)
    a, b = math.radians(40.0), math.radians(-30.0)
    v = 10.0 * np.array([math.cos(b) * math.cos(a), math.sin(b), math.cos(b) * math.sin(a)])
    F, _ = aero.force_moment_body(v)
    np.testing.assert_allclose(F, 0.5 * AIR_DENSITY * 100 * CONTAINER_REF_AREA_M2 * model_coefficients(a, b)[:3])


ALPHAS = np.arange(-180, 181, 10.0)
BETAS = np.arange(-90, 91, 10.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"header": "alpha,beta,CX,CY,CZ,Cl,Cm,Cn"}, "header must be"),
        ({"rows_filter": lambda t: t[1:]}, "incomplete grid"),
        ({"rows_filter": lambda t: np.vstack([t, t[:1]])}, "duplicate row"),
        ({"rows_filter": lambda t: t[np.abs(t[:, 0]) != 180.0]}, r"must span \[-180, 180\]"),
        ({"rows_filter": lambda t: t[t[:, 0] != 20.0]}, "not regular"),
        ({"rows_filter": lambda t: t[:, :7]}, "expected 8 values"),
    ],
)
def test_from_csv_rejects_malformed_tables(tmp_path, kwargs, message) -> None:
    path = _write_table(tmp_path / "bad_table.csv", ALPHAS, BETAS, **kwargs)
    with pytest.raises(ValueError, match=message) as info:
        ContainerAero.from_csv(path)
    assert "bad_table.csv" in str(info.value)


def test_from_csv_rejects_non_numbers(tmp_path) -> None:
    path = _write_table(tmp_path / "nan_table.csv", ALPHAS, BETAS)
    lines = path.read_text().splitlines()  # line 1 comment, line 2 header, line 3 first row
    for bad, message in (("x", "not a number"), ("inf", "non-finite")):
        cells = lines[2].split(",")
        cells[2] = bad
        path.write_text("\n".join(lines[:2] + [",".join(cells)] + lines[3:]) + "\n")
        with pytest.raises(ValueError, match=f"nan_table.csv:3: {message}"):
            ContainerAero.from_csv(path)


def test_helicopter_drag_is_vectorised_quadratic_and_opposes_motion() -> None:
    v = np.array([[10.0, 0.0, 0.0], [0.0, -20.0, 0.0], [3.0, 4.0, 0.0], [0.0, 0.0, 0.0]])
    D = helicopter_drag_ned(v)
    assert D.shape == (4, 3)
    np.testing.assert_allclose(D[0], [-0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2 * 100.0, 0.0, 0.0])
    np.testing.assert_allclose(D[1], [0.0, 0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2 * 400.0, 0.0])
    np.testing.assert_allclose(D[2], -0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2 * 5.0 * np.array([3.0, 4.0, 0.0]))
    assert np.all(D[3] == 0.0)
    np.testing.assert_allclose(helicopter_drag_ned(v[2], rho=1.0, f_e=2.0), -5.0 * v[2])
