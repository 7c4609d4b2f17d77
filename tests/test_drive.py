"""Lab fields: the analytic oscillation and the tabulated drive of a field program, their
scenario keys and refusals, the pre-flight of a drive, and the periodic response, each against
an expectation written here (the drive's closed form, scipy's spline, the linearised beam of
tests/reference_fd.py, the fundamental of a piecewise-linear sine)."""

import pickle
import subprocess
import sys

import numpy as np
import pytest
from reference_fd import FDBeam, natural_frequencies, richardson, tip_transfer

from hmdyn.dynamics.field import DriveTable, FieldProgram, Oscillation
from hmdyn.scenario import ScenarioError, loads
from hmdyn.scenario.preflight import preflight

HMDYN = [sys.executable, "-m", "hmdyn"]
S = 12.0 * 20.5 * 20.5  # the paper's beam, L/h = 20.5 (Eq. 15)


def _err(text, source="d.yaml", pre=False) -> str:
    with pytest.raises(ScenarioError) as exc:
        sc = loads(text, source=source)
        if pre:
            preflight(sc)
    msg = str(exc.value)
    assert "\n" not in msg and "Traceback" not in msg
    return msg


# --- the program's drive -------------------------------------------------------------------
def test_an_oscillation_adds_its_sine_and_restarts_only_where_the_slope_jumps():
    """alpha = base + A e sin(2 pi f (tau - start) + phi), e rising as (1 - cos(pi s / R)) / 2
    over R = ramp_periods / f, written out here; a ramped start adds no restart, an unramped
    start after tau = 0 one; each piece the integrators evaluate equals the program."""
    base = [(0, 120, 0.004), (30, 125, 0.005)]
    osc = Oscillation(alpha_deg=0.5, pstar=0.001, frequency=0.4, phase_deg=30.0, start=2.0,
                      ramp_periods=1.5)
    prog = FieldProgram(base, osc)
    t = np.linspace(0.0, 40.0, 801)
    s = t - 2.0
    R = 1.5 / 0.4
    e = np.where(s < 0, 0.0, np.where(s < R, 0.5 - 0.5 * np.cos(np.pi * np.clip(s, 0, R) / R),
                                      1.0))
    wave = e * np.sin(2 * np.pi * 0.4 * s + np.radians(30.0))
    a_base = np.interp(t, [0, 30], [120, 125])
    p_base = np.interp(t, [0, 30], [0.004, 0.005])
    # one rounding of each sum and product (the closed form is evaluated in another order)
    assert np.allclose(prog.alpha_deg(t), a_base + 0.5 * wave, rtol=0, atol=1e-13)
    assert np.allclose(prog.pstar(t), p_base + 0.001 * wave, rtol=0, atol=1e-16)
    assert np.array_equal(prog.breakpoints, [0.0, 30.0])  # the envelope is C1: no restart
    unramped = FieldProgram(base, Oscillation(alpha_deg=0.5, frequency=0.4, start=2.0))
    assert np.array_equal(unramped.breakpoints, [0.0, 2.0, 30.0])
    for p in (prog, unramped):
        for k in range(p.breakpoints.size):
            piece = p.piece(k, S)
            t0 = p.breakpoints[k]
            t1 = p.breakpoints[k + 1] if k + 1 < p.breakpoints.size else 40.0
            for tt in np.linspace(t0, t1, 9):
                P, a = piece.field(float(tt))
                assert P == pytest.approx(S / 3 * float(p.pstar(tt)), rel=1e-14, abs=1e-15)
                assert a == pytest.approx(np.radians(float(p.alpha_deg(tt))), rel=1e-14)
    # the drive's phase (deg, in [0, 360)), nan before its start
    ph = prog.drive_phase_deg(np.array([1.0, 2.0, 3.0]))
    assert np.isnan(ph[0]) and ph[1] == pytest.approx(30.0, rel=1e-14)
    assert ph[2] == pytest.approx((360 * 0.4 * 1.0 + 30.0) % 360.0, rel=1e-13)
    assert pickle.loads(pickle.dumps(prog)) == prog
    assert np.isnan(FieldProgram(base).drive_phase_deg(1.0))  # no oscillation, no phase


def test_a_drive_table_is_scipy_s_not_a_knot_cubic_and_needs_no_restart():
    """The table's field between samples is the not-a-knot cubic spline through them (scipy's
    CubicSpline here as the reference), held after the last sample; the integrators' piece
    evaluates the same cubic (to round-off); one piece for the whole table."""
    from scipy.interpolate import CubicSpline

    tau = np.array([0.0, 0.7, 1.5, 2.0, 3.1, 4.0])
    alpha = np.array([120.0, 121.0, 119.5, 120.2, 122.0, 120.0])
    pstar = np.array([0.004, 0.0042, 0.0039, 0.0041, 0.004, 0.0043])
    prog = FieldProgram((), table=DriveTable(tuple(tau), tuple(alpha), tuple(pstar)))
    tq = np.linspace(0.0, 5.0, 211)
    ref_a = CubicSpline(tau, alpha)(np.minimum(tq, 4.0))
    ref_p = CubicSpline(tau, pstar)(np.minimum(tq, 4.0))
    assert np.allclose(prog.alpha_deg(tq), ref_a, rtol=0, atol=1e-12)
    assert np.allclose(prog.pstar(tq), ref_p, rtol=0, atol=1e-15)
    assert np.array_equal(prog.breakpoints, [0.0, 4.0]) and prog.end == 4.0
    assert prog.track_points is None
    piece = prog.piece(0, S)
    for i in np.random.default_rng(1).permutation(tq.size):  # the solver steps back, too
        P, a = piece.field(float(tq[i]))
        assert a == pytest.approx(np.radians(ref_a[i]), rel=1e-13)
        assert P == pytest.approx(S / 3 * ref_p[i], rel=1e-12)
    with pytest.raises(ValueError, match="not with a drive table"):
        FieldProgram((), Oscillation(frequency=1.0), DriveTable((0, 1), (0, 0), (0, 0)))


# --- the scenario keys ---------------------------------------------------------------------
PHYS = "beam: {physical: {L: 0.0205, h: 0.001, E: 900000.0, Br: 0.1, rho: 1100.0}}\n"
DYN = "analysis: dynamics\ninitial: {branch: B2}\n"


def _T0():
    """sqrt(rho A L^4 / (E I)) with A = b h, I = b h^3 / 12 (a rectangle; b cancels)."""
    b, h, L = 0.003, 0.001, 0.0205
    return np.sqrt(1100.0 * (b * h) * L**4 / (900000.0 * b * h**3 / 12.0))


def test_si_breakpoints_and_oscillation_convert_with_the_beam():
    """t_s / T0 -> tau, Ba -> P* = |B0r| |Ba| / (G mu0) (G = E / 3, mu0 = 4 pi 1e-7, hmdyn's
    constant), Hz * T0 -> cycles per tau, start_s / T0 -> tau, all against the formulas here;
    one rounding of each product (the formulas are evaluated in another order)."""
    G, mu0 = 900000.0 / 3.0, 4e-7 * np.pi
    sc = loads(DYN + PHYS + "field:\n  program:\n    - {t_s: 0, alpha_deg: 120, Ba_mT: 15}\n"
               "    - {t_s: 0.5, alpha_deg: 120, Ba_mT: 15}\n"
               "  oscillation: {alpha_deg: 0.5, Ba_T: 0.001, frequency_hz: 20, start_s: 0.05,"
               " ramp_periods: 2}\n")
    b = sc.field.program[1]
    assert b.tau == pytest.approx(0.5 / _T0(), rel=4e-16)
    assert b.pstar == pytest.approx(0.1 * 15e-3 / (G * mu0), rel=4e-16)
    o = sc.field.oscillation
    assert o.frequency == pytest.approx(20.0 * _T0(), rel=4e-16)
    assert o.start == pytest.approx(0.05 / _T0(), rel=4e-16)
    assert o.pstar == pytest.approx(0.1 * 1e-3 / (G * mu0), rel=4e-16)
    assert (o.alpha_deg, o.ramp_periods, o.phase_deg) == (0.5, 2.0, 0.0)


@pytest.mark.parametrize("field, where, words", [
    ("  program: [{tau: 0, alpha_deg: 120, pstar: 0.004}, {t_s: 1, alpha_deg: 120, "
     "pstar: 0.004}]\n", "field.program[1].t_s", "mixes units in one program (t_s after tau)"),
    ("  program: [{tau: 0, alpha_deg: 120, pstar: 0.004}, {tau: 1, alpha_deg: 120, "
     "Ba_mT: 15}]\n", "field.program[1].Ba_mT", "mixes units in one program (Ba_mT after "
     "pstar)"),
    ("  program: [{tau: 0, alpha_deg: 120, pstar: 0.004}, {tau: 1, alpha_deg: 120, pstar: "
     "0.004}]\n  oscillation: {alpha_deg: 1}\n", "field.oscillation", "missing frequency"),
    ("  program: [{tau: 0, alpha_deg: 120, pstar: 0.004}, {tau: 1, alpha_deg: 120, pstar: "
     "0.004}]\n  oscillation: {alpha_deg: 1, frequency: 1, frequency_hz: 2}\n",
     "field.oscillation", "give only one of frequency, frequency_hz"),
    ("  program: [{tau: 0, alpha_deg: 120, pstar: 0.004}, {tau: 1, alpha_deg: 120, pstar: "
     "0.004}]\n  oscillation: {pstar: 0.005, frequency: 1}\n", "field.oscillation.pstar",
     "P* would turn negative"),
    ("  program: [{tau: 0, alpha_deg: 120, pstar: 0.004}, {tau: 1, alpha_deg: 120, pstar: "
     "0.004}]\n  oscillation: {alpha_deg: 1, frequency: 1, start: 1}\n",
     "field.oscillation.start", "not before the program ends"),
    ("  program: [{tau: 0, alpha_deg: 120, pstar: 0.004}, {tau: 1, alpha_deg: 120, pstar: "
     "0.004}]\n  table: drive.csv\n", "field.table", "give field.program or field.table"),
])
def test_a_drive_mistake_is_one_line_naming_the_key(field, where, words):
    msg = _err(DYN + "beam: {slenderness: 20.5}\nfield:\n" + field)
    assert f"d.yaml: {where}: " in msg and words in msg, msg


def test_si_keys_need_the_physical_beam_and_its_density():
    prog = ("field:\n  program:\n    - {t_s: 0, alpha_deg: 120, pstar: 0.004}\n"
            "    - {t_s: 1, alpha_deg: 120, pstar: 0.004}\n")
    msg = _err(DYN + "beam: {slenderness: 20.5}\n" + prog)
    assert "field.program[0].t_s: t_s needs beam.physical" in msg
    msg = _err(DYN + PHYS.replace(", rho: 1100.0", "") + prog)
    assert "field.program[0].t_s: t_s needs beam.physical.rho" in msg
    osc = prog.replace("t_s", "tau") + "  oscillation: {alpha_deg: 1, frequency_hz: 5}\n"
    assert "field.oscillation.frequency_hz: frequency_hz needs beam.physical" in _err(
        DYN + "beam: {slenderness: 20.5}\n" + osc)


def test_the_pre_flight_refuses_an_aliased_output_and_a_drive_beyond_the_step_budget():
    """Outputs coarser than a period / 8 would alias the drive; 2e6 periods at 5 steps each
    (the floor of the pre-flight) exceed the 5e6-step budget: both refused before any work."""
    prog = ("beam: {slenderness: 20.5}\nfield:\n  program:\n"
            "    - {tau: 0, alpha_deg: 120, pstar: 0.004}\n"
            "    - {tau: 100, alpha_deg: 120, pstar: 0.004}\n")
    msg = _err(DYN + prog + "  oscillation: {alpha_deg: 1, frequency: 1}\n", pre=True)
    assert "output.every = 1.0: samples the drive (period 1 tau" in msg and "<= period / 8" in msg
    msg = _err(DYN + prog + "  oscillation: {alpha_deg: 1, frequency: 20000.0}\n"
               "output: {every: 5.0e-6}\nlimits: {memory_gib: 1000, output_gib: 1000}\n",
               pre=True)
    assert "field.oscillation.frequency = 20000" in msg and "spans 2e+06 drive periods" in msg
    preflight(loads(DYN + prog + "  oscillation: {alpha_deg: 1, frequency: 1}\n"
                    "output: {every: 0.125}\n"))  # 8 outputs a period: allowed


# --- the table file ------------------------------------------------------------------------
TABLE_SCENE = DYN + "beam: {slenderness: 20.5}\nfield: {table: drive.csv}\n"


@pytest.mark.parametrize("text, words", [
    ("tau,alpha_deg,pstar\n0,120,0.004\n", "1 rows (allowed: at least two"),
    ("tau,alpha_dg,pstar\n0,120,0.004\n1,120,0.004\n",
     "line 1 (the header), column 2: 'alpha_dg' is not a column; did you mean alpha_deg?"),
    ("tau,t_s,alpha_deg,pstar\n0,0,120,0.004\n1,1,120,0.004\n",
     "give exactly one of tau, t_s (got tau, t_s)"),
    ("# a comment\ntau,alpha_deg,pstar\n0,120,0.004\n1,abc,0.004\n",
     "row 2 (line 4), column alpha_deg: 'abc' is not a finite number"),
    ("tau,alpha_deg,pstar\n0,120,0.004\n1,120\n", "row 2 (line 3): 2 values, the header names 3"),
    ("tau,alpha_deg,pstar\n0.5,120,0.004\n1,120,0.004\n", "row 1 (line 2), column tau: 0.5"),
    ("tau,alpha_deg,pstar\n0,120,0.004\n1,120,0.004\n1,121,0.004\n",
     "row 3 (line 4), column tau: 1 is not after the previous row's 1"),
    ("tau,alpha_deg,pstar\n0,120,0.004\n1,120,-0.001\n", "row 2 (line 3), column pstar: -0.001"),
    ("tau,alpha_deg,pstar\n0,120,0.0\n1,120,0.0001\n2,120,0.01\n3,120,0.0\n4,120,0.0\n",
     "dips to P* ="),
    ("tau,alpha_deg,Ba_mT\n0,120,15\n1,120,15\n", "column Ba_mT needs beam.physical"),
])
def test_a_table_mistake_is_one_line_naming_the_file_row_and_column(tmp_path, text, words):
    (tmp_path / "drive.csv").write_text(text)
    msg = _err(TABLE_SCENE, source=str(tmp_path / "d.yaml"), pre=True)
    assert f"field.table: {tmp_path / 'drive.csv'}: " in msg and words in msg, msg


def test_a_table_that_is_missing_or_not_text_is_refused_by_hmdyn_check(tmp_path):
    (tmp_path / "d.yaml").write_text(TABLE_SCENE)
    r = subprocess.run([*HMDYN, "check", str(tmp_path / "d.yaml")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "no such file" in r.stderr
    (tmp_path / "drive.csv").write_bytes(b"tau,alpha_deg,pstar\n0,1\x00,2\n")
    r = subprocess.run([*HMDYN, "check", str(tmp_path / "d.yaml")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "not UTF-8 text" in r.stderr and "Traceback" not in r.stderr


def test_a_table_drive_in_si_runs_like_its_breakpoints(tmp_path):
    """A table in t_s and Ba_mT whose samples lie on a line is that line (the not-a-knot cubic
    through collinear samples is the line): the run equals the run of the two breakpoints
    (both one piece; at rtol 1e-9 their steps part by the cubic's round-off, measured
    6.6e-10 rad apart, held to 1e-8: the solver's error at that tolerance); the start on B3
    takes the table's first row; the file holds the samples and the file's SHA-256."""
    import hashlib

    from hmdyn.analyses import dynamic_run, dynamics

    T0 = _T0()
    t_end = float(40.0 * T0)
    rows = "\n".join(f"{float(t)!r},{float(a)!r},15" for t, a in zip(np.linspace(0, t_end, 9),
                                                       np.linspace(130, 126, 9), strict=True))
    text = f"t_s,alpha_deg,Ba_mT\n{rows}\n"
    (tmp_path / "drive.csv").write_text(text)
    common = (DYN.replace("B2", "B3") + PHYS
              + "numerics: {N: 12, rtol: 1.0e-9, atol: 1.0e-11, error_estimate: false}\n")
    sc = loads(common + "field: {table: drive.csv}\n", source=str(tmp_path / "t.yaml"))
    sc_bp = loads(common + f"field:\n  program:\n    - {{t_s: 0, alpha_deg: 130, Ba_mT: 15}}\n"
                  f"    - {{t_s: {t_end!r}, alpha_deg: 126, Ba_mT: 15}}\n")
    a = dynamic_run.simulate(sc)
    b = dynamic_run.simulate(sc_bp)
    assert a.result.tau[-1] == pytest.approx(40.0, rel=1e-14)
    assert np.max(np.abs(a.result.theta_L - b.result.theta_L)) < 1e-8
    tree = dynamics.tree(a, sc)
    assert tree["field"]["table"]["@attrs"]["sha256"] == hashlib.sha256(text.encode()).hexdigest()
    assert tree["field"]["table"]["alpha_deg"][-1] == 126.0


# --- the periodic response -----------------------------------------------------------------
def test_the_harmonic_fit_recovers_a_known_signal():
    """mean + a sin(psi + phase) + a harmonic, sampled 64 times a period over 3 periods: the
    fit is exact for the fundamental (round-off)."""
    from hmdyn.dynamics.response import harmonic

    psi = 2 * np.pi * np.arange(192) / 64 + 0.3
    x = 1.2 + 0.05 * np.sin(psi - 0.7) + 0.01 * np.sin(3 * psi)
    mean, amp, ph = harmonic(x, psi)
    assert (mean, amp, ph) == pytest.approx((1.2, 0.05, np.degrees(-0.7)), rel=1e-13)


@pytest.fixture(scope="module")
def b2_120():
    """B2 at 120 deg, P* = 0.004, default damping, on the FD grids n = 128, 256."""
    P, a = S * 0.004 / 3, np.radians(120.0)
    out = {}
    for n in (128, 256):
        b = FDBeam(S, n)
        out[n] = (b, b.equilibrium(1.7 * np.sin(0.5 * np.pi * b.zeta[1:]), P, a))
    return P, a, out


def test_the_first_natural_frequency_of_b2_is_the_linearised_beam_s(b2_120):
    """omega1 of B2 at 120 deg, P* = 0.004 by hmdyn's model (N = 16) against the finite-
    difference linearisation (Richardson n = 128/256): measured 3.5e-9 relative, held to 1e-7
    (Richardson's residual is about 1e-8 there)."""
    from hmdyn import statics
    from hmdyn.model.beam_model import BeamModel
    from hmdyn.model.physics import Beam

    P, a, fd = b2_120
    w1 = richardson(*(natural_frequencies(b, th, P, a)[0] for b, th in fd.values()))
    beam = Beam(S)
    th = statics.equilibrium(beam, 120.0, 0.004, "B2", N=16)
    w = BeamModel.create(S, 16).frequencies(th[1:-1], beam.P(0.004), a)[0]
    assert w == pytest.approx(w1, rel=1e-7)


@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0])
def test_small_amplitude_steady_response_is_the_linearised_beam_s(b2_120, ratio):
    """A 0.05-deg oscillation of alpha around B2 at 120 deg, P* = 0.004, below, at and above the
    first natural frequency: the steady amplitude and phase of theta_L against the transfer
    function of the linearised beam, (H - w^2 M + i w C)^-1 g of tests/reference_fd.py
    (the statics' stiffness, the mass operator and damping of Eq. 16b, finite differences,
    Richardson n = 128/256). Measured: amplitudes within 2.7e-7, 1.1e-6, 6.8e-8 relative,
    phases within 2.1e-5, 2.3e-4, 9.2e-5 deg (integration at rtol 1e-9; the nonlinear terms
    at this amplitude are smaller); held to 2e-5 and 2e-3 deg."""
    from hmdyn.analyses import dynamic_run

    P, a, fd = b2_120
    w1 = richardson(*(natural_frequencies(b, th, P, a)[0] for b, th in fd.values()))
    w = ratio * w1
    X = richardson(*(tip_transfer(b, th, P, a, w) for b, th in fd.values()))
    f = w / (2 * np.pi)
    sc = loads(DYN + "beam: {slenderness: 20.5}\nfield:\n  program:\n"
               "    - {tau: 0, alpha_deg: 120, pstar: 0.004}\n"
               f"    - {{tau: {float(40 / f)!r}, alpha_deg: 120, pstar: 0.004}}\n"
               f"  oscillation: {{alpha_deg: 0.05, frequency: {float(f)!r}}}\n"
               f"numerics: {{N: 16, rtol: 1.0e-9, atol: 1.0e-13, error_estimate: false}}\n"
               f"output: {{every: {float(1 / f / 16)!r}}}\n")
    rs = dynamic_run.simulate(sc).response
    assert rs["periodic"] and rs["fit_periods"] == 4
    assert rs["amplitude"] == pytest.approx(abs(X) * np.radians(0.05), rel=2e-5)
    assert rs["phase_deg"] == pytest.approx(np.degrees(np.angle(X)), abs=2e-3)


@pytest.mark.parametrize("ratio", [0.5, 2.0])
def test_breakpoints_of_a_sine_drive_the_fundamental_of_their_polyline(ratio):
    """The same 0.5-deg oscillation as 20 breakpoints a period: the polyline through samples of
    a sine has the fundamental (sin(x)/x)^2 A, x = pi / 20 (its triangle kernel's spectrum),
    phase unchanged; in the steady response the ratio of the amplitudes is that factor
    (0.991802; measured within 3.3e-6 and 1.2e-6 at rtol 1e-8, held to 3e-5) and the phases
    agree (measured 3e-4 deg, held to 3e-3). The analytic drive takes at most half the steps
    (measured 0.13, 0.17 of them)."""
    from hmdyn.analyses import dynamic_run

    f = float(ratio * 6.174133 / (2 * np.pi))
    T, n, periods = 1 / f, 20, 12
    t = np.arange(periods * n + 1) * (T / n)
    pts = "\n".join(f"    - {{tau: {float(x)!r}, alpha_deg: "
                    f"{float(120 + 0.5 * np.sin(2 * np.pi * f * x))!r}, pstar: 0.004}}" for x in t)
    common = (DYN + "beam: {slenderness: 20.5}\n"
              "numerics: {N: 16, rtol: 1.0e-8, atol: 1.0e-10, error_estimate: false}\n"
              f"output: {{every: {T / n!r}}}\n")
    osc = loads(common + f"field:\n  program:\n    - {{tau: 0, alpha_deg: 120, pstar: 0.004}}\n"
                f"    - {{tau: {float(t[-1])!r}, alpha_deg: 120, pstar: 0.004}}\n"
                f"  oscillation: {{alpha_deg: 0.5, frequency: {f!r}}}\n")
    bp = loads(common + "field:\n  program:\n" + pts + "\n")
    from hmdyn.dynamics.integrate import integrate
    from hmdyn.dynamics.response import periodic_response

    def run(sc):  # the integration of a scenario's run (its events are not the point here)
        model, prog, opts, N = dynamic_run.build(sc)
        th, om, _ = dynamic_run.initial_state(sc, N, prog)
        r = integrate(model, prog, th[1:-1], omega0=om[1:-1], tau_end=prog.end,
                      every=sc.output.every, options=opts)
        return model, r

    model, ra = run(osc)
    rb = run(bp)[1]
    prog = dynamic_run.field_program(osc)  # the drive's phase measures both
    a, b = (periodic_response(model, prog, r) for r in (ra, rb))
    x = np.pi / n
    assert b["amplitude"] / a["amplitude"] == pytest.approx((np.sin(x) / x) ** 2, rel=3e-5)
    assert b["phase_deg"] == pytest.approx(a["phase_deg"], abs=3e-3)
    assert ra.n_steps <= 0.5 * rb.n_steps


def test_a_snap_under_an_oscillation_reports_the_drive_phase_at_its_onset():
    """B3 at 130 deg, 4.8 deg above its fold, driven at f = 0.45 per tau with A = 5.5 deg: the
    beam snaps onto B2 (and oscillates about it: the response is measured there), and the
    reported phase is 2 pi f (tau_onset - start) + phi, mod 360, computed here."""
    from hmdyn.analyses import dynamic_run, dynamics

    sc = loads(DYN.replace("B2", "B3") + "beam: {slenderness: 20.5}\nfield:\n  program:\n"
               "    - {tau: 0, alpha_deg: 130, pstar: 0.004}\n"
               "    - {tau: 22.23, alpha_deg: 130, pstar: 0.004}\n"
               "  oscillation: {alpha_deg: 5.5, frequency: 0.45, ramp_periods: 2, "
               "phase_deg: 10}\nmodel: {damping: {viscous: 0.1, kelvin_voigt: 0.01}}\n"
               "numerics: {accuracy: 1.0e-4, error_estimate: false}\noutput: {every: 0.1}\n")
    sim = dynamic_run.simulate(sc)
    s = sim.snaps[0]
    assert (s["branch_from"], s["branch_to"]) == ("B3", "B2")
    assert s["drive_phase_deg"] == pytest.approx((360 * 0.45 * s["tau"] + 10) % 360, abs=1e-9)
    assert dynamics.tree(sim, sc)["events"]["snap"]["drive_phase_deg"][0] == s["drive_phase_deg"]
    assert sim.response["fit_periods"] == 4 and sim.final_static["branch"] == "B2"


@pytest.mark.slow
@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0])
def test_the_steady_tip_amplitude_is_that_of_an_independent_integration(b2_120, ratio):
    """The issue's check: a 0.5-deg oscillation of alpha around B2 at 120 deg, P* = 0.004 (the
    full Eq. 16b, nonlinear), below, near and above resonance: the steady amplitude of theta_L
    over the last 4 of 30 periods against the same measure of the finite-difference
    integration of Eq. 16b (tests/reference_fd.py, scipy's Radau at rtol 1e-9, Richardson on
    32/64 intervals), to 2e-3 relative (the issue's bound; measured +3.3e-7, +5.9e-6, +1.2e-6
    relative at f / f1 = 0.5, 1, 2, the FD's own n = 32 to 64 change being 1.3e-4, 5.0e-4 and
    1.6e-3: Richardson's residual)."""
    from scipy.integrate import solve_ivp

    from hmdyn.analyses import dynamic_run
    from hmdyn.dynamics.response import harmonic

    P, a, fd = b2_120
    f = float(ratio * 6.174133 / (2 * np.pi))
    T, w, A = 1 / f, 2 * np.pi * f, np.radians(0.5)
    tq = np.linspace(26 * T, 30 * T, 257)[:-1]  # 64 samples a period over the last 4
    amps = []
    for n in (32, 64):
        b = FDBeam(S, n)
        th = b.equilibrium(1.7 * np.sin(0.5 * np.pi * b.zeta[1:]), P, a)
        sol = solve_ivp(b.rhs_factory(lambda t: a + A * np.sin(w * t), P), (0, 30 * T),
                        np.concatenate([th, np.zeros(n)]), method="Radau", t_eval=tq,
                        rtol=1e-9, atol=np.r_[np.full(n, 1e-11), np.full(n, 1e-7)])
        assert sol.success
        amps.append(harmonic(sol.y[n - 1], w * tq)[1])
    ref = richardson(*amps)
    sc = loads(DYN + "beam: {slenderness: 20.5}\nfield:\n  program:\n"
               "    - {tau: 0, alpha_deg: 120, pstar: 0.004}\n"
               f"    - {{tau: {30 * T!r}, alpha_deg: 120, pstar: 0.004}}\n"
               f"  oscillation: {{alpha_deg: 0.5, frequency: {f!r}}}\n"
               "numerics: {N: 16, rtol: 1.0e-9, atol: 1.0e-11, error_estimate: false}\n"
               f"output: {{every: {T / 16!r}}}\n")
    rs = dynamic_run.simulate(sc).response
    print(f"f / f1 = {ratio}: hmdyn {rs['amplitude']:.9f}, FD {amps[0]:.9f} (n = 32), "
          f"{amps[1]:.9f} (64), Richardson {ref:.9f}: {rs['amplitude'] / ref - 1:+.1e}")
    assert rs["amplitude"] == pytest.approx(ref, rel=2e-3)
