"""Mean wind and Dryden turbulence (SPEC §2.4): scales, exact discretisation, statistics.

Statistical tests estimate their standard error from the spread between independent
seeds (each seed is an independent stationary realisation), so correlation inside a
series is accounted for without modelling it. Each test also asserts that its standard
error is small enough to detect the known pitfalls (σ²/π from a 1/Δt white-noise
variance, first-order v/w forms, Euler discretisation at large Δt).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import welch

from multilift_mj.physics import wind
from multilift_mj.physics.wind import (
    DrydenTurbulence,
    WindModel,
    dryden_psd,
    dryden_scales,
    mean_wind_ned,
)
from multilift_mj.studies.wind_spectrum import wind_command

FT = 0.3048
W20 = 15.0  # m/s, the source study's value


def run_series(seed: int, n: int, dt: float, altitude_m: float, airspeed_mps: float) -> np.ndarray:
    """(n, 3) gusts: the stationary reset value, then n − 1 steps."""
    gen = DrydenTurbulence(W20, seed)
    out = np.empty((n, 3))
    out[0] = gen.reset(altitude_m, airspeed_mps)
    for k in range(1, n):
        out[k] = gen.step(dt, altitude_m, airspeed_mps)
    return out


# --- scale lengths and intensities ------------------------------------------------------


def test_scales_at_100_ft_match_reference_values_and_take_metres() -> None:
    sc = dryden_scales(100 * FT, W20)  # 30.48 m must give the 100 ft values
    assert sc.L_u_m / FT == pytest.approx(505.169, abs=1e-3)
    assert sc.L_v_m == sc.L_u_m
    assert sc.L_w_m == pytest.approx(30.48, rel=1e-12)
    assert sc.sigma_w == pytest.approx(0.1 * W20, rel=1e-12)  # W20 is not σ
    assert sc.sigma_u / sc.sigma_w == pytest.approx(1.715849, abs=1e-6)
    assert sc.sigma_v == sc.sigma_u
    # feeding metres to the feet formulas (pitfall) would make 100 m look like 100 ft
    assert dryden_scales(100.0, W20).L_u_m / FT != pytest.approx(505.169, abs=1.0)


def test_scales_at_1000_ft_and_clipping() -> None:
    sc = dryden_scales(1000 * FT, W20)
    assert sc.L_u_m / FT == pytest.approx(1000.0, rel=1e-12)
    assert sc.L_w_m / FT == pytest.approx(1000.0, rel=1e-12)
    assert sc.sigma_u == pytest.approx(sc.sigma_w, rel=1e-12)
    assert dryden_scales(0.0, W20) == dryden_scales(10 * FT, W20)  # h clipped to ≥ 10 ft
    assert dryden_scales(-5.0, W20) == dryden_scales(10 * FT, W20)
    assert dryden_scales(2000 * FT, W20) == dryden_scales(1000 * FT, W20)  # documented hold
    with pytest.raises(ValueError, match="W20"):
        dryden_scales(10.0, -1.0)


def test_psd_integrates_to_variance() -> None:
    sc = dryden_scales(50.0, W20)
    V = 12.0
    # substitute ω = tan(θ)·V/L to integrate over [0, ∞) on a finite grid
    theta = np.linspace(0.0, math.pi / 2, 200001)[:-1]
    for i, (L, sigma) in enumerate([(sc.L_u_m, sc.sigma_u), (sc.L_v_m, sc.sigma_v), (sc.L_w_m, sc.sigma_w)]):
        omega = np.tan(theta) * V / L
        integrand = dryden_psd(omega, sc, V)[i] * (V / L) / np.cos(theta) ** 2
        assert np.trapezoid(integrand, theta) == pytest.approx(sigma**2, rel=1e-4)


# --- realisation and exact discretisation -----------------------------------------------


@pytest.mark.parametrize("a, dt", [(0.003, 0.02), (0.7, 0.3), (2.0, 1.0), (0.05, 1e-5)])
def test_second_order_discretisation_matches_van_loan(a: float, dt: float) -> None:
    """Closed-form e^{AΔt} and Q_d equal Van Loan's matrix-exponential construction."""
    A = np.array([[-a, math.sqrt(2) * a], [0.0, -a]])
    B = np.array([[0.0], [math.sqrt(2 * a)]])
    M = np.zeros((4, 4))
    M[:2, :2], M[:2, 2:], M[2:, 2:] = -A, B @ B.T, A.T
    E = expm(M * dt)
    phi = E[2:, 2:].T
    Q = phi @ E[:2, 2:]
    e, p, l11, l21, l22 = wind._second_order_discrete(a, dt)
    L = np.array([[l11, 0.0], [l21, l22]])
    np.testing.assert_allclose(e * np.array([[1.0, p], [0.0, 1.0]]), phi, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(L @ L.T, Q, rtol=1e-9, atol=1e-300)
    # the scaled state's stationary covariance is invariant: P = Φ P Φᵀ + Q_d
    P = np.array([[1.0, 1 / math.sqrt(2)], [1 / math.sqrt(2), 1.0]])
    np.testing.assert_allclose(phi @ P @ phi.T + Q, P, atol=1e-12)


def test_realisation_has_the_spec_transfer_functions() -> None:
    """Unit-intensity noise through the scaled filter equals √π·H_v(s) of SPEC §2.4."""
    sigma, L, V = 2.0, 80.0, 10.0
    a, T = V / L, L / V
    A = np.array([[-a, math.sqrt(2) * a], [0.0, -a]])
    B = np.array([0.0, math.sqrt(2 * a)])
    C = sigma * np.array([wind._C1, wind._C2])
    for s in (0.01j, 0.1j, 1j, 0.3 + 2j):
        realised = C @ np.linalg.solve(s * np.eye(2) - A, B)
        H_v = sigma * math.sqrt(L / (math.pi * V)) * (1 + math.sqrt(3) * T * s) / (1 + T * s) ** 2
        assert realised == pytest.approx(math.sqrt(math.pi) * H_v, rel=1e-12)
    # first order: √(1 − e^{−2aΔt}) noise on a unit AR(1) is √π·H_u sampled exactly
    gen = DrydenTurbulence(W20, 0)
    gen.reset(100.0, V)
    gen.step(0.1, 100.0, V)
    e_u, g_u = gen._coef[:2]
    assert e_u**2 + g_u**2 == pytest.approx(1.0, abs=1e-15)


# --- statistics -------------------------------------------------------------------------


def _mean_and_se(per_seed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return per_seed.mean(axis=0), per_seed.std(axis=0, ddof=1) / math.sqrt(per_seed.shape[0])


@pytest.mark.parametrize("dt, n_steps", [(0.01, 4000), (1.0, 400)])
def test_variance_is_sigma_squared_for_any_dt(dt: float, n_steps: int) -> None:
    altitude, V = 3.0, 50.0  # h → 10 ft: L_u = 23 m, L_w = 3 m; short correlation times
    sc = dryden_scales(altitude, W20)
    sigma2 = np.array([sc.sigma_u, sc.sigma_v, sc.sigma_w]) ** 2
    per_seed = np.array([np.mean(run_series(seed, n_steps, dt, altitude, V) ** 2, axis=0) for seed in range(100)])
    mean, se = _mean_and_se(per_seed / sigma2)
    assert np.all(se < 0.02), se  # power: σ²/π or Euler errors are ≫ 4 SE
    np.testing.assert_array_less(np.abs(mean - 1.0), 4 * se + 1e-12)


def test_variance_stays_sigma_squared_when_parameters_change_every_step() -> None:
    rng = np.random.default_rng(7)
    dt, n_steps = 0.2, 1000
    ratios = []
    for seed in range(60):
        gen = DrydenTurbulence(W20, seed)
        gen.reset(20.0, 10.0)
        acc = np.zeros(3)
        hs = rng.uniform(3.0, 300.0, n_steps)
        Vs = rng.uniform(5.0, 60.0, n_steps)
        for h, V in zip(hs.tolist(), Vs.tolist()):
            g = gen.step(dt, h, V)
            sc = dryden_scales(h, W20)
            acc += (g / np.array([sc.sigma_u, sc.sigma_v, sc.sigma_w])) ** 2
        ratios.append(acc / n_steps)
    mean, se = _mean_and_se(np.array(ratios))
    assert np.all(se < 0.03), se
    np.testing.assert_array_less(np.abs(mean - 1.0), 4 * se)


def test_stationary_start() -> None:
    """Variance at step 0 (reset) and after one short step equals σ² across seeds."""
    altitude, V, dt = 30.48, 20.0, 0.01
    sc = dryden_scales(altitude, W20)
    sigma2 = np.array([sc.sigma_u, sc.sigma_v, sc.sigma_w]) ** 2
    n = 20000
    first = np.empty((n, 3))
    second = np.empty((n, 3))
    for seed in range(n):
        gen = DrydenTurbulence(W20, 10_000 + seed)
        first[seed] = gen.reset(altitude, V)
        second[seed] = gen.step(dt, altitude, V)
    se = math.sqrt(2.0 / n)  # seeds are independent: Var(x²)/σ⁴ = 2 for a Gaussian
    for sample in (first, second):
        np.testing.assert_array_less(np.abs(np.mean(sample**2, axis=0) / sigma2 - 1.0), 4 * se)


@pytest.fixture(scope="module")
def equal_scale_series() -> tuple[np.ndarray, float, float]:
    """(200, 2000, 3) gusts at 1000 ft (L_u = L_v = L_w = 304.8 m), V = 30.48 m/s, dt = 0.5 s.

    L/V = 10 s = 20 steps; each seed covers 100 correlation times.
    """
    dt, altitude, V = 0.5, 1000 * FT, 1000 * FT / 10.0
    return np.array([run_series(500 + s, 2000, dt, altitude, V) for s in range(200)]), dt, V


def test_autocorrelation_matches_dryden(equal_scale_series) -> None:
    series, dt, V = equal_scale_series
    sc = dryden_scales(1000 * FT, W20)
    T = sc.L_u_m / V
    sigma2 = np.array([sc.sigma_u, sc.sigma_v, sc.sigma_w]) ** 2
    lag1 = int(round(T / dt))

    def rho(lag: int) -> tuple[np.ndarray, np.ndarray]:
        # known zero mean and known σ²: an unbiased estimator, one value per seed
        per_seed = np.mean(series[:, lag:] * series[:, : series.shape[1] - lag], axis=1) / sigma2
        return _mean_and_se(per_seed)

    r1, se1 = rho(lag1)
    r2, se2 = rho(2 * lag1)
    assert np.all(se1 < 0.02) and np.all(se2 < 0.02)
    expected1 = np.array([math.exp(-1.0), 0.5 * math.exp(-1.0), 0.5 * math.exp(-1.0)])
    expected2 = np.array([math.exp(-2.0), 0.0, 0.0])  # v, w cross zero at τ = 2L/V
    np.testing.assert_array_less(np.abs(r1 - expected1), 4 * se1)
    np.testing.assert_array_less(np.abs(r2 - expected2), 4 * se2)


def test_welch_psd_matches_dryden_spectra(equal_scale_series) -> None:
    series, dt, V = equal_scale_series
    sc = dryden_scales(1000 * FT, W20)
    T = sc.L_u_m / V
    f, P = welch(series, fs=1.0 / dt, nperseg=512, axis=1)  # one-sided, (m/s)²/Hz, (seeds, n_f, 3)
    omega = 2 * math.pi * f
    band = (omega >= 1.0 / T) & (omega <= 10.0 / T)  # resolved by the window, far below Nyquist
    assert band.sum() > 30
    # A sampled series has the aliased spectrum Σ_k Φ(ω + k ω_s) (≈ 1 % at the band's top);
    # one-sided in f: P(f) = 2π Φ(2πf).
    omega_s = 2 * math.pi / dt
    theory = sum(2 * math.pi * dryden_psd(np.abs(omega[band] + k * omega_s), sc, V) for k in range(-200, 201))
    ratio_per_seed = P[:, band, :].transpose(0, 2, 1) / theory  # (seeds, 3, n_band)
    ratio, se = _mean_and_se(ratio_per_seed)
    assert np.all(se < 0.05), se.max()
    np.testing.assert_array_less(np.abs(ratio - 1.0), 5 * se)  # every bin, 108 bins in all
    assert np.all(np.abs(ratio.mean(axis=1) - 1.0) < 0.03), ratio.mean(axis=1)


def test_same_seed_same_series_different_seed_different() -> None:
    a = run_series(3, 200, 0.02, 50.0, 15.0)
    b = run_series(3, 200, 0.02, 50.0, 15.0)
    c = run_series(4, 200, 0.02, 50.0, 15.0)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 0.1


def test_airspeed_floor() -> None:
    floor = wind.DEFAULT_AIRSPEED_FLOOR_MPS
    np.testing.assert_array_equal(run_series(1, 50, 0.1, 10.0, 0.0), run_series(1, 50, 0.1, 10.0, floor))
    assert not np.array_equal(run_series(1, 50, 0.1, 10.0, 0.0), run_series(1, 50, 0.1, 10.0, 3 * floor))
    with pytest.raises(ValueError, match="dt"):
        gen = DrydenTurbulence(W20, 0)
        gen.step(0.0, 10.0, 5.0)


# --- mean wind and the wind model -------------------------------------------------------


def test_mean_wind_direction_convention() -> None:
    np.testing.assert_allclose(mean_wind_ned(4.0, 0.0), [-4.0, 0.0, 0.0], atol=1e-12)  # from north
    np.testing.assert_allclose(mean_wind_ned(4.0, 90.0), [0.0, -4.0, 0.0], atol=1e-12)  # from east
    np.testing.assert_allclose(mean_wind_ned(4.0, 180.0), [4.0, 0.0, 0.0], atol=1e-12)
    model = WindModel(4.0, 0.0, W20, turbulence=False, seed=0)
    np.testing.assert_array_equal(model.sample(0.02, np.zeros(3), np.zeros(3)), [-4.0, 0.0, 0.0])


@pytest.mark.parametrize(
    "speed, from_deg, payload_vel, e_u, V",
    [
        (10.0, 90.0, (0.0, 0.0, 0.0), (0.0, -1.0), 10.0),  # air moves west past a hovering load
        (5.0, 0.0, (5.0, 0.0, 0.0), (-1.0, 0.0), 10.0),  # flying north into a north wind
        (5.0, 0.0, (-5.0, 0.0, 0.0), (-1.0, 0.0), 1.0),  # drifting with the wind: fallback, floor
        (0.0, 0.0, (0.0, 0.0, 0.0), (1.0, 0.0), 1.0),  # calm hover: north, floor
    ],
)
def test_wind_model_rotates_gust_axes_into_ned(speed, from_deg, payload_vel, e_u, V) -> None:
    pos = np.array([0.0, 0.0, -40.0])
    vel = np.array(payload_vel)
    model = WindModel(speed, from_deg, W20, turbulence=True, seed=11, apply_to_helicopters=True)
    reference = DrydenTurbulence(W20, 11)
    mean = mean_wind_ned(speed, from_deg)
    cx, cy = e_u
    R = np.array([[cx, -cy, 0.0], [cy, cx, 0.0], [0.0, 0.0, 1.0]])  # columns e_u, e_v, down
    np.testing.assert_allclose(model.reset(pos, vel), mean + R @ reference.reset(40.0, V), atol=1e-12)
    for _ in range(5):
        got = model.sample(0.05, pos, vel)
        np.testing.assert_allclose(got, mean + R @ reference.step(0.05, 40.0, V), atol=1e-12)
    np.testing.assert_array_equal(model.helicopter_wind_ned(4), np.tile(got, (4, 1)))
    mean_only = WindModel(speed, from_deg, W20, turbulence=True, seed=11)
    np.testing.assert_array_equal(mean_only.helicopter_wind_ned(3), np.tile(mean, (3, 1)))


def test_wind_command_writes_series_and_plot(tmp_path) -> None:
    path = wind_command(W20, 30.0, 10.0, duration_s=200.0, dt_s=0.1, seed=5, out_dir=tmp_path / "w")
    assert path == tmp_path / "w" / "wind.npz"
    with np.load(path, allow_pickle=False) as data:
        t, u, v, w = data["t"], data["u"], data["v"], data["w"]
        assert float(data["sigma_w"]) == pytest.approx(1.5)
    assert t.shape == u.shape == v.shape == w.shape == (2000,)
    np.testing.assert_allclose(np.diff(t), 0.1)
    np.testing.assert_array_equal(np.stack([u, v, w], axis=1), run_series(5, 2000, 0.1, 30.0, 10.0))
    png = tmp_path / "w" / "wind_psd.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (tmp_path / "w").iterdir()) == ["wind.npz", "wind_psd.png"]  # no temp files
