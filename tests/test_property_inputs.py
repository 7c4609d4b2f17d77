"""Property tests of the input surfaces that had none (issue 21): result files, sweep tables and
command-line options. Each generates damaged or hostile inputs from valid ones and holds every
one to the same promise: a correct answer, or one line (exit 2) naming the file and the part,
never another exception. Derandomised and bounded (the same examples on every run; about 15 s
in all here).
"""

import contextlib
import io as _io
import os

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_hostile_round3 import BASE  # the short two-breakpoint sweep base

import hmdyn
from hmdyn import cli
from hmdyn.results import io
from hmdyn.scenario import ScenarioError

SETTINGS = dict(max_examples=60, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

# --- result files ---------------------------------------------------------------------------------
SERIES = ["field/alpha_deg", "field/pstar", "tip/theta_L", "tip/dx", "tip/dy", "energy/kinetic",
          "energy/potential"]
PATHS = ["grid/zeta", "time/tau", "state/theta", "state/theta_tau", *SERIES]


def _write_dynamic(path, n=4, m=6):
    with h5py.File(path, "w") as f:
        f.attrs.update({"hmdyn_version": "0.1.0", "analysis": "dynamics", "S": 5043.0,
                        "name": "d"})
        f["grid/zeta"] = np.linspace(0.0, 1.0, m)
        f["time/tau"] = np.arange(n, dtype=float)
        for k in SERIES:
            f[k] = np.zeros(n)
        f["state/theta"] = np.zeros((n, m))
        f["state/theta_tau"] = np.zeros((n, m))


DAMAGE = st.one_of(
    st.tuples(st.just("delete"), st.sampled_from(PATHS)),
    st.tuples(st.just("reshape"), st.sampled_from(PATHS),
              st.lists(st.integers(0, 7), min_size=0, max_size=3)),
    st.tuples(st.just("text"), st.sampled_from(PATHS)),
    st.tuples(st.just("group"), st.sampled_from(PATHS)),
    st.tuples(st.just("link"), st.sampled_from(PATHS), st.sampled_from(["/nowhere", "/time"])),
    st.tuples(st.just("attr"), st.sampled_from(["hmdyn_version", "analysis"]),
              st.sampled_from([None, "", "sweep", "dynamics", "x" * 300, "0.0"])),
    st.tuples(st.just("empty"), st.sampled_from(PATHS)),
)


def _damage(f, how):
    kind, path = how[0], how[1]
    if kind == "attr":
        if how[2] is None:
            f.attrs.pop(path, None)
        else:
            f.attrs[path] = how[2]
        return
    if path in f:
        del f[path]
    if kind == "reshape":
        f[path] = np.zeros(tuple(how[2]))
    elif kind == "text":
        f[path] = np.array([b"a", b"b"])
    elif kind == "group":
        f.create_group(path)
    elif kind == "link":
        f[path] = h5py.SoftLink(how[2])
    elif kind == "empty":
        f.create_dataset(path, shape=(4, 6), dtype="f8")


@settings(**SETTINGS)
@given(damage=st.lists(DAMAGE, min_size=1, max_size=3))
def test_a_damaged_result_file_opens_correctly_or_is_one_line(tmp_path, damage):
    """hmdyn.open either returns a Result whose histories have the documented shapes (one row
    per /time/tau, one column per /grid/zeta) or raises ResultFileError naming the file."""
    p = tmp_path / "r.h5"
    _write_dynamic(p)
    with h5py.File(p, "a") as f:
        for how in damage:
            _damage(f, how)
    try:
        r = hmdyn.open(p)
    except io.ResultFileError as exc:
        msg = str(exc)
        assert msg.startswith(f"{p}: ") and "\n" not in msg, msg
        return
    n, m = r["time/tau"].shape[0], r["grid/zeta"].shape[0]
    assert r.analysis == "dynamics"
    assert r["state/theta"].shape == r["state/theta_tau"].shape == (n, m)
    assert all(r[k].shape == (n,) for k in SERIES)


# --- sweep tables ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sweep3(tmp_path_factory):
    from hmdyn.sweep import load_sweep

    d = tmp_path_factory.mktemp("sweep")
    p = d / "sw.yaml"
    p.write_text("schema: 1\nanalysis: sweep\nbase:" + BASE + "sweep:\n  grid:\n"
                 "    field.program[*].pstar: [0.0039, 0.004, 0.0041]\n")
    return load_sweep(p)


def _columns():
    from hmdyn.sweep.cell import COLUMNS

    return [*COLUMNS, "scenario"]


TABLE_DAMAGE = st.one_of(
    st.tuples(st.just("delete"), st.sampled_from(_columns())),
    st.tuples(st.just("truncate"), st.sampled_from(_columns()), st.integers(0, 2)),
    st.tuples(st.just("text"), st.sampled_from(_columns())),
    st.tuples(st.just("numbers"), st.sampled_from(_columns())),
    st.tuples(st.just("status"), st.sampled_from(["done", "failed", "", "DONE", "dne", "0"])),
    st.tuples(st.just("duplicate"), st.integers(0, 2)),
    st.tuples(st.just("finished"), st.integers(-1, 5)),
)


def _table_damage(f, how):
    kind = how[0]
    if kind == "status":
        col = f["cells/status"][()]
        col[0] = how[1].encode()
        del f["cells/status"]
        f["cells/status"] = col
    elif kind == "duplicate":
        for c in _columns():
            if f"cells/{c}" in f:
                col = f[f"cells/{c}"][()]
                del f[f"cells/{c}"]
                f[f"cells/{c}"] = np.concatenate([col, col[how[1]:how[1] + 1]])
    elif kind == "finished":
        f.attrs["n_finished"] = how[1]
    else:
        path = f"cells/{how[1]}"
        if path not in f:
            return
        col = f[path][()]
        del f[path]
        if kind == "truncate":
            f[path] = col[:how[2]]
        elif kind == "text":
            f[path] = np.array([b"x"] * len(col))
        elif kind == "numbers":
            f[path] = np.arange(len(col), dtype=float) + 0.5


@settings(**SETTINGS)
@given(damage=st.lists(TABLE_DAMAGE, min_size=1, max_size=3))
def test_a_damaged_sweep_table_resumes_correctly_or_is_one_line(tmp_path, sweep3, damage):
    """The table read before a resume: either rows that are a sweep's (each cell once, a known
    status, every cell one of this sweep's) or one ScenarioError line naming the file."""
    from hmdyn.sweep import _existing, _table_tree
    from hmdyn.sweep.cell import _failed_row

    rows = [dict(_failed_row("kept"), index=c.index, hash=c.hash, worker="w")
            for c in sweep3.cells]
    h5 = tmp_path / "sw.h5"
    io.write_tree(h5, _table_tree(sweep3, rows, {}, {}))
    with h5py.File(h5, "a") as f:
        for how in damage:
            _table_damage(f, how)
    try:
        back = _existing(h5, sweep3)
    except ScenarioError as exc:
        assert str(exc).startswith(f"{h5}: ") and "\n" not in str(exc), str(exc)
        return
    hashes = [r["hash"] for r in back]
    assert len(set(hashes)) == len(hashes) <= len(sweep3.cells)
    assert set(hashes) <= {c.hash for c in sweep3.cells}
    assert all(r["status"] in ("done", "failed") for r in back)


# --- command-line options -------------------------------------------------------------------------
VALUES = st.one_of(
    st.sampled_from(["0", "-1", "1e308", "1e-320", "nan", "inf", "-inf", "", " ", "170",
                     "20.5", "1e6", "3", "512", "513", "x", "a\x00b", "../x", "/", ".",
                     "tcp://127.0.0.1:1", "host:1", "out.h5", "p.png", "b.gif", "1000",
                     "0x10", "1_0", "ramp_alpha", "B3"]),
    st.text(max_size=8), st.integers(-10, 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)
FLAGS = {
    "branches": ["--alpha", "--pstar-max", "-o", "--plot", "--slenderness", "--S", "--N"],
    "folds": ["--alpha", "--count", "--slenderness", "--S", "--N"],
    "verify": ["--alpha", "--pstar", "--amplitude", "--slenderness", "--S", "--N"],
    "animate": ["-o", "--frames", "--fps", "--dpi", "--size"],
    "run": ["-o", "--workers", "--scheduler"],
    "init": [],
    "check": [],
}


class _Reached(Exception):
    """The command got past its checks to the work (replaced by this)."""


@settings(**{**SETTINGS, "max_examples": 150})
@given(cmd=st.sampled_from(sorted(FLAGS)), data=st.data())
def test_every_option_value_is_refused_in_one_line_or_reaches_the_work(tmp_path, cmd, data):
    """Any command with any values of its flags: exit 2 with exactly one ``hmdyn: error:``
    line, or the command reaches its work (replaced here by a sentinel, so nothing is computed
    and nothing written), never a traceback."""
    from hmdyn.analyses import branches, critical_points, verify
    from hmdyn.results import animate
    from hmdyn.scenario import shipped

    flags = data.draw(st.lists(st.sampled_from(FLAGS[cmd] or ["-x"]), max_size=4, unique=True))
    argv = [cmd]
    if cmd == "run":
        argv.append(data.draw(st.sampled_from(["sw.yaml", "b.yaml", "none.yaml", ""])))
    elif cmd in ("init", "check"):
        argv += data.draw(st.lists(VALUES, min_size=1, max_size=2))
    elif cmd == "animate":
        argv.append(data.draw(st.sampled_from(["r.h5", "none.h5", ""])))
    else:
        argv += ["--alpha", "170", "--slenderness", "20.5"]
    for fl in flags:
        if fl == "-x":
            continue
        argv += [fl] + ([data.draw(VALUES), data.draw(VALUES)] if fl == "--size"
                        else [data.draw(VALUES)])

    def work(*a, **k):
        raise _Reached

    cwd = os.getcwd()
    with pytest.MonkeyPatch.context() as mp:
        for mod, name in ((branches, "diagrams"), (verify, "at_field"),
                          (critical_points, "points"), (animate, "animate"),
                          (shipped, "copy_out")):
            mp.setattr(mod, name, work)
        mp.setattr("hmdyn.sweep.run_sweep", work)
        mp.setattr("hmdyn.orchestrator.run", work)
        os.chdir(tmp_path)
        try:
            (tmp_path / "b.yaml").write_text("analysis: branches\nbeam: {slenderness: 20.5}\n"
                                             "field: {alpha_deg: 170, pstar: 0.003}\n")
            (tmp_path / "sw.yaml").write_text("schema: 1\nanalysis: sweep\nbase:" + BASE +
                                              "sweep:\n  grid:\n    field.program[*].pstar: "
                                              "[0.0039, 0.004]\n")
            _write_dynamic(tmp_path / "r.h5")
            err = _io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(_io.StringIO()):
                try:
                    code = cli.main(argv)
                except SystemExit as exc:  # argparse
                    code = exc.code
                except _Reached:
                    return
        finally:
            os.chdir(cwd)
    lines = err.getvalue().strip().splitlines()
    if code == 0:
        return  # check of a file that is valid, init that copied (replaced), ...
    assert code == 2, (argv, code, err.getvalue()[-2000:])
    if cmd == "check" and len(lines) > 1:  # one line per file with a mistake, and the count
        import re

        assert re.fullmatch(r"hmdyn: \d+ of \d+ files have a mistake", lines[-1]), lines
        lines = lines[:-1]
        assert 1 <= len(lines) <= len(argv) - 1, (argv, lines)
        assert all(x.startswith("hmdyn: error: ") for x in lines), (argv, lines)
        return
    assert len(lines) == 1 and lines[0].startswith("hmdyn: error: "), (argv, lines)
