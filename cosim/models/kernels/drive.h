/* Motor-winch drive kernel: the one source of the drive/motor physics (MODELS.md section 4),
 * used by the native components motor_winch and force_observer (through cffi) and linked
 * into the motor_winch FMU.  Equations, units and signs: cosim/models/drive.py.
 * States x = [q (V), xi (rad), theta (rad), w (rad/s), i (A)] of the modelled shaft.
 * Array sizes are literals (this header is also read by cffi's cdef; the #defines give
 * them names for C). */
#ifndef COSIM_DRIVE_H
#define COSIM_DRIVE_H

#define COSIM_DRIVE_LEVELS 11   /* dyadic levels of the event search: grid / 2^10 */
#define COSIM_DRIVE_MODES 30    /* modes (see cosim_drive_mode), each with its step tables */
#define COSIM_DRIVE_CERT 3        /* pieces down to grid / 2^3 are certified free of switches */
#define COSIM_DRIVE_SAMPLES 32    /* samples per piece for the extremes of the switch functions */
#define COSIM_DRIVE_MAX_EVENTS 64  /* switching instants per step before the RK4 fallback */

typedef struct {
    double R_a, K_E, K_f, L_a, K_T, J_m, gear_ratio, gear_efficiency, shaft_ratio, i_max,
        drive_kp, drive_ki, max_substep, Kp_target, Tp1, Tz, u_max, w_max, u_supply, r;
} cosim_motor_params;

typedef struct {
    /* constants: u_max, Tp1, Tz/Tp1, Kp_target, w_max, rpm_s, kp, ki, u_supply,
     * R_a i_max, R_a, K_E, L_a, K_f, K_T, tau_per_N, beta (line m per shaft rad) */
    double c[17];
    double n_s;               /* motor turns per modelled-shaft turn */
    double J;                 /* inertia on the modelled shaft [kg m2] */
    double kT;                /* tension slope T = T0 + kT theta [N/rad] */
    double max_substep;       /* RK4 substep / event-search grid interval [s] */
    int exact;                /* 1: exact piecewise-linear step, 0: RK4 substeps */
    double x[5];              /* q, xi, theta, w, i */
    double n_steps, n_events, n_fallback, n_pieces, n_tables;   /* statistics */
    /* located switches between a limited mode with the integrator frozen and the PI
     * mode at which Filippov's sliding condition held (both fields point into the
     * switching surface): see sliding_condition in drive.c */
    double n_sliding;
    double grid_dt;           /* step size the tables are for (0: none) */
    int grid_n;               /* grid intervals per step */
    int built[30];            /* 1 if the mode's tables are built for grid_dt */
    double gam[30][11][25];   /* Gamma(grid / 2^j) of each mode, row-major */
    /* extremes over 0 <= tau <= grid / 2^j of c_k^T Gamma(tau) for the switch functions
     * c_k (ua_pi, ua_pi - K_E w, K_E w, e): [mode][j][k][max, min][5] */
    double ext[30][4][4][2][5];
    /* the same for the mean slope c_k^T Gamma(t) / t over 0 < t <= grid / 2^j */
    double slope[30][4][4][2][5];
    /* max over 0 <= t <= grid / 2^j of |c_k^T A e^{At}| (the second derivative of the
     * switch function per unit field), per component: the end certificate of a piece
     * (drive.c) [mode][j][k][5] */
    double cabs[30][4][4][5];
    /* extremes over 0 <= t <= grid / 2^j of c_k^T e^{At} (the switch function's slope per
     * unit field): a bracket's single-crossing certificate [mode][j][k][max, min][5] */
    double dext[30][4][4][2][5];
    /* the matrix A of each mode (row-major: the walk's field A x + b) and nu, the 1-norm
     * of its balanced form (expm_balance): the Taylor steps of a located switch
     * (drive.c) */
    double amat[30][25];
    double nu[30];
} cosim_drive;

typedef struct {
    cosim_drive d;
    /* l_w [m], v_w [m/s], theta [rad], w [rad/s], speed [rpm], w0 [rpm], i [A], u_a [V],
     * xi [rad], q [V]: the variables of motor_winch in this order */
    double out[10];
} cosim_winch;

typedef struct {
    cosim_drive d;
    double k1, F0, mb, K[4];
    /* f_hat, f_pred, f_tilde [N], l_hat [m], w_hat [rad/s], i_hat [A], theta_hat [rad],
     * xi_hat [rad], q_hat [V] */
    double out[9];
} cosim_observer;

void cosim_drive_setup(cosim_drive *d, const cosim_motor_params *p, double J, double kT,
                       int exact);
double cosim_drive_clamp_input(const cosim_drive *d, double u);
double cosim_drive_target_speed(const cosim_drive *d, double q, double u_in);
double cosim_drive_rhs(const cosim_drive *d, const double *x, double u_in, double T0,
                       const double *inj, double *dx);
int cosim_drive_mode(const cosim_drive *d, const double *x, double u_in);
void cosim_drive_step(cosim_drive *d, double u_in, double T0, const double *inj, double dt);
/* build the step tables of every reachable mode for steps of dt [s] (at initialization,
 * so that no do_step of that size computes a matrix exponential) */
void cosim_drive_prepare(cosim_drive *d, double dt);
/* for tests: the matrix A (25, row-major) of a mode and its Gamma(tau) */
void cosim_drive_matrix(const cosim_drive *d, int mode, double *A);
void cosim_drive_gamma(const cosim_drive *d, int mode, double tau, double *G);

void cosim_winch_setup(cosim_winch *k, const cosim_motor_params *p, int exact);
void cosim_winch_init(cosim_winch *k, double u, double T, double l_start);
void cosim_winch_step(cosim_winch *k, double u, double T, double dt);

void cosim_observer_setup(cosim_observer *k, const cosim_motor_params *p, int exact,
                          double m, double k1, double y0, double x0, double g,
                          const double *K, double omega_o);
void cosim_observer_init(cosim_observer *k, double u, double f_meas, double z_meas,
                         int from_measurement, double l_start);
void cosim_observer_step(cosim_observer *k, double u, double f_meas, double z_meas,
                         double dt);

#endif
