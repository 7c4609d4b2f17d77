"""The pre-flight memory estimate (hmdyn.scenario.preflight) against the measured peak memory of
runs.

Each case is run by ``hmdyn run`` in a fresh process; its peak resident set (its own
ru_maxrss) is compared with the estimate ``hmdyn check`` prints. The estimate must be above the
measurement (a refusal never blocks a run that would have fit) and not far above it (the
ratio is printed). Run ``python benchmarks/bench_preflight.py`` (about 1 min).
"""

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

DYN = ("analysis: dynamics\nbeam: {{slenderness: 20.5}}\n"
       "field: {{program: [{{tau: 0, alpha_deg: 170, pstar: 0}}, "
       "{{tau: 200, alpha_deg: 170, pstar: 0.01}}]}}\ninitial: {{imperfection: 0.01}}\n"
       "numerics: {{N: {N}}}\noutput: {{every: {every}, gif: {{enabled: false}}}}\n")
STATIC = ("analysis: branches\nbeam: {{slenderness: 20.5}}\n"
          "field: {{alpha_deg: 170, pstar: {pstar}}}\n")
CASES = [("dynamics N = 16, 1e5 outputs", DYN.format(N=16, every=0.002)),
         ("dynamics N = 48, 1e5 outputs", DYN.format(N=48, every=0.002)),
         ("dynamics N = 16, 2e5 outputs", DYN.format(N=16, every=0.001)),
         ("branches P* = 0.02 (N = 40)", STATIC.format(pstar=0.02))]


#: hmdyn in a fresh process that reports its own peak resident set (kB) on stderr
PEAK = ("import resource, sys\nfrom hmdyn.cli import main\ncode = main(sys.argv[1:])\n"
        "print('PEAK', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n"
        "sys.exit(code)")


def _hmdyn(*args):
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-c", PEAK, *args], capture_output=True, text=True,
                          env=env, check=True)


def main():
    print(f"{'case':32s} {'estimate MiB':>12s} {'peak MiB':>9s} {'ratio':>6s}")
    with tempfile.TemporaryDirectory() as d:
        for i, (name, text) in enumerate(CASES):
            p = Path(d) / f"c{i}.yaml"
            p.write_text(text)
            est = float(re.search(r"about ([0-9.e+]+) MiB of memory", _hmdyn("check", str(p))
                                  .stdout).group(1))
            r = _hmdyn("run", str(p), "-o", str(Path(d) / "out"), "-q", "--no-plots")
            peak = int(re.search(r"PEAK (\d+)", r.stderr).group(1)) / 1024.0
            print(f"{name:32s} {est:12.1f} {peak:9.1f} {est / peak:6.2f}")


if __name__ == "__main__":
    main()
