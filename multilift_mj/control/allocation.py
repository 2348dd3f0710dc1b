"""Cable-force allocation: the middle control layer (SPEC §3.2).

Everything here is in the payload body frame (FRD: x forward, y right, z down), SI.
``F_i`` is the force cable *i* exerts on the payload at its attachment point ``g_i``;
cables hang up from the payload, so a taut cable has ``F_iz < 0``. The wrench at the
payload CG is ``w = [F; M] = G @ F_stack`` with ``G = geometry_matrix(g)`` (6, 3N).

Method (two steps, SPEC §3.2)
-----------------------------
1. Least-norm solution ``F_LN = Gᵀ(GGᵀ)⁻¹ w`` (the pseudo-inverse is precomputed).
2. Null-space correction ``F = F_LN + Ñ f``, ``Ñ`` (3N, 3N−6) an orthonormal basis of
   the null space of ``G``, so ``G F = w`` holds to round-off whatever ``f`` is. ``f``
   solves a QP: one persistent, warm-started ProxSuite dense QP per allocator.

Cost::

    J = Σ_i |F_i|²  +  angle_weight · Σ_i [ (e1_i·F_i)² + azimuth_weight_ratio · (e2_i·F_i)² ]

with, for the commanded cable angle α and the linearisation azimuth β_i,
``d_i = (sinα cosβ_i, sinα sinβ_i, −cosα)`` (desired cable direction),
``e1_i = (cosα cosβ_i, cosα sinβ_i, sinα)`` (⊥ d_i, in its vertical plane) and
``e2_i = (−sinβ_i, cosβ_i, 0)`` (horizontal, ⊥ d_i). ``e1_i·F_i`` is the linearised
angle residual ``e_β·F_i − tanα·(−F_iz)`` times cosα: for a cable of tension T that is
δ off the commanded angle it equals T·sinδ, so the term is in N² like the fuel term
and ``angle_weight`` is dimensionless. β_i is the azimuth of the horizontal part of
the previous answer (of the attachment point at the first call; a 1e-9·T_max bias
towards the attachment azimuth keeps it defined when that part vanishes). At a fixed
point ``e2_i·F_i = 0`` and ``e1_i·F_i = cosα|F_ih| − sinα(−F_iz)``, so the fixed point
is a stationary point of the *nonlinear* angle cost; the e2 term only damps azimuth
changes from one call to the next.

Constraints (linear in f, all written as upper bounds ``R F̂ ≤ rhs``):

- ``−F_iz ≥ T_min``: implies ``|F_i| ≥ T_min`` (conservative); keeps cables taut.
- ``|F_i| ≤ T_max`` through an *inner* polyhedron of the ball (:func:`tension_polyhedron`):
  the convex hull of points on the sphere, so the true bound is guaranteed. It is
  aligned with the commanded angle at the attachment azimuth, so its rows only change
  with α; with the default rings it allows ≥ 99.3 % of T_max within 10° of that
  direction, ≥ 97 % within 30° and ≥ 91 % within 60°.
- Helicopter separation ≥ d_min, pairwise, on the predicted helicopter positions
  relative to the payload, ``r_i(F) = g_i + (L0 + |F_i|/k) F_i/|F_i|`` (SPEC §3.3):
  the separating hyperplane of the previous answer's predicted positions,
  ``n_ij·(r_i − r_j) ≥ d_min`` with ``n_ij = (r_i⁰ − r_j⁰)/|r_i⁰ − r_j⁰|``, and r_i linearised
  at the previous answer with its true Jacobian,
  ``r_i ≈ g_i + L0 u_i⁰ + [(L0/|F_i⁰|)(I − u_i⁰u_i⁰ᵀ) + I/k] F_i``. Any r meeting the row has
  ``|r_i − r_j| ≥ d_min`` (Cauchy–Schwarz); only the linearisation of r_i is approximate.
  Not the simpler "freeze s_i = L0/|F_i⁰| + 1/k in r_i = g_i + s_i F_i": that model has
  a helicopter move outwards by L0/|F| per newton of extra tension (4 mm/N at 16 kN,
  L0 = 65 m) instead of 1/k (0.03 mm/N), so the QP "separates" helicopters by raising
  tensions; with six cables at 20° the iteration then oscillated at 19–23 m instead of
  reaching 26 m. Rigid motion keeps distances, so the body frame suffices.

Forces are scaled by T_max inside (QP data O(1), solver tolerances relative to T_max),
separation rows by d_min.

Speed: for a fixed linearisation the unconstrained optimum is a linear map of the
wrench, ``F̂ = K w``; K, and the constraint rows mapped through it, are rebuilt only
when the previous answer has moved by more than ``relinearisation_tol`` since the last
rebuild. With ``unconstrained_shortcut`` that map is tried first and returned when it
meets every row — it then *is* the QP's unique optimum (KKT with all multipliers
zero). With ``active_set_shortcut`` the rows ProxSuite last found active are tried
next: the optimum with those rows as equalities (one small Cholesky solve), returned
only when it meets every row and its multipliers are ≥ 0 — the KKT conditions of the
whole QP, so again its unique optimum, to round-off instead of ProxSuite's tolerance.
ProxSuite runs when neither certificate holds (the active set changed, or a fallback).

Fallbacks (never an exception, never a NaN in the loop; ``feasible`` is False for all):

``AllocationStatus.LEAST_SQUARES``
    the QP failed and ``min |G F − w|² + ε|F|²`` inside the tension bounds (full 3N
    variables, a second persistent ProxSuite QP) leaves a wrench error: the wrench is
    out of reach, and that best-in-the-least-squares-sense answer is returned. While
    it stays out of reach the next calls try this QP first (ProxSuite does not detect
    the main QP's infeasibility quickly; it runs to ``max_iter``).
``AllocationStatus.SEPARATION_DROPPED``
    the QP failed but the wrench fits the tension bounds: solved again without the
    separation rows (wrench exact, tension bounds held, separation not enforced).
``AllocationStatus.CLIPPED_LEAST_NORM``
    the least-squares QP failed too: F_LN with each tension clipped into
    [T_min, T_max].
``AllocationStatus.INVALID_INPUT``
    non-finite wrench or a cable angle outside (0, 90°): the previous answer (or every
    cable at T_min along its desired direction) is returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import qpsolvers
import scipy.linalg
from numpy.lib.stride_tricks import as_strided
from proxsuite import proxqp
from scipy.spatial import ConvexHull

from multilift_mj.constants import CABLE_TENSION_MAX_N, MIN_SEPARATION_M
from multilift_mj.geometry import geometry_matrix
from multilift_mj.jit import njit

__all__ = [
    "AllocationInfeasibleError",
    "AllocationResult",
    "AllocationStatus",
    "AllocatorSettings",
    "CableForceAllocator",
    "predicted_helicopter_positions_body",
    "solve_full_qp",
    "tension_polyhedron",
]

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
# Wrench error (units of T_max, 0.27 N) above which the least-squares fallback proves
# the wrench out of reach inside the tension bounds; its ε-regularisation and its
# solver tolerance alone leave below 1e-6.
_LS_FEASIBLE_RESIDUAL = 1e-5


class AllocationStatus(StrEnum):
    """How an allocation was obtained. Compares equal to its string value."""

    OK = "ok"
    SEPARATION_DROPPED = "fallback_separation_dropped"
    LEAST_SQUARES = "fallback_least_squares"
    CLIPPED_LEAST_NORM = "fallback_clipped_least_norm"
    INVALID_INPUT = "fallback_invalid_input"


class AllocationInfeasibleError(RuntimeError):
    """:func:`solve_full_qp` found no solution (qpsolvers returned None)."""


@dataclass(frozen=True)
class AllocatorSettings:
    """Parameters of the cable-force allocation QP (SPEC §3.2).

    Defaults and why:

    - ``tension_min_N = 1000``: > 0 keeps every cable taut with a margin for the
      closed loop; 16 % of the hover tension of the lightest case (2000 kg on four
      cables at 37°: 6.1 kN), 0.1 m of stretch on its softest cable (k = 9651 N/m).
    - ``tension_max_N``: the helicopter's external-load capacity (SPEC §2.3).
    - ``angle_weight = 1000`` (dimensionless, see the module docstring): in steady
      hover the fuel term pulls the cables towards the vertical and leaves
      ``tan α_achieved = tan α · w cos²α / (1 + w cos²α)``; w = 1000 gives −0.045° at
      α = 37° (w = 100: −0.44°). A cable 1° off its angle then costs as much as
      raising that cable's squared tension by 30 %.
    - ``azimuth_weight_ratio = 0.1``: relative weight of the horizontal component
      perpendicular to the linearisation azimuth. It vanishes at a fixed point and only
      damps azimuth changes between calls; small, so the iteration converges in a few.
    - ``enforce_separation = True``; ``min_separation_m = 26`` (SPEC §3.2). Either off
      (False or 0) removes the separation rows.
    - ``cable_length_m = 50``, ``cable_stiffness_N_per_m = 38604``: the 4-helicopter
      transport cable (SPEC §2.2: k = E·A/L0, E = 15000 MPa, d = 12.8 mm, L0 = 50 m).
      Simulations pass their own.
    - ``polyhedron_azimuths = 8``, ``polyhedron_ring_polar_deg = (12, 30, 55, 90, 135)``:
      48 facets per cable, see :func:`tension_polyhedron` and the module docstring.
    - ``least_squares_regularisation = 1e-8``: ε of the least-squares fallback (forces
      scaled by T_max), just enough to make its Hessian positive definite.
      ``least_squares_eps_abs = 1e-7`` (2.7 mN): that Hessian is singular but for ε, and
      at 1e-9 ProxSuite needed up to 10⁴ iterations (150 ms) or failed; at 1e-7 it
      takes under 40.
    - ``eps_abs = 1e-9``, ``eps_rel = 0``: absolute ProxSuite tolerance on forces
      scaled by T_max, i.e. 2.7e-5 N (qpsolvers' ProxQP default, 1e-3, is far too loose).
    - ``max_iter = 100`` (outer), ``max_iter_in = 100`` (inner, per outer): solves take
      a handful; the caps bound the cost of a pathological call (a retry or fallback
      then runs) at about 10⁴ iterations per solve instead of ProxSuite's 1.5·10⁷.
    - ``unconstrained_shortcut = True``: see the module docstring. Off: ProxSuite
      solves every call (same answers to its tolerance, several times slower).
    - ``active_set_shortcut = True``: see the module docstring (needs the
      unconstrained shortcut's map). Off: ProxSuite solves every call in which a
      constraint binds (~200 µs instead of a few).
    - ``relinearisation_tol = 1e-3``: the linearisation (azimuths, H, separation
      hyperplanes, the map K) is rebuilt when some cable force of the previous answer
      has moved by more than this fraction of its magnitude since the last rebuild;
      otherwise the last linearisation point (within 0.1 %) is kept. That bounds the
      azimuth lag by 1e-3/sinα rad (0.1° at 37°), a second-order effect on the cable
      angle, and the frozen-scale error of the predicted helicopter positions by
      1e-3·L0 (5 cm at 50 m) on top of the one-step lag that linearising at the
      previous answer has anyway. Rebuilding costs about three times a call without
      it. 0 rebuilds whenever the previous answer moved at all (strictly "linearise
      at the previous answer").
    """

    tension_min_N: float = 1000.0
    tension_max_N: float = CABLE_TENSION_MAX_N
    angle_weight: float = 1000.0
    azimuth_weight_ratio: float = 0.1
    min_separation_m: float = MIN_SEPARATION_M
    enforce_separation: bool = True
    cable_length_m: float = 50.0
    cable_stiffness_N_per_m: float = 38604.0
    polyhedron_azimuths: int = 8
    polyhedron_ring_polar_deg: tuple[float, ...] = (12.0, 30.0, 55.0, 90.0, 135.0)
    least_squares_regularisation: float = 1e-8
    least_squares_eps_abs: float = 1e-7
    eps_abs: float = 1e-9
    eps_rel: float = 0.0
    max_iter: int = 100
    max_iter_in: int = 100
    unconstrained_shortcut: bool = True
    active_set_shortcut: bool = True
    relinearisation_tol: float = 1e-3

    def __post_init__(self) -> None:
        def bad(name: str, value: object, why: str) -> ValueError:
            return ValueError(f"AllocatorSettings.{name} = {value!r}: {why}")

        for name in ("tension_min_N", "tension_max_N", "cable_length_m", "cable_stiffness_N_per_m", "eps_abs", "least_squares_eps_abs", "least_squares_regularisation"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise bad(name, v, "must be finite and > 0")
        if self.tension_min_N >= self.tension_max_N:
            raise bad("tension_min_N", self.tension_min_N, f"must be < tension_max_N = {self.tension_max_N}")
        for name in ("angle_weight", "azimuth_weight_ratio", "min_separation_m", "eps_rel", "relinearisation_tol"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise bad(name, v, "must be finite and >= 0")
        if self.polyhedron_azimuths < 3:
            raise bad("polyhedron_azimuths", self.polyhedron_azimuths, "must be >= 3")
        rings = tuple(float(r) for r in self.polyhedron_ring_polar_deg)
        if not rings or any(not 0.0 < r < 180.0 for r in rings) or any(b <= a for a, b in zip(rings, rings[1:])):
            raise bad("polyhedron_ring_polar_deg", self.polyhedron_ring_polar_deg, "must be strictly increasing, each in (0, 180) deg")
        for name in ("max_iter", "max_iter_in"):
            if getattr(self, name) < 1:
                raise bad(name, getattr(self, name), "must be >= 1")
        _, offsets = tension_polyhedron(self.polyhedron_azimuths, rings)
        if self.tension_min_N >= offsets.min() * self.tension_max_N:
            raise bad("tension_min_N", self.tension_min_N, "leaves no room inside the tension polyhedron")


@dataclass
class AllocationResult:
    """One allocation. Arrays are fresh (safe to keep).

    forces_body:     (N, 3) FRD, N — force of each cable on the payload at its attachment.
    tensions:        (N,) N — |F_i|.
    wrench_achieved: (6,) [F (N); M (N·m)] body frame, G @ F.
    feasible:        True only for status 'ok'; False whenever a fallback was used.
    status:          an :class:`AllocationStatus` (a str).
    iterations:      ProxSuite iterations summed over the QPs solved in this call
                     (0 when a shortcut answered: the unconstrained optimum or
                     the certified active set).
    """

    forces_body: np.ndarray
    tensions: np.ndarray
    wrench_achieved: np.ndarray
    feasible: bool
    status: str
    iterations: int


# --------------------------------------------------------------------------------------
# Building blocks shared by the allocator and the full-variable reference QP, so that
# both pose the same optimisation.
# --------------------------------------------------------------------------------------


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


def _cable_frames(alpha: float, horizontal: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rows [d_i, e1_i, e2_i] (body frame) for cable angle α and unit azimuth vectors (N, 2)."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    cb, sb = horizontal[:, 0], horizontal[:, 1]
    frames = np.zeros((horizontal.shape[0], 3, 3))
    frames[:, 0] = np.column_stack([sa * cb, sa * sb, np.full_like(cb, -ca)])
    frames[:, 1] = np.column_stack([ca * cb, ca * sb, np.full_like(cb, sa)])
    frames[:, 2] = np.column_stack([-sb, cb, np.zeros_like(cb)])
    return frames


def _horizontal_directions(forces_hat: np.ndarray, attachment_dirs: np.ndarray) -> np.ndarray:
    """(N, 2): unit azimuth vector of each force's horizontal part (biased, see _AZIMUTH_BIAS)."""
    v = forces_hat[:, :2] + _AZIMUTH_BIAS * attachment_dirs
    return v / np.hypot(v[:, 0], v[:, 1])[:, None]


def _initial_linearisation(forces_ln_hat: np.ndarray, alpha: float, attachment_dirs: np.ndarray, tension_min_hat: float) -> np.ndarray:
    """(N, 3) scaled forces to linearise about when there is no previous answer.

    Each cable along its desired direction d(α, β_i), carrying the vertical part of
    F_LN (at least T_min): the hover answer to first order.
    """
    vertical = np.maximum(-forces_ln_hat[:, 2], tension_min_hat)
    return _cable_frames(alpha, attachment_dirs)[:, 0] * (vertical / math.cos(alpha))[:, None]


def _pair_difference(n: int) -> np.ndarray:
    """(P, N), P = N(N−1)/2: row p is +1 at i and −1 at j for pair p = (i, j), i < j."""
    ii, jj = np.triu_indices(n, k=1)
    D = np.zeros((ii.size, n))
    D[np.arange(ii.size), ii] = 1.0
    D[np.arange(ii.size), jj] = -1.0
    return D


def _separation_rows(forces_hat: np.ndarray, attachments: np.ndarray, settings: AllocatorSettings) -> tuple[np.ndarray, np.ndarray]:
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
    alpha: float, attachment_dirs: np.ndarray, settings: AllocatorSettings, polyhedron: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Tension rows on the stacked scaled forces: (R (N(M+1), 3N), rhs (N(M+1),)), R F̂ ≤ rhs.

    Per cable: the M facets of the inner polyhedron of |F_i| ≤ T_max, aligned with
    d(α, attachment azimuth), then F_iz ≤ −T_min.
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


# --------------------------------------------------------------------------------------
# Compiled kernels of the allocator's hot path (the allocator's methods and the compiled
# run loop both call these, so there is one implementation). Block structure is used
# explicitly: Rblk is block diagonal (2×3 per cable), a tension row touches one cable's
# three columns, a separation row two cables'.
# --------------------------------------------------------------------------------------


@njit
def _cholesky_solve(H, Bm, X):
    """X = H⁻¹ Bm for symmetric positive definite H (n, n), Bm (n, k). Returns False
    (X untouched) if H is not positive definite."""
    n = H.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = H[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    kc = Bm.shape[1]
    Y = np.empty((n, kc))
    for c in range(kc):
        for i in range(n):
            t = Bm[i, c]
            for k in range(i):
                t -= L[i, k] * Y[k, c]
            Y[i, c] = t / L[i, i]
        for i in range(n - 1, -1, -1):
            t = Y[i, c]
            for k in range(i + 1, n):
                t -= L[k, i] * X[k, c]
            X[i, c] = t / L[i, i]
    return True


@njit
def _relinearise_kernel(F_lin, dirs0_bias, ca_sw, e2_ratio, Rblk, null, pinv_neg, B, H, Qw_neg, K,
                        sep, tmin_hat, c_len, c_k, g_scaled, dg_bias, pairs, R, rhs, n_tension):
    """Angle rows (into Rblk), H = I + BᵀB, Qw_neg = Bᵀ Rblk pinv_neg, the separation rows
    (into R, rhs) and K = H⁻¹ Qw_neg at the scaled forces F_lin (N, 3). Returns whether H
    was positive definite (K valid)."""
    n = F_lin.shape[0]
    nf = null.shape[1]
    for i in range(n):
        hx = F_lin[i, 0] + dirs0_bias[i, 0]
        hy = F_lin[i, 1] + dirs0_bias[i, 1]
        hk = ca_sw / math.hypot(hx, hy)
        e1x, e1y = hx * hk, hy * hk
        Rblk[2 * i, 3 * i] = e1x
        Rblk[2 * i, 3 * i + 1] = e1y
        Rblk[2 * i + 1, 3 * i] = e1y * -e2_ratio
        Rblk[2 * i + 1, 3 * i + 1] = e1x * e2_ratio
    # B = Rblk Ñ and Rp = Rblk pinv_neg, block by block.
    Rp = np.empty((2 * n, 6))
    for i in range(n):
        for r in range(2):
            row = 2 * i + r
            a0, a1, a2 = Rblk[row, 3 * i], Rblk[row, 3 * i + 1], Rblk[row, 3 * i + 2]
            for c in range(nf):
                B[row, c] = a0 * null[3 * i, c] + a1 * null[3 * i + 1, c] + a2 * null[3 * i + 2, c]
            for c in range(6):
                Rp[row, c] = a0 * pinv_neg[3 * i, c] + a1 * pinv_neg[3 * i + 1, c] + a2 * pinv_neg[3 * i + 2, c]
    for a in range(nf):
        for b in range(a, nf):
            t = 1.0 if a == b else 0.0
            for r in range(2 * n):
                t += B[r, a] * B[r, b]
            H[a, b] = t
            H[b, a] = t
        for c in range(6):
            t = 0.0
            for r in range(2 * n):
                t += B[r, a] * Rp[r, c]
            Qw_neg[a, c] = t
    if sep:
        t = np.empty(n)
        U = np.empty((n, 3))
        centre = np.empty((n, 3))
        rp = np.empty((n, 3))
        for i in range(n):
            ti = math.hypot(math.hypot(F_lin[i, 0], F_lin[i, 1]), F_lin[i, 2])
            ti = max(ti, tmin_hat)
            t[i] = ti
            for j in range(3):
                U[i, j] = F_lin[i, j] / ti
                centre[i, j] = U[i, j] * c_len + g_scaled[i, j]
                rp[i, j] = F_lin[i, j] * c_k + centre[i, j]
        for p in range(pairs.shape[0]):
            i, j = pairs[p, 0], pairs[p, 1]
            dx = rp[i, 0] - rp[j, 0] + dg_bias[p, 0]
            dy = rp[i, 1] - rp[j, 1] + dg_bias[p, 1]
            dz = rp[i, 2] - rp[j, 2] + dg_bias[p, 2]
            dn = math.hypot(math.hypot(dx, dy), dz)
            nx, ny, nz = dx / dn, dy / dn, dz / dn
            row = n_tension + p
            R[row, :] = 0.0
            # Block k of the row: −D_pk M_k n, M_k n = (a_k + c_k) n − a_k (u_k·n) u_k.
            for k, sign in ((i, 1.0), (j, -1.0)):
                ak = c_len / t[k]
                un = nx * U[k, 0] + ny * U[k, 1] + nz * U[k, 2]
                ca = -sign * (ak + c_k)
                cb = un * ak * sign
                R[row, 3 * k] = ca * nx + cb * U[k, 0]
                R[row, 3 * k + 1] = ca * ny + cb * U[k, 1]
                R[row, 3 * k + 2] = ca * nz + cb * U[k, 2]
            rhs[row] = nx * (centre[i, 0] - centre[j, 0]) + ny * (centre[i, 1] - centre[j, 1]) + nz * (centre[i, 2] - centre[j, 2]) - 1.0
    return _cholesky_solve(H, Qw_neg, K)


@njit
def _shortcut_map(null, K, pinv, R, n_tension, rows_per_cable, pairs, K_full, RK):
    """K_full = Ñ K + pinv (3N, 6) and RK = R K_full, using the row sparsity."""
    m3, nf = null.shape
    for r in range(m3):
        for c in range(6):
            t = pinv[r, c]
            for k in range(nf):
                t += null[r, k] * K[k, c]
            K_full[r, c] = t
    n = m3 // 3
    for i in range(n):
        for q in range(rows_per_cable):
            row = i * rows_per_cable + q
            for c in range(6):
                RK[row, c] = R[row, 3 * i] * K_full[3 * i, c] + R[row, 3 * i + 1] * K_full[3 * i + 1, c] + R[row, 3 * i + 2] * K_full[3 * i + 2, c]
    for p in range(R.shape[0] - n_tension):
        row = n_tension + p
        i, j = pairs[p, 0], pairs[p, 1]
        for c in range(6):
            t = 0.0
            for k in (i, j):
                t += R[row, 3 * k] * K_full[3 * k, c] + R[row, 3 * k + 1] * K_full[3 * k + 1, c] + R[row, 3 * k + 2] * K_full[3 * k + 2, c]
            RK[row, c] = t


@njit
def _linearisation_is_current(F_lin, F_ref, ref_tol2):
    """Every cable of the previous answer within the relative tolerance of F_ref."""
    for i in range(F_lin.shape[0]):
        d0, d1, d2 = F_lin[i, 0] - F_ref[i, 0], F_lin[i, 1] - F_ref[i, 1], F_lin[i, 2] - F_ref[i, 2]
        if not d0 * d0 + d1 * d1 + d2 * d2 <= ref_tol2[i]:
            return False
    return True


@njit
def _try_shortcut(RK, rhs, K_full, w, F_sol):
    """F̂ = K_full w into F_sol if it meets every row (R F̂ ≤ rhs); returns whether it did."""
    for r in range(RK.shape[0]):
        t = RK[r, 0] * w[0] + RK[r, 1] * w[1] + RK[r, 2] * w[2] + RK[r, 3] * w[3] + RK[r, 4] * w[4] + RK[r, 5] * w[5]
        if not t <= rhs[r]:
            return False
    for r in range(K_full.shape[0]):
        F_sol[r] = K_full[r, 0] * w[0] + K_full[r, 1] * w[1] + K_full[r, 2] * w[2] + K_full[r, 3] * w[3] + K_full[r, 4] * w[4] + K_full[r, 5] * w[5]
    return True



@njit
def _refresh_linearisation(a) -> None:
    """`CableForceAllocator._relinearise` on its `kernel_args`: the kernel above, then the
    shortcut map K_full, RK (if H was positive definite) and the new reference point."""
    (flags, F_lin, F_ref, ref_tol2, rel_tol2, dirs0_bias, ca_sw, e2_ratio, Rblk, null, pinv_neg, B, H, Qw_neg, K,
     sep, tmin_hat, c_len, c_k, g_scaled, dg_bias, pairs, R, rhs, n_tension, rows_per_cable, pinv, K_full, RK,
     F_sol, t_max, shortcut, active, n_active, active_on) = a  # fmt: skip
    ok = _relinearise_kernel(F_lin, dirs0_bias, ca_sw, e2_ratio, Rblk, null, pinv_neg, B, H, Qw_neg, K,
                             sep, tmin_hat, c_len, c_k, g_scaled, dg_bias, pairs, R, rhs, n_tension)  # fmt: skip
    flags[FLAG_SHORTCUT_OK] = ok
    if ok and shortcut:
        _shortcut_map(null, K, pinv, R, n_tension, rows_per_cable, pairs, K_full, RK)
    for i in range(F_lin.shape[0]):
        t2 = 0.0
        for j in range(3):
            F_ref[i, j] = F_lin[i, j]
            t2 += F_lin[i, j] * F_lin[i, j]
        ref_tol2[i] = t2 * rel_tol2
    flags[FLAG_LIN_VALID] = 1
    flags[FLAG_QP_DATA_STALE] = 1



#: Tolerances of the active-set certificate (forces scaled by T_max, so 2.7e-8 N): a
#: multiplier may be this negative, a row this far over its bound (the rows already
#: sit _BOUND_MARGIN inside the hard limits), without losing the certificate.
_KKT_TOL = 1e-12


@njit
def _row_times(R, row, n_tension, rows_per_cable, pairs, x):
    """R[row] @ x for a stacked (3N,) vector x, using the row's sparsity."""
    if row < n_tension:
        i = row // rows_per_cable
        return R[row, 3 * i] * x[3 * i] + R[row, 3 * i + 1] * x[3 * i + 1] + R[row, 3 * i + 2] * x[3 * i + 2]
    i, j = pairs[row - n_tension, 0], pairs[row - n_tension, 1]
    return (R[row, 3 * i] * x[3 * i] + R[row, 3 * i + 1] * x[3 * i + 1] + R[row, 3 * i + 2] * x[3 * i + 2]
            + R[row, 3 * j] * x[3 * j] + R[row, 3 * j + 1] * x[3 * j + 1] + R[row, 3 * j + 2] * x[3 * j + 2])  # fmt: skip


@njit
def _try_active_set(w, a) -> bool:
    """The QP's optimum if the remembered active rows are its active set: solve
    H f + C_Aᵀλ = −q, C_A f = u_A (C = R Ñ, u = rhs − R F̂_LN, q = −Qw_neg w), then
    certify λ ≥ 0 and R F̂ ≤ rhs for every row (KKT of the whole QP). Writes F̂ into
    F_sol and returns True, else returns False (nothing certified)."""
    null, pinv, K, R, rhs, n_tension, rows_per_cable, pairs, F_sol, H = a[9], a[26], a[14], a[22], a[23], a[24], a[25], a[21], a[29], a[12]
    active, n_active, enabled = a[32], a[33], a[34]  # rows, most important first
    m = n_active[0]
    if not enabled or m == 0:
        return False
    n3, nf = null.shape
    F_ln = np.empty(n3)
    for r in range(n3):
        F_ln[r] = pinv[r, 0] * w[0] + pinv[r, 1] * w[1] + pinv[r, 2] * w[2] + pinv[r, 3] * w[3] + pinv[r, 4] * w[4] + pinv[r, 5] * w[5]
    f0 = np.empty(nf)
    for c in range(nf):
        f0[c] = K[c, 0] * w[0] + K[c, 1] * w[1] + K[c, 2] * w[2] + K[c, 3] * w[3] + K[c, 4] * w[4] + K[c, 5] * w[5]
    # C_A (m, nf) and u_A: rows of R mapped through Ñ.
    CA_T = np.empty((nf, m))
    rhs_l = np.empty((m, 1))
    col = np.empty(n3)
    for q in range(m):
        row = active[q]
        for c in range(nf):
            for r in range(n3):
                col[r] = null[r, c]
            CA_T[c, q] = _row_times(R, row, n_tension, rows_per_cable, pairs, col)
        u_r = rhs[row] - _row_times(R, row, n_tension, rows_per_cable, pairs, F_ln)
        t = -u_r
        for c in range(nf):
            t += CA_T[c, q] * f0[c]
        rhs_l[q, 0] = t  # C_A f0 − u_A
    Y = np.empty((nf, m))  # H⁻¹ C_Aᵀ
    if not _cholesky_solve(H, CA_T, Y):
        return False
    S = np.empty((m, m))
    for p in range(m):
        for q in range(m):
            t = 0.0
            for c in range(nf):
                t += CA_T[c, p] * Y[c, q]
            S[p, q] = t
    # Degenerate vertices (more active rows than independent ones, e.g. two facets of
    # each cable's polyhedron at once) are common: keep a linearly independent subset,
    # in the remembered order (largest multiplier first), by a Cholesky of S that
    # skips rows with a vanishing pivot. The skipped rows get multiplier 0 and are
    # checked like every other row below.
    L = np.zeros((m, m))
    sel = np.empty(m, dtype=np.int64)
    k = 0
    for q in range(m):
        for p in range(k):
            t = S[sel[p], q]
            for r in range(p):
                t -= L[p, r] * L[k, r]
            L[k, p] = t / L[p, p]
        d = S[q, q]
        for r in range(k):
            d -= L[k, r] * L[k, r]
        if d > 1e-10 * S[q, q] and d > 0.0:
            L[k, k] = math.sqrt(d)
            sel[k] = q
            k += 1
        else:
            for r in range(k):
                L[k, r] = 0.0
    lam = np.empty(k)
    for p in range(k):  # L L^T λ = (C_A f0 − u_A)[sel]
        t = rhs_l[sel[p], 0]
        for r in range(p):
            t -= L[p, r] * lam[r]
        lam[p] = t / L[p, p]
    for p in range(k - 1, -1, -1):
        t = lam[p]
        for r in range(p + 1, k):
            t -= L[r, p] * lam[r]
        lam[p] = t / L[p, p]
    for p in range(k):
        if lam[p] < -_KKT_TOL:
            return False
    f = f0.copy()
    for c in range(nf):
        for p in range(k):
            f[c] -= Y[c, sel[p]] * lam[p]
    F = F_ln.copy()
    for r in range(n3):
        for c in range(nf):
            F[r] += null[r, c] * f[c]
    for row in range(R.shape[0]):
        if not _row_times(R, row, n_tension, rows_per_cable, pairs, F) <= rhs[row] + _KKT_TOL:
            return False
    F_sol[:] = F
    return True

@njit
def compiled_allocate(w, a, forces) -> bool:
    """`CableForceAllocator.allocate` (on its `kernel_args`) where it needs no solver: the
    linearisation refreshed if the previous answer moved, then the unconstrained
    shortcut. Writes `forces` (N, 3) N and returns True, or returns False without an
    answer (a constraint binds, a fallback is active, a non-finite wrench, no previous
    answer): then `allocate` must run. The caller checks that the cable angle is the
    allocator's current one."""
    flags, F_lin, F_ref, ref_tol2, K_full, RK, rhs, F_sol, t_max, shortcut = a[0], a[1], a[2], a[3], a[27], a[28], a[23], a[29], a[30], a[31]
    s = 0.0
    for j in range(6):
        s += w[j] * w[j]
    if not (shortcut and math.isfinite(s)) or not flags[FLAG_HAS_PREV] or flags[FLAG_OUT_OF_REACH]:
        return False
    if not (flags[FLAG_LIN_VALID] and _linearisation_is_current(F_lin, F_ref, ref_tol2)):
        _refresh_linearisation(a)
    if not (flags[FLAG_SHORTCUT_OK] and (_try_shortcut(RK, rhs, K_full, w, F_sol) or _try_active_set(w, a))):
        return False
    # = CableForceAllocator._finish with status OK
    for i in range(F_lin.shape[0]):
        for j in range(3):
            F_lin[i, j] = F_sol[3 * i + j]
            forces[i, j] = F_sol[3 * i + j] * t_max
    flags[FLAG_QP_WARM] = flags[FLAG_QP_WARM_NEXT]
    flags[FLAG_QP_WARM_NEXT] = 0
    flags[FLAG_OUT_OF_REACH] = 0
    return True

class _PersistentQP:
    """One ProxSuite dense QP kept for the allocator's lifetime, with its warm-start state.

    ProxSuite 0.8 facts this wrapper encodes (checked on this project's problems):
    WARM_START_WITH_PREVIOUS_RESULT before the first solve after ``init`` reads an
    uninitialised workspace (it segfaulted on the least-squares QP), so that solve
    starts cold; and warm-started from a result of a different problem it sometimes
    declares a feasible problem PRIMAL_INFEASIBLE after one iteration (its certificate
    looks at multiplier increments), so a failed warm solve is retried cold once.
    """

    def __init__(self, n: int, n_in: int, eps_abs: float, settings: AllocatorSettings) -> None:
        self.qp = proxqp.dense.QP(n, 0, n_in)
        st = self.qp.settings
        st.eps_abs = eps_abs
        st.eps_rel = settings.eps_rel
        st.max_iter = settings.max_iter
        st.max_iter_in = settings.max_iter_in
        st.verbose = False
        st.compute_timings = False
        self.n_in = n_in
        self.initialised = False
        self.has_result = False

    def init(self, H: np.ndarray, g: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray) -> None:
        self.qp.init(H, g, None, None, C, l, u)
        self.initialised = True
        self.has_result = False

    def solve(self, x0: np.ndarray | None = None, warm: bool = True) -> tuple[bool, int]:
        """Solve warm (from ``x0`` with zero multipliers, else the previous result) and, if
        that does not end SOLVED, once more cold. Returns (solved, iterations)."""
        qp, IG = self.qp, proxqp.InitialGuess
        iterations = 0
        if warm and (x0 is not None or self.has_result):
            if x0 is None:
                qp.settings.initial_guess = IG.WARM_START_WITH_PREVIOUS_RESULT
                qp.solve()
            else:
                qp.settings.initial_guess = IG.WARM_START
                qp.solve(x0, None, np.zeros(self.n_in))
            self.has_result = True
            iterations += qp.results.info.iter
            if self.solved:
                return True, iterations
        qp.settings.initial_guess = IG.NO_INITIAL_GUESS
        qp.solve()
        self.has_result = True
        iterations += qp.results.info.iter
        return self.solved, iterations

    @property
    def solved(self) -> bool:
        return self.qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED and bool(np.all(np.isfinite(self.qp.results.x)))

    @property
    def x(self) -> np.ndarray:
        return self.qp.results.x


# --------------------------------------------------------------------------------------
# The allocator
# --------------------------------------------------------------------------------------


#: Per-call state of the allocator kept in one int array (`_flags`), so that the compiled
#: run loop and the methods read and write the same flags.
_FLAG_NAMES = ("_has_prev", "_lin_valid", "_shortcut_ok", "_qp_data_stale", "_qp_warm", "_qp_warm_next", "_out_of_reach")
FLAG_HAS_PREV, FLAG_LIN_VALID, FLAG_SHORTCUT_OK, FLAG_QP_DATA_STALE, FLAG_QP_WARM, FLAG_QP_WARM_NEXT, FLAG_OUT_OF_REACH = range(len(_FLAG_NAMES))


_UNSET = object()


def _flag(i: int) -> property:
    return property(lambda self: bool(self._flags[i]), lambda self, v: self._flags.__setitem__(i, bool(v)))


class CableForceAllocator:
    """Null-space cable-force allocation with a persistent, warm-started ProxSuite QP.

    Create once per payload; call :meth:`allocate` at every control step. The previous
    answer is the linearisation point (cable azimuths, separation hyperplanes and
    scales) and the solvers' warm start, so consecutive calls must belong to one run;
    call :meth:`reset` between runs.
    """

    _has_prev = _flag(FLAG_HAS_PREV)
    _lin_valid = _flag(FLAG_LIN_VALID)
    _shortcut_ok = _flag(FLAG_SHORTCUT_OK)
    _qp_data_stale = _flag(FLAG_QP_DATA_STALE)
    _qp_warm = _flag(FLAG_QP_WARM)
    _qp_warm_next = _flag(FLAG_QP_WARM_NEXT)
    _out_of_reach = _flag(FLAG_OUT_OF_REACH)

    def __init__(self, attachments_body: np.ndarray, settings: AllocatorSettings | None = None) -> None:
        """attachments_body: (N, 3) FRD, m, N ≥ 3."""
        s = AllocatorSettings() if settings is None else settings
        g = _check_attachments(attachments_body)
        self._flags = np.zeros(len(_FLAG_NAMES), dtype=np.int64)
        self.settings = s
        self.attachments_body = g
        n = g.shape[0]
        self.n_cables = n
        self._t_max = s.tension_max_N
        self._G = geometry_matrix(g)
        # F̂_LN = pinv @ w with forces scaled by T_max; GGᵀ is solved once, here.
        self._pinv = np.ascontiguousarray(np.linalg.solve(self._G @ self._G.T, self._G).T / s.tension_max_N)
        self._pinv_neg = -self._pinv
        self._null = np.ascontiguousarray(scipy.linalg.null_space(self._G))
        nf = self._null.shape[1]
        self._nf = nf
        self._dirs0 = _attachment_directions(g)
        self._tmin_hat = s.tension_min_N / s.tension_max_N
        self._sqrt_w = math.sqrt(s.angle_weight)
        self._sqrt_w_az = math.sqrt(s.angle_weight * s.azimuth_weight_ratio)
        self._polyhedron = tension_polyhedron(s.polyhedron_azimuths, s.polyhedron_ring_polar_deg)
        self._n_tension = n * (self._polyhedron[0].shape[0] + 1)

        self._sep = s.enforce_separation and s.min_separation_m > 0.0
        d_min = s.min_separation_m if self._sep else 1.0
        self._pair_diff = _pair_difference(n)
        n_pairs = self._pair_diff.shape[0] if self._sep else 0
        self._n_rows = self._n_tension + n_pairs
        self._g_scaled = g / d_min
        self._dg_bias = _SEPARATION_BIAS * (self._pair_diff @ self._g_scaled)
        self._c_len = s.cable_length_m / d_min
        self._c_k = s.tension_max_N / (s.cable_stiffness_N_per_m * d_min)

        # ---- pre-allocated data; allocate() only fills them ----
        # All constraint rows on the stacked scaled forces, R F̂ ≤ rhs: tension rows
        # (constant per α), then the separation rows (per linearisation).
        self._R = np.zeros((self._n_rows, 3 * n))
        self._rhs = np.zeros(self._n_rows)
        # Angle-residual rows, block diagonal (2N, 3N); `_rot` views its 2×3 diagonal
        # blocks [√w e1_i; √(wρ) e2_i]. The e1/e2 z entries are set per α, the rest per
        # linearisation.
        self._Rblk = np.zeros((2 * n, 3 * n))
        item = self._Rblk.itemsize
        self._rot = as_strided(self._Rblk, shape=(n, 2, 3), strides=(item * (6 * n + 3), item * 3 * n, item))
        self._B = np.zeros((2 * n, nf))  # Rblk Ñ: H = I + BᵀB
        self._H = np.zeros((nf, nf))
        self._Qw_neg = np.zeros((nf, 6))  # −Bᵀ Rblk pinv: q = Bᵀ b = −Qw_neg @ w
        self._K_full = np.zeros((3 * n, 6))  # unconstrained optimum F̂ = K_full @ w
        self._RK = np.zeros((self._n_rows, 6))  # R @ K_full
        self._q = np.zeros(nf)
        self._C = np.zeros((self._n_rows, nf))  # R Ñ, for ProxSuite
        self._l = np.full(self._n_rows, -np.inf)
        self._u = np.zeros(self._n_rows)
        self._F_ln = np.zeros(3 * n)
        self._F_ln3 = self._F_ln.reshape(n, 3)
        self._F_sol = np.zeros(3 * n)
        self._F_sol3 = self._F_sol.reshape(n, 3)
        self._F_lin = np.zeros((n, 3))  # scaled linearisation point: the previous answer
        self._F_ref = np.zeros((n, 3))  # the point the linearisation was last built at
        self._ref_tol2 = np.zeros(n)  # (relinearisation_tol·|F̂_ref,i|)²
        self._dirs0_bias = _AZIMUTH_BIAS * self._dirs0

        self._K = np.zeros((nf, 6))  # H⁻¹ Qw_neg: unconstrained f = K w
        self._active = np.zeros(2 * nf, dtype=np.int64)  # rows ProxSuite last found active
        self._n_active = np.zeros(1, dtype=np.int64)
        self._pairs = np.ascontiguousarray(np.column_stack(np.triu_indices(n, 1)), dtype=np.int64)
        self._rows_per_cable = self._polyhedron[0].shape[0] + 1

        self._alpha: float | None = None
        self._ca_sw = self._e2_ratio = math.nan  # set with the cable angle
        self.reset()

    # ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the previous answer and the solvers' warm starts."""
        self._has_prev = False
        self._lin_valid = False
        self._shortcut_ok = False
        self._qp = _PersistentQP(self._nf, self._n_rows, self.settings.eps_abs, self.settings)
        self._qp_data_stale = True
        self._qp_warm = self._qp_warm_next = False
        self._out_of_reach = False
        self._n_active[0] = 0
        self._ls_residual = math.inf
        self._qp_ls = _PersistentQP(3 * self.n_cables, self._n_tension, self.settings.least_squares_eps_abs, self.settings)
        self._ls_needs_init = True

    @property
    def linearisation_forces_body(self) -> np.ndarray | None:
        """(N, 3) FRD, N: the point the next call linearises about (None before the first)."""
        if not self._has_prev:
            return None
        current = self._lin_valid and self._linearisation_current()
        return (self._F_ref if current else self._F_lin) * self._t_max

    def _set_cable_angle(self, alpha: float) -> None:
        """Rebuild what depends on α alone: the tension rows and the constant angle-row entries."""
        R_t, rhs_t = _tension_rows(alpha, self._dirs0, self.settings, self._polyhedron)
        self._R[: self._n_tension] = R_t
        self._rhs[: self._n_tension] = rhs_t
        self._rot[:, 0, 2] = self._sqrt_w * math.sin(alpha)
        self._ca_sw = self._sqrt_w * math.cos(alpha)
        # e2 = √(wρ)(−sinβ, cosβ) = ratio·(−e1_y, e1_x) with e1_xy = √w cosα (cosβ, sinβ).
        self._e2_ratio = self._sqrt_w_az / self._ca_sw
        self._alpha = alpha
        self._lin_valid = False
        self._ls_needs_init = True
        self._n_active[0] = 0

    def kernel_args(self) -> tuple:
        """The allocator's arrays and constants for `_refresh_linearisation` and
        `compiled_allocate`, in order (valid until the cable angle changes)."""
        if getattr(self, "_kernel_args_alpha", _UNSET) != self._alpha:
            self._kernel_args = (
                self._flags, self._F_lin, self._F_ref, self._ref_tol2, self.settings.relinearisation_tol**2,
                self._dirs0_bias, self._ca_sw, self._e2_ratio, self._Rblk, self._null, self._pinv_neg, self._B,
                self._H, self._Qw_neg, self._K, self._sep, self._tmin_hat, self._c_len, self._c_k, self._g_scaled,
                self._dg_bias, self._pairs, self._R, self._rhs, self._n_tension, self._rows_per_cable, self._pinv,
                self._K_full, self._RK, self._F_sol, self._t_max, bool(self.settings.unconstrained_shortcut),
                self._active, self._n_active, bool(self.settings.unconstrained_shortcut and self.settings.active_set_shortcut),
            )  # fmt: skip
            self._kernel_args_alpha = self._alpha
        return self._kernel_args

    def _relinearise(self) -> None:
        """Rebuild the angle rows, H, the separation rows and the map K at the previous answer."""
        _refresh_linearisation(self.kernel_args())

    def _linearisation_current(self) -> bool:
        """Whether every cable of the previous answer is within the relative tolerance of F_ref."""
        return _linearisation_is_current(self._F_lin, self._F_ref, self._ref_tol2)

    # ---------------------------------------------------------------------------------

    def allocate(self, wrench_body: np.ndarray, cable_angle_rad: float) -> AllocationResult:
        """Cable forces realising ``wrench_body`` with cables near ``cable_angle_rad``.

        wrench_body: (6,) [F (N); M (N·m)] at the payload CG, payload body frame FRD.
        cable_angle_rad: commanded angle between each cable and the payload's −z axis.
        Never raises on numbers and never returns non-finite values (see the fallbacks
        in the module docstring); raises ValueError only for a wrongly shaped wrench.
        """
        w = np.asarray(wrench_body, dtype=float)
        if w.shape != (6,):
            raise ValueError(f"wrench_body must have shape (6,), got {w.shape}")
        alpha = float(cable_angle_rad)
        # One dot product catches NaN and inf (and overflow) anywhere in the wrench.
        if not (math.isfinite(float(w @ w)) and 0.0 < alpha < 0.5 * math.pi):
            return self._invalid_input()
        if alpha != self._alpha:
            self._set_cable_angle(alpha)
        if not self._has_prev:
            np.dot(self._pinv, w, out=self._F_ln)
            self._F_lin[:] = _initial_linearisation(self._F_ln3, alpha, self._dirs0, self._tmin_hat)
            self._has_prev = True
        if not (self._lin_valid and self._linearisation_current()):
            self._relinearise()

        if self._out_of_reach:
            # The last wrench did not fit the tension bounds: while that lasts, the cheap
            # least-squares QP answers (ProxSuite does not detect the main QP's
            # infeasibility quickly: it runs to max_iter).
            ls_ok, iterations = self._solve_least_squares(w)
            if ls_ok and self._ls_residual > _LS_FEASIBLE_RESIDUAL:
                return self._finish_least_squares(iterations)
            if not ls_ok:
                return self._finish(self._clipped_least_norm_of(w), AllocationStatus.CLIPPED_LEAST_NORM, iterations)

        if self._shortcut_ok and self.settings.unconstrained_shortcut:
            if _try_shortcut(self._RK, self._rhs, self._K_full, w, self._F_sol) or _try_active_set(w, self.kernel_args()):
                return self._finish(self._F_sol3, AllocationStatus.OK, 0)

        # ---- ProxSuite on f: C = R Ñ, u = rhs − R F̂_LN, q = Bᵀ b ----
        np.dot(self._pinv, w, out=self._F_ln)
        np.dot(self._Qw_neg, w, out=self._q)
        np.negative(self._q, out=self._q)
        np.dot(self._R, self._F_ln, out=self._u)
        np.subtract(self._rhs, self._u, out=self._u)
        qp = self._qp
        if not qp.initialised:
            np.dot(self._R, self._null, out=self._C)
            qp.init(self._H, self._q, self._C, self._l, self._u)
        elif self._qp_data_stale:
            np.dot(self._R, self._null, out=self._C)
            qp.qp.update(H=self._H, g=self._q, C=self._C, u=self._u)
        else:
            qp.qp.update(g=self._q, u=self._u)
        self._qp_data_stale = False
        if self._qp_warm:
            ok, iterations = qp.solve()
        else:
            # Its last result belongs to an older problem (the shortcut answered since):
            # start from this call's unconstrained optimum, no active constraint.
            ok, iterations = qp.solve(self._K @ w if self._shortcut_ok else None)
        if ok:
            self._qp_warm_next = True
            self._remember_active_set(qp)
            return self._finish_null_space(qp.x, AllocationStatus.OK, iterations)
        return self._fallback(w, iterations)

    def _remember_active_set(self, qp: "_PersistentQP") -> None:
        """The rows with a multiplier above 1e-9 of the largest (at most 2·nf, largest
        first) for the next calls' active-set shortcut."""
        z = qp.qp.results.z
        top = float(z.max()) if z.size else 0.0
        rows = np.flatnonzero(z > 1e-9 * top) if top > 0.0 else np.zeros(0, dtype=np.int64)
        rows = rows[np.argsort(-z[rows], kind="stable")][: self._active.size]
        self._active[: rows.size] = rows
        self._n_active[0] = rows.size

    # ---------------------------------------------------------------------------------

    def _finish_null_space(self, f: np.ndarray, status: AllocationStatus, iterations: int) -> AllocationResult:
        np.dot(self._null, f, out=self._F_sol)
        self._F_sol += self._F_ln
        return self._finish(self._F_sol3, status, iterations)

    def _finish(self, forces_hat: np.ndarray, status: AllocationStatus, iterations: int) -> AllocationResult:
        """Package scaled forces (N, 3) and keep them as the next linearisation point."""
        self._F_lin[:] = forces_hat
        # The main QP's last result is a good warm start only if it is this call's answer.
        self._qp_warm, self._qp_warm_next = self._qp_warm_next, False
        self._out_of_reach = status is AllocationStatus.LEAST_SQUARES and self._ls_residual > _LS_FEASIBLE_RESIDUAL
        forces = forces_hat * self._t_max
        return AllocationResult(
            forces_body=forces,
            tensions=np.sqrt(np.einsum("ij,ij->i", forces, forces)),
            wrench_achieved=self._G @ forces.reshape(-1),
            feasible=status is AllocationStatus.OK,
            status=status,
            iterations=int(iterations),
        )

    def _fallback(self, w: np.ndarray, iterations: int) -> AllocationResult:
        """The main QP failed: least squares decides whether the wrench fits the tension bounds.

        If it does not, the least-squares answer is returned (and tried first at the next
        call, which spares the doomed main QP while the wrench stays out of reach). If it
        does, the main QP is solved once more without the separation rows; should that
        fail too, the least-squares answer (wrench error below 1e-5·T_max) is returned.
        """
        ls_ok, more = self._solve_least_squares(w)
        iterations += more
        if not ls_ok:
            return self._finish(self._clipped_least_norm(), AllocationStatus.CLIPPED_LEAST_NORM, iterations)
        if self._ls_residual > _LS_FEASIBLE_RESIDUAL:
            return self._finish_least_squares(iterations)
        if self._sep:
            qp = self._qp
            self._u[self._n_tension :] = np.inf
            qp.qp.update(u=self._u)
            ok, more = qp.solve(warm=False)
            iterations += more
            if ok:
                self._qp_warm_next = True
                return self._finish_null_space(qp.x, AllocationStatus.SEPARATION_DROPPED, iterations)
        return self._finish_least_squares(iterations)

    def _solve_least_squares(self, w: np.ndarray) -> tuple[bool, int]:
        """min ½|G F̂ − ŵ|² + ½ε|F̂|² inside the tension rows (full 3N variables); sets _ls_residual.

        H = GᵀG + εI and the tension rows are constant for a given α, so only the linear
        term changes from call to call.
        """
        ls = self._qp_ls
        w_hat = w / self._t_max
        g_ls = -(self._G.T @ w_hat)
        if self._ls_needs_init:
            H_ls = self._G.T @ self._G + self.settings.least_squares_regularisation * np.eye(3 * self.n_cables)
            n_t = self._n_tension
            ls.init(H_ls, g_ls, self._R[:n_t].copy(), self._l[:n_t].copy(), self._rhs[:n_t].copy())
            self._ls_needs_init = False
        else:
            ls.qp.update(g=g_ls)
        ok, iterations = ls.solve()
        if not ok:
            self._ls_needs_init = True
            self._ls_residual = math.inf
        else:
            self._ls_residual = float(np.linalg.norm(self._G @ ls.x - w_hat))
        return ok, iterations

    def _finish_least_squares(self, iterations: int) -> AllocationResult:
        return self._finish(self._qp_ls.x.reshape(self.n_cables, 3), AllocationStatus.LEAST_SQUARES, iterations)

    def _hanging_guess(self) -> np.ndarray:
        """(N, 3) scaled: every cable at T_min along its desired direction."""
        alpha = self._alpha if self._alpha is not None else math.radians(30.0)
        return _initial_linearisation(np.zeros((self.n_cables, 3)), alpha, self._dirs0, self._tmin_hat)

    def _clipped_least_norm_of(self, w: np.ndarray) -> np.ndarray:
        np.dot(self._pinv, w, out=self._F_ln)
        return self._clipped_least_norm()

    def _clipped_least_norm(self) -> np.ndarray:
        """(N, 3) scaled: F̂_LN with each tension clipped into [T_min, T_max]; always finite."""
        F = self._F_ln3.copy()
        if not np.all(np.isfinite(F)):
            return self._hanging_guess()
        t = np.linalg.norm(F, axis=1)
        # A zero cable force has no direction: hang that cable vertically.
        zero = t < 1e-12
        F[zero] = np.array([0.0, 0.0, -1.0])
        t[zero] = 1.0
        return F * (np.clip(t, self._tmin_hat, 1.0 - _BOUND_MARGIN) / t)[:, None]

    def _invalid_input(self) -> AllocationResult:
        """Non-finite wrench or cable angle outside (0, 90°): repeat the previous answer."""
        F = self._F_lin.copy() if self._has_prev and np.all(np.isfinite(self._F_lin)) else self._hanging_guess()
        return self._finish(F, AllocationStatus.INVALID_INPUT, 0)


# --------------------------------------------------------------------------------------
# Reference: the same QP in the full 3N variables, through qpsolvers
# --------------------------------------------------------------------------------------

# Tight tolerances per solver (qpsolvers forwards keyword options verbatim; its ProxQP
# default of 1e-3 is far too loose for a cross-check). Unknown solvers get none.
_SOLVER_TOLERANCES: dict[str, dict[str, float | bool | int]] = {
    "proxqp": {"eps_abs": 1e-11, "eps_rel": 0.0},
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "polish": True, "max_iter": 200000},
    "clarabel": {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12},
    "piqp": {"eps_abs": 1e-11, "eps_rel": 1e-12},
    "cvxopt": {"abstol": 1e-12, "reltol": 1e-12, "feastol": 1e-12},
    "ecos": {"abstol": 1e-12, "reltol": 1e-12, "feastol": 1e-12},
    "scs": {"eps_abs": 1e-10, "eps_rel": 1e-10},
}


def solve_full_qp(
    attachments: np.ndarray,
    wrench: np.ndarray,
    cable_angle_rad: float,
    settings: AllocatorSettings | None = None,
    solver: str = "proxqp",
    azimuths: np.ndarray | None = None,
    linearisation_forces: np.ndarray | None = None,
) -> np.ndarray:
    """The allocator's optimisation in all 3N cable-force variables, G F = w as an equality.

    For cross-checks and solver comparisons, not for the control loop.

    attachments: (N, 3) FRD, m. wrench: (6,) [N; N·m], body frame. solver: a name in
    ``qpsolvers.available_solvers``. Linearisation point, as in the allocator:
    ``linearisation_forces`` (N, 3) FRD, N if given (pass
    ``allocator.linearisation_forces_body`` to reproduce the allocator's next call);
    else every cable along d(α, β_i) carrying F_LN's vertical part (the allocator's
    first call). ``azimuths`` (N,) rad, if given, override the angle-term azimuths β_i.

    Returns (N, 3) FRD, N. Raises AllocationInfeasibleError if the solver finds none.
    """
    s = AllocatorSettings() if settings is None else settings
    g = _check_attachments(attachments)
    n = g.shape[0]
    w_hat = np.asarray(wrench, dtype=float) / s.tension_max_N
    alpha = float(cable_angle_rad)
    G = geometry_matrix(g)
    dirs0 = _attachment_directions(g)
    if linearisation_forces is None:
        f_ln = (np.linalg.solve(G @ G.T, G).T @ w_hat).reshape(n, 3)
        f_lin = _initial_linearisation(f_ln, alpha, dirs0, s.tension_min_N / s.tension_max_N)
    else:
        f_lin = np.asarray(linearisation_forces, dtype=float) / s.tension_max_N
    if azimuths is None:
        horizontal = _horizontal_directions(f_lin, dirs0)
    else:
        beta = np.asarray(azimuths, dtype=float)
        horizontal = np.column_stack([np.cos(beta), np.sin(beta)])

    # Cost ½ F̂ᵀ P F̂, P = I + Σ_i (w e1_i e1_iᵀ + wρ e2_i e2_iᵀ), block diagonal.
    frames = _cable_frames(alpha, horizontal)
    P = np.eye(3 * n)
    for i in range(n):
        e1, e2 = frames[i, 1], frames[i, 2]
        P[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] += s.angle_weight * (np.outer(e1, e1) + s.azimuth_weight_ratio * np.outer(e2, e2))
    q = np.zeros(3 * n)

    A_in, b_in = _tension_rows(alpha, dirs0, s)
    if s.enforce_separation and s.min_separation_m > 0.0:
        sep, rhs = _separation_rows(f_lin, g, s)
        A_in, b_in = np.vstack([A_in, sep]), np.concatenate([b_in, rhs])

    x = qpsolvers.solve_qp(P, q, A_in, b_in, G, w_hat, solver=solver, **_SOLVER_TOLERANCES.get(solver, {}))
    if x is None or not np.all(np.isfinite(x)):
        raise AllocationInfeasibleError(f"solver {solver!r} found no allocation for wrench {np.asarray(wrench, dtype=float).tolist()}")
    return x.reshape(n, 3) * s.tension_max_N
