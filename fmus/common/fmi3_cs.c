/* Generic FMI 3.0 co-simulation wrapper around a cosim C model (cosim_model.h).
 * Real -> Float64, Integer -> Int32, Boolean -> Boolean; no event mode, no clocks. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "cosim_model.h"

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } Mode;

typedef struct {
    ModelData m;
    Mode mode;
    int dirty;
    int logging;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
} Instance;

static void logmsg(Instance *c, fmi3Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!c || !c->logger) return;
    if (status == fmi3OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->logger(c->env, status, category, buf);
}

#define FAIL(c, ...) do { logmsg((Instance *)(c), fmi3Error, "logStatusError", __VA_ARGS__); \
                          return fmi3Error; } while (0)
#define UNSUPPORTED(c, fn) FAIL(c, "%s is not supported", fn)

#define HAVE_fmi3GetString
#define HAVE_fmi3SetString
#include "fmi3_stubs.inc"

static fmi3Status check_vr(Instance *c, const fmi3ValueReference vr[], size_t nvr, char type,
                           int setting, const char *fn) {
    size_t i;
    if (!c) return fmi3Error;
    if (nvr > 0 && !vr) FAIL(c, "%s: vr is NULL", fn);
    for (i = 0; i < nvr; i++) {
        if (vr[i] == N_VARS && type == 'R' && !setting) continue;   /* the independent 'time' */
        if (vr[i] >= N_VARS) FAIL(c, "%s: unknown value reference %u", fn, vr[i]);
        if (VAR_TYPE[vr[i]] != type)
            FAIL(c, "%s: variable '%s' (vr %u) has another type", fn, VAR_NAME[vr[i]], vr[i]);
        if (setting && !VAR_SETTABLE[vr[i]])
            FAIL(c, "%s: variable '%s' (vr %u) cannot be set", fn, VAR_NAME[vr[i]], vr[i]);
    }
    return fmi3OK;
}

static fmi3Status refresh(Instance *c) {
    if (c->mode == ST_INIT && c->dirty) {
        c->dirty = 0;
        if (model_initialize(&c->m)) {
            c->mode = ST_ERROR;
            FAIL(c, "initialization: %s", c->m.msg);
        }
    }
    return fmi3OK;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    (void)n; (void)cat;
    if (!c) return fmi3Error;
    ((Instance *)c)->logging = on;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
        fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
        fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[], size_t nRequired,
        fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
        fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *c;
    (void)name; (void)resources; (void)visible; (void)earlyReturnAllowed; (void)required;
    (void)nRequired; (void)intermediateUpdate;
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        if (logger) logger(env, fmi3Error, "logStatusError", "wrong instantiation token");
        return NULL;
    }
    if (eventModeUsed) {
        if (logger) logger(env, fmi3Error, "logStatusError", "event mode is not supported");
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->env = env;
    c->logger = logger;
    c->logging = loggingOn;
    model_defaults(&c->m);
    c->mode = ST_INSTANTIATED;
    return c;
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stopDef, fmi3Float64 stop) {
    Instance *x = (Instance *)c;
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    if (!x) return fmi3Error;
    if (x->mode != ST_INSTANTIATED) FAIL(x, "fmi3EnterInitializationMode: wrong state");
    x->m.time = start;
    x->mode = ST_INIT;
    x->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Instance *x = (Instance *)c;
    if (!x) return fmi3Error;
    if (x->mode != ST_INIT) FAIL(x, "fmi3ExitInitializationMode: wrong state");
    if (model_initialize(&x->m)) {
        x->mode = ST_ERROR;
        FAIL(x, "initialization: %s", x->m.msg);
    }
    x->dirty = 0;
    x->mode = ST_STEP;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) { UNSUPPORTED(c, "fmi3EnterEventMode"); }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { UNSUPPORTED(c, "fmi3EnterStepMode"); }

fmi3Status fmi3Terminate(fmi3Instance c) {
    if (!c) return fmi3Error;
    ((Instance *)c)->mode = ST_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    Instance *x = (Instance *)c;
    if (!x) return fmi3Error;
    model_defaults(&x->m);
    x->mode = ST_INSTANTIATED;
    return fmi3OK;
}

#define GETTER(fname, ctype, code, conv) \
fmi3Status fname(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, ctype values[], size_t nValues) { \
    Instance *x = (Instance *)c; size_t i; \
    if (check_vr(x, vr, nvr, code, 0, #fname) || refresh(x)) return fmi3Error; \
    if (nValues != nvr) FAIL(x, "%s: nValues != nValueReferences (no arrays)", #fname); \
    for (i = 0; i < nvr; i++) values[i] = conv(vr[i] == N_VARS ? x->m.time : x->m.v[vr[i]]); \
    return fmi3OK; }
#define SETTER(fname, ctype, code, conv) \
fmi3Status fname(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const ctype values[], size_t nValues) { \
    Instance *x = (Instance *)c; size_t i; \
    if (check_vr(x, vr, nvr, code, 1, #fname)) return fmi3Error; \
    if (nValues != nvr) FAIL(x, "%s: nValues != nValueReferences (no arrays)", #fname); \
    for (i = 0; i < nvr; i++) x->m.v[vr[i]] = conv(values[i]); \
    x->dirty = 1; return fmi3OK; }
#define AS_F64(v) (v)
#define AS_I32(v) ((fmi3Int32)(v))
#define AS_BOOL(v) ((v) != 0.0)
#define FROM_BOOL(v) ((v) ? 1.0 : 0.0)

GETTER(fmi3GetFloat64, fmi3Float64, 'R', AS_F64)
GETTER(fmi3GetInt32, fmi3Int32, 'I', AS_I32)
GETTER(fmi3GetBoolean, fmi3Boolean, 'B', AS_BOOL)
SETTER(fmi3SetFloat64, fmi3Float64, 'R', AS_F64)
SETTER(fmi3SetInt32, fmi3Int32, 'I', (double))
SETTER(fmi3SetBoolean, fmi3Boolean, 'B', FROM_BOOL)

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[], size_t nValues) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'S', 0, "fmi3GetString")) return fmi3Error;
    for (i = 0; i < nvr; i++) values[i] = x->m.str[STRING_SLOT[vr[i]]];
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[], size_t nValues) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'S', 1, "fmi3SetString")) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (!values[i] || strlen(values[i]) >= STRING_SIZE)
            FAIL(x, "fmi3SetString: '%s' needs a string shorter than %d", VAR_NAME[vr[i]], STRING_SIZE);
        strcpy(x->m.str[STRING_SLOT[vr[i]]], values[i]);
    }
    x->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    if (!c || !state) return fmi3Error;
    if (!*state) *state = malloc(sizeof(ModelData));
    if (!*state) FAIL(c, "fmi3GetFMUState: out of memory");
    memcpy(*state, &((Instance *)c)->m, sizeof(ModelData));
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    if (!c || !state) return fmi3Error;
    memcpy(&((Instance *)c)->m, state, sizeof(ModelData));
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    (void)c;
    if (state && *state) { free(*state); *state = NULL; }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) {
    (void)c; (void)state;
    *size = sizeof(ModelData);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[], size_t size) {
    if (size < sizeof(ModelData)) FAIL(c, "fmi3SerializeFMUState: buffer too small");
    memcpy(bytes, state, sizeof(ModelData));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size, fmi3FMUState *state) {
    if (size != sizeof(ModelData)) FAIL(c, "fmi3DeserializeFMUState: wrong size");
    if (!*state) *state = malloc(sizeof(ModelData));
    memcpy(*state, bytes, sizeof(ModelData));
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *x = (Instance *)c;
    (void)noSetPrior;
    if (!x) return fmi3Error;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    if (x->mode != ST_STEP) FAIL(x, "fmi3DoStep: not in step mode");
    if (h <= 0.0) FAIL(x, "fmi3DoStep: step size %g <= 0", h);
    if (model_step(&x->m, t, h)) {
        x->mode = ST_ERROR;
        *lastSuccessfulTime = t;
        FAIL(x, "t = %.9g s: %s", t, x->m.msg);
    }
    x->m.time = t + h;
    *lastSuccessfulTime = x->m.time;
    return fmi3OK;
}
