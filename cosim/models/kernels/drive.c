/* Motor-winch drive kernel (see drive.h): the drive's target-speed filter, PI speed loop
 * with supply-voltage and current limits and conditional anti-windup, the DC motor,
 * gearhead and pulley (equations: cosim/models/drive.py, MODELS.md section 4).
 *
 * Exact step (exact = 1).  Between limit switches the drive is linear with the inputs
 * held over the step (u_in, the tension T0 + kT theta, the observer's injection): in each
 * *mode* - which clamp sets the armature voltage (none, supply +-, current +-), whether
 * the anti-windup freezes the PI integrator, whether the target speed is at +-w_max -
 *     dX/dt = A_m X + b_m,   X(t) = X0 + Gamma_m(t) f_m(X0),   Gamma(t) = int_0^t e^{As} ds
 * exactly (f_m the mode's right-hand side at X0; Gamma from the matrix exponential,
 * cosim_expm.h).  The step is walked in dyadic pieces grid / 2^j (grid = max_substep,
 * 0 <= j <= 10, tables per mode computed once per step size: all of them at
 * initialization by cosim_drive_prepare for the scenario's step, else on first use):
 * - a piece of level j <= COSIM_DRIVE_CERT (>= grid / 8) is taken only if it is
 *   *certified*: the switch functions (ua_pi against +-u_supply, ua_pi - K_E w against
 *   +-R_a i_max, and in a limited mode K_E w against +-u_supply +- R_a i_max and the sign
 *   of e) cannot reach a threshold within it - bounded by the sum of the signed extremes
 *   of c_k^T Gamma(t) over the piece, tabulated on 32 samples and widened by 2 %, or,
 *   for a function starting strictly on one side of the threshold (the one just
 *   crossed, right after a switch), by the same bound on its mean slope
 *   c_k^T Gamma(t) f / t pointing away from it; after a switch the walk tries a
 *   certified piece of grid / 2 first;
 * - a shorter piece is judged by its end: the mode there must be the piece's mode
 *   (a switch that is crossed and crossed back inside one piece of <= grid / 16, 2.5 us
 *   for the datasheet motor, i.e. < 0.12 rad of its fastest 46 000 rad/s mode, is not
 *   seen);
 * - a piece that ends in another mode brackets the switch; it is located to one unit
 *   grid / 2^10 (39 ns for the datasheet motor) by regula falsi on the unit grid: the
 *   walk aims at the unit where the chord of the switch function between the current
 *   state and the bracket's end crosses its threshold, taking the largest dyadic pieces
 *   up to it (each judged by its end: one that ends in the other mode tightens the
 *   bracket, a target unit still in the old mode moves the aim past it), ~5 pieces per
 *   switch against ~7 for bisection; the walk continues from the end of the unit that
 *   shows the new mode, in that mode, corrected for the part of it after the
 *   switch (the switch located by linear interpolation of the switch function, the
 *   slopes' difference integrated by the trapezoidal rule: second order in the piece).
 * The target-speed switch needs no bound (w0 is affine in q, which relaxes
 * monotonically to the held u_in).  Accuracy against a DOP853 reference at rtol 1e-12:
 * tests/models/test_models_exact.py.  More than COSIM_DRIVE_MAX_EVENTS switches in one
 * step (chattering) finish the step with RK4 substeps (counted in n_fallback).  The
 * datasheet drive's current-limit cycle (~10 switches per ms in case 1) is not such a
 * chattering: its crossings are transversal (sliding_condition, counted in n_sliding,
 * never holds there), so its switches are the exact solution and are all located.
 *
 * RK4 (exact = 0): classical RK4 with ceil(dt / max_substep) equal substeps on the
 * clamped right-hand side - the integrator of the former Python model, same operations.
 * Compiled with -ffp-contract=off everywhere (cosim.models.kernels.CFLAGS), so the
 * native components and the FMU give the same bits. */
#include <math.h>
#include <string.h>
#include "cosim_expm.h"
#include "drive.h"

#define RPM (2.0 * 3.14159265358979323846 / 60.0)
#define J_LEV 10
/* a diagnostic called once per switch: kept out of the walk's inlined code */
#if defined(__GNUC__)
#define NOINLINE __attribute__((noinline))
#else
#define NOINLINE
#endif

void cosim_drive_setup(cosim_drive *d, const cosim_motor_params *p, double J, double kT,
                       int exact) {
    double n_s = p->shaft_ratio, N = p->gear_ratio, *c = d->c;
    memset(d, 0, sizeof *d);
    c[0] = p->u_max; c[1] = p->Tp1; c[2] = p->Tz / p->Tp1; c[3] = p->Kp_target;
    c[4] = p->w_max; c[5] = RPM / n_s; c[6] = p->drive_kp; c[7] = p->drive_ki;
    c[8] = p->u_supply; c[9] = p->R_a * p->i_max; c[10] = p->R_a; c[11] = p->K_E;
    c[12] = p->L_a; c[13] = p->K_f; c[14] = p->K_T;
    c[15] = p->r * n_s / (N * p->gear_efficiency);
    c[16] = p->r * n_s / N;
    d->n_s = n_s;
    d->J = J;
    d->kT = kT;
    d->max_substep = p->max_substep;
    d->exact = exact;
    d->grid_dt = 0.0;
}

/* mode = uk + 5 fz + 10 wm: uk armature voltage (0 PI output, 1 +u_supply, 2 -u_supply,
 * 3 K_E w + R_a i_max, 4 K_E w - R_a i_max), fz 1 if the integrator is frozen,
 * wm target speed (0 free, 1 +w_max, 2 -w_max); the clamps of drive.py in their order
 * (written with conditional expressions: called after every piece of the exact step,
 * where branches on the state mispredict) */
static inline int mode_at(const double *c, const double *x, double u_in) {
    double q = x[0], xi = x[1], w = x[3], w0, e, ua_pi, ua, hi, lo;
    int uk, fz, wm;
    w0 = c[3] * (q + c[2] * (u_in - q));
    wm = w0 > c[4] ? 1 : (w0 < -c[4] ? 2 : 0);
    w0 = w0 > c[4] ? c[4] : (w0 < -c[4] ? -c[4] : w0);
    e = w0 * c[5] - w;
    ua_pi = c[6] * e + c[7] * xi;
    uk = ua_pi > c[8] ? 1 : (ua_pi < -c[8] ? 2 : 0);
    ua = ua_pi > c[8] ? c[8] : (ua_pi < -c[8] ? -c[8] : ua_pi);
    hi = c[11] * w + c[9];
    lo = c[11] * w - c[9];
    uk = ua > hi ? 3 : (ua < lo ? 4 : uk);
    ua = ua > hi ? hi : (ua < lo ? lo : ua);
    fz = ua != ua_pi && e * (ua_pi - ua) > 0.0;
    return uk + 5 * fz + 10 * wm;
}

double cosim_drive_clamp_input(const cosim_drive *d, double u) {
    double u_max = d->c[0];
    return u > u_max ? u_max : (u < -u_max ? -u_max : u);
}

double cosim_drive_target_speed(const cosim_drive *d, double q, double u_in) {
    const double *c = d->c;
    double w0 = c[3] * (q + c[2] * (u_in - q));
    return w0 > c[4] ? c[4] : (w0 < -c[4] ? -c[4] : w0);
}

int cosim_drive_mode(const cosim_drive *d, const double *x, double u_in) {
    return mode_at(d->c, x, u_in);
}

/* right-hand side of mode `mode` (affine in x); returns the armature voltage */
static double mode_rhs(const cosim_drive *d, int mode, const double *x, double u_in,
                       double T0, const double *g, double *dx) {
    const double *c = d->c;
    double q = x[0], xi = x[1], th = x[2], w = x[3], i = x[4];
    double du = u_in - q, w0, e, ua, emf;
    int uk = mode % 5, fz = (mode / 5) % 2, wm = mode / 10;
    w0 = wm == 0 ? c[3] * (q + c[2] * du) : (wm == 1 ? c[4] : -c[4]);
    e = w0 * c[5] - w;
    emf = c[11] * w;
    switch (uk) {
    case 0: ua = c[6] * e + c[7] * xi; break;
    case 1: ua = c[8]; break;
    case 2: ua = -c[8]; break;
    case 3: ua = emf + c[9]; break;
    default: ua = emf - c[9]; break;
    }
    dx[0] = du / c[1];
    dx[1] = fz ? 0.0 : e;
    dx[2] = w;
    dx[3] = (-c[13] * w + c[14] * i - c[15] * (T0 + d->kT * th)) / d->J;
    dx[4] = (ua - c[10] * i - emf) / c[12];
    if (g) { dx[1] += g[0]; dx[2] += g[1]; dx[3] += g[2]; dx[4] += g[3]; }
    return ua;
}

double cosim_drive_rhs(const cosim_drive *d, const double *x, double u_in, double T0,
                       const double *inj, double *dx) {
    return mode_rhs(d, cosim_drive_mode(d, x, u_in), x, u_in, T0, inj, dx);
}

/* the matrix A of mode `mode` (the linear part of mode_rhs) */
static void mode_matrix(const cosim_drive *d, int mode, expm_mat A) {
    const double *c = d->c;
    int uk = mode % 5, fz = (mode / 5) % 2, wm = mode / 10;
    double a = wm == 0 ? c[3] * (1.0 - c[2]) * c[5] : 0.0;   /* d(w0 in rad/s)/dq */
    memset(A, 0, sizeof(expm_mat));
    A[0][0] = -1.0 / c[1];
    if (!fz) { A[1][0] = a; A[1][3] = -1.0; }
    A[2][3] = 1.0;
    A[3][2] = -(c[15] * d->kT) / d->J; A[3][3] = -c[13] / d->J; A[3][4] = c[14] / d->J;
    if (uk == 0) {
        A[4][0] = c[6] * a / c[12]; A[4][1] = c[7] / c[12]; A[4][3] = (-c[6] - c[11]) / c[12];
    } else if (uk <= 2) {
        A[4][3] = -c[11] / c[12];
    }
    A[4][4] = -c[10] / c[12];
}

void cosim_drive_matrix(const cosim_drive *d, int mode, double *A) {
    expm_mat a;
    int r, col;
    mode_matrix(d, mode, a);
    for (r = 0; r < 5; r++)
        for (col = 0; col < 5; col++) A[5 * r + col] = a[r][col];
}

void cosim_drive_gamma(const cosim_drive *d, int mode, double tau, double *G) {
    expm_mat a, P, g;
    int r, col;
    mode_matrix(d, mode, a);
    expm_gamma(a, tau, P, g);
    for (r = 0; r < 5; r++)
        for (col = 0; col < 5; col++) G[5 * r + col] = g[r][col];
}

/* the switch functions of `mode` as rows over x: ua_pi, ua_pi - K_E w, K_E w, e */
static void switch_rows(const cosim_drive *d, int mode, double rows[4][5]) {
    const double *c = d->c;
    double a = mode / 10 == 0 ? c[3] * (1.0 - c[2]) * c[5] : 0.0;
    memset(rows, 0, sizeof(double) * 20);
    rows[0][0] = c[6] * a; rows[0][1] = c[7]; rows[0][3] = -c[6];
    rows[1][0] = c[6] * a; rows[1][1] = c[7]; rows[1][3] = -c[6] - c[11];
    rows[2][3] = c[11];
    rows[3][0] = a; rows[3][3] = -1.0;
}

/* Gamma tables and switch-function extremes of `mode` for the current grid (built by
 * cosim_drive_prepare or on first use); returns the mode (the tables' index) */
static int tables(cosim_drive *d, int mode) {
    int s = mode, j, r, col, k, q;
    expm_mat A, P, G, Pd, Gd;
    double tau = d->grid_dt / d->grid_n, rows[4][5];
    if (d->built[mode]) return mode;
    d->n_tables += 1.0;
    mode_matrix(d, mode, A);
    switch_rows(d, mode, rows);
    for (j = 0; j <= J_LEV; j++) {
        double len = ldexp(tau, -j);
        expm_gamma(A, len, P, G);
        for (r = 0; r < 5; r++)
            for (col = 0; col < 5; col++) d->gam[s][j][5 * r + col] = G[r][col];
        if (j > COSIM_DRIVE_CERT) continue;
        /* extremes of rows[k] Gamma(t) on COSIM_DRIVE_SAMPLES points of [0, len], by
         * rg(t + h) = rg(t) + rp(t) Gamma(h), rp(t + h) = rp(t) e^{Ah}; widened by 2 % of
         * their range (covers the samples' miss of a peak: < 0.05 % of an oscillation
         * of < 0.06 rad per sample, the fastest mode at the coarsest level) */
        expm_gamma(A, len / COSIM_DRIVE_SAMPLES, Pd, Gd);
        for (k = 0; k < 4; k++) {
            double rp[5], rg[5] = {0, 0, 0, 0, 0}, nf[5], mx[5] = {0, 0, 0, 0, 0},
                   mn[5] = {0, 0, 0, 0, 0}, smx[5], smn[5];
            memcpy(rp, rows[k], sizeof rp);
            memcpy(smx, rows[k], sizeof smx);  /* rows[k] Gamma(t) / t -> rows[k] at t = 0 */
            memcpy(smn, rows[k], sizeof smn);
            for (q = 0; q < COSIM_DRIVE_SAMPLES; q++) {
                for (col = 0; col < 5; col++) {
                    double sg = 0.0, sp = 0.0;
                    for (r = 0; r < 5; r++) { sg += rp[r] * Gd[r][col]; sp += rp[r] * Pd[r][col]; }
                    rg[col] += sg;
                    nf[col] = sp;
                }
                memcpy(rp, nf, sizeof rp);
                for (col = 0; col < 5; col++) {
                    double sl = rg[col] / (len * (q + 1) / COSIM_DRIVE_SAMPLES);
                    if (rg[col] > mx[col]) mx[col] = rg[col];
                    if (rg[col] < mn[col]) mn[col] = rg[col];
                    if (sl > smx[col]) smx[col] = sl;
                    if (sl < smn[col]) smn[col] = sl;
                }
            }
            for (col = 0; col < 5; col++) {
                double w = 0.02 * (mx[col] - mn[col]), ws = 0.02 * (smx[col] - smn[col]);
                d->ext[s][j][k][0][col] = mx[col] + w;
                d->ext[s][j][k][1][col] = mn[col] - w;
                d->slope[s][j][k][0][col] = smx[col] + ws;
                d->slope[s][j][k][1][col] = smn[col] - ws;
            }
        }
    }
    d->built[mode] = 1;
    return s;
}

/* values of the switch functions at x (in the mode's target-speed branch) */
static void switch_values(const cosim_drive *d, int mode, const double *x, double u_in,
                          double *y) {
    const double *c = d->c;
    int wm = mode / 10;
    double w0 = wm == 0 ? c[3] * (x[0] + c[2] * (u_in - x[0])) : (wm == 1 ? c[4] : -c[4]);
    double e = w0 * c[5] - x[3];
    y[0] = c[6] * e + c[7] * x[1];
    y[2] = c[11] * x[3];
    y[1] = y[0] - y[2];
    y[3] = e;
}

/* thresholds of the switch functions (ua_pi: +-u_supply; ua_pi - K_E w: +-R_a i_max;
 * K_E w: the four corners; e: 0), NTH[k] of function k; returns how many functions
 * `mode` has (the last two only in a limited mode) */
static const int NTH[4] = {2, 2, 4, 1};

static int thresholds(const cosim_drive *d, int mode, double th[4][4]) {
    double us = d->c[8], ri = d->c[9];
    th[0][0] = us; th[0][1] = -us;
    th[1][0] = ri; th[1][1] = -ri;
    th[2][0] = us - ri; th[2][1] = us + ri; th[2][2] = -us - ri; th[2][3] = -us + ri;
    th[3][0] = 0.0;
    return mode % 5 != 0 || (mode / 5) % 2 ? 4 : 2;
}

/* the range [lo, hi] of sum_col f[col] v[col] over v[col] in [mn[col], mx[col]] */
static void bound(const double *mx, const double *mn, const double *f, double *lo,
                  double *hi) {
    double a = 0.0, b = 0.0;
    int col;
    for (col = 0; col < 5; col++) {
        if (f[col] > 0.0) { a += f[col] * mx[col]; b += f[col] * mn[col]; }
        else { a += f[col] * mn[col]; b += f[col] * mx[col]; }
    }
    *hi = a;
    *lo = b;
}

/* 1 if no switch function of `mode` can reach a threshold over the piece of level j
 * from x (values y, slope f), each threshold cleared one of two ways:
 * - the range of y_k(t) - y_k(0) = c_k^T Gamma(t) f, bounded by the sum of the signed
 *   extremes of the table, keeps y_k off the threshold;
 * - y_k starts strictly on one side and its mean slope since the start,
 *   c_k^T Gamma(t) f / t (bounded the same way from its own table), points away from
 *   the threshold over the whole piece - this clears the threshold just crossed, right
 *   after a switch, where the range includes it.
 * (The target-speed switch needs no bound: w0 is affine in q, which relaxes
 * monotonically to the held u_in, so the piece's end shows it.) */
static int certified(const cosim_drive *d, int slot, int j, int mode, const double *y,
                     const double *f) {
    double th[4][4];
    int k, t, nf = thresholds(d, mode, th);
    for (k = 0; k < nf; k++) {
        double lo, hi, slo = 0.0, shi = 0.0;
        int sloped = 0;
        bound(d->ext[slot][j][k][0], d->ext[slot][j][k][1], f, &lo, &hi);
        lo += y[k];
        hi += y[k];
        for (t = 0; t < NTH[k]; t++) {
            double a = y[k] - th[k][t];
            if (lo > th[k][t] || hi < th[k][t]) continue;
            if (!sloped) {
                bound(d->slope[slot][j][k][0], d->slope[slot][j][k][1], f, &slo, &shi);
                sloped = 1;
            }
            if ((a > 0.0 && slo > 0.0) || (a < 0.0 && shi < 0.0)) continue;
            return 0;
        }
    }
    return 1;
}

/* x <- x + G f */
static void advance(const double *G, const double *x, const double *f, double *out) {
    int r;
    for (r = 0; r < 5; r++) {
        const double *g = G + 5 * r;
        out[r] = x[r] + (g[0] * f[0] + g[1] * f[1] + g[2] * f[2] + g[3] * f[3] + g[4] * f[4]);
    }
}

/* one RK4 substep of h on the clamped right-hand side */
static void rk4_substep(const cosim_drive *d, double *x, double u_in, double T0,
                        const double *g, double h) {
    double h2 = 0.5 * h, h6 = h / 6.0, k[4][5], xs[5];
    int s, r;
    for (s = 0; s < 4; s++) {
        if (s == 0) memcpy(xs, x, sizeof xs);
        else {
            double a = s < 3 ? h2 : h;
            for (r = 0; r < 5; r++) xs[r] = x[r] + a * k[s - 1][r];
        }
        cosim_drive_rhs(d, xs, u_in, T0, g, k[s]);
    }
    for (r = 0; r < 5; r++) x[r] += h6 * (k[0][r] + 2.0 * (k[1][r] + k[2][r]) + k[3][r]);
}

/* where in [0, 1] along a short piece a switch function of `mode` crossed its threshold
 * (values yl at the start, x at the end); 0.5 if none did (the target-speed switch) */
static double crossing_fraction(const cosim_drive *d, int mode, const double *yl,
                                const double *x, double u_in) {
    double yr[4], phi = 2.0, th[4][4];
    int k, t, nf = thresholds(d, mode, th);
    switch_values(d, mode, x, u_in, yr);
    for (k = 0; k < nf; k++)
        for (t = 0; t < NTH[k]; t++) {
            double a = yl[k] - th[k][t], b = yr[k] - th[k][t];
            if (a * b <= 0.0 && a != b) {
                double f = a / (a - b);
                if (f < phi) phi = f;
            }
        }
    return phi <= 1.0 ? phi : 0.5;
}

/* Filippov's sliding condition at a switch between modes a and b with fields fa, fb at
 * the switch state: 1 if one is a limited mode with the PI integrator frozen (uk 1..4,
 * fz 1) and the other the PI mode of the same target-speed mode, and both fields point
 * into their switching surface s = sg (r x - threshold) = 0 (r: ua_pi for the supply
 * limit, ua_pi - K_E w for the current limit; sg = +1 for the upper limits, -1 for the
 * lower; the limited side is s > 0):  sg r.F_L < 0 < sg r.F_PI.  The two fields differ
 * on the surface only in dxi/dt (by e, i.e. sg r.(F_PI - F_L) = ki |e|), so the
 * condition needs |r.F_L| < ki |e|; where it holds the exact solution slides (the walk
 * then switches at every unit up to the RK4 fallback); where it fails the crossing is
 * transversal and the switches are those of a genuine limit cycle. */
static NOINLINE int sliding_condition(const cosim_drive *d, int a, int b, const double *fa,
                                      const double *fb) {
    const double *c = d->c, *fl = fa, *fu = fb;
    double a_q, w_coef, gl, gu, sg;
    int uk;
    if (a % 5 == 0) { int t = a; a = b; b = t; fl = fb; fu = fa; }
    uk = a % 5;
    if (uk == 0 || (a / 5) % 2 != 1 || b != 10 * (a / 10)) return 0;
    /* the row r of switch_rows: r = (kp a, ki, 0, -kp [- K_E], 0) */
    a_q = a / 10 == 0 ? c[6] * c[3] * (1.0 - c[2]) * c[5] : 0.0;
    w_coef = uk <= 2 ? -c[6] : -c[6] - c[11];
    gl = a_q * fl[0] + c[7] * fl[1] + w_coef * fl[3];
    gu = a_q * fu[0] + c[7] * fu[1] + w_coef * fu[3];
    sg = uk % 2 ? 1.0 : -1.0;
    return sg * gl < 0.0 && sg * gu > 0.0;
}

/* grid intervals per step of dt */
static int grid_intervals(const cosim_drive *d, double dt) {
    int n = (int)ceil(dt / d->max_substep - 1e-9);
    return n < 1 ? 1 : n;
}

/* the grid of steps of dt: a dt that differs from the tables' by rounding only (a master
 * computing dt = t(n+1) - t(n), ~1e-12 relative at t = 20 s) keeps them: the step is
 * then longer or shorter by < 1e-10 dt */
static void set_grid(cosim_drive *d, double dt, int n) {
    if (!(fabs(dt - d->grid_dt) <= 1e-10 * dt) || d->grid_n != n) {
        d->grid_dt = dt;
        d->grid_n = n;
        memset(d->built, 0, sizeof d->built);
    }
}

void cosim_drive_prepare(cosim_drive *d, double dt) {
    int mode;
    if (!d->exact || !(dt > 0.0)) return;
    set_grid(d, dt, grid_intervals(d, dt));
    for (mode = 0; mode < COSIM_DRIVE_MODES; mode++)
        if (mode % 5 != 0 || (mode / 5) % 2 == 0)   /* the PI output is never frozen */
            tables(d, mode);
}

void cosim_drive_step(cosim_drive *d, double u_in, double T0, const double *g, double dt) {
    int n = grid_intervals(d, dt), j, lvl = 0, mode, m2, slot, events = 0;
    int fresh = 0, locating = 0, retarget = 0, streak = 0;
    long long p = 0, P, piece, pr = 0, tgt = 0;
    double f[5], y[4], xn[5], xl[5], xr[5];
    d->n_steps += 1.0;
    if (!d->exact) {
        for (j = 0; j < n; j++) rk4_substep(d, d->x, u_in, T0, g, dt / n);
        return;
    }
    set_grid(d, dt, n);
    /* time in units of grid / 2^J_LEV; a piece of level j is grid / 2^j */
    P = (long long)n << J_LEV;
    mode = mode_at(d->c, d->x, u_in);
    slot = tables(d, mode);
    while (p < P) {
        int ok;
        if (!fresh) {
            mode_rhs(d, mode, d->x, u_in, T0, g, f);
            switch_values(d, mode, d->x, u_in, y);
            fresh = 1;
        }
        if (locating && retarget) {
            /* regula falsi on the unit grid: aim at the unit where the chord of the switch
             * function between here and the bracket's end xr (at pr, in this mode's
             * trajectory) crosses its threshold */
            long long span = pr - p, k;
            if (span <= 0) {                  /* rounding moved the switch: walk on */
                locating = 0;
                lvl = COSIM_DRIVE_CERT + 1;
            } else {
                k = (long long)(crossing_fraction(d, mode, y, xr, u_in) * (double)span);
                tgt = p + (k < span ? k : span - 1);
            }
            retarget = 0;
        }
        if (locating) {                       /* the largest piece up to the target unit */
            for (j = 0; (piece = 1LL << (J_LEV - j)) > tgt - p && j < J_LEV; j++)
                ;
        } else {
            j = lvl;
            while ((piece = 1LL << (J_LEV - j)) > P - p) j++;   /* the step's last pieces */
        }
        d->n_pieces += 1.0;
        /* certified, or short: a piece below grid / 2^COSIM_DRIVE_CERT, or one inside a
         * bracket known to end in another mode, is judged by its end alone */
        ok = locating || j > COSIM_DRIVE_CERT || certified(d, slot, j, mode, y, f);
        if (ok) {
            advance(d->gam[slot][j], d->x, f, xn);
            m2 = mode_at(d->c, xn, u_in);
            if (m2 == mode) {                 /* no switch in this piece: take it */
                memcpy(d->x, xn, sizeof xn);
                p += piece;
                fresh = 0;
                /* locating: past the target unit, the switch is later - aim again;
                 * otherwise grow the pieces */
                if (locating) retarget = p > tgt;
                else if (++streak >= 2) { lvl = j > 0 ? j - 1 : 0; streak = 0; }
                else lvl = j;
                continue;
            }
        }
        streak = 0;
        if (j < J_LEV) {
            if (ok) {                         /* the end is in another mode: a bracket */
                locating = retarget = 1;
                pr = p + piece;
                memcpy(xr, xn, sizeof xn);
            } else {
                lvl = j + 1;                  /* not certified: halve the piece */
            }
            continue;
        }
        /* a piece of grid / 2^J_LEV: take it, in the mode its end shows */
        if (!ok) {
            advance(d->gam[slot][j], d->x, f, xn);
            m2 = mode_at(d->c, xn, u_in);
        }
        memcpy(xl, d->x, sizeof xl);
        memcpy(d->x, xn, sizeof xn);
        p += piece;
        fresh = 0;
        lvl = 1;           /* from here the crossed threshold is cleared by the slope */
        locating = 0;
        if (m2 == mode) continue;
        /* the switch lies inside this last piece, at the fraction phi where the switch
         * function crossed (linear interpolation between the piece's ends); the part
         * after it was advanced with the old mode's slope: correct to first order */
        {
            double phi = crossing_fraction(d, mode, y, xn, u_in), xs[5], fo[5], fn[5], so[5],
                   sn[5], len = ldexp(dt / n, -J_LEV) * (1.0 - phi);
            /* the slopes' difference at the switch (state interpolated there) and at the
             * end, integrated by the trapezoidal rule over the part after the switch */
            for (j = 0; j < 5; j++) xs[j] = xl[j] + phi * (xn[j] - xl[j]);
            mode_rhs(d, mode, xs, u_in, T0, g, so);
            mode_rhs(d, m2, xs, u_in, T0, g, sn);
            mode_rhs(d, mode, d->x, u_in, T0, g, fo);
            mode_rhs(d, m2, d->x, u_in, T0, g, fn);
            for (j = 0; j < 5; j++)
                d->x[j] += 0.5 * len * ((fn[j] - fo[j]) + (sn[j] - so[j]));
            d->n_sliding += sliding_condition(d, mode, m2, so, sn);
        }
        mode = m2;
        slot = tables(d, mode);
        d->n_events += 1.0;
        if (++events > COSIM_DRIVE_MAX_EVENTS && p < P) {
            /* chattering: the rest of the step with RK4 substeps of <= max_substep */
            double rest = ldexp((double)(P - p), -J_LEV) * (dt / n);
            int m = (int)ceil(rest / d->max_substep - 1e-9);
            if (m < 1) m = 1;
            for (j = 0; j < m; j++) rk4_substep(d, d->x, u_in, T0, g, rest / m);
            d->n_fallback += 1.0;
            return;
        }
    }
}

/* -- motor_winch: the drive with the line tension T [N] as a held input ---------------- */
static void winch_outputs(cosim_winch *k, double u_in) {
    const cosim_drive *d = &k->d;
    double beta = d->c[16], *o = k->out;
    o[0] = beta * d->x[2];
    o[1] = beta * d->x[3];
    o[2] = d->x[2];
    o[3] = d->x[3];
    o[4] = d->x[3] * d->n_s / RPM;
    o[5] = cosim_drive_target_speed(d, d->x[0], u_in);
    o[6] = d->x[4];
    o[8] = d->x[1];
    o[9] = d->x[0];
}

void cosim_winch_setup(cosim_winch *k, const cosim_motor_params *p, int exact) {
    memset(k, 0, sizeof *k);
    cosim_drive_setup(&k->d, p, p->J_m, 0.0, exact);
}

/* at rest: filter settled on the command, standstill, the holding current for the
 * tension T and the PI integrator that supplies it */
void cosim_winch_init(cosim_winch *k, double u, double T, double l_start) {
    cosim_drive *d = &k->d;
    double u_in = cosim_drive_clamp_input(d, u);
    d->x[0] = u_in;
    d->x[2] = l_start / d->c[16];
    d->x[3] = 0.0;
    d->x[4] = d->c[15] * T / d->c[14];
    d->x[1] = d->c[7] > 0 ? d->c[10] * d->x[4] / d->c[7] : 0.0;
    k->out[7] = d->c[10] * d->x[4];
    winch_outputs(k, u_in);
}

void cosim_winch_step(cosim_winch *k, double u, double T, double dt) {
    cosim_drive *d = &k->d;
    double u_in = cosim_drive_clamp_input(d, u), dx[5];
    cosim_drive_step(d, u_in, T, 0, dt);
    k->out[7] = cosim_drive_rhs(d, d->x, u_in, T, 0, dx);
    winch_outputs(k, u_in);
}

/* -- force_observer: the drive on the stiff-line rig with output injection --------------
 * T_s = k1 (x0 + l - z - y0) - m g = F0 - k1 z + kT theta; the residual
 * f_meas - (T_s + m beta dw/dt) is sampled at the start of the step and held
 * (cosim/models/observer.py). */
static double observer_tension(const cosim_observer *k, double z_meas, double th) {
    return k->F0 - k->k1 * z_meas + k->d.kT * th;
}

static double observer_dw(const cosim_observer *k, double T) {
    const cosim_drive *d = &k->d;
    return (-d->c[13] * d->x[3] + d->c[14] * d->x[4] - d->c[15] * T) / d->J;
}

static void observer_outputs(cosim_observer *k, double f_meas, double z_meas) {
    const cosim_drive *d = &k->d;
    double T = observer_tension(k, z_meas, d->x[2]), *o = k->out;
    o[0] = T;
    o[1] = T + k->mb * observer_dw(k, T);
    o[2] = f_meas - o[1];
    o[3] = d->c[16] * d->x[2];
    o[4] = d->x[3];
    o[5] = d->x[4];
    o[6] = d->x[2];
    o[7] = d->x[1];
    o[8] = d->x[0];
}

void cosim_observer_setup(cosim_observer *k, const cosim_motor_params *p, int exact,
                          double m, double k1, double y0, double x0, double g,
                          const double *K, double omega_o) {
    double kT, dflt[4];
    int j;
    memset(k, 0, sizeof *k);
    cosim_drive_setup(&k->d, p, p->J_m, 0.0, exact);
    /* the reflected mass on the shaft; kT: N per shaft radian */
    k->d.J = p->J_m + k->d.c[15] * m * k->d.c[16];
    k->d.kT = kT = k1 * k->d.c[16];
    k->k1 = k1;
    k->F0 = k1 * (x0 - y0) - m * g;
    k->mb = m * k->d.c[16];
    dflt[0] = 0.0; dflt[1] = omega_o / kT; dflt[2] = 0.0; dflt[3] = 0.0;
    for (j = 0; j < 4; j++) k->K[j] = isnan(K[j]) ? dflt[j] : K[j];
}

void cosim_observer_init(cosim_observer *k, double u, double f_meas, double z_meas,
                         int from_measurement, double l_start) {
    cosim_drive *d = &k->d;
    double u_in = cosim_drive_clamp_input(d, u), t_s;
    d->x[0] = u_in;
    d->x[3] = 0.0;
    /* at rest f_hat = kT theta + F0 - k1 z: solve for theta (bumpless start) */
    d->x[2] = from_measurement ? (f_meas - k->F0 + k->k1 * z_meas) / d->kT
                               : l_start / d->c[16];
    t_s = observer_tension(k, z_meas, d->x[2]);
    d->x[4] = d->c[15] * t_s / d->c[14];
    d->x[1] = d->c[7] > 0 ? d->c[10] * d->x[4] / d->c[7] : 0.0;
    observer_outputs(k, f_meas, z_meas);
}

void cosim_observer_step(cosim_observer *k, double u, double f_meas, double z_meas,
                         double dt) {
    cosim_drive *d = &k->d;
    double u_in = cosim_drive_clamp_input(d, u), T0 = k->F0 - k->k1 * z_meas, T, r, g[4];
    int j;
    T = T0 + d->kT * d->x[2];
    r = f_meas - (T + k->mb * observer_dw(k, T));
    for (j = 0; j < 4; j++) g[j] = k->K[j] * r;
    cosim_drive_step(d, u_in, T0, g, dt);
    observer_outputs(k, f_meas, z_meas);
}
