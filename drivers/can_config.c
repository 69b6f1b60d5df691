/* hrl-can's configuration: [can] (bus, watchdog, limits, the motor count), [motor0] .. (type, id,
 * ranges, gear, sign, offset) and [pitch] (the sensor's frame, or two frames, as DBC-style
 * signals). */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "drivers/can_driver.h"

void hrl_can_cfg_default(hrl_can_cfg_t *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->ifname, sizeof c->ifname, "can0");
    c->master_id = 0;
    c->period_us = 1000;
    c->motors = HRL_CAN_MOTORS;
    for (int j = 0; j < HRL_CAN_MAX_MOTORS; j++) {
        c->motor[j].type = HRL_ACT_MIT;
        c->motor[j].id = j + 1;
        hrl_mit_range_default(&c->motor[j].range);
        c->motor[j].gear = 1.0;
        c->motor[j].sign = 1.0;
        c->motor[j].offset = 0.0;
        c->motor[j].start_min = -INFINITY;
        c->motor[j].start_max = INFINITY;
        c->motor[j].joint_min = -INFINITY;
        c->motor[j].joint_max = INFINITY;
    }
    c->pitch.id = 0x10;
    c->pitch.dlc = 4;
    c->pitch.deg = true;
    c->pitch.pitch = (hrl_can_signal_t){.start = 0, .length = 2, .big_endian = false,
                                        .is_signed = true, .scale = 0.01, .offset = 0.0};
    c->pitch.rate = (hrl_can_signal_t){.start = 2, .length = 2, .big_endian = false,
                                       .is_signed = true, .scale = 0.1, .offset = 0.0};
    c->pitch.rate_id = 0; /* the rate in the pitch's frame */
    c->pitch.rate_dlc = 0;
    c->pitch.timeout_periods = 50;
    c->tau_max = 24.0; /* u_max of the paper's servo */
    c->damp_kd = 1.0;  /* about the servo's b = 0.017 N m s/deg */
    c->kd_max = 5.0;
    c->temp_max_c = 80.0;
    c->wd_zero_periods = 5;
    c->wd_damp_periods = 50;
    c->wd_disable_periods = 1000;
    c->reply_timeout_periods = 20;
    c->max_lost_replies = 5; /* the open-loop time the watchdog allows already (wd_zero_periods) */
    c->lost_after_periods = 1;
    c->reset_jump_rad = 0.1;
    c->reset_torque_nm = 2.0;
    c->probe_periods = 10;
    c->rate_source = HRL_CAN_RATE_DIFF;
    c->rate_cutoff_hz = 50.0;
}

static void read_signal(hrl_cfg_t *cfg, const char *name, hrl_can_signal_t *s, int min_len)
{
    static const char *const orders[] = {"little", "big", NULL};
    char k[64];
#define KEY(x) (snprintf(k, sizeof k, "%s_%s", name, x), k)
    s->start = (int)hrl_cfg_int(cfg, "pitch", KEY("start"), s->start, 0, 7);
    s->length = (int)hrl_cfg_int(cfg, "pitch", KEY("length"), s->length, min_len, 4);
    s->big_endian = hrl_cfg_choice(cfg, "pitch", KEY("order"), orders, s->big_endian ? 1 : 0) == 1;
    s->is_signed = hrl_cfg_bool(cfg, "pitch", KEY("signed"), s->is_signed);
    s->scale = hrl_cfg_double(cfg, "pitch", KEY("scale"), s->scale, -1e6, 1e6);
    s->offset = hrl_cfg_double(cfg, "pitch", KEY("offset"), s->offset, -1e6, 1e6);
#undef KEY
}

int hrl_can_cfg_read(hrl_can_cfg_t *c, hrl_cfg_t *cfg, char *err, size_t errlen)
{
    hrl_can_cfg_default(c);
    const char *ifn = hrl_cfg_string(cfg, "can", "interface", c->ifname);
    snprintf(c->ifname, sizeof c->ifname, "%.127s", ifn);
    c->master_id = (int)hrl_cfg_int(cfg, "can", "master_id", c->master_id, 0, 0x7FF);
    c->period_us = (int)hrl_cfg_int(cfg, "can", "period_us", c->period_us, 100, 100000);
    c->motors = (int)hrl_cfg_int(cfg, "can", "motors", c->motors, 1, HRL_CAN_MAX_MOTORS);
    if (c->motors < 1 || c->motors > HRL_CAN_MAX_MOTORS) c->motors = HRL_CAN_MOTORS; /* the error is kept */
    static const char *const rid[] = {"auto", "master", "motor", NULL}; /* HRL_CAN_REPLY_* order */
    c->reply_id = hrl_cfg_choice(cfg, "can", "reply_id", rid, c->reply_id);
    c->tau_max = hrl_cfg_double(cfg, "can", "tau_max", c->tau_max, 0.0, 1000.0);
    c->damp_kd = hrl_cfg_double(cfg, "can", "damp_kd", c->damp_kd, 0.0, 100.0);
    c->kd_max = hrl_cfg_double(cfg, "can", "kd_max", c->kd_max, 0.0, 100.0);
    c->temp_max_c = hrl_cfg_double(cfg, "can", "temp_max_c", c->temp_max_c, 0.0, 200.0);
    c->wd_zero_periods = (int)hrl_cfg_int(cfg, "can", "wd_zero_periods", c->wd_zero_periods, 1, 100000);
    c->wd_damp_periods = (int)hrl_cfg_int(cfg, "can", "wd_damp_periods", c->wd_damp_periods, 1, 1000000);
    c->wd_disable_periods =
        (int)hrl_cfg_int(cfg, "can", "wd_disable_periods", c->wd_disable_periods, 1, 10000000);
    c->reply_timeout_periods =
        (int)hrl_cfg_int(cfg, "can", "reply_timeout_periods", c->reply_timeout_periods, 1, 100000);
    c->probe_periods = (int)hrl_cfg_int(cfg, "can", "probe_periods", c->probe_periods, 1, 100000);
    c->max_lost_replies = (int)hrl_cfg_int(cfg, "can", "max_lost_replies", c->max_lost_replies, 0, 100000);
    c->lost_after_periods = (int)hrl_cfg_int(cfg, "can", "lost_after_periods", c->lost_after_periods, 1, 100000);
    c->reset_jump_rad = hrl_cfg_double(cfg, "can", "reset_jump_rad", c->reset_jump_rad, 1e-3, 1e3);
    c->reset_torque_nm = hrl_cfg_double(cfg, "can", "reset_torque_nm", c->reset_torque_nm, 0.01, 1e3);
    static const char *const rs[] = {"diff", "motor", NULL};
    c->rate_source = hrl_cfg_choice(cfg, "can", "rate_source", rs, c->rate_source);
    c->rate_cutoff_hz = hrl_cfg_double(cfg, "can", "rate_cutoff_hz", c->rate_cutoff_hz, 0.0, 1e5);
    c->session = hrl_cfg_int(cfg, "can", "session", c->session, 0, LONG_MAX);
    c->armed = hrl_cfg_bool(cfg, "can", "armed", c->armed);

    for (int j = 0; j < c->motors; j++) {
        char sec[24];
        snprintf(sec, sizeof sec, "motor%d", j);
        hrl_can_motor_cfg_t *m = &c->motor[j];
        m->type = hrl_cfg_choice(cfg, sec, "type", hrl_actuator_names(), m->type);
        const hrl_actuator_ops_t *ops = hrl_actuator_ops(m->type);
        if (!ops) ops = hrl_actuator_ops(HRL_ACT_MIT); /* a bad type: the config error says so */
        hrl_mit_range_t *r = &m->range;
        /* the motor model's ranges scale every frame: no silent AK70-10 default for any of them */
        static const char *const need[] = {"p_min", "p_max", "v_min", "v_max", "kp_min",
                                           "kp_max", "kd_min", "kd_max", "t_min", "t_max", NULL};
        for (int k = 0; need[k]; k++)
            if (!hrl_cfg_has(cfg, sec, need[k])) {
                snprintf(err, errlen, "%s.%s is missing: give each motor's ranges explicitly (the "
                         "firmware's P_MIN .. T_MAX; config/can.ini has an AK70-10's)", sec, need[k]);
                return -1;
            }
        /* the ids the protocol can address and its replies can name (MIT: byte 0, 1 .. 255) */
        m->id = (int)hrl_cfg_int(cfg, sec, "id", m->id, ops->id_min, ops->id_max);
        r->p_min = hrl_cfg_double(cfg, sec, "p_min", r->p_min, -1e4, 0.0);
        r->p_max = hrl_cfg_double(cfg, sec, "p_max", r->p_max, 1e-3, 1e4);
        r->v_min = hrl_cfg_double(cfg, sec, "v_min", r->v_min, -1e4, 0.0);
        r->v_max = hrl_cfg_double(cfg, sec, "v_max", r->v_max, 1e-3, 1e4);
        r->kp_min = hrl_cfg_double(cfg, sec, "kp_min", r->kp_min, 0.0, 0.0);
        r->kp_max = hrl_cfg_double(cfg, sec, "kp_max", r->kp_max, 1e-3, 1e5);
        r->kd_min = hrl_cfg_double(cfg, sec, "kd_min", r->kd_min, 0.0, 0.0);
        r->kd_max = hrl_cfg_double(cfg, sec, "kd_max", r->kd_max, 1e-3, 1e4);
        r->t_min = hrl_cfg_double(cfg, sec, "t_min", r->t_min, -1e4, 0.0);
        r->t_max = hrl_cfg_double(cfg, sec, "t_max", r->t_max, 1e-3, 1e4);
        m->gear = hrl_cfg_double(cfg, sec, "gear", m->gear, 1e-3, 1e4);
        static const char *const signs[] = {"1", "-1", "+1", NULL};
        m->sign = hrl_cfg_choice(cfg, sec, "sign", signs, 0) == 1 ? -1.0 : 1.0;
        m->offset = hrl_cfg_deg(cfg, sec, "offset_deg", m->offset, -36000.0, 36000.0);
        /* where the joint may read at start-up (a lying robot); absent: anywhere */
        m->start_min = hrl_cfg_deg(cfg, sec, "start_min_deg", -1e300, -1e300, 36000.0);
        m->start_max = hrl_cfg_deg(cfg, sec, "start_max_deg", 1e300, -36000.0, 1e300);
        if (m->start_min < -1e200) m->start_min = -INFINITY;
        if (m->start_max > 1e200) m->start_max = INFINITY;
        /* soft limits: past one, no torque that pushes the joint further out; absent: none */
        m->joint_min = hrl_cfg_deg(cfg, sec, "joint_min_deg", -1e300, -1e300, 36000.0);
        m->joint_max = hrl_cfg_deg(cfg, sec, "joint_max_deg", 1e300, -36000.0, 1e300);
        if (m->joint_min < -1e200) m->joint_min = -INFINITY;
        if (m->joint_max > 1e200) m->joint_max = INFINITY;
    }

    hrl_can_pitch_cfg_t *p = &c->pitch;
    p->id = (int)hrl_cfg_int(cfg, "pitch", "id", p->id, 1, 0x7FF);
    p->dlc = (int)hrl_cfg_int(cfg, "pitch", "dlc", p->dlc, 1, 8);
    static const char *const units[] = {"deg", "rad", NULL};
    p->deg = hrl_cfg_choice(cfg, "pitch", "unit", units, p->deg ? 0 : 1) == 0;
    read_signal(cfg, "pitch", &p->pitch, 1);
    read_signal(cfg, "rate", &p->rate, 0);
    /* a sensor that sends its rate in a frame of its own: that frame's id and length */
    p->rate_id = (int)hrl_cfg_int(cfg, "pitch", "rate_id", p->rate_id, 0, 0x7FF);
    p->rate_dlc = (int)hrl_cfg_int(cfg, "pitch", "rate_dlc", p->dlc, 1, 8);
    p->timeout_periods = (int)hrl_cfg_int(cfg, "pitch", "timeout_periods", p->timeout_periods, 1, 100000);
    if (hrl_cfg_error(cfg)) {
        snprintf(err, errlen, "%s", hrl_cfg_error(cfg));
        return -1;
    }

    /* cross-checks that no single getter can make */
    char why[160] = "";
    if (strncmp(c->ifname, "unix:", 5) && strlen(c->ifname) >= 16) /* IFNAMSIZ */
        snprintf(why, sizeof why, "can.interface = '%s': longer than 15 characters", c->ifname);
    if (hrl_can_signal_check(&p->pitch, p->dlc) < 0)
        snprintf(why, sizeof why, "pitch.pitch_*: signal does not fit in dlc %d bytes", p->dlc);
    else if (p->rate_id && p->rate.length == 0)
        snprintf(why, sizeof why, "pitch.rate_id = %d: a rate frame needs its signal (rate_length 1..4)", p->rate_id);
    else if (p->rate_id && hrl_can_signal_check(&p->rate, p->rate_dlc) < 0)
        snprintf(why, sizeof why, "pitch.rate_*: signal does not fit in rate_dlc %d bytes", p->rate_dlc);
    else if (!p->rate_id && p->rate.length > 0 && hrl_can_signal_check(&p->rate, p->dlc) < 0)
        snprintf(why, sizeof why, "pitch.rate_*: signal does not fit in dlc %d bytes", p->dlc);
    for (int j = 0; j < c->motors && !why[0]; j++)
        if (!(c->motor[j].start_min < c->motor[j].start_max))
            snprintf(why, sizeof why, "motor%d.start_min_deg must be below start_max_deg", j);
        else if (!(c->motor[j].joint_min < c->motor[j].joint_max))
            snprintf(why, sizeof why, "motor%d.joint_min_deg must be below joint_max_deg", j);
    for (int j = 0; j < c->motors && !why[0]; j++) {
        int id = c->motor[j].id;
        if (id == c->master_id || id == p->id || id == p->rate_id)
            snprintf(why, sizeof why, "motor%d.id = %d: clashes with can.master_id, pitch.id or pitch.rate_id", j, id);
        for (int k = 0; k < j; k++)
            if (c->motor[k].id == id) snprintf(why, sizeof why, "motor%d.id = %d: used twice", j, id);
    }
    if (!why[0] && p->id == c->master_id)
        snprintf(why, sizeof why, "pitch.id = %d: clashes with can.master_id", p->id);
    if (!why[0] && p->rate_id && (p->rate_id == c->master_id || p->rate_id == p->id))
        snprintf(why, sizeof why, "pitch.rate_id = %d: clashes with can.master_id or pitch.id", p->rate_id);
    if (why[0]) {
        snprintf(err, errlen, "%s", why);
        return -1;
    }
    return 0;
}

int hrl_can_cfg_check_robot(const hrl_can_cfg_t *c, char *err, size_t errlen)
{
    if (c->motors == HRL_CAN_ROBOT_JOINTS) return 0;
    snprintf(err, errlen, "can.motors = %d: the robot has %d joints (hip, knee; ROBOT_STATE and "
             "JOINT_COMMAND carry %d), one motor each: set can.motors = %d", c->motors,
             HRL_CAN_ROBOT_JOINTS, HRL_CAN_ROBOT_JOINTS, HRL_CAN_ROBOT_JOINTS);
    return -1;
}
