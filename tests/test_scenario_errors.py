"""Bad scenario input is a named error before anything runs; `cosim run` exit codes; FMUs the master
cannot run are refused with the reason."""

import json
import re
import zipfile

import numpy as np
import pytest

from cosim.cli import main
from cosim.errors import ScenarioError, UnsupportedFmuError
from cosim.master import System
from cosim.master.system import Component
from cosim.runner import run_scenario
from cosim.scenario import load_scenario
from cosim.traces.io import read_csv


SCENARIO = """
connections = []

[simulation]
stop = {stop}
step = 0.03

[components.blow]
fmu = "{fmu}"
every = 1

[tables.drive]
csv = "{csv}"
interpolation = "hold"
"""


@pytest.fixture(scope="module")
def blow_fmu(blow_up_fmu):
    """x' = x^2, x(0) = 1: finite escape at t = 1, so the FMU fails between 0.99 and 1.02 s."""
    return blow_up_fmu


@pytest.fixture
def scenario_dir(tmp_path, blow_fmu):
    """A scenario outside the repository: sub/run.toml, its FMU in ../fmus and its table in data/."""
    (tmp_path / "fmus").mkdir()
    (tmp_path / "fmus" / "blow.fmu").write_bytes(blow_fmu.read_bytes())
    (tmp_path / "sub" / "data").mkdir(parents=True)
    (tmp_path / "sub" / "data" / "drive.csv").write_text("time,u\n0,1\n1,2\n")
    return tmp_path


def _write(folder, stop=0.5, fmu="../fmus/blow.fmu", csv="data/drive.csv", extra=""):
    path = folder / "sub" / "run.toml"
    text = SCENARIO.format(stop=stop, fmu=fmu, csv=csv)
    path.write_text(extra + text if not extra.startswith("[") else text + extra)
    return path


def test_paths_are_relative_to_the_scenario_folder_and_a_complete_run_exits_0(scenario_dir, tmp_path):
    path = _write(scenario_dir)
    out = tmp_path / "results"
    assert main(["run", str(path), "--results", str(out)]) == 0
    result = read_csv(out / "run" / "result.csv")
    assert result["time"][-1] == pytest.approx(0.5) and set(result["drive.u"]) == {1.0}
    assert json.loads((out / "run" / "metrics.json").read_text()) == {"complete": True, "engine": "native"}


def test_fmu_error_mid_run_exits_1_keeps_rows_and_says_complete_false(scenario_dir, tmp_path, capsys):
    path = _write(scenario_dir, stop=2.0)
    out = tmp_path / "results"
    assert main(["run", str(path), "--results", str(out)]) == 1
    result = read_csv(out / "run" / "result.csv")
    assert len(result) == 34 and result["time"][-1] == pytest.approx(0.99)  # every row before the failure
    np.testing.assert_allclose(result["blow.x"], 1 / (1 - result["time"]), rtol=1e-6)
    metrics = json.loads((out / "run" / "metrics.json").read_text())
    assert metrics["complete"] is False
    # the step across the pole cannot be completed: fmi2Discard, the FMU keeps its last good state
    assert "FMU 'blow' returned fmi2Discard from fmi2DoStep at t = 0.99" in metrics["error"]
    assert f"{path} did not complete: FMU 'blow' returned fmi2Discard" in capsys.readouterr().err


@pytest.mark.parametrize("which,value,message", [
    ("fmu", "blow.fmu", "[components.blow] fmu = 'blow.fmu': no such file {dir}/sub/blow.fmu"),
    ("csv", "drive.csv", "[tables.drive] csv = 'drive.csv': no such file {dir}/sub/drive.csv"),
])
def test_missing_fmu_or_csv_is_named_relative_to_the_scenario(scenario_dir, tmp_path, which, value, message):
    path = _write(scenario_dir, **{which: value})
    with pytest.raises(ScenarioError) as info:
        run_scenario(str(path), results=tmp_path / "results")
    assert str(info.value).startswith(f"{path}: " + message.format(dir=scenario_dir))
    assert not (tmp_path / "results").exists()  # nothing ran


MISSPELT = [
    ("descripton = 'x'\n", "'descripton' in the top level; close names: description, simulation"),
    ("[metrics]\ny = []\ny_d = []\ntorqe = []\n", "'torqe' in [metrics]; close names: torque"),
    ("[compare]\nsignals = []\natolz = 1e-6\n", "'atolz' in [compare]; close names: atoly, atolx, rtoly"),
    ("[variants.v]\n\"simulation.stpo\" = 3\n", "'stpo' in [simulation]; close names: stop, step"),
    ("[variants.v]\n\"components.blow.evry\" = 2\n", "'evry' in [components.blow]; close names: every"),
    ("[variants.v]\n\"simulaton.stop\" = 2\n", "'simulaton' in the top level; close names: simulation, description"),
]


@pytest.mark.parametrize("extra,message", MISSPELT)
def test_misspelt_key_at_every_level_names_key_table_and_close_names(scenario_dir, extra, message):
    path = _write(scenario_dir, extra=extra)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    variant = " (variant 'v')" if "variants" in extra else ""
    assert str(info.value) == f"{path}{variant}: unknown key {message}"


@pytest.mark.parametrize("old,new,message", [
    ("stop = 0.5", "stpo = 3\nstop = 0.5", "'stpo' in [simulation]; close names: stop, step"),
    ("every = 1", "evry = 2", "'evry' in [components.blow]; close names: every"),
    ('interpolation = "hold"', 'interpolaton = "hold"', "'interpolaton' in [tables.drive]; close names: interpolation"),
])
def test_misspelt_key_in_simulation_component_and_table(scenario_dir, old, new, message):
    path = _write(scenario_dir)
    path.write_text(path.read_text().replace(old, new))
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: unknown key {message}")):
        load_scenario(path)


def test_misspelt_planner_key_is_named_by_the_planner(tmp_path):
    text = (load_scenario("ej1_tracking").path.read_text()
            .replace("smoothness = 4", "smothness = 4")
            .replace('"planner.feedforward" = false', '"planner.feedfoward" = false'))
    path = tmp_path / "ej1.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: unknown key 'smothness' in [planner]; "
                                                      "close names: smoothness")):
        run_scenario(str(path), results=tmp_path / "results")
    path.write_text(text.replace("smothness", "smoothness"))
    with pytest.raises(ScenarioError, match=re.escape(f"{path} (variant 'no_feedforward'): unknown key "
                                                      "'feedfoward' in [planner]; close names: feedforward")):
        run_scenario(str(path), results=tmp_path / "results")
    assert not (tmp_path / "results").exists()


def _rewrite(src, dst, edit_xml=None, drop=None):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if drop and item.filename.startswith(drop):
                continue
            data = zin.read(item)
            if item.filename == "modelDescription.xml" and edit_xml:
                data = edit_xml(data.decode()).encode()
            zout.writestr(item, data)
    return dst


@pytest.mark.parametrize("case,message", [
    ("fmi1", "x.fmu: fmiVersion 1.0; the master runs FMI 2.0 FMUs only"),
    ("fmi3", "x.fmu: fmiVersion 3.0; the master runs FMI 2.0 FMUs only"),
    ("no_binary", "x.fmu: no linux64 binary (binaries/linux64/CompilerTests_BlowUp.so is missing; binaries for: none)"),
    ("no_me", "x.fmu: no Model Exchange interface (kind = 'me'); the FMU provides Co-Simulation"),
])
def test_fmu_the_master_cannot_run_is_refused_before_anything_runs(blow_fmu, tmp_path, case, message):
    edits = {"fmi1": lambda t: t.replace('fmiVersion="2.0"', 'fmiVersion="1.0"'),
             "fmi3": lambda t: t.replace('fmiVersion="2.0"', 'fmiVersion="3.0"'),
             "no_me": lambda t: re.sub(r"<ModelExchange.*?</ModelExchange>|<ModelExchange[^>]*/>", "", t,
                                       count=1, flags=re.S)}
    fmu = _rewrite(blow_fmu, tmp_path / "x.fmu", edits.get(case), "binaries/" if case == "no_binary" else None)
    with pytest.raises(UnsupportedFmuError) as info:
        System([Component("c", str(fmu), kind="me" if case == "no_me" else "cs")]).open()
    assert str(info.value) == message


def test_fmu_without_variable_steps_is_refused_a_clipped_last_step(blow_fmu, tmp_path):
    from cosim.master import simulate

    fixed = _rewrite(blow_fmu, tmp_path / "fixed.fmu", lambda t: t.replace(
        'canHandleVariableCommunicationStepSize="true"', 'canHandleVariableCommunicationStepSize="false"'))
    with System([Component("c", str(fixed))]) as system:
        assert system.slaves["c"].fixed_step
        with pytest.raises(UnsupportedFmuError, match=re.escape(
                "component 'c' (fixed.fmu) cannot handle a variable communication step size "
                "(canHandleVariableCommunicationStepSize = false), but this run would give it a last step "
                "of 0.02 s instead of 0.03 s (the stop time 0.5 s is not on the grid)")):
            simulate(system, 0.0, 0.5, 0.03, progress=False)
        run = simulate(system, 0.0, 0.48, 0.03, progress=False)  # 16 equal steps
    assert run.complete and len(run.data) == 17


def test_unknown_component_kind_is_named(scenario_dir):
    path = _write(scenario_dir)
    path.write_text(path.read_text().replace("every = 1", 'kind = "modelexchange"'))
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: [components.blow] kind = 'modelexchange': "
                                                      "must be one of cs, me (cs: Co-Simulation, me: Model Exchange)")):
        load_scenario(path)
