/*
 * Generic FMI 2.0 Co-Simulation FMU of a table: every column after `time` is a Real output.
 *
 * Written once for every table. The FMU carries its data in resources/:
 *   table.csv          header `time,<column>,...`, then one row per time, `.`-decimal numbers
 *   interpolation.txt  `hold` or `linear`
 * Both are read at fmi2Instantiate; output k (value reference k, 1-based) is column k.
 *
 * Semantics, the same as the master's table source (cosim/master/table.py), operation by
 * operation, so that both give the same doubles at the same time:
 *   hold    the last row whose time is at or before t + 1e-9 max(1, |t|) (before the first row:
 *           the first row; after the last: the last row);
 *   linear  w = (t - t[k-1]) / (t[k] - t[k-1]), v = (1 - w) v[k-1] + w v[k] for
 *           t[k-1] <= t < t[k]; the first row before the table, the last row held after it.
 * The outputs hold the values at the current time: the start time after initialization, the
 * end of the step after fmi2DoStep. Build with -ffp-contract=off (no fused multiply-add).
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_PATH 4096

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    int logging;
    int hold;         /* 1: hold, 0: linear */
    size_t rows, cols; /* cols: outputs (columns after time) */
    double *time;     /* rows */
    double *data;     /* rows x cols, row major */
    double *values;   /* cols: the outputs at t */
    double t;
} Inst;

static void log_msg(Inst *c, fmi2Status st, const char *cat, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, st, cat, "%s", buf);
}

/* ---- the table ------------------------------------------------------------------------- */

/* Number of rows whose time is <= x (numpy's searchsorted(time, x, side="right")). */
static size_t rows_at_or_before(const Inst *c, double x) {
    size_t lo = 0, hi = c->rows;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (c->time[mid] <= x) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

static void update(Inst *c) {
    const double t = c->t;
    size_t n = c->rows, k;
    if (c->hold) {
        double tol = 1e-9 * fmax(1.0, fabs(t));
        k = rows_at_or_before(c, t + tol);
        memcpy(c->values, c->data + (k == 0 ? 0 : k - 1) * c->cols, c->cols * sizeof(double));
        return;
    }
    k = rows_at_or_before(c, t);
    if (k == 0 || k >= n) {
        memcpy(c->values, c->data + (k == 0 ? 0 : n - 1) * c->cols, c->cols * sizeof(double));
        return;
    }
    double w = (t - c->time[k - 1]) / (c->time[k] - c->time[k - 1]);
    const double *a = c->data + (k - 1) * c->cols, *b = c->data + k * c->cols;
    for (size_t j = 0; j < c->cols; j++) c->values[j] = (1 - w) * a[j] + w * b[j];
}

/* The folder of fmuResourceLocation ("file:///a/b", "file:/a/b" or a plain path), %XX decoded. */
static int resource_dir(const char *uri, char *out, size_t size) {
    const char *p = uri;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
    }
    size_t n = 0;
    for (; *p && n + 1 < size; p++) {
        if (p[0] == '%' && isxdigit((unsigned char)p[1]) && isxdigit((unsigned char)p[2])) {
            char hex[3] = {p[1], p[2], 0};
            out[n++] = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = 0;
    while (n > 1 && out[n - 1] == '/') out[--n] = 0;
    return *p == 0;
}

static FILE *open_resource(Inst *c, const char *dir, const char *file) {
    char path[MAX_PATH + 64];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    FILE *f = fopen(path, "r");
    if (!f) log_msg(c, fmi2Error, "logStatusError", "cannot open %s (%s)", path, strerror(errno));
    return f;
}

static int read_interpolation(Inst *c, const char *dir) {
    FILE *f = open_resource(c, dir, "interpolation.txt");
    char word[32] = {0};
    if (!f) return 0;
    int ok = fscanf(f, "%31s", word) == 1;
    fclose(f);
    if (ok && strcmp(word, "hold") == 0) c->hold = 1;
    else if (ok && strcmp(word, "linear") == 0) c->hold = 0;
    else {
        log_msg(c, fmi2Error, "logStatusError", "interpolation.txt: '%s' is neither hold nor linear", word);
        return 0;
    }
    return 1;
}

/* Parse one CSV row of `need` numbers into out; 0 with a message on a malformed row. */
static int parse_row(Inst *c, char *line, size_t lineno, double *out, size_t need) {
    char *p = line, *end;
    for (size_t j = 0; j < need; j++) {
        errno = 0;
        out[j] = strtod(p, &end);
        if (end == p || !isfinite(out[j])) {
            log_msg(c, fmi2Error, "logStatusError", "table.csv line %zu: field %zu is not a finite number", lineno, j + 1);
            return 0;
        }
        while (*end == ' ' || *end == '\t') end++;
        if (j + 1 < need && *end != ',') {
            log_msg(c, fmi2Error, "logStatusError", "table.csv line %zu: %zu fields, the header has %zu", lineno, j + 1, need);
            return 0;
        }
        p = end + (j + 1 < need);
    }
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') p++;
    if (*p) {
        log_msg(c, fmi2Error, "logStatusError", "table.csv line %zu: more fields than the header's %zu", lineno, need);
        return 0;
    }
    return 1;
}

static int append_row(Inst *c, const double *row, size_t *cap) {
    if (c->rows == *cap) {
        *cap = *cap ? 2 * *cap : 1024;
        double *t = realloc(c->time, *cap * sizeof(double));
        if (t) c->time = t;
        double *d = realloc(c->data, *cap * c->cols * sizeof(double) + sizeof(double));
        if (d) c->data = d;
        if (!t || !d) return 0;
    }
    if (c->rows > 0 && !(row[0] > c->time[c->rows - 1])) {
        log_msg(c, fmi2Error, "logStatusError", "table.csv line %zu: time %.17g does not increase", c->rows + 2, row[0]);
        return 0;
    }
    c->time[c->rows] = row[0];
    memcpy(c->data + c->rows * c->cols, row + 1, c->cols * sizeof(double));
    c->rows++;
    return 1;
}

static int read_table(Inst *c, const char *dir) {
    FILE *f = open_resource(c, dir, "table.csv");
    if (!f) return 0;
    size_t size = 1 << 16, cap = 0, lineno = 1;
    char *line = malloc(size);
    int ok = line && fgets(line, (int)size, f) && strncmp(line, "time", 4) == 0;
    if (!ok) log_msg(c, fmi2Error, "logStatusError", "table.csv: the header must start with 'time'");
    for (char *p = line; ok && *p; p++) c->cols += *p == ',';
    double *row = ok ? malloc((c->cols + 1) * sizeof(double)) : NULL;
    ok = ok && row;
    while (ok && fgets(line, (int)size, f)) {
        lineno++;
        if (strchr(line, '\n') == NULL && !feof(f)) {
            log_msg(c, fmi2Error, "logStatusError", "table.csv line %zu: longer than %zu characters", lineno, size);
            ok = 0;
        } else if (line[strspn(line, " \t\r\n")] != 0) {
            ok = parse_row(c, line, lineno, row, c->cols + 1) && append_row(c, row, &cap);
        }
    }
    if (ok && c->rows == 0) {
        log_msg(c, fmi2Error, "logStatusError", "table.csv: no rows");
        ok = 0;
    }
    free(row);
    free(line);
    fclose(f);
    return ok;
}

static void free_inst(Inst *c) {
    if (!c) return;
    free(c->time); free(c->data); free(c->values); free(c->name); free(c);
}

/* ---- FMI 2.0 ------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)guid; (void)visible;
    if (!cb || !cb->logger) return NULL;
    Inst *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->cb = *cb;
    c->logging = logging;
    c->name = malloc(strlen(name ? name : "") + 1);
    if (!c->name) { free_inst(c); return NULL; }
    strcpy(c->name, name ? name : "");
    if (type != fmi2CoSimulation) {
        log_msg(c, fmi2Error, "logStatusError", "a table FMU supports Co-Simulation only");
        free_inst(c);
        return NULL;
    }
    char dir[MAX_PATH];
    if (!location || !resource_dir(location, dir, sizeof dir)) {
        log_msg(c, fmi2Error, "logStatusError", "no usable fmuResourceLocation");
        free_inst(c);
        return NULL;
    }
    if (!read_interpolation(c, dir) || !read_table(c, dir)
        || !(c->values = calloc(c->cols + 1, sizeof(double)))) {
        free_inst(c);
        return NULL;
    }
    update(c);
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
    (void)tolDefined; (void)tol; (void)stopDefined; (void)tstop;
    c->t = t0;
    update(c);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component cc) {
    Inst *c = (Inst *)cc;
    c->t = 0.0;
    update(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component cc, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *c = (Inst *)cc;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < 1 || vr[i] > c->cols) {
            log_msg(c, fmi2Error, "logStatusError", "unknown Real value reference %u (outputs 1..%zu)", vr[i], c->cols);
            return fmi2Error;
        }
        v[i] = c->values[vr[i] - 1];
    }
    return fmi2OK;
}

static fmi2Status refuse(fmi2Component cc, size_t n, const char *what) {
    if (n == 0) return fmi2OK;
    log_msg((Inst *)cc, fmi2Error, "logStatusError", "%s: a table FMU has only Real outputs", what);
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    (void)vr; (void)v; return refuse(c, n, "fmi2SetReal");
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    (void)vr; (void)v; return refuse(c, n, "fmi2GetInteger");
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v; return refuse(c, n, "fmi2GetBoolean");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v; return refuse(c, n, "fmi2GetString");
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v; return refuse(c, n, "fmi2SetInteger");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v; return refuse(c, n, "fmi2SetBoolean");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v; return refuse(c, n, "fmi2SetString");
}

static fmi2Status unsupported(fmi2Component c, const char *what) {
    log_msg((Inst *)c, fmi2Error, "logStatusError", "%s is not supported by a table FMU", what);
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return unsupported(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return unsupported(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return unsupported(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n; return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n; return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)s; (void)b; (void)n; return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vu[], size_t nu,
                                        const fmi2ValueReference vk[], size_t nk, const fmi2Real dvk[], fmi2Real dvu[]) {
    (void)vu; (void)nu; (void)vk; (void)nk; (void)dvk; (void)dvu;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    (void)vr; (void)order; (void)v; return refuse(c, n, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)vr; (void)order; (void)v;
    return n == 0 ? fmi2OK : unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component cc, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Inst *c = (Inst *)cc;
    (void)noSetPrior;
    if (!(h >= 0) || !isfinite(t + h)) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2DoStep: bad step (t = %.17g, h = %.17g)", t, h);
        return fmi2Error;
    }
    c->t = t + h;
    update(c);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)s; (void)v; return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component cc, const fmi2StatusKind s, fmi2Real *v) {
    if (s == fmi2LastSuccessfulTime) { *v = ((Inst *)cc)->t; return fmi2OK; }
    return unsupported(cc, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v; return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component cc, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s == fmi2Terminated) { *v = fmi2False; return fmi2OK; }
    return unsupported(cc, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v; return unsupported(c, "fmi2GetStringStatus");
}
