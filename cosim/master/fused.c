/* The fused executor: see fused.h and cosim/master/fused.py (the semantics). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <time.h>
#include "cstep.h"
#include "fused.h"

static inline void gather(const cosim_fused_plan *p, const cosim_fused_comp *c)
{
    for (int32_t k = c->in0; k < c->in1; k++) {
        const cosim_fused_conn *e = &p->conns[k];
        *e->dst = e->scaled ? *e->src * e->g + e->o : *e->src;
    }
}

/* Whether any limit not yet tripped is broken; a clean step moves every prev on. */
static inline int limits_broken(cosim_fused_plan *p)
{
    int bad = 0;
    for (int32_t k = 0; k < p->n_lim; k++) {
        const cosim_fused_limit *l = &p->lims[k];
        double v = *l->v;
        if (l->off)
            continue;
        if (!(l->lo <= v && v <= l->hi && v - v == 0.0))
            bad = 1;
        else if (l->rated && fabs(v - l->prev) / l->dt > l->max_rate)
            bad = 1;
    }
    if (bad)
        return 1;
    for (int32_t k = 0; k < p->n_lim; k++)
        if (p->lims[k].rated)
            p->lims[k].prev = *p->lims[k].v;
    return 0;
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

/* One component's step, timed into p->prof when profiling. */
static inline void step(const cosim_fused_plan *p, int32_t i, double t)
{
    cosim_fused_comp *c = &p->comps[i];
    if (p->prof) {
        double t0 = now_ns();
        ((cosim_cstep_fn)c->fn)(c->ctx, c->v, t, c->dt);
        p->prof[i] += now_ns() - t0;
    } else {
        ((cosim_cstep_fn)c->fn)(c->ctx, c->v, t, c->dt);
    }
}

int64_t cosim_fused_run(cosim_fused_plan *p, int64_t n0, int64_t n1, double *rows,
                        int32_t *flagged)
{
    *flagged = 0;
    for (int64_t n = n0; n < n1; n++) {
        int64_t t_ns = p->start_ns + n * p->base_ns;
        double t = (double)t_ns / 1e9;       /* as Python's t_ns / 1e9 (|t_ns| < 2^53) */
        if (p->jacobi) {
            for (int32_t i = 0; i < p->n_comps; i++)
                gather(p, &p->comps[i]);
            for (int32_t i = 0; i < p->n_comps; i++)
                step(p, i, t);
        } else {
            for (int32_t i = 0; i < p->n_comps; i++) {
                gather(p, &p->comps[i]);
                step(p, i, t);
            }
        }
        double *row = rows + (n - n0) * p->n_rec;
        for (int32_t r = 0; r < p->n_rec; r++)
            row[r] = *p->rec[r];
        if (p->n_lim && limits_broken(p)) {
            *flagged = 1;
            return n - n0 + 1;
        }
    }
    return n1 - n0;
}
