"""Command-line interface: ``multilift <command> …`` (SPEC §5–§10).

Every subcommand imports its module lazily, so `multilift run` starts fast.

Exit status: 0 success (an unstable run is a result, not a failure), 1 internal
failure, 2 bad input (one line naming file, key and value; nothing written).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any, Sequence

from multilift_mj import __version__, cli_support, outputs
from multilift_mj.cli_support import ANALYZE_JSON, analysis_report, fmt_factor, run_folder, sweep_folder
from multilift_mj.config import ConfigError, load_scenario, parse_override
from multilift_mj.data import SCENARIO_PATH_ENV
from multilift_mj.run_folder import RunFolderError
from multilift_mj.seeds import SeedError, check_optional_seed, check_seed

#: Largest video frame side, px (MuJoCo's offscreen buffer; 8K).
MAX_VIDEO_SIDE = 8192


class UsageError(Exception):
    """Bad command-line value: reported like a ConfigError (exit 2)."""


def _overrides(items: Sequence[str] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for text in items or []:
        k, v = parse_override(text)
        out[k] = v
    return out


def _progress(total: float, desc: str):
    """A tqdm bar on a TTY, silent otherwise; returns (callback, close)."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=round(total, 2), desc=desc, unit="sim s", leave=False, bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} {unit} [{elapsed}<{remaining}]")
    last = [0.0]

    def cb(t: float) -> None:
        if t - last[0] >= 1.0:
            bar.update(t - last[0])
            last[0] = t

    return cb, bar.close


# --- checks before any work (SPEC §11): exit 2, one line, nothing written -------------


def _scenario(name: str, sets: Sequence[str] | None) -> Any:
    """The scenario, validated, and its file inputs (the aero table) read in full."""
    sc = load_scenario(name, _overrides(sets))
    if sc.aero.enabled and sc.aero.table:
        from multilift_mj.physics.aero import table_problem

        problem = table_problem(sc.aero.table)
        if problem is not None:
            raise ConfigError(f"{sc.source}: aero.table = {sc.aero.table!r}: {problem}")
    return sc


def _number(name: str, v: float, lo: float, hi: float, lo_open: bool = False) -> None:
    """--name must be a finite number in [lo, hi] ((lo, hi] with lo_open)."""
    import math

    if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi):
        raise UsageError(f"--{name} = {v}: must be a finite number in {'(' if lo_open else '['}{lo:g}, {hi:g}]")


def _out_dir(path: Path, what: str = "--out") -> Path:
    from multilift_mj import storage

    storage.check_output_dir(path, what)
    return path


def _out_file(path: str | None, what: str = "-o") -> None:
    if path:
        from multilift_mj import storage

        storage.check_output_file(path, what)


def _write_text_output(path: str, text: str) -> None:
    """`text` to a file (through a symlink or into a device or FIFO), or stdout for "-"."""
    if path == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        from multilift_mj.storage import write_text

        write_text(path, text)


def _check_gl(a: argparse.Namespace) -> None:
    """Commands that render: the GL backend must work (said before any simulation runs).
    The others never render: a MUJOCO_GL whose library is missing is dropped for them."""
    renders = a.func is cmd_render or (a.func is cmd_run and a.video)
    problem = cli_support.gl_problem()
    if problem is not None and renders:
        raise UsageError(problem)
    if problem is not None and "mujoco" not in sys.modules:
        os.environ.pop("MUJOCO_GL", None)
    if renders:
        from multilift_mj import render

        try:
            render.select_gl_backend()
        except render.RenderError as e:
            raise UsageError(str(e)) from None


class _StopSignals:
    """While the body runs, SIGTERM is handled as Ctrl-C (SIGINT: whatever handles that
    at the time, e.g. `Simulation.run`'s stop request), and a Ctrl-C is remembered, so a
    library that turns the KeyboardInterrupt into another error (ffmpeg's pipe in
    mediapy) is still reported as an interruption (exit 130)."""

    def __init__(self) -> None:
        self.seen = False
        self._old: dict[int, Any] = {}

    def __enter__(self) -> "_StopSignals":
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            self._old[signal.SIGINT] = signal.signal(signal.SIGINT, self._int)
            self._old[signal.SIGTERM] = signal.signal(signal.SIGTERM, self._term)
        return self

    def _int(self, signum: int, frame: Any) -> None:  # noqa: ARG002
        self.seen = True
        raise KeyboardInterrupt

    def _term(self, signum: int, frame: Any) -> None:  # noqa: ARG002
        import signal

        os.kill(os.getpid(), signal.SIGINT)

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        import signal

        for sig, old in self._old.items():
            signal.signal(sig, old)
        self.seen = self.seen or exc_type is KeyboardInterrupt
        if exc_type is not None and exc_type is not KeyboardInterrupt and self.seen:
            raise KeyboardInterrupt from None
        return False


def _fmt(v: Any, spec: str) -> str:
    return format(v, spec) if isinstance(v, (int, float)) else "n/a"


def cmd_run(a: argparse.Namespace) -> int:
    sc = _scenario(a.scenario, a.set)
    check_optional_seed(a.seed, "--seed")
    from multilift_mj import storage as io

    out = run_folder(a.out, a.scenario, a.overwrite)
    io.check_run_dir(out)  # before the simulation, not after it
    outputs.refuse_inputs(out, outputs.scenario_inputs(a.scenario, sc), "--out", folder="replaced")
    from multilift_mj.run import run_scenario

    with _StopSignals():
        cb, close = _progress(sc.sim.duration_s, sc.scenario.name)
        try:
            result = run_scenario(sc, seed=a.seed, progress=cb, keep_on_interrupt=True)
        finally:
            close()
        io.write_run(out, result)
        s = result.summary
        print(
            f"{sc.scenario.name}: stability {s['stability_code']} ({s['stability_reason']}), "
            f"mean/max pos err {_fmt(s['mean_pos_err_m'], '.3f')}/{_fmt(s['max_pos_err_m'], '.3f')} m, "
            f"mean/max att err {_fmt(s['mean_att_err_deg'], '.3f')}/{_fmt(s['max_att_err_deg'], '.3f')} deg, "
            f"tension {_fmt(s['min_tension_N'], '.0f')}..{_fmt(s['max_tension_N'], '.0f')} N, min separation {_fmt(s['min_separation_m'], '.1f')} m"
            f"{' (closer than control.min_separation_m)' if s.get('separation_violated') else ''}, "
            f"{'above load capacity on cables ' + str(s['capacity_exceeded_cables']) + ', ' if s.get('capacity_exceeded') else ''}"
            f"{fmt_factor(s['realtime_factor'])}x real time"
        )
        if not a.no_plots:
            from multilift_mj.plots import plot_run

            plot_run(out)
        if a.video:
            print(f"wrote {render_video(out)}")
    print(f"wrote {out}")
    if result.summary.get("interrupted"):
        print("multilift: interrupted: the run so far was written", file=sys.stderr)
        return 130
    return 0


def cmd_model(a: argparse.Namespace) -> int:
    sc = _scenario(a.scenario, a.set)
    _out_file(a.output)
    outputs.refuse_inputs(a.output, outputs.scenario_inputs(a.scenario, sc))
    from multilift_mj.model import model_xml
    from multilift_mj.run import Simulation

    xml = model_xml(Simulation(sc).spec)
    _write_text_output(a.output or "-", xml)
    return 0


def cmd_scenarios(a: argparse.Namespace) -> int:
    from multilift_mj import catalog

    if a.action == "show":
        overrides = _overrides(a.set)
        sys.stdout.write(catalog.resolved_toml(load_scenario(a.scenario, overrides), overrides))
    else:
        sys.stdout.write(catalog.table())
    return 0




def _run_dir(path: str, *need: str) -> Path:
    """A run folder, checked as a whole (`run_folder.load_run_folder`; `need`: arrays it also uses)."""
    from multilift_mj.run_folder import load_run_folder

    load_run_folder(path, need=need)
    return Path(path)


def cmd_plot(a: argparse.Namespace) -> int:
    from multilift_mj.plots import plot_run

    run_dir = _run_dir(a.run_dir)
    _out_dir(run_dir / "plots", "plots folder")
    paths = plot_run(run_dir)
    print(f"wrote {len(paths)} plots to {Path(a.run_dir) / 'plots'}")
    return 0


def render_video(run_dir: Path, output=None, camera=None, fps: int = 30, size: str = "1280x720", speed=None,
                 overwrite: bool = False) -> Path:
    from multilift_mj import render

    _number("fps", fps, 0, 1000, lo_open=True)
    if speed is not None:
        _number("speed", speed, 0, 1e6, lo_open=True)
    _out_file(output or str(Path(run_dir) / "video.mp4"))
    outputs.refuse_inputs(output, outputs.run_inputs(run_dir))
    if output == "-":
        raise UsageError("-o -: a video cannot go to standard output; give a file")
    try:
        wh = render.parse_size(size)
        if max(wh) > MAX_VIDEO_SIDE:
            raise ValueError(f"--size {size}: at most {MAX_VIDEO_SIDE} pixels a side")
        _out_file(output)
        output = cli_support.video_target(output, run_dir, overwrite)  # after every check
        return render.render_run(run_dir, output=output, camera=camera, fps=fps, size=wh, speed=speed)
    except (ValueError, FileNotFoundError) as e:
        raise UsageError(str(e)) from None
    except render.RenderError as e:
        raise UsageError(str(e)) from None


def cmd_render(a: argparse.Namespace) -> int:
    run_dir = _run_dir(a.run_dir, "qpos")
    with _StopSignals():  # Ctrl-C: exit 130, the partial video is removed (storage.atomic_path)
        out = render_video(run_dir, a.output, a.camera, a.fps, a.size, a.speed, a.overwrite)
    print(f"wrote {out}")
    return 0


def cmd_wind(a: argparse.Namespace) -> int:
    from multilift_mj.studies.wind_spectrum import wind_command

    for name, hi in (("W20", 100.0), ("duration", 1e7), ("dt", 10.0)):
        _number(name, getattr(a, name), 0.0, hi, lo_open=True)
    _number("airspeed", a.airspeed, 0.0, 1000.0)
    _number("altitude", a.altitude, 0.0, 1e5)
    if a.duration / a.dt > 1e7:
        raise UsageError(f"--duration = {a.duration} with --dt = {a.dt}: {a.duration / a.dt:.3g} samples, at most 1e7")
    check_seed(a.seed, "--seed")
    out = _out_dir(cli_support.result_folder(a, "wind", "wind.npz", "wind series"))
    path = wind_command(a.W20, a.altitude, a.airspeed, a.duration, a.dt, a.seed, out)
    print(f"wrote {path} and {path.parent / 'wind_psd.png'}")
    return 0


def cmd_analyze(a: argparse.Namespace) -> int:
    from multilift_mj import studies as analysis

    out = _out_dir(cli_support.result_folder(a, "analysis", ANALYZE_JSON[a.study], f"{a.study} study"))
    if a.study == "geometry":
        res = analysis.geometry_study(out)
    elif a.study == "controllability":
        res = analysis.controllability_study(out)
    elif a.study == "li2014-rule":
        from multilift_mj.studies.li2014_rule import rule_study

        _scenario(a.scenario, None)  # bad name or file: one line, exit 2
        res = rule_study(out, a.scenario)
    else:
        from multilift_mj.studies.response import moment_response_study

        _scenario(a.scenario, None)  # bad name or file: one line, exit 2
        res = moment_response_study(out, a.scenario)
    print(analysis_report(a.study, out, res))
    return 0


def cmd_validate(a: argparse.Namespace) -> int:
    from multilift_mj.validation import run_validation

    out = _out_dir(cli_support.result_folder(a, "validation", "report.json", "validation"))
    run_validation(out, quick=a.quick)
    print(f"wrote {out / 'report.json'}")
    return 0


def cmd_sweep(a: argparse.Namespace) -> int:
    from multilift_mj.sweep import parse_grid_arg, run_sweep

    grid = dict(parse_grid_arg(g) for g in a.grid) if a.grid else None
    if a.seeds is not None and a.seeds < 1:
        raise UsageError(f"--seeds = {a.seeds}: must be >= 1")
    if a.workers is not None and a.workers < 1:
        raise UsageError(f"--workers = {a.workers}: must be >= 1")
    res = run_sweep(
        a.scenario,
        grid=grid,
        seeds=a.seeds,
        overrides=_overrides(a.set),
        workers=a.workers,
        scheduler=a.scheduler,
        resume=a.resume,
        overwrite=a.overwrite,
        out_dir=sweep_folder(a),
    )
    print(f"{res.n_ok} ok, {res.n_failed} failed, {res.n_skipped} skipped in {res.wall_s:.0f} s; wrote {res.out_dir}")
    return 1 if res.n_failed else 0  # everything is written; scripts can still notice failures


def cmd_study(a: argparse.Namespace) -> int:
    from multilift_mj.studies import li2014
    from multilift_mj.sweep import parse_grid_arg

    designs = li2014.check_designs(d.strip() for d in a.designs.split(","))
    if a.seeds is not None and a.seeds < 1:
        raise UsageError(f"--seeds = {a.seeds}: must be >= 1")
    if a.workers is not None and a.workers < 1:
        raise UsageError(f"--workers = {a.workers}: must be >= 1")
    grids: dict[str, dict[str, list]] = {}
    for text in a.grid or []:  # hidden: EXPERIMENT:KEY=V1,V2 (reduced studies, for tests)
        exp, sep, rest = text.partition(":")
        if not sep:
            raise UsageError(f"--grid {text!r}: expected EXPERIMENT:KEY=V1,V2,…")
        key, values = parse_grid_arg(rest)
        grids.setdefault(exp, {})[key] = values
    if a.sensitivity:  # studies/li2014_sensitivity.py; --grid replaces its cells
        from multilift_mj.studies.li2014_sensitivity import run_from_cli

        return run_from_cli(a.out, a.seeds, a.workers, a.scheduler, _overrides(a.set), grids)
    res = li2014.run_study(
        Path(a.out) if a.out else None,
        designs=designs,
        seeds=a.seeds,
        workers=a.workers,
        scheduler=a.scheduler,
        overrides=_overrides(a.set),
        grids=grids,
        plots=not a.no_plots,
    )
    print(f"study {li2014.STUDY}: {res.wall_s:.0f} s, {res.n_failed} failed run(s); wrote {res.report} and {res.study_json}")
    return 1 if res.n_failed else 0  # everything is written; scripts can still notice failures


def cmd_bench(a: argparse.Namespace) -> int:
    if not 1 <= a.repeats <= 1000:
        raise UsageError(f"--repeats = {a.repeats}: must be in [1, 1000]")
    _out_file(a.out, "--out")
    from multilift_mj.bench import run_bench

    if a.sweep_runs < 0 or not 1 <= a.workers <= 256:
        raise UsageError(f"--sweep-runs = {a.sweep_runs}, --workers = {a.workers}: need runs >= 0 and 1 <= workers <= 256")
    res = run_bench(repeats=a.repeats, quick=a.quick, sweep_runs=a.sweep_runs, workers=a.workers)
    text = json.dumps(res, indent=2)
    print(text)
    if a.out and a.out != "-":  # "-": standard output, where it went already
        _write_text_output(a.out, text + "\n")
    return 0


SCENARIO_HELP = "scenario name (`multilift scenarios` lists them) or path to a .toml file"
RUN_DIR_HELP = "a run folder written by `multilift run`"

#: One example per command (shown at the end of its --help).
EXAMPLES = {
    "run": "multilift run hover_mc_cable_angle --set sim.duration_s=5 --no-plots",
    "model": "multilift model transport_4heli -o transport_4heli.xml",
    "compile": "multilift compile",
    "scenarios": "multilift scenarios show transport_4heli > my_transport.toml",
    "show": "multilift scenarios show hover_mc_cable_angle --set cable.angle_deg=35",
    "plot": "multilift plot renders/hover_mc_cable_angle",
    "render": "multilift render renders/transport_4heli --camera overview --speed 20",
    "wind": "multilift wind --W20 15 --altitude 10 --duration 600 --out wind15",
    "analyze": "multilift analyze moment-response --scenario transport_4heli",
    "validate": "multilift validate --quick",
    "sweep": "multilift sweep hover_mc_cable_angle --grid wind.speed_mps=4,12 --seeds 5 --workers 2",
    "bench": "multilift bench --quick --repeats 1",
    "study": "multilift study li2014 --designs anchored --seeds 5 --workers 2",
    "li2014": "multilift study li2014 --designs li2014,anchored --seeds 5 --workers 2 --out renders/studies/li2014_k5",
}


class _Help(argparse.RawDescriptionHelpFormatter):
    """Shows each option's default (where it has one) and keeps the examples' lines."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.option_strings and action.default not in (None, False, argparse.SUPPRESS) and "default" not in text:
            text += " (default: %(default)s)"
        return text


def _finish_help(parser: argparse.ArgumentParser) -> None:
    """Every command: the formatter above, its one-line help as description, its example,
    and --scenario-dir where it takes a scenario."""
    for action in parser._actions:
        if not isinstance(action, argparse._SubParsersAction):
            continue
        helps = {c.dest: c.help for c in action._choices_actions}
        for name, sp in action.choices.items():
            sp.formatter_class = _Help
            sp.description = sp.description or helps.get(name)
            if sp.epilog is None and name in EXAMPLES:
                sp.epilog = f"example:\n  {EXAMPLES[name]}"
            takes_scenario = name == "scenarios" or any(a.dest == "scenario" for a in sp._actions)
            if takes_scenario and not any(a.dest == "scenario_dir" for a in sp._actions):
                sp.add_argument(  # SUPPRESS: a subcommand's absent option keeps its parent's value
                    "--scenario-dir", action="append", metavar="DIR", default=argparse.SUPPRESS,
                    help=f"also look scenario names up in DIR, before the shipped ones (repeatable; or ${SCENARIO_PATH_ENV})",
                )
            _finish_help(sp)


def _use_scenario_dirs(a: argparse.Namespace) -> None:
    dirs = getattr(a, "scenario_dir", None) or []
    for d in dirs:
        if not Path(d).is_dir():
            raise UsageError(f"--scenario-dir {d}: not a folder")
    if dirs:
        os.environ[SCENARIO_PATH_ENV] = os.pathsep.join([*dirs, *filter(None, [os.environ.get(SCENARIO_PATH_ENV)])])


def _register_tools(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="re-draw the plots of a run folder")
    p.add_argument("run_dir", help=RUN_DIR_HELP)
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("render", help="render video.mp4 of a saved run (replays qpos)")
    p.add_argument("run_dir", help=RUN_DIR_HELP)
    p.add_argument("-o", "--output", help="video file (default RUN_DIR/video.mp4)")
    p.add_argument("--camera", help="camera name: chase (default), overview, top")
    p.add_argument("--fps", type=int, default=30, help="video frames per second")
    p.add_argument("--size", default="1280x720", help="WxH, even numbers")
    p.add_argument("--speed", type=float, help="playback speed-up (default: ~60 s of video)")
    cli_support.add_overwrite(p, "video", "video-2.mp4, …")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("wind", help="generate a Dryden turbulence realisation and its PSD check")
    p.add_argument("--W20", type=float, default=15.0, help="wind speed at 20 ft, m/s")
    p.add_argument("--altitude", type=float, default=10.0, help="m above ground")
    p.add_argument("--airspeed", type=float, default=10.0, help="m/s")
    p.add_argument("--duration", type=float, default=600.0, help="s")
    p.add_argument("--dt", type=float, default=0.02, help="s")
    p.add_argument("--seed", type=int, default=0, help="random seed of the realisation")
    cli_support.add_out(p, "wind")
    p.set_defaults(func=cmd_wind)

    p = sub.add_parser("analyze", help="attachment geometry, cable-force controllability, moment realisation, the li2014 gain rule")
    p.add_argument("study", choices=["geometry", "controllability", "moment-response", "li2014-rule"], help="which study to run")
    p.add_argument("--scenario", default="transport_4heli", help="for moment-response and li2014-rule (default transport_4heli)")
    cli_support.add_out(p, "analysis")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("validate", help="hand-written equations of motion vs MuJoCo")
    cli_support.add_out(p, "validation")
    p.add_argument("--quick", action="store_true", help="reduced check (as in the tests)")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("sweep", help="Monte Carlo sweep over a scenario grid")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("--workers", type=int, help="local processes (default: cores)")
    p.add_argument("--scheduler", help="Dask: a scheduler address tcp://host:8786, a scheduler file, or 'local' (a throwaway local cluster); default: local processes")
    p.add_argument("--resume", action="store_true", help="run only what is missing (failed runs are retried)")
    p.add_argument("--overwrite", action="store_true", help="start afresh in a folder that holds an earlier sweep")
    p.add_argument("--seeds", type=int, help="replicates per cell (default: scenario [sweep].seeds)")
    p.add_argument("--grid", action="append", metavar="KEY=V1,V2,...", help="swept key and values (repeatable)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    p.add_argument("--out", help="folder (default ./renders/sweeps/<scenario>/)")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("bench", help="performance benchmark (JSON)")
    p.add_argument("-o", "--out", help="also write the JSON here")
    p.add_argument("--repeats", type=int, default=3, help="repeats per measurement (the median is reported)")
    p.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    p.add_argument("--sweep-runs", type=int, default=1400, help="runs of the sweep section (cable-angle grid, whole replicates of its 70 cells; 0 skips it; --quick: 70)")
    p.add_argument("--workers", type=int, default=2, help="local processes of the sweep section")
    p.set_defaults(func=cmd_bench)


def _register_study(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("study", help="re-run a published study and compare (li2014: the source study's experiments, per design)")
    ss = s.add_subparsers(dest="study", metavar="{li2014}", required=True)
    p = ss.add_parser(
        "li2014",
        help="cable-angle and stiffness Monte Carlo, both transports, the step gust; report.md beside the published values",
    )
    p.add_argument("--designs", default="li2014,anchored", help="control.design values to run, comma-separated, in report order")
    p.add_argument("--seeds", type=int, help="replicates per Monte Carlo cell (default: the scenarios' 20, as published)")
    p.add_argument("--workers", type=int, help="local processes (default: cores)")
    p.add_argument("--scheduler", help="Dask: a scheduler address tcp://host:8786, a scheduler file, or 'local'; default: local processes")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key in every run (repeatable; not control.design)")
    p.add_argument("--no-plots", action="store_true", help="skip the plots of the single runs")
    p.add_argument("--out", help="study folder; run again with the same options to resume (default ./renders/studies/li2014/)")
    p.add_argument("--grid", action="append", help=argparse.SUPPRESS)  # EXPERIMENT:KEY=V1,V2: a reduced study (tests)
    p.add_argument("--sensitivity", action="store_true", help="instead: the li2014 design over the readings the source leaves open, on a "
                   "subset of cells, into OUT/sensitivity/ (docs/li2014-study.md; default --seeds 2)")  # fmt: skip
    p.set_defaults(func=cmd_study)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="multilift",
        description="Cooperative multi-helicopter slung-load transport in MuJoCo. `multilift COMMAND --help` tells more.",
        epilog=(
            "examples:\n  multilift scenarios\n  " + EXAMPLES["run"] + "\n  " + EXAMPLES["sweep"] + "\n"
            f"outputs go under ./renders/ of the current directory unless --out says otherwise;\n"
            f"${SCENARIO_PATH_ENV} names your own scenario folders"
        ),
        formatter_class=_Help,
    )
    p.add_argument("--version", action="version", version=f"multilift_mj {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scenario headless and write its run folder")
    r.add_argument("scenario", help=SCENARIO_HELP)
    r.add_argument("--out", help="run folder (default ./renders/<file name>/; NAME-2, … if it holds a run)")
    r.add_argument("--seed", type=int, help="override sim.seed")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    r.add_argument("--no-plots", action="store_true", help="skip the plots")
    r.add_argument("--video", action="store_true", help="render video.mp4 after the run")
    cli_support.add_overwrite(r, "run in the folder", "NAME-2, NAME-3, …")
    r.set_defaults(func=cmd_run)

    cli_support.register_compile(sub)

    m = sub.add_parser("model", help="write the scenario's MJCF")
    m.add_argument("scenario", help=SCENARIO_HELP)
    m.add_argument("-o", "--output", help="file (default: stdout)")
    m.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    m.set_defaults(func=cmd_model)

    s = sub.add_parser("scenarios", help="list the scenarios (shipped and your own); `scenarios show NAME` prints one in full")
    ss = s.add_subparsers(dest="action", metavar="{show}")
    sh = ss.add_parser("show", help="print a scenario's resolved TOML: every key, defaults included (copy it, edit it, run it by path)")
    sh.add_argument("scenario", help=SCENARIO_HELP)
    sh.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    s.set_defaults(func=cmd_scenarios, action=None)

    _register_tools(sub)
    from multilift_mj import cli_results  # view, export

    cli_results.register(sub, SCENARIO_HELP, RUN_DIR_HELP)
    EXAMPLES.update(cli_results.EXAMPLES)
    _register_study(sub)
    _finish_help(p)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    a = parser.parse_args(argv)
    from multilift_mj.storage import OutputError

    try:
        _use_scenario_dirs(a)
        _check_gl(a)
        return int(a.func(a) or 0)
    except (ConfigError, UsageError, OutputError, RunFolderError, SeedError) as e:
        print(f"multilift: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("multilift: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # internal failure: one line, exit 1
        if os.environ.get("MULTILIFT_DEBUG"):
            raise
        print(f"multilift: internal error: {type(e).__name__}: {e} (set MULTILIFT_DEBUG=1 for a traceback)", file=sys.stderr)
        return 1
