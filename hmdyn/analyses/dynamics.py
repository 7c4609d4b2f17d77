"""``analysis: dynamics``: the beam's motion under a field program (Eq. 16b), its snaps
between static branches and their checks (:mod:`hmdyn.analyses.dynamic_run`).

File layout (n_t output times, N + 1 Chebyshev nodes):

- ``/grid/zeta`` (N+1 nodes, clamp first); ``/time/tau`` (n_t output times);
- ``/field/{alpha_deg, pstar}``: the field at the output times;
- ``/state/theta``, ``/state/theta_tau``: (n_t, N+1) rotation and its rate at every node;
- ``/tip/{theta_L, dx, dy}`` (Eq. 17, stretch included); ``/energy/{kinetic, potential}``;
- ``/events/snap/{tau, alpha_deg, pstar, tau_peak, branch_from, branch_to}``: one row per
  transition between static branches;
- ``/windows/wNN/{tau, alpha_deg, pstar, theta, theta_tau, theta_L, dx, dy, kinetic,
  potential}`` (attributes ``snap, tau_start, tau_end, spacing``): dense samples through each
  snap;
- ``/events/settle`` attributes ``tau, tol``; ``/events/final/theta`` (attributes ``branch,
  error``): the static equilibrium nearest the final state;
- ``/static/<B>/{tau, alpha_deg, pstar, theta_L}`` (attributes ``branch, fold_*``): the static
  branch followed along the field program;
- ``/solver`` attributes: the integrator's settings and work, the a-posteriori error estimate
  and its parts (``error_estimate_*``), ``accuracy_target``.

Root attributes: provenance, ``name, analysis, source, S, slenderness, extensible, inertia,
time_scale_s, c_visc, eta, initial, wall_time_total``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..results import io
from ..scenario.checks import dynamics as validate  # its keys' checks, run by the loader
from ..scenario.scenario_type import Scenario
from .dynamic_run import SETTLE_TOL, Simulation, _progress_bar, field_program, simulate, summary

__all__ = ["validate", "compute", "check", "figures", "files", "tree", "WALL_TIME"]

#: the root attribute that receives the run's wall time (s)
WALL_TIME = "wall_time_total"



def compute(sc: Scenario, say=None):
    """Simulate (with a progress bar over tau when ``say`` is given); the tree and summary."""
    prog = field_program(sc)  # a drive table is read once
    tick, close = _progress_bar(prog.end, enabled=say is not None)
    sim = simulate(sc, progress=tick, say=say, integrated=close, program=prog)
    return tree(sim, sc), summary(sim, sc)


def check(sc: Scenario, tree: dict, say=None) -> None:
    """The run's accuracy is reported in its summary and /solver, not refused."""


def figures(tree: dict, which, sc: Scenario) -> dict:
    """``{plot: Figure}``, through each snap from its dense window samples."""
    from ..results import plots_dynamic

    return plots_dynamic.figures(tree, which)


def files(h5, outdir, name: str, sc: Scenario, say=None) -> list:
    """The files besides the figures: with ``output.gif.enabled``, ``outdir/<name>.gif``."""
    gif = sc.output.gif
    if not gif.enabled:
        return []
    from ..results.animate import animate

    if say is not None:
        say(f"rendering {gif.frames} GIF frames")
    return [animate(h5, Path(outdir) / f"{name}.gif", frames=gif.frames, fps=gif.fps,
                    dpi=gif.dpi, warp=gif.warp, inset=gif.inset)]


def tree(sim: Simulation, sc: Scenario) -> dict:
    """The result file's key tree of a simulation (the layout above)."""
    r = sim.result
    snaps = sim.snaps
    tree = {
        "@attrs": io.provenance(sc.text, name=sc.name, analysis="dynamics", source=sc.source,
                                S=sc.beam.S, slenderness=sc.beam.slenderness,
                                extensible=sc.beam.extensible, inertia=r.inertia,
                                time_scale_s=sc.physical.time_scale if sc.physical else None,
                                length_m=sc.physical.L if sc.physical else None,
                                field_scale_T=(sc.physical.Ba_of_pstar(1.0) if sc.physical
                                               else None),
                                c_visc=r.c_visc, eta=r.eta, initial=sim.initial),
        "grid": {"zeta": r.zeta},
        **io.magnetization_tree(sc.beam.magnetization),
        "time": {"tau": r.tau},
        "field": {"alpha_deg": r.alpha_deg, "pstar": r.pstar},
        "state": {"theta": r.theta, "theta_tau": r.theta_tau},
        "tip": {"theta_L": r.theta_L, "dx": r.dx, "dy": r.dy},
        "energy": {"kinetic": r.kinetic, "potential": r.potential},
        "events": {
            "snap": {
                "tau": np.array([s["tau"] for s in snaps]),
                "alpha_deg": np.array([s["alpha_deg"] for s in snaps]),
                "pstar": np.array([s["pstar"] for s in snaps]),
                "tau_peak": np.array([s["tau_peak"] for s in snaps]),
                "branch_from": [s["branch_from"] for s in snaps] or np.array([], dtype="S1"),
                "branch_to": [s["branch_to"] for s in snaps] or np.array([], dtype="S1"),
            },
            "settle": {"@attrs": {"tau": sim.settle["tau"] if sim.settle else np.nan,
                                  "tol": SETTLE_TOL}},
        },
        "solver": {"@attrs": {"integrator": r.integrator, "N": r.N, "rtol": r.rtol,
                              "atol": r.atol, "max_order": r.max_order, "n_steps": r.n_steps,
                              "n_rhs": r.n_rhs, "n_jac": r.n_jac, "wall_time": r.wall_time,
                              "success": bool(r.success), "message": r.message,
                              "max_step": r.max_step, "relax": r.relax,
                              "relaxed_tau": r.relaxed_tau, "rest_tau": r.rest_tau,
                              "error_estimate": sim.error_estimate,
                              "error_estimate_method": "max over the run of |theta_L - "
                              "theta_L(rtol/10, atol/10)|, or the Chebyshev tail if larger, rad",
                              **{f"error_estimate_{k}": v for k, v in sim.estimates.items()
                                 if k != "error_estimate"},
                              "accuracy_target": (np.nan if sim.accuracy is None
                                                  else sim.accuracy)}},
    }
    if sim.windows:
        tree["windows"] = {
            f"w{k:02d}": {**{q: w[q] for q in ("tau", "alpha_deg", "pstar", "theta", "theta_tau",
                                               "theta_L", "dx", "dy", "kinetic", "potential")},
                          "@attrs": {"snap": k, "tau_start": float(w["tau"][0]),
                                     "tau_end": float(w["tau"][-1]),
                                     "spacing": w["spacing"]}}
            for k, w in enumerate(sim.windows)}
    _drive_groups(tree, sim)
    if sc.physical is not None:
        _si_companions(tree, sc.physical)
    if sim.final_static is not None:
        fs = sim.final_static
        tree["events"]["final"] = {"@attrs": {"branch": fs["branch"], "error": fs["error"]},
                                   "theta": fs["theta"]}
    if sim.tracks:
        tree["static"] = {}
        for lab, tr in sim.tracks.items():
            g = {"tau": tr.tau, "alpha_deg": tr.alpha_deg, "pstar": tr.pstar,
                 "theta_L": tr.theta_L, "@attrs": {"branch": lab}}
            if tr.fold is not None:
                g["@attrs"].update({f"fold_{k}": v for k, v in tr.fold.items()})
            tree["static"][lab] = g
    return tree


#: the SI companion of each dimensionless dataset of a physical scene: (name, unit scale)
_SI = {"tau": "t_s", "pstar": "Ba_T", "dx": "dx_m", "dy": "dy_m"}


def _si_companions(tree: dict, phys) -> None:
    """Beside the dimensionless arrays of a physical scene, their values in SI: ``t_s``
    (``tau T0``, with a density), ``Ba_T`` (``P* G mu0 / |B0r|``), ``dx_m`` and ``dy_m``
    (``dx L``): in /time, /field, /tip, /events/snap and every /windows/wNN."""
    conv = {"tau": (lambda t: t * phys.time_scale) if phys.rho is not None else None,
            "pstar": phys.Ba_of_pstar, "dx": lambda d: d * phys.L, "dy": lambda d: d * phys.L}
    groups = [tree["time"], tree["field"], tree["tip"], tree["events"]["snap"]]
    groups += [w for k, w in tree.get("windows", {}).items() if k != "@attrs"]
    for g in groups:
        for k, name in _SI.items():
            if k in g and conv[k] is not None:
                g[name] = conv[k](np.asarray(g[k], dtype=float))


def _drive_groups(tree: dict, sim: Simulation) -> None:
    """``/response`` (the steady response to an oscillation) and ``/field/table`` (the samples
    of a drive table, with the file's path and SHA-256)."""
    rs = sim.response
    if getattr(sim.program, "oscillation", None) is not None:  # the drive's phase at each onset
        tree["events"]["snap"]["drive_phase_deg"] = np.array(
            [s["drive_phase_deg"] for s in sim.snaps], dtype=float)
    if rs is not None:
        per = ("period_end", "period_mean", "period_amplitude", "period_phase_deg")
        tree["response"] = {**{k: np.asarray(rs[k], dtype=float) for k in per},
                            "@attrs": {k: v for k, v in rs.items() if k not in per}}
    table = getattr(sim.program, "table", None)
    if table is not None:
        tree["field"]["table"] = {"tau": np.array(table.tau),
                                  "alpha_deg": np.array(table.alpha_deg),
                                  "pstar": np.array(table.pstar),
                                  "@attrs": {"source": table.source, "sha256": table.sha256}}
