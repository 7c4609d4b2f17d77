"""The scenario schema: every key, its kind, default, allowed values and meaning, as one table
(:data:`SCHEMA`); ``hmdyn keys`` prints it (:func:`describe_keys`) and docs/scenarios.md
reproduces it. Validation (:mod:`hmdyn.scenario`) walks this table."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .. import registry
from ..model.labels import LABELS_TEXT, PAPER_LABELS
from ..model.physics import DEFAULT_C_VISC, DEFAULT_DAMPING, DEFAULT_ETA

__all__ = ["SCHEMA", "Key", "TIME_KEYS", "STRENGTH_KEYS", "SI_KEYS", "REQUIRED", "describe_keys",
           "ANALYSES", "BRANCH_LABELS", "PLOTS", "SEGMENT_KEYS", "MAX_SEGMENTS", "SCHEMA_VERSION",
           "key", "DEFAULT_DAMPING"]


SCHEMA_VERSION = 1


#: the analyses a scenario may ask for, and the figures each draws (hmdyn.registry.REGISTRY)
ANALYSES = registry.names()


#: the paper's labels (a programmed magnetization's are checked by hmdyn.model.labels.is_label)
BRANCH_LABELS = PAPER_LABELS



PLOTS = {a.name: a.plots for a in registry.REGISTRY.values()}


class _Required:
    def __repr__(self):
        return "required"


REQUIRED = _Required()

#: the keys of one segment of beam.magnetization, with their defaults (to is required)
SEGMENT_KEYS = {"to": REQUIRED, "magnitude": 1.0, "angle_deg": 0.0}
#: most segments a magnetization may have (each gets a Chebyshev grid of its own)
MAX_SEGMENTS = 32


@dataclass(frozen=True)
class Key:
    """One scenario key: its kind, default, allowed values and meaning."""

    # number | int | bool | str | choice | choices | label | labels | range | program |
    # segments | section | any
    kind: str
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


#: the keys of a breakpoint of field.program: its time (one of), angle, and field strength (one
#: of); the SI ones (t_s, Ba_T, Ba_mT) need beam.physical (hmdyn.scenario.load._check_units)
TIME_KEYS = ("tau", "t_s")
STRENGTH_KEYS = ("pstar", "P", "Ba_T", "Ba_mT")
SI_KEYS = ("t_s", "Ba_T", "Ba_mT")


def _sec(doc, children, analyses=ANALYSES):
    return Key("section", doc, default={}, children=children, analyses=analyses)


SCHEMA: dict[str, Key] = {
    "schema": Key("int", "Scenario format version.", default=SCHEMA_VERSION, choices=(1,)),
    "name": Key("str", "Run name: output is OUTDIR/<name>.h5 etc. Default: the file stem."),
    "description": Key("str", "Free text, stored with the results.", default=""),
    "analysis": Key("choice", "What to compute (a sweep file says analysis: sweep; its keys "
                    "follow this table).", default=REQUIRED, choices=ANALYSES),
    "beam": _sec("The beam. Give exactly one of slenderness, S, physical.", {
        "slenderness": Key("number", "Aspect ratio L/h; S = 12 (L/h)^2 (Eq. 15).", lo=0.0),
        "S": Key("number", "Slenderness ratio A L^2 / I directly.", lo=0.0),
        "physical": _sec("Beam in SI units, converted to S and P* (hmdyn.model.scaling).", {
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
        "magnetization": Key("segments", "Programmed magnetization: segments from the clamp "
                             "{to: zeta at its end, magnitude: m relative to |B0r| (default 1; "
                             "may be 0 or negative), angle_deg: direction phi to the undeformed "
                             "axis, counterclockwise (default 0), or [start, end] turning "
                             "linearly}; ends increasing, the last at 1; at most 32 "
                             "segments. Default: the uniform "
                             "beam (m = 1, phi = 0). fold_locus, family and critical_points "
                             "need the uniform beam.",
                             default=None),
    }),
    "field": _sec("The applied field.", {
        "alpha_deg": Key("range", "Field angle, degrees: a number, a list, or "
                         "{from, to, num}. branches: one or more angles; family: the angles "
                         "of the curves; fold_locus: the sweep (from 180 down); "
                         "critical_points: one angle (any, taken modulo 360).",
                         analyses=("branches", "fold_locus", "family", "verify",
                                   "critical_points")),
        "pstar": Key("range", "Normalised flux density P* = |B0r||Ba|/(G mu0): a number "
                     "(the upper end: the window starts at 0) or {max}. dynamics: one number, "
                     "the P* of the whole field.program (its breakpoints then give none).",
                     analyses=("branches", "family", "verify", "dynamics"), window=True),
        "P": Key("range", "Instead of pstar: P = A L^2 |B0r||Ba| / (E I mu0) (Eq. 15), "
                 "P = S P*/3.", analyses=("branches", "family", "verify", "dynamics"),
                 window=True),
        "program": Key("program", "Field history: a list of breakpoints {tau (or t_s), "
                       "alpha_deg, pstar (or P, Ba_T, Ba_mT)}, piecewise linear in between, "
                       "constant after the last; t_s (s) and Ba_T / Ba_mT (tesla, millitesla) "
                       "need beam.physical (t_s its rho); no strength in any breakpoint when "
                       "field.pstar gives it once.", analyses=("dynamics",)),
        "oscillation": _sec("A drive added to field.program, evaluated at any time (no "
                            "breakpoint per period): alpha_deg += A e sin(psi), P* += B e "
                            "sin(psi), psi = 2 pi f (tau - start) + phase.", {
            "alpha_deg": Key("number", "A: amplitude of the field angle, degrees.", lo=0.0,
                             lo_inclusive=True),
            "pstar": Key("number", "B: amplitude of P*.", lo=0.0, lo_inclusive=True),
            "Ba_T": Key("number", "Instead of pstar: amplitude of |Ba|, T (beam.physical).",
                        lo=0.0, lo_inclusive=True),
            "Ba_mT": Key("number", "Instead of pstar: amplitude of |Ba|, mT (beam.physical).",
                         lo=0.0, lo_inclusive=True),
            "frequency": Key("number", "f: cycles per unit tau.", lo=0.0),
            "frequency_hz": Key("number", "Instead of frequency: Hz (beam.physical with rho).",
                                lo=0.0),
            "phase_deg": Key("number", "The drive's phase at start, degrees.", default=0.0),
            "start": Key("number", "tau where the drive begins (e = 0 before).", lo=0.0,
                         lo_inclusive=True),
            "start_s": Key("number", "Instead of start: seconds (beam.physical with rho).",
                           lo=0.0, lo_inclusive=True),
            "ramp_periods": Key("number", "Envelope e rising smoothly, (1 - cos) / 2, over "
                                "this many periods from start; 0: e jumps to 1 at start.",
                                default=0.0, lo=0.0),
        }, analyses=("dynamics",)),
        "table": Key("str", "Instead of field.program: a CSV file (relative to the scenario) "
                     "with a header naming the columns tau (or t_s), alpha_deg, pstar (or Ba_T, "
                     "Ba_mT), the first row at time 0; interpolated by a cubic spline, held "
                     "after the last row.", analyses=("dynamics",)),
    }),
    "branches": Key("labels", "Branches to keep and plot (default: all found).",
                    analyses=("branches",)),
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
    "critical_points": _sec("The first critical points (folds, pitchforks) at one field "
                            "angle.", {
        "count": Key("int", "How many: those of the first COUNT families born in the "
                     "pitchforks of Eq. 26 at 180 deg, in order of P*.", default=2, lo=1,
                     hi=50),
    }, analyses=("critical_points",)),
    "initial": _sec("Initial state of a dynamic run: exactly one of branch, imperfection, from.", {
        "branch": Key("label", "Start on this static branch at (alpha_deg, pstar)."),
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
                           default=DEFAULT_C_VISC, lo=0.0, lo_inclusive=True),
            "kelvin_voigt": Key("number", "eta in - eta theta_zetazetatau; damping ratio about "
                                "eta omega / 2, so modes above omega = 2/eta are overdamped.",
                                default=DEFAULT_ETA, lo=0.0, lo_inclusive=True),
        }),
    }, analyses=("dynamics",)),
    "numerics": _sec("Discretisation and solver settings.", {
        "N": Key("int", "Chebyshev degree (N + 1 nodes; per segment of beam.magnetization).",
                 default=None, lo=4, hi=512),
        "integrator": Key("choice", "SUNDIALS integrator.", default="cvode",
                          choices=("cvode", "ida"), analyses=("dynamics",)),
        "rtol": Key("number", "Relative tolerance (at least 1e-14, some 50 times float64's "
                    "round-off).", default=None, lo=1e-14,
                    lo_inclusive=True, hi=1.0, hi_inclusive=False, analyses=("dynamics",)),
        "atol": Key("number", "Absolute tolerance, rad (at least 1e-15: the error estimate's "
                    "rerun takes atol / 10, the round-off of a state of order 1 rad; below it "
                    "the error weights overflow).", default=None, lo=1e-15, lo_inclusive=True,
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
        "gif": _sec("Animated GIF OUTDIR/<name>.gif of the beam (hmdyn.results.animate).", {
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


def key(dotted: str) -> Key:
    """The schema entry of a dotted key path (``"numerics.N"``)."""
    spec, k = SCHEMA, None
    for part in dotted.split("."):
        k = spec[part]
        spec = k.children
    return k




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
            "program": "list of {tau | t_s, alpha_deg, pstar | P | Ba_T | Ba_mT}",
            "segments": "list of {to, magnitude, angle_deg | [start, end]}",
            "label": LABELS_TEXT,
            "labels": "list of: " + LABELS_TEXT,
        }.get(key.kind, key.kind)
        if key.kind == "int" and key.choices:
            allowed = " | ".join(map(str, key.choices))
        d = "required" if key.default is REQUIRED else ("" if key.default is None else
                                                         str(key.default).lower()
                                                         if isinstance(key.default, bool)
                                                         else str(key.default))
        rows.append((p, allowed, d, key.doc))
    return rows
