"""Dynamic scenarios end to end: the snap emerges, is identified, and agrees with the statics."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from references import FOLD_ALPHA  # noqa: E402  (the B3 fold at P* = 0.004, by shooting)
from scenes import make_scene  # noqa: E402

from hmdyn import cli, orchestrator, statics  # noqa: E402
from hmdyn.analyses import dynamic_run as dynamics  # noqa: E402
from hmdyn.model.physics import pstar_to_P  # noqa: E402
from hmdyn.scenario import loads  # noqa: E402


def near_fold(duration=200.0, **overrides):
    """Start on B3 at 130 deg, rotate to 120 deg in ``duration``, hold 100 tau (N = 12,
    viscous damping 0.2), with key-path overrides."""
    return make_scene({"field.program[1].tau": duration, "field.program[2].tau": duration + 100,
                       "model.damping.viscous": 0.2, "numerics.N": 12, "output.every": 0.5,
                       **overrides}, "near.yaml")


@pytest.fixture(scope="module")
def sim():
    return dynamics.simulate(near_fold())


#: |fold at N = 12 - fold by shooting|: measured 1.1e-4 deg (the N = 12 discretisation error;
#: N = 16 is 8.6e-8 off, N = 40 4.5e-11)
FOLD_TOL_N12 = 2e-4


def test_static_fold_angle(paper_beam):
    """The fold where B3 ends along the near-fold program, at the run's N = 12, against the
    shooting value (references.FOLD_ALPHA)."""
    th = statics.equilibrium(paper_beam, 130.0, 0.004, "B3", N=12)
    tr = statics.track_program(paper_beam, 12, [(0, 130, 0.004), (1, 120, 0.004)], th)
    assert tr.fold["alpha_deg"] == pytest.approx(FOLD_ALPHA, abs=FOLD_TOL_N12)
    # the same fold from the P*-fold locus at that angle (two independent continuations)
    # (the locus runs at N = 24, which resolves it to 1e-8; at the N = 12 angle, 1.1e-4 deg
    # off, it is measured 1.3e-6 relative from 0.004)
    cp = statics.fold_locus(paper_beam, [tr.fold["alpha_deg"]], N=24)[0]
    assert cp.pstar == pytest.approx(0.004, rel=1e-5)


def test_snap_emerges_after_the_fold_and_is_identified(sim):
    assert len(sim.snaps) == 1
    s = sim.snaps[0]
    assert (s["branch_from"], s["branch_to"]) == ("B3", "B2")
    assert 120.0 < s["alpha_deg"] < FOLD_ALPHA  # only after the static fold angle is passed
    assert sim.tracks["B3"].fold["alpha_deg"] == pytest.approx(FOLD_ALPHA, abs=FOLD_TOL_N12)


def test_events_are_named_by_the_followed_branches_as_the_diagrams_name_them(paper_beam,
                                                                              monkeypatch):
    """The events of the near-fold run name its states by the branches followed along the
    program (two local Newton solves, hmdyn.statics.on_track; the branch settled on by its name
    at the program's start, in the initial state's diagram) and compute no diagram of their
    own here: one diagram in all (the start field's, for the initial B3), where the run
    computed three before (the final field's and the one after the snap). Each name is the one
    the diagram at that state's own field gives (hmdyn.statics.closest_branch, the independent
    reference)."""
    import importlib

    equilibria = importlib.import_module("hmdyn.statics.equilibria")  # (the facade's function
    calls = []  # of that name shadows the module)
    real = equilibria.branch_diagram

    def counted(beam, alpha_deg, pstar_max, **kw):
        calls.append((alpha_deg, pstar_max))
        return real(beam, alpha_deg, pstar_max, **kw)

    monkeypatch.setattr(equilibria, "branch_diagram", counted)
    run = dynamics.simulate(near_fold(**{"numerics.error_estimate": False}))
    assert [a for a, _ in calls] == [130.0]
    res, snap = run.result, run.snaps[0]
    ke = (int(np.searchsorted(res.tau, snap["tau_peak"])) + len(res.tau)) // 2  # on B2
    for k, want in ((ke, snap["branch_to"]), (len(res.tau) - 1, run.final_static["branch"])):
        lab, _ = statics.closest_branch(paper_beam, float(res.alpha_deg[k]),
                                        float(res.pstar[k]), res.theta[k])
        assert lab == want == "B2"
    # a state on B2 does not belong to the followed B3, at a field where both exist
    k = int(np.searchsorted(res.tau, 50.0))  # alpha = 127.5 deg, before the B3 fold
    b2 = statics.equilibrium(paper_beam, float(res.alpha_deg[k]), 0.004, "B2", N=12)
    assert statics.on_track(run.tracks["B3"], paper_beam, float(res.tau[k]),
                            float(res.alpha_deg[k]), 0.004, b2) is None
    d = statics.on_track(run.tracks["B3"], paper_beam, float(res.tau[k]),
                         float(res.alpha_deg[k]), 0.004, res.theta[k])
    assert d is not None and d < 1e-3  # the beam rides B3 quasi-statically there


def test_rings_down_onto_static_B2(sim, paper_beam):
    """The final state is the static B2 at the final field, and the beam settles (theta_L
    within dynamics.SETTLE_TOL of the moving B2) after the snap's peak and no later than
    mode 1 of B2 at 120 deg rings down from an amplitude of pi: ln(pi / tol) / (zeta omega)
    = 16.0 tau for zeta omega = 0.081 * 6.18 (measured: 11.0 tau after the peak)."""
    from hmdyn.model.beam_model import BeamModel

    fs = sim.final_static
    assert fs["branch"] == "B2" and fs["match"] < 1e-6
    # final state vs the static B2 equilibrium at the final field: after the snap the hold
    # rings down for ~90 tau at a decay rate ~0.5/tau, far below round-off, so only the
    # Newton solve of the equilibrium and the solver's last steps remain (measured 7.8e-15;
    # held to 1e-12, where 1e-10 stood)
    assert fs["error"] < 1e-12
    th = statics.equilibrium(paper_beam, 120.0, 0.004, "B2", N=12)
    m = BeamModel.create(paper_beam.S, 12, c_visc=0.2, eta=0.01)  # near_fold's damping
    wn, zr = m.damping_ratios(th[1:-1], paper_beam.P(0.004), np.radians(120.0))
    ring_down = np.log(np.pi / dynamics.SETTLE_TOL) / (zr[0] * wn[0])
    peak = sim.snaps[0]["tau_peak"]
    assert sim.settle is not None and peak < sim.settle["tau"] < peak + ring_down


def test_settled_means_within_a_milliradian_from_then_on(sim):
    """docs/method.md: settling is where theta_L last leaves the band of 1e-3 rad around the
    branch it ends on. At every output time from then on theta_L is inside that band around
    the static B2 followed along the program (an independent continuation), and before it,
    after the snap, it was outside (issue 21: the old bound was computed from the code's own
    constant, so a band loosened 10x went through; measured: 3.0e-4 rad at most after, 0.76 rad
    at most before)."""
    r, tr, ts = sim.result, sim.tracks["B2"], sim.settle["tau"]
    assert dynamics.SETTLE_TOL == 1e-3  # the documented band
    ref = np.interp(r.tau, tr.tau, tr.theta_L)
    gap = np.abs(r.theta_L - ref)
    after = r.tau >= ts
    assert after.sum() > 100 and gap[after].max() <= 1e-3
    between = (r.tau > sim.snaps[0]["tau_peak"]) & (r.tau < ts)
    assert gap[between].max() > 1e-2


def test_the_snap_peak_is_the_largest_motion(sim):
    """tau_peak is where the kinetic energy is largest: against the maximum of the energy
    sampled 5e-5 tau apart from the solver's own interpolant around it (measured: on
    tau_peak's own sample; held to 1e-4, two samples)."""
    from hmdyn.dynamics.integrate import sample

    model, prog, _, _ = dynamics.build(near_fold())
    tp = sim.snaps[0]["tau_peak"]
    t = np.linspace(tp - 0.5, tp + 0.5, 20001)
    T = sample(model, prog, sim.result, t)["kinetic"]
    assert abs(t[int(np.argmax(T))] - tp) < 1e-4


def test_tracks_static_B3_away_from_the_fold(sim, paper_beam):
    r = sim.result
    grid = statics.BeamGrid(12)
    checked = 0
    for k in np.nonzero(r.alpha_deg > FOLD_ALPHA + 2.0)[0][::20]:
        sys_ = statics.Collocation(paper_beam, grid, alpha=np.radians(r.alpha_deg[k]))
        u = statics.newton(sys_, r.theta[k][1:-1], pstar_to_P(r.pstar[k], paper_beam.S))
        # the quasi-static lag of a ramp at 0.05 deg/tau: measured 3.1e-4 rad at most
        assert abs(grid.E[-1] @ u - r.theta_L[k]) < 1e-3
        checked += 1
    assert checked >= 5


def test_slower_ramp_snaps_closer_to_the_fold():
    a_fast = dynamics.simulate(near_fold(60.0)).snaps[0]["alpha_deg"]
    a_slow = dynamics.simulate(near_fold(400.0)).snaps[0]["alpha_deg"]
    assert a_fast < a_slow < FOLD_ALPHA


def test_cvode_and_ida_agree(sim):
    """Away from the snap the two histories agree to 1e-4 rad (measured 2e-5); inside its
    window the pointwise difference is the timing difference times the tip speed (7 rad/tau
    here), so only a loose bound holds there (measured 2.5e-3 rad, held to 1e-2). The snap
    onsets, located on each solver's own steps, agree to 1e-4 deg (measured 1.8e-5 deg: both
    are ~3e-5 deg from a tight run; 1e-3 stood here)."""
    ida = dynamics.simulate(near_fold(**{"numerics.integrator": "ida"}))
    r = sim.result
    assert ida.result.integrator == "ida"
    d = np.abs(ida.result.theta_L - r.theta_L)
    ts = sim.snaps[0]["tau"]
    window = (r.tau > ts - 10) & (r.tau < ts + 50)
    assert d[~window].max() < 1e-4
    assert d[window].max() < 1e-2
    assert abs(ida.snaps[0]["alpha_deg"] - sim.snaps[0]["alpha_deg"]) < 1e-4


@pytest.mark.parametrize("sign, branch", [(1.0, "B2"), (-1.0, "B3")])
def test_pitchfork_imperfection_picks_the_branch(paper_beam, sign, branch):
    """At 180 deg above the first pitchfork the imperfection's sign picks the bent branch;
    the run rests on it (a hold's samples are then the Newton root: measured 6e-15 from
    hmdyn's static, held to 1e-12 where 1e-6 stood) and its tip angle is the paper's
    shooting equilibrium of that sign (measured 4.7e-7: the N = 12 discretisation; 1e-6)."""
    from hmdyn.statics import shooting

    sc = loads(f"""
analysis: dynamics
beam: {{slenderness: 20.5}}
field:
  program: [{{tau: 0, alpha_deg: 180, pstar: 0.004}}, {{tau: 80, alpha_deg: 180, pstar: 0.004}}]
initial: {{imperfection: {sign * 1e-3}}}
model: {{damping: {{viscous: 0.3}}}}
numerics: {{N: 12}}
""", "pf.yaml")
    s = dynamics.simulate(sc)
    assert s.final_static["branch"] == branch and s.final_static["error"] < 1e-12
    assert [x["branch_to"] for x in s.snaps][-1] == branch
    assert np.sign(s.result.theta_L[-1]) == sign
    P = paper_beam.P(0.004)
    tips = shooting.shoot(shooting.all_equilibria(P, np.pi, paper_beam), P, np.pi,
                          paper_beam).theta[-1]
    shot = tips[np.argmax(tips)] if sign > 0 else tips[np.argmin(tips)]
    assert abs(s.result.theta_L[-1] - shot) < 1e-6


def test_result_file_contract_and_restart(tmp_path):
    sc = near_fold(40.0)
    out = orchestrator.run(sc, tmp_path, figures=True)
    with h5py.File(out.h5) as f:
        n_t, n_z = f["state/theta"].shape
        assert n_z == 13 and f["grid/zeta"].shape == (13,) and f["time/tau"].shape == (n_t,)
        for k in ("field/alpha_deg", "field/pstar", "state/theta_tau", "tip/theta_L", "tip/dx",
                  "tip/dy", "energy/kinetic", "energy/potential"):
            assert f[k].shape[0] == n_t
        for k in ("tau", "alpha_deg", "pstar", "branch_from", "branch_to"):
            assert k in f["events/snap"]
        assert list(f["events/snap/branch_from"].asstr()) == ["B3"]
        att = f["solver"].attrs
        for k in ("integrator", "N", "rtol", "atol", "n_steps", "n_rhs", "n_jac", "wall_time",
                  "success", "message"):
            assert k in att
        assert att["success"] and att["n_steps"] > 0 and att["wall_time"] > 0
        assert f.attrs["scenario"] == sc.text and "hmdyn_version" in f.attrs
        last = f["state/theta"][-1]
    assert all(p.exists() for p in out.figures)
    # continue from the file: the new run starts exactly where the old one ended
    src = out.h5
    sc2 = loads(f"""
analysis: dynamics
beam: {{slenderness: 20.5}}
field:
  program: [{{tau: 0, alpha_deg: 120, pstar: 0.004}}, {{tau: 5, alpha_deg: 120, pstar: 0.004}}]
initial: {{from: {src.name}}}
model: {{damping: {{viscous: 0.2}}}}
numerics: {{N: 12}}
""", str(tmp_path / "cont.yaml"))
    s2 = dynamics.simulate(sc2)
    assert np.max(np.abs(s2.result.theta[0] - last)) < 1e-12


def test_missing_branch_and_bad_restart_are_user_errors(tmp_path, capsys):
    bad = tmp_path / "b.yaml"
    bad.write_text("""analysis: dynamics
beam: {slenderness: 20.5}
field:
  program: [{tau: 0, alpha_deg: 170, pstar: 0.001}, {tau: 5, alpha_deg: 170, pstar: 0.001}]
initial: {branch: B3}
""")
    assert cli.main(["run", str(bad), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "initial.branch" in err and "B3 does not exist" in err
    bad.write_text(bad.read_text().replace("{branch: B3}", "{from: nothing.h5}"))
    assert cli.main(["run", str(bad), "-o", str(tmp_path / "o")]) == 2
    assert "initial.from" in capsys.readouterr().err
    assert not (tmp_path / "o" / "b.h5").exists()


def test_solver_failure_reports_where_and_what_to_try(tmp_path, capsys, monkeypatch):
    from hmdyn.dynamics import integrate

    sc = tmp_path / "f.yaml"
    sc.write_text(near_fold(40.0).text)
    real = integrate.SolverOptions

    def starved(**kw):  # a budget no run can meet
        return real(**kw, max_num_steps=2)

    monkeypatch.setattr(integrate, "SolverOptions", starved)
    rc = cli.main(["run", str(sc), "-o", str(tmp_path / "o"), "-q"])
    err = capsys.readouterr().err
    assert rc == 3
    assert "tau =" in err and "alpha =" in err and "P* =" in err and "Try:" in err
    # nothing is written: the scenario is the only file anywhere under tmp_path
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == ["f.yaml"]


def test_scenario_defaults_are_the_model_defaults():
    from hmdyn.model import beam_model as model

    sc = near_fold()
    d = make_scene(numerics__N=12)
    assert sc.model.damping.viscous == 0.2  # near_fold's own, not the default
    assert d.get("model.damping.viscous") == model.DEFAULT_C_VISC
    assert d.get("model.damping.kelvin_voigt") == model.DEFAULT_ETA
    assert dynamics.DEFAULTS["N"] == model.DEFAULT_N


@pytest.fixture(scope="module")
def flagship():
    from pathlib import Path

    from hmdyn.scenario import load

    return load(Path(__file__).parent.parent / "scenarios" / "ramp_alpha.yaml")


def test_flagship_cvode_and_ida_agree(flagship):
    """The README's main job: B3 -> B2 after the static fold, with both integrators."""
    cv = dynamics.simulate(flagship)
    ida = dynamics.simulate(loads(flagship.text.replace("integrator: cvode", "integrator: ida"),
                                  "ida.yaml"))
    for s in (cv, ida):
        assert [(x["branch_from"], x["branch_to"]) for x in s.snaps] == [("B3", "B2")]
        fold = s.tracks["B3"].fold["alpha_deg"]
        assert fold == pytest.approx(FOLD_ALPHA, abs=1e-6)  # N = 16: measured 8.6e-8 off
        assert fold - 2.0 < s.snaps[0]["alpha_deg"] < fold
        assert s.final_static["branch"] == "B2" and s.final_static["error"] < 1e-6
    # away from the snap the two histories agree to a few times their tolerances (measured
    # 2.2e-7 rad at worst on both BLAS kernels; held to 2e-6, where 3e-4 stood); the snap
    # instant, after a slow passage through the fold, located on each solver's steps, within
    # the two runs' own onset estimates together (5.0e-6 and 5.8e-6 deg): measured 9.2e-7 deg,
    # held to 1e-5 (1e-3 stood)
    t = cv.result.tau
    away = np.abs(t - cv.snaps[0]["tau"]) > 20.0
    assert np.max(np.abs(cv.result.theta_L - ida.result.theta_L)[away]) < 2e-6
    assert abs(cv.snaps[0]["alpha_deg"] - ida.snaps[0]["alpha_deg"]) < 1e-5


def test_error_estimate_covers_the_snap_angle_against_a_tight_run(sim):
    """The onset angle's a-posteriori estimate (the rtol/10 rerun) against its true error, the
    difference to a run at rtol 1e-10 on the same grid (N = 12; not the run against itself).
    An rtol/10 rerun sees about 0.9 of a first-order error: measured 0.79 of it (CVODE), so
    within a factor 2 either way; and the error is far above the tight run's own (~1e-8 deg)."""
    ref = dynamics.simulate(near_fold(**{
        "numerics.rtol": 1e-10, "numerics.atol": 1e-12, "numerics.error_estimate": False}))
    true = abs(sim.snaps[0]["alpha_deg"] - ref.snaps[0]["alpha_deg"])
    est = sim.estimates["onset_alpha_deg"]
    assert 1e-6 < true < 1e-3  # measured 3.1e-5 deg: resolved, and well below 1e-3 deg
    assert 0.5 * true < est < 2.0 * true
    # the snap part of the accuracy (rad of alpha) covers the onset angle too
    assert sim.estimates["snap"] >= np.radians(est)


def test_error_estimate_tracks_the_true_time_integration_error(sim):
    """The rtol/10 rerun's estimate against the error to a tight reference on the same grid
    (N = 12). Away from the snap window it is the true error to 1 % (measured true/estimate
    1.004 on the SkylakeX kernel, 1.009 on Haswell; asserted within 0.8-1.25); the largest
    difference over the run sits inside the window (the snap's timing error times the tip
    speed) and is estimated less well (measured 1.26 and 1.38; asserted 0.7-2)."""
    ref = dynamics.simulate(near_fold(**{
        "numerics.rtol": 1e-10, "numerics.atol": 1e-12, "numerics.error_estimate": False}))
    d = np.abs(sim.result.theta_L - ref.result.theta_L)
    est = sim.error_estimate
    assert np.isfinite(est) and est > 0
    assert 0.7 < d.max() / est < 2.0
    tau = sim.result.tau
    away = np.ones(tau.shape, bool)
    for a, b in dynamics.snap_windows(sim.result, sim.snaps):
        away &= (tau < a) | (tau > b)
    assert 0.8 < d[away].max() / sim.estimates["smooth"] < 1.25
    assert np.isnan(ref.error_estimate)  # switched off


def test_snap_events_do_not_depend_on_the_output_grid():
    """Onset, peak and settling come from the solver's steps, whose sequence does not depend
    on output.every (the grid does not even group them: that is done on the steps too):
    every 0.5, 0.02 and 20 (longer than the whole snap) give the same events to the last bit
    (measured identical on both BLAS kernels: the same steps, the same root finding; the
    issue's bound, 1e-4 deg, stood here)."""
    a, b, c = (dynamics.simulate(near_fold(**{"numerics.error_estimate": False,
                                              "output.every": e}))
               for e in (0.5, 0.02, 20))
    assert c.snaps[0]["alpha_deg"] == a.snaps[0]["alpha_deg"]
    sa, sb = a.snaps[0], b.snaps[0]
    assert (sa["alpha_deg"], sa["tau"], sa["tau_peak"]) == (sb["alpha_deg"], sb["tau"],
                                                            sb["tau_peak"])
    assert a.settle["tau"] == b.settle["tau"]
    # the old rule (first output past the threshold) was off by up to one output spacing
    assert sa["tau"] % 0.5 != 0.0


def test_snap_window_holds_dense_samples(tmp_path):
    """The result file holds the snap window at the solver's steps plus samples at 1/64 of
    the first-mode period, whatever output.every is (here 0.5, ~1/3 of that period)."""
    out = orchestrator.run(near_fold(40.0), tmp_path, figures=False)
    with h5py.File(out.h5) as f:
        w = f["windows/w00"]
        tau = w["tau"][:]
        assert w["theta"].shape == (tau.size, 13) and w["theta_L"].shape == (tau.size,)
        assert np.all(np.diff(tau) > 0)
        assert w.attrs["spacing"] < 0.5 / 10  # at least ten samples per output interval
        snap = f["events/snap/tau"][0]
        assert tau[0] <= snap <= tau[-1]
        # the dense samples agree with the regular outputs where both exist (the window's
        # ends, at least: it starts and ends on output times)
        t_out = f["time/tau"][:]
        common = np.intersect1d(t_out, tau)
        k = np.searchsorted(t_out, common)
        j = np.searchsorted(tau, common)
        assert common.size >= 2
        assert np.max(np.abs(f["tip/theta_L"][k] - w["theta_L"][j])) < 1e-12
    # the figures and the GIF read one merged, strictly increasing history: every output and
    # every window sample, each once
    from hmdyn.results import io, plots_dynamic

    tree = io.read_tree(out.h5)
    h = plots_dynamic.history(tree)
    t_all = h["time"]["tau"]
    assert t_all.size == tree["time"]["tau"].size + tau.size - common.size
    assert np.all(np.diff(t_all) > 0)
    for grp, key in (("tip", "theta_L"), ("state", "theta"), ("field", "alpha_deg")):
        assert len(h[grp][key]) == t_all.size
    inside = (t_all >= tau[0]) & (t_all <= tau[-1])
    # inside the window: its samples and the outputs there, nothing else
    assert np.array_equal(t_all[inside], np.union1d(tau, t_out[(t_out >= tau[0]) &
                                                          (t_out <= tau[-1])]))


def test_overdamped_flow_snaps_at_the_same_fold():
    """inertia: none carries no kinetic energy; its snap is still found, after the same fold,
    and the flow rests on B2 (measured 3.8e-15 from the static equilibrium; 1e-6 stood)."""
    sc = near_fold(**{"model.inertia": "none"})
    s = dynamics.simulate(sc)
    assert [(x["branch_from"], x["branch_to"]) for x in s.snaps] == [("B3", "B2")]
    assert 120.0 < s.snaps[0]["alpha_deg"] < FOLD_ALPHA
    assert s.final_static["error"] < 1e-12


def test_ring_down_schedule_keeps_the_onset_and_the_settled_state():
    """SolverOptions.relax loosens the tolerances only after the kinetic energy's peak, so the
    onset (before the peak) moves by round-off of the restarts only (measured 1e-8 deg; the
    issue's bound 1e-4 deg), the run costs fewer steps (measured 5015 against 9132 at relax
    1000, N = 12, rtol 1e-8), the relaxed span lies inside the snap's window, and the state
    the ring-down settles on is the same to round-off (measured 5e-15 rad)."""
    from dataclasses import replace

    from hmdyn.dynamics.integrate import integrate

    sc = near_fold(**{"numerics.rtol": 1e-8, "numerics.atol": 1e-10})
    model, prog, opts, N = dynamics.build(sc)
    th0, _, _ = dynamics.initial_state(sc, N)
    plain, relaxed = (integrate(model, prog, th0[1:-1], tau_end=300.0, every=0.5,
                                options=replace(opts, relax=f)) for f in (1.0, 1000.0))
    a, b = (dynamics.locate_snaps(model, prog, r)[0] for r in (plain, relaxed))
    assert abs(a["alpha_deg"] - b["alpha_deg"]) < 1e-4
    assert relaxed.n_steps < 0.7 * plain.n_steps
    t0, t1 = dynamics.snap_windows(plain, [a])[0]
    assert 0 < relaxed.relaxed_tau < t1 - a["tau_peak"]
    assert plain.relaxed_tau == 0.0
    assert np.max(np.abs(plain.theta[-1] - relaxed.theta[-1])) < 1e-12


@pytest.mark.parametrize("angles, same", [
    ((180, 110), True), ((40, 180), True), ((180, 180), True), ((0, 90), True),
    ((170, 190), False), ((180, 200), False), ((190, 350), True), ((200, 360), True),
    ((-10, 10), False), ((540, 400), True)])
def test_names_carry_along_a_program_only_within_a_half_turn(angles, same):
    """A branch's name carries along the field program only where the diagrams name branches
    alike: off 0/180 deg the names of (180, 360) deg are the mirror of (0, 180) deg's, and at
    exactly 180 deg they continue those below (B2 at 180 deg is the upper pitchfork half, the
    limit of B2 below, the limit of B3 above): a program through 180 deg is named by diagrams."""
    from hmdyn.dynamics.simulation import _one_naming

    assert _one_naming(angles) is same


@pytest.mark.parametrize("alpha_deg", [90.0, 180.0])
def test_a_field_raised_from_zero_names_its_branch_without_a_diagram(paper_beam, monkeypatch,
                                                                      alpha_deg):
    """A run whose field rises from P* = 0 (the straight beam, the only equilibrium without a
    field) names the branch it settles on by following it back there: the branch through the
    straight beam, B2 (at 90 deg; B1, the straight beam itself, at 180 deg below the first
    pitchfork), with no diagram computed; the diagram at the final field
    (hmdyn.statics.closest_branch, the reference) names it the same."""
    import importlib

    equilibria = importlib.import_module("hmdyn.statics.equilibria")
    calls = []
    real = equilibria.branch_diagram
    monkeypatch.setattr(equilibria, "branch_diagram",
                        lambda *a, **k: calls.append(a[1]) or real(*a, **k))
    run = dynamics.simulate(make_scene({
        "field.program": [{"tau": 0, "alpha_deg": alpha_deg, "pstar": 0.0},
                          {"tau": 20, "alpha_deg": alpha_deg, "pstar": 0.0008},
                          {"tau": 40, "alpha_deg": alpha_deg, "pstar": 0.0008}],
        "initial": {"imperfection": 0.01}, "numerics.N": 12, "numerics.error_estimate": False,
        "output.every": 0.5}, "rise.yaml"))
    assert calls == []
    res = run.result
    want = statics.closest_branch(paper_beam, alpha_deg, 0.0008, res.theta[-1])[0]
    assert run.final_static["branch"] == want == ("B2" if alpha_deg == 90.0 else "B1")


def test_across_180_deg_the_diagrams_name_the_states(paper_beam):
    """A field turned through 180 deg (170 -> 200 deg on B2): the diagrams' names are mirrored
    across 180 deg, so no followed branch carries its name there, and the branch settled on is
    named by the diagram at the final field (hmdyn.statics.closest_branch, the reference): the
    beam that followed B2 ends on what the diagram at 200 deg calls B3."""
    run = dynamics.simulate(make_scene({
        "field.program": [{"tau": 0, "alpha_deg": 170, "pstar": 0.004},
                          {"tau": 100, "alpha_deg": 200, "pstar": 0.004},
                          {"tau": 150, "alpha_deg": 200, "pstar": 0.004}],
        "initial": {"branch": "B2"}, "numerics.N": 12, "numerics.error_estimate": False,
        "output.every": 0.5}, "cross.yaml"))
    res = run.result
    want = statics.closest_branch(paper_beam, 200.0, 0.004, res.theta[-1])[0]
    assert run.final_static["branch"] == want == "B3"


def _ends_at(end: float):
    """B3 at 130 deg turned to 125.1 deg (just past its fold, FOLD_ALPHA) in 200 tau, then held
    until ``end``: the snap to B2 starts a few tau after tau 200 and peaks near tau 205."""
    return make_scene({"field.program[1].alpha_deg": 125.1, "field.program[2].alpha_deg": 125.1,
                       "field.program[2].tau": end, "numerics.error_estimate": False})


def test_a_run_that_ends_mid_snap_reports_no_snap_but_the_transition_it_ends_in():
    """A run cut off mid-transition knows neither the snap's peak nor where it lands: it
    reports no snap (it reported B3 -> B2 with an onset at tau 13, 183 tau before the fold,
    from a threshold set by the motion at the end) but the unfinished transition and the fold
    it passed. The onset of the same snap held long enough lies after the fold, which the
    program reaches at tau 200 (130 - FOLD_ALPHA) / 4.9 = 196.605 (FOLD_ALPHA by shooting)."""
    tau_fold = 200.0 * (130.0 - FOLD_ALPHA) / (130.0 - 125.1)
    rising = dynamics.simulate(_ends_at(201.0))  # the motion still grows at the last step
    assert rising.snaps == []
    u = rising.unfinished
    assert u["branch_from"] == "B3" and u["nearest"] is None and u["tau"] == 201.0
    assert abs(u["fold"]["tau"] - tau_fold) < 2e-5  # measured 4.0e-6 tau: N = 16 is 8.6e-8 deg off
    line = dynamics.unfinished_line(u, _ends_at(201.0))
    assert line.startswith("unfinished transition") and "field.program" in line
    flight = dynamics.simulate(_ends_at(210.0))  # past the peak, still ringing about B2
    assert flight.snaps == [] and flight.unfinished["nearest"][0] == "B2"
    assert flight.unfinished["nearest"][1] > 0.05  # measured 0.074 rad: not yet on B2
    held = dynamics.simulate(_ends_at(300.0))
    assert held.unfinished is None
    assert [(s["branch_from"], s["branch_to"]) for s in held.snaps] == [("B3", "B2")]
    assert tau_fold < held.snaps[0]["tau"] < 210.0  # measured 204.86: 8.3 tau after the fold
