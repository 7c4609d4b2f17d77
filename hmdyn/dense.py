"""Dense output of the time integration: the solver's own steps (:class:`StepHistory`) and their
degree-5 Lagrange interpolant."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StepHistory"]

# Degree of the dense-output interpolant (see _dense_output).
_DENSE_DEGREE = 5


#: a step shorter than this fraction of the step before it marks a solver restart (a fresh
#: solver starts at order 1 with a step of ~1e-6 tau; the error test alone shrinks the step by
#: at most 10x per failure, and a handful of failures in a row are needed to come near this)
_RESTART_SHRINK = 1e-2


def _interpolation_nodes(ts):
    """Indices of the steps the interpolant uses (None: all): after a restart the new solver's
    first steps lie within ~1e-6 tau of the restart time, and a degree-5 stencil holding two
    nodes that close amplifies their local errors by (step / gap) (measured: 2.8e-6 rad at the
    output next to a restart, IDA N = 24, rtol 1e-10); the steps within a tenth of the step
    before the restart are left out of the stencils (the restart node itself is kept)."""
    gaps = np.diff(ts)
    if gaps.size < 2:
        return None
    r = np.nonzero(gaps[1:] < _RESTART_SHRINK * gaps[:-1])[0] + 1  # ts[r] restarts
    if r.size == 0:
        return None
    keep = np.ones(ts.size, bool)
    for k in r:
        j = int(np.searchsorted(ts, ts[k] + 0.1 * gaps[k - 1], side="left"))
        keep[k + 1:min(j, ts.size - 1)] = False  # the piece's last step always stays
    return keep


def _dense_output(ts, ys, tq, degree: int = _DENSE_DEGREE):
    """Lagrange interpolation of the step history at times tq (inside [ts[0], ts[-1]]).

    Degree-p polynomial through the p + 1 steps nearest each tq (centred where possible), the
    same kind of interpolant as the BDF method's own dense output.
    """
    keep = _interpolation_nodes(ts)
    if keep is not None:
        ts, ys = ts[keep], ys[keep]
    m = ts.size
    p = min(degree, m - 1)
    k = np.clip(np.searchsorted(ts, tq, side="right") - 1, 0, m - 2)
    lo = np.clip(k - (p - 1) // 2, 0, m - 1 - p)
    idx = lo[:, None] + np.arange(p + 1)[None, :]
    T = ts[idx]
    W = np.ones_like(T)
    for j in range(p + 1):
        for i in range(p + 1):
            if i != j:
                W[:, j] *= (tq - T[:, i]) / (T[:, j] - T[:, i])
    return np.einsum("qj,qjs->qs", W, ys[idx])


@dataclass(frozen=True)
class StepHistory:
    """The solver's own steps, per program piece: ``pieces[k] = (tau, y, yp)`` (``yp`` None for
    CVODE). The dense output of :func:`sample` interpolates them within a piece, never across a
    breakpoint of the program."""

    pieces: tuple

    @property
    def tau(self) -> np.ndarray:
        """All step times (a breakpoint appears twice: it ends one piece and starts the next)."""
        return np.concatenate([p[0] for p in self.pieces])

    def states(self, tq) -> tuple[np.ndarray, np.ndarray | None]:
        """``(Y, YP)`` at times tq (sorted, inside the run) from each piece's interpolant."""
        tq = np.asarray(tq, dtype=float)
        Y = np.empty((tq.size, self.pieces[0][1].shape[1]))
        ida = self.pieces[0][2] is not None
        YP = np.empty_like(Y) if ida else None
        lo = 0
        for ts, ys, yps in self.pieces:
            hi = int(np.searchsorted(tq, ts[-1], side="right"))
            if hi > lo:
                Y[lo:hi] = _dense_output(ts, ys, tq[lo:hi])
                if ida:
                    YP[lo:hi] = _dense_output(ts, yps, tq[lo:hi])
            lo = hi
        return Y, YP
