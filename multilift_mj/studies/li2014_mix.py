"""A Monte Carlo cell's mix of stable / slack / lost runs, decoded from its published
mean and standard deviation (`multilift_mj.studies.li2014_compare` tabulates it).

The source's stability codes are 0 (stable), 0.5 (a cable lost tension, the payload
stayed stable) and 1 (unstable) (Li 2014, Sec. 5.2.1, text under Fig. 5.4), and each
published cell is the mean and standard deviation of the codes of 20 runs (Figs. 5.4,
5.8). With ``a`` slack and ``b`` lost runs out of n:

    n·mean = a/2 + b,    Σ code² = a/4 + b,
    std² = (Σ code² − n·mean²)/(n − 1)   (sample form)   or   /n   (population form),

two equations in two integers, so mean and std determine the mix. The published values
carry 4 decimals (means like 0.775 are exact): a mix *fits* a cell when its mean and its
std, both computed exactly, round to within `TOLERANCE` of the printed ones. Every cell
of both published studies fits the sample form (ddof = 1, as numpy's ``std(ddof=1)``
and MATLAB's ``std``) with exactly one mix; `std_form` checks that on the tables. The
decoding is exhaustive over the (n+1)(n+2)/2 mixes, so "exactly one" is a check, not an
assumption.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

#: Runs per published cell (Sec. 5.2.1: "Samples are taken from 20 runs each").
PUBLISHED_RUNS = 20
#: Half a unit of the published tables' last (4th) decimal, plus round-off.
TOLERANCE = 0.5e-4 + 1e-9
#: The std forms: "sample" divides by n − 1, "population" by n.
FORMS = ("sample", "population")


class Mix(NamedTuple):
    stable: int
    slack: int
    lost: int

    @property
    def n(self) -> int:
        return self.stable + self.slack + self.lost

    def text(self) -> str:
        """stable/slack/lost, e.g. "16/3/1"."""
        return f"{self.stable}/{self.slack}/{self.lost}"


def mix_moments(mix: Mix, form: str = "sample") -> tuple[float, float]:
    """Mean and std (`form`) of the codes of `mix` (0 stable, 0.5 slack, 1 lost)."""
    n = mix.n
    mean = (0.5 * mix.slack + mix.lost) / n
    ss = 0.25 * mix.slack + mix.lost - n * mean * mean  # Σ (code − mean)²
    dof = n - 1 if form == "sample" else n
    return mean, (math.sqrt(max(ss, 0.0) / dof) if dof > 0 else 0.0)


def fitting_mixes(
    mean: float, std: float, n: int = PUBLISHED_RUNS, form: str = "sample", tol: float = TOLERANCE
) -> list[Mix]:
    """Every mix of n runs whose mean and std (`form`) are within `tol` of the given ones."""
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    out = []
    for lost in range(n + 1):
        for slack in range(n + 1 - lost):
            mix = Mix(n - slack - lost, slack, lost)
            m, s = mix_moments(mix, form)
            if abs(m - mean) <= tol and abs(s - std) <= tol:
                out.append(mix)
    return out


def decode_mix(mean: float, std: float, n: int = PUBLISHED_RUNS, form: str = "sample") -> Mix | None:
    """The one mix of n runs with this mean and std, or None when none or several fit."""
    if not (math.isfinite(mean) and math.isfinite(std)):
        return None
    fits = fitting_mixes(mean, std, n, form)
    return fits[0] if len(fits) == 1 else None


def decode_table(
    mean: Any, std: Any, n: int = PUBLISHED_RUNS, form: str = "sample"
) -> list[list[Mix | None]]:
    """`decode_mix` cell by cell of two equally shaped tables."""
    m, s = np.asarray(mean, dtype=float), np.asarray(std, dtype=float)
    return [
        [decode_mix(float(m[i, j]), float(s[i, j]), n, form) for j in range(m.shape[1])]
        for i in range(m.shape[0])
    ]


def std_form(tables: list[tuple[Any, Any]], n: int = PUBLISHED_RUNS) -> dict[str, Any]:
    """For each std form, how many cells of the (mean, std) tables decode to exactly one mix,
    and the form that decodes them all ("sample", "population", "both" or None)."""
    cells = sum(int(np.asarray(m).size) for m, _ in tables)
    fits = {
        f: sum(x is not None for m, s in tables for row in decode_table(m, s, n, f) for x in row)
        for f in FORMS
    }
    full = [f for f in FORMS if fits[f] == cells]
    return {
        "cells": cells,
        "decoded": fits,
        "form": "both" if len(full) == 2 else (full[0] if full else None),
    }


def mix_counts(codes: Any) -> Mix:
    """The mix of a list of run codes (0, 0.5, 1; anything else is an error)."""
    c = [float(x) for x in codes]
    bad = [x for x in c if x not in (0.0, 0.5, 1.0)]
    if bad:
        raise ValueError(f"stability code {bad[0]!r}: expected 0, 0.5 or 1")
    return Mix(c.count(0.0), c.count(0.5), c.count(1.0))


def mix_totals(mixes: list[list[Mix | None]]) -> dict[str, int]:
    """Runs stable / slack / lost summed over the decoded cells, and the cells not decoded."""
    flat = [x for row in mixes for x in row]
    got = [x for x in flat if x is not None]
    return {
        "stable": sum(x.stable for x in got),
        "slack": sum(x.slack for x in got),
        "lost": sum(x.lost for x in got),
        "cells": len(got),
        "undecoded_cells": len(flat) - len(got),
    }
