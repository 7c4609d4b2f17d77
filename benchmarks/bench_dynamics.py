"""Speed and accuracy of the dynamic solvers on the flagship snap-through ramp.

The field program is read from scenarios/ramp_alpha.yaml: L/h = 20.5 (S = 5043), P* = 0.004;
start on B3 (theta_L = -2.51 rad) at alpha = 180 deg, hold 50 tau, rotate the field to 110 deg
over 500 tau, hold to tau = 750. The beam follows B3 to its fold near
alpha = 125 deg, snaps to B2 (theta_L > 0) and rings down. Every solver integrates the same
semi-discrete model (hmdyn.model.beam_model.BeamModel, default damping) with the same tolerances;
the error is the largest tip-angle difference on the output grid to a converged reference (N = 32,
rtol = 1e-9). Run ``python benchmarks/bench_dynamics.py`` (add ``--study`` for the BDF-order and
damping study behind the defaults).
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"  # before numpy: small dense solves are slower threaded
os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from hmdyn.dynamics.field import FieldProgram  # noqa: E402
from hmdyn.dynamics.integrate import IntegrationError, SolverOptions, integrate  # noqa: E402
from hmdyn.model.beam_model import DEFAULT_N, BeamModel  # noqa: E402
from hmdyn.model.physics import slenderness_to_S  # noqa: E402
from hmdyn.scenario import load  # noqa: E402

FLAGSHIP = load(Path(__file__).resolve().parent.parent / "scenarios" / "ramp_alpha.yaml")
S = FLAGSHIP.beam.S
assert S == slenderness_to_S(20.5)
PSTAR = FLAGSHIP.program()[0]["pstar"]
PROGRAM = FieldProgram(tuple((b["tau"], b["alpha_deg"], b["pstar"]) for b in FLAGSHIP.program()))
TAU_END = float(PROGRAM.breakpoints[-1])
EVERY = 0.25
DEFAULTS = SolverOptions()


def start_on_b3(model):
    """The B3 equilibrium of this discretization at alpha = 180 deg (Newton, Eq. 18b)."""
    z = model.grid.zeta[1:-1]
    return model.equilibrium(-2.5 * np.sin(0.5 * np.pi * z), model.beam.P(PSTAR), np.pi)


def hmdyn_run(model, options):
    return integrate(
        model, PROGRAM, start_on_b3(model), tau_end=TAU_END, every=EVERY, options=options
    )


def scipy_run(model, options):
    """solve_ivp(BDF) with the analytic Jacobian on the same first-order form, piece by piece."""
    theta = start_on_b3(model)
    y = model.pack(theta)
    atol = np.full(model.n_states, options.atol)
    atol[model.n :] = 100 * options.atol if options.atol_omega is None else options.atol_omega
    P = model.beam.P(PSTAR)
    t_out = np.arange(0.0, TAU_END + 0.5 * EVERY, EVERY)
    Y = np.empty((t_out.size, y.size))
    stats = dict(n_steps=0, n_rhs=0, n_jac=0)
    ends = [*PROGRAM.breakpoints[1:], TAU_END]
    t0 = 0.0
    tic = time.perf_counter()
    for k, t1 in enumerate(ends):
        t0_, _, a0, da, _, _ = PROGRAM.segment(k)

        def f(t, v, a0=a0, da=da, t0_=t0_):
            return model.rhs(v, P, a0 + da * (t - t0_))

        def jac(t, v, a0=a0, da=da, t0_=t0_):
            return model.rhs_jacobian(v, P, a0 + da * (t - t0_))

        sol = solve_ivp(
            f, (t0, t1), y, method="BDF", jac=jac, rtol=options.rtol, atol=atol, dense_output=True
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at tau ~ {sol.t[-1]:.3f}: {sol.message}")
        sel = (t_out >= t0) & (t_out <= t1)
        Y[sel] = sol.sol(t_out[sel]).T
        stats["n_steps"] += len(sol.sol.ts) - 1
        stats["n_rhs"] += sol.nfev
        stats["n_jac"] += sol.njev
        y, t0 = sol.y[:, -1], t1
    stats["wall_time"] = time.perf_counter() - tic
    theta_L = model.full(Y[:, : model.n])[:, -1]
    return theta_L, stats


def snap_time(tau, theta_L):
    """When theta_L first crosses zero upward (B3 -> B2)."""
    i = int(np.argmax(theta_L > 0))
    return tau[i - 1] - theta_L[i - 1] * (tau[i] - tau[i - 1]) / (theta_L[i] - theta_L[i - 1])


def row(name, stats, theta_L, ref, tau):
    err = np.abs(theta_L - ref)
    ts, tr = snap_time(tau, theta_L), snap_time(tau, ref)
    quiet = (tau < tr - 5) | (tau > tr + 30)  # away from the snap and its ringing
    print(
        f"{name:30s} {stats['wall_time']:8.3f} {stats['n_steps']:7d} {stats['n_rhs']:7d} "
        f"{stats['n_jac']:6d} {err.max():10.2e} {err[quiet].max():10.2e} {ts - tr:+10.2e}"
    )


def header():
    print(
        f"{'solver':30s} {'wall [s]':>8s} {'steps':>7s} {'RHS':>7s} {'Jac':>6s} "
        f"{'max|dthL|':>10s} {'off-snap':>10s} {'snap dt':>10s}"
    )


def stats_of(r):
    return dict(wall_time=r.wall_time, n_steps=r.n_steps, n_rhs=r.n_rhs, n_jac=r.n_jac)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", action="store_true", help="also run the BDF-order/damping study")
    args = ap.parse_args()

    print(__doc__.splitlines()[0])
    print(
        f"S = {S:.1f}, P* = {PSTAR}, program (tau, alpha_deg, P*) {list(PROGRAM.points)}; "
        f"N = {DEFAULT_N}, rtol = {DEFAULTS.rtol:g}, atol = {DEFAULTS.atol:g} "
        f"(omega: {100 * DEFAULTS.atol:g}); outputs every {EVERY} tau"
    )
    model = BeamModel.create(S, DEFAULT_N)
    wn, zr = model.damping_ratios(start_on_b3(model), model.beam.P(PSTAR), np.pi)
    print(
        f"damping c = {model.c_visc}, eta = {model.eta}: mode 1 on B3 at 180 deg has "
        f"omega = {wn[0]:.3f}, damping ratio {zr[0]:.3f}; smallest damping ratio {zr.min():.3f}"
    )

    tic = time.perf_counter()
    ref_model = BeamModel.create(S, 32)
    ref = hmdyn_run(
        ref_model, SolverOptions(rtol=1e-9, atol=1e-11, atol_omega=1e-7, max_order=5, max_step=0.5)
    )
    print(
        f"reference: CVODE, N = 32, rtol = 1e-9, BDF 5, max_step 0.5: {ref.n_steps} steps, "
        f"{time.perf_counter() - tic:.1f} s; snap (theta_L = 0) at tau = "
        f"{snap_time(ref.tau, ref.theta_L):.4f}"
    )
    print()
    header()
    for integ in ("cvode", "ida"):
        r = hmdyn_run(model, SolverOptions(integrator=integ))
        row(
            f"hmdyn {integ.upper()} (BDF <= {r.max_order})",
            stats_of(r),
            r.theta_L,
            ref.theta_L,
            ref.tau,
        )
    theta_L, st = scipy_run(model, DEFAULTS)
    row("scipy solve_ivp BDF, jac", st, theta_L, ref.theta_L, ref.tau)

    if args.study:
        study(ref)
        sweeps(ref)


def final_error(model, r):
    """How far the end state is from the B2 equilibrium at the final field, and its energy."""
    P, alpha = model.beam.P(PSTAR), np.deg2rad(float(r.alpha_deg[-1]))
    eq = model.equilibrium(r.theta[-1][1:-1], P, alpha)
    return abs(r.theta_L[-1] - model.full(eq)[-1]), r.kinetic[-1]


def study(ref):
    """CVODE with each BDF order cap, for three dampings (N = 16, rtol = 1e-6).

    A cap above what the damping allows shows up as many more steps, a failure, or a beam that
    never settles (a spurious, solver-made oscillation at the tolerance level).
    """
    print("\nBDF order cap x damping (CVODE, N = 16, rtol = 1e-6; step budget 2000 per output):")
    print(
        f"{'case':40s} {'zeta_min':>8s} {'wall [s]':>8s} {'steps':>7s} {'RHS':>7s} "
        f"{'max|dthL|':>10s} {'end |dthL|':>10s} {'end T':>9s}"
    )
    cases = [
        ("c = 0.3, eta = 0.01 (default)", {}, (2, 3, 4, 5)),
        ("c = 0.3, eta = 0 (viscous)", dict(eta=0.0), (2, 3, 5)),
        ("c = 0.05, eta = 0.01 (light)", dict(c_visc=0.05), (2, 3, 5)),
    ]
    for label, kw, orders in cases:
        m = BeamModel.create(S, DEFAULT_N, **kw)
        _, zr = m.damping_ratios(start_on_b3(m), m.beam.P(PSTAR), np.pi)
        for q in orders:
            name = f"{label}, BDF <= {q}"
            try:
                r = hmdyn_run(m, SolverOptions(max_order=q, max_num_steps=2000))
            except IntegrationError as exc:
                print(f"{name:40s} {zr.min():8.3f} FAILED at tau = {exc.tau:.2f}: {exc.reason}")
                continue
            err = f"{np.abs(r.theta_L - ref.theta_L).max():10.2e}" if not kw else f"{'-':>10s}"
            e_end, t_end = final_error(m, r)
            print(
                f"{name:40s} {zr.min():8.3f} {r.wall_time:8.3f} {r.n_steps:7d} {r.n_rhs:7d} "
                f"{err} {e_end:10.1e} {t_end:9.1e}"
            )


def sweeps(ref):
    """Tip-angle error of CVODE (default damping) against N and against rtol."""
    print("\nN sweep (CVODE, rtol = 1e-6): max |theta_L - reference|")
    for N in (12, 14, 16, 20, 24, 32):
        r = hmdyn_run(BeamModel.create(S, N), SolverOptions())
        print(f"  N = {N:3d}: {np.abs(r.theta_L - ref.theta_L).max():9.2e} rad, "
              f"{r.n_steps:6d} steps, {r.wall_time:6.3f} s")
    print("rtol sweep (CVODE, N = 16):")
    for rtol in (1e-5, 3e-6, 1e-6, 3e-7, 1e-7):
        r = hmdyn_run(BeamModel.create(S, DEFAULT_N), SolverOptions(rtol=rtol, atol=rtol / 100))
        print(f"  rtol = {rtol:7.0e}: {np.abs(r.theta_L - ref.theta_L).max():9.2e} rad, "
              f"{r.n_steps:6d} steps, {r.wall_time:6.3f} s")


if __name__ == "__main__":
    main()
