"""The paper's static solver: nonlinear shooting with RK4 and Newton-Raphson (Eqs. 19-21).

This is the reference the collocation statics and the dynamics are checked against, kept as the
paper describes it: Eq. 20 is integrated from the clamp with the classical fourth-order
Runge-Kutta method, the unknown initial curvature ``s = theta'(0)`` is found by Newton-Raphson on
the free-end condition ``theta'(1) = 0`` (Eq. 21b), and the tip location (Eq. 17) is computed by
adaptive quadrature (scipy's QUADPACK) of a cubic Hermite interpolant of the RK4 solution.

Everything is vectorised over ``s`` so that a whole fan of shots costs one integration; that is
what makes :func:`all_equilibria` (every equilibrium at one field) cheap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.interpolate import CubicHermiteSpline

from ..model.physics import Beam, energy_density, strain, torque_dtheta

__all__ = ["Shot", "default_steps", "shoot", "solve", "all_equilibria", "morse_index", "tip_quad",
           "energy_quad"]


def default_steps(P: float) -> int:
    """RK4 steps that put the global error near 1e-11 for a wavenumber ``sqrt(P)``.

    The RK4 error scales as ``(k h)^4`` with ``k ~ sqrt(|P| + |P|^2/S)``; 250 steps per unit
    wavenumber keep ``(k h)^4 < 3e-10`` with a floor of 1000 steps.
    """
    k = np.sqrt(abs(P)) + 1.0
    return int(max(1000, np.ceil(250 * k)))


@dataclass(frozen=True)
class Shot:
    """One (or a fan of) RK4 shots from the clamp.

    Attributes
    ----------
    zeta : (n_steps + 1,) RK4 nodes.
    theta, dtheta : (n_steps + 1, m) theta and theta' along the beam for each of m shots.
    y, dy : (n_steps + 1, m) the variation ``d theta / d s`` and its derivative (Jacobi field).
    """

    zeta: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    y: np.ndarray
    dy: np.ndarray

    @property
    def residual(self) -> np.ndarray:
        """Free-end condition of Eq. 21b, ``theta'(1)``, per shot."""
        return self.dtheta[-1]

    @property
    def dresidual_ds(self) -> np.ndarray:
        """``d theta'(1) / d s``; zero at a fold of the static branch."""
        return self.dy[-1]


def _rk4(x, P, alpha, beam, n, variational, store):
    """``n`` classical RK4 steps on [0, 1] of Eq. 20 (and with ``variational`` its Jacobi field
    ``y'' = -torque_theta y``) from the states ``x`` (rows theta, theta'[, y, y'], one column per
    shot): ``(x_end, history)``, the history ``(n + 1, rows, m)`` or None.

    Compiled (:func:`hmdyn.statics.shooting_kernel.rk4_fan`), with the couple of Eq. 18b
    (:func:`hmdyn.model.physics.torque`) given by its coefficients."""
    from .shooting_kernel import rk4_fan

    x = np.array(x, dtype=float)
    h = 1.0 / n
    kappa = beam.kappa
    # the coefficients as torque() and torque_dtheta() form them (same products, same order)
    c2 = 0.5 * P * P * kappa
    q2 = P * P * kappa
    hist = np.empty((n + 1 if store else 0, x.shape[0], x.shape[1]))
    if store:
        hist[0] = x
    rk4_fan(x, float(P), float(c2), float(P), float(q2), float(alpha), h, int(n),
            bool(variational), hist, 0)
    return x, (hist if store else None)


def shoot(s, P: float, alpha: float, beam: Beam, n_steps: int | None = None) -> Shot:
    """Integrate Eq. 20 and its variational equation from ``theta(0) = 0, theta'(0) = s``.

    Parameters
    ----------
    s : float or array_like
        Initial curvature(s) ``theta'(0)``.
    P, alpha : float
        Field strength (Eq. 15) and angle in radians.
    beam : Beam
    n_steps : int, optional
        RK4 steps on [0, 1]; default :func:`default_steps`.
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    n = default_steps(P) if n_steps is None else int(n_steps)
    m = s.size
    x0 = [np.zeros(m), s.copy(), np.zeros(m), np.ones(m)]
    _, out = _rk4(x0, P, alpha, beam, n, True, True)  # (n + 1, 4, m)
    return Shot(np.linspace(0.0, 1.0, n + 1), out[:, 0], out[:, 1], out[:, 2], out[:, 3])


def end_residual(s, P: float, alpha: float, beam: Beam, n_steps: int):
    """``theta'(1; s)`` only (no trajectory, no variational equation): the cheap scan."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    x, _ = _rk4([np.zeros(s.size), s.copy()], P, alpha, beam, int(n_steps), False, False)
    return x[1]


def solve(
    P: float,
    alpha: float,
    beam: Beam,
    s0,
    *,
    tol: float = 1e-12,
    maxiter: int = 30,
    n_steps: int | None = None,
):
    """Newton-Raphson on ``theta'(1; s) = 0`` from the guess(es) ``s0``; returns ``theta'(0)``.

    Vectorised: an array of guesses is iterated as one fan of shots.

    Raises
    ------
    RuntimeError
        If Newton does not converge (the message gives P, alpha and the last residual).
    """
    scalar = np.ndim(s0) == 0
    s = np.atleast_1d(np.asarray(s0, dtype=float)).copy()
    r = np.full_like(s, np.inf)
    n = default_steps(P) if n_steps is None else int(n_steps)
    for _ in range(maxiter):
        x, _ = _rk4([np.zeros(s.size), s.copy(), np.zeros(s.size), np.ones(s.size)], P, alpha,
                    beam, n, True, False)
        r, dr = x[1], x[3]
        step = np.where(dr != 0.0, r / np.where(dr != 0.0, dr, 1.0), 0.0)
        s = s - step
        if np.all(np.abs(step) <= tol * np.maximum(1.0, np.abs(s))):
            return float(s[0]) if scalar else s
    raise RuntimeError(
        f"shooting Newton did not converge at P={P:g}, alpha={np.degrees(alpha):g} deg "
        f"(largest residual {np.max(np.abs(r)):.3e}); try a closer initial curvature s0"
    )


def s_bound(P: float, beam: Beam) -> float:
    """Bound on ``|theta'(0)|`` from the first integral of Eq. 18b.

    ``theta'^2/2 + G(theta) = G(theta_L)``, ``G = P cos(a - theta) + P^2/(4S) cos(2a - 2theta)``,
    so ``s^2 <= 2 (max G - min G) <= 4|P| + |P|^2 kappa``.
    """
    return float(np.sqrt(4.0 * abs(P) + P * P * beam.kappa)) * (1.0 + 1e-9)


def scan(P: float, alpha: float, beam: Beam, *, n_scan: int = 1201, n_steps: int = 200):
    """Guesses of every root ``s`` of ``theta'(1; s)`` on ``|s| <= s_bound``, unpolished.

    A fan of ``n_scan`` coarse RK4 shots (no trajectory stored) brackets the sign changes and a
    secant step inside each bracket gives the guess. Roots closer together than the scan
    spacing (a fold within about 1e-6 of P) can be missed.
    """
    sb = s_bound(P, beam)
    n_scan = max(int(n_scan), int(40 * sb) + 1)
    grid = np.linspace(-sb, sb, n_scan)
    n_steps = max(int(n_steps), int(40 * np.sqrt(abs(P))))
    r = end_residual(grid, P, alpha, beam, n_steps)
    # a root exactly on a node opens the bracket that starts there only (counted once)
    idx = np.nonzero((r[:-1] == 0.0) | (np.sign(r[:-1]) * np.sign(r[1:]) < 0))[0]
    denom = r[idx + 1] - r[idx]
    safe = np.where(denom != 0.0, denom, 1.0)
    return np.where(denom != 0.0, grid[idx] - r[idx] * (grid[idx + 1] - grid[idx]) / safe,
                    grid[idx])


def all_equilibria(P: float, alpha: float, beam: Beam, *, n_steps: int | None = None):
    """Every equilibrium at one field: the roots ``s`` of ``theta'(1; s)``, polished by Newton.

    See :func:`scan` for how the roots are bracketed.
    """
    guess = scan(P, alpha, beam)
    if guess.size == 0:
        return np.empty(0)
    s = np.sort(solve(P, alpha, beam, guess, n_steps=n_steps))
    keep = np.concatenate([[True], np.diff(s) > 1e-8 * max(1.0, s_bound(P, beam))])
    return s[keep]


def morse_index(s, P: float, alpha: float, beam: Beam, n_steps: int | None = None) -> np.ndarray:
    """Number of negative eigenvalues of the second variation at the equilibria ``s``, by shooting.

    The Jacobi field ``y = d theta / d s`` (``y(0) = 0, y'(0) = 1``, :func:`shoot`) solves
    ``H y = 0``, ``H phi = -phi'' + q phi``, without the free-end condition. On [0, z] with a
    free end at z, ``H`` has a zero eigenvalue exactly where ``y'(z) = 0`` (a focal point), and
    that eigenvalue moves with z at the rate ``q(z) y(z)^2 / int y^2`` (the Neumann-end
    Hadamard formula). Starting from none on a short interval, the count of negative
    eigenvalues on [0, 1] is therefore the sum over the focal points of ``-sign(q)`` there:
    one more where ``q < 0``, one fewer where ``q > 0``. This is independent of the
    collocation's Hessian.

    Parameters
    ----------
    s : float or array_like
        Initial curvatures of equilibria (roots of ``theta'(1; s)``).
    n_steps : int, optional
        RK4 steps; default ``max(400, 40 sqrt(|P|))`` (y' is smooth at the wavenumber
        ``sqrt(P)``; only its sign changes are counted).

    Returns
    -------
    ndarray of int
        The index of each equilibrium (0: stable).
    """
    n = max(400, int(40 * np.sqrt(abs(P)))) if n_steps is None else int(n_steps)
    sh = shoot(s, P, alpha, beam, n)
    q = -torque_dtheta(sh.theta, P, alpha, beam)  # H = -d2/dzeta2 + q (physics.md)
    cross = np.signbit(sh.dy[1:]) != np.signbit(sh.dy[:-1])
    return -np.sum(np.where(cross, np.sign(q[1:] + q[:-1]), 0.0), axis=0).astype(int)


def _hermite(sh: Shot, j: int = 0) -> CubicHermiteSpline:
    return CubicHermiteSpline(sh.zeta, sh.theta[:, j], sh.dtheta[:, j])


def tip_quad(s: float, P: float, alpha: float, beam: Beam, n_steps: int | None = None):
    """Tip ``(theta_L, dx, dy)`` of Eq. 17 by adaptive quadrature of the RK4 solution."""
    sh = shoot(s, P, alpha, beam, n_steps)
    th = _hermite(sh)

    def stretch(z):
        return 1.0 + strain(th(z), P, alpha, beam)

    opts = dict(epsabs=1e-11, epsrel=1e-11, limit=2000)
    dx = quad(lambda z: stretch(z) * np.cos(th(z)), 0.0, 1.0, **opts)[0]
    dy = quad(lambda z: stretch(z) * np.sin(th(z)), 0.0, 1.0, **opts)[0]
    return float(sh.theta[-1, 0]), dx, dy


def energy_quad(s: float, P: float, alpha: float, beam: Beam, n_steps: int | None = None):
    """``U*`` (physics.md) of the shot ``s`` by adaptive quadrature."""
    sh = shoot(s, P, alpha, beam, n_steps)
    th = _hermite(sh)
    dth = th.derivative()
    opts = dict(epsabs=1e-11, epsrel=1e-11, limit=2000)
    return quad(
        lambda z: 0.5 * dth(z) ** 2 + energy_density(th(z), P, alpha, beam), 0.0, 1.0, **opts
    )[0]


def fold(P0: float, s0: float, alpha: float, beam: Beam, *, tol: float = 1e-12, maxiter: int = 40):
    """Fold of the shooting residual: ``theta'(1) = 0`` and ``d theta'(1)/ds = 0`` in ``(s, P)``.

    Newton with a finite-difference Jacobian of the (smooth) pair; used to check the collocation
    fold location by an independent method.
    """
    x = np.array([s0, P0], dtype=float)
    n = default_steps(P0)

    def F(v):
        sh = shoot(v[0], v[1], alpha, beam, n)
        return np.array([sh.residual[0], sh.dresidual_ds[0]])

    for _ in range(maxiter):
        f0 = F(x)
        J = np.empty((2, 2))
        for k in range(2):
            d = 1e-6 * max(1.0, abs(x[k]))
            e = np.zeros(2)
            e[k] = d
            J[:, k] = (F(x + e) - F(x - e)) / (2 * d)
        dx = np.linalg.solve(J, -f0)
        x += dx
        if np.all(np.abs(dx) <= tol * np.maximum(1.0, np.abs(x))):
            return float(x[0]), float(x[1])
    raise RuntimeError(f"shooting fold Newton did not converge near P={P0:g}")
