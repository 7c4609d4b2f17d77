"""Pseudo-arclength continuation of G(u, lam) = 0 with fold and bifurcation location.

The continuation is generic: a *system* supplies ``G(u, lam)``, ``G_u``, ``G_lam`` and, for the
exact location of critical points, the second derivatives contracted with a vector
(``G_uu v`` as a matrix and ``G_ulam v`` as a vector). :mod:`hmdyn.model.collocation` provides the
Chebyshev collocation system of Eq. 18b.

References
----------
Keller, H. B. (1977), Numerical solution of bifurcation and nonlinear eigenvalue problems.
Werner, B. & Spence, A. (1984), SIAM J. Numer. Anal. 21, 388: the fold system below is regular at
symmetry-breaking pitchforks too, which is why one Newton solver locates both kinds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.newton import (  # re-exported: the continuation's Newton and stability
    ROUNDOFF_STEP,
    ContinuationError,
    System,
    _converged,
    newton,
    stability,
)

__all__ = [
    "System",
    "ContinuationError",
    "Point",
    "Curve",
    "newton",
    "trace",
    "locate_critical",
    "locate_symmetric",
    "solve_critical",
    "stability",
    "parity",
]


@dataclass
class Point:
    u: np.ndarray
    lam: float
    t_u: np.ndarray
    t_lam: float
    min_eig: float
    n_neg: int


@dataclass
class Curve:
    """Points along one continuation run, with the critical points found between them."""

    points: list[Point] = field(default_factory=list)
    critical: list[dict] = field(default_factory=list)
    exit: str = ""  # "lam_max", "lam_min", "closed", "max_points"


def _metric(system: System):
    # RMS norm on u and lam measured in units of lam_scale, so the step is dimension-free.
    return 1.0 / system.n, 1.0 / system.lam_scale**2


def _tangent(system: System, u, lam, t_u_prev, t_lam_prev, G_u=None):
    t_u, t_lam, _ = _tangent_J(system, u, lam, t_u_prev, t_lam_prev, G_u)
    return t_u, t_lam


def _tangent_J(system: System, u, lam, t_u_prev, t_lam_prev, G_u=None):
    """The unit tangent at ``(u, lam)`` oriented by ``(t_u_prev, t_lam_prev)``, and the
    Jacobian ``G_u`` there (given, or formed here): ``(t_u, t_lam, G_u)``."""
    wu, wl = _metric(system)
    n = system.n
    kern = getattr(system, "compiled", None)
    if kern is not None and G_u is None:  # the same solve compiled (model.statics_kernels)
        from ..model.statics_kernels import tangent

        t, G_u = tangent(*kern, u, float(lam), np.asarray(t_u_prev, float),
                         float(t_lam_prev), wu, wl)
    else:
        G_u = system.G_u(u, lam) if G_u is None else G_u
        A = np.empty((n + 1, n + 1))
        A[:n, :n] = G_u
        A[:n, n] = system.G_lam(u, lam)
        A[n, :n] = wu * t_u_prev
        A[n, n] = wl * t_lam_prev
        rhs = np.zeros(n + 1)
        rhs[n] = 1.0
        t = np.linalg.solve(A, rhs)
    # (numpy's t[n] ** 2 is libm's pow, which a compiled square is not: normalised here)
    t /= np.sqrt(wu * t[:n] @ t[:n] + wl * t[n] ** 2)
    return t[:n], float(t[n]), G_u


def _correct(system: System, u_p, lam_p, t_u, t_lam, *, tol, maxiter):
    """Newton on ``[G = 0; <t, x - x_p> = 0]``; returns ``(u, lam, iterations)`` or ``None``."""
    wu, wl = _metric(system)
    kern = getattr(system, "compiled", None)
    if kern is not None:  # the same steps compiled (model.statics_kernels)
        from ..model.statics_kernels import correct

        try:
            u, lam, k = correct(*kern, u_p, float(lam_p), t_u, float(t_lam), wu, wl, tol,
                                ROUNDOFF_STEP, maxiter)
        except np.linalg.LinAlgError:  # singular: as numpy's solve below
            return None
        return (u, float(lam), k) if k > 0 else None
    n = system.n
    u, lam = u_p.copy(), float(lam_p)
    A = np.empty((n + 1, n + 1))
    A[n, :n] = wu * t_u
    A[n, n] = wl * t_lam
    prev = np.inf
    for k in range(1, maxiter + 1):
        A[:n, :n] = system.G_u(u, lam)
        A[:n, n] = system.G_lam(u, lam)
        r = np.empty(n + 1)
        r[:n] = system.G(u, lam)
        r[n] = wu * t_u @ (u - u_p) + wl * t_lam * (lam - lam_p)
        try:
            d = np.linalg.solve(A, -r)
        except np.linalg.LinAlgError:
            return None
        if not np.isfinite(d).all():
            return None
        u += d[:n]
        lam += d[n]
        # (array methods, not np.max: the same maxima without numpy's dispatch per call)
        step = max(float(np.abs(d[:n]).max()) / max(1.0, float(np.abs(u).max())),
                   abs(float(d[n])) / max(1.0, abs(lam)))
        if _converged(step, prev, tol):
            return u, lam, k
        prev = step
    return None


def _fix_lam(system: System, u_guess, lam: float):
    return newton(system, u_guess, lam)


def trace(
    system: System,
    u0,
    lam0: float,
    direction,
    *,
    lam_min: float,
    lam_max: float,
    h0: float = 0.02,
    h_min: float = 1e-7,
    h_max: float = 0.05,
    max_points: int = 2000,
    max_turn_deg: float = 8.0,
    tol: float = 1e-12,
    closed_check=None,
    generic: bool = False,
    stop_at_fold: bool = False,
    count=None,
) -> Curve:
    """Follow a solution curve from ``(u0, lam0)`` until ``lam`` leaves ``[lam_min, lam_max]``.

    Parameters
    ----------
    direction : tuple (t_u, t_lam)
        Any vector whose tangent component fixes the initial orientation.
    h0, h_min, h_max : float
        Arclength steps in the scaled metric (RMS of u, lam / lam_scale).
    max_turn_deg : float
        Largest angle between successive tangents (keeps folds and plots resolved).
    closed_check : callable, optional
        ``closed_check(u, lam) -> bool``; stop when it returns True (e.g. back at a seed).
    generic : bool
        No bifurcations are expected (e.g. a field angle off 0/180 deg): a change of stability
        without a fold is then a jump between branches, not an event.
    stop_at_fold : bool
        End at the first fold (exit ``"fold"``), with the point past it (the same points).
    count : callable, optional
        ``(system, u, lam, G_u) -> (min_eig, n_neg)``: :func:`stability`, or :func:`parity`.

    Returns
    -------
    Curve
        Points in order, the last one exactly on the boundary it left through, and the folds
        (sign change of ``dlam/ds``) and bifurcations (change of the number of negative
        eigenvalues of ``-G_u`` with no fold) found between points, located exactly.

    Raises
    ------
    ContinuationError
        When Newton fails even at the smallest step, when a step still jumps between branches
        at the smallest step (near a sharp imperfect pitchfork a step can land on another branch
        and converge: each step is checked and retried smaller, :func:`_attempt`), or when a
        fold or bifurcation found between two points cannot be located there.
    """
    curve = Curve()
    u = np.array(u0, dtype=float)
    lam = float(lam0)
    t_u, t_lam = _tangent(system, u, lam, np.asarray(direction[0], float), float(direction[1]))
    me, nn = (count := count or stability)(system, u, lam, None)
    curve.points.append(Point(u.copy(), lam, t_u, t_lam, me, nn))
    h = h0
    while len(curve.points) < max_points:
        step = _attempt(system, curve, h, lam_min=lam_min, lam_max=lam_max, h_min=h_min,
                        max_turn_deg=max_turn_deg, tol=tol, generic=generic, count=count)
        if step is None:  # retry smaller
            h = max(h * 0.5, h_min)
            continue
        pt, cp, edge, cosang, iters = step
        if cp is not None:
            curve.critical.append(cp)
        curve.points.append(pt)
        curve.exit = _exit(curve, cp, edge, lam_max, stop_at_fold, closed_check)
        if curve.exit:
            return curve
        # step control: fewer Newton iterations and a straighter path allow a longer step
        turn = np.degrees(np.arccos(_clip(cosang, -1.0, 1.0)))
        grow = 1.5 if iters <= 3 and turn < 0.5 * max_turn_deg else (1.0 if iters <= 5 else 0.7)
        h = float(_clip(h * grow, h_min, h_max))
    curve.exit = "max_points"
    return curve


def _clip(x, lo: float, hi: float):
    """``np.clip`` of one number (the same value; without numpy's 8 us of dispatch a call)."""
    return lo if x < lo else hi if x > hi else x


def _exit(curve: Curve, cp, edge, lam_max: float, stop_at_fold: bool, closed_check) -> str:
    """Why :func:`trace` ends at the point just added to ``curve`` ('' when it goes on)."""
    pt = curve.points[-1]
    if stop_at_fold and cp is not None and cp["kind"] == "fold":
        return "fold"
    if edge is not None:
        return "lam_max" if edge == lam_max else "lam_min"
    if closed_check is not None and len(curve.points) > 3 and closed_check(pt.u, pt.lam):
        return "closed"
    return ""


def _attempt(system: System, curve: Curve, h: float, *, lam_min: float, lam_max: float,
             h_min: float, max_turn_deg: float, tol: float, generic: bool, count=stability):
    """One predictor-corrector step of size ``h`` from the last point of ``curve``.

    Returns ``(point, critical point or None, edge or None, cos of the turn, Newton
    iterations)``, or ``None`` when the step is to be retried at ``max(h / 2, h_min)`` (the
    corrector failed, the tangent turned more than ``max_turn_deg``, the landing on the window's
    edge failed, or the step jumped between branches); raises :class:`ContinuationError` where
    no smaller step is left (see :func:`trace`).
    """
    prev = curve.points[-1]
    wu, wl = _metric(system)
    res = _correct(system, prev.u + h * prev.t_u, prev.lam + h * prev.t_lam, prev.t_u,
                   prev.t_lam, tol=tol, maxiter=8)
    if res is None:
        if h * 0.5 < h_min:
            raise ContinuationError(
                f"continuation step fell below {h_min:g} at lam={prev.lam:.10g}"
            )
        return None
    u, lam, iters = res
    # the tangent, and the Jacobian for the stability at the new point
    t_u, t_lam, J = _tangent_J(system, u, lam, prev.t_u, prev.t_lam)
    cosang = wu * t_u @ prev.t_u + wl * t_lam * prev.t_lam
    if cosang < np.cos(np.radians(max_turn_deg)) and h > h_min:
        return None
    # leaving the window: land exactly on the boundary at fixed lam
    edge = None
    if lam > lam_max or lam < lam_min:
        edge = lam_max if lam > lam_max else lam_min
        f = (edge - prev.lam) / (lam - prev.lam)
        try:
            u = _fix_lam(system, prev.u + f * (u - prev.u), edge)
        except ContinuationError:
            if h <= h_min:
                raise
            return None
        lam = edge
        t_u, t_lam, J = _tangent_J(system, u, lam, prev.t_u, prev.t_lam)
    me, nn = count(system, u, lam, J)
    pt = Point(u, lam, t_u, t_lam, me, nn)
    cp = None
    why = _jump(system, prev, pt, h, generic)
    if why is None:
        try:
            cp = _events(system, curve, prev, pt)
        except ContinuationError as exc:
            why = str(exc)
    if why is not None:
        if h <= h_min:
            raise ContinuationError(
                f"a continuation step jumped between branches at lam={prev.lam:.10g} "
                f"({why}), even at the smallest step {h_min:g}")
        return None
    return pt, cp, edge, cosang, iters


def parity(system: System, u, lam, G_u=None) -> tuple[float, int]:
    """``(nan, parity of the number of negative eigenvalues of -G_u)``, from the sign of
    ``det(-G_u)`` (an LU factorisation, a tenth of the eigenvalues' cost): the spectrum is real
    to round-off (:func:`stability`), so the determinant's sign is ``(-1)^n_neg``. A count for
    :func:`trace` where only its changes by one matter (a fold flips it; so does a simple
    bifurcation) and not the eigenvalues (``min_eig`` is nan).

    Raises
    ------
    ContinuationError
        When ``G_u`` is singular to working precision (no sign).
    """
    from scipy.linalg.lapack import dgetrf  # (numpy's slogdet wraps the same, at 3x the cost)

    lu, piv, info = dgetrf(-(system.G_u(u, lam) if G_u is None else G_u))
    d = np.diagonal(lu)
    if info != 0 or not np.isfinite(d).all():
        raise ContinuationError(f"the Jacobian is singular at lam={lam:.10g}")
    # det = (-1)^(row swaps) prod(diag U); piv is 0-based here
    flips = np.count_nonzero(d < 0.0) + np.count_nonzero(piv != np.arange(piv.size))
    return float("nan"), flips % 2


def _dist(system: System, a: Point, b: Point) -> float:
    wu, wl = _metric(system)
    du = b.u - a.u
    return float(np.sqrt(wu * du @ du + wl * (b.lam - a.lam) ** 2))


def _jump(system: System, a: Point, b: Point, h: float, generic: bool) -> str | None:
    """Why the step ``a`` -> ``b`` (of size ``h``) left the curve, or ``None`` (see _attempt)."""
    d = _dist(system, a, b)
    if d > 1.5 * h:
        return f"moved {d / h:.3g} times the step"
    fold = a.t_lam * b.t_lam < 0.0
    dn = b.n_neg - a.n_neg
    if abs(dn) > 1:
        return f"the unstable count changed by {dn}"
    if fold and dn == 0:
        return "dlam/ds changed sign with no change of stability"
    if generic and not fold and dn != 0:
        return "stability changed with no fold"
    return None


def _events(system: System, curve: Curve, a: Point, b: Point) -> dict | None:
    """The critical point between ``a`` and ``b``, located, or ``None`` when there is none.

    Raises :class:`ContinuationError` when it cannot be located between them (the caller
    retries the step smaller): a location failure is never dropped.
    """
    fold = a.t_lam * b.t_lam < 0.0
    if not (fold or a.n_neg != b.n_neg):
        return None
    kind = "fold" if fold else "bifurcation"
    trivial = max(np.max(np.abs(a.u)), np.max(np.abs(b.u))) < 1e-9
    if kind == "bifurcation" and trivial:
        cp = locate_symmetric(system, 0.5 * (a.lam + b.lam))
        lo, hi = sorted((a.lam, b.lam))
        if not lo - 1e-9 * max(1.0, hi) <= cp["lam"] <= hi + 1e-9 * max(1.0, hi):
            raise ContinuationError(f"the bifurcation located at lam={cp['lam']:.10g} is not "
                                    f"between lam={a.lam:.10g} and {b.lam:.10g}")
    else:
        cp = locate_critical(system, a, b)
        c = Point(cp["u"], cp["lam"], a.t_u, 0.0, 0.0, 0)
        h = _dist(system, a, b)
        if max(_dist(system, a, c), _dist(system, b, c)) > 1.5 * h + 1e-12:
            raise ContinuationError(f"the {kind} located at lam={cp['lam']:.10g} is not between "
                                    f"lam={a.lam:.10g} and {b.lam:.10g}")
    cp["kind"] = kind
    cp["index"] = len(curve.points)  # lies between points index-1 and index
    return cp


def _null_guess(system: System, u, lam):
    J = system.G_u(u, lam)
    ev, V = np.linalg.eig(J)
    k = int(np.argmin(np.abs(ev)))
    v = V[:, k].real
    return v / np.linalg.norm(v)


def locate_critical(system: System, a: Point, b: Point, *, tol=1e-13, maxiter=40):
    """Solve the fold system ``G = 0, G_u v = 0, l.v = 1`` from the bracket ``a``-``b``.

    Returns a dict with ``u``, ``lam`` and the null vector ``v`` (normalised, last component
    >= 0 so that it points toward increasing tip angle), or raises :class:`ContinuationError`.
    """
    ta = a.t_lam
    f = ta / (ta - b.t_lam) if a.t_lam * b.t_lam < 0 else 0.5
    u = a.u + f * (b.u - a.u)
    lam = a.lam + f * (b.lam - a.lam)
    v = _null_guess(system, u, lam)
    cp = solve_critical(system, u, lam, v, tol=tol, maxiter=maxiter)
    if cp["v"][-1] < 0:
        cp["v"] = -cp["v"]
    return cp


def locate_symmetric(system: System, lam0: float, v0=None, *, tol=1e-14, maxiter=40):
    """Pitchfork on the trivial branch ``u = 0``: solve ``G_u(0, lam) v = 0, l.v = 1``.

    In the full space the fold system is singular at a symmetric pitchfork; restricted to the
    symmetric subspace (here the single point ``u = 0``) it is regular (Werner & Spence 1984).
    """
    n = system.n
    u = np.zeros(n)
    v = _null_guess(system, u, lam0) if v0 is None else np.asarray(v0, float)
    v = v / np.linalg.norm(v)
    ell = v.copy()
    lam = float(lam0)
    A = np.zeros((n + 1, n + 1))
    A[n, :n] = ell
    for _ in range(maxiter):
        Gu = system.G_u(u, lam)
        A[:n, :n] = Gu
        A[:n, n] = system.G_ulam_v(u, lam, v)
        r = np.concatenate([Gu @ v, [ell @ v - 1.0]])
        d = np.linalg.solve(A, -r)
        v += d[:n]
        lam += d[n]
        if np.max(np.abs(d)) <= tol * max(1.0, abs(lam)) * 10:
            vn = v / np.linalg.norm(v)
            return {"u": u, "lam": lam, "v": vn if vn[-1] >= 0 else -vn}
    raise ContinuationError(f"pitchfork Newton did not converge near lam={lam:.10g}")


def solve_critical(system: System, u, lam, v, *, tol=1e-13, maxiter=40):
    """Newton on the extended (Werner-Spence) system from a guess ``(u, lam, v)``."""
    n = system.n
    u = np.array(u, float)
    v = np.array(v, float)
    v /= np.linalg.norm(v)
    ell = v.copy()
    lam = float(lam)
    A = np.zeros((2 * n + 1, 2 * n + 1))
    for _ in range(maxiter):
        Gu = system.G_u(u, lam)
        A[:n, :n] = Gu
        A[:n, 2 * n] = system.G_lam(u, lam)
        A[n : 2 * n, :n] = system.G_uu_v(u, lam, v)
        A[n : 2 * n, n : 2 * n] = Gu
        A[n : 2 * n, 2 * n] = system.G_ulam_v(u, lam, v)
        A[2 * n, n : 2 * n] = ell
        r = np.concatenate([system.G(u, lam), Gu @ v, [ell @ v - 1.0]])
        try:
            d = np.linalg.solve(A, -r)
        except np.linalg.LinAlgError as exc:
            raise ContinuationError(f"fold system singular near lam={lam:.10g}") from exc
        u += d[:n]
        v += d[n : 2 * n]
        lam += d[2 * n]
        if np.max(np.abs(d)) <= tol * max(1.0, np.max(np.abs(u)), abs(lam)) * 10:
            # keep the orientation of the guess, so a sequence of solves stays continuous
            return {"u": u, "lam": lam, "v": v / np.linalg.norm(v)}
    raise ContinuationError(f"fold system Newton did not converge near lam={lam:.10g}")
