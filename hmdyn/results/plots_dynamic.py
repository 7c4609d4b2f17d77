"""Figures of a dynamic result, drawn from its tree only: theta_L against tau and against the
swept field over the static branches, the field program, the energies and the tip's path.

Through each snap the figures use the dense samples of its window (:func:`history`), so the
snap is drawn smoothly whatever ``output.every`` was. Each figure is titled with its scene
(:func:`hmdyn.results.style.titled`).
"""

from __future__ import annotations

import numpy as np

from .beamart import color
from .style import YLABEL, figure, titled
from .units import in_units, label, scales

__all__ = ["history", "figures", "PLOTS", "swept", "runs_down"]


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
    fig, ax = figure(figsize=(7.0, 4.3) if key == "tau" else (6.0, 4.6))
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
    elif runs_down(x):
        ax.invert_xaxis()  # the ramp runs toward smaller values: read it left to right
    ax.set_xlabel(xlabel)
    ax.set_ylabel(YLABEL["theta_L"])
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    what = "tip rotation against time" if key == "tau" else "tip rotation against the field"
    return titled(fig, tree, what + " over the static branches")


def runs_down(x) -> bool:
    """Whether a field history ends below where it starts: its axis then runs right to left,
    so the figure reads in the order of the program (the GIF's inset follows the same rule)."""
    x = np.atleast_1d(np.asarray(x, dtype=float))
    return x.size > 1 and x[-1] < x[0]


def plot_tip_history(tree):
    """theta_L against tau (or t in s), with the static branches followed along the program."""
    return _plot_tip_against(tree, "tau", label(tree, "tau"))


def swept(field: dict, pstar_scale: float = 1.0) -> str:
    """``"alpha_deg"`` or ``"pstar"``: the field quantity a program mainly varies (the angle
    unless P* swings more; compared in P*, ``pstar_scale`` the factor of the unit shown)."""
    a, p = np.asarray(field["alpha_deg"]), np.asarray(field["pstar"])
    return "alpha_deg" if np.ptp(a) >= np.ptp(p) / pstar_scale * 1e3 else "pstar"


def plot_tip_vs_field(tree):
    """theta_L against the swept field parameter over the static branches (the snap is a jump)."""
    key = swept(tree["field"], scales(tree)["pstar"][0] if "@units" in tree else 1.0)
    return _plot_tip_against(tree, key, r"$\alpha$ (deg)" if key == "alpha_deg"
                             else label(tree, "pstar"))


def plot_field(tree):
    """The field program: alpha (left axis) and P* (right axis) against tau."""
    fig, ax = figure(figsize=(7.0, 3.6))
    t = tree["time"]["tau"]
    la = ax.plot(t, tree["field"]["alpha_deg"], "C0-", label=r"angle $\alpha$ (left)")
    ax.set_ylabel(r"field angle $\alpha$ (deg)", color="C0")
    ax2 = ax.twinx()
    lp = ax2.plot(t, tree["field"]["pstar"], "C3--",
                  label=f"strength {label(tree, 'pstar')} (right)")
    ax2.set_ylabel(f"field strength {label(tree, 'pstar')}", color="C3")
    ax.set_xlabel(label(tree, "tau"))
    ax.legend(handles=la + lp, fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return titled(fig, tree, "the field program")


def plot_energy(tree):
    """The energies: U* and T + U* (top: the total drawn over the potential, dashed, so that
    both show where they coincide) and the kinetic energy T on a log scale (bottom)."""
    fig, (ax, ax2) = figure(2, 1, figsize=(7.0, 5.2), sharex=True,
                            gridspec_kw={"height_ratios": (3, 2)})
    t = tree["time"]["tau"]
    T, U = np.asarray(tree["energy"]["kinetic"]), np.asarray(tree["energy"]["potential"])
    ax.plot(t, U, "C0-", lw=2.4, label=r"potential $U^*$")
    ax.plot(t, T + U, "k--", lw=1.0, label=r"total $T + U^*$")
    ax.set_ylabel(r"energy $U^*$, $T + U^*$")
    ax2.semilogy(t, np.maximum(T, 1e-16), "C3-", lw=0.8, label=r"kinetic $T$")
    ax2.set_ylabel(r"kinetic energy $T$")
    ax2.set_xlabel(label(tree, "tau"))
    for a in (ax, ax2):
        _snap_marks(a, tree, lambda i: tree["events"]["snap"]["tau"][i])
        a.grid(alpha=0.3)
    handles = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    ax.legend(handles=handles, fontsize=7, loc="best")
    return titled(fig, tree, "energies (T floored at 1e-16 on the log scale)")


def plot_dynamic_tip_path(tree):
    """The tip's path (dx, dy) over the run, from its start to its end."""
    fig, ax = figure(figsize=(5.0, 5.4))
    ax.plot(tree["tip"]["dx"], tree["tip"]["dy"], "k-", lw=0.8, label="tip path")
    ax.plot(tree["tip"]["dx"][0], tree["tip"]["dy"][0], "go", label="start")
    ax.plot(tree["tip"]["dx"][-1], tree["tip"]["dy"][-1], "rs", label="end")
    ax.plot([0], [0], "ks", label="clamp")
    ax.set_aspect("equal")
    ax.set_xlabel(label(tree, "dx"))
    ax.set_ylabel(label(tree, "dy"))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return titled(fig, tree, "the tip's path")


#: the dynamic analysis's figures by name (hmdyn.registry lists the same names)
PLOTS = {"tip": plot_tip_history, "branches": plot_tip_vs_field, "field": plot_field,
         "energy": plot_energy, "tip_path": plot_dynamic_tip_path}


def figures(tree: dict, which) -> dict:
    """``{name: Figure}`` of the figures ``which`` of a dynamic result tree (through each snap
    from its dense window samples, :func:`history`; SI axes for a physical scene,
    :func:`hmdyn.results.units.in_units`)."""
    tree = in_units(history(tree))
    return {w: PLOTS[w](tree) for w in which}
