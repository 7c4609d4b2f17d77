"""The package's structure: checks over hmdyn's own source (no computation)."""

import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "hmdyn"


def _modules() -> dict[str, Path]:
    """Dotted name -> file of every module of hmdyn (packages by their __init__)."""
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = list(p.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _imports(name: str, path: Path, known) -> set[str]:
    """The hmdyn modules ``name`` imports anywhere in its file (top level or inside functions:
    a cycle through a deferred import is still a cycle of the design), except the top-level
    package itself (every module imports it implicitly; it is the public facade)."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            candidates = [mod] + [f"{mod}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            candidates = [a.name for a in node.names]
        else:
            continue
        out |= {c for c in candidates if c in known and c not in (name, "hmdyn")}
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the hmdyn modules it imports; the orchestrator's edges to the analyses it
    loads by name from the registry (importlib, hmdyn.orchestrator.analysis) are added, since
    they are real dependencies."""
    mods = _modules()
    graph = {m: _imports(m, p, mods) for m, p in mods.items()}
    from hmdyn.analyses import REGISTRY

    graph["hmdyn.orchestrator"] |= {f"hmdyn.analyses.{a}" for a in REGISTRY}
    return graph


def _cycles(graph) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_known_cycle():
    """The checker itself: a three-module loop and a self-free chain, written by hand."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_the_import_graph_sees_deferred_imports():
    """The graph holds imports made inside functions (the one from preflight to dynamics is
    deferred), so a cycle cannot hide behind one."""
    g = import_graph()
    assert "hmdyn.dynamics" in g["hmdyn.preflight"]


def test_no_import_cycle_in_hmdyn():
    """hmdyn's modules import each other without a cycle (issue 11: dynamics -> run ->
    stability -> dynamics was one)."""
    assert _cycles(import_graph()) == []


def test_every_registered_analysis_supplies_the_interface():
    """Each registry line names a module with validate, compute, check, draw and WALL_TIME,
    and the module's docstring documents its file layout (names an HDF5 path)."""
    from hmdyn.analyses import REGISTRY

    for name in REGISTRY:
        mod = importlib.import_module(f"hmdyn.analyses.{name}")
        for attr in ("validate", "compute", "check", "draw"):
            assert callable(getattr(mod, attr, None)), (name, attr)
        assert isinstance(mod.WALL_TIME, str), name
        assert "``/" in (mod.__doc__ or ""), name


#: modules held to the size rules of issue 11 (modules under about 600 lines, functions under
#: about 80); the rest of the package is to follow
SIZED = ("statics", "collocation", "diagram", "tracing", "folds", "equilibria", "continuation",
         "model", "cheb", "physics", "shooting", "geometry", "orchestrator", "api", "keypath",
         "sweep/__init__", "sweep/spec", "sweep/cell", "integrate", "solver_options",
         "step_policy", "step_budget", "dense", "events", "workprecision", "dynamics",
         "animate", "scenario", "scenario_type", "schema", "yamlread", "sections", "cli",
         "cliargs", "analyses/_checks", "analyses/critical_points")
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80


@pytest.mark.parametrize("name", SIZED)
def test_rooms_are_small(name):
    path = PACKAGE / f"{name}.py"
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


BENCHMARKS = PACKAGE.parent / "benchmarks"


def _benchmark_violations(text: str) -> list[str]:
    """What a benchmark script must not do: import test code (a ``test_*``/``tests`` module or
    ``conftest``, or put tests/ on sys.path) or reach a private (underscore) name of hmdyn,
    by ``from hmdyn... import _x`` or by ``module._x`` on a name imported from hmdyn."""
    tree = ast.parse(text)
    bad, hmdyn_names = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if mod.split(".")[0] in ("tests", "conftest") or mod.split(".")[-1].startswith("test_"):
                bad.append(f"imports {mod}")
            if mod.split(".")[0] == "hmdyn":
                hmdyn_names |= {a.asname or a.name for a in node.names}
                bad += [f"imports {mod}.{a.name}" for a in node.names if a.name.startswith("_")]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in ("tests", "conftest") or a.name.startswith("test_"):
                    bad.append(f"imports {a.name}")
                if a.name.split(".")[0] == "hmdyn":
                    hmdyn_names.add(a.asname or a.name.split(".")[0])
        elif isinstance(node, ast.Constant) and node.value == "tests":
            bad.append("names the tests folder (sys.path)")
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                and not node.attr.startswith("__") and isinstance(node.value, ast.Name)
                and node.value.id in hmdyn_names):
            bad.append(f"uses {node.value.id}.{node.attr}")
    return bad


def test_the_benchmark_checker_finds_what_it_forbids():
    """The checker itself, on hand-written lines: each forbidden form is found, a clean script
    passes."""
    assert _benchmark_violations("from test_accuracy import _nosnap")
    assert _benchmark_violations("import sys\nsys.path.insert(0, str(ROOT / 'tests'))")
    assert _benchmark_violations("from hmdyn.integrate import _spectrum")
    assert _benchmark_violations("from hmdyn import workprecision as wp\nwp._run(1)")
    assert _benchmark_violations("from hmdyn import workprecision as wp\nwp.run_cell(1)") == []


@pytest.mark.parametrize("path", sorted(BENCHMARKS.glob("*.py")), ids=lambda p: p.name)
def test_benchmarks_import_no_tests_and_no_private_names(path):
    """Benchmarks (issue 11) use hmdyn's public functions only and no test code."""
    assert _benchmark_violations(path.read_text()) == []
