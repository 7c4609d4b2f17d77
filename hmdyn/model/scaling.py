"""Physical units <-> the dimensionless groups of Eq. 15: the one place units are converted.

SI throughout: lengths in m, moduli in Pa, flux densities in T, density in kg/m^3, time in s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .physics import slenderness_to_S

__all__ = ["MU0", "Physical"]

MU0 = 4e-7 * np.pi  # vacuum permeability, T m / A


@dataclass(frozen=True)
class Physical:
    """A rectangular hard-magnetic beam in SI units (the ``beam.physical`` scenario block).

    Parameters
    ----------
    L, h : float
        Length and thickness, m.
    E : float
        Young's modulus, Pa. The material is incompressible (Sec. 2, assumption v), so a shear
        modulus G may be given instead: E = 3 G.
    Br : float
        Residual flux density |B0r|, T.
    rho : float
        Mass density, kg/m^3 (sets the time unit only).
    Ba : float or None
        Applied flux density |Ba|, T; when given it fixes P*.
    """

    L: float
    h: float
    E: float
    Br: float
    rho: float | None = None
    Ba: float | None = None

    @property
    def G(self) -> float:
        return self.E / 3.0

    @property
    def slenderness(self) -> float:
        return self.L / self.h

    @property
    def S(self) -> float:
        """``S = A L^2 / I = 12 (L/h)^2`` (Eq. 15, rectangle;
        :func:`hmdyn.model.physics.slenderness_to_S`)."""
        return slenderness_to_S(self.L / self.h)

    def pstar(self, Ba: float | None = None) -> float:
        """``P* = |B0r| |Ba| / (G mu0)`` (Sec. 3)."""
        Ba = self.Ba if Ba is None else Ba
        if Ba is None:
            raise ValueError("no applied field |Ba| given")
        return self.Br * Ba / (self.G * MU0)

    def Ba_of_pstar(self, pstar: float) -> float:
        """Applied flux density (T) that gives ``pstar``."""
        return pstar * self.G * MU0 / self.Br

    @property
    def time_scale(self) -> float | None:
        """Seconds per unit tau: ``t = tau sqrt(rho A L^4 / (E I))`` (Eq. 15)."""
        if self.rho is None:
            return None
        return float(np.sqrt(self.rho * 12.0 * self.L**4 / (self.E * self.h**2)))
