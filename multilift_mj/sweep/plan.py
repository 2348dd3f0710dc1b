"""The plan of a sweep (SPEC §6): grid parsing, cells × replicates, run ids and seeds.

A sweep is the cartesian product of its grid cells (every combination of the swept
values, in the grid's key order, last key fastest) and `seeds` replicates per cell.
Run ``c{cell:03d}_r{rep:02d}`` gets the seed
``SeedSequence([scenario seed, cell, replicate]).generate_state(1)[0]``, so its
numbers depend on neither the worker count nor the order the runs finish in.

Planning validates everything (every cell is built into a valid scenario) and runs
and writes nothing.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import os
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from multilift_mj.config import (
    ConfigError,
    Scenario,
    SweepConfig,
    apply_overrides,
    load_scenario,
    resolve_path,
    sc_to_raw,
    scenario_from_dict,
)
from multilift_mj.faults import Fault, get_fault_field

FAIL_ENV = "MULTILIFT_SWEEP_FAIL_RUN"
CRASH_ENV = "MULTILIFT_SWEEP_CRASH_RUN"
#: Most runs in one sweep (the plan is built in memory; 1400 is the full study).
MAX_RUNS = 1_000_000
#: The seeding rule, stated in the manifest.
SEED_RULE = "numpy.random.SeedSequence([scenario seed, cell, replicate]).generate_state(1)[0]"


@dataclass(frozen=True)
class RunTask:
    """One run, as shipped to a worker (picklable; no Scenario object inside).

    It carries the resolved scenario itself, not its path, so a worker needs only the
    package installed: no scenario file, no shared filesystem (`task_scenario`).
    """

    #: This run's resolved scenario as plain sections (`config.sc_to_raw`; [sweep] emptied):
    #: the file, the sweep's --set overrides and the cell's values, all applied.
    scenario: dict[str, Any]
    #: Where it came from (for messages only).
    source: str
    #: The sweep's --set overrides followed by this cell's values (the cell wins); already
    #: applied in `scenario`, kept for the record.
    overrides: dict[str, Any]
    values: dict[str, Any]
    cell: int
    replicate: int
    seed: int
    run_id: str
    #: Test hook: "" normally, "raise" or "crash" (see multilift_mj.sweep.execute).
    fail: str = ""
    #: The text of the scenario's own aero table (aero.table), "" for the shipped one.
    aero_table_csv: str = ""
    #: sha256 of this run's resolved scenario (less [scenario] and [sweep]) and aero table
    #: text: its record carries it, and resume takes a record only if it matches.
    config_sha256: str = ""


def task_scenario(task: RunTask) -> Scenario:
    """The scenario of one run, built (and validated) from what the task carries.

    A custom aero table travels as text and is written once per worker machine to its
    temp folder under its content hash."""
    raw = {sec: [dict(b) for b in body] if isinstance(body, list) else dict(body) for sec, body in task.scenario.items()}  # [[faults]]: a list
    if task.aero_table_csv:
        import tempfile

        from multilift_mj import storage

        digest = hashlib.sha256(task.aero_table_csv.encode()).hexdigest()[:16]
        path = Path(tempfile.gettempdir()) / f"multilift_aero_{digest}.csv"
        if not path.is_file():
            storage.write_text(path, task.aero_table_csv)
        raw["aero"]["table"] = str(path)
    return scenario_from_dict(raw, f"{task.source} [{task.run_id}]")


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: every cell has been built into a valid scenario."""

    scenario: str
    scenario_path: str
    scenario_seed: int
    grid: dict[str, list]
    seeds: int
    #: Overrides applied to every run (the caller's, less any sweep.* keys).
    overrides: dict[str, Any]
    cells: list[dict[str, Any]]
    tasks: list[RunTask]
    #: sha256 of the resolved base scenario (without [scenario] and [sweep]); resume checks it.
    config_sha256: str

    @property
    def n_runs(self) -> int:
        return len(self.tasks)


def run_id(cell: int, replicate: int) -> str:
    return f"c{cell:03d}_r{replicate:02d}"


def derive_seed(scenario_seed: int, cell: int, replicate: int) -> int:
    """Seed of one run from (scenario seed, cell index, replicate index): order-free."""
    return int(np.random.SeedSequence([int(scenario_seed), int(cell), int(replicate)]).generate_state(1)[0])


def _field_type(key: str) -> Any:
    parts = key.split(".")
    if parts[0] == "faults" and len(parts) == 3 and parts[1].isdigit():
        return typing.get_type_hints(Fault).get(parts[2], str)  # the field is checked when the cell is built
    hints = typing.get_type_hints(Scenario)
    if len(parts) != 2 or parts[0] not in hints or parts[0] in ("source", "sweep"):
        raise ConfigError(f"--grid {key}: unknown key (expected section.key, e.g. wind.speed_mps)")
    fields = typing.get_type_hints(hints[parts[0]])
    if parts[1] not in fields:
        raise ConfigError(f"--grid {key}: unknown key (known in [{parts[0]}]: {', '.join(fields)})")
    return fields[parts[1]]


def _parse_scalar(text: str) -> Any:
    import tomllib

    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # bare word: a string, as with --set


def parse_grid_arg(text: str) -> tuple[str, list]:
    """'cable.angle_deg=33,35' → ('cable.angle_deg', [33.0, 35.0]).

    Values are TOML scalars (bare words are strings), converted to the key's type
    (an integer given for a float key becomes a float). Raises ConfigError on a
    malformed argument or an unknown key; whether the values are allowed is checked
    when the sweep is planned.
    """
    if "=" not in text:
        raise ConfigError(f"--grid {text!r}: expected key=v1,v2,…")
    key, _, rest = text.partition("=")
    key = key.strip()
    if not key:
        raise ConfigError(f"--grid {text!r}: missing key before '='")
    typ = _field_type(key)
    if typing.get_origin(typ) is tuple:
        raise ConfigError(f"--grid {key}: list-valued keys cannot be swept from the command line; use the scenario's [sweep] table")
    items = [s.strip() for s in rest.split(",")]
    if not rest.strip() or any(not s for s in items):
        raise ConfigError(f"--grid {text!r}: expected a comma-separated list of values after '='")
    values = []
    for s in items:
        v = _parse_scalar(s)
        if typ is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if typ in (int, float) and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise ConfigError(f"--grid {key} = {s!r}: expected a number")
        values.append(v)
    return key, values


def _jsonable(obj: Any) -> Any:
    """Tuples → lists etc., so manifests compare equal after a JSON round trip."""
    return json.loads(json.dumps(obj, default=str))


def _config_hash(sc: Scenario) -> str:
    d = sc.to_dict()
    d.pop("scenario", None)
    d.pop("sweep", None)
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def run_config_hash(resolved: dict[str, Any], aero_table_csv: str = "") -> str:
    """sha256 of one run's resolved sections (`sc_to_raw`, less [scenario] and [sweep])
    and its custom aero table's text: the identity its record is checked against."""
    d = {k: v for k, v in resolved.items() if k not in ("scenario", "sweep")}
    d["aero_table_sha256"] = hashlib.sha256(aero_table_csv.encode()).hexdigest() if aero_table_csv else ""
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def _hook_ids(var: str) -> set[str]:
    return {s.strip() for s in os.environ.get(var, "").split(",") if s.strip()}


def _base_scenario(path: Path, user_overrides: dict[str, Any], grid: dict[str, list] | None) -> Scenario:
    """The scenario with the --set overrides. A swept fault field may be needed for that
    (a fault made by --set has no t_s until the grid gives one; a shortened run's file
    fault lies beyond its end): then the base takes each swept fault field's first value
    (every cell sets its own)."""
    try:
        return load_scenario(path, user_overrides or None)
    except ConfigError:
        swept = {**load_scenario(path).sweep.grid, **{k[len("sweep.grid."):]: v for k, v in user_overrides.items() if k.startswith("sweep.grid.")}, **(grid or {})}
        first = {k: v[0] for k, v in swept.items() if k.startswith("faults.") and k not in user_overrides and isinstance(v, (list, tuple)) and v}
        if not first:
            raise
        return load_scenario(path, {**user_overrides, **first})


def plan_sweep(
    scenario: str | Path,
    *,
    grid: dict[str, list] | None = None,
    seeds: int | None = None,
    overrides: dict[str, Any] | None = None,
) -> SweepPlan:
    """Resolve grid and seeds and build every cell's scenario; ConfigError on bad input.

    `grid` entries replace the scenario's [sweep] grid key by key (keys not named
    keep the scenario's values; new keys are appended). Nothing is run or written.
    """
    user_overrides = dict(overrides or {})
    path = resolve_path(scenario)
    base = _base_scenario(path, user_overrides, grid)
    run_overrides = {k: v for k, v in user_overrides.items() if not k.startswith("sweep.")}

    merged: dict[str, Any] = {k: list(v) for k, v in base.sweep.grid.items()}
    for key, values in (grid or {}).items():
        merged[key] = values
    n_seeds = base.sweep.seeds if seeds is None else seeds
    if isinstance(n_seeds, bool) or not isinstance(n_seeds, int) or n_seeds < 1:
        raise ConfigError(f"--seeds = {n_seeds!r}: must be an integer >= 1")

    bare = dataclasses.replace(base, sweep=SweepConfig())
    norm: dict[str, list] = {}
    for key, values in merged.items():
        _field_type(key)
        if key == "sim.seed":
            raise ConfigError("--grid sim.seed: run seeds are derived from (sim.seed, cell, replicate); use --seeds N")
        if key in run_overrides:
            raise ConfigError(f"--set {key}: the key is also swept; give its values with --grid {key}=…")
        if not isinstance(values, (list, tuple)) or len(values) == 0:
            raise ConfigError(f"--grid {key} = {values!r}: must be a non-empty list of values")
        out = []
        for v in values:
            sc_v = apply_overrides(bare, {key: v}, where="--grid" if key in (grid or {}) else "[sweep] grid")
            got = get_fault_field(sc_v.faults, key) if key.startswith("faults.") else getattr(getattr(sc_v, key.split(".")[0]), key.split(".")[1])
            out.append(list(got) if isinstance(got, tuple) else got)
        if len({json.dumps(v) for v in out}) != len(out):
            raise ConfigError(f"--grid {key} = {values!r}: values repeat")
        norm[key] = out

    keys = list(norm)
    n_cells = int(np.prod([len(v) for v in norm.values()], dtype=float)) if norm else 1
    if n_cells * n_seeds > MAX_RUNS:
        raise ConfigError(f"--seeds = {n_seeds} over {n_cells} grid cells: {n_cells * n_seeds:.3g} runs, at most {MAX_RUNS:g} in one sweep")
    cells = [dict(zip(keys, combo)) for combo in itertools.product(*norm.values())]

    fail_ids, crash_ids = _hook_ids(FAIL_ENV), _hook_ids(CRASH_ENV)
    tables: dict[str, str] = {}  # aero.table path → its text
    tasks = []
    for c, cell in enumerate(cells):
        # Every cell is built: combinations may be invalid even when every value alone is fine.
        resolved = sc_to_raw(apply_overrides(bare, cell, where="--grid"))
        table = resolved["aero"]["table"]
        if table and table not in tables:
            if resolved["aero"]["enabled"]:
                from multilift_mj.physics.aero import table_problem

                problem = table_problem(table)
                if problem is not None:
                    raise ConfigError(f"{base.source}: aero.table = {table!r}: {problem}")
            try:
                tables[table] = Path(table).read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as e:
                raise ConfigError(f"{base.source}: aero.table = {table!r}: {type(e).__name__}: {e}") from None
        cell_hash = run_config_hash(resolved, tables.get(table, ""))
        for r in range(n_seeds):
            rid = run_id(c, r)
            tasks.append(
                RunTask(
                    scenario=resolved,
                    source=str(path.resolve()),
                    overrides={**run_overrides, **cell},
                    values=dict(cell),
                    cell=c,
                    replicate=r,
                    seed=derive_seed(base.sim.seed, c, r),
                    run_id=rid,
                    fail="crash" if rid in crash_ids else "raise" if rid in fail_ids else "",
                    aero_table_csv=tables.get(table, ""),
                    config_sha256=cell_hash,
                )
            )
    return SweepPlan(
        scenario=base.scenario.name,
        scenario_path=str(path.resolve()),
        scenario_seed=base.sim.seed,
        grid=norm,
        seeds=n_seeds,
        overrides=_jsonable(run_overrides),
        cells=cells,
        tasks=tasks,
        config_sha256=_config_hash(bare),
    )
