/* hrl-view's state and drawing (see view.h). */
#include "tools/view/view.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hrl_can_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"
#include "common/lcm_safe.h"
#include "common/msg_names.h"
#include "tools/report_run.h"

#define HRL_PN_CELLS_MAX 4096 /* cells drawn: far more than any grid of the experiments */

void hrl_view_init(hrl_view_t *v, const hrl_robot_t *robot, const hrl_ql_t *ql)
{
    memset(v, 0, sizeof *v);
    v->robot = *robot;
    v->ql = ql;
    v->stale_s = 2.0;
    v->sg_cell = -1;
}

static void note_trial(hrl_view_t *v, int32_t trial)
{
    if (trial > 0) v->cur_trial = trial;
}

/* the visited list belongs to one trial: a message of another starts it again */
static void visited_for(hrl_view_t *v, int32_t trial)
{
    if (v->visited_trial != trial) {
        v->visited_trial = trial;
        v->n_visited = 0;
    }
}

static void push_visited(hrl_view_t *v, int32_t cell)
{
    if (v->n_visited && v->visited[v->n_visited - 1] == cell) return; /* resent, or the goal held */
    if (v->n_visited < HRL_VIEW_MAX_VISITED) v->visited[v->n_visited++] = cell;
}

static int on_trial(hrl_view_t *v, const hrl_trial_t *m, int64_t now)
{
    v->trial_seen.rx_us = now;
    note_trial(v, m->trial);
    v->phase = m->phase;
    v->phase_trial = m->trial;
    if (m->phase == HRL_TRIAL_T_PHASE_START) {
        visited_for(v, m->trial);
    } else if (m->phase == HRL_TRIAL_T_PHASE_END) {
        /* the trial's own list is the authority: the view may have missed a SUBGOAL */
        v->visited_trial = m->trial;
        v->n_visited = 0;
        for (int i = 0; i < m->n_cells; i++) push_visited(v, m->cells[i]);
        v->successes = m->successes;
        /* the planner answers a repeated message again: count each trial's end once */
        if (!v->n_results || v->result_trial[v->n_results - 1] != m->trial) {
            if (v->n_results == HRL_VIEW_RESULTS) {
                memmove(v->result_trial, v->result_trial + 1,
                        (HRL_VIEW_RESULTS - 1) * sizeof v->result_trial[0]);
                memmove(v->result, v->result + 1, (HRL_VIEW_RESULTS - 1) * sizeof v->result[0]);
                v->n_results--;
            }
            v->result_trial[v->n_results] = m->trial;
            v->result[v->n_results++] = m->result;
            v->trials_ended++;
        }
    }
    return 1;
}

int hrl_view_on_message(hrl_view_t *v, const char *ch, const void *data, int len, int64_t now)
{
    int rc = 1;
    if (!strcmp(ch, "ROBOT_STATE")) {
        hrl_robot_state_t m;
        if (hrl_robot_state_t_decode(data, 0, len, &m) < 0) goto bad;
        for (int i = 0; i < 3; i++)
            if (!isfinite(m.theta[i])) goto bad;
        v->have_state = 1;
        v->state_seen.rx_us = now;
        v->state_trial = m.trial;
        v->state_tick = m.tick;
        memcpy(v->theta, m.theta, sizeof v->theta);
        v->state_fault = m.fault;
        v->state_source = m.source;
        note_trial(v, m.trial);
    } else if (!strcmp(ch, "SUBGOAL")) {
        hrl_subgoal_t m;
        if (hrl_subgoal_t_decode(data, 0, len, &m) < 0) goto bad;
        v->have_subgoal = 1;
        v->subgoal_seen.rx_us = now;
        v->sg_trial = m.trial;
        v->sg_step = m.step;
        v->sg_cell = m.cell;
        v->sg_action = m.action;
        memcpy(v->sg_posture, m.posture, sizeof v->sg_posture);
        v->sg_final = m.is_final;
        note_trial(v, m.trial);
        visited_for(v, m.trial);
        push_visited(v, m.cell);
    } else if (!strcmp(ch, "TRIAL")) {
        hrl_trial_t m;
        memset(&m, 0, sizeof m);
        /* lcm-gen's decoder allocates what n_cells claims before reading the cells, and leaves it
         * on failure: the claim is checked first (common/lcm_safe.h) */
        if (!hrl_trial_lengths_ok(data, len)) goto bad;
        if (hrl_trial_t_decode(data, 0, len, &m) < 0) {
            hrl_trial_t_decode_cleanup(&m);
            goto bad;
        }
        rc = on_trial(v, &m, now);
        hrl_trial_t_decode_cleanup(&m);
    } else if (!strcmp(ch, "LOWER_EVENT")) {
        hrl_lower_event_t m;
        if (hrl_lower_event_t_decode(data, 0, len, &m) < 0) goto bad;
        v->have_event = 1;
        v->event_seen.rx_us = now;
        v->event_kind = m.kind;
        v->event_t = m.t_trial;
        note_trial(v, m.trial);
    } else if (!strcmp(ch, "SERVO_STATUS")) {
        hrl_servo_status_t m;
        if (hrl_servo_status_t_decode(data, 0, len, &m) < 0) goto bad;
        v->have_servo = 1;
        v->servo_seen.rx_us = now;
        v->servo_safety = m.safety;
        v->servo_mode = m.mode;
        note_trial(v, m.trial);
    } else if (!strcmp(ch, "CAN_STATUS")) {
        hrl_can_status_t m;
        if (hrl_can_status_t_decode(data, 0, len, &m) < 0) goto bad;
        v->have_can = 1;
        v->can_seen.rx_us = now;
        v->can_state = m.state;
        v->can_watchdog = m.watchdog;
        memcpy(v->motor_ok, m.motor_ok, sizeof v->motor_ok);
        v->can_fault_cause = m.fault_cause;
        memcpy(v->can_reply_id, m.reply_id, sizeof v->can_reply_id);
        memcpy(v->can_lost, m.lost_replies, sizeof v->can_lost);
        v->can_tx_dropped = m.tx_dropped;
    } else {
        return 0;
    }
    v->messages++;
    return rc;
bad:
    v->bad++;
    return -1;
}

/* ---- names ------------------------------------------------------------------------------------- */


static double age_s(const hrl_view_seen_t *s, int64_t now) { return (now - s->rx_us) * 1e-6; }

static void cat(char *buf, size_t cap, const char *fmt, const char *a, double x)
{
    size_t n = strlen(buf);
    if (n >= cap) return;
    if (n) snprintf(buf + n, cap - n, "   ");
    n = strlen(buf);
    if (n < cap) snprintf(buf + n, cap - n, fmt, a, x);
}

void hrl_view_can_text(const hrl_view_t *v, char *buf, size_t cap)
{
    if (!v->have_can) {
        snprintf(buf, cap, "can --");
        return;
    }
    char cause[40] = "";
    if (v->can_fault_cause != HRL_CAN_STATUS_T_FAULT_NONE)
        snprintf(cause, sizeof cause, " (%s)", hrl_name_can_fault(v->can_fault_cause));
    snprintf(buf, cap, "can %s%s  reply-id %s/%s  lost %lld/%lld  tx-dropped %lld",
             hrl_name_can_state(v->can_state), cause, hrl_name_reply_id(v->can_reply_id[0]),
             hrl_name_reply_id(v->can_reply_id[1]), (long long)v->can_lost[0], (long long)v->can_lost[1],
             (long long)v->can_tx_dropped);
}

void hrl_view_alarm(const hrl_view_t *v, int64_t now, char *buf, size_t cap)
{
    buf[0] = 0;
    int estop = (v->have_servo && v->servo_safety == HRL_SERVO_STATUS_T_SAFE_ESTOP) ||
                (v->have_can && v->can_state == HRL_CAN_STATUS_T_STATE_ESTOP);
    if (estop)
        cat(buf, cap, "E-STOP%s", v->have_servo && v->servo_safety == HRL_SERVO_STATUS_T_SAFE_ESTOP
                                      ? " (servo)" : " (CAN)", 0);
    if (v->have_servo && v->servo_safety != HRL_SERVO_STATUS_T_SAFE_OK &&
        v->servo_safety != HRL_SERVO_STATUS_T_SAFE_ESTOP &&
        v->servo_safety != HRL_SERVO_STATUS_T_SAFE_STOPPED)
        cat(buf, cap, "servo %s", hrl_name_safety(v->servo_safety), 0);
    if (v->have_servo && age_s(&v->servo_seen, now) > v->stale_s)
        cat(buf, cap, "%sSERVO_STATUS silent %.1f s", "", age_s(&v->servo_seen, now));
    if (v->have_can) {
        if (v->can_state == HRL_CAN_STATUS_T_STATE_SAFE ||
            v->can_state == HRL_CAN_STATUS_T_STATE_FAULT ||
            v->can_state == HRL_CAN_STATUS_T_STATE_BUS_OFF)
        {
            char st[64];
            snprintf(st, sizeof st, "%s%s%s%s", hrl_name_can_state(v->can_state),
                     v->can_fault_cause ? " (" : "", v->can_fault_cause ? hrl_name_can_fault(v->can_fault_cause) : "",
                     v->can_fault_cause ? ")" : "");
            cat(buf, cap, "CAN %s", st, 0);
        }
        if (v->can_watchdog != HRL_CAN_STATUS_T_WD_OK)
            cat(buf, cap, "CAN watchdog %s", hrl_name_watchdog(v->can_watchdog), 0);
        if (v->can_state == HRL_CAN_STATUS_T_STATE_RUNNING)
            for (int j = 0; j < 2; j++)
                if (!v->motor_ok[j]) cat(buf, cap, "%s motor silent", j ? "knee" : "hip", 0);
        if (age_s(&v->can_seen, now) > v->stale_s)
            cat(buf, cap, "%sCAN_STATUS silent %.1f s", "", age_s(&v->can_seen, now));
    }
    if (v->have_state && v->state_fault) cat(buf, cap, "%splant fault", "", 0);
}

/* ---- layout ------------------------------------------------------------------------------------ */

void hrl_view_layout(const hrl_view_t *v, int w, int h, hrl_view_layout_t *l)
{
    const double L = hrl_robot_total_length(&v->robot);
    l->text_h = 46;
    l->scene_x0 = 0, l->scene_y0 = l->text_h, l->scene_x1 = floor(0.58 * w), l->scene_y1 = h;
    l->grid_x0 = l->scene_x1 + 8, l->grid_y0 = l->text_h + 4;
    l->grid_x1 = w - 8, l->grid_y1 = h - 36;
    /* the ground frame from x = -0.6 L (behind the ankle) to 1.15 L (lying), z up to 1.15 L */
    double sw = l->scene_x1 - l->scene_x0 - 20, sh = l->scene_y1 - l->scene_y0 - 50;
    double s = fmin(sw / (1.75 * L), sh / (1.15 * L));
    l->scale = s > 1 ? floor(s) : 1;
    l->ground_y = floor(l->scene_y1 - 34) + 0.5;
    l->ankle_x = floor(l->scene_x0 + 10 + 0.6 * L * l->scale) + 0.5;
}

/* ---- drawing ----------------------------------------------------------------------------------- */

static void rgb(cairo_t *cr, unsigned c, double alpha)
{
    cairo_set_source_rgba(cr, ((c >> 16) & 255) / 255.0, ((c >> 8) & 255) / 255.0,
                          (c & 255) / 255.0, alpha);
}

static void text_at(cairo_t *cr, double x, double y, const char *s, double size, int bold)
{
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
}

static double text_w(cairo_t *cr, const char *s)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, s, &e);
    return e.x_advance;
}

static void to_px(const hrl_view_layout_t *l, const double p[2], double *x, double *y)
{
    *x = l->ankle_x + l->scale * p[0];
    *y = l->ground_y - l->scale * p[1];
}

/* A stick figure of posture theta: foot plate, the three links as capsules, the head. */
static void draw_figure(cairo_t *cr, const hrl_view_t *v, const hrl_view_layout_t *l,
                        const double theta[3], int ghost)
{
    hrl_report_stick_t st;
    hrl_report_stick(&v->robot, theta, 0.0, &st);
    const double a = ghost ? 0.45 : 1.0;
    double x, y;
    cairo_new_path(cr);
    for (int k = 0; k < 4; k++) {
        to_px(l, st.foot[k], &x, &y);
        if (k) cairo_line_to(cr, x, y);
        else cairo_move_to(cr, x, y);
    }
    cairo_close_path(cr);
    rgb(cr, ghost ? HRL_VIEW_GHOST : HRL_VIEW_FOOT, a);
    cairo_fill_preserve(cr);
    cairo_set_line_width(cr, 2);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);

    /* chain: ankle, knee, hip, head; links shank, thigh, trunk */
    static const int link_of[3] = {HRL_SHANK, HRL_THIGH, HRL_TRUNK};
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    rgb(cr, ghost ? HRL_VIEW_GHOST : HRL_VIEW_BODY, a);
    for (int k = 0; k < 3; k++) {
        double x1, y1;
        to_px(l, st.chain[k], &x, &y);
        to_px(l, st.chain[k + 1], &x1, &y1);
        cairo_set_line_width(cr, fmax(3, 2 * v->robot.link[link_of[k]].radius * l->scale));
        cairo_move_to(cr, x, y);
        cairo_line_to(cr, x1, y1);
        if (ghost) cairo_stroke(cr); /* one at a time: overlapping ghost links stay light */
    }
    if (!ghost) cairo_stroke(cr);
    if (!ghost)
        for (int k = 1; k < 3; k++) { /* knee and hip */
            to_px(l, st.chain[k], &x, &y);
            cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
            cairo_arc(cr, x, y, fmax(2, 0.4 * v->robot.link[HRL_THIGH].radius * l->scale), 0,
                      2 * M_PI);
            cairo_fill(cr);
        }
    to_px(l, st.chain[3], &x, &y);
    rgb(cr, ghost ? HRL_VIEW_GHOST : HRL_VIEW_HEAD, ghost ? 0.6 : 1.0);
    cairo_arc(cr, x, y, fmax(6, 0.045 * l->scale), 0, 2 * M_PI);
    cairo_fill(cr);
}

static void draw_scene(cairo_t *cr, const hrl_view_t *v, const hrl_view_layout_t *l, int64_t now)
{
    cairo_save(cr);
    cairo_rectangle(cr, l->scene_x0, l->scene_y0, l->scene_x1 - l->scene_x0,
                    l->scene_y1 - l->scene_y0);
    cairo_clip(cr);
    rgb(cr, HRL_VIEW_GROUND, 1);
    cairo_set_line_width(cr, 2);
    cairo_move_to(cr, l->scene_x0 + 4, l->ground_y + 1);
    cairo_line_to(cr, l->scene_x1 - 4, l->ground_y + 1);
    cairo_stroke(cr);
    char s[160];
    if (v->have_subgoal) {
        double th[3];
        hrl_kin_theta_from_posture(&v->robot, v->sg_posture, th);
        draw_figure(cr, v, l, th, 1);
    }
    if (v->have_state) draw_figure(cr, v, l, v->theta, 0);
    rgb(cr, 0x606060, 1);
    if (!v->have_state) {
        text_at(cr, l->scene_x0 + 16, l->scene_y0 + 24, "waiting for ROBOT_STATE ...", 14, 0);
    } else {
        snprintf(s, sizeof s, "theta (%.1f, %.1f, %.1f) deg%s", v->theta[0] / HRL_DEG,
                 v->theta[1] / HRL_DEG, v->theta[2] / HRL_DEG,
                 age_s(&v->state_seen, now) > v->stale_s ? "   (no ROBOT_STATE now)" : "");
        text_at(cr, l->scene_x0 + 10, l->scene_y1 - 10, s, 12, 0);
    }
    if (v->have_subgoal) {
        rgb(cr, HRL_VIEW_GHOST, 1);
        snprintf(s, sizeof s, "ghost: sub-goal %d%s", v->sg_step, v->sg_final ? " (final)" : "");
        text_at(cr, l->scene_x0 + 10, l->scene_y0 + 18, s, 12, 0);
    }
    cairo_restore(cr);
}

/* the grid's coordinates of a cell, from its posture */
static void cell_coords(const hrl_ql_t *q, int cell, int *i)
{
    const hrl_ql_params_t *p = hrl_ql_params(q);
    double X[HRL_QL_MAX_DIMS];
    hrl_ql_posture(q, cell, X);
    for (int d = 0; d < HRL_QL_MAX_DIMS; d++)
        i[d] = d < p->dims ? (int)lround((X[d] - p->lo[d]) / p->step[d]) : 0;
}

typedef struct {
    int n[3], npan;
    double x0, y0, cs, pan_h; /* first panel's top-left cell corner, cell size, panel pitch */
} grid_geom_t;

static void cell_centre(const grid_geom_t *g, const hrl_ql_t *q, int cell, double *x, double *y)
{
    int i[3];
    cell_coords(q, cell, i);
    int pan = g->npan > 1 ? i[2] : 0;
    *x = g->x0 + (i[1] + 0.5) * g->cs;
    *y = g->y0 + pan * g->pan_h + (i[0] + 0.5) * g->cs;
}

/* The cell the planner chose from: the sub-goal's cell minus the chosen move, -1 if unknown. */
static int from_cell(const hrl_view_t *v)
{
    const hrl_ql_t *q = v->ql;
    if (!v->have_subgoal || v->sg_cell < 0 || v->sg_cell >= hrl_ql_cells(q)) return -1;
    const hrl_ql_params_t *p = hrl_ql_params(q);
    int off[HRL_QL_MAX_DIMS];
    if (v->sg_action < 0 || v->sg_action >= HRL_QL_MAX_ACTIONS) return -1;
    hrl_ql_action_offsets(q, v->sg_action, off);
    double X[HRL_QL_MAX_DIMS];
    hrl_ql_posture(q, v->sg_cell, X);
    for (int d = 0; d < p->dims; d++) X[d] -= off[d] * p->step[d];
    int from = hrl_ql_cell_of(q, X);
    return hrl_ql_apply(q, from, v->sg_action) == v->sg_cell ? from : -1;
}

static void arrow(cairo_t *cr, double x0, double y0, double x1, double y1, double head)
{
    double dx = x1 - x0, dy = y1 - y0, d = hypot(dx, dy);
    if (d < 1) return;
    dx /= d, dy /= d;
    double ex = x1 - dx * 0.3 * head * 2, ey = y1 - dy * 0.3 * head * 2;
    cairo_move_to(cr, x0, y0);
    cairo_line_to(cr, ex, ey);
    cairo_stroke(cr);
    cairo_move_to(cr, x1 - dx * 0.2 * head, y1 - dy * 0.2 * head);
    cairo_line_to(cr, ex - dy * 0.5 * head, ey + dx * 0.5 * head);
    cairo_line_to(cr, ex + dy * 0.5 * head, ey - dx * 0.5 * head);
    cairo_close_path(cr);
    cairo_fill(cr);
}

static void draw_grid(cairo_t *cr, const hrl_view_t *v, const hrl_view_layout_t *l)
{
    const hrl_ql_t *q = v->ql;
    if (!q) return;
    const hrl_ql_params_t *p = hrl_ql_params(q);
    grid_geom_t g;
    for (int d = 0; d < 3; d++)
        g.n[d] = d < p->dims ? (int)lround((p->hi[d] - p->lo[d]) / p->step[d]) + 1 : 1;
    g.npan = p->dims == 3 ? g.n[2] : 1;
    const double label_w = 46, title_h = 18, cols_h = 16;
    double aw = l->grid_x1 - l->grid_x0 - label_w;
    double ah = (l->grid_y1 - l->grid_y0 - 20) / g.npan - title_h - cols_h;
    g.cs = floor(fmin(fmin(aw / g.n[1], ah / g.n[0]), 64));
    if (g.cs < 8) g.cs = 8;
    g.pan_h = g.n[0] * g.cs + title_h + cols_h;
    g.x0 = l->grid_x0 + label_w;
    g.y0 = l->grid_y0 + 20 + title_h;
    char s[200];
    rgb(cr, 0x202020, 1);
    text_at(cr, l->grid_x0, l->grid_y0 + 12, "upper level: posture grid, rows theta_m, columns theta1",
            12, 1);

    int robot_cell = -1;
    if (v->have_state) {
        double X[3];
        hrl_kin_posture(&v->robot, v->theta, X);
        robot_cell = hrl_ql_cell_of(q, X);
    }
    const int ncells = hrl_ql_cells(q), start = hrl_ql_start_cell(q), goal = hrl_ql_goal_cell(q);
    const int visited_now = v->n_visited && v->visited_trial == v->cur_trial;
    for (int pan = 0; pan < g.npan; pan++) {
        double py = g.y0 + pan * g.pan_h;
        rgb(cr, 0x404040, 1);
        if (p->dims == 3)
            snprintf(s, sizeof s, "theta2 = %.0f deg", (p->lo[2] + pan * p->step[2]) / HRL_DEG);
        else
            snprintf(s, sizeof s, "one-joint grid");
        text_at(cr, g.x0, py - 5, s, 11, 0);
        for (int r = 0; r < g.n[0]; r++) {
            snprintf(s, sizeof s, "%.0f", (p->lo[0] + r * p->step[0]) / HRL_DEG);
            text_at(cr, g.x0 - 6 - text_w(cr, s), py + (r + 0.5) * g.cs + 4, s, 10, 0);
        }
        for (int c = 0; c < g.n[1]; c++) {
            snprintf(s, sizeof s, "%.0f", (p->lo[1] + c * p->step[1]) / HRL_DEG);
            text_at(cr, g.x0 + (c + 0.5) * g.cs - 0.5 * text_w(cr, s), py + g.n[0] * g.cs + 12, s,
                    10, 0);
        }
    }
    /* visit order: the first visit's number in this trial, -1 none */
    int first[HRL_PN_CELLS_MAX];
    for (int cell = 0; cell < ncells && cell < HRL_PN_CELLS_MAX; cell++) {
        first[cell] = -1;
        for (int k = 0; visited_now && k < v->n_visited; k++)
            if (v->visited[k] == cell) {
                first[cell] = k;
                break;
            }
    }
    for (int cell = 0; cell < ncells && cell < HRL_PN_CELLS_MAX; cell++) {
        double cx, cy;
        cell_centre(&g, q, cell, &cx, &cy);
        rgb(cr, first[cell] >= 0 ? 0xA8C8F0 : 0xE2E2DE, 1);
        cairo_rectangle(cr, cx - 0.5 * g.cs + 2, cy - 0.5 * g.cs + 2, g.cs - 4, g.cs - 4);
        cairo_fill(cr);
    }
    /* the moves of the cell the current sub-goal was chosen from */
    const int from = from_cell(v);
    int acts[HRL_QL_MAX_ACTIONS], next[HRL_QL_MAX_ACTIONS], na = 0;
    if (from >= 0) {
        na = hrl_ql_actions(q, from, acts, next);
        double fx, fy, tx, ty;
        cell_centre(&g, q, from, &fx, &fy);
        cairo_set_line_width(cr, 1.2);
        rgb(cr, 0x909090, 0.8);
        for (int k = 0; k < na; k++) {
            if (acts[k] == v->sg_action) continue;
            cell_centre(&g, q, next[k], &tx, &ty);
            arrow(cr, fx, fy, tx, ty, 7);
        }
        cell_centre(&g, q, v->sg_cell, &tx, &ty);
        cairo_set_line_width(cr, 2.5);
        rgb(cr, HRL_VIEW_GHOST, 1);
        arrow(cr, fx, fy, tx, ty, 11);
    }
    for (int cell = 0; cell < ncells && cell < HRL_PN_CELLS_MAX; cell++) {
        double cx, cy;
        cell_centre(&g, q, cell, &cx, &cy);
        double x = cx - 0.5 * g.cs + 2, y = cy - 0.5 * g.cs + 2, w = g.cs - 4;
        if (first[cell] >= 0) {
            snprintf(s, sizeof s, "%d", first[cell] + 1);
            cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                                   CAIRO_FONT_WEIGHT_BOLD);
            cairo_set_font_size(cr, 13);
            double tw = text_w(cr, s);
            rgb(cr, 0xA8C8F0, 1); /* a patch under the number: the arrows pass the centres */
            cairo_rectangle(cr, cx - 0.5 * tw - 2, cy - 8, tw + 4, 16);
            cairo_fill(cr);
            rgb(cr, 0x203050, 1);
            text_at(cr, cx - 0.5 * tw, cy + 5, s, 13, 1);
        }
        if (cell == start || cell == goal) {
            rgb(cr, 0x606060, 1);
            text_at(cr, x + 3, y + 11, cell == start ? "S" : "G", 10, 1);
        }
        if (cell == robot_cell) {
            rgb(cr, HRL_VIEW_BODY, 1);
            cairo_arc(cr, x + w - 7, y + w - 7, 3.5, 0, 2 * M_PI);
            cairo_fill(cr);
        }
        if (v->have_subgoal && cell == v->sg_cell) {
            rgb(cr, HRL_VIEW_GHOST, 1);
            cairo_set_line_width(cr, 3);
            cairo_rectangle(cr, x + 1.5, y + 1.5, w - 3, w - 3);
            cairo_stroke(cr);
        }
    }
    rgb(cr, 0x404040, 1);
    if (from >= 0)
        snprintf(s, sizeof s, "cell %d -> %d (move code %d; %d moves possible there)",
                 from, v->sg_cell, v->sg_action, na);
    else
        snprintf(s, sizeof s, "S start, G goal, dot: the robot's posture, numbers: this trial");
    text_at(cr, l->grid_x0, l->grid_y1 + 12, s, 11, 0);
    text_at(cr, l->grid_x0, l->grid_y1 + 27,
            "Q-values: on no channel (SUBGOAL carries cell and move only)", 11, 0);
}

static void draw_text(cairo_t *cr, const hrl_view_t *v, const hrl_view_layout_t *l, int64_t now)
{
    char s[400];
    double x = 10, y1 = 18, y2 = 38;
    rgb(cr, 0x202020, 1);
    if (v->cur_trial > 0) {
        int running = v->phase_trial == v->cur_trial ? v->phase : 0;
        snprintf(s, sizeof s, "trial %d  %s", v->cur_trial, hrl_name_phase(running));
    } else {
        snprintf(s, sizeof s, "trial --");
    }
    text_at(cr, x, y1, s, 14, 1);
    x += text_w(cr, s) + 14;
    if (v->have_state && v->state_trial == v->cur_trial)
        snprintf(s, sizeof s, "t = %.2f s", v->state_tick * 1e-3);
    else
        snprintf(s, sizeof s, "t = --");
    text_at(cr, x, y1, s, 14, 0);
    x += text_w(cr, s) + 14;
    snprintf(s, sizeof s, "successes %d (%ld trials ended)   last:", v->successes,
             v->trials_ended);
    text_at(cr, x, y1, s, 14, 0);
    x += text_w(cr, s) + 6;
    /* the last trials' results, oldest first: S success, F fall, T timeout, A abort */
    for (int i = 0; i < v->n_results; i++) {
        static const char *letter[] = {"-", "S", "F", "T", "A"};
        static const unsigned colour[] = {0x808080, 0x10A030, 0xC07010, 0x707070, 0x8040A0};
        int r = v->result[i] >= 0 && v->result[i] <= 4 ? v->result[i] : 0;
        rgb(cr, colour[r], 1);
        text_at(cr, x, y1, letter[r], 14, 1);
        x += 12;
    }
    if (!v->n_results) text_at(cr, x, y1, "--", 14, 0);

    x = 10;
    rgb(cr, 0x202020, 1);
    if (v->have_subgoal)
        snprintf(s, sizeof s, "sub-goal %d: cell %d (%.0f, %.0f, %.0f) deg%s", v->sg_step,
                 v->sg_cell, v->sg_posture[0] / HRL_DEG, v->sg_posture[1] / HRL_DEG,
                 v->sg_posture[2] / HRL_DEG, v->sg_final ? " final" : "");
    else
        snprintf(s, sizeof s, "sub-goal --");
    text_at(cr, x, y2, s, 13, 0);
    x += text_w(cr, s) + 14;
    if (v->have_event) {
        snprintf(s, sizeof s, "event %s at %.2f s", hrl_name_event(v->event_kind), v->event_t);
        text_at(cr, x, y2, s, 13, 0);
        x += text_w(cr, s) + 14;
    }
    char can[200];
    hrl_view_can_text(v, can, sizeof can);
    snprintf(s, sizeof s, "servo %s   %s", v->have_servo ? hrl_name_safety(v->servo_safety) : "--", can);
    text_at(cr, x, y2, s, 13, 0);
    x += text_w(cr, s) + 14;
    hrl_view_alarm(v, now, s, sizeof s);
    if (s[0]) {
        rgb(cr, HRL_VIEW_ALARM, 1);
        text_at(cr, x, y2, s, 13, 1);
    }
    rgb(cr, 0xC8C8C0, 1);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, 0, l->text_h - 0.5);
    cairo_line_to(cr, l->grid_x1 + 8, l->text_h - 0.5);
    cairo_stroke(cr);
}

void hrl_view_draw(const hrl_view_t *v, cairo_t *cr, int w, int h, int64_t now)
{
    hrl_view_layout_t l;
    hrl_view_layout(v, w, h, &l);
    cairo_save(cr);
    rgb(cr, HRL_VIEW_BG, 1);
    cairo_rectangle(cr, 0, 0, w, h);
    cairo_fill(cr);
    draw_scene(cr, v, &l, now);
    draw_grid(cr, v, &l);
    draw_text(cr, v, &l, now);
    cairo_restore(cr);
}
