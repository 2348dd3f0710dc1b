"""Scenario loading, overrides and the bad-input contract (SPEC §11)."""

import math
import subprocess
import sys

import pytest

from multilift_mj.config import ConfigError, load_scenario, parse_override

SCENARIOS = ["hover_mc_cable_angle", "hover_mc_stiffness", "transport_4heli", "transport_6heli"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenarios_load(name):
    sc = load_scenario(name)
    assert sc.scenario.name == name
    assert sc.n_substeps * sc.sim.physics_dt_s == pytest.approx(sc.sim.control_dt_s)


def test_tabulated_cable_parameters_and_damping_formula():
    """SPEC §2.2: the formula reproduces the tabulated damping to 0.01 %."""
    for name, c_tab in [("hover_mc_cable_angle", 5272.1), ("transport_4heli", 19009.0), ("transport_6heli", 20155.0)]:
        sc = load_scenario(name)
        k = sc.cable.stiffness_n_per_m()
        assert k == pytest.approx(sc.cable.youngs_modulus_mpa * 1e6 * math.pi * (sc.cable.diameter_mm * 1e-3) ** 2 / 4 / sc.cable.length_m)
        formula = 2 * 1.2 * math.sqrt(k * sc.payload.mass_kg / 4)
        assert abs(formula - c_tab) / c_tab < 1e-4
    st = load_scenario("hover_mc_stiffness")
    assert math.isnan(st.cable.damping_ns_per_m)  # absent = formula
    assert st.cable.damping(2000.0) == pytest.approx(5272.1, rel=1e-4)


def test_inertia_matches_spec_table():
    sc = load_scenario("hover_mc_cable_angle", {"payload.inertia_kgm2": []})
    assert sc.payload.inertia() == pytest.approx([1178.1, 1689.9, 1689.9], abs=0.1)
    for name, J in [("transport_4heli", [3828.9, 5492.1, 5492.1]), ("transport_6heli", [5596.1, 8026.9, 8026.9])]:
        m = load_scenario(name).payload.mass_kg
        assert load_scenario(name, {"payload.inertia_kgm2": []}).payload.inertia() == pytest.approx(J, abs=0.1), m


def test_overrides_parse_toml_values():
    assert parse_override("wind.speed_mps=4") == ("wind.speed_mps", 4)
    assert parse_override("noise.enabled=false") == ("noise.enabled", False)
    assert parse_override("trajectory.kind=transport") == ("trajectory.kind", "transport")
    sc = load_scenario("transport_4heli", {"wind.speed_mps": 7, "noise.enabled": False})
    assert sc.wind.speed_mps == 7.0 and sc.noise.enabled is False


@pytest.mark.parametrize(
    "overrides,fragment",
    [
        ({"helicopters.count": 2}, "helicopters.count = 2"),
        ({"payload.mass_kg": 0}, "payload.mass_kg = 0"),
        ({"payload.mass_kg": -5.0}, "payload.mass_kg = -5.0"),
        ({"cable.angle_deg": 90}, "cable.angle_deg = 90"),
        ({"cable.angle_deg": 0}, "cable.angle_deg = 0"),
        ({"sim.control_dt_s": 0.0123}, "sim.control_dt_s = 0.0123"),
        ({"wind.speedd": 3}, "wind.speedd"),
        ({"wind.speed_mps": "fast"}, "wind.speed_mps = 'fast'"),
        ({"noise.enabled": 1}, "noise.enabled = 1"),
    ],
)
def test_bad_values_name_key_and_value(overrides, fragment):
    with pytest.raises(ConfigError) as e:
        load_scenario("hover_mc_cable_angle", overrides)
    assert fragment in str(e.value)
    assert "\n" not in str(e.value)


def test_a_bad_sweep_grid_value_is_refused_when_sweeping_only():
    """Issue 32: a [sweep] grid is checked when sweeping, not in a run that does not sweep."""
    from multilift_mj.sweep import plan_sweep

    overrides = {"sweep.grid.cable.angle_deg": [95]}
    assert load_scenario("hover_mc_cable_angle", overrides).sweep.grid["cable.angle_deg"] == [95]
    with pytest.raises(ConfigError) as e:
        plan_sweep("hover_mc_cable_angle", overrides=overrides)
    assert "cable.angle_deg = 95" in str(e.value) and "\n" not in str(e.value)


def test_bad_file_names_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[payload]\nmass_kg = -1\n")
    with pytest.raises(ConfigError) as e:
        load_scenario(bad)
    assert str(bad) in str(e.value) and "payload.mass_kg = -1" in str(e.value)
    bad.write_text("[payload]\nmas_kg = 1\n")
    with pytest.raises(ConfigError, match="payload.mas_kg: unknown key"):
        load_scenario(bad)
    bad.write_text("[payload\n")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_scenario(bad)


def test_cli_bad_input_exit_2_one_line_nothing_written(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run(
        [sys.executable, "-m", "multilift_mj", "run", "hover_mc_cable_angle", "--out", str(out), "--set", "helicopters.count=2"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "helicopters.count = 2" in lines[0] and "Traceback" not in p.stderr
    assert not out.exists()
    p = subprocess.run([sys.executable, "-m", "multilift_mj", "run", "no_such_scenario"], capture_output=True, text=True)
    assert p.returncode == 2 and "no_such_scenario" in p.stderr and "Traceback" not in p.stderr
