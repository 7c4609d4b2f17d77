"""Stability verified by perturbation against the second variation and the linearised dynamics."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from hmdyn.dynamics import perturbation as stability  # noqa: E402
from hmdyn.model.physics import Beam, slenderness_to_S  # noqa: E402

FIELDS = [(180.0, 0.004), (170.0, 0.004), (180.0, 0.016)]  # before/after the 2nd bifurcation


@pytest.fixture(scope="module", params=FIELDS, ids=lambda f: f"alpha{f[0]:g}_pstar{f[1]:g}")
def verdicts(request, paper_beam):
    a, p = request.param
    return a, p, stability.verify_field(paper_beam, a, p)


def test_perturbation_agrees_with_second_variation(verdicts, paper_beam):
    """Perturbation, linearisation and second variation agree on every equilibrium. Every
    departing run ends on a stable branch; from the straight beam at 180 deg the run along
    mode 1 (signed so that its tip angle is positive) ends on B2, the branch with theta_L > 0,
    which is where the mirror symmetry theta -> -theta and the sign of the perturbation put
    it. (Before the sign was fixed, LAPACK's eigenvector sign decided, and the SkylakeX and
    Haswell kernels disagreed.) A departing run's final distance is the distance between the
    two equilibria (the statics' own Newton solutions at the run's N = 16): measured 1.2e-9
    rad at most (the ringing left at the run's end), held to 1e-7."""
    from hmdyn import statics

    a, p, rows = verdicts
    known = dict(statics.equilibria(paper_beam, a, p, N=16))
    assert len(rows) == (5 if p > 0.0133 else 3)
    stable = {w.branch for w in rows if w.hessian_stable}
    assert stable == {"B2", "B3"}
    for v in rows:
        assert not v.marginal
        assert v.hessian_stable == (v.predicted_rate < 0) == (v.perturbation == "returns"), v
        for name, verdict, _, ends_on, dist in v.trials:
            if verdict == "departs":
                assert ends_on in stable, (v.branch, name, ends_on)
                far = np.max(np.abs(known[ends_on] - known[v.branch]))
                assert dist == pytest.approx(far, abs=1e-7), (v.branch, name)
        if v.branch == "B1" and a == 180.0:
            assert dict((t[0], t[3]) for t in v.trials)["mode1"] == "B2"


def test_growth_rate_matches_linearisation(verdicts):
    """Measured growth rates against the rightmost eigenvalue of the linearised damped
    dynamics: within 2 % where one mode is unstable (measured 0.05-1.2 %, the same on the
    SkylakeX and Haswell kernels), 10 % for B1 at 180 deg past the second pitchfork, where
    two modes grow and the short fit window mixes them (measured +4.9 %, against a 5 % bound
    before: too close); decay rates within 10 % (measured 0.2-3.3 %)."""
    a, p, rows = verdicts
    for v in rows:
        if v.perturbation == "departs":
            two_unstable = (a, p, v.branch) == (180.0, 0.016, "B1")
            assert v.rate == pytest.approx(v.predicted_rate, rel=0.10 if two_unstable else 0.02)
        else:
            assert v.rate == pytest.approx(v.predicted_rate, rel=0.10)


def test_stable_equilibria_return_to_1e8(verdicts):
    for v in verdicts[2]:
        if v.hessian_stable:
            assert all(t[1] == "returns" and t[4] < 1e-8 for t in v.trials), v.trials


def test_verify_json_cli():
    r = subprocess.run([sys.executable, "-m", "hmdyn", "verify", "--alpha", "180", "--pstar",
                        "0.004", "--slenderness", "20.5", "--json"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {e["branch"] for e in d["equilibria"]} == {"B1", "B2", "B3"}
    b1 = next(e for e in d["equilibria"] if e["branch"] == "B1")
    assert b1["perturbation"] == "departs" and not b1["hessian_stable"]
    # the JSON reports the verdict of the library (stability.verify_field)
    ref = next(v for v in stability.verify_field(Beam(slenderness_to_S(20.5)), 180.0, 0.004)
               if v.branch == "B1")
    assert b1["ends_on"] == ref.ends_on and b1["rate"] == pytest.approx(ref.rate, rel=1e-9)
    assert set(b1) == {"branch", "theta_L", "min_eig", "hessian_stable", "perturbation", "rate",
                       "predicted_rate", "ends_on"}
    # the growth rate measured on the perturbed run against the unstable eigenvalue of the
    # linearised dynamics (two methods): measured 5.0e-4 relative (4.2065 and 4.2086; the
    # perturbation's nonlinear part over the fit window); it only had to be finite before
    assert b1["rate"] == pytest.approx(b1["predicted_rate"], rel=2e-3)


def test_verify_scenario_writes_table_and_figure(tmp_path):
    import h5py

    from hmdyn.orchestrator import run
    from hmdyn.scenario import loads

    sc = loads("analysis: verify\nbeam: {slenderness: 20.5}\n"
               "field: {alpha_deg: 180, pstar: 0.004}\nverify: {samples: 1}\n",
               str(tmp_path / "v.yaml"))
    out = run(sc, tmp_path)
    assert [p.name for p in out.figures] == ["v_verified.png"]
    assert any("disagreements: 0 of 3" in line for line in out.summary)
    with h5py.File(out.h5) as f:
        g = f["verify"]
        assert sorted(g["branch"].asstr()) == ["B1", "B2", "B3"]
        assert np.all(g["agree"][:] == 1) and g.attrs["margin"] == stability.MARGIN
        for k in ("alpha_deg", "pstar", "theta_L", "min_eig", "hessian_stable",
                  "predicted_rate", "perturbation", "rate", "ends_on", "marginal"):
            assert g[k].shape == (3,)
        assert set(f["branches"]) == {"B1", "B2", "B3"}



def test_predicted_rate_of_the_overdamped_unloaded_beam(paper_beam):
    """inertia = "none" at P = 0, theta = 0: ``(c - eta d2) x' = d2 x`` with the clamped-free
    modes sin((2k + 1) pi zeta / 2), d2 -> -mu; the slowest, mu = (pi/2)^2, decays at
    -mu / (c + eta mu). N = 16 resolves mu to ~1e-12; rel 1e-9 is that with margin. (The
    first-order case of the damped linearisation: M = 0, eigenvalues of -C^-1 K.)"""
    from hmdyn.model.beam_model import BeamModel
    from hmdyn.model.cheb import BeamGrid

    c, eta = 3.0, 0.01
    m = BeamModel(paper_beam, BeamGrid(16), inertia="none", c_visc=c, eta=eta)
    mu = (np.pi / 2) ** 2
    rate = stability.predicted_rate(m, np.zeros(m.n), 0.0, 0.0)
    assert rate == pytest.approx(-mu / (c + eta * mu), rel=1e-9)


def test_perturbation_shapes_are_the_modes_of_the_second_variation():
    """The straight beam at 180 deg (P below the first pitchfork): the second variation is
    -d^2/dzeta^2 - (P - P^2/S) with theta(0) = theta'(1) = 0, whose lowest modes are
    sin(pi zeta / 2) and sin(3 pi zeta / 2) (closed form); perturbation_shapes returns them
    scaled to a unit largest value with the tip positive (measured 8e-15 from the closed
    forms at N = 24). On bent equilibria, whose modes peak inside the beam with the other
    sign (B4's second mode at 170 deg: -1 inside, +0.95 at the tip), the tip is still the
    positive one (the sign decides which way an unstable perturbation ends)."""
    from hmdyn import statics
    from hmdyn.dynamics.perturbation import perturbation_shapes

    b, g = Beam(5043.0), statics.BeamGrid(24)
    z = g.zeta
    sh = dict(perturbation_shapes(statics.Collocation(b, g, alpha=np.pi), np.zeros(23),
                                  b.P(0.001)))
    np.testing.assert_allclose(g.full(sh["mode1"]), np.sin(np.pi * z / 2), atol=1e-12)
    np.testing.assert_allclose(g.full(sh["mode2"]), -np.sin(3 * np.pi * z / 2), atol=1e-12)
    for lab, a, ps in (("B3", 170.0, 0.004), ("B4", 170.0, 0.02), ("B5", 170.0, 0.02)):
        th = statics.equilibrium(b, a, ps, lab, N=24)
        sys_ = statics.Collocation(b, g, alpha=np.radians(a))
        for name, v in perturbation_shapes(sys_, th[1:-1], b.P(ps)):
            f = g.full(v)
            assert f[-1] > 0 and np.max(np.abs(f)) == pytest.approx(1.0, abs=1e-15), (lab, name)


def test_verify_diagram_samples_each_branch_evenly_in_its_span(paper_beam, monkeypatch):
    """verify_diagram verifies each branch at ``samples`` points evenly in P* over 5-95 % of
    its span (docs/scenarios.md: verify.samples, default 3), each the traced point nearest
    its target, so within half the largest spacing of the branch's points from it. At 180 deg
    up to P* = 0.006: B1 from 0, B2 and B3 from the pitchfork at P* = 0.00147 (shooting-
    checked by verify_diagram against the equilibria of each field). verify_equilibrium is
    replaced by a recorder: the perturbation runs are tested above."""
    from hmdyn.statics import branch_diagram

    d = branch_diagram(paper_beam, 180.0, 0.006)
    calls = []
    monkeypatch.setattr(stability, "verify_equilibrium",
                        lambda model, lab, th, a, p, **kw: calls.append((lab, p)) or lab)
    stability.verify_diagram(d)
    assert [c[0] for c in calls] == [lab for lab in d.labels() for _ in range(3)]
    for lab in d.labels():
        ps = np.sort(d.branches[lab].pstar)
        half = 0.5 * np.max(np.diff(ps))
        got = [p for k, p in calls if k == lab]
        for f, p in zip((0.05, 0.5, 0.95), got, strict=True):
            assert abs(p - (ps[0] + f * (ps[-1] - ps[0]))) <= half, (lab, f, p)
