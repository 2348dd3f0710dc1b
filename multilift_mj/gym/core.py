"""The Gymnasium environment (`multilift_mj.gym` module docstring)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces

from multilift_mj.config import Scenario
from multilift_mj.env import WRENCH, RewardConfig
from multilift_mj.gym.observation import OBSERVATIONS, DictObservation, FeatureObservation
from multilift_mj.gym.residual import RESIDUAL_SCALE, LiveFrames, ResidualStepper, check_seed, scenario_overrides

#: Values of render_mode.
RENDER_MODES = ("rgb_array",)
DEFAULT_SCENARIO = "hover_mc_cable_angle"


class MultiliftEnv(gymnasium.Env):
    """One controller layer of a multilift scenario as a Gymnasium environment.

    scenario: a shipped name, a TOML path or a Scenario; layer: ``wrench`` |
    ``cable_forces`` | ``helicopter_commands``; overrides: dotted scenario keys
    ({"sim.duration_s": 10.0}), also as keywords (``sim__duration_s=10.0`` or
    ``**{"sim.duration_s": 10.0}``); seed: the first episode's when reset() gets none
    (default ``sim.seed``); residual_scale: f of the action scales; observation:
    ``features`` | ``dict``; reward: `multilift_mj.env.RewardConfig`; render_mode: None |
    ``rgb_array``; render_size: (width, height) of a frame; camera: a model camera
    (default the chase camera).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def __init__(
        self,
        scenario: str | Path | Scenario = DEFAULT_SCENARIO,
        layer: str = WRENCH,
        overrides: Mapping[str, Any] | None = None,
        seed: int | None = None,
        residual_scale: float = RESIDUAL_SCALE,
        observation: str = "features",
        reward: RewardConfig | None = None,
        render_mode: str | None = None,
        render_size: Sequence[int] = (640, 480),
        camera: str | int | None = None,
        **more_overrides: Any,
    ) -> None:
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation = {observation!r}: must be one of {', '.join(OBSERVATIONS)}")
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode = {render_mode!r}: must be None or one of {', '.join(RENDER_MODES)}")
        self.stepper = ResidualStepper(scenario, layer, scenario_overrides(overrides, more_overrides), seed, residual_scale, reward)
        st = self.stepper
        self.layer = layer
        self.scenario = st.scenario
        if observation == "features":
            self._observe = FeatureObservation(st.n, layer, st.units, st.scenario.control.tension_max_N)
        else:
            self._observe = DictObservation(st.n, layer, st.size)
        self.observation_space = self._observe.space
        self.action_space = spaces.Box(-1.0, 1.0, (st.size,), np.float32)
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / st.scenario.sim.control_dt_s)}
        self.render_mode = render_mode
        self.render_size = tuple(render_size)
        self.camera = camera
        self._frames = LiveFrames(camera, self.render_size) if render_mode is not None else None

    @property
    def task(self):
        """The dm_env task (`multilift_mj.env.MultiliftTask`): exit status, the Simulation."""
        return self.stepper.task

    @property
    def action_scale(self) -> np.ndarray:
        """Physical units of one action entry (N, N·m, rad), flat, layer order."""
        return self.stepper.scale.copy()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Start an episode: with `seed`, ``multilift run --seed seed``; without, a seed drawn
        from the generator of the last seed given (`residual.EpisodeSeeds`)."""
        seed = check_seed(seed)  # before Gymnasium's own check, which raises a non-ValueError (and takes only a Python int)
        super().reset(seed=seed)
        ts = self.stepper.reset(seed)
        return self._observe(ts.observation, self.stepper.reference), self.stepper.info()

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        st = self.stepper
        ts = st.step(action)
        obs = self._observe(ts.observation, st.reference)
        return obs, float(ts.reward), st.terminated, st.truncated, st.info()

    def render(self) -> np.ndarray | None:
        """rgb_array: the current state from `camera` (default the chase camera), (H, W, 3)
        uint8, cables coloured by tension (`multilift_mj.render.FrameRenderer`, offscreen)."""
        return None if self._frames is None else self._frames.frame(self.stepper)

    def close(self) -> None:
        if self._frames is not None:
            self._frames.close()
        super().close()
