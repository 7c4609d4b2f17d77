"""Static branches of Eq. 18b: one import for the statics, split by job into five modules.

- :mod:`hmdyn.collocation`: the discrete Eq. 18b (:func:`eq18b`) as a continuation system
  (:class:`Collocation`, :class:`PathSystem`) and the result types (:class:`StaticBranch`,
  :class:`CriticalPoint`, :class:`BranchDiagram`);
- :mod:`hmdyn.diagram`: every branch at one angle, labelled and checked against shooting
  (:func:`branch_diagram`);
- :mod:`hmdyn.tracing`: B2 or B3 alone (:func:`trace_branch`);
- :mod:`hmdyn.folds`: fold loci and the critical points at one angle (:func:`fold_locus`,
  :func:`critical_points`);
- :mod:`hmdyn.equilibria`: labelled equilibria at one field and the equilibrium followed along a
  field program (:func:`equilibrium`, :func:`equilibria`, :func:`track_program`,
  :func:`closest_branch`).

``from hmdyn import statics; statics.branch_diagram(...)`` keeps working; new code may import
from the modules themselves.
"""

from .cheb import BeamGrid, interp
from .collocation import (
    DEFAULT_N,
    NEUTRAL_TOL,
    RESOLUTION_TOL,
    BranchDiagram,
    Collocation,
    CriticalPoint,
    PathSystem,
    StaticBranch,
    auto_N,
    eq18b,
    eq18b_jacobian,
    normalize_alpha_deg,
    pitchfork_pstar,
)
from .continuation import ContinuationError, Curve, Point, newton, stability, trace
from .diagram import UNDER_RESOLVED, _seed_from_shot, branch_diagram
from .equilibria import ProgramTrack, closest_branch, equilibria, equilibrium, track_program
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
