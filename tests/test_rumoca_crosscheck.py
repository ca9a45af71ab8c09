"""rumoca, an independent Modelica compiler, agrees with our FMUs (cosim.compiler.crosscheck)."""

import pytest

pytest.importorskip("rumoca", reason="rumoca (PyPI, a dev dependency) is not installed: no cross-check")

from cosim.compiler.crosscheck import crosscheck, wrapper_source  # noqa: E402

# cheap representatives: an elastic joint, a flexible link, a controller without states
MODELS = ["FlexArms.ElasticJoint.OneLink", "FlexArms.FlexibleLink.OneLinkModal", "FlexArms.Control.MotorPD2"]


def test_wrapper_drives_array_inputs_as_a_whole():
    text = wrapper_source("A.B", ["u", "v[1]", "v[2]"])
    assert "    A.B m;" in text and "m.u = 0.05 + 0.1*sin(" in text and "m.v = {0.05 + 0.1*sin(" in text


@pytest.mark.parametrize("name", MODELS)
def test_rumoca_agrees_with_our_fmu(name):
    check = crosscheck(name)
    assert check.max_difference is not None, check.reason
    # both solvers at rtol 1e-12 over 1 s; the library-wide run (python -m cosim.compiler.crosscheck)
    # gives at most 2.2e-7, from the stiffer modal models
    assert check.compared >= 2 and check.max_difference < 1e-6
