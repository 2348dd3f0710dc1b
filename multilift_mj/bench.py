"""`multilift bench`: speed of the simulator against its targets (SPEC §10).

Targets (on one core of the project's 2-core machine): end-to-end realtime factor
≥ 100 for transport_4heli with everything on; overhead ≤ 3× the physics-only floor;
median allocation ≤ 30 µs; cost per simulated second growing no worse than
linearly in N. Figures are medians of `repeats` runs in one process, after a warm-up
run (numba loads or compiles its kernels once per installation).

End-to-end figures are the compiled run loop (`run.compiled`), what `multilift run` and
sweeps use. Per-call figures time the Python entry points on the same run's inputs:
`control_step_us_median` is `Simulation.control` (the readable loop's control step),
`allocation_us_median` is `CableForceAllocator.allocate` as the loop calls it
(linearisation refresh + unconstrained shortcut, ProxSuite when a constraint binds),
`allocation_qp_us_median` the same wrenches with ProxSuite solving every call. The
compiled loop's own cost per control step is `compiled_step_us_mean` (everything,
physics included) and `overhead_us_per_control_step` (everything but the physics).
`constrained_realtime_factor` is the 4-helicopter hover with separation rows binding
all the time (44 m): the allocator's certified active-set path.

Reinforcement learning (`rl_bench`): `rl_steps_per_s` is one Gymnasium environment
(``hover_mc_cable_angle`` at the wrench layer, uniform random residuals, resets
included) stepping through the compiled step (`run.handoff.SteppedLoop`);
`rl_vector_steps_per_s` the vector environment (`gym.vector`: ``rl_vector_envs`` = 16
copies stepped in one compiled call per step, aggregate), against ``hover_compiled_step_us``
(`multilift run`'s compiled step on the same hover: the target is 1/1.5 of 1/that);
`rl_python_steps_per_s` the same environment with ``sim.compiled_loop = false`` (the
readable Python step, what every environment ran before). `li2014_realtime_factor` is
transport_4heli flown by the `li2014` design, beside `realtime_factor` (anchored).

Scenario features (`feature_bench`): `estimation_realtime_factor` is transport_4heli
with `estimation.mode = "payload_ins"` (the error-state filter on the payload's GNSS/IMU,
a stage of the compiled step), `ground_realtime_factor` the first 120 s (30 s with --quick:
hook-up, take-up and lift-off) of transport_4heli_ground (contact and ground phases, in
the compiled step), each beside `realtime_factor`.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from multilift_mj.config import load_scenario
from multilift_mj.geometry import ring_cable_length
from multilift_mj.run import Simulation, StepProbe

N_VALUES = (3, 4, 6, 8, 12, 16)
#: Team sizes flown on the study's 50 m cables (`hover_12heli`, formation.layout "auto").
N_VALUES_50M = (8, 12, 16)


def _e2e(sc) -> tuple[float, float]:
    sim = Simulation(sc)
    t0 = time.perf_counter()
    res = sim.run()
    wall = time.perf_counter() - t0
    return res.summary["sim_time_s"], wall


def _physics_only(sc) -> float:
    """Wall time of the compiled model stepped with constant controls, no project hooks."""
    sim = Simulation(sc)
    m, d = sim.model, sim.data
    n = int(round(sc.sim.duration_s / m.opt.timestep))
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    return time.perf_counter() - t0


def _step_timings(sc, seconds: float = 20.0) -> tuple[float, float, float]:
    """Median control-step and allocation times (µs) over a run of `seconds` through
    the Python loop, and the median of ProxSuite solving the same wrenches every call."""
    import dataclasses

    from multilift_mj.control.allocation import CableForceAllocator
    from multilift_mj.run.assembly import allocator_settings

    ctrl_t: list[float] = []
    alloc_t: list[float] = []
    wrenches: list[np.ndarray] = []

    def allocation(sim, wrench, res, seconds):
        alloc_t.append(seconds)
        wrenches.append(np.array(wrench))

    probe = StepProbe(allocation=allocation, control=lambda sim, seconds: ctrl_t.append(seconds))
    sim = Simulation(sc.replace(**{"sim.duration_s": seconds}), probe=probe)
    sim.run()
    qp = CableForceAllocator(sim.g, dataclasses.replace(allocator_settings(sc), unconstrained_shortcut=False, active_set_shortcut=False))
    qp_t: list[float] = []
    for w in wrenches:
        t0 = time.perf_counter()
        qp.allocate(w, sim.alpha)
        qp_t.append(time.perf_counter() - t0)
    return statistics.median(ctrl_t) * 1e6, statistics.median(alloc_t) * 1e6, statistics.median(qp_t) * 1e6


def _reference_rtf(sc, seconds: float = 10.0) -> float:
    """The hand-written reference simulator (validation/reference.py, RK4 at the physics step) on
    the same case from the same equilibrium, commands held: a peer of the MuJoCo path."""
    from multilift_mj.validation import mujoco_state
    from multilift_mj.validation import reference as ref

    sim = Simulation(sc)
    mujoco.mj_forward(sim.model, sim.data)
    p = ref.ReferenceParams.from_scenario(sc, aero=sim.aero, heli_drag=True)
    x = mujoco_state(sim.data, sim.idx)
    init = sim.init
    commands = np.column_stack([init.heli_euler, init.thrust])  # (φ, θ, ψ, T)
    wind = sim.wind.mean_ned
    h = sc.sim.physics_dt_s
    t0 = time.perf_counter()
    ref.rk4_integrate(p, x, seconds, h, commands, wind)
    return seconds / (time.perf_counter() - t0)


def sweep_bench(runs: int = 140, workers: int = 2, quick: bool = False, baseline_seeds: int | None = None) -> dict[str, Any]:
    """Sweep throughput on the cable-angle Monte Carlo grid (70 cells; `runs` is rounded
    up to whole replicates of every cell, K runs), on `workers` local processes, against
    the same K runs one after another in this warmed process.

    sweep_overhead_ratio = sweep wall / (Σ single-run wall / W): what the sweep adds to
    its runs (worker start-up, scheduling, records, results.csv, tables, heat maps);
    sweep_floor_ratio = sweep wall / (K × physics-only wall of one run / W);
    per_run_fixed_cost_s = (sweep wall × W − Σ single-run wall) / K. A single run is
    `run_scenario(sc, seed)`: model build included. baseline_seeds: time only that many
    replicates of every cell serially and scale (for the 1400-run grid)."""
    import tempfile

    from multilift_mj.run import run_scenario
    from multilift_mj.sweep import plan_sweep, run_sweep
    from multilift_mj.sweep.plan import task_scenario

    name = "hover_mc_cable_angle"
    over = {"sim.duration_s": 30.0} if quick else {}
    cells = len(plan_sweep(name, seeds=1, overrides=over).tasks)
    plan = plan_sweep(name, seeds=max(1, math.ceil(runs / cells)), overrides=over)
    scs = [task_scenario(t) for t in plan.tasks]
    run_scenario(scs[0], seed=plan.tasks[0].seed)  # warm-up: numba loads the loop
    # The serial baseline: the first `baseline_seeds` replicates of every cell (all of
    # them by default), scaled to the K runs (runs of one cell cost alike).
    base = [i for i, t in enumerate(plan.tasks) if t.replicate < (baseline_seeds or plan.seeds)]
    serial = 0.0
    for i in base:
        t0 = time.perf_counter()
        run_scenario(scs[i], seed=plan.tasks[i].seed)
        serial += time.perf_counter() - t0
    serial *= len(plan.tasks) / len(base)
    phys = _physics_only(scs[0])
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_sweep(name, seeds=plan.seeds, overrides=over, workers=workers, out_dir=Path(tmp) / "sweep", progress=False)
        wall = time.perf_counter() - t0
    k = len(plan.tasks)
    return {
        "scenario": name,
        "runs": k,
        "workers": workers,
        "sim_time_per_run_s": scs[0].sim.duration_s,
        "sweep_wall_s": wall,
        "single_run_wall_mean_s": serial / k,
        "physics_only_wall_s": phys,
        "sweep_overhead_ratio": wall / (serial / workers),
        "sweep_floor_ratio": wall / (k * phys / workers),
        "runs_per_s": k / wall,
        "per_run_fixed_cost_s": (wall * workers - serial) / k,
        "runs_ok": res.n_ok,
        "baseline_runs": len(base),
    }


#: Copies of the vector environment's figure (the issue's K).
VECTOR_ENVS = 16


def _timed_steps(env, steps: int, warm_up: int, reset_on_end: bool) -> float:
    """Seconds for `steps` random residual actions (uniform ±0.2) on a Gymnasium environment
    (single or vector), after `warm_up` steps (the kernels load, or compile, once)."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (steps, *env.action_space.shape)).astype(np.float32)
    try:
        env.reset(seed=0)
        for a in actions[:warm_up]:
            env.step(a)
        env.reset(seed=1)
        t0 = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if reset_on_end and (terminated or truncated):  # a vector environment resets its copies itself
                env.reset()
        return time.perf_counter() - t0
    finally:
        env.close()


def _rl_steps_per_s(steps: int, compiled: bool) -> float:
    """Control steps per second of one Gymnasium environment on random residuals."""
    from multilift_mj.gym import MultiliftEnv

    env = MultiliftEnv("hover_mc_cable_angle", "wrench", {"sim.compiled_loop": compiled}, seed=0)
    return steps / _timed_steps(env, steps, 200, reset_on_end=True)


def _rl_vector_steps_per_s(steps: int, num_envs: int = VECTOR_ENVS) -> float:
    """Aggregate control steps per second of `gym.vector.MultiliftVectorEnv` (K copies in one
    compiled call) on random residuals, next-step autoresets included."""
    from multilift_mj.gym.vector import MultiliftVectorEnv

    env = MultiliftVectorEnv(num_envs, "hover_mc_cable_angle", seed=0)
    return steps * num_envs / _timed_steps(env, steps, 50, reset_on_end=False)


def rl_bench(quick: bool = False) -> dict[str, float]:
    """The reinforcement-learning figures of the module docstring."""
    steps = 3000 if quick else 20000
    li = load_scenario("transport_4heli").replace(**{"control.design": "li2014", "sim.duration_s": 30.0 if quick else 120.0})
    _e2e(li.replace(**{"sim.duration_s": 1.0}))
    sim_s, wall = _e2e(li)
    hover = load_scenario("hover_mc_cable_angle").replace(**{"sim.duration_s": 30.0 if quick else 120.0})
    _e2e(hover.replace(**{"sim.duration_s": 1.0}))
    hover_s, hover_wall = _e2e(hover)
    return {
        "rl_vector_steps_per_s": _rl_vector_steps_per_s(200 if quick else 1500),
        "rl_vector_envs": VECTOR_ENVS,
        "hover_compiled_step_us": hover_wall / (hover_s / hover.sim.control_dt_s) * 1e6,
        "rl_steps_per_s": _rl_steps_per_s(steps, compiled=True),
        "rl_python_steps_per_s": _rl_steps_per_s(max(steps // 10, 1000), compiled=False),
        "li2014_realtime_factor": sim_s / wall,
    }


def feature_bench(quick: bool = False) -> dict[str, float]:
    """The scenario-feature figures of the module docstring."""
    duration = 30.0 if quick else 120.0
    est = load_scenario("transport_4heli").replace(**{"estimation.mode": "payload_ins", "sim.duration_s": duration})
    ground = load_scenario("transport_4heli_ground").replace(**{"sim.duration_s": duration})
    out = {}
    for key, sc in (("estimation_realtime_factor", est), ("ground_realtime_factor", ground)):
        _e2e(sc.replace(**{"sim.duration_s": 1.0}))
        sim_s, wall = _e2e(sc)
        out[key] = sim_s / wall
    return out


def run_bench(repeats: int = 3, quick: bool = False, sweep_runs: int = 1400, workers: int = 2) -> dict[str, Any]:
    """Every figure of the module docstring; `sweep` is `sweep_bench(sweep_runs, workers)`
    with its serial baseline over one replicate of every cell (None with sweep_runs = 0).
    The default is the whole 1400-run cable-angle grid, where the ≤ 1.15 target is set
    (about 4 min here); --quick runs 70 runs of 30 s."""
    duration = 30.0 if quick else None
    base = load_scenario("transport_4heli")
    sc = base if duration is None else base.replace(**{"sim.duration_s": duration})
    _e2e(sc.replace(**{"sim.duration_s": 1.0}))  # warm-up: numba loads (or compiles) the loop
    runs = [_e2e(sc) for _ in range(repeats)]
    sim_s = runs[0][0]
    wall_e2e = statistics.median(w for _, w in runs)
    wall_phys = statistics.median(_physics_only(sc) for _ in range(repeats))
    ctrl_us, alloc_us, alloc_qp_us = _step_timings(sc, 10.0 if quick else 20.0)
    n_ctrl = sim_s / sc.sim.control_dt_s
    per_n: dict[str, Any] = {}
    hover_s = 10.0 if quick else 30.0
    # Cost versus N: the 2000 kg hover Monte Carlo case (feasible for every N: the
    # 6500 kg load would put N = 3 at its tension limit), noise and turbulence on,
    # cables long enough for the 26 m-separation ring.
    hover = load_scenario("hover_mc_cable_angle")
    for n in N_VALUES:
        L0 = ring_cable_length(n, math.radians(hover.cable.angle_deg), hover.control.min_separation_m, hover.cable.length_m)
        scn = hover.replace(**{"helicopters.count": n, "sim.duration_s": hover_s, "cable.length_m": L0})
        t_sim, wall = 0.0, []
        for _ in range(max(repeats, 5)):  # short runs on a noisy machine: a few more
            sim = Simulation(scn)
            t0 = time.perf_counter()
            summary = sim.run().summary
            wall.append(time.perf_counter() - t0)
            t_sim = summary["sim_time_s"]
        wall = statistics.median(wall)
        per_n[str(n)] = {
            "realtime_factor": t_sim / wall,
            "wall_per_sim_s": wall / max(t_sim, 1e-9),
            "cable_length_m": L0,
            "stability_code": summary["stability_code"],
        }
    # The same sizes on the study's 50 m cables: a 12 t 20 ft container in 10 m/s wind with
    # turbulence, the layout `auto` picks (two rings / optimised; the ring would stagger).
    per_n_50m: dict[str, Any] = {}
    for n in N_VALUES_50M:
        scn = load_scenario("hover_12heli").replace(**{"helicopters.count": n, "sim.duration_s": hover_s})
        sim = Simulation(scn)
        t0 = time.perf_counter()
        summary = sim.run().summary
        wall = time.perf_counter() - t0
        per_n_50m[str(n)] = {
            "realtime_factor": summary["sim_time_s"] / wall,
            "cable_length_m": scn.cable.length_m,
            "layout": sim.layout.kind,
            "layout_separation_m": sim.layout.separation_m,
            "stability_code": summary["stability_code"],
            "min_separation_m": summary["min_separation_m"],
            "max_tension_N": summary["max_tension_N"],
            "capacity_exceeded": summary["capacity_exceeded"],
            "allocation_qp_steps": summary["allocation_qp_steps"],
            "control_steps": int(round(summary["sim_time_s"] / scn.sim.control_dt_s)),
        }
    # Binding constraints: the same hover with 44 m separation on the plain ring (~45 m
    # apart), so separation rows bind all the time: the certified active-set shortcut
    # answers in the compiled loop, ProxSuite (via Python) when the active set changes.
    bound = hover.replace(**{"sim.duration_s": hover_s, "control.min_separation_m": 44.0, "formation.layout": "ring"})
    walls, t_bound = [], 0.0
    for _ in range(repeats):
        sim = Simulation(bound)
        t0 = time.perf_counter()
        t_bound = sim.run().summary["sim_time_s"]
        walls.append(time.perf_counter() - t0)
    constrained_rtf = t_bound / statistics.median(walls)
    # Growth against linear: (cost(N) / cost(3)) / (N / 3); ≤ 1 is no worse than linear.
    c3 = per_n[str(N_VALUES[0])]["wall_per_sim_s"]
    for n in N_VALUES:
        per_n[str(n)]["cost_vs_linear_from_3"] = (per_n[str(n)]["wall_per_sim_s"] / c3) / (n / N_VALUES[0])
    realtime = sim_s / wall_e2e
    overhead = (wall_e2e / sim_s) / (wall_phys / sc.sim.duration_s)
    phys_per_ctrl = wall_phys / (sc.sim.duration_s / sc.sim.control_dt_s)
    sweep = sweep_bench(70 if quick else sweep_runs, workers, quick, baseline_seeds=1) if sweep_runs > 0 else None
    rl = rl_bench(quick)
    feat = feature_bench(quick)
    return {
        **rl,
        **feat,
        "realtime_factor": realtime,
        "physics_only_realtime_factor": sc.sim.duration_s / wall_phys,
        "overhead_ratio": overhead,
        "control_step_us_median": ctrl_us,
        "allocation_us_median": alloc_us,
        "allocation_qp_us_median": alloc_qp_us,
        "compiled_step_us_mean": wall_e2e / n_ctrl * 1e6,
        "overhead_us_per_control_step": (wall_e2e / n_ctrl - phys_per_ctrl) * 1e6,
        "reference_realtime_factor": _reference_rtf(sc, 5.0 if quick else 20.0),
        "constrained_realtime_factor": constrained_rtf,
        "per_n": per_n,
        "per_n_50m": per_n_50m,
        "sweep": sweep,
        "targets_met": {
            "realtime_factor>=100": realtime >= 100.0,
            "overhead_ratio<=3": overhead <= 3.0,
            "allocation_us_median<=30": alloc_us <= 30.0,
            "per_n_no_worse_than_linear": all(v["cost_vs_linear_from_3"] <= 1.0 for v in per_n.values()),
            "rl_steps_per_s>=10x_python": rl["rl_steps_per_s"] >= 10.0 * rl["rl_python_steps_per_s"],
            "rl_vector_within_1.5x_of_K_compiled_steps": rl["rl_vector_steps_per_s"] * rl["hover_compiled_step_us"] * 1e-6 >= 1 / 1.5,
            "li2014_realtime_factor>=0.8x_anchored": rl["li2014_realtime_factor"] >= 0.8 * realtime,
            "estimation_realtime_factor>=0.7x_truth": feat["estimation_realtime_factor"] >= 0.7 * realtime,
            "ground_realtime_factor>=0.5x_contact_free": feat["ground_realtime_factor"] >= 0.5 * realtime,
            "sweep_overhead_ratio<=1.15": None if sweep is None else sweep["sweep_overhead_ratio"] <= 1.15,
        },
        "sim_time_s": sim_s,
        "repeats": repeats,
        "physics_dt_s": sc.sim.physics_dt_s,
        "control_dt_s": sc.sim.control_dt_s,
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(),
            "python": platform.python_version(),
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
        },
    }
