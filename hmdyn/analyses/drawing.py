"""The files an analysis draws from a written result: its figures (each analysis module's
``figures(tree, which, sc)``, saved as ``OUTDIR/<name>_<plot>.png`` at ``output.dpi``) and the
files besides them (an analysis module's optional ``files(h5, outdir, name, sc, say)``: the
dynamic run's GIF). One place for ``hmdyn run``, the sweeps' cells and ``hmdyn plot``."""

from __future__ import annotations

from pathlib import Path

__all__ = ["draw"]


def draw(mod, h5, outdir, name: str, which, sc, say=None, *, extra: bool = True) -> list[Path]:
    """Draw the figures ``which`` of the result file ``h5`` of the analysis module ``mod`` into
    ``outdir/<name>_<plot>.png``, then (with ``extra``) its other files; the paths written."""
    from ..results import io, style

    figs = mod.figures(io.read_tree(h5), tuple(which), sc)
    out = [style.save(fig, style.png_path(outdir, name, w), sc.output.dpi)
           for w, fig in figs.items()]
    files = getattr(mod, "files", None)
    if extra and files is not None:
        out += files(h5, outdir, name, sc, say)
    return out
