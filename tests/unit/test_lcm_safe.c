/* common/lcm_safe.c and common/ratelimit.c.
 * - The length checks in front of trial_t and operator_t decoding: real encodings pass, a claimed
 *   length beyond the message, a negative one, a cut message and a string without its NUL are
 *   refused before the generated decoder can allocate for them.
 * - The rate limiter, under a clock of the test's: whatever the events' times, no span of one
 *   interval holds more than 2 (burst + 1) lines, and every event is printed, reported in a
 *   summary, or still pending (none lost).
 * - The checked subscriptions of every type over LCM's in-process memq:// provider: each valid
 *   message reaches its handler as sent, every garbage one (random bytes, cut encodings, another
 *   type's, oversized lengths) is refused and counted, never handed on, and a flood of them gives
 *   a bounded number of log lines (the generated _subscribe prints one per message). */
#include <check.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/lcm_safe.h"
#include "common/ratelimit.h"
#include "common/rng.h"

static int enc_trial(uint8_t *buf, int cap, int n)
{
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    int32_t cells[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    t.trial = 3;
    t.n_cells = n;
    t.cells = cells;
    return hrl_trial_t_encode(buf, 0, cap, &t);
}

START_TEST(trial_lengths)
{
    uint8_t b[512];
    for (int n = 0; n <= 8; n++) {
        int len = enc_trial(b, sizeof b, n);
        ck_assert_int_gt(len, 0);
        ck_assert_int_eq(hrl_trial_lengths_ok(b, len), 1);
        ck_assert_int_eq(hrl_trial_lengths_ok(b, len - 1), 0); /* cut by one byte */
    }
    int len = enc_trial(b, sizeof b, 2);
    /* n_cells is the 4 bytes before the cells: claim 2^30 of them */
    int at = len - 2 * 4 - 4;
    b[at] = 0x40, b[at + 1] = b[at + 2] = b[at + 3] = 0;
    ck_assert_int_eq(hrl_trial_lengths_ok(b, len), 0);
    b[at] = 0xff; /* negative */
    ck_assert_int_eq(hrl_trial_lengths_ok(b, len), 0);
    ck_assert_int_eq(hrl_trial_lengths_ok(b, 10), 0);
}
END_TEST

START_TEST(operator_lengths)
{
    hrl_operator_t o;
    memset(&o, 0, sizeof o);
    o.command = HRL_OPERATOR_T_CMD_ESTOP;
    o.origin = "host:42";
    uint8_t b[256];
    int len = hrl_operator_t_encode(b, 0, sizeof b, &o);
    ck_assert_int_gt(len, 0);
    ck_assert_int_eq(hrl_operator_lengths_ok(b, len), 1);
    ck_assert_int_eq(hrl_operator_lengths_ok(b, len - 1), 0);
    uint8_t c[256];
    memcpy(c, b, len);
    c[len - 1] = 'x'; /* no NUL at the end of the string */
    ck_assert_int_eq(hrl_operator_lengths_ok(c, len), 0);
    memcpy(c, b, len);
    c[len - 8 - 4] = 0x7f; /* the string claims 2 GB */
    ck_assert_int_eq(hrl_operator_lengths_ok(c, len), 0);
    /* a NUL inside the string (found by fuzz_lcm): it would decode to a shorter origin than was
     * sent, so the message is not what its bytes say */
    memcpy(c, b, len);
    c[len - 1 - 3] = 0; /* "host:42" -> "host\042" */
    ck_assert_int_eq(hrl_operator_lengths_ok(c, len), 0);
}
END_TEST

/* ---- the rate limiter ---- */

static void limiter_oracle(int burst, int64_t interval, const int64_t *t, int n)
{
    hrl_ratelimit_t r;
    hrl_ratelimit_init(&r, burst, interval);
    static int64_t line_t[200000];
    int lines = 0;
    int64_t printed = 0, reported = 0;
    for (int i = 0; i < n; i++) {
        int64_t k = -1;
        int ok = hrl_ratelimit_allow(&r, t[i], &k);
        ck_assert(ok == 0 || ok == 1);
        ck_assert_int_ge(k, 0);
        if (!ok) ck_assert_int_eq(k, 0);
        if (k > 0) line_t[lines++] = t[i], reported += k; /* the summary line */
        if (ok) line_t[lines++] = t[i], printed++;
    }
    /* nothing lost */
    ck_assert_int_eq(printed + reported + hrl_ratelimit_take(&r), n);
    ck_assert_int_eq(hrl_ratelimit_take(&r), 0);
    /* no span of one interval (starting at any line) holds more than 2 (burst + 1) lines */
    for (int i = 0, j = 0; i < lines; i++) {
        while (j < lines && line_t[j] - line_t[i] < interval) j++;
        ck_assert_int_le(j - i, 2 * (burst + 1));
    }
}

START_TEST(ratelimit_bounds_any_flood)
{
    static int64_t t[100000];
    hrl_rng_t g;
    hrl_rng_seed(&g, 7);
    const int bursts[] = {1, 3, 5};
    for (int b = 0; b < 3; b++) {
        /* all at one instant: burst lines, the rest pending */
        for (int i = 0; i < 10000; i++) t[i] = 42;
        limiter_oracle(bursts[b], 1000, t, 10000);
        /* a steady flood, random gaps, bursts and silences, and a clock that steps back */
        for (int kind = 0; kind < 4; kind++) {
            int64_t now = 0;
            for (int i = 0; i < 100000; i++) {
                uint64_t u = hrl_rng_u64(&g);
                switch (kind) {
                case 0: now += 1; break;
                case 1: now += (int64_t)(u % 50); break;
                case 2: now += u % 100 == 0 ? (int64_t)(u % 5000) : 0; break;
                default: now += (int64_t)(u % 300) - 100; break;
                }
                t[i] = now;
            }
            if (kind == 3) continue; /* the span check assumes times in order */
            limiter_oracle(bursts[b], 1000, t, 100000);
        }
    }
    /* a clock that steps back never prints more than burst + 1 lines in all before it passes the
     * window again, and loses nothing */
    hrl_ratelimit_t r;
    hrl_ratelimit_init(&r, 2, 1000);
    int64_t k, lines = 0, seen = 0;
    for (int i = 0; i < 5000; i++) {
        int ok = hrl_ratelimit_allow(&r, 10000 - i, &k);
        lines += ok + (k > 0);
        seen += ok + k;
    }
    ck_assert_int_le(lines, 3);
    ck_assert_int_eq(seen + hrl_ratelimit_take(&r), 5000);
}
END_TEST

START_TEST(ratelimit_reports_after_a_window)
{
    hrl_ratelimit_t r;
    hrl_ratelimit_init(&r, 2, 100);
    int64_t k;
    ck_assert_int_eq(hrl_ratelimit_allow(&r, 0, &k), 1);
    ck_assert_int_eq(k, 0);
    ck_assert_int_eq(hrl_ratelimit_allow(&r, 10, &k), 1);
    for (int i = 0; i < 7; i++) ck_assert_int_eq(hrl_ratelimit_allow(&r, 20 + i, &k), 0);
    ck_assert_int_eq(hrl_ratelimit_allow(&r, 99, &k), 0);
    ck_assert_int_eq(hrl_ratelimit_allow(&r, 100, &k), 1); /* a new window: the 8 reported */
    ck_assert_int_eq(k, 8);
    ck_assert_int_eq(hrl_ratelimit_allow(&r, 101, &k), 1);
    ck_assert_int_eq(k, 0);
    ck_assert_int_eq(hrl_ratelimit_allow(&r, 102, &k), 0);
    ck_assert_int_eq(hrl_ratelimit_take(&r), 1);
}
END_TEST

/* ---- the subscriptions, over memq:// ---- */

static int64_t fake_now;
static int64_t fake_clock(void) { return fake_now; }

typedef struct {
    int calls[HRL_LCM_SAFE_NTYPES];
    uint8_t last[HRL_LCM_SAFE_NTYPES][1024]; /* the last handed message, encoded again */
    int last_len[HRL_LCM_SAFE_NTYPES];
} seen_t;
static seen_t seen;

#define HANDLER(T, idx)                                                                            \
    static void on_##T(const lcm_recv_buf_t *rb, const char *ch, const T *m, void *u)             \
    {                                                                                              \
        (void)rb, (void)ch;                                                                        \
        ck_assert_ptr_eq(u, &seen);                                                                \
        seen.calls[idx]++;                                                                         \
        seen.last_len[idx] = T##_encode(seen.last[idx], 0, sizeof seen.last[idx], m);             \
    }
HANDLER(hrl_actor_output_t, 0)
HANDLER(hrl_can_status_t, 1)
HANDLER(hrl_joint_command_t, 2)
HANDLER(hrl_learner_status_t, 3)
HANDLER(hrl_lower_event_t, 4)
HANDLER(hrl_operator_t, 5)
HANDLER(hrl_robot_state_t, 6)
HANDLER(hrl_servo_status_t, 7)
HANDLER(hrl_sim_status_t, 8)
HANDLER(hrl_subgoal_t, 9)
HANDLER(hrl_trial_t, 10)

static const char *const chans[HRL_LCM_SAFE_NTYPES] = {"A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K"};

/* a valid message of each type, with a few non-zero fields, encoded */
static int encode_valid(int t, uint8_t *b, int cap, hrl_rng_t *g)
{
    static int32_t cells[5] = {3, 1, 4, 1, 5};
    int64_t v = (int64_t)(hrl_rng_u64(g) % 100000);
    switch (t) {
    case 0: { hrl_actor_output_t m = {0}; m.tick = v; m.u[1] = 0.5; return hrl_actor_output_t_encode(b, 0, cap, &m); }
    case 1: { hrl_can_status_t m = {0}; m.frames_tx = v; return hrl_can_status_t_encode(b, 0, cap, &m); }
    case 2: { hrl_joint_command_t m = {0}; m.tick = v; m.tau[0] = 1.25; return hrl_joint_command_t_encode(b, 0, cap, &m); }
    case 3: { hrl_learner_status_t m = {0}; m.steps = v; return hrl_learner_status_t_encode(b, 0, cap, &m); }
    case 4: { hrl_lower_event_t m = {0}; m.tick = v; return hrl_lower_event_t_encode(b, 0, cap, &m); }
    case 5: { hrl_operator_t m = {0}; m.seq = (int32_t)v; m.command = 3; m.origin = (char *)"host:1"; return hrl_operator_t_encode(b, 0, cap, &m); }
    case 6: { hrl_robot_state_t m = {0}; m.tick = v; m.theta[0] = 1.5; return hrl_robot_state_t_encode(b, 0, cap, &m); }
    case 7: { hrl_servo_status_t m = {0}; m.periods = v; return hrl_servo_status_t_encode(b, 0, cap, &m); }
    case 8: { hrl_sim_status_t m = {0}; m.steps = v; return hrl_sim_status_t_encode(b, 0, cap, &m); }
    case 9: { hrl_subgoal_t m = {0}; m.tick = v; return hrl_subgoal_t_encode(b, 0, cap, &m); }
    default: { hrl_trial_t m = {0}; m.trial = (int32_t)v; m.n_cells = (int32_t)(v % 6); m.cells = cells; return hrl_trial_t_encode(b, 0, cap, &m); }
    }
}

static void pump(lcm_t *lcm)
{
    while (lcm_handle_timeout(lcm, 0) > 0) {}
}

START_TEST(subscriptions_of_every_type)
{
    lcm_t *lcm = lcm_create("memq://");
    ck_assert_ptr_nonnull(lcm);
    memset(&seen, 0, sizeof seen);
    char *logbuf = NULL;
    size_t logn = 0;
    FILE *log = open_memstream(&logbuf, &logn);
    hrl_lcm_safe_log_to(log, "test");
    hrl_lcm_safe_clock(fake_clock);
    hrl_lcm_safe_limit(5, 60 * 1000000LL);
    fake_now = 1000;
    lcm_subscription_t *subs[HRL_LCM_SAFE_NTYPES] = {
        hrl_subscribe_actor_output(lcm, chans[0], on_hrl_actor_output_t, &seen),
        hrl_subscribe_can_status(lcm, chans[1], on_hrl_can_status_t, &seen),
        hrl_subscribe_joint_command(lcm, chans[2], on_hrl_joint_command_t, &seen),
        hrl_subscribe_learner_status(lcm, chans[3], on_hrl_learner_status_t, &seen),
        hrl_subscribe_lower_event(lcm, chans[4], on_hrl_lower_event_t, &seen),
        hrl_subscribe_operator(lcm, chans[5], on_hrl_operator_t, &seen),
        hrl_subscribe_robot_state(lcm, chans[6], on_hrl_robot_state_t, &seen),
        hrl_subscribe_servo_status(lcm, chans[7], on_hrl_servo_status_t, &seen),
        hrl_subscribe_sim_status(lcm, chans[8], on_hrl_sim_status_t, &seen),
        hrl_subscribe_subgoal(lcm, chans[9], on_hrl_subgoal_t, &seen),
        hrl_subscribe_trial(lcm, chans[10], on_hrl_trial_t, &seen),
    };
    for (int t = 0; t < HRL_LCM_SAFE_NTYPES; t++) {
        ck_assert_ptr_nonnull(subs[t]);
        ck_assert_ptr_nonnull(hrl_lcm_safe_type_name(t));
    }
    hrl_rng_t g;
    hrl_rng_seed(&g, 11);
    uint8_t b[1024], v[1024];
    int64_t bad = 0;
    for (int round = 0; round < 400; round++) {
        for (int t = 0; t < HRL_LCM_SAFE_NTYPES; t++) {
            /* a valid one: handed on as sent */
            int n = encode_valid(t, b, sizeof b, &g);
            ck_assert_int_gt(n, 0);
            int before = seen.calls[t];
            lcm_publish(lcm, chans[t], b, n);
            pump(lcm);
            ck_assert_int_eq(seen.calls[t], before + 1);
            ck_assert_int_eq(seen.last_len[t], n);
            ck_assert(memcmp(seen.last[t], b, n) == 0);
            /* garbage: never handed on */
            memcpy(v, b, n);
            int kind = (int)(hrl_rng_u64(&g) % 4), m;
            switch (kind) {
            case 0: /* cut short */
                m = (int)(hrl_rng_u64(&g) % (uint64_t)n);
                break;
            case 1: /* random bytes, no fingerprint of ours (8 random bytes never are one) */
                m = (int)(hrl_rng_u64(&g) % sizeof v);
                for (int i = 0; i < m; i++) v[i] = (uint8_t)hrl_rng_u64(&g);
                if (m >= 8) v[0] ^= 0xA5, v[7] ^= 0x5A;
                break;
            case 2: /* another type's valid message */
                m = encode_valid((t + 1 + (int)(hrl_rng_u64(&g) % 10)) % HRL_LCM_SAFE_NTYPES, v, sizeof v, &g);
                break;
            default: /* a variable-length field claiming far more than is there, or the NUL gone */
                m = n;
                if (t == 10) v[8 + 94] = 0x7f; /* n_cells' high byte */
                else if (t == 5) v[n - 1] = 'x';
                else m = n - 1;
                break;
            }
            before = seen.calls[t];
            int64_t rej = hrl_lcm_safe_rejected();
            lcm_publish(lcm, chans[t], v, m);
            pump(lcm);
            ck_assert_int_eq(seen.calls[t], before);
            ck_assert_int_eq(hrl_lcm_safe_rejected(), rej + 1);
            bad++;
        }
    }
    ck_assert_int_eq(hrl_lcm_safe_rejected(), bad);
    int64_t per = 0;
    for (int t = 0; t < HRL_LCM_SAFE_NTYPES; t++) per += hrl_lcm_safe_rejected_of(hrl_lcm_safe_type_name(t));
    ck_assert_int_eq(per, bad);
    ck_assert_int_eq(hrl_lcm_safe_rejected_of("nope"), -1);
    /* 4400 bad messages within one minute of the clock: 5 lines */
    fflush(log);
    int lines = 0;
    for (size_t i = 0; i < logn; i++) lines += logbuf[i] == '\n';
    ck_assert_int_eq(lines, 5);
    ck_assert_ptr_nonnull(strstr(logbuf, "not a valid hrl_"));
    /* a minute later: the summary of what was not shown, then the next line */
    fake_now += 60 * 1000000LL;
    lcm_publish(lcm, chans[6], b, 3);
    pump(lcm);
    fflush(log);
    char want[128];
    snprintf(want, sizeof want, "test: LCM: %lld more undecodable messages not shown", (long long)(bad - 5));
    ck_assert_ptr_nonnull(strstr(logbuf, want));
    lines = 0;
    for (size_t i = 0; i < logn; i++) lines += logbuf[i] == '\n';
    ck_assert_int_eq(lines, 7);
    for (int t = 0; t < HRL_LCM_SAFE_NTYPES; t++) lcm_unsubscribe(lcm, subs[t]);
    lcm_destroy(lcm);
    hrl_lcm_safe_log_to(stderr, NULL);
    hrl_lcm_safe_clock(NULL);
    fclose(log);
    free(logbuf);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("lcm_safe");
    TCase *t = tcase_create("lengths");
    tcase_add_test(t, trial_lengths);
    tcase_add_test(t, operator_lengths);
    suite_add_tcase(s, t);
    TCase *rl = tcase_create("ratelimit");
    tcase_set_timeout(rl, 60);
    tcase_add_test(rl, ratelimit_bounds_any_flood);
    tcase_add_test(rl, ratelimit_reports_after_a_window);
    suite_add_tcase(s, rl);
    TCase *u = tcase_create("subscriptions");
    tcase_set_timeout(u, 60);
    tcase_add_test(u, subscriptions_of_every_type);
    suite_add_tcase(s, u);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
