"""Performance floor of issue 5: the flagship ramp at 1e-3 and 1e-6 accuracy, on one core.

For each target, the settings ``numerics: {accuracy: X}`` chooses (hmdyn.dynamics.accuracy, from the
committed study benchmarks/results/workprecision.json) are run on scenarios/ramp_alpha.yaml, best of
three; the accuracy actually reached (max of the tip-angle error away from the snap, the snap angle
in rad, the final state; hmdyn.analyses.workprecision.errors) is measured against a converged
reference (N = 40, rtol = 1e-12, BDF 5) computed in the same run. Prints the wall time, the floor
and their ratio. Run ``python benchmarks/bench_floor.py``.
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"  # before numpy: small dense solves are slower threaded
os.environ["OPENBLAS_NUM_THREADS"] = "1"

from pathlib import Path  # noqa: E402

from hmdyn.analyses import workprecision as wp  # noqa: E402
from hmdyn.dynamics import accuracy  # noqa: E402
from hmdyn.scenario import load  # noqa: E402

FLOORS = {1e-3: 0.15, 1e-6: 0.5}  # target accuracy (rad) -> wall-time floor (s)


def main():
    sc = load(Path(__file__).resolve().parent.parent / "scenarios" / "ramp_alpha.yaml")
    prog = wp.scene(sc)[0]
    starts = wp.Starts(sc)  # the initial states exactly as hmdyn run builds them
    full = wp.Config("cvode", 40, 1e-12)
    ref = wp.reference_run(sc, starts, full, 40, 1e-12, 5, 0.1)
    snaps = wp.reference_snaps(ref)
    print(__doc__.splitlines()[0])
    print(f"reference: CVODE, N = 40, rtol = 1e-12, BDF 5: {ref.n_steps} steps\n")
    print(f"{'target':>7s} {'integrator':>10s} {'N':>3s} {'rtol':>7s} {'relax':>5s} "
          f"{'wall [s]':>8s} "
          f"{'floor [s]':>9s} {'ratio':>6s} {'reached':>8s} {'steps':>6s}")
    for target, floor in FLOORS.items():
        for integ in ("cvode", "ida"):
            N, rtol, atol = accuracy.choose(target, integ)
            # its options: atol = rtol / 100 and the ring-down schedule, as chosen
            cfg = wp.Config(integ, N, rtol, relax=accuracy.relax_for(target, integ))
            assert cfg.options().atol == atol
            runs = [wp.run_cell(sc, starts, cfg, 0.1) for _ in range(3)]
            best = min(runs, key=lambda r: r.wall_time)
            reached = wp.errors(best, ref, prog, snaps)["accuracy"]
            print(f"{target:7.0e} {integ:>10s} {N:3d} {rtol:7.2g} {cfg.relax:5g} "
                  f"{best.wall_time:8.3f} "
                  f"{floor:9.2f} {best.wall_time / floor:6.2f} {reached:8.1e} "
                  f"{best.n_steps:6d}")


if __name__ == "__main__":
    main()
