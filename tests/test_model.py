"""The MuJoCo model: structure, cable law, equilibrium start, committed MJCF not stale."""

import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from multilift_mj import frames, names
from multilift_mj.config import load_scenario
from multilift_mj.constants import HELI_MASS_KG
from multilift_mj.geometry import attachment_points
from multilift_mj.model import model_xml
from multilift_mj.run import Simulation

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ["hover_mc_cable_angle", "hover_mc_stiffness", "transport_4heli", "transport_6heli"]


def calm(name, **extra):
    return load_scenario(name, {"noise.enabled": False, "wind.speed_mps": 0.0, "wind.turbulence": False, **extra})


@pytest.mark.parametrize("name", SCENARIOS)
def test_committed_model_compiles_in_plain_mujoco(name):
    """models/<scenario>.xml compiles with MuJoCo alone: N tendons, dead band [0, L0], k = E·A/L0, no contact."""
    sc = load_scenario(name)
    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / f"{name}.xml"))
    n = sc.helicopters.count
    cables = [i for i in range(m.ntendon) if m.tendon(i).name.startswith("cable_")]
    assert len(cables) == n == m.ntendon
    k = sc.cable.youngs_modulus_mpa * 1e6 * math.pi * (sc.cable.diameter_mm * 1e-3) ** 2 / 4 / sc.cable.length_m
    for i in cables:
        assert np.allclose(m.tendon_lengthspring[i], [0.0, sc.cable.length_m])
        assert m.tendon_stiffness[i] == pytest.approx(k, rel=1e-12)
        assert m.tendon_damping[i] == 0.0
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert m.body(names.PAYLOAD_BODY).mass[0] == pytest.approx(sc.payload.mass_kg)
    assert np.allclose(m.body(names.PAYLOAD_BODY).inertia, sc.payload.inertia())
    for i in range(1, n + 1):
        total = m.body(names.heli_body(i)).mass[0] + m.body(names.rotor_body(i)).mass[0]
        assert total == pytest.approx(HELI_MASS_KG, rel=1e-12)
    # attachment sites at the SPEC points (FRD → FLU)
    for i, g in enumerate(attachment_points(n), start=1):
        assert np.allclose(m.site(names.attach_site(i)).pos, frames.frd_to_flu(g))


def test_written_xml_reproduces_the_compiled_model_exactly():
    sim = Simulation(load_scenario("transport_4heli"))
    m1 = sim.model
    m2 = mujoco.MjModel.from_xml_string(model_xml(sim.spec))
    for field in ("tendon_stiffness", "tendon_lengthspring", "body_mass", "body_inertia", "key_qpos", "key_act", "key_ctrl", "site_pos", "actuator_gainprm", "actuator_biasprm", "actuator_dynprm", "dof_armature"):
        assert np.array_equal(getattr(m1, field), getattr(m2, field)), field
    assert m1.opt.timestep == m2.opt.timestep


def _normalise(xml: str) -> str:
    """Round every number to 8 significant digits: the staleness check must not hinge on the last bit."""
    return re.sub(r"-?\d+\.?\d*(?:e[-+]?\d+)?", lambda mo: f"{float(mo.group()):.8g}", xml)


@pytest.mark.parametrize("name", SCENARIOS)
def test_committed_model_is_not_stale(name):
    committed = (ROOT / "models" / f"{name}.xml").read_text()
    fresh = model_xml(Simulation(load_scenario(name)).spec)
    assert _normalise(committed) == _normalise(fresh), f"models/{name}.xml is stale: run `make models`"


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_simulates_a_second_without_warnings(name):
    sim = Simulation(load_scenario(name, {"sim.duration_s": 1.0}))
    res = sim.run()
    assert res.summary["stability_code"] == 0.0
    assert all(w.number == 0 for w in sim.data.warning)


@pytest.mark.parametrize("name", ["hover_mc_cable_angle", "transport_6heli"])
def test_equilibrium_start_holds_with_constant_controls(name):
    """Cables pre-stretched to carry the weight, helicopters at rest: nothing moves."""
    sim = Simulation(calm(name, **{"aero.enabled": False}))
    m, d = sim.model, sim.data
    q0 = d.qpos.copy()
    mujoco.mj_step(m, d, nstep=int(2.0 / m.opt.timestep))
    assert np.abs(d.qpos - q0).max() < 1e-9
    mujoco.mj_forward(m, d)
    stretch = d.ten_length[sim.idx.cable] - sim.sc.cable.length_m
    assert np.all(stretch > 0)
    # Σ vertical tension components carry the weight
    u = (d.site_xpos[sim.idx.hook_site] - d.site_xpos[sim.idx.attach_site]) / d.ten_length[sim.idx.cable][:, None]
    lift = (sim.k * stretch * u[:, 2]).sum()
    assert lift == pytest.approx(sim.mass * 9.81, rel=1e-9)


def test_cable_never_pushes_and_damping_is_gated():
    """Slack cable: zero force; stretched and extending: k·Δl + c·l̇; stretched and retracting: k·Δl only."""
    sim = Simulation(calm("hover_mc_cable_angle", **{"aero.enabled": False}))
    m, d, idx, hook = sim.model, sim.data, sim.idx, sim.hook
    hook.heli_drag = False  # isolate the cable
    L0, k, c = sim.sc.cable.length_m, sim.k, sim.c
    hq, hv = idx.heli_qpos[0], idx.heli_qvel[0]
    base = d.qpos.copy()
    for shift, vz, expect in [
        (-2.0, 0.0, "slack"),  # heli 1 two metres lower: cable slack
        (-2.0, 3.0, "slack"),  # slack and extending: still nothing
        (0.0, 1.0, "extending"),
        (0.0, -1.0, "retracting"),
    ]:
        d.qpos[:] = base
        d.qvel[:] = 0
        d.qpos[hq + 2] += shift
        d.qvel[hv + 2] = vz
        mujoco.mj_forward(m, d)
        hook(m, d)
        stretch = d.ten_length[idx.cable[0]] - L0
        rate = d.ten_velocity[idx.cable[0]]
        spring = -d.qfrc_spring[hv + 2]  # MuJoCo's own tendon spring on heli 1, along z
        if expect == "slack":
            assert stretch < 0 and hook.tension[0] == 0.0 and spring == 0.0
            assert np.all(d.xfrc_applied[idx.heli_body[0]] == 0.0)
        elif expect == "extending":
            assert rate > 0 and hook.tension[0] == pytest.approx(k * stretch + c * rate)
            # damping pulls the helicopter toward the payload (down: −z in MuJoCo)
            assert d.xfrc_applied[idx.heli_body[0], 2] < 0
        else:
            assert rate < 0 and hook.tension[0] == pytest.approx(k * stretch)
            assert np.all(d.xfrc_applied[idx.heli_body[0], :3] == 0.0)
        assert hook.tension[0] >= 0.0


def test_command_filters_are_the_spec_second_and_first_order_systems():
    """Roll servo: φ̈ + 2ζωφ̇ + ω²(φ − φ_cmd) = 0; thrust: τ Ṫ + T − T_cmd = 0 (exact filter)."""
    sim = Simulation(calm("hover_mc_cable_angle", **{"aero.enabled": False}))
    m, d, idx = sim.model, sim.data, sim.idx
    mujoco.mj_forward(m, d)
    roll_q = idx.rotor_qpos[0] + 2
    roll_v = idx.rotor_qvel[0] + 2
    phi0, dphi = d.qpos[roll_q], 0.1
    d.ctrl[idx.servo_act[0, 2]] = phi0 + dphi
    T0 = d.act[idx.thrust_actadr[0]]
    d.ctrl[idx.thrust_act[0]] = T0 + 1000.0
    mujoco.mj_forward(m, d)
    w, z = 4.0, 0.9
    assert d.qacc[roll_v] == pytest.approx(w * w * dphi, rel=1e-6)
    assert d.act_dot[idx.thrust_actadr[0]] == pytest.approx(1000.0 / 0.25, rel=1e-9)
    d.qvel[roll_v] = 0.2
    mujoco.mj_forward(m, d)
    assert d.qacc[roll_v] == pytest.approx(w * w * dphi - 2 * z * w * 0.2, rel=1e-6)
