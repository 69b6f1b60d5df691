/* hrl-view's library: the state kept from messages (trial results, this trial's cells, alarms) and
 * the drawing, read back from a cairo image surface at the pixels the kinematics give. */
#include <check.h>
#include <malloc.h>
#include <fontconfig/fontconfig.h>
#include <math.h>
#include <string.h>

#include "hrl_can_status_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"
#include "tools/report_run.h"
#include "tools/view/view.h"

static uint8_t buf[4096];
static hrl_robot_t robot;
static hrl_ql_t *ql;
static hrl_view_t v;

static void setup(void)
{
    hrl_robot_default(&robot);
    hrl_ql_params_t p;
    hrl_ql_params_default(&p);
    ql = hrl_ql_new(&p, 1);
    ck_assert_ptr_nonnull(ql);
    hrl_view_init(&v, &robot, ql);
}
static void teardown(void) { hrl_ql_free(ql); }

static int feed_trial(int32_t trial, int8_t phase, int8_t result, int32_t successes, int n,
                      int32_t *cells)
{
    hrl_trial_t m;
    memset(&m, 0, sizeof m);
    m.trial = trial, m.phase = phase, m.result = result, m.successes = successes;
    m.n_cells = n, m.cells = cells;
    int len = hrl_trial_t_encode(buf, 0, sizeof buf, &m);
    return hrl_view_on_message(&v, "TRIAL", buf, len, 1000);
}

static int feed_subgoal(int32_t trial, int32_t step, int32_t cell)
{
    hrl_subgoal_t m;
    memset(&m, 0, sizeof m);
    m.trial = trial, m.step = step, m.cell = cell, m.action = 0;
    hrl_ql_posture(ql, cell, m.posture);
    int len = hrl_subgoal_t_encode(buf, 0, sizeof buf, &m);
    return hrl_view_on_message(&v, "SUBGOAL", buf, len, 1000);
}

static int feed_state(const double theta[3], int64_t now)
{
    hrl_robot_state_t m;
    memset(&m, 0, sizeof m);
    m.trial = 2, m.tick = 500;
    memcpy(m.theta, theta, sizeof m.theta);
    int len = hrl_robot_state_t_encode(buf, 0, sizeof buf, &m);
    return hrl_view_on_message(&v, "ROBOT_STATE", buf, len, now);
}

START_TEST(results_counted_once_and_kept_in_order)
{
    int32_t c[1] = {3};
    for (int t = 1; t <= HRL_VIEW_RESULTS + 3; t++) {
        int8_t r = t % 2 ? HRL_TRIAL_T_RESULT_SUCCESS : HRL_TRIAL_T_RESULT_FALL;
        ck_assert_int_eq(feed_trial(t, HRL_TRIAL_T_PHASE_END, r, t, 1, c), 1);
        ck_assert_int_eq(feed_trial(t, HRL_TRIAL_T_PHASE_END, r, t, 1, c), 1); /* resent */
    }
    ck_assert_int_eq(v.trials_ended, HRL_VIEW_RESULTS + 3);
    ck_assert_int_eq(v.n_results, HRL_VIEW_RESULTS);
    ck_assert_int_eq(v.result_trial[0], 4); /* the oldest kept */
    ck_assert_int_eq(v.result_trial[HRL_VIEW_RESULTS - 1], HRL_VIEW_RESULTS + 3);
    ck_assert_int_eq(v.result[HRL_VIEW_RESULTS - 1], HRL_TRIAL_T_RESULT_SUCCESS);
    ck_assert_int_eq(v.successes, HRL_VIEW_RESULTS + 3);
    ck_assert_int_eq(v.cur_trial, HRL_VIEW_RESULTS + 3);
}
END_TEST

START_TEST(visited_cells_belong_to_this_trial)
{
    feed_trial(1, HRL_TRIAL_T_PHASE_START, 0, 0, 0, NULL);
    feed_subgoal(1, 0, 20);
    feed_subgoal(1, 0, 20); /* the planner's resend */
    feed_subgoal(1, 1, 13);
    ck_assert_int_eq(v.n_visited, 2);
    ck_assert_int_eq(v.visited[1], 13);
    int32_t cells[3] = {20, 13, 6}; /* the trial's own list wins: a SUBGOAL was missed */
    feed_trial(1, HRL_TRIAL_T_PHASE_END, HRL_TRIAL_T_RESULT_FALL, 0, 3, cells);
    ck_assert_int_eq(v.n_visited, 3);
    ck_assert_int_eq(v.visited[2], 6);
    feed_subgoal(2, 0, 21); /* the next trial, its START missed */
    ck_assert_int_eq(v.visited_trial, 2);
    ck_assert_int_eq(v.n_visited, 1);
    ck_assert_int_eq(v.visited[0], 21);
}
END_TEST

START_TEST(alarms_name_estop_and_faults)
{
    char s[300];
    hrl_view_alarm(&v, 1000, s, sizeof s);
    ck_assert_str_eq(s, "");
    hrl_servo_status_t sv;
    memset(&sv, 0, sizeof sv);
    sv.safety = HRL_SERVO_STATUS_T_SAFE_ESTOP;
    int len = hrl_servo_status_t_encode(buf, 0, sizeof buf, &sv);
    ck_assert_int_eq(hrl_view_on_message(&v, "SERVO_STATUS", buf, len, 1000), 1);
    hrl_view_alarm(&v, 1000, s, sizeof s);
    ck_assert_str_eq(s, "E-STOP (servo)");
    hrl_can_status_t cn;
    memset(&cn, 0, sizeof cn);
    cn.state = HRL_CAN_STATUS_T_STATE_FAULT;
    cn.watchdog = HRL_CAN_STATUS_T_WD_ZERO;
    len = hrl_can_status_t_encode(buf, 0, sizeof buf, &cn);
    ck_assert_int_eq(hrl_view_on_message(&v, "CAN_STATUS", buf, len, 1000), 1);
    hrl_view_alarm(&v, 1000, s, sizeof s);
    ck_assert_ptr_nonnull(strstr(s, "CAN FAULT"));
    ck_assert_ptr_nonnull(strstr(s, "watchdog ZERO"));
    hrl_view_alarm(&v, 1000 + 3000000, s, sizeof s); /* 3 s later: both silent */
    ck_assert_ptr_nonnull(strstr(s, "SERVO_STATUS silent 3.0 s"));
}
END_TEST

START_TEST(can_status_fields_shown)
{
    /* issue 18's CAN_STATUS fields: the fault's cause, the id each motor replies on, the replies
     * lost and the frames dropped; distinct values so a mix-up shows */
    char s[300];
    hrl_view_can_text(&v, s, sizeof s);
    ck_assert_str_eq(s, "can --");
    hrl_can_status_t cn;
    memset(&cn, 0, sizeof cn);
    cn.state = HRL_CAN_STATUS_T_STATE_FAULT;
    cn.fault_cause = HRL_CAN_STATUS_T_FAULT_SILENT;
    cn.reply_id[0] = HRL_CAN_STATUS_T_REPLY_MASTER;
    cn.reply_id[1] = HRL_CAN_STATUS_T_REPLY_MOTOR;
    cn.lost_replies[0] = 4;
    cn.lost_replies[1] = 7;
    cn.tx_dropped = 9;
    int len = hrl_can_status_t_encode(buf, 0, sizeof buf, &cn);
    ck_assert_int_eq(hrl_view_on_message(&v, "CAN_STATUS", buf, len, 1000), 1);
    hrl_view_can_text(&v, s, sizeof s);
    ck_assert_str_eq(s, "can FAULT (silent)  reply-id master/motor  lost 4/7  tx-dropped 9");
    hrl_view_alarm(&v, 1000, s, sizeof s);
    ck_assert_ptr_nonnull(strstr(s, "CAN FAULT (silent)"));
    /* running: no cause shown */
    cn.state = HRL_CAN_STATUS_T_STATE_RUNNING;
    cn.fault_cause = HRL_CAN_STATUS_T_FAULT_NONE;
    cn.reply_id[1] = HRL_CAN_STATUS_T_REPLY_UNKNOWN;
    len = hrl_can_status_t_encode(buf, 0, sizeof buf, &cn);
    ck_assert_int_eq(hrl_view_on_message(&v, "CAN_STATUS", buf, len, 2000), 1);
    hrl_view_can_text(&v, s, sizeof s);
    ck_assert_str_eq(s, "can RUNNING  reply-id master/unknown  lost 4/7  tx-dropped 9");
}
END_TEST

START_TEST(bad_and_foreign_messages)
{
    ck_assert_int_eq(hrl_view_on_message(&v, "ROBOT_STATE", "xx", 2, 0), -1);
    ck_assert_int_eq(hrl_view_on_message(&v, "JOINT_COMMAND", buf, 8, 0), 0);
    ck_assert_int_eq(v.bad, 1);
    ck_assert_int_eq(v.messages, 0);
    double nan3[3] = {NAN, 0, 0};
    ck_assert_int_eq(feed_state(nan3, 0), -1);
    ck_assert_int_eq(v.have_state, 0);
}
END_TEST

/* A TRIAL whose n_cells claims more than the message holds is refused before LCM's decoder
 * allocates the claim (it would leak it: 100 such messages of 100 kB claims grew the heap by 10 MB,
 * a flood without bound); the same for one claiming a negative count. */
START_TEST(trial_with_a_false_length_allocates_nothing)
{
    uint8_t b[512];
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = 1;
    int len = hrl_trial_t_encode(b, 0, sizeof b, &t);
    ck_assert_int_gt(len, 0);
    const int at = len - 4; /* n_cells, no cells after it */
    struct mallinfo2 m0 = mallinfo2();
    for (int i = 0; i < 100; i++) {
        int32_t claim = 25000 + i; /* x 4 bytes: 100 kB, below the mmap threshold */
        b[at] = (uint8_t)(claim >> 24), b[at + 1] = (uint8_t)(claim >> 16);
        b[at + 2] = (uint8_t)(claim >> 8), b[at + 3] = (uint8_t)claim;
        ck_assert_int_eq(hrl_view_on_message(&v, "TRIAL", b, len, 1000), -1);
    }
    struct mallinfo2 m1 = mallinfo2();
    ck_assert_msg(m1.uordblks < m0.uordblks + 1000000, "heap grew by %zu bytes", m1.uordblks - m0.uordblks);
    b[at] = 0xff; /* negative */
    ck_assert_int_eq(hrl_view_on_message(&v, "TRIAL", b, len, 1000), -1);
}
END_TEST

static unsigned px(cairo_surface_t *s, double x, double y)
{
    cairo_surface_flush(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    int stride = cairo_image_surface_get_stride(s);
    return *(const uint32_t *)(d + (int)y * stride + 4 * (int)x) & 0xFFFFFF;
}

/* the head is drawn where the kinematics put it, nothing where its mirror image would be */
START_TEST(draws_the_head_where_the_kinematics_put_it)
{
    const double theta[3] = {20 * HRL_DEG, -30 * HRL_DEG, 0};
    hrl_report_stick_t st;
    hrl_report_stick(&robot, theta, 0.0, &st);
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 960, 600);
    cairo_t *cr = cairo_create(s);
    hrl_view_layout_t l;
    hrl_view_layout(&v, 960, 600, &l);
    const double hx = l.ankle_x + l.scale * st.chain[3][0], hy = l.ground_y - l.scale * st.chain[3][1];
    const double mx = l.ankle_x - l.scale * st.chain[3][0];
    ck_assert(mx > l.scene_x0 && hx < l.scene_x1);
    hrl_view_draw(&v, cr, 960, 600, 0);
    ck_assert_uint_eq(px(s, hx, hy), HRL_VIEW_BG); /* no state yet: no figure */
    ck_assert_int_eq(feed_state(theta, 0), 1);
    hrl_view_draw(&v, cr, 960, 600, 0);
    ck_assert_uint_eq(px(s, hx, hy), HRL_VIEW_HEAD);
    ck_assert_uint_eq(px(s, mx, hy), HRL_VIEW_BG);
    ck_assert_uint_eq(px(s, l.ankle_x, l.ground_y + 1), HRL_VIEW_GROUND);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    /* the text's font caches back, so that LeakSanitizer (make test-san) sees no leak */
    cairo_debug_reset_static_data();
    FcFini();
}
END_TEST

int main(void)
{
    Suite *s = suite_create("view");
    TCase *tc = tcase_create("view");
    tcase_add_checked_fixture(tc, setup, teardown);
    tcase_add_test(tc, results_counted_once_and_kept_in_order);
    tcase_add_test(tc, visited_cells_belong_to_this_trial);
    tcase_add_test(tc, alarms_name_estop_and_faults);
    tcase_add_test(tc, can_status_fields_shown);
    tcase_add_test(tc, bad_and_foreign_messages);
    tcase_add_test(tc, trial_with_a_false_length_allocates_nothing);
    tcase_add_test(tc, draws_the_head_where_the_kinematics_put_it);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
