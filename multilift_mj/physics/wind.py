"""Mean wind and MIL-F-8785C low-altitude Dryden turbulence (SPEC §2.4).

Sources
-------
* MIL-F-8785C, *Flying Qualities of Piloted Airplanes* (1980), §3.7.2 (Dryden form,
  low-altitude scale lengths and intensities, W20 = wind speed at 20 ft).
* MIL-HDBK-1797 (1997), §B.4.9 / Table on "Dryden form" — the same low-altitude model
  with the time-domain transfer functions H_u, H_v, H_w used below.

Conventions
-----------
* The scale-length and intensity formulas take the altitude in **feet**; every public
  function here takes metres and converts inside (the classic pitfall is feeding metres
  to the feet formulas). Lengths come back in metres, so L/V is in seconds with V in m/s.
* Gust axes (u, v, w): u along the horizontal *mean relative wind* (mean wind minus
  payload velocity, i.e. the direction the air moves relative to the payload), v
  horizontal and 90° to the right of u (so that (u, v, down) is right-handed), w along
  NED **down** (MIL-F-8785C's w is positive down in body axes; for a level vehicle that
  is NED down). The sign of a gust component is statistically irrelevant (zero-mean,
  symmetric), but it is fixed here so that runs are reproducible.
* PSDs returned by `dryden_psd` are **one-sided in angular frequency**: ∫₀^∞ Φ(ω) dω = σ²
  (the MIL-F-8785C normalisation). A one-sided Welch estimate P(f) in (m/s)²/Hz
  corresponds to 2π Φ(2πf).

Realisation
-----------
H_u is first order; H_v and H_w are second order with a double pole (their numerator
(1 + √3 (L/V) s) is what gives the v/w autocorrelation exp(−Vτ/L)(1 − Vτ/(2L)); a
first-order v/w form is a known pitfall). Each filter is a linear SDE driven by unit
Wiener noise and is discretised *exactly*: x_{k+1} = e^{A Δt} x_k + w_k with
w_k ~ N(0, Q_d), Q_d = ∫₀^Δt e^{Aτ} B Bᵀ e^{Aᵀτ} dτ, in closed form (the state matrix
is −a I + nilpotent, so e^{At} = e^{−at}(I + N t)). The states are scaled so that their
stationary covariance does not depend on a = V/L: for u a unit-variance AR(1), for v/w
the pair z with Cov = [[1, 1/√2], [1/√2, 1]]. Hence

* the output variance is σ² for *any* Δt (no Euler form, no 1/Δt white-noise variance —
  the other classic pitfall, which with the 1/π filters yields σ²/π);
* when V, h (and so a, σ) change between steps, the state stays a stationary draw for
  the new parameters; σ only scales the output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from multilift_mj.jit import njit

__all__ = [
    "DEFAULT_AIRSPEED_FLOOR_MPS",
    "DrydenScales",
    "DrydenTurbulence",
    "WindModel",
    "dryden_psd",
    "dryden_scales",
    "mean_wind_ned",
]

_FT = 0.3048  # m per international foot
#: MIL-F-8785C low-altitude model: h is clipped to ≥ 10 ft (the formulas diverge at 0).
_H_MIN_FT = 10.0
#: The low-altitude model is defined for h ≤ 1000 ft (MIL-F-8785C §3.7.2.3); above, the
#: formulas give L_u < h and σ_u < σ_w, which is unphysical. We hold the 1000 ft values
#: (L = 1000 ft, σ_u = σ_v = σ_w) above 1000 ft — a simplification of the medium/high-
#: altitude model, whose intensities need exceedance-probability charts the spec omits.
_H_MAX_FT = 1000.0

#: Airspeed floor for the Dryden time constants, m/s. Dryden's temporal form rests on
#: Taylor's frozen-turbulence hypothesis (the vehicle flies through a frozen field at
#: V); as V → 0 the correlation time L/V diverges and the gust becomes a frozen offset.
#: With 1 m/s the longest correlation time is L/(1 m/s) ≤ 305 s (h ≥ 1000 ft), about
#: 30 s for w in a 10 m hover. It is below every non-zero mean wind of the source study
#: (≥ 2 m/s), so it only acts in (near) calm-air hover. This is a project choice.
DEFAULT_AIRSPEED_FLOOR_MPS = 1.0

_SQRT2 = math.sqrt(2.0)
#: Output map of the scaled second-order state z (see module docstring): y = σ (c1 z1 + c2 z2).
_C1 = 0.5 * (1.0 - math.sqrt(3.0))
_C2 = math.sqrt(1.5)
#: Cholesky factor of the stationary covariance [[1, 1/√2], [1/√2, 1]] of z.
_STAT_L21 = 1.0 / _SQRT2
_STAT_L22 = 1.0 / _SQRT2
#: Taylor coefficients of f1(x) = 1 − e^{−x}(1+x) = x² Σ c_j x^j and
#: f2(x) = 1 − e^{−x}(1+x+x²/2) = x³ Σ d_j x^j, used for small x where the closed forms
#: cancel catastrophically (x = 2aΔt is ~1e-4 at 50 Hz with L/V of minutes).
_N_COEF = 16
_F1_COEF = np.array([(-1) ** j * (j + 1) / math.factorial(j + 2) for j in range(_N_COEF)])
_F2_COEF = np.array([(-1) ** j * ((j + 2) * (j + 1) / 2) / math.factorial(j + 3) for j in range(_N_COEF)])
_SERIES_X_MAX = 0.5  # above this the closed forms lose < 3 digits; the series needs ≤ 16 terms
_NOISE_BLOCK = 1024  # steps of pre-drawn normals (5 per step) — a fixed order, so deterministic


@dataclass(frozen=True)
class DrydenScales:
    """Dryden scale lengths (m) and gust intensities (m/s), MIL-F-8785C low altitude."""

    L_u_m: float
    L_v_m: float
    L_w_m: float
    sigma_u: float
    sigma_v: float
    sigma_w: float

    def __post_init__(self) -> None:
        for name in ("L_u_m", "L_v_m", "L_w_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"DrydenScales.{name} must be finite and > 0, got {value!r}")
        for name in ("sigma_u", "sigma_v", "sigma_w"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"DrydenScales.{name} must be finite and >= 0, got {value!r}")


@njit
def _scales_tuple(altitude_m: float, W20_mps: float) -> tuple[float, float, float, float]:
    """(L_u, L_w, σ_u, σ_w) in m and m/s — the hot-path core of `dryden_scales`."""
    h = altitude_m / _FT
    h = _H_MIN_FT if h < _H_MIN_FT else (_H_MAX_FT if h > _H_MAX_FT else h)
    base = 0.177 + 0.000823 * h
    sigma_w = 0.1 * W20_mps  # σ_w = 0.1 W20: W20 is the 20 ft wind speed, not σ
    return (h / base**1.2) * _FT, h * _FT, sigma_w / base**0.4, sigma_w


def dryden_scales(altitude_m: float, W20_mps: float) -> DrydenScales:
    """MIL-F-8785C low-altitude Dryden scales at an altitude above ground.

    Args:
        altitude_m: height above ground, m (converted to feet, clipped to [10, 1000] ft).
        W20_mps: wind speed at 20 ft, m/s (light 7.72, moderate 15.4, severe 23.15).

    Returns:
        Scale lengths in metres and intensities in m/s:
        L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
        σ_w = 0.1 W20, σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4 (h in ft inside).

    Li 2014, eq 5.21, prints α_u = α_v = 1 / (0.177 + 0.000823 h)^0.4, without σ_w: read
    literally a pure number (1.89 at the study's 10 m hover, 1 at 1000 ft) whatever W20 is. MIL-F-8785C, which
    the source cites for the model, gives that expression as the *ratio* σ_u/σ_w; the code
    takes σ_u = σ_w / (0.177 + 0.000823 h)^0.4 (2.83 m/s at h = 10 m, W20 = 15 m/s, Table
    A.3's value), the only reading under which W20 sets the horizontal gusts.
    """
    if not math.isfinite(altitude_m):
        raise ValueError(f"altitude_m must be finite, got {altitude_m!r}")
    if not (math.isfinite(W20_mps) and W20_mps >= 0.0):
        raise ValueError(f"W20_mps must be finite and >= 0, got {W20_mps!r}")
    L_u, L_w, s_u, s_w = _scales_tuple(float(altitude_m), float(W20_mps))
    return DrydenScales(L_u_m=L_u, L_v_m=L_u, L_w_m=L_w, sigma_u=s_u, sigma_v=s_u, sigma_w=s_w)


def dryden_psd(omega: np.ndarray, scales: DrydenScales, V: float) -> np.ndarray:
    """Theoretical Dryden PSDs, one-sided in angular frequency.

    Args:
        omega: (K,) or any shape, temporal angular frequency, rad/s (≥ 0).
        scales: from `dryden_scales`.
        V: airspeed, m/s (pass the floored value the generator used).

    Returns:
        (3, *omega.shape): Φ_u, Φ_v, Φ_w in (m/s)²/(rad/s), with ∫₀^∞ Φ dω = σ².
        Compare with a one-sided Welch P(f) [(m/s)²/Hz] as P(f) ≈ 2π Φ(2π f).
    """
    w = np.asarray(omega, dtype=float)
    T_u, T_v, T_w = scales.L_u_m / V, scales.L_v_m / V, scales.L_w_m / V
    phi_u = scales.sigma_u**2 * (2.0 * T_u / math.pi) / (1.0 + (T_u * w) ** 2)

    def second_order(sigma: float, T: float) -> np.ndarray:
        x2 = (T * w) ** 2
        return sigma**2 * (T / math.pi) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2

    return np.stack([phi_u, second_order(scales.sigma_v, T_v), second_order(scales.sigma_w, T_w)])


@njit
def _second_order_discrete(a: float, dt: float) -> tuple[float, float, float, float, float]:
    """Exact discretisation of the scaled double-pole filter (see module docstring).

    Continuous, scaled state z: dz = [[−a, √2 a], [0, −a]] z dt + [0, √(2a)]ᵀ dW.
    Returns (e, φ12, l11, l21, l22) with e^{AΔt} = e·[[1, φ12], [0, 1]] and
    Q_d = L Lᵀ, L = [[l11, 0], [l21, l22]] (Cholesky). With x = 2aΔt, in closed form
    Q_d = [[f2(x), f1(x)/√2], [f1(x)/√2, f0(x)]], f0 = 1 − e^{−x},
    f1 = 1 − e^{−x}(1+x), f2 = 1 − e^{−x}(1+x+x²/2).
    """
    x = 2.0 * a * dt
    f0 = -math.expm1(-x)
    if x < _SERIES_X_MAX:
        p1 = 0.0
        for j in range(_N_COEF - 1, -1, -1):
            p1 = p1 * x + _F1_COEF[j]
        p2 = 0.0
        for j in range(_N_COEF - 1, -1, -1):
            p2 = p2 * x + _F2_COEF[j]
        f1 = x * x * p1
        f2 = x * x * x * p2
    else:
        ex = math.exp(-x)
        f1 = 1.0 - ex * (1.0 + x)
        f2 = 1.0 - ex * (1.0 + x + 0.5 * x * x)
    l11 = math.sqrt(f2)
    l21 = f1 / (_SQRT2 * l11)
    l22 = math.sqrt(max(f0 - l21 * l21, 0.0))
    return math.exp(-0.5 * x), _SQRT2 * a * dt, l11, l21, l22


#: The filter coefficients are recomputed when altitude or airspeed move by more than
#: this fraction since the last update (in flight they change a little every step;
#: 0.1 % of L/V is far below the model's own uncertainty and saves ~20 µs a step).
COEFFICIENT_REL_TOL = 1e-3


# Layout of a Dryden generator's state vector (one float64 array per generator, so that
# the compiled run loop and the methods below advance the same state).
_XI, _V1, _V2, _W1, _W2 = 0, 1, 2, 3, 4  # scaled filter states
_SIG_U, _SIG_W, _A_U, _A_W = 5, 6, 7, 8  # σ_u (= σ_v), σ_w; a = V/L for u (and v), w
_KEY_DT, _KEY_H, _KEY_V, _HAS_KEY = 9, 10, 11, 12  # (dt, h, V) the coefficients belong to
_SC_H, _SC_V, _HAS_SC = 13, 14, 15  # (h, V floored) the scales belong to
_COEF = 16  # 12 coefficients: e_u, g_u, then (e, φ12, l11, l21, l22) for v and for w
_IS_RESET = 28
_NOISE_POS = 29  # index of the next unused normal in the noise block
_STATE_SIZE = 30


@njit
def _dryden_update_scales(st, altitude_m, airspeed_mps, W20, floor):
    V = airspeed_mps if airspeed_mps > floor else floor
    if st[_HAS_SC] == 1.0 and st[_SC_H] == altitude_m and st[_SC_V] == V:
        return
    L_u, L_w, sig_u, sig_w = _scales_tuple(altitude_m, W20)
    st[_SIG_U] = sig_u
    st[_SIG_W] = sig_w
    st[_A_U] = V / L_u  # L_v = L_u, so v shares a_u
    st[_A_W] = V / L_w
    st[_SC_H] = altitude_m
    st[_SC_V] = V
    st[_HAS_SC] = 1.0


@njit
def _dryden_update_coefficients(st, dt, altitude_m, airspeed_mps, W20, floor):
    _dryden_update_scales(st, altitude_m, airspeed_mps, W20, floor)
    a_u = st[_A_U]
    st[_COEF] = math.exp(-a_u * dt)
    st[_COEF + 1] = math.sqrt(-math.expm1(-2.0 * a_u * dt))
    c = _second_order_discrete(a_u, dt)
    for j in range(5):
        st[_COEF + 2 + j] = c[j]
    c = _second_order_discrete(st[_A_W], dt)
    for j in range(5):
        st[_COEF + 7 + j] = c[j]
    st[_KEY_DT] = dt
    st[_KEY_H] = altitude_m
    st[_KEY_V] = airspeed_mps
    st[_HAS_KEY] = 1.0


@njit
def _dryden_output(st):
    s_u = st[_SIG_U]
    return s_u * st[_XI], s_u * (_C1 * st[_V1] + _C2 * st[_V2]), st[_SIG_W] * (_C1 * st[_W1] + _C2 * st[_W2])


@njit
def _dryden_reset(st, noise, altitude_m, airspeed_mps, W20, floor):
    """Stationary draw of the state; uses the next 5 normals of `noise` (the caller
    guarantees they exist). Returns the gust (u, v, w)."""
    _dryden_update_scales(st, altitude_m, airspeed_mps, W20, floor)
    k = int(st[_NOISE_POS])
    n1, n3 = noise[k + 1], noise[k + 3]
    st[_XI] = noise[k]
    st[_V1] = n1
    st[_V2] = _STAT_L21 * n1 + _STAT_L22 * noise[k + 2]
    st[_W1] = n3
    st[_W2] = _STAT_L21 * n3 + _STAT_L22 * noise[k + 4]
    st[_NOISE_POS] = k + 5
    st[_IS_RESET] = 1.0
    return _dryden_output(st)


@njit
def _dryden_step(st, noise, dt, altitude_m, airspeed_mps, W20, floor):
    """Advance by dt (exact) with the next 5 normals of `noise`; returns the gust (u, v, w).
    The state must be reset; the caller guarantees the normals exist."""
    if (
        st[_HAS_KEY] == 0.0
        or dt != st[_KEY_DT]
        or abs(altitude_m - st[_KEY_H]) > COEFFICIENT_REL_TOL * max(abs(st[_KEY_H]), 3.0)
        or abs(airspeed_mps - st[_KEY_V]) > COEFFICIENT_REL_TOL * max(st[_KEY_V], floor)
    ):
        _dryden_update_coefficients(st, dt, altitude_m, airspeed_mps, W20, floor)
    c = _COEF
    k = int(st[_NOISE_POS])
    n0, n1, n2, n3, n4 = noise[k], noise[k + 1], noise[k + 2], noise[k + 3], noise[k + 4]
    st[_NOISE_POS] = k + 5
    st[_XI] = st[c] * st[_XI] + st[c + 1] * n0
    v1, v2 = st[_V1], st[_V2]
    e_v, p_v, a_v, b_v, c_v = st[c + 2], st[c + 3], st[c + 4], st[c + 5], st[c + 6]
    st[_V1] = e_v * (v1 + p_v * v2) + a_v * n1
    st[_V2] = e_v * v2 + b_v * n1 + c_v * n2
    w1, w2 = st[_W1], st[_W2]
    e_w, p_w, a_w, b_w, c_w = st[c + 7], st[c + 8], st[c + 9], st[c + 10], st[c + 11]
    st[_W1] = e_w * (w1 + p_w * w2) + a_w * n3
    st[_W2] = e_w * w2 + b_w * n3 + c_w * n4
    return _dryden_output(st)


class DrydenTurbulence:
    """Dryden gust generator (u, v, w), exact for any time step, deterministic per seed.

    Usage: `reset(h, V)` once (stationary start), then `step(dt, h, V)` every control
    step. Parameters may change between steps; coefficients are recomputed only when
    (dt, h, V) move by more than COEFFICIENT_REL_TOL from those of the last update.
    The state lives in one array (`state`) and the normals in a pre-drawn block
    (`noise`), so that the compiled run loop advances exactly this generator.
    """

    def __init__(
        self,
        W20_mps: float,
        seed: int,
        airspeed_floor_mps: float = DEFAULT_AIRSPEED_FLOOR_MPS,
    ) -> None:
        """Args:
        W20_mps: wind speed at 20 ft, m/s (≥ 0; 0 gives zero turbulence).
        seed: seed of the numpy PCG64 generator that drives this instance alone.
        airspeed_floor_mps: minimum V used in L/V (see DEFAULT_AIRSPEED_FLOOR_MPS).
        """
        if not (math.isfinite(W20_mps) and W20_mps >= 0.0):
            raise ValueError(f"W20_mps must be finite and >= 0, got {W20_mps!r}")
        if not (math.isfinite(airspeed_floor_mps) and airspeed_floor_mps > 0.0):
            raise ValueError(f"airspeed_floor_mps must be finite and > 0, got {airspeed_floor_mps!r}")
        self.W20_mps = float(W20_mps)
        self.seed = int(seed)
        self.airspeed_floor_mps = float(airspeed_floor_mps)
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        # Normals are drawn in blocks of _NOISE_BLOCK steps (5 per step), in a fixed order.
        self.noise = np.empty(5 * _NOISE_BLOCK)
        self.state = np.zeros(_STATE_SIZE)
        self.state[_NOISE_POS] = self.noise.size  # empty: the first use draws a block

    # -- internals ---------------------------------------------------------------------
    def ensure_noise(self) -> None:
        """Draw the next block of normals when fewer than one step's (5) are left."""
        if self.state[_NOISE_POS] + 5 > self.noise.size:
            self._rng.standard_normal(out=self.noise)
            self.state[_NOISE_POS] = 0.0

    @property
    def _coef(self) -> np.ndarray:
        """The 12 discrete filter coefficients of the last update."""
        return self.state[_COEF : _COEF + 12].copy()

    @property
    def is_reset(self) -> bool:
        return bool(self.state[_IS_RESET])

    # -- public ------------------------------------------------------------------------
    def reset(self, altitude_m: float, airspeed_mps: float) -> np.ndarray:
        """Draw the filter state from its stationary distribution.

        Args:
            altitude_m: height above ground, m.
            airspeed_mps: airspeed, m/s (floored).

        Returns:
            (3,) the initial gust (u, v, w), m/s, in the gust axes; each component has
            variance σ² over seeds (stationary start).
        """
        self.ensure_noise()
        return np.array(_dryden_reset(self.state, self.noise, float(altitude_m), float(airspeed_mps), self.W20_mps, self.airspeed_floor_mps))

    def step(self, dt: float, altitude_m: float, airspeed_mps: float) -> np.ndarray:
        """Advance the gust state by dt (exact) and return it.

        Args:
            dt: time step, s (> 0; any size — the statistics do not depend on it).
            altitude_m: height above ground, m (may change between calls).
            airspeed_mps: airspeed, m/s (floored at airspeed_floor_mps).

        Returns:
            (3,) gust (u, v, w), m/s, in the gust axes (u along the mean relative wind,
            v to its right, w down). Calls `reset` first if it was never called.
        """
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
        if not self.is_reset:
            self.reset(altitude_m, airspeed_mps)
        self.ensure_noise()
        return np.array(_dryden_step(self.state, self.noise, float(dt), float(altitude_m), float(airspeed_mps), self.W20_mps, self.airspeed_floor_mps))


def mean_wind_ned(speed_mps: float, from_deg: float) -> np.ndarray:
    """Mean wind velocity (3,) NED, m/s, from a meteorological direction.

    `from_deg` is where the wind comes FROM, clockwise from north: 0 → blowing south,
    velocity (−V, 0, 0); 90 (from east) → (0, −V, 0).
    """
    chi = math.radians(from_deg)
    return np.array((-speed_mps * math.cos(chi), -speed_mps * math.sin(chi), 0.0))


#: Below this horizontal relative-wind speed, m/s, its direction is undefined and the
#: gust axes fall back to the mean wind direction, then to north.
_DIRECTION_EPS_MPS = 1e-3


@njit
def _wind_sample(mean, fallback, st, noise, dt, pos, vel, W20, floor, out):
    """Mean wind + gust at the payload into `out` (3,) NED. dt = 0 resets the generator
    (stationary draw), else advances it by dt. The gust axes follow the horizontal mean
    relative wind (mean wind − payload velocity); V = its magnitude; altitude = −D."""
    rx, ry, rz = mean[0] - vel[0], mean[1] - vel[1], mean[2] - vel[2]
    rh = math.hypot(rx, ry)
    if rh > _DIRECTION_EPS_MPS:
        cx, cy = rx / rh, ry / rh
    else:
        cx, cy = fallback[0], fallback[1]
    V = math.sqrt(rh * rh + rz * rz)
    h = -pos[2]
    if dt == 0.0:
        u, v, w = _dryden_reset(st, noise, h, V, W20, floor)
    else:
        u, v, w = _dryden_step(st, noise, dt, h, V, W20, floor)
    # e_u = (cx, cy, 0), e_v = (−cy, cx, 0) (right of u), e_w = down
    out[0] = mean[0] + u * cx - v * cy
    out[1] = mean[1] + u * cy + v * cx
    out[2] = mean[2] + w


class WindState(NamedTuple):
    """A WindModel's arrays and constants for compiled code (`wind_step`)."""

    turbulence: bool
    heli_turbulence: bool  # the helicopters' drag sees the gust too
    mean: np.ndarray  # (3,) NED
    fallback: np.ndarray  # (2,) gust axis when the relative wind has no direction
    dryden_state: np.ndarray
    dryden_noise: np.ndarray
    W20: float
    floor: float
    last: np.ndarray  # (3,) the last payload sample, updated in place
    gust: np.ndarray  # (3,) NED step gust, from gust_start_s on
    gust_start_s: float  # inf: no gust


@njit
def wind_step(ws, t, dt, pos, vel, heli_out):
    """The wind of the control step at time t: returns the payload's (3,) NED (a copy)
    and writes the helicopters' (N, 3) into heli_out (as `WindModel.sample` and
    `helicopter_wind_ned`, plus the step gust once t ≥ gust_start_s). The Dryden noise
    block must hold one step's numbers (`DrydenTurbulence.ensure_noise`)."""
    if ws.turbulence:
        _wind_sample(ws.mean, ws.fallback, ws.dryden_state, ws.dryden_noise, dt, pos, vel, ws.W20, ws.floor, ws.last)
        wind = ws.last.copy()
    else:
        wind = ws.mean.copy()
    src = ws.last if ws.heli_turbulence else ws.mean
    for i in range(heli_out.shape[0]):
        for j in range(3):
            heli_out[i, j] = src[j]
    if t >= ws.gust_start_s:
        for j in range(3):
            wind[j] += ws.gust[j]
            for i in range(heli_out.shape[0]):
                heli_out[i, j] += ws.gust[j]
    return wind


@njit
def wind_needs_noise(ws):
    """Whether the Dryden noise block holds less than one step's numbers."""
    return ws.turbulence and ws.dryden_state[_NOISE_POS] + 5 > ws.dryden_noise.size


class WindModel:
    """Mean wind + Dryden turbulence at the payload, in NED.

    The turbulence frame follows the horizontal mean relative wind (mean wind minus
    payload velocity); its airspeed V = |mean wind − payload velocity| (turbulence not
    included, which avoids a feedback of the gust on its own time scale), floored;
    altitude = −D.
    """

    DIRECTION_EPS_MPS = _DIRECTION_EPS_MPS

    def __init__(
        self,
        speed_mps: float,
        from_deg: float,
        W20_mps: float,
        turbulence: bool,
        seed: int,
        apply_to_helicopters: bool = False,
        airspeed_floor_mps: float = DEFAULT_AIRSPEED_FLOOR_MPS,
    ) -> None:
        """Args:
        speed_mps: mean wind speed, m/s (≥ 0).
        from_deg: meteorological direction the wind comes from, deg clockwise from north.
        W20_mps: Dryden W20 (wind speed at 20 ft), m/s.
        turbulence: add Dryden gusts to the mean wind.
        seed: turbulence seed.
        apply_to_helicopters: whether the helicopters' drag sees the turbulence as
            well as the mean wind (`helicopter_wind_ned`); otherwise the mean wind only.
        airspeed_floor_mps: Dryden airspeed floor, m/s.
        """
        if not (math.isfinite(speed_mps) and speed_mps >= 0.0):
            raise ValueError(f"wind speed_mps must be finite and >= 0, got {speed_mps!r}")
        if not math.isfinite(from_deg):
            raise ValueError(f"wind from_deg must be finite, got {from_deg!r}")
        self.mean_ned = mean_wind_ned(speed_mps, from_deg)
        self.turbulence = bool(turbulence)
        self.apply_to_helicopters = bool(apply_to_helicopters)
        self.dryden = DrydenTurbulence(W20_mps, seed, airspeed_floor_mps)
        hx, hy = float(self.mean_ned[0]), float(self.mean_ned[1])
        hn = math.hypot(hx, hy)
        self._fallback = np.array((hx / hn, hy / hn) if hn > _DIRECTION_EPS_MPS else (1.0, 0.0))
        self._last = self.mean_ned.copy()  # updated in place
        self.gust_ned = np.zeros(3)
        self.gust_start_s = math.inf  # no gust (`set_gust`)

    def sample(self, dt: float, payload_pos_ned: np.ndarray, payload_vel_ned: np.ndarray) -> np.ndarray:
        """Advance the turbulence by dt and return the wind at the payload.

        Args:
            dt: time since the previous sample, s (the control step).
            payload_pos_ned: (3,) NED, m (altitude = −D).
            payload_vel_ned: (3,) NED, m/s.

        Returns:
            (3,) wind velocity NED, m/s (mean + gust). Hold it over the control step.
        """
        if not self.turbulence:
            return self.mean_ned.copy()
        gen = self.dryden
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
        if not gen.is_reset:
            self.reset(payload_pos_ned, payload_vel_ned)
        gen.ensure_noise()
        _wind_sample(self.mean_ned, self._fallback, gen.state, gen.noise, float(dt), np.asarray(payload_pos_ned, float), np.asarray(payload_vel_ned, float), gen.W20_mps, gen.airspeed_floor_mps, self._last)
        return self._last.copy()

    def kernel_state(self) -> WindState:
        """The arrays the compiled loop advances in place."""
        gen = self.dryden
        return WindState(self.turbulence, self.apply_to_helicopters, self.mean_ned, self._fallback, gen.state, gen.noise,
                         float(gen.W20_mps), float(gen.airspeed_floor_mps), self._last, self.gust_ned,
                         self.gust_start_s)  # fmt: skip

    def set_gust(self, speed_mps: float, from_deg: float, start_s: float) -> None:
        """A step gust of `speed_mps` from `from_deg` (meteorological) from `start_s` on."""
        self.gust_ned = mean_wind_ned(float(speed_mps), float(from_deg))
        self.gust_start_s = float(start_s)

    def step(self, t: float, dt: float, payload_pos_ned: np.ndarray, payload_vel_ned: np.ndarray, heli_out: np.ndarray) -> np.ndarray:
        """`wind_step` from Python (after `reset`): the payload's wind (3,) NED at time t,
        and the helicopters' into heli_out (N, 3)."""
        if self.turbulence:
            self.dryden.ensure_noise()
        return wind_step(self.kernel_state(), float(t), float(dt), payload_pos_ned, payload_vel_ned, heli_out)

    def reset(self, payload_pos_ned: np.ndarray, payload_vel_ned: np.ndarray) -> np.ndarray:
        """Stationary start of the turbulence; returns the initial wind (3,) NED, m/s."""
        if not self.turbulence:
            self._last[:] = self.mean_ned
            return self._last.copy()
        gen = self.dryden
        gen.ensure_noise()
        _wind_sample(self.mean_ned, self._fallback, gen.state, gen.noise, 0.0, np.asarray(payload_pos_ned, float), np.asarray(payload_vel_ned, float), gen.W20_mps, gen.airspeed_floor_mps, self._last)
        return self._last.copy()

    @property
    def last_sample_ned(self) -> np.ndarray:
        """(3,) NED, m/s: the wind returned by the last `reset`/`sample` (mean before)."""
        return self._last.copy()

    def helicopter_wind_ned(self, n_helicopters: int) -> np.ndarray:
        """(N, 3) NED, m/s: the wind the helicopters' drag sees.

        The mean wind when `apply_to_helicopters` is off. Otherwise the last payload
        sample (mean + the same gust): the gust is generated at the payload only, an
        approximation (the helicopters are one cable length, 50–65 m, away — within
        L_u above ~30 m altitude, but not within L_w near the ground).
        """
        if not self.apply_to_helicopters:
            if getattr(self, "_mean_tile", None) is None or self._mean_tile.shape[0] != n_helicopters:
                self._mean_tile = np.tile(self.mean_ned, (n_helicopters, 1))
                self._mean_tile.flags.writeable = False  # shared between calls
            return self._mean_tile
        return np.tile(self._last, (n_helicopters, 1))

