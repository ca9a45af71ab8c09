"""Every shipped scenario, run and compared with its stored reference (tests/reference/<name>.csv)."""

import pytest

from cosim.runner import REFERENCES, compare_scenario
from cosim.scenario import scenario_names


@pytest.mark.parametrize("name", scenario_names())
def test_scenario_matches_reference(name, scenario_runs):
    assert (REFERENCES / f"{name}.csv").is_file(), f"no reference for {name}: bless it with make bless SCENARIO={name}"
    metrics, folder = scenario_runs.get(name)  # the session's run, read in place: no plot is written
    assert metrics.get("complete", True)
    passed, reports = compare_scenario(name, results=folder.parent, plot=False)
    failed = [f"{r.name} (max {r.max_outside:.3g} outside)" for r in reports if not r.passed]
    assert passed, f"{name}: outside the tube: {', '.join(failed)}"
