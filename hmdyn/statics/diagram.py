"""Every static branch at one field angle, labelled B1.. as in the paper's Figs. 5-7.

Branch labels:

- alpha = 180 deg: B1 is the straight beam; the first pitchfork (Eq. 26, n = 1) emits B2
  (theta_L > 0) and B3 (theta_L < 0); the second (n = 3) emits B4 (theta_L > 0) and B5.
- alpha in (0, 180) deg: B2 is the branch connected to P = 0 (theta_L rises toward alpha). The
  first fold gives birth to B1 and B3, told apart by what they are: B1 is the half with one
  more unstable eigenvalue (near 180 deg the near-straight unstable equilibrium, on the side of
  increasing theta_L), B3 the stable half (theta_L falling toward -2 pi + alpha). The second
  fold gives birth to B4 (the half with fewer unstable eigenvalues, increasing-theta_L side)
  and B5. Further curves get B6, B7, ... in the order of their folds (upper half first).
- alpha in (180, 360) deg: the mirror image (theta -> -theta) of 360 deg - alpha.
- alpha = 0: the straight beam is B2 (it is connected to P = 0 and never loses stability).

A beam with a programmed magnetization gets labels by birth instead (R, F<k>a/b, P<k>+/-:
:mod:`hmdyn.statics.birth`); at alpha in (180, 360) deg it is the mirror image of the beam
with the mirrored profile at 360 deg - alpha.

The paper's own method (shooting, :mod:`hmdyn.statics.shooting`) seeds the branches (every
equilibrium at the top of the window) and checks the result (:func:`_completeness`).
"""

from __future__ import annotations

import numpy as np

from ..model.collocation import (
    DEFAULT_N,
    Collocation,
    normalize_alpha_deg,
)
from ..model.physics import Beam, P_to_pstar, deg_text, pstar_to_P
from . import shooting
from .birth import label_by_birth
from .branches import (
    BranchDiagram,
    _add,
    _correct_on_plane,
    _cp_object,
    _fold_point,
    _generic,
    _same,
    _system,
    symmetric_field,
)
from .continuation import ContinuationError, Curve, Point, newton, stability, trace
from .tracing import _rest_branch

__all__ = ["branch_diagram"]


def _shot_shape(sys_: Collocation, s: float, P: float) -> np.ndarray:
    """theta at the grid's nodes of the shot ``s`` (RK4, cubic Hermite interpolation)."""
    sh = shooting.shoot(s, P, sys_.alpha, sys_.beam, max(200, int(40 * np.sqrt(abs(P)))))
    from scipy.interpolate import CubicHermiteSpline

    return CubicHermiteSpline(sh.zeta, sh.theta[:, 0], sh.dtheta[:, 0])(sys_.grid.zeta)


def _seed_from_shot(sys_: Collocation, s: float, P: float, th=None) -> np.ndarray | None:
    """Collocation equilibrium from a shooting root ``s`` (interpolate, then Newton polish)."""
    th = _shot_shape(sys_, s, P) if th is None else th
    try:
        return newton(sys_, sys_.grid.interior(th), P)
    except (ContinuationError, np.linalg.LinAlgError):
        return None



def _trace_window(sys_: Collocation, u0, P0, sign, pmin, pmax, h_max):
    n = sys_.n
    return trace(sys_, u0, P0, (np.zeros(n), sign), lam_min=pmin, lam_max=pmax, h0=h_max / 4,
                 h_max=h_max, max_points=4000, generic=_generic(sys_))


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

    Raises
    ------
    ContinuationError
        One line naming the angle, the window, what is missing and what to try, when even the
        finest steps give an incomplete diagram.

    Notes
    -----
    Algorithm: (1) continue from the straight beam at P = 0; (2) at alpha = 0/180 deg detect the
    pitchforks on the straight beam (sign changes of the second-variation eigenvalues), locate
    them on the Werner-Spence system and switch branches along the null vector; (3) find every
    equilibrium at P*_max by the paper's shooting (:func:`hmdyn.statics.shooting.scan`) and
    continue each one not yet on a traced curve down through its folds until it leaves the
    window; (4) split the curves at their folds and label the halves (module docstring);
    (5) check the result against the shooting scan at P*_max (:func:`_completeness`: every
    equilibrium found there is the end of exactly one branch, with shooting's count of unstable
    eigenvalues). An incomplete diagram is traced again with 4x and 16x finer steps
    (:data:`DIAGRAM_REFINE`); the continuation itself retries steps that jump between branches
    (:func:`hmdyn.statics.continuation.trace`).
    """
    a_deg = normalize_alpha_deg(alpha_deg)
    if a_deg > 180.0:  # the mirror image (a programmed magnetization mirrored too)
        d = branch_diagram(beam.mirrored(), 360.0 - a_deg, pstar_max, N=N,
                           points_per_branch=points_per_branch)
        out = BranchDiagram(a_deg, beam, N, pstar_max)
        out.branches = {k: b.mirrored(a_deg) for k, b in d.branches.items()}
        out.critical = [c.mirrored(a_deg) for c in d.critical]
        return out
    if not pstar_max > 0:
        raise ValueError(f"pstar_max must be > 0, got {pstar_max!r}")
    problem = ""
    seeds: list = []  # the shooting roots at the window's top: one scan for all attempts
    for refine in DIAGRAM_REFINE:
        try:
            diag, problem = _diagram_once(beam, a_deg, pstar_max, N, points_per_branch * refine,
                                          seeds)
        except ContinuationError as exc:
            problem = str(exc)
            continue
        if not problem:
            return diag
    raise ContinuationError(_incomplete_message(a_deg, pstar_max, N, problem))


#: step refinements (times ``points_per_branch``) tried in turn until a diagram is complete
DIAGRAM_REFINE = (1, 4, 16)


def _incomplete_message(a_deg: float, pstar_max: float, N: int, problem: str) -> str:
    """The one-line refusal of a diagram that stays incomplete at the finest steps."""
    problem = problem.rstrip(".").replace("\n", " ")
    off = min(abs(a_deg - 180.0), a_deg)
    if 0.0 < off < 0.1:
        advice = (f"alpha is {off:.3g} deg from a symmetric angle, where the imperfect pitchfork "
                  "is sharp: use exactly 0 or 180 deg, an angle farther away, or a larger N")
    else:
        advice = "try a larger N or a P* window that does not end at a fold"
    return (f"the branch diagram at alpha = {deg_text(a_deg)} deg for P* <= {pstar_max:.6g} "
            f"(N = {N}) is incomplete even with {DIAGRAM_REFINE[-1]}x finer steps: {problem}; "
            f"{advice}")


def _diagram_once(beam: Beam, a_deg: float, pstar_max: float, N: int,
                  points_per_branch: int, memo: list) -> tuple[BranchDiagram, str]:
    """One attempt of :func:`branch_diagram` at ``a_deg`` in [0, 180]: ``(diagram, problem)``,
    ``problem`` empty when the diagram passed :func:`_completeness`. ``memo`` holds the
    shooting seeds once a first attempt has found them (they do not depend on the steps)."""
    alpha = np.radians(a_deg)
    pmax = float(pstar_to_P(pstar_max, beam.S))
    sys_ = _system(beam, N, alpha, pmax)
    n = sys_.n
    symmetric = symmetric_field(beam, alpha)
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
                u0 = _correct_on_plane(sys_, u0, cp["lam"], v)
                cur = trace(sys_, u0[0], u0[1], (sgn * v, 0.0), lam_min=0.0, lam_max=pmax,
                            h0=h_max / 10, h_max=h_max, max_points=4000)
                # prepend the pitchfork itself so the branch starts where it is born
                curves.append(("PF", _with_origin(sys_, cur, cp)))
    # (3) seeds at P*_max from the paper's shooting method: every root of the scan, polished
    # on the collocation (a root that does not polish is kept as None: the check reports it)
    if not memo:
        memo.append(_shooting_seeds(sys_, pmax))
    seeds = memo[0]

    def on_traced(u):
        for _, c in curves:
            for p in (c.points[0], c.points[-1]):
                if abs(p.lam - pmax) < 1e-9 * pmax and _same(p.u, u):
                    return True
        return False

    done: list[np.ndarray] = []
    for _, u, _ in seeds:
        if u is None or on_traced(u) or any(_same(u, q) for q in done):
            continue
        done.append(u)
        cur = _trace_window(sys_, u, pmax, -1.0, 0.0, pmax, h_max)
        if cur.exit == "lam_min" and cur.points[-1].lam <= 1e-12:
            continue  # the P = 0 curve again: the check finds whether B2 really ends there
        curves.append(("F", cur))

    diag = _label(BranchDiagram(a_deg, beam, N, pstar_max), sys_, curves, symmetric)
    return diag, _completeness(diag, sys_, pmax, seeds)


def _shooting_seeds(sys_: Collocation, pmax: float) -> list[tuple[float, np.ndarray | None, bool]]:
    """``[(s, u, resolved), ...]``: the roots ``s`` of the shooting scan at ``pmax``, the
    collocation equilibrium each polishes to (``None`` where it does not), and whether the grid
    resolves the shooting shape (Chebyshev tail below :data:`UNDER_RESOLVED`).

    A guess that does not polish on the collocation is first polished by shooting itself
    (:func:`hmdyn.statics.shooting.solve`); a guess shooting cannot polish either is no equilibrium
    found by shooting (at large P the coarse scan's residual is inaccurate and may change sign
    where there is no root) and is left out.
    """
    beam, alpha = sys_.beam, sys_.alpha
    out = []
    guesses, lo, hi = shooting.scan(pmax, alpha, beam, brackets=True)
    if not beam.uniform and guesses.size:
        # a profile's folds can be sharp (theta_L moving by tens of rad per unit s): a coarse
        # guess's shape polishes on the collocation to the neighbouring root, so the guesses
        # are polished by shooting inside their brackets first (a failed one is no root)
        # (at the seeds' own resolution, max(200, 40 sqrt(P)) steps: Newton on the collocation
        # polishes them)
        guesses = shooting.solve_bracketed(pmax, alpha, beam, guesses, lo, hi, tol=1e-10,
                                           n_steps=max(200, int(40 * np.sqrt(abs(pmax)))))
        guesses = guesses[np.isfinite(guesses)]
    for g in guesses:
        th = _shot_shape(sys_, g, pmax)
        u = _seed_from_shot(sys_, g, pmax, th)
        if u is None:
            try:
                g = float(shooting.solve(pmax, alpha, beam, float(g)))
            except RuntimeError:
                continue
            th = _shot_shape(sys_, g, pmax)
            u = _seed_from_shot(sys_, g, pmax, th)
        out.append((float(g), u, sys_.grid.tail(th) < UNDER_RESOLVED))
    return out


#: Chebyshev tail of a shooting equilibrium's shape above which the grid does not resolve it and
#: it is not compared with the collocation (1.5e-7 at N = 24, P* = 0.02 puts the collocation's
#: theta'(0) 1e-5 off shooting's, far inside the scan spacing)
UNDER_RESOLVED = 1e-6


def _completeness(diag: BranchDiagram, sys_: Collocation, pmax: float, seeds) -> str:
    """What is wrong with ``diag`` at the top of its window, judged by shooting ('' if nothing).

    Every root ``s`` of the shooting scan at ``P = pmax`` (:func:`hmdyn.statics.shooting.scan`, an
    independent count of the equilibria) must polish to its own equilibrium, which must be the
    end of exactly one traced branch, with the number of unstable eigenvalues that shooting
    gives it (:func:`hmdyn.statics.shooting.morse_index`, the Jacobi field's focal points). No two
    branches may end on one equilibrium. Branch ends that the scan missed (roots closer than
    its spacing) are not an error, and equilibria whose shape the grid does not resolve
    (Chebyshev tail of the shooting shape above :data:`UNDER_RESOLVED`) are not judged: at
    P* = 0.1, N = 16 Newton from them lands on spurious grid solutions. Choose N by
    :func:`auto_N` or the accuracy target.
    """
    grid = sys_.grid
    ends = []  # (label, u, n_unstable) of every branch end at pmax
    for lab, b in diag.branches.items():
        for k in {0, len(b.P) - 1}:
            if abs(b.P[k] - pmax) < 1e-9 * pmax:
                ends.append((lab, grid.interior(b.theta[k]), int(b.n_unstable[k])))
    for i, (la, ua, _) in enumerate(ends):
        for lb, ub, _ in ends[i + 1:]:
            if _same(ua, ub):
                return (f"{la} and {lb} end on the same equilibrium at theta_L = "
                        f"{grid.E[-1] @ ua:+.6g}")
    if not seeds:
        return ""
    sb = shooting.s_bound(pmax, diag.beam)
    spacing = 2.0 * sb / max(1200, int(40 * sb))  # of the scan's grid (shooting.scan)
    seeds = [(g, u) for g, u, resolved in seeds if resolved]
    polished = [u for _, u in seeds if u is not None]
    s_col = np.array([(grid.D @ grid.full(u))[0] for u in polished])
    # stability of shooting's own roots (the scan's guesses: the index is robust to their
    # error, a focal point moves with s only near a fold)
    s_root = np.array([g for g, u in seeds if u is not None])
    index = shooting.morse_index(s_root, pmax, sys_.alpha, diag.beam) if polished else []
    j = 0
    for g, u in seeds:
        if u is None:
            return (f"the equilibrium found by shooting at theta'(0) = {g:.6g} does not "
                    f"converge on the collocation at N = {grid.N}")
        thL = float(grid.E[-1] @ u)
        if any(_same(u, q) for q in polished[:j]):
            # two brackets of the scan polish to one root: at large P the coarse scan's residual
            # changes sign more than once near a root (roots closer than the scan spacing are
            # beyond it anyway, shooting.scan); the equilibrium is checked once
            j += 1
            continue
        on = [(lab, nu) for lab, ue, nu in ends if _same(ue, u)]
        if len(on) != 1:
            return (f"the equilibrium at theta_L = {thL:+.6g} (found by shooting) lies on "
                    f"{len(on) or 'no'} traced branch{'es' if len(on) != 1 else ''}")
        if on[0][1] != index[j]:
            return (f"{on[0][0]} at theta_L = {thL:+.6g} has {on[0][1]} unstable eigenvalues, "
                    f"shooting gives {index[j]}")
        if abs(s_col[j] - g) > 2.0 * spacing:  # Newton left the scan's bracket
            return (f"the shooting root at theta'(0) = {g:.6g} converged to another "
                    f"equilibrium (theta'(0) = {s_col[j]:.6g})")
        j += 1
    return ""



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



def _label(diag: BranchDiagram, sys_: Collocation, curves, symmetric: bool) -> BranchDiagram:
    """Label the traced ``curves`` (``[(kind, Curve), ...]``, the curve through P = 0 first;
    kinds ``"PF"`` pitchfork-born, ``"F"`` traced down from P*_max) as the module docstring
    says, and collect their critical points."""
    beam, a_deg = diag.beam, diag.alpha_deg
    if not beam.uniform:  # a programmed magnetization: labels by birth
        return label_by_birth(diag, sys_, curves)
    # the curve through P = 0
    _, c0 = curves[0]
    if symmetric:
        next_label = _label_symmetric(diag, sys_, c0, [c for kind, c in curves if kind == "PF"])
    else:
        _add(diag, sys_, "B2", c0.points)
        next_label = 6
        for cp in c0.critical:
            if cp["kind"] == "fold":
                diag.critical.append(_cp_object(sys_, beam, a_deg, cp, "fold"))
    _label_fold_curves(diag, sys_, [c for kind, c in curves if kind == "F"], symmetric,
                       next_label)
    diag.critical.sort(key=lambda c: c.P)
    return diag


def _label_symmetric(diag: BranchDiagram, sys_: Collocation, c0: Curve, pf_curves) -> int:
    """At 0/180 deg: the straight beam ``c0`` (B1 at 180 deg, B2 at 0) and the halves born in
    its pitchforks, paired by pitchfork (B2/B3, then B4/B5); returns the next free label."""
    beam, a_deg = diag.beam, diag.alpha_deg
    tipE = sys_.grid.E[-1]
    lab0 = "B1" if abs(a_deg - 180.0) < 1e-12 else "B2"
    pf_cps = [_cp_object(sys_, beam, a_deg, c, "pitchfork")
              for c in c0.critical if c["kind"] == "bifurcation"]
    _add(diag, sys_, lab0, c0.points, pf_cps)
    diag.critical.extend(pf_cps)
    pf_curves = sorted(pf_curves, key=lambda c: (c.origin["lam"], -np.sign(tipE @ c.points[1].u)))
    next_label = 2
    for i in range(0, len(pf_curves), 2):
        pair = pf_curves[i : i + 2]
        cp_obj = min(pf_cps, key=lambda c, p=pair[0]: abs(c.P - p.origin["lam"]))
        for c in pair:
            up = tipE @ c.points[1].u > 0
            lab = f"B{next_label if up else next_label + 1}"
            if lab in diag.branches:  # should not happen; keep both
                lab = f"B{next_label + 1 if up else next_label}"
            _add(diag, sys_, lab, c.points, [cp_obj])
        next_label += 2
    return next_label


def _lowest_fold(c: Curve) -> float:
    fl = [cp["lam"] for cp in c.critical if cp["kind"] == "fold"]
    return min(fl) if fl else np.inf


def _label_fold_curves(diag: BranchDiagram, sys_: Collocation, fold_curves, symmetric: bool,
                       k_extra: int) -> None:
    """Split each curve born in folds at its lowest fold and label the halves: off 0/180 deg
    B1/B3 and B4/B5 by their unstable counts, then (and at 0/180 deg) ``B{k_extra}``, ..."""
    beam = diag.beam
    tipE = sys_.grid.E[-1]
    labels_nonsym = [("B1", "B3"), ("B4", "B5")]
    for j, c in enumerate(sorted(fold_curves, key=_lowest_fold)):
        folds = [cp for cp in c.critical if cp["kind"] == "fold"]
        if not folds:  # a curve from P*_max that never folds back is not explained: refuse
            p = c.points[-1]
            raise ContinuationError(
                f"the curve traced down from the equilibrium at theta_L = "
                f"{tipE @ c.points[0].u:+.6g} has no fold in the window (it ended at "
                f"P* = {P_to_pstar(p.lam, beam.S):.6g}, {c.exit})")
        cp_objs = [_cp_object(sys_, beam, diag.alpha_deg, cp, "fold") for cp in folds]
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
            # by what the halves are: the two points bracketing the fold differ by one unstable
            # eigenvalue (continuation checks it); B1 is the unstable half of the first fold
            # (the near-straight one near 180 deg), B3 the stable one; at the second fold B4
            # has the fewer unstable eigenvalues, B5 the more (physics.md, Figs. 5-7)
            n_a, n_b = c.points[idx].n_neg, c.points[idx - 1].n_neg
            if abs(n_a - n_b) != 1:
                raise ContinuationError(
                    f"the halves of the fold at P* = {P_to_pstar(folds[main]['lam'], beam.S):.8g}"
                    f" have {n_b} and {n_a} unstable eigenvalues (they must differ by one)")
            more, fewer = (pts_a, pts_b) if n_a > n_b else (pts_b, pts_a)
            if j == 0:
                (lu, upper), (ll, lower) = ("B1", more), ("B3", fewer)
            else:
                (lu, upper), (ll, lower) = ("B4", fewer), ("B5", more)
        else:
            lu, ll = f"B{k_extra}", f"B{k_extra + 1}"
            k_extra += 2
        _add(diag, sys_, lu, [fold_pt] + upper, [cp_objs[main]])
        _add(diag, sys_, ll, [fold_pt] + lower, [cp_objs[main]])
