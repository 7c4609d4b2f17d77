"""Stability verified by perturbation against the second variation and the linearised dynamics."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from hmdyn import stability  # noqa: E402

FIELDS = [(180.0, 0.004), (170.0, 0.004), (180.0, 0.016)]  # before/after the 2nd bifurcation


@pytest.fixture(scope="module", params=FIELDS, ids=lambda f: f"alpha{f[0]:g}_pstar{f[1]:g}")
def verdicts(request, paper_beam):
    a, p = request.param
    return a, p, stability.verify_field(paper_beam, a, p)


def test_perturbation_agrees_with_second_variation(verdicts):
    a, p, rows = verdicts
    assert len(rows) == (5 if p > 0.0133 else 3)
    for v in rows:
        assert not v.marginal
        assert v.hessian_stable == (v.predicted_rate < 0) == (v.perturbation == "returns"), v
        if v.perturbation == "departs":  # an unstable equilibrium ends on a stable branch
            assert v.ends_on in {w.branch for w in rows if w.hessian_stable}


def test_growth_rate_matches_linearisation(verdicts):
    for v in verdicts[2]:
        if v.perturbation == "departs":
            assert v.rate == pytest.approx(v.predicted_rate, rel=0.05)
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
    assert b1["ends_on"] in ("B2", "B3")
    assert set(b1) == {"branch", "theta_L", "min_eig", "hessian_stable", "perturbation", "rate",
                       "predicted_rate", "ends_on"}
    assert np.isfinite(b1["rate"])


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
