"""What every figure shares: the axis labels, the scene's title line, and saving a figure
atomically (the branches' colours are :mod:`hmdyn.results.beamart`'s).

Figures are :class:`matplotlib.figure.Figure` objects made without pyplot (:func:`figure`), so
drawing one changes no global state: no backend is chosen, nothing is left open, and a notebook
keeps its own backend when :meth:`hmdyn.Result.plot` hands it figures.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from ..model.physics import deg_text
from .io import atomic_path

__all__ = ["YLABEL", "xlabel", "figure", "cmap", "scene", "titled", "save",
           "png_path"]

YLABEL = {"theta_L": r"free-end rotation $\theta_L$ (rad)", "dy": r"tip deflection $\delta y$",
          "dx": r"tip deflection $\delta x$", "energy": r"potential energy $U^*$",
          "min_eig": r"smallest eigenvalue of $H$"}


def xlabel(axis: str) -> str:
    """The label of a load axis: ``"pstar"`` or ``"P"`` (Eq. 15)."""
    return (r"$P^* = |B^r_0||B^a|/(G\mu_0)$" if axis == "pstar" else
            r"$P = AL^2|B^r_0||B^a|/(EI\mu_0)$")


def figure(nrows: int = 1, ncols: int = 1, figsize=(5.6, 4.2), squeeze: bool = True, **kw):
    """``(fig, axes)`` as :func:`matplotlib.pyplot.subplots` gives them, without pyplot."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, squeeze=squeeze, **kw)


def cmap(name: str):
    """A registered colormap by name."""
    import matplotlib

    return matplotlib.colormaps[name]


def _span(values, unit: str = "", fmt: str = "{:.4g}") -> str:
    """``" 180 -> 110 deg"`` for a history, ``" = 0.004"`` when it stays put (to follow the
    quantity's name)."""
    v = np.atleast_1d(np.asarray(values, dtype=float))
    if v.size == 0:
        return ""
    a, b, lo, hi = v[0], v[-1], v.min(), v.max()
    u = f" {unit}" if unit else ""
    if hi - lo <= 1e-12 * max(abs(hi), 1.0):
        return " = " + fmt.format(a) + u
    text = f" {fmt.format(a)} -> {fmt.format(b)}"
    if lo < min(a, b) - 1e-9 * abs(lo) or hi > max(a, b) + 1e-9 * abs(hi):
        text += f" (over {fmt.format(lo)}..{fmt.format(hi)})"
    return text + u


def _angles(values) -> str:
    v = [float(a) for a in np.atleast_1d(values)]
    if len(v) > 4:
        return f"alpha = {deg_text(v[0])} .. {deg_text(v[-1])} deg ({len(v)} angles)"
    return f"alpha = {', '.join(deg_text(a) for a in v)} deg"


def _static_parts(tree: dict) -> list[str]:
    """The field of a static result: its angles and its P* window."""
    if "branches" in tree or "diagrams" in tree:
        ds = [tree] if "branches" in tree else [g for k, g in sorted(tree["diagrams"].items())
                                                if k != "@attrs"]
        out = [_angles([d["@attrs"]["alpha_deg"] for d in ds])]
        pmax = ds[0]["@attrs"].get("pstar_max") if ds else None
        return out + ([f"P* <= {pmax:.4g}"] if pmax is not None else [])
    if "fold_locus" in tree:
        return [f"first fold for alpha{_span(tree['fold_locus']['alpha_deg'], 'deg')}"]
    if "family" in tree:
        fam = tree["family"]
        cs = [g for k, g in sorted(fam.items()) if k != "@attrs"]
        lab = cs[0]["@attrs"].get("label", "") if cs else ""
        if fam["@attrs"].get("sweep") == "slenderness":
            lhs = [g["@attrs"]["slenderness"] for g in cs]
            return [f"{lab} family over L/h = {min(lhs):.4g} .. {max(lhs):.4g}",
                    _angles([cs[0]["@attrs"]["alpha_deg"]]) if cs else ""]
        return [f"{lab} family", _angles([g["@attrs"]["alpha_deg"] for g in cs])]
    if "critical_points" in tree:
        at = tree["critical_points"]["@attrs"]
        return [_angles([at["alpha_deg"]]), f"first {at.get('count', '')} critical points"]
    return []


def _dynamic_parts(tree: dict) -> list[str]:
    at = tree.get("@attrs", {})
    f = tree.get("field", {})
    out = []
    if "alpha_deg" in f:
        out.append(f"alpha{_span(f['alpha_deg'], 'deg', '{:.5g}')}")
    if "pstar" in f:
        out.append(f"P*{_span(f['pstar'])}")
    t = np.atleast_1d(tree.get("time", {}).get("tau", []))
    if t.size:
        out.append(f"tau 0..{t[-1]:.4g}")
    if "inertia" in at:
        out.append(f"inertia {at['inertia']}, c = {at.get('c_visc', 0):.3g}, "
                   f"eta = {at.get('eta', 0):.3g}")
    return out


def _sweep_parts(tree: dict) -> list[str]:
    """``"42 cells over field.program[*].pstar x (field.program[1].tau, ...)"``: the axes of
    the product, the keys of a zip group together."""
    import json

    sw = tree.get("sweep", {})
    try:
        axes = json.loads(sw.get("@attrs", {}).get("axes", "null")) or []
    except ValueError:
        axes = []
    if not axes:
        axes = [[str(k)] for k in np.atleast_1d(sw.get("keys", []))]
    text = " x ".join(a[0] if len(a) == 1 else f"({', '.join(a)})" for a in axes)
    return [f"{tree.get('@attrs', {}).get('n_cells', '')} cells over {text}"]


def scene(tree: dict) -> str:
    """One line naming the scene of a result tree: its name, the beam and the field (and, for
    a dynamic run, the model), from what the file holds."""
    at = tree.get("@attrs", {})
    S = at.get("S")
    lh = at.get("slenderness") or (np.sqrt(S / 12.0) if S else None)
    parts = [f"L/h = {lh:.4g}" if lh else ""]
    if at.get("extensible") is False or at.get("extensible") == 0:
        parts[0] += " (inextensible)"
    analysis = at.get("analysis")
    if analysis == "dynamics":
        parts += _dynamic_parts(tree)
    elif analysis == "sweep":
        parts += _sweep_parts(tree)
    else:
        parts += _static_parts(tree)
    name = at.get("name", "")
    body = "; ".join(p for p in parts if p)
    return f"{name}: {body}" if name else body


def titled(fig, tree: dict, what: str = "", fontsize: float = 9.0):
    """Put the scene's line (and ``what``, the figure's own subject) over ``fig`` as its title,
    wrapped to the figure's width, and lay the figure out under it."""
    width = max(40, int(fig.get_figwidth() * 15))
    text = scene(tree) + (f"\n{what}" if what else "")
    lines = [w for line in text.split("\n") for w in textwrap.wrap(line, width)]
    fig.suptitle("\n".join(lines), fontsize=fontsize)
    fig.tight_layout()
    return fig


def save(fig, path: str | Path, dpi: int = 150) -> Path:
    """Save a figure atomically (a temporary name, renamed when complete)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    return path


def png_path(outdir: str | Path, name: str, plot: str) -> Path:
    """Where a run's figure ``plot`` goes: ``outdir/<name>_<plot>.png``."""
    return Path(outdir) / f"{name}_{plot}.png"
