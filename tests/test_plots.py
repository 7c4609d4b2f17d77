"""Figures from result files alone: ``hmdyn plot`` and ``Result.plot`` redraw every figure of
every analysis from its file (the same pixels the run drew, with the run's own settings read
back from the scenario text the file stores), each titled with its scene; the energy figure's
curves all in its legend; the sweep map's magnifying inset."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402
from scenes import make_scene  # noqa: E402

import hmdyn  # noqa: E402
from hmdyn import orchestrator  # noqa: E402
from hmdyn.cli import main  # noqa: E402
from hmdyn.registry import REGISTRY  # noqa: E402
from hmdyn.scenario import loads  # noqa: E402

#: one small scene per static analysis, each with settings away from the defaults that the
#: figures depend on (output.axis P, a dpi of 40, a subset of branches), so a redraw that fell
#: back on the defaults would not reproduce the run's pixels
STATIC = {
    "branches": """analysis: branches
beam: {slenderness: 20.5}
field: {alpha_deg: 170, pstar: 0.006}
branches: [B1, B2, B3]
output: {axis: P, dpi: 40, plots: [dy, shapes]}
""",
    "fold_locus": """analysis: fold_locus
beam: {slenderness: 20.5}
field: {alpha_deg: [180, 150, 120]}
output: {axis: P, dpi: 40, plots: [pstar]}
""",
    "family": """analysis: family
beam: {slenderness: 20.5}
field: {alpha_deg: [150, 170], pstar: 0.008}
family: {branch: B2}
output: {axis: P, dpi: 40, plots: [dx]}
""",
    "verify": """analysis: verify
beam: {slenderness: 20.5}
field: {alpha_deg: 170, pstar: 0.003}
verify: {samples: 1}
output: {axis: P, dpi: 40}
""",
    "critical_points": """analysis: critical_points
beam: {slenderness: 20.5}
field: {alpha_deg: 170}
critical_points: {count: 1}
output: {axis: P, dpi: 40, plots: [shapes]}
""",
}
#: the dynamic scene of tests/test_animate.py (130 -> 120 deg in 60 tau, held to 90 tau, N = 12)
DYNAMIC = {"field.program[1].tau": 60, "field.program[2].tau": 90, "numerics.N": 12,
           "output.every": 0.5, "output.dpi": 40, "output.gif.enabled": False,
           "output.plots": ["branches"]}


def _pixels(path):
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """``{analysis: RunOutput}``: each scene run as ``hmdyn run`` runs it, its figures drawn."""
    d = tmp_path_factory.mktemp("runs")
    out = {}
    for name, text in STATIC.items():
        sc = loads(text, source=str(d / f"{name}.yaml"))
        out[name] = orchestrator.run(sc, d / name)
    out["dynamics"] = orchestrator.run(make_scene(DYNAMIC, str(d / "dyn.yaml")), d / "dynamics")
    return out


@pytest.mark.parametrize("analysis", [*STATIC, "dynamics"])
def test_hmdyn_plot_redraws_every_figure_from_the_file_alone(runs, tmp_path, analysis, capsys):
    """The figures the run drew, redrawn by ``hmdyn plot`` from the result file into another
    folder, have the run's pixels: the settings the figures need (axis, dpi, branches) come
    from the scenario text the file stores, not from defaults. (Every figure each analysis
    offers is drawn from the file by the next test.)"""
    run = runs[analysis]
    assert run.figures  # the run drew the figures its output.plots names
    assert main(["plot", str(run.h5), "-o", str(tmp_path)]) == 0
    again = {p.name: p for p in tmp_path.glob("*.png")}
    assert sorted(again) == sorted(p.name for p in run.figures), capsys.readouterr().out
    for p in run.figures:
        a, b = _pixels(p), _pixels(again[p.name])
        assert a.shape == b.shape and np.array_equal(a, b), p.name
    # the run's dpi came back from the file: 40 dpi, not the default 150
    with Image.open(run.figures[0]) as im:
        w, h = im.size
    assert w < 400 and h < 400


def test_every_figure_is_titled_with_its_scene(runs):
    """Every figure of every analysis is drawn from its file (``Result.plot("all")``), and its
    title names the scene: the run's name and its slenderness, and for the dynamic run the
    program's angles and the damping (read back from the file)."""
    for analysis, run in runs.items():
        figs = hmdyn.open(run.h5).plot("all")
        assert set(figs) == set(REGISTRY[analysis].plots)
        for name, fig in figs.items():
            title = fig._suptitle.get_text() if fig._suptitle is not None else ""
            assert title.startswith(f"{analysis if analysis != 'dynamics' else 'dyn'}:"), (
                analysis, name, title)
            assert "L/h = 20.5" in title, (analysis, name, title)
    dyn = hmdyn.open(runs["dynamics"].h5).plot("tip")["tip"]._suptitle.get_text()
    assert "alpha 130 -> 120 deg" in dyn and "P* = 0.004" in dyn and "c = 0.3" in dyn


def test_energy_figure_labels_its_axes_and_every_curve_is_in_its_legend(runs):
    """The potential, the total and the kinetic energy each have a legend entry (the total
    hid the potential before), and every axis that shows them is labelled."""
    fig = hmdyn.open(runs["dynamics"].h5).plot("energy")["energy"]
    curves = [ln for ax in fig.axes for ln in ax.get_lines() if len(ln.get_xdata()) > 2]
    assert len(curves) == 3
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in
              ax.get_legend().get_texts()]
    assert sorted(labels) == sorted(ln.get_label() for ln in curves)
    assert all(ax.get_ylabel() for ax in fig.axes)
    # the total is drawn over the potential, in another style, so both stay visible
    pot, tot = (next(c for c in curves if w in c.get_label()) for w in ("potential", "total"))
    assert pot.get_linestyle() != tot.get_linestyle() and tot.get_zorder() >= pot.get_zorder()


def test_result_plot_in_memory_and_the_summary_kept_in_the_file(runs, tmp_path):
    """``hmdyn.run`` without a folder gives figures too (from the in-memory tree), and the
    summary the run printed is in the file: ``hmdyn.open(...).summary`` reads it back."""
    sc = loads(STATIC["critical_points"], source=str(tmp_path / "cp.yaml"))
    r = hmdyn.run(sc)
    figs = r.plot()  # default: the figures the scenario asks for
    assert list(figs) == ["shapes"]
    back = hmdyn.open(runs["critical_points"].h5)
    assert back.summary == runs["critical_points"].summary and back.summary
    assert r.summary and r.summary[0].startswith("critical points at alpha = 170 deg")


def test_plot_refuses_a_figure_the_analysis_does_not_offer(runs, capsys, tmp_path):
    rc = main(["plot", str(runs["verify"].h5), "--which", "energy", "-o", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "'energy' is not a figure of a verify result (allowed: verified, or all)" in err
    assert not list(tmp_path.iterdir())


def test_plot_writes_next_to_the_result_by_default(runs, tmp_path):
    import shutil

    h5 = tmp_path / "copy.h5"
    shutil.copy(runs["dynamics"].h5, h5)
    assert main(["plot", str(h5), "--which", "field"]) == 0
    name = hmdyn.open(h5).attrs["name"]
    assert (tmp_path / f"{name}_field.png").is_file()


def test_drawing_changes_no_global_matplotlib_state(runs, monkeypatch):
    """The figures are made without pyplot: no module of the results chooses a backend (each
    is imported again here with matplotlib.use watched) and no figure is left open, so a
    notebook keeps its own backend when Result.plot hands it figures."""
    import importlib

    import matplotlib
    import matplotlib.pyplot as plt

    from hmdyn.results import animate, plots, plots_dynamic, plots_sweep, style

    chosen = []
    monkeypatch.setattr(matplotlib, "use", lambda *a, **k: chosen.append(a))
    for m in (style, plots, plots_dynamic, plots_sweep, animate):
        importlib.reload(m)
    before = plt.get_fignums()
    figs = hmdyn.open(runs["branches"].h5).plot("all")
    assert len(figs) == len(REGISTRY["branches"].plots)
    assert chosen == [] and plt.get_fignums() == before


# --- the sweep map -----------------------------------------------------------------------------
def _sweep_tree(offsets):
    """A sweep table's tree over 9 field strengths and three ramps whose snap angles sit
    ``offsets`` (deg) apart on a 100-deg fall, and lags far apart."""
    import json

    x = np.linspace(0.003, 0.009, 9)
    taus = [250.0, 1000.0, 4000.0]
    px, pt = np.repeat(x, 3), np.tile(taus, 9)
    snap = 160.0 - 100.0 * (px - x[0]) / np.ptp(x) - np.tile(offsets, 9)
    lag = np.tile([1.2, 0.55, 0.22], 9)
    mp = {"x": "field.program[*].pstar", "second": "field.program[1].tau", "kind": "lines",
          "value": ["snap_alpha_deg", "lag_deg"], "legend": "ramp in {value:g} tau"}
    return {"@attrs": {"name": "m", "analysis": "sweep", "S": 12 * 20.5**2, "n_cells": 27},
            "sweep": {"keys": ["field.program[*].pstar", "field.program[1].tau"],
                      "@attrs": {"map": json.dumps(mp), "columns": "{}"}},
            "cells": {"params": {"field.program[*].pstar": px, "field.program[1].tau": pt},
                      "status": ["done"] * 27, "snap_alpha_deg": snap, "lag_deg": lag}}


def test_sweep_map_magnifies_curves_that_overlap():
    """Snap angles 0.5 and 1 deg apart on a 100-deg panel (a spread of 1 % of the panel, where
    the ramp curves and the fold line overlap) get an inset that magnifies them; lags 0.33 to
    0.98 deg apart on a 1.2-deg panel (far more than 3 % of it) do not."""
    from hmdyn.results import plots_sweep

    tree = _sweep_tree([0.0, 0.5, 1.0])
    fig = plots_sweep.plot_sweep(tree)
    left, right = fig.axes[0], fig.axes[1]
    insets = left.child_axes
    assert len(insets) == 1
    # the spread by hand: 1 deg at each x over the panel's 101 deg
    c = plots_sweep.closeness(tree["cells"]["params"]["field.program[*].pstar"],
                              tree["cells"]["params"]["field.program[1].tau"],
                              tree["cells"]["snap_alpha_deg"])
    assert c == pytest.approx(1.0 / 101.0, rel=1e-9)
    # around the middle field strength, a third of a step (0.00075) either side: the curves
    # fall 100 deg over 8 steps there, 8.3 deg across the inset, plus their 1-deg spread
    lo, hi = insets[0].get_xlim()
    assert (lo + hi) / 2 == pytest.approx(0.006) and hi - lo == pytest.approx(0.0005)
    lo, hi = insets[0].get_ylim()
    assert hi - lo == pytest.approx((100 / 8 * 2 / 3 + 1.0) * 1.24, rel=1e-6)
    assert not right.child_axes
    # curves 10 deg apart are legible without one
    fig = plots_sweep.plot_sweep(_sweep_tree([0.0, 10.0, 20.0]))
    assert not fig.axes[0].child_axes
