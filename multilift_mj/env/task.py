"""The dm_control task and physics of `multilift_mj.env` (module docstring there)."""

from __future__ import annotations

import collections
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import dm_env
import mujoco
import numpy as np
from dm_env import specs

with warnings.catch_warnings():
    # With MUJOCO_GL unset dm_control probes GLFW first, which on a headless machine
    # warns that DISPLAY is missing before falling back; stepping needs no GL at all
    # (rendering goes through multilift_mj.render, which picks EGL/OSMesa itself).
    warnings.filterwarnings("ignore", message=r".*DISPLAY.*")
    from dm_control import mujoco as dm_mujoco
    from dm_control.mujoco import wrapper
    from dm_control.rl import control

from multilift_mj.config import ConfigError, Scenario, apply_overrides, load_scenario
from multilift_mj.control.allocation import CableForceAllocator
from multilift_mj.control.helicopter import HelicopterController
from multilift_mj.control.payload import PayloadCommand, PayloadController
from multilift_mj.control.trajectory import DesiredState
from multilift_mj.env.layers import (
    CABLE_FORCES,
    HELICOPTER_COMMANDS,
    LAYERS,
    WRENCH,
    _BottomLayerCapture,
    _MiddleLayerFromAction,
    action_bounds,
    observation_shapes,
)
from multilift_mj.env.reward import reward_constants, step_reward
from multilift_mj.run import ExitStatus, Observation, Simulation
from multilift_mj.run.handoff import SteppedLoop
from multilift_mj.run.recorder import Recorder
from multilift_mj.run.step import allocation_frame, pack_commands, replace_wrench
from multilift_mj.seeds import check_seed


@dataclass(frozen=True)
class RewardConfig:
    """Scales of the reward (module docstring): errors per scale, penalty per slack cable."""

    pos_scale_m: float = 1.0
    att_scale_rad: float = math.radians(5.0)
    slack_penalty: float = 10.0

    def __post_init__(self) -> None:
        for name in ("pos_scale_m", "att_scale_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"RewardConfig.{name} = {v!r}: must be finite and > 0")
        if not (math.isfinite(self.slack_penalty) and self.slack_penalty >= 0):
            raise ValueError(f"RewardConfig.slack_penalty = {self.slack_penalty!r}: must be finite and >= 0")


class MultiliftPhysics(dm_mujoco.Physics):
    """dm_control Physics stepped as ``multilift run`` steps: the force hook in every physics step.

    ``step(n)`` is the second half of the control step the task began (``mj_step1`` and
    the hook ran for the current state when the task formed the observation): mj_step2
    and the remaining sub-steps. The next ``mj_step1`` is the next step's start
    (`Simulation.start_step`: a fault due there comes first). Where the compiled step ran
    the physics already (`run.compiled.SteppedLoop.finish`), the task says so
    (`stepped`) and ``step`` does nothing. MuJoCo warnings do not raise here: the task
    ends the episode on them.
    """

    _sim: Simulation | None = None
    #: (N,) lowest cable tension at the hook evaluations inside the last step (inf if none).
    substep_min_tension: np.ndarray = np.zeros(0)
    #: The task's compiled step ran this step's physics.
    stepped: bool = False

    def attach(self, sim: Simulation) -> None:
        """Wrap `sim`'s own MjModel/MjData (unless already wrapped) and step with its hook."""
        if self.data.ptr is not sim.data:
            # The constructors' own path (dm_control: "other reload_from methods should
            # delegate to this method"); it also frees any rendering context.
            self._reload_from_data(wrapper.MjData(sim.data))
        self._sim = sim

    def step(self, nstep: int = 1) -> None:
        sim = self._sim
        if sim is None:
            raise RuntimeError("MultiliftPhysics.step: no simulation bound (reset the environment first)")
        if self.stepped:
            self.stepped = False
            return
        t_min = np.full(sim.n, np.inf)
        sim.physics_substeps(lambda t, tension: np.minimum(t_min, tension, out=t_min), n_sub=nstep)
        self.substep_min_tension = t_min

    def after_reset(self) -> None:
        """Nothing: the task's `initialize_episode` begins the first control step itself,
        as `multilift run` does (dm_control's ``mj_forward`` here would change ``qacc``,
        which the li2014 bottom layer reads as the measured acceleration)."""


# --- the task -------------------------------------------------------------------------------

#: The observation's payload entries, in `_observation_dict`'s order.
_PAYLOAD_KEYS = ("payload_pos", "payload_vel", "payload_euler", "payload_omega", "payload_pos_des", "payload_vel_des",
                 "payload_acc_des", "payload_euler_des", "payload_euler_rate_des", "payload_euler_acc_des")  # fmt: skip


def _rows(des: DesiredState) -> tuple[np.ndarray, ...]:
    return des.pos, des.vel, des.acc, des.euler, des.euler_rate, des.euler_acc


def _with_wrench(cmd: PayloadCommand, wrench: np.ndarray, frame: np.ndarray, sim: Simulation) -> PayloadCommand:
    """The top layer's command with `wrench` in its place (`run.step.replace_wrench`)."""
    parts = (cmd.force_ned, cmd.moment_body, cmd.wrench_body, cmd.acc_ned, cmd.omega_dot_body)
    out = PayloadCommand(*(np.array(x, dtype=np.float64) for x in parts))
    replace_wrench(out.force_ned, out.moment_body, out.wrench_body, out.acc_ned, out.omega_dot_body,
                   np.asarray(wrench, dtype=np.float64), frame, sim.mass, sim.payload_ctrl.J)  # fmt: skip
    return out



class _Episode:
    """One episode's Simulation (controllers, wind, noise, faults) on the environment's
    MjData. Each control step runs `Simulation`'s own step with the agent's action as a
    hand-off at its layer: the wrench replaces the top layer's command
    (`run.step.replace_wrench`), cable forces the allocation's answer (the project's
    allocation runs and is the agent's reference), helicopter commands the bottom
    layer's (its inputs are the observation). From step 1 on the step runs compiled
    (`run.handoff.SteppedLoop`: the kernels `multilift run` runs, cut at the layer) where
    `Simulation.uses_compiled_loop` says so; step 0, and every step otherwise, runs
    `Simulation`'s Python step with stand-ins for the layer (`env.layers`)."""

    def __init__(self, sim: Simulation, layer: str, n_steps: int) -> None:
        self.sim = sim
        self.heli = sim.heli_ctrl
        self.middle = _MiddleLayerFromAction(sim.g, sim.sc.control.tension_max_N) if layer == CABLE_FORCES else None
        if layer == HELICOPTER_COMMANDS:
            self.capture = _BottomLayerCapture(sim.n)
            sim.heli_ctrl = self.capture
        self.compiled = sim.uses_compiled_loop()
        #: The compiled step's record (the kernels write one; the environment keeps it).
        self.recorder = Recorder(sim, n_steps) if self.compiled else None
        self.stepper: SteppedLoop | None = None
        self.step = 0
        self.obs: Observation | None = None
        self.des: DesiredState | None = None
        self.cmd: PayloadCommand | None = None
        #: The project's allocation this step (cable_forces: the agent's reference).
        self.forces_ref = np.zeros((sim.n, 3))
        self.forces_ref_ok = True
        #: The bottom layer's inputs this step (`MultiliftTask.bottom_layer_inputs`).
        self.bottom_inputs: tuple = ()
        self.held_ctrl = np.zeros(0)


class MultiliftTask(control.Task):
    """The scenario's controller stack with one layer left to the agent (module docstring)."""

    def __init__(self, sc: Scenario, layer: str, seed: int, reward: RewardConfig, first_simulation: Simulation) -> None:
        if layer not in LAYERS:
            raise ValueError(f"layer = {layer!r}: must be one of {', '.join(LAYERS)}")
        self.scenario = sc
        self.layer = layer
        self.seed = int(seed)
        self.reward_config = reward
        self.n = sc.helicopters.count
        self.n_steps = int(round(sc.sim.duration_s / sc.sim.control_dt_s))
        self.dt = sc.sim.control_dt_s
        self.cable_angle_rad = sc.formation_layout().angles_rad.copy()  # (N,) per cable
        self._desired_frame = sc.control.formation_reference == "desired"
        # One Simulation for every episode: `Simulation.reset(seed)` returns it to a fresh
        # build's state, bit for bit, keeping the MuJoCo model (no rebuild per episode).
        self._sim = first_simulation
        self._sim_fresh = True  # built for `seed` and not flown yet
        self._next_seed = self.seed
        self._random_state: Any = None
        self._ep: _Episode | None = None
        self._lo, self._hi = action_bounds(sc, layer, first_simulation.g)
        self._t_max = sc.control.tension_max_N
        self._shapes = observation_shapes(self.n, layer)
        self._observation: collections.OrderedDict[str, np.ndarray] = collections.OrderedDict()
        self._held_refs: dict[str, np.ndarray] = {}
        st = sc.stability
        rc = reward
        self._reward_constants = reward_constants(self.dt, st, rc)
        self._worst_reward = -self.dt * (st.max_pos_err_m / rc.pos_scale_m + math.radians(st.max_att_err_deg) / rc.att_scale_rad + rc.slack_penalty * self.n)
        self._reward = 0.0
        #: Why the episode ended (COMPLETED while it runs or when it reached the time limit).
        self.exit_status = ExitStatus.COMPLETED
        #: Some cable went slack after stability.tension_loss_after_s (stability code 0.5).
        self.tension_lost = False
        #: Control steps whose allocation was not 'ok': the project's allocator's fallbacks
        #: (wrench, helicopter_commands layers); cable-force actions missing the top
        #: layer's wrench (cable_forces layer).
        self.allocation_fallback_steps = 0
        self.episode_seed = self.seed

    # --- what the agent and the project policy may look at ---------------------------
    @property
    def simulation(self) -> Simulation:
        """This episode's Simulation (its layers, wind and noise; model/data = the physics')."""
        return self._episode().sim

    @property
    def project_controller(self) -> PayloadController | CableForceAllocator | HelicopterController:
        """The project's own controller object for this task's layer, now (a fault's
        reconfiguration replaces the allocator)."""
        ep = self._episode()
        return {WRENCH: ep.sim.payload_ctrl, CABLE_FORCES: ep.sim.allocator, HELICOPTER_COMMANDS: ep.heli}[self.layer]

    @property
    def bottom_layer_inputs(self) -> tuple:
        """The bottom layer's inputs this step, exact (``helicopter_commands`` layer), in
        its ``update`` order: references (p, v, a), helicopter positions and velocities,
        cable-force feed-forward, air velocities, headings; li2014's incremental inversion
        also reads the filtered commands and the measured accelerations
        (`control.incremental.IncrementalInversion.update`). The observation carries the
        same numbers, non-finite ones read as 0."""
        return self._episode().bottom_inputs

    @property
    def reference_forces(self) -> np.ndarray:
        """The project's allocation of this step's wrench reference (``cable_forces``
        layer: what the project's middle layer answers, the agent's reference), (N, 3) body."""
        return self._episode().forces_ref.copy()

    def _episode(self) -> _Episode:
        if self._ep is None:
            raise RuntimeError("no episode yet: call env.reset() first")
        return self._ep

    # --- dm_control Task -----------------------------------------------------------
    def action_spec(self, physics: MultiliftPhysics) -> specs.BoundedArray:
        return specs.BoundedArray(self._lo.shape, np.float64, self._lo, self._hi, name=self.layer)

    def observation_spec(self, physics: MultiliftPhysics) -> collections.OrderedDict[str, specs.Array]:
        return collections.OrderedDict((k, specs.Array(s, np.float64, name=k)) for k, s in self._shapes.items())

    def seed_next_episode(self, seed: int) -> None:
        """The next episode runs with `seed` (the ones after it with seed + 1, …): each is
        ``multilift run --seed`` of its number. ValueError for a negative or non-integer seed."""
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed = {seed!r}: must be an integer >= 0")
        self._next_seed = int(seed)

    # Shimmy's DmControlCompatibilityV0.reset(seed=s) seeds a dm_control task by assigning
    # ``task._random = np.random.RandomState(s)``: the next episode's seed is then drawn from
    # that generator, so the same s gives the same episode (and s ↦ seed is fixed).
    @property
    def _random(self) -> Any:
        return self._random_state

    @_random.setter
    def _random(self, value: Any) -> None:
        self._random_state = value
        if value is not None:
            draw = value.integers if hasattr(value, "integers") else value.randint
            self.seed_next_episode(int(draw(0, 2**31 - 1)))

    def initialize_episode(self, physics: MultiliftPhysics) -> None:
        self.episode_seed = self._next_seed
        self._next_seed += 1
        sim = self._sim
        if not (self._sim_fresh and sim.seed == self.episode_seed):
            sim.reset(self.episode_seed)
        self._sim_fresh = False
        physics.attach(sim)
        physics.stepped = False
        m, d = physics.model.ptr, physics.data.ptr
        self._ep = _Episode(sim, self.layer, self.n_steps)
        self.exit_status = ExitStatus.COMPLETED
        self.tension_lost = False
        self.allocation_fallback_steps = 0
        self._held_refs = {}
        mujoco.mj_resetDataKeyframe(m, d, 0)
        sim.wind.reset(sim.init.payload_pos, np.zeros(3))
        self._begin_control_step(physics)

    def before_step(self, action: Any, physics: MultiliftPhysics) -> None:
        ep = self._episode()
        a = self._checked_action(action)
        if self.exit_status is not ExitStatus.COMPLETED:
            return  # nothing to control (dm_control resets after the LAST step)
        if ep.stepper is not None:
            feasible = self._finish_compiled(ep, a)
            physics.substep_min_tension = ep.stepper.scr.sub_min
            physics.stepped = True
        else:
            feasible = self._finish_python(ep, a, physics)
        self.allocation_fallback_steps += not feasible

    def _finish_python(self, ep: _Episode, a: np.ndarray, physics: MultiliftPhysics) -> bool:
        """The rest of `Simulation`'s Python step, the action at its layer."""
        sim = ep.sim
        if self.layer == HELICOPTER_COMMANDS:
            ctrl = physics.data.ptr.ctrl
            ctrl[sim.idx.servo_act] = a[:, :3] + ep.held_ctrl[sim.idx.servo_act]
            ctrl[sim.idx.thrust_act] = a[:, 3] + ep.held_ctrl[sim.idx.thrust_act]
            return True  # counted when the step began
        frame = self._held_refs["wrench_frame"]
        if self.layer == WRENCH:
            cmd = _with_wrench(ep.cmd, a, frame, sim)
            res = sim.allocate(cmd)
        else:
            res, wrench = ep.middle.result(a, ep.forces_ref, ep.forces_ref_ok, self._held_refs["wrench_ref"])
            cmd = _with_wrench(ep.cmd, wrench, frame, sim)
        return sim.control_bottom(ep.obs, ep.des, cmd, res)["alloc"].feasible

    def _finish_compiled(self, ep: _Episode, a: np.ndarray) -> bool:
        """The rest of the compiled step, the action at its layer."""
        stepper = ep.stepper
        if self.layer == WRENCH:
            return stepper.finish(a)
        if self.layer == CABLE_FORCES:
            res, wrench = ep.middle.result(a, ep.forces_ref, ep.forces_ref_ok, self._held_refs["wrench_ref"])
            stepper.use_forces(res.forces_body, wrench, res.feasible)
            stepper.formation()
            feasible = res.feasible
        else:
            feasible = True  # counted when the step began
        if self.layer == HELICOPTER_COMMANDS:
            stepper.use_commands(a)
        else:
            stepper.bottom()
        stepper.physics()
        return feasible

    def after_step(self, physics: MultiliftPhysics) -> None:
        ep = self._episode()
        ep.step += 1
        if ep.compiled and ep.stepper is None:
            # Step 0 ran in Python (it starts every filter and the allocator), as in `multilift run`.
            ep.stepper = SteppedLoop(ep.sim, ep.recorder, ep.step)
        self._begin_control_step(physics)
        obs_t, pos, euler, tension = self._reward_inputs
        r, slack = step_reward(ep.des.pos, pos, ep.des.euler, euler, obs_t, tension, physics.substep_min_tension,
                               self._reward_constants)  # fmt: skip
        self.tension_lost |= slack > 0
        if self.exit_status is not ExitStatus.COMPLETED:
            r += self._worst_reward * max(self.n_steps - ep.step, 0)
        self._reward = r

    def get_observation(self, physics: MultiliftPhysics) -> collections.OrderedDict[str, np.ndarray]:
        return collections.OrderedDict(self._observation)

    def get_reward(self, physics: MultiliftPhysics) -> float:
        return self._reward

    def get_termination(self, physics: MultiliftPhysics) -> float | None:
        if self.exit_status is not ExitStatus.COMPLETED:
            return 0.0
        if self._episode().step >= self.n_steps:
            return 1.0
        return None

    @property
    def stability_code(self) -> float:
        """SPEC §5 stability code of the episode so far: 1 unstable, 0.5 tension lost, 0."""
        if self.exit_status is not ExitStatus.COMPLETED:
            return 1.0
        return 0.5 if self.tension_lost else 0.0

    # --- one control step, up to the action ----------------------------------------------
    def _begin_control_step(self, physics: MultiliftPhysics) -> None:
        """The step's start as `Simulation` runs it (faults due, kinematics, wind, hook,
        check), the layers above the agent's, and the observation."""
        ep = self._ep
        if ep.stepper is not None:
            self._begin_compiled(ep)
            return
        sim = ep.sim
        obs, wind = sim.start_step(ep.step)
        c_obs = sim.estimate(ep.step, obs)  # what the controllers read (estimation.mode; else obs)
        des = sim.trajectory.sample(obs.t)
        ep.obs, ep.des = c_obs, des
        self.exit_status = sim.check(obs, des)
        refs = self._held_refs
        if self.exit_status is ExitStatus.COMPLETED:
            ep.cmd = cmd = sim.control_top(c_obs, des)  # the project's top layer
            refs = {"wrench_ref": cmd.wrench_body}
            if self.layer == CABLE_FORCES:  # the project's allocation: the agent's reference
                res = sim.allocate(cmd)
                ep.forces_ref, ep.forces_ref_ok = res.forces_body, res.feasible
            if self.layer == HELICOPTER_COMMANDS:
                out = sim.control_bottom(c_obs, des, cmd, sim.allocate(cmd))
                self.allocation_fallback_steps += not out["alloc"].feasible
                ep.held_ctrl = physics.data.ptr.ctrl.copy()  # the step's command noise (module docstring)
                ep.bottom_inputs = ep.capture.args
                ref = out["ref"]
                refs.update(cable_force_ref=out["alloc"].forces_body, heli_pos_ref=ref.pos, heli_vel_ref=ref.vel,
                            heli_acc_ref=ref.acc, **ep.capture.inputs)  # fmt: skip
            refs["wrench_frame"] = sim.allocation_frame(des, c_obs)
            self._held_refs = refs
        self._reward_inputs = (obs.t, obs.payload.pos, obs.payload.euler, obs.tension)  # the truth
        p = c_obs.payload  # the agent observes what the controllers read
        self._observation = self._observation_dict(
            (p.pos, p.vel, p.euler, p.omega, *_rows(des)), obs.heli_pos, obs.heli_vel, sim.hook_wind_heli_ned, obs.tension,
            sim.hook.direction_ned, wind, refs)  # fmt: skip

    def _begin_compiled(self, ep: _Episode) -> None:
        """`_begin_control_step` on the compiled step (`run.handoff.SteppedLoop`), its
        parts above the agent's layer."""
        sim, stepper = ep.sim, ep.stepper
        s = stepper.scr
        self.exit_status = stepper.begin()
        des = DesiredState(*(s.des[i].copy() for i in range(6)))
        ep.des = des
        if self.exit_status is ExitStatus.COMPLETED:
            refs = {"wrench_ref": s.wrench.copy(), "wrench_frame": allocation_frame(sim.desired_frame, des.euler, s.c_R)}
            if self.layer != WRENCH:
                ep.forces_ref_ok = feasible = stepper.allocate()
                ep.forces_ref = s.forces.copy()
            if self.layer == HELICOPTER_COMMANDS:
                self.allocation_fallback_steps += not feasible
                stepper.formation()
                refs.update(cable_force_ref=s.forces.copy(), heli_pos_ref=s.ref_p.copy(), heli_vel_ref=s.ref_v.copy(),
                            heli_acc_ref=s.ref_a.copy(), heli_heading_ref=stepper.parts.step.heading.copy(),
                            heli_cable_force_ff=s.f_ff.copy())  # fmt: skip
                extra = (s.filtered, s.acc_h) if sim.li2014 else ()
                ep.bottom_inputs = tuple(x.copy() for x in (s.ref_p, s.ref_v, s.ref_a, s.heli_pos, s.heli_vel, s.f_ff, s.v_air,
                                                            stepper.parts.step.heading, *extra))  # fmt: skip
            self._held_refs = refs
        tension = s.tension.copy()
        self._reward_inputs = (float(s.t[0]), s.pos.copy(), s.euler.copy(), tension)
        self._observation = self._observation_dict((s.c_pos, s.c_vel, s.c_euler, s.c_omega, *s.des), s.heli_pos, s.heli_vel,
                                                   sim.hook_wind_heli_ned, tension, s.dirn, s.wind, self._held_refs)

    def _observation_dict(self, payload: tuple, heli_pos, heli_vel, heli_wind, tension, direction, wind,
                          refs: Mapping[str, np.ndarray]) -> collections.OrderedDict[str, np.ndarray]:
        """The observation (module docstring): copies, NaN/inf read as 0. payload: the
        payload's pos, vel, euler, omega, then the desired state's six rows."""
        values = dict(zip(_PAYLOAD_KEYS, payload))
        values.update(heli_pos=heli_pos, heli_vel=heli_vel, heli_air_vel=heli_vel - heli_wind, cable_tension=tension,
                      cable_direction=direction, wind=wind, **refs)  # fmt: skip
        out: collections.OrderedDict[str, np.ndarray] = collections.OrderedDict()
        total = 0.0
        for name, shape in self._shapes.items():
            v = values.get(name)
            a = np.zeros(shape) if v is None else np.array(v, dtype=np.float64).reshape(shape)
            total += a.sum()
            out[name] = a
        if not math.isfinite(total):  # one check for the whole step (a sum of finite numbers may overflow: then each)
            for name, a in out.items():
                if not math.isfinite(float(a.sum())):
                    out[name] = np.nan_to_num(a, nan=0.0, posinf=0.0, neginf=0.0)
        return out

    def _checked_action(self, action: Any) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._lo.shape:
            raise ValueError(f"{self.layer} action: shape {a.shape}, expected {self._lo.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"{self.layer} action: non-finite values {a.tolist()}")
        a = np.clip(a, self._lo, self._hi)
        if self.layer == CABLE_FORCES:
            t = np.linalg.norm(a, axis=1)
            over = t > self._t_max
            if over.any():
                a[over] *= (self._t_max / t[over])[:, None]
        return a


# --- construction ---------------------------------------------------------------------------


def load(
    scenario: str | Path | Scenario,
    layer: str = WRENCH,
    overrides: Mapping[str, Any] | None = None,
    seed: int | None = None,
    reward: RewardConfig | None = None,
    where: str = "overrides",
) -> control.Environment:
    """A dm_env environment of `scenario` (name, path or Scenario) with `layer` as the action.

    overrides: dotted scenario keys ({"sim.duration_s": 2.0}); seed: of the first episode
    (default sim.seed; episode k uses seed + k); where: how a bad override is named in the
    error (the argument it came from). Raises ConfigError for a bad scenario or override,
    ValueError for an unknown layer or a negative seed.
    """
    if layer not in LAYERS:
        raise ValueError(f"layer = {layer!r}: must be one of {', '.join(LAYERS)}")
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if overrides:
        sc = apply_overrides(sc, dict(overrides), where=where)
    _refuse_unsupported(sc)
    seed = sc.sim.seed if seed is None else check_seed(seed)  # the one seed rule (SeedError, a ValueError)
    sim = Simulation(sc, seed)
    physics = MultiliftPhysics(wrapper.MjData(sim.data))
    task = MultiliftTask(sc, layer, seed, reward or RewardConfig(), sim)
    return control.Environment(physics, task, time_limit=sc.sim.duration_s, n_sub_steps=sc.n_substeps)


def _refuse_unsupported(sc: Scenario) -> None:
    """ConfigError (file, key, value) for the scenario features the environments' step does
    not carry yet: the ground phases (issue 30). Refused, never flown without them."""
    if not sc.ground.enabled:
        return
    key, value = "ground.enabled", True
    raise ConfigError(f"{sc.source}: {key} = {value!r}: not supported by the RL environments yet "
                      "(`multilift run` flies it)")


def project_policy(env: control.Environment) -> Callable[[dm_env.TimeStep], np.ndarray]:
    """The project's own controller at `env`'s layer, as a policy ``timestep → action``.

    It uses the episode's own controller object (``env.task.project_controller``), so an
    episode it drives reproduces ``multilift run`` with the same seed.
    """
    task: MultiliftTask = env.task

    def policy(ts: dm_env.TimeStep) -> np.ndarray:
        o = ts.observation
        if task.layer == WRENCH:
            return o["wrench_ref"].copy()
        if task.layer == CABLE_FORCES:  # the allocator in service, as `multilift run` calls it
            return task.reference_forces
        ctrl = task.project_controller
        hc = ctrl.update(*task.bottom_layer_inputs)
        cmds = pack_commands(hc.psi, hc.theta, hc.phi, hc.thrust)
        lead = getattr(ctrl, "lead", None)  # li2014's incremental inversion has none
        return lead(cmds) if lead is not None else cmds

    return policy
