"""The session's shared scenario runs (tests/shared_runs.py): one run per distinct key, and a
test that writes into a shared folder is caught."""

import pytest

import shared_runs
from shared_runs import ScenarioRuns, SharedRunChanged


@pytest.fixture()
def counted(monkeypatch):
    calls = []
    real = shared_runs.run_scenario

    def run(name, **kwargs):
        calls.append((name, kwargs.get("overrides")))
        return real(name, **kwargs)

    monkeypatch.setattr(shared_runs, "run_scenario", run)
    return calls


def test_each_distinct_run_is_made_once(tmp_path, counted):
    runs = ScenarioRuns(tmp_path / "shared")
    first = runs.get("fl1_shaped")
    first.metrics["complete"] = "changed by a caller"
    again = runs.get("fl1_shaped")
    assert again.folder == first.folder and again.metrics["complete"] is True  # each caller its own copy
    stiffer = {"components.controller.parameters.Kp": 40.0}
    other = runs.get("fl1_shaped", overrides=stiffer)
    assert other.folder != first.folder and other.metrics["max_tracking_error"] != first.metrics["max_tracking_error"]
    assert counted == [("fl1_shaped", None), ("fl1_shaped", stiffer)]
    copied = runs.copy("fl1_shaped", tmp_path / "mine")
    (copied.folder / "compare.png").write_bytes(b"a copy may be written")
    runs.check_all()
    assert len(counted) == 2


def test_a_change_to_a_shared_folder_fails(tmp_path, counted):
    runs = ScenarioRuns(tmp_path / "shared")
    folder = runs.get("fl1_shaped").folder
    (folder / "compare.png").write_bytes(b"written by a test that should have copied")
    with pytest.raises(SharedRunChanged, match="compare.png added"):
        runs.get("fl1_shaped")
    (folder / "compare.png").unlink()
    (folder / "result.csv").write_text("time\n0\n")
    with pytest.raises(SharedRunChanged, match="result.csv changed"):
        runs.check_all()
