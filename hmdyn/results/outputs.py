"""The files of one run: names checked before any work, and written as one set.

A run writes ``OUTDIR/<name>.h5``, ``OUTDIR/<name>_<plot>.png`` and ``OUTDIR/<name>.gif``. They
belong together (the figures are drawn from that HDF5 file), so :class:`ResultSet` writes them
into a private staging folder inside ``OUTDIR`` and moves them into place together only when
the whole run has succeeded:

- before the computation, the output folder is checked (it is a folder or can be made, files can
  be created in it, the names fit its file system): a problem is an :class:`OutputFolderError`;
- an exception, SIGINT or SIGTERM before the commit removes the staging folder and leaves
  ``OUTDIR`` exactly as it was;
- the commit keeps a hard link (or a copy) of every file it replaces, renames the new files into
  place, removes the files of an earlier run of the same name that this run did not write, and
  on any failure puts the earlier files back; SIGINT and SIGTERM are held back while it runs;
- a failed write (a full disk, a read-only file system, no permission) is an
  :class:`OutputWriteError` whose message says so in one line.

The scenario text that becomes a file name is checked by :func:`check_scenario_paths`.
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import tempfile
import unicodedata
from pathlib import Path

from ..errors import _BAD_CATEGORIES, one_line
from ..interrupts import _PENDING, Interrupted, signals_deferred

__all__ = [
    "NAME_MAX",
    "OutputFolderError",
    "OutputWriteError",
    "ResultSet",
    "name_problem",
    "file_target_problem",
    "check_scenario_paths",
    "member_names",
    "os_error_text",
]

#: bytes in one file-name component on the common file systems (ext4, xfs, btrfs, tmpfs, APFS)
NAME_MAX = 255
#: bytes in a whole path (Linux PATH_MAX)
PATH_MAX = 4096
#: the longest suffix a run adds to its name: ``_<plot>.png`` inside the atomic temporary
#: ``.<file>.XXXXXXXX.tmp`` (hmdyn.results.io.atomic_path)
_TEMP_OVERHEAD = len(".") + len(".XXXXXXXX.tmp")
#: Unicode categories refused in a name: control, format (e.g. bidirectional overrides, which
#: make a name display as another), surrogates (not encodable), line and paragraph separators
_STAGING_PREFIX = ".hmdyn-staging-"


class OutputFolderError(ValueError):
    """The output folder or a file name cannot be used: found before the work starts."""


class OutputWriteError(Exception):
    """Writing the results failed (e.g. a full disk); the output folder is unchanged.

    ``errno`` is the operating system's error number of the failed write.
    """

    def __init__(self, msg: str, errno_: int | None = None):
        super().__init__(msg)
        self.errno = errno_


def _plot_names() -> tuple[str, ...]:
    from ..registry import REGISTRY

    return tuple(sorted({p for a in REGISTRY.values() for p in a.plots}))


def member_names(name: str) -> list[str]:
    """Every file name a run called ``name`` can write into its output folder."""
    return ([f"{name}.h5", f"{name}.gif"] + [f"{name}_{p}.png" for p in _plot_names()])


def _clip(text: str, n: int = 60) -> str:
    r = repr(text)
    return r if len(r) <= n else r[: n - 5] + "...'" + f" ({len(text)} characters)"


def _longest_suffix() -> int:
    return max(len(m) for m in member_names("")) + _TEMP_OVERHEAD


def _bad_char(text: str, separators: str = "/\\"):
    """``(position, character)`` of the first separator or control/format character, or None."""
    for i, ch in enumerate(text):
        if ch in separators or unicodedata.category(ch) in _BAD_CATEGORIES:
            return i, ch
    return None


def _char_word(ch: str) -> str:
    if ch in "/\\":
        return f"a path separator {ch!r}"
    return f"the control or format character U+{ord(ch):04X}"


def name_problem(name, name_max: int = NAME_MAX) -> str | None:
    """Why ``name`` cannot name a run's files (None when it can).

    A run's name becomes one file-name component, ``<name>.h5`` and so on, inside the output
    folder: it must not be empty, contain a path separator (``/`` or ``\\``), a control or
    format character, start with ``.`` (``.`` and ``..`` are folders; a leading dot would hide
    the files and could meet hmdyn's temporaries), and its UTF-8 bytes plus the longest suffix
    a run adds must fit ``name_max``.
    """
    allowed = (f"allowed: one file name of printable characters without / or \\, not starting "
               f"with '.', at most {name_max - _longest_suffix()} bytes in UTF-8")
    if not isinstance(name, str) or not name:
        return f"must be a non-empty text ({allowed})"
    bad = _bad_char(name)
    if bad:
        return (f"{_clip(name)} contains {_char_word(bad[1])} at position {bad[0]}, so it "
                f"would not name one file inside the output folder ({allowed})")
    if name.startswith("."):
        return f"{_clip(name)} starts with '.' ({allowed})"
    n = len(name.encode("utf-8"))
    if n + _longest_suffix() > name_max:
        return (f"{_clip(name)} is {n} bytes long in UTF-8, too long for a file name with its "
                f"suffixes ({allowed})")
    return None


def blank_folder_problem(outdir) -> str | None:
    """Why the text ``outdir`` names no output folder (empty or blank: ``Path("")`` would read
    it as the current folder, where an unset shell variable was meant), or None."""
    text = os.fspath(outdir)
    if isinstance(text, str) and not text.strip():
        return f"is {'blank' if text else 'empty'} (give a folder for the results)"
    return None


def file_target_problem(path) -> str | None:
    """Why a single output file (``hmdyn branches -o/--plot``, ``hmdyn animate -o``) cannot be
    written at ``path``, or None: checked before the work, as a run's folder is
    (:class:`ResultSet`), so a path that cannot take the file is refused at once, naming it.

    The file is written as a temporary next to it and renamed (io.atomic_path), so its name
    plus the temporary's overhead must fit NAME_MAX, and the nearest folder that exists must be
    a writable folder (the missing ones are made)."""
    text = str(path)
    bad = _bad_char(text, separators="")
    if bad:
        return f"contains {_char_word(bad[1])} at position {bad[0]} (allowed: printable characters)"
    if text.endswith(("/", os.sep)) or not text:
        return "names a folder (it ends with a separator); give a file name"
    p = Path(text)
    if len(os.fsencode(os.path.abspath(p))) > PATH_MAX:
        return f"is longer than {PATH_MAX} bytes as a full path"
    if p.is_dir():
        return "is a folder; give a file name"
    n = len(os.fsencode(p.name))
    if n + _TEMP_OVERHEAD > NAME_MAX:
        return (f"its name is {n} bytes (allowed: at most {NAME_MAX - _TEMP_OVERHEAD}, the "
                "file-name limit less the temporary's suffix)")
    q = p.absolute().parent
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        return f"{q} is a file, so nothing can be written under it"
    try:  # a file can be made there (a read-only mount, a folder without write permission)
        fd, probe = tempfile.mkstemp(prefix=".hmdyn-probe-", suffix=".tmp", dir=q)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return f"cannot write in the folder {q}: {os_error_text(exc)}"
    return None


def _source_path_problem(text) -> str | None:
    """Why ``text`` cannot be the path of an input file (``initial.from``); None when it can.

    An input may be anywhere (``../earlier/run.h5``), so separators and ``..`` are allowed; a
    control character, an empty text or a component beyond the file-system limits is not.
    """
    if not isinstance(text, str) or not text.strip():
        return "must be the path of a file, got an empty text"
    bad = _bad_char(text, separators="")
    if bad:
        return (f"{_clip(text)} contains {_char_word(bad[1])} at position {bad[0]} "
                f"(allowed: a path of printable characters)")
    if len(text.encode("utf-8")) > PATH_MAX:
        return f"{_clip(text)} is longer than {PATH_MAX} bytes (allowed: a path of that length)"
    long = [c for c in text.split("/") if len(c.encode("utf-8")) > NAME_MAX]
    if long:
        return (f"{_clip(text)} has a component of {len(long[0].encode('utf-8'))} bytes "
                f"(allowed: at most {NAME_MAX} per component)")
    return None


def check_scenario_paths(sc, fail) -> None:
    """Check every path a scenario's text builds; ``fail(key_path, message)`` on the first bad one.

    ``name`` (default: the scenario file's stem) must be one safe file name
    (:func:`name_problem`); the figure names are ``<name>_<plot>`` with plot names from a fixed
    list, so they are safe with it; ``initial.from`` and ``field.table`` must be plain paths
    (:func:`_source_path_problem`) and, when it exists, a regular file (reading a pipe would
    block for ever).
    """
    bad = name_problem(sc.name)
    if bad:
        given = isinstance(sc.data.get("name"), str) and sc.data.get("name")
        fail("name" if given else "name (not given, so the scenario file's stem; give name:)",
             bad)
    inputs = [("initial.from", None if sc.initial is None else sc.initial.from_path,
               "a result file of an 'analysis: dynamics' run"),
              ("field.table", sc.field.table, "a CSV file of the drive")]
    for key, src, what in inputs:
        if src is None:
            continue
        bad = _source_path_problem(src)
        if bad:
            fail(key, bad)
        src = Path(src)
        src = src if src.is_absolute() else Path(sc.base_dir) / src
        if src.exists() and not src.is_file():  # a pipe would block the read for ever
            kind = "a folder" if src.is_dir() else "not a regular file (a pipe or a device)"
            fail(key, f"{one_line(str(src))} is {kind}; give {what}")


def os_error_text(exc: OSError) -> str:
    """``'No space left on device (ENOSPC)'``: the system's words and the error's name."""
    code = errno.errorcode.get(exc.errno or 0, "")
    why = exc.strerror or str(exc)
    return f"{why} ({code})" if code else why


def _fsync_file(path: Path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(path: Path):
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # pragma: no cover - a platform without directory descriptors
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse fsync on folders
        pass
    finally:
        os.close(fd)


class ResultSet:
    """The files of one run, written to a staging folder and committed together.

    Use as a context manager::

        with ResultSet(outdir, name) as rs:   # pre-flight: OutputFolderError before any work
            ... write the files into rs.dir ...
            rs.commit()                       # move them into outdir together

    Leaving the block without :meth:`commit` (an exception, an interrupt) removes the staging
    folder and every folder the pre-flight created; ``outdir`` is then as it was. An
    :class:`OSError` becomes an :class:`OutputWriteError`.

    Parameters
    ----------
    outdir : path
        The output folder (made with its parents if missing).
    name : str
        The run's name, already checked by :func:`name_problem`.
    members : list of str, optional
        Every file name the set can hold (default: :func:`member_names` of ``name``); those an
        earlier set left and this one does not write are removed by the commit.
    """

    def __init__(self, outdir, name: str, members: list[str] | None = None):
        # the text as given: Path("") reads as the current folder, so an empty or blank
        # -o (an unset shell variable) is told apart before it becomes one
        self.given = os.fspath(outdir)
        self.outdir = Path(outdir)
        self.name = name
        self.members = list(members) if members is not None else member_names(name)
        self.dir: Path | None = None
        self.committed: list[Path] = []
        self._made: list[Path] = []

    # --- pre-flight ---------------------------------------------------------------------------
    def _refuse(self, msg: str):
        raise OutputFolderError(one_line(f"-o {self.outdir}: {msg}"))

    def __enter__(self) -> ResultSet:
        try:
            self._preflight()
        except BaseException:
            self._remove_made()
            raise
        return self

    def _preflight(self):
        out = self.outdir
        bad = _bad_char(str(out), separators="")
        blank = blank_folder_problem(self.given)
        if blank:
            raise OutputFolderError(f"-o {self.given!r}: {blank}")
        if bad:
            self._refuse(f"contains {_char_word(bad[1])} at position {bad[0]}, so it cannot "
                         "name a folder (allowed: a path of printable characters)")
        if len(os.fsencode(os.path.abspath(out))) > PATH_MAX:
            self._refuse(f"is longer than {PATH_MAX} bytes as a full path")
        if out.exists() and not out.is_dir():
            self._refuse("is a file, not a folder (give a folder for the results)")
        missing = []
        p = out
        while not p.exists():
            missing.append(p)
            if p.parent == p:
                break
            p = p.parent
        if not p.is_dir():
            self._refuse(f"{p} is a file, so the output folder cannot be made there")
        for d in reversed(missing):
            try:
                d.mkdir()
            except FileExistsError:
                continue
            except OSError as exc:
                self._refuse(f"cannot make the folder {d}: {os_error_text(exc)}")
            self._made.append(d)
        try:
            self.dir = Path(tempfile.mkdtemp(prefix=_STAGING_PREFIX, suffix=".tmp", dir=out))
            probe = self.dir / ".probe"
            with open(probe, "wb") as f:  # a file can be made and written: not only a folder
                f.write(b"x")
                f.flush()
                os.fsync(f.fileno())
            probe.unlink()
        except OSError as exc:
            self._remove_staging()
            self._refuse(f"cannot write files in this folder: {os_error_text(exc)}")
        try:
            limit = os.pathconf(out, "PC_NAME_MAX")
        except (OSError, ValueError):  # pragma: no cover - no such query here
            limit = NAME_MAX
        bad = name_problem(self.name, min(limit, NAME_MAX))
        if bad:
            self._remove_staging()
            self._refuse(f"name {bad}")
        for m in self.members:
            t = out / m
            if t.is_dir() and not t.is_symlink():
                self._remove_staging()
                self._refuse(f"{t} is a folder; the run would have to replace it by a file "
                             f"(rename or remove it, or give another name or -o)")

    # --- commit -------------------------------------------------------------------------------
    def final(self, path) -> Path:
        """Where a file written into the staging folder ends up."""
        return self.outdir / Path(path).name

    def commit(self) -> list[Path]:
        """Move every file of the staging folder into the output folder, as one step.

        The files written are flushed to disk first. Earlier files of the same run name are
        replaced, and those this run did not write are removed, so the folder never holds a mix
        of two runs; any failure puts the earlier files back before it is raised.
        """
        assert self.dir is not None, "commit() outside the with block"
        new = sorted(p for p in self.dir.iterdir() if not p.name.startswith("."))
        for p in new:
            _fsync_file(p)
        names = {p.name for p in new}
        stale = [self.outdir / m for m in self.members
                 if m not in names and os.path.lexists(self.outdir / m)]
        backups: dict[Path, Path] = {}
        done: list[Path] = []
        removed: list[Path] = []
        with signals_deferred():
            if _PENDING:  # an interrupt whose exception was dropped: do not commit
                raise Interrupted(_PENDING[0])
            try:
                for t in [self.outdir / n for n in sorted(names)] + stale:
                    if os.path.lexists(t):
                        b = self.dir / f".old.{t.name}"
                        try:
                            os.link(t, b, follow_symlinks=False)
                        except OSError:  # no hard links here: a copy serves as well
                            shutil.copy2(t, b, follow_symlinks=False)
                        backups[t] = b
                for p in new:
                    t = self.outdir / p.name
                    os.replace(p, t)
                    done.append(t)
                for t in stale:
                    os.unlink(t)
                    removed.append(t)
                _fsync_dir(self.outdir)
            except BaseException:
                self._rollback(done + removed, backups)
                raise
            self.committed = [self.outdir / p.name for p in new]
        return self.committed

    def _rollback(self, touched, backups):
        for t in touched:
            try:
                if t in backups:
                    os.replace(backups[t], t)
                else:
                    os.unlink(t)
            except OSError:  # pragma: no cover - the file system failed underneath us
                pass

    # --- cleanup ------------------------------------------------------------------------------
    def _remove_staging(self) -> str:
        if self.dir is None or not os.path.lexists(self.dir):
            return ""
        try:
            shutil.rmtree(self.dir)
        except OSError as exc:
            return f"; could not remove the temporary folder {self.dir} ({os_error_text(exc)})"
        self.dir = None
        return ""

    def _remove_made(self):
        for d in reversed(self._made):
            try:
                d.rmdir()  # only when empty: never removes anything of the user's
            except OSError:
                break
        self._made = []

    def __exit__(self, typ, exc, tb):
        left = self._remove_staging()
        if not self.committed:
            self._remove_made()
        if isinstance(exc, KeyboardInterrupt) and self.committed:
            exc.committed = list(self.committed)  # the command line says what was written
        if isinstance(exc, OSError):
            where = ""
            if getattr(exc, "filename", None):
                # a temporary of hmdyn.results.io.atomic_path, .<file>.XXXXXXXX.tmp, is
                # named by <file>
                f = Path(exc.filename).name
                m = re.fullmatch(r"\.(.+)\.\w{8}\.tmp", f)
                where = f" ({one_line(m.group(1) if m else f)})"
            raise OutputWriteError(
                f"cannot write the results to {self.outdir}{where}: {os_error_text(exc)}; the "
                f"output folder is unchanged" + left, exc.errno) from exc
        return False
