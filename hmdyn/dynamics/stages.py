"""Stages of a program piece that end on a rule over the solver's steps: the transient's
ring-down stages (its peak passed, its ringing decayed) and the lead-in (steps at the
stability cap), :mod:`hmdyn.dynamics.step_policy`'s stop rules, taken by
:func:`hmdyn.dynamics.integrate.integrate`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["StepRule"]


class StepRule:
    """A stop rule ``stop(tau, T)`` over CVODE's steps as a terminal root function: +1 until
    the rule holds at the end of a step, -1 from that step on (falling through 0).

    In one-step mode CVODE evaluates a root function once at the end of each step, on the
    step's own state, before anything else (its search between two steps comes only after a
    change of sign), and at the start: so ``stop`` sees every step's ``(tau, T)`` once, in
    order, as in a loop of single steps, and never the start ``t0``. Where it first holds,
    ``fired`` keeps ``(tau, y)`` of that step; the search for the root between the two steps is
    then answered from ``fired`` alone (+1 before it, -1 at it), and ends on that step.
    """

    def __init__(self, stop, kinetic, t0: float):
        self.stop, self.kinetic, self.t0 = stop, kinetic, float(t0)
        self.fired = None
        self.terminal = [True]
        self.direction = [-1]

    def __call__(self, t, y, ev):  # CVODE's g(t, y, ev)
        ev[0] = self._value(float(t), y)

    def _value(self, t: float, y) -> float:
        if self.fired is not None:
            return 1.0 if t < self.fired[0] else -1.0
        if t <= self.t0:  # the start is no step
            return 1.0
        if self.stop(t, self.kinetic(y)):
            self.fired = (t, np.array(y, dtype=float))
            return -1.0
        return 1.0


def _single_steps(make, model, piece, sun_opts, watch, t, y, t1, is_ida, consistent, kinetic,
                  stop, fail):
    """The solver's steps from (t, y) until ``stop(tau, T)`` holds after a step (T the kinetic
    energy there) or t1; ``(t, y, (ts, ys, yps), last result)``.

    CVODE's steps run in SUNDIALS' own loop (one ``solve`` over [t, t1]) with the rule as a
    terminal root function (:class:`StepRule`): the solver evaluates it at
    the end of every step, where the rule sees exactly what a loop of single steps from Python
    saw, and the stage ends at the step where it first holds, its state exact. The steps are
    bitwise those of single steps from Python (the main job: 2657 steps either way); what is
    left of Python per step is the rule itself, stateful over the steps (a peak passed, a swing
    over a window, steps at the cap), which scikit-sundae calls as a Python function.

    IDA's steps stay single steps from Python: with a root function its steps differ from
    those without at round-off (measured on the IDA main job's lead-in: the same step times
    over 300 steps, the states 8.9e-16 apart from the second step on), enough to change a run's
    step count (the IDA main job took 2919 steps with it, 2831 without).
    """
    if is_ida:
        return _python_steps(make, model, piece, sun_opts, watch, t, y, t1, consistent, kinetic,
                             stop, fail)
    rule = StepRule(stop, kinetic, t)
    solver = make(model, piece, dict(sun_opts, eventsfn=rule, num_events=1), watch)
    r = solver.solve(np.array([t, t1]), y)
    if not r.success:
        fail(r.message, float(np.ravel(r.t)[-1]), r.status)
    ts, ys = np.array(r.t, dtype=float), np.array(r.y, dtype=float)
    if rule.fired is not None:  # the last row is the step where the rule held, as it saw it
        ts[-1], ys[-1] = rule.fired[0], rule.fired[1]
    return float(ts[-1]), ys[-1].copy(), (ts, ys, None), r


def _python_steps(make, model, piece, sun_opts, watch, t, y, t1, consistent, kinetic, stop,
                  fail):
    """IDA's single steps from Python, for :func:`_single_steps`."""
    tr, yr, ypr = [t], [y], [consistent(y, t)]
    solver = make(model, piece, sun_opts, watch)
    solver.init_step(t, y, ypr[0])
    while t < t1:
        r = solver.step(t1, method="onestep", tstop=t1)
        if not r.success:
            fail(r.message, float(np.ravel(r.t)[-1]), r.status)
        t, y = float(np.ravel(r.t)[-1]), np.asarray(r.y).reshape(-1).copy()
        tr.append(t)
        yr.append(y)
        ypr.append(np.asarray(r.yp).reshape(-1).copy())
        if stop(t, kinetic(y)):
            break
    return t, y, (np.array(tr), np.array(yr), np.array(ypr)), r
