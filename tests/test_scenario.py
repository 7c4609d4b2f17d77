"""Scenario validation: every shipped scenario checks, and mistakes name file, key and fix."""

import re
from pathlib import Path

import pytest

from hmdyn.scenario import ScenarioError, describe_keys, load, loads
from hmdyn.sweep import is_sweep

#: the shipped scenarios (sweeps of them are checked in test_sweep.py)
SCENARIOS = [p for p in sorted((Path(__file__).parent.parent / "scenarios").glob("*.yaml"))
             if not is_sweep(p)]
BASE = "analysis: branches\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: 0.02}\n"


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_shipped_scenario_is_valid(path):
    sc = load(path)
    assert sc.name == path.stem and sc.text == path.read_text()


def test_there_is_a_scenario_per_paper_figure():
    names = {p.stem.split("_")[0] for p in SCENARIOS}
    for fig in ("fig2", "fig3", "fig4ab", "fig4c", "fig5", "fig6", "fig7", "fig8", "fig9",
                "fig10"):
        assert fig in names


@pytest.mark.parametrize("text, expected", [
    ("analysis: branches\nbeam: {slendernes: 20.5}\n",
     "x.yaml: beam.slendernes: unknown key; did you mean slenderness?"),
    ("analysis: branchs\n", "x.yaml: analysis: 'branchs' is not allowed; did you mean branches?"),
    (BASE + "numerics: {N: 2}\n", "x.yaml: numerics.N: 2 is out of range (allowed: >= 4, <= 512)"),
    (BASE + "numerics: {integrator: ida}\n",
     "x.yaml: numerics.integrator: not used by analysis 'branches'"),
    (BASE + "output: {plots: [theta_l]}\n",
     "x.yaml: output.plots[0]: 'theta_l' is not allowed; did you mean theta_L?"),
    ("analysis: branches\nbeam: {S: 5043, slenderness: 3}\nfield: {alpha_deg: 1, pstar: 1}\n",
     "x.yaml: beam: give exactly one of slenderness, S, physical (got slenderness, S)"),
    ("analysis: branches\nbeam: {slenderness: 20.5, extensible: yes please}\n",
     "x.yaml: beam.extensible: 'yes please' is not allowed (allowed: true, false)"),
    ("analysis: [1\n", "x.yaml: YAML syntax error at line 2"),
    ("beam: {S: 3}\n", "x.yaml: analysis: missing required key (allowed: branches"),
    ("analysis: branches\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 170, pstar: -1}\n",
     "x.yaml: field.pstar: the upper end must be > 0"),
    ("schema: 2\n" + BASE, "x.yaml: schema: 2 is not allowed (allowed: 1)"),
])
def test_mistakes_give_one_line_with_key_path(text, expected):
    with pytest.raises(ScenarioError) as e:
        loads(text, "x.yaml")
    msg = str(e.value)
    assert msg.startswith(expected), msg
    assert "\n" not in msg


def test_yaml12_floats_and_physical_units():
    sc = loads("analysis: branches\nbeam:\n  physical: {L: 17.3e-3, h: 0.84e-3, G: 101e3, "
               "Br: 0.143, Ba: 10e-3, rho: 1700}\nfield: {alpha_deg: 170}\n", "p.yaml")
    # each closed form evaluated in another order than hmdyn's: a few roundings (1e-14; the
    # default 1e-6 of pytest.approx stood here)
    assert sc.beam.slenderness == pytest.approx(17.3 / 0.84, rel=1e-14)
    # S = A L^2 / I = 12 (L/h)^2 for a rectangle (Eq. 15): 5090.0
    assert sc.beam.S == pytest.approx(12 * (17.3 / 0.84) ** 2, rel=1e-12)
    # P* = Br Ba / (G mu0) = 0.01127 (Eq. 15), mu0 = 4 pi 1e-7
    assert sc.pstar_window()[1] == pytest.approx(
        0.143 * 0.01 / (101e3 * 4e-7 * 3.141592653589793), rel=1e-14)
    # t = tau sqrt(rho A L^4 / (E I)) = tau L^2 sqrt(12 rho / (E h^2))  (Eq. 15)
    assert sc.physical.time_scale == pytest.approx(
        17.3e-3**2 * (12 * 1700 / (3 * 101e3 * 0.84e-3**2)) ** 0.5, rel=1e-14)


def test_defaults_are_filled_and_documented():
    sc = loads(BASE, "d.yaml")
    assert sc.name == "d" and sc.get("numerics.N") is None
    assert sc.get("beam.extensible") is True and sc.get("schema") == 1
    rows = describe_keys()
    paths = {r[0] for r in rows}
    for key in ("beam.slenderness", "field.program", "initial.branch", "model.damping.viscous",
                "numerics.integrator", "output.every"):
        assert key in paths
    assert all(r[3] for r in rows)  # every key has a meaning


def test_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load(tmp_path / "nope.yaml")


def test_typed_breakpoints_carry_both_units():
    """A breakpoint given in P keeps P and gets P* = 3 P / S; one given in P* keeps P* and gets
    P = S P* / 3 (Eq. 15, S = 12 (L/h)^2 written out here); angles in radians beside degrees.
    Tolerance: one rounding of each product (the closed form is evaluated in another order)."""
    S = 12.0 * 20.5 * 20.5
    sc = loads("analysis: dynamics\nbeam: {slenderness: 20.5}\ninitial: {branch: B3}\n"
               "field:\n  program:\n    - {tau: 0, alpha_deg: 130, pstar: 0.004}\n"
               "    - {tau: 200, alpha_deg: 90, P: 7.0}\n")
    b0, b1 = sc.field.program[:2]
    assert b0.pstar == 0.004 and b0.P == pytest.approx(S * 0.004 / 3, rel=2e-16)
    assert b1.P == 7.0 and b1.pstar == pytest.approx(3 * 7.0 / S, rel=2e-16)
    assert b1.alpha == pytest.approx(3.141592653589793 / 2, rel=2e-16)
    assert sc.beam.S == pytest.approx(S, rel=2e-16)
    assert [p["pstar"] for p in sc.program()] == [b.pstar for b in sc.field.program]


def test_typed_sections_take_the_schema_defaults(make_scene):
    """A scene that leaves damping, gif and limits out reads the schema's defaults through the
    typed sections (the schema is the one place they are stated)."""
    from hmdyn.scenario import DEFAULT_DAMPING, key

    sc = make_scene(numerics__N=12)
    assert (sc.model.damping.viscous, sc.model.damping.kelvin_voigt) == DEFAULT_DAMPING
    assert sc.model.inertia == key("model.inertia").default
    for k in ("enabled", "frames", "fps", "dpi", "warp", "inset"):
        assert getattr(sc.output.gif, k) == key(f"output.gif.{k}").default
    assert sc.limits.memory_gib == key("limits.memory_gib").default
    assert sc.numerics.N == 12 and sc.numerics.rtol is None  # given; left to the analysis
    # the start on B3 is the program's first breakpoint when initial gives no field
    assert (sc.initial.branch, sc.initial.alpha_deg, sc.initial.pstar) == ("B3", 130.0, 0.004)
    assert sc.family is None and sc.verify is None  # sections of other analyses


def test_typed_sections_follow_replace_and_pickle(make_scene):
    """replace() and a changed key tree rebuild the typed sections; a pickled scenario keeps
    them."""
    import dataclasses
    import pickle

    from hmdyn.analyses._static import with_N

    sc = make_scene(model__damping__viscous=1.5, **{"output.gif.enabled": False})
    assert sc.model.damping.viscous == 1.5 and sc.output.gif.enabled is False
    assert sc.get("model.damping.viscous") == 1.5
    back = pickle.loads(pickle.dumps(sc))
    assert back == sc and back.model == sc.model and back.field == sc.field
    assert with_N(sc, 20).numerics.N == 20
    assert dataclasses.replace(sc).numerics == sc.numerics


def test_typed_family_and_verify_sections():
    fam = loads("analysis: family\nbeam: {slenderness: 20.5}\nfield: {alpha_deg: 90, P: 5}\n"
                "family: {slenderness: [10, 20], branch: B2}\n")
    assert fam.family.slenderness == (10.0, 20.0) and fam.family.branch == "B2"
    assert fam.field.window == "P" and fam.field.alpha_deg == (90.0,)
    ver = loads(BASE.replace("branches", "verify") + "verify: {pstar: [0.01]}\n")
    assert ver.verify.pstar == (0.01,) and ver.field.window == "pstar"
    assert ver.verify.amplitude == 1e-4  # the schema's default (scenario.SCHEMA)


def test_sections_are_frozen():
    """A Scenario and every typed section of it are immutable (a run is a function of its
    scenario; Scenario.replace makes a new one): assigning to any field raises."""
    import dataclasses

    sections = []
    for name in ("ramp_alpha", "critical_points_alpha170", "verify_alpha170",
                 "fig9_b3_family"):
        sc = load(Path(__file__).parent.parent / "scenarios" / f"{name}.yaml")
        sections += [v for v in vars(sc).values() if dataclasses.is_dataclass(v)]
    sections += [v for s in list(sections) for v in vars(s).values()
                 if dataclasses.is_dataclass(v)]
    kinds = {type(s).__name__ for s in sections}
    assert {"Initial", "Model", "Output", "CriticalPoints", "Damping", "Gif"} <= kinds, kinds
    for s in sections:
        name = dataclasses.fields(s)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(s, name, getattr(s, name))


def test_a_branch_start_takes_the_field_given_else_the_program_s_first():
    """initial.branch starts on that branch at initial.alpha_deg / initial.pstar when given,
    else at the first breakpoint's field (docs/scenarios.md)."""
    text = ("analysis: dynamics\nbeam: {slenderness: 20.5}\nfield: {program: [{tau: 0, "
            "alpha_deg: 130, pstar: 0.004}, {tau: 10, alpha_deg: 120, pstar: 0.004}]}\n")
    given = loads(text + "initial: {branch: B3, alpha_deg: 150, pstar: 0.005}\n", "x.yaml")
    assert (given.initial.alpha_deg, given.initial.pstar) == (150.0, 0.005)
    first = loads(text + "initial: {branch: B3}\n", "x.yaml")
    assert (first.initial.alpha_deg, first.initial.pstar) == (130.0, 0.004)


def test_the_field_sections_convert_their_units():
    """A field in mT is P* = |B0r| |Ba| / (G mu0) with Ba in tesla (Sec. 3; G = E / 3,
    incompressible): 15 mT of a Br = 0.1 T, E = 0.9 MPa beam is P* = 0.1 * 0.015 / (3e5 mu0)
    = 0.0039789 (to round-off, measured 0); an oscillation's period is 1 / frequency (0.25
    cycles per tau: 4 tau); a breakpoint, like every section, cannot be assigned to."""
    import dataclasses
    import math

    sc = loads("analysis: dynamics\ninitial: {branch: B2}\n"
               "beam: {physical: {L: 0.0205, h: 0.001, E: 900000.0, Br: 0.1, rho: 1100.0}}\n"
               "field:\n  program:\n    - {tau: 0, alpha_deg: 120, Ba_mT: 15}\n"
               "    - {tau: 10, alpha_deg: 120, Ba_mT: 15}\n"
               "  oscillation: {alpha_deg: 0.5, frequency: 0.25}\n")
    want = 0.1 * 0.015 / (3e5 * 4e-7 * math.pi)
    assert want == pytest.approx(0.0039789, rel=1e-5)
    assert sc.field.program[0].pstar == pytest.approx(want, rel=1e-15)
    assert sc.field.oscillation.period == 4.0
    assert sc.field.oscillation.start == 0.0  # docs/scenarios.md: the drive starts at tau 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.field.program[0].tau = 1.0


@pytest.mark.parametrize("path, edge, beyond", [
    # a GIF stores each frame's delay in hundredths of a second: 100 fps at most
    ("output.gif.fps", 100.0, 100.5),
    ("output.gif.fps", 0.01, 0.005),
    # an animation has two frames at least
    ("output.gif.frames", 2, 1),
    # an amplitude and the drive's start (tau = 0 is the program's start) may be zero
    ("field.oscillation.alpha_deg", 0.0, -0.5),
    ("field.oscillation.start", 0.0, -0.5),
])
def test_bounds_with_a_physical_reason_hold_at_their_edge(path, edge, beyond):
    """The bounds of keys that have a reason outside the code (docs/scenarios.md gives them;
    tests/test_cli.py::test_docs_key_table_is_current holds the whole table to the schema):
    the edge itself is accepted, a value beyond it refused with the key path named."""
    from scenes import make_scene

    osc = {"field.oscillation": {"alpha_deg": 1.0, "frequency": 0.05}}
    make_scene({**osc, path: edge})
    with pytest.raises(ScenarioError, match=re.escape(path)):
        make_scene({**osc, path: beyond})
