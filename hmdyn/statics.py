"""Static branches of Eq. 18b: Chebyshev collocation, continuation, folds, pitchforks, labels.

The static problem ``theta'' + P sin(a - theta) + P^2/(2S) sin(2a - 2theta) = 0`` with
``theta(0) = 0, theta'(1) = 0`` is collocated on the same grid as the dynamics
(:class:`hmdyn.cheb.BeamGrid`), so an equilibrium found here is an exact equilibrium of the
semi-discrete dynamic model at the same N. The paper's own method (shooting, :mod:`hmdyn.shooting`)
seeds the branches (every equilibrium at one field) and checks the results.

Branch labels follow the paper's Figs. 5-7:

- alpha = 180 deg: B1 is the straight beam; the first pitchfork (Eq. 26, n = 1) emits B2
  (theta_L > 0) and B3 (theta_L < 0); the second (n = 3) emits B4 (theta_L > 0) and B5.
- alpha in (0, 180) deg: B2 is the branch connected to P = 0 (theta_L rises toward alpha). The
  first fold gives birth to B1 (the half on the side of increasing theta_L) and B3 (the other
  half, theta_L falling toward -2 pi + alpha); the second fold to B4 (increasing-theta_L side) and
  B5. Further curves get B6, B7, ... in the order of their folds.
- alpha in (180, 360) deg: the mirror image (theta -> -theta) of 360 deg - alpha.
- alpha = 0: the straight beam is B2 (it is connected to P = 0 and never loses stability).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import shooting
from .cheb import BeamGrid, interp
from .continuation import (
    ContinuationError,
    Curve,
    Point,
    locate_symmetric,
    newton,
    solve_critical,
    stability,
    trace,
)
from .geometry import centerline, tip
from .physics import (
    Beam,
    P_to_pstar,
    deg_text,
    energy_density,
    pstar_to_P,
    torque,
    torque_dP,
    torque_dtheta,
    torque_dtheta2,
)

__all__ = [
    "Collocation",
    "StaticBranch",
    "CriticalPoint",
    "BranchDiagram",
    "DEFAULT_N",
    "auto_N",
    "trace_branch",
    "branch_diagram",
    "critical_points",
    "fold_locus",
    "equilibria",
    "equilibrium",
    "pitchfork_pstar",
    "normalize_alpha_deg",
]

DEFAULT_N = 40
#: Chebyshev tail (relative) above which a shape counts as under-resolved
RESOLUTION_TOL = 1e-8
#: eigenvalues of the second variation within this (times max(1, P)) of zero count as neutral
NEUTRAL_TOL = 1e-9


def auto_N(P_max: float) -> int:
    """Chebyshev degree for fields up to ``P_max``: 40, more once boundary layers of width
    ``1/sqrt(P)`` appear (converged to ~1e-12 in the tests' N-sweeps)."""
    return int(max(DEFAULT_N, 8 * np.ceil(0.75 * np.sqrt(abs(P_max)))))


def pitchfork_pstar(n: int, beam: Beam) -> float:
    """Eq. 26: P* of the n-th (odd n) pitchfork of the straight beam at alpha = 180 deg.

    Extensible: ``P* = 1.5 (1 - sqrt(1 - (n pi)^2 / S))``; inextensible: ``P = (n pi / 2)^2``.
    Returns ``nan`` when ``(n pi)^2 > S`` (no such pitchfork).
    """
    if beam.extensible:
        d = 1.0 - (n * np.pi) ** 2 / beam.S
        return 1.5 * (1.0 - np.sqrt(d)) if d >= 0 else float("nan")
    return P_to_pstar((n * np.pi / 2.0) ** 2, beam.S)


def normalize_alpha_deg(alpha_deg: float) -> float:
    """Map an angle to [0, 360) degrees."""
    a = float(alpha_deg) % 360.0
    return 0.0 if abs(a - 360.0) < 1e-12 else a


@dataclass(frozen=True)
class Collocation:
    """Eq. 18b collocated at the interior Chebyshev nodes, as a continuation system.

    ``G(u, lam) = D2E u + torque(u)``, with ``u`` theta at the interior nodes and ``lam``
    either P (``param="P"``, alpha fixed) or alpha in radians (``param="alpha"``, P fixed).
    """

    beam: Beam
    grid: BeamGrid
    alpha: float = 0.0
    P: float = 0.0
    param: str = "P"
    lam_scale: float = 1.0

    @property
    def n(self) -> int:
        return self.grid.n

    def _pa(self, lam):
        """``(P, alpha)`` at the parameter value ``lam``."""
        return (lam, self.alpha) if self.param == "P" else (self.P, lam)

    def _dir(self):
        """``(dP/dlam, dalpha/dlam)``."""
        return (1.0, 0.0) if self.param == "P" else (0.0, 1.0)

    def G(self, u, lam):
        P, a = self._pa(lam)
        return self.grid.D2E @ u + torque(u, P, a, self.beam)

    def G_u(self, u, lam):
        P, a = self._pa(lam)
        return self.grid.D2E + np.diag(torque_dtheta(u, P, a, self.beam))

    def G_lam(self, u, lam):
        P, a = self._pa(lam)
        dP, da = self._dir()
        out = torque_dP(u, P, a, self.beam) * dP if dP else 0.0
        if da:  # d torque / d alpha = -d torque / d theta
            out = out - torque_dtheta(u, P, a, self.beam) * da
        return out

    def G_uu_v(self, u, lam, v):
        P, a = self._pa(lam)
        return np.diag(torque_dtheta2(u, P, a, self.beam) * v)

    def G_ulam_v(self, u, lam, v):
        P, a = self._pa(lam)
        dP, da = self._dir()
        d = a - u
        out = 0.0
        if dP:  # d/dP of torque_dtheta
            out = (-np.cos(d) - 2.0 * P * self.beam.kappa * np.cos(2.0 * d)) * dP
        if da:  # d/dalpha of torque_dtheta
            out = out - torque_dtheta2(u, P, a, self.beam) * da
        return out * v

    # observables -------------------------------------------------------------------------
    def full(self, u):
        return self.grid.full(u)

    def observe(self, u, lam):
        """``(theta_L, dx, dy, U*)`` of the state ``u``."""
        P, a = self._pa(lam)
        th = self.full(u)
        dx, dy = tip(th, self.grid, P, a, self.beam)
        dth = self.grid.D @ th
        U = self.grid.w @ (0.5 * dth * dth + energy_density(th, P, a, self.beam))
        return float(th[-1]), float(dx), float(dy), float(U)


@dataclass
class StaticBranch:
    """One labelled branch: arrays along it, ordered away from where it is born.

    ``theta`` holds the shapes at all N + 1 nodes. ``min_eig`` is the smallest eigenvalue of the
    second variation (physics.md); ``n_unstable`` the number of negative ones; ``stable`` is
    ``min_eig > 0`` beyond round-off (:data:`NEUTRAL_TOL`).
    """

    label: str
    alpha_deg: float
    S: float
    extensible: bool
    P: np.ndarray
    theta: np.ndarray
    theta_L: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    energy: np.ndarray
    min_eig: np.ndarray
    n_unstable: np.ndarray
    x: np.ndarray
    y: np.ndarray

    @property
    def pstar(self) -> np.ndarray:
        return P_to_pstar(self.P, self.S)

    @property
    def stable(self) -> np.ndarray:
        """``min_eig > 0`` beyond round-off: a fold or pitchfork point itself is neutral."""
        return self.min_eig > NEUTRAL_TOL * np.maximum(1.0, np.abs(self.P))

    def mirrored(self, alpha_deg: float) -> StaticBranch:
        return StaticBranch(self.label, alpha_deg, self.S, self.extensible, self.P, -self.theta,
                            -self.theta_L, self.dx, -self.dy, self.energy, self.min_eig,
                            self.n_unstable, self.x, -self.y)


@dataclass
class CriticalPoint:
    """A fold (saddle-node) or a pitchfork of the static problem, located exactly."""

    kind: str
    alpha_deg: float
    S: float
    P: float
    theta: np.ndarray
    theta_L: float
    dx: float
    dy: float
    branches: tuple[str, ...] = ()

    @property
    def pstar(self) -> float:
        return P_to_pstar(self.P, self.S)

    def as_dict(self) -> dict:
        return {"kind": self.kind, "pstar": self.pstar, "P": self.P, "theta_L": self.theta_L,
                "dx": self.dx, "dy": self.dy}

    def mirrored(self, alpha_deg: float) -> CriticalPoint:
        return CriticalPoint(self.kind, alpha_deg, self.S, self.P, -self.theta, -self.theta_L,
                             self.dx, -self.dy, self.branches)


@dataclass
class BranchDiagram:
    """Every branch found for ``P* in [0, pstar_max]`` at one angle, with its critical points."""

    alpha_deg: float
    beam: Beam
    N: int
    pstar_max: float
    branches: dict[str, StaticBranch] = field(default_factory=dict)
    critical: list[CriticalPoint] = field(default_factory=list)

    def labels(self) -> list[str]:
        return sorted(self.branches, key=lambda s: int(s[1:]))


# ---------------------------------------------------------------------------------------------
def _system(beam: Beam, N: int, alpha: float, pmax: float) -> Collocation:
    return Collocation(beam, BeamGrid(N), alpha=alpha, param="P", lam_scale=max(1.0, pmax))


def _curve_arrays(sys_: Collocation, pts) -> dict:
    P = np.array([p.lam for p in pts])
    th = np.array([sys_.full(p.u) for p in pts])
    obs = np.array([sys_.observe(p.u, p.lam) for p in pts])
    xy = [centerline(t, sys_.grid, p.lam, sys_.alpha, sys_.beam) for t, p in zip(th, pts,
                                                                                  strict=True)]
    return dict(P=P, theta=th, theta_L=obs[:, 0], dx=obs[:, 1], dy=obs[:, 2], energy=obs[:, 3],
                min_eig=np.array([p.min_eig for p in pts]),
                n_unstable=np.array([p.n_neg for p in pts], dtype=int),
                x=np.array([c[0] for c in xy]), y=np.array([c[1] for c in xy]))


def _seed_from_shot(sys_: Collocation, s: float, P: float) -> np.ndarray | None:
    """Collocation equilibrium from a shooting root ``s`` (interpolate, then Newton polish)."""
    sh = shooting.shoot(s, P, sys_.alpha, sys_.beam, max(200, int(40 * np.sqrt(abs(P)))))
    from scipy.interpolate import CubicHermiteSpline

    th = CubicHermiteSpline(sh.zeta, sh.theta[:, 0], sh.dtheta[:, 0])(sys_.grid.zeta)
    try:
        return newton(sys_, th[1:-1], P)
    except (ContinuationError, np.linalg.LinAlgError):
        return None


def _same(u1, u2, tol=1e-7) -> bool:
    return float(np.max(np.abs(u1 - u2))) < tol * max(1.0, float(np.max(np.abs(u1))))


def _trace_window(sys_: Collocation, u0, P0, sign, pmin, pmax, h_max):
    n = sys_.n
    return trace(sys_, u0, P0, (np.zeros(n), sign), lam_min=pmin, lam_max=pmax, h0=h_max / 4,
                 h_max=h_max, max_points=4000)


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
        Passed to :func:`hmdyn.continuation.trace`: stop where it returns True.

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
    symmetric = abs(np.sin(np.radians(a_deg))) < 1e-14

    def run(u, lam, direction, h, budget):  # resumed runs keep the tangent: B2 may fold
        return trace(sys_, u, lam, direction, lam_min=0.0, lam_max=pmax, h0=h / 4, h_max=h,
                     max_points=budget, closed_check=closed_check)

    def closed(c):
        # trace checks closed_check only from a run's 4th point: a resumed run may pass the
        # stop condition within its first steps; cut there, so the end brackets it
        i = next((i for i, p in enumerate(c.points[1:], 1) if closed_check(p.u, p.lam)), None)
        if i is None or i == len(c.points) - 1:
            return c
        cut = _head(c, i + 1)
        cut.exit = "closed"
        return cut

    seg = run(np.zeros(n), 0.0, (np.zeros(n), 1.0), h_max, max_points)
    if symmetric:  # the straight beam itself; its pitchforks are wanted, not avoided
        return seg
    out = Curve()
    while True:
        k = next((i for i, p in enumerate(seg.points) if p.n_neg > 0), None)
        if k is None:
            out = _join(out, seg)
            return closed(out) if closed_check is not None else out
        if k == 0:  # a start that is already unstable is no jump that finer steps can undo
            raise _near_symmetric_error(a_deg, sys_.grid.N)
        out = _join(out, _head(seg, k))
        last = out.points[-1]
        budget = max_points - len(out.points) + 1
        for refine in REST_REFINE:
            fine = run(last.u, last.lam, (last.t_u, last.t_lam), h_max / refine,
                       min(budget, _REFINE_SPAN * refine + 4))
            if all(p.n_neg == 0 for p in fine.points):
                break
        else:
            raise _near_symmetric_error(a_deg, sys_.grid.N)
        out = _join(out, fine)
        budget = max_points - len(out.points) + 1
        if fine.exit != "max_points" or budget < 2:
            return closed(out) if closed_check is not None else out
        last = out.points[-1]
        seg = run(last.u, last.lam, (last.t_u, last.t_lam), h_max, budget)


def branch_diagram(
    beam: Beam,
    alpha_deg: float,
    pstar_max: float,
    *,
    N: int = DEFAULT_N,
    points_per_branch: int = 120,
) -> BranchDiagram:
    """Every static branch for ``0 <= P* <= pstar_max`` at one field angle, labelled B1.. .

    Parameters
    ----------
    beam : Beam
    alpha_deg : float
        Field angle in degrees (any value; mapped to [0, 360)).
    pstar_max : float
        Upper end of the P* window.
    N : int
        Chebyshev degree of the collocation.
    points_per_branch : int
        Controls the largest continuation step (resolution of the curves, not their accuracy:
        every point is converged to 1e-12).

    Notes
    -----
    Algorithm: (1) continue from the straight beam at P = 0; (2) at alpha = 0/180 deg detect the
    pitchforks on the straight beam (sign changes of the second-variation eigenvalues), locate
    them on the Werner-Spence system and switch branches along the null vector; (3) find every
    equilibrium at P*_max by the paper's shooting (:func:`hmdyn.shooting.all_equilibria`) and
    continue each one not yet on a traced curve down through its folds until it leaves the
    window; (4) split the curves at their folds and label the halves (module docstring).
    """
    a_deg = normalize_alpha_deg(alpha_deg)
    if a_deg > 180.0:
        d = branch_diagram(beam, 360.0 - a_deg, pstar_max, N=N,
                           points_per_branch=points_per_branch)
        out = BranchDiagram(a_deg, beam, N, pstar_max)
        out.branches = {k: b.mirrored(a_deg) for k, b in d.branches.items()}
        out.critical = [c.mirrored(a_deg) for c in d.critical]
        return out
    if not pstar_max > 0:
        raise ValueError(f"pstar_max must be > 0, got {pstar_max!r}")
    alpha = np.radians(a_deg)
    pmax = float(pstar_to_P(pstar_max, beam.S))
    sys_ = _system(beam, N, alpha, pmax)
    n = sys_.n
    symmetric = abs(np.sin(alpha)) < 1e-14
    h_max = 3.0 / points_per_branch

    curves: list[tuple[str, Curve]] = []
    # (1) the branch through the straight beam at P = 0 (B2 off 0/180 deg; near them it is
    # retraced with finer steps where a step jumped across the sharp imperfect pitchfork)
    c0 = _rest_branch(sys_, a_deg, pmax, h_max)
    curves.append(("P0", c0))
    # (2) pitchforks of the straight beam at alpha = 0, 180 deg: switch branches
    if symmetric:
        for cp in [c for c in c0.critical if c["kind"] == "bifurcation"]:
            v = cp["v"]
            for sgn in (1.0, -1.0):
                u0 = cp["u"] + sgn * 1e-4 * v * np.sqrt(n)
                try:
                    u0 = _correct_on_plane(sys_, u0, cp["lam"], v)
                except ContinuationError:
                    continue
                cur = trace(sys_, u0[0], u0[1], (sgn * v, 0.0), lam_min=0.0, lam_max=pmax,
                            h0=h_max / 10, h_max=h_max, max_points=4000)
                # prepend the pitchfork itself so the branch starts where it is born
                curves.append(("PF", _with_origin(sys_, cur, cp)))
    # (3) seeds at P*_max from the paper's shooting method
    seeds = []
    for s in shooting.scan(pmax, alpha, beam):
        u = _seed_from_shot(sys_, s, pmax)
        if u is not None and not any(_same(u, q) for q in seeds):
            seeds.append(u)

    def on_traced(u):
        for _, c in curves:
            for p in (c.points[0], c.points[-1]):
                if abs(p.lam - pmax) < 1e-9 * pmax and _same(p.u, u):
                    return True
        return False

    for u in seeds:
        if on_traced(u):
            continue
        cur = _trace_window(sys_, u, pmax, -1.0, 0.0, pmax, h_max)
        if cur.exit == "lam_min" and cur.points[-1].lam <= 1e-12:
            continue  # the P = 0 curve again (should have been matched)
        curves.append(("F", cur))

    return _label(BranchDiagram(a_deg, beam, N, pstar_max), sys_, curves, symmetric)


def _correct_on_plane(sys_: Collocation, u0, lam, v):
    """Newton on ``G = 0`` with the plane ``v.(u - u0) = 0`` (branch switching corrector)."""
    n = sys_.n
    u, P = u0.copy(), float(lam)
    A = np.zeros((n + 1, n + 1))
    A[n, :n] = v
    for _ in range(40):
        A[:n, :n] = sys_.G_u(u, P)
        A[:n, n] = sys_.G_lam(u, P)
        r = np.concatenate([sys_.G(u, P), [v @ (u - u0)]])
        d = np.linalg.solve(A, -r)
        u += d[:n]
        P += d[n]
        if np.max(np.abs(d)) < 1e-13 * max(1.0, abs(P)):
            return u, P
    raise ContinuationError(f"branch switching failed near P={lam:.8g}")


def _with_origin(sys_: Collocation, cur: Curve, cp: dict) -> Curve:
    me, nn = stability(sys_, cp["u"], cp["lam"])
    origin = Point(cp["u"].copy(), cp["lam"], cp["v"], 0.0, me, nn)
    out = Curve(points=[origin] + cur.points, critical=[], exit=cur.exit)
    for c in cur.critical:
        c = dict(c)
        c["index"] += 1
        out.critical.append(c)
    out.origin = cp  # type: ignore[attr-defined]
    return out


def _cp_object(sys_: Collocation, beam: Beam, a_deg: float, cp: dict, kind: str) -> CriticalPoint:
    thL, dx, dy, _ = sys_.observe(cp["u"], cp["lam"])
    return CriticalPoint(kind, a_deg, beam.S, float(cp["lam"]), sys_.full(cp["u"]), thL, dx, dy)


def _label(diag: BranchDiagram, sys_: Collocation, curves, symmetric: bool) -> BranchDiagram:
    beam, a_deg = diag.beam, diag.alpha_deg
    tipE = sys_.grid.E[-1]

    def add(label, pts, cps=()):
        arr = _curve_arrays(sys_, pts)
        diag.branches[label] = StaticBranch(label, a_deg, beam.S, beam.extensible, **arr)
        for cp in cps:
            cp.branches = tuple(sorted(set(cp.branches) | {label}, key=lambda s: int(s[1:])))

    # the curve through P = 0
    _, c0 = curves[0]
    if symmetric:
        lab0 = "B1" if abs(a_deg - 180.0) < 1e-12 else "B2"
        pf_cps = [_cp_object(sys_, beam, a_deg, c, "pitchfork")
                  for c in c0.critical if c["kind"] == "bifurcation"]
        add(lab0, c0.points, pf_cps)
        diag.critical.extend(pf_cps)
        # pitchfork-born halves: pair them by their pitchfork, B2/B3 then B4/B5
        pf_curves = [c for kind, c in curves if kind == "PF"]
        pf_curves.sort(key=lambda c: (c.origin["lam"], -np.sign(tipE @ c.points[1].u)))
        next_label = 2
        for i in range(0, len(pf_curves), 2):
            pair = pf_curves[i : i + 2]
            cp_obj = min(pf_cps, key=lambda c, p=pair[0]: abs(c.P - p.origin["lam"]))
            for c in pair:
                up = tipE @ c.points[1].u > 0
                lab = f"B{next_label if up else next_label + 1}"
                if lab in diag.branches:  # should not happen; keep both
                    lab = f"B{next_label + 1 if up else next_label}"
                add(lab, c.points, [cp_obj])
            next_label += 2
        fold_curves = [c for kind, c in curves if kind == "F"]
    else:
        add("B2", c0.points)
        next_label = None
        fold_curves = [c for kind, c in curves if kind == "F"]
        for cp in c0.critical:
            if cp["kind"] == "fold":
                diag.critical.append(_cp_object(sys_, beam, a_deg, cp, "fold"))

    # curves born in folds: sort by their lowest fold
    def lowest_fold(c):
        fl = [cp["lam"] for cp in c.critical if cp["kind"] == "fold"]
        return min(fl) if fl else np.inf

    fold_curves.sort(key=lowest_fold)
    labels_nonsym = [("B1", "B3"), ("B4", "B5")]
    k_extra = 6 if not symmetric else next_label
    for j, c in enumerate(fold_curves):
        folds = [cp for cp in c.critical if cp["kind"] == "fold"]
        if not folds:
            continue
        cp_objs = [_cp_object(sys_, beam, a_deg, cp, "fold") for cp in folds]
        diag.critical.extend(cp_objs)
        main = min(range(len(folds)), key=lambda i: folds[i]["lam"])
        # the two halves meeting at the lowest fold, each with everything beyond it (a half may
        # pass further folds; it keeps them)
        v = folds[main]["v"]
        idx = folds[main]["index"]
        pts_b = list(reversed(c.points[:idx]))
        pts_a = list(c.points[idx:])
        # orient: the half that leaves the fold along +v (theta_L increasing) is the upper one
        fold_u = folds[main]["u"]
        s_after = np.sign(v @ (pts_a[min(1, len(pts_a) - 1)].u - fold_u))
        upper, lower = (pts_a, pts_b) if s_after > 0 else (pts_b, pts_a)
        fold_pt = _fold_point(sys_, folds[main])
        if not symmetric and j < len(labels_nonsym):
            lu, ll = labels_nonsym[j]
        else:
            lu, ll = f"B{k_extra}", f"B{k_extra + 1}"
            k_extra += 2
        add(lu, [fold_pt] + upper, [cp_objs[main]])
        add(ll, [fold_pt] + lower, [cp_objs[main]])
    diag.critical.sort(key=lambda c: c.P)
    return diag


def _fold_point(sys_, cp):
    me, nn = stability(sys_, cp["u"], cp["lam"])
    return Point(cp["u"].copy(), cp["lam"], cp["v"], 0.0, me, nn)


# ---------------------------------------------------------------------------------------------
def equilibrium(beam: Beam, alpha_deg: float, pstar: float, branch: str, *, N: int = DEFAULT_N,
                pstar_max: float | None = None) -> np.ndarray:
    """theta at all N + 1 nodes of the equilibrium on ``branch`` at ``(alpha, P*)``.

    The branch is traced with :func:`branch_diagram` up to ``max(pstar, pstar_max)`` and the
    point at ``pstar`` is polished by Newton.

    Raises
    ------
    ValueError
        If the branch does not exist at that field (the message lists those that do).
    """
    top = max(pstar * 1.05, pstar_max or 0.0)
    d = branch_diagram(beam, alpha_deg, top, N=N)
    if branch not in d.branches:
        raise ValueError(
            f"branch {branch} does not exist at alpha={deg_text(alpha_deg)} deg for P* <= {top:g}; "
            f"found {', '.join(d.labels()) or 'none'}"
        )
    b = d.branches[branch]
    ps = b.pstar
    i = np.nonzero((ps[:-1] - pstar) * (ps[1:] - pstar) <= 0)[0]
    if i.size == 0:
        raise ValueError(
            f"branch {branch} at alpha={deg_text(alpha_deg)} deg spans P* in "
            f"[{ps.min():.6g}, {ps.max():.6g}]; {pstar:g} is outside"
        )
    k = int(i[0])
    f = (pstar - ps[k]) / (ps[k + 1] - ps[k]) if ps[k + 1] != ps[k] else 0.0
    guess = b.theta[k] + f * (b.theta[k + 1] - b.theta[k])
    sys_ = _system(beam, N, np.radians(normalize_alpha_deg(alpha_deg)), pstar_to_P(top, beam.S))
    u = newton(sys_, guess[1:-1], pstar_to_P(pstar, beam.S))
    return sys_.full(u)


def equilibria(beam: Beam, alpha_deg: float, pstar: float, *, N: int = DEFAULT_N):
    """Every equilibrium at one field, labelled: ``[(label, theta_full), ...]`` by theta_L."""
    d = branch_diagram(beam, alpha_deg, pstar * 1.0000001 if pstar > 0 else 1e-9, N=N)
    sys_ = _system(beam, N, np.radians(normalize_alpha_deg(alpha_deg)), 1.0)
    out = []
    for lab in d.labels():
        b = d.branches[lab]
        ps = b.pstar
        idx = np.nonzero((ps[:-1] - pstar) * (ps[1:] - pstar) <= 0)[0]
        for k in idx:
            f = (pstar - ps[k]) / (ps[k + 1] - ps[k]) if ps[k + 1] != ps[k] else 0.0
            g = b.theta[k] + f * (b.theta[k + 1] - b.theta[k])
            u = newton(sys_, g[1:-1], pstar_to_P(pstar, beam.S))
            th = sys_.full(u)
            if not any(np.max(np.abs(th - t)) < 1e-8 for _, t in out):
                out.append((lab, th))
    return sorted(out, key=lambda x: x[1][-1])


def critical_points(beam: Beam, alpha_deg: float, count: int = 2, *, N: int = DEFAULT_N,
                    step_deg: float = 2.0) -> list[CriticalPoint]:
    """The first ``count`` critical points at one angle, however large their P*.

    Follows the families born in the pitchforks of Eq. 26 at 180 deg (n = 1, 3, 5, ...) along
    their fold loci (:func:`fold_locus`) to the requested angle. At alpha = 0 deg the straight
    beam has none (its second variation is positive definite), so the list is empty.
    """
    a_deg = normalize_alpha_deg(alpha_deg)
    if a_deg == 0.0:
        return []
    mirror = a_deg > 180.0
    target = 360.0 - a_deg if mirror else a_deg
    out = []
    for k in range(count):
        cp = _locus_point(beam, target, 2 * k + 1, N, step_deg)
        if cp is not None:
            out.append(cp.mirrored(a_deg) if mirror else cp)
    out.sort(key=lambda c: c.P)
    return out


def _locus_point(beam: Beam, target: float, mode: int, N: int, step_deg: float,
                 N_max: int = 128) -> CriticalPoint | None:
    """One point of a fold locus, raising N (warm restart) where the locus outgrows the grid."""
    if abs(target - 180.0) < 1e-12:
        loc = fold_locus(beam, [180.0], mode=mode, N=N)
        return loc[0] if loc else None
    grid = BeamGrid(N)
    pc = pstar_to_P(pitchfork_pstar(mode, beam), beam.S)
    if not np.isfinite(pc):
        return None
    sys180 = Collocation(beam, grid, alpha=np.pi, param="P", lam_scale=max(1.0, pc))
    pf = locate_symmetric(sys180, pc, np.sin(mode * np.pi * grid.zeta / 2.0)[1:-1])
    state = _first_fold_off_180(beam, grid, pf, pc)
    while state is not None:
        reached, last = _continue_fold(beam, grid, state, [target], step_deg)
        if reached:
            return reached[0][1]
        if grid.N >= N_max:
            return None
        new = BeamGrid(min(N_max, int(1.5 * grid.N) // 8 * 8))
        a, u, P, v = last
        u_new = interp(grid.full(u), new.zeta)[1:-1]
        v_new = interp(grid.full(v), new.zeta)[1:-1]
        grid, state = new, (a, u_new, P, v_new)
    return None


def fold_locus(beam: Beam, alpha_deg, *, mode: int = 1, N: int = DEFAULT_N,
               step_deg: float = 2.0) -> list[CriticalPoint]:
    """Critical point of the ``mode``-th family (1 = first fold, 3 = second) at each angle.

    Parameters
    ----------
    alpha_deg : array_like
        Angles in [0, 180] degrees, in any order.

    Notes
    -----
    At 180 deg the family starts at the pitchfork of Eq. 26 (located exactly on the discrete
    trivial branch). The fold system is singular there, so the first point off 180 deg is found
    indirectly: switch onto the pitchfork branch at ``P = 1.05 P_c``, continue it in alpha at
    fixed P until it folds, and locate that fold. From it the fold is continued in alpha (secant
    predictor, Newton on the Werner-Spence system, halving steps on failure) to every requested
    angle. Angles the locus cannot reach are left out.
    """
    targets = np.atleast_1d(np.asarray(alpha_deg, dtype=float))
    grid = BeamGrid(N)
    pc = pstar_to_P(pitchfork_pstar(mode, beam), beam.S)
    if not np.isfinite(pc):
        return []
    sys180 = Collocation(beam, grid, alpha=np.pi, param="P", lam_scale=max(1.0, pc))
    v0 = np.sin(mode * np.pi * grid.zeta / 2.0)[1:-1]
    pf = locate_symmetric(sys180, pc, v0)
    results: dict[float, CriticalPoint] = {}
    for a in targets:
        if abs(a - 180.0) < 1e-12:
            results[float(a)] = _cp_object(sys180, beam, 180.0, pf, "pitchfork")
    rest = sorted((float(a) for a in targets if abs(a - 180.0) >= 1e-12), reverse=True)
    if rest:
        start = _first_fold_off_180(beam, grid, pf, pc)
        if start is not None:
            for a, cp in _continue_fold(beam, grid, start, rest, step_deg)[0]:
                results[a] = cp
    return [results[float(a)] for a in targets if float(a) in results]


def _first_fold_off_180(beam: Beam, grid: BeamGrid, pf: dict, pc: float):
    """``(alpha, u, P, v)`` of a fold near 180 deg, reached by alpha-continuation at fixed P."""
    P1 = 1.05 * pf["lam"]
    sys180 = Collocation(beam, grid, alpha=np.pi, param="P", lam_scale=max(1.0, pc))
    sysA = Collocation(beam, grid, P=P1, param="alpha", lam_scale=1.0)
    n = grid.n
    for sgn in (-1.0, 1.0):  # the fold for alpha < 180 deg is on the negative-amplitude half
        try:
            u0, Pb = _correct_on_plane(sys180, sgn * 1e-3 * pf["v"] * np.sqrt(n), pf["lam"],
                                       pf["v"])
            cur = trace(sys180, u0, Pb, (sgn * pf["v"], 0.0), lam_min=0.0, lam_max=P1,
                        h0=0.005, h_max=0.02, max_points=2000)
            if cur.exit != "lam_max":
                continue
            u1 = cur.points[-1].u
            ca = trace(sysA, u1, np.pi, (np.zeros(n), -1.0), lam_min=np.radians(90.0),
                       lam_max=np.pi + 1e-9, h0=0.002, h_max=0.01, max_points=2000)
        except ContinuationError:
            continue
        folds = [c for c in ca.critical if c["kind"] == "fold"]
        if folds:
            f = folds[0]
            return (float(np.degrees(f["lam"])), f["u"], P1, f["v"])
    return None


def _continue_fold(beam: Beam, grid: BeamGrid, start, targets, step_deg: float):
    """Continue the fold ``start = (alpha_deg, u, P, v)`` in alpha through ``targets``.

    Returns ``(reached, last)``: ``[(alpha_deg, CriticalPoint), ...]`` for the targets reached
    and the last converged state ``(alpha_deg, u, P, v)`` (where a failed sweep stopped).
    """
    a_prev, u, P, v = start
    hist = [(a_prev, u, P, v)]
    out = []
    step = step_deg
    order = sorted(targets, key=lambda a: abs(a - a_prev))
    # go toward 180 first for targets above the start, then downward
    ups = sorted([a for a in targets if a > a_prev])
    downs = sorted([a for a in targets if a <= a_prev], reverse=True)
    del order
    last = start
    for seq in (ups, downs):
        a_c, hist_c = a_prev, list(hist)
        u_c, P_c, v_c = u, P, v
        step = step_deg
        for a_t in seq:
            ok = True
            while abs(a_t - a_c) > 1e-12:
                da = a_t - a_c
                a_new = a_c + np.sign(da) * min(abs(da), step)
                sys_ = Collocation(beam, grid, alpha=np.radians(a_new), param="P")
                if len(hist_c) >= 2:
                    (a1, u1, P1, v1), (a2, u2, P2, v2) = hist_c[-2], hist_c[-1]
                    f = (a_new - a2) / (a2 - a1) if a2 != a1 else 0.0
                    guess = (u2 + f * (u2 - u1), P2 + f * (P2 - P1), v2 + f * (v2 - v1))
                else:
                    guess = (u_c, P_c, v_c)
                try:
                    cp = solve_critical(sys_, *guess)
                except ContinuationError:
                    step *= 0.5
                    if step < 1e-4:
                        ok = False
                        break
                    continue
                if cp["v"] @ v_c < 0:
                    cp["v"] = -cp["v"]
                # an unresolved shape or a jump means the locus left what N can represent
                jump = np.max(np.abs(cp["u"] - u_c)) > 0.5 + 20 * np.max(np.abs(u_c - hist_c[-2][1]
                                                                                 if len(hist_c) > 1
                                                                                 else 0.0))
                P_jump = not 0.0 < cp["lam"] < P_c * 1.5 + 1.0 or cp["lam"] < 0.5 * P_c
                if (grid.tail(grid.full(cp["u"])) > RESOLUTION_TOL or (len(hist_c) > 1 and jump)
                        or P_jump):
                    step *= 0.5
                    if step < 1e-4:
                        ok = False
                        break
                    continue
                u_c, P_c, v_c, a_c = cp["u"], cp["lam"], cp["v"], a_new
                hist_c.append((a_c, u_c, P_c, v_c))
                step = min(step_deg, step * 1.5)
            if not ok:
                last = (a_c, u_c, P_c, v_c)
                break
            sys_ = Collocation(beam, grid, alpha=np.radians(a_t), param="P")
            out.append((a_t, _cp_object(sys_, beam, a_t, {"u": u_c, "lam": P_c}, "fold")))
            last = (a_c, u_c, P_c, v_c)
    return out, last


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
        At an angle so close to 180 deg that the branch cannot be traced: B2 (from P = 0)
        closer than about 3e-6 deg at L/h = 20.5, N = 40, like :func:`branch_diagram`; B3
        closer than about 1e-8 deg, where its fold locus is lost. The one-line message names
        the angle, the limit and what to do.
    """
    if label not in ("B2", "B3"):
        raise ValueError(f"trace_branch follows B2 or B3, not {label}")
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
    n = sys_.n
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
        u_c = cp.theta[1:-1]
        cpd = {"u": u_c, "lam": cp.P, "v": _null_guess_static(sys_, u_c, cp.P)}
        sgn = 1.0 if label == "B2" else -1.0
        if symmetric:
            u0, P0 = _correct_on_plane(sys_, sgn * 1e-4 * cpd["v"] * np.sqrt(n), cp.P, cpd["v"])
        else:
            # step off the fold along the side whose tip angle is lower (B3) or higher
            u0, P0 = _correct_on_plane(sys_, u_c + sgn * 1e-3 * cpd["v"] * np.sqrt(n), cp.P,
                                       cpd["v"])
        cur = trace(sys_, u0, P0, (sgn * cpd["v"], 0.0), lam_min=0.0, lam_max=cap,
                    h0=h_max / 10, h_max=h_max, max_points=5000, closed_check=reached)
        pts = [_fold_point(sys_, cpd)] + cur.points
    if target is not None:
        if not reached(pts[-1].u, pts[-1].lam):
            raise ValueError(f"{label} at alpha={deg_text(a_deg)} deg does not reach theta_L = "
                             f"{target:.4f} rad for P <= {cap:g}")
        pts[-1] = _land_on_tip(sys_, pts[-2], pts[-1], target)
    arr = _curve_arrays(sys_, pts)
    return StaticBranch(label, a_deg, beam.S, beam.extensible, **arr)


def _null_guess_static(sys_: Collocation, u, P):
    ev, V = np.linalg.eig(sys_.G_u(u, P))
    v = V[:, int(np.argmin(np.abs(ev)))].real
    v /= np.linalg.norm(v)
    return v if sys_.grid.E[-1] @ v >= 0 else -v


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


# --- static equilibria along a field program ----------------------------------------------------
@dataclass(frozen=True)
class PathSystem(Collocation):
    """Eq. 18b along a straight segment of the field: ``(alpha, P) = (a0, P0) + s (da, dP)``.

    The continuation parameter is ``s`` in [0, 1]; a fold in ``s`` is where the followed branch
    ceases to exist along the field program (the quasi-static prediction of a snap).
    """

    a0: float = 0.0
    da: float = 0.0
    P0: float = 0.0
    dP: float = 0.0

    def _pa(self, s):
        return self.P0 + s * self.dP, self.a0 + s * self.da

    def _dir(self):
        return self.dP, self.da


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
    grid = BeamGrid(N)
    segs = list(zip(pts[:-1], pts[1:], strict=True))
    if reverse:
        segs = [(b, a) for a, b in reversed(segs)]
    start = pts[-1] if reverse else pts[0]
    sys0 = Collocation(beam, grid, alpha=np.radians(start[1]), param="P")
    u = newton(sys0, np.asarray(theta_full, float)[1:-1], pstar_to_P(start[2], beam.S))
    out = {"tau": [start[0]], "alpha_deg": [start[1]], "pstar": [start[2]], "u": [u]}
    fold = None
    for (t0, a0, p0), (t1, a1, p1) in segs:
        if a0 == a1 and p0 == p1:  # a hold: the equilibrium does not move
            for k, v in zip(("tau", "alpha_deg", "pstar", "u"), (t1, a1, p1, u), strict=True):
                out[k].append(v)
            continue
        ps = PathSystem(beam, grid, a0=np.radians(a0), da=np.radians(a1 - a0),
                        P0=pstar_to_P(p0, beam.S), dP=pstar_to_P(p1 - p0, beam.S))
        cur = trace(ps, u, 0.0, (np.zeros(grid.n), 1.0), lam_min=0.0, lam_max=1.0,
                    h0=0.2 / points_per_segment, h_max=2.0 / points_per_segment,
                    max_points=20 * points_per_segment)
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
                   N: int = DEFAULT_N) -> tuple[str, float]:
    """Label of the static equilibrium at ``(alpha, P*)`` nearest to a state, and the distance.

    The distance is the largest nodal difference of theta (rad), after interpolating the state
    to the statics grid.
    """
    th = np.asarray(theta_full, float)
    if len(th) != N + 1:
        th = interp(th, BeamGrid(N).zeta)
    best = ("", np.inf)
    for lab, eq in equilibria(beam, alpha_deg, pstar, N=N):
        d = float(np.max(np.abs(eq - th)))
        if d < best[1]:
            best = (lab, d)
    return best
