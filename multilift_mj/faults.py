"""Fault events of a scenario: the `[[faults]]` array of tables (issue 18).

One fault is a table with a time, a kind and its target, cables and helicopters
numbered from 1 as in the plots and the video::

    [[faults]]
    t_s = 30.0
    kind = "cable_break"          # the cable stops transmitting force at once
    cable = 1
    detection_delay_s = 0.5       # the controller learns of it 0.5 s later (default 0)

    [[faults]]
    t_s = 200.0
    kind = "helicopter_loss"      # the helicopter releases its cable and leaves
    helicopter = 3

    [[faults]]
    t_s = 100.0
    kind = "thrust_degradation"   # its maximum thrust drops to factor × nominal
    helicopter = 1
    factor = 0.8

Cable i hangs from helicopter i, so "cable" and "helicopter" name the same index; a
fault states the one its kind speaks of. On the command line one fault field at a time:
``--set faults.1.t_s=30 --set faults.1.kind=cable_break --set faults.1.cable=1`` (fault 1
is the first table; the next free number appends one), which also makes
``--grid faults.1.t_s=20,40,60`` sweep it.

This module is the scenario's side (parsing, checks); `run.faults` applies the events.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from multilift_mj.constants import CABLE_TENSION_MAX_N, GRAVITY, HELI_MASS_KG

#: Fault kinds and the target key each one takes.
KINDS = {"cable_break": "cable", "helicopter_loss": "helicopter", "thrust_degradation": "helicopter"}

#: Maximum thrust of a helicopter, N — *estimate*: hover at the K-MAX's maximum mass with
#: an external load, its mass (SPEC §2.3) plus the 2722 kg hook capacity, times g. A
#: degraded helicopter keeps `factor` of it.
HELI_MAX_THRUST_N = (HELI_MASS_KG + CABLE_TENSION_MAX_N / GRAVITY) * GRAVITY


@dataclass(frozen=True)
class Fault:
    """One fault event. `cable` and `helicopter` are 1-based (0 = not given)."""

    t_s: float = math.nan
    kind: str = ""
    cable: int = 0
    helicopter: int = 0
    factor: float = math.nan
    #: Time from the fault until the controller knows of it, s (0 = ideal detection).
    #: Until then it flies as if nothing happened.
    detection_delay_s: float = 0.0

    @property
    def index(self) -> int:
        """The 0-based cable / helicopter the fault acts on."""
        return (self.cable if KINDS.get(self.kind) == "cable" else self.helicopter) - 1

    @property
    def removes_cable(self) -> bool:
        return self.kind in ("cable_break", "helicopter_loss")

    def label(self) -> str:
        """Short text for plots and logs, e.g. 'cable 1 breaks'."""
        i = self.index + 1
        if self.kind == "cable_break":
            return f"cable {i} breaks"
        if self.kind == "helicopter_loss":
            return f"helicopter {i} lost"
        return f"helicopter {i} thrust × {self.factor:g}"


def usable_tension_N(factor: float, tension_max_N: float) -> float:
    """The cable-tension bound of a helicopter with `factor` of its maximum thrust:
    what is left after holding its own weight, at most the hook capacity `tension_max_N`."""
    return min(tension_max_N, factor * HELI_MAX_THRUST_N - HELI_MASS_KG * GRAVITY)


_FIELDS = {f.name: f.type for f in dataclasses.fields(Fault)}


def parse_faults(raw: Any, where: str, error: type[Exception]) -> tuple[Fault, ...]:
    """The `[[faults]]` list (list of tables) → Faults, types checked (`error(msg)` on a bad one)."""
    if not isinstance(raw, (list, tuple)):
        raise error(f"{where}: faults = {raw!r}: expected an array of tables ([[faults]])")
    out = []
    for k, body in enumerate(raw, start=1):
        if not isinstance(body, dict):
            raise error(f"{where}: faults.{k} = {body!r}: expected a table")
        kwargs: dict[str, Any] = {}
        for key, value in body.items():
            if key not in _FIELDS:
                raise error(f"{where}: faults.{k}.{key}: unknown key (known: {', '.join(_FIELDS)})")
            typ = _FIELDS[key]
            bad = error(f"{where}: faults.{k}.{key} = {value!r}: expected {typ}")
            if isinstance(value, bool):
                raise bad
            if typ == "float":
                if not isinstance(value, (int, float)):
                    raise bad
                value = float(value)
            elif typ == "int":
                if not isinstance(value, int):
                    raise bad
            elif not isinstance(value, str):
                raise bad
            kwargs[key] = value
        out.append(Fault(**kwargs))
    return tuple(out)


def fault_problem(faults: tuple[Fault, ...], n: int, duration_s: float, control_dt_s: float) -> tuple[str, Any, str] | None:
    """The first invalid fault value as (key, value, reason), or None. A fault must lie
    inside the run, name an existing target that is still there at its time (faults are
    taken in time order, whatever order the file lists them in), not repeat another
    (same time, kind and target), and leave at least three cables."""
    removed: set[int] = set()
    seen: dict[tuple[float, str, int], int] = {}
    order = sorted(range(len(faults)), key=lambda j: (faults[j].t_s if math.isfinite(faults[j].t_s) else -math.inf, j))
    for k, f in ((j + 1, faults[j]) for j in order):
        key = f"faults.{k}"
        if f.kind not in KINDS:
            return f"{key}.kind", f.kind, f"must be one of {', '.join(KINDS)}"
        if not (math.isfinite(f.t_s) and 0.0 <= f.t_s < duration_s):
            return f"{key}.t_s", f.t_s, f"must be in [0, sim.duration_s = {duration_s:g}) s"
        target = KINDS[f.kind]
        other = "helicopter" if target == "cable" else "cable"
        if getattr(f, other):
            return f"{key}.{other}", getattr(f, other), f"a {f.kind} names its {target}, not a {other}"
        i = getattr(f, target)
        if not 1 <= i <= n:
            return f"{key}.{target}", i, f"must be in 1..{n} (helicopters.count)"
        if f.kind == "thrust_degradation":
            if not (math.isfinite(f.factor) and 0.0 < f.factor < 1.0):
                return f"{key}.factor", f.factor, "must be in (0, 1): the fraction of maximum thrust left"
            if usable_tension_N(f.factor, CABLE_TENSION_MAX_N) <= 0.0:
                return f"{key}.factor", f.factor, f"leaves no thrust beyond the helicopter's own weight (needs > {HELI_MASS_KG * GRAVITY / HELI_MAX_THRUST_N:.3f})"
        elif not math.isnan(f.factor):
            return f"{key}.factor", f.factor, "only a thrust_degradation takes a factor"
        same = seen.setdefault((f.t_s, f.kind, i), k)
        if same != k:
            return key, fault_to_raw(f), f"repeats faults.{same} (the same kind, target and time)"
        if i - 1 in removed:
            lost = "helicopter" if target == "helicopter" else "cable"
            return f"{key}.{target}", i, f"that {lost} is already lost at t_s = {f.t_s:g} s by an earlier fault"
        if not (math.isfinite(f.detection_delay_s) and 0.0 <= f.detection_delay_s <= duration_s):
            return f"{key}.detection_delay_s", f.detection_delay_s, f"must be in [0, sim.duration_s = {duration_s:g}] s"
        if f.removes_cable:
            removed.add(i - 1)
            if n - len(removed) < 3:
                return f"{key}.{target}", i, "would leave fewer than three cables (the 6-D wrench needs three)"
    del control_dt_s  # events fall on the first control step at or after their time
    return None


def fault_to_raw(f: Fault) -> dict[str, Any]:
    """A fault as its TOML table: the keys it was given (absent ones left out)."""
    out: dict[str, Any] = {"t_s": f.t_s, "kind": f.kind}
    target = KINDS.get(f.kind)
    for name in ("cable", "helicopter"):
        if getattr(f, name) or name == target:
            out[name] = getattr(f, name)
    if not math.isnan(f.factor):
        out["factor"] = f.factor
    if f.detection_delay_s:
        out["detection_delay_s"] = f.detection_delay_s
    return out


def set_fault_field(raw_faults: list[dict[str, Any]], key: str, value: Any, where: str, error: type[Exception]) -> None:
    """Apply one `--set faults.K.field=value` to the raw list (K from 1; K = len + 1 appends)."""
    parts = key.split(".")
    if len(parts) != 3 or not parts[1].isdigit():
        raise error(f"{where}: {key} = {value!r}: expected faults.K.field, K from 1 (e.g. faults.1.t_s)")
    k = int(parts[1])
    if not 1 <= k <= len(raw_faults) + 1:
        raise error(f"{where}: {key} = {value!r}: fault {k} does not exist (there are {len(raw_faults)}; the next is {len(raw_faults) + 1})")
    if k == len(raw_faults) + 1:
        raw_faults.append({})
    raw_faults[k - 1][parts[2]] = value


def get_fault_field(faults: tuple[Fault, ...], key: str) -> Any:
    """The value of 'faults.K.field' in a built scenario (sweeps read swept values back)."""
    _, k, name = key.split(".")
    return getattr(faults[int(k) - 1], name)
