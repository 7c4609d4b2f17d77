"""What each model term costs and changes on the flagship snap (scenarios/ramp_alpha.yaml).

    python benchmarks/bench_models.py

Each variant is the flagship scenario with one model choice changed; the table prints, from one
run, the integrator wall time and steps, the snap angle next to that model's own static fold,
the largest tip-angle difference to the full model over the run (and away from the snap), and
when the beam settles. Tolerances and N are the defaults.
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from hmdyn.analyses import dynamic_run as dynamics  # noqa: E402
from hmdyn.scenario import load, loads  # noqa: E402

FLAGSHIP = Path(__file__).resolve().parent.parent / "scenarios" / "ramp_alpha.yaml"
DEFAULT_DAMPING = "damping: {viscous: 0.3, kelvin_voigt: 0.01}"
VARIANTS = [
    ("full inertia (flagship)", {}),
    ("translational inertia only", {"inertia: full": "inertia: translational"}),
    ("no inertia (overdamped flow)", {"inertia: full": "inertia: none"}),
    ("inextensible (no P^2/2S)", {"extensible: true": "extensible: false"}),
    ("viscous damping only", {DEFAULT_DAMPING: "damping: {viscous: 0.3, kelvin_voigt: 0.0}"}),
    ("Kelvin-Voigt only (eta = 0.05)", {DEFAULT_DAMPING:
                                        "damping: {viscous: 0.0, kelvin_voigt: 0.05}"}),
]


def variant(text, edits):
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    return loads(text.replace("numerics: {integrator: cvode}",
                              "numerics: {integrator: cvode, error_estimate: false}"),
                 str(FLAGSHIP))


def main():
    text = load(FLAGSHIP).text
    rows = []
    for name, edits in VARIANTS:
        sim = dynamics.simulate(variant(text, edits))
        rows.append((name, sim))
    base = rows[0][1]
    print(__doc__.splitlines()[0])
    print(f"{'model':32s} {'wall [s]':>8s} {'steps':>6s} {'snap alpha':>10s} "
          f"{'fold alpha':>10s} {'max|dthL|':>9s} {'off-snap':>9s} {'settled':>8s}")
    for name, sim in rows:
        r = sim.result
        snap = sim.snaps[0] if sim.snaps else None
        tr = sim.tracks.get(snap["branch_from"]) if snap else None
        fold = tr.fold["alpha_deg"] if tr is not None and tr.fold else np.nan
        d = np.abs(r.theta_L - base.result.theta_L)
        away = np.ones_like(d, dtype=bool)
        for s in (snap, base.snaps[0] if base.snaps else None):
            if s is not None:
                away &= np.abs(r.tau - s["tau"]) > 20.0
        settle = sim.settle["tau"] if sim.settle else np.nan
        print(f"{name:32s} {r.wall_time:8.3f} {r.n_steps:6d} "
              f"{snap['alpha_deg'] if snap else np.nan:10.3f} {fold:10.3f} {d.max():9.2e} "
              f"{d[away].max():9.2e} {settle:8.1f}")


if __name__ == "__main__":
    main()
