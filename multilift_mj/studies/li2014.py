"""The source study's experiments, run for each controller design and set beside its
published numbers (``multilift study li2014``).

Experiments (`EXPERIMENTS`), each run once per design (``control.design``):

    cable_angle      sweep of hover_mc_cable_angle (7 angles × 10 winds × seeds)
    stiffness        sweep of hover_mc_stiffness   (7 moduli × 10 winds × seeds)
    transport_4heli  one run of transport_4heli
    transport_6heli  one run of transport_6heli
    step_gust_4heli  one run of step_gust_4heli

and, with the cable-angle study, its error budget (`BUDGET_READINGS`, `_run_error_budget`):
per design, the cable-angle study's α = 37° column (every wind of its grid, `BUDGET_SEEDS`
seeds) flown again with command noise off and with turbulence off, beside the same cells of
the study's own sweep; the report's *Disagreements* section states it.

Study folder (default ``renders/studies/li2014/`` under the current directory)::

    study.json                 options, timing, and every number the report shows
    report.md                  published | ours, cell by cell, and the agreement
    figures/*.png              heat maps side by side, the step-gust response
    <experiment>/<design>/     a sweep folder (`multilift_mj.sweep`) or a run folder
                               (as `multilift run` writes it: summary.json, …, plots/)
    error_budget/<design>/<reading>/   the error budget's sweep folders

Resumable: the sweeps run with ``resume=True`` (finished runs are kept), and a run
folder whose summary has this run's resolved scenario and seed is not run again, so
an interrupted study goes on where it stopped when called again with the same
options. One study at a time per folder (the sweeps' folder lock).

The published values ship in ``multilift_mj/data/studies/li2014_published.json``
(found through importlib.resources, as the scenarios are); the comparison, the
report and the figures are `multilift_mj.studies.li2014_compare` and
`multilift_mj.studies.li2014_report`.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable

from multilift_mj import storage
from multilift_mj.config import DESIGNS as KNOWN_DESIGNS
from multilift_mj.config import ConfigError, Scenario, load_scenario
from multilift_mj.studies.li2014_compare import STUDIES, study_document
from multilift_mj.studies.li2014_report import report_markdown, write_figures

STUDY = "li2014"
#: The designs a study runs by default, in report order: the source study's, then ours.
DESIGNS = ("li2014", "anchored")
#: Default study folder, under the current directory.
DEFAULT_OUT = Path("renders") / "studies" / STUDY
PUBLISHED_FILE = "li2014_published.json"
#: The sweeps' metrics the study tabulates (results rows carry them: sweep.report.METRICS).
SWEEP_METRICS = ("stability_code", "mean_pos_err_m", "mean_att_err_deg")
#: The error budget's readings (issue 33: what dominates the errors), each a sweep of the
#: cable-angle study's `BUDGET_ANGLE_DEG` column at every wind of its grid.
BUDGET_READINGS = {"noise_off": {"noise.enabled": False}, "turbulence_off": {"wind.turbulence": False}}
#: Seeds per cell of the error budget: the study's, at most this many (it is a cheap check).
BUDGET_SEEDS = 3
#: The cable angle the error budget flies (the study's default; the grid's first angle without it).
BUDGET_ANGLE_DEG = 37.0


@dataclass(frozen=True)
class Experiment:
    name: str  # key in study.json and folder name
    scenario: str  # the shipped scenario it runs
    kind: str  # "sweep" | "run"
    what: str  # one line for the report


EXPERIMENTS = (
    Experiment("cable_angle", "hover_mc_cable_angle", "sweep", "cable-angle Monte Carlo: α = 33…39°, V = 2…20 m/s (published: Figs. 5.4–5.6)"),
    Experiment("stiffness", "hover_mc_stiffness", "sweep", "cable-stiffness Monte Carlo: E = 1…60 GPa, V = 2…20 m/s (published: Figs. 5.8–5.10)"),
    Experiment("transport_4heli", "transport_4heli", "run", "four helicopters carry 6500 kg 3225 m north (published: Sec. 5.2.3)"),
    Experiment("transport_6heli", "transport_6heli", "run", "six helicopters carry 9500 kg on 65 m cables (published: Sec. 5.2.4)"),
    Experiment("step_gust_4heli", "step_gust_4heli", "run", "a 10 m/s step gust in a 250 m hover (no published numbers)"),
)
EXPERIMENT_NAMES = tuple(e.name for e in EXPERIMENTS)


def published_path() -> Path:
    """The packaged copy of the published values (importlib.resources, like the scenarios)."""
    return Path(str(resources.files("multilift_mj.data"))) / "studies" / PUBLISHED_FILE


def load_published() -> dict[str, Any]:
    return json.loads(published_path().read_text(encoding="utf-8"))


@dataclass(frozen=True)
class StudyResult:
    out_dir: Path
    report: Path
    study_json: Path
    wall_s: float
    #: Runs recorded failed (sweep runs and single runs), over all experiments and designs.
    n_failed: int


# --------------------------------------------------------------------------- checks


def check_designs(designs: Any) -> tuple[str, ...]:
    """The designs as a tuple; ConfigError (one line) if empty, unknown or repeated."""
    ds = tuple(designs)
    if not ds:
        raise ConfigError("--designs: give at least one design")
    for d in ds:
        if d not in KNOWN_DESIGNS:
            raise ConfigError(f"--designs {d!r}: unknown design (known: {', '.join(KNOWN_DESIGNS)})")
    if len(set(ds)) != len(ds):
        raise ConfigError(f"--designs {','.join(ds)}: a design is named twice")
    return ds


def _plain(o: Any) -> Any:
    """`o` as summary.json stores it (tuples → lists, non-finite → null)."""
    return json.loads(json.dumps(o, default=str), parse_constant=lambda _c: None)


def _resume_problem(previous: dict[str, Any], mine: dict[str, Any]) -> str | None:
    for key in ("seeds", "overrides", "grids"):
        if key in previous and _plain(previous[key]) != _plain(mine[key]):
            return f"other {key} (this study: {json.dumps(previous[key])}; now: {json.dumps(mine[key])})"
    return None


# --------------------------------------------------------------------------- planning


@dataclass
class _Job:
    experiment: Experiment
    design: str
    folder: Path
    plan: Any = None  # sweep: its SweepPlan
    scenario: Scenario | None = None  # run: its scenario


def _plan(out: Path, designs: tuple[str, ...], experiments: tuple[Experiment, ...], seeds: int | None,
          overrides: dict[str, Any], grids: dict[str, dict[str, list]]) -> list[_Job]:  # fmt: skip
    """Every (experiment, design) planned and validated; nothing run or written."""
    from multilift_mj.sweep import plan_sweep

    jobs = []
    for exp in experiments:
        for design in designs:
            ov = {**overrides, "control.design": design}
            job = _Job(exp, design, out / exp.name / design)
            if exp.kind == "sweep":
                job.plan = plan_sweep(exp.scenario, grid=grids.get(exp.name), seeds=seeds, overrides=ov)
            else:
                job.scenario = load_scenario(exp.scenario, ov)
                storage.check_run_dir(job.folder)
            jobs.append(job)
    return jobs


# --------------------------------------------------------------------------- running


def _finished_summary(folder: Path, sc: Scenario) -> dict[str, Any] | None:
    """The summary of a complete earlier run of `sc` (same resolved scenario and seed) in folder, or None."""
    try:
        s = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    same = isinstance(s, dict) and s.get("seed") == sc.sim.seed and _plain(s.get("config")) == _plain(sc.to_dict())
    if not same or s.get("interrupted") or not (folder / "timeseries.npz").is_file():
        return None
    return s


def _run_single(job: _Job, plots: bool, log: Callable[[str], None]) -> dict[str, Any]:
    """One run folder, as `multilift run` writes it, or the earlier one; never raises but for Ctrl-C."""
    from multilift_mj.run import run_scenario

    t0 = time.perf_counter()
    entry: dict[str, Any] = {"folder": str(job.folder), "n_runs": 1, "skipped": False, "status": "ok", "error": ""}
    summary = _finished_summary(job.folder, job.scenario)
    try:
        if summary is None:
            # the scenario's seed, as `multilift run`; Ctrl-C ends the run at a step boundary
            # (inside a compiled kernel it would surface as another error) and stops the study
            result = run_scenario(job.scenario, keep_on_interrupt=True)
            if result.summary.get("interrupted"):
                raise KeyboardInterrupt
            storage.write_run(job.folder, result)
            summary = {k: v for k, v in result.summary.items() if k != "config"}
        else:
            entry["skipped"] = True
        if plots and not (job.folder / "plots").is_dir():
            from multilift_mj.plots import plot_run

            plot_run(job.folder)
    except Exception as e:  # isolation, as in a sweep: the study goes on
        entry.update(status="failed", error=f"{type(e).__name__}: {e}")
    entry["summary"] = {k: v for k, v in (summary or {}).items() if k != "config"}
    entry["run_wall_s"] = entry["summary"].get("wall_time_s")
    entry["wall_s"] = time.perf_counter() - t0
    what = "kept (done before)" if entry["skipped"] else entry["status"]
    log(f"study {STUDY}: {job.experiment.name} [{job.design}]: {what} in {entry['wall_s']:.1f} s → {job.folder}")
    return entry


def _run_sweep_job(job: _Job, seeds: int | None, overrides: dict[str, Any], grids: dict[str, dict[str, list]],
                   workers: int | None, scheduler: str | None, progress: bool) -> dict[str, Any]:  # fmt: skip
    from multilift_mj.sweep import run_sweep

    t0 = time.perf_counter()
    res = run_sweep(
        job.experiment.scenario,
        grid=grids.get(job.experiment.name),
        seeds=seeds,
        overrides={**overrides, "control.design": job.design},
        workers=workers,
        scheduler=scheduler,
        resume=True,
        out_dir=job.folder,
        progress=progress,
    )
    return {"folder": str(job.folder), "n_runs": res.n_runs, "n_ok": res.n_ok, "n_failed": res.n_failed, "n_skipped": res.n_skipped,
            "wall_s": time.perf_counter() - t0}  # fmt: skip


def _sweep_tables(job: _Job) -> dict[str, Any]:
    """The sweep's per-cell statistics, from its run records (sweep.report.table_stats)."""
    from multilift_mj.sweep import read_records, result_rows, table_stats

    rows = result_rows(job.plan, read_records(job.folder, job.plan))
    col = next(s[3] for s in STUDIES if s[0] == job.experiment.name)
    ok = [r for r in rows if r.get("status") == "ok" and col in r]
    codes = [[r["wind.speed_mps"], r[col], r["stability_code"]] for r in ok]
    walls = [r["wall_time_s"] for r in rows if isinstance(r.get("wall_time_s"), (int, float))]
    return {
        "grid": job.plan.grid,
        "stats": {m: table_stats(rows, job.plan.grid, m) for m in SWEEP_METRICS},
        "seeds": job.plan.seeds,
        "codes": codes,
        "run_wall_s": sum(walls),
        "mean_run_wall_s": sum(walls) / len(walls) if walls else None,
    }


def _resume_hint(out: Path, designs: tuple[str, ...], options: dict[str, Any], workers: int | None, scheduler: str | None, plots: bool) -> str:
    """The command line that continues this study (same options: resume refuses others)."""
    import shlex

    from multilift_mj import toml_text

    args = ["multilift", "study", STUDY, "--designs", ",".join(designs), "--out", str(out)]
    args += ["--seeds", str(options["seeds"])] if options["seeds"] is not None else []
    args += ["--workers", str(workers)] if workers is not None else []
    args += ["--scheduler", scheduler] if scheduler else []
    args += ["--no-plots"] if not plots else []
    for k, v in options["overrides"].items():
        args += ["--set", f"{k}={toml_text.value(v)}"]
    for exp, grid in options["grids"].items():
        args += [a for k, vals in grid.items() for a in ("--grid", f"{exp}:{k}=" + ",".join(toml_text.value(x) for x in vals))]
    return " ".join(shlex.quote(a) for a in args)


def run_study(
    out_dir: str | Path | None = None,
    *,
    designs: Any = DESIGNS,
    seeds: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    overrides: dict[str, Any] | None = None,
    grids: dict[str, dict[str, list]] | None = None,
    experiments: Any = None,
    plots: bool = True,
    progress: bool = True,
) -> StudyResult:
    """Run (or resume) the study and write its folder (see the module docstring).

    designs:     control.design values, in report order (default li2014, anchored).
    seeds:       replicates per Monte Carlo cell (default: the scenarios' 20, as published).
    workers, scheduler: as for `multilift_mj.sweep.run_sweep`.
    overrides:   --set overrides applied to every run of every experiment (not
                 control.design: that is `designs`).
    grids:       experiment name → grid that replaces the scenario's, key by key (a
                 reduced study, for tests; the report still lists every published cell).
    experiments: names of the experiments to run (default all; for tests).
    plots:       write each single run's plots/ as `multilift run` does.

    Bad input raises ConfigError before anything is run or written; Ctrl-C keeps what
    is finished (study.json says "interrupted"), prints the command that resumes and
    raises KeyboardInterrupt.
    """
    from multilift_mj.sweep.records import sweep_lock

    t0 = time.perf_counter()
    designs = check_designs(designs)
    overrides = dict(overrides or {})
    grids = {k: dict(v) for k, v in (grids or {}).items()}
    if "control.design" in overrides:
        raise ConfigError("--set control.design: the study runs every design of --designs; name them there")
    if seeds is not None and (isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1):
        raise ConfigError(f"--seeds = {seeds!r}: must be an integer >= 1")
    names = EXPERIMENT_NAMES if experiments is None else tuple(experiments)
    unknown = [n for n in (*names, *grids) if n not in EXPERIMENT_NAMES]
    if unknown:
        raise ConfigError(f"experiment {unknown[0]!r}: unknown (known: {', '.join(EXPERIMENT_NAMES)})")
    exps = tuple(e for e in EXPERIMENTS if e.name in names)
    out = Path(out_dir) if out_dir is not None else DEFAULT_OUT
    try:
        storage.check_output_dir(out, "--out")
    except storage.OutputError as e:
        raise ConfigError(str(e)) from None
    jobs = _plan(out, designs, exps, seeds, overrides, grids)
    options = {"seeds": seeds, "overrides": overrides, "grids": grids}
    study_json = out / "study.json"
    if study_json.is_file():
        try:
            previous = json.loads(study_json.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            previous = {}
        why = _resume_problem(previous if isinstance(previous, dict) else {}, options)
        if why:
            raise ConfigError(f"{study_json}: cannot resume: {why}; give the same options, or another --out")

    log = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress else (lambda msg: None)
    timing: dict[str, dict[str, Any]] = {}
    with sweep_lock(out):
        try:
            for job in jobs:
                if job.experiment.kind == "sweep":
                    entry = _run_sweep_job(job, seeds, overrides, grids, workers, scheduler, progress)
                else:
                    entry = _run_single(job, plots, log)
                timing.setdefault(job.experiment.name, {})[job.design] = entry
            budget = _run_error_budget(out, jobs, seeds, overrides, workers, scheduler, progress)
        except KeyboardInterrupt:
            head = _study_head(designs, options, exps, time.perf_counter() - t0, "interrupted")
            storage.write_json(study_json, {**head, "experiments": timing})
            print(f"study {STUDY}: interrupted; what finished is kept in {out}; resume with:\n  "
                  f"{_resume_hint(out, designs, options, workers, scheduler, plots)}", file=sys.stderr, flush=True)  # fmt: skip
            raise
        collected = _collect(jobs, timing)
        wall = time.perf_counter() - t0
        head = _study_head(designs, options, exps, wall, "complete")
        doc = study_document(load_published(), collected, designs)
        if budget:
            doc["error_budget"] = budget
        sens = _sensitivity_summary(out)
        if sens is not None:  # the error budget and the readings' agreement, when --sensitivity has run here
            doc["sensitivity"] = sens
        figures = {k: str(p.relative_to(out)) for k, p in write_figures(out / "figures", doc).items()}
        storage.write_json(study_json, {**head, **doc, "figures": figures})
        storage.write_text(out / "report.md", report_markdown(head, doc, figures))
    n_failed = sum(int(e.get("n_failed", e.get("status") == "failed")) for per in timing.values() for e in per.values())
    n_failed += sum(b["n_failed"] for b in budget.values())
    log(f"study {STUDY}: {len(jobs)} experiment runs in {wall:.1f} s, {n_failed} failed run(s) → {out / 'report.md'}")
    return StudyResult(out, out / "report.md", study_json, wall, n_failed)


def _budget_plans(
    job: _Job, seeds: int | None, overrides: dict[str, Any]
) -> tuple[float, int, dict[str, Any]]:
    """The error budget's angle, seeds and sweep plans (reading → plan) for one cable-angle job."""
    from multilift_mj.sweep import plan_sweep

    angles = [float(a) for a in job.plan.grid["cable.angle_deg"]]
    angle = BUDGET_ANGLE_DEG if BUDGET_ANGLE_DEG in angles else angles[0]
    k = min(job.plan.seeds if seeds is None else seeds, BUDGET_SEEDS)
    grid = {"cable.angle_deg": [angle], "wind.speed_mps": list(job.plan.grid["wind.speed_mps"])}
    plans = {name: plan_sweep(job.experiment.scenario, grid=grid, seeds=k,
                              overrides={**overrides, "control.design": job.design, **ov})
             for name, ov in BUDGET_READINGS.items()}  # fmt: skip
    return angle, k, plans


def _not_lost_error_by_wind(plan: Any, folder: Path, angle: float) -> dict[str, float]:
    """Mean position error (m) of the runs not lost (stability code < 1) at `angle`, per wind."""
    from multilift_mj.sweep import read_records, result_rows

    rows = [r for r in result_rows(plan, read_records(folder, plan)) if r.get("status") == "ok"]
    out: dict[str, float] = {}
    for v in plan.grid["wind.speed_mps"]:
        x = [
            r["mean_pos_err_m"]
            for r in rows
            if r["wind.speed_mps"] == v
            and float(r["cable.angle_deg"]) == angle
            and r["stability_code"] < 1
            and r.get("mean_pos_err_m") is not None
        ]
        if x:
            out[f"{float(v):g}"] = sum(x) / len(x)
    return out


def _run_error_budget(
    out: Path,
    jobs: list[_Job],
    seeds: int | None,
    overrides: dict[str, Any],
    workers: int | None,
    scheduler: str | None,
    progress: bool,
) -> dict[str, Any]:
    """The error budget (module docstring), per design whose cable-angle sweep the study ran:
    the mean position error of the runs not lost per wind, default (the study's own sweep, its
    seeds) and each of `BUDGET_READINGS` (their sweeps, resumable, under ``error_budget/``)."""
    from multilift_mj.sweep import run_sweep

    budget: dict[str, Any] = {}
    for job in jobs:
        if job.experiment.name != "cable_angle":
            continue
        t0 = time.perf_counter()
        angle, k, plans = _budget_plans(job, seeds, overrides)
        entry: dict[str, Any] = {
            "folder": f"error_budget/{job.design}/",
            "cable_angle_deg": angle,
            "seeds": k,
            "default_seeds": job.plan.seeds,
            "default": _not_lost_error_by_wind(job.plan, job.folder, angle),
            "n_failed": 0,
        }
        for name, plan in plans.items():
            folder = out / "error_budget" / job.design / name
            res = run_sweep(
                plan.scenario,
                grid=plan.grid,
                seeds=plan.seeds,
                overrides=plan.overrides,
                workers=workers,
                scheduler=scheduler,
                resume=True,
                out_dir=folder,
                progress=progress,
            )
            entry[name] = _not_lost_error_by_wind(plan, folder, angle)
            entry["n_failed"] += res.n_failed
        entry["wall_s"] = time.perf_counter() - t0
        budget[job.design] = entry
    return budget


def _sensitivity_summary(out: Path) -> dict[str, Any] | None:
    """What the report's Disagreements section takes from ``<out>/sensitivity/sensitivity.json``
    (`multilift_mj.studies.li2014_sensitivity`), or None when that has not run (or is unreadable)."""
    try:
        s = json.loads((out / "sensitivity" / "sensitivity.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(s, dict) or s.get("status") != "complete":
        return None
    keep = ("seeds", "cells", "error_budget", "wall_time_s")
    return {
        **{k: s.get(k) for k in keep},
        "folder": "sensitivity/",
        "readings": [
            {
                **{k: r.get(k) for k in ("name", "factor", "value", "agreement")},
                # our stable/slack/lost runs per study and column, summed over the winds
                "mixes": {
                    exp: {c: e.get("ours") for c, e in (m.get("by_column") or {}).items()}
                    for exp, m in (r.get("studies") or {}).items()
                },
            }
            for r in s.get("readings", [])
        ],
    }


def _study_head(designs: tuple[str, ...], options: dict[str, Any], exps: tuple[Experiment, ...], wall: float, status: str) -> dict[str, Any]:
    import mujoco

    from multilift_mj import __version__

    return {
        "study": STUDY,
        "status": status,
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "designs": list(designs),
        **options,
        "experiment_list": [{"name": e.name, "scenario": e.scenario, "kind": e.kind, "what": e.what} for e in exps],
        "published_file": f"multilift_mj/data/studies/{PUBLISHED_FILE}",
        "versions": {"multilift_mj": __version__, "mujoco": mujoco.__version__},
        "wall_time_s": wall,
    }


def _collect(jobs: list[_Job], timing: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Everything the report needs: per experiment and design, its timing entry and,
    for a sweep, its tables (TableStats per metric)."""
    out: dict[str, Any] = {"sweeps": {}, "runs": {}, "timing": timing}
    for job in jobs:
        entry = dict(timing[job.experiment.name][job.design])
        if job.experiment.kind == "sweep":
            entry.update(_sweep_tables(job))
            out["sweeps"].setdefault(job.experiment.name, {})[job.design] = entry
        else:
            out["runs"].setdefault(job.experiment.name, {})[job.design] = entry
    return out
