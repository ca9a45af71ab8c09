"""The native engine (cosim/master/c/engine.c) against the Python engine, the reference
implementation: the same trace bit for bit (same binaries, same machine, one process) for every
shipped scenario and for third-party FMUs, the same errors, and the bounded recording (rows every
m-th step, chunks, result files streamed, oversized results refused)."""

import json
from pathlib import Path

import numpy as np
import pytest

from cosim.errors import ResultTooLargeError, ScenarioError, UnsupportedFmuError
from cosim.master import System, simulate
from cosim.master import native, recording
from cosim.master.system import Component
from cosim.master.table import TableSource
from cosim.runner import _system
from cosim.scenario import load_scenario, scenario_names
from cosim.traces.dymola_mat import write_dymola_mat
from cosim.traces.io import to_structured, write_csv
from cosim.traces.stream import ResultFiles

TESTS = Path(__file__).resolve().parent
REFERENCE_FMUS = TESTS.parents[0].parent / "shared" / "reference-fmus"
needs_reference_fmus = pytest.mark.skipif(not (REFERENCE_FMUS / "BouncingBall.fmu").is_file(),
                                          reason="../shared/reference-fmus (third-party test FMUs) is absent")


def _same(a, b):
    """Both runs' rows, columns, String logs and endings equal, every value to the last bit."""
    assert a.data.dtype.names == b.data.dtype.names
    for name in a.data.dtype.names:
        np.testing.assert_array_equal(a.data[name], b.data[name], err_msg=name, strict=True)
    assert (a.complete, a.error, a.steps, a.strings) == (b.complete, b.error, b.steps, b.strings)


def _both(make_system, *args, **kwargs):
    runs = {}
    for engine in ("python", "native"):
        with make_system() as system:
            runs[engine] = simulate(system, *args, progress=False, engine=engine, **kwargs)
    assert runs["python"].engine == "python"
    return runs["python"], runs["native"]


@pytest.fixture(scope="module")
def both_engines(library_fmus, scenario_runs):
    """Each shipped scenario's main run with both engines (on the session's plan), run once for
    the module."""
    fmu_dir = Path(next(iter(library_fmus.values()))).parent
    cache = {}

    def get(name):
        if name not in cache:
            scenario, table = scenario_runs.plan(name)
            sim = scenario["simulation"]
            cache[name] = _both(lambda: _system(scenario, table, fmu_dir), sim.get("start", 0.0), sim["stop"],
                                sim["step"], sim.get("algorithm", "gauss-seidel"))
        return cache[name]

    return get


@pytest.mark.parametrize("name", scenario_names())
def test_every_shipped_scenario_gives_the_same_trace_with_both_engines(both_engines, name):
    python, nat = both_engines(name)
    assert nat.engine == "native" and nat.engine_note is None
    assert python.complete and len(python.data) > 1000
    _same(python, nat)


def test_output_interval_keeps_every_mth_row_and_the_last(both_engines, scenario_runs, library_fmus):
    full, _ = both_engines("kb_inverse_joint_pd")  # 3000 steps, the controller every 10
    fmu_dir = Path(next(iter(library_fmus.values()))).parent
    scenario, table = scenario_runs.plan("kb_inverse_joint_pd")
    sim = scenario["simulation"]
    python, nat = _both(lambda: _system(scenario, table, fmu_dir), 0.0, sim["stop"], sim["step"],
                        output_interval=7)
    _same(python, nat)
    rows = np.r_[np.arange(0, 3001, 7), 3000]  # 3000 is no multiple of 7: the stop time is kept
    for name in full.data.dtype.names:
        np.testing.assert_array_equal(nat.data[name], full.data[name][rows], err_msg=name)


def test_chunks_of_rows_and_of_wall_time_change_nothing(both_engines, scenario_runs, library_fmus, monkeypatch):
    python, _ = both_engines("ej1_tracking")
    monkeypatch.setattr(recording, "CHUNK_BYTES", 1)  # a row buffer of 64 rows
    monkeypatch.setattr(native, "BUDGET_S", 0.0)  # back to Python after every step
    updates = []
    monkeypatch.setattr("cosim.master.algorithm._Progress.update", lambda self, t: updates.append(t))
    fmu_dir = Path(next(iter(library_fmus.values()))).parent
    scenario, table = scenario_runs.plan("ej1_tracking")
    with _system(scenario, table, fmu_dir) as system:
        nat = simulate(system, 0.0, 1.5, 1e-3, progress=False)
    _same(python, nat)
    assert len(set(updates)) == 1500 and updates == sorted(updates) and updates[-1] == 1.5


def test_a_discarded_step_comes_back_with_the_fmu_and_the_step(blow_up_fmu):
    python, nat = _both(lambda: System([Component("blow", str(blow_up_fmu))]), 0.0, 2.0, 0.03)
    assert nat.engine == "native" and not nat.complete
    assert "FMU 'blow' returned fmi2Discard from fmi2DoStep at t = 0.99" in nat.error
    assert "fmi2Terminated = False" in nat.error  # asked by Python after the engine returned
    _same(python, nat)


def _feedthrough_system(connections, every=1, strings=False):
    data = np.zeros(11, dtype=[(c, float) for c in ("time", "x", "i", "b", "e")])
    k = np.arange(11)
    data["time"], data["x"], data["i"] = k / 10, np.sin(7 * k / 10), k * 99991 - 2**31
    data["b"], data["e"] = k % 2, 1 + k // 3 % 2
    fmu = str(REFERENCE_FMUS / "Feedthrough.fmu")
    start = {"String_input": "héllo"} if not strings else {}
    return lambda: System([Component("ft", fmu, start_values=start), Component("ft2", fmu, every=every)],
                          [TableSource("tab", data, "hold")], connections)


FEED = ["tab.x -> ft.Float64_continuous_input", "tab.i -> ft.Int32_input", "tab.b -> ft.Boolean_input",
        "tab.e -> ft.Enumeration_input", "ft.Int32_output -> ft2.Int32_input",
        "ft.Boolean_output -> ft2.Boolean_input", "ft.Enumeration_output -> ft2.Enumeration_input",
        "ft.Float64_continuous_output -> ft2.Float64_continuous_input"]


@needs_reference_fmus
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_third_party_feedthrough_every_type_multi_rate(algorithm):
    python, nat = _both(_feedthrough_system(FEED, every=3), 0.0, 1.0, 0.1, algorithm)
    assert nat.engine == "native"
    _same(python, nat)
    # the table's Integer column reaches ft2 through ft unchanged (int32 values as float64)
    assert set(nat.data["ft.Int32_output"]) <= set(k * 99991 - 2**31 for k in range(11))
    assert ("ft.String_output" in {s for _, s, _ in nat.strings}) and nat.strings[0][2] == "héllo"


@needs_reference_fmus
def test_third_party_string_connection_runs_in_python_and_says_so():
    system = _feedthrough_system(FEED + ["ft.String_output -> ft2.String_input"])
    with system() as sys_:
        run = simulate(sys_, 0.0, 1.0, 0.1, progress=False)
    assert run.engine == "python" and run.engine_note == "component 'ft2' has String inputs fed by connections"


@needs_reference_fmus
@pytest.mark.parametrize("fmu,stop,step", [("BouncingBall", 3.0, 0.01), ("Stair", 10.0, 0.3)])
def test_third_party_cs_fmus_same_trace(fmu, stop, step):
    python, nat = _both(lambda: System([Component("x", str(REFERENCE_FMUS / f"{fmu}.fmu"))]), 0.0, stop, step)
    assert nat.engine == "native"
    _same(python, nat)
    if fmu == "Stair":  # fmi2Discard with fmi2Terminated at t = 9: the step is kept, then the run stops
        assert not nat.complete and "fmi2Terminated = True" in nat.error and nat.data["time"][-1] == pytest.approx(9.0)


@needs_reference_fmus
def test_model_exchange_runs_in_python_and_says_so():
    with System([Component("ball", str(REFERENCE_FMUS / "BouncingBall.fmu"), kind="me")]) as system:
        run = simulate(system, 0.0, 0.1, 0.01, progress=False)
    assert run.engine == "python" and "component 'ball' is ME" in run.engine_note


def test_a_result_that_would_not_fit_is_refused_before_anything_runs(library_fmus):
    # 1e5 s at 1e-5 s: 1e10 rows of 6 signals, 447 GiB
    with System([Component("plant", str(library_fmus["FlexArms.ElasticJoint.OneLink"]))]) as system:
        with pytest.raises(ResultTooLargeError, match=r"10000000000 base steps with output_interval = 1 record "
                           r"10000000001 rows of \d+ signals: [\d.]+ GiB in memory"):
            simulate(system, 0.0, 1e5, 1e-5, progress=False)
        assert not system.slaves["plant"]._instantiated  # nothing ran


def test_result_files_stream_the_same_bytes_and_leave_nothing_half_written(tmp_path):
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(500, 4))
    rows[:, 0] = np.arange(500) * 1e-3
    names = ["time", "a.x", "b.y[1]", "c.z"]
    files = ResultFiles(tmp_path / "s")
    files.start(names)
    for start in range(0, 500, 128):
        files.write(rows[start:start + 128])
    assert not (tmp_path / "s" / "result.csv").exists()  # only the temporary files while it runs
    files.commit()
    data = to_structured(names, [rows[:, i] for i in range(4)])
    write_csv(tmp_path / "r.csv", data)
    write_dymola_mat(tmp_path / "r.mat", data)
    for suffix in ("csv", "mat"):
        assert (tmp_path / "s" / f"result.{suffix}").read_bytes() == (tmp_path / f"r.{suffix}").read_bytes()
    killed = ResultFiles(tmp_path / "k")
    killed.start(names)
    killed.write(rows[:10])
    killed.discard()  # what the runner does when the run raises (Ctrl-C included)
    assert list((tmp_path / "k").iterdir()) == []


def test_scenario_engine_and_output_interval_are_checked(tmp_path):
    text = (TESTS.parent / "cosim" / "scenarios" / "ej1_tracking.toml").read_text()
    for line, message in (('engine = "fast"', "engine = 'fast': use 'native'"),
                          ("output_interval = 0", "output_interval = 0: give a whole number")):
        path = tmp_path / "s.toml"
        path.write_text(text.replace('algorithm = "gauss-seidel"', f'algorithm = "gauss-seidel"\n{line}'))
        with pytest.raises(ScenarioError, match=f"{path}: \\[simulation\\] {message}"):
            load_scenario(path)


def test_cli_engine_is_recorded_in_metrics(tmp_path, library_fmus, capsys):
    from cosim.cli import main

    assert main(["run", "ej1_tracking", "--engine", "python", "--results", str(tmp_path)]) == 0
    metrics = json.loads((tmp_path / "ej1_tracking" / "metrics.json").read_text())
    assert metrics["engine"] == "python" and metrics["variants"]["no_feedforward"]["engine"] == "python"
    assert "engine                 python" in capsys.readouterr().out


@needs_reference_fmus
def test_a_string_output_longer_than_the_engine_keeps_is_refused_by_name(monkeypatch):
    # Feedthrough keeps at most 128 bytes, far below the engine's 65535: the check is tried on a
    # smaller limit (the one Python applies to the values at t0, before the C loop starts)
    monkeypatch.setattr(native, "STR_CAP", 6)
    fmu = str(REFERENCE_FMUS / "Feedthrough.fmu")
    with System([Component("ft", fmu, start_values={"String_input": "héllo"})]) as system:
        with pytest.raises(UnsupportedFmuError, match="the String output String_output is 6 bytes at t = 0, "
                           "more than the native engine keeps \\(5\\); run with"):
            simulate(system, 0.0, 0.2, 0.1, progress=False)
