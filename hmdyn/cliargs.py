"""Argument types of the command line: every flag is checked like the scenario key it stands
for, and a mistake is one line naming the flag, the value and the allowed values."""

from __future__ import annotations

import argparse
from pathlib import Path


def _number(name, positive=False):
    """argparse type: a finite number (``positive``: > 0), with a one-line error naming it."""

    def conv(s):
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {s!r}") from None
        if v != v or abs(v) == float("inf"):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {s!r}")
        if positive and not v > 0:
            raise argparse.ArgumentTypeError(f"{name} must be a positive number, got {s!r}")
        return v

    return conv


def _count(name):
    """argparse type: a positive integer, with a one-line error naming it."""

    def conv(s):
        try:
            v = int(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a positive integer, got {s!r}") \
                from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be a positive integer, got {s!r}")
        return v

    return conv


def _positive(name):
    return _number(name, positive=True)


def _key(spec):
    """argparse type: a flag checked exactly as the scenario key ``spec`` (a dotted path of
    hmdyn.scenario.SCHEMA, or a Key) checks its value; a one-line error naming the flag."""
    from .scenario import Key, ScenarioError, check_value
    from .scenario import key as schema_key

    k = spec if isinstance(spec, Key) else schema_key(spec)

    def conv(s):
        try:
            v = int(s) if k.kind == "int" else float(s)
        except ValueError:
            what = "an integer" if k.kind == "int" else "a number"
            raise argparse.ArgumentTypeError(f"must be {what}, got {s!r}") from None
        try:
            return check_value(v, k)
        except ScenarioError as exc:
            where = f", as scenario key {spec}" if isinstance(spec, str) else ""
            raise argparse.ArgumentTypeError(f"{str(exc).removesuffix(')')}{where})"
                                             if str(exc).endswith(")") else str(exc)) from None

    return conv


def _suffix(*suffixes):
    """argparse type: a file name ending in one of ``suffixes`` (the format it is written in)."""

    def conv(s):
        if not s or Path(s).suffix.lower() not in suffixes or Path(s).name.startswith("."):
            raise argparse.ArgumentTypeError(
                f"{s!r} must be a file name ending in {' or '.join(suffixes)} (the format it is "
                "written in)")
        return s

    return conv


#: largest scheduler file read (Dask's is a few hundred bytes of JSON)
SCHEDULER_FILE_BYTES = 2**20


def _scheduler(s):
    """argparse type: a Dask scheduler's address (``tcp://host:8786``, ``host:8786``) or a
    scheduler file (JSON with its ``address``, as ``dask scheduler --scheduler-file`` writes),
    checked before the sweep: an empty text, an empty or foreign file is one line."""
    import json

    allowed = ("(allowed: a scheduler address such as tcp://host:8786, or the file of "
               "dask scheduler --scheduler-file)")
    if not s.strip():
        raise argparse.ArgumentTypeError(f"{s!r} is empty {allowed}")
    p = Path(s)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{s} is a folder {allowed}")
    if p.is_file():
        if p.stat().st_size > SCHEDULER_FILE_BYTES:
            raise argparse.ArgumentTypeError(f"{s}: {p.stat().st_size} bytes, too large for a "
                                             f"scheduler file {allowed}")
        try:
            info = json.loads(p.read_text(encoding="utf-8") or "null")
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise argparse.ArgumentTypeError(f"{s}: not a scheduler file ({type(exc).__name__}"
                                             f") {allowed}") from None
        if not (isinstance(info, dict) and isinstance(info.get("address"), str)
                and info["address"].strip()):
            what = "an empty file" if p.stat().st_size == 0 else "no address in it"
            raise argparse.ArgumentTypeError(f"{s}: not a scheduler file ({what}) {allowed}")
        return s
    if "://" not in s and ":" not in s:
        raise argparse.ArgumentTypeError(f"{s}: neither a file nor an address with a port "
                                         f"{allowed}")
    return s


def _add_beam_args(p):
    p.add_argument("--slenderness", type=_positive("--slenderness"), help="aspect ratio L/h")
    p.add_argument("--S", type=_positive("--S"), help="slenderness ratio A L^2/I instead")
    p.add_argument("--inextensible", action="store_true", help="drop the P^2/2S term")
    p.add_argument("--N", type=_key("numerics.N"),
                   help="Chebyshev degree (default: automatic)")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``hmdyn CMD -h`` still prints the full usage)."""

    def error(self, message):
        self.exit(2, f"hmdyn: error: {self.prog.removeprefix('hmdyn ')}: {message} "
                     f"(see '{self.prog} -h')\n")
