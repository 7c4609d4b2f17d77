"""The analyses hmdyn runs: one module each, one line each in :data:`REGISTRY`.

Every analysis module (``hmdyn.analyses.<name>``) supplies the same interface, which
:mod:`hmdyn.orchestrator` calls:

``validate(sc)``
    The analysis's own checks of its keys, run by :func:`hmdyn.scenario.loads` after the schema
    and the paths (so by ``hmdyn check``, ``hmdyn run``, ``hmdyn.load``,
    ``Scenario.replace`` and every sweep cell, before any work and before the pre-flight);
    raises :class:`~hmdyn.errors.ScenarioError` (one line: :func:`._checks.refuse`). The
    rules several analyses share are in :mod:`hmdyn.analyses._checks`.
``compute(sc, say) -> (tree, summary)``
    The key tree of the result file (:func:`hmdyn.io.write_tree`) and the summary lines;
    ``say`` receives short status strings (or is None).
``check(sc, tree, say)``
    Refuses a computed tree that the scenario's settings do not resolve (one line), before
    anything is written.
``draw(h5, outdir, name, which, sc, say) -> list[Path]``
    The figures ``which`` (names from :attr:`Analysis.plots`) from the written file.
``WALL_TIME``
    The root attribute that receives the run's wall time (s).

The module's docstring documents the file layout it writes. A registry line names the
analysis, the figures it can draw and those it draws by default; :mod:`hmdyn.scenario` reads
the allowed analyses and figure names from here. This module is a table: it imports nothing
(of hmdyn or of its analyses), so the scenario schema and the plots can read it without an
import cycle; :func:`hmdyn.orchestrator.analysis` loads an implementation by name.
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

