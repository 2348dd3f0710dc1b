"""Cable-force controllability of the payload at hover (SPEC §7).

`controllability_study` writes CSV + PNG into a folder and returns its headline
numbers as a JSON-serialisable dict (``multilift analyze controllability`` calls it;
notebooks can too), built on small pure functions.

Conventions (all vectors payload body frame FRD, metres; angles in radians except
in CSV columns and on plots, which use degrees):

**Controllability.** The payload (rigid body, mass m, uniform-box inertia J) is
linearised about hover; state x = [δp; δv; δθ; δω] (12). Hover trim: equal tensions
T₀ = m g / (N cos α) balance gravity (checked by :func:`hover_trim_wrench`). Cable
directions û_i(α, β) are fixed in the body frame:

    û_i = (sin α cos ψ_i, sin α sin ψ_i, −cos α),   ψ_i = φ_i + s_i β,

α the angle from the payload −z axis (up), φ_i = atan2(g_y, g_x) the attachment
azimuth, s_i = sign(g_x g_y). β = 0 leans each cable out radially along its
attachment's azimuth; β ≠ 0 swings the lean in the mirror-symmetric pattern
(s_i = +1, −1, +1, −1 for SPEC points 1–4), so the layout keeps the container's two
planes of symmetry (β = +45°: all cables lean sideways, β = −45°: fore/aft). A
pinwheel pattern (same sense for every cable) would produce a net yaw torque
4 T₀ r sin α sin β and could not hover with positive tensions.

Everything is made dimensionless with the payload mass m, a reference length ℓ
(default the container's 1.88 m, SPEC §2.1) and g: lengths in ℓ, time in √(ℓ/g),
velocities in √(gℓ), rates in √(g/ℓ), forces (and tension inputs) in m g, direction
inputs in rad. The dimensionless input matrix has the columns

    force part   f / (m g),           moment part   (ℓ/g) J⁻¹ (g_i × f),

f the change of cable force (N) per unit input, so the measures are independent of
m (J ∝ m) and of the unit system. A is the 6-DOF double integrator (ṗ = v, θ̇ = ω,
v̇ = ω̇ = 0 at trim). The "controllable part" is the reachable subspace of (A, B):
with double-integrator A it is span(B₆) in both the position and velocity halves,
of dimension r = 2 min(n_inputs, 6) (8 for four tensions, 12 for eight direction
inputs). Its measure is det(C Cᵀ) restricted to that subspace — the product of the r
largest eigenvalues of C Cᵀ (= squared singular values of C), C = [B, AB, …, A¹¹B]
— which equals det(B₆ᵀB₆)² for four tension inputs. It is zero exactly when the
inputs reach less than r dimensions.

``gravity_coupling=True`` adds the attitude–translation coupling of body-fixed
directions (tilting the body tilts the m g trim force: δv̇ = g(−δθ_y, δθ_x, 0), as
for a quadrotor); the system is then fully controllable (r = 12) at generic
directions and the measure is the full det(C Cᵀ).

Where tension inputs lose rank (four cables, mirror-symmetric directions):

* every û_i along g_i (α = α_g = atan(|g_xy|/|g_z|) = 35.0°, β = 0): all moments
  g_i × û_i vanish; every cable line passes through the CG;
* but also along the whole radial-lean lines β = 0° and ±180° at any α: the
  alternating tensions δT ∝ (+1, −1, +1, −1) are then self-equilibrated (zero net
  force and moment, no yaw moment at all), so the rank is 3 < 4;
* α = 0 (vertical cables: no horizontal force, no yaw), and α → 90° at
  β = ±45°, ±135° (horizontal cables all along one body axis).

So the radial configuration is one point of a degenerate line, not an isolated zero;
the measure is clearly positive everywhere off these lines.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from multilift_mj.constants import (  # noqa: E402
    ATTACHMENTS_6,
    CABLE_TENSION_MAX_N,
    CONTAINER_REF_LENGTH_M,
    GRAVITY,
    box_inertia,
)
from multilift_mj.storage import save_figure  # noqa: E402
from multilift_mj.studies._output import FIGURE_DPI, write_summary, write_table  # noqa: E402

TENSION_CSV = "controllability_tension.csv"
TENSION_PLOT = "controllability_tension.png"
DIRECTION_CSV = "controllability_direction.csv"
DIRECTION_PLOT = "controllability_direction.png"

#: Payload mass of the hover Monte Carlo cases, kg (SPEC §4). The normalised
#: controllability measures do not depend on it (J scales with m).
DEFAULT_MASS_KG = 2000.0


# --- controllability ----------------------------------------------------------------


def _default_attachments(attachments: np.ndarray | None) -> np.ndarray:
    g = ATTACHMENTS_6[:4] if attachments is None else attachments
    g = np.asarray(g, dtype=float)
    if g.ndim != 2 or g.shape[1] != 3 or g.shape[0] < 3:
        raise ValueError(f"attachments must be (N >= 3, 3), got shape {g.shape}")
    return g


def attachment_angle(attachments: np.ndarray | None = None) -> np.ndarray:
    """α_g,i = atan(|g_xy| / |g_z|), rad (SPEC §2.1: 35.0° for the tabulated points)."""
    g = _default_attachments(attachments)
    return np.arctan2(np.hypot(g[:, 0], g[:, 1]), np.abs(g[:, 2]))


def cable_directions(alpha: float, beta: float, attachments: np.ndarray | None = None) -> np.ndarray:
    """Unit cable directions û_i (payload → helicopter), (N, 3) FRD.

    α: angle from the payload −z axis, rad; β: azimuth of the horizontal component
    relative to the attachment azimuth, rad, applied with sign s_i = sign(g_x g_y)
    (mirror-symmetric; points on an axis keep β = 0). See the module docstring.
    """
    g = _default_attachments(attachments)
    psi = np.arctan2(g[:, 1], g[:, 0]) + np.sign(g[:, 0] * g[:, 1]) * beta
    return np.column_stack(
        [np.sin(alpha) * np.cos(psi), np.sin(alpha) * np.sin(psi), np.full(len(g), -np.cos(alpha))]
    )


def hover_trim_wrench(
    alpha: float, beta: float, attachments: np.ndarray | None = None, mass_kg: float = DEFAULT_MASS_KG
) -> np.ndarray:
    """Net cable wrench [F; M] (6,) FRD of equal tensions T₀ = m g/(N cos α).

    Equals [0, 0, −m g, 0, 0, 0] for mirror-symmetric layouts: the hover trim exists.
    """
    g = _default_attachments(attachments)
    u = cable_directions(alpha, beta, g)
    t0 = mass_kg * GRAVITY / (len(g) * np.cos(alpha))
    return np.concatenate([t0 * u.sum(axis=0), t0 * np.cross(g, u).sum(axis=0)])


def hover_state_matrix(gravity_coupling: bool = False) -> np.ndarray:
    """Dimensionless hover linearisation Ã, (12, 12), state [p̃; ṽ; θ; ω̃].

    Double integrator (p̃' = ṽ, θ' = ω̃); with ``gravity_coupling`` the body-fixed
    trim force m g tilts with the body: ṽ_x' = −θ_y, ṽ_y' = θ_x (NED/FRD).
    """
    A = np.zeros((12, 12))
    A[0:3, 3:6] = np.eye(3)
    A[6:9, 9:12] = np.eye(3)
    if gravity_coupling:
        A[3, 7] = -1.0
        A[4, 6] = 1.0
    return A


def normalised_input_matrix(
    attachments: np.ndarray,
    forces_N: np.ndarray,
    mass_kg: float,
    inertia_kg_m2: np.ndarray,
    length_m: float,
) -> np.ndarray:
    """Dimensionless B̃, (12, K): input k changes the force at ``attachments[k]`` by
    ``forces_N[k]`` (N per unit input, FRD). Columns [0; f/(m g); 0; (ℓ/g) J⁻¹ (g × f)]."""
    g = np.asarray(attachments, dtype=float)
    f = np.asarray(forces_N, dtype=float)
    if g.shape != f.shape or g.shape[1] != 3:
        raise ValueError(f"attachments and forces_N must both be (K, 3), got {g.shape} and {f.shape}")
    if mass_kg <= 0.0 or length_m <= 0.0:
        raise ValueError(f"mass_kg and length_m must be > 0, got {mass_kg} and {length_m}")
    J = np.asarray(inertia_kg_m2, dtype=float)
    B = np.zeros((12, len(g)))
    B[3:6] = f.T / (mass_kg * GRAVITY)
    B[9:12] = (length_m / GRAVITY) * (np.cross(g, f) / J).T
    return B


def controllability_matrix(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Kalman controllability matrix [B, AB, …, Aⁿ⁻¹B], (n, n·m)."""
    blocks = [B]
    for _ in range(A.shape[0] - 1):
        blocks.append(A @ blocks[-1])
    return np.hstack(blocks)


def controllable_part_logdet(C: np.ndarray, dim: int) -> float:
    """ln of the product of the ``dim`` largest eigenvalues of C Cᵀ: the det of C Cᵀ
    restricted to a ``dim``-dimensional controllable subspace.

    −inf when C has rank < ``dim`` (singular values below numpy's matrix_rank
    tolerance, max(shape)·eps·σ_max, count as zero), so a rank loss reads exactly 0.
    """
    s = np.linalg.svd(C, compute_uv=False)
    s = s[:dim]
    if len(s) < dim or s[-1] <= max(C.shape) * np.finfo(float).eps * s[0]:
        return float("-inf")
    return float(2.0 * np.sum(np.log(s)))


def _generic_rank(n_inputs: int, gravity_coupling: bool) -> int:
    return 12 if gravity_coupling else 2 * min(n_inputs, 6)


def _mass_inertia(mass_kg: float, inertia_kg_m2: np.ndarray | None) -> np.ndarray:
    return box_inertia(mass_kg) if inertia_kg_m2 is None else np.asarray(inertia_kg_m2, dtype=float)


def tension_controllability_det(
    alpha: float,
    beta: float,
    attachments: np.ndarray | None = None,
    *,
    mass_kg: float = DEFAULT_MASS_KG,
    inertia_kg_m2: np.ndarray | None = None,
    length_m: float = CONTAINER_REF_LENGTH_M,
    gravity_coupling: bool = False,
) -> float:
    """Normalised det(C Cᵀ) of the controllable part, tension inputs δT_i (dimensionless).

    alpha, beta: cable direction (rad, module conventions); attachments (N, 3) FRD, m
    (default SPEC points 1–4); inertia (3,) principal, kg·m² (default uniform box
    of ``mass_kg``). Exactly 0 where the tension wrenches lose rank (to round-off).
    """
    g = _default_attachments(attachments)
    # Inputs δT_i in units of m g: m g û_i of force per unit input.
    u = cable_directions(alpha, beta, g)
    B = normalised_input_matrix(g, mass_kg * GRAVITY * u, mass_kg, _mass_inertia(mass_kg, inertia_kg_m2), length_m)
    C = controllability_matrix(hover_state_matrix(gravity_coupling), B)
    return float(np.exp(controllable_part_logdet(C, _generic_rank(len(g), gravity_coupling))))


def direction_input_forces(alpha: float, beta: float, attachments: np.ndarray, mass_kg: float) -> np.ndarray:
    """∂(T û_i)/∂α_i and ∂(T û_i)/∂β_i at T = m g/(N cos α), (2N, 3) FRD, N/rad
    (rows: all α inputs, then all β inputs)."""
    g = np.asarray(attachments, dtype=float)
    tension = mass_kg * GRAVITY / (len(g) * np.cos(alpha))
    sign = np.sign(g[:, 0] * g[:, 1])
    psi = np.arctan2(g[:, 1], g[:, 0]) + sign * beta
    d_alpha = np.column_stack([np.cos(alpha) * np.cos(psi), np.cos(alpha) * np.sin(psi), np.full(len(g), np.sin(alpha))])
    # β_i is each cable's own azimuth offset: d ψ_i / d β_i = 1 (the pattern sign only
    # fixes the trim), so this is just the azimuthal derivative.
    d_beta = np.column_stack([-np.sin(alpha) * np.sin(psi), np.sin(alpha) * np.cos(psi), np.zeros(len(g))])
    return tension * np.vstack([d_alpha, d_beta])


def direction_controllability_logdet(
    alpha: float,
    beta: float = 0.0,
    attachments: np.ndarray | None = None,
    *,
    mass_kg: float = DEFAULT_MASS_KG,
    inertia_kg_m2: np.ndarray | None = None,
    length_m: float = CONTAINER_REF_LENGTH_M,
    gravity_coupling: bool = False,
) -> float:
    """ln det of the normalised controllability Gram C Cᵀ, direction inputs (α_i, β_i).

    Constant tension T = m g/(N cos α); 2N inputs in rad; β = 0 puts the cables at
    the attachment azimuths. −inf at α = 0 (azimuth inputs then do nothing).
    """
    g = _default_attachments(attachments)
    f = direction_input_forces(alpha, beta, g, mass_kg)
    B = normalised_input_matrix(np.vstack([g, g]), f, mass_kg, _mass_inertia(mass_kg, inertia_kg_m2), length_m)
    C = controllability_matrix(hover_state_matrix(gravity_coupling), B)
    return controllable_part_logdet(C, _generic_rank(2 * len(g), gravity_coupling))


# --- controllability study ----------------------------------------------------------


def controllability_study(
    out_dir: Path,
    *,
    attachments: np.ndarray | None = None,
    mass_kg: float = DEFAULT_MASS_KG,
    length_m: float = CONTAINER_REF_LENGTH_M,
    alphas_deg: np.ndarray | None = None,
    betas_deg: np.ndarray | None = None,
    direction_alphas_deg: np.ndarray | None = None,
    gravity_coupling: bool = False,
) -> dict:
    """Hover controllability of the payload by cable tensions and by cable directions
    (``multilift analyze controllability``; definitions in the module docstring).

    (a) det over an α × β grid (default α = 2.5°…87.5° plus the attachment angle α_g,
    β = −180°…180° in 5° steps) → controllability_tension.csv (alpha_deg, beta_deg,
    det) and controllability_tension.png; (b) ln det over α (default 1°…85°) at β = 0
    → controllability_direction.csv (alpha_deg, beta_deg, logdet) and
    controllability_direction.png; plus controllability_summary.json. Returns the
    summary (headline numbers).
    """
    g = _default_attachments(attachments)
    inertia = box_inertia(mass_kg)
    alpha_g = float(np.rad2deg(np.mean(attachment_angle(g))))
    alphas = np.arange(2.5, 88.0, 2.5) if alphas_deg is None else np.asarray(alphas_deg, dtype=float)
    alphas = np.unique(np.append(alphas, alpha_g))  # the radial point lies on the grid
    betas = np.arange(-180.0, 180.1, 5.0) if betas_deg is None else np.asarray(betas_deg, dtype=float)
    d_alphas = np.arange(1.0, 85.5, 1.0) if direction_alphas_deg is None else np.asarray(direction_alphas_deg, dtype=float)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    kw = dict(mass_kg=mass_kg, inertia_kg_m2=inertia, length_m=length_m, gravity_coupling=gravity_coupling)

    det = np.array(
        [[tension_controllability_det(np.deg2rad(a), np.deg2rad(b), g, **kw) for b in betas] for a in alphas]
    )
    write_table(out_dir / TENSION_CSV, ["alpha_deg", "beta_deg", "det"],
                [[float(a), float(b), float(det[i, j])] for i, a in enumerate(alphas) for j, b in enumerate(betas)])
    logdet = np.array([direction_controllability_logdet(np.deg2rad(a), 0.0, g, **kw) for a in d_alphas])
    write_table(out_dir / DIRECTION_CSV, ["alpha_deg", "beta_deg", "logdet"],
                [[float(a), 0.0, float(v)] for a, v in zip(d_alphas, logdet)])

    # Largest α at which the trim tension m g/(N cos α) stays within the capacity.
    cos_lim = mass_kg * GRAVITY / (len(g) * CABLE_TENSION_MAX_N)
    alpha_tmax = float(np.rad2deg(np.arccos(cos_lim))) if cos_lim < 1.0 else None
    i_max, j_max = np.unravel_index(np.argmax(det), det.shape)

    def det_at(a_deg: float, b_deg: float) -> float:
        return tension_controllability_det(np.deg2rad(a_deg), np.deg2rad(b_deg), g, **kw)

    summary = {
        "definition": (
            "dimensionless (lengths / l, time / sqrt(l/g), forces / (m g)); A = "
            + ("hover linearisation with gravity tilt coupling; det(C C^T) over all 12 states"
               if gravity_coupling else
               "6-DOF double integrator; det(C C^T) on the controllable subspace (product of its "
               "r largest eigenvalues; r = 8 for 4 tensions, 12 for 8 direction inputs)")
            + "; direction logdet is natural log"
        ),
        "mass_kg": mass_kg,
        "length_m": length_m,
        "gravity_coupling": gravity_coupling,
        "attachment_angle_deg": alpha_g,
        "tension": {
            "det_cables_along_g": det_at(alpha_g, 0.0),
            "det_max": float(det[i_max, j_max]),
            "det_max_at_deg": [float(alphas[i_max]), float(betas[j_max])],
            "det_alpha37_beta45_lateral": det_at(37.0, 45.0),
            "det_alpha37_beta-45_fore_aft": det_at(37.0, -45.0),
            "det_alpha37_beta0_radial": det_at(37.0, 0.0),
            "zero_set": "beta = 0 or +-180 deg at any alpha (radial lean; contains cables along g_i at alpha_g), "
                        "alpha = 0 (vertical), alpha -> 90 deg at beta = +-45, +-135 deg",
        },
        "direction": {
            "logdet_at_alpha_deg": {f"{a:g}": direction_controllability_logdet(np.deg2rad(a), 0.0, g, **kw)
                                    for a in (10.0, 20.0, 37.0, 60.0)},
            "monotonic_in_alpha": bool(np.all(np.diff(logdet) > 0.0)),
            "alpha_at_tension_limit_deg": alpha_tmax,
        },
        "files": [TENSION_CSV, TENSION_PLOT, DIRECTION_CSV, DIRECTION_PLOT, "controllability_summary.json"],
    }
    _plot_tension_map(out_dir / TENSION_PLOT, alphas, betas, det, alpha_g, gravity_coupling)
    _plot_direction(out_dir / DIRECTION_PLOT, d_alphas, logdet, alpha_tmax, mass_kg, gravity_coupling)
    write_summary(out_dir / "controllability_summary.json", summary)
    return summary


def _plot_tension_map(path: Path, alphas: np.ndarray, betas: np.ndarray, det: np.ndarray, alpha_g: float,
                      gravity_coupling: bool) -> None:
    floor = -12.0
    with np.errstate(divide="ignore"):
        log_det = np.maximum(np.log10(det), floor)
    fig, ax = plt.subplots(figsize=(8.5, 6))
    mesh = ax.pcolormesh(alphas, betas, log_det.T, shading="nearest", cmap="magma", vmin=floor)
    fig.colorbar(mesh, ax=ax, label=f"log₁₀ det(C̃C̃ᵀ) of the controllable part (–), floored at {floor:g}")
    ax.plot(alpha_g, 0.0, "c*", ms=16, mec="k", label=f"every û_i along g_i (α = α_g = {alpha_g:.1f}°, β = 0)")
    for b in (-180.0, 0.0, 180.0):
        ax.axhline(b, color="c", ls=":", lw=1)
    ax.annotate("β = 0°, ±180° (radial lean): tensions ∝ (+,−,+,−) are self-equilibrated → det = 0",
                (60.0, 0.0), xytext=(40.0, 20.0), fontsize=8, ha="center",
                bbox=dict(boxstyle="round", fc="w", alpha=0.85), arrowprops=dict(arrowstyle="->", lw=0.8))
    for a in (33.0, 39.0):
        ax.axvline(a, color="w", ls="--", lw=0.8)
    ax.annotate("SPEC hover sweep\nα = 33…39°", (36.0, 150.0), ha="center", fontsize=8, color="k",
                bbox=dict(boxstyle="round", fc="w", alpha=0.8))
    ax.set_xlabel("cable angle from payload −z, α (deg)")
    ax.set_ylabel("lean azimuth from attachment azimuth, β (deg)\n(+45°: sideways, −45°: fore/aft)")
    model = "gravity-coupled hover" if gravity_coupling else "double integrator"
    ax.set_title(f"Tension-input controllability at hover (4 cables, fixed body directions)\n"
                 f"normalised by m, ℓ and g; {model}")
    ax.set_yticks(np.arange(-180, 181, 45))
    ax.legend(loc="lower right", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)


def _plot_direction(path: Path, alphas: np.ndarray, logdet: np.ndarray, alpha_tmax: float | None, mass_kg: float,
                    gravity_coupling: bool) -> None:
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.plot(alphas, logdet, "-", lw=2, label="ln det(C̃C̃ᵀ), inputs δα_i, δβ_i at T = m g/(N cos α)")
    ax.axvspan(33.0, 39.0, color="C2", alpha=0.2, label="SPEC hover sweep α = 33…39°")
    if alpha_tmax is not None:
        ax.axvline(alpha_tmax, color="C3", ls="--",
                   label=f"T reaches {CABLE_TENSION_MAX_N:.0f} N at α = {alpha_tmax:.1f}° (m = {mass_kg:g} kg)")
    ax.set_xlabel("cable spread angle from payload −z, α (deg); β = 0 (attachment azimuths)")
    ax.set_ylabel("ln det of normalised controllability Gram (–)")
    model = "gravity-coupled hover" if gravity_coupling else "double integrator"
    ax.set_title(f"Direction-input controllability at hover vs cable spread\n(4 cables, constant tension; {model})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)
