"""Animated GIF of a dynamic result: the deforming cantilever, the field and the branch diagram
(and, for a programmed magnetization, its direction along the beam)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

# the frames are drawn on their own Agg canvas, off-screen: no pyplot, no global backend
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrowPatch, Rectangle
from PIL import Image

from ..model.cheb import BeamGrid
from . import io
from .beamart import arrows_of, color
from .plots_dynamic import history, runs_down, swept

__all__ = ["animate", "frame_times"]

_N_DRAW = 100  # points along the drawn centerline: smooth at GIF resolution
_TRAIL = 30  # frames of tip history kept in the trail
_WARP_FLOOR = 0.25  # share of the mean motion rate added everywhere so holds still advance
_WARP_CAP = 12.0  # largest motion rate counted, in units of the mean rate


def frame_times(tau, theta_L, dx=None, dy=None, *, frames: int = 150, warp: bool = True):
    """Times of the animation frames, uniform in tau or concentrated where the beam moves.

    Parameters
    ----------
    tau : array_like, shape (n_t,)
        Output times, ascending.
    theta_L, dx, dy : array_like, shape (n_t,)
        Tip rotation and tip displacements; ``dx``, ``dy`` are optional.
    frames : int
        Number of frames (>= 2).
    warp : bool
        If True, the frames are equally spaced in the progress measure
        ``s(tau) = int (a + |theta_L'| + |tip velocity|) dtau`` with ``a`` a quarter of the mean
        rate and the rate clipped at 12 times its mean, so a fast snap gets many frames
        (slow motion) and a slow ramp few (fast forward).

    Returns
    -------
    ndarray, shape (frames,)
        Frame times in ``[tau[0], tau[-1]]``, non-decreasing.
    """
    tau = np.asarray(tau, dtype=float)
    uniform = np.linspace(tau[0], tau[-1], frames)
    if not warp or tau.size < 3 or tau[-1] <= tau[0]:
        return uniform
    rate = np.abs(np.gradient(np.asarray(theta_L, dtype=float), tau))
    if dx is not None and dy is not None:
        rate = rate + np.hypot(np.gradient(np.asarray(dx, float), tau),
                               np.gradient(np.asarray(dy, float), tau))
    mean = np.trapezoid(rate, tau) / (tau[-1] - tau[0])
    if not np.isfinite(mean) or mean <= 0.0:
        return uniform  # nothing moves: warping would be meaningless
    # Clip the peaks: beyond ~_WARP_CAP x the mean the frames would outrun the output spacing
    # (interpolated, duplicate-looking frames) and starve the ringing that follows a snap.
    rate = _WARP_FLOOR + np.minimum(rate / mean, _WARP_CAP)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(tau))])
    return np.interp(np.linspace(0.0, s[-1], frames), s, tau)


def _check_options(frames, fps, size, dpi):
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 2:
        raise ValueError(f"frames must be an integer >= 2, got {frames!r}")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not np.isfinite(fps) \
            or fps <= 0:
        raise ValueError(f"fps must be a positive number (frames per second), got {fps!r}")
    if isinstance(dpi, bool) or not isinstance(dpi, (int, float)) or not np.isfinite(dpi) \
            or dpi <= 0:
        raise ValueError(f"dpi must be a positive number, got {dpi!r}")
    try:
        w, h = (float(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height) in inches, got {size!r}") from None
    if not (np.isfinite(w) and np.isfinite(h) and w > 0 and h > 0):
        raise ValueError(f"size must be two positive numbers (width, height) in inches, "
                         f"got {size!r}")
    if round(w * dpi) < 16 or round(h * dpi) < 16:
        raise ValueError(f"size * dpi must be at least 16 pixels each way, got "
                         f"{w * dpi:g} x {h * dpi:g}")
    return w, h


def _load(path: Path) -> dict:
    # held to the layout it claims (a static result is named as such below); then the snap
    # windows' dense samples on the time axis
    tree = io.read_tree(path, layout=True)
    if tree["@attrs"].get("analysis") == "dynamics":
        tree = history(tree)
    attrs = tree.get("@attrs", {})
    analysis = attrs.get("analysis")
    if analysis != "dynamics" or "state" not in tree or "theta" not in tree["state"]:
        if analysis in ("branches", "family", "fold_locus"):
            raise io.ResultFileError(
                f"{path}: a static result (analysis '{analysis}') has no time history to "
                f"animate; run an 'analysis: dynamics' scenario")
        raise io.ResultFileError(
            f"{path}: not a dynamic result (analysis {analysis!r}, no /state/theta) so it has "
            f"no time history to animate; run an 'analysis: dynamics' scenario")
    try:
        d = {
            "zeta": np.asarray(tree["grid"]["zeta"], float),
            "tau": np.asarray(tree["time"]["tau"], float),
            "alpha": np.asarray(tree["field"]["alpha_deg"], float),
            "pstar": np.asarray(tree["field"]["pstar"], float),
            "theta": np.asarray(tree["state"]["theta"], float),
            "theta_tau": (np.asarray(tree["state"]["theta_tau"], float)
                          if "theta_tau" in tree["state"] else None),
            "theta_L": np.asarray(tree["tip"]["theta_L"], float),
            "dx": np.asarray(tree["tip"]["dx"], float),
            "dy": np.asarray(tree["tip"]["dy"], float),
            "S": float(attrs["S"]),
            "extensible": bool(attrs.get("extensible", True)),
            "name": str(attrs.get("name", path.stem)),
            "static": tree.get("static", {}),
            "arrows": arrows_of(tree),
            "mag": io.read_magnetization(tree),
        }
    except KeyError as exc:
        raise io.ResultFileError(f"{path}: dynamic result lacks {exc}") from None
    if d["theta_tau"] is not None and d["theta_tau"].shape != d["theta"].shape:
        d["theta_tau"] = None
    if d["tau"].size < 2 or d["theta"].shape != (d["tau"].size, d["zeta"].size):
        raise io.ResultFileError(f"{path}: the time history has fewer than 2 outputs or "
                                 f"/state/theta does not match /time/tau and /grid/zeta")
    try:
        d["grid"] = BeamGrid.from_zeta(d["zeta"])
    except ValueError as exc:
        raise io.ResultFileError(f"{path}: /grid/zeta: {exc}") from None
    return d


def _shapes(d: dict, idx_lo, idx_hi, wt):
    """Centerlines ``(frames, _N_DRAW)`` at the frame times, by linear interpolation in time,
    and the nodal ``(theta, x, y)`` of each frame."""
    th0, th1 = d["theta"][idx_lo], d["theta"][idx_hi]
    t = wt[:, None]
    if d["theta_tau"] is not None:
        # Cubic Hermite with the stored rates: a snap spans only a few outputs, and linear
        # interpolation between them would cut corners off the tip path.
        h = (d["tau"][idx_hi] - d["tau"][idx_lo])[:, None]
        v0, v1 = d["theta_tau"][idx_lo] * h, d["theta_tau"][idx_hi] * h
        theta = ((2 * t**3 - 3 * t**2 + 1) * th0 + (t**3 - 2 * t**2 + t) * v0
                 + (-2 * t**3 + 3 * t**2) * th1 + (t**3 - t**2) * v1)
    else:
        theta = th0 * (1 - t) + th1 * t
    alpha = np.radians(d["alpha_f"])[:, None]
    P = (d["S"] * d["pstar_f"] / 3.0)[:, None]
    kappa = 1.0 / d["S"] if d["extensible"] else 0.0
    # Integrate spectrally at the nodes (exact for the discrete model), then interpolate the
    # nodal x, y: interpolating theta first and integrating would be no more accurate. The
    # stretch is Eq. 18a (with a programmed magnetization's m cos phi at the nodes).
    grid = d["grid"]
    mc = 1.0 if d["mag"].uniform else d["mag"].nodal(grid)[0]
    stretch = 1.0 + P * kappa * mc * np.cos(alpha - theta)
    x = (stretch * np.cos(theta)) @ grid.J0.T
    y = (stretch * np.sin(theta)) @ grid.J0.T
    z = np.linspace(0.0, 1.0, _N_DRAW)
    return grid.interp(x, z), grid.interp(y, z), (theta, x, y)


#: height (pixels) of the GIF's text in a frame of the default size (480 x 360); smaller
#: frames shrink it with the square root of their size, down to 60 % of it
TEXT_PX = 11.0


def font_points(w: float, h: float, dpi: float) -> float:
    """The font size (points) of a frame of ``w`` x ``h`` inches at ``dpi``: :data:`TEXT_PX`
    pixels at the default 480 x 360 (a GIF is seen at its pixel size, so its text is sized
    in pixels, not in points)."""
    scale = min(w * dpi / 480.0, h * dpi / 360.0)
    return TEXT_PX * max(scale, 0.36) ** 0.5 * 72.0 / dpi


def _limits(x, y):
    # Cover every frame plus the clamp; a common square-ish box keeps the true aspect ratio fixed.
    pad = 0.08
    xlo, xhi = min(x.min(), -0.1) - pad, max(x.max(), 0.1) + pad
    ylo, yhi = min(y.min(), -0.1) - pad, max(y.max(), 0.1) + pad
    return (xlo, xhi), (ylo, yhi)


def animate(h5_path, out_gif, *, frames: int = 150, fps: float = 20,
            size: tuple[float, float] = (6.0, 4.5), dpi: float = 80, inset: bool = True,
            warp: bool = True, progress: Callable[[int, int], None] | None = None) -> Path:
    """Write an animated GIF of a dynamic result file.

    Parameters
    ----------
    h5_path : str or Path
        A result of an ``analysis: dynamics`` scenario.
    out_gif : str or Path
        The GIF to write (atomically: a temporary file in the same folder, renamed at the end).
    frames : int
        Number of frames, at least 2.
    fps : float
        Playback rate in frames per second (> 0); GIF delays are rounded to 10 ms.
    size : (float, float)
        Figure width and height in inches; the GIF is ``round(w*dpi) x round(h*dpi)`` pixels.
    dpi : float
        Pixels per inch (> 0).
    inset : bool
        Draw theta_L against the swept field parameter with the static branches of the file.
    warp : bool
        Space the frames by motion, not time (see :func:`frame_times`), so a snap plays in slow
        motion; the frames then show the local playback speed relative to uniform playback.
    progress : callable, optional
        ``progress(i, n)`` after frame ``i`` of ``n`` (1-based) has been rendered.

    Returns
    -------
    Path
        ``out_gif``.

    Raises
    ------
    hmdyn.results.io.ResultFileError
        The file is missing, unreadable or not a dynamic result.
    ValueError
        A bad option (the message names it and the allowed values).
    """
    w, h = _check_options(frames, fps, size, dpi)
    frames = int(frames)
    out = Path(out_gif)
    d = _load(Path(h5_path))
    f = _frame_data(d, frames, warp)
    stage = _Stage(d, f, w, h, dpi, inset, warp)
    images = stage.render(frames, progress)
    with io.atomic_path(out) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(10, round(1000.0 / fps)), loop=0, optimize=True,
                       disposal=1)
    return out


def _frame_data(d: dict, frames: int, warp: bool) -> dict:
    """Everything each frame shows, interpolated to the frame times."""
    tau = d["tau"]
    tf = frame_times(tau, d["theta_L"], d["dx"], d["dy"], frames=frames, warp=warp)
    hi = np.clip(np.searchsorted(tau, tf, side="right"), 1, tau.size - 1)
    lo = hi - 1
    wt = np.clip((tf - tau[lo]) / np.where(tau[hi] > tau[lo], tau[hi] - tau[lo], 1.0), 0, 1)
    d["alpha_f"] = np.interp(tf, tau, d["alpha"])
    d["pstar_f"] = np.interp(tf, tau, d["pstar"])
    xs, ys, nodal = _shapes(d, lo, hi, wt)
    # Playback speed relative to uniform frames: local dtau per frame over the mean one.
    dtau_mean = (tau[-1] - tau[0]) / (frames - 1)
    speed = np.gradient(tf) / dtau_mean if dtau_mean > 0 else np.ones(frames)
    return {"tf": tf, "xs": xs, "ys": ys, "nodal": nodal,
            "thL_f": np.interp(tf, tau, d["theta_L"]),
            "speed": speed, "k_tip": np.searchsorted(tau, tf, side="right")}


class _Stage:
    """The figure of the animation: the beam, the field indicator and the inset, drawn once;
    :meth:`render` then repaints only what moves, frame by frame."""

    def __init__(self, d: dict, f: dict, w: float, h: float, dpi: float, inset: bool,
                 warp: bool):
        self.d, self.f, self.inset, self.warp = d, f, inset, warp
        self.fig = Figure(figsize=(w, h), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.fs = font_points(w, h, dpi)
        self.right = 0.62 if inset else 0.74
        self._beam_axes()
        self._field_axes()
        if inset:
            self._inset_axes()
        self.moving = [self.trail, self.beam, self.tipdot, self.info, self.warp_txt,
                       self.arrow] + ([self.done, self.cur] if inset else [])
        if self.mag_arrows is not None:
            self.moving.append(self.mag_arrows)
        for art in self.moving:
            art.set_animated(True)  # left out of canvas.draw(): drawn per frame over the rest
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    def _beam_axes(self):
        fs, f = self.fs, self.f
        ax = self.fig.add_axes((0.02, 0.02, self.right - 0.04, 0.96))
        ax.set_aspect("equal", adjustable="box")
        # every frame's beam and every stored tip sample: the trail follows the samples
        # between frames, and through a snap the tip swings past where any frame shows it
        xlim, ylim = _limits(np.concatenate([f["xs"].ravel(), self.d["dx"]]),
                             np.concatenate([f["ys"].ravel(), self.d["dy"]]))
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.axhline(0, color="0.85", lw=0.6, zorder=0)
        # Clamp: a hatched wall behind the origin with a thick face at x = 0.
        ax.add_patch(Rectangle((-0.06, -0.12), 0.06, 0.24, facecolor="0.9", edgecolor="0.3",
                               hatch="///", lw=0.5, zorder=2))
        ax.plot([0, 0], [-0.12, 0.12], color="k", lw=3, solid_capstyle="butt", zorder=3)
        self.trail = LineCollection([], linewidths=1.2, zorder=4)
        ax.add_collection(self.trail)
        (self.beam,) = ax.plot([], [], color="tab:blue", lw=3, solid_capstyle="round", zorder=5)
        (self.tipdot,) = ax.plot([], [], "o", color="tab:red", ms=4, zorder=6)
        self.mag_arrows = None
        if self.d["arrows"] is not None:  # the magnetization's direction along the beam
            X, Y, U, V = self.d["arrows"].at(*(v[0] for v in f["nodal"]))
            self.mag_arrows = ax.quiver(X, Y, U, V, color="tab:orange", angles="xy",
                                        scale_units="xy", scale=1.0, width=0.006, zorder=6)
        self.info = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", ha="left",
                            fontsize=fs, family="monospace", zorder=7)
        # top right, clear of the tip trail (which sweeps the lower part through the snap)
        self.warp_txt = ax.text(0.98, 0.98, "", transform=ax.transAxes, va="top", ha="right",
                                fontsize=fs, color="tab:purple", zorder=7)

    def _field_axes(self):
        # Field indicator: its own small square axes in the top-right corner, so it never
        # hides the beam; the arrow points along alpha with length proportional to P* / max P*.
        fs, right = self.fs, self.right
        fax = self.fig.add_axes((right + 0.02, 0.64, 0.96 - right - 0.02, 0.30))
        fax.set_aspect("equal", adjustable="box")
        fax.set_xlim(-1.15, 1.15)
        fax.set_ylim(-1.15, 1.15)
        fax.axis("off")
        fax.add_patch(Circle((0, 0), 1.0, fill=False, ls=":", lw=0.6, color="0.6"))
        fax.set_title("field", fontsize=fs)
        self.arrow = FancyArrowPatch((0, 0), (1, 0), arrowstyle="-|>",
                                     mutation_scale=10 * fs / 7, lw=1.5, color="tab:green")
        fax.add_patch(self.arrow)
        self.pmax = float(np.max(np.abs(self.d["pstar"]))) or 1.0

    def _inset_axes(self):
        d, fs, right = self.d, self.fs, self.right
        iax = self.fig.add_axes((right + 0.09, 0.12, 0.96 - right - 0.09, 0.40))
        # the swept quantity by the rule of the static figure (plots_dynamic.swept)
        key = swept({"alpha_deg": d["alpha"], "pstar": d["pstar"]})
        label = r"$\alpha$ (deg)" if key == "alpha_deg" else "P*"
        self.hist_x = d["alpha"] if key == "alpha_deg" else d["pstar"]
        for name, br in d["static"].items():
            if name == "@attrs" or not isinstance(br, dict) or key not in br:
                continue
            (ln,) = iax.plot(br[key], br["theta_L"], "--", lw=0.9, label=name,
                             color=color(name, None))
            fold = br.get("@attrs", {}).get(f"fold_{key}")
            if fold is not None and "fold_theta_L" in br.get("@attrs", {}):
                iax.plot(fold, br["@attrs"]["fold_theta_L"], "x", color=ln.get_color(), ms=4)
        iax.plot(self.hist_x, d["theta_L"], color="0.75", lw=0.8)
        (self.done,) = iax.plot([], [], color="k", lw=1.0)
        (self.cur,) = iax.plot([], [], "o", color="tab:red", ms=4)
        if runs_down(self.hist_x):  # as the static figure: the program read left to right
            iax.invert_xaxis()
        iax.set_xlabel(label, fontsize=fs, labelpad=1)
        iax.set_ylabel(r"$\theta_L$", fontsize=fs, labelpad=1)
        iax.tick_params(labelsize=fs - 1, length=2, pad=1)
        if iax.get_legend_handles_labels()[0]:
            iax.legend(fontsize=fs - 1.5, frameon=False, handlelength=1.5, loc="best")
        self.cur_x = np.interp(self.f["tf"], d["tau"], self.hist_x)

    def _trail_at(self, i: int):
        """The tip trail of frame ``i`` through the stored samples between the frames (dense
        through a snap: a smooth curve, not a polygon of frame-to-frame chords)."""
        d, f = self.d, self.f
        tf, tipx, tipy = f["tf"], f["xs"][:, -1], f["ys"][:, -1]
        j0 = max(0, i - _TRAIL)
        k = np.arange(f["k_tip"][j0], f["k_tip"][i])
        px = np.concatenate([[tipx[j0]], d["dx"][k], [tipx[i]]])
        py = np.concatenate([[tipy[j0]], d["dy"][k], [tipy[i]]])
        pt = np.concatenate([[tf[j0]], d["tau"][k], [tf[i]]])
        pts = np.column_stack([px, py])
        segs = np.stack([pts[:-1], pts[1:]], axis=1) if len(pts) > 1 else np.empty((0, 2, 2))
        self.trail.set_segments(segs)
        age = (tf[i] - 0.5 * (pt[:-1] + pt[1:])) / max(tf[i] - tf[j0], 1e-300)
        fade = np.linspace(0.05, 1.0, _TRAIL)
        self.trail.set_color([(0.84, 0.15, 0.16, a)
                              for a in np.interp(1.0 - age, np.linspace(0, 1, _TRAIL), fade)])

    def draw(self, i: int) -> Image.Image:
        """Frame ``i`` as an RGB image."""
        d, f = self.d, self.f
        tf = f["tf"]
        self.beam.set_data(f["xs"][i], f["ys"][i])
        if self.mag_arrows is not None:
            X, Y, U, V = self.d["arrows"].at(*(v[i] for v in f["nodal"]))
            self.mag_arrows.set_offsets(np.column_stack([X, Y]))
            self.mag_arrows.set_UVC(U, V)
        self.tipdot.set_data([f["xs"][i, -1]], [f["ys"][i, -1]])
        self._trail_at(i)
        a = np.radians(d["alpha_f"][i])
        r = d["pstar_f"][i] / self.pmax
        u = 0.5 * r * np.array([np.cos(a), np.sin(a)])  # centred on the indicator's origin
        self.arrow.set_positions(tuple(-u), tuple(u))
        self.arrow.set_visible(r > 1e-12)
        self.info.set_text(f"{d['name']}\ntau   = {tf[i]:7.2f}\nalpha = {d['alpha_f'][i]:7.2f} "
                           f"deg\nP*    = {d['pstar_f'][i]:.4g}")
        if self.warp:
            sp = f["speed"][i]
            self.warp_txt.set_text(f"time warped:\nx{sp:.2g} speed"
                                   + ("\n(slow motion)" if sp < 0.5 else ""))
        if self.inset:
            k = np.searchsorted(d["tau"], tf[i], side="right")
            self.done.set_data(np.append(self.hist_x[:k], self.cur_x[i]),
                               np.append(d["theta_L"][:k], f["thL_f"][i]))
            self.cur.set_data([self.cur_x[i]], [f["thL_f"][i]])
        # Blit: repaint the static background, then only the artists that change.
        self.canvas.restore_region(self.background)
        for art in self.moving:
            self.fig.draw_artist(art)
        return Image.fromarray(np.asarray(self.canvas.buffer_rgba())[..., :3])

    def render(self, frames: int, progress=None) -> list:
        """Every frame, quantised to one palette (from the first: no colour flicker)."""
        images = []
        palette = None
        for i in range(frames):
            rgb = self.draw(i)
            if palette is None:
                palette = rgb.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
            images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
            if progress is not None:
                progress(i + 1, frames)
        return images
