"""The user-mistake exception of scenarios and what its messages share; imports nothing of
hmdyn, so both the scenario schema and the key paths (:mod:`hmdyn.keypath`) build on it."""

from __future__ import annotations

import difflib

__all__ = ["ScenarioError", "closest"]


class ScenarioError(ValueError):
    """A user mistake in a scenario; ``str()`` is the complete one-line message."""


def closest(word, options) -> str:
    """``"; did you mean X?"`` for the option nearest a misspelt ``word``, else ``""``."""
    if not isinstance(word, str | int | float) or len(str(word)) > 100:
        return ""
    m = difflib.get_close_matches(str(word), [str(o) for o in options], n=1, cutoff=0.5)
    return f"; did you mean {m[0]}?" if m else ""
