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

static double pm_actor_kappa; /* the point mass's actor trace (0: the paper's one-step update) */

static int pm_learn(int critic_init, uint64_t seed, int max_episodes, hrl_ac_t **out)
{
    hrl_ac_params_t p;
    hrl_ac_params_default(&p);
    p.critic_init = critic_init;
    p.actor_kappa = pm_actor_kappa;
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
    pm_actor_kappa = _i ? 0.05 : 0.0; /* and with the actor's trace, which is state too */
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
    pm_actor_kappa = 0.0;
}
END_TEST

/* Analytic case 1: one unit (V constant over the state space) and a constant reward r. The TD error
 * is delta = r - V / tau, so every rate, trace and step size has the fixed point V = r tau: the
 * discounted integral of r over an infinite future, int_0^inf r exp(-s/tau) ds. Several r, tau,
 * kappa and both rate readings, each from two starting values on either side. */
START_TEST(constant_reward_converges_to_r_tau)
{
    const double rs[] = {-0.6, 0.25, -1.0};
    const double taus[] = {0.5, 0.2, 1.0};
    const double kappas[] = {0.1, 0.05, 0.3};
    for (int c = 0; c < 3; c++)
        for (int per = 0; per < 2; per++)
            for (int s0 = 0; s0 < 2; s0++) {
                P.tau = taus[c];
                P.kappa = kappas[c];
                P.rate_per_second = per;
                P.alpha_c = per ? 5.0 : 0.05;
                double target = rs[c] * taus[c];
                hrl_ac_t *ac = one_unit(s0 ? 2.0 : -2.0, 0.0);
                hrl_rng_t rng;
                hrl_rng_seed(&rng, 11);
                hrl_ac_begin(ac, &rng);
                double x[2] = {0.1, -0.2};
                hrl_ac_out_t o;
                for (int k = 0; k < 6000; k++) {
                    x[0] = 0.3 * sin(0.01 * k); /* the state moves; with one unit V does not */
                    hrl_ac_step(ac, x, rs[c], 1.0, &rng, &o);
                }
                ck_assert_msg(fabs(o.V - target) < 1e-6, "r %g tau %g per %d: V %.9f, r tau %.9f",
                              rs[c], taus[c], per, o.V, target);
                ck_assert_msg(fabs(o.delta) < 1e-5, "delta %g at the fixed point", o.delta);
                hrl_ac_free(ac);
            }
}
END_TEST

/* Analytic case 2: the critic's time course, and its independence of the learner step dt. With
 * rates per second (rate_per = second), one unit, a constant reward r, V(0) = 0 and the trace
 * starting at 0, the continuous equations (12)-(14) give
 *   de/dt = -e/kappa + 1            ->  e(t) = kappa (1 - exp(-t/kappa))
 *   dV/dt = alpha_c e(t) (r - V/tau) ->  r tau - V(t) = r tau exp(-(alpha_c/tau) E(t)),
 *   E(t) = int_0^t e = kappa (t - kappa (1 - exp(-t/kappa))).
 * The discretisation at dt = 0.01 s and at 0.005 s must both follow it: the stated tolerance is 1%
 * of r tau for each against the closed form (the discrete steps lag by about one dt) and 0.5% between
 * them, at every 0.5 s of a 6 s run. With rates per step (the paper's reading) halving dt doubles the
 * learning per second: the same check shows the two step sizes apart. */
static void critic_course(double dt, int per_second, double alpha, double *V, int nV)
{
    P.dt = dt;
    P.rate_per_second = per_second;
    P.alpha_c = alpha;
    P.tau = 0.5;
    P.kappa = 0.1;
    hrl_ac_t *ac = one_unit(0.0, 0.0);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, 3);
    hrl_ac_begin(ac, &rng);
    double x[2] = {0, 0};
    hrl_ac_out_t o;
    int per = (int)lround(0.5 / dt);
    hrl_ac_step(ac, x, 0.0, 1.0, &rng, &o); /* t = 0: outputs only */
    for (int k = 1, i = 0; i < nV; k++) {
        hrl_ac_step(ac, x, -1.0, 1.0, &rng, &o);
        if (k % per == 0) V[i++] = o.V;
    }
    hrl_ac_free(ac);
}

START_TEST(critic_time_course_and_dt)
{
    enum { N = 12 };
    const double r = -1.0, tau = 0.5, kappa = 0.1, alpha = 2.0;
    double a[N], b[N];
    critic_course(0.01, 1, alpha, a, N);
    critic_course(0.005, 1, alpha, b, N);
    for (int i = 0; i < N; i++) {
        double t = 0.5 * (i + 1);
        double E = kappa * (t - kappa * (1.0 - exp(-t / kappa)));
        double V = r * tau * (1.0 - exp(-(alpha / tau) * E));
        ck_assert_msg(fabs(a[i] - V) < 0.01 * fabs(r * tau), "dt 0.01, t %g: V %.6f, closed form %.6f",
                      t, a[i], V);
        ck_assert_msg(fabs(b[i] - V) < 0.01 * fabs(r * tau), "dt 0.005, t %g: V %.6f, closed form %.6f",
                      t, b[i], V);
        ck_assert_msg(fabs(a[i] - b[i]) < 0.005 * fabs(r * tau), "t %g: dt 0.01 %.6f, dt 0.005 %.6f", t,
                      a[i], b[i]);
    }
    /* per step: alpha 0.02 per step is 2 per second at dt 0.01 but 4 at dt 0.005 */
    critic_course(0.01, 0, 0.02, a, N);
    critic_course(0.005, 0, 0.02, b, N);
    ck_assert_msg(fabs(a[0] - b[0]) > 0.05 * fabs(r * tau), "per step: %.6f and %.6f", a[0], b[0]);
}
END_TEST

/* The input widths: mu is given per degree (angles) and seconds per degree (rates) and the nets take
 * radians, so a unit at the origin has a = exp(-1) exactly one width 1/mu away along each input:
 * 1/0.035 deg = 28.6 deg along an angle, 1/0.0087 deg/s = 114.9 deg/s along a rate. Two-joint (three
 * angles, three rates) and one-joint (two and two); a swapped or missing conversion moves a by
 * orders of magnitude. */
START_TEST(input_widths_in_degrees)
{
    const int nxs[] = {6, 4};
    for (int c = 0; c < 2; c++) {
        int nx = nxs[c], nang = nx / 2;
        P.a_min = 0.0;
        P.mu_angle = 0.035;
        P.mu_rate = 0.0087;
        hrl_ac_t *ac = hrl_ac_new(&P, nx, 1);
        ck_assert_ptr_nonnull(ac);
        double zero[6] = {0}, w = 0.0;
        hrl_ingnet_add(hrl_ac_critic(ac), zero, &w);
        for (int i = 0; i < nx; i++) {
            double x[6] = {0};
            double width_deg = i < nang ? 1.0 / 0.035 : 1.0 / 0.0087; /* deg or deg/s */
            x[i] = width_deg * (3.14159265358979323846 / 180.0);        /* rad or rad/s */
            double b[8];
            double a = hrl_ingnet_basis(hrl_ac_critic(ac), x, b);
            ck_assert_msg(fabs(a - exp(-1.0)) < 1e-12, "nx %d input %d: a %.15f, exp(-1) %.15f", nx,
                          i, a, exp(-1.0));
            x[i] *= 2.0; /* and exp(-4) two widths away: the metric is quadratic */
            a = hrl_ingnet_basis(hrl_ac_critic(ac), x, b);
            ck_assert_double_eq_tol(a, exp(-4.0), 1e-12);
        }
        hrl_ac_free(ac);
    }
}
END_TEST

/* sigma_modulation = normalised (Doya 2000): sigma = sigma_s min(1, max(0, (V1 - V) / (V1 - V0))).
 * Against the closed form over V from below V0 to above V1, for two (V0, V1); with V0 = V1 - 1 it is
 * the paper's min(1, max(0, V1 - V)) exactly; V0 >= V1 is refused. */
START_TEST(sigma_modulation_normalised)
{
    const double V0s[] = {-1.5, -0.5}, V1s[] = {0.5, 0.5};
    for (int c = 0; c < 2; c++)
        for (int i = 0; i <= 40; i++) {
            double v = -2.5 + 0.1 * i;
            P.sigma_modulate = 1;
            P.sigma_normalised = 1;
            P.V0 = V0s[c];
            P.V1 = V1s[c];
            hrl_ac_t *ac = one_unit(v, 0);
            hrl_rng_t rng;
            hrl_rng_seed(&rng, 1);
            hrl_ac_begin(ac, &rng);
            double x[2] = {0, 0};
            hrl_ac_out_t o;
            hrl_ac_step(ac, x, 0, 0.4, &rng, &o);
            double want = 0.4 * fmin(1.0, fmax(0.0, (V1s[c] - v) / (V1s[c] - V0s[c])));
            ck_assert_msg(fabs(o.sigma - want) < 1e-15, "V0 %g V %g: sigma %g, want %g", V0s[c], v,
                          o.sigma, want);
            if (c == 1) ck_assert_double_eq_tol(o.sigma, 0.4 * fmin(1.0, fmax(0.0, 0.5 - v)), 1e-15);
            hrl_ac_free(ac);
        }
    P.V0 = 0.5;
    ck_assert_ptr_null(hrl_ac_new(&P, 2, 1));
}
END_TEST

/* actor_kappa > 0 (ours): the actor learns through its own eligibility trace,
 *   z_j <- rho_a z_j + (1 - rho_a) sigma_{k-1} n_{j,k-1} b(x_{k-1}),  rho_a = exp(-dt/actor_kappa),
 *   w_j += alpha_a delta_k z_j,
 * instead of the last step's sigma n b alone: by hand over three steps and a terminal update; a
 * vanishing actor_kappa is the one-step rule to rounding over a 300-step episode; begin clears z. */
START_TEST(actor_trace_by_hand)
{
    P.actor_kappa = 0.05;
    hrl_ac_t *ac = one_unit(0.2, 0.1);
    hrl_rng_t rng, twin;
    hrl_rng_seed(&rng, 5);
    twin = rng;
    hrl_ac_begin(ac, &rng);
    double ra = exp(-0.01 / 0.05), rn = exp(-0.1);
    double n0 = hrl_rng_gauss(&twin);
    double x[2] = {0.3, -0.1};
    hrl_ac_out_t o;
    hrl_ac_step(ac, x, 0.0, 1.0, &rng, &o);
    double s0 = o.sigma, w = 0.1, z = 0.0;
    hrl_ac_step(ac, x, -0.5, 1.0, &rng, &o);
    z = (1 - ra) * s0 * n0;
    w += 0.02 * o.delta * z;
    ck_assert_double_eq_tol(W(ac, 1, 0), w, 1e-15);
    double n1 = rn * n0 + sqrt(1 - rn * rn) * hrl_rng_gauss(&twin), s1 = o.sigma;
    hrl_ac_step(ac, x, -0.2, 1.0, &rng, &o);
    z = ra * z + (1 - ra) * s1 * n1;
    w += 0.02 * o.delta * z;
    ck_assert_double_eq_tol(W(ac, 1, 0), w, 1e-15);
    double n2 = rn * n1 + sqrt(1 - rn * rn) * hrl_rng_gauss(&twin), s2 = o.sigma;
    double Vp = o.V;
    hrl_ac_end(ac, -0.1, -1.5, 1); /* a fall: the whole trace takes the blame */
    z = ra * z + (1 - ra) * s2 * n2;
    w += 0.02 * (-0.1 + (-1.5 - Vp) / 0.01) * z;
    ck_assert_double_eq_tol(W(ac, 1, 0), w, 1e-13);
    /* begin clears the trace: the next first update uses (1 - rho_a) sigma n only */
    twin = rng;
    hrl_ac_begin(ac, &rng);
    n0 = hrl_rng_gauss(&twin);
    hrl_ac_step(ac, x, 0.0, 1.0, &rng, &o);
    s0 = o.sigma;
    double w0 = W(ac, 1, 0);
    hrl_ac_step(ac, x, -0.5, 1.0, &rng, &o);
    ck_assert_double_eq_tol(W(ac, 1, 0), w0 + 0.02 * o.delta * (1 - ra) * s0 * n0, 1e-15);
    hrl_ac_free(ac);

    /* actor_kappa -> 0: the paper's rule */
    double wk[2];
    for (int c = 0; c < 2; c++) {
        P.actor_kappa = c ? 1e-6 : 0.0;
        ac = one_unit(0.2, 0.1);
        hrl_rng_seed(&rng, 8);
        hrl_ac_begin(ac, &rng);
        for (int k = 0; k < 300; k++) {
            x[0] = 0.2 * sin(0.03 * k);
            hrl_ac_step(ac, x, -0.3 + 0.2 * cos(0.05 * k), 1.0, &rng, &o);
        }
        wk[c] = W(ac, 1, 0);
        hrl_ac_free(ac);
    }
    ck_assert_msg(fabs(wk[0] - wk[1]) < 1e-12, "one-step %.15f, trace 1e-6 s %.15f", wk[0], wk[1]);
    ck_assert_msg(fabs(wk[0] - 0.1) > 1e-6, "the actor did not move: %.15f", wk[0]);
}
END_TEST

START_TEST(point_mass_learns_with_actor_trace)
{
    pm_actor_kappa = 0.05;
    hrl_ac_t *ac;
    int first = pm_learn(HRL_AC_INIT_TARGET, 42, 400, &ac);
    fprintf(stderr, "point mass (actor trace 0.05 s): reaches after %d episodes\n", first);
    ck_assert_msg(first > 0 && first <= 400, "actor trace: not learnt in 400 episodes");
    hrl_ac_free(ac);
    pm_actor_kappa = 0.0;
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
    tcase_add_test(tc, input_widths_in_degrees);
    tcase_add_test(tc, sigma_modulation_normalised);
    tcase_add_test(tc, actor_trace_by_hand);
    suite_add_tcase(s, tc);
    TCase *tl = tcase_create("learning");
    tcase_set_timeout(tl, 120);
    tcase_add_checked_fixture(tl, setup, NULL);
    tcase_add_test(tl, constant_reward_converges_to_r_tau);
    tcase_add_test(tl, critic_time_course_and_dt);
    tcase_add_test(tl, point_mass_learns_to_reach);
    tcase_add_loop_test(tl, save_load_mid_episode_continues_exactly, 0, 2);
    tcase_add_test(tl, point_mass_learns_with_actor_trace);
    suite_add_tcase(s, tl);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
