"""What a dynamic run found: the :class:`Simulation` record, the events identified against the
static branches, the dense windows through each snap, and the a-posteriori error estimate.

Scenario-free: it takes the model, the field program and the integrator's
:class:`~hmdyn.dynamics.solver_options.DynamicResult`; the dynamic run of a scenario
(:mod:`hmdyn.analyses.dynamic_run`) builds those and calls it. The events are located on the
solver's own steps and their interpolant (:func:`hmdyn.dynamics.events.locate_snaps`), never
on the output grid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import statics
from ..model.cheb import grid_for
from ..model.physics import pstar_to_P
from .events import accuracy_parts, locate_snaps, motion, settle_time, snap_windows

__all__ = ["Simulation", "identify_events", "end_state", "dense_windows", "estimate", "space_error",
           "branch_before", "DENSE_PER_PERIOD"]


@dataclass
class Simulation:
    """A dynamic run and what hmdyn found in it."""

    result: object  # hmdyn.dynamics.integrate.DynamicResult
    snaps: list[dict] = field(default_factory=list)
    settle: dict | None = None
    final_static: dict | None = None
    tracks: dict = field(default_factory=dict)  # label -> statics.ProgramTrack
    initial: str = ""
    model_desc: str = ""
    error_estimate: float = float("nan")  # max over the run of |theta_L - theta_L(rtol/10)|
    # or the Chebyshev tail if larger, rad
    estimates: dict = field(default_factory=dict)  # the parts of the estimate (see _estimate)
    accuracy: float | None = None  # numerics.accuracy, when the scenario gave one
    windows: list[dict] = field(default_factory=list)  # dense samples through each snap
    response: dict | None = None  # the steady response to an oscillation (dynamics.response)
    program: object = None  # the field program integrated (hmdyn.dynamics.field.FieldProgram)
    unfinished: dict | None = None  # the transition the run ends in (see _unfinished)


def space_error(theta, grid) -> float:
    """Spatial truncation estimate (rad): the largest of the last three Chebyshev coefficients
    of theta, over all rows (times) given."""
    c = np.abs(grid.coefficients(np.atleast_2d(np.asarray(theta))))
    return float(np.max(c[..., -3:]))  # (of every segment of a programmed magnetization)


#: dense output through a snap: at least this many samples per period of the first mode of
#: the state it settles on, on top of the solver's own steps
DENSE_PER_PERIOD = 64


def dense_windows(model, prog, res, snaps, final=None) -> list[dict]:
    """Dense samples of each snap window (:func:`snap_windows`): the solver's own steps inside
    it, plus uniform samples at 1/DENSE_PER_PERIOD of the first-mode period of the final
    state (of the initial one when the run ends away from equilibrium), all from the solver's
    interpolant; one dict per window with the keys of :func:`hmdyn.dynamics.integrate.sample` and
    ``spacing`` (the largest gap between samples)."""
    from ..dynamics.integrate import sample

    if not snaps or res.steps is None:
        return []
    th = final["theta"] if final is not None else res.theta[0]
    P, a = res.pstar[-1] * res.S / 3.0, np.radians(res.alpha_deg[-1])
    try:
        w = model.frequencies(model.grid.interior(th), P, a)
        w1 = float(np.min(w[np.isfinite(w) & (w > 0)]))
    except Exception:  # noqa: BLE001 - no oscillatory mode (overdamped flow): steps only
        w1 = float("nan")
    ts_all = np.unique(res.steps.tau)
    out = []
    for t0, t1 in snap_windows(res, snaps):
        t0, t1 = max(t0, float(res.tau[0])), min(t1, float(res.tau[-1]))
        ts = ts_all[(ts_all >= t0) & (ts_all <= t1)]
        if np.isfinite(w1):
            h = 2.0 * np.pi / w1 / DENSE_PER_PERIOD
            ts = np.union1d(ts, np.linspace(t0, t1, int(np.ceil((t1 - t0) / h)) + 1))
        d = sample(model, prog, res, ts)
        d["spacing"] = float(np.max(np.diff(ts))) if ts.size > 1 else 0.0
        out.append(d)
    return out


def estimate(res, res2, grid, snaps, snaps2=None) -> dict:
    """A-posteriori error of run ``res`` from ``res2`` (the same run at tolerances ten times
    tighter) and the Chebyshev tail of its states; ``snaps`` are the transitions of ``res``,
    ``snaps2`` those of ``res2`` (:func:`locate_snaps`).

    Returns a dict (rad):

    ``smooth``
        the tip-angle difference outside the snap windows (:func:`snap_windows`);
    ``snap``
        for each snap under a turning field, the difference in alpha (rad) at which theta_L
        crosses halfway between its levels before and after; under a constant alpha (a P*
        ramp, a jump, a hold) no angle measures the snap, and the pointwise difference inside
        its window stands in (the conservative choice); the largest over the snaps;
        under a turning field it also covers the onset angle, ``onset_alpha_deg``;
    ``snap_measure``
        ``"alpha"``, ``"pointwise"`` or ``"none"`` (no snap);
    ``onset_tau``, ``onset_alpha_deg``, ``onset_pstar``
        the largest difference of the snap onsets (:func:`locate_snaps`) between the two
        runs, in tau, degrees of alpha and P*: the uncertainty of the reported snap instant
        (inf when the runs do not snap alike, nan without ``snaps2``);
    ``final``, ``space`` (:func:`space_error` outside the windows), ``time_max`` (the
    difference over the whole run), ``windows`` (how many);
    ``error_estimate``
        ``max(time_max, space)``;
    ``accuracy``
        ``max(smooth, snap, final, space)``: the measure ``numerics.accuracy`` targets, and the
        one the work-precision study (hmdyn.analyses.workprecision) measures against a converged
        reference.
    """
    parts = accuracy_parts(res, res2, snaps)
    d, off, e_snap, measures, wins = (parts[k] for k in ("d", "off", "snap", "measures",
                                                         "windows"))
    d_tau = d_alpha = d_pstar = float("nan")
    if snaps2 is not None:
        if len(snaps2) != len(snaps):
            d_tau = d_alpha = d_pstar = float("inf")
        else:
            pairs = list(zip(snaps, snaps2, strict=True))
            d_tau, d_alpha, d_pstar = (max((abs(a[k] - b[k]) for a, b in pairs), default=0.0)
                                       for k in ("tau", "alpha_deg", "pstar"))
        if "alpha" in measures:
            e_snap = max(e_snap, float(np.radians(d_alpha)))
    # the tail inside a snap window is the snap's transient shape, not the accuracy measure
    space = space_error(res.theta[off] if off.any() else res.theta[-1:], grid)
    out = {"smooth": parts["smooth"], "snap": e_snap,
           "snap_measure": "+".join(sorted(measures)) or "none", "final": parts["final"],
           "space": space, "time_max": float(d.max()), "windows": len(wins),
           "onset_tau": d_tau, "onset_alpha_deg": d_alpha, "onset_pstar": d_pstar}
    out["error_estimate"] = max(out["time_max"], space)
    out["accuracy"] = max(out["smooth"], e_snap, out["final"], space)
    return out


def _label(beam, res, k: int, tracks: dict, cache, named=None, prog=None) -> tuple[str, float]:
    """``(label, distance)`` of the state at output ``k``: the branch followed in ``tracks``
    (label -> :class:`~hmdyn.statics.ProgramTrack`) that it belongs to, by two local Newton
    solves (:func:`hmdyn.statics.on_track`), where the branch's name, given at tau
    ``named[label]``, holds between there and the state (:func:`_one_naming` over the program
    ``prog``'s angles); else the nearest equilibrium of the diagram at its field
    (:func:`hmdyn.statics.closest_branch`, from the run's ``cache``), without the diagram
    where the state's equilibrium is provably on B2 (:func:`hmdyn.statics.name_state`)."""
    a, p, th = float(res.alpha_deg[k]), float(res.pstar[k]), res.theta[k]
    tau = float(res.tau[k])
    for lab, tr in tracks.items():
        if named is None or lab not in named or not _one_naming(_angles(prog, named[lab], tau)):
            continue
        d = statics.on_track(tr, beam, tau, a, p, th)
        if d is not None and d < MATCH_TOL:
            return lab, d
    return statics.name_state(beam, a, p, th, cache=cache)


def _unfinished(res, known: str | None, tracks: dict, nearest=None) -> dict:
    """The transition a run ends in (``Simulation.unfinished``): its motion still rising at
    the last step (``nearest`` None), or past its peak but with the end's state on no branch
    (``nearest``: the closest equilibrium's ``(label, distance)``). The branch it leaves, the
    end's field and motion, and that branch's static fold along the program if it has one."""
    tr = tracks.get(known) if known else None
    return {"branch_from": known or "none", "tau": float(res.tau[-1]),
            "alpha_deg": float(res.alpha_deg[-1]), "pstar": float(res.pstar[-1]),
            "motion": float(motion(res)[-1]), "nearest": nearest,
            "fold": None if tr is None or tr.fold is None else dict(tr.fold)}


def _angles(prog, t0: float, t1: float) -> np.ndarray:
    """The field angles the program takes between ``t0`` and ``t1`` (its ends and the
    breakpoints between: it is linear in between)."""
    lo, hi = min(t0, t1), max(t0, t1)
    bps = np.asarray(prog.breakpoints, dtype=float)
    ts = np.concatenate([[lo, hi], bps[(bps > lo) & (bps < hi)]])
    return np.asarray(prog.alpha_deg(ts), dtype=float)


#: a state within this distance (rad, nodal) of an equilibrium is on its branch
MATCH_TOL = 0.05


def branch_before(beam, res, k0: int, known: str | None, tol: float = MATCH_TOL, tracks=None,
                  cache=None, named=None, prog=None):
    """The branch the beam was on before output ``k0``: walk back until the state matches one
    (:func:`_label`, with the followed branches ``tracks``, where they were named ``named``,
    the program ``prog`` and the run's diagram ``cache``).

    Near a fold the state lags behind the vanished branch, so the output just before a snap
    may match nothing; earlier outputs do.
    """
    if known:
        return known, 0.0
    back = 1
    best = ("", np.inf)
    while k0 - back >= 0 and back <= 512:
        k = k0 - back
        lab, d = _label(beam, res, k, tracks or {}, cache, named, prog)
        if d < tol:
            return lab, d
        best = min(best, (lab, d), key=lambda x: x[1])
        back *= 2
    return best


def end_state(model, prog, res):
    """``(theta, alpha_deg, pstar, averaged)``: the state the run's end is judged by and its
    field. Under an oscillation, theta averaged over the last whole drive period (64 samples
    of the solver's interpolant) at the field of the breakpoints there, the mean field: a beam
    that keeps oscillating is judged by the equilibrium it oscillates about, not by where the
    last output catches it (``averaged`` True); else the final state at the final field."""
    from .integrate import sample

    osc = prog.oscillation
    t1 = float(res.tau[-1])
    t0 = t1 - (osc.period if osc is not None else 0.0)
    if osc is None or t0 < max(osc.start + osc.rise, float(res.tau[0])):
        return res.theta[-1], float(res.alpha_deg[-1]), float(res.pstar[-1]), False
    t = t0 + (t1 - t0) * np.arange(64) / 64
    th = sample(model, prog, res, t)["theta"].mean(axis=0)
    a, p = prog.base(0.5 * (t0 + t1))
    return th, float(a), float(p), True


def _final_static(sim: Simulation, beam, N: int, pts, cache, named: dict, end,
                  carry: bool) -> None:
    """``sim.final_static``: the discrete equilibrium at the end's field (``end``, what
    :func:`end_state` gives) nearest the end's state, and (in ``sim.tracks``, with the tau where
    its name was given in ``named``) its branch followed back along the program.

    Its name, without a diagram where the branches followed along the program give it
    (``carry``): the start branch's where that branch ends on it
    (:func:`hmdyn.statics.on_track`), else the name at the program's start that its branch,
    followed back there, has (:func:`_named_at_start`); only otherwise the diagram at the end's
    field, and that only where continuation to P* = 0 does not show it to be B2
    (:func:`hmdyn.statics.name_state`)."""
    res = sim.result
    thE, aF, pF, _ = end
    grid = grid_for(beam, N)
    sysF = statics.Collocation(beam, grid, alpha=np.radians(aF), param="P")
    try:
        uF = statics.newton(sysF, grid.interior(thE), pstar_to_P(pF, beam.S))
    except Exception:  # noqa: BLE001 - a state far from any equilibrium (still moving)
        sim.final_static = None
        return
    thF = grid.full(uF)
    # the start branch names it where its name holds from the start to the end
    same = carry and _one_naming([q[1] for q in pts])
    local = [(lab, d) for lab, tr in sim.tracks.items() if same
             and (d := statics.on_track(tr, beam, float(res.tau[-1]), aF, pF, thF)) is not None]
    back, lab0 = None, None
    if local:
        labF, dF = local[0]
    else:
        back = _track(beam, N, pts, thF, reverse=True) if len(pts) > 1 else None
        lab0 = _named_at_start(back, beam, N, pts, cache) if carry else None
        try:
            labF, dF = (lab0, 0.0) if lab0 else statics.name_state(beam, aF, pF, thF,
                                                                       cache=cache)
        except Exception:  # noqa: BLE001 - no diagram at the final field
            sim.final_static = None
            return
    sim.final_static = {"branch": labF, "theta": thF,
                        "error": float(np.max(np.abs(thE - thF))),
                        "theta_L": float(grid.E[-1] @ uF), "match": dF}
    if back is not None and labF not in sim.tracks:
        sim.tracks[labF] = back
        # where its name was given: at the start (it holds over the program) or at the end
        named[labF] = float(pts[0][0]) if lab0 else float(res.tau[-1])


def _track(beam, N: int, pts, theta, reverse: bool = False):
    """:func:`hmdyn.statics.track_program`, or None where the continuation fails."""
    try:
        return statics.track_program(beam, N, pts, theta, reverse=reverse)
    except statics.ContinuationError:
        return None


def _one_naming(alpha_deg) -> bool:
    """Whether the branches keep their names over these field angles: all within one half-turn,
    ``[m 180, (m + 1) 180]`` deg for even m, ``(m 180, (m + 1) 180]`` for odd m (the diagrams'
    names are mirrored across 180 deg: B2 at 180 deg is the limit of B2 below it, of B3 above)."""
    lo, hi = float(np.min(alpha_deg)), float(np.max(alpha_deg))
    for m in (np.floor(lo / 180.0), np.floor(lo / 180.0) - 1.0):
        if hi <= (m + 1) * 180.0 and (m * 180.0 <= lo if m % 2 == 0 else m * 180.0 < lo):
            return True
    return False


def _named_at_start(track, beam, N: int, pts, cache) -> str | None:
    """The name of the branch followed back in ``track`` to the program's start, when the names
    hold over the program's angles (:func:`_one_naming`): at P* = 0 the branch through the
    straight beam, which the diagrams name B2 (B1 at exactly 180 deg); else its name in the
    diagram already computed there (the initial state's, in ``cache``); None otherwise."""
    if track is None or track.fold is not None or not _one_naming([p[1] for p in pts]):
        return None
    tau0, a0, p0 = pts[0]
    if track.tau[0] != tau0:
        return None
    if p0 == 0.0:  # the only equilibrium without a field is the straight beam
        straight = float(np.max(np.abs(track.theta[0]))) < 1e-9
        return ("B1" if statics.normalize_alpha_deg(a0) == 180.0 else "B2") if straight else None
    d = cache.find(beam, a0, p0, N)
    return statics.label_in(d, p0, track.theta[0]) if d is not None else None


def identify_events(sim: Simulation, beam, prog, N: int, model, known: str | None = None,
                    cache=None):
    """Find the events of the run ``sim.result`` against the static branches of ``beam``: the
    static equilibrium it settles on, each snap between branches (``known``: the branch the run
    starts on, when it starts on one), the branches followed along the program, settling.

    A state is named by the branch it belongs to among those followed along the program (the
    start branch, the one settled on; :func:`hmdyn.statics.on_track`, two local Newton
    solves), and only otherwise by the diagram at its field (``cache``: the run's
    :class:`~hmdyn.statics.DiagramCache`, so one field costs one diagram)."""
    res = sim.result
    cache = statics.DiagramCache() if cache is None else cache
    pts = prog.track_points or ()  # none for a drive table (its cubic is no breakpoint path)
    # names carry along followed branches for the paper's beam under a program of breakpoints
    # (an oscillation's angles are not its breakpoints')
    carry = bool(pts) and prog.oscillation is None and beam.uniform
    named: dict | None = {} if carry else None  # followed branch -> the tau it was named at
    # the branch the run starts on, followed along the program
    if known and len(pts) > 1:
        tr = _track(beam, N, pts, res.theta[0])
        if tr is not None:
            sim.tracks[known] = tr
            if carry:
                named[known] = float(res.tau[0])
    # the settled state: the discrete equilibrium at the end's field nearest the end's state,
    # and its branch followed back along the program
    end = end_state(model, prog, res)
    _final_static(sim, beam, N, pts, cache, {} if named is None else named, end, carry)
    last = len(res.tau) - 1
    for ev in locate_snaps(model, prog, res):
        k0, kp, k1 = ev["k"]
        if ev["rising"] and not end[3]:  # cut off by the run's end: no peak, no landing yet
            sim.unfinished = _unfinished(res, known, sim.tracks)
            continue
        lab_from, d_from = branch_before(beam, res, k0, known, tracks=sim.tracks, cache=cache,
                                         named=named, prog=prog)
        ke = min(k1 + 1, last)
        if end[3] and k1 == last:  # driven motion to the end: where it oscillates
            lab_to, d_to = statics.name_state(beam, end[1], end[2], end[0], cache=cache)
        else:
            lab_to, d_to = _label(beam, res, ke, sim.tracks, cache, named, prog)
            if k1 == last and d_to > MATCH_TOL:  # still in flight at the end, on no branch
                sim.unfinished = _unfinished(res, known, sim.tracks, (lab_to, d_to))
                continue
        if d_from > MATCH_TOL:  # the run started away from every equilibrium: no branch left
            lab_from = "none"
        if lab_from == lab_to:  # a disturbance that died out on the same branch: not a snap
            continue
        if ev["pstar"] == 0 and float(res.pstar[ke]) == 0:
            # no field: the straight beam is the only equilibrium (Eq. 18b with P = 0), so
            # the motion is a ring-down onto it, never a snap between branches
            continue
        sim.snaps.append({"tau": ev["tau"], "alpha_deg": ev["alpha_deg"], "pstar": ev["pstar"],
                          "tau_peak": ev["tau_peak"], "branch_from": lab_from,
                          "branch_to": lab_to, "match_from": d_from, "match_to": d_to,
                          "drive_phase_deg": float(prog.drive_phase_deg(ev["tau"]))})
        known = lab_to
    # settling: from when on theta_L stays within SETTLE_TOL of the branch it ends on (followed
    # along the program, so a beam that rings down while the field still moves counts as
    # settled once it rides the moving equilibrium)
    if sim.final_static is not None:
        sim.settle = settle_time(model, prog, res, sim.final_static,
                                 sim.tracks.get(sim.final_static["branch"]))
