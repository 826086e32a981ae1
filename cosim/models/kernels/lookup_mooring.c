/* lookup_mooring kernel (see lookup_mooring.h). */
#include "cstep.h"
#include "lookup_mooring.h"

static void lookup(const cosim_lookup_mooring *k, double *v) {
    const double *hs = k->h, *ys;
    double h = v[0], rate = v[1], f;
    long n = k->n;
    if (rate > 0.0) v[3] = 1.0;
    else if (rate < 0.0) v[3] = -1.0;
    ys = v[3] > 0.0 ? k->up : k->down;
    if (h <= hs[0]) {
        f = ys[0];
    } else if (h >= hs[n - 1]) {
        f = ys[n - 1];
    } else {
        long lo = 0, hi = n;               /* the first i with h < hs[i] (bisect_right) */
        while (lo < hi) {
            long mid = (lo + hi) / 2;
            if (h < hs[mid]) hi = mid;
            else lo = mid + 1;
        }
        if (lo >= n) lo = n - 1;           /* only for a NaN heave: f is NaN */
        f = ys[lo - 1] + (ys[lo] - ys[lo - 1]) * (h - hs[lo - 1]) / (hs[lo] - hs[lo - 1]);
    }
    v[4] = k->scale * f + v[2];
}

void cosim_lookup_mooring_init(void *ctx, double *v) {
    v[3] = v[1] >= 0.0 ? 1.0 : -1.0;
    lookup(ctx, v);
}

void cosim_lookup_mooring_cstep(void *ctx, double *v, double t, double dt) {
    lookup(ctx, v);
}
