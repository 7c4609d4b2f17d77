"""The statics: every equilibrium of Eq. 18b, by shooting and continuation, with its stability.

- :mod:`.shooting`: Eq. 18b as an initial-value problem from the free end (Eq. 20), the
  paper's own method, and the scan of its roots that checks every diagram for completeness;
- :mod:`.continuation`: pseudo-arclength continuation with fold and pitchfork location (its
  Newton and the stability count are :mod:`hmdyn.model.newton`);
- :mod:`.branches`: the result types (:class:`StaticBranch`, :class:`CriticalPoint`,
  :class:`BranchDiagram`) and the helpers that build them;
- :mod:`.diagram`: every branch at one angle, labelled B1..B5 and checked against shooting
  (:func:`branch_diagram`);
- :mod:`.birth`: the labels by birth of a programmed beam's branches (R, F<k>a/b, P<k>+/-);
- :mod:`.tracing`: B2 or B3 alone (:func:`trace_branch`);
- :mod:`.folds`: fold loci and the critical points at one angle (:func:`fold_locus`,
  :func:`critical_points`);
- :mod:`.equilibria`: labelled equilibria at one field and the equilibrium followed along a
  field program (:func:`equilibrium`, :func:`equilibria`, :func:`track_program`,
  :func:`closest_branch`, :func:`on_track`, :func:`name_state` (closest_branch's name without a
  diagram where :func:`rest_connected` decides it), :class:`DiagramCache`).

This package's namespace is the statics' facade: ``from hmdyn import statics;
statics.branch_diagram(...)``. Its modules import each other directly, never through this facade.

May import: :mod:`hmdyn.model` (the discrete Eq. 18b, the grid, the physics) and
:mod:`hmdyn.errors`. Must not import: the time integration, the scenario, the results or
anything above them: the statics take a :class:`~hmdyn.model.physics.Beam` and numbers, and
return result objects.
"""

from ..model.cheb import BeamGrid, interp
from ..model.collocation import (
    DEFAULT_N,
    NEUTRAL_TOL,
    RESOLUTION_TOL,
    Collocation,
    PathSystem,
    auto_N,
    eq18b,
    eq18b_jacobian,
    normalize_alpha_deg,
    pitchfork_pstar,
)
from .branches import (
    BranchDiagram,
    CriticalPoint,
    StaticBranch,
)
from .continuation import ContinuationError, Curve, Point, newton, stability, trace
from .diagram import UNDER_RESOLVED, _seed_from_shot, branch_diagram
from .equilibria import (
    DiagramCache,
    ProgramTrack,
    closest_branch,
    equilibria,
    equilibrium,
    label_in,
    name_state,
    on_track,
    rest_connected,
    track_program,
)
from .folds import critical_points, fold_locus
from .tracing import trace_branch

__all__ = [
    "Collocation",
    "PathSystem",
    "StaticBranch",
    "CriticalPoint",
    "BranchDiagram",
    "ProgramTrack",
    "DEFAULT_N",
    "RESOLUTION_TOL",
    "NEUTRAL_TOL",
    "UNDER_RESOLVED",
    "auto_N",
    "eq18b",
    "eq18b_jacobian",
    "trace_branch",
    "branch_diagram",
    "critical_points",
    "fold_locus",
    "equilibria",
    "equilibrium",
    "track_program",
    "closest_branch",
    "DiagramCache",
    "on_track",
    "label_in",
    "rest_connected",
    "name_state",
    "pitchfork_pstar",
    "normalize_alpha_deg",
    # the solver pieces callers use through this module
    "BeamGrid",
    "interp",
    "ContinuationError",
    "Curve",
    "Point",
    "newton",
    "stability",
    "trace",
    "_seed_from_shot",
]
