"""The package's layering (DESIGN.md, "A layering that keeps every arrow pointing down"): every
import inside mogan_sym points to a lower layer or stays inside its own package, and no modules
import each other in a circle. Imports inside functions and under ``TYPE_CHECKING`` count too: a
lazy import is still an arrow a reader has to follow."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

PACKAGE = Path(__file__).resolve().parents[1] / "mogan_sym"

# Top to bottom; the parts of one layer never import each other.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("learning",),                    # making learned/: fit, then score on the fixed test sets
    ("evaluation", "arm_bench"),      # the protocols and benchmarks behind scripts/evaluate.py, bench_arm.py
    ("solve",),                       # spec -> plan -> verdict, behind scripts/solve.py
    ("closed_loop", "collection", "planners"),  # a planner or a model in the loop; the planners by name
    ("oracles", "verify", "up", "symbols"),  # the joints
    ("executor",),                    # a plan's step carried out: dropped, or picked and placed by the arm
    ("reporting",),                   # pictures and pages of a scene and a plan
    ("planning", "models", "world"),  # the three bodies
    ("data",),                        # the dataset format
    ("inventory", "perception"),      # the ground
    ("cli",),                         # the scripts' plumbing (exit codes, a backend by name)
    ("yaml_io", "backends", "outputs"),
    ("errors", "actions", "settings"),
)
RANK = {part: len(LAYERS) - i for i, layer in enumerate(LAYERS) for part in layer}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def import_graph() -> nx.DiGraph:
    """Module -> imported module (inside mogan_sym), each edge with the line of its import."""
    modules = _modules()
    g = nx.DiGraph()
    g.add_nodes_from(modules)
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            for t in targets:
                while t and t not in modules:  # `import mogan_sym.a.b` names module a.b
                    t = t.rpartition(".")[0]
                if t.startswith("mogan_sym") and t != name:
                    g.add_edge(name, t, line=node.lineno)
    return g


def _part(module: str) -> str:
    return module.split(".")[1] if "." in module else ""


def upward_imports(g: nx.DiGraph) -> list[str]:
    """Each import that does not point to a lower layer (nor stay in its own package)."""
    bad = []
    for a, b, line in g.edges(data="line"):
        pa, pb = _part(a), _part(b)
        if pa != pb and pb and RANK[pa] <= RANK[pb]:
            bad.append(f"{a}:{line} imports {b} ({pa} is not above {pb})")
    return sorted(bad)


def circles(g: nx.DiGraph) -> list[list[str]]:
    return [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]


def test_every_part_has_a_layer():
    parts = {_part(m) for m in _modules()} - {""}
    assert parts - RANK.keys() == set(), "place the new part in LAYERS"


def test_no_import_runs_back_up():
    assert upward_imports(import_graph()) == []


def test_no_import_circles():
    assert circles(import_graph()) == []


def test_the_checker_sees_an_upward_import_and_a_circle():
    g = nx.DiGraph()
    g.add_edge("mogan_sym.planning.search", "mogan_sym.oracles.sim", line=3)
    g.add_edge("mogan_sym.oracles.sim", "mogan_sym.planning.search", line=5)
    g.add_edge("mogan_sym.planning.state", "mogan_sym.models.base", line=7)
    assert upward_imports(g) == ["mogan_sym.planning.search:3 imports mogan_sym.oracles.sim "
                                 "(planning is not above oracles)",
                                 "mogan_sym.planning.state:7 imports mogan_sym.models.base "
                                 "(planning is not above models)"]
    assert circles(g) == [["mogan_sym.oracles.sim", "mogan_sym.planning.search"]]
