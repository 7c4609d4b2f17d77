"""Animated GIFs of dynamic results (hmdyn.results.animate)."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402
from scenes import make_scene  # noqa: E402

from hmdyn import orchestrator  # noqa: E402
from hmdyn.results import animate as anim  # noqa: E402
from hmdyn.results import io  # noqa: E402

#: the base scene (tests/scenes.py) rotated in 60 tau, held to 90 tau, at N = 12
SCENE = {"field.program[1].tau": 60, "field.program[2].tau": 90, "numerics.N": 12,
         "output.every": 0.5}

SMALL = {"size": (3.0, 2.25), "dpi": 40}  # 120 x 90 pixels: fast


@pytest.fixture(scope="module")
def h5(tmp_path_factory):
    d = tmp_path_factory.mktemp("anim")
    sc = make_scene(SCENE, str(d / "a.yaml"))
    return orchestrator.run(sc, d, figures=False).h5


@pytest.fixture(scope="module")
def tree(h5):
    return io.read_tree(h5)


def _frames(path):
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB"), dtype=np.int16))
        return out


def _snap_window(tree):
    """Interval where the tip rotates fast (the snap), from the stored history."""
    tau, thL = tree["time"]["tau"], tree["tip"]["theta_L"]
    rate = np.abs(np.gradient(thL, tau))
    fast = tau[rate > 0.2 * rate.max()]
    return fast.min() - 0.5, fast.max() + 0.5


def test_gif_frame_count_and_size(h5, tmp_path):
    calls = []
    out = anim.animate(h5, tmp_path / "a.gif", frames=12, fps=10,
                       progress=lambda i, n: calls.append((i, n)), **SMALL)
    assert out == tmp_path / "a.gif"
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 12
        assert im.size == (120, 90)
        assert im.info["duration"] == 100
    assert calls == [(i, 12) for i in range(1, 13)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif"]


def test_frames_follow_the_motion(h5, tree, tmp_path):
    lo, hi = _snap_window(tree)
    tau = tree["time"]["tau"]
    assert tau[0] < lo < hi < tau[-1] - 20  # the scenario snaps, then holds
    args = (tau, tree["tip"]["theta_L"], tree["tip"]["dx"], tree["tip"]["dy"])
    warped = anim.frame_times(*args, frames=40, warp=True)
    uniform = anim.frame_times(*args, frames=40, warp=False)
    np.testing.assert_allclose(uniform, np.linspace(tau[0], tau[-1], 40))
    assert warped[0] == tau[0] and warped[-1] == tau[-1] and np.all(np.diff(warped) >= 0)
    inside = lambda t: int(np.sum((t >= lo) & (t <= hi)))  # noqa: E731
    assert inside(warped) > 2 * max(inside(uniform), 1)

    # Uniform frames: consecutive frames differ more across the snap than in the final hold.
    n = 40
    out = anim.animate(h5, tmp_path / "u.gif", frames=n, warp=False, inset=False, **SMALL)
    imgs = _frames(out)
    # Compare only the beam's pixels (tab:blue): the changing tau text would mask the motion.
    blue = [np.abs(im - (31, 119, 180)).sum(axis=-1) < 90 for im in imgs]
    diff = np.array([np.sum(a ^ b) for a, b in zip(blue[:-1], blue[1:], strict=True)])
    mid = 0.5 * (uniform[:-1] + uniform[1:])
    span = 0.5 * (uniform[1] - uniform[0])
    at_snap = diff[(mid + span >= lo) & (mid - span <= hi)]
    hold = diff[mid > hi + 25]
    assert at_snap.size and hold.size
    assert at_snap.max() > 5 * max(hold.max(), 1), (at_snap, hold)


def test_static_result_has_no_time_history(tmp_path):
    from hmdyn import statics
    from hmdyn.model.physics import Beam, slenderness_to_S

    p = tmp_path / "static.h5"
    d = statics.branch_diagram(Beam(slenderness_to_S(20.5)), 90.0, 0.004, N=12,
                               points_per_branch=20)
    tree = io.diagram_tree(d)
    tree["@attrs"].update(io.provenance("", analysis="branches"))  # as `hmdyn branches` does
    io.write_tree(p, tree)
    with pytest.raises(io.ResultFileError) as exc:
        anim.animate(p, tmp_path / "s.gif", **SMALL)
    msg = str(exc.value)
    assert str(p) in msg and "no time history" in msg and "'branches'" in msg
    assert "\n" not in msg
    assert not (tmp_path / "s.gif").exists()


def test_missing_file(tmp_path):
    with pytest.raises(io.ResultFileError, match="no such file"):
        anim.animate(tmp_path / "nope.h5", tmp_path / "n.gif")


@pytest.mark.parametrize(("opt", "value"), [
    ("frames", 1), ("frames", 2.5), ("frames", True), ("fps", 0), ("fps", -3),
    ("dpi", 0), ("size", (0, 3)), ("size", (4, -1)), ("size", "big"),
])
def test_bad_options(h5, tmp_path, opt, value):
    with pytest.raises(ValueError, match=opt):
        anim.animate(h5, tmp_path / "b.gif", **{opt: value})
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("stage", ["render", "save"])
def test_failure_leaves_no_partial_gif(h5, tmp_path, monkeypatch, stage):
    target = tmp_path / "x.gif"
    if stage == "render":
        calls = []

        def boom(i, n):
            calls.append(i)
            if i == 3:
                raise RuntimeError("interrupted")

        with pytest.raises(RuntimeError, match="interrupted"):
            anim.animate(h5, target, frames=6, progress=boom, **SMALL)
    else:
        real_save = Image.Image.save

        def half_save(self, fp, *a, **k):
            real_save(self, fp, *a, **k)  # the temp file now holds a whole GIF ...
            raise OSError("disk full")  # ... and the write still fails

        monkeypatch.setattr(Image.Image, "save", half_save)
        with pytest.raises(OSError, match="disk full"):
            anim.animate(h5, target, frames=4, **SMALL)
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_animate_cli_and_bad_option(tmp_path, h5):
    import subprocess
    import sys

    gif = tmp_path / "cli.gif"
    r = subprocess.run([sys.executable, "-m", "hmdyn", "animate", str(h5), "-o", str(gif),
                        "--frames", "5", "--dpi", "20", "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with Image.open(gif) as im:
        assert im.n_frames == 5
    r = subprocess.run([sys.executable, "-m", "hmdyn", "animate", str(h5), "-o", str(gif),
                        "--frames", "1"], capture_output=True, text=True)
    assert r.returncode == 2 and "frames" in r.stderr and "Traceback" not in r.stderr


def _stage(h5, frames=150, size=(6.0, 4.5), dpi=80):
    d = anim._load(h5)
    return d, anim._Stage(d, anim._frame_data(d, frames, True), *size, dpi, True, True)


@pytest.mark.parametrize("frames", [12, 150])
def test_the_tip_trail_stays_inside_the_frame_through_the_snap(h5, frames):
    """Every stored tip sample (the trail draws the samples between frames, dense through the
    snap, where the tip swings past what any frame shows) lies inside the beam's axes. With
    12 frames the box of the frames' shapes alone (before the fix) left the swing out on both
    sides in x: the samples reach -0.428 and 0.997, that box -0.415 and 0.867."""
    d, st = _stage(h5, frames=frames)
    ax = st.fig.axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < d["dx"].min() and d["dx"].max() < x1
    assert y0 < d["dy"].min() and d["dy"].max() < y1


def test_the_inset_runs_the_way_the_static_figure_does(h5, tree):
    """The inset's alpha axis runs as the `branches` figure's: this program turns alpha from
    130 down to 120 deg, and both read it left to right (130 on the left)."""
    from hmdyn.results import plots_dynamic

    static_ax = plots_dynamic.plot_tip_vs_field(plots_dynamic.history(tree)).axes[0]
    _, st = _stage(h5, frames=4)
    inset = st.fig.axes[-1]
    assert inset.get_xlabel() == static_ax.get_xlabel() == r"$\alpha$ (deg)"
    assert inset.xaxis_inverted() and static_ax.xaxis_inverted()
    lo, hi = inset.get_xlim()
    assert lo > hi  # inverted: the larger angle (the start, 130 deg) on the left


def test_the_gif_text_is_readable_at_the_default_size(h5):
    """At the default 480 x 360 pixels the frame's text is 11 pixels high (it was 7.8: 7 pt at
    80 dpi), and the tick labels of the inset at least 9."""
    d, st = _stage(h5, frames=4)
    st.draw(1)
    renderer = st.canvas.get_renderer()
    info_px = st.info.get_fontsize() * 80 / 72
    assert info_px == pytest.approx(11.0)
    lines = st.info.get_text().count("\n") + 1
    assert st.info.get_window_extent(renderer).height / lines >= 11.0
    ticks = st.fig.axes[-1].get_xticklabels()
    assert min(t.get_fontsize() for t in ticks) * 80 / 72 >= 9.0


def test_animate_writes_next_to_its_result_by_default(h5, tmp_path, monkeypatch):
    """`hmdyn animate out/x.h5` writes out/x.gif (beside the file, as `hmdyn run` writes a
    run's GIF), not beam.gif in the current folder."""
    import shutil

    from hmdyn.cli import main

    res = tmp_path / "res"
    res.mkdir()
    shutil.copy(h5, res / "x.h5")
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    assert main(["animate", str(res / "x.h5"), "--frames", "3", "--dpi", "20", "-q"]) == 0
    assert (res / "x.gif").is_file() and list(cwd.iterdir()) == []
