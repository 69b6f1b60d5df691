/* Synthetic run log for the tools' tests and demos (see report_synth.h). */
#include "tools/report_synth.h"

#include <errno.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hrl_actor_output_t.h"
#include "hrl_can_status_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_version_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"

void hrl_synth_defaults(hrl_synth_opts_t *o)
{
    o->trials = 4;
    o->trial_s = 2.0;
    o->state_hz = 1000;
    o->status_hz = 10;
    o->t0_us = 1700000000000000LL;
}

typedef struct {
    lcm_eventlog_t *log;
    int64_t now_us;
    long events;
    int failed;
    uint8_t buf[4096];
} writer_t;

static void put(writer_t *w, const char *channel, int len)
{
    if (w->failed) return;
    if (len < 0) {
        w->failed = 1;
        errno = EOVERFLOW;
        return;
    }
    lcm_eventlog_event_t ev = {.eventnum = w->events,
                               .timestamp = w->now_us,
                               .channellen = (int32_t)strlen(channel),
                               .datalen = len,
                               .channel = (char *)channel,
                               .data = w->buf};
    if (lcm_eventlog_write_event(w->log, &ev) != 0) w->failed = 1;
    else w->events++;
}

#define PUT(w, type, chan, msg)                                                                   \
    put((w), (chan), hrl_##type##_encode((w)->buf, 0, (int)sizeof (w)->buf, (msg)))

/* Postures (theta0, hip, knee) the scripted motions pass through, deg. */
static const double LYING[3] = {90, 0, 0};
static const double STAND_UP[3][3] = {{75, -110, 50}, {35, -90, 60}, {0, 0, 0}};
static const double FALLEN[3] = {90, -50, 30};

static double smooth(double s) { return s * s * (3 - 2 * s); }

long hrl_synth_write(const char *path, const hrl_synth_opts_t *o, const hrl_robot_t *robot)
{
    if (!o || o->trials < 1 || o->trials > 100000 || !(o->trial_s >= 0.05) ||
        o->state_hz < 1 || o->state_hz > 1000 || 1000 % o->state_hz || o->status_hz < 1 ||
        o->status_hz > 1000) {
        errno = EINVAL;
        return -1;
    }
    writer_t *w = calloc(1, sizeof *w);
    if (!w) return -1;
    w->log = lcm_eventlog_create(path, "w");
    if (!w->log) {
        int e = errno;
        free(w);
        errno = e ? e : EIO;
        return -1;
    }
    w->now_us = o->t0_us;

    char origin[] = "synth:0";
    hrl_operator_t op = {w->now_us, 1, HRL_OPERATOR_T_CMD_START, origin};
    PUT(w, operator_t, "OPERATOR", &op); /* first: tools_java_decode.sh cuts the first event */
    hrl_version_t ver = {.utime = w->now_us, .pid = 0};
    memcpy(ver.program, "synth", 5), memcpy(ver.version, "0", 1), memcpy(ver.commit, "synth", 5);
    PUT(w, version_t, "VERSION", &ver);

    const int tick_step = 1000 / o->state_hz, status_every = 1000 / o->status_hz;
    const int64_t nticks = (int64_t)(o->trial_s * 1000.0 + 0.5);
    int successes = 0;
    int64_t total_ticks = 0, learner_steps = 0;
    double theta_prev[3] = {0};

    for (int trial = 1; trial <= o->trials && !w->failed; trial++) {
        const int success = trial % 2 == 0;
        /* keyframes of this trial, rad */
        double key[4][3];
        int nkey = success ? 4 : 3;
        for (int j = 0; j < 3; j++) {
            key[0][j] = LYING[j] * HRL_DEG;
            key[1][j] = STAND_UP[0][j] * HRL_DEG;
            key[2][j] = (success ? STAND_UP[1][j] : FALLEN[j]) * HRL_DEG;
            key[3][j] = STAND_UP[2][j] * HRL_DEG;
        }
        const int nseg = nkey - 1;
        const int n_subgoals = success ? 3 : 1;
        int32_t cells[3] = {17 + trial % 3, 9, 0};

        hrl_trial_t tr;
        memset(&tr, 0, sizeof tr);
        tr.utime = w->now_us;
        tr.trial = trial;
        tr.phase = HRL_TRIAL_T_PHASE_START;
        memcpy(tr.start_theta, key[0], sizeof tr.start_theta);
        tr.cells = cells;
        PUT(w, trial_t, "TRIAL", &tr);

        int step = 0, reached = 0;
        hrl_subgoal_t sg = {w->now_us, 0, trial, 0, cells[0], 2, {0}, 0};
        hrl_kin_posture(robot, key[1], sg.posture);
        PUT(w, subgoal_t, "SUBGOAL", &sg);

        double perf = 0;
        memcpy(theta_prev, key[0], sizeof theta_prev);
        for (int64_t tick = 0; tick <= nticks && !w->failed; tick += tick_step) {
            w->now_us = o->t0_us + (total_ticks + tick) * 1000;
            double u = (double)tick / (double)nticks * nseg;
            int seg = u >= nseg ? nseg - 1 : (int)u;
            double s = smooth(u - seg);
            hrl_robot_state_t st;
            memset(&st, 0, sizeof st);
            st.utime = w->now_us;
            st.tick = tick;
            st.trial = trial;
            for (int j = 0; j < 3; j++) {
                st.theta[j] = key[seg][j] + s * (key[seg + 1][j] - key[seg][j]);
                st.theta_dot[j] = tick ? (st.theta[j] - theta_prev[j]) / (tick_step * 1e-3) : 0;
            }
            memcpy(theta_prev, st.theta, sizeof theta_prev);
            double grav[2];
            hrl_kin_gravity_torques(robot, st.theta, grav);
            st.tau[0] = grav[0];
            st.tau[1] = grav[1];
            st.contacts = HRL_ROBOT_STATE_T_CONTACT_FOOT | (st.theta[0] > 1.2 ? 2 : 0);
            st.source = HRL_ROBOT_STATE_T_SOURCE_SIM;
            PUT(w, robot_state_t, "ROBOT_STATE", &st);
            double head = hrl_kin_head_height(robot, st.theta, hrl_kin_ankle_height(robot, st.theta));
            perf += head * tick_step * 1e-3;

            hrl_joint_command_t jc = {.utime = w->now_us, .tick = tick, .trial = trial,
                                      .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE,
                                      .tau = {st.tau[0], st.tau[1]}, .kd = {0, 0}};
            PUT(w, joint_command_t, "JOINT_COMMAND", &jc);

            if (tick % 10 == 0) {
                hrl_actor_output_t ao = {w->now_us, tick, trial, step, 1,
                                         {key[seg + 1][1], key[seg + 1][2]},
                                         {0.1 * sin(tick * 1e-2), -0.1 * cos(tick * 1e-2)},
                                         {0.05, -0.05}, 0.2 / (1 + trial), -1.0 + 0.1 * trial};
                PUT(w, actor_output_t, "ACTOR_OUTPUT", &ao);
                learner_steps++;
            }
            if (tick % status_every == 0) {
                hrl_servo_status_t ss = {w->now_us, tick, trial,
                                         HRL_SERVO_STATUS_T_MODE_LOCKSTEP, HRL_SERVO_STATUS_T_SAFE_OK,
                                         total_ticks + tick, 0, 12, 40, 85, 150, (int32_t)(tick % 10),
                                         0};
                PUT(w, servo_status_t, "SERVO_STATUS", &ss);
                hrl_learner_status_t ls = {w->now_us, tick, trial, step, 1 + trial / 2, 10 + trial,
                                           8 + trial, 0.2 / (1 + trial), -0.5, 0.01, -0.1,
                                           learner_steps};
                PUT(w, learner_status_t, "LEARNER_STATUS", &ls);
                hrl_sim_status_t sm = {w->now_us, tick, trial, total_ticks + tick, trial - 1, 0,
                                       2.5 + head, 1.0};
                PUT(w, sim_status_t, "SIM_STATUS", &sm);
                /* named fields: the type grows (hrl-can's issue 18 added some); the rest are 0 */
                hrl_can_status_t cs = {.utime = w->now_us, .state = HRL_CAN_STATUS_T_STATE_RUNNING,
                                       .watchdog = HRL_CAN_STATUS_T_WD_OK,
                                       .frames_tx = (total_ticks + tick) * 2,
                                       .frames_rx = (total_ticks + tick) * 2, .motor_ok = {1, 1},
                                       .motor_temp = {31.5, 32.0}, .cmd_age_us = 250,
                                       /* distinct values, so a view that mixes them up shows it */
                                       .lost_replies = {4, 7}, .tx_dropped = 9,
                                       .reply_id = {HRL_CAN_STATUS_T_REPLY_MASTER, HRL_CAN_STATUS_T_REPLY_MOTOR}};
                PUT(w, can_status_t, "CAN_STATUS", &cs);
            }

            /* a keyframe reached: the lower level reports it and the planner picks the next */
            int64_t key_tick = (int64_t)((double)nticks * (reached + 1) / nseg + 0.5);
            if (reached < nseg && tick + tick_step > key_tick) {
                reached++;
                int last = reached == nseg;
                hrl_lower_event_t le;
                memset(&le, 0, sizeof le);
                le.utime = w->now_us;
                le.tick = tick;
                le.trial = trial;
                le.step = step;
                le.kind = !last ? HRL_LOWER_EVENT_T_KIND_REACHED
                                : success ? HRL_LOWER_EVENT_T_KIND_STOOD : HRL_LOWER_EVENT_T_KIND_FALL;
                le.t_trial = tick * 1e-3;
                hrl_kin_posture(robot, st.theta, le.posture);
                memcpy(le.theta, st.theta, sizeof le.theta);
                memcpy(le.theta_dot, st.theta_dot, sizeof le.theta_dot);
                le.head_height = head;
                le.perf_index = perf;
                PUT(w, lower_event_t, "LOWER_EVENT", &le);
                if (!last) {
                    step++;
                    /* a failing trial is sent on toward the next stand-up posture, and falls */
                    double target[3];
                    for (int j = 0; j < 3; j++) target[j] = STAND_UP[step][j] * HRL_DEG;
                    hrl_subgoal_t next = {w->now_us, tick, trial, step, cells[step], 1, {0},
                                          step == 2};
                    hrl_kin_posture(robot, target, next.posture);
                    PUT(w, subgoal_t, "SUBGOAL", &next);
                }
            }
        }

        successes += success;
        memset(&tr, 0, sizeof tr);
        tr.utime = w->now_us;
        tr.tick = nticks;
        tr.trial = trial;
        tr.phase = HRL_TRIAL_T_PHASE_END;
        tr.result = success ? HRL_TRIAL_T_RESULT_SUCCESS : HRL_TRIAL_T_RESULT_FALL;
        tr.duration = nticks * 1e-3;
        tr.perf_index = perf;
        tr.successes = successes;
        tr.n_subgoals = n_subgoals;
        tr.n_cells = n_subgoals;
        tr.cells = cells;
        PUT(w, trial_t, "TRIAL", &tr);
        total_ticks += nticks + 1;
    }

    int failed = w->failed, e = errno;
    long n = w->events;
    lcm_eventlog_destroy(w->log);
    free(w);
    if (failed) {
        errno = e ? e : EIO;
        return -1;
    }
    return n;
}
