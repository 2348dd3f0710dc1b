"""`ConeAllocator`: the Python driver of the hard-cone allocation (package docstring)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import scipy.linalg
from proxsuite import proxqp

from multilift_mj.control.allocation import AllocationResult, AllocatorSettings, CableForceAllocator
from multilift_mj.control.cone.kernels import (
    _BOUND_MARGIN,
    _SEPARATION_BIAS,
    FLAG_HAS_PREV,
    INFO_ANGLE_RESIDUAL,
    INFO_ITERATIONS,
    ConeState,
    ConeWork,
    _apply_step,
    _begin,
    _commit,
    _linearise,
    _prepare,
    _solve_working_set,
    cone_allocate,
)
from multilift_mj.geometry import geometry_matrix

__all__ = ["ConeAllocationResult", "ConeAllocator", "ConeSettings", "ConeStatus"]


def _soft_angles(alpha: np.ndarray) -> float | np.ndarray:
    """The soft allocator's angles for cone angles α (N,): their mean where all are equal
    (the form the single-angle runs were recorded with), else α itself."""
    return float(np.mean(alpha)) if np.all(alpha == alpha[0]) else alpha


class ConeStatus(StrEnum):
    """Statuses of a cone allocation beyond `AllocationStatus` (the soft fallbacks keep theirs)."""

    OK = "ok"
    SOFT_ANGLE = "fallback_soft_angle"
    INVALID_INPUT = "fallback_invalid_input"


@dataclass(frozen=True)
class ConeSettings:
    """Parameters of the hard-cone SQP (the bounds and the separation come from AllocatorSettings).

    - ``azimuth_weight = 0.1``: ε of the selection term (module docstring). Where the radial
      member is not on the optimal family the term trades a little tension for azimuth, in
      proportion to ε²: at one cone angle for all cables Σ T² exceeds the 5.22 optimum by
      ~1e-9 relative; with per-cable angles (weighted cost) 35–39° by 4e-9, on
      transport_8heli's rings 25.75° / 48.25° by 3.8e-7 (tensions within 1.1e-3 of T*, the
      shift linear in ε). Larger ε conditions the Newton system better
      along the family (ε = 1: 2.1 iterations a call instead of 2.6, but 100× the excess).
    - ``angle_tol_rad = 1e-9``: every cable within 1e-9 rad (5.7e-8°) of its cone.
    - ``step_tol = 1e-6`` (units of T_max, 0.027 N): the last Newton step; what is left of
      the optimality error after it is second order in it.
    - ``max_iter = 40`` (Python), ``max_iter_compiled = 6``: a warm call takes 2.
    - ``max_working_set_changes = 8``: rows added or dropped per QP subproblem before the
      compiled step gives up (ProxSuite then solves that subproblem in Python).
    - ``azimuth_step_rad = 0.3``: trust region on each cable's azimuth change per iteration.
    - ``augmentation = 4``: ρ of ρ BᵀB.
    """

    azimuth_weight: float = 0.1
    angle_tol_rad: float = 1e-9
    step_tol: float = 1e-5
    max_iter: int = 40
    max_iter_compiled: int = 6
    max_working_set_changes: int = 8
    azimuth_step_rad: float = 0.3
    augmentation: float = 4.0

    def __post_init__(self) -> None:
        for name in ("azimuth_weight", "angle_tol_rad", "step_tol", "azimuth_step_rad", "augmentation"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"ConeSettings.{name} = {v!r}: must be finite and > 0")
        for name in ("max_iter", "max_iter_compiled", "max_working_set_changes"):
            if getattr(self, name) < 1:
                raise ValueError(f"ConeSettings.{name} = {getattr(self, name)!r}: must be >= 1")


@dataclass
class ConeAllocationResult(AllocationResult):
    """An `AllocationResult` plus the cone residual.

    angle_residual_deg: max_i |θ_i − α_i|, θ_i = atan2(|F_ih|, −F_iz) the cable's angle from −z.
    cable_angles_deg:   (N,) θ_i.
    """

    angle_residual_deg: float
    cable_angles_deg: np.ndarray


class ConeAllocator:
    """Hard cable-angle allocation (module docstring). Create once per payload; call
    :meth:`allocate` every control step; :meth:`reset` between runs.

    attachments_body: (N, 3) FRD, m. settings: bounds, separation, cable model (shared with
    the soft allocator used for the first call and the fallback). cone: SQP parameters.
    """

    def __init__(self, attachments_body: np.ndarray, settings: AllocatorSettings | None = None, cone: ConeSettings | None = None,
                 tension_scale: np.ndarray | None = None) -> None:  # fmt: skip
        s = AllocatorSettings() if settings is None else settings
        c = ConeSettings() if cone is None else cone
        self.settings, self.cone_settings = s, c
        self.soft = CableForceAllocator(attachments_body, s, tension_scale)  # validates the attachments (and the scale)
        g = self.soft.attachments_body
        n = g.shape[0]
        self.n_cables = n
        G = geometry_matrix(g)
        self._G = G
        null = np.ascontiguousarray(scipy.linalg.null_space(G))
        nf = null.shape[1]
        pinv = np.ascontiguousarray(np.linalg.solve(G @ G.T, G).T / s.tension_max_N)
        sep_on = bool(s.enforce_separation and s.min_separation_m > 0.0)
        d_min = s.min_separation_m if sep_on else 1.0
        ii, jj = np.triu_indices(n, 1)
        pairs = np.ascontiguousarray(np.column_stack([ii, jj]), dtype=np.int64) if sep_on else np.zeros((0, 2), dtype=np.int64)
        m_in = 2 * n + pairs.shape[0]
        dirs0 = np.ascontiguousarray(g[:, :2] / np.hypot(g[:, 0], g[:, 1])[:, None])
        z = np.zeros
        P = pairs.shape[0]
        work = ConeWork(
            F=z(3 * n), hn=z(n), H=z((nf, nf)), Lc=z((nf, nf)), grad=z(nf), E=z((n + m_in, nf)), e=z(n + m_in),
            df=z(nf), lam=z(n + m_in), sep=z(P), F_ln=z(3 * n), f=z(nf), mu=z(n), ws=z(m_in, dtype=np.int64),
            curv=z(n), v1=z(nf), v2=z(nf), y0=z(nf), tmp=z(nf), col=z(nf), Y=z((nf, nf)), S=z((nf, nf)),
            Ls=z((nf, nf)), ts=z(nf), lam_s=z(nf), rows=z(nf, dtype=np.int64), sel=z(nf, dtype=np.int64),
            in_ws=z(m_in, dtype=np.bool_), tn=z(n), U=z((n, 3)), rp=z((n, 3)), row_on=np.ones(m_in, dtype=np.bool_),
        )  # fmt: skip
        self._state = ConeState(
            null=null, pinv=pinv, dirs0=dirs0, g_scaled=np.ascontiguousarray(g / d_min),
            dg_bias=np.ascontiguousarray(_SEPARATION_BIAS * (g[pairs[:, 0]] - g[pairs[:, 1]]) / d_min) if sep_on else np.zeros((0, 3)),
            pairs=pairs, alpha=np.full(n, np.nan), ca=np.zeros(n), sa=np.zeros(n), pblk=np.zeros((n, 3, 3)),
            h0=np.zeros((nf, nf)), f=np.zeros(nf), mu=np.zeros(n), active=np.zeros(m_in, dtype=np.int64),
            n_active=np.zeros(1, dtype=np.int64), flags=np.zeros(1, dtype=np.int64), info=np.zeros(3),
            t_max=float(s.tension_max_N), tmin_hat=s.tension_min_N / s.tension_max_N + _BOUND_MARGIN,
            tmax_hat=(1.0 - _BOUND_MARGIN) * (np.ones(n) if tension_scale is None else np.asarray(tension_scale, dtype=float)), eps=float(c.azimuth_weight), rho=float(c.augmentation),
            angle_tol=float(c.angle_tol_rad), step_tol=float(c.step_tol), max_iter=int(c.max_iter_compiled),
            max_ws=int(c.max_working_set_changes), dbeta=float(c.azimuth_step_rad), sep_on=sep_on,
            c_len=s.cable_length_m / d_min, c_k=s.tension_max_N / (s.cable_stiffness_N_per_m * d_min), d_min=float(d_min),
            work=work,
        )  # fmt: skip
        self._n_null = nf
        #: Calls the compiled Newton steps did not answer (Python SQP, ProxSuite subproblems).
        self.python_solves = 0
        self.reset()

    # ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the previous answer (and the soft allocator's)."""
        st = self._state
        st.flags[:] = 0
        st.f[:] = 0.0
        st.mu[:] = 0.0
        st.n_active[0] = 0
        st.info[:] = 0.0
        self.soft.reset()

    def kernel_state(self) -> ConeState:
        """The arrays and constants `cone_allocate` works on (shared, updated in place)."""
        return self._state

    def angles(self, cable_angle_rad: float | np.ndarray) -> np.ndarray:
        """(N,) float64 cone angles from a scalar or per-cable angles."""
        a = np.asarray(cable_angle_rad, dtype=float)
        out = np.full(self.n_cables, float(a)) if a.ndim == 0 else np.array(a, dtype=float)
        if out.shape != (self.n_cables,):
            raise ValueError(f"cable_angle_rad must be a scalar or shape ({self.n_cables},), got {a.shape}")
        return out

    def allocate(self, wrench_body: np.ndarray, cable_angle_rad: float | np.ndarray) -> ConeAllocationResult:
        """Cable forces realising ``wrench_body`` with every cable on its cone.

        wrench_body: (6,) [F (N); M (N·m)] at the payload CG, body frame FRD.
        cable_angle_rad: the angle between each cable and the payload's −z axis, a scalar or (N,).
        Never raises on numbers, never returns non-finite values; ValueError only for shapes.
        """
        w = np.ascontiguousarray(wrench_body, dtype=float)
        if w.shape != (6,):
            raise ValueError(f"wrench_body must have shape (6,), got {w.shape}")
        alpha = self.angles(cable_angle_rad)
        st = self._state
        forces = np.empty((self.n_cables, 3))
        if cone_allocate(st, w, alpha, forces):
            return self._result(forces, ConeStatus.OK, int(st.info[INFO_ITERATIONS]), float(st.info[INFO_ANGLE_RESIDUAL]))
        if not _prepare(st, w, alpha):
            return self._fallback(w, alpha, invalid=True)
        self.python_solves += 1  # the compiled step did not answer (Simulation counts these)
        cold = not st.flags[FLAG_HAS_PREV]
        if cold:
            self._start_from(self.soft.allocate(w, _soft_angles(alpha)).forces_body, w)
        res = self._python_sqp(w, forces)
        if res is None and not cold:
            # The previous answer may be a poor start (a large wrench change): once more
            # from the soft allocator's answer to this wrench.
            self._start_from(self.soft.allocate(w, _soft_angles(alpha)).forces_body, w)
            res = self._python_sqp(w, forces)
        return res if res is not None else self._fallback(w, alpha)

    # ---------------------------------------------------------------------------------

    def _start_from(self, forces_body: np.ndarray, w: np.ndarray) -> None:
        """Make (N, 3) forces meeting G F = w (the soft allocator's) the next warm start."""
        st = self._state
        _begin(st, w)
        st.f[:] = st.null.T @ (forces_body.reshape(-1) / st.t_max - st.work.F_ln)
        st.mu[:] = 0.0
        st.n_active[0] = 0
        st.flags[FLAG_HAS_PREV] = 1

    def _python_sqp(self, w: np.ndarray, forces: np.ndarray) -> ConeAllocationResult | None:
        """The iterations of `cone_allocate` up to `max_iter`, ProxSuite where the working set
        fails; None if they do not converge (a subproblem infeasible, or the cap)."""
        st = self._state
        nws = int(_begin(st, w))
        for it in range(self.cone_settings.max_iter):
            _linearise(st, nws)
            ok, nws = _solve_working_set(st, nws)
            if not ok:
                ok, nws = self._proxsuite_step()
                if not ok:
                    break
            conv, res, lo = _apply_step(st)
            if conv:
                _commit(st, nws, forces, res, lo, it + 1)
                return self._result(forces, ConeStatus.OK, it + 1, res)
        return None

    def _proxsuite_step(self) -> tuple[bool, int]:
        """Solve the linearised subproblem in `work` with ProxSuite; its active rows become the
        working set. Writes work.df and work.lam (cone rows, then the working set)."""
        wk, n = self._state.work, self.n_cables
        nf, ws = self._n_null, self._state.work.ws
        qp = proxqp.dense.QP(nf, n, wk.E.shape[0] - n)
        qs = qp.settings
        qs.eps_abs, qs.eps_rel, qs.max_iter, qs.verbose = 1e-11, 0.0, 2000, False
        C = wk.E[n:]
        # Rows not built this linearisation (far separations) are left unbounded.
        u = np.where(wk.row_on, wk.e[n:], 1e20)
        qp.init(wk.H, wk.grad, wk.E[:n], wk.e[:n], C, np.full(C.shape[0], -1e20), u)
        qp.solve()
        res = qp.results
        if res.info.status != proxqp.QPSolverOutput.PROXQP_SOLVED or not np.all(np.isfinite(res.x)):
            return False, 0
        z = res.z
        top = float(z.max()) if z.size else 0.0
        rows = np.flatnonzero(z > 1e-9 * top) if top > 0.0 else np.zeros(0, dtype=np.int64)
        rows = rows[np.argsort(-z[rows], kind="stable")][: max(0, min(ws.size, nf - n))]
        ws[: rows.size] = rows
        wk.df[:] = res.x
        wk.lam[:] = 0.0
        wk.lam[:n] = res.y
        wk.lam[n : n + rows.size] = z[rows]
        return True, int(rows.size)

    def _fallback(self, w: np.ndarray, alpha: np.ndarray, invalid: bool = False) -> ConeAllocationResult:
        """The soft allocator's answer, flagged. After an out-of-reach wrench the next call
        starts afresh from the soft allocator's answer to its own wrench (the flagged answer
        is far from any cone solution); invalid input leaves the state as it was."""
        st = self._state
        soft = self.soft.allocate(w, _soft_angles(alpha) if np.all(np.isfinite(alpha)) else math.nan)
        F = soft.forces_body
        if not invalid:
            st.flags[FLAG_HAS_PREV] = 0
        status = ConeStatus.INVALID_INPUT if invalid else (ConeStatus.SOFT_ANGLE if soft.feasible else soft.status)
        theta = np.arctan2(np.hypot(F[:, 0], F[:, 1]), -F[:, 2])
        ref = alpha if np.all(np.isfinite(alpha)) else theta
        return self._result(F, status, soft.iterations, float(np.max(np.abs(theta - ref))))

    def _result(self, forces: np.ndarray, status: str, iterations: int, residual_rad: float) -> ConeAllocationResult:
        theta = np.degrees(np.arctan2(np.hypot(forces[:, 0], forces[:, 1]), -forces[:, 2]))
        return ConeAllocationResult(
            forces_body=forces,
            tensions=np.sqrt(np.einsum("ij,ij->i", forces, forces)),
            wrench_achieved=self._G @ forces.reshape(-1),
            feasible=status == ConeStatus.OK,
            status=status,
            iterations=int(iterations),
            angle_residual_deg=math.degrees(residual_rad),
            cable_angles_deg=theta,
        )
