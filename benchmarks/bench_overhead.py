"""What a run costs besides its solve, measured in one run: the whole run against the solver's
own time and the share of each stage, for three scenes, and the time of ``hmdyn check``.

    python benchmarks/bench_overhead.py [--repeat 3] [--only main|strong|relax|check ...]

Scenes (each run once to load the compiled kernels, then ``--repeat`` times; the fastest
repetition is printed, the machine being shared):

- the main job: ``hmdyn.run`` of scenarios/ramp_alpha.yaml in memory, without the GIF and the
  error estimate (target: at most 2.5x the solver's wall time);
- the strong field: L/h = 100, P* raised from 0 to 0.1 over 30 tau at 90 deg and held to
  60 tau, N = 48, viscous damping 2, CVODE rtol 1e-7, with its error estimate (the default):
  target at most 3x the solve plus 10 s;
- a static relaxation at accuracy 1e-3: the straight beam under a field switched on at once
  (alpha 90 and 170 deg, P = 20, L/h = 20.5), overdamped flow, integrated over 30 tau
  (``hmdyn.dynamics.integrate.integrate``: the time integration of a dynamic relaxation, what
  MagnetoPyElastica does for a static scene); its fixed cost is everything but the solver's own
  time (target 5 ms); its final state against the static B2 by Newton; and ``hmdyn.run`` of
  the same scene as a scenario, whose events name the final state (B2: by continuation to
  P* = 0, :func:`hmdyn.statics.name_state`), its fixed cost the whole run less the solver.

Stages: ``setup`` (checks, model, program, tree, everything not below), ``initial`` (the
initial state), ``solve`` (the integration; its ``solver`` part is the integrator's own
wall time), ``events`` (snaps, labels, branches followed, settling, dense windows),
``estimate`` (the rerun at rtol / 10 and its comparison), ``write`` (the in-memory result).
The stages are timed by wrapping hmdyn's functions here; the ratios are of one repetition.
Beside the wall times, CPU times (``time.process_time``, the repetition with the least CPU; the
solver's over the span its wall time covers): on a shared machine the CPU ratios are the ones
other jobs' load inflates least.
MagnetoPyElastica is not installed here (it is not on PyPI): its times are the ones quoted in
issue 18 (hmdyn's 26 ms run was 96x faster at 90 deg and 288x at 170 deg: 2.5 s and 7.5 s).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402

import hmdyn  # noqa: E402
import hmdyn.dynamics.integrate as integ  # noqa: E402
from hmdyn.analyses import dynamic_run  # noqa: E402
from hmdyn.results import io  # noqa: E402
from hmdyn.scenario import loads  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

STRONG = """
analysis: dynamics
description: strong field (issue 18)
beam: {slenderness: 100}
field:
  program:
    - {tau: 0, alpha_deg: 90, pstar: 0}
    - {tau: 30, alpha_deg: 90, pstar: 0.1}
    - {tau: 60, alpha_deg: 90, pstar: 0.1}
initial: {imperfection: 0.0}
model: {inertia: full, damping: {viscous: 2.0}}
numerics: {integrator: cvode, N: 48, rtol: 1.0e-7}
output: {every: 0.1, gif: {enabled: false}}
"""

#: MagnetoPyElastica's times for the static scenes at accuracy 1e-3, from issue 18 (s)
MPE_QUOTED = {90.0: 0.026 * 96, 170.0: 0.026 * 288}


def relaxation(alpha_deg: float, P: float = 20.0, tau: float = 30.0):
    S = 12.0 * 20.5**2
    p = 3.0 * P / S
    return loads(f"""
analysis: dynamics
description: static relaxation at alpha {alpha_deg:g} deg, P = {P:g}
beam: {{slenderness: 20.5}}
field: {{program: [{{tau: 0, alpha_deg: {alpha_deg!r}, pstar: {p!r}}},
                  {{tau: {tau!r}, alpha_deg: {alpha_deg!r}, pstar: {p!r}}}]}}
initial: {{imperfection: 0.0}}
model: {{inertia: none, damping: {{viscous: 1.0}}}}
numerics: {{accuracy: 1.0e-3, error_estimate: false}}
output: {{every: 1.0, gif: {{enabled: false}}}}
""", f"relax{alpha_deg:g}.yaml")


class Stages:
    """Wall time per stage of one hmdyn.run, by wrapping the functions that make each stage."""

    WRAPPED = [(dynamic_run, "initial_state", "initial"), (integ, "integrate", "solve"),
               (dynamic_run, "identify_events", "events"), (dynamic_run, "dense_windows", "events"),
               (dynamic_run, "estimate", "estimate"), (io, "roundtrip", "write")]

    #: what the solver's own wall time (DynamicResult.wall_time) spans, timed in CPU too
    SOLVER_SPAN = [(integ, "_spectrum"), (integ, "_run_pieces")]

    def __init__(self):
        self.t: dict[str, float] = {}
        self.solver: list[float] = []
        self.solver_cpu: list[float] = []  # time.process_time over the same span
        self._cpu = 0.0
        self._orig = []
        for mod, name, stage in self.WRAPPED:
            f = getattr(mod, name)
            self._orig.append((mod, name, f))
            setattr(mod, name, self._timed(f, stage))
        for mod, name in self.SOLVER_SPAN:
            f = getattr(mod, name)
            self._orig.append((mod, name, f))
            setattr(mod, name, self._cpu_timed(f))

    def _cpu_timed(self, f):
        def wrapped(*a, **k):
            c0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                self._cpu += time.process_time() - c0
        return wrapped

    def _timed(self, f, stage):
        def wrapped(*a, **k):
            if stage == "solve" and self.solver:  # the second integration is the estimate's
                key = "estimate"
            else:
                key = stage
            t0, self._cpu = time.perf_counter(), 0.0
            out = f(*a, **k)
            self.t[key] = self.t.get(key, 0.0) + time.perf_counter() - t0
            if stage == "solve":
                self.solver.append(out.wall_time)
                self.solver_cpu.append(self._cpu)
            return out
        return wrapped

    def restore(self):
        for mod, name, f in self._orig:
            setattr(mod, name, f)


def timed_run(sc, repeat: int):
    """The fastest of ``repeat`` in-memory runs: ``(whole, stages, solver times, result,
    (whole CPU, solver CPU))``, CPU by ``time.process_time`` (the repetition with the least
    CPU: what other jobs' load inflates least)."""
    hmdyn.run(sc)  # compiled kernels loaded, caches warm
    best, cpu = None, None
    for _ in range(repeat):
        st = Stages()
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            r = hmdyn.run(sc)
            whole, c = time.perf_counter() - t0, time.process_time() - c0
        finally:
            st.restore()
        if best is None or whole < best[0]:
            best = (whole, dict(st.t), list(st.solver), r)
        if cpu is None or c < cpu[0]:
            cpu = (c, st.solver_cpu[0])
    return (*best, cpu)


def report(title, whole, stages, solver, cpu=None):
    t = dict(stages)
    t["setup"] = whole - sum(t.values())
    print(f"{title}: whole run {whole:.3f} s, solver {solver[0]:.3f} s: "
          f"{whole / solver[0]:.2f}x the solver's time")
    parts = [f"{k} {t[k]:.3f} s ({t[k] / whole * 100:.0f} %)"
             for k in ("setup", "initial", "solve", "events", "estimate", "write") if k in t]
    print("  " + ", ".join(parts) + (f"; solver inside solve {solver[0]:.3f} s" if solver else ""))
    if cpu is not None:
        print(f"  CPU (time.process_time): whole run {cpu[0]:.3f} s, solver {cpu[1]:.3f} s: "
              f"{cpu[0] / cpu[1]:.2f}x, {(cpu[0] - cpu[1]) * 1e3:.1f} ms besides the solver")


def main_job(repeat):
    sc = hmdyn.load("ramp_alpha").replace({"output.gif.enabled": False,
                                           "numerics.error_estimate": False})
    whole, stages, solver, r, cpu = timed_run(sc, repeat)
    report("main job (ramp_alpha, no GIF, no estimate)", whole, stages, solver, cpu)
    print(f"  steps {r.solver['n_steps']}, snap {r.snaps[0]['branch_from']} -> "
          f"{r.snaps[0]['branch_to']} at alpha = {r.snaps[0]['alpha_deg']:.5f} deg; target "
          f"<= 2.5x: {'met' if whole <= 2.5 * solver[0] else 'NOT met'} in wall time, "
          f"{'met' if cpu[0] <= 2.5 * cpu[1] else 'NOT met'} in CPU")


def strong(repeat):
    sc = loads(STRONG, "strong.yaml")
    whole, stages, solver, r, cpu = timed_run(sc, repeat)
    report("strong field (L/h 100, P* 0 -> 0.1 at 90 deg, N 48, with the estimate)", whole,
           stages, solver)
    lim = 3.0 * solver[0] + 10.0
    print(f"  solves {' + '.join(f'{s:.3f}' for s in solver)} s; target whole <= 3x solve + 10 s "
          f"= {lim:.1f} s: {'met' if whole <= lim else 'NOT met'}; settled on "
          f"{r['events/final'].get('@attrs', {}).get('branch', '?')}")


def static_relaxation(repeat):
    for a in (90.0, 170.0):
        sc = relaxation(a)
        model, prog, opts, N = dynamic_run.build(sc)
        P = model.beam.P(prog.pstar(0.0))
        th0 = np.zeros(N - 1)
        # the equilibrium it relaxes to, and how long it takes to come within 1e-3 of it
        r = _relax(model, prog, th0, opts, float(prog.breakpoints[-1]))
        eq = model.full(model.equilibrium(r.theta[-1][1:-1], P, np.radians(a)))
        err = np.max(np.abs(r.theta - eq), axis=1)
        tau_end = float(np.ceil(r.tau[np.argmax(err <= 1e-3)]))
        whole, r = min((_timed(_relax, model, prog, th0, opts, tau_end)
                        for _ in range(max(repeat, 5))), key=lambda x: x[0])
        fixed = whole - r.wall_time
        err = float(np.max(np.abs(r.theta[-1] - eq)))
        mpe = MPE_QUOTED[a]
        print(f"static relaxation, alpha {a:g} deg, P = 20 (accuracy 1e-3: N = {N}, rtol "
              f"{opts.rtol:g}; {tau_end:g} tau to within 1e-3 of the equilibrium, "
              f"{r.n_steps} steps): integrate {whole * 1e3:.1f} ms, solver "
              f"{r.wall_time * 1e3:.1f} ms, fixed cost {fixed * 1e3:.1f} ms (target <= 5 ms: "
              f"{'met' if fixed <= 5e-3 else 'NOT met'}); final state vs the static equilibrium "
              f"{err:.1e} rad; MagnetoPyElastica (issue 18's time) {mpe:.1f} s: "
              f"{mpe / whole:.0f}x")
        w, stages, solver, _, cpu = timed_run(sc, max(repeat, 5))
        report("  hmdyn.run of that scene over 30 tau (its events name the final state B2 "
               "without a diagram: continuation to P* = 0)", w, stages, solver, cpu)
        print(f"  its fixed cost: {(w - solver[0]) * 1e3:.1f} ms wall, "
              f"{(cpu[0] - cpu[1]) * 1e3:.1f} ms CPU (target <= 5 ms: "
              f"{'met' if w - solver[0] <= 5e-3 else 'NOT met'} in wall time, "
              f"{'met' if cpu[0] - cpu[1] <= 5e-3 else 'NOT met'} in CPU); MagnetoPyElastica "
              f"(issue 18's time) against the whole run: {mpe / w:.0f}x")


def _relax(model, prog, th0, opts, tau_end):
    return integ.integrate(model, prog, th0, tau_end=tau_end, every=1.0, options=opts)


def _timed(f, *args):
    t0 = time.perf_counter()
    r = f(*args)
    return time.perf_counter() - t0, r


def check_time(repeat):
    cmd = [sys.executable, "-m", "hmdyn", "check", str(ROOT / "scenarios" / "ramp_alpha.yaml")]
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    code = ("import sys, time; t = time.perf_counter(); from hmdyn.cli import main; "
            f"main(['check', {str(ROOT / 'scenarios' / 'ramp_alpha.yaml')!r}]); "
            "print(time.perf_counter() - t)")
    inside = min(float(subprocess.run([sys.executable, "-c", code], check=True,
                                      capture_output=True, text=True).stdout.split()[-1])
                 for _ in range(repeat))
    print(f"hmdyn check scenarios/ramp_alpha.yaml: {min(times):.2f} s wall (a fresh "
          f"interpreter), {inside:.2f} s of it in hmdyn (imports and the check)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", choices=("main", "strong", "relax", "check"), action="append",
                    help="run only these scenes (repeatable; default all)")
    args = ap.parse_args()
    only = set(args.only or ("main", "strong", "relax", "check"))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{os.cpu_count()} cores, load average {load:.2f} at the start")
    if "main" in only:
        main_job(args.repeat)
    if "strong" in only:
        strong(max(1, args.repeat // 3))
    if "relax" in only:
        static_relaxation(args.repeat)
    if "check" in only:
        check_time(args.repeat)
    if hasattr(os, "getloadavg"):
        print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
