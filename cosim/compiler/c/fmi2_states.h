/*
 * The states in which each FMI 2.0 function may be called, for Model Exchange (ME) and
 * Co-Simulation (CS), from the state tables of the FMI 2.0 standard (section 3.2.3 for ME,
 * section 4.2.4 for CS). A function with mask 0 for an interface type does not belong to it.
 *
 * Choices where the standard leaves the FMU free:
 *   - the standard's "error" column marks the getters "usable for debugging only"; this FMU
 *     refuses them in the error state (no value after an error is trustworthy), so there only
 *     fmi2SetDebugLogging, fmi2Reset, fmi2FreeInstance and the FMU-state functions that roll
 *     back (set, free, serialize, deserialize) are accepted;
 *   - stepInProgress and stepCanceled never occur (fmi2DoStep never returns fmi2Pending), so
 *     fmi2CancelStep is never allowed.
 * fmi2GetTypesPlatform, fmi2GetVersion and fmi2FreeInstance are allowed in every state.
 */
#ifndef COSIM_FMI2_STATES_H
#define COSIM_FMI2_STATES_H

#include "wrapper.h"

#define ME_LIVE (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
#define CS_LIVE (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED)
#define ME_VALUES (ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
#define CS_VALUES (ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED)

/*  X(function,                    ME mask,                                     CS mask) */
#define FMI2_CALLS(X) \
    X(SetDebugLogging,             ME_LIVE | ST_ERROR,                          CS_LIVE | ST_ERROR) \
    X(SetupExperiment,             ST_INSTANTIATED,                             ST_INSTANTIATED) \
    X(EnterInitializationMode,     ST_INSTANTIATED,                             ST_INSTANTIATED) \
    X(ExitInitializationMode,      ST_INIT,                                     ST_INIT) \
    X(Terminate,                   ST_EVENT | ST_CONT,                          ST_STEP_COMPLETE | ST_STEP_FAILED) \
    X(Reset,                       ME_LIVE | ST_ERROR,                          CS_LIVE | ST_ERROR) \
    X(GetReal,                     ME_VALUES,                                   CS_VALUES) \
    X(GetInteger,                  ME_VALUES,                                   CS_VALUES) \
    X(GetBoolean,                  ME_VALUES,                                   CS_VALUES) \
    X(GetString,                   ME_VALUES,                                   CS_VALUES) \
    X(SetReal,                     ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT, ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE) \
    X(SetInteger,                  ST_INSTANTIATED | ST_INIT | ST_EVENT,        ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE) \
    X(SetBoolean,                  ST_INSTANTIATED | ST_INIT | ST_EVENT,        ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE) \
    X(SetString,                   ST_INSTANTIATED | ST_INIT | ST_EVENT,        ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE) \
    X(GetFMUstate,                 ME_LIVE,                                     CS_LIVE) \
    X(SetFMUstate,                 ME_LIVE | ST_ERROR,                          CS_LIVE | ST_ERROR) \
    X(FreeFMUstate,                ME_LIVE | ST_ERROR,                          CS_LIVE | ST_ERROR) \
    X(SerializedFMUstateSize,      ME_LIVE | ST_ERROR,                          CS_LIVE | ST_ERROR) \
    X(SerializeFMUstate,           ME_LIVE | ST_ERROR,                          CS_LIVE | ST_ERROR) \
    X(DeSerializeFMUstate,         ME_LIVE | ST_ERROR,                          CS_LIVE | ST_ERROR) \
    X(GetDirectionalDerivative,    ME_VALUES,                                   CS_VALUES) \
    X(EnterEventMode,              ST_EVENT | ST_CONT,                          0) \
    X(NewDiscreteStates,           ST_EVENT,                                    0) \
    X(EnterContinuousTimeMode,     ST_EVENT,                                    0) \
    X(CompletedIntegratorStep,     ST_CONT,                                     0) \
    X(SetTime,                     ST_EVENT | ST_CONT,                          0) \
    X(SetContinuousStates,         ST_CONT,                                     0) \
    X(GetEventIndicators,          ME_VALUES,                                   0) \
    X(GetContinuousStates,         ME_VALUES,                                   0) \
    X(GetDerivatives,              ST_EVENT | ST_CONT | ST_TERMINATED,          0) \
    X(GetNominalsOfContinuousStates, ST_INSTANTIATED | ST_EVENT | ST_CONT | ST_TERMINATED, 0) \
    X(SetRealInputDerivatives,     0,                                           ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE) \
    X(GetRealOutputDerivatives,    0,                                           ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED) \
    X(DoStep,                      0,                                           ST_STEP_COMPLETE) \
    X(CancelStep,                  0,                                           0) \
    X(GetStatus,                   0,                                           ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED) \
    X(GetRealStatus,               0,                                           ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED) \
    X(GetIntegerStatus,            0,                                           ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED) \
    X(GetBooleanStatus,            0,                                           ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED) \
    X(GetStringStatus,             0,                                           ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED)

#define FMI2_ENUM(name, me, cs) F_##name,
typedef enum { FMI2_CALLS(FMI2_ENUM) F_COUNT } Call;
#undef FMI2_ENUM

/* 1 if the call f is allowed for c now; else logs, enters the error state, returns 0 */
#if defined(__GNUC__) && !defined(_WIN32)
__attribute__((visibility("hidden")))
#endif
int allowed(Inst *c, Call f);

#define BEGIN(F) \
    Inst *c = (Inst *)cc; \
    if (!c) return fmi2Error; \
    if (!allowed(c, F_##F)) return fmi2Error

/* a NULL array with a non-zero length is refused */
#define NOT_NULL(F, p, n) \
    do { if ((n) > 0 && !(p)) return fail(c, "fmi2" #F ": argument '" #p "' is NULL"); } while (0)

#define PTR_NOT_NULL(F, p) \
    do { if (!(p)) return fail(c, "fmi2" #F ": argument '" #p "' is NULL"); } while (0)


#endif
