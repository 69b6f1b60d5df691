/* Unit tests of common/rt: histogram percentiles against hand-counted samples, the timer's
 * bookkeeping (periods, skipped deadlines, overruns) from sleeps with known lower bounds, and the
 * option checks. No assertion depends on how fast the machine is. */
#include <check.h>
#include <stdlib.h>
#include <time.h>

#include "common/rt.h"

static void sleep_us(long us)
{
    struct timespec t = {.tv_sec = us / 1000000, .tv_nsec = (us % 1000000) * 1000};
    while (nanosleep(&t, &t) != 0) {
    }
}

START_TEST(hist_empty)
{
    hrl_lat_hist_t h;
    hrl_lat_reset(&h);
    ck_assert_int_eq(h.count, 0);
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.5), 0);
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.99), 0);
    ck_assert(hrl_lat_mean(&h) == 0.0);
}
END_TEST

START_TEST(hist_fine_exact)
{
    hrl_lat_hist_t h;
    hrl_lat_reset(&h);
    for (int v = 100; v >= 1; v--) hrl_lat_add(&h, v); /* order must not matter */
    ck_assert_int_eq(h.count, 100);
    ck_assert_int_eq(h.min_us, 1);
    ck_assert_int_eq(h.max_us, 100);
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.5), 50);
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.99), 99);
    ck_assert_int_eq(hrl_lat_percentile(&h, 1.0), 100);
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.0), 1);
    ck_assert_double_eq_tol(hrl_lat_mean(&h), 50.5, 1e-12);
}
END_TEST

START_TEST(hist_coarse_and_overflow)
{
    hrl_lat_hist_t h;
    hrl_lat_reset(&h);
    for (int i = 0; i < 98; i++) hrl_lat_add(&h, 10);
    hrl_lat_add(&h, 3000);   /* coarse bin [2944+..]: reported at its upper edge, clamped to max */
    hrl_lat_add(&h, 200000); /* overflow */
    ck_assert_int_eq(h.overflow, 1);
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.5), 10);
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.98), 10);
    /* 99th sample: 3000 lies in the bin [2048 + 14*64, 2048 + 15*64) = [2944, 3008) */
    ck_assert_int_eq(hrl_lat_percentile(&h, 0.99), 3007);
    ck_assert_int_eq(hrl_lat_percentile(&h, 1.0), 200000);

    hrl_lat_hist_t g;
    hrl_lat_reset(&g);
    hrl_lat_add(&g, 3000);
    ck_assert_int_eq(hrl_lat_percentile(&g, 0.5), 3000); /* the bin edge never exceeds the max */
}
END_TEST

START_TEST(hist_negative_is_zero)
{
    hrl_lat_hist_t h;
    hrl_lat_reset(&h);
    hrl_lat_add(&h, -5);
    ck_assert_int_eq(h.fine[0], 1);
    ck_assert_int_eq(h.min_us, 0);
    ck_assert_int_eq(h.max_us, 0);
}
END_TEST

START_TEST(hist_merge_and_order)
{
    hrl_lat_hist_t a, b, all;
    hrl_lat_reset(&a);
    hrl_lat_reset(&b);
    hrl_lat_reset(&all);
    srand(7);
    for (int i = 0; i < 5000; i++) {
        int64_t v = rand() % 6000;
        if (i % 97 == 0) v = 80000 + rand() % 1000;
        hrl_lat_add(i % 2 ? &a : &b, v);
        hrl_lat_add(&all, v);
    }
    hrl_lat_merge(&a, &b);
    ck_assert_int_eq(a.count, all.count);
    ck_assert_int_eq(a.max_us, all.max_us);
    ck_assert_int_eq(a.min_us, all.min_us);
    for (double q = 0; q <= 1.0; q += 0.01)
        ck_assert_int_eq(hrl_lat_percentile(&a, q), hrl_lat_percentile(&all, q));
    int64_t p50 = hrl_lat_percentile(&a, 0.5), p99 = hrl_lat_percentile(&a, 0.99);
    ck_assert_int_le(p50, p99);
    ck_assert_int_le(p99, a.max_us);
}
END_TEST

START_TEST(timer_counts_periods)
{
    hrl_rt_timer_t t;
    hrl_rt_timer_start(&t, 1000000);
    struct timespec prev = t.next;
    for (int i = 0; i < 20; i++) {
        int64_t lat = hrl_rt_timer_wait(&t);
        ck_assert_int_ge(lat, 0);
        int64_t step = ((int64_t)t.next.tv_sec - prev.tv_sec) * 1000000000LL +
                       (t.next.tv_nsec - prev.tv_nsec);
        /* the schedule advances by whole periods: one, or more when deadlines were missed */
        ck_assert_int_eq(step % 1000000, 0);
        ck_assert_int_ge(step, 1000000);
        prev = t.next;
    }
    ck_assert_int_eq(t.periods, 20);
}
END_TEST

START_TEST(timer_skips_missed_deadlines)
{
    hrl_rt_timer_t t;
    hrl_rt_timer_start(&t, 1000000);
    sleep_us(5500); /* at least 5.5 ms: the deadlines at 1..5 ms are all in the past */
    int64_t lat = hrl_rt_timer_wait(&t);
    ck_assert_int_ge(lat, 4500000);
    ck_assert_int_ge(t.missed, 4); /* deadlines 2..5 ms skipped rather than run back to back */
    ck_assert_int_eq(t.periods, 1);
}
END_TEST

START_TEST(timer_counts_overrun)
{
    hrl_rt_timer_t t;
    hrl_rt_timer_start(&t, 1000000);
    hrl_rt_timer_wait(&t);
    sleep_us(2500); /* work longer than the period: it ends after the next deadline */
    ck_assert_int_eq(hrl_rt_timer_done(&t), 1);
    ck_assert_int_eq(t.overruns, 1);
    ck_assert_int_le(t.overruns, t.periods);
}
END_TEST

START_TEST(setup_rejects_bad_options)
{
    hrl_rt_opts_t o;
    char w[256];
    hrl_rt_opts_default(&o);
    o.priority = 90;
    ck_assert_int_eq(hrl_rt_setup(&o, w, sizeof w), -1);
    ck_assert(w[0] != 0);
    hrl_rt_opts_default(&o);
    o.cpu = 1023;
    ck_assert_int_eq(hrl_rt_setup(&o, w, sizeof w), -1);
}
END_TEST

START_TEST(setup_without_realtime)
{
    hrl_rt_opts_t o;
    char w[256];
    hrl_rt_opts_default(&o);
    o.prefault_kb = 64;
    ck_assert_int_eq(hrl_rt_setup(&o, w, sizeof w), 0);
    ck_assert_str_eq(w, "");
    o.cpu = 0; /* every machine has CPU 0; pinning may still be refused in a container */
    int got = hrl_rt_setup(&o, w, sizeof w);
    ck_assert(got == HRL_RT_GOT_CPU || (got == 0 && w[0] != 0));
}
END_TEST

START_TEST(opts_from_config)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    hrl_rt_opts_t o;
    ck_assert_int_eq(hrl_rt_opts_from_config(&o, cfg), 0);
    ck_assert(!o.realtime);
    ck_assert_int_eq(o.priority, 80);
    ck_assert_int_eq(o.cpu, -1);
    hrl_cfg_free(cfg);

    cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "rt.priority=90"), 0);
    ck_assert_int_eq(hrl_rt_opts_from_config(&o, cfg), -1);
    ck_assert_ptr_nonnull(hrl_cfg_error(cfg));
    hrl_cfg_free(cfg);

    cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "rt.priority=42"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "rt.realtime=true"), 0);
    ck_assert_int_eq(hrl_rt_opts_from_config(&o, cfg), 0);
    ck_assert_int_eq(o.priority, 42);
    ck_assert(o.realtime);
    hrl_cfg_free(cfg);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("rt");
    TCase *h = tcase_create("histogram");
    tcase_add_test(h, hist_empty);
    tcase_add_test(h, hist_fine_exact);
    tcase_add_test(h, hist_coarse_and_overflow);
    tcase_add_test(h, hist_negative_is_zero);
    tcase_add_test(h, hist_merge_and_order);
    suite_add_tcase(s, h);
    TCase *t = tcase_create("timer");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, timer_counts_periods);
    tcase_add_test(t, timer_skips_missed_deadlines);
    tcase_add_test(t, timer_counts_overrun);
    suite_add_tcase(s, t);
    TCase *o = tcase_create("setup");
    tcase_add_test(o, setup_rejects_bad_options);
    tcase_add_test(o, setup_without_realtime);
    tcase_add_test(o, opts_from_config);
    suite_add_tcase(s, o);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
