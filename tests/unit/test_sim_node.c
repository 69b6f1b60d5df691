/* Unit tests of the simulator's message logic (sim/sim_node.c): trial starts, lockstep ticks, bad
 * commands counted and never applied, the three command modes, e-stop, status, the session check
 * (a command of another session never steps the sim; the e-stop is taken from anyone), and two
 * nodes fed the same messages publishing the same states bit for bit. */
#include <check.h>

#include "op_scenario.h"
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "sim/sim_node.h"

#define D HRL_DEG

static hrl_sim_node_t N;
static hrl_robot_state_t S;

static void setup(void)
{
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    hrl_robot_supine(&p.robot);
    ck_assert_int_eq(hrl_sim_node_init(&N, &p), 0);
}
static void teardown(void) { hrl_sim_node_free(&N); }

static hrl_trial_t start_msg(int32_t trial)
{
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = trial;
    t.phase = HRL_TRIAL_T_PHASE_START;
    t.start_theta[0] = 90 * D;
    return t;
}

static hrl_joint_command_t cmd(int64_t tick, int32_t trial, double h, double k)
{
    hrl_joint_command_t c;
    memset(&c, 0, sizeof c);
    c.tick = tick;
    c.trial = trial;
    c.mode = HRL_JOINT_COMMAND_T_MODE_TORQUE;
    c.tau[0] = h;
    c.tau[1] = k;
    return c;
}

START_TEST(nothing_before_a_trial)
{
    hrl_joint_command_t c = cmd(0, 0, 1, 1);
    ck_assert_int_lt(hrl_sim_node_on_command(&N, &c, &S), 0);
    ck_assert_int_eq(N.rejected, 1);
    ck_assert_int_eq(N.last_reject, HRL_SIM_REJECT_INACTIVE);
    hrl_trial_t t = start_msg(3);
    t.phase = HRL_TRIAL_T_PHASE_END;
    ck_assert_int_eq(hrl_sim_node_on_trial(&N, &t, &S), 0);
    ck_assert(!N.active);
}
END_TEST

START_TEST(start_then_lockstep)
{
    hrl_trial_t t = start_msg(4);
    ck_assert_int_eq(hrl_sim_node_on_trial(&N, &t, &S), 1);
    ck_assert_int_eq(S.tick, 0);
    ck_assert_int_eq(S.trial, 4);
    ck_assert_double_eq_tol(S.theta[0], 90 * D, 1e-12);
    ck_assert_int_eq(S.contacts, 15);
    for (int k = 0; k < 10; k++) {
        hrl_joint_command_t c = cmd(k, 4, -3.0, 0.5);
        ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
        ck_assert_int_eq(S.tick, k + 1);
        ck_assert_int_eq(S.utime, (k + 1) * 1000);
        ck_assert(S.tau[0] == -3.0 && S.tau[1] == 0.5);
    }
    ck_assert_int_eq(N.steps, 10);
    ck_assert_int_eq(N.rejected, 0);
    /* a new trial restarts the ticks; simulated time keeps going */
    t = start_msg(5);
    ck_assert_int_eq(hrl_sim_node_on_trial(&N, &t, &S), 1);
    ck_assert_int_eq(S.tick, 0);
    ck_assert_int_eq(S.utime, 10000);
    ck_assert_int_eq(N.resets, 1 + 1);
    /* an older trial's START (a planner's stale resend) must not reset the running trial */
    hrl_joint_command_t c = cmd(0, 5, 0, 0);
    ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
    t = start_msg(4);
    ck_assert_int_eq(hrl_sim_node_on_trial(&N, &t, &S), 0);
    ck_assert_int_eq(N.trial, 5);
    ck_assert_int_eq(N.tick, 1);
    ck_assert_int_eq(N.resets, 2);
}
END_TEST

/* One forged TRIAL START must not take the sim away from the planner's trial (issue 17: trial =
 * INT32_MAX reset the sim and the stack stopped). The planner numbers its trials 1, 2, 3, ... (an
 * aborted one keeps its number), so only the next number starts a trial once one runs. Oracle:
 * through a START of every other number between each step, the sim keeps stepping the same trial,
 * tick after tick; then the planner's next START starts the next trial. */
START_TEST(start_only_the_planners_next_trial)
{
    hrl_trial_t t = start_msg(7);
    ck_assert_int_eq(hrl_sim_node_on_trial(&N, &t, &S), 1);
    const int32_t forged[] = {INT32_MAX, 9, 100, 8 + 1000, -1, 0, 6, 7, INT32_MIN};
    int64_t k = 0;
    for (int i = 0; i < (int)(sizeof forged / sizeof forged[0]); i++) {
        hrl_trial_t f = start_msg(forged[i]);
        f.start_theta[1] = 1.0;
        hrl_robot_state_t junk;
        ck_assert_int_le(hrl_sim_node_on_trial(&N, &f, &junk), 0);
        ck_assert_int_eq(N.trial, 7);
        hrl_joint_command_t c = cmd(k, 7, 0.1, 0.1);
        ck_assert_msg(hrl_sim_node_on_command(&N, &c, &S) == 1, "after a START of %d the trial stopped", forged[i]);
        ck_assert_int_eq(S.trial, 7);
        ck_assert_int_eq(S.tick, ++k);
    }
    t = start_msg(8);
    ck_assert_int_eq(hrl_sim_node_on_trial(&N, &t, &S), 1);
    ck_assert_int_eq(S.trial, 8);
    ck_assert_int_eq(S.tick, 0);
}
END_TEST

START_TEST(bad_commands_rejected_not_applied)
{
    hrl_trial_t t = start_msg(1);
    hrl_sim_node_on_trial(&N, &t, &S);
    hrl_robot_state_t before = S;
    const hrl_joint_command_t bad[] = {
        cmd(0, 1, NAN, 0), cmd(0, 1, 0, INFINITY), cmd(0, 1, 24.5, 0), cmd(0, 1, 0, -30),
        cmd(1, 1, 1, 1) /* early */, cmd(-1, 1, 1, 1) /* stale */, cmd(0, 2, 1, 1) /* other trial */};
    int n = sizeof bad / sizeof bad[0];
    for (int i = 0; i < n; i++) {
        memset(&S, 0x55, sizeof S);
        ck_assert_int_lt(hrl_sim_node_on_command(&N, &bad[i], &S), 0);
    }
    hrl_joint_command_t m = cmd(0, 1, 0, 0);
    m.mode = 9;
    ck_assert_int_lt(hrl_sim_node_on_command(&N, &m, &S), 0);
    m.mode = HRL_JOINT_COMMAND_T_MODE_DAMP;
    m.kd[0] = -1; /* negative damping would pump energy in */
    ck_assert_int_lt(hrl_sim_node_on_command(&N, &m, &S), 0);
    ck_assert_int_eq(N.rejected, n + 2);
    ck_assert_int_eq(N.steps, 0);
    ck_assert_int_eq(N.tick, 0);
    /* the limit itself is allowed, and the sim is exactly where it was */
    hrl_joint_command_t ok = cmd(0, 1, 0, 0);
    ck_assert_int_eq(hrl_sim_node_on_command(&N, &ok, &S), 1);
    hrl_sim_node_t ref;
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    hrl_robot_supine(&p.robot);
    hrl_sim_node_init(&ref, &p);
    hrl_robot_state_t r;
    hrl_sim_node_on_trial(&ref, &t, &r);
    ck_assert_int_eq(memcmp(&before, &r, sizeof r), 0);
    hrl_sim_node_on_command(&ref, &ok, &r);
    r.utime = S.utime;
    ck_assert_int_eq(memcmp(&S, &r, sizeof r), 0);
    hrl_sim_node_free(&ref);
    hrl_joint_command_t edge = cmd(1, 1, 24.0, -24.0);
    ck_assert_int_eq(hrl_sim_node_on_command(&N, &edge, &S), 1);
    /* a start with a NaN state is refused too */
    hrl_trial_t bt = start_msg(2);
    bt.start_theta_dot[2] = NAN;
    ck_assert_int_lt(hrl_sim_node_on_trial(&N, &bt, &S), 0);
    ck_assert_int_eq(N.trial, 1);
}
END_TEST

START_TEST(modes_zero_and_damp)
{
    /* upright with the hip spinning: MODE_ZERO lets it coast, MODE_DAMP brakes it */
    hrl_trial_t t = start_msg(1);
    t.start_theta[0] = 0;
    t.start_theta_dot[1] = 3.0;
    double rate[2];
    for (int mode = 0; mode < 2; mode++) {
        t.trial = 1 + mode; /* each start has its own trial number: a repeated one is ignored */
        hrl_sim_node_on_trial(&N, &t, &S);
        for (int k = 0; k < 20; k++) {
            hrl_joint_command_t c = cmd(k, 1 + mode, 5, 5); /* tau ignored in these modes */
            c.mode = mode ? HRL_JOINT_COMMAND_T_MODE_DAMP : HRL_JOINT_COMMAND_T_MODE_ZERO;
            c.kd[0] = c.kd[1] = 2.0;
            ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
            if (mode) ck_assert_double_lt(S.tau[0], 0.0);
            else ck_assert(S.tau[0] == 0.0 && S.tau[1] == 0.0);
        }
        rate[mode] = S.theta_dot[1];
    }
    ck_assert_double_lt(rate[1], rate[0] - 0.1);
}
END_TEST

START_TEST(estop_zeroes_torque)
{
    hrl_trial_t t = start_msg(1);
    hrl_sim_node_on_trial(&N, &t, &S);
    hrl_operator_t o;
    memset(&o, 0, sizeof o);
    o.command = HRL_OPERATOR_T_CMD_ESTOP;
    o.origin = "test";
    ck_assert_int_eq(hrl_sim_node_on_operator(&N, &o), 0);
    hrl_joint_command_t c = cmd(0, 1, 10, 10);
    ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
    ck_assert(S.tau[0] == 0.0 && S.fault == 1);
    o.command = HRL_OPERATOR_T_CMD_CLEAR;
    hrl_sim_node_on_operator(&N, &o);
    c = cmd(1, 1, 10, 10);
    hrl_sim_node_on_command(&N, &c, &S);
    ck_assert(S.tau[0] == 10.0 && S.fault == 0);
    o.command = HRL_OPERATOR_T_CMD_QUIT;
    ck_assert_int_eq(hrl_sim_node_on_operator(&N, &o), 1);
    hrl_sim_status_t st;
    hrl_sim_node_status(&N, 2.5, &st);
    ck_assert_int_eq(st.steps, 2);
    ck_assert_int_eq(st.tick, 2);
    ck_assert(st.real_time_factor == 2.5);
    ck_assert_double_eq_tol(st.energy, hrl_sim_energy(N.sim), 1e-12);
}
END_TEST

START_TEST(session_only_its_own)
{
    N.session = 0x5e55105e55105e5LL;
    hrl_joint_command_t c = cmd(0, 1, 1, 1);
    /* checked first: even before a trial, a foreign command is counted as foreign */
    ck_assert_int_lt(hrl_sim_node_on_command(&N, &c, &S), 0);
    ck_assert_int_eq(N.last_reject, HRL_SIM_REJECT_SESSION);
    hrl_trial_t t = start_msg(1);
    ck_assert_int_eq(hrl_sim_node_on_trial(&N, &t, &S), 1);
    hrl_robot_state_t s0 = S;
    /* the current tick and trial, valid torques: only the session is wrong */
    const int64_t others[] = {0, 1, -1, 0x5e55105e55105e4LL, INT64_MAX};
    for (unsigned i = 0; i < sizeof others / sizeof others[0]; i++) {
        c.session = others[i];
        ck_assert_int_lt(hrl_sim_node_on_command(&N, &c, &S), 0);
        ck_assert_int_eq(N.last_reject, HRL_SIM_REJECT_SESSION);
    }
    ck_assert_int_eq(N.rejected_session, 6);
    ck_assert_int_eq(N.rejected, 6);
    ck_assert_int_eq(N.steps, 0);
    ck_assert_int_eq(N.tick, 0);
    ck_assert_int_eq(memcmp(&s0, &S, sizeof S), 0); /* out untouched on a rejection */
    c.session = N.session;
    ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
    ck_assert_int_eq(S.tick, 1);
    ck_assert(S.tau[0] == 1.0);
    /* the real command of the next tick after a foreign one of that same tick still steps */
    hrl_joint_command_t f = cmd(1, 1, -5, -5);
    ck_assert_int_lt(hrl_sim_node_on_command(&N, &f, &S), 0);
    c = cmd(1, 1, 2, 2);
    c.session = N.session;
    ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
    ck_assert(S.tau[0] == 2.0);
    ck_assert_int_eq(N.rejected_session, 7);
    ck_assert_int_eq(N.steps, 2);
}
END_TEST

START_TEST(session_default_zero)
{
    /* nothing configured: session 0 is obeyed, a configured stack's commands are not */
    ck_assert_int_eq(N.session, 0);
    hrl_trial_t t = start_msg(1);
    hrl_sim_node_on_trial(&N, &t, &S);
    hrl_joint_command_t c = cmd(0, 1, 1, 1);
    c.session = 12345;
    ck_assert_int_lt(hrl_sim_node_on_command(&N, &c, &S), 0);
    c.session = 0;
    ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
    ck_assert_int_eq(N.rejected_session, 1);
}
END_TEST

START_TEST(session_from_config)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_sim_node_session_from_config(cfg), 0);
    ck_assert_ptr_null(hrl_cfg_error(cfg));
    ck_assert_int_eq(hrl_cfg_set(cfg, "sim.session=9007199254740993"), 0);
    ck_assert_int_eq(hrl_sim_node_session_from_config(cfg), 9007199254740993LL); /* > 2^53: not a double */
    hrl_cfg_free(cfg);
    cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "sim.session=-3"), 0);
    hrl_sim_node_session_from_config(cfg);
    ck_assert_ptr_nonnull(hrl_cfg_error(cfg));
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(cfg), "session"));
    hrl_cfg_free(cfg);
}
END_TEST

START_TEST(estop_from_anyone_wins)
{
    /* OPERATOR has no session: an e-stop from an unknown origin, before any trial, latches, and the
     * stack's own commands then step with zero torque until CLEAR */
    N.session = 777;
    hrl_operator_t o;
    memset(&o, 0, sizeof o);
    o.command = HRL_OPERATOR_T_CMD_ESTOP;
    o.seq = -12345;
    o.origin = "stranger:1";
    hrl_sim_node_on_operator(&N, &o);
    hrl_trial_t t = start_msg(2);
    hrl_sim_node_on_trial(&N, &t, &S);
    ck_assert_int_eq(S.fault, 1);
    for (int k = 0; k < 5; k++) {
        hrl_joint_command_t c = cmd(k, 2, 20, -20);
        c.session = 777;
        ck_assert_int_eq(hrl_sim_node_on_command(&N, &c, &S), 1);
        ck_assert(S.tau[0] == 0.0 && S.tau[1] == 0.0 && S.fault == 1);
    }
    /* a TRIAL restart does not lift it either */
    t = start_msg(3);
    hrl_sim_node_on_trial(&N, &t, &S);
    hrl_joint_command_t c = cmd(0, 3, 20, -20);
    c.session = 777;
    hrl_sim_node_on_command(&N, &c, &S);
    ck_assert(S.tau[0] == 0.0 && S.fault == 1);
    o.command = HRL_OPERATOR_T_CMD_CLEAR;
    hrl_sim_node_on_operator(&N, &o);
    c = cmd(1, 3, 20, -20);
    c.session = 777;
    hrl_sim_node_on_command(&N, &c, &S);
    ck_assert(S.tau[0] == 20.0 && S.fault == 0);
}
END_TEST

START_TEST(two_nodes_bit_for_bit)
{
    hrl_sim_node_t b;
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    hrl_robot_supine(&p.robot);
    p.noise[HRL_SENSOR_PITCH] = 0.2 * D;
    hrl_sim_node_free(&N);
    hrl_sim_node_init(&N, &p);
    hrl_sim_node_init(&b, &p);
    hrl_robot_state_t sb;
    for (int trial = 1; trial <= 2; trial++) {
        hrl_trial_t t = start_msg(trial);
        hrl_sim_node_on_trial(&N, &t, &S);
        hrl_sim_node_on_trial(&b, &t, &sb);
        ck_assert_int_eq(memcmp(&S, &sb, sizeof S), 0);
        for (int k = 0; k < 1500; k++) {
            /* a crude servo on the published state, so the commands depend on the states */
            hrl_joint_command_t c = cmd(k, trial, -8.0 - 5.0 * S.theta[1], 3.0 * sin(k * 0.01));
            hrl_sim_node_on_command(&N, &c, &S);
            hrl_sim_node_on_command(&b, &c, &sb);
            ck_assert_int_eq(memcmp(&S, &sb, sizeof S), 0);
        }
    }
    hrl_sim_node_free(&b);
}
END_TEST

/* ---- the e-stop latch against OPERATOR copies in any order (tests/unit/op_scenario.h) ---------- */
static void sim_send(void *n, const hrl_operator_t *op) { hrl_sim_node_on_operator(n, op); }
static int sim_latched(void *n) { return ((hrl_sim_node_t *)n)->estop; }
static void sim_reset(void *n) { (void)n; teardown(); setup(); }
START_TEST(estop_latch_against_stale_clears)
{
    op_scenario_fixed(&N, sim_send, sim_latched);
    op_scenario_random(&N, sim_send, sim_latched, sim_reset);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("sim_node");
    TCase *c = tcase_create("node");
    tcase_add_checked_fixture(c, setup, teardown);
    tcase_set_timeout(c, 60);
    tcase_add_test(c, nothing_before_a_trial);
    tcase_add_test(c, start_then_lockstep);
    tcase_add_test(c, start_only_the_planners_next_trial);
    tcase_add_test(c, bad_commands_rejected_not_applied);
    tcase_add_test(c, modes_zero_and_damp);
    tcase_add_test(c, estop_zeroes_torque);
    tcase_add_test(c, session_only_its_own);
    tcase_add_test(c, session_default_zero);
    tcase_add_test(c, session_from_config);
    tcase_add_test(c, estop_from_anyone_wins);
    tcase_add_test(c, estop_latch_against_stale_clears);
    tcase_add_test(c, two_nodes_bit_for_bit);
    suite_add_tcase(s, c);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
