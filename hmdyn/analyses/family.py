"""``analysis: family``: one branch traced at several angles or slendernesses (Figs. 2, 4, 9, 10).

File layout: ``/family/c00, c01, ...``, each like a branch group of
:mod:`hmdyn.analyses.branches` (attributes ``alpha_deg, S, slenderness, label``; the group's
attribute ``sweep`` says what varies), and with ``family.workspace: true``
``/workspace/{lower, upper}/{alpha_deg, dx, dy, pstar}`` (the curves where each trajectory
starts and ends). Root attributes as for branches, plus ``branch, stop_fraction``.
"""

from __future__ import annotations

import numpy as np

from .. import statics
from ..model.physics import Beam, P_to_pstar, deg_text, pstar_to_P, slenderness_to_S
from ..results import io
from ..scenario.checks import family as validate  # its keys' checks, run by the loader
from ..scenario.scenario_type import Scenario
from ._static import WALL_TIME, N_of, check_resolution, guarded, root_attrs

__all__ = ["validate", "compute", "check", "figures", "WALL_TIME"]



def compute(sc: Scenario, say=None):
    """The family's tree and summary lines."""
    return guarded(_compute, sc, say or (lambda msg: None))


def _compute(sc: Scenario, say):
    fam = sc.family
    lab = fam.branch
    frac = fam.stop_fraction
    lo, hi = sc.pstar_window() if sc.field.window else (0.0, None)
    slend = fam.slenderness
    if slend:
        beams = [Beam(slenderness_to_S(s), sc.beam.extensible) for s in slend]
        alphas = [sc.alphas_deg[0]] * len(beams)
        sweep = "slenderness"
    else:
        beams = [sc.beam] * len(sc.alphas_deg)
        alphas = list(sc.alphas_deg)
        sweep = "alpha_deg"
    # a P window is stated in P when the scenario gives P: keep P fixed across slendernesses
    use_P = sc.field.window == "P"
    starts = [None] * len(alphas)
    if lab == "B3" and sweep == "alpha_deg":  # one fold-locus continuation serves every angle
        N0 = int(sc.numerics.N or statics.DEFAULT_N)
        loc = {c.alpha_deg: c for c in statics.fold_locus(sc.beam, alphas, N=N0)}
        starts = [loc.get(a) for a in alphas]
    out, summary = [], []
    for beam, a, start in zip(beams, alphas, starts, strict=True):
        say(f"{lab} at alpha = {deg_text(a)} deg, L/h = {beam.slenderness:.4g}")
        pmax = None
        if hi is not None:
            pmax = P_to_pstar(pstar_to_P(hi, sc.beam.S), beam.S) if use_P else hi
        N = int(sc.numerics.N or statics.DEFAULT_N) if start else N_of(
            sc, pstar_to_P(pmax, beam.S) if pmax else 80.0)
        b = statics.trace_branch(beam, a, lab, pstar_max=pmax, stop_fraction=frac, N=N,
                                 start=start)
        out.append(b)
        summary.append(f"{lab} alpha = {deg_text(a)} deg, L/h = {beam.slenderness:.4g}: P* "
                       f"{b.pstar.min():.5f}..{b.pstar.max():.5f}, theta_L {b.theta_L[0]:+.4f}"
                       f"..{b.theta_L[-1]:+.4f}, tip ({b.dx[-1]:.4f}, {b.dy[-1]:+.4f})")
    tree = {"@attrs": root_attrs(sc, branch=lab, stop_fraction=frac),
            "family": io.family_tree(out, sweep)}
    if fam.workspace:
        tree["workspace"] = {
            "lower": {"alpha_deg": np.array(alphas), "dx": np.array([b.dx[0] for b in out]),
                      "dy": np.array([b.dy[0] for b in out]),
                      "pstar": np.array([b.pstar[0] for b in out])},
            "upper": {"alpha_deg": np.array(alphas), "dx": np.array([b.dx[-1] for b in out]),
                      "dy": np.array([b.dy[-1] for b in out]),
                      "pstar": np.array([b.pstar[-1] for b in out])},
        }
    return tree, summary


def check(sc: Scenario, tree: dict, say=None) -> None:
    """An explicit ``numerics.N`` must resolve every curve."""
    check_resolution(sc, tree, _compute, say)


def figures(tree: dict, which, sc: Scenario) -> dict:
    """``{plot: Figure}``: theta_L, dy, dx of every curve against the load, the tip paths."""
    from ..results import plots

    return {w: plots.plot_tip_path(tree) if w == "tip_path"
            else plots.plot_family(tree, w, sc.output.axis) for w in which}
