"""Figures drawn from result files only (never from the model), in the style of the paper's panels.

Each ``plot_*`` takes the tree read by :func:`hmdyn.results.io.read_tree` and returns a matplotlib
Figure; :func:`draw` picks the figures a scenario asks for and saves them atomically as PNG.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

from ..model.labels import label_key  # noqa: E402
from ..model.physics import DEFAULT_DAMPING, deg_text  # noqa: E402
from ..registry import REGISTRY  # noqa: E402
from .beamart import arrows_of, color  # noqa: E402
from .io import atomic_path, read_tree  # noqa: E402
from .units import in_units, label, scales  # noqa: E402

__all__ = ["save", "png_path", "plot_branches", "plot_shapes", "plot_family", "plot_locus",
           "plot_branch_tip_path", "plot_tip_path", "plot_verify", "draw_dynamic"]

YLABEL = {"theta_L": r"free-end rotation $\theta_L$ (rad)", "dy": r"$\delta y$",
          "dx": r"$\delta x$", "energy": r"$U^*$", "min_eig": r"smallest eigenvalue of $H$"}


def _xlabel(axis):
    return (r"$P^* = |B^r_0||B^a|/(G\mu_0)$" if axis == "pstar" else
            r"$P = AL^2|B^r_0||B^a|/(EI\mu_0)$")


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
    fig, axes = plt.subplots(1, len(diags), figsize=(5.6 * len(diags), 4.2), squeeze=False)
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
    fig.tight_layout()
    return fig


def plot_shapes(tree, axis="pstar", labels=None, n_shapes=6):
    """Deformed configurations along each branch (the paper's Figs. 5c-d, 6c-e); with a
    programmed magnetization, arrows along each shape show its direction (theta + phi)."""
    title, d = _diagrams(tree)[0]
    arrows = arrows_of(tree)
    labs = [lab for lab, _ in _labelled(d["branches"]) if not labels or lab in labels]
    fig, axes = plt.subplots(1, len(labs), figsize=(3.0 * len(labs), 3.4), squeeze=False)
    for ax, lab in zip(axes[0], labs, strict=True):
        b = d["branches"][lab]
        ps = np.asarray(b[axis])
        picks = np.unique(np.linspace(0, len(ps) - 1, n_shapes).round().astype(int))
        cmap = plt.get_cmap("viridis")
        for j, k in enumerate(picks):
            c = cmap(j / max(1, len(picks) - 1))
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
    fig.suptitle(title or "deformed configurations, alpha = "
                 f"{deg_text(d['@attrs']['alpha_deg'])} deg", fontsize=10)
    fig.tight_layout()
    return fig


def _curve_label(g, sweep):
    at = g["@attrs"]
    return (f"L/h = {at['slenderness']:.4g}" if sweep == "slenderness"
            else f"alpha = {deg_text(at['alpha_deg'])}")


def plot_family(tree, quantity="theta_L", axis="pstar"):
    """One branch over several angles (or slendernesses) against P* or P (Figs. 2, 4a-b, 9)."""
    fam = tree["family"]
    sweep = fam["@attrs"]["sweep"]
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    cmap = plt.get_cmap("plasma")
    keys = sorted(k for k in fam if k != "@attrs")
    for i, k in enumerate(keys):
        g = fam[k]
        ax.plot(g[axis], g[quantity], color=cmap(i / max(1, len(keys))), lw=1.5,
                label=_curve_label(g, sweep))
    lab = fam[keys[0]]["@attrs"]["label"] if keys else ""
    ax.set_title(f"{lab} family", fontsize=10)
    ax.set_xlabel(_xlabel(axis))
    ax.set_ylabel(YLABEL.get(quantity, quantity))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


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
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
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
    fig.tight_layout()
    return fig


def plot_locus(tree, quantity="theta_L", axis="pstar"):
    """Locus of the first fold as alpha varies (Fig. 8a-b), each point labelled by its angle."""
    g = tree["fold_locus"]
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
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
    ax.set_title("first bifurcation (start of B3) as alpha varies", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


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
        ax.set_title(ax.get_title() + ": verified by perturbation", fontsize=9)
    return fig


def save(fig, path: str | Path, dpi: int = 150) -> Path:
    """Save a figure atomically and close it."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)
    return path


def png_path(outdir: str | Path, name: str, plot: str) -> Path:
    """Where a run's figure ``plot`` goes: ``outdir/<name>_<plot>.png``."""
    return Path(outdir) / f"{name}_{plot}.png"


def plot_branch_tip_path(tree, labels=None):
    """The tip's path (dx, dy) along each branch of a diagram."""
    title, d = _diagrams(tree)[0]
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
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
    fig.tight_layout()
    return fig


# --- dynamic runs ------------------------------------------------------------------------------



#: the histories that /windows/wNN/ repeats densely through each snap
_WINDOW_KEYS = {"time": ("tau",), "field": ("alpha_deg", "pstar"),
                "state": ("theta", "theta_tau"), "tip": ("theta_L", "dx", "dy"),
                "energy": ("kinetic", "potential")}


def history(tree: dict) -> dict:
    """The dynamic result ``tree`` with its histories (time, field, state, tip, energy) merged
    with the dense samples of its snap windows (``/windows/wNN``), sorted in tau: one
    irregular time axis that draws the snap smoothly whatever ``output.every`` was. A tree
    without windows is returned unchanged."""
    wins = [w for k, w in sorted(tree.get("windows", {}).items()) if k != "@attrs"]
    if not wins:
        return tree
    out = dict(tree)
    tau = np.concatenate([np.asarray(tree["time"]["tau"])] + [np.asarray(w["tau"]) for w in wins])
    order = np.argsort(tau, kind="stable")
    keep = np.concatenate([[True], np.diff(tau[order]) > 0])  # an output repeated in a window
    idx = order[keep]
    for grp, keys in _WINDOW_KEYS.items():
        g = dict(tree[grp])
        for k in keys:
            if k in g and all(k in w for w in wins):
                g[k] = np.concatenate([np.asarray(g[k])] + [np.asarray(w[k]) for w in wins])[idx]
        out[grp] = g
    return out


def _snap_marks(ax, tree, x_of):
    s = tree["events"]["snap"]
    for i in range(len(np.atleast_1d(s["tau"]))):
        x = x_of(i)
        ax.axvline(x, color="k", lw=0.8, ls=":")
        ax.annotate(f"snap {s['branch_from'][i]}->{s['branch_to'][i]}", (x, 0.98),
                    xycoords=("data", "axes fraction"), fontsize=7, ha="right", va="top",
                    rotation=90)


def _plot_tip_against(tree, key, xlabel):
    """theta_L of the run and of the static branches followed along its program, against
    ``key`` (``"tau"`` or a field quantity); the folds that end those branches are circled."""
    fig, ax = plt.subplots(figsize=(7.0, 4.0) if key == "tau" else (6.0, 4.2))
    x = tree["time"]["tau"] if key == "tau" else tree["field"][key]
    ax.plot(x, tree["tip"]["theta_L"], "k-", lw=1.1, label="dynamics")
    for lab, g in sorted(tree.get("static", {}).items()):
        if lab == "@attrs":
            continue
        ax.plot(g[key], g["theta_L"], "--", color=color(lab, "C0"), lw=1.8, alpha=0.85,
                label=f"static {lab}")
        if f"fold_{key}" in g["@attrs"]:
            ax.plot(g["@attrs"][f"fold_{key}"], g["@attrs"]["fold_theta_L"], "o", mfc="white",
                    mec=color(lab, "C0"), ms=7, label=f"fold of {lab}")
    if key == "tau":
        _snap_marks(ax, tree, lambda i: tree["events"]["snap"]["tau"][i])
    elif x[-1] < x[0]:
        ax.invert_xaxis()  # the ramp runs toward smaller values: read it left to right
    ax.set_xlabel(xlabel)
    ax.set_ylabel(YLABEL["theta_L"])
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_tip_history(tree):
    """theta_L against tau, with the static branches followed along the program."""
    return _plot_tip_against(tree, "tau", label(tree, "tau"))


def _swept(tree):
    a, p = np.asarray(tree["field"]["alpha_deg"]), np.asarray(tree["field"]["pstar"])
    # the angle is swept unless P* swings more; compared in P*, whatever unit the axis shows
    pstar_swing = np.ptp(p) / (scales(tree)["pstar"][0] if "@units" in tree else 1.0)
    return ("alpha_deg", r"$\alpha$ (deg)") if np.ptp(a) >= pstar_swing * 1e3 else (
        "pstar", label(tree, "pstar"))


def plot_tip_vs_field(tree):
    """theta_L against the swept field parameter over the static branches (the snap is a jump)."""
    return _plot_tip_against(tree, *_swept(tree))


def plot_field(tree):
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    t = tree["time"]["tau"]
    ax.plot(t, tree["field"]["alpha_deg"], "C0-")
    ax.set_ylabel(r"$\alpha$ (deg)", color="C0")
    ax2 = ax.twinx()
    ax2.plot(t, tree["field"]["pstar"], "C3-")
    ax2.set_ylabel(label(tree, "pstar"), color="C3")
    ax.set_xlabel(label(tree, "tau"))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_energy(tree):
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    t = tree["time"]["tau"]
    T, U = np.asarray(tree["energy"]["kinetic"]), np.asarray(tree["energy"]["potential"])
    ax.plot(t, U, label=r"potential $U^*$")
    ax.plot(t, T + U, label="total")
    ax2 = ax.twinx()
    ax2.semilogy(t, np.maximum(T, 1e-16), "C3-", lw=0.8, label="kinetic (right)")
    ax2.set_ylabel("kinetic", color="C3")
    _snap_marks(ax, tree, lambda i: tree["events"]["snap"]["tau"][i])
    ax.set_xlabel(label(tree, "tau"))
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_dynamic_tip_path(tree):
    fig, ax = plt.subplots(figsize=(5.0, 5.0))
    ax.plot(tree["tip"]["dx"], tree["tip"]["dy"], "k-", lw=0.8)
    ax.plot(tree["tip"]["dx"][0], tree["tip"]["dy"][0], "go", label="start")
    ax.plot(tree["tip"]["dx"][-1], tree["tip"]["dy"][-1], "rs", label="end")
    ax.plot([0], [0], "ks")
    ax.set_aspect("equal")
    ax.set_xlabel(label(tree, "dx"))
    ax.set_ylabel(label(tree, "dy"))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def draw_dynamic(h5_path, outdir, name, which=None, *, dpi=150) -> list[Path]:
    """Draw the figures ``which`` of a dynamic result file into ``outdir/<name>_<plot>.png``
    (through each snap from its dense window samples, :func:`history`)."""
    tree = in_units(history(read_tree(h5_path)))  # SI axes for a physical scene
    makers = {"tip": plot_tip_history, "branches": plot_tip_vs_field, "field": plot_field,
              "energy": plot_energy, "tip_path": plot_dynamic_tip_path}
    out = []
    for w in tuple(which) if which else REGISTRY["dynamics"].default_plots:
        if w in makers:
            out.append(save(makers[w](tree), png_path(outdir, name, w), dpi))
    return out


def plot_workprecision(result: dict, path: str | Path, dpi: int = 130) -> Path:
    """Work-precision figure of ``hmdyn bench``: accuracy and snap-window error against wall
    time (one curve per integrator, N and model level, points along rtol) and the static tip
    angle against N."""
    rows = [r for r in result["rows"] if r["status"] == "ok"]
    fams: dict[str, list[dict]] = {}
    for r in rows:
        fams.setdefault(r["family"], []).append(r)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    cmap = plt.get_cmap("viridis")
    Ns = sorted({r["N"] for r in rows if r["inertia"] == "full" and r["eta"] == 0.01})
    for fam, rs in fams.items():
        rs = sorted(rs, key=lambda r: -r["rtol"])
        r0 = rs[0]
        default_model = r0["inertia"] == "full" and (r0["c_visc"], r0["eta"]) == DEFAULT_DAMPING
        if default_model:
            color = cmap(Ns.index(r0["N"]) / max(len(Ns) - 1, 1))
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
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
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


# --- sweeps --------------------------------------------------------------------------------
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
    when the file holds it."""
    import json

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
    fig, axes = plt.subplots(1, len(values), figsize=(6.0 * len(values), 4.6), squeeze=False)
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
        ax.set_xlabel(_param_label(mp["x"]))
        if ticks is not None:
            ax.set_xticks(range(len(ticks)), ticks)
        else:
            ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(6))
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    n_failed = int((~done).sum())
    title = f"{tree['@attrs'].get('name', '')}: {int(done.sum())} cells"
    fig.suptitle(title + (f" ({n_failed} failed, not drawn)" if n_failed else ""), fontsize=10)
    fig.tight_layout()
    return fig


def _sweep_lines(ax, x, s, v, value, second, legend):
    groups = [(None, np.ones(x.size, dtype=bool))] if s is None else [
        (g, np.array([si == g for si in s])) for g in sorted(set(s.tolist()))]
    cmap = plt.get_cmap("viridis")
    for j, (g, sel) in enumerate(groups):
        o = np.argsort(x[sel])
        if g is None:
            lab = None
        elif isinstance(g, int | float):
            lab = legend.format(key=second, value=g)
        else:
            lab = f"{second} = {g}"
        ax.plot(x[sel][o], v[sel][o], "o-", ms=3.5, lw=1.4, label=lab,
                color=cmap(0.15 + 0.7 * j / max(len(groups) - 1, 1)))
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


def draw_sweep(h5_path, out_png, *, dpi=150) -> Path:
    """Draw the map of a sweep table file to ``out_png`` (a threshold sweep's own figure,
    :mod:`hmdyn.results.threshold_plot`)."""
    import json

    tree = read_tree(h5_path)
    if json.loads(tree["sweep"]["@attrs"]["map"]).get("kind") == "threshold":
        from .threshold_plot import plot_threshold

        return save(plot_threshold(tree), out_png, dpi=dpi)
    return save(plot_sweep(tree), out_png, dpi=dpi)
