"""Every CLI command on every bad input of issue 18: exit code 1 (130 on Ctrl-C), one line on
stderr naming what went wrong, never a traceback."""

import pytest

import cosim.cli as cli
from cosim.scenario import SCENARIO_DIR

from conftest import TEST_LIBRARY

EJ1 = (SCENARIO_DIR / "ej1_tracking.toml").read_text()
BAD_MO = TEST_LIBRARY / "bad"

# (label, replace this, with that, what the message says): bad values of the scenario file
SCENARIO_INPUTS = [
    ("step = '1ms'", "step = 0.001", 'step = "1ms"', "[simulation] step = '1ms': must be a finite number"),
    ("step = -0.001", "step = 0.001", "step = -0.001", "[simulation] step = -0.001: must be > 0"),
    ("step = 0", "step = 0.001", "step = 0", "[simulation] step = 0: must be > 0"),
    ("every = 0", "every = 1", "every = 0", "[components.controller] every = 0: must be >= 1"),
    ("T = '0.8'", "T = 1.0", 'T = "0.8"', "[planner] T = '0.8': must be a finite number"),
    ("smoothness = 4.5", "smoothness = 4", "smoothness = 4.5", "[planner] smoothness = 4.5: must be an integer"),
    ("kind = 'xx'", 'parameters = { D = 0.0 }', 'parameters = { D = 0.0 }\nkind = "xx"',
     "[components.plant] kind = 'xx': must be one of cs, me"),
    ("planner T = 3.0 > stop = 1.5", "T = 1.0", "T = 3.0",
     "[planner] T = 3.0: the motion ends at 3 s, after [simulation] stop = 1.5"),
    ("unknown key", "stop = 1.5", "stop = 1.5\nstpo = 2", "unknown key 'stpo' in [simulation]; close names: stop"),
    ("TOML syntax", "stop = 1.5", "stop = = 1.5", "Invalid value (at line"),
]
COMMANDS = [["plan"], ["run"], ["compare"], ["bless"], ["ssp", "export", "{tmp}/x.ssp"]]


def _cli(argv, capsys):
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    # the error is one line; before it may stand the FMU resolver's notes ("rebuilding X.fmu: ...")
    lines = [line for line in err.splitlines() if not line.startswith("rebuilding ")]
    assert len(lines) == 1 and err.endswith("\n"), err
    return code, lines[0]


def _scenario(tmp_path, old, new):
    assert old in EJ1
    path = tmp_path / "ej1_tracking.toml"
    path.write_text(EJ1.replace(old, new, 1))
    return path


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c[:2]))
@pytest.mark.parametrize("label, old, new, message", SCENARIO_INPUTS, ids=[i[0] for i in SCENARIO_INPUTS])
def test_every_command_names_a_bad_scenario_value(tmp_path, capsys, command, label, old, new, message):
    path = _scenario(tmp_path, old, new)
    argv = [a.format(tmp=tmp_path) for a in command]
    code, err = _cli(argv[:1] + argv[1:] + [str(path)] if argv[0] != "ssp" else argv + [str(path)], capsys)
    assert code == 1
    assert err.startswith(f"cosim {argv[0]}: error: {path}") and message in err, err
    assert not (tmp_path / "results").exists() and not (tmp_path / "x.ssp").exists()


OTHER_INPUTS = [  # (argv, what stderr says)
    (["run", "{ej1}", "--set", "controller.Kp=high"],
     "ej1_tracking.toml: component 'controller' (FlexArms_Control_MotorPD.fmu): Kp is Real; the value 'high'"),
    (["run", "{ej1}", "--step", "1ms"], "ej1_tracking.toml (command line): [simulation] step = '1ms': must be a finite number"),
    (["run", "{ej1}", "--set", "simulation.stpo=3"], "unknown key 'stpo' in [simulation]"),
    (["run", "{ej1}", "--set", "Kp"], "--set 'Kp': write KEY=VALUE"),
    (["run", "--all", "--stop", "3"], "apply to one scenario, not --all"),
    (["bless", "{nocompare}"], "no [compare] section: nothing to bless"),
    (["compare", "{nocompare}"], "no [compare] section"),
    (["bless", "{ej1}"], "ej1_tracking/result.csv does not exist (run it first: cosim run {ej1})"),
    (["compare", "{ej1}"], "ej1_tracking/result.csv does not exist (run it first: cosim run {ej1})"),
    (["ssp", "export", "{tmp}/x.ssp"], "which scenario?"),
    (["report"], "metrics.json does not exist: run the scenarios first (cosim run --all)"),
    (["run", "nonexistent"], "unknown scenario 'nonexistent'; scenarios: ej1_motor_trajectory"),
    (["build", str(BAD_MO / "UndeclaredName" / "UndeclaredName.mo"), "--out", "{tmp}"],
     f"{BAD_MO}/UndeclaredName/UndeclaredName.mo:7:18: undeclared variable 'qq'"),
    (["build", str(BAD_MO / "UnknownFunction" / "UnknownFunction.mo"), "--out", "{tmp}"],
     f"{BAD_MO}/UnknownFunction/UnknownFunction.mo:4:12: unknown function 'sine'"),
    (["build", str(BAD_MO / "EndName" / "EndName.mo"), "--out", "{tmp}"],
     "EndName.mo:5:5: syntax error: 'end EndNameX;' closes class 'EndName' (opened at line 1)"),
    (["build", "MyOneLink.mo"], "MyOneLink.mo: no such Modelica file"),
    (["build", "FlexArms.ElasticJoint.OneLnk"], "unknown class 'FlexArms.ElasticJoint.OneLnk'; close names: "
                                                "FlexArms.ElasticJoint.OneLink"),
    (["--library", "{tmp}/nolib", "list"], "no such Modelica library folder or file: "),
    (["info", "{tmp}/none.fmu"], "none.fmu: no such FMU"),
    (["init", "{existing}"], "already exist(s): nothing written"),
]


@pytest.fixture
def inputs(tmp_path, monkeypatch):
    import cosim.reports.flexible as flexible

    ej1 = _scenario(tmp_path, "stop = 1.5", "stop = 1.5")
    nocompare = tmp_path / "nocompare.toml"
    nocompare.write_text(EJ1[:EJ1.index("# Tube:")] + EJ1[EJ1.index("[variants"):])
    existing = tmp_path / "existing"
    cli.main(["init", str(existing)])
    monkeypatch.setattr(cli, "REPORTS", ["cosim.reports.flexible:table"])  # as before any run:
    monkeypatch.setattr(flexible.table, "__defaults__", (tmp_path / "results",))  # an empty results/
    monkeypatch.chdir(tmp_path)
    return {"ej1": ej1, "nocompare": nocompare, "tmp": tmp_path, "existing": existing}


@pytest.mark.parametrize("argv, message", OTHER_INPUTS, ids=[" ".join(a[:2]) for a, _ in OTHER_INPUTS])
def test_other_bad_inputs_are_one_line(inputs, capsys, argv, message):
    capsys.readouterr()
    code, err = _cli([a.format(**inputs) for a in argv], capsys)
    assert code == 1 and message.format(**inputs) in err, err


def test_ctrl_c_is_exit_130_and_one_line(inputs, capsys, monkeypatch):
    import cosim.runner as runner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "simulate", interrupted)
    code, err = _cli(["run", str(inputs["ej1"])], capsys)
    assert code == 130 and err == "cosim run: interrupted"
