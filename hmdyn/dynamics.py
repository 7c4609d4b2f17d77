"""Dynamic scenarios: scenario -> model -> integrator -> result and events -> file -> figures.

:func:`simulate` is a pure function of a validated scenario (picklable, no global state); it
returns the integrator's :class:`~hmdyn.integrate.DynamicResult` together with the events found
in it (snaps between static branches, settling) and the static branches followed along the field
program, which are what the events are checked against. The events are located on the solver's
own steps and their interpolant (:func:`locate_snaps`), never on the output grid, and each snap
window is kept densely (:func:`dense_windows`). :mod:`hmdyn.analyses.dynamics` writes it all.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import statics
from .cheb import BeamGrid, interp
from .errors import ScenarioError
from .events import (
    SETTLE_TOL,
    SNAP_FRACTION,
    WINDOW_BEFORE,
    WINDOW_FRACTION,
    accuracy_parts,
    crossing,
    detect_snaps,
    locate_snaps,
    motion,
    running_max,
    settle_time,
    snap_windows,
    step_motion,
)
from .physics import deg_text, pstar_to_P
from .scenario_type import Scenario

__all__ = ["DEFAULTS", "Simulation", "simulate", "dense_windows", "build",
           # the events, re-exported from hmdyn.events (where they live)
           "SETTLE_TOL", "SNAP_FRACTION", "WINDOW_BEFORE", "WINDOW_FRACTION", "crossing",
           "detect_snaps", "locate_snaps", "motion", "running_max", "snap_windows",
           "step_motion"]

#: default numerics of a dynamic run (chosen from benchmarks/bench_dynamics.py: tip-angle error
#: below 1e-3 rad on the flagship ramp at the lowest cost). max_order None: the BDF order cap
#: follows from the damping of the initial state (hmdyn.integrate.auto_max_order).
DEFAULTS = {"N": 16, "rtol": 1e-6, "atol": 1e-8, "max_order": None}


@dataclass
class Simulation:
    """A dynamic run and what hmdyn found in it."""

    result: object  # hmdyn.integrate.DynamicResult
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


def numerics(sc: Scenario) -> tuple[int, float, float]:
    """``(N, rtol, atol)`` of a dynamic scenario: given, from ``numerics.accuracy``
    (hmdyn.accuracy, the work-precision study), or the defaults."""
    from . import accuracy

    num = sc.numerics
    if num.accuracy is not None:
        try:
            return accuracy.choose(float(num.accuracy), num.integrator)
        except ValueError as exc:
            raise ScenarioError(f"{sc.source}: numerics.accuracy: {exc}") from None
    return (int(num.N or DEFAULTS["N"]), float(num.rtol or DEFAULTS["rtol"]),
            float(num.atol or DEFAULTS["atol"]))


def field_program(sc: Scenario):
    """The scenario's ``field.program`` as a :class:`hmdyn.schedule.FieldProgram`."""
    from .schedule import FieldProgram

    return FieldProgram(tuple((b.tau, b.alpha_deg, b.pstar) for b in sc.field.program))


def build(sc: Scenario, N: int | None = None):
    """``(model, program, options, N)`` of a dynamic scenario (N overrides the scenario's)."""
    from .integrate import SolverOptions
    from .model import BeamModel

    num = sc.numerics
    N0, rtol, atol = numerics(sc)
    N = int(N or N0)  # default = hmdyn.model.DEFAULT_N (tests check they agree)
    dmp = sc.model.damping
    model = BeamModel(sc.beam, BeamGrid(N), inertia=sc.model.inertia,
                      c_visc=float(dmp.viscous), eta=float(dmp.kelvin_voigt))
    prog = field_program(sc)
    relax = 1.0
    if num.accuracy is not None:  # the study's ring-down schedule, where it chose one
        from . import accuracy

        relax = accuracy.relax_for(float(num.accuracy), num.integrator)
    opts = SolverOptions(integrator=num.integrator, rtol=rtol, atol=atol,
                         max_order=num.max_order or DEFAULTS["max_order"], relax=relax)
    return model, prog, opts, N


#: an accuracy target raises N until the Chebyshev tail of the initial state is this fraction
#: of the target (spatial error well inside the budget), up to N_MAX
TAIL_FRACTION = 0.1
N_MAX = 128


def space_error(theta, grid) -> float:
    """Spatial truncation estimate (rad): the largest of the last three Chebyshev coefficients
    of theta, over all rows (times) given."""
    c = np.abs(np.atleast_2d(np.asarray(theta)) @ grid.Vinv.T)
    return float(np.max(c[:, -3:]))


def initial_state(sc: Scenario, N: int):
    """``(theta_full, omega_full, description)`` on the grid of degree N."""
    ini = sc.initial
    z = BeamGrid(N).zeta
    if ini.branch:
        a, p = ini.alpha_deg, ini.pstar  # as given, else the program's first breakpoint's
        try:
            th = statics.equilibrium(sc.beam, a, p, ini.branch, N=N)
        except ValueError as exc:
            raise ScenarioError(f"{sc.source}: initial.branch: {exc}") from None
        return th, np.zeros(N + 1), (f"static {ini.branch} at alpha = {deg_text(a)} deg, "
                                     f"P* = {p:g}")
    if ini.imperfection is not None:
        amp = float(ini.imperfection)
        # first clamped-free mode shape of the rotation: theta(0) = 0, theta'(1) = 0
        return amp * np.sin(0.5 * np.pi * z), np.zeros(N + 1), f"straight, tip imperfection {amp:g}"
    from .restart import restart_state

    src = Path(ini.from_path)
    th, om, zeta, tau = restart_state(sc)  # each kind of bad file is its own one-line error
    if len(zeta) != N + 1:  # another resolution: interpolate the Chebyshev data
        th, om = interp(th, z), interp(om, z)
    return th, om, f"last state of {src.name} (tau = {tau:g} there)"


def rehint(exc, hint: str):
    """The :class:`~hmdyn.integrate.IntegrationError` ``exc`` with another hint (what to try,
    in the settings the caller's user can change)."""
    return type(exc)(exc.reason, exc.integrator, exc.tau, exc.alpha_deg, exc.pstar, exc.status,
                     hint)


def scenario_hint(status, sc: Scenario, max_order: int | None = None) -> str:
    """What to try after a failed integration, naming only keys of the scenario ``sc``: a
    dynamic scenario's numerics, damping, output and program (numerics.accuracy, when given,
    stands for N, rtol and atol, which it excludes); a verify scenario's numerics.N and
    verify.amplitude."""
    if sc.analysis != "dynamics":
        return ("raise numerics.N, or change verify.amplitude (the perturbation) or the field "
                "(field.alpha_deg, field.pstar)")
    acc = sc.numerics.accuracy is not None
    tol = "numerics.accuracy" if acc else "numerics.rtol and numerics.atol"
    N = "numerics.accuracy (it sets N)" if acc else "numerics.N"
    damp = "model.damping.viscous, or model.damping.kelvin_voigt for the stiff high modes"
    if status in (-3, -4):  # repeated error-test or convergence failures
        mo = max_order or 5
        cap = (f"set numerics.max_order: 2 (BDF 3-5 are unstable for lightly damped modes; this "
               f"run used {mo}), " if mo > 2 else "")
        return f"{cap}add damping ({damp}), tighten or loosen {tol}, or lower {N}"
    if status == -2:
        return f"loosen {tol} (they are below what double precision can deliver)"
    if status in (-1, "TOO_MUCH_WORK"):
        return f"add damping ({damp}), lower {N}, or output more often (smaller output.every)"
    if status == "PROJECTED_TOO_MUCH_WORK":
        return ("add Kelvin-Voigt damping (model.damping.kelvin_voigt: 0.01 overdamps every "
                f"mode above omega = 2/eta = 200), lower {N} (the highest mode grows like "
                f"N^2), loosen {tol}, or shorten field.program")
    if status == "NONFINITE":
        return f"tighten {tol}, add damping ({damp}), or raise {N}"
    return (f"check initial and field.program; tighten {tol}, add damping ({damp}), or raise "
            f"{N}")


def simulate(sc: Scenario, progress: Callable[[float, float, float], None] | None = None,
             say: Callable[[str], None] | None = None,
             integrated: Callable[[], None] | None = None) -> Simulation:
    """Run a dynamic scenario and find its events (no files written).

    ``progress(tau, alpha_deg, pstar)`` is called during the integration, ``integrated()`` once
    it is over (the CLI closes its progress bar there), ``say(text)`` for status lines.
    """
    from .integrate import IntegrationError, integrate

    say = say or (lambda m: None)
    model, prog, opts, N = build(sc)
    th0, om0, desc = initial_state(sc, N)
    target = sc.numerics.accuracy
    if target is not None:
        # the presets come from the flagship; a scene with sharper shapes needs a larger N
        while space_error(th0, model.grid) > TAIL_FRACTION * target and N < N_MAX:
            N = min(N_MAX, int(np.ceil(1.5 * N / 2) * 2))
            model, prog, opts, N = build(sc, N)
            th0, om0, desc = initial_state(sc, N)
        say(f"accuracy {target:g}: N = {N}, rtol = {opts.rtol:g}, atol = {opts.atol:g}")
    tau_end = float(prog.breakpoints[-1])
    if tau_end <= 0:
        raise ScenarioError(f"{sc.source}: field.program: the last breakpoint must be at tau > 0")
    say(f"integrating {tau_end:g} tau with {opts.integrator.upper()}, N = {N}")

    def run(options, progress=None):
        try:
            return integrate(model, prog, th0[1:-1],
                             omega0=None if model.inertia == "none" else om0[1:-1],
                             tau_end=tau_end, every=float(sc.output.every),
                             options=options, progress=progress)
        except IntegrationError as exc:  # hints in the scenario's own keys
            raise rehint(exc, scenario_hint(exc.status, sc, options.max_order)) from None

    try:
        res = run(opts, progress)
    finally:
        if integrated is not None:
            integrated()
    sim = Simulation(result=res, initial=desc, accuracy=target,
                     model_desc=f"inertia {model.inertia}, c = {model.c_visc:g}, "
                                f"eta = {model.eta:g}, extensible {sc.beam.extensible}")
    say("identifying events against the static branches")
    _events(sim, sc, prog, N, model)
    sim.windows = dense_windows(model, prog, res, sim.snaps, sim.final_static)
    if sc.numerics.error_estimate:
        say("estimating the error (rerun at rtol / 10)")
        tight = replace(opts, rtol=max(opts.rtol / 10.0, 1e-14), atol=opts.atol / 10.0,
                        atol_omega=None if opts.atol_omega is None else opts.atol_omega / 10.0)
        res2 = run(tight)
        sim.estimates = _estimate(res, res2, model.grid, sim.snaps,
                                  locate_snaps(model, prog, res2))
        sim.error_estimate = sim.estimates["error_estimate"]
    return sim


#: dense output through a snap: at least this many samples per period of the first mode of
#: the state it settles on, on top of the solver's own steps
DENSE_PER_PERIOD = 64


def dense_windows(model, prog, res, snaps, final=None) -> list[dict]:
    """Dense samples of each snap window (:func:`snap_windows`): the solver's own steps inside
    it, plus uniform samples at 1/DENSE_PER_PERIOD of the first-mode period of the final
    state (of the initial one when the run ends away from equilibrium), all from the solver's
    interpolant; one dict per window with the keys of :func:`hmdyn.integrate.sample` and
    ``spacing`` (the largest gap between samples)."""
    from .integrate import sample

    if not snaps or res.steps is None:
        return []
    th = final["theta"] if final is not None else res.theta[0]
    P, a = res.pstar[-1] * res.S / 3.0, np.radians(res.alpha_deg[-1])
    try:
        w = model.frequencies(th[1:-1], P, a)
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


def _estimate(res, res2, grid, snaps, snaps2=None) -> dict:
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
        one the work-precision study (hmdyn.workprecision) measures against a converged reference.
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


def _branch_before(beam, res, k0: int, known: str | None, tol: float = 0.05):
    """The branch the beam was on before output ``k0``: walk back until the state matches one.

    Near a fold the state lags behind the vanished branch, so the output just before a snap
    may match nothing; earlier outputs do.
    """
    if known:
        return known, 0.0
    back = 1
    best = ("", np.inf)
    while k0 - back >= 0 and back <= 512:
        k = k0 - back
        lab, d = statics.closest_branch(beam, float(res.alpha_deg[k]), float(res.pstar[k]),
                                        res.theta[k])
        if d < tol:
            return lab, d
        best = min(best, (lab, d), key=lambda x: x[1])
        back *= 2
    return best


def _events(sim: Simulation, sc: Scenario, prog, N: int, model):
    res = sim.result
    beam = sc.beam
    pts = prog.points
    # the settled state: the discrete equilibrium at the final field nearest the final state
    aF, pF = float(res.alpha_deg[-1]), float(res.pstar[-1])
    grid = BeamGrid(N)
    sysF = statics.Collocation(beam, grid, alpha=np.radians(aF), param="P")
    try:
        uF = statics.newton(sysF, res.theta[-1][1:-1], pstar_to_P(pF, beam.S))
        labF, dF = statics.closest_branch(beam, aF, pF, grid.full(uF))
        sim.final_static = {"branch": labF, "theta": grid.full(uF),
                            "error": float(np.max(np.abs(res.theta[-1] - grid.full(uF)))),
                            "theta_L": float(grid.E[-1] @ uF), "match": dF}
    except Exception:  # noqa: BLE001 - a state far from any equilibrium (still moving)
        sim.final_static = None
    known = sc.initial.branch
    for ev in locate_snaps(model, prog, res):
        k0, kp, k1 = ev["k"]
        lab_from, d_from = _branch_before(beam, res, k0, known)
        ke = min(k1 + 1, len(res.tau) - 1)
        lab_to, d_to = statics.closest_branch(beam, float(res.alpha_deg[ke]),
                                              float(res.pstar[ke]), res.theta[ke])
        if d_from > 0.05:  # the run started away from every equilibrium: no branch was left
            lab_from = "none"
        if lab_from == lab_to:  # a disturbance that died out on the same branch: not a snap
            continue
        sim.snaps.append({"tau": ev["tau"], "alpha_deg": ev["alpha_deg"], "pstar": ev["pstar"],
                          "tau_peak": ev["tau_peak"], "branch_from": lab_from,
                          "branch_to": lab_to, "match_from": d_from, "match_to": d_to})
        known = lab_to
    # static branches followed along the program: the one left and the one settled on
    if sc.initial.branch and len(pts) > 1:
        lab = sc.initial.branch
        try:
            sim.tracks[lab] = statics.track_program(beam, N, pts, res.theta[0])
        except statics.ContinuationError:
            pass
    if sim.final_static is not None and len(pts) > 1:
        lab = sim.final_static["branch"]
        if lab not in sim.tracks:
            try:
                sim.tracks[lab] = statics.track_program(beam, N, pts, sim.final_static["theta"],
                                                        reverse=True)
            except statics.ContinuationError:
                pass
    # settling: from when on theta_L stays within SETTLE_TOL of the branch it ends on (followed
    # along the program, so a beam that rings down while the field still moves counts as
    # settled once it rides the moving equilibrium)
    if sim.final_static is not None:
        sim.settle = settle_time(model, prog, res, sim.final_static,
                             sim.tracks.get(sim.final_static["branch"]))


def summary(sim: Simulation, sc: Scenario) -> list[str]:
    """Human-readable lines: the accuracy and its verdict first, then the solver work, each snap
    (with its timing uncertainty) next to the static fold, settling."""
    r = sim.result
    e = sim.estimates
    lines = [f"{sc.name}: {r.integrator.upper()}, N = {r.N}, rtol = {r.rtol:g}, atol = {r.atol:g},"
             f" max order {r.max_order}; {sim.model_desc}"]
    if e:
        verdict = ""
        if sim.accuracy is not None:
            verdict = (f"; accuracy target {sim.accuracy:g} rad: met"
                       if e["accuracy"] <= sim.accuracy
                       else f"; accuracy target {sim.accuracy:g} rad: NOT met; set numerics N "
                            "and rtol yourself (raise N if the spatial part dominates, else "
                            "lower rtol)")
        lines.append(f"  accuracy {e['accuracy']:.1e} rad (a-posteriori: rerun at rtol / 10 and "
                     f"the Chebyshev tail){verdict}")
        snap = {"alpha": f", snap angle {e['snap']:.1e} rad of alpha",
                "pointwise": f", snap window (constant alpha) {e['snap']:.1e}",
                "none": ""}.get(e["snap_measure"], f", snaps {e['snap']:.1e}")
        lines.append(f"    its parts: away from the snaps {e['smooth']:.1e}{snap}, final state "
                     f"{e['final']:.1e}, spatial {e['space']:.1e} rad")
        if e["snap_measure"] == "alpha":
            lines.append(f"    inside a snap window theta_L differs by up to "
                         f"{e['time_max']:.1e} rad: the snap's timing uncertainty times the "
                         "tip speed, not an accuracy")
    elif sim.accuracy is not None:
        lines.append(f"  accuracy target {sim.accuracy:g} rad: not checked "
                     "(numerics.error_estimate is off)")
    lines += [f"  start: {sim.initial}",
              f"  integrated tau 0..{r.tau[-1]:g} in {r.wall_time:.3f} s ({r.n_steps} steps, "
              f"{r.n_rhs} RHS, {r.n_jac} Jacobians)"
              + (f"; tolerances relaxed up to {r.relax:g}x through {r.relaxed_tau:.1f} tau of "
                 "ring-down" if r.relax > 1.0 else "")
              + (f"; at rest on a stable equilibrium through {r.rest_tau:.1f} tau of holds "
                 "(not integrated)" if r.rest_tau > 0 else "")]
    def pm(key):  # the onset's uncertainty in one quantity, shown where it moves
        d = e.get(key, float("nan"))
        return f" +- {d:.1e}" if np.isfinite(d) and (d > 0 or key == "onset_tau") else ""

    for s in sim.snaps:
        line = (f"  snap {s['branch_from']} -> {s['branch_to']} at tau = {s['tau']:.4f}"
                f"{pm('onset_tau')}: alpha = {s['alpha_deg']:.5f}{pm('onset_alpha_deg')} deg, "
                f"P* = {s['pstar']:.6g}{pm('onset_pstar')}")
        tr = sim.tracks.get(s["branch_from"])
        if tr is not None and tr.fold is not None:
            f = tr.fold
            line += (f"; static fold of {s['branch_from']} at alpha = {f['alpha_deg']:.3f} deg,"
                     f" P* = {f['pstar']:.6g} (tau = {f['tau']:.2f}); the snap lags the fold by "
                     f"{s['tau'] - f['tau']:.2f} tau")
        lines.append(line)
    if not sim.snaps:
        lines.append("  no snap (the kinetic energy never rose above its quasi-static level)")
    if sim.final_static is not None:
        fs = sim.final_static
        st = f"settled by tau = {sim.settle['tau']:.2f}" if sim.settle else "NOT settled"
        lines.append(f"  {st} on {fs['branch']}: final state vs the static equilibrium "
                     f"{fs['error']:.2e} rad (nodal max)")
    return lines


def _progress_bar(sc: Scenario, enabled: bool):
    """A tqdm bar over tau with the current field; it appears only after 2 s."""
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    tau_end = sc.field.program[-1].tau
    # leave=True: closing the bar ends its line, so the next message starts on a line of its
    # own (a cleared bar left the cursor inside a line that a wrapped bar had overrun)
    bar = tqdm(total=tau_end, unit="tau", delay=2.0, leave=True, dynamic_ncols=True,
               bar_format="{l_bar}{bar}| tau {n:.1f}/{total:.0f} [{elapsed}<{remaining}] "
                          "{postfix}")

    def tick(tau, alpha_deg, pstar):
        bar.n = min(float(tau), tau_end)
        bar.set_postfix_str(f"alpha={alpha_deg:.2f} deg P*={pstar:.5g}", refresh=False)
        bar.update(0)  # draws only once the delay has passed (close() draws the final state)

    return tick, bar.close
