"""Reference values from methods independent of hmdyn's Chebyshev collocation, each with the
test that recomputes it (so a constant here cannot drift from its source), and closed forms.

L/h = 20.5 (S = 5043), extensible, P* = 0.004 unless stated.
"""

#: alpha (deg) of the B3 fold at P* = 0.004, where the main job's beam leaves B3: the paper's
#: method (RK4 shooting, Newton on theta'(1) = d theta'(1)/ds = 0 in (s, alpha)) gives
#: 125.18316309 (tests/test_shooting.py::test_main_job_fold_angle_by_shooting)
FOLD_ALPHA = 125.1831631

#: P* of the first fold at alpha = 170 deg (B2 and B3 born), by the shooting fold in (s, P) from
#: a seed of the shooting scan, to the 10 decimals of the critical-point table of
#: docs/validation.md (tests/test_shooting.py::test_folds_at_170_by_shooting_alone)
FOLD1_PSTAR_170 = 0.0020502358

#: P* of the second fold at alpha = 170 deg (B4/B5 born), by the same shooting fold in (s, P)
#: from a seed found by the shooting scan alone: 0.0156429411349
#: (tests/test_shooting.py::test_folds_at_170_by_shooting_alone)
FOLD2_PSTAR_170 = 0.0156429411349


def assert_shooting_critical(beam, alpha_deg, cp):
    """Hold a located critical point ``cp`` (statics.CriticalPoint) to the paper's shooting:
    from the same ``theta'(0)`` the shot is an equilibrium (``theta'(1) < 1e-10``) whose Jacobi
    field is singular (``d theta'(1)/ds < 1e-10``; measured <= 5e-12 at L/h = 3, 20.5 and
    300), while 1 % off the critical P it is regular (``> 1e-4``; measured >= 4e-4).
    Independent of the collocation Jacobian whose null vector located the point."""
    import numpy as np

    from hmdyn.model.cheb import BeamGrid
    from hmdyn.statics import shooting

    a = np.radians(alpha_deg)
    s0 = float(BeamGrid(len(cp.theta) - 1).D[0] @ cp.theta)
    sh = shooting.shoot(s0, cp.P, a, beam)
    assert abs(sh.residual[0]) < 1e-10 and abs(sh.dresidual_ds[0]) < 1e-10
    off = shooting.shoot(shooting.solve(1.01 * cp.P, a, beam, s0), 1.01 * cp.P, a, beam)
    assert abs(off.dresidual_ds[0]) > 1e-4


def rayleigh_frequency_ratio(beta, S):
    """omega / omega_EB of the clamped-free beam's mode with Euler-Bernoulli root ``beta``
    (omega_EB = beta^2) when rotary inertia is added (the 1/S term of Eq. 16b linearised about
    the straight beam: a Rayleigh beam), to first order in 1/S: Rayleigh's quotient with the
    kinetic energy int w^2 + (1/S) int w'^2 on the Euler-Bernoulli mode w gives 1 - q / (2 S),
    q = int w'^2 / int w^2 (adaptive quadrature of the closed-form mode). The next term is
    O((q/S)^2): 2e-3 of the correction at q/S = 2.6e-3 (the third mode at L/h = 50)."""
    import numpy as np
    from scipy.integrate import quad

    sig = (np.cosh(beta) + np.cos(beta)) / (np.sinh(beta) + np.sin(beta))

    def w(x):
        return np.cosh(beta * x) - np.cos(beta * x) - sig * (np.sinh(beta * x) - np.sin(beta * x))

    def dw(x):
        return beta * (np.sinh(beta * x) + np.sin(beta * x)
                       - sig * (np.cosh(beta * x) - np.cos(beta * x)))

    q = quad(lambda x: dw(x) ** 2, 0, 1, epsabs=1e-13)[0] / quad(lambda x: w(x) ** 2, 0, 1,
                                                                   epsabs=1e-13)[0]
    return 1.0 - q / (2.0 * S)
