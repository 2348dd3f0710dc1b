"""Gymnasium's vector entry point: K copies of a scenario's ``wrench`` layer stepped in one
compiled call (issue 28: the fast path for training).

``MultiliftVectorEnv(num_envs=K, scenario, ...)`` (or ``gymnasium.make_vec("multilift/
Hover-v0", K, vectorization_mode="vector_entry_point")``) holds K `MultiliftEnv` copies
and equals them step by step: the same observations (flat features), rewards,
``terminated``/``truncated`` and seeds (``reset(seed=s)``: copy k flies seed s + k), with
Gymnasium's next-step autoreset (the step after an episode ends returns copy k's reset
observation, reward 0). Copy k is `MultiliftEnv` number k itself for what runs in Python:
its reset, step 0 of each episode (it starts every filter, as ``multilift run``'s step 0),
and every step whose compiled part hands back (`vector_wrench_steps` codes: a ProxSuite
allocation, a fault event, a noise refill, a failed check). Every other step of every copy
runs in one call of `vector_wrench_steps`: the residual action at the wrench layer
(`gym.residual` scales, the dm_env task's action box), the rest of the step begun
(`run.step_parts.run_stages`, middle … physics), the next step's top (its observation),
and the features (`gym.observation.task_features_into`) and the reward
(`env.reward.step_reward`): the same kernels the single environment runs.

Only the ``wrench`` layer and ``observation="features"`` (other layers: SyncVectorEnv of
`MultiliftEnv`). Measured throughput: `multilift bench` (``rl_vector_steps_per_s``).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from multilift_mj.env import WRENCH
from multilift_mj.env.reward import step_reward
from multilift_mj.gym.core import DEFAULT_SCENARIO, MultiliftEnv
from multilift_mj.gym.observation import task_features_into
from multilift_mj.gym.residual import RESIDUAL_SCALE
from multilift_mj.jit import AVAILABLE, njit
from multilift_mj.run import ExitStatus
from multilift_mj.run import step as st
from multilift_mj.run.step_parts import (
    CODE_CHUNK,
    CODE_EVENT,
    CODE_NEED_ALLOC,
    CODE_READY,
    CODE_REFILL,
    CODE_STEPPED,
    I_LAST_CHUNK,
    I_REC_K,
    I_STATUS,
    I_STEP,
    ST_FORMATION,
    ST_MIDDLE,
    ST_PHYSICS,
    ST_TOP,
    run_stages,
)

#: A copy's state between steps: stepped by its own `MultiliftEnv` (reset, step 0, no
#: compiled step), by `vector_wrench_steps`, or ended (reset on the next step).
PYTHON, FAST, ENDED = range(3)
#: `vector_wrench_steps` code of a copy it does not step this time.
SKIP = -1


@njit
def _finite(x: np.ndarray) -> np.ndarray:
    """A copy with NaN and ±inf read as 0 (the dm_env observation's rule)."""
    out = x.copy().reshape(-1)
    for i in range(out.size):
        if not math.isfinite(out[i]):
            out[i] = 0.0
    return out.reshape(x.shape)


@njit
def observe_copy(scr, R, ended, t_max, units, rconst, out):
    """Copy's features into `out` (float32 row) and its reward, from the step's scratch
    (= `MultiliftTask._begin_compiled` + `FeatureObservation` + `after_step`): what the
    controllers read of the payload, the desired state, the wind, the tensions, the
    project's wrench (0 once `ended`) in frame R. Returns (reward, slack cables)."""
    ref = np.zeros(6) if ended else _finite(scr.wrench)
    task_features_into(out, _finite(R), _finite(scr.des[0]), _finite(scr.c_pos), _finite(scr.des[1]), _finite(scr.c_vel),
                       _finite(scr.des[3]), _finite(scr.c_euler), _finite(scr.c_omega), _finite(scr.wind),
                       _finite(scr.tension), t_max, ref, units)  # fmt: skip
    return step_reward(scr.des[0], scr.pos, scr.des[3], scr.euler, scr.t[0], scr.tension, scr.sub_min, rconst)


@njit
def take_action(p, scr, a, scale, lo, hi):
    """The normalised residual `a` (6,) on the project's wrench (`ResidualStepper.step`),
    clipped to the task's box, in place of the top layer's command (`SteppedLoop.finish`)."""
    cmd = np.empty(6)
    for j in range(6):
        ref = scr.wrench[j] if math.isfinite(scr.wrench[j]) else 0.0
        cmd[j] = min(max(ref + scale[j] * min(max(a[j], -1.0), 1.0), lo[j]), hi[j])
    R = st.allocation_frame(p.step.desired_frame, scr.des[3], scr.c_R)
    st.replace_wrench(scr.force, scr.moment, scr.wrench, scr.acc, scr.wdot, cmd, R, p.pid.m, p.pid.J)


@njit
def vector_wrench_steps(holders, actions, codes, ended, scale, lo, hi, units, t_max, rconst, obs, rewards, slack,
                        frames):  # pragma: no cover - compiled
    """One control step of every copy k with codes[k] == 0 (module docstring); codes[k]
    becomes CODE_READY (obs[k], rewards[k], slack[k], frames[k] written) or the code that
    hands copy k back to Python (CODE_NEED_ALLOC after the middle stage; CODE_EVENT,
    CODE_REFILL, CODE_FAILED at the next step's top). `ended[k]`: this step is the
    episode's last (the project's wrench reads 0 in its features)."""
    for k in range(len(holders)):
        if codes[k] != 0:
            continue
        h = holders[k]
        p, scr, ist = h.parts, h.scr, h.istate
        take_action(p, scr, actions[k], scale, lo, hi)
        first, last = ST_MIDDLE, ST_PHYSICS
        while True:  # the step begun (middle … physics), then the next one's top (= SteppedLoop.begin)
            code = run_stages(p, scr, ist, first, last, False)  # one call site: `run_stages` is inlined
            if code == CODE_CHUNK:
                ist[I_LAST_CHUNK] = ist[I_STEP]
            elif code == CODE_STEPPED:
                first, last = ST_TOP, ST_TOP
            else:
                break
        codes[k] = code
        if code == CODE_READY:
            R = st.allocation_frame(p.step.desired_frame, scr.des[3], scr.c_R)
            frames[k] = R
            rewards[k], slack[k] = observe_copy(scr, R, ended[k], t_max, units, rconst, obs[k])


class MultiliftVectorEnv(gymnasium.vector.VectorEnv):
    """K copies of `MultiliftEnv` at the wrench layer, stepped in one compiled call (module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, scenario: Any = DEFAULT_SCENARIO, layer: str = WRENCH,
                 overrides: dict[str, Any] | None = None, seed: int | None = None,
                 residual_scale: float = RESIDUAL_SCALE, reward: Any = None, observation: str = "features",
                 **more_overrides: Any) -> None:  # fmt: skip
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: must be an integer >= 1")
        if layer != WRENCH or observation != "features":
            raise ValueError(f"layer = {layer!r}, observation = {observation!r}: the vector environment steps the "
                             "'wrench' layer with 'features' (others: gymnasium.vector.SyncVectorEnv of MultiliftEnv)")
        self.num_envs = int(num_envs)
        self.envs = [MultiliftEnv(scenario, layer, overrides, seed=seed, residual_scale=residual_scale, reward=reward,
                                  **more_overrides) for _ in range(self.num_envs)]  # fmt: skip
        one = self.envs[0]
        task, stepper = one.task, one.stepper
        self.single_observation_space = one.observation_space
        self.single_action_space = one.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {**one.metadata, **type(self).metadata}
        self.render_mode = None
        K, d = self.num_envs, self.single_observation_space.shape[0]
        self._consts = (stepper.scale.copy(), task._lo.copy(), task._hi.copy(), stepper.units.copy(),
                        float(task.scenario.control.tension_max_N), task._reward_constants)  # fmt: skip
        self._n_steps, self._worst = task.n_steps, task._worst_reward
        self._mode = np.full(K, ENDED, np.int64)
        self._started = False
        self._ep_step = np.zeros(K, np.int64)
        self._lost = np.zeros(K, bool)
        self._terminated = np.zeros(K, bool)
        self._frames = np.zeros((K, 3, 3))
        self._obs = np.zeros((K, d), np.float32)
        self._holders: Any = None
        self._held_objs: list = []
        self._steppers: list = [None] * K  # each copy's SteppedLoop while it is stepped fast
        self._seeds = np.zeros(K, np.int64)
        self._sims = [env.task._sim for env in self.envs]  # one Simulation per copy, kept across episodes

    # --- Gymnasium's VectorEnv ---------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:  # fmt: skip
        """Every copy's next episode: copy k with seed s + k (`seed` an integer), seed[k] (a
        list), or its own next seed (None: `MultiliftEnv.reset`)."""
        if seed is None or isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [None if seed is None else int(seed) + k for k in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: {len(seeds)} seeds for {self.num_envs} environments")
        for k, s in enumerate(seeds):
            self._obs[k] = self._reset_copy(k, s)
        self._started = True
        return self._obs.copy(), self._infos()

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("step() before reset()")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions: shape {a.shape}, expected {self.action_space.shape}")
        if not np.isfinite(a).all():
            raise ValueError("actions: non-finite values")
        K = self.num_envs
        rewards, slack = np.zeros(K), np.zeros(K, np.int64)
        terminated, truncated = np.zeros(K, bool), np.zeros(K, bool)
        fast = self._mode == FAST
        for k in np.flatnonzero(~fast):
            if self._mode[k] == ENDED:  # next-step autoreset
                self._obs[k] = self._reset_copy(k, None)
            else:  # PYTHON: the copy's own step
                o, r, te, tr, _ = self.envs[k].step(a[k])
                self._obs[k], rewards[k], terminated[k], truncated[k] = o, r, te, tr
                self._after_python_step(k, te or tr)
        if fast.any():
            codes = np.where(fast, 0, SKIP)
            ended = self._ep_step + 1 >= self._n_steps
            scale, lo, hi, units, t_max, rconst = self._consts
            vector_wrench_steps(self._held(), a, codes, ended, scale, lo, hi, units, t_max, rconst, self._obs, rewards,
                                slack, self._frames)  # fmt: skip
            ready = codes == CODE_READY
            self._ep_step[ready] += 1  # = after_step (the episode's step count, slack cables, its end)
            self._lost[ready] |= slack[ready] > 0
            truncated[ready] = self._ep_step[ready] >= self._n_steps
            for k in np.flatnonzero(fast & ~ready):
                self._finish_handed_back(k, int(codes[k]), rewards, slack, terminated, truncated)
            self._mode[fast & (terminated | truncated)] = ENDED
        return self._obs.copy(), rewards, terminated, truncated, self._infos()

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    # --- the copies -----------------------------------------------------------------------
    def _reset_copy(self, k: int, seed: int | None) -> np.ndarray:
        o, _ = self.envs[k].reset(seed=seed)
        self._mode[k], self._ep_step[k], self._lost[k], self._terminated[k] = PYTHON, 0, False, False
        self._seeds[k] = self.envs[k].task.episode_seed
        return o

    def _after_python_step(self, k: int, done: bool) -> None:
        """After copy k's own step: ended, or on the compiled step from here on (the
        record's row count then lives in the step's istate until Python steps it again)."""
        task = self.envs[k].task
        self._ep_step[k] = task._ep.step
        self._lost[k] = task.tension_lost
        self._terminated[k] = task.exit_status is not ExitStatus.COMPLETED
        stepper = task._ep.stepper
        if done:
            self._mode[k] = ENDED
        elif stepper is not None and self.envs[k].stepper.max_steps is None:
            self._mode[k] = FAST
            self._steppers[k] = stepper
            stepper.istate[I_REC_K] = stepper.rec.k
            self._frames[k] = task._held_refs["wrench_frame"]

    def _held(self):
        """The copies' holders as a numba typed List (rebuilt when a copy's holder changed:
        a new episode, a fault's new parts); a copy not stepped fast holds a stand-in."""
        helds = [None if self._mode[k] != FAST else self._steppers[k]._held for k in range(self.num_envs)]
        stand_in = next(h for h in helds if h is not None)
        helds = [stand_in if h is None else h for h in helds]
        if len(helds) != len(self._held_objs) or any(a is not b for a, b in zip(helds, self._held_objs)):
            self._held_objs = helds  # kept: an object compared by identity must stay alive
            if AVAILABLE:
                from numba.typed import List

                helds = List(helds)
            self._holders = helds
        return self._holders

    def _finish_handed_back(self, k: int, code: int, rewards, slack, terminated, truncated) -> None:
        """Copy k's step where `vector_wrench_steps` handed it back: finished in Python as
        `SteppedLoop` finishes it, then its end as `MultiliftTask.after_step`."""
        stepper = self._steppers[k]
        stepper.rec.k = int(stepper.istate[I_REC_K])
        status = ExitStatus.COMPLETED
        if code == CODE_NEED_ALLOC:  # = SteppedLoop.finish: ProxSuite, then the rest compiled
            stepper._python_allocation()
            stepper._kernel(ST_FORMATION, ST_PHYSICS)
            status = stepper.begin()
        elif code in (CODE_EVENT, CODE_REFILL):  # = SteppedLoop.begin
            stepper._service(code, stepper.step)
            status = stepper.begin()
        else:  # CODE_FAILED
            status = st.CHECK_STATUS[int(stepper.istate[I_STATUS])]
        stepper = self._steppers[k] = self.envs[k].task._ep.stepper
        self._ep_step[k] += 1
        ended = status is not ExitStatus.COMPLETED or self._ep_step[k] >= self._n_steps
        if status is ExitStatus.COMPLETED:  # the frame of this step (a failed one keeps the last)
            self._frames[k] = st.allocation_frame(stepper.parts.step.desired_frame, stepper.scr.des[3], stepper.scr.c_R)
        _, _, _, units, t_max, rconst = self._consts
        rewards[k], slack[k] = observe_copy(stepper.scr, self._frames[k], ended, t_max, units, rconst, self._obs[k])
        self._lost[k] |= slack[k] > 0
        if status is not ExitStatus.COMPLETED:
            self.envs[k].task.exit_status = status
            rewards[k] += self._worst * max(self._n_steps - self._ep_step[k], 0)
            terminated[k] = self._terminated[k] = True
        elif self._ep_step[k] >= self._n_steps:
            truncated[k] = True

    def _infos(self) -> dict[str, Any]:
        t = np.array([sim.data.time for sim in self._sims])
        code = np.where(self._terminated, 1.0, np.where(self._lost, 0.5, 0.0))
        on = np.ones(self.num_envs, bool)
        return {"episode_seed": self._seeds.copy(), "_episode_seed": on, "time_s": t, "_time_s": on,
                "stability_code": code, "_stability_code": on}  # fmt: skip


def warm_up() -> None:
    """Compile (or load from the disk cache) `vector_wrench_steps` and `observe_copy`: a
    short hover, two copies, a few steps (`multilift compile` runs it)."""
    env = MultiliftVectorEnv(2, DEFAULT_SCENARIO, **{"sim.duration_s": 0.2})
    try:
        env.reset(seed=0)
        for _ in range(4):
            env.step(np.zeros(env.action_space.shape))
        if AVAILABLE:
            stepper = env._steppers[0] if env._mode[0] == FAST else None
            if stepper is not None:
                _, _, _, units, t_max, rconst = env._consts
                observe_copy(stepper.scr, env._frames[0], False, t_max, units, rconst, env._obs[0])
    finally:
        env.close()

