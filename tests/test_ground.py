"""Ground contact and the ground phases (issue 30): the container at rest, the contact
force of a static case, lift-off when the cables' vertical pull exceeds the weight, the
phases of a closed-loop take-up, and (slow) the whole mission from the ground and back."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from multilift_mj import names
from multilift_mj.config import ConfigError, Scenario, load_scenario, sc_to_raw
from multilift_mj.constants import CABLE_TENSION_MAX_N, GRAVITY
from multilift_mj.control import ground_phases as gp
from multilift_mj.physics.contact import CONTACT_GEOM, contact_force, normal_force
from multilift_mj.run.simulation import Simulation

QUIET = {"noise.enabled": False, "wind.turbulence": False}


def _sim(over: dict | None = None, name: str = "transport_4heli_ground") -> Simulation:
    return Simulation(load_scenario(name, over or {}), loop="python")


def _cable_pull(sim: Simulation) -> np.ndarray:
    """Σ of the cable forces on the payload, world (MuJoCo z up), from the tendons' stretch."""
    d, idx = sim.data, sim.idx
    total = np.zeros(3)
    for i in range(sim.n):
        stretch = d.ten_length[idx.cable[i]] - sim.sc.cable.length_m
        u = d.site_xpos[idx.hook_site[i]] - d.site_xpos[idx.attach_site[i]]
        total += sim.k * max(stretch, 0.0) * u / np.linalg.norm(u)
    return total


def _hold_helicopters(sim: Simulation, heli_mj: np.ndarray, steps: int, rise_mps: float = 0.0):
    """Step the physics with the helicopters held kinematically at heli_mj (N, 3) MuJoCo world,
    rising at rise_mps; yields (t, contact normal force, cable pull (3,)) after each step."""
    m, d = sim.model, sim.data
    q = sim.heli_q
    for k in range(steps):
        pos = heli_mj + np.array([0.0, 0.0, rise_mps * d.time])
        for i in range(sim.n):
            d.qpos[q[i]] = pos[i]
            d.qvel[sim.heli_v[i]] = (0.0, 0.0, rise_mps)
        mujoco.mj_step(m, d)
        yield d.time, normal_force(d), _cable_pull(sim)


def test_contact_free_model_is_unchanged_without_ground():
    sim = Simulation(Scenario(), loop="python")
    m = sim.model
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert not np.any(m.geom_contype) and not np.any(m.geom_conaffinity)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, CONTACT_GEOM) == -1
    assert sim.ground is None


def test_scenarios_without_ground_keep_their_config():
    """No `ground` block in a contact-free scenario's resolved sections (summary config, sweep hashes)."""
    sc = load_scenario("transport_4heli")
    assert "ground" not in sc.to_dict() and "ground" not in sc_to_raw(sc)
    assert sc_to_raw(sc, every_key=True)["ground"]["enabled"] is False  # `scenarios show`: every key
    on = sc.replace(**{"ground.enabled": True})
    assert on.ground.enabled and on.to_dict()["ground"]["enabled"] is True


def test_ground_model_collides_only_the_container_with_the_plane():
    sim = _sim(QUIET)
    m = sim.model
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    plane = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, CONTACT_GEOM)
    box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, names.PAYLOAD_GEOM)
    colliding = set(np.flatnonzero(m.geom_contype | m.geom_conaffinity))
    assert colliding == {plane, box}
    assert m.geom_friction[box, 0] == sim.sc.ground.friction
    assert m.geom_solref[box, 0] == 2 * sim.sc.sim.physics_dt_s  # the stiffest MuJoCo allows
    assert Simulation(sim.sc).uses_compiled_loop()  # the compiled step carries the ground phases


def test_touch_sensor_reads_the_contact_rows_normal_force():
    """The ground phases' contact force (MuJoCo's touch sensor, which the compiled step
    reads) equals the sum over the contacts' constraint rows, to round-off, from resting
    on the ground through lift-off (helicopters rising from taut cables at 90 % of the share)."""
    sim = _sim(QUIET)
    st = sim.ground.state
    st.fstate[gp.F_E], st.fstate[gp.F_S] = 0.0, 0.9
    b = {k: np.zeros((sim.n, 3)) for k in "fpvar"}
    gp.phase_references(st, sim.g, np.eye(3), b["f"], b["p"], b["v"], b["a"], b["r"])
    rows = [(c, contact_force(sim.data, sim.model)) for _, c, _ in
            _hold_helicopters(sim, b["p"] * np.array([1.0, -1.0, -1.0]), 800, rise_mps=0.05)]  # fmt: skip
    rows = np.array(rows)
    assert rows[:, 0].max() > 0.1 * sim.ground.weight and rows[-1, 0] == 0.0  # resting, then lifted off
    np.testing.assert_allclose(rows[:, 1], rows[:, 0], rtol=1e-9, atol=1e-6)


SHORT_MISSION = {"trajectory.altitude_m": 20.0, "trajectory.distance_north_m": 100.0, "trajectory.final_yaw_deg": 0.0,
                 "trajectory.hold_s": 5.0, "sim.duration_s": 190.0}  # fmt: skip


BREAK_IN_TAKE_UP = {"faults": [{"t_s": 15.0, "kind": "cable_break", "cable": 1}]}


@pytest.mark.parametrize("over", [{}, {"control.design": "li2014"}, BREAK_IN_TAKE_UP], ids=["anchored", "li2014", "break"])
def test_both_loops_fly_a_ground_mission_bit_for_bit(over):
    """A whole mission from the ground and back (hook-up … release, 100 m at 20 m) in the
    compiled step and in the Python loop: every time series and the summary's ground block
    equal bit for bit (a cable break in take-up aborts the lift in both)."""
    sc = load_scenario("transport_4heli_ground", {**SHORT_MISSION, **over})
    a, b = Simulation(sc, loop="compiled").run(), Simulation(sc, loop="python").run()
    for k in a.timeseries:
        np.testing.assert_array_equal(a.timeseries[k], b.timeseries[k], err_msg=k)
    assert a.summary["ground"] == b.summary["ground"]
    g = a.summary["ground"]
    assert g["final_phase"] == "release"
    if over is BREAK_IN_TAKE_UP:
        assert g["faults"]["detections"][0]["phase"] == "take_up"
    else:
        assert math.isfinite(g["lift_off_time_s"]) and math.isfinite(g["touchdown_time_s"])


def test_ground_section_is_checked():
    with pytest.raises(ConfigError, match="ground.friction"):
        load_scenario("transport_4heli_ground", {"ground.friction": -1.0})
    with pytest.raises(ConfigError, match="ground.enabled"):
        load_scenario("transport_4heli_ground", {"trajectory.kind": "hover"})
    with pytest.raises(ConfigError, match="ground.take_up_climb_mps"):
        load_scenario("transport_4heli_ground", {"ground.take_up_climb_mps": 0.0})
    with pytest.raises(ConfigError, match="unknown key"):
        load_scenario("transport_4heli_ground", {"ground.stiction": 1.0})


def test_container_at_rest_stays_at_rest_with_slack_cables():
    """20 s of hook-up in the scenario's own wind, turbulence and command noise: the
    container does not move, every cable stays slack, the stability code is 0."""
    sim = _sim({"sim.duration_s": 20.0, "ground.hookup_s": 30.0})
    r = sim.run()
    ts = r.timeseries
    drift = np.linalg.norm(ts["payload_pos"][:, :2] - ts["payload_pos"][0, :2], axis=1).max()
    assert drift < 1e-4, drift  # m: friction holds it (the soft contact's creep is below 0.1 mm)
    assert abs(ts["payload_pos"][-1, 2] - ts["payload_pos"][0, 2]) < 1e-4  # settled in the first steps
    assert np.abs(ts["payload_vel"][-50:]).max() < 1e-3
    assert np.all(ts["tension"] == 0.0)  # slack all along
    assert r.summary["stability_code"] == 0.0 and not r.summary["tension_lost"]
    assert set(sim.ground.phase_log[sim.ground.phase_log >= 0]) == {gp.HOOK_UP}
    c = sim.ground.contact_log[10:-1]
    assert np.allclose(c, sim.ground.weight, rtol=2e-3), (c.min(), c.max())  # the ground carries the weight


def _on_slope(slope_deg: float, friction: float, duration_s: float):
    over = {"sim.duration_s": duration_s, "ground.hookup_s": 30.0, "ground.slope_deg": slope_deg, "ground.slope_toward_deg": 90.0,
            "ground.friction": friction, "wind.speed_mps": 0.0, **QUIET}  # fmt: skip
    sim = _sim(over)
    return sim, sim.run().timeseries


def test_slope_within_friction_holds_and_beyond_it_slides_as_coulomb_says():
    """10° with μ = 0.5 (tan 10° = 0.18): at rest, the normal force W·cos 10°. 20° with
    μ = 0.3 (tan 20° = 0.36): the box slides downhill (east) at g(sin θ − μ cos θ), the cables still slack."""
    sim, ts = _on_slope(10.0, 0.5, 5.0)
    assert np.linalg.norm(ts["payload_pos"][-1] - ts["payload_pos"][0]) < 5e-3  # m (the soft contact's creep)
    c = sim.ground.contact_log[10:-1]
    assert np.allclose(c, sim.ground.weight * math.cos(math.radians(10.0)), rtol=2e-3), (c.min(), c.max())
    sim, ts = _on_slope(20.0, 0.3, 1.2)
    k = int(np.searchsorted(ts["t"], 1.0))
    slid = ts["payload_pos"][k] - ts["payload_pos"][0]
    a = GRAVITY * (math.sin(math.radians(20.0)) - 0.3 * math.cos(math.radians(20.0)))
    assert np.linalg.norm(slid) == pytest.approx(0.5 * a * ts["t"][k] ** 2, rel=0.03)
    assert slid[1] > 0.9 * np.linalg.norm(slid)  # east, downhill
    assert np.all(ts["tension"][: k + 1] == 0.0)


def test_contact_force_is_weight_minus_cable_pull_in_a_static_case():
    """Helicopters held still with the cables at half their share: once settled, the
    contact normal force equals W − Σ T_z to the solver's tolerance (1e-6 of the weight)."""
    sim = _sim(QUIET)
    st = sim.ground.state
    st.fstate[gp.F_E], st.fstate[gp.F_S] = 0.0, 0.5
    b = {k: np.zeros((sim.n, 3)) for k in "fpvar"}
    R = np.eye(3)
    gp.phase_references(st, sim.g, R, b["f"], b["p"], b["v"], b["a"], b["r"])
    heli_mj = b["p"] * np.array([1.0, -1.0, -1.0])  # NED → MuJoCo
    weight = sim.mass * GRAVITY
    for t, contact, pull in _hold_helicopters(sim, heli_mj, 600):  # 3 s: settled (critically damped contact)
        pass
    mujoco.mj_forward(sim.model, sim.data)
    contact, pull = normal_force(sim.data), _cable_pull(sim)
    assert 0.4 * weight < pull[2] < 0.6 * weight
    assert contact == pytest.approx(weight - pull[2], rel=1e-6, abs=1e-6 * weight)
    assert abs(pull[0]) < 1e-3 * weight and abs(pull[1]) < 1e-3 * weight  # symmetric: no slide


def test_lift_off_when_the_vertical_pull_exceeds_the_weight():
    """Helicopters rising slowly (2 cm/s) from taut cables at 90 % of the share: the contact
    force reaches 0 in the physics step where Σ T_z reaches the weight (within 0.5 %)."""
    sim = _sim(QUIET)
    st = sim.ground.state
    st.fstate[gp.F_E], st.fstate[gp.F_S] = 0.0, 0.9
    b = {k: np.zeros((sim.n, 3)) for k in "fpvar"}
    gp.phase_references(st, sim.g, np.eye(3), b["f"], b["p"], b["v"], b["a"], b["r"])
    heli_mj = b["p"] * np.array([1.0, -1.0, -1.0])
    weight = sim.mass * GRAVITY
    rows = list(_hold_helicopters(sim, heli_mj, 1600, rise_mps=0.02))
    t = np.array([r[0] for r in rows])
    contact = np.array([r[1] for r in rows])
    tz = np.array([r[2][2] for r in rows])
    settle = 100  # 0.5 s: placed just touching, the container first settles into the contact
    assert np.all(contact[settle : settle + 100] > 0.5 * weight * 0.05)
    k_lift = settle + int(np.flatnonzero(contact[settle:] <= 0.0)[0])  # lift-off: no contact force
    k_w = settle + int(np.flatnonzero(tz[settle:] >= weight)[0])  # Σ T_z ≥ W
    assert t[k_lift] > 1.0  # not at the start
    assert abs(t[k_lift] - t[k_w]) < 0.1, (t[k_lift], t[k_w])
    assert tz[k_lift] == pytest.approx(weight, rel=5e-3)
    assert np.all(contact[settle : k_lift - 20] > 0)  # on the ground before


def test_closed_loop_take_up_and_lift_off():
    """The controller's take-up: slack hook-up, take-up to the share at the ramp rate (no
    cable above its share by more than 10 %), lift-off, the profile's climb under way."""
    sim = _sim({"sim.duration_s": 40.0})
    r = sim.run()
    g = r.summary["ground"]
    assert r.summary["stability_code"] == 0.0, r.summary["stability_reason"]
    assert list(g["phases"]) == ["hook_up", "take_up", "lift_off", "profile"]
    share = float(sim.ground.state.share_norm.max())
    assert g["phases"]["take_up"]["peak_tension_N"] < 1.1 * share
    assert g["phases"]["hook_up"]["peak_tension_N"] == 0.0
    assert not r.summary["capacity_exceeded"]
    t_ramp_end = sim.trajectory.t_profile
    assert t_ramp_end - 0.1 < g["lift_off_time_s"] < t_ramp_end + 10.0
    assert g["slide_before_lift_off_m"] < 0.1
    assert r.timeseries["payload_pos"][-1, 2] < sim.trajectory.rest_pos[2] - 2.0  # climbing


def test_closed_loop_lift_off_when_the_cables_vertical_pull_reaches_the_weight():
    """The controller's take-up (wind, turbulence, noise): the lift-off the phases detect (the
    contact force below 1 % of the weight) comes within 0.1 s of the first sample where the
    recorded tensions' vertical parts sum to the weight (measured: 21.62 vs 21.68 s)."""
    sim = _sim({"sim.duration_s": 30.0})
    r = sim.run()
    ts, t_lift = r.timeseries, r.summary["ground"]["lift_off_time_s"]
    m, d, idx = sim.model, mujoco.MjData(sim.model), sim.idx
    tz = np.zeros(ts["t"].size)
    for k in range(ts["t"].size):
        d.qpos[:] = ts["qpos"][k]
        mujoco.mj_kinematics(m, d)
        for i in range(sim.n):
            u = d.site_xpos[idx.hook_site[i]] - d.site_xpos[idx.attach_site[i]]
            tz[k] += ts["tension"][k, i] * u[2] / np.linalg.norm(u)
    t_w = ts["t"][np.flatnonzero(tz >= sim.mass * GRAVITY)[0]]
    assert t_w > 15.0  # during the tension ramp, not at the snatch of the taut cables
    assert abs(t_lift - t_w) < 0.1, (t_lift, t_w)


def _take_up_peak(over: dict) -> tuple[float, float]:
    """(peak tension through take-up, lift-off and the first seconds of the climb, N; the share, N)."""
    sim = _sim({"sim.duration_s": 25.0, **QUIET, **over})
    phases = sim.run().summary["ground"]["phases"]
    peak = max(phases[n]["peak_tension_N"] for n in ("take_up", "lift_off", "profile") if n in phases)
    return peak, float(sim.ground.state.share_norm.max())


def test_take_up_ramp_lowers_the_snatch_load():
    """Take-up at 1 m/s with the tension ramp (0.1 of the share per s) against the same
    take-up without it: the climb going on through taut, the tension rising as fast as a
    1 m/s climb stretches the cable (ṡ = v·k/|F|). Measured: 1.01 vs 1.29 of the share."""
    climb = {"ground.take_up_climb_mps": 1.0}
    ramped, share = _take_up_peak(climb)
    k = _sim(QUIET).k
    through, _ = _take_up_peak({**climb, "ground.take_up_rate_per_s": 1.0 * k / share})
    assert ramped < 1.05 * share and ramped < CABLE_TENSION_MAX_N
    assert through > 1.2 * share and through > 1.2 * ramped


def test_ground_scenarios_last_the_whole_mission():
    from multilift_mj.run.ground import mission_duration

    for name in ("transport_4heli_ground", "pickup_6heli"):
        sc = load_scenario(name)
        assert mission_duration(sc) < sc.sim.duration_s < mission_duration(sc) + 15.0, name


def _mission_checks(s: dict) -> dict:
    """The done-when of a mission from the ground and back; returns the ground block."""
    g = s["ground"]
    assert s["stability_code"] == 0.0, s["stability_reason"]
    lift = max(g["phases"][n]["peak_tension_N"] for n in ("take_up", "lift_off"))
    assert lift < CABLE_TENSION_MAX_N  # lift-off without any cable above capacity
    assert g["final_phase"] == "release" and g["slack_after_release"]
    assert g["touchdown_speed_mps"] < 0.5
    assert g["resting_distance_from_target_m"] < 2.0
    assert max(abs(x) for x in g["touchdown_roll_pitch_deg"]) < 5.0
    assert math.isfinite(g["lift_off_time_s"])
    assert all(p["separation_violation_m"] == 0.0 for p in g["phases"].values())
    return g


@pytest.mark.slow
@pytest.mark.parametrize("name", ["transport_4heli_ground", "pickup_6heli"])
def test_mission_from_the_ground_and_back(name):
    """Anchored: lift-off without a cable above capacity (nor anywhere later), touchdown
    below 0.5 m/s, resting within 2 m of the target, every cable slack after release."""
    s = _sim(name=name).run().summary
    _mission_checks(s)
    assert not s["capacity_exceeded"] and s["max_tension_N"] < CABLE_TENSION_MAX_N


@pytest.mark.slow
def test_transport_4heli_ground_mission_li2014():
    """li2014 meets the same criteria; one cable peaks 0.3 % over capacity in the final
    creep (the opposite pairs' tension split at yaw 45°, docs/scenarios.md)."""
    s = _sim({"control.design": "li2014"}).run().summary
    g = _mission_checks(s)
    assert s["max_tension_N"] < 1.01 * CABLE_TENSION_MAX_N
    assert g["phases"]["descent"]["peak_tension_N"] == pytest.approx(s["max_tension_N"])


def test_ground_run_folder_has_the_take_up_plot(tmp_path):
    """`multilift run`'s folder of a ground run: summary's ground block and ground_phases.png."""
    from multilift_mj import plots
    from multilift_mj import storage as io
    from multilift_mj.run import run_scenario

    io.write_run(tmp_path, run_scenario(load_scenario("transport_4heli_ground", {"sim.duration_s": 25.0, **QUIET})))
    paths = plots.plot_run(tmp_path)
    png = tmp_path / "plots" / "ground_phases.png"
    assert png in paths and png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000


def test_video_scale_cues():
    """Pads at the start and the destination, a mark every 500 m of the 3225 m route, the
    trail so far, the drop line and the shadow: appended to the frame's scene only."""
    from multilift_mj.render_cues import ScaleCues

    m = mujoco.MjModel.from_xml_string("<mujoco/>")
    scene = mujoco.MjvScene(m, maxgeom=1000)
    path = np.column_stack([np.linspace(0.0, 3225.0, 50), np.zeros(50), np.full(50, -250.0)])
    cues = ScaleCues(path, np.array([3225.0, 0.0, -250.0]))
    assert [label for _, label in cues.marks] == ["500 m", "1000 m", "1500 m", "2000 m", "2500 m", "3000 m"]
    cues.add(scene, 10)
    kinds = [int(scene.geoms[i].type) for i in range(scene.ngeom)]
    assert kinds.count(int(mujoco.mjtGeom.mjGEOM_LINE)) == 10 + 1  # trail segments, drop line
    assert kinds.count(int(mujoco.mjtGeom.mjGEOM_CYLINDER)) == 3  # two pads, the shadow
    drop = scene.geoms[scene.ngeom - 2]
    assert drop.pos[2] == pytest.approx(250.0) and drop.size[2] == pytest.approx(250.0 - 0.05)  # payload to ground
    assert drop.pos[0] == pytest.approx(path[10, 0])


def test_reset_flies_the_ground_phases_again_bit_for_bit():
    sim = _sim({"sim.duration_s": 15.0})
    first = sim.run().timeseries
    again = sim.reset().run().timeseries
    assert sim.ground.phase == gp.TAKE_UP
    assert all(np.array_equal(first[k], again[k], equal_nan=True) for k in first)


# --- faults in the ground phases (issue 30, item 6; run.ground_faults) -----------------------


def _break(t_s: float, kind: str = "cable_break", which: int = 1) -> dict:
    return {"faults": [{"t_s": t_s, "kind": kind, ("cable" if kind == "cable_break" else "helicopter"): which}]}


@pytest.mark.parametrize("kind", ["cable_break", "helicopter_loss"])
def test_fault_during_take_up_a_load_the_rest_cannot_carry_aborts_the_lift(kind):
    """pickup_6heli, cable 1 (or helicopter 1) lost at 15 s in take-up (s ≈ 0.33 of the
    share): the five cables left would need 1.12 × their bound at the fault rule's 1.25
    margin (23.8 kN hover share against 26.7 kN), so the lift is aborted: the tensions
    ramp down from what they were (no snatch: nothing above the peak before the fault),
    the cables slacken, the container stays where it rested, stability code 1 with the
    reason, and the fault's recovery is reported as none."""
    sim = _sim({"sim.duration_s": 40.0, **_break(15.0, kind)}, name="pickup_6heli")
    r = sim.run()
    s, g, ts = r.summary, r.summary["ground"], r.timeseries
    assert s["stability_code"] == 1.0 and s["stability_reason"].startswith("lift aborted at 15.0 s (take_up")
    assert not s["diverged"] and g["faults"]["aborted"] == s["stability_reason"]
    assert g["lift_off_time_s"] is None and g["final_phase"] == "release" and g["slack_after_release"]
    before = ts["t"] < 15.0
    assert ts["tension"][~before].max() <= 1.01 * ts["tension"][before].max() < CABLE_TENSION_MAX_N
    assert ts["tension"][before].max() > 9000.0  # the take-up was under way
    assert np.linalg.norm(ts["payload_pos"] - sim.trajectory.rest_pos, axis=1).max() < 0.01
    assert s["faults"][0]["recovered"] is False and s["recovered"] is False
    assert s["faults"][0]["lift_aborted"] == s["stability_reason"]
    assert g["faults"]["detections"][0]["peak_share_over_bound"] > 1.0


def test_fault_during_take_up_of_a_load_the_rest_can_carry_lifts_off_on_them():
    """pickup_6heli at 6000 kg, cable 1 breaks at 15 s in take-up: the shares are planned
    afresh over the five cables left (the fault rule's trim turned into the resting frame),
    the ramp goes on to them and the container lifts off, no cable above capacity."""
    sim = _sim({"sim.duration_s": 35.0, "payload.mass_kg": 6000.0, **_break(15.0)}, name="pickup_6heli")
    r = sim.run()
    s, g = r.summary, r.summary["ground"]
    assert s["stability_code"] == 0.0, s["stability_reason"]
    assert g["faults"]["aborted"] is None and g["faults"]["detections"][0]["peak_share_over_bound"] <= 1.0
    assert sim.ground.state.share_norm[0] == 0.0 and np.all(sim.ground.state.share_norm[1:] > 0.0)
    assert math.isfinite(g["lift_off_time_s"]) and "profile" in g["phases"]
    assert s["max_tension_N"] < CABLE_TENSION_MAX_N
    assert r.timeseries["payload_pos"][-1, 2] < sim.trajectory.rest_pos[2] - 2.0  # climbing


def test_reset_after_a_ground_fault_flies_it_again_bit_for_bit():
    sim = _sim({"sim.duration_s": 20.0, **_break(12.0)}, name="pickup_6heli")
    first = sim.run().timeseries
    assert sim.ground.abort_reason is not None
    again = sim.reset().run().timeseries
    assert all(np.array_equal(first[k], again[k], equal_nan=True) for k in first)


def test_cable_break_in_the_climb_after_lift_off_five_of_six_carry_it():
    """pickup_6heli (9500 kg, 10 m/s wind, turbulence, noise): cable 1 breaks at 30 s, 8 s
    after lift-off in the climb to 60 m. The five left carry it under the air fault rules
    (29° cable angle, trim −5.6° / 5.6°): back within 1 m and 2° in 2.7 s, no slack; the
    step load overshoots capacity for < 3 s (measured 32.4 kN, 1.22 × capacity, cables 2
    and 6: 1.3 s and 2.8 s above it) and settles within it from 10 s after the break."""
    sim = _sim({"sim.duration_s": 60.0, **_break(30.0)}, name="pickup_6heli")
    r = sim.run()
    s, g = r.summary, r.summary["ground"]
    f = s["faults"][0]
    assert s["stability_code"] == 0.0, s["stability_reason"]
    assert g["lift_off_time_s"] < 30.0 and g["faults"]["detections"][0]["phase"] == "profile"
    assert f["recovered"] is True and f["recovery_time_s"] < 5.0
    assert f["cable_angle_deg_after"] == 29.0 and max(abs(x) for x in f["attitude_trim_deg"]) < 6.0
    assert f["transient_within_capacity"] is False and f["tensions_within_capacity"] is True
    assert s["max_tension_N"] < 1.25 * CABLE_TENSION_MAX_N
    assert max(x for x in f["time_above_capacity_s"] if x is not None) < 3.0
    assert r.timeseries["payload_pos"][-1, 2] < sim.trajectory.rest_pos[2] - 10.0  # still climbing


@pytest.mark.slow
def test_pickup_6heli_mission_with_a_cable_break_in_the_climb():
    """The whole mission on five after cable 1 breaks at 30 s (measured: the speed rule's
    20.6 s delay, touchdown at 0.17 m/s in the trim −3.9° / 3.6°, resting 0.17 m from the
    target, released slack; the only peak above capacity the 32.4 kN transient of the break)."""
    sim = _sim({"sim.duration_s": 310.0, **_break(30.0)}, name="pickup_6heli")
    r = sim.run()
    s, g = r.summary, r.summary["ground"]
    assert s["stability_code"] == 0.0, s["stability_reason"]
    assert g["final_phase"] == "release" and g["slack_after_release"]
    assert g["touchdown_speed_mps"] < 0.5 and g["resting_distance_from_target_m"] < 2.0
    assert max(abs(x) for x in g["touchdown_roll_pitch_deg"]) < 6.0
    after = [n for n in ("descent", "touchdown", "unload") if n in g["phases"]]
    assert len(after) == 3 and all(g["phases"][n]["peak_tension_N"] < CABLE_TENSION_MAX_N for n in after)
    assert s["faults"][0]["tensions_within_capacity"] is True
