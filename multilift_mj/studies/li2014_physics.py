"""The computations behind the li2014 report's *Disagreements* section (no runs): the
payload's static roll/pitch stiffness from its cables at each cable angle, the cable-force
allocation's conditioning at each angle, and the gust force against wind speed.

Case: the study's hover (Table A.3): the 2000 kg CONEX on four cables at the Table A.2
attachment points g_i (body FRD, m; g_z = −0.94: above the CG), every cable at the angle α
from the payload's −z axis, leaning out along its attachment's azimuth ψ_i, tension
T = m g / (N cos α) (the hover trim; `geometry.attachment_points`). u_i is the unit cable
direction from the attachment towards its helicopter, F_i = T u_i the force on the payload.

**Static stiffness** K = −dM/dφ of the cables' moment M about the CG when the payload is
turned by a small angle φ about its body x (roll) or y (pitch) axis, tensions held:

* *world-fixed directions* (the cables keep their directions in the world, as with the
  helicopters held still and long cables): M(φ) = Σ (R g_i) × F_i, so
  K = −e·Σ (e × g_i) × F_i = W |g_z| + Σ_i T (g_⊥,i · u_⊥,i): positive, restoring, at
  every angle (the attachment points lie above the CG);
* *body-fixed directions* (the cables turn with the body, as the li2014 formation built on
  the measured attitude makes them): M(φ) = R Σ g_i × F_i = R M₀, so K = −e·(e × M₀) = 0:
  no passive moment at all, the payload's attitude is what the allocation commands.

Beside them `vertex_term` W·h, h the height of the CG above the point where the cable
lines meet (α < α_g: the vertex lies below the CG): the destabilising gravity moment of a
body pivoting about that vertex, the source's inverted-pendulum picture (Sec. 5.2.1,
Fig. 5.7). `moment_fd` turns the payload and differences the moment, for the tests.

**Allocation conditioning**: the roll/pitch rows of the map from the cable inputs to the
payload wrench, smallest singular value, m (N·m of moment per N of input):

* *radial, tensions only* (the directions fixed on the radial lines: the cone's apex
  azimuths): columns g_i × u_i. At α = α_g every cable line passes through the CG and the
  rows vanish: singular.
* *cone, tension and azimuth* (each cable free to swing round its cone at α, the study's
  eq 5.23 constraint, as this project's cone allocator): columns g_i × u_i for the tension
  and g_i × t_i for a unit force along the cone's azimuthal tangent t_i. Not singular at α_g.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from multilift_mj.constants import AIR_DENSITY, CONTAINER_REF_AREA_M2, GRAVITY
from multilift_mj.geometry import attachment_points

#: The study's payload mass (Table A.3), kg, and cable count.
MASS_KG = 2000.0
N_CABLES = 4
AXES = {"roll": np.array([1.0, 0.0, 0.0]), "pitch": np.array([0.0, 1.0, 0.0])}


def hover_case(
    alpha_deg: float, n: int = N_CABLES, mass_kg: float = MASS_KG
) -> tuple[np.ndarray, np.ndarray, float]:
    """(g (n, 3), F (n, 3), T): attachments, cable forces on the payload and the tension, body FRD."""
    g = attachment_points(n, "conex")
    a = math.radians(alpha_deg)
    psi = np.arctan2(g[:, 1], g[:, 0])
    u = np.stack([math.sin(a) * np.cos(psi), math.sin(a) * np.sin(psi), np.full(n, -math.cos(a))], axis=1)
    t = mass_kg * GRAVITY / (n * math.cos(a))
    return g, t * u, t


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by `angle` about the unit `axis`."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def cable_moment(g: np.ndarray, f: np.ndarray, axis: str, angle: float, directions: str) -> np.ndarray:
    """The cables' moment about the CG with the payload turned by `angle` about body `axis`,
    tensions held; `directions` "world" (forces keep their world direction) or "body"."""
    r = _rotation(AXES[axis], angle)
    forces = f if directions == "world" else f @ r.T
    return np.cross(g @ r.T, forces).sum(axis=0)


def static_stiffness(g: np.ndarray, f: np.ndarray, axis: str, directions: str) -> float:
    """K = −dM/dφ (N·m/rad) in closed form (module docstring); > 0 restores."""
    e = AXES[axis]
    if directions == "world":
        return float(-e @ np.cross(np.cross(e, g), f).sum(axis=0))
    m0 = np.cross(g, f).sum(axis=0)
    return float(-e @ np.cross(e, m0))


def moment_fd(g: np.ndarray, f: np.ndarray, axis: str, directions: str, h: float = 1e-6) -> float:
    """−dM/dφ by a central difference of `cable_moment` (the check of `static_stiffness`)."""
    e = AXES[axis]
    return float(
        -(e @ (cable_moment(g, f, axis, h, directions) - cable_moment(g, f, axis, -h, directions))) / (2 * h)
    )


def attachment_angle_deg(g: np.ndarray) -> float:
    """α_g = atan(|g_xy| / |g_z|), deg (35.0° for Table A.2)."""
    return float(np.degrees(np.mean(np.arctan2(np.hypot(g[:, 0], g[:, 1]), np.abs(g[:, 2])))))


def vertex_term(alpha_deg: float, mass_kg: float = MASS_KG, n: int = N_CABLES) -> tuple[float, float]:
    """(h, W·h): height (m) of the CG above the cable lines' vertex (> 0: vertex below the CG,
    α < α_g) and the gravity moment stiffness (N·m/rad) of a body pivoting about the vertex."""
    g = attachment_points(n, "conex")
    r = float(np.mean(np.hypot(g[:, 0], g[:, 1])))
    h = r / math.tan(math.radians(alpha_deg)) - float(np.mean(np.abs(g[:, 2])))
    return h, mass_kg * GRAVITY * h


def allocation_conditioning(alpha_deg: float) -> dict[str, float]:
    """Smallest singular value (m) of the roll/pitch rows: radial tensions only, and the cone
    (tension and azimuth per cable); module docstring."""
    g, f, t = hover_case(alpha_deg)
    u = f / t
    tangent = np.stack([-u[:, 1], u[:, 0], np.zeros(len(u))], axis=1)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    radial = np.cross(g, u)[:, :2].T
    cone = np.hstack([radial, np.cross(g, tangent)[:, :2].T])
    return {
        "radial_tension_only_m": float(np.linalg.svd(radial, compute_uv=False).min()),
        "cone_tension_and_azimuth_m": float(np.linalg.svd(cone, compute_uv=False).min()),
    }


def stiffness_table(angles_deg: Sequence[float]) -> list[dict[str, Any]]:
    """Per cable angle: the static stiffnesses (N·m/rad), the vertex term and the conditioning."""
    rows = []
    for a in angles_deg:
        g, f, _ = hover_case(float(a))
        h, wh = vertex_term(float(a))
        row: dict[str, Any] = {
            "cable_angle_deg": float(a),
            "vertex_below_cg_m": h,
            "vertex_term_Nm_per_rad": wh,
        }
        for axis in AXES:
            for d in ("world", "body"):
                row[f"{axis}_{d}_fixed_Nm_per_rad"] = static_stiffness(g, f, axis, d)
        row.update(allocation_conditioning(float(a)))
        rows.append(row)
    return rows


def gust_force_std(
    wind_speeds_mps: Sequence[float], altitude_m: float = 10.0, W20_mps: float = 15.0, cx: float = 1.05
) -> list[dict[str, float]]:
    """Per mean wind V: σ_u (eq 5.21 read as MIL-F-8785C, `physics.wind.dryden_scales`) and the
    std of the along-wind drag force linearised about the mean, ρ S C_X V σ_u (N): the gust
    force grows with V·u′. C_X = 1.05 is the shipped table's face-on value (`physics.aero.C_FACE`)."""
    from multilift_mj.physics.wind import dryden_scales

    s = dryden_scales(altitude_m, W20_mps)
    return [
        {
            "wind_speed_mps": float(v),
            "sigma_u_mps": s.sigma_u,
            "gust_force_std_N": AIR_DENSITY * CONTAINER_REF_AREA_M2 * cx * float(v) * s.sigma_u,
        }
        for v in wind_speeds_mps
    ]
