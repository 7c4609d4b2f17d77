"""Sweeps on Dask: cells validated before anything runs, each cell equal to its own run, a real
local cluster, a scheduler and a worker started with Dask's own command line, a failing cell,
a resumed sweep that recomputes nothing and an interrupted one that keeps its cells."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from references import FOLD_ALPHA

from hmdyn.analyses import dynamic_run as dynamics
from hmdyn.results import io
from hmdyn.scenario import ScenarioError, loads
from hmdyn.sweep import load_sweep, loads_sweep, run_sweep

HMDYN = [sys.executable, "-m", "hmdyn"]

#: a short ramp through the fold of B3 (125.18 deg at P* = 0.004, Fig. 8): each cell snaps
#: B3 -> B2 within 40 tau; accuracy 1e-3 and no tolerance rerun keep a cell near a second
BASE = """
  analysis: dynamics
  beam: {slenderness: 20.5}
  field:
    program:
      - {tau: 0, alpha_deg: 128, pstar: 0.004}
      - {tau: 40, alpha_deg: 122, pstar: 0.004}
      - {tau: 60, alpha_deg: 122, pstar: 0.004}
  initial: {branch: B3}
  numerics: {accuracy: 1.0e-3, error_estimate: false}
  output: {every: 0.5}
"""


def _sweep(tmp_path, grid: str, name="sw", extra="") -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(f"schema: 1\nanalysis: sweep\nbase:{BASE}sweep:\n  grid:\n{grid}{extra}")
    return p


def _err(text, source="s.yaml") -> str:
    with pytest.raises(ScenarioError) as exc:
        loads_sweep(text, source=source)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


# --- validation, before anything runs ----------------------------------------------------------
def test_cells_are_the_cartesian_product_with_zip_groups_as_one_axis(tmp_path):
    p = _sweep(tmp_path, "    field.program[*].pstar: [0.0039, 0.004]\n",
               extra="  zip:\n    field.program[1].tau: [30, 40, 50]\n"
                     "    field.program[2].tau: [50, 60, 70]\n")
    sw = load_sweep(p)
    assert len(sw.cells) == 2 * 3
    # the last axis fastest; the zip keys move together
    got = [(dict(c.overrides)["field.program[*].pstar"], dict(c.overrides)["field.program[1].tau"],
            dict(c.overrides)["field.program[2].tau"]) for c in sw.cells]
    assert got == [(0.0039, 30, 50), (0.0039, 40, 60), (0.0039, 50, 70),
                   (0.004, 30, 50), (0.004, 40, 60), (0.004, 50, 70)]
    sc = loads(sw.cells[4].text)
    prog = sc.program()
    assert [bp["pstar"] for bp in prog] == [0.004] * 3  # [*] sets every breakpoint
    assert [bp["tau"] for bp in prog] == [0.0, 40.0, 60.0]
    assert len({c.hash for c in sw.cells}) == 6


def test_log_spacing_is_geometric(tmp_path):
    p = _sweep(tmp_path, "    model.damping.viscous: {from: 0.01, to: 10, num: 4, log: true}\n")
    vals = [dict(c.overrides)["model.damping.viscous"] for c in load_sweep(p).cells]
    assert vals == pytest.approx([0.01, 0.1, 1.0, 10.0], rel=1e-12)  # 10^(-2..1)


@pytest.mark.parametrize("grid, expect", [
    ("    model.damping.viscus: [0.3]\n", ["model.damping.viscus", "did you mean viscous"]),
    ("    field.program[7].tau: [10]\n", ["field.program[7].tau", "out of range", "0..2"]),
    ("    field.program.tau: [10]\n", ["field.program.tau", "[*] for every breakpoint"]),
    ("    model.damping: [1]\n", ["model.damping", "a section"]),
    ("    analysis: [branches]\n", ["analysis", "cannot be varied"]),
    ("    model.damping.viscous: []\n", ["sweep.grid.model.damping.viscous", "empty"]),
    ("    model.damping.viscous: {from: 1, to: 2}\n", ["model.damping.viscous", "num"]),
    ("    model.damping.viscous: {from: 0, to: 2, num: 3, log: true}\n", ["log spacing"]),
])
def test_a_mistake_in_the_sweep_is_one_line_naming_the_key(tmp_path, grid, expect):
    msg = _err(_sweep(tmp_path, grid).read_text(), source=str(tmp_path / "sw.yaml"))
    for e in expect:
        assert e in msg, msg


def test_a_bad_cell_is_named_with_its_values_before_anything_runs(tmp_path):
    # the second value makes an invalid scenario: the message names the cell, its values and
    # the scenario key, exactly as a file with that value would be refused
    msg = _err(_sweep(tmp_path, "    model.damping.viscous: [0.3, -1.0]\n").read_text())
    assert "cell 1 (model.damping.viscous = -1.0)" in msg
    assert "model.damping.viscous: -1.0 is out of range (allowed: >= 0)" in msg


def test_zip_lists_of_unequal_length_are_refused(tmp_path):
    msg = _err(_sweep(tmp_path, "    model.damping.viscous: [0.3]\n",
                      extra="  zip:\n    field.program[1].tau: [30, 40]\n"
                            "    field.program[2].tau: [50]\n").read_text())
    assert "equal lengths" in msg and "field.program[1].tau: 2" in msg


def test_check_validates_every_cell_and_run_refuses_the_same_in_one_line(tmp_path):
    p = _sweep(tmp_path, "    model.damping.viscous: [0.3, -1.0]\n")
    for cmd in (["check", str(p)], ["run", str(p), "-o", str(tmp_path / "o")]):
        r = subprocess.run([*HMDYN, *cmd], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and r.stdout == ""
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hmdyn: error: ") and "cell 1" in lines[0]
    assert not (tmp_path / "o").exists()  # refused before any work


def test_the_flagship_sweep_is_the_dynamic_snap_locus_asked_for():
    """scenarios/snap_locus.yaml: at least 12 values of P* over 0.0025-0.009 at L/h = 20.5,
    for ramps of 250, 1000 and 4000 tau, every cell a valid scenario starting on B3."""
    root = Path(__file__).parent.parent / "scenarios"
    sw = load_sweep(root / "snap_locus.yaml")
    ps = sorted({dict(c.overrides)["field.program[*].pstar"] for c in sw.cells})
    assert len(ps) >= 12 and ps[0] == 0.0025 and ps[-1] == pytest.approx(0.009, rel=1e-12)
    ramps = set()
    for c in sw.cells:
        sc = loads(c.text)
        prog = sc.program()
        assert sc.beam.slenderness == pytest.approx(20.5)
        assert sc.data["initial"]["branch"] == "B3"
        assert {bp["pstar"] for bp in prog} == {dict(c.overrides)["field.program[*].pstar"]}
        start = max(bp["tau"] for bp in prog if bp["alpha_deg"] == 180)
        end = min(bp["tau"] for bp in prog if bp["alpha_deg"] < 180)
        ramps.add(end - start)
    assert ramps == {250, 1000, 4000}
    assert sw.map["overlay"] == "fold_locus"
    assert len(sw.cells) == len(ps) * 3


def test_lag_behind_the_fold_follows_the_slow_passage_law():
    """The snap's lag behind the static fold in the sweep table against a closed form: a slow
    passage through a saddle-node (fold) at parameter rate eps lags by c eps^(2/3) to leading
    order (Haberman, SIAM J. Appl. Math. 37, 1979), so each 4x slower ramp divides the lag by
    4^(2/3) = 2.520. Measured on the ramp 127 -> 123 deg through the B3 fold at P* = 0.004:
    2.447, 2.511, 2.539 for 40 -> 160 -> 640 -> 2560 tau (the faster pair still carries the
    next-order term); the slow pairs are held to 2 % (an exponent of 0.6 or 0.7 would miss
    by 9 % or 5 %)."""
    from hmdyn.sweep import run_cell

    text = (f"schema: 1\nanalysis: sweep\nbase:{BASE}"
            "sweep:\n  zip:\n    field.program[1].tau: [160, 640, 2560]\n"
            "    field.program[2].tau: [200, 680, 2600]\n")
    text = text.replace("alpha_deg: 128", "alpha_deg: 127").replace("alpha_deg: 122",
                                                                      "alpha_deg: 123")
    text = text.replace("accuracy: 1.0e-3, error_estimate: false", "accuracy: 1.0e-6")
    rows = [run_cell(c) for c in loads_sweep(text).cells]
    assert [r["status"] for r in rows] == ["done"] * 3
    lag = np.array([r["lag_deg"] for r in rows])
    assert np.all(lag > 0)
    assert lag[:-1] / lag[1:] == pytest.approx([4 ** (2 / 3)] * 2, rel=0.02)
    # each lag is resolved: its uncertainty is far below the differences measured
    assert max(r["snap_alpha_err_deg"] for r in rows) < 1e-4


# --- running ---------------------------------------------------------------------------------
def _single(cell) -> dynamics.Simulation:
    return dynamics.simulate(loads(cell.text, source=cell.source, name=cell.name))


def test_local_cluster_of_two_processes_every_cell_equals_its_single_run(tmp_path):
    """A real LocalCluster of two worker processes; one of them is killed (SIGKILL) once a
    cell has finished: the scheduler retries its cell on a worker that lives, and every cell
    still equals its own run in this process."""
    import threading

    from distributed import Client, LocalCluster

    p = _sweep(tmp_path, "    field.program[*].pstar: [0.0039, 0.004, 0.0041]\n"
                         "    model.damping.viscous: [0.3, 0.6]\n")
    sw = load_sweep(p)
    h5 = tmp_path / "out" / "sw.h5"
    result = {}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        def go():
            result["out"] = run_sweep(sw, tmp_path / "out", scheduler=cluster.scheduler_address,
                                      bar=False)

        th = threading.Thread(target=go)
        th.start()
        t0 = time.time()
        while not h5.exists() and time.time() - t0 < 120:
            time.sleep(0.02)
        pids = client.run(os.getpid)
        killed = sorted(pids.values())[0]
        os.kill(killed, signal.SIGKILL)
        th.join(timeout=300)
    out = result["out"]
    rows = out.rows
    assert [r["status"] for r in rows] == ["done"] * 6
    workers = {r["worker"] for r in rows}
    # long-lived worker processes, not one process per cell: the two first and the one the
    # nanny started in place of the killed one
    assert len(workers) <= 3
    for cell, row in zip(sw.cells, rows, strict=True):
        sim = _single(cell)  # the same scenario run in this process
        s = sim.snaps[0]
        assert row["n_steps"] == sim.result.n_steps
        assert row["snap_alpha_deg"] == s["alpha_deg"] and row["snap_tau"] == s["tau"]
        assert (row["branch_from"], row["branch_to"]) == (s["branch_from"], s["branch_to"])
        assert row["final_branch"] == sim.final_static["branch"] == "B2"
        assert row["fold_alpha_deg"] == sim.tracks["B3"].fold["alpha_deg"]
    # physics, independent of the sweep: the snap comes after the static fold (inertia and
    # damping delay it), by less than the 6 deg the ramp covers, and more damping delays it
    # more (measured 0.59-0.60 deg at c = 0.3, 0.79-0.80 at 0.6); the fold of the P* = 0.004
    # cells is the shooting fold of tests/references.py (measured 1.1e-4 deg off: the N = 12
    # of the 1e-3 preset, as test_dynamics.FOLD_TOL_N12 says; held to 2e-4)
    lags = np.array([r["lag_deg"] for r in rows])
    assert np.all(lags > 0) and np.all(lags < 6)
    assert np.all(lags[1::2] > lags[::2] + 0.1)  # the cells alternate c = 0.3, 0.6
    for r in rows[2:4]:
        assert r["fold_alpha_deg"] == pytest.approx(FOLD_ALPHA, abs=2e-4)
    # the file holds the table, the swept values, the scenario texts and the provenance
    t = io.read_tree(out.h5)
    assert t["@attrs"]["analysis"] == "sweep" and t["@attrs"]["scenario"] == p.read_text()
    assert np.allclose(t["cells"]["params"]["field.program[*].pstar"],
                       [0.0039, 0.0039, 0.004, 0.004, 0.0041, 0.0041])
    assert np.array_equal(t["cells"]["snap_alpha_deg"], [r["snap_alpha_deg"] for r in rows])
    assert [loads(x).program()[0]["pstar"] for x in t["cells"]["scenario"]][::2] == [
        0.0039, 0.004, 0.0041]
    csv = out.csv.read_text().splitlines()
    assert len(csv) == 7 and csv[0].startswith("field.program[*].pstar,model.damping.viscous,")
    assert out.figures[0].exists() and out.figures[0].stat().st_size > 10_000


def _rows(h5):
    t = io.read_tree(h5)
    c = t["cells"]
    return {str(h): (str(s), float(w)) for h, s, w in
            zip(np.atleast_1d(c["hash"]), np.atleast_1d(c["status"]),
                np.atleast_1d(c["wall_time"]), strict=True)}


def test_failing_cell_interrupt_and_resume(tmp_path):
    # 8 cells on one worker; B5 does not exist at P* = 0.004 (it is born at the second
    # pitchfork, P* = 0.0133 at 180 deg): those cells fail with a message, the rest go on
    p = _sweep(tmp_path, "    initial.branch: [B3, B5]\n"
                         "    field.program[*].pstar: [0.0039, 0.00395, 0.004, 0.0041]\n")
    out = tmp_path / "out"
    h5 = out / "sw.h5"
    env = dict(os.environ)
    cmd = [*HMDYN, "run", str(p), "-o", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)
    t0 = time.time()
    while not h5.exists() and time.time() - t0 < 120:
        time.sleep(0.05)
    assert h5.exists(), proc.communicate()
    proc.send_signal(signal.SIGINT)
    so, se = proc.communicate(timeout=120)
    assert proc.returncode == 130, se
    assert "cells finished in this run are kept" in se and "Traceback" not in se
    first = _rows(h5)
    assert 1 <= len(first) < 8  # interrupted: some cells kept, not all run
    assert not list(out.glob(".*.tmp"))  # no temporaries left
    # resume: only the missing cells run; the kept ones are not recomputed
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{len(first)} already in" in r.stderr and f"{8 - len(first)} to run" in r.stderr
    second = _rows(h5)
    assert len(second) == 8
    assert all(second[h] == first[h] for h in first)
    t = io.read_tree(h5)
    status = dict(zip(np.atleast_1d(t["cells"]["params"]["initial.branch"]).astype(str),
                      np.atleast_1d(t["cells"]["status"]).astype(str), strict=False))
    assert status == {"B3": "done", "B5": "failed"}
    msgs = [str(m) for m, b in zip(np.atleast_1d(t["cells"]["message"]),
                                   np.atleast_1d(t["cells"]["params"]["initial.branch"]),
                                   strict=True) if str(b) == "B5"]
    assert len(msgs) == 4 and all("B5" in m for m in msgs)
    # a third run recomputes nothing and leaves the table's rows as they were
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "8 already in" in r.stderr and "0 to run" in r.stderr
    assert _rows(h5) == second


def test_a_scheduler_and_a_worker_started_by_dask_s_command_line(tmp_path):
    sched_file = tmp_path / "scheduler.json"
    # Dask's own command line, from the environment this Python runs in
    exe = Path(sys.executable).with_name("dask")
    dask = [str(exe), "scheduler"] if exe.exists() else [
        sys.executable, "-m", "distributed.cli.dask_scheduler"]
    worker_cmd = [str(exe), "worker"] if exe.exists() else [
        sys.executable, "-m", "distributed.cli.dask_worker"]
    sched = subprocess.Popen([*dask, "--port", "0", "--no-dashboard", "--scheduler-file",
                              str(sched_file)], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    worker = None
    try:
        t0 = time.time()
        while not sched_file.exists() and time.time() - t0 < 60:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        worker = subprocess.Popen([*worker_cmd, address, "--nworkers", "1", "--nthreads", "1",
                                   "--no-dashboard"], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        p = _sweep(tmp_path, "    field.program[*].pstar: [0.004, 0.0041]\n")
        r = subprocess.run([*HMDYN, "run", str(p), "-o", str(tmp_path / "out"), "--scheduler",
                            address], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        t = io.read_tree(tmp_path / "out" / "sw.h5")
        assert list(np.atleast_1d(t["cells"]["status"]).astype(str)) == ["done", "done"]
        # the cell ran in the worker process started above, and equals its own run
        assert {str(w).split(":")[1] for w in np.atleast_1d(t["cells"]["worker"])} != {
            str(os.getpid())}
        cell = load_sweep(p).cells[1]
        assert float(np.atleast_1d(t["cells"]["snap_alpha_deg"])[1]) == _single(
            cell).snaps[0]["alpha_deg"]
    finally:
        for proc in (worker, sched):
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


def test_an_unreachable_scheduler_is_one_line(tmp_path, monkeypatch):
    import hmdyn.sweep as sweep_mod

    monkeypatch.setattr(sweep_mod, "CONNECT_TIMEOUT", 1.0)
    sw = load_sweep(_sweep(tmp_path, "    field.program[*].pstar: [0.004]\n"))
    with pytest.raises(ScenarioError) as exc:
        run_sweep(sw, tmp_path / "out", scheduler="tcp://127.0.0.1:9", bar=False)
    msg = str(exc.value)
    assert msg.startswith("--scheduler tcp://127.0.0.1:9: cannot connect") and "\n" not in msg
    assert not (tmp_path / "out").exists()


def test_summary_names_the_cells_that_missed_their_accuracy_target():
    """A preset is measured on the flagship; a cell far from it can miss its target. The
    summary counts the cells whose own estimate met ``numerics.accuracy`` and names those that
    did not (cells without a target or without an estimate are not counted)."""
    from hmdyn.sweep import _targets

    nan = float("nan")
    rows = [{"index": 0, "accuracy_target": 1e-6, "accuracy_estimate": 4e-7},
            {"index": 1, "accuracy_target": 1e-6, "accuracy_estimate": 1.9e-6},
            {"index": 2, "accuracy_target": nan, "accuracy_estimate": 1e-3},
            {"index": 3, "accuracy_target": 1e-6, "accuracy_estimate": nan}]
    (line,) = _targets(rows)
    assert line.startswith("  accuracy target met by 1 of 2 cells (their own estimates); "
                           "NOT met by cells 1 (worst: cell 1, 1.9e-06 rad for 1e-06;")
    assert _targets(rows[:1]) == ["  accuracy target met by 1 of 1 cells (their own estimates)"]
    assert _targets(rows[2:3]) == []


def test_a_table_from_before_a_new_column_resumes(tmp_path):
    """A sweep table written before a column existed (accuracy_target is new) is resumed, not
    refused with a KeyError: its finished cells keep their values and the new column reads as
    not recorded (NaN)."""
    import h5py

    from hmdyn.sweep import _existing, _table_tree
    from hmdyn.sweep.cell import _failed_row

    sw = load_sweep(_sweep(tmp_path, "    field.program[*].pstar: [0.0039, 0.004]\n"))
    rows = [dict(_failed_row("kept"), index=c.index, hash=c.hash, worker="w")
            for c in sw.cells]
    h5 = tmp_path / "sw.h5"
    io.write_tree(h5, _table_tree(sw, rows, {}, {}))
    with h5py.File(h5, "a") as f:
        del f["cells/accuracy_target"]
    back = _existing(h5, sw)
    assert [r["message"] for r in back] == ["kept", "kept"]
    assert all(np.isnan(r["accuracy_target"]) for r in back)


def test_a_row_holds_its_cells_own_measures(tmp_path):
    """The row of one cell against what the row's documentation says (hmdyn.sweep.COLUMNS),
    each from an independent source: the ramp is linear (6 deg in 40 tau), so the lag in
    alpha is the lag in tau times 0.15 deg/tau exactly, and both are positive (the snap comes
    after the fold: inertia delays it); error_estimate is the /solver error_estimate of the
    same scenario written by ``hmdyn.run`` (issue 21: no test read lag_tau or error_estimate;
    a flipped sign and another estimate in the column went through)."""
    import hmdyn
    from hmdyn.sweep import run_cell

    p = _sweep(tmp_path, "    field.program[*].pstar: [0.004]\n")
    text = p.read_text().replace("error_estimate: false", "error_estimate: true")
    p.write_text(text)
    cell = load_sweep(p).cells[0]
    row = run_cell(cell)
    assert row["status"] == "done", row["message"]
    assert row["lag_tau"] > 0 and row["lag_deg"] > 0
    assert row["fold_alpha_deg"] == pytest.approx(FOLD_ALPHA, abs=2e-4)  # as above: 1.1e-4
    # measured: lag_deg = 0.15 lag_tau to 1e-12 (both from the same snap and fold times)
    assert row["lag_deg"] == pytest.approx(0.15 * row["lag_tau"], rel=1e-9)
    assert row["snap_tau"] - row["lag_tau"] == pytest.approx(
        40.0 * (128.0 - row["fold_alpha_deg"]) / 6.0, rel=1e-9)  # the fold's tau on the ramp
    solver = hmdyn.run(loads(cell.text, source=cell.source, name=cell.name)).solver
    assert np.isfinite(row["error_estimate"])
    assert row["error_estimate"] == solver["error_estimate"]
    assert row["accuracy_estimate"] == solver["error_estimate_accuracy"]
    assert row["accuracy_target"] == 1e-3


def test_a_cell_row_in_si_units_and_a_snap_before_its_fold():
    """sweep.cell._record of a snap (a stand-in simulation, the row's arithmetic alone) on a
    beam given in SI units: snap_t_s = snap_tau T0 with T0 = sqrt(rho A L^4 / (E I)) =
    (L^2 / h) sqrt(12 rho / E) (Eq. 15; a rectangle), snap_Ba_T = P* G mu0 / |B0r| with
    G = E / 3 (Sec. 3); a snap that comes before the fold it is measured against (an early
    one, under a drive) has a negative lag in tau and in alpha. A failed cell's row counts
    no snap and no step; a Cell cannot be changed once made (it is shipped to workers)."""
    import dataclasses
    import math
    from types import SimpleNamespace

    from hmdyn.sweep.cell import Cell, _failed_row, _record

    sc = loads("analysis: dynamics\ninitial: {branch: B3}\n"
               "beam: {physical: {L: 0.0205, h: 0.001, E: 900000.0, Br: 0.1, rho: 1100.0}}\n"
               "field:\n  program:\n    - {tau: 0, alpha_deg: 128, pstar: 0.004}\n"
               "    - {tau: 40, alpha_deg: 122, pstar: 0.004}\n")
    snap = {"tau": 30.0, "alpha_deg": 123.5, "pstar": 0.004, "branch_from": "B3",
            "branch_to": "B2"}
    sim = SimpleNamespace(result=SimpleNamespace(n_steps=10, wall_time=0.1), snaps=[snap],
                          final_static={"branch": "B2"}, error_estimate=1e-4, estimates={},
                          accuracy=None, settle=None,
                          tracks={"B3": SimpleNamespace(fold={"tau": 33.0,
                                                              "alpha_deg": 123.05})})
    row = _record(sim, sc)
    T0 = 0.0205**2 / 0.001 * math.sqrt(12 * 1100.0 / 900000.0)
    assert row["snap_t_s"] == pytest.approx(30.0 * T0, rel=1e-14)
    assert row["snap_Ba_T"] == pytest.approx(0.004 * 3e5 * 4e-7 * math.pi / 0.1, rel=1e-14)
    assert row["lag_tau"] == pytest.approx(-3.0, rel=1e-15)
    assert row["lag_deg"] == pytest.approx(-0.45, rel=1e-12)
    failed = _failed_row("no branch B3 here")
    assert (failed["status"], failed["n_snaps"], failed["n_steps"]) == ("failed", 0, 0)
    cell = Cell(0, (), sc.text, "s.yaml", "s", ".", "h")
    with pytest.raises(dataclasses.FrozenInstanceError):
        cell.figures = True


def test_a_cell_writes_its_figures_only_when_asked(tmp_path):
    """A cell kept with its result file (save_dir) draws the dynamics analysis' default
    figures when the sweep asks for figures, as ``hmdyn run`` would, and none otherwise (the
    result file either way)."""
    import dataclasses

    from hmdyn.registry import REGISTRY
    from hmdyn.sweep import run_cell

    p = _sweep(tmp_path, "    field.program[*].pstar: [0.004]\n")
    p.write_text(p.read_text().replace("output: {every: 0.5}",
                                       "output: {every: 0.5, gif: {enabled: false}}"))
    cell = load_sweep(p).cells[0]
    for figures in (True, False):
        out = tmp_path / f"cells_{figures}"
        out.mkdir()
        t0 = time.perf_counter()
        row = run_cell(dataclasses.replace(cell, save_dir=str(out), figures=figures))
        assert row["status"] == "done", row["message"]
        assert 0.0 < row["wall_time"] <= time.perf_counter() - t0  # the cell's own time
        pngs = {f.name for f in out.glob("*.png")}
        want = {f"{cell.name}_{w}.png" for w in REGISTRY["dynamics"].default_plots}
        assert pngs == (want if figures else set()), (figures, pngs)
        assert (out / f"{cell.name}.h5").exists()
