/* Compiled steps of motor_winch, heave_vessel and force_observer (see components.h). */
#include <string.h>
#include "cstep.h"
#include "components.h"
#include "drive.h"
#include "vessel.h"

void cosim_winch_cstep(void *ctx, double *v, double t, double dt) {
    cosim_winch *k = ctx;
    cosim_winch_step(k, v[0], v[1], dt);
    memcpy(v + 2, k->out, sizeof k->out);
}

void cosim_vessel_cstep(void *ctx, double *v, double t, double dt) {
    cosim_vessel *k = ctx;
    cosim_vessel_step(k, v[0], v[1], v[2], dt);
    memcpy(v + 3, k->out, sizeof k->out);
}

void cosim_observer_cstep(void *ctx, double *v, double t, double dt) {
    cosim_observer *k = ctx;
    cosim_observer_step(k, v[0], v[1], v[2], dt);
    memcpy(v + 3, k->out, sizeof k->out);
}
