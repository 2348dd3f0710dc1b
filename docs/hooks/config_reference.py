"""MkDocs hook: the configuration reference, generated from the scenario dataclasses.

`multilift_mj.config.Scenario` is the one definition of every scenario key: its sections
are dataclasses whose fields carry the defaults, and the comment lines above a field say
what it means. This hook turns them into ``configuration.md`` at build time, so the page
cannot drift from the code (tests/test_docs.py checks that every key is on it).

It also stands in for the pages other work adds (``PENDING``) until their files exist,
so the navigation can name them now and `mkdocs build --strict` still passes.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
import typing

PAGE = "configuration.md"
#: Pages named in mkdocs.yml's nav that other issues write (li2014 study: issue 33;
#: reliability: issue 32). Until a file exists, a one-line stand-in is generated.
#: A stand-in says where the subject is covered meanwhile (a published page never says
#: "being written").
PENDING = {
    "li2014-study.md": (
        "Reproducing the source study",
        "`multilift study li2014` re-runs the source study's experiments per controller design and "
        "writes report.md beside the published values: what it runs and writes is in "
        "[The two designs](designs.md#reproducing-the-source-study-multilift-study-li2014) and "
        "[Sweeps](sweeps.md#the-source-study-multilift-study-li2014).",
    ),
    "reliability.md": (
        "Reliability and bad input",
        "How bad input is refused (one line, exit 2, nothing written) is in "
        "[Running](running.md#every-command) and the [Specification](SPEC.md#11-reliability-and-bad-input), "
        "§ 11; an earlier run is never replaced silently ([Running](running.md#runs)).",
    ),
}
_FIELD = re.compile(r"^\s+(\w+)\s*:\s*[^=]+(=.*)?$")


def field_comments(cls: type) -> dict[str, str]:
    """The comment block right above each field of dataclass `cls` (``#:`` or ``#``)."""
    out: dict[str, str] = {}
    block: list[str] = []
    for line in inspect.getsource(cls).splitlines()[1:]:
        stripped = line.strip()
        if stripped.startswith("#"):
            block.append(stripped.lstrip("#:").strip())
            continue
        m = _FIELD.match(line)
        if m and not stripped.startswith(("def ", "@", "return")):
            if block:
                out[m.group(1)] = " ".join(block)
            block = []
        elif not stripped:
            continue
        else:
            block = []
    return out


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        v = f.default
    elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        v = f.default_factory()  # type: ignore[misc]
    else:
        return "(required)"
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(map(str, v)) + "]"
    if isinstance(v, dict):
        return "{}" if not v else str(v)
    return f"{v:g}" if isinstance(v, float) else str(v)


def _type_name(t: typing.Any) -> str:
    return getattr(t, "__name__", None) or str(t).replace("typing.", "")


#: Unit by the key's suffix (the project's naming rule: a key ends in its unit).
UNITS = (
    ("_ns_per_m", "N·s/m"),
    ("_kgm2", "kg·m²"),
    ("_mps2", "m/s²"),
    ("_mps", "m/s"),
    ("_mpa", "MPa"),
    ("_mm", "mm"),
    ("_kg", "kg"),
    ("_deg", "deg"),
    ("_rad_s", "rad/s"),
    ("_s", "s"),
    ("_m", "m"),
    ("_N", "N"),
    ("_hz", "Hz"),
)


def unit(key: str) -> str:
    return next((u for suffix, u in UNITS if key.endswith(suffix)), "")


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def config_reference() -> str:
    """The page: one table per section (key, type, default, what), in Scenario's order."""
    from multilift_mj.config import Scenario

    hints = typing.get_type_hints(Scenario)
    lines = [
        "# Configuration reference",
        "",
        "Every key of a scenario file, with its default and what it means, generated from the",
        "scenario dataclasses (`multilift_mj/config.py`) when the site is built. A file states only",
        "what differs from these defaults; `multilift scenarios show NAME` prints a scenario with",
        "every key resolved, and `--set section.key=value` overrides one on any command.",
        "Fault events are `[[faults]]` tables ([Faults](faults.md)).",
        "",
    ]
    for sec in dataclasses.fields(Scenario):
        if sec.name in ("source", "faults"):
            continue
        cls = hints[sec.name]
        comments = field_comments(cls)
        sub = typing.get_type_hints(cls)
        lines += [f"## `[{sec.name}]`", ""]
        doc = inspect.getdoc(cls)
        if doc and not doc.startswith(cls.__name__ + "("):
            lines += [doc.split("\n\n")[0].replace("\n", " "), ""]
        lines += ["| key | type | default | unit | what |", "|---|---|---|---|---|"]
        for f in dataclasses.fields(cls):
            what = comments.get(f.name, "")
            cells = [
                f"`{sec.name}.{f.name}`",
                _type_name(sub[f.name]),
                f"`{_cell(_default(f))}`",
                unit(f.name),
            ]
            lines.append("| " + " | ".join([*cells, _cell(what)]) + " |")
        lines.append("")
    return "\n".join(lines) + "\n"


def on_files(files, config):  # noqa: ANN001 - MkDocs' hook signature
    from mkdocs.structure.files import File

    files.append(File.generated(config, PAGE, content=config_reference()))
    for name, (title, where) in PENDING.items():
        if files.get_file_from_path(name) is None:
            text = f"# {title}\n\n{where}\n"
            files.append(File.generated(config, name, content=text))
    return files
