"""Centerline kinematics on the Chebyshev grid: the deformed shape and the tip (Eq. 17)."""

from __future__ import annotations

import numpy as np

from .cheb import BeamGrid
from .physics import Beam, strain

__all__ = ["centerline", "tip"]


def centerline(theta_full, grid: BeamGrid, P: float, alpha: float, beam: Beam, mag=None):
    """Deformed centerline ``(x, y)`` at the nodes, clamp at the origin (Eq. 17 plus zeta).

    Parameters
    ----------
    theta_full : array_like, shape (..., n_nodes)
        theta at all nodes (see :meth:`BeamGrid.full`).
    mag : (mc, ms), optional
        A programmed magnetization at the nodes (its strain, :func:`strain`).

    Returns
    -------
    x, y : ndarray, shape (..., n_nodes)
        ``x = int_0^zeta (1 + eps) cos theta``, ``y = int_0^zeta (1 + eps) sin theta``;
        the undeformed tip is ``(1, 0)``.
    """
    th = np.asarray(theta_full, dtype=float)
    stretch = 1.0 + strain(th, P, alpha, beam, mag)
    return (stretch * np.cos(th)) @ grid.J0.T, (stretch * np.sin(th)) @ grid.J0.T


def tip(theta_full, grid: BeamGrid, P: float, alpha: float, beam: Beam, mag=None):
    """Tip ``(dx, dy)`` of Eq. 17 by Clenshaw-Curtis quadrature (spectrally accurate)."""
    th = np.asarray(theta_full, dtype=float)
    stretch = 1.0 + strain(th, P, alpha, beam, mag)
    return (stretch * np.cos(th)) @ grid.w, (stretch * np.sin(th)) @ grid.w
