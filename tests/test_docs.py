"""The docs site cannot rot: the getting-started and RL pages' code runs, the configuration
reference covers every scenario key, and (where MkDocs is installed) the site builds strictly."""

from __future__ import annotations

import dataclasses
import importlib.util
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
mktestdocs = pytest.importorskip("mktestdocs")  # the dev extra installs it


def _hook():
    spec = importlib.util.spec_from_file_location("config_reference", DOCS / "hooks" / "config_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _bash_in(folder: Path):
    """mktestdocs' bash executor, in `folder`, with `multilift` the package under test."""
    multilift = f'multilift() {{ {shlex.quote(sys.executable)} -m multilift_mj "$@"; }}\n'

    def run(source: str) -> None:
        subprocess.run(
            ["bash", "-e", "-c", multilift + source], cwd=folder, check=True, stdin=subprocess.DEVNULL
        )

    return run


@pytest.mark.parametrize("page", ["getting-started.md", "rl.md"])
def test_python_blocks_of_the_page_run(page, tmp_path, monkeypatch):
    if page == "rl.md":
        for mod in ("gymnasium", "pettingzoo", "shimmy", "dm_control"):
            pytest.importorskip(mod)
    monkeypatch.chdir(tmp_path)
    mktestdocs.check_md_file(DOCS / page, memory=True, lang="python")


def test_bash_blocks_of_getting_started_run(tmp_path, monkeypatch):
    monkeypatch.setitem(mktestdocs.__main__._executors, "bash", _bash_in(tmp_path))
    mktestdocs.check_md_file(DOCS / "getting-started.md", lang="bash")
    renders = tmp_path / "renders"
    assert (renders / "hover_mc_cable_angle" / "summary.json").is_file() and (
        renders / "mine" / "summary.json"
    ).is_file()
    assert (tmp_path / "hover.csv").read_text().split("\n", 1)[0].count("payload_euler_psi") == 1


def test_configuration_reference_lists_every_key_with_its_default():
    from multilift_mj.config import Scenario

    page = _hook().config_reference()
    for sec in dataclasses.fields(Scenario):
        if sec.name in ("source", "faults"):
            continue
        for f in dataclasses.fields(sec.default_factory()):
            assert f"| `{sec.name}.{f.name}` |" in page, f"{sec.name}.{f.name} missing"
    assert "| `sim.physics_dt_s` | float | `0.005` | s | Physics step." in page
    assert "| `cable.damping_ns_per_m` | float | `nan` | N·s/m |" in page


def test_site_builds_in_strict_mode(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings")
    p = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "formation.layout" in (tmp_path / "site" / "configuration" / "index.html").read_text()
