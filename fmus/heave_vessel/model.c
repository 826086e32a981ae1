/* heave_vessel FMU: the interface (parameter checks) around the vessel kernel
 * cosim/models/kernels/vessel.c - the same C source the native component
 * cosim.models.vessel.HeaveVessel calls, so the two forms are one model.
 * The kernel struct lives in the hidden states s[]. */
#include <math.h>
#include <stdio.h>
#include "cosim_model.h"
#include "vessel.h"

#define K ((cosim_vessel *)m->s)
/* the kernel struct must fit in the hidden states (n_states in fmu.json) */
typedef char kernel_fits_in_states[sizeof(cosim_vessel) <= sizeof(double) * N_STATES ? 1 : -1];

static void outputs(ModelData *m) {
    const double *o = K->out;
    V(x) = o[0]; V(v) = o[1]; V(T) = o[2]; V(f_spring) = o[3]; V(slack) = o[4];
}

int model_initialize(ModelData *m) {
    if (!(V(k1) > 0) || !(V(k_line) > 0) || !(V(max_substep) > 0)) {
        snprintf(m->msg, sizeof m->msg, "k1, k_line and max_substep must be > 0 "
                 "(got %g, %g, %g)", V(k1), V(k_line), V(max_substep));
        return 1;
    }
    if (V(m) < 0 || V(c_line) < 0) {
        snprintf(m->msg, sizeof m->msg, "m and c_line must be >= 0");
        return 1;
    }
    K->m = V(m); K->k1 = V(k1); K->y0 = V(y0); K->x0 = V(x0); K->g = V(g);
    K->k_line = V(k_line); K->c_line = V(c_line); K->max_substep = V(max_substep);
    cosim_vessel_init(K, V(z_osc), V(l_w), V(v_w));
    outputs(m);
    return 0;
}

int model_step(ModelData *m, double t, double dt) {
    (void)t;
    cosim_vessel_step(K, V(z_osc), V(l_w), V(v_w), dt);
    outputs(m);
    return 0;
}
