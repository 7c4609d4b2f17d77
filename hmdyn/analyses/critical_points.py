"""``analysis: critical_points``: the first critical points (folds and pitchforks) of the static
branches of Eq. 18 at one field angle, however large their P* (what ``hmdyn folds`` prints).

The families born in the pitchforks of Eq. 26 at 180 deg (n = 1, 3, 5, ...) are followed along
their fold loci to the angle (:func:`hmdyn.statics.critical_points`); ``critical_points.count``
says how many families. At 180 deg the points are the pitchforks themselves; at 0 deg the
straight beam has none (its second variation is positive definite). A list that is not the
first ``count`` is refused (:func:`check`): a pitchfork whose critical mode the grid does not
resolve, or two families whose loci end on one point.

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
from ..errors import ScenarioError
from ..model.cheb import BeamGrid, interp
from ..model.geometry import centerline
from ..model.physics import deg_text
from ..scenario.checks import critical_points as validate  # its keys' checks, run by the loader
from ..scenario.scenario_type import Scenario
from ._static import WALL_TIME, check_resolution, fmt_cp, guarded, root_attrs

__all__ = ["validate", "compute", "check", "figures", "WALL_TIME", "points", "coincident",
           "unresolved_modes"]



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
    """No two points may be one (:func:`coincident`), and an explicit ``numerics.N`` must
    resolve the shapes (the locus raises N where they outgrow it, so this holds by
    construction; checked as for every static analysis)."""
    why = refusal(tree["critical_points"], bool(sc.numerics.N), ("numerics.N", ": "),
                  ("critical_points.count", ": "))
    if why:
        raise ScenarioError(f"{sc.source}: {why}")
    check_resolution(sc, tree, points, say)


def refusal(g: dict, N_given: bool, N_name: tuple[str, str],
            count_name: tuple[str, str]) -> str | None:
    """Why the list ``/critical_points`` (group ``g``) is refused, or None: an unresolved
    pitchfork mode (:func:`unresolved_modes`), then a repeated point (:func:`coincident`).
    The text starts with the setting to change, ``(name, separator)`` for N and for the
    count: the scenario's keys or the command's flags."""
    name, sep = N_name
    why = unresolved_modes(g, name, sep)
    if why:
        return f"{name}{sep if N_given else ': the automatic '}{why}"
    name, sep = count_name
    why = coincident(g, name)
    return f"{name}{sep}{why}" if why else None


def unresolved_modes(g: dict, name: str, sep: str) -> str | None:
    """Why a pitchfork of ``/critical_points`` (group ``g``, at 180 deg) is not resolved, or
    None. There the shape is the straight beam, whose tail says nothing; what the grid must
    resolve is the critical mode, sin((2n - 1) pi zeta / 2) for the n-th pitchfork (Eq. 18b
    linearised: theta'' + (P - P^2/S) theta = 0, theta(0) = theta'(1) = 0). A mode with a
    Chebyshev tail above ``hmdyn.statics.RESOLUTION_TOL`` on the degree it was located at
    gives a wrong P (at N = 40: 2e-6 relative for the 18th, 8 % for the 24th). The text
    names the N that resolves it as ``name`` (the scenario key or the flag) and ``sep``."""
    tol = statics.RESOLUTION_TOL
    forks = [(i, int(N)) for i, (kind, N) in enumerate(zip(g["kind"], g["N"], strict=True))
             if kind == "pitchfork"]
    for i, N in forks:
        tail = _mode_tail(2 * i + 1, N)
        if tail > tol:
            top = 2 * forks[-1][0] + 1  # the highest mode asked for sets the N that resolves all
            need = next((n for n in range(8, 513, 8) if _mode_tail(top, n) <= tol), None)
            fix = f"set {name}{sep}{need}" if need else "lower the count"
            mode = f"{2 * i + 1} pi" if i else "pi"
            return (f"{N} does not resolve pitchfork {i + 1} (its critical mode sin({mode} zeta "
                    f"/ 2) has Chebyshev tail {tail:.1e}; allowed: <= {tol:g}): {fix}")
    return None


def _mode_tail(mode: int, N: int) -> float:
    """Chebyshev tail of the critical mode sin(mode pi zeta / 2) on the grid of degree N."""
    grid = BeamGrid(N)
    return grid.tail(np.sin(mode * np.pi * grid.zeta / 2.0))


#: two located points closer than this in P (relative) and in shape (rad) are one point
SAME_P, SAME_THETA = 1e-6, 1e-3


def coincident(g: dict, name: str) -> str | None:
    """Why the list ``/critical_points`` (group ``g``) is not the first ``count`` points, or
    None: two of them are one critical point (P within :data:`SAME_P` relative, shapes within
    :data:`SAME_THETA` rad). Each family's fold locus is followed on its own from its
    pitchfork, and two distinct families cannot share a critical point at one angle, so a
    repeated point means a continuation left its locus for another family's (measured at
    170 deg, L/h = 20.5: families 9 and 11 end on one fold, P* = 0.1343958996, at every N):
    that family's own point is missing and the list from the repeat on is not the first
    ``count``. The text starts with the count and names the fix as ``name`` (the scenario
    key or the command's flag)."""
    P, theta = np.asarray(g["P"]), np.asarray(g["theta"])
    count, alpha = g["@attrs"]["count"], deg_text(g["@attrs"]["alpha_deg"])
    for i in range(1, len(P)):
        if (abs(P[i] - P[i - 1]) <= SAME_P * abs(P[i])
                and np.max(np.abs(theta[i] - theta[i - 1])) <= SAME_THETA):
            return (f"{count}: points {i} and {i + 1} at alpha = {alpha} deg are one critical "
                    f"point (P* = {g['pstar'][i]:.10f}, the same shape): the fold loci of two "
                    f"families met, so the list from point {i} on is not the first {count}; "
                    f"lower {name} to {max(1, i - 1)}")
    return None


def figures(tree: dict, which, sc: Scenario) -> dict:
    """``{plot: Figure}``: ``theta_L``, each point's theta_L against P* (or P,
    ``output.axis``); ``shapes``, the critical shapes."""
    from ..results import plots

    return {w: plots.plot_critical_points(tree, w, sc.output.axis) for w in which}
