/* The floor for the master's speed: the same FMUs in the same Gauss-Seidel loop, in plain C.
 *
 * Loads each FMU's binary with dlopen and, every base step, in the given order: sets the
 * component's inputs (from a table row held in memory or from other components' outputs),
 * calls fmi2DoStep and reads its outputs with fmi2GetReal. No recording, no checks beyond the
 * status codes: nothing a master could leave out.
 *
 * Usage: bare_loop CONFIG REPEAT. CONFIG (text, written by bench/bare_loop.py):
 *   fmus N
 *   fmu SO_PATH MODEL_ID GUID RESOURCE_URI EVERY N_START then N_START lines: VR VALUE
 *       (EVERY: the component steps every EVERY base steps, over EVERY * H)
 *   outputs N_OUT                                       then N_OUT lines:   FMU VR
 *   inputs N_IN                                         then N_IN lines:    FMU VR SOURCE INDEX
 *       (SOURCE -1: table column INDEX; SOURCE >= 0: output INDEX of the outputs list)
 *   table ROWS COLS                                     then ROWS lines of COLS values
 *   run STEPS H                                         order: the fmus in file order
 * Prints the best wall time of REPEAT runs (s) and the final output values.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2Functions.h"

typedef struct {
    void *lib;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    char id[256], guid[256], uri[1024];
    int n_start, every;
    fmi2ValueReference *start_vr;
    double *start_value;
    fmi2Component c;
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)status; (void)category;
    fprintf(stderr, "%s: %s\n", name, message);
}

static void *symbol(Fmu *f, const char *name) {
    void *p = dlsym(f->lib, name);
    if (!p) { fprintf(stderr, "%s: no symbol %s\n", f->id, name); exit(2); }
    return p;
}

static void load(Fmu *f, const char *so) {
    f->lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) { fprintf(stderr, "%s\n", dlerror()); exit(2); }
    f->instantiate = symbol(f, "fmi2Instantiate");
    f->free_instance = symbol(f, "fmi2FreeInstance");
    f->setup = symbol(f, "fmi2SetupExperiment");
    f->enter_init = symbol(f, "fmi2EnterInitializationMode");
    f->exit_init = symbol(f, "fmi2ExitInitializationMode");
    f->set_real = symbol(f, "fmi2SetReal");
    f->get_real = symbol(f, "fmi2GetReal");
    f->do_step = symbol(f, "fmi2DoStep");
}

static int n_fmu, n_out, n_in, rows, cols, steps;
static Fmu *fmus;
static int *out_fmu, *in_fmu, *in_src, *in_idx;
static fmi2ValueReference *out_vr, *in_vr;
static double *table, *outputs, h;

static void need(int ok) { if (!ok) { fprintf(stderr, "bad config\n"); exit(2); } }

static void read_config(const char *path) {
    FILE *cfg = fopen(path, "r");
    char so[1024];
    need(cfg && fscanf(cfg, " fmus %d", &n_fmu) == 1);
    fmus = calloc(n_fmu, sizeof(Fmu));
    for (int i = 0; i < n_fmu; i++) {
        Fmu *f = &fmus[i];
        need(fscanf(cfg, " fmu %1023s %255s %255s %1023s %d %d", so, f->id, f->guid, f->uri, &f->every,
                    &f->n_start) == 6 && f->every >= 1);
        load(f, so);
        f->start_vr = calloc(f->n_start + 1, sizeof(fmi2ValueReference));
        f->start_value = calloc(f->n_start + 1, sizeof(double));
        for (int k = 0; k < f->n_start; k++) need(fscanf(cfg, " %u %lf", &f->start_vr[k], &f->start_value[k]) == 2);
    }
    need(fscanf(cfg, " outputs %d", &n_out) == 1);
    out_fmu = calloc(n_out + 1, sizeof(int)); out_vr = calloc(n_out + 1, sizeof(fmi2ValueReference));
    outputs = calloc(n_out + 1, sizeof(double));
    for (int k = 0; k < n_out; k++) need(fscanf(cfg, " %d %u", &out_fmu[k], &out_vr[k]) == 2);
    need(fscanf(cfg, " inputs %d", &n_in) == 1);
    in_fmu = calloc(n_in + 1, sizeof(int)); in_vr = calloc(n_in + 1, sizeof(fmi2ValueReference));
    in_src = calloc(n_in + 1, sizeof(int)); in_idx = calloc(n_in + 1, sizeof(int));
    for (int k = 0; k < n_in; k++) need(fscanf(cfg, " %d %u %d %d", &in_fmu[k], &in_vr[k], &in_src[k], &in_idx[k]) == 4);
    need(fscanf(cfg, " table %d %d", &rows, &cols) == 2);
    table = calloc((size_t)rows * cols + 1, sizeof(double));
    for (long k = 0; k < (long)rows * cols; k++) need(fscanf(cfg, " %lf", &table[k]) == 1);
    need(fscanf(cfg, " run %d %lf", &steps, &h) == 2);
    fclose(cfg);
}

static void start(void) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    for (int i = 0; i < n_fmu; i++) {
        Fmu *f = &fmus[i];
        f->c = f->instantiate(f->id, fmi2CoSimulation, f->guid, f->uri, &cb, fmi2False, fmi2False);
        need(f->c != NULL);
        need(f->setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
        if (f->n_start) need(f->set_real(f->c, f->start_vr, f->n_start, f->start_value) == fmi2OK);
        need(f->enter_init(f->c) == fmi2OK && f->exit_init(f->c) == fmi2OK);
    }
    for (int k = 0; k < n_out; k++) need(fmus[out_fmu[k]].get_real(fmus[out_fmu[k]].c, &out_vr[k], 1, &outputs[k]) == fmi2OK);
}

/* One component's turn: inputs, doStep, outputs (one value per call, as the simplest master). */
static void turn(int i, int row, double t) {
    Fmu *f = &fmus[i];
    if (row % f->every) return;
    const double *tab = &table[(size_t)(row < rows ? row : rows - 1) * cols];
    for (int k = 0; k < n_in; k++) {
        if (in_fmu[k] != i) continue;
        double v = in_src[k] < 0 ? tab[in_idx[k]] : outputs[in_idx[k]];
        if (f->set_real(f->c, &in_vr[k], 1, &v) != fmi2OK) exit(3);
    }
    if (f->do_step(f->c, t, f->every * h, fmi2True) != fmi2OK) { fprintf(stderr, "doStep failed at %g\n", t); exit(3); }
    for (int k = 0; k < n_out; k++)
        if (out_fmu[k] == i && f->get_real(f->c, &out_vr[k], 1, &outputs[k]) != fmi2OK) exit(3);
}

static double run_once(void) {
    struct timespec a, b;
    start();
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (int step = 0; step < steps; step++)
        for (int i = 0; i < n_fmu; i++) turn(i, step, step * h);
    clock_gettime(CLOCK_MONOTONIC, &b);
    for (int i = 0; i < n_fmu; i++) fmus[i].free_instance(fmus[i].c);
    return (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
}

int main(int argc, char **argv) {
    if (argc != 3) { fprintf(stderr, "usage: bare_loop CONFIG REPEAT\n"); return 2; }
    read_config(argv[1]);
    double best = 1e30;
    for (int r = 0; r < atoi(argv[2]); r++) {
        double w = run_once();
        if (w < best) best = w;
    }
    printf("%.9f\n", best);
    for (int k = 0; k < n_out; k++) printf("%.17g\n", outputs[k]);
    return 0;
}
