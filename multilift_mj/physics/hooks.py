"""Per-physics-step force hook: gated cable damping, container aerodynamics, helicopter drag.

MuJoCo evaluates the cable springs itself (tendon dead band [0, L0], stiffness k).
What it cannot express is added here every physics step (SPEC §2.2, §2.5):

* gated damping T_d = c·l̇ only while the cable is stretched (Δl > 0) and extending
  (l̇ > 0) — it pulls the two ends together along the cable;
* quasi-steady container aerodynamics from the air-relative velocity in body axes;
* helicopter drag −½ρ f_e |v_a| v_a.

The hook writes ``d.xfrc_applied`` (world-frame force/torque at each body's CoM)
from the kinematics of the *current* state. It is called between ``mj_step1`` and
``mj_step2`` (Euler), or from ``mjcb_passive`` (RK4 in validation), where MuJoCo
reads xfrc_applied in the same evaluation.
"""

from __future__ import annotations

import mujoco
import numpy as np

from multilift_mj import frames
from multilift_mj.constants import AIR_DENSITY, HELI_FLAT_PLATE_AREA_M2
from multilift_mj.geometry import cross_rows
from multilift_mj.model import ModelIndex
from multilift_mj.physics import native


class ForceHook:
    """Holds resolved ids and the wind for the current control step.

    wind_payload_ned (3,) and wind_heli_ned (N,3) are set by the loop each control step.
    After each call, ``tension`` (N,) holds total cable tension (spring + gated damping),
    ``direction_ned`` (N,3) the unit vectors payload → helicopter.
    """

    def __init__(self, m: mujoco.MjModel, idx: ModelIndex, length_m: float, stiffness: float, damping: float, aero=None, heli_drag: bool = True) -> None:
        self.idx = idx
        self.n = idx.n
        self.L0 = float(length_m)
        self.k = float(stiffness)
        self.c = float(damping)
        self.aero = aero
        self.heli_drag = heli_drag
        self.wind_payload_mj = np.zeros(3)
        self.wind_heli_mj = np.zeros((self.n, 3))
        self.tension = np.zeros(self.n)
        self.damping_tension = np.zeros(self.n)
        self.direction_mj = np.zeros((self.n, 3))
        #: (N,) bool: cable i transmits force; `run.faults` clears an entry when the cable
        #: breaks or its helicopter releases it (with the tendon's stiffness), read in place.
        self.active = np.ones(self.n, dtype=np.bool_)
        self._drag_k = 0.5 * AIR_DENSITY * HELI_FLAT_PLATE_AREA_M2
        self._pb = idx.payload_body
        self._pq = idx.payload_qvel
        self._hq = idx.heli_qvel[:, None] + np.arange(3)[None, :]
        self._aero_fm = np.zeros(6)
        self._aero_on = aero is not None
        self.native = native.AVAILABLE
        if self.native:
            self._table = aero.kernel_table() if aero is not None else native.no_aero_table()
            self._ids = tuple(np.ascontiguousarray(a, dtype=np.int64) for a in (idx.cable, idx.attach_site, idx.hook_site, idx.heli_body, idx.heli_qvel))
            #: Output buffers of the compiled kernel, overwritten every physics step.
            self.tension_buf = np.zeros(self.n)
            self.direction_buf = np.zeros((self.n, 3))
            self._damping = np.zeros(self.n)

    def set_wind(self, payload_ned: np.ndarray, heli_ned: np.ndarray) -> None:
        """Wind for the next physics steps (in place: the compiled loop shares the arrays)."""
        self.wind_payload_mj[:] = frames.ned_to_mj(payload_ned)
        self.wind_heli_mj[:] = frames.ned_to_mj(np.broadcast_to(np.asarray(heli_ned, dtype=float), (self.n, 3)))

    @property
    def direction_ned(self) -> np.ndarray:
        return frames.mj_to_ned(self.direction_mj)

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if self.native:
            self._call_native(d)
        else:
            self.apply_python(d)

    def kernel_state(self, d: mujoco.MjData) -> native.HookState:
        """`native.hook_kernel`'s state for this MjData (views fetched once per MjData,
        since each attribute access of the bindings costs about a microsecond; the
        views stay valid; the compiled run loop calls the kernel with it too)."""
        if getattr(self, "_state_of", None) is not d:
            cable, attach, hooks, heli_bodies, heli_qvel = self._ids
            self._state_of = d
            self._state = native.HookState(
                d.ten_length, d.ten_velocity, cable, d.site_xpos, attach, hooks, d.xipos, d.xmat, d.qvel, d.xfrc_applied,
                heli_bodies, heli_qvel, int(self._pb), int(self._pq), self.L0, self.k, self.c, self.wind_payload_mj,
                self.wind_heli_mj, self._aero_on, bool(self.heli_drag), self._drag_k, self._table,
                self.tension_buf, self._damping, self.direction_buf, self._aero_fm, self.active,
            )  # fmt: skip
        return self._state

    def _call_native(self, d: mujoco.MjData) -> None:
        # Results go to preallocated buffers: `tension`, `direction_mj` are overwritten
        # every physics step (copy them to keep them).
        native.hook_kernel(self.kernel_state(d))
        self.tension, self.direction_mj = self.tension_buf, self.direction_buf
        self.damping_tension = self._damping

    @property
    def aero_force_body(self) -> np.ndarray:
        return self._aero_fm[:3].copy()

    @property
    def aero_moment_body(self) -> np.ndarray:
        return self._aero_fm[3:].copy()

    def apply_python(self, d: mujoco.MjData) -> None:
        """The readable reference path (also the fallback without numba)."""
        idx = self.idx
        length = d.ten_length[idx.cable]
        rate = d.ten_velocity[idx.cable]
        stretch = length - self.L0
        taut = (stretch > 0.0) & self.active
        td = np.where(taut & (rate > 0.0), self.c * rate, 0.0)
        self.damping_tension = td
        self.tension = np.where(taut, self.k * stretch, 0.0) + td
        a = d.site_xpos[idx.attach_site]
        h = d.site_xpos[idx.hook_site]
        u = (h - a) / np.maximum(length, 1e-9)[:, None]
        self.direction_mj = u
        f_on_payload = td[:, None] * u  # pulls the payload toward each helicopter
        xf = d.xfrc_applied
        xf[idx.heli_body, :3] = -f_on_payload
        com = d.xipos[self._pb]
        force = f_on_payload.sum(axis=0)
        torque = cross_rows(a - com, f_on_payload).sum(axis=0)
        if self.aero is not None:
            xmat = d.xmat[self._pb].reshape(3, 3)
            v_rel_mj = d.qvel[self._pq : self._pq + 3] - self.wind_payload_mj
            v_body = frames.flu_to_frd(xmat.T @ v_rel_mj)
            F_b, M_b = self.aero.force_moment_body(v_body)
            self._aero_fm[:3], self._aero_fm[3:] = F_b, M_b
            force = force + xmat @ frames.frd_to_flu(F_b)
            torque = torque + xmat @ frames.frd_to_flu(M_b)
        xf[self._pb, :3] = force
        xf[self._pb, 3:] = torque
        if self.heli_drag:
            va = d.qvel[self._hq] - self.wind_heli_mj
            xf[idx.heli_body, :3] -= self._drag_k * np.linalg.norm(va, axis=1)[:, None] * va
