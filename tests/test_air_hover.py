"""Air and the whole loop: a hover in a steady wind leans the cables by the angle the drag predicts."""

import math

import numpy as np
import pytest

from multilift_mj import frames
from multilift_mj.config import load_scenario
from multilift_mj.constants import GRAVITY
from multilift_mj.physics.aero import ContainerAero
from multilift_mj.run import Simulation


def test_hover_in_10_mps_wind_leans_into_the_wind_by_the_drag_angle():
    sc = load_scenario("hover_mc_cable_angle", {"wind.speed_mps": 10.0, "wind.turbulence": False, "noise.enabled": False, "sim.duration_s": 40.0})
    sim = Simulation(sc)
    res = sim.run()
    ts = res.timeseries
    assert res.summary["stability_code"] == 0.0
    settled = ts["t"] > 20.0
    # Net force of the cables on the payload (NED) from the measured tensions along
    # the measured cable lines, attachment point → helicopter.
    R = frames.euler_to_dcm(ts["payload_euler"])
    att = ts["payload_pos"][:, None, :] + np.einsum("kij,nj->kni", R, sim.g)
    u = ts["heli_pos"] - att
    u /= np.linalg.norm(u, axis=2, keepdims=True)
    F = (ts["tension"][:, :, None] * u).sum(axis=1)[settled].mean(axis=0)
    # The table's drag on a level container in a 10 m/s wind from the north: the
    # container moves at +10 m/s (north) relative to the air, so the drag points south.
    drag_body, _ = ContainerAero.default().force_moment_body(np.array([10.0, 0.0, 0.0]))
    weight = sc.payload.mass_kg * GRAVITY
    assert drag_body[0] < 0
    lean_expected = math.degrees(math.atan2(-drag_body[0], weight))
    lean = math.degrees(math.atan2(F[0], -F[2]))  # positive: the cables pull north, into the wind
    assert -F[2] == pytest.approx(weight, rel=2e-3)
    assert abs(F[1]) < 1e-3 * weight
    assert lean == pytest.approx(lean_expected, abs=0.02)
    assert lean_expected > 0.5  # 0.66°: a real lean, 30× the tolerance
