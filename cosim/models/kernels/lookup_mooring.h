/* lookup_mooring kernel: the hysteretic heave -> line-force table (MODELS.md section 6;
 * model, branches and signs: cosim/models/mooring.py).  Block: 0 heave [m, up],
 * 1 heave_rate [m/s], 2 offset [N] (tunable) (read) | 3 branch (+1 rising, -1 falling;
 * read and written) | 4 f_ref [N] (written). */
#ifndef COSIM_LOOKUP_MOORING_H
#define COSIM_LOOKUP_MOORING_H

typedef struct {
    double *h, *up, *down;    /* the table: heave [m, strictly increasing], forces [N] */
    long n;                   /* rows (>= 2) */
    double scale;             /* force multiplier */
} cosim_lookup_mooring;

/* initialization: the branch from the sign of heave_rate (>= 0: rising), then f_ref */
void cosim_lookup_mooring_init(void *ctx, double *v);
/* cstep.h: f_ref (and the branch) for the block's current heave and heave_rate */
void cosim_lookup_mooring_cstep(void *ctx, double *v, double t, double dt);

#endif
