"""Result files as pandas tables: a sweep's table (one row per cell, as its CSV) and a dynamic
run's time histories. pandas is imported here only, when a table is asked for."""

from __future__ import annotations

import json

import numpy as np

__all__ = ["sweep_table", "histories"]

#: the groups of a dynamic result whose 1-D datasets are histories over /time/tau
HISTORY_GROUPS = ("time", "field", "tip", "energy")
#: the columns in this order first (a file lists a group's datasets by name); others after
FIRST = ("tau", "alpha_deg", "pstar", "theta_L", "dx", "dy", "kinetic", "potential")


def sweep_table(tree: dict):
    """The ``/cells`` table of a sweep result tree as a :class:`pandas.DataFrame`: one row per
    finished cell in the sweep's order, one column per swept key path (``/sweep/keys``), then
    one per table column (the ``columns`` attribute of ``/sweep``), as the sweep's CSV."""
    import pandas as pd

    cells = tree["cells"]
    keys = [str(k) for k in np.atleast_1d(tree["sweep"].get("keys", []))]
    columns = list(json.loads(tree["sweep"]["@attrs"]["columns"]))
    data = {}
    for k in keys:
        data[k] = _column(cells["params"][k])
    for c in columns:
        if c in cells:
            data[c] = _column(cells[c])
    return pd.DataFrame(data, columns=keys + [c for c in columns if c in cells])


def _column(v):
    if isinstance(v, list | tuple):
        return [str(x) for x in v]
    a = np.atleast_1d(np.asarray(v))
    if a.dtype.kind in "SO":
        return [x.decode() if isinstance(x, bytes) else str(x) for x in a]
    return a


def histories(tree: dict, dense: bool = False):
    """A dynamic result's histories as a :class:`pandas.DataFrame`: one row per output time,
    a column per 1-D dataset of ``/time``, ``/field``, ``/tip`` and ``/energy`` of that length
    (``tau, alpha_deg, pstar, theta_L, dx, dy, kinetic, potential``). With ``dense`` the
    samples of the snap windows are merged in, in tau
    (:func:`hmdyn.results.plots_dynamic.history`)."""
    import pandas as pd

    from .plots_dynamic import history

    t = history(tree) if dense else tree
    n = np.asarray(t["time"]["tau"]).size
    data = {}
    for grp in HISTORY_GROUPS:
        for k, v in t.get(grp, {}).items():
            a = np.asarray(v) if k != "@attrs" else None
            if a is not None and a.ndim == 1 and a.size == n:
                data[k if k not in data else f"{grp}/{k}"] = a
    order = sorted(data, key=lambda k: (FIRST.index(k) if k in FIRST else len(FIRST)))
    return pd.DataFrame({k: data[k] for k in order})
