"""Static branches: Eq. 26, the paper's critical points, stability at folds, limits, labels."""

import re

import numpy as np
import pytest
from references import FOLD1_PSTAR_170, assert_shooting_critical
from shooting_check import ACCURACY, assert_complete, assert_physical_labels, shooting_equilibria

from hmdyn import statics
from hmdyn.model.physics import Beam, P_to_pstar, pstar_to_P, slenderness_to_S
from hmdyn.statics import shooting


def _shot_tips(beam, alpha_deg, pstar):
    """theta_L of every equilibrium at one field by the paper's RK4 shooting, ascending."""
    P, a = pstar_to_P(pstar, beam.S), np.radians(alpha_deg)
    return np.sort([shooting.shoot(s, P, a, beam).theta[-1, 0]
                    for s in shooting.all_equilibria(P, a, beam)])


@pytest.mark.parametrize("slenderness", [5.0, 10.0, 20.5, 50.0, 150.0])
@pytest.mark.parametrize("extensible", [True, False])
def test_pitchforks_match_eq26(slenderness, extensible):
    """The pitchforks at 180 deg against Eq. 26 written out here (not hmdyn's pitchfork_pstar):
    the straight beam's second variation -d2/dzeta2 - (P - P^2/S) vanishes where P - P^2/S =
    k^2, k = (2n - 1) pi / 2, so P = (S - sqrt(S^2 - 4 S k^2)) / 2 (P = k^2 inextensible) and
    P* = 3 P / S. Measured 4.9e-12 relative at most over the ten beams (the located point's
    Newton tolerance); held to 5e-11."""
    beam = Beam(slenderness_to_S(slenderness), extensible)
    S = beam.S
    cps = statics.critical_points(beam, 180.0, 2)
    assert [c.kind for c in cps] == ["pitchfork", "pitchfork"]
    for c, n in zip(cps, (1, 2), strict=True):
        k2 = ((2 * n - 1) * np.pi / 2) ** 2
        P = (S - np.sqrt(S * S - 4 * S * k2)) / 2 if extensible else k2
        assert c.pstar == pytest.approx(3 * P / S, rel=5e-11)
        assert abs(c.theta_L) < 1e-12


def test_eq26_values_quoted_in_paper(paper_beam):
    # Sec. 4: "Based on Eq. (26) ... P* = 0.00147 and 0.0133"
    assert statics.pitchfork_pstar(1, paper_beam) == pytest.approx(0.00147, abs=5e-6)
    assert statics.pitchfork_pstar(3, paper_beam) == pytest.approx(0.0133, abs=5e-5)


def test_paper_critical_points_at_170_and_180(diagram170, diagram180):
    f170 = [c.pstar for c in diagram170.critical]
    f180 = [c.pstar for c in diagram180.critical]
    # Sec. 4, Fig. 6: perturbed pitchforks at P* = 0.00205 and 0.01555 (alpha = 170 deg)
    assert f170[0] == pytest.approx(0.00205, rel=5e-3)
    # the paper's second values sit ~0.7 % below Eq. 26 (physics.md); 1 % bounds both
    assert f170[1] == pytest.approx(0.01555, rel=1e-2)
    # Fig. 5: pitchforks at P* = 0.00147 and 0.01317 (alpha = 180 deg)
    assert f180[0] == pytest.approx(0.00147, rel=1e-3)
    assert f180[1] == pytest.approx(0.01317, rel=1e-2)
    assert [c.kind for c in diagram170.critical] == ["fold", "fold"]
    assert [c.kind for c in diagram180.critical] == ["pitchfork", "pitchfork"]


def test_five_branches_with_paper_labels(diagram170, diagram180):
    assert diagram170.labels() == ["B1", "B2", "B3", "B4", "B5"]
    assert diagram180.labels() == ["B1", "B2", "B3", "B4", "B5"]
    b = diagram170.branches
    # B2 ends on the largest-theta_L equilibrium the shooting finds at P* = 0.02 (2.9451825;
    # the collocation agrees to 1e-9, measured 2e-13)
    assert b["B2"].pstar[0] == 0.0
    assert b["B2"].theta_L[-1] == pytest.approx(_shot_tips(diagram170.beam, 170.0, 0.02)[-1],
                                                abs=1e-9)
    # B3 falls toward -2 pi + alpha, B2 rises toward alpha (Sec. 4)
    assert b["B3"].theta_L[-1] < -np.pi and b["B3"].theta_L[-1] > -2 * np.pi + np.radians(170)
    assert b["B2"].theta_L[-1] < np.radians(170)
    # B1 and B3 share the first fold, B4 and B5 the second
    assert diagram170.critical[0].branches == ("B1", "B3")
    assert diagram170.critical[1].branches == ("B4", "B5")
    # alpha = 180: B2 and B3 mirror each other, B1 is the straight beam; B2 and B3 end on the
    # largest and smallest tip angles of the shooting (+-3.1177101; measured 3.6e-14 and
    # 2.6e-14, held to 1e-11; they were held to each other's mirror before)
    c = diagram180.branches
    assert np.max(np.abs(c["B1"].theta)) < 1e-12
    tips180 = _shot_tips(diagram180.beam, 180.0, 0.02)
    assert c["B2"].theta_L[-1] == pytest.approx(tips180[-1], abs=1e-11)
    assert c["B3"].theta_L[-1] == pytest.approx(tips180[0], abs=1e-11)


def test_eigenvalue_changes_sign_exactly_at_folds(diagram170, diagram180):
    """Each located critical point is one for the paper's shooting too
    (references.assert_shooting_critical); index changes bracket critical points."""
    for d in (diagram170, diagram180):
        for cp in d.critical:
            assert_shooting_critical(d.beam, d.alpha_deg, cp)
        for b in d.branches.values():
            changes = np.nonzero(np.diff(b.n_unstable))[0]
            cps = np.array([c.P for c in d.critical])
            # every index change on a branch brackets a located critical point: its birth
            # point (then the eigenvalue there is zero) or a pitchfork it passes through
            for k in changes:
                lo, hi = sorted(b.P[k : k + 2])
                born_here = np.min(np.abs(b.min_eig[k : k + 2])) < 1e-8 * max(1, b.P[k])
                assert born_here or np.any((cps >= lo - 1e-12) & (cps <= hi + 1e-12))
    # stable on the B3 side of the first fold, unstable on B1: index 0 vs 1
    b = diagram170.branches
    assert np.all(b["B3"].n_unstable[1:] == 0) and np.all(b["B1"].n_unstable[1:] == 1)


def test_energy_is_consistent_with_the_field_derivative(diagram170):
    """Envelope theorem: dU*/dP along an equilibrium branch = int dU-density/dP (no theta term)."""
    b = diagram170.branches["B2"]
    beam = diagram170.beam
    grid = statics.BeamGrid(diagram170.N)
    a = np.radians(170.0)
    c = np.cos(a - b.theta)
    dUdP = (-c - b.P[:, None] * beam.kappa * c * c) @ grid.w
    num = np.gradient(b.energy, b.P)
    mid = slice(5, -5)
    # np.gradient's second-order differences on the continuation's uneven steps: measured
    # 2.9e-4 of max |dU/dP|; held to 2e-3
    assert np.max(np.abs(num[mid] - dUdP[mid])) < 2e-3 * np.max(np.abs(dUdP))


def test_inextensible_small_P_matches_linear_solution():
    beam = Beam(5043.0, extensible=False)
    for alpha_deg in (30.0, 90.0, 135.0):
        P = 1e-4
        th = statics.equilibrium(beam, alpha_deg, P_to_pstar(P, beam.S), "B2")
        z = statics.BeamGrid(len(th) - 1).zeta
        lin = P * np.sin(np.radians(alpha_deg)) * (z - z**2 / 2)  # theta'' = -P sin(alpha)
        # the next order is P^2 cos(alpha) sin(alpha) times an O(0.1) shape: measured 0.36,
        # 9e-6 and 0.29 of P max|lin| at 30, 90 and 135 deg (5 P max|lin| stood here)
        assert np.max(np.abs(th - lin)) < P * np.max(np.abs(lin))


def test_inextensible_drops_the_stretch(paper_beam):
    beam = Beam(paper_beam.S, extensible=False)
    d = statics.branch_diagram(beam, 90.0, 0.004)
    b = d.branches["B2"]
    # tip lies on the unit-length curve: dx^2 + dy^2 <= 1 with no stretch
    assert np.all(np.hypot(b.dx, b.dy) <= 1.0 + 1e-12)
    d2 = statics.branch_diagram(paper_beam, 90.0, 0.004)
    # both tips against the paper's shooting with adaptive quadrature of Eq. 17 (to 1e-9;
    # measured 3e-13): the stretch moves theta_L by 3.7e-4 and dy by 1.0e-3 at this field
    P = pstar_to_P(0.004, paper_beam.S)
    tips = []
    for bm, br in ((beam, b), (paper_beam, d2.branches["B2"])):
        (s,) = shooting.all_equilibria(P, np.pi / 2, bm)
        tips.append(shooting.tip_quad(s, P, np.pi / 2, bm))
        assert (br.theta_L[-1], br.dx[-1], br.dy[-1]) == pytest.approx(tips[-1], abs=1e-9)
    # the stretch's own effect, resolved far above those 1e-9: the shootings' difference (a
    # literal 3.7e-4 taken from this code's output stood here)
    shift = tips[1][0] - tips[0][0]
    assert shift > 1e-4
    assert d2.branches["B2"].theta_L[-1] - b.theta_L[-1] == pytest.approx(shift, abs=2e-9)


def test_spectral_convergence_in_N(paper_beam):
    # fixed-N folds from the branch diagram (critical_points would raise an unresolved N)
    vals = {N: statics.branch_diagram(paper_beam, 170.0, 0.02, N=N).critical[1].pstar
            for N in (12, 20, 32, 48)}
    e = {N: abs(v - vals[48]) for N, v in vals.items() if N != 48}
    # geometric (spectral) decay down to round-off, not the algebraic decay of a low-order method
    assert e[20] < 1e-3 * e[12] and e[32] < 1e-12


@pytest.fixture(scope="module")
def diagram190(paper_beam):
    return statics.branch_diagram(paper_beam, 190.0, 0.02)


def test_mirror_symmetry(paper_beam, diagram170, diagram190):
    """190 deg is the mirror image of 170 deg (theta -> -theta): the shooting finds the
    negated set of tips independently of any mirroring in the code, and the 190-deg
    diagram ends on them (to 1e-9, measured 4e-12)."""
    d = diagram190
    assert d.labels() == diagram170.labels()
    tips190 = _shot_tips(paper_beam, 190.0, 0.02)
    np.testing.assert_allclose(tips190, -_shot_tips(paper_beam, 170.0, 0.02)[::-1], atol=1e-12)
    ends = np.sort([b.theta_L[np.argmax(b.pstar)] for b in d.branches.values()])
    np.testing.assert_allclose(ends, tips190, atol=1e-9)


def test_mirrored_branches_carry_their_own_centerlines(paper_beam, diagram190):
    """The 190-deg diagram is built by mirroring 170 deg: each branch's stored centerline
    (x, y at the tip, and dx, dy) must be that of its own shape, checked against the shape the
    RK4 shooting finds at the branch's end, integrated in the test (Simpson's rule on the
    shooting's nodes, Eq. 17: y = int (1 + eps) sin theta). Measured agreement 2e-11 (the
    shooting's RK4 step error on its 1700 steps), held to 1e-9. It replaces a test that
    compared the diagram with the mirror of itself (issue 21: a centerline y left un-negated
    went through)."""
    from scipy.integrate import simpson

    from hmdyn.model.physics import strain

    d = diagram190
    P, a = pstar_to_P(0.02, paper_beam.S), np.radians(190.0)
    shots = [shooting.shoot(s, P, a, paper_beam)
             for s in shooting.all_equilibria(P, a, paper_beam)]
    assert len(shots) == len(d.branches) == 5
    for lab, b in d.branches.items():
        k = int(np.argmax(b.pstar))
        sh = min(shots, key=lambda s: abs(s.theta[-1, 0] - b.theta_L[k]))
        th = sh.theta[:, 0]
        stretch = 1.0 + strain(th, P, a, paper_beam)
        xL, yL = (simpson(stretch * f(th), x=sh.zeta) for f in (np.cos, np.sin))
        assert abs(yL) > 0.1, lab  # every branch bends well away from the axis here
        for got, want in ((b.y[k][-1], yL), (b.dy[k], yL), (b.x[k][-1], xL), (b.dx[k], xL)):
            assert got == pytest.approx(want, abs=1e-9), lab


def test_fold_points_are_neutral_not_stable(diagram170):
    """A branch born in a fold starts at the fold itself, where the smallest eigenvalue of the
    second variation is zero: that point is neutral, neither stable nor unstable (measured
    min_eig 1.2e-13 there); B3, the stable half, is stable from the next point on, B1 never
    (issue 21: counting the fold point as stable went through)."""
    for lab in ("B1", "B3"):
        b = diagram170.branches[lab]
        assert abs(b.min_eig[0]) < 1e-9 and not b.stable[0], lab
    assert diagram170.branches["B3"].stable[1:].all()
    assert not diagram170.branches["B1"].stable.any()
    # the rule on values chosen by hand: above, at and below round-off of zero
    b = diagram170.branches["B3"]
    import dataclasses

    hand = dataclasses.replace(b, P=np.full(4, 10.0), min_eig=np.array([1e-3, 1e-9, 0.0, -1e-3]))
    assert hand.stable.tolist() == [True, False, False, False]


def test_fold_locus_trend(paper_beam):
    """Sec. 4 on Fig. 8: lowering alpha raises the first-fold P* and lowers its theta_L. Two
    points of the locus against their own references: at 180 deg the first pitchfork of Eq. 26
    written out (measured 8e-14 relative; held to 1e-11), at 170 deg the shooting fold of
    tests/references.py to its table's last digit (measured 2.8e-11; 6e-11, as elsewhere)."""
    alphas = np.linspace(180, 30, 31)
    loc = statics.fold_locus(paper_beam, alphas)
    assert len(loc) == 31
    ps = np.array([c.pstar for c in loc])
    th = np.array([c.theta_L for c in loc])
    assert np.all(np.diff(ps) > 0) and np.all(np.diff(th) < 0)
    assert loc[0].kind == "pitchfork"
    S = paper_beam.S
    P1 = (S - np.sqrt(S * S - 4 * S * (np.pi / 2) ** 2)) / 2
    assert ps[0] == pytest.approx(3 * P1 / S, rel=1e-11)
    assert alphas[2] == 170.0 and ps[2] == pytest.approx(FOLD1_PSTAR_170, abs=6e-11)


def test_alpha_zero_has_no_critical_points(paper_beam):
    """With the field along the beam the straight beam's second variation
    -d^2/dzeta^2 + P + P^2/S is positive for every P: nothing bifurcates from it, and the
    fold locus (Fig. 8) runs off to infinite P* as alpha -> 0."""
    assert statics.critical_points(paper_beam, 0.0, 2) == []
    d = statics.branch_diagram(paper_beam, 0.0, 0.02)
    assert "B2" in d.branches and np.all(d.branches["B2"].stable)
    assert np.max(np.abs(d.branches["B2"].theta)) < 1e-12


def test_equilibrium_of_missing_branch_is_a_clear_error(paper_beam):
    with pytest.raises(ValueError, match="B3"):
        statics.equilibrium(paper_beam, 170.0, 0.001, "B3")


def test_trace_branch_stop_condition(paper_beam):
    """B3 at 120 deg from its fold to theta_L = 0.999 (-2 pi + alpha): the start is the fold
    the paper's shooting locates (shooting.fold from a seed 0.1 % off the branch's first
    point; to 1e-9 relative, measured 5.6e-13), and the end is an equilibrium of the shooting
    with that tip angle (to 1e-9 rad, measured 1.9e-10)."""
    b = statics.trace_branch(paper_beam, 120.0, "B3", stop_fraction=0.999)
    target = 0.999 * (np.radians(120) - 2 * np.pi)
    assert b.theta_L[-1] == pytest.approx(target, abs=1e-10)
    a, grid = np.radians(120.0), statics.BeamGrid(b.theta.shape[1] - 1)
    s_end = shooting.solve(b.P[-1], a, paper_beam, float(grid.D[0] @ b.theta[-1]))
    assert shooting.shoot(s_end, b.P[-1], a, paper_beam).theta[-1, 0] == pytest.approx(
        target, abs=1e-9)
    s0 = float(grid.D[0] @ b.theta[0])
    _, P_fold = shooting.fold(1.001 * b.P[0], 1.001 * s0, a, paper_beam)
    assert b.P[0] == pytest.approx(P_fold, rel=1e-9)
    assert b.pstar[0] == pytest.approx(P_to_pstar(P_fold, paper_beam.S), rel=1e-9)


@pytest.mark.parametrize("tilt", [1e-3, 1e-7])
def test_near_symmetric_angles_are_complete(paper_beam, tilt):
    """1e-3 and 1e-7 deg below 180 (P* <= 0.02, N = 40), where the imperfect pitchforks are
    sharp: every equilibrium shooting finds at the top is on exactly one branch with shooting's
    stability, B2 is the stable branch from P = 0, B5 the near-straight one with two unstable
    eigenvalues (above the second pitchfork). The first fold is the one the paper's shooting
    locates from a seed 0.1 % off (shooting.fold; measured 1.6e-14 and 8.9e-14 relative in P),
    above the pitchfork of Eq. 26 as an imperfect pitchfork's fold is (the 1.1100 prefactor of
    its tilt^(2/3) law that this test held before was this code's own output)."""
    d = statics.branch_diagram(paper_beam, 180.0 - tilt, 0.02)
    ends = assert_complete(d)
    assert_physical_labels(d, ends, first_fold_only=False)
    assert ends["B5"][1] == 2 and abs(ends["B5"][0]) < 1e-2
    cp, a = d.critical[0], np.radians(180.0 - tilt)
    s0 = float(statics.BeamGrid(len(cp.theta) - 1).D[0] @ cp.theta)
    _, P_fold = shooting.fold(1.001 * cp.P, 1.001 * s0, a, paper_beam)
    assert cp.P == pytest.approx(P_fold, rel=1e-11)
    assert cp.pstar > statics.pitchfork_pstar(1, paper_beam)
    assert cp.branches == ("B1", "B3")


#: 1e-5 deg below 180 deg: inside the zone of the sharp imperfect pitchfork, still traceable at
#: N = 40 (the P = 0 branch is retraced with finer steps where it would jump)
NEAR180 = 180.0 - 1e-5


def _polished(b, pstar):
    """theta at all nodes of the equilibrium on branch ``b`` at ``pstar``: Newton from the
    branch's own interpolation, so two branches compare at the same P* to round-off."""
    assert np.all(np.diff(b.pstar) > 0)  # no fold in the window, so interpolation is safe
    sys_ = statics.Collocation(Beam(b.S, b.extensible), statics.BeamGrid(b.theta.shape[1] - 1),
                               alpha=np.radians(b.alpha_deg))
    guess = np.array([np.interp(pstar, b.pstar, col) for col in b.theta.T])
    return sys_.full(statics.newton(sys_, guess[1:-1], pstar_to_P(pstar, b.S)))


def _assert_near_symmetric_refusal(exc, angle):
    msg = str(exc)
    assert "\n" not in msg and angle in msg and "from a symmetric angle" in msg
    assert "Use exactly 0 or 180 deg" in msg
    assert re.search(r"at least \d[\d.e+-]* deg away", msg)


@pytest.fixture(scope="module")
def diagram_near180(paper_beam):
    return statics.branch_diagram(paper_beam, NEAR180, 0.02)


@pytest.mark.parametrize("label", ["B2", "B3"])
def test_trace_branch_near_180_matches_branch_diagram(paper_beam, diagram_near180, diagram180,
                                                      label):
    """1e-5 deg from 180: trace_branch gives the branch branch_diagram gives the same label
    (same birth point), stable beyond its birth point, an equilibrium of the paper's shooting
    (theta_L to 1e-9 rad from its own theta'(0); measured <= 1.5e-12), and within 50 field tilts
    (rad) of the 180 deg branch of that label past the pitchfork (a linear response to the
    tilt; the old trace_branch B2 followed the straight, unstable beam instead)."""
    b = statics.trace_branch(paper_beam, NEAR180, label, pstar_max=0.02)
    ref = diagram_near180.branches[label]
    assert b.pstar[0] == pytest.approx(ref.pstar[0], rel=1e-9, abs=1e-15)
    assert b.pstar[-1] == pytest.approx(0.02, rel=1e-12)
    assert np.all(b.n_unstable[1:] == 0)
    tilt = np.radians(180.0 - NEAR180)
    pf = statics.pitchfork_pstar(1, paper_beam)
    grid, a = statics.BeamGrid(b.theta.shape[1] - 1), np.radians(NEAR180)
    for ps in np.linspace(1.02 * pf, 0.0199, 5):
        th = _polished(b, ps)
        P = pstar_to_P(ps, paper_beam.S)
        s = shooting.solve(P, a, paper_beam, float(grid.D[0] @ th))
        assert abs(shooting.shoot(s, P, a, paper_beam).theta[-1, 0] - th[-1]) < 1e-9
        assert np.max(np.abs(th - _polished(diagram180.branches[label], ps))) < 50 * tilt


def test_trace_branch_near_180_stop_condition(paper_beam):
    """The stop condition still lands on the first crossing when B2 was retraced in pieces."""
    b = statics.trace_branch(paper_beam, NEAR180, "B2", stop_fraction=0.999)
    target = 0.999 * np.radians(NEAR180)
    assert b.theta_L[-1] == pytest.approx(target, abs=1e-10)
    assert np.all(b.theta_L[:-1] < target)
    assert np.all(b.n_unstable == 0) and np.all(np.diff(b.pstar) > 0)


def test_trace_branch_closer_to_180_is_traced(paper_beam, diagram180):
    """1e-7 deg from 180 (traced on both OpenBLAS kernels): B2 and B3 each end where shooting
    puts a stable equilibrium at P* = 0.02, on its side of the straight beam, and follow the
    180 deg branch of their label to 50 field tilts (rad) past the pitchfork (a linear response
    to the tilt); B2 is the branch_diagram's B2."""
    a = 180.0 - 1e-7
    tilt = np.radians(180.0 - a)
    pf = statics.pitchfork_pstar(1, paper_beam)
    thl, index = shooting_equilibria(paper_beam, a, 0.02)
    traced = {}
    for label, side in (("B2", 1.0), ("B3", -1.0)):
        b = traced[label] = statics.trace_branch(paper_beam, a, label, pstar_max=0.02)
        k = int(np.argmin(np.abs(thl - b.theta_L[-1])))
        assert abs(thl[k] - b.theta_L[-1]) < ACCURACY and index[k] == 0
        assert np.sign(b.theta_L[-1]) == side and np.all(b.n_unstable[1:] == 0)
        for ps in np.linspace(1.02 * pf, 0.0199, 5):
            ref = _polished(diagram180.branches[label], ps)
            assert np.max(np.abs(_polished(b, ps) - ref)) < 50 * tilt
    ref = statics.branch_diagram(paper_beam, a, 0.02).branches["B2"]
    assert np.max(np.abs(ref.theta[-1] - traced["B2"].theta[-1])) < 1e-10


def test_trace_branch_b3_too_close_to_180_is_refused_not_missing(paper_beam):
    """1e-9 deg from 180 the fold locus cannot be followed: B3 exists there, so the answer is
    the near-symmetric refusal, not 'B3 does not exist'."""
    with pytest.raises(statics.ContinuationError) as info:
        statics.trace_branch(paper_beam, 180.0 - 1e-9, "B3", pstar_max=0.02)
    _assert_near_symmetric_refusal(info.value, "179.999999999 deg")


def test_trace_branch_b2_at_alpha_zero_is_the_straight_beam(paper_beam):
    """As in branch_diagram, B2 at alpha = 0 is the straight beam (it never loses stability)."""
    b = statics.trace_branch(paper_beam, 0.0, "B2", pstar_max=0.02)
    ref = statics.branch_diagram(paper_beam, 0.0, 0.02).branches["B2"]
    assert b.pstar[-1] == pytest.approx(0.02, rel=1e-12)
    assert np.max(np.abs(b.theta)) < 1e-12 and np.all(b.n_unstable == 0)
    np.testing.assert_allclose(b.P, ref.P, rtol=1e-12)
    with pytest.raises(ValueError, match="straight beam"):
        statics.trace_branch(paper_beam, 0.0, "B2", stop_fraction=0.5)


class _Line:
    """A one-unknown System ``G(u) = 12 (u - 2)`` (root 2) whose Jacobian is ``jac`` and whose
    residual carries ``floor`` of alternating sign, the way round-off floors a real solve."""

    n, lam_scale = 1, 1.0

    def __init__(self, jac=12.0, floor=0.0):
        self.jac, self.floor, self.k = jac, floor, 0

    def G(self, u, lam):
        self.k += 1
        return 12.0 * (u - 2.0) + 12.0 * self.floor * (-1.0) ** self.k

    def G_u(self, u, lam):
        return np.array([[self.jac]])


def test_newton_stops_at_the_round_off_floor_and_not_before():
    """Newton's stopping rule (hmdyn.model.newton): a step at most 1e-12 (relative) converges;
    a step below 1e-10 that no longer halves is the round-off floor and converges too; a step
    that still shrinks goes on. A residual floored at 3e-11 stagnates there and is accepted
    within it (the rule that lets continuation pass alpha = 10 deg, P* ~ 0.09); a Jacobian 25 %
    off converges linearly (factor 0.2) and must go on to 1e-12 instead of stopping at the
    first step below 1e-10 (measured error 2.6e-13, against 3.3e-11 if it stopped there)."""
    from hmdyn.model.newton import ContinuationError, newton

    u = newton(_Line(floor=3e-11), np.array([3.0]), 0.0)
    assert abs(u[0] - 2.0) < 1e-10
    lin = _Line(jac=15.0)
    u = newton(lin, np.array([3.0]), 0.0)
    assert abs(u[0] - 2.0) < 2e-12 and lin.k == 18
    with pytest.raises(ContinuationError, match="Newton did not converge at lam=0"):
        newton(_Line(jac=15.0), np.array([3.0]), 0.0, maxiter=10)


def test_branches_end_exactly_on_the_window_edge(diagram170):
    """The continuation's last step is cut to land on P* = pstar_max (the diagram asks for
    0.02): each of the five branches, which all reach it (the shooting finds five equilibria
    there), ends on it to round-off (measured: exactly 0.02 for all five)."""
    for lab, b in diagram170.branches.items():
        assert b.pstar.max() == pytest.approx(0.02, rel=1e-12, abs=0), lab


def test_continuation_finds_the_pitchforks_of_the_straight_beam_in_closed_form():
    """continuation.trace along the straight beam at 180 deg (theta = 0 at every P, by
    default a curve that may bifurcate): its second variation -d^2/dzeta^2 - (P - P^2/S) has
    the eigenvalues ((2k + 1) pi / 2)^2 - (P - P^2/S), so the stability changes, with no
    fold, at the roots of P - P^2/S = ((2k + 1) pi / 2)^2: P = 2.4686095 and 22.305266 for
    S = 5043. Both are reported as bifurcations there (measured 1.7e-13 and 9.0e-12 off at
    N = 16, held to 1e-9)."""
    from hmdyn.statics import continuation

    beam, g = Beam(5043.0), statics.BeamGrid(16)
    sys_ = statics.Collocation(beam, g, alpha=np.pi)
    cur = continuation.trace(sys_, np.zeros(g.n), 0.0, (np.zeros(g.n), 1.0), lam_min=0.0,
                             lam_max=25.0)
    mu = (np.array([1.0, 3.0]) * np.pi / 2) ** 2
    want = (1.0 - np.sqrt(1.0 - 4.0 * mu / beam.S)) * beam.S / 2.0
    assert [c["kind"] for c in cur.critical] == ["bifurcation", "bifurcation"]
    np.testing.assert_allclose([c["lam"] for c in cur.critical], want, rtol=0, atol=1e-9)
    assert cur.exit == "lam_max"


def test_continuation_retries_a_failed_step_at_half_its_size(monkeypatch):
    """continuation.trace: a step whose corrector fails is retried at half its size (the
    contract of continuation._attempt: max(h / 2, h_min)), not from h_min and not as an
    error while h / 2 >= h_min. The corrector is made to fail once, on the first step of B1
    at 170 deg; the trace then goes on to the window's edge."""
    from hmdyn.statics import continuation as C

    beam, g = Beam(5043.0), statics.BeamGrid(16)
    sys_ = statics.Collocation(beam, g, alpha=np.radians(170.0))
    steps, calls = [], []
    real_attempt, real_correct = C._attempt, C._correct

    def attempt(system, curve, h, **kw):
        steps.append(h)
        return real_attempt(system, curve, h, **kw)

    def correct(*args, **kw):
        calls.append(1)
        return None if len(calls) == 1 else real_correct(*args, **kw)

    monkeypatch.setattr(C, "_attempt", attempt)
    monkeypatch.setattr(C, "_correct", correct)
    cur = C.trace(sys_, np.zeros(g.n), 0.0, (np.zeros(g.n), 1.0), lam_min=0.0,
                  lam_max=pstar_to_P(0.004, beam.S), h0=0.02, h_max=0.05)
    assert steps[:2] == [0.02, 0.01]
    assert cur.exit == "lam_max"


def test_diagram_incomplete_at_every_refinement_says_how_fine_it_went(paper_beam, monkeypatch):
    """A diagram still incomplete at its finest steps is refused in one line naming the angle,
    the window and how much finer than the first its last attempt went (the attempts are
    recorded here: their points per branch, the last over the first)."""
    from hmdyn.statics import diagram

    tried = []

    def once(beam, a_deg, pstar_max, N, points_per_branch, memo):
        tried.append(points_per_branch)
        return None, "B9 is missing"

    monkeypatch.setattr(diagram, "_diagram_once", once)
    with pytest.raises(statics.ContinuationError) as exc:
        statics.branch_diagram(paper_beam, 170.0, 0.02, N=16)
    msg = str(exc.value)
    assert len(tried) > 1 and "\n" not in msg
    assert f"even with {tried[-1] // tried[0]}x finer steps: B9 is missing" in msg
    assert "alpha = 170 deg for P* <= 0.02 (N = 16)" in msg


def test_diagram_completeness_refuses_a_seed_that_converged_elsewhere(paper_beam):
    """diagram._completeness, the check of a diagram against the shooting scan at the top of
    its window: the true diagram at 170 deg, P* = 0.004 passes; the same seeds with one
    shooting root moved three scan spacings away from where its collocation Newton landed
    (a Newton that left the scan's bracket: the root is another equilibrium's) are refused,
    naming both theta'(0). Two spacings are allowed (a coarse root's error)."""
    from hmdyn.statics import diagram

    d = statics.branch_diagram(paper_beam, 170.0, 0.004, N=16)
    pmax = pstar_to_P(0.004, paper_beam.S)
    sys_ = diagram._system(paper_beam, 16, np.radians(170.0), pmax)
    seeds = diagram._shooting_seeds(sys_, pmax)
    assert len(seeds) == 3 and diagram._completeness(d, sys_, pmax, seeds) == ""
    _, lo, hi = shooting.scan(pmax, np.radians(170.0), paper_beam, brackets=True)
    spacing = (hi[0] - lo[0]) / 2.0  # a bracket is one spacing widened by half of it each side
    g, u, resolved = seeds[1]
    moved = [seeds[0], (g + 3.0 * spacing, u, resolved), seeds[2]]
    assert "converged to another equilibrium" in diagram._completeness(d, sys_, pmax, moved)
    near = [seeds[0], (g + 1.5 * spacing, u, resolved), seeds[2]]
    assert diagram._completeness(d, sys_, pmax, near) == ""


def test_diagram_labels_every_branch_pair_in_turn(paper_beam):
    """At 170 deg up to P* = 0.1 the diagram has four curves folding in the window: the first
    two give B1/B3 and B4/B5 (by their unstable counts), B2 is the curve through the straight
    beam, and the next two pairs take the next labels in turn, B6/B7 and B8/B9, two each and
    without a gap (the module's naming; nine distinct equilibria end at the window's top)."""
    d = statics.branch_diagram(paper_beam, 170.0, 0.1)
    assert d.labels() == [f"B{k}" for k in range(1, 10)]
    P = pstar_to_P(0.1, paper_beam.S)
    tips = [float(b.theta_L[np.argmax(b.P)]) for b in d.branches.values()]
    assert all(b.P.max() == pytest.approx(P, rel=1e-12) for b in d.branches.values())
    assert np.min(np.diff(np.sort(tips))) > 1e-3


def test_diagram_pitchfork_branches_of_a_strong_profile_start_at_their_pitchfork():
    """An inextensible beam magnetized three times as strongly (a programmed profile, m = 3)
    at 180 deg: the straight beam loses stability where 3 P = ((2k + 1) pi / 2)^2, first at
    P = pi^2 / 12 = 0.822 (below P = 1), and the two branches switched onto there start at
    that P (measured 2.7e-14 off at N = 16, held to 1e-9) and reach the window's top."""
    from hmdyn.model.magnetization import Magnetization

    beam = Beam(slenderness_to_S(20.5), False, Magnetization.of([(1.0, 3.0, (0.0, 0.0))]))
    d = statics.branch_diagram(beam, 180.0, P_to_pstar(3.0, beam.S), N=16)
    born = [b for lab, b in d.branches.items() if lab != "R"]
    assert len(born) == 2
    for b in born:
        assert b.P.min() == pytest.approx(np.pi**2 / 12, abs=1e-9)
        assert b.P.max() == pytest.approx(3.0, rel=1e-12)


def test_continuation_stops_on_the_first_point_its_closed_check_accepts():
    """trace's contract: it stops when closed_check(u, lam) returns True, on that point (the
    point just added, not one later). Along the straight beam at 180 deg with a check that
    accepts lam >= 3: the last point is the first at or past 3, the one before it below."""
    from hmdyn.statics import continuation

    beam, g = Beam(5043.0), statics.BeamGrid(16)
    sys_ = statics.Collocation(beam, g, alpha=np.pi)
    cur = continuation.trace(sys_, np.zeros(g.n), 0.0, (np.zeros(g.n), 1.0), lam_min=0.0,
                             lam_max=25.0, closed_check=lambda u, lam: lam >= 3.0)
    lams = [p.lam for p in cur.points]
    assert cur.exit == "closed" and lams[-1] >= 3.0 and lams[-2] < 3.0


def test_a_step_that_moves_farther_than_one_and_a_half_steps_left_its_curve():
    """continuation._jump: a corrected point farther than 1.5 times the step from the last one
    is a jump to another branch (retried smaller), at any step size: 1.6 h is refused and 1.4 h
    kept, for h = 0.02 and 0.2 (distances in the continuation's scaled metric)."""
    from hmdyn.statics import continuation as C

    g = statics.BeamGrid(8)
    sys_ = statics.Collocation(Beam(5043.0), g, alpha=np.radians(170.0))
    wu, wl = C._metric(sys_)

    def point(lam):
        return C.Point(np.zeros(g.n), lam, np.zeros(g.n), 1.0, 1.0, 0)

    a = point(0.0)
    for h in (0.02, 0.2):
        far, near = point(1.6 * h / np.sqrt(wl)), point(1.4 * h / np.sqrt(wl))
        assert C._dist(sys_, a, far) == pytest.approx(1.6 * h, rel=1e-12)
        assert "moved" in C._jump(sys_, a, far, h, True)
        assert C._jump(sys_, a, near, h, True) is None


def test_a_bifurcation_located_outside_its_bracket_is_an_error(monkeypatch):
    """continuation._events: the pitchfork of the straight beam must be located between the two
    points whose stability differs (to 1e-9 relative); one located elsewhere (here 1e-6
    beyond either end) is a ContinuationError, never a silent event."""
    from hmdyn.statics import continuation as C

    g = statics.BeamGrid(8)
    sys_ = statics.Collocation(Beam(5043.0), g, alpha=np.pi)
    a = C.Point(np.zeros(g.n), 2.0, np.zeros(g.n), 1.0, 1.0, 0)
    b = C.Point(np.zeros(g.n), 3.0, np.zeros(g.n), 1.0, -1.0, 1)
    for lam in (3.0 + 3e-6, 2.0 - 2e-6):  # beyond either end
        monkeypatch.setattr(C, "locate_symmetric",
                            lambda system, _, lam=lam: {"lam": lam, "kind": "bifurcation"})
        with pytest.raises(C.ContinuationError, match="not between"):
            C._events(sys_, C.Curve(), a, b)
