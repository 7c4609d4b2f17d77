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

__all__ = ["RunOutput", "run", "prepare", "compute", "draw", "analysis", "plot_names",
           "stored_scenario", "figures", "redraw"]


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
    tree["@attrs"]["summary"] = "\n".join(summary)  # what the run said, kept with its result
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
    from .analyses.drawing import draw as draw_files

    which = tuple(sc.output.plots or analyses.REGISTRY[sc.analysis].default_plots)
    return draw_files(analysis(sc.analysis), h5, outdir, sc.name, which, sc, progress)


# --- figures of a result file, from the file alone -------------------------------------------
def plot_names(tree: dict) -> tuple[str, ...]:
    """Every figure the analysis of a result tree offers (a sweep: its map)."""
    from .results import plots_sweep

    kind = _kind(tree, "<result>")
    return plots_sweep.PLOTS if kind == "sweep" else analyses.REGISTRY[kind].plots


def _kind(tree: dict, where) -> str:
    kind = str(tree.get("@attrs", {}).get("analysis", ""))
    if kind != "sweep" and kind not in analyses.REGISTRY:
        raise io.ResultFileError(f"{where}: not a result file of hmdyn (its analysis is "
                                 f"{kind or 'not recorded'!r}; allowed: "
                                 f"{', '.join((*analyses.REGISTRY, 'sweep'))})")
    return kind


def stored_scenario(tree: dict, where="<result>") -> Scenario:
    """The scenario a result was made from, read back from the text its file stores (its
    settings of the figures: ``output.axis``, ``output.dpi``, ``branches``, ``output.gif``)."""
    from .scenario import ScenarioError, loads

    at = tree.get("@attrs", {})
    text = at.get("scenario")
    if not isinstance(text, str) or not text.strip():
        raise io.ResultFileError(f"{where}: holds no scenario text to redraw its figures from")
    try:
        return loads(text, source=f"{where} (its stored scenario)", name=at.get("name"))
    except ScenarioError as exc:
        raise io.ResultFileError(f"{exc} (written by hmdyn {at.get('hmdyn_version', '?')}; "
                                 "redraw it with that version)") from None


def _which(tree: dict, which, sc) -> tuple[str, ...]:
    offered = plot_names(tree)
    if which is None:  # what the run drew
        if sc is None:
            return offered
        return tuple(sc.output.plots or analyses.REGISTRY[sc.analysis].default_plots)
    names = (which,) if isinstance(which, str) else tuple(which)
    if names == ("all",):
        return offered
    bad = [w for w in names if w not in offered]
    if bad or not names:
        raise io.ResultFileError(f"{bad[0] if bad else 'no figure'!r} is not a figure of a "
                                 f"{_kind(tree, '')} result (allowed: {', '.join(offered)}, "
                                 "or all)")
    return names


def figures(tree: dict, which=None, where="<result>", sc: Scenario | None = None) -> dict:
    """``{plot: Figure}`` of a result tree, drawn from the tree and its stored scenario only.

    ``which``: None for the figures the run drew (``output.plots``, else the analysis's
    defaults), ``"all"`` for every figure its analysis offers, or names of them."""
    kind = _kind(tree, where)
    if kind == "sweep":
        from .results import plots_sweep

        return {w: plots_sweep.plot_map(tree) for w in _which(tree, which, None)}
    sc = sc or stored_scenario(tree, where)
    return analysis(kind).figures(tree, _which(tree, which, sc), sc)


def redraw(h5: str | Path, outdir: str | Path | None = None, which=None) -> list[Path]:
    """Draw the figures ``which`` (as :func:`figures`) of the result file ``h5`` into
    ``outdir`` (default: the file's folder) as ``<name>_<plot>.png`` at the scenario's
    ``output.dpi``, committed as one set (:class:`~hmdyn.results.outputs.ResultSet`: an error or
    an interrupt leaves ``outdir`` as it was); the paths written."""
    from .results import outputs, style

    h5 = Path(h5)
    tree = io.read_tree(h5)
    kind = _kind(tree, h5)
    name = str(tree["@attrs"].get("name") or h5.stem)
    sc = None if kind == "sweep" else stored_scenario(tree, h5)
    figs = figures(tree, which, h5, sc)  # every mistake found before a file is written
    dpi = 150 if sc is None else sc.output.dpi
    outdir = h5.parent if outdir is None else Path(outdir)
    members = [style.png_path(".", name, w).name for w in figs]
    with outputs.ResultSet(outdir, name, members) as rs:
        for w, fig in figs.items():
            style.save(fig, style.png_path(rs.dir, name, w), dpi)
        return rs.commit()
