"""Events of a dynamic run, as pure functions of its result: the transitions (snaps) and their
onset and peak on the solver's own steps, the snap windows, the settling time, and the accuracy
measure of a run against another (:func:`accuracy_parts`), which both the run's a-posteriori
estimate (:mod:`hmdyn.analyses.dynamic_run`) and the work-precision study
(:mod:`hmdyn.analyses.workprecision`) use.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SNAP_FRACTION", "SETTLE_TOL", "WINDOW_BEFORE", "WINDOW_FRACTION", "running_max",
           "detect_snaps", "motion", "step_motion", "locate_snaps", "snap_windows", "crossing",
           "settle_time", "accuracy_parts"]

#: a transition is where the kinetic energy envelope exceeds this fraction of its peak
SNAP_FRACTION = 1e-3

#: the beam has settled when theta_L stays this close (rad) to the final static equilibrium
SETTLE_TOL = 1e-3

#: snap windows of the error estimate: from this long before a transition to where its
#: kinetic-energy envelope has decayed to WINDOW_FRACTION of its peak (ringing amplitude 1e-6
#: of the snap's) or to ten times its level before the snap, whichever is higher (a moving
#: field keeps a quasi-static motion): inside, the pointwise error is the snap's timing error
#: times the tip speed
WINDOW_BEFORE = 10.0
WINDOW_FRACTION = 1e-12


def running_max(x, tau, width):
    """Running maximum of ``x`` over a centred window ``width`` wide in tau (an envelope that
    bridges the zeros of an oscillation): at each ``tau[i]`` the largest ``x[j]`` with
    ``tau[i] - width/2 <= tau[j] <= tau[i] + width/2`` (tau sorted).

    Vectorised over a sparse table of maxima over runs of 2^k samples: each window is the
    union of two such runs (the 7501 outputs of the main job in a few ms, against 50 ms for
    a loop in Python); the maxima are exact, so the envelope is the same to the last bit."""
    x, tau = np.asarray(x), np.asarray(tau)
    n = len(x)
    if n == 0:
        return np.empty_like(x)
    j0 = np.searchsorted(tau, tau - width / 2, side="left")
    j1 = np.maximum(np.searchsorted(tau, tau + width / 2, side="right") - 1, np.arange(n))
    length = j1 - j0 + 1
    level = np.floor(np.log2(length)).astype(int)
    level = np.where(2 ** (level + 1) <= length, level + 1, level)  # log2 round-off
    level = np.where(2 ** level > length, level - 1, level)
    out = np.empty_like(x)
    table = x.copy()  # table[i] = max(x[i : i + 2^k]) at level k
    for k in range(int(level.max()) + 1):
        sel = level == k
        if sel.any():
            out[sel] = np.maximum(table[j0[sel]], table[j1[sel] - 2 ** k + 1])
        if 2 ** (k + 1) <= n:
            table = np.maximum(table[: n - 2 ** (k + 1) + 1], table[2 ** k : n - 2 ** k + 1])
    return out


def detect_snaps(tau, kinetic, *, fraction: float = SNAP_FRACTION, window: float = 10.0):
    """Transitions in a run: intervals where the kinetic-energy envelope exceeds ``fraction``
    of its peak. Returns ``[(i_start, i_peak, i_end), ...]`` output indices.

    The envelope (running maximum over ``window`` tau, a few periods of the first mode) bridges
    the zeros of T during ringing, so one snap and its ringdown are one interval.
    """
    tau, T = np.asarray(tau), np.asarray(kinetic)
    if T.size < 3 or not np.isfinite(T).all() or T.max() <= 0:
        return []
    env = running_max(T, tau, window)
    on = env > fraction * T.max()
    out, i = [], 0
    while i < len(on):
        if on[i]:
            j = i
            while j + 1 < len(on) and on[j + 1]:
                j += 1
            # the beam leaves its branch where T itself first crosses the threshold
            k0 = i + int(np.argmax(T[i : j + 1] > fraction * T.max()))
            out.append((k0, k0 + int(np.argmax(T[k0 : j + 1])), j))
            i = j + 1
        else:
            i += 1
    return out


def motion(res):
    """The kinetic energy, or for the overdamped flow (no inertia) the mean square rate."""
    # the overdamped flow carries no kinetic energy: its motion is measured by the rate
    return (res.kinetic if res.inertia != "none"
            else 0.5 * np.mean(np.asarray(res.theta_tau) ** 2, axis=1))


def step_motion(model, prog, res) -> tuple[np.ndarray, np.ndarray]:
    """``(tau, motion)`` at the solver's own steps (:func:`motion` there; a breakpoint, which
    ends one piece and starts the next, appears once)."""
    from .integrate import sample

    ts = np.unique(res.steps.tau)
    return ts, motion(_Sampled(sample(model, prog, res, ts), res.inertia))


class _Sampled:
    """A sampled history with the attributes :func:`motion` reads, each read from the
    histories (:mod:`hmdyn.dynamics.histories`) when asked for: copying them all computed the
    tip, the energies and the rate at every sample where the motion needs one of them."""

    def __init__(self, d, inertia: str):
        self._d = d
        self.inertia = inertia

    def __getattr__(self, key):
        try:
            return self._d[key]
        except KeyError:
            raise AttributeError(key) from None


def _motion_at(model, prog, res, t: float) -> float:
    from .integrate import sample

    return float(motion(_Sampled(sample(model, prog, res, [t]), res.inertia))[0])


def locate_snaps(model, prog, res, *, fraction: float = SNAP_FRACTION) -> list[dict]:
    """The transitions of a run (:func:`detect_snaps`) and their onset and peak, all from the
    solver's own steps.

    The motion (kinetic energy, or the mean square rate without inertia) is evaluated at every
    step and grouped by :func:`detect_snaps` there; the peak of a group is its largest motion,
    refined on the step-local Hermite interpolant (hmdyn.dynamics.dense) between the neighbouring
    steps; the onset is where the motion last rises through ``fraction`` of the run's largest
    peak before that peak, a root of the interpolant (Brent). None of it depends on
    ``output.every``. Returns dicts ``tau, tau_peak, alpha_deg, pstar, motion_peak``,
    ``k``, the output indices at or after the onset, the peak and the group's end, and
    ``rising``: the motion still grows at the run's last step (the run ends mid-transition, so
    its peak and onset are unknown; the onset's level comes from the other transitions' peaks).
    """
    from scipy.optimize import brentq, minimize_scalar

    if res.steps is None:
        return []
    ts, m = step_motion(model, prog, res)
    groups = detect_snaps(ts, m, fraction=fraction)
    if not groups:
        return []
    peaks = []
    for _, j, _ in groups:
        a, b = ts[max(j - 1, 0)], ts[min(j + 1, len(ts) - 1)]
        opt = minimize_scalar(lambda t: -_motion_at(model, prog, res, t), bounds=(a, b),
                              method="bounded", options={"xatol": 1e-10 * max(1.0, b)})
        tp, mp = (float(opt.x), -float(opt.fun)) if -opt.fun > m[j] else (float(ts[j]), m[j])
        peaks.append((tp, mp))
    rising = [j == len(ts) - 1 for _, j, _ in groups]
    # a transition cut off by the run's end has not reached its peak: it sets no level
    done = [p[1] for p, r in zip(peaks, rising, strict=True) if not r]
    level = fraction * max(done or [p[1] for p in peaks])

    def rise(t):
        return _motion_at(model, prog, res, t) - level

    out = []
    last = len(res.tau) - 1
    for (_, j, i1), (tp, mp), up in zip(groups, peaks, rising, strict=True):
        below = np.nonzero(m[: j + 1] < level)[0]
        if below.size == 0:  # the run starts in motion: the onset is its start
            t_on = float(ts[0])
        else:
            i = int(below[-1])
            if rise(ts[i]) < 0 <= rise(ts[i + 1]):
                t_on = float(brentq(rise, ts[i], ts[i + 1], xtol=1e-12 * max(1.0, ts[i + 1]),
                                    rtol=1e-14))
            else:  # the two pieces meeting at a breakpoint disagree by round-off there
                t_on = float(ts[i + 1])
        k = tuple(min(int(np.searchsorted(res.tau, t)), last) for t in (t_on, tp, ts[i1]))
        out.append({"tau": t_on, "alpha_deg": float(prog.alpha_deg(t_on)),
                    "pstar": float(prog.pstar(t_on)), "tau_peak": tp, "motion_peak": mp,
                    "k": k, "rising": up})
    return out


def snap_windows(res, snaps) -> list[tuple[float, float]]:
    """``[(tau_start, tau_end), ...]`` around the given transitions of a run, ring-down included.

    ``snaps`` are the run's transitions between branches (``Simulation.snaps``, dicts with
    ``tau`` where the beam leaves its branch and ``tau_peak`` of its motion); a quasi-static
    drift or a disturbance that dies out on its own branch is no snap and gets no window.
    """
    T = motion(res)
    tau = np.asarray(res.tau)
    env = running_max(T, tau, 10.0)
    out = []
    for sn in snaps:
        k0 = int(np.searchsorted(tau, sn["tau"]))
        kp = min(int(np.searchsorted(tau, sn["tau_peak"])), len(tau) - 1)
        before = T[int(np.searchsorted(tau, tau[k0] - WINDOW_BEFORE))]
        quiet = max(WINDOW_FRACTION * T[kp], 10.0 * before)
        after = np.nonzero(env[kp:] < quiet)[0]
        k1 = kp + int(after[0]) if after.size else len(tau) - 1
        out.append((float(tau[k0]) - WINDOW_BEFORE, float(tau[k1])))
    return out


def crossing(tau, x, v, level: float, t0: float, t1: float) -> float:
    """First time in ``[t0, t1]`` where x(tau) crosses ``level`` (cubic Hermite interpolant of
    x and its rate v between outputs); nan when it does not."""
    from scipy.interpolate import CubicHermiteSpline

    tau, x, v = (np.asarray(a, dtype=float) for a in (tau, x, v))
    sel = np.nonzero((tau >= t0) & (tau <= t1))[0]
    s = np.sign(x[sel] - level)
    hit = np.nonzero(s[:-1] * s[1:] < 0)[0]
    if hit.size == 0:
        return float("nan")
    i = int(sel[hit[0]])
    spl = CubicHermiteSpline(tau[i:i + 2], x[i:i + 2] - level, v[i:i + 2])
    roots = spl.roots(extrapolate=False)
    roots = roots[np.isfinite(roots)]
    if roots.size:
        return float(roots[0])
    return float(tau[i] - (x[i] - level) * (tau[i + 1] - tau[i]) / (x[i + 1] - x[i]))


def settle_time(model, prog, res, final: dict, track) -> dict | None:
    """From when on theta_L stays within SETTLE_TOL of the branch it ends on: the last step
    where it is farther, then the root of the solver's interpolant after it (Brent).

    ``final``: the settled equilibrium (its ``theta_L``); ``track``: that branch followed along
    the program (attributes ``tau``, ``theta_L``) or None. ``{"tau": ...}``, or None when the
    run never settles."""
    from scipy.optimize import brentq

    from .integrate import sample

    ts = np.unique(res.steps.tau)

    def ref(t):
        r = np.full(np.shape(t), final["theta_L"])
        if track is not None:
            inside = (t >= track.tau.min()) & (t <= track.tau.max())
            r[inside] = np.interp(t[inside], track.tau, track.theta_L)
        return r

    def gap(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.abs(sample(model, prog, res, t)["theta_L"] - ref(t)) - SETTLE_TOL

    off = np.nonzero(gap(ts) >= 0)[0]
    if off.size == 0:
        return {"tau": float(ts[0])}
    i = int(off[-1])
    if i == ts.size - 1:
        return None
    t = brentq(lambda x: float(gap(x)[0]), ts[i], ts[i + 1], xtol=1e-12 * max(1.0, ts[i + 1]))
    return {"tau": float(t)}


def snap_error(res, res2, window, snap, d_inside) -> tuple[str, float]:
    """How differently runs ``res`` and ``res2`` (same output times) take one snap:
    ``(measure, error)``.

    Under a turning field (alpha changes between the output before the snap's onset
    ``snap["tau"]`` and the window's end) the measure is ``"alpha"``: the difference in alpha
    (rad) at which theta_L crosses halfway between its levels in ``res`` before and after
    the snap, from the cubic Hermite interpolant (:func:`crossing`), inf when one of the runs
    does not cross inside the window. Under a constant alpha no angle measures the snap, and
    the pointwise difference inside the window (``d_inside``) stands in (``"pointwise"``, the
    conservative choice).
    """
    t0, t1 = window
    k0 = max(int(np.searchsorted(res.tau, snap["tau"])) - 1, 0)
    k1 = max(int(np.searchsorted(res.tau, t1)) - 1, k0)
    if not abs(float(np.ptp(res.alpha_deg[k0:k1 + 1]))) > 0:
        return "pointwise", float(d_inside.max())
    level = 0.5 * (res.theta_L[k0] + res.theta_L[k1])
    c1 = crossing(res.tau, res.theta_L, res.theta_tau[:, -1], level, t0, t1)
    c2 = crossing(res2.tau, res2.theta_L, res2.theta_tau[:, -1], level, t0, t1)
    if not (np.isfinite(c1) and np.isfinite(c2)):  # one run did not snap within the window
        return "alpha", float("inf")
    da = np.interp(c1, res.tau, res.alpha_deg) - np.interp(c2, res2.tau, res2.alpha_deg)
    return "alpha", abs(float(np.radians(da)))


def accuracy_parts(res, res2, snaps, windows=None) -> dict:
    """The accuracy measure of run ``res`` against ``res2`` (same output times), all of the
    tip angle theta_L in rad, around the transitions ``snaps`` (dicts with ``tau`` and
    ``tau_peak``), in the snap windows ``windows`` (by default :func:`snap_windows` of
    ``res`` around them; the work-precision study gives its reference's):

    ``d``
        ``|theta_L - theta_L2|`` at every output;
    ``off``
        the outputs outside every snap window (bool array);
    ``smooth``
        the largest ``d`` there (0 when every output is inside one);
    ``snap``
        the largest :func:`snap_error` over the snaps (0 without a snap);
    ``measures``
        the set of :func:`snap_error` measures used;
    ``final``
        ``d`` at the last output;
    ``windows``
        the snap windows.

    ``max(smooth, snap, final)`` is what ``numerics.accuracy`` targets: the run's
    a-posteriori estimate compares a run with its rerun at tolerances ten times tighter, the
    work-precision study a run with a converged reference (around the reference's snaps).
    """
    d = np.abs(res.theta_L - res2.theta_L)
    wins = snap_windows(res, snaps) if windows is None else windows
    off = np.ones(d.shape, bool)
    e_snap, measures = 0.0, set()
    for win, sn in zip(wins, snaps, strict=True):
        inside = (res.tau >= win[0]) & (res.tau <= win[1])
        off &= ~inside
        measure, e = snap_error(res, res2, win, sn, d[inside])
        measures.add(measure)
        e_snap = max(e_snap, e)  # inf (one run did not snap in the window) stays inf
    return {"d": d, "off": off, "smooth": float(d[off].max()) if off.any() else 0.0,
            "snap": e_snap, "measures": measures, "final": float(d[-1]), "windows": wins}
