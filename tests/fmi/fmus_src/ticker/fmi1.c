/* FMI 1.0 co-simulation shell of ticker.h (hand-written test FMU, self-contained:
 * FMI 1.0 functions carry the model identifier "ticker" as prefix). */
#include <stdio.h>
#include <stdlib.h>
#include "ticker.h"

typedef void *fmiComponent;
typedef unsigned int fmiValueReference;
typedef double fmiReal;
typedef int fmiInteger;
typedef char fmiBoolean;
typedef const char *fmiString;
typedef enum { fmiOK, fmiWarning, fmiDiscard, fmiError, fmiFatal, fmiPending } fmiStatus;
typedef int fmiStatusKind;
typedef struct {
    void (*logger)(fmiComponent, fmiString, fmiStatus, fmiString, fmiString, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmiComponent, fmiStatus);
} fmiCallbackFunctions;

#define F(name) ticker_##name
typedef struct { Ticker s; int initialized; } Inst;

const char *F(fmiGetTypesPlatform)(void) { return "standard32"; }
const char *F(fmiGetVersion)(void) { return "1.0"; }
fmiStatus F(fmiSetDebugLogging)(fmiComponent c, fmiBoolean on) { return fmiOK; }

fmiComponent F(fmiInstantiateSlave)(fmiString name, fmiString guid, fmiString location,
        fmiString mime, fmiReal timeout, fmiBoolean visible, fmiBoolean interactive,
        fmiCallbackFunctions functions, fmiBoolean loggingOn) {
    Inst *c;
    if (strcmp(guid, "{8c4e810f-3df3-4a00-8276-176fa3c9f001}")) return NULL;
    c = calloc(1, sizeof(Inst));
    ticker_reset(&c->s);
    return c;
}
fmiStatus F(fmiInitializeSlave)(fmiComponent c, fmiReal tStart, fmiBoolean stopDefined, fmiReal tStop) {
    ((Inst *)c)->initialized = 1; return fmiOK;
}
fmiStatus F(fmiTerminateSlave)(fmiComponent c) { return fmiOK; }
fmiStatus F(fmiResetSlave)(fmiComponent c) { ticker_reset(&((Inst *)c)->s); return fmiOK; }
void F(fmiFreeSlaveInstance)(fmiComponent c) { free(c); }

static double *real_ref(Inst *c, fmiValueReference vr) {
    switch (vr) {
        case 0: return &c->s.k; case 1: return &c->s.period; case 2: return &c->s.fail_time;
        case 3: return &c->s.u; case 5: return &c->s.x; default: return NULL;
    }
}
fmiStatus F(fmiGetReal)(fmiComponent c_, const fmiValueReference vr[], size_t n, fmiReal v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 4) { v[i] = ticker_y(&c->s); continue; }
        if (!real_ref(c, vr[i])) return fmiError;
        v[i] = *real_ref(c, vr[i]);
    }
    return fmiOK;
}
fmiStatus F(fmiSetReal)(fmiComponent c_, const fmiValueReference vr[], size_t n, const fmiReal v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] > 3) return fmiError;
        if (vr[i] < 3 && c->initialized) return fmiError;     /* parameters: before init */
        *real_ref(c, vr[i]) = v[i];
    }
    return fmiOK;
}
fmiStatus F(fmiGetInteger)(fmiComponent c_, const fmiValueReference vr[], size_t n, fmiInteger v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmiError; v[i] = c->s.n; }
    return fmiOK;
}
fmiStatus F(fmiSetInteger)(fmiComponent c, const fmiValueReference vr[], size_t n, const fmiInteger v[]) { return n ? fmiError : fmiOK; }
fmiStatus F(fmiGetBoolean)(fmiComponent c_, const fmiValueReference vr[], size_t n, fmiBoolean v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmiError; v[i] = c->s.n % 2 == 1; }
    return fmiOK;
}
fmiStatus F(fmiSetBoolean)(fmiComponent c, const fmiValueReference vr[], size_t n, const fmiBoolean v[]) { return n ? fmiError : fmiOK; }
fmiStatus F(fmiGetString)(fmiComponent c_, const fmiValueReference vr[], size_t n, fmiString v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmiError; v[i] = c->s.label; }
    return fmiOK;
}
fmiStatus F(fmiSetString)(fmiComponent c_, const fmiValueReference vr[], size_t n, const fmiString v[]) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 0) return fmiError; snprintf(c->s.label, sizeof c->s.label, "%s", v[i]); }
    return fmiOK;
}
fmiStatus F(fmiSetRealInputDerivatives)(fmiComponent c, const fmiValueReference vr[], size_t n, const fmiInteger o[], const fmiReal v[]) { return fmiError; }
fmiStatus F(fmiGetRealOutputDerivatives)(fmiComponent c, const fmiValueReference vr[], size_t n, const fmiInteger o[], fmiReal v[]) { return fmiError; }
fmiStatus F(fmiCancelStep)(fmiComponent c) { return fmiError; }
fmiStatus F(fmiDoStep)(fmiComponent c_, fmiReal t, fmiReal h, fmiBoolean newStep) {
    Inst *c = c_;
    if (!c->initialized) return fmiError;
    return ticker_step(&c->s, t, h) ? fmiError : fmiOK;
}
fmiStatus F(fmiGetStatus)(fmiComponent c, const fmiStatusKind s, fmiStatus *v) { return fmiDiscard; }
fmiStatus F(fmiGetRealStatus)(fmiComponent c, const fmiStatusKind s, fmiReal *v) { return fmiDiscard; }
fmiStatus F(fmiGetIntegerStatus)(fmiComponent c, const fmiStatusKind s, fmiInteger *v) { return fmiDiscard; }
fmiStatus F(fmiGetBooleanStatus)(fmiComponent c, const fmiStatusKind s, fmiBoolean *v) { return fmiDiscard; }
fmiStatus F(fmiGetStringStatus)(fmiComponent c, const fmiStatusKind s, fmiString *v) { return fmiDiscard; }
