"""The sweep file: a base scenario and the keys to vary -> a validated :class:`Sweep` of
:class:`~hmdyn.sweep.cell.Cell` s. Every cell is built and checked like a scenario file (and
pre-flighted) before anything runs; a mistake names the cell, its values and the key."""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import closest as _closest
from ..results.outputs import name_problem
from ..scenario import SCHEMA, ScenarioError, keypath, loads, parse_yaml, read_text
from ..scenario.keypath import fail, short
from ..scenario.preflight import preflight
from ..scenario.yamlread import dump_yaml
from .cell import _TEXT, COLUMNS, Cell

__all__ = ["Sweep", "Threshold", "load_sweep", "loads_sweep", "is_sweep", "cell_of",
           "parse_threshold", "MAX_CELLS", "describe_sweep_keys"]

_TOP = ("schema", "analysis", "name", "description", "base", "sweep")
_SWEEP_KEYS = ("grid", "zip", "threshold", "save_cells", "figures", "map")
_MAP_KEYS = ("x", "lines", "y", "value", "kind", "overlay", "legend")
#: the longest a sweep may be; far above what a cluster runs in a day, it catches a typo in num
MAX_CELLS = 100_000


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its cells and how to run, store and draw them."""

    name: str
    text: str
    source: str
    base_text: str
    keys: tuple  # swept key paths, in table order
    axes: tuple  # ((key, ...), ...): the Cartesian axes, zip groups as one axis each
    cells: tuple  # Cell, ...
    save_cells: bool = False
    figures: bool = False
    map: dict = field(default_factory=dict)
    beam_S: float = 0.0
    extensible: bool = True
    #: ``sweep.threshold`` (hmdyn.sweep.threshold.Threshold): its key is the last axis, its
    #: coarse values the cells above; the bisection adds cells as the sweep runs
    threshold: object = None


# ---------------------------------------------------------------------------------------------
def is_sweep(path: str | Path) -> bool:
    """True when the file at ``path`` is a scenario document with ``analysis: sweep`` (read
    with the same bounds as a scenario; anything unreadable is left to the scenario reader,
    which says why)."""
    try:
        raw = parse_yaml(read_text(path), str(path))
    except ScenarioError:
        return False
    return isinstance(raw, dict) and raw.get("analysis") == "sweep"


def _same(v):
    """What makes two swept values one cell: numbers by value (1 and 1.0, 0.0 and -0.0 are
    one), anything else by its normalised form."""
    if isinstance(v, int | float) and not isinstance(v, bool):
        return ("number", float(v) + 0.0)  # + 0.0: -0.0 -> 0.0
    if isinstance(v, tuple):  # the values of a zip group at one position
        return tuple(_same(x) for x in v)
    return ("other", json.dumps(v, sort_keys=True, default=str))


def _distinct(source: str, where: str, vals: list) -> list:
    """``vals``, refused when two of them are one value (they would make two cells of one
    scenario: the same run twice, the table holding it twice)."""
    seen: dict = {}
    for i, x in enumerate(vals):
        k = _same(x)
        if k in seen:
            j = seen[k]
            fail(source, where, f"values {j + 1} and {i + 1} ({short(vals[j])} and {short(x)}) "
                 "are one value, so two cells would be one scenario; give each value once")
        seen[k] = i
    return vals


def _values(source: str, where: str, v) -> list:
    """A list of distinct values, or {from, to, num[, log]} -> the list."""
    vals = _listed(source, where, v)
    return _distinct(source, where, vals)


def _listed(source: str, where: str, v) -> list:
    if isinstance(v, list):
        if not v:
            fail(source, where, "an empty list (give at least one value)")
        if len(v) > MAX_CELLS:
            fail(source, where, f"{len(v)} values (allowed: at most {MAX_CELLS})")
        return list(v)
    if isinstance(v, dict):
        bad = sorted(set(v) - {"from", "to", "num", "log"})
        if bad or not {"from", "to", "num"} <= set(v):
            hint = _closest(bad[0], ["from", "to", "num", "log"]) if bad else ""
            fail(source, where, f"{short(v)} is not a list or {{from, to, num, log}}{hint}")
        for k in ("from", "to"):
            x = v[k]
            if not (isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)):
                fail(source, f"{where}.{k}", f"{short(x)} is not a finite number")
        n = v["num"]
        if not (isinstance(n, int) and not isinstance(n, bool)) or not 1 <= n <= MAX_CELLS:
            fail(source, f"{where}.num", f"{short(n)} is not allowed (allowed: an integer "
                 f"in [1, {MAX_CELLS}])")
        log = v.get("log", False)
        if not isinstance(log, bool):
            fail(source, f"{where}.log", f"{short(log)} is not allowed (allowed: true, false)")
        a, b = float(v["from"]), float(v["to"])
        if log:
            if not (a > 0 and b > 0):
                fail(source, where, f"log spacing needs from and to > 0 (got {a:g}, {b:g})")
            vals = np.geomspace(a, b, n) if n > 1 else np.array([a])
        else:
            vals = np.linspace(a, b, n) if n > 1 else np.array([a])
        return [float(x) for x in vals]
    fail(source, where, f"{short(v)} is not a list or {{from, to, num, log}}")


def _canonical(raw: dict) -> str:
    """The cell's identity: its key tree without name and description, keys sorted."""
    core = {k: v for k, v in raw.items() if k not in ("name", "description")}
    return json.dumps(core, sort_keys=True, default=str, separators=(",", ":"))


def loads_sweep(text: str, source: str = "<string>", name: str | None = None) -> Sweep:
    """Validate a sweep document and every one of its cells (nothing runs)."""
    raw = parse_yaml(text, source)
    if not isinstance(raw, dict):
        fail(source, "(top level)", "a sweep must be a mapping of keys")
    _known(source, "", raw, _TOP)
    if raw.get("analysis") != "sweep":
        fail(source, "analysis", f"{short(raw.get('analysis'))} is not 'sweep'")
    if raw.get("schema", 1) != 1:
        fail(source, "schema", f"{short(raw.get('schema'))} is not allowed (allowed: 1)")
    nm = raw.get("name") or name or Path(source).stem
    if not isinstance(nm, str):
        fail(source, "name", f"{short(nm)} must be a non-empty string")
    bad = name_problem(nm)
    if bad:  # the table's file names are built from it: one plain file name only
        fail(source, "name", bad)
    base_raw, base_text, base_source, base_dir = _base(raw.get("base"), source)
    # the base alone must be a valid scenario: its mistakes are named once, not per cell
    base_sc = loads(base_text, source=base_source, name=_suffixed(nm, "base"))
    spec = raw.get("sweep")
    if not isinstance(spec, dict):
        fail(source, "sweep", f"{short(spec)} must be a mapping with grid and/or zip")
    _known(source, "sweep.", spec, _SWEEP_KEYS)
    axes = _axes(spec, source)
    th = parse_threshold(source, spec.get("threshold"), [k for ax in axes for k, _ in ax])
    if th is not None:  # the coarse scan is the last (fastest) axis of the product
        axes.append([(th.key, list(th.values))])
    keys = [k for ax in axes for k, _ in ax]
    save_cells = spec.get("save_cells", False)
    figures = spec.get("figures", False)
    for k, v in (("save_cells", save_cells), ("figures", figures)):
        if not isinstance(v, bool):
            fail(source, f"sweep.{k}", f"{short(v)} is not allowed (allowed: true, false)")
    if figures and not save_cells:
        fail(source, "sweep.figures", "true needs sweep.save_cells: true (figures are drawn "
             "from each cell's result file)")
    numeric = [k for ax in axes for k, vals in ax
               if all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals)]
    mp = _map_spec(source, spec.get("map"), keys, numeric, th)
    cells = _cells(axes, base_raw, base_dir, source, nm, figures)
    return Sweep(name=nm, text=text, source=source, base_text=base_text, keys=tuple(keys),
                 axes=tuple(tuple(k for k, _ in ax) for ax in axes), cells=tuple(cells),
                 save_cells=save_cells, figures=figures, map=mp, beam_S=base_sc.beam.S,
                 extensible=base_sc.beam.extensible, threshold=th)


_THRESHOLD_KEYS = ("key", "values", "tol")


@dataclass(frozen=True)
class Threshold:
    """``sweep.threshold``: the key bisected, its coarse values (ascending), the bracket's
    largest width at the end."""

    key: str
    values: tuple
    tol: float

    @property
    def max_steps(self) -> int:
        """The most bisection steps a line takes (from the widest coarse gap to ``tol``)."""
        gap = max(np.diff(self.values)) if len(self.values) > 1 else self.tol
        return max(int(math.ceil(math.log2(max(gap / self.tol, 1.0)))) + 1, 1)


def parse_threshold(source: str, spec, swept) -> Threshold | None:
    """``sweep.threshold`` checked: a mapping with ``key`` (not swept otherwise), ``values``
    (at least two numbers) and ``tol`` > 0 (well below the coarse spacing)."""
    if spec is None:
        return None
    where = "sweep.threshold"
    if not isinstance(spec, dict):
        fail(source, where, f"{short(spec)} must be a mapping {{key, values, tol}}")
    for k in spec:
        if k not in _THRESHOLD_KEYS:
            fail(source, f"{where}.{k}", f"unknown key (allowed: {', '.join(_THRESHOLD_KEYS)})")
    for k in _THRESHOLD_KEYS:
        if k not in spec:
            fail(source, where, f"missing key {k}")
    key = spec["key"]
    if not isinstance(key, str) or key in swept:
        fail(source, f"{where}.key", f"{short(key)} must be a key path not swept by grid or "
             "zip")
    vals = _values(source, f"{where}.values", spec["values"])
    if len(vals) < 2 or not all(isinstance(v, int | float) and not isinstance(v, bool)
                                and math.isfinite(v) for v in vals):
        fail(source, f"{where}.values", f"{short(spec['values'])}: give at least two numbers")
    vals = sorted(float(v) for v in vals)
    if len(set(vals)) < len(vals):
        fail(source, f"{where}.values", "a value is repeated")
    tol = spec["tol"]
    if not (isinstance(tol, int | float) and not isinstance(tol, bool) and math.isfinite(tol)
            and tol > 0):
        fail(source, f"{where}.tol", f"{short(tol)} is not allowed (allowed: a number > 0)")
    th = Threshold(key=key, values=tuple(vals), tol=float(tol))
    if th.max_steps > 40:
        fail(source, f"{where}.tol", f"{tol:g} would take {th.max_steps} bisection steps a line "
             "(allowed: at most 40; raise tol)")
    return th


def _known(source: str, prefix: str, mapping: dict, allowed: tuple):
    """Refuse a key of ``mapping`` that is not in ``allowed`` (with a did-you-mean)."""
    for k in mapping:
        if k not in allowed:
            fail(source, f"{prefix}{k}", f"unknown key{_closest(k, allowed)} "
                 f"(allowed: {', '.join(allowed)})")


def _base(base, source: str):
    """``(raw tree, text, source, folder)`` of the base scenario: a file or an inline mapping."""
    base_dir = Path(source).resolve().parent
    if isinstance(base, str):
        if not base.strip():
            fail(source, "base", "'' is empty (allowed: a scenario file name, relative to this "
                 "file, or an inline scenario mapping)")
        bpath = (base_dir / base) if not Path(base).is_absolute() else Path(base)
        try:
            base_text = read_text(bpath)
        except ScenarioError as exc:  # named as this file's key, then the base's own words
            fail(source, "base", str(exc))
        base_source = str(bpath)
        base_raw = parse_yaml(base_text, base_source)
        base_dir = bpath.resolve().parent
    elif isinstance(base, dict):
        base_raw = copy.deepcopy(base)
        base_raw.setdefault("analysis", "dynamics")
        base_text = dump_yaml(base_raw)
        base_source = f"{source}: base"
    else:
        fail(source, "base", f"{short(base)} must be a scenario file name or an inline "
             "scenario mapping")
    if not isinstance(base_raw, dict):
        fail(base_source, "(top level)", "a scenario must be a mapping of keys")
    if base_raw.get("analysis") != "dynamics":
        fail(base_source, "analysis", f"{short(base_raw.get('analysis'))}: a sweep runs "
             "dynamic scenarios (allowed: dynamics)")
    return base_raw, base_text, base_source, base_dir


def _axes(spec: dict, source: str) -> list[list[tuple[str, list]]]:
    """The product's axes: one per grid key, one per zip group (its keys move together)."""
    axes: list[list[tuple[str, list]]] = []
    grid = spec.get("grid") or {}
    if not isinstance(grid, dict):
        fail(source, "sweep.grid", f"{short(grid)} must be a mapping KEY.PATH: VALUES")
    for key, vals in grid.items():
        axes.append([(key, _values(source, f"sweep.grid.{key}", vals))])
    zips = spec.get("zip") or []
    zips = [zips] if isinstance(zips, dict) else zips
    if not isinstance(zips, list):
        fail(source, "sweep.zip", f"{short(zips)} must be a mapping (or a list of mappings) "
             "KEY.PATH: VALUES of equal lengths")
    for g, group in enumerate(zips):
        where = f"sweep.zip[{g}]" if len(zips) > 1 else "sweep.zip"
        if not isinstance(group, dict) or not group:
            fail(source, where, f"{short(group)} must be a mapping KEY.PATH: VALUES")
        # a key of a zip group may repeat a value: its positions are told apart by the others
        ax = [(key, _listed(source, f"{where}.{key}", vals)) for key, vals in group.items()]
        lens = {len(v) for _, v in ax}
        if len(lens) > 1:
            fail(source, where, "the lists of a zip group must have equal lengths (got "
                 + ", ".join(f"{k}: {len(v)}" for k, v in ax) + ")")
        _distinct(source, where, list(zip(*(v for _, v in ax), strict=True)))
        axes.append(ax)
    if not axes:
        fail(source, "sweep", "give grid and/or zip (the keys to vary)")
    keys = [k for ax in axes for k, _ in ax]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        fail(source, "sweep", f"{dup[0]} is swept twice")
    n_cells = math.prod(len(ax[0][1]) for ax in axes)
    if n_cells > MAX_CELLS:
        fail(source, "sweep", f"{n_cells} cells (allowed: at most {MAX_CELLS})")
    return axes


def _cells(axes, base_raw: dict, base_dir: Path, source: str, nm: str, figures: bool):
    """Every cell's scenario, validated and pre-flighted like a file, and its hash."""
    keys = [k for ax in axes for k, _ in ax]
    segs = {k: keypath.parse(SCHEMA, source, f"sweep: {k}", k) for k in keys}
    n_cells = math.prod(len(ax[0][1]) for ax in axes)
    cells = []
    for index, combo in enumerate(_product([len(ax[0][1]) for ax in axes])):
        over = []
        for ax, j in zip(axes, combo, strict=True):
            over.extend((k, vals[j]) for k, vals in ax)
        cells.append(make_cell(index, over, base_raw, base_dir, source, nm, figures, segs,
                               len(str(n_cells - 1))))
    if len({c.hash for c in cells}) < len(cells):
        fail(source, "sweep", "two cells have the same scenario (a value is repeated)")
    return cells


def _suffixed(nm: str, suffix: str) -> str:
    """``<nm>-<suffix>``, or ``cell-<suffix>`` when that is too long for a file name (a name at
    the documented limit leaves no room; the cells' files sit in <name>.cells/, which already
    says which sweep they belong to)."""
    return f"{nm}-{suffix}" if name_problem(f"{nm}-{suffix}") is None else f"cell-{suffix}"


def make_cell(index: int, over, base_raw: dict, base_dir: Path, source: str, nm: str,
              figures: bool, segs: dict, width: int) -> Cell:
    """The cell of the base with the overrides ``over`` (``[(key path, value), ...]``, parsed
    into ``segs``), validated and pre-flighted like a file, and its hash."""
    craw = copy.deepcopy(base_raw)
    craw.pop("name", None)
    desc = ", ".join(f"{k} = {short(v)}" for k, v in over)
    csrc = f"{source}: cell {index} ({desc})"
    for k, v in over:
        keypath.assign(craw, segs[k], v, k, csrc)
    ctext = dump_yaml(craw)
    cname = _suffixed(nm, f"{index:0{width}d}")
    # every cell valid, and within the limits, before anything runs: the checks hmdyn check
    # and hmdyn run make of a file
    sc = dataclasses.replace(loads(ctext, source=csrc, name=cname), base_dir=str(base_dir))
    preflight(sc)
    digest = hashlib.sha256(_canonical(craw).encode()).hexdigest()[:16]
    return Cell(index=index, overrides=tuple(over), text=ctext, source=csrc, name=cname,
                base_dir=str(base_dir), hash=digest, figures=figures)


def cell_of(sw: Sweep, index: int, over) -> Cell:
    """A cell of sweep ``sw`` made after its own (a threshold's bisection), like those."""
    base_raw = parse_yaml(sw.base_text, sw.source)
    segs = {k: keypath.parse(SCHEMA, sw.source, f"sweep: {k}", k) for k, _ in over}
    return make_cell(index, list(over), base_raw, Path(sw.cells[0].base_dir), sw.source,
                     sw.name, sw.figures, segs, len(str(len(sw.cells) - 1)))


def _product(sizes):
    """Index tuples of a Cartesian product, the last axis fastest."""
    idx = [0] * len(sizes)
    total = math.prod(sizes)
    for _ in range(total):
        yield tuple(idx)
        for a in reversed(range(len(sizes))):
            idx[a] += 1
            if idx[a] < sizes[a]:
                break
            idx[a] = 0


def _map_spec(source, mp, keys, numeric, threshold=None) -> dict:
    """sweep.map: which output to draw over which swept keys (defaults from the keys)."""
    mp = {} if mp is None else mp
    if not isinstance(mp, dict):
        fail(source, "sweep.map", f"{short(mp)} must be a mapping ({', '.join(_MAP_KEYS)})")
    _known(source, "sweep.map.", mp, _MAP_KEYS)
    out = {"x": mp.get("x", (numeric or keys)[0]), "value": mp.get("value", "snap_alpha_deg"),
           "kind": mp.get("kind", "threshold" if threshold is not None else "lines"),
           "overlay": mp.get("overlay", "none")}
    second = mp.get("lines", mp.get("y"))
    if "lines" in mp and "y" in mp:
        fail(source, "sweep.map", "give lines (one curve per value) or y (a heat map), not both")
    if second is None and len(keys) > 1:
        second = next(k for k in keys if k != out["x"])
    out["second"] = second
    if "y" in mp:
        out["kind"] = "heat"
    for k in ("x", "second"):
        if out[k] is not None and out[k] not in keys:
            fail(source, f"sweep.map.{'x' if k == 'x' else ('y' if 'y' in mp else 'lines')}",
                 f"{short(out[k])} is not a swept key (allowed: {', '.join(keys)})")
    numeric = [c for c in COLUMNS if c not in _TEXT + ("index",)]
    values = out["value"] if isinstance(out["value"], list) else [out["value"]]
    if not values or len(values) > 4:
        fail(source, "sweep.map.value", f"{short(out['value'])}: give one column or a list of "
             "up to 4 (one panel each)")
    for v in values:
        if v not in numeric:
            fail(source, "sweep.map.value", f"{short(v)} is not allowed{_closest(v, numeric)} "
                 f"(allowed: {', '.join(numeric)})")
    out["value"] = values
    legend = mp.get("legend", "{key} = {value:g}")
    if not isinstance(legend, str):
        fail(source, "sweep.map.legend", f"{short(legend)} must be a text with {{value}}")
    bad = _legend_problem(legend)
    if bad:
        fail(source, "sweep.map.legend", f"{short(legend)} {bad}")
    out["legend"] = legend
    kinds = ("lines", "heat") + (("threshold",) if threshold is not None else ())
    if out["kind"] not in kinds:
        fail(source, "sweep.map.kind", f"{short(out['kind'])} is not allowed (allowed: "
             f"{', '.join(kinds)}" + ("; threshold needs sweep.threshold)"
                                       if out["kind"] == "threshold" else ")"))
    overlays = ("none", "fold_locus") + (("snap_threshold",) if threshold is not None else ())
    if out["overlay"] not in overlays:
        fail(source, "sweep.map.overlay", f"{short(out['overlay'])} is not allowed (allowed: "
             f"{', '.join(overlays)}" + ("; snap_threshold needs sweep.threshold)"
                                          if out["overlay"] == "snap_threshold" else ")"))
    if out["kind"] == "threshold" and out["x"] == threshold.key:
        fail(source, "sweep.map.x", f"{threshold.key} is the threshold's key; give one of the "
             "grid's keys")
    return out


#: widest a legend's field may be padded, and longest a legend may be (characters)
LEGEND_WIDTH, LEGEND_CHARS = 40, 200


def _legend_problem(legend: str) -> str | None:
    """Why ``legend`` is not a usable legend format, or None: only the fields {key} and
    {value}, their widths and precisions at most LEGEND_WIDTH (a format such as
    ``{value:>99999999999999}`` would ask for terabytes before anything is drawn), the text at
    most LEGEND_CHARS long for any value."""
    import re
    import string

    allowed = ("(allowed: a text with the fields {key} and {value}, e.g. '{key} = {value:g}', "
               f"widths and precisions at most {LEGEND_WIDTH})")
    try:
        parts = list(string.Formatter().parse(legend))
    except ValueError as exc:
        return f"is not a format ({exc}) {allowed}"
    for _, fname, spec, _ in parts:
        if fname is None:
            continue
        if fname not in ("key", "value"):
            return f"has the field {{{fname}}} {allowed}"
        if "{" in (spec or ""):
            return f"has a field inside the format of {{{fname}}} {allowed}"
        if any(int(d) > LEGEND_WIDTH for d in re.findall(r"\d+", spec or "")):
            return f"pads or rounds {{{fname}}} to more than {LEGEND_WIDTH} characters {allowed}"
    for value in (1.0, -1.2345678e-300):
        try:
            text = legend.format(key="k" * 60, value=value)
        except (KeyError, IndexError, ValueError, TypeError) as exc:
            return f"is not a format with {{key}} and {{value}} ({exc}) {allowed}"
        if len(text) > LEGEND_CHARS:
            return f"gives a legend of {len(text)} characters (allowed: at most {LEGEND_CHARS})"
    return None


def describe_sweep_keys() -> list[tuple[str, str, str, str]]:
    """Rows ``(key path, allowed, default, meaning)`` of a sweep file's own keys, for
    ``hmdyn keys`` and docs/scenarios.md (the checks are :func:`loads_sweep`'s)."""
    numeric = ", ".join(c for c in COLUMNS if c not in _TEXT + ("index",))
    return [
        ("analysis", "sweep", "required", "A sweep file: one dynamic scenario (base) run over "
         "a grid of its keys, cell by cell on Dask (docs/sweeps.md)."),
        ("name", "text", "", "Run name: OUTDIR/<name>.h5, .csv, _map.png. Default: the file "
         "stem."),
        ("base", "text | mapping", "required", "The dynamic scenario every cell starts "
         "from: a scenario file (relative to this file) or an inline mapping."),
        ("sweep", "mapping", "", "The keys to vary and how to draw the table."),
        ("sweep.grid", "mapping of key path: values", "", "A Cartesian product, the last key "
         "fastest; values a list or {from, to, num[, log]}; key paths as in the error "
         "messages (field.program[2].tau, field.program[*].pstar: every breakpoint)."),
        ("sweep.zip", "mapping | list of mappings", "", "Keys that move together: each "
         "mapping one more axis of the product, its lists of one length."),
        ("sweep.threshold", "mapping", "", "Per line of the grid, the smallest value of a key "
         "at which the beam snaps: a coarse scan, then bisection (map.kind threshold)."),
        ("sweep.threshold.key", "a key path not swept by grid or zip", "required",
         "The key bisected (field.oscillation.alpha_deg, ...)."),
        ("sweep.threshold.values", "a list or {from, to, num[, log]} of at least 2 numbers",
         "required", "The coarse scan, ascending."),
        ("sweep.threshold.tol", "number > 0", "required", "The bracket's largest width at "
         "the end (at most 40 bisection steps a line)."),
        ("sweep.save_cells", "true | false", "false", "Also write each cell's own result "
         "file to OUTDIR/<name>.cells/."),
        ("sweep.figures", "true | false", "false", "With save_cells: each cell's figures "
         "and GIF too."),
        ("sweep.map", "mapping", "", "The figure OUTDIR/<name>_map.png (all optional)."),
        ("sweep.map.x", "a swept key", "the first numeric one", "Horizontal axis."),
        ("sweep.map.lines", "a swept key", "the next one", "One curve per value (or y)."),
        ("sweep.map.y", "a swept key", "", "Instead of lines: a heat map over x and y."),
        ("sweep.map.value", f"a column or a list of up to 4: {numeric}", "snap_alpha_deg",
         "Table columns to draw, one panel each."),
        ("sweep.map.kind", "lines | heat | threshold", "lines (threshold with "
         "sweep.threshold)", "Curves, a heat map (y gives heat), or the threshold curve."),
        ("sweep.map.overlay", "none | fold_locus | snap_threshold", "none", "fold_locus: the "
         "static first-fold locus (Fig. 8) under the snap angles; snap_threshold (with "
         "sweep.threshold): the quasi-static limit and the linear resonance."),
        ("sweep.map.legend", "text with {key}, {value}", "{key} = {value:g}", "How a curve "
         "is named."),
    ]


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file and all its cells."""
    return loads_sweep(read_text(path), source=str(path))
