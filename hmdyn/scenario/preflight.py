"""Pre-flight: everything about a validated scenario that can be checked before the work starts.

:func:`preflight` is the one path that ``hmdyn check`` and ``hmdyn run`` (and
:func:`hmdyn.orchestrator.run`) share, so ``check`` says yes exactly when ``run`` would start.
It estimates the memory and the output size a run needs, from the sizes that dominate them
(dense Chebyshev operators and stored shapes for the statics, the stored state history for a
dynamic run, the GIF frames), and refuses above ``limits.memory_gib`` / ``limits.output_gib``,
naming the key that drives the size; it reads the restart file of ``initial.from`` and the
drive table of ``field.table``, and it checks an oscillation's step budget and output spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ScenarioError, one_line
from ..model.physics import pstar_to_P, slenderness_to_S
from .restart import restart_state
from .scenario_type import Scenario
from .yamlread import excerpt

__all__ = ["Estimate", "preflight", "estimate", "restart_state", "static_N", "window_max",
           "static_memory", "static_output", "GIB"]

GIB = 2.0**30
#: dense (N+1)^2 float64 matrices alive at once in the statics (Vandermonde and its inverse,
#: D, D2, the boundary extension, the Jacobian and its LU, the bordered continuation system and
#: the eigenproblem of the second variation), with a margin
STATIC_DENSE = 16
#: stored points per branch (continuation points; 120 nominal, more through folds) and the
#: most branches a diagram labels (B1..B9)
STATIC_POINTS, STATIC_BRANCHES = 400, 9
#: bytes per output time of a dynamic run: DYNAMIC_COPIES float64 values per node (the
#: integrator's states and rates, theta and theta_tau of the result, the same for the rerun at
#: rtol/10 of the error estimate, the temporaries of the events and of the HDF5 write) plus
#: DYNAMIC_SERIES per-time values (field, tip, energies, envelopes). Measured peak RSS above the
#: interpreter's (benchmarks/bench_preflight.py): 13 per node and 137 per time; the estimate
#: keeps 1.25x over that
DYNAMIC_COPIES, DYNAMIC_SERIES = 16, 200
#: the interpreter with numpy, scipy, numba and the solvers loaded (measured: 215 MB)
BASE = 256 * 2**20


@dataclass(frozen=True)
class Estimate:
    """What a run will need: bytes of memory and of output, and the key that drives each."""

    memory: float
    output: float
    N: int
    what: str  # the dominant size in words (for the messages)
    key: str  # the scenario key that drives the size


def static_N(sc: Scenario, pstar_max: float | None = None) -> int:
    """Chebyshev degree a static analysis uses: numerics.N, else the automatic one."""
    from .. import statics

    if sc.numerics.N:
        return int(sc.numerics.N)
    if sc.analysis == "fold_locus" or pstar_max is None:
        return statics.DEFAULT_N
    P = float(pstar_to_P(pstar_max, sc.beam.S))
    if not math.isfinite(P):
        return 2**62
    return statics.auto_N(P)


def static_memory(N: int, n_curves: int = 1, segments: int = 1) -> float:
    """Bytes a static computation at Chebyshev degree N holds: the dense operators and the
    stored shapes of up to nine branches per curve (a programmed magnetization has N + 1 nodes
    per segment)."""
    n = float(N + 1) * segments
    return (BASE + STATIC_DENSE * n * n * 8.0 + static_output(N, n_curves, segments))


def static_output(N: int, n_curves: int = 1, segments: int = 1) -> float:
    """Bytes of the stored shapes (theta, x, y per point) of a static result."""
    return n_curves * STATIC_BRANCHES * STATIC_POINTS * float(N + 1) * segments * 3 * 8.0


def window_max(sc: Scenario) -> float | None:
    """Upper end of a static scenario's P* window, None when it gives none (a family that
    stops at a fraction of its limit, a fold locus)."""
    if sc.field.window or (sc.physical is not None and sc.physical.Ba):
        return sc.pstar_window()[1]
    return None


def _static(sc: Scenario) -> Estimate:
    pmax = window_max(sc)
    N = static_N(sc, pmax)
    sl = sc.family.slenderness if sc.family is not None else None
    if sc.analysis == "family" and (sl or pmax is None):
        # each curve takes its own N (from its slenderness), 80 without a window (run.py)
        S_max = max(slenderness_to_S(s) for s in sl) if sl else sc.beam.S
        if not sc.numerics.N:
            from .. import statics

            P = 80.0 if pmax is None else float(pstar_to_P(pmax, S_max))
            N = statics.auto_N(P) if math.isfinite(P) else 2**62
    n_curves = max(1, len(sc.alphas_deg))
    if sl:
        n_curves = len(sl)
    K = len(sc.beam.breaks) + 1  # Chebyshev grids, one per segment of the magnetization
    memory, output = static_memory(N, n_curves, K), static_output(N, n_curves, K)
    if sc.numerics.N:
        key = "numerics.N"
    elif sc.field.window:
        key = f"field.{sc.field.window}"
    elif sc.physical is not None:
        key = "beam.physical"
    else:
        key = "beam"
    return Estimate(memory, output, N, f"Chebyshev degree N = {N:.6g}", key)


#: bytes per row of a drive table held during a run (its columns, the spline's coefficients
#: and the integrator's copy of them, with a margin)
TABLE_ROW = 256


def _span(sc: Scenario) -> tuple[float, int]:
    """``(tau_end, table rows)`` of a dynamic scenario; ``field.table`` is read (and checked)
    for it."""
    if sc.field.table:
        from .drive_table import read_table

        table = read_table(sc)
        return table.tau[-1], len(table.tau)
    return sc.field.program[-1].tau, 0


def _dynamic(sc: Scenario) -> Estimate:
    from .resolve import N_MAX, numerics

    N, _, _ = numerics(sc)
    if sc.numerics.accuracy is not None:
        N = max(N, N_MAX)  # an accuracy target may raise N up to N_MAX (hmdyn.scenario.resolve)
    tau_end, rows = _span(sc)
    every = float(sc.output.every)
    n_out = math.floor(tau_end / every * (1 + 1e-12)) + 2.0
    nodes = (N + 1) * (len(sc.beam.breaks) + 1)  # per segment of a programmed magnetization
    state = n_out * nodes * 8.0
    memory = (BASE + DYNAMIC_COPIES * state + DYNAMIC_SERIES * n_out * 8.0
              + TABLE_ROW * rows)
    # theta, theta_tau; the per-time series; a drive table's samples (/field/table)
    output = 2 * state + 16 * n_out * 8.0 + 3 * 8.0 * rows
    key = "numerics.N" if nodes > n_out else "output.every"
    what = f"{n_out:.6g} output times of {nodes} nodes"
    gif = sc.output.gif
    if gif.enabled:
        px = (6.0 * gif.dpi) * (4.5 * gif.dpi)
        frames = gif.frames * px  # one byte per pixel, before compression
        memory += 4 * px * 8  # a few RGBA frames at a time
        if frames > output:
            key, what = "output.gif.frames", (f"{gif.frames} GIF frames of "
                                              f"{px / 1e6:.3g} Mpixel")
        output += frames
    return Estimate(memory, output, N, what, key)


def estimate(sc: Scenario) -> Estimate:
    """Memory and output size (bytes) of a run of ``sc``, before anything is built."""
    return _dynamic(sc) if sc.analysis == "dynamics" else _static(sc)


def _gib(b: float) -> str:
    return f"{b / GIB:.3g} GiB"


def _check_limits(sc: Scenario, est: Estimate):
    lim = sc.limits
    for kind, need, limit in (("memory", est.memory, lim.memory_gib),
                              ("output", est.output, lim.output_gib)):
        if need > limit * GIB:
            value = sc.get(est.key)
            shown = f" = {excerpt(value)}" if isinstance(value, int | float) else ""
            extra = (", shorten field.program" if est.key == "output.every" else "")
            if est.key.startswith("field.") and sc.analysis != "dynamics":
                extra += " or the beam's slenderness (N grows like sqrt(P), P = S P*/3)"
            if est.key == "output.gif.frames":
                extra += " or output.gif.dpi"
            raise ScenarioError(one_line(
                f"{sc.source}: {est.key}{shown}: the run needs about {_gib(need)} of {kind} "
                f"({est.what}), above the limit of {limit:g} GiB: change {est.key}{extra}, "
                f"or raise limits.{kind}_gib"))


#: the fewest solver steps one period of an oscillation costs: CVODE on a sine drive around B2
#: at 120 deg (N = 16) took 10-13 steps a period at rtol 1e-3, 56-74 at 1e-6 and 99-186 at
#: 4.7e-8 (benchmarks/bench_drive.py); the floor stays below all of them, so the pre-flight
#: refuses only runs that cannot fit the step budget at any tolerance
DRIVE_STEPS_MIN = 5
#: the most an output interval may span of a drive period: coarser histories alias the drive
OUTPUTS_PER_PERIOD = 8


def _check_drive(sc: Scenario) -> None:
    """An oscillation's step budget (its periods times :data:`DRIVE_STEPS_MIN` within the
    integrator's ``max_total_steps``) and output spacing (at least
    :data:`OUTPUTS_PER_PERIOD` outputs per period), before the run starts."""
    osc = sc.field.oscillation if sc.analysis == "dynamics" else None
    if osc is None:
        return
    from ..dynamics.solver_options import SolverOptions

    key = "frequency_hz" if "frequency_hz" in osc.si else "frequency"
    given = sc.get(f"field.oscillation.{key}")
    every, T = float(sc.output.every), osc.period
    if every > T / OUTPUTS_PER_PERIOD * (1 + 1e-12):
        raise ScenarioError(one_line(
            f"{sc.source}: output.every = {excerpt(every)}: samples the drive (period "
            f"{T:.4g} tau, field.oscillation.{key} = {excerpt(given)}) {T / every:.3g} times a "
            f"period, and the histories would alias it (allowed: output.every <= period / "
            f"{OUTPUTS_PER_PERIOD} = {T / OUTPUTS_PER_PERIOD:.4g})"))
    periods = (sc.field.program[-1].tau - osc.start) / T
    budget = SolverOptions().max_total_steps
    if periods * DRIVE_STEPS_MIN > budget:
        raise ScenarioError(one_line(
            f"{sc.source}: field.oscillation.{key} = {excerpt(given)}: the run spans "
            f"{periods:.3g} drive periods, at least {periods * DRIVE_STEPS_MIN:.3g} solver "
            f"steps ({DRIVE_STEPS_MIN} a period), above the budget of {budget} steps: lower the "
            "frequency or shorten field.program"))


def preflight(sc: Scenario) -> Estimate:
    """Check what can be checked before the work starts; raise :class:`ScenarioError` (one line)
    or return the :class:`Estimate` of the run."""
    est = estimate(sc)
    _check_limits(sc, est)
    _check_drive(sc)
    if sc.analysis == "dynamics" and sc.initial.from_path is not None:
        restart_state(sc)
    return est
