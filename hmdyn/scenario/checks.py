"""Each analysis's own checks of its keys, and the rules they share (the one-line refusal, a
P* window, the angles).

:func:`hmdyn.scenario.loads` runs the analysis's checks (:data:`VALIDATORS`) after the schema
and the paths, so every entry point (``hmdyn check``, ``hmdyn run``, ``hmdyn.load``,
``Scenario.replace``, every sweep cell) makes them before any work and before the pre-flight.
They live with the scenario, not with the analyses, because they are rules of the scenario's
keys: the loader calls them without reaching up to the computations. Each analysis module
names its own as ``hmdyn.analyses.<name>.validate``.
"""

from __future__ import annotations

import math

from ..errors import ScenarioError, one_line
from ..model.labels import paper_label
from .yamlread import excerpt

__all__ = ["refuse", "angles_given", "field_window", "uniform_beam", "labels_of_beam",
           "VALIDATORS", "branches", "fold_locus", "family", "dynamics", "verify",
           "critical_points"]


def refuse(sc, path: str, msg: str):
    """Raise the one-line :class:`~hmdyn.errors.ScenarioError` ``<file>: <key path>: <msg>``
    (the form of every scenario message)."""
    raise ScenarioError(one_line(f"{sc.source}: {path}: {msg}"))


def angles_given(sc) -> None:
    """``field.alpha_deg`` must be given (the static analyses trace at its angles)."""
    if not sc.alphas_deg:
        refuse(sc, "field.alpha_deg", "missing required key")


def field_window(sc, open_ended: bool = False) -> None:
    """The field of a static analysis over a P* window (branches, family, verify): one of
    ``field.pstar``, ``field.P`` or ``beam.physical.Ba`` (none when ``open_ended``: a family
    that stops at a fraction of its limit), its upper end finite and > 0, and the angles."""
    f = sc.data.get("field", {})
    if f.get("pstar") and f.get("P"):
        refuse(sc, "field", "give only one of pstar, P")
    has_field = f.get("pstar") or f.get("P") or (sc.physical and sc.physical.Ba)
    if not has_field and not open_ended:
        refuse(sc, "field.pstar", "missing: give pstar, P, or beam.physical.Ba"
               + (" (or family.stop_fraction)" if sc.analysis == "family" else ""))
    angles_given(sc)
    if not has_field:
        return
    hi = sc.pstar_window()[1]
    if not hi > 0:
        refuse(sc, "field.pstar", f"the upper end must be > 0 (got {hi:g})")
    if not math.isfinite(hi):
        where = "field.P" if f.get("P") else "field.pstar" if f.get("pstar") else "beam.physical"
        refuse(sc, where, f"gives P* = {hi:g} (allowed: a finite number)")


def uniform_beam(sc) -> None:
    """Analyses built on the paper's uniform beam (its B2/B3 families, the pitchfork families of
    Eq. 26 that the fold loci follow) refuse a programmed magnetization."""
    if not sc.beam.uniform:
        refuse(sc, "beam.magnetization", f"analysis {sc.analysis} follows the uniformly "
               "magnetized beam's branches (B2, B3 and the pitchfork families of Eq. 26); for a "
               "programmed magnetization use analysis branches or verify (its folds are under "
               "/folds), or remove beam.magnetization")


def labels_of_beam(sc, path: str, labels) -> None:
    """Branch labels of the beam's own scheme: B1..B9 for the uniform beam, labels by birth
    (R, F<k>a/b, P<k>+/-) for a programmed magnetization (docs/physics.md)."""
    for lab in labels or ():
        if paper_label(lab) != sc.beam.uniform:
            want = ("B1..B9" if sc.beam.uniform else
                    "R, F<k>a, F<k>b, P<k>+, P<k>-: a programmed magnetization's branches are "
                    "named by birth")
            refuse(sc, path, f"{lab} is not a label of this beam (allowed: {want})")


# ---------------------------------------------------------------------------------------------
# each analysis's checks (hmdyn.analyses.<name>.validate is its function here)
def branches(sc) -> None:
    """A P* window and the angles (:func:`~hmdyn.scenario.checks.field_window`); the labels of
    ``branches`` are the beam's (:func:`labels_of_beam`)."""
    field_window(sc)
    labels_of_beam(sc, "branches", sc.get("branches"))


def fold_locus(sc) -> None:
    """The angles, each in (0, 180] deg (the locus is continued from the pitchfork at 180);
    the uniform beam."""
    uniform_beam(sc)
    angles_given(sc)
    bad = [x for x in sc.alphas_deg if not 0.0 < x <= 180.0]
    if bad:
        refuse(sc, "field.alpha_deg", f"{bad[0]:g} is out of range (allowed: 0 < alpha <= 180)")


def family(sc) -> None:
    """A P* window (none with ``family.stop_fraction``) and the angles; one angle with
    ``family.slenderness``; the uniform beam."""
    uniform_beam(sc)
    field_window(sc, open_ended=sc.family.stop_fraction > 0)
    if sc.family.slenderness and len(sc.alphas_deg) != 1:
        refuse(sc, "field.alpha_deg", "with family.slenderness give one angle")


def dynamics(sc) -> None:
    """A field program; exactly one start (``initial``); an accuracy target instead of N and
    tolerances, and one the work-precision study validated; damping where the model has no
    inertia. (The pre-flight reads the file of ``initial.from``.)"""
    if not sc.field.program and not sc.field.table:
        refuse(sc, "field.program", "missing required key (a list of {tau, alpha_deg, pstar}; "
               "or field.table, a CSV file)")
    _check_drive(sc)
    ini = sc.data["initial"]
    given = [k for k in ("branch", "imperfection", "from") if ini.get(k) is not None]
    if len(given) != 1:
        refuse(sc, "initial", "give exactly one of branch, imperfection, from"
               + (f" (got {', '.join(given)})" if given else ""))
    if given[0] != "branch" and (ini.get("alpha_deg") is not None or
                                 ini.get("pstar") is not None):
        refuse(sc, "initial", "alpha_deg and pstar go with initial.branch only")
    labels_of_beam(sc, "initial.branch", [ini["branch"]] if ini.get("branch") else ())
    _check_accuracy(sc)
    dmp = sc.model.damping
    if sc.model.inertia == "none" and dmp.viscous <= 0 and dmp.kelvin_voigt <= 0:
        refuse(sc, "model.damping.viscous", "inertia: none (overdamped) needs viscous > 0")


def _check_drive(sc) -> None:
    """``field.table`` instead of ``field.program``, never with ``field.oscillation``; an
    oscillation that starts before the program ends and whose P* amplitude leaves P* >= 0."""
    f = sc.field
    if f.table and f.program:
        refuse(sc, "field.table", "give field.program or field.table, not both")
    osc = f.oscillation
    if osc is None:
        return
    if f.table:
        refuse(sc, "field.oscillation", "goes with field.program, not with field.table (add "
               "the oscillation to the table's columns)")
    end = f.program[-1].tau
    if not osc.start < end:
        key = "start_s" if "start_s" in osc.si else "start"
        refuse(sc, f"field.oscillation.{key}", f"the drive starts at tau = {osc.start:g}, not "
               f"before the program ends (tau = {end:g}; allowed: start < the last breakpoint)")
    low = min(b.pstar for b in f.program)
    if osc.pstar > low:
        key = next((k for k in ("Ba_T", "Ba_mT") if k in osc.si), "pstar")
        refuse(sc, f"field.oscillation.{key}", f"gives an amplitude P* = {osc.pstar:g} above "
               f"the program's smallest P* ({low:g}): P* would turn negative (allowed: an "
               "amplitude up to the smallest P* of field.program)")


def _check_accuracy(sc) -> None:
    """``numerics.accuracy`` chooses N, rtol and atol (hmdyn.dynamics.accuracy.PRESETS):
    neither given with it, nor a target tighter than the presets."""
    num = sc.numerics
    if num.accuracy is None:
        return
    from ..dynamics.accuracy import PRESETS

    both = [k for k in ("N", "rtol", "atol") if getattr(num, k) is not None]
    if both:
        refuse(sc, "numerics.accuracy", f"chooses N, rtol and atol; remove numerics.{both[0]} "
               "or numerics.accuracy")
    lo = min(PRESETS[num.integrator])
    if num.accuracy < lo * (1 - 1e-12):
        refuse(sc, "numerics.accuracy", f"{num.accuracy:g} is tighter than the work-precision "
               f"study validated for {num.integrator} (allowed: {lo:g} .. 0.1); give numerics "
               "N, rtol and atol yourself")


def verify(sc) -> None:
    """A P* window and the angles, and every ``verify.pstar`` inside the window."""
    field_window(sc)
    if sc.verify.pstar:
        hi = sc.pstar_window()[1]
        out = [x for x in sc.verify.pstar if not 0 < x <= hi]
        if out:
            refuse(sc, "verify.pstar", f"{out[0]:g} is outside the diagram's window (allowed: "
                   f"0 < P* <= {hi:g}, the upper end of field.pstar)")


def critical_points(sc) -> None:
    """One angle (any: it is taken modulo 360 deg, and 180 < alpha < 360 mirrors
    360 - alpha); the uniform beam."""
    uniform_beam(sc)
    angles_given(sc)
    if len(sc.alphas_deg) != 1:
        refuse(sc, "field.alpha_deg", f"{excerpt(list(sc.alphas_deg))} is not allowed "
               "(allowed: one angle; the first fold over several angles is analysis "
               "fold_locus)")


#: analysis name -> its checks (tests/test_structure.py holds it to hmdyn.registry.REGISTRY)
VALIDATORS = {"branches": branches, "fold_locus": fold_locus, "family": family,
              "dynamics": dynamics, "verify": verify, "critical_points": critical_points}
