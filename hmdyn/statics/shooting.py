"""The paper's static solver: nonlinear shooting with RK4 and Newton-Raphson (Eqs. 19-21).

This is the reference the collocation statics and the dynamics are checked against, kept as the
paper describes it: Eq. 20 is integrated from the clamp with the classical fourth-order
Runge-Kutta method, the unknown initial curvature ``s = theta'(0)`` is found by Newton-Raphson on
the free-end condition ``theta'(1) = 0`` (Eq. 21b), and the tip location (Eq. 17) is computed by
adaptive quadrature (scipy's QUADPACK) of a cubic Hermite interpolant of the RK4 solution.

Everything is vectorised over ``s`` so that a whole fan of shots costs one integration; that is
what makes :func:`all_equilibria` (every equilibrium at one field) cheap.

A beam with a programmed magnetization is integrated segment by segment (the RK4 steps end on
every joint, where theta'' jumps, so the method keeps its fourth order), with the profile's
couple evaluated inside each segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.interpolate import CubicHermiteSpline

from ..model.physics import Beam, energy_density, strain, torque, torque_dtheta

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


def _pieces(beam: Beam, n: int):
    """``[(zeta_0, zeta_1, segment, steps)]``: the whole beam in ``n`` steps for the paper's
    beam (segment None), each segment of a programmed magnetization in its share of them."""
    if beam.uniform:
        return [(0.0, 1.0, None, n)]
    e = beam.magnetization.edges
    return [(a, b, k, max(1, int(np.ceil(n * (b - a))))) for k, (a, b) in
            enumerate(zip(e[:-1], e[1:], strict=True))]


def _rk4(x, P, alpha, beam, n, variational, store):
    """RK4 of Eq. 20 (and its variational equation) from the clamp; ``(end, history, zeta)``.

    The paper's beam (a uniform magnetization) is integrated compiled (:func:`_rk4_uniform`,
    history an array, zeta None: the uniform nodes), a programmed magnetization segment by
    segment in numpy (:func:`_rk4_segments`)."""
    if beam.uniform:
        return _rk4_uniform(x, P, alpha, beam, n, variational, store)
    return _rk4_segments(x, P, alpha, beam, n, variational, store)


def _rk4_uniform(x, P, alpha, beam, n, variational, store):
    """``n`` classical RK4 steps on [0, 1] of Eq. 20 (and with ``variational`` its Jacobi field
    ``y'' = -torque_theta y``) from the states ``x`` (rows theta, theta'[, y, y'], one column per
    shot): ``(x_end, history, None)``, the history ``(n + 1, rows, m)`` or None.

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
    return x, (hist if store else None), None


def _rk4_segments(x, P, alpha, beam, n, variational, store):
    """RK4 of Eq. 20 segment by segment for a programmed magnetization; ``(end, history,
    zeta)``."""

    def f(x, mag):
        # Eq. 20b is theta'' = -torque; the Jacobi field obeys y'' = -torque_theta y.
        th, dth = x[0], x[1]
        d = [dth, -torque(th, P, alpha, beam, mag)]
        if variational:
            d += [x[3], -torque_dtheta(th, P, alpha, beam, mag) * x[2]]
        return d

    hist = [x] if store else None
    zeta = [0.0]
    for z0, z1, k, m in _pieces(beam, n):
        h = (z1 - z0) / m

        # the segment's own coefficients (a joint's one-sided limit)
        coef = (lambda z: None) if k is None else beam.magnetization.segment_function(k)

        for i in range(m):
            z = z0 + i * h
            mid = coef(z + 0.5 * h)
            k1 = f(x, coef(z))
            k2 = f([a + 0.5 * h * b for a, b in zip(x, k1, strict=True)], mid)
            k3 = f([a + 0.5 * h * b for a, b in zip(x, k2, strict=True)], mid)
            k4 = f([a + h * b for a, b in zip(x, k3, strict=True)], coef(z + h))
            x = [
                xi + (h / 6.0) * (a + 2.0 * (b + c) + d)
                for xi, a, b, c, d in zip(x, k1, k2, k3, k4, strict=True)
            ]
            if store:
                hist.append(x)
                zeta.append(z1 if i == m - 1 else z0 + (i + 1) * h)
    return x, hist, np.array(zeta)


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
    _, hist, zeta = _rk4(x0, P, alpha, beam, n, True, True)
    out = np.asarray(hist)  # (steps + 1, 4, m)
    if beam.uniform:
        zeta = np.linspace(0.0, 1.0, n + 1)
    return Shot(zeta, out[:, 0], out[:, 1], out[:, 2], out[:, 3])


def end_residual(s, P: float, alpha: float, beam: Beam, n_steps: int):
    """``theta'(1; s)`` only (no trajectory, no variational equation): the cheap scan."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    x, _, _ = _rk4([np.zeros(s.size), s.copy()], P, alpha, beam, int(n_steps), False, False)
    return x[1]


def end_and_slope(s, P: float, alpha: float, beam: Beam, n_steps: int):
    """``(theta'(1; s), d theta'(1) / ds)``: the residual and its derivative, the Jacobi
    field's ``y'(1)`` (from ``y(0) = 0, y'(0) = 1``), what each Newton step on ``s`` needs."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    x, _, _ = _rk4([np.zeros(s.size), s.copy(), np.zeros(s.size), np.ones(s.size)], P, alpha,
                   beam, int(n_steps), True, False)
    return x[1], x[3]


def _newton_step(r, dr):
    """``r / dr``, 0 where the slope is exactly 0."""
    return np.where(dr != 0.0, r / np.where(dr != 0.0, dr, 1.0), 0.0)


def solve(
    P: float,
    alpha: float,
    beam: Beam,
    s0,
    *,
    tol: float = 1e-12,
    maxiter: int = 30,
    n_steps: int | None = None,
    bounds=None,
):
    """Newton-Raphson on ``theta'(1; s) = 0`` from the guess(es) ``s0``; returns ``theta'(0)``.

    Vectorised: an array of guesses is iterated as one fan of shots. ``bounds = (lo, hi)``
    keeps each iterate inside its bracket (near a fold theta_L moves fast with s, and a free
    Newton step from a coarse guess can land on the neighbouring root).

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
        r, dr = end_and_slope(s, P, alpha, beam, n)
        step = _newton_step(r, dr)
        s = s - step if bounds is None else np.clip(s - step, *bounds)
        if np.all(np.abs(step) <= tol * np.maximum(1.0, np.abs(s))):
            return float(s[0]) if scalar else s
    raise RuntimeError(
        f"shooting Newton did not converge at P={P:g}, alpha={np.degrees(alpha):g} deg "
        f"(largest residual {np.max(np.abs(r)):.3e}); try a closer initial curvature s0"
    )


def s_bound(P: float, beam: Beam) -> float:
    """Bound on ``|theta'(0)|`` from the first integral of Eq. 18b.

    ``theta'^2/2 + G(theta) = G(theta_L)``, ``G = P cos(a - theta) + P^2/(4S) cos(2a - 2theta)``,
    so ``s^2 <= 2 (max G - min G) <= 4|P| + |P|^2 kappa``. With a programmed magnetization
    ``G`` depends on zeta too (``mc``, ``ms`` for cos, sin) and ``theta'^2/2 + G`` changes by
    ``int dG/dzeta`` along the beam, at most the variation of ``G`` in zeta
    (:meth:`hmdyn.model.magnetization.Magnetization.variation`): ``s^2 <= 2 (2 max|G| +
    variation)``.
    """
    if not beam.uniform:
        m_max, c2_max, tv, tv2 = beam.magnetization.variation()
        g_max = abs(P) * m_max + 0.25 * P * P * beam.kappa * c2_max
        var = abs(P) * tv + 0.25 * P * P * beam.kappa * tv2
        return float(np.sqrt(2.0 * (2.0 * g_max + var))) * (1.0 + 1e-9)
    return float(np.sqrt(4.0 * abs(P) + P * P * beam.kappa)) * (1.0 + 1e-9)


def scan(P: float, alpha: float, beam: Beam, *, n_scan: int = 1201, n_steps: int = 200,
         brackets: bool = False):
    """Guesses of every root ``s`` of ``theta'(1; s)`` on ``|s| <= s_bound``, unpolished.

    A fan of ``n_scan`` coarse RK4 shots (no trajectory stored) brackets the sign changes and a
    secant step inside each bracket gives the guess. Two roots between neighbouring shots
    leave no sign change there; they hide in a dip of ``|theta'(1; s)|`` towards zero, which
    :func:`_refine_dips` samples more finely until it crosses zero or is seen not to (at
    P* = 0.1, alpha = 90 deg, L/h = 20.5 two such pairs lie 0.026 apart in s, closer than the
    0.043 spacing: B2 and B3 were missed). A pair closer than the finest level (the spacing /
    8**8) can still be missed. ``brackets``: also return the brackets ``(lo, hi)``, widened by
    half the local spacing (the coarse residual's error).
    """
    sb = s_bound(P, beam)
    n_scan = max(int(n_scan), int(40 * sb) + 1)
    grid = np.linspace(-sb, sb, n_scan)
    n_steps = max(int(n_steps), int(40 * np.sqrt(abs(P))))
    r = end_residual(grid, P, alpha, beam, n_steps)
    grid, r = _refine_dips(grid, r, P, alpha, beam, n_steps)
    # a root exactly on a node opens the bracket that starts there only (counted once)
    idx = np.nonzero((r[:-1] == 0.0) | (np.sign(r[:-1]) * np.sign(r[1:]) < 0))[0]
    denom = r[idx + 1] - r[idx]
    safe = np.where(denom != 0.0, denom, 1.0)
    guess = np.where(denom != 0.0, grid[idx] - r[idx] * (grid[idx + 1] - grid[idx]) / safe,
                     grid[idx])
    if not brackets:
        return guess
    h = 0.5 * (grid[idx + 1] - grid[idx])
    return guess, grid[idx] - h, grid[idx + 1] + h


#: levels of :func:`_refine_dips` (each divides a dip's spacing by 8)
DIP_LEVELS = 8


def _refine_dips(grid, r, P: float, alpha: float, beam: Beam, n_steps: int):
    """The scan ``(grid, r)`` with more shots where ``|r|`` dips towards zero between two
    neighbours of its own sign: a pair of roots closer than the spacing would leave no sign
    change there. Around each such local minimum of ``|r|`` the two intervals are sampled
    eight times more finely, and again around the dips of the new samples, for
    :data:`DIP_LEVELS` levels. From the third level on a dip is left alone when the parabola
    through its three samples stays on its side of zero with a margin (its vertex at least
    half the smallest sample's value): the coarse levels do not trust the parabola, since a
    steep root pair can hide inside one coarse interval. Where the scan had no dip, no shot is
    added and the scan is unchanged."""
    ss, rs = [grid], [r]
    s_cur, r_cur = grid, r
    for level in range(DIP_LEVELS):
        a = np.abs(r_cur)
        sg = np.sign(r_cur)
        k = 1 + np.nonzero((a[1:-1] < a[:-2]) & (a[1:-1] <= a[2:]) & (sg[1:-1] != 0)
                           & (sg[:-2] == sg[1:-1]) & (sg[2:] == sg[1:-1]))[0]
        if level >= 2 and k.size:
            k = k[~_dip_resolved(s_cur, r_cur, k)]
        if k.size == 0:
            break
        # each dip's two intervals, 8 new shots in each; windows of neighbouring dips may
        # share an end, so the samples are made unique
        frac = np.arange(1, 8) / 8.0
        new = np.concatenate([s_cur[k - 1][:, None] + frac * (s_cur[k] - s_cur[k - 1])[:, None],
                              s_cur[k][:, None] + frac * (s_cur[k + 1] - s_cur[k])[:, None]],
                             axis=1)
        win = np.concatenate([s_cur[k - 1][:, None], new[:, :7], s_cur[k][:, None], new[:, 7:],
                              s_cur[k + 1][:, None]], axis=1)
        r_new = end_residual(new.ravel(), P, alpha, beam, n_steps).reshape(new.shape)
        r_win = np.concatenate([r_cur[k - 1][:, None], r_new[:, :7], r_cur[k][:, None],
                                r_new[:, 7:], r_cur[k + 1][:, None]], axis=1)
        ss.append(new.ravel())
        rs.append(r_new.ravel())
        # the next level looks at the windows only, each on its own (a gap between two
        # windows is no interval of the scan)
        s_cur = np.concatenate([np.append(w, np.nan) for w in win])
        r_cur = np.concatenate([np.append(w, np.nan) for w in r_win])
    if len(ss) == 1:
        return grid, r
    s_all, r_all = np.concatenate(ss), np.concatenate(rs)
    s_all, first = np.unique(s_all, return_index=True)
    return s_all, r_all[first]


def _dip_resolved(s, r, k) -> np.ndarray:
    """Where the parabola through the samples ``k - 1, k, k + 1`` keeps the sign of ``r[k]``
    with its extremum in their span at least half as far from zero as ``r[k]``."""
    _, yv = parabola_extremum(s[k - 1], s[k], s[k + 1], r[k - 1], r[k], r[k + 1])
    y1 = r[k]
    return (np.sign(yv) == np.sign(y1)) & (np.abs(yv) >= 0.5 * np.abs(y1))


def parabola_extremum(x0, x1, x2, y0, y1, y2):
    """``(x, y)`` of the vertex of the parabola through three points, clipped to ``[x0, x2]``
    (Newton's divided differences; a straight line gives ``x1``). Vectorised."""
    d01, d12 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    c = (d12 - d01) / (x2 - x0)  # the second divided difference
    b = d01 - c * (x0 + x1)
    with np.errstate(divide="ignore", invalid="ignore"):
        xv = np.where(c != 0.0, -b / (2.0 * c), x1)
    xv = np.clip(xv, x0, x2)
    return xv, y1 + d01 * (xv - x1) + c * (xv - x0) * (xv - x1)


def solve_bracketed(P: float, alpha: float, beam: Beam, guess, lo, hi, *, tol: float = 1e-12,
                    maxiter: int = 30, n_steps: int | None = None) -> np.ndarray:
    """Newton on ``theta'(1; s) = 0`` from each guess kept inside its bracket ``[lo, hi]`` of
    :func:`scan`, then free for the guesses that did not converge so (a root the coarse scan
    placed outside its bracket); NaN where neither converges. Vectorised over the guesses."""
    s = np.array(np.atleast_1d(guess), dtype=float)
    lo, hi = np.atleast_1d(lo), np.atleast_1d(hi)
    n = default_steps(P) if n_steps is None else int(n_steps)
    done = np.zeros(s.size, dtype=bool)
    for bounded in (True, False):
        todo = ~done
        for _ in range(maxiter):
            if not todo.any():
                break
            z = s[todo]
            step = _newton_step(*end_and_slope(z, P, alpha, beam, n))
            new = z - step
            s[todo] = np.clip(new, lo[todo], hi[todo]) if bounded else new
            conv = np.abs(step) <= tol * np.maximum(1.0, np.abs(new))
            idx = np.nonzero(todo)[0]
            done[idx[conv]] = True
            todo[idx[conv]] = False
        if bounded:
            s[~done] = np.atleast_1d(guess)[~done]  # restart the free Newton from the guess
    return np.where(done, s, np.nan)


def solve_in_sign_change(P: float, alpha: float, beam: Beam, guess, a, b, *,
                         tol: float = 1e-12, maxiter: int = 100,
                         n_steps: int | None = None) -> np.ndarray:
    """The root of ``theta'(1; s)`` inside each bracket ``[a, b]`` across which it changes sign
    at the polishing resolution: Newton from the guess, a bisection wherever a Newton step
    would leave the bracket, the bracket shrunk by every evaluation (so each bracket's root is
    its own, even where the residual is not monotone in it). NaN where the ends do not change
    sign. Vectorised over the brackets."""
    n = default_steps(P) if n_steps is None else int(n_steps)
    a, b = np.array(np.atleast_1d(a), dtype=float), np.array(np.atleast_1d(b), dtype=float)
    ra, rb = (end_residual(a, P, alpha, beam, n), end_residual(b, P, alpha, beam, n))
    ok = np.sign(ra) * np.sign(rb) < 0
    x = np.clip(np.array(np.atleast_1d(guess), dtype=float), a, b)
    done = ~ok
    for _ in range(maxiter):
        todo = np.nonzero(~done)[0]
        if todo.size == 0:
            break
        z = x[todo]
        r, dr = end_and_slope(z, P, alpha, beam, n)
        left = np.sign(r) == np.sign(ra[todo])  # the root lies right of z
        a[todo] = np.where(left, z, a[todo])
        ra[todo] = np.where(left, r, ra[todo])
        b[todo] = np.where(left, b[todo], z)
        with np.errstate(divide="ignore", invalid="ignore"):
            nz = z - r / dr
        inside = np.isfinite(nz) & (nz > a[todo]) & (nz < b[todo])
        new = np.where(inside, nz, 0.5 * (a[todo] + b[todo]))
        x[todo] = new
        done[todo] = (np.abs(new - z) <= tol * np.maximum(1.0, np.abs(new))) | (r == 0.0)
    return np.where(ok & done, x, np.nan)


def all_equilibria(P: float, alpha: float, beam: Beam, *, n_steps: int | None = None):
    """Every equilibrium at one field: the roots ``s`` of ``theta'(1; s)``, polished by Newton.

    See :func:`scan` for how the roots are bracketed.
    """
    guess, lo, hi = scan(P, alpha, beam, brackets=True)
    if guess.size == 0:
        return np.empty(0)
    # each root polished inside its own bracket: near a sharp fold, and at large P where a
    # root can be steep (theta'(1) through 50 within 2e-4 of s), a free Newton step from a
    # coarse guess lands on the neighbouring root (at P* = 0.1, alpha = 90 deg, L/h = 20.5 it
    # found 5 of the 7 equilibria)
    h = 0.25 * (hi - lo)  # the widening of scan's brackets: half the local spacing
    s = solve_in_sign_change(P, alpha, beam, guess, lo + h, hi - h, n_steps=n_steps)
    rest = np.isnan(s)  # no sign change at the polishing resolution: Newton in the bracket
    if rest.any():
        s[rest] = solve_bracketed(P, alpha, beam, guess[rest], lo[rest], hi[rest],
                                  n_steps=n_steps)
    if np.isnan(s).any():
        raise RuntimeError(f"shooting Newton did not converge at P={P:g}, "
                           f"alpha={np.degrees(alpha):g} deg from {np.isnan(s).sum()} of "
                           f"{s.size} guesses of the scan")
    s = np.sort(s)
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
    mag = None if beam.uniform else tuple(c[:, None] for c in
                                          beam.magnetization.coefficients(sh.zeta))
    q = -torque_dtheta(sh.theta, P, alpha, beam, mag)  # H = -d2/dzeta2 + q (physics.md)
    cross = np.signbit(sh.dy[1:]) != np.signbit(sh.dy[:-1])
    return -np.sum(np.where(cross, np.sign(q[1:] + q[:-1]), 0.0), axis=0).astype(int)


def _hermite(sh: Shot, j: int = 0) -> CubicHermiteSpline:
    return CubicHermiteSpline(sh.zeta, sh.theta[:, j], sh.dtheta[:, j])


def tip_quad(s: float, P: float, alpha: float, beam: Beam, n_steps: int | None = None):
    """Tip ``(theta_L, dx, dy)`` of Eq. 17 by adaptive quadrature of the RK4 solution."""
    sh = shoot(s, P, alpha, beam, n_steps)
    th = _hermite(sh)

    def stretch(z):
        return 1.0 + strain(th(z), P, alpha, beam, _mag_at(beam, z))

    opts = _quad_options(beam)
    dx = quad(lambda z: stretch(z) * np.cos(th(z)), 0.0, 1.0, **opts)[0]
    dy = quad(lambda z: stretch(z) * np.sin(th(z)), 0.0, 1.0, **opts)[0]
    return float(sh.theta[-1, 0]), dx, dy


def energy_quad(s: float, P: float, alpha: float, beam: Beam, n_steps: int | None = None):
    """``U*`` (physics.md) of the shot ``s`` by adaptive quadrature."""
    sh = shoot(s, P, alpha, beam, n_steps)
    th = _hermite(sh)
    dth = th.derivative()
    return quad(lambda z: 0.5 * dth(z) ** 2 + energy_density(th(z), P, alpha, beam,
                                                               _mag_at(beam, z)),
                0.0, 1.0, **_quad_options(beam))[0]


def _mag_at(beam: Beam, z):
    """The profile's ``(mc, ms)`` at ``z`` (None for the paper's beam)."""
    return None if beam.uniform else beam.magnetization.coefficients(z)


def _quad_options(beam: Beam) -> dict:
    """QUADPACK settings; the joints of a profile are break points (the integrands jump)."""
    opts = dict(epsabs=1e-11, epsrel=1e-11, limit=2000)
    if not beam.uniform:
        opts["points"] = beam.breaks
    return opts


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
