"""Compiled kernels of the hard-cone allocation (the method is described in the package
docstring, `multilift_mj.control.cone`). Forces in units of T_max, separations in units of
d_min; `ConeAllocator` (`.allocator`) calls the same kernels, so both paths give the same
numbers."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.control.linalg import cholesky, cholesky_solve, skipping_cholesky, solve_selected
from multilift_mj.jit import njit

# Margin (units of T_max) between the tension limits and the rows (as the soft allocator).
_BOUND_MARGIN = 1e-7
# Bias of a separating-hyperplane normal for coincident predicted positions (units of d_min).
_SEPARATION_BIAS = 1e-9
# KKT certificate tolerances (forces in units of T_max, separation in units of d_min).
_FEAS_TOL = 1e-10
_KKT_TOL = 1e-10
# Separation shortfall accepted at convergence (units of d_min: 26 nm at 26 m).
_SEP_TOL = 1e-9
# A pair's separation row is built only while its predicted separation is below
# (1 + this) d_min or it is in the working set; the others cannot bind in one step unless
# the step moves a helicopter by several metres, and the exact separations are checked
# after every step (a pair that came close is built at the next linearisation).
_SEP_ROW_MARGIN = 0.5
# Flags and info slots of the kernel state.
FLAG_HAS_PREV = 0
INFO_ANGLE_RESIDUAL, INFO_ITERATIONS, INFO_MIN_SEPARATION = 0, 1, 2


class ConeWork(NamedTuple):
    """Scratch of one SQP iteration (filled by `_linearise`, read by the step kernels)."""

    F: np.ndarray  # (3N,) current forces, units of T_max
    hn: np.ndarray  # (N,) |h_i|
    H: np.ndarray  # (nf, nf) Hessian of the subproblem
    Lc: np.ndarray  # (nf, nf) its Cholesky factor
    grad: np.ndarray  # (nf,)
    E: np.ndarray  # (N + m_in, nf) rows: N cone equalities, then the inequality rows (≤)
    e: np.ndarray  # (N + m_in,) right-hand sides
    df: np.ndarray  # (nf,) step
    lam: np.ndarray  # (N + m_in,) multipliers of the working rows, in working-set order
    sep: np.ndarray  # (P,) predicted separations at F, units of d_min
    F_ln: np.ndarray  # (3N,) least-norm forces of the call's wrench
    f: np.ndarray  # (nf,) iterate (committed to the state only on convergence)
    mu: np.ndarray  # (N,) iterate's cone multipliers
    ws: np.ndarray  # (m_in,) int64 iterate's working set
    curv: np.ndarray  # (N,) curvature coefficients used in H
    v1: np.ndarray  # (nf,) per-cable Ñᵢᵀe1ᵢ
    v2: np.ndarray  # (nf,) per-cable Ñᵢᵀe2ᵢ
    y0: np.ndarray  # (nf,) −H⁻¹ grad
    tmp: np.ndarray  # (nf,)
    col: np.ndarray  # (nf,)
    Y: np.ndarray  # (nf, nf) H⁻¹ Eᵀ of the working rows (at most nf of them)
    S: np.ndarray  # (nf, nf) E H⁻¹ Eᵀ
    Ls: np.ndarray  # (nf, nf) its pivoted Cholesky factor
    ts: np.ndarray  # (nf,)
    lam_s: np.ndarray  # (nf,)
    rows: np.ndarray  # (nf,) int64
    sel: np.ndarray  # (nf,) int64
    in_ws: np.ndarray  # (m_in,) bool
    tn: np.ndarray  # (N,) tensions (floored) for the separation rows
    U: np.ndarray  # (N, 3) unit cable directions
    rp: np.ndarray  # (N, 3) predicted helicopter positions, units of d_min
    row_on: np.ndarray  # (m_in,) bool: the inequality row was built (see _SEP_ROW_MARGIN)


class ConeState(NamedTuple):
    """A ConeAllocator's constants, state and scratch for compiled code (`cone_allocate`).

    Forces are in units of T_max, separations in units of d_min. Inequality rows: 0…N−1 the
    lower tension bounds, N…2N−1 the upper, 2N… one per helicopter pair (if ``sep``).
    """

    null: np.ndarray  # (3N, nf) orthonormal basis Ñ of null(G)
    pinv: np.ndarray  # (3N, 6) Gᵀ(GGᵀ)⁻¹ / T_max
    dirs0: np.ndarray  # (N, 2) attachment azimuths b_i
    g_scaled: np.ndarray  # (N, 3) attachments / d_min
    dg_bias: np.ndarray  # (P, 3) _SEPARATION_BIAS (g_i − g_j)/d_min
    pairs: np.ndarray  # (P, 2) int64
    alpha: np.ndarray  # (N,) cone angles the per-angle data below belong to
    ca: np.ndarray
    sa: np.ndarray
    pblk: np.ndarray  # (N, 3, 3) cost blocks wᵢ (I + ε MᵢᵀMᵢ), wᵢ = cos αᵢ / max cos α
    h0: np.ndarray  # (nf, nf) Σ Ñᵢᵀ pblkᵢ Ñᵢ
    f: np.ndarray  # (nf,) the previous answer's null-space coordinates
    mu: np.ndarray  # (N,) its cone multipliers
    active: np.ndarray  # (m_in,) int64 working set (inequality row ids), first n_active valid
    n_active: np.ndarray  # (1,) int64
    flags: np.ndarray  # int64: [has_prev]
    info: np.ndarray  # float64: [angle residual rad, iterations, min predicted separation m]
    t_max: float
    tmin_hat: float
    tmax_hat: np.ndarray  # (N,) each cable's upper tension bound (units of T_max, less the margin)
    eps: float
    rho: float
    angle_tol: float
    step_tol: float
    max_iter: int
    max_ws: int
    dbeta: float
    sep_on: bool
    c_len: float  # L0/d_min
    c_k: float  # T_max/(k d_min)
    d_min: float
    work: ConeWork


# --------------------------------------------------------------------------------------
# Kernels (compiled; `ConeAllocator` calls the same ones)
# --------------------------------------------------------------------------------------


@njit
def _set_angles(st, alpha):
    """Per-angle data: α, cos, sin, the cost blocks and h0."""
    n = alpha.shape[0]
    null = st.null
    nf = null.shape[1]
    c_max = 0.0
    for i in range(n):
        a = alpha[i]
        st.alpha[i] = a
        st.ca[i] = math.cos(a)
        st.sa[i] = math.sin(a)
        c_max = max(c_max, st.ca[i])
    for i in range(n):
        t = math.tan(st.alpha[i])
        bx, by = st.dirs0[i, 0], st.dirs0[i, 1]
        # equal-tension weight cos α_i / max cos α (exactly 1 at a common angle; package docstring)
        wt = st.ca[i] / c_max if c_max > 0.0 else 1.0
        # M = [[1, 0, t bx], [0, 1, t by]]; pblk = w (I + ε MᵀM)
        m0 = (1.0, 0.0, t * bx)
        m1 = (0.0, 1.0, t * by)
        for r in range(3):
            for c in range(3):
                st.pblk[i, r, c] = wt * ((1.0 if r == c else 0.0) + st.eps * (m0[r] * m0[c] + m1[r] * m1[c]))
    for a in range(nf):
        for b in range(nf):
            st.h0[a, b] = 0.0
    for i in range(n):
        for r in range(3):
            for c in range(3):
                p = st.pblk[i, r, c]
                if p == 0.0:
                    continue
                for a in range(nf):
                    na = null[3 * i + r, a] * p
                    for b in range(nf):
                        st.h0[a, b] += na * null[3 * i + c, b]


@njit
def _forces(null, F_ln, f, F):
    """F = F_LN + Ñ f."""
    for r in range(F.shape[0]):
        t = F_ln[r]
        for c in range(null.shape[1]):
            t += null[r, c] * f[c]
        F[r] = t


@njit
def _angle_residual(alpha, F):
    """max_i |θ_i − α_i| (rad) and whether every cable pulls upwards (F_iz < 0)."""
    worst = 0.0
    up = True
    for i in range(alpha.shape[0]):
        hn = math.hypot(F[3 * i], F[3 * i + 1])
        if not F[3 * i + 2] < 0.0:
            up = False
        d = abs(math.atan2(hn, -F[3 * i + 2]) - alpha[i])
        if not d <= worst:
            worst = d
    return worst, up


@njit
def _separations(g_scaled, pairs, c_len, c_k, tmin_hat, F, r, out):
    """Predicted pairwise separations (units of d_min) at F into out (positions into r
    (N, 3)); returns the minimum."""
    n = g_scaled.shape[0]
    for i in range(n):
        t = max(math.sqrt(F[3 * i] ** 2 + F[3 * i + 1] ** 2 + F[3 * i + 2] ** 2), tmin_hat)
        s = c_len / t + c_k
        for j in range(3):
            r[i, j] = g_scaled[i, j] + s * F[3 * i + j]
    lo = math.inf
    for p in range(pairs.shape[0]):
        i, j = pairs[p, 0], pairs[p, 1]
        d = math.sqrt((r[i, 0] - r[j, 0]) ** 2 + (r[i, 1] - r[j, 1]) ** 2 + (r[i, 2] - r[j, 2]) ** 2)
        out[p] = d
        lo = min(lo, d)
    return lo


@njit
def _linearise(st, nws):
    """Fill `st.work` at the iterate work.f (multipliers work.mu, working set
    work.ws[:nws]): forces, Hessian and its Cholesky factor, gradient, the cone rows and the
    inequality rows (separation rows only near their bound, `_SEP_ROW_MARGIN`)."""
    wk = st.work
    null = st.null
    n = st.alpha.shape[0]
    nf = null.shape[1]
    F = wk.F
    _forces(null, wk.F_ln, wk.f, F)
    H = wk.H
    for a in range(nf):
        for b in range(nf):
            H[a, b] = st.h0[a, b]
        wk.grad[a] = 0.0
    v1, v2 = wk.v1, wk.v2
    for i in range(n):
        fx, fy, fz = F[3 * i], F[3 * i + 1], F[3 * i + 2]
        hn = math.hypot(fx, fy)
        if hn > 1e-12:
            hx, hy = fx / hn, fy / hn
        else:
            hx, hy = st.dirs0[i, 0], st.dirs0[i, 1]
            hn = 1e-12
        wk.hn[i] = hn
        ca, sa = st.ca[i], st.sa[i]
        e1x, e1y = ca * hx, ca * hy
        for c in range(nf):
            v1[c] = e1x * null[3 * i, c] + e1y * null[3 * i + 1, c] + sa * null[3 * i + 2, c]
            v2[c] = -hy * null[3 * i, c] + hx * null[3 * i + 1, c]
            wk.E[i, c] = v1[c]
        wk.e[i] = -(e1x * fx + e1y * fy + sa * fz)
        cc = min(0.0, max(-1.5, wk.mu[i] * ca / hn))
        wk.curv[i] = cc
        for a in range(nf):
            ca2, ra = cc * v2[a], st.rho * v1[a]
            for b in range(nf):
                H[a, b] += ca2 * v2[b] + ra * v1[b]
        for r in range(3):
            pf = st.pblk[i, r, 0] * fx + st.pblk[i, r, 1] * fy + st.pblk[i, r, 2] * fz
            for c in range(nf):
                wk.grad[c] += null[3 * i + r, c] * pf
    if not cholesky(H, wk.Lc):
        # Gauss–Newton: drop the constraint curvature (h0 ≥ min wᵢ I: positive definite).
        for a in range(nf):
            for b in range(nf):
                t = st.h0[a, b]
                for i in range(n):
                    t += st.rho * wk.E[i, a] * wk.E[i, b]
                H[a, b] = t
        for i in range(n):
            wk.curv[i] = 0.0
        cholesky(H, wk.Lc)
    # Inequality rows (≤ form, in Δf), after the N cone rows.
    for i in range(n):
        lo, up = n + i, 2 * n + i
        for c in range(nf):
            wk.E[lo, c] = null[3 * i + 2, c]
            wk.E[up, c] = -null[3 * i + 2, c]
        fz = F[3 * i + 2]
        wk.e[lo] = -fz - st.tmin_hat * st.ca[i]
        wk.e[up] = st.tmax_hat[i] * st.ca[i] + fz
    if st.sep_on:
        U, rp = wk.U, wk.rp
        for i in range(n):
            ti = max(math.sqrt(F[3 * i] ** 2 + F[3 * i + 1] ** 2 + F[3 * i + 2] ** 2), st.tmin_hat)
            wk.tn[i] = ti
            s = st.c_len / ti + st.c_k
            for j in range(3):
                U[i, j] = F[3 * i + j] / ti
                rp[i, j] = st.g_scaled[i, j] + s * F[3 * i + j]
        for p in range(st.pairs.shape[0]):
            i, j = st.pairs[p, 0], st.pairs[p, 1]
            dx = rp[i, 0] - rp[j, 0] + st.dg_bias[p, 0]
            dy = rp[i, 1] - rp[j, 1] + st.dg_bias[p, 1]
            dz = rp[i, 2] - rp[j, 2] + st.dg_bias[p, 2]
            s = math.sqrt(dx * dx + dy * dy + dz * dz)
            nx, ny, nz = dx / s, dy / s, dz / s
            wk.sep[p] = s
            row = 3 * n + p
            wk.e[row] = s - 1.0
            built = s < 1.0 + _SEP_ROW_MARGIN
            for q in range(nws):
                if wk.ws[q] == 2 * n + p:
                    built = True
            wk.row_on[2 * n + p] = built
            if not built:
                continue
            for c in range(nf):
                wk.E[row, c] = 0.0
            # s + n·(M_i ΔF_i − M_j ΔF_j) ≥ 1,  M_k n = (L0/T_k)(n − (u_k·n) u_k) + n/k.
            for k, sign in ((i, -1.0), (j, 1.0)):
                ak = st.c_len / wk.tn[k]
                un = nx * U[k, 0] + ny * U[k, 1] + nz * U[k, 2]
                m0 = sign * (ak * (nx - un * U[k, 0]) + st.c_k * nx)
                m1 = sign * (ak * (ny - un * U[k, 1]) + st.c_k * ny)
                m2 = sign * (ak * (nz - un * U[k, 2]) + st.c_k * nz)
                for c in range(nf):
                    wk.E[row, c] += m0 * null[3 * k, c] + m1 * null[3 * k + 1, c] + m2 * null[3 * k + 2, c]


@njit
def _solve_working_set(st, nws_in):
    """The QP subproblem with the cone rows and the working set work.ws[:nws] (inequality
    row ids) as equalities, changing the working set at most `max_ws` times until its KKT
    conditions certify the subproblem's optimum. Writes work.df and work.lam (cone rows
    first); returns (certified, nws)."""
    wk = st.work
    n = st.alpha.shape[0]
    nf = st.null.shape[1]
    m_in = wk.E.shape[0] - n
    ws = wk.ws
    nws = nws_in
    y0, tmp, col = wk.y0, wk.tmp, wk.col
    for c in range(nf):
        col[c] = -wk.grad[c]
    cholesky_solve(wk.Lc, col, y0)
    rows, Y, S, L, t, sel, lam_s = wk.rows, wk.Y, wk.S, wk.Ls, wk.ts, wk.sel, wk.lam_s
    for _ in range(st.max_ws + 1):
        m = n + nws
        for q in range(n):
            rows[q] = q
        for q in range(nws):
            rows[n + q] = n + ws[q]
        for q in range(m):
            for c in range(nf):
                col[c] = wk.E[rows[q], c]
            cholesky_solve(wk.Lc, col, tmp)
            for c in range(nf):
                Y[c, q] = tmp[c]
        for p in range(m):
            rp = rows[p]
            acc = -wk.e[rp]
            for c in range(nf):
                acc += wk.E[rp, c] * y0[c]
            t[p] = acc
            for q in range(p, m):
                acc = 0.0
                for c in range(nf):
                    acc += wk.E[rp, c] * Y[c, q]
                S[p, q] = acc
                S[q, p] = acc
        # Cholesky of S skipping dependent rows (their multiplier is 0).
        k = skipping_cholesky(S, m, L, sel, 1e-12)
        solve_selected(L, k, t, sel, lam_s)
        for q in range(m):
            wk.lam[q] = 0.0
        for p in range(k):
            wk.lam[sel[p]] = lam_s[p]
        for c in range(nf):
            a = y0[c]
            for q in range(m):
                a -= Y[c, q] * wk.lam[q]
            wk.df[c] = a
        # Certificate: inequality multipliers ≥ 0, every other row met.
        worst_q, worst_l = -1, -_KKT_TOL
        for q in range(nws):
            if wk.lam[n + q] < worst_l:
                worst_q, worst_l = q, wk.lam[n + q]
        if worst_q >= 0:
            for q in range(worst_q, nws - 1):
                ws[q] = ws[q + 1]
            nws -= 1
            continue
        for q in range(m_in):
            wk.in_ws[q] = False
        for q in range(nws):
            wk.in_ws[ws[q]] = True
        worst_r, worst_v = -1, _FEAS_TOL
        for q in range(m_in):
            if wk.in_ws[q] or not wk.row_on[q]:
                continue
            a = -wk.e[n + q]
            for c in range(nf):
                a += wk.E[n + q, c] * wk.df[c]
            if a > worst_v:
                worst_r, worst_v = q, a
        if worst_r < 0:
            return True, nws
        if n + nws >= nf or nws >= ws.shape[0]:
            return False, nws
        ws[nws] = worst_r
        nws += 1
    return False, nws


@njit
def _apply_step(st):
    """work.f += the (trust-region scaled) step; work.mu from the cone-row multipliers.
    Returns (converged, angle residual rad, min separation in units of d_min)."""
    wk = st.work
    n = st.alpha.shape[0]
    nf = st.null.shape[1]
    null = st.null
    worst = 0.0
    for i in range(n):
        dx, dy = 0.0, 0.0
        for c in range(nf):
            dx += null[3 * i, c] * wk.df[c]
            dy += null[3 * i + 1, c] * wk.df[c]
        fx, fy = wk.F[3 * i], wk.F[3 * i + 1]
        dbeta = abs(fx * dy - fy * dx) / max(fx * fx + fy * fy, 1e-24)
        worst = max(worst, dbeta)
    scale = 1.0 if worst <= st.dbeta else st.dbeta / worst
    step = 0.0
    for c in range(nf):
        wk.f[c] += scale * wk.df[c]
        step = max(step, abs(wk.df[c]))
    for i in range(n):
        wk.mu[i] = wk.lam[i]
    _forces(null, wk.F_ln, wk.f, wk.F)
    res, up = _angle_residual(st.alpha, wk.F)
    lo = _separations(st.g_scaled, st.pairs, st.c_len, st.c_k, st.tmin_hat, wk.F, wk.rp, wk.sep) if st.sep_on else math.inf
    conv = scale == 1.0 and step <= st.step_tol and res <= st.angle_tol and up and (not st.sep_on or lo >= 1.0 - _SEP_TOL)
    return conv, res, lo


@njit
def _begin(st, w):
    """Start a call: F_LN of the wrench and the iterate from the previous answer."""
    wk = st.work
    for r in range(wk.F_ln.shape[0]):
        wk.F_ln[r] = st.pinv[r, 0] * w[0] + st.pinv[r, 1] * w[1] + st.pinv[r, 2] * w[2] + st.pinv[r, 3] * w[3] + st.pinv[r, 4] * w[4] + st.pinv[r, 5] * w[5]
    for c in range(st.f.shape[0]):
        wk.f[c] = st.f[c]
    for i in range(st.mu.shape[0]):
        wk.mu[i] = st.mu[i]
    for q in range(st.active.shape[0]):
        wk.ws[q] = st.active[q]
    return st.n_active[0]


@njit
def _commit(st, nws, forces, res, lo, iterations):
    """Keep the iterate as the answer (the next call's warm start); forces (N, 3), N."""
    wk = st.work
    n = st.alpha.shape[0]
    for c in range(st.f.shape[0]):
        st.f[c] = wk.f[c]
    for i in range(n):
        st.mu[i] = wk.mu[i]
    for q in range(nws):
        st.active[q] = wk.ws[q]
    st.n_active[0] = nws
    for i in range(n):
        for j in range(3):
            forces[i, j] = wk.F[3 * i + j] * st.t_max
    st.info[INFO_ANGLE_RESIDUAL] = res
    st.info[INFO_ITERATIONS] = iterations
    st.info[INFO_MIN_SEPARATION] = lo * st.d_min


@njit
def _prepare(st, w, alpha):
    """Whether the input is valid (finite wrench, every α in (0, π/2)); refreshes the
    per-angle data when α changed."""
    s = 0.0
    for j in range(6):
        s += w[j] * w[j]
    if not math.isfinite(s):
        return False
    changed = False
    for i in range(alpha.shape[0]):
        if not (0.0 < alpha[i] < 0.5 * math.pi):
            return False
        if alpha[i] != st.alpha[i]:
            changed = True
    if changed:
        _set_angles(st, alpha)
    return True


@njit
def cone_allocate(st, w, alpha, forces):
    """`ConeAllocator.allocate` where it needs no solver: at most `max_iter` (the compiled
    cap) SQP iterations with the working-set QP. Writes forces (N, 3) FRD, N and returns
    True when converged (the state keeps the answer); returns False with the answer state
    untouched (no previous answer, invalid input, a subproblem the working set cannot
    certify, or no convergence): then `ConeAllocator.allocate` must run. w (6,) body wrench
    N, N·m; alpha (N,) rad."""
    if not st.flags[FLAG_HAS_PREV]:
        return False
    if not _prepare(st, w, alpha):
        return False
    nws = _begin(st, w)
    for it in range(st.max_iter):
        _linearise(st, nws)
        ok, nws = _solve_working_set(st, nws)
        if not ok:
            return False
        conv, res, lo = _apply_step(st)
        if conv:
            _commit(st, nws, forces, res, lo, it + 1)
            return True
    return False
