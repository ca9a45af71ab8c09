/*
 * Co-Simulation integrator: the Dormand-Prince 5(4) pair with step-size control.
 *
 * The tolerance is the one given to fmi2SetupExperiment (else DEFAULT_TOLERANCE). Inputs are
 * held over a communication step, or extrapolated linearly with the derivatives given through
 * fmi2SetRealInputDerivatives (order 1); the extrapolation never writes into the inputs.
 *
 * A model evaluation that fails at a trial point (an assert among them) shortens the step, so
 * the integration stops at the boundary of the assert's region, then fails with its message.
 *
 * The states are overwritten only by an accepted step, so when the integration stops early
 * the instance holds the states of the last accepted step and c->v.t is its time.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "wrapper.h"

#define MAX_SUBSTEPS 10000000L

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

/* one trial step of size h from (t, x = states); result in c->x5; returns the error norm, or
 * -(code) of the first failed model evaluation */
static double dp_trial(Inst *c, double t, double h) {
    const double *x = c->v.r + OFF_X;
    for (int s = 0; s < 7; s++) {
        for (int i = 0; i < NX; i++) {
            double acc = x[i];
            for (int j = 0; j < s; j++) acc += h * DP_A[s][j] * c->k[j][i];
            c->xs[i] = acc;
        }
        int bad;
        if (s == 6) memcpy(c->x5, c->xs, sizeof c->xs);
        if (!all_finite(c->xs, NX, &bad)) return -1.0;
        int rc = eval_ode(c, t + DP_C[s] * h, c->xs, inputs_at(c, t + DP_C[s] * h), c->k[s], c->wtmp);
        if (rc) return -(double)rc;
    }
    double err = 0.0;
    for (int i = 0; i < NX; i++) {
        double e = 0.0;
        for (int s = 0; s < 7; s++) e += DP_E[s] * c->k[s][i];
        double sc = c->v.tol * (1.0 + fmax(fabs(x[i]), fabs(c->x5[i])));
        err += (h * e / sc) * (h * e / sc);
    }
    return NX > 0 ? sqrt(err / NX) : 0.0;
}

/* stop early at t: the states are those accepted at t; returns the code of integrate() */
static int stop(Inst *c, double t, const char *why, double t_fail, int code) {
    snprintf(c->reason, sizeof c->reason, "%s%s at t = %.17g", code == 2 ? "assert failed: " : "", why, t_fail);
    c->v.t = t;
    return code;
}

int integrate(Inst *c, double t_end) {
    double t = c->v.t;
    double h = c->v.h_int > 0 ? c->v.h_int : fmin(t_end - t, 1e-3);
    long n = 0;
    int last_rc = 0;
    while (t < t_end && NX > 0) {
        int last = 0;
        if (t + h >= t_end || t + 1.0001 * h >= t_end) { h = t_end - t; last = 1; }
        double err = dp_trial(c, t, h);
        if (err < 0) { /* a model evaluation failed: retry shorter */
            last_rc = (int)(-err);
            h *= 0.25; c->v.n_rejected++;
            if (h < 1e-14 * fmax(1.0, fabs(t)))
                return stop(c, t, eval_error(c, last_rc), t + 4.0 * h, last_rc == EVAL_ASSERT ? 2 : 1);
            continue;
        }
        double fac = err > 0 ? 0.9 * pow(err, -0.2) : 5.0; /* err = inf or NaN: fac = 0.2, rejected */
        fac = fmin(5.0, fmax(0.2, fac));
        if (err <= 1.0) {
            memcpy(c->v.r + OFF_X, c->x5, NX * sizeof(double));
            t = last ? t_end : t + h;
            c->v.n_steps++;
            if (!last || fac < 1.0) c->v.h_int = h * fac;
        } else {
            c->v.n_rejected++;
        }
        h *= fac;
        if (h < 1e-14 * fmax(1.0, fabs(t))) return stop(c, t, "step size underflow", t, 1);
        if (++n > MAX_SUBSTEPS) return stop(c, t, "too many integrator steps", t, 1);
    }
    c->v.t = t_end;
    return 0;
}
