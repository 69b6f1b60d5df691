/* Incremental normalised Gaussian network (INGnet, the paper's Appendix A): C interface over
 * ingnet.cpp (kernels chosen at run time, AVX2 or plain C, all with the bits of the Eigen reference
 * kept there), plus the same maths in plain C loops (ingnet_ref.c) for the benchmark and as a
 * cross-check. Storage is preallocated at `capacity`: nothing allocates after new. */
#ifndef HRL_LEARN_INGNET_H
#define HRL_LEARN_INGNET_H

#include <stdio.h>

#include "learn/serial.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HRL_INGNET_MAX_IN 8
#define HRL_INGNET_MAX_OUT 8

typedef struct {
    int in_dim, out_dim;
    int capacity;                 /* most units ever held; allocation beyond it is refused, counted */
    double mu[HRL_INGNET_MAX_IN]; /* inverse widths s_k = diag(mu), in 1/(the input's unit) */
    double e_max;                 /* allocate only when |error| > e_max ... */
    double a_min;                 /* ... and max_k a_k(x) < a_min (A.3) */
} hrl_ingnet_params_t;

typedef struct hrl_ingnet hrl_ingnet_t;

/* NULL on bad params (dims out of range, capacity < 1, mu <= 0) or no memory. */
hrl_ingnet_t *hrl_ingnet_new(const hrl_ingnet_params_t *p);
void hrl_ingnet_free(hrl_ingnet_t *net);
hrl_ingnet_t *hrl_ingnet_clone(const hrl_ingnet_t *net);

const hrl_ingnet_params_t *hrl_ingnet_params(const hrl_ingnet_t *net);
int hrl_ingnet_units(const hrl_ingnet_t *net);
long hrl_ingnet_refused(const hrl_ingnet_t *net); /* allocations refused at capacity */

/* Normalised activations b[0..K-1] of x (A.1, A.2), summing to one whenever K > 0 (computed
 * relative to the nearest unit, so far from every unit they still sum to one, as the paper notes).
 * Returns max_k a_k(x), or 0 when there are no units (then nothing is written). b has room for
 * `capacity` values. */
double hrl_ingnet_basis(hrl_ingnet_t *net, const double *x, double *b);
/* hrl_ingnet_basis right after one hrl_ingnet_add at the same x as the last hrl_ingnet_basis call
 * on this net (the allocation of hrl_ac_step): only the new unit's distance is computed, the rest of
 * the last call's are reused; the same bits as hrl_ingnet_basis (which it falls back to when the
 * last call was at another x or with other units). */
double hrl_ingnet_basis_added(hrl_ingnet_t *net, const double *x, double *b);

/* The kernels of hrl_ingnet_basis and hrl_ingnet_update, process-wide; all give the same bits
 * (tests/unit/test_ingnet.c): PLAIN (C loops over a structure of arrays, Eigen's SSE2 exp), AVX2
 * (four units at a time, no FMA; chosen by AUTO where the CPU has AVX2), EIGEN (the Eigen
 * expressions of issue 19's start, kept as the reference). */
enum { HRL_INGNET_KERNEL_AUTO = 0, HRL_INGNET_KERNEL_PLAIN, HRL_INGNET_KERNEL_AVX2,
       HRL_INGNET_KERNEL_EIGEN };
/* 0, or -1 for an unknown kernel or AVX2 on a CPU without it (the kernel then stays). */
int hrl_ingnet_set_kernel(int kernel);
int hrl_ingnet_kernel(void); /* the one in use (never AUTO) */
const char *hrl_ingnet_kernel_name(int kernel);

/* y[out_dim] = sum_k w_k b_k for b from hrl_ingnet_basis of a net with the same units. */
void hrl_ingnet_output(const hrl_ingnet_t *net, const double *b, double *y);
/* Both: y = f(x); b may be NULL (then an internal buffer is used). Returns max_k a_k(x). */
double hrl_ingnet_eval(hrl_ingnet_t *net, const double *x, double *y, double *b);

/* The allocation rule (A.3): when |err| > e_max and amax < a_min, adds a unit with centre x and
 * weights w (the desired output). Returns 1 added, 0 not called for, -1 called for but the net is at
 * capacity (counted in hrl_ingnet_refused). amax is max_k a_k(x) as hrl_ingnet_basis returned it. */
int hrl_ingnet_maybe_add(hrl_ingnet_t *net, const double *x, double err, double amax,
                         const double *w);
/* Unconditional add: 0, or -1 at capacity (counted). */
int hrl_ingnet_add(hrl_ingnet_t *net, const double *x, const double *w);

/* Weights, row-major [unit][out_dim], rows 0..units-1 in use; writable for learning updates. */
double *hrl_ingnet_weights(hrl_ingnet_t *net);
const double *hrl_ingnet_weights_c(const hrl_ingnet_t *net);
/* Centres, row-major [unit][in_dim]. */
const double *hrl_ingnet_centers(const hrl_ingnet_t *net);
/* The form of every gradient step here: w_kj += scale * b_k * c_j for all units k, outputs j. */
void hrl_ingnet_update(hrl_ingnet_t *net, const double *b, const double *c, double scale);

/* Serialisation: fields inside a caller's buffer (for nesting), or one framed block on a FILE*. */
void hrl_ingnet_write(const hrl_ingnet_t *net, hrl_wbuf_t *w);
hrl_ingnet_t *hrl_ingnet_read(hrl_rbuf_t *r, char *err, size_t errlen);
int hrl_ingnet_save(const hrl_ingnet_t *net, FILE *f);
hrl_ingnet_t *hrl_ingnet_load(FILE *f, char *err, size_t errlen);

/* The same maths in plain C loops (ingnet_ref.c), on the raw arrays above: K units, n inputs,
 * m outputs. Used by the benchmark and the tests; not by the learners. */
double hrl_ingnet_ref_basis(const double *centers, const double *mu, int K, int n, const double *x,
                            double *b);
void hrl_ingnet_ref_output(const double *w, int K, int m, const double *b, double *y);
void hrl_ingnet_ref_update(double *w, int K, int m, const double *b, const double *c,
                           double scale);

#ifdef __cplusplus
}
#endif
#endif
