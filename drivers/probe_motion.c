/* hrl-can-probe's pure parts: the dead-man, hold and jog, measure (drivers/probe_motion.h). */
#include "drivers/probe_motion.h"

#include <math.h>
#include <string.h>

bool hrl_probe_deadman_ok(int64_t last_key_us, int64_t now_us, int64_t timeout_us)
{
    if (last_key_us < 0 || timeout_us <= 0 || now_us < last_key_us) return false;
    return now_us - last_key_us < timeout_us;
}

int hrl_probe_key_class(int byte)
{
    return byte == HRL_PROBE_DEADMAN_KEY ? HRL_PROBE_KEY_DEADMAN : HRL_PROBE_KEY_STOP;
}

static double clamp(double x, double lo, double hi) { return x < lo ? lo : x > hi ? hi : x; }

int hrl_probe_motion_init(hrl_probe_motion_t *m, const hrl_probe_motion_cfg_t *c, const double pos[2])
{
    if (!(isfinite(c->tau_max) && c->tau_max > 0) || !(isfinite(c->kp) && c->kp >= 0) ||
        !(isfinite(c->kd) && c->kd >= 0) || c->joint < -1 || c->joint > 1 || !isfinite(pos[0]) ||
        !isfinite(pos[1]) || !isfinite(c->travel))
        return -1;
    if (c->joint >= 0 && !(isfinite(c->rate) && c->rate > 0)) return -1;
    for (int j = 0; j < 2; j++)
        if (!(c->lo[j] < c->hi[j])) return -1;
    memset(m, 0, sizeof *m);
    m->c = *c;
    m->target[0] = pos[0], m->target[1] = pos[1];
    if (c->joint >= 0) {
        m->start = pos[c->joint];
        m->end = clamp(m->start + c->travel, c->lo[c->joint], c->hi[c->joint]);
    }
    return 0;
}

int hrl_probe_motion_step(hrl_probe_motion_t *m, int64_t now_us, bool allowed, const double pos[2],
                          const double vel[2], double tau[2])
{
    const hrl_probe_motion_cfg_t *c = &m->c;
    tau[0] = tau[1] = 0.0;
    bool ok = allowed && isfinite(pos[0]) && isfinite(pos[1]);
    if (!ok) {
        m->active = false;
        return 0;
    }
    if (!m->active) { /* taken (again): hold where the joints are now, no jump back */
        m->target[0] = pos[0], m->target[1] = pos[1];
        m->active = true;
        m->last_us = now_us;
        m->takes++;
    }
    int done = 0;
    if (c->joint >= 0) {
        int j = c->joint;
        double dir = m->end >= m->start ? 1.0 : -1.0;
        /* a stall (a late step) counts as at most 50 ms: no leap of the target after it */
        double dt = clamp((now_us - m->last_us) * 1e-6, 0.0, 0.05);
        double gap = (m->end - m->target[j]) * dir;
        if (gap > 0) m->target[j] += dir * fmin(gap, c->rate * dt);
        done = (m->target[j] - m->end) * dir >= 0;
        if (done && gap > 0) m->target[j] = m->end;
    }
    m->last_us = now_us;
    for (int j = 0; j < 2; j++) {
        double v = isfinite(vel[j]) ? vel[j] : 0.0;
        double t = clamp(c->kp * (m->target[j] - pos[j]) - c->kd * v, -c->tau_max, c->tau_max);
        /* past a soft limit: nothing that pushes the joint further out */
        if ((pos[j] > c->hi[j] && t > 0) || (pos[j] < c->lo[j] && t < 0)) t = 0.0;
        tau[j] = t;
    }
    return done;
}

void hrl_probe_motion_pause(hrl_probe_motion_t *m, int64_t now_us, double tau[2])
{
    tau[0] = tau[1] = 0.0;
    m->last_us = now_us;
}

double hrl_probe_joint_from_motor(double motor, double sign, double gear, double offset)
{
    return sign * (motor / gear - offset);
}

double hrl_probe_motor_torque(double tau_joint, double sign, double gear) { return sign * tau_joint / gear; }

int hrl_probe_measure(double m0, double m1, double turn, double from, double min_motor,
                      hrl_probe_measure_t *out)
{
    double d = m1 - m0;
    if (!isfinite(d) || !isfinite(turn) || turn == 0.0 || !(fabs(d) >= min_motor)) return -1;
    /* motor = gear * (sign * joint + offset): d = gear * sign * turn */
    out->sign = d / turn > 0 ? 1.0 : -1.0;
    out->gear = fabs(d / turn);
    out->offset = isfinite(from) ? m0 / out->gear - out->sign * from : NAN;
    return 0;
}
