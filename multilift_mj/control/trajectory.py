"""Desired payload trajectories: smooth (continuous acceleration) profiles, NED/FRD.

Contract: ``trajectory.sample(t) -> DesiredState`` for any t ≥ 0 (held after the end).

Each rest-to-rest move uses a raised-cosine acceleration pulse
a(τ) = A (1 − cos(2πτ/T_a))/2 over T_a = 2 V/A to reach speed V, a cruise at V and
the mirrored deceleration. Acceleration is continuous (zero at both ends of a
pulse) and its peak is the stated limit A; if the move is too short to reach V the
cruise speed is lowered to sqrt(A·D/2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from multilift_mj.config import TrajectoryConfig
from multilift_mj.jit import njit

#: Yaw angular-acceleration limit for the yaw manoeuvre, rad/s² (project choice).
YAW_ACCEL_RADPS2 = math.radians(0.5)


@dataclass
class DesiredState:
    """Desired payload state: pos/vel/acc (3,) NED SI; euler/euler_rate/euler_acc (3,) rad."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    euler: np.ndarray
    euler_rate: np.ndarray
    euler_acc: np.ndarray


@dataclass(frozen=True)
class SmoothMove:
    """Rest-to-rest scalar move of size `distance` with speed/acceleration limits."""

    distance: float
    v_max: float
    a_max: float
    speed: float = field(init=False)
    t_acc: float = field(init=False)
    duration: float = field(init=False)

    def __post_init__(self) -> None:
        d = abs(self.distance)
        v = min(self.v_max, math.sqrt(self.a_max * d / 2.0)) if d > 0 else 0.0
        t_acc = 2.0 * v / self.a_max if v > 0 else 0.0
        object.__setattr__(self, "speed", v)
        object.__setattr__(self, "t_acc", t_acc)
        object.__setattr__(self, "duration", (d / v + t_acc) if v > 0 else 0.0)

    @property
    def params(self) -> tuple[float, float, float, float, float]:
        """(distance, a_max, speed, t_acc, duration): what :func:`_move_sample` needs."""
        return self.distance, self.a_max, self.speed, self.t_acc, self.duration

    def sample(self, t: float) -> tuple[float, float, float]:
        """(s, ṡ, s̈) at time t after the start; clamped outside [0, duration]."""
        return _move_sample(*self.params, float(t))


@njit
def _pulse(A: float, Ta: float, tau: float) -> tuple[float, float, float]:
    """Distance, speed, acceleration after time tau of an accelerating pulse (unsigned)."""
    w = 2.0 * math.pi / Ta
    acc = 0.5 * A * (1.0 - math.cos(w * tau))
    vel = 0.5 * A * (tau - math.sin(w * tau) / w)
    pos = 0.5 * A * (tau * tau / 2.0 + (math.cos(w * tau) - 1.0) / (w * w))
    return pos, vel, acc


@njit
def _move_sample(distance: float, a_max: float, speed: float, t_acc: float, duration: float, t: float) -> tuple[float, float, float]:
    """SmoothMove.sample on its parameters (compiled; the run loop calls it directly)."""
    if speed == 0.0 or t <= 0.0:
        return 0.0, 0.0, 0.0
    sign = 1.0 if distance >= 0 else -1.0
    d, v, Ta, T = abs(distance), speed, t_acc, duration
    if t >= T:
        return sign * d, 0.0, 0.0
    if t < Ta:
        s, sd, sdd = _pulse(a_max, Ta, t)
    elif t <= T - Ta:
        s0, _, _ = _pulse(a_max, Ta, Ta)
        s, sd, sdd = s0 + v * (t - Ta), v, 0.0
    else:
        s1, sd1, sdd1 = _pulse(a_max, Ta, T - t)
        s, sd, sdd = d - s1, sd1, -sdd1
    return sign * s, sign * sd, sign * sdd


#: `Trajectory.kind` codes of the compiled sampler.
KIND_HOVER, KIND_TRANSPORT = 0, 1


@njit
def sample_into(kind: int, params: np.ndarray, t: float, out: np.ndarray) -> None:
    """The desired state at t into out (6, 3): rows pos, vel, acc, euler, euler_rate,
    euler_acc (the fields of DesiredState). `params` as built by the trajectory classes:
    hover (pos (3), yaw); transport (start (3), yaw0, t_climb, t_cruise, t_yaw, then
    the climb, cruise and yaw moves, 5 numbers each)."""
    out[:] = 0.0
    if kind == KIND_HOVER:
        for j in range(3):
            out[0, j] = params[j]
        out[3, 2] = params[3]
        return
    h, hd, hdd = _move_sample(params[7], params[8], params[9], params[10], params[11], t - params[4])
    x, xd, xdd = _move_sample(params[12], params[13], params[14], params[15], params[16], t - params[5])
    y, yd, ydd = _move_sample(params[17], params[18], params[19], params[20], params[21], t - params[6])
    out[0, 0] = params[0] + x
    out[0, 1] = params[1] + 0.0
    out[0, 2] = params[2] + (-h)
    out[1, 0], out[1, 2] = xd, -hd
    out[2, 0], out[2, 2] = xdd, -hdd
    out[3, 2] = params[3] + y
    out[4, 2] = yd
    out[5, 2] = ydd


def _desired_from(out: np.ndarray) -> DesiredState:
    return DesiredState(out[0].copy(), out[1].copy(), out[2].copy(), out[3].copy(), out[4].copy(), out[5].copy())


class HoverTrajectory:
    """Hold a fixed point and yaw."""

    kind = KIND_HOVER

    def __init__(self, cfg: TrajectoryConfig) -> None:
        self.duration = 0.0
        self.params = np.array([*cfg.start_ned_m, math.radians(cfg.yaw_deg)], dtype=float)
        self._out = np.zeros((6, 3))

    def sample(self, t: float) -> DesiredState:
        sample_into(self.kind, self.params, float(t), self._out)
        return _desired_from(self._out)


class TransportTrajectory:
    """SPEC §4: settle, climb to altitude, fly north, settle, yaw, hold.

    Segments (each separated by ``settle_s`` of hover): climb at ≤ climb_rate to
    ``altitude_m`` (altitude = −D), cruise ``distance_north_m`` north at ≤
    cruise_speed with ≤ accel, yaw to ``final_yaw_deg`` at ≤ yaw_rate, hold ``hold_s``.
    """

    def __init__(self, cfg: TrajectoryConfig) -> None:
        self.start = np.array(cfg.start_ned_m, float)
        self.yaw0 = math.radians(cfg.yaw_deg)
        climb = SmoothMove(cfg.altitude_m - (-self.start[2]), cfg.climb_rate_mps, cfg.accel_mps2)
        cruise = SmoothMove(cfg.distance_north_m, cfg.cruise_speed_mps, cfg.accel_mps2)
        yaw = SmoothMove(math.radians(cfg.final_yaw_deg - cfg.yaw_deg), math.radians(cfg.yaw_rate_dps), YAW_ACCEL_RADPS2)
        s = cfg.settle_s
        self.t_climb = s
        self.t_cruise = self.t_climb + climb.duration + s
        self.t_yaw = self.t_cruise + cruise.duration + s
        self.t_hold = self.t_yaw + yaw.duration
        self.duration = self.t_hold + cfg.hold_s
        self._climb, self._cruise, self._yaw = climb, cruise, yaw
        self.params = np.array([*self.start, self.yaw0, self.t_climb, self.t_cruise, self.t_yaw, *climb.params, *cruise.params, *yaw.params], dtype=float)
        self._out = np.zeros((6, 3))

    kind = KIND_TRANSPORT

    def sample(self, t: float) -> DesiredState:
        sample_into(self.kind, self.params, float(t), self._out)
        return _desired_from(self._out)


def make_trajectory(cfg: TrajectoryConfig) -> HoverTrajectory | TransportTrajectory:
    return TransportTrajectory(cfg) if cfg.kind == "transport" else HoverTrajectory(cfg)
