"""Installable like a real package: scenarios and the aero table as package data,
`multilift scenarios` / `scenarios show`, `--version`, help on every command, outputs
under the current directory, sweep workers that need no scenario file, numba's cache
outside a read-only installation, licence and citation metadata.

The real wheel check (build, install into a fresh venv, run from an empty folder) is
`.ci/wheel_check.sh`, run by `.ci/run`; `test_wheel_installs_and_runs` runs it (slow).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import pickle
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import multilift_mj
from multilift_mj import catalog, data, jit
from multilift_mj.cli import EXAMPLES, build_parser
from multilift_mj.config import Scenario, load_scenario, scenario_from_dict
from multilift_mj.sweep import execute as sweep_execute
from multilift_mj.sweep import plan_sweep, run_one, run_sweep

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ["hover_mc_cable_angle", "hover_mc_stiffness", "transport_4heli", "transport_6heli"]


@pytest.fixture(autouse=True)
def _no_user_scenario_folders(monkeypatch):
    monkeypatch.delenv(data.SCENARIO_PATH_ENV, raising=False)


def _cli(*args: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    # PYTHONPATH: the package under test, whatever the current directory.
    full = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])), **(env or {})}
    return subprocess.run([sys.executable, "-m", "multilift_mj", *args], cwd=cwd, env=full, capture_output=True, text=True, timeout=300)


def _same(a: Scenario, b: Scenario) -> bool:
    return json.dumps(a.to_dict()) == json.dumps(b.to_dict())  # NaN-safe comparison


# --------------------------------------------------------------------------- package data


def test_shipped_scenarios_and_aero_table_are_package_data():
    assert data.SCENARIO_DIR == ROOT / "multilift_mj" / "data" / "scenarios"
    assert sorted(p.stem for p in data.SCENARIO_DIR.glob("*.toml")) == sorted(data.known_scenarios())
    assert set(SHIPPED) <= set(data.known_scenarios())
    assert data.AERO_TABLE.is_file()
    # The wheel takes every scenario file of the folder (a glob, not a list of names).
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    globs = pyproject["tool"]["setuptools"]["package-data"]["multilift_mj.data"]
    assert "scenarios/*.toml" in globs and "aero/*.csv" in globs


def test_scenarios_lists_every_scenario_one_line_each(tmp_path):
    p = _cli("scenarios", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    lines = {line.split()[0]: line for line in p.stdout.splitlines() if line.strip()}
    for name in data.known_scenarios():
        assert name in lines
    assert lines["transport_6heli"].split()[1:4] == ["6", "9500", "kg"]
    assert "3225 m north" in lines["transport_6heli"]
    assert not list(tmp_path.iterdir())  # listing writes nothing


def test_scenarios_show_prints_every_key_and_loads_back(tmp_path):
    p = _cli("scenarios", "show", "transport_4heli", "--set", "wind.speed_mps=8", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    raw = tomllib.loads(p.stdout)
    defaults = Scenario()
    for f in dataclasses.fields(Scenario):
        if f.name not in ("source", "faults"):  # [[faults]] appear only where given
            assert set(raw[f.name]) == {g.name for g in dataclasses.fields(getattr(defaults, f.name))}, f.name
    assert _same(scenario_from_dict(raw), load_scenario("transport_4heli", {"wind.speed_mps": 8.0}))
    # Copied to a file, it runs by path: the same scenario.
    (tmp_path / "mine.toml").write_text(p.stdout)
    assert _same(load_scenario(tmp_path / "mine.toml"), load_scenario("transport_4heli", {"wind.speed_mps": 8.0}))


def test_resolved_toml_round_trips_every_shipped_scenario():
    for name in data.known_scenarios():
        sc = load_scenario(name)
        assert _same(scenario_from_dict(tomllib.loads(catalog.resolved_toml(sc))), sc), name


def test_a_users_scenario_folder(tmp_path, monkeypatch):
    mine = tmp_path / "mine"
    mine.mkdir()
    text = (data.SCENARIO_DIR / "hover_mc_cable_angle.toml").read_text()
    (mine / "gusty.toml").write_text(text.replace('name = "hover_mc_cable_angle"', 'name = "gusty"').replace("speed_mps = 10.0", "speed_mps = 14.0"))
    (mine / "broken.toml").write_text("[cable]\nangle_deg = 95\n")
    # By option: listed (a file that does not load says why), and runnable by name.
    p = _cli("scenarios", "--scenario-dir", str(mine), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "gusty" in p.stdout and "does not load" in p.stdout and "transport_4heli" in p.stdout
    p = _cli("scenarios", "show", "gusty", "--scenario-dir", str(mine), cwd=tmp_path)
    assert p.returncode == 0 and tomllib.loads(p.stdout)["wind"]["speed_mps"] == 14.0
    p = _cli("scenarios", "show", "gusty", cwd=tmp_path)
    assert p.returncode == 2 and "scenario not found" in p.stderr
    assert _cli("run", "x", "--scenario-dir", str(tmp_path / "nope"), cwd=tmp_path).returncode == 2
    # By environment variable, before the shipped folder (a same-named file shadows it).
    (mine / "transport_4heli.toml").write_text(text)
    monkeypatch.setenv(data.SCENARIO_PATH_ENV, str(mine))
    assert load_scenario("gusty").wind.speed_mps == 14.0
    assert load_scenario("transport_4heli").trajectory.kind == "hover"
    assert data.known_scenarios()["transport_4heli"] == mine / "transport_4heli.toml"
    monkeypatch.delenv(data.SCENARIO_PATH_ENV)
    assert load_scenario("transport_4heli").trajectory.kind == "transport"


# --------------------------------------------------------------------------- command line


def test_version_and_metadata(tmp_path):
    p = _cli("--version", cwd=tmp_path)
    assert p.returncode == 0 and p.stdout.split() == ["multilift_mj", multilift_mj.__version__]
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert pyproject["license"] == "Apache-2.0" and "version" in pyproject["dynamic"]
    assert pyproject["requires-python"] == ">=3.11"
    assert "Apache License" in (ROOT / "LICENSE").read_text() and "Version 2.0" in (ROOT / "LICENSE").read_text()
    cff = (ROOT / "CITATION.cff").read_text()
    assert f"version: {multilift_mj.__version__}\n" in cff and "license: Apache-2.0" in cff
    assert "Coordinated transport of a slung load by a team of autonomous rotorcraft" in cff
    assert "The Pennsylvania State University" in cff and "year: 2014" in cff


def _commands(parser: argparse.ArgumentParser, prefix: str = ""):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sp in action.choices.items():
                yield f"{prefix}{name}", name, sp
                yield from _commands(sp, f"{prefix}{name} ")


def test_every_command_has_help_an_example_and_shown_defaults():
    parser = build_parser()
    commands = list(_commands(parser))
    assert {"run", "model", "scenarios", "scenarios show", "sweep", "plot", "render"} <= {c for c, _, _ in commands}
    for full, name, sp in commands:
        text = sp.format_help()
        assert sp.description, full
        assert "example:\n  multilift " in text, f"multilift {full}: no example (add one to cli.EXAMPLES)"
        for action in sp._actions:
            if not isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                assert action.help, f"multilift {full}: {action.dest} has no help"
    render = dict((c, sp) for c, _, sp in commands)["render"].format_help()
    assert "(default: 30)" in render and "(default: 1280x720)" in render
    assert set(EXAMPLES) <= {name for _, name, _ in commands}


def test_outputs_go_under_the_current_directory(tmp_path):
    # Plain Python (no numba compile when the sources just changed): this is about where files go.
    p = _cli("run", "hover_mc_cable_angle", "--set", "sim.duration_s=1", "--no-plots", cwd=tmp_path, env={"MULTILIFT_NO_NUMBA": "1"})
    assert p.returncode == 0, p.stderr
    summary = json.loads((tmp_path / "renders" / "hover_mc_cable_angle" / "summary.json").read_text())
    assert summary["scenario"] == "hover_mc_cable_angle"
    assert sweep_execute.DEFAULT_SWEEP_ROOT == Path("renders") / "sweeps"  # relative: under the cwd


# --------------------------------------------------------------------------- sweep workers

GRID = {"cable.angle_deg": [37], "wind.speed_mps": [2, 6]}
OVERRIDES = {"sim.duration_s": 2.0}


def _scenario_copy(folder: Path, extra: str = "") -> Path:
    """hover_mc_cable_angle as `folder/elsewhere.toml`, named "elsewhere", plus `extra` TOML."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "elsewhere.toml"
    text = (data.SCENARIO_DIR / "hover_mc_cable_angle.toml").read_text().replace('name = "hover_mc_cable_angle"', 'name = "elsewhere"')
    path.write_text(text + extra)
    return path


def test_tasks_carry_the_scenario_not_its_path(tmp_path):
    table = tmp_path / "my_table.csv"
    shutil.copy(data.AERO_TABLE, table)
    path = _scenario_copy(tmp_path / "gone", f"\n[aero]\ntable = {json.dumps(str(table))}\n")
    plan = plan_sweep(path, grid=GRID, seeds=1, overrides=OVERRIDES)
    tasks = pickle.loads(pickle.dumps(plan.tasks))
    shutil.rmtree(tmp_path / "gone")
    table.unlink()
    for t in tasks:
        assert str(path) not in json.dumps(t.scenario) and t.aero_table_csv.startswith("# CONEX")
    rec = run_one(tasks[1])
    assert rec["status"] == "ok", rec["error"]
    assert rec["summary"]["scenario"] == "elsewhere" and rec["values"] == {"cable.angle_deg": 37.0, "wind.speed_mps": 6.0}


@pytest.mark.slow  # a Dask LocalCluster: ~17 s on 2 shared cores (make test-slow, CI)
def test_dask_workers_without_the_scenario_file_match_a_local_sweep(tmp_path, monkeypatch):
    """A Dask cluster named by its scheduler file; the scenario file is deleted once the
    sweep is planned, so the workers can only have what the tasks carry."""
    distributed = pytest.importorskip("distributed")
    path = _scenario_copy(tmp_path / "scen")
    local = run_sweep(path, grid=GRID, seeds=1, overrides=OVERRIDES, workers=1, out_dir=tmp_path / "local", progress=False)

    real_plan = sweep_execute.plan_sweep

    def plan_then_delete(*args, **kwargs):
        plan = real_plan(*args, **kwargs)
        path.unlink()
        return plan

    monkeypatch.setattr(sweep_execute, "plan_sweep", plan_then_delete)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        sched = tmp_path / "scheduler.json"
        sched.write_text(json.dumps({"address": cluster.scheduler_address}))
        remote = run_sweep(path, grid=GRID, seeds=1, overrides=OVERRIDES, scheduler=str(sched), out_dir=tmp_path / "dask", progress=False)
    assert not path.exists() and remote.n_ok == 2
    assert cluster.scheduler_address in json.loads(remote.manifest.read_text())["executor"]

    def rows(p: Path) -> list[dict[str, str]]:
        with open(p, newline="") as fh:
            return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in csv.DictReader(fh)]

    assert rows(local.results_csv) == rows(remote.results_csv)


# --------------------------------------------------------------------------- numba cache


def test_numba_cache_leaves_a_read_only_installation_alone(tmp_path, monkeypatch):
    pkg = tmp_path / "site-packages" / "multilift_mj"
    (pkg / "__pycache__").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(jit, "_PACKAGE", pkg)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    real_access = os.access
    monkeypatch.setattr(jit.os, "access", lambda p, mode: False if Path(p) == pkg / "__pycache__" else real_access(p, mode))
    got = jit._cache_dir()
    assert got.parent == tmp_path / "cache" / "multilift_mj" and got.name.startswith("numba-")
    assert list((pkg / "__pycache__").iterdir()) == []


# --------------------------------------------------------------------------- the wheel


@pytest.mark.slow
def test_wheel_installs_and_runs(tmp_path):
    """Build sdist and wheel, install the wheel into a fresh venv, run it from an empty
    folder (needs PyPI for the dependencies; minutes)."""
    p = subprocess.run(["bash", str(ROOT / ".ci" / "wheel_check.sh"), str(tmp_path)], capture_output=True, text=True, timeout=3600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]


def test_toml_text_round_trips_awkward_values():
    from multilift_mj import toml_text

    doc = {
        "a": {"s": 'quote " backslash \\ tab \t newline \n α° \x7f', "n": float("nan"), "i": float("inf"), "m": -float("inf"),
              "f": 1e-05, "big": 12345678901234, "b": False, "empty": [], "list": [1.5, "x"], "t": (1.0, 2.0)},
        "sweep": {"grid": {"cable.angle_deg": [33, 35], "wind speed": [2.0]}, "none": {}},
    }
    back = tomllib.loads(toml_text.dumps(doc, header="two\nlines"))
    assert json.dumps(back, sort_keys=True) == json.dumps(json.loads(json.dumps(doc)), sort_keys=True)
