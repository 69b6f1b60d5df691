/* The lower level around its modules: the paper's defaults and config/learner.ini, the sigma_s
 * schedule (21) at its breakpoints, the rewards (19)-(20) at their edges with the remembered
 * sub-goal velocities, the module pool, and save/load bit for bit with an exact continuation. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "learn/lower.h"
#include "learn/plain.h"
#include "learn/qlambda.h"

#define D HRL_DEG

START_TEST(defaults_are_the_papers)
{
    hrl_lower_params_t p;
    hrl_lower_params_default(&p);
    ck_assert_double_eq(p.ac.alpha_c, 0.02);
    ck_assert_double_eq(p.ac.alpha_a, 0.02);
    ck_assert_double_eq(p.ac.tau, 0.5);
    ck_assert_double_eq(p.ac.kappa, 0.1);
    ck_assert_double_eq(p.ac.tau_n, 0.1);
    ck_assert_double_eq(p.ac.V1, 0.5);
    ck_assert_double_eq(p.ac.dt, 0.01);
    ck_assert_double_eq(p.ac.mu_angle, 0.035);
    ck_assert_double_eq(p.ac.mu_rate, 0.0087);
    ck_assert_double_eq(p.ac.e_max, 0.0);
    ck_assert_double_eq(p.ac.a_min, 0.4);
    ck_assert_double_eq(p.sigma0, 0.01);
    ck_assert_double_eq(p.sigma1, 0.5);
    ck_assert_double_eq(p.sigma2, 0.1);
    ck_assert_int_eq(p.m1, 300);
    ck_assert_int_eq(p.m2, 600);
    ck_assert_double_eq_tol(p.s_theta, 30 * D, 1e-15);
    ck_assert_double_eq_tol(p.s_thetadot, 60 * D, 1e-15);
    ck_assert_double_eq(p.eta, 0.9);
    ck_assert_double_eq(p.fall_reward, -1.5);
    ck_assert_double_eq_tol(p.reach, 10 * D, 1e-15);
}
END_TEST

START_TEST(config_file_matches_defaults)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    ck_assert_msg(hrl_cfg_load_file(cfg, "config/learner.ini") == 0, "%s", hrl_cfg_error(cfg));
    hrl_lower_params_t l, ld;
    hrl_ql_params_t q, qd;
    hrl_plain_params_t pl, pd;
    ck_assert_int_eq(hrl_lower_params_from_config(&l, cfg), 0);
    ck_assert_int_eq(hrl_ql_params_from_config(&q, cfg), 0);
    ck_assert_int_eq(hrl_plain_params_from_config(&pl, cfg), 0);
    static const char *const owned[] = {"lower", "upper", "plain", NULL};
    ck_assert_msg(hrl_cfg_finish(cfg, owned) == 0, "%s", hrl_cfg_error(cfg)); /* no stale key */
    hrl_lower_params_default(&ld);
    hrl_ql_params_default(&qd);
    hrl_plain_params_default(&pd);
    /* the file writes every default out: the same values (within deg -> rad rounding) */
    ck_assert_double_eq(l.ac.alpha_c, ld.ac.alpha_c);
    ck_assert_double_eq(l.ac.V1, ld.ac.V1);
    ck_assert_int_eq(l.ac.capacity, ld.ac.capacity);
    ck_assert_int_eq(l.ac.critic_init, ld.ac.critic_init);
    ck_assert_int_eq(l.ac.rate_per_second, ld.ac.rate_per_second);
    ck_assert_double_eq(l.ac.mu_angle, ld.ac.mu_angle);
    ck_assert_double_eq(l.ac.mu_rate, ld.ac.mu_rate);
    ck_assert_double_eq(l.sigma1, ld.sigma1);
    ck_assert_int_eq(l.m2, ld.m2);
    ck_assert_double_eq_tol(l.s_theta, ld.s_theta, 1e-15);
    ck_assert_double_eq_tol(l.reach, ld.reach, 1e-15);
    ck_assert_int_eq(l.max_modules, ld.max_modules);
    ck_assert_int_eq(q.dims, qd.dims);
    for (int d = 0; d < 3; d++) {
        ck_assert_double_eq_tol(q.lo[d], qd.lo[d], 1e-15);
        ck_assert_double_eq_tol(q.hi[d], qd.hi[d], 1e-15);
        ck_assert_double_eq_tol(q.step[d], qd.step[d], 1e-15);
    }
    ck_assert_double_eq(q.gamma, 0.5);
    ck_assert_double_eq(q.lambda, 0.9);
    ck_assert_double_eq(q.alpha_q, 0.1);
    ck_assert_double_eq(q.beta_scale, 0.2);
    ck_assert_int_eq(q.use_rsub, 1);
    ck_assert_double_eq(pl.ac.V1, 0.0);
    ck_assert_int_eq(pl.m1, 1000);
    ck_assert_int_eq(pl.m2, 1500);
    ck_assert_int_eq(pl.reward_sin, pd.reward_sin);
    ck_assert_double_eq_tol(pl.s_thetadot, 240 * D, 1e-15);
    ck_assert_double_eq_tol(pl.theta1_min, -150 * D, 1e-15);
    hrl_cfg_free(cfg);
}
END_TEST

START_TEST(config_overrides_and_errors)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.sigma1=0.3"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.critic_init=value"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.mu_angle=0.07"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "upper.dims=2"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "upper.theta1_step=25"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "plain.reward_theta_m=sin"), 0);
    hrl_lower_params_t l;
    hrl_ql_params_t q;
    hrl_plain_params_t pl;
    ck_assert_int_eq(hrl_lower_params_from_config(&l, cfg), 0);
    ck_assert_int_eq(hrl_ql_params_from_config(&q, cfg), 0);
    ck_assert_int_eq(hrl_plain_params_from_config(&pl, cfg), 0);
    ck_assert_double_eq(l.sigma1, 0.3);
    ck_assert_int_eq(l.ac.critic_init, HRL_AC_INIT_VALUE);
    ck_assert_double_eq(l.ac.mu_angle, 0.07);
    ck_assert_int_eq(q.dims, 2);
    ck_assert_double_eq_tol(q.step[1], 25 * D, 1e-15);
    ck_assert_int_eq(pl.reward_sin, 1);
    hrl_cfg_free(cfg);

    cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "lower.m2=100"); /* below m1 = 300 */
    ck_assert_int_eq(hrl_lower_params_from_config(&l, cfg), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(cfg), "m2"));
    hrl_cfg_free(cfg);
    cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "lower.critic_init=guess");
    ck_assert_int_eq(hrl_lower_params_from_config(&l, cfg), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(cfg), "critic_init"));
    hrl_cfg_free(cfg);
}
END_TEST

static hrl_lower_t *mk(int nx, int nu, int maxmod)
{
    hrl_lower_params_t p;
    hrl_lower_params_default(&p);
    p.ac.capacity = 300;
    p.max_modules = maxmod;
    hrl_lower_t *l = hrl_lower_new(&p, nx, nu, 77);
    ck_assert_ptr_nonnull(l);
    return l;
}

START_TEST(sigma_schedule_per_module)
{
    /* sigma_schedule = module: m of (21) is the module's own count of trials in control */
    hrl_lower_params_t p;
    hrl_lower_params_default(&p);
    p.max_modules = 2;
    p.ac.capacity = 10;
    p.sigma_per_module = 1;
    hrl_lower_t *l = hrl_lower_new(&p, 6, 2, 3);
    ck_assert_ptr_nonnull(hrl_lower_module(l, 4));
    ck_assert_ptr_nonnull(hrl_lower_module(l, 9));
    for (int k = 0; k < 450; k++) hrl_lower_begin(l, 4);
    ck_assert_int_eq(hrl_lower_uses(l, 4), 450);
    ck_assert_int_eq(hrl_lower_uses(l, 9), 0);
    ck_assert_int_eq(hrl_lower_uses(l, 5), 0); /* no module */
    ck_assert_double_eq_tol(hrl_lower_sigma_at(l, 4, 2000, 0), 0.3, 1e-15);
    ck_assert_double_eq(hrl_lower_sigma_at(l, 9, 2000, 0), 0.5); /* a new module explores */
    ck_assert_double_eq(hrl_lower_sigma_at(l, 9, 2000, 1), 0.01);
    /* the counts survive a checkpoint */
    char *buf;
    size_t len;
    FILE *f = open_memstream(&buf, &len);
    ck_assert_int_eq(hrl_lower_save(l, f), 0);
    fclose(f);
    f = fmemopen(buf, len, "rb");
    char err[128];
    hrl_lower_t *c = hrl_lower_load(f, err, sizeof err);
    fclose(f);
    ck_assert_ptr_nonnull(c);
    ck_assert_int_eq(hrl_lower_uses(c, 4), 450);
    ck_assert_double_eq_tol(hrl_lower_sigma_at(c, 4, 2000, 0), 0.3, 1e-15);
    /* the paper's schedule ignores the counts */
    p.sigma_per_module = 0;
    hrl_lower_set_params(l, &p);
    ck_assert_double_eq(hrl_lower_sigma_at(l, 4, 2000, 0), 0.1);
    hrl_lower_free(c);
    hrl_lower_free(l);
    free(buf);
}
END_TEST

/* sigma_schedule = standups: sigma_s of a module falls with the successful stand-ups that passed
 * through it (sigma1 up to n1 of them, linear to sigma2 at n2), whatever the trial; a cell met twice
 * in one stand-up counts once; the final sub-goal keeps sigma0; the counts survive a checkpoint.
 * trials_standups: the smaller of the trial schedule (21) and the stand-up one. The oracle is the
 * closed-form ramp at every count 0..n2+2 and at several trials. */
static double ramp(double a, double b, long n1, long n2, long m)
{
    if (m <= n1) return a;
    if (m >= n2) return b;
    return ((double)(n2 - m) * a + (double)(m - n1) * b) / (double)(n2 - n1);
}

START_TEST(sigma_schedule_standups)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.sigma_schedule=standups"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.standups1=1"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.standups2=5"), 0);
    hrl_lower_params_t p;
    ck_assert_int_eq(hrl_lower_params_from_config(&p, cfg), 0);
    hrl_cfg_free(cfg);
    p.max_modules = 4;
    p.ac.capacity = 10;
    hrl_lower_t *l = hrl_lower_new(&p, 6, 2, 3);
    ck_assert_ptr_nonnull(l);
    const long trials[] = {1, 299, 450, 700, 5000};
    const int chain[3] = {4, 7, 4}; /* 4 twice: counts once */
    const double td[3][3] = {{0}};
    for (int n = 0; n <= 7; n++) {
        for (int t = 0; t < 5; t++) {
            ck_assert_double_eq_tol(hrl_lower_sigma_at(l, 4, trials[t], 0),
                                    ramp(0.5, 0.1, 1, 5, n), 1e-15);
            ck_assert_double_eq_tol(hrl_lower_sigma_at(l, 7, trials[t], 0),
                                    ramp(0.5, 0.1, 1, 5, n), 1e-15);
            ck_assert_double_eq(hrl_lower_sigma_at(l, 9, trials[t], 0), 0.5); /* never stood */
            ck_assert_double_eq(hrl_lower_sigma_at(l, 4, trials[t], 1), 0.01);
        }
        ck_assert_int_eq(hrl_lower_standups(l, 4), n);
        hrl_lower_on_success(l, 3, chain, td);
    }
    hrl_lower_module(l, 9);
    hrl_lower_on_success(l, 1, (const int[]){9}, td);
    ck_assert_int_eq(hrl_lower_standups(l, 9), 1);
    ck_assert_int_eq(hrl_lower_standups(l, 4), 8);
    /* the counts survive a checkpoint */
    char *buf;
    size_t len;
    FILE *f = open_memstream(&buf, &len);
    ck_assert_int_eq(hrl_lower_save(l, f), 0);
    fclose(f);
    f = fmemopen(buf, len, "rb");
    char err[128];
    hrl_lower_t *c = hrl_lower_load(f, err, sizeof err);
    fclose(f);
    ck_assert_msg(c != NULL, "%s", err);
    ck_assert_int_eq(hrl_lower_standups(c, 4), 8);
    ck_assert_int_eq(hrl_lower_standups(c, 9), 1);
    ck_assert_double_eq(hrl_lower_sigma_at(c, 4, 1, 0), 0.1);
    /* trials_standups: the smaller of the two */
    p.sigma_standups = 2;
    hrl_lower_set_params(c, &p);
    for (int t = 0; t < 5; t++) {
        double clock = ramp(0.5, 0.1, 300, 600, trials[t]);
        ck_assert_double_eq_tol(hrl_lower_sigma_at(c, 9, trials[t], 0), fmin(clock, 0.5), 1e-15);
        ck_assert_double_eq_tol(hrl_lower_sigma_at(c, 4, trials[t], 0), 0.1, 1e-15);
        ck_assert_double_eq_tol(hrl_lower_sigma_at(c, 11, trials[t], 0), clock, 1e-15);
    }
    /* the paper's schedule ignores the counts */
    p.sigma_standups = 0;
    hrl_lower_set_params(c, &p);
    ck_assert_double_eq(hrl_lower_sigma_at(c, 4, 1, 0), 0.5);
    hrl_lower_free(c);
    hrl_lower_free(l);
    free(buf);
    /* a ramp that ends before it starts is refused */
    cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.standups1=4"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "lower.standups2=2"), 0);
    ck_assert_int_eq(hrl_lower_params_from_config(&p, cfg), -1);
    hrl_cfg_free(cfg);
}
END_TEST

START_TEST(sigma_schedule_breakpoints)
{
    hrl_lower_t *l = mk(6, 2, 2);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 1, 0), 0.5);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 300, 0), 0.5);
    ck_assert_double_eq_tol(hrl_lower_sigma_s(l, 301, 0), (299 * 0.5 + 1 * 0.1) / 300, 1e-15);
    ck_assert_double_eq_tol(hrl_lower_sigma_s(l, 450, 0), 0.3, 1e-15);
    ck_assert_double_eq_tol(hrl_lower_sigma_s(l, 599, 0), (1 * 0.5 + 299 * 0.1) / 300, 1e-15);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 600, 0), 0.1);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 5000, 0), 0.1);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 1, 1), 0.01);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 450, 1), 0.01);
    hrl_lower_free(l);
    /* the real robot's schedule m1 = 0, m2 = 150 and a degenerate m1 = m2 */
    hrl_lower_params_t p;
    hrl_lower_params_default(&p);
    p.max_modules = 1;
    p.ac.capacity = 10;
    p.m1 = 0, p.m2 = 150, p.sigma1 = 0.3, p.sigma2 = 0.05;
    l = hrl_lower_new(&p, 6, 2, 1);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 0, 0), 0.3);
    ck_assert_double_eq_tol(hrl_lower_sigma_s(l, 75, 0), 0.175, 1e-15);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 150, 0), 0.05);
    hrl_lower_free(l);
    p.m1 = p.m2 = 10;
    l = hrl_lower_new(&p, 6, 2, 1);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 10, 0), 0.3);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 11, 0), 0.05);
    hrl_lower_free(l);
    /* Section 3.4: fixed sigma, and the modules no longer modulate by V */
    p.sigma_fixed = 0.3;
    l = hrl_lower_new(&p, 4, 1, 1);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 1, 0), 0.3);
    ck_assert_double_eq(hrl_lower_sigma_s(l, 1, 1), 0.3);
    ck_assert_int_eq(hrl_ac_params(hrl_lower_module(l, 0))->sigma_modulate, 0);
    hrl_lower_free(l);
}
END_TEST

START_TEST(rewards_at_edges)
{
    hrl_lower_t *l = mk(6, 2, 4);
    double X[3] = {30 * D, -50 * D, 0}, Xh[3] = {30 * D, -50 * D, 0};
    ck_assert_double_eq(hrl_lower_reward_track(l, X, Xh, 3), 0.0);
    Xh[1] += 30 * D; /* one width away: e^-1 - 1 */
    ck_assert_double_eq_tol(hrl_lower_reward_track(l, X, Xh, 3), exp(-1.0) - 1.0, 1e-15);
    Xh[2] = 30 * D; /* in 3-D both count: e^-2 - 1; in 2-D the third is ignored */
    ck_assert_double_eq_tol(hrl_lower_reward_track(l, X, Xh, 3), exp(-2.0) - 1.0, 1e-15);
    ck_assert_double_eq_tol(hrl_lower_reward_track(l, X, Xh, 2), exp(-1.0) - 1.0, 1e-15);
    Xh[0] = 300 * D;
    ck_assert_double_eq_tol(hrl_lower_reward_track(l, X, Xh, 3), -1.0, 1e-12);
    ck_assert_double_eq(hrl_lower_reward_fall(l), -1.5);
    /* reached: ||X - Xhat|| < 10 deg */
    double a[3] = {0, 0, 0}, b[3] = {9.99 * D, 0, 0}, c[3] = {6 * D, 8.01 * D, 0};
    ck_assert_int_eq(hrl_lower_reached(l, a, b, 3), 1);
    ck_assert_int_eq(hrl_lower_reached(l, a, c, 3), 0);
    ck_assert_int_eq(hrl_lower_reached(l, a, c, 1), 1);

    /* (20) is 0 before the first success through the cell */
    double td[3] = {10 * D, -20 * D, 5 * D};
    ck_assert_double_eq(hrl_lower_reward_reached(l, 3, td), 0.0);
    hrl_lower_module(l, 3);
    ck_assert_double_eq(hrl_lower_reward_reached(l, 3, td), 0.0);
    /* first success: thetadot_hat = the velocity then; reward 1 there, e^-1 one width away */
    int cells[2] = {3, 5};
    double v[2][3] = {{10 * D, -20 * D, 5 * D}, {0, 0, 0}};
    hrl_lower_on_success(l, 2, cells, (const double(*)[3])v);
    ck_assert_double_eq(hrl_lower_reward_reached(l, 3, td), 1.0);
    double td2[3] = {10 * D, 40 * D, 5 * D};
    ck_assert_double_eq_tol(hrl_lower_reward_reached(l, 3, td2), exp(-1.0), 1e-15);
    ck_assert_ptr_nonnull(hrl_lower_find(l, 5)); /* a success names the module it needs */
    /* later successes average: hat = 0.9 hat + 0.1 v */
    double w[2][3] = {{20 * D, -20 * D, -5 * D}, {1, 2, 3}};
    hrl_lower_on_success(l, 2, cells, (const double(*)[3])w);
    double h[3];
    ck_assert_int_eq(hrl_lower_thetadot_hat(l, 3, h), 1);
    ck_assert_double_eq_tol(h[0], 11 * D, 1e-15);
    ck_assert_double_eq_tol(h[1], -20 * D, 1e-15);
    ck_assert_double_eq_tol(h[2], 4 * D, 1e-15);
    hrl_lower_thetadot_hat(l, 5, h);
    ck_assert_double_eq_tol(h[2], 0.3, 1e-15);
    hrl_lower_counters_t cnt;
    hrl_lower_counters(l, &cnt);
    ck_assert_int_eq(cnt.successes, 2);
    hrl_lower_free(l);

    /* one-joint: two rates (theta0, theta1) */
    l = mk(4, 1, 2);
    int one = 0;
    double v1[1][3] = {{10 * D, 20 * D, 1e9}};
    hrl_lower_on_success(l, 1, &one, (const double(*)[3])v1);
    double r2[2] = {10 * D, 80 * D};
    ck_assert_double_eq_tol(hrl_lower_reward_reached(l, 0, r2), exp(-1.0), 1e-15);
    hrl_lower_free(l);
}
END_TEST

START_TEST(module_pool)
{
    hrl_lower_t *l = mk(6, 2, 2);
    ck_assert_int_eq(hrl_lower_modules(l), 0);
    ck_assert_ptr_null(hrl_lower_find(l, 7));
    hrl_ac_t *a = hrl_lower_module(l, 7);
    ck_assert_ptr_nonnull(a);
    ck_assert_ptr_eq(hrl_lower_module(l, 7), a);
    ck_assert_ptr_eq(hrl_lower_find(l, 7), a);
    hrl_ac_t *b = hrl_lower_module(l, 2);
    ck_assert_ptr_nonnull(b);
    ck_assert_ptr_ne(a, b);
    ck_assert_int_eq(hrl_lower_modules(l), 2);
    ck_assert_int_eq(hrl_lower_module_cell(l, 0), 7);
    ck_assert_int_eq(hrl_lower_module_cell(l, 1), 2);
    ck_assert_ptr_null(hrl_lower_module(l, 9)); /* pool of 2 exhausted */
    ck_assert_ptr_null(hrl_lower_module(l, -1));
    hrl_lower_counters_t c;
    hrl_lower_counters(l, &c);
    ck_assert_int_eq(c.pool_refused, 1);
    ck_assert_int_eq(hrl_ac_nx(a), 6);
    ck_assert_int_eq(hrl_ac_nu(a), 2);
    hrl_lower_free(l);
}
END_TEST

/* Drives module `cell` along a made-up trajectory for n steps. */
static void drive(hrl_lower_t *l, int cell, int n, int begin, double t0)
{
    hrl_ac_t *ac = hrl_lower_module(l, cell);
    if (begin) hrl_ac_begin(ac, hrl_lower_rng(l));
    for (int k = 0; k < n; k++) {
        double t = t0 + 0.01 * k, x[6];
        for (int i = 0; i < 6; i++) x[i] = sin(t * (1 + i) + cell) * (i < 3 ? 1.5 : 4.0);
        double X[3] = {x[0], x[1], x[2]}, Xh[3] = {0.2, -0.5, 0.1};
        hrl_ac_out_t o;
        hrl_ac_step(ac, x, hrl_lower_reward_track(l, X, Xh, 3), hrl_lower_sigma_s(l, 10, 0),
                    hrl_lower_rng(l), &o);
    }
}

static unsigned char *lower_bytes(const hrl_lower_t *l, size_t *n)
{
    char *b = NULL;
    FILE *f = open_memstream(&b, n);
    ck_assert_int_eq(hrl_lower_save(l, f), 0);
    fclose(f);
    return (unsigned char *)b;
}

static hrl_lower_t *lower_from(unsigned char *b, size_t n, char *err, size_t errlen)
{
    FILE *f = fmemopen(b, n, "rb");
    hrl_lower_t *l = hrl_lower_load(f, err, errlen);
    fclose(f);
    return l;
}

START_TEST(save_load_continues_exactly)
{
    hrl_lower_t *l = mk(6, 2, 4);
    drive(l, 4, 300, 1, 0.0);
    hrl_ac_end(hrl_lower_module(l, 4), -0.2, -1.5, 1);
    int cells[1] = {4};
    double v[1][3] = {{0.1, 0.2, 0.3}};
    hrl_lower_on_success(l, 1, cells, (const double(*)[3])v);
    drive(l, 9, 150, 1, 3.0); /* left mid-episode */
    size_t n1, n2;
    unsigned char *b1 = lower_bytes(l, &n1);
    char err[200];
    hrl_lower_t *c = lower_from(b1, n1, err, sizeof err);
    ck_assert_msg(c != NULL, "%s", err);
    unsigned char *b2 = lower_bytes(c, &n2);
    ck_assert(n1 == n2 && memcmp(b1, b2, n1) == 0);
    free(b2);
    ck_assert_int_eq(hrl_lower_modules(c), 2);
    hrl_lower_counters_t ca, cb;
    hrl_lower_counters(l, &ca);
    hrl_lower_counters(c, &cb);
    ck_assert(memcmp(&ca, &cb, sizeof ca) == 0);
    ck_assert(ca.units > 0);
    /* both continue: the open episode, a new module, a success */
    hrl_lower_t *both[2] = {l, c};
    for (int i = 0; i < 2; i++) {
        drive(both[i], 9, 100, 0, 4.5);
        hrl_ac_end(hrl_lower_module(both[i], 9), 0.0, 0.7, 1);
        drive(both[i], 1, 120, 1, 8.0);
        hrl_lower_on_success(both[i], 1, cells, (const double(*)[3])v);
    }
    free(b1);
    b1 = lower_bytes(l, &n1);
    b2 = lower_bytes(c, &n2);
    ck_assert(n1 == n2 && memcmp(b1, b2, n1) == 0);
    /* damage and foreign files */
    b1[n1 / 3] ^= 0x40;
    ck_assert_ptr_null(lower_from(b1, n1, err, sizeof err));
    ck_assert_msg(strstr(err, "checksum") != NULL, "%s", err);
    hrl_ql_params_t qp;
    hrl_ql_params_default(&qp);
    hrl_ql_t *q = hrl_ql_new(&qp, 1);
    char *qb = NULL;
    size_t qn;
    FILE *f = open_memstream(&qb, &qn);
    hrl_ql_save(q, f);
    fclose(f);
    ck_assert_ptr_null(lower_from((unsigned char *)qb, qn, err, sizeof err));
    ck_assert_msg(strstr(err, "magic") != NULL, "%s", err);
    free(qb);
    hrl_ql_free(q);
    free(b1);
    free(b2);
    hrl_lower_free(c);
    hrl_lower_free(l);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("learn_lower");
    TCase *tc = tcase_create("lower");
    tcase_add_test(tc, defaults_are_the_papers);
    tcase_add_test(tc, config_file_matches_defaults);
    tcase_add_test(tc, config_overrides_and_errors);
    tcase_add_test(tc, sigma_schedule_breakpoints);
    tcase_add_test(tc, sigma_schedule_per_module);
    tcase_add_test(tc, sigma_schedule_standups);
    tcase_add_test(tc, rewards_at_edges);
    tcase_add_test(tc, module_pool);
    tcase_add_test(tc, save_load_continues_exactly);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
