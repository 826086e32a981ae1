/* wave_sine kernel (see wave_sine.h). */
#include <math.h>
#include "cstep.h"
#include "wave_sine.h"

#define COSIM_PI 3.14159265358979323846   /* the double nearest pi (Python's math.pi) */

void cosim_wave_sine_eval(void *ctx, double *v, double t) {
    const cosim_wave_sine *k = ctx;
    double amplitude = v[0], bias = v[1];
    double w = 2.0 * COSIM_PI / k->period, arg = w * t + k->phase;
    double z = bias + amplitude * sin(arg), dz = amplitude * w * cos(arg);
    v[2] = z;
    v[3] = dz;
    v[4] = bias - z;
    v[5] = -dz;
}

void cosim_wave_sine_cstep(void *ctx, double *v, double t, double dt) {
    cosim_wave_sine_eval(ctx, v, t + dt);
}
