"""The semi-discrete beam of Eq. 16b: state layout, mass operator, forces, residual, Jacobians."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import lapack

from .cheb import BeamGrid
from .collocation import Collocation, eq18b, eq18b_jacobian, nodal_magnetization
from .kernels import kinetic_inertial, residual_inertial, rhs_inertial
from .newton import ContinuationError, newton
from .physics import (  # the default damping lives with the physics (a light module)
    DEFAULT_C_VISC,
    DEFAULT_ETA,
    Beam,
    energy_density,
    torque,
    torque_dtheta,
)

__all__ = ["INERTIA_LEVELS", "DEFAULT_N", "DEFAULT_C_VISC", "DEFAULT_ETA", "BeamModel",
           "damped_eigenvalues"]

#: Allowed values of :attr:`BeamModel.inertia`.
INERTIA_LEVELS = ("full", "translational", "none")

#: Default Chebyshev degree: tip-angle history of the flagship ramp (L/h = 20.5, P* = 0.004,
#: 180 -> 110 deg) within 7e-6 rad of N = 40 (N = 14: 2.5e-4, N = 12: 5e-3).
DEFAULT_N = 16


def _into(r: np.ndarray, out):
    """``r``, or ``r`` copied into ``out`` when given (the solver callbacks pass their buffer)."""
    if out is None:
        return r
    out[:] = r
    return out


@dataclass(frozen=True)
class BeamModel:
    r"""Chebyshev collocation of Eq. 16b at the interior nodes; every method is a pure function.

    Parameters
    ----------
    beam : Beam
        Slenderness S, the extensibility switch (Eqs. 15, 16a, 18) and the magnetization.
    grid : BeamGrid
        Chebyshev grid; the unknowns are theta at its ``n`` interior nodes (``N - 1``, or
        ``N - 1`` per segment of a programmed magnetization: :func:`hmdyn.model.cheb.grid_for`).
    inertia : {"full", "translational", "none"}
        ``"full"``: rotary ``1/S`` plus translational inertia (Eq. 16b as written).
        ``"translational"``: drop the rotary term ``(1/S) theta_tautau`` (classical
        Euler-Bernoulli). ``"none"``: overdamped gradient flow
        ``(c - eta d^2/dzeta^2) theta_tau = theta_zetazeta + torque`` (needs damping).
    c_visc : float
        Viscous damping ``+ c theta_tau`` on the left of Eq. 16b (not in the paper). For a mode
        phi of frequency omega its damping ratio is ``c <phi, phi> / (2 omega <phi, M phi>)``,
        about ``0.43 c`` for the first mode of the flagship state.
    eta : float
        Kelvin-Voigt damping ``- eta theta_zetazetatau`` on the left of Eq. 16b (not in the
        paper); damping ratio about ``eta omega / 2``, so it damps the high modes strongly.
        The equilibria do not depend on either damping.

    Notes
    -----
    State ``y = [theta, omega]`` (length ``2n``) with ``omega = theta_tau`` for the inertial
    levels, ``y = theta`` (length ``n``) for ``inertia="none"``. Full nodal values are
    ``E @ theta`` (:attr:`BeamGrid.E`), which builds in ``theta(0) = 0`` and
    ``theta_zeta(1) = 0``. Collocating Eq. 16b at the interior nodes ``i`` gives

    .. math::

        M(\theta)\,\ddot\theta = F(\theta, \omega),\qquad
        M_{ij} = \tfrac{1}{S}\delta_{ij} - \sum_k K_{ik}\cos(\theta_i - \theta_k) E_{kj},

        F_i = (D_2E\,\theta)_i + \mathrm{torque}(\theta_i)
              + \sum_k K_{ik}\sin(\theta_i - \theta_k)\,\omega_k^2
              - c\,\omega_i + \eta\,(D_2E\,\omega)_i,

    with ``K = J1 @ J0`` the nested integral ``int_1^zeta int_0^zeta`` of Eq. 16b and ``k``
    running over all nodes. The ``cos(theta_i - theta_k)`` and
    ``sin(theta_i - theta_k)`` kernels are the paper's ``cos theta K[cos theta .] +
    sin theta K[sin theta .]`` and ``-cos theta K[sin theta .] + sin theta K[cos theta .]``
    combined by the angle-difference identities, which halves the work in the hot path.

    Collocation makes ``M`` symmetric in the Clenshaw-Curtis inner product only to spectral
    accuracy on smooth fields (not exactly, as a matrix), and conserves ``T + U*`` without
    damping to the same accuracy. An arbitrary shape at rest is in general not compatible with
    the free end (Eq. 16b gives it an acceleration with ``a_zeta(1) != 0`` while
    ``theta_zeta(1) = 0`` is imposed), so quantities of such a state converge only like
    ``N^-4``; runs that start from an equilibrium (:meth:`equilibrium`) or a small modal
    perturbation of one converge spectrally.

    The dataclass is frozen and picklable; the constant matrices are cached on first use and
    dropped when pickling. The solver-form methods take ``y`` as a float ndarray.

    References
    ----------
    Eq. numbers refer to the hmdyn seed paper, "On bifurcation behavior of hard magnetic soft
    cantilevers" (restated in docs/physics.md).
    """

    beam: Beam
    grid: BeamGrid
    inertia: str = "full"
    c_visc: float = DEFAULT_C_VISC
    eta: float = DEFAULT_ETA

    def __post_init__(self):
        if self.inertia not in INERTIA_LEVELS:
            close = difflib.get_close_matches(str(self.inertia), INERTIA_LEVELS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"inertia must be one of {INERTIA_LEVELS}, got {self.inertia!r}{hint}")
        for name in ("c_visc", "eta"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.inertia == "none" and not (self.c_visc > 0 or self.eta > 0):
            raise ValueError(
                "inertia='none' is the overdamped gradient flow c theta_tau = force; it needs "
                f"c_visc > 0 (or eta > 0), got c_visc={self.c_visc!r}, eta={self.eta!r}"
            )
        nodal_magnetization(self.beam, self.grid)  # refuses a grid not split at the joints

    @classmethod
    def create(
        cls,
        S: float,
        N: int = DEFAULT_N,
        *,
        extensible: bool = True,
        inertia: str = "full",
        c_visc: float = DEFAULT_C_VISC,
        eta: float = DEFAULT_ETA,
    ) -> BeamModel:
        """Model from the slenderness S (Eq. 15) and the Chebyshev degree N."""
        return cls(Beam(S, extensible), BeamGrid(N), inertia, c_visc, eta)

    def __reduce__(self):
        # Rebuild from the fields only: the cached matrices are cheap and need not be pickled.
        return (BeamModel, (self.beam, self.grid, self.inertia, self.c_visc, self.eta))

    # ------------------------------------------------------------------ layout
    @property
    def n(self) -> int:
        """Number of theta unknowns (interior nodes), ``N - 1`` (per segment)."""
        return self.grid.n

    @property
    def second_order(self) -> bool:
        """True when the state carries omega (inertial levels)."""
        return self.inertia != "none"

    @property
    def n_states(self) -> int:
        """Length of the state vector ``y``."""
        return 2 * self.n if self.second_order else self.n

    def split(self, y):
        """``(theta, omega)`` views of a state (last axis); omega is None for ``"none"``."""
        y = np.asarray(y)
        n = self.n
        return (y[..., :n], y[..., n:]) if self.second_order else (y, None)

    def pack(self, theta, omega=None) -> np.ndarray:
        """State vector from theta (and omega, default zero) at the interior nodes."""
        theta = np.asarray(theta, dtype=float)
        if theta.shape[-1] != self.n:
            raise ValueError(f"theta must have {self.n} interior values, got {theta.shape[-1]}")
        if not self.second_order:
            return theta.copy()
        omega = np.zeros_like(theta) if omega is None else np.asarray(omega, dtype=float)
        return np.concatenate([theta, omega], axis=-1)

    # ------------------------------------------------------- cached constants
    @cached_property
    def _E(self) -> np.ndarray:
        return np.ascontiguousarray(self.grid.E)

    @cached_property
    def _ET(self) -> np.ndarray:
        return np.ascontiguousarray(self.grid.E.T)

    @cached_property
    def _negE(self) -> np.ndarray:
        return -self._E

    @cached_property
    def _D2E(self) -> np.ndarray:
        return np.ascontiguousarray(self.grid.D2E)

    @cached_property
    def _KR(self) -> np.ndarray:
        """Interior rows of ``K = J1 @ J0`` (the nested integrals of Eq. 16b), (n, n_nodes)."""
        return np.ascontiguousarray((self.grid.J1 @ self.grid.J0)[self.grid.inner])

    @cached_property
    def _mag(self):
        """The magnetization's ``(mc, ms)`` at the unknowns; None for the paper's beam."""
        return nodal_magnetization(self.beam, self.grid, interior=True)

    @cached_property
    def _mag_full(self):
        """The same at every node."""
        return nodal_magnetization(self.beam, self.grid)

    @cached_property
    def _kernel_args(self) -> tuple:
        """``(inner, mc, ms)`` of the compiled kernels (empty mc, ms: the paper's couple)."""
        inner = np.arange(self.grid.n_nodes)[self.grid.inner].astype(np.int64)
        mc, ms = self._mag if self._mag is not None else (np.empty(0), np.empty(0))
        return inner, np.ascontiguousarray(mc, float), np.ascontiguousarray(ms, float)

    @cached_property
    def _rotary(self) -> float:
        # Rotary inertia 1/S of Eq. 16b; zero when the level drops it.
        return 1.0 / self.beam.S if self.inertia == "full" else 0.0

    @cached_property
    def _rotI(self) -> np.ndarray:
        return self._rotary * np.eye(self.n)

    @cached_property
    def _eye(self) -> np.ndarray:
        return np.eye(self.n)

    @cached_property
    def _diag(self) -> slice:
        # flat-index slice of the diagonal of an (n, n) array: cheaper than fancy indexing
        return slice(None, None, self.n + 1)

    @cached_property
    def damping_matrix(self) -> np.ndarray:
        """``C = c I - eta D2E``: the damping terms of Eq. 16b moved to the left, (n, n)."""
        return self.c_visc * self._eye - self.eta * self._D2E

    @cached_property
    def _linear(self) -> np.ndarray:
        """``[D2E, -C]``: the parts of F linear in ``y = [theta, omega]``, (n, 2n)."""
        return np.hstack([self._D2E, -self.damping_matrix])

    @cached_property
    def _Cinv(self) -> np.ndarray:
        # Overdamped level: C is constant, so its inverse is computed once.
        return np.linalg.inv(self.damping_matrix)

    def _nodal(self, y):
        """theta and omega at all nodes from a state (one matmul for both)."""
        X = y.reshape(2, self.n) @ self._ET
        return X[0], X[1]

    def _kernel(self, theta_full):
        """``Z_ik = K_ik exp(i (theta_i - theta_k))``, (n, N + 1), complex.

        ``Re Z = K cos(theta_i - theta_k)`` is the kernel of the mass operator and
        ``Im Z = K sin(theta_i - theta_k)`` that of the centripetal term (Eq. 16b): one complex
        outer product gives both.
        """
        e = np.exp(1j * theta_full)
        Z = np.multiply.outer(e[self.grid.inner], e.conj())
        Z *= self._KR
        return Z

    def _mass_from(self, Z):
        M = Z.real @ self._negE
        M += self._rotI
        return M

    def _force_from(self, y, omega_full, Z, P, alpha):
        # Eq. 16b: theta_zetazeta - C omega + torque + K sin(theta_i - theta_k) omega_k^2
        F = self._linear @ y + Z.imag @ (omega_full * omega_full)
        F += torque(y[: self.n], P, alpha, self.beam, self._mag)
        return F

    def _jacobian_blocks(self, y, omega_full, a, Z, P, alpha):
        """``A = d(F - M a)/d theta`` at fixed a and ``B = dF/d omega``, each (n, n).

        With ``w = omega^2`` at the nodes: ``dF/dtheta = D2E + diag(torque_theta + KC w)
        - (KC w) E`` and ``d(M a)/dtheta = diag(KS a) - (KS a) E`` (``KC``, ``KS`` = Re, Im of
        the kernel); both combine into ``Re(Z (w + i a))``. ``B = 2 (KS omega) E - C``.
        """
        n = self.n
        af = self._E @ a
        R = np.empty((2 * n, Z.shape[1]))
        Q = Z * (omega_full * omega_full + 1j * af)
        R[:n] = Q.real
        np.multiply(Z.imag, 2.0 * omega_full, out=R[n:])
        RE = R @ self._negE
        A = RE[:n]
        A += self._D2E
        A.flat[self._diag] += (torque_dtheta(y[:n], P, alpha, self.beam, self._mag)
                               + R[:n].sum(axis=1))
        B = RE[n:]
        B *= -1.0
        B -= self.damping_matrix
        return A, B

    def _state(self, theta, omega):
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.n,):
            raise ValueError(f"theta must have shape ({self.n},), got {theta.shape}")
        omega = np.zeros(self.n) if omega is None else np.asarray(omega, dtype=float)
        return np.concatenate((theta, omega))

    # ------------------------------------------------------------ the physics
    def full(self, theta) -> np.ndarray:
        """Nodal values at all nodes from interior values (last axis), BCs applied."""
        return np.asarray(theta) @ self._ET

    def static_force(self, theta, P: float, alpha: float) -> np.ndarray:
        """Elastic plus magnetic moment at the interior nodes: the left side of Eq. 18b.

        ``theta_zetazeta + P sin(alpha - theta) + P^2/(2S) sin(2 alpha - 2 theta)``; its zeros
        are the discrete equilibria.
        """
        return eq18b(self._D2E, np.asarray(theta, dtype=float), P, alpha, self.beam, self._mag)

    def static_jacobian(self, theta, P: float, alpha: float) -> np.ndarray:
        """d static_force / d theta, (n, n): ``D2E + diag(torque_theta)`` (minus Eq. 18b's H)."""
        return eq18b_jacobian(self._D2E, np.asarray(theta, dtype=float), P, alpha, self.beam,
                              self._mag)

    def equilibrium(
        self, theta_guess, P: float, alpha: float, *, tol: float = 1e-12, maxiter: int = 50
    ) -> np.ndarray:
        """Newton solve of ``static_force = 0`` (the discrete Eq. 18b) from a guess.

        Returns the interior theta of the equilibrium of *this* discretization (the right
        initial state for a run that should stay put). It is the statics' Newton
        (:func:`hmdyn.statics.continuation.newton` on :class:`hmdyn.model.collocation.Collocation`,
        the same Eq. 18b on the same grid). Raises RuntimeError without convergence.
        """
        system = Collocation(self.beam, self.grid, alpha=alpha, param="P")
        try:
            return newton(system, theta_guess, P, tol=tol, maxiter=maxiter)
        except ContinuationError:
            raise ContinuationError(
                f"Newton on the discrete Eq. 18b did not converge in {maxiter} iterations "
                f"(P = {P:g}, alpha = {np.rad2deg(alpha):g} deg); try a better guess"
            ) from None

    def mass(self, theta) -> np.ndarray:
        """Mass operator ``M(theta)`` of Eq. 16b at the interior nodes, (n, n).

        ``M a = (1/S) a - cos(theta) K[cos(theta) a] - sin(theta) K[sin(theta) a]``, with the
        rotary ``1/S`` dropped for ``inertia="translational"``. Zero for ``"none"``.
        """
        if not self.second_order:
            return np.zeros((self.n, self.n))
        return self._mass_from(self._kernel(self.full(np.asarray(theta, dtype=float))))

    def force(self, theta, omega, P: float, alpha: float) -> np.ndarray:
        """Right side F of ``M theta_tautau = F`` (Eq. 16b), at the interior nodes.

        ``F = theta_zetazeta + torque + K sin(theta_i - theta_k) omega_k^2 - c omega
        + eta theta_zetazetatau``; the ``omega^2`` term is the centripetal part of the
        translational inertia of Eq. 16b. For ``"none"`` (no inertia) it is
        ``static_force - C omega``, zero on the gradient flow.
        """
        y = self._state(theta, omega)
        thf, omf = self._nodal(y)
        if not self.second_order:
            omf = np.zeros_like(omf)
        return self._force_from(y, omf, self._kernel(thf), P, alpha)

    def force_jacobian(self, theta, omega, P: float, alpha: float):
        """``(dF/dtheta, dF/domega)`` of :meth:`force`, each (n, n)."""
        y = self._state(theta, omega)
        thf, omf = self._nodal(y)
        if not self.second_order:
            omf = np.zeros_like(omf)
        return self._jacobian_blocks(y, omf, np.zeros(self.n), self._kernel(thf), P, alpha)

    # --------------------------------------------------------- solver forms
    def rhs(self, y, P: float, alpha: float, out=None) -> np.ndarray:
        """First-order form for CVODE: ``y' = [omega, M^{-1} F]`` (``C^{-1} F_static`` if "none").

        Parameters
        ----------
        y : ndarray, shape (n_states,)
        P, alpha : float
            Field magnitude (Eq. 15) and angle in radians at this instant.
        out : ndarray, shape (n_states,), optional
            Written in place and returned (saves an allocation in the solver callback).
        """
        if not self.second_order:
            return _into(self._Cinv @ self.static_force(y, P, alpha), out)
        # The hot path of CVODE: a compiled kernel (hmdyn.model.kernels; its numpy definition is
        # mass() and force(), which the tests hold it to).
        out = np.empty(2 * self.n) if out is None else out
        return rhs_inertial(y, P, alpha, self._ET, self._KR, self._linear, self._rotary,
                            self.beam.kappa, *self._kernel_args, out)

    def rhs_into(self):
        """``f(y, P, alpha, out)``: :meth:`rhs` into ``out``, for the solver's callback, with
        the compiled kernel's constant arguments bound once (the same call, without 1-2 us of
        lookups per right-hand side)."""
        if not self.second_order:
            return self.rhs
        ET, KR, LIN, rot, kap = self._ET, self._KR, self._linear, self._rotary, self.beam.kappa
        inner, mc, ms = self._kernel_args

        def f(y, P, alpha, out):
            return rhs_inertial(y, P, alpha, ET, KR, LIN, rot, kap, inner, mc, ms, out)

        return f

    def rhs_jacobian(self, y, P: float, alpha: float, yp=None) -> np.ndarray:
        """``d rhs / d y``, (n_states, n_states).

        The acceleration rows are ``M^{-1} [dF/dtheta - d(M a)/dtheta, dF/domega]`` with
        ``a = M^{-1} F``: the second term is the derivative of ``M^{-1}``. ``yp`` (the current
        rhs, which CVODE hands to its Jacobian callback) saves one solve when given.
        """
        if not self.second_order:
            return self._Cinv @ self.static_jacobian(y, P, alpha)
        n = self.n
        thf, omf = self._nodal(y)
        Z = self._kernel(thf)
        M = self._mass_from(Z)
        if yp is None:
            F = self._force_from(y, omf, Z, P, alpha)
            a = lapack.dgesv(M.copy(), F, overwrite_a=1, overwrite_b=1)[2]
        else:
            a = yp[n:]
        A, B = self._jacobian_blocks(y, omf, a, Z, P, alpha)
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = self._eye
        J[n:] = lapack.dgesv(M, np.hstack((A, B)), overwrite_a=1, overwrite_b=1)[2]
        return J

    def residual(self, y, yp, P: float, alpha: float, out=None) -> np.ndarray:
        """Implicit form for IDA, mass kept on the left.

        ``[yp_theta - omega, M(theta) yp_omega - F(theta, omega)]`` for the inertial levels,
        ``C yp - F_static`` for ``"none"``. ``out`` as in :meth:`rhs`.
        """
        if not self.second_order:
            return _into(self.damping_matrix @ yp - self.static_force(y, P, alpha), out)
        # The hot path of IDA: a compiled kernel, M a applied without forming M.
        out = np.empty(2 * self.n) if out is None else out
        return residual_inertial(y, yp, P, alpha, self._ET, self._KR, self._linear, self._rotary,
                                 self.beam.kappa, *self._kernel_args, out)

    def residual_jacobian(self, y, yp, P: float, alpha: float, cj: float) -> np.ndarray:
        """IDA iteration matrix ``d res/d y + cj d res/d yp``, (n_states, n_states)."""
        if not self.second_order:
            return cj * self.damping_matrix - self.static_jacobian(y, P, alpha)
        n = self.n
        thf, omf = self._nodal(y)
        Z = self._kernel(thf)
        A, B = self._jacobian_blocks(y, omf, yp[n:], Z, P, alpha)
        J = np.empty((2 * n, 2 * n))
        J[:n, :n] = cj * self._eye
        J[:n, n:] = -self._eye
        J[n:, :n] = -A
        M = self._mass_from(Z)
        M *= cj
        M -= B
        J[n:, n:] = M
        return J

    def consistent_yp(self, y, P: float, alpha: float) -> np.ndarray:
        """``yp0`` that zeroes :meth:`residual` at ``y`` (solves ``M a = F``): IDA's start."""
        return self.rhs(np.asarray(y, dtype=float), P, alpha)

    # ------------------------------------------------------------- energies
    def kinetic_energy(self, theta, omega) -> np.ndarray:
        """``T = 1/2 int [(1/S) omega^2 + u_tau^2 + v_tau^2] dzeta`` (Eqs. 16b, 17), vectorised.

        ``u_tau = -int_0^zeta omega sin theta``, ``v_tau = int_0^zeta omega cos theta`` (the
        inextensible kinematics behind Eq. 16b) by the spectral ``J0``; Clenshaw-Curtis
        quadrature. The rotary term is dropped for ``"translational"``; zero for ``"none"``
        (that level has no inertia). Equals ``1/2 <omega, M omega>`` (Clenshaw-Curtis weights,
        tip row ``(1/S) omega``) to spectral accuracy: to round-off at N = 32 on smooth fields.
        """
        theta = np.asarray(theta, dtype=float)
        if not self.second_order:
            return np.zeros(theta.shape[:-1])
        thf = self.full(theta)
        omf = self.full(omega)
        J0T = self.grid.J0.T
        ut = -(omf * np.sin(thf)) @ J0T
        vt = (omf * np.cos(thf)) @ J0T
        return 0.5 * ((self._rotary * omf * omf + ut * ut + vt * vt) @ self.grid.w)

    def kinetic_of_state(self, y) -> float:
        """:meth:`kinetic_energy` of one first-order state ``y = [theta, omega]`` (interior
        nodes), compiled (``hmdyn.model.kernels.kinetic_inertial``): cheap enough for a root
        function at every solver step; 0 for ``"none"``."""
        if not self.second_order:
            return 0.0
        y = np.ascontiguousarray(y, dtype=float)
        return float(kinetic_inertial(y, self._ET, self.grid.J0, self.grid.w, self._rotary))

    def kinetic_of_state_fn(self):
        """:meth:`kinetic_of_state` with the kernel's constant arguments bound once (for the
        root functions that read it at every solver step)."""
        if not self.second_order:
            return self.kinetic_of_state
        ET, J0, w, rot = self._ET, self.grid.J0, self.grid.w, self._rotary

        def f(y) -> float:
            return float(kinetic_inertial(np.ascontiguousarray(y, dtype=float), ET, J0, w, rot))

        return f

    def potential_energy(self, theta, P: float, alpha: float) -> np.ndarray:
        """``U* = int [theta_zeta^2 / 2 + energy_density] dzeta`` (physics.md, Fig. 7), vectorised.

        ``P`` and ``alpha`` may be arrays broadcasting against the leading axes of theta.
        """
        theta = np.asarray(theta, dtype=float)
        thz = theta @ self.grid.DE.T
        P = np.asarray(P, dtype=float)[..., None]
        alpha = np.asarray(alpha, dtype=float)[..., None]
        dens = 0.5 * thz * thz + energy_density(self.full(theta), P, alpha, self.beam,
                                                self._mag_full)
        return dens @ self.grid.w

    # -------------------------------------------------------- linearization
    def linearize(self, theta, P: float, alpha: float):
        """Small-amplitude operators at an equilibrium: ``M x'' + C x' + K x = 0``.

        Returns
        -------
        M, C, K : ndarray, shape (n, n)
            ``M(theta)``, the damping ``c I - eta D2E`` and the stiffness
            ``-d static_force/d theta`` (the collocated second variation H of Eq. 18b). The
            ``omega^2`` terms of Eq. 16b are quadratic and drop out at rest.
        """
        theta = np.asarray(theta, dtype=float)
        return self.mass(theta), self.damping_matrix, -self.static_jacobian(theta, P, alpha)

    def frequencies(self, theta, P: float, alpha: float) -> np.ndarray:
        """Undamped small-amplitude angular frequencies at an equilibrium, ascending.

        ``omega^2`` are the eigenvalues of ``M^{-1} K`` (:meth:`linearize`); an unstable
        equilibrium gives negative ``omega^2``, returned as ``-sqrt(|omega^2|)``.
        """
        if not self.second_order:
            raise ValueError("inertia='none' has no oscillation frequencies")
        M, _, K = self.linearize(theta, P, alpha)
        lam = np.linalg.eigvals(np.linalg.solve(M, K))
        lam = np.sort(lam.real)
        return np.sign(lam) * np.sqrt(np.abs(lam))

    def damping_ratios(self, theta, P: float, alpha: float):
        """Natural frequencies and damping ratios of the damped linearization, by frequency.

        From the eigenvalues ``lambda`` of ``[[0, I], [-M^{-1} K, -M^{-1} C]]``:
        ``omega_n = |lambda|``, ``zeta = -Re(lambda) / |lambda|`` (one per conjugate pair;
        overdamped modes give two real roots, each reported).
        """
        if not self.second_order:
            raise ValueError("inertia='none' has no oscillation modes")
        lam = self.damped_eigenvalues(theta, P, alpha)
        lam = lam[lam.imag >= 0]
        wn = np.abs(lam)
        order = np.argsort(wn)
        return wn[order], (-lam.real / np.where(wn > 0, wn, 1.0))[order]

    def damped_eigenvalues(self, theta, P: float, alpha: float) -> np.ndarray:
        """Eigenvalues of the damped linearization at an equilibrium (:func:`damped_eigenvalues`
        of :meth:`linearize`)."""
        M, C, K = self.linearize(theta, P, alpha)
        return damped_eigenvalues(M, C, K, second_order=self.second_order)


def damped_eigenvalues(M, C, K, *, second_order: bool = True) -> np.ndarray:
    """Eigenvalues ``lambda`` of ``M x'' + C x' + K x = 0`` (``x ~ exp(lambda tau)``).

    Second order: the companion matrix ``[[0, I], [-M^{-1} K, -M^{-1} C]]``, 2n eigenvalues.
    First order (``inertia = "none"``, ``M = 0``): ``C x' + K x = 0``, the n eigenvalues of
    ``-C^{-1} K``.
    """
    if not second_order:
        return np.linalg.eigvals(-np.linalg.solve(C, K))
    n = K.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.linalg.solve(M, K)
    A[n:, n:] = -np.linalg.solve(M, C)
    return np.linalg.eigvals(A)
