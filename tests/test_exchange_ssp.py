"""SSP export and import: schema-valid SSDs, libcosim runs them like our master's Jacobi, and
``cosim run FILE.ssp`` gives the scenario's own trace bit for bit."""

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
import xmlschema

from cosim.cli import main
from cosim.errors import ExchangeError
from cosim.exchange.ssp import NS, read_ssp
from cosim.exchange.ssp_export import NotAppliedWarning, export_ssp
from cosim.exchange.ssp_run import run_ssp, simulate_ssp
from cosim.exchange.table_fmu import build_table_fmu
from cosim.fmus import FMUS, fmu_path
from cosim.master import simulate
from cosim.runner import _system
from cosim.scenario import Scenario, load_scenario, scenario_names
from cosim.traces.io import read_csv, to_structured

from libcosim_run import run_lcm_jacobi, run_libcosim

SCHEMAS = Path(__file__).resolve().parents[1] / "cosim" / "exchange" / "schemas"
SCENARIOS = scenario_names()
MULTI_RATE = [n for n in SCENARIOS
              if any(int(c.get("every", 1)) != 1 for c in load_scenario(n)["components"].values())]
ROUND_TRIP = ["ej1_tracking", "fl1_rest_to_rest", "kb_step_pd", "kb_inverse_open_loop"]


@pytest.fixture(scope="module")
def exported(tmp_path_factory, scenario_runs):
    """Every shipped scenario exported once. The export's planner call gets the session's plan of
    the scenario (:meth:`shared_runs.ScenarioRuns.plan`, the same function's result, made once)."""
    folder = tmp_path_factory.mktemp("ssp")

    def shared_plan(scenario, fmu_dir=FMUS):
        assert Path(fmu_dir) == FMUS and scenario.name in SCENARIOS, (scenario.name, fmu_dir)
        return scenario_runs.plan(scenario.name)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr("cosim.exchange.ssp_export.plan_run", shared_plan)
        return {name: export_ssp(name, folder / f"{name}.ssp") for name in SCENARIOS}


@pytest.fixture(scope="module")
def schemas():
    return [xmlschema.XMLSchema10(SCHEMAS / "SystemStructureDescription.xsd"),
            xmlschema.XMLSchema11(SCHEMAS / "SystemStructureDescription11.xsd")]


def _ssd(path):
    with zipfile.ZipFile(path) as zf:
        return zf.read("SystemStructure.ssd").decode()


def test_every_exported_ssd_validates_against_the_ssp10_schemas(exported, schemas):
    for name, path in exported.items():
        for schema in schemas:
            errors = [str(e.reason) for e in schema.iter_errors(_ssd(path))]
            assert errors == [], f"{name}: {errors}"


def test_schema_validation_rejects_a_broken_ssd(exported, schemas):
    """The validation is not vacuous: a connection without its end, a parameter without a value."""
    text = _ssd(exported["ej1_tracking"])
    no_end = text.replace('endConnector="tau"', "", 1)
    no_value = text.replace('<ssv:Real value="400.0" />', "<ssv:Real />", 1)
    assert no_end != text and no_value != text
    for schema in schemas:
        assert not schema.is_valid(no_end)
    assert not schemas[1].is_valid(no_value)  # XSD 1.1 checks inline parameter sets


def test_export_connects_element_to_element_with_table_fmus(exported):
    scenario = load_scenario("fl1_rest_to_rest")
    ssp = read_ssp(exported["fl1_rest_to_rest"])
    assert ssp.connections == scenario["connections"]
    assert [c.name for c in ssp.components] == ["plant", "feedforward", "desired"]
    assert {c.name: c.source for c in ssp.components[1:]} == {
        "feedforward": "resources/tables/feedforward.fmu", "desired": "resources/tables/desired.fmu"}
    root = ET.fromstring(_ssd(exported["fl1_rest_to_rest"]))
    for conn in root.iter(f"{{{NS['ssd']}}}Connection"):
        assert conn.get("startElement") and conn.get("endElement")
    kb = read_ssp(exported["kb_step_pd"])
    scenario = load_scenario("kb_step_pd")
    assert (kb.start, kb.stop, kb.step, kb.algorithm) == (0.0, 2.0, scenario["simulation"]["step"], "gauss-seidel")
    comps = {c.name: c for c in kb.components}
    for name, settings in scenario["components"].items():
        assert comps[name].parameters == settings.get("parameters", {})
        assert comps[name].every == settings.get("every", 1)
    assert comps["controller"].step_hint == 10 * scenario["simulation"]["step"]


def _jacobi_reference(path, steps, h):
    """Our master's Jacobi run of the exported system at libcosim's step (whole nanoseconds)."""
    return simulate_ssp(path, step=h, algorithm="jacobi", stop=steps * h, progress=False).data


@pytest.mark.parametrize("name", SCENARIOS)
def test_libcosim_runs_the_exported_ssp_like_our_jacobi_master(exported, name):
    """libcosim 0.0.6 (its own fixed-step algorithm, from the SSD's annotation) against our
    master's Jacobi run, within 1e-9 of each compared signal's range after every step.

    libcosim keeps time in whole nanoseconds and truncates the step (2/3000 s -> 666666 ns), so
    the master runs at that step too. In both, a slower component's outputs are handed on when
    its own step ends (multi-rate scenarios as they are)."""
    key = name
    scenario = load_scenario(name)
    h = int(float(scenario["simulation"]["step"]) * 1e9) * 1e-9
    steps = round(scenario["simulation"]["stop"] / h)
    signals = list(scenario["compare"]["signals"])
    end, values = run_libcosim(exported[key], signals, steps)
    ref = _jacobi_reference(exported[key], steps, h)
    assert abs(end - ref["time"][-1]) < 1e-12 and len(ref) == steps + 1
    for i, sig in enumerate(signals):
        span = np.ptp(ref[sig])
        assert span > 0, sig
        err = np.max(np.abs(values[:, i] - ref[sig][1:])) / span
        assert err <= 1e-9, f"{name}: {sig} differs by {err:.3g} of its range"


@pytest.mark.parametrize("name", MULTI_RATE)
def test_libcosim_multi_rate_is_the_lcm_exchange_rule(exported, tmp_path, name):
    """The multi-rate SSPs as they are: libcosim steps the controller every 10 base steps (from
    the StepSizeHint) and passes values on a connection only at multiples of the lcm of both
    ends' rates, a slower component's outputs showing when its step ends. The same rule written
    out on fmpy (tests/libcosim_run.py) gives libcosim's trace to 1e-9 of range, and so does our
    master's Jacobi, whose slower components publish their outputs when their step ends."""
    scenario = load_scenario(name)
    h = int(float(scenario["simulation"]["step"]) * 1e9) * 1e-9
    steps = round(scenario["simulation"]["stop"] / h)
    signals = list(scenario["compare"]["signals"])
    _, values = run_libcosim(exported[name], signals, steps)
    rule = run_lcm_jacobi(exported[name], signals, steps, h, tmp_path)
    ours = _jacobi_reference(exported[name], steps, h)
    for i, sig in enumerate(signals):
        span = np.ptp(values[:, i])
        assert np.max(np.abs(values[:, i] - rule[:, i])) <= 1e-9 * span, sig
        assert np.max(np.abs(ours[sig][1:] - rule[:, i])) <= 1e-9 * span, sig


def test_libcosim_applies_parameters_but_not_start_values_of_states(tmp_path):
    """What libcosim 0.0.6 applies from inline ParameterBindings: variables of causality
    parameter (and input). A state's start value (theta: causality output, initial exact) is
    skipped with a log line, so the export warns about it. The arm swings freely from theta = 0.2."""
    settings = {"simulation": {"stop": 0.1, "step": 1e-3},
                "components": {"plant": {"model": "FlexArms.ElasticJoint.OneLink",
                                         "parameters": {"K": 40.0, "theta": 0.2}}},
                "connections": []}
    with pytest.warns(NotAppliedWarning, match="plant.theta is output"):
        path = export_ssp(Scenario("swing", tmp_path / "swing.toml", settings), tmp_path / "swing.ssp")
    _, values = run_libcosim(path, ["plant.q", "plant.theta"], 100)
    ours = _jacobi_reference(path, 100, 1e-3)
    assert abs(ours["plant.theta"][0] - 0.2) < 1e-12 and np.ptp(ours["plant.q"]) > 0.01  # we apply it
    assert np.max(np.abs(values)) < 1e-12  # libcosim: theta starts at the model's 0, nothing moves
    runs = {}
    for name, params in (("soft", {"K": 40.0, "tau": 0.5}), ("stiff", {"tau": 0.5})):
        settings["components"]["plant"]["parameters"] = params  # a parameter and an input
        path = export_ssp(Scenario(name, tmp_path / f"{name}.toml", settings), tmp_path / f"{name}.ssp")
        runs[name] = run_libcosim(path, ["plant.q"], 100)[1][:, 0], _jacobi_reference(path, 100, 1e-3)["plant.q"][1:]
    for libcosim, master in runs.values():
        assert np.max(np.abs(libcosim - master)) <= 1e-9 * np.ptp(master)
    assert np.max(np.abs(runs["soft"][0] - runs["stiff"][0])) > 1e-4  # K = 40 acted in libcosim


def _scenario_trace(name, plan):
    scenario, table = plan
    sim = scenario["simulation"]
    with _system(scenario, table, FMUS) as system:
        run = simulate(system, sim.get("start", 0.0), sim["stop"], sim["step"], sim.get("algorithm", "gauss-seidel"),
                       progress=False)
    assert run.complete
    return run.data


@pytest.mark.parametrize("name", ROUND_TRIP)
def test_round_trip_gives_the_scenario_trace_bit_for_bit(exported, scenario_runs, tmp_path, name):
    metrics = run_ssp(exported[name], results=tmp_path)
    assert metrics["complete"]
    trace = read_csv(tmp_path / name / "result.csv")  # 17 significant digits: exact doubles
    own = _scenario_trace(name, scenario_runs.plan(name))
    assert trace.dtype.names == own.dtype.names
    for sig in own.dtype.names:
        np.testing.assert_array_equal(trace[sig], own[sig], err_msg=f"{name}: {sig}")


def test_cli_runs_an_ssp_file(exported, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("cosim.exchange.ssp_run.RESULTS", tmp_path)
    assert main(["run", str(exported["ej1_tracking"])]) == 0
    assert "complete" in capsys.readouterr().out
    assert (tmp_path / "ej1_tracking" / "result.csv").is_file()
    assert main(["ssp", "export", str(tmp_path / "x.ssp"), "ej1_tracking"]) == 0
    assert main(["ssp", "import", str(tmp_path / "x.ssp")]) == 0
    assert "connection plant.theta -> controller.theta[1]" in capsys.readouterr().out


def test_cli_export_warns_about_start_values_libcosim_skips(tmp_path, capsys):
    (tmp_path / "swing.toml").write_text(
        'connections = []\n[simulation]\nstop = 0.1\nstep = 0.001\n'
        '[components.plant]\nmodel = "FlexArms.ElasticJoint.OneLink"\nparameters = { theta = 0.2 }\n')
    assert main(["ssp", "export", str(tmp_path / "swing.ssp"), str(tmp_path / "swing.toml")]) == 0
    err = capsys.readouterr().err
    assert "warning: plant.theta is output (a start value, not a parameter)" in err
    assert read_ssp(tmp_path / "swing.ssp").components[0].parameters == {"theta": 0.2}


HAND_WRITTEN = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="by_hand"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="by_hand">
    <ssd:Elements>
      <ssd:Component name="arm" source="resources/arm.fmu">
        <ssd:Connectors>
          <ssd:Connector name="tau" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/arm.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="drive" source="resources/drive.fmu" type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="tau" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="drive" startConnector="tau" endElement="arm" endConnector="tau"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.2">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.002"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""
ARM_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="arm" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters><ssv:Parameter name="K"><ssv:Real value="25.0"/></ssv:Parameter></ssv:Parameters>
</ssv:ParameterSet>
"""


@pytest.fixture()
def hand_written(tmp_path):
    """An SSP written to the standard by hand (no annotation of ours), unpacked in a folder."""
    root = tmp_path / "by_hand"
    (root / "resources").mkdir(parents=True)
    (root / "SystemStructure.ssd").write_text(HAND_WRITTEN)
    (root / "resources" / "arm.ssv").write_text(ARM_SSV)
    (root / "resources" / "arm.fmu").write_bytes(fmu_path({"model": "FlexArms.ElasticJoint.OneLink"}).read_bytes())
    drive = to_structured(["time", "tau"], [np.array([0.0, 0.05, 0.1]), np.array([0.0, 2.0, -1.0])])
    build_table_fmu(drive, root / "resources" / "drive.fmu", "linear", name="drive")
    return root


def test_hand_written_ssp_runs_as_jacobi_with_its_parameter_file(hand_written, schemas, tmp_path):
    for schema in schemas:
        schema.validate(str(hand_written / "SystemStructure.ssd"))
    run = simulate_ssp(hand_written, progress=False)
    archive = tmp_path / "by_hand.ssp"
    with zipfile.ZipFile(archive, "w") as zf:
        for f in sorted(hand_written.rglob("*")):
            if f.is_file():
                zf.write(f, f.relative_to(hand_written).as_posix())
    again = simulate_ssp(archive, progress=False)
    _, values = run_libcosim(archive, ["arm.q", "arm.theta"], 100)
    assert run.complete and len(run.data) == 101
    np.testing.assert_array_equal(again.data["arm.q"], run.data["arm.q"])
    for i, sig in enumerate(["arm.q", "arm.theta"]):
        assert np.max(np.abs(values[:, i] - run.data[sig][1:])) <= 1e-9 * np.ptp(run.data[sig])
    # K = 25 from the .ssv file acted: with the model's K = 100 the arm moves differently
    (hand_written / "resources" / "arm.ssv").write_text(ARM_SSV.replace("25.0", "100.0"))
    assert not np.array_equal(simulate_ssp(hand_written, progress=False).data["arm.q"], run.data["arm.q"])


@pytest.mark.parametrize("edit, message", [
    (('startElement="drive" ', ""), "starts or ends at the system's own connectors"),
    (('source="resources/arm.fmu"', 'source="resources/arm.fmu" type="application/x-ssp-definition"'),
     "component 'arm' is of type application/x-ssp-definition"),
    (('stopTime="0.2"', ""), "no stopTime"),
    (('<osp:FixedStepAlgorithm baseStepSize="0.002"/>', ""), "no step size"),
    (('resources/arm.ssv', "../arm.ssv"), "not a path inside the SSP"),
    (('endElement="arm"', 'endElement="amr"'), "names no component 'amr'"),
    (('version="1.0" name="by_hand"', 'version="2.0" name="by_hand"'), "only SSP 1.0 is supported"),
    (('source="resources/drive.fmu" ', ""), "component 'drive' has no source"),
])
def test_what_the_master_cannot_run_is_refused_by_name(hand_written, edit, message):
    ssd = hand_written / "SystemStructure.ssd"
    text = HAND_WRITTEN.replace(*edit)
    assert text != HAND_WRITTEN
    ssd.write_text(text)
    with pytest.raises(ExchangeError, match=message):
        simulate_ssp(hand_written, progress=False)


def test_model_exchange_implementation_runs_in_the_master(hand_written):
    """implementation="ModelExchange" makes the master integrate the FMU itself."""
    (hand_written / "SystemStructure.ssd").write_text(HAND_WRITTEN.replace(
        'source="resources/arm.fmu"', 'source="resources/arm.fmu" implementation="ModelExchange"'))
    assert [c.kind for c in read_ssp(hand_written).components] == ["me", "cs"]
    run = simulate_ssp(hand_written, progress=False)
    assert run.complete and np.ptp(run.data["arm.q"]) > 1e-3


def test_step_size_hint_must_be_a_multiple_of_the_step(hand_written):
    ssd = hand_written / "SystemStructure.ssd"
    ssd.write_text(HAND_WRITTEN.replace(
        '<ssd:Component name="drive"',
        '<ssd:Component name="drive"').replace(
        '</ssd:Connectors>\n      </ssd:Component>\n    </ssd:Elements>',
        '</ssd:Connectors>\n        <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">'
        '<osp:StepSizeHint value="0.005"/></ssc:Annotation></ssd:Annotations>\n      </ssd:Component>\n'
        '    </ssd:Elements>'))
    with pytest.raises(ExchangeError, match="StepSizeHint 0.005 s is not a whole multiple of the step 0.002 s"):
        simulate_ssp(hand_written, progress=False)


REFERENCE_FMUS = Path(__file__).resolve().parents[1].parent / "shared" / "reference-fmus"
needs_reference_fmus = pytest.mark.skipif(not (REFERENCE_FMUS / "Feedthrough.fmu").is_file(),
                                          reason="../shared/reference-fmus (third-party test FMUs) is absent")


def _feedthrough_pair(tmp_path, tables=None, connections=None):
    fmu = str(REFERENCE_FMUS / "Feedthrough.fmu")
    settings = {"simulation": {"stop": 0.05, "step": 0.01, "algorithm": "jacobi"},
                "components": {"a": {"fmu": fmu, "parameters": {"Int32_input": 7, "Boolean_input": True,
                                                                "String_input": "hello", "Float64_continuous_input": 1.5}},
                               "b": {"fmu": fmu}},
                "connections": connections or ["a.Int32_output -> b.Int32_input", "a.Boolean_output -> b.Boolean_input",
                                               "a.Float64_continuous_output -> b.Float64_continuous_input"]}
    if tables:
        settings["tables"] = tables
    return Scenario("pair", tmp_path / "pair.toml", settings)


@needs_reference_fmus
def test_typed_parameters_and_connections_travel_through_the_ssp(tmp_path, schemas):
    """Another exporter's FMU: Integer, Boolean and String start values go into the SSV with their
    types, typed connections element to element, and the SSP runs in our master and libcosim."""
    path = export_ssp(_feedthrough_pair(tmp_path), tmp_path / "pair.ssp")
    for schema in schemas:
        assert schema.is_valid(_ssd(path))
    assert read_ssp(path).components[0].parameters == {"Int32_input": 7, "Boolean_input": True,
                                                        "String_input": "hello", "Float64_continuous_input": 1.5}
    run = simulate_ssp(path, progress=False)
    assert run.complete, run.error
    assert set(run.data["b.Int32_output"][1:]) == {7.0} and set(run.data["b.Boolean_output"][1:]) == {1.0}
    assert set(run.data["b.Float64_continuous_output"][1:]) == {1.5}
    _, values = run_libcosim(path, ["b.Float64_continuous_output"], 5)
    assert list(values[:, 0]) == [1.5] * 5


@needs_reference_fmus
def test_a_table_feeding_an_integer_input_is_not_exported(tmp_path):
    (tmp_path / "t.csv").write_text("time,mode\n0,1\n1,2\n")
    scenario = _feedthrough_pair(tmp_path, tables={"t": {"csv": str(tmp_path / "t.csv"), "interpolation": "hold"}},
                                 connections=["t.mode -> b.Int32_input"])
    with pytest.raises(ExchangeError, match="b.Int32_input is Integer, and a table FMU has Real outputs only"):
        export_ssp(scenario, tmp_path / "x.ssp")
    assert not (tmp_path / "x.ssp").exists()
