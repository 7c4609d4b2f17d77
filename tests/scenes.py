"""Scenes for tests: one base dynamic scene and key-path overrides, instead of YAML text
repeated per test (tests of YAML parsing keep their own text)."""

import yaml

from hmdyn.scenario import loads

#: the paper's beam (L/h = 20.5) on B3 at 130 deg, rotated to 120 deg in 200 tau at P* = 0.004,
#: then held 100 tau; everything else the schema's defaults
BASE_SCENE = {
    "analysis": "dynamics",
    "beam": {"slenderness": 20.5},
    "field": {"program": [{"tau": 0, "alpha_deg": 130, "pstar": 0.004},
                          {"tau": 200, "alpha_deg": 120, "pstar": 0.004},
                          {"tau": 300, "alpha_deg": 120, "pstar": 0.004}]},
    "initial": {"branch": "B3"},
}


def make_scene(overrides: dict | None = None, source: str = "scene.yaml", **kw):
    """:data:`BASE_SCENE` with ``{key.path: value}`` overrides (keyword names spell a dot as
    ``__``: ``numerics__N=16``), validated like a file.

    A path without an index sets (or, with None, removes) that key of the base, a whole
    section or the whole program included (``{"initial": {"imperfection": 0.01}}``); a path
    with one (``field.program[1].tau``, ``field.program[*].pstar``) goes through
    :meth:`hmdyn.scenario.Scenario.replace`, after the others.
    """
    ov = dict(overrides or {}) | {k.replace("__", "."): v for k, v in kw.items()}
    raw = yaml.safe_load(yaml.safe_dump(BASE_SCENE))  # a deep copy
    indexed = {}
    for path, value in ov.items():
        if "[" in path:
            indexed[path] = value
            continue
        *parents, last = path.split(".")
        node = raw
        for p in parents:
            node = node.setdefault(p, {})
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    sc = loads(yaml.safe_dump(raw, sort_keys=False), source)
    return sc.replace(indexed) if indexed else sc
