"""Compiled (numba) fast path of the per-physics-step force hook.

`physics.hooks.ForceHook` calls :func:`hook_kernel` when numba is importable (set
MULTILIFT_NO_NUMBA=1 to force the pure-Python path). The kernel computes exactly what
the Python path computes — gated cable damping, container aerodynamics by bilinear
interpolation of the coefficient table, helicopter drag — and a test holds the two
to round-off. It works in MuJoCo's world frame; the only frame change it makes is
the body FLU ↔ FRD sign flip of y and z around the aero table lookup, which mirrors
`frames.D` (kept here because the kernel cannot call Python).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.jit import AVAILABLE, njit  # noqa: F401  (AVAILABLE re-exported)

#: mjtState bit of the simulation time (mjtype.h: mjSTATE_TIME = 1 << 0).
MJSTATE_TIME = 1


def _mujoco_c_api():
    """mj_step1, mj_step2 and mj_getState of the libmujoco the Python bindings loaded,
    callable from compiled code with the `_address` of an MjModel and an MjData (and,
    for mj_getState, the address of a float64 buffer), resolved by symbol name so that
    compiled functions calling them can be cached on disk. (None, None, None) when
    numba or the shared library is not available."""
    if not AVAILABLE:
        return None, None, None
    import glob
    import os

    import llvmlite.binding as llvm
    import mujoco
    from numba import types

    libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*.so*")))
    if not libs:  # pragma: no cover - other platforms' library names
        return None, None, None
    llvm.load_library_permanently(libs[0])
    step = types.void(types.uint64, types.uint64)  # (const mjModel*, mjData*)
    # void mj_getState(const mjModel* m, const mjData* d, mjtNum* state, int sig); pointers as addresses
    get_state = types.void(types.uint64, types.uint64, types.uint64, types.int32)
    return (types.ExternalFunction("mj_step1", step), types.ExternalFunction("mj_step2", step),
            types.ExternalFunction("mj_getState", get_state))  # fmt: skip


mj_step1, mj_step2, mj_getState = _mujoco_c_api()


class AeroTable(NamedTuple):
    """A ContainerAero coefficient table as the kernel reads it (`aero_table`)."""

    table: np.ndarray  # (na·nb, 6) CX, CY, CZ, Cl, Cm, Cn on the (α, β) grid
    a0: float
    b0: float
    inv_da: float
    inv_db: float
    imax: int
    jmax: int
    nb: int
    half_rho_S: float
    ell: float
    v_eps: float


class HookState(NamedTuple):
    """Everything `hook_kernel` reads and writes: MjData views, resolved ids, cable
    constants, the wind (MuJoCo world frame, set each control step) and output buffers."""

    ten_length: np.ndarray
    ten_velocity: np.ndarray
    cable_ids: np.ndarray
    site_xpos: np.ndarray
    attach_ids: np.ndarray
    hook_ids: np.ndarray
    xipos: np.ndarray
    xmat: np.ndarray
    qvel: np.ndarray
    xfrc: np.ndarray
    heli_bodies: np.ndarray
    heli_qvel: np.ndarray
    payload_body: int
    payload_qvel: int
    L0: float
    k: float
    c: float
    wind_p: np.ndarray  # (3,) payload wind, MuJoCo world
    wind_h: np.ndarray  # (N, 3) helicopter wind, MuJoCo world
    aero_on: bool
    drag_on: bool
    drag_k: float
    aero: AeroTable
    out_tension: np.ndarray
    out_damping: np.ndarray
    out_dir: np.ndarray
    out_aero: np.ndarray  # (6,) body-frame (FRD) aero force and moment
    active: np.ndarray  # (N,) bool: the cable transmits force (False once it broke or was released)


@njit
def hook_kernel(h):  # pragma: no cover - compiled
    """Gated cable damping, container aerodynamics and helicopter drag into h.xfrc;
    tensions, directions and the aero load into the output buffers."""
    ten_length, ten_velocity, cable_ids, site_xpos = h.ten_length, h.ten_velocity, h.cable_ids, h.site_xpos
    attach_ids, hook_ids, xipos, xmat, qvel, xfrc = h.attach_ids, h.hook_ids, h.xipos, h.xmat, h.qvel, h.xfrc
    heli_bodies, heli_qvel, payload_body, payload_qvel = h.heli_bodies, h.heli_qvel, h.payload_body, h.payload_qvel
    L0, k, c, wind_p, wind_h, aero_on, drag_on, drag_k = h.L0, h.k, h.c, h.wind_p, h.wind_h, h.aero_on, h.drag_on, h.drag_k
    at = h.aero
    table, a0, b0, inv_da, inv_db, imax, jmax, nb = at.table, at.a0, at.b0, at.inv_da, at.inv_db, at.imax, at.jmax, at.nb
    half_rho_S, ell, v_eps = at.half_rho_S, at.ell, at.v_eps
    out_tension, out_damping, out_dir, out_aero, active = h.out_tension, h.out_damping, h.out_dir, h.out_aero, h.active
    n = cable_ids.shape[0]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    tx = 0.0
    ty = 0.0
    tz = 0.0
    pb = payload_body
    cx, cy, cz = xipos[pb, 0], xipos[pb, 1], xipos[pb, 2]
    for i in range(n):
        cid = cable_ids[i]
        length = ten_length[cid]
        rate = ten_velocity[cid]
        stretch = length - L0
        td = 0.0
        t = 0.0
        if stretch > 0.0 and active[i]:  # a failed cable's spring is off in the model too (run.faults)
            t = k * stretch
            if rate > 0.0:
                td = c * rate
                t += td
        out_tension[i] = t
        out_damping[i] = td
        a = attach_ids[i]
        h = hook_ids[i]
        inv = 1.0 / max(length, 1e-9)
        ux = (site_xpos[h, 0] - site_xpos[a, 0]) * inv
        uy = (site_xpos[h, 1] - site_xpos[a, 1]) * inv
        uz = (site_xpos[h, 2] - site_xpos[a, 2]) * inv
        out_dir[i, 0] = ux
        out_dir[i, 1] = uy
        out_dir[i, 2] = uz
        px, py, pz = td * ux, td * uy, td * uz
        hb = heli_bodies[i]
        xfrc[hb, 0] = -px
        xfrc[hb, 1] = -py
        xfrc[hb, 2] = -pz
        xfrc[hb, 3] = 0.0
        xfrc[hb, 4] = 0.0
        xfrc[hb, 5] = 0.0
        fx += px
        fy += py
        fz += pz
        rx = site_xpos[a, 0] - cx
        ry = site_xpos[a, 1] - cy
        rz = site_xpos[a, 2] - cz
        tx += ry * pz - rz * py
        ty += rz * px - rx * pz
        tz += rx * py - ry * px
        if drag_on:
            q = heli_qvel[i]
            vx = qvel[q] - wind_h[i, 0]
            vy = qvel[q + 1] - wind_h[i, 1]
            vz = qvel[q + 2] - wind_h[i, 2]
            s = drag_k * math.sqrt(vx * vx + vy * vy + vz * vz)
            xfrc[hb, 0] -= s * vx
            xfrc[hb, 1] -= s * vy
            xfrc[hb, 2] -= s * vz
    for j in range(6):
        out_aero[j] = 0.0
    if aero_on:
        R = xmat[pb]  # (9,) row-major FLU → world
        pq = payload_qvel
        wx = qvel[pq] - wind_p[0]
        wy = qvel[pq + 1] - wind_p[1]
        wz = qvel[pq + 2] - wind_p[2]
        # body FLU = Rᵀ v; FRD flips y and z (frames.D)
        u = R[0] * wx + R[3] * wy + R[6] * wz
        v = -(R[1] * wx + R[4] * wy + R[7] * wz)
        w = -(R[2] * wx + R[5] * wy + R[8] * wz)
        v2 = u * u + v * v + w * w
        if v2 >= v_eps * v_eps:
            speed = math.sqrt(v2)
            sb = v / speed
            if sb > 1.0:
                sb = 1.0
            elif sb < -1.0:
                sb = -1.0
            fa = (math.atan2(w, u) - a0) * inv_da
            fb = (math.asin(sb) - b0) * inv_db
            ia = int(fa)
            jb = int(fb)
            ia = 0 if ia < 0 else (imax if ia > imax else ia)
            jb = 0 if jb < 0 else (jmax if jb > jmax else jb)
            s = fa - ia
            tt = fb - jb
            kk = ia * nb + jb
            qs = half_rho_S * v2
            w00 = (1.0 - s) * (1.0 - tt) * qs
            w01 = (1.0 - s) * tt * qs
            w10 = s * (1.0 - tt) * qs
            w11 = s * tt * qs
            for j in range(6):
                val = w00 * table[kk, j] + w01 * table[kk + 1, j] + w10 * table[kk + nb, j] + w11 * table[kk + nb + 1, j]
                out_aero[j] = val if j < 3 else ell * val
            # FRD → FLU, then body → world
            Fb0, Fb1, Fb2 = out_aero[0], -out_aero[1], -out_aero[2]
            Mb0, Mb1, Mb2 = out_aero[3], -out_aero[4], -out_aero[5]
            fx += R[0] * Fb0 + R[1] * Fb1 + R[2] * Fb2
            fy += R[3] * Fb0 + R[4] * Fb1 + R[5] * Fb2
            fz += R[6] * Fb0 + R[7] * Fb1 + R[8] * Fb2
            tx += R[0] * Mb0 + R[1] * Mb1 + R[2] * Mb2
            ty += R[3] * Mb0 + R[4] * Mb1 + R[5] * Mb2
            tz += R[6] * Mb0 + R[7] * Mb1 + R[8] * Mb2
    xfrc[pb, 0] = fx
    xfrc[pb, 1] = fy
    xfrc[pb, 2] = fz
    xfrc[pb, 3] = tx
    xfrc[pb, 4] = ty
    xfrc[pb, 5] = tz


def no_aero_table() -> AeroTable:
    """The table argument when the container aerodynamics are off (never read)."""
    from multilift_mj.constants import CONTAINER_REF_LENGTH_M

    return AeroTable(np.zeros((2, 6)), 0.0, 0.0, 1.0, 1.0, 0, 0, 1, 0.0, CONTAINER_REF_LENGTH_M, 1e-9)
