"""Helicopter references of `control.design = "li2014"`: the formation around the *measured*
payload state (Li 2014, eqs 2.18–2.22; SPEC §3.3).

With the commanded cable forces F_i (payload body frame, FRD), l_i = L0 + |F_i|/k and
u_i = F_i/|F_i| (`formation.cable_geometry`), r_i^CG = g_i + l_i u_i and, NED::

    r_i = p + R r_i^CG                                        (2.18–2.20)
    v_i = v + R (l̇_i u_i + ω × r_i^CG)                        (2.21)
    a_i = a + R (ω̇ × r_i^CG + ω × (ω × r_i^CG))               (2.22)

p, v, R (FRD→NED), ω (FRD) are the payload's *measured* state. a (NED) and ω̇ (FRD) are the
payload accelerations the caller passes: the top layer's commanded ones (`PayloadCommand
.acc_ned`, `.omega_dot_body`), as the existing ``formation_reference = "measured"`` branch
does — a measured payload acceleration would carry the cables' 3–6 rad/s modes straight
into the helicopter references.

What eq 2.21 leaves out: the time derivative of R r^CG is R(ṙ^CG + ω × r^CG) with
ṙ^CG = l̇ u + l u̇; the equation keeps the stretch rate l̇ u and drops the swing l u̇ (a
change of the commanded cable *direction*, e.g. the azimuth changes with which the hard-cone
allocation makes horizontal forces and yaw moments). Eq 2.22 likewise drops r̈^CG and the
Coriolis term 2ω × ṙ^CG. Both are followed here as written; the tests measure the size of
the l u̇ term along a run.

l̇_i, by default, is the *commanded* stretch rate: the filtered difference of successive
commanded lengths (first-order low-pass, time constant ``stretch_rate_tau_s``; 0 = the raw
backward difference), zero on the first step. A caller can pass its own ``length_rate``
(N,) instead, e.g. the measured tendon velocities (MuJoCo ``ten_velocity``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.control.formation import HelicopterReference, cable_geometry
from multilift_mj.jit import njit

__all__ = ["FormationState", "MeasuredFormation", "measured_formation", "stretch_rate_update"]


class FormationState(NamedTuple):
    """A MeasuredFormation's constants and stretch-rate filter state, for compiled code."""

    attachments: np.ndarray  # (N, 3) FRD, m
    length_m: float  # L0
    stiffness: float  # k, N/m
    dt: float  # control step, s
    rate_alpha: float  # low-pass coefficient of the stretch-rate difference
    prev_length: np.ndarray  # (N,) commanded length of the previous step, m
    length_rate: np.ndarray  # (N,) filtered l̇, m/s
    started: np.ndarray  # (1,) bool: prev_length holds a value


@njit
def stretch_rate_update(fs, length):
    """Filtered difference of the commanded lengths (N,) into fs.length_rate (zero on the first call)."""
    if not fs.started[0]:
        for i in range(length.shape[0]):
            fs.prev_length[i] = length[i]
            fs.length_rate[i] = 0.0
        fs.started[0] = True
        return
    for i in range(length.shape[0]):
        d = (length[i] - fs.prev_length[i]) / fs.dt
        fs.length_rate[i] += fs.rate_alpha * (d - fs.length_rate[i])
        fs.prev_length[i] = length[i]


@njit
def measured_formation(fs, forces_body, pos, vel, R, omega, acc, omega_dot, length_rate):
    """Eqs 2.18–2.22 → (pos (N,3), vel (N,3), acc (N,3) NED, r_cg (N,3) FRD, l (N,), u (N,3)).

    forces_body (N, 3) FRD, N; pos, vel, acc (3,) NED; R (3, 3) FRD→NED; omega, omega_dot
    (3,) FRD; length_rate (N,) m/s (l̇_i).
    """
    r_cg, length, u = cable_geometry(forces_body, fs.attachments, fs.length_m, fs.stiffness)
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
        ld = length_rate[i]
        vb[0], vb[1], vb[2] = ld * u[i, 0] + wrx, ld * u[i, 1] + wry, ld * u[i, 2] + wrz
        ab[0] = omega_dot[1] * rz - omega_dot[2] * ry + omega[1] * wrz - omega[2] * wry
        ab[1] = omega_dot[2] * rx - omega_dot[0] * rz + omega[2] * wrx - omega[0] * wrz
        ab[2] = omega_dot[0] * ry - omega_dot[1] * rx + omega[0] * wry - omega[1] * wrx
        for j in range(3):
            out_p[i, j] = pos[j] + R[j, 0] * rx + R[j, 1] * ry + R[j, 2] * rz
            out_v[i, j] = vel[j] + R[j, 0] * vb[0] + R[j, 1] * vb[1] + R[j, 2] * vb[2]
            out_a[i, j] = acc[j] + R[j, 0] * ab[0] + R[j, 1] * ab[1] + R[j, 2] * ab[2]
    return out_p, out_v, out_a, r_cg, length, u


@njit
def commanded_lengths(fs, forces_body):
    """l_i = L0 + |F_i|/k (N,) of commanded cable forces (N, 3)."""
    n = forces_body.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = fs.length_m + math.sqrt(forces_body[i, 0] ** 2 + forces_body[i, 1] ** 2 + forces_body[i, 2] ** 2) / fs.stiffness
    return out


class MeasuredFormation:
    """The li2014 formation (module docstring). attachments (N, 3) FRD, m; length_m L0;
    stiffness k (N/m); dt the control step; stretch_rate_tau_s the low-pass on l̇."""

    def __init__(self, attachments: np.ndarray, length_m: float, stiffness: float, dt: float, stretch_rate_tau_s: float = 0.1) -> None:
        g = np.ascontiguousarray(attachments, dtype=float)
        if g.ndim != 2 or g.shape[1] != 3:
            raise ValueError(f"attachments must have shape (N, 3), got {g.shape}")
        for name, v in (("length_m", length_m), ("stiffness", stiffness), ("dt", dt)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"MeasuredFormation: {name} must be finite and > 0, got {v}")
        if not (math.isfinite(stretch_rate_tau_s) and stretch_rate_tau_s >= 0.0):
            raise ValueError(f"MeasuredFormation: stretch_rate_tau_s must be finite and >= 0, got {stretch_rate_tau_s}")
        a = 1.0 if stretch_rate_tau_s == 0.0 else 1.0 - math.exp(-dt / stretch_rate_tau_s)
        n = g.shape[0]
        self._state = FormationState(g, float(length_m), float(stiffness), float(dt), a, np.zeros(n), np.zeros(n), np.zeros(1, dtype=np.bool_))

    def kernel_state(self) -> FormationState:
        return self._state

    def reset(self) -> None:
        self._state.started[0] = False
        self._state.length_rate[:] = 0.0

    def update(self, forces_body, pos, vel, R, omega, acc, omega_dot, length_rate=None) -> HelicopterReference:
        """One control step: the stretch-rate filter (unless `length_rate` (N,) is given), then
        eqs 2.18–2.22. Shapes and frames as `measured_formation`."""
        c = lambda x: np.ascontiguousarray(x, dtype=float)  # noqa: E731
        fs = self._state
        F = c(forces_body)
        if length_rate is None:
            stretch_rate_update(fs, commanded_lengths(fs, F))
            ld = fs.length_rate
        else:
            ld = c(length_rate)
        p, v, a, r_cg, _, _ = measured_formation(fs, F, c(pos), c(vel), c(R), c(omega), c(acc), c(omega_dot), ld)
        return HelicopterReference(p, v, a, r_cg)
