"""What the figures and the GIF draw on a beam: the colour of each branch, and the direction of
a programmed magnetization along the deformed beam (arrows at ``theta + phi``).

Drawn from a result file's tree only: ``/magnetization`` (the segments) and ``/grid/zeta`` (the
nodes of its shapes). A file of the uniform beam has neither, and its figures carry no arrows.
"""

from __future__ import annotations

import numpy as np

from ..model.cheb import BeamGrid
from ..model.labels import label_key
from ..model.magnetization import Magnetization, cos_sin_deg
from .io import read_magnetization

__all__ = ["COLORS", "color", "Arrows", "arrows_of"]

COLORS = {"B1": "#444444", "B2": "#1f77b4", "B3": "#d62728", "B4": "#2ca02c", "B5": "#9467bd",
          "B6": "#8c564b", "B7": "#e377c2", "B8": "#bcbd22", "B9": "#17becf", "R": "#1f77b4"}
#: colours of the labels by birth (F1a, F1b, P2+, ...), in their order
_CYCLE = ("#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
          "#bcbd22", "#7f7f7f")


def color(label: str, default: str = "k") -> str:
    """The colour of a branch: the paper's labels fixed, those by birth by their order (the
    k-th birth's two halves in two neighbouring colours)."""
    if label in COLORS:
        return COLORS[label]
    kind, k, half, _ = label_key(label)
    if kind != 1:
        return default
    return _CYCLE[(2 * (k - 1) + half % 2) % len(_CYCLE)]


#: arrows per unit length of beam (at least one per segment)
ARROWS_PER_LENGTH = 10
#: an arrow of |m| = max |m| is this long, in beam lengths
ARROW_LENGTH = 0.08


class Arrows:
    """The arrows of one magnetization on one grid: where along the beam (``zeta``) and what
    they show (``m``, ``phi`` in degrees); :meth:`at` places them on a deformed beam."""

    def __init__(self, magnetization: Magnetization, grid: BeamGrid):
        e = magnetization.edges
        zs = []
        for a, b in zip(e[:-1], e[1:], strict=True):
            n = max(1, int(round(ARROWS_PER_LENGTH * (b - a))))
            zs.append(a + (b - a) * (np.arange(n) + 0.5) / n)
        self.zeta = np.concatenate(zs)
        self.m, self.phi = magnetization.at(self.zeta)
        self.grid = grid
        top = float(np.max(np.abs(self.m))) or 1.0
        self.length = ARROW_LENGTH * np.abs(self.m) / top

    def at(self, theta, x, y):
        """``(X, Y, U, V)`` of the arrows on the beam with nodal ``theta``, ``x``, ``y``: each
        centred on the centreline, pointing at ``theta + phi`` (opposite where m < 0)."""
        g = self.grid
        X, Y, th = (g.interp(v, self.zeta) for v in (x, y, theta))
        c, s = cos_sin_deg(np.degrees(th) + self.phi)
        sign = np.where(self.m < 0, -1.0, 1.0)
        U, V = sign * self.length * c, sign * self.length * s
        return X - 0.5 * U, Y - 0.5 * V, U, V


def arrows_of(tree: dict) -> Arrows | None:
    """The :class:`Arrows` of a result tree with a programmed magnetization, else None."""
    if "magnetization" not in tree or "grid" not in tree:
        return None
    return Arrows(read_magnetization(tree), BeamGrid.from_zeta(tree["grid"]["zeta"]))
