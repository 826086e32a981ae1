/* FMI 3 functions that are the same in every hand-written test FMU (trivial lifecycle; no
 * state: each logs and returns fmi3Error); needs an Inst with env and log. */
const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) { return fmi3OK; }
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3EnterEventMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
#define UNSUPPORTED(c, fn) do { Inst *i_ = (Inst *)(c); \
    if (i_ && i_->log) i_->log(i_->env, fmi3Error, "logStatusError", fn " is not supported"); \
    return fmi3Error; } while (0)
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) { UNSUPPORTED(c, "fmi3GetFMUState"); }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) { UNSUPPORTED(c, "fmi3SetFMUState"); }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) { UNSUPPORTED(c, "fmi3FreeFMUState"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *n) { UNSUPPORTED(c, "fmi3SerializedFMUStateSize"); }
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t n) { UNSUPPORTED(c, "fmi3SerializeFMUState"); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t n, fmi3FMUState *s) { UNSUPPORTED(c, "fmi3DeserializeFMUState"); }
