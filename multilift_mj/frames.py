"""Frames and attitude conventions — the only module that converts to MuJoCo's world.

Conventions (SPEC §1):

* inertial frame NED (x North, y East, z Down); payload body frame FRD;
* Euler angles (φ, θ, ψ) in the 3-2-1 sequence: R = Rz(ψ) Ry(θ) Rx(φ) maps body → NED;
* MuJoCo world is z-up: x = North, y = West, z = Up, i.e. v_mj = D v_ned with
  D = diag(1, −1, −1); body FRD ↔ FLU the same way;
* quaternions (w, x, y, z), MuJoCo's order.

A rotation R_ned (FRD → NED) corresponds to R_mj = D R_ned D (FLU → MuJoCo world).
"""

from __future__ import annotations

import math

import numpy as np

from multilift_mj.jit import njit

#: NED ↔ MuJoCo world (and FRD ↔ FLU) axis map; it is its own inverse.
D = np.diag([1.0, -1.0, -1.0])
_D = np.array([1.0, -1.0, -1.0])


def ned_to_mj(v: np.ndarray) -> np.ndarray:
    """Vector(s) (..., 3) from NED to MuJoCo world (or FRD to FLU)."""
    return np.asarray(v, dtype=float) * _D


mj_to_ned = ned_to_mj  # D is an involution
frd_to_flu = ned_to_mj
flu_to_frd = ned_to_mj


def rot_ned_to_mj(R: np.ndarray) -> np.ndarray:
    """Rotation(s) (..., 3, 3) FRD→NED into FLU→MuJoCo world: D R D."""
    return np.asarray(R, dtype=float) * np.outer(_D, _D)


rot_mj_to_ned = rot_ned_to_mj


def euler_to_dcm(euler: np.ndarray) -> np.ndarray:
    """3-2-1 Euler angles (φ, θ, ψ), rad → rotation body→inertial, (..., 3, 3)."""
    e = np.asarray(euler, dtype=float)
    cf, sf = np.cos(e[..., 0]), np.sin(e[..., 0])
    ct, st = np.cos(e[..., 1]), np.sin(e[..., 1])
    cp, sp = np.cos(e[..., 2]), np.sin(e[..., 2])
    R = np.empty(e.shape[:-1] + (3, 3))
    R[..., 0, 0] = ct * cp
    R[..., 0, 1] = sf * st * cp - cf * sp
    R[..., 0, 2] = cf * st * cp + sf * sp
    R[..., 1, 0] = ct * sp
    R[..., 1, 1] = sf * st * sp + cf * cp
    R[..., 1, 2] = cf * st * sp - sf * cp
    R[..., 2, 0] = -st
    R[..., 2, 1] = sf * ct
    R[..., 2, 2] = cf * ct
    return R


def dcm_to_euler(R: np.ndarray) -> np.ndarray:
    """Rotation body→inertial (..., 3, 3) → 3-2-1 Euler angles (φ, θ, ψ), rad.

    ψ and φ in (−π, π], θ in [−π/2, π/2].
    """
    R = np.asarray(R, dtype=float)
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    theta = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([phi, theta, psi], axis=-1)


def quat_to_dcm(q: np.ndarray) -> np.ndarray:
    """Unit quaternion(s) (..., 4) (w, x, y, z) → rotation matrix (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def dcm_to_quat(R: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) → unit quaternion (w, x, y, z) with w ≥ 0 (Shepperd)."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q = q / np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def euler_ned_to_mj_quat(euler: np.ndarray) -> np.ndarray:
    """Payload 3-2-1 Euler angles (NED/FRD) → MuJoCo free-joint quaternion (FLU→world)."""
    return dcm_to_quat(rot_ned_to_mj(euler_to_dcm(euler)))


def mj_quat_to_dcm_ned(q: np.ndarray) -> np.ndarray:
    """MuJoCo free-joint quaternion (FLU→world) → rotation FRD→NED, (..., 3, 3)."""
    return rot_mj_to_ned(quat_to_dcm(q))


@njit
def euler_rates_to_body_rates(euler: np.ndarray, euler_dot: np.ndarray) -> np.ndarray:
    """(φ̇, θ̇, ψ̇) → body rates (p, q, r) for 3-2-1 Euler angles (compiled: also used in kernels)."""
    sf, cf = math.sin(euler[0]), math.cos(euler[0])
    st, ct = math.sin(euler[1]), math.cos(euler[1])
    return np.array(
        (
            euler_dot[0] - st * euler_dot[2],
            cf * euler_dot[1] + sf * ct * euler_dot[2],
            -sf * euler_dot[1] + cf * ct * euler_dot[2],
        )
    )


def body_rates_to_euler_rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Body rates (p, q, r) → (φ̇, θ̇, ψ̇) for 3-2-1 Euler angles (singular at θ = ±90°)."""
    phi, theta = euler[0], euler[1]
    sf, cf = np.sin(phi), np.cos(phi)
    tt, ct = np.tan(theta), np.cos(theta)
    p, q, r = omega
    return np.array([p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct])


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angle(s) to (−π, π]."""
    return -((-np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi)


@njit
def euler_to_dcm_one(euler: np.ndarray) -> np.ndarray:
    """`euler_to_dcm` for a single (3,) attitude, compiled (the control loop's hot path)."""
    cf, sf = math.cos(euler[0]), math.sin(euler[0])
    ct, st = math.cos(euler[1]), math.sin(euler[1])
    cp, sp = math.cos(euler[2]), math.sin(euler[2])
    R = np.empty((3, 3))
    R[0, 0] = ct * cp
    R[0, 1] = sf * st * cp - cf * sp
    R[0, 2] = cf * st * cp + sf * sp
    R[1, 0] = ct * sp
    R[1, 1] = sf * st * sp + cf * cp
    R[1, 2] = cf * st * sp - sf * cp
    R[2, 0] = -st
    R[2, 1] = sf * ct
    R[2, 2] = cf * ct
    return R


@njit
def observe_mj(qpos: np.ndarray, qvel: np.ndarray, pq: int, pv: int, heli_q: np.ndarray, heli_v: np.ndarray):
    """Payload and helicopter state in NED/FRD from MuJoCo qpos/qvel (compiled).

    Returns pos (3,), vel (3,) NED; R (3,3) FRD→NED; euler (3,); omega (3,) FRD;
    heli_pos, heli_vel (N,3) NED. heli_q/heli_v (N,3) hold the slide-joint addresses.
    Same conventions as `mj_quat_to_dcm_ned` / `dcm_to_euler` (tested against them).
    """
    w, x, y, z = qpos[pq + 3], qpos[pq + 4], qpos[pq + 5], qpos[pq + 6]
    nq = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / nq, x / nq, y / nq, z / nq
    Rm = np.empty((3, 3))  # FLU → MuJoCo world
    Rm[0, 0] = 1 - 2 * (y * y + z * z)
    Rm[0, 1] = 2 * (x * y - w * z)
    Rm[0, 2] = 2 * (x * z + w * y)
    Rm[1, 0] = 2 * (x * y + w * z)
    Rm[1, 1] = 1 - 2 * (x * x + z * z)
    Rm[1, 2] = 2 * (y * z - w * x)
    Rm[2, 0] = 2 * (x * z - w * y)
    Rm[2, 1] = 2 * (y * z + w * x)
    Rm[2, 2] = 1 - 2 * (x * x + y * y)
    d = np.array((1.0, -1.0, -1.0))  # the D of this module
    R = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            R[i, j] = d[i] * Rm[i, j] * d[j]
    euler = np.array((math.atan2(R[2, 1], R[2, 2]), -math.asin(min(1.0, max(-1.0, R[2, 0]))), math.atan2(R[1, 0], R[0, 0])))
    pos = np.empty(3)
    vel = np.empty(3)
    omega = np.empty(3)
    for j in range(3):
        pos[j] = d[j] * qpos[pq + j]
        vel[j] = d[j] * qvel[pv + j]
        omega[j] = d[j] * qvel[pv + 3 + j]
    n = heli_q.shape[0]
    hp = np.empty((n, 3))
    hv = np.empty((n, 3))
    for i in range(n):
        for j in range(3):
            hp[i, j] = d[j] * qpos[heli_q[i, j]]
            hv[i, j] = d[j] * qvel[heli_v[i, j]]
    return pos, vel, R, euler, omega, hp, hv


@njit
def ned_to_mj_into(src: np.ndarray, dst: np.ndarray) -> None:
    """`ned_to_mj` into a preallocated array (compiled): src, dst contiguous (3,) or (N, 3).
    Also MuJoCo → NED and FRD ↔ FLU (D is an involution)."""
    a = src.reshape(src.size)
    b = dst.reshape(dst.size)
    for i in range(a.size):
        b[i] = -a[i] if i % 3 else a[i]
