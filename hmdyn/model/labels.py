"""Branch labels: their names and their order.

Two schemes (docs/physics.md, "Branch labels"):

- the paper's beam (uniform magnetization): ``B1`` .. ``B9``, as in the paper's Figs. 5-7;
- a programmed magnetization, labels that say how each branch is born, numbered in order of
  P* along the window: ``R`` is the branch through the straight, unloaded beam (P = 0);
  ``F<k>a`` and ``F<k>b`` are the two branches born together in a fold, the k-th birth
  along the window (``a`` the one with fewer unstable eigenvalues); ``P<k>+`` and ``P<k>-``
  the two born in a pitchfork (theta_L > 0 and < 0 as they leave it).

The statics give the labels (:mod:`hmdyn.statics.diagram`); the scenario checks the ones a
file names, and the figures order and colour them by :func:`label_key`.
"""

from __future__ import annotations

import re

__all__ = ["PAPER_LABELS", "REST", "fold_label", "pitchfork_label", "is_label", "paper_label",
           "label_key", "LABELS_TEXT"]

#: the paper's labels (uniform beam)
PAPER_LABELS = tuple(f"B{k}" for k in range(1, 10))
#: the branch through the straight beam at P = 0 (programmed magnetization)
REST = "R"
#: what a scenario may name, in words (for messages and the key table)
LABELS_TEXT = "B1..B9 (uniform beam); R, F<k>a, F<k>b, P<k>+, P<k>- (beam.magnetization)"

_BIRTH = re.compile(r"^(?:R|F([1-9][0-9]*)([ab])|P([1-9][0-9]*)([+-]))$")
_PAPER = re.compile(r"^B([1-9][0-9]*)$")


def fold_label(k: int, fewer_unstable: bool) -> str:
    """The label of a branch born in the fold that is the ``k``-th birth along the window."""
    return f"F{k}{'a' if fewer_unstable else 'b'}"


def pitchfork_label(k: int, positive: bool) -> str:
    """The label of a branch born in the pitchfork that is the ``k``-th birth."""
    return f"P{k}{'+' if positive else '-'}"


def paper_label(label: str) -> bool:
    """True for ``B<k>``, a label of the paper's (uniform) beam."""
    return isinstance(label, str) and _PAPER.match(label) is not None


def is_label(label) -> bool:
    """True for any label either scheme gives."""
    return isinstance(label, str) and (paper_label(label) or _BIRTH.match(label) is not None)


def label_key(label: str) -> tuple:
    """Sort key: ``B1 < B2 < ...``; ``R`` first, then by birth (``F1a < F1b < P2+ < P2-``);
    anything else last, by name."""
    m = _PAPER.match(label)
    if m:
        return (0, int(m.group(1)), 0, label)
    m = _BIRTH.match(label)
    if m:
        if label == REST:
            return (1, 0, 0, label)
        k = m.group(1) or m.group(3)
        half = "ab+-".index(m.group(2) or m.group(4))
        return (1, int(k), half, label)
    return (2, 0, 0, label)
