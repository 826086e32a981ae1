/* Generic FMI 2.0 co-simulation wrapper around a cosim C model (cosim_model.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "cosim_model.h"

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } Mode;

typedef struct {
    ModelData m;
    Mode mode;
    int dirty;       /* inputs/parameters changed in initialization mode */
    int logging;
    char *name;
    fmi2CallbackFunctions cb;
} Instance;

static void logmsg(Instance *c, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!c || !c->cb.logger) return;
    if (status == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", buf);
}

#define FAIL(c, ...) do { logmsg(c, fmi2Error, "logStatusError", __VA_ARGS__); \
                          return fmi2Error; } while (0)

static fmi2Status check_vr(Instance *c, const fmi2ValueReference vr[], size_t nvr, char type,
                           int setting, const char *fn) {
    size_t i;
    if (!c) return fmi2Error;
    if (nvr > 0 && !vr) FAIL(c, "%s: vr is NULL", fn);
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARS) FAIL(c, "%s: unknown value reference %u", fn, vr[i]);
        if (VAR_TYPE[vr[i]] != type)
            FAIL(c, "%s: variable '%s' (vr %u) has another type", fn, VAR_NAME[vr[i]], vr[i]);
        if (setting && !VAR_SETTABLE[vr[i]])
            FAIL(c, "%s: variable '%s' (vr %u) cannot be set", fn, VAR_NAME[vr[i]], vr[i]);
    }
    return fmi2OK;
}

static fmi2Status refresh(Instance *c) {
    if (c->mode == ST_INIT && c->dirty) {
        c->dirty = 0;
        if (model_initialize(&c->m)) {
            c->mode = ST_ERROR;
            FAIL(c, "initialization: %s", c->m.msg);
        }
    }
    return fmi2OK;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)n; (void)cat;
    if (!c) return fmi2Error;
    ((Instance *)c)->logging = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *c;
    (void)resources; (void)visible;
    if (!cb || !cb->logger) return NULL;
    if (type != fmi2CoSimulation) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "%s", "only co-simulation is supported");
        return NULL;
    }
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "wrong GUID %s, expected %s", guid ? guid : "(null)", MODEL_GUID);
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->name = (char *)malloc(strlen(name ? name : "") + 1);
    strcpy(c->name, name ? name : "");
    c->cb = *cb;
    c->logging = loggingOn;
    model_defaults(&c->m);
    c->mode = ST_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *x = (Instance *)c;
    if (!x) return;
    free(x->name);
    free(x);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    if (!c) return fmi2Error;
    ((Instance *)c)->m.time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *x = (Instance *)c;
    if (!x) return fmi2Error;
    if (x->mode != ST_INSTANTIATED) FAIL(x, "fmi2EnterInitializationMode: wrong state");
    x->mode = ST_INIT;
    x->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *x = (Instance *)c;
    if (!x) return fmi2Error;
    if (x->mode != ST_INIT) FAIL(x, "fmi2ExitInitializationMode: wrong state");
    if (model_initialize(&x->m)) {
        x->mode = ST_ERROR;
        FAIL(x, "initialization: %s", x->m.msg);
    }
    x->dirty = 0;
    x->mode = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    if (!c) return fmi2Error;
    ((Instance *)c)->mode = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *x = (Instance *)c;
    if (!x) return fmi2Error;
    model_defaults(&x->m);
    x->mode = ST_INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'R', 0, "fmi2GetReal") || refresh(x)) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = x->m.v[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'I', 0, "fmi2GetInteger") || refresh(x)) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = (fmi2Integer)x->m.v[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'B', 0, "fmi2GetBoolean") || refresh(x)) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = x->m.v[vr[i]] != 0.0;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'S', 0, "fmi2GetString")) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = x->m.str[STRING_SLOT[vr[i]]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'R', 1, "fmi2SetReal")) return fmi2Error;
    for (i = 0; i < nvr; i++) x->m.v[vr[i]] = value[i];
    x->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'I', 1, "fmi2SetInteger")) return fmi2Error;
    for (i = 0; i < nvr; i++) x->m.v[vr[i]] = value[i];
    x->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'B', 1, "fmi2SetBoolean")) return fmi2Error;
    for (i = 0; i < nvr; i++) x->m.v[vr[i]] = value[i] ? 1.0 : 0.0;
    x->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    Instance *x = (Instance *)c;
    size_t i;
    if (check_vr(x, vr, nvr, 'S', 1, "fmi2SetString")) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (!value[i] || strlen(value[i]) >= STRING_SIZE)
            FAIL(x, "fmi2SetString: '%s' needs a string shorter than %d", VAR_NAME[vr[i]], STRING_SIZE);
        strcpy(x->m.str[STRING_SLOT[vr[i]]], value[i]);
    }
    x->dirty = 1;
    return fmi2OK;
}

/* FMU state: a heap copy of ModelData */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *x = (Instance *)c;
    if (!x || !state) return fmi2Error;
    if (!*state) *state = malloc(sizeof(ModelData));
    if (!*state) FAIL(x, "fmi2GetFMUstate: out of memory");
    memcpy(*state, &x->m, sizeof(ModelData));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Instance *x = (Instance *)c;
    if (!x || !state) return fmi2Error;
    memcpy(&x->m, state, sizeof(ModelData));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    if (state && *state) { free(*state); *state = NULL; }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)c; (void)state;
    *size = sizeof(ModelData);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    Instance *x = (Instance *)c;
    if (size < sizeof(ModelData)) FAIL(x, "fmi2SerializeFMUstate: buffer too small");
    memcpy(bytes, state, sizeof(ModelData));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    Instance *x = (Instance *)c;
    if (size != sizeof(ModelData)) FAIL(x, "fmi2DeSerializeFMUstate: wrong size");
    if (!*state) *state = malloc(sizeof(ModelData));
    memcpy(*state, bytes, sizeof(ModelData));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dz[], fmi2Real du[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dz; (void)du;
    FAIL((Instance *)c, "fmi2GetDirectionalDerivative is not supported");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    FAIL((Instance *)c, "fmi2SetRealInputDerivatives is not supported");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    FAIL((Instance *)c, "fmi2GetRealOutputDerivatives is not supported");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Instance *x = (Instance *)c;
    (void)noSetPrior;
    if (!x) return fmi2Error;
    if (x->mode != ST_STEP) FAIL(x, "fmi2DoStep: not in step mode");
    if (h <= 0.0) FAIL(x, "fmi2DoStep: step size %g <= 0", h);
    if (model_step(&x->m, t, h)) {
        x->mode = ST_ERROR;
        FAIL(x, "t = %.9g s: %s", t, x->m.msg);
    }
    x->m.time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (!c) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *value = ((Instance *)c)->m.time; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
