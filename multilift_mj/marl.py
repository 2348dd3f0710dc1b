"""A PettingZoo ``ParallelEnv``: one agent per helicopter, each flying its own helicopter's
bottom layer (needs ``pettingzoo``: the ``dev`` extra, or ``pip install pettingzoo``)::

    from multilift_mj import marl
    env = marl.parallel_env(sim__duration_s=20.0)
    obs, infos = env.reset(seed=3)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)

Agents ``heli_0`` … ``heli_{N-1}`` (N = ``helicopters.count``). The layers above the
bottom one stay the project's — payload PID, cable-force allocation, formation — and
give each helicopter its reference. Agent i's action ``Box(-1, 1, (4,))`` float32 is a
residual on the project's own command for helicopter i (ψ, θ, φ, T), scaled as the
``helicopter_commands`` layer of `multilift_mj.gym.residual` (f·θ_b rad, f·(m_h g +
W/N) N; f = ``residual_scale``): all-zero actions reproduce ``multilift run --seed``
bit for bit. An agent left out of ``actions`` flies the project's command (action 0).

Agent i observes its own state, its cable and its formation reference, a float32 Box of
OBS_SIZE entries (clipped to ±FEATURE_BOUND), NED:

==============  =====  ==============================================================
entries         size   value / unit
==============  =====  ==============================================================
pos_err         3      r_i,ref − r_i / 1 m (its formation reference minus its position)
vel_err         3      v_i,ref − v_i / 1 m/s
acc_ref         3      a_i,ref / g (the reference's acceleration)
air_vel         3      v_i − wind at the helicopter / 10 m/s
tension         1      its cable's tension / ``control.tension_max_N``
cable_dir       3      unit vector payload attachment → helicopter
command_ref     4      the project's command (ψ, θ, φ)/θ_b, T/(m_h g + W/N): the zero action
==============  =====  ==============================================================

Reward: cooperative — every agent gets the team's reward, the dm_env task's
(`multilift_mj.env`: −Δt·(payload position error / 1 m + attitude error / 5° + 10 ×
slack cables), the early-failure charge). All agents terminate together on the stability
check (SPEC §5 code 1) and truncate together at ``sim.duration_s`` or after
``max_cycles`` steps; ``agents`` is then empty. Seeding as `multilift_mj.gym`:
``reset(seed=s)`` is ``multilift run --seed s``, unseeded resets draw from a generator
seeded by the last s.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from multilift_mj.config import Scenario
from multilift_mj.constants import GRAVITY
from multilift_mj.env import HELICOPTER_COMMANDS, RewardConfig
from multilift_mj.gym.observation import FEATURE_BOUND, POS_UNIT_M, VEL_UNIT_MPS, WIND_UNIT_MPS
from multilift_mj.gym.residual import RESIDUAL_SCALE, LiveFrames, ResidualStepper, check_optional_int, scenario_overrides

OBS_SIZE = 20
COMMAND_SIZE = 4


def parallel_env(
    scenario: str | Path | Scenario = "hover_mc_cable_angle",
    overrides: Mapping[str, Any] | None = None,
    seed: int | None = None,
    residual_scale: float = RESIDUAL_SCALE,
    reward: RewardConfig | None = None,
    max_cycles: int | None = None,
    render_mode: str | None = None,
    **more_overrides: Any,
) -> "MultiliftParallelEnv":
    """The ParallelEnv of `scenario` (module docstring); scenario keys as in
    `multilift_mj.gym.MultiliftEnv` (``overrides`` or ``sim__duration_s=…`` keywords)."""
    return MultiliftParallelEnv(scenario, overrides, seed, residual_scale, reward, max_cycles, render_mode, **more_overrides)


class MultiliftParallelEnv(ParallelEnv):
    """One agent per helicopter on the bottom layer (module docstring)."""

    metadata = {"name": "multilift_v0", "render_modes": ["rgb_array"], "render_fps": 50, "is_parallelizable": True}

    def __init__(
        self,
        scenario: str | Path | Scenario = "hover_mc_cable_angle",
        overrides: Mapping[str, Any] | None = None,
        seed: int | None = None,
        residual_scale: float = RESIDUAL_SCALE,
        reward: RewardConfig | None = None,
        max_cycles: int | None = None,
        render_mode: str | None = None,
        **more_overrides: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r}: must be None or 'rgb_array'")
        self.stepper = ResidualStepper(scenario, HELICOPTER_COMMANDS, scenario_overrides(overrides, more_overrides), seed, residual_scale, reward)
        self.max_cycles = max_cycles
        self.render_mode = render_mode
        self._frames = LiveFrames(None, (640, 480)) if render_mode is not None else None
        n = self.stepper.n
        self.possible_agents = [f"heli_{i}" for i in range(n)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.stepper.scenario.sim.control_dt_s)}
        self._obs_space = spaces.Box(-FEATURE_BOUND, FEATURE_BOUND, (OBS_SIZE,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (COMMAND_SIZE,), np.float32)
        self._tension_max = self.stepper.scenario.control.tension_max_N
        self._units = self.stepper.units.reshape(n, COMMAND_SIZE)

    @property
    def max_cycles(self) -> int | None:
        """Steps after which every agent truncates (None: the scenario's duration only)."""
        return self.stepper.max_steps

    @max_cycles.setter
    def max_cycles(self, value: int | None) -> None:
        self.stepper.max_steps = check_optional_int("max_cycles", value, 1)

    @property
    def task(self):
        """The dm_env task underneath (`multilift_mj.env.MultiliftTask`)."""
        return self.stepper.task

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Box:
        self._agent(agent)
        return self._obs_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Box:
        self._agent(agent)
        return self._act_space

    def _agent(self, agent: str) -> int:
        i = self._index.get(agent)
        if i is None:
            raise ValueError(f"agent {agent!r}: not one of {', '.join(self.possible_agents)}")
        return i

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        ts = self.stepper.reset(seed)
        self.agents = list(self.possible_agents)
        return self._observations(ts.observation), self._infos()

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        st = self.stepper
        a = np.zeros((st.n, COMMAND_SIZE))
        for agent, act in actions.items():
            i = self._agent(agent)
            arr = np.asarray(act, dtype=np.float64)
            if arr.shape != (COMMAND_SIZE,):  # never reshaped: a (2, 2) action is a mistake, not four commands
                raise ValueError(f"action of {agent!r}: shape {arr.shape}, expected ({COMMAND_SIZE},)")
            a[i] = arr
        ts = st.step(a.reshape(-1))
        live = self.agents
        reward = float(ts.reward)
        obs = self._observations(ts.observation)
        term, trunc = st.terminated, st.truncated
        out = (obs, dict.fromkeys(live, reward), dict.fromkeys(live, term), dict.fromkeys(live, trunc), self._infos())
        if term or trunc:
            self.agents = []
        return out

    def _observations(self, o: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        ref = self.stepper.reference.reshape(-1, COMMAND_SIZE) / self._units
        x = np.concatenate(
            [
                (o["heli_pos_ref"] - o["heli_pos"]) / POS_UNIT_M,
                (o["heli_vel_ref"] - o["heli_vel"]) / VEL_UNIT_MPS,
                o["heli_acc_ref"] / GRAVITY,
                o["heli_air_vel"] / WIND_UNIT_MPS,
                (o["cable_tension"] / self._tension_max)[:, None],
                o["cable_direction"],
                ref,
            ],
            axis=1,
        )
        x = np.clip(x, -FEATURE_BOUND, FEATURE_BOUND).astype(np.float32)
        return {agent: x[i] for i, agent in enumerate(self.possible_agents) if agent in self.agents}

    def _infos(self) -> dict[str, dict]:
        info = self.stepper.info()
        return {agent: dict(info) for agent in self.agents}

    def render(self) -> np.ndarray | None:
        """rgb_array: the current state from the chase camera, (480, 640, 3) uint8."""
        return None if self._frames is None else self._frames.frame(self.stepper)

    def close(self) -> None:
        if self._frames is not None:
            self._frames.close()
