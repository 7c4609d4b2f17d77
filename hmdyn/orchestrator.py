"""One run: scenario -> computation -> result file -> figures. Picklable, no global state.

:func:`run` is the unit a parameter sweep distributes (e.g. with Dask): it takes a validated
:class:`~hmdyn.scenario.Scenario` and an output folder and returns a :class:`RunOutput`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import io, statics
from .physics import P_to_pstar, deg_text, pstar_to_P
from .scenario import Scenario, ScenarioError

__all__ = ["RunOutput", "run", "prepare", "compute_static", "check_resolution"]


@dataclass
class RunOutput:
    """What a run wrote and what it says about itself."""

    h5: Path
    figures: list[Path] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)


def _N(sc: Scenario, P_max: float) -> int:
    return int(sc.get("numerics.N") or statics.auto_N(P_max))


def _root_attrs(sc: Scenario, **extra) -> dict:
    return io.provenance(sc.text, name=sc.name, analysis=sc.analysis, source=sc.source,
                         S=sc.beam.S, slenderness=sc.beam.slenderness,
                         extensible=sc.beam.extensible, time_scale_s=_time_scale(sc), **extra)


def _time_scale(sc: Scenario):
    """Seconds per unit tau when the scenario gives a physical beam with a density."""
    return sc.physical.time_scale if sc.physical is not None else None


def _fmt_cp(c) -> str:
    return (f"{c.kind:9s} P* = {c.pstar:.8f}  P = {c.P:.6f}  theta_L = {c.theta_L:+.5f}  "
            f"(dx, dy) = ({c.dx:.5f}, {c.dy:+.5f})")


def compute_static(sc: Scenario, progress: Callable[[str], None] | None = None):
    """The result tree and summary lines of a static scenario (branches, fold_locus, family)."""
    say = progress or (lambda msg: None)
    try:
        return _compute_static(sc, say)
    except statics.ContinuationError as exc:
        at = f" (alpha = {deg_text(sc.alphas_deg[0])} deg)" if len(sc.alphas_deg) == 1 else ""
        raise statics.ContinuationError(static_failure(f"{exc}{at}", sc)) from None


def static_failure(msg: str, sc: Scenario | None = None, flags: dict | None = None) -> str:
    """A static continuation failure with what to try, in the settings of its context: the
    scenario's keys, or the command's ``flags`` (``{"N": "--N", "window": "--pstar-max",
    "alpha": "--alpha"}``)."""
    if sc is not None:
        names = {"N": "numerics.N", "alpha": "field.alpha_deg",
                 "window": "field.P" if sc.get("field.P") else "field.pstar"}
        if sc.analysis == "fold_locus":
            names["window"] = None
    else:
        names = flags
    tries = [f"a larger {names['N']}"]
    if names.get("window"):
        tries.append(f"a smaller {names['window']}")
    tries.append(f"another {names['alpha']}")
    return f"static continuation failed: {msg}. Try: {', '.join(tries[:-1])} or {tries[-1]}"


def _compute_static(sc: Scenario, say):
    beam = sc.beam
    summary: list[str] = []
    if sc.analysis == "branches":
        lo, hi = sc.pstar_window()
        N = _N(sc, pstar_to_P(hi, beam.S))
        labels = sc.get("branches")
        diags, found = [], []
        for a in sc.alphas_deg:
            say(f"branch diagram at alpha = {deg_text(a)} deg")
            t0 = time.perf_counter()
            d = statics.branch_diagram(beam, a, hi, N=N)
            if labels:
                found.append((a, d.labels()))
                d.branches = {k: v for k, v in d.branches.items() if k in labels}
            diags.append(d)
            summary.append(f"alpha = {deg_text(a)} deg, L/h = {beam.slenderness:.4g} "
                           f"(S = {beam.S:.6g}), P* in [0, {hi:g}]: branches "
                           f"{', '.join(d.labels())} ({time.perf_counter() - t0:.2f} s)")
            for c in d.critical:
                summary.append("  " + _fmt_cp(c) + f"  [{', '.join(c.branches)}]")
            for lab in d.labels():
                b = d.branches[lab]
                st = b.stable
                state = "stable" if st.all() else "unstable" if not st.any() else "mixed"
                summary.append(f"  {lab}: {len(b.P)} points, P* {b.pstar.min():.5f}.."
                               f"{b.pstar.max():.5f}, {state}")
        if labels:
            _check_labels(sc, labels, found, summary)
        if len(diags) == 1:
            tree = io.diagram_tree(diags[0])
        else:
            tree = {"diagrams": {f"d{i:02d}": io.diagram_tree(d) for i, d in enumerate(diags)}}
        tree.setdefault("@attrs", {})
        tree["@attrs"].update(_root_attrs(sc, N=N))
        return tree, summary
    if sc.analysis == "fold_locus":
        alphas = sc.alphas_deg
        N = int(sc.get("numerics.N") or statics.DEFAULT_N)
        say(f"fold locus at {len(alphas)} angles")
        t0 = time.perf_counter()
        cps = statics.fold_locus(beam, alphas, mode=1, N=N)
        summary.append(f"first-fold locus, L/h = {beam.slenderness:.4g}: {len(cps)} of "
                       f"{len(alphas)} angles ({time.perf_counter() - t0:.2f} s)")
        for c in cps:
            summary.append(f"  alpha = {c.alpha_deg:7.2f} deg  " + _fmt_cp(c))
        tree = {"@attrs": _root_attrs(sc, N=N), "fold_locus": io.locus_tree(cps)}
        return tree, summary
    if sc.analysis == "family":
        return _family(sc, say)
    if sc.analysis == "verify":
        return _verify(sc, say)
    raise ValueError(f"not a static analysis: {sc.analysis}")


def _check_labels(sc: Scenario, labels, found, summary):
    """``branches:`` names labels: refuse one that matches no branch at any angle (the file
    would hold an empty or partial diagram), note one missing at some angles."""
    anywhere = {lab for _, labs in found for lab in labs}
    lost = [lab for lab in labels if lab not in anywhere]
    if lost:
        at = "; ".join(f"alpha = {deg_text(a)} deg: {', '.join(labs) or 'none'}"
                       for a, labs in found)
        raise ScenarioError(f"{sc.source}: branches: {', '.join(lost)} matched no branch "
                            f"(found: {at}); list only branches that exist")
    for a, labs in found:
        missing = [lab for lab in labels if lab not in labs]
        if missing:
            summary.append(f"  note: {', '.join(missing)} not found at alpha = {deg_text(a)} "
                           "deg")


def _family(sc: Scenario, say):
    from .physics import Beam

    fam = sc.data["family"]
    lab = fam["branch"]
    frac = fam["stop_fraction"]
    lo, hi = sc.pstar_window() if (sc.get("field.pstar") or sc.get("field.P")) else (0.0, None)
    slend = fam.get("slenderness")
    if slend:
        beams = [Beam(12.0 * s * s, sc.beam.extensible) for s in slend["values"]]
        alphas = [sc.alphas_deg[0]] * len(beams)
        sweep = "slenderness"
    else:
        beams = [sc.beam] * len(sc.alphas_deg)
        alphas = list(sc.alphas_deg)
        sweep = "alpha_deg"
    # a P window is stated in P when the scenario gives P: keep P fixed across slendernesses
    use_P = sc.get("field.P") is not None
    starts = [None] * len(alphas)
    if lab == "B3" and sweep == "alpha_deg":  # one fold-locus continuation serves every angle
        N0 = int(sc.get("numerics.N") or statics.DEFAULT_N)
        loc = {c.alpha_deg: c for c in statics.fold_locus(sc.beam, alphas, N=N0)}
        starts = [loc.get(a) for a in alphas]
    out, summary = [], []
    for beam, a, start in zip(beams, alphas, starts, strict=True):
        say(f"{lab} at alpha = {deg_text(a)} deg, L/h = {beam.slenderness:.4g}")
        pmax = None
        if hi is not None:
            pmax = P_to_pstar(pstar_to_P(hi, sc.beam.S), beam.S) if use_P else hi
        N = int(sc.get("numerics.N") or statics.DEFAULT_N) if start else _N(
            sc, pstar_to_P(pmax, beam.S) if pmax else 80.0)
        b = statics.trace_branch(beam, a, lab, pstar_max=pmax, stop_fraction=frac, N=N,
                                 start=start)
        out.append(b)
        summary.append(f"{lab} alpha = {deg_text(a)} deg, L/h = {beam.slenderness:.4g}: P* "
                       f"{b.pstar.min():.5f}..{b.pstar.max():.5f}, theta_L {b.theta_L[0]:+.4f}"
                       f"..{b.theta_L[-1]:+.4f}, tip ({b.dx[-1]:.4f}, {b.dy[-1]:+.4f})")
    tree = {"@attrs": _root_attrs(sc, branch=lab, stop_fraction=frac),
            "family": io.family_tree(out, sweep)}
    if fam["workspace"]:
        tree["workspace"] = {
            "lower": {"alpha_deg": np.array(alphas), "dx": np.array([b.dx[0] for b in out]),
                      "dy": np.array([b.dy[0] for b in out]),
                      "pstar": np.array([b.pstar[0] for b in out])},
            "upper": {"alpha_deg": np.array(alphas), "dx": np.array([b.dx[-1] for b in out]),
                      "dy": np.array([b.dy[-1] for b in out]),
                      "pstar": np.array([b.pstar[-1] for b in out])},
        }
    return tree, summary


def _verify(sc: Scenario, say):
    from . import stability
    from .dynamics import rehint, scenario_hint
    from .integrate import IntegrationError

    lo, hi = sc.pstar_window()
    ver = sc.data["verify"]
    pst = ver.get("pstar")
    diags, rows, summary = [], [], []
    for a in sc.alphas_deg:
        say(f"branch diagram at alpha = {deg_text(a)} deg")
        d = statics.branch_diagram(sc.beam, a, hi, N=_N(sc, pstar_to_P(hi, sc.beam.S)))
        diags.append(d)
        try:
            rows += stability.verify_diagram(d, samples=ver["samples"],
                                             amplitude=ver["amplitude"],
                                             pstars=pst["values"] if pst else None, say=say)
        except IntegrationError as exc:  # hints in this scenario's keys
            raise rehint(exc, scenario_hint(exc.status, sc)) from None
    summary.append(f"stability by perturbation (amplitude {ver['amplitude']:g} rad), marginal "
                   f"when |predicted rate| < {stability.MARGIN:g}:")
    summary.append(f"  {'alpha':>6s} {'P*':>9s} {'branch':6s} {'min_eig':>9s} {'predicted':>10s} "
                   f"{'perturbation':>12s} {'rate':>9s} {'ends on':>7s} agree")
    for v in rows:
        agree = "marginal" if v.marginal else "yes" if v.agree else "NO"
        summary.append(f"  {deg_text(v.alpha_deg):>6s} {v.pstar:9.5f} {v.branch:6s} "
                       f"{v.min_eig:9.3g} {v.predicted_rate:+10.4g} {v.perturbation:>12s} "
                       f"{v.rate:+9.4g} {v.ends_on:>7s} {agree}")
    bad = [v for v in rows if not v.agree]
    summary.append(f"  disagreements: {len(bad)} of {len(rows)}"
                   + "".join(f"; {v.branch} at alpha {deg_text(v.alpha_deg)}, P* {v.pstar:.5g}"
                             for v in bad))
    tree = io.diagram_tree(diags[0]) if len(diags) == 1 else {
        "diagrams": {f"d{i:02d}": io.diagram_tree(d) for i, d in enumerate(diags)}}
    tree.setdefault("@attrs", {}).update(_root_attrs(sc))
    tree["verify"] = io.verify_tree(rows, stability.MARGIN)
    return tree, summary


def _with_N(sc: Scenario, N: int | None) -> Scenario:
    import copy
    import dataclasses

    data = copy.deepcopy(sc.data)
    data["numerics"]["N"] = N
    return dataclasses.replace(sc, data=data)


def check_resolution(sc: Scenario, tree: dict, progress=None):
    """Refuse a static result whose explicit ``numerics.N`` does not resolve it
    (:func:`hmdyn.accuracy.unresolved`), naming an N that does; no file is written."""
    from .accuracy import unresolved
    from .preflight import static_N, window_max

    N = int(sc.get("numerics.N"))
    auto = static_N(_with_N(sc, None), window_max(sc))
    why = unresolved(tree, N, auto, lambda n: compute_static(_with_N(sc, n))[0],
                     "numerics.N", sep=": ", say=progress)
    if why:
        raise ScenarioError(f"{sc.source}: numerics.N: {why}")
    if sc.analysis == "fold_locus" and auto > N:
        # the locus continuation stops where the shapes outgrow the grid (hmdyn.statics): an
        # angle it did not reach at this N but reaches at the automatic one is lost to N
        got, want = len(tree["fold_locus"]["pstar"]), len(sc.alphas_deg)
        if got < want:
            more = len(compute_static(_with_N(sc, auto))[0]["fold_locus"]["pstar"])
            if more > got:
                raise ScenarioError(
                    f"{sc.source}: numerics.N: {N} reaches the fold at {got} of {want} angles, "
                    f"N = {auto} at {more}: remove numerics.N (automatic) or set numerics.N: "
                    f"{auto}")


def prepare(sc: Scenario, outdir: str | Path | None = None):
    """Everything :func:`run` checks before the work starts, and nothing else: the pre-flight
    that ``hmdyn check`` makes too (:func:`hmdyn.preflight.preflight`), so check says yes
    exactly when run would start. Returns the run's :class:`~hmdyn.preflight.Estimate`."""
    from .preflight import preflight

    return preflight(sc)


def run(sc: Scenario, outdir: str | Path, *, progress: Callable[[str], None] | None = None,
        figures: bool = True) -> RunOutput:
    """Run a scenario; write ``outdir/<name>.h5`` and its figures as one set.

    The output folder is checked before the computation (:class:`hmdyn.outputs.ResultSet`):
    it must be a folder, or one that can be made, in which files can be written. The files are
    written into a staging folder inside it and moved into place together at the end, so an
    exception or an interrupt leaves ``outdir`` as it was.

    Parameters
    ----------
    sc : Scenario
    outdir : path
    progress : callable, optional
        Receives short status strings (the CLI shows them).
    figures : bool
        Draw the PNGs the scenario asks for.

    Raises
    ------
    hmdyn.outputs.OutputFolderError
        The output folder cannot be used (before any work).
    hmdyn.outputs.OutputWriteError
        Writing failed (a full disk, a read-only file system, no permission).
    """
    from . import outputs

    prepare(sc, outdir)  # the scenario's pre-flight (as hmdyn check), before the folder's
    with outputs.ResultSet(outdir, sc.name) as rs:
        out = _run_into(sc, rs.dir, progress, figures)
        rs.commit()
    out.h5 = rs.final(out.h5)
    out.figures = [rs.final(f) for f in out.figures]
    return out


def _run_into(sc: Scenario, outdir: Path, progress, figures: bool) -> RunOutput:
    t0 = time.perf_counter()
    if sc.analysis == "dynamics":
        from . import dynamics

        return dynamics.run(sc, outdir, progress=progress, figures=figures)
    tree, summary = compute_static(sc, progress)
    if sc.get("numerics.N"):
        check_resolution(sc, tree, progress)
    tree["@attrs"]["wall_time"] = time.perf_counter() - t0
    h5 = io.write_tree(outdir / f"{sc.name}.h5", tree)
    out = RunOutput(h5=h5, summary=summary)
    if figures:
        from . import plots

        out.figures = plots.draw(h5, outdir, sc.name, sc.get("output.plots"),
                                 axis=sc.get("output.axis", "pstar"),
                                 dpi=sc.get("output.dpi", 150), labels=sc.get("branches"))
    return out
