"""A hold at rest (hmdyn.dynamics.rest): the integration of a hold stops once the beam rests on a
stable equilibrium, and the samples there are that equilibrium; an unstable one never ends a
hold."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hmdyn import statics
from hmdyn.analyses import dynamic_run as dynamics
from hmdyn.analyses import workprecision as wp
from hmdyn.dynamics.field import FieldProgram
from hmdyn.dynamics.integrate import SolverOptions, integrate
from hmdyn.dynamics.rest import hold_rest
from hmdyn.model.beam_model import BeamModel
from hmdyn.model.cheb import BeamGrid
from hmdyn.scenario import load

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def paper_model():
    beam = load(ROOT / "scenarios" / "ramp_alpha.yaml").beam
    return beam, BeamModel(beam, BeamGrid(16))


def test_only_a_stable_equilibrium_can_end_a_hold(paper_model):
    """At alpha = 180 deg, P* = 0.004 (between the first two bifurcations) B3 is stable and
    B1, the near-straight equilibrium, unstable (the paper's Fig. 6; hmdyn's branch labels
    follow the unstable count by shooting). From B3's state ``hold_rest`` returns B3 itself
    (the same Newton root: within 1e-12); from B1's it returns None."""
    beam, m = paper_model
    P = beam.P(0.004)
    for branch, stable in (("B3", True), ("B1", False)):
        th = statics.equilibrium(beam, 180.0, 0.004, branch, N=16)
        y = m.pack(np.asarray(th)[1:-1])
        rest = hold_rest(m, P, np.pi, y, 1e-8, 1e-10)
        assert (rest is not None) is stable
        if stable:
            assert np.max(np.abs(rest.y_eq - y)) < 1e-12 and rest.at_rest(y)


def test_a_hold_on_an_unstable_equilibrium_is_integrated(paper_model):
    """Started exactly on B1 at 180 deg under a constant field, the run must integrate the
    whole hold (round-off then grows along its unstable mode: that departure is physics)."""
    beam, m = paper_model
    th = np.asarray(statics.equilibrium(beam, 180.0, 0.004, "B1", N=16))
    prog = FieldProgram([(0.0, 180.0, 0.004), (30.0, 180.0, 0.004)])
    res = integrate(m, prog, th, tau_end=30.0, every=1.0,
                    options=SolverOptions(rtol=1e-8, atol=1e-10))
    assert res.rest_tau == 0.0 and res.n_steps > 10


@pytest.fixture(scope="module")
def flagship_pair():
    sc = load(ROOT / "scenarios" / "ramp_alpha.yaml")
    starts = wp.Starts(sc)
    cfg = wp.Config("cvode", 16, 1e-8, relax=wp.RELAX)
    on = wp.run_cell(sc, starts, cfg, 0.1)
    off = wp.run_cell(sc, starts, cfg, 0.1, options=replace(cfg.options(), rest=False))
    return sc, on, off


def test_a_hold_at_rest_is_its_equilibrium(flagship_pair):
    """The flagship (CVODE, N = 16, rtol 1e-8, the ring-down schedule) starts with 50 tau on
    its starting equilibrium and ends with 200 tau on B2 after the ramp: both holds come to
    rest, and there every sample is the static equilibrium at the final field, found here
    independently by shooting on the continuous Eq. 18 (the N = 16 discretisation: measured
    1.7e-10 on B2 at the end, held to 1e-9, where 1e-7 stood; 8.2e-9 on B3 at the start, held
    to 5e-8; 1e-12 between the samples themselves, which are one state)."""
    sc, on, off = flagship_pair
    assert on.rest_tau > 200.0  # the first hold from its start, the last after the ringing
    assert on.n_steps < off.n_steps - 150  # measured 3375 against 3565
    final = on.tau >= 750.0 - 100.0
    assert np.ptp(on.theta_L[final]) < 1e-12
    from shooting_check import shooting_equilibria

    roots, _ = shooting_equilibria(sc.beam, 110.0, 0.004)
    thL_B2 = min(roots, key=lambda r: abs(r - on.theta_L[-1]))
    assert abs(on.theta_L[-1] - thL_B2) < 1e-9
    roots, _ = shooting_equilibria(sc.beam, 180.0, 0.004)
    assert min(abs(r - on.theta_L[0]) for r in roots) < 5e-8


def test_resting_costs_no_accuracy(flagship_pair):
    """Against the study's converged reference (N = 40, rtol 1e-12): where the flagship rests,
    its tip angle is as accurate as the run that integrates those holds (the rest is within a
    hundredth of the tolerance of the integrated state: 1e-10 here; measured equal, 8.2e-9
    both, the N = 16 discretisation); over the whole run the accuracy measure of
    hmdyn.analyses.workprecision is within 1.5 times the other's (the two runs take different steps
    after the first hold, and that alone moves the measure: 0.76 to 1.38 times over five
    configurations of both integrators, rtol 2.2e-8 to 1e-6; measured 1.29e-7 both here);
    its onset angle within 1e-6 deg of the run without (the runs' own onset uncertainty is
    ~2e-6 deg; measured 1.3e-7), and both end on the same state (1e-12; measured 9e-16)."""
    sc, on, off = flagship_pair
    prog = dynamics.field_program(sc)
    ref = wp.reference_run(sc, wp.Starts(sc), wp.Config("cvode", 40, 1e-12), 40, 1e-12, 5, 0.1)
    snaps = wp.reference_snaps(ref)
    rested = np.zeros(on.tau.size, bool)
    for ts, ys, _ in on.steps.pieces:  # the rest of a hold: two nodes, one state
        if ts.size == 2 and np.array_equal(ys[0], ys[1]):
            rested |= (on.tau > ts[0]) & (on.tau <= ts[1])
    assert rested.sum() > 2000  # both holds, at 0.1-tau outputs
    e_rest = [np.max(np.abs(r.theta_L - ref.theta_L)[rested]) for r in (on, off)]
    assert e_rest[0] <= e_rest[1] + 1e-10
    e_on, e_off = (wp.errors(r, ref, prog, snaps)["accuracy"] for r in (on, off))
    assert e_on < 1.5 * e_off
    m = BeamModel(sc.beam, BeamGrid(16))
    a_on, a_off = (dynamics.locate_snaps(m, prog, r)[0]["alpha_deg"] for r in (on, off))
    assert abs(a_on - a_off) < 1e-6
    assert np.max(np.abs(on.theta[-1] - off.theta[-1])) < 1e-12


@pytest.mark.parametrize("inertia", ["full", "translational"])
def test_an_undamped_hold_is_never_at_rest(paper_model, inertia):
    """Without damping (c = eta = 0) Eq. 16b conserves energy: the linearised spectrum at any
    equilibrium is purely imaginary, marginal, so no hold may end at rest (the module's rule).
    The eigenvalues' real parts are round-off of either sign there (~1e-15 at N = 4); the sign
    test alone let 61 of 984 such equilibria (N = 4 to 8, alpha 0 to 100 deg, P* 0 to 0.004)
    count as stable on this machine's BLAS kernel and 23 on the Haswell one, so whether a run
    was integrated flipped with round-off.
    Checked on equilibria across alpha at two field strengths, N = 4 and 8."""
    beam, _ = paper_model
    for N in (4, 8):
        m = BeamModel(beam, BeamGrid(N), inertia=inertia, c_visc=0.0, eta=0.0)
        th = np.zeros(m.n)
        for a in np.linspace(0.0, 100.0, 41):
            for pstar in (0.001, 0.004):
                P, alpha = beam.P(pstar), np.deg2rad(a)
                th = m.equilibrium(th, P, alpha)
                assert hold_rest(m, P, alpha, m.pack(th), 1e-8, 1e-10) is None, (N, a, pstar)


def test_an_undamped_run_from_its_equilibrium_is_integrated(paper_model):
    """End to end: the undamped beam (N = 4) on its equilibrium at alpha = 2.5 deg, P* = 0.004
    under that constant field is integrated through the hold (it was skipped entirely,
    0 steps, on this machine's BLAS kernel and integrated on the Haswell one), and stays put
    (1e-8: the tolerance, no damping to pull it back)."""
    beam, _ = paper_model
    m = BeamModel(beam, BeamGrid(4), inertia="full", c_visc=0.0, eta=0.0)
    P, alpha = beam.P(0.004), np.deg2rad(2.5)
    th = m.equilibrium(np.zeros(m.n), P, alpha)
    r = integrate(m, FieldProgram.constant(2.5, 0.004), th, tau_end=100.0, every=1.0,
                  options=SolverOptions(rtol=1e-8, atol=1e-10))
    assert r.rest_tau == 0.0 and r.n_steps > 10
    assert np.max(np.abs(r.theta - m.full(th))) < 1e-8


def test_a_damped_stiff_model_still_rests(paper_model):
    """The round-off margin must not reject a plainly stable equilibrium: B2 at alpha = 110 deg,
    P* = 0.004 with Kelvin-Voigt damping only (c = 0, eta = 0.01), translational inertia, N = 128
    decays at 0.085 (the first mode's eta-damping; the same at N = 16), while its overdamped
    stiff modes are real and reach |lam| ~ 7e12, so a margin scaled by max|lam| (1.6e-1)
    rejected it."""
    beam, _ = paper_model
    m = BeamModel(beam, BeamGrid(128), inertia="translational", c_visc=0.0, eta=0.01)
    P, alpha = beam.P(0.004), np.deg2rad(110.0)
    th = np.asarray(statics.equilibrium(beam, 110.0, 0.004, "B2", N=128))[1:-1]
    assert hold_rest(m, P, alpha, m.pack(th), 1e-8, 1e-10) is not None
