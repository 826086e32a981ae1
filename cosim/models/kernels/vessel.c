/* Heave-vessel kernel (see vessel.h and cosim/models/vessel.py for the model).
 * Mass (m > 0): m x'' = m g + T - k1 (x - z - y0), RK4 with ceil(dt / max_substep)
 * substeps.  Case 1 (m = 0): the massless junction advanced exactly (first-order law),
 * slack handled.  The inputs z_osc, l_w, v_w are linear in time over a step (previous ->
 * current value). */
#include <math.h>
#include "vessel.h"

#define X (k->out[0])
#define V (k->out[1])
#define T_ (k->out[2])
#define FS (k->out[3])
#define SLACK (k->out[4])

double cosim_vessel_tension(const cosim_vessel *k, double x, double v, double l_w, double v_w) {
    double s = k->x0 + l_w - x, t;
    if (s <= 0.0) return 0.0;
    t = k->k_line * s + k->c_line * (v_w - v);
    return t > 0.0 ? t : 0.0;
}

double cosim_vessel_static_position(const cosim_vessel *k, double z, double l_w) {
    double k1 = k->k1, kl = k->k_line;
    double x_taut = (k->m * k->g + kl * (k->x0 + l_w) + k1 * (z + k->y0)) / (k1 + kl);
    if (k->x0 + l_w - x_taut > 0.0) return x_taut;
    return z + k->y0 + k->m * k->g / k1;
}

static void outputs(cosim_vessel *k, double z, double l_w, double v_w) {
    T_ = cosim_vessel_tension(k, X, V, l_w, v_w);
    FS = k->k1 * (X - z - k->y0);
    SLACK = T_ > 0.0 ? 0.0 : 1.0;
}

static void go_slack(cosim_vessel *k, double x_free) {
    X = x_free;
    V = 0.0;
    T_ = FS = 0.0;
    SLACK = 1.0;
}

/* case 1: the taut-line law c x' = F(t) - k x with F linear in t has the closed-form
 * solution x(h) = xp(h) + (x(0) - xp(0)) exp(-k h / c), xp(t) = F(t)/k - c F'/k^2 */
static void massless(cosim_vessel *k, double z, double l_w, double v_w, double dt) {
    double k1 = k->k1, kl = k->k_line, c = k->c_line;
    double x_free = z + k->y0, kk, f_end, f_start, slope, shift, decay, x, f;
    if (k->x0 + l_w - x_free <= 0.0) { go_slack(k, x_free); return; }   /* geometrically slack */
    kk = k1 + kl;
    f_end = kl * (k->x0 + l_w) + c * v_w + k1 * x_free;
    x = X;
    if (dt > 0.0) {
        f_start = kl * (k->x0 + k->lp) + c * k->vp + k1 * (k->zp + k->y0);
        slope = (f_end - f_start) / dt;
        if (SLACK != 0.0 || x < k->zp + k->y0) x = k->zp + k->y0;   /* re-engaging */
        if (c > 0.0) {
            shift = c * slope / (kk * kk);
            decay = exp(-kk * dt / c);
            x = f_end / kk - shift + (x - (f_start / kk - shift)) * decay;
        } else {
            x = f_end / kk;
        }
    }
    f = k1 * (x - x_free);
    if (f <= 0.0) { go_slack(k, x_free); return; }   /* the line would have to push */
    X = x;
    V = c > 0 ? (kl * (k->x0 + l_w - x) + c * v_w - k1 * (x - x_free)) / c : v_w;
    T_ = FS = f;
    SLACK = 0.0;
}

void cosim_vessel_init(cosim_vessel *k, double z_osc, double l_w, double v_w) {
    X = cosim_vessel_static_position(k, z_osc, l_w);
    V = 0.0;
    SLACK = 0.0;
    k->zp = z_osc; k->lp = l_w; k->vp = v_w;
    if (k->m == 0.0) massless(k, z_osc, l_w, v_w, 0.0);
    else outputs(k, z_osc, l_w, v_w);
}

void cosim_vessel_step(cosim_vessel *k, double z1, double l1, double v1, double dt) {
    int n, j;
    double h, h2, mass, g, k1, y0, kl, cl, zp, lp, vp, dz, dl, dv, xl0, x, v, tau;
    if (k->m == 0.0) {
        massless(k, z1, l1, v1, dt);
        k->zp = z1; k->lp = l1; k->vp = v1;
        return;
    }
    n = (int)ceil(dt / k->max_substep - 1e-9);
    if (n < 1) n = 1;
    h = dt / n;
    h2 = 0.5 * h;
    mass = k->m; g = k->g; k1 = k->k1; y0 = k->y0;
    kl = k->k_line; cl = k->c_line;
    zp = k->zp; lp = k->lp; vp = k->vp;
    /* inputs linear over the step: value(tau) = p + (1 - p) * tau / dt */
    dz = (z1 - zp) / dt; dl = (l1 - lp) / dt; dv = (v1 - vp) / dt;
    xl0 = k->x0 + lp;
#define ACC(xx, vv, tt, out) do { double s_ = xl0 + dl * (tt) - (xx), t_ = 0.0; \
        if (s_ > 0.0) { t_ = kl * s_ + cl * (vp + dv * (tt) - (vv)); if (t_ < 0.0) t_ = 0.0; } \
        out = g + (t_ - k1 * ((xx) - zp - dz * (tt) - y0)) / mass; } while (0)
    x = X; v = V;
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
    X = x; V = v;
    k->zp = z1; k->lp = l1; k->vp = v1;
    outputs(k, z1, l1, v1);
}
