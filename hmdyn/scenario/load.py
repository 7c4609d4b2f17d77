"""Scenario files (YAML) -> validated, frozen scenarios. Every key, its default and its meaning.

The schema is a table (:data:`SCHEMA`); validation walks it and reports the first problem as one
line naming the file, the key path, the bad value, the allowed values and, for a misspelt key or
value, the closest valid one. ``hmdyn keys`` prints the table; docs/scenarios.md reproduces it.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import ScenarioError, one_line
from ..errors import closest as _closest
from ..model.labels import LABELS_TEXT, is_label
from ..model.magnetization import Magnetization
from ..model.physics import Beam, slenderness_to_S
from ..model.scaling import Physical
from .checks import VALIDATORS
from .scenario_type import Scenario
from .schema import (  # noqa: F401 - the schema's names, re-exported
    ANALYSES,
    BRANCH_LABELS,
    DEFAULT_DAMPING,
    MAX_SEGMENTS,
    PLOTS,
    REQUIRED,
    SCHEMA,
    SCHEMA_VERSION,
    SEGMENT_KEYS,
    SI_KEYS,
    STRENGTH_KEYS,
    TIME_KEYS,
    Key,
    _sec,
    describe_keys,
    key,
)
from .yamlread import (  # noqa: F401 - the scenario reader's names, re-exported
    ALIAS_LIMIT,
    DEPTH_LIMIT,
    EXCERPT,
    MAX_BYTES,
    _kfmt,
    _Loader,
    _parse,
    decode,
    excerpt,
    parse_yaml,
    read_text,
)

__all__ = ["ScenarioError", "Scenario", "load", "loads", "SCHEMA", "describe_keys", "ANALYSES",
           "excerpt", "check_value", "key", "Key"]


# ---------------------------------------------------------------------------------------------
def _fmt(v) -> str:
    return excerpt(v)


class _Ctx:
    def __init__(self, source: str, analysis: str | None):
        self.source = source
        self.analysis = analysis

    def fail(self, path: str, msg: str):
        raise ScenarioError(one_line(f"{self.source}: {path}: {msg}"))


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _check_number(ctx, path, v, key: Key, integer=False):
    if integer:
        if not (isinstance(v, int) and not isinstance(v, bool)):
            ctx.fail(path, f"{_fmt(v)} is not an integer")
    elif not _is_number(v):
        ctx.fail(path, f"{_fmt(v)} is not a finite number")
    if key.choices and v not in key.choices:
        ctx.fail(path, f"{_fmt(v)} is not allowed (allowed: {', '.join(map(str, key.choices))})")
    # ints and zero-default numbers take lo inclusively; physical sizes must be > lo
    inclusive = integer or key.default == 0.0 or key.lo_inclusive
    bounds = []
    if key.lo is not None:
        bounds.append(f"{'>=' if inclusive else '>'} {key.lo:g}")
    if key.hi is not None:
        bounds.append(f"{'<=' if key.hi_inclusive else '<'} {key.hi:g}")
    low = key.lo is not None and (v < key.lo if inclusive else v <= key.lo)
    high = key.hi is not None and (v > key.hi if key.hi_inclusive else v >= key.hi)
    if low or high:
        ctx.fail(path, f"{_fmt(v)} is out of range (allowed: {', '.join(bounds)})")
    return v


#: most values a range (a list or {from, to, num}) may give: each is a diagram or a curve
RANGE_MAX = 10000


def _check_range(ctx, path, v, key: Key):
    """number | list of numbers | {from, to, num} -> ``{"values": ...}``; a P* window
    (``key.window``): number | {max} | {min: 0, max} -> ``{"values": (max,)}`` or
    ``{"min": 0, "max": max}`` (a diagram is traced from P* = 0, so no other min is honoured)."""
    if _is_number(v):
        return {"values": (float(v),)}
    forms = ("a number or {max}" if key.window else "a number, a list or {from, to, num}")
    if key.window and not isinstance(v, dict):
        ctx.fail(path, f"{_fmt(v)} is not allowed (allowed: {forms}; the upper end of the "
                 "window, which starts at 0)")
    if isinstance(v, list):
        if not v or not all(_is_number(x) for x in v):
            ctx.fail(path, f"{_fmt(v)} must be a non-empty list of numbers")
        if len(v) > RANGE_MAX:
            ctx.fail(path, f"a list of {len(v)} values (allowed: at most {RANGE_MAX})")
        return {"values": tuple(float(x) for x in v)}
    if isinstance(v, dict):
        keys = set(v)
        if key.window and keys <= {"min", "max"} and "max" in keys:
            lo, hi = v.get("min", 0.0), v["max"]
            for k, x in (("min", lo), ("max", hi)):
                if not _is_number(x):
                    ctx.fail(f"{path}.{k}", f"{_fmt(x)} is not a finite number")
            if lo != 0:
                ctx.fail(f"{path}.min", f"{_fmt(lo)} is not allowed (allowed: 0; branches are "
                         "traced from P* = 0, give max only)")
            if not hi > lo:
                ctx.fail(path, f"max ({hi}) must be greater than min ({lo})")
            return {"min": float(lo), "max": float(hi)}
        if not key.window and keys == {"from", "to", "num"}:
            for k in ("from", "to"):
                if not _is_number(v[k]):
                    ctx.fail(f"{path}.{k}", f"{_fmt(v[k])} is not a finite number")
            if not (isinstance(v["num"], int) and not isinstance(v["num"], bool)) or not (
                    1 <= v["num"] <= RANGE_MAX):
                ctx.fail(f"{path}.num", f"{_fmt(v['num'])} is not allowed (allowed: an integer "
                         f"in [1, {RANGE_MAX}])")
            n = v["num"]
            a, b = float(v["from"]), float(v["to"])
            vals = tuple(a + (b - a) * i / (n - 1) for i in range(n)) if n > 1 else (a,)
            return {"values": vals}
        words = ["min", "max"] if key.window else ["from", "to", "num"]
        bad = sorted(k for k in keys - set(words) if isinstance(k, str))
        hint = _closest(bad[0], words) if bad else ""
        ctx.fail(path, f"{_fmt(v)} is not allowed (allowed: {forms}){hint}")
    ctx.fail(path, f"{_fmt(v)} is not allowed (allowed: {forms})")


def _entries(ctx, path, v, allowed: tuple, form: str):
    """``(i, path[i], entry)`` of a list of mappings (breakpoints, segments), each checked to be
    a mapping of known keys (with a did-you-mean)."""
    for i, entry in enumerate(v):
        p = f"{path}[{i}]"
        if not isinstance(entry, dict):
            ctx.fail(p, f"{_fmt(entry)} must be a mapping {form}")
        for k in entry:
            if k not in allowed:
                ctx.fail(f"{p}.{_kfmt(k)}", f"unknown key{_closest(k, allowed)} "
                         f"(allowed: {', '.join(allowed)})")
        yield i, p, entry


def _one_of(ctx, p, bp, keys):
    given = [k for k in keys if k in bp]
    if len(given) != 1:
        ctx.fail(p, f"give exactly one of {', '.join(keys)}"
                 + (f" (got {', '.join(given)})" if given else ""))
    return given[0]


def _check_program(ctx, path, v):
    if not isinstance(v, list) or not v:
        ctx.fail(path, "must be a non-empty list of breakpoints {tau, alpha_deg, pstar}")
    out = []
    for i, p, bp in _entries(ctx, path, v, (*TIME_KEYS, "alpha_deg", *STRENGTH_KEYS),
                             "{tau, alpha_deg, pstar}"):
        tk = _one_of(ctx, p, bp, TIME_KEYS) if any(k in bp for k in TIME_KEYS) else "tau"
        for k in (tk, "alpha_deg"):
            if k not in bp:
                ctx.fail(p, f"missing key {k}")
            if not _is_number(bp[k]):
                ctx.fail(f"{p}.{k}", f"{_fmt(bp[k])} is not a finite number")
        # none: the strength given once for the whole program (field.pstar; _fill_program)
        fk = (_one_of(ctx, p, bp, STRENGTH_KEYS) if any(k in bp for k in STRENGTH_KEYS)
              else None)
        if fk is not None and (not _is_number(bp[fk]) or bp[fk] < 0):
            ctx.fail(f"{p}.{fk}", f"{_fmt(bp[fk])} must be a number >= 0")
        if out:  # one time unit and one kind of strength (P* and P, or tesla) in a program
            tk0 = next(k for k in TIME_KEYS if k in out[0])
            si0 = any(k in out[0] for k in SI_KEYS[1:])
            fk0 = next((k for k in STRENGTH_KEYS if k in out[0]), None)  # None: field.pstar
            if tk != tk0 or (fk is not None and fk0 is not None and (fk in SI_KEYS) != si0):
                mixed = f"{tk} after {tk0}" if tk != tk0 else f"{fk} after {fk0}"
                ctx.fail(f"{p}.{tk if tk != tk0 else fk}", f"mixes units in one program ("
                         f"{mixed}): give every breakpoint's time as {tk0} and its field "
                         f"as {'Ba_T or Ba_mT' if si0 else 'pstar or P'}")
        if i == 0 and bp[tk] != 0:
            ctx.fail(f"{p}.{tk}", f"{_fmt(bp[tk])}: the first breakpoint must be at {tk} = 0")
        if i > 0 and not bp[tk] > out[-1][tk]:
            ctx.fail(f"{p}.{tk}", f"{_fmt(bp[tk])} must be greater than the previous "
                     f"breakpoint's {tk} ({out[-1][tk]:g})")
        out.append({tk: float(bp[tk]), "alpha_deg": float(bp["alpha_deg"])}
                   | ({fk: float(bp[fk])} if fk else {}))
    if len(out) < 2:
        ctx.fail(path, "needs at least two breakpoints (the first at tau = 0, the last at the "
                 "end of the run); add one with the tau where the run ends")
    return tuple(out)


def _fill_program(ctx, data: dict, raw: dict):
    """``field.pstar`` (or ``field.P``) of a dynamic scenario: one strength for the whole
    program, set in every breakpoint. Given there, no breakpoint may give its own (the two
    would disagree unseen); not given there, every breakpoint must."""
    f = data.get("field") or {}
    prog = f.get("program")
    if not prog:
        return
    given = [k for k in ("pstar", "P") if f.get(k) is not None]
    if len(given) > 1:
        ctx.fail("field", "give only one of pstar, P")
    value = None
    if given:
        k = given[0]
        vals = f[k].get("values", ())
        if len(vals) != 1 or not vals[0] >= 0:
            ctx.fail(f"field.{k}", f"{_fmt(raw['field'][k])} is not allowed (allowed: one "
                     "number >= 0, the strength of the whole field.program)")
        value = vals[0]
    out = []
    for i, bp in enumerate(prog):
        own = [q for q in STRENGTH_KEYS if q in bp]
        if own and given:
            ctx.fail(f"field.program[{i}].{own[0]}", f"given, and field.{given[0]} too: give the "
                     f"strength once as field.{given[0]}, or in every breakpoint, not both")
        if not own and not given:
            ctx.fail(f"field.program[{i}]", "missing key pstar (or P): give it in every "
                     "breakpoint, or once for the whole program as field.pstar")
        out.append(bp if own else {**bp, given[0]: value})
    f["program"] = tuple(out)


def _check_segments(ctx, path, v):
    """beam.magnetization: a list of ``{to, magnitude, angle_deg}`` from the clamp to the tip
    -> a tuple of ``{to, magnitude, angle_deg: (start, end)}``."""
    form = "{to, magnitude, angle_deg}"
    if not isinstance(v, list) or not v:
        ctx.fail(path, f"{_fmt(v)} must be a non-empty list of segments {form} from the clamp "
                 "(zeta = 0) to the tip (zeta = 1)")
    if len(v) > MAX_SEGMENTS:
        ctx.fail(path, f"a list of {len(v)} segments (allowed: at most {MAX_SEGMENTS})")
    out, prev = [], 0.0
    for _, p, seg in _entries(ctx, path, v, tuple(SEGMENT_KEYS), form):
        if "to" not in seg:
            ctx.fail(p, "missing key to (the zeta where the segment ends)")
        to, m = seg["to"], seg.get("magnitude", SEGMENT_KEYS["magnitude"])
        for k, x in (("to", to), ("magnitude", m)):
            if not _is_number(x):
                ctx.fail(f"{p}.{k}", f"{_fmt(x)} is not a finite number")
        if not prev < to <= 1.0:
            ctx.fail(f"{p}.to", f"{_fmt(to)} is out of range (allowed: {prev:g} < to <= 1; "
                     "the ends increase from the clamp to the tip)")
        ang = seg.get("angle_deg", SEGMENT_KEYS["angle_deg"])
        pair = ang if isinstance(ang, list) else [ang]
        if not 1 <= len(pair) <= 2 or not all(_is_number(x) for x in pair):
            ctx.fail(f"{p}.angle_deg", f"{_fmt(ang)} is not allowed (allowed: a finite number "
                     "or [start, end], degrees)")
        out.append({"to": float(to), "magnitude": float(m),
                    "angle_deg": (float(pair[0]), float(pair[-1]))})
        prev = float(to)
    if prev != 1.0:
        ctx.fail(f"{path}[{len(v) - 1}].to", f"{_fmt(v[-1]['to'])}: the last segment must end "
                 "at the tip (allowed: 1)")
    return tuple(out)


def _walk(ctx, spec: dict, data, path: str) -> dict:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        ctx.fail(path or "(top level)", f"{_fmt(data)} must be a mapping of keys")
    out = {}
    for k, v in data.items():
        p = f"{path}.{_kfmt(k)}" if path else _kfmt(k)
        if k not in spec:
            ctx.fail(p, f"unknown key{_closest(k, spec)} (allowed: {', '.join(spec)})")
        key = spec[k]
        if ctx.analysis is not None and ctx.analysis not in key.analyses:
            ctx.fail(p, f"not used by analysis {ctx.analysis!r} "
                     f"(used by: {', '.join(key.analyses)})")
        out[k] = _value(ctx, p, v, key)
    for k, key in spec.items():
        if k in out or (ctx.analysis is not None and ctx.analysis not in key.analyses):
            continue
        p = f"{path}.{k}" if path else k
        if key.default is REQUIRED:
            if key.kind == "section":
                continue
            allowed = f" (allowed: {', '.join(map(str, key.choices))})" if key.choices else ""
            ctx.fail(p, f"missing required key{allowed}")
        if key.kind == "section":
            # an absent optional block with required keys (beam.physical) stays absent
            needs = any(c.default is REQUIRED for c in key.children.values())
            if ctx.analysis in key.analyses:
                out[k] = None if needs else _walk(ctx, key.children, {}, p)
        else:
            out[k] = key.default
    return out


def _value(ctx, p, v, key: Key):
    kind = key.kind
    if kind == "section":
        return _walk(ctx, key.children, v, p)
    if kind == "number":
        return float(_check_number(ctx, p, v, key))
    if kind == "int":
        return int(_check_number(ctx, p, v, key, integer=True))
    if kind == "bool":
        if not isinstance(v, bool):
            ctx.fail(p, f"{_fmt(v)} is not allowed (allowed: true, false)")
        return v
    if kind == "str":
        if not isinstance(v, str) or not v:
            ctx.fail(p, f"{_fmt(v)} must be a non-empty string")
        return v
    if kind == "choice":
        if not isinstance(v, str | int | float) or v not in key.choices:
            ctx.fail(p, f"{_fmt(v)} is not allowed{_closest(v, key.choices)} "
                     f"(allowed: {', '.join(map(str, key.choices))})")
        return v
    if kind == "choices":
        vs = v if isinstance(v, list) else [v]
        choices = key.choices
        if key.per_analysis and ctx.analysis in key.per_analysis:
            choices = key.per_analysis[ctx.analysis]
        for i, x in enumerate(vs):
            if not isinstance(x, str | int | float) or x not in choices:
                what = (f"not drawn by analysis {ctx.analysis!r}" if x in key.choices else
                        f"not allowed{_closest(x, choices)}")
                ctx.fail(f"{p}[{i}]" if isinstance(v, list) else p,
                         f"{_fmt(x)} is {what} (allowed: {', '.join(map(str, choices))})")
        return tuple(vs)
    if kind == "range":
        return _check_range(ctx, p, v, key)
    if kind == "program":
        return _check_program(ctx, p, v)
    if kind == "segments":
        return _check_segments(ctx, p, v)
    if kind in ("label", "labels"):
        vs = v if kind == "labels" and isinstance(v, list) else [v]
        for i, x in enumerate(vs):
            if not is_label(x):
                ctx.fail(f"{p}[{i}]" if isinstance(v, list) else p,
                         f"{_fmt(x)} is not a branch label (allowed: {LABELS_TEXT})")
        return tuple(vs) if kind == "labels" else v
    return v  # pragma: no cover


class _ValueCtx(_Ctx):
    """Checks one value outside a file (a command-line flag): the message is the problem only."""

    def fail(self, path: str, msg: str):
        raise ScenarioError(one_line(msg))


def check_value(v, spec: Key | str, analysis: str | None = None):
    """``v`` checked and normalised as the key ``spec`` (a :class:`Key` or a dotted path)
    checks it in a scenario; raises :class:`ScenarioError` with the problem (no file, no path).
    The command line checks its flags with this, so a flag and its key allow the same values."""
    spec = key(spec) if isinstance(spec, str) else spec
    return _value(_ValueCtx("", analysis), "", v, spec)


#: largest slenderness ratio S: S ** 1.5 enters the stretching term (Eq. 18a) and overflows
#: beyond about 1e200
S_MAX = 1e200


def _beam(ctx: _Ctx, b: dict) -> tuple[Beam, Physical | None]:
    given = [k for k in ("slenderness", "S", "physical") if b.get(k) not in (None, {})]
    if len(given) != 1:
        ctx.fail("beam", "give exactly one of slenderness, S, physical"
                 + (f" (got {', '.join(given)})" if given else ""))
    phys = None
    if given[0] == "physical":
        p = b["physical"]
        if (p.get("E") is None) == (p.get("G") is None):
            ctx.fail("beam.physical", "give exactly one of E, G")
        E = p["E"] if p.get("E") is not None else 3.0 * p["G"]
        phys = Physical(L=p["L"], h=p["h"], E=E, Br=p["Br"], rho=p.get("rho"), Ba=p.get("Ba"))
    try:
        S = {"slenderness": lambda: slenderness_to_S(b["slenderness"]), "S": lambda: b["S"],
             "physical": lambda: phys.S}[given[0]]()
    except OverflowError:  # (L/h)^2 beyond the largest float
        S = math.inf
    if not (math.isfinite(S) and 0 < S < S_MAX):
        ctx.fail(f"beam.{given[0]}", f"gives S = {S:g} (allowed: 0 < S < {S_MAX:g})")
    mag = b.get("magnetization")
    profile = (Magnetization.of([(g["to"], g["magnitude"], g["angle_deg"]) for g in mag])
               if mag else Magnetization.of([(1.0, 1.0, (0.0, 0.0))]))
    return Beam(S=S, extensible=b["extensible"], magnetization=profile), phys


def _needs_physical(ctx, path: str, k: str, phys: Physical | None):
    if phys is None:
        ctx.fail(path, f"{k} needs beam.physical (the beam in SI units: L, h, E or G, Br, rho)")
    if k in ("t_s", "frequency_hz", "start_s") and phys.rho is None:
        ctx.fail(path, f"{k} needs beam.physical.rho (the time unit T0 = sqrt(rho A L^4 / "
                 "(E I)) of docs/physics.md)")


def _check_units(ctx, data: dict, raw: dict, phys: Physical | None):
    """The SI keys of a dynamic run's field (breakpoints in t_s and Ba_T or Ba_mT, an
    oscillation in Hz, tesla or seconds) need ``beam.physical`` (times its ``rho``); the
    oscillation's alternatives are exclusive; an absent (or empty) ``field.oscillation``
    stays None."""
    f = data.get("field")
    if not f or "oscillation" not in f:
        return
    rf = raw.get("field") if isinstance(raw.get("field"), dict) else {}
    if not rf.get("oscillation"):
        f["oscillation"] = None
    for i, bp in enumerate(f.get("program") or ()):
        for k in SI_KEYS:
            if k in bp:
                _needs_physical(ctx, f"field.program[{i}].{k}", k, phys)
    osc = f["oscillation"]
    if osc is None:
        return
    p = "field.oscillation"
    for group in (("frequency", "frequency_hz"), ("pstar", "Ba_T", "Ba_mT"),
                  ("start", "start_s")):
        given = [k for k in group if osc.get(k) is not None]
        if len(given) > 1:
            ctx.fail(p, f"give only one of {', '.join(group)} (got {', '.join(given)})")
        if group[0] == "frequency" and not given:
            ctx.fail(p, "missing frequency (cycles per unit tau) or frequency_hz")
    for k in ("Ba_T", "Ba_mT", "frequency_hz", "start_s"):
        if osc.get(k) is not None:
            _needs_physical(ctx, f"{p}.{k}", k, phys)


def loads(text: str, source: str = "<string>", name: str | None = None) -> Scenario:
    """Validate scenario YAML text. ``source`` names the file in error messages."""
    raw = _parse(text, source)
    if raw is None:
        raw = {}
    ctx = _Ctx(source, None)
    if not isinstance(raw, dict):
        ctx.fail("(top level)", "a scenario must be a mapping of keys")
    # schema and analysis first: the rest is checked against them
    top = {k: raw[k] for k in ("schema", "analysis") if k in raw}
    first = {k: _value(ctx, k, v, SCHEMA[k]) for k, v in top.items()}
    if "analysis" not in first:
        ctx.fail("analysis", f"missing required key (allowed: {', '.join(ANALYSES)})")
    ctx.analysis = first["analysis"]
    data = _walk(ctx, SCHEMA, raw, "")
    _fill_program(ctx, data, raw)
    beam, phys = _beam(ctx, data["beam"])
    _check_units(ctx, data, raw, phys)
    nm = data.get("name") or name or Path(source).stem
    sc = Scenario(name=nm, analysis=ctx.analysis, beam=beam, physical=phys, data=data,
                  text=text, source=source, base_dir=str(Path(source).resolve().parent),
                  loader=loads)
    from ..results.outputs import check_scenario_paths

    check_scenario_paths(sc, ctx.fail)  # every path built from the text: before any work
    VALIDATORS[sc.analysis](sc)  # the analysis's own checks (hmdyn.scenario.checks)
    return sc


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return loads(read_text(path), source=str(path))
