/* force_ring kernel (see force_ring.h). */
#include <math.h>
#include "cstep.h"
#include "force_ring.h"

/* amplifier output [V] of force f [N], through the ADC: quantization * round(u / q),
 * rounded half to even (as Python's round) and never -0 (Python's round gives an int) */
static double voltage(const cosim_force_ring *k, double f) {
    double u = (f - k->intercept) / k->slope, lsb = k->quantization;
    if (lsb > 0.0) {
        double r = nearbyint(u / lsb);
        if (r == 0.0) r = 0.0;
        u = lsb * r;
    }
    return u;
}

void cosim_force_ring_init(void *ctx, double *v) {
    cosim_force_ring *k = ctx;
    double u = voltage(k, v[0] + v[1]);
    k->u0 = u;
    v[2] = u;
    v[3] = k->slope * u + k->intercept;
}

void cosim_force_ring_cstep(void *ctx, double *v, double t, double dt) {
    cosim_force_ring *k = ctx;
    double f = v[0] + v[1], u;
    if (k->noise_std > 0.0)
        f += k->noise_pos < k->noise_n ? k->noise_std * k->noise[k->noise_pos++] : NAN;
    u = voltage(k, f);
    if (k->delay_n > 0) {
        double *slot = k->delay + k->delay_head, out = *slot;
        *slot = u;
        if (++k->delay_head == k->delay_n) k->delay_head = 0;
        u = out;
    }
    v[2] = u;
    v[3] = k->slope * u + k->intercept;
}
