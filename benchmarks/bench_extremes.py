"""The measured values behind the validated-envelope table (docs/validation.md) and the
kernel speed.

The tests (tests/test_extremes.py, tests/test_accuracy.py) assert bounds; this prints the
numbers they bound, from the same scenes (written out here: benchmarks import no test code).
Run ``python benchmarks/bench_extremes.py`` (about a minute).
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"  # before numpy: small dense solves are slower threaded
os.environ["OPENBLAS_NUM_THREADS"] = "1"

import time  # noqa: E402
import timeit  # noqa: E402

import numpy as np  # noqa: E402

from hmdyn import statics  # noqa: E402
from hmdyn.analyses import dynamic_run as dynamics  # noqa: E402
from hmdyn.dynamics.field import FieldProgram  # noqa: E402
from hmdyn.dynamics.integrate import IntegrationError, SolverOptions, integrate  # noqa: E402
from hmdyn.model.beam_model import BeamModel  # noqa: E402
from hmdyn.model.physics import Beam, slenderness_to_S  # noqa: E402
from hmdyn.scenario import loads  # noqa: E402

S = slenderness_to_S(20.5)
UNDAMPED = "model: {damping: {viscous: 0.0, kelvin_voigt: 0.0}}"
B3_180 = "{branch: B3, alpha_deg: 180, pstar: 0.002}"


def nosnap(numerics):
    """B2 under a turning field without a snap (tests/test_accuracy.py's scene)."""
    return loads(f"""
analysis: dynamics
beam: {{slenderness: 20.5}}
field:
  program:
    - {{tau: 0, alpha_deg: 90, pstar: 0.004}}
    - {{tau: 40, alpha_deg: 150, pstar: 0.004}}
    - {{tau: 70, alpha_deg: 100, pstar: 0.004}}
initial: {{branch: B2}}
numerics: {{{numerics}}}
output: {{every: 0.25}}
""", "nosnap.yaml")


def run_program(program, N=12, rtol=1e-6, initial="{imperfection: 0.01}", model="", every=0.5):
    """A dynamic run of ``program`` ((tau, alpha_deg, pstar) points; tests/test_extremes.py's
    scenes)."""
    pts = ", ".join(f"{{tau: {t}, alpha_deg: {a}, pstar: {p}}}" for t, a, p in program)
    return dynamics.simulate(loads(f"""
analysis: dynamics
beam: {{slenderness: 20.5}}
field: {{program: [{pts}]}}
initial: {initial}
{model}
numerics: {{N: {N}, rtol: {rtol}, atol: {rtol / 100}, error_estimate: false}}
output: {{every: {every}}}
""", "x.yaml"))


def kernel_speed():
    m = BeamModel.create(S, 16)
    rng = np.random.default_rng(0)
    y = 0.3 * rng.standard_normal(m.n_states)
    th, om = m.split(y)
    m.rhs(y, 6.7, 2.0)  # load the compiled kernel
    t_k = min(timeit.repeat(lambda: m.rhs(y, 6.7, 2.0), number=2000, repeat=5)) / 2000
    t_np = min(timeit.repeat(lambda: np.linalg.solve(m.mass(th), m.force(th, om, 6.7, 2.0)),
                             number=2000, repeat=5)) / 2000
    print(f"rhs per call, N = 16: compiled kernel {t_k * 1e6:.1f} us; its numpy definition "
          f"(mass, force, solve) {t_np * 1e6:.1f} us")


def main():
    print(__doc__.splitlines()[0])
    kernel_speed()

    s = run_program([(0, 170, 0.002), (2, 170, 0.002)], N=8, initial=B3_180, model=UNDAMPED,
                    every=0.05)
    E = s.result.kinetic + s.result.potential
    print(f"undamped, N = 8, 2 tau: energy drift {np.abs(E - E[0]).max() / abs(E[0]):.1e}")

    tic = time.perf_counter()
    try:
        run_program([(0, 170, 0.002), (2000, 170, 0.002)], N=32, initial=B3_180, model=UNDAMPED,
                    every=5.0)
        print("undamped, N = 32, 2000 tau: NOT refused")
    except IntegrationError as exc:
        print(f"undamped, N = 32, 2000 tau: refused at tau = {exc.tau:.2f} "
              f"({100 * exc.tau / 2000:.2f} % of the run, {time.perf_counter() - tic:.1f} s)")

    tic = time.perf_counter()
    s = run_program([(0, 180, 0.004), (1e5, 110, 0.004), (1e5 + 50, 110, 0.004)],
                    initial="{branch: B3}", every=2.0)
    lag = s.tracks["B3"].fold["alpha_deg"] - s.snaps[0]["alpha_deg"]
    print(f"1e5-tau ramp: snap {lag:.3f} deg past the fold, {s.result.n_steps} steps, "
          f"{time.perf_counter() - tic:.1f} s")

    m = BeamModel.create(S, 16, c_visc=0.3, eta=0.0)
    P = m.beam.P(0.004)
    th = m.equilibrium(-2.5 * np.sin(0.5 * np.pi * m.grid.zeta[1:-1]), P, np.pi)
    prog = FieldProgram(((0, 150, 0.004), (40, 150, 0.004)))
    auto = integrate(m, prog, th, tau_end=40, every=0.5)
    bdf5 = integrate(m, prog, th, tau_end=40, every=0.5, options=SolverOptions(max_order=5))
    print(f"viscous damping only: automatic BDF <= {auto.max_order} {auto.n_steps} steps, "
          f"BDF 5 {bdf5.n_steps} steps")

    beam = Beam(S)
    d = [statics.branch_diagram(beam, 10.0, 0.1, N=N) for N in (statics.auto_N(beam.P(0.1)), 64)]
    diff = max(abs(d[0].branches[b].theta_L[-1] - d[1].branches[b].theta_L[-1])
               for b in d[0].labels())
    print(f"alpha = 10 deg, P* = 0.1: branches {d[0].labels()}, N = {d[0].N} vs 64 tip angles "
          f"differ by {diff:.1e}")

    a = 180.0 - np.degrees(1e-8)
    for pmax in (0.004, 0.00315):
        try:
            lab = statics.branch_diagram(beam, a, pmax).labels()
            print(f"1e-8 rad from 180 deg, P* <= {pmax}: traced {lab}")
        except statics.ContinuationError:
            print(f"1e-8 rad from 180 deg, P* <= {pmax}: refused")

    ref = dynamics.simulate(nosnap("N: 32, rtol: 1.0e-11, atol: 1.0e-13, error_estimate: false"))
    for target in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        sim = dynamics.simulate(nosnap(f"accuracy: {target}"))
        true = np.max(np.abs(sim.result.theta_L - ref.result.theta_L))
        est = sim.estimates["accuracy"]
        print(f"no-snap scene, accuracy {target:.0e}: true error {true:.2e}, estimate "
              f"{est:.2e} ({est / true:.2f} of it)")


if __name__ == "__main__":
    main()
