/* The compiled-step contract (issue 11): a component whose step the fused executor
 * (cosim/master/fused.c) can call directly. */
#ifndef COSIM_CSTEP_H
#define COSIM_CSTEP_H

/* A compiled component's step over [t, t + dt] [s]: reads its inputs from its value block v
 * and writes its outputs (and locals) there; its state and parameters live in ctx. */
typedef void (*cosim_cstep_fn)(void *ctx, double *v, double t, double dt);

#endif
