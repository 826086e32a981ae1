/* force_controller kernel (see force_controller.h). */
#include "cstep.h"
#include "force_controller.h"

#define F_REF v[0]
#define F_FB v[1]
#define ENABLE v[2]
#define U_MANUAL v[3]
#define U_FF v[4]
#define KP v[5]
#define KI v[6]
#define KD v[7]
#define INTEGRAL v[8]
#define D_TERM v[9]
#define U v[10]
#define E v[11]
#define U_PID v[12]

static double clamp(const cosim_force_controller *k, double u) {
    double lim = k->u_max;
    return u > lim ? lim : u < -lim ? -lim : u;
}

/* the output u_pid -> u through the optional first-order low-pass */
static void output(const cosim_force_controller *k, double *v, double u, double dt) {
    double tf = k->tu_filter;
    U_PID = u;
    U = tf <= 0.0 ? u : (tf * U + dt * u) / (tf + dt);
}

void cosim_force_controller_init(void *ctx, double *v) {
    cosim_force_controller *k = ctx;
    E = F_REF - F_FB;
    k->y_prev = F_FB;
    D_TERM = 0.0;
    /* bumpless only with an integrator; a P(D) controller starts at kp e(0) */
    INTEGRAL = KI != 0.0 ? k->u_start - KP * E - U_FF : 0.0;
    U = U_PID = clamp(k, ENABLE >= 0.5 ? k->u_start : U_MANUAL);
}

void cosim_force_controller_cstep(void *ctx, double *v, double t, double dt) {
    cosim_force_controller *k = ctx;
    double e = F_REF - F_FB, y = F_FB, tf = k->td_filter, i_new, ff, u_raw, u;
    D_TERM = (tf * D_TERM - KD * (y - k->y_prev)) / (tf + dt);
    k->y_prev = y;
    E = e;
    if (ENABLE < 0.5) {
        u = clamp(k, U_MANUAL);
        INTEGRAL = KI != 0.0 ? u - KP * e - D_TERM - U_FF : 0.0;
        output(k, v, u, dt);
        return;
    }
    i_new = INTEGRAL + KI * e * dt;
    ff = U_FF;
    u_raw = KP * e + i_new + D_TERM + ff;
    u = clamp(k, u_raw);
    if (u != u_raw && (u_raw - u) * e > 0.0) {
        i_new = INTEGRAL;                  /* saturated and winding up: hold I */
        u = clamp(k, KP * e + i_new + D_TERM + ff);
    }
    INTEGRAL = i_new;
    output(k, v, u, dt);
}
