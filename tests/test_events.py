"""Event location on known functions (hmdyn.dynamics.events.crossing) and the unit conversion
of the applied field (hmdyn.model.scaling.Physical): expectations in closed form."""

import math

import numpy as np
import pytest

from hmdyn.dynamics.events import crossing
from hmdyn.model.scaling import MU0, Physical


def test_crossing_is_exact_for_a_cubic():
    """The interpolant is the cubic Hermite of x and its rate v between two outputs, so a cubic
    is found exactly: x = tau^3 crosses 2 at 2^(1/3) (measured error 0), from samples 0.5
    apart."""
    tau = np.arange(0.0, 3.01, 0.5)
    t = crossing(tau, tau**3, 3 * tau**2, 2.0, 0.0, 3.0)
    assert t == pytest.approx(2.0 ** (1 / 3), abs=1e-14)


@pytest.mark.parametrize("level, t0, want", [
    (0.5, 0.0, math.pi / 6),  # rising through 0.5
    (-0.5, 2.0, 7 * math.pi / 6),  # falling through -0.5 (the first crossing after t0 = 2)
    (0.0, 1.0, math.pi),
])
def test_crossing_of_a_sine_uses_the_rate(level, t0, want):
    """x = sin tau sampled every 0.3 with its rate cos tau: the crossing to the cubic Hermite
    interpolant's accuracy, h^4 / 384 max|d4x| = 2e-5 (measured 6.3e-6 at most). With the
    rate negated the interpolant is a different curve and misses by 4e-3 to 5e-2 (issue 21: no
    test on a known function caught that; differences of two runs cancel the bias)."""
    tau = np.arange(0.0, 6.01, 0.3)
    t = crossing(tau, np.sin(tau), np.cos(tau), level, t0, 6.0)
    assert t == pytest.approx(want, abs=2e-5)
    wrong = crossing(tau, np.sin(tau), -np.cos(tau), level, t0, 6.0)
    assert abs(wrong - want) > 1e-3  # the test can tell the rate's sign


def test_no_crossing_is_nan():
    tau = np.linspace(0.0, 1.0, 11)
    assert math.isnan(crossing(tau, tau + 1.0, np.ones_like(tau), 0.0, 0.0, 1.0))
    # a crossing outside [t0, t1] does not count
    assert math.isnan(crossing(tau, tau - 0.5, np.ones_like(tau), 0.0, 0.6, 1.0))


def test_applied_field_and_pstar_convert_with_the_shear_modulus():
    """Sec. 3: P* = |B0r| |Ba| / (G mu0), G = E / 3 (incompressible). The beam of the paper's
    Fig. 4 material: G = 101 kPa, |B0r| = 0.143 T; |Ba| = 10 mT gives P* = 0.011267 (computed
    here from the formula, mu0 = 4 pi 1e-7)."""
    G, Br, Ba = 101e3, 0.143, 0.01
    beam = Physical(L=0.0173, h=0.00084, E=3 * G, Br=Br)
    want = Br * Ba / (G * 4e-7 * math.pi)
    assert want == pytest.approx(0.0112670, rel=1e-5) and MU0 == 4e-7 * math.pi
    assert beam.pstar(Ba) == pytest.approx(want, rel=1e-14)
    assert beam.Ba_of_pstar(want) == pytest.approx(Ba, rel=1e-14)
    assert Physical(L=0.0173, h=0.00084, E=3 * G, Br=Br, Ba=Ba).pstar() == pytest.approx(
        want, rel=1e-14)


def _run(tau, theta_L, rate, alpha_deg=None, kinetic=None):
    """A stand-in for a DynamicResult with the histories snap_error and snap_windows read:
    theta_L's rate in the last column of theta_tau (the tip), garbage in the others."""
    from types import SimpleNamespace

    tt = np.full((tau.size, 4), 7.0)
    tt[:, -1] = rate
    return SimpleNamespace(tau=tau, theta_L=theta_L, theta_tau=tt, inertia="full",
                           alpha_deg=180.0 - tau if alpha_deg is None else alpha_deg,
                           kinetic=np.zeros_like(tau) if kinetic is None else kinetic)


def test_the_snap_error_is_the_angle_between_two_crossings():
    """events.snap_error under a turning field (alpha = 180 - tau deg): the difference of the
    field angles where two runs' theta_L cross halfway between their levels. Two tanh-shaped
    snaps of different steepness and onset, sampled every 0.1 tau with their exact tip rates:
    the crossings in closed form (atanh), so the expected angle is known; measured agreement
    1.2e-5 relative, held to 1e-4. With a wrong rate column (the clamp's instead of the tip's)
    each crossing is off by up to half a sample, differently for the two runs (74 % here)."""
    import math

    from hmdyn.dynamics.events import snap_error

    tau = np.arange(0.0, 20.0001, 0.1)
    a = _run(tau, np.tanh(tau - 10.3), 1 / np.cosh(tau - 10.3) ** 2)
    b = _run(tau, np.tanh(1.3 * (tau - 10.31)), 1.3 / np.cosh(1.3 * (tau - 10.31)) ** 2)
    k0, k1 = int(np.searchsorted(tau, 8.0)) - 1, tau.size - 1
    level = 0.5 * (a.theta_L[k0] + a.theta_L[k1])
    t_a, t_b = 10.3 + math.atanh(level), 10.31 + math.atanh(level) / 1.3
    measure, e = snap_error(a, b, (0.0, 20.0), {"tau": 8.0}, np.zeros(3))
    assert measure == "alpha"
    assert e == pytest.approx(math.radians(abs(t_a - t_b)), rel=1e-4)


def test_a_snap_window_ends_where_the_ringing_is_a_millionth():
    """events.snap_windows: the window of a snap ends once the kinetic-energy envelope (a
    10-tau running maximum) has decayed to WINDOW_FRACTION = 1e-12 of the peak (a ringing
    amplitude 1e-6 of the snap's). A ring-down T = H exp(-2 (tau - 10)) from a peak H = 100
    at tau = 10, no motion before: the envelope at tau is T(tau - 5), below 1e-12 H from
    tau = 15 + ln(1e12) / 2 = 28.8 on, so the window ends at the first output after it (the
    outputs are 0.1 apart); it starts WINDOW_BEFORE = 10 before the snap."""
    import math

    from hmdyn.dynamics.events import WINDOW_FRACTION, snap_windows

    tau = np.arange(0.0, 60.0001, 0.1)
    T = np.where(tau >= 10.0, 100.0 * np.exp(-2.0 * (tau - 10.0)), 0.0)
    run = _run(tau, np.zeros_like(tau), np.zeros_like(tau), kinetic=T)
    ((t0, t1),) = snap_windows(run, [{"tau": 9.5, "tau_peak": 10.0}])
    end = 15.0 + math.log(1.0 / WINDOW_FRACTION) / 2.0
    assert WINDOW_FRACTION == 1e-12 and t0 == pytest.approx(9.5 - 10.0)
    assert end < t1 <= end + 0.1 + 1e-9


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 8, 13, 31, 64, 100])
def test_running_max_is_the_maximum_over_each_window(n):
    """events.running_max (a sparse table of maxima over 2^k runs) against the definition,
    a loop over each window [tau_i - w/2, tau_i + w/2], for windows from one sample to wider
    than the run (where the table's last level is reached): exactly equal (maxima are
    exact)."""
    from hmdyn.dynamics.events import running_max

    rng = np.random.default_rng(n)
    tau = np.cumsum(rng.uniform(0.1, 1.0, n))
    x = rng.normal(size=n)
    for width in (0.05, 1.0, 3.7, 0.6 * (tau[-1] - tau[0]), 2.5 * (tau[-1] - tau[0]) + 1.0):
        want = [x[np.abs(tau - t) <= width / 2].max() for t in tau]
        np.testing.assert_array_equal(running_max(x, tau, width), want)


def test_detect_snaps_groups_the_samples_above_the_threshold():
    """events.detect_snaps on a motion whose envelope is itself (a window narrower than the
    sample spacing): each run of samples above fraction * max is one group, (first, largest,
    last), counted by hand; a group may start at any index and be one sample long."""
    from hmdyn.dynamics.events import detect_snaps

    tau = np.arange(12.0)
    T = np.array([0.0, 0.0, 0.0, 5.0, 7.0, 5.0, 0.0, 0.0, 0.0, 0.0, 9.0, 0.0])
    assert detect_snaps(tau, T, fraction=0.1, window=0.5) == [(3, 4, 5), (10, 10, 10)]
    # a 3-tau envelope bridges the gap of 4 samples: each sample within 1.5 of a large one
    # is on, so the groups widen by one sample each side (2..6 and 9..11)
    assert detect_snaps(tau, T, fraction=0.1, window=3.0) == [(3, 4, 6), (10, 10, 11)]


def test_the_snap_error_under_a_constant_field_is_the_pointwise_difference():
    """events.snap_error: under a constant alpha no angle measures a snap, so the error is the
    largest pointwise difference inside the window it is given (the conservative measure),
    not the (zero) angle between two crossings."""
    from hmdyn.dynamics.events import snap_error

    tau = np.arange(0.0, 20.0001, 0.1)
    const = np.full_like(tau, 125.0)
    a = _run(tau, np.tanh(tau - 10.3), 1 / np.cosh(tau - 10.3) ** 2, alpha_deg=const)
    b = _run(tau, np.tanh(tau - 10.4), 1 / np.cosh(tau - 10.4) ** 2, alpha_deg=const)
    d_inside = np.array([0.01, 0.2, 0.03])
    assert snap_error(a, b, (0.0, 20.0), {"tau": 8.0}, d_inside) == ("pointwise", 0.2)
