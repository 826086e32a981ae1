/* wave_sine kernel (sine mode): the oscillator z = bias + amplitude sin(2 pi t / period
 * + phase) [m, down from the roof] and its heave (up positive); model and signs:
 * cosim/models/wave.py.  Block: 0 amplitude [m], 1 bias [m] (tunable, read) |
 * 2 z [m], 3 dz [m/s], 4 heave [m], 5 heave_rate [m/s] (written). */
#ifndef COSIM_WAVE_SINE_H
#define COSIM_WAVE_SINE_H

typedef struct {
    double period, phase;     /* [s], [rad] */
} cosim_wave_sine;

/* the outputs at time t [s] */
void cosim_wave_sine_eval(void *ctx, double *v, double t);
/* cstep.h: the outputs at t + dt */
void cosim_wave_sine_cstep(void *ctx, double *v, double t, double dt);

#endif
