"""The work-precision study machinery (hmdyn bench) on a short snap scene and a small grid."""

import csv
import json

import numpy as np
import pytest
from references import FOLD_ALPHA
from scenes import make_scene

from hmdyn.analyses import workprecision as bench
from hmdyn.cli import main

#: the base scene (tests/scenes.py) on the flagship's B3 at 180 deg, turned to 110 deg in
#: 100 tau (7x the flagship's rate) and held 60 tau: one short snap
SHORT = {"field.program": [{"tau": 0, "alpha_deg": 180, "pstar": 0.004},
                           {"tau": 100, "alpha_deg": 110, "pstar": 0.004},
                           {"tau": 160, "alpha_deg": 110, "pstar": 0.004}]}

#: where SHORT's field passes the B3 fold by shooting (tests/references.py)
TAU_FOLD = 100.0 * (180.0 - FOLD_ALPHA) / 70.0

GRID = {"N": (8, 12), "rtol": (1e-3, 1e-5, 1e-7), "integrators": ("cvode",), "levels_N": 8,
        "static_N": (6, 8, 12, 16),
        "reference": {"N": 20, "rtol": 1e-10, "max_order": 5, "check_N": 16,
                      "check_rtol": 1e-9},
        "reference_undamped": {"rtol": 1e-8, "max_order": None, "check_rtol": 1e-7,
                               "rtol_min": 1e-5}}


@pytest.fixture(scope="module")
def result():
    return bench.study(make_scene(SHORT, "short.yaml"), GRID, every=0.1)


def test_every_cell_runs_and_finds_the_snap(result):
    rows = result["rows"]
    assert len(rows) == len(bench.configs(GRID))
    for r in rows:
        assert r["status"] == "ok", r.get("reason")
        assert np.isfinite([r["accuracy"], r["err_max"], r["wall_s"]]).all()
        # every run snaps B3 -> B2 after the field passes the shooting fold (FOLD_ALPHA, at
        # tau 78.31 on this ramp) and before the ramp ends (measured 80.47-81.48 over the
        # grid: inertia and damping delay it 2-3 tau); it only had to be finite before
        assert TAU_FOLD < r["snap_tau"] < 100.0, (r["N"], r["rtol"], r["inertia"])
        # the pointwise error is the snap's: in its window a timing error times the tip speed
        # (~7 rad/tau) dwarfs the quasi-static error before it (measured ratio 98 to 810
        # over the grid; a max of a subset could never fail the >= that stood here)
        assert r["err_max"] > 30 * r["err_pre"], (r["N"], r["rtol"], r["inertia"])


def test_tighter_tolerance_is_more_accurate(result):
    full = [r for r in result["rows"] if r["inertia"] == "full" and r["eta"] == 0.01]
    acc = {(r["N"], r["rtol"]): r["accuracy"] for r in full}
    assert acc[(12, 1e-7)] < 0.1 * acc[(12, 1e-3)]
    # at N = 8 the spatial error is the floor: tightening rtol stops paying
    assert acc[(8, 1e-7)] > 10 * acc[(12, 1e-7)]
    # the snap angle converges too, and is the well-conditioned measure of the snap
    alpha = {(r["N"], r["rtol"]): r["err_snap_alpha"] for r in full}
    assert alpha[(12, 1e-7)] < 1e-5 < alpha[(12, 1e-3)]


def test_references_agree_and_the_statics_converge_spectrally(result):
    for ref in result["references"]:
        assert ref["floor"]["accuracy"] < 1e-5
    err = {r["N"]: r["err"] for r in result["static"]}
    assert err[16] < 1e-3 * err[6]
    # cheaper model levels are compared with the full model too: the overdamped flow snaps
    # 0.68-0.71 deg (1.19e-2..1.24e-2 rad) away from it, the translational model (no O(1/S)
    # rotary term) 2.7e-4..6.5e-4 rad; asserted 5e-3..3e-2 and below a tenth of that
    od = [r["model_err_snap_alpha"] for r in result["rows"] if r["inertia"] == "none"]
    tr = [r["model_err_snap_alpha"] for r in result["rows"] if r["inertia"] == "translational"]
    assert len(od) == len(tr) == 3
    assert all(5e-3 < e < 3e-2 for e in od) and max(tr) < 0.1 * min(od)


def test_recommendation_is_robust():
    def row(rtol, acc, wall):
        return {"status": "ok", "inertia": "full", "c_visc": 0.3, "eta": 0.01,
                "integrator": "cvode", "N": 12, "family": "F", "rtol": rtol, "accuracy": acc,
                "wall_s": wall, "steps": 1, "err_max": acc}

    # rtol 1e-4 meets 1e-3 by luck (its tighter neighbour does not): not recommended
    rows = [row(1e-3, 5e-3, 0.1), row(1e-4, 4e-4, 0.2), row(1e-5, 2e-3, 0.3),
            row(1e-6, 1e-4, 0.4), row(1e-7, 2e-6, 0.5)]
    rec = {r["target"]: r for r in bench.recommend(rows, (1e-3, 1e-5, 4e-6, 1e-6))}
    assert rec[1e-3]["rtol"] == 1e-6
    # the tightest cell has no neighbour to confirm it: it needs a 4x margin
    assert rec[1e-5]["rtol"] == 1e-7  # 2e-6 <= 1e-5 / 4
    assert rec[4e-6]["integrator"] is None  # 2e-6 meets 4e-6, but not with the margin
    assert rec[1e-6]["integrator"] is None


def test_files_are_written_and_readable(result, tmp_path):
    paths = bench.write(result, tmp_path)
    assert sorted(p.name for p in paths) == ["workprecision.csv", "workprecision.json",
                                             "workprecision.png"]
    back = json.loads((tmp_path / "workprecision.json").read_text())
    assert len(back["rows"]) == len(result["rows"]) and "provenance" in back
    with open(tmp_path / "workprecision.csv") as fh:
        assert len(list(csv.DictReader(fh))) == len(result["rows"])
    assert (tmp_path / "workprecision.png").stat().st_size > 10_000
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporary files


def test_bench_of_a_static_scenario_is_a_one_line_error(tmp_path, capsys):
    sc = tmp_path / "static.yaml"
    sc.write_text("analysis: branches\nbeam: {slenderness: 20.5}\n"
                  "field: {alpha_deg: 170, pstar: {max: 0.02}}\n")
    assert main(["bench", str(sc), "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "dynamics" in err and "static.yaml" in err
