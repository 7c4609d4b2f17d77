"""numerics.accuracy: presets from the committed study, and runs that meet their target."""

import json
from pathlib import Path

import numpy as np
import pytest
from scenes import make_scene

from hmdyn.analyses import dynamic_run as dynamics
from hmdyn.analyses.workprecision import TARGETS, crossing_alpha
from hmdyn.dynamics import accuracy
from hmdyn.scenario import ScenarioError

STUDY = (Path(__file__).resolve().parent.parent / "benchmarks" / "results"
         / "workprecision.json")


def test_presets_are_the_committed_study_recommendation():
    """The presets are the study's recommendation, and the study's raw measurements (its rows,
    not its recommendation) satisfy the rule of docs/performance.md for each: the preset beats
    its target twice over and the next tighter rtol of the same N meets it too, or, at the
    tightest rtol studied, the preset beats it four times over."""
    study = json.loads(STUDY.read_text())
    rows = [r for r in study["rows"] if r["status"] == "ok" and r["inertia"] == "full"
            and r["c_visc"] == 0.3 and r["eta"] == 0.01]
    for integ in ("cvode", "ida"):
        rec = study["recommend"][integ]
        table = {r["target"]: (r["N"], r["rtol"]) for r in rec if r["integrator"]}
        assert accuracy.PRESETS[integ] == table
        relax = {r["target"]: r["relax"] for r in rec
                 if r["integrator"] and r.get("relax", 1.0) != 1.0}
        assert accuracy.RELAX[integ] == relax
        assert set(table) <= set(TARGETS)
        for target, (N, rtol) in table.items():
            # the rows of the preset's N and ring-down schedule (relax 1: none)
            rx = relax.get(target, 1.0)
            same_N = [r for r in rows if r["integrator"] == integ and r["N"] == N
                      and r.get("relax", 1.0) == rx]
            (row,) = [r for r in same_N if r["rtol"] == rtol]
            tighter = [r for r in same_N if r["rtol"] < rtol]
            if tighter:
                nxt = max(tighter, key=lambda r: r["rtol"])
                assert row["accuracy"] <= target / 2 and nxt["accuracy"] <= target
            else:
                assert row["accuracy"] <= target / 4


def test_choose_never_picks_a_looser_preset():
    for integ, table in accuracy.PRESETS.items():
        targets = sorted(table)
        for lo, hi in zip(targets, targets[1:], strict=False):
            mid = np.sqrt(lo * hi)
            assert accuracy.choose(mid, integ)[:2] == table[lo]  # the tighter one
            assert accuracy.choose(hi, integ)[:2] == table[hi]
        with pytest.raises(ValueError, match="tighter than the study validated"):
            accuracy.choose(0.1 * targets[0], integ)
    with pytest.raises(ValueError, match="allowed: cvode, ida"):
        accuracy.choose(1e-3, "rk45")


def scene(**numerics):
    """The base scene (tests/scenes.py) with output every 0.25 and these numerics."""
    return make_scene({"output.every": 0.25} | {f"numerics.{k}": v for k, v in numerics.items()},
                      "acc.yaml")


def test_accuracy_excludes_explicit_numerics():
    with pytest.raises(ScenarioError) as info:
        scene(accuracy=1e-4, rtol=1e-6)
    msg = str(info.value)
    assert "acc.yaml: numerics.accuracy:" in msg and "numerics.rtol" in msg
    with pytest.raises(ScenarioError, match="out of range"):
        scene(accuracy=0.5)
    # too tight is caught by hmdyn check already, with the allowed range
    with pytest.raises(ScenarioError) as info:
        scene(accuracy=1e-12)
    msg = str(info.value)
    lo = min(accuracy.PRESETS["cvode"])
    assert "numerics.accuracy: 1e-12 is tighter" in msg and f"allowed: {lo:g} .. 0.1" in msg


@pytest.fixture(scope="module")
def reference():
    return dynamics.simulate(scene(N=24, rtol=1e-11, atol=1e-13,
                                  error_estimate=False))


@pytest.mark.parametrize("target", [1e-3, 1e-5])
def test_a_run_meets_its_accuracy_target(reference, target):
    """On a scene that is not the flagship (closer start, other ramp): the history before the
    snap, the snap angle (rad) and the final state are within the target of a converged run,
    and the run's own estimate says so."""
    sim = dynamics.simulate(scene(accuracy=target))
    r, ref = sim.result, reference.result
    N, rtol, _ = accuracy.choose(target)
    # the preset's rtol; N at least the preset's (raised when the initial state's Chebyshev
    # tail exceeds a tenth of the target)
    assert r.rtol == rtol and r.N >= N
    ts = crossing_alpha(ref)[0]
    pre = ref.tau < ts - 10
    err_pre = np.max(np.abs(r.theta_L - ref.theta_L)[pre])
    err_alpha = abs(np.radians(crossing_alpha(r)[1] - crossing_alpha(ref)[1]))
    err_final = abs(r.theta_L[-1] - ref.theta_L[-1])
    assert max(err_pre, err_alpha, err_final) < target
    assert sim.estimates["accuracy"] < target
    assert any("accuracy target" in line and ": met" in line
               for line in dynamics.summary(sim, scene(accuracy=target)))


def test_sharper_shapes_raise_N():
    """P* = 0.1 has a clamp boundary layer the flagship presets do not resolve: N is raised
    until the initial state's Chebyshev tail is a tenth of the target."""
    sc = make_scene({"field.program": [{"tau": 0, "alpha_deg": 90, "pstar": 0.1},
                                       {"tau": 5, "alpha_deg": 90, "pstar": 0.1}],
                     "initial.branch": "B2", "numerics": {"accuracy": 1e-6,
                                                          "error_estimate": False}}, "bl.yaml")
    sim = dynamics.simulate(sc)
    assert sim.result.N > accuracy.choose(1e-6)[0]
    grid = dynamics.BeamGrid(sim.result.N)
    assert dynamics.space_error(sim.result.theta[0], grid) < 1e-7


def _nosnap(**numerics):
    return make_scene({"field.program": [{"tau": 0, "alpha_deg": 90, "pstar": 0.004},
                                         {"tau": 40, "alpha_deg": 150, "pstar": 0.004},
                                         {"tau": 70, "alpha_deg": 100, "pstar": 0.004}],
                       "initial.branch": "B2", "numerics": numerics, "output.every": 0.25},
                      "nosnap.yaml")


@pytest.mark.parametrize("target", [1e-3, 1e-6])
def test_a_run_without_a_snap_is_judged_on_its_whole_history(target):
    """B2 follows a turning field (10x faster than the flagship's) without snapping: there is
    no snap window and the whole history counts. The presets come from the flagship; here
    they meet their targets too (true error measured 1.75e-4 at 1e-3, 2.31e-7 at 1e-6, on
    both kernels), the summary says so, and the estimate is 0.90 and 0.85 of the true error
    (asserted 0.7-1.1: the rtol/10 rerun misses the rerun's own error, a tenth or so)."""
    sc = _nosnap(accuracy=target)
    sim = dynamics.simulate(sc)
    ref = dynamics.simulate(_nosnap(N=32, rtol=1e-11, atol=1e-13,
                                          error_estimate=False))
    e = sim.estimates
    assert not sim.snaps and e["windows"] == 0 and e["snap_measure"] == "none"
    assert e["smooth"] == e["time_max"]
    true = np.max(np.abs(sim.result.theta_L - ref.result.theta_L))
    assert 0.7 * true < e["accuracy"] < 1.1 * true
    assert true < 0.5 * target and e["accuracy"] < 0.5 * target
    text = "\n".join(dynamics.summary(sim, sc))
    assert ": met" in text and "NOT met" not in text


def test_a_snap_at_constant_alpha_falls_back_to_the_pointwise_error():
    """Under a P* ramp (alpha fixed) no angle measures the snap: the estimate uses the
    pointwise difference in its window, which is what the target is then held to. That
    difference is the true one (against a tight run on the same grid) to 3 % (measured
    true/estimate 0.974 on both kernels; asserted 0.8-1.25), and at 6e-2 rad it misses the
    1e-3 target, which the summary says."""
    program = [{"tau": 0, "alpha_deg": 170, "pstar": 0.0024},
               {"tau": 200, "alpha_deg": 170, "pstar": 0.0019},
               {"tau": 300, "alpha_deg": 170, "pstar": 0.0019}]
    sc = make_scene({"field.program": program, "numerics.accuracy": 1e-3, "output.every": 0.25},
                    "pramp.yaml")
    sim = dynamics.simulate(sc)
    e = sim.estimates
    assert len(sim.snaps) == 1 and e["snap_measure"] == "pointwise"
    ref = dynamics.simulate(make_scene(
        {"field.program": program, "output.every": 0.25, "numerics": {
            "N": sim.result.N, "rtol": 1e-10, "atol": 1e-12, "error_estimate": False}},
        "pramp_ref.yaml"))
    tau = sim.result.tau
    window = np.zeros(tau.shape, bool)
    for a, b in dynamics.snap_windows(sim.result, sim.snaps):
        window |= (tau >= a) & (tau <= b)
    true = np.max(np.abs(sim.result.theta_L - ref.result.theta_L)[window])
    assert 0.8 < true / e["snap"] < 1.25
    assert e["accuracy"] == e["snap"] > 1e-3
    assert "NOT met" in "\n".join(dynamics.summary(sim, sc))
