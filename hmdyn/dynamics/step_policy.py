"""Step policy of the time integration: the BDF order cap (stability wedges), the step caps
(stability radius, slowest lightly damped mode), the ring-down schedule's thresholds, options
and stop rules (:attr:`hmdyn.dynamics.solver_options.SolverOptions.relax`)."""

from __future__ import annotations

import functools

import numpy as np

from ..model.beam_model import BeamModel

__all__ = ["auto_max_order", "auto_max_step", "stability_radius", "radius_cap", "first_mode",
           "transient_threshold", "RELAX_AMPLITUDE", "RINGDOWN_ORDER", "RADIUS_MARGIN",
           "MIN_CAP_PERIODS", "LEAD_ORDER", "LEAD_COUNT"]


# Stability wedges A(a) of BDF1..5 (Hairer & Wanner, Solving ODEs II, Sec. V.2): an
# eigenvalue of the Jacobian is safe for order q when its angle to the negative real axis is
# below a_q, i.e. when its damping ratio zeta = -Re(lambda)/|lambda| exceeds cos(a_q).
_BDF_WEDGE_DEG = {1: 90.0, 2: 90.0, 3: 86.03, 4: 73.35, 5: 51.84}
# Margin on cos(a_q): the damping ratios move as the beam deforms along a run.
_ORDER_MARGIN = 1.5


def _spectrum(model: BeamModel, y, P: float, alpha: float) -> np.ndarray:
    """Eigenvalues of the first-order Jacobian at state y (both automatic limits read them)."""
    return np.linalg.eigvals(model.rhs_jacobian(np.asarray(y, dtype=float), P, alpha))


def auto_max_order(model: BeamModel, y, P: float, alpha: float, lam=None) -> int:
    """Highest BDF order whose stability wedge holds every decaying mode at state y.

    The eigenvalues ``lambda`` of the first-order Jacobian (:meth:`BeamModel.rhs_jacobian`)
    give damping ratios ``zeta = -Re(lambda)/|lambda|``; order q is allowed when
    ``min zeta >= 1.5 cos(a_q)`` with the BDF wedge angles ``a_3 = 86.03``, ``a_4 = 73.35``,
    ``a_5 = 51.84`` deg. Orders 1-2 are A-stable and always allowed. Growing modes
    (``Re lambda > 0``) are physics, not a solver matter, and are left out. ``lam``: the
    eigenvalues when already computed.
    """
    lam = _spectrum(model, y, P, alpha) if lam is None else lam
    mag = np.abs(lam)
    keep = (lam.real <= 0) & (mag > 0)
    if not np.any(keep):
        return 5
    zmin = float(np.min(-lam.real[keep] / mag[keep]))
    order = 2
    for q in (3, 4, 5):
        if zmin >= _ORDER_MARGIN * np.cos(np.deg2rad(_BDF_WEDGE_DEG[q])):
            order = q
    return order


def _bdf_rho(q: int) -> np.ndarray:
    """Coefficients (highest power first) of rho(x) of BDF-q, ``sum_j nabla^j y_{n+1} / j =
    h f_{n+1}`` (sigma = x^q; Hairer & Wanner II, Sec. III.1)."""
    from math import comb

    rho = np.zeros(q + 1)
    for j in range(1, q + 1):
        for k in range(j + 1):
            rho[k] += (-1) ** k * comb(j, k) / j
    return rho


def stability_radius(q: int, phi_deg: float, r_max: float = 20.0, n: int = 4000) -> float:
    """Largest r (to r_max / n) such that BDF-q is stable, every root of ``rho(x) - z x^q`` in
    the unit disk, at each ``z = s e^{i (pi - phi)}``, 0 < s < r, on the ray at angle phi from
    the negative real axis; inf when the whole ray up to r_max is stable (inside the wedge).

    The roots come from batches of companion-matrix eigenvalues, in order along the ray, up to
    the batch holding the first unstable point (the radii the step caps use lie at a tenth to a
    third of r_max = 5: a few batches, not all n points; each point's eigenvalues are those of
    one batch of all n, so the radius is the same).
    """
    rho = _bdf_rho(q).astype(complex)
    r = np.linspace(r_max / n, r_max, n)
    lead = rho[0] - r * np.exp(1j * np.deg2rad(180.0 - phi_deg))  # coefficient of x^q
    C = np.zeros((n, q, q), complex)
    C[:, 0, :] = -rho[1:][None, :] / lead[:, None]
    C[:, np.arange(1, q), np.arange(q - 1)] = 1.0
    for k0 in range(0, n, _RADIUS_BATCH):
        bad = np.max(np.abs(np.linalg.eigvals(C[k0:k0 + _RADIUS_BATCH])), axis=1) > 1.0 + 1e-12
        if np.any(bad):
            return float(r[k0 + np.argmax(bad)] - r_max / n)
    return float("inf")


#: points along the ray per batch of :func:`stability_radius`
_RADIUS_BATCH = 50


_RADIUS_MAX = 5.0


@functools.lru_cache(maxsize=4096)
def _radius_at(q: int, phi_deg: float) -> float:
    return stability_radius(q, phi_deg, r_max=_RADIUS_MAX, n=1000)


def radius_cap(lam, q: int, margin: float = 0.8) -> float:
    """Step cap keeping ``h lambda`` of each decaying mode outside BDF-q's wedge inside its
    stability region: ``min margin * r_q(phi) / |lambda|`` over the modes whose angle
    ``phi = acos(zeta)`` from the negative real axis exceeds the wedge angle a_q
    (:func:`stability_radius`, at most 5); 0 (no cap) when every decaying mode is inside.
    A mode inside the wedge is stable at any step (A(a_q)-stability)."""
    lam = np.asarray(lam)
    mag = np.abs(lam)
    keep = (lam.real < 0) & (mag > 0)
    phi = np.degrees(np.arccos(np.clip(-lam.real[keep] / mag[keep], -1, 1)))
    out = phi > _BDF_WEDGE_DEG[q]
    if not np.any(out):
        return 0.0
    # the radius shrinks towards the imaginary axis: rounding phi up to 0.05 deg is on the safe
    # side and lets one solve serve a stage's many nearby modes
    caps = [margin * min(_radius_at(q, float(np.ceil(f * 20.0) / 20.0)), _RADIUS_MAX) / m
            for f, m in zip(phi[out], mag[keep][out], strict=True)]
    return float(min(caps))


#: modes with a damping ratio below this count as lightly damped for the step cap
_LIGHT_DAMPING = 0.5


def auto_max_step(model: BeamModel, y, P: float, alpha: float, lam=None) -> float:
    """One period ``2 pi / |Im lambda|`` of the slowest lightly damped mode at state y (damping
    ratio below 0.5, smallest ``|lambda|``); 0 (unbounded) for the overdamped level or when
    every mode is heavily damped.

    A barely underdamped stiff mode (``lambda = -197 +- 0.3i``) has a long "period" but no
    oscillation worth resolving: it must not set the cap.

    Why one period and not more (measured): the cap costs the flagship about 660 of its
    steps in its holds and ramp, and 1.5 periods save a third of them at the same accuracy, but
    then the error of the slow passage through a fold is set by the cap rather than the
    tolerance, and the a-posteriori estimate (a rerun at rtol / 10) no longer sees it (near-fold
    ramp of tests/test_dynamics.py, N = 12, rtol 1e-6: onset estimate 0.25 of its true error,
    0.81 at one period); 2 periods make IDA's error spiky on the flagship.
    ``lam`` as in :func:`auto_max_order`.
    """
    if not model.second_order:
        return 0.0
    lam = _spectrum(model, y, P, alpha) if lam is None else lam
    mag = np.abs(lam)
    light = (np.abs(lam.imag) > 1e-9 * np.maximum(mag, 1.0)) & (
        -lam.real < _LIGHT_DAMPING * mag)
    if not np.any(light):
        return 0.0
    k = int(np.argmin(np.where(light, mag, np.inf)))
    return float(2.0 * np.pi / abs(lam.imag[k]))


#: a transient (SolverOptions.relax) starts where the kinetic energy exceeds that of first-mode
#: motion of amplitude RELAX_AMPLITUDE rad, T_on = (A omega_1)^2 / 2 (mass-normalised): far
#: above a quasi-static drift (T ~ 1e-8..1e-5 on the main job), far below a snap (T ~ 5)
RELAX_AMPLITUDE = 1e-2


def first_mode(lam) -> float:
    """``|lambda|`` of the slowest oscillatory mode of a spectrum (nan when none oscillates)."""
    lam = np.asarray(lam)
    osc = np.abs(lam.imag) > 1e-9 * np.maximum(np.abs(lam), 1.0)
    return float(np.min(np.abs(lam[osc]))) if np.any(osc) else float("nan")


def transient_threshold(lam) -> float:
    """``T_on = (RELAX_AMPLITUDE omega_1)^2 / 2`` for the spectrum ``lam`` (inf: no transient)."""
    w1 = first_mode(lam)
    return 0.5 * (RELAX_AMPLITUDE * w1) ** 2 if np.isfinite(w1) else float("inf")


class _Transient:
    """State of the tolerance schedule on one program piece (SolverOptions.relax)."""

    def __init__(self, model: BeamModel, lam, relax: float):
        self.model = model
        self.T_on = transient_threshold(lam)
        w1 = first_mode(lam)
        self.window = 2.0 * (2.0 * np.pi / w1) if np.isfinite(w1) else 1.0
        self.relax = float(relax)
        self.relaxed = 0.0  # tau spent relaxed
        # T of one state (BeamModel.kinetic_of_state), read at every step by the root functions
        self.kinetic = model.kinetic_of_state_fn()


def _relaxed_options(sun_opts: dict, relax: float) -> dict:
    return dict(sun_opts, rtol=min(sun_opts["rtol"] * relax, 1e-2),
                atol=sun_opts["atol"] * relax)


#: BDF order of the transient's single-step stages (SolverOptions.relax): the fast motion and
#: its ringing limit the step by accuracy there (steps ~0.003-0.03 tau on the main job), below
#: the cap :func:`radius_cap` puts on BDF 5 (0.13 tau for its first mode), so the higher order
#: is free of the instability near the imaginary axis and takes fewer steps (main job, CVODE,
#: N = 16, rtol 1e-8, relax 1000: 1777 steps from the onset to the end of the schedule at the
#: base order 3, 1111 at BDF 5, without the lead-in; benchmarks/bench_snap.py)
RINGDOWN_ORDER = 5
#: safety factor on the stability radius (the spectrum moves during a stage)
RADIUS_MARGIN = 0.8


#: a higher order is used only where its stability cap is at least this fraction of the first
#: mode's period: with no Kelvin-Voigt damping the stiff modes sit near the imaginary axis and
#: cap BDF 4-5 at ~1e-4 tau (viscous damping only, main job: 84613 steps instead of 12722)
MIN_CAP_PERIODS = 0.01


def _ringdown_options(model, piece, sun_opts: dict, t: float, y,
                      order: int = RINGDOWN_ORDER) -> tuple[dict, float]:
    """Solver options for a ring-down stage: the highest BDF order up to ``order`` whose step
    cap (:func:`radius_cap` for the spectrum at ``(t, y)``, and the piece's own cap when
    smaller) is none or at least :data:`MIN_CAP_PERIODS` first-mode periods; ``(options, radius
    cap)``; the base options and 0 when no higher order qualifies."""
    lam = _spectrum(model, y, *piece.field(t))
    w1 = first_mode(lam)
    h_min = MIN_CAP_PERIODS * 2.0 * np.pi / w1 if np.isfinite(w1) else 0.0
    old = sun_opts["max_step"]
    for q in range(order, sun_opts["max_order"], -1):
        cap = radius_cap(lam, q, RADIUS_MARGIN)
        if cap == 0 or cap >= h_min:
            ms = old if cap == 0 else (cap if old == 0 else min(old, cap))
            return dict(sun_opts, max_order=q, max_step=ms), cap
    return sun_opts, 0.0


#: BDF order of the lead-in, the single steps that start each program piece and follow a
#: transient's schedule (SolverOptions.relax): the ringing a jump in the field's rate (or the
#: snap) leaves limits the step by accuracy there. Order 4, not 5: on the main job the modes
#: outside BDF 5's wedge include the third (|lambda| = 48, zeta = 0.39), which caps BDF 5 at
#: 0.019 tau, while BDF 4's cap is set by the second (0.053 tau); measured on the main job,
#: CVODE N = 16, rtol 1e-8, relax 1000, before holds at rest: 3565 steps with the lead-in at
#: order 4, 3923 at 5, 3998 without a lead-in (benchmarks/bench_snap.py)
LEAD_ORDER = 4
#: the lead-in ends after this many consecutive steps at its stability cap: the ringing no
#: longer limits the step, and the wedge-safe base order takes over without the cap (20
#: instead: 3571 steps; 50: 3581)
LEAD_COUNT = 5


class _CapBinds:
    """Stop rule of the lead-in: the last ``count`` steps all reached the stability cap (the
    ringing no longer limits the step), or the kinetic energy reached ``T_on``."""

    def __init__(self, t0: float, cap: float, T_on: float, count: int):
        self.t, self.cap, self.T_on, self.count, self.n = t0, cap, T_on, count, 0

    def __call__(self, t: float, T: float) -> bool:
        h, self.t = t - self.t, t
        self.n = self.n + 1 if h >= 0.999 * self.cap else 0
        return T >= self.T_on or self.n >= self.count


class _PeakPassed:
    """Stop rule: the kinetic energy has passed its peak (it fell below its largest value)."""

    def __init__(self, T0: float):
        self.peak = float(T0)

    def __call__(self, t: float, T: float) -> bool:
        if T < self.peak:
            return True
        self.peak = T
        return False


class _RungDown:
    """Stop rule: the kinetic energy swings by less than ``until`` times the transient's peak
    over the last ``window`` tau (the ringing's share of T: a quasi-static drift keeps a steady
    T of its own)."""

    def __init__(self, t0: float, peak: float, window: float, until: float):
        self.t0, self.peak, self.window, self.until = t0, peak, window, until
        self.t, self.T = [t0], [peak]

    def __call__(self, t: float, T: float) -> bool:
        self.t.append(t)
        self.T.append(T)
        if t - self.t0 <= self.window:
            return False
        k = int(np.searchsorted(self.t, t - self.window))
        return float(np.ptp(self.T[k:])) < self.until * self.peak
