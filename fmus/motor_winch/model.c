/* motor_winch: C port of cosim/models/winch.py + drive.py (MotorWinch), line for line.
 * DC motor, the drive's PI speed loop with current limit and anti-windup, the
 * analog-input target-speed filter, gearhead and pulley. States q [V], xi [rad],
 * theta [rad], w [rad/s], i [A]; RK4 with ceil(dt/max_substep) equal substeps, or, with
 * integrator = "exact", the exact (matrix-exponential) step whenever no drive limit is or
 * may become active over it (drive.py: drive_step, drive_exact).
 * The parameter sets and RPM come from drive.py through the generated vars.h.
 * s[0..16] hold motor_constants() in the Python order; s[17] the step size the exact
 * table is for (NaN: none), s[18] its substep count, s[19..63] the table. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "cosim_model.h"
#include "cosim_expm.h"

#define TAB_DT (m->s[17])
#define TAB_N (m->s[18])
#define TABS (m->s + 19)
#if N_STATES < 19 + EXACT_TAB
#error "n_states in fmu.json too small for the exact tables"
#endif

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
    if (strcmp(S(integrator), "exact") != 0 && strcmp(S(integrator), "rk4") != 0) {
        snprintf(m->msg, sizeof m->msg, "integrator must be one of exact, rk4, got '%s'",
                 S(integrator));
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
    TAB_DT = NAN;
    TAB_N = 0.0;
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

/* drive.py: drive_matrix(c, J, 0) */
static void drive_matrix(const double *c, double J, expm_mat A) {
    double a = c[3] * (1.0 - c[2]) * c[5];
    memset(A, 0, sizeof(expm_mat));
    A[0][0] = -1.0 / c[1];
    A[1][0] = a; A[1][3] = -1.0;
    A[2][3] = 1.0;
    A[3][2] = -(c[15] * 0.0) / J; A[3][3] = -c[13] / J; A[3][4] = c[14] / J;
    A[4][0] = c[6] * a / c[12]; A[4][1] = c[7] / c[12]; A[4][3] = (-c[6] - c[11]) / c[12];
    A[4][4] = -c[10] / c[12];
}

/* drive.py: drive_exact (the winch: T0 = T, kT = 0, no injection); 0 if not certified,
 * else 1 with x advanced and *ua the armature voltage at the end */
static int drive_exact(const double *c, const double *tab, double *x, double u_in, double T,
                       double J, double *ua) {
    double q = x[0], xi = x[1], th = x[2], w = x[3], i = x[4];
    double du = u_in - q, w0, e, y1, emf, y2, f[5], n[5], z1, up1 = 0, lo1 = 0, up2 = 0, lo2 = 0;
    int r, k;
    w0 = c[3] * (q + c[2] * du);
    if (w0 > c[4] || w0 < -c[4]) return 0;
    e = w0 * c[5] - w;
    y1 = c[6] * e + c[7] * xi;
    emf = c[11] * w;
    y2 = y1 - emf;
    if (y1 > c[8] || y1 < -c[8] || y2 > c[9] || y2 < -c[9]) return 0;
    f[0] = du / c[1];
    f[1] = e + 0.0;
    f[2] = w + 0.0;
    f[3] = (-c[13] * w + c[14] * i - c[15] * (T + 0.0 * th)) / J + 0.0;
    f[4] = (y1 - c[10] * i - emf) / c[12] + 0.0;
    /* range of y1 - y1(0), y2 - y2(0) over the step: sum of the signed extremes */
    for (k = 0; k < 5; k++) {
        const double *P1 = tab + 25, *M1 = tab + 30, *P2 = tab + 35, *M2 = tab + 40;
        double a1, b1, a2, b2;
        if (f[k] > 0.0) {
            a1 = f[k] * P1[k]; b1 = f[k] * M1[k]; a2 = f[k] * P2[k]; b2 = f[k] * M2[k];
        } else {
            a1 = f[k] * M1[k]; b1 = f[k] * P1[k]; a2 = f[k] * M2[k]; b2 = f[k] * P2[k];
        }
        if (k == 0) { up1 = a1; lo1 = b1; up2 = a2; lo2 = b2; }
        else { up1 += a1; lo1 += b1; up2 += a2; lo2 += b2; }
    }
    if (y1 + up1 > c[8] || y1 + lo1 < -c[8] || y2 + up2 > c[9] || y2 + lo2 < -c[9]) return 0;
    for (r = 0; r < 5; r++) {
        const double *g = tab + 5 * r;
        n[r] = x[r] + (g[0] * f[0] + g[1] * f[1] + g[2] * f[2] + g[3] * f[3] + g[4] * f[4]);
    }
    w0 = c[3] * (n[0] + c[2] * (u_in - n[0]));
    if (w0 > c[4] || w0 < -c[4]) return 0;
    z1 = c[6] * (w0 * c[5] - n[3]) + c[7] * n[1];
    for (r = 0; r < 5; r++) x[r] = n[r];
    *ua = z1;
    return 1;
}

/* one RK4 substep of h */
static void rk4_substep(const double *c, double *x, double u_in, double T, double J,
                        double h) {
    double h2 = 0.5 * h, h6 = h / 6.0, k[4][5];
    double q = x[0], xi = x[1], w = x[3], i = x[4];
    int s;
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
    for (s = 0; s < 5; s++)
        x[s] += h6 * (k[0][s] + 2.0 * (k[1][s] + k[2][s]) + k[3][s]);
}

int model_step(ModelData *m, double t, double dt) {
    const double *c = m->s;
    double u_in = V(u), T = V(T), J = V(J_m), h, d[5], x[5], ua;
    int n, j, exact = strcmp(S(integrator), "exact") == 0;
    (void)t;
    n = (int)ceil(dt / V(max_substep) - 1e-9);
    if (n < 1) n = 1;
    if (u_in > c[0]) u_in = c[0];
    else if (u_in < -c[0]) u_in = -c[0];
    h = dt / n;
    x[0] = V(q); x[1] = V(xi); x[2] = V(theta); x[3] = V(w); x[4] = V(i);
    if (exact && !(TAB_DT == dt && TAB_N == n)) {
        expm_mat A;
        double a, rows[2][5];
        drive_matrix(c, J, A);
        a = A[1][0];
        rows[0][0] = c[6] * a; rows[0][1] = c[7]; rows[0][2] = 0.0; rows[0][3] = -c[6];
        rows[0][4] = 0.0;
        rows[1][0] = c[6] * a; rows[1][1] = c[7]; rows[1][2] = 0.0;
        rows[1][3] = -c[6] - c[11]; rows[1][4] = 0.0;
        exact_tables(A, rows, dt, n, TABS);
        TAB_DT = dt;
        TAB_N = n;
    }
    if (exact && drive_exact(c, TABS, x, u_in, T, J, &ua)) {
        V(u_a) = ua;
    } else {
        for (j = 0; j < n; j++) rk4_substep(c, x, u_in, T, J, h);
        V(u_a) = motor_rhs(c, x[0], x[1], x[3], x[4], u_in, T, J, d);
    }
    V(q) = x[0]; V(xi) = x[1]; V(theta) = x[2]; V(w) = x[3]; V(i) = x[4];
    outputs(m, u_in);
    return 0;
}
