"""Labelled equilibria at one field, and the equilibrium followed along a field program.

:func:`equilibrium` and :func:`equilibria` read the branches of
:func:`hmdyn.statics.diagram.branch_diagram`
at one P* and polish them by Newton; :func:`track_program` follows one equilibrium along the
piecewise-linear field program to where it folds (the quasi-static prediction of a snap);
:func:`closest_branch` names the equilibrium nearest to a state; :func:`on_track` tells, by two
local Newton solves, whether a state belongs to an equilibrium already followed along the
program (no diagram); a :class:`DiagramCache` keeps the diagrams one run has computed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.cheb import grid_for, grid_of
from ..model.collocation import (
    DEFAULT_N,
    Collocation,
    PathSystem,
    normalize_alpha_deg,
)
from ..model.physics import Beam, deg_text, pstar_to_P
from .branches import (
    StaticBranch,
    _same,
    _system,
)
from .continuation import ContinuationError, newton, parity, stability, trace
from .diagram import branch_diagram

__all__ = ["equilibrium", "equilibria", "ProgramTrack", "track_program", "closest_branch",
           "DiagramCache", "on_track", "label_in", "rest_connected", "name_state"]


class DiagramCache:
    """The branch diagrams one run has computed, by beam, angle, window and N: what a run asks
    twice (the same field labelled again) is computed once. Plain data, so it pickles with the
    run; a run makes its own (no state is shared between runs)."""

    def __init__(self):
        self.diagrams: dict = {}

    def diagram(self, beam: Beam, alpha_deg: float, pstar_max: float, N: int):
        """:func:`branch_diagram` ``(beam, alpha_deg, pstar_max, N=N)``, computed once."""
        key = (beam, float(alpha_deg), float(pstar_max), int(N))
        if key not in self.diagrams:
            self.diagrams[key] = branch_diagram(beam, alpha_deg, pstar_max, N=N)
        return self.diagrams[key]


    def find(self, beam: Beam, alpha_deg: float, pstar: float, N: int):
        """A diagram already computed at this angle and N whose window holds ``pstar``, or
        None."""
        a = normalize_alpha_deg(alpha_deg)
        for (b, a_k, top, n_k), d in self.diagrams.items():
            if b == beam and n_k == N and normalize_alpha_deg(a_k) == a and 0 < pstar <= top:
                return d
        return None


def label_in(diagram, pstar: float, theta_full) -> str | None:
    """The label of the equilibrium ``theta_full`` (all nodes, on the diagram's grid) among the
    branches of ``diagram`` at ``pstar`` (each branch polished there by Newton), or None when
    it is none of them."""
    beam = diagram.beam
    sys_ = _system(beam, diagram.N, np.radians(normalize_alpha_deg(diagram.alpha_deg)), 1.0)
    u = sys_.grid.interior(np.asarray(theta_full, float))
    for lab in diagram.labels():
        b = diagram.branches[lab]
        for k in _brackets(b, pstar):
            try:
                if _same(_polish(sys_, b, k, pstar), u):
                    return lab
            except ContinuationError:
                continue
    return None


def _diagram(cache: DiagramCache | None, beam: Beam, alpha_deg: float, pstar_max: float,
             N: int):
    if cache is None:
        return branch_diagram(beam, alpha_deg, pstar_max, N=N)
    return cache.diagram(beam, alpha_deg, pstar_max, N)


def _brackets(b: StaticBranch, pstar: float) -> np.ndarray:
    """Indices ``k`` where the points ``k`` and ``k + 1`` of ``b`` bracket ``pstar`` (or one of
    them is at it), in order along the branch."""
    ps = b.pstar
    return np.nonzero((ps[:-1] - pstar) * (ps[1:] - pstar) <= 0)[0]


def _polish(sys_: Collocation, b: StaticBranch, k: int, pstar: float) -> np.ndarray:
    """The equilibrium at ``pstar`` by Newton from the linear interpolation (in P*) between the
    points ``k`` and ``k + 1`` of ``b``: theta at the interior nodes."""
    ps = b.pstar
    f = (pstar - ps[k]) / (ps[k + 1] - ps[k]) if ps[k + 1] != ps[k] else 0.0
    guess = b.theta[k] + f * (b.theta[k + 1] - b.theta[k])
    return newton(sys_, sys_.grid.interior(guess), pstar_to_P(pstar, b.S))


def equilibrium(beam: Beam, alpha_deg: float, pstar: float, branch: str, *, N: int = DEFAULT_N,
                pstar_max: float | None = None, cache: DiagramCache | None = None) -> np.ndarray:
    """theta at all N + 1 nodes of the equilibrium on ``branch`` at ``(alpha, P*)``.

    The branch is traced with :func:`branch_diagram` up to ``max(pstar, pstar_max)`` (from
    ``cache`` when given) and the point at ``pstar`` is polished by Newton.

    Raises
    ------
    ValueError
        If the branch does not exist at that field (the message lists those that do).
    """
    top = max(pstar * 1.05, pstar_max or 0.0)
    d = _diagram(cache, beam, alpha_deg, top, N)
    if branch not in d.branches:
        raise ValueError(
            f"branch {branch} does not exist at alpha={deg_text(alpha_deg)} deg for P* <= {top:g}; "
            f"found {', '.join(d.labels()) or 'none'}"
        )
    b = d.branches[branch]
    i = _brackets(b, pstar)
    if i.size == 0:
        raise ValueError(
            f"branch {branch} at alpha={deg_text(alpha_deg)} deg spans P* in "
            f"[{b.pstar.min():.6g}, {b.pstar.max():.6g}]; {pstar:g} is outside"
        )
    sys_ = _system(beam, N, np.radians(normalize_alpha_deg(alpha_deg)), pstar_to_P(top, beam.S))
    return sys_.full(_polish(sys_, b, int(i[0]), pstar))


def equilibria(beam: Beam, alpha_deg: float, pstar: float, *, N: int = DEFAULT_N,
               cache: DiagramCache | None = None):
    """Every equilibrium at one field, labelled: ``[(label, theta_full), ...]`` by theta_L.

    From :func:`branch_diagram` up to just above ``pstar`` (checked there against shooting;
    from ``cache`` when given).

    Raises
    ------
    ContinuationError
        When the diagram is incomplete, or when a branch's point at ``pstar`` polishes onto
        another branch's equilibrium (one equilibrium under two labels) other than at a
        critical point, where two branches meet.
    """
    d = _diagram(cache, beam, alpha_deg, pstar * 1.0000001 if pstar > 0 else 1e-9, N)
    sys_ = _system(beam, N, np.radians(normalize_alpha_deg(alpha_deg)), 1.0)
    out = []
    for lab in d.labels():
        b = d.branches[lab]
        for k in _brackets(b, pstar):
            u = _polish(sys_, b, k, pstar)
            th = sys_.full(u)
            same = [lb for lb, t in out if np.max(np.abs(th - t)) < 1e-8]
            # two labels meet only at a critical point (a fold or pitchfork exactly at pstar)
            if same and same[0] != lab and abs(stability(sys_, u, pstar_to_P(
                    pstar, beam.S))[0]) > 1e-6 * max(1.0, pstar_to_P(pstar, beam.S)):
                raise ContinuationError(
                    f"at alpha = {deg_text(d.alpha_deg)} deg, P* = {pstar:.8g} the equilibria of "
                    f"{same[0]} and {lab} coincide (theta_L = {th[-1]:+.6g}); try a larger N")
            if not same:
                out.append((lab, th))
    return sorted(out, key=lambda x: x[1][-1])


@dataclass
class ProgramTrack:
    """The static equilibrium followed along a field program from a given state.

    ``tau``, ``alpha_deg``, ``pstar``, ``theta_L``, ``theta`` along the path (theta at all
    nodes); ``fold`` is ``None`` when the branch survives the whole program, else a dict with
    ``tau``, ``alpha_deg``, ``pstar``, ``theta_L`` where it ends in a fold.
    """

    tau: np.ndarray
    alpha_deg: np.ndarray
    pstar: np.ndarray
    theta_L: np.ndarray
    theta: np.ndarray
    fold: dict | None


def track_program(beam: Beam, N: int, points, theta_full, *, reverse: bool = False,
                  points_per_segment: int = 200) -> ProgramTrack:
    """Follow the equilibrium through ``theta_full`` along the breakpoints ``points``.

    Parameters
    ----------
    points : sequence of (tau, alpha_deg, pstar)
        The field program's breakpoints (piecewise linear in between).
    theta_full : array (N + 1,)
        A state near the equilibrium at the program's first (``reverse``: last) field; it is
        polished by Newton first.
    reverse : bool
        Follow the program backwards in time (from its end), e.g. the branch a run settled on.
    """
    pts = [tuple(map(float, p)) for p in points]
    grid = grid_for(beam, N)
    segs = list(zip(pts[:-1], pts[1:], strict=True))
    if reverse:
        segs = [(b, a) for a, b in reversed(segs)]
    start = pts[-1] if reverse else pts[0]
    sys0 = Collocation(beam, grid, alpha=np.radians(start[1]), param="P")
    u = newton(sys0, grid.interior(np.asarray(theta_full, float)), pstar_to_P(start[2], beam.S))
    out = {"tau": [start[0]], "alpha_deg": [start[1]], "pstar": [start[2]], "u": [u]}
    fold = None
    for (t0, a0, p0), (t1, a1, p1) in segs:
        if a0 == a1 and p0 == p1:  # a hold: the equilibrium does not move
            for k, v in zip(("tau", "alpha_deg", "pstar", "u"), (t1, a1, p1, u), strict=True):
                out[k].append(v)
            continue
        ps = PathSystem(beam, grid, a0=np.radians(a0), da=np.radians(a1 - a0),
                        P0=pstar_to_P(p0, beam.S), dP=pstar_to_P(p1 - p0, beam.S))
        # the branch only up to where it folds: past the fold continuation would follow the
        # other half back out of the segment (two thirds of the main job's B3 track)
        cur = trace(ps, u, 0.0, (np.zeros(grid.n), 1.0), lam_min=0.0, lam_max=1.0,
                    h0=0.2 / points_per_segment, h_max=2.0 / points_per_segment,
                    max_points=20 * points_per_segment, stop_at_fold=True)
        folds = [c for c in cur.critical if c["kind"] == "fold"]
        stop = folds[0]["index"] if folds else len(cur.points)
        for p in cur.points[1:stop]:
            s = p.lam
            out["tau"].append(t0 + s * (t1 - t0))
            out["alpha_deg"].append(a0 + s * (a1 - a0))
            out["pstar"].append(p0 + s * (p1 - p0))
            out["u"].append(p.u)
        if folds:
            s = folds[0]["lam"]
            fold = {"tau": t0 + s * (t1 - t0), "alpha_deg": a0 + s * (a1 - a0),
                    "pstar": p0 + s * (p1 - p0),
                    "theta_L": float(grid.E[-1] @ folds[0]["u"])}
            for k, v in zip(("tau", "alpha_deg", "pstar", "u"),
                            (fold["tau"], fold["alpha_deg"], fold["pstar"], folds[0]["u"]),
                            strict=True):
                out[k].append(v)
            break
        u = cur.points[-1].u
    th = np.array([grid.full(v) for v in out["u"]])
    order = np.argsort(out["tau"], kind="stable")
    return ProgramTrack(np.asarray(out["tau"])[order], np.asarray(out["alpha_deg"])[order],
                        np.asarray(out["pstar"])[order], th[order, -1], th[order], fold)


def closest_branch(beam: Beam, alpha_deg: float, pstar: float, theta_full, *,
                   N: int = DEFAULT_N, cache: DiagramCache | None = None) -> tuple[str, float]:
    """Label of the static equilibrium at ``(alpha, P*)`` nearest to a state, and the distance.

    The distance is the largest nodal difference of theta (rad), after interpolating the state
    to the statics grid. The diagram comes from ``cache`` when given.
    """
    th = np.asarray(theta_full, float)
    grid = grid_for(beam, N)
    if len(th) != grid.n_nodes:  # another resolution: interpolate the Chebyshev data
        th = grid_of(beam, len(th)).interp(th, grid.zeta)
    best = ("", np.inf)
    for lab, eq in equilibria(beam, alpha_deg, pstar, N=N, cache=cache):
        d = float(np.max(np.abs(eq - th)))
        if d < best[1]:
            best = (lab, d)
    return best


def on_track(track: ProgramTrack, beam: Beam, tau: float, alpha_deg: float, pstar: float,
             theta_full) -> float | None:
    """Whether the state ``theta_full`` at ``tau`` (field ``(alpha_deg, pstar)``) belongs to
    the equilibrium followed in ``track``: the distance (largest nodal difference, rad) from
    the state to that equilibrium, or None.

    Two local Newton solves at that field on the track's grid decide it, no diagram: one from
    the track (its points on either side of ``tau``, interpolated), one from the state; the
    state belongs to the track's equilibrium when both land on it. None where the track does
    not reach ``tau`` (the branch folded before), where a solve fails or where they land on
    different equilibria.
    """
    ts = track.tau
    if not ts[0] <= tau <= ts[-1]:
        return None
    grid = grid_of(beam, track.theta.shape[1])
    th = np.asarray(theta_full, float)
    if len(th) != grid.n_nodes:  # another resolution: interpolate the Chebyshev data
        th = grid_of(beam, len(th)).interp(th, grid.zeta)
    k = min(int(np.searchsorted(ts, tau, side="right")), len(ts) - 1)
    j = max(k - 1, 0)
    f = (tau - ts[j]) / (ts[k] - ts[j]) if ts[k] > ts[j] else 0.0
    guess = grid.interior(track.theta[j] + f * (track.theta[k] - track.theta[j]))
    sys_ = Collocation(beam, grid, alpha=np.radians(alpha_deg), param="P")
    P = pstar_to_P(pstar, beam.S)
    try:
        u_track = newton(sys_, guess, P)
        u_state = newton(sys_, grid.interior(th), P)
    except (ContinuationError, np.linalg.LinAlgError):
        return None
    # the track's equilibrium lies within the chord between its points (a solve that left
    # it for another branch, near a fold, is no answer), and the state's is the same
    chord = float(np.max(np.abs(track.theta[k] - track.theta[j])))
    if np.max(np.abs(u_track - guess)) > chord + 1e-9 or not _same(u_state, u_track):
        return None
    return float(np.max(np.abs(grid.full(u_track) - th)))


#: a field this close to 0 or 180 deg (mod 360) is left to the diagram: the imperfect pitchfork
#: there is sharp, and the diagram retraces its branch from P = 0 with finer steps
#: (hmdyn.statics.tracing._rest_branch)
REST_OFF_SYMMETRIC_DEG = 1.0
#: the largest continuation step of :func:`rest_connected` (the scaled arclength of
#: :func:`hmdyn.statics.continuation.trace`; the diagram's is 3 / 120): it follows one branch to
#: P = 0, not a curve to draw
REST_H_MAX = 0.1
#: its corrector's tolerance (relative step): its points only lead to P* = 0, they are not kept
#: (the diagram's are converged to 1e-12)
REST_TOL = 1e-9


def rest_connected(beam: Beam, alpha_deg: float, pstar: float, theta_full, *,
                   N: int = DEFAULT_N) -> float | None:
    """Whether the equilibrium nearest the state ``theta_full`` at ``(alpha, P*)`` is on the
    branch through the straight beam at P* = 0, the one :func:`branch_diagram` calls B2 off
    0/180 deg: its distance (largest nodal difference, rad, on the grid of degree ``N`` as
    :func:`closest_branch` measures it), or None where this does not decide it.

    No diagram: Newton from the state gives an equilibrium E; E is the nearest when no other
    lies within four times the state's distance of it (any other lies at least ``2 / (|J^-1| C2)``
    from E in the nodal max norm, ``J`` Eq. 18b's Jacobian at E, ``C2 = P + 2 P^2 / S`` the
    bound of the couple's second derivative); E is followed by continuation to lower P* inside
    the window :func:`closest_branch`'s diagram has, ``[0, P* (1 + 1e-7)]``, with the
    determinant's sign for the stability count (:func:`hmdyn.statics.continuation.parity`).
    The branch through the straight beam at P = 0 is unique (there ``J`` is the regular
    ``D2E``), so E is on it when the continuation reaches P* = 0 with no fold. None for a
    programmed magnetization, at P* <= 0, within :data:`REST_OFF_SYMMETRIC_DEG` of 0/180 deg,
    where E is not provably the nearest, where the branch folds on the way down (it may still
    be B2: the diagram decides) and where a solve fails.
    """
    a = normalize_alpha_deg(alpha_deg)
    if (not beam.uniform or not pstar > 0
            or min(abs(a - 180.0), a, 360.0 - a) < REST_OFF_SYMMETRIC_DEG):
        return None
    grid = grid_for(beam, N)
    th = np.asarray(theta_full, float)
    if len(th) != grid.n_nodes:  # another resolution: interpolate, as closest_branch does
        th = grid_of(beam, len(th)).interp(th, grid.zeta)
    pmax = pstar_to_P(pstar * 1.0000001, beam.S)  # the window of equilibria()'s diagram
    sys_ = _system(beam, N, np.radians(a), pmax)
    P = pstar_to_P(pstar, beam.S)
    try:
        u = newton(sys_, grid.interior(th), P)
        J = sys_.G_u(u, P)
        rho = 2.0 / (np.abs(np.linalg.inv(J)).sum(axis=1).max() * (P + 2.0 * P * P
                                                                    * beam.kappa))
        d = float(np.max(np.abs(sys_.full(u) - th)))
        if not 4.0 * d < rho:  # every other equilibrium at least 3 d from the state
            return None
        cur = trace(sys_, u, P, (np.zeros(sys_.n), -1.0), lam_min=0.0, lam_max=pmax,
                    h0=REST_H_MAX / 4, h_max=REST_H_MAX, generic=True, stop_at_fold=True,
                    count=parity, tol=REST_TOL)
    except (ContinuationError, np.linalg.LinAlgError):
        return None
    return d if cur.exit == "lam_min" and cur.points[-1].lam == 0.0 else None


def name_state(beam: Beam, alpha_deg: float, pstar: float, theta_full, *,
               N: int = DEFAULT_N, cache: DiagramCache | None = None) -> tuple[str, float]:
    """:func:`closest_branch`'s answer, without its diagram where :func:`rest_connected`
    decides it (the state's equilibrium is on B2, the branch from the straight beam)."""
    d = rest_connected(beam, alpha_deg, pstar, theta_full, N=N)
    if d is not None:
        return "B2", d
    return closest_branch(beam, alpha_deg, pstar, theta_full, N=N, cache=cache)
