/*
 * FMU state: fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate and serialization.
 *
 * An FMU state is a copy of the instance's Values (time, all reals, input derivatives, the
 * integrator's step and the state-machine state). A serialized state is a header (magic,
 * version, GUID, size) followed by those bytes; it is valid for the same binary (same GUID and
 * same platform) only, and deserializing anything else is refused.
 *
 * Each state in memory starts with a check word, its own address XOR a key made from this FMU's
 * GUID: a pointer that is not a state of this FMU (another FMU's state, whose Values may differ
 * in size, or foreign memory) is refused with fmi2Error instead of being used or freed. It also
 * catches an importer that hands fmi2FreeFMUstate the state itself where the standard wants its
 * address (fmusim v0.0.39 does): the first word behind the pointer is then the state's own check
 * word, read from memory the importer owns either way.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wrapper.h"

#define STATE_MAGIC 0x464d5553u /* "FMUS" */
#define STATE_VERSION 1u

typedef struct {
    unsigned magic, version;
    char guid[64];
    size_t size;
} Header;

typedef struct {
    uintptr_t check; /* (uintptr_t)self ^ check_key() while the state is alive */
    Values v;
} Saved;

/* FNV-1a of this FMU's GUID: states of two different FMUs in one process never pass for each other */
static uintptr_t check_key(void) {
    unsigned long long h = 1469598103934665603ull;
    for (const char *g = MODEL_GUID; *g; g++) h = (h ^ (unsigned char)*g) * 1099511628211ull;
    return (uintptr_t)(h ^ 0x5a17e5a17e5a17e5ull);
}

static Saved *new_state(void) {
    Saved *s = malloc(sizeof *s);
    if (s) s->check = (uintptr_t)s ^ check_key();
    return s;
}

static int is_state(const void *p) { return p && ((const Saved *)p)->check == ((uintptr_t)p ^ check_key()); }

static Header header(void) {
    Header h;
    memset(&h, 0, sizeof h);
    h.magic = STATE_MAGIC;
    h.version = STATE_VERSION;
    strncpy(h.guid, MODEL_GUID, sizeof h.guid - 1);
    h.size = sizeof(Values);
    return h;
}

fmi2Status state_get(Inst *c, fmi2FMUstate *s) {
    if (*s && !is_state(*s)) return fail(c, "fmi2GetFMUstate: *FMUstate is neither NULL nor an FMU state of this FMU");
    Saved *copy = *s ? (Saved *)*s : new_state();
    if (!copy) return fail(c, "fmi2GetFMUstate: out of memory");
    copy->v = c->v;
    *s = copy;
    return fmi2OK;
}

fmi2Status state_set(Inst *c, fmi2FMUstate s) {
    if (!is_state(s)) return fail(c, "fmi2SetFMUstate: the pointer is not an FMU state of this FMU");
    const Values *v = &((const Saved *)s)->v;
    if (v->type != c->v.type)
        return fail(c, "fmi2SetFMUstate: the FMU state belongs to a %s instance",
                    v->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    c->v = *v;
    return fmi2OK;
}

fmi2Status state_free(Inst *c, fmi2FMUstate *s) {
    if (is_state(s))
        return fail(c, "fmi2FreeFMUstate: given an FMU state where its address (fmi2FMUstate *) belongs; "
                       "nothing freed");
    if (!*s) return fmi2OK; /* nothing to free */
    if (!is_state(*s)) return fail(c, "fmi2FreeFMUstate: *FMUstate is not an FMU state of this FMU; nothing freed");
    ((Saved *)*s)->check = 0;
    free(*s);
    *s = NULL;
    return fmi2OK;
}

int state_valid(fmi2FMUstate s) { return is_state(s); }

size_t state_size(void) { return sizeof(Header) + sizeof(Values); }

void state_serialize(fmi2FMUstate s, fmi2Byte *bytes) {
    Header h = header();
    memcpy(bytes, &h, sizeof h);
    memcpy(bytes + sizeof h, &((const Saved *)s)->v, sizeof(Values));
}

fmi2Status state_deserialize(Inst *c, const fmi2Byte *bytes, size_t n, fmi2FMUstate *s) {
    Header want = header(), got;
    if (n != state_size()) return fail(c, "fmi2DeSerializeFMUstate: %zu bytes, expected %zu", n, state_size());
    memcpy(&got, bytes, sizeof got);
    if (got.magic != want.magic || got.version != want.version || got.size != want.size ||
        memcmp(got.guid, want.guid, sizeof got.guid) != 0)
        return fail(c, "fmi2DeSerializeFMUstate: the bytes are not a serialized state of this FMU (%s)", MODEL_GUID);
    Values values;
    memcpy(&values, bytes + sizeof got, sizeof values);
    int known = ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED;
    if ((values.type != fmi2ModelExchange && values.type != fmi2CoSimulation) || !(values.state & known) ||
        (values.state & (values.state - 1)))
        return fail(c, "fmi2DeSerializeFMUstate: corrupt state (interface type %d, state %d)", values.type,
                    values.state);
    Saved *copy = new_state();
    if (!copy) return fail(c, "fmi2DeSerializeFMUstate: out of memory");
    copy->v = values;
    *s = copy;
    return fmi2OK;
}
