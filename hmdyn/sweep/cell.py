"""One cell of a sweep: its scenario (:class:`Cell`), run on a worker exactly as ``hmdyn run``
would run it (:func:`run_cell`), reduced to one row of the table (:data:`COLUMNS`)."""

from __future__ import annotations

import dataclasses
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..scenario import ScenarioError, loads
from ..scenario.keypath import short
from ..version import __version__

__all__ = ["COLUMNS", "Cell", "run_cell", "warm_up"]

#: the per-cell columns of /cells (besides /cells/params/<key.path>), with their meaning
COLUMNS = {
    "index": "cell number in the sweep's order (grid axes first, the last fastest)",
    "hash": "hash of the cell's normalised scenario (what a rerun recognises)",
    "status": "done | failed",
    "message": "why the cell failed (empty when done)",
    "snap_alpha_deg": "field angle at the first snap, deg (NaN: no snap)",
    "snap_pstar": "P* at the first snap",
    "snap_tau": "tau of the first snap",
    "snap_t_s": "time of the first snap, s (a physical beam with rho; else NaN)",
    "snap_Ba_T": "|Ba| at the first snap, T (a physical beam; else NaN)",
    "snap_drive_phase_deg": "the oscillation's phase at the first snap's onset, deg (NaN: no "
                            "oscillation)",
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
    "accuracy_target": "the cell's numerics.accuracy, rad (NaN: none)",
    "accuracy_setting": "the numerics.accuracy the cell ran at: its target, or a tighter one "
                        "when --retry-missed ran it again (NaN: none)",
    "n_steps": "solver steps",
    "solve_time": "seconds in the integrator (first run)",
    "wall_time": "seconds of the whole cell on its worker",
    "worker": "host:pid of the process that ran the cell",
}
_TEXT = ("hash", "status", "message", "branch_from", "branch_to", "final_branch", "worker")
_INT = ("index", "n_snaps", "n_steps")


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
    #: the sweep's accuracy target of a cell run again at a tighter setting (--retry-missed):
    #: its row keeps this target and records the setting in accuracy_setting
    target: float | None = None

    def describe(self) -> str:
        return ", ".join(f"{k} = {short(v)}" for k, v in self.overrides)


# ---------------------------------------------------------------------------------------------
def _blank_row() -> dict:
    """Every numeric column of a row, NaN (a value not measured in this cell)."""
    return {c: np.nan for c in COLUMNS if c not in _TEXT + _INT}


def _record(sim, sc) -> dict:
    """The table row of a finished simulation."""
    r = sim.result
    row = _blank_row()
    row.update({"n_snaps": len(sim.snaps), "branch_from": "", "branch_to": "",
                "final_branch": sim.final_static["branch"] if sim.final_static else "",
                "n_steps": int(r.n_steps), "solve_time": float(r.wall_time),
                "error_estimate": float(sim.error_estimate),
                "accuracy_estimate": float(sim.estimates.get("accuracy", np.nan)),
                "accuracy_target": np.nan if sim.accuracy is None else float(sim.accuracy),
                "accuracy_setting": np.nan if sim.accuracy is None else float(sim.accuracy),
                "snap_alpha_err_deg": float(sim.estimates.get("onset_alpha_deg", np.nan)),
                "settle_tau": float(sim.settle["tau"]) if sim.settle else np.nan})
    if sim.snaps:
        s = sim.snaps[0]
        row.update({"snap_alpha_deg": s["alpha_deg"], "snap_pstar": s["pstar"],
                    "snap_tau": s["tau"], "branch_from": s["branch_from"],
                    "branch_to": s["branch_to"],
                    "snap_drive_phase_deg": s.get("drive_phase_deg", np.nan)})
        phys = sc.physical
        if phys is not None:  # the SI companions, as the result file has them
            row["snap_Ba_T"] = float(phys.Ba_of_pstar(s["pstar"]))
            if phys.rho is not None:
                row["snap_t_s"] = s["tau"] * phys.time_scale
        tr = sim.tracks.get(s["branch_from"])
        if tr is not None and tr.fold is not None:
            f = tr.fold
            late = np.sign(s["tau"] - f["tau"])
            row.update({"fold_alpha_deg": f["alpha_deg"], "lag_tau": s["tau"] - f["tau"],
                        "lag_deg": float(late * abs(s["alpha_deg"] - f["alpha_deg"]))})
    return row


def _user_errors():
    from ..dynamics.integrate import IntegrationError
    from ..results.io import ResultFileError
    from ..statics.continuation import ContinuationError

    return (ScenarioError, ContinuationError, IntegrationError, ResultFileError)


def run_cell(cell: Cell) -> dict:
    """Run one cell exactly as ``hmdyn run`` runs its scenario; its table row.

    A cell that fails (a solver failure, an initial branch that does not exist there, ...)
    returns a row with status "failed" and the message; it does not raise, so the sweep goes
    on and the scheduler's retries stay for workers that die.
    """
    from ..analyses import dynamic_run as dynamics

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
        if cell.target is not None:  # run tighter than the sweep asked (--retry-missed)
            row["accuracy_target"] = cell.target
    except _user_errors() as exc:
        row.update(_failed_row(str(exc)))
    except Exception as exc:  # noqa: BLE001 - recorded in the table, the sweep goes on
        row.update(_failed_row(f"internal error ({type(exc).__name__}: {exc}); please report"))
    row["wall_time"] = time.perf_counter() - t0
    return row


def _failed_row(message: str) -> dict:
    row = _blank_row()
    msg = " ".join(message.split())
    row.update({"status": "failed", "message": msg[:500], "n_snaps": 0, "n_steps": 0,
                "branch_from": "", "branch_to": "", "final_branch": ""})
    return row


def _run_and_save(sc, cell: Cell):
    """Simulate and write the cell's own result file (and figures), as ``hmdyn run`` would."""
    from ..analyses import dynamic_run as dynamics
    from ..analyses import dynamics as analysis
    from ..analyses.drawing import draw
    from ..registry import REGISTRY
    from ..results import io

    sim = dynamics.simulate(sc)
    h5 = io.write_tree(Path(cell.save_dir) / f"{sc.name}.h5", analysis.tree(sim, sc))
    if cell.figures:
        draw(analysis, h5, cell.save_dir, sc.name,
             sc.output.plots or REGISTRY["dynamics"].default_plots, sc)
    return sim


#: the worker's GIL switch interval (s): a cell holds the GIL in the solver's Python loop, and
#: at the default 5 ms the worker's event-loop thread takes it from the cell 200 times a second
SWITCH_INTERVAL = 0.05


def warm_up() -> str:
    """Import and compile everything a cell needs, once per worker process: a short run of
    each integrator that starts on a static branch, tracks it along a ramp and estimates its
    error, so the statics, the solvers, the compiled kernels and the event code are all
    loaded before the first cell (and the first cell costs what the others cost)."""
    import sys

    from ..analyses import dynamic_run as dynamics

    sys.setswitchinterval(SWITCH_INTERVAL)
    text = ("schema: 1\nanalysis: dynamics\nbeam: {slenderness: 20.5}\n"
            "field: {program: [{tau: 0, alpha_deg: 90, pstar: 0.001}, "
            "{tau: 2, alpha_deg: 88, pstar: 0.001}]}\n"
            "initial: {branch: B2}\nnumerics: {N: 8, integrator: INTEGRATOR}\n")
    for integrator in ("cvode", "ida"):
        dynamics.simulate(loads(text.replace("INTEGRATOR", integrator), source="<warm-up>"))
    return __version__
