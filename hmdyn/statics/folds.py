"""Critical points of Eq. 18b followed in the field angle: the fold loci (Fig. 8).

The families born in the pitchforks of Eq. 26 at alpha = 180 deg (n = 1, 3, ...) unfold into
folds off 180 deg; :func:`fold_locus` continues a fold in alpha on the Werner-Spence system and
:func:`critical_points` reads the first critical points at one angle off these loci.
"""

from __future__ import annotations

import numpy as np

from ..model.cheb import BeamGrid, interp
from ..model.collocation import (
    DEFAULT_N,
    RESOLUTION_TOL,
    Collocation,
    normalize_alpha_deg,
    pitchfork_pstar,
)
from ..model.physics import Beam, pstar_to_P
from .branches import (
    CriticalPoint,
    _correct_on_plane,
    _cp_object,
)
from .continuation import ContinuationError, locate_symmetric, solve_critical, trace

__all__ = ["critical_points", "fold_locus"]


def critical_points(beam: Beam, alpha_deg: float, count: int = 2, *, N: int = DEFAULT_N,
                    step_deg: float = 2.0) -> list[CriticalPoint]:
    """The first ``count`` critical points at one angle, however large their P*.

    Follows the families born in the pitchforks of Eq. 26 at 180 deg (n = 1, 3, 5, ...) along
    their fold loci (:func:`fold_locus`) to the requested angle. At alpha = 0 deg the straight
    beam has none (its second variation is positive definite), so the list is empty.
    """
    _uniform_only(beam, "critical_points")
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
        # 1.5 N down to a multiple of 8, and at least the next multiple of 8 (below N = 11,
        # 1.5 N rounded down is N again or less, and the loop never ended)
        new = BeamGrid(min(N_max, max(int(1.5 * grid.N) // 8 * 8, (grid.N // 8 + 1) * 8)))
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
    _uniform_only(beam, "fold_locus")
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


def _uniform_only(beam: Beam, what: str) -> None:
    """The fold loci follow the paper's pitchfork families (Eq. 26) of the uniform beam."""
    if not beam.uniform:
        raise ValueError(f"{what} follows the pitchfork families of Eq. 26 of the uniformly "
                         "magnetized beam; for a programmed magnetization the folds are those "
                         "of its branch_diagram")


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
