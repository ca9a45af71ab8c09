"""SUNDIALS CVode (the build fmpy bundles, as fmpy.simulation uses it) stepping one internal step at a
time, so that the FMU sees fmi2CompletedIntegratorStep after every accepted step and state events
are located by CVode's root finding on the event indicators.

Why CVode: it is the integrator of fmpy's own Model Exchange simulation (our reference), its root
finder locates a crossing to about 100 unit roundoffs of t and returns the point just past it (so
the FMU sees the indicator's new sign in event mode), it is a variable-order BDF that copes with
stiff plants, and its callbacks reach the FMU through ctypes without a Python ODE loop.
"""

import ctypes
from ctypes import byref

import numpy as np
from fmpy.sundials import CVodeSolver
from fmpy.sundials.cvode import CV_ROOT_RETURN, CVode, CVodeGetRootInfo
from fmpy.sundials.libraries import sundials_cvode

__all__ = ["EventIntegrator", "CV_ONE_STEP"]

CV_ONE_STEP = 2
CV_TSTOP_RETURN = 1
_set_stop_time = sundials_cvode.CVodeSetStopTime
_set_stop_time.argtypes = [ctypes.c_void_p, ctypes.c_double]
_set_stop_time.restype = ctypes.c_int


class _NoInput:
    """The master sets inputs between communication points; nothing to apply inside a step."""

    @staticmethod
    def apply(*args, **kwargs):
        return None


class EventIntegrator(CVodeSolver):
    """CVode BDF on an FMU in Continuous-Time Mode.

    Parameters
    ----------
    fmu : fmpy.fmi2.FMU2Model
        Instantiated, in Continuous-Time Mode.
    nx, nz : int
        Continuous states and event indicators.
    t0 : float
    rtol : float
        Relative tolerance; absolute tolerance rtol times each state's nominal value.
    """

    def __init__(self, fmu, nx, nz, t0, rtol):
        self.failure = None
        super().__init__(nx=nx, nz=nz, get_x=fmu.getContinuousStates, set_x=fmu.setContinuousStates,
                         get_dx=fmu.getDerivatives, get_z=fmu.getEventIndicators,
                         get_nominals=fmu.getNominalsOfContinuousStates, set_time=fmu.setTime,
                         input=_NoInput(), startTime=t0, relativeTolerance=rtol, maxNumSteps=100000)
        self.fmu = fmu

    def f(self, t, y, ydot, user_data):
        try:
            return super().f(t, y, ydot, user_data)
        except Exception as exc:  # an exception cannot cross into C: CVode stops on -1
            self.failure = exc
            return -1

    def g(self, t, y, gout, user_data):
        try:
            return super().g(t, y, gout, user_data)
        except Exception as exc:
            self.failure = exc
            return -1

    def states(self):
        """The solver's current states (a copy)."""
        return np.ctypeslib.as_array(self.px, (self.nx,)).copy() if not self.discrete else np.zeros(0)

    def advance(self, t, t_stop, after_step):
        """Integrate from t towards t_stop, one internal step at a time.

        Parameters
        ----------
        after_step : callable(time) -> bool
            Called after every accepted step with the FMU at that point (fmi2CompletedIntegratorStep);
            True ends the advance there (a step event).

        Returns
        -------
        (float, str)
            The time reached and why: 'stop' (t_stop), 'state' (an event indicator crossed zero),
            'step' (the FMU asked for an event mode).

        Raises
        ------
        RuntimeError
            CVode failed (its message), or a callback raised (that exception is re-raised).
        """
        if not self.discrete:
            self.get_x(self.px, self.nx)
        _set_stop_time(self.cvode_mem, t_stop)
        tret = ctypes.c_double(t)
        while True:
            flag = CVode(self.cvode_mem, t_stop, self.x, byref(tret), CV_ONE_STEP)
            if self.failure is not None:
                failure, self.failure = self.failure, None
                raise failure
            if flag < 0:
                raise RuntimeError("CVode error %s in %s (%s): %s" % (self.error_info or (flag, "CVode", "", "")))
            self.set_time(tret.value)
            if not self.discrete:
                self.set_x(self.px, self.nx)
            if flag == CV_ROOT_RETURN:
                roots = np.zeros(self.nz, dtype=np.int32)
                CVodeGetRootInfo(self.cvode_mem, np.ctypeslib.as_ctypes(roots))
                after_step(tret.value)
                return tret.value, "state"
            if after_step(tret.value):
                return tret.value, "step"
            if flag == CV_TSTOP_RETURN or tret.value >= t_stop:
                return tret.value, "stop"
