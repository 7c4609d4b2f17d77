"""Stability verified by perturbation: perturb an equilibrium, integrate, measure, compare.

Three independent verdicts for each static equilibrium at a fixed field:

1. the Hessian flag of the statics: the smallest eigenvalue of the second variation;
2. the linearised dynamics: the rightmost eigenvalue of ``lambda^2 M + lambda C + K`` (mass
   operator, damping, stiffness of the semi-discrete Eq. 16b at that equilibrium);
3. the nonlinear dynamics: small perturbations (the lowest modes of the second variation and a
   smooth random shape) integrated at the fixed field, classified as *returns* (with the measured
   decay rate) or *departs* (with the measured growth rate and the branch it ends on).

Near a fold the rates go to zero; equilibria whose predicted rate is within :data:`MARGIN` of zero
are reported as marginal and not counted as disagreements.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .. import statics
from ..model.cheb import BeamGrid, grid_for, grid_of
from ..model.physics import Beam, deg_text, pstar_to_P
from .events import running_max

__all__ = ["MARGIN", "Verdict", "predicted_rate", "perturbation_shapes", "verify_equilibrium",
           "verify_field"]

#: |predicted rate| below this (1/tau) counts as marginal (at or next to a fold)
MARGIN = 2e-3


@dataclass
class Verdict:
    """The evidence about one equilibrium (one row of the verify table)."""

    branch: str
    alpha_deg: float
    pstar: float
    theta_L: float
    min_eig: float
    hessian_stable: bool
    predicted_rate: float
    perturbation: str  # "returns" | "departs"
    rate: float
    ends_on: str
    #: per perturbation: (shape, verdict, rate, ends_on, final distance from the equilibrium)
    trials: list = field(default_factory=list)

    @property
    def marginal(self) -> bool:
        return abs(self.predicted_rate) < MARGIN

    @property
    def agree(self) -> bool:
        """Perturbation, linearisation and Hessian tell the same story (or it is marginal)."""
        if self.marginal:
            return True
        lin = self.predicted_rate < 0
        return lin == self.hessian_stable == (self.perturbation == "returns")

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("trials")
        return d


def predicted_rate(model, theta_int, P: float, alpha: float) -> float:
    """Rightmost real part of the eigenvalues of the linearised damped dynamics.

    ``M x'' + C x' + K x = 0`` with M the mass operator, C the damping and K = -dF/dtheta, via the
    companion matrix ``[[0, I], [-M^-1 K, -M^-1 C]]``. For ``inertia = "none"``:
    eigenvalues of ``-C^-1 K`` (:meth:`hmdyn.model.beam_model.BeamModel.damped_eigenvalues`).
    """
    return float(np.max(model.damped_eigenvalues(theta_int, P, alpha).real))


def perturbation_shapes(sys_: statics.Collocation, u, P: float, n_modes: int = 2, seed: int = 0):
    """``[(name, shape_int), ...]``: the lowest modes of the second variation and a smooth
    random shape, each scaled to a unit largest nodal value, signed so that the tip angle is
    positive (or, when the tip is a node, the largest value). The sign matters: an
    eigenvector's sign is whatever LAPACK returns, which differs between BLAS kernels, and a
    perturbation of an unstable equilibrium ends on one side or the other by its sign."""
    H = -sys_.G_u(u, P)
    ev, V = np.linalg.eig(H)
    order = np.argsort(ev.real)
    out = []
    grid = sys_.grid
    for k in order[:n_modes]:
        v = V[:, k].real
        out.append((f"mode{len(out) + 1}", v))
    rng = np.random.default_rng(seed)
    z = grid.interior(grid.zeta)
    c = rng.normal(size=4) / np.arange(1, 5) ** 2  # smooth: energy falls with the mode number
    out.append(("random", sum(ck * np.sin((2 * k + 1) * np.pi * z / 2) for k, ck in enumerate(c))))
    scaled = []
    for name, v in out:
        full = grid.full(v)
        s = np.max(np.abs(full))
        lead = full[-1] if abs(full[-1]) > 1e-6 * s else full[np.argmax(np.abs(full))]
        scaled.append((name, v / (np.copysign(s, lead)) if s > 0 else v))
    return scaled


def _rate(tau, amp, lo, hi):
    """Slope of log(amp) over the samples with amplitude in [lo, hi] (least squares)."""
    sel = (amp > lo) & (amp < hi)
    if np.count_nonzero(sel) < 4:
        return np.nan
    return float(np.polyfit(tau[sel], np.log(amp[sel]), 1)[0])


def verify_equilibrium(model, label: str, theta_int, alpha_deg: float, pstar: float, *,
                       amplitude: float = 1e-4, tau_max: float = 150.0, every: float = 0.25,
                       known=None) -> Verdict:
    """Perturb one equilibrium of ``model`` (on its own grid) and classify what happens.

    ``known``: the labelled equilibria at this field (:func:`hmdyn.statics.equilibria`), to name
    the branch a departing run ends on; computed when not given.
    """
    from .field import FieldProgram
    from .integrate import SolverOptions, integrate

    beam: Beam = model.beam
    grid: BeamGrid = model.grid
    P, a = pstar_to_P(pstar, beam.S), np.radians(alpha_deg)
    sys_ = statics.Collocation(beam, grid, alpha=a)
    u = statics.newton(sys_, theta_int, P)
    me, _ = statics.stability(sys_, u, P)
    lam = predicted_rate(model, u, P, a)
    prog = FieldProgram.constant(alpha_deg, pstar)
    # sample the linear regime finely (0.4 of the predicted e-folding time at most), and run
    # long enough to decay by e^-25 or, departing, to settle on another branch
    period = 2.0 * np.pi / max(1.0, _omega1(model, u, P, a))
    every = min(every, 0.4 / max(abs(lam), 1e-3), period / 12.0)
    tau_max = min(tau_max, 80.0 if lam > 0 else 25.0 / max(abs(lam), 1e-3))
    trials = []
    for name, shape in perturbation_shapes(sys_, u, P):
        res = integrate(model, prog, u + amplitude * shape, tau_end=tau_max, every=every,
                        options=SolverOptions(rtol=1e-8, atol=1e-11))
        d = np.max(np.abs(res.theta - grid.full(u)), axis=1)
        t = res.tau
        if d.max() > 100 * amplitude:  # departs: growth rate while still small (linear regime)
            r = _rate(t, d, 3 * amplitude, 50 * amplitude)
            if known is None:
                known = statics.equilibria(beam, alpha_deg, pstar)
            lab = _nearest(known, res.theta[-1], grid)
            trials.append((name, "departs", r, lab, float(d[-1])))
        else:  # returns (or lingers): decay rate of the oscillation envelope
            env = running_max(d, t, 2.0 * period)  # +- one period
            # fit the decay above the floor the run ends on (solver tolerance), not the floor
            floor = float(np.median(env[int(0.8 * len(env)):]))
            r = _rate(t, env, max(1e-3 * amplitude, 30.0 * floor), 0.3 * amplitude)
            trials.append((name, "returns" if d[-1] < amplitude else "departs", r, label,
                           float(d[-1])))
    departs = [x for x in trials if x[1] == "departs"]
    if departs:
        best = max(departs, key=lambda x: -np.inf if np.isnan(x[2]) else x[2])
        verdict, rate, ends = "departs", best[2], best[3]
    else:
        rates = [x[2] for x in trials if np.isfinite(x[2])]
        verdict, rate, ends = "returns", (max(rates) if rates else np.nan), label
    return Verdict(label, alpha_deg, pstar, float(grid.E[-1] @ u), me, bool(me > 0),
                   lam, verdict, float(rate), ends, trials)


def _nearest(known, theta_full, grid: BeamGrid) -> str:
    """Label of the known equilibrium closest (max nodal difference) to a state on ``grid``."""
    best, dist = "", np.inf
    for lab, th in known:
        other = BeamGrid(len(th) // grid.K - 1, grid.breaks)  # the statics' grid
        d = float(np.max(np.abs(grid.interp(theta_full, other.zeta) - th)))
        if d < dist:
            best, dist = lab, d
    return best


def _omega1(model, u, P, a):
    try:
        w = model.frequencies(u, P, a)
        w = w[np.isfinite(w) & (w > 0)]
        return float(w[0]) if w.size else 1.0
    except Exception:  # noqa: BLE001 - an unstable equilibrium has imaginary "frequencies"
        return 1.0


def verify_field(beam: Beam, alpha_deg: float, pstar: float, *, N: int = 16,
                 amplitude: float = 1e-4, tau_max: float = 150.0, model_kw=None) -> list[Verdict]:
    """Every equilibrium at one field, each verified by perturbation."""
    from ..model.beam_model import BeamModel

    model = BeamModel(beam, grid_for(beam, N), **(model_kw or {}))
    out = []
    z = model.grid.zeta
    known = statics.equilibria(beam, alpha_deg, pstar)
    for label, th in known:
        th_N = grid_of(beam, len(th)).interp(th, z)
        out.append(verify_equilibrium(model, label, model.grid.interior(th_N), alpha_deg, pstar,
                                      amplitude=amplitude, tau_max=tau_max, known=known))
    return out


def verify_diagram(diagram, *, samples: int = 3, pstars=None, N: int = 16,
                   amplitude: float = 1e-4, say=None) -> list[Verdict]:
    """Verify points along every branch of a :class:`~hmdyn.statics.BranchDiagram`.

    ``samples`` points per branch, evenly in P* between 5 % and 95 % of its span (clear of the
    fold it is born in, where the rates vanish); or, with ``pstars``, every branch at each of
    those P*. At each sample the equilibria of that field (:func:`hmdyn.statics.equilibria`,
    checked against shooting) must give the sample the same label, else
    :class:`~hmdyn.statics.ContinuationError`.
    """
    from ..model.beam_model import BeamModel

    beam = diagram.beam
    model = BeamModel(beam, grid_for(beam, N))
    z = model.grid.zeta
    src = grid_for(beam, diagram.N)
    known_at: dict[float, list] = {}
    out = []
    for lab in diagram.labels():
        b = diagram.branches[lab]
        ps = b.pstar
        lo, hi = float(ps.min()), float(ps.max())
        targets = (list(pstars) if pstars is not None else
                   list(lo + (hi - lo) * np.linspace(0.05, 0.95, samples)))
        for p in targets:
            if not lo < p <= hi:
                continue
            k = int(np.argmin(np.abs(ps - p)))
            p = float(ps[k])  # a traced point: its shape is an exact equilibrium
            if p <= 0:
                continue
            if say:
                say(f"verifying {lab} at P* = {p:.5g}")
            known = known_at.setdefault(p, statics.equilibria(beam, diagram.alpha_deg, p,
                                                              N=diagram.N))
            # the sample must be the equilibrium of the same label in the (shooting-checked)
            # diagram of this field: a branch that changed its name between the two is refused
            lab_k, dist = min(((lk, float(np.max(np.abs(t - b.theta[k])))) for lk, t in known),
                              key=lambda x: x[1], default=("", np.inf))
            if lab_k != lab or dist > 1e-6:
                raise statics.ContinuationError(
                    f"{lab} at alpha = {deg_text(diagram.alpha_deg)} deg, P* = {p:.6g} "
                    f"is {lab_k or 'no equilibrium'} in the diagram of that field (distance "
                    f"{dist:.2g} rad); try a larger N")
            th = src.interp(b.theta[k], z)
            out.append(verify_equilibrium(model, lab, model.grid.interior(th), diagram.alpha_deg, p,
                                          amplitude=amplitude, known=known))
    return out
