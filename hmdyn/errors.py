"""The user-mistake exception of scenarios and what every one-line message shares; imports
nothing of hmdyn, so every layer (the scenario schema, the key paths, the result sets) builds
on it."""

from __future__ import annotations

import difflib
import unicodedata

__all__ = ["ScenarioError", "closest", "one_line"]

#: the Unicode categories escaped in a one-line message (control, format, surrogate,
#: line and paragraph separators)
_BAD_CATEGORIES = {"Cc", "Cf", "Cs", "Zl", "Zp"}


class ScenarioError(ValueError):
    """A user mistake in a scenario; ``str()`` is the complete one-line message."""


def closest(word, options) -> str:
    """``"; did you mean X?"`` for the option nearest a misspelt ``word``, else ``""``."""
    if not isinstance(word, str | int | float) or len(str(word)) > 100:
        return ""
    m = difflib.get_close_matches(str(word), [str(o) for o in options], n=1, cutoff=0.5)
    return f"; did you mean {m[0]}?" if m else ""


def one_line(text: str) -> str:
    """``text`` with its control and format characters escaped (a file name with a newline in
    it must not split a one-line message)."""
    return "".join(ch.encode("unicode_escape").decode("ascii")
                   if unicodedata.category(ch) in _BAD_CATEGORIES else ch for ch in text)
