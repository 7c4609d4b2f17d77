"""Dense output of the time integration: the solver's own steps (:class:`StepHistory`) and their
interpolant between steps.

With inertia the state is ``(theta, omega)``: theta on each step is the quintic Hermite
interpolant of its value, rate (omega) and acceleration at the step's two ends, and omega its
derivative; the accelerations are IDA's own derivative, or for CVODE (which returns none) the
rate of omega across neighbouring steps. Without inertia theta on each step is the cubic
Hermite interpolant of its values and rates (IDA's, or across neighbouring steps).

The interpolant is local to the step: a stencil over several steps (a degree-5 Lagrange
polynomial through six steps, the earlier dense output) amplifies the steps' own errors where
the step size changes abruptly. Measured on the flagship against its converged reference:
IDA, N = 16, rtol 2.5e-8, 1.0e-6 rad at the outputs between steps whose own error is 2.2e-7,
next to a step-size drop from 2.2 to 0.04 tau; without inertia, CVODE, N = 16, rtol 1e-9,
1.4e-5 at the outputs of the final hold against 1.7e-6 at the steps (39 rad against 2.1 at
rtol 1e-3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StepHistory", "hermite3", "hermite5", "piece_states", "step_derivatives"]


def _locate(ts, tq):
    """For each time of tq: the step ``k`` holding it (``ts[k] <= t <= ts[k+1]``; never a
    zero-length step, which a restart's repeated time would be), its length ``h`` and the
    fraction ``s`` of it (columns, for broadcasting against states)."""
    ts = np.asarray(ts, dtype=float)
    tq = np.asarray(tq, dtype=float)
    last = ts.size - 2
    k = np.clip(np.searchsorted(ts, tq, side="right") - 1, 0, last)
    zero = (ts[k + 1] <= ts[k]) & (k < last)
    while np.any(zero):
        k = np.where(zero, k + 1, k)
        zero = (ts[k + 1] <= ts[k]) & (k < last)
    h = (ts[k + 1] - ts[k])[:, None]
    return k, h, (tq - ts[k])[:, None] / h


def _combine(basis, ends):
    return sum(b * e for b, e in zip(basis, ends, strict=True))


def hermite5(ts, theta, omega, accel, tq):
    """``(theta(tq), omega(tq), accel(tq))`` from the quintic Hermite interpolant on each step
    ``[ts[k], ts[k+1]]`` of the values ``theta``, rates ``omega`` and accelerations ``accel``
    at its ends (arrays of shape (steps, n)), for times tq inside ``[ts[0], ts[-1]]``.

    Exact for quintics; error ``O(h^6)`` in theta, ``O(h^5)`` in its rate and ``O(h^4)`` in
    its acceleration (h the step). The weights of the two end values are nonnegative and sum
    to one, so the interpolant never amplifies the steps' errors in theta.
    """
    k, h, s = _locate(ts, tq)
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    # basis of the values (H0, H5), first derivatives (H1, H4) and second (H2, H3) at s = 0, 1
    H = (1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5,
         0.5 * (s2 - 3 * s3 + 3 * s4 - s5), 0.5 * (s3 - 2 * s4 + s5),
         -4 * s3 + 7 * s4 - 3 * s5, 10 * s3 - 15 * s4 + 6 * s5)
    dH = (-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4,
          0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4), 0.5 * (3 * s2 - 8 * s3 + 5 * s4),
          -12 * s2 + 28 * s3 - 15 * s4, 30 * s2 - 60 * s3 + 30 * s4)
    ddH = (-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3,
           0.5 * (2 - 18 * s + 36 * s2 - 20 * s3), 0.5 * (6 * s - 24 * s2 + 20 * s3),
           -24 * s + 84 * s2 - 60 * s3, 60 * s - 180 * s2 + 120 * s3)
    ends = (theta[k], h * omega[k], h * h * accel[k], h * h * accel[k + 1], h * omega[k + 1],
            theta[k + 1])
    return _combine(H, ends), _combine(dH, ends) / h, _combine(ddH, ends) / (h * h)


def hermite3(ts, y, rate, tq):
    """``(y(tq), rate(tq))`` from the cubic Hermite interpolant on each step of the values
    ``y`` and rates ``rate`` at its ends (arrays of shape (steps, n)). Exact for cubics; error
    ``O(h^4)``; the weights of the end values are nonnegative and sum to one."""
    k, h, s = _locate(ts, tq)
    s2, s3 = s * s, s * s * s
    H = (2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, s3 - s2, 3 * s2 - 2 * s3)
    dH = (6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, 3 * s2 - 2 * s, 6 * s - 6 * s2)
    ends = (y[k], h * rate[k], h * rate[k + 1], y[k + 1])
    return _combine(H, ends), _combine(dH, ends) / h


#: a neighbour closer than this fraction of a step's other side is skipped when a rate is
#: estimated across steps: a restart puts the new solver's first steps ~1e-6 tau after the
#: restart time, and a difference over so short a gap turns the steps' local errors (~1e-10)
#: into rate errors of ~1e-4
_NEAR = 0.1


def _stencil(t):
    """For each step k, five distinct steps around it: two on each side, skipping neighbours
    closer than :data:`_NEAR` of the step on the far side of k; near the ends the missing ones
    from the other side (:func:`_end_stencil`). ``(idx, c)``: their indices (rows, sorted) and
    the column of k."""
    m = t.size
    k = np.arange(m)
    left = np.r_[np.inf, np.diff(t)]
    right = np.r_[np.diff(t), np.inf]
    near_l = np.where(np.isfinite(right), _NEAR * right, 0.0)
    near_r = np.where(np.isfinite(left), _NEAR * left, 0.0)
    a1 = np.minimum(np.searchsorted(t, t - near_l, side="right") - 1, k - 1)
    b1 = np.maximum(np.searchsorted(t, t + near_r, side="left"), k + 1)
    # the outer pair likewise keeps its distance from the inner one
    a1c, b1c = np.clip(a1, 0, m - 1), np.clip(b1, 0, m - 1)
    a2 = np.minimum(np.searchsorted(t, t[a1c] - _NEAR * (t - t[a1c]), side="right") - 1, a1 - 1)
    b2 = np.maximum(np.searchsorted(t, t[b1c] + _NEAR * (t[b1c] - t), side="left"), b1 + 1)
    idx = np.stack([a2, a1, k, b1, b2], axis=1)
    # near the ends (or where skipping left too few steps): the same skipping, the missing
    # neighbours taken from the other side (a piece's last step can end a tiny gap after the
    # one before, at a root or at tstop: five consecutive steps would hold that gap)
    for j in np.nonzero((idx[:, 0] < 0) | (idx[:, 4] > m - 1))[0]:
        idx[j] = _end_stencil(t, int(j))
    c = np.argmax(idx == k[:, None], axis=1)
    return idx, c


def _side(t, k: int, step: int, near: float) -> list:
    """Up to four steps after (step +1) or before (-1) k that :func:`_stencil` may use, nearest
    first: the first at least ``near`` from k, each next at least _NEAR of its distance to k
    beyond the previous."""
    out, last, j = [], t[k], k + step
    while 0 <= j < t.size and len(out) < 4:  # never more than four from one side
        if abs(t[j] - last) >= (near if not out else _NEAR * abs(last - t[k])):
            out.append(j)
            last = t[j]
        j += step
    return out


def _end_stencil(t, k: int) -> np.ndarray:
    """Five steps for step k near an end of the piece, sorted: two on each side where there
    are, else more on the other, skipping near neighbours as :func:`_stencil` does; five
    consecutive steps where skipping leaves fewer than five."""
    m = t.size
    left = t[k] - t[k - 1] if k > 0 else 0.0
    right = t[k + 1] - t[k] if k < m - 1 else 0.0
    lo, hi = _side(t, k, -1, _NEAR * right), _side(t, k, +1, _NEAR * left)
    n_lo = min(len(lo), max(2, 4 - len(hi)))
    n_hi = 4 - n_lo
    if n_hi > len(hi):
        s = min(max(k - 2, 0), m - 5)
        return np.arange(s, s + 5)
    return np.sort(np.r_[lo[:n_lo], k, hi[:n_hi]]).astype(int)


def _step_rates(ts, w):
    """``d w / d tau`` at the steps ``ts`` (rows of ``w``): the derivative at each step of the
    quartic through it and four neighbours (:func:`_stencil`), fourth-order accurate; a
    repeated time (a restart) takes the rate of its first occurrence; fewer than five distinct
    steps get the polynomial through all of them.

    CVODE returns no derivative, and its right-hand side evaluated at its own steps is no
    substitute for the acceleration: the steps' theta carry errors at the tolerance in the
    stiff modes, which the stiffness amplifies (measured on the flagship's quasi-static ramp,
    N = 16, rtol 1e-8, 1.1-tau steps: a tip acceleration of 1.7e-4 from the right-hand side
    against 4.0e-5 from the steps' omega and from IDA's own derivative)."""
    keep = np.r_[True, np.diff(ts) > 0]
    t, x = np.asarray(ts, dtype=float)[keep], w[keep]
    m = t.size
    if m < 5:
        idx, c = np.tile(np.arange(m), (m, 1)), np.arange(m)
    else:
        idx, c = _stencil(t)
    T = t[idx]  # (m, p)
    tc = t[:, None]
    p = T.shape[1]
    # derivative at t_c of the Lagrange basis polynomials of the nodes T
    W = np.empty_like(T)
    for j in range(p):
        others = [i for i in range(p) if i != j]
        num = np.zeros(m)
        for i in others:  # d/dt prod_{l != j} (t - T_l) at t_c, the l = i factor left out
            num += np.prod([tc[:, 0] - T[:, q] for q in others if q != i], axis=0)
        den = np.prod([T[:, j] - T[:, q] for q in others], axis=0)
        W[:, j] = num / den
    d = np.einsum("kj,kjs->ks", W, x[idx])
    return d[np.cumsum(keep) - 1]


def step_derivatives(ts, ys, n: int | None) -> np.ndarray:
    """The state's derivative at each step from the steps themselves (CVODE returns none): with
    inertia ``(omega, accel)``, the accelerations :func:`_step_rates` of omega; without
    (``n`` None) :func:`_step_rates` of theta. Computed once per piece of the history."""
    if n is None:
        return _step_rates(ts, ys)
    omega = ys[:, n:]
    return np.concatenate([omega, _step_rates(ts, omega)], axis=1)


def piece_states(ts, ys, yps, tq, n: int | None):
    """``(Y, YP)`` at times tq inside one program piece from its steps ``(ts, ys, yps)``.

    With inertia (``n`` theta components, ``y = (theta, omega)``) the step-local
    :func:`hermite5`, with the accelerations of ``yps = (omega, accel)`` (IDA's own
    derivative, or :func:`step_derivatives`, which stands in when ``yps`` is None); without
    inertia (``n`` None) the step-local :func:`hermite3` with the rates of ``yps``.
    """
    if yps is None:
        yps = step_derivatives(ts, ys, n)
    if n is None:
        return hermite3(ts, ys, yps, tq)
    th, om, ac = hermite5(ts, ys[:, :n], ys[:, n:], yps[:, n:], tq)
    return np.concatenate([th, om], axis=1), np.concatenate([om, ac], axis=1)


@dataclass(frozen=True)
class StepHistory:
    """The solver's own steps, per program piece: ``pieces[k] = (tau, y, yp)`` (``yp`` the
    state's derivative at each step: IDA's own; for CVODE, which returns none,
    :func:`step_derivatives`, derived once when the piece is integrated).
    The dense output of :func:`sample` interpolates them within a piece, never across a
    breakpoint of the program. ``n``: the number of theta components of a state with inertia
    (None without); ``yp_out``: whether :meth:`states` returns the
    derivative too (IDA's outputs carry it)."""

    pieces: tuple
    n: int | None = None
    yp_out: bool = False

    @property
    def tau(self) -> np.ndarray:
        """All step times (a breakpoint appears twice: it ends one piece and starts the next)."""
        return np.concatenate([p[0] for p in self.pieces])

    def states(self, tq) -> tuple[np.ndarray, np.ndarray | None]:
        """``(Y, YP)`` at times tq (sorted, inside the run) from each piece's interpolant;
        ValueError for times unsorted or outside the run (never garbage)."""
        tq = np.asarray(tq, dtype=float)
        t_first, t_last = float(self.pieces[0][0][0]), float(self.pieces[-1][0][-1])
        if tq.ndim != 1 or np.any(np.diff(tq) < 0):
            raise ValueError("the times must be a sorted 1-d array")
        if tq.size and not (t_first <= tq[0] and tq[-1] <= t_last):
            # a time outside the run would be left unwritten (np.empty) or extrapolated
            raise ValueError(f"times {float(tq[0])!r} .. {float(tq[-1])!r} reach outside the run "
                             f"[{t_first!r}, {t_last!r}]")
        Y = np.empty((tq.size, self.pieces[0][1].shape[1]))
        YP = np.empty_like(Y) if self.yp_out else None
        lo = 0
        for ts, ys, yps in self.pieces:
            hi = int(np.searchsorted(tq, ts[-1], side="right"))
            if hi > lo:
                y, yp = piece_states(ts, ys, yps, tq[lo:hi], self.n)
                Y[lo:hi] = y
                if YP is not None:
                    YP[lo:hi] = yp
            lo = hi
        return Y, YP
