/*
 * Generic FMI 2.0 wrapper, Model Exchange and Co-Simulation in one binary (see wrapper.h).
 *
 * Every function that takes an instance starts with BEGIN(name): the instance must be non-NULL,
 * of an interface type the function belongs to, and in a state that fmi2_states.h allows for
 * the function. Any other call returns fmi2Error, logs the function, the state and the
 * interface type, and moves the instance to the error state. Every fmi2Error goes through
 * fail() (model_eval.c), which enters the error state.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_states.h"
#include "wrapper.h"

#define FMI2_MASK_ME(name, me, cs) me,
#define FMI2_MASK_CS(name, me, cs) cs,
#define FMI2_NAME(name, me, cs) "fmi2" #name,
static const int MASK_ME[] = {FMI2_CALLS(FMI2_MASK_ME)};
static const int MASK_CS[] = {FMI2_CALLS(FMI2_MASK_CS)};
static const char *const CALL_NAMES[] = {FMI2_CALLS(FMI2_NAME)};

static const char *type_name(int type) { return type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation"; }

int allowed(Inst *c, Call f) {
    int mine = c->v.type == fmi2ModelExchange ? MASK_ME[f] : MASK_CS[f];
    int other = c->v.type == fmi2ModelExchange ? MASK_CS[f] : MASK_ME[f];
    if (mine & c->v.state) return 1;
    if (!mine && other)
        fail(c, "%s is not a %s function (this instance was instantiated as %s)", CALL_NAMES[f],
             type_name(c->v.type), type_name(c->v.type));
    else
        fail(c, "%s may not be called in state '%s' (%s)", CALL_NAMES[f], state_name(c->v.state),
             type_name(c->v.type));
    return 0;
}

/* ---- life cycle ------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static void refuse_instantiate(const fmi2CallbackFunctions *cb, fmi2String name, const char *why) {
    cb->logger(cb->componentEnvironment, name ? name : "", fmi2Error, "logStatusError", why);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)location; (void)visible;
    if (!cb || !cb->logger) return NULL;
    if (!name || !name[0]) {
        refuse_instantiate(cb, name, "fmi2Instantiate: the instance name is NULL or empty");
        return NULL;
    }
    if (type != fmi2ModelExchange && type != fmi2CoSimulation) {
        refuse_instantiate(cb, name, "fmi2Instantiate: the interface type is neither fmi2ModelExchange nor fmi2CoSimulation");
        return NULL;
    }
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        refuse_instantiate(cb, name, "fmi2Instantiate: the GUID does not match this binary's " MODEL_GUID);
        return NULL;
    }
    Inst *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->cb = *cb;
    c->name = malloc(strlen(name) + 1);
    if (!c->name || !alloc_work(c)) { free_inst(c); return NULL; }
    strcpy(c->name, name);
    c->logging = logging;
    reset_values(c, type);
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free_inst((Inst *)c); }

static const char *const LOG_CATEGORIES[] = {"logStatusError", "logStatusDiscard"};

fmi2Status fmi2SetDebugLogging(fmi2Component cc, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    BEGIN(SetDebugLogging);
    NOT_NULL(SetDebugLogging, cats, n);
    for (size_t i = 0; i < n; i++) {
        int known = 0;
        for (size_t j = 0; j < sizeof LOG_CATEGORIES / sizeof *LOG_CATEGORIES; j++)
            known |= cats[i] && strcmp(cats[i], LOG_CATEGORIES[j]) == 0;
        if (!known) return fail(c, "fmi2SetDebugLogging: unknown log category '%s'", cats[i] ? cats[i] : "(NULL)");
    }
    c->logging = on;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component cc, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean stopDefined, fmi2Real tstop) {
    BEGIN(SetupExperiment);
    if (!isfinite(t0)) return fail(c, "fmi2SetupExperiment: start time %g is not finite", t0);
    if (tolDefined && !(tol > 0 && isfinite(tol)))
        return fail(c, "fmi2SetupExperiment: tolerance %g is not a positive number", tol);
    if (stopDefined && !(tstop >= t0)) return fail(c, "fmi2SetupExperiment: stop time %g is before the start time %g", tstop, t0);
    if (tolDefined) c->v.tol = tol;
    c->v.t = t0; c->v.t_last_ok = t0;
    for (int i = 0; i < NU; i++) c->v.t_u[i] = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component cc) {
    BEGIN(EnterInitializationMode);
    c->v.state = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component cc) {
    BEGIN(ExitInitializationMode);
    fmi2Status st = initialize(c);
    if (st != fmi2OK) return st;
    c->v.state = c->v.type == fmi2ModelExchange ? ST_EVENT : ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component cc) {
    BEGIN(Terminate);
    c->v.state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component cc) {
    BEGIN(Reset);
    reset_values(c, c->v.type);
    return fmi2OK;
}
