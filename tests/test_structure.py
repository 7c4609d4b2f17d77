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
            subs = [f"{mod}.{a.name}" for a in node.names]
            # ``from pkg import sub`` names the submodule, not the package's __init__ (which
            # every submodule depends on implicitly, as every module on hmdyn itself)
            candidates = subs + ([mod] if any(s not in known for s in subs) else [])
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
    assert "hmdyn.scenario.resolve" in g["hmdyn.scenario.preflight"]


def test_no_import_cycle_in_hmdyn():
    """hmdyn's modules import each other without a cycle (issue 11: dynamics -> run ->
    stability -> dynamics was one)."""
    assert _cycles(import_graph()) == []


def test_every_registered_analysis_supplies_the_interface():
    """Each registry line names a module with validate, compute, check, figures and WALL_TIME,
    and the module's docstring documents its file layout (names an HDF5 path)."""
    from hmdyn.analyses import REGISTRY

    for name in REGISTRY:
        mod = importlib.import_module(f"hmdyn.analyses.{name}")
        for attr in ("validate", "compute", "check", "figures"):
            assert callable(getattr(mod, attr, None)), (name, attr)
        assert isinstance(mod.WALL_TIME, str), name
        assert "``/" in (mod.__doc__ or ""), name


#: every module of hmdyn is held to the size rules of issue 11 (modules under about 600 lines,
#: functions under about 80)
SIZED = sorted(str(p.relative_to(PACKAGE).with_suffix("")) for p in PACKAGE.rglob("*.py"))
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
    from hmdyn import statics
    from hmdyn.model import collocation
    from hmdyn.statics import diagram, folds, tracing

    # the facade's function equilibria shadows the submodule's name on the package
    equilibria = importlib.import_module("hmdyn.statics.equilibria")
    for name in statics.__all__:
        assert hasattr(statics, name), name
    # the facade re-exports, it does not redefine
    assert statics.branch_diagram is diagram.branch_diagram
    assert statics.trace_branch is tracing.trace_branch
    assert statics.fold_locus is folds.fold_locus
    assert statics.equilibria is equilibria.equilibria
    assert statics.Collocation is collocation.Collocation


# --- the layering (issue 17) -------------------------------------------------------------------
#: the rooms of hmdyn and, for each, the rooms it may import (besides its own). A subpackage is a
#: room; so is each module directly in hmdyn/. Lower rooms first: the model knows nothing of
#: scenarios or files, the results nothing of solvers; the scenario may reach down to the
#: solvers (the pre-flight's estimates) and the results (output names), the analyses tie them
#: together, and the entry points sit on top.
LEAVES = {"errors", "interrupts", "registry", "version"}
ALLOWED = {
    "errors": set(), "interrupts": set(), "registry": set(), "version": set(),
    "model": {"errors"},
    "statics": {"model", "errors"},
    "dynamics": {"model", "statics", "errors", "interrupts"},
    "results": {"model"} | LEAVES,
    "scenario": {"model", "statics", "dynamics", "results"} | LEAVES,
    "analyses": {"model", "statics", "dynamics", "results", "scenario"} | LEAVES,
    "sweep": {"model", "statics", "dynamics", "results", "scenario", "analyses"} | LEAVES,
    "orchestrator": {"results", "scenario", "analyses"} | LEAVES,
    "cliargs": {"scenario"} | LEAVES,
    "api": {"results", "scenario", "analyses", "sweep", "orchestrator"} | LEAVES,
    "cli": {"model", "statics", "dynamics", "results", "scenario", "analyses", "sweep",
            "orchestrator", "cliargs"} | LEAVES,
    "__main__": {"cli"},
    "hmdyn": {"api", "version"},  # the package's facade
}
#: the subpackages (each with its __init__ docstring) and the most modules left in hmdyn/
SUBPACKAGES = ("model", "statics", "dynamics", "results", "scenario", "analyses", "sweep")
MAX_TOP_LEVEL = 10


def room(module: str) -> str:
    """``hmdyn.statics.diagram`` -> ``statics``; ``hmdyn.cli`` -> ``cli``; ``hmdyn`` ->
    ``hmdyn``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "hmdyn"


def layering_violations(graph) -> list[str]:
    """Every import from one room into another that :data:`ALLOWED` does not list."""
    return sorted(f"{a} -> {b}" for a, bs in graph.items() for b in bs
                  if room(a) != room(b) and room(b) not in ALLOWED[room(a)])


def test_the_layering_checker_finds_an_upward_import():
    """The checker itself, on edges written by hand: the model reaching up to the scenario and
    the figures reaching up to a solver are violations; the statics reading the model is not."""
    g = {"hmdyn.model.physics": {"hmdyn.scenario.schema"},
         "hmdyn.results.plots": {"hmdyn.dynamics.integrate"},
         "hmdyn.statics.diagram": {"hmdyn.model.physics", "hmdyn.statics.shooting"}}
    assert layering_violations(g) == ["hmdyn.model.physics -> hmdyn.scenario.schema",
                                      "hmdyn.results.plots -> hmdyn.dynamics.integrate"]


def test_imports_only_go_down_the_layers():
    """Every import between rooms is one the table allows (deferred imports included)."""
    graph = import_graph()
    assert set(map(room, graph)) <= set(ALLOWED), sorted(set(map(room, graph)) - set(ALLOWED))
    assert layering_violations(graph) == []


def test_the_house_has_rooms_with_their_rules():
    """At least five subpackages, each ``__init__`` with a docstring that says what lives there,
    what it may import and what it must not; at most ten modules directly in hmdyn/."""
    for name in SUBPACKAGES:
        doc = ast.get_docstring(ast.parse((PACKAGE / name / "__init__.py").read_text())) or ""
        assert "May import" in doc and "Must not import" in doc, name
    top = [p.name for p in PACKAGE.glob("*.py")]
    assert len(top) <= MAX_TOP_LEVEL, sorted(top)
    folders = {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
    assert folders == set(SUBPACKAGES), sorted(folders)


def test_the_low_rooms_do_not_load_the_heavy_libraries():
    """Reading a scenario does not load the solvers' or the figures' libraries: the model's,
    the solvers' and the results' ``__init__`` import nothing, so ``hmdyn.scenario`` pulls in
    neither SUNDIALS, nor matplotlib, nor h5py, nor numba (checked in a fresh interpreter)."""
    import subprocess
    import sys

    code = ("import sys, hmdyn.scenario as s; s.load('ramp_alpha.yaml'); "
            "print(' '.join(m for m in ('sksundae', 'matplotlib', 'h5py', 'numba', 'dask') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=PACKAGE.parent / "scenarios")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "", r.stdout


def test_hmdyn_check_loads_no_solver_figure_or_file_library():
    """``hmdyn check`` validates and estimates without the machinery of a run: neither the
    solvers (SUNDIALS, numba, the compiled kernels), nor matplotlib, h5py or dask load, for a
    dynamic, a static and a sweep scenario (checked in a fresh interpreter)."""
    import subprocess
    import sys

    code = ("import sys\nfrom hmdyn.cli import main\n"
            "assert main(['check', 'ramp_alpha.yaml', 'fig6_alpha170_branches.yaml', "
            "'snap_locus.yaml']) == 0\n"
            "print('loaded:', *(m for m in ('sksundae', 'numba', 'matplotlib', 'h5py', 'dask', "
            "'distributed', 'hmdyn.dynamics.integrate', 'hmdyn.model.kernels', "
            "'hmdyn.statics.shooting_kernel') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=PACKAGE.parent / "scenarios")
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.splitlines()[-1] == "loaded:", r.stdout


def test_every_analysis_has_its_checks():
    """Each registered analysis has its function in hmdyn.scenario.checks, and its module names
    that function as ``validate`` (one definition, run by the loader)."""
    from hmdyn.analyses import REGISTRY
    from hmdyn.scenario.checks import VALIDATORS

    assert set(VALIDATORS) == set(REGISTRY)
    for name in REGISTRY:
        assert importlib.import_module(f"hmdyn.analyses.{name}").validate is VALIDATORS[name]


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
    assert _benchmark_violations("from hmdyn.dynamics.integrate import _spectrum")
    assert _benchmark_violations("from hmdyn import workprecision as wp\nwp._run(1)")
    assert _benchmark_violations("from hmdyn import workprecision as wp\nwp.run_cell(1)") == []


@pytest.mark.parametrize("path", sorted(BENCHMARKS.glob("*.py")), ids=lambda p: p.name)
def test_benchmarks_import_no_tests_and_no_private_names(path):
    """Benchmarks (issue 11) use hmdyn's public functions only and no test code."""
    assert _benchmark_violations(path.read_text()) == []


# --- the names the docs use ------------------------------------------------------------------
DOC_FILES = sorted([*(PACKAGE.parent / "docs").glob("*.md"), PACKAGE.parent / "README.md",
                    *BENCHMARKS.glob("*.py"), *PACKAGE.rglob("*.py"),
                    *(PACKAGE.parent / "tests").glob("*.py")])


def _resolves(dotted: str) -> bool:
    """``hmdyn.a.b.C.d``: the longest importable module prefix, then attributes."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for name in parts[k:]:
            if not hasattr(obj, name):
                fields = getattr(obj, "__dataclass_fields__", {})
                if name not in fields:
                    return False
                obj = None
                break
            obj = getattr(obj, name)
        return True
    return False


def test_every_module_the_docs_and_docstrings_name_exists():
    """Every ``hmdyn/<path>.py`` and dotted ``hmdyn.<module>[.<name>]`` named in the docs, the
    README, the benchmarks, the tests and hmdyn's own docstrings and comments exists (issue 17:
    after the move, a reference to an old module is a broken map)."""
    import re

    missing = []
    for f in DOC_FILES:
        text = f.read_text()
        if f.name == "test_structure.py":  # this file names made-up modules on purpose
            continue
        for m in re.finditer(r"(?<![\w./])hmdyn/([\w/]+\.py)", text):
            if not (PACKAGE / m.group(1)).is_file():
                missing.append(f"{f.name}: hmdyn/{m.group(1)}")
        for m in re.finditer(r"(?<![\w./-])(hmdyn(?:\.\w+)+)(?![\w<])", text):
            name = m.group(1).rstrip(".")
            # hmdyn.scenarios is the shipped YAML files' package (data, mapped on install)
            if name != "hmdyn.scenarios" and not _resolves(name):
                missing.append(f"{f.name}: {name}")
    assert not missing, sorted(set(missing))
