"""The result types of the statics, and the small helpers that build them.

:class:`StaticBranch`, :class:`CriticalPoint` and :class:`BranchDiagram` hold what the statics
find; the helpers at the end are shared by the diagram (:mod:`hmdyn.statics.diagram`), single
branches (:mod:`hmdyn.statics.tracing`) and the fold loci (:mod:`hmdyn.statics.folds`). The
discrete Eq. 18b itself is :mod:`hmdyn.model.collocation`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.cheb import grid_for
from ..model.collocation import NEUTRAL_TOL, Collocation
from ..model.geometry import centerline
from ..model.labels import label_key
from ..model.newton import ContinuationError, stability
from ..model.physics import Beam, P_to_pstar
from .continuation import Point

__all__ = ["StaticBranch", "CriticalPoint", "BranchDiagram"]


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
        return sorted(self.branches, key=label_key)


# ---------------------------------------------------------------------------------------------
def _system(beam: Beam, N: int, alpha: float, pmax: float) -> Collocation:
    return Collocation(beam, grid_for(beam, N), alpha=alpha, param="P", lam_scale=max(1.0, pmax))


def symmetric_field(beam: Beam, alpha: float) -> bool:
    """The field and the beam are mirror-symmetric (theta -> -theta): alpha = 0 or 180 deg on
    a beam magnetized along its axis everywhere. The straight beam is then an equilibrium at
    every P and loses stability in pitchforks; otherwise there are folds only."""
    return abs(np.sin(alpha)) < 1e-14 and beam.magnetization.axial


def _curve_arrays(sys_: Collocation, pts) -> dict:
    P = np.array([p.lam for p in pts])
    th = np.array([sys_.full(p.u) for p in pts])
    obs = np.array([sys_.observe(p.u, p.lam) for p in pts])
    xy = [centerline(t, sys_.grid, p.lam, sys_.alpha, sys_.beam, sys_.mag_full)
          for t, p in zip(th, pts, strict=True)]
    return dict(P=P, theta=th, theta_L=obs[:, 0], dx=obs[:, 1], dy=obs[:, 2], energy=obs[:, 3],
                min_eig=np.array([p.min_eig for p in pts]),
                n_unstable=np.array([p.n_neg for p in pts], dtype=int),
                x=np.array([c[0] for c in xy]), y=np.array([c[1] for c in xy]))



def _same(u1, u2, tol=1e-7) -> bool:
    return float(np.max(np.abs(u1 - u2))) < tol * max(1.0, float(np.max(np.abs(u1))))



def _generic(sys_: Collocation) -> bool:
    """Off 0/180 deg (or on a beam not magnetized along its axis) the problem has no
    symmetry: folds only, no bifurcations."""
    return not symmetric_field(sys_.beam, sys_.alpha)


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



def _add(diag: BranchDiagram, sys_: Collocation, label: str, pts, cps=()) -> None:
    """Store the points ``pts`` as branch ``label`` of ``diag``; mark it on the critical
    points ``cps`` it is born in."""
    beam = diag.beam
    arr = _curve_arrays(sys_, pts)
    diag.branches[label] = StaticBranch(label, diag.alpha_deg, beam.S, beam.extensible, **arr)
    for cp in cps:
        cp.branches = tuple(sorted(set(cp.branches) | {label}, key=label_key))


def _null_guess_static(sys_: Collocation, u, P):
    ev, V = np.linalg.eig(sys_.G_u(u, P))
    v = V[:, int(np.argmin(np.abs(ev)))].real
    v /= np.linalg.norm(v)
    return v if sys_.grid.E[-1] @ v >= 0 else -v

