"""The beam's constitutive terms in the paper's dimensionless form (Eqs. 15-18): one place for each.

Every function is pure and vectorised over ``theta``. ``extensible=False`` drops the
extensibility correction ``P^2 / 2S`` and the centerline strain ``eps``, as the paper does for its
Fig. 4c (the inextensible hard-magnetic elastica of Wang et al. 2020).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_C_VISC",
    "DEFAULT_ETA",
    "DEFAULT_DAMPING",
    "deg_text",
    "Beam",
    "slenderness_to_S",
    "S_to_slenderness",
    "pstar_to_P",
    "P_to_pstar",
    "torque",
    "torque_dtheta",
    "torque_dtheta2",
    "torque_dP",
    "torque_dalpha",
    "energy_density",
    "strain",
    "hessian_potential",
]

#: Default viscous damping: with DEFAULT_ETA, first-mode damping ratio 0.15 on B3 at
#: alpha = 180 deg and 0.11 on B2 at 110 deg (L/h = 20.5, P* = 0.004); see
#: :meth:`BeamModel.damping_ratios`.
DEFAULT_C_VISC = 0.3
#: Default Kelvin-Voigt damping: modes above omega ~ 2/eta = 200 are overdamped, which takes
#: the high, stiff Chebyshev modes off the imaginary axis (where BDF 3-5 are unstable).
DEFAULT_ETA = 0.01
#: the default damping ``(c, eta)``: the scenario schema's defaults, the model the
#: work-precision study measures against (hmdyn bench) and the figures call "default"
DEFAULT_DAMPING = (DEFAULT_C_VISC, DEFAULT_ETA)



def deg_text(alpha_deg: float) -> str:
    """An angle in degrees as text with the digits that distinguish it (15 significant): at
    179.99999 deg a diagram has folds, at 180 deg pitchforks, and ``:g`` prints both as 180."""
    return f"{float(alpha_deg):.15g}"


def slenderness_to_S(slenderness: float) -> float:
    """``S = A L^2 / I = 12 (L/h)^2`` for a rectangular section of thickness h (Eq. 15);
    ``inf`` (not OverflowError) when the square overflows, for the caller's range check."""
    try:
        return 12.0 * float(slenderness) ** 2
    except OverflowError:
        return float("inf")


def S_to_slenderness(S: float) -> float:
    """Inverse of :func:`slenderness_to_S`."""
    return float(np.sqrt(S / 12.0))


def pstar_to_P(pstar, S: float):
    """``P = S P* / 3``: P* = |B0r||Ba| / (G mu0) and G = E / 3 (incompressible; Sec. 3)."""
    return np.asarray(pstar) * (S / 3.0) if np.ndim(pstar) else float(pstar) * S / 3.0


def P_to_pstar(P, S: float):
    """``P* = 3 P / S``."""
    return np.asarray(P) * (3.0 / S) if np.ndim(P) else 3.0 * float(P) / S


@dataclass(frozen=True)
class Beam:
    """Dimensionless beam: slenderness ratio S (Eq. 15) and whether the centerline stretches.

    Parameters
    ----------
    S : float
        ``A L^2 / I``; ``12 (L/h)^2`` for a rectangle.
    extensible : bool
        Keep the ``P^2/(2S)`` term of Eq. 16b/18b and the strain of Eq. 18a.
    """

    S: float
    extensible: bool = True

    def __post_init__(self):
        if not np.isfinite(self.S) or self.S <= 0:
            raise ValueError(f"S must be a positive number, got {self.S!r}")

    @property
    def slenderness(self) -> float:
        return S_to_slenderness(self.S)

    @property
    def kappa(self) -> float:
        """Coefficient of the P^2 terms: 1/S when extensible, else 0."""
        return 1.0 / self.S if self.extensible else 0.0

    def P(self, pstar):
        return pstar_to_P(pstar, self.S)

    def pstar(self, P):
        return P_to_pstar(P, self.S)


def torque(theta, P: float, alpha: float, beam: Beam):
    """Magnetic body couple of Eq. 18b: ``P sin(a - theta) + P^2/(2S) sin(2a - 2theta)``."""
    d = alpha - theta
    return P * np.sin(d) + 0.5 * P * P * beam.kappa * np.sin(2.0 * d)


def torque_dtheta(theta, P: float, alpha: float, beam: Beam):
    """d torque / d theta ``= -P cos(a - theta) - P^2/S cos(2a - 2theta)``."""
    d = alpha - theta
    return -P * np.cos(d) - P * P * beam.kappa * np.cos(2.0 * d)


def torque_dtheta2(theta, P: float, alpha: float, beam: Beam):
    """d^2 torque / d theta^2 ``= -P sin(a - theta) - 2 P^2/S sin(2a - 2theta)``."""
    d = alpha - theta
    return -P * np.sin(d) - 2.0 * P * P * beam.kappa * np.sin(2.0 * d)


def torque_dP(theta, P: float, alpha: float, beam: Beam):
    """d torque / d P ``= sin(a - theta) + P/S sin(2a - 2theta)``."""
    d = alpha - theta
    return np.sin(d) + P * beam.kappa * np.sin(2.0 * d)


def torque_dalpha(theta, P: float, alpha: float, beam: Beam):
    """d torque / d alpha ``= -d torque / d theta``."""
    return -torque_dtheta(theta, P, alpha, beam)


def energy_density(theta, P: float, alpha: float, beam: Beam):
    """Magnetic + stretching energy density with eps eliminated (physics.md, U*).

    ``-P cos(a - theta) - P^2/(2S) cos^2(a - theta)``; minus its theta-derivative is
    :func:`torque`, so Eq. 18b is the Euler-Lagrange equation of
    ``U* = int theta'^2/2 + energy_density``.
    """
    c = np.cos(alpha - theta)
    return -P * c - 0.5 * P * P * beam.kappa * c * c


def strain(theta, P: float, alpha: float, beam: Beam):
    """Centerline strain of Eq. 18a: ``eps = P/S cos(a - theta)`` (zero when inextensible)."""
    return P * beam.kappa * np.cos(alpha - theta)


def hessian_potential(theta, P: float, alpha: float, beam: Beam):
    """Potential q of the second variation ``H phi = -phi'' + q phi`` (physics.md).

    ``q = P cos(a - theta) + P^2/S cos(2a - 2theta) = -torque_dtheta``.
    """
    return -torque_dtheta(theta, P, alpha, beam)
