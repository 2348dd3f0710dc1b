"""The one rule for seeds (issue 32), at every entry point: ``multilift run --seed`` /
``view --seed`` / ``wind --seed``, ``sim.seed``, `env.load(seed=)`, the Gymnasium and
PettingZoo ``reset(seed=)``: an integer of any integer type (Python, NumPy), not a bool,
in [0, 2**63) — the range NumPy's generators and the int64 of summary.json and the
netCDF attrs hold, so that ``reset(seed=s)`` equals ``multilift run --seed s`` for every
s either accepts.
"""

from __future__ import annotations

import numbers
from typing import Any

#: Seeds lie in [0, SEED_END): int64 (summary.json, netCDF attrs), numpy's SeedSequence.
SEED_END = 2**63
#: The rule, as every refusal states it.
SEED_RULE = "must be an integer in [0, 2**63)"


class SeedError(ValueError):
    """A seed outside the rule; str(err) is the one line shown to the user (exit 2)."""


def seed_problem(seed: Any) -> str | None:
    """Why `seed` breaks the rule (`SEED_RULE`), or None."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        return SEED_RULE
    return None if 0 <= int(seed) < SEED_END else SEED_RULE


def check_seed(seed: Any, name: str = "seed") -> int:
    """`seed` as a Python int; SeedError "NAME = VALUE: must be …" otherwise."""
    problem = seed_problem(seed)
    if problem is not None:
        raise SeedError(f"{name} = {seed!r}: {problem}")
    return int(seed)


def check_optional_seed(seed: Any, name: str = "seed") -> int | None:
    """None, or `check_seed(seed)`."""
    return None if seed is None else check_seed(seed, name)
