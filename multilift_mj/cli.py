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

from multilift_mj.config import ConfigError, load_scenario, parse_override

REPO_ROOT = Path(__file__).resolve().parents[1]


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


def cmd_run(a: argparse.Namespace) -> int:
    sc = load_scenario(a.scenario, _overrides(a.set))
    if a.seed is not None and a.seed < 0:
        raise UsageError(f"--seed = {a.seed}: must be >= 0")
    from multilift_mj import storage as io
    from multilift_mj.run import run_scenario

    out = Path(a.out) if a.out else REPO_ROOT / "renders" / sc.scenario.name
    cb, close = _progress(sc.sim.duration_s, sc.scenario.name)
    try:
        result = run_scenario(sc, seed=a.seed, progress=cb, keep_on_interrupt=True)
    finally:
        close()
    io.write_run(out, result)
    s = result.summary
    print(
        f"{sc.scenario.name}: stability {s['stability_code']} ({s['stability_reason']}), "
        f"mean/max pos err {s['mean_pos_err_m']:.3f}/{s['max_pos_err_m']:.3f} m, "
        f"mean/max att err {s['mean_att_err_deg']:.3f}/{s['max_att_err_deg']:.3f} deg, "
        f"tension {s['min_tension_N']:.0f}..{s['max_tension_N']:.0f} N, min separation {s['min_separation_m']:.1f} m, "
        f"{s['realtime_factor']:.0f}x real time"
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
    sc = load_scenario(a.scenario, _overrides(a.set))
    from multilift_mj.model import model_xml
    from multilift_mj.run import Simulation

    xml = model_xml(Simulation(sc).spec)
    if a.output:
        from multilift_mj.storage import write_text

        write_text(a.output, xml)
    else:
        sys.stdout.write(xml)
    return 0




def _run_dir(path: str) -> Path:
    p = Path(path)
    if not (p / "timeseries.npz").is_file():
        raise UsageError(f"{p}: not a run folder (no timeseries.npz; make one with `multilift run`)")
    return p


def cmd_plot(a: argparse.Namespace) -> int:
    from multilift_mj.plots import plot_run

    paths = plot_run(_run_dir(a.run_dir))
    print(f"wrote {len(paths)} plots to {Path(a.run_dir) / 'plots'}")
    return 0


def render_video(run_dir: Path, output=None, camera=None, fps: int = 30, size: str = "1280x720", speed=None) -> Path:
    from multilift_mj import render

    try:
        wh = render.parse_size(size)
        if fps <= 0:
            raise ValueError(f"--fps = {fps}: must be > 0")
        if speed is not None and speed <= 0:
            raise ValueError(f"--speed = {speed}: must be > 0")
        return render.render_run(run_dir, output=output, camera=camera, fps=fps, size=wh, speed=speed)
    except (ValueError, FileNotFoundError) as e:
        raise UsageError(str(e)) from None
    except render.RenderError as e:
        raise UsageError(str(e)) from None


def cmd_render(a: argparse.Namespace) -> int:
    out = render_video(_run_dir(a.run_dir), a.output, a.camera, a.fps, a.size, a.speed)
    print(f"wrote {out}")
    return 0


def cmd_wind(a: argparse.Namespace) -> int:
    from multilift_mj.studies.wind_spectrum import wind_command

    for name in ("W20", "duration", "dt"):
        v = getattr(a, name)
        if not v > 0:
            raise UsageError(f"--{name} = {v}: must be > 0")
    if a.airspeed < 0 or a.altitude < 0:
        raise UsageError("--airspeed and --altitude must be >= 0")
    out = Path(a.out) if a.out else REPO_ROOT / "renders" / "wind"
    path = wind_command(a.W20, a.altitude, a.airspeed, a.duration, a.dt, a.seed, out)
    print(f"wrote {path} and {path.parent / 'wind_psd.png'}")
    return 0


def cmd_analyze(a: argparse.Namespace) -> int:
    from multilift_mj import studies as analysis

    out = Path(a.out) if a.out else REPO_ROOT / "renders" / "analysis"
    if a.study == "geometry":
        res = analysis.geometry_study(out)
    elif a.study == "controllability":
        res = analysis.controllability_study(out)
    else:
        from multilift_mj.config import load_scenario
        from multilift_mj.studies.response import moment_response_study

        load_scenario(a.scenario)  # bad name: one line, exit 2
        res = moment_response_study(out, a.scenario)
    print(json.dumps(res, indent=2, default=str)[:4000])
    print(f"wrote {out}")
    return 0


def cmd_validate(a: argparse.Namespace) -> int:
    from multilift_mj.validation import run_validation

    out = Path(a.out) if a.out else REPO_ROOT / "renders" / "validation"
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
        out_dir=Path(a.out) if a.out else None,
    )
    print(f"{res.n_ok} ok, {res.n_failed} failed, {res.n_skipped} skipped in {res.wall_s:.0f} s; wrote {res.out_dir}")
    return 1 if res.n_failed else 0  # everything is written; scripts can still notice failures


def cmd_bench(a: argparse.Namespace) -> int:
    from multilift_mj.bench import run_bench

    res = run_bench(repeats=a.repeats, quick=a.quick)
    text = json.dumps(res, indent=2)
    print(text)
    if a.out:
        from multilift_mj.storage import write_text

        write_text(a.out, text + "\n")
    return 0


def _register_tools(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="re-draw the plots of a run folder")
    p.add_argument("run_dir")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("render", help="render video.mp4 of a saved run (replays qpos)")
    p.add_argument("run_dir")
    p.add_argument("-o", "--output", help="video file (default RUN_DIR/video.mp4)")
    p.add_argument("--camera", help="camera name: chase (default), overview, top")
    p.add_argument("--fps", type=int, default=30)
    p.add_argument("--size", default="1280x720", help="WxH, even numbers")
    p.add_argument("--speed", type=float, help="playback speed-up (default: ~60 s of video)")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("wind", help="generate a Dryden turbulence realisation and its PSD check")
    p.add_argument("--W20", type=float, default=15.0, help="wind speed at 20 ft, m/s")
    p.add_argument("--altitude", type=float, default=10.0, help="m above ground")
    p.add_argument("--airspeed", type=float, default=10.0, help="m/s")
    p.add_argument("--duration", type=float, default=600.0, help="s")
    p.add_argument("--dt", type=float, default=0.02, help="s")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="folder (default renders/wind)")
    p.set_defaults(func=cmd_wind)

    p = sub.add_parser("analyze", help="attachment geometry, cable-force controllability, moment realisation")
    p.add_argument("study", choices=["geometry", "controllability", "moment-response"])
    p.add_argument("--scenario", default="transport_4heli", help="for moment-response (default transport_4heli)")
    p.add_argument("--out", help="folder (default renders/analysis)")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("validate", help="hand-written equations of motion vs MuJoCo")
    p.add_argument("--out", help="folder (default renders/validation)")
    p.add_argument("--quick", action="store_true", help="reduced check (as in the tests)")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("sweep", help="Monte Carlo sweep over a scenario grid")
    p.add_argument("scenario")
    p.add_argument("--workers", type=int, help="local processes (default: cores)")
    p.add_argument("--scheduler", help="Dask scheduler address tcp://host:8786 (or 'local')")
    p.add_argument("--resume", action="store_true", help="run only what is missing (failed runs are retried)")
    p.add_argument("--overwrite", action="store_true", help="start afresh in a folder that holds an earlier sweep")
    p.add_argument("--seeds", type=int, help="replicates per cell (default: scenario [sweep].seeds)")
    p.add_argument("--grid", action="append", metavar="KEY=V1,V2,...", help="swept key and values (repeatable)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    p.add_argument("--out", help="folder (default renders/sweeps/<scenario>)")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("bench", help="performance benchmark (JSON)")
    p.add_argument("--out", help="also write the JSON here")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    p.set_defaults(func=cmd_bench)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="multilift", description="Cooperative multi-helicopter slung-load transport in MuJoCo.")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scenario headless and write its run folder")
    r.add_argument("scenario", help="scenario file, or its name in scenarios/")
    r.add_argument("--out", help="run folder (default renders/<scenario>/)")
    r.add_argument("--seed", type=int, help="override sim.seed")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    r.add_argument("--no-plots", action="store_true", help="skip the plots")
    r.add_argument("--video", action="store_true", help="render video.mp4 after the run")
    r.set_defaults(func=cmd_run)

    m = sub.add_parser("model", help="write the scenario's MJCF")
    m.add_argument("scenario")
    m.add_argument("-o", "--output", help="file (default: stdout)")
    m.add_argument("--set", action="append", metavar="KEY=VALUE")
    m.set_defaults(func=cmd_model)

    _register_tools(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    a = parser.parse_args(argv)
    try:
        return int(a.func(a) or 0)
    except (ConfigError, UsageError) as e:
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
