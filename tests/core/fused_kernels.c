/* Test-only compiled components for tests/core/test_fused.py (cstep.h contract).
 * Each step appends (id, t, first input) to a shared log, so the tests see the exact
 * order in which the components stepped, at which times, with which inputs. */
#include <math.h>
#include "cstep.h"

typedef struct {
    double *log;      /* 3 doubles per entry */
    int *n, cap, id;
    double k, amp, w; /* gain; sine amplitude and angular frequency [rad/s] */
} fz_ctx;

static void note(fz_ctx *c, double t, double u)
{
    if (*c->n < c->cap) {
        double *e = c->log + 3 * *c->n;
        e[0] = c->id, e[1] = t, e[2] = u;
    }
    (*c->n)++;
}

/* v[0] = y: amp sin(w (t + dt)), the value at the step's end */
void fz_sine(void *ctx, double *v, double t, double dt)
{
    fz_ctx *c = ctx;
    note(c, t, 0.0);
    v[0] = c->amp * sin(c->w * (t + dt));
}

/* v[0] = u, v[1] = y = k u (feed-through) */
void fz_gain(void *ctx, double *v, double t, double dt)
{
    fz_ctx *c = ctx;
    note(c, t, v[0]);
    v[1] = c->k * v[0];
}

/* v[0] = u, v[1] = x: x += u dt (explicit Euler) */
void fz_integrator(void *ctx, double *v, double t, double dt)
{
    fz_ctx *c = ctx;
    note(c, t, v[0]);
    v[1] += v[0] * dt;
}
