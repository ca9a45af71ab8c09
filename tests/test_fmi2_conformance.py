"""FMI 2.0 conformance of our FMUs: every function in every state, bad arguments, FMU state.

The table below is written from the state tables of the FMI 2.0 standard (section 3.2.3 for
Model Exchange, 4.2.4 for Co-Simulation), not from the wrapper's C table. Entries marked "7"
are the standard's "allowed, but the values are usable for debugging only" in the error state:
the wrapper refuses those (documented in cosim/compiler/c/fmi2_states.h). stepInProgress and
stepCanceled are never entered (fmi2DoStep never returns fmi2Pending).
"""

import ctypes as C
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from fmi2_harness import CS, DISCARD, ERROR, FUNCTIONS, ME, OK, Binary, EventInfo, Instance, doubles, uints

MODELS = ["FlexArms.ElasticJoint.OneLink", "FlexArms.FlexibleLink.OneLinkModal"]
ME_STATES = ["instantiated", "init", "event", "cont", "terminated", "error"]
CS_STATES = ["instantiated", "init", "stepComplete", "stepFailed", "terminated", "error"]

_ME_ALL = "instantiated init event cont terminated"
_CS_ALL = "instantiated init stepComplete stepFailed terminated"
_ME_VALUES = "init event cont terminated error7"
_CS_VALUES = "init stepComplete stepFailed terminated error7"
# function: (states allowed in Model Exchange, states allowed in Co-Simulation); "" = not of that type
STANDARD = {
    "SetDebugLogging": (_ME_ALL + " error", _CS_ALL + " error"),
    "SetupExperiment": ("instantiated", "instantiated"),
    "EnterInitializationMode": ("instantiated", "instantiated"),
    "ExitInitializationMode": ("init", "init"),
    "Terminate": ("event cont", "stepComplete stepFailed"),
    "Reset": (_ME_ALL + " error", _CS_ALL + " error"),
    "GetReal": (_ME_VALUES, _CS_VALUES), "GetInteger": (_ME_VALUES, _CS_VALUES),
    "GetBoolean": (_ME_VALUES, _CS_VALUES), "GetString": (_ME_VALUES, _CS_VALUES),
    "SetReal": ("instantiated init event cont", "instantiated init stepComplete"),
    "SetInteger": ("instantiated init event", "instantiated init stepComplete"),
    "SetBoolean": ("instantiated init event", "instantiated init stepComplete"),
    "SetString": ("instantiated init event", "instantiated init stepComplete"),
    "GetFMUstate": (_ME_ALL + " error7", _CS_ALL + " error7"),
    "SetFMUstate": (_ME_ALL + " error", _CS_ALL + " error"),
    "FreeFMUstate": (_ME_ALL + " error", _CS_ALL + " error"),
    "SerializedFMUstateSize": (_ME_ALL + " error", _CS_ALL + " error"),
    "SerializeFMUstate": (_ME_ALL + " error", _CS_ALL + " error"),
    "DeSerializeFMUstate": (_ME_ALL + " error", _CS_ALL + " error"),
    "GetDirectionalDerivative": (_ME_VALUES, _CS_VALUES),
    "EnterEventMode": ("event cont", ""),
    "NewDiscreteStates": ("event", ""),
    "EnterContinuousTimeMode": ("event", ""),
    "CompletedIntegratorStep": ("cont", ""),
    "SetTime": ("event cont", ""),
    "SetContinuousStates": ("cont", ""),
    "GetEventIndicators": ("init event cont terminated error7", ""),
    "GetContinuousStates": ("init event cont terminated error7", ""),
    "GetDerivatives": ("event cont terminated error7", ""),
    "GetNominalsOfContinuousStates": ("instantiated event cont terminated error7", ""),
    "SetRealInputDerivatives": ("", "instantiated init stepComplete"),
    "GetRealOutputDerivatives": ("", "stepComplete stepFailed terminated error7"),
    "DoStep": ("", "stepComplete"),
    "CancelStep": ("", "stepInProgress"),
    "GetStatus": ("", "stepComplete stepInProgress stepFailed terminated"),
    "GetRealStatus": ("", "stepComplete stepInProgress stepFailed terminated"),
    "GetIntegerStatus": ("", "stepComplete stepInProgress stepFailed terminated"),
    "GetBooleanStatus": ("", "stepComplete stepInProgress stepFailed terminated"),
    "GetStringStatus": ("", "stepComplete stepInProgress stepFailed terminated"),
}
# status kinds these FMUs cannot report (nothing is ever pending): fmi2Discard, as the standard says
DISCARD_WHEN_ALLOWED = {"GetStatus", "GetIntegerStatus", "GetStringStatus"}


def allowed(function, kind, state):
    """The standard's answer, with our choice for the "7" entries (refused)."""
    return state in STANDARD[function][0 if kind == ME else 1].split()


def drive(b, kind, state):
    """A fresh instance brought into ``state`` by a legal call sequence."""
    inst = Instance(b, kind)
    assert inst.c, inst.log
    if state == "error":
        assert inst("CancelStep") == ERROR
        return inst
    if state == "instantiated":
        return inst
    tol = 1e-300 if state == "stepFailed" else 1e-8  # no step can meet 1e-300: fmi2Discard at once
    assert inst("SetupExperiment", 1, tol, 0.0, 0, 0.0) == OK
    assert inst("EnterInitializationMode") == OK
    if state == "init":
        return inst
    assert inst("ExitInitializationMode") == OK
    if state == "stepFailed":  # from rest with no torque the states stay 0 exactly: push the arm
        assert inst("SetReal", uints([b.inputs[0]]), 1, doubles([1.0])) == OK
        assert inst("DoStep", 0.0, 1e-3, 1) == DISCARD, inst.log
    if state == "cont":
        assert inst("EnterContinuousTimeMode") == OK
    if state == "terminated":
        assert inst("Terminate") == OK
    return inst


class _Donor:
    """An FMU state and its serialized bytes, taken from a second instance of the same type."""

    def __init__(self, b, kind):
        self.inst = Instance(b, kind, name=b"donor")
        self.state = C.c_void_p()
        assert self.inst("GetFMUstate", C.byref(self.state)) == OK
        self.size = C.c_size_t()
        assert self.inst("SerializedFMUstateSize", self.state, C.byref(self.size)) == OK
        self.bytes = (C.c_char * self.size.value)()
        assert self.inst("SerializeFMUstate", self.state, self.bytes, self.size) == OK

    def close(self):
        self.inst("FreeFMUstate", C.byref(self.state))
        self.inst.free()


def valid_call(inst, function, donor):
    """Call ``function`` with arguments that are right for the model; return the status."""
    b, nx = inst.b, inst.b.nx
    x, u = doubles([0.0] * nx), b.inputs[0]
    keep = C.c_void_p()
    args = {
        "SetDebugLogging": (1, 0, None), "SetupExperiment": (0, 0.0, 0.0, 0, 0.0),
        "GetReal": (uints([0]), 1, doubles([0.0])), "SetReal": (uints([u]), 1, doubles([0.0])),
        "GetInteger": (None, 0, None), "GetBoolean": (None, 0, None), "GetString": (None, 0, None),
        "SetInteger": (None, 0, None), "SetBoolean": (None, 0, None), "SetString": (None, 0, None),
        "GetFMUstate": (C.byref(keep),), "SetFMUstate": (donor.state,),
        "SerializedFMUstateSize": (donor.state, C.byref(C.c_size_t())),
        "SerializeFMUstate": (donor.state, (C.c_char * donor.size.value)(), donor.size),
        "DeSerializeFMUstate": (donor.bytes, donor.size, C.byref(keep)),
        "GetDirectionalDerivative": (uints([b.derivatives[0]]), 1, uints([b.states[0]]), 1, doubles([1.0]),
                                     doubles([0.0])),
        "NewDiscreteStates": (C.byref(EventInfo()),),
        "CompletedIntegratorStep": (1, C.byref(C.c_int()), C.byref(C.c_int())), "SetTime": (0.0,),
        "SetContinuousStates": (x, nx), "GetEventIndicators": (None, 0), "GetContinuousStates": (x, nx),
        "GetDerivatives": (x, nx), "GetNominalsOfContinuousStates": (x, nx),
        "SetRealInputDerivatives": (uints([u]), 1, (C.c_int * 1)(1), doubles([0.0])),
        "GetRealOutputDerivatives": (None, 0, None, None), "DoStep": (0.0, 1e-3, 1),
        "GetStatus": (0, C.byref(C.c_int())), "GetRealStatus": (2, C.byref(C.c_double())),
        "GetIntegerStatus": (2, C.byref(C.c_int())), "GetBooleanStatus": (3, C.byref(C.c_int())),
        "GetStringStatus": (1, C.byref(C.c_char_p())),
    }
    if function == "FreeFMUstate":
        spare = C.c_void_p()
        assert donor.inst("GetFMUstate", C.byref(spare)) == OK
        return inst("FreeFMUstate", C.byref(spare))
    status = inst(function, *args.get(function, ()))
    if keep.value:
        donor.inst("FreeFMUstate", C.byref(keep))
    return status


def _check_one(b, kind, state, function):
    inst, donor = drive(b, kind, state), _Donor(b, kind)
    try:
        n_log = len(inst.log)
        status = valid_call(inst, function, donor)
        where = f"{'ME' if kind == ME else 'CS'} {state:12s} fmi2{function}"
        if allowed(function, kind, state):
            want = DISCARD if function in DISCARD_WHEN_ALLOWED else OK
            if status != want:
                return f"{where}: allowed, returned {status} (want {want}) {inst.log[n_log:]}"
            if state != "error" and inst.in_error_state():
                return f"{where}: allowed, but the instance is now in the error state"
            return None
        lines = [m for s, m in inst.log[n_log:] if s == ERROR and f"fmi2{function}" in m]
        if status != ERROR or not lines:
            return f"{where}: forbidden, returned {status} with log {inst.log[n_log:]}"
        if not inst.in_error_state():
            return f"{where}: forbidden, but the instance did not enter the error state"
        return None
    finally:
        inst.free()
        donor.close()


def mismatches_for_binary(b):
    """Every function in every reachable state, for a Model Exchange and a Co-Simulation instance."""
    problems = []
    for kind, states in ((ME, ME_STATES), (CS, CS_STATES)):
        for state in states:
            for function in FUNCTIONS:
                problem = _check_one(b, kind, state, function)
                if problem:
                    problems.append(problem)
            inst = drive(b, kind, state)  # the functions that need no instance work in every state
            if b.lib.fmi2GetVersion() != b"2.0" or b.lib.fmi2GetTypesPlatform() != b"default":
                problems.append(f"{state}: fmi2GetVersion / fmi2GetTypesPlatform")
            inst.free()
    return problems


def _bad_calls(b):
    """(state, function, arguments) of calls with a wrong length, value reference, type or NULL."""
    x4, nx, u = doubles([0.0] * b.nx), b.nx, b.inputs[0]
    big, param = b.n_real + 5, b.vr[next(v.name for v in b.md.modelVariables if v.causality == "parameter")]
    garbage = (C.c_char * 64)(*([b"\x07"] * 64))
    me = [("cont", "GetContinuousStates", (x4, 64)), ("cont", "GetContinuousStates", (x4, nx - 1)),
          ("cont", "SetContinuousStates", (x4, 64)), ("cont", "GetDerivatives", (x4, 64)),
          ("cont", "GetNominalsOfContinuousStates", (x4, 64)), ("cont", "GetEventIndicators", (x4, 3)),
          ("cont", "GetContinuousStates", (None, nx)), ("cont", "GetDerivatives", (None, nx)),
          ("cont", "SetContinuousStates", (None, nx)), ("event", "NewDiscreteStates", (None,)),
          ("cont", "CompletedIntegratorStep", (1, None, None)), ("cont", "SetTime", (float("nan"),))]
    common = [("{run}", "GetReal", (uints([big]), 1, doubles([0.0]))),
              ("{run}", "GetReal", (uints([0]), 1, None)), ("{run}", "GetReal", (None, 1, doubles([0.0]))),
              ("{run}", "SetReal", (uints([big]), 1, doubles([0.0]))),
              ("{run}", "SetReal", (uints([param]), 1, doubles([1.0]))),
              ("{run}", "SetReal", (uints([b.derivatives[0]]), 1, doubles([1.0]))),
              ("{run}", "SetReal", (uints([u]), 1, None)),
              ("{run}", "GetInteger", (uints([10 ** 6]), 1, (C.c_int * 1)())),
              ("{run}", "GetBoolean", (uints([10 ** 6]), 1, (C.c_int * 1)())),
              ("{run}", "GetString", (uints([0]), 1, (C.c_char_p * 1)())),
              ("{run}", "SetInteger", (uints([0]), 1, (C.c_int * 1)(1))),
              ("{run}", "SetBoolean", (uints([0]), 1, (C.c_int * 1)(1))),
              ("{run}", "SetString", (uints([0]), 1, (C.c_char_p * 1)(b"a"))),
              ("{run}", "GetDirectionalDerivative", (uints([b.derivatives[0]]), 1, uints([param]), 1,
                                                     doubles([1.0]), doubles([0.0]))),
              ("{run}", "GetDirectionalDerivative", (uints([big]), 1, uints([b.states[0]]), 1,
                                                     doubles([1.0]), doubles([0.0]))),
              ("{run}", "GetDirectionalDerivative", (uints([b.derivatives[0]]), 1, uints([b.states[0]]), 1,
                                                     None, doubles([0.0]))),
              ("{run}", "GetFMUstate", (None,)), ("{run}", "SetFMUstate", (None,)),
              ("{run}", "FreeFMUstate", (None,)),
              ("{run}", "SerializedFMUstateSize", (None, C.byref(C.c_size_t()))),
              ("{run}", "DeSerializeFMUstate", (garbage, 64, C.byref(C.c_void_p()))),
              ("{run}", "DeSerializeFMUstate", (None, 64, C.byref(C.c_void_p()))),
              ("{run}", "SetDebugLogging", (1, 1, (C.c_char_p * 1)(b"noSuchCategory"))),
              ("{run}", "SetDebugLogging", (1, 2, None))]
    cs = [("stepComplete", "SetRealInputDerivatives", (uints([b.states[0]]), 1, (C.c_int * 1)(1), doubles([1.0]))),
          ("stepComplete", "SetRealInputDerivatives", (uints([u]), 1, (C.c_int * 1)(2), doubles([1.0]))),
          ("stepComplete", "SetRealInputDerivatives", (uints([u]), 1, None, doubles([1.0]))),
          ("stepComplete", "GetRealOutputDerivatives", (uints([0]), 1, (C.c_int * 1)(1), doubles([0.0]))),
          ("stepComplete", "DoStep", (5.0, 1e-3, 1)), ("stepComplete", "DoStep", (0.0, -1e-3, 1)),
          ("stepComplete", "DoStep", (0.0, float("nan"), 1)), ("stepComplete", "GetRealStatus", (2, None)),
          ("stepComplete", "GetRealStatus", (99, C.byref(C.c_double()))),
          ("instantiated", "SetupExperiment", (1, -1.0, 0.0, 0, 0.0))]
    return ([(ME, s, f, a) for s, f, a in me] + [(ME, s.format(run="cont"), f, a) for s, f, a in common]
            + [(CS, s.format(run="stepComplete"), f, a) for s, f, a in common] + [(CS, s, f, a) for s, f, a in cs])


def bad_argument_problems(b):
    """Each bad call must give fmi2Error, a log line naming the function, and the error state."""
    problems = []
    for kind, state, function, args in _bad_calls(b):
        inst = drive(b, kind, state)
        n_log = len(inst.log)
        status = inst(function, *args)
        lines = [m for s, m in inst.log[n_log:] if s == ERROR and f"fmi2{function}" in m]
        if status != ERROR or not lines or not inst.in_error_state():
            problems.append(f"{'ME' if kind == ME else 'CS'} {state} fmi2{function}{args}: status {status}, "
                            f"log {inst.log[n_log:]}")
        inst.free()
    return problems


def instantiate_problems(b):
    """fmi2Instantiate refuses a wrong GUID, an empty name and an unknown type (NULL + a log line)."""
    problems = []
    for name, kind, guid in ((b"inst", CS, b"{wrong}"), (b"", CS, None), (b"inst", 7, None)):
        inst = Instance(b, kind, name=name, guid=guid)
        if inst.c or not inst.log:
            problems.append(f"fmi2Instantiate({name}, {kind}, {guid}) was not refused with a log line")
        inst.free()
    if b.lib.fmi2Instantiate(b"inst", CS, b.md.guid.encode(), None, None, 0, 0):
        problems.append("fmi2Instantiate without callbacks returned an instance")
    return problems


def all_problems(b):
    return mismatches_for_binary(b) + bad_argument_problems(b) + instantiate_problems(b)


@pytest.fixture(scope="module")
def binaries(library_fmus, tmp_path_factory):
    out = {}
    for name in MODELS:
        folder = tmp_path_factory.mktemp(name.rsplit(".", 1)[1])
        with zipfile.ZipFile(library_fmus[name]) as zf:
            zf.extractall(folder)
        out[name] = folder
    return out


@pytest.mark.parametrize("name", MODELS)
def test_every_function_in_every_state_answers_as_the_standard_says(binaries, name):
    b = Binary(binaries[name])
    assert mismatches_for_binary(b) == []


@pytest.mark.parametrize("name", MODELS)
def test_bad_lengths_references_types_and_null_pointers_give_fmi2error(binaries, name):
    b = Binary(binaries[name])
    assert bad_argument_problems(b) == [] and instantiate_problems(b) == []


def _libasan():
    out = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True, text=True).stdout.strip()
    return out if os.path.isabs(out) and os.path.exists(out) else None


@pytest.mark.skipif(shutil.which("gcc") is None or _libasan() is None,
                    reason="gcc with AddressSanitizer (libasan) is not installed: the sanitized build cannot run")
@pytest.mark.parametrize("name", MODELS)
def test_conformance_under_address_sanitizer(binaries, name, tmp_path):
    """The same checks against a test-only build with -fsanitize=address, from the FMU's sources."""
    sources = binaries[name] / "sources"
    so = tmp_path / "asan.so"
    files = [str(sources / f) for f in sorted(os.listdir(sources)) if f.endswith(".c")]
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-g", "-fsanitize=address", "-fno-omit-frame-pointer",
                    "-std=c99", f"-I{sources}", *files, "-o", str(so), "-lm"], check=True)
    env = dict(os.environ, LD_PRELOAD=_libasan(), ASAN_OPTIONS="detect_leaks=0:abort_on_error=0",
               PYTHONMALLOC="malloc")  # every allocation through ASan's malloc, the caller's arrays too
    proc = subprocess.run([sys.executable, str(Path(__file__).with_name("fmi2_harness.py")), str(binaries[name]),
                           str(so)], capture_output=True, text=True, env=env, cwd=Path(__file__).parent)
    assert "AddressSanitizer" not in proc.stderr, proc.stderr[-3000:]
    assert proc.returncode == 0 and proc.stdout.strip().endswith("0 mismatches"), proc.stdout[-3000:]


def _run_cs(inst, b, t0, t1, h=0.01):
    tau = uints([b.inputs[0]])
    for k in range(round((t1 - t0) / h)):
        t = t0 + k * h
        assert inst("SetReal", tau, 1, doubles([0.5 + t])) == OK
        assert inst("DoStep", t, h, 1) == OK
    out = doubles([0.0] * b.n_real)
    assert inst("GetReal", uints(list(range(b.n_real))), b.n_real, out) == OK
    return list(out)


def test_fmu_state_restores_and_deserializes_to_the_same_run(binaries):
    """Save at t = 0.2, run to 0.4, restore (directly and from bytes), run again: same values."""
    b = Binary(binaries[MODELS[0]])
    inst = drive(b, CS, "stepComplete")
    _run_cs(inst, b, 0.0, 0.2)
    saved, size = C.c_void_p(), C.c_size_t()
    assert inst("GetFMUstate", C.byref(saved)) == OK
    assert inst("SerializedFMUstateSize", saved, C.byref(size)) == OK
    data = (C.c_char * size.value)()
    assert inst("SerializeFMUstate", saved, data, size) == OK
    first = _run_cs(inst, b, 0.2, 0.4)
    assert inst("SetFMUstate", saved) == OK
    assert _run_cs(inst, b, 0.2, 0.4) == first  # same binary, same arithmetic: bit for bit
    other = drive(b, CS, "instantiated")
    restored = C.c_void_p()
    assert other("DeSerializeFMUstate", data, size, C.byref(restored)) == OK
    assert other("SetFMUstate", restored) == OK
    assert _run_cs(other, b, 0.2, 0.4) == first
    me = drive(b, ME, "cont")  # a Co-Simulation state does not fit a Model Exchange instance
    assert me("SetFMUstate", saved) == ERROR
    for s in (saved, restored):
        inst("FreeFMUstate", C.byref(s))
    for i in (inst, other, me):
        i.free()


def test_rollback_after_a_failed_step(binaries):
    """fmi2Discard leaves "step failed"; restoring a saved state makes fmi2DoStep possible again."""
    b = Binary(binaries[MODELS[0]])
    inst = drive(b, CS, "stepFailed")
    t_last = C.c_double()
    assert inst("GetRealStatus", 2, C.byref(t_last)) == OK and t_last.value == 0.0
    assert inst("DoStep", 0.0, 1e-3, 1) == ERROR  # no step from "step failed"
    good = drive(b, CS, "stepComplete")
    saved = C.c_void_p()
    assert good("GetFMUstate", C.byref(saved)) == OK
    assert inst("SetFMUstate", saved) == OK  # allowed in the error state: rollback
    assert inst("DoStep", 0.0, 1e-3, 1) == OK
    good("FreeFMUstate", C.byref(saved))
    inst.free()
    good.free()


@pytest.mark.parametrize("kind", [ME, CS])
def test_a_pointer_that_is_not_an_fmu_state_is_refused_not_used(binaries, kind):
    """fmusim v0.0.39 passes the state itself to fmi2FreeFMUstate where the standard wants its
    address; a pointer to foreign memory given as a state. Each is fmi2Error with a log line naming
    the function (the FMU does not free or read it as a state), and the real state stays usable."""
    b = Binary(binaries[MODELS[0]])
    inst = drive(b, kind, "stepComplete" if kind == CS else "cont")
    state = C.c_void_p()
    assert inst("GetFMUstate", C.byref(state)) == OK
    garbage = (C.c_char * 4096)(*([b"\x07"] * 4096))
    calls = [("FreeFMUstate", (state,)), ("SetFMUstate", (garbage,)),
             ("SerializedFMUstateSize", (garbage, C.byref(C.c_size_t()))),
             ("FreeFMUstate", (C.byref(C.c_void_p(C.addressof(garbage))),))]
    for function, args in calls:
        n_log = len(inst.log)
        assert inst(function, *args) == ERROR
        assert any(s == ERROR and f"fmi2{function}" in m and "FMU state" in m for s, m in inst.log[n_log:])
    other = drive(b, kind, "stepComplete" if kind == CS else "cont")
    assert other("SetFMUstate", state) == OK  # the state survived the refused calls
    assert other("FreeFMUstate", C.byref(state)) == OK and state.value is None
    inst.free()
    other.free()


def test_a_state_of_another_fmu_is_refused(binaries):
    """Two FMUs of this compiler in one process: a state of one (whose Values differ in size) given
    to the other is fmi2Error, not copied."""
    first, second = (Binary(binaries[name]) for name in MODELS[:2])
    a, b = drive(first, CS, "stepComplete"), drive(second, CS, "stepComplete")
    state = C.c_void_p()
    assert a("GetFMUstate", C.byref(state)) == OK
    n_log = len(b.log)
    assert b("SetFMUstate", state) == ERROR
    assert any("fmi2SetFMUstate" in m and "not an FMU state of this FMU" in m for _, m in b.log[n_log:])
    assert a("FreeFMUstate", C.byref(state)) == OK
    a.free()
    b.free()
