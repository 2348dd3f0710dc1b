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

from multilift_mj import frames
from multilift_mj.config import Scenario, apply_overrides, load_scenario
from multilift_mj.control.allocation import CableForceAllocator
from multilift_mj.control.helicopter import HelicopterController
from multilift_mj.control.payload import PayloadController
from multilift_mj.control.trajectory import DesiredState
from multilift_mj.env.layers import (
    CABLE_FORCES,
    HELICOPTER_COMMANDS,
    LAYERS,
    WRENCH,
    _BottomLayerCapture,
    _MiddleLayerFromAction,
    _TopLayerFromAction,
    action_bounds,
    observation_shapes,
)
from multilift_mj.run import ExitStatus, Observation, Simulation
from multilift_mj.run.step import pack_commands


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

    ``step(n)`` assumes ``mj_step1`` and the hook already ran for the current state (the
    task does that when it forms the observation) and ends with ``mj_step1`` of the
    state reached. MuJoCo warnings do not raise here: the task ends the episode on them.
    """

    _sim: Simulation | None = None
    #: (N,) lowest cable tension at the hook evaluations inside the last step (inf if none).
    substep_min_tension: np.ndarray = np.zeros(0)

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
        t_min = np.full(sim.n, np.inf)
        sim.physics_substeps(lambda t, tension: np.minimum(t_min, tension, out=t_min), n_sub=nstep)
        mujoco.mj_step1(sim.model, sim.data)
        self.substep_min_tension = t_min


# --- the task -------------------------------------------------------------------------------


class _Episode:
    """One episode's Simulation (controllers, wind, noise) on the environment's MjData."""

    def __init__(self, sim: Simulation, layer: str) -> None:
        self.sim = sim
        self.top = sim.payload_ctrl
        self.allocator = sim.allocator
        self.heli = sim.heli_ctrl
        if layer in (WRENCH, CABLE_FORCES):
            self.top_action = _TopLayerFromAction(self.top)
            sim.payload_ctrl = self.top_action
        if layer == CABLE_FORCES:
            self.middle_action = _MiddleLayerFromAction(sim.g, sim.sc.control.tension_max_N)
            sim.allocator = self.middle_action
        if layer == HELICOPTER_COMMANDS:
            self.capture = _BottomLayerCapture(sim.n)
            sim.heli_ctrl = self.capture
        self.step = 0
        self.obs: Observation | None = None
        self.des: DesiredState | None = None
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
        """The project's own controller object for this task's layer, this episode."""
        ep = self._episode()
        return {WRENCH: ep.top, CABLE_FORCES: ep.allocator, HELICOPTER_COMMANDS: ep.heli}[self.layer]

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
        m, d = physics.model.ptr, physics.data.ptr
        self._ep = _Episode(sim, self.layer)
        self.exit_status = ExitStatus.COMPLETED
        self.tension_lost = False
        self.allocation_fallback_steps = 0
        self._held_refs = {}
        mujoco.mj_resetDataKeyframe(m, d, 0)
        sim.wind.reset(sim.init.payload_pos, np.zeros(3))
        mujoco.mj_step1(m, d)
        self._begin_control_step(physics)

    def before_step(self, action: Any, physics: MultiliftPhysics) -> None:
        ep = self._episode()
        a = self._checked_action(action)
        if self.exit_status is not ExitStatus.COMPLETED:
            return  # nothing to control (dm_control resets after the LAST step)
        sim = ep.sim
        if self.layer == HELICOPTER_COMMANDS:
            ctrl = physics.data.ptr.ctrl
            ctrl[sim.idx.servo_act] = a[:, :3] + ep.held_ctrl[sim.idx.servo_act]
            ctrl[sim.idx.thrust_act] = a[:, 3] + ep.held_ctrl[sim.idx.thrust_act]
            return
        if self.layer == WRENCH:
            ep.top_action.wrench_body = a
            ep.top_action.applied = a
        else:
            ep.middle_action.forces = a
            ep.top_action.wrench_body = self._held_refs["wrench_ref"]
            ep.top_action.applied = ep.middle_action.achieved(a)
        out = sim.control(ep.obs, ep.des)
        self.allocation_fallback_steps += not out["alloc"].feasible

    def after_step(self, physics: MultiliftPhysics) -> None:
        ep = self._episode()
        ep.step += 1
        self._begin_control_step(physics)
        rc, st = self.reward_config, self.scenario.stability
        obs, des = ep.obs, ep.des
        e = des.pos - obs.payload.pos
        e_p = math.sqrt(e @ e)
        ea = frames.wrap_angle(des.euler - obs.payload.euler)
        e_a = math.sqrt(ea @ ea)
        e_p = st.max_pos_err_m if not e_p <= st.max_pos_err_m else e_p  # NaN → the threshold
        att_max = math.radians(st.max_att_err_deg)
        e_a = att_max if not e_a <= att_max else e_a
        slack = 0
        if obs.t > st.tension_loss_after_s:
            lowest = np.minimum(physics.substep_min_tension, obs.tension)
            slack = int(np.count_nonzero(~(lowest > 0.0)))
            self.tension_lost |= slack > 0
        r = -self.dt * (e_p / rc.pos_scale_m + e_a / rc.att_scale_rad + rc.slack_penalty * slack)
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
        """What Simulation.run does between mj_step1 and the control, plus the upper layers."""
        ep = self._ep
        sim = ep.sim
        d = physics.data.ptr
        obs, wind = sim.prepare_control_step()  # the same code path as Simulation.run
        des = sim.trajectory.sample(obs.t)
        ep.obs, ep.des = obs, des
        self.exit_status = sim.check(obs, des)
        refs = self._held_refs
        if self.exit_status is ExitStatus.COMPLETED:
            frame = sim.allocation_frame(des, obs)
            if self.layer == HELICOPTER_COMMANDS:
                out = sim.control(obs, des)
                self.allocation_fallback_steps += not out["alloc"].feasible
                ep.held_ctrl = d.ctrl.copy()  # the step's command noise (module docstring)
                ref = out["ref"]
                refs = {
                    "wrench_ref": out["cmd"].wrench_body,
                    "cable_force_ref": out["alloc"].forces_body,
                    "heli_pos_ref": ref.pos,
                    "heli_vel_ref": ref.vel,
                    "heli_acc_ref": ref.acc,
                    **ep.capture.inputs,
                }
            else:
                cmd = ep.top.update(des, obs.payload, frame if self._desired_frame else None)
                refs = {"wrench_ref": cmd.wrench_body}
            refs["wrench_frame"] = frame
            self._held_refs = refs
        self._observation = self._observation_dict(sim, obs, des, wind, refs)

    def _observation_dict(self, sim: Simulation, obs: Observation, des: DesiredState, wind: np.ndarray, refs: Mapping[str, np.ndarray]) -> collections.OrderedDict[str, np.ndarray]:
        p = obs.payload
        values = {
            "payload_pos": p.pos,
            "payload_vel": p.vel,
            "payload_euler": p.euler,
            "payload_omega": p.omega,
            "payload_pos_des": des.pos,
            "payload_vel_des": des.vel,
            "payload_acc_des": des.acc,
            "payload_euler_des": des.euler,
            "payload_euler_rate_des": des.euler_rate,
            "payload_euler_acc_des": des.euler_acc,
            "heli_pos": obs.heli_pos,
            "heli_vel": obs.heli_vel,
            "heli_air_vel": obs.heli_vel - sim.hook_wind_heli_ned,
            "cable_tension": obs.tension,
            "cable_direction": sim.hook.direction_ned,
            "wind": wind,
            **refs,
        }
        out: collections.OrderedDict[str, np.ndarray] = collections.OrderedDict()
        for name, shape in self._shapes.items():
            v = values.get(name)
            a = np.zeros(shape) if v is None else np.array(v, dtype=np.float64).reshape(shape)
            if not math.isfinite(float(a.sum())):
                a = np.nan_to_num(a, nan=0.0, posinf=0.0, neginf=0.0)
            out[name] = a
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
    if sc.control.design != "anchored":
        raise ValueError(f"control.design = {sc.control.design!r}: the RL environment flies the 'anchored' design only (so far)")
    seed = sc.sim.seed if seed is None else int(seed)
    if seed < 0:
        raise ValueError(f"seed = {seed}: must be >= 0")
    sim = Simulation(sc, seed)
    physics = MultiliftPhysics(wrapper.MjData(sim.data))
    task = MultiliftTask(sc, layer, seed, reward or RewardConfig(), sim)
    return control.Environment(physics, task, time_limit=sc.sim.duration_s, n_sub_steps=sc.n_substeps)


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
        ctrl = task.project_controller
        if task.layer == CABLE_FORCES:
            return ctrl.allocate(o["wrench_ref"], task.cable_angle_rad).forces_body
        hc = ctrl.update(o["heli_pos_ref"], o["heli_vel_ref"], o["heli_acc_ref"], o["heli_pos"], o["heli_vel"], o["heli_cable_force_ff"], o["heli_air_vel"], o["heli_heading_ref"])
        cmds = pack_commands(hc.psi, hc.theta, hc.phi, hc.thrust)
        return ctrl.lead(cmds) if ctrl.lead is not None else cmds

    return policy
