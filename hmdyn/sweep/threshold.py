"""Threshold sweeps: along every line of a sweep's grid (one value of each of its other keys),
the smallest value of one key at which the cell snaps, by a coarse scan and then bisection.

``sweep.threshold: {key, values, tol}``: ``values`` (a list, or ``{from, to, num[, log]}``)
is the coarse scan, run for every line like any axis of the grid; the smallest value that
snaps and the largest below it that does not bracket the threshold, and the bisection halves
the bracket (one new cell at its middle, run as soon as the line's previous cell is in) until
it is at most ``tol`` wide. A cell *snaps* when it leaves its branch (``n_snaps > 0``). The
bisection takes one crossing per line for granted: a coarse value above the bracket that does
not snap is reported (``non_monotone``), since the threshold is then the smallest of several.

The refinement cells are made, validated and pre-flighted like every cell
(:func:`hmdyn.sweep.spec.cell_of`), numbered after the grid's (line by line, in bisection
order: a rerun numbers and hashes them the same, so it resumes where it stopped).
"""

from __future__ import annotations

import math

import numpy as np

from .spec import Threshold, cell_of

__all__ = ["Threshold", "Lines", "overlay"]

class Lines:
    """The bisection of every line of a threshold sweep ``sw``: what each line's cells found,
    its bracket, and the next cell to run."""

    def __init__(self, sw):
        self.sw, self.th = sw, sw.threshold
        self.n_values = len(self.th.values)
        self.n_lines = len(sw.cells) // self.n_values
        self.cells = {c.index: c for c in sw.cells}  # every cell known, refinements included
        self.found = [dict() for _ in range(self.n_lines)]  # value -> snapped (None: failed)
        self.steps = [0] * self.n_lines
        self.pending = [False] * self.n_lines

    def line(self, index: int) -> int:
        n0 = len(self.sw.cells)
        return index // self.n_values if index < n0 else (index - n0) // self.th.max_steps

    def value(self, index: int) -> float:
        return float(dict(self.cells[index].overrides)[self.th.key])

    def record(self, row: dict) -> None:
        """A finished row of one of the lines' cells."""
        k = self.line(row["index"])
        snapped = None if row["status"] != "done" else bool(row["n_snaps"] > 0)
        self.found[k][self.value(row["index"])] = snapped
        self.pending[k] = False

    def bracket(self, k: int) -> dict:
        """Line k's ``lo`` (largest value below the first that snaps, nan: none), ``hi`` (the
        smallest that snaps, nan: none), ``status`` (``bracketed``, ``above``: none snapped,
        ``below``: the smallest value snapped, ``failed``, ``running``) and ``non_monotone``."""
        f = self.found[k]
        done = all(v in f for v in self.th.values)
        vals = sorted(f)
        hi = next((v for v in vals if f[v]), math.nan)
        lo = max((v for v in vals if f[v] is False and not v > hi), default=math.nan)
        status = ("failed" if any(s is None for s in f.values()) else "running"
                  if not done or self.pending[k] else "above" if math.isnan(hi) else
                  "below" if math.isnan(lo) else "bracketed")
        above = [v for v in vals if f[v] is False and v > hi]
        return {"lo": lo, "hi": hi, "status": status, "non_monotone": bool(above)}

    def next_cell(self, k: int):
        """Line k's next cell (the bracket's middle), or None (its coarse scan still running,
        a cell pending, the bracket narrow enough, or no bracket)."""
        f = self.found[k]
        if self.pending[k] or not all(v in f for v in self.th.values):
            return None
        b = self.bracket(k)
        if math.isnan(b["lo"]) or math.isnan(b["hi"]) or any(s is None for s in f.values()):
            return None
        if b["hi"] - b["lo"] <= self.th.tol * (1 + 1e-9) or self.steps[k] >= self.th.max_steps:
            return None
        mid = 0.5 * (b["lo"] + b["hi"])
        first = self.cells[k * self.n_values]
        over = [(key, v) for key, v in first.overrides if key != self.th.key]
        index = len(self.sw.cells) + k * self.th.max_steps + self.steps[k]
        cell = cell_of(self.sw, index, [*over, (self.th.key, mid)])
        self.cells[index] = cell
        self.steps[k] += 1
        self.pending[k] = True
        return cell

    def follow(self, row: dict) -> list:
        """The cells to run after ``row`` finished (its line's next, if any)."""
        self.record(row)
        nxt = self.next_cell(self.line(row["index"]))
        return [nxt] if nxt is not None else []

    def resume(self, rows: list, pool: dict) -> tuple[list, list]:
        """Replay the bisection over the rows an earlier run left (``rows``: the grid's cells;
        ``pool``: hash -> row of its refinement cells, consumed): ``(the refinement rows found,
        the cells to run now)``."""
        for r in rows:
            self.record(r)
        found, todo = [], []
        for k in range(self.n_lines):
            while (cell := self.next_cell(k)) is not None:
                row = pool.pop(cell.hash, None)
                if row is None:
                    todo.append(cell)
                    break
                row["index"] = cell.index
                found.append(row)
                self.record(row)
        return found, todo

    def table(self) -> dict:
        """``/threshold``: per line the grid's values (``params/<key>``), ``lo``, ``hi``,
        ``threshold`` (the bracket's middle), ``status``, ``non_monotone``, ``cells``."""
        b = [self.bracket(k) for k in range(self.n_lines)]
        params = {}
        for key, _ in self.cells[0].overrides:
            if key != self.th.key:
                params[key] = np.array([float(dict(self.cells[k * self.n_values].overrides)[key])
                                        for k in range(self.n_lines)])
        lo, hi = np.array([x["lo"] for x in b]), np.array([x["hi"] for x in b])
        return {"params": params, "lo": lo, "hi": hi, "threshold": 0.5 * (lo + hi),
                "status": [x["status"] for x in b],
                "non_monotone": np.array([x["non_monotone"] for x in b], dtype=bool),
                "cells": np.array([len(f) for f in self.found], dtype=np.int64),
                "@attrs": {"key": self.th.key, "tol": self.th.tol,
                           "what": "smallest value of key at which the cell snaps "
                                   "(n_snaps > 0): between lo (does not) and hi (does)"}}

    def summary(self) -> list[str]:
        """Lines of the sweep's summary: the thresholds found, line by line."""
        t = self.table()
        out = [f"  threshold of {self.th.key} (bisected to {self.th.tol:g}):"]
        names = list(t["params"])
        for k in range(self.n_lines):
            at = ", ".join(f"{n} = {t['params'][n][k]:g}" for n in names)
            st, lo, hi = t["status"][k], t["lo"][k], t["hi"][k]
            val = {"bracketed": f"{lo:.6g} .. {hi:.6g}", "above": f"> {lo:.6g} (none snapped)",
                   "below": f"<= {hi:.6g} (the smallest value snapped)"}.get(st, st)
            out.append(f"    {at}: {val}" + (" (a larger value does not snap: not monotone)"
                                             if t["non_monotone"][k] else ""))
        return out


def overlay(sw) -> dict:
    """``/static/snap_threshold``: the quasi-static limit and the linear resonance of the base
    scene, from the statics and the model (not from any run): the distance from the mean
    field to the fold of the starting branch, in the threshold key's units (an angle or a P*
    amplitude), and the undamped first natural frequency of that branch at the mean field
    (the second variation against the mass operator, in the x key's units)."""
    from .. import statics
    from ..analyses.dynamic_run import build, initial_state
    from ..scenario import loads

    sc = loads(sw.base_text, source=sw.source, name=f"{sw.name}-base")
    model, prog, _, N = build(sc)
    a0, p0 = prog.points[0][1], prog.points[0][2]
    th0, _, _ = initial_state(sc, N, prog)
    by_angle = sw.threshold.key.endswith("alpha_deg")
    reach = 4.0 * max(sw.threshold.values)
    folds = []
    for sign in (-1.0, 1.0):
        end = ((0.0, a0, p0), (1.0, a0 + sign * reach, p0)) if by_angle else (
            (0.0, a0, p0), (1.0, a0, max(p0 + sign * reach, 0.0)))
        tr = statics.track_program(sc.beam, N, end, th0)
        if tr.fold is not None:
            folds.append(tr.fold)
    d = [abs(f["alpha_deg"] - a0) if by_angle else abs(f["pstar"] - p0) for f in folds]
    w1 = float(model.frequencies(model.grid.interior(th0), sc.beam.P(p0), math.radians(a0))[0])
    f1 = w1 / (2.0 * math.pi)
    if sw.map.get("x", "").endswith("frequency_hz"):
        f1 /= sc.physical.time_scale
    near = folds[int(np.argmin(d))] if d else None
    return {"@attrs": {"mean_alpha_deg": a0, "mean_pstar": p0,
                       "branch": sc.initial.branch or "",
                       "quasi_static": min(d) if d else math.nan,
                       "fold_alpha_deg": near["alpha_deg"] if near else math.nan,
                       "fold_pstar": near["pstar"] if near else math.nan,
                       "resonance": f1, "omega1": w1,
                       "what": "quasi_static: distance from the mean field to the fold of the "
                               "starting branch (statics); resonance: its undamped first natural"
                               " frequency at the mean field (second variation and mass "
                               "operator), in the x key's units"}}
