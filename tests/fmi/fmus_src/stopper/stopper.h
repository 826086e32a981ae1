/* "stopper": a hand-written test model for FMU edge cases, independent of cosim's FMU framework.
 * x = integral of u (u starts at 1, so x = t); y = 2 u (direct feed-through);
 * n = number of steps + offset. The FMU asks to end the simulation at t = stop_at:
 * FMI 3 finishes the step that reaches stop_at and sets terminateSimulation;
 * FMI 2 advances only to stop_at and returns fmi2Discard with fmi2Terminated = true.
 * n_buf (FMI 3 structural parameter) can only be set in configuration mode. */
#include <string.h>

typedef struct {
    double stop_at, u, x, time;
    int steps, offset, config, terminated;
    unsigned long long n_buf;
} Stopper;

static void stopper_reset(Stopper *s) {
    memset(s, 0, sizeof *s);
    s->stop_at = 1e9; s->u = 1.0; s->n_buf = 1;
}
