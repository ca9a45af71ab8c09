"""The FMU resolver never runs a stale FMU: it rebuilds one whose Modelica source (or compiler)
changed since it was built, and says so."""

import shutil
from pathlib import Path

import pytest
from fmpy import read_model_description

from cosim.compiler import build
from cosim.compiler import provenance
from cosim.compiler.library import DEFAULT_LIBRARY
from cosim.fmus import model_fmu
from cosim.runner import run_scenario

ONE_LINK = "FlexArms.ElasticJoint.OneLink"


def _start(path, name):
    return float(next(v.start for v in read_model_description(str(path)).modelVariables if v.name == name))


@pytest.fixture()
def library(tmp_path):
    root = tmp_path / "lib"
    shutil.copytree(DEFAULT_LIBRARY, root)
    return root


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """OneLink built once from an unchanged copy of the library, for the tests that start from an
    up-to-date FMU (the record's library digest names files relative to their root, so the FMU is
    up to date for every unchanged copy)."""
    root = tmp_path_factory.mktemp("built")
    shutil.copytree(DEFAULT_LIBRARY, root / "lib")
    return model_fmu(ONE_LINK, root / "fmus", roots=[root / "lib"])


def _up_to_date(built, fmus):
    fmus.mkdir()
    return Path(shutil.copy2(built, fmus / built.name))


def _edit(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))


def test_an_edited_parameter_rebuilds_the_fmu(library, tmp_path, capsys):
    fmus = tmp_path / "fmus"
    path = model_fmu(ONE_LINK, fmus, roots=[library])
    assert _start(path, "K") == 100.0
    capsys.readouterr()
    assert model_fmu(ONE_LINK, fmus, roots=[library]) == path and capsys.readouterr().err == ""
    _edit(library / "FlexArms" / "ElasticJoint" / "OneLink.mo", "K = 100", "K = 50")
    model_fmu(ONE_LINK, fmus, roots=[library])
    assert capsys.readouterr().err == f"rebuilding {path}: its Modelica source changed since it was built\n"
    assert _start(path, "K") == 50.0


def test_an_edit_elsewhere_in_the_library_does_not_rebuild(library, built, tmp_path, capsys):
    fmus = tmp_path / "fmus"
    path = _up_to_date(built, fmus)
    assert model_fmu(ONE_LINK, fmus, roots=[library]) == path and capsys.readouterr().err == ""
    built = path.stat().st_mtime_ns
    (library / "FlexArms" / "Control" / "MotorPD.mo").write_text(
        (library / "FlexArms" / "Control" / "MotorPD.mo").read_text() + "// a comment\n")
    capsys.readouterr()
    model_fmu(ONE_LINK, fmus, roots=[library])
    assert capsys.readouterr().err == ""  # the flattened class is the same: not rebuilt
    assert provenance.read_record(path)["library"] == provenance.library_digest([library])  # noted once
    assert path.stat().st_mtime_ns != built and _start(path, "K") == 100.0


def test_a_changed_compiler_or_a_foreign_fmu_rebuilds(library, built, tmp_path, capsys, monkeypatch):
    fmus = tmp_path / "fmus"
    path = _up_to_date(built, fmus)
    monkeypatch.setattr(provenance, "compiler_digest", lambda: "another compiler")
    capsys.readouterr()
    model_fmu(ONE_LINK, fmus, roots=[library])
    assert capsys.readouterr().err == f"rebuilding {path}: the compiler changed since it was built\n"
    monkeypatch.undo()
    path.write_bytes(b"not an FMU")
    model_fmu(ONE_LINK, fmus, roots=[library])
    assert "carries no build record" in capsys.readouterr().err


def test_a_stale_fmu_is_rebuilt_before_a_run(library, tmp_path, capsys):
    # The case: the FMU in the FMU folder was built from K = 50 while the library says
    # K = 100. Run as it was, the tracking error is 0.093 rad; rebuilt, 3.6e-6 rad.
    _edit(library / "FlexArms" / "ElasticJoint" / "OneLink.mo", "K = 100", "K = 50")
    fmus = tmp_path / "fmus"
    (stale,) = build([ONE_LINK], out_dir=fmus, roots=[library])
    assert _start(stale, "K") == 50.0
    capsys.readouterr()
    metrics = run_scenario("ej1_tracking", results=tmp_path / "results", fmu_dir=fmus,
                           overrides={"variants": {}})
    assert f"rebuilding {stale}: its Modelica source changed" in capsys.readouterr().err
    assert _start(stale, "K") == 100.0
    assert metrics["max_tracking_error"] < 1e-5


def test_the_parsed_library_is_shared_until_a_file_changes_and_nobody_changes_it(library, tmp_path):
    """parse_library caches the tree by the files' bytes: the same object while nothing changes,
    a new one after an edit that keeps the file's size (K = 100 -> K = 50.); flattening every
    class of the library and building one FMU from it leave the shared tree as it was."""
    import pickle

    from cosim.compiler import default_models
    from cosim.compiler.frontend import flatten_class
    from cosim.compiler.library import parse_library

    tree = parse_library([library])
    assert parse_library([library]) is tree
    before = pickle.dumps(tree, protocol=4)
    for name in default_models():
        flatten_class(tree, name)
    build([ONE_LINK], out_dir=tmp_path / "fmus", roots=[library])
    assert parse_library([library]) is tree and pickle.dumps(tree, protocol=4) == before
    source = library / "FlexArms" / "ElasticJoint" / "OneLink.mo"
    size = source.stat().st_size
    _edit(source, "K = 100", "K = 50.")
    assert source.stat().st_size == size
    edited = parse_library([library])
    assert edited is not tree
    k = edited.classes["FlexArms"].classes["ElasticJoint"].classes["OneLink"].symbols["K"]
    assert "50.0" in str(k.class_modification) and "100" not in str(k.class_modification)
