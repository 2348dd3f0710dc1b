"""Middle layer of `control.design = "li2014"`: cable forces with every cable *on* its cone.

The study's allocation (Li 2014, eqs 3.20–3.28, 5.22–5.23): least-norm solution plus a
null-space correction, F = F_LN + Ñ f (so G F = w to round-off whatever f is), with

    minimise   Σ_i w_i |F_i|²  (total cable force, 5.22; = Σ w_i T_i² on the cones)
    subject to (−ẑ)·F_i/|F_i| = cos α_i           for every cable     (5.23, hard)
               T_min ≤ |F_i| ≤ T_max                                  (3.28)
               |r_i − r_j| ≥ d_min for every pair                      (3.26–3.27)

Body frame FRD, F_i the force of cable i on the payload (F_iz < 0), r_i the helicopter
position predicted from F (SPEC §3.3). T_min > 0 (`AllocatorSettings.tension_min_N`) keeps
the cables taut and selects the lower nappe of the cone.

The weights w_i = cos α_i / max_j cos α_j are 1 at the study's common cone angle (its cost
exactly, bit for bit). With per-cable angles (the two-ring layouts of large teams, issue
22) our rule: *equal tension*. Unweighted, Σ T² subject to Σ cos α_i T_i = W gives
T_i ∝ cos α_i, so the steep ring carries the most tension, e.g. transport_8heli's rings at
25.75° / 48.25°: 21.1 / 15.6 kN in hover, peaking at 28.3 kN (106 % of the hook capacity) in
its noisy transport. Capacity is a tension, so the cost weights each cable by cos α_i and
the level hover loads every cable with W / Σ cos α_j (18.8 kN; the transport's peak 26.0 kN).

What the optimum looks like (and why a selection term is needed)
----------------------------------------------------------------
On its cone a cable has F_iz = −T_i cos α_i exactly, so the vertical force and, when the
attachment points share one g_z (every layout of `geometry.attachment_points`), the roll and
pitch moments *corrected by the horizontal force*, are linear in the tensions alone:

    Σ c_i T_i = −w_z,   Σ g_yi c_i T_i = −(M_x + g_z F_y),   Σ g_xi c_i T_i = M_y − g_z F_x,

c_i = cos α_i. Every cone-feasible F satisfies these three equations, so Σ w_i T_i² is at
least its value at T*, their solution least in that norm, and it is attained whenever the azimuths can make the
other three components (F_x, F_y, M_z) with the tensions T*: N azimuths, 3 equations. The
minimum of 5.22 is therefore an (N − 3)-dimensional family of force sets with the same
tensions T* (one curve for N = 4) — the horizontal force and the yaw moment cost no
tension. The tests check the tensions against this closed form.

An allocator must pick one member, and it must pick it consistently from step to step (the
helicopters fly to it). The cost here adds ε Σ_i |h_i − tanα_i (−F_iz) b_i|², b_i the
attachment point's azimuth: on the cone that is ε T_i² sin²α_i |ĥ_i − b_i|², i.e. the
member whose cables lean out closest to radially (the symmetric formation, which keeps the
helicopters apart). With ``azimuth_weight`` ε = 0.1 the total cable force exceeds |T*|² by
~1e-9 relative at a common cone angle (tested < 1e-7; see `ConeSettings`); ε also makes the
optimum unique (without it the Newton system below is singular along the family). When a
separation row binds, the selection term pulls against it and the tensions move off T* by
up to ~0.2 % (tested < 0.5 %).

Method: sequential QP (Newton–Lagrange) in the null-space coordinates f
------------------------------------------------------------------------
At the iterate F (G F = w exact), with ĥ_i the azimuth of cable i's horizontal part:

- cone rows: r_i(F) = cosα_i |h_i| + sinα_i F_iz = |F_i| sin(θ_i − α_i) (θ_i the cable's
  angle) has the gradient e1_i = (cosα ĥ, sinα), the soft allocator's angle row; the step
  imposes e1_i·(F_i + ΔF_i) = 0 as an *equality*;
- Hessian of the Lagrangian: the cost's (constant) plus μ_i ∇²r_i = μ_i cosα_i/|h_i| e2_i e2_iᵀ
  (e2_i horizontal, ⊥ ĥ_i), μ_i the previous iterate's multipliers, the coefficient clipped
  to [−1.5, 0] (it is −1 at an optimum of the ε = 0 problem: the Lagrangian is flat along
  each cone's circle, which is why the Gauss–Newton step alone converges slowly there),
  plus ρ BᵀB on the cone rows (changes nothing on the equality set, helps keep the matrix
  positive definite; when its Cholesky factor fails the step is Gauss–Newton);
- inequality rows, linearised at F: tension bounds as T_min cosα ≤ −F_iz ≤ T_max cosα
  (exact on the cone), separation as the separating hyperplane of the predicted positions
  with their true Jacobian (the linearisation of `CableForceAllocator`'s separation rows);
- the QP step: first the remembered working set (cone rows + active inequality rows as
  equalities, one Cholesky solve and a Schur complement) with a few primal–dual working-set
  changes, certified by the KKT conditions of the subproblem (multipliers ≥ 0, every other
  row met); ProxSuite when that fails (Python only);
- a trust region limits any cable's azimuth change to ``azimuth_step_rad`` per iteration.

Converged when a full step of at most ``step_tol`` (units of T_max) left every cable within
``angle_tol_rad`` of its cone and the exact predicted separations met. Warm-started from the
previous call's f and multipliers a control step takes 2–3 iterations (mean 2.6 for N = 4
in a gusty hover: the step, then a confirming step ≤ step_tol); an unchanged wrench takes 1.

Compiled and Python paths: `cone_allocate` (compiled, on `ConeAllocator.kernel_state()`)
runs at most ``max_iter_compiled`` iterations with the working-set QP only and returns False
without touching the state when that does not converge; `ConeAllocator.allocate` (`.allocator`) then runs
the same iterations (same kernels, so the same numbers) up to ``max_iter`` with ProxSuite
for the subproblems the working set cannot certify. The first call starts from the soft
allocator's answer (`CableForceAllocator`, within 0.05° of the cones) in Python.

Fallback: when the SQP does not converge (the wrench cannot be met on the cones within the
bounds, or ProxSuite finds a subproblem infeasible), the answer is `CableForceAllocator`'s
(soft angle; G F = w exact when it reports ok) with status "fallback_soft_angle"
(``feasible`` False, counted by the run as today), or the soft allocator's own fallback
status. Before falling back, a call that started from the previous answer retries once from
the soft allocator's answer to its wrench; after a fallback the next call starts that way.

Modules: :mod:`.kernels` (the compiled SQP on a `ConeState`: linearisation, working-set QP
step, trust-region step, `cone_allocate`), :mod:`.allocator` (`ConeAllocator`,
`ConeSettings`, `ConeAllocationResult`, `ConeStatus`: the Python driver, ProxSuite for the
hard subproblems, the soft-allocator start and fallback).
"""

from multilift_mj.control.cone.allocator import ConeAllocationResult, ConeAllocator, ConeSettings, ConeStatus
from multilift_mj.control.cone.kernels import ConeState, ConeWork, cone_allocate

__all__ = ["ConeAllocationResult", "ConeAllocator", "ConeSettings", "ConeState", "ConeStatus", "ConeWork", "cone_allocate"]
