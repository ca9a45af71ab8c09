"""FMU slaves on fmpy's classes: archive and capability checks, name lookup, typed batched get/set.

:class:`CoSimSlave` wraps an FMI 2.0 Co-Simulation FMU;
:class:`~cosim.master.me_slave.ModelExchangeSlave` wraps a Model Exchange FMU with the master's own
integration and event handling, so the master steps both the same way. Every FMI 2.0 type is
accessed with its own call: Real, Integer and Enumeration (fmi2GetInteger), Boolean, String.
"""

import ctypes
import difflib
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2LastSuccessfulTime, fmi2Terminated, fmi2True

from cosim.errors import FmuError, UnsupportedFmuError, WiringError
from cosim.master.archive import check_archive, check_runnable
from cosim.master.values import GROUPS, coerce_start_value

__all__ = ["check_archive", "check_runnable", "Slave", "CoSimSlave", "open_slave", "GROUPS"]

_CTYPES = {"real": ctypes.c_double, "int": ctypes.c_int, "bool": ctypes.c_int}


class Slave:
    """What both slave kinds share: checks, extraction, variable lookup, typed value access."""

    kind = "cs"

    def __init__(self, name, path, fmu_class, tolerance=None):
        model_id = check_runnable(path, self.kind)
        self.name, self.path = name, Path(path)
        self.md = read_model_description(str(path))
        self.variables = {v.name: v for v in self.md.modelVariables}
        self._dir = tempfile.mkdtemp(prefix=f"cosim_{name}_")
        cwd = os.getcwd()
        try:
            with zipfile.ZipFile(path) as zf:
                zf.extractall(self._dir)
            self.fmu = fmu_class(guid=self.md.guid, unzipDirectory=self._dir, modelIdentifier=model_id,
                                 instanceName=name)
        except BaseException as exc:  # not opened: nothing will close it, so its folder goes now
            os.chdir(cwd)  # fmpy leaves the binaries folder as the working directory when loading fails
            shutil.rmtree(self._dir, ignore_errors=True)
            if isinstance(exc, Exception) and str(exc).startswith("Failed to load shared library"):
                raise UnsupportedFmuError(f"component '{name}' ({Path(path).name}): its binary does not "
                                          f"load: {exc}") from None
            raise
        self.tolerance = tolerance
        self.time = 0.0
        self._instantiated = False
        self._getters = {"real": self.fmu.fmi2GetReal, "int": self.fmu.fmi2GetInteger,
                         "bool": self.fmu.fmi2GetBoolean}
        self._setters = {"real": self.fmu.fmi2SetReal, "int": self.fmu.fmi2SetInteger,
                         "bool": self.fmu.fmi2SetBoolean}

    def lookup(self, var_name):
        """The model variable ``var_name``; a WiringError lists close names when it is unknown."""
        if var_name not in self.variables:
            close = difflib.get_close_matches(var_name, list(self.variables), n=5, cutoff=0.4)
            hint = f"; close names: {', '.join(close)}" if close else ""
            raise WiringError(f"component '{self.name}' ({self.path.name}) has no variable '{var_name}'{hint}")
        return self.variables[var_name]

    def outputs(self):
        return [v.name for v in self.md.modelVariables if v.causality == "output"]

    def inputs(self):
        return [v.name for v in self.md.modelVariables if v.causality == "input"]

    def vrs(self, names):
        """ctypes array of value references for a list of variable names."""
        refs = [self.lookup(n).valueReference for n in names]
        return (ctypes.c_uint * len(refs))(*refs)

    @staticmethod
    def buffer(group, n):
        """A ctypes buffer for ``n`` values of a numeric group ('real', 'int', 'bool')."""
        return (_CTYPES[group] * max(n, 1))()

    def set_reals(self, vrs, values):
        self._call("fmi2SetReal", self.fmu.fmi2SetReal, self.fmu.component, vrs, len(vrs), values)

    def get_reals(self, vrs, values):
        self._call("fmi2GetReal", self.fmu.fmi2GetReal, self.fmu.component, vrs, len(vrs), values)

    def set_values(self, group, vrs, values):
        """Set a batch of one numeric group ('real', 'int' for Integer and Enumeration, 'bool')."""
        self._call(f"fmi2Set{GROUPS[group]}", self._setters[group], self.fmu.component, vrs, len(vrs), values)

    def get_values(self, group, vrs, values):
        self._call(f"fmi2Get{GROUPS[group]}", self._getters[group], self.fmu.component, vrs, len(vrs), values)

    def get_strings(self, vrs):
        """The String values of ``vrs`` (a ctypes array) as Python str."""
        out = (ctypes.c_char_p * max(len(vrs), 1))()
        self._call("fmi2GetString", self.fmu.fmi2GetString, self.fmu.component, vrs, len(vrs), out)
        return [(out[i] or b"").decode("utf-8") for i in range(len(vrs))]

    def set_strings(self, vrs, values):
        arr = (ctypes.c_char_p * max(len(vrs), 1))(*[str(v).encode("utf-8") for v in values])
        self._call("fmi2SetString", self.fmu.fmi2SetString, self.fmu.component, vrs, len(vrs), arr)

    def _call(self, what, fun, *args):
        try:
            status = fun(*args)
        except FMICallException as exc:
            raise FmuError(self.name, self.time, exc.status, what) from None
        if isinstance(status, int) and status > 1:
            raise FmuError(self.name, self.time, status, what)

    def check_start_value(self, name, value=None):
        """The variable ``name`` if a start value may be given for it, else a clear WiringError;
        with ``value``, the value converted to the variable's type (a wrong type is refused)."""
        var = self.lookup(name)
        settable = var.causality in ("parameter", "input") or (
            var.variability != "constant" and var.initial in ("exact", "approx"))
        if not settable:
            hint = " (array sizes are structural: use a class built with that size)" if var.type == "Integer" else ""
            raise WiringError(f"component '{self.name}' ({self.path.name}): {name} is {var.causality}, "
                              f"variability {var.variability}, initial {var.initial}: it cannot be set{hint}")
        if value is None:
            return var
        return var, coerce_start_value(var, value, f"component '{self.name}' ({self.path.name})")

    def set_start_values(self, values):
        """Parameters and start values, by name, before initialization (all checked first)."""
        checked = [self.check_start_value(name, value) for name, value in values.items()]
        for var, value in checked:
            vr = [var.valueReference]
            if var.type == "Real":
                self.fmu.setReal(vr, [value])
            elif var.type in ("Integer", "Enumeration"):
                self.fmu.setInteger(vr, [value])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [value])
            else:
                self.fmu.setString(vr, [value])

    def close(self):
        if self._instantiated:
            self._free_instance()
        shutil.rmtree(self._dir, ignore_errors=True)

    def _free_instance(self):
        self._instantiated = False
        try:
            self.fmu.terminate()
        except (FMICallException, OSError):
            pass
        try:
            self.fmu.freeInstance()
        except (FMICallException, OSError):
            pass
        try:
            self.fmu.freeLibrary()
        except (AttributeError, OSError):
            pass


class CoSimSlave(Slave):
    """A Co-Simulation FMU. ``fixed_step`` is True when it cannot handle a variable
    communication step size (the master then refuses a plan with unequal steps)."""

    kind = "cs"

    def __init__(self, name, path, tolerance=None):
        super().__init__(name, path, FMU2Slave, tolerance)
        self.fixed_step = not self.md.coSimulation.canHandleVariableCommunicationStepSize

    def initialize(self, start_values, t0):
        try:
            self.fmu.instantiate()
            self._instantiated = True
            self.fmu.setupExperiment(tolerance=self.tolerance, startTime=t0)
            self.set_start_values(start_values)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
        except FMICallException as exc:
            raise FmuError(self.name, t0, exc.status, "initialization") from None
        self.time = t0

    def step(self, t, h):
        """fmi2DoStep from t over h; fmi2Discard and fmi2Pending end the run with the reason.

        On fmi2Discard the error says the FMU's fmi2Terminated status and last successful time;
        ``step_completed`` is True on it when the FMU reached t + h and asks to terminate (its
        outputs at t + h are valid, and the master records that row before stopping).
        """
        self.time = t
        try:
            self.fmu.fmi2DoStep(self.fmu.component, t, h, fmi2True)
        except FMICallException as exc:
            detail, completed = self._step_detail(exc.status, t + h)
            error = FmuError(self.name, t, exc.status, "fmi2DoStep", detail)
            error.step_completed = completed
            if completed:
                self.time = t + h
            raise error from None
        self.time = t + h

    def _step_detail(self, status, t_end):
        if status == 5:
            try:
                self.fmu.fmi2CancelStep(self.fmu.component)
            except FMICallException:
                pass
            return "asynchronous steps are not supported by this master; the step was cancelled", False
        if status != 2:
            return "", False
        terminated = last = None
        try:
            terminated = bool(self.fmu.getBooleanStatus(fmi2Terminated))
            text = f"fmi2Terminated = {terminated}"
        except FMICallException as exc:
            text = f"fmi2GetBooleanStatus(fmi2Terminated) failed ({FmuError.STATUS_NAMES.get(exc.status)})"
        try:
            last = self.fmu.getRealStatus(fmi2LastSuccessfulTime)
            text += f", last successful time {last:.9g}"
        except FMICallException:
            pass
        completed = bool(terminated) and last is not None and abs(last - t_end) <= 1e-12 * max(1.0, abs(t_end))
        return f"the FMU discarded the step ({text}); the run stops here", completed


def open_slave(name, path, kind="cs", tolerance=None):
    """Open an FMU as a slave: ``kind`` 'cs' (Co-Simulation) or 'me' (Model Exchange).

    Raises
    ------
    ArchiveError, UnsupportedFmuError
        Before anything is extracted or loaded: an unsafe archive, not FMI 2.0, the interface not
        provided, no linux64 binary.
    """
    if kind == "me":
        from cosim.master.me_slave import ModelExchangeSlave

        return ModelExchangeSlave(name, path, tolerance)
    if kind != "cs":
        raise UnsupportedFmuError(f"component '{name}' ({Path(path).name}): kind '{kind}' is not 'cs' "
                                  "(Co-Simulation) or 'me' (Model Exchange)")
    return CoSimSlave(name, path, tolerance)
