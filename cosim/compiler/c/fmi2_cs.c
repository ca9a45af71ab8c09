/*
 * FMI 2.0 Co-Simulation functions.
 *
 * fmi2DoStep integrates with dopri.c. When the integration cannot reach the end of the
 * communication step (step size underflow, a model evaluation that fails at every step size
 * tried, too many steps), the instance keeps the states of the last accepted integrator step,
 * its outputs are computed there, fmi2LastSuccessfulTime is that time, the state becomes
 * "step failed" and fmi2DoStep returns fmi2Discard. fmi2Error is returned where the call was
 * wrong or the values at the last successful time cannot be computed.
 */
#include <math.h>

#include "fmi2_states.h"
#include "wrapper.h"

fmi2Status fmi2SetRealInputDerivatives(fmi2Component cc, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    BEGIN(SetRealInputDerivatives);
    if (n == 0) return fmi2OK;
    NOT_NULL(SetRealInputDerivatives, vr, n);
    NOT_NULL(SetRealInputDerivatives, order, n);
    NOT_NULL(SetRealInputDerivatives, v, n);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < OFF_U || vr[i] >= OFF_W)
            return fail(c, "fmi2SetRealInputDerivatives: value reference %u (%s) is not an input", vr[i],
                        vr[i] < NR ? REAL_NAMES[vr[i]] : "unknown");
        if (order[i] != 1)
            return fail(c, "fmi2SetRealInputDerivatives: order %d for %s; only order 1 is supported", order[i],
                        REAL_NAMES[vr[i]]);
    }
    for (size_t i = 0; i < n; i++) {
        c->v.du[vr[i] - OFF_U] = v[i];
        c->v.t_u[vr[i] - OFF_U] = c->v.t;
    }
    c->v.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component cc, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    BEGIN(GetRealOutputDerivatives);
    (void)vr; (void)order; (void)v;
    if (n == 0) return fmi2OK;
    return fail(c, "fmi2GetRealOutputDerivatives: output derivatives are not provided (maxOutputDerivativeOrder = 0)");
}

static fmi2Status step_failed(Inst *c, double t0, double t_end) {
    c->v.t_last_ok = c->v.t;
    c->v.dirty = 1;
    if (update(c) != fmi2OK) return fmi2Error;
    c->v.state = ST_STEP_FAILED;
    log_msg(c, fmi2Discard, "logStatusDiscard",
            "%s: fmi2DoStep from t = %.17g to %.17g stopped at t = %.17g: %s; the states and outputs are "
            "those at t = %.17g (fmi2LastSuccessfulTime)", c->name, t0, t_end, c->v.t, c->reason, c->v.t);
    return fmi2Discard;
}

fmi2Status fmi2DoStep(fmi2Component cc, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    BEGIN(DoStep);
    (void)noSetPrior;
    if (!(h >= 0) || !isfinite(h)) return fail(c, "fmi2DoStep: communication step %g at t = %g is negative or not finite", h, t);
    if (!isfinite(t) || fabs(t - c->v.t) > 1e-9 * fmax(1.0, fabs(t)))
        return fail(c, "fmi2DoStep from t = %.17g but the FMU is at t = %.17g", t, c->v.t);
    c->v.t = t;
    int rc = integrate(c, t + h);
    if (rc == 2) {
        c->v.t_last_ok = c->v.t;
        return fail(c, "fmi2DoStep from t = %.17g to %.17g: %s; the states are those at t = %.17g", t, t + h,
                    c->reason, c->v.t);
    }
    if (rc) return step_failed(c, t, t + h);
    c->v.dirty = 1;
    if (update(c) != fmi2OK) return fmi2Error;
    c->v.t_last_ok = c->v.t;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component cc) {
    BEGIN(CancelStep); /* never allowed: no step is ever in progress */
    return fmi2Error;
}

/* a status kind this function does not provide: fmi2Error if it is no kind at all, else fmi2Discard */
static fmi2Status no_status(Inst *c, const char *fun, fmi2StatusKind s) {
    if ((int)s < (int)fmi2DoStepStatus || (int)s > (int)fmi2Terminated)
        return fail(c, "%s: %d is not an fmi2StatusKind", fun, (int)s);
    log_msg(c, fmi2Discard, "logStatusDiscard", "%s: status kind %d is not available", fun, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component cc, const fmi2StatusKind s, fmi2Status *v) {
    BEGIN(GetStatus);
    PTR_NOT_NULL(GetStatus, v);
    return no_status(c, "fmi2GetStatus", s); /* fmi2DoStepStatus only after fmi2Pending: never */
}

fmi2Status fmi2GetRealStatus(fmi2Component cc, const fmi2StatusKind s, fmi2Real *v) {
    BEGIN(GetRealStatus);
    PTR_NOT_NULL(GetRealStatus, v);
    if (s != fmi2LastSuccessfulTime) return no_status(c, "fmi2GetRealStatus", s);
    *v = c->v.t_last_ok;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component cc, const fmi2StatusKind s, fmi2Integer *v) {
    BEGIN(GetIntegerStatus);
    PTR_NOT_NULL(GetIntegerStatus, v);
    return no_status(c, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component cc, const fmi2StatusKind s, fmi2Boolean *v) {
    BEGIN(GetBooleanStatus);
    PTR_NOT_NULL(GetBooleanStatus, v);
    if (s != fmi2Terminated) return no_status(c, "fmi2GetBooleanStatus", s);
    *v = fmi2False; /* the slave never asks to end the simulation; a failed step is fmi2Discard */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component cc, const fmi2StatusKind s, fmi2String *v) {
    BEGIN(GetStringStatus);
    PTR_NOT_NULL(GetStringStatus, v);
    return no_status(c, "fmi2GetStringStatus", s); /* fmi2PendingStatus: never pending */
}
