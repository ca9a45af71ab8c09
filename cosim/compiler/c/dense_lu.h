/* Dense LU with partial pivoting (dense_lu.c): column-major n x n matrices. */
#ifndef COSIM_DENSE_LU_H
#define COSIM_DENSE_LU_H

/* a <- L and U of P a = L U, piv[k]: the row exchanged with row k at step k.
   Returns 0, or k + 1 when pivot k is below n * DBL_EPSILON * max|a| (singular matrix). */
int cosim_lu_factor(double *a, int n, int *piv);

/* b <- a^-1 b from the factors of cosim_lu_factor */
void cosim_lu_solve(const double *lu, int n, const int *piv, double *b);

#endif
