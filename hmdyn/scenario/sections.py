"""Typed, frozen views of a validated scenario's sections (field, initial, model, numerics,
output, limits, family, verify, critical_points), built from the normalised key tree.

The key tree comes out of :func:`hmdyn.scenario.loads` with every default of the schema
(:data:`hmdyn.scenario.SCHEMA`) applied, so no field here has a default of its own: the
schema states each default once. A section an analysis does not use is None. Units are
converted here, at the boundary: the file speaks P* and degrees, the code inside may read
P and radians as well (``sc.field.program[0].P``, ``.alpha``). SI values (``t_s``, ``Ba_T``,
``Ba_mT``, ``frequency_hz``, ``start_s``) are converted with the scenario's ``beam.physical``
(:class:`hmdyn.model.scaling.Physical`): inside, every time is tau and every strength P*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..model.physics import Beam, P_to_pstar, pstar_to_P
from ..model.scaling import Physical

__all__ = ["Breakpoint", "Oscillation", "Field", "Initial", "Damping", "Model", "Numerics", "Gif",
           "Output", "Limits", "Family", "Verify", "CriticalPoints", "build", "tau_of", "pstar_of"]


@dataclass(frozen=True)
class Breakpoint:
    """One breakpoint of ``field.program``, in both units: ``alpha_deg`` and ``alpha`` (rad),
    ``pstar`` and ``P = S P* / 3`` (Eq. 15); the one the file gave is kept to the bit."""

    tau: float
    alpha_deg: float
    pstar: float
    P: float

    @property
    def alpha(self) -> float:
        """Field angle, rad."""
        return math.radians(self.alpha_deg)


@dataclass(frozen=True)
class Oscillation:
    """``field.oscillation`` in the program's units: amplitudes ``alpha_deg`` (deg) and
    ``pstar``, ``frequency`` (cycles per unit tau), ``phase_deg``, ``start`` (tau) and
    ``ramp_periods``; SI keys converted (``si``: the keys the file gave in SI)."""

    alpha_deg: float
    pstar: float
    frequency: float
    phase_deg: float
    start: float
    ramp_periods: float
    si: tuple[str, ...] = ()

    @property
    def period(self) -> float:
        """One period of the drive, tau."""
        return 1.0 / self.frequency


@dataclass(frozen=True)
class Field:
    """``field``: the angles (``alpha_deg``, a tuple, empty when not given), the program
    (dynamics; empty otherwise) and ``window``, the key that gives the P* window of a static
    analysis: ``"pstar"``, ``"P"`` or None (then beam.physical.Ba, or none; the window itself,
    in P*, is :meth:`hmdyn.scenario.Scenario.pstar_window`); a dynamic run's ``oscillation``
    and ``table`` (the CSV file's path as given), None when not given."""

    alpha_deg: tuple[float, ...]
    program: tuple[Breakpoint, ...]
    window: str | None
    oscillation: Oscillation | None = None
    table: str | None = None

    @property
    def alpha(self) -> tuple[float, ...]:
        """The angles, rad."""
        return tuple(math.radians(a) for a in self.alpha_deg)


@dataclass(frozen=True)
class Initial:
    """``initial`` of a dynamic run: exactly one of ``branch``, ``imperfection``,
    ``from_path`` (the key ``from``). ``alpha_deg`` and ``pstar`` are those of the starting
    equilibrium: as given, else the program's first breakpoint's (None without a branch)."""

    branch: str | None
    alpha_deg: float | None
    pstar: float | None
    imperfection: float | None
    from_path: str | None


@dataclass(frozen=True)
class Damping:
    """``model.damping``: ``viscous`` c (+ c theta_tau) and ``kelvin_voigt`` eta
    (- eta theta_zetazetatau) added to Eq. 16b."""

    viscous: float
    kelvin_voigt: float


@dataclass(frozen=True)
class Model:
    """``model``: the inertia level and the damping of Eq. 16b."""

    inertia: str
    damping: Damping


@dataclass(frozen=True)
class Numerics:
    """``numerics``; None where the file leaves the choice to the analysis (N, rtol, atol,
    max_order, accuracy), and for keys the analysis does not use."""

    N: int | None
    integrator: str | None
    rtol: float | None
    atol: float | None
    max_order: int | None
    accuracy: float | None
    error_estimate: bool | None


@dataclass(frozen=True)
class Gif:
    """``output.gif``."""

    enabled: bool
    frames: int
    fps: float
    dpi: int
    warp: bool
    inset: bool


@dataclass(frozen=True)
class Output:
    """``output``; ``plots`` None means the analysis' default figures; ``every`` and ``gif``
    are None outside dynamics."""

    plots: tuple[str, ...] | None
    axis: str
    dpi: int
    every: float | None
    gif: Gif | None


@dataclass(frozen=True)
class Limits:
    """``limits``, GiB."""

    memory_gib: float
    output_gib: float


@dataclass(frozen=True)
class Family:
    """``family``; ``slenderness`` is a tuple of aspect ratios, or None."""

    branch: str
    stop_fraction: float
    slenderness: tuple[float, ...] | None
    workspace: bool


@dataclass(frozen=True)
class Verify:
    """``verify``; ``pstar`` is a tuple of P*, or None (then ``samples`` per branch)."""

    samples: int
    pstar: tuple[float, ...] | None
    amplitude: float


@dataclass(frozen=True)
class CriticalPoints:
    """``critical_points``: how many critical points to locate."""

    count: int


def _values(r) -> tuple[float, ...] | None:
    return tuple(r["values"]) if r else None


def _section(cls, d: dict | None, **nested):
    """``cls`` from the key tree ``d`` (None when the analysis has no such section)."""
    if d is None:
        return None
    names = cls.__dataclass_fields__
    return cls(**{k: nested[k] if k in nested else d.get(k) for k in names})


def tau_of(t_s: float, phys: Physical) -> float:
    """Seconds -> tau: ``tau = t / T0``, ``T0 = sqrt(rho A L^4 / (E I))`` (Eq. 15)."""
    return t_s / phys.time_scale


def pstar_of(key: str, value: float, phys: Physical | None) -> float:
    """P* of a field strength given as ``pstar``, ``Ba_T`` or ``Ba_mT`` (``|B0r||Ba|/(G mu0)``,
    Sec. 3); a strength in mT is divided by 1000 exactly as a tesla value is written."""
    if key == "pstar":
        return value
    return phys.pstar(value if key == "Ba_T" else value / 1000.0)


def _breakpoint(bp: dict, S: float, phys: Physical | None) -> Breakpoint:
    tau = bp["tau"] if "tau" in bp else tau_of(bp["t_s"], phys)
    if "P" in bp:
        return Breakpoint(tau, bp["alpha_deg"], float(P_to_pstar(bp["P"], S)), bp["P"])
    key = next(k for k in ("pstar", "Ba_T", "Ba_mT") if k in bp)
    pstar = float(pstar_of(key, bp[key], phys))
    return Breakpoint(tau, bp["alpha_deg"], pstar, float(pstar_to_P(pstar, S)))


def _oscillation(o: dict | None, phys: Physical | None) -> Oscillation | None:
    if not o:
        return None
    si = tuple(k for k in ("Ba_T", "Ba_mT", "frequency_hz", "start_s") if o.get(k) is not None)
    key = next((k for k in ("Ba_T", "Ba_mT") if o.get(k) is not None), "pstar")
    f = o["frequency"] if o.get("frequency") is not None else o["frequency_hz"] * (
        phys.time_scale)  # cycles per second times seconds per unit tau
    start = o["start"] if o.get("start") is not None else (
        tau_of(o["start_s"], phys) if o.get("start_s") is not None else 0.0)
    return Oscillation(alpha_deg=float(o.get("alpha_deg") or 0.0),
                       pstar=float(pstar_of(key, o.get(key) or 0.0, phys)), frequency=float(f),
                       phase_deg=float(o["phase_deg"]), start=float(start),
                       ramp_periods=float(o["ramp_periods"]), si=si)


def build(data: dict, beam: Beam, phys: Physical | None = None) -> dict:
    """The typed sections of the validated key tree ``data`` of a scenario on ``beam`` (SI keys
    converted with ``phys``), by attribute name of :class:`hmdyn.scenario.Scenario`."""
    f = data.get("field") or {}
    program = tuple(_breakpoint(bp, beam.S, phys) for bp in f.get("program") or ())
    window = next((k for k in ("pstar", "P") if f.get(k)), None)
    field = Field(alpha_deg=_values(f.get("alpha_deg")) or (), program=program, window=window,
                  oscillation=_oscillation(f.get("oscillation"), phys), table=f.get("table"))
    ini = data.get("initial")
    initial = None
    if ini is not None:
        on_branch = bool(ini.get("branch"))

        def start(k):
            if ini.get(k) is not None or not on_branch or not program:
                return ini.get(k)
            return getattr(program[0], k)

        initial = Initial(branch=ini.get("branch"), alpha_deg=start("alpha_deg"),
                          pstar=start("pstar"), imperfection=ini.get("imperfection"),
                          from_path=ini.get("from"))
    m = data.get("model")
    model = None if m is None else Model(m["inertia"], _section(Damping, m["damping"]))
    out = data.get("output")
    fam, ver = data.get("family"), data.get("verify")
    return {
        "field": field, "initial": initial, "model": model,
        "numerics": _section(Numerics, data.get("numerics")),
        "output": _section(Output, out, plots=None if out is None else out.get("plots"),
                           gif=None if out is None else _section(Gif, out.get("gif"))),
        "limits": _section(Limits, data.get("limits")),
        "family": None if fam is None else _section(
            Family, fam, slenderness=_values(fam.get("slenderness"))),
        "verify": None if ver is None else _section(Verify, ver,
                                                    pstar=_values(ver.get("pstar"))),
        "critical_points": _section(CriticalPoints, data.get("critical_points")),
    }
