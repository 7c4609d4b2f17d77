"""The map of a sweep table, drawn from its file: one panel per output column over one or two
swept keys, as curves (one per value of the second key) or a heat map, with the static fold
locus under the snap angles when the file holds it, and an inset that magnifies the curves
where they lie closer together than the panel can show.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .io import read_tree
from .style import cmap, figure, save, titled

__all__ = ["plot_sweep", "plot_map", "draw_sweep", "PLOTS", "closeness"]

#: a sweep's figures by name: ``OUTDIR/<name>_map.png``
PLOTS = ("map",)
#: curves closer than this share of their panel's height get a magnifying inset
CLOSE = 0.03

_SWEEP_LABELS = {
    "snap_alpha_deg": r"$\alpha$ at the snap (deg)", "snap_pstar": r"$P^*$ at the snap",
    "snap_tau": r"$\tau$ at the snap", "lag_deg": r"lag behind the static fold (deg of $\alpha$)",
    "lag_tau": r"lag behind the static fold ($\tau$)",
    "fold_alpha_deg": r"static fold $\alpha$ (deg)",
    "error_estimate": "error estimate (rad)", "n_steps": "solver steps",
    "wall_time": "wall time per cell (s)", "solve_time": "solve time per cell (s)",
    "settle_tau": r"settled at $\tau$", "n_snaps": "snaps",
    "accuracy_estimate": "accuracy estimate (rad)",
}


def _param_label(key: str) -> str:
    if key.endswith("pstar"):
        return f"$P^*$ ({key})"
    if key.endswith("alpha_deg"):
        return rf"$\alpha$, deg ({key})"
    return key


def plot_sweep(tree):
    """Outputs of a sweep table over one or two swept keys, one panel per output: curves (one
    per value of the second key) or a heat map; the static fold locus under the snap angles
    when the file holds it; curves that lie closer together than a few percent of their panel
    are magnified in an inset (:func:`_magnify`)."""
    mp = json.loads(tree["sweep"]["@attrs"]["map"])
    values = mp["value"] if isinstance(mp["value"], list) else [mp["value"]]
    cells = tree["cells"]
    done = np.array([str(s) == "done" for s in np.atleast_1d(cells["status"])], dtype=bool)
    xraw = np.atleast_1d(cells["params"][mp["x"]])[done]
    ticks = None
    if xraw.dtype.kind in "fiub":
        x = xraw.astype(float)
    else:  # a swept text key (a branch, an integrator): one position per value
        ticks = sorted({str(t) for t in xraw})
        x = np.array([ticks.index(str(t)) for t in xraw], dtype=float)
    second = mp.get("second")
    s = np.atleast_1d(cells["params"][second])[done] if second is not None else None
    fig, axes = figure(1, len(values), figsize=(6.0 * len(values), 4.9), squeeze=False)
    for ax, value in zip(axes[0], values, strict=True):
        v = np.asarray(np.atleast_1d(cells[value]), dtype=float)[done]
        if mp["kind"] == "heat" and s is not None:
            _sweep_heat(fig, ax, x, s, v, value, second)
        else:
            _sweep_lines(ax, x, s, v, value, second, mp.get("legend", "{key} = {value:g}"))
        fl = tree.get("static", {}).get("fold_locus")
        if (fl is not None and value == "snap_alpha_deg" and mp["x"].endswith("pstar")
                and mp["kind"] != "heat"):
            ax.plot(np.atleast_1d(fl["pstar"]), np.atleast_1d(fl["alpha_deg"]), "k--", lw=1.2,
                    label="static first fold (statics)")
        if value == "lag_deg":
            ax.set_ylim(bottom=0.0)
        inset = (mp["kind"] != "heat" and s is not None and ticks is None
                 and closeness(x, s, v) < CLOSE)
        _axes(ax, mp["x"], ticks, "lower left" if inset else "best")
        if inset:
            _magnify(ax, x, v)
    n_failed = int((~done).sum())
    what = f"{int(done.sum())} cells drawn" + (f", {n_failed} failed (not drawn)"
                                                if n_failed else "")
    return titled(fig, tree, what)


def _axes(ax, xkey, ticks, legend_at):
    from matplotlib.ticker import MaxNLocator

    ax.set_xlabel(_param_label(xkey))
    if ticks is not None:
        ax.set_xticks(range(len(ticks)), ticks)
    else:
        ax.xaxis.set_major_locator(MaxNLocator(6))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc=legend_at)
    ax.grid(alpha=0.3)


def closeness(x, s, v) -> float:
    """How close the curves of a panel lie: the median over the x values every curve has of
    their spread there (largest minus smallest value), over the panel's whole range of
    values. NaN with fewer than two curves."""
    groups = sorted(set(s.tolist()))
    if len(groups) < 2 or not np.isfinite(v).any():
        return np.nan
    span = np.nanmax(v) - np.nanmin(v)
    spreads = []
    for xi in np.unique(x):
        at = [v[(x == xi) & np.array([si == g for si in s])] for g in groups]
        if all(a.size and np.isfinite(a).all() for a in at):
            vals = np.concatenate(at)
            spreads.append(vals.max() - vals.min())
    if not spreads or not span > 0:
        return np.nan
    return float(np.median(spreads) / span)


def _magnify(ax, x, v):
    """An inset around the middle grid value of x, a third of a grid step either side (for
    curves that lie closer than :data:`CLOSE` of the panel): the same lines, the fold line
    too, at a scale where their differences are a good part of the inset's height."""
    xs = np.unique(x[np.isfinite(v)])
    if xs.size < 2:
        return None
    k = xs.size // 2
    half = np.min(np.diff(xs)) / 3.0
    lo, hi = xs[k] - half, xs[k] + half
    ys = []
    for line in ax.get_lines():
        lx, ly = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        o = np.argsort(lx)
        lx, ly = lx[o], ly[o]
        if lx.size and lx[0] <= hi and lx[-1] >= lo:
            inside = ly[(lx >= lo) & (lx <= hi)]
            ys.extend([*np.interp([lo, hi], lx, ly), *inside])
    ys = np.asarray([y for y in ys if np.isfinite(y)])
    if ys.size == 0:
        return None
    pad = 0.12 * max(np.ptp(ys), 1e-12)
    iax = ax.inset_axes((0.56, 0.56, 0.41, 0.39))
    for line in ax.get_lines():
        iax.plot(line.get_xdata(), line.get_ydata(), color=line.get_color(),
                 ls=line.get_linestyle(), marker=line.get_marker(), ms=line.get_markersize(),
                 lw=line.get_linewidth())
    iax.set_xlim(lo, hi)
    iax.set_ylim(ys.min() - pad, ys.max() + pad)
    iax.tick_params(labelsize=6)
    iax.grid(alpha=0.3)
    iax.set_title("magnified", fontsize=7, pad=2)
    ax.indicate_inset_zoom(iax, edgecolor="0.4")
    return iax


def _sweep_lines(ax, x, s, v, value, second, legend):
    groups = [(None, np.ones(x.size, dtype=bool))] if s is None else [
        (g, np.array([si == g for si in s])) for g in sorted(set(s.tolist()))]
    cm = cmap("viridis")
    for j, (g, sel) in enumerate(groups):
        o = np.argsort(x[sel])
        if g is None:
            lab = None
        elif isinstance(g, int | float):
            lab = legend.format(key=second, value=g)
        else:
            lab = f"{second} = {g}"
        ax.plot(x[sel][o], v[sel][o], "o-", ms=3.5, lw=1.4, label=lab,
                color=cm(0.15 + 0.7 * j / max(len(groups) - 1, 1)))
    ax.set_ylabel(_SWEEP_LABELS.get(value, value))


def _sweep_heat(fig, ax, x, s, v, value, second):
    sl = [str(t) for t in s]
    ylab = sorted(set(sl))
    numeric_y = s.dtype.kind in "fiub"
    sy = s.astype(float) if numeric_y else np.array([ylab.index(t) for t in sl], float)
    xs, ys = np.unique(x), np.unique(sy)
    Z = np.full((ys.size, xs.size), np.nan)
    for xi, si, vi in zip(x, sy, v, strict=True):
        Z[np.searchsorted(ys, si), np.searchsorted(xs, xi)] = vi
    m = ax.pcolormesh(xs, ys, Z, shading="nearest", cmap="viridis")
    fig.colorbar(m, ax=ax, label=_SWEEP_LABELS.get(value, value))
    ax.set_ylabel(_param_label(second))
    if not numeric_y:
        ax.set_yticks(range(len(ylab)), ylab)


def plot_map(tree):
    """A sweep's map: a threshold sweep's own figure (``map.kind: threshold``,
    :mod:`hmdyn.results.threshold_plot`), else :func:`plot_sweep`."""
    if json.loads(tree["sweep"]["@attrs"]["map"]).get("kind") == "threshold":
        from .threshold_plot import plot_threshold

        return plot_threshold(tree)
    return plot_sweep(tree)


def draw_sweep(h5_path, out_png, *, dpi=150) -> Path:
    """Draw the map of a sweep table file to ``out_png``."""
    return save(plot_map(read_tree(h5_path)), out_png, dpi=dpi)
