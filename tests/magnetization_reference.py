"""Independent references for a beam with a programmed magnetization (issue 20).

Nothing here uses hmdyn: the profile is evaluated from the raw segments, the generalised Eq.
18b is shot segment by segment with its own RK4 (steps ending on every joint), every root of
the free-end condition is bracketed on a fine fan of shots and polished by Newton, and the
stability of each equilibrium comes from its own second variation by Sturm's oscillation
theorem (the Pruefer angle of the Jacobi field). Closed forms for small P complete it.

A profile is a list of ``(to, m, phi_start_deg, phi_end_deg)``.

The generalised Eq. 18b (docs/physics.md): ``theta'' + P m sin(alpha - theta - phi)
+ P^2/(2S) (m cos phi)^2 sin(2 alpha - 2 theta) = 0``, ``theta(0) = 0``, ``theta'(1) = 0``.
"""

import numpy as np


def coefficients(profile, zeta, k):
    """``(m cos phi, m sin phi)`` at ``zeta`` inside segment ``k`` of ``profile``."""
    a = 0.0 if k == 0 else profile[k - 1][0]
    b, m, p0, p1 = profile[k]
    if p0 == p1 and p0 % 180 == 0:  # along the axis: exactly (+-1, 0), no round-off
        return m * (1.0 if p0 % 360 == 0 else -1.0), 0.0
    phi = np.radians(p0 + (p1 - p0) * (zeta - a) / (b - a))
    return m * np.cos(phi), m * np.sin(phi)


def couple(theta, P, alpha, kappa, mc, ms):
    """The magnetic couple of the generalised Eq. 18b and its theta-derivative."""
    sd, cd = np.sin(alpha - theta), np.cos(alpha - theta)
    t = P * (mc * sd - ms * cd) + P * P * kappa * mc * mc * sd * cd
    dt = -P * (mc * cd + ms * sd) - P * P * kappa * mc * mc * (cd * cd - sd * sd)
    return t, dt


def shoot(s, P, alpha, profile, kappa, steps=2000, keep=False):
    """RK4 of theta'' = -couple and the Jacobi field y'' = -couple_theta y from the clamp with
    theta'(0) = s (vectorised over s), segment by segment. Returns theta(1), theta'(1), the
    Pruefer angle of the Jacobi field at the tip, and with ``keep`` the history."""
    s = np.atleast_1d(np.asarray(s, float))
    x = np.array([np.zeros_like(s), s.copy(), np.zeros_like(s), np.ones_like(s)])
    psi = np.zeros_like(s)  # unwrapped angle of (y', y): psi = atan2(y, y')

    def f(x, z, k):
        mc, ms = coefficients(profile, z, k)
        t, dt = couple(x[0], P, alpha, kappa, mc, ms)
        return np.array([x[1], -t, x[3], -dt * x[2]])

    hist, zs = [x.copy()], [0.0]
    a = 0.0
    for k, (b, *_ignored) in enumerate(profile):
        n = max(2, int(np.ceil(steps * (b - a))))
        h = (b - a) / n
        for i in range(n):
            z = a + i * h
            k1 = f(x, z, k)
            k2 = f(x + 0.5 * h * k1, z + 0.5 * h, k)
            k3 = f(x + 0.5 * h * k2, z + 0.5 * h, k)
            k4 = f(x + h * k3, z + h, k)
            new = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
            step = np.angle((new[3] + 1j * new[2]) / (x[3] + 1j * x[2]))
            psi += step  # each step turns the Jacobi field by much less than pi
            x = new
            if keep:
                hist.append(x.copy())
                zs.append(z + h)
        a = b
    out = (x[0], x[1], psi)
    if keep == "state":
        return x
    return out + ((np.array(zs), np.array(hist)),) if keep else out


def shoot_full(s, P, alpha, profile, kappa, steps=2000):
    """``[theta, theta', y, y']`` at the tip (:func:`shoot`)."""
    return shoot(s, P, alpha, profile, kappa, steps, keep="state")


def s_max(P, profile, kappa):
    """A bound on |theta'(0)| from the first integral (theta'^2/2 + G changes along the beam by
    the variation of G in zeta at most): generous, the scan only needs to cover it."""
    m = max(abs(seg[1]) for seg in profile)
    turn = sum(abs(np.radians(seg[3] - seg[2])) * abs(seg[1]) for seg in profile)
    g = abs(P) * m + 0.25 * P * P * kappa * m * m
    return np.sqrt(2 * (2 * g + 2 * len(profile) * g + 2 * abs(P) * turn + 1e-12))


def equilibria(P, alpha, profile, kappa, *, n_scan=2001, steps=600):
    """Every equilibrium at one field: ``[(theta_L, s, n_unstable)]`` sorted by theta_L.

    The roots of theta'(1; s) on a fan of ``n_scan`` shots over |s| <= :func:`s_max`, each
    bracket polished by Newton on the Jacobi field (converged to round-off). The number of
    unstable eigenvalues of the second variation ``H = -d^2/dzeta^2 - couple_theta``
    (Dirichlet at the clamp, Neumann at the tip) is, by Sturm's oscillation theorem, the
    number of its eigenfunctions whose Pruefer angle at the tip is below that of the Jacobi
    field: floor((psi(1) + pi/2) / pi)."""
    sb = s_max(P, profile, kappa)
    fan = np.linspace(-sb, sb, n_scan)
    r = shoot(fan, P, alpha, profile, kappa, steps)[1]
    # a root exactly on a shot (the straight beam at alpha = 0) opens the bracket it starts
    idx = np.nonzero((r[:-1] == 0.0) | (np.sign(r[:-1]) * np.sign(r[1:]) < 0))[0]
    lo, hi = fan[idx], fan[idx + 1]
    d = r[idx + 1] - r[idx]
    s = lo - r[idx] * (hi - lo) / np.where(d != 0.0, d, 1.0)  # secant inside each bracket
    for _ in range(6):  # Newton with d theta'(1)/ds = y'(1) of the Jacobi field, kept inside
        x = shoot_full(s, P, alpha, profile, kappa, steps)
        s = np.clip(s - x[1] / x[3], lo, hi)
    thl, _, psi = shoot(s, P, alpha, profile, kappa, steps)
    index = np.floor((psi + 0.5 * np.pi) / np.pi).astype(int)
    return sorted(zip(thl, s, index, strict=True))


def small_P_tip(alpha, profile):
    """``d theta_L / dP`` and ``d dy / dP`` at P = 0 for a piecewise-constant profile, in closed
    form. At first order in P, theta'' = -P g with g = m sin(alpha - phi) (the straight beam's
    couple), theta(0) = 0, theta'(1) = 0: theta'(zeta) = P int_zeta^1 g, so
    theta_L = P int_0^1 zeta g dzeta and dy = int theta = P int_0^1 (zeta - zeta^2/2) g."""
    thl = dy = 0.0
    a = 0.0
    for b, m, p0, p1 in profile:
        assert p0 == p1, "piecewise-constant profiles only"
        g = m * np.sin(alpha - np.radians(p0))
        thl += g * (b * b - a * a) / 2
        dy += g * ((b * b / 2 - b ** 3 / 6) - (a * a / 2 - a ** 3 / 6))
        a = b
    return thl, dy
