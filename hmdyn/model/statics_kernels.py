"""The couple of Eq. 18b at the collocation nodes, compiled (numba), for the statics' Newton and
continuation (:class:`hmdyn.model.collocation.Collocation`).

The same operations in the same order as :func:`hmdyn.model.physics.torque`, ``torque_dtheta``
and ``torque_dP`` (whose numpy forms stay the definition and the test oracle), so the statics
are unchanged to the last bit; at the statics' sizes (15..63 nodes) the numpy forms cost 8-12 us
a call in per-call overhead, these 1-2 us. ``c2 = 0.5 P P kappa``, ``q2 = P P kappa``,
``r2 = P kappa`` are formed by the caller as physics.py forms them. A module of its own, apart
from the dynamic kernels (:mod:`hmdyn.model.kernels`): a static run loads none of those.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["couple", "couple_dtheta_diag", "couple_dlam", "correct", "tangent", "newton_fixed"]


@njit(cache=True)
def couple(theta, P, alpha, c2):
    """``P sin(a - theta) + c2 sin(2a - 2theta)`` (:func:`hmdyn.model.physics.torque`)."""
    out = np.empty(theta.shape[0])
    for i in range(theta.shape[0]):
        d = alpha - theta[i]
        out[i] = P * np.sin(d) + c2 * np.sin(2.0 * d)
    return out


@njit(cache=True)
def couple_dtheta_diag(J, theta, P, alpha, q2):
    """``J_ii += -P cos(a - theta_i) - q2 cos(2a - 2theta_i)`` (the diagonal
    :func:`hmdyn.model.physics.torque_dtheta` adds to Eq. 18b's Jacobian); returns J."""
    for i in range(theta.shape[0]):
        d = alpha - theta[i]
        J[i, i] += -P * np.cos(d) - q2 * np.cos(2.0 * d)
    return J


@njit(cache=True)
def couple_dlam(theta, P, alpha, r2, q2, dP, da):
    """d torque / d lam along ``(dP, da)`` as :meth:`hmdyn.model.collocation.Collocation.G_lam`
    forms it: ``torque_dP dP`` (or 0 when ``dP`` is 0), then ``- torque_dtheta da`` when ``da``
    is not 0."""
    out = np.empty(theta.shape[0])
    for i in range(theta.shape[0]):
        d = alpha - theta[i]
        o = (np.sin(d) + r2 * np.sin(2.0 * d)) * dP if dP != 0.0 else 0.0
        if da != 0.0:
            o = o - (-P * np.cos(d) - q2 * np.cos(2.0 * d)) * da
        out[i] = o
    return out


# --- the continuation's and Newton's steps for the paper's beam, compiled --------------------
# The same operations in the same order as Collocation.G, G_u, G_lam (the couple above) and
# the numpy steps of hmdyn.statics.continuation._correct / _tangent and
# hmdyn.model.newton.newton; the products D2E u and the dot products go to BLAS and the solves
# to LAPACK's dgesv as numpy's do (the same library routines: the statics' points are
# unchanged to the last bit, tests/test_naming.py). At the statics' sizes (15..63 unknowns)
# most of a Newton step in numpy was per-call overhead (the Jacobian, the couple, its
# derivative, the border, the solve, each a call); compiled, the main job's continuation took
# less than half its time (bench_overhead: its initial state 0.112 -> 0.062 s, events 0.116 ->
# 0.049 s). ``field = (mode, P, alpha, P0, dP, a0, da)`` says what ``lam`` is:
# mode 0 P (alpha fixed), 1 alpha (P fixed), 2 the path ``(P0 + lam dP, a0 + lam da)``.


@njit(cache=True)
def _at(field, lam):
    """``(P, alpha, dP/dlam, dalpha/dlam)`` at ``lam`` as Collocation._pa and _dir give them."""
    mode = field[0]
    if mode == 0.0:
        return lam, field[2], 1.0, 0.0
    if mode == 1.0:
        return field[1], lam, 0.0, 1.0
    return field[3] + lam * field[4], field[5] + lam * field[6], field[4], field[6]


@njit(cache=True)
def _assemble(A, r, D2E, u, lam, field, kappa):
    """``A[:n, :n] = G_u``, ``A[:n, n] = G_lam`` and ``r[:n] = G`` at ``(u, lam)``."""
    n = u.shape[0]
    P, a, dP, da = _at(field, lam)
    Du = np.dot(D2E, u)
    c2 = 0.5 * P * P * kappa
    q2 = P * P * kappa
    r2 = P * kappa
    for i in range(n):
        for j in range(n):
            A[i, j] = D2E[i, j]
        d = a - u[i]
        A[i, i] += -P * np.cos(d) - q2 * np.cos(2.0 * d)
        o = (np.sin(d) + r2 * np.sin(2.0 * d)) * dP if dP != 0.0 else 0.0
        if da != 0.0:
            o = o - (-P * np.cos(d) - q2 * np.cos(2.0 * d)) * da
        A[i, n] = o
        r[i] = Du[i] + (P * np.sin(d) + c2 * np.sin(2.0 * d))


@njit(cache=True)
def _finite(x) -> bool:
    for v in x.flat:
        if not np.isfinite(v):
            return False
    return True


@njit(cache=True)
def correct(D2E, field, kappa, u_p, lam_p, t_u, t_lam, wu, wl, tol, roundoff, maxiter):
    """The continuation's corrector (continuation._correct): Newton on ``[G = 0;
    <t, x - x_p> = 0]``; ``(u, lam, iterations)``, iterations -1 where it fails."""
    n = u_p.shape[0]
    u = u_p.copy()
    lam = lam_p
    A = np.empty((n + 1, n + 1))
    r = np.empty(n + 1)
    wt = wu * t_u
    A[n, :n] = wt
    A[n, n] = wl * t_lam
    prev = np.inf
    for k in range(1, maxiter + 1):
        _assemble(A, r, D2E, u, lam, field, kappa)
        r[n] = np.dot(wt, u - u_p) + wl * t_lam * (lam - lam_p)
        if not (_finite(A) and _finite(r)):  # numpy's solve gives a non-finite step
            return u, lam, -1
        d = np.linalg.solve(A, -r)
        if not _finite(d):
            return u, lam, -1
        u += d[:n]
        lam += d[n]
        step = max(np.abs(d[:n]).max() / max(1.0, np.abs(u).max()),
                   abs(d[n]) / max(1.0, abs(lam)))
        if step <= tol or (step <= roundoff and step > 0.5 * prev):
            return u, lam, k
        prev = step
    return u, lam, -1


@njit(cache=True)
def tangent(D2E, field, kappa, u, lam, t_u_prev, t_lam_prev, wu, wl):
    """The tangent at ``(u, lam)`` oriented by the previous one (continuation._tangent), not
    yet normalised (numpy's ``t[n] ** 2`` is libm's pow, not the product a compiled square
    is: the caller normalises), and the Jacobian ``G_u`` there: ``(t, G_u)``."""
    n = u.shape[0]
    A = np.empty((n + 1, n + 1))
    r = np.empty(n + 1)
    _assemble(A, r, D2E, u, lam, field, kappa)
    J = A[:n, :n].copy()
    A[n, :n] = wu * t_u_prev
    A[n, n] = wl * t_lam_prev
    rhs = np.zeros(n + 1)
    rhs[n] = 1.0
    return np.linalg.solve(A, rhs), J


@njit(cache=True)
def newton_fixed(D2E, field, kappa, u0, lam, tol, roundoff, maxiter):
    """Newton on ``G(u, lam) = 0`` at fixed ``lam`` (hmdyn.model.newton.newton): ``(u, ok)``;
    a singular Jacobian raises numpy's LinAlgError, as numpy's solve does."""
    n = u0.shape[0]
    u = u0.copy()
    A = np.empty((n, n + 1))
    r = np.empty(n)
    prev = np.inf
    for _ in range(maxiter):
        _assemble(A, r, D2E, u, lam, field, kappa)
        J = A[:, :n].copy()
        if not (_finite(J) and _finite(r)):  # numpy iterates on NaN to maxiter: not converged
            return u, False
        du = np.linalg.solve(J, -r)
        u += du
        step = np.abs(du).max() / max(1.0, np.abs(u).max())
        if step <= tol or (step <= roundoff and step > 0.5 * prev):
            return u, True
        prev = step
    return u, False
