"""MuJoCo's side of the validation: its state and derivative as reference vectors.

`set_mujoco_state` / `mujoco_state` convert between MuJoCo's qpos, qvel, act, ctrl and
the reference state vector (NED/FRD, `reference.StateLayout`) and commands;
`mujoco_derivative` reads MuJoCo's time derivative of that vector after mj_forward.

How the MuJoCo side is run (``_prepare_rk4``): integrator RK4; the force hook
(gated damping, aero, drag) is installed as ``mjcb_passive`` so that it is evaluated
at every RK stage (MuJoCo reads ``xfrc_applied`` after the passive callback within the
same evaluation — checked in tests/test_validate.py); and the thrust actuators'
dyntype ``filterexact`` is switched to ``filter`` (the same ODE τṪ + T = T_cmd).
Reason: MuJoCo 4.0.1's RK4 applies the exact-filter update
``act += act_dot·τ(1 − e^(−h/τ))`` to the RK-averaged act_dot, i.e. the exponential
factor on top of the RK weights, which makes the thrust filter first order
(effective τ ≈ τ + h/2); with ``filter`` RK4 integrates it at fourth order. The
project's own loop uses Euler, where ``filterexact`` is exact.
"""

from __future__ import annotations

import contextlib
import math
from typing import Callable, Iterator

import mujoco
import numpy as np

from multilift_mj import frames
from multilift_mj.model import ModelIndex
from multilift_mj.validation import reference as ref

__all__ = ["mujoco_derivative", "mujoco_state", "passive_hook", "set_mujoco_state"]


@contextlib.contextmanager
def passive_hook(hook: Callable[[mujoco.MjModel, mujoco.MjData], None] | None) -> Iterator[None]:
    """Install `hook` as MuJoCo's (global) passive callback; restore the previous one after."""
    previous = mujoco.get_mjcb_passive()
    mujoco.set_mjcb_passive(hook)
    try:
        yield
    finally:
        mujoco.set_mjcb_passive(previous)


def _prepare_rk4(m: mujoco.MjModel, idx: ModelIndex, dt: float) -> None:
    """RK4 at step dt; thrust filter as plain 'filter' (see module docstring)."""
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = dt
    m.actuator_dyntype[idx.thrust_act] = mujoco.mjtDyn.mjDYN_FILTER


_ATT_FROM_HINGES = [2, 1, 0]  # hinge order (ψ, θ, φ) → (φ, θ, ψ)


def _hinge_cols(idx: ModelIndex) -> np.ndarray:
    return idx.rotor_qpos[:, None] + np.arange(3)[None, :]


def set_mujoco_state(m: mujoco.MjModel, d: mujoco.MjData, idx: ModelIndex, x: np.ndarray, commands: np.ndarray) -> None:
    """Write a reference state (NED/FRD, `reference.StateLayout`) and commands (N, 4)
    (φ, θ, ψ, T) into MuJoCo's qpos, qvel, act, ctrl."""
    lay = ref.StateLayout(idx.n)
    s = lay.unpack(x)
    pq, pv = idx.payload_qpos, idx.payload_qvel
    d.qpos[pq : pq + 3] = frames.ned_to_mj(s["pos"])
    d.qpos[pq + 3 : pq + 7] = frames.euler_ned_to_mj_quat(s["euler"])
    d.qvel[pv : pv + 3] = frames.ned_to_mj(s["vel"])
    d.qvel[pv + 3 : pv + 6] = frames.frd_to_flu(s["omega"])
    hq = idx.heli_qpos[:, None] + np.arange(3)
    hv = idx.heli_qvel[:, None] + np.arange(3)
    d.qpos[hq] = frames.ned_to_mj(s["heli_pos"])
    d.qvel[hv] = frames.ned_to_mj(s["heli_vel"])
    rq = idx.rotor_qpos[:, None] + np.arange(3)
    rv = idx.rotor_qvel[:, None] + np.arange(3)
    d.qpos[rq] = s["heli_att"][:, _ATT_FROM_HINGES]
    d.qvel[rv] = s["heli_att_rate"][:, _ATT_FROM_HINGES]
    d.act[idx.thrust_actadr] = s["thrust"]
    cmd = np.asarray(commands, dtype=float).reshape(idx.n, 4)
    d.ctrl[idx.servo_act] = cmd[:, [2, 1, 0]]
    d.ctrl[idx.thrust_act] = cmd[:, 3]


def mujoco_state(d: mujoco.MjData, idx: ModelIndex) -> np.ndarray:
    """MuJoCo's state as a reference state vector (Euler angles from the quaternion)."""
    lay = ref.StateLayout(idx.n)
    pq, pv = idx.payload_qpos, idx.payload_qvel
    hq = idx.heli_qpos[:, None] + np.arange(3)
    hv = idx.heli_qvel[:, None] + np.arange(3)
    rq = idx.rotor_qpos[:, None] + np.arange(3)
    rv = idx.rotor_qvel[:, None] + np.arange(3)
    return lay.pack(
        frames.mj_to_ned(d.qpos[pq : pq + 3]),
        frames.mj_to_ned(d.qvel[pv : pv + 3]),
        frames.dcm_to_euler(frames.mj_quat_to_dcm_ned(d.qpos[pq + 3 : pq + 7])),
        frames.flu_to_frd(d.qvel[pv + 3 : pv + 6]),
        frames.mj_to_ned(d.qpos[hq]),
        frames.mj_to_ned(d.qvel[hv]),
        d.qpos[rq][:, _ATT_FROM_HINGES],
        d.qvel[rv][:, _ATT_FROM_HINGES],
        d.act[idx.thrust_actadr],
    )


def _euler_rates_from_dcm(R: np.ndarray, Rd: np.ndarray) -> np.ndarray:
    """(φ̇, θ̇, ψ̇) by differentiating φ = atan2(R32, R33), θ = −asin(R31), ψ = atan2(R21, R11).

    An independent route to the Euler rates (from MuJoCo's own Ṙ = R [ω]×), not the
    kinematic matrix the reference uses.
    """
    phi_dot = (R[2, 2] * Rd[2, 1] - R[2, 1] * Rd[2, 2]) / (R[2, 1] ** 2 + R[2, 2] ** 2)
    theta_dot = -Rd[2, 0] / math.sqrt(max(1.0 - R[2, 0] ** 2, 1e-300))
    psi_dot = (R[0, 0] * Rd[1, 0] - R[1, 0] * Rd[0, 0]) / (R[0, 0] ** 2 + R[1, 0] ** 2)
    return np.array([phi_dot, theta_dot, psi_dot])


def mujoco_derivative(d: mujoco.MjData, idx: ModelIndex) -> np.ndarray:
    """MuJoCo's time derivative of the reference state, after mj_forward.

    Free joint: qvel = [v world, ω body FLU], qacc = their time derivatives (the
    payload CoM is the body origin). The Euler rates come from Ṙ_mj = R_mj [ω]× mapped
    to NED (Ṙ_ned = D Ṙ_mj D). Hinge angles are the filter states directly, so the
    hinge qvel/qacc are the filter rates/accelerations; act_dot is Ṫ_c.
    """
    n = idx.n
    pq, pv = idx.payload_qpos, idx.payload_qvel
    R_mj = frames.quat_to_dcm(d.qpos[pq + 3 : pq + 7])
    wx, wy, wz = d.qvel[pv + 3 : pv + 6]
    W = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
    Rd_ned = frames.rot_mj_to_ned(R_mj @ W)
    R_ned = frames.rot_mj_to_ned(R_mj)
    hv = idx.heli_qvel[:, None] + np.arange(3)
    rv = idx.rotor_qvel[:, None] + np.arange(3)
    xd = np.empty(ref.StateLayout(n).size)
    xd[0:3] = frames.mj_to_ned(d.qvel[pv : pv + 3])
    xd[3:6] = frames.mj_to_ned(d.qacc[pv : pv + 3])
    xd[6:9] = _euler_rates_from_dcm(R_ned, Rd_ned)
    xd[9:12] = frames.flu_to_frd(d.qacc[pv + 3 : pv + 6])
    xd[12 : 12 + 3 * n] = frames.mj_to_ned(d.qvel[hv]).reshape(-1)
    xd[12 + 3 * n : 12 + 6 * n] = frames.mj_to_ned(d.qacc[hv]).reshape(-1)
    xd[12 + 6 * n : 12 + 9 * n] = d.qvel[rv][:, _ATT_FROM_HINGES].reshape(-1)
    xd[12 + 9 * n : 12 + 12 * n] = d.qacc[rv][:, _ATT_FROM_HINGES].reshape(-1)
    xd[12 + 12 * n :] = d.act_dot[idx.thrust_actadr]
    return xd
