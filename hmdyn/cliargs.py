"""The command line's grammar: its commands, their flags and the flags' types. Every flag is
checked like the scenario key it stands for, and a mistake is one line naming the flag, the
value and the allowed values. What each command does is in :mod:`hmdyn.cli`
(``hmdyn.cli.COMMANDS``, by the command's name)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .version import __version__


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


def _path(what):
    """argparse type: a path, refused when empty or blank (the shell passes ``-o ''`` and
    ``"$UNSET"`` as an empty text, which a path library reads as the current folder)."""

    def conv(s):
        if not s.strip():
            raise argparse.ArgumentTypeError(
                f"{s!r} is {'blank' if s else 'empty'} (allowed: the path of {what})")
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


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="hmdyn", description="Statics and dynamics of "
                 "hard-magnetic soft cantilevers.")
    ap.add_argument("--version", action="version", version=f"hmdyn {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    _add_file_commands(sub)
    _add_static_commands(sub)
    _add_tool_commands(sub)
    return ap


def _add_file_commands(sub):
    """run, scenarios, init, check: the commands about scenario files."""
    p = sub.add_parser("run", help="run a scenario file")
    p.add_argument("scenario", type=_path("a scenario file, or a shipped scenario's name"))
    p.add_argument("-o", "--outdir", default="out", type=_path("a folder"),
                   help="output folder (default: out)")
    p.add_argument("--no-plots", action="store_true", help="write the HDF5 file only")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    p.add_argument("--workers", type=_count("--workers"), default=None,
                   help="sweeps: worker processes of the local Dask cluster (default: one per "
                        "core)")
    p.add_argument("--scheduler", type=_scheduler, default=None, metavar="ADDRESS",
                   help="sweeps: run on an existing Dask scheduler (tcp://host:8786)")
    p.add_argument("--retry-failed", action="store_true",
                   help="sweeps: run again the cells an earlier run recorded as failed")
    p.add_argument("--retry-missed", action="store_true",
                   help="sweeps: run again, at a tenth of their numerics.accuracy, the cells "
                        "whose own error estimate missed it")

    p = sub.add_parser("scenarios", help="list the scenarios shipped with hmdyn")

    p = sub.add_parser("init", help="copy a shipped scenario out for editing (never overwrites)")
    p.add_argument("name", help="a shipped scenario (hmdyn scenarios lists them)")
    p.add_argument("dir", nargs="?", default=".", type=_path("a folder or FILE.yaml"),
                   help="folder or FILE.yaml (default: .)")

    p = sub.add_parser("check", help="validate scenario files without running them")
    p.add_argument("scenario", nargs="+", type=_path("a scenario file"))


def _add_static_commands(sub):
    """branches, folds, verify: one static computation at one angle, from flags."""
    from .scenario import key

    count = key("critical_points.count")
    p = sub.add_parser("branches", help="static branch diagram at one angle")
    p.add_argument("--alpha", type=_number("--alpha"), required=True, help="field angle, deg")
    p.add_argument("--pstar-max", type=_positive("--pstar-max"), default=0.02)
    p.add_argument("-o", "--output", type=_suffix(".h5"),
                   help="write the diagram to this HDF5 file")
    p.add_argument("--plot", type=_suffix(".png"),
                   help="draw theta_L against P* to this PNG")
    _add_beam_args(p)

    p = sub.add_parser("folds", help="the first critical points at one angle")
    p.add_argument("--alpha", type=_number("--alpha"), required=True, help="field angle, deg")
    p.add_argument("--count", type=_key("critical_points.count"), default=count.default,
                   help=f"how many (default {count.default}, at most {count.hi:g})")
    p.add_argument("--json", action="store_true", help="print JSON")
    _add_beam_args(p)

    p = sub.add_parser("verify", help="verify the stability of every equilibrium at one field "
                       "by perturbing it")
    p.add_argument("--alpha", type=_number("--alpha"), required=True, help="field angle, deg")
    p.add_argument("--pstar", type=_number("--pstar"), required=True, help="field strength P*")
    p.add_argument("--amplitude", type=_positive("--amplitude"), default=1e-4,
                   help="perturbation size, rad (default 1e-4)")
    p.add_argument("--json", action="store_true", help="print JSON")
    _add_beam_args(p)


def _add_tool_commands(sub):
    """plot, animate, bench, keys: pictures of a result, the work-precision study, the keys."""
    p = sub.add_parser("plot", help="draw the figures of a result file from the file alone")
    p.add_argument("result", type=_path("a result file"),
                   help="a result file written by hmdyn (any analysis, or a sweep)")
    p.add_argument("--which", nargs="+", metavar="NAME",
                   help="figures to draw (names of output.plots, or map for a sweep; all for "
                        "every one; default: those the run drew)")
    p.add_argument("-o", "--outdir", default=None, type=_path("a folder"),
                   help="folder of the figures (default: the result file's folder)")

    p = sub.add_parser("animate", help="animated GIF of a dynamic result file")
    p.add_argument("result", type=_path("a result file"),
                   help="a result file of an 'analysis: dynamics' run")
    p.add_argument("-o", "--output", type=_suffix(".gif"), default=None,
                   help="GIF to write (default: next to RESULT, with its name: out/x.h5 -> "
                        "out/x.gif)")
    p.add_argument("--frames", type=_key("output.gif.frames"), default=150)
    p.add_argument("--fps", type=_key("output.gif.fps"), default=20.0)
    p.add_argument("--size", type=_positive("--size"), nargs=2, metavar=("W", "H"),
                   help="figure size in inches (default 6 4.5)")
    p.add_argument("--dpi", type=_key("output.gif.dpi"), default=80)
    p.add_argument("--no-inset", action="store_true", help="no theta_L inset")
    p.add_argument("--no-warp", action="store_true", help="uniform time (no slow-motion snap)")
    p.add_argument("-q", "--quiet", action="store_true")

    p = sub.add_parser("bench", help="work-precision study of a dynamic scenario: N, tolerances, "
                       "integrators, model levels (writes workprecision.json/.csv/.png)")
    p.add_argument("scenario", nargs="?", default="ramp_alpha",
                   type=_path("a scenario file, or a shipped scenario's name"),
                   help="a dynamic scenario file or a shipped scenario's name (default: "
                        "ramp_alpha, the main job)")
    p.add_argument("-o", "--outdir", default="benchmarks/results", type=_path("a folder"),
                   help="output folder (default: benchmarks/results)")
    p.add_argument("--grid", choices=("full", "quick"), default="full",
                   help="full: the committed study (minutes); quick: a smoke test")
    p.add_argument("--every", type=_positive("--every"), default=0.1,
                   help="output spacing in tau (default 0.1)")
    p.add_argument("-q", "--quiet", action="store_true")

    p = sub.add_parser("keys", help="list every scenario key with its default and meaning")
    p.add_argument("--markdown", action="store_true")
