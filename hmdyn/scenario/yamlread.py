"""Reading a scenario file: UTF-8 text of bounded size, YAML 1.2 numbers, and a composed
document checked before it is built (duplicate keys, alias expansion and nesting refused in one
line), so a hostile file costs neither memory nor time."""

from __future__ import annotations

import re
import reprlib
from pathlib import Path

import yaml

from ..errors import ScenarioError, one_line

__all__ = ["parse_yaml", "read_text", "decode", "excerpt", "dump_yaml", "plain", "MAX_BYTES",
           "ALIAS_LIMIT", "DEPTH_LIMIT"]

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


def _kfmt(k) -> str:
    """A key as it appears in a key path (a clipped excerpt unless it is plain text)."""
    return k if isinstance(k, str) and re.fullmatch(r"[\w.-]{1,40}", k) else excerpt(k)


class _Loader(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core schema's plain scalars (``101e3`` a float, dates and
    ``=`` text) and every form that a YAML 1.1 reader takes otherwise refused (see
    :data:`AMBIGUOUS`): the same file must not mean two things to two readers."""


_TAG = "tag:yaml.org,2002:"
#: the tag of a plain scalar that YAML 1.1 and 1.2 read differently (refused by _check_nodes)
AMBIGUOUS_TAG = "tag:hmdyn,2026:ambiguous"
#: plain scalars whose meaning differs between YAML 1.1 (PyYAML's default, most older tools)
#: and YAML 1.2, with what each reads: refused with the reason, never guessed
AMBIGUOUS = [
    (re.compile(r"[-+]?0[0-9_]+"), "YAML 1.1 reads a leading zero as octal, YAML 1.2 as "
     "decimal", "write it without the leading zero"),
    (re.compile(r"[-+]?0o[0-7_]+|[-+]?0b[01_]+"), "YAML 1.1 and 1.2 read this base prefix "
     "differently", "write it in decimal"),
    (re.compile(r"[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?"), "YAML 1.1 reads it as a "
     "base-60 number (1:20 = 80), YAML 1.2 as text", "write the number it means"),
    (re.compile(r"[-+]?(?:[0-9][0-9_]*)?_[0-9_.]*(?:[eE][-+]?[0-9]+)?|[-+]?[0-9]+\.[0-9]*_[0-9_]*"
                r"(?:[eE][-+]?[0-9]+)?"), "YAML 1.1 reads a number with underscores, YAML 1.2 "
     "text", "write it without underscores"),
    (re.compile(r"yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF"), "YAML 1.1 reads it as a "
     "boolean, YAML 1.2 as text", "write true or false (or quote it for text)"),
]
_CORE = [  # the YAML 1.2 core schema (its ints, floats, booleans and null)
    (_TAG + "bool", r"true|True|TRUE|false|False|FALSE", "tTfF"),
    (_TAG + "null", r"~|null|Null|NULL|", ["~", "n", "N", ""]),
    (_TAG + "int", r"[-+]?(?:0|[1-9][0-9]*)|0x[0-9a-fA-F]+", "-+0123456789"),
    (_TAG + "float", r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
     r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", "-+0123456789."),
]
# 1.1's implicit resolvers out (ints, floats, booleans, null, dates, '='), 1.2's and the
# refusal in; the merge key '<<' stays
_Loader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in rs if tag == _TAG + "merge"]
    for ch, rs in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    AMBIGUOUS_TAG, re.compile("^(?:" + "|".join(rx.pattern for rx, _, _ in AMBIGUOUS) + ")$"),
    list("-+0123456789yYnNoO"))
for _tag, _rx, _first in _CORE:
    _Loader.add_implicit_resolver(_tag, re.compile(f"^(?:{_rx})$"), list(_first))


class _Dumper(yaml.SafeDumper):
    """SafeDumper that quotes every text which either YAML 1.1 or this reader would take for
    something else (``1e3``, ``0o17``, ``yes``), so a dumped scenario reads back as written."""


_Dumper.yaml_implicit_resolvers = {
    ch: list(_Loader.yaml_implicit_resolvers.get(ch, [])) + list(rs)
    for ch, rs in yaml.SafeDumper.yaml_implicit_resolvers.items()}
for _ch, _rs in _Loader.yaml_implicit_resolvers.items():
    _Dumper.yaml_implicit_resolvers.setdefault(_ch, list(_rs))


def _plain(v, where: str):
    """``v`` as the plain values a YAML file holds: numpy scalars and arrays as Python
    numbers and lists, tuples as lists; anything else refused naming ``where``."""
    import numpy as np

    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if v is None or isinstance(v, bool | int | float | str):
        return v
    if isinstance(v, list | tuple):
        return [_plain(x, where) for x in v]
    if isinstance(v, dict):
        return {_plain(k, where): _plain(x, where) for k, x in v.items()}
    raise ScenarioError(one_line(f"{where}: {excerpt(v)} ({type(v).__name__}) is not a value "
                                 "a scenario file can hold (allowed: numbers, text, true/false, "
                                 "null, lists and mappings of them)"))


def plain(v, where: str):
    """:func:`_plain`: ``v`` made of the values a scenario file can hold, else one line."""
    return _plain(v, where)


def dump_yaml(data) -> str:
    """Scenario data as YAML text that this reader reads back as the same data."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True)


def _ambiguity(value: str) -> str:
    """Why the plain scalar ``value`` is refused and what to write instead."""
    for rx, why, fix in AMBIGUOUS:
        if rx.fullmatch(value):
            return f"{why}; {fix}"
    return "YAML 1.1 and 1.2 read it differently"  # pragma: no cover - the tag came from above


#: most nodes that YAML aliases may add to a document beyond those written out: a scenario
#: reuses a block a few times at most, while a 1 KB alias bomb expands to 10^9 nodes
ALIAS_LIMIT = 1000


#: deepest nesting of YAML collections a scenario may use (the schema is 4 levels deep)
DEPTH_LIMIT = 32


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
        if isinstance(node, yaml.ScalarNode) and node.tag == AMBIGUOUS_TAG:
            fail(path, f"{node.value} is ambiguous: {_ambiguity(node.value)} (at "
                 f"{_where(node)}; quoted, it is text)")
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
