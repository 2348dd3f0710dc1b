"""MuJoCo vs the hand-written reference dynamics (SPEC §8): thresholds, cable law, independence."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from multilift_mj import validation as val
from multilift_mj.config import load_scenario
from multilift_mj.run import Simulation
from multilift_mj.validation import reference as ref


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    report = val.run_validation(out, quick=True)
    return out, report


def test_report_has_exactly_the_contract_structure(quick_report):
    out, report = quick_report
    on_disk = json.loads((out / "report.json").read_text())
    assert on_disk == json.loads(json.dumps(report))
    assert set(on_disk) == {"derivatives", "trajectories", "energy"}
    assert set(on_disk["derivatives"]) == {"n_states", "max_rel_err"}
    assert isinstance(on_disk["derivatives"]["n_states"], int)
    assert set(on_disk["energy"]) == {"max_rel_drift_mujoco", "max_rel_drift_reference"}
    assert len(on_disk["trajectories"]) >= 2
    for tr in on_disk["trajectories"]:
        assert set(tr) == {"case", "dt", "max_pos_err_m", "max_att_err_deg", "max_tension_rel_err", "observed_order"}
        assert len(tr["dt"]) == len(tr["max_pos_err_m"]) == len(tr["max_att_err_deg"]) == len(tr["max_tension_rel_err"]) >= 3
    for name in ("derivatives.png", "energy.png", *(f"trajectory_{tr['case']}.png" for tr in on_disk["trajectories"])):
        assert (out / name).stat().st_size > 1000, name


def test_derivatives_match_mujoco(quick_report):
    _, report = quick_report
    assert report["derivatives"]["n_states"] >= 100
    assert report["derivatives"]["max_rel_err"] <= val.MAX_DERIVATIVE_REL_ERR


def test_trajectory_errors_shrink_at_the_integrators_order(quick_report):
    _, report = quick_report
    cases = {tr["case"] for tr in report["trajectories"]}
    assert any("open_loop" in c for c in cases) and any("closed_loop" in c for c in cases)
    for tr in report["trajectories"]:
        dts = tr["dt"]
        assert all(b == pytest.approx(a / 2) for a, b in zip(dts, dts[1:])), tr["case"]
        for key in ("max_pos_err_m", "max_att_err_deg", "max_tension_rel_err"):
            e = tr[key]
            assert all(b < a for a, b in zip(e, e[1:])), (tr["case"], key, e)
        assert tr["max_pos_err_m"][-1] < val.MAX_FINEST_POS_ERR_M
        assert tr["observed_order"] >= val.MIN_OBSERVED_ORDER, tr


def test_energy_is_conserved_without_damping_and_air(quick_report):
    _, report = quick_report
    assert report["energy"]["max_rel_drift_mujoco"] <= val.MAX_ENERGY_DRIFT
    assert report["energy"]["max_rel_drift_reference"] <= val.MAX_ENERGY_DRIFT


def test_passive_callback_is_restored(quick_report):
    assert mujoco.get_mjcb_passive() is None


def test_reference_cable_law_never_pushes_and_gates_damping():
    rng = np.random.default_rng(3)
    L0, k, c = 50.0, 9650.0, 5272.0
    length = L0 + rng.uniform(-1.0, 1.0, 10_000)
    rate = rng.uniform(-2.0, 2.0, 10_000)
    T = ref.cable_tension(length, rate, L0, k, c)
    assert np.all(T >= 0.0)
    slack = length <= L0
    assert np.all(T[slack] == 0.0)  # slack: no spring, and no damping even when extending
    taut_in = (length > L0) & (rate <= 0.0)
    assert np.allclose(T[taut_in], k * (length[taut_in] - L0), rtol=0, atol=1e-9)  # retracting: no damping
    taut_out = (length > L0) & (rate > 0.0)
    assert np.allclose(T[taut_out], k * (length[taut_out] - L0) + c * rate[taut_out], rtol=0, atol=1e-9)
    # the only place where the damper could push is a retracting taut cable: it does not
    T_fast_retract = ref.cable_tension(np.array([L0 + 1e-3]), np.array([-10.0]), L0, k, c)
    assert T_fast_retract[0] == pytest.approx(k * 1e-3, rel=1e-9)  # c·l̇ = −52720 N would push


def test_reference_cable_force_pulls_payload_toward_helicopter():
    sc = load_scenario("hover_mc_cable_angle")
    p = ref.ReferenceParams.from_scenario(sc, aero=None, heli_drag=False)
    lay = ref.StateLayout(p.n)
    z = np.zeros((p.n, 3))
    g = p.attachments_body
    up = np.array([0.0, 0.0, -1.0])
    for extra, expect_force in ((0.5, True), (-0.5, False)):
        heli = g + (p.cable_length + extra) * up
        x = lay.pack(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), heli, z, z, z, np.zeros(p.n))
        cs = ref.cable_state(p, x)
        if expect_force:
            assert np.allclose(cs["force"], p.cable_stiffness * 0.5 * up)  # towards the helicopter (up)
        else:
            assert np.all(cs["force"] == 0.0)


def test_derivative_check_can_fail_with_a_changed_reference():
    """A 1 % stiffer cable (or damper) in the reference alone must show up ≫ 1e-6."""
    stiffer = val.check_derivatives(20, seed=1, reference_change=lambda p: p.with_changes(cable_stiffness=1.01 * p.cable_stiffness))
    assert stiffer["max_rel_err"] > 1e-3
    damper = val.check_derivatives(20, seed=1, reference_change=lambda p: p.with_changes(cable_damping=1.01 * p.cable_damping))
    assert damper["max_rel_err"] > 1e-4
    same = val.check_derivatives(20, seed=1)
    assert same["max_rel_err"] <= val.MAX_DERIVATIVE_REL_ERR
    from multilift_mj.physics import native

    # both implementations of the force hook were compared with the reference
    assert same["hook_paths"] == (["native", "python"] if native.AVAILABLE else ["python"])


def test_state_mapping_round_trip():
    sc = load_scenario("hover_mc_cable_angle", {"noise.enabled": False, "wind.turbulence": False})
    sim = Simulation(sc)
    p = ref.ReferenceParams.from_scenario(sc, aero=sim.aero)
    rng = np.random.default_rng(5)
    for _ in range(20):
        x, cmd, _, _ = val._random_state(rng, p)
        val.set_mujoco_state(sim.model, sim.data, sim.idx, x, cmd)
        y = val.mujoco_state(sim.data, sim.idx)
        assert np.allclose(y, x, rtol=0, atol=1e-9)


def test_mujoco_reads_xfrc_applied_written_by_the_passive_callback():
    """The fact the RK4 runs rely on: a force set in mjcb_passive acts in the same evaluation."""
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><option gravity="0 0 0"/><worldbody><body><joint type="slide" axis="1 0 0"/>'
        '<geom size=".1" mass="2"/></body></worldbody></mujoco>'
    )
    d = mujoco.MjData(m)

    def push(_m, dd):
        dd.xfrc_applied[1, 0] = 5.0

    with val.passive_hook(push):
        mujoco.mj_forward(m, d)
    assert d.qacc[0] == pytest.approx(2.5)
    assert mujoco.get_mjcb_passive() is None


def test_rk4_thrust_filter_is_fourth_order_after_prepare():
    """`_prepare_rk4` swaps filterexact (first order under MuJoCo's RK4) for filter."""
    sc = load_scenario("hover_mc_cable_angle", {"noise.enabled": False, "wind.turbulence": False})
    sim = Simulation(sc)
    assert np.all(sim.model.actuator_dyntype[sim.idx.thrust_act] == mujoco.mjtDyn.mjDYN_FILTEREXACT)
    val._prepare_rk4(sim.model, sim.idx, 0.01)
    assert np.all(sim.model.actuator_dyntype[sim.idx.thrust_act] == mujoco.mjtDyn.mjDYN_FILTER)
    assert sim.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4

    xml = (
        '<mujoco><option integrator="RK4" gravity="0 0 0"/><worldbody><body><joint type="slide" axis="1 0 0"/>'
        '<geom size=".1" mass="1"/><site name="s"/></body></worldbody><actuator><general site="s" '
        'gear="1 0 0 0 0 0" dyntype="filter" dynprm="0.25" gainprm="1"/></actuator></mujoco>'
    )
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    errs = []
    for dt in (0.02, 0.01):
        m.opt.timestep = dt
        mujoco.mj_resetData(m, d)
        d.ctrl[0] = 1.0
        for _ in range(int(round(1.0 / dt))):
            mujoco.mj_step(m, d)
        errs.append(abs(d.act[0] - (1.0 - math.exp(-1.0 / 0.25))))
    assert math.log2(errs[0] / errs[1]) > 3.5


def test_reference_rk4_agrees_with_dop853():
    """The two reference integrators agree on a smooth (undamped, no-air) perturbed hover."""
    sc = load_scenario("hover_mc_cable_angle", {"noise.enabled": False, "wind.turbulence": False})
    sim = Simulation(sc)
    p = ref.ReferenceParams.from_scenario(sc, aero=None, heli_drag=False).with_changes(cable_damping=0.0)
    lay = ref.StateLayout(p.n)
    x0 = val._initial_reference_state(sim)
    x0[lay.heli_pos] += np.tile([0.2, -0.1, -0.3], p.n)  # stretch the cables further
    cmd = val._equilibrium_commands(sim)
    cmd[0, 3] *= 1.1
    zero = np.zeros(3)
    x_rk4 = ref.rk4_integrate(p, x0, 1.0, 1e-3, cmd, zero)
    x_dop = ref.dop853_integrate(p, x0, 1.0, cmd, zero, rtol=1e-12, atol=1e-12)
    assert np.min(ref.cable_state(p, x_rk4)["length"]) > p.cable_length  # stayed taut
    assert np.max(np.abs(x_rk4[:3] - x_dop[:3])) < 1e-9
    assert np.max(np.abs(x_rk4[lay.heli_pos] - x_dop[lay.heli_pos])) < 1e-9
