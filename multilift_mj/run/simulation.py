"""The run loop: observe → control → actuate → step (SPEC §3, §5).

One control step, as data::

    MjData ─observe→ PayloadState, helicopter states, tensions (NED)
      trajectory ─→ DesiredState ─PayloadController→ wrench (body)
      ─CableForceAllocator→ cable forces (body) ─formation→ helicopter references
      ─HelicopterController→ (φ, θ, ψ, T) commands (+ held noise) ─→ d.ctrl
      ─k × [mj_step1, ForceHook, mj_step2]→ next state ─→ Recorder

The physics step and the control step are separate numbers; their ratio is
checked once in `config` (an integer).

This module is the readable loop: each layer is called through its component's
interface and the glue between them through the kernels of `run.step`. `run`
executes the same steps as one compiled kernel (`run.compiled`) when it can
(`loop="auto"`): the same kernels on the same state arrays, equal to round-off,
with Python taking single steps back.

Seams: `Simulation(sc, loop="python")` keeps every step in Python; a `StepProbe`
sees (and may change) the top layer's command and times each allocation — e.g. the
moment-response study and the benchmark's per-call timings. A probe implies the
Python loop.
"""

from __future__ import annotations

import dataclasses
import signal
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable

import mujoco
import numpy as np

from multilift_mj import frames
from multilift_mj.config import Scenario
from multilift_mj.control.allocation import CableForceAllocator
from multilift_mj.control.cone import ConeAllocator
from multilift_mj.control.faulted import EscapeState, LineSupport, TrimState, escape_references
from multilift_mj.control.filters import FilteredDerivative
from multilift_mj.control.formation import HelicopterReference, cable_geometry
from multilift_mj.control.helicopter import HelicopterController
from multilift_mj.control.incremental import IncrementalInversion
from multilift_mj.control.li2014_design import design_gains
from multilift_mj.control.li2014_formation import MeasuredFormation
from multilift_mj.control.payload import PayloadCommand, PayloadController, PayloadState
from multilift_mj.control.speed_hold import WarpState
from multilift_mj.control.trajectory import DesiredState, make_trajectory
from multilift_mj.estimation.belief import controller_belief
from multilift_mj.estimation.estimator import make_estimator
from multilift_mj.estimation.mass import make_mass_estimator
from multilift_mj.estimation.settings import python_loop_only
from multilift_mj.model import ModelIndex, build_spec, model_key, set_initial_state
from multilift_mj.physics.hooks import ForceHook
from multilift_mj.run import ground
from multilift_mj.run import step as st
from multilift_mj.run.assembly import allocator_settings, command_noise_std, initial_state, make_aero, make_wind
from multilift_mj.run.compiled import (
    CompiledLoop,
    announce_compile,
    compile_expected,
    compiled_estimation,
    compiled_loop_supported,
)
from multilift_mj.run.faults import FaultRunner
from multilift_mj.run.recorder import Recorder, RunResult
from multilift_mj.run.step import ExitStatus, NormalBlocks, Observation

#: Values of `Simulation(loop=...)`.
LOOPS = ("auto", "python", "compiled")


@dataclass
class StepProbe:
    """Explicit observation points of the Python loop.

    top(sim, obs, des, cmd) -> PayloadCommand | None: after the top layer; a returned
        command replaces it (e.g. a probe moment added to the wrench).
    allocation(sim, wrench_body, result, seconds): after each allocation, with its
        wall time.
    control(sim, seconds): after each control step's controller (top layer to d.ctrl),
        with its wall time.
    """

    top: Callable[..., PayloadCommand | None] | None = None
    allocation: Callable[..., None] | None = None
    control: Callable[..., None] | None = None


class Simulation:
    """A scenario, compiled and ready to run. Create, then call :meth:`run`.

    loop: "auto" (the compiled loop when numba and MuJoCo's C API are there and
    `sim.compiled_loop` is on, else Python), "python", or "compiled" (whatever
    `sim.compiled_loop` says; an error at `run` where it cannot run). probe: a `StepProbe` (implies the Python loop).
    """

    def __init__(self, sc: Scenario, seed: int | None = None, *, loop: str = "auto", probe: StepProbe | None = None) -> None:
        if loop not in LOOPS:
            raise ValueError(f"loop = {loop!r}: must be one of {', '.join(LOOPS)}")
        if probe is not None and loop == "compiled":
            raise ValueError("a StepProbe needs the Python loop (loop='python' or 'auto')")
        self.loop = loop
        self.probe = probe
        self._model_key: tuple | None = None
        self._setup(sc, seed)

    def reset(self, seed: int | None = None, scenario: Scenario | None = None) -> "Simulation":
        """Return to the state of a fresh `Simulation(scenario, seed)` (default: this
        scenario; seed None = the scenario's `sim.seed`), bit for bit.

        Every component is rebuilt (they are cheap); the MuJoCo model and data are kept
        when the new scenario compiles to the same model up to its initial state
        (`model.model_key`: same N, payload, cables, trajectory, physics step), else
        rebuilt too. Sweep workers and RL environments reset instead of rebuilding."""
        self._setup(self.sc if scenario is None else scenario, seed)
        return self

    def _setup(self, sc: Scenario, seed: int | None) -> None:
        if getattr(self, "faults", None) is not None:
            self.faults.undo()  # what an earlier run's faults changed in a model a reset keeps
        self.sc = sc
        self.seed = sc.sim.seed if seed is None else int(seed)
        ss = np.random.SeedSequence(self.seed)
        wind_ss, noise_ss = ss.spawn(2)
        self.n = sc.helicopters.count
        #: The formation layout (`multilift_mj.layout`): attachments (N, 3) FRD and the
        #: per-cable commanded angles (N,) rad (all cable.angle_deg for the plain ring).
        self.layout = sc.formation_layout()
        self._take_belief(sc)  # the controllers': belief, g, cable_length_m, k; the plant's: layout, plant_k, c, mass, J
        self.c = sc.cable.damping(sc.payload.mass_kg)
        self.mass = sc.payload.mass_kg
        self.J = sc.payload.inertia()
        self.alpha = self.layout.angles_rad.copy()
        self.dt_c = sc.sim.control_dt_s
        self.n_sub = sc.n_substeps
        self.trajectory = make_trajectory(sc.trajectory) if not sc.ground.enabled else ground.GroundTrajectory(sc)
        self.aero = make_aero(sc)
        self.wind = make_wind(sc, int(wind_ss.generate_state(1)[0]))
        self.noise_rng = np.random.default_rng(noise_ss)
        self.cmd_noise = NormalBlocks(self.noise_rng, 4 * self.n, hold_steps=sc.noise.hold_steps(self.dt_c))
        self.design = sc.control.design
        self.li2014 = self.design == "li2014"
        settings = allocator_settings(sc)
        # Both designs' components exist (the compiled loop carries both states); each
        # layer attribute is the one this design flies.
        self.inversion = HelicopterController(self.n, sc.control, dt=self.dt_c)
        # the li2014 gains: its design rule (control/li2014_design.py)
        li = design_gains(sc.control.li2014_bottom_separation, sc.control.li2014_top_separation)
        self.incremental = IncrementalInversion(self.n, li.incremental, max_tilt_deg=sc.control.heli_max_tilt_deg)
        self.li_formation = MeasuredFormation(self.g, self.cable_length_m, self.k, self.dt_c)
        bel = self.belief
        if self.li2014:
            top_cfg = dataclasses.replace(sc.control, **li.control_overrides())
            self.payload_ctrl = PayloadController(bel.mass_kg, bel.inertia_kgm2, top_cfg, self.dt_c)
            self.allocator = ConeAllocator(self.g, settings)
            self.heli_ctrl = self.incremental
        else:
            self.payload_ctrl = PayloadController(bel.mass_kg, bel.inertia_kgm2, sc.control, self.dt_c)
            self.allocator = CableForceAllocator(self.g, settings)
            self.heli_ctrl = self.inversion
        self.init = initial_state(self, settings)  # the plant's equilibrium; the controllers settled on their belief
        #: The ground phases (issue 30: `run.ground`), None without `[ground]`.
        self.ground = ground.GroundPhases(self) if sc.ground.enabled else None
        if self.ground is not None:
            self.init = self.ground.initial_state()
        key = model_key(sc)
        if key == self._model_key:  # the same model up to its initial state: keep it
            self.spec = self.spec.copy()  # an earlier RunResult keeps the spec it ran
            set_initial_state(self.spec, self.model, sc, self.init)
        else:
            self._build_model(sc, key)
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        self.hook = ForceHook(self.model, self.idx, sc.cable.length_m, self.plant_k, self.c, self.aero, heli_drag=True)
        self.heading = np.full(self.n, self.init.heli_euler[0, 2])
        tau = sc.control.formation_rate_tau_s
        self.rcg_diff = FilteredDerivative((self.n, 3), self.dt_c, tau) if tau > 0 and not self.li2014 else None
        #: The wind the helicopters' drag sees this control step (N, 3) NED.
        self.hook_wind_heli_ned = np.zeros((self.n, 3))
        # Commanded cable forces (NED) of the previous step, for the "commanded" feed-forward.
        self.cmd_force_ned = np.zeros((self.n, 3))
        self.has_cmd_force = np.zeros(1, dtype=np.bool_)
        self.desired_frame = sc.control.formation_reference == "desired" and not self.li2014
        self.measured_feedforward = sc.control.cable_force_feedforward == "measured"
        self.noise_on = sc.noise.enabled
        self.noise_std = command_noise_std(sc)
        self.stop_requested = False
        self.fallback_steps = self.qp_steps = self._sqp_seen = 0
        #: Helicopters that left the formation (faults), and the scenario's fault events.
        self.escape = EscapeState.none(self.n)
        self.attitude_trim = TrimState.none()  # added to the desired attitude (`control.faulted.TrimmedTrajectory`)
        self.time_warp = WarpState.none()  # the speed rule's time warp after a fault (`control.speed_hold`)
        self.line_support = LineSupport.none()  # a support left on a line (`control.faulted.LineSupport`)
        self.faults = FaultRunner(self) if sc.faults else None
        #: The payload's estimator (`estimation.mode`; None: the controllers read the truth).
        self.estimator = make_estimator(sc, self.seed, self.dt_c)
        self.mass_estimator = make_mass_estimator(sc, self.dt_c, self.seed, self.estimator)  # `[model_error]`: None when off

    def _take_belief(self, sc: Scenario) -> None:
        """What the controllers believe (`[model_error]`, `estimation.belief`): `belief`, and
        the attachments from the believed CG `g`, the cable length and stiffness `k` that the
        allocation and formations use; the plant (the model, the force hook) keeps the truth
        (`layout`, `plant_k`); both loops fly every belief."""
        #: The controllers' model of the payload and cables (`estimation.belief.Belief`).
        self.belief = controller_belief(sc, self.layout.attachments)
        self.g = self.belief.attachments.copy()
        self.cable_length_m = self.belief.cable_length_m
        self.k = self.belief.stiffness_n_per_m
        self.plant_k = sc.cable.stiffness_n_per_m()

    def _build_model(self, sc: Scenario, key: tuple) -> None:
        self.spec = build_spec(sc, self.init)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self.idx = ModelIndex.resolve(self.model)
        self.heli_q = np.ascontiguousarray(self.idx.heli_qpos[:, None] + np.arange(3), dtype=np.int64)
        self.heli_v = np.ascontiguousarray(self.idx.heli_qvel[:, None] + np.arange(3), dtype=np.int64)
        self.rotor_q = np.ascontiguousarray(self.idx.rotor_qpos, dtype=np.int64)
        self.thrust_actadr = np.ascontiguousarray(self.idx.thrust_actadr, dtype=np.int64)
        self._qpos, self._qvel = self.data.qpos, self.data.qvel  # views, valid for the data's life
        self._model_key = key

    # --- observation ---------------------------------------------------------
    def observe_state(self) -> tuple:
        """Kinematic state (NED/FRD) from qpos/qvel: pos, vel, R, euler, omega, heli_pos, heli_vel."""
        return frames.observe_mj(self._qpos, self._qvel, self.idx.payload_qpos, self.idx.payload_qvel, self.heli_q, self.heli_v)

    def observe(self, state: tuple | None = None) -> Observation:
        """Observation after the force hook ran (it supplies the measured tensions)."""
        pos, vel, R, euler, omega, heli_pos, heli_vel = self.observe_state() if state is None else state
        return self.observation(self.data.time, pos, vel, R, euler, omega, heli_pos, heli_vel)

    def observation(self, t, pos, vel, R, euler, omega, heli_pos, heli_vel) -> Observation:
        tension = self.hook.tension.copy()
        return Observation(t=t, payload=PayloadState(pos=pos, vel=vel, R=R, euler=euler, omega=omega), heli_pos=heli_pos,
                           heli_vel=heli_vel, tension=tension, cable_force_ned=st.cable_forces_ned(tension, self.hook.direction_ned))  # fmt: skip

    # --- one control step ----------------------------------------------------
    # The compiled loop (run/compiled.py) performs exactly these calls in this order.
    def control(self, obs: Observation, des: DesiredState | None = None) -> dict[str, Any]:
        """One control step from an observation; writes d.ctrl. `des` = trajectory at obs.t."""
        if des is None:
            des = self.trajectory.sample(obs.t)
        if self.ground is not None and (out := self.ground.control(obs, des)) is not None:
            return out  # a ground phase that sets the cable forces itself
        cmd = self.control_top(obs, des)
        return self.control_bottom(obs, des, cmd, self.allocate(cmd))

    def allocation_frame(self, des: DesiredState, obs: Observation) -> np.ndarray:
        """R (3,3) FRD→NED of the frame the wrench is expressed in (`step.allocation_frame`)."""
        return st.allocation_frame(self.desired_frame, des.euler, obs.payload.R)

    def control_top(self, obs: Observation, des: DesiredState) -> PayloadCommand:
        """Top layer: the payload wrench command (allocation frame)."""
        R_d = frames.euler_to_dcm_one(des.euler) if self.desired_frame else None
        cmd = self.payload_ctrl.update(des, obs.payload, R_d)
        if self.probe is not None and self.probe.top is not None:
            cmd = self.probe.top(self, obs, des, cmd) or cmd
        return cmd

    def allocate(self, cmd: PayloadCommand):
        """Middle layer: cable forces (body) for the commanded wrench."""
        if self.probe is None or self.probe.allocation is None:
            return self.allocate_wrench(cmd.wrench_body)
        t0 = time.perf_counter()
        res = self.allocate_wrench(cmd.wrench_body)
        self.probe.allocation(self, cmd.wrench_body, res, time.perf_counter() - t0)
        return res

    def formation_rates(self, r_cg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Filtered, limited body-frame rates of r^CG (N,3) from successive commands (zeros when off)."""
        if self.rcg_diff is None:
            z = np.zeros((self.n, 3))
            return z, z
        return st.limited_rates(*self.rcg_diff(r_cg))

    def control_bottom(self, obs: Observation, des: DesiredState, cmd: PayloadCommand, res) -> dict[str, Any]:
        """After the allocation: formation, helicopter inversion, lead, noise → d.ctrl."""
        self.payload_ctrl.hold_integrators = not res.feasible
        p = obs.payload
        R_frame = self.allocation_frame(des, obs)
        if self.li2014:  # eqs 2.18–2.22 around the measured state, the commanded accelerations
            ref = self.li_formation.update(res.forces_body, p.pos, p.vel, p.R, p.omega, cmd.acc_ned, cmd.omega_dot_body)
            ref_p, ref_v, ref_a, r_cg = ref.pos, ref.vel, ref.acc, ref.r_cg_body
        else:
            r_cg = cable_geometry(res.forces_body, self.g, self.cable_length_m, self.k)[0]
            rate, racc = self.formation_rates(r_cg)
            ref_p, ref_v, ref_a = st.formation_references(self.desired_frame, r_cg, des.pos, des.vel, des.acc, des.euler, des.euler_rate,
                                                          des.euler_acc, R_frame, p.pos, p.vel, p.omega, cmd.acc_ned, cmd.omega_dot_body, rate, racc)  # fmt: skip
        escape_references(self.escape, obs.t, des.pos, des.vel, des.acc, ref_p, ref_v, ref_a)
        self.drive_helicopters(obs, des, ref_p, ref_v, ref_a, res.forces_body, R_frame)
        return {"des": des, "cmd": cmd, "alloc": res, "ref": HelicopterReference(ref_p, ref_v, ref_a, r_cg)}

    def drive_helicopters(self, obs: Observation, des: DesiredState, ref_p, ref_v, ref_a, forces_body, R_frame) -> None:
        """The bottom layer from the helicopters' references (heading, feed-forward, inversion,
        lead, command noise) → d.ctrl; `forces_body` in `R_frame` are the commanded cable forces."""
        st.hold_heading(des.vel, self.heading)
        v_air = obs.heli_vel - self.hook_wind_heli_ned
        f_ff = st.cable_feedforward(self.measured_feedforward, self.has_cmd_force, obs.cable_force_ned, self.cmd_force_ned)
        st.store_commanded_forces(forces_body, R_frame, self.cmd_force_ned, self.has_cmd_force)
        if self.li2014:  # the incremental inversion at the filtered state, with the measured acceleration
            d = self.data
            filtered = st.filtered_commands(d.qpos, d.act, self.rotor_q, self.thrust_actadr)
            acc = st.helicopter_acceleration(d.qacc, self.heli_v)
            hc = self.heli_ctrl.update(ref_p, ref_v, ref_a, obs.heli_pos, obs.heli_vel, f_ff, v_air, self.heading, filtered, acc)
        else:
            hc = self.heli_ctrl.update(ref_p, ref_v, ref_a, obs.heli_pos, obs.heli_vel, f_ff, v_air, self.heading)
        cmds = st.pack_commands(hc.psi, hc.theta, hc.phi, hc.thrust)
        if getattr(self.heli_ctrl, "lead", None) is not None:
            cmds = self.heli_ctrl.lead(cmds)
        if self.noise_on:
            self.cmd_noise.ensure()
            st.add_command_noise(cmds, self.cmd_noise.kernel_state(), self.noise_std)
        st.write_controls(self.data.ctrl, self.idx.servo_act, self.idx.thrust_act, cmds)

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
        wind = self.wind.step(self.data.time, self.dt_c, state[0], state[1], self.hook_wind_heli_ned)
        st.set_hook_wind(wind, self.hook_wind_heli_ned, self.hook.wind_payload_mj, self.hook.wind_heli_mj)
        self.hook(self.model, self.data)
        return self.observe(state), wind

    def physics_substeps(self, track: Callable[[float, np.ndarray], None] | None = None, n_sub: int | None = None) -> None:
        """Second half: mj_step2 with the controls just written, then the remaining
        physics sub-steps of the control step (each mj_step1 → hook → mj_step2).
        `track(t, tension)` sees every sub-step's tensions. n_sub: physics steps per
        control step (default the scenario's)."""
        m, d, hook = self.model, self.data, self.hook
        mujoco.mj_step2(m, d)
        for _ in range((self.n_sub if n_sub is None else n_sub) - 1):
            mujoco.mj_step1(m, d)
            hook(m, d)
            if track is not None:
                track(d.time, hook.tension)
            mujoco.mj_step2(m, d)

    def check(self, obs: Observation, des: DesiredState) -> ExitStatus:
        """Stability code 1 conditions (SPEC §5), every control step."""
        s = self.sc.stability
        code = st.check_state(self._qpos, self._qvel, self.data.warning.number, des.pos, des.euler, obs.payload.pos,
                              obs.payload.euler, s.max_pos_err_m, s.max_att_err_deg)  # fmt: skip
        return st.CHECK_STATUS[code]

    def uses_compiled_loop(self) -> bool:
        """Whether `run` hands steps 1… to the compiled loop (see `loop`)."""
        if self.loop == "python" or self.probe is not None:
            return False
        if python_loop_only(self.sc) and not compiled_estimation(self.sc):  # the RLS mass estimate, `team`: Python only
            if self.loop == "compiled":
                raise RuntimeError("estimation.mode = 'team' and model_error.mass_estimator = 'rls' run in the Python loop only (for now)")
            return False
        ok = compiled_loop_supported() and self.hook.native
        if self.loop == "compiled":
            if not ok:
                raise RuntimeError("loop='compiled' needs numba and MuJoCo's C API (mj_step1, mj_step2, mj_getState)")
            return True
        return ok and self.sc.sim.compiled_loop

    def run(self, progress: Callable[[float], None] | None = None, keep_on_interrupt: bool = False) -> RunResult:
        """Simulate the scenario's duration. With keep_on_interrupt, Ctrl-C ends the run
        early and returns what ran (exit status INTERRUPTED) instead of raising.
        `progress(t)` is called after every control step the Python loop runs, and every
        `run.compiled.CHUNK_STEPS` steps (5 s simulated) in the compiled loop."""
        n_steps = int(round(self.sc.sim.duration_s / self.dt_c))
        rec = Recorder(self, n_steps)
        #: Seconds of this run spent compiling or loading the compiled loop (not in realtime_factor).
        self.compile_s = 0.0
        cold = n_steps > 1 and self.uses_compiled_loop() and compile_expected()
        if cold:
            announce_compile()
        wall0 = time.perf_counter()
        self.compile_since = wall0 if cold else None
        self.wind.reset(self.init.payload_pos, np.zeros(3))
        self.stop_requested = False
        previous = None
        if keep_on_interrupt and threading.current_thread() is threading.main_thread():
            # Ctrl-C only raises a flag that the loop reads between control steps: an
            # exception raised inside a compiled kernel would surface as a SystemError.
            def request_stop(signum, frame):
                self.stop_requested = True

            previous = signal.signal(signal.SIGINT, request_stop)
        try:
            status = self._loop(rec, n_steps, progress)
        except KeyboardInterrupt:
            if not keep_on_interrupt:
                raise
            status = ExitStatus.INTERRUPTED
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        wall = time.perf_counter() - wall0 - self.compile_s  # the compile is not simulation
        return rec.finish(status, wall, self.fallback_steps, self.qp_steps)

    def _loop(self, rec: Recorder, n_steps: int, progress) -> ExitStatus:
        self.fallback_steps = self.qp_steps = 0
        self._sqp_seen = self._python_solves()
        for step in range(n_steps + 1):
            status = self.python_step(rec, step, n_steps, progress)
            if status is not None:
                return status
            if step == 0 and n_steps > 1 and self.uses_compiled_loop():
                # Step 0 ran here (it starts every filter and the allocator); the rest
                # runs compiled, handing single steps back when it needs Python.
                return CompiledLoop(self, rec, n_steps).run(progress)
        return ExitStatus.COMPLETED  # pragma: no cover - the last step returns

    def start_step(self, step: int) -> tuple[Observation, np.ndarray]:
        """The boundary of control step `step`: the fault events due (before its
        mj_step1), then `begin_control_step`. Every entry point starts a step here."""
        if self.faults is not None:
            self.faults.apply_due(step)
        return self.begin_control_step()

    def allocate_wrench(self, wrench_body: np.ndarray):
        """The middle layer as `allocate` calls it (the allocator in service, its angles)."""
        self.line_support.clock[0] = self.data.time  # = the compiled loop's (a held cable's tension runs on time)
        return self.allocator.allocate(wrench_body, self.alpha)

    def python_step(self, rec: Recorder, step: int, n_steps: int, progress) -> ExitStatus | None:
        """One control step of the loop; returns the run's final status after the last
        step or a failed check (the final sample is recorded), else None."""
        obs, wind = self.start_step(step)
        ctrl_obs = self.estimate(step, obs)
        des = self.trajectory.sample(obs.t)
        status = self.check(obs, des)
        if self.stop_requested and status is ExitStatus.COMPLETED:
            status = ExitStatus.INTERRUPTED
        if status is not ExitStatus.COMPLETED or step == n_steps:
            rec.record(step, obs, None, wind)
            return status
        self.finish_step_from(rec, step, obs, des, wind, None, progress, control_obs=ctrl_obs)
        return None

    def estimate(self, step: int, obs: Observation) -> Observation:
        """What the controllers read at this step: `obs`, or with the payload's estimate in
        place of its true state (`estimation.mode`); the checks and the recorder keep `obs`."""
        c_obs = obs if self.estimator is None else dataclasses.replace(obs, payload=self.estimator.observe(step, obs))
        if self.mass_estimator is not None:  # the top layer flies on the mass estimate (`[model_error]`)
            f = None if self.estimator is None else self.estimator.specific_force()  # the payload IMU's (team: none)
            self.payload_ctrl.m = self.mass_estimator.update(step, obs.payload.vel, obs.cable_force_ned, f)
        return c_obs

    def finish_step_from(self, rec: Recorder, step: int, obs: Observation, des: DesiredState, wind: np.ndarray, cmd, progress,
                         track: Callable[[float, np.ndarray], None] | None = None, control_obs: Observation | None = None) -> dict[str, Any]:
        """The rest of a control step after the check (and the top layer, if `cmd` is given).
        track: sees every later sub-step's tensions (default the recorder's). control_obs:
        what the controllers read (default `obs`; `estimate`). Returns the step's layers'
        outputs (`control`)."""
        timed = self.probe is not None and self.probe.control is not None
        t0 = time.perf_counter() if timed else 0.0
        c_obs = obs if control_obs is None else control_obs
        if cmd is None:
            out = self.control(c_obs, des)
        else:
            out = self.control_bottom(c_obs, des, cmd, self.allocate(cmd))
        if timed:
            self.probe.control(self, time.perf_counter() - t0)
        self.fallback_steps += not out["alloc"].feasible
        self.qp_steps += self._needed_solver(out["alloc"])
        rec.record(step, obs, out, wind)
        self.physics_substeps(rec.track_physics if track is None else track)
        if self.ground is not None:
            self.ground.after_physics()
        if progress is not None:
            progress(self.data.time)
        return out


    def _python_solves(self) -> int:
        return self.allocator.python_solves if self.li2014 else 0

    def _needed_solver(self, res) -> bool:
        """Whether this step's allocation needed the full solver, not a certified shortcut:
        ProxSuite (anchored: it reports iterations, the shortcuts none) or the cone
        allocator's Python SQP (li2014: its compiled Newton steps did not converge).
        The same steps in both loops: the compiled loop hands exactly these to Python."""
        if not self.li2014:
            return res.iterations > 0
        seen, self._sqp_seen = self._sqp_seen, self._python_solves()
        return self._sqp_seen > seen


def run_scenario(sc: Scenario, seed: int | None = None, progress: Callable[[float], None] | None = None, keep_on_interrupt: bool = False) -> RunResult:
    """Build and run one scenario headless; no files written (see `storage.write_run`)."""
    return Simulation(sc, seed).run(progress, keep_on_interrupt)
