"""Labels by birth: the branches of a beam with a programmed magnetization.

The paper's labels B1..B5 name the branches of its uniform beam by what they are (Figs. 5-7).
A programmed beam has other branches, so :func:`label_by_birth` names them by how each is
born as P* grows along the window (:mod:`hmdyn.model.labels`):

- every traced curve is cut at its folds into pieces along which P* only grows or only falls;
- a piece is born at its lower-P* end: the straight beam at P = 0 (``R``), a fold where P*
  turns back up (two pieces are born there, ``F<k>a`` with fewer unstable eigenvalues and
  ``F<k>b``), or a pitchfork (``P<k>+`` and ``P<k>-``, by the sign of theta_L);
- the births are numbered k = 1, 2, ... in order of P* (births at the same P* within 1e-9,
  mirror images at a symmetric angle, by theta_L, larger first);
- a fold where P* turns back down is where two pieces end (listed under /folds with them).

Each branch is stored from its birth upward, like the paper's branches.
"""

from __future__ import annotations

from ..model.labels import REST, fold_label, pitchfork_label
from ..model.physics import P_to_pstar
from .branches import BranchDiagram, _add, _cp_object, _fold_point
from .continuation import ContinuationError

__all__ = ["label_by_birth"]

#: births whose P differ by less than this (relative) are ordered by theta_L, not by P
_SAME_P = 1e-9


def _pieces(sys_, ci: int, kind: str, c):
    """The curve ``c`` (number ``ci``, of ``kind``) cut at its folds: ``[(points, lo, hi)]``
    with each end ``("start", kind, ci)``, ``("end", ci)`` or ``("fold", (ci, j), cp)``."""
    folds = sorted((cp for cp in c.critical if cp["kind"] == "fold"), key=lambda f: f["index"])
    ends = [("start", kind, ci)] + [("fold", (ci, j), f) for j, f in enumerate(folds)]
    ends.append(("end", ci))
    cuts = [0] + [f["index"] for f in folds] + [len(c.points)]
    out = []
    for j in range(len(cuts) - 1):
        pts = list(c.points[cuts[j]:cuts[j + 1]])
        if j > 0:
            pts.insert(0, _fold_point(sys_, folds[j - 1]))
        if j < len(folds):
            pts.append(_fold_point(sys_, folds[j]))
        a, b = ends[j], ends[j + 1]
        if pts[0].lam > pts[-1].lam:  # store from the lower end up
            pts, a, b = pts[::-1], b, a
        out.append((pts, a, b))
    return out


def _birth_of(end, curves) -> tuple | None:
    """The key of the birth at a piece's lower end, ``"rest"``, or None (born nowhere)."""
    if end[0] == "fold":
        return ("fold", end[1])
    if end[0] == "start" and end[1] == "P0":
        return "rest"
    if end[0] == "start" and end[1] == "PF":
        return ("pf", float(curves[end[2]][1].origin["lam"]))
    return None


def label_by_birth(diag: BranchDiagram, sys_, curves) -> BranchDiagram:
    """Label the traced ``curves`` (``[(kind, Curve), ...]``: ``"P0"`` through P = 0 first,
    ``"PF"`` born in a pitchfork, with ``.origin``; ``"F"`` traced down from P*_max) by
    birth (module docstring), and collect their critical points."""
    births: dict = {}
    deaths: dict = {}
    for ci, (kind, c) in enumerate(curves):
        for pts, lo, hi in _pieces(sys_, ci, kind, c):
            key = _birth_of(lo, curves)
            if key is None:
                raise ContinuationError(
                    f"a branch traced at P* = {P_to_pstar(pts[0].lam, diag.beam.S):.6g} is "
                    "born nowhere in the window (no fold, pitchfork or P = 0 at its lower end)")
            entry = births.setdefault(key, {"pieces": [], "cp": lo[2] if lo[0] == "fold"
                                            else None, "P": pts[0].lam})
            entry["pieces"].append(pts)
            if hi[0] == "fold":
                deaths.setdefault(hi[1], {"cp": hi[2], "labels": []})["labels"].append(pts)
    rest = births.pop("rest", None)
    if rest is None:
        raise ContinuationError("no branch through the straight beam at P = 0 was traced")
    named: dict[int, str] = {}  # id(piece) -> label
    _add(diag, sys_, REST, rest["pieces"][0])
    named[id(rest["pieces"][0])] = REST
    tipE = sys_.grid.E[-1]
    pitchforks = {float(cp["lam"]): cp for cp in curves[0][1].critical
                  if cp["kind"] == "bifurcation"}
    for k, (key, entry) in enumerate(_ordered(births, tipE), 1):
        if key[0] == "fold":
            labels = _fold_halves(entry["pieces"], k)
            cp = _cp_object(sys_, diag.beam, diag.alpha_deg, entry["cp"], "fold")
        else:
            labels = [pitchfork_label(k, tipE @ p[1].u > 0) for p in entry["pieces"]]
            cp = _cp_object(sys_, diag.beam, diag.alpha_deg, pitchforks[key[1]], "pitchfork")
            cp.branches = (REST,)
        diag.critical.append(cp)
        for lab, pts in zip(labels, entry["pieces"], strict=True):
            if lab in diag.branches:
                raise ContinuationError(f"two branches would both be {lab}")
            _add(diag, sys_, lab, pts, [cp])
            named[id(pts)] = lab
    for d in deaths.values():
        cp = _cp_object(sys_, diag.beam, diag.alpha_deg, d["cp"], "fold")
        cp.branches = tuple(named[id(p)] for p in d["labels"] if id(p) in named)
        diag.critical.append(cp)
    used = {float(c.P) for c in diag.critical if c.kind == "pitchfork"}
    for lam, pf in pitchforks.items():  # a pitchfork where branches end, none are born
        if float(lam) not in used:
            cp = _cp_object(sys_, diag.beam, diag.alpha_deg, pf, "pitchfork")
            cp.branches = (REST,)
            diag.critical.append(cp)
    diag.critical.sort(key=lambda c: c.P)
    return diag


def _ordered(births: dict, tipE) -> list:
    """The births ``(key, entry)`` in order of P; births whose P agree to :data:`_SAME_P`
    (mirror images at a symmetric angle) by theta_L, larger first, so that round-off in P
    cannot swap two."""
    items = sorted(births.items(), key=lambda kv: kv[1]["P"])
    groups: list[list] = []
    for kv in items:
        if groups and kv[1]["P"] - groups[-1][0][1]["P"] <= _SAME_P * max(1.0, kv[1]["P"]):
            groups[-1].append(kv)
        else:
            groups.append([kv])

    def thl(kv):
        return max(float(tipE @ p[min(1, len(p) - 1)].u) for p in kv[1]["pieces"])

    return [kv for g in groups for kv in sorted(g, key=lambda kv: -thl(kv))]


def _fold_halves(pieces, k: int) -> list[str]:
    """``F<k>a`` for the piece with fewer unstable eigenvalues just past the fold, ``F<k>b``
    for the other (they differ by one: the continuation checks it)."""
    if len(pieces) != 2:
        raise ContinuationError(f"{len(pieces)} branches are born in one fold (two expected)")
    n = [p[min(1, len(p) - 1)].n_neg for p in pieces]
    if abs(n[0] - n[1]) != 1:
        raise ContinuationError(f"the halves of a fold have {n[0]} and {n[1]} unstable "
                                "eigenvalues (they must differ by one)")
    return [fold_label(k, n[i] < n[1 - i]) for i in range(2)]
