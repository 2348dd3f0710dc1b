"""The validation report: runs the checks, writes report.json and the plots (SPEC §8).

`run_validation(out_dir)` runs the three checks of `multilift_mj.validation.checks`
and writes ``out_dir/report.json`` (derivatives, trajectories, energy), the PNG plots
of the differences (derivatives.png, trajectory_<case>.png, energy.png) and prints a
table.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from multilift_mj.storage import save_figure, write_json
from multilift_mj.validation.checks import (
    MAX_DERIVATIVE_REL_ERR,
    MAX_ENERGY_DRIFT,
    check_derivatives,
    check_energy,
    compare_trajectory,
    trajectory_cases,
)

__all__ = ["run_validation"]


# --- plots ----------------------------------------------------------------------------


def _plot_trajectory(res: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res["_t"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    labels = ("payload position error (m)", "payload attitude error (deg)", "tension error / peak tension")
    floor = 1e-16
    for dt, series in zip(res["dt"], res["_series"]):
        for ax, e in zip(axes, series):
            ax.semilogy(t, np.maximum(e, floor), lw=0.9, label=f"MuJoCo RK4 dt = {dt:g} s")
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(loc="lower right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{res['case']}: MuJoCo − reference (reference RK4, h = {res['_h_ref']:g} s)")
    save_figure(fig, path, dpi=110)


def _plot_energy(res: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    ax.plot(res["_t"], (res["_mj"] - res["_mj"][0]) / abs(res["_mj"][0]), label="MuJoCo RK4")
    ax.plot(res["_t"], (res["_ref"] - res["_ref"][0]) / abs(res["_ref"][0]), "--", label="reference RK4")
    ax.set(xlabel="t (s)", ylabel="(E − E0) / E0", title=f"Energy drift, c = 0, no air, no thrust, gravity off (dt = {res['_dt']:g} s, E0 = {res['_E0']:.4g} J)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    save_figure(fig, path, dpi=110)


def _plot_derivatives(res: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = np.maximum(res["per_state"], 1e-17)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    a1.semilogy(e, ".", ms=3)
    a1.axhline(MAX_DERIVATIVE_REL_ERR, color="r", ls="--", label="requirement 1e-6")
    a1.set(xlabel="random state", ylabel="max relative error over groups", title=f"Derivatives at {res['n_states']} random states")
    a1.legend()
    names = list(res["group_max"])
    a2.barh(names, [max(res["group_max"][k], 1e-17) for k in names])
    a2.set_xscale("log")
    a2.set(xlabel="max relative error", title="per quantity group")
    save_figure(fig, path, dpi=110)


# --- entry point ----------------------------------------------------------------------


def _table(report: dict[str, Any], extras: dict[str, Any]) -> str:
    d = report["derivatives"]
    lines = [
        f"derivatives: {d['n_states']} random states, max relative error {d['max_rel_err']:.2e} (≤ {MAX_DERIVATIVE_REL_ERR:g} required;"
        f" force hook paths: {', '.join(extras['_hook_paths'])})",
        "trajectories (MuJoCo RK4 vs reference RK4):",
        f"  {'case':<24} {'dt (s)':>8} {'pos err (m)':>12} {'att err (deg)':>14} {'tension rel':>12}",
    ]
    for tr in report["trajectories"]:
        for i, dt in enumerate(tr["dt"]):
            lines.append(f"  {tr['case'] if i == 0 else '':<24} {dt:>8g} {tr['max_pos_err_m'][i]:>12.3e} {tr['max_att_err_deg'][i]:>14.3e} {tr['max_tension_rel_err'][i]:>12.3e}")
        o = extras[tr["case"]]
        lines.append(
            f"  {'':<24} observed order (pos) {tr['observed_order']:.2f}; pairs pos {', '.join(f'{v:.2f}' for v in o['pos'])}"
            f" | att {', '.join(f'{v:.2f}' for v in o['att'])} | tension {', '.join(f'{v:.2f}' for v in o['tension'])}"
        )
    e = report["energy"]
    lines.append(f"energy drift (c = 0, no air, no thrust, g = 0): MuJoCo {e['max_rel_drift_mujoco']:.2e}, reference {e['max_rel_drift_reference']:.2e} (≤ {MAX_ENERGY_DRIFT:g} required)")
    return "\n".join(lines)


def run_validation(out_dir: Path, *, quick: bool = False) -> dict:
    """Run the three checks, write out_dir/report.json and plots, print a table.

    Args:
        out_dir: output folder (created).
        quick: reduced version (fewer states, shorter runs) for the tests.

    Returns:
        The report dict (exactly the structure of report.json).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    der = check_derivatives(100 if quick else 1000, seed=0)
    trajs = [compare_trajectory(case, quick) for case in trajectory_cases(quick)]
    energy = check_energy(5.0 if quick else 20.0)
    report = {
        "derivatives": {"n_states": der["n_states"], "max_rel_err": der["max_rel_err"]},
        "trajectories": [{k: v for k, v in tr.items() if not k.startswith("_")} for tr in trajs],
        "energy": {"max_rel_drift_mujoco": energy["max_rel_drift_mujoco"], "max_rel_drift_reference": energy["max_rel_drift_reference"]},
    }
    write_json(out_dir / "report.json", report)
    _plot_derivatives(der, out_dir / "derivatives.png")
    for tr in trajs:
        _plot_trajectory(tr, out_dir / f"trajectory_{tr['case']}.png")
    _plot_energy(energy, out_dir / "energy.png")
    extras = {tr["case"]: tr["_orders"] for tr in trajs}
    extras["_hook_paths"] = der["hook_paths"]
    print(_table(report, extras))
    print(f"(validation {'quick' if quick else 'full'}: {time.perf_counter() - t_start:.1f} s; report in {out_dir / 'report.json'})")
    return report
