/* hrl-can-probe's pure parts (drivers/probe_motion.h): the dead-man, hold and jog, measure. The
 * oracles are properties over many made-up inputs (torque bounded and finite, none while the
 * dead-man is not held, the jog's target never past its travel, its limits or its rate), not only
 * a case each. Times are inputs here: nothing is timed. */
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "drivers/probe_motion.h"

#define T_OUT 200000 /* us: the dead-man timeout of these tests */
/* in the property loops: Check's asserts mark every point they pass (slow by the million) */
#define REQUIRE(cond, ...)                                                                         \
    do {                                                                                           \
        if (!(cond)) ck_abort_msg(__VA_ARGS__);                                                    \
    } while (0)

START_TEST(deadman_table)
{
    ck_assert(!hrl_probe_deadman_ok(-1, 0, T_OUT));          /* no key yet */
    ck_assert(!hrl_probe_deadman_ok(-1, 5000000, T_OUT));
    ck_assert(hrl_probe_deadman_ok(1000, 1000, T_OUT));      /* just now */
    ck_assert(hrl_probe_deadman_ok(1000, 1000 + T_OUT - 1, T_OUT));
    ck_assert(!hrl_probe_deadman_ok(1000, 1000 + T_OUT, T_OUT)); /* exactly the timeout: stop */
    ck_assert(!hrl_probe_deadman_ok(1000, 1000 + 10 * T_OUT, T_OUT));
    ck_assert(!hrl_probe_deadman_ok(1000, 999, T_OUT));      /* a clock that went back */
    ck_assert(!hrl_probe_deadman_ok(1000, 1000, 0));         /* no timeout: never */
    ck_assert(!hrl_probe_deadman_ok(1000, 1000, -5));
    ck_assert(hrl_probe_deadman_ok(0, 0, T_OUT));            /* a key at time 0 counts */
}
END_TEST

START_TEST(deadman_property)
{
    /* allowed exactly when a key came and the time since it is in [0, timeout) */
    srand(7);
    for (int i = 0; i < 100000; i++) {
        int64_t last = (rand() % 5) == 0 ? -1 : (int64_t)(rand() % 1000000);
        int64_t now = (int64_t)(rand() % 1500000);
        int64_t to = (int64_t)(rand() % 400000) - 1000;
        bool want = last >= 0 && to > 0 && now >= last && now - last < to;
        REQUIRE(hrl_probe_deadman_ok(last, now, to) == want, "last %lld now %lld timeout %lld",
                      (long long)last, (long long)now, (long long)to);
    }
}
END_TEST

START_TEST(key_classes)
{
    ck_assert_int_eq(hrl_probe_key_class(' '), HRL_PROBE_KEY_DEADMAN);
    const int others[] = {'q', 'x', '\n', '\r', 27, 3, 0, 'A', 255};
    for (size_t i = 0; i < sizeof others / sizeof others[0]; i++)
        ck_assert_int_eq(hrl_probe_key_class(others[i]), HRL_PROBE_KEY_STOP);
}
END_TEST

static hrl_probe_motion_cfg_t cfg(int joint, double travel)
{
    return (hrl_probe_motion_cfg_t){.kp = 20, .kd = 0.5, .tau_max = 3, .rate = 0.2, .travel = travel,
                                    .joint = joint, .lo = {-INFINITY, -1.0}, .hi = {INFINITY, 1.0}};
}

START_TEST(init_refuses_bad_config)
{
    hrl_probe_motion_t m;
    double pos[2] = {0, 0};
    hrl_probe_motion_cfg_t c = cfg(-1, 0);
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), 0);
    c.tau_max = 0;
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), -1);
    c = cfg(-1, 0), c.tau_max = NAN;
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), -1);
    c = cfg(0, 0.1), c.rate = 0;
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), -1);
    c = cfg(2, 0.1);
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), -1);
    c = cfg(-1, 0), c.kp = -1;
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), -1);
    c = cfg(-1, 0);
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, (double[2]){NAN, 0}), -1);
}
END_TEST

START_TEST(hold_pushes_back_clamped)
{
    hrl_probe_motion_t m;
    hrl_probe_motion_cfg_t c = cfg(-1, 0);
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, (double[2]){0.3, -0.2}), 0);
    double tau[2];
    /* taken where the joints are: no torque at the captured posture */
    ck_assert_int_eq(hrl_probe_motion_step(&m, 0, true, (double[2]){0.3, -0.2}, (double[2]){0, 0}, tau), 0);
    ck_assert_double_eq_tol(tau[0], 0, 1e-12);
    ck_assert_double_eq_tol(tau[1], 0, 1e-12);
    /* pushed away a little: PD back */
    hrl_probe_motion_step(&m, 1000, true, (double[2]){0.35, -0.25}, (double[2]){0, 0}, tau);
    ck_assert_double_eq_tol(tau[0], -20 * 0.05, 1e-9);
    ck_assert_double_eq_tol(tau[1], 20 * 0.05, 1e-9);
    /* far: clamped */
    hrl_probe_motion_step(&m, 2000, true, (double[2]){1.3, -0.2}, (double[2]){0, 0}, tau);
    ck_assert_double_eq_tol(tau[0], -3, 1e-12);
    /* released: zero, and taken again where the joints are now */
    hrl_probe_motion_step(&m, 3000, false, (double[2]){1.3, -0.2}, (double[2]){0, 0}, tau);
    ck_assert(tau[0] == 0 && tau[1] == 0);
    hrl_probe_motion_step(&m, 4000, true, (double[2]){1.3, -0.2}, (double[2]){0, 0}, tau);
    ck_assert_double_eq_tol(tau[0], 0, 1e-12);
    ck_assert_int_eq((int)m.takes, 2);
    /* a position that is not finite: no torque */
    hrl_probe_motion_step(&m, 5000, true, (double[2]){NAN, -0.2}, (double[2]){0, 0}, tau);
    ck_assert(tau[0] == 0 && tau[1] == 0);
}
END_TEST

START_TEST(soft_limit_never_pushes_out)
{
    hrl_probe_motion_t m;
    hrl_probe_motion_cfg_t c = cfg(-1, 0);
    /* knee captured beyond its soft limit (1.0): a hold there must not push further out */
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, (double[2]){0, 1.1}), 0);
    double tau[2];
    hrl_probe_motion_step(&m, 0, true, (double[2]){0, 1.1}, (double[2]){0, 0}, tau);
    hrl_probe_motion_step(&m, 1000, true, (double[2]){0, 1.05}, (double[2]){0, 0}, tau);
    ck_assert_msg(tau[1] <= 0, "knee past its upper limit pushed out: %g", tau[1]);
}
END_TEST

/* The jog's oracles over random runs: the dead-man toggling, the joints wandering (a weak PD on a
 * loaded machine), random time steps including stalls. */
static void jog_run(unsigned seed)
{
    srand(seed);
    int joint = rand() % 2;
    double travel = ((rand() % 2) ? 1 : -1) * (0.05 + 1.5 * rand() / (double)RAND_MAX);
    hrl_probe_motion_cfg_t c = cfg(joint, travel);
    double pos[2] = {-0.5 + rand() / (double)RAND_MAX, -0.9 + 1.8 * rand() / (double)RAND_MAX};
    double vel[2] = {0, 0};
    hrl_probe_motion_t m;
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), 0);
    double start = pos[joint];
    double end = fmin(fmax(start + travel, c.lo[joint]), c.hi[joint]);
    ck_assert_double_eq_tol(m.end, end, 1e-12);
    double captured = NAN;
    int64_t now = 0;
    bool was = false;
    double prev_target = NAN;
    int64_t prev_us = 0;
    for (int i = 0; i < 3000; i++) {
        int64_t dt = (rand() % 50 == 0) ? 300000 : 1000 + rand() % 3000;
        now += dt;
        bool allowed = rand() % 200 != 0 ? was || rand() % 20 == 0 : false;
        double tau[2];
        int done = hrl_probe_motion_step(&m, now, allowed, pos, vel, tau);
        for (int j = 0; j < 2; j++) {
            REQUIRE(isfinite(tau[j]) && fabs(tau[j]) <= c.tau_max + 1e-12, "tau %g", tau[j]);
            if (!allowed) REQUIRE(tau[j] == 0, "torque %g while not allowed", tau[j]);
            if (allowed && pos[j] > c.hi[j]) REQUIRE(tau[j] <= 0, "tau[j] <= 0");
            if (allowed && pos[j] < c.lo[j]) REQUIRE(tau[j] >= 0, "tau[j] >= 0");
        }
        if (allowed) {
            double tg = m.target[joint], dir = travel > 0 ? 1 : -1;
            if (!was) captured = pos[joint];
            /* never past the end in the travel's direction (the end is within the limits), unless
             * taken out there already: then held where it was taken, not moved */
            REQUIRE((tg - end) * dir <= fmax(0, (captured - end) * dir) + 1e-9,
                          "target %g past the end %g (taken at %g)", tg, end, captured);
            REQUIRE(tg >= fmin(c.lo[joint], captured) - 1e-9, "tg >= fmin(c.lo[joint], captured) - 1e-9");
            REQUIRE(tg <= fmax(c.hi[joint], captured) + 1e-9, "tg <= fmax(c.hi[joint], captured) + 1e-9");
            if (was && !isnan(prev_target)) {
                /* never faster than the rate (a stall counts as at most 50 ms) and only toward the end */
                double step = (tg - prev_target) * dir;
                double dts = fmin((now - prev_us) * 1e-6, 0.05);
                REQUIRE(step >= -1e-12 && step <= c.rate * dts + 1e-9, "target step %g in %g s", step, dts);
            }
            if (done) REQUIRE((tg - end) * dir >= -1e-12, "(tg - end) * dir >= -1e-12");
            prev_target = tg;
            prev_us = now;
            /* the joint follows part way, with noise: the plant is not the point here */
            for (int j = 0; j < 2; j++)
                pos[j] += 0.3 * (m.target[j] - pos[j]) + 0.002 * (rand() / (double)RAND_MAX - 0.5);
        } else {
            prev_target = NAN;
            pos[joint] += 0.004 * (rand() / (double)RAND_MAX - 0.5); /* limp: drifts */
        }
        was = allowed;
    }
}

START_TEST(jog_properties)
{
    for (unsigned s = 1; s <= 100; s++) jog_run(s);
}
END_TEST

START_TEST(jog_reaches_its_end_and_stops_there)
{
    hrl_probe_motion_t m;
    hrl_probe_motion_cfg_t c = cfg(1, 0.3); /* knee +0.3 rad from 0.5: the limit 1.0 is not reached */
    double pos[2] = {0.1, 0.5}, vel[2] = {0, 0}, tau[2];
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), 0);
    int done = 0;
    int64_t now = 0;
    for (int i = 0; i < 4000 && !done; i++, now += 1000) {
        done = hrl_probe_motion_step(&m, now, true, pos, vel, tau);
        pos[1] = m.target[1]; /* a perfect joint */
    }
    ck_assert(done);
    ck_assert_double_eq_tol(m.target[1], 0.8, 1e-12);
    ck_assert_double_eq_tol(m.target[0], 0.1, 1e-12); /* the other joint held where it was */
    /* at the rate: 0.3 rad at 0.2 rad/s takes 1.5 s of steps */
    ck_assert(now >= 1500000 - 1000 && now <= 1500000 + 2000);
    for (int i = 0; i < 1000; i++, now += 1000) hrl_probe_motion_step(&m, now, true, pos, vel, tau);
    ck_assert_double_eq_tol(m.target[1], 0.8, 1e-12);
    /* toward the limit: it stops at the limit, not at start + travel */
    c = cfg(1, 1.5);
    pos[1] = 0.5;
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), 0);
    ck_assert_double_eq_tol(m.end, 1.0, 1e-12);
}
END_TEST

START_TEST(pause_keeps_the_targets)
{
    hrl_probe_motion_t m;
    hrl_probe_motion_cfg_t c = cfg(1, 0.5);
    double pos[2] = {0.2, 0.1}, vel[2] = {0, 0}, tau[2];
    ck_assert_int_eq(hrl_probe_motion_init(&m, &c, pos), 0);
    for (int64_t t = 0; t <= 100000; t += 10000) hrl_probe_motion_step(&m, t, true, pos, vel, tau);
    /* 0.1 s at 0.2 rad/s: 0.02 */
    ck_assert_double_eq_tol(m.target[1], 0.12, 1e-12);
    /* answers late for 1 s: no torque, the ramp stopped */
    for (int64_t t = 110000; t <= 1100000; t += 10000) {
        hrl_probe_motion_pause(&m, t, tau);
        ck_assert(tau[0] == 0 && tau[1] == 0);
    }
    ck_assert_double_eq_tol(m.target[1], 0.12, 1e-12);
    /* the joints sagged meanwhile: the targets are where they were (no re-capture), the ramp goes on */
    pos[0] = 0.15, pos[1] = 0.05;
    hrl_probe_motion_step(&m, 1110000, true, pos, vel, tau);
    ck_assert_double_eq_tol(m.target[0], 0.2, 1e-12);
    ck_assert_double_eq_tol(m.target[1], 0.12 + 0.2 * 0.01, 1e-12);
    ck_assert(tau[0] > 0 && tau[1] > 0);
    ck_assert_int_eq((int)m.takes, 1);
}
END_TEST

START_TEST(conversions_match_the_driver)
{
    /* joint = sign * (motor / gear - offset); a motor torque t gives sign * gear * t at the joint */
    ck_assert_double_eq_tol(hrl_probe_joint_from_motor(2.0, -1, 4, 0.1), -(0.5 - 0.1), 1e-12);
    for (int s = -1; s <= 1; s += 2)
        for (double g = 0.5; g < 20; g *= 3) {
            double t = hrl_probe_motor_torque(1.7, s, g);
            ck_assert_double_eq_tol(s * g * t, 1.7, 1e-12);
        }
}
END_TEST

START_TEST(measure_recovers_sign_gear_offset)
{
    /* the virtual robot's model: motor = gear * (sign * joint + offset) */
    srand(3);
    for (int i = 0; i < 10000; i++) {
        double sign = rand() % 2 ? 1 : -1;
        double gear = 0.5 + 20.0 * rand() / (double)RAND_MAX;
        double offset = -1.0 + 2.0 * rand() / (double)RAND_MAX;
        double from = -1.0 + 2.0 * rand() / (double)RAND_MAX;
        double turn = (rand() % 2 ? 1 : -1) * (0.1 + rand() / (double)RAND_MAX);
        double m0 = gear * (sign * from + offset), m1 = gear * (sign * (from + turn) + offset);
        hrl_probe_measure_t r;
        ck_assert_int_eq(hrl_probe_measure(m0, m1, turn, from, 0.01, &r), 0);
        ck_assert_msg(r.sign == sign, "sign %g, want %g", r.sign, sign);
        ck_assert_double_eq_tol(r.gear, gear, 1e-9 * gear);
        ck_assert_double_eq_tol(r.offset, offset, 1e-9);
        ck_assert_int_eq(hrl_probe_measure(m0, m1, turn, NAN, 0.01, &r), 0);
        ck_assert(isnan(r.offset));
    }
    hrl_probe_measure_t r;
    ck_assert_int_eq(hrl_probe_measure(0.0, 1.0, 0.0, NAN, 0.01, &r), -1);   /* no turn given */
    ck_assert_int_eq(hrl_probe_measure(0.0, 1.0, NAN, NAN, 0.01, &r), -1);
    ck_assert_int_eq(hrl_probe_measure(1.0, 1.005, 0.5, NAN, 0.01, &r), -1); /* nothing moved */
    ck_assert_int_eq(hrl_probe_measure(NAN, 1.0, 0.5, NAN, 0.01, &r), -1);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_probe");
    TCase *tc = tcase_create("probe");
    tcase_add_test(tc, deadman_table);
    tcase_add_test(tc, deadman_property);
    tcase_add_test(tc, key_classes);
    tcase_add_test(tc, init_refuses_bad_config);
    tcase_add_test(tc, hold_pushes_back_clamped);
    tcase_add_test(tc, soft_limit_never_pushes_out);
    tcase_add_test(tc, jog_properties);
    tcase_add_test(tc, jog_reaches_its_end_and_stops_there);
    tcase_add_test(tc, pause_keeps_the_targets);
    tcase_add_test(tc, conversions_match_the_driver);
    tcase_add_test(tc, measure_recovers_sign_gear_offset);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
