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
