"""The discrete Eq. 18b as a continuation system, and the result types of the statics.

The static problem ``theta'' + P sin(a - theta) + P^2/(2S) sin(2a - 2theta) = 0`` with
``theta(0) = 0, theta'(1) = 0`` is collocated at the interior Chebyshev nodes of the grid the
dynamics uses (:class:`hmdyn.cheb.BeamGrid`): :func:`eq18b` and :func:`eq18b_jacobian` are the one
definition of the discrete Eq. 18b, used here and by :class:`hmdyn.model.BeamModel`, so an
equilibrium found here is an exact equilibrium of the semi-discrete dynamic model at the same N.

:class:`Collocation` (parameter P or alpha) and :class:`PathSystem` (a straight segment of the
field program) supply Eq. 18b and its derivatives to :mod:`hmdyn.continuation`;
:class:`StaticBranch`, :class:`CriticalPoint` and :class:`BranchDiagram` hold the results. The
small helpers at the end are shared by the diagram (:mod:`hmdyn.diagram`), single branches
(:mod:`hmdyn.tracing`) and the fold loci (:mod:`hmdyn.folds`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .cheb import BeamGrid
from .continuation import ContinuationError, Point, stability
from .geometry import centerline, tip
from .physics import (
    Beam,
    P_to_pstar,
    energy_density,
    torque,
    torque_dP,
    torque_dtheta,
    torque_dtheta2,
)

__all__ = [
    "eq18b",
    "eq18b_jacobian",
    "Collocation",
    "PathSystem",
    "StaticBranch",
    "CriticalPoint",
    "BranchDiagram",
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



def eq18b(D2E: np.ndarray, theta, P: float, alpha: float, beam: Beam) -> np.ndarray:
    """The discrete Eq. 18b at the interior nodes: ``D2E theta + torque(theta)``.

    Elastic plus magnetic moment, ``theta_zetazeta + P sin(alpha - theta)
    + P^2/(2S) sin(2 alpha - 2 theta)``; its zeros are the discrete equilibria. ``D2E`` is the
    grid's second-derivative matrix with the boundary conditions eliminated
    (:attr:`hmdyn.cheb.BeamGrid.D2E`).
    """
    return D2E @ theta + torque(theta, P, alpha, beam)


def eq18b_jacobian(D2E: np.ndarray, theta, P: float, alpha: float, beam: Beam) -> np.ndarray:
    """d :func:`eq18b` / d theta, (n, n): ``D2E + diag(torque_theta)`` (minus Eq. 18b's H)."""
    J = np.array(D2E, dtype=float)
    J.flat[:: J.shape[0] + 1] += torque_dtheta(theta, P, alpha, beam)
    return J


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

    def _pa(self, lam):
        """``(P, alpha)`` at the parameter value ``lam``."""
        return (lam, self.alpha) if self.param == "P" else (self.P, lam)

    def _dir(self):
        """``(dP/dlam, dalpha/dlam)``."""
        return (1.0, 0.0) if self.param == "P" else (0.0, 1.0)

    def G(self, u, lam):
        P, a = self._pa(lam)
        return eq18b(self.grid.D2E, u, P, a, self.beam)

    def G_u(self, u, lam):
        P, a = self._pa(lam)
        return eq18b_jacobian(self.grid.D2E, u, P, a, self.beam)

    def G_lam(self, u, lam):
        P, a = self._pa(lam)
        dP, da = self._dir()
        out = torque_dP(u, P, a, self.beam) * dP if dP else 0.0
        if da:  # d torque / d alpha = -d torque / d theta
            out = out - torque_dtheta(u, P, a, self.beam) * da
        return out

    def G_uu_v(self, u, lam, v):
        P, a = self._pa(lam)
        return np.diag(torque_dtheta2(u, P, a, self.beam) * v)

    def G_ulam_v(self, u, lam, v):
        P, a = self._pa(lam)
        dP, da = self._dir()
        d = a - u
        out = 0.0
        if dP:  # d/dP of torque_dtheta
            out = (-np.cos(d) - 2.0 * P * self.beam.kappa * np.cos(2.0 * d)) * dP
        if da:  # d/dalpha of torque_dtheta
            out = out - torque_dtheta2(u, P, a, self.beam) * da
        return out * v

    # observables -------------------------------------------------------------------------
    def full(self, u):
        return self.grid.full(u)

    def observe(self, u, lam):
        """``(theta_L, dx, dy, U*)`` of the state ``u``."""
        P, a = self._pa(lam)
        th = self.full(u)
        dx, dy = tip(th, self.grid, P, a, self.beam)
        dth = self.grid.D @ th
        U = self.grid.w @ (0.5 * dth * dth + energy_density(th, P, a, self.beam))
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

    def _pa(self, s):
        return self.P0 + s * self.dP, self.a0 + s * self.da

    def _dir(self):
        return self.dP, self.da



@dataclass
class StaticBranch:
    """One labelled branch: arrays along it, ordered away from where it is born.

    ``theta`` holds the shapes at all N + 1 nodes. ``min_eig`` is the smallest eigenvalue of the
    second variation (physics.md); ``n_unstable`` the number of negative ones; ``stable`` is
    ``min_eig > 0`` beyond round-off (:data:`NEUTRAL_TOL`).
    """

    label: str
    alpha_deg: float
    S: float
    extensible: bool
    P: np.ndarray
    theta: np.ndarray
    theta_L: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    energy: np.ndarray
    min_eig: np.ndarray
    n_unstable: np.ndarray
    x: np.ndarray
    y: np.ndarray

    @property
    def pstar(self) -> np.ndarray:
        return P_to_pstar(self.P, self.S)

    @property
    def stable(self) -> np.ndarray:
        """``min_eig > 0`` beyond round-off: a fold or pitchfork point itself is neutral."""
        return self.min_eig > NEUTRAL_TOL * np.maximum(1.0, np.abs(self.P))

    def mirrored(self, alpha_deg: float) -> StaticBranch:
        return StaticBranch(self.label, alpha_deg, self.S, self.extensible, self.P, -self.theta,
                            -self.theta_L, self.dx, -self.dy, self.energy, self.min_eig,
                            self.n_unstable, self.x, -self.y)


@dataclass
class CriticalPoint:
    """A fold (saddle-node) or a pitchfork of the static problem, located exactly."""

    kind: str
    alpha_deg: float
    S: float
    P: float
    theta: np.ndarray
    theta_L: float
    dx: float
    dy: float
    branches: tuple[str, ...] = ()

    @property
    def pstar(self) -> float:
        return P_to_pstar(self.P, self.S)

    def as_dict(self) -> dict:
        return {"kind": self.kind, "pstar": self.pstar, "P": self.P, "theta_L": self.theta_L,
                "dx": self.dx, "dy": self.dy}

    def mirrored(self, alpha_deg: float) -> CriticalPoint:
        return CriticalPoint(self.kind, alpha_deg, self.S, self.P, -self.theta, -self.theta_L,
                             self.dx, -self.dy, self.branches)


@dataclass
class BranchDiagram:
    """Every branch found for ``P* in [0, pstar_max]`` at one angle, with its critical points."""

    alpha_deg: float
    beam: Beam
    N: int
    pstar_max: float
    branches: dict[str, StaticBranch] = field(default_factory=dict)
    critical: list[CriticalPoint] = field(default_factory=list)

    def labels(self) -> list[str]:
        return sorted(self.branches, key=lambda s: int(s[1:]))


# ---------------------------------------------------------------------------------------------
def _system(beam: Beam, N: int, alpha: float, pmax: float) -> Collocation:
    return Collocation(beam, BeamGrid(N), alpha=alpha, param="P", lam_scale=max(1.0, pmax))


def _curve_arrays(sys_: Collocation, pts) -> dict:
    P = np.array([p.lam for p in pts])
    th = np.array([sys_.full(p.u) for p in pts])
    obs = np.array([sys_.observe(p.u, p.lam) for p in pts])
    xy = [centerline(t, sys_.grid, p.lam, sys_.alpha, sys_.beam) for t, p in zip(th, pts,
                                                                                  strict=True)]
    return dict(P=P, theta=th, theta_L=obs[:, 0], dx=obs[:, 1], dy=obs[:, 2], energy=obs[:, 3],
                min_eig=np.array([p.min_eig for p in pts]),
                n_unstable=np.array([p.n_neg for p in pts], dtype=int),
                x=np.array([c[0] for c in xy]), y=np.array([c[1] for c in xy]))



def _same(u1, u2, tol=1e-7) -> bool:
    return float(np.max(np.abs(u1 - u2))) < tol * max(1.0, float(np.max(np.abs(u1))))



def _generic(sys_: Collocation) -> bool:
    """Off 0/180 deg the problem has no symmetry: folds only, no bifurcations."""
    return abs(np.sin(sys_.alpha)) >= 1e-14


def _correct_on_plane(sys_: Collocation, u0, lam, v):
    """Newton on ``G = 0`` with the plane ``v.(u - u0) = 0`` (branch switching corrector)."""
    n = sys_.n
    u, P = u0.copy(), float(lam)
    A = np.zeros((n + 1, n + 1))
    A[n, :n] = v
    for _ in range(40):
        A[:n, :n] = sys_.G_u(u, P)
        A[:n, n] = sys_.G_lam(u, P)
        r = np.concatenate([sys_.G(u, P), [v @ (u - u0)]])
        d = np.linalg.solve(A, -r)
        u += d[:n]
        P += d[n]
        if np.max(np.abs(d)) < 1e-13 * max(1.0, abs(P)):
            return u, P
    raise ContinuationError(f"branch switching failed near P={lam:.8g}")



def _cp_object(sys_: Collocation, beam: Beam, a_deg: float, cp: dict, kind: str) -> CriticalPoint:
    thL, dx, dy, _ = sys_.observe(cp["u"], cp["lam"])
    return CriticalPoint(kind, a_deg, beam.S, float(cp["lam"]), sys_.full(cp["u"]), thL, dx, dy)



def _fold_point(sys_, cp):
    me, nn = stability(sys_, cp["u"], cp["lam"])
    return Point(cp["u"].copy(), cp["lam"], cp["v"], 0.0, me, nn)



def _null_guess_static(sys_: Collocation, u, P):
    ev, V = np.linalg.eig(sys_.G_u(u, P))
    v = V[:, int(np.argmin(np.abs(ev)))].real
    v /= np.linalg.norm(v)
    return v if sys_.grid.E[-1] @ v >= 0 else -v

