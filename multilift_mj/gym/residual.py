"""Normalised residual actions over the dm_env environment (`multilift_mj.env`), the one
stepping code both the Gymnasium and the PettingZoo environments drive.

A normalised action ``a`` ∈ [−1, 1] (flat, layer order below) becomes the physical
command ``c = c_project + s ⊙ a``: ``c_project`` is the project's own controller at the
layer, run on this step's observation (`multilift_mj.env.project_policy`, the episode's
own controller objects, once per control step), and ``s`` the layer's residual scale.
So ``a = 0`` *is* the project's controller: an episode of zero actions reproduces
``multilift run --seed`` bit for bit. The dm_env task then clips ``c`` to its physical
box (`multilift_mj.env` module docstring).

Scales, with ``f`` = ``residual_scale`` (default 0.1), m_p the payload's mass, W = m_p g
its weight, J_k its principal inertias, N helicopters, θ_b = min(2·heli_max_tilt_deg,
85°) the command tilt bound, m_h g the helicopter's weight:

=======================  ===========  ======================================================
layer                    flat shape   scale of each entry
=======================  ===========  ======================================================
``wrench``               (6,)         F_x, F_y, F_z: f·W (N: f g of payload acceleration);
                                      M_k: f·J_k·(1 rad/s²) (N·m: f rad/s² of angular
                                      acceleration); allocation frame
``cable_forces``         (3N,)        f·W/N (N) per component, rows per cable, body frame
``helicopter_commands``  (4N,)        (ψ, θ, φ): f·θ_b (rad); T: f·(m_h g + W/N) (N);
                                      rows per helicopter
=======================  ===========  ======================================================

For the hover (2000 kg, J = (1178, 1690, 1690) kg·m², 4 cables, f = 0.1): ±1962 N and
±118 / 169 / 169 N·m at the wrench layer, ±490 N per cable-force component, ±6° and
±3.16 kN per helicopter command. (The moment unit is an angular acceleration, not the
cables' moment authority N·T_max·|g_i|, which is ~40× larger: a residual that size
destabilises the attitude loop at the first random perturbation.)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from multilift_mj.config import ConfigError, Scenario
from multilift_mj.constants import GRAVITY, HELI_MASS_KG
from multilift_mj.env import CABLE_FORCES, LAYERS, WRENCH, RewardConfig, load, project_policy
from multilift_mj.env.layers import COMMAND_TILT_CAP_DEG, COMMAND_TILT_FACTOR
from multilift_mj.run import ExitStatus

#: Default residual scale f (the table above).
RESIDUAL_SCALE = 0.1
#: The wrench layer's moment unit at f = 1: an angular acceleration of 1 rad/s² (× J_k).
ANGULAR_ACC_UNIT = 1.0
#: Seeds drawn for unseeded episodes lie in [0, SEED_DRAW_MAX).
SEED_DRAW_MAX = 2**31 - 1


class KeywordOverrides(dict):
    """Dotted scenario overrides that remember how each was spelled by the caller
    (``spelling``: dotted key → ``sim__duration_s``), so an error names the keyword."""

    spelling: dict[str, str]


def scenario_overrides(overrides: Mapping[str, Any] | None, extra: Mapping[str, Any]) -> KeywordOverrides:
    """`overrides` plus keyword overrides; ``sim__duration_s`` spells ``sim.duration_s``
    (keyword arguments cannot hold a dot; ``**{"sim.duration_s": 2.0}`` works too)."""
    out = KeywordOverrides(overrides or {})
    out.spelling = {}
    for key, value in extra.items():
        out[key.replace("__", ".")] = value
        out.spelling[key.replace("__", ".")] = key
    return out


def load_with_keywords(
    scenario: str | Path | Scenario, layer: str, overrides: Mapping[str, Any] | None, **kw: Any
):
    """`env.load`, a bad override named as the caller wrote it: ``(keyword sim__duration_s=-2)``
    for a keyword argument, ``(overrides sim.duration_s=-2)`` for the ``overrides`` mapping."""
    spelling = getattr(overrides, "spelling", {})
    try:
        return load(scenario, layer, overrides, where="keyword" if spelling else "overrides", **kw)
    except ConfigError as e:
        text = str(e)
        for dotted, spelled in spelling.items():
            text = text.replace(f" {dotted}=", f" {spelled}=").replace(f", {dotted}=", f", {spelled}=")
        raise ConfigError(text) from None


def check_scale(residual_scale: float) -> float:
    """The residual scale f, finite and > 0 (ValueError naming the value otherwise)."""
    try:
        f = float(residual_scale)
    except (TypeError, ValueError):
        raise ValueError(f"residual_scale = {residual_scale!r}: must be a number > 0") from None
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"residual_scale = {residual_scale!r}: must be finite and > 0")
    return f


def reference_scales(sc: Scenario, layer: str) -> np.ndarray:
    """The unit of each flat action entry at f = 1 (module table), layer order."""
    n = sc.helicopters.count
    weight = sc.payload.mass_kg * GRAVITY
    if layer == WRENCH:
        return np.concatenate([np.full(3, weight), sc.payload.inertia() * ANGULAR_ACC_UNIT])
    if layer == CABLE_FORCES:
        return np.full(3 * n, weight / n)
    tilt = math.radians(min(COMMAND_TILT_FACTOR * sc.control.heli_max_tilt_deg, COMMAND_TILT_CAP_DEG))
    return np.tile([tilt, tilt, tilt, HELI_MASS_KG * GRAVITY + weight / n], n)


def check_optional_int(name: str, value: Any, minimum: int) -> int | None:
    """None or an integer >= minimum, as int (ValueError naming `name` and the value otherwise)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} = {value!r}: must be an integer >= {minimum} or None")
    return int(value)


def check_seed(seed: Any) -> int | None:
    """A reset seed: None, or an integer of any integer type in [0, 2**63) as int (`multilift_mj.seeds`)."""
    from multilift_mj.seeds import check_optional_seed

    return check_optional_seed(seed)


class EpisodeSeeds:
    """Which seed each episode runs with (Gymnasium's convention, made exact).

    ``next(s)`` with an integer: this episode runs with seed s — ``multilift run --seed s``
    — and the generator for later unseeded episodes is reseeded from s. ``next(None)``: a
    seed drawn from that generator (so sub-environments of a vector environment, seeded
    s, s + 1, …, do not replay each other's episodes); before any seed, the first
    unseeded episode runs with `first` (the scenario's ``sim.seed`` unless given).
    """

    def __init__(self, first: int) -> None:
        self.first = int(first)
        self.rng: np.random.Generator | None = None

    def next(self, seed: int | None) -> int:
        seed = check_seed(seed)
        if seed is None and self.rng is None:
            seed = self.first
        if seed is not None:
            self.rng = np.random.default_rng(int(seed))
            return int(seed)
        return int(self.rng.integers(0, SEED_DRAW_MAX))


class ResidualStepper:
    """One layer of the scenario's controller driven by normalised residuals.

    Holds the dm_env environment (`multilift_mj.env.load`) and the project policy at the
    layer; `reset(seed)` / `step(a)` return the dm_env TimeStep, and `reference` the
    flat physical command at zero action for the current observation (zeros once the
    episode has ended). Raises ConfigError / ValueError for a bad scenario, override,
    layer, scale or seed.
    """

    def __init__(
        self,
        scenario: str | Path | Scenario,
        layer: str,
        overrides: Mapping[str, Any] | None,
        seed: int | None,
        residual_scale: float,
        reward: RewardConfig | None,
    ) -> None:
        if layer not in LAYERS:
            raise ValueError(f"layer = {layer!r}: must be one of {', '.join(LAYERS)}")
        f = check_scale(residual_scale)
        #: Steps after which an episode truncates (None: the scenario's duration only).
        self.max_steps: int | None = None
        self.env = load_with_keywords(scenario, layer, overrides, seed=seed, reward=reward)
        self.task = self.env.task
        self.scenario: Scenario = self.task.scenario
        self.layer = layer
        self.n = self.task.n
        self.residual_scale = f
        self.units = reference_scales(self.scenario, layer)
        self.scale = f * self.units
        self.size = self.scale.size
        self._shape = self.env.action_spec().shape
        self._policy = project_policy(self.env)
        self.seeds = EpisodeSeeds(self.task.seed)
        self.timestep = None
        self.reference = np.zeros(self.size)
        self.steps = 0

    def reset(self, seed: int | None) -> Any:
        self.task.seed_next_episode(self.seeds.next(seed))
        self.steps = 0
        return self._took(self.env.reset())

    def step(self, action: np.ndarray) -> Any:
        """`action`: flat (size,) normalised, finite; clipped to [−1, 1] here."""
        if self.timestep is None or self.ended:
            raise RuntimeError("the episode has ended (or not begun): call reset() first")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self.size,):
            raise ValueError(f"{self.layer} action: shape {a.shape}, expected ({self.size},)")
        if not np.isfinite(a).all():
            raise ValueError(f"{self.layer} action: non-finite values {a.tolist()}")
        command = self.reference + self.scale * np.clip(a, -1.0, 1.0)
        self.steps += 1
        return self._took(self.env.step(command.reshape(self._shape)))

    def _took(self, ts: Any) -> Any:
        self.timestep = ts
        if self.ended:
            self.reference = np.zeros(self.size)
        else:
            self.reference = np.asarray(self._policy(ts), dtype=np.float64).reshape(-1)
        return ts

    @property
    def ended(self) -> bool:
        """The episode is over: unstable, at the scenario's duration, or after `max_steps`."""
        return self.timestep.last() or (self.max_steps is not None and self.steps >= self.max_steps)

    @property
    def terminated(self) -> bool:
        """The episode ended unstable (SPEC §5 stability code 1: `task.exit_status`)."""
        return self.task.exit_status is not ExitStatus.COMPLETED

    @property
    def truncated(self) -> bool:
        """The episode reached the scenario's duration (or `max_steps`) stable."""
        return self.timestep is not None and self.ended and not self.terminated

    def info(self) -> dict[str, Any]:
        task = self.task
        return {
            "episode_seed": task.episode_seed,
            "time_s": float(task.simulation.data.time),
            "exit_status": task.exit_status.name,
            "stability_code": task.stability_code,
            "tension_lost": task.tension_lost,
        }



class LiveFrames:
    """Offscreen frames of a stepper's current state: `multilift_mj.render.FrameRenderer`
    (made on first use, remade if the model changes), cables coloured by tension."""

    def __init__(self, camera: str | int | None, size: tuple[int, int]) -> None:
        from multilift_mj.render import check_size

        self.camera = camera
        self.size = check_size(size)
        self._renderer: Any = None

    def frame(self, stepper: ResidualStepper) -> np.ndarray:
        """(H, W, 3) uint8 of the current state."""
        if stepper.timestep is None:
            raise RuntimeError("render() before reset()")
        sim = stepper.task.simulation
        if self._renderer is None or self._renderer.model is not sim.model:
            from multilift_mj.render import FrameRenderer

            self.close()
            self._renderer = FrameRenderer(sim.model, self.camera, self.size)
        return self._renderer.frame(sim.data.qpos.copy(), np.asarray(stepper.timestep.observation["cable_tension"]))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
