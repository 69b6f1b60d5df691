// INGnet on preallocated storage: plain arrays (Eigen Maps over them where Eigen is used), so the C
// side owns the memory and the hot path never allocates (checked: Eigen asserts if it would, see
// below). The basis and the update run one of three kernels with the same bits (issue 19). No
// activation is subnormal (hrl_ingnet_basis).
#define EIGEN_RUNTIME_NO_MALLOC // Eigen asserts on any heap use inside the guarded sections
#include <Eigen/Dense>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define HRL_INGNET_HAVE_AVX2 1
#endif

#include "learn/ingnet.h"

using Eigen::Dynamic;
using RowMat = Eigen::Matrix<double, Dynamic, Dynamic, Eigen::RowMajor>;
using RowVec = Eigen::Matrix<double, 1, Dynamic>;
using Vec = Eigen::Matrix<double, Dynamic, 1>;
using SmallVec = Eigen::Matrix<double, Dynamic, 1, 0, HRL_INGNET_MAX_OUT, 1>;

struct hrl_ingnet {
    hrl_ingnet_params_t p;
    int K;
    long refused;
    double *c;  // [capacity][in_dim]
    double *cs; // the same centres structure of arrays: [in_dim][capacity] (the kernels' layout)
    double *w;  // [capacity][out_dim]
    double *d2; // scratch: squared scaled distances
    double *bs; // scratch: activations when the caller passes none
    // d2[0..d2_units-1] are the distances of x = d2_x (hrl_ingnet_basis_added reuses them)
    int d2_units;
    double d2_x[HRL_INGNET_MAX_IN];
};

namespace {
// The flag is process-global; only relaxing it from another thread can race, never a false assert,
// as long as nothing else in the process allocates through Eigen concurrently.
struct NoMalloc {
    NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
    ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

bool params_ok(const hrl_ingnet_params_t *p)
{
    if (p->in_dim < 1 || p->in_dim > HRL_INGNET_MAX_IN) return false;
    if (p->out_dim < 1 || p->out_dim > HRL_INGNET_MAX_OUT) return false;
    if (p->capacity < 1 || p->capacity > (1 << 24)) return false;
    for (int i = 0; i < p->in_dim; i++)
        if (!(p->mu[i] > 0.0) || !std::isfinite(p->mu[i])) return false;
    return std::isfinite(p->e_max) && std::isfinite(p->a_min);
}

inline double normal_or_0(double v) { return v >= DBL_MIN ? v : 0.0; }

// b[k] = exp(dmin - d[k]) or 0 below DBL_MIN, element for element what Eigen's `B = (dmin - D.array()).exp()` gives
// (its packet exp on the packets of the aligned middle, std::exp on the elements before and after,
// as Eigen's assignment loop splits them), except that a packet whose every exponent is below -709
// is not computed: its values would be below DBL_MIN, which the caller makes 0 anyway. Most units
// are that far from any one state, so most of the exp work goes.
void far_exp(const double *d, double dmin, double *b, int K)
{
    using Packet = Eigen::internal::packet_traits<double>::type;
    constexpr int PS = Eigen::internal::packet_traits<double>::size;
    constexpr double FAR = -709.0; // exp(-709) = 1.2e-308 < DBL_MIN
    const Eigen::Index n = K;
    const Eigen::Index start =
        PS > 1 ? Eigen::internal::first_aligned<PS * int(sizeof(double))>(b, n) : n;
    const Eigen::Index end = start + ((n - start) / PS) * PS;
    for (Eigen::Index k = 0; k < start; k++) b[k] = normal_or_0(std::exp(dmin - d[k]));
    const Packet pm = Eigen::internal::pset1<Packet>(dmin);
    for (Eigen::Index k = start; k < end; k += PS) {
        Packet a = Eigen::internal::psub(pm, Eigen::internal::ploadu<Packet>(d + k));
        double t[PS];
        Eigen::internal::pstoreu(t, a);
        bool far = true;
        for (int i = 0; i < PS; i++) far = far && t[i] < FAR;
        if (far) {
            Eigen::internal::pstore(b + k, Eigen::internal::pset1<Packet>(0.0));
        } else { // and below DBL_MIN: 0
            Packet e = Eigen::internal::pexp(a);
            Packet keep = Eigen::internal::pcmp_le(Eigen::internal::pset1<Packet>(DBL_MIN), e);
            Eigen::internal::pstore(b + k, Eigen::internal::pand(e, keep));
        }
    }
    for (Eigen::Index k = end; k < n; k++) b[k] = normal_or_0(std::exp(dmin - d[k]));
}

// ---- the kernels (issue 19). Every kernel gives the bits of the Eigen path above, element for
// element: the same IEEE operations in the same order on each unit, only more units at a time.

// d[k] = sum_i ((c_ik - x_i) mu_i)^2, summed i = 0, 1, ... as Eigen's scalar row sum does
void dist_plain(const double *cs, int cap, const double *x, const double *mu, int n, int K,
                double *d)
{
    for (int k = 0; k < K; k++) {
        double z = (cs[k] - x[0]) * mu[0];
        d[k] = z * z;
    }
    for (int i = 1; i < n; i++) {
        const double *ci = cs + (size_t)i * cap;
        for (int k = 0; k < K; k++) {
            double z = (ci[k] - x[i]) * mu[i];
            d[k] = d[k] + z * z;
        }
    }
}

// b[k] != 0: normal_or_0(b[k] / sum); 0 stays 0
void norm_plain(double *b, int K, double sum)
{
    for (int k = 0; k < K; k++)
        if (b[k] != 0.0) b[k] = normal_or_0(b[k] / sum);
}

void update_plain(double *wt, int K, int m, const double *b, const double *sc)
{
    for (int k = 0; k < K; k++) {
        const double bk = b[k];
        if (bk == 0.0) continue;
        double *w = wt + (size_t)k * m;
        for (int j = 0; j < m; j++) w[j] += bk * sc[j];
    }
}

#ifdef HRL_INGNET_HAVE_AVX2
// No FMA anywhere here: a fused multiply-add rounds once where Eigen's SSE2 path rounds twice.
#define AVX2 __attribute__((target("avx2")))

AVX2 void dist_avx2(const double *cs, int cap, const double *x, const double *mu, int n, int K,
                    double *d)
{
    int k = 0;
    for (; k + 4 <= K; k += 4) {
        __m256d z = _mm256_mul_pd(_mm256_sub_pd(_mm256_loadu_pd(cs + k), _mm256_set1_pd(x[0])),
                                  _mm256_set1_pd(mu[0]));
        __m256d acc = _mm256_mul_pd(z, z);
        for (int i = 1; i < n; i++) {
            z = _mm256_mul_pd(
                _mm256_sub_pd(_mm256_loadu_pd(cs + (size_t)i * cap + k), _mm256_set1_pd(x[i])),
                _mm256_set1_pd(mu[i]));
            acc = _mm256_add_pd(acc, _mm256_mul_pd(z, z));
        }
        _mm256_storeu_pd(d + k, acc);
    }
    for (; k < K; k++) {
        double z = (cs[k] - x[0]) * mu[0], s = z * z;
        for (int i = 1; i < n; i++) {
            z = (cs[(size_t)i * cap + k] - x[i]) * mu[i];
            s = s + z * z;
        }
        d[k] = s;
    }
}

// Eigen 3.4's pexp_double with its SSE2 pldexp, four lanes at a time: the same operations, so the
// same bits as Eigen's Packet2d pexp (checked bit for bit in tests/unit/test_ingnet.c)
AVX2 inline __m256d pexp4(__m256d x0)
{
    __m256d x = _mm256_max_pd(_mm256_min_pd(x0, _mm256_set1_pd(709.784)), _mm256_set1_pd(-709.784));
    __m256d fx = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(1.4426950408889634073599), x),
                               _mm256_set1_pd(0.5));
    fx = _mm256_floor_pd(fx);
    __m256d tmp = _mm256_mul_pd(fx, _mm256_set1_pd(0.693145751953125));
    __m256d z = _mm256_mul_pd(fx, _mm256_set1_pd(1.42860682030941723212e-6));
    x = _mm256_sub_pd(x, tmp);
    x = _mm256_sub_pd(x, z);
    __m256d x2 = _mm256_mul_pd(x, x);
    __m256d px = _mm256_set1_pd(1.26177193074810590878e-4);
    px = _mm256_add_pd(_mm256_mul_pd(px, x2), _mm256_set1_pd(3.02994407707441961300e-2));
    px = _mm256_add_pd(_mm256_mul_pd(px, x2), _mm256_set1_pd(9.99999999999999999910e-1));
    px = _mm256_mul_pd(px, x);
    __m256d qx = _mm256_set1_pd(3.00198505138664455042e-6);
    qx = _mm256_add_pd(_mm256_mul_pd(qx, x2), _mm256_set1_pd(2.52448340349684104192e-3));
    qx = _mm256_add_pd(_mm256_mul_pd(qx, x2), _mm256_set1_pd(2.27265548208155028766e-1));
    qx = _mm256_add_pd(_mm256_mul_pd(qx, x2), _mm256_set1_pd(2.00000000000000000009e0));
    x = _mm256_div_pd(px, _mm256_sub_pd(qx, px));
    x = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(2.0), x), _mm256_set1_pd(1.0));
    // pldexp: e clamped to +-2099, 2^e as 2^b 2^b 2^b 2^(e - 3b), b = e >> 2
    __m256d e = _mm256_min_pd(_mm256_max_pd(fx, _mm256_set1_pd(-2099.0)), _mm256_set1_pd(2099.0));
    __m128i ei = _mm256_cvtpd_epi32(e);
    __m128i b = _mm_srai_epi32(ei, 2);
    const __m256i bias = _mm256_set1_epi64x(1023);
    __m256d c = _mm256_castsi256_pd(
        _mm256_slli_epi64(_mm256_add_epi64(_mm256_cvtepi32_epi64(b), bias), 52));
    __m256d out = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(x, c), c), c);
    b = _mm_sub_epi32(_mm_sub_epi32(_mm_sub_epi32(ei, b), b), b);
    c = _mm256_castsi256_pd(
        _mm256_slli_epi64(_mm256_add_epi64(_mm256_cvtepi32_epi64(b), bias), 52));
    out = _mm256_mul_pd(out, c);
    return _mm256_max_pd(x0, out); // Eigen's pmax(out, x0) is _mm_max_pd(x0, out)
}

// far_exp's result with four lanes at a time: lanes [start, end) as Eigen's packets (a lane whose
// exponent is below -709 gives a value below DBL_MIN, made 0, whether computed or skipped), the
// elements before and after with std::exp, as Eigen splits them
AVX2 void far_exp_avx2(const double *d, double dmin, double *b, int K)
{
    constexpr double FAR = -709.0;
    const Eigen::Index n = K;
    const Eigen::Index start = Eigen::internal::first_aligned<16>(b, n);
    const Eigen::Index end = start + ((n - start) / 2) * 2;
    for (Eigen::Index k = 0; k < start; k++) b[k] = normal_or_0(std::exp(dmin - d[k]));
    const __m256d pm = _mm256_set1_pd(dmin), far = _mm256_set1_pd(FAR),
                  lo = _mm256_set1_pd(DBL_MIN);
    Eigen::Index k = start;
    for (; k + 4 <= end; k += 4) {
        __m256d a = _mm256_sub_pd(pm, _mm256_loadu_pd(d + k));
        if (_mm256_movemask_pd(_mm256_cmp_pd(a, far, _CMP_LT_OQ)) == 0xf) {
            _mm256_storeu_pd(b + k, _mm256_setzero_pd());
            continue;
        }
        __m256d e = pexp4(a);
        _mm256_storeu_pd(b + k, _mm256_and_pd(e, _mm256_cmp_pd(lo, e, _CMP_LE_OQ)));
    }
    if (k < end) { // one packet of two left
        __m256d a = _mm256_sub_pd(pm, _mm256_castpd128_pd256(_mm_loadu_pd(d + k)));
        __m256d e = pexp4(a);
        e = _mm256_and_pd(e, _mm256_cmp_pd(lo, e, _CMP_LE_OQ));
        _mm_storeu_pd(b + k, _mm256_castpd256_pd128(e));
    }
    for (k = end; k < n; k++) b[k] = normal_or_0(std::exp(dmin - d[k]));
}

AVX2 void norm_avx2(double *b, int K, double sum)
{
    const __m256d s = _mm256_set1_pd(sum), lo = _mm256_set1_pd(DBL_MIN);
    int k = 0;
    for (; k + 4 <= K; k += 4) {
        __m256d q = _mm256_div_pd(_mm256_loadu_pd(b + k), s);
        _mm256_storeu_pd(b + k, _mm256_and_pd(q, _mm256_cmp_pd(lo, q, _CMP_LE_OQ)));
    }
    norm_plain(b + k, K - k, sum);
}

// w += b_k sc, a product then a sum per element; a unit with b_k = 0 keeps its weights as they are
AVX2 void update_avx2(double *wt, int K, int m, const double *b, const double *sc)
{
    const __m256d zero = _mm256_setzero_pd();
    int k = 0;
    if (m == 1) {
        const __m256d s = _mm256_set1_pd(sc[0]);
        for (; k + 4 <= K; k += 4) {
            __m256d bk = _mm256_loadu_pd(b + k), w = _mm256_loadu_pd(wt + k);
            __m256d u = _mm256_add_pd(w, _mm256_mul_pd(bk, s));
            _mm256_storeu_pd(wt + k, _mm256_blendv_pd(u, w, _mm256_cmp_pd(bk, zero, _CMP_EQ_OQ)));
        }
    } else if (m == 2) {
        const __m256d s = _mm256_setr_pd(sc[0], sc[1], sc[0], sc[1]);
        for (; k + 2 <= K; k += 2) {
            __m256d bk = _mm256_setr_pd(b[k], b[k], b[k + 1], b[k + 1]);
            __m256d w = _mm256_loadu_pd(wt + (size_t)k * 2);
            __m256d u = _mm256_add_pd(w, _mm256_mul_pd(bk, s));
            _mm256_storeu_pd(wt + (size_t)k * 2,
                             _mm256_blendv_pd(u, w, _mm256_cmp_pd(bk, zero, _CMP_EQ_OQ)));
        }
    }
    update_plain(wt + (size_t)k * m, K - k, m, b + k, sc);
}
#undef AVX2
#endif

// HRL_INGNET_KERNEL_*: which one hrl_ingnet_basis and hrl_ingnet_update use
int g_kernel = -1; // not chosen yet

int kernel_now()
{
    if (g_kernel < 0) {
        int k = HRL_INGNET_KERNEL_PLAIN;
#ifdef HRL_INGNET_HAVE_AVX2
        if (__builtin_cpu_supports("avx2")) k = HRL_INGNET_KERNEL_AVX2;
#endif
        g_kernel = k;
    }
    return g_kernel;
}
} // namespace

extern "C" {

hrl_ingnet_t *hrl_ingnet_new(const hrl_ingnet_params_t *p)
{
    if (!p || !params_ok(p)) return nullptr;
    auto *net = static_cast<hrl_ingnet_t *>(std::calloc(1, sizeof(hrl_ingnet_t)));
    if (!net) return nullptr;
    net->p = *p;
    for (int i = p->in_dim; i < HRL_INGNET_MAX_IN; i++) net->p.mu[i] = 0.0;
    size_t cap = (size_t)p->capacity;
    net->c = static_cast<double *>(std::calloc(cap * p->in_dim, sizeof(double)));
    net->cs = static_cast<double *>(std::calloc(cap * p->in_dim, sizeof(double)));
    net->w = static_cast<double *>(std::calloc(cap * p->out_dim, sizeof(double)));
    net->d2 = static_cast<double *>(std::calloc(cap, sizeof(double)));
    net->bs = static_cast<double *>(std::calloc(cap, sizeof(double)));
    if (!net->c || !net->cs || !net->w || !net->d2 || !net->bs) {
        hrl_ingnet_free(net);
        return nullptr;
    }
    return net;
}

void hrl_ingnet_free(hrl_ingnet_t *net)
{
    if (!net) return;
    std::free(net->c);
    std::free(net->cs);
    std::free(net->w);
    std::free(net->d2);
    std::free(net->bs);
    std::free(net);
}

hrl_ingnet_t *hrl_ingnet_clone(const hrl_ingnet_t *src)
{
    hrl_ingnet_t *net = hrl_ingnet_new(&src->p);
    if (!net) return nullptr;
    net->K = src->K;
    net->refused = src->refused;
    std::memcpy(net->c, src->c, sizeof(double) * (size_t)src->K * src->p.in_dim);
    std::memcpy(net->cs, src->cs, sizeof(double) * (size_t)src->p.capacity * src->p.in_dim);
    std::memcpy(net->w, src->w, sizeof(double) * (size_t)src->K * src->p.out_dim);
    return net;
}

const hrl_ingnet_params_t *hrl_ingnet_params(const hrl_ingnet_t *net) { return &net->p; }
int hrl_ingnet_units(const hrl_ingnet_t *net) { return net->K; }
long hrl_ingnet_refused(const hrl_ingnet_t *net) { return net->refused; }
double *hrl_ingnet_weights(hrl_ingnet_t *net) { return net->w; }
const double *hrl_ingnet_weights_c(const hrl_ingnet_t *net) { return net->w; }
const double *hrl_ingnet_centers(const hrl_ingnet_t *net) { return net->c; }

// The distances of units [from, K) to x into d2 (those below `from` are d2's already), then b.
static double basis_from(hrl_ingnet_t *net, const double *x, double *b, int from)
{
    const int K = net->K, n = net->p.in_dim, cap = net->p.capacity;
    if (K == 0) return 0.0;
    const int kern = kernel_now();
    NoMalloc guard;
    Eigen::Map<Vec> D(net->d2, K), B(b, K);
    if (kern == HRL_INGNET_KERNEL_EIGEN) { // the reference: Eigen's expressions on the row-major centres
        Eigen::Map<const RowMat> C(net->c, K, n);
        Eigen::Map<const RowVec> X(x, n), M(net->p.mu, n);
        D = ((C.rowwise() - X).array().rowwise() * M.array()).square().rowwise().sum();
    } else if (from < K) {
#ifdef HRL_INGNET_HAVE_AVX2
        if (kern == HRL_INGNET_KERNEL_AVX2)
            dist_avx2(net->cs + from, cap, x, net->p.mu, n, K - from, net->d2 + from);
        else
#endif
            dist_plain(net->cs + from, cap, x, net->p.mu, n, K - from, net->d2 + from);
    }
    net->d2_units = K;
    std::memcpy(net->d2_x, x, sizeof(double) * n);
    if (kern == HRL_INGNET_KERNEL_EIGEN) {
        // every unit's exp (Eigen's packet exp: the zeroing is a separate pass, so it stays
        // vectorised), then the rule of no subnormal activations, the one step Eigen does not make
        const double dmin = D.minCoeff();
        B = (dmin - D.array()).exp();
        B = B.unaryExpr(&normal_or_0);
        B /= B.sum();
        B = B.unaryExpr(&normal_or_0);
        return std::exp(-dmin);
    }
    // relative to the nearest unit: the ratios are exact and nothing underflows far from all units
    double dmin = net->d2[0];
    for (int k = 1; k < K; k++) dmin = net->d2[k] < dmin ? net->d2[k] : dmin;
    // Beyond exp's normal range the activation is 0, not a subnormal (Eigen's vectorised exp never
    // returns 0: 5.6e-309 for every far unit), and so after normalising: a subnormal costs ~100
    // cycles in every sum, trace and update it reaches, and adds nothing to a sum of 1.
#ifdef HRL_INGNET_HAVE_AVX2
    if (kern == HRL_INGNET_KERNEL_AVX2) far_exp_avx2(net->d2, dmin, b, K);
    else
#endif
        far_exp(net->d2, dmin, b, K);
    const double sum = B.sum(); // Eigen's order of the sum, whatever the kernel
#ifdef HRL_INGNET_HAVE_AVX2
    if (kern == HRL_INGNET_KERNEL_AVX2) norm_avx2(b, K, sum);
    else
#endif
        norm_plain(b, K, sum); // IEEE division, as B /= sum; 0 stays 0
    return std::exp(-dmin);
}

double hrl_ingnet_basis(hrl_ingnet_t *net, const double *x, double *b)
{
    return basis_from(net, x, b, 0);
}

double hrl_ingnet_basis_added(hrl_ingnet_t *net, const double *x, double *b)
{
    const int n = net->p.in_dim;
    int from = 0;
    if (net->K >= 1 && net->d2_units == net->K - 1 &&
        std::memcmp(net->d2_x, x, sizeof(double) * n) == 0)
        from = net->K - 1; // only the new unit's distance is new
    return basis_from(net, x, b, from);
}

int hrl_ingnet_set_kernel(int kernel)
{
    if (kernel == HRL_INGNET_KERNEL_AUTO) {
        g_kernel = -1;
        kernel_now();
        return 0;
    }
    if (kernel != HRL_INGNET_KERNEL_PLAIN && kernel != HRL_INGNET_KERNEL_EIGEN &&
        kernel != HRL_INGNET_KERNEL_AVX2)
        return -1;
#ifdef HRL_INGNET_HAVE_AVX2
    if (kernel == HRL_INGNET_KERNEL_AVX2 && !__builtin_cpu_supports("avx2")) return -1;
#else
    if (kernel == HRL_INGNET_KERNEL_AVX2) return -1;
#endif
    g_kernel = kernel;
    return 0;
}

int hrl_ingnet_kernel(void) { return kernel_now(); }

const char *hrl_ingnet_kernel_name(int kernel)
{
    switch (kernel) {
    case HRL_INGNET_KERNEL_PLAIN: return "plain";
    case HRL_INGNET_KERNEL_AVX2: return "avx2";
    case HRL_INGNET_KERNEL_EIGEN: return "eigen";
    default: return "auto";
    }
}

void hrl_ingnet_output(const hrl_ingnet_t *net, const double *b, double *y)
{
    const int K = net->K, m = net->p.out_dim;
    Eigen::Map<Vec> Y(y, m);
    if (K == 0) {
        Y.setZero();
        return;
    }
    NoMalloc guard;
    Eigen::Map<const RowMat> W(net->w, K, m);
    Eigen::Map<const Vec> B(b, K);
    Y.noalias() = W.transpose() * B;
}

double hrl_ingnet_eval(hrl_ingnet_t *net, const double *x, double *y, double *b)
{
    if (!b) b = net->bs;
    double amax = hrl_ingnet_basis(net, x, b);
    hrl_ingnet_output(net, b, y);
    return amax;
}

int hrl_ingnet_add(hrl_ingnet_t *net, const double *x, const double *w)
{
    if (net->K >= net->p.capacity) {
        net->refused++;
        return -1;
    }
    const int k = net->K++;
    std::memcpy(net->c + (size_t)k * net->p.in_dim, x, sizeof(double) * net->p.in_dim);
    for (int i = 0; i < net->p.in_dim; i++) net->cs[(size_t)i * net->p.capacity + k] = x[i];
    std::memcpy(net->w + (size_t)k * net->p.out_dim, w, sizeof(double) * net->p.out_dim);
    return 0;
}

int hrl_ingnet_maybe_add(hrl_ingnet_t *net, const double *x, double err, double amax,
                         const double *w)
{
    if (!(std::fabs(err) > net->p.e_max && amax < net->p.a_min)) return 0;
    return hrl_ingnet_add(net, x, w) == 0 ? 1 : -1;
}

void hrl_ingnet_update(hrl_ingnet_t *net, const double *b, const double *c, double scale)
{
    const int K = net->K, m = net->p.out_dim;
    if (K == 0) return;
    if (kernel_now() == HRL_INGNET_KERNEL_EIGEN) { // the reference: Eigen's rank-one update
        NoMalloc guard;
        Eigen::Map<RowMat> W(net->w, K, m);
        Eigen::Map<const Vec> B(b, K);
        SmallVec s = scale * Eigen::Map<const Vec>(c, m); // bounded size: on the stack
        W.noalias() += B * s.transpose();
        return;
    }
    double sc[HRL_INGNET_MAX_OUT];
    for (int j = 0; j < m; j++) sc[j] = scale * c[j];
    // w += b_k sc, the rank-one update Eigen makes (a product, then a sum, per element); a unit
    // with b_k = 0 (most: far from x) is left as it is, which adding 0 would leave it
#ifdef HRL_INGNET_HAVE_AVX2
    if (kernel_now() == HRL_INGNET_KERNEL_AVX2) {
        update_avx2(net->w, K, m, b, sc);
        return;
    }
#endif
    update_plain(net->w, K, m, b, sc);
}

void hrl_ingnet_write(const hrl_ingnet_t *net, hrl_wbuf_t *w)
{
    const hrl_ingnet_params_t *p = &net->p;
    hrl_wbuf_i32(w, p->in_dim);
    hrl_wbuf_i32(w, p->out_dim);
    hrl_wbuf_i32(w, p->capacity);
    w->at.field = "parameters";
    hrl_wbuf_f64s(w, p->mu, (size_t)p->in_dim);
    hrl_wbuf_f64(w, p->e_max);
    hrl_wbuf_f64(w, p->a_min);
    hrl_wbuf_i32(w, net->K);
    hrl_wbuf_i64(w, net->refused);
    w->at.field = "centres";
    hrl_wbuf_f64s(w, net->c, (size_t)net->K * p->in_dim);
    w->at.field = "weights";
    hrl_wbuf_f64s(w, net->w, (size_t)net->K * p->out_dim);
    w->at.field = nullptr;
}

hrl_ingnet_t *hrl_ingnet_read(hrl_rbuf_t *r, char *err, size_t errlen)
{
    hrl_ingnet_params_t p;
    std::memset(&p, 0, sizeof p);
    p.in_dim = hrl_rbuf_i32(r);
    p.out_dim = hrl_rbuf_i32(r);
    p.capacity = hrl_rbuf_i32(r);
    if (r->err || p.in_dim < 1 || p.in_dim > HRL_INGNET_MAX_IN) {
        std::snprintf(err, errlen, "INGnet record damaged (input dimension)");
        return nullptr;
    }
    r->at.field = "parameters";
    hrl_rbuf_f64s(r, p.mu, (size_t)p.in_dim);
    p.e_max = hrl_rbuf_f64(r);
    p.a_min = hrl_rbuf_f64(r);
    int K = hrl_rbuf_i32(r);
    long refused = (long)hrl_rbuf_i64(r);
    if (r->err || !params_ok(&p) || K < 0 || K > p.capacity || refused < 0) {
        std::snprintf(err, errlen, "INGnet record damaged (parameters)");
        return nullptr;
    }
    // the units stored must be there before the capacity is allocated, and the capacity bounded
    const uint64_t per_unit = 8u * (uint64_t)(p.in_dim + p.out_dim + 2);
    if ((uint64_t)K * (p.in_dim + p.out_dim) * 8u > hrl_rbuf_left(r) ||
        (uint64_t)p.capacity * per_unit > HRL_SER_MAX_STATE) {
        std::snprintf(err, errlen, "INGnet record damaged (%d units of %d claimed)", K, p.capacity);
        return nullptr;
    }
    hrl_ingnet_t *net = hrl_ingnet_new(&p);
    if (!net) {
        std::snprintf(err, errlen, "out of memory for an INGnet of %d units", p.capacity);
        return nullptr;
    }
    net->K = K;
    net->refused = refused;
    r->at.field = "centres";
    hrl_rbuf_f64s(r, net->c, (size_t)K * p.in_dim);
    r->at.field = "weights";
    hrl_rbuf_f64s(r, net->w, (size_t)K * p.out_dim);
    r->at.field = nullptr;
    for (int k = 0; k < K; k++)
        for (int i = 0; i < p.in_dim; i++)
            net->cs[(size_t)i * p.capacity + k] = net->c[(size_t)k * p.in_dim + i];
    if (r->err || r->bad[0]) {
        hrl_ingnet_free(net);
        if (r->err) std::snprintf(err, errlen, "INGnet record truncated");
        else std::snprintf(err, errlen, "INGnet record refused: non-finite value in %s", r->bad);
        return nullptr;
    }
    return net;
}

int hrl_ingnet_save(const hrl_ingnet_t *net, FILE *f)
{
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_ingnet_write(net, &w);
    int rc = hrl_ser_write_block(f, "HRLN", 1, &w);
    hrl_wbuf_free(&w);
    return rc;
}

hrl_ingnet_t *hrl_ingnet_load(FILE *f, char *err, size_t errlen)
{
    uint8_t *buf;
    size_t len;
    if (hrl_ser_read_block(f, "HRLN", 1, &buf, &len, err, errlen) != 0) return nullptr;
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, buf, len);
    hrl_ingnet_t *net = hrl_ingnet_read(&r, err, errlen);
    if (net && r.pos != len) {
        hrl_ingnet_free(net);
        net = nullptr;
        std::snprintf(err, errlen, "INGnet checkpoint damaged (trailing bytes)");
    }
    std::free(buf);
    return net;
}

} // extern "C"
