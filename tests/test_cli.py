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
