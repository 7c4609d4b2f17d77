"""``analysis: fold_locus``: the first fold of B1 continued in the field angle (Fig. 8).

File layout: ``/fold_locus/{alpha_deg, kind, pstar, P, theta_L, dx, dy, theta}``, one row
per angle the continuation reached (attribute ``mode``). Root attributes as for
:mod:`hmdyn.analyses.branches` (``N``, ``wall_time``).
"""

from __future__ import annotations

import time

from .. import statics
from ..results import io
from ..scenario.checks import fold_locus as validate  # its keys' checks, run by the loader
from ..scenario.scenario_type import Scenario
from ._static import WALL_TIME, check_resolution, fmt_cp, guarded, root_attrs

__all__ = ["validate", "compute", "check", "figures", "WALL_TIME"]



def compute(sc: Scenario, say=None):
    """The fold locus's tree and summary lines."""
    return guarded(_compute, sc, say or (lambda msg: None))


def _compute(sc: Scenario, say):
    beam = sc.beam
    summary: list[str] = []
    alphas = sc.alphas_deg
    N = int(sc.numerics.N or statics.DEFAULT_N)
    say(f"fold locus at {len(alphas)} angles")
    t0 = time.perf_counter()
    cps = statics.fold_locus(beam, alphas, mode=1, N=N)
    summary.append(f"first-fold locus, L/h = {beam.slenderness:.4g}: {len(cps)} of "
                   f"{len(alphas)} angles ({time.perf_counter() - t0:.2f} s)")
    for c in cps:
        summary.append(f"  alpha = {c.alpha_deg:7.2f} deg  " + fmt_cp(c))
    tree = {"@attrs": root_attrs(sc, N=N), "fold_locus": io.locus_tree(cps)}
    return tree, summary


def check(sc: Scenario, tree: dict, say=None) -> None:
    """An explicit ``numerics.N`` must resolve the locus and reach every angle the automatic
    one reaches."""
    check_resolution(sc, tree, _compute, say)


def figures(tree: dict, which, sc: Scenario) -> dict:
    """``{plot: Figure}``: theta_L, dy or P* of the fold against the angle."""
    from ..results import plots

    return {w: plots.plot_locus(tree, w, sc.output.axis) for w in which}
