"""From cable forces to helicopter references (SPEC §3.3).

With l_i = L0 + |F_i|/k and u_i = F_i/|F_i| (payload body frame, FRD):
r_i^CG = g_i + l_i u_i, r_i = p + R r_i^CG,
v_i = v + R (ṙ_i^CG + ω × r_i^CG),
a_i = a + R (r̈_i^CG + 2 ω × ṙ_i^CG + ω̇ × r_i^CG + ω × (ω × r_i^CG)).

SPEC §3.3 writes ṙ^CG = l̇_i u_i (the stretch rate only) and drops r̈^CG. Here the
body-frame rates of r^CG (supplied by the caller, e.g. filtered differences of
successive commands) also carry l_i u̇_i: a moment command swings the cable
directions, and with a 50 m cable that is the dominant helicopter motion, so
leaving it to the position feedback alone costs the helicopter loop its phase.
Passing rates of zero reproduces the rigid-formation case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from multilift_mj.jit import njit


@dataclass
class HelicopterReference:
    pos: np.ndarray  # (N, 3) NED, m
    vel: np.ndarray  # (N, 3) NED, m/s
    acc: np.ndarray  # (N, 3) NED, m/s²
    r_cg_body: np.ndarray  # (N, 3) FRD, m: helicopter CG relative to payload CG


@njit
def cable_geometry(forces_body: np.ndarray, attachments: np.ndarray, length_m: float, stiffness: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r_cg (N,3) FRD, l (N,), u (N,3)) for commanded cable forces (N,3) FRD."""
    n = forces_body.shape[0]
    r_cg = np.empty((n, 3))
    length = np.empty(n)
    u = np.empty((n, 3))
    for i in range(n):
        t = math.sqrt(forces_body[i, 0] ** 2 + forces_body[i, 1] ** 2 + forces_body[i, 2] ** 2)
        inv = 1.0 / max(t, 1e-9)
        length[i] = length_m + t / stiffness
        for j in range(3):
            u[i, j] = forces_body[i, j] * inv
            r_cg[i, j] = attachments[i, j] + length[i] * u[i, j]
    return r_cg, length, u


@njit
def _reference_kinematics(r_cg, pos, vel, R, omega, acc, omega_dot, r_rate, r_acc):
    """p + R r, v + R(ṙ + ω×r), a + R(r̈ + 2ω×ṙ + ω̇×r + ω×(ω×r)) for each row of r_cg."""
    n = r_cg.shape[0]
    out_p = np.empty((n, 3))
    out_v = np.empty((n, 3))
    out_a = np.empty((n, 3))
    vb = np.empty(3)
    ab = np.empty(3)
    for i in range(n):
        rx, ry, rz = r_cg[i, 0], r_cg[i, 1], r_cg[i, 2]
        wrx = omega[1] * rz - omega[2] * ry
        wry = omega[2] * rx - omega[0] * rz
        wrz = omega[0] * ry - omega[1] * rx
        dx, dy, dz = r_rate[i, 0], r_rate[i, 1], r_rate[i, 2]
        vb[0], vb[1], vb[2] = wrx + dx, wry + dy, wrz + dz
        ab[0] = omega_dot[1] * rz - omega_dot[2] * ry + omega[1] * wrz - omega[2] * wry + 2.0 * (omega[1] * dz - omega[2] * dy) + r_acc[i, 0]
        ab[1] = omega_dot[2] * rx - omega_dot[0] * rz + omega[2] * wrx - omega[0] * wrz + 2.0 * (omega[2] * dx - omega[0] * dz) + r_acc[i, 1]
        ab[2] = omega_dot[0] * ry - omega_dot[1] * rx + omega[0] * wry - omega[1] * wrx + 2.0 * (omega[0] * dy - omega[1] * dx) + r_acc[i, 2]
        for j in range(3):
            out_p[i, j] = pos[j] + R[j, 0] * rx + R[j, 1] * ry + R[j, 2] * rz
            out_v[i, j] = vel[j] + R[j, 0] * vb[0] + R[j, 1] * vb[1] + R[j, 2] * vb[2]
            out_a[i, j] = acc[j] + R[j, 0] * ab[0] + R[j, 1] * ab[1] + R[j, 2] * ab[2]
    return out_p, out_v, out_a


def helicopter_reference(
    forces_body: np.ndarray,
    attachments: np.ndarray,
    length_m: float,
    stiffness: float,
    pos: np.ndarray,
    vel: np.ndarray,
    R: np.ndarray,
    omega: np.ndarray,
    acc: np.ndarray,
    omega_dot: np.ndarray,
    r_cg_rate: np.ndarray | None = None,
    r_cg_acc: np.ndarray | None = None,
    r_cg: np.ndarray | None = None,
) -> HelicopterReference:
    """Helicopter position/velocity/acceleration references, NED.

    pos, vel, acc (3,) payload NED; R (3,3) FRD→NED; omega, omega_dot (3,) FRD;
    r_cg_rate, r_cg_acc (N,3) FRD: body-frame rates of r_i^CG (zero if None);
    r_cg (N,3): `cable_geometry(...)[0]` if the caller has it already.
    """
    if r_cg is None:
        r_cg = cable_geometry(forces_body, attachments, length_m, stiffness)[0]
    zero = np.zeros_like(r_cg)
    p, v, a = _reference_kinematics(
        r_cg, pos, vel, np.ascontiguousarray(R), omega, acc, omega_dot,
        zero if r_cg_rate is None else r_cg_rate, zero if r_cg_acc is None else r_cg_acc,
    )
    return HelicopterReference(p, v, a, r_cg)


def symmetric_hover_forces(attachments: np.ndarray, weight_N: float, cable_angle_rad: float) -> np.ndarray:
    """Equal-tension cable forces (N,3) FRD carrying `weight_N`, each leaning out radially
    along its attachment azimuth at the cable angle. Zero net moment for the symmetric
    layouts of `geometry.attachment_points` (Σ cos β_i = Σ sin β_i = 0)."""
    n = attachments.shape[0]
    beta = np.arctan2(attachments[:, 1], attachments[:, 0])
    tension = weight_N / (n * np.cos(cable_angle_rad))
    s, c = np.sin(cable_angle_rad), np.cos(cable_angle_rad)
    return tension * np.column_stack([s * np.cos(beta), s * np.sin(beta), -c * np.ones(n)])
