"""The paper's RK4 shooting against scipy's solve_bvp and against the Chebyshev statics."""

import numpy as np
import pytest
from references import FOLD1_PSTAR_170, FOLD2_PSTAR_170, FOLD_ALPHA
from scipy.integrate import solve_bvp
from scipy.optimize import fsolve

from hmdyn import statics
from hmdyn.model.physics import Beam, pstar_to_P, torque
from hmdyn.statics import shooting


def _bvp(P, alpha, beam, theta_guess):
    z = np.linspace(0, 1, 201)

    def f(x, y):
        return np.vstack([y[1], -torque(y[0], P, alpha, beam)])

    def bc(ya, yb):
        return np.array([ya[0], yb[1]])

    y0 = np.vstack([theta_guess(z), np.gradient(theta_guess(z), z)])
    sol = solve_bvp(f, bc, z, y0, tol=1e-10, max_nodes=100000)
    assert sol.success, sol.message
    return sol


@pytest.mark.parametrize("alpha_deg, pstar, guess", [
    (90.0, 0.004, lambda z: 1.0 * (z - z**2 / 2)),       # B2 under a perpendicular field
    (170.0, 0.006, lambda z: -3.0 * (z - z**2 / 2)),      # B3
])
def test_shooting_matches_solve_bvp(paper_beam, alpha_deg, pstar, guess):
    P, a = pstar_to_P(pstar, paper_beam.S), np.radians(alpha_deg)
    sol = _bvp(P, a, paper_beam, guess)
    s = shooting.solve(P, a, paper_beam, float(sol.sol(0.0)[1]))
    sh = shooting.shoot(s, P, a, paper_beam)
    # measured 1.9e-13 and 2.2e-13 (solve_bvp's collocation at tol 1e-10 and the RK4 agree far
    # below that tolerance); held to 1e-11 (1e-7 stood here); the shot's own residual 4.7e-14
    assert np.max(np.abs(sh.theta[:, 0] - sol.sol(sh.zeta)[0])) < 1e-11
    assert abs(sh.residual[0]) < 1e-12


def test_shooting_tip_and_energy_match_collocation(paper_beam):
    a, ps = np.radians(170.0), 0.006
    P = pstar_to_P(ps, paper_beam.S)
    th = statics.equilibrium(paper_beam, 170.0, ps, "B3")
    sysc = statics.Collocation(paper_beam, statics.BeamGrid(len(th) - 1), alpha=a)
    thL, dx, dy, U = sysc.observe(th[1:-1], P)
    s = shooting.solve(P, a, paper_beam, float(sysc.grid.D[0] @ th))
    q = shooting.tip_quad(s, P, a, paper_beam)
    # measured 4.5e-13 (tip) and 2.6e-10 (energy: the quadrature of the shot's RK4 energy
    # density); held to 1e-11 and 1e-8
    assert q == pytest.approx((thL, dx, dy), abs=1e-11)
    assert shooting.energy_quad(s, P, a, paper_beam) == pytest.approx(U, abs=1e-8)


def _born_between(beam, alpha, pstar_below, pstar_above):
    """Mean ``s`` of the two shooting roots present at ``pstar_above`` but not below: a seed
    for the fold between, found by the shooting scan alone (no collocation)."""
    below = shooting.all_equilibria(pstar_to_P(pstar_below, beam.S), alpha, beam)
    above = shooting.all_equilibria(pstar_to_P(pstar_above, beam.S), alpha, beam)
    assert above.size == below.size + 2
    new = list(above)
    for s in below:  # each old root continues as its nearest new one
        new.pop(int(np.argmin(np.abs(np.array(new) - s))))
    return float(np.mean(new))


def test_folds_at_170_by_shooting_alone(paper_beam):
    """Both folds at 170 deg by the paper's method from seeds of its own scan: they equal the
    collocation's critical points to 1e-10 relative (measured 3e-13 and 1.8e-12) and the
    critical-point table of docs/validation.md (0.0020502358, 0.0156429411)."""
    a = np.radians(170.0)
    cps = statics.critical_points(paper_beam, 170.0, 2)
    seeds = [(0.0020, 0.0022), (0.0155, 0.0158)]
    for cp, (lo, hi), table in zip(cps, seeds, (FOLD1_PSTAR_170, FOLD2_PSTAR_170),
                                     strict=True):
        s0 = _born_between(paper_beam, a, lo, hi)
        _, P = shooting.fold(pstar_to_P(hi, paper_beam.S), s0, a, paper_beam)
        pstar = paper_beam.pstar(P)
        assert lo < pstar < hi
        assert pstar == pytest.approx(cp.pstar, rel=1e-10)
        assert pstar == pytest.approx(table, abs=5e-11)  # the table's last digit


def test_main_job_fold_angle_by_shooting(paper_beam):
    """The B3 fold the main job passes (P* = 0.004), located in alpha by shooting alone: Newton
    (scipy fsolve) on theta'(1) = 0, d theta'(1)/ds = 0 in (s, alpha) from the B3 root of the
    scan at 126 deg. It is 125.1831631 deg; the collocation's fold along the field program
    (statics.track_program, N = 40) agrees to 1e-9 deg (measured 4.5e-11)."""
    P, a0 = pstar_to_P(0.004, paper_beam.S), np.radians(126.0)
    s = shooting.all_equilibria(P, a0, paper_beam)
    tips = [shooting.shoot(si, P, a0, paper_beam).theta[-1, 0] for si in s]
    n = shooting.default_steps(P)

    def fold(v):
        sh = shooting.shoot(v[0], P, v[1], paper_beam, n)
        return [sh.residual[0], sh.dresidual_ds[0]]

    (s_f, a_f), info, ok, msg = fsolve(fold, [s[int(np.argmin(tips))], a0], xtol=1e-13,
                                       full_output=True)
    assert ok == 1, msg
    alpha_fold = np.degrees(a_f)
    assert alpha_fold == pytest.approx(FOLD_ALPHA, abs=1e-7)  # its printed digits
    th = statics.equilibrium(paper_beam, 130.0, 0.004, "B3")
    tr = statics.track_program(paper_beam, 40, [(0, 130, 0.004), (1, 120, 0.004)], th)
    assert tr.fold["alpha_deg"] == pytest.approx(alpha_fold, abs=1e-9)


def test_all_equilibria_counts_every_branch(paper_beam, diagram170):
    """Every equilibrium the paper's shooting finds at P* = 0.02 ends a traced branch."""
    P = pstar_to_P(0.02, paper_beam.S)
    s = shooting.all_equilibria(P, np.radians(170.0), paper_beam)
    tips = sorted(shooting.shoot(si, P, np.radians(170.0), paper_beam).theta[-1, 0] for si in s)
    ends = sorted(b.theta_L[np.argmax(b.pstar)] for b in diagram170.branches.values())
    assert len(tips) == 5
    assert np.allclose(tips, ends, rtol=0, atol=5e-10)  # measured 3.9e-11 (1e-8 stood here)


def test_s_bound_contains_every_root():
    """The first-integral bound on |theta'(0)| holds for equilibria found without it: the
    collocation's continuation finds five at 120 deg, P* = 0.05, the largest |theta'(0)| is
    15.91 against the bound 18.37, and the shooting scan inside the bound finds the same five
    (theta'(0) equal to 1e-5; measured 2.3e-6, the spectral derivative at the clamp, N = 40)."""
    beam = Beam(5043.0)
    P = pstar_to_P(0.05, beam.S)
    eq = statics.equilibria(beam, 120.0, 0.05)
    s_colloc = np.sort([statics.BeamGrid(len(th) - 1).D[0] @ th for _, th in eq])
    assert len(eq) == 5 and np.all(np.abs(s_colloc) < shooting.s_bound(P, beam))
    s = shooting.all_equilibria(P, np.radians(120.0), beam)
    np.testing.assert_allclose(s, s_colloc, rtol=0, atol=1e-5)


def _rk4_numpy(s, P, alpha, beam, n):
    """Classical RK4 of Eq. 20 and its Jacobi field written out here in numpy over the fan
    (the independent reference of the compiled kernel): theta'' = -torque,
    y'' = -torque_theta y, from theta = 0, theta' = s, y = 0, y' = 1."""
    from hmdyn.model.physics import torque_dtheta

    def f(x):
        return np.array([x[1], -torque(x[0], P, alpha, beam), x[3],
                         -torque_dtheta(x[0], P, alpha, beam) * x[2]])

    h = 1.0 / n
    x = np.array([np.zeros_like(s), s, np.zeros_like(s), np.ones_like(s)])
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    return x


@pytest.mark.parametrize("slenderness, extensible, pstar, alpha_deg", [
    (20.5, True, 0.004, 170.0), (100.0, True, 0.1, 90.0), (20.5, False, 0.02, 123.4)])
def test_compiled_shooting_is_the_rk4_of_eq20(slenderness, extensible, pstar, alpha_deg):
    """The compiled fan of shots (hmdyn.statics.shooting_kernel) against RK4 written in numpy
    here, at P = 6.7 .. 4000: the same method, so the same numbers. Measured: identical to the
    last bit here (glibc sin/cos on both sides); 1e-12 relative leaves room for a numpy whose
    sin/cos differ from libm's in the last bit (SIMD builds) over 1000 steps."""
    from hmdyn.model.physics import slenderness_to_S

    beam = Beam(slenderness_to_S(slenderness), extensible)
    P, a = pstar_to_P(pstar, beam.S), np.radians(alpha_deg)
    s = np.linspace(-1.0, 1.0, 9) * shooting.s_bound(P, beam)
    sh = shooting.shoot(s, P, a, beam, 1000)
    ref = _rk4_numpy(s, P, a, beam, 1000)
    for got, want in zip((sh.theta[-1], sh.dtheta[-1], sh.y[-1], sh.dy[-1]), ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
    # the cheap scan's residual is the same integration without the Jacobi field
    np.testing.assert_array_equal(shooting.end_residual(s, P, a, beam, 1000), sh.dtheta[-1])


def test_compiled_shooting_continues_stretch_by_stretch(paper_beam):
    """The kernel continues from the state it is given (a beam whose couple changes along it
    is integrated stretch by stretch): two halves of 500 steps are the 1000-step shot exactly
    (the same operations in the same order)."""
    from hmdyn.statics.shooting_kernel import rk4_fan

    P, a = pstar_to_P(0.006, paper_beam.S), np.radians(170.0)
    kap = paper_beam.kappa
    s = np.array([-3.0, 0.5, 2.0])
    whole = shooting.shoot(s, P, a, paper_beam, 1000)
    x = np.array([np.zeros(3), s, np.zeros(3), np.ones(3)])
    hist = np.empty((1001, 4, 3))
    hist[0] = x
    for row0 in (0, 500):
        rk4_fan(x, P, 0.5 * P * P * kap, P, P * P * kap, a, 1.0 / 1000, 500, True, hist, row0)
    np.testing.assert_array_equal(hist[:, 0], whole.theta)
    np.testing.assert_array_equal(hist[:, 3], whole.dy)


def test_every_equilibrium_at_a_strong_field_is_found_where_roots_are_steep(paper_beam):
    """At P* = 0.1, alpha = 90 deg two of the seven equilibria are steep roots of theta'(1; s)
    (through +-25 within 2e-4 of s) beside a flat one, 0.026 apart, inside one scan interval
    (0.043): a free Newton step from the scan's guess landed on the flat neighbour, and 5 were
    reported. Each root is now its own bracket's. Reference: the branch diagram (continuation
    of the collocation, another method) ends on seven equilibria there; their tips agree with
    the shots' to the diagram's own discretisation error at P = 168 (measured 8.8e-6 rad)."""
    P, alpha = pstar_to_P(0.1, paper_beam.S), np.radians(90.0)
    s = shooting.all_equilibria(P, alpha, paper_beam)
    n = shooting.default_steps(P)
    tips = np.sort([float(np.ravel(shooting.shoot(x, P, alpha, paper_beam, n).theta)[-1])
                    for x in s])
    d = statics.branch_diagram(paper_beam, 90.0, 0.1)
    ends = np.sort([b.theta_L[k] for b in d.branches.values() for k in {0, len(b.P) - 1}
                    if abs(b.pstar[k] - 0.1) < 1e-12])
    assert len(s) == len(ends) == 7
    np.testing.assert_allclose(tips, ends, atol=2e-5)


@pytest.mark.parametrize("delta", [1e-4, 1e-6])
def test_a_root_pair_closer_than_the_scan_spacing_is_found(paper_beam, delta):
    """delta deg before B3's fold (FOLD_ALPHA, by shooting) B3 and its unstable partner are
    two roots of theta'(1; s) only sqrt(delta) apart: at 1e-6 deg 7.6e-4 in s, inside one scan
    interval (0.0064), with no sign change between the scan's shots; the scan's refinement of
    the dips of |theta'(1)| finds them. Past the fold there is only B2. The pair's spacing
    follows the fold's normal form, proportional to sqrt(delta): against the spacing at 1e-2
    deg, sqrt(delta / 1e-2) (measured within 0.6 %; 2 % allowed, the next term of the normal
    form at 1e-2 deg)."""
    P = pstar_to_P(0.004, paper_beam.S)
    s = shooting.all_equilibria(P, np.radians(FOLD_ALPHA + delta), paper_beam)
    assert len(s) == 3
    ref = shooting.all_equilibria(P, np.radians(FOLD_ALPHA + 1e-2), paper_beam)
    ratio = (s[1] - s[0]) / (ref[1] - ref[0])
    assert ratio == pytest.approx(np.sqrt(delta / 1e-2), rel=2e-2)
    assert len(shooting.all_equilibria(P, np.radians(FOLD_ALPHA - delta), paper_beam)) == 1


def test_the_scan_guesses_by_a_secant_inside_each_bracket(paper_beam):
    """shooting.scan's guesses are the secant roots of the coarse residual between the two
    shots of each sign change: at 170 deg, P* = 0.004 (three equilibria) they lie within
    1e-2 of a scan spacing of the polished roots (measured 2.2e-4 spacings: the coarse RK4's
    error; a secant over two spacings instead of one misses by 0.27)."""
    P, alpha = pstar_to_P(0.004, paper_beam.S), np.radians(170.0)
    guess, lo, hi = shooting.scan(P, alpha, paper_beam, brackets=True)
    roots = shooting.all_equilibria(P, alpha, paper_beam)
    spacing = 2.0 * shooting.s_bound(P, paper_beam) / 1200
    assert guess.size == roots.size == 3
    assert np.all(np.abs(np.sort(guess) - roots) < 1e-2 * spacing)
    assert np.all((lo < guess) & (guess < hi))


def test_programmed_profile_equilibria_are_those_of_an_independent_shooting():
    """A three-segment extensible profile (the middle one unmagnetized) at 130 deg, P* = 0.01:
    all_equilibria (RK4 segment by segment, each root polished inside its bracket) finds
    exactly the equilibria of tests/magnetization_reference.py (its own RK4 of the generalised
    Eq. 18b, Newton, stability by Sturm's count) with the same Morse index: s to 1e-9
    (measured 1.1e-10) and theta_L to 1e-9 (measured 1.3e-11; the two RK4s' step counts). A
    guess whose bracket misses its root (the coarse scan's error) is found by the free Newton
    that follows the bracketed one: measured 9.0e-9 from the reference at 200 RK4 steps (their
    truncation), held to 1e-7."""
    from magnetization_reference import equilibria as ref_equilibria

    from hmdyn.model.magnetization import Magnetization
    from hmdyn.model.physics import slenderness_to_S

    S = slenderness_to_S(20.5)
    profile = [(0.3, 1.2, 30, 30), (0.55, 0.0, 0, 0), (1.0, -0.7, 200, 200)]
    beam = Beam(S, True, Magnetization.of([(t, m, (a, b)) for t, m, a, b in profile]))
    P, alpha = pstar_to_P(0.01, S), np.radians(130.0)
    ref = ref_equilibria(P, alpha, profile, 1.0 / S)
    s = shooting.all_equilibria(P, alpha, beam)
    theta_L = [shooting.shoot(x, P, alpha, beam).theta[-1, 0] for x in s]
    np.testing.assert_allclose(s, [r[1] for r in ref], rtol=0, atol=1e-9)
    np.testing.assert_allclose(theta_L, [r[0] for r in ref], rtol=0, atol=1e-9)
    assert list(shooting.morse_index(s, P, alpha, beam)) == [r[2] for r in ref]
    off = shooting.solve_bracketed(P, alpha, beam, s + 0.05, s + 0.02, s + 0.08, maxiter=8,
                                   n_steps=200)
    np.testing.assert_allclose(off, s, rtol=0, atol=1e-7)


@pytest.mark.parametrize("x, a, v", [(np.array([0.0, 0.25, 0.5]), 4.0, (0.3, 0.1)),
                                     (np.array([-2.0, 1.0, 5.0]), -0.5, (0.7, -3.0)),
                                     (np.array([1.0, 1.5, 2.0]), 2.0, (0.2, 1.0))])
def test_the_scan_s_parabola_has_its_vertex_where_the_closed_form_puts_it(x, a, v):
    """The dip refinement's parabola through three samples of y = a (x - xv)^2 + yv: its
    vertex (xv, yv), or the nearer end of the samples' span where the vertex lies outside
    (the last case: 0.2 left of [1, 2], so x = 1, y = a 0.8^2 + 1). Exact up to round-off
    (measured 2e-16)."""
    y = a * (x - v[0]) ** 2 + v[1]
    xv, yv = shooting.parabola_extremum(*x, *y)
    x_exp = min(max(v[0], x[0]), x[2])
    assert xv == pytest.approx(x_exp, abs=1e-14)
    assert yv == pytest.approx(a * (x_exp - v[0]) ** 2 + v[1], abs=1e-14)


def test_a_programmed_beam_s_shot_records_its_rk4_nodes(paper_beam):
    """Segment by segment, a shot's nodes are each segment's equal steps, the joints and the
    tip exactly (their own values, not a sum of steps): for joints at 0.25 and 0.625 and 40
    steps, 40 l steps of each segment of length l (10, 15, 15; lengths exact in binary)."""
    from hmdyn.model.magnetization import Magnetization

    beam = Beam(paper_beam.S, True, Magnetization.of([(0.25, 1.0, (0.0, 0.0)),
                                                      (0.625, -1.0, (0.0, 0.0)),
                                                      (1.0, 0.5, (30.0, 30.0))]))
    sh = shooting.shoot(1.0, pstar_to_P(0.004, beam.S), np.radians(90.0), beam, 40)
    expect = np.concatenate([[0.0]] + [np.linspace(a, b, m + 1)[1:] for a, b, m in
                                      [(0.0, 0.25, 10), (0.25, 0.625, 15), (0.625, 1.0, 15)]])
    np.testing.assert_allclose(sh.zeta, expect, rtol=0, atol=1e-15)
    assert sh.zeta[10] == 0.25 and sh.zeta[25] == 0.625 and sh.zeta[-1] == 1.0
