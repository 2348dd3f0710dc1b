"""Monte Carlo sweeps (SPEC §6): grid cells × replicates, run in parallel, tabulated.

A sweep is the cartesian product of its grid cells (every combination of the swept
values, in the grid's key order, last key fastest) and `seeds` replicates per cell.
Run ``c{cell:03d}_r{rep:02d}`` gets the seed
``SeedSequence([scenario seed, cell, replicate]).generate_state(1)[0]``, so its
numbers depend on neither the worker count nor the order the runs finish in.

Output folder (default ``renders/sweeps/<scenario>/`` under the current directory)::

    sweep.json               manifest: scenario, grid, seeds, overrides, counts, wall time
    runs/<run_id>.json       one small record per run: swept values, seed, status
                             ("ok" | "failed"), error ("Type: message"), summary
                             metrics (summary.json without the config)
    results.csv              one row per finished run, sorted by (cell, replicate)
    tables.md                stability, mean position error, mean attitude error
    heatmap_stability.png, heatmap_pos_err.png, heatmap_att_err.png

Modules:

    plan      grid parsing, the run plan, run ids and seeds (nothing runs or is written)
    execute   local processes / Dask executors, per-run records, resume, interruption,
              run_sweep; who writes what, failure handling and the test hooks
    report    results.csv, tables.md and the heat maps, rebuilt from the run records
"""

from multilift_mj.sweep.execute import (
    DEFAULT_SWEEP_ROOT,
    SweepResult,
    read_records,
    run_one,
    run_sweep,
)
from multilift_mj.sweep.plan import (
    CRASH_ENV,
    FAIL_ENV,
    SEED_RULE,
    RunTask,
    SweepPlan,
    derive_seed,
    parse_grid_arg,
    plan_sweep,
    run_id,
    task_scenario,
)
from multilift_mj.sweep.report import (
    METRICS,
    RESULT_COLUMNS,
    ROW_KEY,
    UNSTABLE_ERROR_VALUE,
    TableStats,
    build_tables,
    result_rows,
    table_stats,
    write_heatmaps,
    write_results_csv,
)

__all__ = [
    "CRASH_ENV",
    "DEFAULT_SWEEP_ROOT",
    "FAIL_ENV",
    "METRICS",
    "RESULT_COLUMNS",
    "ROW_KEY",
    "SEED_RULE",
    "UNSTABLE_ERROR_VALUE",
    "RunTask",
    "SweepPlan",
    "SweepResult",
    "TableStats",
    "build_tables",
    "derive_seed",
    "parse_grid_arg",
    "plan_sweep",
    "read_records",
    "result_rows",
    "run_id",
    "run_one",
    "run_sweep",
    "table_stats",
    "task_scenario",
    "write_heatmaps",
    "write_results_csv",
]
