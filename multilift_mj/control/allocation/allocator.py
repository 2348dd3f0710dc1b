"""Cable-force allocation: the middle control layer (SPEC §3.2), `CableForceAllocator`.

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

with, for the commanded cable angle α (one for all cables, or α_i per cable: read α as
α_i in cable i's terms) and the linearisation azimuth β_i,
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
    non-finite wrench or a cable angle outside (0, 90°) (or angles of the wrong shape):
    the previous answer (or every cable at T_min along its desired direction) is returned.
"""


from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import scipy.linalg
from numpy.lib.stride_tricks import as_strided
from proxsuite import proxqp

from multilift_mj.control.allocation.constraints import (
    _AZIMUTH_BIAS,
    _BOUND_MARGIN,
    _SEPARATION_BIAS,
    _attachment_directions,
    _check_attachments,
    _initial_linearisation,
    _pair_difference,
    _tension_rows,
    tension_polyhedron,
)
from multilift_mj.control.allocation.kernels import (
    FLAG_HAS_PREV,
    FLAG_LIN_VALID,
    FLAG_NAMES,
    FLAG_OUT_OF_REACH,
    FLAG_QP_DATA_STALE,
    FLAG_QP_WARM,
    FLAG_QP_WARM_NEXT,
    FLAG_SHORTCUT_OK,
    AllocatorKernelState,
    _linearisation_is_current,
    _refresh_linearisation,
    _try_active_set,
    _try_shortcut,
)
from multilift_mj.control.allocation.settings import AllocatorSettings
from multilift_mj.geometry import geometry_matrix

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

    def __init__(self, attachments_body: np.ndarray, settings: AllocatorSettings | None = None, tension_scale: np.ndarray | None = None) -> None:
        """attachments_body: (N, 3) FRD, m, N ≥ 3. tension_scale: (N,) in (0, 1], each
        cable's upper tension bound as a fraction of settings.tension_max_N (a helicopter
        with degraded thrust, `run.faults`); None = every cable at tension_max_N."""
        s = AllocatorSettings() if settings is None else settings
        g = _check_attachments(attachments_body)
        self._flags = np.zeros(len(FLAG_NAMES), dtype=np.int64)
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
        # Per-cable bounds scale that cable's polyhedron facets (not its T_min row).
        self._rhs_scale = None
        if tension_scale is not None:
            scale = np.asarray(tension_scale, dtype=float)
            if scale.shape != (n,) or not np.all((scale > 0.0) & (scale <= 1.0)):
                raise ValueError(f"tension_scale must have shape ({n},) with entries in (0, 1], got {tension_scale!r}")
            facets = self._polyhedron[0].shape[0]
            self._rhs_scale = np.column_stack([np.repeat(scale[:, None], facets, axis=1), np.ones(n)]).reshape(-1)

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

        self._alpha: np.ndarray | None = None  # (N,) the cable angles the rows are built for
        self._alpha_version = 0  # bumped whenever they change (kernel_state validity)
        self._ca_sw = self._e2_ratio = np.full(n, math.nan)  # set with the cable angles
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

    def _set_cable_angle(self, alpha: np.ndarray) -> None:
        """Rebuild what depends on the angles α_i (N,) alone: the tension rows and the constant angle-row entries."""
        R_t, rhs_t = _tension_rows(alpha, self._dirs0, self.settings, self._polyhedron)
        if self._rhs_scale is not None:
            rhs_t = rhs_t * self._rhs_scale
        self._R[: self._n_tension] = R_t
        self._rhs[: self._n_tension] = rhs_t
        self._rot[:, 0, 2] = [self._sqrt_w * math.sin(a) for a in alpha]
        self._ca_sw = np.array([self._sqrt_w * math.cos(a) for a in alpha])
        # e2 = √(wρ)(−sinβ, cosβ) = ratio·(−e1_y, e1_x) with e1_xy = √w cosα (cosβ, sinβ).
        self._e2_ratio = self._sqrt_w_az / self._ca_sw
        self._alpha = alpha.copy()
        self._alpha_version += 1
        self._lin_valid = False
        self._ls_needs_init = True
        self._n_active[0] = 0

    @property
    def cable_angle_rad(self) -> np.ndarray | None:
        """(N,) the cable angles the allocator's rows are built for (the last valid call's),
        rad; None before the first call."""
        return None if self._alpha is None else self._alpha.copy()

    def angles(self, cable_angle_rad: float | np.ndarray) -> np.ndarray | None:
        """(N,) float64 angles from a scalar or per-cable angles; None if the shape is wrong."""
        a = np.asarray(cable_angle_rad, dtype=float)
        if a.ndim == 0:
            return np.full(self.n_cables, float(a))
        return np.array(a, dtype=float) if a.shape == (self.n_cables,) else None

    def kernel_state(self) -> AllocatorKernelState:
        """The allocator's arrays and constants for the compiled kernels
        (`compiled_allocate`, the relinearisation), by name; the arrays are the
        allocator's own, which the kernels update in place. Valid until the cable angles
        change (compare :attr:`cable_angle_rad`); the same object until then."""
        if getattr(self, "_kernel_state_alpha", _UNSET) != self._alpha_version:
            s = self.settings
            self._kernel_state = AllocatorKernelState(
                flags=self._flags, F_lin=self._F_lin, F_ref=self._F_ref, ref_tol2=self._ref_tol2,
                rel_tol2=s.relinearisation_tol**2, dirs0_bias=self._dirs0_bias, ca_sw=self._ca_sw,
                e2_ratio=self._e2_ratio, Rblk=self._Rblk, null=self._null, pinv_neg=self._pinv_neg, B=self._B,
                H=self._H, Qw_neg=self._Qw_neg, K=self._K, sep=self._sep, tmin_hat=self._tmin_hat,
                c_len=self._c_len, c_k=self._c_k, g_scaled=self._g_scaled, dg_bias=self._dg_bias,
                pairs=self._pairs, R=self._R, rhs=self._rhs, n_tension=self._n_tension,
                rows_per_cable=self._rows_per_cable, pinv=self._pinv, K_full=self._K_full, RK=self._RK,
                F_sol=self._F_sol, t_max=self._t_max, shortcut=bool(s.unconstrained_shortcut),
                active=self._active, n_active=self._n_active,
                active_on=bool(s.unconstrained_shortcut and s.active_set_shortcut),
            )  # fmt: skip
            self._kernel_state_alpha = self._alpha_version
        return self._kernel_state

    #: Deprecated alias of :meth:`kernel_state` (the compiled run loop still calls it).
    kernel_args = kernel_state

    def _relinearise(self) -> None:
        """Rebuild the angle rows, H, the separation rows and the map K at the previous answer."""
        _refresh_linearisation(self.kernel_state())

    def _linearisation_current(self) -> bool:
        """Whether every cable of the previous answer is within the relative tolerance of F_ref."""
        return _linearisation_is_current(self._F_lin, self._F_ref, self._ref_tol2)

    # ---------------------------------------------------------------------------------

    def allocate(self, wrench_body: np.ndarray, cable_angle_rad: float | np.ndarray) -> AllocationResult:
        """Cable forces realising ``wrench_body`` with cables near ``cable_angle_rad``.

        wrench_body: (6,) [F (N); M (N·m)] at the payload CG, payload body frame FRD.
        cable_angle_rad: commanded angle between each cable and the payload's −z axis, rad:
        one for all (a scalar) or one per cable ((N,), a layout of `multilift_mj.layout`).
        Never raises on numbers and never returns non-finite values (see the fallbacks
        in the module docstring); raises ValueError only for a wrongly shaped wrench.
        """
        w = np.asarray(wrench_body, dtype=float)
        if w.shape != (6,):
            raise ValueError(f"wrench_body must have shape (6,), got {w.shape}")
        alpha = self.angles(cable_angle_rad)
        # One dot product catches NaN and inf (and overflow) anywhere in the wrench.
        if alpha is None or not (math.isfinite(float(w @ w)) and np.all((alpha > 0.0) & (alpha < 0.5 * math.pi))):
            return self._invalid_input()
        if self._alpha is None or not np.array_equal(alpha, self._alpha):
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
            if _try_shortcut(self._RK, self._rhs, self._K_full, w, self._F_sol) or _try_active_set(w, self.kernel_state()):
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
            # ProxSuite's answer varies within its tolerance with the heap addresses of its
            # workspace (Eigen's vectorised loops peel by alignment: ~1e-9 N from one process
            # to the next, issue 32); the exact optimum of the active set it found depends on
            # the problem alone, so a run repeats bit for bit wherever that set certifies.
            if _try_active_set(w, self.kernel_state()):
                return self._finish(self._F_sol3, AllocationStatus.OK, iterations)
            return self._finish_null_space(qp.x, AllocationStatus.OK, iterations)
        return self._fallback(w, iterations)

    def _remember_active_set(self, qp: "_PersistentQP") -> None:
        """The rows with a multiplier above 1e-9 of the largest (at most 2·nf, largest
        first) for the next calls' active-set shortcut."""
        z = qp.qp.results.z
        top = float(z.max()) if z.size else 0.0
        rows = np.flatnonzero(z > 1e-9 * top) if top > 0.0 else np.zeros(0, dtype=np.int64)
        # largest first by the multiplier to 6 digits, then by row: the order must not
        # follow ProxSuite's last digits (they vary from process to process)
        rows = rows[np.lexsort((rows, -np.round(z[rows] / top, 6)))][: self._active.size] if rows.size else rows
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

        H = GᵀG + εI and the tension rows are constant for given angles, so only the linear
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
