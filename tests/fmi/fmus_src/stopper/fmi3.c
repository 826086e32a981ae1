/* FMI 3.0 co-simulation shell of stopper.h (hand-written test FMU).
 * vr: 0 time, 1 stop_at, 2 u (alias u_alias), 3 x (alias x_alias), 4 y (alias y_alias),
 *     5 n (Int32), 6 offset (Int8), 7 n_buf (UInt64, structural), 8 buf_len. */
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"
#include "stopper.h"

typedef struct { Stopper s; fmi3InstanceEnvironment env; fmi3LogMessageCallback log; } Inst;
#include "fmi3_common.inc"   /* also defines UNSUPPORTED for fmi3_stubs.inc */

#define HAVE_fmi3GetInt8
#define HAVE_fmi3SetInt8
#define HAVE_fmi3GetUInt64
#define HAVE_fmi3SetUInt64
#define HAVE_fmi3EnterConfigurationMode
#define HAVE_fmi3ExitConfigurationMode
#include "fmi3_stubs.inc"


fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
        fmi3Boolean vis, fmi3Boolean logOn, fmi3Boolean eventMode, fmi3Boolean early,
        const fmi3ValueReference req[], size_t nreq, fmi3InstanceEnvironment env,
        fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback iu) {
    Inst *c;
    if (strcmp(token, "{5d0b6f51-7c0e-4d38-9a4f-0c1d2e3f4a53}")) {
        if (log) log(env, fmi3Error, "logStatusError", "wrong instantiation token");
        return NULL;
    }
    c = calloc(1, sizeof(Inst));
    c->env = env; c->log = log;
    stopper_reset(&c->s);
    return c;
}
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean a, fmi3Float64 b, fmi3Float64 start,
                                       fmi3Boolean d, fmi3Float64 e) { ((Inst *)c)->s.time = start; return fmi3OK; }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { ((Inst *)c)->s.config = 1; return fmi3OK; }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { ((Inst *)c)->s.config = 0; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { stopper_reset(&((Inst *)c)->s); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) switch (vr[i]) {
        case 0: v[i] = c->s.time; break;   case 1: v[i] = c->s.stop_at; break;
        case 2: v[i] = c->s.u; break;      case 3: v[i] = c->s.x; break;
        case 4: v[i] = 2 * c->s.u; break;  case 8: v[i] = (double)c->s.n_buf; break;
        default: c->log(c->env, fmi3Error, "logStatusError", "bad Float64 vr"); return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) switch (vr[i]) {
        case 1: c->s.stop_at = v[i]; break; case 2: c->s.u = v[i]; break;
        default: c->log(c->env, fmi3Error, "logStatusError", "Float64 vr cannot be set"); return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3GetInt32(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 5) return fmi3Error; v[i] = c->s.steps + c->s.offset; }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) { return n ? fmi3Error : fmi3OK; }
fmi3Status fmi3GetInt8(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3Int8 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 6) return fmi3Error; v[i] = (fmi3Int8)c->s.offset; }
    return fmi3OK;
}
fmi3Status fmi3SetInt8(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, const fmi3Int8 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 6) return fmi3Error; c->s.offset = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3GetUInt64(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, fmi3UInt64 v[], size_t nv) {
    Inst *c = c_; size_t i;
    for (i = 0; i < n; i++) { if (vr[i] != 7) return fmi3Error; v[i] = c->s.n_buf; }
    return fmi3OK;
}
fmi3Status fmi3SetUInt64(fmi3Instance c_, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 v[], size_t nv) {
    Inst *c = c_; size_t i;
    if (n && !c->s.config) {
        c->log(c->env, fmi3Error, "logStatusError", "n_buf can only be set in configuration mode");
        return fmi3Error;
    }
    for (i = 0; i < n; i++) { if (vr[i] != 7) return fmi3Error; c->s.n_buf = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Boolean v[], size_t nv) { return n ? fmi3Error : fmi3OK; }
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Boolean v[], size_t nv) { return n ? fmi3Error : fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance c_, fmi3Float64 t, fmi3Float64 h, fmi3Boolean nsp, fmi3Boolean *ev,
                      fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last) {
    Inst *c = c_;
    *ev = fmi3False; *early = fmi3False;
    c->s.x += c->s.u * h;
    c->s.steps += 1;
    c->s.time = t + h;
    *last = c->s.time;
    *term = c->s.time >= c->s.stop_at - 1e-12;
    return fmi3OK;
}
