"""No import circle inside kac_gym: imports run one way (docs/ARCHITECTURE.md, "Import rules").

The graph is read from the source with ``ast``: an edge for every
``import`` / ``from ... import`` of a kac_gym module, at module level or
inside a function (a lazy import still closes a circle: it only moves the
failure to the call), except those under ``if TYPE_CHECKING:`` (annotations
only, never run). ``from a.b import c`` is an edge to ``a.b.c`` when that is
a module, else to ``a.b``. Importing ``a.b.c`` also runs ``a/b/__init__.py``,
but that is not counted as an edge: a package that re-exports its submodules
is not a circle. Names given to ``importlib.import_module`` at run time (the
registries of ``agents/__init__.py``, ``benchmarks/protocols`` and
``benchmarks/cli``, which import their own members by name) are not edges.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: circles that exist and are accepted, as sorted tuples of their modules (none: keep it so)
KNOWN_CYCLES: set[tuple[str, ...]] = set()


def package_modules(root: Path, package: str = "kac_gym") -> dict[str, Path]:
    """Every module of ``package`` under ``root`` (dotted name) -> its file."""
    found = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """The ids of the nodes inside ``if TYPE_CHECKING:`` blocks (not their ``else``)."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                skip |= {id(n) for n in ast.walk(child)}
    return skip


def module_imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The modules of ``modules`` that module ``name`` (file ``path``) imports, at any depth (module docstring)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_nodes(tree)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package
                for _ in range(node.level - 1):
                    anchor = anchor.rpartition(".")[0]
                base = f"{anchor}.{base}" if base else anchor
            for alias in node.names:
                target = f"{base}.{alias.name}"
                found.add(target if target in modules else base)
        elif isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
    return (found & set(modules)) - {name}


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """``{module: the modules it imports}`` over every kac_gym module under ``root``."""
    modules = package_modules(root)
    return {name: module_imports(name, path, modules) for name, path in modules.items()}


def strongly_connected(graph: dict[str, set[str]]) -> list[set[str]]:
    """The components of ``graph`` of more than one module in which each module imports every other, at some depth."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components = []

    def connect(v: str) -> None:  # Tarjan's algorithm; kac_gym's depth is far below the recursion limit
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(component)

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return components


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle per strongly connected component of ``graph`` (a path ``a -> b -> ... -> a``), sorted."""
    return sorted(_a_circle(graph, component) for component in strongly_connected(graph))


def _a_circle(graph: dict[str, set[str]], component: set[str]) -> list[str]:
    """A shortest circle through the first module of ``component``, as ``[a, b, ..., a]``."""
    start = min(component)
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & component):
                if w == start:
                    return [*paths[v], start]
                if w not in paths:
                    paths[w] = [*paths[v], w]
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"no circle through {start}")  # a strongly connected component always has one


def test_kac_gym_has_no_import_cycle():
    graph = import_graph()
    assert len(graph) > 100 and "kac_gym.agents.api.base_agent" in graph
    components = [c for c in strongly_connected(graph) if tuple(sorted(c)) not in KNOWN_CYCLES]
    report = [f"{' -> '.join(_a_circle(graph, c))} (its component: {', '.join(sorted(c))})" for c in components]
    assert report == [], "import circle(s): " + "; ".join(report)


def test_the_check_sees_lazy_and_relative_imports_and_skips_type_checking(tmp_path):
    """On a toy package: a function-level import and a relative one close circles; TYPE_CHECKING does not."""
    pkg = tmp_path / "kac_gym"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from .a import f\n")
    (pkg / "sub" / "a.py").write_text("def f():\n    from kac_gym.sub.b import g\n")
    (pkg / "sub" / "b.py").write_text("from . import a\ng = 1\n")
    (pkg / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from kac_gym import d\n")
    (pkg / "d.py").write_text("import kac_gym.c\n")
    graph = import_graph(tmp_path)
    assert graph["kac_gym.sub"] == {"kac_gym.sub.a"}
    assert graph["kac_gym.c"] == set() and graph["kac_gym.d"] == {"kac_gym.c"}
    assert find_cycles(graph) == [["kac_gym.sub.a", "kac_gym.sub.b", "kac_gym.sub.a"]]
