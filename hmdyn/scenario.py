"""Scenario files (YAML) -> validated, frozen scenarios. Every key, its default and its meaning.

The schema is a table (:data:`SCHEMA`); validation walks it and reports the first problem as one
line naming the file, the key path, the bad value, the allowed values and, for a misspelt key or
value, the closest valid one. ``hmdyn keys`` prints the table; docs/scenarios.md reproduces it.
"""

from __future__ import annotations

import dataclasses
import math
import re
import reprlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import analyses, sections
from .errors import ScenarioError
from .errors import closest as _closest
from .outputs import one_line
from .physics import Beam, P_to_pstar, slenderness_to_S
from .scaling import Physical

__all__ = ["ScenarioError", "Scenario", "load", "loads", "SCHEMA", "describe_keys", "ANALYSES",
           "excerpt", "check_value", "key", "Key"]

SCHEMA_VERSION = 1
#: the analyses a scenario may ask for, and the figures each draws (hmdyn.analyses.REGISTRY)
ANALYSES = analyses.names()
BRANCH_LABELS = tuple(f"B{k}" for k in range(1, 10))
PLOTS = {a.name: a.plots for a in analyses.REGISTRY.values()}


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads YAML 1.2 floats such as ``101e3`` (PyYAML's 1.1 takes them as text)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?|[0-9][0-9_]*[eE][-+]?[0-9]+
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?|\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


#: most nodes that YAML aliases may add to a document beyond those written out: a scenario
#: reuses a block a few times at most, while a 1 KB alias bomb expands to 10^9 nodes
ALIAS_LIMIT = 1000
#: deepest nesting of YAML collections a scenario may use (the schema is 4 levels deep)
DEPTH_LIMIT = 32
#: longest excerpt of a value an error message prints (a scenario value may be huge)
EXCERPT = 60

_repr = reprlib.Repr()
_repr.maxlevel, _repr.maxlist, _repr.maxtuple, _repr.maxdict = 3, 6, 6, 4
_repr.maxstring = _repr.maxother = _repr.maxlong = EXCERPT

def excerpt(v) -> str:
    """A short, clipped, one-line rendering of a value for an error message (repr for text)."""
    s = _repr.repr(v) if isinstance(v, str | list | dict | tuple | int) else str(v)
    s = one_line(s)
    return s if len(s) <= EXCERPT + 10 else s[:EXCERPT] + "..."


class _Required:
    def __repr__(self):
        return "required"


REQUIRED = _Required()


@dataclass(frozen=True)
class Key:
    """One scenario key: its kind, default, allowed values and meaning."""

    kind: str  # number | int | bool | str | choice | choices | range | program | section | any
    doc: str
    default: Any = None
    choices: tuple = ()
    lo: float | None = None
    hi: float | None = None
    children: dict = field(default_factory=dict)
    analyses: tuple = ANALYSES
    lo_inclusive: bool = False
    hi_inclusive: bool = True
    per_analysis: dict | None = None  # choices: the allowed values per analysis
    window: bool = False  # range: a P* window (a number or {max}), not a list of values


def _sec(doc, children, analyses=ANALYSES):
    return Key("section", doc, default={}, children=children, analyses=analyses)


SCHEMA: dict[str, Key] = {
    "schema": Key("int", "Scenario format version.", default=SCHEMA_VERSION, choices=(1,)),
    "name": Key("str", "Run name: output is OUTDIR/<name>.h5 etc. Default: the file stem."),
    "description": Key("str", "Free text, stored with the results.", default=""),
    "analysis": Key("choice", "What to compute.", default=REQUIRED, choices=ANALYSES),
    "beam": _sec("The beam. Give exactly one of slenderness, S, physical.", {
        "slenderness": Key("number", "Aspect ratio L/h; S = 12 (L/h)^2 (Eq. 15).", lo=0.0),
        "S": Key("number", "Slenderness ratio A L^2 / I directly.", lo=0.0),
        "physical": _sec("Beam in SI units, converted to S and P* (hmdyn.scaling).", {
            "L": Key("number", "Length, m.", default=REQUIRED, lo=0.0),
            "h": Key("number", "Thickness, m.", default=REQUIRED, lo=0.0),
            "E": Key("number", "Young's modulus, Pa (or give G; E = 3 G).", lo=0.0),
            "G": Key("number", "Shear modulus, Pa (incompressible: G = E / 3).", lo=0.0),
            "Br": Key("number", "Residual flux density |B0r|, T.", default=REQUIRED, lo=0.0),
            "Ba": Key("number", "Applied flux density |Ba|, T; sets P* when field gives none.",
                      lo=0.0),
            "rho": Key("number", "Density, kg/m^3; reports the time unit in seconds.", lo=0.0),
        }),
        "extensible": Key("bool", "Keep the P^2/2S stretching term and eps (Eq. 18a).",
                          default=True),
    }),
    "field": _sec("The applied field.", {
        "alpha_deg": Key("range", "Field angle, degrees: a number, a list, or "
                         "{from, to, num}. branches: one or more angles; family: the angles "
                         "of the curves; fold_locus: the sweep (from 180 down).",
                         analyses=("branches", "fold_locus", "family", "verify")),
        "pstar": Key("range", "Normalised flux density P* = |B0r||Ba|/(G mu0): a number "
                     "(the upper end: the window starts at 0) or {max}.",
                     analyses=("branches", "family", "verify"), window=True),
        "P": Key("range", "Instead of pstar: P = A L^2 |B0r||Ba| / (E I mu0) (Eq. 15), "
                 "P = S P*/3.", analyses=("branches", "family", "verify"), window=True),
        "program": Key("program", "Field history: a list of breakpoints {tau, alpha_deg, "
                       "pstar (or P)}, piecewise linear in between, constant after the last.",
                       analyses=("dynamics",)),
    }),
    "branches": Key("choices", "Branches to keep and plot (default: all found).",
                    choices=BRANCH_LABELS, analyses=("branches",)),
    "family": _sec("One branch over several angles or slendernesses (Figs. 2, 4, 9, 10).", {
        "branch": Key("choice", "Which branch.", default="B3", choices=("B2", "B3")),
        "stop_fraction": Key("number", "End each curve where theta_L reaches this fraction of "
                             "its limit (alpha for B2, -2 pi + alpha for B3), as the paper's "
                             "0.999 (Sec. 3 and 4); 0 = use the P*/P range instead.",
                             default=0.0, lo=0.0, hi=1.0),
        "slenderness": Key("range", "Instead of several angles: several aspect ratios L/h "
                           "(Fig. 2); field.alpha_deg is then one angle."),
        "workspace": Key("bool", "Also compute the region swept by the tip (Figs. 4c, 10).",
                         default=False),
    }, analyses=("family",)),
    "verify": _sec("Stability verified by perturbation along the branch diagram of field.", {
        "samples": Key("int", "Points per branch, evenly in P* over 5-95 % of its span.",
                       default=3, lo=1, hi=50),
        "pstar": Key("range", "Instead of samples: verify every branch at these P*."),
        "amplitude": Key("number", "Perturbation size (largest nodal theta), rad.",
                         default=1e-4, lo=0.0),
    }, analyses=("verify",)),
    "initial": _sec("Initial state of a dynamic run: exactly one of branch, imperfection, from.", {
        "branch": Key("choice", "Start on this static branch at (alpha_deg, pstar).",
                      choices=BRANCH_LABELS),
        "alpha_deg": Key("number", "Field angle of the starting equilibrium (default: the "
                         "program's first)."),
        "pstar": Key("number", "P* of the starting equilibrium (default: the program's first).",
                     lo=0.0),
        "imperfection": Key("number", "Straight beam with tip angle AMPLITUDE (rad) in the "
                            "first mode shape sin(pi zeta / 2)."),
        "from": Key("str", "Continue from the last state of this result file (relative to the "
                    "scenario file)."),
    }, analyses=("dynamics",)),
    "model": _sec("Which terms the dynamic model carries.", {
        "inertia": Key("choice", "full: rotary + translational (Eq. 16b); translational: no "
                       "rotary 1/S term; none: overdamped gradient flow c theta_tau = force.",
                       default="full", choices=("full", "translational", "none")),
        "damping": _sec("Damping added to Eq. 16b (the paper has none).", {
            "viscous": Key("number", "c in + c theta_tau (rotational viscous); first-mode "
                           "damping ratio about 0.43 c on B3 at 180 deg (L/h = 20.5).",
                           default=0.3, lo=0.0, lo_inclusive=True),
            "kelvin_voigt": Key("number", "eta in - eta theta_zetazetatau; damping ratio about "
                                "eta omega / 2, so modes above omega = 2/eta are overdamped.",
                                default=0.01, lo=0.0, lo_inclusive=True),
        }),
    }, analyses=("dynamics",)),
    "numerics": _sec("Discretisation and solver settings.", {
        "N": Key("int", "Chebyshev degree (N + 1 nodes).", default=None, lo=4, hi=512),
        "integrator": Key("choice", "SUNDIALS integrator.", default="cvode",
                          choices=("cvode", "ida"), analyses=("dynamics",)),
        "rtol": Key("number", "Relative tolerance.", default=None, lo=0.0, hi=1.0,
                    hi_inclusive=False, analyses=("dynamics",)),
        "atol": Key("number", "Absolute tolerance.", default=None, lo=0.0,
                    analyses=("dynamics",)),
        "max_order": Key("int", "Cap on the BDF order (1-5); default: from the damping.",
                         default=None, lo=1, hi=5, analyses=("dynamics",)),
        "accuracy": Key("number", "Target error of theta_L, rad (history away from snaps, "
                        "snap angle, final state): chooses N, rtol and atol from the "
                        "work-precision study (hmdyn bench); excludes N, rtol, atol.",
                        default=None, lo=0.0, hi=0.1, analyses=("dynamics",)),
        "error_estimate": Key("bool", "Rerun at rtol/10, atol/10 and report the largest "
                              "tip-angle difference (or the Chebyshev tail if larger) as "
                              "/solver error_estimate (rad), with its parts.",
                              default=True, analyses=("dynamics",)),
    }),
    "output": _sec("What to write besides OUTDIR/<name>.h5.", {
        "plots": Key("choices", "Figures to draw (PNG); per analysis: " + "; ".join(
                         f"{a}: {', '.join(v)}" for a, v in PLOTS.items()) + ".", default=None,
                     choices=tuple(sorted({p for v in PLOTS.values() for p in v})),
                     per_analysis=PLOTS),
        "axis": Key("choice", "Horizontal axis of static plots.", default="pstar",
                    choices=("pstar", "P")),
        "dpi": Key("int", "Figure resolution.", default=150, lo=30, hi=1200),
        "every": Key("number", "Output interval in tau.", default=1.0, lo=0.0,
                     analyses=("dynamics",)),
        "gif": _sec("Animated GIF OUTDIR/<name>.gif of the beam (hmdyn.animate).", {
            "enabled": Key("bool", "Write the GIF.", default=True),
            "frames": Key("int", "Number of frames.", default=150, lo=2, hi=5000),
            "fps": Key("number", "Frames per second (a GIF stores delays in hundredths of a "
                       "second: at most 100, at least 0.01).", default=20.0, lo=0.01, hi=100.0,
                       lo_inclusive=True),
            "dpi": Key("int", "Pixels per inch (the figure is 6 x 4.5 in).", default=80, lo=10,
                       hi=600),
            "warp": Key("bool", "Warp time so the snap plays in slow motion (said on the "
                        "frame).", default=True),
            "inset": Key("bool", "Inset: theta_L against the swept field over the static "
                         "branches.", default=True),
        }, analyses=("dynamics",)),
    }),
    "limits": _sec("Resource limits checked before a run starts (hmdyn check says the same).", {
        "memory_gib": Key("number", "Refuse a run whose estimated memory exceeds this, GiB.",
                          default=4.0, lo=0.0),
        "output_gib": Key("number", "Refuse a run whose estimated output (result file and "
                          "figures) exceeds this, GiB.", default=2.0, lo=0.0),
    }),
}


# ---------------------------------------------------------------------------------------------
def _fmt(v) -> str:
    return excerpt(v)


def _kfmt(k) -> str:
    """A key as it appears in a key path (a clipped excerpt unless it is plain text)."""
    return k if isinstance(k, str) and re.fullmatch(r"[\w.-]{1,40}", k) else excerpt(k)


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


def _where(node) -> str:
    m = node.start_mark
    return f"line {m.line + 1} column {m.column + 1}"


def _check_nodes(source: str, root) -> None:
    """Refuse duplicate keys, recursive or expanding aliases and deep nesting in a composed
    YAML document, before anything is constructed from it.

    An alias is the same node object reached twice: the expanded size is counted per node
    (memoised), so a billion-laughs document is measured in microseconds and never built.
    """
    size: dict[int, int] = {}
    busy: set[int] = set()

    def fail(path, msg):
        raise ScenarioError(one_line(f"{source}: {path or '(top level)'}: {msg}"))

    def walk(node, path, depth):
        if id(node) in size:
            return size[id(node)]
        if id(node) in busy:
            fail(path, f"a recursive YAML alias (line {node.start_mark.line + 1})")
        if depth > DEPTH_LIMIT:
            fail(path, f"nested deeper than {DEPTH_LIMIT} levels")
        busy.add(id(node))
        n = 1
        if isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                n += walk(item, f"{path}[{i}]", depth + 1)
        elif isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for k, v in node.value:
                key = k.value if isinstance(k, yaml.ScalarNode) else None
                sub = f"{path}.{_kfmt(key)}" if path else _kfmt(key)
                if key is not None and k.tag != "tag:yaml.org,2002:merge":
                    ident = (k.tag, key)
                    if ident in seen:
                        fail(sub, f"duplicate key (at {seen[ident]} and {_where(k)}); give it "
                             "once")
                    seen[ident] = _where(k)
                n += walk(k, sub, depth + 1) + walk(v, sub, depth + 1)
        busy.discard(id(node))
        size[id(node)] = n
        return n

    total = walk(root, "", 0)
    if total - len(size) > ALIAS_LIMIT:
        fail("", f"YAML aliases expand the document by {total - len(size)} values "
             f"(allowed: {ALIAS_LIMIT}); write the values out")


def _parse(text: str, source: str):
    """The YAML document as Python data, bounded (see :func:`_check_nodes`)."""
    loader = None
    try:
        loader = _Loader(text)  # the reader refuses control characters here already
        node = loader.get_single_node()
        if node is None:
            return None
        _check_nodes(source, node)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(one_line(f"{source}: YAML syntax error{where}: "
                                     f"{excerpt(problem)[:200]}")) from None
    except ScenarioError:
        raise
    except RecursionError:
        raise ScenarioError(f"{source}: YAML nested too deeply (allowed: {DEPTH_LIMIT} "
                            "levels)") from None
    except ValueError as exc:  # e.g. a 5000-digit integer, a date that does not exist
        raise ScenarioError(one_line(f"{source}: a YAML value cannot be read: "
                                     f"{excerpt(str(exc))}")) from None
    finally:
        if loader is not None:
            loader.dispose()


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


def decode(data: bytes, source: str) -> str:
    """Scenario bytes as text: UTF-8 (a BOM allowed), else one line saying what it is."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ScenarioError(f"{source}: not UTF-8 text (it starts with a UTF-16/32 byte order "
                            "mark); save it as UTF-8")
    if b"\x00" in data:
        raise ScenarioError(f"{source}: not UTF-8 text (it contains NUL bytes: a binary "
                            "file?)")
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ScenarioError(f"{source}: not UTF-8 text (byte 0x{data[exc.start]:02x} at line "
                            f"{line}); save it as UTF-8") from None


#: largest scenario file read (a scenario is a few hundred bytes; a long program a few MB)
MAX_BYTES = 16 * 2**20


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return loads(read_text(path), source=str(path))


def parse_yaml(text: str, source: str):
    """Scenario YAML text as Python data, bounded like :func:`loads` reads it (duplicate keys,
    alias expansion and nesting refused in one line); for documents that are not scenarios
    themselves (sweeps)."""
    return _parse(text, source)


def read_text(path: str | Path) -> str:
    """The text of a scenario file: a regular UTF-8 file of at most MAX_BYTES, else one line."""
    p = Path(path)
    src = one_line(str(p))
    try:
        if p.exists() and not p.is_dir() and not p.is_file():
            raise ScenarioError(f"{src}: not a regular file (a device or a pipe); give a "
                                "scenario file")
        if p.is_file() and p.stat().st_size > MAX_BYTES:
            raise ScenarioError(f"{src}: {p.stat().st_size} bytes (allowed: at most "
                                f"{MAX_BYTES} for a scenario file)")
        data = p.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(f"{src}: no such file") from None
    except IsADirectoryError:
        raise ScenarioError(f"{src}: is a folder, not a scenario file") from None
    except OSError as exc:
        raise ScenarioError(f"{src}: cannot read ({exc.strerror})") from None
    return decode(data, src)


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


def describe_keys(spec: dict | None = None, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """Rows ``(key path, allowed, default, meaning)`` of the whole schema, for docs."""
    spec = SCHEMA if spec is None else spec
    rows = []
    for k, key in spec.items():
        p = f"{prefix}.{k}" if prefix else k
        if key.kind == "section":
            rows.append((p, "mapping", "", key.doc))
            rows.extend(describe_keys(key.children, p))
            continue
        allowed = {
            "number": "number" + (f" {'>=' if key.default == 0.0 or key.lo_inclusive else '>'} "
                                  f"{key.lo:g}" if key.lo is not None else "")
                      + (f", {'<=' if key.hi_inclusive else '<'} {key.hi:g}"
                         if key.hi is not None else ""),
            "int": "integer" + (f" in [{key.lo}, {key.hi}]" if key.lo is not None else ""),
            "bool": "true | false",
            "str": "text",
            "choice": " | ".join(map(str, key.choices)),
            "choices": "list of: " + ", ".join(map(str, key.choices)),
            "range": ("number | {max}" if key.window else
                      "number | list | {from, to, num}"),
            "program": "list of {tau, alpha_deg, pstar | P}",
        }.get(key.kind, key.kind)
        if key.kind == "int" and key.choices:
            allowed = " | ".join(map(str, key.choices))
        d = "required" if key.default is REQUIRED else ("" if key.default is None else
                                                         str(key.default).lower()
                                                         if isinstance(key.default, bool)
                                                         else str(key.default))
        rows.append((p, allowed, d, key.doc))
    return rows
