"""A hold at rest: once the field holds still and the beam has come to rest on a stable
equilibrium to within a hundredth of the solver's own tolerance, the rest of the hold is that
equilibrium, and the integration of the hold stops there
(:attr:`hmdyn.dynamics.solver_options.SolverOptions.rest`).

Why this is exact to the run's accuracy: a state within ``d`` of a linearly stable
equilibrium under a constant field stays within ``d`` of it (its modes decay, and at
``d`` ~ 1e-10 the nonlinear terms are ~1e-20), so every later sample of the true solution is
within ``d`` of the equilibrium, a hundredth of what the solver itself allows per step. An
unstable or marginal equilibrium never ends a hold: there the solution does depart (a
perturbation grows), and the integration must show it. The equilibrium is Newton's on the
discrete Eq. 18b (the model's own, :meth:`hmdyn.model.beam_model.BeamModel.equilibrium`), from the
state where the hold's base solve begins.

Measured on the flagship (CVODE, N = 16, rtol 1e-8, relax 1000): the first 50 tau (a hold on
the starting equilibrium) and the last 159 tau (B2 once the ringing after the ramp has decayed)
are at rest, and the run takes 3375 steps instead of 3565, at the same accuracy against the
converged reference (1.29e-7) and with the same final state (9e-16).
"""

from __future__ import annotations

import numpy as np

from ..model.beam_model import BeamModel
from ..model.newton import ContinuationError

__all__ = ["REST_FRACTION", "STABLE_MARGIN", "Rest", "hold_rest", "roots"]

#: a hold is at rest when every state component is within this fraction of its tolerance
#: (rtol |y_i| + atol_i) of the equilibrium
REST_FRACTION = 0.01

#: an equilibrium is stable when every eigenvalue's real part is below ``-STABLE_MARGIN
#: max|Im lam|`` (a hundred times the relative round-off of double precision)
STABLE_MARGIN = 100.0 * np.finfo(float).eps


class Rest:
    """The stable equilibrium ``y_eq`` a hold may come to rest on, and its root function:
    ``max_i |y_i - y_eq,i| / (REST_FRACTION tol_i) - 1`` (falling through 0: at rest)."""

    def __init__(self, y_eq: np.ndarray, tol: np.ndarray):
        self.y_eq = y_eq
        self._scale = 1.0 / (REST_FRACTION * tol)

    def residual(self, y) -> float:
        return float(np.max(np.abs(np.asarray(y) - self.y_eq) * self._scale)) - 1.0

    def at_rest(self, y) -> bool:
        return self.residual(y) <= 0.0


def hold_rest(model: BeamModel, P: float, alpha: float, y, rtol: float,
              atol) -> Rest | None:
    """The :class:`Rest` of a hold at field ``(P, alpha)`` from state y: Newton's equilibrium
    from y's theta (omega zero), when Newton converges and the equilibrium is linearly stable
    (every eigenvalue of the first-order Jacobian with a real part below ``-STABLE_MARGIN
    max|Im lam|``; never for an undamped model, whose spectrum is imaginary); None otherwise
    (the hold is integrated to its end)."""
    if model.second_order and model.c_visc == 0.0 and model.eta == 0.0:
        # undamped (Eq. 16b with c = eta = 0): the spectrum is purely imaginary (energy is
        # conserved), marginal by structure; the eigenvalues' real parts are then round-off
        # (~1e-15 to 1e-9 by N) of either sign, and their sign must not decide the run
        return None
    theta, _ = model.split(np.asarray(y, dtype=float))
    try:
        th_eq = model.equilibrium(np.array(theta), P, alpha)
    except (ContinuationError, RuntimeError, np.linalg.LinAlgError):
        return None
    y_eq = model.pack(th_eq)
    lam = np.linalg.eigvals(model.rhs_jacobian(y_eq, P, alpha))
    # stable beyond the eigenvalues' round-off, which sits on the oscillatory modes: measured
    # up to 1.6 eps max|Im lam| on undamped spectra (N = 4..128, full and translational
    # inertia, both BLAS kernels), so 100 eps max|Im lam| (max|lam| would be dominated by the
    # overdamped stiff modes, real and ~1e13 at N = 128, translational: it rejected B2 decaying
    # at 0.085 there); an equilibrium closer to marginal than that is integrated (always safe)
    if not np.all(lam.real < -STABLE_MARGIN * np.max(np.abs(lam.imag))):
        return None
    return Rest(y_eq, rtol * np.abs(y_eq) + np.asarray(atol, dtype=float))


class _Roots:
    """Terminal root functions for CVODE (``g(t, y, ev)``): ``funcs[k](y)`` crossing zero in
    ``directions[k]``; the solver stops at the first one."""

    def __init__(self, funcs, directions):
        self.funcs = list(funcs)
        self.terminal = [True] * len(self.funcs)
        self.direction = list(directions)

    def __call__(self, t, y, ev):
        for k, f in enumerate(self.funcs):
            ev[k] = f(y)


class _RootsIDA(_Roots):
    """The same for IDA (``g(t, y, yp, ev)``: scikit-sundae checks the signature)."""

    def __call__(self, t, y, yp, ev):
        for k, f in enumerate(self.funcs):
            ev[k] = f(y)


def roots(funcs, directions, ida: bool) -> _Roots:
    """Terminal root functions of the state for CVODE or IDA (``ida``): ``funcs[k](y)``
    crossing zero in ``directions[k]`` (+1 rising, -1 falling)."""
    return (_RootsIDA if ida else _Roots)(funcs, directions)

