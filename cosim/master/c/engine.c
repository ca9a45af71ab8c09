/* The native stepping core of the co-simulation master (cosim/master/native.py drives it).
 *
 * Python opens, instantiates and initialises the FMUs, computes the values at t0 and records the
 * first row; this loop then runs base steps k -> k + 1 exactly as cosim/master/algorithm.py does:
 * each component due at k (k % every == 0) in the Gauss-Seidel order gets its inputs from the
 * "bus" (the latest outputs and table values, laid out as the recorded row), sets them with one
 * fmi2Set<Type> per type, calls fmi2DoStep over every * h (clipped at the stop time, or its fixed
 * step), reads its outputs with one fmi2Get<Type> per type. Jacobi gathers every due component's
 * inputs before the first one steps and publishes a component's outputs when its own step ends
 * (after the base step in which it ends, in the order; all of them at the stop time or when the
 * run stops). Then the tables are read at t_{k+1} (hold and linear, the same
 * arithmetic as cosim.master.table.TableSource) and every m-th row is recorded.
 *
 * The FMI functions are the FMUs' own (addresses taken from the libraries Python loaded), called on
 * the instances Python created. engine_run returns to Python when the run is done, the row buffer
 * is full, the wall-time budget is spent, or an FMI call returned more than fmi2Warning (then
 * err_* name the component, the call and the status, and the state says where to resume).
 *
 * Built with -ffp-contract=off so that no multiply-add is fused: the traces equal the Python
 * engine's bit for bit.
 */
#include <stddef.h>
#include <string.h>
#include <time.h>

typedef unsigned int vr_t;
typedef int (*set_real_f)(void *, const vr_t *, size_t, const double *);
typedef int (*get_real_f)(void *, const vr_t *, size_t, double *);
typedef int (*set_int_f)(void *, const vr_t *, size_t, const int *);
typedef int (*get_int_f)(void *, const vr_t *, size_t, int *);
typedef int (*do_step_f)(void *, double, double, int);
typedef int (*get_string_f)(void *, const vr_t *, size_t, const char **);

#define STR_CAP 65536 /* a String output's bytes kept, its terminating zero included */

enum { G_REAL = 0, G_INT = 1, G_BOOL = 2 };
enum { CALL_SET = 0, CALL_GET = 3, CALL_DO_STEP = 6, CALL_GET_STRING = 7, STRING_TOO_LONG = 8 };
enum { RUN_DONE = 0, RUN_ERROR = 1, RUN_FULL = 2, RUN_TIME = 3, RUN_STOPPED = 4, RUN_STRINGS = 5 };

typedef struct {
    int type, n;
    long start; /* inputs: position in the component's input list; outputs: bus index */
    const vr_t *vrs;
} Group;

typedef struct {
    void *c;
    void *set[3], *get[3], *do_step;
    long every;
    double fixed_h; /* > 0: the constant step of an FMU that cannot vary it */
    int n_in;
    const long *in_src; /* bus index per input */
    double *in_val;     /* the gathered inputs */
    int *scratch;       /* Integer / Boolean values on their way in or out */
    int n_in_groups, n_out_groups;
    const Group *in_groups, *out_groups;
    double time;        /* as the Python slave's .time: step start, then its end */
    void *get_string;
    int n_str;          /* String outputs: read and copied with the outputs, compared at each row */
    const vr_t *str_vrs;
    const char **str_val; /* as the FMU returned them (valid until its next call only) */
    char *str_cur, *str_prev; /* n_str x STR_CAP each: the values now, and at the last recorded row */
    int *str_cur_len, *str_prev_len; /* their lengths; -1: none recorded yet */
} Comp;

typedef struct {
    int hold, cols;
    long rows, bus;     /* bus: index of the first column */
    const double *time, *matrix; /* matrix: rows x cols, row-major */
} Table;

typedef struct {
    int n_comp, n_tables, jacobi, n_bus;
    Comp *comps;        /* in the Gauss-Seidel order */
    Table *tables;
    double t0, h, t_stop;
    long n_steps, interval;
    double *bus;        /* bus[0] = time, then the recorded signals */
    double *rows;       /* the row buffer, cap x n_bus */
    long cap, n_rows;
    /* state between calls */
    long k;
    int pos, staged, resume_pull, stop_after;
    /* the failed call */
    int err_comp, err_call, err_status;
    double err_t, err_h;
    int strings_changed; /* a String output differs from the last recorded row: Python logs it */
} Engine;

static double grid(const Engine *e, long k) {
    return k == e->n_steps ? e->t_stop : e->t0 + (double)k * e->h;
}

static long count_le(const double *x, long n, double v) { /* numpy.searchsorted(x, v, 'right') */
    long lo = 0, hi = n;
    while (lo < hi) {
        long mid = lo + (hi - lo) / 2;
        if (v < x[mid]) hi = mid; else lo = mid + 1;
    }
    return lo;
}

static void table_update(const Table *tb, double t, double *out) {
    const double *m = tb->matrix;
    if (tb->hold) {
        double a = t < 0 ? -t : t;
        double tol = 1e-9 * (a > 1.0 ? a : 1.0);
        long k = count_le(tb->time, tb->rows, t + tol) - 1;
        if (k < 0) k = 0;
        if (k > tb->rows - 1) k = tb->rows - 1;
        memcpy(out, m + k * tb->cols, sizeof(double) * tb->cols);
        return;
    }
    long k = count_le(tb->time, tb->rows, t);
    if (k <= 0) { memcpy(out, m, sizeof(double) * tb->cols); return; }
    if (k >= tb->rows) { memcpy(out, m + (tb->rows - 1) * tb->cols, sizeof(double) * tb->cols); return; }
    double w = (t - tb->time[k - 1]) / (tb->time[k] - tb->time[k - 1]);
    double v = 1 - w;
    const double *a = m + (k - 1) * tb->cols, *b = m + k * tb->cols;
    for (int j = 0; j < tb->cols; j++) out[j] = v * a[j] + w * b[j];
}

static void gather(Engine *e, Comp *c) {
    for (int j = 0; j < c->n_in; j++) c->in_val[j] = e->bus[c->in_src[j]];
}

static int fail(Engine *e, int i, int call, int status, double t) {
    e->err_comp = i; e->err_call = call; e->err_status = status; e->err_t = t;
    return RUN_ERROR;
}

static int push(Engine *e, int i) {
    Comp *c = &e->comps[i];
    for (int g = 0; g < c->n_in_groups; g++) {
        const Group *gr = &c->in_groups[g];
        int st;
        if (gr->type == G_REAL) {
            st = ((set_real_f)c->set[G_REAL])(c->c, gr->vrs, gr->n, c->in_val + gr->start);
        } else {
            for (int j = 0; j < gr->n; j++) c->scratch[j] = (int)__builtin_rint(c->in_val[gr->start + j]);
            st = ((set_int_f)c->set[gr->type])(c->c, gr->vrs, gr->n, c->scratch);
        }
        if (st > 1) return fail(e, i, CALL_SET + gr->type, st, c->time);
    }
    return 0;
}

static int pull(Engine *e, int i) {
    Comp *c = &e->comps[i];
    for (int g = 0; g < c->n_out_groups; g++) {
        const Group *gr = &c->out_groups[g];
        int st;
        if (gr->type == G_REAL) {
            st = ((get_real_f)c->get[G_REAL])(c->c, gr->vrs, gr->n, e->bus + gr->start);
        } else {
            st = ((get_int_f)c->get[gr->type])(c->c, gr->vrs, gr->n, c->scratch);
            if (st <= 1)
                for (int j = 0; j < gr->n; j++) e->bus[gr->start + j] = (double)c->scratch[j];
        }
        if (st > 1) return fail(e, i, CALL_GET + gr->type, st, c->time);
    }
    if (c->n_str) {
        int st = ((get_string_f)c->get_string)(c->c, c->str_vrs, c->n_str, c->str_val);
        if (st > 1) return fail(e, i, CALL_GET_STRING, st, c->time);
        for (int j = 0; j < c->n_str; j++) { /* copied now: the FMU may reuse the memory */
            const char *v = c->str_val[j] ? c->str_val[j] : "";
            size_t n = strlen(v);
            if (n >= STR_CAP) { e->err_h = (double)n; return fail(e, i, STRING_TOO_LONG, j, c->time); }
            memcpy(c->str_cur + (size_t)j * STR_CAP, v, n);
            c->str_cur_len[j] = (int)n;
        }
    }
    return 0;
}

static void compare_strings(Engine *e) {
    for (int i = 0; i < e->n_comp; i++) {
        Comp *c = &e->comps[i];
        for (int j = 0; j < c->n_str; j++) {
            const char *cur = c->str_cur + (size_t)j * STR_CAP;
            char *prev = c->str_prev + (size_t)j * STR_CAP;
            int n = c->str_cur_len[j];
            if (c->str_prev_len[j] == n && memcmp(prev, cur, (size_t)n) == 0) continue;
            e->strings_changed = 1;
            memcpy(prev, cur, (size_t)n);
            c->str_prev_len[j] = n;
        }
    }
}

/* The due components of step k from position e->pos on. */
static int turns(Engine *e, long k, double t, double t_next) {
    for (; e->pos < e->n_comp; e->pos++) {
        int i = e->pos;
        Comp *c = &e->comps[i];
        if (k % c->every) continue;
        if (!e->jacobi) gather(e, c);
        if (push(e, i)) return RUN_ERROR;
        double end = t + (double)c->every * (t_next - t);
        double h = c->fixed_h > 0 ? c->fixed_h : (e->t_stop < end ? e->t_stop : end) - t;
        c->time = t;
        int st = ((do_step_f)c->do_step)(c->c, t, h, 1);
        if (st > 1) { e->err_h = h; return fail(e, i, CALL_DO_STEP, st, t); }
        c->time = t + h;
        if (!e->jacobi && pull(e, i)) return RUN_ERROR;
    }
    return 0;
}

/* Jacobi: the outputs of every component whose step ends at t_next, in the order. */
static int publish(Engine *e, long k, double t_next) {
    for (int i = 0; i < e->n_comp; i++)
        if ((k + 1) % e->comps[i].every == 0 || t_next >= e->t_stop || e->stop_after)
            if (pull(e, i)) return RUN_ERROR;
    return 0;
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Run until done, the row buffer is full, ``budget`` seconds have passed, or an FMI call fails. */
int engine_run(Engine *e, double budget) {
    double start = now();
    while (e->k < e->n_steps) {
        long k = e->k;
        double t = grid(e, k), t_next = grid(e, k + 1);
        if (e->resume_pull) { /* after a discarded step that reached its end (fmi2Terminated) */
            e->resume_pull = 0;
            if (!e->jacobi && pull(e, e->pos)) return RUN_ERROR;
            e->pos++;
        } else if (e->pos == 0 && e->jacobi && !e->staged) {
            for (int i = 0; i < e->n_comp; i++)
                if (k % e->comps[i].every == 0) gather(e, &e->comps[i]);
            e->staged = 1;
        }
        if (turns(e, k, t, t_next)) return RUN_ERROR;
        if (e->jacobi && publish(e, k, t_next)) return RUN_ERROR;
        e->pos = 0; e->staged = 0;
        for (int j = 0; j < e->n_tables; j++) table_update(&e->tables[j], t_next, e->bus + e->tables[j].bus);
        e->k = k + 1;
        e->bus[0] = t_next;
        if (e->k % e->interval == 0 || e->k == e->n_steps || e->stop_after) {
            memcpy(e->rows + e->n_rows * e->n_bus, e->bus, sizeof(double) * e->n_bus);
            e->n_rows++;
            compare_strings(e);
        }
        if (e->stop_after) return RUN_STOPPED;
        if (e->strings_changed) { e->strings_changed = 0; return RUN_STRINGS; }
        if (e->n_rows == e->cap) return RUN_FULL;
        if (now() - start > budget) return RUN_TIME;
    }
    return RUN_DONE;
}
