"""Hostile input (issue 10): every bad input is one line naming file, key, value and what is
allowed, exit code 2, before the work; never a traceback, never a silent wrong answer.

Each class of the adversarial pass gets several cases: the fix must cover the class. Most run
``hmdyn.cli.main`` in process (a traceback would be an exception escaping it); a few run the
real command.
"""

import re
import subprocess
import sys

import h5py
import numpy as np
import pytest

from hmdyn import cli, cliargs, scenario
from hmdyn.scenario import SCHEMA, ScenarioError, loads

DYN = ("analysis: dynamics\nbeam: {slenderness: 20.5}\n"
       "field: {program: [{tau: 0, alpha_deg: 170, pstar: 0}, "
       "{tau: 10, alpha_deg: 170, pstar: 0.01}]}\n"
       "initial: {imperfection: 0.01}\n")
BRANCHES = "analysis: branches\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n"


def _main(capsys, *argv):
    """``(exit code, stdout, stderr)`` of ``hmdyn ARGV`` run in this process."""
    try:
        code = cli.main(list(argv))
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _refused(capsys, *argv, match=None):
    """The command ends in exactly one ``hmdyn: error:`` line and exit code 2; its text."""
    code, out, err = _main(capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("hmdyn: error: "), (code, err)
    if match:
        assert re.search(match, lines[0]), lines[0]
    return lines[0]


def _peak(fn):
    """``(result, peak bytes allocated by Python)`` of ``fn()``: how much was built on the way
    (a measure of work that does not depend on the machine's load, unlike a wall-clock time)."""
    import tracemalloc

    tracemalloc.start()
    try:
        out = fn()
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _check(tmp_path, capsys, text, match=None, name="x.yaml"):
    """``hmdyn check`` of scenario ``text`` (str or bytes) is refused in one line."""
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return _refused(capsys, "check", str(p), match=match)


# --- parsing that is bounded and exact ------------------------------------------------------
@pytest.mark.parametrize("text, path, places", [
    ("analysis: branches\nbeam: {slenderness: 20.5, slenderness: 5}\n", "beam.slenderness",
     "line 2 column 8 and line 2 column 27"),
    ("analysis: branches\nbeam:\n  slenderness: 20.5\n  slenderness: 5\n", "beam.slenderness",
     "line 3 column 3 and line 4 column 3"),
    ("analysis: branches\nanalysis: dynamics\n", "analysis", "line 1 column 1 and line 2"),
    (DYN.replace("{tau: 10,", "{tau: 10, tau: 20,"), r"field.program\[1\].tau", "line 3"),
    (BRANCHES + "numerics: {N: 40}\nnumerics: {N: 8}\n", "numerics", "line 4 column 1 and "
     "line 5 column 1"),
])
def test_duplicate_keys_name_the_key_and_both_places(tmp_path, capsys, text, path, places):
    line = _check(tmp_path, capsys, text, match=rf"x\.yaml: {path}: duplicate key")
    assert places in line


BOMB = ('a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
        + "".join(f"{n}: &{n} [{', '.join(['*' + p] * 9)}]\n"
                  for p, n in zip("abcdefg", "bcdefgh", strict=True)))


@pytest.mark.parametrize("where", ["description: *h\n", "field: {alpha_deg: *h, pstar: 1}\n",
                                   "field: {program: [*h]}\n", "beam: *h\n"])
def test_alias_bombs_are_refused_in_bounded_time(tmp_path, capsys, where):
    """A 1 KB document whose aliases expand to 9^8 = 4.3e7 values: refused without expanding
    it (it took 45-150 s and 3.4 GB before), in well under a second."""
    text = "analysis: branches\n" + BOMB + where
    assert len(text) < 1200
    line, peak = _peak(lambda: _check(tmp_path, capsys, text,
                                      match="YAML aliases expand the document by"))
    # the expanded document would hold 4.3e7 values (gigabytes); refused from the composed
    # nodes, the check allocates well under a megabyte (measured 0.1-0.4 MB; the bound leaves
    # room for a first import on the way, up to 30 MB measured)
    assert peak < 5e7 and len(line) < 300


def test_recursive_aliases_and_deep_nesting_are_refused(tmp_path, capsys):
    _check(tmp_path, capsys, "analysis: branches\ndescription: &x [1, *x]\n",
           match="description.*recursive YAML alias")
    _check(tmp_path, capsys, "analysis: branches\ndescription: " + "[" * 200 + "]" * 200 + "\n",
           match="nested (deeper than|too deeply)")
    _check(tmp_path, capsys, "analysis: branches\ndescription: " + "[" * 5000 + "]" * 5000,
           match="nested (deeper than|too deeply)")


def test_a_few_aliases_are_still_allowed():
    sc = loads("analysis: branches\nbeam: {slenderness: 20.5}\n"
               "field: {alpha_deg: [&a 170, *a, 175], pstar: 0.02}\n", "ok.yaml")
    assert sc.alphas_deg == (170.0, 170.0, 175.0)


@pytest.mark.parametrize("data, what", [
    (BRANCHES.encode("utf-16"), "UTF-16/32 byte order mark"),
    (BRANCHES.encode("utf-16-be"), "NUL bytes"),
    (BRANCHES.encode("utf-32"), "byte order mark"),
    ((BRANCHES + "description: café\n").encode("latin-1"), r"byte 0xe9 at line 4"),
    (bytes(range(256)) * 4, "NUL bytes"),
    (b"\x89PNG\r\n\x1a\n" + b"\xff" * 64, r"byte 0x89 at line 1"),
])
def test_files_that_are_not_utf8_text_are_one_line(tmp_path, capsys, data, what):
    line = _check(tmp_path, capsys, data, match="x.yaml: not UTF-8 text")
    assert re.search(what, line), line


def test_utf8_with_a_byte_order_mark_is_read(tmp_path, capsys):
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + BRANCHES.encode())
    code, out, _ = _main(capsys, "check", str(p))
    assert code == 0 and "bom.yaml: ok" in out


@pytest.mark.parametrize("text", ids=["long text", "long list", "long mapping", "control key",
                                      "control value", "2001-digit number"], argvalues=[
    "analysis: '" + "x" * 100_000 + "'\n",
    BRANCHES + "numerics: {N: [" + ", ".join(["1"] * 50_000) + "]}\n",
    BRANCHES + "output: {dpi: {" + ", ".join(f"k{i}: {i}" for i in range(5000)) + "}}\n",
    BRANCHES + '"bad\\nkey\\r\\u2028": 1\n',
    BRANCHES + "description: \"line one\\nline two\\x1b[31m\"\nnumerics: {N: \"a\\nb\"}\n",
    BRANCHES + "beam: {slenderness: 1" + "0" * 2000 + "}\n",
])
def test_error_messages_print_a_short_clipped_excerpt(tmp_path, capsys, text):
    line = _check(tmp_path, capsys, text)
    # the excerpt is clipped at 60 characters (hmdyn.scenario.EXCERPT) plus the fixed text
    assert len(line) < 400, len(line)
    assert not re.search(r"[\x00-\x1f\x7f\u2028]", line)


# --- pre-flight: refuse before the work -------------------------------------------------------
@pytest.mark.parametrize("text, key", [
    (BRANCHES.replace("20.5", "1e9"), "field.pstar"),
    (BRANCHES.replace("0.02", "1e6"), "field.pstar"),
    ("analysis: verify\nbeam: {S: 1e15}\nfield: {alpha_deg: 170, pstar: 0.02}\n", "field.pstar"),
    (DYN + "output: {every: 1e-9}\n", "output.every"),
    (DYN.replace("tau: 10,", "tau: 1e9,"), "output.every"),
    (DYN + "numerics: {N: 512}\noutput: {every: 1e-4}\n", "output.every"),
])
def test_runs_too_large_for_memory_are_refused_by_check(tmp_path, capsys, text, key):
    """These all passed validation and then died of MemoryError (6 GiB to 451 GiB requested)
    after up to 20 s; now check refuses them at once, naming the key and the limit key."""
    line, peak = _peak(lambda: _check(tmp_path, capsys, text,
                                      match=rf"x\.yaml: {re.escape(key)}.*of memory"))
    # refused from the estimate: nothing of the 6-451 GiB is allocated (measured 0.1-0.5 MB,
    # 26 MB where the case is the first to import the statics)
    assert "limits.memory_gib" in line and peak < 2e8


@pytest.mark.parametrize("text, match", [
    (BRANCHES.replace("20.5", "1e200"), r"beam\.slenderness: gives S = inf"),
    (BRANCHES.replace("slenderness: 20.5", "S: 1e250"), r"beam\.S: gives S = 1e\+250"),
    (BRANCHES.replace("slenderness: 20.5", "slenderness: 1e-200"), r"gives S = 0 "),
    ("analysis: branches\nbeam: {physical: {L: 1e300, h: 1e-300, E: 1e5, Br: 0.1, Ba: 0.01}}\n"
     "field: {alpha_deg: 170}\n", r"beam\.physical: gives S = inf"),
    ("analysis: branches\nbeam: {physical: {L: 1, h: 0.05, E: 1e-300, Br: 1e300, Ba: 1e300}}\n"
     "field: {alpha_deg: 170}\n", r"beam\.physical: gives P\* = inf"),
])
def test_sizes_that_overflow_a_float_are_refused(tmp_path, capsys, text, match):
    _check(tmp_path, capsys, text, match=match)


def test_scenario_files_that_are_not_regular_files_are_one_line(tmp_path, capsys):
    _refused(capsys, "check", "/dev/zero", match="/dev/zero: not a regular file")
    _refused(capsys, "check", str(tmp_path), match="is a folder, not a scenario file")
    big = tmp_path / "big.yaml"
    with open(big, "wb") as fh:  # sparse: 17 MB of nothing, larger than any scenario
        fh.truncate(17 * 2**20)
    _refused(capsys, "check", str(big), match=r"bytes \(allowed: at most 16777216")


@pytest.mark.parametrize("text, match", [
    ("analysis: fold_locus\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: {max: 170}}\n",
     r"field\.alpha_deg: \{'max': 170\} is not allowed"),
    (BRANCHES.replace("pstar: 0.02", "pstar: {min: 0.01, max: 0.02}"),
     r"field\.pstar\.min: 0\.01 is not allowed \(allowed: 0; branches are traced from"),
    (BRANCHES.replace("pstar: 0.02", "pstar: [0.01, 0.02]"), r"field\.pstar: .* not allowed"),
    (BRANCHES.replace("pstar: 0.02", "pstar: {from: 0, to: 1, num: 3}"), r"field\.pstar"),
    ("analysis: verify\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n"
     "verify: {pstar: {max: 0.01}}\n", r"verify\.pstar: \{'max': 0\.01\} is not allowed"),
    ("analysis: verify\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n"
     "verify: {pstar: [0.01, 0.5]}\n", r"verify\.pstar: 0\.5 is outside the diagram's window"),
])
def test_ranges_that_would_be_ignored_are_refused(tmp_path, capsys, text, match):
    """Values a run would not honour (a P* window's min, all but the largest of a P* list, a
    verify P* beyond the diagram: 'disagreements: 0 of 0') or could not read ({max} as angles:
    a KeyError) are refused, not silently dropped."""
    _check(tmp_path, capsys, text, match=match)


CRIT = "analysis: critical_points\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170}\n"


@pytest.mark.parametrize("text, match", [
    (CRIT + "critical_points: {count: 0}\n",
     r"critical_points\.count: 0 is out of range \(allowed: >= 1, <= 50\)"),
    (CRIT + "critical_points: {count: 51}\n", r"critical_points\.count: 51 is out of range"),
    (CRIT + "critical_points: {count: 2.5}\n", r"critical_points\.count: 2\.5 is not an integer"),
    (CRIT + "critical_points: {cont: 2}\n", r"critical_points\.cont: unknown key; did you mean "
     r"count\?"),
    (CRIT.replace("field: {alpha_deg: 170}\n", ""), r"field\.alpha_deg: missing required key"),
    (CRIT.replace("170", "[170, 160]"), r"field\.alpha_deg: \[170\.0, 160\.0\] is not allowed "
     r"\(allowed: one angle"),
    (CRIT.replace("170", "{from: 170, to: 160, num: 3}"), r"field\.alpha_deg: .* one angle"),
    (CRIT.replace("170", ".nan"), r"field\.alpha_deg: nan is not allowed"),
    (CRIT.replace("170", ".inf"), r"field\.alpha_deg: inf is not allowed"),
    (CRIT.replace("170}", "170, pstar: 0.01}"), r"field\.pstar: not used by analysis "
     r"'critical_points'"),
    (CRIT + "output: {plots: [dy]}\n", r"output\.plots\[0\]: 'dy' is not drawn by analysis "
     r"'critical_points' \(allowed: theta_L, shapes\)"),
    (CRIT + "numerics: {N: 2}\n", r"numerics\.N: 2 is out of range"),
])
def test_critical_points_keys_are_checked_before_the_work(tmp_path, capsys, text, match):
    """analysis: critical_points (hmdyn folds) refuses a wrong count, a missing, non-finite or
    second angle and keys it does not read, in one line from check and the same from run,
    which writes nothing."""
    line = _check(tmp_path, capsys, text, match=match)
    out = tmp_path / "out"
    assert _refused(capsys, "run", str(tmp_path / "x.yaml"), "-o", str(out), "-q") == line
    assert not out.exists()


def test_the_memory_limit_can_be_raised(tmp_path, capsys):
    """A 1e5-output run at N = 512 holds at least theta and theta_tau, 2 * 1e5 * 513 * 8 B =
    0.76 GiB, and several copies of them (the estimate is calibrated against measured peaks in
    benchmarks/bench_preflight.py): refused under the 4 GiB default, allowed under 8 GiB."""
    text = DYN.replace("tau: 10,", "tau: 1e5,") + "numerics: {N: 512}\n"
    text += "output: {gif: {enabled: false}}\n"
    line = _check(tmp_path, capsys, text, match="of memory")
    need = float(re.search(r"about ([0-9.e+]+) GiB", line).group(1))
    assert 2 * 1e5 * 513 * 8 / 2**30 < need < 8
    p = tmp_path / "raised.yaml"
    p.write_text(text + "limits: {memory_gib: 8, output_gib: 8}\n")
    code, out, err = _main(capsys, "check", str(p))
    assert code == 0, err


def test_outputs_too_large_are_refused(tmp_path, capsys):
    # 5000 frames of 3600 x 2700 pixels, a byte each: 45.3 GiB before compression
    _check(tmp_path, capsys, DYN + "output: {gif: {frames: 5000, dpi: 600}}\n",
           match=r"output\.gif\.frames = 5000: .*45\.3 GiB of output.*limits\.output_gib")


@pytest.mark.parametrize("key, values", [
    ("numerics.rtol", [0.0, -1e-6, 1.0, 1.5, float("nan"), 0.5, 1e-300, 0.999999]),
    ("numerics.atol", [0.0, -1.0, 1e-300, 1e3]),
    ("numerics.max_order", [0, 1, 5, 6, 2.5]),
    ("numerics.N", [3, 4, 7, 512, 513]),
])
def test_numeric_settings_are_valid_exactly_when_the_solver_accepts_them(key, values):
    """The solver's own constructors are the reference: SolverOptions checks rtol, atol and
    max_order, BeamGrid N; validation must agree on every value (``rtol: 1`` passed validation
    and was then rejected with a traceback), except the tolerances below round-off that the
    keys refuse on top (docs/scenarios.md: rtol >= 1e-14, atol >= 1e-15; 1e-300 ran to NaN)."""
    floor = {"numerics.rtol": 1e-14, "numerics.atol": 1e-15}.get(key, -float("inf"))
    from hmdyn.dynamics.integrate import SolverOptions
    from hmdyn.model.cheb import BeamGrid

    for v in values:
        try:
            if key == "numerics.N":
                BeamGrid(int(v)).Vinv if v == int(v) and v <= 512 else None  # noqa: B018
                solver_ok = v == int(v) and 4 <= v <= 512  # the schema cap of a dense grid
            else:
                SolverOptions(**{key.split(".")[1]: v})
                solver_ok = v >= floor
        except ValueError:
            solver_ok = False
        sect, name = key.split(".")
        try:
            loads(DYN + f"{sect}: {{{name}: {v!r}}}\n".replace("nan", ".nan"), "x.yaml")
            valid = True
        except ScenarioError:
            valid = False
        assert valid == solver_ok, (key, v)


@pytest.mark.parametrize("key, values", [
    ("viscous", [-1e-9, 0.0, 0.3, 1e300, float("inf")]),
    ("kelvin_voigt", [-1.0, 0.0, 0.01, 1e300, float("nan")]),
])
def test_damping_is_valid_exactly_when_the_model_accepts_it(key, values):
    """Reference: hmdyn.model.beam_model.BeamModel, which takes c_visc and eta finite and >= 0."""
    from hmdyn.model.beam_model import BeamModel
    from hmdyn.model.cheb import BeamGrid
    from hmdyn.model.physics import Beam

    for v in values:
        try:
            BeamModel(Beam(5043.0), BeamGrid(8), **{"viscous": {"c_visc": v},
                                                    "kelvin_voigt": {"eta": v}}[key])
            model_ok = True
        except ValueError:
            model_ok = False
        text = DYN + f"model: {{damping: {{{key}: {v!r}}}}}\n"
        try:
            loads(text.replace("nan", ".nan").replace("inf", ".inf"), "x.yaml")
            valid = True
        except ScenarioError:
            valid = False
        assert valid == model_ok, (key, v)


@pytest.mark.parametrize("fps", [1e-300, 0.001, 0.0015, 0.01, 1.0, 20.0, 100.0, 101.0, 1e300])
def test_gif_rates_are_valid_only_where_a_gif_can_store_them(tmp_path, fps):
    """Reference: Pillow writing a GIF with the delay hmdyn.results.animate uses (max(10, 1000/fps)
    ms; GIF delays are hundredths of a second in 16 bits): every rate validation accepts is one
    Pillow stores, and no faster rate than 100 fps (10 ms) is accepted, since it would play at
    100 fps (fps 1e-3 passed validation and failed after the whole run)."""
    from PIL import Image

    frames = [Image.new("P", (8, 8), i) for i in range(2)]
    try:
        frames[0].save(tmp_path / "t.gif", save_all=True, append_images=frames[1:],
                       duration=max(10, round(1000.0 / fps)), loop=0)
        stored = fps <= 100.0
    except (OverflowError, ValueError):
        stored = False
    try:
        loads(DYN + f"output: {{gif: {{fps: {fps!r}}}}}\n", "x.yaml")
        valid = True
    except ScenarioError:
        valid = False
    assert stored or not valid  # nothing accepted that the GIF cannot store
    assert valid == (0.01 <= fps <= 100.0)  # the documented range (output.gif.fps)


@pytest.mark.parametrize("text", [
    BRANCHES.replace("alpha_deg: 170", "alpha_deg: {from: 0, to: 180, num: 1000000000}"),
    BRANCHES.replace("alpha_deg: 170", "alpha_deg: [" + ", ".join(["170"] * 10001) + "]"),
    "analysis: family\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 90, pstar: 0.02}\n"
    "family: {slenderness: {from: 5, to: 50, num: 123456789}}\n",
], ids=["num 1e9", "10001 angles", "family num"])
def test_ranges_are_bounded_before_they_are_built(tmp_path, capsys, text):
    _, peak = _peak(lambda: _check(tmp_path, capsys, text,
                                   match=r"(num: .* in \[1, 10000\]|at most 10000)"))
    # 1e9 angles would be 8 GB; the refusal allocates little beyond the 10001-angle document
    # itself (measured 0.1-3 MB)
    assert peak < 2e8


@pytest.mark.parametrize("text, match", [
    (DYN.replace(", {tau: 10, alpha_deg: 170, pstar: 0.01}", ""), "at least two breakpoints"),
    (DYN.replace("{tau: 10,", "{tau: 0,"), "must be greater than the previous"),
    (DYN + "output: {plots: [theta_L]}\n", "not drawn by analysis 'dynamics'"),
])
def test_check_refuses_what_run_would_refuse(tmp_path, capsys, text, match):
    """check and run share one validation path: the same line from both, and run writes
    nothing (the one-breakpoint program was accepted by check and refused by run)."""
    line = _check(tmp_path, capsys, text, match=match)
    out = tmp_path / "out"
    assert _refused(capsys, "run", str(tmp_path / "x.yaml"), "-o", str(out), "-q") == line
    assert not out.exists()


@pytest.mark.parametrize("analysis_text, plot", [
    (BRANCHES, "tip"),
    (BRANCHES, "pstar"),
    ("analysis: fold_locus\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: [170, 160]}\n",
     "shapes"),
    ("analysis: family\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: [170], pstar: 0.02}\n",
     "verified"),
    ("analysis: verify\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n",
     "theta_L"),
    (DYN, "shapes"),
])
def test_plot_names_are_checked_per_analysis(tmp_path, capsys, analysis_text, plot):
    """The names each analysis draws are those of its registry line (hmdyn.analyses.REGISTRY,
    drawn by its module's draw); ``plots: [tip]`` on a static run raised KeyError after
    writing."""
    _check(tmp_path, capsys, analysis_text + f"output: {{plots: [{plot}]}}\n",
           match=rf"output\.plots\[0\]: '{plot}' is not drawn by analysis")


def test_every_default_plot_is_allowed_for_its_analysis():
    """The figures an analysis draws by default (its registry line) must pass the same
    validation as names a scenario gives, and the schema allows what the registry declares."""
    from hmdyn.analyses import REGISTRY

    for name, a in REGISTRY.items():
        assert a.default_plots and set(a.default_plots) <= set(scenario.PLOTS[name]), name
        assert scenario.PLOTS[name] == a.plots, name
    assert tuple(REGISTRY) == scenario.SCHEMA["analysis"].choices


# --- no silent wrong answers ------------------------------------------------------------------
def test_an_explicit_N_that_does_not_resolve_the_diagram_is_refused(tmp_path, capsys):
    """N = 4 at alpha = 170, P* = 0.02 invents B6, B7 and a fold at 0.01448 (resolved: 0.01564,
    Fig. 6); it is refused, naming N = 40 (the automatic N) that resolves it, and no file is
    written."""
    p = tmp_path / "n4.yaml"
    p.write_text(BRANCHES + "numerics: {N: 4}\n")
    out = tmp_path / "out"
    line = _refused(capsys, "run", str(p), "-o", str(out), "-q",
                    match=r"numerics\.N: 4 does not resolve the result \(Chebyshev tail")
    assert "N = 40 resolves it" in line and "remove numerics.N" in line
    assert not out.exists()


def test_an_explicit_N_that_resolves_the_diagram_runs(tmp_path, capsys):
    """N = 40 at alpha = 170: tail 1e-11, below the 1e-8 the fold locus holds; the second fold
    is the paper's 0.01564 (Fig. 6)."""
    p = tmp_path / "n40.yaml"
    p.write_text(BRANCHES + "numerics: {N: 40}\noutput: {plots: [theta_L]}\n")
    code, out, err = _main(capsys, "run", str(p), "-o", str(tmp_path / "o"), "-q", "--no-plots")
    assert code == 0, err
    assert re.search(r"fold +P\* = 0\.01564", out)


def test_an_explicit_N_refused_at_90_deg_names_a_finer_one(tmp_path, capsys):
    """At 90 deg, P* = 0.1 the shapes need N > 40 (boundary layers; auto N = 80): N = 24 is
    refused with the automatic 80."""
    p = tmp_path / "n24.yaml"
    p.write_text(BRANCHES.replace("170", "90").replace("0.02", "0.1") + "numerics: {N: 24}\n")
    line = _refused(capsys, "run", str(p), "-o", str(tmp_path / "o"), "-q")
    assert "numerics.N: 24 does not resolve" in line and "N = 80 resolves it" in line


def test_an_explicit_N_is_checked_in_every_static_analysis(tmp_path, capsys):
    """The same check for a family (B2 at 170 and 150 deg, P* <= 0.05: N = 8 leaves a tail of
    ~1e-2; the automatic N is 56 = 8 ceil(0.75 sqrt(P)) at P = S P*/3 = 84), a fold locus (N = 8
    reaches only the 180-deg pitchfork of 4 angles; N = 40 follows the locus to 150 deg, as
    Fig. 8) and ``hmdyn branches --N``."""
    fam = tmp_path / "fam.yaml"
    fam.write_text("analysis: family\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: [170, 150],"
                   " pstar: 0.05}\nfamily: {branch: B2}\nnumerics: {N: 8}\n")
    _refused(capsys, "run", str(fam), "-o", str(tmp_path / "o"), "-q",
             match=r"numerics\.N: 8 does not resolve .*N = 56 resolves it")
    loc = tmp_path / "loc.yaml"
    loc.write_text("analysis: fold_locus\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: {from: "
                   "180, to: 150, num: 4}}\nnumerics: {N: 8}\n")
    _refused(capsys, "run", str(loc), "-o", str(tmp_path / "o"), "-q",
             match=r"numerics\.N: 8 reaches the fold at 1 of 4 angles, N = 40 at 4")
    _refused(capsys, "branches", "--alpha", "170", "--slenderness", "20.5", "--N", "4",
             match=r"--N 4 does not resolve .*N = 40 resolves it.*remove --N")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("labels, lost", [("[B7]", "B7"), ("[B3, B9]", "B9"), ("B6", "B6")])
def test_branches_that_match_nothing_are_refused(tmp_path, capsys, labels, lost):
    """At 170 deg, P* <= 0.02 the diagram has B1..B5 (Fig. 6): B6..B9 match nothing."""
    p = tmp_path / "b.yaml"
    p.write_text(BRANCHES + f"branches: {labels}\n")
    out = tmp_path / "out"
    line = _refused(capsys, "run", str(p), "-o", str(out), "-q",
                    match=rf"branches: {lost} matched no branch")
    assert "B1, B2, B3, B4, B5" in line and not out.exists()


def test_angles_are_printed_with_the_digits_that_distinguish_them(tmp_path, capsys):
    """179.99999 deg has folds (Fig. 5 is the pitchfork case at exactly 180): the summary says
    179.99999, not 180."""
    from hmdyn.model.physics import deg_text

    assert deg_text(179.99999) == "179.99999"
    assert deg_text(180 - 1e-10) != deg_text(180.0)
    assert deg_text(170.0) == "170"
    p = tmp_path / "a.yaml"
    p.write_text(BRANCHES.replace("170", "179.99999"))
    code, out, err = _main(capsys, "run", str(p), "-o", str(tmp_path / "o"), "-q", "--no-plots")
    assert code == 0, err
    assert "alpha = 179.99999 deg" in out and re.search(r"\n +fold ", out)


# --- command line, restart files, hints -------------------------------------------------------
@pytest.mark.parametrize("argv, match", [
    (["branches", "--alpha", "170", "--slenderness", "20.5", "--N", "2"], r"--N: 2 is out of"),
    (["branches", "--alpha", "170", "--slenderness", "20.5", "--N", "1000"], r"<= 512"),
    (["branches", "--alpha", "170", "--slenderness", "20.5", "--N", "1e3"], "an integer"),
    (["folds", "--alpha", "170", "--count", "-3"], r"--count: -3 is out of range"),
    (["folds", "--alpha", "170", "--count", "0"], r"--count: 0 is out of range"),
    (["folds", "--alpha", "170", "--slenderness", "20.5", "--count", "51"],
     r"--count: 51 is out of range \(allowed: >= 1, <= 50, as scenario key critical_points"),
    (["folds", "--alpha", "170", "--slenderness", "20.5", "--count", "2.5"], "an integer"),
    (["folds", "--alpha", "inf", "--slenderness", "20.5"], "--alpha must be finite"),
    (["folds", "--slenderness", "20.5"], "required: --alpha"),
    (["folds", "--alpha", "170", "--slenderness", "3", "--N", "x"], r"--N: must be an integer"),
    (["branches", "--alpha", "170", "--slenderness", "20.5", "--plot", "x.xyz"], r"\.png"),
    (["branches", "--alpha", "170", "--slenderness", "20.5", "-o", "x.txt"], r"\.h5"),
    (["branches", "--alpha", "nan", "--slenderness", "20.5"], "finite"),
    (["animate", "r.h5", "-o", "x.png"], r"-o/--output: 'x\.png' must be .*\.gif"),
    (["animate", "r.h5", "--frames", "1"], r"--frames: 1 is out of range"),
    (["animate", "r.h5", "--dpi", "5"], r"--dpi: 5 is out of range"),
    (["animate", "r.h5", "--fps", "0"], r"--fps: 0(\.0)? is out of range"),
    (["verify", "--alpha", "170", "--pstar", "0", "--slenderness", "20.5"], "--pstar"),
    (["folds", "--alpha", "170", "--slenderness", "1e200"], r"--slenderness 1e\+200 gives S"),
    (["branches", "--alpha", "170", "--S", "1e300"], r"--S 1e\+300 gives S"),
    (["branches", "--alpha", "170", "--slenderness", "20.5", "--pstar-max", "1e6"],
     r"--pstar-max: the diagram needs about 7\.2\de\+03 GiB"),
    (["animate", "r.h5", "--size", "100", "100", "--dpi", "600"], r"Mpixel a frame"),
    (["animate", "r.h5", "--frames", "5000", "--dpi", "600"], r"45\.3 GiB for 5000 frames"),
])
def test_command_line_flags_are_checked_like_scenario_keys(capsys, monkeypatch, argv, match):
    """Refused before any computation: every command's work is replaced by a failure here, so
    a check that came after it would show as that failure, not as the refusal."""
    from hmdyn.analyses import branches, critical_points, verify
    from hmdyn.results import animate

    def work(*a, **k):
        raise AssertionError("the work started before the flags were checked")

    for mod, name in ((branches, "diagrams"), (verify, "at_field"),
                      (critical_points, "points"), (animate, "animate")):
        monkeypatch.setattr(mod, name, work)
    _refused(capsys, *argv, match=match)


def test_flags_allow_what_their_scenario_keys_allow():
    """--N, --frames, --dpi and --fps are checked by the schema entry they share a meaning
    with: the bounds are the schema's."""
    conv = cliargs._key("numerics.N")  # the flags' types live in hmdyn.cliargs
    k = SCHEMA["numerics"].children["N"]
    assert conv(str(k.lo)) == k.lo and conv(str(k.hi)) == k.hi
    for bad in (k.lo - 1, k.hi + 1):
        with pytest.raises(Exception, match="out of range"):
            conv(str(bad))


def _result(path, theta, theta_tau=None, zeta=None, tau=None):
    n = theta.shape[1]
    with h5py.File(path, "w") as f:
        f["state/theta"] = theta
        f["state/theta_tau"] = np.zeros_like(theta) if theta_tau is None else theta_tau
        f["grid/zeta"] = np.linspace(0, 1, n) if zeta is None else zeta
        f["time/tau"] = np.arange(theta.shape[0], dtype=float) if tau is None else tau
    return path


def _restart(tmp_path, capsys, src, match):
    text = DYN.replace("initial: {imperfection: 0.01}", f"initial: {{from: {src}}}")
    return _check(tmp_path, capsys, text, match=rf"x\.yaml: initial\.from: .*{match}")


def test_restart_files_are_checked_one_failure_each(tmp_path, capsys):
    """Each kind of bad restart file gets its own line, at check time."""
    good = np.tile(np.linspace(0, 0.1, 17), (3, 1))
    _restart(tmp_path, capsys, "missing.h5", "missing.h5: no such file")
    nan = good.copy()
    nan[-1, 4] = np.nan
    _restart(tmp_path, capsys, _result(tmp_path / "nan.h5", nan).name,
             r"the last state \(tau = 2\) is not finite")
    _restart(tmp_path, capsys, _result(tmp_path / "wide.h5", good, zeta=np.linspace(0, 1, 9)
                                       ).name, r"/state/theta has shape \(3, 17\), not")
    _restart(tmp_path, capsys, _result(tmp_path / "om.h5", good, theta_tau=good[:, :5]).name,
             r"/state/theta_tau has shape")
    whole = (tmp_path / "whole.h5")
    _result(whole, good)
    (tmp_path / "cut.h5").write_bytes(whole.read_bytes()[:1000])
    _restart(tmp_path, capsys, "cut.h5", "not an HDF5 file, or a truncated one")
    (tmp_path / "text.h5").write_text("just text\n")
    _restart(tmp_path, capsys, "text.h5", "not an HDF5 file")
    with h5py.File(tmp_path / "static.h5", "w") as f:
        f["branches/B1/theta"] = good
    _restart(tmp_path, capsys, "static.h5", "not a dynamic result file")
    (tmp_path / "folder.h5").mkdir()
    _restart(tmp_path, capsys, "folder.h5", "is a folder")


def test_a_good_restart_file_passes_check(tmp_path, capsys):
    _result(tmp_path / "good.h5", np.tile(np.linspace(0, 0.1, 17), (3, 1)))
    p = tmp_path / "x.yaml"
    p.write_text(DYN.replace("initial: {imperfection: 0.01}", "initial: {from: good.h5}"))
    code, out, err = _main(capsys, "check", str(p))
    assert code == 0, err
    assert out.startswith(f"{p}: ok (dynamics") and err == ""


_KEY = re.compile(r"\b[a-z_]+(?:\.[a-z_]+)+\b")


@pytest.mark.parametrize("extra, analysis", [
    ("", "dynamics"), ("numerics: {accuracy: 1e-4}\n", "dynamics"), ("", "verify")])
@pytest.mark.parametrize("status", [-1, -2, -3, -4, "TOO_MUCH_WORK", "PROJECTED_TOO_MUCH_WORK",
                                    "NONFINITE", "CALLBACK"])
def test_solver_hints_name_only_keys_the_user_can_set(status, extra, analysis):
    """Every dotted name in a hint is a key of the schema that the scenario's analysis uses and
    the scenario may set (with numerics.accuracy, N, rtol and atol are excluded); the solver's
    internal settings (max_num_steps, max_step, c_visc) are not named."""
    from hmdyn.analyses.dynamic_run import scenario_hint

    text = (DYN + extra if analysis == "dynamics" else
            "analysis: verify\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n")
    sc = loads(text, "x.yaml")
    hint = scenario_hint(status, sc, 5)
    for name in ("max_num_steps", "max_step", "max_total_steps", "c_visc", "atol_omega"):
        assert name not in hint.replace("numerics.max_order", ""), hint
    for dotted in _KEY.findall(hint):
        key = scenario.key(dotted)  # KeyError: not a key
        assert analysis in key.analyses, dotted
        if extra:
            assert dotted not in ("numerics.N", "numerics.rtol", "numerics.atol"), hint


@pytest.mark.parametrize("text", [BRANCHES, "analysis: fold_locus\nbeam: {slenderness: 20.5}\n"
                                  "field: {alpha_deg: [170, 160]}\n",
                                  BRANCHES.replace("pstar: 0.02", "P: 34")])
def test_static_failure_hints_name_scenario_keys(text):
    """A failed continuation (e.g. 170 deg, P* = 0.3 at the automatic N = 136: 'continuation
    step fell below 1e-07', 13 s) hints in keys the scenario uses."""
    from hmdyn.analyses._static import static_failure

    sc = loads(text, "x.yaml")
    hint = static_failure("continuation step fell below 1e-07 at lam=362", sc)
    names = _KEY.findall(hint.split("Try:")[1])
    assert names
    for dotted in names:
        assert sc.analysis in scenario.key(dotted).analyses, dotted
    assert ("field.P" in hint) == ("P: 34" in text)


@pytest.mark.parametrize("command", ["branches", "folds", "verify"])
def test_static_failure_hints_name_the_command_s_flags(command):
    """The same failure under a command names that command's own options (the parser's)."""
    from hmdyn.analyses._static import static_failure

    sub = next(a for a in cli.build_parser()._actions if a.dest == "command").choices[command]
    options = {o for a in sub._actions for o in a.option_strings}
    hint = static_failure("continuation step fell below 1e-07", flags=cli._STATIC_FLAGS[command])
    flags = re.findall(r"--[a-z-]+", hint)
    assert flags and set(flags) <= options, (flags, options)


def test_a_failed_integration_hints_in_scenario_keys(tmp_path, capsys, monkeypatch):
    """CVODE's "too much accuracy requested" (status -2, what tolerances of 1e-300 gave before
    the keys refused them) ends in exit 3 and one line whose hint names the scenario's keys
    (the solver's failure is injected: no scenario can ask for such tolerances now)."""
    from hmdyn.dynamics import integrate as integ

    def integrate(*a, **k):
        raise integ.IntegrationError("the requested accuracy is too high", "cvode", 0.0, 170.0,
                                     0.0, -2, "loosen rtol and atol")

    monkeypatch.setattr(integ, "integrate", integrate)
    p = tmp_path / "tight.yaml"
    p.write_text(DYN + "numerics: {rtol: 1e-14, atol: 1e-15}\n")
    code, out, err = _main(capsys, "run", str(p), "-o", str(tmp_path / "o"), "-q")
    lines = err.strip().splitlines()
    assert code == 3 and len(lines) == 1, err
    assert "[status -2]. Try: loosen numerics.rtol and numerics.atol" in lines[0]
    assert not (tmp_path / "o").exists()


def test_the_real_command_prints_one_line_and_no_traceback(tmp_path):
    p = tmp_path / "bomb.yaml"
    p.write_text("analysis: branches\n" + BOMB + "description: *h\n")
    r = subprocess.run([sys.executable, "-m", "hmdyn", "check", str(p)], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
