/*
 * Model evaluation (the CasADi functions m_init, m_ode, m_fwd), logging and the error state.
 *
 * m_init(p) -> (pc, x0c)                        calculated parameters and calculated state starts
 * m_ode(t, x, u, [p; pc], wg) -> (dx, w, res)   res: residuals of the nonlinear blocks
 * m_fwd(t, x, u, [p; pc], wg, seed_x, seed_u) -> (d dx, d w): forward-mode directional derivative
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wrapper.h"

static void vlog(Inst *c, fmi2Status st, const char *cat, const char *fmt, va_list ap) {
    char buf[1024];
    if (!c->cb.logger) return;
    if (st == fmi2OK && !c->logging) return;
    vsnprintf(buf, sizeof buf, fmt, ap);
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

void log_msg(Inst *c, fmi2Status st, const char *cat, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, st, cat, fmt, ap);
    va_end(ap);
}

/* log an error (message prefixed with the instance name), enter the error state */
fmi2Status fail(Inst *c, const char *fmt, ...) {
    char buf[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    log_msg(c, fmi2Error, "logStatusError", "%s: %s", c->name, buf);
    c->v.state = ST_ERROR;
    return fmi2Error;
}

const char *state_name(int state) {
    switch (state) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INIT: return "initialization mode";
    case ST_EVENT: return "event mode";
    case ST_CONT: return "continuous-time mode";
    case ST_STEP_COMPLETE: return "step complete";
    case ST_STEP_FAILED: return "step failed";
    case ST_TERMINATED: return "terminated";
    case ST_ERROR: return "error";
    default: return "unknown";
    }
}

/* dx, w <- model(t, x, u); returns 0 on success, 1 on non-finite values, 2 on a failed solve,
 * EVAL_ASSERT when an assert of the model is violated (c->assert_failed says which) */
int eval_ode(Inst *c, double t, const double *x, const double *u, double *dx, double *w) {
    double tt = t;
    c->arg[0] = &tt; c->arg[1] = x; c->arg[2] = u; c->arg[3] = c->v.r + OFF_P; c->arg[4] = c->v.r + OFF_W;
    c->res[0] = dx; c->res[1] = w; c->res[2] = c->resid;
    if (m_ode(c->arg, c->res, c->iw, c->w, 0)) return 2;
    int bad;
    for (int i = 0; i < MODEL_NRES; i++)
        if (!(fabs(c->resid[i]) <= NL_RESIDUAL_TOL)) return 2;
    for (int k = 0; k < NASSERT; k++)
        if (!(w[ASSERT_W[k]] > 0.5)) { c->assert_failed = k; return EVAL_ASSERT; }
    if (!all_finite(dx, NX, &bad) || !all_finite(w, NW, &bad)) return 1;
    return 0;
}

/* what a non-zero eval_ode code means */
const char *eval_error(const Inst *c, int rc) {
    if (rc == EVAL_ASSERT) return ASSERT_MESSAGES[c->assert_failed];
    if (rc == 2) { /* the block whose residual failed (MODEL_RES_TEXT of model_labels.c) */
        for (int i = 0; i < MODEL_NRES; i++)
            if (!(fabs(c->resid[i]) <= NL_RESIDUAL_TOL)) return MODEL_RES_TEXT[i];
        return "an equation block could not be solved";
    }
    if (rc == 1) return "derivatives or outputs are NaN or Inf";
    return "the model evaluation failed";
}

/* the inputs at time t: the values set, extrapolated with their derivatives from the time set */
const double *inputs_at(Inst *c, double t) {
    for (int i = 0; i < NU; i++) c->uu[i] = c->v.r[OFF_U + i] + c->v.du[i] * (t - c->v.t_u[i]);
    return c->uu;
}

/* r[dx], r[w] at the current point. A failure is fmi2Discard in Model Exchange (the
 * integrator may retry with a smaller step; the FMU's state is unchanged), fmi2Error in
 * Co-Simulation */
fmi2Status update(Inst *c) {
    if (!c->v.dirty) return fmi2OK;
    int rc = eval_ode(c, c->v.t, c->v.r + OFF_X, inputs_at(c, c->v.t), c->v.r + OFF_DX, c->v.r + OFF_W);
    if (rc == EVAL_ASSERT) return fail(c, "assert failed at t = %.17g: %s", c->v.t, eval_error(c, rc));
    if (rc && c->v.type == fmi2ModelExchange && c->v.state != ST_INIT) {
        log_msg(c, fmi2Discard, "logStatusDiscard", "%s: %s at t = %g", c->name, eval_error(c, rc), c->v.t);
        return fmi2Discard;
    }
    if (rc) return fail(c, "%s at t = %g", eval_error(c, rc), c->v.t);
    c->v.dirty = 0;
    return fmi2OK;
}

/* d_dx, d_w <- directional derivative along (seed_x, seed_u) at the current point */
fmi2Status eval_fwd(Inst *c) {
    double tt = c->v.t;
    c->arg[0] = &tt; c->arg[1] = c->v.r + OFF_X; c->arg[2] = inputs_at(c, c->v.t); c->arg[3] = c->v.r + OFF_P;
    c->arg[4] = c->v.r + OFF_W; c->arg[5] = c->seed_x; c->arg[6] = c->seed_u;
    c->res[0] = c->d_dx; c->res[1] = c->d_w;
    if (m_fwd(c->arg, c->res, c->iw, c->w, 0))
        return fail(c, "directional derivative evaluation failed at t = %g", c->v.t);
    return fmi2OK;
}

fmi2Status initialize(Inst *c) {
    double x0c[PAD(NX)];
    c->arg[0] = c->v.r + OFF_P;
    c->res[0] = c->v.r + OFF_PC; c->res[1] = x0c;
    if (m_init(c->arg, c->res, c->iw, c->w, 0)) return fail(c, "parameter evaluation failed at t = %g", c->v.t);
    for (int i = 0; i < NX; i++)
        if (STATE_START_CALCULATED[i]) c->v.r[OFF_X + i] = x0c[i];
    int bad;
    if (!all_finite(c->v.r + OFF_X, NX, &bad))
        return fail(c, "start value of %s is NaN or Inf", REAL_NAMES[OFF_X + bad]);
    if (!all_finite(c->v.r + OFF_P, NP + NPC, &bad))
        return fail(c, "parameter %s is NaN or Inf", REAL_NAMES[OFF_P + bad]);
    c->v.dirty = 1;
    return update(c);
}

/* values are current: in initialization mode from the parameters and starts as set so far */
fmi2Status refresh(Inst *c) {
    if (c->v.state == ST_INIT && c->v.dirty) return initialize(c);
    return update(c);
}

int all_finite(const double *v, int n, int *bad) {
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) { *bad = i; return 0; }
    return 1;
}

/* ---- instance memory -------------------------------------------------------------------- */

int alloc_work(Inst *c) {
    casadi_int a = 0, r = 0, iw = 0, w = 0, a1, r1, iw1, w1;
    m_init_work(&a1, &r1, &iw1, &w1); a = a1; r = r1; iw = iw1; w = w1;
    m_ode_work(&a1, &r1, &iw1, &w1);
    a = a1 > a ? a1 : a; r = r1 > r ? r1 : r; iw = iw1 > iw ? iw1 : iw; w = w1 > w ? w1 : w;
    m_fwd_work(&a1, &r1, &iw1, &w1);
    a = a1 > a ? a1 : a; r = r1 > r ? r1 : r; iw = iw1 > iw ? iw1 : iw; w = w1 > w ? w1 : w;
    c->arg = calloc((size_t)a + 1, sizeof *c->arg);
    c->res = calloc((size_t)r + 1, sizeof *c->res);
    c->iw = calloc((size_t)iw + 1, sizeof *c->iw);
    c->w = calloc((size_t)w + 1, sizeof *c->w);
    c->resid = calloc((size_t)MODEL_NRES + 1, sizeof *c->resid);
    return c->arg && c->res && c->iw && c->w && c->resid;
}

void free_inst(Inst *c) {
    if (!c) return;
    free(c->arg); free(c->res); free(c->iw); free(c->w); free(c->resid); free(c->name); free(c);
}

void reset_values(Inst *c, int type) {
    memset(&c->v, 0, sizeof c->v);
    for (int i = 0; i < NR; i++) c->v.r[i] = REAL_START[i];
    c->v.type = type;
    c->v.state = ST_INSTANTIATED;
    c->v.dirty = 1;
    c->v.tol = DEFAULT_TOLERANCE;
}
