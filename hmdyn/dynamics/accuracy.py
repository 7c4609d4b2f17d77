"""Numerics for an accuracy target: ``numerics: {accuracy: 1e-6}`` -> Chebyshev N and tolerances.

The table is the recommendation of the committed work-precision study (``hmdyn bench``,
benchmarks/results/workprecision.json; tests/test_accuracy.py holds the two equal): for each
target, per integrator, the cheapest (N, rtol) whose accuracy on the flagship ramp (max of the
tip-angle error away from the snap window, the snap angle in rad of alpha, and the final state)
beat the target twice over, with the next tighter rtol meeting it too
(hmdyn.analyses.workprecision.recommend). atol is
rtol / 100 there, as in the study. Below 1e-8 the study's reference cannot verify a claim.

Other scenes can need a larger N (boundary layers at larger P*): :func:`choose` only gives the
start; ``hmdyn.analyses.dynamic_run`` raises N until the Chebyshev tail of the initial state is
below a
tenth of the target (a start on a branch; an ``imperfection`` start has no tail to judge), and
every run reports its own a-posteriori estimate against the target.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PRESETS", "RELAX", "choose", "relax_for", "shapes_tail", "tree_tail", "unresolved"]

#: target (rad) -> (N, rtol), per integrator (benchmarks/results/workprecision.json "recommend")
PRESETS: dict[str, dict[float, tuple[int, float]]] = {
    "cvode": {
        1e-02: (8, 1e-03), 1e-03: (12, 1e-04), 1e-04: (12, 1e-05), 1e-05: (16, 4.7e-07),
        1e-06: (16, 4.7e-08), 1e-07: (24, 1e-09), 1e-08: (24, 1e-11),
    },
    "ida": {
        1e-02: (8, 1e-03), 1e-03: (16, 1e-03), 1e-04: (12, 1e-05), 1e-05: (16, 1e-06),
        1e-06: (16, 6.8e-08), 1e-07: (24, 1e-09), 1e-08: (24, 1e-10),
    },
}


#: target (rad) -> ring-down relax factor (hmdyn.dynamics.integrate.SolverOptions.relax), per
#: integrator, where the study recommended the tolerance schedule; 1 (none) elsewhere
RELAX: dict[str, dict[float, float]] = {
    "cvode": {1e-05: 1000.0, 1e-06: 1000.0, 1e-07: 1000.0},
    "ida": {1e-05: 1000.0, 1e-06: 1000.0, 1e-07: 1000.0, 1e-08: 1000.0},
}


def relax_for(target: float, integrator: str = "cvode") -> float:
    """The ring-down relax factor of the preset :func:`choose` picks (1: no schedule)."""
    table = PRESETS.get(integrator, {})
    ok = [t for t in table if t <= target * (1 + 1e-12)]
    return float(RELAX.get(integrator, {}).get(max(ok), 1.0)) if ok else 1.0


def choose(target: float, integrator: str = "cvode") -> tuple[int, float, float]:
    """``(N, rtol, atol)`` for an accuracy target: the preset of the largest tabulated target
    that is <= ``target`` (never a looser one).

    Raises
    ------
    ValueError
        When the target is tighter than anything the study validated (the message names the
        limit) or the integrator is unknown.
    """
    table = PRESETS.get(integrator)
    if table is None:
        raise ValueError(f"no accuracy presets for integrator {integrator!r} "
                         f"(allowed: {', '.join(PRESETS)})")
    ok = [t for t in table if t <= target * (1 + 1e-12)]
    if not ok:
        raise ValueError(f"{target:g} is tighter than the study validated for "
                         f"{integrator} ({min(table):g} rad; "
                         "benchmarks/results/workprecision.json): give "
                         "numerics N, rtol and atol yourself, and check the error estimate")
    N, rtol = table[max(ok)]
    return N, rtol, rtol / 100.0


#: a shape whose largest Chebyshev coefficient is below this (rad) counts as the straight beam:
#: its relative tail is round-off (about 1e-16 / 1e-16), not under-resolution
TAIL_FLOOR = 1e-6


def shapes_tail(theta, grid=None) -> tuple[float, int]:
    """Resolution of a set of shapes (rows of nodal theta on one Chebyshev grid): the largest
    of the last three Chebyshev coefficients over the rows, relative to the largest coefficient
    of any row (floored at :data:`TAIL_FLOOR` rad), and the row where it is largest. ``grid``:
    the shapes' grid when it is split (a programmed magnetization), else one grid of their width.

    The same measure as :meth:`hmdyn.model.cheb.BeamGrid.tail`, which the fold locus holds below
    ``hmdyn.statics.RESOLUTION_TOL``; relative to the whole set, so a near-straight point of a
    branch is judged against the branch's scale rather than its own round-off."""
    from ..model.cheb import BeamGrid

    th = np.atleast_2d(np.asarray(theta, dtype=float))
    if th.size == 0:
        return 0.0, 0
    if grid is None or not grid.breaks:
        c = np.abs(th @ BeamGrid(th.shape[1] - 1).Vinv.T)
    else:  # every segment's coefficients side by side
        c = np.abs(grid.coefficients(th)).reshape(th.shape[0], grid.K, -1)
        last = c[..., -3:].max(axis=(1, 2))
        i = int(np.argmax(last))
        return float(last[i] / max(float(c.max()), TAIL_FLOOR)), i
    last = c[:, -3:].max(axis=1)
    i = int(np.argmax(last))
    return float(last[i] / max(float(c.max()), TAIL_FLOOR)), i


def tree_tail(tree: dict, path: str = "", grid=None) -> tuple[float, str]:
    """``(tail, where)``: the worst :func:`shapes_tail` over every ``theta`` array of a static
    result tree (branches, family curves, fold loci), and where it is (group and P*). The
    shapes' grid is the tree's ``/grid/zeta`` when it has one (a programmed magnetization)."""
    from ..model.cheb import BeamGrid

    if grid is None and isinstance(tree.get("grid"), dict) and "zeta" in tree["grid"]:
        grid = BeamGrid.from_zeta(tree["grid"]["zeta"])
    worst, where = 0.0, ""
    for k, v in tree.items():
        if isinstance(v, dict):
            t, w = tree_tail(v, f"{path}/{k}", grid)
            if t > worst:
                worst, where = t, w
        elif k == "theta" and np.ndim(v) == 2 and np.shape(v)[1] >= 5:
            t, i = shapes_tail(v, grid)
            if t > worst:
                ps = tree.get("pstar")
                at = f" at P* = {float(ps[i]):.6g}" if ps is not None and np.size(ps) > i else ""
                worst, where = t, f"{path or '/'}{at}"
    return worst, where


def unresolved(tree: dict, N: int, auto: int, compute, flag: str, *, sep: str = " ",
               tries: int = 3, say=None) -> str | None:
    """Why a static result computed at an explicit Chebyshev degree ``N`` is not to be trusted,
    or None when it is: its :func:`tree_tail` above ``hmdyn.statics.RESOLUTION_TOL`` (such a
    diagram can hold branches and folds that are artefacts of the grid, e.g. B6, B7 and a fold
    at 0.01448 instead of 0.01564 at 170 deg with N = 4). The text names an N that resolves
    it: ``auto`` (the automatic degree) when larger, then 1.5 times larger, up to ``tries``
    recomputations ``compute(n) -> tree``; ``flag`` is how the user sets N (a scenario key or a
    command-line flag), ``sep`` what goes between it and a value."""
    from ..statics import RESOLUTION_TOL as tol

    tail, where = tree_tail(tree)
    if tail <= tol:
        return None
    head = (f"{N} does not resolve the result (Chebyshev tail {tail:.1e} on {where}; "
            f"allowed: <= {tol:g})")
    n = auto if auto > N else int(np.ceil(1.5 * N / 8) * 8)
    for _ in range(tries):
        if say is not None:
            say(f"N = {N} is under-resolved; trying N = {n}")
        t2, _ = tree_tail(compute(n))
        if t2 <= tol:
            fix = f"remove {flag} (automatic) or set" if n == auto else "set"
            return f"{head}: N = {n} resolves it (tail {t2:.1e}); {fix} {flag}{sep}{n}"
        if n >= 512:
            break
        n = min(512, int(np.ceil(1.5 * n / 8) * 8))
    return f"{head}: N up to {n} does not either (tail {t2:.1e}); narrow the P* window"
