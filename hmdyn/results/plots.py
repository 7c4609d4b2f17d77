"""Figures of the static analyses drawn from result trees only (never from the model), in the
style of the paper's panels, and the work-precision figure of ``hmdyn bench``.

Each ``plot_*`` takes the tree read by :func:`hmdyn.results.io.read_tree` and returns a
:class:`matplotlib.figure.Figure` titled with its scene (:func:`hmdyn.results.style.titled`);
:func:`hmdyn.results.style.save` writes one atomically. The dynamic figures are in
:mod:`hmdyn.results.plots_dynamic`, the sweep map in :mod:`hmdyn.results.plots_sweep`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.labels import label_key
from ..model.physics import DEFAULT_DAMPING, deg_text
from .beamart import arrows_of, color
from .style import YLABEL, cmap, figure, save, titled
from .style import xlabel as _xlabel

__all__ = ["save", "plot_branches", "plot_shapes", "plot_family",
           "plot_locus", "plot_branch_tip_path", "plot_tip_path", "plot_verify",
           "plot_critical_points", "plot_workprecision", "YLABEL"]


def _segments(x, y, stable):
    """Split a curve into runs of equal stability (each run shares its end points)."""
    runs, start = [], 0
    for i in range(1, len(x)):
        if stable[i] != stable[start]:
            runs.append((x[start : i + 1], y[start : i + 1], bool(stable[start])))
            start = i
    runs.append((x[start:], y[start:], bool(stable[start])))
    return runs


def _labelled(group):
    """``(label, subgroup)`` pairs of a group of branches in B1, B2, ... (or R, F1a, ...)
    order."""
    return sorted(((k, v) for k, v in group.items() if k != "@attrs"),
                  key=lambda kv: label_key(kv[0]))


def _diagrams(tree):
    """``[(title, group), ...]``: the single root diagram or each of /diagrams/*."""
    if "branches" in tree:
        return [("", tree)]
    return [(f"alpha = {deg_text(g['@attrs']['alpha_deg'])} deg", g)
            for _, g in sorted(tree.get("diagrams", {}).items()) if isinstance(g, dict)
            and "branches" in g]


def plot_branches(tree, quantity="theta_L", axis="pstar", labels=None):
    """Quantity against P* (or P) for every branch; solid = stable, dashed = unstable."""
    diags = _diagrams(tree)
    fig, axes = figure(1, len(diags), figsize=(5.6 * len(diags), 4.2), squeeze=False)
    for ax, (title, d) in zip(axes[0], diags, strict=True):
        for lab, b in _labelled(d["branches"]):
            if labels and lab not in labels:
                continue
            x, y = np.asarray(b[axis]), np.asarray(b[quantity])
            for xs, ys, st in _segments(x, y, np.asarray(b["stable"]) > 0):
                ax.plot(xs, ys, "-" if st else "--", color=color(lab), lw=1.6)
            k = int(np.argmax(x))
            ax.annotate(lab, (x[k], y[k]), xytext=(4, 0), textcoords="offset points",
                        color=color(lab), fontsize=9, va="center")
        f = d.get("folds", {})
        if len(np.atleast_1d(f.get("pstar", []))):
            q = {"theta_L": f["theta_L"], "dy": f["dy"], "dx": f["dx"]}.get(quantity)
            if q is not None:
                for kind, xx, yy in zip(f["kind"], f[axis], q, strict=True):
                    ax.plot(xx, yy, "s" if kind == "pitchfork" else "o", mfc="white",
                            mec="k", ms=6, zorder=5)
        if quantity == "min_eig":
            ax.axhline(0.0, color="k", lw=0.6)
        at = d["@attrs"]
        ax.set_title(title or f"alpha = {deg_text(at['alpha_deg'])} deg, L/h = "
                     f"{np.sqrt(at['S'] / 12):.4g}", fontsize=10)
        ax.set_xlabel(_xlabel(axis))
        ax.set_ylabel(YLABEL.get(quantity, quantity))
        ax.grid(alpha=0.3)
    axes[0][0].plot([], [], "k-", label="stable")
    axes[0][0].plot([], [], "k--", label="unstable")
    axes[0][0].plot([], [], "o", mfc="white", mec="k", label="fold")
    axes[0][0].plot([], [], "s", mfc="white", mec="k", label="pitchfork")
    axes[0][0].legend(fontsize=7, loc="lower left", framealpha=0.8)
    return titled(fig, tree)


def plot_shapes(tree, axis="pstar", labels=None, n_shapes=6):
    """Deformed configurations along each branch (the paper's Figs. 5c-d, 6c-e); with a
    programmed magnetization, arrows along each shape show its direction (theta + phi)."""
    title, d = _diagrams(tree)[0]
    arrows = arrows_of(tree)
    labs = [lab for lab, _ in _labelled(d["branches"]) if not labels or lab in labels]
    fig, axes = figure(1, len(labs), figsize=(3.0 * len(labs), 3.4), squeeze=False)
    for ax, lab in zip(axes[0], labs, strict=True):
        b = d["branches"][lab]
        ps = np.asarray(b[axis])
        picks = np.unique(np.linspace(0, len(ps) - 1, n_shapes).round().astype(int))
        cm = cmap("viridis")
        for j, k in enumerate(picks):
            c = cm(j / max(1, len(picks) - 1))
            ax.plot(b["x"][k], b["y"][k], color=c, lw=1.4,
                    ls="-" if b["stable"][k] else "--",
                    label=f"{'P*' if axis == 'pstar' else 'P'}={ps[k]:.4g}")
            if arrows is not None:
                ax.quiver(*arrows.at(b["theta"][k], b["x"][k], b["y"][k]), color=c,
                          angles="xy", scale_units="xy", scale=1.0, width=0.006, zorder=4)
        ax.plot([0, 0], [-0.08, 0.08], color="k", lw=3)  # the clamp
        ax.set_aspect("equal")
        ax.set_xlim(-1.05, 1.1)
        ax.set_ylim(-1.05, 1.05)
        ax.set_title(lab, color=color(lab))
        ax.legend(fontsize=6, loc="lower left")
        ax.grid(alpha=0.3)
    return titled(fig, tree, "deformed configurations"
                  + (f", {title}" if title else ""))


def _curve_label(g, sweep):
    at = g["@attrs"]
    return (f"L/h = {at['slenderness']:.4g}" if sweep == "slenderness"
            else f"alpha = {deg_text(at['alpha_deg'])}")


def plot_family(tree, quantity="theta_L", axis="pstar"):
    """One branch over several angles (or slendernesses) against P* or P (Figs. 2, 4a-b, 9)."""
    fam = tree["family"]
    sweep = fam["@attrs"]["sweep"]
    fig, ax = figure(figsize=(5.6, 4.2))
    cm = cmap("plasma")
    keys = sorted(k for k in fam if k != "@attrs")
    for i, k in enumerate(keys):
        g = fam[k]
        ax.plot(g[axis], g[quantity], color=cm(i / max(1, len(keys))), lw=1.5,
                label=_curve_label(g, sweep))
    lab = fam[keys[0]]["@attrs"]["label"] if keys else ""
    ax.set_xlabel(_xlabel(axis))
    ax.set_ylabel(YLABEL.get(quantity, quantity))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return titled(fig, tree, f"{lab} family")


def _resample(x, y, m=200):
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    if s[-1] == 0:
        return np.full(m, x[0]), np.full(m, y[0])
    t = np.linspace(0.0, s[-1], m)
    return np.interp(t, s, x), np.interp(t, s, y)


def plot_tip_path(tree):
    """Tip trajectories (dx, dy) and, with ``/workspace``, the region they sweep (Figs. 4c, 10)."""
    fam = tree["family"]
    keys = sorted(k for k in fam if k != "@attrs")
    fig, ax = figure(figsize=(5.2, 5.2))
    ws = tree.get("workspace")
    if ws is not None:
        xs = [_resample(np.asarray(fam[k]["dx"]), np.asarray(fam[k]["dy"])) for k in keys]
        for (x1, y1), (x2, y2) in zip(xs[:-1], xs[1:], strict=True):
            ax.fill(np.concatenate([x1, x2[::-1]]), np.concatenate([y1, y2[::-1]]),
                    color="#ffd54f", lw=0, zorder=0)
        for name, style in (("lower", "-."), ("upper", "-.")):
            g = ws.get(name)
            if g is not None:
                ax.plot(g["dx"], g["dy"], "k" + style, lw=1.0, zorder=3)
    sweep = fam["@attrs"]["sweep"]
    for k in keys:
        g = fam[k]
        ax.plot(g["dx"], g["dy"], "--", lw=1.0, zorder=2, label=_curve_label(g, sweep))
    ax.plot([0, 1], [0, 0], color="0.6", lw=0.8)
    ax.plot([0], [0], "ks")
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\delta x$")
    ax.set_ylabel(r"$\delta y$")
    ax.grid(alpha=0.3)
    if len(keys) <= 12:
        ax.legend(fontsize=6, loc="best")
    return titled(fig, tree, "tip paths" + (" and the workspace they sweep" if ws else ""))


def plot_locus(tree, quantity="theta_L", axis="pstar"):
    """Locus of the first fold as alpha varies (Fig. 8a-b), each point labelled by its angle."""
    g = tree["fold_locus"]
    fig, ax = figure(figsize=(5.6, 4.2))
    if quantity == "pstar":
        ax.plot(g["alpha_deg"], g[axis], "o-", ms=3)
        ax.set_xlabel(r"$\alpha$ (deg)")
        ax.set_ylabel(_xlabel(axis))
    else:
        ax.plot(g[axis], g[quantity], "o-", ms=3, color="#d62728")
        for a, x, y in zip(g["alpha_deg"], g[axis], g[quantity], strict=True):
            if round(a) % 30 == 0:
                ax.annotate(f"{a:g}", (x, y), xytext=(3, 3), textcoords="offset points",
                            fontsize=7)
        ax.set_xlabel(_xlabel(axis))
        ax.set_ylabel(YLABEL.get(quantity, quantity))
    ax.grid(alpha=0.3)
    return titled(fig, tree, "first bifurcation (start of B3) as alpha varies")


def plot_verify(tree, axis="pstar"):
    """The branch diagram with the perturbed points: filled = returns, cross = departs; a red
    ring marks a verdict that disagrees with the second variation."""
    fig = plot_branches(tree, "theta_L", axis)
    v = tree["verify"]
    alphas = np.atleast_1d(v["alpha_deg"])
    for ax, (_, d) in zip(fig.axes, _diagrams(tree), strict=False):
        sel = np.isclose(alphas, d["@attrs"]["alpha_deg"])
        x = np.asarray(v[axis] if axis in v else v["pstar"])[sel]
        y = np.asarray(v["theta_L"])[sel]
        ret = np.array([p == "returns" for p in np.atleast_1d(v["perturbation"])])[sel]
        bad = (np.asarray(v["agree"]) == 0)[sel]
        ax.plot(x[ret], y[ret], "o", color="#2e7d32", ms=6, zorder=6, label="returns")
        ax.plot(x[~ret], y[~ret], "x", color="#c62828", ms=7, mew=2, zorder=6, label="departs")
        if bad.any():
            ax.plot(x[bad], y[bad], "o", mfc="none", mec="red", ms=12, mew=1.5, zorder=7,
                    label="disagrees")
        ax.legend(fontsize=7, loc="lower left", framealpha=0.8)
    return titled(fig, tree, "stability verified by perturbation")


def plot_branch_tip_path(tree, labels=None):
    """The tip's path (dx, dy) along each branch of a diagram."""
    title, d = _diagrams(tree)[0]
    fig, ax = figure(figsize=(5.2, 5.2))
    for lab, b in _labelled(d["branches"]):
        if labels and lab not in labels:
            continue
        for xs, ys, st in _segments(np.asarray(b["dx"]), np.asarray(b["dy"]),
                                    np.asarray(b["stable"]) > 0):
            ax.plot(xs, ys, "-" if st else "--", color=color(lab))
        ax.annotate(lab, (b["dx"][-1], b["dy"][-1]), color=color(lab), fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\delta x$")
    ax.set_ylabel(r"$\delta y$")
    ax.grid(alpha=0.3)
    return titled(fig, tree, "tip path along each branch")


def plot_critical_points(tree, which="theta_L", axis="pstar"):
    """The critical points of ``/critical_points``: ``"theta_L"``, each point's theta_L against
    P* (or P); ``"shapes"``, the critical shapes."""
    g = tree["critical_points"]
    fig, ax = figure(figsize=(5.6, 4.6))
    kinds = list(np.atleast_1d(g["kind"]))
    cm = cmap("viridis")
    for k, kind in enumerate(kinds):
        color = cm(k / max(1, len(kinds) - 1))
        label = f"{k + 1}: {kind}, {'P*' if axis == 'pstar' else 'P'} = {g[axis][k]:.6g}"
        if which == "shapes":
            ax.plot(g["x"][k], g["y"][k], color=color, lw=1.4, label=label)
        else:
            ax.plot(g[axis][k], g["theta_L"][k], "s" if kind == "pitchfork" else "o",
                    color=color, ms=7, label=label)
    if which == "shapes":
        ax.plot([0, 0], [-0.08, 0.08], color="k", lw=3)  # the clamp
        ax.set_aspect("equal")
        ax.set_xlabel("x / L")
        ax.set_ylabel("y / L")
    else:
        ax.set_xlabel(_xlabel(axis))
        ax.set_ylabel(YLABEL["theta_L"])
    if kinds:
        ax.legend(fontsize=7, loc="best", framealpha=0.8)
    ax.grid(alpha=0.3)
    what = "critical shapes" if which == "shapes" else "critical points"
    return titled(fig, tree, what + ("" if kinds else ": none"))


def plot_workprecision(result: dict, path: str | Path, dpi: int = 130) -> Path:
    """Work-precision figure of ``hmdyn bench``: accuracy and snap-window error against wall
    time (one curve per integrator, N and model level, points along rtol) and the static tip
    angle against N."""
    from matplotlib.ticker import NullFormatter

    rows = [r for r in result["rows"] if r["status"] == "ok"]
    fams: dict[str, list[dict]] = {}
    for r in rows:
        fams.setdefault(r["family"], []).append(r)
    fig, axes = figure(1, 3, figsize=(15, 4.8))
    cm = cmap("viridis")
    Ns = sorted({r["N"] for r in rows if r["inertia"] == "full" and r["eta"] == 0.01})
    for fam, rs in fams.items():
        rs = sorted(rs, key=lambda r: -r["rtol"])
        r0 = rs[0]
        default_model = r0["inertia"] == "full" and (r0["c_visc"], r0["eta"]) == DEFAULT_DAMPING
        if default_model:
            color = cm(Ns.index(r0["N"]) / max(len(Ns) - 1, 1))
            style = "-o" if r0["integrator"] == "cvode" else "--s"
            if r0.get("relax", 1.0) != 1.0:  # the ring-down tolerance schedule
                style = ":d" if r0["integrator"] == "cvode" else ":x"
        else:
            color, style = ("C3", "-^") if r0["inertia"] != "full" else ("C1", "-v")
            if r0["inertia"] == "none":
                color = "C4"
        t = [r["wall_s"] for r in rs]
        for ax, key in ((axes[0], "accuracy"), (axes[1], "err_window")):
            e = [max(r[key], 1e-16) for r in rs]
            ax.loglog(t, e, style, color=color, ms=3, lw=1, label=fam)
    floor = next((r["floor"] for r in result.get("references", ())
                  if r["inertia"] == "full" and (r["c_visc"], r["eta"]) == DEFAULT_DAMPING), {})
    for ax, key, title in ((axes[0], "accuracy", "accuracy: max(history before the snap, "
                            "snap angle, final state)"),
                           (axes[1], "err_window", "pointwise theta_L error in the snap window")):
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("error [rad]")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="major", alpha=0.3)
        ax.xaxis.set_minor_formatter(NullFormatter())
        if key in floor:
            ax.axhline(floor[key], color="0.5", lw=0.8, ls=":")
    axes[0].legend(fontsize=5.5, ncol=2, loc="lower left")
    st = result.get("static", [])
    if st:
        ax = axes[2]
        ax.semilogy([r["N"] for r in st], [max(r["err"], 1e-17) for r in st], "o-", ms=3)
        ax.set_xlabel("Chebyshev degree N")
        ax.set_ylabel("|theta_L - theta_L(N = 128)| [rad]")
        ax.set_title("static tip angle of the starting equilibrium", fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"hmdyn bench: {Path(result['scenario']).name} (every rtol a point; "
                 "dotted: resolution floor of the reference)", fontsize=10)
    fig.tight_layout()
    return save(fig, path, dpi=dpi)
