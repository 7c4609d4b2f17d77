"""``analysis: verify``: the branch diagram, and its stability labels checked by perturbation
(each sampled equilibrium is perturbed and integrated; hmdyn.dynamics.perturbation).

File layout: the branch diagram as for :mod:`hmdyn.analyses.branches`, plus
``/verify/{branch, alpha_deg, pstar, theta_L, min_eig, hessian_stable, predicted_rate,
perturbation, rate, ends_on, agree, marginal}``: one row per perturbed equilibrium (attribute
``margin``). Root attributes as for branches (``wall_time``).
"""

from __future__ import annotations

from .. import statics
from ..dynamics import perturbation as stability
from ..dynamics.integrate import IntegrationError
from ..model.physics import deg_text, pstar_to_P
from ..results import io
from ..scenario.checks import verify as validate  # its keys' checks, run by the loader
from ..scenario.scenario_type import Scenario
from ._static import (
    WALL_TIME,
    N_of,
    beam_groups,
    check_resolution,
    diagrams_tree,
    guarded,
    root_attrs,
)
from .dynamic_run import rehint, scenario_hint

__all__ = ["validate", "compute", "check", "figures", "WALL_TIME", "at_field", "FIELD_N"]

#: Chebyshev degree of :func:`at_field` when ``numerics.N`` is not given
FIELD_N = 16



def compute(sc: Scenario, say=None):
    """The diagram and the verdicts' tree, and the summary lines (the verdict table)."""
    return guarded(_compute, sc, say or (lambda msg: None))


def _compute(sc: Scenario, say):
    lo, hi = sc.pstar_window()
    ver = sc.verify
    diags, rows, summary = [], [], []
    N = N_of(sc, pstar_to_P(hi, sc.beam.S))
    for a in sc.alphas_deg:
        say(f"branch diagram at alpha = {deg_text(a)} deg")
        d = statics.branch_diagram(sc.beam, a, hi, N=N)
        diags.append(d)
        try:
            rows += stability.verify_diagram(d, samples=ver.samples, amplitude=ver.amplitude,
                                             pstars=ver.pstar, say=say)
        except IntegrationError as exc:  # hints in this scenario's keys
            raise rehint(exc, scenario_hint(exc.status, sc)) from None
    summary.append(f"stability by perturbation (amplitude {ver.amplitude:g} rad), marginal "
                   f"when |predicted rate| < {stability.MARGIN:g}:")
    summary.append(f"  {'alpha':>6s} {'P*':>9s} {'branch':6s} {'min_eig':>9s} {'predicted':>10s} "
                   f"{'perturbation':>12s} {'rate':>9s} {'ends on':>7s} agree")
    for v in rows:
        agree = "marginal" if v.marginal else "yes" if v.agree else "NO"
        summary.append(f"  {deg_text(v.alpha_deg):>6s} {v.pstar:9.5f} {v.branch:6s} "
                       f"{v.min_eig:9.3g} {v.predicted_rate:+10.4g} {v.perturbation:>12s} "
                       f"{v.rate:+9.4g} {v.ends_on:>7s} {agree}")
    bad = [v for v in rows if not v.agree]
    summary.append(f"  disagreements: {len(bad)} of {len(rows)}"
                   + "".join(f"; {v.branch} at alpha {deg_text(v.alpha_deg)}, P* {v.pstar:.5g}"
                             for v in bad))
    tree = diagrams_tree(diags)
    tree.setdefault("@attrs", {}).update(root_attrs(sc))
    tree["verify"] = io.verify_tree(rows, stability.MARGIN)
    tree.update(beam_groups(sc.beam, N))
    return tree, summary


def at_field(sc: Scenario):
    """Every equilibrium at the scenario's one field (``field.alpha_deg``, the upper end of
    ``field.pstar``) perturbed by ``verify.amplitude`` and integrated
    (:func:`hmdyn.dynamics.perturbation.verify_field`, at ``numerics.N`` or :data:`FIELD_N`): what
    ``hmdyn verify`` prints. Integration failures keep the integrator's own hint."""
    lo, hi = sc.pstar_window()
    return stability.verify_field(sc.beam, sc.alphas_deg[0], hi,
                                  N=int(sc.numerics.N or FIELD_N),
                                  amplitude=sc.verify.amplitude)


def check(sc: Scenario, tree: dict, say=None) -> None:
    """An explicit ``numerics.N`` must resolve the diagram."""
    check_resolution(sc, tree, _compute, say)


def figures(tree: dict, which, sc: Scenario) -> dict:
    """``{"verified": Figure}``: the diagram with the verdicts marked."""
    from ..results import plots

    return {w: plots.plot_verify(tree, sc.output.axis) for w in which}
