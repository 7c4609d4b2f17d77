"""Options, errors and the result of a time integration
(:func:`hmdyn.dynamics.integrate.integrate`)."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .dense import StepHistory

__all__ = ["INTEGRATORS", "SolverOptions", "IntegrationError", "DynamicResult"]

#: Allowed values of :attr:`SolverOptions.integrator`.
INTEGRATORS = ("cvode", "ida")


@dataclass(frozen=True)
class SolverOptions:
    """Numerical settings of one time integration.

    Parameters
    ----------
    integrator : {"cvode", "ida"}
        CVODE (BDF) on ``y' = rhs(y)`` or IDA on ``residual(y, y') = 0`` with the mass matrix
        kept implicit. Both get the analytic Jacobian and the dense direct solver.
    rtol : float
        Relative local error tolerance.
    atol : float
        Absolute tolerance on theta (rad).
    atol_omega : float or None
        Absolute tolerance on omega = theta_tau (rad per unit tau); None means ``100 * atol``.
        It must sit above the round-off floor of the acceleration ``M^{-1} F``, which grows
        like ``S N^4 eps``: below it the error test chases noise and the steps collapse.
    max_order : int or None
        Highest BDF order, 1..5. None (default) picks it from the damping of the initial
        state with :func:`auto_max_order`: BDF 3-5 are unstable near the imaginary axis, where
        lightly damped modes sit (physics.md), so an undamped beam gets the A-stable 2.
    max_step : float or None
        Largest step in tau; 0 means unbounded. None (default) picks one period of the slowest
        lightly damped mode at the start of each program piece (:func:`auto_max_step`): with
        longer steps BDF 3-5 can land lightly damped modes in their unstable lobe, and the run
        then dies of repeated error-test failures (measured: the flagship at rtol 1e-3,
        N >= 24, at alpha = 130 deg). Unbounded for the overdamped level.
    max_num_steps : int
        Most internal steps between two consecutive output times; a runaway guard. Counted
        as model evaluations / 2 (the steps run in SUNDIALS' C loop; Newton takes one or two
        evaluations per step).
    max_total_steps : int
        Most internal steps of the whole run, counted the same way. The run stops early, with
        the projected total in the message, as soon as its recent pace (after 2 % of the run,
        or 0.1 % and 20 000 steps) projects past this budget twice in a row: an undamped beam
        must resolve its highest excited mode for the whole run, and would otherwise grind for
        hours.
    first_step : float
        First step after each (re)start; 0 lets SUNDIALS choose.
    relax : float
        Tolerance schedule through a snap's ring-down: at most this factor (>= 1) on rtol and
        atol; 1 (default) for none. The transient starts where the kinetic energy T rises
        through ``T_on`` (a root function of the solver, :func:`transient_threshold`); up to
        the peak of T (the snap's transit, whose timing is measured) the base tolerances
        hold; then the factor is ``relax``, and it drops by a decade each time the ringing's
        amplitude (the square root of T's swing over two first-mode periods, against the
        peak) falls below ``factor / relax``, back to the base tolerances (a solver restart
        per stage). A ringing onto a stable branch shrinks its errors at its own decay rate,
        so the tolerance may follow its amplitude down, not more: after the window the
        error is the ringing's relative phase error times its amplitude. The slow passage
        through a fold before ``T_on`` keeps the base tolerances. These single-step stages
        (transit and ring-down) run at BDF 5 (:data:`RINGDOWN_ORDER`) with the step cap of
        :func:`radius_cap`: there accuracy, not stability, limits the step. With a schedule
        each program piece also starts, and each schedule ends, with a lead-in at BDF 4
        under its cap (:data:`LEAD_ORDER`) through the ringing a jump in the field's rate or
        the snap leaves, until the cap binds; then the base order takes over. A driven
        program (an oscillation, a drive table) runs without the schedule: a drive keeps the
        beam moving, and its ring-down would never end.
    rest : bool
        End the integration of a hold (constant field) once the beam rests on a linearly
        stable equilibrium to within a hundredth of the tolerance, the rest of the hold being
        that equilibrium (:mod:`hmdyn.dynamics.rest`; ``DynamicResult.rest_tau``). True by default.
    """

    integrator: str = "cvode"
    rtol: float = 1e-6
    atol: float = 1e-8
    atol_omega: float | None = None
    max_order: int | None = None
    max_step: float | None = None
    max_num_steps: int = 100_000
    max_total_steps: int = 5_000_000
    first_step: float = 0.0
    relax: float = 1.0
    rest: bool = True

    def __post_init__(self):
        if self.integrator not in INTEGRATORS:
            close = difflib.get_close_matches(str(self.integrator), INTEGRATORS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}{hint}"
            )
        if not (0 < self.rtol < 1) or not (self.atol > 0):
            raise ValueError(f"need 0 < rtol < 1 and atol > 0, got {self.rtol!r}, {self.atol!r}")
        if self.atol_omega is not None and not self.atol_omega > 0:
            raise ValueError(f"atol_omega must be > 0 or None, got {self.atol_omega!r}")
        if self.max_order is not None and (
            int(self.max_order) != self.max_order or not 1 <= self.max_order <= 5
        ):
            raise ValueError(f"max_order must be an integer in 1..5, got {self.max_order!r}")
        for name in ("max_num_steps", "max_total_steps"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if not (np.isfinite(self.relax) and self.relax >= 1.0):
            raise ValueError(f"relax must be a number >= 1, got {self.relax!r}")
        if (self.max_step is not None and self.max_step < 0) or self.first_step < 0:
            raise ValueError("max_step and first_step must be >= 0 (0 = let SUNDIALS choose)")


class IntegrationError(RuntimeError):
    """A time integration failed; the message says what, where (tau, alpha, P*) and what to try.

    Attributes
    ----------
    reason : str
        The SUNDIALS message (or hmdyn's).
    integrator : str
    tau, alpha_deg, pstar : float
        Where the solver gave up (the last step it completed).
    status : int or str
        SUNDIALS return flag, or a short code for failures detected by hmdyn.
    hint : str
        What to try.
    """

    def __init__(self, reason, integrator, tau, alpha_deg, pstar, status, hint):
        self.reason = reason
        self.integrator = integrator
        self.tau = float(tau)
        self.alpha_deg = float(alpha_deg)
        self.pstar = float(pstar)
        self.status = status
        self.hint = hint
        super().__init__(
            f"{integrator.upper()} failed at tau = {self.tau:.6g} "
            f"(alpha = {self.alpha_deg:.4f} deg, P* = {self.pstar:.6g}): {reason} "
            f"[status {status}]. Try: {hint}"
        )

    def __reduce__(self):
        # picklable across processes (the plain Exception reduction would lose the fields)
        args = (self.reason, self.integrator, self.tau, self.alpha_deg, self.pstar)
        return (IntegrationError, args + (self.status, self.hint))


def _hint(status, max_order: int) -> str:
    if status in (-3, -4):  # repeated error-test or convergence failures
        cap = (
            "cap max_order at 2 (BDF 3-5 are unstable for lightly damped modes; "
            f"this run used {max_order}), "
            if max_order > 2
            else ""
        )
        return (
            f"{cap}add damping (c_visc; eta damps the stiff high modes), set max_step "
            "(e.g. 2), tighten or loosen rtol, or lower N"
        )
    if status == -2:
        return "loosen rtol/atol (they are below what double precision can deliver)"
    if status in (-1, "TOO_MUCH_WORK"):
        return "raise max_num_steps, output more often (smaller every), or add damping"
    if status == "PROJECTED_TOO_MUCH_WORK":
        return (
            "add Kelvin-Voigt damping (model.damping.kelvin_voigt: 0.01 overdamps every mode "
            "above omega = 2/eta = 200), lower N (the highest mode grows like N^2), loosen "
            "rtol, shorten the run, or raise max_total_steps"
        )
    if status == "NONFINITE":
        return "tighten rtol/atol, add damping, or raise N"
    return "check the initial state and the field program; tighten rtol, add damping, or raise N"


@dataclass
class DynamicResult:
    """Output of :func:`integrate`: time histories (time first) and solver statistics.

    Attributes
    ----------
    zeta : ndarray (N + 1,)
        Chebyshev nodes.
    tau, alpha_deg, pstar : ndarray (n_times,)
        Output times and the field there.
    theta, theta_tau : ndarray (n_times, N + 1)
        Nodal values at all nodes, clamp and tip included.
    theta_L, dx, dy : ndarray (n_times,)
        Tip angle and tip position (Eq. 17, with the centerline strain when extensible).
    kinetic, potential : ndarray (n_times,)
        ``T`` (:meth:`BeamModel.kinetic_energy`) and ``U*`` (:meth:`BeamModel.potential_energy`).
    integrator, N, rtol, atol, max_order, max_step : solver settings (max_step: the largest
        step cap of the run's pieces; 0: unbounded)
    inertia, c_visc, eta, S, extensible : model settings
    n_steps, n_rhs, n_jac : int
        Internal steps, RHS (CVODE) or residual (IDA) evaluations, Jacobian evaluations.
    wall_time : float
        Seconds spent in the integrator (set-up and stepping; not the post-processing, nor
        the one-time load of the compiled kernels in a fresh process).
    success : bool
    message : str
        The last SUNDIALS message.
    relax, relaxed_tau : float
        The tolerance schedule's factor (:attr:`SolverOptions.relax`) and the tau it was on.
    rest_tau : float
        The tau of holds at rest, not integrated (:attr:`SolverOptions.rest`).
    steps : StepHistory
        The solver's own steps (times and states), for events and dense output
        (:func:`sample`).
    """

    zeta: np.ndarray
    tau: np.ndarray
    alpha_deg: np.ndarray
    pstar: np.ndarray
    theta: np.ndarray
    theta_tau: np.ndarray
    theta_L: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    integrator: str
    N: int
    rtol: float
    atol: float
    max_order: int
    max_step: float
    inertia: str
    c_visc: float
    eta: float
    S: float
    extensible: bool
    n_steps: int
    n_rhs: int
    n_jac: int
    wall_time: float
    success: bool
    message: str
    relax: float = 1.0
    relaxed_tau: float = 0.0
    rest_tau: float = 0.0
    steps: StepHistory | None = None
