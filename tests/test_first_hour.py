"""A newcomer's first hour (issue 31): the first run says what it does, `scenarios` is quick
and aligned, no earlier run is replaced by surprise, names and messages fit their API."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from multilift_mj import catalog, cli_support, outdirs
from multilift_mj.cli import main
from multilift_mj.cli_support import fmt_factor, short_summary, sweep_folder

SHORT = ["--set", "sim.duration_s=0.1", "--no-plots"]


def _cli(capsys, *args) -> tuple[int, str, str]:
    rc = main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


# --------------------------------------------------------------------- realtime factor


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (0.054, "0.054"),
        (0.0541, "0.054"),
        (3.14159, "3.1"),
        (9.4, "9.4"),
        (10.4, "10"),
        (603.4, "603"),
        (None, "n/a"),
    ],
)
def test_realtime_factor_below_10_has_two_significant_digits(value, text):
    assert fmt_factor(value) == text


def test_compile_is_announced_and_kept_out_of_the_realtime_factor(monkeypatch, capsys):
    """A cold start (forced: the cache is warm here) says so on stderr, terminal or not, with
    the measured time, and that time is not part of wall_time_s / realtime_factor."""
    from multilift_mj.config import load_scenario
    from multilift_mj.run import Simulation, compiled, simulation

    monkeypatch.setattr(simulation, "compile_expected", lambda: True)
    sim = Simulation(load_scenario("hover_mc_cable_angle", {"sim.duration_s": 1.0}))
    if not sim.uses_compiled_loop():
        pytest.skip("numba off: no compiled loop")
    real_load = compiled.load_kernel

    def slow_load(args):  # a compile that takes measurable time
        import time

        real_load(args)
        time.sleep(0.5)

    monkeypatch.setattr(compiled, "load_kernel", slow_load)
    s = sim.run().summary
    err = capsys.readouterr().err
    assert "compiling the run loop" in err and "compiled the run loop in" in err
    assert sim.compile_s >= 0.5
    measured = float(err.split("compiled the run loop in ")[1].split(" s")[0])
    assert abs(measured - sim.compile_s) < 0.06
    assert s["wall_time_s"] < sim.compile_s  # 1 s of hover runs far faster than the 0.5 s "compile"
    assert s["realtime_factor"] == pytest.approx(s["sim_time_s"] / s["wall_time_s"])


def test_warm_run_says_nothing_about_compiling(capsys, tmp_path):
    assert main(["compile"]) == 0
    out = capsys.readouterr().out
    assert "compiled" in out or "numba is off" in out
    rc, out, err = _cli(capsys, "run", "hover_mc_cable_angle", "--out", tmp_path / "r", *SHORT)
    assert rc == 0 and "compiling" not in err and " 0x real time" not in out


@pytest.mark.slow
def test_first_run_in_a_fresh_cache_reports_the_compile_without_a_terminal(tmp_path):
    """No terminal attached, an empty numba cache: the first run says it compiles and how long
    it took; the second loads the cache, starts within 2 s and prints no `0x`."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    cmd = [
        sys.executable,
        "-m",
        "multilift_mj",
        "run",
        "hover_mc_cable_angle",
        "--set",
        "sim.duration_s=2",
        "--no-plots",
    ]
    first = subprocess.run(
        cmd, cwd=tmp_path, env=env, capture_output=True, text=True, stdin=subprocess.DEVNULL
    )
    assert first.returncode == 0, first.stderr
    assert "compiling the run loop" in first.stderr and "compiled the run loop in" in first.stderr
    secs = float(first.stderr.split("compiled the run loop in ")[1].split(" s")[0])
    assert secs > 1.0
    summary = json.loads((tmp_path / "renders" / "hover_mc_cable_angle" / "summary.json").read_text())
    assert summary["wall_time_s"] < secs and summary["realtime_factor"] > 1.0
    second = subprocess.run(
        cmd, cwd=tmp_path, env=env, capture_output=True, text=True, stdin=subprocess.DEVNULL
    )
    assert second.returncode == 0 and "compiling" not in second.stderr
    assert " 0x real time" not in first.stdout + second.stdout
    assert (tmp_path / "renders" / "hover_mc_cable_angle-2" / "summary.json").is_file()


# --------------------------------------------------------------------- multilift scenarios


def test_scenario_listing_is_aligned_and_served_from_its_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    shipped = catalog.data.known_scenarios()  # three of them (a 12-helicopter layout solve takes seconds)
    some = {
        k: shipped[k] for k in ("fault_thrust_degradation_6heli", "hover_mc_cable_angle", "transport_8heli")
    }
    monkeypatch.setattr(catalog.data, "known_scenarios", lambda: some)
    first = catalog.table()
    lines = [ln for ln in first.splitlines() if ln and not ln.startswith(("folders", "a scenario"))]
    starts = {ln.index(" kg  ") for ln in lines[1:]}
    assert len(starts) == 1, first  # PAYLOAD right-aligned, 12000 kg rows included
    assert {ln.index("WHAT") for ln in lines[:1]} == {next(iter(starts)) + len(" kg  ")}
    assert any("12000 kg" in ln for ln in lines)

    def no_loading(*a, **k):
        raise AssertionError("a cached row was loaded again")

    monkeypatch.setattr(catalog, "load_scenario", no_loading)
    assert catalog.table() == first  # every row from the cache: no layout solve


def test_scenario_listing_reloads_a_changed_file(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    mine = tmp_path / "mine"
    mine.mkdir()
    f = mine / "tiny.toml"
    f.write_text('[scenario]\nname = "tiny"\ndescription = "first"\n[helicopters]\ncount = 4\n')
    monkeypatch.setenv("MULTILIFT_SCENARIO_PATH", str(mine))
    monkeypatch.setattr(
        catalog.data, "known_scenarios", lambda: {"tiny": f}
    )  # not the shipped ones (seconds)
    assert "first" in catalog.table()
    f.write_text('[scenario]\nname = "tiny"\ndescription = "second, longer"\n[helicopters]\ncount = 4\n')
    assert "second, longer" in catalog.table()
    f.write_text("[helicopters]\ncount = 2\n")
    assert "(does not load:" in catalog.table()


# --------------------------------------------------------------------- no run replaced by surprise


def test_choose_numbers_the_folder_of_an_earlier_run(tmp_path, capsys):
    run = tmp_path / "renders" / "x"
    assert outdirs.choose(run, outdirs.holds_run) == run  # absent
    run.mkdir(parents=True)
    assert outdirs.choose(run, outdirs.holds_run) == run  # empty
    (run / "summary.json").write_text("{}")
    (tmp_path / "renders" / "x-2").mkdir()  # in use (even empty): skipped
    assert outdirs.choose(run, outdirs.holds_run) == tmp_path / "renders" / "x-3"
    assert "holds an earlier run; writing" in capsys.readouterr().err
    assert outdirs.choose(run, outdirs.holds_run, overwrite=True) == run
    video = tmp_path / "video.mp4"
    video.write_bytes(b"")
    assert outdirs.choose(video, outdirs.holds_video, what="video") == tmp_path / "video-2.mp4"
    link = tmp_path / "link.mp4"
    link.symlink_to(video)
    assert (
        outdirs.choose(link, outdirs.holds_video) == link
        and outdirs.choose(tmp_path, outdirs.holds_video) == tmp_path
    )


def test_two_runs_of_an_edited_copy_both_stay_and_overwrite_replaces(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["scenarios", "show", "hover_mc_cable_angle", "--set", "wind.speed_mps=4"]) == 0
    Path("mine.toml").write_text(capsys.readouterr().out)
    for expected in ("mine", "mine-2"):
        rc, out, err = _cli(capsys, "run", "mine.toml", *SHORT)
        assert rc == 0, err
        assert (Path("renders") / expected / "summary.json").is_file()
    assert "renders/mine holds an earlier run; writing renders/mine-2" in err
    first = json.loads(Path("renders/mine/summary.json").read_text())
    rc, out, err = _cli(capsys, "run", "mine.toml", "--overwrite", "--seed", "7", *SHORT)
    assert rc == 0 and "holds an earlier run" not in err
    again = json.loads(Path("renders/mine/summary.json").read_text())
    assert again["seed"] == 7 != first["seed"] and not Path("renders/mine-3").exists()


def _gust(folder: str) -> np.ndarray:
    with np.load(Path(folder) / "wind.npz") as z:
        return z["u"].copy()


def test_a_study_folder_of_an_earlier_result_gives_way(capsys, tmp_path, monkeypatch):
    """`multilift wind` (as `analyze` and `validate`): a second realisation goes to
    renders/wind-2, said on stderr; --overwrite replaces the first."""
    monkeypatch.chdir(tmp_path)
    wind = ["wind", "--duration", "20", "--dt", "0.1"]
    assert _cli(capsys, *wind, "--seed", "1")[0] == 0
    first = _gust("renders/wind")
    rc, out, err = _cli(capsys, *wind, "--seed", "2")
    assert rc == 0 and "renders/wind holds an earlier wind series; writing renders/wind-2" in err
    assert np.array_equal(_gust("renders/wind"), first) and not np.array_equal(_gust("renders/wind-2"), first)
    rc, out, err = _cli(capsys, *wind, "--seed", "2", "--overwrite")
    assert rc == 0 and "earlier" not in err and not Path("renders/wind-3").exists()
    assert np.array_equal(_gust("renders/wind"), _gust("renders/wind-2"))  # seed 2 now in both
    a = argparse.Namespace(out=None, overwrite=False)
    analysis = Path("renders/analysis")
    analysis.mkdir(parents=True)
    (analysis / "geometry_summary.json").write_text("{}")  # another study's file does not count
    assert cli_support.result_folder(a, "analysis", "controllability_summary.json", "study") == analysis
    assert cli_support.result_folder(a, "analysis", "geometry_summary.json", "study") == Path(
        "renders/analysis-2"
    )


def test_default_sweep_folder_of_an_earlier_sweep_gives_way(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    a = argparse.Namespace(out=None, resume=False, overwrite=False, scenario="hover_mc_cable_angle")
    default = Path("renders/sweeps/hover_mc_cable_angle")
    assert sweep_folder(a) == default
    default.mkdir(parents=True)
    (default / "sweep.json").write_text("{}")
    assert sweep_folder(a) == Path("renders/sweeps/hover_mc_cable_angle-2")
    assert "holds an earlier sweep" in capsys.readouterr().err
    for flag in ("resume", "overwrite"):
        assert sweep_folder(argparse.Namespace(**{**vars(a), flag: True})) == default
    assert sweep_folder(argparse.Namespace(**{**vars(a), "out": "elsewhere"})) == Path("elsewhere")


# --------------------------------------------------------------------- names and messages


def test_gym_errors_name_the_keyword_not_set():
    gymnasium = pytest.importorskip("gymnasium")
    import multilift_mj.gym  # noqa: F401
    from multilift_mj.config import ConfigError

    with pytest.raises(ConfigError, match=r"keyword sim__duration_s=-2\)") as e:
        gymnasium.make("multilift/Hover-v0", sim__duration_s=-2)
    assert "--set" not in str(e.value) and "sim.duration_s = -2.0: must be > 0" in str(e.value)
    with pytest.raises(ConfigError, match=r"overrides sim.duration_s=0\)"):
        gymnasium.make("multilift/Hover-v0", overrides={"sim.duration_s": 0})


def test_short_summary_counts_lists_and_caps_its_lines():
    res = {
        "a": 1.23456,
        "name": "x",
        "nested": {"b": 2, "deep": {"c": 3}},
        "rows": [1, 2, 3],
        **{f"k{i}": i for i in range(20)},
    }
    lines = short_summary(res)
    assert lines[:5] == [
        "  a: 1.235",
        "  name: x",
        "  nested.b: 2",
        "  nested.deep: 1 entries",
        "  rows: 3 entries",
    ]
    assert len(lines) == 13 and lines[-1] == "  … 13 more"  # 25 lines, 12 shown


@pytest.mark.slow  # the full 50 x 50 grid of both containers: ~12 s on 2 shared cores
def test_analyze_writes_its_json_and_prints_a_short_summary(capsys, tmp_path):
    rc, out, err = _cli(capsys, "analyze", "geometry", "--out", tmp_path)
    assert rc == 0, err
    assert len(out.splitlines()) <= 14 and "spec_4_point_cond: 4.279" in out
    assert f"everything: {tmp_path / 'geometry_summary.json'}" in out
    full = json.loads((tmp_path / "geometry_summary.json").read_text())
    assert full["spec_4_point_cond"] == pytest.approx(4.279, abs=1e-3)


# --------------------------------------------------------------------- extras and a quick listing


def _closure(requirements: list[str]) -> dict[str, str]:
    """Every distribution that `requirements` pull, transitively, through the installed
    metadata (markers evaluated, requested extras followed): name -> who asked for it."""
    from importlib import metadata

    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    seen: dict[str, str] = {}
    todo = [(Requirement(r), "[rl]") for r in requirements]
    while todo:
        req, parent = todo.pop()
        name = canonicalize_name(req.name)
        if name in seen:
            continue
        seen[name] = parent
        try:
            dist = metadata.distribution(req.name)
        except metadata.PackageNotFoundError:
            continue  # not installed: its requirements unknown (the dev extra installs the rl ones)
        for text in dist.requires or []:
            sub = Requirement(text)
            if sub.marker is None or any(sub.marker.evaluate({"extra": e}) for e in ("", *req.extras)):
                todo.append((sub, name))
    return seen


def test_the_rl_extra_pulls_no_torch_and_brings_what_shimmys_wrapper_imports():
    import tomllib

    pytest.importorskip("packaging")
    extras = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    pulled = _closure(extras["rl"])
    for name in ("gymnasium", "pettingzoo", "dm-control", "shimmy", "imageio"):
        assert name in pulled, name
    heavy = {
        n: p
        for n, p in pulled.items()
        if n in ("torch", "stable-baselines3", "jax", "tensorflow") or n.startswith("nvidia-")
    }
    assert not heavy, heavy
    assert "stable-baselines3" in " ".join(extras["train"]) and "multilift_mj[rl]" in extras["train"]


def test_listing_the_scenarios_imports_no_simulator(tmp_path):
    """`multilift scenarios` served from its cache loads no scenario (which imports scipy), nor
    MuJoCo or numba: what keeps it under a second after the first call."""
    code = (
        "import sys, contextlib, io\nfrom multilift_mj import data\nfrom multilift_mj.cli import main\n"
        "full = data.known_scenarios()  # three of them (a 12-helicopter layout solve takes seconds)\n"
        "some = ('hover_mc_cable_angle', 'transport_8heli', 'step_gust_4heli')\n"
        "data.known_scenarios = lambda: {k: full[k] for k in some}\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    assert main(['scenarios']) == 0\n"
        "print(sorted(m for m in ('mujoco', 'numba', 'scipy', 'matplotlib', 'xarray') if m in sys.modules))"
    )
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    for _ in range(2):  # the first call fills the cache (it loads each scenario), the second reads it
        p = subprocess.run(
            [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, check=True
        )
    assert p.stdout.strip() == "[]", p.stdout + p.stderr
