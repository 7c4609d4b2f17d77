"""Programmed magnetization (issue 20), statics: branch diagrams against an independent
shooting of the generalised Eq. 18b, closed forms at small P, symmetries, the uniform profile
written out, and spectral convergence across the joints."""

import numpy as np
import pytest
from magnetization_reference import equilibria as ref_equilibria
from magnetization_reference import shoot as ref_shoot
from magnetization_reference import small_P_tip

from hmdyn import statics
from hmdyn.model.cheb import BeamGrid, grid_for
from hmdyn.model.collocation import Collocation, eq18b, eq18b_jacobian
from hmdyn.model.magnetization import Magnetization
from hmdyn.model.physics import Beam, pstar_to_P, slenderness_to_S
from hmdyn.statics.continuation import newton

S = slenderness_to_S(20.5)
#: Chebyshev degree per segment of the diagrams here (P <= 25 on segments of half the beam or
#: less: converged to round-off; the automatic 40 would only cost time)
N = 24


def _beam(profile, extensible=False):
    return Beam(S, extensible, Magnetization.of([(t, m, (a, b)) for t, m, a, b in profile]))


def _random_two_segment(seed):
    """A two-segment profile and a field angle drawn from ``seed`` (not chosen by hand)."""
    rng = np.random.default_rng(seed)
    joint = round(float(rng.uniform(0.25, 0.75)), 3)
    m = [round(float(rng.choice([-1, 1]) * rng.uniform(0.4, 1.5)), 2) for _ in range(2)]
    phi = [float(round(rng.uniform(-180.0, 180.0))) for _ in range(2)]
    alpha = float(round(rng.uniform(0.0, 360.0)))
    return [(joint, m[0], phi[0], phi[0]), (1.0, m[1], phi[1], phi[1])], alpha


def _top(d):
    """``[(theta_L, n_unstable, label)]`` of the branch ends at the top of the window."""
    P = pstar_to_P(d.pstar_max, S)
    out = []
    for lab, b in d.branches.items():
        ends = [k for k in {0, len(b.P) - 1} if abs(b.P[k] - P) < 1e-9 * P]
        assert len(ends) == 1, f"{lab} has {len(ends)} ends at the top"
        out.append((float(b.theta_L[ends[0]]), int(b.n_unstable[ends[0]]), lab))
    return sorted(out)


def _assert_same_equilibria(d, profile, kappa):
    """Every equilibrium of the independent shooting at the top of the window is the end of
    exactly one branch, with the same number of unstable eigenvalues, theta_L to 1e-6; none
    missing, none extra."""
    ref = ref_equilibria(pstar_to_P(d.pstar_max, S), np.radians(d.alpha_deg), profile, kappa)
    got = _top(d)
    assert len(got) == len(ref), (got, ref)
    for (t_ref, _, n_ref), (t, n, lab) in zip(ref, got, strict=True):
        # measured: <= 5.3e-11 over the eight diagrams here (N = 24 per segment against 600
        # RK4 steps per unit length, whose truncation it is); held to 1e-9, where the issue's
        # criterion, 1e-6, stood (2e4 times what is measured)
        assert abs(t - t_ref) < 1e-9 and n == n_ref, (lab, t, t_ref, n, n_ref)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_two_segment_diagrams_are_those_of_an_independent_shooting(seed):
    """The issue's criterion on inextensible two-segment beams drawn at random (seed fixed
    before any was run): the diagram's equilibria at the top of its window are exactly those
    of tests/magnetization_reference.py (its own profile, RK4 segment by segment, roots by
    Newton, stability by Sturm's oscillation count), with the same stability."""
    profile, alpha = _random_two_segment(seed)
    d = statics.branch_diagram(_beam(profile), alpha, 0.008, N=N)
    _assert_same_equilibria(d, profile, 0.0)


@pytest.mark.parametrize("profile, alpha, pstar", [
    # extensible (the stretch coupling mc^2 P^2/2S), three segments with a zero one
    ([(0.3, 1.2, 30, 30), (0.55, 0.0, 0, 0), (1.0, -0.7, 200, 200)], 130.0, 0.01),
    # a turning segment after a constant one
    ([(0.4, 1.0, 0, 0), (1.0, 1.0, 0, 270)], 250.0, 0.01),
])
def test_extensible_and_turning_profiles_match_the_shooting(profile, alpha, pstar):
    d = statics.branch_diagram(_beam(profile, extensible=True), alpha, pstar, N=N)
    _assert_same_equilibria(d, profile, 1.0 / S)


def test_small_field_response_is_the_closed_form():
    """At first order in P, theta'' = -P m sin(alpha - phi) on piecewise-constant segments has
    theta_L = P int zeta g and dy = P int (zeta - zeta^2/2) g in closed form
    (tests/magnetization_reference.small_P_tip): the collocation's derivatives at P = 0 (central
    differences at P = +-1e-4, error O(P^2)) agree to 2e-9 relative."""
    profile = [(0.2, 0.9, 45, 45), (0.6, -1.3, 0, 0), (1.0, 0.5, -120, -120)]
    beam = _beam(profile, extensible=True)
    alpha = np.radians(70.0)
    sys_ = Collocation(beam, grid_for(beam, 16), alpha=alpha)
    h = 1e-4
    obs = [sys_.observe(newton(sys_, np.zeros(sys_.n), P), P) for P in (h, -h)]
    dthl, ddy = ((obs[0][i] - obs[1][i]) / (2 * h) for i in (0, 2))
    thl0, dy0 = small_P_tip(alpha, profile)
    # measured: 2.2e-10 (theta_L) and 9.6e-11 (dy) relative: the O(h^2) of the differences
    assert abs(dthl - thl0) < 2e-9 * abs(thl0) and abs(ddy - dy0) < 2e-9 * abs(dy0)


def test_reversed_magnetization_is_the_field_turned_by_180_deg():
    """m -> -m changes the couple's sign, exactly as alpha -> alpha + 180 deg does (the stretch
    term has m^2 and the doubled angle): the same equilibria, the same stability. Each diagram
    is held to the independent shooting of its own profile at its own angle (the -m profile
    at 255 deg is computed by hmdyn as the mirrored beam at 105 deg), where the two diagrams
    were held to each other before: measured 5.3e-11 both, and the two shootings agree to
    1.3e-15 (the symmetry in the reference itself)."""
    profile = [(0.45, 1.0, 20, 20), (1.0, -0.8, 160, 160)]
    neg = [(t, -m, a, b) for t, m, a, b in profile]
    d1 = statics.branch_diagram(_beam(profile, True), 75.0, 0.015, N=N)
    d2 = statics.branch_diagram(_beam(neg, True), 255.0, 0.015, N=N)  # (mirrored, at 105)
    e1, e2 = _top(d1), _top(d2)
    assert len(e1) == 3 and [n for _, n, _ in e1] == [n for _, n, _ in e2]
    _assert_same_equilibria(d1, profile, 1.0 / S)
    _assert_same_equilibria(d2, neg, 1.0 / S)


def test_mirrored_profile_is_the_mirrored_field():
    """phi -> -phi with alpha -> -alpha mirrors every equilibrium (theta -> -theta): the
    diagram of the mirrored profile at 70 deg against the independent shooting of the profile
    itself at 290 deg (which integrates there, with no mirror), negated. (hmdyn's own diagram
    at 290 deg is that of the mirrored beam at 70 deg by construction.)"""
    profile = [(0.6, 1.1, 35, 35), (1.0, 0.9, -80, 10)]
    mirror = [(t, m, -a, -b) for t, m, a, b in profile]
    got = _top(statics.branch_diagram(_beam(mirror), 70.0, 0.008, N=N))
    ref = ref_equilibria(pstar_to_P(0.008, S), np.radians(290.0), profile, 0.0)
    ref = sorted((-t, n) for t, _, n in ref)
    assert len(got) == 3 and [n for _, n, _ in got] == [n for _, n in ref]
    # measured 2.8e-11 (the reference's RK4 truncation, as in the comparisons above)
    assert np.allclose([t for t, _, _ in got], [t for t, _ in ref], rtol=0, atol=1e-9)


def test_uniform_profile_written_out_is_the_default_beam():
    """The uniform profile, written as one segment or split into several equal ones, is the
    paper's beam itself (bit for bit: the same Beam, the same code; the scenario files too,
    tests/test_magnetization_scenario.py); on a grid split at arbitrary joints the paper's
    beam gives the same equilibria to the round-off floor."""
    for profile in ([(1.0, 1.0, 0, 0)], [(0.3, 1.0, 0, 0), (0.8, 1.0, 0, 0), (1.0, 1.0, 0, 0)]):
        assert _beam(profile, True) == Beam(S, True)
    beam = Beam(S, True)
    P, alpha = pstar_to_P(0.004, S), np.radians(170.0)
    one = Collocation(beam, BeamGrid(40), alpha=alpha)
    split = Collocation(beam, BeamGrid(20, (0.37, 0.81)), alpha=alpha)
    for s in statics.shooting.all_equilibria(P, alpha, beam):
        sh = statics.shooting.shoot(s, P, alpha, beam)
        th = sh.theta[:, 0]
        u1 = newton(one, np.interp(one.grid.zeta, sh.zeta, th)[1:-1], P)
        u2 = newton(split, split.grid.interior(np.interp(split.grid.zeta, sh.zeta, th)), P)
        o1, o2 = one.observe(u1, P), split.observe(u2, P)
        # measured: <= 9e-13 in theta_L, tip and energy; that is the round-off floor (single
        # grids of N = 48 and 64 differ by as much), so 1e-11 and not the floor itself
        assert np.allclose(o1, o2, rtol=0, atol=1e-11), (o1, o2)
        # the second variation's lowest eigenvalue (4 to 7 here), measured <= 3.9e-12 apart
        l1, l2 = (np.sort(np.linalg.eigvals(-c.G_u(u, P)).real)[0]
                  for c, u in ((one, u1), (split, u2)))
        assert abs(l1 - l2) < 1e-10 * max(1.0, abs(l1))


def _unsplit_equilibrium(beam, N, P, alpha, guess):
    """Eq. 18b of a programmed beam on ONE Chebyshev grid across its joints (what hmdyn does
    not do): the profile sampled at the nodes, Newton by hand."""
    grid = BeamGrid(N)
    mag = tuple(c[1:-1] for c in beam.magnetization.coefficients(grid.zeta))
    u = np.interp(grid.zeta, np.linspace(0, 1, guess.size), guess)[1:-1]
    for _ in range(40):
        du = np.linalg.solve(eq18b_jacobian(grid.D2E, u, P, alpha, beam, mag),
                             -eq18b(grid.D2E, u, P, alpha, beam, mag))
        u += du
        if np.max(np.abs(du)) < 1e-13:
            break
    return float(grid.E[-1] @ u)


def test_segmented_beam_converges_spectrally_in_N():
    """theta_L of the equilibrium from rest of an opposite-halves beam at alpha = 90 deg, P* =
    0.01, against the converged N = 40 per segment: per-segment grids gain orders of magnitude
    each time N doubles (spectral), one grid across the jump only a constant factor
    (algebraic, here first order: the couple jumps between two nodes)."""
    profile = [(0.5, 1.0, 0, 0), (1.0, -1.0, 0, 0)]
    beam = _beam(profile, extensible=True)
    P, alpha = pstar_to_P(0.01, S), np.radians(90.0)
    # the shape, from the independent shooting: the equilibrium with theta_L < 0 (from rest)
    (_, s, _), = [e for e in ref_equilibria(P, alpha, profile, 1.0 / S) if e[0] < 0]
    zs, hist = ref_shoot(s, P, alpha, profile, 1.0 / S, keep=True)[3]
    shape = hist[:, 0, 0]

    def split(N):
        sys_ = Collocation(beam, grid_for(beam, N), alpha=alpha)
        u0 = sys_.grid.interior(np.interp(sys_.grid.zeta, zs, shape))
        return float(sys_.grid.E[-1] @ newton(sys_, u0, P))

    ref = split(40)
    err = [abs(split(N) - ref) for N in (4, 8, 16)]
    one = [abs(_unsplit_equilibrium(beam, N, P, alpha, np.interp(np.linspace(0, 1, 2001), zs,
                                                                 shape)) - ref)
           for N in (16, 32, 64)]
    # measured: per segment 9.3e-4, 1.3e-7, 4.1e-13 (a gain of 7e3 from N = 4 to 8, then down
    # to the round-off floor: 2.6e-13 at N = 24 and 32); one grid across the jump 8.8e-2,
    # 4.4e-2, 2.2e-2 (a factor 2 per doubling: first order)
    assert err[0] / err[1] > 1e3 and err[1] > 1e-9 and err[2] < 1e-11
    assert all(1.5 < a / b < 3 for a, b in zip(one, one[1:], strict=False)) and one[2] > 1e-2


def test_labels_by_birth_at_a_symmetric_field():
    """Opposite halves along the axis at alpha = 0: the straight beam R is an equilibrium at
    every P and loses stability in a pitchfork (the tip half opposes the field), which gives
    birth to P1+ and P1- (theta_L > 0 and < 0, mirror images); the folds born later are F2..,
    numbered in order of P*."""
    d = statics.branch_diagram(_beam([(0.5, 1.0, 0, 0), (1.0, -1.0, 0, 0)]), 0.0, 0.01, N=N)
    assert d.labels()[:3] == ["R", "P1+", "P1-"]
    pf = [c for c in d.critical if c.kind == "pitchfork"]
    assert len(pf) == 1 and set(pf[0].branches) == {"R", "P1+", "P1-"}
    R, p1, m1 = (d.branches[k] for k in ("R", "P1+", "P1-"))
    assert np.all(np.abs(R.theta_L) < 1e-12) and R.n_unstable[-1] == 1
    # P1+ and P1- end on the independent shooting's two bent equilibria (+-2.6844967; measured
    # 1.0e-11, held to 1e-9; they were held to each other's mirror before)
    ref = ref_equilibria(pstar_to_P(0.01, S), 0.0, [(0.5, 1.0, 0, 0), (1.0, -1.0, 0, 0)], 0.0)
    bent = sorted(t for t, _, _ in ref if abs(t) > 1e-6)
    assert len(bent) == 2 and p1.theta_L[-1] > 0
    assert abs(p1.theta_L[-1] - bent[1]) < 1e-9 and abs(m1.theta_L[-1] - bent[0]) < 1e-9
    births = [c.P for c in d.critical if c.kind == "pitchfork" or any(
        b.endswith("a") for b in c.branches)]
    assert births == sorted(births)
