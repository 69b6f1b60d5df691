/* The virtual CAN robot's firmware behaviour, frame by frame: modes, set-zero only while disabled,
 * the PD + feed-forward law and its clamp, gear and sign, the lockstep of plant steps to bus cycles,
 * the motors' own CAN timeout, the pitch frame, reply forms and bad frames. */
#include <check.h>
#include <math.h>
#include <string.h>

#include "sim/vcan/vcan.h"

typedef struct {
    double th[3], thd[3];
    int steps;
    double tau[2];
    double knee_per_step; /* rad the knee moves in each step */
    int placed;
} plant_t;

static int p_step(void *c, const double tau[2])
{
    plant_t *p = c;
    p->steps++;
    p->tau[0] = tau[0];
    p->tau[1] = tau[1];
    p->th[2] += p->knee_per_step; /* a plant that moves: replies must tell the state before it */
    return 0;
}
static void p_read(void *c, double th[3], double thd[3])
{
    plant_t *p = c;
    memcpy(th, p->th, sizeof p->th);
    memcpy(thd, p->thd, sizeof p->thd);
}

static plant_t P;
static hrl_vcan_t V;
static hrl_vcan_params_t VP;
static int64_t NOW;

static void setup(void)
{
    memset(&P, 0, sizeof P);
    hrl_vcan_params_default(&VP);
    VP.bus.motor[1].gear = 2.0;
    VP.bus.motor[1].sign = -1.0;
    NOW = 1000000;
    P.th[0] = 0.3;
    P.thd[0] = -0.2;
    hrl_vcan_init(&V, &VP, (hrl_vcan_plant_t){&P, p_step, p_read, NULL}, NOW);
}

static void frame(int id, const uint8_t *d, int len)
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = (canid_t)id;
    f.can_dlc = (uint8_t)len;
    memcpy(f.data, d, (size_t)len);
    hrl_vcan_on_frame(&V, &f, NOW);
}

static void special(int j, hrl_mit_special_t s)
{
    uint8_t b[8];
    hrl_mit_encode_special(s, b);
    frame(VP.bus.motor[j].id, b, 8);
}

static hrl_mit_cmd_t command(int j, hrl_mit_cmd_t c)
{
    uint8_t b[8];
    hrl_mit_encode_cmd(&VP.bus.motor[j].range, &c, b);
    frame(VP.bus.motor[j].id, b, 8);
    hrl_mit_cmd_t back;
    hrl_mit_decode_cmd(&VP.bus.motor[j].range, b, 8, &back);
    return back; /* what the motor actually got, after quantisation */
}

/* pops frames; returns how many, the last reply of motor id `want` in *r */
static int drain(int want, hrl_mit_reply_t *r, double *pitch)
{
    struct can_frame f;
    int n = 0;
    while (hrl_vcan_take_frame(&V, &f)) {
        n++;
        if ((int)f.can_id == VP.bus.master_id && f.data[0] == want && r)
            ck_assert_int_eq(hrl_mit_decode_reply(&VP.bus.motor[want - 1].range, f.data, f.can_dlc, r), 0);
        if ((int)f.can_id == VP.bus.pitch.id && pitch)
            *pitch = hrl_can_signal_decode(&VP.bus.pitch.pitch, f.data) * M_PI / 180;
    }
    return n;
}

START_TEST(disabled_motor_answers_and_ignores)
{
    P.th[1] = 0.5;
    command(0, (hrl_mit_cmd_t){.t = 10});
    hrl_mit_reply_t r;
    ck_assert_int_eq(drain(1, &r, NULL), 1);
    ck_assert_int_eq(P.steps, 0);
    ck_assert_double_eq_tol(r.p, 0.5, 25.0 / 65535);
    ck_assert(r.extended && r.error == 0);
    ck_assert_double_eq_tol(r.temp_c, VP.temp_c, 1.0);
}
END_TEST

START_TEST(set_zero_only_while_disabled)
{
    P.th[1] = 0.7;
    special(0, HRL_MIT_ZERO);
    hrl_mit_reply_t r;
    drain(1, &r, NULL);
    ck_assert_double_eq_tol(r.p, 0.0, 25.0 / 65535);
    special(0, HRL_MIT_ENTER);
    P.th[1] = 1.0;
    special(0, HRL_MIT_ZERO); /* ignored in motor mode */
    drain(1, &r, NULL);
    ck_assert_double_eq_tol(r.p, 0.3, 25.0 / 65535);
}
END_TEST

START_TEST(law_clamp_gear_sign_and_lockstep)
{
    special(0, HRL_MIT_ENTER);
    special(1, HRL_MIT_ENTER);
    drain(0, NULL, NULL);
    P.th[1] = 0.5;
    P.thd[1] = 0.2;
    P.th[2] = 0.1;  /* knee: motor = gear * sign * joint = -0.2 */
    P.thd[2] = 0.0;
    hrl_mit_cmd_t c0 = command(0, (hrl_mit_cmd_t){.p = 1.0, .v = 0.0, .kp = 10, .kd = 0.5, .t = 2.0});
    ck_assert_int_eq(P.steps, 0); /* the knee has no command yet */
    hrl_mit_cmd_t c1 = command(1, (hrl_mit_cmd_t){.p = 0, .v = 0, .kp = 0, .kd = 0, .t = 30});
    ck_assert_int_eq(P.steps, 1);
    double t0 = c0.kp * (c0.p - 0.5) + c0.kd * (c0.v - 0.2) + c0.t; /* about 6.9 */
    ck_assert_double_eq_tol(P.tau[0], t0, 1e-3);
    ck_assert_double_eq_tol(P.tau[1], -1.0 * 2.0 * 25.0, 1e-9); /* clamped to t_max, then gear, sign */
    ck_assert(c1.t > 25.0 - 1e-9);
    hrl_mit_reply_t r;
    double pitch = NAN;
    ck_assert_int_eq(drain(2, &r, &pitch), 3); /* pitch, then the two replies */
    ck_assert_double_eq_tol(pitch, 0.3, 0.01 * M_PI / 180);
}
END_TEST

/* As the MIT firmware: a reply is packed before the new command acts. It reports the position the
 * command found and the torque applied until then, not the step the command makes. */
START_TEST(reply_packed_before_the_command_acts)
{
    special(0, HRL_MIT_ENTER);
    special(1, HRL_MIT_ENTER);
    drain(0, NULL, NULL);
    P.th[2] = 0.1; /* knee: motor = gear * sign * joint = -0.2 */
    P.knee_per_step = 0.05;
    command(0, (hrl_mit_cmd_t){.t = 3});
    command(1, (hrl_mit_cmd_t){.t = 30});
    ck_assert_int_eq(P.steps, 1);
    ck_assert_double_eq_tol(P.th[2], 0.15, 1e-12); /* the plant has moved on */
    hrl_mit_reply_t r;
    ck_assert_int_eq(drain(2, &r, NULL), 3);
    ck_assert_double_eq_tol(r.p, -0.2, 25.0 / 65535); /* where the command found it */
    ck_assert_double_eq_tol(r.t, 0.0, 50.0 / 4095);    /* nothing applied before it */
    NOW += 1000;
    command(0, (hrl_mit_cmd_t){.t = 3});
    command(1, (hrl_mit_cmd_t){.t = 0});
    ck_assert_int_eq(drain(2, &r, NULL), 3);
    ck_assert_double_eq_tol(r.p, -0.3, 25.0 / 65535);
    ck_assert_double_eq_tol(r.t, 25.0, 1e-9); /* the last command's torque, clamped */
    ck_assert_int_eq(drain(1, &r, NULL), 0);
}
END_TEST

static int p_place(void *c)
{
    ((plant_t *)c)->placed++;
    return 0;
}

START_TEST(control_place)
{
    char err[256];
    /* a plant that cannot be placed says so */
    ck_assert_int_eq(hrl_vcan_control(&V, "place", err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "place"));
    hrl_vcan_init(&V, &VP, (hrl_vcan_plant_t){&P, p_step, p_read, p_place}, NOW);
    ck_assert_int_eq(hrl_vcan_control(&V, "place", err, sizeof err), 0);
    ck_assert_int_eq(hrl_vcan_control(&V, "  place ", err, sizeof err), 0);
    ck_assert_int_eq(hrl_vcan_control(&V, "placed", err, sizeof err), -1);
    ck_assert_int_eq(hrl_vcan_control(&V, "place 1", err, sizeof err), -1);
    ck_assert_int_eq(P.placed, 2);
    ck_assert_int_eq(V.placed, 2);
}
END_TEST

START_TEST(own_timeout_zeroes_and_frees_the_cycle)
{
    special(0, HRL_MIT_ENTER);
    special(1, HRL_MIT_ENTER);
    command(0, (hrl_mit_cmd_t){.t = 5});
    command(1, (hrl_mit_cmd_t){.t = 5});
    ck_assert_int_eq(P.steps, 1);
    /* only the hip is commanded now: the knee holds the cycle for half its timeout */
    int64_t t0 = NOW;
    NOW += 1000;
    command(0, (hrl_mit_cmd_t){.t = 4});
    int64_t t1 = NOW;
    hrl_vcan_poll(&V, t1 + VP.can_timeout_us / 2 - 1);
    ck_assert_int_eq(P.steps, 1);
    hrl_vcan_poll(&V, t1 + VP.can_timeout_us / 2);
    ck_assert_int_eq(P.steps, 2);
    ck_assert_double_eq_tol(P.tau[0], 4.0, 0.02);
    ck_assert_double_eq_tol(P.tau[1], -2.0 * 5.0, 0.05); /* the knee's last command, still live */
    /* then the knee's own timeout zeroes its command; the hip's, younger, holds */
    hrl_vcan_poll(&V, t0 + VP.can_timeout_us);
    ck_assert_int_eq(V.timeouts, 1);
    ck_assert(V.m[1].cmd.t == 0.0 && V.m[0].cmd.t != 0.0);
    command(0, (hrl_mit_cmd_t){.t = 4});
    hrl_vcan_poll(&V, t0 + VP.can_timeout_us + VP.can_timeout_us / 2);
    ck_assert_int_eq(P.steps, 3);
    ck_assert_double_eq_tol(P.tau[1], 0.0, 1e-12);
}
END_TEST

START_TEST(exit_motor_mode_goes_limp)
{
    special(0, HRL_MIT_ENTER);
    special(1, HRL_MIT_ENTER);
    command(0, (hrl_mit_cmd_t){.t = 5});
    special(1, HRL_MIT_EXIT); /* the knee leaves: the hip's command completes the cycle alone */
    ck_assert_int_eq(P.steps, 1);
    ck_assert_double_eq_tol(P.tau[1], 0.0, 1e-12);
    command(0, (hrl_mit_cmd_t){.t = 5});
    ck_assert_int_eq(P.steps, 2);
}
END_TEST

START_TEST(short_replies_and_bad_frames)
{
    VP.extended_reply = false;
    hrl_vcan_init(&V, &VP, (hrl_vcan_plant_t){&P, p_step, p_read, NULL}, NOW);
    special(0, HRL_MIT_EXIT);
    struct can_frame f;
    ck_assert_int_eq(hrl_vcan_take_frame(&V, &f), 1);
    ck_assert_int_eq(f.can_dlc, 6);
    const uint8_t d[8] = {0};
    frame(VP.bus.motor[0].id, d, 7);
    frame(0x55, d, 8);
    ck_assert_int_eq(V.frames_bad, 2);
    ck_assert_int_eq(hrl_vcan_take_frame(&V, &f), 0);
}
END_TEST

START_TEST(pitch_on_its_own_clock)
{
    NOW += VP.pitch_idle_us;
    hrl_vcan_poll(&V, NOW);
    double pitch = NAN;
    ck_assert_int_eq(drain(0, NULL, &pitch), 1);
    ck_assert_double_eq_tol(pitch, 0.3, 0.01 * M_PI / 180);
    hrl_vcan_poll(&V, NOW + 1);
    ck_assert_int_eq(drain(0, NULL, NULL), 0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_vrobot");
    TCase *tc = tcase_create("firmware");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_add_test(tc, disabled_motor_answers_and_ignores);
    tcase_add_test(tc, set_zero_only_while_disabled);
    tcase_add_test(tc, law_clamp_gear_sign_and_lockstep);
    tcase_add_test(tc, reply_packed_before_the_command_acts);
    tcase_add_test(tc, control_place);
    tcase_add_test(tc, own_timeout_zeroes_and_frees_the_cycle);
    tcase_add_test(tc, exit_motor_mode_goes_limp);
    tcase_add_test(tc, short_replies_and_bad_frames);
    tcase_add_test(tc, pitch_on_its_own_clock);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
