"""Every FMU shipped validates with fmpy and needs nothing but libc/libm at run time."""

import re
import subprocess
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

ALLOWED_LIBS = re.compile(r"^(linux-vdso\.so\.1|libc\.so\.6|libm\.so\.6|/lib64/ld-linux-x86-64\.so\.2|ld-linux-x86-64\.so\.2)$")


def test_library_builds_both_first_models(library_fmus):
    assert {"FlexArms.ElasticJoint.OneLink", "FlexArms.Control.MotorPD"} <= set(library_fmus)
    for name, path in library_fmus.items():
        assert path.name == name.replace(".", "_") + ".fmu"


def test_every_library_state_has_fixed_start(library_warnings):
    # the compiler warns for each state whose start value lacks fixed = true (frontend)
    assert library_warnings == []


def test_validate_fmu_reports_no_problem(library_fmus, test_fmus):
    for path in list(library_fmus.values()) + list(test_fmus.values()):
        assert validate_fmu(str(path)) == [], path.name


def _linked_libraries(so_path):
    out = subprocess.run(["ldd", str(so_path)], capture_output=True, text=True, check=True).stdout
    return [line.split()[0] for line in out.splitlines() if line.strip()]


def test_binaries_link_only_libc_and_libm(library_fmus, tmp_path):
    for path in library_fmus.values():
        with zipfile.ZipFile(path) as zf:
            so_name = next(n for n in zf.namelist() if n.startswith("binaries/linux64/") and n.endswith(".so"))
            zf.extract(so_name, tmp_path)
        libs = _linked_libraries(tmp_path / so_name)
        assert libs and all(ALLOWED_LIBS.match(lib) for lib in libs), libs


def test_model_description_carries_modelica_metadata(library_fmus):
    md = read_model_description(str(library_fmus["FlexArms.ElasticJoint.OneLink"]))
    assert md.modelExchange and md.coSimulation
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    var = {v.name: v for v in md.modelVariables}
    assert var["q"].causality == "output" and var["q"].unit == "rad" and var["q"].description == "link angle"
    assert var["tau"].causality == "input" and var["tau"].unit == "N.m"
    assert var["K"].causality == "parameter" and var["K"].start == "100.0"
    assert var["der(dq)"].derivative is var["dq"]
    assert md.defaultExperiment.stopTime == "3.0" and md.defaultExperiment.stepSize == "0.001"
    # der(dq) depends on q, theta, dq, dtheta (not on tau); der(dtheta) on tau too
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.derivatives}
    assert deps["der(dq)"] == sorted(["q", "theta", "dq", "dtheta"])
    assert deps["der(dtheta)"] == sorted(["q", "theta", "dq", "dtheta", "tau"])
    assert deps["der(q)"] == ["dq"]


def test_motor_pd_names_follow_modelica_arrays(library_fmus):
    md = read_model_description(str(library_fmus["FlexArms.Control.MotorPD"]))
    names = {v.name: v for v in md.modelVariables}
    for name in ("tau_d[1]", "theta_d[1]", "dtheta_d[1]", "theta[1]", "dtheta[1]"):
        assert names[name].causality == "input"
    assert names["tau[1]"].causality == "output"
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert deps["tau[1]"] == sorted(["tau_d[1]", "theta_d[1]", "dtheta_d[1]", "theta[1]", "dtheta[1]"])
    assert names["N"].type == "Integer" and names["N"].variability == "constant"
