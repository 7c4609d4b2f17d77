"""What the static analyses (branches, fold_locus, family, verify, critical_points) share: the
Chebyshev degree, the root attributes, the critical-point line, the failure hint and the
resolution check."""

from __future__ import annotations

import copy
import dataclasses

from .. import statics
from ..errors import ScenarioError
from ..model.physics import deg_text
from ..results import io
from ..scenario.scenario_type import Scenario

__all__ = ["N_of", "root_attrs", "fmt_cp", "static_failure", "guarded", "check_resolution",
           "with_N", "diagrams_tree", "beam_groups", "WALL_TIME"]

#: the root attribute that receives a static run's wall time (s)
WALL_TIME = "wall_time"


def N_of(sc: Scenario, P_max: float) -> int:
    """``numerics.N``, or the automatic degree for loads up to ``P_max``."""
    return int(sc.numerics.N or statics.auto_N(P_max))


def root_attrs(sc: Scenario, **extra) -> dict:
    """The root attributes of a static result file: provenance and the beam."""
    return io.provenance(sc.text, name=sc.name, analysis=sc.analysis, source=sc.source,
                         S=sc.beam.S, slenderness=sc.beam.slenderness,
                         extensible=sc.beam.extensible, time_scale_s=_time_scale(sc), **extra)


def _time_scale(sc: Scenario):
    """Seconds per unit tau when the scenario gives a physical beam with a density."""
    return sc.physical.time_scale if sc.physical is not None else None


def fmt_cp(c) -> str:
    """One summary line of a critical point."""
    return (f"{c.kind:9s} P* = {c.pstar:.8f}  P = {c.P:.6f}  theta_L = {c.theta_L:+.5f}  "
            f"(dx, dy) = ({c.dx:.5f}, {c.dy:+.5f})")


def guarded(compute, sc: Scenario, say):
    """``compute(sc, say)``, a continuation failure re-raised with what to try in the
    scenario's keys."""
    try:
        return compute(sc, say)
    except statics.ContinuationError as exc:
        at = f" (alpha = {deg_text(sc.alphas_deg[0])} deg)" if len(sc.alphas_deg) == 1 else ""
        raise statics.ContinuationError(static_failure(f"{exc}{at}", sc)) from None


def static_failure(msg: str, sc: Scenario | None = None, flags: dict | None = None) -> str:
    """A static continuation failure with what to try, in the settings of its context: the
    scenario's keys, or the command's ``flags`` (``{"N": "--N", "window": "--pstar-max",
    "alpha": "--alpha"}``)."""
    if sc is not None:
        names = {"N": "numerics.N", "alpha": "field.alpha_deg",
                 "window": "field.P" if sc.field.window == "P" else "field.pstar"}
        if sc.analysis in ("fold_locus", "critical_points"):  # no P* window to narrow
            names["window"] = None
    else:
        names = flags
    tries = [f"a larger {names['N']}"]
    if names.get("window"):
        tries.append(f"a smaller {names['window']}")
    tries.append(f"another {names['alpha']}")
    return f"static continuation failed: {msg}. Try: {', '.join(tries[:-1])} or {tries[-1]}"


def with_N(sc: Scenario, N: int | None) -> Scenario:
    """The scenario at Chebyshev degree ``N`` (None: automatic), for a recomputation."""
    data = copy.deepcopy(sc.data)
    data["numerics"]["N"] = N
    return dataclasses.replace(sc, data=data)


def check_resolution(sc: Scenario, tree: dict, compute, progress=None):
    """Refuse a static result whose explicit ``numerics.N`` does not resolve it
    (:func:`hmdyn.dynamics.accuracy.unresolved`), naming an N that does; ``compute(sc, say)`` is the
    analysis's own computation. Nothing is checked when N is automatic."""
    if not sc.numerics.N:
        return
    from ..dynamics.accuracy import unresolved
    from ..scenario.preflight import static_N, window_max

    def tree_at(n):
        return guarded(compute, with_N(sc, n), lambda msg: None)[0]

    N = int(sc.numerics.N)
    auto = static_N(with_N(sc, None), window_max(sc))
    why = unresolved(tree, N, auto, tree_at, "numerics.N", sep=": ", say=progress)
    if why:
        raise ScenarioError(f"{sc.source}: numerics.N: {why}")
    if sc.analysis == "fold_locus" and auto > N:
        # the locus continuation stops where the shapes outgrow the grid (hmdyn.statics): an
        # angle it did not reach at this N but reaches at the automatic one is lost to N
        got, want = len(tree["fold_locus"]["pstar"]), len(sc.alphas_deg)
        if got < want:
            more = len(tree_at(auto)["fold_locus"]["pstar"])
            if more > got:
                raise ScenarioError(
                    f"{sc.source}: numerics.N: {N} reaches the fold at {got} of {want} angles, "
                    f"N = {auto} at {more}: remove numerics.N (automatic) or set numerics.N: "
                    f"{auto}")


def beam_groups(beam, N: int) -> dict:
    """A programmed magnetization's ``/magnetization`` table and ``/grid/zeta`` (the nodes
    every theta of the file is given at, a joint twice); nothing for the uniform beam."""
    from ..model.cheb import grid_for

    if beam.uniform:
        return {}
    return {**io.magnetization_tree(beam.magnetization),
            "grid": {"zeta": grid_for(beam, N).zeta}}


def diagrams_tree(diags) -> dict:
    """One diagram at the root, or several under /diagrams/dNN."""
    if len(diags) == 1:
        return io.diagram_tree(diags[0])
    return {"diagrams": {f"d{i:02d}": io.diagram_tree(d) for i, d in enumerate(diags)}}
