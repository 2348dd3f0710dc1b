"""The commands that look at and hand on results: ``multilift view`` (MuJoCo's
interactive viewer: a saved run replayed, or a scenario flown live) and ``multilift
export`` (a run folder as netCDF, CSV or Parquet). Registered by `multilift_mj.cli`;
errors are ConfigError (exit 2, one line), like the other commands' bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from multilift_mj.config import ConfigError, load_scenario, parse_override

EXAMPLES = {
    "view": "multilift view renders/transport_4heli --speed 10      (or: multilift view transport_4heli)",
    "export": "multilift export renders/transport_4heli --format netcdf -o transport_4heli.nc",
}


def _is_run_dir(target: str) -> bool:
    return (Path(target) / "timeseries.npz").is_file()


def _live_scenario(name: str, sets: list[str] | None) -> Any:
    sc = load_scenario(name, dict(parse_override(s) for s in sets or []))
    if sc.aero.enabled and sc.aero.table:
        from multilift_mj.physics.aero import table_problem

        problem = table_problem(sc.aero.table)
        if problem is not None:
            raise ConfigError(f"{sc.source}: aero.table = {sc.aero.table!r}: {problem}")
    return sc


def cmd_view(a: argparse.Namespace) -> int:
    from multilift_mj import viewer

    viewer.prefer_glfw()  # before MuJoCo is imported: the viewer draws into a window
    if not (math.isfinite(a.speed) and 0 < a.speed <= 1e4):
        raise ConfigError(f"--speed = {a.speed}: must be a number in (0, 10000]")
    if a.max_frames is not None and a.max_frames < 1:
        raise ConfigError(f"--max-frames = {a.max_frames}: must be >= 1")
    replay = _is_run_dir(a.scenario)
    if not replay and Path(a.scenario).is_dir():
        raise ConfigError(f"{a.scenario}: a folder but not a run folder (no timeseries.npz; make one with `multilift run`)")
    if replay and (a.set or a.seed is not None or a.out):
        raise ConfigError(f"{a.scenario}: a run folder is replayed as it was; --set, --seed and --out apply to a scenario flown live")
    sc = None if replay else _live_scenario(a.scenario, a.set)
    from multilift_mj.seeds import check_optional_seed

    check_optional_seed(a.seed, "--seed")
    if a.out:
        from multilift_mj import storage
        from multilift_mj.outputs import refuse_inputs, scenario_inputs

        storage.check_run_dir(a.out)
        refuse_inputs(a.out, scenario_inputs(a.scenario, sc), "--out", folder="replaced")
    if replay:
        from multilift_mj.run_folder import load_run_folder

        load_run_folder(a.scenario, need=("qpos",))
    try:
        viewer.check_display()
        if replay:
            stats = viewer.replay(a.scenario, speed=a.speed, camera=a.camera, max_frames=a.max_frames)
            result = None
        else:
            stats, result = viewer.live(sc, seed=a.seed, speed=a.speed, camera=a.camera, max_frames=a.max_frames)
    except (viewer.ViewerError, ValueError, FileNotFoundError) as e:
        raise ConfigError(str(e)) from None
    print(f"viewer: {stats.frames} frames, t = {stats.t_start:.1f}..{stats.t_end:.1f} s{' (window closed)' if stats.closed_by_user else ''}")
    if result is not None:
        s = result.summary
        print(f"{s['scenario']}: {s['exit_status'].lower()}, stability {s['stability_code']} ({s['stability_reason']}), {s['sim_time_s']:.1f} s simulated")
        if a.out:
            from multilift_mj import storage

            print(f"wrote {storage.write_run(a.out, result)}")
    return 0


def cmd_export(a: argparse.Namespace) -> int:
    from multilift_mj import results, storage
    from multilift_mj.outputs import refuse_inputs, run_inputs
    from multilift_mj.run_folder import load_run_folder

    load_run_folder(a.run_dir)
    output = a.output or str(Path(a.run_dir) / results.EXPORT_NAMES[a.format])
    storage.check_output_file(output)
    refuse_inputs(output, run_inputs(a.run_dir))
    try:
        out = results.export_run(a.run_dir, a.format, a.output)
    except results.ResultsError as e:
        raise ConfigError(str(e)) from None
    if out is not None:
        print(f"wrote {out}")
    else:
        sys.stdout.flush()
    return 0


def register(sub: argparse._SubParsersAction, scenario_help: str, run_dir_help: str) -> None:
    """Add `view` and `export` to the command line's subcommands."""
    p = sub.add_parser("view", help="MuJoCo's interactive viewer: replay a run folder, or fly a scenario live (needs a display)")
    p.add_argument("scenario", metavar="RUN_DIR|SCENARIO", help=f"{run_dir_help} (replayed), or a {scenario_help} (flown live)")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed-up, sim seconds per wall second (- and = change it)")
    p.add_argument("--camera", help="camera name: chase (default), overview, top ([ and ] cycle them)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (live only; repeatable)")
    p.add_argument("--seed", type=int, help="override sim.seed (live only)")
    p.add_argument("--out", help="live only: write the run folder when the window closes (replay it with `multilift view DIR`)")
    p.add_argument("--max-frames", type=int, metavar="N", help="close the window after N frames (scripts, tests)")
    p.set_defaults(func=cmd_view)

    p = sub.add_parser("export", help="a run folder as netCDF, CSV or Parquet (named dimensions, units; see multilift_mj.load_run)")
    p.add_argument("run_dir", help=run_dir_help)
    p.add_argument("--format", choices=["netcdf", "csv", "parquet"], default="netcdf", help="file format")
    p.add_argument("-o", "--output", help="file (default RUN_DIR/timeseries.nc, .csv or .parquet; - = standard output)")
    p.set_defaults(func=cmd_export)
