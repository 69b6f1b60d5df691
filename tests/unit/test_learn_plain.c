/* The plain baseline (Section 3.3): reward (22) at its edges with cos(theta_m) and as printed
 * (sin), its noise schedule, V1 = 0, and save/load bit for bit with an exact continuation. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "learn/plain.h"
#include "learn/rewards.h"

#define D HRL_DEG

static hrl_plain_t *mk(int use_sin)
{
    hrl_plain_params_t p;
    hrl_plain_params_default(&p);
    p.reward_sin = use_sin;
    p.ac.capacity = 200;
    hrl_plain_t *pl = hrl_plain_new(&p, 4, 1, 3);
    ck_assert_ptr_nonnull(pl);
    return pl;
}

START_TEST(reward_22_edges)
{
    const double L = 0.7, zero[2] = {0, 0};
    hrl_plain_t *c = mk(0), *s = mk(1);
    /* upright and still: 0.3 + 0.3 cos 0 + 0.4 - 1 = 0 (the maximum); as printed: -0.3 */
    ck_assert_double_eq_tol(hrl_plain_reward(c, L, L, 0.0, zero, zero), 0.0, 1e-15);
    ck_assert_double_eq_tol(hrl_plain_reward(s, L, L, 0.0, zero, zero), -0.3, 1e-15);
    /* lying (theta0 = 90 deg, y = 0): 0.4 exp(-(90/60)^2) - 1, plus 0.3 sin 90 as printed */
    double lie[2] = {90 * D, 0};
    double base = 0.4 * exp(-2.25) - 1.0;
    ck_assert_double_eq_tol(hrl_plain_reward(c, 0.0, L, 90 * D, lie, zero), base, 1e-15);
    ck_assert_double_eq_tol(hrl_plain_reward(s, 0.0, L, 90 * D, lie, zero), base + 0.3, 1e-15);
    /* the printed sin term pays for lying, shrinking the upright-over-lying margin from
     * 0.6 + 0.4 (1 - e^-2.25) to 0.4 (1 - e^-2.25): the reason cos is the default */
    double mc = hrl_plain_reward(c, L, L, 0.0, zero, zero) - hrl_plain_reward(c, 0, L, 90 * D, lie, zero);
    double ms = hrl_plain_reward(s, L, L, 0.0, zero, zero) - hrl_plain_reward(s, 0, L, 90 * D, lie, zero);
    ck_assert_double_eq_tol(mc, 0.6 + 0.4 * (1 - exp(-2.25)), 1e-15);
    ck_assert_double_eq_tol(ms, 0.4 * (1 - exp(-2.25)), 1e-15);
    /* widths: theta 60 deg and thetadot 240 deg/s each one e-fold */
    double th[2] = {60 * D, 0}, thd[2] = {0, 240 * D};
    ck_assert_double_eq_tol(hrl_plain_reward(c, L, L, 0.0, th, zero), 0.6 + 0.4 * exp(-1) - 1,
                            1e-15);
    ck_assert_double_eq_tol(hrl_plain_reward(c, L, L, 0.0, zero, thd), 0.6 + 0.4 * exp(-1) - 1,
                            1e-15);
    ck_assert_double_eq_tol(hrl_plain_reward(c, L, L, 0.0, th, thd), 0.6 + 0.4 * exp(-2) - 1,
                            1e-15);
    ck_assert_double_eq(hrl_plain_reward_fall(c), -1.0);
    hrl_plain_free(c);
    hrl_plain_free(s);
}
END_TEST

START_TEST(schedule_and_defaults)
{
    hrl_plain_t *pl = mk(0);
    ck_assert_double_eq(hrl_plain_sigma_s(pl, 1), 0.3);
    ck_assert_double_eq(hrl_plain_sigma_s(pl, 1000), 0.3);
    ck_assert_double_eq_tol(hrl_plain_sigma_s(pl, 1250), 0.2, 1e-15);
    ck_assert_double_eq(hrl_plain_sigma_s(pl, 1500), 0.1);
    ck_assert_double_eq(hrl_plain_sigma_s(pl, 2000), 0.1);
    ck_assert_double_eq(hrl_ac_params(hrl_plain_ac(pl))->V1, 0.0);
    /* V1 = 0: no exploration once V >= 0, full noise at V <= -1 */
    hrl_ac_t *ac = hrl_plain_ac(pl);
    double c[4] = {0, 0, 0, 0}, v = -1.0, f = 0;
    hrl_ingnet_add(hrl_ac_critic(ac), c, &v);
    hrl_ingnet_add(hrl_ac_actor(ac), c, &f);
    hrl_ac_begin(ac, hrl_plain_rng(pl));
    hrl_ac_out_t o;
    hrl_ac_step(ac, c, 0, 0.3, hrl_plain_rng(pl), &o);
    ck_assert_double_eq(o.sigma, 0.3);
    hrl_plain_free(pl);
}
END_TEST

static unsigned char *bytes(const hrl_plain_t *pl, size_t *n)
{
    char *b = NULL;
    FILE *f = open_memstream(&b, n);
    ck_assert_int_eq(hrl_plain_save(pl, f), 0);
    fclose(f);
    return (unsigned char *)b;
}

static void drive(hrl_plain_t *pl, int n, double t0)
{
    hrl_ac_t *ac = hrl_plain_ac(pl);
    for (int k = 0; k < n; k++) {
        double t = t0 + 0.01 * k;
        double x[4] = {1.5 * cos(t), -1.0 + sin(2 * t), -1.5 * sin(t), 2 * cos(2 * t)};
        double r = hrl_plain_reward(pl, 0.3, 0.7, x[0], x, x + 2);
        hrl_ac_out_t o;
        hrl_ac_step(ac, x, r, hrl_plain_sigma_s(pl, 10), hrl_plain_rng(pl), &o);
    }
}

START_TEST(save_load_continues_exactly)
{
    hrl_plain_t *pl = mk(0);
    hrl_ac_begin(hrl_plain_ac(pl), hrl_plain_rng(pl));
    drive(pl, 400, 0);
    size_t n1, n2;
    unsigned char *b1 = bytes(pl, &n1);
    FILE *f = fmemopen(b1, n1, "rb");
    char err[200];
    hrl_plain_t *c = hrl_plain_load(f, err, sizeof err);
    fclose(f);
    ck_assert_msg(c != NULL, "%s", err);
    unsigned char *b2 = bytes(c, &n2);
    ck_assert(n1 == n2 && memcmp(b1, b2, n1) == 0);
    free(b1);
    free(b2);
    drive(pl, 300, 4);
    drive(c, 300, 4);
    hrl_ac_end(hrl_plain_ac(pl), -0.5, -1.0, 1);
    hrl_ac_end(hrl_plain_ac(c), -0.5, -1.0, 1);
    b1 = bytes(pl, &n1);
    b2 = bytes(c, &n2);
    ck_assert(n1 == n2 && memcmp(b1, b2, n1) == 0);
    ck_assert(hrl_ac_units(hrl_plain_ac(c)) > 1);
    b1[20] ^= 1;
    f = fmemopen(b1, n1, "rb");
    ck_assert_ptr_null(hrl_plain_load(f, err, sizeof err));
    fclose(f);
    ck_assert(strlen(err) > 0);
    free(b1);
    free(b2);
    hrl_plain_free(c);
    hrl_plain_free(pl);
}
END_TEST

START_TEST(upper_reward_function)
{
    ck_assert_double_eq_tol(hrl_reward_upper(HRL_EV_SUBGOAL, 0.35, 0.7, 1), 0.375, 1e-15);
    ck_assert_double_eq(hrl_reward_upper(HRL_EV_SUBGOAL, 0.35, 0.7, 0), 0.0);
    ck_assert_double_eq(hrl_reward_track((double[]){0.1}, (double[]){0.1}, 1, 1.0), 0.0);
    ck_assert_double_eq_tol(hrl_reward_reached((double[]){1, 1}, (double[]){0, 0}, 2, 1.0),
                            exp(-2.0), 1e-15);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("learn_plain");
    TCase *tc = tcase_create("plain");
    tcase_add_test(tc, reward_22_edges);
    tcase_add_test(tc, schedule_and_defaults);
    tcase_add_test(tc, save_load_continues_exactly);
    tcase_add_test(tc, upper_reward_function);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
