"""An independent check of a branch diagram: the paper's shooting method (RK4 + Newton, Eqs.
19-21, :mod:`hmdyn.statics.shooting`) finds every equilibrium at the top of the window, and the
Jacobi field's focal points give each one's number of unstable eigenvalues. Neither uses the
Chebyshev collocation or the continuation that build the diagram."""

import numpy as np

from hmdyn.model.physics import pstar_to_P
from hmdyn.statics import shooting

#: two equilibria at one field are told apart to this (rad of theta_L): the closest distinct
#: pair in the tested windows is B1 (4e-5 from straight at 0.001 deg from 180) and the straight
#: beam that does not exist there, so 1e-5 cannot merge two real ones
SAME = 1e-5
#: collocation against shooting, theta_L (rad): the collocation's resolution error; 7.9e-7
#: measured at the coarsest N tested (24 at P* = 0.02, Chebyshev tail 1.5e-7), <= 6e-8 at the
#: smallest N that resolves (tail < 1e-8); RK4 adds ~1e-11
ACCURACY = 1e-6


def shooting_equilibria(beam, alpha_deg, pstar):
    """``(theta_L, n_unstable)`` arrays of every equilibrium at one field, by shooting."""
    P, a = pstar_to_P(pstar, beam.S), np.radians(alpha_deg)
    s = shooting.all_equilibria(P, a, beam)
    return shooting.shoot(s, P, a, beam).theta[-1], shooting.morse_index(s, P, a, beam)


def top_ends(d):
    """``{label: (theta_L, n_unstable)}`` of every branch end at the top of the window."""
    P = pstar_to_P(d.pstar_max, d.beam.S)
    out = {}
    for lab, b in d.branches.items():
        ends = [k for k in {0, len(b.P) - 1} if abs(b.P[k] - P) < 1e-9 * P]
        assert len(ends) == 1, f"{lab} has {len(ends)} ends at the top"
        out[lab] = (float(b.theta_L[ends[0]]), int(b.n_unstable[ends[0]]))
    return out


def assert_complete(d):
    """Every shooting equilibrium at the top is the end of exactly one branch, with the
    shooting's stability, to :data:`ACCURACY`; no branch ends anywhere else. Returns
    :func:`top_ends`."""
    ends = top_ends(d)
    thl, index = shooting_equilibria(d.beam, d.alpha_deg, d.pstar_max)
    assert len(ends) == len(thl), (sorted(ends.items()), thl)
    for t, m in zip(thl, index, strict=True):
        on = [lab for lab, (x, _) in ends.items() if abs(x - t) < SAME]
        assert len(on) == 1, f"theta_L = {t:+.8f} (shooting) is the end of {on}"
        x, n = ends[on[0]]
        assert abs(x - t) < ACCURACY and n == m, (on[0], x, t, n, m)
    return ends


def assert_physical_labels(d, ends, *, first_fold_only=True):
    """Labels by what the branches are (physics.md, the paper's Figs. 5-7), at the top:

    - B2 is the branch through the straight beam at P = 0, stable all along;
    - near 180 deg, B1 is the near-straight unstable equilibrium (one unstable eigenvalue,
      |theta_L| < 1e-2 rad, displaced against the field's tilt) while the window ends below the
      second pitchfork (``first_fold_only``); B3 is stable, on the other side of the straight
      beam from B2.
    """
    b2 = d.branches["B2"]
    assert b2.P[0] == 0.0 and np.max(np.abs(b2.theta[0])) == 0.0 and np.all(b2.stable)
    tilt = 180.0 - d.alpha_deg
    if "B3" in ends:
        assert ends["B3"][1] == 0 and np.sign(ends["B3"][0]) == -np.sign(ends["B2"][0])
    if "B1" in ends and first_fold_only and abs(tilt) < 1.0:
        x, n = ends["B1"]
        assert n == 1 and abs(x) < 1e-2 and np.sign(x) == -np.sign(tilt), (x, n)
