"""The sweep table read back before a resume, checked column by column: a table whose rows
were duplicated, shortened or garbled, whose columns were deleted or hold text where numbers
belong, is refused in one line naming the file and the column, never resumed as a partial
sweep (its rows would be kept as if finished)."""

from __future__ import annotations

import numpy as np

from .cell import _INT, _TEXT, COLUMNS

__all__ = ["table_problem", "NEWER"]

#: columns added after the first tables were written: an older table lacks them and resumes
#: with them read as not recorded
NEWER = ("accuracy_target",)
STATUSES = ("done", "failed")


def _text(col) -> list[str] | None:
    """A text column as a list of str, or None when it is not text."""
    if isinstance(col, str):
        return None
    vals = list(np.atleast_1d(np.asarray(col, dtype=object))) if not isinstance(col, list) \
        else col
    out = []
    for v in vals:
        if isinstance(v, bytes):
            v = v.decode("utf-8", "replace")
        if not isinstance(v, str):
            return None
        out.append(v)
    return out


def table_problem(t: dict) -> str | None:
    """Why the tree ``t`` read from a sweep table cannot be resumed, or None."""
    cells = t.get("cells")
    if not isinstance(cells, dict):
        return "/cells is not the group of the table's columns"
    hashes = _text(cells.get("hash", []))
    if hashes is None or not isinstance(cells.get("hash"), list | np.ndarray):
        return "/cells/hash is not a column of text"
    n = len(hashes)
    for c in COLUMNS:
        if c not in cells:
            if c in NEWER:
                continue
            return f"/cells/{c} is missing (a sweep table holds every column of docs/sweeps.md)"
        col = cells[c]
        if isinstance(col, dict):
            return f"/cells/{c} is a group, not a column"
        if c in _TEXT:
            vals = _text(col)
            if vals is None:
                return f"/cells/{c} holds {np.asarray(col).dtype}, not text"
        else:
            arr = np.asarray(col)
            if arr.ndim != 1 or not (np.issubdtype(arr.dtype, np.number)
                                     or np.issubdtype(arr.dtype, np.bool_)):
                return f"/cells/{c} holds {arr.dtype} of shape {arr.shape}, not a column of numbers"
            vals = arr
            if c in _INT and not (np.isfinite(arr).all() and (arr == np.round(arr)).all()):
                return f"/cells/{c} holds values that are not integers"
        if len(vals) != n:
            return f"/cells/{c} has {len(vals)} rows, /cells/hash {n}"
    status = _text(cells["status"])
    bad = [s for s in status if s not in STATUSES]
    if bad:
        return (f"/cells/status holds {bad[0]!r} (allowed: {', '.join(STATUSES)})")
    if len(set(hashes)) < n:
        dup = next(h for h in hashes if hashes.count(h) > 1)
        return f"/cells/hash holds cell {dup} {hashes.count(dup)} times (each cell once)"
    done = t.get("@attrs", {}).get("n_finished")
    if done is not None and int(done) != n:
        return f"its n_finished attribute says {done} rows, /cells holds {n}"
    return None
