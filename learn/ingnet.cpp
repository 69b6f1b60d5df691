// INGnet with Eigen on preallocated storage: Eigen Maps over plain arrays, so the C side owns the
// memory and the hot path never allocates (checked: Eigen asserts if it would, see below). No
// activation is subnormal (hrl_ingnet_basis).
#define EIGEN_RUNTIME_NO_MALLOC // Eigen asserts on any heap use inside the guarded sections
#include <Eigen/Dense>

#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <cstring>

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
    double *w;  // [capacity][out_dim]
    double *d2; // scratch: squared scaled distances
    double *bs; // scratch: activations when the caller passes none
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
    net->w = static_cast<double *>(std::calloc(cap * p->out_dim, sizeof(double)));
    net->d2 = static_cast<double *>(std::calloc(cap, sizeof(double)));
    net->bs = static_cast<double *>(std::calloc(cap, sizeof(double)));
    if (!net->c || !net->w || !net->d2 || !net->bs) {
        hrl_ingnet_free(net);
        return nullptr;
    }
    return net;
}

void hrl_ingnet_free(hrl_ingnet_t *net)
{
    if (!net) return;
    std::free(net->c);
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
    std::memcpy(net->w, src->w, sizeof(double) * (size_t)src->K * src->p.out_dim);
    return net;
}

const hrl_ingnet_params_t *hrl_ingnet_params(const hrl_ingnet_t *net) { return &net->p; }
int hrl_ingnet_units(const hrl_ingnet_t *net) { return net->K; }
long hrl_ingnet_refused(const hrl_ingnet_t *net) { return net->refused; }
double *hrl_ingnet_weights(hrl_ingnet_t *net) { return net->w; }
const double *hrl_ingnet_weights_c(const hrl_ingnet_t *net) { return net->w; }
const double *hrl_ingnet_centers(const hrl_ingnet_t *net) { return net->c; }

double hrl_ingnet_basis(hrl_ingnet_t *net, const double *x, double *b)
{
    const int K = net->K, n = net->p.in_dim;
    if (K == 0) return 0.0;
    NoMalloc guard;
    Eigen::Map<const RowMat> C(net->c, K, n);
    Eigen::Map<const RowVec> X(x, n), M(net->p.mu, n);
    Eigen::Map<Vec> D(net->d2, K), B(b, K);
    D = ((C.rowwise() - X).array().rowwise() * M.array()).square().rowwise().sum();
    // relative to the nearest unit: the ratios are exact and nothing underflows far from all units
    const double dmin = D.minCoeff();
    // Beyond exp's normal range the activation is 0, not a subnormal (Eigen's vectorised exp never
    // returns 0: 5.6e-309 for every far unit), and so after normalising: a subnormal costs ~100
    // cycles in every sum, trace and update it reaches, and adds nothing to a sum of 1.
    far_exp(net->d2, dmin, b, K);
    const double sum = B.sum();
    for (int k = 0; k < K; k++) // IEEE division, as B /= sum; 0 stays 0
        if (b[k] != 0.0) b[k] = normal_or_0(b[k] / sum);
    return std::exp(-dmin);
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
    double sc[HRL_INGNET_MAX_OUT];
    for (int j = 0; j < m; j++) sc[j] = scale * c[j];
    // w += b_k sc, the rank-one update Eigen makes (a product, then a sum, per element); a unit
    // with b_k = 0 (most: far from x) is left as it is, which adding 0 would leave it
    for (int k = 0; k < K; k++) {
        const double bk = b[k];
        if (bk == 0.0) continue;
        double *w = net->w + (size_t)k * m;
        for (int j = 0; j < m; j++) w[j] += bk * sc[j];
    }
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
