"""The dynamic run of a scenario: scenario -> model, field program, options and initial state ->
integrator -> events -> :class:`~hmdyn.dynamics.simulation.Simulation`.

:func:`simulate` is a pure function of a validated scenario (picklable, no global state); it
returns the integrator's :class:`~hmdyn.dynamics.solver_options.DynamicResult` together with the
events found in it (snaps between static branches, settling) and the static branches followed
along the field program (:mod:`hmdyn.dynamics.simulation`). Not an analysis of its own: the
``dynamics`` analysis (:mod:`hmdyn.analyses.dynamics`) writes what it returns, ``verify`` and
the sweeps' cells use it too, and its failures name the scenario's keys (:func:`scenario_hint`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import statics
from ..dynamics.events import (
    SETTLE_TOL,
    SNAP_FRACTION,
    WINDOW_BEFORE,
    WINDOW_FRACTION,
    crossing,
    detect_snaps,
    locate_snaps,
    motion,
    running_max,
    snap_windows,
    step_motion,
)
from ..dynamics.response import periodic_response
from ..dynamics.simulation import (
    Simulation,
    dense_windows,
    estimate,
    identify_events,
    space_error,
)
from ..errors import ScenarioError
from ..model.cheb import BeamGrid, grid_for
from ..model.physics import deg_text
from ..scenario.resolve import DEFAULTS, N_MAX, TAIL_FRACTION, field_program, numerics
from ..scenario.scenario_type import Scenario

__all__ = ["simulate", "build", "initial_state", "off_start", "summary", "rehint", "scenario_hint",
           # re-exported from where they live (hmdyn.scenario.resolve, hmdyn.dynamics.simulation
           # and hmdyn.dynamics.events)
           "DEFAULTS", "N_MAX", "TAIL_FRACTION", "numerics", "field_program", "Simulation",
           "dense_windows", "space_error", "SETTLE_TOL", "SNAP_FRACTION", "WINDOW_BEFORE",
           "WINDOW_FRACTION", "crossing", "detect_snaps", "locate_snaps", "motion",
           "running_max", "snap_windows", "step_motion"]


def build(sc: Scenario, N: int | None = None, program=None):
    """``(model, program, options, N)`` of a dynamic scenario (N overrides the scenario's;
    ``program``: its field program when already built, :func:`field_program`)."""
    from ..dynamics.integrate import SolverOptions
    from ..model.beam_model import BeamModel

    num = sc.numerics
    N0, rtol, atol = numerics(sc)
    N = int(N or N0)  # default = hmdyn.model.beam_model.DEFAULT_N (tests check they agree)
    dmp = sc.model.damping
    model = BeamModel(sc.beam, grid_for(sc.beam, N), inertia=sc.model.inertia,
                      c_visc=float(dmp.viscous), eta=float(dmp.kelvin_voigt))
    prog = field_program(sc) if program is None else program
    relax = 1.0
    if num.accuracy is not None:  # the study's ring-down schedule, where it chose one
        from ..dynamics import accuracy

        relax = accuracy.relax_for(float(num.accuracy), num.integrator)
    opts = SolverOptions(integrator=num.integrator, rtol=rtol, atol=atol,
                         max_order=num.max_order or DEFAULTS["max_order"], relax=relax)
    return model, prog, opts, N


def initial_state(sc: Scenario, N: int, program=None, cache=None):
    """``(theta_full, omega_full, description)`` on the grid of degree N (per segment of a
    programmed magnetization; ``program``: the field program, whose field at tau = 0 a start on
    a branch takes when neither the scenario nor its breakpoints give one: a drive table's
    first row; ``cache``: the run's :class:`~hmdyn.statics.DiagramCache`)."""
    ini = sc.initial
    grid = grid_for(sc.beam, N)
    z, rest = grid.zeta, np.zeros(grid.n_nodes)
    if ini.branch:
        a, p = ini.alpha_deg, ini.pstar  # as given, else the program's first breakpoint's
        if a is None or p is None:
            prog = field_program(sc) if program is None else program
            a = float(prog.alpha_deg(0.0)) if a is None else a
            p = float(prog.pstar(0.0)) if p is None else p
        try:
            th = statics.equilibrium(sc.beam, a, p, ini.branch, N=N, cache=cache)
        except ValueError as exc:
            raise ScenarioError(f"{sc.source}: initial.branch: {exc}") from None
        return th, rest, (f"static {ini.branch} at alpha = {deg_text(a)} deg, "
                          f"P* = {p:g}{_in_mT(sc, p)}" + (off_start(sc, program) or ""))
    if ini.imperfection is not None:
        amp = float(ini.imperfection)
        # first clamped-free mode shape of the rotation: theta(0) = 0, theta'(1) = 0
        return amp * np.sin(0.5 * np.pi * z), rest, f"straight, tip imperfection {amp:g}"
    from ..scenario.restart import restart_state

    src = Path(ini.from_path)
    th, om, zeta, tau = restart_state(sc)  # each kind of bad file is its own one-line error
    if zeta.shape != z.shape or not np.array_equal(zeta, z):
        # another resolution (or other segments): interpolate the Chebyshev data
        try:
            old = BeamGrid.from_zeta(zeta)
        except ValueError as exc:
            raise ScenarioError(f"{sc.source}: initial.from: {src}: /grid/zeta: {exc}") from None
        th, om = old.interp(th, z), old.interp(om, z)
    return th, om, f"last state of {src.name} (tau = {tau:g} there)"


def off_start(sc: Scenario, program=None) -> str | None:
    """``"; NOT the program's start ..."`` when ``initial.alpha_deg``/``initial.pstar`` put the
    starting equilibrium at another field than the program's at tau = 0 (the field then jumps
    there and the beam starts away from equilibrium), else None (also when neither is given:
    the start is then the program's own)."""
    ini, given = sc.initial, sc.data.get("initial") or {}
    if ini is None or ini.branch is None or (given.get("alpha_deg") is None
                                             and given.get("pstar") is None):
        return None
    prog = field_program(sc) if program is None else program
    a0, p0 = float(prog.alpha_deg(0.0)), float(prog.pstar(0.0))
    a = a0 if ini.alpha_deg is None else ini.alpha_deg
    p = p0 if ini.pstar is None else ini.pstar
    if abs(a - a0) <= 1e-12 * max(abs(a0), 1.0) and abs(p - p0) <= 1e-12 * max(p0, 1e-300):
        return None
    return (f"; NOT the program's start (alpha = {deg_text(a0)} deg, P* = {p0:g}): the field "
            "jumps there at tau = 0 and the beam starts away from equilibrium (remove "
            "initial.alpha_deg and initial.pstar to start on the branch at the program's "
            "first field)")


def rehint(exc, hint: str):
    """The :class:`~hmdyn.dynamics.integrate.IntegrationError` ``exc`` with another hint (what to
    try, in the settings the caller's user can change)."""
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
        return (f"loosen {tol} if they are near round-off (below about 1e-12), else tighten "
                f"them; add damping ({damp}), or raise {N}")
    return (f"check initial and field.program; tighten {tol}, add damping ({damp}), or raise "
            f"{N}")


def simulate(sc: Scenario, progress: Callable[[float, float, float], None] | None = None,
             say: Callable[[str], None] | None = None,
             integrated: Callable[[], None] | None = None, program=None) -> Simulation:
    """Run a dynamic scenario and find its events (no files written).

    ``progress(tau, alpha_deg, pstar)`` is called during the integration, ``integrated()`` once
    it is over (the CLI closes its progress bar there), ``say(text)`` for status lines;
    ``program``: the scenario's field program when already built (:func:`field_program`).
    """
    from ..dynamics.integrate import IntegrationError, integrate

    say = say or (lambda m: None)
    cache = statics.DiagramCache()  # the diagrams this run computes, each once
    prog = field_program(sc) if program is None else program
    model, prog, opts, N = build(sc, program=prog)
    th0, om0, desc = initial_state(sc, N, prog, cache)
    if off_start(sc, prog):
        say(f"start: static {sc.initial.branch}{off_start(sc, prog)}")
    target = sc.numerics.accuracy
    if target is not None:
        # the presets come from the flagship; a scene with sharper shapes needs a larger N
        while space_error(th0, model.grid) > TAIL_FRACTION * target and N < N_MAX:
            N = min(N_MAX, int(np.ceil(1.5 * N / 2) * 2))
            model, prog, opts, N = build(sc, N, prog)
            th0, om0, desc = initial_state(sc, N, prog, cache)
        say(f"accuracy {target:g}: N = {N}, rtol = {opts.rtol:g}, atol = {opts.atol:g}")
    tau_end = float(prog.end)
    if tau_end <= 0:
        raise ScenarioError(f"{sc.source}: field.program: the last breakpoint must be at tau > 0")
    from ..model import kernels

    # the integrator's own kernel is the long compile (the others follow in seconds)
    need = ("rhs_inertial",) if opts.integrator == "cvode" else ("residual_inertial",)
    if kernels.cached(need) is False:  # the first run after installation
        say("compiling the numba kernels, once after installation (later runs load them from "
            "numba's cache); the progress bar starts when they are ready")
    say(f"integrating {tau_end:g} tau with {opts.integrator.upper()}, N = {N}")

    def run(options, progress=None):
        try:
            return integrate(model, prog, model.grid.interior(th0),
                             omega0=(None if model.inertia == "none" else
                                     model.grid.interior(om0)),
                             tau_end=tau_end, every=float(sc.output.every),
                             options=options, progress=progress)
        except IntegrationError as exc:  # hints in the scenario's own keys
            raise rehint(exc, scenario_hint(exc.status, sc, options.max_order)) from None

    try:
        res = run(opts, progress)
    finally:
        if integrated is not None:
            integrated()
    sim = Simulation(result=res, initial=desc, accuracy=target, program=prog,
                     model_desc=f"inertia {model.inertia}, c = {model.c_visc:g}, "
                                f"eta = {model.eta:g}, extensible {sc.beam.extensible}"
                                + ("" if sc.beam.uniform else "; magnetization "
                                   + sc.beam.magnetization.describe()))
    say("identifying events against the static branches")
    identify_events(sim, sc.beam, prog, N, model, known=sc.initial.branch, cache=cache)
    sim.windows = dense_windows(model, prog, res, sim.snaps, sim.final_static)
    sim.response = periodic_response(model, prog, res)
    if sc.numerics.error_estimate:
        say("estimating the error (rerun at rtol / 10)")
        tight = replace(opts, rtol=max(opts.rtol / 10.0, 1e-14), atol=opts.atol / 10.0,
                        atol_omega=None if opts.atol_omega is None else opts.atol_omega / 10.0)
        res2 = run(tight)
        # the tighter run's transitions alike: one cut off by the end is no snap
        snaps2 = [e for e in locate_snaps(model, prog, res2) if not e["rising"]]
        sim.estimates = estimate(res, res2, model.grid, sim.snaps, snaps2)
        sim.error_estimate = sim.estimates["error_estimate"]
        if sim.response is not None:  # the steady response's own uncertainty
            r2 = periodic_response(model, prog, res2)
            d = {k: abs(sim.response[k] - r2[k]) for k in ("mean", "amplitude", "phase_deg")}
            d["phase_deg"] = abs((d["phase_deg"] + 180.0) % 360.0 - 180.0)  # across +-180
            sim.response.update({f"{k}_err": v for k, v in d.items()})
    return sim


def _in_s(sc: Scenario, tau: float, fmt: str = ".6g") -> str:
    """`` (t = ... s)`` of a time in tau for a physical beam with a density, else ''."""
    T0 = sc.physical.time_scale if sc.physical is not None else None
    return f" ({tau * T0:{fmt}} s)" if T0 else ""


def _in_mT(sc: Scenario, pstar: float) -> str:
    """`` (|Ba| = ... mT)`` of a P* for a physical beam, else ''."""
    phys = sc.physical
    return f" (|Ba| = {phys.Ba_of_pstar(pstar) * 1e3:.6g} mT)" if phys is not None else ""


def _accuracy_lines(sim: Simulation) -> list[str]:
    e, lines = sim.estimates, []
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
    return lines


def _snap_lines(sim: Simulation, sc: Scenario) -> list[str]:
    e, lines = sim.estimates, []

    def pm(key):  # the onset's uncertainty in one quantity, shown where it moves
        d = e.get(key, float("nan"))
        return f" +- {d:.1e}" if np.isfinite(d) and (d > 0 or key == "onset_tau") else ""

    for s in sim.snaps:
        line = (f"  snap {s['branch_from']} -> {s['branch_to']} at tau = {s['tau']:.4f}"
                f"{pm('onset_tau')}{_in_s(sc, s['tau'])}: alpha = {s['alpha_deg']:.5f}"
                f"{pm('onset_alpha_deg')} deg, P* = {s['pstar']:.6g}{pm('onset_pstar')}"
                f"{_in_mT(sc, s['pstar'])}")
        if np.isfinite(s.get("drive_phase_deg", np.nan)):
            line += f", drive phase {s['drive_phase_deg']:.1f} deg at the onset"
        tr = sim.tracks.get(s["branch_from"])
        if tr is not None and tr.fold is not None:
            f = tr.fold
            line += (f"; static fold of {s['branch_from']} at alpha = {f['alpha_deg']:.3f} deg,"
                     f" P* = {f['pstar']:.6g} (tau = {f['tau']:.2f}); the snap lags the fold by "
                     f"{s['tau'] - f['tau']:.2f} tau{_in_s(sc, s['tau'] - f['tau'], '.3g')}")
        lines.append(line)
    if sim.unfinished is not None:
        lines.append("  " + unfinished_line(sim.unfinished, sc))
    elif not sim.snaps:
        lines.append("  " + no_snap(sim, sc))
    return lines


def unfinished_line(u: dict, sc: Scenario) -> str:
    """The run ends mid-transition (``Simulation.unfinished``): no snap is reported, since
    neither its peak nor where it lands is known; say where it is and how to see the rest."""
    line = (f"unfinished transition: at the run's end (tau = {u['tau']:.4g}{_in_s(sc, u['tau'])}"
            f", alpha = {u['alpha_deg']:.5g} deg, P* = {u['pstar']:.6g}) the beam has left "
            f"{u['branch_from']} and is still moving (kinetic energy {u['motion']:.2e}, ")
    if u["nearest"] is None:
        line += "still rising)"
    else:
        lab, d = u["nearest"]
        line += f"past its peak, {d:.2g} rad from the nearest equilibrium, {lab})"
    f = u["fold"]
    if f is not None:
        line += (f", past the static fold of {u['branch_from']} at alpha = "
                 f"{f['alpha_deg']:.3f} deg, P* = {f['pstar']:.6g} (tau = {f['tau']:.2f})")
    return line + ("; no snap is reported: lengthen field.program (hold the last field "
                   "longer) to see where it lands")


def _response_line(sim: Simulation, sc: Scenario) -> str:
    """The steady response to an oscillation (:mod:`hmdyn.dynamics.response`)."""
    rs = sim.response
    T0 = sc.physical.time_scale if sc.physical is not None else None
    hz = rs["frequency"] / T0 if T0 else None
    head = (f"  periodic response of theta_L at f = {rs['frequency']:.6g} per tau"
            + (f" ({hz:.6g} Hz)" if hz is not None else ""))
    if rs["fit_periods"] == 0:
        return (f"{head}: not measured ({rs['periods']} whole periods after the drive's rise; "
                "it needs two: lengthen field.program)")

    def pm(key):
        d = rs.get(f"{key}_err", np.nan)
        return f" +- {d:.1e}" if np.isfinite(d) else ""

    on = f" about {sim.final_static['branch']}" if sim.final_static else ""
    verdict = ("periodic" if rs["periodic"] else "NOT periodic (lengthen field.program, or a "
               "snap, or a response at another period)")
    return (f"{head}, last {rs['fit_periods']} periods (tau {rs['tau_start']:.6g}.."
            f"{rs['tau_end']:.6g}){on}: mean {rs['mean']:.7g}{pm('mean')} rad, amplitude "
            f"{rs['amplitude']:.6g}{pm('amplitude')} rad, phase {rs['phase_deg']:.2f}"
            f"{pm('phase_deg')} deg against the drive; {verdict}: period-to-period change "
            f"{rs['drift']:.1e} rad")


def summary(sim: Simulation, sc: Scenario) -> list[str]:
    """Human-readable lines: the accuracy and its verdict first, then the solver work, each snap
    (with its timing uncertainty) next to the static fold, settling, or the periodic response
    under an oscillation; times and fields in SI as well for a physical beam."""
    r = sim.result
    lines = [f"{sc.name}: {r.integrator.upper()}, N = {r.N}, rtol = {r.rtol:g}, atol = {r.atol:g},"
             f" max order {r.max_order}; {sim.model_desc}"]
    lines += _accuracy_lines(sim)
    T0 = sc.physical.time_scale if sc.physical is not None else None
    span = f" (0..{r.tau[-1] * T0:.6g} s)" if T0 else ""
    lines += [f"  start: {sim.initial}",
              f"  integrated tau 0..{r.tau[-1]:g}{span} in {r.wall_time:.3f} s ({r.n_steps} "
              f"steps, {r.n_rhs} RHS, {r.n_jac} Jacobians)"
              + (f"; tolerances relaxed up to {r.relax:g}x through {r.relaxed_tau:.1f} tau of "
                 "ring-down" if r.relax > 1.0 else "")
              + (f"; at rest on a stable equilibrium through {r.rest_tau:.1f} tau of holds "
                 "(not integrated)" if r.rest_tau > 0 else "")]
    lines += _snap_lines(sim, sc)
    if sim.response is not None:
        lines.append(_response_line(sim, sc))
    elif sim.final_static is not None:
        fs = sim.final_static
        st = f"settled by tau = {sim.settle['tau']:.2f}" if sim.settle else "NOT settled"
        lines.append(f"  {st} on {fs['branch']}: final state vs the static equilibrium "
                     f"{fs['error']:.2e} rad (nodal max)")
    return lines


def _progress_bar(tau_end: float, enabled: bool):
    """A tqdm bar over tau (up to ``tau_end``) with the current field; it appears only after
    2 s."""
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    bars = []

    def tick(tau, alpha_deg, pstar):
        if not bars:  # made at the first step: its clock (and so its ETA) starts there, not
            # during the initial equilibrium or a first run's compile of the kernels
            # leave=True: closing the bar ends its line, so the next message starts on a line
            # of its own (a cleared bar left the cursor inside a line a wrapped bar overran)
            bars.append(tqdm(total=tau_end, unit="tau", delay=2.0, leave=True,
                             dynamic_ncols=True,
                             bar_format="{l_bar}{bar}| tau {n:.1f}/{total:.0f} "
                                        "[{elapsed}<{remaining}] {postfix}"))
        bar = bars[0]
        bar.n = min(float(tau), tau_end)
        bar.set_postfix_str(f"alpha={alpha_deg:.2f} deg P*={pstar:.5g}", refresh=False)
        bar.update(0)  # draws only once the delay has passed (close() draws the final state)

    def close():
        if bars:
            bars[0].close()

    return tick, close


def no_snap(sim: Simulation, sc: Scenario) -> str:
    """Why a run did not snap, from the statics: where the static fold of the branch it started
    on lies relative to the program (reached too late to leave it, or not at all)."""
    lab = sc.initial.branch if sc.initial is not None else None
    tr = sim.tracks.get(lab) if lab else None
    r = sim.result  # the field where the run ended
    end = (float(r.tau[-1]), float(r.alpha_deg[-1]), float(r.pstar[-1]))
    if tr is not None and tr.fold is not None:
        f = tr.fold
        return (f"no snap: the program reaches the static fold of {lab} at tau = {f['tau']:.2f} "
                f"(alpha = {f['alpha_deg']:.3f} deg, P* = {f['pstar']:.6g}), only "
                f"{end[0] - f['tau']:.3g} tau before it ends, and the beam had not left {lab} "
                "by then (a snap lags its fold): hold the field longer after it")
    if tr is None:
        return "no snap (the kinetic energy never rose above its quasi-static level)"
    where = (f"the static branch {lab}, followed along the program, has no fold in it: it "
             f"exists at every field of the program, so a quasi-static beam stays on it")
    if lab == "B3":  # B3 starts at the first fold (Fig. 8): say where that fold lies
        where += _first_fold_note(sc, *end[1:])
    return f"no snap: {where}"


def _first_fold_note(sc: Scenario, alpha_end: float, pstar_end: float) -> str:
    """Where the first fold (the end of B3, Fig. 8) lies at the program's last field: its P*
    at the last angle and its angle at the last P*, from the fold locus."""
    cps = statics.fold_locus(sc.beam, np.linspace(180.0, 2.0, 90))
    if not cps:
        return ""
    a = np.array([c.alpha_deg for c in cps])
    p = np.array([c.pstar for c in cps])
    note = (f"; at the program's last field (alpha = {deg_text(alpha_end)} deg, P* = "
            f"{pstar_end:g})")
    at = statics.fold_locus(sc.beam, [alpha_end])
    if at:
        note += f" B3 ends at P* = {at[0].pstar:.6g} (its fold)"
    if np.all(np.diff(p) > 0) and p[0] <= pstar_end <= p[-1]:
        note += (f", and at P* = {pstar_end:g} it ends at alpha = about "
                 f"{np.interp(pstar_end, p, a):.1f} deg")
    return note
