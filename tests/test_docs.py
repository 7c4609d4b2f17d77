"""The documentation: the site builds strictly (a broken link, anchor or cross-reference of the
docs/ pages or of the API reference fails), and the worked example page's code runs and
prints what the page shows; the sweep it runs has a table equal to its CSV."""

import contextlib
import io
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "docs" / "examples.md"


def blocks(page: Path) -> list[tuple[str, str | None]]:
    """``[(python code, text it prints or None), ...]``: each ```python block of a page and
    the ```text block right after it, if any."""
    found = re.findall(r"```(python|text)\n(.*?)```", page.read_text(), flags=re.S)
    out = []
    for kind, body in found:
        if kind == "python":
            out.append([body, None])
        elif out and out[-1][1] is None:
            out[-1][1] = body
    return [tuple(b) for b in out]


def test_the_block_reader_pairs_code_with_its_output(tmp_path):
    """The reader itself, on a page written here: two code blocks, the first with its output."""
    p = tmp_path / "p.md"
    p.write_text("x\n```python\nprint(1)\n```\n\n```text\n1\n```\n```python\na = 2\n```\n")
    assert blocks(p) == [("print(1)\n", "1\n"), ("a = 2\n", None)]


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """The example page run block by block in an empty folder, as a reader would: ``(folder,
    [(expected output, printed output), ...])``."""
    d = tmp_path_factory.mktemp("example")
    old = Path.cwd()
    os.chdir(d)
    ns: dict = {}
    printed = []
    try:
        for code, expect in blocks(EXAMPLES):
            buf = io.StringIO()
            with contextlib.redirect_stdout(buf):
                exec(compile(code, str(EXAMPLES), "exec"), ns)  # noqa: S102 - the page's code
            printed.append((expect, buf.getvalue()))
    finally:
        os.chdir(old)
    return d, printed


def test_the_example_page_prints_what_it_shows(page):
    _, printed = page
    assert len(printed) == 5
    for expect, got in printed:
        if expect is not None:
            assert got == expect


def test_the_example_page_shows_the_shipped_quick_sweep():
    """The sweep keys the page shows are those of the shipped file it runs."""
    import yaml

    shown = re.findall(r"```yaml\n(.*?)```", EXAMPLES.read_text(), flags=re.S)
    (keys,) = [b for b in shown if b.startswith("base:")]
    shipped = yaml.safe_load((ROOT / "scenarios" / "snap_locus_quick.yaml").read_text())
    assert yaml.safe_load(keys) == {k: shipped[k] for k in ("base", "sweep")}


def test_a_sweep_table_is_a_dataframe_equal_to_its_csv(page):
    """``hmdyn.open(h5).table`` is the CSV the sweep wrote, read by pandas itself: the same
    columns (the swept key paths, then the table's), the same rows, the same values to the
    bit (the CSV writes each float's shortest exact form)."""
    import pandas as pd

    import hmdyn
    from hmdyn.sweep import COLUMNS
    from hmdyn.sweep.cell import _TEXT

    d, _ = page
    t = hmdyn.open(d / "out" / "snap_locus_quick.h5").table
    keys = ["field.pstar", "field.program[1].tau", "field.program[2].tau"]
    assert list(t.columns) == keys + list(COLUMNS) and len(t) == 6
    numeric = [c for c in t.columns if c not in _TEXT]
    csv = pd.read_csv(d / "out" / "snap_locus_quick.csv", keep_default_na=False,
                      na_values={c: [""] for c in numeric}, dtype={c: str for c in _TEXT})
    pd.testing.assert_frame_equal(t, csv, check_exact=True)
    # every cell snaps after its static fold (inertia and damping delay the snap): a lag > 0,
    # where a finite one was asked before
    assert t["status"].tolist() == ["done"] * 6 and (t["lag_deg"] > 0).all()


def test_the_sweep_keeps_its_summary_and_hmdyn_plot_redraws_its_map(page, tmp_path):
    """The summary the sweep printed is in its file, and `hmdyn plot` draws its map from the
    file alone, with the pixels the sweep drew."""
    from PIL import Image

    import hmdyn
    from hmdyn.cli import main

    d, _ = page
    r = hmdyn.open(d / "out" / "snap_locus_quick.h5")
    assert r.summary[0].startswith("snap_locus_quick: 6 cells over field.pstar")
    assert main(["plot", str(d / "out" / "snap_locus_quick.h5"), "-o", str(tmp_path)]) == 0
    with Image.open(tmp_path / "snap_locus_quick_map.png") as a, \
            Image.open(d / "out" / "snap_locus_quick_map.png") as b:
        assert np.array_equal(np.asarray(a), np.asarray(b))


def test_the_docs_site_builds_strictly(tmp_path):
    """`mkdocs build --strict` (the `docs` extra: mkdocs-material, mkdocstrings): every page of
    docs/ in the navigation, every link and anchor between them resolved, the API reference
    generated from the docstrings without a broken cross-reference. CI installs the extra
    (.ci/run): without it the test fails on the import, it does not skip (issue 21: a test
    that skips where CI lacks something passes without checking)."""
    import mkdocs  # noqa: F401  (the docs extra)
    import mkdocstrings  # noqa: F401
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
                        str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                       capture_output=True, text=True, env=env, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    for name in ("hmdyn.api.Result.plot", "hmdyn.api.Result.table", "hmdyn.sweep.run_sweep"):
        assert f'id="{name}"' in api, name
    # every page of docs/ is in the site (a page left out of the navigation is refused too)
    pages = {p.stem for p in (ROOT / "docs").glob("*.md")}
    built = {p.parent.name for p in (tmp_path / "site").glob("*/index.html")}
    assert pages - {"index"} <= built


def test_a_broken_anchor_fails_the_build(tmp_path):
    """The strictness itself: the same site with one link to a heading that does not exist."""
    import shutil

    import mkdocs  # noqa: F401  (the docs extra, as above)

    docs = tmp_path / "docs"
    shutil.copytree(ROOT / "docs", docs)
    p = docs / "index.md"
    p.write_text(p.read_text() + "\nSee [nowhere](method.md#no-such-heading).\n")
    cfg = (ROOT / "mkdocs.yml").read_text().replace("docs_dir: docs", f"docs_dir: {docs}")
    cfg = cfg.replace("  - mkdocs_hooks.py", f"  - {ROOT / 'mkdocs_hooks.py'}")
    cfg = re.sub(r"  - mkdocstrings:.*", "", cfg, flags=re.S)  # the pages only: quicker
    (tmp_path / "mkdocs.yml").write_text(cfg)
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
                        str(tmp_path / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                       capture_output=True, text=True, env=env, cwd=ROOT)
    assert r.returncode != 0 and "no-such-heading" in r.stderr
