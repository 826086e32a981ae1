/* "ticker": a tiny hand-written test model, independent of cosim's FMU framework.
 * y = k u (direct feed-through); x = integral of u, reset to 0 at the time events
 * t = period, 2 period, ...; n counts the events, flag = n is odd.
 * With t >= fail_time a step fails (to test error handling). */
#include <math.h>
#include <string.h>

typedef struct {
    double k, period, fail_time, u, x;
    int n;
    char label[64];
} Ticker;

static void ticker_reset(Ticker *s) {
    s->k = 2.0; s->period = 0.3; s->fail_time = 1e9; s->u = 0.0; s->x = 0.0; s->n = 0;
    strcpy(s->label, "ticker");
}

static double ticker_y(const Ticker *s) { return s->k * s->u; }

/* returns 0, or 1 if the step fails */
static int ticker_step(Ticker *s, double t, double h) {
    double t_end = t + h, now = t;
    if (t_end > s->fail_time + 1e-12) return 1;
    for (;;) {
        double te = (s->n + 1) * s->period;
        if (te > t_end + 1e-12) break;
        s->n += 1;           /* event: x is reset to 0 at te */
        s->x = 0.0;
        now = te;
    }
    s->x += s->u * (t_end - now);
    return 0;
}
