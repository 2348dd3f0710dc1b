"""Cable attachment geometry: the wrench map G and attachment layouts (SPEC §2.1, §3.2).

All vectors are in the payload body frame (FRD), metres.
"""

from __future__ import annotations

import math

import numpy as np

from multilift_mj.constants import ATTACHMENTS_6, ISO20_CORNER_INSET_M, ISO20_SIZE_M

#: Values of payload.kind: the source study's CONEX, or a 20 ft ISO container.
PAYLOAD_KINDS = ("conex", "iso20")


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix [v]× such that skew(v) @ u == cross(v, u)."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays; np.cross is ~20× slower on small inputs."""
    if a.ndim == 1 and b.ndim == 1:
        ax, ay, az = a.tolist()
        bx, by, bz = b.tolist()
        return np.array((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx))
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = ay * bz - az * by
    out[..., 1] = az * bx - ax * bz
    out[..., 2] = ax * by - ay * bx
    return out


def geometry_matrix(attachments: np.ndarray) -> np.ndarray:
    """G = [G_1 … G_N], G_i = [I₃; [g_i]×], shape (6, 3N).

    w = [F; M] = G @ F_cable, with F_cable the stacked (3N,) cable forces the cables
    exert on the payload at the attachment points (body frame).
    """
    g = np.asarray(attachments, dtype=float)
    n = g.shape[0]
    G = np.zeros((6, 3 * n))
    for i in range(n):
        G[0:3, 3 * i : 3 * i + 3] = np.eye(3)
        G[3:6, 3 * i : 3 * i + 3] = skew(g[i])
    return G


def attachment_points(n: int, kind: str = "conex") -> np.ndarray:
    """Attachment points for N cables on a payload of `kind`, (N, 3) FRD, m.

    kind "iso20": see :func:`iso20_attachment_points`. kind "conex":

    N = 4 and N = 6 use the source study's points (SPEC §2.1 table). Other N ≥ 3 get
    a generated symmetric layout: N points equally spaced in azimuth on the top face
    (g_z = −0.94 m) at the radius of the tabulated points (|g_xy| = 0.6582 m, so
    α_g = 35.0° for all), the first point at azimuth −135° and the order of the
    tabulated points (azimuth decreasing).
    """
    if n < 3:
        raise ValueError(f"helicopters.count must be >= 3, got {n}")
    if kind == "iso20":
        return iso20_attachment_points(n)
    if kind != "conex":
        raise ValueError(f"payload.kind must be one of {', '.join(PAYLOAD_KINDS)}, got {kind!r}")
    if n == 4:
        return ATTACHMENTS_6[:4].copy()
    if n == 6:
        return ATTACHMENTS_6.copy()
    radius = float(np.hypot(*ATTACHMENTS_6[0, :2]))
    az = np.deg2rad(-135.0) - 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(az), radius * np.sin(az), np.full(n, ATTACHMENTS_6[0, 2])])


def iso20_attachment_points(n: int) -> np.ndarray:
    """Lifting points of a 20 ft ISO container for N cables, (N, 3) FRD, m.

    N = 4: the four top corner fittings (ISO 1161; apertures `ISO20_CORNER_INSET_M` in
    from the sides and ends). Other N: intermediate points on the top edges (at the same
    inset) under N equally spaced azimuths β_k = 180° − k·360°/N, so each cable of the
    ring leans out radially over its point (:func:`radial_attachments`). These azimuths
    include both ends' midlines, and for N divisible by 4 both sides': the layout is
    mirror-symmetric about both vertical planes through the CG, with alternate cables
    mapped onto alternate cables (what `layout.two_rings_layout` needs for balance).
    """
    if n == 4:
        a = ISO20_SIZE_M[0] / 2.0 - ISO20_CORNER_INSET_M
        b = ISO20_SIZE_M[1] / 2.0 - ISO20_CORNER_INSET_M
        return np.array([[-a, -b, -ISO20_SIZE_M[2] / 2.0], [-a, b, -ISO20_SIZE_M[2] / 2.0], [a, b, -ISO20_SIZE_M[2] / 2.0], [a, -b, -ISO20_SIZE_M[2] / 2.0]])
    return radial_attachments("iso20", np.pi - 2.0 * np.pi * np.arange(n) / n)


def radial_attachments(kind: str, azimuths_rad: np.ndarray) -> np.ndarray:
    """(N, 3) FRD, m: attachment points under the given azimuths on the payload's top face.

    "conex": on the circle of the SPEC §2.1 points (|g_xy| = 0.6582 m, g_z = −0.94 m);
    "iso20": where the ray at each azimuth meets the top edges, inset by the corner
    fittings' `ISO20_CORNER_INSET_M` (g_z = −h/2).
    """
    b = np.asarray(azimuths_rad, dtype=float)
    c, s = np.cos(b), np.sin(b)
    if kind == "iso20":
        a = ISO20_SIZE_M[0] / 2.0 - ISO20_CORNER_INSET_M
        w = ISO20_SIZE_M[1] / 2.0 - ISO20_CORNER_INSET_M
        with np.errstate(divide="ignore"):
            scale = np.minimum(np.where(np.abs(c) > 1e-12, a / np.abs(c), np.inf), np.where(np.abs(s) > 1e-12, w / np.abs(s), np.inf))
        return np.column_stack([scale * c, scale * s, np.full(b.size, -ISO20_SIZE_M[2] / 2.0)])
    radius = float(np.hypot(*ATTACHMENTS_6[0, :2]))
    return np.column_stack([radius * c, radius * s, np.full(b.size, ATTACHMENTS_6[0, 2])])


def ring_cable_length(n: int, cable_angle_rad: float, min_separation_m: float, base_length_m: float = 50.0, margin: float = 1.15) -> float:
    """Shortest cable length (≥ base_length_m) at which N helicopters, leaning out
    radially at the commanded cable angle above the attachment points of
    `attachment_points(n)`, are `margin` × the minimum separation apart.

    The helicopters sit on a ring of radius ≈ L0·sin α (the attachment radius is under
    a metre), at the attachment azimuths: N = 8 at α = 37° on 50 m cables are only 23 m
    apart, and so are neighbours 45° apart in the six-point layout of SPEC §2.1 (hence
    65 m cables in transport_6heli). Below this length the allocator must stagger the
    cable angles, which makes the formation very sensitive to small force changes.
    """
    g = attachment_points(n)
    az = np.sort(np.arctan2(g[:, 1], g[:, 0]))
    gaps = np.diff(np.concatenate([az, az[:1] + 2.0 * np.pi]))
    spacing_per_length = 2.0 * np.sin(gaps.min() / 2.0) * np.sin(cable_angle_rad)
    return float(max(base_length_m, margin * min_separation_m / spacing_per_length))


def max_helicopters(cable_length_m: float, min_separation_m: float, attachment_radius_m: float = 1.85) -> int:
    """The most helicopters that can ever be `min_separation_m` apart on taut cables.

    Each helicopter sits on a sphere of radius ≤ R = L0 + |g| around the payload CG
    (|g| ≤ 1.85 m: the CONEX half-diagonal). Points on a sphere with chords ≥ d are the
    centres of disjoint spherical caps of angular radius θ/2, sin(θ/2) = d/2R; the caps'
    area bounds their count: N ≤ 2 / (1 − cos(θ/2)). (An upper bound: the allocator's
    tension and angle limits make the real limit lower.)
    """
    if min_separation_m <= 0:
        return 1 << 30
    r = cable_length_m + attachment_radius_m
    s = min_separation_m / (2.0 * r)
    if s >= 1.0:
        return 1
    gap = 1.0 - math.sqrt(1.0 - s * s)
    return 1 << 30 if gap <= 0.0 else int(min(2.0 / gap + 1e-9, 1 << 30))
