"""The discrete Eq. 18b as a continuation system.

The static problem ``theta'' + P sin(a - theta) + P^2/(2S) sin(2a - 2theta) = 0`` with
``theta(0) = 0, theta'(1) = 0`` is collocated at the interior Chebyshev nodes of the grid the
dynamics uses (:class:`hmdyn.model.cheb.BeamGrid`): :func:`eq18b` and :func:`eq18b_jacobian`
are the one definition of the discrete Eq. 18b, used here and by
:class:`hmdyn.model.beam_model.BeamModel`, so an equilibrium found here is an exact equilibrium
of the semi-discrete dynamic model at the same N.

:class:`Collocation` (parameter P or alpha) and :class:`PathSystem` (a straight segment of the
field program) supply Eq. 18b and its derivatives to Newton (:mod:`hmdyn.model.newton`) and to
the continuation (:mod:`hmdyn.statics.continuation`); the result types of the statics are in
:mod:`hmdyn.statics.branches`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .cheb import BeamGrid
from .geometry import tip
from .physics import (
    Beam,
    P_to_pstar,
    energy_density,
    torque,
    torque_dP,
    torque_dtheta,
    torque_dtheta2,
    torque_dtheta_dP,
)

__all__ = [
    "eq18b",
    "eq18b_jacobian",
    "nodal_magnetization",
    "Collocation",
    "PathSystem",
    "DEFAULT_N",
    "RESOLUTION_TOL",
    "NEUTRAL_TOL",
    "auto_N",
    "pitchfork_pstar",
    "normalize_alpha_deg",
]

DEFAULT_N = 40
#: Chebyshev tail (relative) above which a shape counts as under-resolved
RESOLUTION_TOL = 1e-8
#: eigenvalues of the second variation within this (times max(1, P)) of zero count as neutral
NEUTRAL_TOL = 1e-9


def auto_N(P_max: float) -> int:
    """Chebyshev degree for fields up to ``P_max``: 40, more once boundary layers of width
    ``1/sqrt(P)`` appear (converged to ~1e-12 in the tests' N-sweeps)."""
    if not np.isfinite(P_max):  # a field beyond float64 (P* = 1e308): no grid resolves it
        return 2**62
    return int(max(DEFAULT_N, 8 * np.ceil(0.75 * np.sqrt(abs(P_max)))))


def pitchfork_pstar(n: int, beam: Beam) -> float:
    """Eq. 26: P* of the n-th (odd n) pitchfork of the straight beam at alpha = 180 deg.

    Extensible: ``P* = 1.5 (1 - sqrt(1 - (n pi)^2 / S))``; inextensible: ``P = (n pi / 2)^2``.
    Returns ``nan`` when ``(n pi)^2 > S`` (no such pitchfork).
    """
    if beam.extensible:
        d = 1.0 - (n * np.pi) ** 2 / beam.S
        return 1.5 * (1.0 - np.sqrt(d)) if d >= 0 else float("nan")
    return P_to_pstar((n * np.pi / 2.0) ** 2, beam.S)


def normalize_alpha_deg(alpha_deg: float) -> float:
    """Map an angle to [0, 360) degrees."""
    a = float(alpha_deg) % 360.0
    return 0.0 if abs(a - 360.0) < 1e-12 else a



def eq18b(D2E: np.ndarray, theta, P: float, alpha: float, beam: Beam, mag=None) -> np.ndarray:
    """The discrete Eq. 18b at the interior nodes: ``D2E theta + torque(theta)``.

    Elastic plus magnetic moment, ``theta_zetazeta + P sin(alpha - theta)
    + P^2/(2S) sin(2 alpha - 2 theta)``; its zeros are the discrete equilibria. ``D2E`` is the
    grid's second-derivative matrix with the boundary conditions eliminated
    (:attr:`hmdyn.model.cheb.BeamGrid.D2E`); ``mag`` a programmed magnetization's ``(m cos
    phi, m sin phi)`` at the interior nodes (:func:`nodal_magnetization`).
    """
    if mag is None and beam.uniform and _vector(theta):
        # the paper's couple compiled (hmdyn.model.statics_kernels): the same numbers
        from .statics_kernels import couple

        return D2E @ theta + couple(theta, float(P), float(alpha), 0.5 * P * P * beam.kappa)
    return D2E @ theta + torque(theta, P, alpha, beam, mag)


def eq18b_jacobian(D2E: np.ndarray, theta, P: float, alpha: float, beam: Beam,
                   mag=None) -> np.ndarray:
    """d :func:`eq18b` / d theta, (n, n): ``D2E + diag(torque_theta)`` (minus Eq. 18b's H)."""
    J = np.array(D2E, dtype=float)
    if mag is None and beam.uniform and _vector(theta):
        from .statics_kernels import couple_dtheta_diag

        return couple_dtheta_diag(J, theta, float(P), float(alpha), P * P * beam.kappa)
    J.flat[:: J.shape[0] + 1] += torque_dtheta(theta, P, alpha, beam, mag)
    return J


def _vector(theta) -> bool:
    """A state the compiled couple takes: one float64 vector (other shapes use physics.py)."""
    return isinstance(theta, np.ndarray) and theta.ndim == 1 and theta.dtype == np.float64


def nodal_magnetization(beam: Beam, grid: BeamGrid, interior: bool = False):
    """``(mc, ms)`` of the beam's magnetization at the grid's nodes (``interior``: at the
    unknowns), or None for the paper's beam (whose formulas need none).

    Raises
    ------
    ValueError
        When the grid is not split at every joint of the profile (a Chebyshev series across a
        jump converges only algebraically; :func:`hmdyn.model.cheb.grid_for` splits it).
    """
    if beam.uniform:
        return None
    missing = set(beam.breaks) - set(grid.breaks)
    if missing:
        raise ValueError(f"the grid is not split at the magnetization's joints "
                         f"{sorted(missing)}: build it with hmdyn.model.cheb.grid_for(beam, N)")
    mc, ms = beam.magnetization.nodal(grid)
    return (mc[grid.inner], ms[grid.inner]) if interior else (mc, ms)


@dataclass(frozen=True)
class Collocation:
    """Eq. 18b collocated at the interior Chebyshev nodes, as a continuation system.

    ``G(u, lam) = D2E u + torque(u)``, with ``u`` theta at the interior nodes and ``lam``
    either P (``param="P"``, alpha fixed) or alpha in radians (``param="alpha"``, P fixed).
    """

    beam: Beam
    grid: BeamGrid
    alpha: float = 0.0
    P: float = 0.0
    param: str = "P"
    lam_scale: float = 1.0

    @property
    def n(self) -> int:
        return self.grid.n

    @cached_property
    def mag(self):
        """The magnetization's ``(mc, ms)`` at the unknowns (None for the paper's beam)."""
        return nodal_magnetization(self.beam, self.grid, interior=True)

    @cached_property
    def mag_full(self):
        """The same at every node."""
        return nodal_magnetization(self.beam, self.grid)

    @cached_property
    def compiled(self):
        """``(D2E, field, kappa)`` for the compiled steps of :mod:`hmdyn.model.statics_kernels`
        (``field``: what ``lam`` is, as :meth:`_pa` says), or None where they do not apply (a
        programmed magnetization: the numpy forms of physics.py)."""
        if self.mag is not None or not self.beam.uniform:
            return None
        mode = 0.0 if self.param == "P" else 1.0
        field = (mode, float(self.P), float(self.alpha), 0.0, 0.0, 0.0, 0.0)
        return np.ascontiguousarray(self.grid.D2E, dtype=float), field, float(self.beam.kappa)

    def _pa(self, lam):
        """``(P, alpha)`` at the parameter value ``lam``."""
        return (lam, self.alpha) if self.param == "P" else (self.P, lam)

    def _dir(self):
        """``(dP/dlam, dalpha/dlam)``."""
        return (1.0, 0.0) if self.param == "P" else (0.0, 1.0)

    def G(self, u, lam):
        P, a = self._pa(lam)
        return eq18b(self.grid.D2E, u, P, a, self.beam, self.mag)

    def G_u(self, u, lam):
        P, a = self._pa(lam)
        return eq18b_jacobian(self.grid.D2E, u, P, a, self.beam, self.mag)

    def G_lam(self, u, lam):
        P, a = self._pa(lam)
        dP, da = self._dir()
        if self.mag is None and self.beam.uniform and _vector(u) and (dP or da):
            # compiled (hmdyn.model.statics_kernels.couple_dlam): the same numbers
            from .statics_kernels import couple_dlam

            kap = self.beam.kappa
            return couple_dlam(u, float(P), float(a), P * kap, P * P * kap, float(dP), float(da))
        out = torque_dP(u, P, a, self.beam, self.mag) * dP if dP else 0.0
        if da:  # d torque / d alpha = -d torque / d theta
            out = out - torque_dtheta(u, P, a, self.beam, self.mag) * da
        return out

    def G_uu_v(self, u, lam, v):
        P, a = self._pa(lam)
        return np.diag(torque_dtheta2(u, P, a, self.beam, self.mag) * v)

    def G_ulam_v(self, u, lam, v):
        P, a = self._pa(lam)
        dP, da = self._dir()
        out = 0.0
        if dP:  # d/dP of torque_dtheta
            out = torque_dtheta_dP(u, P, a, self.beam, self.mag) * dP
        if da:  # d/dalpha of torque_dtheta
            out = out - torque_dtheta2(u, P, a, self.beam, self.mag) * da
        return out * v

    # observables -------------------------------------------------------------------------
    def full(self, u):
        return self.grid.full(u)

    def observe(self, u, lam):
        """``(theta_L, dx, dy, U*)`` of the state ``u``."""
        P, a = self._pa(lam)
        th = self.full(u)
        dx, dy = tip(th, self.grid, P, a, self.beam, self.mag_full)
        dth = self.grid.D @ th
        U = self.grid.w @ (0.5 * dth * dth + energy_density(th, P, a, self.beam, self.mag_full))
        return float(th[-1]), float(dx), float(dy), float(U)


@dataclass(frozen=True)
class PathSystem(Collocation):
    """Eq. 18b along a straight segment of the field: ``(alpha, P) = (a0, P0) + s (da, dP)``.

    The continuation parameter is ``s`` in [0, 1]; a fold in ``s`` is where the followed branch
    ceases to exist along the field program (the quasi-static prediction of a snap).
    """

    a0: float = 0.0
    da: float = 0.0
    P0: float = 0.0
    dP: float = 0.0

    @cached_property
    def compiled(self):
        """As :attr:`Collocation.compiled`, along the path."""
        if self.mag is not None or not self.beam.uniform:
            return None
        field = (2.0, 0.0, 0.0, float(self.P0), float(self.dP), float(self.a0), float(self.da))
        return np.ascontiguousarray(self.grid.D2E, dtype=float), field, float(self.beam.kappa)

    def _pa(self, s):
        return self.P0 + s * self.dP, self.a0 + s * self.da

    def _dir(self):
        return self.dP, self.da
