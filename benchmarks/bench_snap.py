"""What the snap costs and what the ring-down tolerance schedule buys, on the main job.

For CVODE and IDA on the flagship (scenarios/ramp_alpha.yaml) at N = 16, rtol = 1e-8 and 1e-7
and the rtol that ``numerics: {accuracy: 1e-6}`` picks for each (hmdyn.dynamics.accuracy; atol =
rtol / 100 as in the study), with and without the ring-down schedule
(hmdyn.dynamics.integrate.SolverOptions.relax), measured in one run against a tight reference
computed here (N = 40, rtol = 1e-12, BDF 5: the study's reference). The issue's target: at most 3000
steps at an accuracy of at most 1e-6, the onset moved by less than 1e-4 deg by the schedule,
the final state on the static B2 to 1e-8:

- internal steps, in all and through the snap and its ring-down (tau 440..470), and the tau of
  holds at rest (hmdyn.dynamics.rest: not integrated);
- the accuracy of hmdyn.analyses.workprecision.errors (max of the tip-angle error away from the snap
  window, the snap angle in rad of alpha, the final state) and its parts;
- the snap onset (hmdyn.analyses.dynamic_run.locate_snaps) in deg of alpha, against the reference's
  and against the same integrator without the schedule;
- the final state against the static equilibrium (Newton at the final field).

Run ``python benchmarks/bench_snap.py`` (about 30 s on one core; step counts depend on the
BLAS kernel, e.g. OPENBLAS_CORETYPE=Haswell against the AVX-512 default).
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"  # before numpy: small dense solves are slower threaded
os.environ["OPENBLAS_NUM_THREADS"] = "1"

from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from hmdyn import statics  # noqa: E402
from hmdyn.analyses import dynamic_run as dynamics  # noqa: E402
from hmdyn.analyses import workprecision as wp  # noqa: E402
from hmdyn.dynamics import accuracy  # noqa: E402
from hmdyn.model.beam_model import BeamModel  # noqa: E402
from hmdyn.model.cheb import BeamGrid  # noqa: E402
from hmdyn.model.physics import pstar_to_P  # noqa: E402
from hmdyn.scenario import load  # noqa: E402

SC = load(Path(__file__).resolve().parent.parent / "scenarios" / "ramp_alpha.yaml")
N, RTOLS, EVERY = 16, (1e-8, 1e-7), 0.1


def final_error(sc, res) -> float:
    """Largest nodal difference of the final state to the static equilibrium there."""
    grid = BeamGrid(res.N)
    a, p = float(res.alpha_deg[-1]), float(res.pstar[-1])
    sys_ = statics.Collocation(sc.beam, grid, alpha=np.radians(a), param="P")
    u = statics.newton(sys_, res.theta[-1][1:-1], pstar_to_P(p, sc.beam.S))
    return float(np.max(np.abs(res.theta[-1] - grid.full(u))))


def main():
    prog = dynamics.field_program(SC)
    starts = wp.Starts(SC)
    cfg0 = wp.Config("cvode", N, RTOLS[0])
    wp.run_cell(SC, starts, replace(cfg0, rtol=1e-3), EVERY)  # load the compiled kernels
    ref = wp.reference_run(SC, starts, wp.Config("cvode", 40, 1e-12), 40, 1e-12, 5, EVERY)
    snaps = wp.reference_snaps(ref)
    ref_model = BeamModel(SC.beam, BeamGrid(40))
    a_ref = dynamics.locate_snaps(ref_model, prog, ref)[0]["alpha_deg"]
    model = BeamModel(SC.beam, BeamGrid(N))
    print(f"reference N = 40, rtol = 1e-12: {ref.n_steps} steps, snap onset {a_ref:.7f} deg")
    print("| integrator | rtol | relax | steps | steps 440..470 | tau at rest | wall [s] | "
          "accuracy | away from the snap | snap angle [rad] | final | onset [deg] | onset - "
          "reference [deg] | onset change by the schedule [deg] | final vs static [rad] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    # rtol 1e-8 and 1e-7, and the rtol numerics: {accuracy: 1e-6} picks for each integrator
    cells = sorted({(i, r) for r in RTOLS for i in ("cvode", "ida")}
                   | {(i, accuracy.choose(1e-6, i)[1]) for i in ("cvode", "ida")},
                   key=lambda c: (-c[1], c[0]))
    for integ, rtol in cells:
        a_plain = None
        for relax in (1.0, wp.RELAX):
            cfg = wp.Config(integ, N, rtol, relax=relax)
            res = min((wp.run_cell(SC, starts, cfg, EVERY) for _ in range(3)),
                      key=lambda r: r.wall_time)
            e = wp.errors(res, ref, prog, snaps)
            ts = res.steps.tau
            a_on = dynamics.locate_snaps(model, prog, res)[0]["alpha_deg"]
            a_plain = a_on if a_plain is None else a_plain
            print(f"| {integ.upper()} | {rtol:g} | {relax:g} | {res.n_steps} | "
                  f"{int(np.sum((ts > 440) & (ts <= 470)))} | {res.rest_tau:.1f} | "
                  f"{res.wall_time:.3f} | "
                  f"{e['accuracy']:.1e} | {e['err_smooth']:.1e} | {e['err_snap_alpha']:.1e} | "
                  f"{e['err_final']:.1e} | {a_on:.7f} | {a_on - a_ref:.1e} | "
                  f"{a_on - a_plain:.1e} | {final_error(SC, res):.1e} |")


if __name__ == "__main__":
    main()
