/*
 * A minimal FMI 2.0 Co-Simulation driver, the same source for linux64 (dlopen) and win64
 * (LoadLibrary; cross-compiled with mingw-w64 and run under wine64). It runs a binary for
 * STOP seconds with a fixed communication step, sets one input to 0.3 + 0.5 sin(2 pi t) before
 * each step, and prints the time and every Real variable after each step with 17 digits.
 *
 * usage: fmi2_loader BINARY GUID N_REAL INPUT_VR [STOP [STEP]]    (INPUT_VR < 0: no input)
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
#define OPEN(path) ((void *)LoadLibraryA(path))
#define SYMBOL(lib, name) ((void *)GetProcAddress((HMODULE)(lib), name))
#else
#include <dlfcn.h>
#define OPEN(path) dlopen(path, RTLD_NOW | RTLD_LOCAL)
#define SYMBOL(lib, name) dlsym(lib, name)
#endif

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String cat,
                   fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s %d %s] %s\n", name, (int)status, cat, message);
}

#define LOAD(var, type, name) \
    type *var = (type *)SYMBOL(lib, name); \
    if (!var) { fprintf(stderr, "missing %s\n", name); return 2; }

#define CHECK(call) \
    do { if ((call) != fmi2OK) { fprintf(stderr, "%s failed\n", #call); return 3; } } while (0)

int main(int argc, char **argv) {
    if (argc < 5) { fprintf(stderr, "usage: %s BINARY GUID N_REAL INPUT_VR [STOP [STEP]]\n", argv[0]); return 1; }
    int n_real = atoi(argv[3]), input_vr = atoi(argv[4]);
    double stop = argc > 5 ? atof(argv[5]) : 1.0, h = argc > 6 ? atof(argv[6]) : 1e-3;
    void *lib = OPEN(argv[1]);
    if (!lib) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    LOAD(instantiate, fmi2InstantiateTYPE, "fmi2Instantiate")
    LOAD(setup, fmi2SetupExperimentTYPE, "fmi2SetupExperiment")
    LOAD(enter_init, fmi2EnterInitializationModeTYPE, "fmi2EnterInitializationMode")
    LOAD(exit_init, fmi2ExitInitializationModeTYPE, "fmi2ExitInitializationMode")
    LOAD(set_real, fmi2SetRealTYPE, "fmi2SetReal")
    LOAD(get_real, fmi2GetRealTYPE, "fmi2GetReal")
    LOAD(do_step, fmi2DoStepTYPE, "fmi2DoStep")
    LOAD(terminate, fmi2TerminateTYPE, "fmi2Terminate")
    LOAD(free_instance, fmi2FreeInstanceTYPE, "fmi2FreeInstance")
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("loader", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 3; }
    fmi2ValueReference *vr = malloc((size_t)n_real * sizeof *vr);
    fmi2Real *v = malloc((size_t)n_real * sizeof *v);
    for (int i = 0; i < n_real; i++) vr[i] = (fmi2ValueReference)i;
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(enter_init(c));
    CHECK(exit_init(c));
    long n = lround(stop / h);
    for (long k = 0; k < n; k++) {
        double t = k * h; /* drift-free grid */
        if (input_vr >= 0) {
            fmi2ValueReference u = (fmi2ValueReference)input_vr;
            fmi2Real value = 0.3 + 0.5 * sin(2.0 * 3.14159265358979323846 * t);
            CHECK(set_real(c, &u, 1, &value));
        }
        CHECK(do_step(c, t, h, fmi2True));
        CHECK(get_real(c, vr, (size_t)n_real, v));
        printf("%.17g", (k + 1) * h);
        for (int i = 0; i < n_real; i++) printf(" %.17g", v[i]);
        printf("\n");
    }
    CHECK(terminate(c));
    free_instance(c);
    free(vr);
    free(v);
    return 0;
}
