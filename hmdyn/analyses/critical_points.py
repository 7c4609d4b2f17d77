"""``analysis: critical_points``: the first critical points (folds and pitchforks) of the static
branches of Eq. 18 at one field angle, however large their P* (what ``hmdyn folds`` prints).

The families born in the pitchforks of Eq. 26 at 180 deg (n = 1, 3, 5, ...) are followed along
their fold loci to the angle (:func:`hmdyn.statics.critical_points`); ``critical_points.count``
says how many families. At 180 deg the points are the pitchforks themselves; at 0 deg the
straight beam has none (its second variation is positive definite).

File layout (K points, ordered by P*; M + 1 Chebyshev nodes):

- ``/critical_points/{kind, pstar, P, theta_L, dx, dy}``: one row per point, ``kind`` "fold"
  or "pitchfork", the tip (Eq. 17) at the point;
- ``/critical_points/N``: the Chebyshev degree each point was located at (the locus raises N
  where its shapes outgrow the grid);
- ``/critical_points/{zeta, theta, x, y}``: the critical shapes, (K, M + 1) on the M + 1 nodes
  ``zeta`` of the largest of those degrees (a shape located at a lower degree is a polynomial
  of that degree, so it is represented exactly), and their centerlines;
- attributes ``alpha_deg`` (as given) and ``S``; ``count`` (requested: fewer points when a
  locus does not reach the angle).

Root attributes as for :mod:`hmdyn.analyses.branches` (``N``, ``wall_time``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import statics
from ..cheb import BeamGrid, interp
from ..geometry import centerline
from ..physics import deg_text
from ..scenario_type import Scenario
from ..yamlread import excerpt
from ._checks import angles_given, refuse
from ._static import WALL_TIME, check_resolution, fmt_cp, guarded, root_attrs

__all__ = ["validate", "compute", "check", "draw", "WALL_TIME", "points"]


def validate(sc: Scenario) -> None:
    """One angle (any: it is taken modulo 360 deg, and 180 < alpha < 360 mirrors
    360 - alpha)."""
    angles_given(sc)
    if len(sc.alphas_deg) != 1:
        refuse(sc, "field.alpha_deg", f"{excerpt(list(sc.alphas_deg))} is not allowed "
               "(allowed: one angle; the first fold over several angles is analysis "
               "fold_locus)")


def compute(sc: Scenario, say=None):
    """The critical points' tree and summary lines."""
    return guarded(points, sc, say)


def points(sc: Scenario, say=None):
    """:func:`compute` without the failure hint in the scenario's keys (for ``hmdyn folds``,
    which names its own flags)."""
    say = say or (lambda msg: None)
    beam, alpha = sc.beam, sc.alphas_deg[0]
    count = sc.critical_points.count
    N = int(sc.numerics.N or statics.DEFAULT_N)
    say(f"critical points at alpha = {deg_text(alpha)} deg")
    t0 = time.perf_counter()
    cps = statics.critical_points(beam, alpha, count, N=N)
    summary = [f"critical points at alpha = {deg_text(alpha)} deg, L/h = "
               f"{beam.slenderness:.4g} (S = {beam.S:.6g}): {len(cps)} of {count} "
               f"({time.perf_counter() - t0:.2f} s)"]
    summary += ["  " + fmt_cp(c) for c in cps]
    tree = {"@attrs": root_attrs(sc, N=N), "critical_points": _tree(cps, sc, N)}
    return tree, summary


def _tree(cps, sc: Scenario, N: int) -> dict:
    """``/critical_points``: the layout above."""
    degrees = [len(c.theta) - 1 for c in cps]
    grid = BeamGrid(max([N, *degrees]))
    none = np.zeros((0, grid.N + 1))  # no points (alpha = 0): empty shapes
    theta = np.array([interp(c.theta, grid.zeta) for c in cps]) if cps else none
    xy = [centerline(th, grid, c.P, math.radians(c.alpha_deg), sc.beam)
          for th, c in zip(theta, cps, strict=True)]
    return {
        "@attrs": {"alpha_deg": sc.alphas_deg[0], "S": sc.beam.S,
                   "count": sc.critical_points.count},
        "kind": [c.kind for c in cps] or np.array([], dtype="S1"),
        **{k: np.array([getattr(c, k) for c in cps], dtype=float)
           for k in ("pstar", "P", "theta_L", "dx", "dy")},
        "N": np.array(degrees, dtype=int),
        "zeta": grid.zeta,
        "theta": theta,
        "x": np.array([x for x, _ in xy]) if cps else none,
        "y": np.array([y for _, y in xy]) if cps else none,
    }


def check(sc: Scenario, tree: dict, say=None) -> None:
    """An explicit ``numerics.N`` must resolve the shapes (the locus raises N where they
    outgrow it, so this holds by construction; checked as for every static analysis)."""
    check_resolution(sc, tree, points, say)


def draw(h5, outdir, name: str, which, sc: Scenario, say=None) -> list:
    """``outdir/<name>_theta_L.png``: theta_L of each point against P* (or P, ``output.axis``);
    ``outdir/<name>_shapes.png``: the critical shapes."""
    from .. import plots

    g = plots.read_tree(h5)["critical_points"]
    axis, dpi = sc.output.axis, sc.output.dpi
    return [plots.save(_figure(g, w, axis), plots.png_path(outdir, name, w), dpi)
            for w in which]


def _figure(g: dict, which: str, axis: str):
    """One figure of the ``/critical_points`` group ``g``: ``"theta_L"`` or ``"shapes"``."""
    from ..plots import YLABEL, _xlabel, plt

    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    kinds = list(np.atleast_1d(g["kind"]))
    cmap = plt.get_cmap("viridis")
    for k, kind in enumerate(kinds):
        color = cmap(k / max(1, len(kinds) - 1))
        label = f"{k + 1}: {kind}, {'P*' if axis == 'pstar' else 'P'} = {g[axis][k]:.6g}"
        if which == "shapes":
            ax.plot(g["x"][k], g["y"][k], color=color, lw=1.4, label=label)
        else:
            ax.plot(g[axis][k], g["theta_L"][k], "s" if kind == "pitchfork" else "o",
                    color=color, ms=7, label=label)
    if which == "shapes":
        ax.plot([0, 0], [-0.08, 0.08], color="k", lw=3)  # the clamp
        ax.set_aspect("equal")
        ax.set_xlabel("x / L")
        ax.set_ylabel("y / L")
    else:
        ax.set_xlabel(_xlabel(axis))
        ax.set_ylabel(YLABEL["theta_L"])
    at = g["@attrs"]
    what = "critical shapes" if which == "shapes" else "critical points"
    ax.set_title(f"{what}, alpha = {deg_text(at['alpha_deg'])} deg, L/h = "
                 f"{np.sqrt(at['S'] / 12):.4g}" + ("" if kinds else ": none"), fontsize=10)
    if kinds:
        ax.legend(fontsize=7, loc="best", framealpha=0.8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig
