/* First-order lag, exact for inputs held over the step (zero-order hold). */
#include <math.h>
#include <stdio.h>
#include "cosim_model.h"

int model_initialize(ModelData *m) {
    if (!(V(T) > 0.0)) {
        snprintf(m->msg, sizeof m->msg, "T = %g s must be > 0", V(T));
        return 1;
    }
    return 0;
}

int model_step(ModelData *m, double t, double h) {
    (void)t;
    V(y) += (V(k) * V(u) - V(y)) * (1.0 - exp(-h / V(T)));
    return 0;
}
