"""Chebyshev kernels on zeta in [0, 1]: nodes, differentiation, integration, interpolation."""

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

    Parameters
    ----------
    N : int
        Chebyshev degree (N + 1 nodes, N - 1 unknowns). At least 4.

    Notes
    -----
    Picklable and cheap to rebuild: only ``N`` is stored, the matrices are cached on first use.
    """

    N: int

    def __post_init__(self):
        if int(self.N) != self.N or self.N < 4:
            raise ValueError(f"Chebyshev N must be an integer >= 4, got {self.N!r}")

    @cached_property
    def zeta(self) -> np.ndarray:
        """All N + 1 nodes, ascending."""
        return chebpts(self.N)

    @cached_property
    def D(self) -> np.ndarray:
        return diffmat(self.N)

    @cached_property
    def D2(self) -> np.ndarray:
        return self.D @ self.D

    @cached_property
    def J0(self) -> np.ndarray:
        """``int_0^zeta``."""
        return intmat(self.N)

    @cached_property
    def J1(self) -> np.ndarray:
        """``int_1^zeta = int_0^zeta - int_0^1``."""
        return self.J0 - self.J0[-1][None, :]

    @cached_property
    def w(self) -> np.ndarray:
        """Clenshaw-Curtis weights on [0, 1]."""
        return self.J0[-1].copy()

    @cached_property
    def E(self) -> np.ndarray:
        """Extension ``(N+1, N-1)``: interior values -> all nodal values with the BCs applied.

        ``theta_0 = 0``; ``theta_N`` solves ``(D theta)_N = 0``.
        """
        N = self.N
        E = np.zeros((N + 1, N - 1))
        E[1:N, :] = np.eye(N - 1)
        E[N, :] = -self.D[N, 1:N] / self.D[N, N]
        return E

    @cached_property
    def D2E(self) -> np.ndarray:
        """``theta_zetazeta`` at interior nodes from interior unknowns, ``(N-1, N-1)``."""
        return (self.D2 @ self.E)[1:-1]

    @cached_property
    def DE(self) -> np.ndarray:
        """``theta_zeta`` at all nodes from interior unknowns, ``(N+1, N-1)``."""
        return self.D @ self.E

    @cached_property
    def Vinv(self) -> np.ndarray:
        """Nodal values -> Chebyshev coefficients."""
        return np.linalg.inv(_vandermonde(self.N))

    def tail(self, values: np.ndarray) -> float:
        """Resolution indicator: largest of the last three Chebyshev coefficients of ``values``
        (last axis) relative to the largest coefficient. Near 1e-13 when converged."""
        c = np.abs(np.asarray(values) @ self.Vinv.T)
        top = np.max(c, axis=-1)
        return float(np.max(np.max(c[..., -3:], axis=-1) / np.where(top > 0, top, 1.0)))

    @property
    def n(self) -> int:
        """Number of unknowns, N - 1."""
        return self.N - 1

    def full(self, theta_int: np.ndarray) -> np.ndarray:
        """Nodal values at all N + 1 nodes (BCs applied) from interior unknowns (last axis)."""
        return np.asarray(theta_int) @ self.E.T

    def __reduce__(self):
        return (BeamGrid, (self.N,))
