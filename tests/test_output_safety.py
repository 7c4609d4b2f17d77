"""Output confined to its folder; a run's files are one set; interrupts and write faults.

Expectations come from the documented contract (docs/output.md: command line and output
layout), from the operating system (a tmpfs of a given size really is full, a read-only mount
really refuses writes; the file-name limit is the file system's own NAME_MAX) and from the bytes
of the files that were in the folder before the run: an interrupted or failed run must leave
exactly them.
The tests that mount a tmpfs need root; elsewhere they are skipped and the same faults are
injected as OS errors instead.
"""

import os
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import h5py
import pytest

from hmdyn.cli import main
from hmdyn.interrupts import Interrupted, interrupts_raised
from hmdyn.results import outputs
from hmdyn.results.outputs import ResultSet, name_problem

HMDYN = [sys.executable, "-m", "hmdyn"]

#: a dynamic run of a few seconds: the snap B3 -> B2 (as in test_animate), figures and a GIF
#: slow enough (~2 s) to be interrupted while it renders
DYN = """\
analysis: dynamics
name: dyn
beam: {slenderness: 20.5}
field:
  program:
    - {tau: 0, alpha_deg: 130, pstar: 0.004}
    - {tau: 60, alpha_deg: 120, pstar: 0.004}
    - {tau: 90, alpha_deg: 120, pstar: 0.004}
initial: {branch: B3}
numerics: {N: 10, error_estimate: false}
output: {every: 1.0, dpi: 40, plots: [tip, energy], gif: {frames: GIF_FRAMES, dpi: GIF_DPI}}
"""

#: a static run of about a second
STATIC = """\
analysis: branches
name: small
beam: {slenderness: 20.5}
field: {alpha_deg: 170, pstar: 0.004}
output: {plots: [theta_L], dpi: 40}
"""

#: the files an earlier run left (arbitrary bytes: only their survival is checked), with one
#: file of the user's that no run may touch
EARLIER = {"dyn.h5": b"earlier h5", "dyn_tip.png": b"earlier tip", "dyn_energy.png":
           b"earlier energy", "dyn.gif": b"earlier gif", "notes.txt": b"the user's notes"}


def _scenario(tmp_path, text=DYN, frames=150, dpi=40, **replace) -> Path:
    text = text.replace("GIF_FRAMES", str(frames)).replace("GIF_DPI", str(dpi))
    for k, v in replace.items():
        text = text.replace(k, v)
    p = tmp_path / "sc.yaml"
    p.write_text(text)
    return p


def _snapshot(folder: Path) -> dict:
    """Every file under ``folder`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


def _earlier(folder: Path, files=EARLIER) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    for k, v in files.items():
        (folder / k).write_bytes(v)
    return _snapshot(folder)


def _one_error_line(stderr: str, code_word: str = "hmdyn: error:"):
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(code_word), stderr[-3000:]
    assert "Traceback" not in stderr


def _hmdyn(*args, cwd=None, **kw):
    return subprocess.run([*HMDYN, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                          timeout=300, **kw)


def _main(capsys, *args):
    """``hmdyn ARGS`` in this process (no interpreter start-up): exit code and stderr."""
    capsys.readouterr()
    rc = main([str(a) for a in args])
    return rc, capsys.readouterr().err


@contextmanager
def _tmpfs(path: Path, size: str, ro: bool = False):
    """A real small file system at ``path``.

    As root (CI runs as root) the mount must work: a failure fails the test rather than skip
    it (issue 21: a runner that could not mount passed these tests by skipping them). Only a
    user without the right to mount skips, and the same faults are then covered by the tests
    that inject them as OS errors (``test_unwritable_output_folder_injected``,
    ``test_failed_write_is_one_line``)."""
    path.mkdir(parents=True, exist_ok=True)
    opts = f"size={size}" + (",ro" if ro else "")
    root = os.geteuid() == 0
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(path)],
                           capture_output=True, text=True)
    except FileNotFoundError:
        if root:
            pytest.fail("no mount command, as root: install util-linux (mount)")
        pytest.skip("no mount command and not root: the injected-fault tests cover this")
    if r.returncode != 0:
        why = r.stderr.strip() or r.returncode
        if root:
            pytest.fail(f"cannot mount a tmpfs as root ({why})")
        pytest.skip(f"not root, cannot mount a tmpfs ({why}): the injected-fault tests cover "
                    "this")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True)


# --- names built from scenario text ----------------------------------------------------------
NAMES = [
    ("../../escaped", "path separator '/'"),
    ("ABSOLUTE", "path separator '/'"),
    ("a\nb", "U+000A"),
    ("a\tb", "U+0009"),
    ("x\u202egnp.exe", "U+202E"),  # a right-to-left override: displays as another name
    ("..", "starts with '.'"),
    (".hidden", "starts with '.'"),
    ("a\\b", "path separator '\\\\'"),
    ("\u00e9" * 115, "230 bytes long"),  # 2 bytes each in UTF-8
]


def _named(tmp_path, name) -> Path:
    if name == "ABSOLUTE":
        name = str(tmp_path / "elsewhere" / "abs")
    sc = tmp_path / "sc.yaml"
    sc.write_text(STATIC.replace("name: small", "name: " + _yaml_dq(name)))
    return sc


@pytest.mark.parametrize("name, why", NAMES, ids=[f"n{i}" for i in range(len(NAMES))])
def test_unsafe_name_is_refused_before_any_work(tmp_path, capsys, name, why):
    """Every example of the issue and its class: one line naming ``name`` and the rule, exit 2,
    and nothing written anywhere (not even the output folder is made)."""
    sc = _named(tmp_path, name)
    before = _snapshot(tmp_path)
    for cmd in (["check", sc], ["run", sc, "-o", tmp_path / "out" / "x"]):
        rc, err = _main(capsys, *cmd)
        assert rc == 2, err
        _one_error_line(err)
        assert ": name: " in err and why in err
    assert _snapshot(tmp_path) == before


def test_escaping_name_end_to_end(tmp_path):
    """The issue's example through the installed entry point: nothing two folders up."""
    sc = _named(tmp_path, "../../escaped")
    (tmp_path / "out").mkdir()
    before = _snapshot(tmp_path)
    r = _hmdyn("run", sc, "-o", tmp_path / "out" / "x", cwd=tmp_path)
    assert r.returncode == 2
    _one_error_line(r.stderr)
    assert _snapshot(tmp_path) == before


def _yaml_dq(s: str) -> str:
    """``s`` as a double-quoted YAML scalar with escapes."""
    return '"' + s.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'


def test_name_length_is_counted_in_utf8_bytes():
    """The limit is the file system's 255 bytes per name less the longest suffix a run adds:
    ``_tip_path.png`` (13) inside the temporary ``.<file>.XXXXXXXX.tmp`` (14), so 228 bytes."""
    assert name_problem("\u00e9" * 114) is None  # 228 bytes
    assert "229 bytes" in name_problem("\u00e9" * 114 + "a")
    assert name_problem("a" * 228) is None and name_problem("a" * 229) is not None


def test_longest_allowed_name_is_accepted_by_the_file_system(tmp_path, capsys):
    """A name of exactly the allowed length is written with its longest figure name: the limit
    is the file system's, not a guess below it. The documented limit is derived from a
    255-byte NAME_MAX: a file system with another one fails here rather than skipping (issue
    21: a skip on a condition a runner may meet passes without checking)."""
    assert os.pathconf(tmp_path, "PC_NAME_MAX") == 255
    name = "n" * 228
    sc = _scenario(tmp_path, STATIC, **{"name: small": f"name: {name}",
                                        "plots: [theta_L]": "plots: [tip_path]"})
    rc, err = _main(capsys, "run", sc, "-o", tmp_path / "o", "-q")
    assert rc == 0, err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [f"{name}.h5",
                                                                 f"{name}_tip_path.png"]


def test_default_name_from_the_file_stem_is_checked(tmp_path, capsys):
    sc = tmp_path / ".x.yaml"
    sc.write_text(STATIC.replace("name: small\n", ""))
    rc, err = _main(capsys, "run", sc, "-o", tmp_path / "o")
    assert rc == 2
    _one_error_line(err)
    assert "give name:" in err and not (tmp_path / "o").exists()


def test_initial_from_with_a_control_character_is_refused(tmp_path, capsys):
    sc = _scenario(tmp_path, **{"initial: {branch: B3}": 'initial: {from: "run\\n.h5"}'})
    rc, err = _main(capsys, "check", sc)
    assert rc == 2
    _one_error_line(err)
    assert "initial.from" in err and "U+000A" in err


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_initial_from_that_is_not_a_regular_file(tmp_path, capsys, kind):
    """A named pipe would block the read for ever; a folder is no result file either."""
    src = tmp_path / "prev.h5"
    if kind == "fifo":
        os.mkfifo(src)
    else:
        src.mkdir()
    sc = _scenario(tmp_path, **{"initial: {branch: B3}": "initial: {from: prev.h5}"})
    rc, err = _main(capsys, "run", sc, "-o", tmp_path / "o")
    assert rc == 2
    _one_error_line(err)
    assert "initial.from" in err and ("pipe" if kind == "fifo" else "a folder") in err
    assert not (tmp_path / "o").exists()


# --- pre-flight of the output folder ---------------------------------------------------------
def _refused_before_work(result, *words):
    """Exit 2 in one line, and the computation never started (its first progress message is
    'integrating ...')."""
    rc, err = result
    assert rc == 2, err
    _one_error_line(err)
    assert "integrating" not in err
    for w in words:
        assert w in err


def test_output_folder_that_is_a_file(tmp_path, capsys):
    sc = _scenario(tmp_path)
    f = tmp_path / "afile"
    f.write_bytes(b"keep")
    _refused_before_work(_main(capsys, "run", sc, "-o", f), "is a file, not a folder")
    _refused_before_work(_main(capsys, "run", sc, "-o", f / "sub"), "is a file")
    assert f.read_bytes() == b"keep"


def test_result_name_taken_by_a_folder(tmp_path, capsys):
    sc = _scenario(tmp_path)
    (tmp_path / "o" / "dyn.gif").mkdir(parents=True)
    _refused_before_work(_main(capsys, "run", sc, "-o", tmp_path / "o"), "dyn.gif is a folder")


def test_read_only_output_folder(tmp_path, capsys):
    """A real read-only mount: refused before the work, for the folder and for a subfolder."""
    sc = _scenario(tmp_path)
    with _tmpfs(tmp_path / "ro", "64k", ro=True) as ro:
        _refused_before_work(_main(capsys, "run", sc, "-o", ro), "Read-only file system")
        _refused_before_work(_main(capsys, "run", sc, "-o", ro / "sub"),
                             "Read-only file system")
        assert list(ro.iterdir()) == []


@pytest.mark.parametrize("code", ["EROFS", "EACCES"])
def test_unwritable_output_folder_injected(tmp_path, capsys, monkeypatch, code):
    """Where no read-only mount can be made (and for EACCES, which root never meets): the
    staging folder cannot be made, so the pre-flight refuses before the work."""
    import errno
    import tempfile

    def mkdtemp(*a, **k):
        raise OSError(getattr(errno, code), os.strerror(getattr(errno, code)))

    monkeypatch.setattr(tempfile, "mkdtemp", mkdtemp)
    out = tmp_path / "o"
    before = _earlier(out)
    _refused_before_work(_main(capsys, "run", _scenario(tmp_path), "-o", out),
                         "cannot write files in this folder", f"({code})")
    assert _snapshot(out) == before


def test_file_outside_a_run_on_a_read_only_file_system(tmp_path, capsys, monkeypatch):
    """``branches -o`` writes one file, atomically: on a read-only mount it is refused before
    the diagram is computed (issue 21: found only after the work, exit 4), exit 2, one line
    naming the path given and the system's reason."""
    from hmdyn.analyses import branches

    def diagrams(*a, **k):
        raise AssertionError("the diagram was computed")

    monkeypatch.setattr(branches, "diagrams", diagrams)
    with _tmpfs(tmp_path / "ro", "64k", ro=True) as ro:
        rc, err = _main(capsys, "branches", "--alpha", "170", "--slenderness", "20.5",
                        "--pstar-max", "0.003", "-o", ro / "d.h5")
        assert rc == 2, err
        _one_error_line(err)
        assert f"-o {ro / 'd.h5'}: cannot write in the folder {ro}" in err
        assert "Read-only file system (EROFS)" in err and list(ro.iterdir()) == []


def test_failed_run_removes_the_folders_it_made(tmp_path, capsys, monkeypatch):
    """-o new/sub did not exist: a run that fails to write leaves no empty folders behind."""
    from hmdyn.results import io

    def fail(tmp, data):
        raise OSError(28, os.strerror(28))

    monkeypatch.setattr(io, "write_bytes", fail)
    rc, err = _main(capsys, "run", _scenario(tmp_path, STATIC), "-o", tmp_path / "new" / "sub")
    assert rc == 4 and "(ENOSPC)" in err
    assert not (tmp_path / "new").exists()


# --- a full disk ------------------------------------------------------------------------------
PAGE = 4096


def _pages(n: int) -> int:
    return -(-n // PAGE) * PAGE


@pytest.mark.parametrize("fails_at", [
    # the new HDF5 file does not fit: where HDF5 itself failed to write and h5py then crashed
    # with a segmentation fault
    "dyn.h5",
    # the HDF5 file and the PNGs fit, the GIF (written last) does not
    "dyn.gif",
])
def test_full_disk_leaves_the_earlier_set(tmp_path, fails_at):
    """A real tmpfs sized from the run's own files (measured by a first run elsewhere, so the
    test follows the result layout): the earlier set, every new file written before
    ``fails_at`` and half of ``fails_at`` fit, the rest does not."""
    sc = _scenario(tmp_path, frames=60, dpi=80)
    probe = tmp_path / "probe"
    assert _hmdyn("run", sc, "-o", probe).returncode == 0
    sizes = {p.name: p.stat().st_size for p in probe.iterdir()}
    order = ["dyn.h5", *sorted(n for n in sizes if n.endswith(".png")), "dyn.gif"]
    before_fail = order[: order.index(fails_at)]
    size = (sum(_pages(len(v)) for v in EARLIER.values()) + sum(_pages(sizes[n]) for n in
            before_fail) + _pages(sizes[fails_at] // 2) + 2 * PAGE)
    with _tmpfs(tmp_path / "disk", f"{size // 1024}k") as disk:
        before = _earlier(disk)
        free = _free(disk)
        r = _hmdyn("run", sc, "-o", disk)
        assert r.returncode == 4, (r.returncode, r.stderr[-3000:])  # not 139 (a segfault)
        lines = [x for x in r.stderr.splitlines() if x.startswith("hmdyn: error:")]
        assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr[-3000:]
        assert "No space left on device (ENOSPC)" in lines[0] and f"({fails_at})" in lines[0]
        assert "the output folder is unchanged" in lines[0]
        assert _snapshot(disk) == before  # byte for byte, and no temporaries
        assert _free(disk) == free  # no deleted file is held open either


def _free(folder) -> int:
    st = os.statvfs(folder)
    return st.f_bfree * st.f_frsize


def test_disk_already_full_is_found_before_the_work(tmp_path, capsys):
    """The pre-flight writes one byte: a disk with no room left is refused before the work."""
    sc = _scenario(tmp_path)
    with _tmpfs(tmp_path / "disk", "64k") as disk:
        fd = os.open(disk / "filler", os.O_WRONLY | os.O_CREAT)
        with pytest.raises(OSError, match="No space left"):
            while True:
                os.write(fd, b"x" * 4096)
        os.close(fd)
        before = _snapshot(disk)
        _refused_before_work(_main(capsys, "run", sc, "-o", disk), "(ENOSPC)")
        assert _snapshot(disk) == before


def _inject(tmp_path, code: str, *args):
    """Run the command line in a fresh interpreter after ``code`` patched something."""
    prog = ("import errno, os, sys\n" + code +
            "\nfrom hmdyn.cli import main\nsys.exit(main(sys.argv[1:]))\n")
    return subprocess.run([sys.executable, "-c", prog, *map(str, args)], capture_output=True,
                          text=True, timeout=300)


@pytest.mark.parametrize("code", ["ENOSPC", "EROFS", "EACCES"])
def test_failed_write_is_one_line(tmp_path, capsys, monkeypatch, code):
    """The HDF5 file's write fails with each error: one line naming it, exit 4, and the earlier
    set stays whole (the real full disk is the tmpfs test above)."""
    import errno

    from hmdyn.results import io

    def fail(tmp, data):
        raise OSError(getattr(errno, code), os.strerror(getattr(errno, code)))

    monkeypatch.setattr(io, "write_bytes", fail)
    out = tmp_path / "o"
    before = _earlier(out, {"small.h5": b"earlier h5", "small_theta_L.png": b"earlier png"})
    rc, err = _main(capsys, "run", _scenario(tmp_path, STATIC), "-o", out, "-q")
    assert rc == 4, err
    _one_error_line(err)
    assert f"({code})" in err and "(small.h5)" in err
    assert _snapshot(out) == before


def test_failed_gif_write_is_one_line(tmp_path):
    """The GIF, the last file written, fails (here: no permission; root is never refused, so
    the error is injected): the new HDF5 file and PNGs, complete by then, are not committed."""
    sc = _scenario(tmp_path, frames=4, dpi=20)
    out = tmp_path / "o"
    before = _earlier(out)
    patch = ("from PIL import Image\n_save = Image.Image.save\n"
             "def save(self, fp, *a, **k):\n"
             "    if k.get('format') == 'GIF':\n"
             "        raise OSError(errno.EACCES, os.strerror(errno.EACCES))\n"
             "    return _save(self, fp, *a, **k)\n"
             "Image.Image.save = save\n")
    r = _inject(tmp_path, patch, "run", sc, "-o", out, "-q")
    assert r.returncode == 4, r.stderr[-3000:]
    _one_error_line(r.stderr)
    assert "(EACCES)" in r.stderr and "(dyn.gif)" in r.stderr
    assert _snapshot(out) == before


@pytest.mark.parametrize("code", ["ENOSPC", "EROFS", "EACCES"])
def test_failure_inside_the_commit_puts_the_earlier_set_back(tmp_path, code):
    """The second rename of the commit fails: the first file, already replaced, is restored."""
    sc = _scenario(tmp_path, STATIC)
    out = tmp_path / "o"
    before = _earlier(out, {"small.h5": b"earlier h5", "small_theta_L.png": b"earlier png",
                            "small_dy.png": b"earlier dy"})
    patch = ("_replace = os.replace\ncalls = []\n"
             "def replace(a, b, **k):\n"
             "    calls.append(b)\n"
             "    if len(calls) == 2:\n"
             f"        raise OSError(errno.{code}, os.strerror(errno.{code}), str(b))\n"
             "    return _replace(a, b, **k)\n"
             "os.replace = replace\n")
    r = _inject(tmp_path, patch, "run", sc, "-o", out, "-q")
    assert r.returncode == 4, r.stderr[-3000:]
    _one_error_line(r.stderr)
    assert f"({code})" in r.stderr
    assert _snapshot(out) == before


# --- a successful run replaces the whole set --------------------------------------------------
def test_new_set_replaces_the_earlier_one(tmp_path):
    """Files an earlier run of the same name wrote and this run does not (a figure no longer
    asked for, the GIF) are removed with the commit; a file of the user's is not."""
    sc = _scenario(tmp_path, STATIC)
    out = tmp_path / "o"
    _earlier(out, {"small.h5": b"old", "small_theta_L.png": b"old", "small_dy.png": b"old",
                   "small.gif": b"old", "notes.txt": b"mine"})
    r = _hmdyn("run", sc, "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "small.h5",
                                                     "small_theta_L.png"]
    assert (out / "notes.txt").read_bytes() == b"mine"
    assert (out / "small_theta_L.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with h5py.File(out / "small.h5") as f:
        assert f.attrs["scenario"] == sc.read_text()


# --- interrupts -------------------------------------------------------------------------------
def _staged(out: Path):
    return [p.name for d in out.glob(".hmdyn-staging-*") for p in d.iterdir()]


@pytest.mark.parametrize("sig, when", [
    (signal.SIGINT, "gif"), (signal.SIGTERM, "gif"), (signal.SIGTERM, "computation")])
def test_real_interrupt_leaves_the_earlier_set(tmp_path, sig, when):
    """A real signal to a real ``python -m hmdyn run``. During the GIF the new HDF5 file and
    PNGs are complete (checked in the staging folder before the signal is sent): the issue's
    case, which used to leave them next to the earlier GIF. Exit 128 + the signal number."""
    sc = _scenario(tmp_path)
    out = tmp_path / "o"
    before = _earlier(out)
    p = subprocess.Popen([*HMDYN, "run", str(sc), "-o", str(out)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    marker = "rendering" if when == "gif" else "integrating"
    seen = ""
    while marker not in seen:
        line = p.stderr.readline()
        assert line, f"the run ended before {marker!r}: {seen[-2000:]}"
        seen += line
    if when == "gif":
        t0 = time.monotonic()
        while not {"dyn.h5", "dyn_tip.png", "dyn_energy.png"} <= set(_staged(out)):
            # a bound on a hang, not on speed: the figures take ~2 s idle, far more with the
            # cores busy (the 30 s that stood here was a wall-clock assertion in disguise)
            if time.monotonic() - t0 > 300 or p.poll() is not None:
                pytest.fail(f"the figures were not staged ({_staged(out)}, exit {p.poll()})")
            time.sleep(0.02)
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 128 + sig, (p.returncode, err[-3000:])
    assert "Traceback" not in err and "Exception ignored" not in err
    assert err.strip().splitlines()[-1] == (
        f"hmdyn: interrupted by {signal.Signals(sig).name}; no partial output was written, "
        f"{out} is unchanged")
    assert _snapshot(out) == before


def test_interrupt_during_the_commit_waits_for_the_whole_set(tmp_path, capsys, monkeypatch):
    """A SIGTERM that arrives between two renames of the commit is held back until the set is
    in place; the message then says the results were written (and which)."""
    sc = _scenario(tmp_path, STATIC)
    out = tmp_path / "o"
    _earlier(out, {"small.h5": b"old", "small_theta_L.png": b"old"})
    real = os.replace
    sent = []

    def replace(a, b, **k):
        if not sent and Path(b).parent == out:  # the commit's first rename
            sent.append(b)
            signal.raise_signal(signal.SIGTERM)
        return real(a, b, **k)

    monkeypatch.setattr(outputs.os, "replace", replace)
    assert main(["run", str(sc), "-o", str(out), "-q"]) == 128 + signal.SIGTERM
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"hmdyn: interrupted by SIGTERM after the results were written "
                   f"({out / 'small.h5'}, {out / 'small_theta_L.png'})"]
    assert (out / "small.h5").read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"
    assert (out / "small_theta_L.png").read_bytes()[:4] == b"\x89PNG"
    assert not list(out.glob(".hmdyn-*"))


def test_an_interrupt_python_dropped_still_stops_the_commit(tmp_path):
    """A signal handler's exception raised inside ``__del__`` is dropped by Python (printed as
    'Exception ignored'): the run must neither commit nor miss the interrupt."""

    class Drops:
        def __del__(self):
            signal.raise_signal(signal.SIGINT)  # the handler's Interrupted is raised in here

    out = tmp_path / "o"
    before = _earlier(out, {"r.h5": b"earlier"})
    with pytest.raises(Interrupted), interrupts_raised(), ResultSet(out, "r") as rs:
        (rs.dir / "r.h5").write_bytes(b"new")
        Drops()  # dropped at once: its exception goes to sys.unraisablehook
        rs.commit()
        time.sleep(5)  # pragma: no cover - the commit refuses first
    assert _snapshot(out) == before


def test_a_dropped_interrupt_refused_by_the_commit_is_not_delivered_again(tmp_path,
                                                                         monkeypatch):
    """The commit that refuses a dropped interrupt acts on it: its redelivery (a timer 10 ms
    after the drop) is cancelled, so it cannot arrive once more inside the cleanup that the
    refusal starts (on a loaded machine it did, and left the staging folder behind). The
    timer is a stand-in that fires only when told, so the order is fixed, not timed."""
    from hmdyn import interrupts

    timers = []

    class Timer:  # threading.Timer's interface, started and cancelled, never firing alone
        def __init__(self, delay, fn, args):
            self.fn, self.args, self.cancelled, self.daemon = fn, args, False, True
            timers.append(self)

        def start(self):
            pass

        def cancel(self):
            self.cancelled = True

    monkeypatch.setattr(interrupts.threading, "Timer", Timer)

    class Drops:
        def __del__(self):
            signal.raise_signal(signal.SIGINT)

    out = tmp_path / "o"
    before = _earlier(out, {"r.h5": b"earlier"})
    with interrupts_raised():
        with pytest.raises(Interrupted), ResultSet(out, "r") as rs:
            (rs.dir / "r.h5").write_bytes(b"new")
            Drops()  # its Interrupted dropped: one redelivery scheduled
            assert len(timers) == 1 and not timers[0].cancelled
            rs.commit()
            pytest.fail("the commit refuses first")  # pragma: no cover
        assert timers[0].cancelled and interrupts._PENDING == []
    assert _snapshot(out) == before


def test_a_signal_during_the_cleanup_waits_for_it(tmp_path, monkeypatch):
    """A second interrupt while a result set removes its staging folder (a second Ctrl-C, or
    a redelivery) is held back until the removal is done, then raised: no staging is left."""
    real = outputs.shutil.rmtree

    def interrupted_rmtree(path, *a, **k):
        signal.raise_signal(signal.SIGINT)  # lands in the middle of the cleanup
        real(path, *a, **k)

    out = tmp_path / "o"
    before = _earlier(out, {"r.h5": b"earlier"})
    monkeypatch.setattr(outputs.shutil, "rmtree", interrupted_rmtree)
    with pytest.raises(Interrupted), interrupts_raised(), ResultSet(out, "r") as rs:
        (rs.dir / "r.h5").write_bytes(b"new")
        raise Interrupted(signal.SIGTERM)  # the first interrupt: the run unwinds
    assert _snapshot(out) == before


def _wait_for_interrupt(limit=10.0):
    """Ordinary code in the main thread, for up to ``limit`` s: where a redelivered signal's
    handler raises (the wait ends as soon as it does; the limit only bounds a failure)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit:
        time.sleep(0.005)


def _dropped_sigterm():
    """A SIGTERM whose handler's Interrupted is raised inside ``__del__``: Python drops it (to
    sys.unraisablehook), so only the redelivery can bring it back."""

    class Drops:
        def __del__(self):
            signal.raise_signal(signal.SIGTERM)

    with pytest.raises(Interrupted) as info, interrupts_raised():
        Drops()
        _wait_for_interrupt()
    assert info.value.signum == signal.SIGTERM


def test_dropped_interrupt_is_delivered_again(tmp_path):
    """Outside a commit, the dropped interrupt comes back in ordinary code."""
    _dropped_sigterm()


def test_a_redelivery_that_lands_inside_the_hook_is_not_lost(monkeypatch):
    """The race of a slow machine made certain: the redelivering timer fires before
    ``Thread.start()`` has returned inside sys.unraisablehook, so the handler runs in the hook,
    where its exception would be dropped for good (issue 21: the suite lost it under load).
    The first timer here delivers inside its own start(); later timers are real. Before the fix
    the wait ran to its end with no interrupt."""
    import threading

    from hmdyn import interrupts

    real_start, early = threading.Timer.start, []

    def start(self):
        if not early:  # the first: the signal arrives while the hook is still in start()
            early.append(self)
            self.function(*self.args)
            return
        real_start(self)

    monkeypatch.setattr(threading.Timer, "start", start)
    _dropped_sigterm()
    assert len(early) == 1 and interrupts._TIMERS == []  # all cancelled on the way out


def test_handlers_are_restored_after_main(tmp_path):
    """The handlers are the command line's: after main returns, the caller's are back."""
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    assert main(["check", str(_scenario(tmp_path, STATIC))]) == 0
    assert {s: signal.getsignal(s) for s in before} == before


def test_bench_output_folder_is_checked_before_the_study(tmp_path, capsys, monkeypatch):
    """``hmdyn bench`` studies for minutes: a file given as -o is refused before that."""
    from hmdyn.analyses import workprecision as bench

    def study(*a, **k):
        raise AssertionError("the study started")

    monkeypatch.setattr(bench, "study", study)
    f = tmp_path / "afile"
    f.write_bytes(b"keep")
    rc, err = _main(capsys, "bench", _scenario(tmp_path), "-o", f)
    assert rc == 2
    _one_error_line(err)
    assert "is a file, not a folder" in err and f.read_bytes() == b"keep"


@pytest.mark.parametrize("where", ["figures", "integration"])
def test_an_interrupt_wrapped_by_compiled_code_is_still_an_interrupt(tmp_path, capsys,
                                                                     monkeypatch, where):
    """Compiled code interrupted inside a call back into Python can hand the handler's
    exception on as a SystemError whose cause is the interrupt (seen: h5py's FastRLock.__exit__
    while the GIF read the result file, exit 1 with a traceback). It must end like any
    interrupt: exit 130, one line, the earlier set unchanged."""
    import hmdyn.analyses.branches as branches
    import hmdyn.dynamics.integrate as integrate

    def wrapped(*a, **k):
        try:
            signal.raise_signal(signal.SIGINT)  # the command line's handler raises here
        except Interrupted as exc:
            raise SystemError("<method '__exit__' of 'FastRLock' objects> returned a result "
                              "with an exception set") from exc

    if where == "figures":
        sc = _scenario(tmp_path, STATIC)
        monkeypatch.setattr(branches, "figures", wrapped)
    else:  # a solver callback: turned into a SystemError inside the integration
        sc = _scenario(tmp_path)
        monkeypatch.setattr(integrate, "_solve_piece", wrapped)
    out = tmp_path / "o"
    before = _earlier(out)
    assert main(["run", str(sc), "-o", str(out), "-q"]) == 128 + signal.SIGINT
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f"hmdyn: interrupted by SIGINT; no partial output was written, {out} "
                       "is unchanged")
    assert _snapshot(out) == before
