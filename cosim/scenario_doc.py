"""The scenario reference, docs/scenarios.md, generated from the schema and the built-in planners'
declared keys (``cosim scenario-doc``; tests/test_scenario_schema.py checks the stored file)."""

import importlib

from cosim.scenario import REPO
from cosim.scenario_schema import reference_markdown
from cosim.traces.io import atomic_path

__all__ = ["scenario_reference", "write_scenario_reference", "REFERENCE_DOC"]

REFERENCE_DOC = REPO / "docs" / "scenarios.md"


def scenario_reference():
    """The text of docs/scenarios.md."""
    from cosim.runner import BUILTIN_PLANNERS

    planners = {}
    for kind, target in BUILTIN_PLANNERS.items():
        module, _, func = target.partition(":")
        planners[kind] = getattr(getattr(importlib.import_module(module), func), "options", {}) or {}
    return reference_markdown(planners)


def write_scenario_reference(path=REFERENCE_DOC):
    """Write :func:`scenario_reference` to ``path`` (through a temporary file); return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(scenario_reference())
    return path
