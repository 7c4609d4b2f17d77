"""Mutation testing of hmdyn's core modules with cosmic-ray (issue 21): does the default test
suite catch small, plausible bugs put into the source one at a time?

    pip install '.[mutation]' && python benchmarks/bench_mutation.py

For each module of :data:`MODULES` cosmic-ray lists every mutant its operators can make (a
``+`` turned into ``-``, a ``<`` into ``<=``, a constant changed, a negation dropped, ...); the
operators kept (:data:`OPERATORS`) are the plausible slips of a person editing physics code.
A fixed, seeded sample of them (``--per-module``, the same sample on every run) is then applied
one at a time in a scratch copy of the repository (cosmic-ray edits files in place, so the
working tree is never touched) and the module's own fast test selection of the default suite is
run against it: a failing selection (or one past its timeout) kills the mutant. Survivors are
listed with their line and diff, each either killed by a test added since or explained as
equivalent (:data:`EQUIVALENT`: the mutant cannot change any result).

Writes ``benchmarks/results/mutation.json`` (every sampled mutant and its outcome) and
``benchmarks/results/mutation.md`` (the report). CPU-heavy: each mutant starts the module's
tests in a fresh interpreter (4-15 s); the full sample (~15 modules x 12) takes 30-60 min on one
core, run niced. ``--modules physics,cheb`` runs some modules only (merged into the report);
``--recheck`` runs again only the survivors of the last report; ``--named`` the seven mutants
issue 21 found (:data:`NAMED`), each of which the default suite must now catch; ``--report``
writes the report again from the JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results"

#: module -> the fast selection of the default suite that tests it (pytest arguments)
MODULES = {
    "hmdyn/model/physics.py": ["tests/test_model.py", "tests/test_events.py"],
    "hmdyn/model/beam_model.py": ["tests/test_model.py"],
    "hmdyn/model/cheb.py": ["tests/test_cheb.py"],
    "hmdyn/model/scaling.py": ["tests/test_events.py", "tests/test_scenario.py"],
    "hmdyn/model/newton.py": ["tests/test_statics.py", "-k", "neutral or alpha_zero or "
                              "inextensible or eigenvalue or paper_critical or newton"],
    "hmdyn/dynamics/dense.py": ["tests/test_dense.py", "tests/test_integrate.py", "-k",
                                "not flagship and (dense or hermite or piece)"],
    "hmdyn/dynamics/events.py": ["tests/test_events.py", "tests/test_dynamics.py", "-k",
                                 "crossing or settled or rings or static_fold or peak_is or "
                                 "snap_error or snap_window or running_max or detect_snaps or "
                                 "emerges or mid_snap"],
    "hmdyn/dynamics/perturbation.py": ["tests/test_stability.py", "-k",
                                       "alpha180_pstar0.004 or predicted or verify_json or "
                                       "shapes or verify_diagram"],
    "hmdyn/statics/shooting.py": ["tests/test_shooting.py"],
    "hmdyn/statics/continuation.py": ["tests/test_statics.py",
                                      "tests/test_magnetization_statics.py::"
                                      "test_two_segment_diagrams_are_those_of_an_independent_"
                                      "shooting[0]", "-k", "paper_critical or "
                                      "neutral or eigenvalue or pitchforks_match or mirror or "
                                      "window_edge or continuation_ or closed_check or farther "
                                      "or outside_its_bracket or two_segment"],
    "hmdyn/statics/diagram.py": ["tests/test_statics.py", "-k", "paper_critical or neutral or "
                                 "alpha_zero or eigenvalue or mirror or five_branches or "
                                 "window_edge or diagram_"],
    "hmdyn/scenario/sections.py": ["tests/test_scenario.py", "tests/test_analysis_checks.py"],
    "hmdyn/scenario/schema.py": ["tests/test_scenario.py", "tests/test_analysis_checks.py",
                                 "tests/test_hostile_round3.py",
                                 "tests/test_cli.py::test_docs_key_table_is_current", "-k",
                                 "not sweep"],
    "hmdyn/sweep/cell.py": ["tests/test_sweep.py", "-k",
                            "own_measures or table or mistake or bad_cell or a_cell_"],
    "hmdyn/sweep/table.py": ["tests/test_hostile_round3.py", "-k", "table or rows or finished"],
}

#: the operators kept: arithmetic and comparison slips, a sign or a negation dropped, a
#: constant changed, a boolean or a loop broken (bitwise, floor-division, identity and
#: variable-swapping operators make mostly nonsense or equivalent mutants in numerical code)
OPERATORS = [
    r"core/ReplaceBinaryOperator_(Add_Sub|Sub_Add|Mul_Div|Div_Mul|Pow_Mul|Mul_Add)$",
    r"core/ReplaceComparisonOperator_(Lt_LtE|LtE_Lt|Gt_GtE|GtE_Gt|Eq_NotEq|NotEq_Eq|Lt_Gt|"
    r"Gt_Lt)$",
    r"core/ReplaceUnaryOperator_(USub_UAdd|Delete_USub|Delete_Not)$",
    r"core/(AddNot|ReplaceTrueWithFalse|ReplaceFalseWithTrue|ReplaceAndWithOr|ReplaceOrWithAnd|"
    r"NumberReplacer|ZeroIterationForLoop|ReplaceBreakWithContinue)$",
]

#: survivors that cannot change any result, by (module, the mutated line as the mutant has it):
#: why each is equivalent (filled from the report's survivors after reading each one)
EQUIVALENT: dict[tuple[str, str], str] = {
    ("hmdyn/model/beam_model.py",
     "a = lapack.dgesv(M.copy(), F, overwrite_a=1, overwrite_b= 2)[2]"):
        "overwrite_b is a flag: LAPACK's wrapper reads any non-zero value as true",
    ("hmdyn/model/beam_model.py",
     "return wn[order], (-lam.real / np.where(wn > 0, wn, 2.0))[order]"):
        "the fallback divisor is used only where wn = |lambda| = 0, where -Re(lambda) = 0 too: "
        "0/1 and 0/2 are both 0",
    ("hmdyn/model/cheb.py", "D = np.outer(c, 1.0 / c) / (dx - np.eye(N + 1))"):
        "the eye only keeps the diagonal from dividing by zero: the next line replaces each "
        "diagonal entry by minus its row's off-diagonal sum, whether it held +1 or -1 "
        "(round-off of 1e-16 relative aside)",
    ("hmdyn/model/newton.py",
     "return step <= tol or (step <= ROUNDOFF_STEP and step >= 0.5 * prev)"):
        "a step exactly half the previous one (computed in floating point)",
    ("hmdyn/model/newton.py", "return float(ev.min()), int(np.count_nonzero(ev <= 0.0))"):
        "an eigenvalue exactly 0.0 in floating point: the neutral ones are told apart by "
        "NEUTRAL_TOL, never by this count",
    ("hmdyn/model/newton.py",
     "return step < tol or (step <= ROUNDOFF_STEP and step > 0.5 * prev)"):
        "a step exactly equal to the tolerance (computed in floating point)",
    ("hmdyn/model/newton.py",
     "return step <= tol or (step < ROUNDOFF_STEP and step > 0.5 * prev)"):
        "a step exactly equal to ROUNDOFF_STEP (computed in floating point)",
    ("hmdyn/model/newton.py",
     "def newton(system: System, u0, lam: float, *, tol: float = 1e-12, maxiter: int = 31):"):
        "one more iteration before a failure is reported: converging solves take at most 18 "
        "here, a diverging one fails either way",
    ("hmdyn/dynamics/dense.py",
     "while 0 <= j < t.size and len(out) <= 4:  # never more than four from one side"):
        "a fifth step from one side is never used: _end_stencil takes at most four from "
        "each (n_lo, n_hi <= 4), and its fallback does not depend on how many lie beyond four",
    ("hmdyn/dynamics/events.py", "last = len(res.tau) + 1"):
        "only a clamp: the onset, peak and group end are step times, none after the last "
        "output (the run ends on one), so searchsorted never passes len - 1",
    ("hmdyn/dynamics/events.py", "below = np.nonzero(m[: j + 0] < level)[0]"):
        "the peak step j is never below the level: its motion is the group's largest, above "
        "the threshold that makes it a group",
    ("hmdyn/dynamics/events.py", "if rise(ts[i]) <= 0 <= rise(ts[i + 1]):"):
        "rise at step i is below zero by construction (i is the last step below the level); "
        "exactly 0.0 does not occur",
    ("hmdyn/dynamics/events.py",
     "t_on = float(brentq(rise, ts[i], ts[i + 1], xtol=1e-12 * max( 2.0, ts[i + 1]),"):
        "an onset tolerance of 2e-12 instead of 1e-12 tau where tau < 2: below every "
        "uncertainty the onset carries (the rerun's difference, 1e-8 tau and more)",
    ("hmdyn/dynamics/events.py",
     "t = brentq(lambda x: float(gap(x)[0]), ts[i], ts[i + 1], xtol=1e-12 / max(1.0, ts[i + 1]))"):
        "a tighter Brent tolerance on the settling time: the same root to 1e-12 tau",
    ("hmdyn/dynamics/events.py",
     "t_on = float(brentq(rise, ts[i], ts[i + 1], xtol=1e-12 * max(1.0, ts[i + 0]),"):
        "the onset's Brent tolerance scaled by the step's start instead of its end: 1e-12 tau "
        "times numbers one step apart, far below the onset's uncertainty (1e-8 tau and more)",
    ("hmdyn/dynamics/events.py", "k1 = max(int(np.searchsorted(res.tau, t1)) - 0, k0)"):
        "the level after the snap read at the window's last output instead of the one before: "
        "the window ends where the ringing's energy is WINDOW_FRACTION = 1e-12 of the peak "
        "(amplitude 1e-6), so the level moves by ~1e-6 of the swing, the same for both runs",
    ("hmdyn/dynamics/perturbation.py", "return abs(self.predicted_rate) <= MARGIN"):
        "a predicted rate exactly MARGIN in size (an eigenvalue's real part in floating "
        "point)",
    ("hmdyn/dynamics/perturbation.py", "lin = self.predicted_rate <= 0"):
        "a predicted rate of exactly 0.0 (an eigenvalue's real part in floating point); "
        "near zero the verdict is marginal and agree() returns before this line",
    ("hmdyn/dynamics/perturbation.py",
     'trials.append((name, "returns" if d[- 2] < amplitude else "departs", r, label,'):
        "a returning run decays by e^-25 over its length: its last two samples are both far "
        "below the amplitude",
    ("hmdyn/dynamics/perturbation.py", "if d <= dist:"):
        "two known equilibria exactly as far from the end state: distinct equilibria are "
        "never at the same floating-point distance",
    ("hmdyn/statics/shooting.py",
     "def scan(P: float, alpha: float, beam: Beam, *, n_scan: int = 1201, n_steps: int = 201):"):
        "one more RK4 step of the cheap scan: it only brackets the roots, which solve then "
        "converges at the full step count",
    ("hmdyn/statics/shooting.py",
     "return np.where(denom != 1.0, grid[idx] - r[idx] * (grid[idx + 1] - grid[idx]) / safe,"):
        "a bracketed sign change means denom != 0, so the interpolation is taken either way "
        "(denom exactly 1.0 does not occur)",
    ("hmdyn/statics/shooting.py", "enumerate(zip(e[:-1], e[1:], strict=False))]"):
        "e[:-1] and e[1:] of one tuple always have the same length: strict never fires",
    ("hmdyn/statics/shooting.py",
     "n = max(400, int( 39 * np.sqrt(abs(P)))) if n_steps is None else int(n_steps)"):
        "the Morse index counts the sign changes of the Jacobi field's y', half a wavelength "
        "pi / sqrt(P) apart: 39 steps per sqrt(P) (past P = 100, where this beats 400) put "
        "over 120 steps in each half wavelength as 40 do, and count the same",
    ("hmdyn/statics/continuation.py",
     "step = max(float(np.max(np.abs(d[:n]))) * max(1.0, float(np.max(np.abs(u)))),"):
        "a stricter Newton test where |u| > 1 rad (times |u| <= 2 pi): quadratic convergence "
        "takes at most one more iteration to the same point",
    ("hmdyn/statics/continuation.py",
     "turn = np.degrees(np.arccos(np.clip(cosang, - 2.0, 1.0)))"):
        "the cosine of two unit tangents is >= -1 up to round-off; arccos of -1 - 1e-16 is "
        "reached only by a full reversal, which the step control refuses before",
    ("hmdyn/statics/continuation.py", "if h * 0.5 <= h_min:"):
        "a halved step exactly equal to h_min (floating point)",
    ("hmdyn/statics/continuation.py",
     "def locate_critical(system: System, a: Point, b: Point, *, tol=1e-13, maxiter= 41):"):
        "one more iteration before a failure: the location converges in a few",
    ("hmdyn/statics/continuation.py",
     'if not lo - 1e-9 * max(1.0, hi) < cp["lam"] <= hi + 1e-9 * max(1.0, hi):'):
        "a pitchfork located exactly on the widened bracket's lower end (floating point)",
    ("hmdyn/statics/continuation.py", "lam = a.lam - f * (b.lam - a.lam)"):
        "only the starting guess of the fold system's Newton (lam off by at most one "
        "continuation step): the fold is that system's root, and _events refuses a located "
        "point farther than 1.5 steps from the bracket, so a guess that led elsewhere is an "
        "error, never a different fold",
    ("hmdyn/statics/continuation.py",
     "if np.max(np.abs(d)) <= tol * max(1.0, np.max(np.abs(u)), abs(lam)) * 9:"):
        "a 10 % stricter stop (9e-13 instead of 1e-12 relative) on a quadratically converging "
        "Newton: at most one more iteration, to the same point",
    ("hmdyn/statics/diagram.py", "for p in (c.points[ -1], c.points[-1]):"):
        "a curve's first point lies at P_max only for a curve traced down from a seed, and "
        "that seed is in done, which the same loop checks first (a pitchfork's origin or the "
        "P = 0 start is below P_max)",
    ("hmdyn/statics/diagram.py",
     "n_steps=max(200, int( 41 * np.sqrt(abs(pmax)))))"):
        "the shooting polish of a profile's seeds with 2.5 % more RK4 steps (above P = 25): "
        "its roots move by the RK4 error (1e-8), and they only seed the collocation's Newton "
        "and are held to 2 scan spacings",
    ("hmdyn/dynamics/dense.py", "left = t[k] - t[k - 1] if k > 0 else -1.0"):
        "the first step has no left neighbour: a threshold of 0 or below accepts the first "
        "step to the right alike (a distance is >= 0)",
    # survivors of the rerun at the final tree (beam_model, newton, continuation, shooting)
    ("hmdyn/model/beam_model.py",
     "self, theta_guess, P: float, alpha: float, *, tol: float = 1e-12, maxiter: int = 49"):
        "one iteration fewer before a failure is reported: equilibrium() starts from a state "
        "at rest by its equilibrium (the rest detection, the study's guesses), where Newton "
        "converges quadratically in a few iterations; none needs the 50th",
    ("hmdyn/model/beam_model.py", "if  self.second_order:"):
        "the bound and the unbound forms give the same kinetic energy: with inertia the "
        "method itself is returned (the same kernel, same arguments); for the overdamped flow "
        "the bound kernel reads omega from y[n:], empty for a first-order state, and returns "
        "0.0 as kinetic_of_state does (test_model checks both forms)",
    ("hmdyn/model/beam_model.py",
     "return wn[order], (-lam.real / np.where(wn > -1, wn, 1.0))[order]"):
        "wn = |lambda| >= 0, so wn > -1 differs from wn > 0 only at an eigenvalue exactly 0.0 "
        "in floating point, which the damped linearisation at an equilibrium does not give",
    ("hmdyn/model/newton.py", "if H.shape[0] < _GEEV_SMALL or H.dtype == np.float64:"):
        "which call computes the eigenvalues: LAPACK's dgeev directly or numpy's eigvals, "
        "which calls the same dgeev (the Jacobians are float64); every reference file was "
        "compared unchanged to the last bit when the direct call went in",
    ("hmdyn/model/newton.py", "if H.shape[0] < _GEEV_SMALL and H.dtype != np.float64:"):
        "numpy's eigvals for every Jacobian instead of the direct dgeev: the same routine and "
        "eigenvalues (the direct call is a speed-up only)",
    ("hmdyn/model/newton.py", "if H.shape[0] <= _GEEV_SMALL and H.dtype == np.float64:"):
        "the direct dgeev also at exactly 75 unknowns instead of numpy's call of the same "
        "routine; no system of the statics has 75 unknowns (N = 76 is not a preset)",
    ("hmdyn/model/newton.py", "ev, _, _, _, info = dgeev(H, compute_vl=0, compute_vr= 1)"):
        "right eigenvectors computed and discarded: dgeev's eigenvalues do not depend on "
        "whether it also back-transforms the Schur vectors (the count and the minimum unchanged "
        "in the selection, the eigenvalues equal to round-off)",
    ("hmdyn/model/newton.py", "if info == -1:"):
        "dgeev's result never taken: numpy's eigvals recomputes the same eigenvalues with the "
        "same routine",
    ("hmdyn/model/newton.py", "_GEEV_SMALL = 76"):
        "as the <= above: only a system of exactly 75 unknowns changes call, and none has",
    ("hmdyn/model/newton.py",
     "step = float(np.abs(du).max()) / max( 2.0, float(np.abs(u).max()))"):
        "the Python Newton's relative step floored at 2 instead of 1 (a 2x looser stop at "
        "1e-12 where |u| < 2): Newton converges quadratically, so the next step would be about "
        "1e-24; the root moves at round-off",
    ("hmdyn/statics/continuation.py", "max_turn_deg: float = 9.0,"):
        "step control only: every point is a converged equilibrium and every critical point is "
        "located exactly (tests hold them to shooting and Eq. 26); a 9 instead of 8 deg turn "
        "limit samples the same branches at other points",
    ("hmdyn/statics/continuation.py",
     "grow = 1.5 if iters <= 3 and turn > 0.5 * max_turn_deg else (1.0 if iters <= 5 else 0.7)"):
        "step control only (which steps grow): the same converged points and exactly located "
        "critical points, sampled elsewhere along the branches",
    ("hmdyn/statics/continuation.py", "return lo if x < lo else hi if x >= hi else x"):
        "returns hi where x == hi: the same value",
}


#: the seven mutants issue 21 found that every relevant test file let through, written out
#: (file, text, mutated text, the default-suite tests that must now catch it)
NAMED = [
    ("the snap-crossing interpolant built with its rate negated", "hmdyn/dynamics/events.py",
     "x[i:i + 2] - level, v[i:i + 2])", "x[i:i + 2] - level, -v[i:i + 2])",
     ["tests/test_events.py"]),
    ("the settling tolerance loosened 10x", "hmdyn/dynamics/events.py",
     "SETTLE_TOL = 1e-3", "SETTLE_TOL = 1e-2", ["tests/test_dynamics.py", "-k", "settled"]),
    ("Physical.Ba_of_pstar with E instead of G", "hmdyn/model/scaling.py",
     "return pstar * self.G * MU0 / self.Br", "return pstar * self.E * MU0 / self.Br",
     ["tests/test_events.py"]),
    ("a branch's stable flag counting the neutral fold points as stable",
     "hmdyn/statics/branches.py", "return self.min_eig > NEUTRAL_TOL",
     "return self.min_eig > -NEUTRAL_TOL", ["tests/test_statics.py", "-k", "neutral"]),
    ("the sweep table's lag_tau with its sign flipped", "hmdyn/sweep/cell.py",
     '"lag_tau": s["tau"] - f["tau"]', '"lag_tau": f["tau"] - s["tau"]',
     ["tests/test_sweep.py", "-k", "own_measures"]),
    ("the sweep table's error_estimate holding another estimate", "hmdyn/sweep/cell.py",
     '"error_estimate": float(sim.error_estimate)',
     '"error_estimate": float(sim.estimates.get("smooth", np.nan))',
     ["tests/test_sweep.py", "-k", "own_measures"]),
    ("a mirrored branch's centerline y left un-negated", "hmdyn/statics/branches.py",
     "self.n_unstable, self.x, -self.y)", "self.n_unstable, self.x, self.y)",
     ["tests/test_statics.py", "-k", "mirrored"]),
]


def run_named(say=print) -> list[dict]:
    """Each of :data:`NAMED` applied alone in a scratch copy, against its tests."""
    out = []
    for what, path, old, new, tests in NAMED:
        scratch = Path(tempfile.mkdtemp(prefix="hmdyn-named-"))
        try:
            _copy_repo(scratch)
            f = scratch / path
            text = f.read_text()
            assert text.count(old) == 1, (path, old)
            f.write_text(text.replace(old, new))
            r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                                "no:cacheprovider", *tests], cwd=scratch, env=_env(scratch),
                               capture_output=True, text=True)
            caught = r.returncode != 0
            out.append({"mutant": what, "file": path, "selection": " ".join(tests),
                        "caught": caught})
            say(f"  {'caught' if caught else 'NOT CAUGHT'}: {what}")
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
    return out


def _sample(items, k: int, seed: int):
    """``k`` of the work items, the same ones on every run (sorted, then a seeded choice)."""
    items = sorted(items, key=lambda w: (w.mutations[0].operator_name,
                                         w.mutations[0].occurrence))
    return items if len(items) <= k else random.Random(seed).sample(items, k)


def _copy_repo(dst: Path):
    ignore = shutil.ignore_patterns(".git", "__pycache__", "*.pyc", "out", ".pytest_cache",
                                    ".hypothesis", "*.sqlite", "mutants")
    shutil.copytree(ROOT, dst, ignore=ignore, dirs_exist_ok=True)


def _env(scratch: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(scratch), OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    env.pop("PYTEST_ADDOPTS", None)
    return env


def _test_command(module: str) -> str:
    args = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
            "-p", "no:randomly", *MODULES[module]]
    return " ".join(f"'{a}'" if " " in a else a for a in args)


def _line(scratch: Path, spec) -> str:
    lines = (scratch / spec.module_path).read_text().splitlines()
    return lines[spec.start_pos[0] - 1].strip()


def run_module(module: str, per_module: int, seed: int, only=None, say=print) -> dict:
    """Mutants of ``module``: the sample's outcomes (``only``: (operator, occurrence) pairs to
    run instead of the sample)."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    scratch = Path(tempfile.mkdtemp(prefix="hmdyn-mutation-"))
    try:
        _copy_repo(scratch)
        env = _env(scratch)
        cmd = _test_command(module)
        t0 = time.perf_counter()
        base = subprocess.run(cmd, shell=True, cwd=scratch, env=env, capture_output=True,
                              text=True)
        base_s = time.perf_counter() - t0
        if base.returncode != 0:
            raise SystemExit(f"{module}: its tests fail unmutated:\n{base.stdout[-3000:]}")
        cfg = scratch / "cr.toml"
        cfg.write_text(
            "[cosmic-ray]\n"
            f"module-path = {json.dumps(module)}\n"
            f"timeout = {max(60.0, 4 * base_s):.0f}\n"
            "excluded-modules = []\n"
            f"test-command = {json.dumps(cmd)}\n"
            "[cosmic-ray.distributor]\nname = \"local\"\n")
        session = scratch / "session.sqlite"
        subprocess.run(["cosmic-ray", "init", str(cfg), str(session)], cwd=scratch, env=env,
                       check=True, capture_output=True)
        keep = [re.compile(p) for p in OPERATORS]
        with use_db(str(session), WorkDB.Mode.open) as db:
            items = list(db.work_items)
            kept = [w for w in items if any(p.match(w.mutations[0].operator_name) for p in keep)]
            if only is not None:
                chosen = [w for w in kept if (w.mutations[0].operator_name,
                                              w.mutations[0].occurrence) in only]
            else:
                chosen = _sample(kept, per_module, seed)
            chosen_ids = {w.job_id for w in chosen}
            skip = [w.job_id for w in items if w.job_id not in chosen_ids]
            db.set_multiple_results(skip, WorkResult(worker_outcome=WorkerOutcome.SKIPPED))
        say(f"{module}: {len(items)} mutants, {len(kept)} of the kept operators, running "
            f"{len(chosen)} (tests {base_s:.1f} s unmutated)")
        subprocess.run(["nice", "cosmic-ray", "exec", str(cfg), str(session)], cwd=scratch,
                       env=env, check=True, capture_output=True)
        out = []
        with use_db(str(session), WorkDB.Mode.open) as db:
            for item, result in db.completed_work_items:
                if item.job_id not in chosen_ids:
                    continue
                spec = item.mutations[0]
                # a timeout is reported as killed by cosmic-ray itself
                outcome = (str(result.test_outcome.value) if result.test_outcome
                           else str(result.worker_outcome.value))
                out.append({"module": module, "operator": spec.operator_name,
                            "occurrence": spec.occurrence, "line": spec.start_pos[0],
                            "code": _line(scratch, spec), "outcome": outcome,
                            "diff": (result.diff or "")[-1500:]})
        return {"module": module, "mutants": len(items), "kept": len(kept),
                "tests_s": base_s, "test_command": cmd.replace(sys.executable, "python"),
                "results": sorted(out, key=lambda r: (r["line"], r["operator"]))}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def classify(r: dict) -> str:
    """killed, equivalent (with its reason in EQUIVALENT), survived, or what kept the mutant
    from being tested (incompetent: the module does not import; no-test, exception)."""
    if r["outcome"] in ("killed", "abnormal"):
        return "killed"
    if r["outcome"] != "survived":
        return r["outcome"]
    return "equivalent" if (r["module"], _mutated(r)) in EQUIVALENT else "survived"


def _mutated(r: dict) -> str:
    """The mutated line of a mutant, from its diff."""
    plus = [ln[1:].strip() for ln in r["diff"].splitlines()
            if ln.startswith("+") and not ln.startswith("+++")]
    return plus[0] if plus else ""


def report(mods: dict, per_module: int, seed: int, named=None, notes=()) -> str:
    """The Markdown report of every module's sample."""
    lines = ["# Mutation testing (issue 21)", "",
             "`python benchmarks/bench_mutation.py` (cosmic-ray "
             f"{_version()}, a seeded sample of {per_module} mutants per module, seed {seed}, "
             "of the operators in `OPERATORS`; each mutant against the module's own test "
             "selection of the default suite). Killed: the selection fails or times out. "
             "Equivalent: the mutant cannot change a result (reason below). Incompetent: the "
             "mutated module does not import.", "",
             "Killed later: a survivor of the first run killed on its recheck (`--recheck`) by "
             "a test added after reading it.", "",
             "| module | mutants (kept operators) | run | killed first | killed later | "
             "equivalent | survived | caught of non-equivalent |",
             "|---|---|---|---|---|---|---|---|"]
    tot = {"run": 0, "first": 0, "later": 0, "equivalent": 0, "survived": 0}
    for m, d in sorted(mods.items()):
        c = [classify(r) for r in d["results"]]
        later = sum(1 for r, x in zip(d["results"], c, strict=True)
                    if x == "killed" and r.get("first_outcome") == "survived")
        k, e, s = c.count("killed"), c.count("equivalent"), c.count("survived")
        run = k + e + s
        for key, v in (("run", run), ("first", k - later), ("later", later),
                       ("equivalent", e), ("survived", s)):
            tot[key] += v
        frac = f"{100 * k / (k + s):.0f} %" if k + s else "-"
        lines.append(f"| `{m}` | {d['mutants']} ({d['kept']}) | {run} | {k - later} | {later} "
                     f"| {e} | {s} | {frac} |")
    killed = tot["first"] + tot["later"]
    ks = killed + tot["survived"]
    lines += [f"| all | | {tot['run']} | {tot['first']} | {tot['later']} | "
              f"{tot['equivalent']} | {tot['survived']} | {100 * killed / ks:.1f} % |"
              if ks else "", ""]
    if notes:
        lines += ["## State of this report", ""] + [f"- {n}" for n in notes] + [""]
    if named:
        lines += ["## The seven survivors of issue 21", "",
                  "Each written out in `NAMED`, applied alone, against the default-suite tests "
                  "named (`python benchmarks/bench_mutation.py --named`):", ""]
        lines += [f"- {'caught' if n['caught'] else 'NOT CAUGHT'}: {n['mutant']} "
                  f"(`{n['file']}`; `pytest {n['selection']}`)" for n in named]
        lines.append("")
    lines += ["## Survivors", ""]
    for m, d in sorted(mods.items()):
        for r in d["results"]:
            c = classify(r)
            if c in ("equivalent", "survived"):
                why = EQUIVALENT.get((r["module"], _mutated(r)), "NOT CAUGHT")
                lines.append(f"- `{m}:{r['line']}` {r['operator'].removeprefix('core/')} on "
                             f"`{r['code'][:90]}`: {why}")
    lines += ["", "## Test selections", ""]
    lines += [f"- `{m}`: `{d['test_command']}` ({d['tests_s']:.1f} s unmutated)"
              for m, d in sorted(mods.items())]
    return "\n".join(lines) + "\n"


def _version() -> str:
    from importlib.metadata import version

    return version("cosmic-ray")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-module", type=int, default=12)
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--modules", default="", help="comma-separated stems (default: all)")
    ap.add_argument("--recheck", action="store_true",
                    help="run only the survivors of the last report again")
    ap.add_argument("--named", action="store_true",
                    help="only the seven mutants issue 21 names (NAMED)")
    ap.add_argument("--report", action="store_true",
                    help="only write mutation.md again from mutation.json")
    args = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    jpath = OUT / "mutation.json"
    old = json.loads(jpath.read_text()) if jpath.exists() else {"modules": {}}
    mods = dict(old["modules"])
    named = old.get("named")
    if args.report:
        (OUT / "mutation.md").write_text(report(mods, old.get("per_module", args.per_module),
                                                old.get("seed", args.seed), named,
                                                old.get("notes", ())))
        return 0
    if args.named:
        named = run_named()
        jpath.write_text(json.dumps({**old, "named": named}, indent=1))
        (OUT / "mutation.md").write_text(report(mods, old.get("per_module", args.per_module),
                                                old.get("seed", args.seed), named,
                                                old.get("notes", ())))
        return 0 if all(n["caught"] for n in named) else 1
    wanted = [m for m in MODULES if not args.modules
              or Path(m).stem in args.modules.split(",")]
    for m in wanted:
        only = None
        if args.recheck:
            prev = mods.get(m, {}).get("results", [])
            only = {(r["operator"], r["occurrence"]) for r in prev
                    if classify(r) == "survived"}
            if not only:
                continue
        d = run_module(m, args.per_module, args.seed, only)
        if only is not None:  # merge the rerun into the module's earlier sample
            again = {(r["operator"], r["occurrence"]): {**r, "first_outcome": "survived"}
                     for r in d["results"]}
            d["results"] = [again.get((r["operator"], r["occurrence"]), r)
                            for r in mods[m]["results"]]
        mods[m] = d
        notes = old.get("notes", [])  # kept: --report and later runs print them again
        jpath.write_text(json.dumps({"per_module": args.per_module, "seed": args.seed,
                                     "modules": mods, "named": named, "notes": notes},
                                    indent=1))
        (OUT / "mutation.md").write_text(report(mods, args.per_module, args.seed, named,
                                                notes))
        c = [classify(r) for r in d["results"]]
        print(f"  {m}: {c.count('killed')} killed, {c.count('survived')} survived, "
              f"{c.count('equivalent')} equivalent", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
