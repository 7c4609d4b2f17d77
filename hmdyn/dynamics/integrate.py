"""Time integration of the semi-discrete beam with SUNDIALS CVODE or IDA (scikit-sundae): the
driver. Its parts live by job in :mod:`hmdyn.dynamics.solver_options` (options, errors, the result),
:mod:`hmdyn.dynamics.step_policy` (BDF order, step caps, stability radius, the ring-down schedule),
:mod:`hmdyn.dynamics.step_budget` (the runaway guard) and :mod:`hmdyn.dynamics.dense` (step history,
dense output); their public names are re-exported here."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import sksundae

from ..model.beam_model import BeamModel
from .dense import StepHistory, step_derivatives
from .field import FieldProgram
from .histories import KEYS, histories
from .rest import hold_rest, roots
from .solver_options import INTEGRATORS, DynamicResult, IntegrationError, SolverOptions, _hint
from .stages import _single_steps
from .step_budget import _ProjectedTooMuchWork, _TooMuchWork, _Watch, _watch_time
from .step_policy import (
    LEAD_COUNT,
    LEAD_ORDER,
    _CapBinds,
    _PeakPassed,
    _relaxed_options,
    _ringdown_options,
    _RungDown,
    _spectrum,
    _Transient,
    auto_max_order,
    auto_max_step,
    radius_cap,
    stability_radius,
)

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

# Relative slack for treating an output time as equal to a breakpoint (float round-off only).
_TIME_SLACK = 1e-12


def _output_times(tau_end: float, every: float) -> np.ndarray:
    k = int(np.floor(tau_end / every * (1.0 + _TIME_SLACK)))
    t = every * np.arange(k + 1)
    if tau_end - t[-1] > _TIME_SLACK * max(1.0, tau_end):
        t = np.append(t, tau_end)
    t[-1] = min(t[-1], tau_end)
    return t

def _cvode_solver(model: BeamModel, piece, opts: dict, watch: _Watch):
    rhs, jac, field = model.rhs_into(), model.rhs_jacobian, piece.field

    def rhsfn(t, y, yp):
        watch(t)
        P, a = field(t)
        rhs(y, P, a, yp)

    def jacfn(t, y, yp, JJ):
        P, a = field(t)
        JJ[:, :] = jac(y, P, a, yp)

    return sksundae.cvode.CVODE(rhsfn, jacfn=jacfn, **opts)


def _ida_solver(model: BeamModel, piece, opts: dict, watch: _Watch):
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


class _Segments:
    """The step segments of one program piece and the solver counts they cost."""

    def __init__(self):
        self.segs, self.nfev, self.njev, self.message = [], 0, 0, ""

    def add(self, seg, r):
        self.segs.append(seg)
        self.nfev, self.njev, self.message = (self.nfev + int(r.nfev), self.njev + int(r.njev),
                                              r.message)


def _base_solve(make, model, piece, sun_opts, ctl, hold, watch, t, y, t1, is_ida, consistent,
                fail, acc: _Segments):
    """One ``solve`` in SUNDIALS' C loop at the base order from (t, y) towards t1, stopped by
    the root functions of the transient's onset (``T - T_on`` rising, with a schedule) and of
    the hold coming to rest (``hold``, falling); ``(t, y, rested)``."""
    opts, funcs, directions = dict(sun_opts), [], []
    if ctl is not None and np.isfinite(ctl.T_on):  # the transient's onset, T rising
        funcs.append(lambda yy: ctl.kinetic(yy) - ctl.T_on)
        directions.append(1)
    if hold is not None:  # the hold comes to rest, its residual falling
        funcs.append(hold.residual)
        directions.append(-1)
    if funcs:
        opts.update(eventsfn=roots(funcs, directions, is_ida), num_events=len(funcs))
    solver = make(model, piece, opts, watch)
    span = np.array([t, t1])
    r = solver.solve(span, y, consistent(y, t)) if is_ida else solver.solve(span, y)
    if not r.success:
        fail(r.message, float(r.t[-1]), r.status)
    acc.add((np.asarray(r.t), np.asarray(r.y), np.asarray(r.yp) if is_ida else None), r)
    t, y = float(r.t[-1]), np.asarray(r.y[-1]).copy()
    rested = hold is not None and t < t1 and bool(np.any(np.asarray(r.i_events)[..., -1] != 0))
    return t, y, rested


def _transient(make, model, piece, sun_opts, ctl, watch, t, y, t1, is_ida, consistent, fail,
               acc: _Segments):
    """The transient from its onset, in single steps with the kinetic energy watched after
    each: at the base tolerances up to its peak (the snap's transit, whose timing is
    measured), then relaxed through the ring-down; ``(t, y)`` where it has rung down."""
    rising = _PeakPassed(ctl.kinetic(y))
    t, y, seg, r = _single_steps(make, model, piece, _ringdown_options(
        model, piece, sun_opts, t, y)[0], watch, t, y, t1, is_ida, consistent, ctl.kinetic,
        rising, fail)
    acc.add(seg, r)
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
        acc.add(seg, r)
        f = f / 10.0 if f > 10.0 else 1.0
    ctl.relaxed += t - t_start
    return t, y


def _solve_piece(make, model, piece, sun_opts, ctl, watch, y, t0, t1, is_ida, fail,
                 rest=True):
    """Integrate one program piece; ``(ts, ys, yps, nfev, njev, message, fill)`` of its steps,
    ``fill`` None or ``(tau, y_eq)`` where a hold came to rest (:mod:`hmdyn.dynamics.rest`): the
    steps end there, and the rest of the piece is the equilibrium y_eq.

    Without a schedule (``ctl`` None) one ``solve`` in SUNDIALS' C loop. With one, a lead-in of
    single steps at BDF :data:`LEAD_ORDER` under its stability cap (:func:`radius_cap`) takes
    the ringing left by the piece's start until the cap binds (:class:`_CapBinds`); then that
    loop runs at the base order with a terminal root function ``T - T_on`` (rising); from the
    root on, solvers at BDF :data:`RINGDOWN_ORDER` take single steps, at the base tolerances to
    the peak of T and relaxed until the transient has rung down (:func:`_transient`), and a
    lead-in and the base solver follow (a restart per switch: scikit-sundae cannot change the
    tolerances or the order of a running solver). In a hold each base solve also stops where
    the beam comes to rest on a stable equilibrium (:func:`hmdyn.dynamics.rest.hold_rest`).
    """
    acc, y0 = _Segments(), y

    def consistent(yy, t):
        return model.consistent_yp(yy, *piece.field(t))

    held = rest and piece.held  # a hold: constant field
    t, fill = t0, None
    while True:
        hold = (hold_rest(model, *piece.field(t), y, sun_opts["rtol"], sun_opts["atol"])
                if held else None)
        if hold is not None and hold.at_rest(y):
            fill = (t, hold.y_eq)
            break
        if ctl is not None and LEAD_ORDER > sun_opts["max_order"]:
            # the lead-in: the ringing after the piece's start (a jump in the field's rate) or
            # after a transient's schedule, at BDF LEAD_ORDER under its stability cap
            lead, cap = _ringdown_options(model, piece, sun_opts, t, y, LEAD_ORDER)
            if cap > 0:
                binds = _CapBinds(t, cap, ctl.T_on, LEAD_COUNT)
                t, y, seg, r = _single_steps(make, model, piece, lead, watch, t, y, t1, is_ida,
                                             consistent, ctl.kinetic, binds, fail)
                acc.add(seg, r)
                if t >= t1:
                    break
        t, y, rested = _base_solve(make, model, piece, sun_opts, ctl, hold, watch, t, y, t1,
                                   is_ida, consistent, fail, acc)
        if rested:
            fill = (t, hold.y_eq)
            break
        if t >= t1 or ctl is None:
            break
        t, y = _transient(make, model, piece, sun_opts, ctl, watch, t, y, t1, is_ida,
                          consistent, fail, acc)
        if t >= t1:
            break
    segs = acc.segs or [(np.array([t0]), np.asarray(y0)[None, :],  # at rest from the start
                         consistent(y0, t0)[None, :] if is_ida else None)]
    # one step history (a restart repeats the state it restarts from)
    ts = np.concatenate([segs[0][0]] + [g[0][1:] for g in segs[1:]])
    ys = np.concatenate([segs[0][1]] + [g[1][1:] for g in segs[1:]])
    yps = (np.concatenate([segs[0][2]] + [g[2][1:] for g in segs[1:]]) if is_ida else None)
    return ts, ys, yps, acc.nfev, acc.njev, acc.message, fill


def sample(model: BeamModel, program: FieldProgram, res: DynamicResult, tq) -> dict:
    """The histories of a :class:`DynamicResult` (field, theta, theta_tau, tip, energies) at
    arbitrary sorted times tq inside the run, from the solver's steps and the step-local
    Hermite interpolant between them (:mod:`hmdyn.dynamics.dense`, as the outputs are)."""
    tq = np.asarray(tq, dtype=float)
    Y, YP = res.steps.states(tq)
    # each computed where it is read (hmdyn.dynamics.histories): the events read few of them
    return histories(model, program, tq, Y, YP)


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
    theta0 : array_like, shape (n,) or (n_nodes,)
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
    failures, and scikit-sundae keeps event bookkeeping between ``solve`` calls); a drive is
    evaluated at any time by the piece (:meth:`FieldProgram.piece`), never restarted. Each
    piece is one ``solve([t0, t1])`` call: the internal steps run in SUNDIALS' C loop and come
    back one by one (the exact step count, which scikit-sundae does not report; no Python per
    step). With ``options.relax > 1`` that loop also carries the root function of
    the ring-down schedule, and the transient after its root is taken in single steps
    (:attr:`SolverOptions.relax`). A hold ends where the beam is at rest on a stable
    equilibrium (:attr:`SolverOptions.rest`). Outputs come from the step-local Hermite
    interpolant of the steps (:mod:`hmdyn.dynamics.dense`); the step sequence does not depend on
    ``every``, and the steps themselves are returned (``DynamicResult.steps``, :func:`sample`)
    for events and dense output. IDA starts (and restarts) from the consistent ``yp0`` of
    :meth:`BeamModel.consistent_yp` (``M a = F``).
    """
    opts = SolverOptions() if options is None else options
    y = _start_state(model, theta0, omega0, tau_end, every)
    tau_end = float(tau_end)
    t_out, piece_ends = _output_grid(program, tau_end, float(every))
    fail = _Fail(opts, program)
    P0, a0 = program.piece(0, model.beam.S).field(0.0)
    _warm_up(model, y, opts.integrator == "ida", P0, a0, fail)
    tic = time.perf_counter()
    lam0 = (_spectrum(model, y, P0, a0)
            if opts.max_order is None or opts.max_step is None or opts.relax > 1.0 else None)
    fail.max_order = opts.max_order or auto_max_order(model, y, P0, a0, lam0)
    watch = _Watch(t_out, opts.max_num_steps, progress, program, opts.max_total_steps)
    Y, YP, stats = _run_pieces(model, program, opts, y, t_out, piece_ends, lam0, watch, fail)
    stats["wall_time"] = time.perf_counter() - tic
    if progress is not None:  # the final time is never "passed" by the solver
        progress(tau_end, float(program.alpha_deg(tau_end)), float(program.pstar(tau_end)))
    return _assemble(model, program, t_out, Y, YP, opts, stats)


def _check_finite(Y, YP, t_out, fail) -> None:
    """The outputs must be finite: the steps were checked (_solve_checked), but an output
    interpolated between them can still be NaN (tolerances at round-off: 1/atol^2 overflows
    in the error weights); such a run stops at the first one, never returns it."""
    finite = np.isfinite(Y).all(axis=1)
    if YP is not None:
        finite &= np.isfinite(YP).all(axis=1)
    if not finite.all():
        fail("the state at an output time is not finite", float(t_out[int(np.argmin(finite))]),
             "NONFINITE")


def _start_state(model: BeamModel, theta0, omega0, tau_end, every) -> np.ndarray:
    """The packed initial state, after checking the arguments of :func:`integrate`."""
    theta0 = _interior(theta0, model.grid, "theta0")
    omega0 = None if omega0 is None else _interior(omega0, model.grid, "omega0")
    if not (np.isfinite(tau_end) and tau_end > 0):
        raise ValueError(f"tau_end must be a positive number, got {tau_end!r}")
    if not (np.isfinite(every) and every > 0):
        raise ValueError(f"every must be a positive number, got {every!r}")
    return model.pack(theta0, omega0)


def _output_grid(program: FieldProgram, tau_end: float, every: float):
    """``(t_out, piece_ends)``: the output times and the ends of the program pieces up to
    tau_end (an output time that differs from a breakpoint by round-off is that breakpoint)."""
    t_out = _output_times(tau_end, every)
    bps = program.breakpoints
    piece_ends = [float(b) for b in bps[1:] if b < tau_end * (1.0 - _TIME_SLACK)] + [tau_end]
    for b in piece_ends:
        t_out[np.abs(t_out - b) <= _TIME_SLACK * max(1.0, b)] = b
    return t_out, piece_ends


class _Fail:
    """Raises the :class:`IntegrationError` of a failure at tau ``t`` (``max_order``: the run's
    BDF order cap once known, for the hint)."""

    def __init__(self, opts: SolverOptions, program: FieldProgram):
        self.opts, self.program, self.max_order = opts, program, None

    def __call__(self, reason, t, status):
        opts = self.opts
        order = self.max_order if self.max_order is not None else (opts.max_order or 5)
        t = float(t)
        raise IntegrationError(reason, opts.integrator, t, float(self.program.alpha_deg(t)),
                               float(self.program.pstar(t)), status, _hint(status, order))


def _warm_up(model: BeamModel, y, is_ida: bool, P0: float, a0: float, fail) -> None:
    """One model evaluation at the start: the first call in a process loads the compiled
    kernels (~0.3 s, once), which is not solver time; and a start the model cannot evaluate
    fails here, reported like the solver's."""
    try:
        if is_ida:
            model.residual(y, y, P0, a0)
        else:
            model.rhs(y, P0, a0)
    except Exception as exc:  # noqa: BLE001 - e.g. a singular mass matrix
        fail(f"{type(exc).__name__}: {exc}", 0.0, "CALLBACK")


def _run_pieces(model, program, opts, y, t_out, piece_ends, lam0, watch, fail):
    """Integrate piece by piece; ``(Y, YP, stats)`` with the outputs at t_out (YP None for
    CVODE) and the statistics of :class:`DynamicResult` (all but wall_time)."""
    is_ida = opts.integrator == "ida"
    make = _ida_solver if is_ida else _cvode_solver
    S, bps = model.beam.S, program.breakpoints
    Y = np.empty((t_out.size, y.size))
    YP = np.empty((t_out.size, y.size))
    n_steps = n_rhs = n_jac = 0
    message = ""
    t0 = 0.0
    k_out = 0
    steps_used = []
    history = []  # (ts, ys, yps) per piece: the solver's own steps
    n_theta = model.n if model.second_order else None
    relaxed = 0.0  # tau spent at the relaxed tolerances
    at_rest = 0.0  # tau of holds at rest, not integrated (hmdyn.dynamics.rest)
    # the ring-down schedule presumes a quiet, quasi-static run that a transient interrupts; a
    # drive (an oscillation, a table) keeps the beam moving, so its runs keep the tolerances
    relax = opts.relax if program.linear else 1.0
    for t1 in piece_ends:
        piece = program.piece(int(np.searchsorted(bps, t0, side="right")) - 1, S)
        # the step cap follows the state at the start of each piece (a buckling start on the
        # straight beam has other slow modes than the branch it ends on)
        lam = lam0 if t0 == 0.0 else None
        if relax > 1.0 and model.second_order and lam is None:
            lam = _spectrum(model, y, *piece.field(t0))
        max_step = (opts.max_step if opts.max_step is not None
                    else auto_max_step(model, y, *piece.field(t0), lam))
        steps_used.append(max_step)
        sun_opts = _sundials_options(model, opts, fail.max_order, max_step)
        ctl = (_Transient(model, lam, relax)
               if relax > 1.0 and model.second_order else None)
        ts, ys, yps, nfev, njev, message, fill = _solve_checked(
            make, model, piece, sun_opts, ctl, watch, y, t0, t1, is_ida, fail, opts)
        n_steps += ts.size - 1
        n_rhs += nfev
        n_jac += njev
        if ctl is not None:
            relaxed += ctl.relaxed
        if yps is None:  # CVODE returns no derivative: derive it once, not per interpolation
            yps = step_derivatives(ts, ys, n_theta)
        pieces = [(ts, ys, yps)] if ts.size > 1 else []
        if fill is not None:  # the rest of a hold at rest: its equilibrium, with no motion
            t_s, y_eq = fill
            rest = np.array([y_eq, y_eq])
            pieces.append((np.array([t_s, t1]), rest, np.zeros_like(rest)))
            at_rest += t1 - t_s
        history += pieces
        # outputs in [t0, t1] (t0 only at the very start: later it closed the previous piece)
        k_hi = int(np.searchsorted(t_out, t1, side="right"))
        sel = slice(k_out, k_hi)
        y_out, yp_out = StepHistory(tuple(pieces), n_theta, is_ida).states(t_out[sel])
        Y[sel] = y_out
        if is_ida:
            YP[sel] = yp_out
        k_out = k_hi
        y = pieces[-1][1][-1].copy()
        t0 = t1
    if k_out != t_out.size:  # cannot happen unless the loop logic is broken; never go silent
        fail(f"only {k_out} of {t_out.size} outputs were produced", t0, "INTERNAL")
    stats = dict(n_steps=n_steps, n_rhs=n_rhs, n_jac=n_jac, message=message,
                 max_order=int(fail.max_order), max_step=float(max(steps_used)),
                 relax=float(relax), relaxed_tau=float(relaxed),
                 rest_tau=float(at_rest),
                 steps=StepHistory(tuple(history), n_theta, is_ida))
    _check_finite(Y, YP if is_ida else None, t_out, fail)
    return Y, YP if is_ida else None, stats


def _solve_checked(make, model, piece, sun_opts, ctl, watch, y, t0, t1, is_ida, fail, opts):
    """:func:`_solve_piece`, with its failures (budget, callbacks, a non-finite state, a wrong
    end) turned into :class:`IntegrationError` by ``fail``."""
    try:
        ts, ys, yps, nfev, njev, message, fill = _solve_piece(
            make, model, piece, sun_opts, ctl, watch, y, t0, t1, is_ida, fail, opts.rest)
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
        from ..interrupts import interrupt_in

        intr = interrupt_in(exc)
        if intr is not None:  # an interrupt that compiled code wrapped: still an interrupt
            raise intr from None
        fail(f"{type(exc).__name__}: {exc}", _watch_time(watch, t0), "CALLBACK")
    if not np.all(np.isfinite(ys)):
        fail("the state is no longer finite", float(ts[-1]), "NONFINITE")
    end = t1 if fill is None else fill[0]
    if ts[-1] != end:  # SUNDIALS stops exactly at tstop (or a root); anything else is a bug
        fail(f"the solver stopped at tau = {ts[-1]!r}, not at {end!r}", float(ts[-1]), "INTERNAL")
    return ts, ys, yps, nfev, njev, message, fill


def _interior(values, grid, name: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    n = grid.n
    if v.shape == (grid.n_nodes,):
        v = grid.interior(v)
    if v.shape != (n,):
        raise ValueError(f"{name} must have {n} interior (or {grid.n_nodes} nodal) values, got "
                         f"{v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite")
    return v


def _assemble(model, program, t_out, Y, YP, opts, stats) -> DynamicResult:
    """Post-process the state history into the nodal, tip and energy histories."""
    beam, grid = model.beam, model.grid
    h = histories(model, program, t_out, Y, YP)
    return DynamicResult(
        zeta=grid.zeta.copy(),
        **{k: h[k] for k in KEYS},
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
