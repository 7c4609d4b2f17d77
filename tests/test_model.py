"""The semi-discrete beam of Eq. 16b (hmdyn.model.beam_model): Jacobians, mass operator, energies,
modes."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pickle  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from references import rayleigh_frequency_ratio  # noqa: E402

from hmdyn.model.beam_model import INERTIA_LEVELS, BeamModel  # noqa: E402
from hmdyn.model.cheb import BeamGrid  # noqa: E402
from hmdyn.model.physics import Beam, slenderness_to_S, torque  # noqa: E402

#: Euler-Bernoulli clamped-free roots beta_n (frequencies beta_n^2), Blevins (1979), Table 8-1
EB_BETA = np.array([1.8751040687, 4.6940911330, 7.8547574382])
PAPER_S = slenderness_to_S(20.5)


def smooth_fields(grid):
    """theta, omega, a at the interior nodes, each with f(0) = 0 and f'(1) = 0 (the BCs)."""
    z = grid.zeta[1:-1]
    s = lambda k: np.sin(0.5 * k * np.pi * z)  # noqa: E731
    return 1.2 * s(1) - 0.3 * s(3), s(1) + 0.5 * s(5), s(3) - 0.2 * s(1)


def random_state(model, rng):
    z = model.grid.zeta[1:-1]
    theta = 0.8 * np.sin(0.5 * np.pi * z) + 0.1 * rng.standard_normal(model.n)
    return model.pack(theta, 0.7 * rng.standard_normal(model.n))


def fd_jacobian(f, x, h=1e-6):
    """Central finite differences, column by column."""
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.column_stack(cols)


def rel_err(A, B):
    return np.max(np.abs(A - B)) / np.max(np.abs(B))


@pytest.mark.parametrize("inertia", INERTIA_LEVELS)
@pytest.mark.parametrize("extensible", [True, False])
def test_analytic_jacobians_match_finite_differences(inertia, extensible):
    rng = np.random.default_rng(7)
    model = BeamModel(Beam(300.0, extensible), BeamGrid(12), inertia, c_visc=0.3, eta=0.02)
    P, alpha = 4.0, 2.1  # a bent, non-equilibrium state in an oblique field
    y = random_state(model, rng)
    if not model.second_order:
        y = y[: model.n]
    J = model.rhs_jacobian(y, P, alpha)
    # central differences at h = 1e-6: measured <= 3.2e-10 (CVODE's) and 7.7e-10 (IDA's)
    # relative over the six models; 1e-8 is 13x that, 100x the differences' round-off
    assert rel_err(J, fd_jacobian(lambda v: model.rhs(v, P, alpha), y)) < 1e-8
    # the yp shortcut CVODE uses must give the same matrix
    assert np.allclose(model.rhs_jacobian(y, P, alpha, model.rhs(y, P, alpha)), J, rtol=1e-12)

    yp = model.rhs(y, P, alpha) + 0.2 * rng.standard_normal(y.size)  # off the solution too
    cj = 13.7
    JI = model.residual_jacobian(y, yp, P, alpha, cj)
    fd = fd_jacobian(lambda v: model.residual(v, yp, P, alpha), y)
    fd += cj * fd_jacobian(lambda v: model.residual(y, v, P, alpha), yp)
    assert rel_err(JI, fd) < 1e-8


@pytest.mark.parametrize("inertia", ["full", "translational"])
def test_force_mass_and_their_jacobians(inertia):
    rng = np.random.default_rng(3)
    model = BeamModel(Beam(300.0), BeamGrid(12), inertia, c_visc=0.1, eta=0.01)
    y = random_state(model, rng)
    th, om = model.split(y)
    P, alpha = 2.5, 1.0
    dth, dom = model.force_jacobian(th, om, P, alpha)
    # central differences at h = 1e-6: measured 3.0e-11 and 3.0e-9 relative (the omega
    # derivative is small beside the force: its differences' round-off); held to 3e-8. (The
    # derivative of M(theta) a is held through rhs_jacobian above: the mass_derivative that was
    # tested here was a copy of its formula that nothing in hmdyn called.)
    assert rel_err(dth, fd_jacobian(lambda v: model.force(v, om, P, alpha), th)) < 3e-8
    assert rel_err(dom, fd_jacobian(lambda v: model.force(th, v, P, alpha), om)) < 3e-8
    # the first-order form is [omega, M^-1 F] (Eq. 16b)
    acc = np.linalg.solve(model.mass(th), model.force(th, om, P, alpha))
    assert np.allclose(model.rhs(y, P, alpha), np.concatenate([om, acc]), rtol=1e-10)
    # the residual vanishes on the consistent yp
    yp = model.consistent_yp(y, P, alpha)
    assert np.max(np.abs(model.residual(y, yp, P, alpha))) < 1e-9 * np.max(np.abs(yp))


def test_power_balance_along_the_flow():
    """d(T + U*)/dtau = -(c int omega^2 + eta int omega_zeta^2) along the semi-discrete flow:
    checks the signs of every term of Eq. 16b and of the damping. An arbitrary smooth state
    is not compatible with the free end (the acceleration of Eq. 16b need not satisfy
    a_zeta(1) = 0), so the residual converges algebraically, about like N^-4."""
    rel = []
    for N in (12, 24, 48):
        m = BeamModel(Beam(20.0), BeamGrid(N), "full", c_visc=0.3, eta=0.02)
        th, om, _ = smooth_fields(m.grid)
        th, om = 0.3 * th, 0.5 * om
        P, alpha = 2.0, 1.0
        y = m.pack(th, om)
        yp = m.rhs(y, P, alpha)

        def energy(v, m=m, P=P, alpha=alpha):
            return m.kinetic_energy(v[: m.n], v[m.n :]) + m.potential_energy(v[: m.n], P, alpha)

        h = 1e-6
        dE = (energy(y + h * yp) - energy(y - h * yp)) / (2 * h)
        omf = m.full(om)
        loss = m.grid.w @ (0.3 * omf**2 + 0.02 * (m.grid.D @ omf) ** 2)
        rel.append(abs(dE + loss) / loss)
    assert rel[-1] < 1e-5
    assert rel[0] / rel[1] > 8 and rel[1] / rel[2] > 8


def test_mass_is_positive_definite_and_weighted_symmetric():
    """M(theta) of Eq. 16b: real positive spectrum; symmetric in the Clenshaw-Curtis inner
    product on smooth fields (to spectral accuracy: collocation is not exactly symmetric on
    arbitrary grid vectors); the kinetic energy is 1/2 <omega, M omega>."""
    asym = []
    for N in (12, 20, 32):
        model = BeamModel(Beam(200.0), BeamGrid(N))
        th, om, b = smooth_fields(model.grid)
        M = model.mass(th)
        lam = np.linalg.eigvals(M)
        assert np.all(np.abs(lam.imag) < 1e-12 * np.abs(lam).max())
        assert lam.real.min() > 0
        wi = model.grid.w[1:-1]
        s1, s2 = wi @ (om * (M @ b)), wi @ (b * (M @ om))
        asym.append(abs(s1 - s2) / abs(s1))
    assert asym[-1] < 1e-13 and asym[0] > asym[1] > asym[-1]  # spectral convergence

    # T from the quadrature formula (u_tau, v_tau by J0) against 1/2 <omega, M omega>: the
    # weighted sum runs over all nodes, and the tip row of M is (1/S) omega (K vanishes there)
    model = BeamModel(Beam(200.0), BeamGrid(32))
    th, om, _ = smooth_fields(model.grid)
    w = model.grid.w
    om_tip = model.full(om)[-1]
    half = 0.5 * (w[1:-1] @ (om * (model.mass(th) @ om)) + w[-1] * om_tip**2 / model.beam.S)
    assert model.kinetic_energy(th, om) == pytest.approx(half, rel=1e-12)
    # the compiled one-state form the solver's root function uses (kernels.kinetic_inertial),
    # against the same 1/2 <omega, M omega>: measured 5.6e-16 relative, held to 1e-12
    assert model.kinetic_of_state(model.pack(th, om)) == pytest.approx(half, rel=1e-12)
    # and its form with the kernel's arguments bound once (the rest detection's root function):
    # the same 1/2 <omega, M omega>; the overdamped flow (a first-order state, theta alone)
    # carries no kinetic energy at all
    assert model.kinetic_of_state_fn()(model.pack(th, om)) == pytest.approx(half, rel=1e-12)
    flow = BeamModel(Beam(200.0), BeamGrid(32), inertia="none", c_visc=1.0)
    assert flow.kinetic_of_state_fn()(th) == 0.0


def test_kinetic_energy_of_a_rigid_rotation():
    """A rigid rotation theta = const (ignoring the clamp) has u_tau^2 + v_tau^2 = omega^2
    zeta^2: T = omega^2 (1/S + 1/3) / 2 on a grid where theta is uniform at the nodes."""
    model = BeamModel(Beam(30.0), BeamGrid(16))
    # evaluate the quadrature formula directly on nodal values (bypassing the BC extension)
    grid, S = model.grid, model.beam.S
    thf = np.full(grid.N + 1, 0.7)
    omf = np.full(grid.N + 1, 2.0)
    ut = -(omf * np.sin(thf)) @ grid.J0.T
    vt = (omf * np.cos(thf)) @ grid.J0.T
    T = 0.5 * ((omf**2 / S + ut**2 + vt**2) @ grid.w)
    assert T == pytest.approx(0.5 * 4.0 * (1 / S + 1 / 3), rel=1e-13)


def test_potential_energy_is_the_static_force_potential():
    """-dU*/dtheta (weighted) is the static force of Eq. 18b up to the spectral error."""
    model = BeamModel(Beam(PAPER_S), BeamGrid(32))
    th, _, v = smooth_fields(model.grid)
    P, alpha = 5.0, 2.5
    h = 1e-6
    U = model.potential_energy
    dU = (U(th + h * v, P, alpha) - U(th - h * v, P, alpha)) / (2 * h)
    # the static force of Eq. 18b at all nodes, integrated against the variation; the boundary
    # term [theta_zeta v] vanishes by theta(0) = 0 and theta_zeta(1) = 0
    thf, vf, grid = model.full(th), model.full(v), model.grid
    F = grid.D2 @ thf + torque(thf, P, alpha, model.beam)
    assert dU == pytest.approx(-(grid.w @ (F * vf)), rel=1e-8)


def test_straight_beam_frequencies_match_euler_bernoulli():
    """P = 0: omega_n = beta_n^2 (Euler-Bernoulli) for translational inertia; rotary inertia
    (Eq. 16b, 1/S) lowers them by O(n^2 / S)."""
    eb = EB_BETA**2
    trans = BeamModel(Beam(PAPER_S), BeamGrid(20), "translational", 0.0, 0.0)
    f = trans.frequencies(np.zeros(trans.n), 0.0, 0.0)[:3]
    assert np.allclose(f, eb, rtol=1e-9)
    # full inertia at L/h = 50: the Rayleigh beam's first-order rotary correction (closed
    # form, tests/references.py), -7.7e-5, -5.4e-4 and -1.3e-3; the model's shifts are that
    # to 1.1e-4, 7.7e-4 and 1.9e-3 of the correction (its O(1/S^2) next term), held to 5e-3
    # of it (a 0.5 % band around Euler-Bernoulli stood here, 4 to 65 times the shifts)
    S50 = slenderness_to_S(50.0)
    full = BeamModel(Beam(S50), BeamGrid(20), "full", 0.0, 0.0)
    f = full.frequencies(np.zeros(full.n), 0.0, 0.0)[:3]
    shift = np.array([rayleigh_frequency_ratio(b, S50) for b in EB_BETA]) - 1.0
    assert np.all(f < eb)
    np.testing.assert_allclose(f / eb - 1.0, shift, rtol=5e-3)
    # the rotary correction grows with the mode number and shrinks like 1/S
    paper = BeamModel(Beam(PAPER_S), BeamGrid(20), "full", 0.0, 0.0)
    big = BeamModel(Beam(100 * PAPER_S), BeamGrid(20), "full", 0.0, 0.0)
    fp = paper.frequencies(np.zeros(paper.n), 0.0, 0.0)[:3]
    fb = big.frequencies(np.zeros(big.n), 0.0, 0.0)[:3]
    assert np.all(np.diff(1 - fp / eb) > 0)
    assert np.allclose((1 - fb / eb) * 100, 1 - fp / eb, rtol=0.02)


def test_frequencies_converge_spectrally_in_N():
    errs = []
    for N in (6, 8, 10, 12):
        m = BeamModel(Beam(PAPER_S), BeamGrid(N), "translational", 0.0, 0.0)
        errs.append(abs(m.frequencies(np.zeros(m.n), 0.0, 0.0)[1] / EB_BETA[1] ** 2 - 1))
    assert errs[-1] < 1e-8
    assert all(b < a / 10 for a, b in zip(errs, errs[1:], strict=False))


def test_damping_ratios():
    """Viscous c: zeta_1 = c <phi, phi> / (2 omega_1 <phi, M phi>); Kelvin-Voigt eta damps the
    high modes (zeta ~ eta omega / 2), overdamping the top of the Chebyshev spectrum."""
    th0 = None
    m = BeamModel(Beam(PAPER_S), BeamGrid(16), "full", c_visc=0.1, eta=0.0)
    th0 = np.zeros(m.n)
    wn, zr = m.damping_ratios(th0, 0.0, 0.0)
    Mm, C, K = m.linearize(th0, 0.0, 0.0)
    lam, V = np.linalg.eig(np.linalg.solve(Mm, K))
    phi = V[:, np.argmin(lam.real)].real
    wi = m.grid.w[1:-1]
    w1 = np.sqrt(lam.real.min())
    predicted = 0.1 * (wi @ phi**2) / (2 * w1 * (wi @ (phi * (Mm @ phi))))
    # the undamped Euler-Bernoulli value 1.8751^2 (Blevins), to 5e-4: measured +1.6e-4 at
    # S = 5043 (the rotary-inertia and damping corrections are O(1/S))
    assert wn[0] == pytest.approx(EB_BETA[0] ** 2, rel=5e-4)
    # first-order perturbation of the undamped mode: measured 3.6e-3 off (zeta^2 terms)
    assert zr[0] == pytest.approx(predicted, rel=1e-2)
    kv = BeamModel(Beam(PAPER_S), BeamGrid(16), "full", c_visc=0.0, eta=0.01)
    wn, zr = kv.damping_ratios(th0, 0.0, 0.0)
    # Kelvin-Voigt damping is eta times the stiffness, so each undamped mode stays a mode
    # and zeta = eta omega / 2 holds exactly: measured 1.7e-10 (the eigensolver's round-off;
    # the 5 % held here before could not fail)
    assert zr[0] == pytest.approx(0.01 * wn[0] / 2, rel=1e-8)
    assert zr.max() >= 1.0  # overdamped high modes


def test_static_equilibrium_and_energy_minimum():
    """A Newton solve of the discrete Eq. 18b (alpha = 90 deg, P* = 0.004, L/h = 20.5) is a
    stable minimum of U*: positive Hessian spectrum, zero static force, and the equilibrium
    the paper's shooting finds (the only one at this field; theta_L to 1e-8, measured 3e-10,
    the N = 16 discretisation)."""
    from hmdyn.statics import shooting

    m = BeamModel(Beam(PAPER_S), BeamGrid(16))
    P = m.beam.P(0.004)
    z = m.grid.zeta[1:-1]
    th = m.equilibrium(np.sin(0.5 * np.pi * z), P, np.pi / 2)
    assert np.max(np.abs(m.static_force(th, P, np.pi / 2))) < 1e-9
    assert np.linalg.eigvals(-m.static_jacobian(th, P, np.pi / 2)).real.min() > 0
    (s,) = shooting.all_equilibria(P, np.pi / 2, m.beam)
    tip = shooting.shoot(s, P, np.pi / 2, m.beam).theta[-1, 0]
    assert m.full(th)[-1] == pytest.approx(tip, abs=1e-8)
    with pytest.raises(RuntimeError, match="did not converge"):
        m.equilibrium(np.full(m.n, np.nan), P, np.pi / 2, maxiter=3)


def test_options_are_validated_with_a_hint():
    with pytest.raises(ValueError, match="did you mean 'translational'"):
        BeamModel(Beam(100.0), BeamGrid(8), "translationl")
    with pytest.raises(ValueError, match="needs"):
        BeamModel(Beam(100.0), BeamGrid(8), "none", c_visc=0.0, eta=0.0)
    with pytest.raises(ValueError, match="c_visc"):
        BeamModel(Beam(100.0), BeamGrid(8), c_visc=-1.0)


def test_model_is_picklable_and_pure():
    m = BeamModel.create(PAPER_S, 12, inertia="full", c_visc=0.2, eta=0.01)
    y = random_state(m, np.random.default_rng(1))
    f = m.rhs(y, 3.0, 1.0)
    m2 = pickle.loads(pickle.dumps(m))
    assert m2 == m
    assert np.array_equal(m2.rhs(y, 3.0, 1.0), f)
    assert np.array_equal(m.rhs(y, 3.0, 1.0), f)  # no state carried between calls
    assert "_KR" not in pickle.loads(pickle.dumps(m)).__dict__  # caches are not pickled


@pytest.mark.parametrize("programmed", [False, True])
@pytest.mark.parametrize("extensible", [True, False])
def test_physics_terms_are_the_derivatives_they_claim(extensible, programmed):
    """Each derivative of the magnetic couple (Eq. 18b) against central differences of the
    term it differentiates, at angles and fields away from any symmetry (the statics' Newton,
    pitchfork and fold systems use them; a sign or a factor wrong there went through the
    model's tests, issue 21), for the paper's uniform beam and for a programmed magnetization
    (``mag = (m cos phi, m sin phi)`` per point, with m != 1 and phi != 0 so that neither
    drops out). kappa = 1/S is taken large (S = 5) so that the stretch terms carry weight:
    0.5 P^2 kappa ~ 5 beside P ~ 7 here (at S = 50 a wrong factor on them hid below the
    tolerance). Central differences with h = 1e-5 are exact to h^2/6 |f'''| ~ 1e-9 relative;
    measured 9.9e-11 relative to the largest value at most, held to 1e-9."""
    from hmdyn.model import physics as ph

    beam = Beam(5.0, extensible)
    th = np.array([-2.3, -0.4, 0.3, 1.1, 2.9])
    if programmed:
        phi, m = np.array([0.4, 0.4, -0.9, -0.9, 1.7]), np.array([0.7, 0.7, 1.3, 1.3, 0.4])
        mag = (m * np.cos(phi), m * np.sin(phi))
    else:
        mag = None
    P, a, h = 7.3, 2.2, 1e-5

    def d(f, x):  # central difference
        return (f(x + h) - f(x - h)) / (2 * h)

    checks = [
        (ph.torque_dtheta(th, P, a, beam, mag), d(lambda t: ph.torque(t, P, a, beam, mag), th)),
        (ph.torque_dtheta2(th, P, a, beam, mag),
         d(lambda t: ph.torque_dtheta(t, P, a, beam, mag), th)),
        (ph.torque_dP(th, P, a, beam, mag), d(lambda p: ph.torque(th, p, a, beam, mag), P)),
        (ph.torque_dtheta_dP(th, P, a, beam, mag),
         d(lambda p: ph.torque_dtheta(th, p, a, beam, mag), P)),
        (ph.torque_dalpha(th, P, a, beam, mag), d(lambda x: ph.torque(th, P, x, beam, mag), a)),
        (ph.torque(th, P, a, beam, mag),
         -d(lambda t: ph.energy_density(t, P, a, beam, mag), th)),
        (ph.hessian_potential(th, P, a, beam, mag), -ph.torque_dtheta(th, P, a, beam, mag)),
    ]
    for got, want in checks:
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.max(np.abs(want)))
    # the strain of Eq. 18a in closed form: P/S m cos(phi) cos(a - theta), none when
    # inextensible
    mc = 1.0 if mag is None else mag[0]
    np.testing.assert_allclose(ph.strain(th, P, a, beam, mag),
                               (P / 5.0) * mc * np.cos(a - th) if extensible else 0.0,
                               rtol=1e-15)
    # Eq. 15 inverted: L/h = sqrt(S / 12), so S = 12 (L/h)^2 comes back
    assert ph.S_to_slenderness(12.0 * 20.5**2) == pytest.approx(20.5, rel=1e-15)
    assert ph.S_to_slenderness(ph.slenderness_to_S(7.0)) == pytest.approx(7.0, rel=1e-15)


def test_the_field_conversion_and_the_default_beam():
    """Eq. 15: P = S P* / 3, for numbers and arrays alike, and back; the paper's beam is
    extensible unless asked otherwise (Sec. 2)."""
    from hmdyn.model.physics import P_to_pstar, pstar_to_P

    assert pstar_to_P(0.004, 5043.0) == pytest.approx(0.004 * 5043.0 / 3.0, rel=1e-15)
    np.testing.assert_allclose(pstar_to_P(np.array([0.001, 0.02]), 300.0), [0.1, 2.0],
                               rtol=1e-15)
    np.testing.assert_allclose(P_to_pstar(np.array([0.1, 2.0]), 300.0), [0.001, 0.02],
                               rtol=1e-15)
    assert P_to_pstar(2.0, 300.0) == pytest.approx(0.02, rel=1e-15)  # a number alike
    assert Beam(100.0).extensible and Beam(100.0).kappa == 0.01
    assert Beam(100.0, extensible=False).kappa == 0.0


def test_state_layout_and_its_checks():
    """The state is theta at the n interior nodes, then omega for the models with inertia
    (2n values); the overdamped model's state is theta alone (n), and it has no kinetic
    energy: 0 for one state, a row of zeros for a history. A theta of the wrong length is a
    ValueError naming both lengths."""
    for inertia, size in (("full", 2), ("translational", 2), ("none", 1)):
        m = BeamModel(Beam(PAPER_S), BeamGrid(12), inertia, c_visc=0.3, eta=0.01)
        assert m.n == 11 and m.n_states == size * 11
        assert m.pack(np.ones(11)).shape == (size * 11,)
        with pytest.raises(ValueError, match="theta must have 11 interior values, got 12"):
            m.pack(np.ones(12))
    T1 = m.kinetic_energy(np.ones(11), None)
    Tk = m.kinetic_energy(np.ones((4, 11)), None)
    assert np.shape(T1) == () and T1 == 0.0 and Tk.shape == (4,) and not Tk.any()
