"""A Model Exchange FMU stepped like a Co-Simulation slave: the master integrates it and handles its
events per FMI 2.0.

Within a communication step [t, t + h] the slave integrates with CVode
(:class:`~cosim.master.me_integrator.EventIntegrator`) and stops at

- time events (the nextEventTime the FMU announced; one within 1e-12 relative of t + h is taken
  at t + h, so the row at t + h shows the values after it),
- state events (an event indicator changes sign; CVode locates the crossing),
- step events (fmi2CompletedIntegratorStep asks for event mode),

enters Event Mode, iterates fmi2NewDiscreteStates until no new discrete states are needed,
returns to Continuous-Time Mode and restarts the integrator from the states it reads back (so a
reinit takes effect). A changed discrete input (Integer, Boolean, Enumeration, String, discrete
Real) is set in Event Mode and handled as an event at the communication point; continuous Real
inputs are set in Continuous-Time Mode and restart the integrator (they are held over the step).
terminateSimulation, from any of these, ends the run at that time
(:class:`~cosim.errors.SimulationTerminated`).
"""

import ctypes
from dataclasses import dataclass

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model

from cosim.errors import FmuError, SimulationTerminated
from cosim.master.fmu import Slave
from cosim.master.me_integrator import EventIntegrator
from cosim.master.values import group_of

__all__ = ["ModelExchangeSlave", "Event"]

_MAX_ITERATIONS = 1000


@dataclass(frozen=True)
class Event:
    """One event: its time, kind ('initial', 'time', 'state', 'step', 'input'), and the continuous
    states just before and just after it."""

    time: float
    kind: str
    before: np.ndarray
    after: np.ndarray


def _close(a, b):
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


class ModelExchangeSlave(Slave):
    """A Model Exchange FMU integrated by the master (CVode, rtol = tolerance or 1e-8).

    Attributes
    ----------
    events : list of Event
        Every event handled, in order.
    """

    kind = "me"
    fixed_step = False

    def __init__(self, name, path, tolerance=None):
        super().__init__(name, path, FMU2Model, tolerance)
        self.nx = self.md.numberOfContinuousStates
        self.nz = self.md.numberOfEventIndicators
        self.needs_step_call = self.md.modelExchange.needsCompletedIntegratorStep
        self.events = []
        self._solver = None
        self._next_event = None
        self._in_event = False
        self._restart = False
        # (group, value reference) of what may change only in Event Mode: discrete inputs and any
        # parameter a connection drives (value references are unique per type only)
        self._discrete = {(group_of(v), v.valueReference) for v in self.md.modelVariables
                          if v.causality in ("input", "parameter") and v.variability != "continuous"}
        self._last = {}

    def _fmi(self, what, fun, *args):
        try:
            return fun(*args)
        except FMICallException as exc:
            raise FmuError(self.name, self.time, exc.status, what) from None

    def initialize(self, start_values, t0):
        self.time = t0
        fmu = self.fmu
        self._fmi("fmi2Instantiate", fmu.instantiate)
        self._instantiated = True
        self._fmi("fmi2SetupExperiment", fmu.setupExperiment, self.tolerance, t0)
        self.set_start_values(start_values)
        self._fmi("fmi2EnterInitializationMode", fmu.enterInitializationMode)
        self._fmi("fmi2ExitInitializationMode", fmu.exitInitializationMode)
        self._in_event = True
        self._settle("initial")
        if self.nx or self.nz:
            self._solver = EventIntegrator(fmu, self.nx, self.nz, t0, self.tolerance or 1e-8)

    def _states(self):
        x = np.zeros(self.nx)
        if self.nx:
            self._fmi("fmi2GetContinuousStates", self.fmu.getContinuousStates,
                      x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), self.nx)
        return x

    def _enter_event_mode(self):
        if not self._in_event:
            self._fmi("fmi2EnterEventMode", self.fmu.enterEventMode)
            self._in_event = True

    def _settle(self, kind):
        """Finish an open Event Mode: iterate the discrete states, back to Continuous-Time Mode."""
        if not self._in_event:
            return
        before = self._states()
        for _ in range(_MAX_ITERATIONS):
            needed, terminate, _, _, defined, t_next = self._fmi("fmi2NewDiscreteStates",
                                                                  self.fmu.newDiscreteStates)
            if terminate:
                raise SimulationTerminated(self.name, self.time, f"{kind} event")
            if not needed:
                break
        else:
            raise FmuError(self.name, self.time, 3, "fmi2NewDiscreteStates",
                           f"no fixed point after {_MAX_ITERATIONS} event iterations")
        self._next_event = t_next if defined else None
        self._fmi("fmi2EnterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
        self._in_event = False
        self._restart = True
        self.events.append(Event(self.time, kind, before, self._states()))

    def set_reals(self, vrs, values):
        self.set_values("real", vrs, values)

    def set_values(self, group, vrs, values):
        """Changed continuous inputs directly (the integrator restarts: the input jumps), changed
        discrete ones in Event Mode; unchanged values are not set again."""
        key = (group, tuple(vrs))
        new = list(values[: len(vrs)])
        if self._last.get(key) == new:
            return
        discrete = [(group, vrs[i]) in self._discrete for i in range(len(vrs))]
        old = self._last.get(key) or [None] * len(vrs)
        if any(d and o != v for d, o, v in zip(discrete, old, new)):
            self._enter_event_mode()
        if not self._in_event and any(discrete):
            cont = [i for i, d in enumerate(discrete) if not d]
            if cont:
                super().set_values(group, *_subset(vrs, values, cont))
        else:
            super().set_values(group, vrs, values)
        self._last[key] = new
        self._restart = True

    def set_strings(self, vrs, values):
        if any(self._last.get(("string", vr)) != v for vr, v in zip(vrs, values)):
            self._enter_event_mode()
            super().set_strings(vrs, values)
            self._last.update({("string", vr): v for vr, v in zip(vrs, values)})

    def get_values(self, group, vrs, values):
        self._settle("input")
        super().get_values(group, vrs, values)

    def get_reals(self, vrs, values):
        self.get_values("real", vrs, values)

    def get_strings(self, vrs):
        self._settle("input")
        return super().get_strings(vrs)

    def _after_step(self, time):
        if not self.needs_step_call:
            return False
        self.time = time
        enter, terminate = self._fmi("fmi2CompletedIntegratorStep", self.fmu.completedIntegratorStep)
        if terminate:
            raise SimulationTerminated(self.name, time, "fmi2CompletedIntegratorStep")
        return enter

    def _segment(self, time, t_end):
        """The end of the next integration segment and whether a time event lies there."""
        t_ev = self._next_event
        if t_ev is None or (t_ev > t_end and not _close(t_ev, t_end)):
            return t_end, False
        if _close(t_ev, t_end):
            return t_end, True
        return max(t_ev, time), True

    def step(self, t, h):
        """Integrate from t to t + h, handling every event on the way."""
        self.time = t
        t_end = t + h
        self._settle("input")
        if self._restart and self._solver is not None:
            self._solver.reset(t)
        self._restart = False
        time, segments = t, 0
        while not _close(time, t_end) and time < t_end:
            segments += 1
            if segments > _MAX_ITERATIONS:
                raise FmuError(self.name, time, 3, "event handling",
                               f"more than {_MAX_ITERATIONS} events within one communication step")
            t_next, time_event = self._segment(time, t_end)
            time, reason = self._advance(time, t_next)
            self.time = time
            if reason != "stop" or (time_event and _close(time, t_next)):
                self._enter_event_mode()
                self._settle("time" if reason == "stop" else reason)
                if self._solver is not None:
                    self._solver.reset(time)
                self._restart = False
        if self._solver is not None and not np.all(np.isfinite(self._solver.states())):
            raise FmuError(self.name, t_end, 3, "integration", "the states are not finite (NaN or Inf)")
        self._fmi("fmi2SetTime", self.fmu.setTime, t_end)
        self.time = t_end

    def _advance(self, time, t_next):
        """Integrate to t_next or the first state or step event before it: (time, reason)."""
        if self._solver is None or t_next <= time:
            self._fmi("fmi2SetTime", self.fmu.setTime, t_next)
            return t_next, "step" if self._after_step(t_next) else "stop"
        try:
            return self._solver.advance(time, t_next, self._after_step)
        except RuntimeError as exc:
            raise FmuError(self.name, time, 3, "integration", str(exc)) from None
        except FMICallException as exc:
            raise FmuError(self.name, time, exc.status, f"{exc.function} (during integration)") from None


def _subset(vrs, values, idx):
    vr_type = type(vrs)._type_
    val_type = type(values)._type_
    return (vr_type * len(idx))(*[vrs[i] for i in idx]), (val_type * len(idx))(*[values[i] for i in idx])
