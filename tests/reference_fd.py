"""A second, independent discretisation of the dynamic Eq. 16b: finite differences in zeta.

Written from the equations of the paper, not from ``hmdyn.model.beam_model`` or
``hmdyn.model.kernels`` (it
imports nothing from hmdyn), so that the Chebyshev collocation and its integrators can be held
to a method that shares none of their code. Method of lines on a uniform grid
``zeta_j = j h``, ``j = 0..n``, unknowns ``theta_1..theta_n`` (``theta_0 = 0``: the clamp):

- ``theta_zetazeta`` by the three-point central difference; the free end ``theta_zeta(1) = 0``
  by a mirror ghost node ``theta_{n+1} = theta_{n-1}``;
- the nested integral ``K = int_1^zeta int_0^zeta`` of Eq. 16b by two cumulative trapezoid
  rules (the inner from the clamp, the outer from the free end);
- damping as hmdyn adds it to the left of Eq. 16b: ``+ c theta_tau - eta theta_zetazetatau``.

Eq. 16b, with ``w = theta_tautau`` and ``omega = theta_tau``, reads ``M(theta) w = F``:

    M w = w / S - cos(theta) K[cos(theta) w] - sin(theta) K[sin(theta) w]
    F   = theta_zetazeta + P sin(alpha - theta) + P^2/(2S) sin(2 alpha - 2 theta)
          - cos(theta) K[omega^2 sin(theta)] + sin(theta) K[omega^2 cos(theta)]
          - c omega + eta omega_zetazeta

Every piece is second order in ``h``; :func:`richardson` combines grids ``n`` and ``2n`` into a
fourth-order value. The first-order system ``(theta, omega)`` is integrated by scipy's
``solve_ivp`` (Radau, finite-difference Jacobian), one call per piece of the piecewise-linear
field program so that no step straddles a kink.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp


@dataclass(frozen=True)
class FDBeam:
    """The semi-discrete Eq. 16b on ``n`` uniform intervals.

    Parameters
    ----------
    S : float
        Slenderness ratio ``A L^2 / I`` (Eq. 15).
    n : int
        Number of intervals; the unknowns are theta at the ``n`` nodes right of the clamp.
    c, eta : float
        Viscous and Kelvin-Voigt damping (the paper has none).
    """

    S: float
    n: int
    c: float = 0.3
    eta: float = 0.01

    @property
    def h(self) -> float:
        return 1.0 / self.n

    @property
    def zeta(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, self.n + 1)

    def d2(self) -> np.ndarray:
        """Second difference on the unknowns, ghost node at the free end, (n, n)."""
        n, h = self.n, self.h
        D = (np.diag(np.full(n, -2.0)) + np.diag(np.ones(n - 1), 1)
             + np.diag(np.ones(n - 1), -1))
        D[-1, -2] = 2.0  # theta_{n+1} = theta_{n-1}
        return D / (h * h)

    def nested(self) -> np.ndarray:
        """``K = int_1^zeta int_0^zeta`` by cumulative trapezoids, on nodes 1..n, (n, n).

        The column of node 0 is dropped: every integrand here vanishes there
        (``theta_tautau(0) = 0``, ``omega(0) = 0``).
        """
        m, h = self.n + 1, self.h
        J0 = np.zeros((m, m))  # (J0 f)_j = int_0^{zeta_j} f
        for j in range(1, m):
            J0[j, :j + 1] = h
            J0[j, 0] = J0[j, j] = 0.5 * h
        J1 = np.zeros((m, m))  # (J1 g)_j = int_1^{zeta_j} g = -int_{zeta_j}^1 g
        for j in range(m - 1):
            J1[j, j:] = -h
            J1[j, j] = J1[j, -1] = -0.5 * h
        return (J1 @ J0)[1:, 1:]

    def torque(self, theta, P, alpha):
        """Magnetic couple of Eq. 18b with the extensibility term ``P^2/(2S)``."""
        d = alpha - theta
        return P * np.sin(d) + 0.5 * P * P / self.S * np.sin(2.0 * d)

    def static_residual(self, theta, P, alpha, D2):
        """Eq. 18b at the nodes: ``theta'' + torque``."""
        return D2 @ theta + self.torque(theta, P, alpha)

    def rhs_factory(self, alpha_of_tau, P):
        """``f(tau, y)`` of the first-order system for a field ``alpha_of_tau(tau)`` (rad)."""
        D2, K, n, S = self.d2(), self.nested(), self.n, self.S

        def f(tau, y):
            th, om = y[:n], y[n:]
            c, s = np.cos(th), np.sin(th)
            M = np.eye(n) / S - c[:, None] * K * c[None, :] - s[:, None] * K * s[None, :]
            F = (D2 @ th + self.torque(th, P, alpha_of_tau(tau))
                 - c * (K @ (om * om * s)) + s * (K @ (om * om * c))
                 - self.c * om + self.eta * (D2 @ om))
            return np.concatenate([om, np.linalg.solve(M, F)])

        return f

    def static_jacobian(self, theta, P, alpha, D2):
        """Derivative of :meth:`static_residual`: ``D2 - diag(P cos(a - theta) + P^2/S
        cos(2a - 2theta))``."""
        d = alpha - theta
        return D2 - np.diag(P * np.cos(d) + P * P / self.S * np.cos(2.0 * d))

    def equilibrium(self, guess, P, alpha, tol=1e-12, maxiter=50):
        """Newton on the discrete Eq. 18b from ``guess``."""
        D2 = self.d2()
        th = np.array(guess, dtype=float)
        for _ in range(maxiter):
            step = np.linalg.solve(self.static_jacobian(th, P, alpha, D2),
                                   -self.static_residual(th, P, alpha, D2))
            th += step
            if np.max(np.abs(step)) < tol:
                return th
        raise RuntimeError(f"FD equilibrium: Newton did not converge at alpha = {alpha} rad")

    def b3(self, P, alpha_deg, start_deg=180.0, step_deg=2.0):
        """The third branch at ``alpha_deg``: from the buckled-down beam at 180 deg (theta_L
        near -2.5 rad, the pitchfork's lower half) by natural continuation in alpha."""
        z = self.zeta[1:]
        th = self.equilibrium(-2.5 * np.sin(0.5 * np.pi * z), P, np.radians(start_deg))
        for a in np.append(np.arange(start_deg, alpha_deg, -step_deg)[1:], alpha_deg):
            th = self.equilibrium(th, P, np.radians(a))
        return th


def simulate(beam: FDBeam, program, theta0, every, rtol=1e-8, atol=1e-10, atol_omega=1e-6):
    """Integrate from rest at ``theta0`` under a piecewise-linear field ``program`` (a list of
    ``(tau, alpha_deg, pstar)`` with one P*), output every ``every``.

    ``atol_omega`` is looser than ``atol`` because the acceleration ``M^-1 F`` carries round-off
    of order ``S eps / h^2``; an error test at that floor makes the steps collapse. Radau
    (L-stable, order 5) rather than BDF: lightly damped modes sit near the imaginary axis,
    where BDF orders 3-5 are not stable.

    Returns ``(tau, alpha_deg, theta_L)`` on the output grid.
    """
    pts = np.asarray(program, dtype=float)
    if np.ptp(pts[:, 2]) != 0:
        raise ValueError("the FD reference keeps P* constant")
    P = beam.S * pts[0, 2] / 3.0  # P = S P* / 3 (Eq. 15, incompressible)
    y = np.concatenate([theta0, np.zeros(beam.n)])
    atol = np.concatenate([np.full(beam.n, atol), np.full(beam.n, atol_omega)])
    # outputs at k * every from the start (and the end), as hmdyn writes them
    t_out = pts[0, 0] + every * np.arange(int(np.floor((pts[-1, 0] - pts[0, 0]) / every)) + 1)
    if t_out[-1] < pts[-1, 0]:
        t_out = np.append(t_out, pts[-1, 0])
    taus, thetas = [t_out[:1]], [np.array([theta0[-1]])]
    for (t0, a0, _), (t1, a1, _) in zip(pts[:-1], pts[1:], strict=True):
        rate = np.radians(a1 - a0) / (t1 - t0)
        start = np.radians(a0)

        def alpha(tau, start=start, t0=t0, rate=rate):
            return start + rate * (tau - t0)

        t_eval = t_out[(t_out > t0) & (t_out <= t1)]
        sol = solve_ivp(beam.rhs_factory(alpha, P), (t0, t1), y, method="Radau",
                        t_eval=np.append(t_eval, t1) if t_eval[-1] < t1 else t_eval,
                        rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"FD reference failed on [{t0}, {t1}]: {sol.message}")
        y = sol.y[:, -1]
        keep = slice(0, t_eval.size)  # the piece's end is not an output unless on the grid
        taus.append(sol.t[keep])
        thetas.append(sol.y[beam.n - 1, keep])
    tau = np.concatenate(taus)
    return tau, np.interp(tau, pts[:, 0], pts[:, 1]), np.concatenate(thetas)


def richardson(coarse, fine):
    """Fourth-order combination of second-order values on grids ``n`` and ``2n``."""
    return (4.0 * np.asarray(fine) - np.asarray(coarse)) / 3.0


def linear_operators(beam: FDBeam, theta, P, alpha):
    """The beam linearised about the equilibrium ``theta`` of Eq. 18b at ``(P, alpha)``:
    ``M x'' + C x' + H x = g delta_alpha``, from Eq. 16b written here.

    ``H`` is the second variation of U* (the statics' stiffness, minus the Jacobian of Eq.
    18b), ``M`` the mass operator at theta (the velocity-squared terms of Eq. 16b are of second
    order and drop out), ``C = c - eta d^2/dzeta^2`` the damping, and ``g = P cos(alpha -
    theta) + P^2/S cos(2 alpha - 2 theta)`` the magnetic couple's derivative in alpha (the
    couple depends on alpha - theta only, so ``g`` is also H's potential term). Returns
    ``(M, C, H, g)``, (n, n) and (n,).
    """
    D2, K, n, S = beam.d2(), beam.nested(), beam.n, beam.S
    c, s = np.cos(theta), np.sin(theta)
    M = np.eye(n) / S - c[:, None] * K * c[None, :] - s[:, None] * K * s[None, :]
    C = beam.c * np.eye(n) - beam.eta * D2
    d = alpha - theta
    g = P * np.cos(d) + P * P / S * np.cos(2.0 * d)
    H = -D2 + np.diag(g)
    return M, C, H, g


def tip_transfer(beam: FDBeam, theta, P, alpha, omega):
    """``theta_L`` per unit ``alpha`` of a steady drive ``delta_alpha = Im(e^{i omega tau})``:
    the complex ``X_L`` of ``(H - omega^2 M + i omega C) X = g`` (:func:`linear_operators`);
    the tip's amplitude is ``|X_L|`` times the drive's, its phase against the drive
    ``arg X_L``."""
    M, C, H, g = linear_operators(beam, theta, P, alpha)
    X = np.linalg.solve(H - omega * omega * M + 1j * omega * C, g.astype(complex))
    return X[-1]


def natural_frequencies(beam: FDBeam, theta, P, alpha):
    """Undamped natural frequencies at an equilibrium: ``sqrt`` of the eigenvalues of
    ``M^{-1} H`` (:func:`linear_operators`), ascending."""
    M, _, H, _ = linear_operators(beam, theta, P, alpha)
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(M, H)).real)
    return np.sqrt(lam)
