/* The continuous actor-critic against hand-computed steps (TD error, trace decay, critic and actor
 * steps, sigma modulation, the terminal update, allocation timing), the noise's discrete law, and
 * a learning sanity check: a 1-D point mass learns to reach the origin within a bounded number of
 * episodes for a fixed seed. Save/load mid-episode continues bit for bit. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/rng.h"
#include "learn/actor_critic.h"

static hrl_ac_params_t P;

static void setup(void)
{
    hrl_ac_params_default(&P);
    P.capacity = 8;
}

/* A module with one unit at the origin (b = 1 everywhere) and the given weights. */
static hrl_ac_t *one_unit(double v, double w)
{
    P.a_min = 0.0; /* no allocation */
    hrl_ac_t *ac = hrl_ac_new(&P, 2, 1);
    ck_assert_ptr_nonnull(ac);
    double c[2] = {0, 0};
    hrl_ingnet_add(hrl_ac_critic(ac), c, &v);
    hrl_ingnet_add(hrl_ac_actor(ac), c, &w);
    return ac;
}

static double W(hrl_ac_t *ac, int actor, int k)
{
    return hrl_ingnet_weights_c(actor ? hrl_ac_actor(ac) : hrl_ac_critic(ac))[k];
}

START_TEST(td_critic_actor_by_hand)
{
    hrl_ac_t *ac = one_unit(0.2, 0.1);
    hrl_rng_t rng, twin;
    hrl_rng_seed(&rng, 5);
    twin = rng;
    hrl_ac_begin(ac, &rng);
    double n0 = hrl_rng_gauss(&twin); /* begin draws the stationary noise n_0 */
    double x[2] = {0.3, -0.1}, g = 0.1 * (1.0 - exp(-0.1)); /* kappa (1 - exp(-dt/kappa)) */
    hrl_ac_out_t o;
    hrl_ac_step(ac, x, 123.0, 1.0, &rng, &o); /* first step: outputs only, r ignored */
    ck_assert_int_eq(o.updated, 0);
    ck_assert_double_eq_tol(o.V, 0.2, 1e-15);
    ck_assert_double_eq_tol(o.f[0], 0.1, 1e-15);
    ck_assert_double_eq_tol(o.sigma, 0.3, 1e-15); /* 1 * min(1, max(0, 0.5 - 0.2)) */
    ck_assert_double_eq(o.n[0], n0);

    /* delta = r + (gamma V - V)/dt = -0.5 + (0.98*0.2 - 0.2)/0.01 = -0.9 */
    hrl_ac_step(ac, x, -0.5, 1.0, &rng, &o);
    ck_assert_int_eq(o.updated, 1);
    ck_assert_double_eq_tol(o.delta, -0.9, 1e-12);
    double v1 = 0.2 + 0.02 * -0.9 * g; /* trace after one step = g */
    ck_assert_double_eq_tol(W(ac, 0, 0), v1, 1e-15);
    double w1 = 0.1 + 0.02 * -0.9 * 0.3 * n0; /* alpha_a delta sigma n b */
    ck_assert_double_eq_tol(W(ac, 1, 0), w1, 1e-15);
    /* noise: n1 = rho_n n0 + sqrt(1 - rho_n^2) N */
    double rn = exp(-0.1), n1 = rn * n0 + sqrt(1 - rn * rn) * hrl_rng_gauss(&twin);
    ck_assert_double_eq_tol(o.n[0], n1, 1e-15);
    ck_assert_double_eq_tol(o.V, v1, 1e-15);
    double s1 = 0.5 - v1;

    /* third step: the trace decays by exp(-dt/kappa) and adds g again */
    double d2 = 0.0 + (0.98 * v1 - v1) / 0.01;
    hrl_ac_step(ac, x, 0.0, 1.0, &rng, &o);
    ck_assert_double_eq_tol(o.delta, d2, 1e-12);
    double e2 = exp(-0.1) * g + g;
    ck_assert_double_eq_tol(W(ac, 0, 0), v1 + 0.02 * d2 * e2, 1e-15);
    ck_assert_double_eq_tol(W(ac, 1, 0), w1 + 0.02 * d2 * s1 * n1, 1e-15);
    hrl_ac_free(ac);
}
END_TEST

START_TEST(rate_per_second_scales_by_dt)
{
    P.rate_per_second = 1;
    hrl_ac_t *ac = one_unit(0.2, 0.1);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 5);
    hrl_ac_begin(ac, &rng);
    double x[2] = {0, 0}, g = 0.1 * (1.0 - exp(-0.1));
    hrl_ac_out_t o;
    hrl_ac_step(ac, x, 0, 1.0, &rng, &o);
    hrl_ac_step(ac, x, -0.5, 1.0, &rng, &o);
    ck_assert_double_eq_tol(W(ac, 0, 0), 0.2 + 0.02 * 0.01 * -0.9 * g, 1e-15);
    hrl_ac_free(ac);
}
END_TEST

START_TEST(sigma_modulation_edges)
{
    const double v[] = {0.5, 0.9, -0.5, -3.0, 0.0, 0.25};
    const double m[] = {0.0, 0.0, 1.0, 1.0, 0.5, 0.25};
    for (int i = 0; i < 6; i++) {
        hrl_ac_t *ac = one_unit(v[i], 0);
        hrl_rng_t rng;
        hrl_rng_seed(&rng, 1);
        hrl_ac_begin(ac, &rng);
        double x[2] = {0, 0};
        hrl_ac_out_t o;
        hrl_ac_step(ac, x, 0, 0.4, &rng, &o);
        ck_assert_double_eq_tol(o.sigma, 0.4 * m[i], 1e-15);
        hrl_ac_free(ac);
    }
    P.sigma_modulate = 0;
    hrl_ac_t *ac = one_unit(0.9, 0);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 1);
    hrl_ac_begin(ac, &rng);
    double x[2] = {0, 0};
    hrl_ac_out_t o;
    hrl_ac_step(ac, x, 0, 0.3, &rng, &o);
    ck_assert_double_eq(o.sigma, 0.3);
    hrl_ac_free(ac);
}
END_TEST

START_TEST(terminal_and_timeout)
{
    hrl_ac_t *ac = one_unit(0.2, 0.1);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 2);
    double x[2] = {0, 0}, g = 0.1 * (1.0 - exp(-0.1));
    hrl_ac_out_t o;
    /* time-out: no update at all */
    hrl_ac_begin(ac, &rng);
    hrl_ac_step(ac, x, 0, 1.0, &rng, &o);
    hrl_ac_end(ac, -0.3, 5.0, 0);
    ck_assert_double_eq(W(ac, 0, 0), 0.2);
    ck_assert_double_eq(W(ac, 1, 0), 0.1);
    ck_assert_int_eq(hrl_ac_updates(ac), 0);
    /* terminal: delta = r + (r_final - V(x_prev))/dt = -0.1 + (1 - 0.2)/0.01 = 79.9 */
    hrl_ac_begin(ac, &rng);
    hrl_ac_step(ac, x, 0, 1.0, &rng, &o);
    double n0 = o.n[0];
    hrl_ac_end(ac, -0.1, 1.0, 1);
    ck_assert_double_eq_tol(W(ac, 0, 0), 0.2 + 0.02 * 79.9 * g, 1e-13);
    ck_assert_double_eq_tol(W(ac, 1, 0), 0.1 + 0.02 * 79.9 * 0.3 * n0, 1e-13);
    ck_assert_int_eq(hrl_ac_updates(ac), 1);
    /* end without a step since begin: nothing */
    hrl_ac_begin(ac, &rng);
    double v = W(ac, 0, 0);
    hrl_ac_end(ac, -0.1, 1.0, 1);
    ck_assert_double_eq(W(ac, 0, 0), v);
    hrl_ac_free(ac);
}
END_TEST

START_TEST(allocation_timing)
{
    P.a_min = 0.4;
    P.e_max = 0.0;
    hrl_ac_t *ac = hrl_ac_new(&P, 2, 1);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 3);
    hrl_ac_begin(ac, &rng);
    hrl_ac_out_t o;
    double x1[2] = {0.1, 0.2}, x2[2] = {0.12, 0.2}, x3[2] = {1.5, 0.0};
    hrl_ac_step(ac, x1, 0, 1.0, &rng, &o); /* no units, no update, no allocation */
    ck_assert_int_eq(hrl_ac_units(ac), 0);
    ck_assert_double_eq(o.V, 0.0);
    ck_assert_double_eq(o.f[0], 0.0);
    /* second step: delta = r = -0.7 about x1, which no unit covers: a unit at x1 with the TD
     * target V(x1) + delta dt = -0.007 as its critic weight, and f(x1) = 0 as the actor's */
    hrl_ac_step(ac, x2, -0.7, 1.0, &rng, &o);
    ck_assert_int_eq(o.allocated, 1);
    ck_assert_int_eq(hrl_ac_units(ac), 1);
    ck_assert_double_eq(hrl_ingnet_centers(hrl_ac_critic(ac))[0], 0.1);
    ck_assert_double_eq(hrl_ingnet_centers(hrl_ac_actor(ac))[1], 0.2);
    ck_assert_double_eq_tol(W(ac, 0, 0), -0.7 * 0.01, 1e-16);
    ck_assert_double_eq(W(ac, 1, 0), 0.0);
    ck_assert_double_eq_tol(o.V, -0.007, 1e-16); /* one unit: b = 1 */
    /* x2 is covered by the unit at x1 (a > 0.4): the next step adds nothing */
    hrl_ac_step(ac, x3, -0.7, 1.0, &rng, &o);
    ck_assert_int_eq(o.allocated, 0);
    /* x3 is 1.4 rad from x1: mu = 0.035/deg = 2.005/rad, a = exp(-(2.005*1.4)^2) << 0.4 */
    hrl_ac_step(ac, x3, -0.7, 1.0, &rng, &o);
    ck_assert_int_eq(o.allocated, 1);
    ck_assert_int_eq(hrl_ac_units(ac), 2);
    ck_assert_double_eq(hrl_ingnet_centers(hrl_ac_critic(ac))[2], 1.5);
    hrl_ac_free(ac);

    /* the "value" reading: the new critic unit copies V(x1), so V is unchanged there */
    P.critic_init = HRL_AC_INIT_VALUE;
    ac = hrl_ac_new(&P, 2, 1);
    hrl_ac_begin(ac, &rng);
    hrl_ac_step(ac, x1, 0, 1.0, &rng, &o);
    hrl_ac_step(ac, x2, -0.7, 1.0, &rng, &o);
    ck_assert_int_eq(hrl_ac_units(ac), 1);
    ck_assert_double_eq(W(ac, 0, 0), 0.0);
    hrl_ac_free(ac);

    /* e_max: |delta| dt must exceed it */
    P.critic_init = HRL_AC_INIT_TARGET;
    P.e_max = 0.01;
    ac = hrl_ac_new(&P, 2, 1);
    hrl_ac_begin(ac, &rng);
    hrl_ac_step(ac, x1, 0, 1.0, &rng, &o);
    hrl_ac_step(ac, x2, -0.7, 1.0, &rng, &o); /* 0.007 <= 0.01 */
    ck_assert_int_eq(hrl_ac_units(ac), 0);
    hrl_ac_step(ac, x3, -1.5, 1.0, &rng, &o); /* 0.015 > 0.01 */
    ck_assert_int_eq(hrl_ac_units(ac), 1);
    hrl_ac_free(ac);

    /* capacity: refusals are counted, the step goes on */
    P.e_max = 0.0;
    P.capacity = 1;
    ac = hrl_ac_new(&P, 2, 1);
    hrl_ac_begin(ac, &rng);
    hrl_ac_step(ac, x1, 0, 1.0, &rng, &o);
    hrl_ac_step(ac, x3, -0.7, 1.0, &rng, &o);
    hrl_ac_step(ac, x1, -0.7, 1.0, &rng, &o);
    ck_assert_int_eq(hrl_ac_units(ac), 1);
    ck_assert_int_eq(hrl_ac_refused(ac), 1);
    hrl_ac_free(ac);
}
END_TEST

START_TEST(noise_unit_variance)
{
    hrl_ac_t *ac = one_unit(0, 0);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 9);
    hrl_ac_begin(ac, &rng);
    double x[2] = {0, 0}, s2 = 0, c1 = 0, prev = 0;
    const int N = 200000;
    hrl_ac_out_t o;
    for (int k = 0; k < N; k++) {
        hrl_ac_step(ac, x, 0, 1.0, &rng, &o);
        s2 += o.n[0] * o.n[0];
        if (k) c1 += o.n[0] * prev;
        prev = o.n[0];
    }
    /* statistical, but deterministic for the seed; the bounds are 5 standard errors wide */
    ck_assert_double_eq_tol(s2 / N, 1.0, 0.05);
    ck_assert_double_eq_tol(c1 / s2, exp(-0.1), 0.01);
    hrl_ac_free(ac);
}
END_TEST

START_TEST(noise_white_scale)
{
    /* noise_scale = white: the filter driven by unit white noise, stationary sd sqrt(1/(2 tau_n)) */
    P.noise_scale = HRL_AC_NOISE_WHITE;
    hrl_ac_t *ac = one_unit(0, 0);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 9);
    hrl_ac_begin(ac, &rng);
    double x[2] = {0, 0}, s2 = 0;
    const int N = 200000;
    hrl_ac_out_t o;
    for (int k = 0; k < N; k++) {
        hrl_ac_step(ac, x, 0, 1.0, &rng, &o);
        s2 += o.n[0] * o.n[0];
    }
    ck_assert_double_eq_tol(s2 / N, 1.0 / (2.0 * 0.1), 0.25); /* 5, within 5 standard errors */
    hrl_ac_free(ac);
}
END_TEST

/* ---- the 1-D point mass: x = (p, v), reach |p| < 0.05 from p = -1, force saturated at 2 ---- */
enum { PM_REACHED = 1, PM_FELL = -1, PM_TIMEOUT = 0 };

static double h(double u) { return (2.0 / M_PI) * atan((M_PI / 2.0) * u); }

static void pm_move(double *x, double u)
{
    for (int i = 0; i < 10; i++) { /* 1 ms sub-steps, like the sim under the 10 ms learner */
        x[1] += (2.0 * u - 0.5 * x[1]) * 0.001;
        x[0] += x[1] * 0.001;
    }
}

static double pm_reward(const double *x) { return exp(-x[0] * x[0]) - 1.0; }

/* One episode. learn = 0: the noiseless policy f, no learning. Returns PM_*; *steps its length. */
static int pm_episode(hrl_ac_t *ac, hrl_rng_t *rng, double sigma_s, int learn, int *steps)
{
    double x[2] = {-1.0, 0.0}, r = 0.0;
    hrl_ac_out_t o;
    if (learn) hrl_ac_begin(ac, rng);
    for (int k = 0; k < 1000; k++) {
        *steps = k;
        if (k) r = pm_reward(x);
        int ev = fabs(x[0]) < 0.05 ? PM_REACHED : fabs(x[0]) > 2.5 ? PM_FELL : 2;
        if (ev != 2) {
            if (learn) hrl_ac_end(ac, r, ev == PM_REACHED ? exp(-x[1] * x[1] / 0.25) : -1.5, 1);
            return ev;
        }
        double u;
        if (learn) {
            hrl_ac_step(ac, x, r, sigma_s, rng, &o);
            u = h(o.f[0] + o.sigma * o.n[0]);
        } else {
            double f;
            hrl_ac_value(ac, x, &f);
            u = h(f);
        }
        pm_move(x, u);
    }
    if (learn) hrl_ac_end(ac, r, 0, 0);
    return PM_TIMEOUT;
}

static int pm_learn(int critic_init, uint64_t seed, int max_episodes, hrl_ac_t **out)
{
    hrl_ac_params_t p;
    hrl_ac_params_default(&p);
    p.critic_init = critic_init;
    p.capacity = 500;
    hrl_ac_t *ac = hrl_ac_new(&p, 2, 1);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, seed);
    int first = -1, steps;
    ck_assert_int_eq(pm_episode(ac, &rng, 0.5, 0, &steps), PM_TIMEOUT); /* f = 0 cannot reach */
    for (int ep = 1; ep <= max_episodes && first < 0; ep++) {
        pm_episode(ac, &rng, 0.5, 1, &steps);
        /* learnt: the noiseless policy reaches within 1.5 s (a full push needs 1.0 s) */
        if (ep % 5 == 0 && pm_episode(ac, &rng, 0.5, 0, &steps) == PM_REACHED && steps <= 150)
            first = ep;
    }
    if (out) *out = ac;
    else hrl_ac_free(ac);
    return first;
}

START_TEST(point_mass_learns_to_reach)
{
    hrl_ac_t *ac;
    int first = pm_learn(HRL_AC_INIT_TARGET, 42, 400, &ac);
    fprintf(stderr, "point mass (critic_init target): noiseless policy reaches after %d episodes, "
                    "%d units\n", first, hrl_ac_units(ac));
    ck_assert_msg(first > 0 && first <= 400, "not learnt in 400 episodes");
    hrl_ac_free(ac);
    first = pm_learn(HRL_AC_INIT_VALUE, 42, 400, NULL);
    fprintf(stderr, "point mass (critic_init value): reaches after %d episodes\n", first);
    ck_assert_msg(first > 0 && first <= 400, "value init: not learnt in 400 episodes");
}
END_TEST

static unsigned char *ac_bytes(const hrl_ac_t *ac, size_t *n)
{
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_ac_write(ac, &w);
    *n = w.len;
    return w.buf;
}

START_TEST(save_load_mid_episode_continues_exactly)
{
    hrl_ac_t *ac;
    pm_learn(HRL_AC_INIT_TARGET, 7, 20, &ac);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 99);
    hrl_ac_begin(ac, &rng);
    double x[2] = {-1, 0};
    hrl_ac_out_t o;
    for (int k = 0; k < 50; k++) {
        hrl_ac_step(ac, x, pm_reward(x), 0.5, &rng, &o);
        pm_move(x, h(o.f[0] + o.sigma * o.n[0]));
    }
    size_t n1, n2;
    unsigned char *b1 = ac_bytes(ac, &n1);
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, b1, n1);
    char err[200];
    hrl_ac_t *copy = hrl_ac_read(&r, err, sizeof err);
    ck_assert_msg(copy != NULL, "%s", err);
    ck_assert_uint_eq(r.pos, n1);
    unsigned char *b2 = ac_bytes(copy, &n2);
    ck_assert_uint_eq(n1, n2);
    ck_assert(memcmp(b1, b2, n1) == 0);
    /* both continue the same episode with the same RNG: identical outputs, bit for bit */
    hrl_rng_t r2 = rng;
    double y[2] = {x[0], x[1]};
    for (int k = 0; k < 200; k++) {
        hrl_ac_out_t o1, o2;
        hrl_ac_step(ac, x, pm_reward(x), 0.5, &rng, &o1);
        hrl_ac_step(copy, y, pm_reward(y), 0.5, &r2, &o2);
        ck_assert(memcmp(&o1, &o2, sizeof o1) == 0);
        pm_move(x, h(o1.f[0] + o1.sigma * o1.n[0]));
        pm_move(y, h(o2.f[0] + o2.sigma * o2.n[0]));
    }
    free(b1);
    free(b2);
    b1 = ac_bytes(ac, &n1);
    b2 = ac_bytes(copy, &n2);
    ck_assert(n1 == n2 && memcmp(b1, b2, n1) == 0);
    free(b1);
    free(b2);
    hrl_ac_free(copy);
    hrl_ac_free(ac);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("actor_critic");
    TCase *tc = tcase_create("rules");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_add_test(tc, td_critic_actor_by_hand);
    tcase_add_test(tc, rate_per_second_scales_by_dt);
    tcase_add_test(tc, sigma_modulation_edges);
    tcase_add_test(tc, terminal_and_timeout);
    tcase_add_test(tc, allocation_timing);
    tcase_add_test(tc, noise_unit_variance);
    tcase_add_test(tc, noise_white_scale);
    suite_add_tcase(s, tc);
    TCase *tl = tcase_create("learning");
    tcase_set_timeout(tl, 120);
    tcase_add_test(tl, point_mass_learns_to_reach);
    tcase_add_test(tl, save_load_mid_episode_continues_exactly);
    suite_add_tcase(s, tl);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
