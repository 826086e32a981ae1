/* The compiled-step contract (docs/design.md, "Compiled steps"): a component that can be
 * stepped from C gives a function of this type, its context (state and parameters) and
 * its value block (inputs, outputs and locals, one double per variable, slots named by
 * the component's CStep.index). */
#ifndef COSIM_CSTEP_H
#define COSIM_CSTEP_H

/* A compiled component's step over [t, t + dt] [s]: reads its inputs from its value block v
 * and writes its outputs (and locals) there; its state and parameters live in ctx. */
typedef void (*cosim_cstep_fn)(void *ctx, double *v, double t, double dt);

#endif
