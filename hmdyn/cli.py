"""The ``hmdyn`` command line: parse, build a validated object, call the library, write files.

No physics here. User mistakes end in one line on stderr and exit code 2, a solver failure in
3, a failed write of the results (a full disk, a read-only file system) in 4; SIGINT ends in exit
code 130 and SIGTERM in 143 (128 + the signal number), with no partial output (``hmdyn run``
commits its files as one set, hmdyn.results.outputs; every other file is written atomically).
"""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

from .cliargs import build_parser  # the commands and their flags, each checked like its key

__all__ = ["main", "build_parser"]


class UserError(Exception):
    """A mistake in the command line or its inputs: reported in one line, exit code 2."""


def _say(msg: str):
    print(f"hmdyn: {msg}", file=sys.stderr, flush=True)


def cmd_check(args) -> int:
    """Every file checked; each mistake one line, exit code 2 when any file has one."""
    from .errors import one_line
    from .results.io import ResultFileError
    from .scenario import ScenarioError

    bad = 0
    for arg in args.scenario:
        try:
            _check_one(arg)
        except (ScenarioError, ResultFileError) as exc:
            print(f"hmdyn: error: {one_line(str(exc))}", file=sys.stderr, flush=True)
            bad += 1
    if bad and len(args.scenario) > 1:
        _say(f"{bad} of {len(args.scenario)} files have a mistake")
    return EXIT_USER if bad else 0


def _check_one(arg: str):
    from .scenario import load
    from .scenario.preflight import preflight
    from .scenario.shipped import resolve
    from .sweep import is_sweep, load_sweep

    path, shipped = resolve(arg)
    if shipped:
        _say(f"{arg}: no such file here; checking the shipped scenario {path.name}")
    if is_sweep(path):
        sw = load_sweep(path)
        print(f"{path}: ok (sweep of {len(sw.cells)} cells, name {sw.name})", flush=True)
        return
    sc = load(path)
    est = preflight(sc)  # the same checks hmdyn run makes before it starts
    print(f"{path}: ok ({sc.analysis}, name {sc.name}; about {est.memory / 2**20:.3g} MiB "
          f"of memory, {est.output / 2**20:.3g} MiB of output)", flush=True)


def cmd_run(args) -> int:
    from .orchestrator import run
    from .scenario import load
    from .scenario.shipped import resolve
    from .sweep import is_sweep

    path, shipped = resolve(args.scenario)
    if shipped:
        _say(f"{args.scenario}: no such file here; running the shipped scenario {path.name} "
             f"(`hmdyn init {path.stem}` copies it out for editing)")
    args.scenario = str(path)
    if is_sweep(path):
        return _run_sweep(args)
    if (args.workers is not None or args.scheduler is not None or args.retry_failed
            or args.retry_missed):
        raise UserError(f"{args.scenario}: --workers, --scheduler, --retry-failed and "
                        "--retry-missed are for sweep files (analysis: sweep)")
    sc = load(args.scenario)
    outdir = Path(args.outdir)
    out = run(sc, outdir, progress=None if args.quiet else _say, figures=not args.no_plots)
    for line in out.summary:
        print(line)
    print(f"wrote {out.h5}")
    for f in out.figures:
        print(f"wrote {f}")
    return 0


def _run_sweep(args) -> int:
    from .sweep import load_sweep, run_sweep

    if args.workers is not None and args.scheduler is not None:
        raise UserError("give --workers (a local cluster) or --scheduler (an existing one), "
                        "not both")
    cores = os.cpu_count() or 1
    if args.workers is not None and args.workers > cores:
        raise UserError(f"--workers {args.workers}: this machine has {cores} cores (allowed: "
                        f"1 to {cores}; a cell runs on one core, so more workers only share "
                        "the cores and each takes its own memory)")
    sw = load_sweep(args.scenario)
    out = run_sweep(sw, Path(args.outdir), workers=args.workers, scheduler=args.scheduler,
                    say=None if args.quiet else _say, bar=not args.quiet,
                    retry_failed=args.retry_failed, retry_missed=args.retry_missed)
    for line in out.summary:
        print(line)
    print(f"wrote {out.h5}")
    print(f"wrote {out.csv}")
    for f in out.figures:
        print(f"wrote {f}")
    return 0


def cmd_scenarios(args) -> int:
    from .scenario.shipped import describe, find, names

    shipped = names()
    width = max((len(n) for n in shipped), default=0)
    for n in shipped:
        print(f"{n:{width}s}  {describe(find(n))}")
    return 0


def cmd_init(args) -> int:
    from .scenario.shipped import copy_out

    target = copy_out(args.name, args.dir)
    print(f"wrote {target} (hmdyn run {target})")
    return 0


def _beam(args):
    from .model.physics import Beam, slenderness_to_S

    if args.slenderness is None and args.S is None:
        raise UserError("give --slenderness L/h or --S")
    if args.slenderness is not None and args.S is not None:
        raise UserError("give only one of --slenderness, --S")
    from .scenario import S_MAX

    # a huge slenderness gives S = inf (refused below), not OverflowError
    S = slenderness_to_S(args.slenderness) if args.slenderness is not None else args.S
    if not S < S_MAX:
        flag = "--slenderness" if args.slenderness is not None else "--S"
        raise UserError(f"{flag} {getattr(args, flag[2:]):g} gives S = {S:g} (allowed: "
                        f"S < {S_MAX:g})")
    return Beam(S=S, extensible=not args.inextensible)


def _writable(flag: str, path) -> None:
    """Refuse an output file flag whose path cannot take the file, before any work."""
    if path is None:
        return
    from .results.outputs import file_target_problem

    why = file_target_problem(path)
    if why:
        raise UserError(f"{flag} {path}: {why}")


def _memory(N: int, flag: str):
    """Refuse a static command whose Chebyshev degree needs more memory than a scenario's
    default limit (hmdyn.scenario.preflight.static_memory), naming the flag that drives it."""
    from .scenario import key
    from .scenario.preflight import GIB, static_memory

    limit = key("limits.memory_gib").default
    need = static_memory(N)
    if need > limit * GIB:
        raise UserError(f"{flag}: the diagram needs about {need / GIB:.3g} GiB of memory "
                        f"(Chebyshev degree N = {N:.6g}), above the limit of {limit:g} GiB: "
                        f"lower {flag} (N grows like sqrt(P), P = S P*/3), or run a scenario "
                        "file with a larger limits.memory_gib")


def _scenario(analysis: str, beam, alpha: float, **sections):
    """The scenario of a static command's flags: a generated YAML text read and validated by
    :func:`hmdyn.scenario.loads`, exactly as a file would be."""
    from .scenario import loads
    from .scenario.yamlread import dump_yaml

    doc = {"analysis": analysis, "beam": {"S": beam.S, "extensible": beam.extensible},
           "field": {"alpha_deg": alpha}}
    for sec, keys in sections.items():
        given = {k: v for k, v in keys.items() if v is not None}
        if given:
            doc.setdefault(sec, {}).update(given)
    return loads(dump_yaml(doc), source=f"hmdyn {analysis}",
                 name=analysis)


def cmd_branches(args) -> int:
    from . import statics
    from .analyses import branches
    from .analyses._static import with_N
    from .results import io, plots

    _writable("-o", args.output)
    _writable("--plot", args.plot)
    beam = _beam(args)
    auto = statics.auto_N(beam.P(args.pstar_max))
    _memory(args.N or auto, "--N" if args.N else "--pstar-max")
    sc = _scenario("branches", beam, args.alpha, field={"pstar": args.pstar_max},
                   numerics={"N": args.N})
    tree, _ = branches.diagrams(sc)
    if args.N:  # an explicit N must resolve the diagram, as numerics.N must
        from .dynamics.accuracy import unresolved

        def at(n):
            return branches.diagrams(with_N(sc, n))[0]

        why = unresolved(tree, args.N, auto, at, "--N")
        if why:
            raise UserError(f"--N {why}")
    f = tree["folds"]
    for kind, pstar, theta_L, meet in zip(f["kind"], f["pstar"], f["theta_L"], f["branches"],
                                          strict=True):
        print(f"{kind:9s} P* = {pstar:.8f}  theta_L = {theta_L:+.5f}  "
              f"[{', '.join(meet.split(',')) if meet else ''}]")
    for lab in sorted(tree["branches"], key=lambda s: int(s[1:])):
        b = tree["branches"][lab]
        print(f"{lab}: P* {b['pstar'].min():.5f}..{b['pstar'].max():.5f}, theta_L "
              f"{b['theta_L'][0]:+.4f}..{b['theta_L'][-1]:+.4f}, stable on "
              f"{100 * b['stable'].mean():.0f}% of points")
    if args.output or args.plot:
        tree["@attrs"]["command"] = " ".join(sys.argv[1:])
        if args.output:
            print(f"wrote {io.write_tree(args.output, tree)}")
        if args.plot:  # plots read the same tree the file holds
            fig = plots.plot_branches(tree, "theta_L", "pstar")
            print(f"wrote {plots.save(fig, args.plot)}")
    return 0


def cmd_folds(args) -> int:
    from . import orchestrator
    from .analyses import critical_points
    from .model.physics import deg_text
    from .scenario.checks import families_problem

    beam = _beam(args)
    why = families_problem(beam.S, beam.extensible, args.count)
    if why:  # named in this command's flags, before the scenario's own check
        flag = "--slenderness" if args.slenderness is not None else "--S"
        raise UserError(f"--count {args.count} {why}: lower --count, or give a larger {flag}")
    sc = _scenario("critical_points", beam, args.alpha, critical_points={"count": args.count},
                   numerics={"N": args.N})
    orchestrator.prepare(sc)  # the checks hmdyn run makes before it starts
    tree, _ = critical_points.points(sc)  # a failure is hinted in this command's flags (main)
    g = tree["critical_points"]
    why = critical_points.refusal(g, bool(args.N), ("--N", " "), ("--count", " "))
    if why:
        raise UserError(why)
    rows = [{"kind": kind, **{k: float(g[k][i]) for k in ("pstar", "P", "theta_L", "dx", "dy")}}
            for i, kind in enumerate(g["kind"])]
    if args.json:
        print(json.dumps({"alpha_deg": g["@attrs"]["alpha_deg"], "S": g["@attrs"]["S"],
                          "folds": rows}))
    else:
        print(f"alpha = {deg_text(args.alpha)} deg, S = {beam.S:.6g} "
              f"(L/h = {beam.slenderness:.5g})")
        for c in rows:
            print(f"  {c['kind']:9s} P* = {c['pstar']:.10f}  P = {c['P']:.8f}  theta_L = "
                  f"{c['theta_L']:+.6f}  (dx, dy) = ({c['dx']:.6f}, {c['dy']:+.6f})")
    return 0


def cmd_verify(args) -> int:
    from . import statics
    from .analyses import verify
    from .dynamics import perturbation as stability
    from .model.physics import deg_text

    beam = _beam(args)
    if not args.pstar > 0:
        raise UserError(f"--pstar must be > 0, got {args.pstar}")
    _memory(args.N or statics.auto_N(beam.P(args.pstar)), "--N" if args.N else "--pstar")
    from .analyses.dynamic_run import rehint
    from .dynamics.integrate import IntegrationError

    sc = _scenario("verify", beam, args.alpha, field={"pstar": args.pstar},
                   numerics={"N": args.N}, verify={"amplitude": args.amplitude})
    try:
        rows = verify.at_field(sc)
    except IntegrationError as exc:  # hints in this command's flags
        raise rehint(exc, "change --N or --amplitude (the perturbation), or the field "
                     "(--alpha, --pstar)") from None
    if args.json:
        keys = ("branch", "theta_L", "min_eig", "hessian_stable", "perturbation", "rate",
                "predicted_rate", "ends_on")
        print(json.dumps({"alpha_deg": args.alpha, "pstar": args.pstar, "S": beam.S,
                          "equilibria": [{k: getattr(v, k) for k in keys} for v in rows]}))
        return 0
    print(f"alpha = {deg_text(args.alpha)} deg, P* = {args.pstar:g}, S = {beam.S:.6g}; "
          f"perturbation amplitude {args.amplitude:g} rad; marginal when |predicted rate| < "
          f"{stability.MARGIN:g}")
    print(f"{'branch':6s} {'theta_L':>11s} {'min_eig':>10s} {'Hessian':>9s} {'predicted':>10s} "
          f"{'perturbation':>12s} {'rate':>10s} {'ends on':>7s}  agree")
    for v in rows:
        print(f"{v.branch:6s} {v.theta_L:+11.4e} {v.min_eig:10.4g} "
              f"{'stable' if v.hessian_stable else 'unstable':>9s} {v.predicted_rate:+10.4g} "
              f"{v.perturbation:>12s} {v.rate:+10.4g} {v.ends_on:>7s}  "
              f"{'marginal' if v.marginal else ('yes' if v.agree else 'NO')}")
    return 0


#: largest GIF frame drawn (pixels): 6 x 4.5 in at the largest output.gif.dpi (600) is 9.7e6
MAX_FRAME_PIXELS = 4e7


def cmd_animate(args) -> int:
    from .results.animate import animate
    from .scenario import key
    from .scenario.preflight import GIB

    _writable("-o", args.output)
    size = (args.size[0], args.size[1]) if args.size else (6.0, 4.5)
    px = size[0] * args.dpi * size[1] * args.dpi
    limit = key("limits.output_gib").default
    if px > MAX_FRAME_PIXELS or args.frames * px > limit * GIB:
        raise UserError(f"--size {size[0]:g} {size[1]:g} at --dpi {args.dpi} is {px / 1e6:.3g} "
                        f"Mpixel a frame, {args.frames * px / GIB:.3g} GiB for {args.frames} "
                        f"frames before compression (allowed: at most {MAX_FRAME_PIXELS / 1e6:g}"
                        f" Mpixel a frame and {limit:g} GiB): lower --size, --dpi or --frames")
    tick, close = _bar(args.frames, "frames", enabled=not args.quiet)
    # next to its result file (as hmdyn run writes a dynamic run's GIF), not into the cwd
    output = args.output or Path(args.result).with_suffix(".gif")
    try:
        out = animate(args.result, output, frames=args.frames, fps=args.fps, size=size,
                      dpi=args.dpi, inset=not args.no_inset, warp=not args.no_warp,
                      progress=tick)
    except ValueError as exc:
        if type(exc) is ValueError:  # a bad option (ResultFileError is handled by main)
            raise UserError(str(exc)) from None
        raise
    finally:
        close()
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0


def cmd_bench(args) -> int:
    from .analyses.workprecision import check_scene, study, write
    from .results.outputs import ResultSet
    from .scenario import load
    from .scenario.shipped import resolve

    path, shipped = resolve(args.scenario)  # a file, or a shipped scenario's name (as run)
    if shipped:
        _say(f"{args.scenario}: no such file here; studying the shipped scenario {path.name}")
    sc = load(path)
    say = None if args.quiet else _say
    # the three files are one set, and -o is checked before the study (minutes), not after it
    members = [f"workprecision.{x}" for x in ("json", "csv", "png")]
    with ResultSet(args.outdir, "workprecision", members) as rs:
        try:
            check_scene(sc)
            result = study(sc, args.grid, every=args.every, progress=say)
        except ValueError as exc:
            if type(exc) is not ValueError:  # ScenarioError and friends carry their own context
                raise
            raise UserError(str(exc)) from None
        write(result, rs.dir)
        written = rs.commit()
    for p in written:
        print(f"wrote {p}")
    for line in bench_table(result["recommend"]):
        print(line)
    return 0


def bench_table(recommend: dict) -> list[str]:
    """The recommendation table of ``hmdyn bench``, once: per accuracy target, the fastest
    setting of the grid and the fastest of each integrator (``numerics.accuracy`` presets)."""
    picks = [k for k in ("any", "cvode", "ida") if k in recommend]
    lines = [f"{'target':>8s}  {'pick':8s} {'use':28s} {'wall [s]':>8s} {'accuracy':>9s} "
             f"{'max, run':>11s}"]
    for i, first in enumerate(recommend[picks[0]]):
        for j, k in enumerate(picks):
            r = recommend[k][i]
            head = f"{first['target']:8.0e}" if j == 0 else " " * 8
            name = "fastest" if k == "any" else k
            if r["integrator"] is None:
                lines.append(f"{head}  {name:8s} nothing in the grid meets it")
                continue
            use = f"{r['integrator'].upper()}, N = {r['N']}, rtol = {r['rtol']:.2g}"
            lines.append(f"{head}  {name:8s} {use:28s} {r['wall_s']:8.3f} "
                         f"{r['accuracy']:9.1e} {r['err_max']:11.1e}")
    return lines


def _bar(total, unit, enabled=True):
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, unit=unit, delay=2.0, leave=False)

    def tick(i, n):
        bar.n = i
        bar.refresh()

    return tick, bar.close


def cmd_plot(args) -> int:
    from .orchestrator import redraw

    which = [w for a in args.which for w in a.split(",") if w] if args.which else None
    for p in redraw(args.result, args.outdir, which):
        print(f"wrote {p}")
    return 0


def cmd_keys(args) -> int:
    from .scenario import describe_keys
    from .sweep.spec import describe_sweep_keys

    tables = [(None, describe_keys()),
              ("Keys of a sweep file (analysis: sweep), besides name and description:",
               describe_sweep_keys())]
    for head, rows in tables:
        if head:
            print(f"\n{head}\n")
        if args.markdown:
            print("| key | allowed | default | meaning |")
            print("|---|---|---|---|")
            for r in rows:
                print("| `" + r[0] + "` | " + " | ".join(x.replace("|", "\\|") for x in r[1:])
                      + " |")
        else:
            for p, allowed, d, doc in rows:
                print(f"{p:32s} {allowed:40s} {d:10s} {doc}")
    return 0


#: what each command does (its flags: hmdyn.cliargs.build_parser)
COMMANDS = {"run": cmd_run, "scenarios": cmd_scenarios, "init": cmd_init, "check": cmd_check,
            "branches": cmd_branches, "folds": cmd_folds, "verify": cmd_verify,
            "plot": cmd_plot, "animate": cmd_animate, "bench": cmd_bench, "keys": cmd_keys}

#: exit codes (docs/output.md lists them)
EXIT_USER, EXIT_SOLVER, EXIT_WRITE = 2, 3, 4


def _interrupted(args, exc: KeyboardInterrupt) -> int:
    """Say what an interrupt left behind (only what is true) and return 128 + the signal."""
    signum = getattr(exc, "signum", signal.SIGINT)
    from .sweep import SweepInterrupted

    if isinstance(exc, SweepInterrupted):  # a sweep keeps the cells it finished
        print(f"hmdyn: {exc}", file=sys.stderr, flush=True)
        return 128 + int(signum)
    what = f"interrupted by {signal.Signals(signum).name}"
    done = getattr(exc, "committed", None)
    if done:
        msg = f"{what} after the results were written ({', '.join(map(str, done))})"
    elif args.command in ("run", "bench"):
        msg = f"{what}; no partial output was written, {args.outdir} is unchanged"
    else:
        msg = f"{what}; every file reported as written is complete, no other was written"
    print(f"hmdyn: {msg}", file=sys.stderr, flush=True)
    return 128 + int(signum)


def main(argv=None) -> int:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from .errors import one_line
    from .interrupts import interrupt_in, interrupts_raised
    from .results.io import ResultFileError
    from .results.outputs import OutputFolderError, OutputWriteError, os_error_text
    from .scenario import ScenarioError

    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "command", None):
        ap.print_help()
        return 2
    try:
        # SIGINT and SIGTERM both unwind the stack (removing temporaries) and end in one line
        with interrupts_raised():
            return int(COMMANDS[args.command](args) or 0)
    except (ScenarioError, UserError, ResultFileError, OutputFolderError) as exc:
        print(f"hmdyn: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_USER
    except OutputWriteError as exc:
        print(f"hmdyn: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_WRITE
    except OSError as exc:  # a file written outside a run's set (branches -o, animate -o)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"hmdyn: error: cannot write {one_line(where)}{os_error_text(exc)}",
              file=sys.stderr)
        return EXIT_WRITE
    except KeyboardInterrupt as exc:
        return _interrupted(args, exc)
    except SystemError as exc:  # an interrupt that compiled code wrapped (interrupts.interrupt_in)
        intr = interrupt_in(exc)
        if intr is None:
            raise
        return _interrupted(args, intr)
    except _solver_errors() as exc:
        msg = str(exc)
        if args.command in _STATIC_FLAGS and type(exc).__name__ == "ContinuationError":
            from .analyses._static import static_failure

            msg = static_failure(msg, flags=_STATIC_FLAGS[args.command])
        print(f"hmdyn: error: {one_line(msg)}", file=sys.stderr)
        return EXIT_SOLVER


#: what a user of each static command sets (for the hints of a failed continuation)
_STATIC_FLAGS = {
    "branches": {"N": "--N", "window": "--pstar-max", "alpha": "--alpha"},
    "folds": {"N": "--N", "window": None, "alpha": "--alpha"},
    "verify": {"N": "--N", "window": "--pstar", "alpha": "--alpha"},
}


def _solver_errors():
    from .statics.continuation import ContinuationError

    errs = [ContinuationError]
    try:
        from .dynamics.integrate import IntegrationError

        errs.append(IntegrationError)
    except ImportError:  # pragma: no cover
        pass
    return tuple(errs)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
