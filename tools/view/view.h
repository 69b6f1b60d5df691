/* hrl-view's drawing library: what the live view knows (a state fed with the stack's decoded
 * messages, one at a time) and how it draws it into a cairo context (a window's or an image
 * surface's). Pure: no LCM, no window, no file; the clock is a parameter. The stick figures come
 * from hrl_report_stick (common/robot.h's kinematics), the posture grid from learn/qlambda.h.
 *
 * What is drawn (hrl_view_draw):
 *   - the scene: the robot as a stick figure in the ground frame (ankle at x = 0, the body's lowest
 *     point on the ground line z = 0, x to the right, z up): shank, thigh, trunk as capsules of the
 *     links' radius, the foot plate, the head as a red disc; the current sub-goal's posture
 *     (SUBGOAL posture theta_m, theta1, theta2 -> hrl_kin_theta_from_posture) as a blue ghost;
 *   - the upper level's posture grid: one panel per theta2 value (rows theta_m, upright on top;
 *     columns theta1), the cells visited in this trial numbered in order, the current sub-goal
 *     outlined, the start S and goal G, the cell nearest the robot's posture dotted, and the moves
 *     of the cell the planner chose from (grey) with the chosen one (blue). No message carries
 *     Q-values (SUBGOAL has the cell and the action, TRIAL the cells of a trial): the view says so;
 *   - two text lines: trial, phase, elapsed time (the ROBOT_STATE tick: simulated or robot time),
 *     successes, the results of the last trials; servo and CAN state, e-stop and faults in red.
 */
#ifndef HRL_TOOLS_VIEW_VIEW_H
#define HRL_TOOLS_VIEW_VIEW_H

#include <cairo.h>
#include <stdint.h>

#include "common/robot.h"
#include "learn/qlambda.h"

#define HRL_VIEW_MAX_VISITED 64
#define HRL_VIEW_RESULTS 24 /* last trials' results shown */

/* Colours, 0xRRGGBB; the tests read pixels against these. */
#define HRL_VIEW_BG 0xF5F5F0
#define HRL_VIEW_BODY 0x303030
#define HRL_VIEW_FOOT 0x505050
#define HRL_VIEW_HEAD 0xD02818
#define HRL_VIEW_GHOST 0x3060C0
#define HRL_VIEW_GROUND 0x806040
#define HRL_VIEW_ALARM 0xD00000

typedef struct {
    int64_t rx_us; /* clock of the last message, 0: never */
} hrl_view_seen_t;

typedef struct {
    /* set by hrl_view_init */
    hrl_robot_t robot;
    const hrl_ql_t *ql; /* the grid (not owned); its Q table is not used: nothing sends Q */
    double stale_s;     /* a channel silent this long is drawn as stale */

    long messages;      /* used so far (hrl_view_on_message returned 1) */
    long bad;           /* on a known channel but undecodable */

    int32_t cur_trial;  /* latest trial number any message named */

    int have_state;
    hrl_view_seen_t state_seen;
    int32_t state_trial;
    int64_t state_tick;
    double theta[3];
    int8_t state_fault, state_source;

    int have_subgoal;
    hrl_view_seen_t subgoal_seen;
    int32_t sg_trial, sg_step, sg_cell, sg_action;
    double sg_posture[3];
    int8_t sg_final;

    /* this trial's sub-goal cells in order (SUBGOAL, or TRIAL PHASE_END's cells) */
    int32_t visited_trial;
    int n_visited;
    int32_t visited[HRL_VIEW_MAX_VISITED];

    hrl_view_seen_t trial_seen;
    int8_t phase;            /* trial_t PHASE_* of the latest TRIAL, 0 none */
    int32_t phase_trial;
    int32_t successes;
    int n_results;           /* in results[], oldest first */
    int32_t result_trial[HRL_VIEW_RESULTS];
    int8_t result[HRL_VIEW_RESULTS];
    long trials_ended;       /* PHASE_END heard */

    int have_event;
    hrl_view_seen_t event_seen;
    int8_t event_kind;
    double event_t;

    int have_servo;
    hrl_view_seen_t servo_seen;
    int8_t servo_safety, servo_mode;

    int have_can;
    hrl_view_seen_t can_seen;
    int8_t can_state, can_watchdog;
    int8_t motor_ok[2];
    int8_t can_fault_cause, can_reply_id[2]; /* CAN_STATUS FAULT_*, REPLY_* */
    int64_t can_lost[2], can_tx_dropped;
} hrl_view_t;

void hrl_view_init(hrl_view_t *v, const hrl_robot_t *robot, const hrl_ql_t *ql);

/* One message: ROBOT_STATE, SUBGOAL, TRIAL, LOWER_EVENT, SERVO_STATUS or CAN_STATUS. Returns 1 used,
 * 0 another channel, -1 undecodable (counted in bad). */
int hrl_view_on_message(hrl_view_t *v, const char *channel, const void *data, int len,
                        int64_t now_us);
/* The channels hrl_view_on_message reads, as one LCM subscription regex. */
#define HRL_VIEW_CHANNELS "ROBOT_STATE|SUBGOAL|TRIAL|LOWER_EVENT|SERVO_STATUS|CAN_STATUS"

/* Where things go in a w x h picture. The scene maps the ground frame (m) to pixels as
 * px = ankle_x + scale x, py = ground_y - scale z. */
typedef struct {
    double ankle_x, ground_y, scale;    /* scene */
    double scene_x0, scene_y0, scene_x1, scene_y1;
    double grid_x0, grid_y0, grid_x1, grid_y1;
    double text_h;                      /* the two text lines on top */
} hrl_view_layout_t;
void hrl_view_layout(const hrl_view_t *v, int w, int h, hrl_view_layout_t *lay);

/* Draws everything into cr over the rectangle (0, 0, w, h). */
void hrl_view_draw(const hrl_view_t *v, cairo_t *cr, int w, int h, int64_t now_us);

/* hrl-view's CAN line: "can STATE[ (fault cause)]  reply-id A/B  lost N/M  tx-dropped K", or
 * "can --" before any CAN_STATUS. */
void hrl_view_can_text(const hrl_view_t *v, char *buf, size_t cap);
/* The alarm text (e-stop, faults) hrl_view_draw shows in red, "" when none. */
void hrl_view_alarm(const hrl_view_t *v, int64_t now_us, char *buf, size_t cap);

#endif
