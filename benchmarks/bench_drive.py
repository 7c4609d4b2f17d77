"""What an analytic drive saves: ``field.oscillation`` against the same sine written as
breakpoints, 50 a period (every breakpoint a solver restart), at the same accuracy setting.

The scene: B2 at alpha = 120 deg, P* = 0.004 (L/h = 20.5, default damping), the field angle
oscillated by 0.5 deg for 40 periods, at half, once and twice B2's first natural frequency
there (w1 = 6.1741 per tau). For the defaults (N = 16, rtol 1e-6, atol 1e-8) and for
``numerics: {accuracy: 1e-6}`` (N = 16, rtol 4.7e-8), measured in one run:

- the solver's steps of each, and their ratio (the issue's target: at most one half);
- each run's error in the steady amplitude of theta_L over the last 4 periods: the analytic
  drive against itself at rtol 1e-10; the breakpoints against the same reference times
  (sin(x)/x)^2, x = pi / 50, the fundamental of the polyline through 50 samples of a sine a
  period (tests/test_drive.py holds that relation to 3e-5 at tight tolerances), so both are
  measured against what each drive should give;
- at matched accuracy: the analytic drive at the loosest of rtol 1e-7, 1e-8, 1e-9 that is at
  least as accurate as the breakpoints at the defaults (which over-resolve the drive: every
  restart starts again with small steps), and its steps;
- the steps a period of the analytic drive at rtol 1e-3, 1e-6 and 4.7e-8 (the floor of the
  pre-flight's step budget, hmdyn.scenario.preflight.DRIVE_STEPS_MIN, stays below them).

Run ``python benchmarks/bench_drive.py`` (about 4 minutes on one core; the breakpoint runs
dominate). Step counts depend on the BLAS kernel (OPENBLAS_CORETYPE=Haswell against the AVX-512
default); the ratios hardly.
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"  # before numpy: small dense solves are slower threaded
os.environ["OPENBLAS_NUM_THREADS"] = "1"

import time  # noqa: E402

import numpy as np  # noqa: E402

from hmdyn.analyses import dynamic_run  # noqa: E402
from hmdyn.dynamics.integrate import integrate  # noqa: E402
from hmdyn.dynamics.response import periodic_response  # noqa: E402
from hmdyn.scenario import loads  # noqa: E402

W1, A, PERIODS, PER_PERIOD = 6.174133, 0.5, 40, 50
HEAD = "analysis: dynamics\nbeam: {slenderness: 20.5}\ninitial: {branch: B2}\n"


def scene(f: float, numerics: str, breakpoints: bool):
    T = 1.0 / f
    end = PERIODS * T
    if breakpoints:
        t = np.arange(PERIODS * PER_PERIOD + 1) * (T / PER_PERIOD)
        t[-1] = end
        pts = "\n".join(f"    - {{tau: {float(x)!r}, alpha_deg: "
                        f"{float(120 + A * np.sin(2 * np.pi * f * x))!r}, pstar: 0.004}}"
                        for x in t)
        field = f"field:\n  program:\n{pts}\n"
    else:
        field = (f"field:\n  program:\n    - {{tau: 0, alpha_deg: 120, pstar: 0.004}}\n"
                 f"    - {{tau: {end!r}, alpha_deg: 120, pstar: 0.004}}\n"
                 f"  oscillation: {{alpha_deg: {A}, frequency: {f!r}}}\n")
    return loads(HEAD + field + f"numerics: {{{numerics}, error_estimate: false}}\n"
                 f"output: {{every: {T / 16!r}}}\n")


def run(sc, drive):
    """``(steps, seconds, steady amplitude)`` of the scene's integration (its events are not
    the point here); the amplitude measured at the phases of ``drive``'s oscillation."""
    model, prog, opts, N = dynamic_run.build(sc)
    th, om, _ = dynamic_run.initial_state(sc, N, prog)
    t0 = time.perf_counter()
    r = integrate(model, prog, th[1:-1], omega0=om[1:-1], tau_end=prog.end,
                  every=sc.output.every, options=opts)
    wall = time.perf_counter() - t0
    return r.n_steps, wall, periodic_response(model, dynamic_run.field_program(drive), r)


def main():
    x = np.pi / PER_PERIOD
    sinc2 = (np.sin(x) / x) ** 2
    settings = {"defaults (rtol 1e-6)": "N: 16", "accuracy 1e-6 (rtol 4.7e-8)":
                "accuracy: 1.0e-6"}
    run(scene(1.0, "N: 8", False), scene(1.0, "N: 8", False))  # load the compiled kernels
    print(f"{'f / f1':>6} {'setting':>28} {'analytic':>9} {'breakpts':>9} {'ratio':>6} "
          f"{'err analytic':>12} {'err breakpts':>12} {'s analytic':>10} {'s breakpts':>10}")
    for ratio in (0.5, 1.0, 2.0):
        f = ratio * W1 / (2 * np.pi)
        ref = run(scene(f, "N: 16, rtol: 1.0e-10, atol: 1.0e-12", False),
                  scene(f, "N: 16", False))[2]["amplitude"]
        for name, num in settings.items():
            osc = scene(f, num, False)
            na, ta, ra = run(osc, osc)
            nb, tb, rb = run(scene(f, num, True), osc)
            ea = abs(ra["amplitude"] / ref - 1)
            eb = abs(rb["amplitude"] / (sinc2 * ref) - 1)
            print(f"{ratio:6.1f} {name:>28} {na:9d} {nb:9d} {na / nb:6.3f} {ea:12.1e} "
                  f"{eb:12.1e} {ta:10.2f} {tb:10.2f}", flush=True)
    print("\nat matched accuracy: the analytic drive at the loosest rtol (1e-7, 1e-8, 1e-9) whose "
          "amplitude error is at most the breakpoints' at the defaults:")
    for ratio in (0.5, 1.0, 2.0):
        f = ratio * W1 / (2 * np.pi)
        ref = run(scene(f, "N: 16, rtol: 1.0e-10, atol: 1.0e-12", False),
                  scene(f, "N: 16", False))[2]["amplitude"]
        osc = scene(f, "N: 16", False)
        nb, _, rb = run(scene(f, "N: 16", True), osc)
        eb = abs(rb["amplitude"] / (sinc2 * ref) - 1)
        for rtol in (1e-7, 1e-8, 1e-9):
            sc = scene(f, f"N: 16, rtol: {rtol!r}, atol: {rtol / 100!r}", False)
            na, _, ra = run(sc, sc)
            ea = abs(ra["amplitude"] / ref - 1)
            if ea <= eb:
                break
        print(f"  f / f1 = {ratio:.1f}: breakpoints {nb} steps ({eb:.1e}); analytic at rtol "
              f"{rtol:g}: {na} steps ({ea:.1e}{'' if ea <= eb else ', not matched'}), ratio "
              f"{na / nb:.3f}", flush=True)
    print("\nsteps a period of the analytic drive (40 periods):")
    for ratio in (0.5, 1.0, 2.0):
        f = ratio * W1 / (2 * np.pi)
        per = []
        for num in ("N: 16, rtol: 1.0e-3, atol: 1.0e-5", "N: 16", "accuracy: 1.0e-6"):
            sc = scene(f, num, False)
            per.append(run(sc, sc)[0] / PERIODS)
        print(f"  f / f1 = {ratio:.1f}: rtol 1e-3 {per[0]:.1f}, 1e-6 {per[1]:.1f}, "
              f"4.7e-8 {per[2]:.1f}")


if __name__ == "__main__":
    main()
