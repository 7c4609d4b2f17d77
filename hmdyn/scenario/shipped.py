"""The scenarios shipped with hmdyn: found by name, listed, copied out for editing.

They are the files of the repository's ``scenarios/`` folder, installed as the package data
``hmdyn.scenarios``; in a source checkout that folder itself is used. ``hmdyn run
ramp_alpha.yaml`` where no such file exists runs the shipped one (and says so).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from ..errors import ScenarioError

__all__ = ["folder", "names", "find", "resolve", "copy_out", "describe"]


def folder() -> Path | None:
    """The folder of the shipped scenarios, or None when there is none."""
    pkg = Path(__file__).resolve().parent.parent  # hmdyn/
    # installed: the package data hmdyn/scenarios/; a source checkout: the repository's folder
    for d in (pkg / "scenarios", pkg.parent / "scenarios"):
        if any(d.glob("*.yaml")):
            return d
    return None


def names() -> list[str]:
    """Names of the shipped scenarios (file stems), sorted."""
    d = folder()
    return sorted(p.stem for p in d.glob("*.yaml")) if d else []


def find(name: str) -> Path | None:
    """The shipped scenario called ``name`` (with or without ``.yaml``), or None."""
    d = folder()
    if d is None or not name or "/" in name or "\\" in name or name.startswith("."):
        return None
    stem = name[:-5] if name.endswith(".yaml") else name
    p = d / f"{stem}.yaml"
    return p if p.is_file() else None


def resolve(arg: str | Path) -> tuple[Path, bool]:
    """``(path, shipped)``: ``arg`` itself when it is a file, else the shipped scenario of that
    name; a one-line error naming both when it is neither."""
    p = Path(arg)
    if p.exists():
        return p, False
    found = find(str(arg))
    if found is not None:
        return found, True
    shipped = names()
    from ..errors import closest as _closest

    hint = _closest(Path(str(arg)).stem, shipped)
    raise ScenarioError(f"{arg}: no such file, and no shipped scenario of that name{hint} "
                        f"(shipped: {', '.join(shipped) or 'none'}; `hmdyn scenarios` lists "
                        "them)")


def describe(path: Path) -> str:
    """The first line of a scenario's ``description`` (or of its leading comment)."""
    from .yamlread import parse_yaml, read_text

    text = read_text(path)
    try:
        raw = parse_yaml(text, str(path))
    except ScenarioError:
        raw = None
    if isinstance(raw, dict) and isinstance(raw.get("description"), str):
        return raw["description"].strip().splitlines()[0]
    for line in text.splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def copy_out(name: str, dest: str | Path = ".") -> Path:
    """Copy the shipped scenario ``name`` to ``dest`` (a folder, or a file name ending in
    .yaml) for editing; never overwrites. Everything is checked before the copy: ``name`` is a
    shipped scenario's name (not a path: a file of that name in the current folder is not what
    is copied), ``dest`` a path that can take the file."""
    from ..errors import one_line

    if not str(name).strip():
        raise ScenarioError("hmdyn init: '' is empty; give the name of a shipped scenario "
                            "(`hmdyn scenarios` lists them)")
    src = find(name)
    if src is None:
        if name and Path(name).is_file():
            raise ScenarioError(one_line(
                f"{name}: a file, not the name of a shipped scenario; hmdyn init copies a "
                f"shipped one (`hmdyn scenarios` lists them), a file of your own you copy "
                "yourself"))
        try:
            resolve(f"{name}.yaml" if not name.endswith(".yaml") else name)
        except ScenarioError as exc:  # the message, naming what was given
            raise ScenarioError(one_line(str(exc).replace(
                f"{name}.yaml: no such file", f"{name}: no such file", 1))) from None
        raise ScenarioError(one_line(f"{name}: not the name of a shipped scenario (`hmdyn "
                                     "scenarios` lists them)"))
    dest = Path(dest)
    target = dest if dest.suffix == ".yaml" else dest / src.name
    if target.is_file():
        raise ScenarioError(f"{target}: exists; hmdyn init never overwrites a file (choose "
                            "another folder or remove it)")
    why = _target_problem(target)
    if why:
        raise ScenarioError(one_line(f"{dest}: {why}"))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with open(target, "x", encoding="utf-8") as fh:  # "x": fails rather than overwrite
            fh.write(src.read_text(encoding="utf-8"))
    except FileExistsError:
        raise ScenarioError(f"{target}: exists; hmdyn init never overwrites a file (choose "
                            "another folder or remove it)") from None
    except OSError as exc:
        raise ScenarioError(one_line(f"{target}: cannot write ({exc.strerror})")) from None
    shutil.copymode(src, target)
    return target


def _target_problem(target: Path) -> str | None:
    """Why the copy cannot be written to ``target``, or None (before anything is made)."""
    import unicodedata

    text = str(target)
    bad = [c for c in text if unicodedata.category(c) in ("Cc", "Cf")]
    if bad:
        return (f"contains the control or format character U+{ord(bad[0]):04X} (allowed: a "
                "path of printable characters)")
    if target.is_dir():
        return f"{target} is a folder; hmdyn init writes a file"
    q = target.absolute().parent
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        return f"{q} is a file, so the copy cannot be made under it"
    return None
