"""Sweeps: one dynamic scenario run over a grid of its keys, cell by cell, on Dask.

A sweep file (``analysis: sweep``) names a base scenario (a file, or inline) and the keys to
vary, in the key-path notation of hmdyn's error messages (``field.program[2].tau``;
``field.program[*].pstar`` sets every breakpoint). ``sweep.grid`` is a Cartesian product;
each ``sweep.zip`` group is one more axis whose keys move together. Every cell is a complete
scenario, validated like a file before anything runs, and identified by a hash of its
normalised key tree, so a rerun skips the cells it already has.

A cell is exactly ``hmdyn run`` of its scenario (:func:`hmdyn.dynamics.simulate`), reduced to
one row of the sweep table (:data:`COLUMNS`). Cells run as Dask tasks: on a local cluster of
one process per core by default, or on any scheduler given by address (an HPC queue through
dask-jobqueue). Worker processes live for the whole sweep, so imports and the compiled kernels
are paid once per worker, not once per cell. Only the client process writes: the table
``OUTDIR/<name>.h5`` (and its CSV) is rewritten atomically as cells finish, so an interrupt
keeps every finished cell and a crash loses at most the last second of them.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import os
import signal
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from . import __version__, keypath
from .keypath import fail, parse_yaml, short
from .preflight import preflight
from .scenario import ScenarioError, _closest, loads, read_text

__all__ = ["Sweep", "Cell", "load_sweep", "loads_sweep", "is_sweep", "run_cell", "run_sweep",
           "COLUMNS", "SweepInterrupted", "warm_up"]

#: the per-cell columns of /cells (besides /cells/params/<key.path>), with their meaning
COLUMNS = {
    "index": "cell number in the sweep's order (grid axes first, the last fastest)",
    "hash": "hash of the cell's normalised scenario (what a rerun recognises)",
    "status": "done | failed",
    "message": "why the cell failed (empty when done)",
    "snap_alpha_deg": "field angle at the first snap, deg (NaN: no snap)",
    "snap_pstar": "P* at the first snap",
    "snap_tau": "tau of the first snap",
    "snap_alpha_err_deg": "uncertainty of the snap angle: its change when the cell is rerun at "
                          "rtol / 10, deg (NaN: no estimate)",
    "fold_alpha_deg": "field angle of the static fold of the branch left, along the program",
    "lag_deg": "how far the snap lags behind that static fold, deg of alpha (NaN: no fold)",
    "lag_tau": "the same lag in tau",
    "n_snaps": "number of branch-to-branch snaps",
    "branch_from": "branch left at the first snap",
    "branch_to": "branch reached at the first snap",
    "final_branch": "static branch the run ends on",
    "settle_tau": "tau from which theta_L stays on the final branch (NaN: not settled)",
    "error_estimate": "a-posteriori error of theta_L, rad (/solver error_estimate)",
    "accuracy_estimate": "the accuracy measure of the estimate, rad",
    "n_steps": "solver steps",
    "solve_time": "seconds in the integrator (first run)",
    "wall_time": "seconds of the whole cell on its worker",
    "worker": "host:pid of the process that ran the cell",
}
_TEXT = ("hash", "status", "message", "branch_from", "branch_to", "final_branch", "worker")
_INT = ("index", "n_snaps", "n_steps")

_TOP = ("schema", "analysis", "name", "description", "base", "sweep")
_SWEEP_KEYS = ("grid", "zip", "save_cells", "figures", "map")
_MAP_KEYS = ("x", "lines", "y", "value", "kind", "overlay", "legend")
#: the longest a sweep may be; far above what a cluster runs in a day, it catches a typo in num
MAX_CELLS = 1_000_000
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


@dataclass(frozen=True)
class Cell:
    """One cell: its scenario text and where it came from. Small and picklable."""

    index: int
    overrides: tuple  # ((key path, value), ...)
    text: str
    source: str
    name: str
    base_dir: str
    hash: str
    save_dir: str | None = None
    figures: bool = False

    def describe(self) -> str:
        return ", ".join(f"{k} = {short(v)}" for k, v in self.overrides)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its cells and how to run, store and draw them."""

    name: str
    text: str
    source: str
    base_text: str
    keys: tuple  # swept key paths, in table order
    axes: tuple  # ((key, ...), ...): the Cartesian axes, zip groups as one axis each
    cells: tuple  # Cell, ...
    save_cells: bool = False
    figures: bool = False
    map: dict = field(default_factory=dict)
    beam_S: float = 0.0
    extensible: bool = True


# ---------------------------------------------------------------------------------------------
def _read(path: Path, what: str) -> str:
    try:
        return read_text(path)
    except ScenarioError as exc:
        raise ScenarioError(f"{exc}{what}") from None


def is_sweep(path: str | Path) -> bool:
    """True when the file at ``path`` is a scenario document with ``analysis: sweep`` (read
    with the same bounds as a scenario; anything unreadable is left to the scenario reader,
    which says why)."""
    try:
        raw = parse_yaml(read_text(path), str(path))
    except ScenarioError:
        return False
    return isinstance(raw, dict) and raw.get("analysis") == "sweep"


def _values(source: str, where: str, v) -> list:
    """A list of values, or {from, to, num[, log]} -> the list."""
    if isinstance(v, list):
        if not v:
            fail(source, where, "an empty list (give at least one value)")
        if len(v) > MAX_CELLS:
            fail(source, where, f"{len(v)} values (allowed: at most {MAX_CELLS})")
        return list(v)
    if isinstance(v, dict):
        bad = sorted(set(v) - {"from", "to", "num", "log"})
        if bad or not {"from", "to", "num"} <= set(v):
            hint = _closest(bad[0], ["from", "to", "num", "log"]) if bad else ""
            fail(source, where, f"{short(v)} is not a list or {{from, to, num, log}}{hint}")
        for k in ("from", "to"):
            x = v[k]
            if not (isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)):
                fail(source, f"{where}.{k}", f"{short(x)} is not a finite number")
        n = v["num"]
        if not (isinstance(n, int) and not isinstance(n, bool)) or not 1 <= n <= MAX_CELLS:
            fail(source, f"{where}.num", f"{short(n)} is not allowed (allowed: an integer "
                 f"in [1, {MAX_CELLS}])")
        log = v.get("log", False)
        if not isinstance(log, bool):
            fail(source, f"{where}.log", f"{short(log)} is not allowed (allowed: true, false)")
        a, b = float(v["from"]), float(v["to"])
        if log:
            if not (a > 0 and b > 0):
                fail(source, where, f"log spacing needs from and to > 0 (got {a:g}, {b:g})")
            vals = np.geomspace(a, b, n) if n > 1 else np.array([a])
        else:
            vals = np.linspace(a, b, n) if n > 1 else np.array([a])
        return [float(x) for x in vals]
    fail(source, where, f"{short(v)} is not a list or {{from, to, num, log}}")


def _canonical(raw: dict) -> str:
    """The cell's identity: its key tree without name and description, keys sorted."""
    core = {k: v for k, v in raw.items() if k not in ("name", "description")}
    return json.dumps(core, sort_keys=True, default=str, separators=(",", ":"))


def loads_sweep(text: str, source: str = "<string>", name: str | None = None) -> Sweep:
    """Validate a sweep document and every one of its cells (nothing runs)."""
    raw = parse_yaml(text, source)
    if not isinstance(raw, dict):
        fail(source, "(top level)", "a sweep must be a mapping of keys")
    for k in raw:
        if k not in _TOP:
            fail(source, str(k), f"unknown key{_closest(k, _TOP)} (allowed: {', '.join(_TOP)})")
    if raw.get("analysis") != "sweep":
        fail(source, "analysis", f"{short(raw.get('analysis'))} is not 'sweep'")
    if raw.get("schema", 1) != 1:
        fail(source, "schema", f"{short(raw.get('schema'))} is not allowed (allowed: 1)")
    nm = raw.get("name") or name or Path(source).stem
    if not isinstance(nm, str):
        fail(source, "name", f"{short(nm)} must be a non-empty string")
    from .outputs import name_problem

    bad = name_problem(nm)
    if bad:  # the table's file names are built from it: one plain file name only
        fail(source, "name", bad)
    base = raw.get("base")
    base_dir = Path(source).resolve().parent
    if isinstance(base, str):
        bpath = (base_dir / base) if not Path(base).is_absolute() else Path(base)
        base_text = _read(bpath, f" (the base of {source})")
        base_source = str(bpath)
        base_raw = parse_yaml(base_text, base_source)
        base_dir = bpath.resolve().parent
    elif isinstance(base, dict):
        base_raw = copy.deepcopy(base)
        base_raw.setdefault("analysis", "dynamics")
        base_text = yaml.safe_dump(base_raw, sort_keys=False)
        base_source = f"{source}: base"
    else:
        fail(source, "base", f"{short(base)} must be a scenario file name or an inline "
             "scenario mapping")
    if not isinstance(base_raw, dict):
        fail(base_source, "(top level)", "a scenario must be a mapping of keys")
    if base_raw.get("analysis") != "dynamics":
        fail(base_source, "analysis", f"{short(base_raw.get('analysis'))}: a sweep runs "
             "dynamic scenarios (allowed: dynamics)")
    # the base alone must be a valid scenario: its mistakes are named once, not per cell
    base_sc = loads(base_text, source=base_source, name=f"{nm}-base")

    spec = raw.get("sweep")
    if not isinstance(spec, dict):
        fail(source, "sweep", f"{short(spec)} must be a mapping with grid and/or zip")
    for k in spec:
        if k not in _SWEEP_KEYS:
            fail(source, f"sweep.{k}", f"unknown key{_closest(k, _SWEEP_KEYS)} "
                 f"(allowed: {', '.join(_SWEEP_KEYS)})")
    axes: list[list[tuple[str, list]]] = []
    grid = spec.get("grid") or {}
    if not isinstance(grid, dict):
        fail(source, "sweep.grid", f"{short(grid)} must be a mapping KEY.PATH: VALUES")
    for key, vals in grid.items():
        axes.append([(key, _values(source, f"sweep.grid.{key}", vals))])
    zips = spec.get("zip") or []
    zips = [zips] if isinstance(zips, dict) else zips
    if not isinstance(zips, list):
        fail(source, "sweep.zip", f"{short(zips)} must be a mapping (or a list of mappings) "
             "KEY.PATH: VALUES of equal lengths")
    for g, group in enumerate(zips):
        where = f"sweep.zip[{g}]" if len(zips) > 1 else "sweep.zip"
        if not isinstance(group, dict) or not group:
            fail(source, where, f"{short(group)} must be a mapping KEY.PATH: VALUES")
        ax = [(key, _values(source, f"{where}.{key}", vals)) for key, vals in group.items()]
        lens = {len(v) for _, v in ax}
        if len(lens) > 1:
            fail(source, where, "the lists of a zip group must have equal lengths (got "
                 + ", ".join(f"{k}: {len(v)}" for k, v in ax) + ")")
        axes.append(ax)
    if not axes:
        fail(source, "sweep", "give grid and/or zip (the keys to vary)")
    keys = [k for ax in axes for k, _ in ax]
    seen = set()
    for k in keys:
        if k in seen:
            fail(source, "sweep", f"{k} is swept twice")
        seen.add(k)
    segs = {k: keypath.parse(source, f"sweep: {k}", k) for k in keys}
    n_cells = math.prod(len(ax[0][1]) for ax in axes)
    if n_cells > MAX_CELLS:
        fail(source, "sweep", f"{n_cells} cells (allowed: at most {MAX_CELLS})")

    save_cells = spec.get("save_cells", False)
    figures = spec.get("figures", False)
    for k, v in (("save_cells", save_cells), ("figures", figures)):
        if not isinstance(v, bool):
            fail(source, f"sweep.{k}", f"{short(v)} is not allowed (allowed: true, false)")
    if figures and not save_cells:
        fail(source, "sweep.figures", "true needs sweep.save_cells: true (figures are drawn "
             "from each cell's result file)")
    numeric = [k for ax in axes for k, vals in ax
               if all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals)]
    mp = _map_spec(source, spec.get("map"), keys, numeric)

    cells = []
    save_dir = None  # filled in by run_sweep (it knows the output folder)
    for index, combo in enumerate(_product([len(ax[0][1]) for ax in axes])):
        over = []
        for ax, j in zip(axes, combo, strict=True):
            over.extend((k, vals[j]) for k, vals in ax)
        craw = copy.deepcopy(base_raw)
        craw.pop("name", None)
        desc = ", ".join(f"{k} = {short(v)}" for k, v in over)
        csrc = f"{source}: cell {index} ({desc})"
        for k, v in over:
            keypath.assign(craw, segs[k], v, k, csrc)
        ctext = yaml.safe_dump(craw, sort_keys=False)
        cname = f"{nm}-{index:0{len(str(n_cells - 1))}d}"
        # every cell valid, and within the limits, before anything runs: the checks hmdyn check
        # and hmdyn run make of a file
        sc = dataclasses.replace(loads(ctext, source=csrc, name=cname), base_dir=str(base_dir))
        preflight(sc)
        digest = hashlib.sha256(_canonical(craw).encode()).hexdigest()[:16]
        cells.append(Cell(index=index, overrides=tuple(over), text=ctext, source=csrc,
                          name=cname, base_dir=str(base_dir), hash=digest, save_dir=save_dir,
                          figures=figures))
    dup = len({c.hash for c in cells}) < len(cells)
    if dup:
        fail(source, "sweep", "two cells have the same scenario (a value is repeated)")
    return Sweep(name=nm, text=text, source=source, base_text=base_text, keys=tuple(keys),
                 axes=tuple(tuple(k for k, _ in ax) for ax in axes), cells=tuple(cells),
                 save_cells=save_cells, figures=figures, map=mp, beam_S=base_sc.beam.S,
                 extensible=base_sc.beam.extensible)


def _product(sizes):
    """Index tuples of a Cartesian product, the last axis fastest."""
    idx = [0] * len(sizes)
    total = math.prod(sizes)
    for _ in range(total):
        yield tuple(idx)
        for a in reversed(range(len(sizes))):
            idx[a] += 1
            if idx[a] < sizes[a]:
                break
            idx[a] = 0


def _map_spec(source, mp, keys, numeric) -> dict:
    """sweep.map: which output to draw over which swept keys (defaults from the keys)."""
    mp = {} if mp is None else mp
    if not isinstance(mp, dict):
        fail(source, "sweep.map", f"{short(mp)} must be a mapping ({', '.join(_MAP_KEYS)})")
    for k in mp:
        if k not in _MAP_KEYS:
            fail(source, f"sweep.map.{k}", f"unknown key{_closest(k, _MAP_KEYS)} "
                 f"(allowed: {', '.join(_MAP_KEYS)})")
    out = {"x": mp.get("x", (numeric or keys)[0]), "value": mp.get("value", "snap_alpha_deg"),
           "kind": mp.get("kind", "lines"), "overlay": mp.get("overlay", "none")}
    second = mp.get("lines", mp.get("y"))
    if "lines" in mp and "y" in mp:
        fail(source, "sweep.map", "give lines (one curve per value) or y (a heat map), not both")
    if second is None and len(keys) > 1:
        second = next(k for k in keys if k != out["x"])
    out["second"] = second
    if "y" in mp:
        out["kind"] = "heat"
    for k in ("x", "second"):
        if out[k] is not None and out[k] not in keys:
            fail(source, f"sweep.map.{'x' if k == 'x' else ('y' if 'y' in mp else 'lines')}",
                 f"{short(out[k])} is not a swept key (allowed: {', '.join(keys)})")
    numeric = [c for c in COLUMNS if c not in _TEXT + ("index",)]
    values = out["value"] if isinstance(out["value"], list) else [out["value"]]
    if not values or len(values) > 4:
        fail(source, "sweep.map.value", f"{short(out['value'])}: give one column or a list of "
             "up to 4 (one panel each)")
    for v in values:
        if v not in numeric:
            fail(source, "sweep.map.value", f"{short(v)} is not allowed{_closest(v, numeric)} "
                 f"(allowed: {', '.join(numeric)})")
    out["value"] = values
    legend = mp.get("legend", "{key} = {value:g}")
    if not isinstance(legend, str):
        fail(source, "sweep.map.legend", f"{short(legend)} must be a text with {{value}}")
    try:
        legend.format(key="k", value=1.0)
    except (KeyError, IndexError, ValueError) as exc:
        fail(source, "sweep.map.legend", f"{short(legend)} is not a format with {{key}} and "
             f"{{value}} ({exc})")
    out["legend"] = legend
    if out["kind"] not in ("lines", "heat"):
        fail(source, "sweep.map.kind", f"{short(out['kind'])} is not allowed (allowed: lines, "
             "heat)")
    if out["overlay"] not in ("none", "fold_locus"):
        fail(source, "sweep.map.overlay", f"{short(out['overlay'])} is not allowed (allowed: "
             "none, fold_locus)")
    return out


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file and all its cells."""
    p = Path(path)
    return loads_sweep(_read(p, ""), source=str(p))


# ---------------------------------------------------------------------------------------------
def _record(sim, sc) -> dict:
    """The table row of a finished simulation."""
    r = sim.result
    row = {c: np.nan for c in COLUMNS if c not in _TEXT + _INT}
    row.update({"n_snaps": len(sim.snaps), "branch_from": "", "branch_to": "",
                "final_branch": sim.final_static["branch"] if sim.final_static else "",
                "n_steps": int(r.n_steps), "solve_time": float(r.wall_time),
                "error_estimate": float(sim.error_estimate),
                "accuracy_estimate": float(sim.estimates.get("accuracy", np.nan)),
                "snap_alpha_err_deg": float(sim.estimates.get("onset_alpha_deg", np.nan)),
                "settle_tau": float(sim.settle["tau"]) if sim.settle else np.nan})
    if sim.snaps:
        s = sim.snaps[0]
        row.update({"snap_alpha_deg": s["alpha_deg"], "snap_pstar": s["pstar"],
                    "snap_tau": s["tau"], "branch_from": s["branch_from"],
                    "branch_to": s["branch_to"]})
        tr = sim.tracks.get(s["branch_from"])
        if tr is not None and tr.fold is not None:
            f = tr.fold
            late = np.sign(s["tau"] - f["tau"])
            row.update({"fold_alpha_deg": f["alpha_deg"], "lag_tau": s["tau"] - f["tau"],
                        "lag_deg": float(late * abs(s["alpha_deg"] - f["alpha_deg"]))})
    return row


def _user_errors():
    from .continuation import ContinuationError
    from .integrate import IntegrationError
    from .io import ResultFileError

    return (ScenarioError, ContinuationError, IntegrationError, ResultFileError)


def run_cell(cell: Cell) -> dict:
    """Run one cell exactly as ``hmdyn run`` runs its scenario; its table row.

    A cell that fails (a solver failure, an initial branch that does not exist there, ...)
    returns a row with status "failed" and the message; it does not raise, so the sweep goes
    on and the scheduler's retries stay for workers that die.
    """
    from . import dynamics

    t0 = time.perf_counter()
    row = {"index": cell.index, "hash": cell.hash, "status": "done", "message": "",
           "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        sc = dataclasses.replace(loads(cell.text, source=cell.source, name=cell.name),
                                 base_dir=cell.base_dir)
        if cell.save_dir is not None:
            sim = _run_and_save(sc, cell)
        else:
            sim = dynamics.simulate(sc)
        row.update(_record(sim, sc))
    except _user_errors() as exc:
        row.update(_failed_row(str(exc)))
    except Exception as exc:  # noqa: BLE001 - recorded in the table, the sweep goes on
        row.update(_failed_row(f"internal error ({type(exc).__name__}: {exc}); please report"))
    row["wall_time"] = time.perf_counter() - t0
    return row


def _failed_row(message: str) -> dict:
    row = {c: np.nan for c in COLUMNS if c not in _TEXT + _INT}
    msg = " ".join(message.split())
    row.update({"status": "failed", "message": msg[:500], "n_snaps": 0, "n_steps": 0,
                "branch_from": "", "branch_to": "", "final_branch": ""})
    return row


def _run_and_save(sc, cell: Cell):
    """Simulate and write the cell's own result file (and figures), as ``hmdyn run`` would."""
    from . import dynamics, io

    sim = dynamics.simulate(sc)
    h5 = io.write_tree(Path(cell.save_dir) / f"{sc.name}.h5", dynamics._tree(sim, sc))
    if cell.figures:
        from . import plots

        plots.draw_dynamic(h5, cell.save_dir, sc.name, sc.get("output.plots"),
                           dpi=sc.get("output.dpi", 150))
        gif = sc.data["output"]["gif"]
        if gif["enabled"]:
            from .animate import animate

            animate(h5, Path(cell.save_dir) / f"{sc.name}.gif", frames=gif["frames"],
                    fps=gif["fps"], dpi=gif["dpi"], warp=gif["warp"], inset=gif["inset"])
    return sim


def warm_up() -> str:
    """Import and compile everything a cell needs, once per worker process."""
    from . import dynamics  # noqa: F401 - the import is the point
    from .kernels import residual_inertial, rhs_inertial  # noqa: F401

    text = ("schema: 1\nanalysis: dynamics\nbeam: {slenderness: 20.5}\n"
            "field: {program: [{tau: 0, alpha_deg: 90, pstar: 0.001}, "
            "{tau: 1, alpha_deg: 90, pstar: 0.001}]}\n"
            "initial: {imperfection: 0.01}\nnumerics: {N: 8, error_estimate: false}\n")
    for integrator in ("cvode", "ida"):
        dynamics.simulate(loads(text.replace("N: 8", f"N: 8, integrator: {integrator}"),
                                source="<warm-up>"))
    return __version__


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


def _table_tree(sw: Sweep, rows: list[dict], extra: dict, static: dict) -> dict:
    from . import io

    rows = sorted(rows, key=lambda r: r["index"])
    by_index = {c.index: c for c in sw.cells}
    cells: dict = {"params": {}}
    for k in sw.keys:
        vals = [dict(by_index[r["index"]].overrides)[k] for r in rows]
        if vals and all(isinstance(v, str) for v in vals):
            cells["params"][k] = list(vals)
        elif vals and all(isinstance(v, bool) for v in vals):
            cells["params"][k] = np.array(vals, dtype=bool)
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


def _write_csv(path: Path, sw: Sweep, rows: list[dict]):
    import csv

    from . import io

    rows = sorted(rows, key=lambda r: r["index"])
    by_index = {c.index: c for c in sw.cells}
    with io.atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([*sw.keys, *COLUMNS])
        for r in rows:
            ov = dict(by_index[r["index"]].overrides)
            w.writerow([*(ov[k] for k in sw.keys),
                        *(("" if isinstance(r[c], float) and math.isnan(r[c]) else
                           (f"{r[c]:.12g}" if isinstance(r[c], float) else r[c]))
                          for c in COLUMNS)])


def _existing(h5: Path, sw: Sweep) -> list[dict]:
    """Finished rows of an earlier run of this sweep in ``h5`` (matched by cell hash)."""
    from . import io

    if not h5.exists():
        return []
    try:
        t = io.read_tree(h5)
    except io.ResultFileError as exc:
        raise ScenarioError(f"{h5}: exists but is not readable as a sweep table ({exc}); "
                            "choose another -o or name") from None
    if t.get("@attrs", {}).get("analysis") != "sweep" or "cells" not in t:
        raise ScenarioError(f"{h5}: exists and is not a sweep table; choose another -o or name")
    cells = t["cells"]
    hashes = [str(h) for h in np.atleast_1d(cells.get("hash", []))]
    mine = {c.hash: c for c in sw.cells}
    foreign = [h for h in hashes if h not in mine]
    if foreign:
        raise ScenarioError(f"{h5}: holds a different sweep ({len(foreign)} of its "
                            f"{len(hashes)} cells are not cells of {sw.source}); choose another "
                            "-o or name, or remove the file")
    rows = []
    for j, h in enumerate(hashes):
        row = {}
        for c in COLUMNS:
            v = np.atleast_1d(cells[c])[j]
            row[c] = (str(v) if c in _TEXT else int(v) if c in _INT else float(v))
        row["index"] = mine[h].index  # the cell's place in this sweep's order
        rows.append(row)
    return rows


def _client(workers: int | None, scheduler: str | None, say):
    """A Dask client: of the scheduler at ``scheduler``, or of a new local cluster."""
    import logging

    from distributed import Client, LocalCluster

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
        return client, None
    n = workers or os.cpu_count() or 1
    # distributed logs its own shutdown races (a heartbeat to a scheduler that has just
    # stopped) as tracebacks; what matters to a sweep reaches it through the futures
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.CRITICAL)
    say(f"local Dask cluster: {n} worker process{'es' if n > 1 else ''}")
    return Client(cluster), cluster


def run_sweep(sw: Sweep, outdir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, say: Callable[[str], None] | None = None,
              bar: bool = True, retry_failed: bool = False) -> SweepOutput:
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
    """
    from . import io
    from .outputs import ResultSet

    say = say or (lambda m: None)
    outdir = Path(outdir)
    # the folder can take the table (not a file, writable, room for a file): checked first
    with ResultSet(outdir, sw.name, members=[]):
        pass
    h5 = outdir / f"{sw.name}.h5"
    csv = outdir / f"{sw.name}.csv"
    rows = _existing(h5, sw)
    if retry_failed:
        rows = [r for r in rows if r["status"] == "done"]
    have = {r["hash"] for r in rows}
    cells = [c for c in sw.cells if c.hash not in have]
    if sw.save_cells:
        cdir = str(outdir / f"{sw.name}.cells")
        cells = [dataclasses.replace(c, save_dir=cdir) for c in cells]
    say(f"{len(sw.cells)} cells: {len(rows)} already in {h5}, {len(cells)} to run")
    t0 = time.perf_counter()
    extra: dict = {}
    static: dict = {}
    last_write = [0.0]

    def flush(force=False):
        now = time.perf_counter()
        if force or now - last_write[0] >= WRITE_EVERY:
            outdir.mkdir(parents=True, exist_ok=True)
            _write_csv(csv, sw, rows)
            io.write_tree(h5, _table_tree(sw, rows, extra, static))
            last_write[0] = time.perf_counter()

    if cells:
        _run_cells(sw, cells, rows, flush, extra, workers, scheduler, say, bar)
    wall = time.perf_counter() - t0
    if sw.map.get("overlay") == "fold_locus":
        say("the static first-fold locus (statics) for the map")
        static["fold_locus"] = _fold_locus(sw, rows)
    flush(force=True)
    out = SweepOutput(h5=h5, csv=csv, rows=sorted(rows, key=lambda r: r["index"]),
                      summary=_summary(sw, rows, len(cells), wall, extra),
                      timing={"startup": extra.get("startup_time", 0.0),
                              "cells": extra.get("cells_time", 0.0), "total": wall})
    from . import plots

    out.figures = [plots.draw_sweep(h5, outdir / f"{sw.name}_map.png")]
    return out


def _run_cells(sw, cells, rows, flush, extra, workers, scheduler, say, bar):
    from distributed import as_completed

    from .io import ResultFileError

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
        for fut in as_completed(futures):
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
    if n_run and "cells_time" in extra:
        lines.append(f"  {extra.get('workers', 0)} workers; start-up (imports, compile) "
                     f"{extra['startup_time']:.1f} s, cells {extra['cells_time']:.1f} s "
                     f"({n_run / max(extra['cells_time'], 1e-9):.2f} cells/s)")
    for r in sorted(failed, key=lambda r: r["index"])[:5]:
        lines.append(f"  cell {r['index']} failed: {r['message'][:200]}")
    if len(failed) > 5:
        lines.append(f"  ... and {len(failed) - 5} more failed cells (see /cells/message)")
    return lines


def _fold_locus(sw: Sweep, rows) -> dict:
    """The static first-fold locus (Fig. 8) over the angles the snaps span."""
    from . import statics
    from .physics import Beam

    a = [r[c] for r in rows for c in ("fold_alpha_deg", "snap_alpha_deg")
         if not math.isnan(r[c])]
    lo = max(min(a) - 5.0, 1.0) if a else 30.0
    hi = min(max(a) + 5.0, 180.0) if a else 180.0
    cps = statics.fold_locus(Beam(sw.beam_S, extensible=sw.extensible),
                             np.linspace(hi, lo, 36))
    return {"alpha_deg": np.array([c.alpha_deg for c in cps]),
            "pstar": np.array([c.pstar for c in cps]),
            "@attrs": {"what": "first fold of B3 (start of the third branch), from the statics"}}
