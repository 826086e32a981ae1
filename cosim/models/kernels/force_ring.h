/* force_ring kernel: load cell, amplifier, ADC and pure delay (MODELS.md section 7; chain
 * and signs: cosim/models/sensor.py).  Block: 0 f [N], 1 bias [N] (tunable) (read) |
 * 2 u_meas [V], 3 f_meas [N] (written).  The white noise is drawn in Python (numpy, for
 * the seeded stream) into ``noise``; each step consumes one sample while noise_std > 0. */
#ifndef COSIM_FORCE_RING_H
#define COSIM_FORCE_RING_H

typedef struct {
    double slope, intercept;  /* calibration f = slope U + intercept [N/V], [N] */
    double noise_std;         /* [N] */
    double quantization;      /* ADC step [V] (0: none) */
    double u0;                /* the noiseless initial voltage, which fills the delay line */
    double *noise;            /* standard normal samples, the next at noise_pos */
    long noise_n, noise_pos;
    double *delay;            /* the delay line of delay_n samples [V], the oldest at head */
    long delay_n, delay_head;
} cosim_force_ring;

/* initialization: the noiseless outputs for the block's f and bias (and u0) */
void cosim_force_ring_init(void *ctx, double *v);
/* cstep.h: one sample (noise, ADC, delay); a missing noise sample gives NaN outputs */
void cosim_force_ring_cstep(void *ctx, double *v, double t, double dt);

#endif
