"""Field programs (hmdyn.dynamics.field) and time integration with CVODE / IDA
(hmdyn.dynamics.integrate)."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pickle  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from reference_fd import richardson  # noqa: E402
from references import FOLD_ALPHA, rayleigh_frequency_ratio  # noqa: E402
from scipy.integrate import quad  # noqa: E402
from scipy.interpolate import BarycentricInterpolator  # noqa: E402

from hmdyn.dynamics.field import FieldProgram  # noqa: E402
from hmdyn.dynamics.integrate import (  # noqa: E402
    DynamicResult,
    IntegrationError,
    SolverOptions,
    auto_max_order,
    integrate,
    radius_cap,
    stability_radius,
)
from hmdyn.model.beam_model import BeamModel  # noqa: E402
from hmdyn.model.physics import slenderness_to_S  # noqa: E402
from hmdyn.statics import shooting  # noqa: E402

#: Euler-Bernoulli clamped-free first root, Blevins (1979), Table 8-1
EB_BETA1 = 1.8751040687
PAPER_S = slenderness_to_S(20.5)
TIGHT = dict(rtol=1e-10, atol=1e-12, atol_omega=1e-8, max_order=5)


def mode1(model, theta_eq, P, alpha):
    """First mode shape of the linearization, scaled to a unit tip rotation."""
    M, _, K = model.linearize(theta_eq, P, alpha)
    lam, V = np.linalg.eig(np.linalg.solve(M, K))
    i = int(np.argmin(lam.real))
    phi = V[:, i].real
    return phi / model.full(phi)[-1], float(np.sqrt(lam[i].real))


def down_crossings(t, x):
    k = np.where((x[:-1] > 0) & (x[1:] <= 0))[0]
    return t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])


def paper_equilibrium(N=16, alpha_deg=90.0, pstar=0.004, **kw):
    m = BeamModel.create(PAPER_S, N, **kw)
    P = m.beam.P(pstar)
    z = m.grid.zeta[1:-1]
    return m, m.equilibrium(np.sin(0.5 * np.pi * z), P, np.deg2rad(alpha_deg)), P


# ---------------------------------------------------------------- field programs
def test_field_program_is_piecewise_linear_and_holds_after_the_end():
    prog = FieldProgram([(0, 180, 0.004), (50, 180, 0.004), (550, 110, 0.006)])
    # linear interpolation: a few roundings (1e-14; pytest.approx's default 1e-6 stood here)
    assert float(prog.alpha_deg(300.0)) == pytest.approx(145.0, rel=1e-14)
    assert float(prog.pstar(300.0)) == pytest.approx(0.005, rel=1e-14)
    assert float(prog.alpha(300.0)) == pytest.approx(np.deg2rad(145.0), rel=1e-14)
    t = np.array([0.0, 25.0, 550.0, 1e4])
    assert np.allclose(prog.alpha_deg(t), [180, 180, 110, 110])
    assert np.allclose(prog.pstar(t), [0.004, 0.004, 0.006, 0.006])
    assert np.array_equal(prog.breakpoints, [0.0, 50.0, 550.0])
    t0, t1, a0, da, p0, dp = prog.segment(1)
    assert (t0, t1) == (50.0, 550.0) and da == pytest.approx(np.deg2rad(-70) / 500, rel=1e-14)
    assert dp == pytest.approx(0.002 / 500, rel=1e-12)
    assert prog.segment(2)[1] == np.inf
    assert pickle.loads(pickle.dumps(prog)) == prog
    assert FieldProgram.constant(90, 0.01).pstar(7.0) == 0.01


@pytest.mark.parametrize(
    "points, match",
    [
        ([], "at least one"),
        ([(1.0, 180, 0.004)], "tau = 0"),
        ([(0, 180, 0.004), (10, 170, 0.004), (10, 160, 0.004)], "strictly increasing"),
        ([(0, 180)], "triple"),
        ([(0, 180, np.nan)], "finite"),
    ],
)
def test_field_program_validation(points, match):
    with pytest.raises(ValueError, match=match):
        FieldProgram(points)


def test_solver_options_validation():
    with pytest.raises(ValueError, match="did you mean 'cvode'"):
        SolverOptions(integrator="cvod")
    with pytest.raises(ValueError, match="max_order"):
        SolverOptions(max_order=6)
    with pytest.raises(ValueError, match="rtol"):
        SolverOptions(rtol=0.0)


# ------------------------------------------------------------ BDF order choice
def test_auto_max_order_follows_the_damping():
    """BDF 3-5 are only A(alpha)-stable: an undamped beam (modes on the imaginary axis) gets
    the A-stable order 2, the default damping 3, the overdamped gradient flow 5."""
    m, th, P = paper_equilibrium(c_visc=0.0, eta=0.0)
    assert auto_max_order(m, m.pack(th), P, np.pi / 2) == 2
    m, th, P = paper_equilibrium()  # defaults: c = 0.3, eta = 0.01
    assert auto_max_order(m, m.pack(th), P, np.pi / 2) == 3
    m, th, P = paper_equilibrium(inertia="none", c_visc=1.0, eta=0.0)
    assert auto_max_order(m, th, P, np.pi / 2) == 5


def _locus_radius(q, phi_deg):
    """Independent of the root test of stability_radius: the smallest |z| where the boundary
    locus z(theta) = sum_j (1 - e^{-i theta})^j / j of BDF-q (rho/sigma on the unit circle)
    crosses the ray of angle phi from the negative real axis (inf when it never does)."""
    th = np.linspace(1e-6, np.pi, 400_001)
    w = 1.0 - np.exp(-1j * th)
    z = sum(w**j / j for j in range(1, q + 1))
    ang = np.angle(z * np.exp(1j * np.deg2rad(phi_deg)))  # about 0 on the opposite ray
    d = np.angle(-z * np.exp(1j * np.deg2rad(phi_deg)))  # 0 where z lies on the ray
    cross = np.nonzero((np.sign(d[:-1]) != np.sign(d[1:])) & (np.abs(ang[:-1]) > 1.0))[0]
    return float(np.min(np.abs(z[cross]))) if cross.size else np.inf


@pytest.mark.parametrize("q, wedge", [(3, 86.03), (4, 73.35), (5, 51.84)])
def test_stability_radius_has_the_bdf_wedge_and_the_boundary_locus(q, wedge):
    """A(alpha) stability of BDF-q (Hairer & Wanner II, Table V.2.3: alpha = 86.03, 73.35,
    51.84 deg): the ray at angle phi is stable at any length below the wedge and only up to
    a finite radius above it, and that radius is where the boundary locus crosses the ray
    (the root test's grid step is 0.005, the tolerance)."""
    assert stability_radius(q, wedge - 0.05) == np.inf
    for phi in (wedge + 0.05, 81.37, 89.0):
        if phi <= wedge:
            continue
        r = stability_radius(q, phi)
        assert np.isfinite(r)
        assert r == pytest.approx(_locus_radius(q, phi), abs=6e-3)
    assert stability_radius(2, 89.99) == np.inf  # BDF 2 is A-stable


def test_radius_cap_uses_only_the_modes_outside_the_wedge():
    """Damping ratio 0.15 (angle acos(0.15) = 81.37 deg from the negative real axis) is inside
    BDF 3's wedge (no cap) and outside BDF 5's: the cap is margin * radius / |lambda| with the
    radius from the boundary locus; a heavily damped mode (zeta = 0.9) never caps."""
    zeta, w = 0.15, 5.7
    lam1 = w * (-zeta + 1j * np.sqrt(1 - zeta**2))
    lam = np.array([lam1, np.conj(lam1), 200 * (-0.9 + 0.1j * np.sqrt(19)), -1e4])
    assert radius_cap(lam, 3) == 0.0
    phi = np.degrees(np.arccos(zeta))
    assert radius_cap(lam, 5, 0.8) == pytest.approx(0.8 * _locus_radius(5, phi) / w, rel=1e-2)


def test_ringdown_order_falls_back_where_its_cap_would_crawl():
    """With the default damping the stiff modes are overdamped (Kelvin-Voigt) and the
    schedule's stages get BDF 5 under a cap of 0.8 r_5(phi) / |lambda| of a low mode; with
    viscous damping only, the highest mode (|lambda| ~ 1e4, zeta = c / (2 |lambda|) ~ 1e-5, on
    the imaginary axis) would cap every order above 3 at ~1e-4 tau, far below 1 % of the first
    mode's period, so the stages keep the base order."""
    from hmdyn.dynamics.integrate import _ringdown_options, _spectrum

    class Field:
        def __init__(self, P):
            self.P = P

        def field(self, t):
            return self.P, np.pi / 2

    base = dict(max_order=3, max_step=0.0, rtol=1e-8)
    m, th, P = paper_equilibrium()
    y = m.pack(th)
    opts, cap = _ringdown_options(m, Field(P), base, 0.0, y)
    assert opts["max_order"] == 5
    assert cap == pytest.approx(radius_cap(_spectrum(m, y, P, np.pi / 2), 5, 0.8))
    m, th, P = paper_equilibrium(eta=0.0)
    y = m.pack(th)
    lam = _spectrum(m, y, P, np.pi / 2)
    assert 0 < radius_cap(lam, 4) < 1e-3  # the closed-form reason: the stiff mode is undamped
    opts, cap = _ringdown_options(m, Field(P), base, 0.0, y)
    assert opts is base and cap == 0.0


@pytest.mark.parametrize("inertia", [True, False])
def test_dense_output_is_not_spoiled_by_a_restart(inertia):
    """A restart puts the new solver's first steps ~1e-6 tau after the restart time; a rate
    estimated across so short a gap turns errors of 1e-10 in the steps (a solver's local
    errors) into rate errors of ~1e-4, which the Hermite interpolant of the 0.05-tau step
    before the restart would carry as ~1e-6. The interpolant of sin(t) from steps carrying
    such errors (CVODE's layout: no derivative from the solver) must stay within 1e-9 of sin
    next to the restart with inertia (quintic: its own interpolation error at h = 0.05 is
    1.2e-11, the steps' errors 1e-10; measured 0.8-1.9e-10 over five seeds), within 2.5e-8
    without (cubic: 0.05^4 / 384 = 1.6e-8 of its own; measured 1.4e-8)."""
    from hmdyn.dynamics.dense import piece_states

    t_a = np.arange(0.0, 1.0 + 1e-12, 0.05)
    t_b = 1.0 + np.cumsum(1e-6 * 2.0 ** np.arange(16))  # a fresh solver's growing steps
    ts = np.concatenate([t_a, t_b])
    rng = np.random.default_rng(1)
    tq = np.linspace(0.8, 1.0, 41)
    if inertia:
        ys = np.stack([np.sin(ts) + 1e-10 * rng.standard_normal(ts.size),
                       np.cos(ts) + 1e-10 * rng.standard_normal(ts.size)], axis=1)
        Y, _ = piece_states(ts, ys, None, tq, 1)
        bound = 1e-9
    else:
        ys = (np.sin(ts) + 1e-10 * rng.standard_normal(ts.size))[:, None]
        Y, _ = piece_states(ts, ys, None, tq, None)
        bound = 2.5e-8
    assert np.max(np.abs(Y[:, 0] - np.sin(tq))) < bound


# ------------------------------------------------------ physics in the time domain
@pytest.mark.parametrize("inertia, S, tol", [("translational", 1e6, 1e-6), ("full", 3e4, 1e-7)])
def test_mode1_period_matches_euler_bernoulli(inertia, S, tol):
    """Straight beam, P = 0, a small first-mode deflection, no damping: the period of theta_L
    gives omega_1 = 1.8751^2 (translational inertia: measured 3.9e-8 off), lowered by rotary
    inertia as the Rayleigh beam's first-order correction says (tests/references.py: -7.75e-5
    at S = 3e4; measured 2e-9 from it, the O(1/S^2) term; the 5e-3 band around
    Euler-Bernoulli that stood here was 65 times the whole correction)."""
    m = BeamModel.create(S, 8, inertia=inertia, c_visc=0.0, eta=0.0)
    phi, w_lin = mode1(m, np.zeros(m.n), 0.0, 0.0)
    T1 = 2 * np.pi / w_lin
    r = integrate(
        m,
        FieldProgram.constant(0.0, 0.0),
        1e-3 * phi,
        tau_end=3.25 * T1,
        every=T1 / 100,
        options=SolverOptions(**TIGHT),
    )
    tc = down_crossings(r.tau, r.theta_L)
    w_time = 2 * np.pi * (len(tc) - 1) / (tc[-1] - tc[0])
    assert w_time == pytest.approx(w_lin, rel=1e-7)  # measured 1.6e-8
    ratio = rayleigh_frequency_ratio(EB_BETA1, S) if inertia == "full" else 1.0
    assert w_time == pytest.approx(EB_BETA1**2 * ratio, rel=tol)


@pytest.mark.parametrize("integrator", ["cvode", "ida"])
def test_energy_is_conserved_in_a_bending_field(integrator):
    """Constant non-zero field (alpha = 90 deg, P = 2), no damping: the beam oscillates about its
    bent equilibrium; T + U* (magnetic energy included) stays within 1e-6 over 50 periods."""
    m = BeamModel.create(20.0, 8, c_visc=0.0, eta=0.0)
    P, a = 2.0, np.pi / 2
    th_eq = m.equilibrium(np.zeros(m.n), P, a)
    phi, w1 = mode1(m, th_eq, P, a)
    T1 = 2 * np.pi / w1
    r = integrate(
        m,
        FieldProgram.constant(90.0, 3.0 * P / 20.0),
        th_eq + 0.03 * phi,
        tau_end=50 * T1,
        every=T1 / 20,
        options=SolverOptions(integrator=integrator, **TIGHT),
    )
    E = r.kinetic + r.potential
    assert r.theta_L.min() > 0.3  # oscillating about a bent shape, not the straight beam
    assert r.kinetic.max() > 1e-3 * abs(E.mean())  # measured 2.0e-3
    # measured 1.40e-7 (both integrators): the time integration's drift at rtol 1e-10
    assert (E.max() - E.min()) / abs(E.mean()) < 1e-6


@pytest.mark.parametrize("integrator", ["cvode", "ida"])
def test_energy_is_conserved_without_damping(integrator):
    """Constant field (P = 0), no damping: T + U* over 50 periods of mode 1 stays within 1e-6
    (relative). N = 8 and S = 20 keep the top frequency low: BDF 5 on undamped modes is stable
    only for h omega_max < 0.71, so the step count scales with omega_max."""
    m = BeamModel.create(20.0, 8, c_visc=0.0, eta=0.0)
    phi, w1 = mode1(m, np.zeros(m.n), 0.0, 0.0)
    T1 = 2 * np.pi / w1
    r = integrate(
        m,
        FieldProgram.constant(90.0, 0.0),
        0.03 * phi,
        tau_end=50 * T1,
        every=T1 / 20,
        options=SolverOptions(integrator=integrator, **TIGHT),
    )
    E = r.kinetic + r.potential
    assert r.kinetic.max() > 0.4 * E.mean()  # it really oscillates (measured 1.0: all of it)
    assert (E.max() - E.min()) / E.mean() < 1e-6  # measured 3.0e-7 (CVODE), 2.0e-7 (IDA)


@pytest.mark.parametrize("integrator", ["cvode", "ida"])
def test_static_equilibrium_stays_put(integrator):
    """The bent beam at alpha = 90 deg, P* = 0.004, L/h = 20.5 (Newton on the discrete Eq. 18b)
    does not move, at the default numerics: integrated through the hold (``rest=False``; by
    default a hold that starts at rest is not integrated at all, which the second run checks)."""
    m, th, P = paper_equilibrium()
    for rest in (False, True):
        r = integrate(
            m,
            FieldProgram.constant(90.0, 0.004),
            th,
            tau_end=30.0,
            every=1.0,
            options=SolverOptions(integrator=integrator, rest=rest),
        )
        # the static force there is round-off, so the beam moves by round-off: measured
        # 8.2e-15 in theta and 1.7e-14 in its rate integrated (both integrators); 1e-12 leaves
        # room for its growth over the steps (1e-8, the tolerance, stood here)
        assert np.max(np.abs(r.theta - m.full(th))) < 1e-12
        assert np.max(np.abs(r.theta_tau)) < 1e-12
        assert r.theta_L[0] > 1.0  # really bent
        assert (r.rest_tau == 30.0 and r.n_steps == 0) if rest else r.n_steps > 5


def test_overdamped_flow_relaxes_to_the_same_equilibrium():
    """inertia = "none" (c theta_tau = static force) and the damped inertial model both relax to
    the Newton equilibrium: damping does not move equilibria."""
    m_inert, th, P = paper_equilibrium(N=12)
    z = m_inert.grid.zeta[1:-1]
    start = 0.5 * np.sin(0.5 * np.pi * z)
    prog = FieldProgram.constant(90.0, 0.004)
    m_none = BeamModel.create(PAPER_S, 12, inertia="none", c_visc=1.0, eta=0.0)
    # both come to rest before their end, where a hold's samples are the Newton root itself
    # (hmdyn.dynamics.rest): measured 2.0e-15 from the equilibrium, both; held to 1e-12 (1e-6
    # stood here, which a run stopped a decade of decay early would have met)
    r = integrate(m_none, prog, start, tau_end=20.0, every=1.0)
    assert np.max(np.abs(r.theta[-1] - m_none.full(th))) < 1e-12
    assert np.all(r.kinetic == 0)
    # a gradient flow only goes downhill: measured rises of 7.9e-14 at most (round-off at rest)
    assert np.all(np.diff(r.potential) <= 1e-12)
    r = integrate(m_inert, prog, start, tau_end=80.0, every=1.0)
    assert np.max(np.abs(r.theta[-1] - m_inert.full(th))) < 1e-12


def ramp_start(N):
    """On B3 at alpha = 180 deg, P* = 0.004 (theta_L near -2.5 rad), then rotate the field."""
    m = BeamModel.create(PAPER_S, N)
    P = m.beam.P(0.004)
    z = m.grid.zeta[1:-1]
    return m, m.equilibrium(-2.5 * np.sin(0.5 * np.pi * z), P, np.pi)


def test_cvode_and_ida_agree_on_a_ramp():
    m, th = ramp_start(12)
    prog = FieldProgram([(0, 180, 0.004), (10, 180, 0.004), (30, 172, 0.0045)])
    opts = dict(rtol=1e-9, atol=1e-11)
    a = integrate(m, prog, th, tau_end=35.0, every=0.25, options=SolverOptions(**opts))
    b = integrate(
        m, prog, th, tau_end=35.0, every=0.25, options=SolverOptions(integrator="ida", **opts)
    )
    assert np.max(np.abs(a.theta_L - b.theta_L)) < 1e-7  # measured 9.1e-9 at rtol 1e-9
    assert np.ptp(a.theta_L) > 0.05  # the tip really moved
    assert a.integrator == "cvode" and b.integrator == "ida"


def test_spectral_convergence_in_N_of_the_equilibrium():
    """theta_L of the bent equilibrium (alpha = 90 deg, P* = 0.004) converges geometrically to
    the paper's shooting (the only equilibrium there; not to hmdyn's own N = 24, as before):
    measured 4.4e-4, 1.1e-5, 1.2e-6, 6.8e-8, 3.1e-10 and 1.5e-13 for N = 6, 8, 10, 12, 16, 24."""
    m24, _, P = paper_equilibrium(N=24)
    (s,) = shooting.all_equilibria(P, np.pi / 2, m24.beam)
    shot = shooting.shoot(s, P, np.pi / 2, m24.beam).theta[-1, 0]
    err = []
    for N in (6, 8, 10, 12, 16, 24):
        m, th, _ = paper_equilibrium(N=N)
        err.append(abs(m.full(th)[-1] - shot))
    assert err[-2] < 1e-9 and err[-1] < 1e-11
    assert all(b < a / 5 for a, b in zip(err, err[1:], strict=False))


# ---------------------------------------------------------------- the machinery
def test_result_layout_and_consistency():
    m, th = ramp_start(10)
    prog = FieldProgram([(0, 180, 0.004), (4.0, 176, 0.004)])
    seen = []
    r = integrate(m, prog, th, tau_end=5.0, every=0.5, progress=lambda *a: seen.append(a))
    n_t = 11
    assert isinstance(r, DynamicResult)
    assert r.tau.shape == (n_t,) and np.allclose(r.tau, np.arange(n_t) * 0.5)
    assert r.theta.shape == r.theta_tau.shape == (n_t, 11)
    assert np.all(r.theta[:, 0] == 0) and np.array_equal(r.theta_L, r.theta[:, -1])
    assert np.allclose(r.alpha_deg, prog.alpha_deg(r.tau)) and np.allclose(r.pstar, 0.004)
    # the tip position against Eq. 17 integrated by QUADPACK over the Chebyshev interpolant of
    # theta, stretch eps = (P/S) cos(alpha - theta) included (Eq. 18a): agreement to 1e-6
    # (measured up to 1.0e-7 at N = 10: the Clenshaw-Curtis rule on 11 nodes of the integrand
    # against adaptive quadrature of theta's interpolant)
    for k in (0, n_t // 2, n_t - 1):
        th_k = BarycentricInterpolator(r.zeta, r.theta[k])
        P, a = m.beam.P(r.pstar[k]), np.deg2rad(r.alpha_deg[k])

        def stretch(z, th_k=th_k, P=P, a=a):
            return 1.0 + P / m.beam.S * np.cos(a - th_k(z))

        dx = quad(lambda z, th_k=th_k, f=stretch: f(z) * np.cos(th_k(z)), 0, 1, epsabs=1e-14)[0]
        dy = quad(lambda z, th_k=th_k, f=stretch: f(z) * np.sin(th_k(z)), 0, 1, epsabs=1e-14)[0]
        assert abs(r.dx[k] - dx) < 1e-6 and abs(r.dy[k] - dy) < 1e-6
    assert np.all(r.kinetic >= 0) and r.kinetic[0] == 0
    assert r.n_steps > 0 and r.n_rhs >= r.n_steps and r.n_jac > 0 and r.wall_time > 0
    assert r.success and r.N == 10 and r.max_order == 3
    taus = [s[0] for s in seen]
    # throttled to ten reports a second, and always the end (this run takes milliseconds)
    assert taus == sorted(taus) and taus[-1] == 5.0 and 2 <= len(taus) <= n_t
    assert seen[-1][1] == pytest.approx(176.0)
    r2 = pickle.loads(pickle.dumps(r))
    assert np.array_equal(r2.theta, r.theta)


def test_outputs_do_not_change_the_steps():
    """Steps run in SUNDIALS' own loop; outputs are interpolated afterwards, so the output
    spacing does not perturb the solution."""
    m, th = ramp_start(10)
    prog = FieldProgram([(0, 180, 0.004), (6.0, 175, 0.004)])
    a = integrate(m, prog, th, tau_end=8.0, every=0.1)
    b = integrate(m, prog, th, tau_end=8.0, every=0.4)
    assert a.n_steps == b.n_steps
    assert np.allclose(a.theta[::4], b.theta, rtol=0, atol=1e-13)
    # the final time is always an output, even off the grid
    c = integrate(m, prog, th, tau_end=7.9, every=0.5)
    assert c.tau[-1] == 7.9 and c.tau[-2] == 7.5


def test_failure_says_where_and_what_to_try():
    m, th = ramp_start(10)
    prog = FieldProgram([(0, 180, 0.004), (6.0, 175, 0.004)])
    with pytest.raises(IntegrationError) as info:
        integrate(m, prog, th, tau_end=8.0, every=1.0, options=SolverOptions(max_num_steps=2))
    err = info.value
    msg = str(err)
    assert "tau =" in msg and "alpha =" in msg and "P* =" in msg and "Try:" in msg
    assert "max_num_steps" in msg and err.status == "TOO_MUCH_WORK"
    assert 0 <= err.tau <= 1.0 and err.pstar == pytest.approx(0.004)
    again = pickle.loads(pickle.dumps(err))  # crosses process boundaries intact
    assert str(again) == msg and again.tau == err.tau


def test_sundials_failure_is_raised_not_returned():
    """A model that blows up (NaN from the callback) stops the run with an IntegrationError."""
    m, th = ramp_start(8)
    bad = th.copy()
    bad[0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        integrate(m, FieldProgram.constant(180, 0.004), bad, tau_end=1.0, every=0.5)
    with pytest.raises(IntegrationError, match="status -2|tolerance|status -3|status -4"):
        integrate(
            m,
            FieldProgram.constant(180, 0.004),
            th + 0.3,
            tau_end=1.0,
            every=0.5,
            options=SolverOptions(rtol=1e-16, atol=1e-300, atol_omega=1e-300),
        )


def test_flagship_ramp_snaps_from_b3_to_b2(fd_main_ramp):
    """The benchmark scenario at the default numerics (benchmarks/bench_dynamics.py): on B3 at
    alpha = 180 deg, P* = 0.004, L/h = 20.5; rotate to 110 deg over 500 tau. The beam leaves B3
    past its fold (125.183 deg by shooting) and settles on B2. The instant theta_L crosses 0
    (linear between outputs 0.05 tau apart) is held to the independent finite-difference
    reference of the same ramp (conftest.fd_main_ramp, Richardson on n = 32/64: tau =
    396.67844) within 1e-3 tau; measured 2.0e-4 tau early at these numerics (N = 16, rtol =
    1e-6), the same on the SkylakeX and Haswell kernels. (The value this test held before,
    396.669, was this code's own output crossed on a 0.25-tau grid, 9e-3 tau early from the
    linear interpolation.)"""
    from test_reference_fd import crossing

    m, th = ramp_start(16)
    prog = FieldProgram([(0.0, 180.0, 0.004), (500.0, 110.0, 0.004)])
    r = integrate(m, prog, th, tau_end=750.0, every=fd_main_ramp["every"])
    # the start is B3, the tip of the shooting's lowest equilibrium at 180 deg (its third,
    # with the straight beam and the mirror image): measured 8.2e-9 rad apart at N = 16
    P = m.beam.P(0.004)
    b3 = min(shooting.shoot(s, P, np.pi, m.beam).theta[-1, 0]
             for s in shooting.all_equilibria(P, np.pi, m.beam))
    assert r.theta_L[0] == pytest.approx(b3, abs=5e-8) and r.max_order == 3
    t_fd = fd_main_ramp["tau0"] + richardson(*(crossing(*fd_main_ramp[n])[0] for n in (32, 64)))
    t_snap = crossing(r.tau, r.alpha_deg, r.theta_L)[0]
    assert t_snap == pytest.approx(t_fd, abs=1e-3)
    assert prog.alpha_deg(t_snap) < FOLD_ALPHA  # after the static fold
    # it ends on B2 at 110 deg, the largest tip angle the shooting finds there (not the Newton
    # root of this grid, as before): measured 1.7e-10 (the N = 16 discretisation), held to 1e-9
    a = np.deg2rad(110.0)
    b2 = max(shooting.shoot(s, P, a, m.beam).theta[-1, 0]
             for s in shooting.all_equilibria(P, a, m.beam))
    assert r.theta_L[-1] == pytest.approx(b2, abs=1e-9) and r.theta_L[-1] > 1.5
    assert r.kinetic[-1] < 1e-20


@pytest.mark.parametrize("inertia", [True, False])
@pytest.mark.parametrize("end", ["last", "first"])
def test_dense_output_is_not_spoiled_by_a_tiny_step_at_a_piece_end(inertia, end):
    """A piece's last step can end a tiny gap after the one before (a root of the hold at rest
    or of the transient's onset, or tstop, lands anywhere in a step); likewise its first two.
    A rate across that gap has the error of the restart above, and the stencil near an end took
    five consecutive steps, gap included: with a gap of 1e-4 of the 0.05-tau steps, errors of
    1e-10 in the steps gave 2.4e-9 (inertia) and 2.7e-7 (without) next to a last gap, 2.2e-9
    and 8.1e-7 next to a first one. Bounds and reasons as in the restart test (measured now
    1.9e-10 and 1.1e-8 at the end, 2.6e-10 and 1.1e-8 at the start; five seeds)."""
    from hmdyn.dynamics.dense import piece_states

    h = 0.05
    ts = np.arange(0.0, 10.0 + 1e-12, h)
    ts = np.r_[ts, 10.0 + 1e-4 * h] if end == "last" else np.r_[0.0, 1e-4 * h, ts[1:]]
    tq = np.linspace(10.0 - 4 * h, 10.0, 401) if end == "last" else np.linspace(0.0, 4 * h, 401)
    worst = 0.0
    for seed in range(5):
        rng = np.random.default_rng(seed)
        th = np.sin(ts) + 1e-10 * rng.standard_normal(ts.size)
        om = np.cos(ts) + 1e-10 * rng.standard_normal(ts.size)
        ys = np.stack([th, om], axis=1) if inertia else th[:, None]
        Y, _ = piece_states(ts, ys, None, tq, 1 if inertia else None)
        worst = max(worst, np.max(np.abs(Y[:, 0] - np.sin(tq))))
    assert worst < (1e-9 if inertia else 2.5e-8)


def test_running_max_is_the_largest_sample_in_each_window():
    """The events' envelope (hmdyn.dynamics.events.running_max, a sparse table) against the
    window's maximum taken directly, sample by sample, on irregular times with repeated ones and
    windows from none (one sample) to all: equal to the last bit (a maximum is exact)."""
    from hmdyn.dynamics.events import running_max

    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 300):
        tau = np.sort(rng.uniform(0.0, 100.0, n))
        tau[n // 2 : n // 2 + 2] = tau[n // 2]
        x = rng.standard_normal(n)
        for width in (0.0, 0.3, 10.0, 1e6):
            want = [x[(tau >= t - width / 2) & (tau <= t + width / 2)].max() for t in tau]
            np.testing.assert_array_equal(running_max(x, tau, width), want)


def test_a_stage_that_ends_on_a_step_rule_takes_the_steps_of_single_steps():
    """A stage of single steps ending where a rule over the steps holds (the ring-down's
    stages, the lead-in) runs in CVODE's own loop with the rule as a terminal root function
    (hmdyn.dynamics.stages.StepRule): its steps, states and end against the loop of single
    steps from Python written here, for a stateful rule (the kinetic energy past its peak)
    from a perturbed B2 under a constant field: the same to the last bit (measured)."""
    from hmdyn.dynamics import integrate as integ
    from hmdyn.dynamics.stages import _single_steps
    from hmdyn.dynamics.step_budget import _Watch
    from hmdyn.dynamics.step_policy import _PeakPassed

    m, th, P = paper_equilibrium(N=12, c_visc=0.3, eta=0.01)
    prog = FieldProgram([(0.0, 90.0, 0.004), (50.0, 90.0, 0.004)])
    piece = prog.piece(0, m.beam.S)
    z = m.grid.zeta[1:-1]
    y0 = m.pack(th + 0.2 * np.sin(0.5 * np.pi * z))  # released at rest: T rises, peaks, falls
    sun = integ._sundials_options(m, SolverOptions(rtol=1e-8, atol=1e-10), 5, 0.0)

    def fail(*why):
        raise AssertionError(why)

    def watch():
        return _Watch(np.array([0.0, 50.0]), 10**6, None, prog, 10**7)

    solver = integ._cvode_solver(m, piece, sun, watch())
    solver.init_step(0.0, y0)
    rule, ts, ys, t = _PeakPassed(m.kinetic_of_state(y0)), [0.0], [y0], 0.0
    while t < 50.0:  # the loop of single steps
        r = solver.step(50.0, method="onestep", tstop=50.0)
        t, y = float(np.ravel(r.t)[-1]), np.asarray(r.y).reshape(-1).copy()
        ts.append(t)
        ys.append(y)
        if rule(t, m.kinetic_of_state(y)):
            break
    t1, y1, (ts2, ys2, _), _ = _single_steps(
        integ._cvode_solver, m, piece, sun, watch(), 0.0, y0, 50.0, False, None,
        m.kinetic_of_state, _PeakPassed(m.kinetic_of_state(y0)), fail)
    assert 5 < len(ts) < 1000 and t < 50.0  # the peak passed inside the stage
    np.testing.assert_array_equal(ts2, ts)
    np.testing.assert_array_equal(ys2, ys)
    assert t1 == ts[-1] and np.array_equal(y1, ys[-1])
