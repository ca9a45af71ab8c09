"""Shared fixtures: FMUs built fresh from the current sources into a temporary folder."""

import warnings
from pathlib import Path

import pytest

from cosim.compiler import build, default_models
from cosim.errors import InitializationWarning

TESTS = Path(__file__).resolve().parent
TEST_LIBRARY = TESTS / "modelica"


@pytest.fixture(scope="session")
def library_fmus(tmp_path_factory):
    """Every model of the FlexArms library, built by the embedded compiler: {class name: path}."""
    out = tmp_path_factory.mktemp("fmus")
    names = default_models()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InitializationWarning)
        fmus = dict(zip(names, build(names, out_dir=out)))
    LIBRARY_WARNINGS.extend(str(w.message) for w in caught if issubclass(w.category, InitializationWarning))
    return fmus


LIBRARY_WARNINGS = []  # InitializationWarning messages of the library build (library_fmus)


@pytest.fixture(scope="session")
def library_warnings(library_fmus):
    """The InitializationWarning messages that building the library gave."""
    return list(LIBRARY_WARNINGS)


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory):
    """The compiler test models of tests/modelica/CompilerTests: {class name: path}."""
    out = tmp_path_factory.mktemp("test_fmus")
    names = ["CompilerTests.MassMatrix", "CompilerTests.NonlinearBlock"]
    return dict(zip(names, build(names, out_dir=out, roots=[TEST_LIBRARY / "CompilerTests"])))
