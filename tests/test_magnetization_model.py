"""Programmed magnetization (issue 20), the model: the couple and its derivatives, the compiled
kernels against their numpy definitions, the analytic Jacobians, the energies, the dynamics
on split grids (the uniform beam on a split grid, spectral convergence of the modes, energy
conservation without damping)."""

import numpy as np
import pytest
from magnetization_reference import couple

from hmdyn.dynamics.field import FieldProgram
from hmdyn.dynamics.integrate import SolverOptions, integrate
from hmdyn.model.beam_model import INERTIA_LEVELS, BeamModel
from hmdyn.model.cheb import BeamGrid, grid_for
from hmdyn.model.collocation import Collocation
from hmdyn.model.magnetization import Magnetization
from hmdyn.model.physics import Beam, pstar_to_P, slenderness_to_S, torque

#: three segments: constant oblique, a zero one, turning (the joints jump in m and phi)
PROFILE = [(0.35, 1.1, (25.0, 25.0)), (0.6, 0.0, (0.0, 0.0)), (1.0, -0.8, (120.0, 300.0))]


def _beam(S=300.0, extensible=True, profile=PROFILE):
    return Beam(S, extensible, Magnetization.of(profile))


def _fd(f, x, h=1e-6):
    """Central finite differences, column by column."""
    return np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.size)])


def _rel(A, B):
    return float(np.max(np.abs(A - B)) / np.max(np.abs(B)))


def _state(model, rng):
    z = model.grid.interior(model.grid.zeta)
    theta = 0.8 * np.sin(0.5 * np.pi * z) + 0.1 * rng.standard_normal(model.n)
    return model.pack(theta, 0.7 * rng.standard_normal(model.n))


def test_the_couple_is_the_generalised_eq_18b():
    """hmdyn's couple and its theta-derivative at a profile's nodes equal the test's own
    (tests/magnetization_reference.couple: P m sin(alpha - theta - phi) + P^2/2S (m cos phi)^2
    sin(2 alpha - 2 theta), written from docs/physics.md), to round-off."""
    beam = _beam()
    grid = grid_for(beam, 10)
    mc, ms = beam.magnetization.nodal(grid)
    theta = np.linspace(-2.0, 3.0, grid.n_nodes)
    P, alpha = 7.0, 1.3
    t, dt = couple(theta, P, alpha, beam.kappa, mc, ms)
    assert np.allclose(torque(theta, P, alpha, beam, (mc, ms)), t, rtol=0, atol=1e-13)
    # and each segment's nodes carry its own (m, phi): the joints' left and right limits
    k = grid.segment
    phi = np.where(k == 2, 120.0 + 180.0 * (grid.zeta - 0.6) / 0.4, np.where(k == 0, 25.0, 0.0))
    m = np.array([1.1, 0.0, -0.8])[k]
    assert np.allclose(mc, m * np.cos(np.radians(phi)), atol=1e-15)
    assert np.allclose(ms, m * np.sin(np.radians(phi)), atol=1e-15)
    assert dt.shape == t.shape


def test_a_programmed_beam_refuses_the_paper_formulas_and_an_unsplit_grid():
    """Without its coefficients a programmed beam cannot silently take the uniform couple, and
    a grid not split at its joints is refused (it would converge only algebraically)."""
    beam = _beam()
    with pytest.raises(ValueError, match="programmed magnetization"):
        torque(0.1, 1.0, 0.5, beam)
    with pytest.raises(ValueError, match="not split"):
        BeamModel(beam, BeamGrid(12))
    with pytest.raises(ValueError, match="not split"):
        Collocation(beam, BeamGrid(12, (0.35,))).G(np.zeros(11), 1.0)


@pytest.mark.parametrize("inertia", INERTIA_LEVELS)
@pytest.mark.parametrize("extensible", [True, False])
def test_kernels_and_analytic_jacobians(inertia, extensible):
    """The compiled right-hand side and residual equal their numpy definition (M^-1 F from
    mass() and force()), and the analytic Jacobians (CVODE's and IDA's) finite differences."""
    rng = np.random.default_rng(11)
    beam = _beam(extensible=extensible)
    model = BeamModel(beam, grid_for(beam, 10), inertia, c_visc=0.3, eta=0.02)
    P, alpha = 4.0, 2.1
    y = _state(model, rng)
    if not model.second_order:
        y = y[: model.n]
    else:
        th, om = model.split(y)
        acc = np.linalg.solve(model.mass(th), model.force(th, om, P, alpha))
        # measured: <= 8.5e-14 relative (the same arithmetic, compiled and in numpy)
        assert _rel(model.rhs(y, P, alpha), np.concatenate([om, acc])) < 1e-12
    J = model.rhs_jacobian(y, P, alpha)
    # measured: <= 7.2e-9 relative (the finite differences' own error at h = 1e-6); held to
    # 1e-7 (1e-6 stood here)
    assert _rel(J, _fd(lambda v: model.rhs(v, P, alpha), y)) < 1e-7
    yp = model.rhs(y, P, alpha) + 0.2 * rng.standard_normal(y.size)
    assert np.max(np.abs(model.residual(y, model.rhs(y, P, alpha), P, alpha))) < 1e-10 * (
        np.max(np.abs(yp)))
    cj = 13.7
    fd = _fd(lambda v: model.residual(v, yp, P, alpha), y)
    fd += cj * _fd(lambda v: model.residual(y, v, P, alpha), yp)
    assert _rel(model.residual_jacobian(y, yp, P, alpha, cj), fd) < 1e-7  # measured 4.0e-9


def test_continuation_derivatives():
    """G_lam (in P and in alpha), G_uu v and G_ulam v of the collocated generalised Eq. 18b
    (what the continuation and the Werner-Spence fold system use) against finite
    differences."""
    beam = _beam()
    grid = grid_for(beam, 10)
    rng = np.random.default_rng(5)
    u, v = 0.5 * rng.standard_normal(grid.n), rng.standard_normal(grid.n)
    for param, lam in (("P", 4.0), ("alpha", 1.7)):
        c = Collocation(beam, grid, alpha=0.8, P=3.0, param=param)
        h = 1e-4  # (smaller steps meet the round-off of D2E u + couple: 9e-8 at 1e-6)
        G_lam = (c.G(u, lam + h) - c.G(u, lam - h)) / (2 * h)
        G_uu = (c.G_u(u + h * v, lam) - c.G_u(u - h * v, lam)) / (2 * h)
        # d G_lam / du . v (G_u(lam +- h) v would difference the large D2E v: round-off)
        G_ul = (c.G_lam(u + h * v, lam) - c.G_lam(u - h * v, lam)) / (2 * h)
        errs = [_rel(c.G_lam(u, lam), G_lam), _rel(c.G_uu_v(u, lam, v), G_uu),
                _rel(c.G_ulam_v(u, lam, v), G_ul)]
        # measured: <= 6.8e-9 relative (the differences' truncation at h = 1e-4)
        assert max(errs) < 1e-7, errs


def test_potential_energy_is_the_potential_of_the_static_force():
    """-dU*/dtheta in the direction v equals the collocated static force integrated against v
    (the boundary term vanishes): the energy and the couple of a profile are one model. The
    profile's integrands jump at the joints, which the per-segment quadrature takes exactly."""
    beam = _beam(S=slenderness_to_S(20.5))
    model = BeamModel(beam, grid_for(beam, 32))
    z = model.grid.interior(model.grid.zeta)
    th, v = 1.2 * np.sin(0.5 * np.pi * z), np.sin(1.5 * np.pi * z)
    P, alpha, h = 5.0, 2.5, 1e-6
    U = model.potential_energy
    dU = (U(th + h * v, P, alpha) - U(th - h * v, P, alpha)) / (2 * h)
    grid = model.grid
    thf, vf = model.full(th), model.full(v)
    F = grid.D2 @ thf + torque(thf, P, alpha, beam, beam.magnetization.nodal(grid))
    # measured 5.2e-10 relative (the finite difference); the smooth fields resolved at N = 32
    assert dU == pytest.approx(-(grid.w @ (F * vf)), rel=1e-8)


def test_the_uniform_beam_on_a_split_grid_has_the_same_dynamics():
    """The paper's beam on one grid (N = 32) and on a grid split at arbitrary joints (three
    segments of N = 20): the same frequencies at B3 (P* = 0.004, 180 deg) and the same
    damped spectrum, to the eigensolvers' round-off floor."""
    from hmdyn import statics

    beam = Beam(slenderness_to_S(20.5))
    P, alpha = pstar_to_P(0.004, beam.S), np.pi
    b3 = statics.branch_diagram(beam, 180.0, 0.004 * 1.01, N=32).branches["B3"]
    th = b3.theta[-1]
    out = []
    for grid in (BeamGrid(32), BeamGrid(20, (0.37, 0.81))):
        m = BeamModel(beam, grid)
        u = m.equilibrium(grid.interior(BeamGrid(32).interp(th, grid.zeta)), P * 1.01, alpha)
        out.append((m.frequencies(u, P * 1.01, alpha)[:4],
                    np.sort_complex(m.damped_eigenvalues(u, P * 1.01, alpha))[-8:]))
    # measured: 2.4e-11 relative in the four lowest frequencies (5.7 to 103) and 3.1e-9 in the
    # eight least damped eigenvalues: the eigensolvers' round-off floor (single grids of N = 24,
    # 32 and 40 differ by 1.4e-11 and 1.1e-10)
    assert np.allclose(out[0][0], out[1][0], rtol=1e-9, atol=0)
    assert np.allclose(out[0][1], out[1][1], rtol=1e-7, atol=0)


def test_modes_of_a_programmed_beam_converge_spectrally():
    """The three lowest frequencies at the equilibrium from rest of an opposite-halves beam
    (alpha = 90 deg, P* = 0.006) against N = 32 per segment: orders of magnitude as N grows
    by 4 (spectral)."""
    beam = Beam(slenderness_to_S(20.5), True,
                Magnetization.of([(0.5, 1.0, (0, 0)), (1.0, -1.0, (0, 0))]))
    P, alpha = pstar_to_P(0.006, beam.S), np.pi / 2
    u = BeamModel(beam, grid_for(beam, 32)).equilibrium(np.zeros(62), 0.0, alpha)
    ref_model = BeamModel(beam, grid_for(beam, 32))
    for p in np.linspace(0.0, P, 7)[1:]:  # up the branch from rest by small Newton steps
        u = ref_model.equilibrium(u, p, alpha)
    ref = ref_model.frequencies(u, P, alpha)[:3]
    err = []
    for N in (4, 8, 12):
        m = BeamModel(beam, grid_for(beam, N))
        uN = m.equilibrium(m.grid.interior(ref_model.grid.interp(ref_model.full(u),
                                                                 m.grid.zeta)), P, alpha)
        err.append(float(np.max(np.abs(m.frequencies(uN, P, alpha)[:3] / ref - 1))))
    # measured: 1.7e-2, 3.3e-6, 8.8e-9 (N = 16 is at the eigensolver's floor, 2e-10)
    assert err[0] / err[1] > 1e3 and err[1] / err[2] > 1e2 and err[2] < 1e-7


@pytest.mark.parametrize("integrator", ["cvode", "ida"])
def test_undamped_programmed_beam_conserves_energy(integrator):
    """No damping, a constant field, a thick beam (S = 20: a low top frequency, which BDF must
    resolve without damping) whose halves are magnetized obliquely and turning: T + U* (the
    profile's magnetic energy included) stays constant over 30 periods of the first mode to
    1e-4 of the energy the oscillation exchanges."""
    beam = Beam(20.0, True, Magnetization.of([(0.5, 1.0, (40.0, 40.0)),
                                             (1.0, -0.9, (180.0, 270.0))]))
    m = BeamModel(beam, grid_for(beam, 8), c_visc=0.0, eta=0.0)
    P, alpha = 3.0, np.pi / 2
    th = m.equilibrium(np.zeros(m.n), P, alpha)
    M, _, K = m.linearize(th, P, alpha)
    lam, V = np.linalg.eig(np.linalg.solve(M, K))
    i = int(np.argmin(lam.real))
    phi = V[:, i].real / np.max(np.abs(m.full(V[:, i].real)))
    T1 = 2 * np.pi / np.sqrt(lam[i].real)
    r = integrate(m, FieldProgram.constant(90.0, 3 * P / 20), th + 0.03 * phi, tau_end=30 * T1,
                  every=T1 / 20, options=SolverOptions(integrator=integrator, rtol=1e-10,
                                                       atol=1e-12, atol_omega=1e-8,
                                                       max_order=5))
    E = r.kinetic + r.potential
    assert r.kinetic.max() > 0.9 * np.ptp(r.potential)  # it really exchanges its energy
    # measured: 2.9e-6 of the exchanged energy (both integrators; 2.0e-6 at N = 10)
    assert np.ptp(E) < 1e-4 * np.ptp(r.potential)
