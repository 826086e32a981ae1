/* Heave-vessel kernel: the rig's spring, (optional) mass and elastic tension-only line
 * (MODELS.md section 4), the one source used by the native heave_vessel (through cffi)
 * and the heave_vessel FMU.  Geometry and signs: cosim/models/vessel.py (positions
 * positive downward from the roof [m], forces [N], tension positive). */
#ifndef COSIM_VESSEL_H
#define COSIM_VESSEL_H

typedef struct {
    double m, k1, y0, x0, g, k_line, c_line, max_substep;   /* parameters */
    double zp, lp, vp;        /* the previous step's inputs z_osc, l_w, v_w */
    /* x [m], v [m/s], T [N], f_spring [N], slack (1 while slack): heave_vessel's outputs */
    double out[5];
} cosim_vessel;

double cosim_vessel_tension(const cosim_vessel *k, double x, double v, double l_w, double v_w);
double cosim_vessel_static_position(const cosim_vessel *k, double z, double l_w);
void cosim_vessel_init(cosim_vessel *k, double z_osc, double l_w, double v_w);
void cosim_vessel_step(cosim_vessel *k, double z_osc, double l_w, double v_w, double dt);

#endif
