"""The scenario: a YAML file read with care, checked against the key table, and frozen into a
:class:`Scenario` that every analysis reads.

What lives here, in the order a file goes through it: the bounded reader (:mod:`.yamlread`), the
key table with every default and meaning (:mod:`.schema`), the loader that walks the table and
reports the first mistake in one line (:mod:`.load`), each analysis's own checks of its keys
(:mod:`.checks`), the typed sections (:mod:`.sections`) and the frozen value
(:mod:`.scenario_type`),
key paths for ``replace`` and sweeps (:mod:`.keypath`), the shipped scenarios (:mod:`.shipped`),
what a dynamic scenario's settings resolve to (:mod:`.resolve`), the state read from an earlier
result file (:mod:`.restart`) and the pre-flight that bounds a run's memory and work before it
starts (:mod:`.preflight`).

May import: :mod:`hmdyn.model`, :mod:`hmdyn.statics` and :mod:`hmdyn.dynamics` (the pre-flight's
estimates and the accuracy presets), :mod:`hmdyn.results` (the output names a scenario's text
becomes, and the file of ``initial.from``), and the shared leaves :mod:`hmdyn.errors`,
:mod:`hmdyn.registry`. Must not import: :mod:`hmdyn.analyses`, :mod:`hmdyn.sweep`, the
orchestrator, the API or the command line (they read scenarios; a scenario knows nothing of who
runs it).
"""

from .load import (
    ANALYSES,
    DEFAULT_DAMPING,
    EXCERPT,
    PLOTS,
    S_MAX,
    SCHEMA,
    Key,
    Scenario,
    ScenarioError,
    check_value,
    describe_keys,
    excerpt,
    key,
    load,
    loads,
    parse_yaml,
    read_text,
)

__all__ = ["ScenarioError", "Scenario", "load", "loads", "SCHEMA", "describe_keys", "ANALYSES",
           "excerpt", "check_value", "key", "Key", "S_MAX", "DEFAULT_DAMPING", "parse_yaml",
           "read_text", "EXCERPT", "PLOTS"]
