/*
 * FMI 2.0 get / set of variables, directional derivatives and the FMU-state functions.
 *
 * Every array length, value reference and pointer is checked: an unknown value reference, a
 * variable of another type or causality, or a NULL array gives fmi2Error with a log line
 * naming the function and the argument.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2_states.h"
#include "wrapper.h"

static int vr_ok(Inst *c, const char *fun, fmi2ValueReference vr, int n, const char *what) {
    if (vr < (fmi2ValueReference)n) return 1;
    fail(c, "%s: %u is not the value reference of a%s %s variable (%d of them)", fun, vr,
         what[0] == 'I' ? "n" : "", what, n);
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    BEGIN(GetReal);
    if (n == 0) return fmi2OK;
    NOT_NULL(GetReal, vr, n);
    NOT_NULL(GetReal, v, n);
    for (size_t i = 0; i < n; i++)
        if (!vr_ok(c, "fmi2GetReal", vr[i], NR, "Real")) return fmi2Error;
    fmi2Status st = refresh(c);
    if (st != fmi2OK) return st;
    for (size_t i = 0; i < n; i++) v[i] = c->v.r[vr[i]];
    return fmi2OK;
}

/* may variable k be set in the current state (FMI 2.0 tables, footnotes on fmi2SetReal)? */
static int settable(const Inst *c, fmi2ValueReference k) {
    int is_input = k >= OFF_U && k < OFF_W;
    int is_state = k < OFF_DX, is_param = k >= OFF_P && k < OFF_PC;
    int before_init = c->v.state == ST_INSTANTIATED || c->v.state == ST_INIT;
    return is_input || (before_init && (is_param || (is_state && !STATE_START_CALCULATED[k])));
}

fmi2Status fmi2SetReal(fmi2Component cc, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    BEGIN(SetReal);
    if (n == 0) return fmi2OK;
    NOT_NULL(SetReal, vr, n);
    NOT_NULL(SetReal, v, n);
    for (size_t i = 0; i < n; i++) {
        if (!vr_ok(c, "fmi2SetReal", vr[i], NR, "Real")) return fmi2Error;
        if (!settable(c, vr[i]))
            return fail(c, "fmi2SetReal: variable %s (value reference %u) cannot be set in state '%s'",
                        REAL_NAMES[vr[i]], vr[i], state_name(c->v.state));
    }
    for (size_t i = 0; i < n; i++) {
        fmi2ValueReference k = vr[i];
        c->v.r[k] = v[i];
        if (k >= OFF_U && k < OFF_W) { c->v.du[k - OFF_U] = 0.0; c->v.t_u[k - OFF_U] = c->v.t; }
    }
    c->v.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    BEGIN(GetInteger);
    if (n == 0) return fmi2OK;
    NOT_NULL(GetInteger, vr, n);
    NOT_NULL(GetInteger, v, n);
    for (size_t i = 0; i < n; i++)
        if (!vr_ok(c, "fmi2GetInteger", vr[i], NINT, "Integer")) return fmi2Error;
    for (size_t i = 0; i < n; i++) v[i] = INT_VALUES[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    BEGIN(GetBoolean);
    if (n == 0) return fmi2OK;
    NOT_NULL(GetBoolean, vr, n);
    NOT_NULL(GetBoolean, v, n);
    for (size_t i = 0; i < n; i++)
        if (!vr_ok(c, "fmi2GetBoolean", vr[i], NBOOL, "Boolean")) return fmi2Error;
    for (size_t i = 0; i < n; i++) v[i] = BOOL_VALUES[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    BEGIN(GetString);
    (void)v;
    if (n == 0) return fmi2OK;
    NOT_NULL(GetString, vr, n);
    return fail(c, "fmi2GetString: %u is not the value reference of a String variable (the model has none)", vr[0]);
}

/* Integer, Boolean and String variables are all constants: none can be set */
static fmi2Status refuse_set(Inst *c, const char *fun, const fmi2ValueReference vr[], size_t n, const char *what) {
    if (n == 0) return fmi2OK;
    if (!vr) return fail(c, "%s: argument 'vr' is NULL", fun);
    return fail(c, "%s: value reference %u: the model has no settable %s variables", fun, vr[0], what);
}

fmi2Status fmi2SetInteger(fmi2Component cc, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    BEGIN(SetInteger);
    (void)v;
    return refuse_set(c, "fmi2SetInteger", vr, n, "Integer");
}

fmi2Status fmi2SetBoolean(fmi2Component cc, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    BEGIN(SetBoolean);
    (void)v;
    return refuse_set(c, "fmi2SetBoolean", vr, n, "Boolean");
}

fmi2Status fmi2SetString(fmi2Component cc, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    BEGIN(SetString);
    (void)v;
    return refuse_set(c, "fmi2SetString", vr, n, "String");
}

/* ---- directional derivatives ------------------------------------------------------------ */

/* the seed of a known (state or input) value reference; 0 if it is not among the knowns */
static double seed_of(const fmi2ValueReference vKnown[], size_t nK, const fmi2Real dvKnown[], fmi2ValueReference vr) {
    double s = 0.0;
    for (size_t j = 0; j < nK; j++)
        if (vKnown[j] == vr) s += dvKnown[j];
    return s;
}

static fmi2Status check_dd_args(Inst *c, const fmi2ValueReference vUnknown[], size_t nU,
                                const fmi2ValueReference vKnown[], size_t nK) {
    for (size_t j = 0; j < nK; j++) {
        fmi2ValueReference k = vKnown[j];
        if (!(k < OFF_DX || (k >= OFF_U && k < OFF_W)))
            return fail(c, "fmi2GetDirectionalDerivative: known %u (%s) is not a state or an input", k,
                        k < NR ? REAL_NAMES[k] : "unknown value reference");
    }
    for (size_t i = 0; i < nU; i++)
        if (vUnknown[i] >= OFF_P)
            return fail(c, "fmi2GetDirectionalDerivative: unknown %u (%s) is not a state, derivative, input or output",
                        vUnknown[i], vUnknown[i] < NR ? REAL_NAMES[vUnknown[i]] : "unknown value reference");
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component cc, const fmi2ValueReference vUnknown[], size_t nU,
                                        const fmi2ValueReference vKnown[], size_t nK,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    BEGIN(GetDirectionalDerivative);
    NOT_NULL(GetDirectionalDerivative, vUnknown, nU);
    NOT_NULL(GetDirectionalDerivative, dvUnknown, nU);
    NOT_NULL(GetDirectionalDerivative, vKnown, nK);
    NOT_NULL(GetDirectionalDerivative, dvKnown, nK);
    if (check_dd_args(c, vUnknown, nU, vKnown, nK) != fmi2OK) return fmi2Error;
    for (int i = 0; i < NX; i++) c->seed_x[i] = seed_of(vKnown, nK, dvKnown, OFF_X + i);
    for (int i = 0; i < NU; i++) c->seed_u[i] = seed_of(vKnown, nK, dvKnown, OFF_U + i);
    fmi2Status st = refresh(c);
    if (st != fmi2OK) return st;
    if (eval_fwd(c) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nU; i++) {
        fmi2ValueReference u = vUnknown[i];
        if (u < OFF_DX) dvUnknown[i] = c->seed_x[u];
        else if (u < OFF_U) dvUnknown[i] = c->d_dx[u - OFF_DX];
        else if (u < OFF_W) dvUnknown[i] = c->seed_u[u - OFF_U];
        else dvUnknown[i] = c->d_w[u - OFF_W];
    }
    return fmi2OK;
}

/* ---- FMU state (fmu_state.c) ------------------------------------------------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component cc, fmi2FMUstate *s) {
    BEGIN(GetFMUstate);
    PTR_NOT_NULL(GetFMUstate, s);
    return state_get(c, s);
}

fmi2Status fmi2SetFMUstate(fmi2Component cc, fmi2FMUstate s) {
    BEGIN(SetFMUstate);
    PTR_NOT_NULL(SetFMUstate, s);
    return state_set(c, s);
}

fmi2Status fmi2FreeFMUstate(fmi2Component cc, fmi2FMUstate *s) {
    BEGIN(FreeFMUstate);
    PTR_NOT_NULL(FreeFMUstate, s);
    return state_free(c, s);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component cc, fmi2FMUstate s, size_t *n) {
    BEGIN(SerializedFMUstateSize);
    PTR_NOT_NULL(SerializedFMUstateSize, s);
    PTR_NOT_NULL(SerializedFMUstateSize, n);
    if (!state_valid(s)) return fail(c, "fmi2SerializedFMUstateSize: the pointer is not an FMU state of this FMU");
    *n = state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component cc, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    BEGIN(SerializeFMUstate);
    PTR_NOT_NULL(SerializeFMUstate, s);
    PTR_NOT_NULL(SerializeFMUstate, b);
    if (n < state_size())
        return fail(c, "fmi2SerializeFMUstate: buffer of %zu bytes, the state needs %zu", n, state_size());
    if (!state_valid(s)) return fail(c, "fmi2SerializeFMUstate: the pointer is not an FMU state of this FMU");
    state_serialize(s, b);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component cc, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    BEGIN(DeSerializeFMUstate);
    PTR_NOT_NULL(DeSerializeFMUstate, b);
    PTR_NOT_NULL(DeSerializeFMUstate, s);
    return state_deserialize(c, b, n, s);
}
