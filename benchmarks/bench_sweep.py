"""Speed of sweeps at scale, measured in one run: per-cell overhead and the 2-worker speed-up.

    python benchmarks/bench_sweep.py [--ramp 250] [--cells 14]

Takes the cells of the flagship sweep (scenarios/snap_locus.yaml) with one ramp duration
(default the 250-tau ramp: 14 cells over P*), then

1. runs each cell in this process, one after the other (after a warm-up): the cost of a cell
   with no Dask at all;
2. runs them as a sweep on a local cluster of one worker process, then of two, each into a
   fresh folder.

It prints the start-up (cluster, imports, compile) apart from the cells' phase, the overhead
per cell of the one-worker sweep against the in-process cells (dispatch, result transfer and
table writes; target <= 20 %), the speed-up of two workers over one (target >= 1.7x on two
cores), cells per second, and what 10 000 cells would take on N cores, and the CPU time of a cell in
this process (which a shared machine's load does not inflate). Run it on an otherwise idle
machine: the ratios are only as good as the cores are free.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

from hmdyn.sweep import load_sweep, run_cell, run_sweep, warm_up  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


class _cpu_parts:
    """CPU time (time.process_time) of the stages of the cells run in this process: the CVODE
    solves (the run and the estimate's rerun, their callbacks included), the initial state,
    the events."""

    def __init__(self):
        import sksundae

        from hmdyn.analyses import dynamic_run

        self.t: dict[str, float] = {}
        self._orig = [(sksundae.cvode.CVODE, "solve", "CVODE solves"),
                      (dynamic_run, "initial_state", "initial state"),
                      (dynamic_run, "identify_events", "events")]
        self._orig = [(o, name, key, getattr(o, name)) for o, name, key in self._orig]
        for o, name, key, f in self._orig:
            setattr(o, name, self._timed(f, key))

    def _timed(self, f, key):
        def wrapped(*a, **k):
            c0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                self.t[key] = self.t.get(key, 0.0) + time.process_time() - c0
        return wrapped

    def restore(self):
        for o, name, _, f in self._orig:
            setattr(o, name, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ramp", type=float, default=250.0,
                    help="ramp duration of the cells to take, field.program[1].tau (250, 1000 "
                         "or 4000)")
    ap.add_argument("--cells", type=int, default=14, help="at most this many cells")
    args = ap.parse_args()
    sw = load_sweep(ROOT / "scenarios" / "snap_locus.yaml")
    cells = [c for c in sw.cells if dict(c.overrides)["field.program[1].tau"] == args.ramp]
    cells = cells[: args.cells]
    sub = replace(sw, cells=tuple(cells), name="bench_sweep")
    n = len(cells)
    print(f"{n} cells of snap_locus.yaml (ramp to tau = {args.ramp:g}), {os.cpu_count()} cores")

    warm_up()
    parts = _cpu_parts()
    t0, c0 = time.perf_counter(), time.process_time()
    serial = [run_cell(c) for c in cells]
    t_serial = time.perf_counter() - t0
    per_cell = t_serial / n
    cpu = (time.process_time() - c0) / n  # what a shared machine's load does not inflate
    parts.restore()
    assert all(r["status"] == "done" for r in serial), [r["message"] for r in serial]
    print(f"in-process, one after the other: {t_serial:.2f} s ({per_cell:.3f} s per cell; "
          f"{cpu:.3f} s of CPU per cell, {1.0 / cpu:.2f} cells/s per core if it were idle)")
    print("  CPU per cell: " + ", ".join(f"{k} {v / n:.3f} s" for k, v in parts.t.items())
          + f", the rest {cpu - sum(parts.t.values()) / n:.3f} s")

    runs = {}
    for w in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            out = run_sweep(sub, Path(d), workers=w, bar=False)
        assert all(r["status"] == "done" for r in out.rows)
        same = all(a["snap_alpha_deg"] == b["snap_alpha_deg"] and a["n_steps"] == b["n_steps"]
                   for a, b in zip(serial, out.rows, strict=True))
        runs[w] = dict(out.timing, worker_cells=sum(r["wall_time"] for r in out.rows))
        print(f"sweep, {w} worker{'s' if w > 1 else ' '}: start-up {out.timing['startup']:.2f} s,"
              f" cells {out.timing['cells']:.2f} s ({n / out.timing['cells']:.2f} cells/s); "
              f"every cell equals its in-process run: {same}")
    overhead = (runs[1]["cells"] - t_serial) / t_serial
    dispatch = (runs[1]["cells"] - runs[1]["worker_cells"]) / n
    inside = (runs[1]["worker_cells"] - t_serial) / n
    speedup = runs[1]["cells"] / runs[2]["cells"]
    print(f"overhead per cell (1 worker vs in-process): {overhead * 100:+.1f} % "
          f"of a cell ({(runs[1]['cells'] - t_serial) / n * 1e3:+.0f} ms; target <= 20 %):")
    print(f"  dispatch, transfer and table writes {dispatch * 1e3:.1f} ms per cell; the cell "
          f"itself running inside a worker process {inside * 1e3:+.0f} ms")
    print(f"speed-up of 2 workers over 1: {speedup:.2f}x (target >= 1.7x)")
    rate = n / runs[2]["cells"] / 2  # cells per second per core
    for cores in (2, 8, 64, 512):
        hours = 10_000 / (rate * cores) / 3600
        print(f"  10 000 such cells on {cores:>3} cores: about {hours:.2f} h "
              f"(at {rate:.2f} cells/s per core, if they scale as 1 -> 2 did)")


if __name__ == "__main__":
    main()
