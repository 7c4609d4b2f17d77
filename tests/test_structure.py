"""The package's structure: no import cycle among hmdyn modules, rooms of a bounded size.

The import graph is read from the source (``ast``), counting imports inside functions too: a
deferred import hides a cycle from Python's import machinery but not from the reader.
"""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "hmdyn"

#: cycles that exist on main today, in modules being restructured under issue 11 item 1 (the
#: orchestrator, the run's preflight and the typed scenario). A cycle not listed here fails the
#: test; delete an entry (and this comment once empty) when its cycle is gone.
KNOWN_CYCLES = {
    ("dynamics", "orchestrator"),
    ("dynamics", "orchestrator", "preflight"),
    ("dynamics", "orchestrator", "stability"),
    ("dynamics", "preflight"),
    ("keypath", "scenario"),
    ("outputs", "scenario"),
}

#: the statics and the numerical core it rests on: held to the size rules of issue 11
#: (modules under about 600 lines, functions under about 80); other modules may join
SIZED = ("statics", "collocation", "diagram", "tracing", "folds", "equilibria", "continuation",
         "model", "cheb", "physics", "shooting", "geometry")
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80


def _imports(path: Path, modules: set[str]) -> set[str]:
    """hmdyn modules that ``path`` imports anywhere (top level or inside functions)."""
    deps = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:  # from .x import y / from . import x
                names = [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
            elif node.level == 0 and node.module and node.module.split(".")[0] == "hmdyn":
                parts = node.module.split(".")
                names = [parts[1]] if len(parts) > 1 else [a.name for a in node.names]
            else:
                names = []
            deps.update(names)
        elif isinstance(node, ast.Import):
            deps.update(a.name.split(".")[1] for a in node.names if a.name.startswith("hmdyn."))
    return {d for d in deps if d in modules and d != path.stem}


def import_graph(pkg: Path = PKG) -> dict[str, set[str]]:
    modules = {p.stem for p in pkg.glob("*.py")}
    return {p.stem: _imports(p, modules) for p in pkg.glob("*.py")}


def cycles(graph: dict[str, set[str]]) -> set[tuple[str, ...]]:
    """Every elementary cycle of ``graph``, each rotated to start at its smallest name."""
    found = set()

    def walk(node, path):
        for d in sorted(graph.get(node, ())):
            if d in path:
                c = path[path.index(d):]
                k = c.index(min(c))
                found.add(tuple(c[k:] + c[:k]))
            else:
                walk(d, path + [d])

    for m in sorted(graph):
        walk(m, [m])
    return found


def test_cycle_finder_finds_cycles():
    """The checker itself: a toy graph with one 3-cycle and one 2-cycle, and an acyclic one."""
    g = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": {"e"}, "e": {"d"}}
    assert cycles(g) == {("a", "b", "c"), ("d", "e")}
    assert cycles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == set()


def test_the_graph_sees_deferred_and_absolute_imports(tmp_path):
    (tmp_path / "x.py").write_text("def f():\n    from .y import g\n")
    (tmp_path / "y.py").write_text("import hmdyn.z\n")
    (tmp_path / "z.py").write_text("from hmdyn import x\n")
    assert cycles(import_graph(tmp_path)) == {("x", "y", "z")}


def test_no_new_import_cycle():
    new = cycles(import_graph()) - KNOWN_CYCLES
    assert not new, f"import cycles among hmdyn modules: {sorted(new)}"


def test_the_statics_and_the_model_import_no_cycle():
    """The numerical core (what statics and model import, transitively) has no cycle at all."""
    graph = import_graph()
    core, todo = set(), ["statics", "model"]
    while todo:
        m = todo.pop()
        if m not in core:
            core.add(m)
            todo.extend(graph[m])
    assert not cycles({m: graph[m] & core for m in core})
    assert "dynamics" not in core and "orchestrator" not in core


@pytest.mark.parametrize("name", SIZED)
def test_rooms_are_small(name):
    path = PKG / f"{name}.py"
    text = path.read_text()
    assert text.count("\n") <= MAX_MODULE_LINES, f"{name}.py has {text.count(chr(10))} lines"
    long = [(n.name, n.end_lineno - n.lineno + 1) for n in ast.walk(ast.parse(text))
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
            and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, f"{name}.py: functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_the_statics_facade_exports_what_it_lists():
    from hmdyn import collocation, diagram, equilibria, folds, statics, tracing

    for name in statics.__all__:
        assert hasattr(statics, name), name
    # the facade re-exports, it does not redefine
    assert statics.branch_diagram is diagram.branch_diagram
    assert statics.trace_branch is tracing.trace_branch
    assert statics.fold_locus is folds.fold_locus
    assert statics.equilibria is equilibria.equilibria
    assert statics.Collocation is collocation.Collocation
