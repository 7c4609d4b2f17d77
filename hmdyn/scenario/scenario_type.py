"""The scenario object: a validated scenario file as a frozen, picklable value.

:class:`Scenario` is what every analysis reads; :func:`hmdyn.scenario.loads` builds it (the
schema, the paths and the analysis's own checks, in that order). It lives apart from the
validation so that the analyses, which the validation calls (their ``validate`` hooks), can
name it without an import cycle.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import yaml

from ..model.physics import Beam, P_to_pstar
from ..model.scaling import Physical
from . import sections
from .schema import SCHEMA
from .yamlread import parse_yaml

__all__ = ["Scenario"]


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
    #: the validation this scenario passed (:func:`hmdyn.scenario.loads`): :meth:`replace`
    #: validates the overridden text with it, exactly like a file
    loader: Callable[..., Scenario] = dataclasses.field(repr=False, compare=False)
    # the typed sections (hmdyn.scenario.sections), built from ``data``: None where the analysis has
    # none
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
        for k, v in sections.build(self.data, self.beam, self.physical).items():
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
        sc = self.loader(text, source=self.source, name=raw.get("name") or self.name)
        return dataclasses.replace(sc, base_dir=self.base_dir)

    def program(self) -> tuple[dict, ...]:
        """Field breakpoints ``{tau, alpha_deg, pstar}`` with P converted to P* (the typed
        breakpoints are ``self.field.program``)."""
        return tuple({"tau": b.tau, "alpha_deg": b.alpha_deg, "pstar": b.pstar}
                     for b in self.field.program)
