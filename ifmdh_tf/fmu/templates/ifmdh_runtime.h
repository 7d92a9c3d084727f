/* Runtime support of the generated IFMDH model: correction-map lookup and a small dense
 * Newton solver for the start-up steady state.  Part of ifmdh_tf (package data); the model
 * equations themselves are in the generated ifmdh_model.h. */
#ifndef IFMDH_RUNTIME_H
#define IFMDH_RUNTIME_H

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* A correction table over (speed, pressure): bilinear, constant beyond the edges. */
typedef struct {
    int ns, np;
    const double *speeds, *pressures, *values; /* values[i * np + j] */
} ifmdh_table;

/* cell, neighbour, weight and d(weight)/dx on one axis (as ifmdh_tf.correction) */
static void ifmdh_locate(const double *ax, int n, double x, int *k, int *k1, double *a,
                         double *da)
{
    int lo, hi;
    if (n == 1) { *k = 0; *k1 = 0; *a = 0.0; *da = 0.0; return; }
    if (x <= ax[0]) {
        *k = 0; *k1 = 1; *a = 0.0; *da = x < ax[0] ? 0.0 : 1.0 / (ax[1] - ax[0]); return;
    }
    if (x >= ax[n - 1]) {
        *k = n - 2; *k1 = n - 1; *a = 1.0;
        *da = x > ax[n - 1] ? 0.0 : 1.0 / (ax[n - 1] - ax[n - 2]); return;
    }
    lo = 0; hi = n - 1; /* ax[lo] <= x < ax[hi] */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (ax[mid] <= x) lo = mid; else hi = mid;
    }
    *k = lo; *k1 = lo + 1;
    *a = (x - ax[lo]) / (ax[lo + 1] - ax[lo]);
    *da = 1.0 / (ax[lo + 1] - ax[lo]);
}

/* which = 0: value, 1: d/dspeed, 2: d/dpressure */
static double ifmdh_bilinear(const ifmdh_table *tb, double w, double P, int which)
{
    int i, i1, j, j1;
    double a, da, b, db, v00, v01, v10, v11;
    ifmdh_locate(tb->speeds, tb->ns, w, &i, &i1, &a, &da);
    ifmdh_locate(tb->pressures, tb->np, P, &j, &j1, &b, &db);
    v00 = tb->values[i * tb->np + j];
    v01 = tb->values[i * tb->np + j1];
    v10 = tb->values[i1 * tb->np + j];
    v11 = tb->values[i1 * tb->np + j1];
    if (which == 1) return da * ((1 - b) * (v10 - v00) + b * (v11 - v01));
    if (which == 2) return db * ((1 - a) * (v01 - v00) + a * (v11 - v10));
    return (1 - a) * ((1 - b) * v00 + b * v01) + a * ((1 - b) * v10 + b * v11);
}

/* Solve J d = r (n x n, row major; J and r are overwritten).  0 on success. */
static int ifmdh_solve(int n, double *J, double *r)
{
    int i, j, k;
    for (k = 0; k < n; k++) {
        int piv = k;
        double big = fabs(J[k * n + k]);
        for (i = k + 1; i < n; i++)
            if (fabs(J[i * n + k]) > big) { big = fabs(J[i * n + k]); piv = i; }
        if (!(big > 0.0) || !isfinite(big)) return 1;
        if (piv != k) {
            double tmp;
            for (j = 0; j < n; j++) { tmp = J[k * n + j]; J[k * n + j] = J[piv * n + j]; J[piv * n + j] = tmp; }
            tmp = r[k]; r[k] = r[piv]; r[piv] = tmp;
        }
        for (i = k + 1; i < n; i++) {
            double f = J[i * n + k] / J[k * n + k];
            for (j = k; j < n; j++) J[i * n + j] -= f * J[k * n + j];
            r[i] -= f * r[k];
        }
    }
    for (k = n - 1; k >= 0; k--) {
        double s = r[k];
        for (j = k + 1; j < n; j++) s -= J[k * n + j] * r[j];
        r[k] = s / J[k * n + k];
    }
    return 0;
}

#endif
