"""Chebyshev kernels on zeta in [0, 1]: nodes, differentiation, integration, interpolation.

:class:`BeamGrid` is the collocation grid of the cantilever: one Chebyshev grid over the beam
(the paper's beam), or one per segment of a programmed magnetization (``breaks``), joined
with theta and theta_zeta continuous, so that a profile that jumps keeps spectral accuracy
(a single series over a jump in theta'' would converge only algebraically).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.polynomial import chebyshev as C

__all__ = [
    "chebpts",
    "diffmat",
    "intmat",
    "ccweights",
    "barywts",
    "interp",
    "BeamGrid",
    "grid_for",
    "grid_of",
]


def chebpts(N: int) -> np.ndarray:
    """Chebyshev-Gauss-Lobatto points on [0, 1], ascending.

    Parameters
    ----------
    N : int
        Polynomial degree; N + 1 points are returned.

    Returns
    -------
    zeta : ndarray, shape (N + 1,)
        ``zeta_j = (1 - cos(j pi / N)) / 2``, so ``zeta_0 = 0`` (the clamp) and ``zeta_N = 1``
        (the free end).
    """
    if N < 1:
        raise ValueError(f"N must be >= 1, got {N}")
    j = np.arange(N + 1)
    # sin form of (1 - cos)/2 keeps the points near zeta = 0 accurate to the last bit.
    return np.sin(0.5 * np.pi * j / N) ** 2


def diffmat(N: int) -> np.ndarray:
    """First-derivative matrix d/dzeta on :func:`chebpts` ``(N)``.

    Notes
    -----
    Trefethen's ``cheb`` (Spectral Methods in MATLAB, 2000, ch. 6) on x = 2 zeta - 1 with the
    diagonal set by the negative-sum trick, which keeps the derivative of a constant exactly zero.
    """
    x = 2.0 * chebpts(N) - 1.0
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return 2.0 * D


def _vandermonde(N: int) -> np.ndarray:
    return C.chebvander(2.0 * chebpts(N) - 1.0, N)


def intmat(N: int) -> np.ndarray:
    """Indefinite-integral matrix: ``(J0 @ f)_i = int_0^{zeta_i} f dzeta`` exact for degree <= N.

    Built in coefficient space (values -> Chebyshev coefficients -> integrated series -> values)
    so that it is exact on polynomials of degree N, not merely consistent.
    """
    V = _vandermonde(N)
    x = 2.0 * chebpts(N) - 1.0
    # columns: antiderivative of T_k from x = -1, in zeta units (d zeta = dx / 2)
    A = np.empty((N + 1, N + 1))
    for k in range(N + 1):
        ck = np.zeros(N + 1)
        ck[k] = 1.0
        A[:, k] = 0.5 * C.chebval(x, C.chebint(ck, lbnd=-1.0))
    return A @ np.linalg.inv(V)


def ccweights(N: int) -> np.ndarray:
    """Clenshaw-Curtis weights: ``w @ f = int_0^1 f dzeta`` exact for degree <= N."""
    return intmat(N)[-1].copy()


def barywts(N: int) -> np.ndarray:
    """Barycentric weights of :func:`chebpts` (Berrut & Trefethen 2004, eq. 5.4)."""
    w = (-1.0) ** np.arange(N + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    return w


def interp(values: np.ndarray, zeta_out: np.ndarray) -> np.ndarray:
    """Barycentric interpolation of nodal values (last axis) to arbitrary points in [0, 1]."""
    values = np.asarray(values, dtype=float)
    N = values.shape[-1] - 1
    z = chebpts(N)
    w = barywts(N)
    zo = np.atleast_1d(np.asarray(zeta_out, dtype=float))
    d = zo[:, None] - z[None, :]
    exact = d == 0.0
    d[exact] = 1.0
    q = w[None, :] / d
    L = q / q.sum(axis=1, keepdims=True)
    rows = exact.any(axis=1)
    L[rows] = exact[rows].astype(float)
    out = values @ L.T
    return out if np.ndim(zeta_out) else out[..., 0]


@dataclass(frozen=True)
class BeamGrid:
    """Chebyshev collocation grid of the cantilever with its boundary conditions built in.

    The unknowns are theta at the interior nodes ``zeta_1 .. zeta_{N-1}``. The clamp
    ``theta(0) = 0`` and the free end ``theta_zeta(1) = 0`` (Eq. 21) are imposed exactly by
    ``theta_full = E @ theta_int``, so every state of the discrete model satisfies both.

    With ``breaks`` (the joints of a programmed magnetization) the beam is split into segments
    at those zeta, each with its own Chebyshev grid of degree N. A joint is a node of both
    segments (it appears twice in :attr:`zeta`, the left copy first), so that quantities that
    jump there (the magnetic couple, the strain) are integrated exactly piecewise; theta and
    theta_zeta are continuous across it, built into :attr:`E` like the boundary conditions.
    The unknowns are the interior nodes of every segment, ``K (N - 1)`` of them.

    Parameters
    ----------
    N : int
        Chebyshev degree (per segment): N + 1 nodes, N - 1 unknowns each. At least 4.
    breaks : tuple of float
        Joints inside (0, 1), increasing; empty for one grid over the beam.

    Notes
    -----
    Picklable and cheap to rebuild: only ``N`` and ``breaks`` are stored, the matrices are
    cached on first use. Without breaks every matrix is built exactly as one grid always was.
    """

    N: int
    breaks: tuple[float, ...] = ()

    def __post_init__(self):
        if int(self.N) != self.N or self.N < 4:
            raise ValueError(f"Chebyshev N must be an integer >= 4, got {self.N!r}")
        b = tuple(float(x) for x in self.breaks)
        if any(not 0.0 < x < 1.0 for x in b) or any(y <= x for x, y in zip(b, b[1:], strict=False)):
            raise ValueError(f"breaks must increase strictly inside (0, 1), got {self.breaks!r}")
        object.__setattr__(self, "breaks", b)

    @classmethod
    def from_zeta(cls, zeta) -> BeamGrid:
        """The grid whose nodes are ``zeta`` (a result file's ``/grid/zeta``): a joint is a
        repeated value. Raises ValueError when ``zeta`` is no grid's."""
        z = np.asarray(zeta, dtype=float)
        dup = np.nonzero(np.diff(z) == 0.0)[0]
        K = dup.size + 1
        if z.ndim != 1 or z.size % K or z.size // K < 5:
            raise ValueError(f"{z.size} nodes with {K - 1} joints are no Chebyshev grid")
        grid = cls(z.size // K - 1, tuple(float(x) for x in z[dup]))
        if grid.zeta.shape != z.shape or not np.allclose(grid.zeta, z, rtol=0, atol=1e-13):
            raise ValueError("the nodes are not those of a Chebyshev grid")
        return grid

    # ------------------------------------------------------------------ segments
    @property
    def edges(self) -> tuple[float, ...]:
        """``(0, *breaks, 1)``: the ends of the segments."""
        return (0.0,) + self.breaks + (1.0,)

    @property
    def K(self) -> int:
        """Number of segments."""
        return len(self.breaks) + 1

    @cached_property
    def segment(self) -> np.ndarray:
        """The segment of each node, ``(n_nodes,)``."""
        return np.repeat(np.arange(self.K), self.N + 1)

    @cached_property
    def inner(self):
        """Index of the unknowns among the nodes: ``slice(1, -1)`` for one grid, the interior
        nodes of every segment otherwise."""
        if not self.breaks:
            return slice(1, -1)
        return (np.arange(self.K)[:, None] * (self.N + 1) + np.arange(1, self.N)).ravel()

    @property
    def n_nodes(self) -> int:
        """Number of nodal values, ``K (N + 1)`` (a joint counts once per segment)."""
        return self.K * (self.N + 1)

    def interior(self, values) -> np.ndarray:
        """The unknowns (last axis) of nodal values: the inverse of :meth:`full` on states
        that satisfy the boundary and joint conditions."""
        return np.asarray(values)[..., self.inner]

    # ------------------------------------------------------------------ matrices
    @cached_property
    def zeta(self) -> np.ndarray:
        """All nodes, ascending (a joint twice)."""
        if not self.breaks:
            return chebpts(self.N)
        e = self.edges
        z = np.array([a + (b - a) * chebpts(self.N) for a, b in self._spans])
        z[:, 0], z[:, -1] = e[:-1], e[1:]  # the joints exactly, so that both copies agree
        return z.ravel()

    @cached_property
    def D(self) -> np.ndarray:
        if not self.breaks:
            return diffmat(self.N)
        return self._blocks([diffmat(self.N) / (b - a) for a, b in self._spans])

    @cached_property
    def D2(self) -> np.ndarray:
        return self.D @ self.D

    @cached_property
    def J0(self) -> np.ndarray:
        """``int_0^zeta``: exact for piecewise polynomials of degree <= N (a joint's two
        copies may differ: each segment integrates its own)."""
        if not self.breaks:
            return intmat(self.N)
        m, J, w = self.N + 1, intmat(self.N), ccweights(self.N)
        out = np.zeros((self.n_nodes, self.n_nodes))
        for k, (a, b) in enumerate(self._spans):
            rows = slice(k * m, (k + 1) * m)
            out[rows, rows] = (b - a) * J
            for j, (c, d) in enumerate(self._spans[:k]):  # the whole of each segment before
                out[rows, j * m:(j + 1) * m] = (d - c) * w
        return out

    @cached_property
    def J1(self) -> np.ndarray:
        """``int_1^zeta = int_0^zeta - int_0^1``."""
        return self.J0 - self.J0[-1][None, :]

    @cached_property
    def w(self) -> np.ndarray:
        """Clenshaw-Curtis weights on [0, 1] (per segment, summed)."""
        return self.J0[-1].copy()

    @cached_property
    def E(self) -> np.ndarray:
        """Extension ``(n_nodes, n)``: interior values -> all nodal values with the BCs applied.

        ``theta_0 = 0``; ``theta_N`` solves ``(D theta)_N = 0``. With joints: the joint values
        and the tip solve the joint conditions (theta_zeta equal from both sides) and the
        free end together.
        """
        N = self.N
        if not self.breaks:
            E = np.zeros((N + 1, N - 1))
            E[1:N, :] = np.eye(N - 1)
            E[N, :] = -self.D[N, 1:N] / self.D[N, N]
            return E
        return self._joined_extension()

    def _joined_extension(self) -> np.ndarray:
        K, m = self.K, self.N + 1
        Pu = np.zeros((self.n_nodes, self.n))
        Pu[self.inner, np.arange(self.n)] = 1.0
        Pd = np.zeros((self.n_nodes, K))  # dependents: the K - 1 joints, then the tip
        C = np.zeros((K, self.n_nodes))  # the conditions on theta_zeta
        for k in range(1, K):
            left, right = k * m - 1, k * m
            Pd[left, k - 1] = Pd[right, k - 1] = 1.0
            C[k - 1] = self.D[left] - self.D[right]
        Pd[-1, K - 1] = 1.0
        C[K - 1] = self.D[-1]
        return Pu - Pd @ np.linalg.solve(C @ Pd, C @ Pu)

    @cached_property
    def D2E(self) -> np.ndarray:
        """``theta_zetazeta`` at interior nodes from interior unknowns, ``(n, n)``."""
        return (self.D2 @ self.E)[self.inner]

    @cached_property
    def DE(self) -> np.ndarray:
        """``theta_zeta`` at all nodes from interior unknowns, ``(n_nodes, n)``."""
        return self.D @ self.E

    @cached_property
    def Vinv(self) -> np.ndarray:
        """Nodal values -> Chebyshev coefficients (of one segment's N + 1 values)."""
        return np.linalg.inv(_vandermonde(self.N))

    def coefficients(self, values) -> np.ndarray:
        """Chebyshev coefficients of nodal values (last axis): ``(..., N + 1)`` for one grid,
        ``(..., K, N + 1)`` per segment otherwise."""
        v = np.asarray(values)
        if not self.breaks:
            return v @ self.Vinv.T
        return v.reshape(v.shape[:-1] + (self.K, self.N + 1)) @ self.Vinv.T

    def tail(self, values: np.ndarray) -> float:
        """Resolution indicator: largest of the last three Chebyshev coefficients of ``values``
        (last axis) relative to the largest coefficient (of any segment). Near 1e-13 when
        converged."""
        c = np.abs(self.coefficients(values))
        axes = (-2, -1) if self.breaks else -1  # every segment's coefficients
        top = np.max(c, axis=axes)
        return float(np.max(np.max(c[..., -3:], axis=axes) / np.where(top > 0, top, 1.0)))

    @property
    def n(self) -> int:
        """Number of unknowns, ``K (N - 1)`` (N - 1 for one grid)."""
        return self.K * (self.N - 1)

    def full(self, theta_int: np.ndarray) -> np.ndarray:
        """Nodal values at all nodes (BCs applied) from interior unknowns (last axis)."""
        return np.asarray(theta_int) @ self.E.T

    def interp(self, values, zeta_out) -> np.ndarray:
        """Nodal values (last axis) interpolated to points in [0, 1]: barycentric on each
        segment (a point on a joint takes the segment after it)."""
        if not self.breaks:
            return interp(values, zeta_out)
        v = np.asarray(values, dtype=float)
        zo = np.atleast_1d(np.asarray(zeta_out, dtype=float))
        k = np.minimum(np.searchsorted(np.asarray(self.breaks), zo, side="right"), self.K - 1)
        out = np.empty(v.shape[:-1] + zo.shape)
        m = self.N + 1
        for j, (a, b) in enumerate(self._spans):
            sel = k == j
            if sel.any():
                out[..., sel] = interp(v[..., j * m:(j + 1) * m], (zo[sel] - a) / (b - a))
        return out if np.ndim(zeta_out) else out[..., 0]

    @property
    def _spans(self) -> list[tuple[float, float]]:
        e = self.edges
        return list(zip(e[:-1], e[1:], strict=True))

    def _blocks(self, mats) -> np.ndarray:
        out = np.zeros((self.n_nodes, self.n_nodes))
        m = self.N + 1
        for k, A in enumerate(mats):
            out[k * m:(k + 1) * m, k * m:(k + 1) * m] = A
        return out

    def __reduce__(self):
        return (BeamGrid, (self.N,) + ((self.breaks,) if self.breaks else ()))


def grid_for(beam, N: int) -> BeamGrid:
    """The grid of degree ``N`` for ``beam`` (a :class:`hmdyn.model.physics.Beam`): split at
    the joints of its magnetization (``beam.breaks``), one grid for the paper's beam."""
    return BeamGrid(int(N), tuple(getattr(beam, "breaks", ())))


def grid_of(beam, n_nodes: int) -> BeamGrid:
    """The grid of ``beam`` (as :func:`grid_for`) that has ``n_nodes`` nodal values: the grid
    a state of that width was computed on."""
    K = len(getattr(beam, "breaks", ())) + 1
    if n_nodes % K:
        raise ValueError(f"{n_nodes} nodal values do not fit {K} segments of one degree")
    return grid_for(beam, n_nodes // K - 1)
