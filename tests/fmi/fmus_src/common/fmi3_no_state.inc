/* FMI 3 state functions the hand-written test FMUs do not support; needs Inst with env, log. */
#define UNSUPPORTED(c, fn) do { Inst *i_ = (Inst *)(c); \
    if (i_ && i_->log) i_->log(i_->env, fmi3Error, "logStatusError", fn " is not supported"); \
    return fmi3Error; } while (0)
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) { UNSUPPORTED(c, "fmi3GetFMUState"); }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) { UNSUPPORTED(c, "fmi3SetFMUState"); }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) { UNSUPPORTED(c, "fmi3FreeFMUState"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *n) { UNSUPPORTED(c, "fmi3SerializedFMUStateSize"); }
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t n) { UNSUPPORTED(c, "fmi3SerializeFMUState"); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t n, fmi3FMUState *s) { UNSUPPORTED(c, "fmi3DeserializeFMUState"); }
