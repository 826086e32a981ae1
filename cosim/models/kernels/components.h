/* Compiled steps (cstep.h) of the components whose physics kernels are drive.c and
 * vessel.c: each unpacks its value block, calls the kernel's step and packs the outputs.
 * Block layouts (slot: variable), as the components' CStep.index says:
 *   motor_winch    (ctx cosim_winch):    0 u, 1 T | 2.. l_w v_w theta w speed w0 i u_a xi q
 *   heave_vessel   (ctx cosim_vessel):   0 z_osc, 1 l_w, 2 v_w | 3.. x v T f_spring slack
 *   force_observer (ctx cosim_observer): 0 u, 1 f_meas, 2 z_meas | 3.. f_hat f_pred f_tilde
 *                                        l_hat w_hat i_hat theta_hat xi_hat q_hat */
#ifndef COSIM_COMPONENTS_H
#define COSIM_COMPONENTS_H

void cosim_winch_cstep(void *ctx, double *v, double t, double dt);
void cosim_vessel_cstep(void *ctx, double *v, double t, double dt);
void cosim_observer_cstep(void *ctx, double *v, double t, double dt);

#endif
