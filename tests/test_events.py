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
    assert Physical(L=0.0173, h=0.00084, E=3 * G, Br=Br, Ba=Ba).pstar() == pytest.approx(want)
