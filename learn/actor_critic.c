/* Continuous TD actor-critic on two INGnets with shared units; the discretisation is written out in
 * actor_critic.h and docs/learning.md, and this file follows it line by line. */
#include "learn/actor_critic.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

struct hrl_ac {
    hrl_ac_params_t p;
    int nx, nu;
    hrl_ingnet_t *critic, *actor;
    double *e;      /* [capacity] eligibility traces; 0 beyond the units in use */
    double *b_prev; /* [capacity] b(x_{k-1}) */
    double *b_cur;  /* [capacity] b(x_k) */
    double *b_tmp;  /* [capacity] for hrl_ac_value */
    double *z;      /* [capacity * nu] the actor's eligibility traces (actor_kappa > 0) */
    double x_prev[HRL_INGNET_MAX_IN];
    double amax_prev;
    double sigma_prev;
    double n[HRL_AC_MAX_NU]; /* noise of the interval under way */
    int have_prev;
    long updates;
    /* derived from p, never saved */
    double gamma, rho, trace_gain, rho_n, noise_gain, noise_sd, lr_c, lr_a, rho_a;
};

void hrl_ac_params_default(hrl_ac_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->alpha_c = 0.02;
    p->alpha_a = 0.02;
    p->tau = 0.5;
    p->kappa = 0.1;
    p->tau_n = 0.1;
    p->V1 = 0.5;
    p->sigma_modulate = 1;
    p->dt = 0.01;
    p->rate_per_second = 0;
    p->critic_init = HRL_AC_INIT_TARGET;
    p->capacity = 2000;
    p->mu_angle = 0.035;
    p->mu_rate = 0.0087;
    p->e_max = 0.0;
    p->a_min = 0.4;
    p->noise_scale = HRL_AC_NOISE_UNIT;
    p->sigma_normalised = 0;
    p->V0 = -0.5;
    p->actor_kappa = 0.0;
}

int hrl_ac_params_read(hrl_ac_params_t *p, hrl_cfg_t *cfg, const char *sec)
{
    static const char *const per[] = {"step", "second", NULL};
    static const char *const init[] = {"target", "value", NULL};
    p->alpha_c = hrl_cfg_double(cfg, sec, "alpha_c", p->alpha_c, 0.0, 100.0);
    p->alpha_a = hrl_cfg_double(cfg, sec, "alpha_a", p->alpha_a, 0.0, 100.0);
    p->tau = hrl_cfg_double(cfg, sec, "tau", p->tau, 1e-3, 1e3);
    p->kappa = hrl_cfg_double(cfg, sec, "kappa", p->kappa, 1e-4, 1e3);
    p->tau_n = hrl_cfg_double(cfg, sec, "tau_n", p->tau_n, 1e-4, 1e3);
    p->V1 = hrl_cfg_double(cfg, sec, "V1", p->V1, -1e3, 1e3);
    p->sigma_modulate = hrl_cfg_bool(cfg, sec, "sigma_modulate", p->sigma_modulate != 0);
    p->dt = hrl_cfg_double(cfg, sec, "dt", p->dt, 1e-4, 1.0);
    p->rate_per_second = hrl_cfg_choice(cfg, sec, "rate_per", per, p->rate_per_second);
    p->critic_init = hrl_cfg_choice(cfg, sec, "critic_init", init, p->critic_init);
    p->capacity = (int)hrl_cfg_int(cfg, sec, "capacity", p->capacity, 1, 1 << 24);
    p->mu_angle = hrl_cfg_double(cfg, sec, "mu_angle", p->mu_angle, 1e-6, 1e3);
    p->mu_rate = hrl_cfg_double(cfg, sec, "mu_rate", p->mu_rate, 1e-6, 1e3);
    p->e_max = hrl_cfg_double(cfg, sec, "e_max", p->e_max, 0.0, 1e9);
    p->a_min = hrl_cfg_double(cfg, sec, "a_min", p->a_min, 0.0, 1.0);
    static const char *const scales[] = {"unit", "white", NULL};
    p->noise_scale = hrl_cfg_choice(cfg, sec, "noise_scale", scales, p->noise_scale);
    static const char *const mods[] = {"paper", "normalised", NULL};
    p->sigma_normalised = hrl_cfg_choice(cfg, sec, "sigma_modulation", mods, p->sigma_normalised);
    p->V0 = hrl_cfg_double(cfg, sec, "V0", p->V0, -1e3, 1e3);
    p->actor_kappa = hrl_cfg_double(cfg, sec, "actor_kappa", p->actor_kappa, 0.0, 1e3);
    if (p->sigma_normalised && !(p->V0 < p->V1))
        hrl_cfg_fail(cfg, "[%s] V0 = %g must be below V1 = %g", sec, p->V0, p->V1);
    return hrl_cfg_error(cfg) ? -1 : 0;
}

static int params_ok(const hrl_ac_params_t *p)
{
    return p->tau > 0 && p->kappa > 0 && p->tau_n > 0 && p->dt > 0 && p->dt < p->tau &&
           p->capacity >= 1 && p->mu_angle > 0 && p->mu_rate > 0 && p->alpha_c >= 0 &&
           p->alpha_a >= 0 && (p->critic_init == HRL_AC_INIT_TARGET ||
                               p->critic_init == HRL_AC_INIT_VALUE) &&
           (!p->sigma_normalised || p->V0 < p->V1) && p->actor_kappa >= 0;
}

static void derive(hrl_ac_t *ac)
{
    const hrl_ac_params_t *p = &ac->p;
    ac->gamma = 1.0 - p->dt / p->tau;
    ac->rho = exp(-p->dt / p->kappa);
    ac->trace_gain = p->kappa * (1.0 - ac->rho); /* exact integral of b held over one step */
    ac->rho_n = exp(-p->dt / p->tau_n);
    ac->noise_sd = p->noise_scale == HRL_AC_NOISE_WHITE ? sqrt(1.0 / (2.0 * p->tau_n)) : 1.0;
    ac->noise_gain = ac->noise_sd * sqrt(1.0 - ac->rho_n * ac->rho_n); /* stationary sd noise_sd */
    ac->lr_c = p->alpha_c * (p->rate_per_second ? p->dt : 1.0);
    ac->lr_a = p->alpha_a * (p->rate_per_second ? p->dt : 1.0);
    ac->rho_a = p->actor_kappa > 0 ? exp(-p->dt / p->actor_kappa) : 0.0;
}

static hrl_ac_t *alloc_ac(const hrl_ac_params_t *p, int nx, int nu, int make_nets)
{
    if (!p || !params_ok(p) || nx < 1 || nx > HRL_INGNET_MAX_IN || nu < 1 || nu > HRL_AC_MAX_NU)
        return NULL;
    hrl_ac_t *ac = calloc(1, sizeof *ac);
    if (!ac) return NULL;
    ac->p = *p;
    ac->nx = nx;
    ac->nu = nu;
    size_t cap = (size_t)p->capacity;
    ac->e = calloc(cap, sizeof(double));
    ac->b_prev = calloc(cap, sizeof(double));
    ac->b_cur = calloc(cap, sizeof(double));
    ac->b_tmp = calloc(cap, sizeof(double));
    ac->z = calloc(cap * (size_t)nu, sizeof(double));
    if (!ac->e || !ac->b_prev || !ac->b_cur || !ac->b_tmp || !ac->z) goto fail;
    if (make_nets) {
        hrl_ingnet_params_t np;
        memset(&np, 0, sizeof np);
        np.in_dim = nx;
        np.capacity = p->capacity;
        np.e_max = p->e_max;
        np.a_min = p->a_min;
        int nang = nx / 2 + nx % 2; /* the angles come first */
        for (int i = 0; i < nx; i++)
            np.mu[i] = (i < nang ? p->mu_angle : p->mu_rate) / HRL_DEG; /* per deg -> per rad */
        np.out_dim = 1;
        ac->critic = hrl_ingnet_new(&np);
        np.out_dim = nu;
        ac->actor = hrl_ingnet_new(&np);
        if (!ac->critic || !ac->actor) goto fail;
    }
    derive(ac);
    return ac;
fail:
    hrl_ac_free(ac);
    return NULL;
}

hrl_ac_t *hrl_ac_new(const hrl_ac_params_t *p, int nx, int nu) { return alloc_ac(p, nx, nu, 1); }

void hrl_ac_free(hrl_ac_t *ac)
{
    if (!ac) return;
    hrl_ingnet_free(ac->critic);
    hrl_ingnet_free(ac->actor);
    free(ac->e);
    free(ac->b_prev);
    free(ac->b_cur);
    free(ac->b_tmp);
    free(ac->z);
    free(ac);
}

void hrl_ac_begin(hrl_ac_t *ac, hrl_rng_t *rng)
{
    memset(ac->e, 0, sizeof(double) * (size_t)ac->p.capacity);
    memset(ac->z, 0, sizeof(double) * (size_t)ac->p.capacity * (size_t)ac->nu);
    for (int j = 0; j < ac->nu; j++) ac->n[j] = ac->noise_sd * hrl_rng_gauss(rng);
    ac->have_prev = 0;
    ac->sigma_prev = 0.0;
    ac->amax_prev = 0.0;
}

static double dot(const double *a, const double *b, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++) s += a[i] * b[i];
    return s;
}

/* The TD update of the interval from x_{k-1} (b_prev) with error delta, then the allocation rule
 * at x_{k-1}. Vprev is V(x_{k-1}) before the update; returns 1 when a unit was added. */
static int learn(hrl_ac_t *ac, double delta, double Vprev)
{
    const int K = hrl_ingnet_units(ac->critic);
    for (int i = 0; i < K; i++) { /* a trace decayed below the normal range is 0 (issue 19) */
        double v = ac->rho * ac->e[i] + ac->trace_gain * ac->b_prev[i];
        ac->e[i] = fabs(v) >= DBL_MIN ? v : 0.0;
    }
    const double one = 1.0;
    hrl_ingnet_update(ac->critic, ac->e, &one, ac->lr_c * delta);
    if (ac->p.actor_kappa > 0) {
        double *w = hrl_ingnet_weights(ac->actor), g = (1.0 - ac->rho_a) * ac->sigma_prev;
        for (int i = 0; i < K; i++)
            for (int j = 0; j < ac->nu; j++) {
                double *z = &ac->z[i * ac->nu + j];
                *z = ac->rho_a * *z + g * ac->n[j] * ac->b_prev[i];
                w[i * ac->nu + j] += ac->lr_a * delta * *z;
            }
    } else {
        hrl_ingnet_update(ac->actor, ac->b_prev, ac->n, ac->lr_a * delta * ac->sigma_prev);
    }
    ac->updates++;

    double err = fabs(delta) * ac->p.dt; /* V(x_{k-1}) against its TD target, in value units */
    if (!(err > ac->p.e_max && ac->amax_prev < ac->p.a_min)) return 0;
    if (K >= ac->p.capacity) {
        hrl_ingnet_maybe_add(ac->critic, ac->x_prev, err, ac->amax_prev, &one); /* counts */
        hrl_ingnet_maybe_add(ac->actor, ac->x_prev, err, ac->amax_prev, ac->n);
        return 0;
    }
    double v0, f0[HRL_AC_MAX_NU];
    hrl_ingnet_output(ac->critic, ac->b_prev, &v0);
    hrl_ingnet_output(ac->actor, ac->b_prev, f0);
    if (ac->p.critic_init == HRL_AC_INIT_TARGET) v0 = Vprev + delta * ac->p.dt;
    hrl_ingnet_add(ac->critic, ac->x_prev, &v0);
    hrl_ingnet_add(ac->actor, ac->x_prev, f0); /* the policy is left as it was at x_{k-1} */
    ac->e[K] = 0.0;
    for (int j = 0; j < ac->nu; j++) ac->z[K * ac->nu + j] = 0.0;
    return 1;
}

void hrl_ac_step(hrl_ac_t *ac, const double *x, double r, double sigma_s, hrl_rng_t *rng,
                 hrl_ac_out_t *out)
{
    memset(out, 0, sizeof *out);
    double amax = hrl_ingnet_basis(ac->critic, x, ac->b_cur);
    int K = hrl_ingnet_units(ac->critic);
    if (ac->have_prev) {
        double Vprev = dot(hrl_ingnet_weights_c(ac->critic), ac->b_prev, K);
        double Vcur = dot(hrl_ingnet_weights_c(ac->critic), ac->b_cur, K);
        double delta = r + (ac->gamma * Vcur - Vprev) / ac->p.dt;
        out->delta = delta;
        out->updated = 1;
        if (learn(ac, delta, Vprev)) {
            out->allocated = 1;
            amax = hrl_ingnet_basis_added(ac->critic, x, ac->b_cur); /* the new unit reshapes b(x_k) */
            K++;
        }
        for (int j = 0; j < ac->nu; j++)
            ac->n[j] = ac->rho_n * ac->n[j] + ac->noise_gain * hrl_rng_gauss(rng);
    }
    double V = 0.0;
    hrl_ingnet_output(ac->critic, ac->b_cur, &V);
    hrl_ingnet_output(ac->actor, ac->b_cur, out->f);
    double m = !ac->p.sigma_modulate ? 1.0
               : ac->p.sigma_normalised
                   ? fmin(1.0, fmax(0.0, (ac->p.V1 - V) / (ac->p.V1 - ac->p.V0)))
                   : fmin(1.0, fmax(0.0, ac->p.V1 - V));
    out->V = V;
    out->sigma = sigma_s * m;
    for (int j = 0; j < ac->nu; j++) out->n[j] = ac->n[j];

    double *t = ac->b_prev;
    ac->b_prev = ac->b_cur;
    ac->b_cur = t;
    memcpy(ac->x_prev, x, sizeof(double) * (size_t)ac->nx);
    ac->amax_prev = amax;
    ac->sigma_prev = out->sigma;
    ac->have_prev = 1;
}

void hrl_ac_end(hrl_ac_t *ac, double r, double r_final, int update)
{
    if (ac->have_prev && update) {
        int K = hrl_ingnet_units(ac->critic);
        double Vprev = dot(hrl_ingnet_weights_c(ac->critic), ac->b_prev, K);
        double delta = r + (r_final - Vprev) / ac->p.dt;
        learn(ac, delta, Vprev);
    }
    ac->have_prev = 0;
}

int hrl_ac_nx(const hrl_ac_t *ac) { return ac->nx; }
int hrl_ac_nu(const hrl_ac_t *ac) { return ac->nu; }
int hrl_ac_units(const hrl_ac_t *ac) { return hrl_ingnet_units(ac->critic); }
long hrl_ac_refused(const hrl_ac_t *ac) { return hrl_ingnet_refused(ac->critic); }
long hrl_ac_updates(const hrl_ac_t *ac) { return ac->updates; }
const hrl_ac_params_t *hrl_ac_params(const hrl_ac_t *ac) { return &ac->p; }
hrl_ingnet_t *hrl_ac_critic(hrl_ac_t *ac) { return ac->critic; }
hrl_ingnet_t *hrl_ac_actor(hrl_ac_t *ac) { return ac->actor; }

double hrl_ac_value(hrl_ac_t *ac, const double *x, double *f)
{
    double V = 0.0;
    hrl_ingnet_basis(ac->critic, x, ac->b_tmp);
    hrl_ingnet_output(ac->critic, ac->b_tmp, &V);
    if (f) hrl_ingnet_output(ac->actor, ac->b_tmp, f);
    return V;
}

void hrl_ac_params_write(const hrl_ac_params_t *p, hrl_wbuf_t *w)
{
    hrl_wbuf_f64(w, p->alpha_c);
    hrl_wbuf_f64(w, p->alpha_a);
    hrl_wbuf_f64(w, p->tau);
    hrl_wbuf_f64(w, p->kappa);
    hrl_wbuf_f64(w, p->tau_n);
    hrl_wbuf_f64(w, p->V1);
    hrl_wbuf_i32(w, p->sigma_modulate);
    hrl_wbuf_f64(w, p->dt);
    hrl_wbuf_i32(w, p->rate_per_second);
    hrl_wbuf_i32(w, p->critic_init);
    hrl_wbuf_i32(w, p->capacity);
    hrl_wbuf_f64(w, p->mu_angle);
    hrl_wbuf_f64(w, p->mu_rate);
    hrl_wbuf_f64(w, p->e_max);
    hrl_wbuf_f64(w, p->a_min);
    hrl_wbuf_i32(w, p->noise_scale);
    hrl_wbuf_i32(w, p->sigma_normalised);
    hrl_wbuf_f64(w, p->V0);
    hrl_wbuf_f64(w, p->actor_kappa);
}

void hrl_ac_params_readbuf(hrl_ac_params_t *p, hrl_rbuf_t *r)
{
    memset(p, 0, sizeof *p);
    p->alpha_c = hrl_rbuf_f64(r);
    p->alpha_a = hrl_rbuf_f64(r);
    p->tau = hrl_rbuf_f64(r);
    p->kappa = hrl_rbuf_f64(r);
    p->tau_n = hrl_rbuf_f64(r);
    p->V1 = hrl_rbuf_f64(r);
    p->sigma_modulate = hrl_rbuf_i32(r);
    p->dt = hrl_rbuf_f64(r);
    p->rate_per_second = hrl_rbuf_i32(r);
    p->critic_init = hrl_rbuf_i32(r);
    p->capacity = hrl_rbuf_i32(r);
    p->mu_angle = hrl_rbuf_f64(r);
    p->mu_rate = hrl_rbuf_f64(r);
    p->e_max = hrl_rbuf_f64(r);
    p->a_min = hrl_rbuf_f64(r);
    p->noise_scale = hrl_rbuf_i32(r);
    p->sigma_normalised = hrl_rbuf_flag(r);
    p->V0 = hrl_rbuf_f64(r);
    p->actor_kappa = hrl_rbuf_f64(r);
}

void hrl_ac_write(const hrl_ac_t *ac, hrl_wbuf_t *w)
{
    w->at.part = "actor-critic";
    w->at.field = "parameters";
    hrl_ac_params_write(&ac->p, w);
    hrl_wbuf_i32(w, ac->nx);
    hrl_wbuf_i32(w, ac->nu);
    w->at.part = "critic";
    hrl_ingnet_write(ac->critic, w);
    w->at.part = "actor";
    hrl_ingnet_write(ac->actor, w);
    int K = hrl_ingnet_units(ac->critic);
    w->at.part = "actor-critic";
    w->at.field = "traces and last step";
    hrl_wbuf_f64s(w, ac->e, (size_t)K);
    hrl_wbuf_f64s(w, ac->b_prev, (size_t)K);
    hrl_wbuf_f64s(w, ac->z, (size_t)K * (size_t)ac->nu);
    hrl_wbuf_f64s(w, ac->x_prev, (size_t)ac->nx);
    hrl_wbuf_f64(w, ac->amax_prev);
    hrl_wbuf_f64(w, ac->sigma_prev);
    w->at.field = "noise";
    hrl_wbuf_f64s(w, ac->n, (size_t)ac->nu);
    hrl_wbuf_i32(w, ac->have_prev);
    hrl_wbuf_i64(w, ac->updates);
    w->at.part = w->at.field = NULL;
}

/* What hrl_ac_read preallocates for a module of this capacity (its nets included), in bytes. */
static uint64_t ac_bytes(int capacity, int nx, int nu)
{
    return (uint64_t)(capacity > 0 ? capacity : 0) * 8u * (uint64_t)(4 + nu + (nx + 3) + (nx + nu + 2));
}

uint64_t hrl_ac_state_bytes(const hrl_ac_params_t *p, int nx, int nu)
{
    return ac_bytes(p->capacity, nx, nu);
}

hrl_ac_t *hrl_ac_read(hrl_rbuf_t *r, char *err, size_t errlen)
{
    hrl_ac_params_t p;
    r->at.part = "actor-critic";
    r->at.field = "parameters";
    hrl_ac_params_readbuf(&p, r);
    int nx = hrl_rbuf_i32(r), nu = hrl_rbuf_i32(r);
    hrl_ac_t *ac = r->err || r->bad[0] || nx < 1 || nu < 1 || nx > HRL_INGNET_MAX_IN ||
                           ac_bytes(p.capacity, nx, nu) > HRL_SER_MAX_STATE
                       ? NULL
                       : alloc_ac(&p, nx, nu, 0);
    if (!ac) {
        if (r->bad[0])
            snprintf(err, errlen, "actor-critic record refused: non-finite value in %s", r->bad);
        else
            snprintf(err, errlen, "actor-critic record damaged (parameters)");
        return NULL;
    }
    r->at.part = "critic";
    ac->critic = hrl_ingnet_read(r, err, errlen);
    if (!ac->critic) goto fail;
    r->at.part = "actor";
    ac->actor = hrl_ingnet_read(r, err, errlen);
    if (!ac->actor) goto fail;
    const hrl_ingnet_params_t *cp = hrl_ingnet_params(ac->critic);
    const hrl_ingnet_params_t *ap = hrl_ingnet_params(ac->actor);
    int K = hrl_ingnet_units(ac->critic);
    if (cp->in_dim != nx || ap->in_dim != nx || cp->out_dim != 1 || ap->out_dim != nu ||
        cp->capacity != p.capacity || ap->capacity != p.capacity ||
        hrl_ingnet_units(ac->actor) != K) {
        snprintf(err, errlen, "actor-critic record damaged (networks disagree)");
        goto fail;
    }
    r->at.part = "actor-critic";
    r->at.field = "traces and last step";
    hrl_rbuf_f64s(r, ac->e, (size_t)K);
    hrl_rbuf_f64s(r, ac->b_prev, (size_t)K);
    hrl_rbuf_f64s(r, ac->z, (size_t)K * (size_t)nu);
    hrl_rbuf_f64s(r, ac->x_prev, (size_t)nx);
    ac->amax_prev = hrl_rbuf_f64(r);
    ac->sigma_prev = hrl_rbuf_f64(r);
    r->at.field = "noise";
    hrl_rbuf_f64s(r, ac->n, (size_t)nu);
    ac->have_prev = hrl_rbuf_flag(r);
    ac->updates = (long)hrl_rbuf_i64(r);
    r->at.part = r->at.field = NULL;
    if (r->err) {
        snprintf(err, errlen, "actor-critic record truncated (or a flag not 0/1)");
        goto fail;
    }
    if (r->bad[0]) {
        snprintf(err, errlen, "actor-critic record refused: non-finite value in %s", r->bad);
        goto fail;
    }
    return ac;
fail:
    hrl_ac_free(ac);
    return NULL;
}

void hrl_ac_set_params(hrl_ac_t *ac, const hrl_ac_params_t *p)
{
    hrl_ac_params_t q = *p;
    q.capacity = ac->p.capacity;
    q.mu_angle = ac->p.mu_angle;
    q.mu_rate = ac->p.mu_rate;
    ac->p = q;
    derive(ac);
}
