"""The installed ``hmdyn`` entry point end to end."""

import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from references import FOLD1_PSTAR_170, FOLD2_PSTAR_170

from hmdyn.results.io import atomic_path

HMDYN = [sys.executable, "-m", "hmdyn"]


def _run(*args, cwd=None):
    return subprocess.run([*HMDYN, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_folds_json_parses_and_is_precise():
    r = _run("folds", "--alpha", "170", "--slenderness", "20.5", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["alpha_deg"] == 170 and d["S"] == pytest.approx(12 * 20.5**2)
    assert [f["kind"] for f in d["folds"]] == ["fold", "fold"]
    ps = [f["pstar"] for f in d["folds"]]
    # the shooting folds of tests/references.py: the first to its 8 digits (the constant's
    # rounding, 2.4e-8 at most; measured 1.3e-8), the second to 1e-10 (measured 1.2e-13)
    assert ps[0] == pytest.approx(FOLD1_PSTAR_170, rel=3e-8)
    assert ps[1] == pytest.approx(FOLD2_PSTAR_170, rel=1e-10)
    assert set(d["folds"][0]) == {"kind", "pstar", "P", "theta_L", "dx", "dy"}


def test_console_script_is_installed():
    import shutil

    exe = shutil.which("hmdyn")
    assert exe is not None
    r = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("hmdyn ")


def test_bad_scenario_exits_nonzero_with_key_path(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("analysis: branches\nbeam: {slendernes: 20.5}\n")
    for cmd in ("check", "run"):
        r = _run(cmd, str(bad), cwd=tmp_path)
        assert r.returncode == 2
        assert "beam.slendernes" in r.stderr and "did you mean slenderness?" in r.stderr
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.glob("out/*"))


def test_run_static_scenario_writes_contract_layout(tmp_path):
    sc = tmp_path / "small.yaml"
    sc.write_text("analysis: branches\nbeam: {slenderness: 20.5}\n"
                  "field: {alpha_deg: 170, pstar: 0.004}\noutput: {plots: [theta_L]}\n")
    r = _run("run", str(sc), "-o", str(tmp_path / "o"), "-q")
    assert r.returncode == 0, r.stderr
    h5 = tmp_path / "o" / "small.h5"
    assert (tmp_path / "o" / "small_theta_L.png").stat().st_size > 1000
    with h5py.File(h5) as f:
        for k in ("hmdyn_version", "scenario", "created"):
            assert k in f.attrs
        assert f.attrs["scenario"] == sc.read_text()
        assert set(f["branches"]) == {"B1", "B2", "B3"}
        b3 = f["branches/B3"]
        for k in ("pstar", "P", "theta_L", "dx", "dy", "energy", "min_eig", "stable"):
            assert b3[k].shape == b3["pstar"].shape
        assert b3.attrs["alpha_deg"] == 170 and b3.attrs["extensible"]
        assert list(f["folds/kind"].asstr()) == ["fold"]
        assert f["folds/pstar"][0] == pytest.approx(FOLD1_PSTAR_170, rel=3e-8)  # as above
        assert np.all(np.diff(f["branches/B2/pstar"][:]) > 0)
    assert not list((tmp_path / "o").glob(".*tmp"))


def test_branches_command_writes_file_and_plot(tmp_path):
    """The file holds the diagram's first pitchfork at 180 deg where Eq. 26 puts it, written
    out here: P - P^2/S = (pi/2)^2, P = (S - sqrt(S^2 - S pi^2)) / 2 (measured 1.0e-13
    relative; held to 1e-11), printed as the command says."""
    import math

    r = _run("branches", "--alpha", "180", "--slenderness", "20.5", "--pstar-max", "0.003",
             "-o", str(tmp_path / "b.h5"), "--plot", str(tmp_path / "b.png"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "b.png").stat().st_size > 1000
    S = 12 * 20.5**2
    P = (S - math.sqrt(S * S - S * math.pi**2)) / 2
    assert f"pitchfork P* = {3 * P / S:.8f}" in r.stdout
    with h5py.File(tmp_path / "b.h5") as f:
        assert set(f["branches"]) == {"B1", "B2", "B3"}
        assert list(f["folds/kind"].asstr()) == ["pitchfork"]
        assert f["folds/P"][0] == pytest.approx(P, rel=1e-11)


def test_command_line_mistakes_are_one_line():
    r = _run("folds", "--alpha", "170")
    assert r.returncode == 2 and "--slenderness" in r.stderr and "Traceback" not in r.stderr
    r = _run("branches", "--alpha", "abc", "--slenderness", "3")
    assert r.returncode == 2 and "--alpha must be a number" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_interrupted_write_leaves_earlier_result(tmp_path):
    final = tmp_path / "r.h5"
    final.write_bytes(b"earlier result")
    with pytest.raises(KeyboardInterrupt), atomic_path(final) as tmp:
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt
    assert final.read_bytes() == b"earlier result"
    assert list(tmp_path.iterdir()) == [final]


def test_keys_markdown_lists_every_key():
    r = _run("keys", "--markdown")
    assert r.returncode == 0 and "`beam.slenderness`" in r.stdout and "`field.program`" in r.stdout


def test_docs_key_table_is_current():
    """The key table of docs/scenarios.md is the output of `hmdyn keys --markdown`."""
    from pathlib import Path

    r = _run("keys", "--markdown")
    doc = (Path(__file__).parent.parent / "docs" / "scenarios.md").read_text()
    assert r.stdout.strip() in doc


def test_readme_and_docs_links_resolve_inside_the_repository():
    """Every relative link and image of README.md and docs/*.md names a file of the repository
    (an anchor, #..., names a heading of that file), and none leaves the repository: a user who
    clones hmdyn has nothing outside it (issue 11: the README once pointed to a folder beside
    the repository). Plain-text paths that climb out of the repository count too."""
    import re
    from pathlib import Path

    root = Path(__file__).parent.parent.resolve()
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]

    def anchors(page):
        # GitHub's rule: lower case, punctuation dropped, spaces to hyphens
        heads = re.findall(r"^#+ (.+)$", page.read_text(), flags=re.M)
        return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in heads}

    bad = []
    for page in pages:
        text = page.read_text()
        for up in re.findall(r"(?:\.\./)+[\w.-]+", text):  # a path written in the prose
            assert root in (page.parent / up).resolve().parents, (page.name, up)
        assert "/work/" not in text, page.name  # a developer machine's absolute paths
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+://", target):
                continue
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if root not in dest.parents or not dest.is_file():
                bad.append(f"{page.name}: {target}")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                bad.append(f"{page.name}: {target} (no such heading)")
    assert not bad, bad


def test_readme_is_a_front_door():
    """The README stays under the 12 KB issue 11 set for it; the details live in docs/."""
    from pathlib import Path

    assert (Path(__file__).parent.parent / "README.md").stat().st_size < 12 * 1024


def test_readme_opens_with_the_two_commands_and_ci_runs_the_second():
    from pathlib import Path

    root = Path(__file__).parent.parent
    blocks = root.joinpath("README.md").read_text().split("```")
    cmds = [blocks[1].strip(), blocks[3].strip()]
    assert cmds[0] == "pip install . && hmdyn run scenarios/ramp_alpha.yaml"
    assert cmds[1] in root.joinpath(".ci", "run").read_text()


def test_results_are_ordinary_files(tmp_path):
    import os

    final = tmp_path / "r.bin"
    with atomic_path(final) as tmp:
        tmp.write_bytes(b"x")
    umask = os.umask(0)
    os.umask(umask)
    assert (final.stat().st_mode & 0o777) == (0o666 & ~umask)


def test_static_scenes_never_build_the_dynamic_operators(tmp_path):
    """A branches / fold_locus / family run imports neither the dynamic model, its compiled
    kernels nor the solvers (checked in a fresh interpreter: this test process has imported
    everything); the statics' own compiled kernels (the shooting's RK4, the couple of Eq. 18b)
    load numba, by design (issue 18)."""
    code = (
        "import sys\n"
        "from hmdyn.cli import main\n"
        f"for f in ('fig6_alpha170_branches', 'fig8_fold_locus'):\n"
        f"    assert main(['run', f'scenarios/{{f}}.yaml', '-o', {str(tmp_path)!r}, '-q',"
        " '--no-plots']) == 0\n"
        "bad = [m for m in ('hmdyn.model.beam_model', 'hmdyn.dynamics.integrate',"
        " 'hmdyn.model.kernels', 'sksundae') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    root = Path(__file__).resolve().parent.parent
    r = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
