"""The beam's constitutive terms in the paper's dimensionless form (Eqs. 15-18): one place for each.

Every function is pure and vectorised over ``theta``. ``extensible=False`` drops the
extensibility correction ``P^2 / 2S`` and the centerline strain ``eps``, as the paper does for its
Fig. 4c (the inextensible hard-magnetic elastica of Wang et al. 2020).

A beam with a programmed magnetization (:mod:`hmdyn.model.magnetization`) passes ``mag = (mc,
ms)``, the profile's ``m cos phi`` and ``m sin phi`` at the same points as ``theta``; the terms
are then those of docs/physics.md ("Programmable magnetization"), which reduce to the paper's
for ``mc = 1, ms = 0``. The paper's beam passes ``mag=None`` and gets the paper's formulas
themselves; a programmed beam without ``mag`` is refused (a silent uniform answer would be
wrong).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .magnetization import UNIFORM, Magnetization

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
    "torque_dtheta_dP",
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
    """Dimensionless beam: slenderness ratio S (Eq. 15), whether the centerline stretches, and
    its magnetization profile.

    Parameters
    ----------
    S : float
        ``A L^2 / I``; ``12 (L/h)^2`` for a rectangle.
    extensible : bool
        Keep the ``P^2/(2S)`` term of Eq. 16b/18b and the strain of Eq. 18a.
    magnetization : Magnetization
        The remanence along the beam (:mod:`hmdyn.model.magnetization`); default the paper's
        uniform axial one.
    """

    S: float
    extensible: bool = True
    magnetization: Magnetization = UNIFORM

    def __post_init__(self):
        if not np.isfinite(self.S) or self.S <= 0:
            raise ValueError(f"S must be a positive number, got {self.S!r}")
        if not isinstance(self.magnetization, Magnetization):
            raise ValueError(f"magnetization must be a Magnetization, got "
                             f"{type(self.magnetization).__name__}")

    @property
    def slenderness(self) -> float:
        return S_to_slenderness(self.S)

    @property
    def kappa(self) -> float:
        """Coefficient of the P^2 terms: 1/S when extensible, else 0."""
        return 1.0 / self.S if self.extensible else 0.0

    @property
    def uniform(self) -> bool:
        """Magnetized as the paper's beam (one segment, m = 1, phi = 0)."""
        return self.magnetization.uniform

    @property
    def breaks(self) -> tuple[float, ...]:
        """The joints of the magnetization, where the Chebyshev grid splits."""
        return self.magnetization.breaks

    def mirrored(self) -> Beam:
        """The beam with the mirrored magnetization (``phi -> -phi``); itself when uniform."""
        if self.uniform:
            return self
        return Beam(self.S, self.extensible, self.magnetization.mirrored())

    def P(self, pstar):
        return pstar_to_P(pstar, self.S)

    def pstar(self, P):
        return P_to_pstar(P, self.S)


def _paper(beam: Beam, mag) -> bool:
    """True for the paper's formulas (``mag`` None); refuses a programmed beam without its
    profile's coefficients."""
    if mag is not None:
        return False
    if not beam.magnetization.uniform:
        raise ValueError("a beam with a programmed magnetization needs its coefficients "
                         "mag = (m cos phi, m sin phi) at the points of theta")
    return True


def torque(theta, P: float, alpha: float, beam: Beam, mag=None):
    """Magnetic body couple of Eq. 18b: ``P sin(a - theta) + P^2/(2S) sin(2a - 2theta)``.

    With ``mag = (mc, ms)``: ``P m sin(a - theta - phi) + P^2/(2S) mc^2 sin(2a - 2theta)``,
    ``m sin(a - theta - phi) = mc sin(a - theta) - ms cos(a - theta)`` (docs/physics.md).
    """
    d = alpha - theta
    if _paper(beam, mag):
        return P * np.sin(d) + 0.5 * P * P * beam.kappa * np.sin(2.0 * d)
    mc, ms = mag
    return P * (mc * np.sin(d) - ms * np.cos(d)) + 0.5 * P * P * beam.kappa * mc * mc * np.sin(
        2.0 * d)


def torque_dtheta(theta, P: float, alpha: float, beam: Beam, mag=None):
    """d torque / d theta ``= -P cos(a - theta) - P^2/S cos(2a - 2theta)`` (``mag``: ``-P
    (mc cos + ms sin)(a - theta) - P^2/S mc^2 cos(2a - 2theta)``)."""
    d = alpha - theta
    if _paper(beam, mag):
        return -P * np.cos(d) - P * P * beam.kappa * np.cos(2.0 * d)
    mc, ms = mag
    return -P * (mc * np.cos(d) + ms * np.sin(d)) - P * P * beam.kappa * mc * mc * np.cos(
        2.0 * d)


def torque_dtheta2(theta, P: float, alpha: float, beam: Beam, mag=None):
    """d^2 torque / d theta^2 ``= -P sin(a - theta) - 2 P^2/S sin(2a - 2theta)`` (``mag``:
    ``-P (mc sin - ms cos)(a - theta) - 2 P^2/S mc^2 sin(2a - 2theta)``)."""
    d = alpha - theta
    if _paper(beam, mag):
        return -P * np.sin(d) - 2.0 * P * P * beam.kappa * np.sin(2.0 * d)
    mc, ms = mag
    return -P * (mc * np.sin(d) - ms * np.cos(d)) - 2.0 * P * P * beam.kappa * mc * mc * np.sin(
        2.0 * d)


def torque_dP(theta, P: float, alpha: float, beam: Beam, mag=None):
    """d torque / d P ``= sin(a - theta) + P/S sin(2a - 2theta)`` (``mag``: ``(mc sin - ms
    cos)(a - theta) + P/S mc^2 sin(2a - 2theta)``)."""
    d = alpha - theta
    if _paper(beam, mag):
        return np.sin(d) + P * beam.kappa * np.sin(2.0 * d)
    mc, ms = mag
    return mc * np.sin(d) - ms * np.cos(d) + P * beam.kappa * mc * mc * np.sin(2.0 * d)


def torque_dtheta_dP(theta, P: float, alpha: float, beam: Beam, mag=None):
    """d^2 torque / d theta d P ``= -cos(a - theta) - 2 P/S cos(2a - 2theta)`` (``mag``:
    ``-(mc cos + ms sin)(a - theta) - 2 P/S mc^2 cos(2a - 2theta)``)."""
    d = alpha - theta
    if _paper(beam, mag):
        return -np.cos(d) - 2.0 * P * beam.kappa * np.cos(2.0 * d)
    mc, ms = mag
    return -(mc * np.cos(d) + ms * np.sin(d)) - 2.0 * P * beam.kappa * mc * mc * np.cos(2.0 * d)


def torque_dalpha(theta, P: float, alpha: float, beam: Beam, mag=None):
    """d torque / d alpha ``= -d torque / d theta``."""
    return -torque_dtheta(theta, P, alpha, beam, mag)


def energy_density(theta, P: float, alpha: float, beam: Beam, mag=None):
    """Magnetic + stretching energy density with eps eliminated (physics.md, U*).

    ``-P cos(a - theta) - P^2/(2S) cos^2(a - theta)``; minus its theta-derivative is
    :func:`torque`, so Eq. 18b is the Euler-Lagrange equation of
    ``U* = int theta'^2/2 + energy_density``. With ``mag``: ``-P m cos(a - theta - phi)
    - P^2/(2S) mc^2 cos^2(a - theta)``.
    """
    c = np.cos(alpha - theta)
    if _paper(beam, mag):
        return -P * c - 0.5 * P * P * beam.kappa * c * c
    mc, ms = mag
    return -P * (mc * c + ms * np.sin(alpha - theta)) - 0.5 * P * P * beam.kappa * mc * mc * c * c


def strain(theta, P: float, alpha: float, beam: Beam, mag=None):
    """Centerline strain of Eq. 18a: ``eps = P/S cos(a - theta)`` (zero when inextensible);
    with ``mag``: ``P/S mc cos(a - theta)``."""
    if _paper(beam, mag):
        return P * beam.kappa * np.cos(alpha - theta)
    return P * beam.kappa * mag[0] * np.cos(alpha - theta)


def hessian_potential(theta, P: float, alpha: float, beam: Beam, mag=None):
    """Potential q of the second variation ``H phi = -phi'' + q phi`` (physics.md).

    ``q = P cos(a - theta) + P^2/S cos(2a - 2theta) = -torque_dtheta``.
    """
    return -torque_dtheta(theta, P, alpha, beam, mag)
