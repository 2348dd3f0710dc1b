"""The run loop as one compiled kernel: `Simulation.run` without the interpreter.

`run.simulation.Simulation` is the readable definition of a control step (observe → wind → hook →
check → payload PID → allocation → formation → helicopter inversion → lead → noise →
d.ctrl → record → physics sub-steps). This module performs the same steps, calling the
same compiled kernels of each concept (frames, wind, hooks, trajectory, payload,
allocation, formation, helicopter, filters) and of the step glue (`run.step`) on the
same state arrays — each component's `kernel_state()` NamedTuple, gathered into one
`LoopParts` — and MuJoCo's
``mj_step1``/``mj_step2`` through its C API, so a whole stretch of control steps costs
one call from Python. Results equal the Python loop's to round-off (tested).

Python keeps what it does better, handed over at step boundaries (or mid-step with the
step's observation in `scratch`):

* step 0 (it starts every filter, the allocator's linearisation and the QP state);
* an allocation the unconstrained shortcut cannot answer (a constraint is active, or a
  fallback): ProxSuite through `CableForceAllocator.allocate`, then the rest of that
  step in Python;
* drawing the next block of normals (wind, command noise);
* every `CHUNK_STEPS` steps: progress callbacks and Ctrl-C (a signal handler runs only
  between kernel calls, so an interrupt never lands inside compiled code);
* the last step, an interrupted one and a failed stability check (final sample).

The MjModel/MjData pointers come from the bindings (`_address`); the C functions are
resolved by name in the libmujoco the bindings loaded (`physics.native`); the time is
read with `mj_getState(…, mjSTATE_TIME)`. Nothing here
allocates MuJoCo memory or changes the model.
"""


from __future__ import annotations

import dataclasses
import sys
import time
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from multilift_mj.control import ground_phases as gp
from multilift_mj.control.cone import ConeAllocator
from multilift_mj.control.payload import PayloadCommand, PayloadState
from multilift_mj.control.trajectory import DesiredState
from multilift_mj.jit import njit
from multilift_mj.physics import native
from multilift_mj.physics.contact import touch_address
from multilift_mj.physics.native import mj_getState, mj_step1
from multilift_mj.run import step as st
from multilift_mj.run.step_parts import (  # noqa: F401 - the step's parts, re-exported
    CHUNK_STEPS,
    CODE_CHUNK,
    CODE_EVENT,
    CODE_FAILED,
    CODE_HANDOFF,
    CODE_NEED_ALLOC,
    CODE_READY,
    CODE_REFILL,
    CODE_STEPPED,
    I_LAST_CHUNK,
    I_NEXT_EVENT,
    I_NSTEPS,
    I_REC_K,
    I_STATUS,
    I_STEP,
    NO_EVENT,
    ST_PHYSICS,
    ST_TOP,
    Scratch,
    _mj_time,
    run_stages,
)

if TYPE_CHECKING:
    from multilift_mj.run.recorder import Recorder
    from multilift_mj.run.simulation import Simulation

def compiled_loop_supported() -> bool:
    """numba and MuJoCo's C API (mj_step1, mj_step2, mj_getState) are available."""
    return native.AVAILABLE and mj_step1 is not None and mj_getState is not None


class MjState(NamedTuple):
    """The MjModel/MjData addresses, the MjData arrays the loop reads and writes, and
    the resolved indices (`ModelIndex`)."""

    m_ptr: np.uint64
    d_ptr: np.uint64
    time_buf: np.ndarray  # (1,) mj_getState(mjSTATE_TIME) lands here
    time_ptr: np.uint64
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    warning: np.ndarray
    payload_qpos: int
    payload_qvel: int
    heli_q: np.ndarray
    heli_v: np.ndarray
    servo_act: np.ndarray
    thrust_act: np.ndarray
    n_sub: int
    dt: float
    act: np.ndarray
    qacc: np.ndarray
    rotor_q: np.ndarray
    thrust_actadr: np.ndarray
    sensordata: np.ndarray
    touch_adr: int  # the ground touch sensor's index in sensordata (−1: no ground, `physics.contact`)


class StepState(NamedTuple):
    """The step glue's own state and switches (the arrays are the Simulation's)."""

    desired_frame: bool
    measured_feedforward: bool
    noise_on: bool
    noise_std: np.ndarray
    max_pos_err_m: float
    max_att_err_deg: float
    attachments: np.ndarray
    cable_length_m: float
    stiffness: float
    heading: np.ndarray
    heli_wind: np.ndarray  # (N, 3) NED, this step's wind at the helicopters
    cmd_force: np.ndarray
    has_cmd_force: np.ndarray


class LoopParts(NamedTuple):
    """Every component's kernel state: what `_run_steps` runs on."""

    mj: MjState
    step: StepState
    hook: native.HookState
    wind: object  # physics.wind.WindState
    trajectory_kind: int
    trajectory_params: np.ndarray
    pid: object  # control.payload.PidState
    alloc_on: bool  # the compiled allocation may answer (same cable angle as the allocator's)
    alloc: object  # control.allocation.AllocatorKernelState
    rcg: object  # control.filters.DerivativeState of the formation-rate feed-forward
    heli: object  # control.helicopter.HelicopterState
    noise: st.NoiseState
    rec: object  # run.recorder.RecorderState
    # control.design = "li2014": its middle layer, formation and bottom layer (their
    # states are carried by both designs, so one compiled loop flies either)
    li2014: bool
    cone: object  # control.cone.ConeState
    cone_alpha: np.ndarray  # (N,) commanded cable angles, rad
    formation: object  # control.li2014_formation.FormationState
    incremental: object  # control.incremental.IncrementalState
    # faults (run.faults): the cables the allocator answers for (all of them until a fault
    # removes one), and the helicopters that left the formation
    alloc_idx: np.ndarray  # (M,) int64
    escape: object  # control.faulted.EscapeState
    trim: object  # control.faulted.TrimState: the desired attitude's trim (off unless a fault needs one)
    line: object  # control.faulted.LineSupport: a support left on a line (off unless a fault needs one)
    warp: object  # control.speed_hold.WarpState: the speed rule's time warp (off unless a fault started one)
    # estimation.mode (issue 29): the payload's estimator, whose estimate the controllers read
    est_on: bool
    est: object  # estimation.estimator.EstimatorState (a placeholder of the same types when off)
    # [ground] (issue 30): the mission's ground phases (`control.ground_phases`)
    ground_on: bool
    ground: object  # control.ground_phases.GroundKernel (a placeholder of the same types when off)


@njit
def _run_steps(p, scr, istate):  # pragma: no cover - compiled
    """Control steps from istate[I_STEP] on, until a return code (module docstring): whole
    steps of `run_stages`, the one definition of the compiled step."""
    return run_stages(p, scr, istate, ST_TOP, ST_PHYSICS, True)


def compile_expected() -> bool:
    """Whether the next call of `_run_steps` compiles it (not loaded in this process,
    no valid on-disk cache). Uses numba's cache index; False when that is unknown."""
    if not hasattr(_run_steps, "signatures") or _run_steps.signatures:
        return False  # plain Python (MULTILIFT_NO_NUMBA, no numba), or loaded already
    try:
        return not _run_steps._cache._cache_file._load_index()
    except Exception:  # pragma: no cover - numba internals moved
        return False


_compile_expected = compile_expected  # the earlier name


def announce_compile() -> None:
    """Say on stderr, terminal or not, that the one-time compile starts (it is 2-5 min
    of wall time on a 2-core machine, measured: docs/performance.md)."""
    print("multilift: compiling the run loop with numba (once per installation and source version; "
          "2-5 min; `multilift compile` does it ahead)", file=sys.stderr, flush=True)


def announce_compiled(seconds: float) -> None:
    from multilift_mj.jit import CACHE_DIR

    print(f"multilift: compiled the run loop in {seconds:.1f} s (cached in {CACHE_DIR}; later runs load it)",
          file=sys.stderr, flush=True)


def load_kernel(args: tuple) -> None:
    """Compile `_run_steps` for these arguments' types, or load it from the disk cache,
    before the run loop starts (so its time can be kept out of the run's clock)."""
    if hasattr(_run_steps, "compile"):
        _run_steps.compile(tuple(_run_steps.typeof_pyval(a) for a in args))


def loop_parts(sim: "Simulation", rec: "Recorder") -> LoopParts:
    """Every component's `kernel_state()` (after step 0, which starts the filters)."""
    m, d, idx, sc = sim.model, sim.data, sim.idx, sim.sc
    i64 = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
    time_buf = np.zeros(1)
    mj = MjState(np.uint64(m._address), np.uint64(d._address), time_buf, np.uint64(time_buf.ctypes.data), d.qpos, d.qvel,
                 d.ctrl, d.warning.number, int(idx.payload_qpos), int(idx.payload_qvel), sim.heli_q, sim.heli_v,
                 i64(idx.servo_act), i64(idx.thrust_act), int(sim.n_sub), float(sim.dt_c), d.act, d.qacc, sim.rotor_q,
                 sim.thrust_actadr, d.sensordata, touch_address(m))  # fmt: skip
    s = sc.stability
    step = StepState(sim.desired_frame, sim.measured_feedforward, bool(sim.noise_on), sim.noise_std, float(s.max_pos_err_m),
                     float(s.max_att_err_deg), sim.g, float(sim.cable_length_m), float(sim.k), sim.heading,
                     sim.hook_wind_heli_ned, sim.cmd_force_ned, sim.has_cmd_force)  # fmt: skip
    if sim.li2014:
        soft, cone = sim.allocator.soft, sim.allocator.kernel_state()
    else:
        soft, cone = sim.allocator, _placeholder_cone(sim)
    rcg = sim.rcg_diff.kernel_state() if sim.rcg_diff is not None else _disabled_rates(sim.n)
    alloc_idx = getattr(sim.allocator, "active_idx", None)
    alloc_idx = np.arange(sim.n, dtype=np.int64) if alloc_idx is None else alloc_idx
    return LoopParts(mj, step, sim.hook.kernel_state(d), sim.wind.kernel_state(), int(sim.trajectory.kind), sim.trajectory.params,
                     sim.payload_ctrl.kernel_state(), (not sim.li2014) and np.array_equal(soft.cable_angle_rad, np.asarray(sim.alpha)[alloc_idx]), soft.kernel_state(),
                     rcg, sim.inversion.kernel_state(with_lead=_lead_runs(sim)), sim.cmd_noise.kernel_state(), rec.kernel_state(),
                     sim.li2014, cone, np.array(sim.alpha, dtype=float)[alloc_idx], sim.li_formation.kernel_state(),
                     sim.incremental.kernel_state(), alloc_idx, sim.escape, sim.attitude_trim, sim.line_support, sim.time_warp,
                     sim.estimator is not None, _estimator_state(sim), sim.ground is not None,
                     _ground_kernel(sim))  # fmt: skip


def compiled_estimation(sc) -> bool:
    """Whether the compiled step carries the scenario's estimation and model error: the
    truth or `payload_ins`, with the believed mass fixed (the RLS mass estimate and the
    other estimators run in the Python loop)."""
    return sc.estimation.mode in ("truth", "payload_ins") and sc.model_error.mass_estimator == "off"


_PLACEHOLDER_ESTIMATOR: list = []
_PLACEHOLDER_GROUND: dict = {}


def _ground_kernel(sim: "Simulation"):
    """The ground phases' GroundKernel, or (no [ground]) a placeholder of its types, never run."""
    if sim.ground is not None:
        return sim.ground.kernel
    n = sim.n
    if n not in _PLACEHOLDER_GROUND:
        ps = gp.phase_state(np.zeros(gp.N_PARAMS), np.zeros((n, 3)), np.zeros(6), 0.0)
        k = len(gp.PHASES)
        _PLACEHOLDER_GROUND[n] = gp.GroundKernel(ps, np.zeros(10), np.zeros(1, np.int64), np.zeros(1), np.zeros((k, n)),
                                                 np.zeros((k, n)), np.zeros(13))  # fmt: skip
    return _PLACEHOLDER_GROUND[n]


def _estimator_state(sim: "Simulation"):
    """The simulation's EstimatorState, or (truth) a placeholder of its types, never run."""
    if sim.estimator is not None:
        return sim.estimator.kernel_state()
    if not _PLACEHOLDER_ESTIMATOR:
        from types import SimpleNamespace

        from multilift_mj.estimation.estimator import PayloadEstimator
        from multilift_mj.estimation.settings import EstimationConfig, SensorsConfig

        sc = SimpleNamespace(sensors=SensorsConfig(), estimation=EstimationConfig(), sim=SimpleNamespace(duration_s=sim.dt_c))
        _PLACEHOLDER_ESTIMATOR.append(PayloadEstimator(sc, 0, sim.dt_c).kernel_state())
    return _PLACEHOLDER_ESTIMATOR[0]


def _lead_runs(sim: "Simulation") -> bool:
    """Whether the compiled bottom layer applies the command-filter lead: the anchored
    design's, once step 0 started it (always in `multilift run`; an environment whose agent
    stands in for the bottom layer from step 0 never calls it, and never runs that layer)."""
    lead = sim.inversion.lead
    return not sim.li2014 and lead is not None and bool(lead.diff.started[0])


_PLACEHOLDER_CONES: dict = {}


def _placeholder_cone(sim: "Simulation"):
    """A ConeState of the right types for a design that does not use it (never called):
    one per number of cables, built once."""
    n = sim.n
    if n not in _PLACEHOLDER_CONES:
        _PLACEHOLDER_CONES[n] = ConeAllocator(sim.g).kernel_state()
    return _PLACEHOLDER_CONES[n]


def _disabled_rates(n: int):
    from multilift_mj.control.filters import disabled_state

    return disabled_state((n, 3))


class _Driver:
    """What Python does for the compiled step between kernel calls (both drivers below):
    apply a due fault, refill the noise blocks, finish a step whose allocation needs
    ProxSuite. Everything the kernels touch is an array owned by the simulation's parts
    (their state is the kernels' state, `loop_parts`); Python resumes exactly where a
    kernel stopped."""

    def __init__(self, sim: "Simulation", rec: "Recorder", n_steps: int) -> None:
        self.sim, self.rec, self.n_steps = sim, rec, n_steps
        self.scr = Scratch.empty(sim.n)
        self.istate = np.zeros(6, dtype=np.int64)
        self.istate[I_NSTEPS] = n_steps
        self.istate[I_LAST_CHUNK] = 0  # the step progress last ran at (chunk boundaries)
        self.istate[I_NEXT_EVENT] = sim.faults.next_step if sim.faults is not None else NO_EVENT
        self.parts = loop_parts(sim, rec)

    def _service(self, code: int, step: int) -> None:
        """A hand-off at a step boundary that Python answers (CODE_EVENT, CODE_REFILL)."""
        sim = self.sim
        if code == CODE_EVENT:
            # A fault: Python changes the model and the controller, the parts follow.
            sim.faults.apply_due(step)
            self.parts = loop_parts(sim, self.rec)
            self.istate[I_NEXT_EVENT] = sim.faults.next_step
        elif code == CODE_REFILL:
            sim.wind.dryden.ensure_noise()
            sim.cmd_noise.ensure()

    def _observation(self):
        """The step's observation (and wind, desired state, command) the kernel left in `scr`."""
        s, sim = Scratch(*(a.copy() for a in self.scr)), self.sim
        obs = sim.observation(sim.data.time, s.pos, s.vel, s.R, s.euler, s.omega, s.heli_pos, s.heli_vel)
        des = DesiredState(*(s.des[i].copy() for i in range(6)))
        return obs, s.wind, des, PayloadCommand(s.force, s.moment, s.wrench, s.acc, s.wdot)

    def _control_observation(self, obs):
        """What the controllers read at the step the kernel left in `scr`: `obs`, or with the
        payload's estimate (`estimation.mode`) in place of its true state."""
        if self.sim.estimator is None:
            return obs
        s = self.scr
        payload = PayloadState(s.c_pos.copy(), s.c_vel.copy(), s.c_R.copy(), s.c_euler.copy(), s.c_omega.copy())
        return dataclasses.replace(obs, payload=payload)

    def _finish_in_python(self, step: int, progress, track=None) -> dict:
        """The top layer ran compiled; Python allocates and finishes the step."""
        obs, wind, des, cmd = self._observation()
        out = self.sim.finish_step_from(self.rec, step, obs, des, wind, cmd, progress, track,
                                        control_obs=self._control_observation(obs))  # fmt: skip
        if self.sim.faults is not None and not (self.sim.li2014 or self.parts.alloc_on):
            self.parts = loop_parts(self.sim, self.rec)  # a new allocator has its cable angle now
        return out


class CompiledLoop(_Driver):
    """Runs a Simulation's control steps 1…n_steps through `_run_steps` (step 0 has run)."""

    def _kernel(self, step: int) -> int:
        ist = self.istate
        ist[I_STEP], ist[I_NSTEPS], ist[I_REC_K] = step, self.n_steps, self.rec.k
        code = int(_run_steps(self.parts, self.scr, ist))
        self.rec.k = int(ist[I_REC_K])
        if self.sim.estimator is not None:  # the last step estimated: the one in progress, or the one before
            self.sim.estimator.last_step = int(ist[I_STEP]) - (code not in (CODE_FAILED, CODE_NEED_ALLOC))
        return code

    def run(self, progress) -> st.ExitStatus:
        sim, rec = self.sim, self.rec
        t0 = time.perf_counter()
        load_kernel((self.parts, self.scr, self.istate))
        # The compile (or the cache load) is not simulation: kept out of realtime_factor.
        # A cold start counts from the start of the run (step 0 compiled its kernels too).
        cold_since = getattr(sim, "compile_since", None)
        since = cold_since if cold_since is not None else t0
        sim.compile_s = time.perf_counter() - since
        if cold_since is not None:
            announce_compiled(sim.compile_s)
        step = 1
        while True:
            code = self._kernel(step)
            step = int(self.istate[I_STEP])
            if code in (CODE_EVENT, CODE_REFILL):
                self._service(code, step)
            elif code == CODE_CHUNK:
                self.istate[I_LAST_CHUNK] = step
                if progress is not None:
                    progress(sim.data.time)
            elif code == CODE_FAILED:
                obs, wind, _, _ = self._observation()
                rec.record(step, obs, None, wind)
                return st.CHECK_STATUS[int(self.istate[I_STATUS])]
            elif code == CODE_NEED_ALLOC:
                self._finish_in_python(step, progress)  # progress too
                step += 1
            # At a step boundary now. The last step, or a stop request (Ctrl-C or a
            # callback): the Python step, which records the final sample.
            if code == CODE_HANDOFF or step >= self.n_steps or sim.stop_requested:
                status = sim.python_step(rec, step, self.n_steps, progress)
                if status is not None:
                    return status
                step += 1
