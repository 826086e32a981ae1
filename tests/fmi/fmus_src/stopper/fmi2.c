/* FMI 2.0 co-simulation shell of stopper.h (hand-written test FMU).
 * Real vr: 0 stop_at, 1 u, 2 x, 3 y; Integer vr: 0 offset (min -5, max 100), 1 n. */
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
#include "stopper.h"

typedef struct { Stopper s; fmi2CallbackFunctions cb; char name[64]; } Inst;


fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    Inst *c;
    if (strcmp(guid, "{5d0b6f51-7c0e-4d38-9a4f-0c1d2e3f4a52}")) return NULL;
    c = calloc(1, sizeof(Inst));
    c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name);
    stopper_reset(&c->s);
    return c;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real start, fmi2Boolean d, fmi2Real e) {
    ((Inst *)c)->s.time = start; return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { stopper_reset(&((Inst *)c)->s); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) switch (vr[i]) {
        case 0: v[i] = c->s.stop_at; break; case 1: v[i] = c->s.u; break;
        case 2: v[i] = c->s.x; break;       case 3: v[i] = 2 * c->s.u; break;
        default: return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) switch (vr[i]) {
        case 0: c->s.stop_at = v[i]; break; case 1: c->s.u = v[i]; break;
        default: return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) switch (vr[i]) {
        case 0: v[i] = c->s.offset; break; case 1: v[i] = c->s.steps + c->s.offset; break;
        default: return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; c->s.offset = v[i]; }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
#include "fmi2_common.inc"
fmi2Status fmi2DoStep(fmi2Component c_, fmi2Real t, fmi2Real h, fmi2Boolean nsp) {
    Inst *c = c_;
    if (c->s.terminated) return fmi2Error;
    if (t + h > c->s.stop_at + 1e-12) {      /* reach stop_at only, then ask to end */
        double h2 = c->s.stop_at > t ? c->s.stop_at - t : 0.0;
        c->s.x += c->s.u * h2;
        c->s.steps += 1;
        c->s.time = t + h2;
        c->s.terminated = 1;
        return fmi2Discard;
    }
    c->s.x += c->s.u * h;
    c->s.steps += 1;
    c->s.time = t + h;
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c_, const fmi2StatusKind s, fmi2Real *v) {
    Inst *c = c_;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = c->s.time; return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c_, const fmi2StatusKind s, fmi2Boolean *v) {
    Inst *c = c_;
    if (s != fmi2Terminated) return fmi2Discard;
    *v = c->s.terminated; return fmi2OK;
}
