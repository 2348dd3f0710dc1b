"""Capacity exceedance is a result the user sees (issue 22 item 5): a cable pulling harder
than a helicopter's external-load capacity (26 703 N, SPEC §2.3) is flagged in the summary
— which cable, for how long, the peak — and counted in the sweep tables, whatever the
stability code says."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multilift_mj.config import load_scenario
from multilift_mj.constants import CABLE_TENSION_MAX_N, GRAVITY
from multilift_mj.run import run_scenario
from multilift_mj.run.recorder import capacity_summary


def test_capacity_summary_counts_time_and_names_cables():
    t = np.arange(1, 11) * 0.1  # samples every 0.1 s
    tension = np.full((10, 3), 20_000.0)
    tension[3:7, 1] = 30_000.0  # column 1 (cable 2, numbered from 1) above capacity for 4 samples = 0.4 s
    peak = tension.max(axis=0)
    s = capacity_summary(t, tension, peak, 0.1)
    assert s["capacity_n"] == CABLE_TENSION_MAX_N == 26703.0
    assert s["capacity_exceeded"] is True and s["capacity_exceeded_cables"] == [2]
    assert s["capacity_time_over_s_per_cable"] == pytest.approx([0.0, 0.4, 0.0], abs=1e-12)
    # A peak between samples (physics step) flags the cable even with no sample above.
    peak2 = np.array([20_000.0, 20_000.0, 26_800.0])
    s2 = capacity_summary(t, np.full((10, 3), 20_000.0), peak2, 0.1)
    assert s2["capacity_exceeded_cables"] == [3] and s2["capacity_time_over_s_per_cable"] == [0.0, 0.0, 0.0]
    s3 = capacity_summary(t, np.full((10, 3), 20_000.0), np.full(3, 20_000.0), 0.1)
    assert s3["capacity_exceeded"] is False and s3["capacity_exceeded_cables"] == []


def test_heavy_payload_run_is_flagged_over_capacity_and_a_normal_run_is_not():
    normal = run_scenario(load_scenario("hover_mc_cable_angle", {"sim.duration_s": 0.5})).summary
    assert normal["capacity_exceeded"] is False and normal["max_tension_N"] < CABLE_TENSION_MAX_N
    assert normal["capacity_time_over_s_per_cable"] == [0.0] * 4
    # 10 t on four cables at 37°: W/(4 cos α) = 30.7 kN per cable; the allocator's bound is
    # raised to 40 kN so that the run flies, and every cable is over capacity throughout.
    heavy_sc = load_scenario("hover_mc_cable_angle", {"sim.duration_s": 0.5, "payload.mass_kg": 10_000.0, "control.tension_max_N": 40_000.0})
    heavy = run_scenario(heavy_sc).summary
    hover_tension = 10_000.0 * GRAVITY / (4 * math.cos(math.radians(37.0)))
    assert hover_tension == pytest.approx(30_710, abs=10)
    assert heavy["capacity_exceeded"] is True and heavy["capacity_exceeded_cables"] == [1, 2, 3, 4]
    assert heavy["capacity_time_over_s_per_cable"] == pytest.approx([0.5] * 4, abs=0.021)
    assert min(heavy["max_tension_per_cable_N"]) > CABLE_TENSION_MAX_N


def test_sweep_tables_count_capacity_exceedance():
    from multilift_mj.sweep import RESULT_COLUMNS, build_tables

    assert "capacity_exceeded" in RESULT_COLUMNS
    rows = [{"wind.speed_mps": 2.0, "stability_code": 0.0, "mean_pos_err_m": 0.1, "mean_att_err_deg": 0.1, "status": "ok", "capacity_exceeded": v} for v in (True, True, False)]
    assert "2 pulled a cable above a helicopter's load capacity" in build_tables(rows, {"wind.speed_mps": [2.0]})
    assert "load capacity" not in build_tables(rows[2:], {"wind.speed_mps": [2.0]})
