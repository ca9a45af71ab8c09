"""results/<name>/ always holds one run (written into a fresh folder renamed over the old one; an
interrupted run leaves the old one whole); no extracted FMU folder is left behind on any path."""

import hashlib
import os
import tempfile
import zipfile

import pytest

import cosim.cli as cli
import cosim.runner as runner
from cosim.errors import CosimError
from cosim.fmus import FMUS
from cosim.scenario import SCENARIO_DIR

EJ1 = (SCENARIO_DIR / "ej1_tracking.toml").read_text()


def _digest(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def ej1(tmp_path):
    path = tmp_path / "ej1_tracking.toml"
    path.write_text(EJ1)
    return path


def test_a_run_replaces_the_whole_folder_and_an_interrupted_one_leaves_it(ej1, monkeypatch, capsys):
    folder = ej1.parent / "results" / "ej1_tracking"
    assert cli.main(["run", str(ej1)]) == 0
    (folder / "stale.txt").write_text("from another run")
    assert cli.main(["run", str(ej1)]) == 0
    assert "stale.txt" not in _digest(folder)
    before = _digest(folder)
    assert {"result.csv", "result.mat", "metrics.json", "feedforward.csv",
            "no_feedforward/result.csv"} <= set(before)
    mask = os.umask(0)
    os.umask(mask)
    assert folder.stat().st_mode & 0o777 == 0o777 & ~mask
    assert (folder / "result.csv").stat().st_mode & 0o777 == 0o666 & ~mask

    calls = []
    write = runner._write

    def interrupted(*args):
        calls.append(args)
        if len(calls) == 2:  # one run written into the fresh folder, Ctrl-C before the other is
            raise KeyboardInterrupt
        write(*args)

    monkeypatch.setattr(runner, "_write", interrupted)
    assert cli.main(["run", str(ej1)]) == 130
    assert _digest(folder) == before
    assert sorted(p.name for p in folder.parent.iterdir()) == ["ej1_tracking"]  # no temporary folder left


def _cosim_dirs(root):
    return sorted(p.name for p in root.iterdir() if p.name.startswith("cosim_"))


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """tempfile's folder for this test alone (other processes use /tmp too)."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def test_a_failed_wiring_check_leaves_no_fmu_folder(ej1, private_tmp):
    ej1.write_text(EJ1.replace('"plant.theta -> controller.theta[1]"', '"plant.thetaa -> controller.theta[1]"'))
    with pytest.raises(CosimError, match="has no variable 'thetaa'; close names: theta"):
        runner.run_scenario(str(ej1))
    assert _cosim_dirs(private_tmp) == []


def test_an_fmu_that_fails_to_load_leaves_no_folder(ej1, tmp_path, private_tmp, capsys):
    if not (FMUS / "FlexArms_Control_MotorPD.fmu").is_file():
        pytest.skip("needs fmus/ of make install")
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(FMUS / "FlexArms_Control_MotorPD.fmu") as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = b"not a shared library" if item.filename.endswith(".so") else src.read(item)
            dst.writestr(item, data)
    ej1.write_text(EJ1.replace('model = "FlexArms.Control.MotorPD"', f'fmu = "{broken}"'))
    cwd = os.getcwd()
    assert cli.main(["run", str(ej1)]) == 1
    assert "controller' (broken.fmu): its binary does not load" in capsys.readouterr().err
    assert _cosim_dirs(private_tmp) == []
    assert os.getcwd() == cwd  # fmpy changes into the binaries folder: it is restored before removal
