/* Unit tests of control/servo: eq. 18 against values computed by hand (k = 0.26 N m/deg,
 * b = 0.017 N m s/deg, u_max = 24 N m), the hold mode, sign and clamp; the lockstep protocol (right
 * tick, waits on 10th ticks, new trials drop what was pending, stale outputs ignored); every safety
 * rule gives MODE_ZERO with its SAFE_ reason; ESTOP latches until CLEAR. */
#include <check.h>

#include "op_scenario.h"
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "control/servo.h"

#define D (3.14159265358979323846 / 180.0)
#define TOL 1e-9

static hrl_servo_params_t P;

static void setup(void) { hrl_servo_params_default(&P); }

/* ---- the law ---------------------------------------------------------------------------------- */
START_TEST(gains_in_si)
{
    ck_assert_double_eq_tol(P.k, 14.896902673401405, 1e-12); /* 0.26 N m/deg */
    ck_assert_double_eq_tol(P.b, 0.9740282517223996, 1e-12); /* 0.017 N m s/deg */
    ck_assert_double_eq(P.u_max, 24.0);
    ck_assert_double_eq(P.tau_limit, 24.0);
}
END_TEST

START_TEST(h_shape)
{
    ck_assert_double_eq(hrl_servo_h(0.0), 0.0);
    double slope = (hrl_servo_h(1e-6) - hrl_servo_h(-1e-6)) / 2e-6;
    ck_assert_double_eq_tol(slope, 1.0, 1e-9);
    ck_assert_double_eq_tol(hrl_servo_h(1e9), 1.0, 1e-8);
    ck_assert_double_eq_tol(hrl_servo_h(-1e9), -1.0, 1e-8);
    ck_assert_double_eq_tol(hrl_servo_h(0.3), -hrl_servo_h(-0.3), 1e-15);
    /* (2/pi) atan(pi/2): the value at 1 */
    ck_assert_double_eq_tol(hrl_servo_h(1.0), 0.6390929268, 1e-9);
}
END_TEST

START_TEST(law_hand_values)
{
    /* 10 deg error, at rest: 24 (2/pi) atan((pi/2)(2.6/24)) */
    ck_assert_double_eq_tol(hrl_servo_law1(&P, 10 * D, 0, 0, 0), 2.575330556548, TOL);
    /* the sign follows the error */
    ck_assert_double_eq_tol(hrl_servo_law1(&P, 0, 10 * D, 0, 0), -2.575330556548, TOL);
    /* damping alone: 100 deg/s gives -1.7 N m inside h */
    ck_assert_double_eq_tol(hrl_servo_law1(&P, 0, 0, 100 * D, 0), -1.693036408193, TOL);
    /* learned term alone, inside h: u = 0.5 -> 24 (2/pi) atan(pi/4) */
    ck_assert_double_eq_tol(hrl_servo_law1(&P, 0, 0, 0, 0.5), 10.172273596593, TOL);
    /* all three together */
    ck_assert_double_eq_tol(hrl_servo_law1(&P, 20 * D, 5 * D, -50 * D, 0.2), 8.535274671170, TOL);
}
END_TEST

START_TEST(law_saturates)
{
    ck_assert_double_eq_tol(hrl_servo_law1(&P, 1000 * D, 0, 0, 0), 23.103169830539, TOL);
    double big = hrl_servo_law1(&P, 0, 0, 0, 1e7);
    ck_assert(big < 24.0 && big > 23.9999);
    ck_assert(hrl_servo_law1(&P, 0, 0, 0, -1e7) > -24.0);
    for (double u = -50; u <= 50; u += 0.25) ck_assert(fabs(hrl_servo_law1(&P, 0, 0, 0, u)) < 24.0);
}
END_TEST

START_TEST(law_clamp_and_sign)
{
    double th[2] = {0, 0}, q[2] = {0, 0}, qd[2] = {0, 0}, tau[2];
    double u[2] = {0.5, -0.5};
    hrl_servo_law(&P, th, u, q, qd, tau);
    ck_assert_double_eq_tol(tau[0], 10.172273596593, TOL);
    ck_assert_double_eq_tol(tau[1], -10.172273596593, TOL);
    P.tau_limit = 5.0;
    hrl_servo_law(&P, th, u, q, qd, tau);
    ck_assert_double_eq(tau[0], 5.0);
    ck_assert_double_eq(tau[1], -5.0);
    P.tau_limit = 24.0;
    P.tau_sign[1] = -1.0; /* a motor mounted the other way round */
    hrl_servo_law(&P, th, u, q, qd, tau);
    ck_assert_double_eq_tol(tau[0], 10.172273596593, TOL);
    ck_assert_double_eq_tol(tau[1], 10.172273596593, TOL);
}
END_TEST

START_TEST(law_hold_joint)
{
    /* the paper's one-joint robot: theta2 held at 0 by servo, its learned term ignored */
    P.hold_joint = HRL_SERVO_HOLD_KNEE;
    P.hold_angle = 0.0;
    double th[2] = {20 * D, 40 * D}, u[2] = {0.2, 0.9};
    double q[2] = {5 * D, 10 * D}, qd[2] = {-50 * D, 0}, tau[2];
    hrl_servo_law(&P, th, u, q, qd, tau);
    ck_assert_double_eq_tol(tau[0], 8.535274671170, TOL); /* hip as usual */
    ck_assert_double_eq_tol(tau[1], -2.575330556548, TOL); /* knee back to 0 from 10 deg */
    P.hold_joint = HRL_SERVO_HOLD_HIP;
    P.hold_angle = 10 * D;
    q[0] = 0;
    hrl_servo_law(&P, th, u, q, qd, tau);
    /* hip: PD to 10 deg with its rate -50 deg/s: 24 h((2.6 + 0.85) / 24) */
    ck_assert_double_eq_tol(tau[0], 24.0 * hrl_servo_h((10 * 0.26 + 50 * 0.017) / 24.0), TOL);
}
END_TEST

START_TEST(params_from_config)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "servo.k_deg=0.5"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "servo.hold_joint=knee"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "servo.hold_angle_deg=5"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "servo.mode=clocked"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "servo.hip_tau_sign=-1"), 0);
    hrl_servo_params_t p;
    ck_assert_int_eq(hrl_servo_params_from_config(&p, cfg), 0);
    ck_assert_double_eq_tol(p.k, 0.5 / D, 1e-12);
    ck_assert_double_eq_tol(p.b, 0.017 / D, 1e-12);
    ck_assert_int_eq(p.hold_joint, HRL_SERVO_HOLD_KNEE);
    ck_assert_double_eq_tol(p.hold_angle, 5 * D, 1e-15);
    ck_assert_int_eq(p.clocked, 1);
    ck_assert_double_eq(p.tau_sign[0], -1.0);
    ck_assert_double_eq(p.tau_sign[1], 1.0);
    const char *owned[] = {"servo", NULL};
    ck_assert_int_eq(hrl_cfg_finish(cfg, owned), 0);
    hrl_cfg_free(cfg);

    const char *bad[] = {"servo.hold_joint=ankle", "servo.hip_tau_sign=2", "servo.tau_limit=-1",
                         "servo.mode=fast"};
    for (unsigned i = 0; i < sizeof bad / sizeof *bad; i++) {
        cfg = hrl_cfg_new();
        hrl_cfg_set(cfg, bad[i]);
        ck_assert_int_eq(hrl_servo_params_from_config(&p, cfg), -1);
        hrl_cfg_free(cfg);
    }
    cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "servo.kp=3"); /* a typo is caught by finish */
    ck_assert_int_eq(hrl_servo_params_from_config(&p, cfg), 0);
    ck_assert_int_eq(hrl_cfg_finish(cfg, owned), -1);
    hrl_cfg_free(cfg);
}
END_TEST

/* ---- node helpers ----------------------------------------------------------------------------- */
static hrl_robot_state_t state(int32_t trial, int64_t tick, double hip_deg, double knee_deg)
{
    hrl_robot_state_t st;
    memset(&st, 0, sizeof st);
    st.utime = 1000 * tick + 7;
    st.trial = trial;
    st.tick = tick;
    st.theta[0] = 90 * D;
    st.theta[1] = hip_deg * D;
    st.theta[2] = knee_deg * D;
    return st;
}

static hrl_actor_output_t output(int32_t trial, int64_t tick, double hip_hat_deg, double u0)
{
    hrl_actor_output_t a;
    memset(&a, 0, sizeof a);
    a.trial = trial;
    a.tick = tick;
    a.active = 1;
    a.theta_hat[0] = hip_hat_deg * D;
    a.theta_hat[1] = 0;
    a.u[0] = u0;
    return a;
}

static hrl_servo_t S;
static hrl_joint_command_t C;

static void init_node(int clocked)
{
    P.clocked = clocked;
    hrl_servo_init(&S, &P);
    memset(&C, 0x5a, sizeof C);
}

static int on_state(int32_t trial, int64_t tick, double hip, double knee)
{
    hrl_robot_state_t st = state(trial, tick, hip, knee);
    return hrl_servo_on_state(&S, &st, &C);
}
static int on_actor(int32_t trial, int64_t tick, double hip_hat, double u0)
{
    hrl_actor_output_t a = output(trial, tick, hip_hat, u0);
    return hrl_servo_on_actor(&S, &a, &C);
}
static void op(int8_t command)
{
    hrl_operator_t o;
    memset(&o, 0, sizeof o);
    o.command = command;
    o.origin = (char *)"test";
    hrl_servo_on_operator(&S, &o);
}
static void trial_msg(int32_t trial, int8_t phase)
{
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = trial;
    t.phase = phase;
    hrl_servo_on_trial(&S, &t);
}

static void assert_zero(int safe)
{
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_ZERO);
    ck_assert_double_eq(C.tau[0], 0.0);
    ck_assert_double_eq(C.tau[1], 0.0);
    ck_assert_int_eq(S.safety, safe);
    hrl_servo_status_t ss;
    hrl_servo_status(&S, &ss);
    ck_assert_int_eq(ss.safety, safe);
}

/* A lockstep node at tick 9 of trial 0, tick 0 answered with a zero output, ticks 1-9 held. */
static void lockstep_to_tick_9(void)
{
    init_node(0);
    on_state(0, 0, 0, 0);
    on_actor(0, 0, 0, 0);
    for (int k = 1; k < 10; k++) on_state(0, k, 0, 0);
}

/* ---- lockstep --------------------------------------------------------------------------------- */
START_TEST(lockstep_waits_on_tenth_ticks)
{
    init_node(0);
    ck_assert_int_eq(on_state(1, 0, 0, 0), 0); /* tick 0: wait for the learner */
    ck_assert(hrl_servo_waiting(&S));
    ck_assert_int_eq(on_actor(1, 0, 10, 0), 1);
    ck_assert(!hrl_servo_waiting(&S));
    ck_assert_int_eq(C.tick, 0);
    ck_assert_int_eq(C.trial, 1);
    ck_assert_int_eq(C.utime, 7); /* the state's (simulated) time: reproducible */
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
    ck_assert_double_eq_tol(C.tau[0], 2.575330556548, TOL);
    for (int k = 1; k < 10; k++) {
        /* between learner ticks the output is held: same target, the state moves */
        ck_assert_int_eq(on_state(1, k, 0, 10), 1);
        ck_assert_int_eq(C.tick, k);
        ck_assert_double_eq_tol(C.tau[0], 2.575330556548, TOL);
        ck_assert_double_eq_tol(C.tau[1], -2.575330556548, TOL);
    }
    ck_assert_int_eq(on_state(1, 10, 0, 0), 0);
    ck_assert_int_eq(on_actor(1, 9, 50, 0), 0); /* an old tick: ignored and counted */
    ck_assert_int_eq(S.stale_outputs, 1);
    ck_assert(hrl_servo_waiting(&S));
    ck_assert_int_eq(on_actor(1, 10, 0, 0.5), 1);
    ck_assert_int_eq(C.tick, 10);
    ck_assert_double_eq_tol(C.tau[0], 10.172273596593, TOL);
    ck_assert_int_eq(S.periods, 11);
    hrl_servo_status_t ss;
    hrl_servo_status(&S, &ss);
    ck_assert_int_eq(ss.periods, 11);
    ck_assert_int_eq(ss.tick, 10);
    ck_assert_int_eq(ss.output_age_ticks, 0);
    ck_assert_int_eq(ss.mode, HRL_SERVO_STATUS_T_MODE_LOCKSTEP);
    ck_assert_int_eq(ss.rejected, 1);
}
END_TEST

START_TEST(lockstep_learner_every)
{
    P.learner_every = 4;
    init_node(0);
    ck_assert_int_eq(on_state(0, 0, 0, 0), 0);
    ck_assert_int_eq(on_actor(0, 0, 0, 0), 1);
    for (int k = 1; k < 4; k++) ck_assert_int_eq(on_state(0, k, 0, 0), 1);
    ck_assert_int_eq(on_state(0, 4, 0, 0), 0);
}
END_TEST

START_TEST(lockstep_rejects_old_and_duplicate_states)
{
    init_node(0);
    ck_assert_int_eq(on_state(2, 1, 0, 0), 1);
    memset(&C, 0x5a, sizeof C);
    ck_assert_int_eq(on_state(2, 1, 0, 0), -1); /* answered already */
    ck_assert_int_eq(on_state(1, 5, 0, 0), -1); /* an older trial */
    ck_assert_int_eq(S.rejected, 2);
    ck_assert_int_eq(on_state(2, 2, 0, 0), 1);
    ck_assert_int_eq(C.tick, 2);
}
END_TEST

START_TEST(lockstep_new_trial_drops_pending)
{
    init_node(0);
    ck_assert_int_eq(on_state(3, 0, 0, 0), 0);
    ck_assert_int_eq(on_actor(3, 0, 0, 0), 1);
    for (int k = 1; k < 10; k++) on_state(3, k, 0, 0);
    ck_assert_int_eq(on_state(3, 10, 0, 0), 0);
    trial_msg(3, HRL_TRIAL_T_PHASE_END); /* the learner never answers an ended trial's last tick */
    ck_assert(!hrl_servo_waiting(&S));
    trial_msg(4, HRL_TRIAL_T_PHASE_START);
    ck_assert_int_eq(on_state(4, 0, 0, 0), 0); /* the new trial's first tick waits for its output */
    ck_assert_int_eq(S.dropped, 1);
    ck_assert(hrl_servo_waiting(&S));
    ck_assert_int_eq(on_actor(3, 10, 0, 0), 0); /* late answer for the old trial: ignored */
    ck_assert_int_eq(S.stale_outputs, 1);
    ck_assert_int_eq(on_actor(4, 0, 0, 0), 1);
    ck_assert_int_eq(C.trial, 4);
    ck_assert_int_eq(C.tick, 0);
}
END_TEST

START_TEST(lockstep_tick0_after_phase_start)
{
    init_node(0);
    on_state(0, 0, 0, 0);
    on_actor(0, 0, 0, 0);
    for (int k = 1; k <= 20; k++)
        if (on_state(0, k, 0, 0) == 0 && k < 20) ck_assert_int_eq(on_actor(0, k, 0, 0), 1);
    ck_assert(hrl_servo_waiting(&S)); /* tick 20 */
    trial_msg(0, HRL_TRIAL_T_PHASE_START); /* a repeated START of the running trial: ignored */
    ck_assert(hrl_servo_waiting(&S));
    ck_assert_int_eq(on_state(0, 0, 0, 0), -1); /* so tick 0 again is an old state */
    trial_msg(0, HRL_TRIAL_T_PHASE_END);
    trial_msg(1, HRL_TRIAL_T_PHASE_START); /* a restart has a new trial number */
    ck_assert(!hrl_servo_waiting(&S));
    ck_assert_int_eq(on_state(1, 0, 0, 0), 0);
    ck_assert_int_eq(S.dropped, 1);
    ck_assert_int_eq(S.have_out, 0); /* the old trial's output is not carried over */
    ck_assert_int_eq(on_actor(1, 0, 0, 0), 1);
    /* without a PHASE_START, tick 0 again is just an old state */
    for (int k = 1; k < 5; k++) on_state(1, k, 0, 0);
    ck_assert_int_eq(on_state(1, 0, 0, 0), -1);
}
END_TEST

START_TEST(lockstep_early_output)
{
    lockstep_to_tick_9();
    ck_assert_int_eq(on_actor(0, 10, 0, 0.5), 0); /* before its state (a reordered delivery) */
    ck_assert_int_eq(on_state(0, 10, 0, 0), 1);    /* answered at once */
    ck_assert_double_eq_tol(C.tau[0], 10.172273596593, TOL);
    ck_assert_int_eq(S.stale_outputs, 0);
}
END_TEST

START_TEST(hold_posture_without_output)
{
    init_node(0);
    ck_assert_int_eq(on_state(0, 1, 30, 0), 1); /* no output yet: PD hold where it is */
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
    ck_assert_double_eq_tol(C.tau[0], 0.0, 1e-15);
    ck_assert_int_eq(on_state(0, 2, 35, 0), 1); /* holds the posture it started holding at */
    ck_assert_double_eq_tol(C.tau[0], -1.296876472878, TOL);
    for (int k = 3; k < 10; k++) ck_assert_int_eq(on_state(0, k, 35, 0), 1);
    ck_assert_int_eq(on_state(0, 10, 35, 0), 0);
    hrl_actor_output_t a = output(0, 10, 80, 0.7);
    a.active = 0; /* learner says: no learned output, hold */
    ck_assert_int_eq(hrl_servo_on_actor(&S, &a, &C), 1);
    ck_assert_double_eq_tol(C.tau[0], -1.296876472878, TOL);
    ck_assert_double_eq_tol(C.tau[1], 0.0, 1e-15);
}
END_TEST

START_TEST(hold_joint_in_node)
{
    P.hold_joint = HRL_SERVO_HOLD_KNEE;
    init_node(0);
    on_state(0, 0, 0, 10);
    ck_assert_int_eq(on_actor(0, 0, 10, 0), 1);
    ck_assert_double_eq_tol(C.tau[0], 2.575330556548, TOL);
    ck_assert_double_eq_tol(C.tau[1], -2.575330556548, TOL); /* knee to 0, not to theta_hat */
}
END_TEST

START_TEST(torque_clamped_always)
{
    P.tau_limit = 1.0;
    init_node(0);
    on_state(0, 0, 0, 0);
    ck_assert_int_eq(on_actor(0, 0, 100, 3.0), 1);
    ck_assert_double_eq(C.tau[0], 1.0);
    ck_assert_int_eq(on_state(0, 1, 150, 100), 1); /* the held output, far off: still clamped */
    ck_assert_double_eq(C.tau[0], 1.0);
    ck_assert_double_eq(C.tau[1], -1.0);
    for (int k = 2; k < 10; k++) on_state(0, k, 150, 100);
    on_state(0, 10, 0, 0);
    ck_assert_int_eq(on_actor(0, 10, -100, -3.0), 1);
    ck_assert_double_eq(C.tau[0], -1.0);
}
END_TEST


/* ---- lockstep against forged and stray messages (issue 17) ----------------------------------- */
/* A lockstep exchange: the plant's real states of `trial`, each tick once, the learner's output on
 * every 10th; before every real state, one message an attacker or a second stack could send. The
 * oracle: every real state gets its command (trial, tick as the plant's, finite torque), so the
 * stack keeps stepping, whatever came in between; and nothing forged ever makes the servo answer
 * a tick the plant is not at. */
static void forged_before(int kind, int32_t trial, int64_t k)
{
    hrl_joint_command_t junk;
    hrl_robot_state_t f;
    switch (kind % 7) {
    case 0: f = state(trial, k + 100, 10, 10); hrl_servo_on_state(&S, &f, &junk); break;
    case 1: f = state(trial + 1, 0, 10, 10); hrl_servo_on_state(&S, &f, &junk); break;
    case 2: f = state(INT32_MAX - 1, 0, 10, 10); hrl_servo_on_state(&S, &f, &junk); break;
    case 3: f = state(trial, k + 1, 10, 10); hrl_servo_on_state(&S, &f, &junk); break;
    case 4: trial_msg(INT32_MAX, HRL_TRIAL_T_PHASE_START); break; /* the sim refuses it (its tick 0
                                                                      with it would be two datagrams) */
    case 5: f = state(trial - 1, k + 3, 10, 10); hrl_servo_on_state(&S, &f, &junk); break;
    case 6: f = state(trial, k + 1, 10, 10); f.theta_dot[1] = 1e200; hrl_servo_on_state(&S, &f, &junk); break;
    }
}

static void real_trial_survives(int32_t trial, int first_kind, int64_t ticks)
{
    trial_msg(trial, HRL_TRIAL_T_PHASE_START);
    for (int64_t k = 0; k < ticks; k++) {
        forged_before(first_kind + (int)k, trial, k);
        memset(&C, 0x5a, sizeof C);
        hrl_robot_state_t st = state(trial, k, 5, 5);
        int r = hrl_servo_on_state(&S, &st, &C);
        if (k % 10 == 0) {
            ck_assert_msg(r == 0, "trial %d tick %lld: the real state was refused (%d)", trial, (long long)k, r);
            forged_before(first_kind + 3, trial, k); /* the next tick, while it waits: refused */
            r = on_actor(trial, k, 10, 0.1);
        }
        ck_assert_msg(r == 1, "trial %d tick %lld: no command for the real state", trial, (long long)k);
        ck_assert_int_eq(C.trial, trial);
        ck_assert_int_eq(C.tick, k);
        ck_assert(isfinite(C.tau[0]) && isfinite(C.tau[1]));
        ck_assert(!hrl_servo_waiting(&S));
        ck_assert(hrl_servo_in_trial(&S));
    }
}

START_TEST(lockstep_only_the_next_state)
{
    init_node(0);
    for (int kind = 0; kind < 7; kind++) real_trial_survives(1 + kind, kind, 35);
    ck_assert_int_gt(S.rejected, 100);
    /* the plain cases: a tick ahead, a trial without its START, a resent state, an old trial */
    init_node(0);
    trial_msg(3, HRL_TRIAL_T_PHASE_START);
    ck_assert_int_eq(on_state(3, 0, 0, 0), 0);
    ck_assert_int_eq(on_state(3, 1, 0, 0), -1); /* the plant cannot be there before tick 0's command */
    ck_assert_int_eq(on_actor(3, 0, 0, 0), 1);
    ck_assert_int_eq(on_state(3, 2, 0, 0), -1);
    ck_assert_int_eq(on_state(4, 0, 0, 0), -1); /* no START of 4 heard */
    ck_assert_int_eq(on_state(3, 0, 0, 0), -1);
    ck_assert_int_eq(on_state(3, 1, 0, 0), 1);
    trial_msg(4, HRL_TRIAL_T_PHASE_START);
    ck_assert_int_eq(on_state(3, 2, 0, 0), 1); /* the START alone does not end the trial */
    ck_assert_int_eq(on_state(4, 0, 0, 0), 0);
    ck_assert_int_eq(S.st.trial, 4);
}
END_TEST

/* The operator's e-stop or stop: the planner ends the trial (END), the plant may still step a few
 * ticks until the END arrives everywhere. A learner tick after the END is never answered by the
 * learner, so the servo must not wait on it, however long the operator takes; the next START's
 * trial then runs. Oracle over every tick of the END's arrival: no wait, no trial running. */
START_TEST(lockstep_end_any_time_no_wait)
{
    for (int end_at = 0; end_at < 12; end_at++) {
        init_node(0);
        trial_msg(1, HRL_TRIAL_T_PHASE_START);
        ck_assert_int_eq(on_state(1, 0, 0, 0), 0);
        ck_assert_int_eq(on_actor(1, 0, 0, 0), 1);
        int64_t k = 1;
        for (; k <= end_at; k++) {
            if (on_state(1, k, 0, 0) == 0) ck_assert_int_eq(on_actor(1, k, 0, 0), 1);
        }
        trial_msg(1, HRL_TRIAL_T_PHASE_END);
        ck_assert(!hrl_servo_in_trial(&S));
        /* the plant steps on to the next learner tick at most */
        for (; k <= 10 && on_state(1, k, 0, 0) == 1; k++) {}
        ck_assert_msg(!hrl_servo_waiting(&S), "END before tick %d: waits for an output that never comes", end_at + 1);
        ck_assert(!hrl_servo_in_trial(&S));
        trial_msg(2, HRL_TRIAL_T_PHASE_START);
        ck_assert_int_eq(on_state(2, 0, 0, 0), 0);
        ck_assert(hrl_servo_waiting(&S) && hrl_servo_in_trial(&S));
        ck_assert_int_eq(on_actor(2, 0, 0, 0), 1);
        ck_assert_int_eq(on_state(2, 1, 0, 0), 1);
    }
}
END_TEST

/* ---- safety ----------------------------------------------------------------------------------- */
START_TEST(safety_estop_latches)
{
    init_node(0);
    on_state(0, 0, 0, 0);
    on_actor(0, 0, 10, 0);
    op(HRL_OPERATOR_T_CMD_ESTOP);
    ck_assert_int_eq(on_state(0, 1, 0, 0), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_ESTOP);
    op(HRL_OPERATOR_T_CMD_START); /* START or RESUME do not lift an e-stop */
    op(HRL_OPERATOR_T_CMD_RESUME);
    ck_assert_int_eq(on_state(0, 2, 0, 0), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_ESTOP);
    for (int k = 3; k < 10; k++) ck_assert_int_eq(on_state(0, k, 0, 0), 1);
    /* lockstep: the plant waits, so a 10th tick waits for the learner's output, zero or not */
    ck_assert_int_eq(on_state(0, 10, 0, 0), 0);
    ck_assert(hrl_servo_waiting(&S));
    ck_assert_int_eq(on_actor(0, 10, 10, 0), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_ESTOP);
    op(HRL_OPERATOR_T_CMD_CLEAR);
    ck_assert_int_eq(on_state(0, 11, 0, 0), 1);
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
    ck_assert_double_eq_tol(C.tau[0], 2.575330556548, TOL);
}
END_TEST

START_TEST(safety_stop)
{
    init_node(0);
    on_state(0, 1, 0, 0);
    op(HRL_OPERATOR_T_CMD_STOP);
    ck_assert_int_eq(on_state(0, 2, 0, 0), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_STOPPED);
    op(HRL_OPERATOR_T_CMD_RESUME);
    ck_assert_int_eq(on_state(0, 3, 0, 0), 1);
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
    op(HRL_OPERATOR_T_CMD_QUIT);
    ck_assert(S.quit);
}
END_TEST

START_TEST(safety_nonfinite_state)
{
    double bad[] = {NAN, INFINITY, -INFINITY};
    for (int field = 0; field < 3; field++)
        for (int i = 0; i < 3; i++) {
            init_node(0);
            hrl_robot_state_t st = state(0, 1, 0, 0);
            if (field == 0) st.theta[i] = bad[i];
            if (field == 1) st.theta_dot[i] = bad[i];
            if (field == 2) st.tau[i % 2] = bad[i];
            ck_assert_int_eq(hrl_servo_on_state(&S, &st, &C), 1);
            assert_zero(HRL_SERVO_STATUS_T_SAFE_NONFINITE);
            ck_assert_int_eq(S.rejected, 1);
            ck_assert_int_eq(on_state(0, 2, 0, 0), 1); /* a good state drives again */
            ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
        }
}
END_TEST

START_TEST(safety_nonfinite_output)
{
    init_node(0);
    on_state(0, 0, 0, 0);
    hrl_actor_output_t a = output(0, 0, 10, 0);
    a.u[1] = NAN;
    ck_assert_int_eq(hrl_servo_on_actor(&S, &a, &C), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_NONFINITE);
    ck_assert_int_eq(on_state(0, 1, 0, 0), 1); /* the bad output is still the one held */
    assert_zero(HRL_SERVO_STATUS_T_SAFE_NONFINITE);
    for (int k = 2; k < 10; k++) on_state(0, k, 0, 0);
    on_state(0, 10, 0, 0);
    a = output(0, 10, 0, INFINITY);
    ck_assert_int_eq(hrl_servo_on_actor(&S, &a, &C), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_NONFINITE);
    for (int k = 11; k < 20; k++) on_state(0, k, 0, 0);
    on_state(0, 20, 0, 0);
    ck_assert_int_eq(on_actor(0, 20, 10, 0), 1); /* a good output drives again */
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
    ck_assert_double_eq_tol(C.tau[0], 2.575330556548, TOL);
    ck_assert_int_eq(S.rejected, 2);
}
END_TEST

START_TEST(safety_joint_limit)
{
    P.joint_min[0] = -150 * D;
    P.joint_max[1] = 25 * D;
    init_node(0);
    ck_assert_int_eq(on_state(0, 1, -150, 25), 1); /* on the limit is inside */
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
    ck_assert_int_eq(on_state(0, 2, -150.01, 0), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_JOINT_LIMIT);
    ck_assert_int_eq(on_state(0, 3, 0, 25.01), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_JOINT_LIMIT);
    ck_assert_int_eq(on_state(0, 4, 0, 0), 1);
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
    /* back inside it holds the posture it has now, not the one before the limit */
    ck_assert_double_eq_tol(C.tau[0], 0.0, 1e-15);
}
END_TEST

/* The case that made the stack part from hrl-train: a joint past its limit on a learner tick. The
 * zero command there used to go out at once; the plant stepped on, the tick's output arrived stale
 * and was dropped, and the ticks after the spell ran on the output before it. Now the tick waits
 * for its output, takes it, answers zero, and the first tick back inside drives with it. */
START_TEST(lockstep_joint_limit_on_a_learner_tick)
{
    P.joint_max[1] = 25 * D;
    init_node(0);
    ck_assert_int_eq(on_state(0, 0, 0, 0), 0);
    ck_assert_int_eq(on_actor(0, 0, 0, 0.0), 1); /* output of tick 0: u = 0 */
    for (int k = 1; k < 10; k++) ck_assert_int_eq(on_state(0, k, 0, 30), 1);
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_JOINT_LIMIT);
    ck_assert_int_eq(on_state(0, 10, 0, 30), 0); /* past the limit, and still it waits */
    ck_assert(hrl_servo_waiting(&S));
    ck_assert_int_eq(on_actor(0, 10, 0, 0.5), 1); /* output of tick 10: u = 0.5 */
    assert_zero(HRL_SERVO_STATUS_T_SAFE_JOINT_LIMIT);
    ck_assert_int_eq(C.tick, 10);
    ck_assert_int_eq(on_state(0, 11, 0, 0), 1); /* back inside: driven by tick 10's output */
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
    ck_assert_double_eq_tol(C.tau[0], 10.172273596593, TOL);
    ck_assert_int_eq(S.stale_outputs, 0);
}
END_TEST

/* A non-finite state is the one zero that does not wait: the learner does not answer it. */
START_TEST(lockstep_nonfinite_state_on_a_learner_tick)
{
    lockstep_to_tick_9();
    hrl_robot_state_t st = state(0, 10, 0, 0);
    st.theta_dot[2] = NAN;
    ck_assert_int_eq(hrl_servo_on_state(&S, &st, &C), 1);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_NONFINITE);
    ck_assert(!hrl_servo_waiting(&S));
    /* finite but beyond any physical value: the learner refuses it too (issue 17), so the servo
     * answers at once with zero torque rather than wait for an output that will not come */
    const double huge[] = {1e200, -1e200, 1e4};
    for (int i = 0; i < 6; i++) {
        lockstep_to_tick_9();
        st = state(0, 10, 0, 0);
        if (i < 3) st.theta[i] = huge[i] * 10;
        else st.theta_dot[i - 3] = huge[i - 3];
        ck_assert_msg(hrl_servo_on_state(&S, &st, &C) == 1, "component %d: waits for the learner", i);
        assert_zero(HRL_SERVO_STATUS_T_SAFE_NONFINITE);
        ck_assert(!hrl_servo_waiting(&S));
    }
}
END_TEST

/* ---- clocked ---------------------------------------------------------------------------------- */
/* clocked: a command at monotonic time t_us, its (trial, tick) checked */
static void period_at(int64_t t_us, int32_t trial, int64_t tick)
{
    memset(&C, 0x5a, sizeof C);
    hrl_servo_clocked(&S, t_us, &C);
    ck_assert_int_eq(C.trial, trial);
    ck_assert_int_eq(C.tick, tick);
    ck_assert_int_eq(C.utime, t_us);
}

START_TEST(clocked_no_state_and_stale)
{
    init_node(1);
    trial_msg(1, HRL_TRIAL_T_PHASE_START);
    period_at(1000, 1, 0);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_NO_STATE);
    hrl_robot_state_t st = state(1, 0, 0, 10);
    ck_assert_int_eq(hrl_servo_on_state_at(&S, &st, 10000, &C), 0);
    period_at(15000, 1, 14); /* exactly max_state_age_us = 5000 old: still fresh */
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
    ck_assert_int_eq(S.state_age_us, 5000);
    period_at(15001, 1, 15);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_STALE_STATE);
    hrl_servo_status_t ss;
    hrl_servo_status(&S, &ss);
    ck_assert_int_eq(ss.state_age_us, 5001);
    ck_assert_int_eq(ss.mode, HRL_SERVO_STATUS_T_MODE_CLOCKED);
    ck_assert_int_eq(ss.periods, 3);
    ck_assert_int_eq(ss.trial, 1);
    ck_assert_int_eq(ss.tick, 15);
    st.tick = 14;
    hrl_servo_on_state_at(&S, &st, 15500, &C);
    period_at(16000, 1, 16);
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
}
END_TEST

/* Who numbers what on the robot (docs/stack.md): the planner's START owns the trial, the servo the
 * tick; no state, whatever it carries, starts, ends or renumbers a trial. */
START_TEST(clocked_servo_owns_trial_and_tick)
{
    init_node(1);
    period_at(5000, 0, 0); /* before any START: trial 0, ticks from the first period */
    period_at(6000, 0, 1);
    /* states with a trial this servo did not start (forged, another stack): rejected */
    hrl_robot_state_t st = state(7, 100, 0, 0);
    ck_assert_int_eq(hrl_servo_on_state_at(&S, &st, 6100, &C), -1);
    ck_assert(!S.have_state);
    trial_msg(4, HRL_TRIAL_T_PHASE_START);
    trial_msg(4, HRL_TRIAL_T_PHASE_START); /* resent: changes nothing */
    period_at(7003, 4, 0);
    period_at(8001, 4, 1);
    trial_msg(4, HRL_TRIAL_T_PHASE_START); /* resent during the trial: no restart */
    period_at(9000, 4, 2);
    period_at(12300, 4, 5); /* periods missed: the tick is the trial's time in ms */
    period_at(12310, 4, 6); /* early: never the same tick twice */
    /* a state from far ahead in this trial is used as the latest measurement, no more: the ticks
     * stay the servo's */
    st = state(4, 1000000, 0, 0);
    ck_assert_int_eq(hrl_servo_on_state_at(&S, &st, 12500, &C), 0);
    period_at(13000, 4, 7);
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
    /* a state of the next trial before its START: foreign */
    st = state(5, 0, 0, 0);
    ck_assert_int_eq(hrl_servo_on_state_at(&S, &st, 13100, &C), -1);
    /* END of another trial changes nothing; END of this one: between trials */
    trial_msg(3, HRL_TRIAL_T_PHASE_END);
    period_at(14000, 4, 8);
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
    trial_msg(4, HRL_TRIAL_T_PHASE_END);
    period_at(15000, 4, 9);
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_DAMP);
    /* a new run's planner counts from 1 again: a START of another number is a new trial */
    trial_msg(1, HRL_TRIAL_T_PHASE_START);
    period_at(16000, 1, 0);
    period_at(17000, 1, 1);
}
END_TEST

START_TEST(clocked_latest_output)
{
    init_node(1);
    trial_msg(1, HRL_TRIAL_T_PHASE_START);
    for (int k = 0; k <= 12; k++) period_at(1000 * k, 1, k);
    hrl_robot_state_t st = state(1, 12, 0, 0);
    hrl_servo_on_state_at(&S, &st, 12000, &C);
    ck_assert_int_eq(on_actor(1, 10, 10, 0), 0); /* lags the state: normal when clocked */
    period_at(13000, 1, 13);
    ck_assert_double_eq_tol(C.tau[0], 2.575330556548, TOL);
    ck_assert_int_eq(on_actor(1, 5, 50, 0), 0); /* older than the one held: stale */
    ck_assert_int_eq(S.stale_outputs, 1);
    ck_assert_int_eq(on_actor(1, 14, 50, 0), 0); /* from a tick not yet commanded: stale */
    ck_assert_int_eq(on_actor(2, 10, 50, 0), 0); /* of a trial not started: stale */
    ck_assert_int_eq(S.stale_outputs, 3);
    period_at(14000, 1, 14);
    ck_assert_double_eq_tol(C.tau[0], 2.575330556548, TOL);
    hrl_servo_status_t ss;
    hrl_servo_status(&S, &ss);
    ck_assert_int_eq(ss.output_age_ticks, 4);
    /* the next trial: the old output never drives it; until the learner answers, the posture is held */
    trial_msg(1, HRL_TRIAL_T_PHASE_END);
    trial_msg(2, HRL_TRIAL_T_PHASE_START);
    st = state(1, 14, 20, 0);
    hrl_servo_on_state_at(&S, &st, 14900, &C);
    period_at(15000, 2, 0);
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
    ck_assert_double_eq_tol(C.tau[0], 0.0, 1e-15);
    ck_assert_int_eq(on_actor(1, 14, 50, 0), 0);
    ck_assert_int_eq(S.stale_outputs, 4);
    /* a repeated state is fine when clocked (latest value wins) */
    ck_assert_int_eq(hrl_servo_on_state_at(&S, &st, 15500, &C), 0);
}
END_TEST

/* Between trials the motors get [servo] between_trials, never the last trial's output. */
START_TEST(clocked_between_trials)
{
    const int idles[] = {HRL_SERVO_IDLE_DAMP, HRL_SERVO_IDLE_ZERO, HRL_SERVO_IDLE_HOLD,
                         HRL_SERVO_IDLE_STRAIGHT};
    for (int i = 0; i < 4; i++) {
        P.idle = idles[i];
        P.idle_kd = 2.5;
        init_node(1);
        hrl_robot_state_t st = state(0, 0, 10, 0);
        hrl_servo_on_state_at(&S, &st, 0, &C);
        for (int pass = 0; pass < 2; pass++) {
            /* pass 0: before the first trial; pass 1: after a trial's END */
            period_at(1000 + 100000 * pass, pass, pass ? 100 : 0);
            ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
            if (P.idle == HRL_SERVO_IDLE_DAMP) {
                ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_DAMP);
                ck_assert_double_eq(C.kd[0], 2.5);
                ck_assert_double_eq(C.kd[1], 2.5);
            } else if (P.idle == HRL_SERVO_IDLE_ZERO) {
                ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_ZERO);
            } else if (P.idle == HRL_SERVO_IDLE_HOLD) {
                ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
                ck_assert_double_eq_tol(C.tau[0], 0.0, 1e-15); /* holds where it is */
            } else {
                /* PD from 10 deg to straight, 2.6 N m, under the 5 N m clamp */
                ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
                ck_assert_double_eq_tol(C.tau[0], -24.0 * hrl_servo_h(2.6 / 24.0), 1e-9);
                ck_assert(fabs(C.tau[0]) <= P.idle_tau_max);
            }
            if (pass) break;
            trial_msg(1, HRL_TRIAL_T_PHASE_START);
            period_at(2000, 1, 0);
            st = state(1, 0, 10, 0);
            hrl_servo_on_state_at(&S, &st, 2000, &C);
            ck_assert_int_eq(on_actor(1, 0, 50, 0.5), 0);
            period_at(3000, 1, 1);
            ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_TORQUE);
            ck_assert(C.tau[0] > 10.0); /* driving to 50 deg */
            for (int k = 2; k < 100; k++) period_at(2000 + 1000 * k, 1, k);
            trial_msg(1, HRL_TRIAL_T_PHASE_END);
            st = state(1, 99, 10, 0);
            hrl_servo_on_state_at(&S, &st, 100900, &C);
        }
    }
}
END_TEST

START_TEST(clocked_estop)
{
    init_node(1);
    trial_msg(1, HRL_TRIAL_T_PHASE_START);
    hrl_robot_state_t st = state(0, 1, 0, 0);
    hrl_servo_on_state_at(&S, &st, 0, &C);
    op(HRL_OPERATOR_T_CMD_ESTOP);
    hrl_servo_clocked(&S, 10, &C);
    assert_zero(HRL_SERVO_STATUS_T_SAFE_ESTOP);
    op(HRL_OPERATOR_T_CMD_CLEAR);
    hrl_servo_clocked(&S, 20, &C);
    ck_assert_int_eq(S.safety, HRL_SERVO_STATUS_T_SAFE_OK);
}
END_TEST

START_TEST(zero_command_and_done)
{
    init_node(0);
    on_state(2, 7, 0, 0);
    hrl_servo_zero(&S, 99, &C);
    ck_assert_int_eq(C.mode, HRL_JOINT_COMMAND_T_MODE_ZERO);
    ck_assert_int_eq(C.tick, 7);
    ck_assert_int_eq(C.trial, 2);
    ck_assert_int_eq(C.utime, 99);
    ck_assert(!S.done);
    trial_msg(2, HRL_TRIAL_T_PHASE_DONE);
    ck_assert(S.done);
}
END_TEST

START_TEST(session_in_every_command)
{
    ck_assert_int_eq(P.session, 0);
    P.session = 0x7edcba9876543210LL;
    init_node(0);
    /* a command made at once, one completed by the learner's output, a zero one under e-stop, the
     * shutdown zero, and clocked commands: every one carries the session */
    ck_assert_int_eq(on_state(1, 1, 10, 0), 1);
    ck_assert(C.session == P.session);
    for (int k = 2; k < 10; k++) on_state(1, k, 10, 0);
    memset(&C, 0x5a, sizeof C);
    ck_assert_int_eq(on_state(1, 10, 10, 0), 0);
    ck_assert_int_eq(on_actor(1, 10, 20, 0.1), 1);
    ck_assert(C.session == P.session && C.mode == HRL_JOINT_COMMAND_T_MODE_TORQUE);
    op(HRL_OPERATOR_T_CMD_ESTOP);
    memset(&C, 0x5a, sizeof C);
    ck_assert_int_eq(on_state(1, 11, 10, 0), 1);
    ck_assert(C.session == P.session && C.mode == HRL_JOINT_COMMAND_T_MODE_ZERO);
    memset(&C, 0x5a, sizeof C);
    hrl_servo_zero(&S, 5, &C);
    ck_assert(C.session == P.session);
    init_node(1);
    memset(&C, 0x5a, sizeof C);
    hrl_servo_clocked(&S, 1000, &C);
    ck_assert(C.session == P.session);

    hrl_cfg_t *cfg = hrl_cfg_new();
    hrl_servo_params_t q;
    ck_assert_int_eq(hrl_servo_params_from_config(&q, cfg), 0);
    ck_assert_int_eq(q.session, 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "servo.session=9223372036854775807"), 0);
    ck_assert_int_eq(hrl_servo_params_from_config(&q, cfg), 0);
    ck_assert(q.session == INT64_MAX);
    hrl_cfg_free(cfg);
    cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "servo.session=-1");
    ck_assert_int_eq(hrl_servo_params_from_config(&q, cfg), -1);
    hrl_cfg_free(cfg);
}
END_TEST

/* ---- the e-stop latch against OPERATOR copies in any order (tests/unit/op_scenario.h) ---------- */
static void servo_send(void *n, const hrl_operator_t *op) { hrl_servo_on_operator(n, op); }
static int servo_latched(void *n) { return ((hrl_servo_t *)n)->estop != 0; }
static void servo_reset(void *n) { (void)n; init_node(1); }
START_TEST(estop_latch_against_stale_clears)
{
    init_node(1);
    op_scenario_fixed(&S, servo_send, servo_latched);
    op_scenario_random(&S, servo_send, servo_latched, servo_reset);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("servo");
    TCase *law = tcase_create("law");
    tcase_add_checked_fixture(law, setup, NULL);
    tcase_add_test(law, gains_in_si);
    tcase_add_test(law, h_shape);
    tcase_add_test(law, law_hand_values);
    tcase_add_test(law, law_saturates);
    tcase_add_test(law, law_clamp_and_sign);
    tcase_add_test(law, law_hold_joint);
    tcase_add_test(law, params_from_config);
    suite_add_tcase(s, law);
    TCase *ls = tcase_create("lockstep");
    tcase_add_checked_fixture(ls, setup, NULL);
    tcase_add_test(ls, lockstep_waits_on_tenth_ticks);
    tcase_add_test(ls, lockstep_learner_every);
    tcase_add_test(ls, lockstep_rejects_old_and_duplicate_states);
    tcase_add_test(ls, lockstep_new_trial_drops_pending);
    tcase_add_test(ls, lockstep_tick0_after_phase_start);
    tcase_add_test(ls, lockstep_early_output);
    tcase_add_test(ls, hold_posture_without_output);
    tcase_add_test(ls, hold_joint_in_node);
    tcase_add_test(ls, torque_clamped_always);
    tcase_add_test(ls, lockstep_only_the_next_state);
    tcase_add_test(ls, lockstep_end_any_time_no_wait);
    suite_add_tcase(s, ls);
    TCase *sf = tcase_create("safety");
    tcase_add_checked_fixture(sf, setup, NULL);
    tcase_add_test(sf, safety_estop_latches);
    tcase_add_test(sf, safety_stop);
    tcase_add_test(sf, safety_nonfinite_state);
    tcase_add_test(sf, safety_nonfinite_output);
    tcase_add_test(sf, safety_joint_limit);
    tcase_add_test(sf, lockstep_joint_limit_on_a_learner_tick);
    tcase_add_test(sf, lockstep_nonfinite_state_on_a_learner_tick);
    tcase_add_test(sf, clocked_no_state_and_stale);
    tcase_add_test(sf, clocked_servo_owns_trial_and_tick);
    tcase_add_test(sf, clocked_latest_output);
    tcase_add_test(sf, clocked_between_trials);
    tcase_add_test(sf, clocked_estop);
    tcase_add_test(sf, estop_latch_against_stale_clears);
    tcase_add_test(sf, zero_command_and_done);
    tcase_add_test(sf, session_in_every_command);
    suite_add_tcase(s, sf);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
