/*
 * FMI 2.0 Model Exchange functions. The model has no events: event mode only passes through.
 * A model evaluation that fails at the states given (fmi2GetDerivatives, fmi2GetReal) returns
 * fmi2Discard, as the standard recommends, so that the integrator can retry with a smaller
 * step; the instance stays usable.
 */
#include <math.h>
#include <string.h>

#include "fmi2_states.h"
#include "wrapper.h"

/* an array argument of the states' length */
#define STATE_ARRAY(F, p, n) \
    do { \
        if ((n) != NX) return fail(c, "fmi2" #F ": n = %zu, the model has %d continuous states", (size_t)(n), NX); \
        NOT_NULL(F, p, n); \
    } while (0)

fmi2Status fmi2EnterEventMode(fmi2Component cc) {
    BEGIN(EnterEventMode);
    c->v.state = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component cc, fmi2EventInfo *e) {
    BEGIN(NewDiscreteStates);
    PTR_NOT_NULL(NewDiscreteStates, e);
    e->newDiscreteStatesNeeded = fmi2False; e->terminateSimulation = fmi2False;
    e->nominalsOfContinuousStatesChanged = fmi2False; e->valuesOfContinuousStatesChanged = fmi2False;
    e->nextEventTimeDefined = fmi2False; e->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component cc) {
    BEGIN(EnterContinuousTimeMode);
    c->v.state = ST_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component cc, fmi2Boolean noSet, fmi2Boolean *enter, fmi2Boolean *term) {
    BEGIN(CompletedIntegratorStep);
    (void)noSet;
    PTR_NOT_NULL(CompletedIntegratorStep, enter);
    PTR_NOT_NULL(CompletedIntegratorStep, term);
    *enter = fmi2False; *term = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component cc, fmi2Real t) {
    BEGIN(SetTime);
    if (!isfinite(t)) return fail(c, "fmi2SetTime: time %g is not finite", t);
    c->v.t = t; c->v.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component cc, const fmi2Real x[], size_t n) {
    BEGIN(SetContinuousStates);
    STATE_ARRAY(SetContinuousStates, x, n);
    if (n) memcpy(c->v.r + OFF_X, x, n * sizeof *x);
    c->v.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component cc, fmi2Real dx[], size_t n) {
    BEGIN(GetDerivatives);
    STATE_ARRAY(GetDerivatives, dx, n);
    fmi2Status st = refresh(c);
    if (st != fmi2OK) return st;
    if (n) memcpy(dx, c->v.r + OFF_DX, n * sizeof *dx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component cc, fmi2Real z[], size_t n) {
    BEGIN(GetEventIndicators);
    (void)z;
    if (n != 0) return fail(c, "fmi2GetEventIndicators: n = %zu, the model has 0 event indicators", n);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component cc, fmi2Real x[], size_t n) {
    BEGIN(GetContinuousStates);
    STATE_ARRAY(GetContinuousStates, x, n);
    if (c->v.state == ST_INIT && c->v.dirty && initialize(c) != fmi2OK) return fmi2Error;
    if (n) memcpy(x, c->v.r + OFF_X, n * sizeof *x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component cc, fmi2Real x[], size_t n) {
    BEGIN(GetNominalsOfContinuousStates);
    STATE_ARRAY(GetNominalsOfContinuousStates, x, n);
    for (size_t i = 0; i < n; i++) x[i] = 1.0;
    return fmi2OK;
}
