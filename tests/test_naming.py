"""Naming a state without a diagram, and the continuation's compiled steps (issue 18).

The reference for every name is the branch diagram at the state's own field
(:func:`hmdyn.statics.closest_branch`, which traces all branches and checks them against
shooting); the reference for the compiled corrector, tangent and Newton is the numpy form of the
same steps (the system with its compiled path switched off), compared to the last bit.
"""

import copy

import numpy as np
import pytest

from hmdyn import statics
from hmdyn.model.cheb import grid_for
from hmdyn.model.physics import pstar_to_P
from hmdyn.statics import continuation


def _numpy_only(system):
    """The same system with its compiled steps switched off (the numpy forms)."""
    s = copy.copy(system)
    s.__dict__["compiled"] = None
    return s


#: fields where the diagram has B2 and other branches, either side of 180 deg and near 0
SCENES = [(30.0, 0.01), (90.0, 0.0119), (170.0, 0.0119), (175.0, 0.02), (300.0, 0.015)]


@pytest.mark.parametrize("alpha_deg, pstar", SCENES)
def test_rest_connected_names_as_the_diagram(paper_beam, alpha_deg, pstar):
    """Every equilibrium of the diagram at (alpha, P*), and a state 2e-3 rad off it: the name
    without a diagram (statics.name_state) is the diagram's (closest_branch) and the distance
    agrees to the Newton solves' convergence (measured at most 1.2e-13: the same equilibrium
    solved from two guesses, each to a relative step of 1e-12; held to 1e-12); the branches
    other than B2 are left to the diagram (rest_connected None: they are born in folds, and
    continuation from them meets a fold before P* = 0). At 90, 170 and 300 deg there are three
    equilibria (B1, B2, B3), at 175 deg, P* = 0.02 five, so a wrong "B2" would fail here."""
    cache = statics.DiagramCache()  # the reference's diagram, computed once
    eqs = statics.equilibria(paper_beam, alpha_deg, pstar, cache=cache)
    assert any(lab == "B2" for lab, _ in eqs)
    grid = grid_for(paper_beam, statics.DEFAULT_N)
    bump = 2e-3 * np.sin(0.5 * np.pi * grid.zeta)
    seen = set()
    for lab, th in eqs:
        for state in (th, th + bump):
            want = statics.closest_branch(paper_beam, alpha_deg, pstar, state, cache=cache)
            d = statics.rest_connected(paper_beam, alpha_deg, pstar, state)
            got = statics.name_state(paper_beam, alpha_deg, pstar, state, cache=cache)
            assert got[0] == want[0] == lab
            assert got[1] == pytest.approx(want[1], abs=1e-12)
            assert (d is not None) == (lab == "B2")
            seen.add(lab)
    if (alpha_deg, pstar) in ((175.0, 0.02), (300.0, 0.015)):
        assert len(seen) >= 3


def test_rest_connected_leaves_symmetric_fields_and_distant_states_to_the_diagram(paper_beam):
    """At 180 deg the straight beam is B1 and B2 is born in a pitchfork: no name without the
    diagram (None). A state far from its equilibrium is not provably nearest to it: at
    120 deg, P* = 0.004 every other equilibrium lies at least 2.1 rad from B2 by the bound
    (rest_connected's rho, measured 2.10), so a state 0.4 rad off B2 is named and one 0.6 rad
    off (4 x 0.6 > 2.1) is left to the diagram (which names it B2, the only branch there)."""
    eqs = dict(statics.equilibria(paper_beam, 180.0, 0.004))
    assert statics.rest_connected(paper_beam, 180.0, 0.004, eqs["B2"]) is None
    b2 = dict(statics.equilibria(paper_beam, 120.0, 0.004))["B2"]
    grid = grid_for(paper_beam, statics.DEFAULT_N)
    assert statics.rest_connected(paper_beam, 120.0, 0.004, b2) is not None
    shape = np.sin(0.5 * np.pi * grid.zeta)
    assert statics.rest_connected(paper_beam, 120.0, 0.004, b2 + 0.4 * shape) is not None
    assert statics.rest_connected(paper_beam, 120.0, 0.004, b2 + 0.6 * shape) is None
    assert statics.name_state(paper_beam, 120.0, 0.004, b2 + 0.6 * shape)[0] == "B2"


def test_parity_is_the_sign_of_the_unstable_count(paper_beam, diagram170):
    """continuation.parity against the eigenvalues (continuation.stability) at every point of
    the 170-deg diagram's branches but their folds (where the determinant vanishes):
    its parity equals that of the count of negative eigenvalues (B1, B4, B5 carry 1-2)."""
    sys_ = statics.Collocation(paper_beam, grid_for(paper_beam, diagram170.N),
                               alpha=np.radians(170.0), param="P")
    counts = set()
    for b in diagram170.branches.values():
        for k in range(0, len(b.P), 7):
            u = sys_.grid.interior(b.theta[k])
            me, nn = continuation.stability(sys_, u, b.P[k])
            if np.min(np.abs(np.linalg.eigvals(sys_.G_u(u, b.P[k])))) < 1e-6:
                continue  # a fold point: one eigenvalue is zero to round-off
            assert continuation.parity(sys_, u, b.P[k])[1] == nn % 2
            counts.add(nn)
    assert {0, 1, 2} <= counts


@pytest.mark.parametrize("N", [16, 40])
def test_compiled_steps_equal_the_numpy_steps(paper_beam, N):
    """The compiled corrector, tangent and fixed-lam Newton (model.statics_kernels) give the
    numpy steps' numbers to the last bit (the same operations, BLAS and LAPACK routines) for
    the three parametrisations: P at fixed alpha, alpha at fixed P, a segment of a program."""
    grid = grid_for(paper_beam, N)
    P = pstar_to_P(0.006, paper_beam.S)
    systems = [statics.Collocation(paper_beam, grid, alpha=np.radians(150.0), param="P",
                                   lam_scale=2.0 * P),
               statics.Collocation(paper_beam, grid, P=P, param="alpha"),
               statics.PathSystem(paper_beam, grid, a0=np.radians(180.0), da=np.radians(-70.0),
                                  P0=P, dP=0.0)]
    lams = (P, np.radians(150.0), 0.3)
    u0 = grid.interior(0.8 * np.sin(0.5 * np.pi * grid.zeta))
    for sys_, lam in zip(systems, lams, strict=True):
        assert sys_.compiled is not None
        ref = _numpy_only(sys_)
        u = continuation.newton(sys_, u0, lam)
        assert np.array_equal(u, continuation.newton(ref, u0, lam))
        t = continuation._tangent(sys_, u, lam, np.zeros(sys_.n), 1.0)
        t_ref = continuation._tangent(ref, u, lam, np.zeros(sys_.n), 1.0)
        assert np.array_equal(t[0], t_ref[0]) and t[1] == t_ref[1]
        up, lp = u + 0.05 * t[0], lam + 0.05 * t[1]
        got = continuation._correct(sys_, up, lp, t[0], t[1], tol=1e-12, maxiter=8)
        want = continuation._correct(ref, up, lp, t[0], t[1], tol=1e-12, maxiter=8)
        assert got is not None and want is not None
        assert np.array_equal(got[0], want[0]) and got[1:] == want[1:]
