"""Filtered differentiation of a command sequence (shared by the formation-rate
feed-forward and the command-filter lead).

Rates and accelerations of a signal sampled every dt are first differences passed
through a first-order low-pass with time constant tau (exact discretisation,
a = 1 − e^(−dt/tau)); the acceleration is the filtered difference of the filtered
rate. Columns flagged as angles are differenced on the circle.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from multilift_mj.jit import njit


@njit
def _update(x, prev, rate, acc, a, dt, angle_cols):
    n, k = x.shape
    two_pi = 2.0 * math.pi
    for i in range(n):
        for j in range(k):
            dx = x[i, j] - prev[i, j]
            if angle_cols[j]:
                dx = dx - two_pi * math.floor((dx + math.pi) / two_pi)
            new_rate = rate[i, j] + a * (dx / dt - rate[i, j])
            acc[i, j] += a * ((new_rate - rate[i, j]) / dt - acc[i, j])
            rate[i, j] = new_rate
            prev[i, j] = x[i, j]


class DerivativeState(NamedTuple):
    """A FilteredDerivative's arrays and constants for compiled code (`update_state`).
    `on` is False for a stand-in of a derivative that is switched off (zeros)."""

    on: bool
    prev: np.ndarray
    rate: np.ndarray
    acc: np.ndarray
    a: float
    dt: float
    angle: np.ndarray
    started: np.ndarray  # (1,) bool: `prev` holds the first value


@njit
def update_state(x, st):
    """`_update` on a DerivativeState (rates stay zero when `st.on` is False); the first
    value only starts it (rates zero), whichever loop gives it."""
    if not st.on:
        return
    if st.started[0]:
        _update(x, st.prev, st.rate, st.acc, st.a, st.dt, st.angle)
    else:
        st.prev[:, :] = x
        st.started[0] = True


def disabled_state(shape: tuple[int, int]) -> DerivativeState:
    """The DerivativeState of a derivative that is switched off: rates are zero."""
    z = np.zeros(shape)
    return DerivativeState(False, z, z, z, 1.0, 1.0, np.zeros(shape[1], dtype=np.bool_), np.zeros(1, dtype=np.bool_))


class FilteredDerivative:
    """Call with x (N, k) each step; returns (rate, acc) (N, k), zero on the first call."""

    def __init__(self, shape: tuple[int, int], dt: float, tau_s: float, angle_columns: tuple[int, ...] = ()) -> None:
        self.dt = float(dt)
        self.a = 1.0 - math.exp(-dt / tau_s) if tau_s > 0 else 1.0
        self.angle = np.zeros(shape[1], dtype=np.bool_)
        self.angle[list(angle_columns)] = True
        self.prev = np.zeros(shape)
        self.rate = np.zeros(shape)
        self.acc = np.zeros(shape)
        #: (1,) bool: started (`prev` holds the first value).
        self.started = np.zeros(1, dtype=np.bool_)

    def kernel_state(self) -> DerivativeState:
        """The arrays the compiled loop updates in place (`update_state`)."""
        return DerivativeState(True, self.prev, self.rate, self.acc, float(self.a), self.dt, self.angle, self.started)

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        update_state(np.ascontiguousarray(x, dtype=float), self.kernel_state())
        return self.rate, self.acc
