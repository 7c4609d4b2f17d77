"""Time integration of the semi-discrete beam with SUNDIALS CVODE or IDA (scikit-sundae)."""

from __future__ import annotations

import difflib
import functools
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sksundae

from .geometry import tip
from .model import BeamModel
from .schedule import FieldProgram

__all__ = [
    "INTEGRATORS",
    "StepHistory",
    "sample",
    "SolverOptions",
    "IntegrationError",
    "DynamicResult",
    "integrate",
    "auto_max_order",
    "auto_max_step",
    "stability_radius",
    "radius_cap",
]

#: Allowed values of :attr:`SolverOptions.integrator`.
INTEGRATORS = ("cvode", "ida")

# Relative slack for treating an output time as equal to a breakpoint (float round-off only).
_TIME_SLACK = 1e-12
# Degree of the dense-output interpolant (see _dense_output).
_DENSE_DEGREE = 5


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
        the snap leaves, until the cap binds; then the base order takes over.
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
    steps: StepHistory | None = None


def _output_times(tau_end: float, every: float) -> np.ndarray:
    k = int(np.floor(tau_end / every * (1.0 + _TIME_SLACK)))
    t = every * np.arange(k + 1)
    if tau_end - t[-1] > _TIME_SLACK * max(1.0, tau_end):
        t = np.append(t, tau_end)
    t[-1] = min(t[-1], tau_end)
    return t


# Stability wedges A(a) of BDF1..5 (Hairer & Wanner, Solving ODEs II, Sec. V.2): an
# eigenvalue of the Jacobian is safe for order q when its angle to the negative real axis is
# below a_q, i.e. when its damping ratio zeta = -Re(lambda)/|lambda| exceeds cos(a_q).
_BDF_WEDGE_DEG = {1: 90.0, 2: 90.0, 3: 86.03, 4: 73.35, 5: 51.84}
# Margin on cos(a_q): the damping ratios move as the beam deforms along a run.
_ORDER_MARGIN = 1.5


def _spectrum(model: BeamModel, y, P: float, alpha: float) -> np.ndarray:
    """Eigenvalues of the first-order Jacobian at state y (both automatic limits read them)."""
    return np.linalg.eigvals(model.rhs_jacobian(np.asarray(y, dtype=float), P, alpha))


def auto_max_order(model: BeamModel, y, P: float, alpha: float, lam=None) -> int:
    """Highest BDF order whose stability wedge holds every decaying mode at state y.

    The eigenvalues ``lambda`` of the first-order Jacobian (:meth:`BeamModel.rhs_jacobian`)
    give damping ratios ``zeta = -Re(lambda)/|lambda|``; order q is allowed when
    ``min zeta >= 1.5 cos(a_q)`` with the BDF wedge angles ``a_3 = 86.03``, ``a_4 = 73.35``,
    ``a_5 = 51.84`` deg. Orders 1-2 are A-stable and always allowed. Growing modes
    (``Re lambda > 0``) are physics, not a solver matter, and are left out. ``lam``: the
    eigenvalues when already computed.
    """
    lam = _spectrum(model, y, P, alpha) if lam is None else lam
    mag = np.abs(lam)
    keep = (lam.real <= 0) & (mag > 0)
    if not np.any(keep):
        return 5
    zmin = float(np.min(-lam.real[keep] / mag[keep]))
    order = 2
    for q in (3, 4, 5):
        if zmin >= _ORDER_MARGIN * np.cos(np.deg2rad(_BDF_WEDGE_DEG[q])):
            order = q
    return order


def _bdf_rho(q: int) -> np.ndarray:
    """Coefficients (highest power first) of rho(x) of BDF-q, ``sum_j nabla^j y_{n+1} / j =
    h f_{n+1}`` (sigma = x^q; Hairer & Wanner II, Sec. III.1)."""
    from math import comb

    rho = np.zeros(q + 1)
    for j in range(1, q + 1):
        for k in range(j + 1):
            rho[k] += (-1) ** k * comb(j, k) / j
    return rho


def stability_radius(q: int, phi_deg: float, r_max: float = 20.0, n: int = 4000) -> float:
    """Largest r (to r_max / n) such that BDF-q is stable, every root of ``rho(x) - z x^q`` in
    the unit disk, at each ``z = s e^{i (pi - phi)}``, 0 < s < r, on the ray at angle phi from
    the negative real axis; inf when the whole ray up to r_max is stable (inside the wedge).

    The roots of all n points come from one batch of companion-matrix eigenvalues.
    """
    rho = _bdf_rho(q).astype(complex)
    r = np.linspace(r_max / n, r_max, n)
    lead = rho[0] - r * np.exp(1j * np.deg2rad(180.0 - phi_deg))  # coefficient of x^q
    C = np.zeros((n, q, q), complex)
    C[:, 0, :] = -rho[1:][None, :] / lead[:, None]
    C[:, np.arange(1, q), np.arange(q - 1)] = 1.0
    bad = np.max(np.abs(np.linalg.eigvals(C)), axis=1) > 1.0 + 1e-12
    return float(r[np.argmax(bad)] - r_max / n) if np.any(bad) else float("inf")


_RADIUS_MAX = 5.0


@functools.lru_cache(maxsize=4096)
def _radius_at(q: int, phi_deg: float) -> float:
    return stability_radius(q, phi_deg, r_max=_RADIUS_MAX, n=1000)


def radius_cap(lam, q: int, margin: float = 0.8) -> float:
    """Step cap keeping ``h lambda`` of each decaying mode outside BDF-q's wedge inside its
    stability region: ``min margin * r_q(phi) / |lambda|`` over the modes whose angle
    ``phi = acos(zeta)`` from the negative real axis exceeds the wedge angle a_q
    (:func:`stability_radius`, at most 5); 0 (no cap) when every decaying mode is inside.
    A mode inside the wedge is stable at any step (A(a_q)-stability)."""
    lam = np.asarray(lam)
    mag = np.abs(lam)
    keep = (lam.real < 0) & (mag > 0)
    phi = np.degrees(np.arccos(np.clip(-lam.real[keep] / mag[keep], -1, 1)))
    out = phi > _BDF_WEDGE_DEG[q]
    if not np.any(out):
        return 0.0
    # the radius shrinks towards the imaginary axis: rounding phi up to 0.05 deg is on the safe
    # side and lets one solve serve a stage's many nearby modes
    caps = [margin * min(_radius_at(q, float(np.ceil(f * 20.0) / 20.0)), _RADIUS_MAX) / m
            for f, m in zip(phi[out], mag[keep][out], strict=True)]
    return float(min(caps))


#: modes with a damping ratio below this count as lightly damped for the step cap
_LIGHT_DAMPING = 0.5


def auto_max_step(model: BeamModel, y, P: float, alpha: float, lam=None) -> float:
    """One period ``2 pi / |Im lambda|`` of the slowest lightly damped mode at state y (damping
    ratio below 0.5, smallest ``|lambda|``); 0 (unbounded) for the overdamped level or when
    every mode is heavily damped.

    A barely underdamped stiff mode (``lambda = -197 +- 0.3i``) has a long "period" but no
    oscillation worth resolving: it must not set the cap. ``lam`` as in :func:`auto_max_order`.
    """
    if not model.second_order:
        return 0.0
    lam = _spectrum(model, y, P, alpha) if lam is None else lam
    mag = np.abs(lam)
    light = (np.abs(lam.imag) > 1e-9 * np.maximum(mag, 1.0)) & (
        -lam.real < _LIGHT_DAMPING * mag)
    if not np.any(light):
        return 0.0
    k = int(np.argmin(np.where(light, mag, np.inf)))
    return float(2.0 * np.pi / abs(lam.imag[k]))


class _Piece:
    """The field on one program piece as two linear functions (cheaper than np.interp)."""

    __slots__ = ("t0", "a0", "da", "P0", "dP")

    def __init__(self, program: FieldProgram, k: int, S: float):
        t0, _, a0, da, p0, dp = program.segment(k)
        self.t0, self.a0, self.da = t0, a0, da
        self.P0, self.dP = p0 * S / 3.0, dp * S / 3.0  # P = S P* / 3 (Eq. 15, physics.md)

    def field(self, t: float):
        dt = t - self.t0
        return self.P0 + self.dP * dt, self.a0 + self.da * dt


class _TooMuchWork(Exception):
    def __init__(self, t: float):
        super().__init__(t)
        self.t = t


class _ProjectedTooMuchWork(Exception):
    def __init__(self, t: float, projected: int):
        super().__init__(t)
        self.t = t
        self.projected = projected


class _Watch:
    """Step budget per output interval and the progress hook, run from inside the callbacks.

    The internal steps are taken in SUNDIALS' own loop (no Python per step), so the budget is
    counted on model evaluations: more than ``2 * max_num_steps`` of them (Newton takes one or
    two per step) before the solver passes the next output time is a runaway.
    """

    __slots__ = ("t_out", "k", "count", "limit", "progress", "program", "total", "budget",
                 "tau_end", "next_report", "t_mark", "total_mark", "strikes")

    def __init__(self, t_out, limit, progress, program, budget):
        self.t_out = t_out
        self.k = 1
        self.count = 0
        self.limit = 2 * limit
        self.progress = progress
        self.program = program
        self.total = 0
        self.budget = 2 * budget
        self.tau_end = float(t_out[-1])
        self.next_report = 0.0
        self.t_mark = 0.0
        self.total_mark = 0
        self.strikes = 0

    def __call__(self, t: float):
        if self.k < self.t_out.size and t > self.t_out[self.k]:
            while self.k < self.t_out.size and t > self.t_out[self.k]:
                self.k += 1
            if self.progress is not None and time.perf_counter() >= self.next_report:
                # at most ten reports a second: a report per output would cost more than
                # the integration on a fine output grid
                self.next_report = time.perf_counter() + 0.1
                tk = float(self.t_out[self.k - 1])
                prog = self.program
                self.progress(tk, float(prog.alpha_deg(tk)), float(prog.pstar(tk)))
            self.count = 0
            self._pace(t)
        self.count += 1
        self.total += 1
        if self.count > self.limit:
            raise _TooMuchWork(t)
        if self.total > self.budget:
            raise _ProjectedTooMuchWork(t, self.total // 2)
        if not self.total & 8191:  # also between outputs: one interval may hold many steps
            self._pace(t)

    def _pace(self, t: float):
        # Project the whole run from its recent pace, once the sample means something: 2 % of
        # the run, or 0.1 % and 20 000 steps. Two projections in a row must exceed the budget,
        # each over a fresh stretch of at least 0.05 % of the run: an early burst (a snap and
        # its ring-down) inflates the first but not the second; an undamped run, both.
        T = self.tau_end
        if not (t > 0.02 * T or (t > 0.001 * T and self.total > 40_000)):
            return
        dt = t - self.t_mark
        if dt < 0.0005 * T:
            return
        rate = (self.total - self.total_mark) / dt
        self.t_mark, self.total_mark = t, self.total
        projected = self.total + rate * (T - t)
        self.strikes = self.strikes + 1 if projected > self.budget else 0
        if self.strikes >= 2:
            raise _ProjectedTooMuchWork(t, int(projected // 2))


def _cvode_solver(model: BeamModel, piece: _Piece, opts: dict, watch: _Watch):
    rhs, jac, field = model.rhs, model.rhs_jacobian, piece.field

    def rhsfn(t, y, yp):
        watch(t)
        P, a = field(t)
        rhs(y, P, a, yp)

    def jacfn(t, y, yp, JJ):
        P, a = field(t)
        JJ[:, :] = jac(y, P, a, yp)

    return sksundae.cvode.CVODE(rhsfn, jacfn=jacfn, **opts)


def _ida_solver(model: BeamModel, piece: _Piece, opts: dict, watch: _Watch):
    res, jac, field = model.residual, model.residual_jacobian, piece.field

    def resfn(t, y, yp, r):
        watch(t)
        P, a = field(t)
        res(y, yp, P, a, r)

    def jacfn(t, y, yp, r, cj, JJ):
        P, a = field(t)
        JJ[:, :] = jac(y, yp, P, a, cj)

    return sksundae.ida.IDA(resfn, jacfn=jacfn, **opts)


def _sundials_options(model: BeamModel, opts: SolverOptions, max_order: int,
                      max_step: float) -> dict:
    atol = np.full(model.n_states, float(opts.atol))
    if model.second_order:
        atol[model.n :] = 100.0 * opts.atol if opts.atol_omega is None else opts.atol_omega
    return dict(
        rtol=float(opts.rtol),
        atol=atol,
        max_order=int(max_order),
        max_step=float(max_step),
        first_step=float(opts.first_step),
        max_num_steps=int(opts.max_num_steps),
        linsolver="dense",
    )


#: a step shorter than this fraction of the step before it marks a solver restart (a fresh
#: solver starts at order 1 with a step of ~1e-6 tau; the error test alone shrinks the step by
#: at most 10x per failure, and a handful of failures in a row are needed to come near this)
_RESTART_SHRINK = 1e-2


def _interpolation_nodes(ts):
    """Indices of the steps the interpolant uses (None: all): after a restart the new solver's
    first steps lie within ~1e-6 tau of the restart time, and a degree-5 stencil holding two
    nodes that close amplifies their local errors by (step / gap) (measured: 2.8e-6 rad at the
    output next to a restart, IDA N = 24, rtol 1e-10); the steps within a tenth of the step
    before the restart are left out of the stencils (the restart node itself is kept)."""
    gaps = np.diff(ts)
    if gaps.size < 2:
        return None
    r = np.nonzero(gaps[1:] < _RESTART_SHRINK * gaps[:-1])[0] + 1  # ts[r] restarts
    if r.size == 0:
        return None
    keep = np.ones(ts.size, bool)
    for k in r:
        j = int(np.searchsorted(ts, ts[k] + 0.1 * gaps[k - 1], side="left"))
        keep[k + 1:min(j, ts.size - 1)] = False  # the piece's last step always stays
    return keep


def _dense_output(ts, ys, tq, degree: int = _DENSE_DEGREE):
    """Lagrange interpolation of the step history at times tq (inside [ts[0], ts[-1]]).

    Degree-p polynomial through the p + 1 steps nearest each tq (centred where possible), the
    same kind of interpolant as the BDF method's own dense output.
    """
    keep = _interpolation_nodes(ts)
    if keep is not None:
        ts, ys = ts[keep], ys[keep]
    m = ts.size
    p = min(degree, m - 1)
    k = np.clip(np.searchsorted(ts, tq, side="right") - 1, 0, m - 2)
    lo = np.clip(k - (p - 1) // 2, 0, m - 1 - p)
    idx = lo[:, None] + np.arange(p + 1)[None, :]
    T = ts[idx]
    W = np.ones_like(T)
    for j in range(p + 1):
        for i in range(p + 1):
            if i != j:
                W[:, j] *= (tq - T[:, i]) / (T[:, j] - T[:, i])
    return np.einsum("qj,qjs->qs", W, ys[idx])


#: a transient (SolverOptions.relax) starts where the kinetic energy exceeds that of first-mode
#: motion of amplitude RELAX_AMPLITUDE rad, T_on = (A omega_1)^2 / 2 (mass-normalised): far
#: above a quasi-static drift (T ~ 1e-8..1e-5 on the main job), far below a snap (T ~ 5)
RELAX_AMPLITUDE = 1e-2


def first_mode(lam) -> float:
    """``|lambda|`` of the slowest oscillatory mode of a spectrum (nan when none oscillates)."""
    lam = np.asarray(lam)
    osc = np.abs(lam.imag) > 1e-9 * np.maximum(np.abs(lam), 1.0)
    return float(np.min(np.abs(lam[osc]))) if np.any(osc) else float("nan")


def transient_threshold(lam) -> float:
    """``T_on = (RELAX_AMPLITUDE omega_1)^2 / 2`` for the spectrum ``lam`` (inf: no transient)."""
    w1 = first_mode(lam)
    return 0.5 * (RELAX_AMPLITUDE * w1) ** 2 if np.isfinite(w1) else float("inf")


class _Transient:
    """State of the tolerance schedule on one program piece (SolverOptions.relax)."""

    def __init__(self, model: BeamModel, lam, relax: float):
        self.model = model
        self.T_on = transient_threshold(lam)
        w1 = first_mode(lam)
        self.window = 2.0 * (2.0 * np.pi / w1) if np.isfinite(w1) else 1.0
        self.relax = float(relax)
        self.relaxed = 0.0  # tau spent relaxed

    def kinetic(self, y) -> float:
        return self.model.kinetic_of_state(y)


def _relaxed_options(sun_opts: dict, relax: float) -> dict:
    return dict(sun_opts, rtol=min(sun_opts["rtol"] * relax, 1e-2),
                atol=sun_opts["atol"] * relax)


#: BDF order of the transient's single-step stages (SolverOptions.relax): the fast motion and
#: its ringing limit the step by accuracy there (steps ~0.003-0.03 tau on the main job), below
#: the cap :func:`radius_cap` puts on BDF 5 (0.13 tau for its first mode), so the higher order
#: is free of the instability near the imaginary axis and takes fewer steps (main job, CVODE,
#: N = 16, rtol 1e-8, relax 1000: 1777 steps from the onset to the end of the schedule at the
#: base order 3, 1111 at BDF 5, without the lead-in; benchmarks/bench_snap.py)
RINGDOWN_ORDER = 5
#: safety factor on the stability radius (the spectrum moves during a stage)
RADIUS_MARGIN = 0.8


#: a higher order is used only where its stability cap is at least this fraction of the first
#: mode's period: with no Kelvin-Voigt damping the stiff modes sit near the imaginary axis and
#: cap BDF 4-5 at ~1e-4 tau (viscous damping only, main job: 84613 steps instead of 12722)
MIN_CAP_PERIODS = 0.01


def _ringdown_options(model, piece, sun_opts: dict, t: float, y,
                      order: int = RINGDOWN_ORDER) -> tuple[dict, float]:
    """Solver options for a ring-down stage: the highest BDF order up to ``order`` whose step
    cap (:func:`radius_cap` for the spectrum at ``(t, y)``, and the piece's own cap when
    smaller) is none or at least :data:`MIN_CAP_PERIODS` first-mode periods; ``(options, radius
    cap)``; the base options and 0 when no higher order qualifies."""
    lam = _spectrum(model, y, *piece.field(t))
    w1 = first_mode(lam)
    h_min = MIN_CAP_PERIODS * 2.0 * np.pi / w1 if np.isfinite(w1) else 0.0
    old = sun_opts["max_step"]
    for q in range(order, sun_opts["max_order"], -1):
        cap = radius_cap(lam, q, RADIUS_MARGIN)
        if cap == 0 or cap >= h_min:
            ms = old if cap == 0 else (cap if old == 0 else min(old, cap))
            return dict(sun_opts, max_order=q, max_step=ms), cap
    return sun_opts, 0.0


#: BDF order of the lead-in, the single steps that start each program piece and follow a
#: transient's schedule (SolverOptions.relax): the ringing a jump in the field's rate (or the
#: snap) leaves limits the step by accuracy there. Order 4, not 5: on the main job the modes
#: outside BDF 5's wedge include the third (|lambda| = 48, zeta = 0.39), which caps BDF 5 at
#: 0.019 tau, while BDF 4's cap is set by the second (0.053 tau); measured on the main job,
#: CVODE N = 16, rtol 1e-8, relax 1000: 3565 steps with the lead-in at order 4, 3923 at 5,
#: 3998 without a lead-in (benchmarks/bench_snap.py)
LEAD_ORDER = 4
#: the lead-in ends after this many consecutive steps at its stability cap: the ringing no
#: longer limits the step, and the wedge-safe base order takes over without the cap (20
#: instead: 3571 steps; 50: 3581)
LEAD_COUNT = 5


class _CapBinds:
    """Stop rule of the lead-in: the last ``count`` steps all reached the stability cap (the
    ringing no longer limits the step), or the kinetic energy reached ``T_on``."""

    def __init__(self, t0: float, cap: float, T_on: float, count: int):
        self.t, self.cap, self.T_on, self.count, self.n = t0, cap, T_on, count, 0

    def __call__(self, t: float, T: float) -> bool:
        h, self.t = t - self.t, t
        self.n = self.n + 1 if h >= 0.999 * self.cap else 0
        return T >= self.T_on or self.n >= self.count


class _PeakPassed:
    """Stop rule: the kinetic energy has passed its peak (it fell below its largest value)."""

    def __init__(self, T0: float):
        self.peak = float(T0)

    def __call__(self, t: float, T: float) -> bool:
        if T < self.peak:
            return True
        self.peak = T
        return False


class _RungDown:
    """Stop rule: the kinetic energy swings by less than ``until`` times the transient's peak
    over the last ``window`` tau (the ringing's share of T: a quasi-static drift keeps a steady
    T of its own)."""

    def __init__(self, t0: float, peak: float, window: float, until: float):
        self.t0, self.peak, self.window, self.until = t0, peak, window, until
        self.t, self.T = [t0], [peak]

    def __call__(self, t: float, T: float) -> bool:
        self.t.append(t)
        self.T.append(T)
        if t - self.t0 <= self.window:
            return False
        k = int(np.searchsorted(self.t, t - self.window))
        return float(np.ptp(self.T[k:])) < self.until * self.peak


class _OnsetRoot:
    """Root function ``T(y) - T_on`` for CVODE (rising, terminal): the transient begins."""

    def __init__(self, kinetic, T_on: float):
        self.kinetic, self.T_on = kinetic, T_on
        self.terminal, self.direction = [True], [1]

    def __call__(self, t, y, ev):
        ev[0] = self.kinetic(y) - self.T_on


class _OnsetRootIDA(_OnsetRoot):
    """The same for IDA (its root functions also get y')."""

    def __call__(self, t, y, yp, ev):
        ev[0] = self.kinetic(y) - self.T_on


def _single_steps(make, model, piece, sun_opts, watch, t, y, t1, is_ida, consistent, kinetic,
                  stop, fail):
    """Single solver steps from (t, y) until ``stop(tau, T)`` or t1; ``(t, y, (ts, ys, yps),
    last result)``."""
    tr, yr, ypr = [t], [y], ([consistent(y, t)] if is_ida else None)
    solver = make(model, piece, sun_opts, watch)
    if is_ida:
        solver.init_step(t, y, ypr[0])
    else:
        solver.init_step(t, y)
    while t < t1:
        r = solver.step(t1, method="onestep", tstop=t1)
        if not r.success:
            fail(r.message, float(np.ravel(r.t)[-1]), r.status)
        t, y = float(np.ravel(r.t)[-1]), np.asarray(r.y).reshape(-1).copy()
        tr.append(t)
        yr.append(y)
        if is_ida:
            ypr.append(np.asarray(r.yp).reshape(-1).copy())
        if stop(t, kinetic(y)):
            break
    return t, y, (np.array(tr), np.array(yr), np.array(ypr) if is_ida else None), r


def _solve_piece(make, model, piece, sun_opts, ctl, watch, y, t0, t1, is_ida, fail):
    """Integrate one program piece; ``(ts, ys, yps, nfev, njev, message)`` of its steps.

    Without a schedule (``ctl`` None) one ``solve`` in SUNDIALS' C loop. With one, a lead-in of
    single steps at BDF :data:`LEAD_ORDER` under its stability cap (:func:`radius_cap`) takes
    the ringing left by the piece's start until the cap binds (:class:`_CapBinds`); then that
    loop runs at the base order with a terminal root function ``T - T_on`` (rising); from the
    root on, solvers at BDF :data:`RINGDOWN_ORDER` take single steps, at the base tolerances to
    the peak of T and relaxed until the transient has rung down, and a lead-in and the base
    solver follow (a restart per switch: scikit-sundae cannot change the tolerances or the
    order of a running solver).
    """
    segs, nfev, njev, message = [], 0, 0, ""

    def consistent(yy, t):
        return model.consistent_yp(yy, *piece.field(t))

    t = t0
    while True:
        if ctl is not None and LEAD_ORDER > sun_opts["max_order"]:
            # the lead-in: the ringing after the piece's start (a jump in the field's rate) or
            # after a transient's schedule, at BDF LEAD_ORDER under its stability cap
            lead, cap = _ringdown_options(model, piece, sun_opts, t, y, LEAD_ORDER)
            if cap > 0:
                binds = _CapBinds(t, cap, ctl.T_on, LEAD_COUNT)
                t, y, seg, r = _single_steps(make, model, piece, lead, watch, t, y, t1, is_ida,
                                             consistent, ctl.kinetic, binds, fail)
                nfev, njev, message = nfev + int(r.nfev), njev + int(r.njev), r.message
                segs.append(seg)
                if t >= t1:
                    break
        opts = dict(sun_opts)
        if ctl is not None and np.isfinite(ctl.T_on):
            onset = (_OnsetRootIDA if is_ida else _OnsetRoot)(ctl.kinetic, ctl.T_on)
            opts.update(eventsfn=onset, num_events=1)
        solver = make(model, piece, opts, watch)
        span = np.array([t, t1])
        r = solver.solve(span, y, consistent(y, t)) if is_ida else solver.solve(span, y)
        if not r.success:
            fail(r.message, float(r.t[-1]), r.status)
        nfev, njev, message = nfev + int(r.nfev), njev + int(r.njev), r.message
        segs.append((np.asarray(r.t), np.asarray(r.y), np.asarray(r.yp) if is_ida else None))
        t, y = float(r.t[-1]), np.asarray(r.y[-1]).copy()
        if t >= t1 or ctl is None:
            break
        # the transient, in single steps with the kinetic energy watched after each: at the
        # base tolerances up to its peak (the snap's transit, whose timing is measured), then
        # relaxed through the ring-down
        rising = _PeakPassed(ctl.kinetic(y))
        t, y, seg, r = _single_steps(make, model, piece, _ringdown_options(
            model, piece, sun_opts, t, y)[0], watch, t, y, t1, is_ida, consistent, ctl.kinetic,
            rising, fail)
        nfev, njev, message = nfev + int(r.nfev), njev + int(r.njev), r.message
        segs.append(seg)
        if t >= t1:
            break
        # relaxed through the ring-down in stages a decade apart: the stage at factor f ends
        # once the ringing's amplitude (the square root of T's swing over two first-mode
        # periods, against the peak) is below f / relax, so the loosened tolerance follows
        # the amplitude down (the ringing's errors decay with it, not faster)
        t_start, f = t, ctl.relax
        while f > 1.0 and t < t1:
            ringing = _RungDown(t, rising.peak, ctl.window, (f / ctl.relax) ** 2)
            stage = _ringdown_options(model, piece, _relaxed_options(sun_opts, f), t, y)[0]
            t, y, seg, r = _single_steps(make, model, piece, stage, watch, t, y, t1, is_ida,
                                         consistent, ctl.kinetic, ringing, fail)
            nfev, njev, message = nfev + int(r.nfev), njev + int(r.njev), r.message
            segs.append(seg)
            f = f / 10.0 if f > 10.0 else 1.0
        ctl.relaxed += t - t_start
        if t >= t1:
            break
    # one step history (a restart repeats the state it restarts from)
    ts = np.concatenate([segs[0][0]] + [g[0][1:] for g in segs[1:]])
    ys = np.concatenate([segs[0][1]] + [g[1][1:] for g in segs[1:]])
    yps = (np.concatenate([segs[0][2]] + [g[2][1:] for g in segs[1:]]) if is_ida else None)
    return ts, ys, yps, nfev, njev, message


@dataclass(frozen=True)
class StepHistory:
    """The solver's own steps, per program piece: ``pieces[k] = (tau, y, yp)`` (``yp`` None for
    CVODE). The dense output of :func:`sample` interpolates them within a piece, never across a
    breakpoint of the program."""

    pieces: tuple

    @property
    def tau(self) -> np.ndarray:
        """All step times (a breakpoint appears twice: it ends one piece and starts the next)."""
        return np.concatenate([p[0] for p in self.pieces])

    def states(self, tq) -> tuple[np.ndarray, np.ndarray | None]:
        """``(Y, YP)`` at times tq (sorted, inside the run) from each piece's interpolant."""
        tq = np.asarray(tq, dtype=float)
        Y = np.empty((tq.size, self.pieces[0][1].shape[1]))
        ida = self.pieces[0][2] is not None
        YP = np.empty_like(Y) if ida else None
        lo = 0
        for ts, ys, yps in self.pieces:
            hi = int(np.searchsorted(tq, ts[-1], side="right"))
            if hi > lo:
                Y[lo:hi] = _dense_output(ts, ys, tq[lo:hi])
                if ida:
                    YP[lo:hi] = _dense_output(ts, yps, tq[lo:hi])
            lo = hi
        return Y, YP


def sample(model: BeamModel, program: FieldProgram, res: DynamicResult, tq) -> dict:
    """The histories of a :class:`DynamicResult` (field, theta, theta_tau, tip, energies) at
    arbitrary sorted times tq inside the run, from the solver's steps and its degree-5
    interpolant (as the outputs are)."""
    tq = np.asarray(tq, dtype=float)
    Y, YP = res.steps.states(tq)
    r = _assemble(model, program, tq, Y, YP, SolverOptions(integrator=res.integrator),
                  dict(n_steps=0, n_rhs=0, n_jac=0, wall_time=0.0, message="", max_order=1,
                       max_step=0.0, relax=1.0, relaxed_tau=0.0, steps=res.steps))
    return {k: getattr(r, k) for k in ("tau", "alpha_deg", "pstar", "theta", "theta_tau",
                                       "theta_L", "dx", "dy", "kinetic", "potential")}


def integrate(
    model: BeamModel,
    program: FieldProgram,
    theta0,
    *,
    tau_end: float,
    every: float,
    omega0=None,
    options: SolverOptions | None = None,
    progress: Callable[[float, float, float], None] | None = None,
) -> DynamicResult:
    """Integrate Eq. 16b (or its overdamped limit) under a field program.

    Parameters
    ----------
    model : BeamModel
        The semi-discrete beam.
    program : FieldProgram
        alpha(tau) and P*(tau).
    theta0 : array_like, shape (N - 1,) or (N + 1,)
        Initial theta at the interior nodes (all nodes accepted; the clamp and tip values are
        then recomputed from the boundary conditions).
    tau_end : float
        Final time (> 0).
    every : float
        Output spacing in tau; the final time is always an output.
    omega0 : array_like, optional
        Initial ``theta_tau`` at the interior nodes (default 0); ignored for ``"none"``.
    options : SolverOptions, optional
        Integrator, tolerances, BDF order cap, step limits.
    progress : callable, optional
        Called as ``progress(tau, alpha_deg, pstar)`` with the latest output time the solver
        has passed, at most ten times a second, and once at the end (from inside the solver
        loop: its time counts in ``wall_time``).

    Returns
    -------
    DynamicResult

    Raises
    ------
    IntegrationError
        When SUNDIALS fails, the step budget is exhausted or the state stops being finite;
        never a silent partial result. (SUNDIALS also prints its own one-line diagnosis, with
        the step size, to stderr.)

    Notes
    -----
    The run is split at the program's breakpoints, where d alpha/d tau or d P*/d tau jump, and
    each piece gets a fresh solver (a BDF history across a slope jump costs error-test
    failures, and scikit-sundae keeps event bookkeeping between ``solve`` calls). Each piece is
    one ``solve([t0, t1])`` call, so the internal steps run in SUNDIALS' C loop and come back
    one by one; that gives the exact step count (scikit-sundae reports none) and costs no
    Python per step. With ``options.relax > 1`` that loop also carries the root function of
    the ring-down schedule, and the transient after its root is taken in single steps
    (:attr:`SolverOptions.relax`). Outputs are a degree-5 Lagrange interpolant of the steps,
    the same kind as the BDF dense output; the step sequence does not depend on ``every``, and
    the steps themselves are returned (``DynamicResult.steps``, :func:`sample`) for events and
    dense output. IDA starts (and restarts) from the consistent ``yp0`` of
    :meth:`BeamModel.consistent_yp` (``M a = F``).
    """
    opts = SolverOptions() if options is None else options
    n = model.n
    theta0 = _interior(theta0, n, "theta0")
    omega0 = None if omega0 is None else _interior(omega0, n, "omega0")
    if not (np.isfinite(tau_end) and tau_end > 0):
        raise ValueError(f"tau_end must be a positive number, got {tau_end!r}")
    if not (np.isfinite(every) and every > 0):
        raise ValueError(f"every must be a positive number, got {every!r}")

    S = model.beam.S
    tau_end = float(tau_end)
    y = model.pack(theta0, omega0)
    t_out = _output_times(tau_end, float(every))
    bps = program.breakpoints
    piece_ends = [float(b) for b in bps[1:] if b < tau_end * (1.0 - _TIME_SLACK)] + [tau_end]
    # An output time that differs from a breakpoint by round-off is that breakpoint.
    for b in piece_ends:
        t_out[np.abs(t_out - b) <= _TIME_SLACK * max(1.0, b)] = b

    is_ida = opts.integrator == "ida"
    make = _ida_solver if is_ida else _cvode_solver
    watch = _Watch(t_out, opts.max_num_steps, progress, program, opts.max_total_steps)
    Y = np.empty((t_out.size, y.size))
    YP = np.empty((t_out.size, y.size))
    n_steps = n_rhs = n_jac = 0
    message = ""

    def fail(reason, t, status):
        order = max_order if max_order is not None else (opts.max_order or 5)
        t = float(t)
        raise IntegrationError(
            reason,
            opts.integrator,
            t,
            float(program.alpha_deg(t)),
            float(program.pstar(t)),
            status,
            _hint(status, order),
        )

    max_order = None
    P0, a0 = _Piece(program, 0, S).field(0.0)
    try:
        # the first call in a process loads the compiled kernels (~0.3 s, once): not solver
        # time; and a start the model cannot evaluate fails here, reported like the solver's
        if is_ida:
            model.residual(y, y, P0, a0)
        else:
            model.rhs(y, P0, a0)
    except Exception as exc:  # noqa: BLE001 - e.g. a singular mass matrix
        fail(f"{type(exc).__name__}: {exc}", 0.0, "CALLBACK")
    tic = time.perf_counter()
    lam0 = (_spectrum(model, y, P0, a0)
            if opts.max_order is None or opts.max_step is None or opts.relax > 1.0 else None)
    max_order = opts.max_order or auto_max_order(model, y, P0, a0, lam0)
    t0 = 0.0
    k_out = 0
    steps_used = []
    history = []  # (ts, ys, yps) per piece: the solver's own steps
    relaxed = 0.0  # tau spent at the relaxed tolerances
    for t1 in piece_ends:
        piece = _Piece(program, int(np.searchsorted(bps, t0, side="right")) - 1, S)
        # the step cap follows the state at the start of each piece (a buckling start on the
        # straight beam has other slow modes than the branch it ends on)
        lam = lam0 if t0 == 0.0 else None
        if opts.relax > 1.0 and model.second_order and lam is None:
            lam = _spectrum(model, y, *piece.field(t0))
        max_step = (opts.max_step if opts.max_step is not None
                    else auto_max_step(model, y, *piece.field(t0), lam))
        steps_used.append(max_step)
        sun_opts = _sundials_options(model, opts, max_order, max_step)
        ctl = (_Transient(model, lam, opts.relax)
               if opts.relax > 1.0 and model.second_order else None)
        try:
            ts, ys, yps, nfev, njev, message = _solve_piece(
                make, model, piece, sun_opts, ctl, watch, y, t0, t1, is_ida, fail)
        except _ProjectedTooMuchWork as exc:
            undamped = model.second_order and model.c_visc == 0 and model.eta == 0
            fail(
                f"at its pace so far the run needs about {exc.projected:.2g} internal steps, more "
                f"than max_total_steps = {opts.max_total_steps}"
                + ("; with no damping every mode the start excites rings for the whole run "
                   "and must be resolved" if undamped else ""),
                exc.t,
                "PROJECTED_TOO_MUCH_WORK",
            )
        except _TooMuchWork as exc:
            fail(
                f"more than max_num_steps = {opts.max_num_steps} internal steps (counted as "
                "model evaluations / 2) without reaching the next output time",
                exc.t,
                "TOO_MUCH_WORK",
            )
        except IntegrationError:
            raise
        except Exception as exc:  # a callback raised (e.g. a singular mass matrix)
            fail(f"{type(exc).__name__}: {exc}", _watch_time(watch, t0), "CALLBACK")
        if not np.all(np.isfinite(ys)):
            fail("the state is no longer finite", float(ts[-1]), "NONFINITE")
        if ts[-1] != t1:  # SUNDIALS stops exactly at tstop; anything else is a bug
            fail(
                f"the solver stopped at tau = {ts[-1]!r}, not at {t1!r}", float(ts[-1]), "INTERNAL"
            )
        n_steps += ts.size - 1
        n_rhs += nfev
        n_jac += njev
        if ctl is not None:
            relaxed += ctl.relaxed
        history.append((ts, ys, yps))
        # outputs in [t0, t1] (t0 only at the very start: later it closed the previous piece)
        k_hi = int(np.searchsorted(t_out, t1, side="right"))
        sel = slice(k_out, k_hi)
        Y[sel] = _dense_output(ts, ys, t_out[sel])
        if is_ida:
            YP[sel] = _dense_output(ts, yps, t_out[sel])
        k_out = k_hi
        y = ys[-1].copy()
        t0 = t1
    wall = time.perf_counter() - tic
    if k_out != t_out.size:  # cannot happen unless the loop logic is broken; never go silent
        fail(f"only {k_out} of {t_out.size} outputs were produced", t0, "INTERNAL")
    if progress is not None:  # the final time is never "passed" by the solver
        progress(tau_end, float(program.alpha_deg(tau_end)), float(program.pstar(tau_end)))

    stats = dict(
        n_steps=n_steps,
        n_rhs=n_rhs,
        n_jac=n_jac,
        wall_time=wall,
        message=message,
        max_order=int(max_order),
        max_step=float(max(steps_used)),
        relax=float(opts.relax),
        relaxed_tau=float(relaxed),
        steps=StepHistory(tuple(history)),
    )
    return _assemble(model, program, t_out, Y, YP if is_ida else None, opts, stats)


def _watch_time(watch: _Watch, t0: float) -> float:
    """Best guess of where a callback failed: the last output time the solver passed."""
    return float(watch.t_out[max(watch.k - 1, 0)]) if watch.k > 0 else t0


def _interior(values, n: int, name: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape == (n + 2,):
        v = v[1:-1]
    if v.shape != (n,):
        raise ValueError(f"{name} must have {n} interior (or {n + 2} nodal) values, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite")
    return v


def _assemble(model, program, t_out, Y, YP, opts, stats) -> DynamicResult:
    """Post-process the state history into the nodal, tip and energy histories."""
    beam, grid = model.beam, model.grid
    alpha_deg = np.asarray(program.alpha_deg(t_out), dtype=float)
    pstar = np.asarray(program.pstar(t_out), dtype=float)
    alpha = np.deg2rad(alpha_deg)
    P = beam.P(pstar)
    theta, omega = model.split(Y)
    if YP is not None:
        rate = YP[:, : model.n]
    elif omega is not None:
        rate = omega
    else:  # overdamped: theta_tau is the right-hand side itself
        rate = np.array([model.rhs(yk, Pk, ak) for yk, Pk, ak in zip(Y, P, alpha, strict=True)])
    theta_full = model.full(theta)
    rate_full = model.full(rate)
    dx, dy = tip(theta_full, grid, P[:, None], alpha[:, None], beam)
    if omega is not None:
        kinetic = model.kinetic_energy(theta, omega)
    else:
        kinetic = np.zeros(t_out.size)
    return DynamicResult(
        zeta=grid.zeta.copy(),
        tau=t_out,
        alpha_deg=alpha_deg,
        pstar=pstar,
        theta=theta_full,
        theta_tau=rate_full,
        theta_L=theta_full[:, -1].copy(),
        dx=np.asarray(dx),
        dy=np.asarray(dy),
        kinetic=kinetic,
        potential=model.potential_energy(theta, P, alpha),
        integrator=opts.integrator,
        N=grid.N,
        rtol=float(opts.rtol),
        atol=float(opts.atol),
        inertia=model.inertia,
        c_visc=float(model.c_visc),
        eta=float(model.eta),
        S=float(beam.S),
        extensible=bool(beam.extensible),
        success=True,
        **stats,
    )
