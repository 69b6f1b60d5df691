/* hrl-can's driver logic: start-up, motor mode, commands to frames, replies to ROBOT_STATE, the
 * watchdog's zero -> damp -> disabled sequence, e-stop and faults. Pure: the caller owns the clock
 * and the bus. */
#include "drivers/can_driver.h"

#include <linux/can/error.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define ST(x) HRL_CAN_STATUS_T_STATE_##x
_Static_assert(HRL_CAN_FAULT_START_POSE == HRL_CAN_STATUS_T_FAULT_START_POSE &&
                   HRL_CAN_FAULT_SILENT == HRL_CAN_STATUS_T_FAULT_SILENT &&
                   HRL_CAN_REPLY_MOTOR == HRL_CAN_STATUS_T_REPLY_MOTOR,
               "the driver's codes are CAN_STATUS's");
#define WD(x) HRL_CAN_STATUS_T_WD_##x

const char *hrl_can_state_name(int s)
{
    static const char *const n[] = {"init", "wait-devices", "running", "safe", "fault", "estop",
                                    "bus-off"};
    return s >= 0 && s < (int)(sizeof n / sizeof n[0]) ? n[s] : "?";
}

const char *hrl_can_wd_name(int w)
{
    static const char *const n[] = {"ok", "zero", "damp", "disabled"};
    return w >= 0 && w < 4 ? n[w] : "?";
}

const char *hrl_can_fault_name(int c)
{
    static const char *const n[] = {"none", "a motor went silent", "a motor error code",
                                    "motor over-temperature", "the pitch sensor went silent", "bus-off",
                                    "a motor reset (brown-out)", "the pose at start-up is implausible",
                                    "the CAN interface went down"};
    return c >= 0 && c < (int)(sizeof n / sizeof n[0]) ? n[c] : "?";
}

/* Timeouts count time, not tick calls: a driver that stalled and then runs its late periods back to
 * back must neither fire the watchdog early nor call a motor silent that had no chance to answer. */
static bool elapsed(const hrl_can_t *d, int64_t since_us, int64_t periods)
{
    return d->now - since_us >= periods * d->c.period_us;
}

static void clock_to(hrl_can_t *d, int64_t now_us)
{
    if (now_us > d->now) d->now = now_us;
}

/* ---- transmit queue ---------------------------------------------------------------------------- */

static void push(hrl_can_t *d, const struct can_frame *f)
{
    if (d->tx_n >= HRL_CAN_TXQ) {
        d->tx_dropped++;
        return;
    }
    d->txq[(d->tx_head + d->tx_n) % HRL_CAN_TXQ] = *f;
    d->tx_n++;
    d->sent_this_period = true;
}

/* The number of motors on the bus, and each one's operations (drivers/actuator.h). */
#define NM(d) ((d)->c.motors)
static const hrl_actuator_ops_t *OPS(const hrl_can_t *d, int j) { return d->ops[j]; }

int hrl_can_take_frame(hrl_can_t *d, struct can_frame *f)
{
    if (d->tx_n == 0) return 0;
    *f = d->txq[d->tx_head];
    d->tx_head = (d->tx_head + 1) % HRL_CAN_TXQ;
    d->tx_n--;
    return 1;
}

void hrl_can_sent(hrl_can_t *d, bool ok)
{
    if (ok) d->frames_tx++;
    else d->tx_dropped++;
}

/* A frame that asks a motor for an answer (every frame does: the firmware replies to all). */
static void ask(hrl_can_t *d, int j)
{
    hrl_can_motor_t *m = &d->m[j];
    m->fresh = false; /* a set is complete when every motor answered its latest request */
    if (!m->pending) {
        m->pending = true;
        m->pending_since = d->now;
    }
    m->req_us = d->now;
    m->lost_counted = false;
}

static void remember(hrl_can_motor_t *m, const hrl_mit_cmd_t *c, int64_t now_us)
{
    m->hist_head = (m->hist_head + 1) % HRL_CAN_CMD_HIST;
    m->hist[m->hist_head] = *c;
    m->hist_us[m->hist_head] = now_us;
    if (m->nhist < HRL_CAN_CMD_HIST) m->nhist++;
}

static void push_all(hrl_can_t *d, const struct can_frame *f, int n)
{
    for (int i = 0; i < n; i++) push(d, &f[i]);
}

/* The motor-mode frames of the actuator's table: the probe, enable, disable. */
enum { MODE_PROBE, MODE_ENABLE, MODE_DISABLE };

static void send_mode(hrl_can_t *d, int j, int mode)
{
    const hrl_actuator_ops_t *o = OPS(d, j);
    const hrl_can_motor_cfg_t *mc = &d->c.motor[j];
    struct can_frame f[HRL_ACT_MAX_TX];
    int n = mode == MODE_PROBE ? o->probe(mc, f) : mode == MODE_ENABLE ? o->enable(mc, f) : o->disable(mc, f);
    push_all(d, f, n);
    ask(d, j);
    hrl_can_motor_t *m = &d->m[j];
    if (mode == MODE_ENABLE) { /* the motor starts from a zero command */
        hrl_mit_cmd_t zero = {0};
        m->nhist = 0;
        remember(m, &zero, d->now);
        m->driven = true;
        m->torque_off_run = 0;
    } else { /* the probe is harmless in any state: a motor probed is not driven */
        m->driven = false;
    }
}

/* Joint-side command for motor j: torque tau_j (N m) and damping kd_j (N m s/rad) about zero
 * velocity, through the actuator's zero_torque (both 0), damp (tau 0) or command. */
static void send_cmd(hrl_can_t *d, int j, double tau_j, double kd_j)
{
    const hrl_actuator_ops_t *o = OPS(d, j);
    const hrl_can_motor_cfg_t *mc = &d->c.motor[j];
    hrl_can_motor_t *m = &d->m[j];
    /* tau_joint = gear * tau_motor, v_motor = gear * v_joint */
    double kd = kd_j / (mc->gear * mc->gear), t = mc->sign * tau_j / mc->gear;
    hrl_mit_cmd_t c = {0};
    int n = tau_j == 0.0 && kd_j == 0.0 ? o->zero_torque(mc, m->cmd_tx, &c)
            : tau_j == 0.0             ? o->damp(mc, kd, m->cmd_tx, &c)
                                       : o->command(mc, t, kd, m->cmd_tx, &c);
    push_all(d, m->cmd_tx, n);
    ask(d, j);
    m->cmd_ntx = n;
    if (n > 0) memcpy(m->last_cmd, m->cmd_tx[0].data, 8);
    m->have_cmd = true;
    remember(m, &c, d->now); /* as the motor reads it */
}

static void send_all_zero(hrl_can_t *d)
{
    for (int j = 0; j < NM(d); j++) send_cmd(d, j, 0.0, 0.0);
}

static void send_all_damp(hrl_can_t *d)
{
    for (int j = 0; j < NM(d); j++) send_cmd(d, j, 0.0, d->c.damp_kd);
}

/* The current command again, to every motor (one bus cycle): a reply was lost. */
static void resend_all(hrl_can_t *d)
{
    for (int j = 0; j < NM(d); j++) {
        if (!d->m[j].have_cmd) {
            send_all_zero(d);
            return;
        }
    }
    for (int j = 0; j < NM(d); j++) {
        push_all(d, d->m[j].cmd_tx, d->m[j].cmd_ntx);
        ask(d, j);
    }
}

static void send_all_mode(hrl_can_t *d, int mode)
{
    for (int j = 0; j < NM(d); j++) send_mode(d, j, mode);
}

/* ---- state changes ------------------------------------------------------------------------------ */

static void clear_pending(hrl_can_t *d)
{
    for (int j = 0; j < NM(d); j++) {
        d->m[j].pending = false;
        d->m[j].lost_run = 0;
    }
}

static void begin_startup(hrl_can_t *d)
{
    d->state = ST(WAIT_DEVICES);
    d->wd = WD(DISABLED);
    d->pitch_seen = false;
    d->fault_cause = HRL_CAN_FAULT_NONE;
    for (int j = 0; j < NM(d); j++) {
        d->m[j].answered = false;
        /* auto: each probe learns again which id the motor answers on (it may have been swapped) */
        d->m[j].reply_id = (int8_t)d->c.reply_id;
        d->m[j].error = 0;
        d->m[j].have_pos = false;
        d->m[j].have_raw = false;
        d->m[j].driven = false;
    }
    clear_pending(d);
    /* the first probe goes out now (MIT: FD, harmless in any motor state, and every motor answers it) */
    d->rate_seen = false;
    send_all_mode(d, MODE_PROBE);
}

static void enter_motor_mode(hrl_can_t *d)
{
    clear_pending(d);
    /* the robot may have moved while the motors were off: rates start again from these replies */
    for (int j = 0; j < NM(d); j++) {
        d->m[j].have_pos = false;
        d->m[j].have_raw = false;
        d->m[j].rate = 0.0;
        d->m[j].have_cmd = false;
    }
    send_all_mode(d, MODE_ENABLE);
    d->state = ST(RUNNING);
    d->wd = WD(ZERO);
    d->first_cmd_seen = false;
    d->safe_since = d->now;
}

/* Starts the zero -> damp -> disabled sequence now (e-stop, faults) with `state` shown; a sequence
 * already under way goes on from where it is. */
static void go_safe(hrl_can_t *d, int8_t state)
{
    bool was_waiting = d->state == ST(RUNNING) && !d->first_cmd_seen;
    d->state = state;
    if (d->wd == WD(DISABLED)) return;
    if (d->wd == WD(OK) || was_waiting) {
        d->wd = WD(ZERO);
        d->safe_since = d->now;
        send_all_zero(d);
    }
}

/* The cause and its one-line account (which motor, which value): kept for hrl-can's log and
 * CAN_STATUS fault_cause; each new fault counts in fault_seq. */
static void note_fault(hrl_can_t *d, int cause, const char *fmt, va_list ap)
{
    d->fault_cause = (int8_t)cause;
    int n = snprintf(d->fault_text, sizeof d->fault_text, "%s: ", hrl_can_fault_name(cause));
    if (n > 0 && n < (int)sizeof d->fault_text)
        vsnprintf(d->fault_text + n, sizeof d->fault_text - (size_t)n, fmt, ap);
    d->fault_seq++;
}

static void fault_why(hrl_can_t *d, int cause, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void fault_why(hrl_can_t *d, int cause, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    note_fault(d, cause, fmt, ap);
    va_end(ap);
}

static void fault(hrl_can_t *d, int cause, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void fault(hrl_can_t *d, int cause, const char *fmt, ...)
{
    if (d->state == ST(FAULT) || d->state == ST(WAIT_DEVICES) || d->state == ST(BUS_OFF)) return;
    va_list ap;
    va_start(ap, fmt);
    note_fault(d, cause, fmt, ap);
    va_end(ap);
    go_safe(d, ST(FAULT));
}

/* motor j's joint, for the accounts */
static const char *joint_name(int j)
{
    static const char *const n[] = {"hip", "knee"};
    return j >= 0 && j < 2 ? n[j] : "no joint";
}
#define JOINT(j) joint_name(j)

void hrl_can_init(hrl_can_t *d, const hrl_can_cfg_t *c, int64_t now_us)
{
    memset(d, 0, sizeof *d);
    d->c = *c;
    if (d->c.motors < 1 || d->c.motors > HRL_CAN_MAX_MOTORS) d->c.motors = HRL_CAN_MOTORS;
    for (int j = 0; j < NM(d); j++) {
        d->ops[j] = hrl_actuator_ops(d->c.motor[j].type);
        if (!d->ops[j]) d->ops[j] = hrl_actuator_ops(HRL_ACT_MIT);
    }
    d->now = now_us;
    d->pitch_us = now_us;
    d->rate_us = now_us;
    d->last_cmd_tick = -1;
    d->last_cmd_us = now_us;
    d->out.theta[0] = NAN;
    for (int j = 0; j < NM(d); j++) d->m[j].temp_c = NAN;
    /* Not armed (the default): a driver that starts, or starts again after a crash or kill -9,
     * cannot know whether an e-stop was latched before it, so it holds as under one: the devices
     * are probed, motor mode waits for the operator's CLEAR (docs/can.md, "Start-up"). */
    d->estop = !c->armed;
    begin_startup(d);
}

/* ---- received frames ---------------------------------------------------------------------------- */

static double lowpass(const hrl_can_t *d, double prev, double x, double dt)
{
    if (d->c.rate_cutoff_hz <= 0.0 || !isfinite(prev)) return x;
    double rc = 1.0 / (2.0 * M_PI * d->c.rate_cutoff_hz);
    return prev + dt / (dt + rc) * (x - prev);
}

static void publish_state(hrl_can_t *d, int64_t now_us)
{
    hrl_robot_state_t *s = &d->out;
    s->utime = now_us;
    /* The servo's (trial, tick) of the last command taken: the state read after a command carries
     * that command's numbers (docs/stack.md, "Who numbers what"). */
    s->tick = d->last_cmd_tick < 0 ? 0 : d->last_cmd_tick;
    s->trial = d->trial;
    d->states++;
    s->theta[0] = d->pitch;
    s->theta_dot[0] = d->pitch_rate;
    for (int j = 0; j < NM(d); j++) {
        if (j < HRL_CAN_ROBOT_JOINTS) {
            s->theta[1 + j] = d->m[j].pos;
            s->theta_dot[1 + j] = d->m[j].rate;
            s->tau[j] = d->m[j].torque;
        }
        d->m[j].fresh = false;
    }
    for (int j = NM(d); j < HRL_CAN_ROBOT_JOINTS; j++) s->theta[1 + j] = s->theta_dot[1 + j] = s->tau[j] = NAN;
    s->contacts = 0;
    s->source = HRL_ROBOT_STATE_T_SOURCE_CAN;
    s->fault = d->state == ST(RUNNING) ? 0 : d->state;
    d->state_ready = true;
}

/* A reply names its motor in byte 0, on the master id (bgkatz) or on the motor's own id (CubeMars AK
 * V1.x): `on` says which id it came on. A motor takes replies on the convention configured or, for
 * auto, on the one its first answer used (learnt at the probe, shown in CAN_STATUS reply_id). On the
 * motor's own id byte 0 must name that same motor: anything else there (another master's command
 * to it) is not a reply. */
static void on_reply(hrl_can_t *d, const struct can_frame *f, int j, int on, int64_t now_us)
{
    hrl_mit_reply_t r;
    if ((d->m[j].reply_id != HRL_CAN_REPLY_AUTO && d->m[j].reply_id != on) ||
        OPS(d, j)->decode(&d->c.motor[j], f, &d->m[j].uw, &r) < 0) {
        d->frames_bad++;
        return;
    }
    d->m[j].reply_id = (int8_t)on;
    const hrl_can_motor_cfg_t *mc = &d->c.motor[j];
    hrl_can_motor_t *m = &d->m[j];
    /* the true interval the difference covers: between the requests the two replies answer (the
     * motor samples when a request comes), however many replies were lost between them; in
     * lockstep it is a whole number of periods */
    int64_t dt_us = m->ans_req_us > 0 ? m->req_us - m->ans_req_us : 0;
    double dt = (dt_us > 0 ? (double)dt_us : (double)d->c.period_us) * 1e-6;
    m->ans_req_us = m->req_us;
    double motor_p = r.p; /* unwrapped by decode */
    /* A brown-out: the motor boots again in idle mode with its turn count lost. Its position steps
     * further than its velocity allows over the interval (checked only over a few periods: a
     * robot moved while nothing was asked is not a reset), or, in motor mode, the torque it
     * reports is not the one commanded (kp = 0: t - kd v), several replies in a row. */
    bool active = d->state != ST(WAIT_DEVICES) && d->wd != WD(DISABLED);
    if (active && m->have_raw && dt_us > 0 &&
        dt_us <= (int64_t)(d->c.lost_after_periods * (d->c.max_lost_replies + 1) + 1) * d->c.period_us) {
        double vmax = fmax(fabs(m->raw_v), fabs(r.v));
        if (fabs(motor_p - m->raw_p) > vmax * dt + d->c.reset_jump_rad)
            fault(d, HRL_CAN_FAULT_MOTOR_RESET,
                  "motor%d (%s, id %d) position stepped %.3f rad in %.1f ms at %.2f rad/s (motor side)",
                  j, JOINT(j), mc->id, motor_p - m->raw_p, dt * 1e3, vmax);
    }
    int64_t since = d->now - (int64_t)(d->c.lost_after_periods * (d->c.max_lost_replies + 1) + 1) * d->c.period_us;
    int oldest = (m->hist_head - m->nhist + 1 + HRL_CAN_CMD_HIST) % HRL_CAN_CMD_HIST;
    bool covered = m->nhist > 0 && (m->nhist < HRL_CAN_CMD_HIST || m->hist_us[oldest] < since);
    if (active && m->driven && covered) {
        /* Only pure torque commands are judged: with damping (kd > 0) the motor's torque used the
         * velocity of its own step, which the host never sees (a joint braking hard changes it a
         * lot within a period: found by the VM test) */
        bool off = true, damped = false;
        double want = 0.0, nearest = NAN;
        for (int k = 0; k < m->nhist && off; k++) {
            int i = (m->hist_head - k + HRL_CAN_CMD_HIST) % HRL_CAN_CMD_HIST;
            if (k >= 2 && m->hist_us[i] < since) break;
            if (m->hist[i].kd > 0) damped = true;
            want = m->hist[i].t;
            want = want < mc->range.t_min ? mc->range.t_min : want > mc->range.t_max ? mc->range.t_max : want;
            off = fabs(r.t - want) * mc->gear > d->c.reset_torque_nm;
            if (k == 0) nearest = want;
        }
        want = nearest;
        if (damped) m->torque_off_run = 0;
        else if (off) m->torque_off_run++;
        else m->torque_off_run = 0;
        if (m->torque_off_run >= 3)
            fault(d, HRL_CAN_FAULT_MOTOR_RESET,
                  "motor%d (%s, id %d) reports %.2f N m, commanded %.2f N m (motor side), %d replies in a row",
                  j, JOINT(j), mc->id, r.t, want, m->torque_off_run);
    }
    m->raw_p = motor_p;
    m->raw_v = r.v;
    m->have_raw = true;
    double pos = mc->sign * (motor_p / mc->gear - mc->offset);
    double rate;
    if (d->c.rate_source == HRL_CAN_RATE_MOTOR || !m->have_pos)
        rate = d->c.rate_source == HRL_CAN_RATE_MOTOR ? mc->sign * r.v / mc->gear : 0.0;
    else
        rate = lowpass(d, m->rate, (pos - m->pos) / dt, dt);
    m->rate = rate;
    m->pos = pos;
    m->have_pos = true;
    m->torque = mc->sign * r.t * mc->gear;
    m->answered = true;
    m->pending = false;
    m->lost_run = 0;
    m->fresh = true;
    m->temp_unmonitored = !r.extended;
    if (r.extended) {
        m->temp_c = r.temp_c;
        m->error = r.error;
        if (r.error != HRL_MIT_ERR_NONE)
            fault(d, HRL_CAN_FAULT_MOTOR_ERROR, "motor%d (%s, id %d) error code %d (%s)", j, JOINT(j),
                  mc->id, r.error, OPS(d, j)->error_name(r.error));
        else if (r.temp_c > d->c.temp_max_c)
            fault(d, HRL_CAN_FAULT_OVER_TEMP, "motor%d (%s, id %d) at %.0f deg C (temp_max_c %.0f)", j,
                  JOINT(j), mc->id, r.temp_c, d->c.temp_max_c);
    }
    if (d->state == ST(WAIT_DEVICES)) return;
    bool all = d->pitch_seen;
    for (int k = 0; k < NM(d); k++) all = all && d->m[k].fresh;
    if (all) publish_state(d, now_us);
}

static void on_pitch(hrl_can_t *d, const struct can_frame *f)
{
    const hrl_can_pitch_cfg_t *p = &d->c.pitch;
    if (f->can_dlc != p->dlc) {
        d->frames_bad++;
        return;
    }
    double k = p->deg ? M_PI / 180.0 : 1.0;
    double pitch = hrl_can_signal_decode(&p->pitch, f->data) * k;
    double dt = (double)(d->now - d->pitch_us) * 1e-6;
    if (p->rate_id) {
        /* the rate comes in its own frame (on_rate) */
    } else if (p->rate.length > 0)
        d->pitch_rate = hrl_can_signal_decode(&p->rate, f->data) * k;
    else if (d->have_pitch_prev && dt > 0)
        d->pitch_rate = lowpass(d, d->pitch_rate, (pitch - d->pitch_prev) / dt, dt);
    else if (!d->have_pitch_prev)
        d->pitch_rate = 0.0;
    d->pitch_prev = pitch;
    d->have_pitch_prev = true;
    d->pitch = pitch;
    d->pitch_seen = true;
    d->pitch_us = d->now;
}

/* [pitch] rate_id: a sensor that sends its rate in a frame of its own */
static void on_rate(hrl_can_t *d, const struct can_frame *f)
{
    const hrl_can_pitch_cfg_t *p = &d->c.pitch;
    if (f->can_dlc != p->rate_dlc) {
        d->frames_bad++;
        return;
    }
    d->pitch_rate = hrl_can_signal_decode(&p->rate, f->data) * (p->deg ? M_PI / 180.0 : 1.0);
    d->rate_seen = true;
    d->rate_us = d->now;
}

static void bus_back(hrl_can_t *d);

static void on_error_frame(hrl_can_t *d, const struct can_frame *f)
{
    d->error_frames++;
    if (f->can_id & CAN_ERR_BUSOFF) {
        bool first = d->state != ST(BUS_OFF);
        if (first) d->bus_off_count++;
        d->state = ST(BUS_OFF);
        d->wd = WD(DISABLED);
        if (first)
            fault_why(d, HRL_CAN_FAULT_BUS_OFF, "the controller went bus-off (%lld error frames so far)",
                      (long long)d->error_frames);
        clear_pending(d);
        d->tx_n = 0; /* nothing reaches the bus now; the motors' own timeouts zero them */
    } else if ((f->can_id & CAN_ERR_RESTARTED) && d->state == ST(BUS_OFF) && !d->link_down) {
        /* The controller is back (restart-ms or by hand), which is no operator's confirmation: the
         * motors are told to leave motor mode and the driver waits in FAULT (cause bus-off) until
         * CLEAR re-probes them. It used to start up and drive again on its own. */
        bus_back(d);
    }
}

/* The controller or the interface is back: no operator's confirmation. The motors leave motor mode
 * and the driver waits in FAULT (the cause kept) for CLEAR; under an e-stop the start-up itself
 * holds motor mode back (ESTOP once every device answered). */
static void bus_back(hrl_can_t *d)
{
    /* zero torque first, then out of motor mode, as at shutdown: a motor whose own CAN timeout has
     * not run out (or has none) still holds the torque of before the bus-off (issue 18 item 7) */
    send_all_zero(d);
    if (d->estop) {
        int8_t cause = d->fault_cause;
        begin_startup(d);
        d->fault_cause = cause;
    } else {
        d->state = ST(FAULT);
        d->wd = WD(DISABLED);
        send_all_mode(d, MODE_DISABLE);
        clear_pending(d);
    }
}

void hrl_can_on_link(hrl_can_t *d, bool up, int64_t now_us)
{
    clock_to(d, now_us);
    if (!up && !d->link_down) {
        d->link_down = true;
        bool was = d->state == ST(BUS_OFF);
        d->state = ST(BUS_OFF);
        d->wd = WD(DISABLED);
        if (!was) fault_why(d, HRL_CAN_FAULT_LINK_DOWN, "the interface is down (ENETDOWN)");
        clear_pending(d);
        d->tx_n = 0;
    } else if (up && d->link_down) {
        d->link_down = false;
        if (d->state == ST(BUS_OFF)) bus_back(d);
    }
}

/* What the probes' answers say about the motors before motor mode is entered (the fault checks of
 * on_reply do not act during start-up). */
static int startup_fault(hrl_can_t *d)
{
    for (int j = 0; j < NM(d); j++) {
        const hrl_can_motor_t *m = &d->m[j];
        const hrl_can_motor_cfg_t *mc = &d->c.motor[j];
        if (m->error != HRL_MIT_ERR_NONE) {
            fault_why(d, HRL_CAN_FAULT_MOTOR_ERROR, "at start-up motor%d (%s, id %d) reports error code %d (%s)",
                      j, JOINT(j), mc->id, m->error, OPS(d, j)->error_name(m->error));
            return HRL_CAN_FAULT_MOTOR_ERROR;
        }
        if (m->temp_c > d->c.temp_max_c) {
            fault_why(d, HRL_CAN_FAULT_OVER_TEMP, "at start-up motor%d (%s, id %d) at %.0f deg C", j, JOINT(j),
                      mc->id, m->temp_c);
            return HRL_CAN_FAULT_OVER_TEMP;
        }
        /* the pose read must be one a lying robot can have: a motor that lost its turn count, or a
         * robot not put down, reads elsewhere */
        if (!(m->pos >= mc->start_min && m->pos <= mc->start_max)) {
            fault_why(d, HRL_CAN_FAULT_START_POSE,
                      "motor%d (%s, id %d) reads %.1f deg, outside start_min_deg %.1f .. start_max_deg %.1f",
                      j, JOINT(j), mc->id, m->pos * 180 / M_PI, mc->start_min * 180 / M_PI,
                      mc->start_max * 180 / M_PI);
            return HRL_CAN_FAULT_START_POSE;
        }
    }
    return HRL_CAN_FAULT_NONE;
}

void hrl_can_on_frame(hrl_can_t *d, const struct can_frame *f, int64_t now_us)
{
    clock_to(d, now_us);
    d->frames_rx++;
    if (f->can_id & CAN_ERR_FLAG) {
        on_error_frame(d, f);
        return;
    }
    if ((f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) || f->can_dlc > 8) {
        d->frames_bad++;
        return;
    }
    int id = (int)(f->can_id & CAN_SFF_MASK);
    /* whose reply: each motor's table says (MIT: byte 0 names it, on the master id or its own) */
    int j = -1, on = 0;
    for (int k = 0; k < NM(d); k++) {
        int c = OPS(d, k)->match(&d->c.motor[k], d->c.master_id, f);
        if (c) j = k, on = c;
    }
    if (j >= 0) on_reply(d, f, j, on, now_us);
    else if (id == d->c.pitch.id) on_pitch(d, f);
    else if (d->c.pitch.rate_id && id == d->c.pitch.rate_id) on_rate(d, f);
    else d->frames_bad++;
    if (d->state == ST(WAIT_DEVICES)) {
        bool all = d->pitch_seen && (d->rate_seen || !d->c.pitch.rate_id);
        for (int k = 0; k < NM(d); k++) all = all && d->m[k].answered;
        int cause = all ? startup_fault(d) : HRL_CAN_FAULT_NONE;
        if (all && d->estop) {
            d->state = ST(ESTOP); /* answered, but motor mode waits for CLEAR */
            d->wd = WD(DISABLED);
        } else if (cause != HRL_CAN_FAULT_NONE) {
            /* a CLEAR while a motor still reports its fault: no motor mode, the fault again */
            d->state = ST(FAULT);
            d->wd = WD(DISABLED);
        } else if (all) {
            enter_motor_mode(d);
        }
    }
}

/* ---- commands ------------------------------------------------------------------------------------ */

static bool finite2(const double *x) { return isfinite(x[0]) && isfinite(x[1]); }

static double clamp(double x, double lo, double hi) { return x < lo ? lo : x > hi ? hi : x; }

int hrl_can_on_command(hrl_can_t *d, const hrl_joint_command_t *c, int64_t now_us)
{
    clock_to(d, now_us);
    /* Another stack, a replayed log or a test tool: not even its tick may count against the
     * servo's commands (it would make the next real one a duplicate), so nothing else is looked at. */
    if (c->session != d->c.session) {
        d->rejected++;
        d->rejected_session++;
        return 0;
    }
    /* Fresh means: its (trial, tick), which the clocked servo owns, comes after the last command
     * taken, so a second publisher repeating the servo's numbers is a duplicate and loses to the
     * first. Once the watchdog has left OK (the servo fell silent, or none has commanded since motor
     * mode), any command of the session is taken: a restarted servo counts from 0 again. */
    bool newer = c->trial > d->trial || (c->trial == d->trial && c->tick > d->last_cmd_tick);
    bool ok = d->state == ST(RUNNING) && !d->shutting_down && d->wd != WD(DISABLED) &&
              c->tick >= 0 && c->trial >= 0 && (newer || d->wd != WD(OK));
    if (ok && c->mode == HRL_JOINT_COMMAND_T_MODE_TORQUE) ok = finite2(c->tau);
    else if (ok && c->mode == HRL_JOINT_COMMAND_T_MODE_DAMP) ok = finite2(c->kd) && c->kd[0] >= 0 && c->kd[1] >= 0;
    else if (ok && c->mode != HRL_JOINT_COMMAND_T_MODE_ZERO) ok = false;
    if (!ok) {
        d->rejected++;
        return 0;
    }
    d->last_cmd_tick = c->tick;
    d->last_cmd_us = now_us;
    d->trial = c->trial;
    d->first_cmd_seen = true;
    d->wd = WD(OK);
    d->step_due = false;
    for (int j = 0; j < NM(d); j++) {
        if (j >= HRL_CAN_ROBOT_JOINTS) /* no joint in JOINT_COMMAND: zero torque */
            send_cmd(d, j, 0.0, 0.0);
        else if (c->mode == HRL_JOINT_COMMAND_T_MODE_TORQUE) {
            double tau = clamp(c->tau[j], -d->c.tau_max, d->c.tau_max);
            /* soft limits: past one, no torque that pushes the joint further out */
            const hrl_can_motor_t *m = &d->m[j];
            if (m->have_pos && ((m->pos > d->c.motor[j].joint_max && tau > 0) ||
                                (m->pos < d->c.motor[j].joint_min && tau < 0))) {
                tau = 0.0;
                d->limited++;
            }
            send_cmd(d, j, tau, 0.0);
        } else if (c->mode == HRL_JOINT_COMMAND_T_MODE_DAMP)
            send_cmd(d, j, 0.0, clamp(c->kd[j], 0.0, d->c.kd_max));
        else
            send_cmd(d, j, 0.0, 0.0);
    }
    return 1;
}

void hrl_can_on_operator(hrl_can_t *d, const hrl_operator_t *op, int64_t now_us)
{
    clock_to(d, now_us);
    if (hrl_op_gate_check(&d->op_gate, op) != HRL_OP_ACT) return;
    if (op->command == HRL_OPERATOR_T_CMD_ESTOP) {
        d->estop = true;
        /* a fault keeps its name (CLEAR must re-probe); start-up and bus-off check the flag later */
        if (d->state == ST(RUNNING) || d->state == ST(SAFE)) go_safe(d, ST(ESTOP));
        return;
    }
    bool lift = op->command == HRL_OPERATOR_T_CMD_CLEAR ||
                (!d->estop && (op->command == HRL_OPERATOR_T_CMD_RESUME ||
                               op->command == HRL_OPERATOR_T_CMD_START));
    if (!lift || d->shutting_down) return;
    d->estop = false;
    if (d->state == ST(FAULT)) begin_startup(d); /* every device must answer again */
    else if (d->state == ST(ESTOP) || d->state == ST(SAFE)) {
        if (d->wd == WD(DISABLED)) enter_motor_mode(d);
        else {
            d->state = ST(RUNNING);
            d->first_cmd_seen = false; /* zero torque until the servo answers again */
            d->wd = WD(ZERO);
            d->safe_since = d->now;
        }
    }
}

void hrl_can_shutdown(hrl_can_t *d)
{
    d->shutting_down = true;
    if (d->state == ST(BUS_OFF)) return;
    send_all_zero(d);
    send_all_mode(d, MODE_DISABLE);
    d->state = ST(SAFE);
    d->wd = WD(DISABLED);
}

/* ---- the period clock ---------------------------------------------------------------------------- */

static void tick(hrl_can_t *d, bool sent)
{
    if (d->shutting_down || d->state == ST(BUS_OFF)) return;

    if (d->state == ST(WAIT_DEVICES)) {
        if (d->period % d->c.probe_periods == 0)
            for (int j = 0; j < NM(d); j++)
                if (!d->m[j].answered) send_mode(d, j, MODE_PROBE);
        return;
    }

    /* A reply that has not come a full period after its request is lost (a bus glitch, a dropped
     * frame): while running it is counted and the current command goes out again this period, so
     * the motors stay driven and the servo's next state is one period late, no more; more than
     * max_lost_replies in a row is the silent-motor fault (as is reply_timeout_periods of
     * silence). It used to send nothing while a reply was pending, so the servo starved, the
     * watchdog zeroed the torque and the differentiated rate assumed a too short interval. */
    bool lost = false;
    for (int j = 0; j < NM(d); j++) {
        hrl_can_motor_t *m = &d->m[j];
        if (!m->pending || m->lost_counted ||
            d->now - m->req_us < (int64_t)d->c.lost_after_periods * d->c.period_us)
            continue;
        m->lost_counted = true;
        m->lost++;
        m->lost_run++;
        if (m->lost_run > d->c.max_lost_replies)
            fault(d, HRL_CAN_FAULT_SILENT, "motor%d (%s, id %d): %d replies lost in a row (max_lost_replies %d)",
                  j, JOINT(j), d->c.motor[j].id, m->lost_run, d->c.max_lost_replies);
        else if (d->state == ST(RUNNING)) lost = true;
    }
    /* faults first: they start the safe sequence whatever else holds */
    for (int j = 0; j < NM(d); j++)
        if (d->m[j].pending && elapsed(d, d->m[j].pending_since, d->c.reply_timeout_periods))
            fault(d, HRL_CAN_FAULT_SILENT, "motor%d (%s, id %d) silent for %.0f ms (reply_timeout_periods %d)",
                  j, JOINT(j), d->c.motor[j].id, (double)(d->now - d->m[j].pending_since) * 1e-3,
                  d->c.reply_timeout_periods);
    /* only a robot being driven is kept driven; the safe steps go out once each, as before */
    lost = lost && d->state == ST(RUNNING) && d->wd == WD(OK);
    if (d->wd != WD(DISABLED) && elapsed(d, d->pitch_us, d->c.pitch.timeout_periods))
        fault(d, HRL_CAN_FAULT_PITCH, "no frame of id 0x%x for %.0f ms (pitch.timeout_periods %d)",
              d->c.pitch.id, (double)(d->now - d->pitch_us) * 1e-3, d->c.pitch.timeout_periods);
    if (d->c.pitch.rate_id && d->wd != WD(DISABLED) && elapsed(d, d->rate_us, d->c.pitch.timeout_periods))
        fault(d, HRL_CAN_FAULT_PITCH, "no rate frame of id 0x%x for %.0f ms (pitch.timeout_periods %d)",
              d->c.pitch.rate_id, (double)(d->now - d->rate_us) * 1e-3, d->c.pitch.timeout_periods);

    int64_t zero = d->c.wd_zero_periods, damp = d->c.wd_damp_periods, off = d->c.wd_disable_periods;
    if (d->state == ST(RUNNING) && d->wd == WD(OK) && elapsed(d, d->last_cmd_us, zero)) {
        d->wd = WD(ZERO);
        d->safe_since = d->now;
        d->step_due = true;
    }
    /* before the first command after motor mode, zero torque holds (it also polls the state) */
    bool waiting = d->state == ST(RUNNING) && !d->first_cmd_seen;
    if (!waiting && d->wd == WD(ZERO) && elapsed(d, d->safe_since, damp)) {
        d->wd = WD(DAMP);
        d->safe_since = d->now;
        d->step_due = true;
    }
    if (d->wd == WD(DAMP) && elapsed(d, d->safe_since, off)) {
        d->wd = WD(DISABLED);
        send_all_mode(d, MODE_DISABLE);
        clear_pending(d); /* nothing is asked of a disabled motor; its answers to FD still count */
        if (d->state == ST(RUNNING)) d->state = ST(SAFE);
        return;
    }
    /* one bus cycle a period: none more when a command or a fault already sent this period's, and
     * no poll while the last one is unanswered, so a slow robot is not flooded (its silence is the
     * reply timeout's to judge) */
    if ((sent || d->sent_this_period) && !lost) return;
    /* A new step is not a poll: its frames go out at once, also while a motor has not answered,
     * else the motors still listening keep the last torque until the reply timeout (found by
     * tests/integration/fault_can.sh: a silent motor stopped the states, the watchdog went to
     * zero and sent nothing for 20 periods, then went straight on to damping). */
    bool due = d->step_due || lost;
    for (int j = 0; j < NM(d) && !due; j++)
        if (d->m[j].pending && !elapsed(d, d->m[j].pending_since, d->c.reply_timeout_periods)) return;
    d->step_due = false;
    if (d->wd == WD(ZERO)) send_all_zero(d);
    else if (d->wd == WD(DAMP)) send_all_damp(d);
    else if (d->wd == WD(OK) && lost) resend_all(d);
}

void hrl_can_tick(hrl_can_t *d, int64_t now_us)
{
    clock_to(d, now_us);
    d->period++;
    bool sent = d->sent_this_period;
    d->sent_this_period = false;
    tick(d, sent);
    d->sent_this_period = false; /* the flag counts frames sent between two ticks */
}

int hrl_can_take_state(hrl_can_t *d, hrl_robot_state_t *s)
{
    if (!d->state_ready) return 0;
    *s = d->out;
    d->state_ready = false;
    return 1;
}

void hrl_can_status(const hrl_can_t *d, hrl_can_status_t *s, int64_t now_us)
{
    memset(s, 0, sizeof *s);
    s->utime = now_us;
    s->state = d->state;
    s->watchdog = d->wd;
    s->frames_tx = d->frames_tx;
    s->frames_rx = d->frames_rx;
    s->frames_bad = d->frames_bad;
    s->error_frames = d->error_frames;
    s->bus_off_count = d->bus_off_count;
    for (int j = 0; j < NM(d) && j < HRL_CAN_ROBOT_JOINTS; j++) {
        const hrl_can_motor_t *m = &d->m[j];
        bool late = m->pending && now_us - m->pending_since >= (int64_t)d->c.reply_timeout_periods * d->c.period_us;
        s->motor_ok[j] = m->answered && !late && m->lost_run <= d->c.max_lost_replies && m->error == 0;
        s->motor_error[j] = (int8_t)m->error;
        s->motor_temp[j] = m->temp_c;
        s->reply_id[j] = m->reply_id;
        s->lost_replies[j] = m->lost;
    }
    int64_t age = now_us - d->last_cmd_us;
    s->cmd_age_us = age > INT32_MAX ? INT32_MAX : (int32_t)age;
    s->rejected = d->rejected;
    s->fault_cause = d->fault_cause;
    s->tx_dropped = d->tx_dropped;
}
