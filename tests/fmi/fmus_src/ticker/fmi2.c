/* FMI 2.0 co-simulation shell of ticker.h (hand-written test FMU).
 * Value references overlap between types on purpose (FMI 2 allows it). */
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
#include "ticker.h"

typedef struct { Ticker s; fmi2CallbackFunctions cb; char name[64]; fmi2Real time; } Inst;

#define LOG(c, st, ...) (c)->cb.logger((c)->cb.componentEnvironment, (c)->name, st, "logStatusError", __VA_ARGS__)


fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    Inst *c;
    if (strcmp(guid, "{8c4e810f-3df3-4a00-8276-176fa3c9f000}")) return NULL;
    c = calloc(1, sizeof(Inst));
    c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name);
    ticker_reset(&c->s);
    if (log) LOG(c, fmi2OK, "instantiated %s", name);
    return c;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real start, fmi2Boolean d, fmi2Real e) {
    ((Inst *)c)->time = start; return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { ticker_reset(&((Inst *)c)->s); return fmi2OK; }

static double *real_ref(Inst *c, fmi2ValueReference vr) {
    switch (vr) {
        case 0: return &c->s.k; case 1: return &c->s.period; case 2: return &c->s.fail_time;
        case 3: return &c->s.u; case 5: return &c->s.x; default: return NULL;
    }
}
fmi2Status fmi2GetReal(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 4) { v[i] = ticker_y(&c->s); continue; }
        if (!real_ref(c, vr[i])) { LOG(c, fmi2Error, "bad Real vr %u", vr[i]); return fmi2Error; }
        v[i] = *real_ref(c, vr[i]);
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] > 3) { LOG(c, fmi2Error, "Real vr %u cannot be set", vr[i]); return fmi2Error; }
        *real_ref(c, vr[i]) = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = c->s.n; }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = c->s.n % 2 == 1; }
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = c->s.label; }
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; snprintf(c->s.label, sizeof c->s.label, "%s", v[i]); }
    return fmi2OK;
}
#include "fmi2_common.inc"
fmi2Status fmi2DoStep(fmi2Component c_, fmi2Real t, fmi2Real h, fmi2Boolean nsp) {
    Inst *c = c_;
    if (ticker_step(&c->s, t, h)) {
        LOG(c, fmi2Error, "simulated failure: step to t = %g s is past fail_time = %g s", t + h, c->s.fail_time);
        return fmi2Error;
    }
    c->time = t + h;
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { return fmi2Discard; }
