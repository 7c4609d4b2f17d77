"""Centerline kinematics on the Chebyshev grid: the deformed shape and the tip (Eq. 17)."""

from __future__ import annotations

import numpy as np

from .cheb import BeamGrid
from .physics import Beam, strain

__all__ = ["centerline", "tip"]


def centerline(theta_full, grid: BeamGrid, P: float, alpha: float, beam: Beam):
    """Deformed centerline ``(x, y)`` at the nodes, clamp at the origin (Eq. 17 plus zeta).

    Parameters
    ----------
    theta_full : array_like, shape (..., N + 1)
        theta at all nodes (see :meth:`BeamGrid.full`).

    Returns
    -------
    x, y : ndarray, shape (..., N + 1)
        ``x = int_0^zeta (1 + eps) cos theta``, ``y = int_0^zeta (1 + eps) sin theta``;
        the undeformed tip is ``(1, 0)``.
    """
    th = np.asarray(theta_full, dtype=float)
    stretch = 1.0 + strain(th, P, alpha, beam)
    return (stretch * np.cos(th)) @ grid.J0.T, (stretch * np.sin(th)) @ grid.J0.T


def tip(theta_full, grid: BeamGrid, P: float, alpha: float, beam: Beam):
    """Tip ``(dx, dy)`` of Eq. 17 by Clenshaw-Curtis quadrature (spectrally accurate)."""
    th = np.asarray(theta_full, dtype=float)
    stretch = 1.0 + strain(th, P, alpha, beam)
    return (stretch * np.cos(th)) @ grid.w, (stretch * np.sin(th)) @ grid.w
