"""Numerical stability at the extremes: each case succeeds with its accuracy checked, or stops
with a clear message; never a hang, a silent wrong answer or a NaN (first cases of issue 5)."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from references import assert_shooting_critical  # noqa: E402
from scenes import make_scene  # noqa: E402
from shooting_check import assert_complete, assert_physical_labels  # noqa: E402

from hmdyn import statics  # noqa: E402
from hmdyn.analyses import dynamic_run as dynamics  # noqa: E402
from hmdyn.model.cheb import BeamGrid  # noqa: E402
from hmdyn.model.physics import Beam, slenderness_to_S  # noqa: E402


@pytest.mark.parametrize("slenderness", [3.0, 300.0])
def test_statics_at_extreme_slenderness(slenderness):
    beam = Beam(slenderness_to_S(slenderness))
    cps = statics.critical_points(beam, 170.0, 1)
    assert len(cps) == 1
    assert_shooting_critical(beam, 170.0, cps[0])  # a true fold, by the paper's shooting


def test_boundary_layers_at_large_pstar_are_resolved(paper_beam):
    """B2 at 90 deg up to P* = 0.1 (clamp boundary layer 1/sqrt(P) = 0.08): resolved (tail),
    and its end is an equilibrium of the paper's shooting with the same tip angle (to 1e-9;
    measured 1.1e-11), just below alpha (pi/2 - theta_L = 6.3e-6)."""
    from hmdyn.statics import shooting

    d = statics.branch_diagram(paper_beam, 90.0, 0.1, N=statics.auto_N(paper_beam.P(0.1)))
    b = d.branches["B2"]
    grid = BeamGrid(d.N)
    assert max(grid.tail(t) for t in b.theta) < statics.RESOLUTION_TOL
    P = paper_beam.P(0.1)
    s = shooting.solve(P, np.pi / 2, paper_beam, float(grid.D[0] @ b.theta[-1]))
    tip = shooting.shoot(s, P, np.pi / 2, paper_beam).theta[-1, 0]
    assert b.theta_L[-1] == pytest.approx(tip, abs=1e-9)
    assert 0 < np.pi / 2 - tip < 1e-5


def _shot_tip(beam, alpha_deg, pstar, theta):
    """theta_L of the paper's shooting equilibrium (RK4 + Newton, Eq. 20) reached from the
    clamp slope of the nodal shape ``theta``: the independent reference of a settled state."""
    from hmdyn.statics import shooting

    P, a = beam.P(pstar), np.radians(alpha_deg)
    s = shooting.solve(P, a, beam, float(BeamGrid(len(theta) - 1).D[0] @ theta))
    return float(shooting.shoot(s, P, a, beam).theta[-1, 0])


def _run(program, N=12, rtol=1e-6, initial=None, model=None, every=0.5):
    """Simulate the base scene (tests/scenes.py) under ``program`` ``[(tau, alpha_deg, pstar)]``
    from ``initial`` (default: a tip imperfection 0.01) with ``model`` (default: the schema's)."""
    return dynamics.simulate(make_scene({
        "field.program": [{"tau": float(t), "alpha_deg": float(a), "pstar": float(p)}
                          for t, a, p in program],
        "initial": initial or {"imperfection": 0.01}, "model": model,
        "numerics": {"N": N, "rtol": rtol, "atol": rtol / 100, "error_estimate": False},
        "output.every": every}, "x.yaml"))


@pytest.mark.parametrize("N, rtol, tol", [(4, 1e-3, 1e-3), (12, 1e-3, 1e-4), (12, 1e-10, 1e-8),
                                          (48, 1e-6, 5e-6)])
def test_resolution_and_tolerance_extremes_settle_on_the_statics(N, rtol, tol):
    """The settled state against the static B2 of the same discretisation, within ``tol``:
    measured 1.4e-4, 7.7e-6, 1.7e-9 and 4.3e-8 (SkylakeX kernel) / 6.8e-7 (Haswell) for the
    four cases; each bound is 7-15x the worst of the two."""
    s = _run([(0, 90, 0.004), (30, 90, 0.004)], N=N, rtol=rtol)
    r = s.result
    assert np.all(np.isfinite(r.theta)) and np.all(np.isfinite(r.theta_tau))
    assert s.final_static is not None and s.final_static["branch"] == "B2"
    assert s.final_static["error"] < tol


def test_exactly_zero_degrees_returns_to_the_straight_beam():
    """The straight beam, the only equilibrium at alpha = 0: theta_L measured 4e-36 at the end
    (the imperfection decayed to nothing); held to 1e-12 (1e-6 stood here)."""
    s = _run([(0, 0, 0.004), (30, 0, 0.004)])
    assert abs(s.result.theta_L[-1]) < 1e-12 and s.final_static["branch"] == "B2"


def test_abrupt_field_jump_is_integrated(paper_beam):
    """180 -> 110 deg in 0.1 tau: the field jumps, the beam follows dynamically and ends on
    B2, the shooting equilibrium from its own clamp slope: measured 6.5e-8 from it at tau 40
    (the last of the ringing; 6.3e-8 from hmdyn's own static B2), held to 5e-7 (hmdyn's own
    B2 at 1e-5 stood here)."""
    s = _run([(0, 180, 0.004), (0.1, 110, 0.004), (40, 110, 0.004)],
             initial={"branch": "B3"})
    th = s.result.theta[-1]
    assert s.final_static["branch"] == "B2" and s.final_static["error"] < 5e-7
    assert abs(th[-1] - _shot_tip(paper_beam, 110.0, 0.004, th)) < 5e-7


# ------------------------------------------------------------------ the matrix (issue 5)
@pytest.mark.parametrize("slenderness", [3.0, 300.0])
def test_dynamics_at_extreme_slenderness_settles_on_the_statics(slenderness):
    """P* chosen so that P = S P*/3 is 3 (the same bending-to-field balance at every S). The
    run rests on B2, where a hold's samples are the Newton root (measured 1.2e-15 and 1.2e-14
    from hmdyn's static; held to 1e-12, where 1e-6 stood), and that is the paper's shooting
    equilibrium (the only one at 90 deg here): measured 2.6e-12 and 4.2e-13, held to 1e-10."""
    from hmdyn.statics import shooting

    pstar = 9.0 / slenderness_to_S(slenderness)
    s = dynamics.simulate(make_scene({
        "beam.slenderness": slenderness,
        "field.program": [{"tau": 0, "alpha_deg": 90, "pstar": pstar},
                          {"tau": 40, "alpha_deg": 90, "pstar": pstar}],
        "initial": {"imperfection": 0.01}, "numerics": {"N": 16, "error_estimate": False},
        "output.every": 0.5}, "slender.yaml"))
    assert s.final_static["branch"] == "B2" and s.final_static["error"] < 1e-12
    beam = Beam(slenderness_to_S(slenderness))
    P = beam.P(pstar)
    (root,) = shooting.all_equilibria(P, np.pi / 2, beam)
    shot = shooting.shoot(root, P, np.pi / 2, beam).theta[-1, 0]
    assert abs(s.result.theta_L[-1] - shot) < 1e-10


def test_dynamics_at_pstar_0p1_resolves_the_clamp_boundary_layer(paper_beam):
    """P* = 0.1 (P = 168): a boundary layer of width 1/sqrt(P) = 0.08 at the clamp; N = 40
    resolves it (Chebyshev tail below 1e-9) and the run rests on the static B2 (measured
    5.1e-15 from it; 1e-6 stood here), which is the paper's shooting equilibrium from the
    settled clamp slope (measured 1.6e-11 in theta_L; held to 1e-9)."""
    s = _run([(0, 80, 0.1), (20, 90, 0.1), (40, 90, 0.1)], N=40, initial={"branch": "B2"})
    grid = BeamGrid(40)
    th = s.result.theta[-1]
    assert grid.tail(th) < 1e-9
    assert s.final_static["branch"] == "B2" and s.final_static["error"] < 1e-12
    assert abs(th[-1] - _shot_tip(paper_beam, 90.0, 0.1, th)) < 1e-9


@pytest.mark.parametrize("alpha_deg", [np.degrees(1e-8), 180.0 - np.degrees(1e-8)])
def test_within_1e8_rad_of_a_symmetric_angle(paper_beam, alpha_deg):
    """Statics at the default N = 40, 1e-8 rad from 0 and from 180 deg, in the two windows whose
    outcome used to flip with the BLAS kernel (B2 only, or refused): the diagram is complete
    against the paper's shooting (every equilibrium on exactly one branch, with shooting's
    stability) and labelled by what the branches are (B1 near-straight and unstable, B3 stable
    on the other side). The dynamics does not care: the run settles on the static
    equilibrium."""
    for pmax in (0.004, 0.00315):
        d = statics.branch_diagram(paper_beam, alpha_deg, pmax)
        ends = assert_complete(d)
        assert_physical_labels(d, ends)
        if alpha_deg > 90:  # shooting finds three there; the B1 check above ran
            assert len(ends) == 3
    s = _run([(0, alpha_deg, 0.004), (40, alpha_deg, 0.004)])
    assert np.all(np.isfinite(s.result.theta))
    assert s.final_static is not None and s.final_static["error"] < 1e-6


def test_undamped_run_conserves_energy_to_the_spatial_accuracy():
    """No damping at the paper's S, N = 8, a sudden 10-deg field turn: T + U* is conserved to
    the collocation's accuracy (4.6e-6 measured; the tolerance does not change it)."""
    s = _run([(0, 170, 0.002), (2, 170, 0.002)], N=8, rtol=1e-6,
             initial={"branch": "B3", "alpha_deg": 180, "pstar": 0.002},
             model={"damping": {"viscous": 0.0, "kelvin_voigt": 0.0}}, every=0.05)
    r = s.result
    E = r.kinetic + r.potential
    assert r.kinetic.max() > 0.1  # it really moves
    assert np.max(np.abs(E - E[0])) < 1e-4 * abs(E[0])
    assert r.max_order == 2  # BDF 3-5 are unstable on the imaginary axis


def test_undamped_long_run_is_refused_early_with_the_limit_named():
    """N = 32 without damping for 2000 tau would take ~4e7 steps: refused within 0.5 % of the
    run, naming max_total_steps, the projected count and what to try (exit code 3)."""
    from hmdyn.dynamics.integrate import IntegrationError

    with pytest.raises(IntegrationError) as info:
        _run([(0, 170, 0.002), (2000, 170, 0.002)], N=32,
             initial={"branch": "B3", "alpha_deg": 180, "pstar": 0.002},
             model={"damping": {"viscous": 0.0, "kelvin_voigt": 0.0}}, every=5.0)
    exc = info.value
    assert exc.status == "PROJECTED_TOO_MUCH_WORK" and exc.tau < 0.005 * 2000
    msg = str(exc)
    assert "max_total_steps" in msg and "no damping" in msg and "kelvin_voigt" in msg


def test_an_early_burst_is_not_refused():
    """A costly start followed by a long quiet hold must not be refused: a 70-deg field jump at
    N = 12, rtol 1e-10 takes ~11 000 steps in its first 20 tau, then 2e4 tau of hold cost
    ~57 000 more. Projected from the cumulative pace at 2 % of the run (1.1e6 evaluations)
    it would blow a 200 000-step budget; the recent pace does not."""
    from hmdyn.dynamics.field import FieldProgram
    from hmdyn.dynamics.integrate import SolverOptions, integrate
    from hmdyn.model.beam_model import BeamModel

    m = BeamModel.create(slenderness_to_S(20.5), 12, c_visc=0.3, eta=0.01)
    P = m.beam.P(0.004)
    z = m.grid.zeta[1:-1]
    th = m.equilibrium(-2.5 * np.sin(0.5 * np.pi * z), P, np.pi)
    prog = FieldProgram(((0, 110, 0.004), (2e4, 110, 0.004)))
    r = integrate(m, prog, th, tau_end=2e4, every=10.0,
                  options=SolverOptions(rtol=1e-10, atol=1e-12, max_total_steps=200_000))
    assert r.n_steps < 200_000
    assert np.max(np.abs(r.theta[-1][1:-1] - m.equilibrium(r.theta[-1][1:-1], P,
                                                           np.radians(110)))) < 1e-9


def test_heavy_damping_creeps_onto_the_statics():
    """c = 100, eta = 1: every mode overdamped, BDF 5 allowed, slow creep onto B2."""
    s = _run([(0, 90, 0.004), (600, 90, 0.004)], N=16,
             model={"damping": {"viscous": 100.0, "kelvin_voigt": 1.0}}, every=5.0)
    assert s.result.max_order == 5
    assert s.final_static["branch"] == "B2" and s.final_static["error"] < 1e-6


def test_1e5_tau_ramp_snaps_just_past_the_fold():
    """180 -> 110 deg over 1e5 tau (0.0007 deg/tau): quasi-static up to the fold, then the
    snap; the lag behind the fold shrinks like rate^(2/3) (0.58 deg on the 500-tau flagship,
    so 0.017 deg here; measured 0.0172 deg)."""
    s = _run([(0, 180, 0.004), (1e5, 110, 0.004), (1e5 + 50, 110, 0.004)],
             initial={"branch": "B3"}, every=2.0)
    assert len(s.snaps) == 1 and (s.snaps[0]["branch_from"], s.snaps[0]["branch_to"]) == (
        "B3", "B2")
    fold = s.tracks["B3"].fold["alpha_deg"]
    lag = fold - s.snaps[0]["alpha_deg"]
    assert 0.0 < lag < 0.1


def test_finest_grid_and_tightest_tolerance_keep_an_equilibrium():
    """N = 128 (round-off in D2 ~ N^4 eps) and rtol = 1e-12: a static equilibrium stays put.
    The hold is at rest from its start, so its samples are the equilibrium itself: measured
    2.2e-16 (one rounding) at both; held to 1e-12 (1e-8 stood here)."""
    for N, rtol in ((128, 1e-6), (12, 1e-12)):
        s = _run([(0, 120, 0.004), (5, 120, 0.004)], N=N, rtol=rtol, initial={"branch": "B2"})
        drift = np.max(np.abs(s.result.theta - s.result.theta[0]))
        assert drift < 1e-12, (N, rtol, drift)


def test_lightly_damped_high_modes_keep_bdf_low():
    """The BDF failure of physics.md: light viscous damping only (c = 0.15, eta = 0) leaves
    the high modes near the imaginary axis, where BDF 4-5 are unstable; forced to order 5
    CVODE takes many times the steps (measured 12.6x on the SkylakeX kernel, 11.9x on
    Haswell; asserted > 4x). The automatic cap (auto_max_order) keeps the order at <= 3. (At
    c = 0.3 the ratio was 3.1x / 2.04x: too close to a bound of 2 to survive round-off.)"""
    from hmdyn.dynamics.field import FieldProgram
    from hmdyn.dynamics.integrate import SolverOptions, integrate
    from hmdyn.model.beam_model import BeamModel

    m = BeamModel.create(slenderness_to_S(20.5), 16, c_visc=0.15, eta=0.0)
    P = m.beam.P(0.004)
    z = m.grid.zeta[1:-1]
    th = m.equilibrium(-2.5 * np.sin(0.5 * np.pi * z), P, np.pi)
    prog = FieldProgram(((0, 150, 0.004), (40, 150, 0.004)))
    eq = m.equilibrium(th, P, np.radians(150))
    auto = integrate(m, prog, th, tau_end=40, every=0.5)
    bdf5 = integrate(m, prog, th, tau_end=40, every=0.5, options=SolverOptions(max_order=5))
    assert auto.max_order <= 3
    assert bdf5.n_steps > 4 * auto.n_steps  # measured 97248 vs 7726 (92145 vs 7732)
    for r in (auto, bdf5):
        assert np.max(np.abs(r.theta[-1][1:-1] - eq)) < 1e-6


def test_continuation_at_large_pstar_and_small_alpha_reaches_round_off(paper_beam):
    """alpha = 10 deg up to P* = 0.1: cond(G_u) ~ 2e8 there, Newton steps stagnate at
    1e-12..1e-11 (round-off), and continuation used to stall ("step fell below 1e-07"). The
    diagram is traced at the automatic N = 80 and at 64, and each branch's end is the paper's
    shooting equilibrium from its own clamp slope (the two grids were held to each other
    before): measured 4.8e-11, 1.2e-9, 2.5e-10 at N = 80 (B2, B1, B3), held to 1e-8; 5.2e-11,
    1.6e-8, 2.1e-9 at N = 64 (the N^4 eps round-off of its second derivative), held to 1e-7."""
    a = statics.branch_diagram(paper_beam, 10.0, 0.1, N=statics.auto_N(paper_beam.P(0.1)))
    b = statics.branch_diagram(paper_beam, 10.0, 0.1, N=64)
    assert {"B2", "B3"} <= set(a.labels()) and set(a.labels()) == set(b.labels())
    for d, tol in ((a, 1e-8), (b, 1e-7)):
        for lab, br in d.branches.items():
            assert br.pstar.max() == pytest.approx(0.1)
            shot = _shot_tip(paper_beam, 10.0, 0.1, br.theta[-1])
            assert abs(br.theta_L[-1] - shot) < tol, (d.N, lab)
