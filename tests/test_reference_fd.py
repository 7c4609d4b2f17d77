"""hmdyn's dynamics (Chebyshev collocation + CVODE) against an independent discretisation of
Eq. 16b (finite differences in zeta, method of lines, scipy's Radau: tests/reference_fd.py).

The scene is the main job's ramp through the B3 fold (L/h = 20.5, P* = 0.004, default damping
c = 0.3, eta = 0.01; the field turns at 0.14 deg/tau) from 127 deg, 1.8 deg before the fold at
125.183 deg, to 124 deg, then held (see conftest.fd_main_ramp: both start on B3 at rest). The
beam snaps about 18 tau after the start.

Both time series are reduced by the same criterion written here (the upward zero crossing of
theta_L, linear between outputs 0.05 tau apart, and the field angle of the program at that
instant), so the comparison does not depend on how hmdyn reports its events.
"""

import numpy as np
import pytest
from reference_fd import richardson

from hmdyn.analyses import dynamic_run as dynamics
from hmdyn.scenario import loads


def crossing(tau, alpha_deg, theta_L):
    """``(tau, alpha_deg)`` where theta_L first crosses zero upward (linear between outputs)."""
    k = int(np.argmax((theta_L[:-1] < 0) & (theta_L[1:] >= 0)))
    assert theta_L[k] < 0 <= theta_L[k + 1], "no upward zero crossing"
    t = tau[k] - theta_L[k] * (tau[k + 1] - tau[k]) / (theta_L[k + 1] - theta_L[k])
    return t, float(np.interp(t, tau, alpha_deg))


@pytest.fixture(scope="module")
def hmdyn_run(fd_main_ramp):
    program, every = fd_main_ramp["program"], fd_main_ramp["every"]
    pts = ", ".join(f"{{tau: {t}, alpha_deg: {a}, pstar: {p}}}" for t, a, p in program)
    r = dynamics.simulate(loads(f"""
analysis: dynamics
beam: {{slenderness: 20.5}}
field: {{program: [{pts}]}}
initial: {{branch: B3}}
model: {{damping: {{viscous: 0.3, kelvin_voigt: 0.01}}}}
numerics: {{N: 16, rtol: 1.0e-8, atol: 1.0e-10, error_estimate: false}}
output: {{every: {every}}}
""", "fd_scene.yaml")).result
    return r.tau, r.alpha_deg, r.theta_L


def test_snap_angle_agrees_with_finite_differences(hmdyn_run, fd_main_ramp):
    """The snap angle agrees within 1e-4 deg (measured 2.0e-5 deg against the Richardson value,
    the same on the SkylakeX and Haswell kernels; the grids n = 32 and 64 alone are 0.038 and
    0.0094 deg off, an error ratio of 4.006: second order). The bound asked for is 0.02 deg;
    1e-4 is kept near what the two methods achieve. The shared output-grid interpolation
    cannot fake it: both are sampled on the same 0.05-tau grid."""
    t_hm, a_hm = crossing(*hmdyn_run)
    a32 = crossing(*fd_main_ramp[32])[1]
    a64 = crossing(*fd_main_ramp[64])[1]
    a_fd = richardson(a32, a64)
    assert 124.0 < a_hm < 125.183  # past the static fold (125.183 deg), before the hold
    assert abs(a_hm - a_fd) < 1e-4
    # the FD grids converge toward hmdyn at their formal second order (error ratio 4)
    assert abs(a32 - a_hm) / abs(a64 - a_hm) == pytest.approx(4.0, rel=0.05)


def test_tip_angle_agrees_away_from_the_snap(hmdyn_run, fd_main_ramp):
    """theta_L agrees within 1e-4 rad before the fold is approached (tau <= 10: alpha >= 125.6
    deg, 0.4 deg before it; measured 1.4e-5) and within 1e-5 after the ring-down (from 20 tau
    after the snap; measured 1.8e-7); the FD error itself falls by 3.96 from n = 32 to 64.
    Between them the beam leaves B3 near a fold, where theta_L goes like the square root of
    the distance to the fold and any fold shift is amplified."""
    tau, _, th = hmdyn_run
    t_snap = crossing(*hmdyn_run)[0]
    fd = {n: np.interp(tau, fd_main_ramp[n][0], fd_main_ramp[n][2]) for n in (32, 64)}
    rich = richardson(fd[32], fd[64])
    before = tau <= 10.0
    after = tau >= t_snap + 20.0
    assert before.sum() > 100 and after.sum() > 100
    assert np.max(np.abs(rich - th)[before]) < 1e-4
    assert np.max(np.abs(rich - th)[after]) < 1e-5
    e32, e64 = (np.max(np.abs(fd[n] - th)[before]) for n in (32, 64))
    assert e32 / e64 == pytest.approx(4.0, rel=0.05)


@pytest.mark.slow
def test_finer_fd_grid_confirms_the_richardson_value(hmdyn_run, fd_main_ramp):
    """(slow: n = 128 takes one to two minutes.) A third grid confirms the extrapolation: the
    FD snap angles' differences shrink by 4 per halving of h (measured 4.003: second order),
    and Richardson on n = 64/128 agrees with hmdyn to within 3e-5 deg (measured 1.35e-5, from
    2.0e-5 on n = 32/64; eliminating the h^4 term too leaves 1.3e-5 deg = 2.3e-7 rad, the
    size of the time-integration errors at rtol = 1e-8, not of the FD grid)."""
    from reference_fd import FDBeam
    from reference_fd import simulate as fd_simulate

    program, every = fd_main_ramp["program"], fd_main_ramp["every"]
    beam = FDBeam(12 * 20.5**2, 128, c=0.3, eta=0.01)
    P = beam.S * program[0][2] / 3.0
    fine = fd_simulate(beam, program, beam.b3(P, program[0][1]), every)
    a32, a64, a128 = (crossing(*r)[1] for r in (fd_main_ramp[32], fd_main_ramp[64], fine))
    a_hm = crossing(*hmdyn_run)[1]
    assert (a32 - a64) / (a64 - a128) == pytest.approx(4.0, rel=0.02)
    assert abs(richardson(a64, a128) - a_hm) < 3e-5
