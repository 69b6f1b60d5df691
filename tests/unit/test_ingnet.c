/* INGnet against hand-computed cases: activations and normalisation (A.1, A.2), per-dimension
 * widths, the allocation rule (A.3) at its edges and at capacity, the update form, Eigen against the
 * plain-C loops, and save/load bit for bit with damaged and foreign files refused. */
#include <check.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/rng.h"
#include "learn/actor_critic.h"
#include "learn/ingnet.h"

static hrl_ingnet_t *net1d(double mu, int out, int cap)
{
    hrl_ingnet_params_t p;
    memset(&p, 0, sizeof p);
    p.in_dim = 1;
    p.out_dim = out;
    p.capacity = cap;
    p.mu[0] = mu;
    p.e_max = 0.0;
    p.a_min = 0.4;
    return hrl_ingnet_new(&p);
}

START_TEST(two_units_by_hand)
{
    hrl_ingnet_t *n = net1d(1.0, 1, 4);
    ck_assert_ptr_nonnull(n);
    double c0 = 0, c1 = 1, w0 = 1, w1 = 3, y, b[4];
    ck_assert_int_eq(hrl_ingnet_add(n, &c0, &w0), 0);
    ck_assert_int_eq(hrl_ingnet_add(n, &c1, &w1), 0);
    /* midway: equal activations exp(-0.25), b = (1/2, 1/2), y = 2 */
    double x = 0.5;
    double amax = hrl_ingnet_eval(n, &x, &y, b);
    ck_assert_double_eq_tol(amax, exp(-0.25), 1e-15);
    ck_assert_double_eq_tol(b[0], 0.5, 1e-15);
    ck_assert_double_eq_tol(y, 2.0, 1e-14);
    /* on unit 0: a = (1, e^-1), b0 = 1/(1+e^-1), y = (1 + 3 e^-1)/(1 + e^-1) */
    x = 0.0;
    amax = hrl_ingnet_eval(n, &x, &y, b);
    ck_assert_double_eq_tol(amax, 1.0, 1e-15);
    ck_assert_double_eq_tol(b[0], 1.0 / (1.0 + exp(-1.0)), 1e-15);
    ck_assert_double_eq_tol(y, (1.0 + 3.0 * exp(-1.0)) / (1.0 + exp(-1.0)), 1e-14);
    /* far to the right the normalisation makes it a sigmoid: all weight on the nearer unit */
    x = 40.0;
    amax = hrl_ingnet_eval(n, &x, &y, b);
    ck_assert(amax < 1e-300);
    ck_assert_double_eq_tol(b[1], 1.0, 1e-15);
    ck_assert_double_eq_tol(y, 3.0, 1e-12);
    hrl_ingnet_free(n);
}
END_TEST

START_TEST(per_dimension_widths)
{
    hrl_ingnet_params_t p;
    memset(&p, 0, sizeof p);
    p.in_dim = 2;
    p.out_dim = 2;
    p.capacity = 3;
    p.mu[0] = 2.0;
    p.mu[1] = 0.5;
    p.a_min = 0.4;
    hrl_ingnet_t *n = hrl_ingnet_new(&p);
    double c[2] = {0, 0}, w[2] = {1, -2}, x[2] = {1, 2}, y[2], b[3];
    hrl_ingnet_add(n, c, w);
    /* ||diag(mu)(x - c)||^2 = (2*1)^2 + (0.5*2)^2 = 5 */
    ck_assert_double_eq_tol(hrl_ingnet_eval(n, x, y, b), exp(-5.0), 1e-17);
    /* one unit: b = 1 everywhere, so f = w exactly */
    ck_assert_double_eq(b[0], 1.0);
    ck_assert_double_eq(y[0], 1.0);
    ck_assert_double_eq(y[1], -2.0);
    hrl_ingnet_free(n);
}
END_TEST

START_TEST(normalisation_sums_to_one)
{
    hrl_ingnet_params_t p;
    memset(&p, 0, sizeof p);
    p.in_dim = 3;
    p.out_dim = 1;
    p.capacity = 3;
    for (int i = 0; i < 3; i++) p.mu[i] = 1.0 + i;
    hrl_ingnet_t *n = hrl_ingnet_new(&p);
    double cs[3][3] = {{0, 0, 0}, {1, -1, 0.5}, {-2, 0.3, 1}}, w = 0;
    for (int k = 0; k < 3; k++) hrl_ingnet_add(n, cs[k], &w);
    hrl_rng_t r;
    hrl_rng_seed(&r, 7);
    for (int t = 0; t < 1000; t++) {
        double x[3], b[3], scale = t < 500 ? 2.0 : 500.0; /* near and very far */
        for (int i = 0; i < 3; i++) x[i] = scale * (2 * hrl_rng_uniform(&r) - 1);
        hrl_ingnet_basis(n, x, b);
        double s = b[0] + b[1] + b[2];
        ck_assert_double_eq_tol(s, 1.0, 1e-14);
        for (int k = 0; k < 3; k++) ck_assert(b[k] >= 0.0 && b[k] <= 1.0);
    }
    hrl_ingnet_free(n);
}
END_TEST

/* Issue 19: far from a unit its activation is below the smallest normal double; such values (exp's
 * subnormal results: Eigen's vectorised exp never returns 0) are 0, so no subnormal reaches the sums,
 * traces and updates, and the normal activations are unchanged (the plain-C form says which ones). */
static int subnormal(double v) { return v != 0.0 && fabs(v) < DBL_MIN; }

START_TEST(no_subnormal_activations)
{
    hrl_rng_t r;
    hrl_rng_seed(&r, 19);
    int zeroed = 0;
    for (int K = 1; K <= 23; K++) { /* every length: the vector loop's head and tail elements */
        hrl_ingnet_params_t p;
        memset(&p, 0, sizeof p);
        p.in_dim = 2;
        p.out_dim = 1;
        p.capacity = K;
        p.mu[0] = 1.0;
        p.mu[1] = 0.5;
        hrl_ingnet_t *n = hrl_ingnet_new(&p);
        for (int k = 0; k < K; k++) { /* scaled distances 0..~40: exponents down to -1600 */
            double c[2] = {40 * hrl_rng_uniform(&r), 20 * hrl_rng_uniform(&r)}, w = k;
            hrl_ingnet_add(n, c, &w);
        }
        double b[23], bref[23];
        for (int t = 0; t < 300; t++) {
            double x[2] = {44 * hrl_rng_uniform(&r) - 2, 84 * hrl_rng_uniform(&r) - 2}, y, s = 0;
            hrl_ingnet_eval(n, x, &y, b);
            hrl_ingnet_ref_basis(hrl_ingnet_centers(n), p.mu, K, 2, x, bref);
            for (int k = 0; k < K; k++) {
                ck_assert_msg(!subnormal(b[k]), "K=%d unit %d: subnormal activation %g", K, k, b[k]);
                if (b[k] == 0.0) { /* only what was below the normal range */
                    ck_assert_msg(bref[k] < 1.01 * DBL_MIN, "K=%d unit %d: %g zeroed", K, k, bref[k]);
                    zeroed += bref[k] != 0.0;
                } else {
                    ck_assert_double_eq_tol(b[k], bref[k], 1e-14);
                }
                s += b[k];
            }
            ck_assert_double_eq_tol(s, 1.0, 1e-14);
            ck_assert(!subnormal(y));
        }
        hrl_ingnet_free(n);
    }
    ck_assert_int_gt(zeroed, 0); /* the cases were there */
}
END_TEST

/* The doubles at the end of an actor-critic's record: traces e[K], then b(x_prev)[K]. */
static void ac_tail(hrl_ac_t *ac, double *e, double *bp, int K)
{
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_ac_write(ac, &w);
    /* after them: x_prev[nx], amax, sigma, noise[nu], have_prev (i32), updates (i64) */
    size_t tail = 8 * (size_t)(hrl_ac_nx(ac) + 2 + hrl_ac_nu(ac)) + 4 + 8;
    size_t at = w.len - tail - 16 * (size_t)K;
    memcpy(e, w.buf + at, 8 * (size_t)K);
    memcpy(bp, w.buf + at + 8 * (size_t)K, 8 * (size_t)K);
    hrl_wbuf_free(&w);
}

START_TEST(no_subnormal_traces)
{
    hrl_ac_params_t p;
    hrl_ac_params_default(&p);
    p.capacity = 400;
    hrl_ac_t *ac = hrl_ac_new(&p, 2, 1);
    hrl_rng_t r;
    hrl_rng_seed(&r, 5);
    hrl_ac_begin(ac, &r);
    hrl_ac_out_t o;
    double *e = malloc(8 * 400), *bp = malloc(8 * 400);
    /* a sweep out to 40 rad and back: the units left behind decay through the subnormal range */
    int bad = 0, steps = 0;
    for (int k = 0; k < 2000; k++) {
        double ph = k < 1000 ? k : 2000 - k, x[2] = {0.04 * ph, 0.5 * sin(0.01 * k)};
        hrl_ac_step(ac, x, -1.0, 0.2, &r, &o);
        int K = hrl_ac_units(ac);
        ac_tail(ac, e, bp, K);
        for (int i = 0; i < K; i++) bad += subnormal(e[i]) + subnormal(bp[i]);
        steps++;
    }
    ck_assert_int_gt(hrl_ac_units(ac), 50);
    ck_assert_msg(bad == 0, "%d subnormal traces or activations over %d steps", bad, steps);
    free(e);
    free(bp);
    hrl_ac_free(ac);
}
END_TEST

START_TEST(allocation_rule_edges)
{
    hrl_ingnet_t *n = net1d(1.0, 1, 2);
    double x = 0.0, w = 0.5, y, b[2];
    /* empty net: max_k a_k = 0 < a_min, so any non-zero error allocates */
    double amax = hrl_ingnet_eval(n, &x, &y, b);
    ck_assert_double_eq(amax, 0.0);
    ck_assert_double_eq(y, 0.0);
    ck_assert_int_eq(hrl_ingnet_maybe_add(n, &x, 0.0, amax, &w), 0); /* |err| > e_max = 0 fails */
    ck_assert_int_eq(hrl_ingnet_maybe_add(n, &x, 1e-9, amax, &w), 1);
    ck_assert_int_eq(hrl_ingnet_units(n), 1);
    /* x = 0.9: a = exp(-0.81) = 0.445 >= 0.4: covered, no unit; x = 1: exp(-1) = 0.368: unit */
    x = 0.9;
    amax = hrl_ingnet_eval(n, &x, &y, b);
    ck_assert_int_eq(hrl_ingnet_maybe_add(n, &x, 10.0, amax, &w), 0);
    x = 1.0;
    amax = hrl_ingnet_eval(n, &x, &y, b);
    ck_assert_double_eq_tol(amax, exp(-1.0), 1e-16);
    ck_assert_int_eq(hrl_ingnet_maybe_add(n, &x, -10.0, amax, &w), 1); /* |err| counts */
    ck_assert_int_eq(hrl_ingnet_units(n), 2);
    ck_assert_double_eq(hrl_ingnet_centers(n)[1], 1.0);
    /* at capacity: refused and counted, nothing changes */
    x = 5.0;
    amax = hrl_ingnet_eval(n, &x, &y, b);
    ck_assert_int_eq(hrl_ingnet_maybe_add(n, &x, 1.0, amax, &w), -1);
    ck_assert_int_eq(hrl_ingnet_add(n, &x, &w), -1);
    ck_assert_int_eq(hrl_ingnet_units(n), 2);
    ck_assert_int_eq(hrl_ingnet_refused(n), 2);
    /* a new unit at x with weight f(x) leaves f(x) unchanged (the "current value" reading) */
    hrl_ingnet_t *m = net1d(1.0, 1, 3);
    double c0 = 0, w0 = 1, c1 = 1, w1 = 3;
    hrl_ingnet_add(m, &c0, &w0);
    hrl_ingnet_add(m, &c1, &w1);
    x = 2.5;
    double y0, y1;
    hrl_ingnet_eval(m, &x, &y0, NULL);
    hrl_ingnet_add(m, &x, &y0);
    hrl_ingnet_eval(m, &x, &y1, NULL);
    ck_assert_double_eq_tol(y1, y0, 1e-14);
    hrl_ingnet_free(m);
    hrl_ingnet_free(n);
}
END_TEST

START_TEST(update_form)
{
    hrl_ingnet_t *n = net1d(1.0, 2, 3);
    double c = 0, w[2] = {1, 2};
    hrl_ingnet_add(n, &c, w);
    c = 1;
    hrl_ingnet_add(n, &c, w);
    double b[2] = {0.25, 0.75}, g[2] = {2, -4};
    hrl_ingnet_update(n, b, g, 0.1);
    const double *W = hrl_ingnet_weights_c(n);
    ck_assert_double_eq_tol(W[0], 1 + 0.1 * 0.25 * 2, 1e-15);
    ck_assert_double_eq_tol(W[1], 2 - 0.1 * 0.25 * 4, 1e-15);
    ck_assert_double_eq_tol(W[2], 1 + 0.1 * 0.75 * 2, 1e-15);
    ck_assert_double_eq_tol(W[3], 2 - 0.1 * 0.75 * 4, 1e-15);
    hrl_ingnet_free(n);
}
END_TEST

static hrl_ingnet_t *random_net(int K, int n, int m, uint64_t seed)
{
    hrl_ingnet_params_t p;
    memset(&p, 0, sizeof p);
    p.in_dim = n;
    p.out_dim = m;
    p.capacity = K + 5;
    p.a_min = 0.4;
    for (int i = 0; i < n; i++) p.mu[i] = 0.5 + 0.3 * i;
    hrl_ingnet_t *net = hrl_ingnet_new(&p);
    hrl_rng_t r;
    hrl_rng_seed(&r, seed);
    for (int k = 0; k < K; k++) {
        double x[HRL_INGNET_MAX_IN], w[HRL_INGNET_MAX_OUT];
        for (int i = 0; i < n; i++) x[i] = 4 * hrl_rng_uniform(&r) - 2;
        for (int j = 0; j < m; j++) w[j] = hrl_rng_gauss(&r);
        hrl_ingnet_add(net, x, w);
    }
    return net;
}

START_TEST(eigen_matches_plain_c)
{
    const int K = 200, n = 6, m = 2;
    hrl_ingnet_t *net = random_net(K, n, m, 11);
    double *b = malloc(sizeof(double) * (K + 5)), *b2 = malloc(sizeof(double) * K);
    double *wref = malloc(sizeof(double) * K * m);
    memcpy(wref, hrl_ingnet_weights_c(net), sizeof(double) * K * m);
    hrl_rng_t r;
    hrl_rng_seed(&r, 12);
    for (int t = 0; t < 100; t++) {
        double x[6], y[2], y2[2], g[2] = {hrl_rng_gauss(&r), hrl_rng_gauss(&r)};
        for (int i = 0; i < n; i++) x[i] = 4 * hrl_rng_uniform(&r) - 2;
        double a1 = hrl_ingnet_eval(net, x, y, b);
        double a2 = hrl_ingnet_ref_basis(hrl_ingnet_centers(net), hrl_ingnet_params(net)->mu, K,
                                         n, x, b2);
        hrl_ingnet_ref_output(wref, K, m, b2, y2);
        ck_assert_double_eq_tol(a1, a2, 1e-14);
        for (int k = 0; k < K; k++) ck_assert_double_eq_tol(b[k], b2[k], 1e-14);
        for (int j = 0; j < m; j++) ck_assert_double_eq_tol(y[j], y2[j], 1e-12);
        hrl_ingnet_update(net, b, g, 0.01);
        hrl_ingnet_ref_update(wref, K, m, b2, g, 0.01);
    }
    for (int k = 0; k < K * m; k++)
        ck_assert_double_eq_tol(hrl_ingnet_weights_c(net)[k], wref[k], 1e-12);
    free(b);
    free(b2);
    free(wref);
    hrl_ingnet_free(net);
}
END_TEST

/* Saves into memory; returns the bytes (malloc'd) and their count. */
static unsigned char *save_bytes(const hrl_ingnet_t *net, size_t *len)
{
    char *buf = NULL;
    FILE *f = open_memstream(&buf, len);
    ck_assert_int_eq(hrl_ingnet_save(net, f), 0);
    fclose(f);
    return (unsigned char *)buf;
}

static hrl_ingnet_t *load_bytes(const unsigned char *p, size_t len, char *err, size_t errlen)
{
    FILE *f = fmemopen((void *)p, len, "rb");
    hrl_ingnet_t *net = hrl_ingnet_load(f, err, errlen);
    fclose(f);
    return net;
}

/* A random net for the kernel checks: n inputs, K units spread so that some are far beyond exp's
 * range from x (activation 0), some close; x near one of them. */
static hrl_ingnet_t *kernel_net(hrl_rng_t *r, int n, int m, int K, double *x)
{
    hrl_ingnet_params_t p;
    memset(&p, 0, sizeof p);
    p.in_dim = n;
    p.out_dim = m;
    p.capacity = K + 8;
    p.a_min = 0.4;
    for (int i = 0; i < n; i++) p.mu[i] = 0.2 + 3.0 * hrl_rng_uniform(r);
    hrl_ingnet_t *net = hrl_ingnet_new(&p);
    double spread = hrl_rng_uniform(r) < 0.5 ? 3.0 : 40.0; /* 40: many units beyond exp's range */
    for (int k = 0; k < K; k++) {
        double c[HRL_INGNET_MAX_IN], w[HRL_INGNET_MAX_OUT];
        for (int i = 0; i < n; i++) c[i] = spread * (2.0 * hrl_rng_uniform(r) - 1.0);
        for (int j = 0; j < m; j++) w[j] = hrl_rng_gauss(r);
        hrl_ingnet_add(net, c, w);
    }
    const double *c0 = hrl_ingnet_centers(net) + (size_t)(K / 2) * n;
    for (int i = 0; i < n; i++) x[i] = c0[i] + 0.5 * hrl_rng_gauss(r) / p.mu[i];
    return net;
}

/* Every kernel gives the Eigen reference's bits: activations, max activation and the update, over
 * 1500 random nets of 1-150 units per kernel, both alignments of the caller's buffer (which decide
 * which elements Eigen computes with std::exp), near and far units, zeros in b. */
START_TEST(kernels_bit_for_bit)
{
    static const int kernels[2] = {HRL_INGNET_KERNEL_PLAIN, HRL_INGNET_KERNEL_AVX2};
    hrl_rng_t r;
    hrl_rng_seed(&r, 19);
    double *bref0 = calloc(161, sizeof(double)), *bk = calloc(161, sizeof(double));
    long compared = 0;
    for (int ki = 0; ki < 2; ki++) {
        if (hrl_ingnet_set_kernel(kernels[ki]) < 0) continue; /* no AVX2 here */
        for (int trial = 0; trial < 1500; trial++) {
            int n = 1 + trial % 6, m = 1 + trial % 2, K = 1 + (int)(hrl_rng_uniform(&r) * 150);
            double x[HRL_INGNET_MAX_IN];
            hrl_ingnet_t *net = kernel_net(&r, n, m, K, x), *net2 = hrl_ingnet_clone(net);
            /* 16-byte aligned or not, both the same way (Eigen's bits depend on it) */
            double *b = bk + (trial & 1), *bref = bref0 + (trial & 1);
            ck_assert_int_eq(hrl_ingnet_set_kernel(HRL_INGNET_KERNEL_EIGEN), 0);
            double aref = hrl_ingnet_basis(net, x, bref);
            ck_assert_int_eq(hrl_ingnet_set_kernel(kernels[ki]), 0);
            double a = hrl_ingnet_basis(net, x, b);
            ck_assert_msg(memcmp(&a, &aref, sizeof a) == 0, "amax differs");
            if (memcmp(b, bref, sizeof(double) * (size_t)K) != 0) {
                int k = 0;
                while (memcmp(&b[k], &bref[k], sizeof(double)) == 0) k++;
                ck_abort_msg("kernel %s: b[%d] of %d = %.17g, eigen %.17g",
                             hrl_ingnet_kernel_name(kernels[ki]), k, K, b[k], bref[k]);
            }
            /* the update, with the activations (zeros among them) and a random gradient */
            double g[HRL_INGNET_MAX_OUT] = {hrl_rng_gauss(&r), hrl_rng_gauss(&r)};
            ck_assert_int_eq(hrl_ingnet_set_kernel(HRL_INGNET_KERNEL_EIGEN), 0);
            hrl_ingnet_update(net, bref, g, 0.37);
            ck_assert_int_eq(hrl_ingnet_set_kernel(kernels[ki]), 0);
            hrl_ingnet_update(net2, b, g, 0.37);
            ck_assert(memcmp(hrl_ingnet_weights_c(net), hrl_ingnet_weights_c(net2),
                             sizeof(double) * (size_t)K * m) == 0);
            compared += K;
            hrl_ingnet_free(net);
            hrl_ingnet_free(net2);
        }
    }
    ck_assert_int_gt(compared, 0);
    hrl_ingnet_set_kernel(HRL_INGNET_KERNEL_AUTO);
    free(bref0);
    free(bk);
}
END_TEST

/* After an allocation at the last basis call's x, hrl_ingnet_basis_added reuses the other units'
 * distances and gives the bits of a fresh hrl_ingnet_basis; at another x it is the full call. */
START_TEST(basis_after_add_bit_for_bit)
{
    hrl_rng_t r;
    hrl_rng_seed(&r, 7);
    double b1[200], b2[200];
    for (int trial = 0; trial < 500; trial++) {
        int n = 2 + trial % 5, K = 1 + trial % 120;
        double x[HRL_INGNET_MAX_IN], c[HRL_INGNET_MAX_IN], w[HRL_INGNET_MAX_OUT] = {0.5, -0.5};
        hrl_ingnet_t *net = kernel_net(&r, n, 2, K, x);
        hrl_ingnet_basis(net, x, b1);
        for (int i = 0; i < n; i++) c[i] = x[i] + 0.1 * hrl_rng_gauss(&r); /* x_{k-1} near x_k */
        ck_assert_int_eq(hrl_ingnet_add(net, c, w), 0);
        if (trial % 3 == 0) x[0] += 1e-3; /* not the last call's x: a full computation */
        double a1 = hrl_ingnet_basis_added(net, x, b1);
        hrl_ingnet_t *fresh = hrl_ingnet_clone(net);
        double a2 = hrl_ingnet_basis(fresh, x, b2);
        ck_assert(memcmp(&a1, &a2, sizeof a1) == 0);
        ck_assert(memcmp(b1, b2, sizeof(double) * (size_t)(K + 1)) == 0);
        hrl_ingnet_free(fresh);
        hrl_ingnet_free(net);
    }
}
END_TEST

START_TEST(save_load_bit_for_bit)
{
    hrl_ingnet_t *net = random_net(50, 6, 2, 21);
    double x[6] = {0, 0, 0, 0, 0, 0}, w[2] = {0.5, -0.5};
    hrl_ingnet_add(net, x, w); /* one more unit, at the origin */
    size_t n1, n2;
    unsigned char *a = save_bytes(net, &n1);
    char err[200] = "";
    hrl_ingnet_t *back = load_bytes(a, n1, err, sizeof err);
    ck_assert_msg(back != NULL, "%s", err);
    unsigned char *b = save_bytes(back, &n2);
    ck_assert_uint_eq(n1, n2);
    ck_assert(memcmp(a, b, n1) == 0);
    double xs[6] = {0.1, -0.2, 0.3, 1, -1, 0.5}, y1[2], y2[2];
    hrl_ingnet_eval(net, xs, y1, NULL);
    hrl_ingnet_eval(back, xs, y2, NULL);
    ck_assert(memcmp(y1, y2, sizeof y1) == 0);
    ck_assert_int_eq(hrl_ingnet_units(back), 51);

    /* every single flipped byte is found (header: magic/version/length; body: checksum) */
    for (size_t i = 0; i < n1; i += 7) {
        a[i] ^= 0x10;
        hrl_ingnet_t *bad = load_bytes(a, n1, err, sizeof err);
        ck_assert_msg(bad == NULL, "byte %zu flipped but loaded", i);
        ck_assert(strlen(err) > 0);
        a[i] ^= 0x10;
    }
    a[n1 / 2] ^= 1;
    ck_assert_ptr_null(load_bytes(a, n1, err, sizeof err));
    ck_assert_msg(strstr(err, "checksum") != NULL, "%s", err);
    a[n1 / 2] ^= 1;
    ck_assert_ptr_null(load_bytes(a, n1 - 3, err, sizeof err));
    ck_assert_msg(strstr(err, "truncated") != NULL, "%s", err);
    const unsigned char foreign[] = "[lower]\nalpha_c = 0.02\n";
    ck_assert_ptr_null(load_bytes(foreign, sizeof foreign, err, sizeof err));
    ck_assert_msg(strstr(err, "magic") != NULL, "%s", err);
    a[4] = 9; /* version */
    ck_assert_ptr_null(load_bytes(a, n1, err, sizeof err));
    ck_assert_msg(strstr(err, "version") != NULL, "%s", err);
    free(a);
    free(b);
    hrl_ingnet_free(back);
    hrl_ingnet_free(net);
}
END_TEST

START_TEST(bad_params_refused)
{
    hrl_ingnet_params_t p;
    memset(&p, 0, sizeof p);
    p.in_dim = 2;
    p.out_dim = 1;
    p.capacity = 4;
    p.mu[0] = 1;
    ck_assert_ptr_null(hrl_ingnet_new(&p)); /* mu[1] = 0 */
    p.mu[1] = 1;
    p.capacity = 0;
    ck_assert_ptr_null(hrl_ingnet_new(&p));
    p.capacity = 4;
    p.in_dim = HRL_INGNET_MAX_IN + 1;
    ck_assert_ptr_null(hrl_ingnet_new(&p));
}
END_TEST

int main(void)
{
    Suite *s = suite_create("ingnet");
    TCase *tc = tcase_create("ingnet");
    tcase_set_timeout(tc, 60); /* kernels_bit_for_bit under ASan on a loaded machine */
    tcase_add_test(tc, two_units_by_hand);
    tcase_add_test(tc, per_dimension_widths);
    tcase_add_test(tc, normalisation_sums_to_one);
    tcase_add_test(tc, allocation_rule_edges);
    tcase_add_test(tc, no_subnormal_activations);
    tcase_add_test(tc, no_subnormal_traces);
    tcase_add_test(tc, update_form);
    tcase_add_test(tc, eigen_matches_plain_c);
    tcase_add_test(tc, kernels_bit_for_bit);
    tcase_add_test(tc, basis_after_add_bit_for_bit);
    tcase_add_test(tc, save_load_bit_for_bit);
    tcase_add_test(tc, bad_params_refused);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
