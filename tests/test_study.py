"""`multilift study li2014`: the published values ship in the package, the agreement
measures on hand-made inputs, and a tiny study (one seed, a reduced grid, 2 s runs,
the anchored design) that writes report.md and study.json with every published cell
and both transports beside our numbers, and resumes."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from multilift_mj.cli import main
from multilift_mj.config import ConfigError
from multilift_mj.studies import li2014
from multilift_mj.studies.li2014_compare import (
    error_ratios,
    ratio_summary,
    stability_agreement,
    stability_pattern,
    transport_comparison,
)
from multilift_mj.studies.li2014_report import PLACEHOLDER, _num

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path("/work/shared/study/li2014_published.json")
#: One cell per Monte Carlo sweep, 2 s runs (the step gust moved inside them).
TINY = dict(
    designs=("anchored",),
    seeds=1,
    workers=1,
    grids={
        "cable_angle": {"cable.angle_deg": [35, 37], "wind.speed_mps": [2]},
        "stiffness": {"cable.youngs_modulus_mpa": [15000], "wind.speed_mps": [2]},
    },
    overrides={"sim.duration_s": 2.0, "wind.gust_start_s": 1.0},
    plots=False,
    progress=False,
)


# --------------------------------------------------------------------------- published data


def test_published_values_load_from_the_package():
    path = li2014.published_path()
    assert path.parts[-4:] == ("multilift_mj", "data", "studies", "li2014_published.json")
    pub = li2014.load_published()
    assert pub["source"].startswith("Li, 'Coordinated transport of a slung load")
    assert "copied_from" in pub
    ca = pub["cable_angle_sweep"]
    assert ca["columns_cable_angle_deg"] == [33, 34, 35, 36, 37, 38, 39]
    assert ca["rows_wind_speed_mps"] == list(range(2, 21, 2))
    for key in ("stability_mean", "mean_pos_err_m_mean", "mean_att_err_deg_mean"):
        assert np.array(ca[key], dtype=float).shape == (10, 7)
    assert {"transport_4heli", "transport_6heli"} <= set(pub)
    if SHARED.is_file():  # the copy is the shared transcription, plus where it came from
        shared = json.loads(SHARED.read_text())
        assert {k: v for k, v in pub.items() if k != "copied_from"} == shared
    # it ships in the wheel: the package data names it
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["multilift_mj.data"]
    assert "studies/*.json" in data


# --------------------------------------------------------------------------- agreement


def test_stability_agreement_on_hand_made_cells():
    published = [[1.0, 0.0, 0.45], [0.5, 0.05, 0.9]]
    ours = [[0.9, 0.5, 0.2], [None, 0.0, 0.1]]  # None: a cell we did not run
    np.testing.assert_array_equal(stability_pattern(published), [[1, 0, 0], [1, 0, 1]])  # 0.5 is unstable
    ag = stability_agreement(published, ours)
    # compared: 5 cells; agree: (0,0) both unstable, (0,2) and (1,1) both stable; (0,1) and (1,2) differ
    assert (ag["cells"], ag["compared"], ag["agree"]) == (6, 5, 3)
    assert ag["fraction"] == pytest.approx(3 / 5)
    assert (ag["both_stable"], ag["both_unstable"]) == (2, 1)
    assert (ag["ours_unstable_published_stable"], ag["ours_stable_published_unstable"]) == (1, 1)
    assert stability_agreement([[0.2]], [[None]])["fraction"] is None
    assert stability_agreement([[0.3]], [[0.4]], threshold=0.35)["agree"] == 0


def test_error_ratios_follow_the_1000_convention():
    # Our means already count an unstable run as 1000 (sweep.table_stats): a cell where both
    # are wholly unstable has ratio 1; a missing cell or a non-positive published one has none.
    published = [[1000.0, 0.2, 251.23], [0.0, 0.5, 2.0]]
    ours = [[1000.0, 0.1, 1000.0], [0.3, None, 8.0]]
    r = error_ratios(published, ours)
    np.testing.assert_allclose(r[0], [1.0, 0.5, 1000.0 / 251.23])
    assert math.isnan(r[1, 0]) and math.isnan(r[1, 1]) and r[1, 2] == 4.0
    s = ratio_summary(r)
    assert s["n"] == 4
    assert s["median"] == pytest.approx(np.median([1.0, 0.5, 1000 / 251.23, 4.0]))
    assert s["geometric_mean"] == pytest.approx((1.0 * 0.5 * (1000 / 251.23) * 4.0) ** 0.25)
    assert s["within_2x"] == pytest.approx(2 / 4)  # 1 and 0.5 (inclusive); 3.98 and 4 are not
    assert ratio_summary(r, mask=[[True, False, False], [False, False, False]])["n"] == 1
    assert ratio_summary([[None]])["median"] is None


def test_transport_comparison_reads_the_published_kinds():
    pub = {"max_pos_err_m_below": 2.0, "max_att_err_deg_below": 2.0, "max_tension_N_about": 23500, "max_tension_on_helicopter": 4,
           "min_separation_m_about": 43.5, "capacity_N": 26703}  # fmt: skip
    summary = {"max_pos_err_m": 1.2, "max_att_err_deg": 2.5, "max_tension_N": 23500 * 1.1, "min_separation_m": 43.5 / 2,
               "max_tension_per_cable_N": [1.0, 5.0, 2.0, 3.0]}  # fmt: skip
    rows = {r["quantity"]: r for r in transport_comparison(pub, summary)}
    assert rows["max_pos_err_m"]["agrees"] is True and rows["max_att_err_deg"]["agrees"] is False
    assert rows["max_tension_N"]["ratio"] == pytest.approx(1.1) and rows["max_tension_N"]["agrees"] is None
    assert rows["min_separation_m"]["ratio"] == pytest.approx(0.5)
    assert rows["max_tension_on_helicopter"]["ours"] == 2 and rows["max_tension_on_helicopter"]["agrees"] is False
    assert rows["below_capacity"]["agrees"] is True


# --------------------------------------------------------------------------- a tiny study


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "li2014"
    return li2014.run_study(out, **TINY)


def _table_rows(text: str, heading: str) -> list[list[str]]:
    """The cells of the first markdown table after `heading` whose first column is a wind speed."""
    part = text.split(heading, 1)[1]
    rows = []
    for line in part.splitlines():
        if line.startswith("|") and line.split("|")[1].strip().isdigit():
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif rows:
            break
    return rows


@pytest.mark.slow  # the tiny study (every experiment once): ~25 s on 2 shared cores (make test-slow, CI)
def test_tiny_study_writes_every_published_cell_beside_ours(tiny):
    doc = json.loads(tiny.study_json.read_text())
    text = tiny.report.read_text()
    pub = li2014.load_published()["cable_angle_sweep"]
    assert doc["status"] == "complete" and doc["designs"] == ["anchored"] and doc["seeds"] == 1
    ours = doc["cable_angle"]["designs"]["anchored"]
    for key, heading in (
        ("stability_mean", "### Stability"),
        ("mean_pos_err_m_mean", "### Average position error"),
        ("mean_att_err_deg_mean", "### Average attitude error"),
    ):
        rows = _table_rows(text, heading)
        assert [int(r[0]) for r in rows] == pub["rows_wind_speed_mps"]
        for i, row in enumerate(rows):
            assert len(row) == 1 + len(pub["columns_cable_angle_deg"])
            for j, cell in enumerate(row[1:]):
                fmt = "{:.2f}" if key == "stability_mean" else None
                published, mine = cell.split(" / ")
                assert published.rstrip("†") == _num(pub[key][i][j], fmt)
                v = ours[key][i][j]
                ran = pub["rows_wind_speed_mps"][i] == 2 and pub["columns_cable_angle_deg"][j] in (35, 37)
                assert (v is not None) == ran
                assert mine.rstrip("*") == (_num(v, fmt) if ran else "—")
    # 2 s hovers at 2 m/s are stable: the pattern agrees in both cells we ran
    st = ours["agreement"]["stability"]
    assert (st["compared"], st["agree"], st["fraction"]) == (2, 2, 1.0)
    assert ours["agreement"]["mean_pos_err_m"]["all_cells"]["n"] == 2
    # both transports, published beside ours
    for exp in ("transport_4heli", "transport_6heli"):
        entry = doc["runs"][exp]
        assert entry["published"] == li2014.load_published()[exp]
        comp = {r["quantity"]: r for r in entry["designs"]["anchored"]["comparison"]}
        s = entry["designs"]["anchored"]["summary"]
        assert comp["max_pos_err_m"]["ours"] == s["max_pos_err_m"] and comp["max_pos_err_m"]["published"] == entry["published"]["max_pos_err_m_below"]
        assert comp["min_separation_m"]["ratio"] == pytest.approx(s["min_separation_m"] / entry["published"]["min_separation_m_about"])
        assert f"## {exp}: published vs ours" in text
        assert (tiny.out_dir / exp / "anchored" / "summary.json").is_file()
    assert "step_gust_4heli (no published numbers" in text and "Stiffness Monte Carlo (published: Figures 5.8–5.10)" in text
    # timing: per experiment and in total
    assert doc["wall_time_s"] > 0 and "Total wall time" in text
    for exp in li2014.EXPERIMENT_NAMES:
        assert doc["experiments"][exp]["anchored"]["wall_s"] > 0
        assert doc["timing"][exp]["wall_s"] > 0
    # the disagreements section: the table and statements generated from named computations, no placeholder
    assert "## Disagreements and their physics" in text and PLACEHOLDER not in text and "<!--" not in text
    assert "li2014_physics.stiffness_table" in text and "li2014_physics.allocation_conditioning" in text
    # both published studies, with their decoded mixes: 0.4185 (34°, 2 m/s), 0.0861 and 0.3426 (1 and 30 GPa, 2 m/s)
    assert "0.4185 / —" in text and "0.0861 / —" in text and "0.3426 / —" in text
    assert text.count("### Run mix (stable/slack/lost runs)") == 2 and "| 2 | 0/0/20 / — | 20/0/0 / — | 20/0/0 / " in text
    st = doc["stiffness"]
    assert st["published_mix"]["mix"][0][6] == "0/0/20" and st["designs"]["anchored"]["mix"][0][4] in ("1/0/0", "0/1/0", "0/0/1")
    assert st["designs"]["anchored"]["agreement"]["stability"]["compared"] == 1
    assert "The same case twice" in text and doc["column_check"]["published"]["stability_mean"] == {"rows_equal": 10, "rows": 10}
    for name in ("cable_angle_stability", "cable_angle_pos_err", "cable_angle_att_err", "stiffness_stability", "stiffness_pos_err", "step_gust_pos_err"):
        assert (tiny.out_dir / "figures" / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the error budget: the 37° cells flown again with noise off / turbulence off, named in the report
    b = doc["error_budget"]["anchored"]
    assert (b["cable_angle_deg"], b["seeds"], b["default_seeds"], b["n_failed"]) == (37.0, 1, 1, 0)
    for name in ("noise_off", "turbulence_off"):
        assert (tiny.out_dir / "error_budget" / "anchored" / name / "runs" / "c000_r00.json").is_file()
    assert set(b["default"]) == set(b["noise_off"]) == set(b["turbulence_off"]) == {"2"}
    ours_37 = doc["cable_angle"]["designs"]["anchored"]["mean_pos_err_m_mean"][0][4]  # V = 2, α = 37°
    assert b["default"]["2"] == pytest.approx(ours_37)
    assert "runs `error_budget/anchored/`, α = 37°, 1 seeds per cell" in text and "command noise off" in text


@pytest.mark.slow  # the tiny study, resumed (make test-slow, CI)
def test_tiny_study_resumes_and_refuses_other_options(tiny):
    before = {p: p.stat().st_mtime_ns for p in tiny.out_dir.rglob("runs/*.json")}
    again = li2014.run_study(tiny.out_dir, **TINY)
    doc = json.loads(again.study_json.read_text())
    assert doc["experiments"]["cable_angle"]["anchored"]["n_skipped"] == 2
    assert all(doc["experiments"][e]["anchored"]["skipped"] for e in ("transport_4heli", "transport_6heli", "step_gust_4heli"))
    assert {p: p.stat().st_mtime_ns for p in tiny.out_dir.rglob("runs/*.json")} == before
    with pytest.raises(ConfigError, match=r"cannot resume: other seeds \(this study: 1; now: 2\)"):
        li2014.run_study(tiny.out_dir, **{**TINY, "seeds": 2})


@pytest.mark.parametrize(
    "args, words",
    [
        (["--designs", "nope"], "unknown design"),
        (["--designs", "anchored,anchored"], "named twice"),
        (["--seeds", "0"], "--seeds"),
        (["--workers", "0"], "--workers"),
        (["--set", "control.design=li2014"], "--designs"),
        (["--set", "wind.speed_mps=4"], "swept"),
    ],
)
def test_bad_study_options_exit_2_with_one_line(tmp_path, capsys, args, words):
    out = tmp_path / "s"
    assert main(["study", "li2014", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err
    assert not out.exists()


@pytest.mark.slow
def test_cli_study_with_both_designs(tmp_path, capsys):
    """The command line, both designs side by side (li2014 compiles its own kernels: slow when the cache is cold)."""
    out = tmp_path / "both"
    grid = ["--grid", "cable_angle:cable.angle_deg=37", "--grid", "cable_angle:wind.speed_mps=2"]
    grid += ["--grid", "stiffness:cable.youngs_modulus_mpa=15000", "--grid", "stiffness:wind.speed_mps=2"]
    sets = ["--set", "sim.duration_s=2", "--set", "wind.gust_start_s=1"]
    rc = main(["study", "li2014", "--seeds", "1", "--workers", "1", "--no-plots", "--out", str(out), *grid, *sets])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "study.json").read_text())
    assert doc["designs"] == ["li2014", "anchored"] and doc["grids"]["cable_angle"] == {"cable.angle_deg": [37.0], "wind.speed_mps": [2.0]}
    assert set(doc["cable_angle"]["designs"]) == {"li2014", "anchored"}
    text = (out / "report.md").read_text()
    assert "Cells: published / li2014 / anchored" in text
    assert "| quantity | published | li2014 | li2014 vs published | anchored | anchored vs published |" in text
    for d in ("li2014", "anchored"):
        s = json.loads((out / "transport_4heli" / d / "summary.json").read_text())
        assert s["config"]["control"]["design"] == d
