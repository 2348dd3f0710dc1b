"""Constraint rows and geometry of the cable-force allocation (SPEC §3.2), shared by the
allocator and the full-variable reference QP so that both pose the same optimisation.

Tension bounds (inner polyhedron of the ball |F_i| ≤ T_max, and −F_iz ≥ T_min), the
cable frames [d_i, e1_i, e2_i] of the angle term, the linearisation of the predicted
helicopter positions for the separation rows, and the attachment checks. Forces are
scaled by T_max, separation rows by d_min (see :mod:`.allocator`).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from multilift_mj.geometry import geometry_matrix


class ConstraintSettings(Protocol):
    """What the constraint rows read of `control.allocation.settings.AllocatorSettings`
    (structural: that module imports this one)."""

    min_separation_m: float
    polyhedron_azimuths: int
    polyhedron_ring_polar_deg: tuple[float, ...]
    tension_min_N: float
    tension_max_N: float


# Bias (units of T_max) of a cable's horizontal force towards its attachment azimuth
# before taking its direction: defines β_i when the horizontal part vanishes, and
# moves it by at most 1e-9/|F̂_h| rad otherwise (2.7e-5 N).
_AZIMUTH_BIAS = 1e-9
# Same idea for the separating-hyperplane normal of coincident predicted positions
# (units of d_min): bias along the attachment difference, which never vanishes.
_SEPARATION_BIAS = 1e-9
# Margin (units of T_max) between the hard tension limits and the rows handed to the
# solver, so that an answer within the solver tolerance is still inside the limits.
_BOUND_MARGIN = 1e-7


def tension_polyhedron(azimuth_count: int, ring_polar_deg: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Inner polyhedral approximation of the unit ball, in a cable-aligned frame.

    Local axes: 0 along the nominal cable direction d, 1 and 2 perpendicular to it.
    The polyhedron is the convex hull of points on the unit sphere: the pole d, the
    antipole −d and ``azimuth_count`` points on each ring at the given polar angles
    from d (rings aligned in azimuth, so the bands between rings are planar
    trapezoids). The hull of points in a ball lies in the ball: |x| ≤ 1 is guaranteed,
    with equality only at the points.

    Returns (normals (M, 3), offsets (M,)): the polyhedron is {x : normals @ x ≤ offsets},
    normals unit, offsets in (0, 1).
    """
    # Imported here: the scenario checks (config) validate settings with this function
    # and should not pay for scipy.spatial at import.
    from scipy.spatial import ConvexHull

    phi = 2.0 * np.pi * np.arange(azimuth_count) / azimuth_count
    points = [np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])]
    for theta in np.deg2rad(np.asarray(ring_polar_deg, dtype=float)):
        points.append(np.column_stack([np.full_like(phi, np.cos(theta)), np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi)]))
    hull = ConvexHull(np.vstack(points))
    # Qhull rows are [n, c] with n·x + c ≤ 0 inside. It triangulates the planar
    # trapezoids, so coplanar triangles repeat a plane: keep one row per plane.
    eq = hull.equations
    _, first = np.unique(np.round(eq, 9), axis=0, return_index=True)
    eq = eq[np.sort(first)]
    return np.ascontiguousarray(eq[:, :3]), -eq[:, 3]


def _attachment_directions(attachments: np.ndarray) -> np.ndarray:
    """(N, 2): unit horizontal direction of each attachment point (its azimuth)."""
    return attachments[:, :2] / np.hypot(attachments[:, 0], attachments[:, 1])[:, None]


def _per_cable(alpha: float | np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(cos α_i, sin α_i), (N,) each, for one angle or per-cable angles (math.cos per
    element: the same bits as the scalar form)."""
    a = np.broadcast_to(np.asarray(alpha, dtype=float), (n,))
    return np.array([math.cos(x) for x in a]), np.array([math.sin(x) for x in a])


def _cable_frames(alpha: float | np.ndarray, horizontal: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rows [d_i, e1_i, e2_i] (body frame) for cable angle(s) α (scalar or (N,)) and unit azimuth vectors (N, 2)."""
    ca, sa = _per_cable(alpha, horizontal.shape[0])
    cb, sb = horizontal[:, 0], horizontal[:, 1]
    frames = np.zeros((horizontal.shape[0], 3, 3))
    frames[:, 0] = np.column_stack([sa * cb, sa * sb, -ca])
    frames[:, 1] = np.column_stack([ca * cb, ca * sb, sa])
    frames[:, 2] = np.column_stack([-sb, cb, np.zeros_like(cb)])
    return frames


def _horizontal_directions(forces_hat: np.ndarray, attachment_dirs: np.ndarray) -> np.ndarray:
    """(N, 2): unit azimuth vector of each force's horizontal part (biased, see _AZIMUTH_BIAS)."""
    v = forces_hat[:, :2] + _AZIMUTH_BIAS * attachment_dirs
    return v / np.hypot(v[:, 0], v[:, 1])[:, None]


def _initial_linearisation(forces_ln_hat: np.ndarray, alpha: float | np.ndarray, attachment_dirs: np.ndarray, tension_min_hat: float) -> np.ndarray:
    """(N, 3) scaled forces to linearise about when there is no previous answer.

    Each cable along its desired direction d(α, β_i), carrying the vertical part of
    F_LN (at least T_min): the hover answer to first order.
    """
    vertical = np.maximum(-forces_ln_hat[:, 2], tension_min_hat)
    return _cable_frames(alpha, attachment_dirs)[:, 0] * (vertical / _per_cable(alpha, vertical.shape[0])[0])[:, None]


def _pair_difference(n: int) -> np.ndarray:
    """(P, N), P = N(N−1)/2: row p is +1 at i and −1 at j for pair p = (i, j), i < j."""
    ii, jj = np.triu_indices(n, k=1)
    D = np.zeros((ii.size, n))
    D[np.arange(ii.size), ii] = 1.0
    D[np.arange(ii.size), jj] = -1.0
    return D


def _separation_rows(forces_hat: np.ndarray, attachments: np.ndarray, settings: ConstraintSettings) -> tuple[np.ndarray, np.ndarray]:
    """Linearised separation rows at scaled forces F̂⁰ (N, 3): (R (P, 3N), rhs (P,)), R F̂ ≤ rhs.

    Written plainly (loops) on purpose: the allocator's vectorised version is checked
    against it through :func:`solve_full_qp`. In units of d_min, the predicted position
    r_i(F) = g_i + L0 u_i + F_i/k is linearised at F⁰ as c_i + M_i F_i with
    c_i = g_i + L0 u⁰_i and M_i = (L0/|F⁰_i|)(I − u⁰_i u⁰_iᵀ) + I/k, and each pair must meet
    n_ij·(r_i − r_j) ≥ d_min, n_ij the unit vector between the predicted positions at F⁰.
    """
    d = settings.min_separation_m
    n = forces_hat.shape[0]
    c_len = settings.cable_length_m / d
    c_k = settings.tension_max_N / (settings.cable_stiffness_N_per_m * d)
    t = np.maximum(np.linalg.norm(forces_hat, axis=1), settings.tension_min_N / settings.tension_max_N)
    u = forces_hat / t[:, None]
    centre = attachments / d + c_len * u
    r = centre + c_k * forces_hat
    rows, rhs = [], []
    for i in range(n):
        for j in range(i + 1, n):
            delta = r[i] - r[j] + _SEPARATION_BIAS * (attachments[i] - attachments[j]) / d
            nrm = delta / np.linalg.norm(delta)
            row = np.zeros(3 * n)
            for k, sign in ((i, -1.0), (j, 1.0)):
                M = c_len / t[k] * (np.eye(3) - np.outer(u[k], u[k])) + c_k * np.eye(3)
                row[3 * k : 3 * k + 3] = sign * (M @ nrm)
            rows.append(row)
            rhs.append(nrm @ (centre[i] - centre[j]) - 1.0)
    return np.array(rows), np.array(rhs)


def predicted_helicopter_positions_body(attachments: np.ndarray, forces_body: np.ndarray, cable_length_m: float, stiffness_N_per_m: float) -> np.ndarray:
    """(N, 3) FRD, m: helicopter CG relative to the payload CG, g_i + (L0 + |F_i|/k) F_i/|F_i|.

    The SPEC §3.3 model that the separation rows are linearised from.
    """
    forces = np.asarray(forces_body, dtype=float)
    t = np.linalg.norm(forces, axis=1)
    return np.asarray(attachments, dtype=float) + ((cable_length_m + t / stiffness_N_per_m) / t)[:, None] * forces


def _check_attachments(attachments: np.ndarray) -> np.ndarray:
    g = np.array(attachments, dtype=float)
    if g.ndim != 2 or g.shape[1] != 3 or g.shape[0] < 3:
        raise ValueError(f"attachments must have shape (N, 3) with N >= 3, got {g.shape}")
    if not np.all(np.isfinite(g)):
        raise ValueError("attachments must be finite")
    if np.any(np.hypot(g[:, 0], g[:, 1]) < 1e-9):
        raise ValueError("every attachment point needs a horizontal offset from the CG (it defines the cable azimuth)")
    if np.linalg.matrix_rank(geometry_matrix(g)) < 6:
        raise ValueError("attachments give a rank-deficient geometry matrix G (collinear points?)")
    return g


def _tension_rows(
    alpha: float | np.ndarray, attachment_dirs: np.ndarray, settings: ConstraintSettings, polyhedron: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Tension rows on the stacked scaled forces: (R (N(M+1), 3N), rhs (N(M+1),)), R F̂ ≤ rhs.

    Per cable: the M facets of the inner polyhedron of |F_i| ≤ T_max, aligned with
    d(α_i, attachment azimuth) (α a scalar or (N,)), then F_iz ≤ −T_min.
    """
    if polyhedron is None:
        polyhedron = tension_polyhedron(settings.polyhedron_azimuths, settings.polyhedron_ring_polar_deg)
    normals, offsets = polyhedron
    n, m1 = attachment_dirs.shape[0], normals.shape[0] + 1
    frames = _cable_frames(alpha, attachment_dirs)
    R = np.zeros((n * m1, 3 * n))
    for i in range(n):
        R[i * m1 : i * m1 + m1 - 1, 3 * i : 3 * i + 3] = normals @ frames[i]
        R[i * m1 + m1 - 1, 3 * i + 2] = 1.0
    per_cable = np.append(offsets - _BOUND_MARGIN, -(settings.tension_min_N / settings.tension_max_N + _BOUND_MARGIN))
    return R, np.tile(per_cable, n)
