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

__all__ = ["couple", "couple_dtheta_diag", "couple_dlam"]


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
