"""The command line ends every failure in one line and an exit code, never in a traceback."""

import pytest

import cosim.cli as cli


def _run_with(monkeypatch, capsys, exc, *extra):
    def boom(args):
        raise exc

    monkeypatch.setattr(cli, "_table1", boom)
    code = cli.main([*extra, "table1"])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("exc, code, line", [
    (KeyboardInterrupt(), 130, "cosim table1: interrupted"),
    (FileNotFoundError(2, "No such file or directory", "x.csv"), 1,
     "cosim table1: error: No such file or directory: x.csv"),
    (ZeroDivisionError("division by zero"), 1,
     "cosim table1: internal error: ZeroDivisionError: division by zero (--debug shows the traceback)"),
])
def test_failures_are_one_line_and_an_exit_code(monkeypatch, capsys, exc, code, line):
    got, err = _run_with(monkeypatch, capsys, exc)
    assert got == code and err == line + "\n"


def test_debug_adds_the_traceback(monkeypatch, capsys):
    code, err = _run_with(monkeypatch, capsys, ZeroDivisionError("division by zero"), "--debug")
    assert code == 1 and err.startswith("Traceback (most recent call last):")
    assert err.endswith("(--debug shows the traceback)\n")


def test_list_names_models_and_scenarios(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "models:" and "  FlexArms.ElasticJoint.OneLink" in out
    assert "scenarios:" in out and "  ej1_tracking" in out


def test_info_lists_variables_with_causality_unit_and_start(library_fmus, capsys):
    assert cli.main(["info", str(library_fmus["FlexArms.ElasticJoint.OneLink"])]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("FlexArms_ElasticJoint_OneLink.fmu: FlexArms.ElasticJoint.OneLink (FMI 2.0, "
                               "ModelExchange + CoSimulation")
    assert lines[1].split() == ["name", "causality", "variability", "type", "unit", "start", "description"]
    assert ["tau", "input", "continuous", "Real", "N.m", "0.0", "motor", "torque"] in [l.split() for l in lines]


def test_info_on_a_missing_or_broken_fmu_is_one_line(tmp_path, capsys):
    assert cli.main(["info", str(tmp_path / "none.fmu")]) == 1
    assert capsys.readouterr().err == f"cosim info: error: {tmp_path / 'none.fmu'}: no such FMU\n"
    (tmp_path / "bad.fmu").write_text("not a zip")
    assert cli.main(["info", str(tmp_path / "bad.fmu")]) == 1
    assert capsys.readouterr().err.startswith(f"cosim info: error: {tmp_path / 'bad.fmu'}: not a readable FMU")


def test_a_closed_pipe_ends_quietly(monkeypatch, capsys):
    code, err = _run_with(monkeypatch, capsys, BrokenPipeError())
    assert code == 141 and err == ""


def test_debug_also_after_the_command(monkeypatch, capsys):
    code, err = _run_with(monkeypatch, capsys, ZeroDivisionError("x"))
    assert "Traceback" not in err
    monkeypatch.setattr(cli, "_table1", lambda args: 1 / 0)
    assert cli.main(["table1", "--debug"]) == 1
    assert capsys.readouterr().err.startswith("Traceback (most recent call last):")
