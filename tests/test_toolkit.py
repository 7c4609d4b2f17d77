"""The rough edges a new user hit (issue 22), each with its test: the first run says it compiles
the kernels, `check` reports every bad file, a start away from the program's first field and a
run without a snap say so and why, one P* for a whole program, the sweep keys in `hmdyn keys`,
`hmdyn bench` from an installed wheel, what a scheduler run connected to, and re-running the
cells of a sweep that missed their accuracy target."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from references import FOLD_ALPHA
from scenes import make_scene

from hmdyn.analyses import dynamic_run
from hmdyn.cli import main
from hmdyn.scenario import ScenarioError, loads

ROOT = Path(__file__).resolve().parent.parent
#: the base scene (tests/scenes.py) at N = 8 without the error estimate: a tenth of a second
QUICK = {"numerics.N": 8, "numerics.error_estimate": False, "output.every": 5.0}


# --- the first run after installation ---------------------------------------------------------
def test_an_empty_numba_cache_is_seen_before_anything_compiles(tmp_path):
    """With an empty cache (a fresh install) the kernels are not ready: `cached` says so from
    numba's own index without compiling (checked in a fresh interpreter); in this process,
    where a run has compiled or loaded them, they are."""
    code = ("from hmdyn.model import kernels\n"
            "print(kernels.cached(('rhs_inertial',)), kernels.rhs_inertial.signatures)\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["False", "[]"]  # not ready, and nothing was compiled to see it
    from hmdyn.model import kernels

    dynamic_run.simulate(make_scene(QUICK))
    assert kernels.cached(("rhs_inertial",)) is True


def test_the_first_run_says_it_compiles_and_the_bar_starts_after(monkeypatch):
    """When the kernels are not ready the run says so before it integrates; when they are it
    says nothing; the progress bar is made at the first step, so the compile does not freeze
    it with an ETA of minutes."""
    from tqdm import tqdm

    from hmdyn.model import kernels

    sc = make_scene(QUICK)
    for ready, expect in ((False, True), (True, False)):
        monkeypatch.setattr(kernels, "cached", lambda names, ready=ready: ready)
        said = []
        dynamic_run.simulate(sc, say=said.append)
        told = [i for i, m in enumerate(said) if m.startswith("compiling the numba kernels")]
        assert bool(told) == expect
        if told:
            assert told[0] < next(i for i, m in enumerate(said) if m.startswith("integrating"))
    before = len(tqdm._instances)
    tick, close = dynamic_run._progress_bar(sc.field.program[-1].tau, enabled=True)
    assert len(tqdm._instances) == before  # no bar, no clock, until the first step
    tick(1.0, 130.0, 0.004)
    assert len(tqdm._instances) == before + 1
    close()


@pytest.mark.slow
def test_a_fresh_install_says_it_compiles_then_never_again(tmp_path):
    """End to end with an empty numba cache: the first `hmdyn run` says it compiles the
    kernels (tens of seconds), the second, with the cache written, does not."""
    sc = tmp_path / "s.yaml"
    sc.write_text(make_scene(QUICK).text)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    said = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-m", "hmdyn", "run", str(sc), "-o",
                            str(tmp_path / "o"), "--no-plots"], capture_output=True, text=True,
                           env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        said.append("compiling the numba kernels" in r.stderr)
    assert said == [True, False]


# --- hmdyn check, the start, the program, no snap -------------------------------------------
def test_check_reports_every_bad_file(tmp_path, capsys):
    good = tmp_path / "good.yaml"
    good.write_text(make_scene(QUICK).text)
    bad1 = tmp_path / "bad1.yaml"
    bad1.write_text(good.read_text().replace("slenderness", "slendernes"))
    bad2 = tmp_path / "bad2.yaml"
    bad2.write_text("analysis: dynamic\n")
    rc = main(["check", str(bad1), str(good), str(bad2)])
    out, err = capsys.readouterr()
    assert rc == 2
    errors = [ln for ln in err.splitlines() if ln.startswith("hmdyn: error:")]
    assert len(errors) == 2
    assert f"{bad1}: beam.slendernes: unknown key" in errors[0]
    assert f"{bad2}: analysis: 'dynamic' is not allowed" in errors[1]
    assert f"{good}: ok (dynamics" in out
    assert "2 of 3 files have a mistake" in err


def test_a_start_away_from_the_program_s_first_field_says_so():
    """The starting equilibrium at alpha = 131 deg while the program starts at 130: the run
    says so in its summary (the file's initial attribute too) and while it starts; a start
    at the program's first field says nothing."""
    said = []
    sc = make_scene(QUICK, initial={"branch": "B3", "alpha_deg": 131})
    sim = dynamic_run.simulate(sc, say=said.append)
    start = next(ln for ln in dynamic_run.summary(sim, sc) if ln.startswith("  start:"))
    assert "alpha = 131 deg" in start and "NOT the program's start (alpha = 130 deg" in start
    assert "NOT the program's start" in sim.initial and any("NOT" in m for m in said)
    sim = dynamic_run.simulate(make_scene(QUICK))
    assert "NOT" not in sim.initial


def test_one_pstar_for_the_whole_program():
    """`field.pstar` once gives every breakpoint that P* (the same scenario as the P* in each
    breakpoint); giving it both ways, or neither, or a window, is one line naming the key."""
    prog = [{"tau": 0, "alpha_deg": 130}, {"tau": 200, "alpha_deg": 120},
            {"tau": 300, "alpha_deg": 120}]
    each = make_scene(QUICK)  # P* = 0.004 in every breakpoint (tests/scenes.py)
    once = make_scene(QUICK, field={"pstar": 0.004, "program": prog})
    assert once.program() == each.program()
    assert [b.P for b in once.field.program] == [b.P for b in each.field.program]
    assert [b.P for b in make_scene(QUICK, field={"P": each.field.program[0].P,
                                                  "program": prog}).field.program] == [
        b.P for b in each.field.program]
    both = [dict(prog[0], pstar=0.004), *prog[1:]]
    for field, msg in (
        ({"pstar": 0.004, "program": both}, r"field.program\[0\].pstar: given, and "
                                            r"field.pstar too"),
        ({"program": prog}, r"field.program\[0\]: missing key pstar \(or P\)"),
        ({"pstar": {"max": 0.004}, "program": prog}, r"field.pstar: \{'max': 0.004\} is not "
                                                     r"allowed \(allowed: one number >= 0"),
        ({"pstar": -0.004, "program": prog}, r"field.pstar: -0.004 is not allowed"),
    ):
        with pytest.raises(ScenarioError, match=msg):
            make_scene(QUICK, field=field)


def test_a_run_without_a_snap_says_where_the_fold_lies():
    """The program turns alpha from 130 to 126 deg at P* = 0.004, short of B3's fold: the run
    says there was no fold on its branch, the P* of the fold at 126 deg, and the angle of the
    fold at P* = 0.004. That angle, from the fold locus (statics.fold_locus), is the fold a
    run through it finds by following B3 along its program (statics.track_program, another
    continuation) at the same resolution (N = 16; at N = 8 it is 125.20): 125.18 deg, the
    shooting fold of tests/references.py to 1e-6 deg (measured 8.6e-8 at N = 16; it was held
    to 125.18 within 0.01 deg)."""
    sc = make_scene(QUICK, **{"field.program[1].alpha_deg": 126,
                              "field.program[2].alpha_deg": 126})
    sim = dynamic_run.simulate(sc)
    assert sim.snaps == []
    (line,) = [ln for ln in dynamic_run.summary(sim, sc) if "no snap" in ln]
    assert "B3, followed along the program, has no fold" in line
    from hmdyn import statics

    cp = statics.fold_locus(sc.beam, [126.0])[0]
    pf = cp.pstar
    assert f"B3 ends at P* = {pf:.6g}" in line and pf < 0.004  # still above it: B3 exists
    # that P* is the fold the paper's shooting locates at 126 deg from a seed 0.1 % off
    # (measured 2.6e-13 relative; held to 1e-10)
    from hmdyn.model.cheb import BeamGrid
    from hmdyn.statics import shooting

    s0 = float(BeamGrid(len(cp.theta) - 1).D[0] @ cp.theta)
    _, P_fold = shooting.fold(1.001 * cp.P, 1.001 * s0, np.radians(126.0), sc.beam)
    assert cp.P == pytest.approx(P_fold, rel=1e-10)
    through = dynamic_run.simulate(make_scene(QUICK, **{"field.program[1].alpha_deg": 124,
                                                        "field.program[2].alpha_deg": 124,
                                                        "numerics.N": 16}))
    fold = through.tracks["B3"].fold["alpha_deg"]
    assert fold == pytest.approx(FOLD_ALPHA, abs=1e-6)
    assert f"at P* = 0.004 it ends at alpha = about {fold:.1f} deg" in line


def test_a_fold_reached_too_late_is_said_too():
    """A run whose program reaches its branch's fold but ends before the beam left it (the
    record of such a run, as a Simulation) is told to hold the field longer."""
    from hmdyn.dynamics.simulation import Simulation

    class Track:
        fold = {"tau": 199.5, "alpha_deg": 125.183, "pstar": 0.004}

    class Result:  # where the run ended
        tau, alpha_deg, pstar = np.array([299.5]), np.array([120.0]), np.array([0.004])

    sc = make_scene(QUICK)
    sim = Simulation(result=Result(), tracks={"B3": Track()})
    text = dynamic_run.no_snap(sim, sc)
    assert text.startswith("no snap: the program reaches the static fold of B3 at tau = 199.50")
    assert "only 100 tau before it ends" in text and "hold the field longer" in text


# --- hmdyn keys, hmdyn bench -------------------------------------------------------------------
def test_keys_list_every_key_a_sweep_file_takes():
    """Every key the sweep reader accepts (its own tables of allowed keys) is in `hmdyn keys`,
    and so is the sweep analysis; docs/scenarios.md is that output."""
    from hmdyn.sweep import spec

    r = subprocess.run([sys.executable, "-m", "hmdyn", "keys"], capture_output=True, text=True)
    assert r.returncode == 0
    keys = {ln.split()[0] for ln in r.stdout.splitlines() if ln.strip() and ln[0] != " "
            and not ln.startswith("Keys of")}
    accepted = ({k for k in spec._TOP if k not in ("schema", "description")}
                | {f"sweep.{k}" for k in spec._SWEEP_KEYS}
                | {f"sweep.map.{k}" for k in spec._MAP_KEYS}
                | {f"sweep.threshold.{k}" for k in spec._THRESHOLD_KEYS})
    assert accepted <= keys, sorted(accepted - keys)
    assert "analysis: sweep" in r.stdout


def test_bench_prints_its_table_once():
    """The recommendation table of the committed study: each accuracy target once, with the
    fastest setting and each integrator's (before: the fastest, then CVODE's, under one header,
    every target twice)."""
    from hmdyn.cli import bench_table

    rec = json.loads((ROOT / "benchmarks" / "results" / "workprecision.json").read_text())
    lines = bench_table(rec["recommend"])
    assert lines[0].split()[:3] == ["target", "pick", "use"]
    firsts = [ln[:8].strip() for ln in lines[1:] if ln[:8].strip()]
    assert len(firsts) == len(set(firsts)) == len(rec["recommend"]["any"])
    assert len(lines) == 1 + 3 * len(firsts)


def test_bench_finds_its_default_scenario_where_hmdyn_is_installed(tmp_path, monkeypatch,
                                                                    capsys):
    """`hmdyn bench` from a folder without scenarios/ studies the shipped main job, and takes a
    shipped name as `run` does (the study itself replaced by a record of what it was given)."""
    from hmdyn.analyses import workprecision as wp

    seen = []

    def study(sc, grid, every=0.1, progress=None):
        seen.append(sc.source)
        raise KeyboardInterrupt  # stop before the study: the scenario is what is tested

    monkeypatch.setattr(wp, "study", study)
    monkeypatch.chdir(tmp_path)
    for argv in (["bench", "-o", "o"], ["bench", "ramp_pstar", "-o", "o"]):
        assert main(argv) == 130
    assert [Path(s).name for s in seen] == ["ramp_alpha.yaml", "ramp_pstar.yaml"]
    assert all(Path(s).is_file() for s in seen)
    assert "studying the shipped scenario ramp_alpha.yaml" in capsys.readouterr().err


# --- a sweep on a scheduler: what it connected to, and the cells that missed ------------------
SWEEP = """schema: 1
analysis: sweep
base:
  analysis: dynamics
  beam: {slenderness: 20.5}
  field:
    pstar: 0.004
    program:
      - {tau: 0, alpha_deg: 128}
      - {tau: 40, alpha_deg: 122}
      - {tau: 60, alpha_deg: 122}
  initial: {branch: B3}
  numerics: {accuracy: 1.0e-3}
sweep:
  grid:
    field.pstar: [0.004]
"""


@pytest.fixture(scope="module")
def scheduler():
    """An in-process Dask cluster of one worker of two threads (no processes to start)."""
    from distributed import LocalCluster

    interval = sys.getswitchinterval()
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=":0") as cluster:
        yield cluster.scheduler_address
    sys.setswitchinterval(interval)  # the workers' warm-up sets it for their process


def test_a_sweep_missing_its_target_runs_again_tighter(scheduler, tmp_path):
    """A cell whose own estimate missed its target (written into its row here, as a run far
    from the flagship would record it) is run again by --retry-missed at a tenth of its
    numerics.accuracy: the row keeps the target, records the setting, and equals that
    scenario run on its own; a second --retry-missed finds nothing to run. The run says what
    it connected to: the scheduler, its one worker and two threads (more threads than
    workers: said, with the flag that fixes it)."""
    import h5py

    from hmdyn.sweep import load_sweep, run_sweep

    p = tmp_path / "sw.yaml"
    p.write_text(SWEEP)
    sw = load_sweep(p)
    said = []
    first = run_sweep(sw, tmp_path / "o", scheduler=scheduler, bar=False, say=said.append)
    assert any(m.startswith(f"scheduler {scheduler}: 1 worker, 2 threads on 1 host (more "
                            "threads than workers") for m in said), said
    row = first.rows[0]
    assert row["accuracy_target"] == row["accuracy_setting"] == 1e-3
    with h5py.File(first.h5, "a") as f:
        f["cells/accuracy_estimate"][0] = 2e-3  # missed: twice its target
    said.clear()
    again = run_sweep(sw, tmp_path / "o", scheduler=scheduler, bar=False, say=said.append,
                      retry_missed=True)
    assert any(m.startswith("cells 0 missed their accuracy target") for m in said)
    r = again.rows[0]
    assert r["accuracy_target"] == 1e-3 and r["accuracy_setting"] == pytest.approx(1e-4)
    single = dynamic_run.simulate(loads(sw.cells[0].text.replace("0.001", "0.0001")))
    assert r["snap_alpha_deg"] == single.snaps[0]["alpha_deg"]
    assert r["n_steps"] == single.result.n_steps > row["n_steps"]
    assert r["accuracy_estimate"] <= r["accuracy_target"]
    said.clear()
    run_sweep(sw, tmp_path / "o", scheduler=scheduler, bar=False, say=said.append,
              retry_missed=True)
    assert any(m.endswith("0 to run") for m in said)


def test_a_cell_at_the_tightest_preset_is_not_run_again(tmp_path):
    from hmdyn.sweep import load_sweep, tightened

    p = tmp_path / "sw.yaml"
    p.write_text(SWEEP)
    cell = load_sweep(p).cells[0]
    why = tightened(cell, {"accuracy_target": 1e-3, "accuracy_setting": 1e-8})
    assert isinstance(why, str) and "cannot run tighter" in why and "1e-09" in why
    assert "\n" not in why
    assert np.isclose(loads(tightened(cell, {"accuracy_target": 1e-3,
                                             "accuracy_setting": np.nan}).text)
                      .numerics.accuracy, 1e-4)
