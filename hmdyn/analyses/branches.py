"""``analysis: branches``: the equilibrium branches B1..B5 of Eq. 18 at one or more field angles.

File layout (one angle):

- ``/branches/<B1..B5>/{pstar, P, theta_L, dx, dy, energy, min_eig, stable}``: along the
  branch, ordered away from where it is born; ``stable`` is 1 where the smallest eigenvalue
  ``min_eig`` of the second variation is positive;
- ``/branches/<B>/{n_unstable, theta, x, y}``: negative eigenvalues, the shape theta at the
  N+1 Chebyshev nodes, the centerline; attributes ``alpha_deg, S, extensible, label``;
- ``/folds/{kind, pstar, P, theta_L, dx, dy, alpha_deg, branches}``: the critical points
  ("fold" or "pitchfork") ordered by P*, and the branches that meet there.

With several angles the same groups sit under ``/diagrams/d00, d01, ...`` (attribute
``alpha_deg``). Root attributes: provenance (:func:`hmdyn.results.io.provenance`), ``name, analysis,
source, S, slenderness, extensible, time_scale_s, N, wall_time``.
"""

from __future__ import annotations

import time

from .. import statics
from ..errors import ScenarioError
from ..model.physics import deg_text, pstar_to_P
from ..scenario.checks import branches as validate  # its keys' checks, run by the loader
from ..scenario.scenario_type import Scenario
from ._static import (
    WALL_TIME,
    N_of,
    beam_groups,
    check_resolution,
    diagrams_tree,
    fmt_cp,
    guarded,
    root_attrs,
)

__all__ = ["validate", "compute", "check", "figures", "WALL_TIME", "diagrams"]



def compute(sc: Scenario, say=None):
    """The branch diagrams' tree and summary lines."""
    return guarded(diagrams, sc, say)


def diagrams(sc: Scenario, say=None):
    """:func:`compute` without the failure hint in the scenario's keys (for callers that name
    their own settings, as ``hmdyn branches`` its flags)."""
    say = say or (lambda msg: None)
    beam = sc.beam
    summary: list[str] = []
    lo, hi = sc.pstar_window()
    N = N_of(sc, pstar_to_P(hi, beam.S))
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
        if not beam.uniform:
            summary.append(f"  magnetization: {beam.magnetization.describe()} (labels by "
                           "birth: R from rest, F<k>a/b in a fold, P<k>+/- in a pitchfork)")
        for c in d.critical:
            summary.append("  " + fmt_cp(c) + f"  [{', '.join(c.branches)}]")
        for lab in d.labels():
            b = d.branches[lab]
            st = b.stable
            state = "stable" if st.all() else "unstable" if not st.any() else "mixed"
            summary.append(f"  {lab}: {len(b.P)} points, P* {b.pstar.min():.5f}.."
                           f"{b.pstar.max():.5f}, {state}")
    if labels:
        _check_labels(sc, labels, found, summary)
    tree = diagrams_tree(diags)
    tree.setdefault("@attrs", {})
    tree["@attrs"].update(root_attrs(sc, N=N))
    tree.update(beam_groups(beam, N))
    return tree, summary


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


def check(sc: Scenario, tree: dict, say=None) -> None:
    """An explicit ``numerics.N`` must resolve the diagram."""
    check_resolution(sc, tree, diagrams, say)


def figures(tree: dict, which, sc: Scenario) -> dict:
    """``{plot: Figure}``: theta_L, dx, dy, energy, min_eig against the load (``output.axis``),
    the shapes, the tip path, of the branches the scenario keeps (``branches``)."""
    from ..results import plots

    labels, axis = sc.get("branches"), sc.output.axis
    out = {}
    for w in which:
        if w == "shapes":
            out[w] = plots.plot_shapes(tree, axis, labels)
        elif w == "tip_path":
            out[w] = plots.plot_branch_tip_path(tree, labels)
        else:
            out[w] = plots.plot_branches(tree, w, axis, labels)
    return out
