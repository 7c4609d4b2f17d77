"""One run of any analysis: scenario -> checks -> computation -> result file -> figures.

:func:`run` is the unit a parameter sweep distributes (e.g. with Dask): it takes a validated
:class:`~hmdyn.scenario.Scenario` and an output folder and returns a :class:`RunOutput`. The
analysis itself (what is computed, the file layout, the figures) is the scenario's module in
:mod:`hmdyn.analyses`, found through its registry; this module knows none of them by name.
Picklable, no global state.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from . import analyses
from .results import io
from .scenario.scenario_type import Scenario

__all__ = ["RunOutput", "run", "prepare", "compute", "draw", "analysis"]


def analysis(name: str):
    """The implementation module ``hmdyn.analyses.<name>`` of a registered analysis."""
    if name not in analyses.REGISTRY:
        raise ValueError(f"not a registered analysis: {name!r} (allowed: "
                         f"{', '.join(analyses.REGISTRY)})")
    return importlib.import_module(f"{analyses.__name__}.{name}")


@dataclass
class RunOutput:
    """What a run wrote and what it says about itself."""

    h5: Path
    figures: list[Path] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)


def prepare(sc: Scenario, outdir: str | Path | None = None):
    """Everything :func:`run` checks before the work starts beyond the scenario's validation
    (:func:`hmdyn.scenario.loads` ran the schema and the analysis's own ``validate``), and
    nothing else: the pre-flight that ``hmdyn check`` makes too
    (:func:`hmdyn.scenario.preflight.preflight`), so check says yes exactly when run would start.
    Returns the run's :class:`~hmdyn.scenario.preflight.Estimate`."""
    from .scenario.preflight import preflight

    return preflight(sc)


def compute(sc: Scenario, progress: Callable[[str], None] | None = None) -> tuple[dict, list]:
    """The result tree and summary lines of a scenario, checked (an explicit resolution that
    does not resolve it is refused) and timed; nothing is written."""
    mod = analysis(sc.analysis)
    t0 = time.perf_counter()
    tree, summary = mod.compute(sc, progress)
    mod.check(sc, tree, progress)
    tree["@attrs"][mod.WALL_TIME] = time.perf_counter() - t0
    return tree, summary


def run(sc: Scenario, outdir: str | Path, *, progress: Callable[[str], None] | None = None,
        figures: bool = True) -> RunOutput:
    """Run a scenario; write ``outdir/<name>.h5`` and its figures as one set.

    The output folder is checked before the computation (:class:`hmdyn.results.outputs.ResultSet`):
    it must be a folder, or one that can be made, in which files can be written. The files are
    written into a staging folder inside it and moved into place together at the end, so an
    exception or an interrupt leaves ``outdir`` as it was.

    Parameters
    ----------
    sc : Scenario
    outdir : path
    progress : callable, optional
        Receives short status strings (the CLI shows them).
    figures : bool
        Draw the figures the scenario asks for (``output.plots``, else the analysis's
        defaults in :data:`hmdyn.analyses.REGISTRY`).

    Raises
    ------
    hmdyn.results.outputs.OutputFolderError
        The output folder cannot be used (before any work).
    hmdyn.results.outputs.OutputWriteError
        Writing failed (a full disk, a read-only file system, no permission).
    """
    from .results import outputs

    prepare(sc, outdir)  # the scenario's pre-flight (as hmdyn check), before the folder's
    with outputs.ResultSet(outdir, sc.name) as rs:
        out = _run_into(sc, rs.dir, progress, figures)
        rs.commit()
    out.h5 = rs.final(out.h5)
    out.figures = [rs.final(f) for f in out.figures]
    return out


def _run_into(sc: Scenario, outdir: Path, progress, figures: bool) -> RunOutput:
    tree, summary = compute(sc, progress)
    h5 = io.write_tree(outdir / f"{sc.name}.h5", tree)
    out = RunOutput(h5=h5, summary=summary)
    if figures:
        out.figures = draw(h5, outdir, sc, progress)
    return out


def draw(h5: Path, outdir: Path, sc: Scenario, progress=None) -> list[Path]:
    """The figures of a written result file: ``output.plots``, else the analysis's defaults."""
    which = tuple(sc.output.plots or analyses.REGISTRY[sc.analysis].default_plots)
    return analysis(sc.analysis).draw(h5, outdir, sc.name, which, sc, progress)
