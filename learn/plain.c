/* The plain baseline of Section 3.3: one actor-critic on the full state with reward (22). */
#include "learn/plain.h"

#include <stdlib.h>
#include <string.h>

#include "learn/rewards.h"
#include "learn/serial.h"

#define PLAIN_MAGIC "HRLP"
#define PLAIN_VERSION 3 /* 2: noise_scale; 3: sigma_normalised, V0 */

struct hrl_plain {
    hrl_plain_params_t p;
    hrl_ac_t *ac;
    hrl_rng_t rng;
};

void hrl_plain_params_default(hrl_plain_params_t *p)
{
    memset(p, 0, sizeof *p);
    hrl_ac_params_default(&p->ac);
    p->ac.V1 = 0.0;      /* Section 3.3 */
    p->sigma1 = 0.3;     /* Section 3.2's value, which 3.3 keeps */
    p->sigma2 = 0.1;
    p->m1 = 1000;
    p->m2 = 1500;
    p->s_theta = 60.0 * HRL_DEG;
    p->s_thetadot = 240.0 * HRL_DEG;
    p->fall_reward = -1.0;
    p->reward_sin = 0;
    p->theta1_min = -150.0 * HRL_DEG;
    p->theta1_max = 0.0;
}

int hrl_plain_params_from_config(hrl_plain_params_t *p, hrl_cfg_t *cfg)
{
    static const char *const g[] = {"cos", "sin", NULL};
    const char *s = "plain";
    hrl_plain_params_default(p);
    hrl_ac_params_read(&p->ac, cfg, s);
    p->sigma1 = hrl_cfg_double(cfg, s, "sigma1", p->sigma1, 0.0, 100.0);
    p->sigma2 = hrl_cfg_double(cfg, s, "sigma2", p->sigma2, 0.0, 100.0);
    p->m1 = hrl_cfg_int(cfg, s, "m1", p->m1, 0, 100000000);
    p->m2 = hrl_cfg_int(cfg, s, "m2", p->m2, p->m1, 100000000);
    p->s_theta = hrl_cfg_deg(cfg, s, "s_theta", 60.0, 1e-3, 1e4);
    p->s_thetadot = hrl_cfg_deg(cfg, s, "s_thetadot", 240.0, 1e-3, 1e5);
    p->fall_reward = hrl_cfg_double(cfg, s, "fall_reward", p->fall_reward, -1e3, 1e3);
    p->reward_sin = hrl_cfg_choice(cfg, s, "reward_theta_m", g, 0);
    p->theta1_min = hrl_cfg_deg(cfg, s, "theta1_min", -150.0, -360.0, 360.0);
    p->theta1_max = hrl_cfg_deg(cfg, s, "theta1_max", 0.0, -360.0, 360.0);
    return hrl_cfg_error(cfg) ? -1 : 0;
}

hrl_plain_t *hrl_plain_new(const hrl_plain_params_t *p, int nx, int nu, uint64_t seed)
{
    if (!p || p->m2 < p->m1) return NULL;
    hrl_plain_t *pl = calloc(1, sizeof *pl);
    if (!pl) return NULL;
    pl->p = *p;
    if (!(pl->ac = hrl_ac_new(&p->ac, nx, nu))) {
        free(pl);
        return NULL;
    }
    hrl_rng_seed(&pl->rng, seed);
    return pl;
}

void hrl_plain_free(hrl_plain_t *pl)
{
    if (!pl) return;
    hrl_ac_free(pl->ac);
    free(pl);
}

const hrl_plain_params_t *hrl_plain_params(const hrl_plain_t *pl) { return &pl->p; }
hrl_ac_t *hrl_plain_ac(hrl_plain_t *pl) { return pl->ac; }
hrl_rng_t *hrl_plain_rng(hrl_plain_t *pl) { return &pl->rng; }

double hrl_plain_sigma_s(const hrl_plain_t *pl, long m)
{
    const hrl_plain_params_t *p = &pl->p;
    if (m <= p->m1) return p->sigma1;
    if (m >= p->m2) return p->sigma2;
    return ((double)(p->m2 - m) * p->sigma1 + (double)(m - p->m1) * p->sigma2) /
           (double)(p->m2 - p->m1);
}

double hrl_plain_reward(const hrl_plain_t *pl, double y, double L, double theta_m,
                        const double theta01[2], const double thetadot01[2])
{
    return hrl_reward_plain(y, L, theta_m, theta01, thetadot01, pl->p.s_theta, pl->p.s_thetadot,
                            pl->p.reward_sin);
}

double hrl_plain_reward_fall(const hrl_plain_t *pl) { return pl->p.fall_reward; }

int hrl_plain_save(const hrl_plain_t *pl, FILE *f)
{
    const hrl_plain_params_t *p = &pl->p;
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_ser_at(&w.at, -1, "plain", "parameters");
    hrl_ac_params_write(&p->ac, &w);
    hrl_wbuf_f64(&w, p->sigma1);
    hrl_wbuf_f64(&w, p->sigma2);
    hrl_wbuf_i64(&w, p->m1);
    hrl_wbuf_i64(&w, p->m2);
    hrl_wbuf_f64(&w, p->s_theta);
    hrl_wbuf_f64(&w, p->s_thetadot);
    hrl_wbuf_f64(&w, p->fall_reward);
    hrl_wbuf_i32(&w, p->reward_sin);
    hrl_wbuf_f64(&w, p->theta1_min);
    hrl_wbuf_f64(&w, p->theta1_max);
    hrl_wbuf_rng(&w, &pl->rng);
    hrl_ac_write(pl->ac, &w);
    int rc = hrl_ser_write_block(f, PLAIN_MAGIC, PLAIN_VERSION, &w);
    hrl_wbuf_free(&w);
    return rc;
}

hrl_plain_t *hrl_plain_load(FILE *f, char *err, size_t errlen)
{
    uint8_t *buf;
    size_t len;
    if (hrl_ser_read_block(f, PLAIN_MAGIC, PLAIN_VERSION, &buf, &len, err, errlen) != 0)
        return NULL;
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, buf, len);
    hrl_plain_t *pl = calloc(1, sizeof *pl);
    if (!pl) {
        snprintf(err, errlen, "out of memory");
        free(buf);
        return NULL;
    }
    hrl_plain_params_t *p = &pl->p;
    hrl_ser_at(&r.at, -1, "plain", "parameters");
    hrl_ac_params_readbuf(&p->ac, &r);
    p->sigma1 = hrl_rbuf_f64(&r);
    p->sigma2 = hrl_rbuf_f64(&r);
    p->m1 = (long)hrl_rbuf_i64(&r);
    p->m2 = (long)hrl_rbuf_i64(&r);
    p->s_theta = hrl_rbuf_f64(&r);
    p->s_thetadot = hrl_rbuf_f64(&r);
    p->fall_reward = hrl_rbuf_f64(&r);
    p->reward_sin = hrl_rbuf_i32(&r);
    p->theta1_min = hrl_rbuf_f64(&r);
    p->theta1_max = hrl_rbuf_f64(&r);
    hrl_rbuf_rng(&r, &pl->rng);
    if (!r.err && !r.bad[0] && p->m2 >= p->m1) pl->ac = hrl_ac_read(&r, err, errlen);
    else if (r.bad[0]) snprintf(err, errlen, "plain checkpoint refused: non-finite value in %s", r.bad);
    else snprintf(err, errlen, "plain checkpoint damaged (parameters)");
    if (pl->ac && (r.err || r.pos != len)) {
        snprintf(err, errlen, "plain checkpoint damaged (length, or a flag not 0/1)");
        hrl_ac_free(pl->ac);
        pl->ac = NULL;
    }
    free(buf);
    if (!pl->ac) {
        free(pl);
        return NULL;
    }
    return pl;
}

void hrl_plain_set_params(hrl_plain_t *pl, const hrl_plain_params_t *p)
{
    pl->p = *p;
    hrl_ac_set_params(pl->ac, &p->ac);
    pl->p.ac = *hrl_ac_params(pl->ac);
}
