"""Compiled kernels of the allocator's hot path (SPEC §3.2).

`CableForceAllocator`'s methods and the compiled run loop both call these, so there is
one implementation. They work on the allocator's arrays and constants, handed over as
one :class:`AllocatorKernelState` (``CableForceAllocator.kernel_state()``) and read by
field name; the arrays are the allocator's own, mutated in place. Block structure is
used explicitly: Rblk is block diagonal (2×3 per cable), a tension row touches one
cable's three columns, a separation row two cables'. Forces are scaled by T_max.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.control.linalg import cholesky, cholesky_solve, skipping_cholesky, solve_selected
from multilift_mj.jit import njit

#: Per-call state of the allocator kept in one int array (`AllocatorKernelState.flags`),
#: so that the compiled run loop and the allocator's methods read and write the same
#: flags; the allocator exposes them as the properties named here.
FLAG_NAMES = ("_has_prev", "_lin_valid", "_shortcut_ok", "_qp_data_stale", "_qp_warm", "_qp_warm_next", "_out_of_reach")
FLAG_HAS_PREV, FLAG_LIN_VALID, FLAG_SHORTCUT_OK, FLAG_QP_DATA_STALE, FLAG_QP_WARM, FLAG_QP_WARM_NEXT, FLAG_OUT_OF_REACH = range(len(FLAG_NAMES))

#: Tolerances of the active-set certificate (forces scaled by T_max, so 2.7e-8 N): a
#: multiplier may be this negative, a row this far over its bound (the rows already
#: sit _BOUND_MARGIN inside the hard limits), without losing the certificate.
_KKT_TOL = 1e-12


class AllocatorKernelState(NamedTuple):
    """The allocator's arrays and constants the kernels read (and whose arrays they
    write in place), valid until the cable angles change. N cables, nf = 3N − 6
    null-space directions, M constraint rows; forces scaled by T_max, separation
    geometry by d_min."""

    flags: np.ndarray  #: (7,) int64, indexed by the FLAG_* constants
    F_lin: np.ndarray  #: (N, 3) linearisation point: the previous answer
    F_ref: np.ndarray  #: (N, 3) the point the linearisation was last built at
    ref_tol2: np.ndarray  #: (N,) (relinearisation_tol·|F̂_ref,i|)²
    rel_tol2: float  #: relinearisation_tol²
    dirs0_bias: np.ndarray  #: (N, 2) azimuth bias towards the attachment directions
    ca_sw: np.ndarray  #: (N,) √w cosα_i
    e2_ratio: np.ndarray  #: (N,) √(wρ) / (√w cosα_i)
    Rblk: np.ndarray  #: (2N, 3N) angle-residual rows, block diagonal
    null: np.ndarray  #: (3N, nf) Ñ, orthonormal null-space basis of G
    pinv_neg: np.ndarray  #: (3N, 6) −pinv
    B: np.ndarray  #: (2N, nf) Rblk Ñ
    H: np.ndarray  #: (nf, nf) I + BᵀB
    Qw_neg: np.ndarray  #: (nf, 6) Bᵀ Rblk pinv_neg
    K: np.ndarray  #: (nf, 6) H⁻¹ Qw_neg: unconstrained f = K w
    sep: bool  #: separation rows enforced
    tmin_hat: float  #: T_min / T_max
    c_len: float  #: L0 / d_min
    c_k: float  #: T_max / (k d_min)
    g_scaled: np.ndarray  #: (N, 3) attachments / d_min
    dg_bias: np.ndarray  #: (P, 3) separation-normal bias per pair
    pairs: np.ndarray  #: (P, 2) int64 cable pairs (i < j)
    R: np.ndarray  #: (M, 3N) constraint rows R F̂ ≤ rhs: tension, then separation
    rhs: np.ndarray  #: (M,)
    n_tension: int  #: number of tension rows
    rows_per_cable: int  #: tension rows per cable (polyhedron facets + 1)
    pinv: np.ndarray  #: (3N, 6) F̂_LN = pinv w
    K_full: np.ndarray  #: (3N, 6) unconstrained optimum F̂ = K_full w
    RK: np.ndarray  #: (M, 6) R K_full
    F_sol: np.ndarray  #: (3N,) the answer
    t_max: float  #: T_max, N
    shortcut: bool  #: settings.unconstrained_shortcut
    active: np.ndarray  #: (2nf,) int64 rows ProxSuite last found active, largest multiplier first
    n_active: np.ndarray  #: (1,) int64 how many of `active` are set
    active_on: bool  #: unconstrained_shortcut and active_set_shortcut


@njit
def _cholesky_solve(H, Bm, X):
    """X = H⁻¹ Bm for symmetric positive definite H (n, n), Bm (n, k). Returns False
    (X untouched) if H is not positive definite."""
    n = H.shape[0]
    L = np.zeros((n, n))
    if not cholesky(H, L):
        return False
    for c in range(Bm.shape[1]):
        cholesky_solve(L, Bm[:, c], X[:, c])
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
        hk = ca_sw[i] / math.hypot(hx, hy)
        e1x, e1y = hx * hk, hy * hk
        Rblk[2 * i, 3 * i] = e1x
        Rblk[2 * i, 3 * i + 1] = e1y
        Rblk[2 * i + 1, 3 * i] = e1y * -e2_ratio[i]
        Rblk[2 * i + 1, 3 * i + 1] = e1x * e2_ratio[i]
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
    """`CableForceAllocator._relinearise` on its `kernel_state`: the kernel above, then the
    shortcut map K_full, RK (if H was positive definite) and the new reference point."""
    flags, F_lin, F_ref, ref_tol2, rel_tol2 = a.flags, a.F_lin, a.F_ref, a.ref_tol2, a.rel_tol2
    ok = _relinearise_kernel(F_lin, a.dirs0_bias, a.ca_sw, a.e2_ratio, a.Rblk, a.null, a.pinv_neg, a.B, a.H, a.Qw_neg, a.K,
                             a.sep, a.tmin_hat, a.c_len, a.c_k, a.g_scaled, a.dg_bias, a.pairs, a.R, a.rhs, a.n_tension)  # fmt: skip
    flags[FLAG_SHORTCUT_OK] = ok
    if ok and a.shortcut:
        _shortcut_map(a.null, a.K, a.pinv, a.R, a.n_tension, a.rows_per_cable, a.pairs, a.K_full, a.RK)
    for i in range(F_lin.shape[0]):
        t2 = 0.0
        for j in range(3):
            F_ref[i, j] = F_lin[i, j]
            t2 += F_lin[i, j] * F_lin[i, j]
        ref_tol2[i] = t2 * rel_tol2
    flags[FLAG_LIN_VALID] = 1
    flags[FLAG_QP_DATA_STALE] = 1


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
    null, pinv, K, R, rhs, n_tension, rows_per_cable, pairs, F_sol, H = a.null, a.pinv, a.K, a.R, a.rhs, a.n_tension, a.rows_per_cable, a.pairs, a.F_sol, a.H
    active, n_active, enabled = a.active, a.n_active, a.active_on  # rows, most important first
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
    k = skipping_cholesky(S, m, L, sel, 1e-10)
    lam = np.empty(k)
    solve_selected(L, k, rhs_l[:, 0], sel, lam)  # L L^T λ = (C_A f0 − u_A)[sel]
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
    """`CableForceAllocator.allocate` (on its `kernel_state`) where it needs no solver: the
    linearisation refreshed if the previous answer moved, then the unconstrained
    shortcut. Writes `forces` (N, 3) N and returns True, or returns False without an
    answer (a constraint binds, a fallback is active, a non-finite wrench, no previous
    answer): then `allocate` must run. The caller checks that the cable angle is the
    allocator's current one."""
    flags, F_lin, F_ref, ref_tol2, K_full, RK, rhs, F_sol, t_max, shortcut = a.flags, a.F_lin, a.F_ref, a.ref_tol2, a.K_full, a.RK, a.rhs, a.F_sol, a.t_max, a.shortcut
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
