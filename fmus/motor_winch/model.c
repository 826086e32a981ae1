/* motor_winch: C port of cosim/models/winch.py + drive.py (MotorWinch), line for line.
 * DC motor, the drive's PI speed loop with current limit and anti-windup, the
 * analog-input target-speed filter, gearhead and pulley. States q [V], xi [rad],
 * theta [rad], w [rad/s], i [A]; RK4 with ceil(dt/max_substep) equal substeps.
 * The parameter sets and RPM come from drive.py through the generated vars.h.
 * s[0..16] hold motor_constants() in the Python order. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "cosim_model.h"

static const int MOTOR_VR[] = {VR_R_a, VR_K_E, VR_K_f, VR_L_a, VR_K_T, VR_J_m, VR_gear_ratio,
                               VR_gear_efficiency, VR_shaft_ratio, VR_i_max, VR_drive_kp,
                               VR_drive_ki, VR_max_substep};
static const int MOTOR_COL[] = {PARAMETER_SETS_R_a, PARAMETER_SETS_K_E, PARAMETER_SETS_K_f,
                                PARAMETER_SETS_L_a, PARAMETER_SETS_K_T, PARAMETER_SETS_J_m,
                                PARAMETER_SETS_gear_ratio, PARAMETER_SETS_gear_efficiency,
                                PARAMETER_SETS_shaft_ratio, PARAMETER_SETS_i_max,
                                PARAMETER_SETS_drive_kp, PARAMETER_SETS_drive_ki,
                                PARAMETER_SETS_max_substep};

static int resolve(ModelData *m) {
    int set = -1, j;
    static const int POSITIVE[] = {VR_R_a, VR_L_a, VR_K_T, VR_J_m, VR_gear_ratio,
                                   VR_gear_efficiency, VR_shaft_ratio, VR_i_max, VR_max_substep,
                                   VR_Tp1, VR_u_max, VR_w_max, VR_u_supply, VR_r};
    for (j = 0; j < N_PARAMETER_SETS; j++)
        if (strcmp(S(parameter_set), PARAMETER_SETS_NAMES[j]) == 0) set = j;
    if (set < 0) {
        snprintf(m->msg, sizeof m->msg, "parameter_set must be one of datasheet, identified, "
                 "got '%s'", S(parameter_set));
        return 1;
    }
    for (j = 0; j < (int)(sizeof MOTOR_VR / sizeof MOTOR_VR[0]); j++)
        if (isnan(m->v[MOTOR_VR[j]])) m->v[MOTOR_VR[j]] = PARAMETER_SETS[set][MOTOR_COL[j]];
    for (j = 0; j < (int)(sizeof POSITIVE / sizeof POSITIVE[0]); j++)
        if (!(m->v[POSITIVE[j]] > 0)) {
            snprintf(m->msg, sizeof m->msg, "%s must be > 0, got %g", VAR_NAME[POSITIVE[j]],
                     m->v[POSITIVE[j]]);
            return 1;
        }
    if (V(Tz) < 0 || V(K_f) < 0 || V(K_E) < 0) {
        snprintf(m->msg, sizeof m->msg, "Tz, K_f and K_E must be >= 0");
        return 1;
    }
    return 0;
}

static void constants(ModelData *m) {
    double *c = m->s, n_s = V(shaft_ratio), N = V(gear_ratio);
    c[0] = V(u_max); c[1] = V(Tp1); c[2] = V(Tz) / V(Tp1); c[3] = V(Kp_target);
    c[4] = V(w_max); c[5] = RPM / n_s; c[6] = V(drive_kp); c[7] = V(drive_ki);
    c[8] = V(u_supply); c[9] = V(R_a) * V(i_max); c[10] = V(R_a); c[11] = V(K_E);
    c[12] = V(L_a); c[13] = V(K_f); c[14] = V(K_T);
    c[15] = V(r) * n_s / (N * V(gear_efficiency));
    c[16] = V(r) * n_s / N;
}

/* derivatives d[0..4] of (q, xi, theta, w, i); returns u_a */
static double motor_rhs(const double *c, double q, double xi, double w, double i,
                        double u_in, double T, double J, double *d) {
    double du = u_in - q, w0, e, ua_pi, ua, emf, dxi;
    w0 = c[3] * (q + c[2] * du);
    if (w0 > c[4]) w0 = c[4];
    else if (w0 < -c[4]) w0 = -c[4];
    e = w0 * c[5] - w;
    ua_pi = c[6] * e + c[7] * xi;
    ua = ua_pi;
    if (ua > c[8]) ua = c[8];
    else if (ua < -c[8]) ua = -c[8];
    emf = c[11] * w;
    if (ua > emf + c[9]) ua = emf + c[9];
    else if (ua < emf - c[9]) ua = emf - c[9];
    dxi = e;
    if (ua != ua_pi && e * (ua_pi - ua) > 0.0) dxi = 0.0;
    d[0] = du / c[1];
    d[1] = dxi;
    d[2] = w;
    d[3] = (-c[13] * w + c[14] * i - c[15] * T) / J;
    d[4] = (ua - c[10] * i - emf) / c[12];
    return ua;
}

/* Python: max(-c4, min(c4, w0)) */
static double target_speed(const double *c, double q, double u_in) {
    double w0 = c[3] * (q + c[2] * (u_in - q));
    double lo = w0 < c[4] ? w0 : c[4];
    return lo > -c[4] ? lo : -c[4];
}

static void outputs(ModelData *m, double u_in) {
    const double *c = m->s;
    V(l_w) = c[16] * V(theta);
    V(v_w) = c[16] * V(w);
    V(speed) = V(w) * V(shaft_ratio) / RPM;
    V(w0) = target_speed(c, V(q), u_in);
}

int model_initialize(ModelData *m) {
    double u_in, lo;
    if (resolve(m)) return 1;
    constants(m);
    lo = V(u_max) < V(u) ? V(u_max) : V(u);     /* max(-u_max, min(u_max, u)) */
    u_in = lo > -V(u_max) ? lo : -V(u_max);
    V(q) = u_in;
    V(theta) = V(l_start) / m->s[16];
    V(w) = 0.0;
    /* holding current for the initial tension, and the PI integrator that supplies it */
    V(i) = m->s[15] * V(T) / V(K_T);
    V(xi) = V(drive_ki) > 0 ? V(R_a) * V(i) / V(drive_ki) : 0.0;
    V(u_a) = V(R_a) * V(i);
    outputs(m, u_in);
    return 0;
}

int model_step(ModelData *m, double t, double dt) {
    const double *c = m->s;
    double u_in = V(u), T = V(T), J = V(J_m), h, h2, h6, d[5];
    double q = V(q), xi = V(xi), th = V(theta), w = V(w), i = V(i);
    int n, j, s;
    (void)t;
    n = (int)ceil(dt / V(max_substep) - 1e-9);
    if (n < 1) n = 1;
    if (u_in > c[0]) u_in = c[0];
    else if (u_in < -c[0]) u_in = -c[0];
    h = dt / n;
    h2 = 0.5 * h;
    h6 = h / 6.0;
    for (j = 0; j < n; j++) {
        double k[4][5];
        for (s = 0; s < 4; s++) {
            double qs = q, xs = xi, ws = w, is = i;
            if (s > 0) {
                double a = s < 3 ? h2 : h;
                qs = q + a * k[s - 1][0];
                xs = xi + a * k[s - 1][1];
                ws = w + a * k[s - 1][3];
                is = i + a * k[s - 1][4];
            }
            motor_rhs(c, qs, xs, ws, is, u_in, T, J, k[s]);
        }
        q += h6 * (k[0][0] + 2.0 * (k[1][0] + k[2][0]) + k[3][0]);
        xi += h6 * (k[0][1] + 2.0 * (k[1][1] + k[2][1]) + k[3][1]);
        th += h6 * (k[0][2] + 2.0 * (k[1][2] + k[2][2]) + k[3][2]);
        w += h6 * (k[0][3] + 2.0 * (k[1][3] + k[2][3]) + k[3][3]);
        i += h6 * (k[0][4] + 2.0 * (k[1][4] + k[2][4]) + k[3][4]);
    }
    V(q) = q; V(xi) = xi; V(theta) = th; V(w) = w; V(i) = i;
    V(u_a) = motor_rhs(c, q, xi, w, i, u_in, T, J, d);
    outputs(m, u_in);
    return 0;
}
