"""Key paths into a scenario's key tree: ``model.damping.viscous``, ``field.program[2].tau``,
``field.program[*].pstar`` (every breakpoint), ``beam.magnetization[1].angle_deg`` (a
segment's key), in the notation of hmdyn's error messages.

:func:`parse` checks a path against a key schema (the scenario's ``hmdyn.scenario.SCHEMA``, with
a did-you-mean); :func:`assign`
sets it in a raw (not yet validated) key tree, creating absent sections. Sweeps and
:meth:`hmdyn.scenario.Scenario.replace` use both, so a key is written the same way everywhere.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..errors import ScenarioError
from ..errors import closest as _closest
from .schema import STRENGTH_KEYS, TIME_KEYS

__all__ = ["parse", "assign", "short", "fail"]

_SEG = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+|\*)\])?$")


@dataclass(frozen=True)
class _Leaf:
    """A key of one list entry (a field.program breakpoint, a beam.magnetization segment): a
    value, no children."""

    kind: str = "number"
    children: dict = field(default_factory=dict)


_BREAKPOINT_KEY = _Leaf()
#: the keys of one entry of each kind of list, and what the entries are called
_ENTRIES = {"program": ((*TIME_KEYS, "alpha_deg", *STRENGTH_KEYS), "breakpoint"),
            "segments": (("to", "magnitude", "angle_deg"), "segment")}


def short(v, n=40) -> str:
    """A value clipped to ``n`` characters for a one-line message."""
    s = repr(v) if isinstance(v, str) else str(v)
    return s if len(s) <= n else s[: n - 3] + "..."


def fail(source, path, msg):
    """Raise the one-line :class:`ScenarioError` ``source: path: msg``."""
    raise ScenarioError(f"{source}: {path}: {msg}")


def parse(schema: dict, source: str, where: str, key: str) -> list[tuple[str, int | str | None]]:
    """``field.program[2].tau`` -> [("field", None), ("program", 2), ("tau", None)], checked
    against ``schema`` (name -> :class:`hmdyn.scenario.Key`; did-you-mean on a misspelt part)."""
    if not isinstance(key, str) or not key:
        fail(source, where, f"{short(key)} is not a key path (like field.program[2].tau)")
    out = []
    spec = schema
    parts = key.split(".")
    k = None
    for i, part in enumerate(parts):
        m = _SEG.match(part)
        if not m:
            fail(source, where, f"{short(key)}: {short(part)} is not a key or key[index]")
        name, idx = m.group(1), m.group(2)
        if not spec or name not in spec:
            options = list(spec) if spec else []
            fail(source, where, f"{short(key)}: unknown key {name!r}{_closest(name, options)}"
                 + (f" (allowed: {', '.join(options)})" if options else ""))
        k = spec[name]
        if name in ("schema", "analysis", "name", "description"):
            fail(source, where, f"{key}: cannot be varied (allowed: any key of the "
                 "base scenario's beam, field, initial, model, numerics, output)")
        if k.kind in _ENTRIES and idx is None and i == len(parts) - 1:
            out.append((name, None))  # the whole list (of breakpoints, of segments)
            spec = {}
            continue
        if k.kind in _ENTRIES:
            keys, entry = _ENTRIES[k.kind]
            if idx is None or i == len(parts) - 1:
                fail(source, where, f"{key}: name one key of a {entry}, e.g. "
                     f"{'.'.join(parts[:i] + [name])}[1].{keys[-1 if entry == 'segment' else 0]}"
                     f", or [*] for every {entry}")
            out.append((name, "*" if idx == "*" else int(idx)))
            spec = {c: _BREAKPOINT_KEY for c in keys}
            k = None
            continue
        if idx is not None:
            fail(source, where, f"{key}: {name} is not a list")
        out.append((name, None))
        spec = k.children if k.kind == "section" else {}
    if k is not None and k.kind == "section":
        fail(source, where, f"{key}: a section; name one of its keys")
    return out


def assign(raw: dict, segs, value, key: str, source: str):
    """Set ``key`` (parsed into ``segs``) in a raw scenario tree, creating absent sections."""
    cur = raw
    for j, (name, idx) in enumerate(segs):
        last = j == len(segs) - 1
        if idx is None:
            if last:
                cur[name] = value
                return
            nxt = cur.get(name)
            if nxt is None:
                nxt = cur[name] = {}
            if not isinstance(nxt, dict):
                fail(source, key, f"the base gives {name} as {short(nxt)}, not a mapping")
            cur = nxt
            continue
        prog = cur.get(name)
        if not isinstance(prog, list):
            fail(source, key, f"the base scenario has no {name} list to index")
        idxs = range(len(prog)) if idx == "*" else [idx]
        if idx != "*" and idx >= len(prog):
            fail(source, key, f"index {idx} is out of range (the base {name} has "
                 f"{len(prog)} entries: 0..{len(prog) - 1})")
        rest = segs[j + 1 :]
        for i in idxs:
            if not isinstance(prog[i], dict):
                fail(source, key, f"the base {name}[{i}] is not a mapping")
            assign(prog[i], rest, value, key, source)
        return
