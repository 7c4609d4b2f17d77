"""The periodic response of a run under an oscillating drive: the mean, amplitude and phase of
the tip angle theta_L at the drive's frequency over the run's last periods, and whether the
motion settled to a periodic state (the same, period after period).

Measured on the solver's interpolant (:func:`hmdyn.dynamics.integrate.sample`), not on the
output grid: :data:`SAMPLES_PER_PERIOD` uniform samples a period over whole periods, where the
discrete Fourier sum is exact for every harmonic below half that count.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["periodic_response", "harmonic", "PERIODS_FIT", "SAMPLES_PER_PERIOD",
           "PERIODIC_TOL", "HISTORY_PERIODS"]

#: the steady response is measured over the run's last (at most) this many whole periods
PERIODS_FIT = 4
#: samples per drive period (the fit is exact for harmonics below 32)
SAMPLES_PER_PERIOD = 64
#: periodic: theta_L changes from one period to the next by at most this fraction of its
#: amplitude at the drive frequency (plus ten times atol, the integration's own floor)
PERIODIC_TOL = 1e-3
#: the per-period amplitudes written to the file: the last (at most) this many periods
HISTORY_PERIODS = 64


def harmonic(x, psi) -> tuple[float, float, float]:
    """``(mean, amplitude, phase_deg)`` of ``x ~ mean + amplitude sin(psi + phase)`` from samples
    at drive phases ``psi`` spread uniformly over whole periods (discrete Fourier sum at the
    drive's frequency)."""
    x, psi = np.asarray(x, dtype=float), np.asarray(psi, dtype=float)
    c = 2.0 * np.mean(x * np.exp(-1j * psi))  # = amplitude e^{i phase} / i
    z = 1j * c
    return float(np.mean(x)), float(abs(z)), float(np.degrees(np.angle(z)))


def periodic_response(model, prog, res) -> dict | None:
    """The steady response of run ``res`` (a :class:`~hmdyn.dynamics.solver_options.
    DynamicResult`) to the oscillation of ``prog``; None without one.

    Returns a dict: ``frequency`` (cycles per unit tau), ``periods`` (whole periods after the
    envelope's rise), ``fit_periods`` (those measured), ``tau_start``, ``tau_end`` (the fit's
    window), ``mean``, ``amplitude`` (rad), ``phase_deg`` (of theta_L's fundamental against the
    drive's ``sin(psi)``: negative when the tip lags), ``drift`` (the largest change of theta_L
    from one period to the next over the last period, rad), ``periodic`` (drift within
    :data:`PERIODIC_TOL` of the amplitude), and per period (the last
    :data:`HISTORY_PERIODS`): ``period_end``, ``period_mean``, ``period_amplitude``,
    ``period_phase_deg``. With fewer than two whole periods after the rise the values are nan
    and ``periodic`` is False.
    """
    from .integrate import sample

    osc = prog.oscillation
    if osc is None:
        return None
    T, end = osc.period, float(res.tau[-1])
    steady = osc.start + osc.rise
    n = max(int(math.floor((end - steady) / T * (1 + 1e-12))), 0)
    out = {"frequency": osc.frequency, "periods": n, "fit_periods": 0, "tau_start": math.nan,
           "tau_end": end, "mean": math.nan, "amplitude": math.nan, "phase_deg": math.nan,
           "drift": math.nan, "periodic": False, "period_end": np.zeros(0),
           "period_mean": np.zeros(0), "period_amplitude": np.zeros(0),
           "period_phase_deg": np.zeros(0)}
    if n < 2:
        return out
    m = min(n, HISTORY_PERIODS)
    k = SAMPLES_PER_PERIOD
    t = end - T * (m - np.arange(m * k) / k)  # m whole periods ending at the run's end
    t = np.clip(t, float(res.tau[0]), end)
    x = sample(model, prog, res, t)["theta_L"].reshape(m, k)
    psi = osc.phase(t).reshape(m, k)
    per = np.array([harmonic(x[j], psi[j]) for j in range(m)])
    fit = min(PERIODS_FIT, m - 1)  # one period before the fit for the drift
    mean, amp, ph = harmonic(x[-fit:].ravel(), psi[-fit:].ravel())
    drift = float(np.max(np.abs(x[-1] - x[-2])))
    out.update({"fit_periods": fit, "tau_start": end - fit * T, "mean": mean, "amplitude": amp,
                "phase_deg": ph, "drift": drift,
                "periodic": bool(drift <= PERIODIC_TOL * amp + 10.0 * res.atol),
                "period_end": end - T * (m - 1 - np.arange(m)), "period_mean": per[:, 0],
                "period_amplitude": per[:, 1], "period_phase_deg": per[:, 2]})
    return out
