"""Scenes for tests: one base dynamic scene and key-path overrides (``Scenario.replace``),
instead of YAML text repeated per test (tests of YAML parsing keep their own text)."""

from hmdyn.scenario import loads

#: the paper's beam (L/h = 20.5) on B3 at 130 deg, rotated to 120 deg in 200 tau at P* = 0.004,
#: then held 100 tau; N = 12, output every 0.5 tau; everything else the schema's defaults
BASE_SCENE = """\
analysis: dynamics
beam: {slenderness: 20.5}
field:
  program:
    - {tau: 0, alpha_deg: 130, pstar: 0.004}
    - {tau: 200, alpha_deg: 120, pstar: 0.004}
    - {tau: 300, alpha_deg: 120, pstar: 0.004}
initial: {branch: B3}
numerics: {N: 12}
output: {every: 0.5}
"""


def make_scene(overrides: dict | None = None, source: str = "scene.yaml", **kw):
    """:data:`BASE_SCENE` with ``{key.path: value}`` overrides (keyword names spell a dot as
    ``__``: ``numerics__N=16``), validated like a file."""
    ov = dict(overrides or {}) | {k.replace("__", "."): v for k, v in kw.items()}
    sc = loads(BASE_SCENE, source)
    return sc.replace(ov) if ov else sc
