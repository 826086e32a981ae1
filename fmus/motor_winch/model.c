/* motor_winch FMU: the interface (parameter sets, checks) around the drive kernel
 * cosim/models/kernels/drive.c - the same C source the native component
 * cosim.models.winch.MotorWinch calls, so the two forms are one model.
 * The kernel struct (state, constants, step tables) lives in the hidden states s[]. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "cosim_model.h"
#include "drive.h"

#define K ((cosim_winch *)m->s)
/* the kernel struct must fit in the hidden states (n_states in fmu.json) */
typedef char kernel_fits_in_states[sizeof(cosim_winch) <= sizeof(double) * N_STATES ? 1 : -1];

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

static void outputs(ModelData *m) {
    const double *o = K->out;
    V(l_w) = o[0]; V(v_w) = o[1]; V(theta) = o[2]; V(w) = o[3]; V(speed) = o[4];
    V(w0) = o[5]; V(i) = o[6]; V(u_a) = o[7]; V(xi) = o[8]; V(q) = o[9];
}

int model_initialize(ModelData *m) {
    cosim_motor_params p;
    if (resolve(m)) return 1;
    p.R_a = V(R_a); p.K_E = V(K_E); p.K_f = V(K_f); p.L_a = V(L_a); p.K_T = V(K_T);
    p.J_m = V(J_m); p.gear_ratio = V(gear_ratio); p.gear_efficiency = V(gear_efficiency);
    p.shaft_ratio = V(shaft_ratio); p.i_max = V(i_max); p.drive_kp = V(drive_kp);
    p.drive_ki = V(drive_ki); p.max_substep = V(max_substep); p.Kp_target = V(Kp_target);
    p.Tp1 = V(Tp1); p.Tz = V(Tz); p.u_max = V(u_max); p.w_max = V(w_max);
    p.u_supply = V(u_supply); p.r = V(r);
    cosim_winch_setup(K, &p, strcmp(S(integrator), "exact") == 0);
    cosim_winch_init(K, V(u), V(T), V(l_start));
#ifdef DEFAULT_STEP
    cosim_drive_prepare(&K->d, DEFAULT_STEP);  /* the exact-step tables, not in doStep */
#endif
    outputs(m);
    return 0;
}

int model_step(ModelData *m, double t, double dt) {
    (void)t;
    cosim_winch_step(K, V(u), V(T), dt);
    outputs(m);
    return 0;
}
