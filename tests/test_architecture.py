"""The package's layering, read from its source: no import circle, no import from a
lower layer to a higher one (function-local imports count; imports needed only by
type checkers, under ``if TYPE_CHECKING:``, do not), and no module above ~600 lines."""

from __future__ import annotations

import ast
import collections
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "multilift_mj"

#: Layers, lowest first: a module may import its own layer and those below.
LAYERS = (
    ("multilift_mj", "multilift_mj.lazy", "multilift_mj.constants", "multilift_mj.jit", "multilift_mj.names", "multilift_mj.frames", "multilift_mj.geometry", "multilift_mj.layout", "multilift_mj.storage", "multilift_mj.outdirs",
     "multilift_mj.data", "multilift_mj.toml_text", "multilift_mj.run_folder", "multilift_mj.seeds", "multilift_mj.qp_build"),
    # the scenario, and the allocator's settings it takes its defaults and checks from
    ("multilift_mj.config", "multilift_mj.ground", "multilift_mj.config_coerce", "multilift_mj.config_bounds", "multilift_mj.outputs", "multilift_mj.faults", "multilift_mj.catalog", "multilift_mj.control.allocation.settings", "multilift_mj.control.allocation.constraints",
     "multilift_mj.estimation.settings"),
    ("multilift_mj.physics", "multilift_mj.control", "multilift_mj.model", "multilift_mj.scene", "multilift_mj.validation.reference",
     "multilift_mj.estimation"),
    ("multilift_mj.run",),
    ("multilift_mj.env", "multilift_mj.gym", "multilift_mj.marl", "multilift_mj.sweep", "multilift_mj.validation", "multilift_mj.studies", "multilift_mj.plots",
     "multilift_mj.render", "multilift_mj.render_cues", "multilift_mj.bench", "multilift_mj.results", "multilift_mj.viewer"),
    ("multilift_mj.cli", "multilift_mj.cli_results", "multilift_mj.cli_support", "multilift_mj.__main__"),
)
MAX_LINES = 620


def _modules() -> dict[str, Path]:
    out = {}
    for p in ROOT.rglob("*.py"):
        parts = p.with_suffix("").relative_to(ROOT.parent).parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = p
    return out


def _type_checking_only(tree: ast.AST) -> set[int]:
    """ids of import nodes under `if TYPE_CHECKING:`."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                for n in ast.walk(sub):
                    skip.add(id(n))
    return skip


def import_graph(annotations: bool = False) -> dict[str, set[str]]:
    """Module → modules it imports (`annotations`: those under ``if TYPE_CHECKING:`` too)."""
    mods = _modules()
    edges: dict[str, set[str]] = collections.defaultdict(set)
    for name, path in mods.items():
        tree = ast.parse(path.read_text())
        skip = set() if annotations else _type_checking_only(tree)
        pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    # `from pkg import module` depends on the module, not on pkg/__init__
                    targets.append(sub if sub in mods else base)
            for t in targets:
                if t in mods and t != name:
                    edges[name].add(t)
    return edges


def _layer(name: str) -> int:
    best, rank = -1, None
    for r, prefixes in enumerate(LAYERS):
        for p in prefixes:
            # the package root (its __init__: the version) matches itself only
            if (name == p or (p != "multilift_mj" and name.startswith(p + "."))) and len(p) > best:
                best, rank = len(p), r
    assert rank is not None, f"{name}: add it to a layer in tests/test_architecture.py"
    return rank


def import_circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The import graph's circles (strongly connected components of more than one module)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in list(edges):
        if v not in index:
            visit(v)
    return cycles


def test_no_import_circle():
    cycles = import_circles(import_graph())
    assert not cycles, f"import circles: {cycles}"


#: The one circle left when annotation-only imports count (issue 28, item 5: `run/`'s
#: modules annotate with `Simulation`, which imports them). It may shrink, not grow.
KNOWN_ANNOTATION_CIRCLE = {"multilift_mj.run.compiled", "multilift_mj.run.faults", "multilift_mj.run.ground",
                           "multilift_mj.run.ground_faults", "multilift_mj.run.ground_summary", "multilift_mj.run.recorder",
                           "multilift_mj.run.recovery", "multilift_mj.run.simulation", "multilift_mj.run.step_parts"}  # fmt: skip


def test_import_circles_counting_annotation_imports():
    """With ``if TYPE_CHECKING:`` imports counted: no circle but (a part of) the known one
    (`config` ⇄ the allocator's settings ⇄ constraints is gone: a Protocol and `Any`)."""
    cycles = import_circles(import_graph(annotations=True))
    assert len(cycles) <= 1 and all(set(c) <= KNOWN_ANNOTATION_CIRCLE for c in cycles), cycles


def test_no_import_runs_up_the_layers():
    up = [(a, b) for a, targets in import_graph().items() for b in targets if _layer(b) > _layer(a)]
    assert not up, "imports from a lower layer to a higher one: " + ", ".join(f"{a} -> {b}" for a, b in sorted(up))


@pytest.mark.parametrize("path", sorted(ROOT.rglob("*.py")), ids=lambda p: str(p.relative_to(ROOT)))
def test_module_size(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(ROOT)}: {n} lines (split it by concern)"


def test_the_graph_sees_function_local_imports():
    """The check above would miss what it cannot see: a function-local import is an edge."""
    edges = import_graph()
    assert "multilift_mj.plots" in edges["multilift_mj.cli"]  # imported inside cmd_run only
