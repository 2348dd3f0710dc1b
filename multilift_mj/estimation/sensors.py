"""The payload's sensors as compiled kernels (issue 29): an IMU and a GNSS receiver; and the
hooks' load cells and hook-angle sensors as the mass estimator reads them (`LoadCells`).

IMU: increments over each control step (as tactical IMUs output them: delta angles and
delta velocities, their native-rate samples summed), in the body frame FRD at the CG::

    Δθ = Log(R_{k-1}ᵀ R_k) + b_g dt + σ_θ n          (rad)
    Δv = R_{k-1}ᵀ (v_k − v_{k-1} − g dt) + b_a dt + σ_v n   (m/s; g = (0, 0, +9.81) NED)

with white noise σ_θ = ARW √dt, σ_v = VRW √dt and biases that walk after each step,
b ← b + σ_rw √dt n. The increments are the exact ones of the simulated motion, so a
noiseless IMU drives the filter's prediction exactly (no coning/sculling error).

GNSS: position, velocity and a dual-antenna heading (yaw) at the antenna, taken at the
CG (no lever arm), every `every` control steps, white noise, delivered `delay` control
steps later; no fix during an outage window. Errors are white (real RTK errors are
time-correlated; stated in docs/estimation.md).

Noise comes from pre-drawn standard normals (one row per control step, drawn from the
run seed's own child sequence), so the kernels hold no random state and the Python
and compiled loops draw the same numbers.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.constants import GRAVITY
from multilift_mj.jit import njit

#: Columns of the GNSS measurement vector: N, E, D (m), vN, vE, vD (m/s), yaw (rad).
GPS_DIM = 7


@njit
def so3_exp(w):
    """Rotation matrix of a rotation vector w (3,) (Rodrigues)."""
    th = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    K = np.zeros((3, 3))
    K[0, 1], K[0, 2], K[1, 0], K[1, 2], K[2, 0], K[2, 1] = -w[2], w[1], w[2], -w[0], -w[1], w[0]
    if th < 1e-9:
        a, b = 1.0 - th * th / 6.0, 0.5 - th * th / 24.0
    else:
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / (th * th)
    return np.eye(3) + a * K + b * (K @ K)


@njit
def so3_log(R):
    """Rotation vector (3,) of a rotation matrix (angle below π)."""
    w = np.empty(3)
    w[0] = 0.5 * (R[2, 1] - R[1, 2])
    w[1] = 0.5 * (R[0, 2] - R[2, 0])
    w[2] = 0.5 * (R[1, 0] - R[0, 1])
    s = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    if s < 1e-12:
        return w
    return w * (math.atan2(s, c) / s)


@njit
def yaw_of(R):
    """3-2-1 yaw ψ (rad) of a rotation FRD→NED."""
    return math.atan2(R[1, 0], R[0, 0])


@njit
def wrap_pi(x):
    return x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))


class SensorState(NamedTuple):
    """The IMU's and GNSS receiver's settings, true biases, last sample and noise draws."""

    dt: float
    noiseless: bool
    gyro_std: float  # rad per increment (white)
    accel_std: float  # m/s per increment (white)
    gyro_rw: float  # rad/s per step (bias walk)
    accel_rw: float  # m/s² per step
    gps_std: np.ndarray  # (7,)
    every: int  # control steps per fix
    delay: int  # control steps of latency
    outage: np.ndarray  # (2,) int: first and last+1 step without fixes (-1, -1: none)
    bias_g: np.ndarray  # (3,) rad/s, the true gyro bias (walks)
    bias_a: np.ndarray  # (3,) m/s²
    prev_vel: np.ndarray  # (3,) the truth at the previous step
    prev_R: np.ndarray  # (3, 3)
    imu_noise: np.ndarray  # (steps, 12): gyro, accel white; gyro, accel walk
    gps_noise: np.ndarray  # (steps, 7)
    ring_z: np.ndarray  # (delay + 1, 7) fixes in flight
    ring_valid: np.ndarray  # (delay + 1,) bool


@njit
def sensors_start(ss, vel, R):
    """Step 0: the truth the first IMU increment starts from; no fix in flight."""
    ss.prev_vel[:] = vel
    ss.prev_R[:, :] = R
    ss.ring_valid[:] = False


@njit
def imu_sample(ss, k, vel, R, dtheta, dv):
    """The IMU's increments over control step k−1 → k (k ≥ 1) into dtheta, dv (3,);
    then the biases walk and the current truth becomes the previous one."""
    dt = ss.dt
    dtheta[:] = so3_log(ss.prev_R.T @ R)
    dvw = np.empty(3)
    for j in range(3):
        dvw[j] = vel[j] - ss.prev_vel[j]
    dvw[2] -= GRAVITY * dt
    dv[:] = ss.prev_R.T @ dvw
    if not ss.noiseless:
        n = ss.imu_noise[k]
        for j in range(3):
            dtheta[j] += ss.bias_g[j] * dt + ss.gyro_std * n[j]
            dv[j] += ss.bias_a[j] * dt + ss.accel_std * n[3 + j]
            ss.bias_g[j] += ss.gyro_rw * n[6 + j]
            ss.bias_a[j] += ss.accel_rw * n[9 + j]
    ss.prev_vel[:] = vel
    ss.prev_R[:, :] = R


@njit
def gps_sample(ss, k, pos, vel, R, z):
    """The fix taken at step k (if due, outside an outage) enters the pipeline; the fix
    taken `delay` steps ago, if any, is written to z (7,). Returns whether one arrived."""
    L = ss.delay + 1
    slot = k % L
    due = k % ss.every == 0 and not (ss.outage[0] <= k < ss.outage[1])
    ss.ring_valid[slot] = due
    if due:
        n = ss.gps_noise[k]
        for j in range(3):
            ss.ring_z[slot, j] = pos[j]
            ss.ring_z[slot, 3 + j] = vel[j]
        ss.ring_z[slot, 6] = yaw_of(R)
        if not ss.noiseless:
            for j in range(GPS_DIM):
                ss.ring_z[slot, j] += ss.gps_std[j] * n[j]
            ss.ring_z[slot, 6] = wrap_pi(ss.ring_z[slot, 6])
    if k < ss.delay:
        return False
    old = (k - ss.delay) % L
    if not ss.ring_valid[old]:
        return False
    z[:] = ss.ring_z[old]
    return True


#: SeedSequence spawn key of the hook load cells' scale errors and (without the `team`
#: filter, which draws its own) their noise: the run seed's fourth child, so the wind,
#: the command noise and the payload's sensors keep their draws.
LOAD_CELL_SPAWN_KEY = (3,)


def load_cell_biases(sensors, seed: int, n: int) -> np.ndarray:
    """(N,) each hook load cell's scale-factor error (a fraction of the reading), drawn once
    from the run seed with 1σ `sensors.load_cell_bias_frac`; zeros when noiseless."""
    if sensors.noiseless or sensors.load_cell_bias_frac == 0.0:
        return np.zeros(n)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=LOAD_CELL_SPAWN_KEY))
    return sensors.load_cell_bias_frac * rng.standard_normal(n)


def sense_cable_force(T: float, u: np.ndarray, n4: np.ndarray, frac: float, dir_std: float, bias: float) -> tuple[float, np.ndarray]:
    """One hook's load cell and hook-angle sensor: (tension, unit direction) read from the
    true tension T and direction u (3,) with the standard normals n4 (4,): the reading
    T (1 + b)(1 + frac n₀), the direction tilted by dir_std across itself (as
    `team.team_sense`)."""
    nd = n4[1:4]
    d = nd - (nd @ u) * u
    v = u + dir_std * d
    return T * (1.0 + bias) * (1.0 + frac * n4[0]), v / math.sqrt(v @ v)


class LoadCells:
    """The hooks' load cells and hook-angle sensors, every control step, for the mass
    estimator where no `team` filter reads them (`estimation.mode = "payload_ins"`): white
    noise (`sensors.load_cell_std_frac` of the reading, `sensors.cable_dir_std_deg` per
    tangent axis) and a scale error per cell (`load_cell_biases`), drawn from the run
    seed's `LOAD_CELL_SPAWN_KEY` child after the biases."""

    def __init__(self, sensors, seed: int, n: int, steps: int) -> None:
        self.noiseless = bool(sensors.noiseless)
        self.frac, self.dir_std = float(sensors.load_cell_std_frac), math.radians(sensors.cable_dir_std_deg)
        self.bias = load_cell_biases(sensors, seed, n)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=LOAD_CELL_SPAWN_KEY))
        rng.standard_normal(n)  # the biases' draws (`load_cell_biases`)
        self.noise = rng.standard_normal((steps, n, 4))

    def forces(self, k: int, force_ned: np.ndarray) -> np.ndarray:
        """(N, 3) the cable forces NED as read at control step k from the true ones (N, 3)
        (the tension their norm); a slack cable reads zero."""
        if self.noiseless:
            return np.asarray(force_ned, dtype=float)
        out = np.zeros(np.shape(force_ned))
        for i, T in enumerate(np.linalg.norm(force_ned, axis=1)):
            if T > 0.0:
                Ts, us = sense_cable_force(float(T), force_ned[i] / T, self.noise[k, i], self.frac, self.dir_std, float(self.bias[i]))
                out[i] = max(Ts, 0.0) * us
        return out
