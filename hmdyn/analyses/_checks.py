"""What the analyses' ``validate`` hooks share: the one-line refusal and the rules of the field
keys that several analyses read (a P* window, the angles).

Light on purpose: it imports no computation, so :func:`hmdyn.scenario.loads` can run every
analysis's checks before any work starts.
"""

from __future__ import annotations

from ..errors import ScenarioError
from ..outputs import one_line

__all__ = ["refuse", "angles_given"]


def refuse(sc, path: str, msg: str):
    """Raise the one-line :class:`~hmdyn.errors.ScenarioError` ``<file>: <key path>: <msg>``
    (the form of every scenario message)."""
    raise ScenarioError(one_line(f"{sc.source}: {path}: {msg}"))


def angles_given(sc) -> None:
    """``field.alpha_deg`` must be given (the static analyses trace at its angles)."""
    if not sc.alphas_deg:
        refuse(sc, "field.alpha_deg", "missing required key")
