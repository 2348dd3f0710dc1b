"""The compiled run loop (run.compiled) against the readable Python loop (run.simulation).

Both perform the same control step with the same compiled kernels on the same state,
so every recorded number must agree to round-off, whichever way a step went: the
unconstrained allocation shortcut, ProxSuite for an active constraint (handed back
to Python mid-step), the noise refills, a failed stability check, an interrupt.
"""

from __future__ import annotations

import numpy as np
import pytest

import multilift_mj.run.compiled as fl
from multilift_mj.config import load_scenario
from multilift_mj.control.allocation.kernels import compiled_allocate
from multilift_mj.physics import native
from multilift_mj.run import ExitStatus, Simulation, StepProbe

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason="numba not available")


def _run(sc, compiled: bool, progress=None):
    sim = Simulation(sc, loop="compiled" if compiled else "python")
    assert sim.uses_compiled_loop() is compiled
    return sim, sim.run(progress)


def _codes(monkeypatch) -> list[int]:
    """Record the compiled kernel's return codes."""
    codes: list[int] = []
    kernel = fl.CompiledLoop._kernel

    def counting(self, step):
        code = kernel(self, step)
        codes.append(code)
        return code

    monkeypatch.setattr(fl.CompiledLoop, "_kernel", counting)
    return codes


def _stopped_runs(sc, t_stop: float) -> list:
    """(compiled, Python) runs whose progress callback requests a stop once t ≥ t_stop."""
    runs = []
    for compiled in (True, False):
        sim = Simulation(sc, loop="compiled" if compiled else "python")

        def progress(t, sim=sim):
            if t >= t_stop:
                sim.stop_requested = True

        runs.append(sim.run(progress))
    return runs


def assert_same_run(a, b, scale_tol: float = 1e-10) -> None:
    """Same keys, lengths, exit status; every array equal to round-off of its magnitude."""
    assert a.status is b.status
    assert a.timeseries.keys() == b.timeseries.keys()
    for key, x in a.timeseries.items():
        y = b.timeseries[key]
        assert x.shape == y.shape, key
        if x.dtype == bool:
            assert np.array_equal(x, y), key
            continue
        scale = max(1.0, float(np.nanmax(np.abs(x)))) if np.isfinite(x).any() else 1.0
        np.testing.assert_allclose(x, y, rtol=0, atol=scale_tol * scale, err_msg=key)
    for key in ("max_tension_N", "min_tension_N", "max_pos_err_m", "max_att_err_deg", "min_separation_m", "stability_code", "allocation_fallback_steps", "sim_time_s"):
        tol = 1e-9 if scale_tol <= 1e-10 else scale_tol
        assert a.summary[key] == pytest.approx(b.summary[key], rel=tol, abs=tol), key


def test_transport_equals_the_python_loop(monkeypatch):
    """40 s of the 4-helicopter transport (climb, noise, turbulence, aero), thinned
    recording: the whole run stays in the kernel but for the chunk returns and refills."""
    codes = _codes(monkeypatch)
    sc = load_scenario("transport_4heli").replace(**{"sim.duration_s": 40.0, "sim.record_every": 3})
    _, fast = _run(sc, True)
    _, slow = _run(sc, False)
    assert_same_run(fast, slow)
    assert fl.CODE_NEED_ALLOC not in codes and fl.CODE_REFILL in codes and codes.count(fl.CODE_CHUNK) == (40 * 50 - 1) // fl.CHUNK_STEPS
    assert fast.summary["stability_code"] == 0.0


def test_active_constraints_go_through_proxsuite(monkeypatch):
    """Separation 44 m on a formation that is ~45 m apart: separation rows bind all the
    run (the plain ring: formation.layout = "auto" would fly two rings 50 m apart). The
    compiled loop answers while ProxSuite's last active set stays certified and hands the
    step to Python (ProxSuite) when the active set changes."""
    codes = _codes(monkeypatch)
    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 20.0, "control.min_separation_m": 44.0, "formation.layout": "ring"})
    _, fast = _run(sc, True)
    _, slow = _run(sc, False)
    assert_same_run(fast, slow)
    assert 0 < codes.count(fl.CODE_NEED_ALLOC) < 100  # of 1000 steps: the rest certified in the kernel
    assert fast.summary["allocation_qp_steps"] == slow.summary["allocation_qp_steps"] == codes.count(fl.CODE_NEED_ALLOC)
    assert fast.summary["stability_code"] == 0.0 and fast.summary["allocation_fallback_steps"] == 0
    assert 43.5 < fast.summary["min_separation_m"] < 44.5


@pytest.mark.parametrize(
    "overrides",
    [
        {"control.formation_reference": "measured", "control.cable_force_feedforward": "commanded"},
        {"control.heli_lead_tau_s": 0.0, "control.formation_rate_tau_s": 0.0, "control.rate_filter_tau_s": 0.0},
        {"noise.enabled": False, "aero.enabled": False, "wind.turbulence": False, "wind.speed_mps": 0.0},
        {"helicopters.wind_on_drag": True, "helicopters.count": 3},
        {"wind.gust_speed_mps": 8.0, "wind.gust_from_deg": 90.0, "wind.gust_start_s": 3.0, "noise.hold_s": 0.1},
        {"control.design": "li2014"},
        {"control.design": "li2014", "helicopters.count": 6, "cable.length_m": 65.0, "payload.mass_kg": 3000.0, "payload.inertia_kgm2": []},
        # per-cable commanded angles (two rings) on a 20 ft ISO container, both designs
        {"helicopters.count": 8, "payload.kind": "iso20", "payload.mass_kg": 8000.0, "payload.inertia_kgm2": [], "cable.diameter_mm": 12.8},
        {"helicopters.count": 8, "payload.kind": "iso20", "payload.mass_kg": 8000.0, "payload.inertia_kgm2": [], "cable.diameter_mm": 12.8,
         "control.design": "li2014", "sim.duration_s": 4.0},
    ],
    ids=["measured-frame", "no-filters", "calm", "gusty-drag-N3", "step-gust-held-noise", "li2014", "li2014-N6", "two-rings-iso20", "li2014-two-rings-iso20"],
)
def test_options_equal_the_python_loop(overrides):
    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 8.0, **overrides})
    _, fast = _run(sc, True)
    _, slow = _run(sc, False)
    assert_same_run(fast, slow)


def test_failed_check_and_interrupt_match():
    """A tight position threshold fails mid-run (final sample from the kernel's
    observation); an interrupt requested from the progress callback ends the run at
    the next chunk boundary, the same step in both loops."""
    sc = load_scenario("transport_4heli").replace(**{"sim.duration_s": 60.0, "stability.max_pos_err_m": 0.02})
    _, fast = _run(sc, True)
    _, slow = _run(sc, False)
    assert fast.status is ExitStatus.POSITION_ERROR
    assert_same_run(fast, slow)

    runs = _stopped_runs(load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 30.0}), 9.99)
    assert runs[0].status is ExitStatus.INTERRUPTED
    assert runs[0].summary["sim_time_s"] == pytest.approx(10.0, abs=0.03)
    assert_same_run(*runs)


def test_probe_uses_the_python_loop_and_sees_every_step():
    """A StepProbe (analyze moment-response, the bench's per-call timings) must see every
    call, so it implies the Python loop; the command it returns replaces the top layer's."""
    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 1.0})
    assert Simulation(sc).uses_compiled_loop()
    calls, timings = [], []

    def top(sim, obs, des, cmd):
        calls.append(obs.t)
        cmd.wrench_body[5] += 100.0  # a yaw moment probe: must reach the allocation
        return cmd

    def allocation(sim, wrench, res, seconds):
        timings.append((wrench[5], seconds))

    sim = Simulation(sc, probe=StepProbe(top=top, allocation=allocation))
    assert not sim.uses_compiled_loop()
    res = sim.run()
    assert len(calls) == 50 and len(timings) == 50
    assert all(s > 0 for _, s in timings)
    plain = Simulation(sc, loop="python").run()
    # The probe's command is what the allocator was asked for and what was recorded.
    np.testing.assert_array_equal([w for w, _ in timings], res.timeseries["wrench_cmd"][:-1, 5])
    assert res.timeseries["wrench_cmd"][0, 5] - plain.timeseries["wrench_cmd"][0, 5] == pytest.approx(100.0, abs=1e-9)
    with pytest.raises(ValueError, match="Python loop"):
        Simulation(sc, loop="compiled", probe=StepProbe(top=top))
    with pytest.raises(ValueError, match="loop"):
        Simulation(sc, loop="fast")


def test_stop_request_is_seen_when_python_answers_every_step():
    """T_min 6000 N leaves no feasible allocation: a fallback (Python) on every step, so
    the kernel never reaches a chunk boundary on its own; the stop must still land on
    the same step as in the Python loop."""
    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 30.0, "control.tension_min_N": 6000.0})
    runs = _stopped_runs(sc, 4.99)
    assert runs[0].status is ExitStatus.INTERRUPTED
    assert runs[0].summary["sim_time_s"] == pytest.approx(5.0, abs=0.03)
    assert runs[0].summary["allocation_fallback_steps"] == runs[1].summary["allocation_fallback_steps"] > 200
    # Every step uses ProxSuite's least-squares fallback, which two allocator instances
    # repeat only to ~1e-7 of T_max (allocation.py, least_squares_eps_abs): the runs agree
    # to that, not to the last bit.
    assert_same_run(*runs, scale_tol=1e-6)


@pytest.mark.parametrize("duration", [5.02, 8.0])
def test_mujoco_reset_mid_run_matches(duration):
    """A helicopter kicked to 1e7 m/s at t = 5 s: MuJoCo resets the data (time too) and
    warns; both loops end with MUJOCO_WARNING and the same record, whether or not the
    kernel returns right after (the last step at 5.02 s)."""
    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": duration})
    runs = []
    for compiled in (True, False):
        sim = Simulation(sc, loop="compiled" if compiled else "python")
        kicked = []

        def progress(t, sim=sim, kicked=kicked):
            if t >= 4.99 and not kicked:
                sim.data.qvel[sim.idx.heli_qvel[0]] = 1e7
                kicked.append(t)

        runs.append(sim.run(progress))
    assert runs[0].status is ExitStatus.MUJOCO_WARNING
    assert_same_run(*runs)


def test_compiled_loop_guards(monkeypatch):
    import multilift_mj.jit as jit
    from multilift_mj.control.allocation import CableForceAllocator
    from multilift_mj.geometry import attachment_points

    # The disk cache is keyed on every source file: an edit in any module the loop
    # compiles in gives a fresh cache, never a stale loop.
    assert jit.CACHE_DIR.name == f"numba-{jit._source_hash()}"
    assert str(fl._run_steps._cache._cache_path).startswith(str(jit.CACHE_DIR))
    sc = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 1.0})
    # No MuJoCo C API (another platform's library name): the Python loop, and an error
    # where the compiled loop is asked for explicitly.
    monkeypatch.setattr(fl, "mj_getState", None)
    assert not Simulation(sc).uses_compiled_loop()
    with pytest.raises(RuntimeError, match="mj_getState"):
        Simulation(sc, loop="compiled").uses_compiled_loop()
    monkeypatch.undo()
    # The config key and the explicit options.
    assert Simulation(sc).uses_compiled_loop()
    assert not Simulation(sc.replace(**{"sim.compiled_loop": False})).uses_compiled_loop()
    assert Simulation(sc.replace(**{"sim.compiled_loop": False}), loop="compiled").uses_compiled_loop()
    assert not Simulation(sc, loop="python").uses_compiled_loop()
    # kernel_state of a fresh allocator (no cable angle yet) is safe: nothing to answer.
    fresh = CableForceAllocator(attachment_points(4))
    forces = np.zeros((4, 3))
    assert not compiled_allocate(np.ones(6), fresh.kernel_state(), forces)


def test_time_is_read_through_mujoco_api():
    """mj_getState(mjSTATE_TIME) from compiled code returns d.time (the loop's clock)."""
    sim = Simulation(load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 1.0}))
    sim.data.time = 12.345678901234567
    parts = fl.MjState(np.uint64(sim.model._address), np.uint64(sim.data._address), buf := np.zeros(1), np.uint64(buf.ctypes.data),
                       sim.data.qpos, sim.data.qvel, sim.data.ctrl, sim.data.warning.number, 0, 0, sim.heli_q, sim.heli_v,
                       sim.heli_q, sim.heli_v[:, 0].copy(), 1, 0.02, sim.data.act, sim.data.qacc, sim.rotor_q,
                       sim.thrust_actadr, sim.data.sensordata, -1)  # fmt: skip
    assert fl._mj_time(parts) == 12.345678901234567
