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
 * initialization by cosim_drive_prepare for the scenario's step, else on first use);
 * each piece is advanced, and its end's mode and switch-function values decide:
 * - a piece of level j <= COSIM_DRIVE_CERT (>= grid / 8) that ends in its mode is taken
 *   only if it is *certified*: the switch functions (ua_pi against +-u_supply,
 *   ua_pi - K_E w against +-R_a i_max, and in a limited mode K_E w against
 *   +-u_supply +- R_a i_max and the sign of e) cannot reach a threshold within it, each
 *   threshold cleared by the end certificate (the function on one side at both ends,
 *   farther than M h^2 / 8 from the threshold, M a bound on its second derivative
 *   c_k^T A e^{At} f over the piece), or by the range of c_k^T Gamma(t) f over the piece,
 *   or - for the threshold just crossed, right after a switch - by its mean slope
 *   c_k^T Gamma(t) f / t pointing away from it (all from per-level tables of extremes
 *   on 32 samples widened by 2 %); else the piece is halved; after a switch the walk
 *   tries grid / 2 first and grows the pieces after two taken at a level;
 * - a shorter piece is judged by its end: the mode there must be the piece's mode
 *   (a switch that is crossed and crossed back inside one piece of <= grid / 16, 2.5 us
 *   for the datasheet motor, i.e. < 0.12 rad of its fastest 46 000 rad/s mode, is not
 *   seen);
 * - a piece that ends in another mode brackets the switch.  A short bracket
 *   (<= grid / 16, judged by its end) or one certified to hold a single crossing (one
 *   function changes side, its slope c_k^T e^{At} f of one sign over the piece, all
 *   other thresholds cleared as above) is located at once (exact_switch): the cubic
 *   Hermite interpolant of the switch function between the bracket's ends aims, Newton
 *   steps on its exact value refine (the state there by a Taylor step of the mode's
 *   affine flow from the nearer end, cut below 2^-53 of the increment:
 *   taylor_advance) until the step is below 1e-9 unit (unit = grid / 2^10, 39 ns for
 *   the datasheet motor); the mode after the switch is the one the old mode's
 *   trajectory shows at the end of that unit, and the switch state is advanced there
 *   in the new mode.  A longer bracket is narrowed: the walk aims at the Hermite
 *   interpolant's crossing and takes pieces of >= grid / 16 up to it (each certified
 *   or judged as above: one that ends in the other mode is the new bracket, a target
 *   still in the old mode moves the aim past it).  tests/models/test_models_exact.py
 *   checks a located switch's state against the piecewise-exact solution (the switch
 *   time by bisection, the flows by scipy's expm) to 1e-12.
 * The target-speed switch needs no bound (w0 is affine in q, which relaxes
 * monotonically to the held u_in).  Accuracy against a DOP853 reference at rtol 1e-12:
 * tests/models/test_models_exact.py.  More than COSIM_DRIVE_MAX_EVENTS switches in one
 * step (chattering) finish the step with RK4 substeps (counted in n_fallback).  The
 * datasheet drive's current-limit cycle (~10 switches per ms in case 1) is not such a
 * chattering: its crossings are transversal (sliding_condition, counted in n_sliding,
 * never holds there), so its switches are the exact solution and are all located.  A
 * state that switches back within the unit of its switch (a sliding motion) counts as
 * a second switch there, so a sliding motion ends in the RK4 fallback.  The walk's own
 * arithmetic (the field as A x + b, Taylor steps) differs from mode_rhs's in rounding
 * only.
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
 * where branches on the state mispredict); and the values y of the switch functions
 * ua_pi, ua_pi - K_E w, K_E w, e at x, in the branch of the mode found (so they are
 * those of switch_values for a state known to be in that mode) */
static inline int mode_values(const double *c, const double *x, double u_in, double *y) {
    double q = x[0], xi = x[1], w = x[3], w0, e, ua_pi, ua, hi, lo, emf;
    int uk, fz, wm, up, dn;
    w0 = c[3] * (q + c[2] * (u_in - q));
    up = w0 > c[4];
    dn = w0 < -c[4];
    wm = up + 2 * dn;
    w0 = up ? c[4] : w0;
    w0 = dn ? -c[4] : w0;
    e = w0 * c[5] - w;
    ua_pi = c[6] * e + c[7] * xi;
    up = ua_pi > c[8];
    dn = ua_pi < -c[8];
    uk = up + 2 * dn;
    ua = up ? c[8] : ua_pi;
    ua = dn ? -c[8] : ua;
    emf = c[11] * w;
    hi = emf + c[9];
    lo = emf - c[9];
    up = ua > hi;
    dn = ua < lo;
    uk = up ? 3 : uk;
    uk = dn ? 4 : uk;
    ua = up ? hi : ua;
    ua = dn ? lo : ua;
    fz = (ua != ua_pi) & (e * (ua_pi - ua) > 0.0);
    y[0] = ua_pi;
    y[1] = ua_pi - emf;
    y[2] = emf;
    y[3] = e;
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
    double y[4];
    return mode_values(d->c, x, u_in, y);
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
    {
        expm_mat ab;
        double dg[5], nrm = 0.0;
        memcpy(ab, A, sizeof ab);
        expm_balance(ab, dg, 5);
        for (col = 0; col < 5; col++) {
            double cs = 0.0;
            for (r = 0; r < 5; r++) cs += fabs(ab[r][col]);
            if (cs > nrm) nrm = cs;
        }
        d->nu[s] = nrm;
        for (r = 0; r < 5; r++)
            for (col = 0; col < 5; col++) d->amat[s][5 * r + col] = A[r][col];
    }
    for (j = 0; j <= J_LEV; j++) {
        double len = ldexp(tau, -j);
        expm_gamma(A, len, P, G);
        for (r = 0; r < 5; r++)
            for (col = 0; col < 5; col++) d->gam[s][j][5 * r + col] = G[r][col];
        if (j > COSIM_DRIVE_CERT) continue;
        /* extremes of rows[k] Gamma(t), of its mean slope rows[k] Gamma(t) / t, its slope
         * rp(t) = rows[k] e^{At} and its curvature ra(t) = rows[k] A e^{At} on
         * COSIM_DRIVE_SAMPLES points of [0, len], by rg(t + h) = rg(t) + rp(t) Gamma(h),
         * rp(t + h) = rp(t) e^{Ah}, ra(t + h) = ra(t) e^{Ah}; widened by 2 % of their
         * range (covers the samples' miss of a peak: < 0.05 % of an oscillation of
         * < 0.06 rad per sample, the fastest mode at the coarsest level) */
        expm_gamma(A, len / COSIM_DRIVE_SAMPLES, Pd, Gd);
        for (k = 0; k < 4; k++) {
            double rp[5], rg[5] = {0, 0, 0, 0, 0}, nf[5], mx[5] = {0, 0, 0, 0, 0},
                   mn[5] = {0, 0, 0, 0, 0}, smx[5], smn[5], ra[5], cmx[5], cmn[5], dmx[5], dmn[5];
            memcpy(rp, rows[k], sizeof rp);
            memcpy(smx, rows[k], sizeof smx);  /* rows[k] Gamma(t) / t -> rows[k] at t = 0 */
            memcpy(smn, rows[k], sizeof smn);
            for (col = 0; col < 5; col++) {    /* ra(t) = rows[k] A e^{At}, from t = 0 */
                ra[col] = 0.0;
                for (r = 0; r < 5; r++) ra[col] += rows[k][r] * A[r][col];
            }
            memcpy(cmx, ra, sizeof cmx);
            memcpy(cmn, ra, sizeof cmn);
            memcpy(dmx, rows[k], sizeof dmx);  /* rows[k] e^{At} from t = 0 */
            memcpy(dmn, rows[k], sizeof dmn);
            for (q = 0; q < COSIM_DRIVE_SAMPLES; q++) {
                for (col = 0; col < 5; col++) {
                    double sg = 0.0, sp = 0.0;
                    for (r = 0; r < 5; r++) { sg += rp[r] * Gd[r][col]; sp += rp[r] * Pd[r][col]; }
                    rg[col] += sg;
                    nf[col] = sp;
                }
                memcpy(rp, nf, sizeof rp);
                for (col = 0; col < 5; col++) {
                    double sp = 0.0;
                    for (r = 0; r < 5; r++) sp += ra[r] * Pd[r][col];
                    nf[col] = sp;
                }
                memcpy(ra, nf, sizeof ra);
                for (col = 0; col < 5; col++) {
                    double sl = rg[col] / (len * (q + 1) / COSIM_DRIVE_SAMPLES);
                    if (rg[col] > mx[col]) mx[col] = rg[col];
                    if (rg[col] < mn[col]) mn[col] = rg[col];
                    if (sl > smx[col]) smx[col] = sl;
                    if (sl < smn[col]) smn[col] = sl;
                    if (ra[col] > cmx[col]) cmx[col] = ra[col];
                    if (ra[col] < cmn[col]) cmn[col] = ra[col];
                    if (rp[col] > dmx[col]) dmx[col] = rp[col];
                    if (rp[col] < dmn[col]) dmn[col] = rp[col];
                }
            }
            for (col = 0; col < 5; col++) {
                double w = 0.02 * (mx[col] - mn[col]), ws = 0.02 * (smx[col] - smn[col]),
                       wc = 0.02 * (cmx[col] - cmn[col]);
                d->ext[s][j][k][0][col] = mx[col] + w;
                d->ext[s][j][k][1][col] = mn[col] - w;
                d->slope[s][j][k][0][col] = smx[col] + ws;
                d->slope[s][j][k][1][col] = smn[col] - ws;
                d->cabs[s][j][k][col] = fabs(cmx[col] + wc) > fabs(cmn[col] - wc)
                                            ? fabs(cmx[col] + wc) : fabs(cmn[col] - wc);
                d->dext[s][j][k][0][col] = dmx[col] + 0.02 * (dmx[col] - dmn[col]);
                d->dext[s][j][k][1][col] = dmn[col] - 0.02 * (dmx[col] - dmn[col]);
            }
        }
    }
    d->built[mode] = 1;
    return s;
}

/* -- the exact step's walk ------------------------------------------------------------ */

/* values of the switch functions at x in the target-speed branch of `mode` */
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
 * K_E w: the four corners; e: 0), NTH[k] of function k; functions: how many functions
 * `mode` has (the last two only in a limited mode) */
static const int NTH[4] = {2, 2, 4, 1};

static void thresholds(const cosim_drive *d, double th[4][4]) {
    double us = d->c[8], ri = d->c[9];
    th[0][0] = us; th[0][1] = -us;
    th[1][0] = ri; th[1][1] = -ri;
    th[2][0] = us - ri; th[2][1] = us + ri; th[2][2] = -us - ri; th[2][3] = -us + ri;
    th[3][0] = 0.0;
}

static const signed char NF[30] = {2, 4, 4, 4, 4, 4, 4, 4, 4, 4, 2, 4, 4, 4, 4,
                                   4, 4, 4, 4, 4, 2, 4, 4, 4, 4, 4, 4, 4, 4, 4};

static inline int functions(int mode) {
    return NF[mode];
}

/* the walk's constants for one step: held inputs, thresholds, piece lengths */
typedef struct {
    const cosim_drive *d;
    double u_in, T0, g[4];
    double th[4][4];
    double aq;                          /* d(w0 [rad/s])/dq in the free target branch */
    double unit;                        /* grid / 2^J_LEV [s] */
    double hl[COSIM_DRIVE_CERT + 1];    /* lengths of the certified levels [s] */
    double rT, rJ, rL;                  /* 1 / Tp1, 1 / J, 1 / L_a */
} walk;

static const signed char UK[30] = {0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1, 2, 3, 4,
                                   0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1, 2, 3, 4};

/* the field of `mode` at x (mode_rhs with the divisions by constants as products by
 * their reciprocals: the walk's own arithmetic, not the RK4 path's) */
static inline void field(const walk *wk, int mode, const double *x, double *f) {
    const double *c = wk->d->c;
    double q = x[0], xi = x[1], w = x[3], i = x[4], w0, e, ua, emf;
    int uk = UK[mode], wm = mode / 10;
    w0 = wm == 0 ? c[3] * (q + c[2] * (wk->u_in - q)) : (wm == 1 ? c[4] : -c[4]);
    e = w0 * c[5] - w;
    emf = c[11] * w;
    ua = uk == 0 ? c[6] * e + c[7] * xi
                 : (uk == 1 ? c[8] : (uk == 2 ? -c[8] : (uk == 3 ? emf + c[9] : emf - c[9])));
    f[0] = (wk->u_in - q) * wk->rT;
    f[1] = (mode / 5) % 2 ? wk->g[0] : e + wk->g[0];
    f[2] = w + wk->g[1];
    f[3] = (-c[13] * w + c[14] * i - c[15] * (wk->T0 + wk->d->kT * x[2])) * wk->rJ + wk->g[2];
    f[4] = (ua - c[10] * i - emf) * wk->rL + wk->g[3];
}

/* f = A x + b: the field of a mode from its matrix (amat, of mode_matrix's sparsity: see
 * taylor_advance) and its offset b = field(0) */
static inline void afield(const double *A, const double *b, const double *x, double *f) {
    f[0] = A[0] * x[0] + b[0];
    f[1] = A[5] * x[0] + A[8] * x[3] + b[1];
    f[2] = A[13] * x[3] + b[2];
    f[3] = A[17] * x[2] + A[18] * x[3] + A[19] * x[4] + b[3];
    f[4] = A[20] * x[0] + A[21] * x[1] + A[23] * x[3] + A[24] * x[4] + b[4];
}

/* the slopes c_k^T f of the switch functions for the field f of `mode` */
static inline void switch_slopes(const walk *wk, int mode, const double *f, double *s) {
    const double *c = wk->d->c;
    double de = (mode / 10 == 0 ? wk->aq * f[0] : 0.0) - f[3];
    s[0] = c[6] * de + c[7] * f[1];
    s[2] = c[11] * f[3];
    s[1] = s[0] - s[2];
    s[3] = de;
}

/* the range [lo, hi] of sum_col f[col] v[col] over v[col] in [mn[col], mx[col]]
 * (written with min/max: branches on the signs of f mispredict) */
static inline void bound(const double *mx, const double *mn, const double *f, double *lo,
                         double *hi) {
    double a = 0.0, b = 0.0;
    int col;
    for (col = 0; col < 5; col++) {
        double u = f[col] * mx[col], v = f[col] * mn[col], big = u > v ? u : v,
               small = u < v ? u : v;
        a += big;
        b += small;
    }
    *hi = a;
    *lo = b;
}

/* 1 if no switch function of `mode` can reach a threshold over the piece of length
 * h <= grid / 2^j from x (values y, field f) to its end (values y1), each threshold
 * cleared one of three ways, with the tables of level j (their extremes over
 * [0, grid / 2^j] bound those over [0, h]):
 * - the end certificate: y_k is on the same side at both ends, farther from the
 *   threshold than M h^2 / 8 at each, with M the bound of |y_k''(t)| =
 *   |c_k^T A e^{At} f| over the piece (sum_col |f_col| max_t |(c_k^T A e^{At})_col|, from
 *   the table cabs): y_k lies above the chord between its ends less
 *   M t (h - t) / 2 <= M h^2 / 8, so it cannot reach the threshold - this clears a piece
 *   that ends short of a threshold it approaches;
 * - the range of y_k(t) - y_k(0) = c_k^T Gamma(t) f, bounded by the sum of the signed
 *   extremes of its table, keeps y_k off the threshold;
 * - y_k starts strictly on one side and its mean slope since the start,
 *   c_k^T Gamma(t) f / t (bounded the same way from its own table), points away from
 *   the threshold over the whole piece - this clears the threshold just crossed, right
 *   after a switch, where the range includes it.
 * With `single` (a piece that ends in another mode): 2 if one function alone changes
 * side, monotonically - its slope c_k^T e^{At} f, bounded by the signed extremes of its
 * table (dext), keeps one sign over the piece, so it crosses each threshold between
 * its end values once, the nearest first - and all other thresholds are cleared as
 * above.  0 otherwise.
 * (The target-speed switch needs no bound: w0 is affine in q, which relaxes
 * monotonically to the held u_in, so the piece's end shows it.) */
static int certified_full(const walk *wk, int slot, int j, double h, int mode,
                          const double *y, const double *f, const double *y1, int single) {
    const cosim_drive *d = wk->d;
    const double (*ca)[5] = d->cabs[slot][j];
    double q8 = 0.125 * h * h, af0 = fabs(f[0]), af1 = fabs(f[1]),
           af2 = fabs(f[2]), af3 = fabs(f[3]), af4 = fabs(f[4]);
    int k, t, nf = functions(mode), crossed = 0;
    for (k = 0; k < nf; k++) {
        double lo, hi, slo = 0.0, shi = 0.0,
               M = af0 * ca[k][0] + af1 * ca[k][1] + af2 * ca[k][2] + af3 * ca[k][3]
                   + af4 * ca[k][4], margin = q8 * M,
               L = (y[k] < y1[k] ? y[k] : y1[k]) - margin,
               U = (y[k] < y1[k] ? y1[k] : y[k]) + margin;
        int ranged = 0, sloped = 0;
        for (t = 0; t < NTH[k]; t++) {
            double th = wk->th[k][t], a;
            if (th < L || th > U) continue;   /* the end certificate */
            a = y[k] - th;
            if (single && a * (y1[k] - th) < 0.0) {   /* a monotone function's crossing */
                double dlo, dhi;
                if (crossed == k + 1) continue;
                if (crossed) return 0;
                bound(d->dext[slot][j][k][0], d->dext[slot][j][k][1], f, &dlo, &dhi);
                if (!(dlo > 0.0 || dhi < 0.0)) return 0;
                crossed = k + 1;
                continue;
            }
            if (!ranged) {
                bound(d->ext[slot][j][k][0], d->ext[slot][j][k][1], f, &lo, &hi);
                lo += y[k];
                hi += y[k];
                ranged = 1;
            }
            if (lo > th || hi < th) continue;
            if (!sloped) {
                bound(d->slope[slot][j][k][0], d->slope[slot][j][k][1], f, &slo, &shi);
                sloped = 1;
            }
            if ((a > 0.0 && slo > 0.0) || (a < 0.0 && shi < 0.0)) continue;
            return 0;
        }
    }
    return crossed ? 2 : 1;
}

/* certified_full without the single crossing: the end certificate for all thresholds at
 * once (branch-free: the common case is a piece that ends short of every threshold), the
 * range and mean-slope bounds for those it leaves */
static inline int certified(const walk *wk, int slot, int j, double h, int mode,
                            const double *y, const double *f, const double *y1) {
    const cosim_drive *d = wk->d;
    const double (*ca)[5] = d->cabs[slot][j];
    const double (*th)[4] = wk->th;
    double q8 = 0.125 * h * h, af0 = fabs(f[0]), af1 = fabs(f[1]), af2 = fabs(f[2]),
           af3 = fabs(f[3]), af4 = fabs(f[4]), L[4], U[4];
    int k, t, fail[4], nf = functions(mode);
    for (k = 0; k < nf; k++) {
        double m = q8 * (af0 * ca[k][0] + af1 * ca[k][1] + af2 * ca[k][2] + af3 * ca[k][3]
                         + af4 * ca[k][4]);
        double y0 = y[k], ye = y1[k], small = y0 < ye ? y0 : ye, big = y0 > ye ? y0 : ye;
        L[k] = small - m;
        U[k] = big + m;
    }
    fail[0] = (th[0][0] >= L[0] && th[0][0] <= U[0]) | (th[0][1] >= L[0] && th[0][1] <= U[0]) << 1;
    fail[1] = (th[1][0] >= L[1] && th[1][0] <= U[1]) | (th[1][1] >= L[1] && th[1][1] <= U[1]) << 1;
    fail[2] = fail[3] = 0;
    if (nf == 4) {
        fail[2] = (th[2][0] >= L[2] && th[2][0] <= U[2])
                  | (th[2][1] >= L[2] && th[2][1] <= U[2]) << 1
                  | (th[2][2] >= L[2] && th[2][2] <= U[2]) << 2
                  | (th[2][3] >= L[2] && th[2][3] <= U[2]) << 3;
        fail[3] = th[3][0] >= L[3] && th[3][0] <= U[3];
    }
    if (!(fail[0] | fail[1] | fail[2] | fail[3])) return 1;
    for (k = 0; k < nf; k++) {
        double lo, hi, slo, shi;
        if (!fail[k]) continue;
        bound(d->ext[slot][j][k][0], d->ext[slot][j][k][1], f, &lo, &hi);
        lo += y[k];
        hi += y[k];
        bound(d->slope[slot][j][k][0], d->slope[slot][j][k][1], f, &slo, &shi);
        for (t = 0; t < NTH[k]; t++) {
            double a = y[k] - th[k][t];
            if (!(fail[k] >> t & 1) || lo > th[k][t] || hi < th[k][t]) continue;
            if ((a > 0.0 && slo > 0.0) || (a < 0.0 && shi < 0.0)) continue;
            return 0;
        }
    }
    return 1;
}

/* where in [0, 1] along a bracket of h [s] the first switch function of `mode` that
 * changes side crosses its threshold, by the cubic Hermite interpolant of its values
 * (y0, y1) and slopes (fields f0, f1) at the ends, `iters` safeguarded Newton steps from
 * the chord's crossing; *kk, *thk: that function and threshold (-1 and 0.5 if none
 * changed side: the target-speed switch) */
static double hermite_fraction(const walk *wk, int mode, const double *y0, const double *f0,
                               const double *y1, const double *f1, double h, int iters,
                               int *kk, double *thk) {
    double s0[4], s1[4], phi = 2.0;
    int k, t, it, nf = functions(mode);
    *kk = -1;
    *thk = 0.0;
    switch_slopes(wk, mode, f0, s0);
    switch_slopes(wk, mode, f1, s1);
    for (k = 0; k < nf; k++)
        for (t = 0; t < NTH[k]; t++) {
            double a = y0[k] - wk->th[k][t], b = y1[k] - wk->th[k][t], m0 = h * s0[k],
                   m1 = h * s1[k], lo = 0.0, hi = 1.0, x, c2, c3;
            if (!(a * b <= 0.0 && a != b)) continue;
            x = a / (a - b);
            /* H(x) = a h00 + m0 h10 + b h01 + m1 h11 = a + m0 x + c2 x^2 + c3 x^3 */
            c2 = 3.0 * (b - a) - 2.0 * m0 - m1;
            c3 = 2.0 * (a - b) + m0 + m1;
            for (it = 0; it < iters; it++) {
                double H = a + x * (m0 + x * (c2 + x * c3)),
                       dH = m0 + x * (2.0 * c2 + x * 3.0 * c3), xn;
                if ((H > 0.0) == (a > 0.0)) lo = x; else hi = x;
                xn = dH != 0.0 ? x - H / dH : 0.5 * (lo + hi);
                x = xn > lo && xn < hi ? xn : 0.5 * (lo + hi);
            }
            if (x < phi) { phi = x; *kk = k; *thk = wk->th[k][t]; }
        }
    return phi <= 1.0 ? phi : 0.5;
}

/* 1 / (k + 1) */
static const double RECIP[24] = {
    1.0, 1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 5, 1.0 / 6, 1.0 / 7, 1.0 / 8, 1.0 / 9, 1.0 / 10,
    1.0 / 11, 1.0 / 12, 1.0 / 13, 1.0 / 14, 1.0 / 15, 1.0 / 16, 1.0 / 17, 1.0 / 18,
    1.0 / 19, 1.0 / 20, 1.0 / 21, 1.0 / 22, 1.0 / 23, 1.0 / 24};

/* out = x + Gamma(tau) f in the mode of table slot, by its Taylor series
 * sum_k tau^(k+1) A^k f / (k+1)!, for the parts of a located switch's bracket; in m
 * equal substeps with nu tau / m <= 1/2 (nu: the balanced matrix's 1-norm; the field is
 * affine, f(x') = f(x) + A (x' - x)), each series cut at the first term whose bound in
 * the balanced norm, h |f| (nu h)^k / (k+1)!, is below 2^-53 h |f| (so the tail is below
 * 2^-52 h |f|).  A's sparsity is that of every mode (mode_matrix): rows
 * q: q; xi: q, w; theta: w; w: theta, w, i; i: q, xi, w, i. */
static void taylor_advance(const cosim_drive *d, int slot, double tau, const double *x,
                           const double *f, double *out) {
    const double *A = d->amat[slot];
    double nt = d->nu[slot] * fabs(tau), h = tau, f0 = f[0], f1 = f[1], f2 = f[2], f3 = f[3],
           f4 = f[4], x0 = x[0], x1 = x[1], x2 = x[2], x3 = x[3], x4 = x[4];
    int k, m = 1, sub;
    if (nt > 0.5) {
        m = (int)ceil(2.0 * nt);
        h = tau / m;
        nt = d->nu[slot] * fabs(h);
    }
    for (sub = 0; sub < m; sub++) {
        double bnd = 1.0, w0 = h * f0, w1 = h * f1, w2 = h * f2, w3 = h * f3, w4 = h * f4,
               o0 = w0, o1 = w1, o2 = w2, o3 = w3, o4 = w4;
        for (k = 1; k < 24; k++) {
            double c = h * RECIP[k], v0, v1, v2, v3, v4;
            bnd *= nt * RECIP[k];
            if (bnd < 1.1102230246251565e-16) break;        /* 2^-53 */
            v0 = c * (A[0] * w0);
            v1 = c * (A[5] * w0 + A[8] * w3);
            v2 = c * (A[13] * w3);
            v3 = c * (A[17] * w2 + A[18] * w3 + A[19] * w4);
            v4 = c * (A[20] * w0 + A[21] * w1 + A[23] * w3 + A[24] * w4);
            w0 = v0; w1 = v1; w2 = v2; w3 = v3; w4 = v4;
            o0 += v0; o1 += v1; o2 += v2; o3 += v3; o4 += v4;
        }
        if (sub + 1 < m) {                    /* the field at the substep's end */
            f0 += A[0] * o0;
            f1 += A[5] * o0 + A[8] * o3;
            f2 += A[13] * o3;
            f3 += A[17] * o2 + A[18] * o3 + A[19] * o4;
            f4 += A[20] * o0 + A[21] * o1 + A[23] * o3 + A[24] * o4;
        }
        x0 += o0; x1 += o1; x2 += o2; x3 += o3; x4 += o4;
    }
    out[0] = x0; out[1] = x1; out[2] = x2; out[3] = x3; out[4] = x4;
}

/* x <- x + G f */
static inline void advance(const double *G, const double *x, const double *f, double *out) {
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


/* the switch in the bracket [p, p + span] units from x (field f, values y) whose end
 * (this mode's trajectory) has values yr, field fr: a bracket of <= grid / 2^(CERT + 1),
 * judged by its end, or one certified to hold a single crossing (certified: 2).  The
 * switch time tau: the cubic Hermite interpolant's crossing of the switch function that
 * changed side, refined by Newton steps on its exact value (the state there by this
 * mode's Taylor step, taylor_advance, from the nearer end of the bracket) until the step is below 1e-9 units; the mode
 * after it (*m2) is the one this mode's trajectory shows at the end of the unit that
 * holds tau (to first order from the switch: the mode, not the state), and the state is
 * advanced from the switch to that unit's end in the new mode.  Returns the units taken, to that unit's end; *m2 = mode if that end shows no
 * switch (the aim was early: x is then this mode's state there, and the walk goes on
 * locating from it) */
static long long exact_switch(cosim_drive *d, const walk *wk, int mode, int slot,
                              const double *bm, const double *f, const double *y,
                              const double *xr, const double *yr, const double *fr,
                              long long span, int *m2, double *bn) {
    double xs[5], fs[5], xo[5], fn[5], ys[4], ds[4], thk, tau, dl, h = wk->unit * span;
    double *x = d->x;
    const double *A = d->amat[slot], zero[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    int ns;
    int k, it, mn;
    long long u;
    tau = hermite_fraction(wk, mode, y, f, yr, fr, h, 2, &k, &thk) * h;
    if (tau <= 0.5 * h) taylor_advance(d, slot, tau, x, f, xs);   /* from the nearer end */
    else taylor_advance(d, slot, tau - h, xr, fr, xs);
    afield(A, bm, xs, fs);
    for (it = 0; it < 4 && k >= 0; it++) {            /* Newton on y_k(t) = thk */
        double dt;
        switch_values(d, mode, xs, wk->u_in, ys);
        switch_slopes(wk, mode, fs, ds);
        if (ds[k] == 0.0) break;
        dt = (thk - ys[k]) / ds[k];
        if (tau + dt < 0.0) dt = -tau;
        if (tau + dt > h) dt = h - tau;
        if (fabs(dt) < 1e-9 * wk->unit) break;
        taylor_advance(d, slot, dt, xs, fs, xo);
        memcpy(xs, xo, sizeof xo);
        tau += dt;
        afield(A, bm, xs, fs);
    }
    u = (long long)(tau / wk->unit) + 1;
    if (u > span) u = span;
    dl = wk->unit * (double)u - tau;
    for (it = 0; it < 5; it++) xo[it] = xs[it] + dl * fs[it];   /* (to first order) */
    *m2 = mn = mode_values(d->c, xo, wk->u_in, ys);
    if (mn == mode) {
        taylor_advance(d, slot, dl, xs, fs, x);
        return u;
    }
    ns = tables(d, mn);
    field(wk, mn, zero, bn);                  /* the new mode's field: A x + bn */
    afield(d->amat[ns], bn, xs, fn);
    taylor_advance(d, ns, dl, xs, fn, x);
    d->n_sliding += sliding_condition(d, mode, mn, fs, fn);
    return u;
}

void cosim_drive_step(cosim_drive *d, double u_in, double T0, const double *g, double dt) {
    int n = grid_intervals(d, dt), j, lvl = 0, mode, m2, slot, events = 0;
    int locating = 0, retarget = 0, streak = 0, cap = 0, single = 0;
    long long p = 0, P, piece, pr = 0, tgt = 0;
    const long long SHORT = 1LL << (J_LEV - COSIM_DRIVE_CERT - 1);
    double f[5], y[4], xn[5], xr[5], fr[5], yr[4], yn[4], bm[5], bn[5], *x = d->x;
    const double zero[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    walk wk;
    d->n_steps += 1.0;
    if (!d->exact) {
        for (j = 0; j < n; j++) rk4_substep(d, d->x, u_in, T0, g, dt / n);
        return;
    }
    set_grid(d, dt, n);
    wk.d = d;
    wk.u_in = u_in;
    wk.T0 = T0;
    for (j = 0; j < 4; j++) wk.g[j] = g ? g[j] : 0.0;
    thresholds(d, wk.th);
    wk.aq = d->c[3] * (1.0 - d->c[2]) * d->c[5];
    wk.unit = ldexp(dt / n, -J_LEV);
    for (j = 0; j <= COSIM_DRIVE_CERT; j++) wk.hl[j] = wk.unit * (double)(1 << (J_LEV - j));
    wk.rT = 1.0 / d->c[1];
    wk.rJ = 1.0 / d->J;
    wk.rL = 1.0 / d->c[12];
    /* time in units of grid / 2^J_LEV; a piece of level j is grid / 2^j */
    P = (long long)n << J_LEV;
    mode = mode_values(d->c, x, u_in, y);
    slot = tables(d, mode);
    field(&wk, mode, zero, bm);               /* the mode's field: A x + bm */
    afield(d->amat[slot], bm, x, f);
    while (p < P) {
        if (locating && retarget) {
            long long span = pr - p, k;
            int kk;
            double thk;
            retarget = 0;
            cap = 0;
            if (span <= 0) {                  /* rounding moved the switch: walk on */
                locating = 0;
                lvl = COSIM_DRIVE_CERT + 1;
            } else if (span <= SHORT || single) {   /* locate the switch */
                p += exact_switch(d, &wk, mode, slot, bm, f, y, xr, yr, fr, span, &m2, bn);
                d->n_pieces += 1.0;
                if (m2 == mode) {             /* no switch yet: locate on from here */
                    mode_values(d->c, x, u_in, y);
                    afield(d->amat[slot], bm, x, f);
                    retarget = 1;
                    continue;
                }
                lvl = 1;       /* from here the crossed threshold is cleared by the slope */
                locating = 0;
                d->n_events += 1.0;
                /* the state at the unit's end shows the new mode, unless it switched back
                 * within the unit (a sliding motion): then it goes on in the mode it
                 * shows, a second switch in this unit */
                mode = mode_values(d->c, x, u_in, y);
                slot = tables(d, mode);
                if (mode == m2) memcpy(bm, bn, sizeof bm);
                else field(&wk, mode, zero, bm);
                afield(d->amat[slot], bm, x, f);
                if (mode != m2) {
                    double f2[5];
                    field(&wk, m2, x, f2);
                    d->n_sliding += sliding_condition(d, m2, mode, f2, f);
                    d->n_events += 1.0;
                    ++events;
                }
                if (++events > COSIM_DRIVE_MAX_EVENTS && p < P) {
                    /* chattering: the rest of the step with RK4 substeps of <= max_substep */
                    double rest = ldexp((double)(P - p), -J_LEV) * (dt / n);
                    int m = (int)ceil(rest / d->max_substep - 1e-9);
                    if (m < 1) m = 1;
                    for (j = 0; j < m; j++) rk4_substep(d, d->x, u_in, T0, g, rest / m);
                    d->n_fallback += 1.0;
                    return;
                }
                continue;
            } else {
                /* a long bracket: aim at the unit where the cubic Hermite interpolant of
                 * the switch function between here and the bracket's end xr (at pr, in
                 * this mode's trajectory) crosses its threshold, in pieces of at least
                 * SHORT units up to it, so that the next bracket is short */
                k = (long long)(hermite_fraction(&wk, mode, y, f, yr, fr,
                                                 wk.unit * (double)span, 2, &kk, &thk)
                                * (double)span);
                tgt = p + (k < span ? k : span - 1);
            }
        }
        if (locating) {      /* the largest piece up to the target, at least SHORT units */
            long long room = tgt - p > SHORT ? tgt - p : SHORT;
            for (j = cap; (piece = 1LL << (J_LEV - j)) > room && j < J_LEV; j++)
                ;
        } else {
            j = lvl;
            while ((piece = 1LL << (J_LEV - j)) > P - p) j++;   /* the step's last pieces */
        }
        d->n_pieces += 1.0;
        advance(d->gam[slot][j], x, f, xn);
        m2 = mode_values(d->c, xn, u_in, yn);
        if (m2 == mode) {
            /* a piece below grid / 2^COSIM_DRIVE_CERT is judged by its end alone; a
             * longer one must be certified, else it is halved */
            if (j <= COSIM_DRIVE_CERT && !certified(&wk, slot, j, wk.hl[j], mode, y, f, yn)) {
                if (locating) cap = j + 1;
                else lvl = j + 1;
                streak = 0;
                continue;
            }
            memcpy(x, xn, sizeof xn);         /* no switch in this piece: take it */
            memcpy(y, yn, sizeof yn);
            afield(d->amat[slot], bm, x, f);
            p += piece;
            /* locating: past the target unit, the switch is later - aim again;
             * otherwise grow the pieces */
            if (locating) { retarget = p > tgt; single = 0; }
            else if (++streak >= 2) { lvl = j > 0 ? j - 1 : 0; streak = 0; }
            else lvl = j;
            continue;
        }
        /* the end is in another mode: a bracket; one of a certified length that holds
         * a single crossing is located at once, as a short one */
        streak = 0;
        locating = retarget = 1;
        pr = p + piece;
        memcpy(xr, xn, sizeof xn);
        switch_values(d, mode, xr, u_in, yr);
        afield(d->amat[slot], bm, xr, fr);
        single = 0;
        if (j <= COSIM_DRIVE_CERT)
            single = certified_full(&wk, slot, j, wk.hl[j], mode, y, f, yr, 1) == 2;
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
