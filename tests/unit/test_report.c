/* hrl-report's parsing library: message types by fingerprint, CSV rows against their headers, the
 * run accumulator (trial results, the kept trace, late packets), blocks, stick figures, and the log
 * reader/comparer on small logs each test writes itself with lcm_eventlog_write_event. */
#include <check.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hrl_actor_output_t.h"
#include "hrl_can_status_t.h"
#include "hrl_version_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"
#include "tools/report_anim.h"
#include "tools/report_info.h"
#include "tools/report_log.h"
#include "tools/report_msg.h"
#include "tools/report_out.h"
#include "tools/report_run.h"
#include "tools/report_synth.h"

static uint8_t buf[8192];

static int enc_state(int32_t trial, int64_t tick, double th0)
{
    hrl_robot_state_t m;
    memset(&m, 0, sizeof m);
    m.utime = 1000 * tick;
    m.tick = tick;
    m.trial = trial;
    m.theta[0] = th0;
    m.theta[1] = -0.5;
    m.theta[2] = 0.25;
    return hrl_robot_state_t_encode(buf, 0, sizeof buf, &m);
}

static int enc_trial(int32_t trial, int8_t phase, int8_t result, int64_t tick, int n_subgoals)
{
    int32_t cells[3] = {5, 7, 11};
    hrl_trial_t m;
    memset(&m, 0, sizeof m);
    m.trial = trial;
    m.tick = tick;
    m.phase = phase;
    m.result = result;
    m.perf_index = 0.1 * trial;
    m.n_subgoals = n_subgoals;
    m.n_cells = phase == HRL_TRIAL_T_PHASE_END ? 3 : 0;
    m.cells = cells;
    return hrl_trial_t_encode(buf, 0, sizeof buf, &m);
}

static int enc_subgoal(int32_t trial, int32_t step, int64_t tick)
{
    hrl_subgoal_t m = {0, tick, trial, step, 10 + step, 1, {0.5, -1.0, 0.5}, 0};
    return hrl_subgoal_t_encode(buf, 0, sizeof buf, &m);
}

static int count_fields(const char *s)
{
    int n = 1, quoted = 0;
    for (; *s; s++) {
        if (*s == '"') quoted = !quoted;
        else if (*s == ',' && !quoted) n++;
    }
    return n;
}

START_TEST(test_type_by_fingerprint)
{
    int n = enc_state(1, 0, 0.3);
    ck_assert_int_gt(n, 8);
    ck_assert_int_eq(hrl_msg_type_of(buf, n), HRL_MSG_ROBOT_STATE);
    ck_assert_str_eq(hrl_msg_type_name(HRL_MSG_ROBOT_STATE), "robot_state_t");
    ck_assert_int_eq(hrl_msg_type_of_channel("TRIAL"), HRL_MSG_TRIAL);
    ck_assert_int_eq(hrl_msg_type_of_channel("NOPE"), HRL_MSG_UNKNOWN);
    n = enc_trial(1, HRL_TRIAL_T_PHASE_END, 1, 10, 2);
    ck_assert_int_eq(hrl_msg_type_of(buf, n), HRL_MSG_TRIAL);
    buf[3] ^= 0x40; /* a corrupted fingerprint is no hrl type */
    ck_assert_int_eq(hrl_msg_type_of(buf, n), HRL_MSG_UNKNOWN);
    ck_assert_int_eq(hrl_msg_type_of(buf, 7), HRL_MSG_UNKNOWN);
}
END_TEST

/* Every message type of a synthetic log gives a row with exactly as many fields as its header. */
typedef struct {
    int seen[HRL_MSG_COUNT];
    int mismatches;
    char row[65536];
} fields_ctx_t;

static int check_fields(void *user, const char *channel, const void *data, int len, int64_t ts)
{
    (void)ts;
    fields_ctx_t *c = user;
    hrl_msg_type_t t = hrl_msg_type_of(data, len);
    ck_assert_int_ne(t, HRL_MSG_UNKNOWN);
    ck_assert_str_eq(channel, hrl_msg_channel(t));
    int n = hrl_msg_csv_row(t, data, len, c->row, sizeof c->row);
    ck_assert_int_gt(n, 0);
    if (count_fields(c->row) != count_fields(hrl_msg_csv_header(t))) c->mismatches++;
    c->seen[t]++;
    return 0;
}

START_TEST(test_csv_rows_match_headers)
{
    char path[] = "/tmp/test_report_XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    close(fd);
    hrl_robot_t robot;
    hrl_robot_supine(&robot);
    hrl_synth_opts_t o;
    hrl_synth_defaults(&o);
    o.trials = 2;
    o.trial_s = 0.3;
    ck_assert_int_gt(hrl_synth_write(path, &o, &robot), 0);
    fields_ctx_t *c = calloc(1, sizeof *c);
    ck_assert_int_gt(hrl_log_each(path, check_fields, c), 0);
    ck_assert_int_eq(c->mismatches, 0);
    for (int t = 0; t < HRL_MSG_COUNT; t++) ck_assert_msg(c->seen[t] > 0, "no %s", hrl_msg_type_name(t));
    free(c);
    unlink(path);
}
END_TEST

START_TEST(test_csv_row_values)
{
    char row[1024];
    int n = enc_state(3, 42, 0.125);
    ck_assert_int_gt(hrl_msg_csv_row(HRL_MSG_ROBOT_STATE, buf, n, row, sizeof row), 0);
    ck_assert_str_eq(row, "42000,42,3,0.125,-0.5,0.25,0,0,0,0,0,0,0,0");
    n = enc_trial(2, HRL_TRIAL_T_PHASE_END, 1, 900, 3);
    ck_assert_int_gt(hrl_msg_csv_row(HRL_MSG_TRIAL, buf, n, row, sizeof row), 0);
    ck_assert_ptr_nonnull(strstr(row, ",3,3,5;7;11"));
    /* origin is free text: quoted, and a quote inside is doubled */
    char origin[] = "host \"a\",b:12";
    hrl_operator_t op = {7, 2, HRL_OPERATOR_T_CMD_ESTOP, origin};
    n = hrl_operator_t_encode(buf, 0, sizeof buf, &op);
    ck_assert_int_gt(hrl_msg_csv_row(HRL_MSG_OPERATOR, buf, n, row, sizeof row), 0);
    ck_assert_str_eq(row, "7,2,3,\"host \"\"a\"\",b:12\"");
    ck_assert_int_eq(count_fields(row), 4);
    /* a truncated payload does not decode; a small buffer is said so, not overrun */
    ck_assert_int_eq(hrl_msg_csv_row(HRL_MSG_OPERATOR, buf, n - 3, row, sizeof row), -1);
    ck_assert_int_eq(hrl_msg_csv_row(HRL_MSG_OPERATOR, buf, n, row, 8), -2);
    ck_assert_int_eq(row[0], 0);
}
END_TEST

START_TEST(test_last_success_is_kept)
{
    hrl_report_t r;
    hrl_report_init(&r, 0);
    for (int trial = 1; trial <= 3; trial++) {
        hrl_report_add(&r, buf, enc_trial(trial, HRL_TRIAL_T_PHASE_START, 0, 0, 0));
        hrl_report_add(&r, buf, enc_subgoal(trial, 0, 0));
        for (int k = 0; k < 100 * trial; k++) hrl_report_add(&r, buf, enc_state(trial, k, 1.0));
        hrl_report_add(&r, buf, enc_subgoal(trial, 1, 50));
        int8_t res = trial == 2 ? HRL_TRIAL_T_RESULT_SUCCESS : HRL_TRIAL_T_RESULT_FALL;
        hrl_report_add(&r, buf, enc_trial(trial, HRL_TRIAL_T_PHASE_END, res, 100 * trial - 1, trial));
    }
    const hrl_report_trace_t *k = hrl_report_finish(&r);
    ck_assert_int_eq(k->trial, 2);
    ck_assert_int_eq(k->result, HRL_TRIAL_T_RESULT_SUCCESS);
    ck_assert_uint_eq(k->n, 200);
    ck_assert_uint_eq(k->nsg, 2);
    ck_assert_int_eq(k->sg[1].tick, 50);
    ck_assert_uint_eq(r.ntrials, 3);
    ck_assert_int_eq(r.trials[2].n_subgoals, 3);
    ck_assert_int_eq(r.count[HRL_MSG_ROBOT_STATE], 600);
    hrl_report_free(&r);
}
END_TEST

START_TEST(test_subgoal_switch_at_its_event)
{
    hrl_report_t r;
    hrl_report_init(&r, 1);
    hrl_report_add(&r, buf, enc_subgoal(1, 0, 0));
    for (int k = 0; k < 100; k++) hrl_report_add(&r, buf, enc_state(1, k, 1.0));
    hrl_lower_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.tick = 64;
    ev.trial = 1;
    ev.kind = HRL_LOWER_EVENT_T_KIND_REACHED;
    hrl_report_add(&r, buf, hrl_lower_event_t_encode(buf, 0, sizeof buf, &ev));
    hrl_report_add(&r, buf, enc_subgoal(1, 1, 0)); /* tick left at 0 by the sender */
    const hrl_report_trace_t *k = hrl_report_finish(&r);
    ck_assert_uint_eq(k->nsg, 2);
    ck_assert_int_eq(k->sg[0].tick, 0);
    ck_assert_int_eq(k->sg[1].tick, 64);
    hrl_report_free(&r);
}
END_TEST

START_TEST(test_asked_trial_and_fallback)
{
    hrl_report_t r;
    /* --trial 1; and, without successes, the last trial is kept */
    for (int want = 1; want >= 0; want--) {
        hrl_report_init(&r, want);
        for (int trial = 1; trial <= 2; trial++) {
            for (int k = 0; k < 10; k++) hrl_report_add(&r, buf, enc_state(trial, k, 0.1 * trial));
            hrl_report_add(&r, buf, enc_trial(trial, HRL_TRIAL_T_PHASE_END, 2, 9, 0));
        }
        const hrl_report_trace_t *k = hrl_report_finish(&r);
        ck_assert_int_eq(k->trial, want ? 1 : 2);
        ck_assert_uint_eq(k->n, 10);
        hrl_report_free(&r);
    }
}
END_TEST

START_TEST(test_late_and_past_end_packets)
{
    hrl_report_t r;
    hrl_report_init(&r, 1);
    for (int k = 0; k < 20; k++) hrl_report_add(&r, buf, enc_state(1, k, 0.5));
    /* the END says tick 15: the states after it were sent before the END reached the log */
    hrl_report_add(&r, buf, enc_trial(1, HRL_TRIAL_T_PHASE_END, 1, 15, 1));
    hrl_report_add(&r, buf, enc_state(1, 20, 0.5)); /* held after the end */
    hrl_report_add(&r, buf, enc_subgoal(2, 0, 0));  /* trial 2 begins */
    hrl_report_add(&r, buf, enc_state(1, 21, 0.5)); /* late packet of trial 1 */
    hrl_report_add(&r, buf, enc_state(2, 0, 0.5));
    const hrl_report_trace_t *k = hrl_report_finish(&r);
    ck_assert_int_eq(k->trial, 1);
    ck_assert_uint_eq(k->n, 16);
    ck_assert_int_eq(k->s[k->n - 1].tick, 15);
    ck_assert_uint_eq(k->nsg, 0);
    hrl_report_free(&r);
}
END_TEST

START_TEST(test_unknown_and_undecodable)
{
    hrl_report_t r;
    hrl_report_init(&r, 0);
    int n = enc_state(1, 0, 0.1);
    ck_assert_int_eq(hrl_report_add(&r, buf, n - 4), -2);
    uint8_t junk[16] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    ck_assert_int_eq(hrl_report_add(&r, junk, sizeof junk), HRL_MSG_UNKNOWN);
    ck_assert_int_eq(hrl_report_add(&r, buf, n), HRL_MSG_ROBOT_STATE);
    ck_assert_int_eq(r.undecodable, 1);
    ck_assert_int_eq(r.unknown, 1);
    ck_assert_int_eq(r.count[HRL_MSG_ROBOT_STATE], 1);
    hrl_report_free(&r);
}
END_TEST

START_TEST(test_blocks)
{
    hrl_report_t r;
    hrl_report_init(&r, 0);
    for (int trial = 1; trial <= 7; trial++)
        hrl_report_add(&r, buf, enc_trial(trial, HRL_TRIAL_T_PHASE_END, trial % 3 == 0, 0, trial));
    hrl_report_block_t b[4];
    ck_assert_uint_eq(hrl_report_blocks(&r, 3, b, 4), 3);
    ck_assert_int_eq(b[0].first_trial, 1);
    ck_assert_int_eq(b[0].last_trial, 3);
    ck_assert_double_eq_tol(b[0].mean_subgoals, 2.0, 1e-12);
    ck_assert_double_eq_tol(b[0].success_rate, 1.0 / 3, 1e-12);
    ck_assert_int_eq(b[2].n, 1);
    ck_assert_double_eq_tol(b[2].mean_subgoals, 7.0, 1e-12);
    hrl_report_free(&r);
}
END_TEST

START_TEST(test_stick_on_ground)
{
    hrl_robot_t robot;
    hrl_robot_supine(&robot);
    const double L = hrl_robot_total_length(&robot);
    hrl_report_stick_t s;
    double up[3] = {0, 0, 0};
    hrl_report_stick(&robot, up, 2.0, &s);
    /* upright on the sole: the head is L plus the foot thickness up, above the ankle */
    ck_assert_double_eq_tol(s.chain[3][0], 2.0, 1e-12);
    ck_assert_double_eq_tol(s.chain[3][1], L + robot.foot_thick, 1e-9);
    ck_assert_double_eq_tol(s.chain[0][1], robot.foot_thick, 1e-9);
    double lying[3] = {M_PI / 2, 0, 0};
    hrl_report_stick(&robot, lying, 0.0, &s);
    ck_assert_double_eq_tol(s.chain[3][0], L, 1e-9);
    ck_assert_double_eq_tol(s.chain[3][1], robot.link[HRL_TRUNK].radius, 1e-9);
    /* nothing of the drawn body is below the ground */
    double folded[3] = {1.2, -2.0, 1.0};
    hrl_report_stick(&robot, folded, 0.0, &s);
    for (int i = 0; i < 5; i++) ck_assert(s.foot[i][1] >= -1e-12);
    for (int i = 0; i < 4; i++) ck_assert(s.chain[i][1] >= -1e-12);
}
END_TEST

START_TEST(test_frame_indices)
{
    hrl_report_trace_t t;
    memset(&t, 0, sizeof t);
    hrl_report_sample_t s[101];
    for (int i = 0; i < 101; i++) s[i].tick = 10 * i;
    t.s = s;
    t.n = 101;
    size_t idx[5];
    ck_assert_uint_eq(hrl_report_frame_indices(&t, 5, idx), 5);
    ck_assert_uint_eq(idx[0], 0);
    ck_assert_uint_eq(idx[2], 50);
    ck_assert_uint_eq(idx[4], 100);
    /* up to tick 400: the frames spread over samples 0..40 only */
    ck_assert_uint_eq(hrl_report_frame_indices_until(&t, 5, 400, idx), 5);
    ck_assert_uint_eq(idx[0], 0);
    ck_assert_uint_eq(idx[2], 20);
    ck_assert_uint_eq(idx[4], 40);
    ck_assert_uint_eq(hrl_report_frame_indices_until(&t, 5, 5000, idx), 5); /* past the end */
    ck_assert_uint_eq(idx[4], 100);
    t.n = 2; /* fewer samples than frames: no repeats */
    ck_assert_uint_eq(hrl_report_frame_indices(&t, 5, idx), 2);
}
END_TEST

/* Logs written here: equal ones compare equal whatever their timestamps; a changed byte, a
 * changed channel or a missing event is found and named. */
static void write_log(const char *path, int n, int64_t t0, int flip_event, const char *chan_of_flip,
                      int drop_last)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    ck_assert_ptr_nonnull(log);
    for (int i = 0; i < n - drop_last; i++) {
        int len = enc_state(1, i, 0.01 * i);
        if (i == flip_event && !chan_of_flip) buf[len - 1] ^= 1;
        lcm_eventlog_event_t ev = {i, t0 + 1000 * i, 0, len, (char *)"ROBOT_STATE", buf};
        if (i == flip_event && chan_of_flip) ev.channel = (char *)chan_of_flip;
        ev.channellen = (int32_t)strlen(ev.channel);
        ck_assert_int_eq(lcm_eventlog_write_event(log, &ev), 0);
    }
    lcm_eventlog_destroy(log);
}

START_TEST(test_log_compare)
{
    char a[] = "/tmp/test_report_a_XXXXXX", b[] = "/tmp/test_report_b_XXXXXX";
    close(mkstemp(a));
    close(mkstemp(b));
    char why[512];
    write_log(a, 50, 0, -1, NULL, 0);
    write_log(b, 50, 777777, -1, NULL, 0);
    ck_assert_int_eq(hrl_log_compare(a, b, why, sizeof why), 0);
    write_log(b, 50, 0, 17, NULL, 0);
    ck_assert_int_eq(hrl_log_compare(a, b, why, sizeof why), 1);
    ck_assert_ptr_nonnull(strstr(why, "event 17"));
    write_log(b, 50, 0, 23, "SERVO_STATUS", 0);
    ck_assert_int_eq(hrl_log_compare(a, b, why, sizeof why), 1);
    ck_assert_ptr_nonnull(strstr(why, "event 23"));
    write_log(b, 50, 0, -1, NULL, 1);
    ck_assert_int_eq(hrl_log_compare(a, b, why, sizeof why), 1);
    ck_assert_ptr_nonnull(strstr(why, "event 49"));
    /* one event missing in the middle: named, with the log that lacks it, in either order */
    lcm_eventlog_t *log = lcm_eventlog_create(b, "w");
    ck_assert_ptr_nonnull(log);
    for (int i = 0; i < 50; i++) {
        if (i == 30) continue;
        int len = enc_state(1, i, 0.01 * i);
        lcm_eventlog_event_t ev = {i, 1000 * i, 11, len, (char *)"ROBOT_STATE", buf};
        ck_assert_int_eq(lcm_eventlog_write_event(log, &ev), 0);
    }
    lcm_eventlog_destroy(log);
    ck_assert_int_eq(hrl_log_compare(a, b, why, sizeof why), 1);
    ck_assert_ptr_nonnull(strstr(why, "event 30"));
    ck_assert_ptr_nonnull(strstr(why, "lacks 1 message"));
    ck_assert_ptr_nonnull(strstr(why, "ROBOT_STATE trial 1 tick 30"));
    ck_assert_ptr_null(strstr(why, "payloads differ"));
    ck_assert_int_eq(hrl_log_compare(b, a, why, sizeof why), 1);
    ck_assert_ptr_nonnull(strstr(why, "ROBOT_STATE trial 1 tick 30"));
    ck_assert_int_eq(hrl_log_compare(a, "/nonexistent/log", why, sizeof why), -1);
    unlink(a);
    unlink(b);
}
END_TEST

/* Files that are not complete LCM logs are refused (hrl_log_each < 0), never read as an empty or
 * shorter run: random bytes, text, an empty file, a log cut inside its last event, garbage in the
 * middle of a log, and a device that never ends (/dev/zero: the reader must not scan it forever). */
static void write_bytes(const char *path, const void *d, size_t n)
{
    FILE *f = fopen(path, "wb");
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(fwrite(d, 1, n, f), n);
    ck_assert_int_eq(fclose(f), 0);
}
static int count_cb(void *user, const char *ch, const void *d, int len, int64_t ts)
{
    (void)ch, (void)d, (void)len, (void)ts;
    (*(long *)user)++;
    return 0;
}
static long file_size(const char *path)
{
    FILE *f = fopen(path, "rb");
    ck_assert_ptr_nonnull(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fclose(f);
    return n;
}

START_TEST(test_log_refuses_non_logs)
{
    char p[] = "/tmp/test_report_bad_XXXXXX";
    close(mkstemp(p));
    long seen = 0;
    uint8_t junk[20000];
    uint32_t x = 12345;
    for (size_t i = 0; i < sizeof junk; i++) junk[i] = (uint8_t)((x = x * 1103515245u + 12345u) >> 16);
    write_bytes(p, junk, sizeof junk);
    ck_assert_int_lt(hrl_log_each(p, count_cb, &seen), 0);
    const char *text = "# hrl\n\nA control stack in C for a three-link robot.\n";
    write_bytes(p, text, strlen(text));
    ck_assert_int_lt(hrl_log_each(p, count_cb, &seen), 0);
    write_bytes(p, "", 0);
    ck_assert_int_lt(hrl_log_each(p, count_cb, &seen), 0);
    /* a good log, then cut 5 bytes short: its last event is incomplete */
    write_log(p, 20, 0, -1, NULL, 0);
    seen = 0;
    ck_assert_int_eq(hrl_log_each(p, count_cb, &seen), 20);
    long n = file_size(p);
    ck_assert_int_eq(truncate(p, n - 5), 0);
    ck_assert_int_lt(hrl_log_each(p, count_cb, &seen), 0);
    /* garbage between two good parts: LCM's reader would skip to the next marker silently */
    write_log(p, 20, 0, -1, NULL, 0);
    FILE *f = fopen(p, "ab");
    ck_assert_ptr_nonnull(f);
    fwrite(junk, 1, 300, f);
    fclose(f);
    ck_assert_int_lt(hrl_log_each(p, count_cb, &seen), 0);
    ck_assert_int_lt(hrl_log_each("/dev/zero", count_cb, &seen), 0);
    unlink(p);
}
END_TEST

/* An OPERATOR whose origin string lacks its NUL (every length claim fits the message) is refused,
 * not read past its end (the generated decoder copies the bytes as they are). */
START_TEST(test_operator_without_nul)
{
    hrl_operator_t m = {1, 2, HRL_OPERATOR_T_CMD_ESTOP, (char *)"host:1"};
    uint8_t b[64];
    int len = hrl_operator_t_encode(b, 0, sizeof b, &m);
    ck_assert_int_gt(len, 0);
    char row[512];
    ck_assert_int_gt(hrl_msg_csv_row(HRL_MSG_OPERATOR, b, len, row, sizeof row), 0);
    /* the NUL is the last byte: copy into a buffer of exactly len bytes so ASan sees an over-read */
    uint8_t *exact = malloc((size_t)len);
    memcpy(exact, b, (size_t)len);
    exact[len - 1] = 'X';
    ck_assert_int_eq(hrl_msg_csv_row(HRL_MSG_OPERATOR, exact, len, row, sizeof row), -1);
    hrl_report_t r;
    hrl_report_init(&r, 0);
    ck_assert_int_eq(hrl_report_add(&r, exact, len), -2);
    ck_assert_int_eq(r.undecodable, 1);
    hrl_report_free(&r);
    free(exact);
}
END_TEST

/* Lost ROBOT_STATE messages show as gaps in the ticks of one trial (a replay through a full queue,
 * a recorder that fell behind): counted per trial and in all. A resent state (same tick), states
 * past the trial's end, a late state of an earlier trial and the next trial's restart at tick 0
 * are no gaps. Oracle: the ticks left out are exactly the ones counted missing. */
static void add_states(hrl_report_t *r, int32_t trial, int64_t from, int64_t to, const int64_t *skip,
                       int nskip)
{
    for (int64_t t = from; t <= to; t++) {
        int drop = 0;
        for (int i = 0; i < nskip; i++) drop |= skip[i] == t;
        if (drop) continue;
        int len = enc_state(trial, t, 0.0);
        ck_assert_int_eq(hrl_report_add(r, buf, len), HRL_MSG_ROBOT_STATE);
    }
}

START_TEST(test_state_tick_gaps)
{
    hrl_report_t r;
    hrl_report_init(&r, 0);
    int len = enc_trial(1, HRL_TRIAL_T_PHASE_START, 0, 0, 0);
    hrl_report_add(&r, buf, len);
    const int64_t skip1[] = {100, 101, 102, 103, 104, 200};
    add_states(&r, 1, 0, 299, skip1, 6);
    len = enc_state(1, 50, 0.0); /* a resend of an old tick */
    hrl_report_add(&r, buf, len);
    len = enc_trial(1, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_FALL, 299, 0);
    hrl_report_add(&r, buf, len);
    add_states(&r, 1, 305, 310, NULL, 0); /* past the end, after a jump */
    len = enc_trial(2, HRL_TRIAL_T_PHASE_START, 0, 0, 0);
    hrl_report_add(&r, buf, len);
    add_states(&r, 2, 0, 49, NULL, 0);
    len = enc_state(1, 400, 0.0); /* late packet of trial 1 */
    hrl_report_add(&r, buf, len);
    const int64_t skip2[] = {60};
    add_states(&r, 2, 50, 99, skip2, 1);
    len = enc_trial(2, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_SUCCESS, 99, 1);
    hrl_report_add(&r, buf, len);
    len = enc_trial(3, HRL_TRIAL_T_PHASE_START, 0, 0, 0);
    hrl_report_add(&r, buf, len);
    add_states(&r, 3, 0, 99, NULL, 0);
    hrl_report_finish(&r);
    ck_assert_int_eq(r.state_gaps, 3);
    ck_assert_int_eq(r.states_missing, 7);
    ck_assert_int_eq(r.gap_trials, 2);
    ck_assert_uint_eq(r.ntrials, 2);
    ck_assert_int_eq(r.trials[0].state_gaps, 2);
    ck_assert_int_eq(r.trials[0].states_missing, 6);
    ck_assert_int_eq(r.trials[1].state_gaps, 1);
    ck_assert_int_eq(r.trials[1].states_missing, 1);
    hrl_report_free(&r);
}
END_TEST

/* hrl-train logs one ROBOT_STATE in 10 (--log-every): ticks 0, 10, 20, ... are no loss; a state
 * missing at that stride is one, and counts as one state. */
START_TEST(test_state_gaps_at_a_stride)
{
    hrl_report_t r;
    hrl_report_init(&r, 0);
    for (int32_t trial = 1; trial <= 3; trial++) {
        int len = enc_trial(trial, HRL_TRIAL_T_PHASE_START, 0, 0, 0);
        hrl_report_add(&r, buf, len);
        for (int64_t tick = 0; tick <= 990; tick += 10) {
            if (trial == 2 && (tick == 500 || tick == 700 || tick == 710)) continue;
            len = enc_state(trial, tick, 0.0);
            hrl_report_add(&r, buf, len);
        }
        len = enc_trial(trial, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_FALL, 990, 0);
        hrl_report_add(&r, buf, len);
    }
    hrl_report_finish(&r);
    ck_assert_int_eq(r.state_gaps, 2);
    ck_assert_int_eq(r.states_missing, 3);
    ck_assert_int_eq(r.gap_trials, 1);
    ck_assert_int_eq(r.trials[0].state_gaps, 0);
    ck_assert_int_eq(r.trials[1].state_gaps, 2);
    ck_assert_int_eq(r.trials[1].states_missing, 3);
    hrl_report_free(&r);

    /* --info: the stride is the log's (a first pass), the gaps listed with their ticks */
    hrl_stride_t st;
    hrl_stride_init(&st);
    for (int pass = 0; pass < 2; pass++) {
        hrl_info_t in;
        hrl_info_init(&in);
        in.stride = hrl_stride_get(&st);
        for (int32_t trial = 1; trial <= 3; trial++) {
            int len = enc_trial(trial, HRL_TRIAL_T_PHASE_START, 0, 0, 0);
            if (pass) hrl_info_add(&in, "TRIAL", buf, len, trial * 1000000);
            for (int64_t tick = 0; tick <= 990; tick += 10) {
                if (trial == 2 && (tick == 500 || tick == 700 || tick == 710)) continue;
                len = enc_state(trial, tick, 0.0);
                if (pass) hrl_info_add(&in, "ROBOT_STATE", buf, len, trial * 1000000 + tick);
                else hrl_stride_add(&st, buf, len);
            }
            len = enc_trial(trial, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_FALL, 990, 0);
            if (pass) hrl_info_add(&in, "TRIAL", buf, len, trial * 1000000 + 995);
        }
        if (!pass) {
            ck_assert_int_eq(hrl_stride_get(&st), 10);
            hrl_info_free(&in);
            continue;
        }
        ck_assert_uint_eq(in.nloss, 2);
        ck_assert_int_eq(in.loss[0].first, 500);
        ck_assert_int_eq(in.loss[0].last, 500);
        ck_assert_int_eq(in.loss[1].first, 700);
        ck_assert_int_eq(in.loss[1].last, 710);
        char line[256];
        hrl_loss_describe(&in.loss[1], line, sizeof line);
        ck_assert_ptr_nonnull(strstr(line, "ticks 700-710 missing (2 states"));
        ck_assert_int_eq(in.tr[1].missing, 3);
        hrl_info_free(&in);
    }
}
END_TEST

/* joints.png of a success spans its stand-up (to 2 s past the last switch), not its 10 s, and its
 * labels, five sub-goal switches and five events within 0.4 s, do not overlap in any row. */
START_TEST(test_joint_plot_layout)
{
    char dir[] = "/tmp/test_report_jp_XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    hrl_report_t r;
    hrl_report_init(&r, 0);
    hrl_report_add(&r, buf, enc_trial(1, HRL_TRIAL_T_PHASE_START, 0, 0, 0));
    hrl_report_add(&r, buf, enc_subgoal(1, 0, 0));
    const int64_t sw[] = {150, 200, 240, 500, 520};
    int s_i = 0;
    for (int64_t tick = 0; tick < 10000; tick++) {
        hrl_report_add(&r, buf, enc_state(1, tick, 1.0 - 1e-4 * tick));
        if (s_i < 5 && tick == sw[s_i]) {
            hrl_lower_event_t ev;
            memset(&ev, 0, sizeof ev);
            ev.tick = tick;
            ev.trial = 1;
            ev.step = s_i;
            ev.kind = HRL_LOWER_EVENT_T_KIND_REACHED;
            hrl_report_add(&r, buf, hrl_lower_event_t_encode(buf, 0, sizeof buf, &ev));
            hrl_report_add(&r, buf, enc_subgoal(1, ++s_i, tick));
        }
    }
    hrl_report_add(&r, buf, enc_trial(1, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_SUCCESS, 9999, 5));
    const hrl_report_trace_t *k = hrl_report_finish(&r);
    ck_assert_uint_eq(k->nsg, 6);
    hrl_robot_t robot;
    hrl_robot_supine(&robot);
    hrl_report_plot_opts_t po = {6, 50, NULL};
    char err[4600];
    ck_assert_int_eq(hrl_report_write_derived(&r, k, &robot, dir, &po, err, sizeof err), 0);
    char path[4200], line[1024];
    snprintf(path, sizeof path, "%s/plots.gp", dir);
    FILE *f = fopen(path, "r");
    ck_assert_ptr_nonnull(f);
    int nlab = 0, sub_impulses = 0, sub_avg = 0;
    double span = -1, lx[64], ly[64];
    int llen[64];
    char section[64] = "";
    while (fgets(line, sizeof line, f)) {
        sscanf(line, "set output '%63[^']'", section); /* the plot the lines below draw */
        if (!strcmp(section, "subgoals.png") && strstr(line, "with impulses")) sub_impulses = 1;
        if (!strcmp(section, "subgoals.png") && strstr(line, "subgoals_avg.csv")) sub_avg = 1;
        if (strcmp(section, "joints.png")) continue;
        double a, b;
        if (sscanf(line, "set xrange [%lf:%lf]", &a, &b) == 2) span = b;
        char text[64];
        int id;
        if (sscanf(line, "set label %d '%63[^']' at %lf, graph %lf", &id, text, &a, &b) == 4 && nlab < 64) {
            lx[nlab] = a;
            ly[nlab] = b;
            llen[nlab] = (int)strlen(text);
            nlab++;
        }
    }
    fclose(f);
    ck_assert_int_eq(sub_impulses, 0);
    ck_assert_int_eq(sub_avg, 1);
    ck_assert(span >= 0.52 + 1.0 && span <= 0.52 + 2.0 + 1e-6); /* the stand-up and a little hold */
    ck_assert_int_eq(nlab, 11); /* sg 0..5, five "reached" */
    for (int i = 0; i < nlab; i++)
        for (int j = i + 1; j < nlab; j++) {
            if (fabs(ly[i] - ly[j]) > 1e-6) continue;
            double gap_px = fabs(lx[i] - lx[j]) * 850 / span, need = 0.5 * (llen[i] + llen[j]) * 6.5;
            ck_assert_msg(gap_px >= need, "labels %d and %d overlap: %.0f px apart, need %.0f", i,
                          j, gap_px, need);
        }
    hrl_report_free(&r);
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    ck_assert_int_eq(system(cmd), 0);
}
END_TEST

/* A GIF decoder of the test's own, for what hrl_gif_* writes (one global palette, whole frames):
 * the frames' pixels and delays, or -1 on anything malformed. */
typedef struct {
    int w, h, nframes, delay[400];
    uint8_t *px[400];
} gif_read_t;

static int gif_read(const uint8_t *b, size_t n, gif_read_t *g)
{
    memset(g, 0, sizeof *g);
    if (n < 13 || memcmp(b, "GIF89a", 6)) return -1;
    g->w = b[6] | b[7] << 8;
    g->h = b[8] | b[9] << 8;
    size_t p = 13 + (b[10] & 0x80 ? 3u * (1u << ((b[10] & 7) + 1)) : 0);
    int delay = 0;
    static uint16_t prefix[4096];
    static uint8_t suffix[4096], stack[4097];
    while (p < n) {
        if (b[p] == ';') return 0;
        if (b[p] == 0x21) { /* extension: GCE gives the delay; the others are skipped */
            if (b[p + 1] == 0xf9) delay = b[p + 4] | b[p + 5] << 8;
            p += 2;
            while (p < n && b[p]) p += 1 + b[p];
            p++;
            continue;
        }
        if (b[p] != 0x2c || g->nframes >= 400) return -1;
        p += 10;
        int min = b[p++], clear = 1 << min, eoi = clear + 1, size = min + 1, next = eoi + 1, old = -1;
        uint8_t *out = malloc((size_t)g->w * g->h), first = 0;
        size_t k = 0, total = (size_t)g->w * g->h;
        uint32_t acc = 0;
        int nacc = 0, done = 0;
        while (p < n && b[p]) {
            size_t len = b[p++];
            for (size_t i = 0; i < len && !done; i++) {
                acc |= (uint32_t)b[p + i] << nacc;
                nacc += 8;
                while (nacc >= size && !done) {
                    int code = (int)(acc & ((1u << size) - 1));
                    acc >>= size;
                    nacc -= size;
                    if (code == clear) {
                        size = min + 1, next = eoi + 1, old = -1;
                        continue;
                    }
                    if (code == eoi) {
                        done = 1;
                        break;
                    }
                    int sp = 0, c = code;
                    if (old < 0) {
                        if (code >= clear) return free(out), -1;
                        if (k < total) out[k++] = (uint8_t)code;
                        old = code, first = (uint8_t)code;
                        continue;
                    }
                    if (code > next) return free(out), -1;
                    if (code == next) stack[sp++] = first, c = old;
                    while (c >= clear) stack[sp++] = suffix[c], c = prefix[c];
                    stack[sp++] = (uint8_t)c;
                    first = (uint8_t)c;
                    while (sp) {
                        uint8_t v = stack[--sp];
                        if (k < total) out[k++] = v;
                    }
                    if (next < 4096) {
                        prefix[next] = (uint16_t)old, suffix[next] = first, next++;
                        if (next >= (1 << size) && size < 12) size++;
                    }
                    old = code;
                }
            }
            p += len;
        }
        p++;
        if (k != total) return free(out), -1;
        g->px[g->nframes] = out;
        g->delay[g->nframes++] = delay;
    }
    return -1;
}

/* The animation: the frame count for a known duration and rate, every frame decoded (our
 * decoder) equal to the picture drawn, each frame 4/100 s; and in every picture the robot's head
 * where the kinematics put it (computed here from common/robot.h, not by the drawing), the
 * sub-goal ghost's head where its posture puts it, and nothing at the mirror image of the head. */
START_TEST(test_animation)
{
    hrl_robot_t robot;
    hrl_robot_default(&robot);
    hrl_report_t r;
    hrl_report_init(&r, 0);
    hrl_report_add(&r, buf, enc_trial(1, HRL_TRIAL_T_PHASE_START, 0, 0, 0));
    hrl_subgoal_t sg = {0, 0, 1, 0, 7, 1, {0}, 0};
    double goal[3] = {40 * HRL_DEG, -80 * HRL_DEG, 60 * HRL_DEG};
    hrl_kin_posture(&robot, goal, sg.posture);
    hrl_report_add(&r, buf, hrl_subgoal_t_encode(buf, 0, sizeof buf, &sg));
    for (int64_t tick = 0; tick <= 1230; tick++) { /* 1.23 s: lying to a crouch */
        hrl_robot_state_t m;
        memset(&m, 0, sizeof m);
        m.tick = tick;
        m.trial = 1;
        double u = tick / 1230.0;
        m.theta[0] = (90 - 60 * u) * HRL_DEG;
        m.theta[1] = -100 * u * HRL_DEG;
        m.theta[2] = 70 * u * HRL_DEG;
        hrl_report_add(&r, buf, hrl_robot_state_t_encode(buf, 0, sizeof buf, &m));
    }
    hrl_report_add(&r, buf, enc_trial(1, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_FALL, 1230, 1));
    hrl_report_finish(&r);
    const hrl_report_trace_t *tr = &r.kept;
    ck_assert_uint_eq(tr->n, 1231);
    ck_assert_double_eq_tol(hrl_report_standup_s(tr), 1.23, 1e-9);
    ck_assert_uint_eq(hrl_anim_frame_count(1.23, 25), 31); /* 0, 0.04, ..., 1.20 */
    ck_assert_uint_eq(hrl_anim_frame_count(1.20, 25), 31);
    ck_assert_uint_eq(hrl_anim_frame_count(1.0, 10), 11);

    char path[] = "/tmp/test_report_gif_XXXXXX";
    close(mkstemp(path));
    hrl_anim_map_t m;
    long nf = hrl_anim_write_gif(path, &robot, tr, 1.23, 25, 320, 240, &m);
    ck_assert_int_eq(nf, 31);
    FILE *f = fopen(path, "rb");
    ck_assert_ptr_nonnull(f);
    static uint8_t file[4 << 20];
    size_t n = fread(file, 1, sizeof file, f);
    fclose(f);
    gif_read_t *g = malloc(sizeof *g);
    ck_assert_int_eq(gif_read(file, n, g), 0);
    ck_assert_int_eq(g->nframes, 31);
    ck_assert_int_eq(g->w, 320);
    hrl_canvas_t c;
    ck_assert_int_eq(hrl_canvas_init(&c, 320, 240), 0);
    for (int k = 0; k < g->nframes; k++) {
        double t = k / 25.0;
        ck_assert_int_eq(g->delay[k], 4);
        hrl_anim_draw(&c, &m, &robot, tr, t, 1.23);
        ck_assert_msg(!memcmp(c.px, g->px[k], 320 * 240), "frame %d decodes to another picture", k);
        /* the head: pose relative to the ankle, lifted so the lowest point is on the ground */
        const double *th = tr->s[hrl_anim_sample_at(tr, t)].theta;
        ck_assert_int_eq(tr->s[hrl_anim_sample_at(tr, t)].tick, (int64_t)llround(t * 1000));
        hrl_pose_t pose;
        hrl_kin_pose(&robot, th, &pose);
        double lift = hrl_kin_ankle_height(&robot, th);
        int hx = (int)lround(m.x0 + m.scale * pose.head[0]);
        int hy = (int)lround(m.ground - m.scale * (pose.head[1] + lift));
        ck_assert_msg(g->px[k][hy * 320 + hx] == HRL_ANIM_HEAD, "frame %d: no head at (%d, %d)", k, hx, hy);
        int mx = (int)lround(m.x0 - m.scale * pose.head[0]); /* mirrored about the ankle */
        if (abs(mx - hx) > 20 && mx >= 0 && mx < 320)
            ck_assert_msg(g->px[k][hy * 320 + mx] == HRL_ANIM_BG, "frame %d: something at the mirror (%d, %d)", k, mx, hy);
        /* the ghost's head, where the sub-goal posture has it, unless the robot covers it */
        double gth[3];
        hrl_kin_theta_from_posture(&robot, tr->sg[0].posture, gth);
        hrl_kin_pose(&robot, gth, &pose);
        lift = hrl_kin_ankle_height(&robot, gth);
        int gx = (int)lround(m.x0 + m.scale * pose.head[0]);
        int gy = (int)lround(m.ground - m.scale * (pose.head[1] + lift));
        uint8_t v = g->px[k][gy * 320 + gx];
        ck_assert_msg(v == HRL_ANIM_GHOST_HEAD || v == HRL_ANIM_BODY || v == HRL_ANIM_HEAD,
                      "frame %d: no ghost head at (%d, %d): %d", k, gx, gy, v);
        if (k == 0) ck_assert_int_eq(v, HRL_ANIM_GHOST_HEAD); /* lying: far from the ghost */
    }
    for (int k = 0; k < g->nframes; k++) free(g->px[k]);
    free(g);
    hrl_canvas_free(&c);
    hrl_report_free(&r);
    unlink(path);
}
END_TEST

typedef struct {
    hrl_report_t run;
    hrl_report_csv_t *csv;
} feed_ctx_t;

static int feed(void *user, const char *ch, const void *d, int len, int64_t ts)
{
    (void)ts;
    feed_ctx_t *c = user;
    hrl_report_add(&c->run, d, len);
    return hrl_report_csv_event(c->csv, ch, d, len);
}

/* The whole path on a synthetic log: CSVs with every-N subsampling, the derived tables. */
START_TEST(test_outputs_from_synthetic_log)
{
    char log[] = "/tmp/test_report_log_XXXXXX";
    close(mkstemp(log));
    char dir[] = "/tmp/test_report_dir_XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    hrl_robot_t robot;
    hrl_robot_supine(&robot);
    hrl_synth_opts_t o;
    hrl_synth_defaults(&o);
    o.trials = 3;
    o.trial_s = 0.5;
    long n = hrl_synth_write(log, &o, &robot);
    ck_assert_int_gt(n, 0);

    feed_ctx_t c;
    hrl_report_init(&c.run, 0);
    char err[4600];
    c.csv = hrl_report_csv_open(dir, 10, err, sizeof err);
    ck_assert_ptr_nonnull(c.csv);
    ck_assert_int_eq(hrl_log_each(log, feed, &c), n);
    ck_assert_int_eq(hrl_report_csv_close(c.csv, NULL, err, sizeof err), 0);
    const hrl_report_trace_t *k = hrl_report_finish(&c.run);
    ck_assert_int_eq(k->trial, 2); /* the synthetic log's even trials stand up */
    ck_assert_uint_eq(k->nsg, 3);
    ck_assert_uint_eq(c.run.ntrials, 3);
    hrl_report_plot_opts_t po = {6, 2, NULL};
    ck_assert_int_eq(hrl_report_write_derived(&c.run, k, &robot, dir, &po, err, sizeof err), 0);

    char path[4200], line[4096];
    /* 501 states per trial, one row in ten kept: ceil(1503 / 10) = 151 rows and the header */
    snprintf(path, sizeof path, "%s/ROBOT_STATE.csv", dir);
    FILE *f = fopen(path, "r");
    ck_assert_ptr_nonnull(f);
    int rows = 0;
    while (fgets(line, sizeof line, f)) rows++;
    fclose(f);
    ck_assert_int_eq(rows, 1 + 151);
    snprintf(path, sizeof path, "%s/trials.csv", dir);
    f = fopen(path, "r");
    ck_assert_ptr_nonnull(f);
    ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
    ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
    ck_assert_int_eq(strncmp(line, "1,fall,0,", 9), 0);
    ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
    ck_assert_int_eq(strncmp(line, "2,success,1,", 12), 0);
    fclose(f);
    snprintf(path, sizeof path, "%s/plots.gp", dir);
    ck_assert_int_eq(access(path, R_OK), 0);
    hrl_report_free(&c.run);
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s'", dir, log);
    ck_assert_int_eq(system(cmd), 0);
}
END_TEST

/* hrl_msg_stamp reads utime, tick and trial at fixed offsets: every type that has them must keep
 * them first, in that order (a reordered .lcm file fails here, not in a report). */
#define STAMPED_(type, e)                                                                         \
    do {                                                                                          \
        hrl_##type m;                                                                             \
        memset(&m, 0, sizeof m);                                                                  \
        m.utime = 111111;                                                                         \
        m.tick = 222222;                                                                          \
        m.trial = 333;                                                                            \
        int n = hrl_##type##_encode(buf, 0, sizeof buf, &m);                                      \
        ck_assert_int_gt(n, 28);                                                                  \
        ck_assert_int_eq(hrl_msg_type_of(buf, n), HRL_MSG_##e);                                   \
        int64_t u = 0, k = 0;                                                                     \
        int32_t t = 0;                                                                            \
        ck_assert_int_eq(hrl_msg_stamp(HRL_MSG_##e, buf, n, &u, &k, &t), 1);                      \
        ck_assert_int_eq(u, 111111);                                                              \
        ck_assert_int_eq(k, 222222);                                                              \
        ck_assert_int_eq(t, 333);                                                                 \
    } while (0)

START_TEST(test_msg_stamp_layout)
{
    STAMPED_(robot_state_t, ROBOT_STATE);
    STAMPED_(joint_command_t, JOINT_COMMAND);
    STAMPED_(actor_output_t, ACTOR_OUTPUT);
    STAMPED_(subgoal_t, SUBGOAL);
    STAMPED_(lower_event_t, LOWER_EVENT);
    STAMPED_(servo_status_t, SERVO_STATUS);
    STAMPED_(learner_status_t, LEARNER_STATUS);
    STAMPED_(sim_status_t, SIM_STATUS);
    hrl_trial_t tr;
    memset(&tr, 0, sizeof tr);
    tr.utime = 5;
    tr.tick = 6;
    tr.trial = 7;
    tr.phase = HRL_TRIAL_T_PHASE_END;
    int n = hrl_trial_t_encode(buf, 0, sizeof buf, &tr);
    int64_t u, k;
    int32_t t;
    ck_assert_int_eq(hrl_msg_stamp(HRL_MSG_TRIAL, buf, n, &u, &k, &t), 1);
    ck_assert(u == 5 && k == 6 && t == 7);
    ck_assert_int_eq(buf[28], HRL_TRIAL_T_PHASE_END); /* the phase byte the trial filter reads */
    hrl_can_status_t cs;
    memset(&cs, 0, sizeof cs);
    n = hrl_can_status_t_encode(buf, 0, sizeof buf, &cs);
    ck_assert_int_eq(hrl_msg_stamp(HRL_MSG_CAN_STATUS, buf, n, &u, &k, &t), 0);
    ck_assert_int_eq(hrl_msg_stamp(HRL_MSG_ROBOT_STATE, buf, 20, &u, &k, &t), 0); /* too short */
    /* a type without the layout is not read as one (VERSION's pid and name were taken for a
     * trial 1744830464 by --info once it was added) */
    hrl_version_t ve;
    memset(&ve, 0, sizeof ve);
    ve.utime = 5;
    ve.pid = 12345;
    memcpy(ve.program, "hrl-servo", 9);
    n = hrl_version_t_encode(buf, 0, sizeof buf, &ve);
    ck_assert_int_eq(hrl_msg_stamp(HRL_MSG_VERSION, buf, n, &u, &k, &t), 0);
    hrl_operator_t op;
    memset(&op, 0, sizeof op);
    op.origin = (char *)"a-long-enough-origin:1234";
    n = hrl_operator_t_encode(buf, 0, sizeof buf, &op);
    ck_assert_int_eq(hrl_msg_stamp(HRL_MSG_OPERATOR, buf, n, &u, &k, &t), 0);
}
END_TEST

/* --info's oracle: in a run of 30 trials, states and TRIAL messages are dropped at random (a fixed
 * seed); every loss must be listed, each exactly once, and nothing else. A state is never dropped
 * at a trial's last tick (no later tick shows its absence), nor START and END of one trial. */
static void info_add(hrl_info_t *in, const char *ch, int len, int64_t *ts)
{
    hrl_info_add(in, ch, buf, len, *ts);
    *ts += 1000;
}

START_TEST(test_info_names_every_loss)
{
    hrl_info_t in;
    hrl_info_init(&in);
    uint32_t x = 424242;
#define RND() ((x = x * 1103515245u + 12345u) >> 16)
    int64_t ts = 1000000, want_missing = 0;
    int want_gaps = 0, want_starts = 0, want_ends = 0;
    int32_t no_start[30] = {0}, no_end[30] = {0};
    for (int32_t trial = 1; trial <= 30; trial++) {
        int drop_start = trial > 1 && RND() % 5 == 0, drop_end = !drop_start && trial < 30 && RND() % 5 == 0;
        if (!drop_start) info_add(&in, "TRIAL", enc_trial(trial, HRL_TRIAL_T_PHASE_START, 0, 0, 0), &ts);
        else no_start[want_starts++] = trial;
        int64_t prev_dropped = 0;
        for (int64_t tick = 0; tick < 200; tick++) {
            int drop = tick > 0 && tick < 199 && RND() % 50 == 0;
            if (drop) {
                want_missing++;
                if (!prev_dropped) want_gaps++;
            } else {
                info_add(&in, "ROBOT_STATE", enc_state(trial, tick, 0.1), &ts);
            }
            prev_dropped = drop;
        }
        if (!drop_end)
            info_add(&in, "TRIAL", enc_trial(trial, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_FALL, 199, 0), &ts);
        else no_end[want_ends++] = trial;
    }
#undef RND
    hrl_info_finish(&in);
    ck_assert_int_gt(want_gaps, 3);
    ck_assert_int_gt(want_starts, 0);
    ck_assert_int_gt(want_ends, 0);
    int gaps = 0, starts = 0, ends = 0;
    int64_t missing = 0;
    for (size_t i = 0; i < in.nloss; i++) {
        const hrl_loss_t *l = &in.loss[i];
        char line[256];
        hrl_loss_describe(l, line, sizeof line);
        switch (l->kind) {
        case HRL_LOSS_STATES:
            gaps++;
            missing += l->last - l->first + 1;
            ck_assert_ptr_nonnull(strstr(line, "ROBOT_STATE of trial"));
            break;
        case HRL_LOSS_TRIAL_START:
            ck_assert_int_eq(l->trial, no_start[starts++]);
            ck_assert_ptr_nonnull(strstr(line, "PHASE_START"));
            break;
        case HRL_LOSS_TRIAL_END:
            ck_assert_int_eq(l->trial, no_end[ends++]);
            ck_assert_ptr_nonnull(strstr(line, "PHASE_END"));
            break;
        default: ck_abort_msg("unexpected loss: %s", line);
        }
    }
    ck_assert_int_eq(gaps, want_gaps);
    ck_assert_int_eq(missing, want_missing);
    ck_assert_int_eq(starts, want_starts);
    ck_assert_int_eq(ends, want_ends);
    ck_assert_uint_eq(in.ntr, 30);
    hrl_info_free(&in);

    /* a whole trial number skipped, a late packet of an earlier trial: one loss, none */
    hrl_info_init(&in);
    ts = 0;
    for (int32_t trial = 1; trial <= 4; trial++) {
        if (trial == 3) continue;
        info_add(&in, "TRIAL", enc_trial(trial, HRL_TRIAL_T_PHASE_START, 0, 0, 0), &ts);
        for (int64_t tick = 0; tick < 10; tick++) info_add(&in, "ROBOT_STATE", enc_state(trial, tick, 0), &ts);
        if (trial == 4) info_add(&in, "ROBOT_STATE", enc_state(2, 50, 0), &ts);
        info_add(&in, "TRIAL", enc_trial(trial, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_SUCCESS, 9, 1), &ts);
    }
    hrl_info_finish(&in);
    ck_assert_uint_eq(in.nloss, 1);
    ck_assert_int_eq(in.loss[0].kind, HRL_LOSS_TRIAL_ALL);
    ck_assert_int_eq(in.loss[0].first, 3);
    ck_assert_int_eq(in.loss[0].last, 3);
    ck_assert_uint_eq(in.ntr, 3);
    ck_assert_int_eq(in.tr[2].result, HRL_TRIAL_T_RESULT_SUCCESS);
    hrl_info_free(&in);
}
END_TEST

/* The trial filter on the synthetic log: what it keeps carries the trial's number (or none, and
 * lies inside the trial), and it keeps every message of the trial. */
typedef struct {
    hrl_trial_filter_t f;
    long with_trial, kept_with_trial, kept_other_trial, kept, self_tests;
} filt_ctx_t;

static int filt_cb(void *user, const char *ch, const void *d, int len, int64_t ts)
{
    (void)ts;
    filt_ctx_t *c = user;
    int32_t t;
    int stamped = hrl_msg_stamp(hrl_msg_type_of(d, len), d, len, NULL, NULL, &t);
    int keep = hrl_trial_filter(&c->f, ch, d, len);
    c->with_trial += stamped && t == c->f.trial;
    c->kept_with_trial += keep && stamped && t == c->f.trial;
    c->kept_other_trial += keep && stamped && t != c->f.trial;
    c->self_tests += keep && !strcmp(ch, "LCM_SELF_TEST");
    c->kept += keep;
    return 0;
}

START_TEST(test_trial_filter)
{
    char log[] = "/tmp/test_report_filt_XXXXXX";
    close(mkstemp(log));
    hrl_robot_t robot;
    hrl_robot_supine(&robot);
    hrl_synth_opts_t o;
    hrl_synth_defaults(&o);
    o.trials = 4;
    o.trial_s = 0.3;
    long n = hrl_synth_write(log, &o, &robot);
    ck_assert_int_gt(n, 0);
    for (int32_t trial = 1; trial <= 5; trial++) {
        filt_ctx_t c;
        memset(&c, 0, sizeof c);
        hrl_trial_filter_init(&c.f, trial);
        ck_assert_int_eq(hrl_log_each(log, filt_cb, &c), n);
        ck_assert_int_eq(c.kept_with_trial, c.with_trial);
        ck_assert_int_eq(c.kept_other_trial, 0);
        ck_assert_int_eq(c.self_tests, 0);
        if (trial <= 4) {
            ck_assert_int_gt(c.with_trial, 300);
            ck_assert(c.f.entered && c.f.ended);
            ck_assert_int_le(c.kept - c.kept_with_trial, 10); /* a few CAN_STATUS inside it */
        } else {
            ck_assert_int_eq(c.kept, 0);
        }
    }
    unlink(log);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("report");
    TCase *tc = tcase_create("report");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_type_by_fingerprint);
    tcase_add_test(tc, test_csv_rows_match_headers);
    tcase_add_test(tc, test_csv_row_values);
    tcase_add_test(tc, test_last_success_is_kept);
    tcase_add_test(tc, test_asked_trial_and_fallback);
    tcase_add_test(tc, test_subgoal_switch_at_its_event);
    tcase_add_test(tc, test_late_and_past_end_packets);
    tcase_add_test(tc, test_unknown_and_undecodable);
    tcase_add_test(tc, test_blocks);
    tcase_add_test(tc, test_stick_on_ground);
    tcase_add_test(tc, test_frame_indices);
    tcase_add_test(tc, test_log_compare);
    tcase_add_test(tc, test_log_refuses_non_logs);
    tcase_add_test(tc, test_operator_without_nul);
    tcase_add_test(tc, test_state_tick_gaps);
    tcase_add_test(tc, test_state_gaps_at_a_stride);
    tcase_add_test(tc, test_joint_plot_layout);
    tcase_add_test(tc, test_animation);
    tcase_add_test(tc, test_outputs_from_synthetic_log);
    tcase_add_test(tc, test_msg_stamp_layout);
    tcase_add_test(tc, test_info_names_every_loss);
    tcase_add_test(tc, test_trial_filter);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_ENV);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
