"""Step budget of the time integration: the runaway guard per output interval, the projected
total of the whole run, and the progress hook, all run from inside the solver's callbacks."""

from __future__ import annotations

import time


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


def _watch_time(watch: _Watch, t0: float) -> float:
    """Best guess of where a callback failed: the last output time the solver passed."""
    return float(watch.t_out[max(watch.k - 1, 0)]) if watch.k > 0 else t0
