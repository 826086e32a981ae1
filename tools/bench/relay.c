/* tools/bench/master_overhead.py's compiled relay (cstep.h): v[0] = u, v[1] = y = u + 1. */
#include "cstep.h"

void bench_relay(void *ctx, double *v, double t, double dt)
{
    v[1] = v[0] + 1.0;
}
