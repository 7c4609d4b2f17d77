"""Statics benchmark: the issue's targets, measured in one run, with ratios.

    python benchmarks/bench_statics.py

Targets: the full branch diagram at alpha = 170 deg, L/h = 20.5, P* in [0, 0.02] (all five
branches with stability) under 2 s; the Fig. 8 first-fold locus at 31 angles under 10 s. As a
yardstick, the same B3 points solved by the paper's method (RK4 shooting + Newton, one solve per
point from the previous point) are timed in the same run.
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402

from hmdyn import statics  # noqa: E402
from hmdyn.model.physics import Beam, slenderness_to_S  # noqa: E402
from hmdyn.statics import shooting  # noqa: E402


def best_of(fn, k=3):
    ts, out = [], None
    for _ in range(k):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), out


def main():
    beam = Beam(slenderness_to_S(20.5))
    statics.branch_diagram(beam, 170.0, 0.02)  # warm caches and imports
    t_diag, d = best_of(lambda: statics.branch_diagram(beam, 170.0, 0.02))
    n_pts = sum(len(b.P) for b in d.branches.values())
    t_loc, loc = best_of(lambda: statics.fold_locus(beam, np.linspace(180, 30, 31)))

    b3 = d.branches["B3"]
    a = np.radians(170.0)
    t0 = time.perf_counter()
    s = float(statics.BeamGrid(d.N).D[0] @ b3.theta[1])
    for P in b3.P[1:]:
        s = shooting.solve(P, a, beam, s)
    t_shoot = time.perf_counter() - t0
    t_coll, _ = best_of(lambda: [statics.newton(statics.Collocation(beam, statics.BeamGrid(d.N),
                                                                    alpha=a), th[1:-1], P)
                                 for th, P in zip(b3.theta[1:], b3.P[1:], strict=True)])

    print(f"{'measurement':58s} {'time [s]':>9s} {'target':>8s} {'ratio':>7s}")
    print(f"{'branch diagram, alpha=170, L/h=20.5, P* in [0,0.02]':58s} {t_diag:9.3f} "
          f"{2.0:8.1f} {t_diag / 2.0:7.3f}")
    what = (f"  ({len(d.branches)} branches, {n_pts} points, {len(d.critical)} critical "
            "points, stability at every point)")
    print(what)
    print(f"{'Fig. 8 first-fold locus, 31 angles 180..30 deg':58s} {t_loc:9.3f} {10.0:8.1f} "
          f"{t_loc / 10.0:7.3f}")
    print(f"{'B3 points by the paper shooting (RK4 + Newton), per point':58s} "
          f"{t_shoot / (len(b3.P) - 1):9.5f}")
    print(f"{'B3 points by Chebyshev collocation Newton, per point':58s} "
          f"{t_coll / (len(b3.P) - 1):9.5f}")
    print(f"{'  collocation speed-up over shooting':58s} {t_shoot / t_coll:9.1f}x")
    print(f"located: {[f'{c.kind} {c.pstar:.8f}' for c in d.critical]}; "
          f"locus reached {len(loc)}/31 angles")


if __name__ == "__main__":
    main()
