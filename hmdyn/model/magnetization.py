"""The beam's magnetization along its length (programmable magnetization), by segments.

The undeformed remanence at ``zeta`` is ``|B0r| m(zeta) (cos phi(zeta), sin phi(zeta))``: a
magnitude ``m`` relative to ``|B0r|`` (zero or negative allowed) and a direction ``phi``
relative to the undeformed axis, counterclockwise like the field angle alpha. The profile is a
list of segments from the clamp to the tip, each with a constant ``m`` and a direction that is
constant or turns linearly along it. The magnetization is carried by the cross-section, so in
the deformed beam it points at ``theta + phi`` (docs/physics.md derives the couple and the
stretch this gives).

Everything the model needs of a profile is two functions of ``zeta``: ``mc = m cos phi`` and
``ms = m sin phi`` (:meth:`Magnetization.nodal`). The default profile, one segment with
``m = 1, phi = 0``, is :data:`UNIFORM`, the paper's beam; the model takes the paper's own
formulas for it (bit for bit), and the other profiles get a Chebyshev grid per segment
(:func:`hmdyn.model.cheb.grid_for`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Segment", "Magnetization", "UNIFORM", "cos_sin_deg"]


def cos_sin_deg(phi_deg):
    """``(cos phi, sin phi)`` of angles in degrees, exact (0, +-1) at multiples of 90 deg.

    ``sin(radians(180))`` is 1.2e-16, not 0: a profile magnetized along the axis (phi = 0 or
    180 deg) would carry a transverse component of round-off size and break the mirror
    symmetry theta -> -theta that gives it pitchforks at alpha = 0 and 180 deg.
    """
    phi = np.asarray(phi_deg, dtype=float)
    rad = np.radians(phi)
    c, s = np.cos(rad), np.sin(rad)
    r = np.mod(phi, 360.0)
    exact = np.mod(r, 90.0) == 0.0
    if np.any(exact):
        q = (r // 90.0).astype(int) % 4
        c = np.where(exact, np.array([1.0, 0.0, -1.0, 0.0])[q], c)
        s = np.where(exact, np.array([0.0, 1.0, 0.0, -1.0])[q], s)
    return c, s


@dataclass(frozen=True)
class Segment:
    """One segment of a profile: it ends at ``to`` (zeta), magnitude ``m`` (relative to
    ``|B0r|``), direction ``angle_deg = (phi at its start, phi at its end)`` in degrees."""

    to: float
    magnitude: float
    angle_deg: tuple[float, float]

    @property
    def turning(self) -> bool:
        """True when the direction turns along the segment."""
        return self.angle_deg[0] != self.angle_deg[1]

    def as_dict(self) -> dict:
        a0, a1 = self.angle_deg
        return {"to": self.to, "magnitude": self.magnitude,
                "angle_deg": a0 if a0 == a1 else [a0, a1]}


@dataclass(frozen=True)
class Magnetization:
    """A magnetization profile: segments from the clamp (zeta = 0) to the tip (zeta = 1).

    Build it with :meth:`of` (which checks the segments and merges consecutive ones that
    are equal and constant, so that the grid splits only where the profile changes).
    """

    segments: tuple[Segment, ...]

    @classmethod
    def of(cls, segments) -> Magnetization:
        """A profile from ``[(to, m, (phi0, phi1)), ...]`` or :class:`Segment` objects.

        Raises
        ------
        ValueError
            Unless the ends increase strictly from above 0 to exactly 1 and every number is
            finite.
        """
        segs = [s if isinstance(s, Segment) else Segment(float(s[0]), float(s[1]),
                                                           tuple(map(float, s[2])))
                for s in segments]
        if not segs:
            raise ValueError("a magnetization needs at least one segment")
        prev = 0.0
        for s in segs:
            nums = (s.to, s.magnitude, *s.angle_deg)
            if len(s.angle_deg) != 2 or not all(math.isfinite(x) for x in nums):
                raise ValueError(f"segment {s} must hold finite numbers")
            if not s.to > prev:
                raise ValueError(f"segment ends must increase from 0 (got {s.to} after {prev})")
            prev = s.to
        if prev != 1.0:
            raise ValueError(f"the last segment must end at the tip, zeta = 1 (got {prev})")
        merged = [segs[0]]
        for s in segs[1:]:
            p = merged[-1]
            if not (p.turning or s.turning) and (p.magnitude, p.angle_deg) == (s.magnitude,
                                                                                s.angle_deg):
                merged[-1] = Segment(s.to, p.magnitude, p.angle_deg)
            else:
                merged.append(s)
        return cls(tuple(merged))

    # ------------------------------------------------------------------ what it is
    @property
    def uniform(self) -> bool:
        """The paper's beam: one segment, ``m = 1``, ``phi = 0``."""
        return len(self.segments) == 1 and self.segments[0].magnitude == 1.0 and \
            self.segments[0].angle_deg == (0.0, 0.0)

    @property
    def axial(self) -> bool:
        """Magnetized along the axis everywhere (``sin phi = 0``, none turning): the beam is
        then mirror-symmetric (theta -> -theta) at alpha = 0 and 180 deg, and the straight beam
        is an equilibrium there, which loses stability in pitchforks."""
        return all(not s.turning and math.fmod(s.angle_deg[0], 180.0) == 0.0
                   for s in self.segments)

    @property
    def edges(self) -> tuple[float, ...]:
        """``(0, end of segment 1, ..., 1)``."""
        return (0.0,) + tuple(s.to for s in self.segments)

    @property
    def breaks(self) -> tuple[float, ...]:
        """The joints inside the beam, where the profile changes (a grid splits there)."""
        return tuple(s.to for s in self.segments[:-1])

    def mirrored(self) -> Magnetization:
        """``phi -> -phi``: the mirror image in the beam's axis (with alpha -> -alpha and
        theta -> -theta it gives the mirrored equilibria)."""
        if self.uniform:
            return self
        return Magnetization(tuple(Segment(s.to, s.magnitude, (-s.angle_deg[0] + 0.0,
                                                                -s.angle_deg[1] + 0.0))
                                   for s in self.segments))

    def variation(self) -> tuple[float, float, float, float]:
        """Bounds for the first integral of Eq. 18b (:func:`hmdyn.statics.shooting.s_bound`):
        ``(max |m|, max mc^2, TV(mc) + TV(ms), TV(mc^2))``, the total variations in zeta over
        the joints' jumps and the turning segments (``|d(m cos phi)| + |d(m sin phi)| <= 2 |m|
        |dphi|``, ``|d(m^2 cos^2 phi)| <= m^2 |dphi|``)."""
        m = np.array([abs(s.magnitude) for s in self.segments])
        dphi = np.array([abs(np.radians(s.angle_deg[1] - s.angle_deg[0])) for s in self.segments])
        tv, tv2 = float(2.0 * m @ dphi), float((m * m) @ dphi)
        c2_max = 0.0
        for k, seg in enumerate(self.segments):
            a, b = self.edges[k], self.edges[k + 1]
            mc, ms = self.coefficients(np.array([a, b]), np.array([k, k]))
            c2_max = max(c2_max, seg.magnitude ** 2 if seg.turning else float(mc[0] ** 2))
            if k + 1 < len(self.segments):  # the jump into the next segment
                nc, ns = self.coefficients(np.array([b]), np.array([k + 1]))
                tv += float(abs(nc[0] - mc[1]) + abs(ns[0] - ms[1]))
                tv2 += float(abs(nc[0] ** 2 - mc[1] ** 2))
        return float(m.max()), c2_max, tv, tv2

    def describe(self) -> str:
        """One line: ``m = 1 at 0 deg to 0.5; m = -1 at 0 deg to 1``."""
        parts = []
        for s in self.segments:
            a0, a1 = s.angle_deg
            ang = f"{a0:g} deg" if a0 == a1 else f"{a0:g} -> {a1:g} deg"
            parts.append(f"m = {s.magnitude:g} at {ang} to {s.to:g}")
        return "; ".join(parts)

    # ------------------------------------------------------------------ evaluation
    def segment_index(self, zeta) -> np.ndarray:
        """Index of the segment holding each ``zeta`` (a joint belongs to the segment after
        it; the tip to the last)."""
        ends = np.asarray(self.edges[1:-1])
        return np.searchsorted(ends, np.asarray(zeta, dtype=float), side="right")

    def at(self, zeta, k=None):
        """``(m, phi_deg)`` at ``zeta`` in segment(s) ``k`` (default: :meth:`segment_index`).

        Giving ``k`` takes a joint's value from the segment named (its left or right limit).
        """
        z = np.asarray(zeta, dtype=float)
        k = self.segment_index(z) if k is None else np.asarray(k, dtype=int)
        e = np.asarray(self.edges)
        m = np.array([s.magnitude for s in self.segments])[k]
        a0 = np.array([s.angle_deg[0] for s in self.segments])[k]
        a1 = np.array([s.angle_deg[1] for s in self.segments])[k]
        frac = (z - e[k]) / (e[k + 1] - e[k])
        # a constant direction is exactly its value (no round-off from the linear form)
        phi = np.where(a0 == a1, a0, a0 + (a1 - a0) * frac)
        return m, phi

    def coefficients(self, zeta, k=None):
        """``(mc, ms) = (m cos phi, m sin phi)`` at ``zeta`` (segments ``k`` as in :meth:`at`)."""
        m, phi = self.at(zeta, k)
        c, s = cos_sin_deg(phi)
        return m * c, m * s

    def segment_function(self, k: int):
        """``z -> (mc, ms)`` inside segment ``k`` as plain floats (the shooting's RK4 stages):
        constant for a constant direction, ``m (cos, sin)(phi0 + slope (z - a))`` turning."""
        seg = self.segments[k]
        a, b = self.edges[k], self.edges[k + 1]
        m, (p0, p1) = seg.magnitude, seg.angle_deg
        if p0 == p1:
            c, s = cos_sin_deg(p0)
            const = (m * float(c), m * float(s))
            return lambda z: const
        slope = math.radians(p1 - p0) / (b - a)
        phi0 = math.radians(p0)
        return lambda z: (m * math.cos(phi0 + slope * (z - a)),
                          m * math.sin(phi0 + slope * (z - a)))

    def nodal(self, grid):
        """``(mc, ms)`` at every node of ``grid`` (:class:`hmdyn.model.cheb.BeamGrid`), each
        node taking its value from the profile segment its grid segment lies in (so a joint's
        two copies carry the left and the right limits)."""
        edges = np.asarray(grid.edges)
        mid = 0.5 * (edges[:-1] + edges[1:])
        k = self.segment_index(mid)[grid.segment]
        return self.coefficients(grid.zeta, k)


#: the paper's beam: magnetized uniformly along its undeformed axis (m = 1, phi = 0)
UNIFORM = Magnetization((Segment(1.0, 1.0, (0.0, 0.0)),))
