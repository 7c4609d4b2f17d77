"""SI end to end: the main job written in seconds and tesla against the dimensionless one (the
same snap), the SI companions of the result file against the conversions written here, the
figures' SI axes, and the sweep table's SI columns."""

import numpy as np
import pytest
import yaml

import hmdyn
from hmdyn.scenario import loads

#: a beam of L/h = 20.5 exactly (0.0205 / 0.001 is 20.5 in floating point), G = 300 kPa
#: (E = 3 G, incompressible), remanence 0.1 T, density 1100 kg/m^3
L, H, G, BR, RHO = 0.0205, 0.001, 300e3, 0.1, 1100.0
MU0 = 4e-7 * np.pi  # hmdyn's constant (the 2019 SI value differs by 5.5e-10 relative)


def T0():
    """Seconds per unit tau: sqrt(rho A L^4 / (E I)) for a rectangle, A = b h, I = b h^3 / 12
    (the width b cancels), E = 3 G."""
    b = 0.004
    return np.sqrt(RHO * b * H * L**4 / (3 * G * b * H**3 / 12))


def tesla(pstar):
    """|Ba| of a P* = |B0r| |Ba| / (G mu0)."""
    return pstar * G * MU0 / BR


@pytest.fixture(scope="module")
def main_job_both_ways():
    """The main job (scenarios/ramp_alpha.yaml) as shipped and with its breakpoints in t_s and
    Ba_T on the beam above; no error-estimate rerun (the snaps are what is compared)."""
    sc = hmdyn.load("ramp_alpha").replace({"output.gif.enabled": False,
                                            "numerics.error_estimate": False})
    raw = yaml.safe_load(sc.text)
    raw["beam"] = {"physical": {"L": L, "h": H, "G": G, "Br": BR, "rho": RHO}}
    raw["field"]["program"] = [{"t_s": float(b["tau"] * T0()), "alpha_deg": b["alpha_deg"],
                                "Ba_T": float(tesla(b["pstar"]))}
                               for b in raw["field"]["program"]]
    raw["initial"] = {"branch": "B3"}  # the program's first breakpoint, as the main job's
    si = loads(yaml.safe_dump(raw), source="ramp_si.yaml", name="ramp_si")
    return hmdyn.run(sc), hmdyn.run(si), si


def test_the_main_job_in_si_snaps_where_the_dimensionless_one_does(main_job_both_ways):
    """The same snap to 1e-6 deg of alpha, the issue's bound, and to 2e-8 relative in tau (1e-6
    deg at the ramp's 0.14 deg/tau); the same branches. Measured 5.7e-8 deg and 9e-10: the
    times converted back from seconds land one rounding off 550 and 750 tau, so the runs take
    other steps (2723 against 2657 on both BLAS kernels here), and differ by the snap angle's
    own uncertainty (5e-8 deg in the main job's estimate)."""
    a, b, _ = main_job_both_ways
    assert len(a.snaps) == len(b.snaps) == 1
    sa, sb = a.snaps[0], b.snaps[0]
    assert (sa["branch_from"], sa["branch_to"]) == (sb["branch_from"], sb["branch_to"])
    assert sb["alpha_deg"] == pytest.approx(sa["alpha_deg"], abs=1e-6)
    assert sb["tau"] == pytest.approx(sa["tau"], rel=2e-8)


def test_the_si_companions_are_the_conversions(main_job_both_ways):
    """/time/t_s, /field/Ba_T, /tip/dx_m and dy_m, /events/snap/{t_s, Ba_T} and every window's
    against tau T0, P* G mu0 / |B0r| and dx L written here, to 1e-9 relative (measured
    2e-16: one rounding of each product, evaluated in another order)."""
    _, b, si = main_job_both_ways
    assert b.attrs["time_scale_s"] == pytest.approx(T0(), rel=1e-15)
    pairs = [("time/t_s", b["time/tau"] * T0()), ("field/Ba_T", tesla(b["field/pstar"])),
             ("tip/dx_m", b["tip/dx"] * L), ("tip/dy_m", b["tip/dy"] * L),
             ("events/snap/t_s", b["events/snap/tau"] * T0()),
             ("events/snap/Ba_T", tesla(b["events/snap/pstar"]))]
    w = "windows/w00"
    pairs += [(f"{w}/t_s", b[f"{w}/tau"] * T0()), (f"{w}/Ba_T", tesla(b[f"{w}/pstar"])),
              (f"{w}/dx_m", b[f"{w}/dx"] * L)]
    for name, want in pairs:
        assert np.allclose(b[name], want, rtol=1e-9, atol=0), name
    assert b["field/Ba_T"][0] == pytest.approx(tesla(0.004), rel=1e-15)  # 15.08 mT


def test_the_summary_says_both(main_job_both_ways, capsys):
    """The SI run's summary gives each time and field in SI beside tau and P*."""
    _, b, si = main_job_both_ways
    text = "\n".join(b.summary)
    t_snap = b.snaps[0]["tau"] * T0()
    assert f"({t_snap:.6g} s)" in text and f"(|Ba| = {tesla(0.004) * 1e3:.6g} mT)" in text
    assert f"(0..{750.0 * T0():.6g} s)" in text


def test_the_figures_of_a_physical_scene_are_in_seconds_millitesla_and_millimetres(
        tmp_path, main_job_both_ways):
    """Drawn from the written file alone: the time axes in s, the field in mT, the tip path in
    mm (the data scaled by T0, G mu0 / |B0r| and L of the file's attributes)."""
    from hmdyn.results import io, style
    from hmdyn.results import plots_dynamic as plots
    from hmdyn.results.units import in_units

    _, b, si = main_job_both_ways
    h5 = tmp_path / "ramp_si.h5"
    b.save(h5)
    tree = in_units(plots.history(io.read_tree(h5)))
    ax = plots.plot_tip_history(tree).axes[0]
    assert ax.get_xlabel() == "$t$ (s)"
    assert ax.lines[0].get_xdata()[-1] == pytest.approx(750.0 * T0(), rel=1e-12)
    fig = plots.plot_field(tree)
    assert fig.axes[0].get_xlabel() == "$t$ (s)" and "(mT)" in fig.axes[1].get_ylabel()
    assert fig.axes[1].lines[0].get_ydata()[0] == pytest.approx(tesla(0.004) * 1e3, rel=1e-12)
    ax = plots.plot_dynamic_tip_path(tree).axes[0]
    assert "(mm)" in ax.get_xlabel() and "(mm)" in ax.get_ylabel()
    assert ax.lines[0].get_xdata()[0] == pytest.approx(b["tip/dx"][0] * L * 1e3, rel=1e-12)
    # a dimensionless scene keeps the paper's axes
    plain = in_units(plots.history(io.read_tree(h5)) | {"@attrs": {}})
    assert plots.plot_tip_history(plain).axes[0].get_xlabel() == r"$\tau$"
    fig = plots.figures(io.read_tree(h5), ["tip"])["tip"]  # as hmdyn run and hmdyn plot draw it
    assert fig.axes[0].get_xlabel() == "$t$ (s)"
    assert style.save(fig, tmp_path / "ramp_si_tip.png").exists()


def test_a_sweep_row_of_a_physical_scene_has_the_si_snap():
    """The table's snap_t_s and snap_Ba_T are the cell's snap in SI (tau T0, P* G mu0 / B0r)."""
    from hmdyn.sweep import loads_sweep, run_cell

    text = ("schema: 1\nanalysis: sweep\nbase:\n  analysis: dynamics\n"
            f"  beam: {{physical: {{L: {L}, h: {H}, G: {G}, Br: {BR}, rho: {RHO}}}}}\n"
            "  field:\n    program:\n      - {t_s: 0, alpha_deg: 128, Ba_mT: 15}\n"
            "      - {t_s: 2, alpha_deg: 122, Ba_mT: 15}\n"
            "      - {t_s: 3, alpha_deg: 122, Ba_mT: 15}\n"
            "  initial: {branch: B3}\n  numerics: {accuracy: 1.0e-3, error_estimate: false}\n"
            "  output: {every: 0.5}\nsweep:\n  grid:\n    field.program[*].Ba_mT: [15.5]\n")
    rows = [run_cell(c) for c in loads_sweep(text).cells]
    for r, mT in zip(rows, (15.5,), strict=True):
        assert r["status"] == "done" and r["n_snaps"] == 1, r["message"]
        assert r["snap_t_s"] == pytest.approx(r["snap_tau"] * T0(), rel=1e-12)
        assert r["snap_Ba_T"] == pytest.approx(mT / 1000.0, rel=1e-12)
        assert np.isnan(r["snap_drive_phase_deg"])
