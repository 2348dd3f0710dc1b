"""Formation layouts: where the helicopters sit around the payload, by design (issue 22).

A layout is one commanded cable angle α_i (from the payload's −z axis) and one azimuth
β_i per cable, with the cable's attachment point on the payload under its azimuth
(radial cables: a cable leaning out along its attachment azimuth makes no yaw moment,
SPEC §2.1 layouts do the same). The allocators (both designs) command each cable at
its own α_i; the helicopters then sit near r_i = g_i + L0 (sinα_i cosβ_i, sinα_i sinβ_i,
−cosα_i) (FRD, m; the stretch T/k adds under a metre).

Layouts (`formation.layout`):

- ``ring``: every cable at the commanded angle α, at the attachment azimuths of
  `geometry.attachment_points` (the layout of every scenario before issue 22). On the
  study's 50 m cables at 37° neighbours of N = 8 are 23 m apart: the allocator's
  separation rows then bind all the time and stagger the cables.
- ``two_rings``: the ring's azimuths, alternate cables on an inner steeper ring
  (α_in) and an outer flatter one (α_out ≥ α_in); (α_in, α_out) on a 0.25° grid within
  the angle bounds, the pair closest to α (smallest max |α_i − α|) whose separation
  meets the target, else the pair of largest separation.
- ``optimised``: free α_i within the bounds and free azimuths: maximise the smallest
  separation (SLSQP from several multi-ring starts), subject to the balance of the
  equal-share hover forces (Σ (cosβ_i, sinβ_i) = 0 and Σ tanα_i (cosβ_i, sinβ_i) = 0, so
  the horizontal forces and the roll and pitch moments of equal vertical shares
  vanish); then, where that beats the target, the layout closest to α (least
  Σ (α_i − α)²) that still meets it.
- ``auto``: the ring when it meets the separation itself (d_min, no margin: every
  scenario that flew before keeps its ring, bit for bit), else two rings when they
  meet the target, else the optimised layout when it meets d_min, else the ring (no
  layout can: the allocator's separation rows are all there is, as before).

The target is ``margin · d_min`` (`formation.separation_margin`, 1.15 like
`geometry.ring_cable_length`): the predicted hover separation leaves room for the
payload's and the helicopters' motion in flight.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from multilift_mj.geometry import attachment_points, radial_attachments

#: Values of formation.layout.
LAYOUTS = ("auto", "ring", "two_rings", "optimised")
#: Grid step of the two-ring search, rad.
_GRID_STEP = math.radians(0.25)


@dataclass(frozen=True)
class FormationLayout:
    """A layout, as used: ``kind`` is "ring", "two_rings" or "optimised" (never "auto")."""

    kind: str
    attachments: np.ndarray  #: (N, 3) FRD, m
    angles_rad: np.ndarray  #: (N,) commanded cable angles
    separation_m: float  #: smallest predicted hover separation (no stretch), m

    @property
    def uniform(self) -> bool:
        """Every cable at one angle (the plain ring)."""
        return bool(np.all(self.angles_rad == self.angles_rad[0]))


def helicopter_positions(attachments: np.ndarray, angles_rad: np.ndarray, length_m: float) -> np.ndarray:
    """(N, 3) FRD, m: g_i + L0 u_i, u_i leaning out along the attachment azimuth at α_i."""
    g = np.asarray(attachments, dtype=float)
    beta = np.arctan2(g[:, 1], g[:, 0])
    a = np.asarray(angles_rad, dtype=float)
    return g + length_m * np.column_stack([np.sin(a) * np.cos(beta), np.sin(a) * np.sin(beta), -np.cos(a)])


def smallest_separation(points: np.ndarray) -> float:
    """Smallest pairwise distance of (N, 3) points."""
    i, j = np.triu_indices(points.shape[0], 1)
    return float(np.min(np.linalg.norm(points[i] - points[j], axis=1)))


def ring_layout(n: int, kind: str, alpha_rad: float, length_m: float) -> FormationLayout:
    g = attachment_points(n, kind)
    angles = np.full(n, float(alpha_rad))
    return FormationLayout("ring", g, angles, smallest_separation(helicopter_positions(g, angles, length_m)))


def two_rings_layout(n: int, kind: str, alpha_rad: float, length_m: float, target_m: float, bounds_rad: tuple[float, float]) -> FormationLayout:
    """Alternate cables (in attachment order) on an inner and an outer ring (module docstring)."""
    g = attachment_points(n, kind)
    lo, hi = bounds_rad
    grid = np.arange(lo, hi + 0.5 * _GRID_STEP, _GRID_STEP)
    inner = np.arange(n) % 2 == 0
    beta = np.arctan2(g[:, 1], g[:, 0])
    i, j = np.triu_indices(n, 1)
    # Every (α_in, α_out ≥ α_in) pair of the grid at once: positions (K, N, 3).
    a_in, a_out = np.meshgrid(grid, grid, indexing="ij")
    keep = a_out >= a_in
    a_in, a_out = a_in[keep], a_out[keep]
    angles = np.where(inner[None, :], a_in[:, None], a_out[:, None])
    p = g[None] + length_m * np.stack([np.sin(angles) * np.cos(beta), np.sin(angles) * np.sin(beta), -np.cos(angles)], axis=-1)
    sep = np.min(np.linalg.norm(p[:, i] - p[:, j], axis=-1), axis=1)
    dev = np.maximum(np.abs(a_in - alpha_rad), np.abs(a_out - alpha_rad))
    ok = sep >= target_m
    k = int(np.argmin(np.where(ok, dev, np.inf))) if ok.any() else int(np.argmax(sep))
    angles, sep = angles[k].copy(), smallest_separation(helicopter_positions(g, angles[k], length_m))
    return FormationLayout("two_rings", g, angles, sep)


def _balance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c, s, t = np.cos(b), np.sin(b), np.tan(a)
    return np.array([c.sum(), s.sum(), (t * c).sum(), (t * s).sum()])


def optimised_layout(n: int, kind: str, alpha_rad: float, length_m: float, target_m: float, bounds_rad: tuple[float, float]) -> FormationLayout:
    """Largest smallest separation over free angles and azimuths (module docstring)."""
    from scipy.optimize import minimize

    lo, hi = bounds_rad
    i, j = np.triu_indices(n, 1)

    def positions(x: np.ndarray) -> np.ndarray:
        return helicopter_positions(radial_attachments(kind, x[n : 2 * n]), x[:n], length_m)

    def sq_gaps(x: np.ndarray, d: float) -> np.ndarray:
        p = positions(x)
        return np.sum((p[i] - p[j]) ** 2, axis=1) - d * d

    balance = {"type": "eq", "fun": lambda x: _balance(x[:n], x[n : 2 * n])}
    box = [(lo, hi)] * n + [(None, None)] * n
    best = None
    for n_in in sorted({max(1, n // 4), max(1, n // 3), max(1, (3 * n) // 8)}):
        counts = (n_in, n - n_in) if n - n_in >= 2 else (n,)
        a0, b0 = [], []
        for k, cnt in enumerate(counts):
            ring_angle = lo + (hi - lo) * (0.3 if (k == 0 and len(counts) > 1) else 0.85)
            a0 += [ring_angle] * cnt
            b0 += list(math.pi * k / cnt + 2.0 * math.pi * np.arange(cnt) / cnt)
        x0 = np.concatenate([a0, b0, [0.5 * target_m]])
        res = minimize(lambda x: -x[-1], x0, method="SLSQP", bounds=box + [(0.0, None)],
                       constraints=[{"type": "ineq", "fun": lambda x: sq_gaps(x[:-1], x[-1])},
                                    {"type": "eq", "fun": lambda x: _balance(x[:n], x[n : 2 * n])}],
                       options={"maxiter": 400, "ftol": 1e-10})  # fmt: skip
        x = np.clip(res.x[:-1], [b[0] if b[0] is not None else -np.inf for b in box], [b[1] if b[1] is not None else np.inf for b in box])
        if np.max(np.abs(_balance(x[:n], x[n:]))) > 1e-6:
            continue
        sep = smallest_separation(positions(x))
        if best is None or sep > best[1]:
            best = (x, sep)
    if best is None:
        raise ValueError(f"formation.layout = 'optimised': no balanced layout found for {n} helicopters")
    x, sep = best
    if sep > target_m:
        res = minimize(lambda y: float(np.sum((y[:n] - alpha_rad) ** 2)), x, method="SLSQP", bounds=box,
                       constraints=[{"type": "ineq", "fun": lambda y: sq_gaps(y, target_m)}, balance],
                       options={"maxiter": 400, "ftol": 1e-12})  # fmt: skip
        y = np.clip(res.x, [lo] * n + [-np.inf] * n, [hi] * n + [np.inf] * n)
        sep_y = smallest_separation(positions(y))
        if sep_y >= target_m * (1.0 - 1e-6) and np.max(np.abs(_balance(y[:n], y[n:]))) <= 1e-6:
            x, sep = y, sep_y
    order = np.argsort(np.mod(x[n:], 2.0 * np.pi), kind="stable")
    angles, az = x[:n][order], np.mod(x[n:][order], 2.0 * np.pi)
    return FormationLayout("optimised", radial_attachments(kind, az), angles, sep)


@functools.lru_cache(maxsize=64)
def formation_layout(layout: str, n: int, kind: str, alpha_rad: float, length_m: float, min_separation_m: float,
                     margin: float, angle_min_rad: float, angle_max_rad: float) -> FormationLayout:  # fmt: skip
    """The layout of a formation (module docstring); arrays are shared: do not write them."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, got {layout!r}")
    target = margin * min_separation_m
    bounds = (angle_min_rad, angle_max_rad)
    if layout == "ring":
        return ring_layout(n, kind, alpha_rad, length_m)
    if layout == "two_rings":
        return two_rings_layout(n, kind, alpha_rad, length_m, target, bounds)
    if layout == "optimised":
        return optimised_layout(n, kind, alpha_rad, length_m, target, bounds)
    ring = ring_layout(n, kind, alpha_rad, length_m)
    if ring.separation_m >= min_separation_m:
        return ring
    if n % 2 == 0:
        rings = two_rings_layout(n, kind, alpha_rad, length_m, target, bounds)
        if rings.separation_m >= target:
            return rings
    try:
        best = optimised_layout(n, kind, alpha_rad, length_m, target, bounds)
    except ValueError:  # no balanced layout found
        return ring
    return best if best.separation_m >= min_separation_m else ring
