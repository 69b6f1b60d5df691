/* view_screenshot.sh's publisher: a known little run for hrl-view. Publishes three ended trials
 * (success, fall, timeout), the start of trial 4, its first two sub-goals, one SERVO_STATUS (OK, or
 * ESTOP with --estop) and last one ROBOT_STATE in a known posture: 8 messages. Then prints where,
 * in the ground frame of hrl_report_stick (m: x along the ground from the ankle, z up from the
 * ground), the robot's head and toe and the ghost's head must be drawn, and one point where
 * nothing is, computed from the kinematics (common/robot.h):
 *   head X Z / toe X Z / ghost_head X Z / empty X Z
 * Usage: view_pub [--estop] [--url URL] [--no-send] */
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/config.h"
#include "common/robot.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"
#include "learn/qlambda.h"
#include "tools/report_run.h"

/* the posture ROBOT_STATE carries, and the sub-goals (theta_m, theta1, theta2), deg */
static const double THETA_DEG[3] = {20, -30, 0};
static const double SG_DEG[2][3] = {{60, -50, 0}, {30, -100, 0}};

static void pause_ms(int ms)
{
    struct timespec ts = {0, ms * 1000000L};
    nanosleep(&ts, NULL);
}

static int move_code(const double from[3], const double to[3], const hrl_ql_params_t *p)
{
    int a = 0, m = 1;
    for (int d = 0; d < p->dims; d++, m *= 3) {
        double k = (to[d] - from[d]) / p->step[d];
        a += ((k > 0.5) - (k < -0.5) + 1) * m;
    }
    return a;
}

int main(int argc, char **argv)
{
    const char *url = NULL;
    int estop = 0, send = 1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--estop")) estop = 1;
        else if (!strcmp(argv[i], "--no-send")) send = 0;
        else if (!strcmp(argv[i], "--url") && i + 1 < argc) url = argv[++i];
        else return fprintf(stderr, "usage: view_pub [--estop] [--url URL] [--no-send]\n"), 1;
    }
    hrl_robot_t r;
    hrl_robot_default(&r);
    hrl_ql_params_t qp;
    hrl_ql_params_default(&qp);
    hrl_ql_t *q = hrl_ql_new(&qp, 1);
    if (!q) return fprintf(stderr, "view_pub: no grid\n"), 1;
    double theta[3], sg[2][3], start[3];
    for (int d = 0; d < 3; d++) {
        theta[d] = THETA_DEG[d] * HRL_DEG;
        for (int k = 0; k < 2; k++) sg[k][d] = SG_DEG[k][d] * HRL_DEG;
    }
    hrl_ql_posture(q, hrl_ql_start_cell(q), start);

    if (send) {
        lcm_t *lcm = lcm_create(url);
        if (!lcm) return fprintf(stderr, "view_pub: cannot open LCM\n"), 1;
        uint8_t buf[4096];
        int32_t cells[2] = {hrl_ql_cell_of(q, sg[0]), hrl_ql_cell_of(q, sg[1])};
        static const int8_t results[3] = {HRL_TRIAL_T_RESULT_SUCCESS, HRL_TRIAL_T_RESULT_FALL,
                                          HRL_TRIAL_T_RESULT_TIMEOUT};
        for (int t = 1; t <= 3; t++) {
            hrl_trial_t m;
            memset(&m, 0, sizeof m);
            m.trial = t, m.phase = HRL_TRIAL_T_PHASE_END, m.result = results[t - 1];
            m.successes = 1, m.n_subgoals = 1, m.n_cells = 1, m.cells = cells;
            m.duration = 2.0 + t;
            int n = hrl_trial_t_encode(buf, 0, sizeof buf, &m);
            lcm_publish(lcm, "TRIAL", buf, n);
            pause_ms(3);
        }
        hrl_trial_t ts;
        memset(&ts, 0, sizeof ts);
        ts.trial = 4, ts.phase = HRL_TRIAL_T_PHASE_START, ts.successes = 1;
        memcpy(ts.start_theta, r.lying, sizeof ts.start_theta);
        lcm_publish(lcm, "TRIAL", buf, hrl_trial_t_encode(buf, 0, sizeof buf, &ts));
        pause_ms(3);
        for (int k = 0; k < 2; k++) {
            hrl_subgoal_t g;
            memset(&g, 0, sizeof g);
            g.trial = 4, g.step = k, g.cell = cells[k];
            g.action = move_code(k ? sg[0] : start, sg[k], &qp);
            memcpy(g.posture, sg[k], sizeof g.posture);
            lcm_publish(lcm, "SUBGOAL", buf, hrl_subgoal_t_encode(buf, 0, sizeof buf, &g));
            pause_ms(3);
        }
        hrl_servo_status_t sv;
        memset(&sv, 0, sizeof sv);
        sv.trial = 4, sv.tick = 1234;
        sv.safety = estop ? HRL_SERVO_STATUS_T_SAFE_ESTOP : HRL_SERVO_STATUS_T_SAFE_OK;
        lcm_publish(lcm, "SERVO_STATUS", buf, hrl_servo_status_t_encode(buf, 0, sizeof buf, &sv));
        pause_ms(3);
        hrl_robot_state_t st;
        memset(&st, 0, sizeof st);
        st.trial = 4, st.tick = 1234, st.utime = 1234000;
        memcpy(st.theta, theta, sizeof st.theta);
        lcm_publish(lcm, "ROBOT_STATE", buf, hrl_robot_state_t_encode(buf, 0, sizeof buf, &st));
        lcm_destroy(lcm);
    }

    hrl_report_stick_t fig, ghost;
    hrl_report_stick(&r, theta, 0.0, &fig);
    double gth[3];
    hrl_kin_theta_from_posture(&r, sg[1], gth);
    hrl_report_stick(&r, gth, 0.0, &ghost);
    /* the toe: 90% of the way from the plate's centre to the middle of its toe end (the shank's
     * capsule covers the plate's centre, next to the ankle) */
    double c[2] = {0, 0}, toe[2];
    for (int k = 0; k < 4; k++)
        for (int j = 0; j < 2; j++) c[j] += 0.25 * fig.foot[k][j];
    for (int j = 0; j < 2; j++) toe[j] = c[j] + 0.9 * (0.5 * (fig.foot[1][j] + fig.foot[2][j]) - c[j]);
    printf("head %.6f %.6f\n", fig.chain[3][0], fig.chain[3][1]);
    printf("toe %.6f %.6f\n", toe[0], toe[1]);
    printf("ghost_head %.6f %.6f\n", ghost.chain[3][0], ghost.chain[3][1]);
    /* the head mirrored about the ankle's vertical: where a mirrored drawing would put it */
    printf("empty %.6f %.6f\n", -fig.chain[3][0], fig.chain[3][1]);
    hrl_ql_free(q);
    return 0;
}
