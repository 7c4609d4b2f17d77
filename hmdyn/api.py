"""The Python API: load a scenario, run it, open a result — for notebooks and scripts.

A :class:`Result` holds the key tree of its HDF5 file (the layout in docs/output.md), reads nothing
lazily and pickles, so sweeps can ship it between processes.

Examples
--------
>>> import hmdyn
>>> sc = hmdyn.load("ramp_alpha")                      # a file, or a shipped scenario's name
>>> sc = sc.replace({"output.gif.enabled": False, "field.program[*].pstar": 0.005})
>>> r = hmdyn.run(sc)                                  # nothing written; or run(sc, "out")
>>> r.snaps[0]["alpha_deg"], r.solver["n_steps"]
>>> r.tau, r.theta_L                                   # the arrays of the HDF5 layout
>>> r.save("ramp.h5"); hmdyn.open("ramp.h5").theta_L   # the same arrays back
>>> r.summary                                          # what the run said (kept in its file)
>>> figs = r.plot("all")                               # {name: matplotlib Figure}
>>> r.to_dataframe()                                   # the histories as a pandas DataFrame
>>> hmdyn.open("out/snap_locus.h5").table              # a sweep's table, one row per cell
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .scenario import Scenario, ScenarioError

__all__ = ["load", "run", "open", "Result"]


def load(path_or_name: str | Path):
    """A validated :class:`~hmdyn.scenario.Scenario` (or :class:`~hmdyn.sweep.Sweep`) from a
    file, or from the shipped scenario of that name (``"ramp_alpha"``)."""
    from . import scenario
    from .scenario import shipped
    from .sweep import is_sweep, load_sweep

    p, _ = shipped.resolve(path_or_name)
    return load_sweep(p) if is_sweep(p) else scenario.load(p)


def run(sc, outdir: str | Path | None = None, *, progress=None, figures: bool = True):
    """Run a scenario; its :class:`Result`.

    Parameters
    ----------
    sc : Scenario or Sweep
    outdir : path, optional
        Write ``outdir/<name>.h5`` and the figures there (as ``hmdyn run``). With None nothing
        is written: the result is computed and kept in memory (no figures).
    progress : callable, optional
        Receives status lines.
    figures : bool
        With ``outdir``: draw the figures the scenario asks for.
    """
    from .sweep import Sweep

    if outdir is not None:
        from .results.outputs import OutputFolderError, blank_folder_problem

        blank = blank_folder_problem(outdir)
        if blank:
            raise OutputFolderError(f"outdir {outdir!r}: {blank}")
    if isinstance(sc, Sweep):
        if outdir is None:
            raise ScenarioError(f"{sc.source}: a sweep writes its table as cells finish; give "
                                "outdir")
        from .sweep import run_sweep

        out = run_sweep(sc, outdir, say=progress, bar=progress is not None)
        return open(out.h5, summary=out.summary)
    if not isinstance(sc, Scenario):
        raise TypeError(f"run() takes a Scenario from hmdyn.load, not {type(sc).__name__}")
    from . import orchestrator

    if outdir is not None:
        out = orchestrator.run(sc, Path(outdir), progress=progress, figures=figures)
        return open(out.h5, summary=out.summary)
    from .results import io

    orchestrator.prepare(sc)  # the checks hmdyn run makes before it starts
    tree, summary = orchestrator.compute(sc, progress)
    return Result(io.roundtrip(tree), summary=summary)


def open(path: str | Path, *, summary=None) -> Result:  # noqa: A001 - hmdyn.open, like io.open
    """A :class:`Result` read back from a result file written by hmdyn.

    The file's structure is checked against the layout its ``analysis`` attribute claims before
    anything is read (:func:`hmdyn.results.io.read_tree`): a file hmdyn did not write, a damaged
    one or one too large to read whole raises :class:`~hmdyn.results.io.ResultFileError` naming
    the file and the part."""
    from .results import io

    return Result(io.read_tree(path, layout=True), path=Path(path), summary=summary)


def _leaves(tree: dict, prefix: str = ""):
    for k, v in tree.items():
        if k == "@attrs":
            continue
        p = f"{prefix}/{k}" if prefix else k
        if isinstance(v, dict):
            yield from _leaves(v, p)
        else:
            yield p, v


class Result:
    """A result: the arrays of its HDF5 layout as attributes, its events and solver statistics.

    ``result.tau``, ``result.theta_L``, ``result.theta`` ... are the datasets of the layout,
    named by their last path component, the shallowest where several share it (``theta_L`` is
    ``tip/theta_L``; ``result["static/B3/theta_L"]`` reaches any path, ``result.keys()`` lists
    them). ``result.snaps`` is a list of dicts with the keys
    of ``/events/snap``, ``result.solver`` the ``/solver`` attributes, ``result.attrs`` the
    root attributes (provenance: scenario text, versions).
    """

    def __init__(self, tree: dict, path: Path | None = None, summary=None):
        self.tree = tree
        self.path = path
        if summary is None:  # the lines the run printed, kept in its file
            stored = tree.get("@attrs", {}).get("summary", "")
            summary = stored.split("\n") if isinstance(stored, str) and stored else []
        self.summary = list(summary)
        # a name means its shallowest dataset (tip/theta_L, not static/B3/theta_L), where that
        # is unique
        names: dict[str, list[str]] = {}
        for p, _ in _leaves(tree):
            names.setdefault(p.rsplit("/", 1)[-1], []).append(p)
        self._by_name = {}
        for n, ps in names.items():
            depth = min(p.count("/") for p in ps)
            top = [p for p in ps if p.count("/") == depth]
            if len(top) == 1:
                self._by_name[n] = top[0]

    # access ------------------------------------------------------------------------------
    def __getitem__(self, path: str):
        cur = self.tree
        for part in path.strip("/").split("/"):
            if not isinstance(cur, dict) or part not in cur:
                raise KeyError(f"{path}: not in this result (keys(): the dataset paths)")
            cur = cur[part]
        return cur

    def __getattr__(self, name: str):
        if name.startswith("_") or name in ("tree", "path", "summary"):
            raise AttributeError(name)
        by_name = self.__dict__.get("_by_name", {})
        if name in by_name:
            return self[by_name[name]]
        raise AttributeError(f"{type(self).__name__} has no {name!r} (datasets by unique "
                             "name: see dir(); any path: result['group/name'])")

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self._by_name))

    def keys(self) -> list[str]:
        """Paths of every dataset, ``"tip/theta_L"`` style."""
        return [p for p, _ in _leaves(self.tree)]

    @property
    def attrs(self) -> dict:
        return dict(self.tree.get("@attrs", {}))

    @property
    def analysis(self) -> str:
        return str(self.attrs.get("analysis", ""))

    @property
    def solver(self) -> dict:
        """The ``/solver`` attributes of a dynamic result (empty for static ones)."""
        return dict(self.tree.get("solver", {}).get("@attrs", {}))

    @property
    def snaps(self) -> list[dict]:
        """One dict per snap, with the keys of ``/events/snap``."""
        g = self.tree.get("events", {}).get("snap")
        if not g:
            return []
        cols = {k: np.atleast_1d(v) for k, v in g.items() if k != "@attrs"}
        n = min((len(v) for v in cols.values()), default=0)
        return [{k: (v[i].item() if isinstance(v[i], np.generic) else v[i])
                 for k, v in cols.items()} for i in range(n)]

    # figures and tables --------------------------------------------------------------------
    def plot(self, which=None) -> dict:
        """The result's figures as ``{name: matplotlib.figure.Figure}``, drawn from the result
        alone (its arrays and the scenario text it stores), as ``hmdyn plot`` draws them.

        Parameters
        ----------
        which : str or list of str, optional
            Names of figures its analysis offers (``hmdyn keys``: ``output.plots``; a sweep:
            ``"map"``), ``"all"`` for every one; default: those the run drew.
        """
        from . import orchestrator

        return orchestrator.figures(self.tree, which, self.path or "<result>")

    @property
    def table(self):
        """A sweep's table as a :class:`pandas.DataFrame`: one row per finished cell, in the
        sweep's order; one column per swept key path, then one per table column
        (``hmdyn.sweep.COLUMNS``), equal to the table's CSV file."""
        from .results.tables import sweep_table

        if self.analysis != "sweep":  # (not AttributeError: __getattr__ would hide this)
            raise ValueError(f"{self!r} is not a sweep; .table is a sweep's table "
                             "(.to_dataframe() gives a dynamic run's histories)")
        return sweep_table(self.tree)

    def to_dataframe(self, dense: bool = False):
        """A dynamic run's time histories as a :class:`pandas.DataFrame`: one row per output
        time, a column per 1-D history of ``/time``, ``/field``, ``/tip``, ``/energy``.

        Parameters
        ----------
        dense : bool
            Merge the dense samples of each snap's window (``/windows/wNN``) into the rows,
            in tau: the snap resolved whatever ``output.every`` was.
        """
        from .results.tables import histories

        if self.analysis != "dynamics":
            raise ValueError(f"{self!r}: to_dataframe() is for dynamic results (analysis "
                             "dynamics); a sweep's table is .table")
        return histories(self.tree, dense=dense)

    def save(self, path: str | Path) -> Path:
        """Write the result to ``path`` (atomically), in the layout ``hmdyn run`` writes."""
        from .results import io

        return io.write_tree(path, self.tree)

    def __repr__(self):
        where = f" from {self.path}" if self.path else ""
        return (f"<hmdyn Result {self.attrs.get('name', '')!r} ({self.analysis}){where}: "
                f"{len(self.keys())} datasets>")
