"""The dynamic snap threshold: threshold sweeps (a coarse scan, then bisection, per line of the
grid), the shipped scenarios/snap_threshold.yaml, its map's quasi-static limit and linear
resonance against references of their own, and (slow) the two physical checks of
docs/validation.md on cells of the shipped sweep."""

from pathlib import Path

import numpy as np
import pytest
from reference_fd import FDBeam, natural_frequencies, richardson
from references import FOLD_ALPHA

from hmdyn.scenario import ScenarioError
from hmdyn.sweep import load_sweep, loads_sweep
from hmdyn.sweep.threshold import Lines

SHIPPED = Path(__file__).parent.parent / "scenarios" / "snap_threshold.yaml"
S = 12.0 * 20.5 * 20.5

BASE = """
  analysis: dynamics
  beam: {slenderness: 20.5}
  field:
    program:
      - {tau: 0, alpha_deg: 130, pstar: 0.004}
      - {tau: 40, alpha_deg: 130, pstar: 0.004}
    oscillation: {alpha_deg: 1.0, frequency: 0.5, ramp_periods: 2}
  initial: {branch: B3}
  numerics: {accuracy: 1.0e-3, error_estimate: false}
  output: {every: 0.1}
"""


def _text(threshold="    key: field.oscillation.alpha_deg\n    values: [1, 4, 7]\n"
                    "    tol: 0.05\n", extra=""):
    return (f"schema: 1\nanalysis: sweep\nbase:{BASE}sweep:\n"
            "  zip:\n    field.oscillation.frequency: [0.1, 0.2, 0.3]\n"
            "    field.program[1].tau: [200, 100, 70]\n"
            f"  threshold:\n{threshold}{extra}")


def _err(text) -> str:
    with pytest.raises(ScenarioError) as exc:
        loads_sweep(text, source="t.yaml")
    assert "\n" not in str(exc.value)
    return str(exc.value)


def test_the_bisection_brackets_every_line_and_a_rerun_replays_it_without_running():
    """With an oracle for the verdicts (a line snaps from A = 2.345, another from 5.5, the
    third never), the coarse scan 1, 4, 7 and the bisection bracket each threshold to at most
    tol = 0.05 in 6 halvings of the 3-deg gap (3 / 2^6 = 0.047), the last line is reported
    above 7; the refinement cells are numbered after the grid's, and a second Lines replays
    them from the rows alone (nothing left to run, every row placed)."""
    sw = loads_sweep(_text(), source="t.yaml")
    true = {0.1: 2.345, 0.2: 5.5, 0.3: np.inf}
    key, fkey = "field.oscillation.alpha_deg", "field.oscillation.frequency"

    def verdict(cell):
        ov = dict(cell.overrides)
        return {"index": cell.index, "hash": cell.hash, "status": "done",
                "n_snaps": int(ov[key] >= true[ov[fkey]])}

    lines = Lines(sw)
    queue, rows = list(sw.cells), []
    while queue:
        row = verdict(queue.pop(0))
        rows.append(row)
        queue += [c for c in lines.follow(row)]
    t = lines.table()
    for k, thr in enumerate((2.345, 5.5)):
        assert t["status"][k] == "bracketed"
        assert t["lo"][k] < thr <= t["hi"][k] and t["hi"][k] - t["lo"][k] <= 0.05
    assert t["status"][2] == "above" and t["lo"][2] == 7.0 and np.isnan(t["hi"][2])
    assert list(t["cells"]) == [3 + 6, 3 + 6, 3]
    n0 = len(sw.cells)
    idx = [r["index"] for r in rows]
    assert len(set(idx)) == len(idx) and all(i >= n0 for i in idx[n0:])
    again = Lines(sw)
    pool = {r["hash"]: dict(r) for r in rows if r["index"] >= n0}
    found, todo = again.resume([r for r in rows if r["index"] < n0], pool)
    assert not todo and not pool and len(found) == 12
    assert np.array_equal(again.table()["hi"], t["hi"], equal_nan=True)


@pytest.mark.parametrize("threshold, where, words", [
    ("    key: field.oscillation.frequency\n    values: [1, 2]\n    tol: 0.1\n",
     "sweep.threshold.key", "not swept by grid or zip"),
    ("    key: field.oscillation.alpha_deg\n    values: [1]\n    tol: 0.1\n",
     "sweep.threshold.values", "at least two numbers"),
    ("    key: field.oscillation.alpha_deg\n    values: [1, 2]\n    tol: 0\n",
     "sweep.threshold.tol", "a number > 0"),
    ("    key: field.oscillation.alpha_deg\n    values: [1, 2]\n", "sweep.threshold",
     "missing key tol"),
    ("    key: field.oscillation.alpha_deg\n    values: [1, 2]\n    tol: 0.1\n    lo: 1\n",
     "sweep.threshold.lo", "unknown key"),
])
def test_a_threshold_mistake_is_one_line(threshold, where, words):
    msg = _err(_text(threshold))
    assert f"t.yaml: {where}: " in msg and words in msg, msg


def test_a_threshold_map_needs_a_threshold():
    plain = _text().split("  threshold:")[0]
    msg = _err(plain + "  map: {kind: threshold}\n")
    assert "sweep.map.kind: 'threshold' is not allowed" in msg and "needs sweep.threshold" in msg
    msg = _err(plain + "  map: {overlay: snap_threshold}\n")
    assert "needs sweep.threshold" in msg


def test_the_shipped_threshold_sweep_is_the_one_asked_for(b3_fd):
    """scenarios/snap_threshold.yaml: B3 at 130 deg, P* = 0.004 (L/h = 20.5), the field angle
    oscillated; frequencies from 1 % of B3's first natural frequency there (by the finite-
    difference linearisation of tests/reference_fd.py, 0.5346 per tau; a literal of that value
    stood here) to about twice it, 20 periods each; the amplitude bisected to 0.05 deg; the
    map marks the quasi-static limit and the linear resonance."""
    sw = load_sweep(SHIPPED)
    th = sw.threshold
    assert th.key == "field.oscillation.alpha_deg" and th.tol == 0.05
    assert sw.map["kind"] == "threshold" and sw.map["overlay"] == "snap_threshold"
    P, fd = b3_fd
    f1 = richardson(*(natural_frequencies(b, x, P, np.radians(130.0))[0]
                      for b, x in fd.values())) / (2 * np.pi)
    freqs = sorted({dict(c.overrides)["field.oscillation.frequency"] for c in sw.cells})
    assert freqs[0] <= 0.01 * f1 and freqs[-1] >= 1.8 * f1
    for c in sw.cells:
        ov = dict(c.overrides)
        assert ov["field.program[1].tau"] * ov["field.oscillation.frequency"] == pytest.approx(
            20.0, rel=1e-3)


@pytest.fixture(scope="module")
def b3_fd():
    """B3 at 130 deg, P* = 0.004 on the FD grids n = 64, 128 (continued from 180 deg)."""
    P = S * 0.004 / 3
    out = {}
    for n in (64, 128):
        b = FDBeam(S, n, c=0.1, eta=0.01)
        out[n] = (b, b.b3(P, 130.0))
    return P, out


def test_the_map_s_limit_and_resonance_are_those_of_the_statics_and_the_linear_beam(b3_fd):
    """/static/snap_threshold of the shipped sweep: the quasi-static limit 130 - 125.1831631 =
    4.8168369 deg (the B3 fold by the paper's shooting, tests/references.py; measured within
    9e-8 deg, held to 1e-6) and the resonance w1 / 2 pi of B3 at 130 deg by the finite-
    difference linearisation (tests/reference_fd.py, Richardson n = 64/128; measured within
    9e-8 relative, the size of Richardson's residual there, held to 1e-6)."""
    from hmdyn.sweep.threshold import overlay

    at = overlay(load_sweep(SHIPPED))["@attrs"]
    assert at["quasi_static"] == pytest.approx(130.0 - FOLD_ALPHA, abs=1e-6)
    assert at["fold_alpha_deg"] == pytest.approx(FOLD_ALPHA, abs=1e-6)
    P, fd = b3_fd
    a = np.radians(130.0)
    w1 = richardson(*(natural_frequencies(b, th, P, a)[0] for b, th in fd.values()))
    assert at["resonance"] == pytest.approx(w1 / (2 * np.pi), rel=1e-6)
    assert at["branch"] == "B3"


@pytest.mark.slow
def test_the_threshold_tends_to_the_fold_and_dips_below_the_resonance():
    """The two checks of docs/validation.md on cells of the shipped sweep: at f = 0.005 per tau
    (1 % of the resonance) the beam stays on B3 at 0.1 deg below the quasi-static limit and
    snaps at 0.1 deg above it (the threshold measured within 0.05 of the limit); at f = 0.41
    (0.77 of the resonance) 0.85 of the limit snaps it, which neither the quasi-static drive
    nor one just above the resonance (f = 0.56) does."""
    from hmdyn.sweep import run_cell
    from hmdyn.sweep.spec import cell_of

    sw = load_sweep(SHIPPED)
    d = 130.0 - FOLD_ALPHA

    def snaps(f, A):
        over = [("field.oscillation.frequency", f), ("field.program[1].tau", 20.0 / f),
                ("field.oscillation.alpha_deg", A)]
        row = run_cell(cell_of(sw, 10**6, over))
        assert row["status"] == "done", row["message"]
        return row["n_snaps"] > 0

    assert not snaps(0.005, d - 0.1) and snaps(0.005, d + 0.1)
    assert snaps(0.41, 0.85 * d)
    assert not snaps(0.005, 0.85 * d) and not snaps(0.56, 0.85 * d)


@pytest.mark.slow
def test_a_threshold_sweep_runs_on_dask_draws_its_map_and_resumes_without_running(tmp_path):
    """A small threshold sweep through the driver (one local worker): the bisection's cells
    follow their lines' verdicts, the table holds /static/threshold and the map is drawn; run
    again, nothing runs and the table's brackets are the same."""
    from hmdyn.results import io
    from hmdyn.sweep import run_sweep

    text = _text("    key: field.oscillation.alpha_deg\n    values: [2, 7]\n    tol: 1.0\n",
                 "  map: {x: field.oscillation.frequency}\n")
    text = text.replace("[0.1, 0.2, 0.3]", "[0.05, 0.1]").replace("[200, 100, 70]", "[200, 100]")
    sw = loads_sweep(text, source=str(tmp_path / "t.yaml"))
    out = run_sweep(sw, tmp_path / "out", workers=1, bar=False)
    t = io.read_tree(out.h5)["static"]["threshold"]
    assert [str(s) for s in t["status"]] == ["bracketed", "bracketed"]
    assert np.all(t["hi"] - t["lo"] <= 1.0) and np.all(t["cells"] == 2 + 3)
    assert out.figures[0].exists() and len(out.rows) == 10
    again = run_sweep(sw, tmp_path / "out", workers=1, bar=False)
    t2 = io.read_tree(again.h5)["static"]["threshold"]
    assert np.array_equal(t2["lo"], t["lo"]) and np.array_equal(t2["hi"], t["hi"])
    assert len(again.rows) == 10 and "0 run now" in again.summary[0]
