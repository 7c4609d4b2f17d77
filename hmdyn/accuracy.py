"""Numerics for an accuracy target: ``numerics: {accuracy: 1e-6}`` -> Chebyshev N and tolerances.

The table is the recommendation of the committed work-precision study (``hmdyn bench``,
bench/workprecision.json; tests/test_accuracy.py holds the two equal): for each target, per
integrator, the cheapest (N, rtol) whose accuracy on the flagship ramp (max of the tip-angle
error away from the snap window, the snap angle in rad of alpha, and the final state) beat the
target twice over, with the next tighter rtol meeting it too (hmdyn.bench.recommend). atol is
rtol / 100 there, as in the study. Below 1e-8 the study's reference cannot verify a claim.

Other scenes can need a larger N (boundary layers at larger P*): :func:`choose` only gives the
start; ``hmdyn.dynamics`` raises N until the Chebyshev tail of the initial state is below a
tenth of the target (a start on a branch; an ``imperfection`` start has no tail to judge), and
every run reports its own a-posteriori estimate against the target.
"""

from __future__ import annotations

__all__ = ["PRESETS", "RELAX", "choose", "relax_for"]

#: target (rad) -> (N, rtol), per integrator (bench/workprecision.json "recommend")
PRESETS: dict[str, dict[float, tuple[int, float]]] = {
    "cvode": {
        1e-02: (8, 1e-03), 1e-03: (12, 1e-04), 1e-04: (12, 1e-05), 1e-05: (16, 1e-07),
        1e-06: (16, 1e-08), 1e-07: (24, 1e-09), 1e-08: (24, 1e-11),
    },
    "ida": {
        1e-02: (8, 1e-03), 1e-03: (12, 1e-04), 1e-04: (12, 1e-05), 1e-05: (16, 1e-06),
        1e-06: (16, 1e-07), 1e-07: (24, 1e-09), 1e-08: (24, 1e-10),
    },
}


#: target (rad) -> ring-down relax factor (hmdyn.integrate.SolverOptions.relax), per
#: integrator, where the study recommended the tolerance schedule; 1 (none) elsewhere
RELAX: dict[str, dict[float, float]] = {
    "cvode": {1e-05: 1000.0, 1e-06: 1000.0, 1e-07: 1000.0},
    "ida": {1e-06: 1000.0, 1e-07: 1000.0, 1e-08: 1000.0},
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
                         f"{integrator} ({min(table):g} rad; bench/workprecision.json): give "
                         "numerics N, rtol and atol yourself, and check the error estimate")
    N, rtol = table[max(ok)]
    return N, rtol, rtol / 100.0
