"""Small dense linear algebra for the allocators' compiled kernels."""

from __future__ import annotations

import math

from multilift_mj.jit import njit


@njit
def skipping_cholesky(S, m, L, sel, rel_tol):
    """Cholesky factor L (k × k, rows in `sel[:k]`) of the m × m symmetric S, skipping
    rows whose pivot falls below rel_tol·S[q, q] (linearly dependent rows, e.g. several
    active facets at a degenerate vertex). Returns k, the number of rows kept."""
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
        if d > rel_tol * S[q, q] and d > 0.0:
            L[k, k] = math.sqrt(d)
            sel[k] = q
            k += 1
        else:
            for r in range(k):
                L[k, r] = 0.0
    return k


@njit
def solve_selected(L, k, b, sel, out):
    """out[:k] = (L Lᵀ)⁻¹ b[sel[:k]] for the factor of `skipping_cholesky`."""
    for p in range(k):
        t = b[sel[p]]
        for r in range(p):
            t -= L[p, r] * out[r]
        out[p] = t / L[p, p]
    for p in range(k - 1, -1, -1):
        t = out[p]
        for r in range(p + 1, k):
            t -= L[r, p] * out[r]
        out[p] = t / L[p, p]


@njit
def cholesky(H, L):
    """L Lᵀ = H (lower L written in place, upper triangle zeroed); False if H is not
    positive definite."""
    n = H.shape[0]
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
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit
def cholesky_solve(L, b, x):
    """x = (L Lᵀ)⁻¹ b for the factor of `cholesky` (b and x may be column views)."""
    n = L.shape[0]
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= L[i, k] * x[k]
        x[i] = t / L[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= L[k, i] * x[k]
        x[i] = t / L[i, i]
