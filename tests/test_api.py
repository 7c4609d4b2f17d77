"""The Python API (hmdyn.load / Scenario.replace / hmdyn.run / hmdyn.open / Result) and the
scenarios shipped with the package (found by name, listed, copied out)."""

import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from references import FOLD_ALPHA

import hmdyn
from hmdyn.scenario import ScenarioError

ROOT = Path(__file__).parent.parent
HMDYN = [sys.executable, "-m", "hmdyn"]

#: a cheap dynamic scene that snaps: a 6-deg ramp through the B3 fold at P* = 0.004
SHORT = {"field.program": [{"tau": 0, "alpha_deg": 128, "pstar": 0.004},
                           {"tau": 40, "alpha_deg": 122, "pstar": 0.004},
                           {"tau": 60, "alpha_deg": 122, "pstar": 0.004}],
         "initial.alpha_deg": 128, "numerics.accuracy": 1e-3, "output.every": 0.5,
         "output.gif.enabled": False}


def test_load_by_name_is_the_shipped_file():
    sc = hmdyn.load("ramp_alpha")
    assert sc.text == (ROOT / "scenarios" / "ramp_alpha.yaml").read_text()
    assert hmdyn.load("ramp_alpha.yaml").text == sc.text
    with pytest.raises(ScenarioError, match="did you mean ramp_alpha"):
        hmdyn.load("ramp_alpa")


def test_replace_overrides_by_key_path_and_validates_like_a_file():
    sc = hmdyn.load("ramp_alpha")
    r = sc.replace({"field.program[*].pstar": 0.005, "model.damping.viscous": 1.0,
                    "field.program[2].tau": 600})
    assert [bp["pstar"] for bp in r.program()] == [0.005] * 4
    assert r.program()[2]["tau"] == 600.0 and r.data["model"]["damping"]["viscous"] == 1.0
    assert sc.program()[2]["tau"] == 550.0  # the original is unchanged (frozen)
    with pytest.raises(ScenarioError) as exc:
        sc.replace({"model.damping.viscous": -1.0})
    assert str(exc.value).endswith("model.damping.viscous: -1.0 is out of range (allowed: >= 0)")
    with pytest.raises(ScenarioError, match="did you mean viscous"):
        sc.replace({"model.damping.viscus": 1.0})
    with pytest.raises(ScenarioError, match=r"index 9 is out of range"):
        sc.replace({"field.program[9].tau": 1.0})
    assert pickle.loads(pickle.dumps(r)).program() == r.program()


def test_run_in_memory_equals_the_written_file_and_pickles(tmp_path):
    sc = hmdyn.load("ramp_alpha").replace(SHORT)
    mem = hmdyn.run(sc)  # nothing written
    assert not list(tmp_path.iterdir())
    disk = hmdyn.run(sc, tmp_path, figures=False)
    assert (tmp_path / "ramp_alpha.h5").exists()
    back = hmdyn.open(tmp_path / "ramp_alpha.h5")
    assert sorted(mem.keys()) == sorted(back.keys()) == sorted(disk.keys())
    for k in back.keys():
        assert np.array_equal(np.asarray(mem[k]), np.asarray(back[k])), k
    # attributes by name, the shallowest dataset of that name
    assert mem.theta_L is mem["tip/theta_L"] and mem.tau is mem["time/tau"]
    assert mem.theta.shape == (mem.tau.size, mem.solver["N"] + 1)
    # snaps: one dict per snap with the keys of /events/snap; solver: the /solver attributes
    snap = mem.snaps[0]
    assert set(snap) == set(back["events/snap"]) - {"@attrs"}
    assert (snap["branch_from"], snap["branch_to"]) == ("B3", "B2")
    assert 122.0 < snap["alpha_deg"] < FOLD_ALPHA  # after the shooting fold, within the ramp
    assert snap["alpha_deg"] == back["events/snap/alpha_deg"][0]
    # the same run twice gives the same statistics, but for the time it took
    clock = ("wall_time",)
    assert {k: v for k, v in mem.solver.items() if k not in clock} == {
        k: v for k, v in back.solver.items() if k not in clock}
    assert mem.solver["n_steps"] > 0
    assert pickle.loads(pickle.dumps(mem)).theta_L.tolist() == mem.theta_L.tolist()
    # save() writes the same layout
    mem.save(tmp_path / "again.h5")
    again = hmdyn.open(tmp_path / "again.h5")
    assert all(np.array_equal(np.asarray(again[k]), np.asarray(back[k])) for k in back.keys())
    with pytest.raises(AttributeError, match="no 'thetaL'"):
        _ = mem.thetaL


def _same_values(a, b, path=""):
    """``a`` and ``b`` hold the same values of the same types, to the last bit."""
    both_arrays = isinstance(a, np.ndarray) and isinstance(b, np.ndarray)
    assert type(a) is type(b) or both_arrays, (path, type(a), type(b))
    if isinstance(a, dict):
        assert set(a) == set(b), (path, set(a) ^ set(b))
        for k in a:
            _same_values(a[k], b[k], f"{path}/{k}")
    elif both_arrays:
        assert (a.dtype, a.shape) == (b.dtype, b.shape), path
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), path
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), path
    else:
        assert a == b, (path, a, b)


def test_an_in_memory_result_holds_what_hdf5_gives_back():
    """hmdyn.run without a folder builds the result tree in Python (hmdyn.results.io.roundtrip),
    not through an HDF5 image: for every kind of value the layouts hold (attributes of each
    scalar type and None, strings, lists of strings, empty string columns, arrays of bool,
    int8, int64, float, bytes, 0-d values) it must give what h5py reads back from the file,
    types included; a value of another kind (a tuple attribute) still goes through HDF5."""
    import h5py

    from hmdyn.results import io

    tree = {"@attrs": {"s": "text", "b": True, "i": 3, "f": 0.5, "nan": np.nan, "none": None,
                       "np_f": np.float64(2.5), "np_i": np.int64(7), "np_b": np.bool_(False)},
            "g": {"@attrs": {"label": "B2"}, "x": np.linspace(0.0, 1.0, 5000),
                  "stable": np.array([1, 0], np.int8), "n": np.array([3, 4]),
                  "flag": np.array([True, False]), "b": np.array([b"ab", b"c"])},
            "name": "ramp", "names": ["B3", "B2"], "none_yet": np.array([], dtype="S1"),
            "kinds": np.array([], dtype=h5py.string_dtype()), "empty": [],
            "scalar": 1.25, "count": np.int64(2), "yes": True}
    with io._in_memory(tree) as f:
        want = io._read(f)
    _same_values(io.roundtrip(tree), want)
    other = {"@attrs": {"pair": (1.0, 2.0)}, "x": np.zeros(2)}
    got = io.roundtrip(other)
    assert isinstance(got["@attrs"]["pair"], np.ndarray) and got["@attrs"]["pair"].tolist() == [
        1.0, 2.0]


def test_static_result_through_the_same_api():
    """A static scenario through hmdyn.run: the branches' ends at the window's top are the
    equilibria the paper's shooting finds there (B2 the largest tip angle, B3 the smallest,
    B1 the unstable one between; measured 1.3e-12 at most, held to 1e-10)."""
    from shooting_check import shooting_equilibria

    r = hmdyn.run(hmdyn.load("fig6_alpha170_branches").replace({"field.pstar": 0.01}))
    assert r.analysis == "branches" and r.snaps == [] and r.solver == {}
    # the branch through P = 0 is B2 (stable), starting straight at P* = 0
    assert r["branches/B2/pstar"][0] == 0.0 and abs(r["branches/B2/theta_L"][0]) < 1e-12
    thl, index = shooting_equilibria(hmdyn.load("fig6_alpha170_branches").beam, 170.0, 0.01)
    assert list(index) == [0, 1, 0]  # ascending theta_L: B3, B1, B2
    for lab, want in zip(("B3", "B1", "B2"), thl, strict=True):
        k = int(np.argmax(r[f"branches/{lab}/pstar"]))
        assert r[f"branches/{lab}/pstar"][k] == pytest.approx(0.01, rel=1e-12)
        assert r[f"branches/{lab}/theta_L"][k] == pytest.approx(want, abs=1e-10), lab


def test_cli_lists_copies_and_runs_shipped_scenarios(tmp_path):
    r = subprocess.run([*HMDYN, "scenarios"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0
    listed = [line.split()[0] for line in r.stdout.splitlines()]
    assert listed == sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))
    r = subprocess.run([*HMDYN, "init", "ramp_alpha"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 0
    assert (tmp_path / "ramp_alpha.yaml").read_text() == (
        ROOT / "scenarios" / "ramp_alpha.yaml").read_text()
    # never overwrites: an edited copy survives a second init
    (tmp_path / "ramp_alpha.yaml").write_text("# mine\n")
    r = subprocess.run([*HMDYN, "init", "ramp_alpha"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 2 and "never overwrites" in r.stderr
    assert (tmp_path / "ramp_alpha.yaml").read_text() == "# mine\n"
    # a name that is not a file here but a shipped scenario: checked, and said so
    empty = tmp_path / "empty"
    empty.mkdir()
    r = subprocess.run([*HMDYN, "check", "fig8_fold_locus.yaml"], capture_output=True,
                       text=True, cwd=empty)
    assert r.returncode == 0 and "shipped scenario fig8_fold_locus.yaml" in r.stderr
    r = subprocess.run([*HMDYN, "check", "nonesuch.yaml"], capture_output=True, text=True,
                       cwd=empty)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "no such file, and no shipped scenario of that name" in r.stderr


def test_every_subpackage_is_installed():
    """pyproject.toml lists the packages explicitly (the shipped scenarios map a top-level folder
    into the package): every folder of hmdyn/ with an __init__.py must be in that list, or a
    wheel would install without it."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "packages"])
    pkg = ROOT / "hmdyn"
    found = {"hmdyn"} | {"hmdyn." + ".".join(p.parent.relative_to(pkg).parts)
                         for p in pkg.rglob("__init__.py") if p.parent != pkg}
    assert found <= listed, sorted(found - listed)
    assert "hmdyn.scenarios" in listed
