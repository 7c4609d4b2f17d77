"""What a dynamic scenario's settings resolve to: the numerics (``numerics.accuracy`` through
the work-precision study's presets, or N, rtol and atol as given, or the defaults) and the
field program; shared by the dynamic run (:mod:`hmdyn.analyses.dynamic_run`) and the
pre-flight (:mod:`hmdyn.scenario.preflight`), which must agree on them."""

from __future__ import annotations

from ..errors import ScenarioError
from .scenario_type import Scenario

__all__ = ["DEFAULTS", "numerics", "field_program", "TAIL_FRACTION", "N_MAX"]


#: default numerics of a dynamic run (chosen from benchmarks/bench_dynamics.py: tip-angle error
#: below 1e-3 rad on the flagship ramp at the lowest cost). max_order None: the BDF order cap
#: follows from the damping of the initial state (hmdyn.dynamics.integrate.auto_max_order).
DEFAULTS = {"N": 16, "rtol": 1e-6, "atol": 1e-8, "max_order": None}


def numerics(sc: Scenario) -> tuple[int, float, float]:
    """``(N, rtol, atol)`` of a dynamic scenario: given, from ``numerics.accuracy``
    (hmdyn.dynamics.accuracy, the work-precision study), or the defaults."""
    from ..dynamics import accuracy

    num = sc.numerics
    if num.accuracy is not None:
        try:
            return accuracy.choose(float(num.accuracy), num.integrator)
        except ValueError as exc:
            raise ScenarioError(f"{sc.source}: numerics.accuracy: {exc}") from None
    return (int(num.N or DEFAULTS["N"]), float(num.rtol or DEFAULTS["rtol"]),
            float(num.atol or DEFAULTS["atol"]))


def field_program(sc: Scenario):
    """The scenario's field as a :class:`hmdyn.dynamics.field.FieldProgram`: ``field.program``
    with ``field.oscillation`` on top, or the drive of ``field.table`` (read and checked,
    :func:`hmdyn.scenario.drive_table.read_table`)."""
    from ..dynamics.field import FieldProgram, Oscillation

    if sc.field.table:
        from .drive_table import read_table

        return FieldProgram((), table=read_table(sc))
    o = sc.field.oscillation
    osc = None if o is None else Oscillation(
        alpha_deg=o.alpha_deg, pstar=o.pstar, frequency=o.frequency, phase_deg=o.phase_deg,
        start=o.start, ramp_periods=o.ramp_periods)
    return FieldProgram(tuple((b.tau, b.alpha_deg, b.pstar) for b in sc.field.program), osc)


#: an accuracy target raises N until the Chebyshev tail of the initial state is this fraction
#: of the target (spatial error well inside the budget), up to N_MAX
TAIL_FRACTION = 0.1
N_MAX = 128
