"""Scenario files (YAML) -> validated, frozen scenarios. Every key, its default and its meaning.

The schema is a table (:data:`SCHEMA`); validation walks it and reports the first problem as one
line naming the file, the key path, the bad value, the allowed values and, for a misspelt key or
value, the closest valid one. ``hmdyn keys`` prints the table; docs/scenarios.md reproduces it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from . import sections
from .errors import ScenarioError
from .errors import closest as _closest
from .outputs import one_line
from .physics import Beam, P_to_pstar, slenderness_to_S
from .scaling import Physical
from .schema import (  # noqa: F401 - the schema's names, re-exported
    ANALYSES,
    BRANCH_LABELS,
    PLOTS,
    REQUIRED,
    SCHEMA,
    SCHEMA_VERSION,
    Key,
    _sec,
    describe_keys,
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


def _check_program(ctx, path, v):
    if not isinstance(v, list) or not v:
        ctx.fail(path, "must be a non-empty list of breakpoints {tau, alpha_deg, pstar}")
    out = []
    allowed = ("tau", "alpha_deg", "pstar", "P")
    for i, bp in enumerate(v):
        p = f"{path}[{i}]"
        if not isinstance(bp, dict):
            ctx.fail(p, f"{_fmt(bp)} must be a mapping {{tau, alpha_deg, pstar}}")
        for k in bp:
            if k not in allowed:
                ctx.fail(f"{p}.{_kfmt(k)}", f"unknown key{_closest(k, allowed)} "
                         f"(allowed: {', '.join(allowed)})")
        for k in ("tau", "alpha_deg"):
            if k not in bp:
                ctx.fail(p, f"missing key {k}")
            if not _is_number(bp[k]):
                ctx.fail(f"{p}.{k}", f"{_fmt(bp[k])} is not a finite number")
        if ("pstar" in bp) == ("P" in bp):
            ctx.fail(p, "give exactly one of pstar, P")
        fk = "pstar" if "pstar" in bp else "P"
        if not _is_number(bp[fk]) or bp[fk] < 0:
            ctx.fail(f"{p}.{fk}", f"{_fmt(bp[fk])} must be a number >= 0")
        if i == 0 and bp["tau"] != 0:
            ctx.fail(f"{p}.tau", f"{_fmt(bp['tau'])}: the first breakpoint must be at tau = 0")
        if i > 0 and not bp["tau"] > out[-1]["tau"]:
            ctx.fail(f"{p}.tau", f"{_fmt(bp['tau'])} must be greater than the previous "
                     f"breakpoint's tau ({out[-1]['tau']:g})")
        out.append({"tau": float(bp["tau"]), "alpha_deg": float(bp["alpha_deg"]),
                    fk: float(bp[fk])})
    if len(out) < 2:
        ctx.fail(path, "needs at least two breakpoints (the first at tau = 0, the last at the "
                 "end of the run); add one with the tau where the run ends")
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
    return v  # pragma: no cover


class _ValueCtx(_Ctx):
    """Checks one value outside a file (a command-line flag): the message is the problem only."""

    def fail(self, path: str, msg: str):
        raise ScenarioError(one_line(msg))


def key(dotted: str) -> Key:
    """The schema entry of a dotted key path (``"numerics.N"``)."""
    spec, k = SCHEMA, None
    for part in dotted.split("."):
        k = spec[part]
        spec = k.children
    return k


def check_value(v, spec: Key | str, analysis: str | None = None):
    """``v`` checked and normalised as the key ``spec`` (a :class:`Key` or a dotted path)
    checks it in a scenario; raises :class:`ScenarioError` with the problem (no file, no path).
    The command line checks its flags with this, so a flag and its key allow the same values."""
    spec = key(spec) if isinstance(spec, str) else spec
    return _value(_ValueCtx("", analysis), "", v, spec)


#: the schema's default damping ``(viscous, kelvin_voigt)``: the model the work-precision study
#: measures against (hmdyn bench) and the figures call "default"
DEFAULT_DAMPING = (key("model.damping.viscous").default,
                   key("model.damping.kelvin_voigt").default)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``data`` is the normalised key tree with defaults applied."""

    name: str
    analysis: str
    beam: Beam
    physical: Physical | None
    data: dict
    text: str
    source: str
    base_dir: str
    # the typed sections (hmdyn.sections), built from ``data``: None where the analysis has none
    field: sections.Field = dataclasses.field(init=False, repr=False, compare=False)
    initial: sections.Initial | None = dataclasses.field(init=False, repr=False, compare=False)
    model: sections.Model | None = dataclasses.field(init=False, repr=False, compare=False)
    numerics: sections.Numerics | None = dataclasses.field(init=False, repr=False,
                                                           compare=False)
    output: sections.Output | None = dataclasses.field(init=False, repr=False, compare=False)
    limits: sections.Limits | None = dataclasses.field(init=False, repr=False, compare=False)
    family: sections.Family | None = dataclasses.field(init=False, repr=False, compare=False)
    verify: sections.Verify | None = dataclasses.field(init=False, repr=False, compare=False)
    critical_points: sections.CriticalPoints | None = dataclasses.field(init=False, repr=False,
                                                                        compare=False)

    def __post_init__(self):
        for k, v in sections.build(self.data, self.beam).items():
            object.__setattr__(self, k, v)

    def get(self, dotted: str, default=None):
        cur: Any = self.data
        for part in dotted.split("."):
            if not isinstance(cur, dict) or part not in cur:
                return default
            cur = cur[part]
        return default if cur is None else cur

    # field helpers ---------------------------------------------------------------------------
    @property
    def alphas_deg(self) -> tuple[float, ...]:
        r = self.get("field.alpha_deg")
        return tuple(r["values"]) if r else ()

    def pstar_window(self) -> tuple[float, float]:
        """``(P*_min, P*_max)`` of field.pstar / field.P / physical.Ba."""
        f = self.data.get("field", {})
        r = f.get("pstar") or f.get("P")
        conv = (lambda x: x) if f.get("pstar") else (lambda x: P_to_pstar(x, self.beam.S))
        if r is None:
            if self.physical is None or self.physical.Ba is None:
                raise ValueError("scenario gives no field strength")
            return 0.0, float(self.physical.pstar())
        if "values" in r:
            return 0.0, float(conv(max(r["values"])))
        return float(conv(r["min"])), float(conv(r["max"]))

    def replace(self, overrides: dict) -> Scenario:
        """A new scenario with ``{key.path: value}`` overrides, validated like a file.

        Key paths are those of the error messages: ``"field.program[2].tau"``,
        ``"field.program[*].pstar"`` (every breakpoint), ``"model.damping.viscous"``. The new
        scenario's text (its provenance) is the overridden key tree as YAML.
        """
        from . import keypath

        raw = parse_yaml(self.text, self.source)
        raw = {} if raw is None else raw
        for key, value in dict(overrides).items():
            keypath.assign(raw, keypath.parse(SCHEMA, self.source, "replace", key), value, key,
                           f"{self.source}: replace")
        text = yaml.safe_dump(raw, sort_keys=False)
        sc = loads(text, source=self.source, name=raw.get("name") or self.name)
        return dataclasses.replace(sc, base_dir=self.base_dir)

    def program(self) -> tuple[dict, ...]:
        """Field breakpoints ``{tau, alpha_deg, pstar}`` with P converted to P* (the typed
        breakpoints are ``self.field.program``)."""
        return tuple({"tau": b.tau, "alpha_deg": b.alpha_deg, "pstar": b.pstar}
                     for b in self.field.program)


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
    return Beam(S=S, extensible=b["extensible"]), phys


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
    beam, phys = _beam(ctx, data["beam"])
    nm = data.get("name") or name or Path(source).stem
    sc = Scenario(name=nm, analysis=ctx.analysis, beam=beam, physical=phys, data=data,
                  text=text, source=source, base_dir=str(Path(source).resolve().parent))
    from .outputs import check_scenario_paths

    check_scenario_paths(sc, ctx.fail)  # every path built from the text: before any work
    _check_analysis(ctx, sc)
    return sc


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return loads(read_text(path), source=str(path))


def _check_analysis(ctx: _Ctx, sc: Scenario):
    f = sc.data.get("field", {})
    a = sc.analysis
    if a in ("branches", "family", "verify"):
        if f.get("pstar") and f.get("P"):
            ctx.fail("field", "give only one of pstar, P")
        open_ended = a == "family" and sc.data["family"]["stop_fraction"] > 0
        has_field = f.get("pstar") or f.get("P") or (sc.physical and sc.physical.Ba)
        if not has_field and not open_ended:
            ctx.fail("field.pstar", "missing: give pstar, P, or beam.physical.Ba"
                     + (" (or family.stop_fraction)" if a == "family" else ""))
        if not f.get("alpha_deg"):
            ctx.fail("field.alpha_deg", "missing required key")
        if has_field and not sc.pstar_window()[1] > 0:
            ctx.fail("field.pstar", f"the upper end must be > 0 (got {sc.pstar_window()[1]:g})")
        if has_field and not math.isfinite(sc.pstar_window()[1]):
            where = ("field.P" if f.get("P") else "field.pstar" if f.get("pstar") else
                     "beam.physical")
            ctx.fail(where, f"gives P* = {sc.pstar_window()[1]:g} (allowed: a finite number)")
    if a == "verify" and sc.data["verify"].get("pstar"):
        hi = sc.pstar_window()[1]
        out = [x for x in sc.data["verify"]["pstar"]["values"] if not 0 < x <= hi]
        if out:
            ctx.fail("verify.pstar", f"{out[0]:g} is outside the diagram's window (allowed: "
                     f"0 < P* <= {hi:g}, the upper end of field.pstar)")
    if a == "fold_locus":
        if not f.get("alpha_deg"):
            ctx.fail("field.alpha_deg", "missing required key")
        bad = [x for x in sc.alphas_deg if not 0.0 < x <= 180.0]
        if bad:
            ctx.fail("field.alpha_deg", f"{bad[0]:g} is out of range (allowed: 0 < alpha <= 180)")
    if a == "family":
        fam = sc.data["family"]
        if fam.get("slenderness") and len(sc.alphas_deg) != 1:
            ctx.fail("field.alpha_deg", "with family.slenderness give one angle")
    if a == "dynamics":
        if not f.get("program"):
            ctx.fail("field.program", "missing required key (a list of {tau, alpha_deg, pstar})")
        ini = sc.data["initial"]
        given = [k for k in ("branch", "imperfection", "from") if ini.get(k) is not None]
        if len(given) != 1:
            ctx.fail("initial", "give exactly one of branch, imperfection, from"
                     + (f" (got {', '.join(given)})" if given else ""))
        if given[0] != "branch" and (ini.get("alpha_deg") is not None or
                                     ini.get("pstar") is not None):
            ctx.fail("initial", "alpha_deg and pstar go with initial.branch only")
        num = sc.data["numerics"]
        if num.get("accuracy") is not None:
            from .accuracy import PRESETS

            both = [k for k in ("N", "rtol", "atol") if num.get(k) is not None]
            if both:
                ctx.fail("numerics.accuracy", f"chooses N, rtol and atol; remove "
                         f"numerics.{both[0]} or numerics.accuracy")
            lo = min(PRESETS[num["integrator"]])
            if num["accuracy"] < lo * (1 - 1e-12):
                ctx.fail("numerics.accuracy", f"{num['accuracy']:g} is tighter than the "
                         f"work-precision study validated for {num['integrator']} (allowed: "
                         f"{lo:g} .. 0.1); give numerics N, rtol and atol yourself")
        dmp = sc.data["model"]["damping"]
        if sc.data["model"]["inertia"] == "none" and dmp["viscous"] <= 0 and dmp[
                "kelvin_voigt"] <= 0:
            ctx.fail("model.damping.viscous", "inertia: none (overdamped) needs viscous > 0")


