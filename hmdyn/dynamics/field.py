"""Field programs alpha(tau), P*(tau): piecewise-linear ramps and holds between breakpoints."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["FieldProgram"]


@dataclass(frozen=True)
class FieldProgram:
    """Applied field as a continuous, piecewise-linear program in dimensionless time.

    Parameters
    ----------
    points : sequence of (tau, alpha_deg, pstar)
        Breakpoints: time, field angle to the undeformed axis in degrees, and field magnitude
        P* (Eq. 15, physics.md). Times strictly increasing, the first equal to 0.

    Notes
    -----
    Between breakpoints alpha and P* are linear in tau; after the last breakpoint both hold
    their last values (and before tau = 0, the first). The program is continuous, but its slope
    jumps at the breakpoints, which is why :attr:`breakpoints` exists: BDF integrators should
    stop and restart there. A single breakpoint is a constant field.

    Examples
    --------
    Hold at 180 deg for 50 tau, rotate to 110 deg over 500 tau, hold:

    >>> prog = FieldProgram([(0, 180, 0.004), (50, 180, 0.004), (550, 110, 0.004)])
    >>> float(prog.alpha_deg(300.0))
    145.0
    """

    points: tuple[tuple[float, float, float], ...]

    def __post_init__(self):
        rows = [tuple(r) for r in self.points]
        if not rows:
            raise ValueError("a field program needs at least one (tau, alpha_deg, pstar) point")
        if any(len(r) != 3 for r in rows):
            raise ValueError("each field-program point must be a (tau, alpha_deg, pstar) triple")
        arr = np.asarray(rows, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise ValueError("field-program points must be finite numbers")
        tau = arr[:, 0]
        if tau[0] != 0.0:
            raise ValueError(f"the first field-program point must be at tau = 0, got {tau[0]!r}")
        steps = np.diff(tau)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0)) + 1
            raise ValueError(
                f"field-program times must be strictly increasing; point {k} has "
                f"tau = {tau[k]!r} after tau = {tau[k - 1]!r}"
            )
        # Plain float tuples: equality, hashing and pickling stay predictable.
        object.__setattr__(self, "points", tuple(tuple(float(x) for x in r) for r in arr))

    def __reduce__(self):
        # rebuild from the points only (the cached table is not pickled)
        return (FieldProgram, (self.points,))

    @classmethod
    def constant(cls, alpha_deg: float, pstar: float) -> FieldProgram:
        """A field that never changes."""
        return cls([(0.0, alpha_deg, pstar)])

    @property
    def breakpoints(self) -> np.ndarray:
        """Breakpoint times (where the slope may jump), starting with 0."""
        return self._table[0].copy()

    @cached_property
    def _table(self) -> np.ndarray:
        # (3, n) array of the points, built once: the evaluators run once per output.
        return np.array(self.points, dtype=float).T

    def alpha_deg(self, tau):
        """Field angle in degrees at tau (scalar or array)."""
        return np.interp(tau, self._table[0], self._table[1])

    def alpha(self, tau):
        """Field angle in radians at tau (scalar or array)."""
        return np.deg2rad(self.alpha_deg(tau))

    def pstar(self, tau):
        """Field magnitude P* at tau (scalar or array)."""
        return np.interp(tau, self._table[0], self._table[2])

    def segment(self, k: int):
        """Linear coefficients on piece k: ``alpha = a0 + da (tau - t0)``, likewise P*.

        Returns
        -------
        t0, t1, a0, da, p0, dp : float
            Piece ``[t0, t1]`` (``t1 = inf`` on the last piece), alpha in radians and
            radians per unit tau, P* and its rate.
        """
        pts = self.points
        if not 0 <= k < len(pts):
            raise IndexError(f"segment {k} out of range 0..{len(pts) - 1}")
        t0, a0, p0 = pts[k]
        a0 = float(np.deg2rad(a0))
        if k == len(pts) - 1:
            return t0, np.inf, a0, 0.0, p0, 0.0
        t1, a1, p1 = pts[k + 1]
        h = t1 - t0
        return t0, t1, a0, (float(np.deg2rad(a1)) - a0) / h, p0, (p1 - p0) / h
