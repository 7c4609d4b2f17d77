"""The analyses hmdyn runs: one module each, one line each in :data:`REGISTRY`.

An analysis ties a scenario to the solvers and the results: it reads the
:class:`~hmdyn.scenario.Scenario`, calls the statics or the time integration, and builds the
tree of its result file and its figures. May import everything below it: the scenario, the
statics, the time integration, the results, the model and the shared leaves. Must not import
the sweeps, the orchestrator, the API or the command line, which call it. Besides one module
per registered analysis, it holds what several share: :mod:`.dynamic_run` (the dynamic run of
a scenario, used by ``dynamics``, ``verify`` and the sweeps' cells), :mod:`._static` (the static
analyses' checks and attributes), :mod:`.drawing` (the files drawn from a result: the
figures and the analysis's other files) and :mod:`.workprecision` (the study behind
``numerics.accuracy`` and ``hmdyn bench``, not an analysis of the registry).

Every analysis module (``hmdyn.analyses.<name>``) supplies the same interface, which
:mod:`hmdyn.orchestrator` calls:

``validate(sc)``
    The analysis's own checks of its keys, run by :func:`hmdyn.scenario.loads` after the schema
    and the paths (so by ``hmdyn check``, ``hmdyn run``, ``hmdyn.load``,
    ``Scenario.replace`` and every sweep cell, before any work and before the pre-flight);
    raises :class:`~hmdyn.errors.ScenarioError` (one line:
    :func:`hmdyn.scenario.checks.refuse`). The checks live in :mod:`hmdyn.scenario.checks`
    (rules of the scenario's keys, which the loader runs without reaching up here); each
    analysis module names its own as ``validate``.
``compute(sc, say) -> (tree, summary)``
    The key tree of the result file (:func:`hmdyn.results.io.write_tree`) and the summary lines;
    ``say`` receives short status strings (or is None).
``check(sc, tree, say)``
    Refuses a computed tree that the scenario's settings do not resolve (one line), before
    anything is written.
``figures(tree, which, sc) -> dict[str, Figure]``
    The figures ``which`` (names from :attr:`Analysis.plots`) of a result tree, drawn from the
    tree and the scenario's figure settings only (``output.axis``, ``branches``), so that
    ``hmdyn plot`` and :meth:`hmdyn.Result.plot` redraw them from a file and the scenario text
    it stores. :func:`.drawing.draw` saves them as ``OUTDIR/<name>_<plot>.png``.
``files(h5, outdir, name, sc, say) -> list[Path]`` (optional)
    The files an analysis writes besides its figures, from the written file (the dynamic
    run's GIF).
``WALL_TIME``
    The root attribute that receives the run's wall time (s).

The module's docstring documents the file layout it writes. A line of the registry
(:mod:`hmdyn.registry`, re-exported here as :data:`REGISTRY`) names the analysis, the figures it
can draw and those it draws by default; :func:`hmdyn.orchestrator.analysis` loads an
implementation by name.
"""

from __future__ import annotations

from ..registry import REGISTRY, Analysis, names

__all__ = ["Analysis", "REGISTRY", "names"]
