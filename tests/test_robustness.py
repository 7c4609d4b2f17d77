"""Branch diagrams at the near-degenerate inputs (issue 9): within 1e-2 deg of 0 and 180 deg
(both sides of 180), P* windows ending within 1 % of a fold or pitchfork, N at the smallest that
resolves. Each case is run at nearby inputs too (the angle moved by 1 % of its distance to the
symmetric angle, the window by 1 %, N by 4, half and twice the continuation step): every one
must come out complete and labelled by what the branches are, judged by the paper's shooting
(tests/shooting_check.py), not by a list of label names. Each of these was traced on both
OpenBLAS kernels (SkylakeX and Haswell), so a refusal would be a regression, not an outcome.

The default run takes a few variants per case (every kind of variant at least twice); the whole
grid is ``-m slow``.
"""

import itertools

import numpy as np
import pytest
from shooting_check import assert_complete, assert_physical_labels, shooting_equilibria

from hmdyn import statics
from hmdyn.model.physics import Beam, pstar_to_P, slenderness_to_S
from hmdyn.statics import continuation, shooting

BEAM = Beam(slenderness_to_S(20.5))
#: Eq. 26, n = 1 and 3 (the folds near 180 deg are within 1e-3 of them for tilts <= 1e-3 deg)
PF1, PF3 = statics.pitchfork_pstar(1, BEAM), statics.pitchfork_pstar(3, BEAM)

#: (name, alpha_deg, pstar_max, N). N = 20 is the smallest that resolves P* <= 0.004 (Chebyshev
#: tail 1.2e-10; 1.8e-8 at N = 16), N = 28 for P* <= 0.02 (2.6e-8)
CASES = [
    ("0.01 deg below 180", 179.99, 0.004, 20),
    ("1e-5 deg below 180", 180.0 - 1e-5, 0.004, 20),
    ("1e-8 rad below 180", 180.0 - np.degrees(1e-8), 0.004, 20),
    ("0.001 deg above 180", 180.001, 0.004, 20),
    ("window 1 % above the first fold", 179.999, 1.01 * PF1, 20),
    ("window 1 % below the first fold", 179.999, 0.99 * PF1, 20),
    ("above the second pitchfork", 179.999, 0.02, 28),
    ("window 1 % above the second fold, above 180", 180.0001, 1.01 * PF3, 28),
    ("0.01 deg above 0", 0.01, 0.02, 20),
    ("1e-5 deg above 0", 1e-5, 0.004, 20),
]
VARIANTS = ["base", "angle -1%", "angle +1%", "window -1%", "window +1%", "N-4", "N+4",
            "half step", "double step"]


def _inputs(case, variant):
    _, a, pmax, N = case
    sym = 180.0 if a > 90.0 else 0.0
    ppb = 120  # points_per_branch: the largest step is 3 / ppb, the first a quarter of it
    if variant.startswith("angle"):
        a = sym + (a - sym) * (0.99 if "-" in variant else 1.01)
    elif variant.startswith("window"):
        pmax *= 0.99 if "-" in variant else 1.01
    elif variant.startswith("N"):
        N += 4 if "+" in variant else -4
    elif variant == "half step":
        ppb = 240
    elif variant == "double step":
        ppb = 60
    return a, pmax, N, ppb


def _check(case, variant):
    a, pmax, N, ppb = _inputs(case, variant)
    d = statics.branch_diagram(BEAM, a, pmax, N=N, points_per_branch=ppb)
    ends = assert_complete(d)
    assert_physical_labels(d, ends, first_fold_only=pmax < PF3)
    if pmax > PF3 and abs(a - 180.0) < 1.0:
        # above the second pitchfork near 180 deg: B5 is the near-straight one, unstable twice
        x, n = ends["B5"]
        assert n == 2 and abs(x) < 1e-2


#: the default selection: base and two variants per case, rotating through the variants
DEFAULT = [(c, v) for i, c in enumerate(CASES)
           for v in ("base", VARIANTS[1 + (2 * i) % 8], VARIANTS[1 + (2 * i + 1) % 8])]


@pytest.mark.parametrize("case, variant", DEFAULT, ids=[f"{c[0]}-{v}" for c, v in DEFAULT])
def test_near_degenerate_diagram_is_complete(case, variant):
    _check(case, variant)


@pytest.mark.slow
@pytest.mark.parametrize("case, variant", list(itertools.product(CASES, VARIANTS)),
                         ids=[f"{c[0]}-{v}" for c, v in itertools.product(CASES, VARIANTS)])
def test_near_degenerate_diagram_is_complete_everywhere(case, variant):
    _check(case, variant)


def test_default_selection_covers_every_variant_twice():
    counts = {v: sum(1 for _, w in DEFAULT if w == v) for v in VARIANTS}
    assert min(counts.values()) >= 2, counts


def test_b1_as_initial_state_is_the_near_straight_unstable_equilibrium():
    """``initial: {branch: B1}`` (dynamics) takes statics.equilibrium: at 0.001 deg below 180
    it is the near-straight equilibrium shooting finds there (theta_L -4.0e-5), unstable, not
    B2 (+2.509) as before issue 9."""
    th = statics.equilibrium(BEAM, 179.999, 0.004, "B1")
    P, a = pstar_to_P(0.004, BEAM.S), np.radians(179.999)
    s = shooting.all_equilibria(P, a, BEAM)
    thl = shooting.shoot(s, P, a, BEAM).theta[-1]
    k = int(np.argmin(np.abs(thl - th[-1])))
    assert abs(thl[k] - th[-1]) < 1e-9  # N = 40 resolves P* = 0.004 to ~1e-12
    assert shooting.morse_index(s[k], P, a, BEAM)[0] == 1 and abs(th[-1]) < 1e-3


def test_a_step_that_jumps_across_the_sharp_pitchfork_is_retried():
    """From the stable B3 end at 0.001 deg below 180 the curve goes down to the fold and back
    up as the unstable B1. With a coarse step (0.1) one step lands on the other stable arm
    (B2) across the imperfect pitchfork: converged, but dP/ds flips with no change of
    stability. The step is retried smaller and the curve ends where shooting puts B1."""
    sys_ = statics.Collocation(BEAM, statics.BeamGrid(40), alpha=np.radians(179.999),
                               lam_scale=pstar_to_P(0.004, BEAM.S))
    P = pstar_to_P(0.004, BEAM.S)
    s = shooting.all_equilibria(P, sys_.alpha, BEAM)
    thl = shooting.shoot(s, P, sys_.alpha, BEAM).theta[-1]
    u3 = statics._seed_from_shot(sys_, s[0], P)  # the lowest theta_L: B3
    c = continuation.trace(sys_, u3, P, (np.zeros(sys_.n), -1.0), lam_min=0.0, lam_max=P,
                           h0=0.1, h_max=0.1, generic=True)
    end = c.points[-1]
    assert c.exit == "lam_max" and end.n_neg == 1
    assert abs(sys_.grid.E[-1] @ end.u - thl[1]) < 1e-9
    assert [cp["kind"] for cp in c.critical] == ["fold"]


def test_a_fold_that_cannot_be_located_stops_the_trace(monkeypatch):
    """A fold-location failure is not swallowed: where it persists to the smallest step the
    trace stops with a ContinuationError naming where."""
    def fail(*args, **kwargs):
        raise continuation.ContinuationError("fold system Newton did not converge")

    monkeypatch.setattr(continuation, "locate_critical", fail)
    sys_ = statics.Collocation(BEAM, statics.BeamGrid(20), alpha=np.radians(170.0),
                               lam_scale=pstar_to_P(0.004, BEAM.S))
    P = pstar_to_P(0.004, BEAM.S)
    s = shooting.all_equilibria(P, sys_.alpha, BEAM)
    u3 = statics._seed_from_shot(sys_, s[0], P)
    with pytest.raises(continuation.ContinuationError, match="fold system Newton") as info:
        continuation.trace(sys_, u3, P, (np.zeros(sys_.n), -1.0), lam_min=0.0, lam_max=P,
                           h_max=0.05, h_min=1e-3, generic=True)
    assert "\n" not in str(info.value) and "lam=" in str(info.value)


def test_shooting_morse_index_matches_the_closed_form_at_180():
    """The straight beam at 180 deg is unstable once between the pitchforks of Eq. 26 (n = 1,
    3) and twice above the second: the focal-point count of the Jacobi field gives exactly
    that (its own check, independent of the collocation)."""
    for pstar, want in ((0.5 * PF1, 0), (0.5 * (PF1 + PF3), 1), (1.2 * PF3, 2)):
        P = pstar_to_P(pstar, BEAM.S)
        assert shooting.morse_index(0.0, P, np.pi, BEAM)[0] == want


@pytest.mark.parametrize("alpha_deg", [179.999, 180.001])
def test_verify_lists_the_three_equilibria_near_180(alpha_deg):
    """The issue's check: ``hmdyn verify`` 0.001 deg either side of 180 (P* = 0.004, L/h =
    20.5) lists three equilibria, where shooting puts them, with the Hessian and perturbation
    verdicts of their stability: B1 near-straight and unstable (it departs), B2 and B3 stable
    (they return), B2 on the side the field is tilted to."""
    import json
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "hmdyn", "verify", "--alpha", str(alpha_deg),
                        "--pstar", "0.004", "--slenderness", "20.5", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = {e["branch"]: e for e in json.loads(r.stdout)["equilibria"]}
    assert sorted(rows) == ["B1", "B2", "B3"]
    thl, index = shooting_equilibria(BEAM, alpha_deg, 0.004)
    side = np.sign(180.0 - alpha_deg)
    for lab, e in rows.items():
        k = int(np.argmin(np.abs(thl - e["theta_L"])))
        # the rows are on the dynamics grid, N = 16: 8.2e-9 from shooting measured (tail 2e-8)
        assert abs(thl[k] - e["theta_L"]) < 1e-7
        stable = index[k] == 0
        assert e["hessian_stable"] == stable and (e["perturbation"] == "returns") == stable
        assert stable == (lab != "B1")
    assert abs(rows["B1"]["theta_L"]) < 1e-3 and np.sign(rows["B2"]["theta_L"]) == side
