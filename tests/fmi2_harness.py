"""A raw ctypes FMI 2.0 caller for the conformance tests: every function, any state, any argument.

fmpy's wrappers check arguments and raise before the FMU sees a bad call; this one passes
exactly what it is given, so the FMU's own checks are what is tested. Runnable as a script
(``python fmi2_harness.py FMU_DIR SO``) so that the same checks run in a process started with
AddressSanitizer preloaded; it prints one line per mismatch and exits 1 when there is any.
"""

import ctypes as C
import sys
from pathlib import Path

from fmpy import read_model_description

__all__ = ["Binary", "Instance", "OK", "WARNING", "DISCARD", "ERROR", "ME", "CS"]

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
ME, CS = 0, 1
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = 0, 1, 2, 3  # fmi2StatusKind

_LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)


class _Callbacks(C.Structure):
    _fields_ = [("logger", _LOGGER), ("allocateMemory", C.c_void_p), ("freeMemory", C.c_void_p),
                ("stepFinished", C.c_void_p), ("componentEnvironment", C.c_void_p)]


class EventInfo(C.Structure):
    _fields_ = [("newDiscreteStatesNeeded", C.c_int), ("terminateSimulation", C.c_int),
                ("nominalsOfContinuousStatesChanged", C.c_int), ("valuesOfContinuousStatesChanged", C.c_int),
                ("nextEventTimeDefined", C.c_int), ("nextEventTime", C.c_double)]


P, D, I, U, S = C.c_void_p, C.c_double, C.c_int, C.c_uint, C.c_size_t
_SIGNATURES = {
    "SetDebugLogging": [I, S, P], "SetupExperiment": [I, D, D, I, D], "EnterInitializationMode": [],
    "ExitInitializationMode": [], "Terminate": [], "Reset": [],
    "GetReal": [P, S, P], "GetInteger": [P, S, P], "GetBoolean": [P, S, P], "GetString": [P, S, P],
    "SetReal": [P, S, P], "SetInteger": [P, S, P], "SetBoolean": [P, S, P], "SetString": [P, S, P],
    "GetFMUstate": [P], "SetFMUstate": [P], "FreeFMUstate": [P], "SerializedFMUstateSize": [P, P],
    "SerializeFMUstate": [P, P, S], "DeSerializeFMUstate": [P, S, P],
    "GetDirectionalDerivative": [P, S, P, S, P, P],
    "EnterEventMode": [], "NewDiscreteStates": [P], "EnterContinuousTimeMode": [],
    "CompletedIntegratorStep": [I, P, P], "SetTime": [D], "SetContinuousStates": [P, S],
    "GetEventIndicators": [P, S], "GetContinuousStates": [P, S], "GetDerivatives": [P, S],
    "GetNominalsOfContinuousStates": [P, S],
    "SetRealInputDerivatives": [P, S, P, P], "GetRealOutputDerivatives": [P, S, P, P],
    "DoStep": [D, D, I], "CancelStep": [], "GetStatus": [I, P], "GetRealStatus": [I, P],
    "GetIntegerStatus": [I, P], "GetBooleanStatus": [I, P], "GetStringStatus": [I, P],
}
FUNCTIONS = list(_SIGNATURES)


def doubles(values):
    return (C.c_double * max(len(values), 1))(*values)


def uints(values):
    return (C.c_uint * max(len(values), 1))(*values)


class Binary:
    """The shared library of an unpacked FMU and what its model description says."""

    def __init__(self, fmu_dir, so_path=None):
        fmu_dir = Path(fmu_dir)
        self.md = read_model_description(str(fmu_dir / "modelDescription.xml"))
        mid = self.md.coSimulation.modelIdentifier
        self.lib = C.CDLL(str(so_path or fmu_dir / "binaries" / "linux64" / f"{mid}.so"))
        for name, args in _SIGNATURES.items():
            f = getattr(self.lib, "fmi2" + name)
            f.argtypes, f.restype = [P, *args], C.c_int
        self.lib.fmi2Instantiate.argtypes = [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, P, C.c_int, C.c_int]
        self.lib.fmi2Instantiate.restype = P
        self.lib.fmi2FreeInstance.argtypes, self.lib.fmi2FreeInstance.restype = [P], None
        self.lib.fmi2GetVersion.restype = self.lib.fmi2GetTypesPlatform.restype = C.c_char_p
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables if v.type == "Real"}
        self.nx = self.md.numberOfContinuousStates
        self.inputs = [v.valueReference for v in self.md.modelVariables if v.causality == "input"]
        self.states = [d.variable.derivative.valueReference for d in self.md.derivatives]
        self.derivatives = [d.variable.valueReference for d in self.md.derivatives]
        self.n_real = sum(1 for v in self.md.modelVariables if v.type == "Real")


class Instance:
    """One instance; every call returns the status and records the log lines."""

    def __init__(self, binary, kind, name=b"inst", guid=None):
        self.b, self.kind, self.log = binary, kind, []
        self._logger = _LOGGER(lambda env, inst, status, cat, msg: self.log.append((status, msg.decode())))
        self._cb = _Callbacks(self._logger, None, None, None, None)
        guid = binary.md.guid.encode() if guid is None else guid
        self.c = binary.lib.fmi2Instantiate(name, kind, guid, b"file:///tmp", C.byref(self._cb), 0, 0)

    def __call__(self, name, *args):
        return getattr(self.b.lib, "fmi2" + name)(self.c, *args)

    def free(self):
        if self.c:
            self.b.lib.fmi2FreeInstance(self.c)
            self.c = None

    def in_error_state(self):
        """fmi2GetFMUstate is allowed in every state but the error state."""
        s = C.c_void_p()
        status = self("GetFMUstate", C.byref(s))
        if status == OK:
            self("FreeFMUstate", C.byref(s))
            return False
        return True


def main(argv):
    from test_fmi2_conformance import all_problems
    problems = all_problems(Binary(argv[1], argv[2] if len(argv) > 2 else None))
    for line in problems:
        print(line)
    print(f"{len(problems)} mismatches")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
