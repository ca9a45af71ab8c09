"""Scenario runs and plans shared by the whole test session (the ``scenario_runs`` fixture).

Each distinct run (scenario, overrides, engine, model error) is planned and co-simulated once per
session by :func:`cosim.runner.run_scenario`, into a session folder, and every test that only reads
results gets that folder. A test must not write into it: the folder's content is fingerprinted
when the run is made, checked each time the run is handed out again and once more at the end of
the session, and a change fails loudly, naming the file. A test that writes (a comparison writes
``compare.png``, a report its table) takes a copy first (:meth:`ScenarioRuns.copy`). Tests of the
runner itself (its writing, atomic folders, failures, rebuilds, modified scenario copies) keep
running fresh.
"""

import contextlib
import copy
import hashlib
import json
import shutil
from pathlib import Path
from typing import NamedTuple

import cosim.runner as runner
from cosim.runner import run_scenario

__all__ = ["SharedRun", "ScenarioRuns", "SharedRunChanged"]


class SharedRunChanged(AssertionError):
    """A test wrote into, or deleted from, a shared results folder."""


class SharedRun(NamedTuple):
    """A shared run: its metrics (a private copy for the caller) and its results folder (read only)."""
    metrics: dict
    folder: Path


def _fingerprint(folder):
    """{relative path: sha256} of every file below ``folder``."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _differences(before, now):
    changed = [name for name in before if name in now and now[name] != before[name]]
    return ([f"{n} changed" for n in changed] + [f"{n} removed" for n in before if n not in now]
            + [f"{n} added" for n in now if n not in before])


@contextlib.contextmanager
def _recording_plans(store):
    """Keep a copy of every ``(scenario, table)`` that :func:`cosim.runner.plan_run` returns
    inside the block, by scenario name (``name:variant`` for a variant); the run itself gets them
    unchanged."""
    real = runner.plan_run

    def plan(scenario, *args, **kwargs):
        planned, table = real(scenario, *args, **kwargs)
        store.setdefault(scenario.name, _copied((planned, table)))
        return planned, table

    runner.plan_run = plan
    try:
        yield
    finally:
        runner.plan_run = real


def _copied(plan):
    scenario, table = plan
    return copy.deepcopy(scenario), None if table is None else table.copy()


def _key(name, overrides, engine, model_error):
    canon = lambda d: json.dumps(d, sort_keys=True) if d else None  # noqa: E731
    return str(name), canon(overrides), engine, canon(model_error)


class ScenarioRuns:
    """Runs and plans of shipped scenarios, each made once in ``root`` (see the module docstring).

    Parameters
    ----------
    root : pathlib.Path
        An empty session folder: plain runs go to ``root/plain/<name>/`` (so that ``root/plain``
        is a results folder holding them all, as a report reads it), the others to
        ``root/run<k>/<name>/``.
    """

    def __init__(self, root):
        self.root = Path(root)
        self._runs = {}  # key -> (metrics, folder, fingerprint)
        self._plans = {}  # scenario name (name:variant) -> (scenario, table) its plain run was planned with

    def get(self, name, overrides=None, engine=None, model_error=None):
        """The run of ``name`` with these arguments of :func:`~cosim.runner.run_scenario`, made on
        the first call; later calls check that nobody changed its folder.

        Returns
        -------
        SharedRun
            ``(metrics, folder)``: a deep copy of the metrics, the folder ``run_scenario`` wrote.
        """
        key = _key(name, overrides, engine, model_error)
        if key in self._runs:
            metrics, folder, fingerprint = self._runs[key]
            self._check(folder, fingerprint)
        else:
            plain = key[1:] == (None, None, None)
            results = self.root / ("plain" if plain else f"run{len(self._runs)}")
            before = set(results.iterdir()) if results.is_dir() else set()
            with _recording_plans(self._plans) if plain else contextlib.nullcontext():
                metrics = run_scenario(name, results=results, overrides=overrides, engine=engine,
                                       model_error=model_error)
            (folder,) = set(results.iterdir()) - before
            self._runs[key] = metrics, folder, _fingerprint(folder)
        return SharedRun(copy.deepcopy(metrics), folder)

    def copy(self, name, dest, **kwargs):
        """:meth:`get`, the folder copied to ``dest/<folder name>/`` for a test that writes into it."""
        metrics, folder = self.get(name, **kwargs)
        target = Path(dest) / folder.name
        shutil.copytree(folder, target)
        return SharedRun(metrics, target)

    def plan(self, name):
        """A copy of what :func:`~cosim.runner.plan_run` gave the plain run of scenario ``name``
        (``name:variant`` for a variant; the run is made if it was not yet): ``(scenario with the
        planner's start values, table or None)``. The planner runs once per scenario and session."""
        base = name.partition(":")[0]
        if name not in self._plans:
            self.get(base)
        if name not in self._plans:  # the runner did not plan through runner.plan_run
            scenario = runner.load_checked(base)
            self._plans[name] = runner.plan_run(scenario.variant(name.partition(":")[2]) if ":" in name
                                                else scenario)
        return _copied(self._plans[name])

    def check_all(self):
        """Fail if any shared folder changed, or a file was added beside them."""
        for _, folder, fingerprint in self._runs.values():
            self._check(folder, fingerprint)
        known = {folder for _, folder, _ in self._runs.values()}
        folders = self.root.iterdir() if self.root.is_dir() else ()
        extra = [p for results in folders for p in results.iterdir() if p not in known]
        if extra:
            raise SharedRunChanged(f"written into the shared results folders: {', '.join(map(str, extra))}")

    @staticmethod
    def _check(folder, fingerprint):
        differences = _differences(fingerprint, _fingerprint(folder) if folder.is_dir() else {})
        if differences:
            raise SharedRunChanged(f"a test changed the shared run {folder}: {'; '.join(differences)} "
                                   "(copy it first: scenario_runs.copy)")
