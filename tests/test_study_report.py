"""The li2014 report's computations on constructed data: a cell's run mix decoded from its
mean and std (exact on every constructed cell, and on the published tables), the static
roll/pitch stiffness against a finite difference of the cable forces on a turned payload,
the allocation's conditioning, the sensitivity's measures and best pair, and the
Disagreements statements generated from them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multilift_mj.constants import GRAVITY
from multilift_mj.physics.aero import ContainerAero
from multilift_mj.studies import li2014
from multilift_mj.studies import li2014_physics as ph
from multilift_mj.studies.li2014_compare import column_check, physics_document, published_mixes
from multilift_mj.studies.li2014_findings import findings
from multilift_mj.studies.li2014_mix import (
    FORMS,
    Mix,
    decode_mix,
    decode_table,
    fitting_mixes,
    mix_counts,
    mix_moments,
    std_form,
)
from multilift_mj.studies.li2014_sensitivity import (
    best_pair,
    error_budget,
    sensitivity_markdown,
    study_measures,
    write_moment_scaled_table,
)

# --------------------------------------------------------------------------- run mixes


@pytest.mark.parametrize("form", FORMS)
def test_every_constructed_cell_of_20_runs_decodes_to_its_mix(form):
    """All 231 mixes of 20 runs, their mean and std rounded to the published 4 decimals."""
    n_mixes = 0
    for lost in range(21):
        for slack in range(21 - lost):
            mix = Mix(20 - slack - lost, slack, lost)
            mean, std = mix_moments(mix, form)
            assert decode_mix(round(mean, 4), round(std, 4), 20, form) == mix
            n_mixes += 1
    assert n_mixes == 231


def test_moments_of_a_hand_counted_mix():
    # 7 stable, 8 slack, 5 lost: mean (4 + 5)/20 = 0.45;
    # Σ(c − m)² = 7·0.45² + 8·0.05² + 5·0.55² = 2.95
    mean, std = mix_moments(Mix(7, 8, 5), "sample")
    assert mean == pytest.approx(0.45) and std == pytest.approx(math.sqrt(2.95 / 19))
    assert mix_moments(Mix(7, 8, 5), "population")[1] == pytest.approx(math.sqrt(2.95 / 20))
    assert decode_mix(0.45, 0.394) == Mix(7, 8, 5)  # the published 34°, 10 m/s cell


def test_inconsistent_cells_decode_to_nothing():
    assert fitting_mixes(0.3, 0.0) == []  # a mean of 0.3 needs a spread
    assert decode_mix(0.45, 0.2) is None
    assert decode_mix(math.nan, 0.0) is None
    with pytest.raises(ValueError, match="code 0.25"):
        mix_counts([0, 0.5, 0.25])
    assert mix_counts([0, 0.5, 1, 1]) == Mix(1, 1, 2)


def test_published_tables_decode_with_the_sample_std_and_match_the_error_means():
    pub = li2014.load_published()
    for key in ("cable_angle_sweep", "stiffness_sweep"):
        p = pub[key]
        form = std_form([(p["stability_mean"], p["stability_std"])])
        assert (
            form["form"] == "sample"
            and form["decoded"]["sample"] == 70
            and form["decoded"]["population"] < 70
        )
        mixes = published_mixes(p)
        assert mixes["lost_matches_error_mean"] == {"cells": 70, "of": 70}
        assert all(
            x is not None for row in decode_table(p["stability_mean"], p["stability_std"]) for x in row
        )
    ca, st = published_mixes(pub["cable_angle_sweep"])["mix"], published_mixes(pub["stiffness_sweep"])["mix"]
    assert all(row[0] == "0/0/20" for row in ca)  # 33°: every run lost at every wind
    assert all(row[6] == "0/0/20" for row in st)  # 60 GPa: every run lost at every wind
    assert ca[6][2] == "9/8/3" and st[7][0] == "16/2/2"  # 35° at 14 m/s; 1 GPa at 16 m/s


def test_the_15_gpa_column_is_the_37_degree_column_in_the_published_tables():
    cc = column_check({}, li2014.load_published())
    assert all(v == {"rows_equal": 10, "rows": 10} for v in cc["published"].values())


# --------------------------------------------------------------------------- static physics


@pytest.mark.parametrize("alpha", [33.0, 35.0, 37.0, 39.0])
@pytest.mark.parametrize("axis", ["roll", "pitch"])
@pytest.mark.parametrize("directions", ["world", "body"])
def test_static_stiffness_matches_a_finite_difference_of_the_turned_payload(alpha, axis, directions):
    g, f, t = ph.hover_case(alpha)
    assert f.sum(axis=0) == pytest.approx(
        [0.0, 0.0, -ph.MASS_KG * GRAVITY], abs=1e-6
    )  # the trim carries the weight
    assert np.cross(g, f).sum(axis=0) == pytest.approx(np.zeros(3), abs=1e-9)  # and makes no moment
    k = ph.static_stiffness(g, f, axis, directions)
    # the difference: turn the payload by ±1e-4 rad, sum the cable forces' moments about the CG
    h = 1e-4
    m = [ph.cable_moment(g, f, axis, s * h, directions) @ ph.AXES[axis] for s in (1, -1)]
    assert k == pytest.approx(-(m[0] - m[1]) / (2 * h), rel=1e-6, abs=1e-3)


def test_world_fixed_stiffness_restores_and_the_vertex_term_is_small_at_33_degrees():
    g, f, t = ph.hover_case(33.0)
    k = ph.static_stiffness(g, f, "roll", "world")
    w = ph.MASS_KG * GRAVITY
    # closed form: W |g_z| + Σ T g_y u_y (the lean term), 22.6 kN·m/rad
    assert k == pytest.approx(w * 0.94 + t * float(np.sum(g[:, 1] * f[:, 1] / t)), rel=1e-12)
    assert k == pytest.approx(22636, abs=1)
    assert ph.static_stiffness(g, f, "roll", "body") == 0.0
    h, wh = ph.vertex_term(33.0)
    assert h == pytest.approx(0.0735, abs=1e-4) and wh == pytest.approx(1442, abs=1)
    assert ph.vertex_term(37.0)[0] < 0  # α > α_g: the vertex above the CG
    assert ph.attachment_angle_deg(g) == pytest.approx(35.0, abs=0.01)


def test_radial_allocation_is_singular_at_alpha_g_and_the_cone_is_not():
    c = {a: ph.allocation_conditioning(a) for a in (33.0, 34.999178, 37.0)}
    assert c[34.999178]["radial_tension_only_m"] < 1e-5
    assert c[33.0]["radial_tension_only_m"] > 0.05 and c[37.0]["radial_tension_only_m"] > 0.05
    assert all(v["cone_tension_and_azimuth_m"] > 1.3 for v in c.values())


def test_gust_force_grows_with_wind_speed():
    gf = ph.gust_force_std([2, 20])
    assert gf[0]["sigma_u_mps"] == gf[1]["sigma_u_mps"] == pytest.approx(2.833, abs=1e-3)
    assert gf[1]["gust_force_std_N"] == pytest.approx(10 * gf[0]["gust_force_std_N"])


# --------------------------------------------------------------------------- findings


def _doc_with_physics(sensitivity=None):
    pub = li2014.load_published()
    ca = {
        "columns": pub["cable_angle_sweep"]["columns_cable_angle_deg"],
        "rows_wind_speed_mps": pub["cable_angle_sweep"]["rows_wind_speed_mps"],
        "published_mix": published_mixes(pub["cable_angle_sweep"]),
        "designs": {},
    }
    doc = {"cable_angle": ca}
    if sensitivity:
        doc["sensitivity"] = sensitivity
    doc["physics"] = physics_document(doc)
    return doc


def test_findings_name_their_computations_and_label_what_is_unmeasured():
    doc = _doc_with_physics()
    assert doc["physics"]["published_alpha_g_stable_through_mps"] == 12
    text = "\n".join(findings(doc))
    for name in (
        "li2014_physics.stiffness_table",
        "li2014_physics.allocation_conditioning",
        "li2014_physics.gust_force_std",
    ):
        assert name in text
    assert "+22.6 kN·m/rad" in text and "1.44 kN·m/rad" in text and "up to 12 m/s" in text
    assert text.count("*Hypothesis*") == 3  # 33° losses, the error budget, the aero moments
    budget = {
        "default": {"2": 0.3, "20": 0.4},
        "noise_off": {"2": 0.01, "20": 0.16},
        "turbulence_off": {"2": 0.29, "20": 0.38},
    }
    sens = {
        "seeds": 2,
        "cells": {"cable_angle": {}},
        "error_budget": budget,
        "readings": [
            {
                "name": "aero_moment_x0",
                "factor": "aero_moment_scale",
                "value": 0.0,
                "agreement": {"cable_angle": 0.5, "stiffness": 0.25},
            }
        ],
    }
    text = "\n".join(findings(_doc_with_physics(sens)))
    assert "command noise off 0.010 → 0.160 m from 2 to 20 m/s" in text and text.count("*Hypothesis*") == 1
    assert (
        "×0: stability pattern agrees in 50 % of the cable_angle cells, 25 % of the stiffness cells" in text
    )


def test_the_studys_own_error_budget_is_stated_with_its_runs():
    doc = _doc_with_physics()
    doc["error_budget"] = {
        "li2014": {
            "folder": "error_budget/li2014/",
            "cable_angle_deg": 37.0,
            "seeds": 3,
            "default_seeds": 20,
            "default": {"2": 0.30, "20": 0.39},
            "noise_off": {"2": 0.01, "20": 0.16},
            "turbulence_off": {"2": 0.29, "20": 0.37},
            "n_failed": 0,
        }
    }
    text = "\n".join(findings(doc))
    assert (
        "`li2014` (runs `error_budget/li2014/`, α = 37°, 3 seeds per cell; "
        "default: the study's own sweep, 20 seeds)" in text
    )
    assert "command noise off 0.010 → 0.160 m from 2 to 20 m/s" in text
    assert "at 20 m/s command noise off lowers it by +0.230 m, turbulence off lowers it by +0.020 m" in text
    assert text.count("*Hypothesis*") == 2  # 33° losses, the aero moments: the budget is measured


def test_the_readings_statement_names_each_change_of_a_columns_mix():
    def r(name, factor, a, st, mixes):
        return {"name": name, "factor": factor, "value": None, "agreement": {"cable_angle": a, "stiffness": st},
                "mixes": mixes}  # fmt: skip

    base = {"cable_angle": {"37": [6, 0, 0]}, "stiffness": {"60000": [6, 0, 0]}}
    sens = {
        "seeds": 2,
        "cells": {"cable_angle": {"cable.angle_deg": [37]}},
        "readings": [
            r("default", "default", 0.5, 0.25, base),
            r("hold_0.1", "noise.hold_s", 0.5, 0.75, {**base, "stiffness": {"60000": [0, 6, 0]}}),
            r("W20_x2", "W20_scale", 0.5, 0.25, base),
            r("noise_off", "error_budget", 0.5, 0.25, {**base, "cable_angle": {"37": [5, 1, 0]}}),
        ],
    }
    text = "\n".join(findings(_doc_with_physics(sens)))
    assert "against the default (agreement 50 % cable_angle, 25 % stiffness)" in text
    assert "`hold_0.1` stiffness 60000: 0/6/0 (default 6/0/0) (agreement 50 % cable_angle, 75 % stiffness)" in text
    assert "No column's mix changes with `W20_x2`." in text and "noise_off" not in text  # the budget is not a reading


# --------------------------------------------------------------------------- sensitivity


def _rows(code_by_cell, col="cable.angle_deg", err=0.3):
    return [
        {"wind.speed_mps": v, col: c, "stability_code": code, "mean_pos_err_m": err, "status": "ok"}
        for (v, c), codes in code_by_cell.items()
        for code in codes
    ]


def test_study_measures_compare_with_the_published_cells():
    pub = li2014.load_published()
    rows = _rows({(2, 33): [1, 1], (2, 37): [0, 0.5], (20, 37): [1, 1]})
    m = study_measures("cable_angle", rows, pub)
    # published: 33° lost (agrees), 37° at 2 m/s stable (ours mean 0.25 < 0.5: agrees),
    # 37° at 20 m/s lost (agrees)
    assert (m["compared"], m["agree"]) == (3, 3)
    assert m["by_column"]["33"] == {"ours": [0, 0, 2], "published": [0, 0, 20]}
    assert m["by_column"]["37"] == {"ours": [1, 1, 2], "published": [20, 0, 20]}
    assert m["pos_err_by_wind_not_lost_m"] == {"2": pytest.approx(0.3)}  # 20 m/s: every run lost
    st = study_measures("stiffness", _rows({(4, 60000): [0.5, 0.5]}, "cable.youngs_modulus_mpa"), pub)
    assert (st["agree"], st["by_column"]["60000"]["ours"]) == (
        1,
        [0, 2, 0],
    )  # slack (0.5) counts as unstable, as published lost


def test_best_pair_combines_the_two_best_factors():
    def r(name, factor, ov, a, s):
        return {
            "name": name,
            "factor": factor,
            "overrides": ov,
            "agreement": {"cable_angle": a, "stiffness": s},
            "studies": {},
        }

    readings = [
        r("default", "default", {}, 0.9, 0.9),
        r("hold_0.1", "noise.hold_s", {"noise.hold_s": 0.1}, 0.5, 0.8),
        r("hold_0.5", "noise.hold_s", {"noise.hold_s": 0.5}, 0.4, 0.4),
        r("top_4", "control.li2014_top_separation", {"control.li2014_top_separation": 4.0}, 0.3, 0.3),
        r("W20_x2", "W20_scale", {"wind.W20_mps": 30.0}, 0.6, 0.6),
        r("noise_off", "error_budget", {"noise.enabled": False}, 1.0, 1.0),
    ]
    bp = best_pair(readings)
    assert bp.value == "hold_0.1 + W20_x2" and bp.overrides == {"noise.hold_s": 0.1, "wind.W20_mps": 30.0}
    assert best_pair(readings[:2]) is None


def test_sensitivity_markdown_and_error_budget_on_constructed_readings():
    pub = li2014.load_published()
    m = study_measures("cable_angle", _rows({(2, 33): [0, 0]}), pub)
    readings = [
        {
            "name": "default",
            "factor": "default",
            "value": None,
            "overrides": {},
            "agreement": {"cable_angle": 0.0},
            "studies": {"cable_angle": m},
            "wall_s": 12.5,
        }
    ]
    doc = {
        "seeds": 2,
        "cells": {"cable_angle": {}},
        "overrides": {},
        "readings": readings,
        "error_budget": error_budget(readings),
        "wall_time_s": 13.0,
    }
    text = sensitivity_markdown(doc, pub)
    assert (
        "| default | default | 0/1 | 33: 2/0/0 | 12.5 |" in text
        and "| published | — | — | 33: 0/0/20 | — |" in text
    )
    assert doc["error_budget"] == {"default": {"2": pytest.approx(0.3)}} and "| default | 0.300 |" in text


def test_moment_scaled_tables_scale_only_the_moments(tmp_path):
    base = ContainerAero.default()
    for s in (0.0, 3.5):
        t = ContainerAero.from_csv(write_moment_scaled_table(tmp_path / f"x{s:g}.csv", s))
        np.testing.assert_allclose(t.coefficients[..., :3], base.coefficients[..., :3], atol=1e-9)
        np.testing.assert_allclose(t.coefficients[..., 3:], s * base.coefficients[..., 3:], atol=1e-9)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--grid", "transport_4heli:sim.duration_s=2"], "--sensitivity runs only"),
        (["--set", "control.design=anchored"], "runs the li2014 design"),
        (["--set", "wind.W20_mps=-1"], "wind.W20_mps"),
        (["--grid", "cable_angle:cable.nope=1"], "cable.nope"),
    ],
)
def test_bad_sensitivity_options_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, args, words):
    from multilift_mj.cli import main

    out = tmp_path / "s"
    assert main(["study", "li2014", "--sensitivity", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err
    assert not out.exists()


@pytest.mark.slow
def test_a_tiny_sensitivity_run_feeds_the_study_report(tmp_path):
    """Real runs (li2014 compiles its kernels: slow when the cache is cold): two readings, one
    cell per study, 2 s runs; sensitivity.json and .md, and the study's summary of them."""
    from multilift_mj.studies.li2014_sensitivity import run_sensitivity

    cells = {
        "cable_angle": {"cable.angle_deg": [37], "wind.speed_mps": [2]},
        "stiffness": {"cable.youngs_modulus_mpa": [60000], "wind.speed_mps": [2]},
    }
    doc = run_sensitivity(tmp_path, seeds=1, workers=1, overrides={"sim.duration_s": 2.0}, cells=cells,
                          only=["default", "noise_off"], pair=False, progress=False)  # fmt: skip
    assert doc["status"] == "complete" and [r["name"] for r in doc["readings"]] == ["default", "noise_off"]
    for r in doc["readings"]:
        assert r["wall_s"] > 0 and r["studies"]["cable_angle"]["n_failed"] == 0
        # 2 s from the hover trim: stable, so 37° at 2 m/s agrees (published stable) and 60 GPa does not
        assert r["agreement"] == {"cable_angle": 1.0, "stiffness": 0.0}
        assert r["studies"]["stiffness"]["by_column"]["60000"] == {"ours": [1, 0, 0], "published": [0, 0, 20]}
    b = doc["error_budget"]
    assert set(b) == {"default", "noise_off"} and b["noise_off"]["2"] < b["default"]["2"]
    text = (tmp_path / "sensitivity" / "sensitivity.md").read_text()
    assert "| noise_off | `noise.enabled=False` | 1/1 | 0/1 | 37: 1/0/0 | 60000: 1/0/0 |" in text
    summary = li2014._sensitivity_summary(tmp_path)
    assert summary["readings"][1]["mixes"] == {"cable_angle": {"37": [1, 0, 0]}, "stiffness": {"60000": [1, 0, 0]}}
