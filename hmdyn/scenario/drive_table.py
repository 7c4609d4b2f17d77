"""The tabulated drive of ``field.table``: a CSV file read with the care of a scenario file
(bounded size and rows, UTF-8, every value checked), each mistake one line naming the file,
the row and the column; converted to tau and P* with the scenario's ``beam.physical`` where
its columns are in SI.

The file: a header naming the columns, then one row per sample; ``#`` starts a comment line,
blank lines are skipped. Columns: the time (``tau``, or ``t_s`` in seconds), ``alpha_deg``, and
the field strength (``pstar``, or ``Ba_T`` / ``Ba_mT``). The first row is at time 0, the times
increase strictly. Read by the pre-flight (``hmdyn check`` reports its mistakes) and again
when the run builds its field program (:func:`hmdyn.scenario.resolve.field_program`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
from pathlib import Path

import numpy as np

from ..errors import ScenarioError, one_line
from ..errors import closest as _closest
from .scenario_type import Scenario
from .sections import pstar_of, tau_of
from .yamlread import decode, excerpt

__all__ = ["read_table", "table_path", "MAX_TABLE_BYTES", "MAX_TABLE_ROWS", "COLUMNS"]

#: largest table file read (a million rows of three numbers fit in about 60 MB)
MAX_TABLE_BYTES = 64 * 2**20
#: most samples a table may hold
MAX_TABLE_ROWS = 1_000_000
#: the columns a table may have, by quantity: one of each
COLUMNS = {"time": ("tau", "t_s"), "angle": ("alpha_deg",), "strength": ("pstar", "Ba_T", "Ba_mT")}


def table_path(sc: Scenario) -> Path:
    """The file of ``field.table``, relative to the scenario's folder."""
    p = Path(sc.field.table)
    return p if p.is_absolute() else Path(sc.base_dir) / p


def _fail(where: str, msg: str):
    raise ScenarioError(one_line(f"{where}: {msg}"))


def _text(path: Path, where: str) -> str:
    try:
        if not path.exists():
            _fail(where, "no such file")
        if not path.is_file():
            _fail(where, "is a folder or not a regular file (give a CSV file)")
        size = path.stat().st_size
        if size > MAX_TABLE_BYTES:
            _fail(where, f"{size} bytes (allowed: at most {MAX_TABLE_BYTES} for a table)")
        data = path.read_bytes()
    except PermissionError:
        _fail(where, "cannot read it (permission denied)")
    except OSError as exc:
        _fail(where, f"cannot read it ({exc.strerror})")
    try:
        return decode(data, "the file")
    except ScenarioError as exc:
        _fail(where, str(exc))


def _header(row: list[str], where: str, line: int) -> dict[str, int]:
    names = [c.strip() for c in row]
    allowed = [c for group in COLUMNS.values() for c in group]
    for j, c in enumerate(names):
        if c not in allowed:
            _fail(where, f"line {line} (the header), column {j + 1}: {excerpt(c)} is not a column"
                  f"{_closest(c, allowed)} (allowed: {', '.join(allowed)})")
        if names.count(c) > 1:
            _fail(where, f"line {line} (the header): column {c} is named twice")
    cols = {}
    for group in COLUMNS.values():
        given = [c for c in group if c in names]
        if len(given) != 1:
            _fail(where, f"line {line} (the header): give exactly one of {', '.join(group)}"
                  + (f" (got {', '.join(given)})" if given else ""))
        cols[given[0]] = names.index(given[0])
    return cols


def _rows(text: str, where: str):
    """``(columns, values (n, 3) in the header's time, angle, strength order, line numbers)``."""
    cols, vals, lines = None, [], []
    reader = csv.reader(io.StringIO(text))
    for row in reader:
        line = reader.line_num
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        if cols is None:
            cols = _header(row, where, line)
            width = len(row)
            continue
        if len(row) != width:
            _fail(where, f"row {len(vals) + 1} (line {line}): {len(row)} values, the header "
                  f"names {width} columns")
        if len(vals) >= MAX_TABLE_ROWS:
            _fail(where, f"more than {MAX_TABLE_ROWS} rows (allowed: at most {MAX_TABLE_ROWS})")
        out = []
        for name, j in cols.items():
            try:
                x = float(row[j])
            except ValueError:
                x = math.nan
            if not math.isfinite(x):
                _fail(where, f"row {len(vals) + 1} (line {line}), column {name}: "
                      f"{excerpt(row[j].strip())} is not a finite number")
            out.append(x)
        vals.append(out)
        lines.append(line)
    if cols is None:
        _fail(where, "holds no header (a first line naming the columns, e.g. tau,alpha_deg,"
              "pstar)")
    if len(vals) < 2:
        _fail(where, f"{len(vals)} rows (allowed: at least two, the first at time 0)")
    return list(cols), np.array(vals), lines


def read_table(sc: Scenario):
    """The :class:`hmdyn.dynamics.field.DriveTable` of ``field.table``, checked, with the
    file's path and SHA-256 (its provenance). Each mistake is one line naming the file, the row
    and the column."""
    from ..dynamics.field import DriveTable

    path = table_path(sc)
    where = f"{sc.source}: field.table: {one_line(str(path))}"
    text = _text(path, where)
    names, v, lines = _rows(text, where)
    tk, _, sk = names
    phys = sc.physical
    for k in (tk, sk):
        if k in ("t_s", "Ba_T", "Ba_mT") and phys is None:
            _fail(where, f"column {k} needs beam.physical (the beam in SI units)")
        if k == "t_s" and phys.rho is None:
            _fail(where, "column t_s needs beam.physical.rho (the time unit T0)")
    t = v[:, 0]
    if t[0] != 0:
        _fail(where, f"row 1 (line {lines[0]}), column {tk}: {t[0]:g} (the first row must be at "
              f"{tk} = 0)")
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        _fail(where, f"row {i + 1} (line {lines[i]}), column {tk}: {t[i]:g} is not after the "
              f"previous row's {t[i - 1]:g} (the times must increase)")
    neg = np.nonzero(v[:, 2] < 0)[0]
    if neg.size:
        i = int(neg[0])
        _fail(where, f"row {i + 1} (line {lines[i]}), column {sk}: {v[i, 2]:g} (allowed: >= 0)")
    tau = t if tk == "tau" else tau_of(t, phys)  # the breakpoints' conversions, elementwise
    pstar = pstar_of(sk, v[:, 2], phys)
    table = DriveTable(tuple(tau), tuple(v[:, 1]), tuple(pstar), source=str(path),
                       sha256=hashlib.sha256(text.encode("utf-8")).hexdigest())
    low, i = table.lowest_pstar()
    if low < 0:
        _fail(where, f"the cubic through rows {i + 1} and {i + 2} (lines {lines[i]}, "
              f"{lines[i + 1]}) dips to P* = {low:.3g} below 0; sample the field more densely "
              "there")
    return table
