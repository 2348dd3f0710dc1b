"""Large teams on the study's 50 m cables (issue 22, "Done when"): the layouts keep the
helicopters 26 m apart and the anchored design holds them stable, within capacity (the
li2014 design too on the transport).
The hovers take a few seconds each and run by default; the full transport is slow-marked."""

from __future__ import annotations

import pytest

from multilift_mj.config import load_scenario
from multilift_mj.constants import CABLE_TENSION_MAX_N, MIN_SEPARATION_M
from multilift_mj.run import Simulation


def _fly(name: str, **overrides):
    sim = Simulation(load_scenario(name, overrides))
    return sim, sim.run().summary


@pytest.mark.parametrize("n, layout", [(8, "two_rings"), (12, "optimised"), (16, "optimised")])
def test_hover_on_50m_cables_in_10mps_turbulent_wind_is_stable_and_26m_apart(n, layout):
    sim, s = _fly("hover_12heli", **{"helicopters.count": n, "sim.duration_s": 60.0})
    sc = sim.sc
    assert sc.cable.length_m == 50.0 and sc.wind.speed_mps == 10.0 and sc.wind.turbulence and sc.noise.enabled
    assert sim.layout.kind == layout
    assert s["stability_code"] == 0.0 and s["max_pos_err_m"] < 0.5 and s["max_att_err_deg"] < 3.0
    assert s["min_separation_m"] >= MIN_SEPARATION_M and not s["separation_violated"]
    assert not s["capacity_exceeded"] and s["max_tension_N"] < CABLE_TENSION_MAX_N
    assert s["min_tension_N"] > 1000.0  # every cable taut
    # the layout keeps the separation rows idle: no step needs ProxSuite, none falls back
    assert s["allocation_qp_steps"] == 0 and s["allocation_fallback_steps"] == 0


def test_plain_ring_of_eight_on_50m_needs_the_solver_and_is_lost():
    """The case the layouts fix: eight at 37° on 50 m (23 m apart as a ring) — the
    separation rows bind, the allocator staggers the cables, the payload is lost."""
    _, s = _fly("hover_12heli", **{"helicopters.count": 8, "sim.duration_s": 20.0, "formation.layout": "ring"})
    assert s["allocation_qp_steps"] > 0 and s["stability_code"] == 1.0


@pytest.mark.slow
def test_transport_8heli_is_stable_within_capacity_and_26m_apart():
    sim, s = _fly("transport_8heli")
    assert sim.layout.kind == "two_rings" and s["sim_time_s"] == pytest.approx(520.5)
    assert s["stability_code"] == 0.0 and s["max_pos_err_m"] < 0.5 and s["max_att_err_deg"] < 2.0
    assert not s["capacity_exceeded"] and s["max_tension_N"] < CABLE_TENSION_MAX_N and s["min_tension_N"] > 1000.0
    assert s["min_separation_m"] >= MIN_SEPARATION_M


@pytest.mark.slow
def test_transport_8heli_li2014_is_stable_within_capacity_and_26m_apart():
    """The study's design on the same transport (its seed; README: the other seeds peak
    0.2–5 % over capacity): the equal-tension cost keeps the rings at one hover tension."""
    sim, s = _fly("transport_8heli", **{"control.design": "li2014"})
    assert sim.li2014 and sim.layout.kind == "two_rings" and s["sim_time_s"] == pytest.approx(520.5)
    assert s["stability_code"] == 0.0 and s["max_pos_err_m"] < 1.0 and s["max_att_err_deg"] < 5.0
    assert not s["capacity_exceeded"] and s["max_tension_N"] < CABLE_TENSION_MAX_N and s["min_tension_N"] > 1000.0
    assert s["min_separation_m"] >= MIN_SEPARATION_M
