/*
 * Generic FMI 2.0 wrapper, Model Exchange and Co-Simulation in one binary.
 *
 * Written once for every model. A model supplies two generated files:
 *   model_config.h  sizes, value-reference layout, start values, names (cosim.compiler.codegen)
 *   model_funcs.c   CasADi-generated functions (m_init, m_ode, m_fwd) and their header
 *
 * Real value references are laid out as
 *   [ states x | derivatives dx | inputs u | algebraics w | parameters p | calculated parameters pc ]
 * m_init(p) -> (pc, x0c)            calculated parameters and calculated state starts
 * m_ode(t, x, u, [p; pc], wg) -> (dx, w, res)   res: residuals of the nonlinear blocks
 * m_fwd(t, x, u, [p; pc], wg, seed_x, seed_u) -> (d dx, d w): forward-mode directional derivative
 *
 * Co-Simulation integrates with the Dormand-Prince 5(4) pair and step-size control; the
 * tolerance is the one given to fmi2SetupExperiment (else DEFAULT_TOLERANCE). Inputs are held
 * over a communication step, or extrapolated linearly with the derivatives given through
 * fmi2SetRealInputDerivatives (order 1).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_config.h"
#include "model_funcs.h"

#define OFF_X 0
#define OFF_DX (NX)
#define OFF_U (2 * NX)
#define OFF_W (2 * NX + NU)
#define OFF_P (2 * NX + NU + NW)
#define OFF_PC (2 * NX + NU + NW + NP)
#define NR (2 * NX + NU + NW + NP + NPC)
#define PAD(n) ((n) > 0 ? (n) : 1)
#define MAX_SUBSTEPS 10000000L

typedef enum { M_INSTANTIATED, M_INIT, M_EVENT, M_CONT, M_STEP, M_TERMINATED, M_ERROR } Mode;

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    fmi2Type type;
    int logging;
    Mode mode;
    double t;
    double r[PAD(NR)];
    double du[PAD(NU)];      /* input derivatives for the current communication step */
    double t_step0;          /* start of the current communication step */
    int dirty;               /* r[dx], r[w] need recomputing */
    double tol;
    double h_int;            /* last accepted integrator step */
    long n_steps, n_rejected;
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
    double seed_x[PAD(NX)], seed_u[PAD(NU)], d_dx[PAD(NX)], d_w[PAD(NW)];
    double resid[PAD(NRES)];
    double uu[PAD(NU)];
    double k[7][PAD(NX)];
    double xs[PAD(NX)], x5[PAD(NX)], dxs[PAD(NX)], wtmp[PAD(NW)];
} Inst;

static void log_msg(Inst *c, fmi2Status st, const char *cat, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!c->cb.logger) return;
    if (st == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* the message itself is the format (importers that cannot read varargs see it), '%' escaped */
    char esc[2 * sizeof buf];
    size_t j = 0;
    for (size_t i = 0; buf[i] && j + 2 < sizeof esc; i++) {
        if (buf[i] == '%') esc[j++] = '%';
        esc[j++] = buf[i];
    }
    esc[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name, st, cat, esc);
}

/* log an error (message prefixed with the instance name), enter the error state */
static fmi2Status fail(Inst *c, const char *fmt, ...) {
    char buf[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    log_msg(c, fmi2Error, "logStatusError", "%s: %s", c->name, buf);
    c->mode = M_ERROR;
    return fmi2Error;
}

/* ---- model evaluation ------------------------------------------------------------------- */

static int all_finite(const double *v, int n, int *bad) {
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) { *bad = i; return 0; }
    return 1;
}

/* dx, w <- model(t, x, u); returns 0 on success, 1 on non-finite values, 2 on a failed solve */
static int eval_ode(Inst *c, double t, const double *x, const double *u, double *dx, double *w) {
    double tt = t;
    c->arg[0] = &tt; c->arg[1] = x; c->arg[2] = u; c->arg[3] = c->r + OFF_P; c->arg[4] = c->r + OFF_W;
    c->res[0] = dx; c->res[1] = w; c->res[2] = c->resid;
    if (m_ode(c->arg, c->res, c->iw, c->w, 0)) return 2;
    int bad;
    for (int i = 0; i < NRES; i++)
        if (!(fabs(c->resid[i]) <= NL_RESIDUAL_TOL)) return 2;
    if (!all_finite(dx, NX, &bad) || !all_finite(w, NW, &bad)) return 1;
    return 0;
}

/* the block that made the last evaluation fail (RES_BLOCK_TEXT of model_config.h), else `otherwise` */
static const char *failed_block(Inst *c, const char *otherwise) {
    for (int i = 0; i < NRES; i++)
        if (!(fabs(c->resid[i]) <= NL_RESIDUAL_TOL)) return RES_BLOCK_TEXT[i];
    return otherwise;
}

static fmi2Status update(Inst *c) {
    if (!c->dirty) return fmi2OK;
    int rc = eval_ode(c, c->t, c->r + OFF_X, c->r + OFF_U, c->r + OFF_DX, c->r + OFF_W);
    if (rc == 2) return fail(c, "%s at t = %g", failed_block(c, "an equation block could not be solved"), c->t);
    if (rc == 1) return fail(c, "derivatives or outputs are NaN or Inf at t = %g", c->t);
    c->dirty = 0;
    return fmi2OK;
}

/* d_dx, d_w <- directional derivative along (seed_x, seed_u) at the current point */
static fmi2Status eval_fwd(Inst *c) {
    double tt = c->t;
    c->arg[0] = &tt; c->arg[1] = c->r + OFF_X; c->arg[2] = c->r + OFF_U; c->arg[3] = c->r + OFF_P;
    c->arg[4] = c->r + OFF_W; c->arg[5] = c->seed_x; c->arg[6] = c->seed_u;
    c->res[0] = c->d_dx; c->res[1] = c->d_w;
    if (m_fwd(c->arg, c->res, c->iw, c->w, 0)) return fail(c, "directional derivative evaluation failed at t = %g", c->t);
    return fmi2OK;
}

static fmi2Status initialize(Inst *c) {
    double x0c[PAD(NX)];
    c->arg[0] = c->r + OFF_P;
    c->res[0] = c->r + OFF_PC; c->res[1] = x0c;
    if (m_init(c->arg, c->res, c->iw, c->w, 0)) return fail(c, "parameter evaluation failed at t = %g", c->t);
    for (int i = 0; i < NX; i++)
        if (STATE_START_CALCULATED[i]) c->r[OFF_X + i] = x0c[i];
    int bad;
    if (!all_finite(c->r + OFF_X, NX, &bad))
        return fail(c, "start value of %s is NaN or Inf", REAL_NAMES[OFF_X + bad]);
    if (!all_finite(c->r + OFF_P, NP + NPC, &bad))
        return fail(c, "parameter %s is NaN or Inf", REAL_NAMES[OFF_P + bad]);
    c->dirty = 1;
    return update(c);
}

/* ---- instance life cycle -------------------------------------------------------------- */

static int alloc_work(Inst *c) {
    casadi_int a = 0, r = 0, iw = 0, w = 0, a1, r1, iw1, w1;
    m_init_work(&a1, &r1, &iw1, &w1); a = a1; r = r1; iw = iw1; w = w1;
    m_ode_work(&a1, &r1, &iw1, &w1);
    if (a1 > a) a = a1; if (r1 > r) r = r1; if (iw1 > iw) iw = iw1; if (w1 > w) w = w1;
    m_fwd_work(&a1, &r1, &iw1, &w1);
    if (a1 > a) a = a1; if (r1 > r) r = r1; if (iw1 > iw) iw = iw1; if (w1 > w) w = w1;
    c->arg = calloc((size_t)a + 1, sizeof *c->arg);
    c->res = calloc((size_t)r + 1, sizeof *c->res);
    c->iw = calloc((size_t)iw + 1, sizeof *c->iw);
    c->w = calloc((size_t)w + 1, sizeof *c->w);
    return c->arg && c->res && c->iw && c->w;
}

static void free_inst(Inst *c) {
    if (!c) return;
    free(c->arg); free(c->res); free(c->iw); free(c->w); free(c->name); free(c);
}

static void reset_values(Inst *c) {
    for (int i = 0; i < NR; i++) c->r[i] = REAL_START[i];
    memset(c->du, 0, sizeof c->du);
    c->t = 0.0; c->t_step0 = 0.0; c->dirty = 1; c->tol = DEFAULT_TOLERANCE; c->h_int = 0.0;
    c->n_steps = 0; c->n_rejected = 0;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)location; (void)visible;
    if (!cb || !cb->logger) return NULL;
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "fmi2Instantiate: the GUID does not match this binary's " MODEL_GUID);
        return NULL;
    }
    Inst *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->cb = *cb;
    c->name = malloc(strlen(name ? name : "") + 1);
    if (!c->name || !alloc_work(c)) { free_inst(c); return NULL; }
    strcpy(c->name, name ? name : "");
    c->type = type;
    c->logging = logging;
    reset_values(c);
    c->mode = M_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free_inst((Inst *)c); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)n; (void)cats;
    ((Inst *)c)->logging = on;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component cc, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean stopDefined, fmi2Real tstop) {
    Inst *c = (Inst *)cc;
    (void)stopDefined; (void)tstop;
    if (tolDefined && tol > 0) c->tol = tol;
    c->t = t0; c->t_step0 = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component cc) {
    ((Inst *)cc)->mode = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component cc) {
    Inst *c = (Inst *)cc;
    fmi2Status st = initialize(c);
    if (st != fmi2OK) return st;
    c->mode = c->type == fmi2ModelExchange ? M_EVENT : M_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component cc) { ((Inst *)cc)->mode = M_TERMINATED; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component cc) {
    Inst *c = (Inst *)cc;
    reset_values(c);
    c->mode = M_INSTANTIATED;
    return fmi2OK;
}

/* ---- get / set ------------------------------------------------------------------------ */

static int vr_ok(Inst *c, fmi2ValueReference vr, int n, const char *what) {
    if ((int)vr < n) return 1;
    log_msg(c, fmi2Error, "logStatusError", "%s: unknown %s value reference %u", c->name, what, vr);
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *c = (Inst *)cc;
    if (n == 0) return fmi2OK;
    if (c->mode == M_INIT && c->dirty) {
        /* values during initialization: parameters and starts as set so far */
        fmi2Status st = initialize(c);
        if (st != fmi2OK) return st;
    }
    if (c->mode != M_INSTANTIATED && update(c) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        if (!vr_ok(c, vr[i], NR, "Real")) return fmi2Error;
        v[i] = c->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component cc, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Inst *c = (Inst *)cc;
    for (size_t i = 0; i < n; i++) {
        fmi2ValueReference k = vr[i];
        if (!vr_ok(c, k, NR, "Real")) return fmi2Error;
        int is_input = k >= OFF_U && k < OFF_W;
        int is_state = k < OFF_DX, is_param = k >= OFF_P && k < OFF_PC;
        int before_init = c->mode == M_INSTANTIATED || c->mode == M_INIT;
        int settable = is_input || (before_init && (is_param || (is_state && !STATE_START_CALCULATED[k])));
        if (!settable) {
            log_msg(c, fmi2Error, "logStatusError", "%s: variable %s (value reference %u) cannot be set now",
                    c->name, REAL_NAMES[k], k);
            return fmi2Error;
        }
        c->r[k] = v[i];
        if (is_input) c->du[k - OFF_U] = 0.0;
    }
    c->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Inst *c = (Inst *)cc;
    for (size_t i = 0; i < n; i++) {
        if (!vr_ok(c, vr[i], NINT, "Integer")) return fmi2Error;
        v[i] = INT_VALUES[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Inst *c = (Inst *)cc;
    for (size_t i = 0; i < n; i++) {
        if (!vr_ok(c, vr[i], NBOOL, "Boolean")) return fmi2Error;
        v[i] = BOOL_VALUES[vr[i]];
    }
    return fmi2OK;
}

static fmi2Status refuse_set(Inst *c, const char *what) {
    log_msg(c, fmi2Error, "logStatusError", "%s: the model has no settable %s variables", c->name, what);
    return fmi2Error;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v;
    return n ? refuse_set((Inst *)c, "Integer") : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n ? refuse_set((Inst *)c, "Boolean") : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v;
    return n ? refuse_set((Inst *)c, "String") : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v;
    return n ? refuse_set((Inst *)c, "String") : fmi2OK;
}

/* ---- FMU state: not supported (capability flags say so) --------------------------------- */

static fmi2Status no_state(fmi2Component c) {
    log_msg((Inst *)c, fmi2Error, "logStatusError", "%s: FMU state get/set is not supported", ((Inst *)c)->name);
    return fmi2Error;
}
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return no_state(c); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return no_state(c); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return no_state(c); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)s; (void)n; return no_state(c); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)s; (void)b; (void)n; return no_state(c); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)s; (void)b; (void)n; return no_state(c); }

/* ---- directional derivatives ------------------------------------------------------------ */

/* the seed of a known (state or input) value reference; 0 if it is not among the knowns */
static double seed_of(const fmi2ValueReference vKnown[], size_t nK, const fmi2Real dvKnown[], fmi2ValueReference vr) {
    double s = 0.0;
    for (size_t j = 0; j < nK; j++)
        if (vKnown[j] == vr) s += dvKnown[j];
    return s;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component cc, const fmi2ValueReference vUnknown[], size_t nU,
                                        const fmi2ValueReference vKnown[], size_t nK,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    Inst *c = (Inst *)cc;
    for (size_t j = 0; j < nK; j++) {
        fmi2ValueReference k = vKnown[j];
        if (!(k < OFF_DX || (k >= OFF_U && k < OFF_W))) {
            log_msg(c, fmi2Error, "logStatusError", "%s: %s is not a state or input (known of a directional derivative)",
                    c->name, k < NR ? REAL_NAMES[k] : "?");
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nU; i++)
        if (!vr_ok(c, vUnknown[i], OFF_P, "unknown")) return fmi2Error;
    for (int i = 0; i < NX; i++) c->seed_x[i] = seed_of(vKnown, nK, dvKnown, OFF_X + i);
    for (int i = 0; i < NU; i++) c->seed_u[i] = seed_of(vKnown, nK, dvKnown, OFF_U + i);
    if (update(c) != fmi2OK || eval_fwd(c) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nU; i++) {
        fmi2ValueReference u = vUnknown[i];
        if (u < OFF_DX) dvUnknown[i] = c->seed_x[u];
        else if (u < OFF_U) dvUnknown[i] = c->d_dx[u - OFF_DX];
        else if (u < OFF_W) dvUnknown[i] = c->seed_u[u - OFF_U];
        else dvUnknown[i] = c->d_w[u - OFF_W];
    }
    return fmi2OK;
}

/* ---- Model Exchange --------------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c) { ((Inst *)c)->mode = M_EVENT; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    (void)c;
    e->newDiscreteStatesNeeded = fmi2False; e->terminateSimulation = fmi2False;
    e->nominalsOfContinuousStatesChanged = fmi2False; e->valuesOfContinuousStatesChanged = fmi2False;
    e->nextEventTimeDefined = fmi2False; e->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ((Inst *)c)->mode = M_CONT; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter, fmi2Boolean *term) {
    (void)c; (void)noSet;
    *enter = fmi2False; *term = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component cc, fmi2Real t) {
    Inst *c = (Inst *)cc;
    c->t = t; c->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component cc, const fmi2Real x[], size_t n) {
    Inst *c = (Inst *)cc;
    if (n != NX) return fail(c, "fmi2SetContinuousStates got the wrong number of states at t = %g", c->t);
    memcpy(c->r + OFF_X, x, n * sizeof *x);
    c->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component cc, fmi2Real dx[], size_t n) {
    Inst *c = (Inst *)cc;
    if (n != NX) return fail(c, "fmi2GetDerivatives asked for the wrong number of states at t = %g", c->t);
    if (update(c) != fmi2OK) return fmi2Error;
    memcpy(dx, c->r + OFF_DX, n * sizeof *dx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    (void)c; (void)z;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetContinuousStates(fmi2Component cc, fmi2Real x[], size_t n) {
    Inst *c = (Inst *)cc;
    memcpy(x, c->r + OFF_X, n * sizeof *x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    (void)c;
    for (size_t i = 0; i < n; i++) x[i] = 1.0;
    return fmi2OK;
}

/* ---- Co-Simulation: Dormand-Prince 5(4) with step-size control -------------------------- */

static const double DP_C[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
static const double DP_A[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
/* error weights: 5th-order minus embedded 4th-order solution */
static const double DP_E[7] = {71.0 / 57600, 0.0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

static const double *inputs_at(Inst *c, double t) {
    for (int i = 0; i < NU; i++) c->uu[i] = c->r[OFF_U + i] + c->du[i] * (t - c->t_step0);
    return c->uu;
}

/* one trial step of size h from (t, x = c->r[x]); result in c->x5; returns the error norm or -1 */
static double dp_trial(Inst *c, double t, double h) {
    const double *x = c->r + OFF_X;
    for (int s = 0; s < 7; s++) {
        for (int i = 0; i < NX; i++) {
            double acc = x[i];
            for (int j = 0; j < s; j++) acc += h * DP_A[s][j] * c->k[j][i];
            c->xs[i] = acc;
        }
        if (s == 6) memcpy(c->x5, c->xs, sizeof c->xs);
        if (eval_ode(c, t + DP_C[s] * h, c->xs, inputs_at(c, t + DP_C[s] * h), c->k[s], c->wtmp)) return -1.0;
    }
    double err = 0.0;
    for (int i = 0; i < NX; i++) {
        double e = 0.0;
        for (int s = 0; s < 7; s++) e += DP_E[s] * c->k[s][i];
        double sc = c->tol * (1.0 + fmax(fabs(x[i]), fabs(c->x5[i])));
        err += (h * e / sc) * (h * e / sc);
    }
    return NX > 0 ? sqrt(err / NX) : 0.0;
}

static fmi2Status integrate(Inst *c, double t_end) {
    double t = c->t;
    double h = c->h_int > 0 ? c->h_int : fmin(t_end - t, 1e-3);
    long n = 0;
    while (t < t_end && NX > 0) {
        int last = 0;
        if (t + h >= t_end || t + 1.0001 * h >= t_end) { h = t_end - t; last = 1; }
        double err = dp_trial(c, t, h);
        if (err < 0 || !isfinite(err)) {
            h *= 0.25; c->n_rejected++;
            if (h < 1e-14 * fmax(1.0, fabs(t)))
                return fail(c, "%s at t = %g", failed_block(c, "state became NaN or Inf"), t);
            continue;
        }
        double fac = err > 0 ? 0.9 * pow(err, -0.2) : 5.0;
        fac = fmin(5.0, fmax(0.2, fac));
        if (err <= 1.0) {
            memcpy(c->r + OFF_X, c->x5, NX * sizeof(double));
            t = last ? t_end : t + h;
            c->n_steps++;
            if (!last || fac < 1.0) c->h_int = h * fac;
        } else {
            c->n_rejected++;
        }
        h *= fac;
        if (h < 1e-14 * fmax(1.0, fabs(t))) return fail(c, "step size underflow at t = %g", t);
        if (++n > MAX_SUBSTEPS) return fail(c, "too many integrator steps before t = %g", t);
    }
    c->t = t_end;
    return fmi2OK;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component cc, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    Inst *c = (Inst *)cc;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < OFF_U || vr[i] >= OFF_W || order[i] != 1) {
            log_msg(c, fmi2Error, "logStatusError", "%s: input derivatives of order 1 of inputs only", c->name);
            return fmi2Error;
        }
        c->du[vr[i] - OFF_U] = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)vr; (void)order; (void)v;
    if (n == 0) return fmi2OK;
    log_msg((Inst *)c, fmi2Error, "logStatusError", "%s: output derivatives are not provided", ((Inst *)c)->name);
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component cc, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Inst *c = (Inst *)cc;
    (void)noSetPrior;
    if (c->mode != M_STEP) return fail(c, "fmi2DoStep called outside step mode (t = %g)", t);
    if (h < 0) return fail(c, "negative communication step %g at t = %g", h, t);
    if (fabs(t - c->t) > 1e-9 * fmax(1.0, fabs(t))) {
        return fail(c, "fmi2DoStep from t = %.17g but the FMU is at t = %.17g", t, c->t);
    }
    c->t = t; c->t_step0 = t;
    fmi2Status st = integrate(c, t + h);
    if (st != fmi2OK) return st;
    int bad;
    if (!all_finite(c->r + OFF_X, NX, &bad)) return fail(c, "state became NaN or Inf at t = %g", c->t);
    /* outputs at the end of the step with the inputs as they are at that time */
    for (int i = 0; i < NU; i++) c->r[OFF_U + i] = inputs_at(c, c->t)[i];
    memset(c->du, 0, sizeof c->du);
    c->t_step0 = c->t;
    c->dirty = 1;
    return update(c);
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)c; (void)s; *v = fmi2OK; return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    Inst *i = (Inst *)c;
    if (s == fmi2LastSuccessfulTime) { *v = i->t; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)c; (void)s; (void)v; return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    (void)c; (void)s;
    *v = fmi2False;
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)c; (void)s; (void)v; return fmi2Discard;
}
