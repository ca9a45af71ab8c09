/*
 * Internal interface of the generic FMI 2.0 wrapper (not part of the FMI API).
 *
 * The wrapper is written once for every model. A model supplies two generated files:
 *   model_config.h  sizes, value-reference layout, start values, names (cosim.compiler.codegen)
 *   model_funcs.c   CasADi-generated functions (m_init, m_ode, m_fwd) and their header
 *
 * Real value references are laid out as
 *   [ states x | derivatives dx | inputs u | algebraics w | parameters p | calculated parameters pc ]
 *
 * Files: fmi2_wrapper.c (the FMI functions and the state machine), fmi2_states.h (the table of
 * allowed states), model_eval.c (model evaluation, logging, errors), dopri.c (the
 * Co-Simulation integrator), fmu_state.c (FMU state get / set / serialize).
 */
#ifndef COSIM_WRAPPER_H
#define COSIM_WRAPPER_H

#include "fmi2Functions.h"
#include "model_config.h"
#include "model_interface.h"

#define OFF_X 0
#define OFF_DX (NX)
#define OFF_U (2 * NX)
#define OFF_W (2 * NX + NU)
#define OFF_P (2 * NX + NU + NW)
#define OFF_PC (2 * NX + NU + NW + NP)
#define NR (2 * NX + NU + NW + NP + NPC)
#define PAD(n) ((n) > 0 ? (n) : 1)
#define EVAL_ASSERT 3        /* eval_ode: an assert of the model is violated */

/* the states of the FMI 2.0 state machines (ME and CS), one bit each; stepInProgress and
 * stepCanceled are never entered (fmi2DoStep never returns fmi2Pending) */
typedef enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT = 1 << 1,          /* initialization mode */
    ST_EVENT = 1 << 2,         /* ME event mode */
    ST_CONT = 1 << 3,          /* ME continuous-time mode */
    ST_STEP_COMPLETE = 1 << 4, /* CS slave initialized / step complete */
    ST_STEP_FAILED = 1 << 5,   /* CS: the last fmi2DoStep returned fmi2Discard */
    ST_TERMINATED = 1 << 6,
    ST_ERROR = 1 << 7
} State;

/* everything an FMU state (fmi2GetFMUstate) has to restore: plain values, no pointers */
typedef struct {
    int state;
    int type;
    int dirty;               /* r[dx], r[w] need recomputing */
    double t;
    double r[PAD(NR)];
    double du[PAD(NU)];      /* input derivatives (fmi2SetRealInputDerivatives, order 1) */
    double t_u[PAD(NU)];     /* time at which each input's value (and derivative) was set */
    double tol;
    double h_int;            /* last accepted integrator step */
    double t_last_ok;        /* fmi2LastSuccessfulTime */
    long n_steps, n_rejected;
} Values;

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    int logging;
    Values v;
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
    double seed_x[PAD(NX)], seed_u[PAD(NU)], d_dx[PAD(NX)], d_w[PAD(NW)];
    double *resid;           /* MODEL_NRES residuals of the equation blocks */
    double uu[PAD(NU)];
    double k[7][PAD(NX)];
    double xs[PAD(NX)], x5[PAD(NX)], wtmp[PAD(NW)];
    char reason[512];        /* why the last integration stopped early */
    int assert_failed;       /* index of the violated assert (eval_ode returned EVAL_ASSERT) */
} Inst;

/* the wrapper's internal functions stay inside the binary whoever builds it (fmpy's CMake
 * build exports every symbol by default) */
#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

/* model_eval.c */
void log_msg(Inst *c, fmi2Status st, const char *cat, const char *fmt, ...);
fmi2Status fail(Inst *c, const char *fmt, ...);
const char *state_name(int state);
int eval_ode(Inst *c, double t, const double *x, const double *u, double *dx, double *w);
const char *eval_error(const Inst *c, int rc);
const double *inputs_at(Inst *c, double t);
fmi2Status update(Inst *c);
fmi2Status eval_fwd(Inst *c);
fmi2Status initialize(Inst *c);
fmi2Status refresh(Inst *c);
int all_finite(const double *v, int n, int *bad);
int alloc_work(Inst *c);
void free_inst(Inst *c);
void reset_values(Inst *c, int type);

/* dopri.c: integrate from c->v.t to t_end; 0 on success, else c->v.t and the states are those
 * of the last accepted step and c->reason says why: 1 when the step could not be completed
 * (fmi2Discard), 2 when the model's assert stops it (fmi2Error) */
int integrate(Inst *c, double t_end);

/* fmu_state.c */
fmi2Status state_get(Inst *c, fmi2FMUstate *s);
fmi2Status state_set(Inst *c, fmi2FMUstate s);
fmi2Status state_free(Inst *c, fmi2FMUstate *s);
int state_valid(fmi2FMUstate s);
size_t state_size(void);
void state_serialize(fmi2FMUstate s, fmi2Byte *bytes);
fmi2Status state_deserialize(Inst *c, const fmi2Byte *bytes, size_t n, fmi2FMUstate *s);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif
