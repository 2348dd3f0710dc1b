"""Running a sweep (SPEC §6): executors, per-run records, resume and interruption.

Who writes what: workers only compute (`run_one` returns the record); the parent
process writes each run file atomically (temp + os.replace) as its result arrives.
Each task carries its resolved scenario (a plain dict, and a custom aero table's
text), not a path, so workers need no shared filesystem and no scenario files — a
Dask cluster only needs the package and its ``dask`` extra on each worker (``pip install 'multilift_mj-VERSION-py3-none-any.whl[dask]'``).
results.csv, tables.md and the heat maps are rebuilt from the run files at the end of every invocation (also after Ctrl-C), so a
killed sweep loses no recorded run and a resumed one duplicates none.

Executors: local processes (`concurrent.futures.ProcessPoolExecutor`, 'spawn'
start method, one BLAS/OpenMP thread per worker) by default; Dask distributed
through `Client.get_executor()` — the same concurrent.futures interface — for
``scheduler="tcp://host:8786"``, a scheduler file (``dask scheduler
--scheduler-file FILE``, as batch-queue setups write it) or ``scheduler="local"`` (an in-process
`distributed.LocalCluster`, for tests and demos). What a worker runs
(`run_one`, `_worker_init`) lives at this module's import path.

Failures: a run that raises is recorded as failed with its error; the rest go on.
A local worker process that dies (segfault) breaks the process pool: the pool is
restarted and the runs that were in flight are retried one at a time, so the run
that kills its worker alone is recorded as failed. ``resume=True`` skips runs whose
file says "ok" and retries failed ones.

Test hooks (read by the parent when it plans the sweep and carried in each task, so
they work on remote workers too): ``MULTILIFT_SWEEP_FAIL_RUN=c001_r00[,…]`` makes
those runs raise; ``MULTILIFT_SWEEP_CRASH_RUN=…`` makes their worker process exit
abruptly (local processes only).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import re
import shlex
import signal
import socket
import sys
import threading
import time
import traceback
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from multilift_mj import storage, toml_text
from multilift_mj.config import ConfigError
from multilift_mj.outputs import refuse_sweep_inputs
from multilift_mj.sweep import records
from multilift_mj.sweep.dask_connect import check_scheduler
from multilift_mj.sweep.plan import FAIL_ENV, SEED_RULE, RunTask, SweepPlan, _jsonable, plan_sweep, task_scenario
from multilift_mj.sweep.report import build_tables, result_rows, write_heatmaps, write_results_csv

#: Default output root: renders/sweeps/ under the current directory (never the installation).
DEFAULT_SWEEP_ROOT = Path("renders") / "sweeps"

#: Exit status of a worker killed by the crash test hook.
_CRASH_EXIT = 70

#: A pool that breaks this often before any run has come back is broken for good.
_MAX_BREAKS_BEFORE_FIRST_RESULT = 3
_MAIN_GUARD_HINT = (
    "local workers use the 'spawn' start method, which re-imports the main module: "
    "guard a script's call to run_sweep with `if __name__ == '__main__':`"
)
_RUN_FILE = re.compile(r"^c\d{3,}_r\d{2,}\.json$")


@dataclass(frozen=True)
class SweepResult:
    out_dir: Path
    #: Runs in the sweep (cells × seeds).
    n_runs: int
    #: Runs whose record says ok / failed after this call (skipped ones included).
    n_ok: int
    n_failed: int
    #: Runs skipped because an earlier call finished them (resume).
    n_skipped: int
    wall_s: float
    results_csv: Path
    tables: Path
    manifest: Path


# --------------------------------------------------------------------------- one run


def _error_text(e: BaseException) -> str:
    msg = " / ".join(line.strip() for line in str(e).strip().splitlines() if line.strip())
    return f"{type(e).__name__}: {msg}" if msg else type(e).__name__


def _base_record(task: RunTask) -> dict[str, Any]:
    return {
        "run_id": task.run_id,
        "cell": task.cell,
        "replicate": task.replicate,
        "values": dict(task.values),
        "seed": task.seed,
        "config_sha256": task.config_sha256,
        "status": "ok",
        "error": "",
    }


def _failed_record(task: RunTask, error: str, tb: str = "") -> dict[str, Any]:
    rec = _base_record(task)
    rec.update(status="failed", error=error, traceback=tb, summary={})
    return rec


def run_one(task: RunTask) -> dict[str, Any]:
    """Build the scenario of one run, simulate it, return its record; never raises.

    Any exception becomes status "failed" with error "Type: message". An unstable
    run is a result (status ok, stability_code 1). Writes nothing: the parent
    writes the run file.
    """
    from multilift_mj.run.reuse import thread_cache

    t0 = time.perf_counter()
    rec = _base_record(task)
    rec["host"] = socket.gethostname()
    try:
        if task.fail == "crash":
            os._exit(_CRASH_EXIT)  # test hook: a worker that dies without a word
        if task.fail == "raise":
            raise RuntimeError(f"forced failure of {task.run_id} ({FAIL_ENV} test hook)")
        sc = task_scenario(task)
        result = thread_cache().run(sc, task.seed)  # a kept simulation, reset: as if built afresh
        rec["summary"] = {k: v for k, v in result.summary.items() if k != "config"}
    except Exception as e:  # isolation: one bad run must not stop the sweep
        rec.update(status="failed", error=_error_text(e), traceback=traceback.format_exc(), summary={})
    rec["elapsed_s"] = time.perf_counter() - t0
    return rec


# --------------------------------------------------------------------------- results


def read_records(out_dir: str | Path, plan: SweepPlan) -> dict[str, dict[str, Any]]:
    """The complete records of `plan` in out_dir by run id: only those whose identity matches their task (`records`)."""
    return records.load_records(out_dir, plan)

# --------------------------------------------------------------------------- executors


def _worker_init() -> None:
    # Ctrl-C goes to the whole foreground process group: only the parent acts on it
    # (it cancels, then terminates the workers).
    signal.signal(signal.SIGINT, signal.SIG_IGN)


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class _ProcessBackend:
    """Local worker processes. 'spawn': no fork of a parent holding MuJoCo/BLAS threads."""

    def __init__(self, workers: int) -> None:
        import multiprocessing

        self.workers = workers
        #: In-flight runs: enough to keep every worker busy, few enough that a broken
        #: pool has few suspects and Ctrl-C cancels almost everything.
        self.window = 2 * workers
        self.description = f"{workers} local process{'es' if workers != 1 else ''}"
        self._ctx = multiprocessing.get_context("spawn")
        # Workers are spawned lazily while tasks are submitted, and BLAS reads these at
        # import: hold them in the parent's environment for the pool's lifetime.
        self._saved_env = {k: os.environ.get(k) for k in _THREAD_VARS}
        os.environ.update({k: "1" for k in _THREAD_VARS})
        self._new_pool()

    def _new_pool(self) -> None:
        self.pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx, initializer=_worker_init)

    def submit(self, task: RunTask) -> cf.Future:
        return self.pool.submit(run_one, task)

    def restart(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)
        self._new_pool()

    def close(self, cancel: bool) -> None:
        try:
            if cancel:
                procs = list((getattr(self.pool, "_processes", None) or {}).values())
                self.pool.shutdown(wait=False, cancel_futures=True)
                for p in procs:  # runs in progress are abandoned: stop their processes now
                    if p.is_alive():
                        p.terminate()
                for p in procs:
                    p.join(timeout=5)
            else:
                self.pool.shutdown(wait=True)
        finally:
            for k, v in self._saved_env.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


class _DaskBackend:
    """Dask distributed through its concurrent.futures executor (same loop as processes)."""

    def __init__(self, scheduler: str, workers: int | None) -> None:
        try:
            import distributed
        except ImportError:
            raise ConfigError(
                f"--scheduler {scheduler}: Dask distributed is not installed (pip install 'dask[distributed]', or the package's dask extra)"
            ) from None
        self.cluster = None
        if scheduler == "local":
            n = workers or os.cpu_count() or 1
            # processes=True, one thread each: MuJoCo runs hold the GIL. Dask's nanny sets
            # OMP/MKL/OpenBLAS threads to 1 in its workers (distributed.nanny.pre-spawn-environ).
            self.cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            self.client = distributed.Client(self.cluster)
            self.description = f"Dask LocalCluster, {n} worker process{'es' if n != 1 else ''}"
        else:
            # a scheduler file (`dask scheduler --scheduler-file F`) or an address: fail fast (`dask_connect`)
            address, timeout = check_scheduler(scheduler)
            try:
                self.client = distributed.Client(address, timeout=timeout)
            except (OSError, TimeoutError, ValueError, KeyError, AssertionError) as e:
                raise ConfigError(f"--scheduler {scheduler}: cannot connect to the Dask scheduler ({_error_text(e)})") from None
            self.description = f"Dask scheduler {address}"
        # pure=False: two tasks are never merged by Dask even if their arguments matched.
        self.executor = self.client.get_executor(pure=False)
        self.window = 1 << 30  # the scheduler queues; cancellation on Ctrl-C is cheap

    def submit(self, task: RunTask) -> cf.Future:
        return self.executor.submit(run_one, task)

    def restart(self) -> None:  # Dask retries on lost workers itself, then raises KilledWorker
        pass

    def close(self, cancel: bool) -> None:
        try:
            self.executor.shutdown(wait=not cancel)
        finally:
            self.client.close()
            if self.cluster is not None:
                self.cluster.close()


def _open_backend(scheduler: str | None, workers: int | None, n_tasks: int) -> _ProcessBackend | _DaskBackend:
    # No more local workers than runs to do; a remote cluster brings its own workers.
    local = max(1, min(workers or os.cpu_count() or 1, n_tasks))
    if scheduler == "local":
        return _DaskBackend("local", local)
    if scheduler:
        return _DaskBackend(scheduler, None)
    return _ProcessBackend(local)


class _StopRequest:
    """SIGINT/SIGTERM → a flag the run loop polls, so a stop never lands mid-write.

    A second signal interrupts at once. Outside the main thread signals cannot be
    caught; KeyboardInterrupt is then handled by the loop instead.
    """

    def __init__(self) -> None:
        self.signal: str | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> "_StopRequest":
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:  # noqa: ARG002
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = signal.Signals(signum).name

    def __exit__(self, *exc: Any) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


@contextmanager
def _progress_bar(total: int, desc: str, enabled: bool) -> Iterator[Any]:
    if not (enabled and total and sys.stderr.isatty()):
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="run", dynamic_ncols=True, file=sys.stderr)
    bar.set_postfix(failed=0)
    try:
        yield bar
    finally:
        bar.close()


def _execute(backend: Any, todo: list[RunTask], out_dir: Path, stop: _StopRequest, bar: Any) -> tuple[int, int]:
    """Submit, collect and write runs until done or asked to stop; returns (done, failed)."""
    from concurrent.futures.process import BrokenProcessPool

    pending: deque[RunTask] = deque(todo)
    #: Runs that were in flight when a worker died: retried alone, so the culprit is known.
    suspects: deque[RunTask] = deque()
    inflight: dict[cf.Future, tuple[RunTask, bool]] = {}
    n_done = n_failed = 0
    n_breaks = n_returned = 0  # pool breaks; results that came back from a worker

    def record(rec: dict[str, Any]) -> None:
        nonlocal n_done, n_failed
        storage.write_json(records.run_path(out_dir, rec["run_id"]), rec)
        n_done += 1
        n_failed += rec["status"] != "ok"
        if bar is not None:
            bar.update(1)
            bar.set_postfix(failed=n_failed)

    def submit(task: RunTask, alone: bool) -> None:
        try:
            fut = backend.submit(task)
        except BrokenProcessPool:
            backend.restart()
            fut = backend.submit(task)
        inflight[fut] = (task, alone)

    def collect(fut: cf.Future, broken: list) -> None:
        nonlocal n_returned
        task, alone = inflight.pop(fut)
        try:
            rec = fut.result()
            n_returned += 1
        except BrokenProcessPool:
            broken.append((task, alone))
            return
        except cf.CancelledError:
            pending.appendleft(task)
            return
        except Exception as e:  # the executor lost the run (e.g. Dask KilledWorker, unpicklable)
            rec = _failed_record(task, _error_text(e), traceback.format_exc())
        record(rec)

    try:
        while (pending or suspects or inflight) and stop.signal is None:
            if suspects:
                if not inflight:
                    submit(suspects.popleft(), alone=True)
            else:
                while pending and len(inflight) < backend.window:
                    submit(pending.popleft(), alone=False)
            done, _ = cf.wait(list(inflight), timeout=0.25, return_when=cf.FIRST_COMPLETED)
            broken: list[tuple[RunTask, bool]] = []
            for fut in done:
                collect(fut, broken)
            if broken:
                n_breaks += 1
                if n_returned == 0 and n_breaks >= _MAX_BREAKS_BEFORE_FIRST_RESULT:
                    raise RuntimeError(f"local worker processes die before returning any run ({n_breaks} pool restarts); {_MAIN_GUARD_HINT}")
                # A dead worker fails every in-flight future of the pool: gather them all.
                cf.wait(list(inflight))
                for fut in list(inflight):
                    collect(fut, broken)
                backend.restart()
                for task, alone in broken:
                    if alone:
                        record(_failed_record(task, "WorkerCrash: the worker process died during this run (BrokenProcessPool)"))
                    else:
                        suspects.append(task)
    except KeyboardInterrupt:
        stop.signal = stop.signal or "SIGINT"
    if stop.signal is not None:  # keep what finished; the rest is cancelled by close()
        for fut in [f for f in inflight if f.done() and not f.cancelled()]:
            task, _ = inflight.pop(fut)
            try:
                rec = fut.result()
            except Exception:
                continue
            record(rec)
    return n_done, n_failed


# --------------------------------------------------------------------------- sweep


def _toml_value(v: Any) -> str:
    """A value as --set/--grid read it: TOML, except that a plain word may stay bare."""
    if isinstance(v, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-]*", v) and v not in ("true", "false", "inf", "nan"):
        return v
    return toml_text.value(v)


def _resume_command(scenario: str | Path, out_dir: Path, grid: dict | None, seeds: int | None, overrides: dict) -> str:
    args = ["multilift", "sweep", str(scenario), "--resume", "--out", str(out_dir)]
    if seeds is not None:
        args += ["--seeds", str(seeds)]
    for k, vals in (grid or {}).items():
        args += ["--grid", f"{k}=" + ",".join(_toml_value(v) for v in vals)]
    for k, v in overrides.items():
        args += ["--set", f"{k}={_toml_value(v)}"]
    return " ".join(shlex.quote(a) for a in args)


def _check_resumable(manifest: dict[str, Any], plan: SweepPlan, path: Path, scenario: str | Path, out: Path) -> None:
    """ConfigError (what differs, how to go on) unless `plan` is the recorded sweep (grid key order included)."""
    again = ""
    if isinstance(manifest.get("grid"), dict) and isinstance(manifest.get("seeds"), int) and isinstance(manifest.get("overrides"), dict):
        again = "; to continue it: " + _resume_command(scenario, out, manifest["grid"], manifest["seeds"], manifest["overrides"])
    mine_grid = _jsonable(plan.grid)
    theirs_grid = manifest.get("grid")
    if theirs_grid == mine_grid and list(theirs_grid) != list(mine_grid):
        raise ConfigError(
            f"{path}: cannot resume: grid key order differs (this sweep: {', '.join(theirs_grid)}; now: {', '.join(mine_grid)}): "
            f"cells are numbered in that order{again}"
        )
    for key, mine in (
        ("scenario", plan.scenario),
        ("grid", mine_grid),
        ("seeds", plan.seeds),
        ("overrides", plan.overrides),
        ("scenario_seed", plan.scenario_seed),
    ):
        theirs = manifest.get(key)
        if theirs != mine:
            raise ConfigError(
                f"{path}: cannot resume: {key} differs (this sweep: {json.dumps(theirs)}; now: {json.dumps(mine)}); "
                f"give the same --grid/--seeds/--set, or start a new sweep (--out DIR or --overwrite){again}"
            )
    if manifest.get("config_sha256") != plan.config_sha256:
        raise ConfigError(
            f"{path}: cannot resume: the resolved scenario differs from the one this sweep started with "
            "(scenario file or defaults changed); start a new sweep (--out DIR or --overwrite)"
        )


def _existing_run_files(out_dir: Path) -> list[Path]:
    runs = out_dir / "runs"
    return sorted(p for p in runs.iterdir() if _RUN_FILE.match(p.name)) if runs.is_dir() else []


def _manifest(plan: SweepPlan, **extra: Any) -> dict[str, Any]:
    import mujoco

    from multilift_mj import __version__

    return {
        "scenario": plan.scenario,
        "scenario_path": plan.scenario_path,
        "scenario_seed": plan.scenario_seed,
        "grid": _jsonable(plan.grid),
        "seeds": plan.seeds,
        "overrides": plan.overrides,
        "config_sha256": plan.config_sha256,
        "seed_rule": SEED_RULE,
        "run_id_format": "c{cell:03d}_r{replicate:02d}",
        "n_cells": len(plan.cells),
        "versions": {"multilift_mj": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__},
        **extra,
    }


def run_sweep(
    scenario: str | Path,
    *,
    grid: dict[str, list] | None = None,
    seeds: int | None = None,
    overrides: dict[str, Any] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    out_dir: Path | None = None,
    progress: bool = True,
    overwrite: bool = False,
) -> SweepResult:
    """Run a Monte Carlo sweep of `scenario` and write its folder (see module docstring).

    grid:      swept key → values; replaces the scenario's [sweep] grid key by key.
    seeds:     replicates per cell (default: the scenario's sweep.seeds).
    overrides: dotted --set overrides applied to every run.
    workers:   local processes (default os.cpu_count(), capped at the runs to do), or
               the worker count of scheduler="local".
    scheduler: None = local processes; "tcp://host:8786" = a Dask scheduler, or the
               path of its scheduler file; "local" = an in-process Dask LocalCluster.
    resume:    skip runs recorded ok in out_dir (failed ones are retried); refuses if
               the manifest's scenario, grid, seeds or overrides differ.
    overwrite: start afresh in an out_dir that holds run files (they are deleted);
               without it (and without resume) such a folder is refused.

    Bad input raises ConfigError before anything is started or written. Ctrl-C or
    SIGTERM stops cleanly: pending runs are cancelled, results.csv and tables.md are
    rebuilt from what finished, the resume command is printed, and KeyboardInterrupt
    is raised (the CLI exits 130).
    """
    import multiprocessing

    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise RuntimeError(f"run_sweep called while a worker process was starting; {_MAIN_GUARD_HINT}")
    t0 = time.perf_counter()
    user_overrides = dict(overrides or {})
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"--workers = {workers!r}: must be an integer >= 1")
    if resume and overwrite:
        raise ConfigError("--resume and --overwrite exclude each other")
    plan = plan_sweep(scenario, grid=grid, seeds=seeds, overrides=user_overrides)
    out = Path(out_dir) if out_dir is not None else DEFAULT_SWEEP_ROOT / plan.scenario
    try:
        storage.check_output_dir(out, "--out")
        refuse_sweep_inputs(out, plan.scenario_path, {t.scenario["aero"]["table"] for t in plan.tasks})
    except storage.OutputError as e:
        raise ConfigError(str(e)) from None
    _check_folder(out, plan, resume, overwrite, scenario)  # read-only first: bad input writes nothing
    check_scheduler(scheduler)  # an unreachable Dask scheduler: refused before the lock is taken
    with records.sweep_lock(out):  # one sweep at a time in a folder
        return _run_locked(plan, out, scenario, grid, seeds, user_overrides, workers, scheduler, resume, overwrite, progress, t0)


def _check_folder(out: Path, plan: SweepPlan, resume: bool, overwrite: bool, scenario: str | Path, set_aside: bool = False) -> tuple[list[Path], set[str]]:
    """(run files in out, ids of the runs recorded ok); ConfigError if out holds another
    sweep. With `set_aside` (under the lock) an unreadable manifest and records that are
    not this plan's are moved to quarantine/ (`records`)."""
    manifest_path = out / "sweep.json"
    existing = _existing_run_files(out)
    done_ok: set[str] = set()
    if resume:
        old, why = records.read_manifest(manifest_path)
        if old is not None:
            _check_resumable(old, plan, manifest_path, scenario, out)
        elif why is not None and set_aside:  # the records carry their own identity
            records.quarantine(out, manifest_path, why)
        if set_aside:
            done_ok = {rid for rid, rec in records.load_records(out, plan, set_aside=True).items() if rec["status"] == "ok"}
    elif existing and not overwrite:
        raise ConfigError(
            f"{out}: already holds a sweep ({len(existing)} run files); pass --resume to continue it, "
            "--overwrite to start over, or --out DIR"
        )
    return existing, done_ok


def _run_locked(plan: SweepPlan, out: Path, scenario: str | Path, grid: dict[str, list] | None, seeds: int | None, user_overrides: dict[str, Any],
                workers: int | None, scheduler: str | None, resume: bool, overwrite: bool, progress: bool, t0: float) -> SweepResult:  # fmt: skip
    manifest_path = out / "sweep.json"
    for folder in (out, out / "runs"):  # what killed writers left
        storage.remove_stale_temps(folder)
    existing, done_ok = _check_folder(out, plan, resume, overwrite, scenario, set_aside=True)
    todo = [t for t in plan.tasks if t.run_id not in done_ok]

    backend = _open_backend(scheduler, workers, len(todo)) if todo else None
    # From here on the sweep writes.
    try:
        if overwrite:
            for p in existing:
                p.unlink()
        (out / "runs").mkdir(parents=True, exist_ok=True)
        started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        desc = backend.description if backend else "none (all runs already done)"
        storage.write_json(manifest_path, _manifest(plan, status="running", started_at=started, executor=desc))
        log = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress else (lambda msg: None)
        log(f"sweep {plan.scenario}: {plan.n_runs} runs ({len(plan.cells)} cells × {plan.seeds} seed{'s' if plan.seeds != 1 else ''}), "
            f"{len(done_ok)} already done, on {desc} → {out}")
        with _StopRequest() as stop, _progress_bar(len(todo), plan.scenario, progress) as bar:
            if backend is not None:
                _execute(backend, todo, out, stop, bar)
                finished, backend = backend, None
                finished.close(cancel=stop.signal is not None)
    finally:
        if backend is not None:  # an error: abandon whatever is still running
            backend.close(cancel=True)

    recs = read_records(out, plan)
    rows = result_rows(plan, recs)
    csv_path = write_results_csv(out / "results.csv", list(plan.grid), rows)
    tables_path = out / "tables.md"
    storage.write_text(tables_path, build_tables(rows, plan.grid, title=f"Sweep {plan.scenario}", n_runs=plan.n_runs))
    write_heatmaps(out, rows, plan.grid)
    n_ok = sum(r["status"] == "ok" for r in recs.values())
    n_failed = sum(r["status"] == "failed" for r in recs.values())
    wall = time.perf_counter() - t0
    interrupted = stop.signal is not None
    storage.write_json(
        manifest_path,
        _manifest(
            plan,
            status="interrupted" if interrupted else "complete",
            started_at=started,
            finished_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            executor=desc,
            counts={"runs": plan.n_runs, "ok": n_ok, "failed": n_failed, "missing": plan.n_runs - n_ok - n_failed, "skipped": len(done_ok)},
            wall_time_s=wall,
        ),
    )
    if interrupted:
        print(
            f"sweep {plan.scenario}: interrupted ({stop.signal}) with {n_ok + n_failed} of {plan.n_runs} runs recorded "
            f"in {out}; resume with:\n  {_resume_command(scenario, out, grid, seeds, user_overrides)}",
            file=sys.stderr,
            flush=True,
        )
        raise KeyboardInterrupt
    log(f"sweep {plan.scenario}: {n_ok} ok, {n_failed} failed, {len(done_ok)} skipped of {plan.n_runs} runs "
        f"in {wall:.1f} s → {out}")
    return SweepResult(
        out_dir=out,
        n_runs=plan.n_runs,
        n_ok=n_ok,
        n_failed=n_failed,
        n_skipped=len(done_ok),
        wall_s=wall,
        results_csv=csv_path,
        tables=tables_path,
        manifest=manifest_path,
    )
