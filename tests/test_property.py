"""Property: any scenario document is either valid or refused in exactly one line.

Hypothesis generates scenario documents from valid ones of every analysis: keys set at random
paths (real key paths, misspelt ones, junk) to values of every YAML type (numbers at the edges,
NaN, inf, text, lists, mappings, null), then YAML-level damage (duplicated lines, anchors and
aliases, tags, control characters, truncation) and encodings (UTF-8 with and without BOM,
UTF-16, Latin-1, appended binary). For each one:

* ``hmdyn check`` either says ``ok`` (exit 0, one line on stdout, nothing on stderr) or exits 2
  with exactly one ``hmdyn: error:`` line naming the file, and never lets an exception escape
  (a traceback);
* ``hmdyn run``'s own validation (:func:`hmdyn.orchestrator.prepare` after loading, everything
  run does before the work) accepts exactly the same documents and refuses the others with the
  same line.

The run time is bounded by a fixed number of examples and derandomised (the same examples on
every run, so CI is reproducible): about 10 s here.
"""

import contextlib
import io
import os
import tempfile
from pathlib import Path

import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from hmdyn import cli
from hmdyn.orchestrator import prepare
from hmdyn.scenario import ScenarioError, describe_keys, load

BASES = [
    {"analysis": "branches", "beam": {"slenderness": 20.5},
     "field": {"alpha_deg": 170, "pstar": 0.02}},
    {"analysis": "fold_locus", "beam": {"S": 5043},
     "field": {"alpha_deg": {"from": 180, "to": 150, "num": 4}}},
    {"analysis": "family", "beam": {"slenderness": 20.5},
     "field": {"alpha_deg": [170, 160], "pstar": 0.05}},
    {"analysis": "verify", "beam": {"physical": {"L": 0.0173, "h": 0.00084, "G": 101e3,
                                                 "Br": 0.143, "Ba": 0.01}},
     "field": {"alpha_deg": 170}},
    {"analysis": "dynamics", "beam": {"slenderness": 20.5},
     "field": {"program": [{"tau": 0, "alpha_deg": 170, "pstar": 0},
                           {"tau": 10, "alpha_deg": 170, "pstar": 0.01}]},
     "initial": {"imperfection": 0.01}},
]
PATHS = [r[0] for r in describe_keys()] + [
    "beam.slendernes", "numerics.n", "foo", "field.program", "initial.from", "limits",
    "output.gif", "field", "beam", "field.alpha_deg.from", "field.pstar.max", "verify.pstar",
]
EDGE = [0, 1, -1, 2, 4, 512, 1e-300, 1e300, 1e200, 1e155, 1e9, -1e-9, 0.5, 170, 180, 1e6,
        10**30, 2**63, float("nan"), float("inf"), -float("inf"), "", "B3", "B7", "cvode", "ida",
        "none", "theta_L", "tip", "pstar", "x.h5", "../x", True, False, None]
SCALARS = st.one_of(st.sampled_from(EDGE), st.integers(), st.floats(), st.text(max_size=12),
                    st.booleans(), st.none())
VALUES = st.one_of(
    SCALARS, SCALARS,
    st.lists(SCALARS, max_size=4),
    st.dictionaries(st.sampled_from(["from", "to", "num", "min", "max", "tau", "alpha_deg",
                                     "pstar", "P", "x"]), SCALARS, max_size=4),
    st.lists(st.fixed_dictionaries({"tau": SCALARS, "alpha_deg": SCALARS, "pstar": SCALARS}),
             max_size=3),
)
#: (key path, its default): settings that keep a document valid, mixed with the hostile ones
DEFAULTS = [(r[0], yaml.safe_load(r[2])) for r in describe_keys()
            if r[2] not in ("", "required") and r[1] != "mapping"]
DAMAGE = st.sampled_from(["dup_line", "alias", "tag", "control", "truncate", "indent"]
                         + ["none"] * 6)
ENCODINGS = st.sampled_from(["utf-8"] * 12 + ["utf-8-sig", "utf-16", "latin-1", "binary"])


def _set(doc, path, value):
    parts = path.split(".")
    cur = doc
    for p in parts[:-1]:
        if not isinstance(cur.get(p), dict):
            cur[p] = {}
        cur = cur[p]
    cur[parts[-1]] = value


def _delete(doc, path):
    parts = path.split(".")
    cur = doc
    for p in parts[:-1]:
        cur = cur.get(p)
        if not isinstance(cur, dict):
            return
    cur.pop(parts[-1], None)


def _damage(text: str, how: str, at: int) -> str:
    lines = text.splitlines(keepends=True) or [""]
    i = at % len(lines)
    if how == "dup_line":
        lines.insert(i, lines[i])
    elif how == "alias":
        lines.insert(0, "description: &A run_one\n")
        lines.append("name: *A\n")
    elif how == "tag":
        lines[i] = lines[i].replace(": ", ": !!python/object:os.system ", 1)
    elif how == "control":
        k = at % (len(lines[i]) + 1)
        lines[i] = lines[i][:k] + "\x1b\u2028\x00\t"[at % 4] + lines[i][k:]
    elif how == "truncate":
        return text[: at % (len(text) + 1)]
    elif how == "indent":
        lines[i] = "   " + lines[i]
    return "".join(lines)


def _encode(text: str, encoding: str, at: int) -> bytes:
    if encoding == "binary":
        return text.encode() + bytes((at * 37 + k) % 256 for k in range(16))
    return text.encode(encoding, errors="replace")


@st.composite
def documents(draw):
    doc = yaml.safe_load(yaml.safe_dump(draw(st.sampled_from(BASES))))  # a deep copy
    for _ in range(draw(st.sampled_from([0, 0, 1, 1, 1, 2, 3]))):
        if draw(st.booleans()):
            _set(doc, *draw(st.sampled_from(DEFAULTS)))
        else:
            _set(doc, draw(st.sampled_from(PATHS)), draw(VALUES))
    for _ in range(draw(st.integers(0, 1))):
        _delete(doc, draw(st.sampled_from(PATHS)))
    text = yaml.safe_dump(doc, default_flow_style=draw(st.sampled_from([None, True, False])),
                          allow_unicode=True)
    text = _damage(text, draw(DAMAGE), draw(st.integers(0, 10**6)))
    return _encode(text, draw(ENCODINGS), draw(st.integers(0, 255)))


def _check(path: str):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(["check", path])
        except SystemExit as exc:  # argparse only; a scenario never gets there
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def _run_validation(path: str):
    """None when run would start, else its error line."""
    try:
        prepare(load(path))
    except ScenarioError as exc:
        return f"hmdyn: error: {exc}"
    return None


#: the committed run: 400 fixed examples (derandomised); HMDYN_PROPERTY_EXAMPLES and
#: HMDYN_PROPERTY_RANDOM=1 widen a local search
EXAMPLES = int(os.environ.get("HMDYN_PROPERTY_EXAMPLES", 400))


@settings(max_examples=EXAMPLES, deadline=None, derandomize=not os.environ.get(
    "HMDYN_PROPERTY_RANDOM"), database=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents())
def test_any_document_is_valid_or_one_line_and_check_agrees_with_run(data):
    with tempfile.TemporaryDirectory(prefix="hmdyn-prop-") as d:
        path = str(Path(d) / "s.yaml")
        Path(path).write_bytes(data)
        code, out, err = _check(path)  # an escaping exception fails the test: a traceback
        event(f"exit {code}" + (f": {err.split(': ')[3][:25]}" if code == 2 and
                                err.count(": ") > 3 else ""))
        if code == 0:
            assert err == "" and out.count("\n") == 1 and out.startswith(f"{path}: ok ("), out
        else:
            lines = err.splitlines()
            assert code == 2 and len(lines) == 1 and err.endswith("\n"), (code, err)
            assert lines[0].startswith(f"hmdyn: error: {path}: "), lines[0]
            assert "Traceback" not in err and len(lines[0]) < 600
        ran = _run_validation(path)
        assert (ran is None) == (code == 0), (ran, err)
        if ran is not None:
            assert ran == err.rstrip("\n")


# --- sweep documents -------------------------------------------------------------------------
SWEEP_BASE = {"analysis": "sweep", "base": BASES[4],
              "sweep": {"grid": {"field.program[*].pstar": [0.0, 0.01]}}}
SWEEP_PATHS = ["field.program[*].pstar", "field.program[1].tau", "field.program[9].tau",
               "field.program.tau", "model.damping.viscous", "model.damping", "numerics.N",
               "numerics.rtol", "initial.imperfection", "initial.branch", "analysis", "name",
               "beam.slenderness", "beam.slendernes", "output.every", "x[0]", "", "a..b",
               "field.program[-1].tau", "limits.memory_gib"]
SWEEP_VALUES = st.one_of(
    st.lists(SCALARS, min_size=0, max_size=3),
    st.fixed_dictionaries({"from": SCALARS, "to": SCALARS, "num": st.sampled_from(
        [0, 1, 2, 3, -1, 1.5, 10**7, "2"])}, optional={"log": st.sampled_from(
            [True, False, "yes"])}),
    SCALARS)


@st.composite
def sweep_documents(draw):
    doc = yaml.safe_load(yaml.safe_dump(SWEEP_BASE))
    section = draw(st.sampled_from(["grid", "grid", "zip"]))
    axes = {draw(st.sampled_from(SWEEP_PATHS)): draw(SWEEP_VALUES)
            for _ in range(draw(st.integers(1, 2)))}
    doc["sweep"] = {section: axes} if draw(st.integers(0, 9)) else draw(VALUES)
    if draw(st.integers(0, 4)) == 0:
        _set(doc, draw(st.sampled_from(["base.beam.slenderness", "base.analysis", "name",
                                        "sweep.map.x", "sweep.map.value", "sweep.figures",
                                        "base", "schema", "extra"])), draw(VALUES))
    text = yaml.safe_dump(doc, default_flow_style=draw(st.sampled_from([None, True, False])),
                          allow_unicode=True)
    text = _damage(text, draw(DAMAGE), draw(st.integers(0, 10**6)))
    return _encode(text, draw(ENCODINGS), draw(st.integers(0, 255)))


@settings(max_examples=EXAMPLES // 4, deadline=None, derandomize=not os.environ.get(
    "HMDYN_PROPERTY_RANDOM"), database=None, suppress_health_check=[HealthCheck.too_slow])
@given(sweep_documents())
def test_any_sweep_document_is_valid_or_one_line_and_check_agrees_with_run(data):
    """The same property for sweep files: ``hmdyn check`` validates every cell (ok, or one
    line naming the file), and the sweep's own loader agrees."""
    from hmdyn.sweep import is_sweep, load_sweep

    with tempfile.TemporaryDirectory(prefix="hmdyn-prop-") as d:
        path = str(Path(d) / "s.yaml")
        Path(path).write_bytes(data)
        code, out, err = _check(path)
        if code == 0:
            assert err == "" and out.count("\n") == 1 and out.startswith(f"{path}: ok ("), out
        else:
            lines = err.splitlines()
            assert code == 2 and len(lines) == 1, (code, err)
            assert lines[0].startswith(f"hmdyn: error: {path}"), lines[0]
            assert "Traceback" not in err and len(lines[0]) < 600
        if is_sweep(path):
            try:
                load_sweep(path)
                ran = None
            except ScenarioError as exc:
                ran = f"hmdyn: error: {exc}"
            assert (ran is None) == (code == 0), (ran, err)
