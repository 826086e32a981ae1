/* FMI 3.0 co-simulation shell of ticker.h (hand-written test FMU).
 * vr: 0 time, 1 k, 2 period, 3 fail_time, 4 u, 5 y, 6 x, 7 n (Int32), 8 flag, 9 label. */
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"
#include "ticker.h"

typedef struct { Ticker s; fmi3InstanceEnvironment env; fmi3LogMessageCallback log; double time; } Inst;
#include "fmi3_common.inc"   /* also defines UNSUPPORTED for fmi3_stubs.inc */

#define HAVE_fmi3GetString
#define HAVE_fmi3SetString
#include "fmi3_stubs.inc"


fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
        fmi3Boolean vis, fmi3Boolean logOn, fmi3Boolean eventMode, fmi3Boolean early,
        const fmi3ValueReference req[], size_t nreq, fmi3InstanceEnvironment env,
        fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback iu) {
    Inst *c;
    if (strcmp(token, "{8c4e810f-3df3-4a00-8276-176fa3c9f003}")) return NULL;
    c = calloc(1, sizeof(Inst));
    c->env = env; c->log = log;
    ticker_reset(&c->s);
    return c;
}
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean a, fmi3Float64 b, fmi3Float64 start,
                                       fmi3Boolean d, fmi3Float64 e) { ((Inst *)c)->time = start; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { ticker_reset(&((Inst *)c)->s); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) switch (vr[i]) {
        case 0: v[i] = c->time; break;  case 1: v[i] = c->s.k; break;
        case 2: v[i] = c->s.period; break; case 3: v[i] = c->s.fail_time; break;
        case 4: v[i] = c->s.u; break; case 5: v[i] = ticker_y(&c->s); break;
        case 6: v[i] = c->s.x; break;
        default: c->log(c->env, fmi3Error, "logStatusError", "bad Float64 vr"); return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) switch (vr[i]) {
        case 1: c->s.k = v[i]; break; case 2: c->s.period = v[i]; break;
        case 3: c->s.fail_time = v[i]; break; case 4: c->s.u = v[i]; break;
        default: c->log(c->env, fmi3Error, "logStatusError", "Float64 vr cannot be set"); return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3GetInt32(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 7) return fmi3Error; v[i] = c->s.n; }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) { return n ? fmi3Error : fmi3OK; }
fmi3Status fmi3GetBoolean(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3Boolean v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 8) return fmi3Error; v[i] = c->s.n % 2 == 1; }
    return fmi3OK;
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Boolean v[], size_t nv) { return n ? fmi3Error : fmi3OK; }
fmi3Status fmi3GetString(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3String v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 9) return fmi3Error; v[i] = c->s.label; }
    return fmi3OK;
}
fmi3Status fmi3SetString(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, const fmi3String v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 9) return fmi3Error; snprintf(c->s.label, sizeof c->s.label, "%s", v[i]); }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c_, fmi3Float64 t, fmi3Float64 h, fmi3Boolean nsp, fmi3Boolean *ev,
                      fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last) {
    Inst *c = c_;
    char msg[200];
    *ev = fmi3False; *term = fmi3False; *early = fmi3False;
    if (ticker_step(&c->s, t, h)) {
        snprintf(msg, sizeof msg, "simulated failure: step to t = %g s is past fail_time = %g s", t + h, c->s.fail_time);
        c->log(c->env, fmi3Error, "logStatusError", msg);
        *last = t;
        return fmi3Error;
    }
    c->time = t + h;
    *last = c->time;
    return fmi3OK;
}
