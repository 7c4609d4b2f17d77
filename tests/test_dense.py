"""The dense output between the solver's steps (hmdyn.dynamics.dense): exact where it must be, and
no less accurate than the steps it interpolates."""

from pathlib import Path

import numpy as np
import pytest

from hmdyn.dynamics.dense import hermite3, hermite5, piece_states

ROOT = Path(__file__).resolve().parent.parent


def test_hermite_interpolants_are_exact_for_their_degree():
    """Quintic Hermite interpolation reproduces any quintic with its first and second
    derivative, cubic Hermite any cubic with its first (closed forms), on steps of any sizes,
    a repeated time (a restart) included."""
    c = np.array([0.3, -1.2, 0.7, 2.0, -0.4, 0.05])  # p(t) = sum c_k t^k
    p = np.polynomial.Polynomial(c)
    ts = np.array([0.0, 0.4, 0.41, 0.41, 1.9, 2.0, 3.7])
    tq = np.linspace(0.0, 3.7, 301)
    col = lambda f, t: f(t)[:, None]  # noqa: E731
    th, om, ac = hermite5(ts, col(p, ts), col(p.deriv(), ts), col(p.deriv(2), ts), tq)
    assert np.max(np.abs(th[:, 0] - p(tq))) < 1e-12
    assert np.max(np.abs(om[:, 0] - p.deriv()(tq))) < 1e-11
    assert np.max(np.abs(ac[:, 0] - p.deriv(2)(tq))) < 1e-10
    q = np.polynomial.Polynomial(c[:4])  # and cubic Hermite for any cubic
    y, rate = hermite3(ts, col(q, ts), col(q.deriv(), ts), tq)
    assert np.max(np.abs(y[:, 0] - q(tq))) < 1e-12
    assert np.max(np.abs(rate[:, 0] - q.deriv()(tq))) < 1e-11


def test_hermite5_converges_at_sixth_order():
    """On sin(t) the interpolation error falls by 2^6 = 64 per halving of the steps (the
    quintic Hermite remainder h^6 f^(6) / 6! times the basis' bound); 50-70 asserted."""
    errs = []
    for h in (0.2, 0.1):
        ts = np.arange(0.0, 3.0 + 1e-12, h)
        tq = np.linspace(0.0, ts[-1], 997)
        th, _, _ = hermite5(ts, np.sin(ts)[:, None], np.cos(ts)[:, None],
                            -np.sin(ts)[:, None], tq)
        errs.append(np.max(np.abs(th[:, 0] - np.sin(tq))))
    assert 50 < errs[0] / errs[1] < 70


def _abrupt_history(noise: float, seed: int = 3):
    """Steps of a slow motion theta = sin(0.05 t) (omega and its rate exact) with long steps
    (2.2 tau, a quasi-static ramp under the step cap) that drop abruptly to 0.04 tau (a
    transient), each step's theta carrying an error of ``noise`` (a solver's local error)."""
    ts = np.concatenate([np.arange(0.0, 8.9, 2.2), 8.8 + 0.04 * np.arange(1, 40)])
    rng = np.random.default_rng(seed)
    th = np.sin(0.05 * ts) + noise * rng.standard_normal(ts.size)
    om = 0.05 * np.cos(0.05 * ts)
    ac = -0.0025 * np.sin(0.05 * ts)
    return ts, np.stack([th, om], axis=1), np.stack([om, ac], axis=1)


def test_dense_output_is_as_accurate_as_the_steps_where_the_step_size_drops():
    """Between long steps next to an abrupt drop in the step size, the interpolant must stay
    within the steps' own errors (1e-7 rms in theta): the weights of the two end values in a
    quintic Hermite interpolant are nonnegative and sum to one, so with exact rates the error
    between two steps is at most the larger of theirs (plus the interpolation error of the
    motion, ~1e-12 here). A degree-5 stencil reaching from the 2.2-tau steps into the
    0.04-tau ones extrapolates and amplifies them: the old dense output measured 2.5e-5 on
    these steps (and 4.6e-6 at the outputs of the flagship between steps whose own error was
    9.9e-7, IDA N = 16, rtol 1e-7, a 2-period cap)."""
    ts, ys, yps = _abrupt_history(1e-7)
    tq = np.linspace(0.0, 8.8, 881)
    Y, _ = piece_states(ts, ys, yps, tq, 1)
    err = np.max(np.abs(Y[:, 0] - np.sin(0.05 * tq)))
    node = np.max(np.abs(ys[:, 0] - np.sin(0.05 * ts)))
    assert err <= node + 1e-11


def test_outputs_are_as_accurate_as_the_steps_on_the_flagship():
    """The flagship (scenarios/ramp_alpha.yaml) with IDA, N = 16, rtol 2.2e-8, the ring-down
    schedule: the largest tip-angle error at the 0.1-tau outputs, against the study's converged
    reference (N = 40, rtol 1e-12), is within 1.25 times the largest at the solver's own steps,
    both away from the snap window (measured: 1.24e-7 at the outputs, 1.38e-7 at the steps;
    with the old stencil and a one-period step cap, rtol 2.5e-8 measured 1.0e-6 at the
    outputs against 2.2e-7 at the steps)."""
    from hmdyn.analyses import dynamic_run as dynamics
    from hmdyn.analyses import workprecision as wp
    from hmdyn.dynamics import integrate
    from hmdyn.model.beam_model import BeamModel
    from hmdyn.model.cheb import BeamGrid
    from hmdyn.scenario import load

    sc = load(ROOT / "scenarios" / "ramp_alpha.yaml")
    prog = dynamics.field_program(sc)
    starts = wp.Starts(sc)
    ref = wp.reference_run(sc, starts, wp.Config("cvode", 40, 1e-12), 40, 1e-12, 5, 0.1)
    (t0, t1), = wp.reference_windows(ref)
    res = wp.run_cell(sc, starts, wp.Config("ida", 16, 2.2e-8, relax=wp.RELAX), 0.1)
    away = (ref.tau < t0) | (ref.tau > t1)
    out = np.max(np.abs(res.theta_L - ref.theta_L)[away])
    ts = res.steps.tau
    ts = ts[((ts < t0) | (ts > t1)) & (ts > 0) & (ts < ref.tau[-1])]
    at = lambda model, r: integrate.sample(model, prog, r, ts)["theta_L"]  # noqa: E731
    steps = np.max(np.abs(at(BeamModel(sc.beam, BeamGrid(16)), res)
                          - at(BeamModel(sc.beam, BeamGrid(40)), ref)))
    assert out < 1.25 * steps
    assert steps < 1e-6  # the run is as good as its tolerance says


@pytest.mark.parametrize("n", [None, 2])
def test_piece_states_keep_the_layout(n):
    """Both paths return states of the input's width (with inertia: theta and omega; the
    derivative as omega and acceleration), each column the motion it carries: theta =
    sin(0.05 t) and its rates in closed form (exact steps; the interpolation error inside the
    long 2.2-tau steps at t = 1, measured 2.0e-8 in the states and 1.0e-8 in their rates with
    n = None, 2e-12 and 1e-11 with n = 2; held to 1e-7 and 5e-8; only the shapes were checked
    before)."""
    ts, ys, yps = _abrupt_history(0.0)
    ys4 = np.concatenate([ys[:, :1], ys[:, :1], ys[:, 1:], ys[:, 1:]], axis=1)
    yp4 = np.concatenate([yps[:, :1], yps[:, :1], yps[:, 1:], yps[:, 1:]], axis=1)
    t = np.array([1.0, 9.0])
    Y, YP = piece_states(ts, ys4, yp4, t, n)
    assert Y.shape == (2, 4) and YP.shape == (2, 4)
    th, om, ac = np.sin(0.05 * t), 0.05 * np.cos(0.05 * t), -0.0025 * np.sin(0.05 * t)
    np.testing.assert_allclose(Y, np.stack([th, th, om, om], axis=1), rtol=0, atol=1e-7)
    np.testing.assert_allclose(YP, np.stack([om, om, ac, ac], axis=1), rtol=0, atol=5e-8)


def test_times_outside_the_run_are_refused():
    """A time past the last step was left unwritten (np.empty: whatever the memory held, here
    -1.9e94) and one before the first extrapolated (-3e25 rad for a beam bent 2.5 rad, at
    tau = -1 through hmdyn.dynamics.integrate.sample); unsorted times spanning two pieces were all
    extrapolated from the later one. All three are ValueErrors now; the ends are inside."""
    from hmdyn.dynamics.dense import StepHistory

    ts, ys, yps = _abrupt_history(0.0)
    h = StepHistory(((ts[:5], ys[:5], yps[:5]), (ts[4:], ys[4:], yps[4:])), 1, True)
    Y, _ = h.states(np.array([ts[0], 3.0, ts[-1]]))  # the ends themselves are inside
    assert np.allclose(Y[:, 0], np.sin(0.05 * np.array([ts[0], 3.0, ts[-1]])), atol=1e-9)
    for tq in ([1.0, ts[-1] + 0.5], [-0.5, 1.0], [9.0, 3.0]):
        with pytest.raises(ValueError):
            h.states(np.array(tq))


def test_step_times_hold_every_piece_with_its_breakpoint_twice():
    """StepHistory.tau is every piece's step times in order, a breakpoint twice (it ends one
    piece and starts the next): what the settling time is searched over."""
    from hmdyn.dynamics.dense import StepHistory

    ts, ys, yps = _abrupt_history(0.0)
    h = StepHistory(((ts[:5], ys[:5], yps[:5]), (ts[4:], ys[4:], yps[4:])), 1, True)
    np.testing.assert_array_equal(h.tau, np.r_[ts[:5], ts[4:]])
    assert h.tau.ndim == 1 and np.count_nonzero(h.tau == ts[4]) == 2
