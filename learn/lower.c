/* The lower level's bookkeeping around its actor-critic modules: the pool keyed by sub-goal cell,
 * the remembered sub-goal velocities, the noise schedule (21), the rewards (19)-(20). */
#include "learn/lower.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "learn/rewards.h"
#include "learn/serial.h"

#define LOWER_MAGIC "HRLL"
#define LOWER_SPLIT_MAGIC "HRLK" /* the same record with references in place of the modules */
#define LOWER_VERSION 4 /* 2: noise_scale; 3: sigma_schedule and the modules' uses; 4: the
                           * stand-up schedule and the modules' stand-ups */

struct hrl_lower {
    hrl_lower_params_t p;
    int nx, nu;
    int nmod;           /* modules in use: pool[0..nmod-1] */
    hrl_ac_t **pool;    /* [max_modules], all allocated by new */
    int *cell;          /* [max_modules] sub-goal cell of each module in use */
    int *has_hat;       /* [max_modules] */
    double (*hat)[3];   /* [max_modules] remembered thetadot_hat, rad/s */
    long *uses;         /* [max_modules] trials in which the module has taken control */
    long *standups;     /* [max_modules] successful stand-ups through the module */
    hrl_rng_t rng;
    long successes, pool_refused;
};

void hrl_lower_params_default(hrl_lower_params_t *p)
{
    memset(p, 0, sizeof *p);
    hrl_ac_params_default(&p->ac);
    p->sigma0 = 0.01;
    p->sigma1 = 0.5;
    p->sigma2 = 0.1;
    p->m1 = 300;
    p->m2 = 600;
    p->sigma_fixed = 0.0;
    p->s_theta = 30.0 * HRL_DEG;
    p->s_thetadot = 60.0 * HRL_DEG;
    p->eta = 0.9;
    p->fall_reward = -1.5;
    p->reach = 10.0 * HRL_DEG;
    p->max_modules = 32;
    p->sigma_standups = 0;
    p->standups1 = 0;
    p->standups2 = 10;
}

int hrl_lower_params_from_config(hrl_lower_params_t *p, hrl_cfg_t *cfg)
{
    const char *s = "lower";
    hrl_lower_params_default(p);
    hrl_ac_params_read(&p->ac, cfg, s);
    p->sigma0 = hrl_cfg_double(cfg, s, "sigma0", p->sigma0, 0.0, 100.0);
    p->sigma1 = hrl_cfg_double(cfg, s, "sigma1", p->sigma1, 0.0, 100.0);
    p->sigma2 = hrl_cfg_double(cfg, s, "sigma2", p->sigma2, 0.0, 100.0);
    p->m1 = hrl_cfg_int(cfg, s, "m1", p->m1, 0, 100000000);
    p->m2 = hrl_cfg_int(cfg, s, "m2", p->m2, p->m1, 100000000); /* the ramp needs m2 >= m1 */
    p->sigma_fixed = hrl_cfg_double(cfg, s, "sigma_fixed", p->sigma_fixed, 0.0, 100.0);
    static const char *const sched[] = {"trials", "module", "standups", "trials_standups", NULL};
    int sc = hrl_cfg_choice(cfg, s, "sigma_schedule", sched,
                            p->sigma_per_module ? 1 : p->sigma_standups ? 1 + p->sigma_standups : 0);
    p->sigma_per_module = sc == 1;
    p->sigma_standups = sc >= 2 ? sc - 1 : 0;
    p->standups1 = hrl_cfg_int(cfg, s, "standups1", p->standups1, 0, 1000000);
    p->standups2 = hrl_cfg_int(cfg, s, "standups2", p->standups2, 0, 1000000);
    if (p->standups2 < p->standups1)
        hrl_cfg_fail(cfg, "[lower] standups2 = %ld is below standups1 = %ld", p->standups2,
                     p->standups1);
    p->s_theta = hrl_cfg_deg(cfg, s, "s_theta", 30.0, 1e-3, 1e4);
    p->s_thetadot = hrl_cfg_deg(cfg, s, "s_thetadot", 60.0, 1e-3, 1e5);
    p->eta = hrl_cfg_double(cfg, s, "eta", p->eta, 0.0, 1.0);
    p->fall_reward = hrl_cfg_double(cfg, s, "fall_reward", p->fall_reward, -1e3, 1e3);
    p->reach = hrl_cfg_deg(cfg, s, "reach", 10.0, 1e-3, 360.0);
    p->max_modules = (int)hrl_cfg_int(cfg, s, "max_modules", p->max_modules, 1, 4096);
    p->chain_values = hrl_cfg_bool(cfg, s, "chain_values", p->chain_values != 0);
    return hrl_cfg_error(cfg) ? -1 : 0;
}

static hrl_lower_t *alloc_lower(const hrl_lower_params_t *p, int nx, int nu, int make_modules)
{
    if (!p || !(nx == 4 || nx == 6) || !(nu == 1 || nu == 2) || p->max_modules < 1 ||
        p->m2 < p->m1 || p->standups2 < p->standups1 || p->sigma_standups < 0 ||
        p->sigma_standups > 2)
        return NULL;
    hrl_lower_t *l = calloc(1, sizeof *l);
    if (!l) return NULL;
    l->p = *p;
    if (p->sigma_fixed > 0) l->p.ac.sigma_modulate = 0;
    l->nx = nx;
    l->nu = nu;
    size_t m = (size_t)p->max_modules;
    l->pool = calloc(m, sizeof *l->pool);
    l->cell = calloc(m, sizeof *l->cell);
    l->has_hat = calloc(m, sizeof *l->has_hat);
    l->hat = calloc(m, sizeof *l->hat);
    l->uses = calloc(m, sizeof *l->uses);
    l->standups = calloc(m, sizeof *l->standups);
    if (!l->pool || !l->cell || !l->has_hat || !l->hat || !l->uses || !l->standups) goto fail;
    if (make_modules)
        for (size_t i = 0; i < m; i++)
            if (!(l->pool[i] = hrl_ac_new(&l->p.ac, nx, nu))) goto fail;
    return l;
fail:
    hrl_lower_free(l);
    return NULL;
}

hrl_lower_t *hrl_lower_new(const hrl_lower_params_t *p, int nx, int nu, uint64_t seed)
{
    hrl_lower_t *l = alloc_lower(p, nx, nu, 1);
    if (l) hrl_rng_seed(&l->rng, seed);
    return l;
}

void hrl_lower_free(hrl_lower_t *l)
{
    if (!l) return;
    if (l->pool)
        for (int i = 0; i < l->p.max_modules; i++) hrl_ac_free(l->pool[i]);
    free(l->pool);
    free(l->cell);
    free(l->has_hat);
    free(l->hat);
    free(l->uses);
    free(l->standups);
    free(l);
}

const hrl_lower_params_t *hrl_lower_params(const hrl_lower_t *l) { return &l->p; }

static int slot_of(const hrl_lower_t *l, int cell)
{
    for (int i = 0; i < l->nmod; i++)
        if (l->cell[i] == cell) return i;
    return -1;
}

hrl_ac_t *hrl_lower_find(const hrl_lower_t *l, int cell)
{
    int i = slot_of(l, cell);
    return i < 0 ? NULL : l->pool[i];
}

hrl_ac_t *hrl_lower_module(hrl_lower_t *l, int cell)
{
    if (cell < 0) return NULL;
    int i = slot_of(l, cell);
    if (i >= 0) return l->pool[i];
    if (l->nmod >= l->p.max_modules) {
        l->pool_refused++;
        return NULL;
    }
    i = l->nmod++;
    l->cell[i] = cell;
    l->has_hat[i] = 0;
    l->uses[i] = 0;
    l->standups[i] = 0;
    return l->pool[i];
}

int hrl_lower_modules(const hrl_lower_t *l) { return l->nmod; }
int hrl_lower_module_cell(const hrl_lower_t *l, int i)
{
    return (i >= 0 && i < l->nmod) ? l->cell[i] : -1;
}
hrl_rng_t *hrl_lower_rng(hrl_lower_t *l) { return &l->rng; }

void hrl_lower_begin(hrl_lower_t *l, int cell)
{
    int i = slot_of(l, cell);
    if (i >= 0) l->uses[i]++;
}

long hrl_lower_uses(const hrl_lower_t *l, int cell)
{
    int i = slot_of(l, cell);
    return i < 0 ? 0 : l->uses[i];
}

long hrl_lower_standups(const hrl_lower_t *l, int cell)
{
    int i = slot_of(l, cell);
    return i < 0 ? 0 : l->standups[i];
}

static double ramp(double a, double b, long m1, long m2, long m)
{
    if (m <= m1) return a;
    if (m >= m2) return b;
    return ((double)(m2 - m) * a + (double)(m - m1) * b) / (double)(m2 - m1);
}

double hrl_lower_sigma_at(const hrl_lower_t *l, int cell, long trial, int is_final)
{
    const hrl_lower_params_t *p = &l->p;
    double s = hrl_lower_sigma_s(l, p->sigma_per_module ? hrl_lower_uses(l, cell) : trial, is_final);
    if (!p->sigma_standups || p->sigma_fixed > 0 || is_final) return s;
    double k = ramp(p->sigma1, p->sigma2, p->standups1, p->standups2, hrl_lower_standups(l, cell));
    return p->sigma_standups == 1 ? k : fmin(s, k);
}

double hrl_lower_sigma_s(const hrl_lower_t *l, long m, int is_final)
{
    const hrl_lower_params_t *p = &l->p;
    if (p->sigma_fixed > 0) return p->sigma_fixed;
    if (is_final) return p->sigma0;
    return ramp(p->sigma1, p->sigma2, p->m1, p->m2, m);
}

double hrl_lower_reward_track(const hrl_lower_t *l, const double *X, const double *Xhat, int ndim)
{
    return hrl_reward_track(X, Xhat, ndim, l->p.s_theta);
}

double hrl_lower_reward_reached(const hrl_lower_t *l, int cell, const double *thetadot)
{
    int i = slot_of(l, cell);
    if (i < 0 || !l->has_hat[i]) return 0.0;
    return hrl_reward_reached(thetadot, l->hat[i], l->nx / 2, l->p.s_thetadot);
}

double hrl_lower_reward_fall(const hrl_lower_t *l) { return l->p.fall_reward; }

int hrl_lower_reached(const hrl_lower_t *l, const double *X, const double *Xhat, int ndim)
{
    double s = 0.0;
    for (int i = 0; i < ndim; i++) s += (X[i] - Xhat[i]) * (X[i] - Xhat[i]);
    return sqrt(s) < l->p.reach;
}

void hrl_lower_on_success(hrl_lower_t *l, int n, const int *cells, const double (*thetadot)[3])
{
    l->successes++;
    const int nd = l->nx / 2;
    for (int k = 0; k < n; k++) {
        if (!hrl_lower_module(l, cells[k])) continue; /* pool exhausted: counted there */
        int i = slot_of(l, cells[k]), again = 0;
        for (int j = 0; j < k; j++) again |= cells[j] == cells[k];
        if (!again) l->standups[i]++;
        if (!l->has_hat[i]) {
            for (int d = 0; d < nd; d++) l->hat[i][d] = thetadot[k][d];
            l->has_hat[i] = 1;
        } else {
            for (int d = 0; d < nd; d++)
                l->hat[i][d] = l->p.eta * l->hat[i][d] + (1.0 - l->p.eta) * thetadot[k][d];
        }
    }
}

int hrl_lower_thetadot_hat(const hrl_lower_t *l, int cell, double *thetadot)
{
    int i = slot_of(l, cell);
    if (i < 0 || !l->has_hat[i]) return 0;
    for (int d = 0; d < l->nx / 2; d++) thetadot[d] = l->hat[i][d];
    return 1;
}

void hrl_lower_counters(const hrl_lower_t *l, hrl_lower_counters_t *c)
{
    memset(c, 0, sizeof *c);
    c->successes = l->successes;
    c->pool_refused = l->pool_refused;
    for (int i = 0; i < l->nmod; i++) {
        c->units += hrl_ac_units(l->pool[i]);
        c->units_refused += hrl_ac_refused(l->pool[i]);
    }
}

static void write_params(const hrl_lower_params_t *p, hrl_wbuf_t *w)
{
    hrl_ac_params_write(&p->ac, w);
    hrl_wbuf_f64(w, p->sigma0);
    hrl_wbuf_f64(w, p->sigma1);
    hrl_wbuf_f64(w, p->sigma2);
    hrl_wbuf_i64(w, p->m1);
    hrl_wbuf_i64(w, p->m2);
    hrl_wbuf_f64(w, p->sigma_fixed);
    hrl_wbuf_f64(w, p->s_theta);
    hrl_wbuf_f64(w, p->s_thetadot);
    hrl_wbuf_f64(w, p->eta);
    hrl_wbuf_f64(w, p->fall_reward);
    hrl_wbuf_f64(w, p->reach);
    hrl_wbuf_i32(w, p->max_modules);
    hrl_wbuf_i32(w, p->sigma_per_module);
    hrl_wbuf_i32(w, p->sigma_standups);
    hrl_wbuf_i64(w, p->standups1);
    hrl_wbuf_i64(w, p->standups2);
    hrl_wbuf_i32(w, p->chain_values);
}

static void read_params(hrl_lower_params_t *p, hrl_rbuf_t *r)
{
    memset(p, 0, sizeof *p);
    hrl_ac_params_readbuf(&p->ac, r);
    p->sigma0 = hrl_rbuf_f64(r);
    p->sigma1 = hrl_rbuf_f64(r);
    p->sigma2 = hrl_rbuf_f64(r);
    p->m1 = (long)hrl_rbuf_i64(r);
    p->m2 = (long)hrl_rbuf_i64(r);
    p->sigma_fixed = hrl_rbuf_f64(r);
    p->s_theta = hrl_rbuf_f64(r);
    p->s_thetadot = hrl_rbuf_f64(r);
    p->eta = hrl_rbuf_f64(r);
    p->fall_reward = hrl_rbuf_f64(r);
    p->reach = hrl_rbuf_f64(r);
    p->max_modules = hrl_rbuf_i32(r);
    p->sigma_per_module = hrl_rbuf_flag(r);
    p->sigma_standups = hrl_rbuf_i32(r);
    p->standups1 = (long)hrl_rbuf_i64(r);
    p->standups2 = (long)hrl_rbuf_i64(r);
    p->chain_values = hrl_rbuf_flag(r);
}

/* Every field; each module through put (inline: its whole record; split: a reference). */
static int lower_save(const hrl_lower_t *l, FILE *f, const char *magic, hrl_lower_put_fn put,
                      void *ctx)
{
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_ser_at(&w.at, -1, "lower-level", "parameters");
    write_params(&l->p, &w);
    hrl_wbuf_i32(&w, l->nx);
    hrl_wbuf_i32(&w, l->nu);
    hrl_wbuf_rng(&w, &l->rng);
    hrl_wbuf_i64(&w, l->successes);
    hrl_wbuf_i64(&w, l->pool_refused);
    hrl_wbuf_i32(&w, l->nmod);
    int rc = 0;
    for (int i = 0; i < l->nmod && rc == 0; i++) {
        hrl_ser_at(&w.at, i, "sub-goal", "rate");
        hrl_wbuf_i32(&w, l->cell[i]);
        hrl_wbuf_i32(&w, l->has_hat[i]);
        hrl_wbuf_f64s(&w, l->hat[i], 3);
        hrl_wbuf_i64(&w, l->uses[i]);
        hrl_wbuf_i64(&w, l->standups[i]);
        if (put) rc = put(ctx, i, l->cell[i], l->pool[i], &w);
        else hrl_ac_write(l->pool[i], &w);
    }
    hrl_ser_at(&w.at, -1, NULL, NULL);
    if (rc == 0) rc = hrl_ser_write_block(f, magic, LOWER_VERSION, &w);
    hrl_wbuf_free(&w);
    return rc;
}

int hrl_lower_save(const hrl_lower_t *l, FILE *f) { return lower_save(l, f, LOWER_MAGIC, NULL, NULL); }

int hrl_lower_save_split(const hrl_lower_t *l, FILE *f, hrl_lower_put_fn put, void *ctx)
{
    return lower_save(l, f, LOWER_SPLIT_MAGIC, put, ctx);
}

static hrl_lower_t *lower_load(FILE *f, const char *magic, hrl_lower_get_fn get, void *ctx,
                              char *err, size_t errlen)
{
    uint8_t *buf;
    size_t len;
    if (hrl_ser_read_block(f, magic, LOWER_VERSION, &buf, &len, err, errlen) != 0)
        return NULL;
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, buf, len);
    hrl_lower_params_t p;
    hrl_ser_at(&r.at, -1, "lower-level", "parameters");
    read_params(&p, &r);
    int nx = hrl_rbuf_i32(&r), nu = hrl_rbuf_i32(&r);
    /* the whole module pool is preallocated: bounded before allocating */
    int sane = !r.err && !r.bad[0] && p.sigma_standups >= 0 && p.sigma_standups <= 2 &&
               p.max_modules >= 1 && p.max_modules <= 4096 && nx >= 1 &&
               nu >= 1 && nx <= 6 && nu <= 2 &&
               (uint64_t)p.max_modules * hrl_ac_state_bytes(&p.ac, nx, nu) <= HRL_SER_MAX_STATE;
    hrl_lower_t *l = sane ? alloc_lower(&p, nx, nu, 0) : NULL;
    if (!l) {
        if (r.bad[0])
            snprintf(err, errlen, "lower-level checkpoint refused: non-finite value in %s", r.bad);
        else
            snprintf(err, errlen, "lower-level checkpoint damaged (parameters)");
        goto out;
    }
    l->p = p; /* as saved, sigma_modulate included */
    hrl_rbuf_rng(&r, &l->rng);
    l->successes = (long)hrl_rbuf_i64(&r);
    l->pool_refused = (long)hrl_rbuf_i64(&r);
    l->nmod = hrl_rbuf_i32(&r);
    if (r.err || l->nmod < 0 || l->nmod > p.max_modules) {
        snprintf(err, errlen, "lower-level checkpoint damaged (module count)");
        goto bad;
    }
    for (int i = 0; i < l->nmod; i++) {
        hrl_ser_at(&r.at, i, "sub-goal", "rate");
        l->cell[i] = hrl_rbuf_i32(&r);
        l->has_hat[i] = hrl_rbuf_flag(&r);
        hrl_rbuf_f64s(&r, l->hat[i], 3);
        l->uses[i] = (long)hrl_rbuf_i64(&r);
        l->standups[i] = (long)hrl_rbuf_i64(&r);
        if (!(l->pool[i] = get ? get(ctx, i, l->cell[i], &r, err, errlen)
                               : hrl_ac_read(&r, err, errlen)))
            goto bad;
        if (hrl_ac_nx(l->pool[i]) != nx || hrl_ac_nu(l->pool[i]) != nu) {
            snprintf(err, errlen, "lower-level checkpoint damaged (module %d dimensions)", i);
            goto bad;
        }
    }
    if (r.err || r.pos != len) {
        snprintf(err, errlen, "lower-level checkpoint damaged (length, or a flag not 0/1)");
        goto bad;
    }
    if (r.bad[0]) {
        snprintf(err, errlen, "lower-level checkpoint refused: non-finite value in %s", r.bad);
        goto bad;
    }
    for (int i = l->nmod; i < p.max_modules; i++)
        if (!(l->pool[i] = hrl_ac_new(&p.ac, nx, nu))) {
            snprintf(err, errlen, "out of memory for the module pool");
            goto bad;
        }
    goto out;
bad:
    hrl_lower_free(l);
    l = NULL;
out:
    free(buf);
    return l;
}

hrl_lower_t *hrl_lower_load(FILE *f, char *err, size_t errlen)
{
    return lower_load(f, LOWER_MAGIC, NULL, NULL, err, errlen);
}

hrl_lower_t *hrl_lower_load_split(FILE *f, hrl_lower_get_fn get, void *ctx, char *err,
                                  size_t errlen)
{
    return lower_load(f, LOWER_SPLIT_MAGIC, get, ctx, err, errlen);
}

void hrl_lower_set_params(hrl_lower_t *l, const hrl_lower_params_t *p)
{
    int max_modules = l->p.max_modules;
    l->p = *p;
    l->p.max_modules = max_modules;
    for (int i = 0; i < max_modules; i++) hrl_ac_set_params(l->pool[i], &p->ac);
    l->p.ac = *hrl_ac_params(l->pool[0]);
}
