"""A user's own project outside the repository: cosim init, an own model and scenario (named like
a shipped one), build, run, bless, compare, regress through the CLI; nothing of the repository
changes (git status, and the ignored results/, fmus/, tests/reference/ files untouched)."""

import json
import shutil
import subprocess

import pytest

from cosim.cli import main
from cosim.scenario import REPO, SCENARIO_DIR

STIFF = (REPO / "cosim" / "templates" / "MyArm.mo").read_text().replace("MyArm", "StiffArm").replace(
    "K = 120", "K = 300")


def _repository_state():
    """git status (tracked and untracked files) and every file below the ignored output folders."""
    status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=REPO,
                            capture_output=True, text=True, check=True).stdout
    files = {}
    for folder in ("results", "fmus", "tests/reference"):
        for path in (REPO / folder).rglob("*"):
            if path.is_file():
                stat = path.stat()
                files[str(path.relative_to(REPO))] = (stat.st_mtime_ns, stat.st_size)
    return status, files


@pytest.fixture
def project(tmp_path, monkeypatch):
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("needs git and a git checkout of the repository")
    folder = tmp_path / "myproject"
    assert main(["init", str(folder)]) == 0
    (folder / "StiffArm.mo").write_text(STIFF)
    # the same stem as a shipped scenario: must not touch results/ej1_tracking or tests/reference
    ej1 = (SCENARIO_DIR / "ej1_tracking.toml").read_text()
    (folder / "ej1_tracking.toml").write_text(ej1.replace('"FlexArms.ElasticJoint.OneLink"', '"StiffArm"')
                                              .replace("parameters = { D = 0.0 }", ""))
    (folder / "Broken.mo").write_text("model Broken\n  Real x\nequation\n  der(x) = -x;\nend Broken;\n")
    monkeypatch.chdir(folder)
    return folder


def test_a_project_outside_the_repository(project, capsys):
    before = _repository_state()
    assert main(["build", "StiffArm.mo", "--out", "fmus"]) == 0  # Broken.mo beside it stops nothing
    assert (project / "fmus" / "StiffArm.fmu").is_file()
    assert main(["build", "Broken"]) == 1
    assert capsys.readouterr().err.startswith(f"cosim build: error: {project / 'Broken.mo'}:3:1: syntax error")
    for scenario in ("my_tracking.toml", "ej1_tracking.toml"):
        assert main(["run", scenario]) == 0
        assert main(["bless", scenario]) == 0
        assert main(["compare", scenario]) == 0
    metrics = json.loads((project / "results" / "ej1_tracking" / "metrics.json").read_text())
    # exact feedforward on the user's own arm: the PD corrects microradians (ej1: the same order)
    assert metrics["complete"] and metrics["max_tracking_error"] < 1e-4
    assert (project / "results" / "ej1_tracking" / "no_feedforward" / "result.csv").is_file()
    assert sorted(p.name for p in (project / "references").iterdir()) == ["ej1_tracking.csv", "my_tracking.csv"]
    assert main(["run", "ej1_tracking.toml", "--set", "plant.K=310", "--stop", "1.2", "--out", "stiffer"]) == 0
    stiffer = json.loads((project / "stiffer" / "metrics.json").read_text())
    assert stiffer["steps"] == 1200
    capsys.readouterr()
    assert main(["list"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert {"  MyArm", "  StiffArm", "  my_tracking.toml", "  ej1_tracking.toml", "  ej1_tracking"} <= set(listing)
    assert main(["info", "StiffArm.mo"]) == 0
    assert "K            parameter" in capsys.readouterr().out
    assert main(["regress", "."]) == 0
    assert "ej1_tracking.toml: plant.q: pass" in capsys.readouterr().out
    assert _repository_state() == before


def test_a_changed_own_model_fails_its_own_comparison(project, capsys):
    assert main(["run", "my_tracking.toml"]) == 0 and main(["bless", "my_tracking.toml"]) == 0
    assert main(["run", "my_tracking.toml", "--set", "controller.Kp=420"]) == 0
    assert main(["compare", "my_tracking.toml"]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_init_refuses_to_overwrite(project, capsys):
    assert main(["init", str(project)]) == 1
    assert "already exist" in capsys.readouterr().err


def test_library_roots_from_the_option_and_modelicapath(tmp_path, monkeypatch, capsys):
    lib = tmp_path / "lib" / "MyLib"
    lib.mkdir(parents=True)
    (lib / "package.mo").write_text("package MyLib\nend MyLib;\n")
    (lib / "Decay.mo").write_text("within MyLib;\nmodel Decay\n  Real x(start = 1, fixed = true);\nequation\n"
                                  "  der(x) = -x;\nend Decay;\n")
    (lib / "Broken.mo").write_text("within MyLib;\nmodel Broken\n  Real x\nend Broken;\n")
    out = tmp_path / "out"
    assert main(["--library", str(tmp_path / "lib"), "build", "MyLib.Decay", "--out", str(out)]) == 0
    assert main(["build", "MyLib.Decay", "--out", str(out)]) == 1
    assert "unknown class 'MyLib.Decay'" in capsys.readouterr().err
    monkeypatch.setenv("MODELICAPATH", str(tmp_path / "lib"))
    assert main(["build", "MyLib.Decay", "--out", str(out)]) == 0
    assert main(["build", "MyLib.Broken", "--out", str(out)]) == 1
    assert capsys.readouterr().err.startswith(f"cosim build: error: {lib / 'Broken.mo'}:4:1: syntax error")
