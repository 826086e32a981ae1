/* force_controller kernel: the discrete PID from force error to the winch's voltage
 * (equations, anti-windup, manual mode and signs: cosim/models/controller.py).  Block:
 * 0 f_ref [N], 1 f_fb [N], 2 enable, 3 u_manual [V], 4 u_ff [V], 5 kp [V/N],
 * 6 ki [V/(N s)], 7 kd [V s/N] (read) | 8 integral [V], 9 d_term [V], 10 u [V] (read and
 * written: the state) | 11 e [N], 12 u_pid [V] (written). */
#ifndef COSIM_FORCE_CONTROLLER_H
#define COSIM_FORCE_CONTROLLER_H

typedef struct {
    double td_filter, tu_filter;  /* derivative and output filter time constants [s] */
    double u_max, u_start;        /* output limit (+-) and bumpless start value [V] */
    double y_prev;                /* the previous step's f_fb [N] (derivative) */
} cosim_force_controller;

/* initialization: bumpless start (see controller.py) */
void cosim_force_controller_init(void *ctx, double *v);
/* cstep.h: one PID update at t + dt with the block's inputs */
void cosim_force_controller_cstep(void *ctx, double *v, double t, double dt);

#endif
