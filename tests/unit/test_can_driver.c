/* The driver state machine over the socketpair transport, against the virtual CAN robot with a toy
 * plant: start-up, commands to frames, replies to ROBOT_STATE, the watchdog, e-stop, every fault,
 * the rejection of foreign commands (another session, a second publisher, stale), the e-stop taken
 * from anyone in every state, shutdown, and config checks. */
#include <check.h>

#include "op_scenario.h"
#include <linux/can/error.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/can_driver.h"
#include "drivers/can_probe.h"
#include "drivers/can_transport.h"
#include "sim/vcan/vcan.h"

/* ---- toy plant: two independent joints of inertia I, the pitch moving at a set rate ---------- */
typedef struct {
    double th[3], thd[3];
    double inertia;
    bool frozen; /* hold the joints where they are (a robot on a stand) */
    double pre_th[3], pre_thd[3]; /* before the last step: what the replies to it describe */
    int place_steps, place_left;  /* hrl-vrobot's `place`: a smooth path from rest to rest */
    double from[3], to[3];
} toy_t;

static int toy_step(void *c, const double tau[2])
{
    toy_t *t = c;
    const double dt = 0.001;
    memcpy(t->pre_th, t->th, sizeof t->th);
    memcpy(t->pre_thd, t->thd, sizeof t->thd);
    t->th[0] += t->thd[0] * dt;
    if (t->place_left > 0) { /* as hrl-vrobot's plant: s(f) = (1 - cos(pi f)) / 2 */
        t->place_left--;
        double f = 1.0 - (double)t->place_left / t->place_steps;
        double ds = 0.5 * M_PI * sin(M_PI * f) / (t->place_steps * dt);
        for (int i = 1; i < 3; i++) {
            double d = t->to[i] - t->from[i];
            t->th[i] = t->from[i] + d * 0.5 * (1.0 - cos(M_PI * f));
            t->thd[i] = t->place_left ? d * ds : 0.0;
        }
        return 0;
    }
    for (int j = 0; j < 2 && !t->frozen; j++) {
        t->thd[1 + j] += tau[j] / t->inertia * dt;
        t->th[1 + j] += t->thd[1 + j] * dt;
    }
    return 0;
}

static void toy_read(void *c, double th[3], double thd[3])
{
    toy_t *t = c;
    memcpy(th, t->th, sizeof t->th);
    memcpy(thd, t->thd, sizeof t->thd);
}

/* ---- the rig: driver <-socketpair-> virtual robot --------------------------------------------- */
typedef struct {
    hrl_can_cfg_t c;
    hrl_vcan_params_t vp;
    hrl_can_tp_t a, b; /* a: driver side, b: robot side */
    hrl_can_t d;
    hrl_vcan_t v;
    toy_t toy;
    int64_t now;
    hrl_robot_state_t st; /* last published */
    int32_t trial;        /* the numbers a clocked servo stamps on its commands */
    int64_t tick;
    int states;
    int frames_to_bus;
    struct can_frame log[256]; /* the driver's frames, in order */
    int nlog;
    int64_t hold_us;             /* the robot's frames reach the driver this late (a slow robot) */
    struct can_frame held[4096];
    int64_t held_due[4096];
    int nheld;
} rig_t;

static rig_t *R;

static void pump(rig_t *r)
{
    for (int moved = 1; moved;) {
        moved = 0;
        struct can_frame f;
        while (hrl_can_take_frame(&r->d, &f)) {
            int ok = hrl_can_tp_send(&r->a, &f);
            ck_assert_int_eq(ok, 1);
            hrl_can_sent(&r->d, ok == 1);
            if (r->nlog < 256) r->log[r->nlog++] = f;
            r->frames_to_bus++;
            moved = 1;
        }
        while (hrl_vcan_take_frame(&r->v, &f)) {
            if (r->hold_us > 0 && r->nheld < 4096) {
                r->held[r->nheld] = f;
                r->held_due[r->nheld++] = r->now + r->hold_us;
                continue;
            }
            ck_assert_int_eq(hrl_can_tp_send(&r->b, &f), 1);
            moved = 1;
        }
        int kept = 0;
        for (int k = 0; k < r->nheld; k++) {
            if (r->held_due[k] <= r->now) {
                ck_assert_int_eq(hrl_can_tp_send(&r->b, &r->held[k]), 1);
                moved = 1;
            } else {
                r->held[kept] = r->held[k];
                r->held_due[kept++] = r->held_due[k];
            }
        }
        r->nheld = kept;
        while (hrl_can_tp_recv(&r->b, &f) == 1) {
            hrl_vcan_on_frame(&r->v, &f, r->now);
            moved = 1;
        }
        while (hrl_can_tp_recv(&r->a, &f) == 1) {
            hrl_can_on_frame(&r->d, &f, r->now);
            moved = 1;
        }
        hrl_robot_state_t s;
        while (hrl_can_take_state(&r->d, &s)) {
            r->st = s;
            r->states++;
        }
    }
}

static void periods(rig_t *r, int n)
{
    for (int i = 0; i < n; i++) {
        r->now += r->c.period_us;
        hrl_can_tick(&r->d, r->now);
        hrl_vcan_poll(&r->v, r->now);
        pump(r);
    }
}

static void rig_start(rig_t *r)
{
    ck_assert_int_eq(hrl_can_tp_pair(&r->a, &r->b), 0);
    r->toy.inertia = 0.1;
    r->toy.th[0] = 1.2;
    r->toy.thd[0] = -0.5;
    r->toy.th[1] = -0.4;
    r->toy.th[2] = 0.3;
    r->now = 1000000;
    hrl_vcan_init(&r->v, &r->vp, (hrl_vcan_plant_t){&r->toy, toy_step, toy_read, NULL}, r->now);
    hrl_can_init(&r->d, &r->c, r->now); /* its first probes go out with the first pump */
}

static void setup(void)
{
    R = calloc(1, sizeof *R);
    hrl_can_cfg_default(&R->c);
    /* the knee motor geared 2:1 and mounted the other way round, so the sign and gear paths run */
    R->c.motor[1].gear = 2.0;
    R->c.motor[1].sign = -1.0;
    R->c.motor[1].offset = 0.1;
    R->c.armed = true; /* the rig is a first start (--armed); restart_waits_for_clear is not */
    hrl_vcan_params_default(&R->vp);
    R->vp.bus = R->c;
}

static void teardown(void)
{
    hrl_can_tp_close(&R->a);
    hrl_can_tp_close(&R->b);
    free(R);
}

static hrl_can_status_t status(rig_t *r)
{
    hrl_can_status_t s;
    hrl_can_status(&r->d, &s, r->now);
    return s;
}

/* the servo's next command (its own trial and tick) */
static int command(rig_t *r, double t0, double t1)
{
    hrl_joint_command_t c = {.utime = r->now, .tick = ++r->tick, .trial = r->trial,
                             .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE, .tau = {t0, t1},
                             .session = r->c.session};
    int ok = hrl_can_on_command(&r->d, &c, r->now);
    pump(r);
    return ok;
}

/* one bus period driven by the servo: a command, then the period clock */
static void run_commanded(rig_t *r, int n, double t0, double t1)
{
    for (int i = 0; i < n; i++) {
        ck_assert_int_eq(command(r, t0, t1), 1);
        periods(r, 1);
    }
}

static void start_running(rig_t *r)
{
    rig_start(r);
    /* the pitch sensor sends on its own clock: start-up ends with its first frame */
    for (int i = 0; i < 50 && r->d.state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(r, 1);
    ck_assert_int_eq(r->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
}

#define LSB_T(range) (((range).t_max - (range).t_min) / 4095.0)

/* ---- start-up -------------------------------------------------------------------------------- */

START_TEST(startup_waits_for_every_device)
{
    rig_start(R);
    R->v.m[1].silent = true; /* before the first frames: the knee never answers */
    periods(R, 200);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_WAIT_DEVICES);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode); /* no FC went out */
    ck_assert_int_eq(R->states, 0);
    ck_assert_int_eq(R->v.steps, 0);
    /* probes go out every probe_periods to the silent motor only */
    int64_t tx = R->d.frames_tx;
    periods(R, R->c.probe_periods);
    ck_assert_int_eq(R->d.frames_tx - tx, 1);
    R->v.m[1].silent = false;
    periods(R, R->c.probe_periods + 1);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
    ck_assert(R->v.m[0].motor_mode && R->v.m[1].motor_mode);
}
END_TEST

START_TEST(startup_waits_for_the_pitch_sensor)
{
    rig_start(R);
    R->v.pitch_silent = true;
    periods(R, 100);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_WAIT_DEVICES);
    ck_assert(!R->v.m[0].motor_mode);
    R->v.pitch_silent = false;
    periods(R, R->vp.pitch_idle_us / R->c.period_us + 2);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
}
END_TEST

START_TEST(zero_torque_polls_until_the_first_command)
{
    start_running(R);
    periods(R, 1); /* the period that sent FC polls nothing more */
    int s0 = R->states;
    int64_t steps = R->v.steps;
    periods(R, 500); /* far past every watchdog step: before the first command zero torque holds */
    ck_assert_int_eq(R->d.wd, HRL_CAN_STATUS_T_WD_ZERO);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
    ck_assert_int_eq(R->states - s0, 500);      /* one state per period */
    ck_assert_int_eq(R->v.steps - steps, 500);  /* one plant step per bus cycle */
    for (int j = 0; j < 2; j++) {
        ck_assert(fabs(R->v.m[j].cmd.t) <= LSB_T(R->c.motor[j].range));
        ck_assert(R->v.m[j].cmd.kp == 0.0 && R->v.m[j].cmd.kd == 0.0);
    }
    ck_assert_int_eq(R->st.fault, 0);
    ck_assert_int_eq(R->st.source, HRL_ROBOT_STATE_T_SOURCE_CAN);
}
END_TEST

/* ---- commands and state ---------------------------------------------------------------------- */

START_TEST(command_becomes_motor_frames)
{
    start_running(R);
    ck_assert_int_eq(command(R, 3.0, -4.0), 1);
    /* motor0: t = tau; motor1: t = sign * tau / gear = 2.0 */
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 3.0, LSB_T(R->c.motor[0].range));
    ck_assert_double_eq_tol(R->v.m[1].cmd.t, 2.0, LSB_T(R->c.motor[1].range));
    ck_assert(R->v.m[0].cmd.kp == 0 && R->v.m[0].cmd.kd == 0);
    /* clamp at tau_max */
    periods(R, 1);
    ck_assert_int_eq(command(R, 1000.0, -1000.0), 1);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, R->c.tau_max, LSB_T(R->c.motor[0].range));
    ck_assert_double_eq_tol(R->v.m[1].cmd.t, R->c.tau_max / 2, LSB_T(R->c.motor[1].range));
    /* damping mode: kd at the motor = kd / gear^2 */
    periods(R, 1);
    hrl_joint_command_t c = {.tick = ++R->tick, .mode = HRL_JOINT_COMMAND_T_MODE_DAMP, .kd = {2.0, 2.0}};
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 1);
    pump(R);
    ck_assert_double_eq_tol(R->v.m[0].cmd.kd, 2.0, 5.0 / 4095);
    ck_assert_double_eq_tol(R->v.m[1].cmd.kd, 0.5, 5.0 / 4095);
    ck_assert(fabs(R->v.m[1].cmd.t) <= LSB_T(R->c.motor[1].range));
}
END_TEST

START_TEST(nonfinite_and_bad_mode_rejected)
{
    start_running(R);
    int64_t tx = R->d.frames_tx;
    ck_assert_int_eq(command(R, NAN, 0.0), 0);
    ck_assert_int_eq(command(R, 0.0, INFINITY), 0);
    hrl_joint_command_t c = {.tick = ++R->tick, .mode = 7};
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 0);
    c.mode = HRL_JOINT_COMMAND_T_MODE_DAMP;
    c.kd[0] = -1.0;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 0);
    ck_assert_int_eq(R->d.frames_tx, tx);
    ck_assert_int_eq(status(R).rejected, 4);
}
END_TEST

START_TEST(state_matches_the_robot)
{
    start_running(R);
    run_commanded(R, 300, 0.5, -0.3);
    /* the motors pack their replies before the command acts: the state is the robot's before the
     * last step */
    double th[3], thd[3];
    memcpy(th, R->toy.pre_th, sizeof th);
    memcpy(thd, R->toy.pre_thd, sizeof thd);
    /* joints: quantisation of 16 bits over the motor's range, divided by its gear */
    ck_assert_double_eq_tol(R->st.theta[1], th[1], 25.0 / 65535 + 1e-9);
    ck_assert_double_eq_tol(R->st.theta[2], th[2], 25.0 / 65535 / 2 + 1e-9);
    ck_assert_double_eq_tol(R->st.theta[0], th[0], 0.01 * M_PI / 180 / 2 + 1e-9);
    ck_assert_double_eq_tol(R->st.theta_dot[0], thd[0], 0.1 * M_PI / 180 / 2 + 1e-9);
    /* rates from the encoders, low-passed: the toy's constant acceleration leaves a small lag */
    ck_assert_double_eq_tol(R->st.theta_dot[1], thd[1], 0.05 * fabs(thd[1]) + 0.4);
    ck_assert_double_eq_tol(R->st.theta_dot[2], thd[2], 0.05 * fabs(thd[2]) + 0.4);
    ck_assert(fabs(thd[1]) > 1.0); /* the joints did move */
    /* torque the motors report, at the joint */
    ck_assert_double_eq_tol(R->st.tau[0], 0.5, 2 * LSB_T(R->c.motor[0].range));
    ck_assert_double_eq_tol(R->st.tau[1], -0.3, 2 * 2 * LSB_T(R->c.motor[1].range));
    ck_assert_int_eq(R->st.source, HRL_ROBOT_STATE_T_SOURCE_CAN);
}
END_TEST

START_TEST(rates_follow_a_constant_velocity)
{
    R->c.rate_cutoff_hz = 50;
    R->vp.bus = R->c;
    start_running(R);
    R->toy.frozen = true;
    for (int i = 0; i < 400; i++) {
        R->toy.th[1] += 2.0 * 0.001; /* 2 rad/s on the hip, -1 rad/s on the knee */
        R->toy.th[2] -= 1.0 * 0.001;
        run_commanded(R, 1, 0, 0);
    }
    ck_assert_double_eq_tol(R->st.theta_dot[1], 2.0, 0.4);
    ck_assert_double_eq_tol(R->st.theta_dot[2], -1.0, 0.4);
}
END_TEST

START_TEST(position_tracks_turns)
{
    start_running(R);
    R->toy.frozen = true;
    R->toy.th[1] = 12.0;
    run_commanded(R, 1, 0, 0);
    for (int i = 0; i < 60; i++) { /* 12 -> 15 rad: past the motor's +12.5 */
        R->toy.th[1] += 0.05;
        run_commanded(R, 1, 0, 0);
    }
    ck_assert_double_eq_tol(R->st.theta[1], 15.0, 1e-3);
    for (int i = 0; i < 120; i++) {
        R->toy.th[1] -= 0.05;
        run_commanded(R, 1, 0, 0);
    }
    ck_assert_double_eq_tol(R->st.theta[1], 9.0, 1e-3);
}
END_TEST

START_TEST(foreign_stale_and_duplicate_commands_rejected)
{
    start_running(R);
    run_commanded(R, 10, 1.0, 1.0);
    R->trial = 2;
    int64_t tick = ++R->tick;
    hrl_joint_command_t c = {.tick = tick, .trial = R->trial, .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE,
                             .tau = {5.0, 5.0}};
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 1);
    /* a second publisher repeating the servo's numbers: a duplicate */
    c.tau[0] = -5.0;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 0);
    /* an older tick of this trial, an earlier trial, negative numbers */
    c.tick = tick - 1;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 0);
    c.tick = tick + 50;
    c.trial = 1;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 0);
    c.trial = -1;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 0);
    pump(R);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 5.0, LSB_T(R->c.motor[0].range)); /* the first won */
    /* the state read after a command carries that command's trial and tick */
    periods(R, 1);
    ck_assert_int_eq(R->st.trial, 2);
    ck_assert_int_eq(R->st.tick, tick);
    /* the next trial, its tick from 0 again: newer */
    R->trial = 3;
    R->tick = 0;
    c.trial = 3;
    c.tick = 0;
    c.tau[0] = 4.0;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 1);
    periods(R, 1);
    ck_assert_int_eq(R->st.trial, 3);
    ck_assert_int_eq(R->st.tick, 0);
    ck_assert_int_eq(status(R).rejected, 4);
    /* once the watchdog has left OK, a restarted servo (trial 0, tick 0) takes over */
    periods(R, R->c.wd_zero_periods + 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_ZERO);
    c.trial = 0;
    c.tick = 0;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_OK);
    periods(R, 1);
    ck_assert_int_eq(R->st.trial, 0);
}
END_TEST

/* ---- watchdog ---------------------------------------------------------------------------------- */

START_TEST(watchdog_zero_damp_disable)
{
    R->c.wd_zero_periods = 5;
    R->c.wd_damp_periods = 20;
    R->c.wd_disable_periods = 30;
    start_running(R);
    run_commanded(R, 20, 4.0, 4.0);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_OK);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 4.0, LSB_T(R->c.motor[0].range));
    /* the servo goes quiet (run_commanded's last period already counts) */
    periods(R, 3);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_OK);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 4.0, LSB_T(R->c.motor[0].range));
    periods(R, 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_ZERO);
    ck_assert(fabs(R->v.m[0].cmd.t) <= LSB_T(R->c.motor[0].range));
    ck_assert(fabs(R->v.m[1].cmd.t) <= LSB_T(R->c.motor[1].range));
    ck_assert(R->v.m[0].cmd.kd == 0.0);
    ck_assert_int_eq(status(R).cmd_age_us, 5 * R->c.period_us);
    periods(R, 19);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_ZERO);
    periods(R, 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DAMP);
    ck_assert_double_eq_tol(R->v.m[0].cmd.kd, R->c.damp_kd, 5.0 / 4095);
    ck_assert_double_eq_tol(R->v.m[1].cmd.kd, R->c.damp_kd / 4, 5.0 / 4095);
    ck_assert(fabs(R->v.m[0].cmd.t) <= LSB_T(R->c.motor[0].range));
    periods(R, 30);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DISABLED);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_SAFE);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    /* disabled: nothing more is sent, commands are refused until the operator re-arms */
    int64_t tx = R->d.frames_tx;
    periods(R, 50);
    ck_assert_int_eq(R->d.frames_tx, tx);
    ck_assert_int_eq(command(R, 1.0, 1.0), 0);
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_RESUME, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    pump(R);
    ck_assert(R->v.m[0].motor_mode && R->v.m[1].motor_mode);
    periods(R, 2);
    ck_assert_int_eq(command(R, 1.0, 1.0), 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_OK);
}
END_TEST

START_TEST(watchdog_recovers_on_a_fresh_command)
{
    start_running(R);
    run_commanded(R, 10, 2.0, 2.0);
    periods(R, R->c.wd_zero_periods + 3);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_ZERO);
    /* the driver kept polling, so there is a recent state to answer */
    ck_assert_int_eq(command(R, 2.0, 2.0), 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_OK);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 2.0, LSB_T(R->c.motor[0].range));
}
END_TEST

START_TEST(late_ticks_do_not_shorten_timeouts)
{
    start_running(R);
    run_commanded(R, 10, 2.0, 2.0);
    /* the process stalled: its late periods run back to back at one instant */
    R->now += R->c.period_us;
    for (int i = 0; i < 3 * R->c.wd_zero_periods; i++) hrl_can_tick(&R->d, R->now);
    pump(R);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_OK);
    /* a robot that has not answered yet is not flooded with polls, nor called silent early */
    R->v.m[0].silent = R->v.m[1].silent = true;
    periods(R, R->c.wd_zero_periods);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_ZERO);
    int64_t tx = R->d.frames_tx;
    R->now += R->c.period_us;
    for (int i = 0; i < 3 * R->c.reply_timeout_periods; i++) hrl_can_tick(&R->d, R->now);
    pump(R);
    ck_assert_int_le(R->d.frames_tx - tx, 2);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    periods(R, R->c.reply_timeout_periods);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
}
END_TEST

START_TEST(estop_goes_straight_to_zero)
{
    start_running(R);
    run_commanded(R, 10, 6.0, 6.0);
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_ESTOP, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    pump(R); /* no period passes: the zero frames go out at once */
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_ESTOP);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_ZERO);
    ck_assert(fabs(R->v.m[0].cmd.t) <= LSB_T(R->c.motor[0].range));
    ck_assert_int_eq(command(R, 6.0, 6.0), 0);
    periods(R, R->c.wd_damp_periods);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DAMP);
    ck_assert_int_eq(R->st.fault, HRL_CAN_STATUS_T_STATE_ESTOP);
    /* RESUME does not lift an e-stop; CLEAR does */
    op.command = HRL_OPERATOR_T_CMD_RESUME;
    hrl_can_on_operator(&R->d, &op, R->now);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_ESTOP);
    op.command = HRL_OPERATOR_T_CMD_CLEAR;
    hrl_can_on_operator(&R->d, &op, R->now);
    periods(R, 1);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    ck_assert_int_eq(command(R, 1.0, 1.0), 1);
}
END_TEST

START_TEST(estop_during_startup_holds_motor_mode)
{
    rig_start(R);
    R->v.m[0].silent = true;
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_ESTOP, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    R->v.m[0].silent = false;
    periods(R, 3 * R->c.probe_periods);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_ESTOP);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    op.command = HRL_OPERATOR_T_CMD_CLEAR;
    hrl_can_on_operator(&R->d, &op, R->now);
    pump(R);
    ck_assert(R->v.m[0].motor_mode && R->v.m[1].motor_mode);
}
END_TEST

/* ---- faults ------------------------------------------------------------------------------------ */

START_TEST(silent_motor_is_a_fault)
{
    start_running(R);
    run_commanded(R, 10, 3.0, 3.0);
    R->v.m[0].silent = true;
    int i = 0;
    for (; i < 100 && status(R).state == HRL_CAN_STATUS_T_STATE_RUNNING; i++) {
        command(R, 3.0, 3.0);
        periods(R, 1);
    }
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    /* more than max_lost_replies lost in a row, or reply_timeout_periods of silence: the earlier */
    int limit = R->c.max_lost_replies + 1 < R->c.reply_timeout_periods ? R->c.max_lost_replies + 1
                                                                         : R->c.reply_timeout_periods;
    ck_assert_int_ge(i, limit - 1);
    ck_assert_int_le(i, limit + 1);
    ck_assert_int_eq(status(R).motor_ok[0], 0);
    ck_assert_int_eq(status(R).motor_ok[1], 1);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_SILENT);
    /* the motor still listening is driven to zero, then damped */
    ck_assert(fabs(R->v.m[1].cmd.t) <= LSB_T(R->c.motor[1].range));
    ck_assert_int_eq(command(R, 3.0, 3.0), 0);
    periods(R, R->c.wd_damp_periods + 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DAMP);
    ck_assert(R->v.m[1].cmd.kd > 0);
    /* CLEAR re-probes every device; the silent one holds start-up */
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_CLEAR, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    periods(R, 30);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_WAIT_DEVICES);
    R->v.m[0].silent = false;
    periods(R, R->c.probe_periods + 1);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
}
END_TEST

/* The watchdog's zero step must reach the motors still listening at once, not wait for the one
 * that stopped answering (it used to send nothing until the reply timeout, then damp). */
START_TEST(watchdog_zero_reaches_the_listening_motor_while_one_is_silent)
{
    R->c.max_lost_replies = R->c.reply_timeout_periods; /* the silence outlasts the zero step */
    start_running(R);
    run_commanded(R, 10, 3.0, 3.0);
    ck_assert(fabs(R->v.m[1].cmd.t) > 1.0);
    R->v.m[0].silent = true;
    command(R, 3.0, 3.0); /* the last command: the silent motor never answers it, so no new state */
    int nlog = R->nlog;
    periods(R, R->c.wd_zero_periods + 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_ZERO);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING); /* no fault yet */
    ck_assert(fabs(R->v.m[1].cmd.t) <= LSB_T(R->c.motor[1].range) && R->v.m[1].cmd.kd == 0);
    int zero = 0;
    for (int i = nlog; i < R->nlog; i++) {
        hrl_mit_cmd_t c;
        if (hrl_mit_decode_special(R->log[i].data, 8) == HRL_MIT_NONE &&
            hrl_mit_decode_cmd(&R->c.motor[1].range, R->log[i].data, 8, &c) == 0 &&
            (int)R->log[i].can_id == R->c.motor[1].id && fabs(c.t) <= LSB_T(R->c.motor[1].range))
            zero++;
    }
    ck_assert_int_eq(zero, 1); /* once: the step, not a poll every period to a silent robot */
    /* the damp step goes out at its time as well */
    periods(R, R->c.wd_damp_periods);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DAMP);
    ck_assert(R->v.m[1].cmd.kd > 0);
}
END_TEST

START_TEST(motor_error_code_is_a_fault)
{
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    R->v.m[1].error = HRL_MIT_ERR_OVER_CURRENT;
    run_commanded(R, 1, 1.0, 1.0);
    hrl_can_status_t s = status(R);
    ck_assert_int_eq(s.state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(s.motor_error[1], HRL_MIT_ERR_OVER_CURRENT);
    ck_assert_int_eq(s.motor_ok[1], 0);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_MOTOR_ERROR);
    ck_assert_double_eq_tol(s.motor_temp[0], R->vp.temp_c, 1.0);
    periods(R, 1);
    ck_assert(fabs(R->v.m[0].cmd.t) <= LSB_T(R->c.motor[0].range));
}
END_TEST

/* The operator confirms while the motor still reports its error: the re-probe sees it and the
 * driver stays in FAULT without entering motor mode (it used to enter it, then fault again). */
START_TEST(clear_while_a_motor_reports_an_error_stays_in_fault)
{
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    R->v.m[1].error = HRL_MIT_ERR_OVER_CURRENT;
    run_commanded(R, 1, 1.0, 1.0);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_CLEAR, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    int nlog = R->nlog;
    periods(R, 30);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DISABLED);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_MOTOR_ERROR);
    ck_assert_int_eq(status(R).motor_error[1], HRL_MIT_ERR_OVER_CURRENT);
    for (int i = nlog; i < R->nlog; i++) ck_assert(hrl_mit_decode_special(R->log[i].data, 8) != HRL_MIT_ENTER);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    ck_assert_int_eq(command(R, 1.0, 1.0), 0);
    /* the motor is well again and the operator confirms: running */
    R->v.m[1].error = HRL_MIT_ERR_NONE;
    hrl_can_on_operator(&R->d, &op, R->now);
    for (int i = 0; i < 50 && status(R).state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    ck_assert(R->v.m[0].motor_mode && R->v.m[1].motor_mode);
}
END_TEST

START_TEST(over_temperature_is_a_fault)
{
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    R->v.p.temp_c = R->c.temp_max_c + 5;
    run_commanded(R, 1, 1.0, 1.0);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_OVER_TEMP);
}
END_TEST

START_TEST(pitch_sensor_loss_is_a_fault)
{
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    R->v.pitch_silent = true;
    int i = 0;
    for (; i < 200 && status(R).state == HRL_CAN_STATUS_T_STATE_RUNNING; i++) run_commanded(R, 1, 1.0, 1.0);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_PITCH);
    ck_assert_int_ge(i, R->c.pitch.timeout_periods - 2);
}
END_TEST

static void inject(rig_t *r, canid_t id, int dlc, const uint8_t *data)
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id;
    f.can_dlc = (uint8_t)dlc;
    if (data) memcpy(f.data, data, (size_t)(dlc > 8 ? 8 : dlc));
    ck_assert_int_eq(hrl_can_tp_send(&r->b, &f), 1);
    pump(r);
}

START_TEST(error_frames_bus_off_and_restart)
{
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    inject(R, CAN_ERR_FLAG | CAN_ERR_CRTL, 8, NULL);
    inject(R, CAN_ERR_FLAG | CAN_ERR_ACK, 8, NULL);
    ck_assert_int_eq(status(R).error_frames, 2);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    inject(R, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, NULL);
    hrl_can_status_t s = status(R);
    ck_assert_int_eq(s.state, HRL_CAN_STATUS_T_STATE_BUS_OFF);
    ck_assert_int_eq(s.bus_off_count, 1);
    ck_assert_int_eq(R->st.tick, R->tick); /* the last state carries the last command's tick */
    int64_t tx = R->d.frames_tx;
    ck_assert_int_eq(command(R, 1.0, 1.0), 0);
    periods(R, 100);
    ck_assert_int_eq(R->d.frames_tx, tx); /* nothing is sent while bus-off */
    /* the motors' own timeout zeroed their commands meanwhile */
    ck_assert(R->v.m[0].cmd.t == 0.0 && R->v.timeouts >= 1);
    /* the controller's restart is not the operator's confirmation: motors out of motor mode, FAULT */
    int nlog = R->nlog;
    inject(R, CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8, NULL);
    periods(R, 50);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DISABLED);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_BUS_OFF);
    /* zero torque to each motor, then FD to each (issue 18 item 7: before, FD alone) */
    ck_assert_int_eq(R->nlog - nlog, 2 * HRL_CAN_MOTORS);
    for (int i = nlog; i < R->nlog; i++)
        ck_assert((hrl_mit_decode_special(R->log[i].data, 8) == HRL_MIT_EXIT) == (i >= nlog + HRL_CAN_MOTORS));
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    ck_assert_int_eq(command(R, 1.0, 1.0), 0);
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_CLEAR, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    for (int i = 0; i < 50 && status(R).state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    ck_assert_int_eq(status(R).bus_off_count, 1);
    ck_assert_int_eq(status(R).error_frames, 4);
}
END_TEST

START_TEST(bad_frames_counted)
{
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    const uint8_t d[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    inject(R, 0x123, 8, d);                           /* unknown id */
    inject(R, (canid_t)R->c.pitch.id, 3, d);          /* pitch of the wrong length */
    inject(R, (canid_t)R->c.master_id, 7, d);         /* reply of the wrong length */
    uint8_t other[6] = {9, 0, 0, 0, 0, 0};
    inject(R, (canid_t)R->c.master_id, 6, other);     /* reply from a motor nobody configured */
    inject(R, CAN_EFF_FLAG | 0x10, 8, d);             /* extended id */
    inject(R, CAN_RTR_FLAG | (canid_t)R->c.pitch.id, 0, NULL); /* remote frame */
    ck_assert_int_eq(status(R).frames_bad, 6);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    /* a motor answering with a short frame misses its replies: the timeout turns it into a fault */
    R->v.m[1].short_reply = true;
    int accepted = 0;
    for (int i = 0; i < 2 * R->c.reply_timeout_periods; i++) {
        accepted += command(R, 1.0, 1.0);
        periods(R, 1);
    }
    /* the servo's commands are taken until the motor's silence is a fault, none after */
    ck_assert_int_ge(accepted, R->c.max_lost_replies);
    ck_assert_int_lt(accepted, 2 * R->c.reply_timeout_periods);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(command(R, 1.0, 1.0), 0);
    ck_assert_int_ge(status(R).frames_bad, 7);
}
END_TEST

START_TEST(random_frames_crash_nothing)
{
    start_running(R);
    srand(7);
    for (int i = 0; i < 20000; i++) {
        struct can_frame f;
        memset(&f, 0, sizeof f);
        f.can_id = (canid_t)rand();
        if (i % 3 == 0) f.can_id &= CAN_SFF_MASK; /* also plausible ids */
        f.can_dlc = (uint8_t)(rand() % 16);
        for (int k = 0; k < 8; k++) f.data[k] = (uint8_t)rand();
        hrl_can_on_frame(&R->d, &f, R->now);
        if (i % 50 == 0) hrl_can_tick(&R->d, R->now += 1000);
        struct can_frame o;
        while (hrl_can_take_frame(&R->d, &o)) hrl_can_sent(&R->d, true);
        hrl_robot_state_t s;
        while (hrl_can_take_state(&R->d, &s)) {
            ck_assert(!isnan(s.theta[1]));
        }
    }
    ck_assert_int_gt(status(R).frames_bad, 0);
}
END_TEST

/* ---- shutdown ---------------------------------------------------------------------------------- */

START_TEST(shutdown_zero_then_exit)
{
    start_running(R);
    run_commanded(R, 10, 5.0, 5.0);
    R->nlog = 0;
    hrl_can_shutdown(&R->d);
    pump(R);
    ck_assert_int_eq(R->nlog, 4);
    for (int j = 0; j < 2; j++) {
        hrl_mit_cmd_t c;
        ck_assert_int_eq((int)R->log[j].can_id, R->c.motor[j].id);
        ck_assert_int_eq(hrl_mit_decode_cmd(&R->c.motor[j].range, R->log[j].data, 8, &c), 0);
        ck_assert(fabs(c.t) <= LSB_T(R->c.motor[j].range) && c.kp == 0 && c.kd == 0);
        ck_assert_int_eq((int)R->log[2 + j].can_id, R->c.motor[j].id);
        ck_assert_int_eq(hrl_mit_decode_special(R->log[2 + j].data, 8), HRL_MIT_EXIT);
    }
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    ck_assert_int_eq(command(R, 1.0, 1.0), 0);
}
END_TEST

/* ---- config -------------------------------------------------------------------------------------- */

/* the motor model's ranges, explicitly, as config/can.ini carries them (there are no defaults) */
static hrl_cfg_t *cfg_with_ranges(void)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    static const char *const keys[] = {"p_min=-12.5", "p_max=12.5", "v_min=-50", "v_max=50", "kp_min=0",
                                       "kp_max=500", "kd_min=0", "kd_max=5", "t_min=-25", "t_max=25"};
    for (int j = 0; j < 2; j++)
        for (unsigned k = 0; k < sizeof keys / sizeof keys[0]; k++) {
            char a[64];
            snprintf(a, sizeof a, "motor%d.%s", j, keys[k]);
            ck_assert_int_eq(hrl_cfg_set(cfg, a), 0);
        }
    return cfg;
}

START_TEST(config_reads_and_checks)
{
    hrl_cfg_t *cfg = cfg_with_ranges();
    char err[256];
    hrl_can_cfg_t c;
    ck_assert_int_eq(hrl_cfg_set(cfg, "motor1.gear=6"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "motor1.sign=-1"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "pitch.pitch_order=big"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "pitch.id=0x21"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "motor0.offset_deg=90"), 0);
    ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), 0);
    ck_assert_double_eq(c.motor[1].gear, 6);
    ck_assert_double_eq(c.motor[1].sign, -1);
    ck_assert(c.pitch.pitch.big_endian);
    ck_assert_int_eq(c.pitch.id, 0x21);
    ck_assert_double_eq_tol(c.motor[0].offset, M_PI / 2, 1e-12);
    ck_assert_int_eq(c.reply_id, HRL_CAN_REPLY_AUTO); /* the default */
    static const char *const owned[] = {"can", "motor0", "motor1", "pitch", NULL};
    ck_assert_int_eq(hrl_cfg_finish(cfg, owned), 0);
    hrl_cfg_free(cfg);

    cfg = cfg_with_ranges();
    hrl_cfg_set(cfg, "motor1.id=1");
    ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "used twice"));
    hrl_cfg_free(cfg);

    cfg = cfg_with_ranges();
    hrl_cfg_set(cfg, "pitch.rate_start=3");
    ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "dlc"));
    hrl_cfg_free(cfg);

    cfg = cfg_with_ranges();
    hrl_cfg_set(cfg, "can.reply_id=motor");
    ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), 0);
    ck_assert_int_eq(c.reply_id, HRL_CAN_REPLY_MOTOR);
    hrl_cfg_free(cfg);

    cfg = cfg_with_ranges();
    hrl_cfg_set(cfg, "motor0.sign=2");
    ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "motor0.sign"));
    hrl_cfg_free(cfg);
}
END_TEST

START_TEST(pitch_without_rate_signal_is_differentiated)
{
    R->c.pitch.rate.length = 0;
    R->c.pitch.dlc = 2;
    R->vp.bus = R->c;
    start_running(R);
    run_commanded(R, 200, 0, 0);
    ck_assert_double_eq_tol(R->st.theta_dot[0], R->toy.thd[0], 0.05);
}
END_TEST

/* ---- the session token and the e-stop ------------------------------------------------------------ */

START_TEST(session_other_commands_never_reach_a_motor)
{
    R->c.session = 0x1234567890abcdefLL;
    start_running(R);
    run_commanded(R, 10, 1.0, 1.0);
    /* a replayed or second stack's command: current tick and trial, valid, only the session wrong */
    hrl_joint_command_t f = {.tick = R->tick + 1, .trial = R->trial,
                             .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE, .tau = {20.0, -20.0}};
    const int64_t others[] = {0, 1, 0x1234567890abcdeeLL, -0x1234567890abcdefLL, INT64_MAX};
    for (unsigned i = 0; i < sizeof others / sizeof others[0]; i++) {
        f.session = others[i];
        ck_assert_int_eq(hrl_can_on_command(&R->d, &f, R->now), 0);
    }
    pump(R);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 1.0, LSB_T(R->c.motor[0].range));
    ck_assert_int_eq(R->d.rejected_session, 5);
    ck_assert_int_eq(status(R).rejected, 5);
    /* it did not take the tick: the real command of that same state still goes out */
    ck_assert_int_eq(command(R, 2.0, 2.0), 1);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 2.0, LSB_T(R->c.motor[0].range));
    periods(R, 1);
    /* a replay alone, every period, feeds no watchdog and reaches no motor */
    f.session = 0;
    double worst = 0.0;
    for (int i = 0; i < R->c.wd_zero_periods + R->c.wd_damp_periods + 20; i++) {
        f.tick = ++R->tick;
        ck_assert_int_eq(hrl_can_on_command(&R->d, &f, R->now), 0);
        periods(R, 1);
        if (i >= R->c.wd_zero_periods) worst = fmax(worst, fabs(R->v.m[0].cmd.t));
    }
    ck_assert(worst <= LSB_T(R->c.motor[0].range));
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_DAMP);
    ck_assert_int_eq(R->d.rejected_session, 5 + R->c.wd_zero_periods + R->c.wd_damp_periods + 20);
    /* and the stack's own command takes over again at once */
    ck_assert_int_eq(command(R, 3.0, 3.0), 1);
    ck_assert_int_eq(status(R).watchdog, HRL_CAN_STATUS_T_WD_OK);
}
END_TEST

START_TEST(session_default_zero_obeys_only_zero)
{
    ck_assert_int_eq(R->c.session, 0);
    start_running(R);
    run_commanded(R, 3, 1.0, 1.0);
    hrl_joint_command_t f = {.tick = R->tick + 1, .trial = R->trial,
                             .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE, .tau = {5.0, 5.0},
                             .session = 42};
    ck_assert_int_eq(hrl_can_on_command(&R->d, &f, R->now), 0);
    f.session = 0;
    ck_assert_int_eq(hrl_can_on_command(&R->d, &f, R->now), 1);
    ck_assert_int_eq(R->d.rejected_session, 1);
}
END_TEST

static void estop_from_stranger(rig_t *r)
{
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_ESTOP, .seq = -7, .origin = (char *)"elsewhere:1"};
    hrl_can_on_operator(&r->d, &op, r->now);
    pump(r);
}

START_TEST(estop_from_anyone_in_every_state)
{
    R->c.session = 99;
    /* running: straight to zero, and the stack's own session cannot command past it */
    start_running(R);
    run_commanded(R, 5, 6.0, 6.0);
    estop_from_stranger(R);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_ESTOP);
    ck_assert(fabs(R->v.m[0].cmd.t) <= LSB_T(R->c.motor[0].range));
    for (int i = 0; i < 20; i++) {
        ck_assert_int_eq(command(R, 6.0, 6.0), 0);
        periods(R, 1);
        ck_assert(fabs(R->v.m[0].cmd.t) <= LSB_T(R->c.motor[0].range));
    }
    /* a fault: the flag latches; CLEAR must come before motor mode again */
    hrl_operator_t clr = {.command = HRL_OPERATOR_T_CMD_CLEAR, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &clr, R->now);
    periods(R, 2);
    ck_assert_int_eq(command(R, 1.0, 1.0), 1);
    R->v.m[1].silent = true;
    for (int i = 0; i < 100 && status(R).state == HRL_CAN_STATUS_T_STATE_RUNNING; i++) {
        command(R, 1.0, 1.0);
        periods(R, 1);
    }
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    estop_from_stranger(R);
    ck_assert(R->d.estop);
    R->v.m[1].silent = false;
    /* RESUME or START from anyone does not lift it */
    hrl_operator_t res = {.command = HRL_OPERATOR_T_CMD_RESUME, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &res, R->now);
    res.command = HRL_OPERATOR_T_CMD_START;
    hrl_can_on_operator(&R->d, &res, R->now);
    ck_assert(R->d.estop);
    ck_assert_int_eq(command(R, 6.0, 6.0), 0);
    /* bus-off: taken too, and after the controller's restart the devices answer but motor mode waits */
    hrl_can_on_operator(&R->d, &clr, R->now);
    for (int i = 0; i < 50 && status(R).state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    inject(R, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, NULL);
    estop_from_stranger(R);
    inject(R, CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8, NULL);
    periods(R, 3 * R->c.probe_periods);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_ESTOP);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    ck_assert_int_eq(command(R, 6.0, 6.0), 0);
    hrl_can_on_operator(&R->d, &clr, R->now);
    pump(R);
    ck_assert(R->v.m[0].motor_mode && R->v.m[1].motor_mode);
}
END_TEST

/* ---- reply identifiers (issue 18): bgkatz replies on the master id, CubeMars AK V1.x on the motor's
 * own; byte 0 names the motor either way -------------------------------------------------------------- */

/* the oracle for every pairing: the driver runs (or, for a mismatched pair, never enters motor
 * mode) and every state it publishes is the robot's within quantisation */
static void run_reply_pair(int drv, int bot, bool works)
{
    R->c.reply_id = drv;
    R->vp.bus = R->c;
    R->vp.reply_id = bot;
    rig_start(R);
    for (int i = 0; i < 100 && R->d.state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    if (!works) {
        ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_WAIT_DEVICES);
        ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
        ck_assert_int_gt(status(R).frames_bad, 0);
        return;
    }
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
    for (int i = 0; i < 100; i++) {
        ck_assert_int_eq(command(R, 0.5, -0.3), 1);
        periods(R, 1);
        ck_assert_double_eq_tol(R->st.theta[1], R->toy.pre_th[1], 25.0 / 65535 + 1e-9);
        ck_assert_double_eq_tol(R->st.theta[2], R->toy.pre_th[2], 25.0 / 65535 / 2 + 1e-9);
    }
    ck_assert_int_ge(R->states, 100);
    hrl_can_status_t s = status(R);
    for (int j = 0; j < HRL_CAN_MOTORS; j++)
        ck_assert_int_eq(s.reply_id[j], bot); /* which convention each motor was found to use */
}

START_TEST(reply_id_auto_learns_master)
{
    run_reply_pair(HRL_CAN_REPLY_AUTO, HRL_CAN_REPLY_MASTER, true);
}
END_TEST

START_TEST(reply_id_auto_learns_motor)
{
    run_reply_pair(HRL_CAN_REPLY_AUTO, HRL_CAN_REPLY_MOTOR, true);
}
END_TEST

START_TEST(reply_id_motor_takes_motor_replies)
{
    run_reply_pair(HRL_CAN_REPLY_MOTOR, HRL_CAN_REPLY_MOTOR, true);
}
END_TEST

START_TEST(reply_id_mismatch_never_enters_motor_mode)
{
    run_reply_pair(HRL_CAN_REPLY_MASTER, HRL_CAN_REPLY_MOTOR, false);
}
END_TEST

START_TEST(reply_id_mismatch_never_enters_motor_mode2)
{
    run_reply_pair(HRL_CAN_REPLY_MOTOR, HRL_CAN_REPLY_MASTER, false);
}
END_TEST

START_TEST(reply_on_motor_id_must_name_that_motor)
{
    R->c.reply_id = HRL_CAN_REPLY_MOTOR;
    R->vp.bus = R->c;
    R->vp.reply_id = HRL_CAN_REPLY_MOTOR;
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    int64_t bad = status(R).frames_bad;
    /* on motor 1's id but byte 0 names motor 2 (or another master's command frame): not a reply */
    uint8_t d[8] = {2, 0x80, 0, 0x80, 0x08, 0, 0x41, 0};
    inject(R, (canid_t)R->c.motor[0].id, 8, d);
    d[0] = 0x7F;
    inject(R, (canid_t)R->c.motor[0].id, 8, d);
    ck_assert_int_eq(status(R).frames_bad, bad + 2);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
}
END_TEST

/* ---- lost replies (issue 18): one missing reply must not stop the robot ----------------------------- */

/* A clocked servo: it commands once per new ROBOT_STATE, as hrl-servo does. Runs n periods; the
 * oracle, every period: the watchdog stays ok, every torque frame the driver sends carries the
 * servo's torque (no zero-torque frame), and every published rate is finite and the toy's
 * velocity (constant: no torque on a frozen-free toy with tau = 0 would still move it; here the
 * commanded torque is tiny against the inertia). Returns the commands the servo got to send. */
static int clocked_servo(rig_t *r, int n, double tau, double vel_tol)
{
    int sent = 0, seen = r->states - 1; /* the last state is still to be answered */
    for (int i = 0; i < n; i++) {
        if (r->states != seen) {
            seen = r->states;
            ck_assert_int_eq(command(r, tau, tau), 1);
            sent++;
        }
        r->nlog = 0;
        int before = r->states;
        periods(r, 1);
        ck_assert_int_eq(status(r).watchdog, HRL_CAN_STATUS_T_WD_OK);
        ck_assert_int_eq(status(r).state, HRL_CAN_STATUS_T_STATE_RUNNING);
        for (int k = 0; k < r->nlog; k++) {
            int j = (int)r->log[k].can_id == r->c.motor[0].id ? 0 : 1;
            hrl_mit_cmd_t c;
            ck_assert_int_eq(hrl_mit_decode_cmd(&r->c.motor[j].range, r->log[k].data, 8, &c), 0);
            double joint = r->c.motor[j].sign * c.t * r->c.motor[j].gear;
            ck_assert_double_eq_tol(joint, tau, 2 * r->c.motor[j].gear * LSB_T(r->c.motor[j].range));
        }
        if (r->states != before)
            for (int j = 1; j < 3; j++) {
                ck_assert(isfinite(r->st.theta_dot[j]));
                ck_assert_double_eq_tol(r->st.theta_dot[j], r->toy.pre_thd[j], vel_tol);
            }
    }
    return sent;
}

static void start_moving(rig_t *r)
{
    r->c.rate_cutoff_hz = 0; /* raw differences: the rate over the wrong interval shows at once */
    r->vp.bus = r->c;
    start_running(r);
    r->toy.inertia = 1e6; /* the joints coast at constant velocity */
    r->toy.thd[1] = 2.0;
    r->toy.thd[2] = -1.5;
    for (int i = 0; i < 5; i++) { /* the first differences */
        ck_assert_int_eq(command(r, 0.5, 0.5), 1);
        periods(r, 1);
    }
}

/* 16-bit encoder over 25 rad, differentiated over 1 ms: one LSB is 0.38 rad/s (0.19 at the geared
 * knee); two LSB of tolerance */
#define VEL_TOL (2 * 25.0 / 65535 / 0.001 + 1e-6)

START_TEST(lost_reply_keeps_the_robot_driven)
{
    R->c.max_lost_replies = 3;
    start_moving(R);
    for (int lost = 1; lost <= R->c.max_lost_replies; lost++)
        for (int j = 0; j < HRL_CAN_MOTORS; j++) {
            char line[64], err[128];
            snprintf(line, sizeof line, "motor %d drop %d", j, lost);
            ck_assert_int_eq(hrl_vcan_control(&R->v, line, err, sizeof err), 0);
            int sent = clocked_servo(R, 50, 0.5, VEL_TOL);
            /* the servo lost a period for each reply lost, no more */
            ck_assert_int_ge(sent, 50 - lost - 2);
        }
    hrl_can_status_t s = status(R);
    int want = R->c.max_lost_replies * (R->c.max_lost_replies + 1) / 2;
    ck_assert_int_eq(s.lost_replies[0], want);
    ck_assert_int_eq(s.lost_replies[1], want);
}
END_TEST

START_TEST(lost_replies_past_the_limit_are_a_fault)
{
    R->c.max_lost_replies = 2;
    start_moving(R);
    char err[128];
    ck_assert_int_eq(hrl_vcan_control(&R->v, "motor 1 drop 3", err, sizeof err), 0);
    int i = 0, seen = R->states - 1;
    for (; i < 50 && status(R).state == HRL_CAN_STATUS_T_STATE_RUNNING; i++) {
        if (R->states != seen) {
            seen = R->states;
            command(R, 0.5, 0.5);
        }
        periods(R, 1);
    }
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_SILENT);
    ck_assert_int_le(i, R->c.max_lost_replies + 2);
    ck_assert_int_eq(status(R).lost_replies[1], R->c.max_lost_replies + 1);
}
END_TEST

/* ---- a motor that resets mid-run (brown-out), and the pose at start-up (issue 18) -------------------- */

/* The oracle for every case: after the brown-out the driver is in FAULT with the reset as its cause
 * within a few periods, and from the fault on no frame carries torque (|t_ff| <= 1 LSB). */
static void reset_case(int j, double hip, double knee, double tau)
{
    teardown();
    setup();
    R->toy.frozen = true; /* the joints stay where they are put */
    rig_start(R);
    R->toy.th[1] = hip;
    R->toy.th[2] = knee;
    for (int i = 0; i < 50 && R->d.state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
    run_commanded(R, 20, tau, tau);
    char line[32], err[128];
    snprintf(line, sizeof line, "motor %d reset 1", j);
    ck_assert_int_eq(hrl_vcan_control(&R->v, line, err, sizeof err), 0);
    int i = 0;
    for (; i < 20 && R->d.state == HRL_CAN_STATUS_T_STATE_RUNNING; i++) {
        command(R, tau, tau);
        periods(R, 1);
    }
    ck_assert_msg(R->d.state == HRL_CAN_STATUS_T_STATE_FAULT, "motor %d hip %g knee %g tau %g: state %d",
                  j, hip, knee, tau, R->d.state);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_MOTOR_RESET);
    ck_assert_int_le(i, 5);
    R->nlog = 0;
    for (int k = 0; k < 100; k++) {
        command(R, tau, tau);
        periods(R, 1);
        for (int n = 0; n < R->nlog; n++) {
            int m = (int)R->log[n].can_id == R->c.motor[0].id ? 0 : 1;
            hrl_mit_cmd_t c;
            if (hrl_mit_decode_cmd(&R->c.motor[m].range, R->log[n].data, 8, &c) == 0)
                ck_assert(fabs(c.t) <= LSB_T(R->c.motor[m].range));
        }
        R->nlog = 0;
    }
}

START_TEST(motor_reset_is_a_fault)
{
    /* positions whose turn count the reset loses (a jump), and positions within the first rotor turn
     * (no jump: the torque the motor reports gives it away), with and without torque commanded */
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        reset_case(j, -0.4, 0.3, 0.0);
        reset_case(j, -0.4, 0.3, 3.0);
        reset_case(j, 1.9, -2.2, -2.0);
        reset_case(j, 0.3, -0.05, 3.0);  /* motor side 0.3 rad each: no jump */
        reset_case(j, 0.3, -0.05, -6.0);
    }
}
END_TEST

/* hrl-vrobot's `place` moves the robot back lying over 0.5 s: smooth, the motors as they were.
 * Neither it nor lost replies on the way nor torque commands that change every period are a reset. */
START_TEST(smooth_place_is_not_a_reset)
{
    start_running(R);
    R->toy.inertia = 1e6;
    for (int round = 0; round < 3; round++) {
        memcpy(R->toy.from, R->toy.th, sizeof R->toy.th);
        R->toy.to[1] = round % 2 ? -1.5 : 1.6;
        R->toy.to[2] = round % 2 ? 2.0 : -1.2;
        R->toy.place_steps = R->toy.place_left = 500;
        for (int i = 0; i < 600; i++) {
            if (i % 97 == 5) {
                char err[128];
                ck_assert_int_eq(hrl_vcan_control(&R->v, i % 2 ? "motor 0 drop 2" : "motor 1 drop 3", err,
                                                  sizeof err), 0);
            }
            double tau = 10.0 * sin(i * 0.7);
            command(R, tau, -tau);
            periods(R, 1);
            ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
        }
    }
    ck_assert_int_gt(status(R).lost_replies[1], 0);
}
END_TEST

START_TEST(startup_pose_out_of_bounds_never_enters_motor_mode)
{
    /* bounds for a lying robot; the hip reads 90 deg (a motor that lost its turn count, the robot
     * not put down) */
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        R->c.motor[j].start_min = -40 * M_PI / 180;
        R->c.motor[j].start_max = 40 * M_PI / 180;
    }
    R->vp.bus = R->c;
    rig_start(R);
    R->toy.frozen = true;
    R->toy.th[1] = M_PI / 2;
    periods(R, 200);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_START_POSE);
    for (int n = 0; n < R->nlog; n++) /* only probes: no motor mode, no command */
        ck_assert(hrl_mit_decode_special(R->log[n].data, 8) == HRL_MIT_EXIT);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    ck_assert_int_eq(command(R, 1.0, 1.0), 0);
    /* put down: CLEAR re-probes and the pose is fine now */
    R->toy.th[1] = 0.1;
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_CLEAR, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    for (int i = 0; i < 50 && R->d.state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
}
END_TEST

/* ---- fault causes (issue 18): CAN_STATUS carries the cause, the log its account ---------------------- */

typedef struct {
    const char *inject; /* a vrobot --control line, or "" */
    int cause;
    const char *text;   /* the account must say this */
} fault_case_t;

START_TEST(every_fault_has_its_cause_and_account)
{
    const fault_case_t cases[] = {
        {"motor 1 silent 1", HRL_CAN_FAULT_SILENT, "motor1 (knee, id 2)"},
        {"motor 0 error 2", HRL_CAN_FAULT_MOTOR_ERROR, "motor0 (hip, id 1) error code 2 (over-current)"},
        {"temp 95", HRL_CAN_FAULT_OVER_TEMP, "95 deg C"},
        {"pitch silent 1", HRL_CAN_FAULT_PITCH, "id 0x10"},
        {"motor 1 reset 1", HRL_CAN_FAULT_MOTOR_RESET, "motor1 (knee, id 2)"},
        {"", HRL_CAN_FAULT_BUS_OFF, "bus-off"},
    };
    for (unsigned k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        teardown();
        setup();
        start_running(R);
        run_commanded(R, 10, 2.0, 2.0);
        ck_assert_int_eq(status(R).fault_cause, HRL_CAN_FAULT_NONE);
        int64_t seq = R->d.fault_seq;
        char err[128];
        if (cases[k].inject[0]) ck_assert_int_eq(hrl_vcan_control(&R->v, cases[k].inject, err, sizeof err), 0);
        else inject(R, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, NULL);
        for (int i = 0; i < 100 && R->d.fault_seq == seq; i++) {
            command(R, 2.0, 2.0);
            periods(R, 1);
        }
        hrl_can_status_t st = status(R);
        ck_assert_msg(st.fault_cause == cases[k].cause, "%s: cause %d", cases[k].inject, st.fault_cause);
        ck_assert_msg(strstr(R->d.fault_text, cases[k].text) != NULL, "%s: '%s'", cases[k].inject,
                      R->d.fault_text);
        ck_assert_ptr_nonnull(strstr(R->d.fault_text, hrl_can_fault_name(cases[k].cause)));
        /* the first fault is the one told: what follows while in FAULT does not overwrite it */
        periods(R, 50);
        ck_assert_int_eq(R->d.fault_seq, seq + 1);
        ck_assert_int_eq(status(R).fault_cause, cases[k].cause);
    }
}
END_TEST

/* ---- a restarted hrl-can does not re-arm by itself (issue 18) ------------------------------------------ */

/* The measurement of the issue: e-stop latched, hrl-can and the servo killed (-9: no goodbye) and
 * restarted, no CLEAR: the new driver probed and went into motor mode by itself (5,614 torque
 * frames in 3 s). The oracle: no frame but a probe (FD) reaches a motor before CLEAR, whatever the
 * servo sends; after CLEAR torque flows. */
static int torque_frames(rig_t *r)
{
    int n = 0;
    for (int k = 0; k < r->nlog; k++) {
        int m = (int)r->log[k].can_id == r->c.motor[0].id ? 0 : 1;
        hrl_mit_cmd_t c;
        if (hrl_mit_decode_special(r->log[k].data, 8) == HRL_MIT_ENTER) n++;
        else if (hrl_mit_decode_cmd(&r->c.motor[m].range, r->log[k].data, 8, &c) == 0) n++;
    }
    r->nlog = 0;
    return n;
}

START_TEST(restart_waits_for_clear)
{
    start_running(R);
    run_commanded(R, 20, 5.0, 5.0);
    estop_from_stranger(R);
    periods(R, 30);
    /* kill -9 of hrl-can and the servo: a new driver on the same bus, the robot as it was */
    R->c.armed = false; /* the default: config/can.ini says so too */
    hrl_can_init(&R->d, &R->c, R->now);
    R->trial = 0;
    R->tick = 0;
    R->nlog = 0;
    int n = 0;
    for (int i = 0; i < 3000; i++) { /* 3 s: the servo restarted commands every period */
        command(R, 5.0, 5.0);
        periods(R, 1);
        n += torque_frames(R);
    }
    ck_assert_int_eq(n, 0);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_ESTOP);
    /* START and RESUME are not the operator's confirmation either */
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_START, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    op.command = HRL_OPERATOR_T_CMD_RESUME;
    hrl_can_on_operator(&R->d, &op, R->now);
    for (int i = 0; i < 100; i++) {
        command(R, 5.0, 5.0);
        periods(R, 1);
        n += torque_frames(R);
    }
    ck_assert_int_eq(n, 0);
    op.command = HRL_OPERATOR_T_CMD_CLEAR;
    hrl_can_on_operator(&R->d, &op, R->now);
    pump(R);
    for (int i = 0; i < 20; i++) {
        command(R, 5.0, 5.0);
        periods(R, 1);
    }
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 5.0, LSB_T(R->c.motor[0].range));
}
END_TEST

START_TEST(armed_start_enters_motor_mode)
{
    R->c.armed = true; /* --armed: the start script's first start of a session */
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    ck_assert_double_eq_tol(R->v.m[0].cmd.t, 1.0, LSB_T(R->c.motor[0].range));
}
END_TEST

/* ---- the interface down and up again (issue 18): `ip link set can0 down/up` sends no RESTARTED --------- */

START_TEST(link_down_and_up_waits_for_clear)
{
    start_running(R);
    run_commanded(R, 10, 4.0, 4.0);
    int64_t tx = R->d.frames_tx;
    hrl_can_on_link(&R->d, false, R->now);
    pump(R);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_BUS_OFF);
    ck_assert_int_eq(status(R).fault_cause, HRL_CAN_FAULT_LINK_DOWN);
    for (int i = 0; i < 100; i++) {
        ck_assert_int_eq(command(R, 4.0, 4.0), 0);
        periods(R, 1);
    }
    ck_assert_int_eq(R->d.frames_tx, tx); /* nothing goes to a bus that is not there */
    /* up again: the motors told to leave motor mode, FAULT until CLEAR, and no torque frame till then */
    R->nlog = 0;
    hrl_can_on_link(&R->d, true, R->now);
    pump(R);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    /* zero torque to each motor, then FD to each (issue 18 item 7: before, FD alone) */
    ck_assert_int_eq(R->nlog, 2 * HRL_CAN_MOTORS);
    for (int i = 0; i < R->nlog; i++)
        ck_assert((hrl_mit_decode_special(R->log[i].data, 8) == HRL_MIT_EXIT) == (i >= HRL_CAN_MOTORS));
    R->nlog = 0;
    int n = 0;
    for (int i = 0; i < 200; i++) {
        command(R, 4.0, 4.0);
        periods(R, 1);
        n += torque_frames(R);
    }
    ck_assert_int_eq(n, 0);
    ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    /* a RESTARTED error frame while the link is down is not the link back */
    hrl_can_on_link(&R->d, false, R->now);
    inject(R, CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8, NULL);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_BUS_OFF);
    hrl_can_on_link(&R->d, true, R->now);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_CLEAR, .origin = (char *)"test"};
    hrl_can_on_operator(&R->d, &op, R->now);
    for (int i = 0; i < 50 && status(R).state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_RUNNING);
    ck_assert_int_eq(command(R, 4.0, 4.0), 1);
}
END_TEST

/* Found by the VM test (TCG, replies later than a period): a reply that answers an older request
 * than the latest reports the torque of an older command; that is no reset. */
START_TEST(late_replies_are_not_a_reset)
{
  /* five and a half periods late, as the VM test saw them; and 300 periods late (a stalled robot
   * process: its backlog of replies reports commands long replaced) */
  const int64_t holds[] = {5500, 300000};
  for (unsigned h = 0; h < 2; h++) {
    teardown();
    setup();
    R->c.max_lost_replies = 1000;
    R->c.reply_timeout_periods = 1000;
    R->c.pitch.timeout_periods = 1000;
    R->vp.bus = R->c;
    start_running(R);
    R->toy.inertia = 1e3;
    R->hold_us = holds[h];
    for (int i = 0; i < 900; i++) {
        double tau = (i / 10) % 2 ? 6.0 : -6.0;
        if (i % 200 < 150) command(R, tau, -tau); /* then the servo pauses: the watchdog's zero step */
        periods(R, 1);
        ck_assert_msg(R->d.state == HRL_CAN_STATUS_T_STATE_RUNNING, "hold %lld period %d: %s",
                      (long long)holds[h], i, R->d.fault_text);
    }
    ck_assert_int_gt(status(R).lost_replies[0], 0);
  }
}
END_TEST

/* ---- scale and safety checks (issue 18) ----------------------------------------------------------------- */

START_TEST(config_refuses_missing_ranges)
{
    static const char *const keys[] = {"p_min", "p_max", "v_min", "v_max", "kp_min",
                                       "kp_max", "kd_min", "kd_max", "t_min", "t_max"};
    char err[256];
    hrl_can_cfg_t c;
    for (int j = 0; j < 2; j++)
        for (unsigned k = 0; k < sizeof keys / sizeof keys[0]; k++) {
            /* every range but one given: no silent AK70-10 default for it */
            hrl_cfg_t *full = cfg_with_ranges();
            hrl_cfg_t *cfg = hrl_cfg_new();
            static const char *const vals[] = {"-12.5", "12.5", "-50", "50", "0", "500", "0", "5", "-25", "25"};
            for (int jj = 0; jj < 2; jj++)
                for (unsigned kk = 0; kk < sizeof keys / sizeof keys[0]; kk++) {
                    if (jj == j && kk == k) continue;
                    char a[64];
                    snprintf(a, sizeof a, "motor%d.%s=%s", jj, keys[kk], vals[kk]);
                    ck_assert_int_eq(hrl_cfg_set(cfg, a), 0);
                }
            ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), -1);
            char want[32];
            snprintf(want, sizeof want, "motor%d.%s", j, keys[k]);
            ck_assert_msg(strstr(err, want) != NULL, "%s: '%s'", want, err);
            ck_assert_int_eq(hrl_can_cfg_read(&c, full, err, sizeof err), 0);
            hrl_cfg_free(cfg);
            hrl_cfg_free(full);
        }
}
END_TEST

START_TEST(tx_drops_in_status)
{
    start_running(R);
    run_commanded(R, 3, 1.0, 1.0);
    /* the socket queue full (nothing taken): the driver's own queue overflows, and sends fail */
    for (int i = 0; i < HRL_CAN_TXQ; i++) hrl_can_on_command(&R->d, &(hrl_joint_command_t){
        .tick = ++R->tick, .trial = R->trial, .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE, .tau = {1, 1}},
        R->now);
    hrl_can_sent(&R->d, false);
    ck_assert_int_eq(status(R).tx_dropped, HRL_CAN_TXQ + 1);
}
END_TEST

START_TEST(six_byte_replies_leave_temperature_unmonitored)
{
    R->vp.extended_reply = false;
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    hrl_can_status_t s = status(R);
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        ck_assert(isnan(s.motor_temp[j]));
        ck_assert(R->d.m[j].temp_unmonitored); /* hrl-can warns once per motor */
    }
    teardown();
    setup();
    start_running(R);
    run_commanded(R, 5, 1.0, 1.0);
    for (int j = 0; j < HRL_CAN_MOTORS; j++) ck_assert(!R->d.m[j].temp_unmonitored);
}
END_TEST

/* The oracle: while a joint is past a soft limit, no frame carries torque that pushes it further
 * out; torque back inwards goes through. */
START_TEST(soft_limits_never_push_further_out)
{
    R->c.motor[0].joint_min = -0.5;
    R->c.motor[0].joint_max = 0.5;
    R->c.motor[1].joint_min = -0.5;
    R->c.motor[1].joint_max = 0.5;
    R->vp.bus = R->c;
    const double where[] = {-0.9, -0.6, -0.3, 0.0, 0.3, 0.6, 0.9};
    for (unsigned w = 0; w < sizeof where / sizeof where[0]; w++) {
        teardown();
        setup();
        R->c.motor[0].joint_min = R->c.motor[1].joint_min = -0.5;
        R->c.motor[0].joint_max = R->c.motor[1].joint_max = 0.5;
        R->vp.bus = R->c;
        rig_start(R);
        R->toy.frozen = true;
        R->toy.th[1] = where[w];
        R->toy.th[2] = -where[w];
        for (int i = 0; i < 50 && R->d.state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
        ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);
        for (int i = 0; i < 40; i++) {
            double tau = (i % 4 - 1.5) * 6.0; /* -9, -3, 3, 9 */
            R->nlog = 0;
            command(R, tau, tau);
            periods(R, 1);
            for (int k = 0; k < R->nlog; k++) {
                int j = (int)R->log[k].can_id == R->c.motor[0].id ? 0 : 1;
                hrl_mit_cmd_t c;
                if (hrl_mit_decode_cmd(&R->c.motor[j].range, R->log[k].data, 8, &c) < 0) continue;
                double joint_tau = R->c.motor[j].sign * R->c.motor[j].gear * c.t;
                double q = R->toy.th[1 + j], lsb = R->c.motor[j].gear * LSB_T(R->c.motor[j].range);
                if (q > 0.5) ck_assert_msg(joint_tau <= lsb, "q %g tau %g", q, joint_tau);
                if (q < -0.5) ck_assert_msg(joint_tau >= -lsb, "q %g tau %g", q, joint_tau);
                if (q >= -0.5 && q <= 0.5) ck_assert_double_eq_tol(joint_tau, tau, 2 * lsb);
            }
        }
    }
}
END_TEST

/* ---- hrl-can-probe's matcher (issue 18, bring-up): which id answered, on which convention ---------------- */

START_TEST(probe_reads_either_convention)
{
    for (int conv = HRL_CAN_REPLY_MASTER; conv <= HRL_CAN_REPLY_MOTOR; conv++)
        for (int ext = 0; ext < 2; ext++) {
            teardown();
            setup();
            R->vp.reply_id = conv;
            R->vp.extended_reply = ext;
            R->vp.temp_c = 41;
            rig_start(R);
            R->toy.frozen = true;
            /* the probe: FD to id 2, then every frame that comes back */
            struct can_frame f = {.can_id = (canid_t)R->c.motor[1].id, .can_dlc = 8};
            hrl_mit_encode_special(HRL_MIT_EXIT, f.data);
            hrl_vcan_on_frame(&R->v, &f, R->now);
            hrl_vcan_poll(&R->v, R->now + 20000); /* the pitch sensor's idle frame too */
            hrl_can_probe_t p = {0};
            int found = 0;
            while (hrl_vcan_take_frame(&R->v, &f)) {
                hrl_can_probe_t q;
                if (hrl_can_probe_match(&f, R->c.motor[1].id, R->c.master_id, &R->c.motor[1].range, &q)) {
                    p = q;
                    found++;
                }
            }
            ck_assert_int_eq(found, 1);
            ck_assert_int_eq(p.reply_id, conv);
            ck_assert_int_eq(p.dlc, ext ? 8 : 6);
            double motor_p = R->c.motor[1].gear * (R->c.motor[1].sign * R->toy.th[2] + R->c.motor[1].offset);
            ck_assert_double_eq_tol(p.p, motor_p, 25.0 / 65535 + 1e-9);
            if (ext) ck_assert_double_eq_tol(p.temp_c, 41, 0.5);
            else ck_assert(isnan(p.temp_c));
            /* the probe to id 1 is not an answer of id 2 */
            struct can_frame g = {.can_id = (canid_t)R->c.motor[0].id, .can_dlc = 8};
            hrl_mit_encode_special(HRL_MIT_EXIT, g.data);
            hrl_vcan_on_frame(&R->v, &g, R->now);
            while (hrl_vcan_take_frame(&R->v, &g)) {
                hrl_can_probe_t q;
                ck_assert(!hrl_can_probe_match(&g, R->c.motor[1].id, R->c.master_id, &R->c.motor[1].range, &q));
            }
        }
}
END_TEST

/* Found by the VM test: under damping the torque the motor computed used the velocity of its
 * step, not the one its reply carries; a robot braking hard is no reset. */
START_TEST(damping_a_fast_joint_is_not_a_reset)
{
    start_running(R);
    R->toy.inertia = 0.01;
    R->toy.thd[1] = 30.0;
    R->toy.thd[2] = -30.0;
    for (int i = 0; i < 200; i++) {
        hrl_joint_command_t c = {.tick = ++R->tick, .trial = R->trial, .mode = HRL_JOINT_COMMAND_T_MODE_DAMP,
                                 .kd = {4.0, 4.0}};
        ck_assert_int_eq(hrl_can_on_command(&R->d, &c, R->now), 1);
        pump(R);
        periods(R, 1);
        ck_assert_msg(R->d.state == HRL_CAN_STATUS_T_STATE_RUNNING, "period %d: %s", i, R->d.fault_text);
    }
}
END_TEST

/* A slow robot (the VM test: TCG, replies up to tens of ms late) is not a lossy bus: with
 * [can] lost_after_periods a late reply is waited for, not counted lost and re-sent (each re-send
 * is one more bus cycle, one more step of the virtual robot). */
START_TEST(late_replies_within_lost_after_are_not_lost)
{
    R->c.lost_after_periods = 4;
    R->vp.bus = R->c;
    start_running(R);
    R->hold_us = 2500; /* two and a half periods */
    int64_t steps = R->v.steps;
    int seen = R->states - 1, sent = 0;
    for (int i = 0; i < 300; i++) {
        if (R->states != seen) {
            seen = R->states;
            command(R, 1.0, 1.0);
            sent++;
        }
        periods(R, 1);
    }
    ck_assert_int_eq(status(R).lost_replies[0], 0);
    ck_assert_int_eq(status(R).lost_replies[1], 0);
    ck_assert_int_eq(R->v.steps - steps, sent); /* one bus cycle per command, none re-sent */
}
END_TEST

/* ---- issue 18 item 9 and item 7's leftovers ------------------------------------------------------ */

/* Every id in the protocol's range and none outside: an MIT reply names its motor in byte 0, so a
 * motor id above 255 could never be matched (it used to be accepted up to 0x7FF, and the driver then
 * waited for ever in WAIT_DEVICES); the bus ids are 11 bits. Each error is one line naming its key. */
START_TEST(config_ids_within_the_protocol)
{
    static const struct { const char *set, *key; } bad[] = {
        {"motor0.id=256", "motor0.id"},    {"motor1.id=0x7FF", "motor1.id"},
        {"motor0.id=0", "motor0.id"},      {"motor1.id=-1", "motor1.id"},
        {"can.master_id=0x800", "can.master_id"}, {"pitch.id=0x800", "pitch.id"},
        {"pitch.id=0", "pitch.id"},        {"can.master_id=-1", "can.master_id"},
    };
    char err[256];
    hrl_can_cfg_t c;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        hrl_cfg_t *cfg = cfg_with_ranges();
        ck_assert_int_eq(hrl_cfg_set(cfg, bad[i].set), 0);
        err[0] = 0;
        ck_assert_msg(hrl_can_cfg_read(&c, cfg, err, sizeof err) == -1, "%s accepted", bad[i].set);
        ck_assert_msg(strstr(err, bad[i].key) != NULL, "%s: error '%s' does not name %s", bad[i].set, err,
                      bad[i].key);
        ck_assert_ptr_null(strchr(err, '\n'));
        hrl_cfg_free(cfg);
    }
    hrl_cfg_t *cfg = cfg_with_ranges();
    ck_assert_int_eq(hrl_cfg_set(cfg, "motor0.id=255"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "pitch.id=0x7FF"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "can.master_id=0x7FE"), 0);
    ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), 0);
    ck_assert_int_eq(c.motor[0].id, 255);
    ck_assert_int_eq(c.pitch.id, 0x7FF);
    hrl_cfg_free(cfg);
}
END_TEST

/* A hand-made bus for a driver of any motor count: MIT replies on the master id. */
static void feed_reply(hrl_can_t *d, const hrl_can_cfg_t *c, int j, int64_t now)
{
    hrl_mit_reply_t m = {.id = c->motor[j].id, .extended = true, .temp_c = 30};
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = (canid_t)c->master_id;
    f.can_dlc = (uint8_t)hrl_mit_encode_reply(&c->motor[j].range, &m, f.data);
    hrl_can_on_frame(d, &f, now);
}

static void feed_pitch(hrl_can_t *d, const hrl_can_cfg_t *c, int64_t now)
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = (canid_t)c->pitch.id;
    f.can_dlc = (uint8_t)c->pitch.dlc;
    hrl_can_on_frame(d, &f, now);
}

/* the frames queued, by kind: FD, FC, commands without torque; -1 for anything else */
static int take_frames(hrl_can_t *d, const hrl_can_cfg_t *c, int ids[], int kinds[], int max)
{
    int n = 0;
    struct can_frame f;
    while (hrl_can_take_frame(d, &f)) {
        hrl_can_sent(d, true);
        ck_assert_int_lt(n, max);
        ids[n] = (int)f.can_id;
        hrl_mit_special_t s = hrl_mit_decode_special(f.data, f.can_dlc);
        hrl_mit_cmd_t m;
        kinds[n] = s != HRL_MIT_NONE ? (int)s
                   : hrl_mit_decode_cmd(&c->motor[0].range, f.data, f.can_dlc, &m) == 0 ? 0 : -1;
        n++;
    }
    return n;
}

/* [can] motors sets the motor count (up to HRL_CAN_MAX_MOTORS): every one is probed, start-up waits
 * for each, each enters motor mode and each gets its frame for every command. */
START_TEST(motor_count_from_config)
{
    hrl_cfg_t *cfg = cfg_with_ranges();
    static const char *const keys[] = {"p_min=-12.5", "p_max=12.5", "v_min=-50", "v_max=50", "kp_min=0",
                                       "kp_max=500", "kd_min=0", "kd_max=5", "t_min=-25", "t_max=25",
                                       "id=3"};
    for (unsigned k = 0; k < sizeof keys / sizeof keys[0]; k++) {
        char a[64];
        snprintf(a, sizeof a, "motor2.%s", keys[k]);
        ck_assert_int_eq(hrl_cfg_set(cfg, a), 0);
    }
    ck_assert_int_eq(hrl_cfg_set(cfg, "can.motors=3"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "can.armed=true"), 0);
    hrl_can_cfg_t c;
    char err[256];
    ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), 0);
    hrl_cfg_free(cfg);
    hrl_can_t *d = calloc(1, sizeof *d);
    int64_t now = 1000000;
    hrl_can_init(d, &c, now);
    int ids[64], kinds[64];
    int n = take_frames(d, &c, ids, kinds, 64);
    ck_assert_int_eq(n, 3); /* one probe (FD) to each of the three */
    for (int i = 0; i < n; i++) {
        ck_assert_int_eq(ids[i], i + 1);
        ck_assert_int_eq(kinds[i], HRL_MIT_EXIT);
    }
    feed_reply(d, &c, 0, now);
    feed_reply(d, &c, 1, now);
    feed_pitch(d, &c, now);
    ck_assert_int_eq(d->state, HRL_CAN_STATUS_T_STATE_WAIT_DEVICES); /* the third has not answered */
    for (int i = 0; i < c.probe_periods; i++) hrl_can_tick(d, now += c.period_us);
    n = take_frames(d, &c, ids, kinds, 64);
    ck_assert_int_eq(n, 1); /* the probe again, to the silent one only */
    ck_assert_int_eq(ids[0], 3);
    feed_reply(d, &c, 2, now);
    ck_assert_int_eq(d->state, HRL_CAN_STATUS_T_STATE_RUNNING);
    n = take_frames(d, &c, ids, kinds, 64);
    ck_assert_int_eq(n, 3);
    for (int i = 0; i < n; i++) ck_assert_int_eq(kinds[i], HRL_MIT_ENTER);
    for (int j = 0; j < 3; j++) feed_reply(d, &c, j, now);
    hrl_joint_command_t cmd = {.tick = 1, .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE, .tau = {1.0, 1.0}};
    hrl_can_tick(d, now += c.period_us);
    take_frames(d, &c, ids, kinds, 64);
    ck_assert_int_eq(hrl_can_on_command(d, &cmd, now), 1);
    n = take_frames(d, &c, ids, kinds, 64);
    ck_assert_int_eq(n, 3); /* one frame per motor; the third (no joint in JOINT_COMMAND) at zero */
    for (int i = 0; i < n; i++) ck_assert_int_eq(ids[i], i + 1);
    hrl_robot_state_t s;
    while (hrl_can_take_state(d, &s)) {}
    feed_reply(d, &c, 0, now);
    feed_reply(d, &c, 1, now);
    ck_assert_int_eq(hrl_can_take_state(d, &s), 0); /* a set is complete with the third's reply */
    feed_reply(d, &c, 2, now);
    ck_assert_int_eq(hrl_can_take_state(d, &s), 1);
    free(d);

    /* outside 1 .. HRL_CAN_MAX_MOTORS: refused, naming the key */
    static const char *const badn[] = {"can.motors=0", "can.motors=9"};
    for (int i = 0; i < 2; i++) {
        cfg = cfg_with_ranges();
        ck_assert_int_eq(hrl_cfg_set(cfg, badn[i]), 0);
        ck_assert_int_eq(hrl_can_cfg_read(&c, cfg, err, sizeof err), -1);
        ck_assert_ptr_nonnull(strstr(err, "can.motors"));
        hrl_cfg_free(cfg);
    }
}
END_TEST

/* The zero command before exit-motor-mode, on every way the bus comes back (the controller's
 * restart, with and without an e-stop latched, and the interface up again): a motor still in motor
 * mode (its own CAN timeout not yet run out, or none configured) gets zero torque first, then FD,
 * as at shutdown. The oracle: for every motor, its first frame after the event is a zero command and
 * an FD follows it, and no torque goes out. */
static void check_zero_then_exit(rig_t *r, const char *what)
{
    for (int j = 0; j < 2; j++) {
        int first = -1, fd = -1;
        for (int k = 0; k < r->nlog; k++) {
            if ((int)r->log[k].can_id != r->c.motor[j].id) continue;
            hrl_mit_cmd_t c;
            if (hrl_mit_decode_special(r->log[k].data, 8) == HRL_MIT_EXIT) {
                if (fd < 0) fd = k;
            } else {
                ck_assert_msg(hrl_mit_decode_cmd(&r->c.motor[j].range, r->log[k].data, 8, &c) == 0 &&
                                  fabs(c.t) <= LSB_T(r->c.motor[j].range) && c.kp == 0 && c.kd == 0,
                              "%s: motor%d got a frame that is neither zero nor FD", what, j);
            }
            if (first < 0) first = k;
        }
        ck_assert_msg(first >= 0 && fd > first, "%s: motor%d: no zero command before its FD (first %d, FD %d)",
                      what, j, first, fd);
    }
}

START_TEST(bus_back_zeroes_before_exit)
{
    for (int path = 0; path < 3; path++) {
        if (path) {
            teardown();
            setup();
        }
        start_running(R);
        run_commanded(R, 10, 4.0, -4.0);
        if (path == 1) {
            hrl_operator_t op = {.command = HRL_OPERATOR_T_CMD_ESTOP, .origin = (char *)"test"};
            hrl_can_on_operator(&R->d, &op, R->now);
            pump(R);
        }
        if (path == 2) hrl_can_on_link(&R->d, false, R->now);
        else inject(R, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, NULL);
        ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_BUS_OFF);
        R->nlog = 0;
        if (path == 2) hrl_can_on_link(&R->d, true, R->now);
        else inject(R, CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8, NULL);
        pump(R);
        check_zero_then_exit(R, path == 0 ? "restart" : path == 1 ? "restart under e-stop" : "link up");
        ck_assert(!R->v.m[0].motor_mode && !R->v.m[1].motor_mode);
    }
}
END_TEST

/* A pitch sensor whose angle and rate come in two frames ([pitch] rate_id): hrl-vrobot sends both,
 * the driver takes the rate from its own frame, waits for both at start-up and calls either one's
 * silence a fault. Built from config text, as hrl-can and hrl-vrobot read it. */
static void two_id_rig(rig_t *r)
{
    hrl_cfg_t *cfg = cfg_with_ranges();
    static const char *const keys[] = {"pitch.dlc=2", "pitch.rate_id=0x11", "pitch.rate_dlc=2",
                                       "pitch.rate_start=0", "pitch.rate_order=big", "can.armed=true",
                                       "can.rate_cutoff_hz=0"};
    for (unsigned k = 0; k < sizeof keys / sizeof keys[0]; k++) ck_assert_int_eq(hrl_cfg_set(cfg, keys[k]), 0);
    char err[256];
    ck_assert_int_eq(hrl_can_cfg_read(&r->c, cfg, err, sizeof err), 0);
    ck_assert_int_eq(hrl_vcan_params_read(&r->vp, cfg, err, sizeof err), 0);
    hrl_cfg_free(cfg);
}

START_TEST(pitch_rate_on_its_own_id)
{
    two_id_rig(R);
    start_running(R);
    run_commanded(R, 200, 0.0, 0.0);
    /* the replies describe the robot before the last step */
    ck_assert_double_eq_tol(R->st.theta[0], R->toy.pre_th[0], 0.011 * M_PI / 180);
    ck_assert_double_eq_tol(R->st.theta_dot[0], -0.5, 0.051 * M_PI / 180); /* the sensor's own rate */
    /* both frames seen on the bus, each with its own id and length */
    hrl_can_status_t s = status(R);
    ck_assert_int_eq(s.frames_bad, 0);

    /* start-up waits for the rate frame too */
    teardown();
    setup();
    two_id_rig(R);
    rig_start(R);
    char err[128];
    ck_assert_int_eq(hrl_vcan_control(&R->v, "rate silent 1", err, sizeof err), 0);
    periods(R, 100);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_WAIT_DEVICES);
    ck_assert_int_eq(hrl_vcan_control(&R->v, "rate silent 0", err, sizeof err), 0);
    for (int i = 0; i < 50 && R->d.state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) periods(R, 1);
    ck_assert_int_eq(R->d.state, HRL_CAN_STATUS_T_STATE_RUNNING);

    /* the rate frame silent while running: the pitch fault, its account naming the rate's id */
    run_commanded(R, 5, 0.0, 0.0);
    ck_assert_int_eq(hrl_vcan_control(&R->v, "rate silent 1", err, sizeof err), 0);
    for (int i = 0; i < 200 && status(R).state == HRL_CAN_STATUS_T_STATE_RUNNING; i++) run_commanded(R, 1, 0.0, 0.0);
    ck_assert_int_eq(status(R).state, HRL_CAN_STATUS_T_STATE_FAULT);
    ck_assert_int_eq(R->d.fault_cause, HRL_CAN_FAULT_PITCH);
    ck_assert_ptr_nonnull(strstr(R->d.fault_text, "0x11"));
}
END_TEST

/* ---- the e-stop latch against OPERATOR copies in any order (tests/unit/op_scenario.h) ---------- */
static void can_send(void *n, const hrl_operator_t *op)
{
    rig_t *r = n;
    hrl_can_on_operator(&r->d, op, r->now);
    pump(r);
}
static int can_latched(void *n) { return ((rig_t *)n)->d.estop; }
static void can_reset(void *n)
{
    rig_t *r = n;
    hrl_can_tp_close(&r->a);
    hrl_can_tp_close(&r->b);
    rig_start(r);
    start_running(r);
}
START_TEST(estop_latch_against_stale_clears)
{
    rig_start(R);
    start_running(R);
    op_scenario_fixed(R, can_send, can_latched);
    op_scenario_random(R, can_send, can_latched, can_reset);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_driver");
    struct { const char *name; const TTest *t; } tests[] = {
#define T(x) {#x, x}
        T(startup_waits_for_every_device), T(startup_waits_for_the_pitch_sensor),
        T(zero_torque_polls_until_the_first_command), T(command_becomes_motor_frames),
        T(nonfinite_and_bad_mode_rejected), T(state_matches_the_robot),
        T(rates_follow_a_constant_velocity), T(position_tracks_turns),
        T(foreign_stale_and_duplicate_commands_rejected), T(watchdog_zero_damp_disable),
        T(watchdog_recovers_on_a_fresh_command), T(late_ticks_do_not_shorten_timeouts),
        T(estop_goes_straight_to_zero),
        T(estop_during_startup_holds_motor_mode), T(silent_motor_is_a_fault),
        T(watchdog_zero_reaches_the_listening_motor_while_one_is_silent),
        T(motor_error_code_is_a_fault),
        T(clear_while_a_motor_reports_an_error_stays_in_fault), T(over_temperature_is_a_fault),
        T(pitch_sensor_loss_is_a_fault), T(error_frames_bus_off_and_restart), T(bad_frames_counted),
        T(random_frames_crash_nothing), T(shutdown_zero_then_exit), T(config_reads_and_checks),
        T(pitch_without_rate_signal_is_differentiated), T(session_other_commands_never_reach_a_motor),
        T(session_default_zero_obeys_only_zero), T(estop_from_anyone_in_every_state),
        T(reply_id_auto_learns_master), T(reply_id_auto_learns_motor),
        T(reply_id_motor_takes_motor_replies), T(reply_id_mismatch_never_enters_motor_mode),
        T(reply_id_mismatch_never_enters_motor_mode2), T(reply_on_motor_id_must_name_that_motor),
        T(lost_reply_keeps_the_robot_driven), T(lost_replies_past_the_limit_are_a_fault),
        T(motor_reset_is_a_fault), T(smooth_place_is_not_a_reset),
        T(startup_pose_out_of_bounds_never_enters_motor_mode), T(every_fault_has_its_cause_and_account),
        T(restart_waits_for_clear), T(armed_start_enters_motor_mode),
        T(link_down_and_up_waits_for_clear), T(late_replies_are_not_a_reset),
        T(config_refuses_missing_ranges), T(tx_drops_in_status),
        T(six_byte_replies_leave_temperature_unmonitored), T(soft_limits_never_push_further_out),
        T(probe_reads_either_convention), T(damping_a_fast_joint_is_not_a_reset),
        T(late_replies_within_lost_after_are_not_lost),
        T(config_ids_within_the_protocol), T(motor_count_from_config), T(bus_back_zeroes_before_exit),
        T(pitch_rate_on_its_own_id), T(estop_latch_against_stale_clears),
#undef T
    };
    for (size_t i = 0; i < sizeof tests / sizeof tests[0]; i++) {
        TCase *tc = tcase_create(tests[i].name);
        tcase_add_checked_fixture(tc, setup, teardown);
        tcase_add_test(tc, tests[i].t);
        suite_add_tcase(s, tc);
    }
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
