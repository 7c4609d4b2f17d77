"""Time integration of the semi-discrete beam with SUNDIALS CVODE or IDA (scikit-sundae)."""

from __future__ import annotations

import difflib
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
    "SolverOptions",
    "IntegrationError",
    "DynamicResult",
    "integrate",
    "auto_max_order",
    "auto_max_step",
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


def _dense_output(ts, ys, tq, degree: int = _DENSE_DEGREE):
    """Lagrange interpolation of the step history at times tq (inside [ts[0], ts[-1]]).

    Degree-p polynomial through the p + 1 steps nearest each tq (centred where possible), the
    same kind of interpolant as the BDF method's own dense output.
    """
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
    Python per step. Outputs are a degree-5 Lagrange interpolant of the steps, the same kind as
    the BDF dense output; the step sequence does not depend on ``every``. IDA starts from the
    consistent ``yp0`` of :meth:`BeamModel.consistent_yp` (``M a = F``).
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
    lam0 = _spectrum(model, y, P0, a0) if opts.max_order is None or opts.max_step is None else None
    max_order = opts.max_order or auto_max_order(model, y, P0, a0, lam0)
    t0 = 0.0
    k_out = 0
    steps_used = []
    for t1 in piece_ends:
        piece = _Piece(program, int(np.searchsorted(bps, t0, side="right")) - 1, S)
        # the step cap follows the state at the start of each piece (a buckling start on the
        # straight beam has other slow modes than the branch it ends on)
        max_step = (opts.max_step if opts.max_step is not None
                    else auto_max_step(model, y, *piece.field(t0), lam0 if t0 == 0.0 else None))
        steps_used.append(max_step)
        sun_opts = _sundials_options(model, opts, max_order, max_step)
        solver = make(model, piece, sun_opts, watch)
        try:
            if is_ida:
                r = solver.solve(np.array([t0, t1]), y, model.consistent_yp(y, *piece.field(t0)))
            else:
                r = solver.solve(np.array([t0, t1]), y)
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
        except Exception as exc:  # a callback raised (e.g. a singular mass matrix)
            fail(f"{type(exc).__name__}: {exc}", _watch_time(watch, t0), "CALLBACK")
        if not r.success:
            fail(r.message, float(r.t[-1]), r.status)
        ts, ys = np.asarray(r.t), np.asarray(r.y)
        if not np.all(np.isfinite(ys)):
            fail("the state is no longer finite", float(ts[-1]), "NONFINITE")
        if ts[-1] != t1:  # SUNDIALS stops exactly at tstop; anything else is a bug
            fail(
                f"the solver stopped at tau = {ts[-1]!r}, not at {t1!r}", float(ts[-1]), "INTERNAL"
            )
        n_steps += ts.size - 1
        n_rhs += int(r.nfev)
        n_jac += int(r.njev)
        message = r.message
        # outputs in [t0, t1] (t0 only at the very start: later it closed the previous piece)
        k_hi = int(np.searchsorted(t_out, t1, side="right"))
        sel = slice(k_out, k_hi)
        Y[sel] = _dense_output(ts, ys, t_out[sel])
        if is_ida:
            YP[sel] = _dense_output(ts, np.asarray(r.yp), t_out[sel])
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
