"""Hostile input, round 3 (issue 21): each class the adversarial pass broke, with more cases than
its examples. Every bad input ends in one ``hmdyn: error:`` line and exit 2 before the work (or a
correct answer); expectations come from the YAML 1.1 and 1.2 specifications, closed forms of the
model (Eq. 26) and the documented layouts (docs/output.md, docs/sweeps.md), never from hmdyn's
own output.
"""

import math
import os
import re
import signal
from pathlib import Path

import h5py
import numpy as np
import pytest

import hmdyn
from hmdyn import cli
from hmdyn.results import io
from hmdyn.scenario import ScenarioError, loads

DYN = ("analysis: dynamics\nbeam: {slenderness: 20.5}\n"
       "field: {program: [{tau: 0, alpha_deg: 170, pstar: 0.004}, "
       "{tau: 2, alpha_deg: 170, pstar: 0.004}]}\n"
       "initial: {imperfection: 0.01}\nnumerics: {N: 8, error_estimate: false}\n"
       "output: {gif: {enabled: false}}\n")
BRANCHES = "analysis: branches\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n"


def _main(capsys, *argv):
    try:
        code = cli.main([str(a) for a in argv])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _refused(capsys, *argv, match=None, code=2):
    """``hmdyn ARGV`` ends in exactly one ``hmdyn: error:`` line with exit ``code``."""
    rc, out, err = _main(capsys, *argv)
    lines = err.strip().splitlines()
    assert rc == code and len(lines) == 1 and lines[0].startswith("hmdyn: error: "), (rc, err)
    if match:
        assert re.search(match, lines[0]), lines[0]
    return lines[0]


def _check(tmp_path, capsys, text, match=None):
    p = tmp_path / "x.yaml"
    p.write_text(text)
    return _refused(capsys, "check", p, match=match)


# --- YAML 1.1 forms that a 1.2 reader takes otherwise ---------------------------------------------
@pytest.mark.parametrize("text, path, value", [
    (BRANCHES.replace("170", "045"), "field.alpha_deg", "045"),  # 1.1: octal 37
    (BRANCHES.replace("170", "-045"), "field.alpha_deg", "-045"),
    (BRANCHES + "numerics: {N: 020}\n", "numerics.N", "020"),  # 1.1: 16
    (BRANCHES + "numerics: {N: 0o20}\n", "numerics.N", "0o20"),  # 1.2 octal, 1.1 text
    (BRANCHES + "numerics: {N: 0b10100}\n", "numerics.N", "0b10100"),  # 1.1 binary
    (BRANCHES.replace("170", "1:20"), "field.alpha_deg", "1:20"),  # 1.1: 80
    (BRANCHES.replace("170", "2:50:00.5"), "field.alpha_deg", "2:50:00.5"),
    (BRANCHES.replace("0.02", "0.0_2"), "field.pstar", "0.0_2"),  # 1.1: 0.02
    (BRANCHES + "numerics: {N: 2_4}\n", "numerics.N", "2_4"),
    (BRANCHES.replace("20.5}", "20.5, extensible: yes}"), "beam.extensible", "yes"),
    (BRANCHES.replace("20.5}", "20.5, extensible: Off}"), "beam.extensible", "Off"),
    (DYN.replace("gif: {enabled: false}", "gif: {enabled: on}"), "output.gif.enabled", "on"),
    (BRANCHES + "description: NO\n", "description", "NO"),
    (DYN.replace("tau: 2,", "tau: 1:20,"), "field.program[1].tau", "1:20"),
])
def test_yaml_1_1_forms_are_refused_naming_the_key(tmp_path, capsys, text, path, value):
    """Every plain scalar YAML 1.1 reads as another value than YAML 1.2 (octal 045 = 37,
    sexagesimal 1:20 = 80, 1_000 = 1000, yes/on/off booleans) is refused with its key path and
    the value as written: the same file must not mean two things to two readers."""
    line = _check(tmp_path, capsys, text)
    assert f"x.yaml: {path}: {value} is ambiguous" in line and "quoted, it is text" in line


def test_the_documented_refusal_is_the_one_printed(tmp_path, capsys):
    """docs/scenarios.md shows this line for this file."""
    line = _check(tmp_path, capsys, BRANCHES.replace("170", "045"))
    assert line.endswith("x.yaml: field.alpha_deg: 045 is ambiguous: YAML 1.1 reads a leading "
                         "zero as octal, YAML 1.2 as decimal; write it without the leading "
                         "zero (at line 3 column 20; quoted, it is text)")
    doc = (Path(__file__).resolve().parent.parent / "docs" / "scenarios.md").read_text()
    assert line.replace(str(tmp_path / "x.yaml"), "x.yaml") in doc


@pytest.mark.parametrize("written, read", [
    ("45", 45.0), ("1.7e2", 170.0), ("170.", 170.0), ("+170", 170.0), ("0x2D", 45.0),
])
def test_yaml_1_2_numbers_read_as_the_core_schema_says(written, read):
    """The YAML 1.2 core schema's numbers, read as its specification defines them."""
    sc = loads(BRANCHES.replace("170", written), source="x.yaml")
    assert sc.alphas_deg == (read,)


def test_quoted_forms_and_1_2_text_stay_text():
    """Quoted, an ambiguous form is text; a date is text in YAML 1.2 (1.1 made it a date)."""
    sc = loads(BRANCHES + "description: '045 yes 1:20'\n", source="x.yaml")
    assert sc.get("description") == "045 yes 1:20"
    assert loads(BRANCHES + "description: 2026-12-18\n", source="x.yaml").get("description") == \
        "2026-12-18"


def test_dumped_scenarios_read_back_as_written():
    """A scenario dumped by hmdyn (Scenario.replace, sweep cells, the static commands' flags)
    reads back as the same data: texts that look like 1.2 numbers or 1.1 booleans stay texts,
    numpy numbers become the same Python numbers."""
    from hmdyn.scenario.yamlread import dump_yaml, parse_yaml

    data = {"t": ["1e3", "0o17", "yes", "045", "1:20", "~", "y", "2026-12-18", "0x1F"],
            "x": [1e-300, -0.0, float("inf"), 12, True, None]}
    assert parse_yaml(dump_yaml(data), "x.yaml") == data
    sc = hmdyn.load("fig6_alpha170_branches")
    r = sc.replace({"field.pstar": np.float64(0.01), "numerics.N": np.int64(24)})
    assert (r.field.window, r.pstar_window()[1], r.numerics.N) == ("pstar", 0.01, 24)
    assert type(r.numerics.N) is int


@pytest.mark.parametrize("value", [object(), {1, 2}, b"\x00", np.datetime64("2026-01-01")])
def test_replace_with_a_value_no_file_can_hold_is_one_line(value):
    sc = hmdyn.load("fig6_alpha170_branches")
    with pytest.raises(ScenarioError) as exc:
        sc.replace({"field.pstar": value})
    assert "\n" not in str(exc.value) and "field.pstar" in str(exc.value)


# --- non-finite state, tolerances below round-off, no field ---------------------------------------
@pytest.mark.parametrize("key, value", [("atol", "1.0e-300"), ("atol", "1.0e-16"),
                                        ("rtol", "1.0e-300"), ("rtol", "1.0e-15")])
def test_tolerances_below_round_off_are_refused(tmp_path, capsys, key, value):
    """atol 1e-300 ended with exit 0, NaN rows and a normal summary: the error weights
    1/atol^2 overflow. Tolerances below float64's round-off are refused before the run."""
    text = DYN.replace("error_estimate: false", f"error_estimate: false, {key}: {value}")
    shown = re.escape(str(float(value)))
    _check(tmp_path, capsys, text, match=rf"x\.yaml: numerics\.{key}: {shown}"
           r" is out of range \(allowed: >= 1e-1[45](, < 1)?\)")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # 1/atol^2 overflows on the way
def test_a_state_that_turns_non_finite_stops_the_run_saying_where():
    """The integrator itself refuses a non-finite output (the guard behind the schema's
    bounds): at atol = 1e-300 the interpolated state at tau = 0 is NaN; the run raises
    IntegrationError NONFINITE with tau, alpha and P* (exit 3 on the command line) instead of
    returning it."""
    import dataclasses

    from hmdyn.analyses.dynamic_run import build, initial_state
    from hmdyn.dynamics.integrate import IntegrationError, integrate

    sc = loads(DYN, source="x.yaml")
    model, prog, opts, N = build(sc)
    th0, om0, _ = initial_state(sc, N)
    with pytest.raises(IntegrationError) as exc:
        integrate(model, prog, th0[1:-1], omega0=om0[1:-1], tau_end=2.0, every=0.5,
                  options=dataclasses.replace(opts, atol=1e-300))
    e = exc.value
    assert e.status == "NONFINITE" and e.tau == 0.0 and e.pstar == pytest.approx(0.004)
    assert "alpha = 170.0000 deg" in str(e) and "loosen" in e.hint


def test_no_field_throughout_is_no_snap():
    """P* = 0 throughout: Eq. 18b with P = 0 has one equilibrium, the straight beam, so the
    beam released from an imperfection rings down onto it and nothing snaps (it was reported
    as a snap onto B2). The final state is the straight beam to the solver's accuracy."""
    text = DYN.replace("pstar: 0.004", "pstar: 0").replace("imperfection: 0.01",
                                                           "imperfection: 0.5")
    text = text.replace("tau: 2,", "tau: 20,")
    r = hmdyn.run(loads(text, source="x.yaml"))
    assert r.snaps == []
    # at tau = 20 the first mode (damping 0.3 in tau) has decayed by e^-3 at least: measured
    # 3e-3 rad of the 0.5 rad start; the straight beam is theta = 0
    assert np.max(np.abs(r["state/theta"][-1])) < 0.05


def test_a_branch_start_without_field_is_refused(tmp_path, capsys):
    text = DYN.replace("pstar: 0.004", "pstar: 0").replace("imperfection: 0.01", "branch: B1")
    _check(tmp_path, capsys, text, match=r"x\.yaml: initial\.branch: B1 at P\* = 0")


# --- critical points the beam does not have -------------------------------------------------------
def _families(S):
    """Eq. 26: the n-th pitchfork of the extensible beam exists where ((2n - 1) pi)^2 <= S."""
    return sum(1 for n in range(1, 100) if ((2 * n - 1) * math.pi) ** 2 <= S)


@pytest.mark.parametrize("flags, count", [
    (["--slenderness", "1e-6"], 2), (["--S", "5"], 1), (["--slenderness", "2"], 2),
    (["--slenderness", "2.7"], 2), (["--S", "200"], 3), (["--slenderness", "0.5"], 1),
])
def test_folds_refuses_more_points_than_the_beam_has(capsys, flags, count):
    """``hmdyn folds --slenderness 1e-6`` printed an empty list where two points were asked
    for: the beam has none (P - P^2/S never reaches the first pitchfork's pi^2/4)."""
    S = float(flags[1]) if flags[0] == "--S" else 12 * float(flags[1]) ** 2
    have = _families(S)
    assert have < count  # the cases are chosen so: the closed form says how many exist
    _refused(capsys, "folds", "--alpha", "170", *flags, "--count", count,
             match=rf"--count {count} asks for more points than the beam has: .* the "
                   rf"extensible beam has {have} \(")


def test_folds_at_the_edge_finds_the_pitchforks_of_eq_26(capsys):
    """L/h = 2.75: S = 90.75 just above (3 pi)^2 = 88.83, so both pitchforks exist at 180 deg,
    at P* = 1.5 (1 - sqrt(1 - (n pi)^2 / S)) for n = 1, 3 (Eq. 26). Measured agreement 1e-10
    relative (the located pitchforks of the automatic N = 40)."""
    import json

    rc, out, err = _main(capsys, "folds", "--alpha", "180", "--slenderness", "2.75", "--json")
    assert rc == 0, err
    got = [f["pstar"] for f in json.loads(out)["folds"]]
    S = 12 * 2.75**2
    want = [1.5 * (1 - math.sqrt(1 - (n * math.pi) ** 2 / S)) for n in (1, 3)]
    np.testing.assert_allclose(got, want, rtol=1e-8)


def test_the_scenario_key_refuses_the_same(tmp_path, capsys):
    text = ("analysis: critical_points\nbeam: {slenderness: 1.0e-6}\nfield: {alpha_deg: 170}\n"
            "critical_points: {count: 2}\n")
    _check(tmp_path, capsys, text, match=r"x\.yaml: critical_points\.count: 2 asks for more")


# --- memory and work bounds of every command and option -------------------------------------------
@pytest.mark.parametrize("argv, match", [
    (["verify", "--alpha", "170", "--pstar", "1e6", "--slenderness", "20.5"],
     r"--pstar: the diagram needs about .* GiB of memory"),
    (["verify", "--alpha", "170", "--pstar", "50", "--S", "1e7"], r"--pstar: the diagram needs"),
    (["branches", "--alpha", "170", "--pstar-max", "1e5", "--slenderness", "20.5"],
     r"--pstar-max: the diagram needs"),
])
def test_static_commands_are_memory_checked(capsys, monkeypatch, argv, match):
    from hmdyn.analyses import branches, verify

    def work(*a, **k):
        raise AssertionError("the work started")

    monkeypatch.setattr(verify, "at_field", work)
    monkeypatch.setattr(branches, "diagrams", work)
    _refused(capsys, *argv, match=match)


@pytest.mark.parametrize("n", [3, 64, 1000])
def test_more_workers_than_cores_are_refused(tmp_path, capsys, monkeypatch, n):
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    _refused(capsys, "run", _sweep_file(tmp_path), "--workers", n, "-o", tmp_path / "o",
             match=rf"--workers {n}: this machine has 2 cores \(allowed: 1 to 2")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value, match", [
    ("", r"'' is empty"), ("   ", r"is empty"), ("nohost", r"neither a file nor an address"),
    ("<dir>", r"is a folder"), ("<empty>", r"not a scheduler file \(an empty file\)"),
    ("<json>", r"not a scheduler file \(no address in it\)"),
    ("<text>", r"not a scheduler file \(JSONDecodeError\)"),
])
def test_scheduler_values_are_checked(tmp_path, capsys, value, match):
    """``--scheduler ''`` was silently ignored and an empty scheduler file a traceback."""
    files = {"<empty>": "", "<json>": '{"type": "Scheduler"}', "<text>": "tcp://a:1 maybe"}
    if value in files:
        p = tmp_path / "sched.json"
        p.write_text(files[value])
        value = str(p)
    elif value == "<dir>":
        value = str(tmp_path)
    _refused(capsys, "run", _sweep_file(tmp_path), "--scheduler", value,
             match=r"argument --scheduler: .*" + match)


@pytest.mark.parametrize("legend, match", [
    ("{value:>99999999999999}", "pads or rounds {value} to more than 40"),
    ("{value:.100000f}", "pads or rounds"), ("{key:^5000}", "pads or rounds {key}"),
    ("{value:.{key}f}", "a field inside the format"), ("{0}", "has the field {0}"),
    ("{value.real}", "has the field {value.real}"), ("{value:d}", "Unknown format code"),
    ("x" * 300 + "{value}", "a legend of 303 characters"), ("{value", "is not a format"),
])
def test_legend_formats_are_bounded(tmp_path, capsys, legend, match):
    """``sweep.map.legend: "{value:>99999999999999}"`` was a MemoryError in hmdyn check."""
    p = _sweep_file(tmp_path, extra=f"  map: {{legend: {legend!r}}}\n")
    line = _refused(capsys, "check", p)
    assert "sw.yaml: sweep.map.legend: " in line and match in line, line


# --- result files checked against their layout before use -----------------------------------------
def _dyn_file(path, **damage):
    """A small file in the dynamics layout of docs/output.md (written by hand), then damaged."""
    n, m = 5, 9
    with h5py.File(path, "w") as f:
        f.attrs.update({"hmdyn_version": "0.1.0", "analysis": "dynamics", "S": 5043.0,
                        "name": "d"})
        f["grid/zeta"] = np.linspace(0, 1, m)
        f["time/tau"] = np.arange(n, dtype=float)
        for k in ("field/alpha_deg", "field/pstar", "tip/theta_L", "tip/dx", "tip/dy",
                  "energy/kinetic", "energy/potential"):
            f[k] = np.zeros(n)
        f["state/theta"] = np.zeros((n, m))
        f["state/theta_tau"] = np.zeros((n, m))
        for how in damage.values():
            how(f)
    return path


DAMAGE = {
    "foreign": (lambda f: f.attrs.__delitem__("hmdyn_version"), "not a result file written by "
                "hmdyn (it has no hmdyn_version attribute)"),
    "analysis": (lambda f: f.attrs.__setitem__("analysis", "movie"), "its analysis attribute "
                 "'movie' is not one hmdyn writes"),
    "missing": (lambda f: f.__delitem__("state/theta"), "an 'dynamics' result without "
                "/state/theta"),
    "shape": (lambda f: (f.__delitem__("tip/dx"), f.__setitem__("tip/dx", np.zeros(4))),
              "/tip/dx is (4,), not (5,)"),
    "columns": (lambda f: (f.__delitem__("state/theta_tau"),
                           f.__setitem__("state/theta_tau", np.zeros((5, 8)))),
                "/state/theta_tau is (5, 8), not (5, 9)"),
    "dangling": (lambda f: f.__setitem__("extra", h5py.SoftLink("/nowhere")),
                 "/extra is a link (to nowhere); hmdyn writes no links"),
    "soft": (lambda f: f.__setitem__("again", h5py.SoftLink("/time/tau")),
             "/again is a link (to /time/tau)"),
    "external": (lambda f: f.__setitem__("ext", h5py.ExternalLink("/etc/passwd", "/x")),
                 "/ext is a link into another file (/etc/passwd)"),
    "empty16GiB": (lambda f: f.create_dataset("huge", shape=(2**31,), dtype="f8"),
                   "/huge declares (2147483648,) values of float64 but holds none"),
    "group": (lambda f: (f.__delitem__("time/tau"), f.create_group("time/tau")),
              "without /time/tau"),
}


@pytest.mark.parametrize("kind", sorted(DAMAGE))
@pytest.mark.parametrize("reader", ["open", "animate"])
def test_result_files_are_checked_before_use(tmp_path, capsys, kind, reader):
    """A file hmdyn did not write, a damaged one, or a 1.4 KB file with an empty 16 GiB
    dataset: refused in one line naming the file and the part, by hmdyn.open and hmdyn
    animate, before anything is read (hmdyn.open returned a Result for a foreign file; the
    16 GiB dataset was read eagerly)."""
    how, msg = DAMAGE[kind]
    p = _dyn_file(tmp_path / "r.h5", damage=how)
    assert p.stat().st_size < 100_000
    if reader == "open":
        with pytest.raises(io.ResultFileError) as exc:
            hmdyn.open(p)
        assert str(exc.value).startswith(f"{p}: ") and msg in str(exc.value)
    else:
        line = _refused(capsys, "animate", p, "-o", tmp_path / "a.gif")
        assert f"{p}: " in line and msg in line and not (tmp_path / "a.gif").exists()


@pytest.mark.parametrize("kind", ["dangling", "soft", "external", "empty16GiB"])
def test_restart_files_are_checked_before_use(tmp_path, capsys, kind):
    """initial.from reads only the last state of a file (its history may be gigabytes), so it
    is not held to the read limit, but links and datasets that were never written are refused
    as for hmdyn.open (the empty dataset's fill values would have been a silent start from
    zeros)."""
    how, msg = DAMAGE[kind]
    p = _dyn_file(tmp_path / "r.h5", damage=how)
    line = _check(tmp_path, capsys, DYN.replace("imperfection: 0.01", f"from: {p}"))
    assert f"initial.from: {p}: " in line and msg in line


def test_a_restart_from_a_never_written_state_is_refused(tmp_path, capsys):
    def empty(f):
        del f["state/theta"]
        f.create_dataset("state/theta", shape=(5, 9), dtype="f8")

    p = _dyn_file(tmp_path / "r.h5", damage=empty)
    _check(tmp_path, capsys, DYN.replace("imperfection: 0.01", f"from: {p}"),
           match=r"/state/theta declares \(5, 9\) values of float64 but holds none")


def test_the_read_limit_is_counted_over_every_dataset(tmp_path, monkeypatch):
    """Datasets that hold their values (compressed, so a small file) but add up to more than
    the read limit are refused naming the one that crossed it (the limit is lowered here so
    the test writes kilobytes)."""
    from hmdyn.results import layout

    p = _dyn_file(tmp_path / "r.h5")
    with h5py.File(p, "a") as f:
        f.create_dataset("extra/a", data=np.zeros(4000), compression="gzip")
        f.create_dataset("extra/b", data=np.zeros(4000), compression="gzip")
    monkeypatch.setattr(layout, "READ_LIMIT", 50_000)
    with pytest.raises(io.ResultFileError, match=r"/extra/b \(\(4000,\) of float64\) takes the "
                       r"datasets to .* \(allowed: at most .* GiB read whole\)"):
        hmdyn.open(p)
    monkeypatch.setattr(layout, "READ_LIMIT", 200_000)
    assert hmdyn.open(p)["extra/b"].shape == (4000,)


def test_a_file_in_the_layout_opens(tmp_path):
    """The hand-written file of the documented layout is accepted (the checks refuse damage,
    not the layout itself)."""
    r = hmdyn.open(_dyn_file(tmp_path / "r.h5"))
    assert r.analysis == "dynamics" and r.tau.shape == (5,) and r.theta.shape == (5, 9)


# --- sweep tables checked column by column before a resume ----------------------------------------
BASE = """
  analysis: dynamics
  beam: {slenderness: 20.5}
  field:
    program:
      - {tau: 0, alpha_deg: 128, pstar: 0.004}
      - {tau: 4, alpha_deg: 127, pstar: 0.004}
  initial: {branch: B3}
  numerics: {N: 8, error_estimate: false}
  output: {every: 0.5}
"""


def _sweep_file(tmp_path, grid="    field.program[*].pstar: [0.0039, 0.004]\n", extra="",
                name="sw"):
    p = tmp_path / f"{name}.yaml"
    p.write_text(f"schema: 1\nanalysis: sweep\nbase:{BASE}sweep:\n  grid:\n{grid}{extra}")
    return p


def _table(tmp_path, damage=None):
    """A finished table of the two-cell sweep (every cell 'failed' with a message: written
    through the table writer without running anything), then damaged by ``damage(h5py.File)``."""
    from hmdyn.sweep import _table_tree, load_sweep
    from hmdyn.sweep.cell import _failed_row

    p = _sweep_file(tmp_path)
    sw = load_sweep(p)
    rows = [dict(_failed_row("kept"), index=c.index, hash=c.hash, worker="w") for c in sw.cells]
    out = tmp_path / "o"
    out.mkdir()
    io.write_tree(out / "sw.h5", _table_tree(sw, rows, {}, {}))
    if damage:
        with h5py.File(out / "sw.h5", "a") as f:
            damage(f)
    return p, out


def _replace(f, path, data):
    del f[path]
    f[path] = data


TABLE_DAMAGE = {
    "status deleted": (lambda f: f.__delitem__("cells/status"), "/cells/status is missing"),
    "lag_tau deleted": (lambda f: f.__delitem__("cells/lag_tau"), "/cells/lag_tau is missing"),
    "status garbled": (lambda f: _replace(f, "cells/status", np.array([b"done", b"dnoe"])),
                       "/cells/status holds 'dnoe' (allowed: done, failed)"),
    "shortened": (lambda f: _replace(f, "cells/snap_tau", np.zeros(1)),
                  "/cells/snap_tau has 1 rows, /cells/hash 2"),
    "text for numbers": (lambda f: _replace(f, "cells/lag_tau", np.array([b"a", b"b"])),
                         "/cells/lag_tau holds |S1 of shape (2,), not a column of numbers"),
    "2-D column": (lambda f: _replace(f, "cells/n_steps", np.zeros((2, 2))),
                   "/cells/n_steps holds float64 of shape (2, 2)"),
    "fractional index": (lambda f: _replace(f, "cells/index", np.array([0.5, 1.0])),
                         "/cells/index holds values that are not integers"),
    "cells a dataset": (lambda f: (f.__delitem__("cells"), f.__setitem__("cells", [1, 2])),
                        "/cells is not the group of the table's columns"),
    "column a group": (lambda f: (f.__delitem__("cells/worker"),
                                  f.create_group("cells/worker")),
                       "/cells/worker is a group, not a column"),
}


@pytest.mark.parametrize("kind", sorted(TABLE_DAMAGE))
def test_a_damaged_table_is_refused_before_a_resume(tmp_path, capsys, kind):
    """A resumed sweep whose table lost a column, was shortened, holds text or is a dataset
    was a traceback; one whose status column was deleted or garbled resumed as '0 done'. Each
    is one line naming the file and the column, before any cluster starts."""
    how, msg = TABLE_DAMAGE[kind]
    p, out = _table(tmp_path, how)
    before = (out / "sw.h5").read_bytes()
    line = _refused(capsys, "run", p, "-o", out)
    assert f"{out / 'sw.h5'}: " in line and msg in line, line
    assert (out / "sw.h5").read_bytes() == before


def test_duplicated_rows_are_refused(tmp_path, capsys):
    """Every column doubled (the rows duplicated): the same cell twice is not two cells."""
    from hmdyn.sweep.cell import COLUMNS

    def double(f):
        for c in [*COLUMNS, "scenario"]:
            _replace(f, f"cells/{c}", np.concatenate([f[f"cells/{c}"][()]] * 2))
        f.attrs["n_finished"] = 4

    p, out = _table(tmp_path, double)
    line = _refused(capsys, "run", p, "-o", out)
    assert re.search(r"/cells/hash holds cell \w+ 2 times \(each cell once\)", line), line


def test_n_finished_must_match_the_rows(tmp_path, capsys):
    p, out = _table(tmp_path, lambda f: f.attrs.__setitem__("n_finished", 7))
    _refused(capsys, "run", p, "-o", out, match="its n_finished attribute says 7 rows")


def test_a_whole_table_resumes_with_nothing_to_run(tmp_path, capsys):
    """The undamaged table of every cell: the resume runs nothing (no cluster is started) and
    keeps both rows; --retry-failed is what would run them again."""
    p, out = _table(tmp_path)
    rc, _, err = _main(capsys, "run", p, "-o", out, "--no-plots")
    assert rc == 0, err
    assert "2 cells: 2 already in" in err and "0 to run" in err


# --- duplicate cells ------------------------------------------------------------------------------
@pytest.mark.parametrize("grid, where, pair", [
    ("    field.program[*].pstar: [0.004, 0.0040]\n", "sweep.grid.field.program[*].pstar",
     "0.004 and 0.004"),
    ("    model.damping.kelvin_voigt: [0.0, -0.0]\n", "sweep.grid.model.damping.kelvin_voigt",
     "0.0 and -0.0"),
    ("    output.every: [1, 1.0]\n", "sweep.grid.output.every", "1 and 1.0"),
    ("    output.every: [0.5, 1, 0.5]\n", "sweep.grid.output.every", "values 1 and 3"),
    ("    field.program[*].pstar: {from: 0.004, to: 0.004, num: 3}\n",
     "sweep.grid.field.program[*].pstar", "values 1 and 2"),
])
def test_values_that_are_one_value_are_refused(tmp_path, capsys, grid, where, pair):
    """``[1, 1.0]`` or ``[0.0, -0.0]`` made two cells of one scenario."""
    line = _refused(capsys, "check", _sweep_file(tmp_path, grid))
    assert f"sw.yaml: {where}: " in line and pair in line and "give each value once" in line


# --- output paths checked before the work ---------------------------------------------------------
@pytest.mark.parametrize("flag, target, match", [
    ("-o", "<dir>", "is a folder; give a file name"),
    ("-o", "<file>/x.h5", "is a file, so nothing can be written under it"),
    ("-o", "a" * 250 + ".h5", "its name is 253 bytes (allowed: at most 241"),
    ("-o", "sub/", "names a folder"),
    ("--plot", "<dir>", "is a folder; give a file name"),
    ("--plot", "<file>/p.png", "is a file, so nothing can be written under it"),
])
def test_branches_output_paths_are_checked_before_the_diagram(tmp_path, capsys, monkeypatch,
                                                              flag, target, match):
    """An unusable -o was found only after the work, with exit 4 and a hidden temporary's
    name: now exit 2 before it, naming what was given."""
    from hmdyn.analyses import branches

    def diagrams(*a, **k):
        raise AssertionError("the diagram was computed")

    monkeypatch.setattr(branches, "diagrams", diagrams)
    (tmp_path / "f.txt").write_text("keep")
    (tmp_path / "d.h5").mkdir()
    (tmp_path / "d.png").mkdir()
    ext = ".h5" if flag == "-o" else ".png"
    given = (target.replace("<dir>", str(tmp_path / f"d{ext}"))
             .replace("<file>", str(tmp_path / "f.txt")))
    if given.endswith("/"):
        given = str(tmp_path / "sub.h5") + "/"
        flag = "-o"
    if not given.startswith("/"):
        given = str(tmp_path / given)
    line = _refused(capsys, "branches", "--alpha", "170", "--slenderness", "20.5", flag, given)
    assert f"{flag} {given}: " in line and match in line, line
    assert (tmp_path / "f.txt").read_text() == "keep"


def test_animate_output_paths_are_checked_before_reading(tmp_path, capsys):
    (tmp_path / "a.gif").mkdir()
    line = _refused(capsys, "animate", tmp_path / "none.h5", "-o", tmp_path / "a.gif")
    assert f"-o {tmp_path / 'a.gif'}: is a folder" in line


@pytest.mark.parametrize("outdir", ["a\0b", "a\nb", "x\x1b[31m"])
def test_run_into_a_folder_name_with_control_characters(outdir):
    """``hmdyn.run(sc, "a\\0b")`` was a ValueError traceback from the file system."""
    from hmdyn.results.outputs import OutputFolderError

    sc = hmdyn.load("fig6_alpha170_branches")
    with pytest.raises(OutputFolderError) as exc:
        hmdyn.run(sc, outdir)
    assert "\n" not in str(exc.value) and "control or format character" in str(exc.value)


# --- hmdyn init ------------------------------------------------------------------------------
def test_init_of_a_path_or_a_file_is_refused(tmp_path, capsys, monkeypatch):
    """``hmdyn init`` of a path was an AttributeError traceback."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.yaml").write_text("analysis: branches\n")
    (tmp_path / "f").write_text("x")
    _refused(capsys, "init", "mine.yaml", match="mine.yaml: a file, not the name of a shipped")
    _refused(capsys, "init", tmp_path / "mine.yaml", match="a file, not the name")
    _refused(capsys, "init", "ramp_alpha", "f/x", match=r"f/x: .*f is a file, so the copy")
    _refused(capsys, "init", "ramp_alpha", "a\x01b", match=r"control or format character U\+0001")
    _refused(capsys, "init", "", match="'' is empty")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f", "mine.yaml"]
    rc, out, _ = _main(capsys, "init", "ramp_alpha", "new/dir")
    assert rc == 0 and (tmp_path / "new/dir/ramp_alpha.yaml").is_file()


# --- sweep names at the documented limit; an interrupt while drawing the map ----------------------
def test_a_sweep_name_at_the_documented_limit_is_accepted(tmp_path):
    """docs/output.md: a name may have 228 bytes; the cells' own suffix must not refuse it (it
    did: the cell name <name>-1 was 230 bytes)."""
    from hmdyn.sweep import load_sweep

    p = _sweep_file(tmp_path)
    text = p.read_text()
    p.write_text(text.replace("analysis: sweep\n", f"analysis: sweep\nname: {'s' * 228}\n"))
    sw = load_sweep(p)
    assert sw.name == "s" * 228 and [c.name for c in sw.cells] == ["cell-0", "cell-1"]
    p.write_text(text.replace("analysis: sweep\n", f"analysis: sweep\nname: {'s' * 229}\n"))
    with pytest.raises(ScenarioError, match="is 229 bytes long in UTF-8"):
        load_sweep(p)


def test_an_interrupt_while_drawing_the_map_says_the_table_is_written(tmp_path, capsys,
                                                                      monkeypatch):
    """It said "out is unchanged" after the table had been written: now it says what is
    there, and the table holds every cell."""
    from hmdyn import sweep
    from hmdyn.interrupts import Interrupted

    p, out = _table(tmp_path)

    def draw(*a, **k):
        raise Interrupted(signal.SIGTERM)

    from hmdyn.results import plots_sweep

    monkeypatch.setattr(plots_sweep, "draw_sweep", draw)
    rc, _, err = _main(capsys, "run", p, "-o", out)
    assert rc == 128 + signal.SIGTERM
    assert err.strip().splitlines()[-1] == (
        f"hmdyn: interrupted by SIGTERM while drawing the map: the table {out / 'sw.h5'} "
        "holds 2 of 2 cells, the map was not written; run the same command again to draw it")
    assert len(io.read_tree(out / "sw.h5")["cells"]["hash"]) == 2
    assert not (out / "sw_map.png").exists()
    assert sweep.SweepInterrupted  # the kind the command line reports as kept work


def test_a_zip_group_is_one_value_per_position(tmp_path, capsys):
    """In a zip group the keys move together, so one key may repeat a value where another
    tells the positions apart (the shipped snap_threshold sweeps output.every 1, 1, 1 beside
    three frequencies); a whole position repeated is one cell twice and refused."""
    from hmdyn.sweep import load_sweep

    ok = _sweep_file(tmp_path, grid="    model.damping.viscous: [0.3]\n",
                     extra="  zip:\n    output.every: [0.5, 0.5]\n"
                           "    field.program[1].tau: [4, 5]\n")
    assert len(load_sweep(ok).cells) == 2
    bad = _sweep_file(tmp_path, grid="    model.damping.viscous: [0.3]\n",
                      extra="  zip:\n    output.every: [0.5, 0.5]\n"
                            "    field.program[1].tau: [4, 4.0]\n", name="bad")
    line = _refused(capsys, "check", bad)
    assert "bad.yaml: sweep.zip: values 1 and 2" in line and "give each value once" in line


# --- empty and blank paths (an unset shell variable: -o "$OUT") --------------------------------
@pytest.mark.parametrize("text", ["", " ", "\t"])
@pytest.mark.parametrize("argv", [
    ("run", "{x}"), ("run", "fig6_alpha170_branches", "-o", "{x}"), ("check", "a.yaml", "{x}"),
    ("plot", "{x}"), ("plot", "r.h5", "-o", "{x}"), ("animate", "{x}"), ("bench", "{x}"),
    ("bench", "ramp_alpha", "-o", "{x}"), ("init", "ramp_alpha", "{x}")])
def test_an_empty_or_blank_path_is_refused_naming_it(tmp_path, capsys, monkeypatch, argv, text):
    """``-o ''`` ran the main job into the current folder (Path("") is "."), ``hmdyn animate
    ''`` was a ValueError traceback and the others named "." instead of what was given: each is
    one line naming the empty text, before any work, and nothing is written."""
    monkeypatch.chdir(tmp_path)
    line = _refused(capsys, *[a.replace("{x}", text) for a in argv],
                    match=f"{re.escape(repr(text))} is (empty|blank)")
    assert "'.'" not in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("outdir", ["", "  "])
def test_run_into_an_empty_folder_name_is_refused(tmp_path, monkeypatch, outdir):
    """``hmdyn.run(sc, "")`` wrote the run into the current folder."""
    from hmdyn.results.outputs import OutputFolderError

    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputFolderError, match=r"outdir '\s*': is (empty|blank)"):
        hmdyn.run(hmdyn.load("fig6_alpha170_branches"), outdir)
    assert list(tmp_path.iterdir()) == []
