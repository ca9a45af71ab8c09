"""Exception families of FlexArm CoSim, each carrying the context a user needs to act.

One exception type per failure family; every message names the file, line, class,
variable or FMI status involved.
"""

__all__ = [
    "CosimError",
    "ModelicaSyntaxError",
    "UnknownClassError",
    "UnsupportedConstructError",
    "StructureError",
    "UnbalancedModelError",
    "SingularModelError",
    "HigherIndexError",
    "BuildError",
    "BackendUnavailableError",
    "ArchiveError",
    "WiringError",
    "TableError",
    "FmuError",
    "UnsupportedFmuError",
    "SimulationTerminated",
    "ResultTooLargeError",
    "ScenarioError",
    "PlannerError",
    "ConvergenceError",
    "AnalysisError",
    "ExchangeError",
    "InitializationWarning",
    "UnitWarning",
    "SweepError",
]


class CosimError(Exception):
    """Base class of every error this package raises on purpose."""


class ModelicaSyntaxError(CosimError):
    """A Modelica file does not parse.

    Parameters
    ----------
    path : str
        The file.
    line, column : int
        Position of the error (1-based).
    message : str
        What the parser expected.
    """

    def __init__(self, path, line, column, message):
        self.path, self.line, self.column = str(path), line, column
        super().__init__(f"{path}:{line}:{column}: syntax error: {message}")


class UnknownClassError(CosimError):
    """The class to compile does not exist; the message lists close names."""


class UndeclaredNameError(CosimError):
    """A model uses a name it does not declare; the message gives file:line:column and close names."""


class UnknownFunctionError(CosimError):
    """A model calls a function that is neither built in nor in the library (file:line, close names)."""


class UnsupportedConstructError(CosimError):
    """The model uses a Modelica construct the embedded compiler does not translate."""


class StructureError(CosimError):
    """The equations cannot be brought into explicit ODE form."""


class UnbalancedModelError(StructureError):
    """Number of equations differs from the number of unknowns."""


class SingularModelError(StructureError):
    """The equations cannot be solved for their unknowns (structurally or numerically)."""


class HigherIndexError(StructureError):
    """The model constrains states algebraically (DAE index above 1)."""


class BuildError(CosimError):
    """The C compiler or the packaging step failed."""


class BackendUnavailableError(CosimError):
    """A requested compiler backend (omc) is not installed."""


class ArchiveError(CosimError):
    """An FMU archive is unsafe or unreadable (checked before anything is extracted)."""


class WiringError(CosimError):
    """A connection names a component or variable that does not exist (close names listed)."""


class TableError(CosimError):
    """A table source is malformed: non-increasing time, NaN, missing column (file, row, column named)."""


class FmuError(CosimError):
    """An FMU returned an error status during a run.

    Attributes
    ----------
    component : str
    time : float
    status : int
        The FMI status code (3 = fmi2Error, 4 = fmi2Fatal).
    """

    STATUS_NAMES = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal",
                    5: "fmi2Pending"}

    def __init__(self, component, time, status, call, detail=""):
        self.component, self.time, self.status, self.call = component, time, status, call
        text = f"FMU '{component}' returned {self.STATUS_NAMES.get(status, status)} from {call} at t = {time:.6g}"
        super().__init__(text + (f": {detail}" if detail else ""))


class UnsupportedFmuError(CosimError):
    """An FMU the master cannot run as asked, refused before anything runs: not FMI 2.0, no
    linux64 binary, the interface (ME / CS) not provided, a capability flag the run would violate."""


class SimulationTerminated(CosimError):
    """An FMU asked to end the simulation (terminateSimulation): the run ends at that time.

    Attributes
    ----------
    component : str
    time : float
        When the FMU asked to terminate.
    """

    def __init__(self, component, time, where):
        self.component, self.time = component, time
        super().__init__(f"FMU '{component}' requested terminateSimulation ({where}) at t = {time:.9g}: "
                         "the run ends there")


class ResultTooLargeError(CosimError):
    """A run would record more rows than fit in memory or on disk: refused before anything runs
    (steps, rows, bytes needed and available named)."""


class ScenarioError(CosimError):
    """A scenario file is malformed (file and key named)."""


class PlannerError(CosimError):
    """A planner cannot produce the requested feedforward (the reason is named)."""


class ConvergenceError(PlannerError):
    """An iterative planner did not converge.

    Attributes
    ----------
    history : list of float
        The update of every iteration made, in order.
    """

    def __init__(self, message, history):
        self.history = list(history)
        super().__init__(message)


class AnalysisError(StructureError):
    """A model does not fit the structural analysis (not elastic-joint form, not square, ...)."""


class ExchangeError(CosimError):
    """An SSP file or a table FMU cannot be written or read (file, element or attribute named)."""


class InitializationWarning(UserWarning):
    """A state's start value is used as its initial condition without ``fixed = true``.

    Modelica leaves such a start value free (a guess), so other tools may report the
    initialization as underdetermined; the embedded compiler uses it, and says so.
    """


class UnitWarning(UserWarning):
    """A unit string outside the Modelica 3.6 unit grammar: the FMU's UnitDefinitions give no BaseUnit
    for it (the message names the unit and its variables)."""


class SweepError(CosimError):
    """A sweep is malformed (unknown key, malformed range, a key that is not a parameter) or its
    cluster failed; the message names the key, value, file or scheduler."""
