/* The INGnet maths of ingnet.cpp in plain C loops: the benchmark's other side of the Eigen choice
 * and an independent cross-check in the tests. Same relative-to-nearest normalisation. */
#include <math.h>

#include "learn/ingnet.h"

double hrl_ingnet_ref_basis(const double *centers, const double *mu, int K, int n, const double *x,
                            double *b)
{
    if (K == 0) return 0.0;
    double dmin = INFINITY;
    for (int k = 0; k < K; k++) {
        const double *c = centers + (size_t)k * n;
        double d = 0.0;
        for (int i = 0; i < n; i++) {
            double z = mu[i] * (x[i] - c[i]);
            d += z * z;
        }
        b[k] = d;
        if (d < dmin) dmin = d;
    }
    double s = 0.0;
    for (int k = 0; k < K; k++) {
        b[k] = exp(dmin - b[k]);
        s += b[k];
    }
    double inv = 1.0 / s;
    for (int k = 0; k < K; k++) b[k] *= inv;
    return exp(-dmin);
}

void hrl_ingnet_ref_output(const double *w, int K, int m, const double *b, double *y)
{
    for (int j = 0; j < m; j++) y[j] = 0.0;
    for (int k = 0; k < K; k++)
        for (int j = 0; j < m; j++) y[j] += w[(size_t)k * m + j] * b[k];
}

void hrl_ingnet_ref_update(double *w, int K, int m, const double *b, const double *c,
                           double scale)
{
    double sc[HRL_INGNET_MAX_OUT];
    for (int j = 0; j < m; j++) sc[j] = scale * c[j];
    for (int k = 0; k < K; k++)
        for (int j = 0; j < m; j++) w[(size_t)k * m + j] += b[k] * sc[j];
}
