/* The virtual CAN robot's logic: MIT firmware behaviour per motor (modes, zeroing, the PD+feed-
 * forward law, its timeout), the pitch sensor's frame, and the lockstep of plant steps to bus
 * cycles. */
#include "sim/vcan/vcan.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void hrl_vcan_params_default(hrl_vcan_params_t *p)
{
    memset(p, 0, sizeof *p);
    hrl_can_cfg_default(&p->bus);
    p->can_timeout_us = 20000;
    p->extended_reply = true;
    p->temp_c = 30.0;
    p->pitch_idle_us = 10000;
    p->reply_id = HRL_CAN_REPLY_MASTER;
}

int hrl_vcan_params_read(hrl_vcan_params_t *p, hrl_cfg_t *cfg, char *err, size_t errlen)
{
    hrl_vcan_params_default(p);
    /* the virtual robot is the robot model: its two joints, one motor each */
    if (hrl_can_cfg_read(&p->bus, cfg, err, errlen) < 0 || hrl_can_cfg_check_robot(&p->bus, err, errlen) < 0)
        return -1;
    p->can_timeout_us = (int)hrl_cfg_int(cfg, "vrobot", "can_timeout_us", p->can_timeout_us, 100, 10000000);
    p->extended_reply = hrl_cfg_bool(cfg, "vrobot", "extended_reply", p->extended_reply);
    p->temp_c = hrl_cfg_double(cfg, "vrobot", "temp_c", p->temp_c, -40.0, 200.0);
    p->pitch_idle_us = (int)hrl_cfg_int(cfg, "vrobot", "pitch_idle_us", p->pitch_idle_us, 100, 10000000);
    static const char *const rid[] = {"master", "motor", NULL};
    p->reply_id = hrl_cfg_choice(cfg, "vrobot", "reply_id", rid, 0) == 1 ? HRL_CAN_REPLY_MOTOR
                                                                         : HRL_CAN_REPLY_MASTER;
    if (hrl_cfg_error(cfg)) {
        snprintf(err, errlen, "%s", hrl_cfg_error(cfg));
        return -1;
    }
    return 0;
}

void hrl_vcan_init(hrl_vcan_t *v, const hrl_vcan_params_t *p, hrl_vcan_plant_t plant, int64_t now_us)
{
    memset(v, 0, sizeof *v);
    v->p = *p;
    v->plant = plant;
    v->last_pitch_us = now_us;
}

static void push(hrl_vcan_t *v, int id, const uint8_t *data, int len)
{
    if (v->tx_n >= HRL_VCAN_TXQ) {
        v->tx_dropped++;
        return;
    }
    struct can_frame *f = &v->txq[(v->tx_head + v->tx_n) % HRL_VCAN_TXQ];
    memset(f, 0, sizeof *f);
    f->can_id = (canid_t)id;
    f->can_dlc = (uint8_t)len;
    memcpy(f->data, data, (size_t)len);
    v->tx_n++;
    v->frames_tx++;
}

int hrl_vcan_take_frame(hrl_vcan_t *v, struct can_frame *f)
{
    if (v->tx_n == 0) return 0;
    *f = v->txq[v->tx_head];
    v->tx_head = (v->tx_head + 1) % HRL_VCAN_TXQ;
    v->tx_n--;
    return 1;
}

void hrl_vcan_motor_state(const hrl_vcan_t *v, int j, double *p, double *vel)
{
    double th[3], thd[3];
    v->plant.read(v->plant.ctx, th, thd);
    const hrl_can_motor_cfg_t *mc = &v->p.bus.motor[j];
    /* joint = sign * (motor / gear - offset)  =>  motor = gear * (sign * joint + offset) */
    *p = mc->gear * (mc->sign * th[1 + j] + mc->offset) - v->m[j].zero;
    *vel = mc->gear * mc->sign * thd[1 + j];
}

static void reply(hrl_vcan_t *v, int j)
{
    hrl_vcan_motor_t *m = &v->m[j];
    if (m->silent) return;
    if (m->drop > 0) {
        m->drop--;
        return;
    }
    const hrl_can_motor_cfg_t *mc = &v->p.bus.motor[j];
    hrl_mit_reply_t r = {.id = mc->id, .extended = v->p.extended_reply, .temp_c = v->p.temp_c,
                         .error = m->error, .t = m->torque};
    hrl_vcan_motor_state(v, j, &r.p, &r.v);
    uint8_t b[8];
    int len = hrl_mit_encode_reply(&mc->range, &r, b);
    int id = v->p.reply_id == HRL_CAN_REPLY_MOTOR ? mc->id : v->p.bus.master_id;
    push(v, id, b, m->short_reply ? 5 : len);
}

static void send_pitch(hrl_vcan_t *v, int64_t now_us)
{
    v->last_pitch_us = now_us;
    if (v->pitch_silent) return;
    const hrl_can_pitch_cfg_t *pc = &v->p.bus.pitch;
    double th[3], thd[3];
    v->plant.read(v->plant.ctx, th, thd);
    double k = pc->deg ? 180.0 / M_PI : 1.0;
    uint8_t b[8] = {0};
    hrl_can_signal_encode(&pc->pitch, th[0] * k, b);
    if (pc->rate.length > 0 && !pc->rate_id) hrl_can_signal_encode(&pc->rate, thd[0] * k, b);
    push(v, pc->id, b, pc->dlc);
    if (pc->rate_id && !v->rate_silent) { /* a sensor with the rate in a frame of its own */
        uint8_t r[8] = {0};
        hrl_can_signal_encode(&pc->rate, thd[0] * k, r);
        push(v, pc->rate_id, r, pc->rate_dlc);
    }
}

/* One bus cycle: each motor's law on its latest command (zero if it timed out or is off), the pitch
 * frame and the replies, packed before the new command acts (as the firmware does: a reply tells
 * the state the command found and the torque applied until then), then one plant step. */
static void step(hrl_vcan_t *v, int64_t now_us)
{
    double tau[2] = {0, 0}, t_motor[HRL_CAN_MOTORS] = {0};
    bool asked[HRL_CAN_MOTORS];
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        hrl_vcan_motor_t *m = &v->m[j];
        const hrl_can_motor_cfg_t *mc = &v->p.bus.motor[j];
        asked[j] = m->fresh;
        m->fresh = false;
        if (!m->motor_mode) continue;
        double p, vel;
        hrl_vcan_motor_state(v, j, &p, &vel);
        const hrl_mit_cmd_t *c = &m->cmd;
        double t = c->kp * (c->p - p) + c->kd * (c->v - vel) + c->t;
        if (t > mc->range.t_max) t = mc->range.t_max;
        if (t < mc->range.t_min) t = mc->range.t_min;
        t_motor[j] = t;
        tau[j] = mc->sign * mc->gear * t;
    }
    send_pitch(v, now_us);
    for (int j = 0; j < HRL_CAN_MOTORS; j++)
        if (asked[j]) reply(v, j);
    for (int j = 0; j < HRL_CAN_MOTORS; j++) v->m[j].torque = t_motor[j];
    v->tau[0] = tau[0];
    v->tau[1] = tau[1];
    if (v->plant.step(v->plant.ctx, tau) != 0) v->plant_faults++;
    v->steps++;
    v->cycle_open = false;
}

static bool cycle_complete(const hrl_vcan_t *v)
{
    bool any = false;
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        if (v->m[j].motor_mode && !v->m[j].fresh) return false;
        any = any || v->m[j].fresh;
    }
    return any;
}

void hrl_vcan_on_frame(hrl_vcan_t *v, const struct can_frame *f, int64_t now_us)
{
    v->frames_rx++;
    if (f->can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_EFF_FLAG)) {
        v->frames_bad++;
        return;
    }
    int j = -1;
    for (int k = 0; k < HRL_CAN_MOTORS; k++)
        if ((int)f->can_id == v->p.bus.motor[k].id) j = k;
    if (j < 0 || f->can_dlc != 8) {
        v->frames_bad++;
        return;
    }
    hrl_vcan_motor_t *m = &v->m[j];
    const hrl_can_motor_cfg_t *mc = &v->p.bus.motor[j];
    switch (hrl_mit_decode_special(f->data, f->can_dlc)) {
    case HRL_MIT_ENTER:
        m->motor_mode = true;
        m->last_cmd_us = now_us;
        memset(&m->cmd, 0, sizeof m->cmd); /* the firmware starts from a zero command */
        reply(v, j);
        return;
    case HRL_MIT_EXIT:
        m->motor_mode = false;
        m->fresh = false;
        reply(v, j);
        if (cycle_complete(v)) step(v, now_us);
        return;
    case HRL_MIT_ZERO:
        if (!m->motor_mode) {
            double p, vel;
            m->zero = 0.0;
            hrl_vcan_motor_state(v, j, &p, &vel);
            m->zero = p;
        }
        reply(v, j);
        return;
    case HRL_MIT_NONE:
        break;
    }
    if (!m->motor_mode) { /* the firmware answers but ignores a command while disabled */
        reply(v, j);
        return;
    }
    hrl_mit_decode_cmd(&mc->range, f->data, f->can_dlc, &m->cmd);
    m->last_cmd_us = now_us;
    if (!v->cycle_open) {
        v->cycle_open = true;
        v->first_fresh_us = now_us;
    }
    m->fresh = true;
    if (cycle_complete(v)) step(v, now_us);
}

void hrl_vcan_poll(hrl_vcan_t *v, int64_t now_us)
{
    int64_t to = v->p.can_timeout_us;
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        hrl_vcan_motor_t *m = &v->m[j];
        if (m->motor_mode && now_us - m->last_cmd_us >= to &&
            (m->cmd.kp != 0 || m->cmd.kd != 0 || m->cmd.t != 0)) {
            memset(&m->cmd, 0, sizeof m->cmd); /* the firmware's own CAN timeout */
            v->timeouts++;
        }
    }
    /* a motor that went quiet does not hold the other one's cycle for ever: after half its timeout
     * the plant steps with what each motor holds (the waiting command is still live then) */
    if (v->cycle_open && now_us - v->first_fresh_us >= to / 2) step(v, now_us);
    if (now_us - v->last_pitch_us >= v->p.pitch_idle_us) send_pitch(v, now_us);
}

int hrl_vcan_control(hrl_vcan_t *v, const char *line, char *err, size_t errlen)
{
    char key[16] = "";
    int j = -1, n = 0;
    double x = 0;
    if (sscanf(line, " place %n", &n) == 0 && n > 0 && line[n] == 0) {
        if (!v->plant.place || v->plant.place(v->plant.ctx) < 0) {
            snprintf(err, errlen, "place: this plant cannot be placed");
            return -1;
        }
        v->placed++;
        return 0;
    }
    n = 0;
    if (sscanf(line, " motor %d %15s %lf %n", &j, key, &x, &n) == 3 && line[n] == 0) {
        if (j < 0 || j >= HRL_CAN_MOTORS) {
            snprintf(err, errlen, "no motor %d (0 hip, 1 knee)", j);
            return -1;
        }
        hrl_vcan_motor_t *m = &v->m[j];
        bool on = x != 0;
        if (!strcmp(key, "silent")) m->silent = on;
        else if (!strcmp(key, "short")) m->short_reply = on;
        else if (!strcmp(key, "error") && x >= 0 && x <= 255 && x == (int)x) m->error = (int)x;
        else if (!strcmp(key, "drop") && x >= 0 && x <= 1e6 && x == (int)x) m->drop = (int)x;
        else if (!strcmp(key, "reset") && on) {
            /* a brown-out: the motor boots again in idle mode, its command gone, and its turn
             * count lost: it reads its position within one rotor turn */
            double p, vel;
            hrl_vcan_motor_state(v, j, &p, &vel);
            m->zero += floor(p / HRL_VCAN_ROTOR_TURN) * HRL_VCAN_ROTOR_TURN;
            m->motor_mode = false;
            m->fresh = false;
            memset(&m->cmd, 0, sizeof m->cmd);
            m->torque = 0.0;
            m->resets++;
        }
        else {
            snprintf(err, errlen, "motor %d: '%s %g': want silent 0|1, short 0|1, error 0..255, drop N or reset 1", j, key, x);
            return -1;
        }
        return 0;
    }
    if (sscanf(line, " pitch %15s %lf %n", key, &x, &n) == 2 && line[n] == 0 && !strcmp(key, "silent")) {
        v->pitch_silent = x != 0;
        return 0;
    }
    n = 0;
    if (sscanf(line, " rate %15s %lf %n", key, &x, &n) == 2 && line[n] == 0 && !strcmp(key, "silent")) {
        v->rate_silent = x != 0; /* [pitch] rate_id: the rate's own frame only */
        return 0;
    }
    if (sscanf(line, " temp %lf %n", &x, &n) == 1 && line[n] == 0 && x >= -40 && x <= 200) {
        v->p.temp_c = x;
        return 0;
    }
    snprintf(err, errlen, "control '%s': want 'place', 'motor J silent|short 0|1', 'motor J error "
             "CODE', 'motor J drop N', 'motor J reset 1', 'pitch silent 0|1', 'rate silent 0|1' or 'temp DEG_C'", line);
    return -1;
}
