/* heave_vessel: C port of cosim/models/vessel.py (HeaveVessel), line for line.
 * Positions positive downward from the roof [m]; forces [N].
 * Mass (m > 0): m x'' = m g + T - k1 (x - z - y0), RK4 with ceil(dt/max_substep) substeps.
 * Case 1 (m = 0): massless junction advanced exactly (first-order law), slack handled.
 * The inputs z_osc, l_w, v_w are linear in time over a step (previous -> current value);
 * s[0..2] hold the previous step's inputs.
 * The same floating-point operations in the same order as the Python twin, so the two
 * agree to rounding (tests/fmi/test_fmi_twins.py). */
#include <math.h>
#include <stdio.h>
#include "cosim_model.h"

static double static_position(ModelData *m, double z, double l_w) {
    double k1 = V(k1), kl = V(k_line);
    double x_taut = (V(m) * V(g) + kl * (V(x0) + l_w) + k1 * (z + V(y0))) / (k1 + kl);
    if (V(x0) + l_w - x_taut > 0.0) return x_taut;
    return z + V(y0) + V(m) * V(g) / k1;
}

static double tension(ModelData *m, double x, double v, double l_w, double v_w) {
    double s = V(x0) + l_w - x, t;
    if (s <= 0.0) return 0.0;
    t = V(k_line) * s + V(c_line) * (v_w - v);
    return t > 0.0 ? t : 0.0;
}

static void outputs(ModelData *m) {
    V(T) = tension(m, V(x), V(v), V(l_w), V(v_w));
    V(f_spring) = V(k1) * (V(x) - V(z_osc) - V(y0));
    V(slack) = V(T) > 0.0 ? 0.0 : 1.0;
}

static void go_slack(ModelData *m, double x_free) {
    V(x) = x_free;
    V(v) = 0.0;
    V(T) = V(f_spring) = 0.0;
    V(slack) = 1.0;
}

/* previous step's inputs (the inputs are linear in time over a step) */
#define ZP (m->s[0])
#define LP (m->s[1])
#define VP (m->s[2])

/* case 1: advance the massless junction exactly over dt; the taut-line law
 * c x' = F(t) - k x with F linear in t has a closed-form solution */
static void massless(ModelData *m, double dt) {
    double k1 = V(k1), kl = V(k_line), c = V(c_line);
    double z = V(z_osc), l_w = V(l_w), v_w = V(v_w);
    double x_free = z + V(y0), k, f_end, f_start, slope, shift, decay, x, f;
    if (V(x0) + l_w - x_free <= 0.0) { go_slack(m, x_free); return; }
    k = k1 + kl;
    f_end = kl * (V(x0) + l_w) + c * v_w + k1 * x_free;
    x = V(x);
    if (dt > 0.0) {
        f_start = kl * (V(x0) + LP) + c * VP + k1 * (ZP + V(y0));
        slope = (f_end - f_start) / dt;
        if (V(slack) != 0.0 || x < ZP + V(y0)) x = ZP + V(y0);
        if (c > 0.0) {
            shift = c * slope / (k * k);
            decay = exp(-k * dt / c);
            x = f_end / k - shift + (x - (f_start / k - shift)) * decay;
        } else {
            x = f_end / k;
        }
    }
    f = k1 * (x - x_free);
    if (f <= 0.0) { go_slack(m, x_free); return; }
    V(x) = x;
    V(v) = c > 0 ? (kl * (V(x0) + l_w - x) + c * v_w - k1 * (x - x_free)) / c : v_w;
    V(T) = V(f_spring) = f;
    V(slack) = 0.0;
}

int model_initialize(ModelData *m) {
    if (!(V(k1) > 0) || !(V(k_line) > 0) || !(V(max_substep) > 0)) {
        snprintf(m->msg, sizeof m->msg, "k1, k_line and max_substep must be > 0 "
                 "(got %g, %g, %g)", V(k1), V(k_line), V(max_substep));
        return 1;
    }
    if (V(m) < 0 || V(c_line) < 0) {
        snprintf(m->msg, sizeof m->msg, "m and c_line must be >= 0");
        return 1;
    }
    V(x) = static_position(m, V(z_osc), V(l_w));
    V(v) = 0.0;
    V(slack) = 0.0;
    ZP = V(z_osc); LP = V(l_w); VP = V(v_w);
    if (V(m) == 0.0) massless(m, 0.0);
    else outputs(m);
    return 0;
}

int model_step(ModelData *m, double t, double dt) {
    int n, j;
    double h, h2, mass, g, k1, y0, kl, cl, zp, lp, vp, z1, l1, v1, dz, dl, dv, xl0, x, v, tau;
    (void)t;
    if (V(m) == 0.0) {
        massless(m, dt);
        ZP = V(z_osc); LP = V(l_w); VP = V(v_w);
        return 0;
    }
    n = (int)ceil(dt / V(max_substep) - 1e-9);
    if (n < 1) n = 1;
    h = dt / n;
    h2 = 0.5 * h;
    mass = V(m); g = V(g); k1 = V(k1); y0 = V(y0);
    kl = V(k_line); cl = V(c_line);
    zp = ZP; lp = LP; vp = VP;
    z1 = V(z_osc); l1 = V(l_w); v1 = V(v_w);
    /* inputs linear over the step: value(tau) = p + (1 - p) * tau / dt */
    dz = (z1 - zp) / dt; dl = (l1 - lp) / dt; dv = (v1 - vp) / dt;
    xl0 = V(x0) + lp;
#define ACC(xx, vv, tt, out) do { double s_ = xl0 + dl * (tt) - (xx), t_ = 0.0; \
        if (s_ > 0.0) { t_ = kl * s_ + cl * (vp + dv * (tt) - (vv)); if (t_ < 0.0) t_ = 0.0; } \
        out = g + (t_ - k1 * ((xx) - zp - dz * (tt) - y0)) / mass; } while (0)
    x = V(x); v = V(v);
    tau = 0.0;
    for (j = 0; j < n; j++) {
        double a1, a2, a3, a4, xn;
        ACC(x, v, tau, a1);
        ACC(x + h2 * v, v + h2 * a1, tau + h2, a2);
        ACC(x + h2 * (v + h2 * a1), v + h2 * a2, tau + h2, a3);
        ACC(x + h * (v + h2 * a2), v + h * a3, tau + h, a4);
        xn = x + h * (v + h * (a1 + a2 + a3) / 6.0);
        v = v + h * (a1 + 2.0 * (a2 + a3) + a4) / 6.0;
        x = xn;
        tau += h;
    }
#undef ACC
    V(x) = x; V(v) = v;
    ZP = z1; LP = l1; VP = v1;
    outputs(m);
    return 0;
}
