"""The figure of a threshold sweep (``sweep.threshold``, ``map.kind: threshold``): the smallest
value of the bisected key at which the beam snaps, against a key of the grid, from the sweep
table alone (its ``/threshold`` group, its cells and, with ``map.overlay: snap_threshold``, the
quasi-static limit and the linear resonance of ``/static/snap_threshold``)."""

from __future__ import annotations

import json

import numpy as np

from .style import figure, titled

__all__ = ["plot_threshold", "key_label"]

_LABELS = {
    "field.oscillation.frequency": r"drive frequency $f$ (cycles per unit $\tau$)",
    "field.oscillation.frequency_hz": r"drive frequency $f$ (Hz)",
    "field.oscillation.alpha_deg": r"amplitude of the field angle $A$ (deg)",
    "field.oscillation.pstar": r"amplitude of $P^*$",
    "field.oscillation.Ba_mT": r"amplitude of $|B^a|$ (mT)",
    "field.oscillation.Ba_T": r"amplitude of $|B^a|$ (T)",
}


def key_label(key: str) -> str:
    """An axis label for a swept key path."""
    return _LABELS.get(key, key)


def _cells(tree, xkey, key):
    c = tree["cells"]
    ok = np.array([str(s) == "done" for s in np.atleast_1d(c["status"])], dtype=bool)
    x = np.asarray(np.atleast_1d(c["params"][xkey]), dtype=float)[ok]
    y = np.asarray(np.atleast_1d(c["params"][key]), dtype=float)[ok]
    snapped = np.asarray(np.atleast_1d(c["n_snaps"]))[ok] > 0
    return x, y, snapped


def plot_threshold(tree):
    """The threshold against the map's x key: the bracket of each line (a bar from the largest
    value that does not snap to the smallest that does), every cell run (filled: snapped), and
    the quasi-static limit and the linear resonance when the table holds them."""
    mp = json.loads(tree["sweep"]["@attrs"]["map"])
    th = tree["static"]["threshold"]
    key, xkey = th["@attrs"]["key"], mp["x"]
    fig, ax = figure(figsize=(7.4, 5.0))
    x, y, snapped = _cells(tree, xkey, key)
    ax.plot(x[~snapped], y[~snapped], "o", mfc="white", mec="0.55", ms=3.5, lw=0,
            label="a cell that stays on its branch")
    ax.plot(x[snapped], y[snapped], "o", color="#d62728", ms=3.0, alpha=0.6, lw=0,
            label="a cell that snaps")
    lx = np.asarray(th["params"][xkey], dtype=float)
    lo, hi = np.asarray(th["lo"], dtype=float), np.asarray(th["hi"], dtype=float)
    status = [str(s) for s in np.atleast_1d(th["status"])]
    br = np.array([s == "bracketed" for s in status])
    o = np.argsort(lx[br])
    ax.errorbar(lx[br][o], 0.5 * (lo + hi)[br][o], yerr=0.5 * (hi - lo)[br][o], fmt="k-",
                lw=1.6, capsize=2, label="threshold (bisected)")
    up = np.array([s == "above" for s in status])
    if up.any():
        ax.plot(lx[up], lo[up], "k^", ms=6, label="above the largest value (none snapped)")
    st = tree["static"].get("snap_threshold")
    if st is not None:
        at = st["@attrs"]
        if np.isfinite(at["quasi_static"]):
            ax.axhline(at["quasi_static"], color="#1f77b4", ls="--", lw=1.2,
                       label=f"quasi-static limit: distance to the fold of {at['branch']} "
                             f"({at['quasi_static']:.3f}, statics)")
        ax.axvline(at["resonance"], color="#2ca02c", ls=":", lw=1.4,
                   label=f"linear resonance of {at['branch']} at the mean field "
                         f"({at['resonance']:.4g}, second variation and mass)")
    if lx.size and lx.min() > 0 and lx.max() / lx.min() > 10:
        from matplotlib.ticker import FuncFormatter, NullFormatter

        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(key_label(xkey))
    ax.set_ylabel(key_label(key))
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best", framealpha=0.85)
    n = int(np.sum([str(s) == "done" for s in np.atleast_1d(tree["cells"]["status"])]))
    return titled(fig, tree, f"the smallest oscillation that snaps the beam ({n} cells)")
