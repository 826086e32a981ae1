/* The fused executor (cosim/master/fused.py): macro steps n0 .. n1 of a plan of compiled
 * components (cosim/models/kernels/cstep.h) in one call.  Plain data, set up by Python. */
#ifndef COSIM_FUSED_H
#define COSIM_FUSED_H
#include <stdint.h>

/* One component in plan order: its step (a cosim_cstep_fn), state and value block,
 * its step dt [s], and its input connections conns[in0 .. in1). */
typedef struct {
    void *fn;
    void *ctx;
    double *v;
    double dt;
    int32_t in0, in1;
} cosim_fused_comp;

/* One input connection: *dst = *src, or *src * g + o when scaled (its destination group
 * has a gain or offset other than 1 and 0: the same expression as the Python stepper). */
typedef struct {
    const double *src;
    double *dst;
    double g, o;
    int32_t scaled;
} cosim_fused_conn;

/* One safety limit (cosim.safety.Limit) on a slot: broken when the value is not finite,
 * outside [lo, hi], or (rated) |v - prev| / dt > max_rate.  off: tripped already (never
 * flagged again; prev still follows). */
typedef struct {
    const double *v;
    double lo, hi, max_rate, dt, prev;
    int32_t rated, off;
} cosim_fused_limit;

typedef struct {
    int32_t n_comps, jacobi, n_rec, n_lim;
    cosim_fused_comp *comps;
    cosim_fused_conn *conns;
    const double **rec;          /* recorded slots, a row per step */
    cosim_fused_limit *lims;
    int64_t start_ns, base_ns;   /* macro step n runs from start_ns + n base_ns */
    double *prof;                /* NULL, or per component: wall ns spent in its steps (+=) */
} cosim_fused_plan;

/* Runs macro steps n0 .. n1 - 1, writing after each the recorded slots into rows
 * (n_rec values per step).  Returns the number of steps done: n1 - n0, or fewer when a
 * limit would be judged broken after the last of them (then *flagged = 1 and no limit's
 * prev took that step's value). */
int64_t cosim_fused_run(cosim_fused_plan *p, int64_t n0, int64_t n1, double *rows,
                        int32_t *flagged);

#endif
