"""What the analyses' ``validate`` hooks share: the one-line refusal and the rules of the field
keys that several analyses read (a P* window, the angles).

Light on purpose: it imports no computation, so :func:`hmdyn.scenario.loads` can run every
analysis's checks before any work starts.
"""

from __future__ import annotations

import math

from ..errors import ScenarioError
from ..outputs import one_line

__all__ = ["refuse", "angles_given", "field_window"]


def refuse(sc, path: str, msg: str):
    """Raise the one-line :class:`~hmdyn.errors.ScenarioError` ``<file>: <key path>: <msg>``
    (the form of every scenario message)."""
    raise ScenarioError(one_line(f"{sc.source}: {path}: {msg}"))


def angles_given(sc) -> None:
    """``field.alpha_deg`` must be given (the static analyses trace at its angles)."""
    if not sc.alphas_deg:
        refuse(sc, "field.alpha_deg", "missing required key")


def field_window(sc, open_ended: bool = False) -> None:
    """The field of a static analysis over a P* window (branches, family, verify): one of
    ``field.pstar``, ``field.P`` or ``beam.physical.Ba`` (none when ``open_ended``: a family
    that stops at a fraction of its limit), its upper end finite and > 0, and the angles."""
    f = sc.data.get("field", {})
    if f.get("pstar") and f.get("P"):
        refuse(sc, "field", "give only one of pstar, P")
    has_field = f.get("pstar") or f.get("P") or (sc.physical and sc.physical.Ba)
    if not has_field and not open_ended:
        refuse(sc, "field.pstar", "missing: give pstar, P, or beam.physical.Ba"
               + (" (or family.stop_fraction)" if sc.analysis == "family" else ""))
    angles_given(sc)
    if not has_field:
        return
    hi = sc.pstar_window()[1]
    if not hi > 0:
        refuse(sc, "field.pstar", f"the upper end must be > 0 (got {hi:g})")
    if not math.isfinite(hi):
        where = "field.P" if f.get("P") else "field.pstar" if f.get("pstar") else "beam.physical"
        refuse(sc, where, f"gives P* = {hi:g} (allowed: a finite number)")
