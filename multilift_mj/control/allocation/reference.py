"""Reference: the allocator's optimisation in the full 3N cable-force variables, through
qpsolvers (SPEC §3.2). For cross-checks and solver comparisons, not for the control loop.
"""

from __future__ import annotations

import numpy as np
import qpsolvers

from multilift_mj.control.allocation.constraints import (
    _attachment_directions,
    _cable_frames,
    _check_attachments,
    _horizontal_directions,
    _initial_linearisation,
    _separation_rows,
    _tension_rows,
)
from multilift_mj.control.allocation.settings import AllocatorSettings
from multilift_mj.geometry import geometry_matrix


class AllocationInfeasibleError(RuntimeError):
    """:func:`solve_full_qp` found no solution (qpsolvers returned None)."""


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
    cable_angle_rad: float | np.ndarray,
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
    alpha = np.broadcast_to(np.asarray(cable_angle_rad, dtype=float), (n,))  # one angle, or one per cable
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
