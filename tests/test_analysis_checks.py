"""Each analysis checks its own keys (its module's ``validate``), and scenario validation runs
those checks from every entry point before any work: a file, ``Scenario.replace``, a sweep cell,
``hmdyn check`` and ``hmdyn run``."""

import ast
import copy
import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

import hmdyn
from hmdyn import orchestrator
from hmdyn.analyses import REGISTRY
from hmdyn.scenario import ScenarioError, loads
from hmdyn.sweep import loads_sweep

ROOT = Path(__file__).resolve().parent.parent
BRANCHES = "analysis: branches\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n"
DYN = ("analysis: dynamics\nbeam: {slenderness: 20.5}\n"
       "field: {program: [{tau: 0, alpha_deg: 170, pstar: 0}, "
       "{tau: 10, alpha_deg: 170, pstar: 0.01}]}\n"
       "initial: {imperfection: 0.01}\n")
VERIFY = BRANCHES.replace("branches", "verify")
FAMILY = "analysis: family\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 90, pstar: 0.02}\n"
LOCUS = "analysis: fold_locus\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170}\n"
CRIT = LOCUS.replace("fold_locus", "critical_points")

#: (a valid scenario, key-tree edits that only the analysis's own checks refuse, a file with
#: the same values, the message)
CASES = [
    (BRANCHES, {("field", "P"): {"values": (34.0,)}}, BRANCHES.replace("0.02}", "0.02, P: 34}"),
     "x.yaml: field: give only one of pstar, P"),
    (BRANCHES, {("field", "pstar"): None}, BRANCHES.replace(", pstar: 0.02", ""),
     "x.yaml: field.pstar: missing: give pstar, P, or beam.physical.Ba"),
    (VERIFY, {("verify", "pstar"): {"values": (0.01, 0.5)}}, VERIFY + "verify: {pstar: [0.01, "
     "0.5]}\n", "x.yaml: verify.pstar: 0.5 is outside the diagram's window (allowed: 0 < P* <= "
     "0.02, the upper end of field.pstar)"),
    (FAMILY, {("field", "alpha_deg"): {"values": (80.0, 90.0)},
              ("family", "slenderness"): {"values": (10.0, 20.0)}},
     FAMILY.replace("alpha_deg: 90", "alpha_deg: [80, 90]") + "family: {slenderness: [10, 20]}\n",
     "x.yaml: field.alpha_deg: with family.slenderness give one angle"),
    (LOCUS, {("field", "alpha_deg"): {"values": (190.0,)}}, LOCUS.replace("170", "190"),
     "x.yaml: field.alpha_deg: 190 is out of range (allowed: 0 < alpha <= 180)"),
    (CRIT, {("field", "alpha_deg"): {"values": (170.0, 160.0)}},
     CRIT.replace("170", "[170, 160]"),
     "x.yaml: field.alpha_deg: [170.0, 160.0] is not allowed (allowed: one angle"),
    (DYN, {("model", "inertia"): "none", ("model", "damping", "viscous"): 0.0,
           ("model", "damping", "kelvin_voigt"): 0.0},
     DYN + "model: {inertia: none, damping: {viscous: 0, kelvin_voigt: 0}}\n",
     "x.yaml: model.damping.viscous: inertia: none (overdamped) needs viscous > 0"),
    (DYN, {("numerics", "accuracy"): 1e-4, ("numerics", "N"): 16},
     DYN + "numerics: {accuracy: 1.0e-4, N: 16}\n",
     "x.yaml: numerics.accuracy: chooses N, rtol and atol; remove numerics.N"),
]


def _edited(sc, edits):
    """``sc`` with its validated key tree edited, bypassing validation (the typed sections
    follow the tree)."""
    data = copy.deepcopy(sc.data)
    for path, value in edits.items():
        node = data
        for p in path[:-1]:
            node = node[p]
        node[path[-1]] = value
    return dataclasses.replace(sc, data=data)


@pytest.mark.parametrize("text, edits, file, message", CASES,
                         ids=[f"{c[0].split()[1]}-{'.'.join(next(iter(c[1])))}" for c in CASES])
def test_each_analysis_refuses_its_own_keys_in_its_validate(text, edits, file, message):
    """The analysis module's ``validate`` alone refuses the edited key tree (the check is its
    own), and a file with the same values is refused by scenario validation with the same
    line."""
    sc = loads(text, "x.yaml")
    mod = orchestrator.analysis(sc.analysis)
    mod.validate(sc)  # the valid scenario passes
    with pytest.raises(ScenarioError) as exc:
        mod.validate(_edited(sc, edits))
    assert str(exc.value).startswith(message), str(exc.value)
    with pytest.raises(ScenarioError) as exc2:
        loads(file, "x.yaml")
    assert str(exc2.value) == str(exc.value)


def test_the_scenario_validation_names_no_analysis():
    """The per-analysis rules live apart from the loader: hmdyn/scenario/load.py holds no
    registered analysis's name (a new analysis brings its checks as one function of
    hmdyn/scenario/checks.py, which its module names as ``validate``)."""
    tree = ast.parse((ROOT / "hmdyn" / "scenario" / "load.py").read_text())
    names = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)}
    assert not names & set(REGISTRY)


def test_replace_runs_the_analysis_checks():
    """``Scenario.replace`` is validated like a file, the analysis's checks included."""
    sc = hmdyn.load("ramp_alpha")
    with pytest.raises(ScenarioError) as exc:
        sc.replace({"numerics.N": 16})
    assert str(exc.value).endswith("numerics.accuracy: chooses N, rtol and atol; remove "
                                   "numerics.N or numerics.accuracy")


def test_a_sweep_cell_that_breaks_an_analysis_check_is_refused_before_any_runs(tmp_path):
    """A cell whose values only the dynamics analysis's own check refuses (an accuracy target
    with N) is named before anything runs, by ``hmdyn check`` and ``hmdyn run`` alike."""
    base = ("  analysis: dynamics\n  beam: {slenderness: 20.5}\n  field:\n    program:\n"
            "      - {tau: 0, alpha_deg: 128, pstar: 0.004}\n"
            "      - {tau: 40, alpha_deg: 122, pstar: 0.004}\n"
            "  initial: {branch: B3}\n  numerics: {accuracy: 1.0e-3}\n")
    p = tmp_path / "sw.yaml"
    p.write_text(f"schema: 1\nanalysis: sweep\nbase:\n{base}sweep:\n  grid:\n"
                 "    numerics.N: [16]\n")
    with pytest.raises(ScenarioError) as exc:
        loads_sweep(p.read_text(), source=str(p))
    assert "cell 0 (numerics.N = 16)" in str(exc.value)
    assert "numerics.accuracy: chooses N, rtol and atol" in str(exc.value)
    for cmd in (["check", str(p)], ["run", str(p), "-o", str(tmp_path / "o")]):
        r = subprocess.run([sys.executable, "-m", "hmdyn", *cmd], capture_output=True, text=True,
                           timeout=120)
        assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1, r.stderr
        assert "numerics.accuracy: chooses N" in r.stderr
    assert not (tmp_path / "o").exists()
