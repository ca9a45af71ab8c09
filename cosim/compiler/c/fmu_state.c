/*
 * FMU state: fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate and serialization.
 *
 * An FMU state is a copy of the instance's Values (time, all reals, input derivatives, the
 * integrator's step and the state-machine state). A serialized state is a header (magic,
 * version, GUID, size) followed by those bytes; it is valid for the same binary (same GUID and
 * same platform) only, and deserializing anything else is refused.
 */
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
    Values *copy = *s ? (Values *)*s : malloc(sizeof *copy);
    if (!copy) return fail(c, "fmi2GetFMUstate: out of memory");
    *copy = c->v;
    *s = copy;
    return fmi2OK;
}

fmi2Status state_set(Inst *c, fmi2FMUstate s) {
    const Values *v = (const Values *)s;
    if (v->type != c->v.type)
        return fail(c, "fmi2SetFMUstate: the FMU state belongs to a %s instance",
                    v->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    c->v = *v;
    return fmi2OK;
}

size_t state_size(void) { return sizeof(Header) + sizeof(Values); }

void state_serialize(fmi2FMUstate s, fmi2Byte *bytes) {
    Header h = header();
    memcpy(bytes, &h, sizeof h);
    memcpy(bytes + sizeof h, s, sizeof(Values));
}

fmi2Status state_deserialize(Inst *c, const fmi2Byte *bytes, size_t n, fmi2FMUstate *s) {
    Header want = header(), got;
    if (n != state_size()) return fail(c, "fmi2DeSerializeFMUstate: %zu bytes, expected %zu", n, state_size());
    memcpy(&got, bytes, sizeof got);
    if (got.magic != want.magic || got.version != want.version || got.size != want.size ||
        memcmp(got.guid, want.guid, sizeof got.guid) != 0)
        return fail(c, "fmi2DeSerializeFMUstate: the bytes are not a serialized state of this FMU (%s)", MODEL_GUID);
    Values *copy = malloc(sizeof *copy);
    if (!copy) return fail(c, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(copy, bytes + sizeof got, sizeof *copy);
    int known = ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED;
    if ((copy->type != fmi2ModelExchange && copy->type != fmi2CoSimulation) || !(copy->state & known) ||
        (copy->state & (copy->state - 1))) {
        int type = copy->type, state = copy->state;
        free(copy);
        return fail(c, "fmi2DeSerializeFMUstate: corrupt state (interface type %d, state %d)", type, state);
    }
    *s = copy;
    return fmi2OK;
}
