"""The registry of analyses: each analysis hmdyn runs, the figures it can draw and those it draws
by default, one line each.

A table, and nothing else: it imports nothing of hmdyn, so the scenario schema (the allowed
``analysis`` and ``output.plots``), the result sets (every file name a run can write), the
figures and the orchestrator all read it without reaching up to the analyses themselves. An
analysis named here is implemented by the module ``hmdyn.analyses.<name>``, which
:func:`hmdyn.orchestrator.analysis` loads by name.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Analysis", "REGISTRY", "names"]


@dataclass(frozen=True)
class Analysis:
    """One registry line: the analysis ``name`` (its module ``hmdyn.analyses.<name>``), the
    figures it can draw and the ones drawn when ``output.plots`` is not given."""

    name: str
    plots: tuple[str, ...]
    default_plots: tuple[str, ...]


_LINES = (
    Analysis("branches", ("theta_L", "dx", "dy", "energy", "min_eig", "shapes", "tip_path"),
             ("theta_L", "dy", "shapes")),
    Analysis("fold_locus", ("theta_L", "dy", "pstar"), ("theta_L", "dy")),
    Analysis("family", ("theta_L", "dy", "dx", "tip_path"), ("theta_L", "dy", "tip_path")),
    Analysis("dynamics", ("tip", "field", "energy", "tip_path", "branches"),
             ("tip", "branches", "energy")),
    Analysis("verify", ("verified",), ("verified",)),
    Analysis("critical_points", ("theta_L", "shapes"), ("theta_L", "shapes")),
)
#: name -> :class:`Analysis`, in the order of the key table
REGISTRY: dict[str, Analysis] = {a.name: a for a in _LINES}


def names() -> tuple[str, ...]:
    """The analyses a scenario may ask for."""
    return tuple(REGISTRY)

