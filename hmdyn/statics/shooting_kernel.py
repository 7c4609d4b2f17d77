"""Compiled RK4 of the shooting method (Eq. 20 and its variational equation), over a fan of
shots at once (numba).

The shooting integrates ``theta'' = -torque(theta)`` from the clamp for every initial curvature
of a fan; at P = 4000 (L/h = 100, P* = 0.1) that is 16 000 RK4 steps per shot, and the same
steps written as numpy operations over the fan cost about 20 us per step in per-call overhead
alone (a scan of a few hundred shots and a Newton solve took seconds). Here each shot is one
loop over its steps in compiled code, with the same arithmetic in the same order as the
classical RK4 of :func:`hmdyn.statics.shooting.shoot` always did, so the shots are unchanged.

The couple is passed in by its coefficients, not baked in: on a stretch of the beam where they
are constant, ``torque = c1 sin(a - theta) + c2 sin(2 a - 2 theta)`` and ``d torque / d theta
= -q1 cos(a - theta) - q2 cos(2 a - 2 theta)`` (Eq. 18b: ``c1 = q1 = P``, ``c2 = P^2 / (2 S)``,
``q2 = P^2 / S``, ``a = alpha``; :func:`hmdyn.model.physics.torque`). A beam whose couple changes
along it is integrated stretch by stretch: the kernel continues from the state it is given and
writes its history from a given row.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["rk4_fan"]


@njit(cache=True)
def _rates(th, dth, y, dy, c1, c2, q1, q2, a, variational, out):
    """``out = [theta', theta'', y', y'']`` of Eq. 20b and its Jacobi field ``y = d theta/d s``
    (``y'' = -(d torque / d theta) y``), at one point of one shot."""
    d = a - th
    out[0] = dth
    out[1] = -(c1 * np.sin(d) + c2 * np.sin(2.0 * d))
    if variational:
        out[2] = dy
        out[3] = -(-q1 * np.cos(d) - q2 * np.cos(2.0 * d)) * y


@njit(cache=True)
def rk4_fan(x, c1, c2, q1, q2, a, h, n, variational, hist, row0):
    """``n`` classical RK4 steps of size ``h`` for each column of ``x``, in place.

    Parameters
    ----------
    x : (2, m) or (4, m) float array
        ``[theta, theta']`` (and ``[y, y']`` with ``variational``) of m shots; overwritten with
        the state after the steps.
    c1, c2, q1, q2, a : float
        The couple's coefficients on this stretch (module docstring).
    h : float
    n : int
    variational : bool
        Integrate the Jacobi field too (``x`` has 4 rows).
    hist : (rows, k, m) float array
        With ``rows > 0``: the state after step ``i`` is written to ``hist[row0 + i + 1]``
        (``hist[row0]`` is left to the caller); with ``rows == 0`` nothing is stored.

    Returns
    -------
    x
    """
    k = x.shape[0]
    m = x.shape[1]
    store = hist.shape[0] > 0
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    z = np.zeros(4)
    s = np.zeros(4)
    hh = 0.5 * h
    h6 = h / 6.0
    for j in range(m):
        for r in range(k):
            z[r] = x[r, j]
        for i in range(n):
            _rates(z[0], z[1], z[2], z[3], c1, c2, q1, q2, a, variational, k1)
            for r in range(k):
                s[r] = z[r] + hh * k1[r]
            _rates(s[0], s[1], s[2], s[3], c1, c2, q1, q2, a, variational, k2)
            for r in range(k):
                s[r] = z[r] + hh * k2[r]
            _rates(s[0], s[1], s[2], s[3], c1, c2, q1, q2, a, variational, k3)
            for r in range(k):
                s[r] = z[r] + h * k3[r]
            _rates(s[0], s[1], s[2], s[3], c1, c2, q1, q2, a, variational, k4)
            for r in range(k):
                z[r] = z[r] + h6 * (k1[r] + 2.0 * (k2[r] + k3[r]) + k4[r])
            if store:
                for r in range(k):
                    hist[row0 + i + 1, r, j] = z[r]
        for r in range(k):
            x[r, j] = z[r]
    return x
