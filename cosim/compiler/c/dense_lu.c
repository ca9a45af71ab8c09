/*
 * Dense LU factorisation with partial (row) pivoting, for the linear blocks that the generated
 * code solves numerically at run time (cosim.compiler.staging). Plain C99, libm only.
 * Matrices are column-major (CasADi's layout): a[i + j*n] is row i, column j.
 */
#include <float.h>
#include <math.h>

#include "dense_lu.h"

int cosim_lu_factor(double *a, int n, int *piv) {
    double amax = 0.0;
    for (int i = 0; i < n * n; i++) {
        if (!isfinite(a[i])) return 0; /* NaN/Inf: let it propagate, the caller reports it */
        if (fabs(a[i]) > amax) amax = fabs(a[i]);
    }
    const double tiny = amax * n * DBL_EPSILON;
    for (int k = 0; k < n; k++) {
        int p = k;
        for (int i = k + 1; i < n; i++)
            if (fabs(a[i + k * n]) > fabs(a[p + k * n])) p = i;
        piv[k] = p;
        if (!(fabs(a[p + k * n]) > tiny)) return k + 1;
        if (p != k)
            for (int j = 0; j < n; j++) {
                double tmp = a[k + j * n]; a[k + j * n] = a[p + j * n]; a[p + j * n] = tmp;
            }
        const double inv = 1.0 / a[k + k * n];
        for (int i = k + 1; i < n; i++) a[i + k * n] *= inv;
        for (int j = k + 1; j < n; j++) {
            const double akj = a[k + j * n];
            if (akj != 0.0)
                for (int i = k + 1; i < n; i++) a[i + j * n] -= a[i + k * n] * akj;
        }
    }
    return 0;
}

void cosim_lu_solve(const double *lu, int n, const int *piv, double *b) {
    for (int k = 0; k < n; k++)
        if (piv[k] != k) { double tmp = b[k]; b[k] = b[piv[k]]; b[piv[k]] = tmp; }
    for (int k = 0; k < n; k++) {
        const double bk = b[k];
        if (bk != 0.0)
            for (int i = k + 1; i < n; i++) b[i] -= lu[i + k * n] * bk;
    }
    for (int k = n - 1; k >= 0; k--) {
        b[k] /= lu[k + k * n];
        const double bk = b[k];
        if (bk != 0.0)
            for (int i = 0; i < k; i++) b[i] -= lu[i + k * n] * bk;
    }
}
