"""Compiled hot-path kernels of the semi-discrete Eq. 16b (numba).

At the sizes hmdyn integrates (n = N - 1 = 7..63 unknowns) a numpy evaluation of the
right-hand side costs 60-100 us, almost all of it per-call overhead of ~15 small numpy
operations; the loops below do the same arithmetic in about 10 us, which is what makes a
flagship ramp run in a tenth of a second (benchmarks/bench_dynamics.py). The kernels are pure
functions of the state and of the model's constant matrices, which
:class:`hmdyn.model.beam_model.BeamModel` passes in; they write into ``out`` and return it.
Their numpy counterparts
(:meth:`BeamModel.mass`, :meth:`BeamModel.force`) stay the readable definition and the test
oracle (tests/test_model.py checks the two agree to round-off).

Notation (see :class:`hmdyn.model.beam_model.BeamModel`): ``ET`` is ``E.T`` (n, m), mapping
interior values to all m nodes (m = N + 1 for one grid); ``KR`` the interior rows of
``K = J1 J0`` (n, m); ``LIN = [D2E, -C]`` (n, 2n); ``rot`` the rotary inertia ``1/S`` (0 for
the translational level); ``kap`` the ``1/S`` of the ``P^2`` terms (0 when inextensible);
``inner`` the node of each unknown (``i + 1`` on one grid); ``mc``, ``ms`` a programmed
magnetization's ``m cos phi`` and ``m sin phi`` at the unknowns, empty for the paper's beam
(which then takes the paper's couple, the same arithmetic as before profiles existed).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["rhs_inertial", "residual_inertial", "kinetic_inertial", "cached"]


@njit(cache=True)
def _moments(y, P, alpha, ET, KR, LIN, kap, inner, mc, ms, A, F):
    """Fill ``A = K cos(theta_i - theta_k)`` (n, m) and ``F`` of Eq. 16b (n,).

    ``F_i = (D2E theta - C omega)_i + sum_k K_ik sin(theta_i - theta_k) omega_k^2
    + P sin(alpha - theta_i) + P^2/(2S) sin(2 alpha - 2 theta_i)`` (Eq. 16b with the body
    couple of Eq. 18b; with a profile ``P m sin(alpha - theta_i - phi_i) + P^2/(2S) mc_i^2
    sin(2 alpha - 2 theta_i)``, docs/physics.md); ``A`` is the kernel of the mass operator.
    """
    n = ET.shape[0]
    m = ET.shape[1]
    c = np.empty(m)
    s = np.empty(m)
    w = np.empty(m)
    for k in range(m):  # nodal theta and omega (boundary conditions built into E)
        th = 0.0
        om = 0.0
        for j in range(n):
            th += y[j] * ET[j, k]
            om += y[n + j] * ET[j, k]
        c[k] = np.cos(th)
        s[k] = np.sin(th)
        w[k] = om * om
    half = 0.5 * P * P * kap
    sa = np.sin(alpha)
    ca = np.cos(alpha)
    paper = mc.shape[0] == 0
    for i in range(n):
        ci = c[inner[i]]
        si = s[inner[i]]
        f = 0.0
        for k in range(m):
            kr = KR[i, k]
            A[i, k] = kr * (ci * c[k] + si * s[k])  # K cos(theta_i - theta_k)
            f += kr * (si * c[k] - ci * s[k]) * w[k]  # K sin(theta_i - theta_k) omega_k^2
        for j in range(2 * n):
            f += LIN[i, j] * y[j]
        # sin(alpha - theta) and sin(2 alpha - 2 theta) from the nodal cos/sin (Eq. 18b)
        sd = sa * ci - ca * si
        cd = ca * ci + sa * si
        if paper:
            F[i] = f + P * sd + half * 2.0 * sd * cd
        else:
            F[i] = f + P * (mc[i] * sd - ms[i] * cd) + half * 2.0 * mc[i] * mc[i] * sd * cd


@njit(cache=True)
def rhs_inertial(y, P, alpha, ET, KR, LIN, rot, kap, inner, mc, ms, out):
    """``out = [omega, M^{-1} F]``: the first-order form of Eq. 16b for CVODE."""
    n = ET.shape[0]
    m = ET.shape[1]
    A = np.empty((n, m))
    F = np.empty(n)
    _moments(y, P, alpha, ET, KR, LIN, kap, inner, mc, ms, A, F)
    M = np.empty((n, n))
    for i in range(n):  # M = (1/S) I - K cos(theta_i - theta_k) E
        for j in range(n):
            acc = 0.0
            for k in range(m):
                acc += A[i, k] * ET[j, k]
            M[i, j] = -acc
        M[i, i] += rot
    acc_ = np.linalg.solve(M, F)
    for i in range(n):
        out[i] = y[n + i]
        out[n + i] = acc_[i]
    return out


@njit(cache=True)
def residual_inertial(y, yp, P, alpha, ET, KR, LIN, rot, kap, inner, mc, ms, out):
    """``out = [yp_theta - omega, M yp_omega - F]``: the implicit form of Eq. 16b for IDA."""
    n = ET.shape[0]
    m = ET.shape[1]
    A = np.empty((n, m))
    F = np.empty(n)
    _moments(y, P, alpha, ET, KR, LIN, kap, inner, mc, ms, A, F)
    af = np.empty(m)
    for k in range(m):  # the acceleration at all nodes, E a
        acc = 0.0
        for j in range(n):
            acc += yp[n + j] * ET[j, k]
        af[k] = acc
    for i in range(n):
        acc = 0.0
        for k in range(m):
            acc += A[i, k] * af[k]
        out[i] = yp[i] - y[n + i]
        out[n + i] = rot * yp[n + i] - acc - F[i]
    return out


@njit(cache=True)
def kinetic_inertial(y, ET, J0, w, rot):
    """``T = 1/2 int [rot omega^2 + u_tau^2 + v_tau^2]`` of one state (Eqs. 16b, 17): the
    compiled :meth:`hmdyn.model.beam_model.BeamModel.kinetic_energy`, for root functions evaluated
    at every solver step."""
    n = ET.shape[0]
    m = ET.shape[1]
    c = np.empty(m)
    s = np.empty(m)
    om = np.empty(m)
    for k in range(m):
        th = 0.0
        o = 0.0
        for j in range(n):
            th += y[j] * ET[j, k]
            o += y[n + j] * ET[j, k]
        om[k] = o
        c[k] = o * np.cos(th)
        s[k] = o * np.sin(th)
    T = 0.0
    for i in range(m):
        ut = 0.0
        vt = 0.0
        for k in range(m):
            ut -= J0[i, k] * s[k]
            vt += J0[i, k] * c[k]
        T += w[i] * (rot * om[i] * om[i] + ut * ut + vt * vt)
    return 0.5 * T


def cached(names=("rhs_inertial", "residual_inertial", "kinetic_inertial")) -> bool | None:
    """Whether the kernels ``names`` are ready without compiling: compiled in this process
    already, or in numba's cache (``__pycache__``, or ``NUMBA_CACHE_DIR``) for this source and
    this CPU. False on the first run after installation (the compile takes tens of seconds, so
    the run says so before it starts); None when numba's cache cannot be read (its internals
    differ between versions: then nothing is said)."""
    try:
        for name in names:
            f = globals()[name]
            if f.signatures:  # compiled or loaded in this process
                continue
            # numba's own index: an entry per signature and target CPU, empty when the source
            # changed since it was written
            index = f._cache._cache_file._load_index()
            magic = f.targetctx.codegen().magic_tuple()
            if not any(k[1] == magic for k in index):
                return False
        return True
    except Exception:  # noqa: BLE001 - a private API of numba; unknown means: say nothing
        return None
