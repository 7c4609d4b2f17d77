"""Programmed magnetization (issue 20) from the scenario file to the figures: the key's checks,
the uniform profile written out, a snap between branches labelled by birth, verify, sweeps over
a segment's keys, the result files and the magnetization drawn along the beam."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import hmdyn
from hmdyn.errors import ScenarioError
from hmdyn.scenario import loads

S_FOLD = """
schema: 1
analysis: branches
beam:
  slenderness: 20.5
  magnetization:
    - {to: 0.5, magnitude: 1, angle_deg: 0}
    - {to: 1.0, magnitude: -1, angle_deg: 0}
field: {alpha_deg: 90, pstar: 0.008}
numerics: {N: 16}
output: {plots: [shapes]}
"""

#: a beam on F1a (born in a fold at P* = 0.00513) whose field weakens through that fold
SNAP = """
schema: 1
analysis: dynamics
beam:
  slenderness: 20.5
  magnetization:
    - {to: 0.5, magnitude: 1, angle_deg: 0}
    - {to: 1.0, magnitude: -1, angle_deg: 0}
field:
  program:
    - {tau: 0, alpha_deg: 90, pstar: 0.008}
    - {tau: 150, alpha_deg: 90, pstar: 0.004}
    - {tau: 230, alpha_deg: 90, pstar: 0.004}
initial: {branch: F1a}
numerics: {N: 16, rtol: 1.0e-7, atol: 1.0e-9, error_estimate: false}
output: {every: 0.5, gif: {enabled: false}}
"""


def _with_magnetization(text, lines):
    return text.replace("""  magnetization:
    - {to: 0.5, magnitude: 1, angle_deg: 0}
    - {to: 1.0, magnitude: -1, angle_deg: 0}
""", "  magnetization:\n" + "".join(f"    - {x}\n" for x in lines) if lines else "")


@pytest.mark.parametrize("lines, where, says", [
    (["{to: 0.6}", "{to: 0.4}"], "beam.magnetization[1].to", "0.6 < to <= 1"),
    (["{to: 0.5}"], "beam.magnetization[0].to", "must end at the tip"),
    (["{to: 1, magnitude: .nan}"], "beam.magnetization[0].magnitude", "not a finite number"),
    (["{to: 1, angle_deg: [0, 90, 180]}"], "beam.magnetization[0].angle_deg", "[start, end]"),
    (["{to: 1, angel_deg: 30}"], "beam.magnetization[0].angel_deg", "did you mean angle_deg"),
    (["{magnitude: 2}"], "beam.magnetization[0]", "missing key to"),
    (["0.5"], "beam.magnetization[0]", "must be a mapping"),
])
def test_a_bad_profile_is_refused_in_one_line(lines, where, says):
    with pytest.raises(ScenarioError) as info:
        loads(_with_magnetization(S_FOLD, lines), "m.yaml")
    msg = str(info.value)
    assert msg.startswith(f"m.yaml: {where}: ") and says in msg and "\n" not in msg


def test_labels_and_analyses_of_the_uniform_beam_are_refused():
    """A programmed beam's branches are named by birth, and the analyses that follow the
    uniform beam's own branches refuse it, before any work."""
    with pytest.raises(ScenarioError, match=r"initial\.branch: B3 is not a label of this beam"):
        loads(SNAP.replace("initial: {branch: F1a}", "initial: {branch: B3}"), "m.yaml")
    with pytest.raises(ScenarioError, match=r"branches: F1a is not a label of this beam"):
        loads("analysis: branches\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 90, pstar: "
              "0.01}\nbranches: [F1a]\n", "u.yaml")
    fold = S_FOLD.replace("analysis: branches", "analysis: fold_locus").replace(
        "field: {alpha_deg: 90, pstar: 0.008}", "field: {alpha_deg: 170}").replace(
        "output: {plots: [shapes]}", "")
    with pytest.raises(ScenarioError, match=r"beam\.magnetization: analysis fold_locus follows"):
        loads(fold, "f.yaml")


def _arrays(tree, path=""):
    out = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(_arrays(v, f"{path}/{k}"))
        elif k != "@attrs" and isinstance(v, np.ndarray) and v.dtype.kind == "f":
            out[f"{path}/{k}"] = v
    return out


def test_the_uniform_profile_written_out_gives_the_default_results_bit_for_bit():
    """``magnetization: [{to: 1, magnitude: 1, angle_deg: 0}]`` (and the same split in two) is
    the paper's beam: its diagram and its dynamics are the default's to the last bit."""
    base = ("analysis: branches\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 150, pstar: "
            "0.004}\nnumerics: {N: 24}\n")
    # two consecutive equal segments are merged: this is the one-segment profile, m = 1, phi = 0
    written = [base.replace("beam: {slenderness: 20.5}", "beam: {slenderness: 20.5, "
                            "magnetization: [{to: 0.4}, {to: 1, angle_deg: [0, 0]}]}")]
    ref = _arrays(hmdyn.run(loads(base, "u.yaml")).tree)
    for text in written:
        got = _arrays(hmdyn.run(loads(text, "w.yaml")).tree)
        assert got.keys() == ref.keys() and "/grid/zeta" not in got
        assert all(np.array_equal(got[k], ref[k]) for k in ref)
    # the dynamics: the two files' beams integrated from the same state (the scenario's beam
    # is what every analysis builds its model from)
    from hmdyn.dynamics.field import FieldProgram
    from hmdyn.dynamics.integrate import integrate
    from hmdyn.model.beam_model import BeamModel
    from hmdyn.model.cheb import grid_for

    runs = []
    for text in (base, written[0]):
        beam = loads(text, "d.yaml").beam
        m = BeamModel(beam, grid_for(beam, 12))
        z = m.grid.interior(m.grid.zeta)
        runs.append(integrate(m, FieldProgram.constant(150.0, 0.004), 0.3 * np.sin(np.pi * z / 2),
                              tau_end=10.0, every=0.5))
    assert runs[0].n_steps == runs[1].n_steps and np.array_equal(runs[0].theta, runs[1].theta)


def test_a_programmed_beam_snaps_when_its_branch_ends_in_a_fold(tmp_path):
    """The opposite-halves beam on F1a, its field weakening through the fold F1a is born in: it
    snaps onto R after the fold, where F1a no longer exists; the track of F1a along the program
    ends at that fold, which is the fold of the independent shooting of
    tests/magnetization_reference.py (theta'(1) = 0 and its Jacobi field's y'(1) = 0, solved
    in (theta'(0), P*) by fsolve: 0.00512853666; the track's measured 5.0e-12 relative from
    it, held to 1e-10; a value of hmdyn's own output stood here); the file carries the profile
    and the grid (a joint twice); the summary names the profile."""
    from magnetization_reference import shoot_full
    from scipy.optimize import fsolve

    sc = loads(SNAP, str(tmp_path / "snap.yaml"))
    r = hmdyn.run(sc, tmp_path)
    (s,) = r.snaps
    assert (s["branch_from"], s["branch_to"]) == ("F1a", "R")
    fold = r.tree["static"]["F1a"]["@attrs"]["fold_pstar"]
    S = 12 * 20.5**2

    def fold_system(v):  # the shot's free-end condition and its derivative in theta'(0)
        x = shoot_full(v[0], S * v[1] / 3, np.pi / 2, [(0.5, 1.0, 0, 0), (1.0, -1.0, 0, 0)],
                       1.0 / S, 600)
        return [x[1][0], x[3][0]]

    (_, want), _, ok, msg = fsolve(fold_system, [5.3, 0.0052], xtol=1e-13, full_output=True)
    assert ok == 1, msg
    assert fold == pytest.approx(want, rel=1e-10)
    # the snap lags the fold (measured 0.005071: the field weakens by 2.7e-5 per tau)
    assert 0.004 < s["pstar"] < fold
    z = r.tree["grid"]["zeta"]
    assert z.size == 34 and np.count_nonzero(np.diff(z) == 0) == 1 and z[17] == 0.5
    mag = r.tree["magnetization"]
    assert list(mag["to"]) == [0.5, 1.0] and list(mag["magnitude"]) == [1.0, -1.0]
    assert r.tree["events"]["final"]["@attrs"]["branch"] == "R"
    assert (tmp_path / "snap_tip.png").exists()


def test_verify_confirms_the_stability_of_a_programmed_beam():
    """Perturbed and integrated, every sampled equilibrium of the opposite-halves beam behaves
    as its second variation says (returns where stable, departs where not)."""
    text = S_FOLD.replace("analysis: branches", "analysis: verify").replace(
        "output: {plots: [shapes]}", "verify: {samples: 1}")
    r = hmdyn.run(loads(text, "v.yaml"))
    v = r.tree["verify"]
    assert set(v["branch"]) == {"R", "F1a", "F1b"}
    assert np.all(v["agree"] == 1)
    assert {b: p for b, p in zip(v["branch"], v["perturbation"], strict=True)}["F1b"] == "departs"


def test_a_sweep_over_a_segments_key():
    """``beam.magnetization[1].angle_deg`` is a sweep key: each cell's beam carries its value."""
    from hmdyn.sweep.spec import loads_sweep

    text = ("schema: 1\nanalysis: sweep\nbase:\n" + "".join(
        f"  {line}\n" for line in SNAP.strip().splitlines() if not line.startswith("schema"))
        + "sweep:\n  grid:\n    beam.magnetization[1].angle_deg: [0, [0, 90]]\n")
    sw = loads_sweep(text, "sw.yaml")
    phis = [loads(c.text, c.source).beam.magnetization.segments[1].angle_deg for c in sw.cells]
    assert phis == [(0.0, 0.0), (0.0, 90.0)]


def test_the_shapes_figure_draws_the_magnetization_along_the_beam(tmp_path):
    """Each arrow along a drawn shape points at theta + phi (against it where m < 0),
    theta read off the shape's own nodes: at the straight beam (P = 0) the arrows are the
    profile itself, +x on the clamp half and -x (m = -1) on the tip half."""
    from hmdyn.results.beamart import arrows_of

    r = hmdyn.run(loads(S_FOLD, str(tmp_path / "s.yaml")), tmp_path)
    assert (tmp_path / "s_shapes.png").stat().st_size > 10_000
    tree = r.tree
    arrows = arrows_of(tree)
    R = tree["branches"]["R"]
    z = tree["grid"]["zeta"]
    for k in (0, len(R["P"]) - 1):
        X, Y, U, V = arrows.at(R["theta"][k], R["x"][k], R["y"][k])
        # theta at the arrows by a cubic spline through each half's own nodes (not hmdyn's
        # barycentric interpolation)
        half = [slice(0, z.size // 2), slice(z.size // 2, z.size)]
        theta = np.where(arrows.zeta < 0.5, *(CubicSpline(z[h], R["theta"][k][h])(arrows.zeta)
                                               for h in half))
        sign = np.where(arrows.zeta < 0.5, 0.0, np.pi)
        d = np.angle(np.exp(1j * (np.arctan2(V, U) - theta - sign)))
        # measured 2.8e-7 rad at the largest P* (the spline's error at 17 nodes a half)
        assert np.max(np.abs(d)) < 1e-4
        if k == 0:
            assert np.allclose(V, 0.0) and np.all((U > 0) == (arrows.zeta < 0.5))


@pytest.mark.slow
@pytest.mark.parametrize("name, files", [
    ("magnetization_s_fold", ("_theta_L.png", "_shapes.png")),
    ("magnetization_loop", ("_theta_L.png", "_shapes.png")),
    ("magnetization_loop_ramp", ("_tip.png", "_tip_path.png", ".gif")),
])
def test_the_shipped_designs_run_and_draw_their_figures(tmp_path, name, files):
    """``hmdyn run NAME.yaml`` of each shipped design (the shipped file, found by name) writes
    its result and figures; the S beam's branch from rest turns both ways (up over the clamp
    half, down over the tip half), the loop's tip turns by more than 3.5 rad clockwise."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "hmdyn", "run", f"{name}.yaml", "-o",
                        str(tmp_path), "-q"], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for f in files:
        assert (tmp_path / f"{name}{f}").stat().st_size > 10_000, f
    res = hmdyn.open(tmp_path / f"{name}.h5")
    if name == "magnetization_s_fold":
        th = res.tree["branches"]["R"]["theta"][-1]
        assert th.max() > 1.0 and th[-1] < -1.0  # measured +1.14 and -1.52 rad at P* = 0.04
    elif name == "magnetization_loop":
        assert res.tree["branches"]["R"]["theta_L"][-1] < -3.5  # measured -4.08 at P* = 0.06
    else:
        assert res.theta_L[-1] < -3.5 and not res.snaps  # measured -4.08, no snap


def test_the_documented_segment_limit_holds_at_its_edge():
    """docs/scenarios.md: at most 32 segments. 32 equal segments of alternating sign are
    read (and kept as 32: neighbours differ), 33 are refused in one line naming the count."""
    def profile(n):
        return [f"{{to: {k / n!r}, magnitude: {(-1) ** k}}}" for k in range(1, n + 1)]

    sc = loads(_with_magnetization(S_FOLD, profile(32)), "m.yaml")
    assert len(sc.beam.magnetization.segments) == 32
    with pytest.raises(ScenarioError, match=r"^m\.yaml: beam\.magnetization: a list of 33 "
                                            r"segments \(allowed: at most 32\)$"):
        loads(_with_magnetization(S_FOLD, profile(33)), "m.yaml")
