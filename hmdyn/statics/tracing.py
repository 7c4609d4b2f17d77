"""One static branch at a time: the branch through the straight beam at P = 0, and B2 or B3 alone.

:func:`trace_branch` follows B2 or B3 at one angle from where it is born (P = 0, a pitchfork or
the first fold), as the paper's Figs. 4c and 10 need, without the rest of the diagram.
:func:`_rest_branch` is the branch from P = 0 exactly as
:func:`hmdyn.statics.diagram.branch_diagram`
traces it, retraced with finer steps where a step jumps the sharp imperfect pitchfork near
0/180 deg.
"""

from __future__ import annotations

import numpy as np

from ..model.collocation import (
    DEFAULT_N,
    Collocation,
    normalize_alpha_deg,
    pitchfork_pstar,
)
from ..model.physics import Beam, deg_text, pstar_to_P
from .branches import (
    CriticalPoint,
    StaticBranch,
    _correct_on_plane,
    _curve_arrays,
    _fold_point,
    _null_guess_static,
    _system,
    symmetric_field,
)
from .continuation import ContinuationError, Curve, Point, newton, stability, trace
from .folds import critical_points

__all__ = ["trace_branch"]


#: step refinements tried, in turn, where a step of the P = 0 branch jumps (:func:`_rest_branch`)
REST_REFINE = (8, 64)
#: coarse steps' worth of arclength each refined retrace covers before coarse steps resume
_REFINE_SPAN = 4


def _near_symmetric_error(a_deg: float, N: int, *,
                          why: str = "the branch from P = 0 jumped to an unstable one",
                          limit_deg: float = 1e-5) -> ContinuationError:
    """The one-line refusal for an angle too close to 0/180 deg to trace a branch.

    Parameters
    ----------
    a_deg : float
        Field angle in [0, 180] degrees.
    N : int
        Chebyshev degree used.
    why : str
        What went wrong, in a few words.
    limit_deg : float
        Distance from the symmetric angle that is enough (measured at L/h = 20.5, N = 40 with
        a margin; closer angles may still work).
    """
    off = min(abs(a_deg - 180.0), a_deg)
    return ContinuationError(
        f"alpha = {a_deg:.15g} deg is {off:.3g} deg from a symmetric angle: the imperfect "
        f"pitchfork there is too sharp to trace at N = {N} ({why}). Use exactly 0 or 180 deg, "
        f"or an angle at least {limit_deg:g} deg away (enough at L/h = 20.5)")


def _head(c: Curve, k: int) -> Curve:
    """The first ``k`` points of ``c`` with the critical points among them."""
    return Curve(points=c.points[:k], critical=[cp for cp in c.critical if cp["index"] < k],
                 exit="")


def _join(a: Curve, b: Curve) -> Curve:
    """``a`` then ``b``, where ``b`` starts at the last point of ``a`` (kept once)."""
    if not a.points:
        return b
    off = len(a.points) - 1
    crit = a.critical + [dict(cp, index=cp["index"] + off) for cp in b.critical]
    return Curve(points=a.points + b.points[1:], critical=crit, exit=b.exit)


def _rest_branch(sys_: Collocation, a_deg: float, pmax: float, h_max: float, *,
                 max_points: int = 4000, closed_check=None) -> Curve:
    """The branch through the straight beam at P = 0, from P = 0 up to ``pmax``.

    Parameters
    ----------
    sys_ : Collocation
        The system at ``a_deg`` (parameter P).
    a_deg : float
        Field angle in [0, 180] degrees.
    pmax : float
        Upper end of the P window.
    h_max : float
        Largest (coarse) continuation step.
    max_points : int
        Point budget of the whole branch.
    closed_check : callable, optional
        Passed to :func:`hmdyn.statics.continuation.trace`: stop where it returns True.

    Returns
    -------
    Curve
        Off 0/180 deg this is B2, which is stable throughout (module docstring).

    Raises
    ------
    ContinuationError
        When even the finest steps of :data:`REST_REFINE` jump off B2 (an angle too close to a
        symmetric one; the message says how close is too close).

    Notes
    -----
    Near 0/180 deg the imperfect pitchfork is sharp and one step may jump across it onto the
    unstable half of the fold curve: the jump shows as the first unstable point. The points
    before it are kept, the branch is retraced from the last stable one with finer steps for
    :data:`_REFINE_SPAN` coarse steps' worth of arclength, and coarse steps resume (and are
    checked again). Refining only there keeps the point budget for the rest of the window.
    """
    n = sys_.n
    symmetric = symmetric_field(sys_.beam, np.radians(a_deg))

    def run(u, lam, direction, h, budget):  # resumed runs keep the tangent: B2 may fold
        return trace(sys_, u, lam, direction, lam_min=0.0, lam_max=pmax, h0=h / 4, h_max=h,
                     max_points=budget, closed_check=closed_check, generic=not symmetric)

    seg = run(np.zeros(n), 0.0, (np.zeros(n), 1.0), h_max, max_points)
    if symmetric:  # the straight beam itself; its pitchforks are wanted, not avoided
        return seg
    if not sys_.beam.uniform:
        # a programmed magnetization: the branch from rest may fold and lose stability (its
        # folds are events, not jumps); the continuation's own checks retry steps that jump
        return seg
    out = Curve()
    while True:
        k = next((i for i, p in enumerate(seg.points) if p.n_neg > 0), None)
        if k is None:
            out = _join(out, seg)
            return _cut_closed(out, closed_check)
        if k == 0:  # a start that is already unstable is no jump that finer steps can undo
            raise _near_symmetric_error(a_deg, sys_.grid.N)
        out = _join(out, _head(seg, k))
        last = out.points[-1]
        budget = max_points - len(out.points) + 1
        fine = _retrace_finer(run, last, h_max, budget, a_deg, sys_.grid.N)
        out = _join(out, fine)
        budget = max_points - len(out.points) + 1
        if fine.exit != "max_points" or budget < 2:
            return _cut_closed(out, closed_check)
        last = out.points[-1]
        seg = run(last.u, last.lam, (last.t_u, last.t_lam), h_max, budget)



def _cut_closed(c: Curve, closed_check) -> Curve:
    """``c`` cut after its first point (past the start) where ``closed_check`` holds.

    :func:`hmdyn.statics.continuation.trace` checks ``closed_check`` only from a run's 4th point: a
    resumed run may pass the stop condition within its first steps; cut there, so the end
    brackets it. Without ``closed_check``, ``c`` itself.
    """
    if closed_check is None:
        return c
    i = next((i for i, p in enumerate(c.points[1:], 1) if closed_check(p.u, p.lam)), None)
    if i is None or i == len(c.points) - 1:
        return c
    cut = _head(c, i + 1)
    cut.exit = "closed"
    return cut


def _retrace_finer(run, last: Point, h_max: float, budget: int, a_deg: float, N: int) -> Curve:
    """Retrace from the stable point ``last`` with the steps of :data:`REST_REFINE` in turn,
    :data:`_REFINE_SPAN` coarse steps' worth each, until no point is unstable (or refuse).

    ``run(u, lam, direction, h, budget)`` is the continuation run of :func:`_rest_branch`.
    """
    for refine in REST_REFINE:
        fine = run(last.u, last.lam, (last.t_u, last.t_lam), h_max / refine,
                   min(budget, _REFINE_SPAN * refine + 4))
        if all(p.n_neg == 0 for p in fine.points):
            return fine
    raise _near_symmetric_error(a_deg, N)


def trace_branch(beam: Beam, alpha_deg: float, label: str, *, pstar_max: float | None = None,
                 stop_fraction: float = 0.0, N: int = DEFAULT_N, points: int = 120,
                 start: CriticalPoint | None = None) -> StaticBranch:
    """One branch at one angle, from where it is born, without the rest of the diagram.

    B2 starts at the straight beam (P = 0), or at the first pitchfork at 180 deg; B3 starts at
    the first critical point (fold locus) on its lower half. The branch ends at ``pstar_max``
    or, with ``stop_fraction`` f > 0, where theta_L first reaches f times its limit (alpha for
    B2, -2 pi + alpha for B3), the end condition of the paper's Figs. 4c and 10. ``start`` may
    pass the first critical point at this angle when it is already known (e.g. from
    :func:`fold_locus`), on the same N.

    B2 off 180 deg is the branch from P = 0 exactly as :func:`branch_diagram` traces it (shared
    :func:`_rest_branch`): stable throughout, retraced with finer steps where a step jumps the
    sharp imperfect pitchfork near 180 deg, or refused. At alpha = 0 it is the straight beam.

    Raises
    ------
    ValueError
        For other labels, when neither end condition is given, for ``stop_fraction`` on B2 at
        alpha = 0 (theta_L stays 0 there), or when the branch does not exist or does not reach
        the stop condition.
    ContinuationError
        At an angle so close to 180 deg that the branch cannot be traced: B3 closer than
        about 1e-8 deg at L/h = 20.5, N = 40, where its fold locus is lost (B2, from P = 0,
        is traced to 1e-9 deg; where a step would jump the sharp imperfect pitchfork it is
        retried smaller). The one-line message names the angle, the limit and what to do.
    """
    if label not in ("B2", "B3"):
        raise ValueError(f"trace_branch follows B2 or B3, not {label}")
    if not beam.uniform:
        raise ValueError("trace_branch follows the paper's B2 or B3 of the uniformly "
                         "magnetized beam; a programmed magnetization has its branch_diagram")
    if not (pstar_max or stop_fraction > 0):
        raise ValueError("give pstar_max or stop_fraction > 0")
    a_deg = normalize_alpha_deg(alpha_deg)
    if a_deg > 180.0:
        b = trace_branch(beam, 360.0 - a_deg, label, pstar_max=pstar_max,
                         stop_fraction=stop_fraction, N=N, points=points,
                         start=start.mirrored(360.0 - a_deg) if start else None)
        return b.mirrored(a_deg)
    alpha = np.radians(a_deg)
    cap = pstar_to_P(pstar_max, beam.S) if pstar_max else beam.S / 6.0
    sys_ = _system(beam, N, alpha, cap if pstar_max else 50.0)
    limit = alpha if label == "B2" else alpha - 2.0 * np.pi
    if stop_fraction > 0 and limit == 0.0:
        raise ValueError("B2 at alpha = 0 deg is the straight beam (theta_L = 0 for every P): "
                         "give pstar_max, not stop_fraction")
    target = stop_fraction * limit if stop_fraction > 0 else None
    tipE = sys_.grid.E[-1]

    def reached(u, lam):
        return target is not None and (tipE @ u - target) * np.sign(limit) >= 0

    symmetric = abs(np.sin(alpha)) < 1e-14
    h_max = 3.0 / points
    if label == "B2" and not (symmetric and a_deg > 90.0):
        # the branch from P = 0, as branch_diagram traces it: near 0/180 deg it is retraced
        # where a step jumps the sharp imperfect pitchfork, or refused (ContinuationError)
        pts = _rest_branch(sys_, a_deg, cap, h_max, max_points=5000, closed_check=reached).points
    else:
        pts = _from_first_critical(sys_, a_deg, label, start, cap, h_max, reached)
    if target is not None:
        if not reached(pts[-1].u, pts[-1].lam):
            raise ValueError(f"{label} at alpha={deg_text(a_deg)} deg does not reach theta_L = "
                             f"{target:.4f} rad for P <= {cap:g}")
        pts[-1] = _land_on_tip(sys_, pts[-2], pts[-1], target)
    arr = _curve_arrays(sys_, pts)
    return StaticBranch(label, a_deg, beam.S, beam.extensible, **arr)



def _from_first_critical(sys_: Collocation, a_deg: float, label: str,
                         start: CriticalPoint | None, cap: float, h_max: float,
                         reached) -> list[Point]:
    """B2 (at 180 deg) or B3 from the first critical point at ``a_deg`` up to ``cap`` or
    ``reached``: the points of :func:`trace_branch`, the critical point first."""
    beam, N, n = sys_.beam, sys_.grid.N, sys_.n
    symmetric = abs(np.sin(sys_.alpha)) < 1e-14
    cps = [start] if start is not None else critical_points(beam, a_deg, 1, N=N)
    if not cps and not symmetric and abs(a_deg - 180.0) < 1e-4 and np.isfinite(
            pitchfork_pstar(1, beam)):
        # the fold exists (it tends to the 180 deg pitchfork); its locus, continued from
        # 180 deg, could not be followed this close to the cusp
        raise _near_symmetric_error(a_deg, N, why="the fold locus B3 is born at could not "
                                    "be followed that close", limit_deg=1e-7)
    if not cps:
        raise ValueError(f"{label} does not exist at alpha={deg_text(a_deg)} deg")
    cp = cps[0]
    u_c = sys_.grid.interior(cp.theta)
    cpd = {"u": u_c, "lam": cp.P, "v": _null_guess_static(sys_, u_c, cp.P)}
    sgn = 1.0 if label == "B2" else -1.0
    if symmetric:
        u0, P0 = _correct_on_plane(sys_, sgn * 1e-4 * cpd["v"] * np.sqrt(n), cp.P, cpd["v"])
    else:
        # step off the fold along the side whose tip angle is lower (B3) or higher
        u0, P0 = _correct_on_plane(sys_, u_c + sgn * 1e-3 * cpd["v"] * np.sqrt(n), cp.P,
                                   cpd["v"])
    cur = trace(sys_, u0, P0, (sgn * cpd["v"], 0.0), lam_min=0.0, lam_max=cap,
                h0=h_max / 10, h_max=h_max, max_points=5000, closed_check=reached,
                generic=not symmetric)
    return [_fold_point(sys_, cpd)] + cur.points


def _land_on_tip(sys_: Collocation, a: Point, b: Point, target: float) -> Point:
    """The point between ``a`` and ``b`` where theta_L equals ``target`` (secant on P)."""
    tipE = sys_.grid.E[-1]
    Pa, Pb = a.lam, b.lam
    fa, fb = tipE @ a.u - target, tipE @ b.u - target
    ua, ub = a.u, b.u
    for _ in range(60):
        Pm = Pb - fb * (Pb - Pa) / (fb - fa) if fb != fa else 0.5 * (Pa + Pb)
        w = (Pm - Pa) / (Pb - Pa) if Pb != Pa else 0.5
        um = newton(sys_, ua + w * (ub - ua), Pm)
        fm = tipE @ um - target
        if abs(fm) < 1e-12:
            break
        Pa, fa, ua, Pb, fb, ub = Pb, fb, ub, Pm, fm, um
    me, nn = stability(sys_, um, Pm)
    return Point(um, Pm, b.t_u, b.t_lam, me, nn)


