"""Sweeps: one dynamic scenario run over a grid of its keys, cell by cell, on Dask.

A sweep file (``analysis: sweep``) names a base scenario (a file, or inline) and the keys to
vary, in the key-path notation of hmdyn's error messages (``field.program[2].tau``;
``field.program[*].pstar`` sets every breakpoint). ``sweep.grid`` is a Cartesian product;
each ``sweep.zip`` group is one more axis whose keys move together. Every cell is a complete
scenario, validated like a file before anything runs, and identified by a hash of its
normalised key tree, so a rerun skips the cells it already has.

A cell is exactly ``hmdyn run`` of its scenario (:func:`hmdyn.analyses.dynamic_run.simulate`),
reduced to one row of the sweep table (:data:`COLUMNS`). Cells run as Dask tasks: on a local cluster
of one process per core by default, or on any scheduler given by address (an HPC queue through
dask-jobqueue). Worker processes live for the whole sweep, so imports and the compiled kernels
are paid once per worker, not once per cell. Only the client process writes: the table
``OUTDIR/<name>.h5`` (and its CSV) is rewritten atomically as cells finish, so an interrupt
keeps every finished cell and a crash loses at most the last second of them.

Lives here: the sweep file (:mod:`.spec`), one cell (:mod:`.cell`) and the sweep's driver and
table (this module). May import everything below it: the analyses (a cell is the dynamic
analysis's run), the scenario, the results, the solvers and the shared leaves. Must not import
the orchestrator, the API or the command line, which call it."""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..scenario import ScenarioError
from ..version import __version__
from .cell import _INT, _TEXT, COLUMNS, Cell, _failed_row, run_cell, warm_up
from .spec import Sweep, is_sweep, load_sweep, loads_sweep

__all__ = ["Sweep", "Cell", "load_sweep", "loads_sweep", "is_sweep", "run_cell", "run_sweep",
           "COLUMNS", "SweepInterrupted", "SweepOutput", "warm_up", "tightened"]

#: how long (s) a sweep tries to reach an existing scheduler
CONNECT_TIMEOUT = 10.0
#: how long (s) a sweep waits for the first worker of an existing scheduler
WORKER_WAIT = 60.0
#: at most this often (s) the table is rewritten while cells finish
WRITE_EVERY = 1.0


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM during a sweep; ``str()`` says what was kept, ``signum`` which."""

    def __init__(self, message: str, signum: int = signal.SIGINT):
        super().__init__(message)
        self.signum = int(signum)


# ---------------------------------------------------------------------------------------------
@dataclass
class SweepOutput:
    """What a sweep wrote and said."""

    h5: Path
    csv: Path
    summary: list[str]
    figures: list[Path] = field(default_factory=list)
    rows: list[dict] = field(default_factory=list)
    #: seconds: "startup" (cluster and the workers' imports and compile), "cells" (first
    #: submission to last result, table writes included), "total"
    timing: dict = field(default_factory=dict)


def _table_tree(sw: Sweep, rows: list[dict], extra: dict, static: dict,
                known: dict | None = None) -> dict:
    from ..results import io

    rows = sorted(rows, key=lambda r: r["index"])
    by_index = known or {c.index: c for c in sw.cells}  # with a threshold's refinements
    cells: dict = {"params": {}}
    for k in sw.keys:
        vals = [dict(by_index[r["index"]].overrides)[k] for r in rows]
        if vals and all(isinstance(v, str) for v in vals):
            cells["params"][k] = list(vals)
        elif any(isinstance(v, list | tuple) for v in vals):  # a turning angle_deg: as text
            cells["params"][k] = [str(v) for v in vals]
        elif vals and all(isinstance(v, bool) for v in vals):
            cells["params"][k] = np.array(vals, dtype=bool)
        elif vals and all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
            cells["params"][k] = np.array(vals, dtype=np.int64)  # as the CSV writes them
        else:
            try:
                cells["params"][k] = np.array(vals, dtype=float)
            except (TypeError, ValueError):
                cells["params"][k] = [str(v) for v in vals]
    for c in COLUMNS:
        vals = [r[c] for r in rows]
        if c in _TEXT:
            cells[c] = list(vals) if vals else np.array([], dtype="S1")
        elif c in _INT:
            cells[c] = np.array(vals, dtype=np.int64)
        else:
            cells[c] = np.array(vals, dtype=float)
    cells["scenario"] = [by_index[r["index"]].text for r in rows] or np.array([], dtype="S1")
    tree = {
        "@attrs": io.provenance(sw.text, name=sw.name, analysis="sweep", source=sw.source,
                                base_scenario=sw.base_text, n_cells=len(sw.cells),
                                n_finished=len(rows), S=sw.beam_S, **extra),
        "sweep": {"keys": list(sw.keys), "@attrs": {
            "axes": json.dumps([list(a) for a in sw.axes]),
            "map": json.dumps(sw.map), "columns": json.dumps(COLUMNS)}},
        "cells": cells,
    }
    if static:
        tree["static"] = static
    return tree


def _write_csv(path: Path, sw: Sweep, rows: list[dict], known: dict | None = None):
    import csv

    from ..results import io

    rows = sorted(rows, key=lambda r: r["index"])
    by_index = known or {c.index: c for c in sw.cells}
    with io.atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([*sw.keys, *COLUMNS])
        for r in rows:
            ov = dict(by_index[r["index"]].overrides)
            # floats as repr: the shortest text that reads back to the same double, so the
            # CSV holds exactly the table of the .h5 file (hmdyn.open(h5).table)
            w.writerow([*(ov[k] for k in sw.keys),
                        *(("" if isinstance(r[c], float) and math.isnan(r[c]) else
                           (repr(float(r[c])) if isinstance(r[c], float) else r[c]))
                          for c in COLUMNS)])


def _existing(h5: Path, sw: Sweep, pool: dict | None = None) -> list[dict]:
    """Finished rows of an earlier run of this sweep in ``h5`` (matched by cell hash); with
    ``pool`` (a threshold sweep), the rows of cells not in the grid go there by hash, for the
    bisection's replay (:meth:`hmdyn.sweep.threshold.Lines.resume`)."""
    from ..results import io

    if not h5.exists():
        return []
    from .table import table_problem

    try:
        t = io.read_tree(h5)
    except io.ResultFileError as exc:
        raise ScenarioError(f"{h5}: exists but is not readable as a sweep table ({exc}); "
                            "choose another -o or name") from None
    if t.get("@attrs", {}).get("analysis") != "sweep" or "cells" not in t:
        raise ScenarioError(f"{h5}: exists and is not a sweep table; choose another -o or name")
    why = table_problem(t)
    if why:  # checked column by column before any row is kept as finished
        raise ScenarioError(f"{h5}: a damaged sweep table: {why}; remove it (or choose another "
                            "-o or name) to run the sweep afresh")
    cells = t["cells"]
    hashes = [str(h) for h in np.atleast_1d(cells.get("hash", []))]
    mine = {c.hash: c for c in sw.cells}
    foreign = [h for h in hashes if h not in mine]
    if foreign and pool is None:
        raise ScenarioError(f"{h5}: holds a different sweep ({len(foreign)} of its "
                            f"{len(hashes)} cells are not cells of {sw.source}); choose another "
                            "-o or name, or remove the file")
    rows = []
    for j, h in enumerate(hashes):
        row = {}
        for c in COLUMNS:
            if c not in cells and c not in _INT:  # a column newer than the table's version
                row[c] = "" if c in _TEXT else math.nan  # (accuracy_target): not recorded
                continue
            v = np.atleast_1d(cells[c])[j]
            row[c] = (str(v) if c in _TEXT else int(v) if c in _INT else float(v))
        if h not in mine:  # a refinement of a threshold sweep: placed by the replay
            pool[h] = row
            continue
        row["index"] = mine[h].index  # the cell's place in this sweep's order
        rows.append(row)
    return rows


def _client(workers: int | None, scheduler: str | None, say):
    """A Dask client: of the scheduler at ``scheduler``, or of a new local cluster."""
    import dask
    from distributed import Client

    if scheduler:
        try:
            if Path(scheduler).is_file():  # a scheduler file (dask scheduler --scheduler-file)
                client = Client(scheduler_file=scheduler, timeout=CONNECT_TIMEOUT)
            else:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ScenarioError(f"--scheduler {scheduler}: cannot connect ({exc}); start one "
                                "with `dask scheduler` or drop --scheduler") from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except TimeoutError:
            client.close()
            raise ScenarioError(f"--scheduler {scheduler}: no worker joined within "
                                f"{WORKER_WAIT:g} s; start workers with `dask worker "
                                f"{scheduler}`") from None
        say(connected(client, scheduler))
        return client, None
    n = workers or os.cpu_count() or 1
    # distributed logs its own shutdown races (a heartbeat to a scheduler that has just
    # stopped) as tracebacks; what matters to a sweep reaches it through the futures
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    # a worker's statistical profiler samples the cell's stack every 10 ms and takes the GIL
    # from it each time: a sweep does not need it
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = _local_cluster(n)
    say(f"local Dask cluster: {n} worker process{'es' if n > 1 else ''}")
    return Client(cluster), cluster


def connected(client, scheduler: str) -> str:
    """What a sweep connected to: the scheduler's address, its workers and their threads (a
    worker of more than one thread shares the interpreter lock between its cells)."""
    info = client.scheduler_info()
    ws = info.get("workers", {})
    threads = sum(int(w.get("nthreads", 0)) for w in ws.values())
    hosts = {str(w.get("host", "")) for w in ws.values()}
    line = (f"scheduler {info.get('address', scheduler)}: {len(ws)} worker"
            f"{'s' if len(ws) != 1 else ''}, {threads} thread{'s' if threads != 1 else ''}"
            f" on {len(hosts)} host{'s' if len(hosts) != 1 else ''}")
    if threads > len(ws):
        line += (" (more threads than workers: cells in one worker share its interpreter "
                 "lock; start workers with --nthreads 1)")
    return line


def _local_cluster(n: int):
    """``n`` worker processes of one thread (the solver holds the GIL), logs silenced."""
    from distributed import LocalCluster

    # the scheduler's HTTP server on a free port: a dashboard already on 8787 (a notebook's
    # cluster, another sweep) must not stop or warn this one
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                        dashboard_address=":0", silence_logs=logging.CRITICAL)


def run_sweep(sw: Sweep, outdir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, say: Callable[[str], None] | None = None,
              bar: bool = True, retry_failed: bool = False,
              retry_missed: bool = False) -> SweepOutput:
    """Run every cell of ``sw`` not yet in ``outdir/<name>.h5``; write the table as cells finish.

    Parameters
    ----------
    sw : Sweep
    outdir : path
    workers : int, optional
        Worker processes of the local cluster (default: one per core).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) or a scheduler file;
        workers then come from there.
    say : callable, optional
        Receives status lines.
    bar : bool
        A progress bar over cells, with the ETA.
    retry_failed : bool
        Run again the cells an earlier run recorded as failed.
    retry_missed : bool
        Run again, tighter (:func:`tightened`), the cells whose own estimate missed their
        ``numerics.accuracy``; their rows keep the target, the setting is ``accuracy_setting``.
    """
    from ..results import io
    from ..results.outputs import ResultSet

    say = say or (lambda m: None)
    outdir = Path(outdir)
    # the folder can take the table (not a file, writable, room for a file): checked first
    with ResultSet(outdir, sw.name, members=[]):
        pass
    h5 = outdir / f"{sw.name}.h5"
    csv = outdir / f"{sw.name}.csv"
    rows, cells, lines = _plan(sw, h5, retry_failed, retry_missed, say)
    cdir = str(outdir / f"{sw.name}.cells") if sw.save_cells else None

    def saved(cs):
        return [dataclasses.replace(c, save_dir=cdir) for c in cs] if cdir else list(cs)

    cells = saved(cells)
    follow = None if lines is None else (lambda row: saved(lines.follow(row)))
    known = None if lines is None else lines.cells
    say(f"{len(sw.cells)} cells" + (" and a threshold's bisection" if lines else "")
        + f": {len(rows)} already in {h5}, {len(cells)} to run")
    t0 = time.perf_counter()
    extra: dict = {}
    static: dict = {}
    last_write = [0.0]

    def flush(force=False):
        now = time.perf_counter()
        if force or now - last_write[0] >= WRITE_EVERY:
            outdir.mkdir(parents=True, exist_ok=True)
            _write_csv(csv, sw, rows, known)
            if lines is not None:
                static["threshold"] = lines.table()
            io.write_tree(h5, _table_tree(sw, rows, extra, static, known))
            last_write[0] = time.perf_counter()

    n_run = (_run_cells(sw, cells, rows, flush, extra, workers, scheduler, say, bar, follow)
             if cells else 0)
    wall = time.perf_counter() - t0
    flush(force=True)  # every finished cell is in the table before the map's work
    try:
        _overlays(sw, rows, static, say)
        summary = _summary(sw, rows, n_run, wall, extra)
        if lines is not None:
            summary[1:1] = lines.summary()
        extra["summary"] = "\n".join(summary)  # what the run said, kept with its table
        flush(force=True)
        return _drawn(sw, SweepOutput(
            h5=h5, csv=csv, rows=sorted(rows, key=lambda r: r["index"]), summary=summary,
            timing={"startup": extra.get("startup_time", 0.0),
                    "cells": extra.get("cells_time", 0.0), "total": wall}), outdir)
    except KeyboardInterrupt as exc:  # the table is written: say so, not "unchanged"
        raise _map_interrupted(exc, h5, len(rows), len(sw.cells)) from None


def _map_interrupted(exc, h5: Path, n_rows: int, n_cells: int) -> SweepInterrupted:
    """What an interrupt after the cells leaves: the table written, the map not."""
    signum = getattr(exc, "signum", signal.SIGINT)
    return SweepInterrupted(
        f"interrupted by {signal.Signals(signum).name} while drawing the map: the table {h5} "
        f"holds {n_rows} of {n_cells} cells, the map was not written; run the same command "
        "again to draw it", signum)


def _drawn(sw: Sweep, out: SweepOutput, outdir: Path) -> SweepOutput:
    """``out`` with the sweep's map drawn from its table."""
    from ..results import plots_sweep

    out.figures = [plots_sweep.draw_sweep(out.h5, outdir / f"{sw.name}_map.png")]
    return out


def _overlays(sw: Sweep, rows, static: dict, say) -> None:
    """What ``sweep.map.overlay`` draws under the cells, from the statics and the model."""
    if sw.map.get("overlay") == "fold_locus":
        say("the static first-fold locus (statics) for the map")
        static["fold_locus"] = _fold_locus(sw, rows)
    if sw.map.get("overlay") == "snap_threshold":
        from .threshold import overlay

        say("the quasi-static limit and the linear resonance (statics, model) for the map")
        static["snap_threshold"] = overlay(sw)


def _plan(sw: Sweep, h5: Path, retry_failed: bool, retry_missed: bool = False, say=None):
    """``(rows kept from an earlier run, cells to run now, the threshold's Lines or None)``:
    the cells not in the table, the failed ones with ``retry_failed``, the missed ones,
    tightened (:func:`tightened`), with ``retry_missed``."""
    pool = {} if sw.threshold is not None else None
    rows = _existing(h5, sw, pool)
    if retry_failed:
        rows = [r for r in rows if r["status"] == "done"]
        pool = None if pool is None else {h: r for h, r in pool.items() if r["status"] == "done"}
    if retry_missed:
        rows, again = _missed_again(sw, rows, say or (lambda m: None))
    else:
        again = []
    have = {r["hash"] for r in rows}
    cells = sorted([c for c in sw.cells if c.hash not in have and c.hash not in
                    {a.hash for a in again}] + again, key=lambda c: c.index)
    if sw.threshold is None:
        return rows, cells, None
    from .threshold import Lines

    lines = Lines(sw)
    found, todo = lines.resume(rows, pool)
    if pool:  # rows the bisection never reaches: not this sweep's
        raise ScenarioError(f"{h5}: holds a different sweep ({len(pool)} of its cells are not "
                            f"cells of {sw.source}); choose another -o or name, or remove the "
                            "file")
    return rows + found, cells + todo, lines


def _missed_again(sw: Sweep, rows: list[dict], say):
    """``(rows kept, cells to run again)``: the finished cells of the sweep's grid whose own
    estimate missed their target, each at a tighter setting (:func:`tightened`); a cell that
    cannot be run tighter keeps its row and is named."""
    by_hash = {c.hash: c for c in sw.cells}
    keep, again = [], []
    for r in rows:
        tight = tightened(by_hash[r["hash"]], r) if r["hash"] in by_hash and _missed(r) else None
        if isinstance(tight, str):
            say(f"cell {r['index']}: {tight}")
        if isinstance(tight, Cell):
            again.append(tight)
        else:
            keep.append(r)
    if again:
        say(f"cells {', '.join(str(c.index) for c in again)} missed their accuracy target: "
            "running them again at a tenth of the numerics.accuracy they ran at")
    return keep, again


def _missed(r: dict) -> bool:
    """A finished cell whose own estimate missed its ``numerics.accuracy``."""
    return (r["status"] == "done" and not math.isnan(r["accuracy_target"])
            and r["accuracy_estimate"] > r["accuracy_target"])


def tightened(cell: Cell, row: dict):
    """The cell again at ``numerics.accuracy`` a tenth of what it last ran at (the next
    tighter preset of the work-precision study, hmdyn.dynamics.accuracy.PRESETS), or why it
    cannot be (a one-line text): the study validated nothing tighter."""
    import yaml

    from ..scenario import loads

    last = row.get("accuracy_setting", math.nan)
    last = row["accuracy_target"] if math.isnan(last) else last
    raw = yaml.safe_load(cell.text)
    raw.setdefault("numerics", {})["accuracy"] = last / 10.0
    text = yaml.safe_dump(raw, sort_keys=False)
    try:
        loads(text, source=cell.source, name=cell.name)
    except ScenarioError as exc:
        return f"missed its target at numerics.accuracy {last:g}, cannot run tighter: {exc}"
    return dataclasses.replace(cell, text=text, target=row["accuracy_target"])


def _run_cells(sw, cells, rows, flush, extra, workers, scheduler, say, bar, follow=None):
    """Run ``cells`` on Dask, each finished row appended to ``rows``; ``follow(row)`` (a
    threshold's bisection) gives the cells to run after a row; the number of cells run."""
    from distributed import as_completed

    from ..results.io import ResultFileError

    t_start = time.perf_counter()
    client, cluster = _client(workers, scheduler, say)
    pbar = None
    futures = []
    done_here = 0
    try:
        versions = client.run(warm_up)
        bad = {w: v for w, v in versions.items() if v != __version__}
        if bad:
            w, v = next(iter(bad.items()))
            raise ResultFileError(f"worker {w} runs hmdyn {v}, this is {__version__}: install "
                                  "the same version on every worker")
        extra["workers"] = len(versions)
        t_cells = time.perf_counter()
        extra["startup_time"] = t_cells - t_start
        if bar:
            from tqdm import tqdm

            pbar = tqdm(total=len(cells), unit="cell", dynamic_ncols=True, leave=False)
        futures = [client.submit(run_cell, c, key=f"hmdyn-cell-{c.hash}", pure=False)
                   for c in cells]
        by_key = {f.key: c for f, c in zip(futures, cells, strict=True)}
        done = as_completed(futures)
        for fut in done:
            cell = by_key[fut.key]
            if fut.status == "finished":
                row = fut.result()
            else:
                exc = fut.exception()
                row = {"index": cell.index, "hash": cell.hash, "worker": "",
                       **_failed_row(f"the worker running this cell died or failed "
                                     f"({type(exc).__name__}: {exc})")}
                row["wall_time"] = np.nan
            rows.append(row)
            done_here += 1
            for c in follow(row) if follow is not None else ():  # a bisection's next cell
                f = client.submit(run_cell, c, key=f"hmdyn-cell-{c.hash}", pure=False)
                by_key[f.key] = c
                futures.append(f)
                done.add(f)
                if pbar is not None:
                    pbar.total += 1
            if pbar is not None:
                pbar.update(1)
                nf = sum(r["status"] == "failed" for r in rows)
                if nf:
                    pbar.set_postfix_str(f"{nf} failed", refresh=False)
            flush()
        extra["cells_time"] = time.perf_counter() - t_cells
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM under the command line's handlers
        for f in futures:
            f.cancel()
        flush(force=True)
        signum = getattr(exc, "signum", signal.SIGINT)
        raise SweepInterrupted(
            f"interrupted by {signal.Signals(signum).name}: {done_here} cells finished in this "
            f"run are kept ({len(rows)} of {len(sw.cells)} in the table); run the same command "
            "again to continue", signum) from None
    finally:
        if pbar is not None:
            pbar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return done_here


def _summary(sw: Sweep, rows, n_run: int, wall: float, extra: dict) -> list[str]:
    done = [r for r in rows if r["status"] == "done"]
    failed = [r for r in rows if r["status"] == "failed"]
    lines = [f"{sw.name}: {len(sw.cells)} cells over {', '.join(sw.keys)}; "
             f"{n_run} run now in {wall:.1f} s, {len(done)} done, {len(failed)} failed"]
    snapped = [r for r in done if not math.isnan(r["snap_alpha_deg"])]
    if snapped:
        a = [r["snap_alpha_deg"] for r in snapped]
        lines.append(f"  {len(snapped)} cells snap, at alpha = {min(a):.3f} .. {max(a):.3f} deg")
        lags = [r["lag_deg"] for r in snapped if not math.isnan(r["lag_deg"])]
        if lags:
            lines.append(f"  lag behind the static fold: {min(lags):.3f} .. {max(lags):.3f} deg")
    lines += _targets(done)
    if n_run and "cells_time" in extra:
        lines.append(f"  {extra.get('workers', 0)} workers; start-up (imports, compile) "
                     f"{extra['startup_time']:.1f} s, cells {extra['cells_time']:.1f} s "
                     f"({n_run / max(extra['cells_time'], 1e-9):.2f} cells/s)")
    for r in sorted(failed, key=lambda r: r["index"])[:5]:
        lines.append(f"  cell {r['index']} failed: {r['message'][:200]}")
    if len(failed) > 5:
        lines.append(f"  ... and {len(failed) - 5} more failed cells (see /cells/message)")
    return lines


def _targets(done) -> list[str]:
    """Whether the cells met their ``numerics.accuracy`` by their own estimates (a preset is
    measured on the flagship; a cell far from it can miss its target, and says so here)."""
    checked = [r for r in done if not (math.isnan(r["accuracy_target"])
                                       or math.isnan(r["accuracy_estimate"]))]
    if not checked:
        return []
    missed = sorted((r for r in checked if not r["accuracy_estimate"] <= r["accuracy_target"]),
                    key=lambda r: r["index"])
    line = (f"  accuracy target met by {len(checked) - len(missed)} of {len(checked)} cells "
            "(their own estimates)")
    if missed:
        worst = max(missed, key=lambda r: r["accuracy_estimate"] / r["accuracy_target"])
        some = ", ".join(str(r["index"]) for r in missed[:10]) + (" ..." if len(missed) > 10
                                                                   else "")
        line += (f"; NOT met by cells {some} (worst: cell {worst['index']}, "
                 f"{worst['accuracy_estimate']:.1e} rad for {worst['accuracy_target']:g}; "
                 "/cells/accuracy_estimate): `hmdyn run SWEEP.yaml --retry-missed` runs "
                 "them again at a tenth of their numerics.accuracy")
    return [line]


def _fold_locus(sw: Sweep, rows) -> dict:
    """The static first-fold locus (Fig. 8) over the angles the snaps span."""
    from .. import statics
    from ..model.physics import Beam

    a = [r[c] for r in rows for c in ("fold_alpha_deg", "snap_alpha_deg")
         if not math.isnan(r[c])]
    lo = max(min(a) - 5.0, 1.0) if a else 30.0
    hi = min(max(a) + 5.0, 180.0) if a else 180.0
    cps = statics.fold_locus(Beam(sw.beam_S, extensible=sw.extensible),
                             np.linspace(hi, lo, 36))
    return {"alpha_deg": np.array([c.alpha_deg for c in cps]),
            "pstar": np.array([c.pstar for c in cps]),
            "@attrs": {"what": "first fold of B3 (start of the third branch), from the statics"}}
