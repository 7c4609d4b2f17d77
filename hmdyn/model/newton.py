"""Newton's method on a discrete system ``G(u, lam) = 0`` and the stability count of its Jacobian.

What the model's own equilibrium solve (:meth:`hmdyn.model.beam_model.BeamModel.equilibrium`) and
the statics' continuation (:mod:`hmdyn.statics.continuation`) share. A *system* supplies
``G(u, lam)``, ``G_u`` and ``G_lam`` (and, for the continuation's exact location of critical
points, second derivatives contracted with a vector); :class:`hmdyn.model.collocation.Collocation`
is the Chebyshev collocation system of Eq. 18b.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["System", "ContinuationError", "newton", "stability", "ROUNDOFF_STEP"]


class System(Protocol):  # pragma: no cover - a typing protocol
    n: int
    lam_scale: float

    def G(self, u: np.ndarray, lam: float) -> np.ndarray: ...
    def G_u(self, u: np.ndarray, lam: float) -> np.ndarray: ...
    def G_lam(self, u: np.ndarray, lam: float) -> np.ndarray: ...
    def G_uu_v(self, u: np.ndarray, lam: float, v: np.ndarray) -> np.ndarray: ...
    def G_ulam_v(self, u: np.ndarray, lam: float, v: np.ndarray) -> np.ndarray: ...


class ContinuationError(RuntimeError):
    """Newton or the step-size control failed; the message says where."""


def stability(system: System, u: np.ndarray, lam: float, G_u=None) -> tuple[float, int]:
    """Smallest eigenvalue of the second variation ``H = -G_u`` and its count of negatives
    (``G_u``: the Jacobian at ``(u, lam)`` when the caller has it).

    For Eq. 18b, ``-G_u`` is the collocated ``-d^2/dzeta^2 + q`` of physics.md; its spectrum is
    real to round-off, so the real parts are taken.
    """
    H = -(system.G_u(u, lam) if G_u is None else G_u)
    if H.shape[0] < _GEEV_SMALL and H.dtype == np.float64:
        # LAPACK's dgeev called directly: the eigenvalues numpy's eigvals gives (the same
        # routine, unblocked below this size whatever the workspace), without its 20 us of
        # wrapping a call at the statics' sizes (a third of the stability count's cost)
        from scipy.linalg.lapack import dgeev

        ev, _, _, _, info = dgeev(H, compute_vl=0, compute_vr=0)
        if info == 0:
            return float(ev.min()), int(np.count_nonzero(ev < 0.0))
    ev = np.linalg.eigvals(H).real
    return float(ev.min()), int(np.count_nonzero(ev < 0.0))


#: dgeev reduces to Hessenberg form unblocked and iterates with its small-matrix QR (dlahqr)
#: below 75 unknowns (LAPACK's NMIN), so its eigenvalues there do not depend on the workspace
#: numpy's wrapper queries; above it numpy's eigvals is called
_GEEV_SMALL = 75


#: a Newton step that stops shrinking (less than halved) while below this relative size has
#: reached the round-off floor of the solve, cond(G_u) eps: at large P and N (cond ~ 1e8) the
#: steps stagnate at 1e-12..1e-11 and never pass the 1e-12 test, which stalled continuation at
#: alpha = 10 deg, P* ~ 0.09 (L/h = 20.5)
ROUNDOFF_STEP = 1e-10


def _converged(step: float, prev: float, tol: float) -> bool:
    return step <= tol or (step <= ROUNDOFF_STEP and step > 0.5 * prev)


def newton(system: System, u0, lam: float, *, tol: float = 1e-12, maxiter: int = 30):
    """Newton on ``G(u, lam) = 0`` at fixed ``lam``; returns ``u``.

    Raises
    ------
    ContinuationError
        If it does not converge.
    """
    u = np.array(u0, dtype=float)
    kern = getattr(system, "compiled", None)
    if kern is not None and u.ndim == 1:  # the same steps compiled (model.statics_kernels)
        from .statics_kernels import newton_fixed

        u, ok = newton_fixed(*kern, u, float(lam), float(tol), ROUNDOFF_STEP, int(maxiter))
        if ok:
            return u
        raise ContinuationError(f"Newton did not converge at lam={lam:.10g}")
    prev = np.inf
    for _ in range(maxiter):
        du = np.linalg.solve(system.G_u(u, lam), -system.G(u, lam))
        u += du
        step = float(np.abs(du).max()) / max(1.0, float(np.abs(u).max()))
        if _converged(step, prev, tol):
            return u
        prev = step
    raise ContinuationError(f"Newton did not converge at lam={lam:.10g}")
