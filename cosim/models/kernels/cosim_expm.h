/* Matrix exponential for the drive kernel (drive.c): scaling and squaring with a
 * Pade (6, 6) approximant (Moler & Van Loan's "method 3"; the approximant's error is
 * < 4e-16 for a scaled norm <= 1/2), on square matrices of order <= EXPM_NMAX, and
 * expm_gamma: e^{A tau} and int_0^tau e^{As} ds of a 5 x 5 matrix from the exponential
 * of [[A, I], [0, 0]] tau, A balanced first by an exact power-of-two similarity (the
 * drive's matrix mixes volts, amperes and rad/s; its norm is ~500 times its spectral
 * radius). */
#ifndef COSIM_EXPM_H
#define COSIM_EXPM_H

#include <math.h>
#include <string.h>

#define EXPM_NMAX 10

typedef double expm_mat[EXPM_NMAX][EXPM_NMAX];

static void expm_matmul(expm_mat a, expm_mat b, expm_mat out, int n) {
    expm_mat t;
    int r, c, k;
    for (r = 0; r < n; r++)
        for (c = 0; c < n; c++) {
            double s = 0.0;
            for (k = 0; k < n; k++) s += a[r][k] * b[k][c];
            t[r][c] = s;
        }
    memcpy(out, t, sizeof t);
}

/* x = a^-1 b, Gaussian elimination with partial pivoting (a and b are overwritten) */
static void expm_solve(expm_mat a, expm_mat b, expm_mat x, int n) {
    int k, r, c, j, p;
    for (k = 0; k < n; k++) {
        double big = fabs(a[k][k]), piv;
        p = k;
        for (r = k + 1; r < n; r++)
            if (fabs(a[r][k]) > big) { big = fabs(a[r][k]); p = r; }
        if (p != k) {
            double tmp[EXPM_NMAX];
            memcpy(tmp, a[k], sizeof tmp); memcpy(a[k], a[p], sizeof tmp); memcpy(a[p], tmp, sizeof tmp);
            memcpy(tmp, b[k], sizeof tmp); memcpy(b[k], b[p], sizeof tmp); memcpy(b[p], tmp, sizeof tmp);
        }
        piv = a[k][k];
        for (r = k + 1; r < n; r++) {
            double f = a[r][k] / piv;
            if (f != 0.0) {
                for (c = k; c < n; c++) a[r][c] -= f * a[k][c];
                for (c = 0; c < n; c++) b[r][c] -= f * b[k][c];
            }
        }
    }
    for (k = n - 1; k >= 0; k--)
        for (c = 0; c < n; c++) {
            double s = b[k][c];
            for (j = k + 1; j < n; j++) s -= a[k][j] * x[j][c];
            x[k][c] = s / a[k][k];
        }
}

static void expm(expm_mat m, expm_mat out, int n) {
    expm_mat x, num, den, p;
    double nrm = 0.0, c = 1.0;
    int sq = 0, r, col, k;
    for (col = 0; col < n; col++) {
        double s = 0.0;
        for (r = 0; r < n; r++) s += fabs(m[r][col]);
        if (s > nrm) nrm = s;
    }
    if (nrm > 0.5) frexp(2.0 * nrm, &sq);
    for (r = 0; r < n; r++)
        for (col = 0; col < n; col++) {
            x[r][col] = ldexp(m[r][col], -sq);
            num[r][col] = den[r][col] = p[r][col] = r == col ? 1.0 : 0.0;
        }
    for (k = 1; k < 7; k++) {
        double sgn;
        c = c * (double)(7 - k) / (double)(k * (13 - k));
        expm_matmul(p, x, p, n);
        sgn = k % 2 == 0 ? c : -c;
        for (r = 0; r < n; r++)
            for (col = 0; col < n; col++) {
                num[r][col] += c * p[r][col];
                den[r][col] += sgn * p[r][col];
            }
    }
    expm_solve(den, num, out, n);
    for (k = 0; k < sq; k++) expm_matmul(out, out, out, n);
}

/* in place a <- D^-1 a D by powers of two; d = diag(D) */
static void expm_balance(expm_mat a, double *d, int n) {
    int done = 0, k, j;
    for (k = 0; k < n; k++) d[k] = 1.0;
    while (!done) {
        done = 1;
        for (k = 0; k < n; k++) {
            double c = 0.0, r = 0.0, g, f, s;
            for (j = 0; j < n; j++)
                if (j != k) { c += fabs(a[j][k]); r += fabs(a[k][j]); }
            if (c == 0.0 || r == 0.0) continue;
            g = r / 2.0; f = 1.0; s = c + r;
            while (c < g) { f *= 2.0; c *= 4.0; }
            g = r * 2.0;
            while (c >= g) { f /= 2.0; c /= 4.0; }
            if ((c + r) / f < 0.95 * s) {
                done = 0;
                d[k] *= f;
                for (j = 0; j < n; j++) { a[k][j] /= f; a[j][k] *= f; }
            }
        }
    }
}

/* P = e^{A tau}, G = int_0^tau e^{As} ds for the 5 x 5 matrix A */
static void expm_gamma(expm_mat A, double tau, expm_mat P, expm_mat G) {
    expm_mat ab, m, e;
    double d[5];
    int r, c;
    memcpy(ab, A, sizeof ab);
    expm_balance(ab, d, 5);
    memset(m, 0, sizeof m);
    for (r = 0; r < 5; r++)
        for (c = 0; c < 5; c++) {
            m[r][c] = ab[r][c] * tau;
            m[r][5 + c] = c == r ? tau : 0.0;
        }
    expm(m, e, 10);
    for (r = 0; r < 5; r++)
        for (c = 0; c < 5; c++) {
            P[r][c] = e[r][c] * d[r] / d[c];
            G[r][c] = e[r][5 + c] * d[r] / d[c];
        }
}

#endif
