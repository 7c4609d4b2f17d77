"""Work-precision study: what each numerical choice costs and what it buys (``hmdyn bench``).

One scene, the flagship snap (a dynamic scenario whose tip angle changes sign at the snap, as
B3 -> B2 does), integrated over a grid of Chebyshev degrees N, tolerances, integrators, model
levels and damping forms; every run is compared with a converged reference of the same model.
The errors, all of the tip angle theta_L in radians:

``err_pre``
    max over the history before the snap window (the slow ramp along B3);
``err_snap_alpha``
    field angle at the snap, in rad of alpha: the difference of the angles at which theta_L
    crosses halfway between its levels before and after the snap, inside the reference's snap
    window (cubic Hermite interpolant of theta_L and its rate between outputs); the same
    measure as the ``snap`` part of a run's own estimate (:func:`hmdyn.dynamics.events.snap_error`);
``err_final``
    the final state;
``err_smooth``
    max over the history outside the snap window (before the snap, and after its ring-down);
``err_window``
    max inside the snap window (:func:`hmdyn.dynamics.events.snap_windows` of the reference: from
    10 tau before the snap to where its kinetic energy has decayed to 1e-12 of its peak). The
    beam crosses ~3 rad in a few tau there, so this pointwise error is the timing error times
    the tip speed: 10-1000x the others at the same settings, and measured well by
    ``err_snap_alpha``.

``accuracy = max(err_smooth, err_snap_alpha, err_final)`` is what ``numerics.accuracy`` of a
scenario targets (hmdyn.dynamics.accuracy), and what a run's own a-posteriori estimate reports as
its ``accuracy`` part (:func:`hmdyn.analyses.dynamic_run.simulate`). Timings are the integrator's
wall time in this process (the compiled kernels warmed up first; on the full grid the best of three
runs taken in rounds over all cells), one core (OMP_NUM_THREADS=1 is set by the CLI before numpy
loads). A static part measures the tip angle of the starting equilibrium against N (spectral
convergence and the round-off plateau).

:func:`study` is a pure function of the scenario and the grid (no files); :func:`write` writes
``workprecision.json``, ``workprecision.csv`` and ``workprecision.png``.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..dynamics.events import (
    WINDOW_BEFORE,
    accuracy_parts,
    crossing,
    detect_snaps,
    motion,
    snap_windows,
)
from ..dynamics.integrate import IntegrationError, SolverOptions, integrate
from ..model.beam_model import BeamModel
from ..model.cheb import grid_for
from ..results import io
from ..scenario import DEFAULT_DAMPING
from ..version import __version__

#: the model the study measures against and varies: full inertia, the schema's damping
DEFAULT_MODEL = ("full", *DEFAULT_DAMPING)

__all__ = ["Config", "GRIDS", "TARGETS", "study", "recommend", "write", "snap_crossing",
           "crossing_alpha", "errors", "reference_snaps", "reference_windows", "scene",
           "run_cell", "reference_run", "Starts", "check_scene"]

#: a recommended cell beats its target by this factor (the tightest rtol of a family, with no
#: tighter neighbour to confirm it, by its square)
MARGIN = 2.0
#: accuracy targets of the recommendation table (rad)
TARGETS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
#: the reference of each model: BDF 5 at rtol two decades below the tightest cell; a second
#: one at lower N and rtol, whose difference to it is the floor below which an error is not
#: resolved (on the flagship: 5e-11 away from the snap, 4e-8 inside the window)
REFERENCE = {"N": 40, "rtol": 1e-12, "max_order": 5, "check_N": 32, "check_rtol": 1e-11}
#: without Kelvin-Voigt damping the high modes sit near the imaginary axis, where BDF 3-5 are
#: unstable (hmdyn.dynamics.integrate.auto_max_order): the reference is BDF 2 at the cells' own N,
#: and its cells stop at rtol 1e-7 (BDF 2 at rtol 1e-9 already takes 58 000 steps)
REFERENCE_UNDAMPED = {"rtol": 1e-9, "max_order": None, "check_rtol": 1e-8, "rtol_min": 1e-7}


@dataclass(frozen=True)
class Config:
    """One cell of the study: numerics and model level of a run."""

    integrator: str
    N: int
    rtol: float
    inertia: str = DEFAULT_MODEL[0]
    c_visc: float = DEFAULT_MODEL[1]
    eta: float = DEFAULT_MODEL[2]
    relax: float = 1.0

    @property
    def family(self) -> str:
        """The curve this cell belongs to (all but rtol)."""
        lvl = "" if self.inertia == "full" else f", inertia {self.inertia}"
        dmp = ("" if (self.c_visc, self.eta) == DEFAULT_DAMPING
               else f", c {self.c_visc:g} eta {self.eta:g}")
        rlx = "" if self.relax == 1.0 else f", ring-down relax {self.relax:g}"
        return f"{self.integrator.upper()} N={self.N}{lvl}{dmp}{rlx}"

    def options(self) -> SolverOptions:
        # atol on theta two decades below rtol (theta_L ~ 1 rad), omega two decades above it
        return SolverOptions(integrator=self.integrator, rtol=self.rtol, atol=self.rtol / 100,
                             max_num_steps=20_000, relax=self.relax)


#: the ring-down tolerance schedule studied (hmdyn.dynamics.integrate.SolverOptions.relax): measured
#: on the main job at N = 16, rtol 1e-8, CVODE, against the reference: relax 100 / 1000 / 3000 /
#: 10000 gave 4878 / 4648 / 4318 / 4004 steps at accuracy 4.0e-7 / 3.9e-7 / 7.5e-7 / 1.8e-6
#: (7322 steps, 2.4e-7 without), benchmarks/bench_snap.py
RELAX = 1000.0


def _decades(lo: int, hi: int) -> tuple[float, ...]:
    return tuple(10.0 ** -k for k in range(lo, hi + 1))


#: the E6 preferred numbers (IEC 60063): six per decade, each about 1.5 times the next
_E6 = ("1", "6.8", "4.7", "3.3", "2.2", "1.5")


def _e6(lo: int, hi: int) -> tuple[float, ...]:
    """rtol from 10^-lo down to 10^-hi in E6 steps (1, 6.8, 4.7, 3.3, 2.2, 1.5 per decade)."""
    return tuple(float(f"{m}e-{k + (m != '1')}") for k in range(lo, hi) for m in _E6) + (
        10.0 ** -hi,)


#: study grids: ``full`` is the committed study, ``quick`` a smoke test of the machinery
GRIDS = {
    "full": {"N": (8, 12, 16, 24, 32, 48, 64), "rtol": _decades(3, 11), "repeat": 3,
             "integrators": ("cvode", "ida"), "levels_N": 16, "static_N": tuple(range(4, 66, 2)),
             "relax": {"factor": RELAX, "N": (16, 24), "rtol": _decades(6, 10),
                       "rtol_N": {16: _e6(6, 10)}},
             "reference": REFERENCE, "reference_undamped": REFERENCE_UNDAMPED},
    "quick": {"N": (12, 16), "rtol": (1e-4, 1e-6), "integrators": ("cvode", "ida"),
              "levels_N": 12, "static_N": (6, 8, 12, 16, 24),
              "relax": {"factor": RELAX, "N": (12,), "rtol": (1e-6,)},
              "reference": {"N": 24, "rtol": 1e-9, "max_order": 5, "check_N": 20,
                            "check_rtol": 1e-8},
              "reference_undamped": {"rtol": 1e-8, "max_order": None, "check_rtol": 1e-7,
                                     "rtol_min": 1e-6}},
}


def configs(grid: dict) -> list[Config]:
    """The cells of a grid: N x rtol x integrator, then model levels and damping at one N."""
    out = [Config(i, N, r) for i in grid["integrators"] for N in grid["N"] for r in grid["rtol"]]
    n = grid["levels_N"]
    for kw in ({"inertia": "translational"}, {"inertia": "none"}):
        out += [Config("cvode", n, r, **kw) for r in grid["rtol"]]
    out += [Config("cvode", n, r, eta=0.0) for r in grid["rtol"]
            if r >= grid["reference_undamped"]["rtol_min"]]
    rx = grid.get("relax")
    if rx:
        # the schedule's family is where the presets of 1e-5 .. 1e-8 come from; at N = 16 its
        # rtol steps are E6 (a decade changes the flagship's steps by 25-35 %)
        out += [Config(i, N, r, relax=rx["factor"]) for i in grid["integrators"]
                for N in rx["N"] for r in rx.get("rtol_N", {}).get(N, rx["rtol"])]
    return out


def snap_crossing(res) -> float:
    """First zero crossing of theta_L (B3 < 0 -> B2 > 0) in tau, from the cubic Hermite
    interpolant between outputs; nan when theta_L keeps its sign."""
    return crossing(res.tau, res.theta_L, res.theta_tau[:, -1], 0.0, res.tau[0], res.tau[-1])


def crossing_alpha(res) -> tuple[float, float]:
    """``(tau, alpha_deg)`` of :func:`snap_crossing`."""
    t = snap_crossing(res)
    return t, float(np.interp(t, res.tau, res.alpha_deg)) if math.isfinite(t) else math.nan


def scene(sc):
    """``(program, tau_end, alpha0_deg, pstar0)`` of a dynamic scenario: its field program,
    its end and the field at its start."""
    from .dynamic_run import field_program

    prog = field_program(sc)
    first = sc.field.program[0]
    return prog, float(prog.breakpoints[-1]), first.alpha_deg, first.pstar


def check_scene(sc) -> None:
    """Refuse, in one line naming the key, a scenario the study cannot measure: it must start
    on a branch (the static part needs it) and use the default model (the study varies the
    model levels and damping forms itself, against that one)."""
    if sc.analysis != "dynamics":
        raise ValueError(f"{sc.source}: analysis: hmdyn bench needs a dynamics scenario, got "
                         f"{sc.analysis!r}")
    if not sc.initial.branch:
        raise ValueError(f"{sc.source}: initial: hmdyn bench needs a start on a branch "
                         "(initial.branch)")
    m = sc.model
    got = (m.inertia, m.damping.viscous, m.damping.kelvin_voigt)
    if got != DEFAULT_MODEL:
        raise ValueError(f"{sc.source}: model: hmdyn bench varies the model itself and needs "
                         f"the default model (inertia {DEFAULT_MODEL[0]}, damping viscous "
                         f"{DEFAULT_MODEL[1]:g}, kelvin_voigt {DEFAULT_MODEL[2]:g}), got {got}")


class Starts(dict):
    """N -> the initial state of a run at that N, exactly as ``hmdyn run`` builds it
    (:func:`hmdyn.analyses.dynamic_run.initial_state`), computed once per N."""

    def __init__(self, sc):
        super().__init__()
        self.sc = sc

    def __missing__(self, N):
        from .dynamic_run import initial_state

        th, _, _ = initial_state(self.sc, N)
        self[N] = grid_for(self.sc.beam, N).interior(th)
        return self[N]


def _branch_state(sc) -> np.ndarray:
    """The starting equilibrium at N = 48, all nodes (the static convergence study's guess)."""
    from .dynamic_run import initial_state

    return initial_state(sc, 48)[0]


def run_cell(sc, starts: Starts, cfg: Config, every: float, N: int | None = None,
             options: SolverOptions | None = None):
    """One cell of the study: cfg's model and options (``options`` replace them, ``N`` its
    degree) integrated over the scenario's program from ``starts``."""
    prog, tau_end, _, _ = scene(sc)
    N = N or cfg.N
    model = BeamModel(sc.beam, grid_for(sc.beam, N), cfg.inertia, cfg.c_visc, cfg.eta)
    return integrate(model, prog, starts[N], tau_end=tau_end, every=every,
                     options=options or cfg.options())


def reference_run(sc, starts, cfg: Config, N: int, rtol: float, max_order, every: float):
    """A converged run of cfg's model (a step cap so that the long holds stay resolved)."""
    opts = SolverOptions(rtol=rtol, atol=rtol / 100, atol_omega=rtol, max_order=max_order,
                         max_step=0.5, max_num_steps=100_000)
    return run_cell(sc, starts, cfg, every, N=N, options=opts)


def _reference_spec(cfg: Config, grid: dict) -> dict:
    if cfg.eta == 0.0:
        u = grid["reference_undamped"]
        n = grid["levels_N"]
        return {"N": n, "rtol": u["rtol"], "max_order": u["max_order"], "check_N": n,
                "check_rtol": u["check_rtol"]}
    return dict(grid["reference"])


def reference_snaps(ref) -> list[dict]:
    """The transitions of a reference run (:func:`hmdyn.dynamics.events.detect_snaps` on its
    outputs) that contain the zero crossing of theta_L, as dicts with ``tau`` (onset) and
    ``tau_peak``."""
    ts = snap_crossing(ref)
    return [{"tau": float(ref.tau[k0]), "tau_peak": float(ref.tau[kp])}
            for k0, kp, k1 in detect_snaps(ref.tau, motion(ref))
            if math.isfinite(ts) and ref.tau[k0] - WINDOW_BEFORE <= ts <= ref.tau[k1]]


def reference_windows(ref) -> list[tuple[float, float]]:
    """Snap windows of a reference run (:func:`hmdyn.dynamics.events.snap_windows` around
    :func:`reference_snaps`)."""
    return snap_windows(ref, reference_snaps(ref))


def errors(res, ref, prog, snaps=None) -> dict:
    """The error measures of the module docstring, of run ``res`` against ``ref`` (same output
    times; ``snaps``: :func:`reference_snaps` of ref, computed when not given). The accuracy
    measure is the run's own (:func:`hmdyn.dynamics.events.accuracy_parts`), in the reference's snap
    windows."""
    snaps = reference_snaps(ref) if snaps is None else snaps
    wins = snap_windows(ref, snaps)
    parts = accuracy_parts(res, ref, snaps, wins)
    d, win = parts["d"], ~parts["off"]
    tr = snap_crossing(res)
    pre = ref.tau < (wins[0][0] if wins else math.inf)
    out = {
        "err_pre": float(d[pre].max()) if pre.any() else 0.0,
        "err_snap_alpha": parts["snap"],
        "err_final": parts["final"],
        "err_smooth": parts["smooth"],
        "err_window": float(d[win].max()) if win.any() else 0.0,
        "err_max": float(d.max()),
        "snap_tau": tr,
        "snap_alpha_deg": float(prog.alpha_deg(tr)) if math.isfinite(tr) else math.nan,
    }
    out["accuracy"] = max(out["err_smooth"], out["err_snap_alpha"], out["err_final"])
    return out


def static_convergence(sc, Ns: Iterable[int], repeat: int = 5) -> list[dict]:
    """Tip angle of the starting equilibrium against N: error to N = 128, and the solve time
    (best of ``repeat``); the RK4 shooting reference is reported alongside."""
    a0, p0 = sc.initial.alpha_deg, sc.initial.pstar  # as given, else the program's first
    th48 = _branch_state(sc)
    P, alpha = sc.beam.P(p0), math.radians(a0)

    def start(model):  # Newton on the discrete Eq. 18b from the N = 48 state
        g = model.grid
        return model.equilibrium(g.interior(grid_for(sc.beam, 48).interp(th48, g.zeta)), P,
                                 alpha)

    ref_model = BeamModel(sc.beam, grid_for(sc.beam, 128))
    th_ref = ref_model.full(start(ref_model))[-1]
    rows = []
    for N in Ns:
        model = BeamModel(sc.beam, grid_for(sc.beam, N))
        guess = start(model)
        best = math.inf
        for _ in range(repeat):
            tic = time.perf_counter()
            th = model.equilibrium(guess + 1e-3, P, alpha)
            best = min(best, time.perf_counter() - tic)
        thL = float(model.full(th)[-1])
        rows.append({"N": int(N), "theta_L": thL, "err": abs(thL - th_ref), "time_s": best,
                     "tail": model.grid.tail(model.full(th))})
    return rows


def study(sc, grid: str | dict = "full", *, every: float = 0.1,
          progress: Callable[[str], None] | None = None) -> dict:
    """Run the work-precision study of scenario ``sc`` (a validated dynamic Scenario).

    Returns a JSON-ready dict: ``rows`` (one per cell: config, wall time, steps, errors or the
    failure), ``references`` (their cost and their own disagreement, the resolution floor),
    ``static`` (N convergence), ``recommend`` (:func:`recommend`) and provenance.
    """
    g = GRIDS[grid] if isinstance(grid, str) else grid
    say = progress or (lambda m: None)
    prog, _, _, _ = scene(sc)
    check_scene(sc)
    cells = configs(g)
    starts = Starts(sc)
    # warm the compiled kernels up (first call loads them from numba's cache) so that no cell
    # pays for it
    run_cell(sc, starts, replace(cells[0], rtol=1e-3), every)
    run_cell(sc, starts, Config("ida", cells[0].N, 1e-3), every)

    refs, wins, ref_info = {}, {}, []
    for model_key in sorted({(c.inertia, c.c_visc, c.eta) for c in cells}):
        cfg = Config("cvode", REFERENCE["N"], REFERENCE["rtol"], *model_key)
        spec = _reference_spec(cfg, g)
        say(f"reference for inertia {model_key[0]}, c {model_key[1]:g}, eta {model_key[2]:g}: "
            f"N = {spec['N']}, rtol = {spec['rtol']:g}")
        tic = time.perf_counter()
        ref = reference_run(sc, starts, cfg, spec["N"], spec["rtol"], spec["max_order"], every)
        chk = reference_run(sc, starts, cfg, spec["check_N"], spec["check_rtol"], spec["max_order"],
                         every)
        wins[model_key] = reference_snaps(ref)
        if not wins[model_key]:
            raise ValueError(f"{sc.source}: field.program: hmdyn bench measures a snap where "
                             "theta_L changes sign, and this scenario's reference has none")
        floor = errors(chk, ref, prog, wins[model_key])
        refs[model_key] = ref
        ref_info.append({"inertia": model_key[0], "c_visc": model_key[1], "eta": model_key[2],
                         **spec, "steps": ref.n_steps, "time_s": time.perf_counter() - tic,
                         "floor": {k: floor[k] for k in floor if k.startswith("err") or
                                   k == "accuracy"},
                         "snap_alpha_deg": crossing_alpha(ref)[1]})
    full_ref = refs[DEFAULT_MODEL]
    rows = []
    for k, cfg in enumerate(cells):
        say(f"[{k + 1}/{len(cells)}] {cfg.family}, rtol {cfg.rtol:g}")
        row = asdict(cfg) | {"family": cfg.family}
        try:
            res = run_cell(sc, starts, cfg, every)
        except IntegrationError as exc:
            row |= {"status": "failed", "reason": str(exc)}
            rows.append(row)
            continue
        row |= {"status": "ok", "wall_s": res.wall_time, "steps": res.n_steps,
                "rhs": res.n_rhs, "jac": res.n_jac, "max_order": res.max_order}
        key = (cfg.inertia, cfg.c_visc, cfg.eta)
        row |= errors(res, refs[key], prog, wins[key])
        if (cfg.inertia, cfg.c_visc, cfg.eta) != DEFAULT_MODEL:
            # what the cheaper model changes, against the converged full model
            m = errors(res, full_ref, prog, wins[DEFAULT_MODEL])
            row |= {"model_" + key: m[key] for key in ("accuracy", "err_snap_alpha",
                                                        "err_smooth", "err_max")}
        rows.append(row)
    # the wall time of a cell is the best of `repeat` runs taken in rounds over all cells (the
    # steps and errors are the same every time): on a shared machine the load changes over
    # minutes, and consecutive repeats of one cell would share its episode
    ok = [(k, r) for k, r in enumerate(rows) if r["status"] == "ok"]
    for rnd in range(1, g.get("repeat", 1)):
        say(f"timing round {rnd + 1} of {g['repeat']}")
        for k, r in ok:
            r["wall_s"] = min(r["wall_s"], run_cell(sc, starts, cells[k], every).wall_time)
    say("static convergence in N")
    static = static_convergence(sc, g["static_N"])
    out = {"scenario": str(sc.source), "hmdyn_version": __version__, "every": every,
           "references": ref_info,
           "grid": {k: v for k, v in g.items() if k != "static_N"},
           "rows": rows, "static": static, "provenance": io.provenance(sc.text, source=sc.source)}
    out["recommend"] = {which: recommend(rows, TARGETS, None if which == "any" else which)
                        for which in ("any", "cvode", "ida")}
    return out


def recommend(rows: list[dict], targets: Iterable[float],
              integrator: str | None = None) -> list[dict]:
    """Cheapest full-model run meeting each target, robustly (of one integrator, or any).

    A cell qualifies for target T when its ``accuracy <= T / MARGIN`` *and* the next tighter
    rtol of its family meets T too, or, for the tightest cell of a family, which has no such
    neighbour, ``accuracy <= T / MARGIN**2``: errors of neighbouring tolerances can cancel by
    luck, and a run's error moves by up to a few times with round-off in its start, so a lone
    or marginal success is not evidence. Returns one dict per target (``integrator``
    None when nothing met it).
    """
    ok = [r for r in rows if r["status"] == "ok" and r["inertia"] == "full"
          and (r["c_visc"], r["eta"]) == DEFAULT_DAMPING
          and integrator in (None, r["integrator"])]
    by_family: dict[str, list[dict]] = {}
    for r in ok:
        by_family.setdefault(r["family"], []).append(r)
    out = []
    for T in targets:
        best = None
        for fam in by_family.values():
            fam = sorted(fam, key=lambda r: -r["rtol"])  # loosest first
            for k, a in enumerate(fam):
                nxt = fam[k + 1] if k + 1 < len(fam) else None
                if a["accuracy"] <= T / MARGIN and (
                        nxt["accuracy"] <= T if nxt is not None
                        else a["accuracy"] <= T / MARGIN**2):
                    if best is None or a["wall_s"] < best["wall_s"]:
                        best = a
                    break
        out.append({"target": T} | ({k: best.get(k, 1.0) for k in (
            "integrator", "N", "rtol", "relax", "wall_s", "steps", "accuracy", "err_max")}
                                    if best else {"integrator": None}))
    return out


def write(result: dict, outdir) -> list[Path]:
    """``workprecision.json``, ``.csv`` and ``.png`` in outdir, each written atomically."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    p = outdir / "workprecision.json"
    with io.atomic_path(p) as tmp:
        Path(tmp).write_text(json.dumps(result, indent=1, default=_json) + "\n")
    paths.append(p)
    p = outdir / "workprecision.csv"
    keys = ["family", "integrator", "N", "rtol", "inertia", "c_visc", "eta", "relax", "status",
            "wall_s",
            "steps", "rhs", "jac", "max_order", "accuracy", "err_pre", "err_snap_alpha",
            "err_final", "err_smooth", "err_window", "err_max", "snap_alpha_deg",
            "model_accuracy", "model_err_snap_alpha", "model_err_max"]
    with io.atomic_path(p) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in result["rows"]:
            w.writerow(r)
    paths.append(p)
    from ..results.plots import plot_workprecision

    paths.append(plot_workprecision(result, outdir / "workprecision.png"))
    return paths


def _json(x):
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")
