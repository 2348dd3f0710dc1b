"""The run loop: observe → control → actuate → step (SPEC §3, §5).

One control step, as data::

    MjData ─observe→ PayloadState, helicopter states, tensions (NED)
      trajectory ─→ DesiredState ─PayloadController→ wrench (body)
      ─CableForceAllocator→ cable forces (body) ─formation→ helicopter references
      ─HelicopterController→ (φ, θ, ψ, T) commands (+ held noise) ─→ d.ctrl
      ─k × [mj_step1, ForceHook, mj_step2]→ next state ─→ Recorder

The physics step and the control step are separate numbers; their ratio is
checked once in `config` (an integer).

This module is the readable definition of the loop. `run` executes it as one compiled
kernel (`fastloop`) when it can (`compiled_loop_available`): the same steps through the
same compiled kernels, equal to round-off, with Python taking single steps back.
"""

from __future__ import annotations

import enum
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import mujoco
import numpy as np

from multilift_mj import frames
from multilift_mj.config import Scenario
from multilift_mj.constants import GRAVITY, HELI_MASS_KG
from multilift_mj.control.allocation import AllocatorSettings, CableForceAllocator
from multilift_mj.control.filters import FilteredDerivative
from multilift_mj.control.formation import cable_geometry, helicopter_reference
from multilift_mj.control.helicopter import HelicopterController, drag_ned, invert_thrust
from multilift_mj.control.payload import PayloadController, PayloadState
from multilift_mj.control.trajectory import DesiredState, make_trajectory
from multilift_mj.geometry import attachment_points
from multilift_mj.jit import njit
from multilift_mj.model import InitialState, ModelIndex, build_spec
from multilift_mj.physics.hooks import ForceHook

E_DOWN = np.array([0.0, 0.0, 1.0])
#: Below this desired horizontal speed the helicopters hold their last heading (SPEC §3.4).
HEADING_HOLD_SPEED_MPS = 0.5
#: Limits on the formation-rate feed-forward per helicopter (project choice: about a
#: K-MAX's comfortable manoeuvre envelope with a load).
FORMATION_RATE_LIMIT_MPS = 5.0
FORMATION_ACC_LIMIT_MPS2 = 2.0


@njit
def _errors(p_d, p, e_d, e):
    """Position error norm (m) and Euler-angle error norm (rad, wrapped), SPEC §5."""
    sp = 0.0
    sa = 0.0
    for j in range(3):
        sp += (p_d[j] - p[j]) ** 2
        x = e_d[j] - e[j]
        x -= 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))
        sa += x * x
    return math.sqrt(sp), math.sqrt(sa)


@njit
def _clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    """Rows of (N, 3) scaled down to at most `limit` in norm."""
    out = v.copy()
    for i in range(v.shape[0]):
        nrm = math.sqrt(v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
        if nrm > limit:
            out[i] *= limit / nrm
    return out


class NormalBlocks:
    """Standard normals from `rng`, drawn in blocks of `block_steps` steps of `per_step`
    numbers: the same sequence as one draw per step, in an array the compiled loop
    reads too (`buf`, next index `pos[0]`)."""

    def __init__(self, rng: np.random.Generator, per_step: int, block_steps: int = 1024) -> None:
        self.rng = rng
        self.per_step = int(per_step)
        self.buf = np.empty(self.per_step * block_steps)
        self.pos = np.array([self.buf.size], dtype=np.int64)  # empty: the first use draws

    def ensure(self) -> None:
        """Draw the next block when fewer than one step's numbers are left."""
        if self.pos[0] + self.per_step > self.buf.size:
            self.rng.standard_normal(out=self.buf)
            self.pos[0] = 0

    def take(self) -> np.ndarray:
        self.ensure()
        k = int(self.pos[0])
        self.pos[0] = k + self.per_step
        return self.buf[k : k + self.per_step]


class ExitStatus(enum.Enum):
    """Why a run ended. Anything but COMPLETED means stability code 1."""

    COMPLETED = "completed"
    NONFINITE = "non-finite state"
    MUJOCO_WARNING = "MuJoCo warning"
    POSITION_ERROR = "position error above threshold"
    ATTITUDE_ERROR = "attitude error above threshold"
    #: Ctrl-C during `multilift run`: the run so far is kept (not a stability verdict).
    INTERRUPTED = "interrupted"


def make_aero(sc: Scenario):
    if not sc.aero.enabled:
        return None
    from multilift_mj.physics.aero import ContainerAero

    return ContainerAero.from_csv(sc.aero.table) if sc.aero.table else ContainerAero.default()


def make_wind(sc: Scenario, seed: int):
    from multilift_mj.physics.wind import WindModel

    w = sc.wind
    return WindModel(speed_mps=w.speed_mps, from_deg=w.from_deg, W20_mps=w.W20_mps, turbulence=w.turbulence, seed=seed, apply_to_helicopters=sc.helicopters.wind_on_drag)


def allocator_settings(sc: Scenario) -> AllocatorSettings:
    k = sc.control
    return AllocatorSettings(
        tension_min_N=k.tension_min_N,
        tension_max_N=k.tension_max_N,
        angle_weight=k.angle_weight,
        min_separation_m=k.min_separation_m,
        cable_length_m=sc.cable.length_m,
        cable_stiffness_N_per_m=sc.cable.stiffness_n_per_m(),
    )


@dataclass
class Observation:
    """Observed state at a control step, NED/FRD SI."""

    t: float
    payload: PayloadState
    heli_pos: np.ndarray  # (N, 3)
    heli_vel: np.ndarray  # (N, 3)
    tension: np.ndarray  # (N,) N
    cable_force_ned: np.ndarray  # (N, 3) force of each cable on the payload


class Simulation:
    """A scenario, compiled and ready to run. Create, then call :meth:`run`."""

    def __init__(self, sc: Scenario, seed: int | None = None) -> None:
        self.sc = sc
        self.seed = sc.sim.seed if seed is None else int(seed)
        ss = np.random.SeedSequence(self.seed)
        wind_ss, noise_ss = ss.spawn(2)
        self.n = sc.helicopters.count
        self.g = attachment_points(self.n)
        self.k = sc.cable.stiffness_n_per_m()
        self.c = sc.cable.damping(sc.payload.mass_kg)
        self.mass = sc.payload.mass_kg
        self.J = sc.payload.inertia()
        self.alpha = math.radians(sc.cable.angle_deg)
        self.dt_c = sc.sim.control_dt_s
        self.n_sub = sc.n_substeps
        self.trajectory = make_trajectory(sc.trajectory)
        self.aero = make_aero(sc)
        self.wind = make_wind(sc, int(wind_ss.generate_state(1)[0]))
        self.noise_rng = np.random.default_rng(noise_ss)
        self.cmd_noise = NormalBlocks(self.noise_rng, 4 * self.n)
        self.payload_ctrl = PayloadController(self.mass, self.J, sc.control, self.dt_c)
        self.allocator = CableForceAllocator(self.g, allocator_settings(sc))
        self.heli_ctrl = HelicopterController(self.n, sc.control, dt=self.dt_c)
        self.init = self._equilibrium()
        self.spec = build_spec(sc, self.init)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self.idx = ModelIndex.resolve(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        self.hook = ForceHook(self.model, self.idx, sc.cable.length_m, self.k, self.c, self.aero, heli_drag=True)
        self.heading = np.full(self.n, self.init.heli_euler[0, 2])
        self._heli_q = self.idx.heli_qpos[:, None] + np.arange(3)
        self._heli_v = self.idx.heli_qvel[:, None] + np.arange(3)
        self._qpos, self._qvel = self.data.qpos, self.data.qvel  # views, valid for the data's life
        tau = sc.control.formation_rate_tau_s
        self._rcg_diff = FilteredDerivative((self.n, 3), self.dt_c, tau) if tau > 0 else None
        # Commanded cable forces (NED) of the previous step, for the "commanded" feed-forward.
        self._cmd_force_ned = np.zeros((self.n, 3))
        self._has_cmd_force = np.zeros(1, dtype=np.bool_)
        self.noise_on = sc.noise.enabled
        self._noise_std = np.array([math.radians(sc.noise.angle_std_deg)] * 3 + [sc.noise.thrust_std_N])

    # --- initial state -------------------------------------------------------
    def _equilibrium(self) -> InitialState:
        """Hover equilibrium at the trajectory start: payload at rest in the mean wind,
        cables stretched to carry weight and mean-wind drag, helicopters at their
        references, thrust and attitude balancing weight, cable and drag."""
        des = self.trajectory.sample(0.0)
        R = frames.euler_to_dcm(des.euler)
        wind = self.wind.mean_ned
        f_aero_b, m_aero_b = np.zeros(3), np.zeros(3)
        if self.aero is not None:
            f_aero_b, m_aero_b = self.aero.force_moment_body(R.T @ (-wind))
        # Cables must carry the weight and cancel the mean aero load.
        f_ned = -self.mass * GRAVITY * E_DOWN - R @ f_aero_b
        wrench = np.concatenate([R.T @ f_ned, -m_aero_b])
        self.payload_ctrl.preload(R @ f_aero_b, m_aero_b)
        res = None
        for _ in range(5):  # let the separation linearisation settle
            res = self.allocator.allocate(wrench, self.alpha)
        forces_b = res.forces_body
        z = np.zeros(3)
        ref = helicopter_reference(forces_b, self.g, self.sc.cable.length_m, self.k, des.pos, z, R, z, z, z)
        f_cable_ned = forces_b @ R.T
        heli_drag = drag_ned(np.broadcast_to(-wind, (self.n, 3)))
        f_thrust = f_cable_ned - HELI_MASS_KG * GRAVITY * E_DOWN - heli_drag
        psi = np.full(self.n, des.euler[2])
        phi, theta, thrust = invert_thrust(f_thrust, psi)
        return InitialState(des.pos, des.euler, ref.pos, np.column_stack([phi, theta, psi]), thrust)

    # --- observation ---------------------------------------------------------
    def observe_state(self) -> tuple:
        """Kinematic state (NED/FRD) from qpos/qvel: pos, vel, R, euler, omega, heli_pos, heli_vel."""
        idx = self.idx
        return frames.observe_mj(self._qpos, self._qvel, idx.payload_qpos, idx.payload_qvel, self._heli_q, self._heli_v)

    def observe(self, state: tuple | None = None) -> Observation:
        """Observation after the force hook ran (it supplies the measured tensions)."""
        pos, vel, R, euler, omega, heli_pos, heli_vel = self.observe_state() if state is None else state
        tension = self.hook.tension.copy()
        return Observation(
            t=self.data.time,
            payload=PayloadState(pos=pos, vel=vel, R=R, euler=euler, omega=omega),
            heli_pos=heli_pos,
            heli_vel=heli_vel,
            tension=tension,
            cable_force_ned=tension[:, None] * self.hook.direction_ned,
        )

    def _formation_rates(self, r_cg: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Filtered body-frame rates of r^CG (N,3) from successive commands (see control.formation)."""
        if self._rcg_diff is None:
            return None, None
        rate, acc = self._rcg_diff(r_cg)
        # A jump of the allocation (a constraint becoming active) must not become a
        # violent feed-forward: clip to what a helicopter can fly.
        return _clip_norm(rate, FORMATION_RATE_LIMIT_MPS), _clip_norm(acc, FORMATION_ACC_LIMIT_MPS2)

    # --- one control step ----------------------------------------------------
    # The compiled loop (fastloop.py) performs exactly these steps; keep them in step.
    def control(self, obs: Observation, des: DesiredState | None = None) -> dict[str, Any]:
        """One control step from an observation; writes d.ctrl. `des` = trajectory at obs.t."""
        if des is None:
            des = self.trajectory.sample(obs.t)
        cmd = self.control_top(obs, des)
        res = self.allocator.allocate(cmd.wrench_body, self.alpha)
        return self.control_bottom(obs, des, cmd, res)

    def desired_frame(self, des: DesiredState) -> np.ndarray | None:
        """R_d (3,3) when the formation is built around the desired pose, else None."""
        return frames.euler_to_dcm_one(des.euler) if self.sc.control.formation_reference == "desired" else None

    def control_top(self, obs: Observation, des: DesiredState):
        """Top layer: the payload wrench command (body frame)."""
        return self.payload_ctrl.update(des, obs.payload, self.desired_frame(des))

    def control_bottom(self, obs: Observation, des: DesiredState, cmd, res) -> dict[str, Any]:
        """After the allocation: formation, helicopter inversion, lead, noise → d.ctrl."""
        self.payload_ctrl.hold_integrators = not res.feasible
        st = obs.payload
        R_d = self.desired_frame(des)
        r_cg = cable_geometry(res.forces_body, self.g, self.sc.cable.length_m, self.k)[0]
        rate, acc = self._formation_rates(r_cg)
        if R_d is not None:
            w_d = frames.euler_rates_to_body_rates(des.euler, des.euler_rate)
            wd_d = frames.euler_rates_to_body_rates(des.euler, des.euler_acc)
            ref = helicopter_reference(res.forces_body, self.g, self.sc.cable.length_m, self.k, des.pos, des.vel, R_d, w_d, des.acc, wd_d, rate, acc, r_cg)
        else:
            ref = helicopter_reference(res.forces_body, self.g, self.sc.cable.length_m, self.k, st.pos, st.vel, st.R, st.omega, cmd.acc_ned, cmd.omega_dot_body, rate, acc, r_cg)
        # Heading into the direction of travel (payload desired velocity), held when slow.
        vh = des.vel[:2]
        if math.hypot(vh[0], vh[1]) > HEADING_HOLD_SPEED_MPS:
            self.heading[:] = math.atan2(vh[1], vh[0])
        v_air = obs.heli_vel - self.hook_wind_heli_ned
        if self.sc.control.cable_force_feedforward == "measured" or not self._has_cmd_force[0]:
            f_ff = obs.cable_force_ned
        else:
            f_ff = self._cmd_force_ned.copy()
        R_ref = st.R if R_d is None else R_d
        self._cmd_force_ned[:] = res.forces_body @ R_ref.T
        self._has_cmd_force[0] = True
        hc = self.heli_ctrl.update(ref.pos, ref.vel, ref.acc, obs.heli_pos, obs.heli_vel, f_ff, v_air, self.heading)
        cmds = np.empty((self.n, 4))
        cmds[:, 0], cmds[:, 1], cmds[:, 2], cmds[:, 3] = hc.psi, hc.theta, hc.phi, hc.thrust
        if self.heli_ctrl.lead is not None:
            cmds = self.heli_ctrl.lead(cmds)
        if self.noise_on:
            cmds = cmds + self.cmd_noise.take().reshape(self.n, 4) * self._noise_std
        ctrl = self.data.ctrl
        ctrl[self.idx.servo_act] = cmds[:, :3]
        ctrl[self.idx.thrust_act] = cmds[:, 3]
        return {"des": des, "cmd": cmd, "alloc": res, "ref": ref}

    # --- the loop -------------------------------------------------------------
    def begin_control_step(self) -> tuple[Observation, np.ndarray]:
        """First half of a control step: kinematics (mj_step1), then
        `prepare_control_step`. Returns (obs, wind NED)."""
        mujoco.mj_step1(self.model, self.data)
        return self.prepare_control_step()

    def prepare_control_step(self) -> tuple[Observation, np.ndarray]:
        """After mj_step1: the wind for this control step, the force hook, the
        observation (the dm_control environment steps through here too)."""
        state = self.observe_state()
        wind = self.wind.sample(self.dt_c, state[0], state[1])
        self.hook_wind_heli_ned = self.wind.helicopter_wind_ned(self.n)
        self.hook.set_wind(wind, self.hook_wind_heli_ned)
        self.hook(self.model, self.data)
        return self.observe(state), wind

    def finish_control_step(self, track: Callable[[float, np.ndarray], None] | None = None) -> None:
        """Second half: mj_step2 with the controls just written, then the remaining
        physics sub-steps of the control step (each mj_step1 → hook → mj_step2).
        `track(t, tension)` sees every sub-step's tensions."""
        m, d, hook = self.model, self.data, self.hook
        mujoco.mj_step2(m, d)
        for _ in range(self.n_sub - 1):
            mujoco.mj_step1(m, d)
            hook(m, d)
            if track is not None:
                track(d.time, hook.tension)
            mujoco.mj_step2(m, d)

    def run(self, progress: Callable[[float], None] | None = None, keep_on_interrupt: bool = False) -> "RunResult":
        """Simulate the scenario's duration. With keep_on_interrupt, Ctrl-C ends the run
        early and returns what ran (exit status INTERRUPTED) instead of raising.
        `progress(t)` is called after every control step the Python loop runs, and every
        `fastloop.CHUNK_STEPS` steps (5 s simulated) in the compiled loop."""
        from multilift_mj.recorder import Recorder

        sc = self.sc
        n_steps = int(round(sc.sim.duration_s / self.dt_c))
        rec = Recorder(self, n_steps)
        wall0 = time.perf_counter()
        self.wind.reset(self.init.payload_pos, np.zeros(3))
        self._stop_requested = False
        previous = None
        if keep_on_interrupt and threading.current_thread() is threading.main_thread():
            # Ctrl-C only raises a flag that the loop reads between control steps: an
            # exception raised inside a compiled kernel would surface as a SystemError.
            def request_stop(signum, frame):
                self._stop_requested = True

            previous = signal.signal(signal.SIGINT, request_stop)
        try:
            status, fallback_steps = self._loop(rec, n_steps, progress)
        except KeyboardInterrupt:
            if not keep_on_interrupt:
                raise
            status, fallback_steps = ExitStatus.INTERRUPTED, self._fallback_steps
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        wall = time.perf_counter() - wall0
        return rec.finish(status, wall, fallback_steps)

    def _loop(self, rec, n_steps: int, progress) -> tuple[ExitStatus, int]:
        self._fallback_steps = 0
        for step in range(n_steps + 1):
            status = self.python_step(rec, step, n_steps, progress)
            if status is not None:
                return status, self._fallback_steps
            if step == 0 and n_steps > 1 and self.compiled_loop_available():
                # Step 0 ran here (it starts every filter and the allocator); the rest
                # runs compiled, handing single steps back when it needs Python.
                from multilift_mj.fastloop import FastLoop

                return FastLoop(self, rec, n_steps).run(progress), self._fallback_steps
        return ExitStatus.COMPLETED, self._fallback_steps  # pragma: no cover - the last step returns

    def python_step(self, rec, step: int, n_steps: int, progress) -> ExitStatus | None:
        """One control step of the loop; returns the run's final status after the last
        step or a failed check (the final sample is recorded), else None."""
        obs, wind = self.begin_control_step()
        des = self.trajectory.sample(obs.t)
        status = self._check(obs, step, des)
        if self._stop_requested and status is ExitStatus.COMPLETED:
            status = ExitStatus.INTERRUPTED
        if status is not ExitStatus.COMPLETED or step == n_steps:
            rec.record(step, obs, None, wind)
            return status
        self.finish_step_from(rec, step, obs, des, wind, None, progress)
        return None

    def finish_step_from(self, rec, step: int, obs: Observation, des: DesiredState, wind: np.ndarray, cmd, progress) -> None:
        """The rest of a control step after the check (and the top layer, if `cmd` is given)."""
        if cmd is None:
            out = self.control(obs, des)
        else:
            res = self.allocator.allocate(cmd.wrench_body, self.alpha)
            out = self.control_bottom(obs, des, cmd, res)
        self._fallback_steps += not out["alloc"].feasible
        rec.record(step, obs, out, wind)
        self.finish_control_step(rec.track_physics)
        if progress is not None:
            progress(self.data.time)

    def compiled_loop_available(self) -> bool:
        """Whether `fastloop` can run this simulation: numba and MuJoCo's C API present,
        the config asks for it, and the parts are this package's own classes with none
        of the methods it replaces patched or overridden (a probe or a timer on a layer
        needs the Python loop to see every call)."""
        from multilift_mj.physics import native

        if not (native.AVAILABLE and native.mj_step1 is not None and self.hook.native and self.sc.sim.compiled_loop):
            return False
        from multilift_mj.control.trajectory import HoverTrajectory, TransportTrajectory
        from multilift_mj.physics.wind import WindModel

        parts = ((self, (Simulation,)), (self.payload_ctrl, (PayloadController,)), (self.allocator, (CableForceAllocator,)),
                 (self.heli_ctrl, (HelicopterController,)), (self.trajectory, (HoverTrajectory, TransportTrajectory)),
                 (self.wind, (WindModel,)), (self.hook, (ForceHook,)))  # fmt: skip
        for obj, classes in parts:
            cls = type(obj)
            if cls not in classes:
                return False
            for name in _COMPILED_METHODS.get(cls, ()):
                if name in vars(obj) or getattr(cls, name) is not _ORIGINALS[(cls, name)]:
                    return False
        if getattr(self, "time_view", None) is None:
            self.time_view = native.mjdata_time_view(self.data)
        return self.time_view is not None

    def _check(self, obs: Observation, step: int, des: DesiredState) -> ExitStatus:
        """Stability code 1 conditions (SPEC §5), every control step."""
        if not (math.isfinite(self._qpos.sum()) and math.isfinite(self._qvel.sum())):
            return ExitStatus.NONFINITE
        if self.data.warning.number.any():
            return ExitStatus.MUJOCO_WARNING
        pos_err, att_err = _errors(des.pos, obs.payload.pos, des.euler, obs.payload.euler)
        if pos_err > self.sc.stability.max_pos_err_m:
            return ExitStatus.POSITION_ERROR
        if math.degrees(att_err) > self.sc.stability.max_att_err_deg:
            return ExitStatus.ATTITUDE_ERROR
        return ExitStatus.COMPLETED


#: What the compiled loop (fastloop) performs in place of these methods; a patched or
#: overridden one sends a run to the Python loop (`compiled_loop_available`).
_COMPILED_METHODS: dict[type, tuple[str, ...]] = {}
_ORIGINALS: dict[tuple[type, str], Any] = {}


def _register_compiled_methods() -> None:
    from multilift_mj.control.trajectory import HoverTrajectory, TransportTrajectory
    from multilift_mj.physics.wind import WindModel

    table = {
        Simulation: ("control", "control_top", "control_bottom", "desired_frame", "_formation_rates", "observe", "observe_state",
                     "begin_control_step", "prepare_control_step", "finish_control_step", "finish_step_from", "python_step", "_check"),
        PayloadController: ("update",),
        CableForceAllocator: ("allocate", "_relinearise", "_finish", "_linearisation_current"),
        HelicopterController: ("update", "thrust_demand"),
        HoverTrajectory: ("sample",),
        TransportTrajectory: ("sample",),
        WindModel: ("sample", "helicopter_wind_ned"),
        ForceHook: ("__call__", "set_wind", "_call_native"),
    }  # fmt: skip
    for cls, names in table.items():
        _COMPILED_METHODS[cls] = names
        for name in names:
            _ORIGINALS[(cls, name)] = getattr(cls, name)


@dataclass
class RunResult:
    summary: dict[str, Any]
    timeseries: dict[str, np.ndarray]
    status: ExitStatus
    #: The run's MjSpec; `model_xml` is written from it on first use (sweeps never ask).
    spec: Any = field(repr=False, default=None)
    _xml: str | None = field(init=False, repr=False, default=None)

    @property
    def model_xml(self) -> str:
        """The compiled model as MJCF (full precision), "" without a spec."""
        if self._xml is None:
            from multilift_mj.model import model_xml

            self._xml = model_xml(self.spec) if self.spec is not None else ""
        return self._xml


def run_scenario(sc: Scenario, seed: int | None = None, progress: Callable[[float], None] | None = None, keep_on_interrupt: bool = False) -> RunResult:
    """Build and run one scenario headless; no files written (see `io.write_run`)."""
    return Simulation(sc, seed).run(progress, keep_on_interrupt)


_register_compiled_methods()
