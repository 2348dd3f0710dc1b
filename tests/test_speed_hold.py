"""The speed rule after a fault (`control.speed_hold`, issue 18): the reference keeps its
path, does not speed up while the team re-forms, returns to its schedule's speed with a
bounded acceleration; a helicopter lost while the transport accelerates is recovered."""

from __future__ import annotations

import numpy as np
import pytest

from multilift_mj.config import load_scenario
from multilift_mj.control import speed_hold as sh
from multilift_mj.control.faulted import TrimmedTrajectory, TrimState
from multilift_mj.control.trajectory import make_trajectory, sample_into
from multilift_mj.physics import native
from multilift_mj.run import Simulation

DT = 0.02


def _transport():
    return make_trajectory(load_scenario("fault_heli_loss_6heli").trajectory)


def _warped(tr, ws, t):
    return TrimmedTrajectory(tr, TrimState.none(), ws).sample(t)


def _tangential_acc(d) -> float:
    s = float(np.linalg.norm(d.vel))
    return float(d.acc @ d.vel) / s if s > sh.MIN_SPEED_MPS else 0.0


def test_warp_holds_the_speed_then_returns_on_the_same_path():
    """A loss at 150 s, mid-acceleration (0.27 m/s² towards 15 m/s): for HOLD_S the
    reference's speed is constant, then it accelerates at ≤ RETURN_ACC_MPS2 until back on
    the schedule's speed; every reference point is on the planned path p(τ), and after the
    warp the reference is the schedule delayed by `delay`."""
    tr = _transport()
    t0 = 150.0
    ws = sh.plan_time_warp(sample_into, tr.kind, tr.params, t0, t0, 1.0, DT)
    assert np.all(ws.sig <= 1.0) and np.all(ws.sig > 0.0) and ws.delay[0] > 5.0
    assert _tangential_acc(tr.sample(t0)) > 0.25  # the profile accelerates here
    n_hold = int(sh.HOLD_S / DT)
    speeds, acc_t = [], []
    for k in range(0, ws.tau.shape[0], 5):
        t = t0 + k * DT
        d = _warped(tr, ws, t)
        on_path = tr.sample(ws.tau[k])
        np.testing.assert_array_equal(d.pos, on_path.pos)  # the path, unchanged
        np.testing.assert_allclose(d.vel, on_path.vel * ws.sig[k], rtol=0, atol=1e-12)
        speeds.append(np.linalg.norm(d.vel))
        acc_t.append(_tangential_acc(d))
    hold = slice(0, n_hold // 5)
    assert np.ptp(speeds[hold]) < 1e-9 and max(np.abs(acc_t[hold])) < 1e-9  # held
    assert max(acc_t) <= sh.RETURN_ACC_MPS2 + 1e-9 and max(acc_t[n_hold // 5 :]) > 0.5 * sh.RETURN_ACC_MPS2
    # after the table: the schedule, delayed (continuous at the seam)
    t_end = t0 + ws.tau.shape[0] * DT
    last = _warped(tr, ws, t_end - DT)
    after = _warped(tr, ws, t_end)
    np.testing.assert_allclose(after.pos, tr.sample(t_end - ws.delay[0]).pos, rtol=0, atol=0)
    assert np.linalg.norm(after.pos - last.pos) < 1.01 * np.linalg.norm(last.vel) * DT + 1e-9
    # the destination is still reached: the end of the profile, delayed
    end = _warped(tr, ws, tr.duration + ws.delay[0])
    np.testing.assert_allclose(end.pos, tr.sample(tr.duration).pos, atol=1e-9)


def test_warp_off_and_in_cruise():
    """Off, the wrapped trajectory samples the scenario's bit for bit; at constant cruise
    speed nothing is held (σ stays 1, no delay)."""
    tr = _transport()
    wrapped = TrimmedTrajectory(tr, TrimState.none())
    for t in (0.0, 150.0, 300.0, 480.0):
        a, b = wrapped.sample(t), tr.sample(t)
        for f in ("pos", "vel", "acc", "euler", "euler_rate", "euler_acc"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    ws = sh.plan_time_warp(sample_into, tr.kind, tr.params, 300.0, 300.0, 1.0, DT)
    assert np.all(ws.sig == 1.0) and abs(ws.delay[0]) < 1e-9


@pytest.mark.slow  # 142 s of a six-helicopter flight: ~22 s on 2 shared cores (make test-slow, CI)
def test_a_helicopter_lost_while_accelerating_is_recovered_by_the_rule(monkeypatch):
    """fault_heli_loss_6heli with the loss at 150 s (in its shipped sweep grid): with the
    rule the five recover (the reference falls 31 s behind its schedule); without it the
    nearly slack cable is swung horizontal and the payload is lost."""
    over = {"faults.1.t_s": 150.0}
    res = Simulation(load_scenario("fault_heli_loss_6heli", over)).run()
    (f,) = res.summary["faults"]
    assert res.summary["stability_code"] == 0.0 and f["recovered"] is True
    assert 20.0 < f["schedule_delay_s"] < 60.0 and f["min_separation_after_respacing_m"] >= 26.0
    from multilift_mj.run.faults import FaultRunner

    monkeypatch.setattr(FaultRunner, "_hold_speed", lambda self, rec: None)
    res = Simulation(load_scenario("fault_heli_loss_6heli", over)).run()
    assert res.summary["stability_code"] == 1.0


@pytest.mark.skipif(not native.AVAILABLE, reason="numba not available")
def test_compiled_and_python_loops_agree_on_a_held_speed():
    from tests.test_compiled_loop import assert_same_run

    over = {"faults.1.t_s": 140.0, "faults.1.kind": "helicopter_loss", "faults.1.helicopter": 3, "sim.duration_s": 142.0}
    a = Simulation(load_scenario("transport_6heli", over), loop="compiled").run()
    b = Simulation(load_scenario("transport_6heli", over), loop="python").run()
    assert a.summary["faults"][0]["schedule_delay_s"] > 1.0
    assert_same_run(a, b)
