"""``multilift study li2014 --sensitivity``: the li2014 design over the readings the source
leaves open, one factor at a time from the default, then the best pair; the agreement with
both published studies per reading, and the time each took.

The rule and its defaults do not change to fit the tables: this *reports* what each
reading does. Readings (`READINGS`; the source's silence each stands for in brackets):

    noise.hold_s                     0.1, 0.5 s    (how often the command noise is drawn)
    stability.slack_is_loss          true          (whether a slack cable is a loss)
    control.li2014_bottom_separation 2, 4          (the gain rule: the source gives no gains)
    control.li2014_top_separation    2, 4
    W20 scale                        ×0.5, ×2      (eq 5.20/5.21's W20; Table A.3 says 15 m/s)
    aero moment scale                ×0, ×3.5      (the CONEX table is our estimate: Cl, Cm, Cn
                                                    scaled; 3.5 = the potential-flow bound 0.35/0.10)
    run length                       600 s         (the source does not state it)

and, for the report's error budget, command noise off and turbulence off. The best pair
combines the best value of the two factors whose best single reading agrees best (mean of
the two studies' stability-pattern agreement).

Cells (`CELLS`, a documented subset of the published 7 × 10 grids): α = 33, 35, 37, 39° and
E = 1, 15, 60 GPa, each at V = 2, 12, 20 m/s (21 cells): they hold the published losses at
33° and 60 GPa, the stable 35° column (α_g), the 37° = 15 GPa case, and the low, middle and
high winds. Agreement is on those cells only.

Folder ``<study out>/sensitivity/``: one sweep folder per reading and study
(``<reading>/<study>/``, resumable), ``aero_moment_x*.csv`` (the scaled tables),
``sensitivity.json`` and ``sensitivity.md``. The main report (`multilift_mj.studies.li2014`)
takes the error budget from ``sensitivity.json`` when it is there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from multilift_mj import storage
from multilift_mj.studies.li2014_compare import STUDIES, THRESHOLD, stability_pattern
from multilift_mj.studies.li2014_mix import mix_counts

#: The subset of published cells the sensitivity runs (module docstring).
WINDS = [2, 12, 20]
CELLS = {
    "cable_angle": {"cable.angle_deg": [33, 35, 37, 39], "wind.speed_mps": WINDS},
    "stiffness": {"cable.youngs_modulus_mpa": [1000, 15000, 60000], "wind.speed_mps": WINDS},
}
SCENARIOS = {"cable_angle": "hover_mc_cable_angle", "stiffness": "hover_mc_stiffness"}
#: The scenarios' W20 (Table A.3: 15 m/s), the base of the W20 scale.
W20_MPS = 15.0
DEFAULT_SEEDS = 2


@dataclass(frozen=True)
class Reading:
    name: str  # folder name
    #: what it varies: "default", a key, "W20_scale", "aero_moment_scale", "error_budget", "best_pair"
    factor: str
    value: Any
    overrides: dict[str, Any] = field(default_factory=dict)


def single_readings(aero_table: Callable[[float], str]) -> list[Reading]:
    """The default and the one-factor readings (module docstring); `aero_table(scale)` → the
    path of the shipped table with its moment coefficients scaled."""
    r = [Reading("default", "default", None)]
    r += [Reading(f"hold_{v:g}", "noise.hold_s", v, {"noise.hold_s": v}) for v in (0.1, 0.5)]
    r += [Reading("slack_is_loss", "stability.slack_is_loss", True, {"stability.slack_is_loss": True})]
    for key in ("li2014_bottom_separation", "li2014_top_separation"):
        r += [
            Reading(f"{key.split('_')[1]}_{v:g}", f"control.{key}", v, {f"control.{key}": v})
            for v in (2.0, 4.0)
        ]
    r += [Reading(f"W20_x{v:g}", "W20_scale", v, {"wind.W20_mps": W20_MPS * v}) for v in (0.5, 2.0)]
    r += [
        Reading(f"aero_moment_x{v:g}", "aero_moment_scale", v, {"aero.table": aero_table(v)})
        for v in (0.0, 3.5)
    ]
    r += [Reading("duration_600", "sim.duration_s", 600.0, {"sim.duration_s": 600.0})]
    r += [
        Reading("noise_off", "error_budget", "noise off", {"noise.enabled": False}),
        Reading("turbulence_off", "error_budget", "turbulence off", {"wind.turbulence": False}),
    ]
    return r


def write_moment_scaled_table(path: Path, scale: float) -> Path:
    """The shipped CONEX table with Cl, Cm, Cn × `scale` (forces unchanged), in its CSV format."""
    from multilift_mj.physics.aero import COLUMNS, ContainerAero

    t = ContainerAero.default()
    c = t.coefficients.copy()
    c[..., 3:] *= scale
    lines = [
        f"# li2014 --sensitivity: {t.source} with the moment coefficients Cl, Cm, Cn x {scale:g} (forces "
        "unchanged).",
        ",".join(COLUMNS),
    ]
    for i, a in enumerate(t.alpha_deg):
        for j, b in enumerate(t.beta_deg):
            lines.append(f"{a:.1f},{b:.1f}," + ",".join(f"{round(float(x), 10) + 0.0:.10f}" for x in c[i, j]))
    storage.write_text(path, "\n".join(lines) + "\n")
    return path


# --------------------------------------------------------------------------- measures


def _runs(plan: Any, folder: Path) -> list[dict[str, Any]]:
    from multilift_mj.sweep import read_records, result_rows

    return [r for r in result_rows(plan, read_records(folder, plan)) if r.get("status") == "ok"]


def study_measures(exp: str, rows: list[dict[str, Any]], published: dict[str, Any]) -> dict[str, Any]:
    """Agreement of one reading's runs of one study with the published cells they cover:
    stability-pattern agreement, our and the published mix per column, the error by wind."""
    _e, pkey, ckey, col, _label = next(s for s in STUDIES if s[0] == exp)
    pub = published[pkey]
    prow, pcol = pub["rows_wind_speed_mps"], pub[ckey]
    cells: dict[tuple[float, float], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["wind.speed_mps"], r[col]), []).append(r)
    agree, compared, per_col = 0, 0, {}
    from multilift_mj.studies.li2014_mix import decode_mix

    for (v, c), runs in sorted(cells.items()):
        i, j = prow.index(v), pcol.index(c)
        mine = float(np.mean([r["stability_code"] for r in runs]))
        p = pub["stability_mean"][i][j]
        compared += 1
        agree += int(stability_pattern([[p]])[0, 0] == stability_pattern([[mine]], THRESHOLD)[0, 0])
        m = mix_counts([r["stability_code"] for r in runs])
        pm = decode_mix(p, pub["stability_std"][i][j])
        e = per_col.setdefault(f"{c:g}", {"ours": [0, 0, 0], "published": [0, 0, 0]})
        e["ours"] = [a + b for a, b in zip(e["ours"], m)]
        e["published"] = [a + b for a, b in zip(e["published"], pm or (0, 0, 0))]
    err_by_v: dict[str, float] = {}
    for v in sorted({r["wind.speed_mps"] for r in rows}):
        x = [
            r["mean_pos_err_m"]
            for r in rows
            if r["wind.speed_mps"] == v and r["stability_code"] < 1 and r["mean_pos_err_m"] is not None
        ]
        if x:
            err_by_v[f"{v:g}"] = float(np.mean(x))
    return {
        "compared": compared,
        "agree": agree,
        "fraction": agree / compared if compared else None,
        "by_column": per_col,
        "pos_err_by_wind_not_lost_m": err_by_v,
    }


# --------------------------------------------------------------------------- running


def _run_reading(
    rd: Reading,
    out: Path,
    seeds: int,
    base: dict[str, Any],
    cells: dict[str, dict[str, list]],
    workers: int | None,
    scheduler: str | None,
    progress: bool,
    published: dict[str, Any],
) -> dict[str, Any]:
    from multilift_mj.sweep import plan_sweep, run_sweep

    t0 = time.perf_counter()
    entry: dict[str, Any] = {
        "name": rd.name,
        "factor": rd.factor,
        "value": rd.value,
        "overrides": rd.overrides,
        "agreement": {},
        "studies": {},
    }
    for exp, grid in cells.items():
        ov = {**base, "control.design": "li2014", **rd.overrides}
        folder = out / rd.name / exp
        res = run_sweep(
            SCENARIOS[exp],
            grid=grid,
            seeds=seeds,
            overrides=ov,
            workers=workers,
            scheduler=scheduler,
            resume=True,
            out_dir=folder,
            progress=progress,
        )
        plan = plan_sweep(SCENARIOS[exp], grid=grid, seeds=seeds, overrides=ov)
        m = study_measures(exp, _runs(plan, folder), published)
        m.update(n_runs=res.n_runs, n_failed=res.n_failed, n_skipped=res.n_skipped)
        entry["studies"][exp] = m
        entry["agreement"][exp] = m["fraction"]
    entry["wall_s"] = time.perf_counter() - t0
    return entry


def _score(r: dict[str, Any]) -> float:
    x = [v for v in r["agreement"].values() if v is not None]
    return float(np.mean(x)) if x else -1.0


def best_pair(readings: list[dict[str, Any]]) -> Reading | None:
    """The best value of each open factor (by `_score`), the two best factors combined."""
    best: dict[str, dict[str, Any]] = {}
    for r in readings:
        if r["factor"] in ("default", "error_budget", "best_pair"):
            continue
        if r["factor"] not in best or _score(r) > _score(best[r["factor"]]):
            best[r["factor"]] = r
    top = sorted(best.values(), key=_score, reverse=True)[:2]
    if len(top) < 2:
        return None
    return Reading(
        "best_pair",
        "best_pair",
        f"{top[0]['name']} + {top[1]['name']}",
        {**top[0]["overrides"], **top[1]["overrides"]},
    )


def error_budget(readings: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Cable-angle cells' mean position error of the runs not lost, per wind: default, noise off,
    turbulence off."""
    out = {}
    for r in readings:
        if r["name"] in ("default", "noise_off", "turbulence_off") and "cable_angle" in r["studies"]:
            out[r["name"]] = r["studies"]["cable_angle"]["pos_err_by_wind_not_lost_m"]
    return out


def run_sensitivity(
    out_dir: str | Path,
    *,
    seeds: int = DEFAULT_SEEDS,
    workers: int | None = None,
    scheduler: str | None = None,
    overrides: dict[str, Any] | None = None,
    cells: dict[str, dict[str, list]] | None = None,
    only: list[str] | None = None,
    pair: bool = True,
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) the sensitivity study into ``<out_dir>/sensitivity/`` (module docstring);
    `cells`, `only` (reading names) and `pair` reduce it (tests). Returns sensitivity.json's content."""
    from multilift_mj.config import ConfigError
    from multilift_mj.studies.li2014 import load_published
    from multilift_mj.sweep import plan_sweep
    from multilift_mj.sweep.records import sweep_lock

    t0 = time.perf_counter()
    out = Path(out_dir) / "sensitivity"
    cells = {k: dict(v) for k, v in (cells or CELLS).items()}
    base = dict(overrides or {})
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ConfigError(f"--seeds = {seeds!r}: must be an integer >= 1")
    if "control.design" in base:
        raise ConfigError("--set control.design: --sensitivity runs the li2014 design")
    readings = single_readings(lambda s: str((out / f"aero_moment_x{s:g}.csv").resolve()))
    if only is not None:
        unknown = [n for n in only if n not in {r.name for r in readings}]
        if unknown:
            raise ConfigError(
                f"sensitivity reading {unknown[0]!r}: unknown (known: {', '.join(r.name for r in readings)})"
            )
        readings = [r for r in readings if r.name in only]
    for exp, grid in cells.items():  # bad --set / --grid: one line before anything is written
        plan_sweep(SCENARIOS[exp], grid=grid, seeds=seeds, overrides={**base, "control.design": "li2014"})
    out.mkdir(parents=True, exist_ok=True)
    for r in readings:
        if r.factor == "aero_moment_scale":
            write_moment_scaled_table(Path(r.overrides["aero.table"]), r.value)
    published = load_published()
    log = (lambda msg: print(msg, flush=True)) if progress else (lambda msg: None)
    done: list[dict[str, Any]] = []
    with sweep_lock(out):
        for rd in readings:
            done.append(_run_reading(rd, out, seeds, base, cells, workers, scheduler, progress, published))
            log(f"sensitivity: {rd.name}: agreement {done[-1]['agreement']} in {done[-1]['wall_s']:.1f} s")
        bp = best_pair(done) if pair else None
        if bp is not None:
            done.append(_run_reading(bp, out, seeds, base, cells, workers, scheduler, progress, published))
        doc = {
            "status": "complete",
            "seeds": seeds,
            "cells": {k: v for k, v in cells.items()},
            "overrides": base,
            "readings": done,
            "error_budget": error_budget(done),
            "wall_time_s": time.perf_counter() - t0,
        }
        storage.write_json(out / "sensitivity.json", doc)
        storage.write_text(out / "sensitivity.md", sensitivity_markdown(doc, published))
    return doc


def run_from_cli(out: str | None, seeds: int | None, workers: int | None, scheduler: str | None,
                 overrides: dict[str, Any], grids: dict[str, dict[str, list]]) -> int:  # fmt: skip
    """`multilift study li2014 --sensitivity`: the exit status (1 when a run failed)."""
    from multilift_mj.config import ConfigError
    from multilift_mj.studies.li2014 import DEFAULT_OUT, STUDY

    folder = Path(out) if out else DEFAULT_OUT
    unknown = [exp for exp in grids if exp not in CELLS]
    if unknown:
        raise ConfigError(f"--grid {unknown[0]}: --sensitivity runs only {', '.join(CELLS)}")
    cells = {exp: {**CELLS[exp], **grids.get(exp, {})} for exp in CELLS}
    doc = run_sensitivity(folder, seeds=seeds or DEFAULT_SEEDS, workers=workers, scheduler=scheduler,
                          overrides=overrides, cells=cells)  # fmt: skip
    n_failed = sum(m["n_failed"] for r in doc["readings"] for m in r["studies"].values())
    md = folder / "sensitivity" / "sensitivity.md"
    print(f"study {STUDY} --sensitivity: {doc['wall_time_s']:.0f} s, {n_failed} failed run(s); wrote {md}")
    return 1 if n_failed else 0


# --------------------------------------------------------------------------- the table


def _mixes(m: dict[str, Any], who: str) -> str:
    return " · ".join(f"{c}: {'/'.join(map(str, e[who]))}" for c, e in m["by_column"].items())


def sensitivity_markdown(doc: dict[str, Any], published: dict[str, Any]) -> str:
    """sensitivity.md: agreement per reading and study, our mixes per column, the time, the error budget."""
    cells = ", ".join(f"{exp}: {grid}" for exp, grid in doc["cells"].items())
    out = [
        "# li2014 sensitivity to the readings the source leaves open",
        "",
        f"Design li2014; {doc['seeds']} seeds per cell; cells {cells}; base overrides "
        f"{doc['overrides'] or 'none'}. "
        "Agreement: the fraction of these cells whose stability pattern (mean code ≥ 0.5: unstable) is the "
        "published one. "
        "Mixes per column: stable/slack/lost runs summed over the winds (published: decoded, 20 runs per "
        "cell).",
        f" Total wall time {doc['wall_time_s']:.0f} s.",
        "",
    ]
    head = (
        ["reading", "setting"]
        + [f"{exp} agreement" for exp in doc["cells"]]
        + [f"{exp} mixes" for exp in doc["cells"]]
        + ["wall time (s)"]
    )
    first = doc["readings"][0]["studies"] if doc["readings"] else {}
    rows = [
        [
            "published",
            "—",
            *("—" for _ in doc["cells"]),
            *(_mixes(first[e], "published") if e in first else "—" for e in doc["cells"]),
            "—",
        ]
    ]
    for r in doc["readings"]:
        st = r["studies"]
        setting = (
            ", ".join(
                f"`{k}={v}`" if k != "aero.table" else f"moments ×{r['value']:g}"
                for k, v in r["overrides"].items()
            )
            or "default"
        )
        rows.append(
            [
                r["name"],
                setting,
                *(f"{st[e]['agree']}/{st[e]['compared']}" for e in doc["cells"]),
                *(_mixes(st[e], "ours") for e in doc["cells"]),
                f"{r['wall_s']:.1f}",
            ]
        )
    out += [
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
        *("| " + " | ".join(x) + " |" for x in rows),
    ]
    budget = doc.get("error_budget") or {}
    if budget:
        winds = sorted({v for b in budget.values() for v in b}, key=float)
        out += [
            "",
            "## Error budget (cable-angle cells, mean position error of the runs not lost, m)",
            "",
            "| reading | " + " | ".join(f"V = {v} m/s" for v in winds) + " |",
            "|---|" + "---|" * len(winds),
        ]
        out += [
            f"| {name} | " + " | ".join(f"{b[v]:.3f}" if v in b else "—" for v in winds) + " |"
            for name, b in budget.items()
        ]
    return "\n".join(out) + "\n"
