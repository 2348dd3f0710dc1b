"""Observations of the Gymnasium environment: flat task features, or the dm_env dict.

``observation="features"`` (default): a flat float32 ``Box`` of errors and loads in
units that make them O(1) — what a learner (or a linear residual) reads. In order (R =
``wrench_frame``, the allocation frame FRD→NED; N helicopters; ``size`` = the action
size):

=================  ========  =================================================================
name               length    value / unit
=================  ========  =================================================================
pos_err            3         Rᵀ (p_des − p) / 1 m (payload position error, allocation frame)
vel_err            3         Rᵀ (v_des − v) / 1 m/s
att_err            3         wrap(η_des − η) / 5° (Euler-angle error φ, θ, ψ)
omega              3         ω / 0.1 rad/s (payload body rates, FRD)
wind               3         Rᵀ w / 10 m/s (wind at the payload, mean + gust)
tension            N         T_i / ``control.tension_max_N``
reference          size      the project's command at this layer (the zero action's command),
                             divided by the residual unit of each entry (`residual` module
                             table at f = 1: W, J_k·1 rad/s²; W/N; θ_b, m_h g + W/N)
heli_pos_err       3N        (``helicopter_commands`` only) r_i,ref − r_i, NED / 1 m
heli_vel_err       3N        (``helicopter_commands`` only) v_i,ref − v_i, NED / 1 m/s
=================  ========  =================================================================

Entries are clipped to ±FEATURE_BOUND (the box is finite, as Gymnasium's checker asks);
in a stable flight they stay well below it (an error of 25 m ends the episode). The final
observation of an episode has ``reference`` = 0.

``observation="dict"``: the dm_env observation itself (`multilift_mj.env`: physical
units, NED/FRD, float64, one ``Box`` per name) plus ``action_ref`` (size,), the physical
command at zero action, each clipped to ±DICT_BOUND.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
from gymnasium import spaces

from multilift_mj.env import HELICOPTER_COMMANDS, observation_shapes
from multilift_mj.env.reward import wrapped
from multilift_mj.jit import njit

#: Values of MultiliftEnv(observation=...).
OBSERVATIONS = ("features", "dict")
FEATURE_BOUND = 1.0e3
DICT_BOUND = 1.0e9
POS_UNIT_M = 1.0
VEL_UNIT_MPS = 1.0
ATT_UNIT_RAD = math.radians(5.0)
OMEGA_UNIT_RADPS = 0.1
WIND_UNIT_MPS = 10.0


def feature_names(n: int, layer: str, size: int) -> list[str]:
    """Names of the flat features, in order (``pos_err[0]`` …)."""
    blocks = [("pos_err", 3), ("vel_err", 3), ("att_err", 3), ("omega", 3), ("wind", 3), ("tension", n), ("reference", size)]
    if layer == HELICOPTER_COMMANDS:
        blocks += [("heli_pos_err", 3 * n), ("heli_vel_err", 3 * n)]
    return [f"{name}[{k}]" for name, length in blocks for k in range(length)]


@njit
def _put(out: np.ndarray, k: int, x: float) -> int:
    out[k] = min(max(x, -FEATURE_BOUND), FEATURE_BOUND)  # = np.clip, then float32 (out's type)
    return k + 1


@njit
def _rotated(R: np.ndarray, a: np.ndarray, b: np.ndarray, j: int) -> float:
    """(Rᵀ (a − b))_j."""
    x = 0.0
    for m in range(3):
        x += R[m, j] * (a[m] - b[m])
    return x


@njit
def task_features_into(out: np.ndarray, R: np.ndarray, pos_des: np.ndarray, pos: np.ndarray, vel_des: np.ndarray,
                       vel: np.ndarray, euler_des: np.ndarray, euler: np.ndarray, omega: np.ndarray, wind: np.ndarray,
                       tension: np.ndarray, tension_max: float, reference: np.ndarray, units: np.ndarray) -> int:
    """The features every layer has (module table: pos_err … reference) into out[:m],
    clipped to ±FEATURE_BOUND; R = wrench_frame. Returns m. The one definition: the
    Gymnasium environment and the vector environment (`gym.vector`) both call it."""
    zero = np.zeros(3)
    k = 0
    for j in range(3):
        k = _put(out, k, _rotated(R, pos_des, pos, j) / POS_UNIT_M)
    for j in range(3):
        k = _put(out, k, _rotated(R, vel_des, vel, j) / VEL_UNIT_MPS)
    for j in range(3):
        k = _put(out, k, wrapped(euler_des[j] - euler[j]) / ATT_UNIT_RAD)
    for j in range(3):
        k = _put(out, k, omega[j] / OMEGA_UNIT_RADPS)
    for j in range(3):
        k = _put(out, k, _rotated(R, wind, zero, j) / WIND_UNIT_MPS)
    for i in range(tension.shape[0]):
        k = _put(out, k, tension[i] / tension_max)
    for i in range(reference.shape[0]):
        k = _put(out, k, reference[i] / units[i])
    return k


class FeatureObservation:
    """dm_env observation + the zero action's command → the flat float32 features."""

    def __init__(self, n: int, layer: str, units: np.ndarray, tension_max_N: float) -> None:
        self.layer = layer
        self.names = feature_names(n, layer, units.size)
        self.units = units
        self.tension_max_N = tension_max_N
        self.space = spaces.Box(-FEATURE_BOUND, FEATURE_BOUND, (len(self.names),), np.float32)

    def __call__(self, o: Mapping[str, np.ndarray], reference: np.ndarray) -> np.ndarray:
        out = np.empty(len(self.names), np.float32)
        k = task_features_into(out, o["wrench_frame"], o["payload_pos_des"], o["payload_pos"], o["payload_vel_des"],
                               o["payload_vel"], o["payload_euler_des"], o["payload_euler"], o["payload_omega"], o["wind"],
                               o["cable_tension"], float(self.tension_max_N), np.ascontiguousarray(reference, np.float64),
                               self.units)  # fmt: skip
        if self.layer == HELICOPTER_COMMANDS:
            x = np.concatenate([((o["heli_pos_ref"] - o["heli_pos"]) / POS_UNIT_M).ravel(),
                                ((o["heli_vel_ref"] - o["heli_vel"]) / VEL_UNIT_MPS).ravel()])  # fmt: skip
            out[k:] = np.clip(x, -FEATURE_BOUND, FEATURE_BOUND)
        return out


class DictObservation:
    """The dm_env observation (+ ``action_ref``) as a Dict of float64 boxes."""

    def __init__(self, n: int, layer: str, size: int) -> None:
        shapes = {**observation_shapes(n, layer), "action_ref": (size,)}
        self.space = spaces.Dict({k: spaces.Box(-DICT_BOUND, DICT_BOUND, s, np.float64) for k, s in shapes.items()})

    def __call__(self, o: Mapping[str, np.ndarray], reference: np.ndarray) -> dict[str, Any]:
        out = {k: np.clip(np.asarray(v, np.float64), -DICT_BOUND, DICT_BOUND) for k, v in o.items()}
        out["action_ref"] = np.clip(reference, -DICT_BOUND, DICT_BOUND)
        return out
