/* Unit tests of the trial logic (learn/node/): the learner node's answers and events (waits for the
 * sub-goal, reached, fall, time-out, stood, early states), the planner node's lifecycle (first
 * sub-goal, the next one, the deferred goal update, the run's end, no revisits), and both
 * checkpoints round-tripping. */
#include <check.h>

#include "op_scenario.h"
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"

#define D (3.14159265358979323846 / 180.0)

static hrl_cfg_t *cfg;
static hrl_learner_t ln;
static hrl_learner_out_t lo;

/* The states below are hand-made for the supine reading (hrl_robot_supine) */
static void supine(hrl_cfg_t *c)
{
    hrl_cfg_set(c, "robot.hip_sign=1");
    hrl_cfg_set(c, "robot.foot_heel=0.03");
    hrl_cfg_set(c, "robot.lying_deg=90,0,0");
}

static void lsetup(void)
{
    cfg = hrl_cfg_new();
    supine(cfg);
    ck_assert_int_eq(hrl_learner_init(&ln, cfg, 3), 0);
}
static void lteardown(void)
{
    hrl_learner_free(&ln);
    hrl_cfg_free(cfg);
}

static hrl_robot_state_t state(int32_t trial, int64_t tick, double t0, double t1, double t2)
{
    hrl_robot_state_t s;
    memset(&s, 0, sizeof s);
    s.trial = trial;
    s.tick = tick;
    s.theta[0] = t0 * D;
    s.theta[1] = t1 * D;
    s.theta[2] = t2 * D;
    return s;
}

/* TRIAL START with the start posture (deg) */
static void start_at(int32_t trial, const double deg[3])
{
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = trial;
    t.phase = HRL_TRIAL_T_PHASE_START;
    for (int i = 0; i < 3; i++) t.start_theta[i] = deg[i] * D;
    hrl_learner_on_trial(&ln, &t, &lo);
}
/* ... (theta0 deg, theta1 = theta2 = 0) */
static void start_from(int32_t trial, double theta0_deg)
{
    const double deg[3] = {theta0_deg, 0, 0};
    start_at(trial, deg);
}
/* ... lying, as the planner's [planner] start_deg */
static void start(int32_t trial) { start_from(trial, 90); }

static void subgoal(int32_t trial, int32_t step, int cell, const double theta_deg[3], int is_final)
{
    hrl_subgoal_t sg;
    memset(&sg, 0, sizeof sg);
    sg.trial = trial;
    sg.step = step;
    sg.cell = cell;
    sg.is_final = (int8_t)is_final;
    double th[3] = {theta_deg[0] * D, theta_deg[1] * D, theta_deg[2] * D};
    hrl_kin_posture(&ln.robot, th, sg.posture);
    hrl_learner_on_subgoal(&ln, &sg, &lo);
}

START_TEST(learner_waits_for_its_subgoal)
{
    start(1);
    hrl_robot_state_t s = state(1, 0, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_output, 0); /* no sub-goal yet: the state waits */
    const double goal[3] = {90, -50, 0};
    subgoal(1, 0, 11, goal, 0);
    ck_assert_int_eq(lo.has_output, 1);
    ck_assert_int_eq(lo.output.tick, 0);
    ck_assert_int_eq(lo.output.trial, 1);
    ck_assert_int_eq(lo.output.active, 1);
    ck_assert_double_eq_tol(lo.output.theta_hat[0], -50 * D, 1e-12);
    ck_assert_double_eq_tol(lo.output.theta_hat[1], 0.0, 1e-12);
    /* ticks between learner steps are not answered */
    s = state(1, 5, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_output + lo.has_event, 0);
    s = state(1, 10, 90, -1, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_output, 1);
    ck_assert_int_eq(lo.output.tick, 10);
    /* a sub-goal for another step or trial is refused */
    subgoal(1, 3, 7, goal, 0);
    ck_assert_int_eq(lo.has_output, 0);
    ck_assert_int_eq(ln.rejected, 1);
}
END_TEST

START_TEST(learner_reached_waits_then_answers_with_the_next_module)
{
    start(1);
    const double goal[3] = {90, -50, 0};
    subgoal(1, 0, 11, goal, 0);
    hrl_robot_state_t s = state(1, 0, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    /* within 10 deg of the sub-goal in (theta_m, theta1, theta2): 5 deg off in theta1 */
    s = state(1, 10, 90, -45, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_event, 1);
    ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_REACHED);
    ck_assert_int_eq(lo.event.step, 0);
    ck_assert_int_eq(lo.has_output, 0); /* waits for the planner */
    ck_assert_int_eq(lo.ended, 0);
    const double next[3] = {90, -100, 0};
    subgoal(1, 1, 7, next, 0);
    ck_assert_int_eq(lo.has_output, 1);
    ck_assert_int_eq(lo.output.tick, 10); /* the answer to the state that reached it */
    ck_assert_int_eq(lo.output.step, 1);
    ck_assert_double_eq_tol(lo.output.theta_hat[0], -100 * D, 1e-12);
    ck_assert_int_eq(hrl_lower_modules(ln.lower), 2);
}
END_TEST

/* [lower] chain_values (ours): a module that reaches its sub-goal before any stand-up went through
 * it is paid the next module's value at the arrival state, V_next(x), instead of 0, once the
 * planner has named the next sub-goal. Oracle: the first module's new critic unit holds the TD
 * target r dt + r_final (critic_init = target), so between a run with and one without chaining it
 * differs by exactly V_next; after the first stand-up through the cell the velocity reward (20) is
 * paid as before; a trial stopped between the arrival and the next sub-goal pays 0. */
static double chained_unit(int chain, int stop_before_next, int after_success)
{
    hrl_learner_free(&ln);
    if (chain) hrl_cfg_set(cfg, "lower.chain_values=true");
    ck_assert_int_eq(hrl_learner_init(&ln, cfg, 3), 0);
    hrl_ac_t *m7 = hrl_lower_module(ln.lower, 7);
    double c[6] = {0}, v = 0.7, w[2] = {0, 0};
    hrl_ingnet_add(hrl_ac_critic(m7), c, &v); /* V_7 = 0.7 everywhere */
    hrl_ingnet_add(hrl_ac_actor(m7), c, w);
    if (after_success) {
        const int cells[1] = {11};
        const double td[1][3] = {{0, -45 * D, 0}};
        hrl_lower_on_success(ln.lower, 1, cells, td);
    }
    start(1);
    const double goal[3] = {90, -50, 0}, next[3] = {90, -100, 0};
    subgoal(1, 0, 11, goal, 0);
    hrl_robot_state_t s = state(1, 0, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    s = state(1, 10, 90, -45, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_REACHED);
    hrl_ac_t *m11 = hrl_lower_find(ln.lower, 11);
    if (stop_before_next) {
        hrl_trial_t t;
        memset(&t, 0, sizeof t);
        t.trial = 1;
        t.phase = HRL_TRIAL_T_PHASE_END;
        hrl_learner_on_trial(&ln, &t, &lo);
    } else {
        subgoal(1, 1, 7, next, 0);
        ck_assert_int_eq(lo.has_output, 1);
    }
    ck_assert_int_eq(hrl_ac_units(m11), 1);
    ck_assert_int_eq(hrl_ac_updates(m11), 1);
    return hrl_ingnet_weights_c(hrl_ac_critic(m11))[0];
}

START_TEST(learner_chain_values_pays_the_next_modules_value)
{
    double plain = chained_unit(0, 0, 0), chained = chained_unit(1, 0, 0);
    ck_assert_msg(fabs(chained - plain - 0.7) < 1e-12, "chained %.15f, plain %.15f", chained, plain);
    ck_assert_double_eq_tol(chained_unit(1, 1, 0), plain, 1e-15); /* stopped: 0 */
    hrl_cfg_set(cfg, "lower.chain_values=false");
    double plain_s = chained_unit(0, 0, 1);
    ck_assert_msg(fabs(plain_s - plain) > 0.1, "the velocity reward was not paid: %g", plain_s);
    ck_assert_double_eq_tol(chained_unit(1, 0, 1), plain_s, 1e-15); /* after a stand-up: (20) */
}
END_TEST

START_TEST(learner_fall_after_leaving_the_ground)
{
    start(1);
    const double goal[3] = {60, -100, 0};
    subgoal(1, 0, 6, goal, 0);
    hrl_robot_state_t s = state(1, 0, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    /* lying: the head is on the ground, but it has never left it: no fall */
    s = state(1, 10, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_event, 0);
    /* the trunk lifted 60 deg: the head is 0.35 m up */
    s = state(1, 20, 90, -60, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_event, 0);
    /* and back on the ground */
    s = state(1, 30, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_event, 1);
    ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_FALL);
    ck_assert_int_eq(lo.ended, 1);
    ck_assert_int_eq(lo.has_output, 0);
    ck_assert(lo.event.perf_index > 0.0);
    /* nothing more in this trial */
    s = state(1, 40, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_output + lo.has_event, 0);
}
END_TEST

/* Prone (the default model): the hip rises 0.34 m while the head stays on the ground, then sags back.
 * A fall with [trial] fall_by = head_or_hip (the default), none with fall_by = head. */
static int hip_up_and_down_is_a_fall(const char *fall_by)
{
    /* the fixture's learner again, on the default (prone) model */
    hrl_learner_free(&ln);
    hrl_cfg_free(cfg);
    cfg = hrl_cfg_new();
    if (fall_by) hrl_cfg_set(cfg, fall_by);
    ck_assert_int_eq(hrl_learner_init(&ln, cfg, 3), 0);
    const double path[3][3] = {{106.9, 8.5, -8.4}, {90, -50, 0}, {106.9, 8.5, -8.4}};
    start_at(1, path[0]); /* the prone model's lying posture */
    const double goal[3] = {60, -50, 25};
    subgoal(1, 0, 26, goal, 0);
    int fell = 0;
    for (int k = 0; k < 3; k++) {
        hrl_pose_t pose;
        hrl_robot_state_t s = state(1, 10 * k, path[k][0], path[k][1], path[k][2]);
        hrl_kin_pose(&ln.robot, s.theta, &pose);
        double ankle = hrl_kin_ankle_height(&ln.robot, s.theta);
        ck_assert_msg(ankle + pose.head[1] < 0.05, "the head stays on the ground (%g m)", ankle + pose.head[1]);
        if (k == 1) ck_assert_double_gt(ankle + pose.hip[1], 0.3);
        if (k == 2) ck_assert_double_lt(ankle + pose.hip[1], 0.05);
        hrl_learner_on_state(&ln, &s, &lo);
        fell |= lo.has_event && lo.event.kind == HRL_LOWER_EVENT_T_KIND_FALL;
    }
    return fell;
}

START_TEST(learner_fall_by_head_ignores_the_hip)
{
    ck_assert_int_eq(hip_up_and_down_is_a_fall(NULL), 1);
    ck_assert_int_eq(hip_up_and_down_is_a_fall("trial.fall_by=head"), 0);
}
END_TEST

START_TEST(learner_timeout_at_2_T_plus_1)
{
    start(1);
    const double goal[3] = {60, -100, 0};
    subgoal(1, 0, 6, goal, 0);
    int64_t tick;
    for (tick = 0; tick <= 3000; tick += 10) {
        hrl_robot_state_t s = state(1, tick, 90, 0, 0);
        hrl_learner_on_state(&ln, &s, &lo);
        if (lo.has_event) break;
        ck_assert_int_eq(lo.has_output, 1);
    }
    ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_TIMEOUT);
    ck_assert_int_eq(tick, 2000); /* T = 0 sub-goals reached: 2 (0 + 1) s */
    ck_assert_int_eq(lo.ended, 1);
}
END_TEST

START_TEST(learner_stood_after_holding_the_goal)
{
    start_from(2, 3);
    const double up[3] = {0, 0, 0};
    subgoal(2, 0, 12, up, 1);
    hrl_robot_state_t s = state(2, 0, 3, 0, 0); /* 3 deg from upright: reached at once */
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_event, 1);
    ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_REACHED);
    subgoal(2, 1, 12, up, 1); /* the planner: hold it */
    ck_assert_int_eq(ln.holding, 1);
    ck_assert_int_eq(lo.has_output, 1);
    int64_t tick;
    for (tick = 10; tick <= 10000; tick += 10) {
        s = state(2, tick, 1, 0, 0);
        hrl_learner_on_state(&ln, &s, &lo);
        if (lo.has_event) break;
    }
    ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_STOOD);
    ck_assert_int_eq(tick, 4000); /* held 2 (T + 1) = 4 s with T = 1 */
    ck_assert_int_eq(lo.ended, 1);
    /* the success set the goal's remembered velocity */
    double v[3];
    ck_assert_int_eq(hrl_lower_thetadot_hat(ln.lower, 12, v), 1);
}
END_TEST

START_TEST(learner_state_of_next_trial_before_its_start)
{
    start(1);
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = 1;
    t.phase = HRL_TRIAL_T_PHASE_END;
    hrl_learner_on_trial(&ln, &t, &lo);
    hrl_robot_state_t s = state(2, 0, 90, 0, 0); /* from the sim, before TRIAL 2 reached us */
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_output, 0);
    start(2);
    const double goal[3] = {90, -50, 0};
    subgoal(2, 0, 11, goal, 0);
    ck_assert_int_eq(lo.has_output, 1);
    ck_assert_int_eq(lo.output.trial, 2);
    ck_assert_int_eq(lo.output.tick, 0);
}
END_TEST

/* On the robot the operator places it: a trial whose first state is not lying still at TRIAL's
 * start posture ends at once (NOT_READY), with no output and nothing learnt; the same checks with
 * the state first and the sub-goal first. */
START_TEST(learner_not_ready_unless_lying_still)
{
    const double goal[3] = {90, -50, 0};
    struct { double th0, rate; int ok; } cases[] = {
        {90, 0, 1}, {72, 0, 1}, {65, 0, 0}, {90, 20, 1}, {90, 40, 0}, {130, 0, 0}};
    int32_t trial = 1;
    for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        for (int state_first = 0; state_first < 2; state_first++, trial++) {
            long uses = hrl_lower_uses(ln.lower, 11);
            start(trial);
            hrl_robot_state_t s = state(trial, 0, cases[i].th0, 0, 0);
            s.theta_dot[1] = cases[i].rate * D;
            if (state_first) hrl_learner_on_state(&ln, &s, &lo);
            subgoal(trial, 0, 11, goal, 0);
            if (!state_first) hrl_learner_on_state(&ln, &s, &lo);
            if (cases[i].ok) {
                ck_assert_int_eq(lo.has_output, 1);
                ck_assert_int_eq(lo.has_event, 0);
                ck_assert_int_eq(hrl_lower_uses(ln.lower, 11), uses + 1);
                hrl_trial_t t = {.trial = trial, .phase = HRL_TRIAL_T_PHASE_END};
                hrl_learner_on_trial(&ln, &t, &lo);
            } else {
                ck_assert_int_eq(lo.has_output, 0);
                ck_assert_int_eq(lo.has_event, 1);
                ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_NOT_READY);
                ck_assert_int_eq(lo.ended, 1);
                ck_assert_int_eq(hrl_lower_uses(ln.lower, 11), uses);
                ck_assert_int_eq(ln.phase, HRL_LN_ENDED);
            }
        }
    }
}
END_TEST

/* The states stopped mid-trial (the driver faulted): the trial ends aborted, with no update; with
 * no trial running nothing happens. */
START_TEST(learner_states_lost_aborts_the_trial)
{
    hrl_learner_states_lost(&ln, &lo);
    ck_assert_int_eq(lo.has_event + lo.ended, 0);
    start(1);
    const double goal[3] = {90, -50, 0};
    subgoal(1, 0, 11, goal, 0);
    for (int64_t k = 0; k <= 30; k += 10) {
        hrl_robot_state_t s = state(1, k, 90, 0, 0);
        hrl_learner_on_state(&ln, &s, &lo);
        ck_assert_int_eq(lo.has_output, 1);
    }
    ck_assert(hrl_learner_in_trial(&ln));
    hrl_learner_states_lost(&ln, &lo);
    ck_assert_int_eq(lo.has_event, 1);
    ck_assert_int_eq(lo.event.kind, HRL_LOWER_EVENT_T_KIND_ABORT);
    ck_assert_int_eq(lo.event.trial, 1);
    ck_assert_int_eq(lo.event.tick, 30);
    ck_assert_int_eq(lo.ended, 1);
    ck_assert(!hrl_learner_in_trial(&ln));
    hrl_robot_state_t s = state(1, 40, 90, 0, 0); /* a late state changes nothing */
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_output + lo.has_event, 0);
}
END_TEST

/* A lost state on the robot (no reply for that tick): the learner steps on the first state after
 * it instead of waiting 10 ms more; in lockstep every tick comes, so only multiples of 10 act. */
START_TEST(learner_steps_after_a_lost_state)
{
    start(1);
    const double goal[3] = {90, -50, 0};
    subgoal(1, 0, 11, goal, 0);
    const int64_t ticks[] = {0, 1, 9, 12, 13, 19, 20, 21, 35, 36, 41};
    const int acts[] = {1, 0, 0, 1, 0, 0, 1, 0, 1, 0, 1};
    for (unsigned i = 0; i < sizeof ticks / sizeof ticks[0]; i++) {
        hrl_robot_state_t s = state(1, ticks[i], 90, 0, 0);
        hrl_learner_on_state(&ln, &s, &lo);
        ck_assert_msg(lo.has_output == acts[i], "tick %lld", (long long)ticks[i]);
        if (acts[i]) ck_assert_int_eq(lo.output.tick, ticks[i]);
    }
}
END_TEST

/* An older trial's START (a stale resend) while a trial runs changes nothing; idle, it is taken
 * (a planner started with --new-run counts from 1 again against a resumed learner). */
START_TEST(learner_ignores_an_older_start_while_a_trial_runs)
{
    start(5);
    const double goal[3] = {90, -50, 0};
    hrl_robot_state_t s = state(5, 0, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    subgoal(5, 0, 11, goal, 0);
    ck_assert_int_eq(lo.output.trial, 5);
    start(4);
    ck_assert_int_eq(ln.trial, 5);
    ck_assert_int_eq(ln.phase, HRL_LN_RUNNING);
    s = state(5, 10, 90, -1, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    ck_assert_int_eq(lo.has_output, 1);
    ck_assert_int_eq(lo.output.trial, 5);
    ck_assert_int_eq(lo.output.tick, 10);
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = 5;
    t.phase = HRL_TRIAL_T_PHASE_END;
    hrl_learner_on_trial(&ln, &t, &lo);
    start(1);
    ck_assert_int_eq(ln.trial, 1);
    ck_assert_int_eq(ln.phase, HRL_LN_WAIT_SUBGOAL);
}
END_TEST

static size_t save_to(hrl_learner_t *l, char **buf)
{
    size_t n;
    FILE *f = open_memstream(buf, &n);
    ck_assert_int_eq(hrl_learner_save(l, f), 0);
    fclose(f);
    return n;
}

/* Trial 1, one module towards (60, -100, 0) for 0.5 s of folding states: something learnt. */
static void learn_half_a_second(void)
{
    start(1);
    const double goal[3] = {60, -100, 0};
    subgoal(1, 0, 6, goal, 0);
    for (int64_t tick = 0; tick <= 500; tick += 10) {
        hrl_robot_state_t s = state(1, tick, 90, -0.1 * tick, 0);
        hrl_learner_on_state(&ln, &s, &lo);
    }
}

/* A finite but huge value poisoned learning (issue 17: theta_dot = 1e200 made the INGnet compute
 * inf - inf, and NaN spread through the weights). Oracle: through every kind of implausible input
 * (each angle and rate of a state, a sub-goal's posture), every output the learner publishes stays
 * finite, the learner keeps answering the real states tick after tick, and each bad message is
 * refused and counted. */
START_TEST(learner_implausible_inputs_rejected)
{
    start(1);
    hrl_robot_state_t s = state(1, 0, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    /* sub-goals the planner never sends: not finite, off every range; refused, nothing changes */
    const double bad_goals[][3] = {{NAN, 0, 0}, {90, INFINITY, 0}, {90, 0, 1e200}, {1e9, 0, 0},
                                   {90, -400, 0}, {90, 0, 400}};
    int64_t rej = ln.rejected;
    for (int i = 0; i < 6; i++) {
        hrl_subgoal_t sg;
        memset(&sg, 0, sizeof sg);
        sg.trial = 1;
        sg.cell = 11;
        for (int j = 0; j < 3; j++) sg.posture[j] = bad_goals[i][j] * D;
        hrl_learner_on_subgoal(&ln, &sg, &lo);
        ck_assert_msg(lo.has_output == 0, "sub-goal %d taken", i);
        ck_assert_int_eq(ln.phase, HRL_LN_WAIT_SUBGOAL);
        ck_assert_int_eq(ln.rejected, ++rej);
    }
    const double goal[3] = {90, -50, 0};
    subgoal(1, 0, 11, goal, 0);
    ck_assert_int_eq(lo.has_output, 1);
    const double huge[] = {1e200, -1e200, 1e30, DBL_MAX, 5e3};
    for (int64_t k = 10, n = 0; k <= 300; k += 10, n++) {
        hrl_robot_state_t b = state(1, k, 90, -1, 0);
        int i = (int)(n % 6);
        if (i < 3) b.theta[i] = huge[n % 5];
        else b.theta_dot[i - 3] = huge[n % 5];
        if (i < 3 && n % 5 == 4) b.theta[i] = 100.0; /* rad: no angle of this robot */
        rej = ln.rejected;
        hrl_learner_on_state(&ln, &b, &lo);
        ck_assert_msg(lo.has_output == 0 && lo.has_event == 0, "tick %lld: an implausible state was taken", (long long)k);
        ck_assert_int_eq(ln.rejected, rej + 1);
        s = state(1, k, 90, -1, 0);
        hrl_learner_on_state(&ln, &s, &lo);
        ck_assert_msg(lo.has_output == 1, "tick %lld: the real state got no answer", (long long)k);
        ck_assert_int_eq(lo.output.tick, k);
        const hrl_actor_output_t *a = &lo.output;
        ck_assert_msg(isfinite(a->u[0]) && isfinite(a->u[1]) && isfinite(a->f[0]) && isfinite(a->f[1]) &&
                          isfinite(a->sigma) && isfinite(a->value) && isfinite(a->theta_hat[0]) &&
                          isfinite(a->theta_hat[1]),
                      "tick %lld: a non-finite output", (long long)k);
    }
}
END_TEST

/* One forged TRIAL START must not move the learner off the planner's trial (issue 17: trial =
 * INT32_MAX). The planner's numbers grow by one, so while a trial runs only the next is taken; idle,
 * any number up to the next (a --new-run planner counts from 1 again). Oracle: through a START of
 * every other number, the running trial goes on answering its states. */
START_TEST(learner_takes_only_the_planners_next_start)
{
    start(3);
    const double goal[3] = {90, -50, 0};
    hrl_robot_state_t s = state(3, 0, 90, 0, 0);
    hrl_learner_on_state(&ln, &s, &lo);
    subgoal(3, 0, 11, goal, 0);
    const int32_t forged[] = {INT32_MAX, 5, 1000, 3, 2, -7};
    for (int i = 0; i < 6; i++) {
        start(forged[i]);
        ck_assert_msg(ln.trial == 3 && ln.phase == HRL_LN_RUNNING, "a START of %d moved the learner", forged[i]);
        s = state(3, 10 * (i + 1), 90, -1, 0);
        hrl_learner_on_state(&ln, &s, &lo);
        ck_assert_int_eq(lo.has_output, 1);
        ck_assert_int_eq(lo.output.trial, 3);
    }
    start(4); /* the planner's next (its END was lost) */
    ck_assert_int_eq(ln.trial, 4);
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = 4;
    t.phase = HRL_TRIAL_T_PHASE_END;
    hrl_learner_on_trial(&ln, &t, &lo);
    ck_assert_int_eq(ln.phase, HRL_LN_IDLE);
    start(INT32_MAX); /* idle, waiting for the operator: still not taken */
    ck_assert_int_eq(ln.phase, HRL_LN_IDLE);
    ck_assert_int_eq(ln.trial, 4);
    start(5);
    ck_assert_int_eq(ln.trial, 5);
    ck_assert_int_eq(ln.phase, HRL_LN_WAIT_SUBGOAL);
}
END_TEST

START_TEST(learner_checkpoint_round_trip)
{
    learn_half_a_second();
    char *a, *b;
    size_t na = save_to(&ln, &a);
    hrl_learner_t other;
    hrl_cfg_t *c2 = hrl_cfg_new();
    ck_assert_int_eq(hrl_learner_init(&other, c2, 99), 0);
    FILE *f = fmemopen(a, na, "rb");
    char err[256];
    ck_assert_int_eq(hrl_learner_load(&other, f, err, sizeof err), 0);
    fclose(f);
    size_t nb = save_to(&other, &b);
    ck_assert_uint_eq(na, nb);
    ck_assert(memcmp(a, b, na) == 0);
    /* a damaged byte is an error, not a learner */
    a[na / 2] ^= 0x40;
    f = fmemopen(a, na, "rb");
    ck_assert_int_eq(hrl_learner_load(&other, f, err, sizeof err), -1);
    fclose(f);
    free(a);
    free(b);
    hrl_learner_free(&other);
    hrl_cfg_free(c2);
}
END_TEST

START_TEST(learner_transfer_keeps_what_was_learned_takes_new_rates)
{
    learn_half_a_second();
    char *a;
    size_t na = save_to(&ln, &a);
    double x[6] = {1.5, -0.5, 0.1, 0.2, -0.3, 0.0}, f0[2], f1[2];
    double v0 = hrl_ac_value(hrl_lower_find(ln.lower, 6), x, f0);
    hrl_learner_t hw;
    hrl_cfg_t *c2 = hrl_cfg_new();
    hrl_cfg_set(c2, "lower.alpha_a=0.05");
    hrl_cfg_set(c2, "lower.sigma1=0.3");
    ck_assert_int_eq(hrl_learner_init(&hw, c2, 1), 0);
    FILE *f = fmemopen(a, na, "rb");
    char err[256];
    ck_assert_int_eq(hrl_learner_load_transfer(&hw, f, err, sizeof err), 0);
    fclose(f);
    const hrl_lower_params_t *lp = hrl_lower_params(hw.lower);
    ck_assert_double_eq(lp->ac.alpha_a, 0.05);
    ck_assert_double_eq(lp->sigma1, 0.3);
    hrl_ac_t *m = hrl_lower_find(hw.lower, 6);
    ck_assert_ptr_nonnull(m);
    ck_assert_double_eq(hrl_ac_params(m)->alpha_a, 0.05);
    double v1 = hrl_ac_value(m, x, f1);
    ck_assert(v0 == v1 && f0[0] == f1[0] && f0[1] == f1[1]); /* the nets are the learned ones */
    free(a);
    hrl_learner_free(&hw);
    hrl_cfg_free(c2);
}
END_TEST

/* ---- planner ---------------------------------------------------------------------------------- */
static hrl_planner_t pl;
static hrl_planner_out_t po;

static void psetup(void)
{
    cfg = hrl_cfg_new();
    supine(cfg);
    hrl_cfg_set(cfg, "run.max_trials=3");
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
}
static void pteardown(void)
{
    hrl_planner_free(&pl);
    hrl_cfg_free(cfg);
}

static void event(int kind, int32_t step, double head)
{
    hrl_lower_event_t e;
    memset(&e, 0, sizeof e);
    e.trial = pl.trial;
    e.step = step;
    e.kind = (int8_t)kind;
    e.head_height = head;
    e.t_trial = 1.0;
    hrl_planner_on_event(&pl, &e, &po);
}

static int is_neighbour(int a, int b)
{
    double X[3], Y[3];
    hrl_ql_posture(pl.ql, a, X);
    hrl_ql_posture(pl.ql, b, Y);
    const hrl_ql_params_t *p = hrl_ql_params(pl.ql);
    int moved = 0;
    for (int d = 0; d < 3; d++) {
        double k = fabs(X[d] - Y[d]) / p->step[d];
        if (k > 1.0 + 1e-9) return 0;
        moved |= k > 0.5;
    }
    return moved;
}

START_TEST(planner_first_trial_and_subgoal)
{
    hrl_planner_begin(&pl, &po);
    ck_assert_int_eq(po.has_start, 1);
    ck_assert_int_eq(po.start.trial, 1);
    ck_assert_double_eq_tol(po.start.start_theta[0], 90 * D, 1e-12);
    ck_assert_int_eq(po.has_subgoal, 1);
    ck_assert_int_eq(po.subgoal.step, 0);
    ck_assert(is_neighbour(hrl_ql_start_cell(pl.ql), po.subgoal.cell));
}
END_TEST

START_TEST(planner_oracle_forces_the_first_choices)
{
    /* [planner] oracle = 11, 7: the diagnostic's cells come first, whatever Q says; then Boltzmann */
    hrl_planner_free(&pl);
    hrl_cfg_set(cfg, "planner.oracle=11,7");
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    hrl_planner_begin(&pl, &po);
    for (int trial = 0; trial < 2; trial++) { /* the fall ends a trial and starts the next */
        ck_assert_int_eq(po.subgoal.cell, 11);
        event(HRL_LOWER_EVENT_T_KIND_REACHED, 0, 0.1);
        ck_assert_int_eq(po.subgoal.cell, 7);
        event(HRL_LOWER_EVENT_T_KIND_REACHED, 1, 0.1);
        ck_assert(is_neighbour(7, po.subgoal.cell));
        event(HRL_LOWER_EVENT_T_KIND_FALL, 2, 0.0);
        ck_assert_int_eq(po.has_end, 1);
        ck_assert_int_eq(po.has_start, 1);
    }
}
END_TEST

START_TEST(planner_reached_updates_Q_and_picks_the_next)
{
    hrl_planner_begin(&pl, &po);
    int first = po.subgoal.cell, a = pl.action;
    if (first == hrl_ql_goal_cell(pl.ql)) return; /* cannot be: the goal is 3 steps away */
    event(HRL_LOWER_EVENT_T_KIND_REACHED, 0, 0.35);
    /* first update of an all-zero table: Q = alpha_q R, R = 0.25 (Y/L + 1) */
    double R = 0.25 * (0.35 / 0.70 + 1);
    ck_assert_double_eq_tol(hrl_ql_Q(pl.ql, hrl_ql_start_cell(pl.ql), a), 0.1 * R, 1e-12);
    ck_assert_int_eq(po.has_subgoal, 1);
    ck_assert_int_eq(po.subgoal.step, 1);
    ck_assert(is_neighbour(first, po.subgoal.cell));
    ck_assert_int_eq(po.has_end, 0);
}
END_TEST

START_TEST(planner_no_revisit_within_a_trial)
{
    hrl_planner_begin(&pl, &po);
    unsigned char seen[64] = {0};
    seen[hrl_ql_start_cell(pl.ql)] = 1;
    for (int step = 0; step < 20 && po.has_subgoal; step++) {
        int c = po.subgoal.cell;
        if (c == hrl_ql_goal_cell(pl.ql)) break;
        int fresh = 0;
        for (int k = 0; k < hrl_ql_cells(pl.ql); k++) fresh |= !seen[k] && is_neighbour(pl.cell, k);
        if (fresh) ck_assert_msg(!seen[c], "step %d revisits cell %d", step, c);
        seen[c] = 1;
        event(HRL_LOWER_EVENT_T_KIND_REACHED, step, 0.1);
    }
}
END_TEST

/* Runs `trials` trials of up to 8 sub-goals, each reached at once, and counts the choices that
 * move theta_m up (back toward lying), the level ones off the theta_m = 0 row, and all choices. */
static int level_moves;
static void count_backward(int trials, int *back, int *all)
{
    *back = *all = level_moves = 0;
    hrl_planner_begin(&pl, &po);
    for (int t = 0; t < trials && po.has_subgoal; t++) {
        for (int step = 0; step < 8 && po.has_subgoal; step++) {
            double here[3], there[3];
            hrl_ql_posture(pl.ql, pl.cell, here);
            hrl_ql_posture(pl.ql, po.subgoal.cell, there);
            *back += there[0] > here[0] + 1e-9;
            level_moves += fabs(there[0] - here[0]) < 1e-9 && here[0] > 1e-9;
            (*all)++;
            if (po.subgoal.cell == hrl_ql_goal_cell(pl.ql)) break;
            event(HRL_LOWER_EVENT_T_KIND_REACHED, step, 0.1);
        }
        event(HRL_LOWER_EVENT_T_KIND_FALL, pl.reached, 0.0);
    }
}

START_TEST(planner_no_backward_never_chooses_toward_lying)
{
    /* the paper's free choice moves back toward lying now and then; [upper] no_backward never */
    int back, all;
    hrl_planner_free(&pl);
    hrl_cfg_set(cfg, "run.max_trials=100");
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    count_backward(100, &back, &all);
    ck_assert_msg(back > 0, "free choice: %d of %d choices backward", back, all);
    hrl_planner_free(&pl);
    hrl_cfg_set(cfg, "upper.moves=no_backward");
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    count_backward(100, &back, &all);
    ck_assert_int_gt(all, 200);
    ck_assert_msg(back == 0, "no_backward: %d of %d choices backward", back, all);
    ck_assert_msg(level_moves > 0, "no_backward allows level moves: none in %d choices", all);
}
END_TEST

START_TEST(planner_forward_goes_up_a_row_every_time)
{
    /* [upper] moves = forward: theta_m falls a step at every choice, level moves only at theta_m = 0 */
    int back, all;
    hrl_planner_free(&pl);
    hrl_cfg_set(cfg, "run.max_trials=100");
    hrl_cfg_set(cfg, "upper.moves=forward");
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    count_backward(100, &back, &all);
    ck_assert_int_gt(all, 200);
    ck_assert_msg(back == 0 && level_moves == 0, "forward: %d backward and %d level of %d choices",
                  back, level_moves, all);
}
END_TEST

/* Trials 101-200 of a run whose every trial falls before its first sub-goal, with Q(start, a) = 1
 * for one action and 0 for the others: how many of those trials chose a first. */
static int first_choice_of_best(int *choices)
{
    int acts[HRL_QL_MAX_ACTIONS];
    int start = hrl_ql_start_cell(pl.ql), best = -1, hits = 0;
    int k = hrl_ql_actions(pl.ql, start, acts, NULL);
    ck_assert_int_gt(k, 2);
    best = acts[k / 2];
    hrl_ql_set_Q(pl.ql, start, best, 1.0);
    hrl_planner_begin(&pl, &po);
    *choices = 0;
    for (int t = 1; t <= 200 && po.has_subgoal; t++) {
        if (t > 100) {
            hits += pl.action == best;
            (*choices)++;
        }
        event(HRL_LOWER_EVENT_T_KIND_FALL, 0, 0.0);
        hrl_ql_set_Q(pl.ql, start, best, 1.0); /* the fall's update pulls it toward 0 */
    }
    return hits;
}

START_TEST(planner_beta_max_keeps_exploring)
{
    /* the paper's beta = 0.2 M(0) is 20 or more after 100 trials: the best action every time; with
     * [upper] beta_max = 1 the choice stays soft, P(best) = e / (e + k - 1) */
    int n;
    hrl_planner_free(&pl);
    hrl_cfg_set(cfg, "run.max_trials=300");
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    int greedy = first_choice_of_best(&n);
    ck_assert_int_eq(n, 100);
    ck_assert_msg(greedy >= 99, "paper's beta: the best action %d of %d times", greedy, n);
    hrl_planner_free(&pl);
    hrl_cfg_set(cfg, "upper.beta_max=1");
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    int acts[HRL_QL_MAX_ACTIONS];
    int k = hrl_ql_actions(pl.ql, hrl_ql_start_cell(pl.ql), acts, NULL);
    double p = exp(1.0) / (exp(1.0) + (k - 1));
    int soft = first_choice_of_best(&n);
    ck_assert_int_eq(n, 100);
    /* binomial(100, p): 5 standard deviations either side */
    double sd = sqrt(100 * p * (1 - p));
    ck_assert_msg(fabs(soft - 100 * p) < 5 * sd, "beta_max = 1: best %d of %d, expected %.1f", soft,
                  n, 100 * p);
}
END_TEST

START_TEST(planner_success_and_the_end_of_the_run)
{
    hrl_planner_begin(&pl, &po);
    event(HRL_LOWER_EVENT_T_KIND_STOOD, 0, 0.7);
    ck_assert_int_eq(po.has_end, 1);
    ck_assert_int_eq(po.end.result, HRL_TRIAL_T_RESULT_SUCCESS);
    ck_assert_int_eq(po.end.successes, 1);
    ck_assert_int_eq(po.has_start, 1);
    ck_assert_int_eq(po.start.trial, 2);
    event(HRL_LOWER_EVENT_T_KIND_FALL, 0, 0.0);
    ck_assert_int_eq(po.end.result, HRL_TRIAL_T_RESULT_FALL);
    event(HRL_LOWER_EVENT_T_KIND_TIMEOUT, 0, 0.0);
    ck_assert_int_eq(po.end.result, HRL_TRIAL_T_RESULT_TIMEOUT);
    ck_assert_int_eq(po.has_done, 1); /* max_trials = 3 */
    ck_assert_int_eq(po.has_start, 0);
    ck_assert_int_eq(hrl_ql_M(pl.ql, 0), 3);
    /* a stale event after the end changes nothing */
    event(HRL_LOWER_EVENT_T_KIND_STOOD, 0, 0.7);
    ck_assert_int_eq(po.has_end + po.has_start + po.has_done, 0);
}
END_TEST

START_TEST(planner_abort_keeps_numbers_unique_and_does_not_count)
{
    hrl_planner_begin(&pl, &po);
    hrl_operator_t op;
    memset(&op, 0, sizeof op);
    op.command = HRL_OPERATOR_T_CMD_STOP;
    hrl_planner_on_operator(&pl, &op, &po);
    ck_assert_int_eq(po.has_end, 1);
    ck_assert_int_eq(po.end.result, HRL_TRIAL_T_RESULT_ABORT);
    ck_assert_int_eq(po.end.trial, 1);
    ck_assert_int_eq(po.has_start, 0); /* after a stop the next trial waits for the operator */
    op.command = HRL_OPERATOR_T_CMD_START;
    hrl_planner_on_operator(&pl, &op, &po);
    ck_assert_int_eq(po.has_start, 1);
    ck_assert_int_eq(po.start.trial, 2); /* a new number: a repeated START is always a repeat */
    event(HRL_LOWER_EVENT_T_KIND_FALL, 0, 0.0);
    event(HRL_LOWER_EVENT_T_KIND_FALL, 0, 0.0);
    ck_assert_int_eq(po.has_done, 0); /* 2 counted trials of max 3: the abort did not count */
    event(HRL_LOWER_EVENT_T_KIND_FALL, 0, 0.0);
    ck_assert_int_eq(po.has_done, 1);
    ck_assert_int_eq(po.done.trial, 4);
}
END_TEST

/* A START (or RESUME) while the e-stop is latched is refused with its reason, and so is the
 * learner's NOT_READY no counted trial; after CLEAR the operator's START is obeyed. */
START_TEST(planner_refuses_start_during_estop)
{
    hrl_cfg_set(cfg, "planner.wait_operator=true");
    hrl_planner_free(&pl);
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    hrl_planner_begin(&pl, &po);
    ck_assert_int_eq(po.has_start, 0);
    hrl_operator_t op;
    memset(&op, 0, sizeof op);
    const int8_t lift[] = {HRL_OPERATOR_T_CMD_START, HRL_OPERATOR_T_CMD_RESUME};
    op.command = HRL_OPERATOR_T_CMD_ESTOP;
    hrl_planner_on_operator(&pl, &op, &po);
    for (int i = 0; i < 2; i++) {
        op.command = lift[i];
        hrl_planner_on_operator(&pl, &op, &po);
        ck_assert_int_eq(po.has_start, 0);
        ck_assert_ptr_nonnull(po.refused);
        ck_assert_ptr_nonnull(strstr(po.refused, "e-stop"));
    }
    op.command = HRL_OPERATOR_T_CMD_CLEAR;
    hrl_planner_on_operator(&pl, &op, &po);
    ck_assert_int_eq(po.has_start, 0); /* CLEAR lifts the latch, it starts nothing */
    op.command = HRL_OPERATOR_T_CMD_START;
    hrl_planner_on_operator(&pl, &op, &po);
    ck_assert_int_eq(po.has_start, 1);
    ck_assert_ptr_null(po.refused);
    ck_assert_int_eq(po.start.trial, 1);
    /* an e-stop during the trial aborts it, and the latch holds the next START back */
    op.command = HRL_OPERATOR_T_CMD_ESTOP;
    hrl_planner_on_operator(&pl, &op, &po);
    ck_assert_int_eq(po.has_end, 1);
    ck_assert_int_eq(po.end.result, HRL_TRIAL_T_RESULT_ABORT);
    op.command = HRL_OPERATOR_T_CMD_START;
    hrl_planner_on_operator(&pl, &op, &po);
    ck_assert_int_eq(po.has_start, 0);
    /* the robot not lying still at a trial's start: aborted, not counted */
    op.command = HRL_OPERATOR_T_CMD_CLEAR;
    hrl_planner_on_operator(&pl, &op, &po);
    op.command = HRL_OPERATOR_T_CMD_START;
    hrl_planner_on_operator(&pl, &op, &po);
    ck_assert_int_eq(po.start.trial, 2);
    event(HRL_LOWER_EVENT_T_KIND_NOT_READY, 0, 0.0);
    ck_assert_int_eq(po.has_end, 1);
    ck_assert_int_eq(po.end.result, HRL_TRIAL_T_RESULT_ABORT);
    ck_assert_int_eq(pl.aborted, 2);
}
END_TEST

/* A repeated or replayed OPERATOR (the same origin, a seq and utime not newer than the last one
 * acted upon from it) acts once: hrl-ctl resends with the same seq, the network may duplicate, a
 * log may be played back. Oracle: a planner that gets every command of three hrl-ctls once, and
 * one that also gets, after each, random repeats of that origin's earlier commands, answer the
 * same (every start, end, refusal), trial for trial (6 sequences of 200 commands); a new hrl-ctl
 * with the origin of an old one (its pid reused: seq from 1 again, later utime) is obeyed;
 * commands without an origin each act. */
static void op_send(hrl_planner_t *p, const char *origin, int32_t seq, int64_t utime, int8_t cmd,
                    hrl_planner_out_t *o)
{
    hrl_operator_t op;
    memset(&op, 0, sizeof op);
    op.origin = (char *)origin;
    op.seq = seq;
    op.utime = utime;
    op.command = cmd;
    hrl_planner_on_operator(p, &op, o);
}
static void p_event(hrl_planner_t *p, int kind, hrl_planner_out_t *o)
{
    hrl_lower_event_t e;
    memset(&e, 0, sizeof e);
    e.trial = p->trial;
    e.kind = (int8_t)kind;
    e.t_trial = 1.0;
    hrl_planner_on_event(p, &e, o);
}
static void same_out(const hrl_planner_out_t *a, const hrl_planner_out_t *b)
{
    ck_assert_int_eq(a->has_start, b->has_start);
    ck_assert_int_eq(a->has_end, b->has_end);
    ck_assert_int_eq(a->has_done, b->has_done);
    if (a->has_start) ck_assert_int_eq(a->start.trial, b->start.trial);
    if (a->has_end) {
        ck_assert_int_eq(a->end.trial, b->end.trial);
        ck_assert_int_eq(a->end.result, b->end.result);
    }
    ck_assert_int_eq(!a->refused, !b->refused);
}

START_TEST(planner_operator_repeats_act_once)
{
    hrl_cfg_set(cfg, "planner.wait_operator=true");
    hrl_cfg_set(cfg, "run.max_trials=1000");
    hrl_planner_free(&pl);
    ck_assert_int_eq(hrl_planner_init(&pl, cfg, 5), 0);
    /* the plain cases first */
    hrl_planner_begin(&pl, &po);
    op_send(&pl, "ctl:7", 1, 100, HRL_OPERATOR_T_CMD_START, &po);
    ck_assert_int_eq(po.has_start, 1);
    p_event(&pl, HRL_LOWER_EVENT_T_KIND_FALL, &po); /* trial 1 ends; the next waits */
    ck_assert_int_eq(po.has_end, 1);
    ck_assert_int_eq(po.has_start, 0);
    op_send(&pl, "ctl:7", 1, 100, HRL_OPERATOR_T_CMD_START, &po); /* the same START again */
    ck_assert_int_eq(po.has_start, 0);
    ck_assert_ptr_null(po.refused); /* dropped, not refused: nothing to tell the operator */
    ck_assert_int_eq(pl.trial, 1);
    op_send(&pl, "ctl:8", 1, 150, HRL_OPERATOR_T_CMD_START, &po); /* another hrl-ctl */
    ck_assert_int_eq(po.has_start, 1);
    ck_assert_int_eq(po.start.trial, 2);
    op_send(&pl, "ctl:8", 2, 160, HRL_OPERATOR_T_CMD_STOP, &po);
    ck_assert_int_eq(po.has_end, 1);
    op_send(&pl, "ctl:8", 3, 170, HRL_OPERATOR_T_CMD_START, &po);
    ck_assert_int_eq(po.start.trial, 3);
    op_send(&pl, "ctl:8", 2, 160, HRL_OPERATOR_T_CMD_STOP, &po); /* a replayed STOP: trial 3 runs on */
    ck_assert_int_eq(po.has_end, 0);
    ck_assert_int_eq(pl.phase, HRL_PN_RUNNING);
    op_send(&pl, "ctl:7", 1, 200, HRL_OPERATOR_T_CMD_STOP, &po); /* ctl:7's pid reused: a new hrl-ctl */
    ck_assert_int_eq(po.has_end, 1);
    op_send(&pl, NULL, 0, 0, HRL_OPERATOR_T_CMD_START, &po); /* no origin: no identity, each acts */
    ck_assert_int_eq(po.has_start, 1);
    op_send(&pl, NULL, 0, 0, HRL_OPERATOR_T_CMD_STOP, &po);
    ck_assert_int_eq(po.has_end, 1);
    op_send(&pl, NULL, 0, 0, HRL_OPERATOR_T_CMD_START, &po);
    ck_assert_int_eq(po.has_start, 1);
    ck_assert_int_gt(pl.operator_repeats, 0);

    /* the oracle over random sequences */
    for (int run = 0; run < 6; run++) {
        hrl_planner_t a, b;
        ck_assert_int_eq(hrl_planner_init(&a, cfg, 9), 0);
        ck_assert_int_eq(hrl_planner_init(&b, cfg, 9), 0);
        hrl_planner_out_t oa, ob;
        hrl_planner_begin(&a, &oa);
        hrl_planner_begin(&b, &ob);
        static const char *const origins[] = {"hostA:11", "hostB:12", "hostA:13"};
        static const int8_t cmds[] = {HRL_OPERATOR_T_CMD_START, HRL_OPERATOR_T_CMD_STOP,
                                      HRL_OPERATOR_T_CMD_RESUME, HRL_OPERATOR_T_CMD_ESTOP,
                                      HRL_OPERATOR_T_CMD_CLEAR};
        struct { int o; int32_t seq; int64_t ut; int8_t cmd; } sent[200];
        int32_t seq[3] = {0, 0, 0};
        uint64_t r = 0x9e3779b97f4a7c15ULL * (uint64_t)(run + 1);
#define NEXT() (r ^= r << 13, r ^= r >> 7, r ^= r << 17, r)
        for (int i = 0; i < 200; i++) {
            int o = (int)(NEXT() % 3);
            sent[i].o = o;
            sent[i].seq = ++seq[o];
            sent[i].ut = 1000 + i;
            sent[i].cmd = cmds[NEXT() % 5];
            op_send(&a, origins[o], sent[i].seq, sent[i].ut, sent[i].cmd, &oa);
            op_send(&b, origins[o], sent[i].seq, sent[i].ut, sent[i].cmd, &ob);
            same_out(&oa, &ob);
            /* b only: repeats of this origin's commands so far (this one, or an older one) */
            int k = (int)(NEXT() % 4);
            for (int j = 0; j < k; j++) {
                int back = (int)(NEXT() % (uint64_t)(i + 1));
                if (sent[back].o != o) continue;
                op_send(&b, origins[o], sent[back].seq, sent[back].ut, sent[back].cmd, &ob);
                ck_assert_int_eq(ob.has_start + ob.has_end + ob.has_done, 0);
                ck_assert_ptr_null(ob.refused);
            }
            /* now and then the running trial ends by itself, in both */
            if (NEXT() % 3 == 0 && a.phase == HRL_PN_RUNNING) {
                p_event(&a, HRL_LOWER_EVENT_T_KIND_FALL, &oa);
                p_event(&b, HRL_LOWER_EVENT_T_KIND_FALL, &ob);
                same_out(&oa, &ob);
            }
            ck_assert_int_eq(a.trial, b.trial);
            ck_assert_int_eq(a.aborted, b.aborted);
            ck_assert_int_eq(a.estop, b.estop);
            ck_assert_int_eq(a.phase, b.phase);
        }
#undef NEXT
        ck_assert_int_gt(a.trial, 5); /* the sequence did start trials */
        hrl_planner_free(&a);
        hrl_planner_free(&b);
    }
}
END_TEST

START_TEST(planner_checkpoint_round_trip)
{
    hrl_planner_begin(&pl, &po);
    event(HRL_LOWER_EVENT_T_KIND_REACHED, 0, 0.2);
    event(HRL_LOWER_EVENT_T_KIND_FALL, 1, 0.0);
    char *a, *b;
    size_t na, nb;
    FILE *f = open_memstream(&a, &na);
    ck_assert_int_eq(hrl_planner_save(&pl, f), 0);
    fclose(f);
    hrl_planner_t other;
    hrl_cfg_t *c2 = hrl_cfg_new();
    ck_assert_int_eq(hrl_planner_init(&other, c2, 1), 0);
    char err[256];
    f = fmemopen(a, na, "rb");
    ck_assert_int_eq(hrl_planner_load(&other, f, err, sizeof err), 0);
    fclose(f);
    ck_assert_int_eq(other.trial, pl.trial);
    f = open_memstream(&b, &nb);
    ck_assert_int_eq(hrl_planner_save(&other, f), 0);
    fclose(f);
    ck_assert_uint_eq(na, nb);
    ck_assert(memcmp(a, b, na) == 0);
    free(a);
    free(b);
    hrl_planner_free(&other);
    hrl_cfg_free(c2);
}
END_TEST

/* ---- the e-stop latch against OPERATOR copies in any order (tests/unit/op_scenario.h) ---------- */
static void pl_send(void *n, const hrl_operator_t *op)
{
    hrl_planner_out_t o;
    hrl_planner_on_operator(n, op, &o);
}
static int pl_latched(void *n) { return ((hrl_planner_t *)n)->estop != 0; }
static void pl_reset(void *n)
{
    hrl_planner_free(n);
    ck_assert_int_eq(hrl_planner_init(n, cfg, 5), 0);
}
START_TEST(planner_estop_latch_against_stale_clears)
{
    op_scenario_fixed(&pl, pl_send, pl_latched);
    op_scenario_random(&pl, pl_send, pl_latched, pl_reset);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("nodes");
    TCase *l = tcase_create("learner");
    tcase_add_checked_fixture(l, lsetup, lteardown);
    tcase_set_timeout(l, 60);
    tcase_add_test(l, learner_not_ready_unless_lying_still);
    tcase_add_test(l, learner_steps_after_a_lost_state);
    tcase_add_test(l, learner_states_lost_aborts_the_trial);
    tcase_add_test(l, learner_waits_for_its_subgoal);
    tcase_add_test(l, learner_reached_waits_then_answers_with_the_next_module);
    tcase_add_test(l, learner_chain_values_pays_the_next_modules_value);
    tcase_add_test(l, learner_fall_after_leaving_the_ground);
    tcase_add_test(l, learner_fall_by_head_ignores_the_hip);
    tcase_add_test(l, learner_timeout_at_2_T_plus_1);
    tcase_add_test(l, learner_stood_after_holding_the_goal);
    tcase_add_test(l, learner_state_of_next_trial_before_its_start);
    tcase_add_test(l, learner_ignores_an_older_start_while_a_trial_runs);
        tcase_add_test(l, learner_implausible_inputs_rejected);
    tcase_add_test(l, learner_takes_only_the_planners_next_start);
tcase_add_test(l, learner_checkpoint_round_trip);
    tcase_add_test(l, learner_transfer_keeps_what_was_learned_takes_new_rates);
    suite_add_tcase(s, l);
    TCase *p = tcase_create("planner");
    tcase_add_checked_fixture(p, psetup, pteardown);
    tcase_add_test(p, planner_first_trial_and_subgoal);
    tcase_add_test(p, planner_reached_updates_Q_and_picks_the_next);
    tcase_add_test(p, planner_oracle_forces_the_first_choices);
    tcase_add_test(p, planner_no_revisit_within_a_trial);
    tcase_add_test(p, planner_no_backward_never_chooses_toward_lying);
    tcase_add_test(p, planner_forward_goes_up_a_row_every_time);
    tcase_add_test(p, planner_beta_max_keeps_exploring);
    tcase_add_test(p, planner_success_and_the_end_of_the_run);
    tcase_add_test(p, planner_abort_keeps_numbers_unique_and_does_not_count);
    tcase_add_test(p, planner_refuses_start_during_estop);
    tcase_add_test(p, planner_checkpoint_round_trip);
    tcase_add_test(p, planner_operator_repeats_act_once);
    tcase_add_test(p, planner_estop_latch_against_stale_clears);
    suite_add_tcase(s, p);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
