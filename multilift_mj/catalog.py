"""The scenarios a user can name: one line each, and a scenario's resolved TOML.

`multilift scenarios` prints `table()`; `multilift scenarios show NAME` prints
`resolved_toml(load_scenario(NAME))`, every key with its value (defaults included),
which loads back to the same scenario, so it can be copied and edited.
"""

from __future__ import annotations

from typing import Any

from multilift_mj import data, toml_text
from multilift_mj.config import ConfigError, Scenario, load_scenario, sc_to_raw


def rows() -> list[dict[str, Any]]:
    """name, n (helicopters), payload_kg, what (description), path, folder for every
    known scenario (`data.known_scenarios`); a file that does not load gets its error
    as `what` and None for the numbers."""
    out = []
    for name, path in data.known_scenarios().items():
        row: dict[str, Any] = {"name": name, "path": path, "folder": path.parent}
        try:
            sc = load_scenario(path)
        except ConfigError as e:
            row.update(n=None, payload_kg=None, what=f"(does not load: {e})")
        else:
            row.update(n=sc.helicopters.count, payload_kg=sc.payload.mass_kg, what=sc.scenario.description)
        out.append(row)
    return out


def table() -> str:
    """One line per scenario (name, N, payload, what), then the folders searched."""
    rs = rows()
    width = max([len("NAME"), *(len(r["name"]) for r in rs)])
    lines = [f"{'NAME':<{width}}   N  PAYLOAD  WHAT"]
    for r in rs:
        n = "?" if r["n"] is None else str(r["n"])
        kg = "?" if r["payload_kg"] is None else f"{r['payload_kg']:.0f} kg"
        lines.append(f"{r['name']:<{width}}  {n:>2}  {kg:>7}  {r['what']}")
    user = data.user_scenario_dirs()
    lines.append("")
    lines.append("folders searched: " + "; ".join([*(f"{d} (${data.SCENARIO_PATH_ENV})" for d in user), f"{data.SCENARIO_DIR} (shipped)"]))
    lines.append("a scenario is also named by its path; `multilift scenarios show NAME` prints one in full")
    return "\n".join(lines) + "\n"


def resolved_toml(sc: Scenario, overrides: dict[str, Any] | None = None) -> str:
    """The scenario as TOML, every section and key (defaults included); `overrides`
    (already applied) are named in the header."""
    changed = f" with {', '.join(f'{k}={v}' for k, v in overrides.items())}" if overrides else ""
    header = (
        f"{sc.scenario.name}: the resolved scenario{changed}, every key (defaults included).\n"
        "Copy, edit, and run it by path, or put it in a folder named by --scenario-dir / "
        f"${data.SCENARIO_PATH_ENV}.\n"
        "cable.damping_ns_per_m = nan: c = 2·1.2·sqrt(k·m/4); payload.inertia_kgm2 = []: uniform box;\n"
        'aero.table = "": the shipped table.'
    )
    return toml_text.dumps(sc_to_raw(sc), header=header)
