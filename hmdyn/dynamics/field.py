"""Field programs alpha(tau), P*(tau): piecewise-linear ramps and holds between breakpoints, an
analytic oscillation on top of them (:class:`Oscillation`), or a tabulated drive interpolated by
a cubic spline (:class:`DriveTable`); and the pieces the integrators evaluate between restarts.

The right-hand side evaluates the field at any time through a piece (:meth:`FieldProgram.piece`):
the integrators restart only at :attr:`FieldProgram.breakpoints`, where the program's slope
jumps. A program of breakpoints alone has exactly the pieces it always had (each a
:class:`LinearPiece`), so such runs integrate as before to the bit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["FieldProgram", "Oscillation", "DriveTable", "LinearPiece", "DrivenPiece",
           "TablePiece"]


def _finite(name: str, v) -> float:
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {v!r}")
    return v


@dataclass(frozen=True)
class Oscillation:
    """An oscillation added to a field program:
    ``alpha_deg += A e(tau) sin(psi)``, ``pstar += B e(tau) sin(psi)``,
    ``psi = 2 pi f (tau - start) + phi``.

    Parameters
    ----------
    alpha_deg : float
        Amplitude A of the field angle, degrees (may be 0).
    pstar : float
        Amplitude B of P* (may be 0).
    frequency : float
        f, cycles per unit tau (> 0).
    phase_deg : float
        phi, degrees: the drive's phase at ``start``.
    start : float
        tau where the oscillation begins (>= 0); before it, e = 0.
    ramp_periods : float
        Length of the envelope's rise in drive periods: ``e = (1 - cos(pi s / R)) / 2`` for
        ``0 <= s = tau - start < R = ramp_periods / f``, then 1. With 0 (the default) e jumps
        from 0 to 1 at ``start``. The envelope has no slope at either end of its rise, so a
        ramped oscillation needs no solver restart where it begins or where the rise ends.
    """

    alpha_deg: float = 0.0
    pstar: float = 0.0
    frequency: float = 1.0
    phase_deg: float = 0.0
    start: float = 0.0
    ramp_periods: float = 0.0

    def __post_init__(self):
        for k in ("alpha_deg", "pstar", "frequency", "phase_deg", "start", "ramp_periods"):
            object.__setattr__(self, k, _finite(f"oscillation {k}", getattr(self, k)))
        if not self.frequency > 0:
            raise ValueError(f"oscillation frequency must be > 0, got {self.frequency!r}")
        if self.start < 0 or self.ramp_periods < 0:
            raise ValueError("oscillation start and ramp_periods must be >= 0")

    @property
    def period(self) -> float:
        """One drive period, tau."""
        return 1.0 / self.frequency

    @property
    def omega(self) -> float:
        """Angular frequency 2 pi f, rad per unit tau."""
        return 2.0 * math.pi * self.frequency

    @property
    def rise(self) -> float:
        """Length of the envelope's rise, tau (0: none)."""
        return self.ramp_periods / self.frequency

    @property
    def jumps_at_start(self) -> bool:
        """Whether the program's slope jumps where the oscillation starts (no envelope, and
        a start after tau = 0): the solver restarts there."""
        return self.rise == 0.0 and self.start > 0.0

    def phase(self, tau):
        """``psi = 2 pi f (tau - start) + phi``, rad (scalar or array)."""
        return self.omega * (np.asarray(tau, dtype=float) - self.start) + math.radians(
            self.phase_deg)

    def envelope(self, tau):
        """``e(tau)``: 0 before ``start``, the rise, then 1 (scalar or array)."""
        s = np.asarray(tau, dtype=float) - self.start
        e = np.where(s >= 0.0, 1.0, 0.0)
        if self.rise > 0.0:
            rising = (s >= 0.0) & (s < self.rise)
            e = np.where(rising, 0.5 - 0.5 * np.cos(np.pi * np.clip(s, 0.0, self.rise)
                                                    / self.rise), e)
        return e

    def wave(self, tau):
        """``e(tau) sin(psi(tau))``, the unit drive (scalar or array)."""
        return self.envelope(tau) * np.sin(self.phase(tau))


@dataclass(frozen=True)
class DriveTable:
    """A tabulated drive: samples of alpha (degrees) and P* at increasing times, the first at
    tau = 0, interpolated by a not-a-knot cubic spline (C2: no restart per sample) and held
    constant after the last sample.

    Parameters
    ----------
    tau, alpha_deg, pstar : sequences of float
        The samples (at least two; two give a line, three a parabola).
    """

    tau: tuple
    alpha_deg: tuple
    pstar: tuple
    #: where the samples came from and the file's SHA-256 (provenance; not compared)
    source: str = dataclasses.field(default="", compare=False)
    sha256: str = dataclasses.field(default="", compare=False)

    def __post_init__(self):
        cols = [np.asarray(c, dtype=float).ravel() for c in (self.tau, self.alpha_deg,
                                                             self.pstar)]
        if len({c.size for c in cols}) != 1 or cols[0].size < 2:
            raise ValueError("a drive table needs columns of one length, at least two rows")
        if not all(np.all(np.isfinite(c)) for c in cols):
            raise ValueError("drive-table values must be finite numbers")
        if cols[0][0] != 0.0:
            raise ValueError(f"the first drive-table row must be at tau = 0, got {cols[0][0]!r}")
        steps = np.diff(cols[0])
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0)) + 1
            raise ValueError(f"drive-table times must be strictly increasing; row {k} has "
                             f"tau = {cols[0][k]!r} after {cols[0][k - 1]!r}")
        for k, c in zip(("tau", "alpha_deg", "pstar"), cols, strict=True):
            object.__setattr__(self, k, tuple(float(x) for x in c))

    @cached_property
    def spline(self):
        """The cubic spline of ``(alpha_deg, pstar)`` against tau (scipy's CubicSpline)."""
        from scipy.interpolate import CubicSpline

        return CubicSpline(np.array(self.tau), np.column_stack([self.alpha_deg, self.pstar]),
                           bc_type="not-a-knot")

    def values(self, tau) -> np.ndarray:
        """``(..., 2)`` array of (alpha_deg, pstar) at tau, held beyond the ends."""
        t = np.clip(np.asarray(tau, dtype=float), self.tau[0], self.tau[-1])
        return self.spline(t)

    def lowest_pstar(self) -> tuple[float, int]:
        """The smallest P* of the spline between the samples and the row it follows (the
        interpolant can dip below the samples between them)."""
        a, b, c, d = self.spline.c[:, :, 1]  # per interval: a s^3 + b s^2 + c s + d
        h = np.diff(self.tau)
        lo, row = min(self.pstar), int(np.argmin(self.pstar))
        # the extremes inside each interval: the real roots of 3 a s^2 + 2 b s + c
        disc = b * b - 3.0 * a * c
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.sqrt(np.maximum(disc, 0.0))
            cands = [np.where(a != 0, (-b + sg * r) / (3.0 * a), -c / (2.0 * b))
                     for sg in (1.0, -1.0)]
        for s in cands:
            ok = (disc >= 0) & np.isfinite(s) & (s > 0) & (s < h)
            if np.any(ok):
                v = np.where(ok, ((a * s + b) * s + c) * s + d, np.inf)
                i = int(np.argmin(v))
                if v[i] < lo:
                    lo, row = float(v[i]), i
        return lo, row


@dataclass(frozen=True)
class FieldProgram:
    """Applied field as a program in dimensionless time.

    Parameters
    ----------
    points : sequence of (tau, alpha_deg, pstar)
        Breakpoints: time, field angle to the undeformed axis in degrees, and field magnitude
        P* (Eq. 15, physics.md). Times strictly increasing, the first equal to 0. Ignored with
        ``table`` (then the table's first and last rows).
    oscillation : Oscillation, optional
        Added to the breakpoints' piecewise-linear field.
    table : DriveTable, optional
        A tabulated drive instead of breakpoints.

    Notes
    -----
    Between breakpoints alpha and P* are linear in tau; after the last breakpoint both hold
    their last values (and before tau = 0, the first). The program is continuous, but its slope
    jumps at the breakpoints, which is why :attr:`breakpoints` exists: BDF integrators stop and
    restart there. A single breakpoint is a constant field. An oscillation adds no restart
    (except where an oscillation without an envelope starts after tau = 0), nor does a table.

    Examples
    --------
    Hold at 180 deg for 50 tau, rotate to 110 deg over 500 tau, hold:

    >>> prog = FieldProgram([(0, 180, 0.004), (50, 180, 0.004), (550, 110, 0.004)])
    >>> float(prog.alpha_deg(300.0))
    145.0
    """

    points: tuple[tuple[float, float, float], ...]
    oscillation: Oscillation | None = None
    table: DriveTable | None = None

    def __post_init__(self):
        if self.table is not None:
            if self.oscillation is not None:
                raise ValueError("an oscillation goes with breakpoints, not with a drive table")
            t = self.table
            rows = [(t.tau[0], t.alpha_deg[0], t.pstar[0]),
                    (t.tau[-1], t.alpha_deg[-1], t.pstar[-1])]
        else:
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
        # rebuild from the definition only (the cached tables are not pickled)
        return (FieldProgram, (self.points, self.oscillation, self.table))

    @classmethod
    def constant(cls, alpha_deg: float, pstar: float) -> FieldProgram:
        """A field that never changes."""
        return cls([(0.0, alpha_deg, pstar)])

    @property
    def linear(self) -> bool:
        """Breakpoints alone: piecewise linear, each piece a :class:`LinearPiece`."""
        return self.oscillation is None and self.table is None

    @property
    def end(self) -> float:
        """The last breakpoint's (or table row's) time: where a run of the program ends."""
        return self.points[-1][0]

    @property
    def breakpoints(self) -> np.ndarray:
        """Restart times: where the slope may jump, starting with 0; the last is :attr:`end`
        (a table has no others; an oscillation without an envelope adds its start)."""
        return self._restarts.copy()

    @cached_property
    def _restarts(self) -> np.ndarray:
        t = self._table[0]
        osc = self.oscillation
        if self.table is not None:
            return np.array([0.0, self.end]) if self.end > 0 else np.array([0.0])
        if osc is not None and osc.jumps_at_start and osc.start < self.end:
            t = np.union1d(t, [osc.start])
        return np.array(t, dtype=float)

    @property
    def track_points(self):
        """The breakpoints along which the static branches are followed (the mean field of an
        oscillation); None for a table (its cubic is not a path of breakpoints)."""
        return None if self.table is not None else self.points

    @cached_property
    def _table(self) -> np.ndarray:
        # (3, n) array of the points, built once: the evaluators run once per output.
        return np.array(self.points, dtype=float).T

    def alpha_deg(self, tau):
        """Field angle in degrees at tau (scalar or array)."""
        if self.table is not None:
            return self.table.values(tau)[..., 0]
        base = np.interp(tau, self._table[0], self._table[1])
        if self.oscillation is not None:
            return base + self.oscillation.alpha_deg * self.oscillation.wave(tau)
        return base

    def alpha(self, tau):
        """Field angle in radians at tau (scalar or array)."""
        return np.deg2rad(self.alpha_deg(tau))

    def pstar(self, tau):
        """Field magnitude P* at tau (scalar or array)."""
        if self.table is not None:
            return self.table.values(tau)[..., 1]
        base = np.interp(tau, self._table[0], self._table[2])
        if self.oscillation is not None:
            return base + self.oscillation.pstar * self.oscillation.wave(tau)
        return base

    def base(self, tau) -> tuple:
        """``(alpha_deg, pstar)`` of the breakpoints alone at tau: the mean field an
        oscillation swings about (the table's field for a table)."""
        if self.table is not None:
            return self.alpha_deg(tau), self.pstar(tau)
        return (np.interp(tau, self._table[0], self._table[1]),
                np.interp(tau, self._table[0], self._table[2]))

    def drive_phase_deg(self, tau):
        """The oscillation's phase ``psi`` at tau, degrees in [0, 360); nan before its start
        and without an oscillation."""
        osc = self.oscillation
        t = np.asarray(tau, dtype=float)
        if osc is None:
            return np.full(t.shape, np.nan) if t.ndim else float("nan")
        psi = np.mod(np.degrees(osc.phase(t)), 360.0)
        out = np.where(t >= osc.start, psi, np.nan)
        return out if t.ndim else float(out)

    def segment(self, k: int):
        """Linear coefficients on breakpoint piece k: ``alpha = a0 + da (tau - t0)``, likewise P*.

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

    def piece(self, k: int, S: float):
        """The field on restart piece k (from ``breakpoints[k]``) as the integrators evaluate
        it, ``piece.field(t) -> (P, alpha)`` with P = S P* / 3 and alpha in rad."""
        if self.table is not None:
            return TablePiece(self.table, S)
        t0 = float(self._restarts[k])
        j = int(np.searchsorted(self._table[0], t0, side="right")) - 1
        osc = self.oscillation
        t1 = float(self._restarts[k + 1]) if k + 1 < self._restarts.size else math.inf
        if osc is None or t1 <= osc.start:  # no oscillation on this piece (yet)
            return LinearPiece(self, j, S)
        return DrivenPiece(self, j, S)


class LinearPiece:
    """The field on one breakpoint piece as two linear functions (cheaper than np.interp)."""

    __slots__ = ("t0", "a0", "da", "P0", "dP", "held")

    def __init__(self, program: FieldProgram, k: int, S: float):
        t0, _, a0, da, p0, dp = program.segment(k)
        self.t0, self.a0, self.da = t0, a0, da
        self.P0, self.dP = p0 * S / 3.0, dp * S / 3.0  # P = S P* / 3 (Eq. 15, physics.md)
        self.held = da == 0.0 and dp == 0.0  # a hold: the field is constant

    def field(self, t: float):
        dt = t - self.t0
        return self.P0 + self.dP * dt, self.a0 + self.da * dt


class DrivenPiece:
    """A breakpoint piece with the program's oscillation on top: the linear field plus
    ``e(t) sin(omega (t - start) + phi)`` times the amplitudes, in floats (the hot path)."""

    __slots__ = ("lin", "start", "w", "phi", "rise", "Ar", "BP", "held")

    def __init__(self, program: FieldProgram, k: int, S: float):
        osc = program.oscillation
        self.lin = LinearPiece(program, k, S)
        self.start, self.w, self.rise = osc.start, osc.omega, osc.rise
        self.phi = math.radians(osc.phase_deg)
        self.Ar, self.BP = math.radians(osc.alpha_deg), osc.pstar * S / 3.0
        self.held = False

    def field(self, t: float):
        P, a = self.lin.field(t)
        s = t - self.start
        if s >= 0.0:
            v = math.sin(self.w * s + self.phi)
            if s < self.rise:
                v *= 0.5 - 0.5 * math.cos(math.pi * s / self.rise)
            P += self.BP * v
            a += self.Ar * v
        return P, a


class TablePiece:
    """A tabulated drive as the integrators evaluate it: the spline's cubic on the interval
    holding t (remembered, since the solver moves forward), held beyond the ends."""

    __slots__ = ("x", "c", "i", "held")

    def __init__(self, table: DriveTable, S: float):
        sp = table.spline
        self.x = np.asarray(sp.x)
        # (n - 1, 8): per interval the cubic's coefficients of alpha (rad) and P (= S P* / 3)
        scale = np.array([math.pi / 180.0, S / 3.0])
        self.c = np.ascontiguousarray((sp.c * scale).transpose(1, 0, 2).reshape(-1, 8))
        self.i = 0
        self.held = False

    def field(self, t: float):
        x, i = self.x, self.i
        t = min(max(t, x[0]), x[-1])
        if not (x[i] <= t < x[i + 1]):
            i = self.i = min(int(np.searchsorted(x, t, side="right")) - 1, x.size - 2)
        d = t - x[i]
        a3, p3, a2, p2, a1, p1, a0, p0 = self.c[i].tolist()
        return ((p3 * d + p2) * d + p1) * d + p0, ((a3 * d + a2) * d + a1) * d + a0
