/* Servo law (paper eq. 18) and the servo node's logic: lockstep tick matching, the zero-order hold of
 * the learner's output, the posture hold, and the safety rules that zero the torque. Pure: no I/O,
 * no clock (times come in as arguments), no allocation. */
#include "control/servo.h"

#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#define PI 3.14159265358979323846

void hrl_servo_params_default(hrl_servo_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->k = 0.26 / HRL_DEG;
    p->b = 0.017 / HRL_DEG;
    p->u_max = 24.0;
    p->tau_limit = 24.0;
    p->tau_sign[0] = p->tau_sign[1] = 1.0;
    p->hold_joint = HRL_SERVO_HOLD_NONE;
    p->hold_angle = 0.0;
    /* 5 deg past the sim's mechanical stops (+-160): a reading there is a fault, not a posture */
    p->joint_min[0] = p->joint_min[1] = -165 * HRL_DEG;
    p->joint_max[0] = p->joint_max[1] = 165 * HRL_DEG;
    p->max_state_age_us = 5000;
    p->learner_every = 10;
    p->lockstep_timeout_s = 10.0;
    p->stall_timeout_s = 30.0;
    p->clocked = 0;
    p->period_us = 1000;
    p->status_hz = 10.0;
    p->idle = HRL_SERVO_IDLE_DAMP;
    p->idle_kd = 1.0;
    p->idle_tau_max = 5.0;
}

int hrl_servo_params_from_config(hrl_servo_params_t *p, hrl_cfg_t *cfg)
{
    static const char *const modes[] = {"lockstep", "clocked", NULL};
    static const char *const holds[] = {"none", "hip", "knee", NULL};
    const char *S = "servo";
    hrl_servo_params_default(p);
    p->clocked = hrl_cfg_choice(cfg, S, "mode", modes, 0);
    /* the paper's units in the file, SI inside: N m/deg -> N m/rad */
    p->k = hrl_cfg_double(cfg, S, "k_deg", 0.26, 0.0, 100.0) / HRL_DEG;
    p->b = hrl_cfg_double(cfg, S, "b_deg", 0.017, 0.0, 100.0) / HRL_DEG;
    p->u_max = hrl_cfg_double(cfg, S, "u_max", 24.0, 1e-3, 1000.0);
    p->tau_limit = hrl_cfg_double(cfg, S, "tau_limit", 24.0, 0.0, 1000.0);
    static const char *const signs[] = {"1", "-1", "+1", NULL};
    p->tau_sign[0] = hrl_cfg_choice(cfg, S, "hip_tau_sign", signs, 0) == 1 ? -1.0 : 1.0;
    p->tau_sign[1] = hrl_cfg_choice(cfg, S, "knee_tau_sign", signs, 0) == 1 ? -1.0 : 1.0;
    p->hold_joint = hrl_cfg_choice(cfg, S, "hold_joint", holds, 0) - 1;
    p->hold_angle = hrl_cfg_deg(cfg, S, "hold_angle_deg", 0.0, -180.0, 180.0);
    p->joint_min[0] = hrl_cfg_deg(cfg, S, "hip_min_deg", -165.0, -360.0, 0.0);
    p->joint_max[0] = hrl_cfg_deg(cfg, S, "hip_max_deg", 165.0, 0.0, 360.0);
    p->joint_min[1] = hrl_cfg_deg(cfg, S, "knee_min_deg", -165.0, -360.0, 0.0);
    p->joint_max[1] = hrl_cfg_deg(cfg, S, "knee_max_deg", 165.0, 0.0, 360.0);
    p->max_state_age_us = hrl_cfg_int(cfg, S, "max_state_age_us", 5000, 1, 10000000);
    p->learner_every = (int)hrl_cfg_int(cfg, S, "learner_every", 10, 1, 100000);
    p->lockstep_timeout_s = hrl_cfg_double(cfg, S, "lockstep_timeout_s", 10.0, 0.001, 86400.0);
    p->stall_timeout_s = hrl_cfg_double(cfg, S, "stall_timeout_s", 30.0, 0.001, 86400.0);
    p->period_us = hrl_cfg_int(cfg, S, "period_us", 1000, 50, 1000000);
    p->status_hz = hrl_cfg_double(cfg, S, "status_hz", 10.0, 0.1, 1000.0);
    p->session = hrl_cfg_int(cfg, S, "session", 0, 0, LONG_MAX);
    static const char *const idles[] = {"damp", "zero", "hold", "straight", NULL};
    p->idle = hrl_cfg_choice(cfg, S, "between_trials", idles, HRL_SERVO_IDLE_DAMP);
    p->idle_kd = hrl_cfg_double(cfg, S, "idle_kd", 1.0, 0.0, 50.0);
    p->idle_tau_max = hrl_cfg_double(cfg, S, "idle_tau_max", 5.0, 0.0, 1000.0);
    return hrl_cfg_error(cfg) ? -1 : 0;
}

/* ---- the law ---------------------------------------------------------------------------------- */
double hrl_servo_h(double x) { return (2.0 / PI) * atan((PI / 2.0) * x); }

double hrl_servo_law1(const hrl_servo_params_t *p, double theta_hat, double theta, double theta_dot,
                      double u)
{
    return p->u_max * hrl_servo_h((p->k * (theta_hat - theta) - p->b * theta_dot) / p->u_max + u);
}

static double clamp(double v, double lim) { return v > lim ? lim : v < -lim ? -lim : v; }

void hrl_servo_law(const hrl_servo_params_t *p, const double theta_hat[2], const double u[2],
                   const double theta[2], const double theta_dot[2], double tau[2])
{
    for (int j = 0; j < 2; j++) {
        double t = j == p->hold_joint ? hrl_servo_law1(p, p->hold_angle, theta[j], theta_dot[j], 0.0)
                                      : hrl_servo_law1(p, theta_hat[j], theta[j], theta_dot[j], u[j]);
        tau[j] = clamp(p->tau_sign[j] * t, p->tau_limit);
    }
}

/* ---- node ------------------------------------------------------------------------------------- */
static int finite_n(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* Finite, and within what this robot can do: the learner refuses a state beyond these (a finite
 * but huge value poisons its INGnets), so the servo treats it as it treats a NaN (zero torque, and
 * in lockstep no wait for an output that will not come). Same bounds as learn/node/learner_node.c. */
#define SERVO_MAX_ANGLE (4.0 * PI) /* rad */
#define SERVO_MAX_RATE 1000.0      /* rad/s */

static int state_finite(const hrl_robot_state_t *st)
{
    if (!finite_n(st->theta, 3) || !finite_n(st->theta_dot, 3) || !finite_n(st->tau, 2)) return 0;
    for (int i = 0; i < 3; i++)
        if (fabs(st->theta[i]) > SERVO_MAX_ANGLE || fabs(st->theta_dot[i]) > SERVO_MAX_RATE) return 0;
    return 1;
}

/* An inactive output carries nothing the law reads, so only an active one can be bad. */
static int output_finite(const hrl_actor_output_t *a)
{
    if (!a->active) return 1;
    return finite_n(a->theta_hat, 2) && finite_n(a->u, 2) && finite_n(a->f, 2) && isfinite(a->sigma) &&
           isfinite(a->value);
}

void hrl_servo_init(hrl_servo_t *s, const hrl_servo_params_t *p)
{
    memset(s, 0, sizeof *s);
    s->p = *p;
    s->safety = HRL_SERVO_STATUS_T_SAFE_NO_STATE;
}

/* (trial, tick) order: <0 a before b, 0 same, >0 a after b */
static int order(int32_t trial_a, int64_t tick_a, int32_t trial_b, int64_t tick_b)
{
    if (trial_a != trial_b) return trial_a < trial_b ? -1 : 1;
    return tick_a < tick_b ? -1 : tick_a > tick_b;
}

static int safety_now(const hrl_servo_t *s, int64_t age_us)
{
    if (s->estop) return HRL_SERVO_STATUS_T_SAFE_ESTOP;
    if (s->stopped) return HRL_SERVO_STATUS_T_SAFE_STOPPED;
    if (!s->have_state) return HRL_SERVO_STATUS_T_SAFE_NO_STATE;
    if (s->state_bad || (s->have_out && s->out_bad)) return HRL_SERVO_STATUS_T_SAFE_NONFINITE;
    if (s->p.clocked && age_us > s->p.max_state_age_us) return HRL_SERVO_STATUS_T_SAFE_STALE_STATE;
    for (int j = 0; j < 2; j++) {
        double q = s->st.theta[1 + j];
        if (q < s->p.joint_min[j] || q > s->p.joint_max[j]) return HRL_SERVO_STATUS_T_SAFE_JOINT_LIMIT;
    }
    return HRL_SERVO_STATUS_T_SAFE_OK;
}

static void make_cmd(hrl_servo_t *s, int64_t utime, int64_t age_us, hrl_joint_command_t *cmd)
{
    memset(cmd, 0, sizeof *cmd);
    cmd->utime = utime;
    cmd->tick = s->p.clocked ? s->ck_tick : s->st.tick;
    cmd->trial = s->p.clocked ? s->ck_trial : s->st.trial;
    cmd->session = s->p.session;
    s->state_age_us = (int32_t)(age_us > INT32_MAX ? INT32_MAX : age_us);
    s->safety = safety_now(s, age_us);
    s->periods++;
    if (s->safety != HRL_SERVO_STATUS_T_SAFE_OK) {
        cmd->mode = HRL_JOINT_COMMAND_T_MODE_ZERO;
        s->holding = 0; /* after a zero spell, hold the posture the robot has then, not the old one */
        return;
    }
    if (s->p.clocked && !s->ck_in_trial && s->p.idle == HRL_SERVO_IDLE_STRAIGHT) {
        /* the law's PD to straight joints, u = 0, gently clamped: a placed robot then rests where
         * the model's start posture assumes ([robot] lying_deg: sagging under this hold) */
        static const double straight[2] = {0.0, 0.0}, no_u[2] = {0.0, 0.0};
        const double q[2] = {s->st.theta[1], s->st.theta[2]};
        const double qd[2] = {s->st.theta_dot[1], s->st.theta_dot[2]};
        s->holding = 0;
        cmd->mode = HRL_JOINT_COMMAND_T_MODE_TORQUE;
        hrl_servo_law(&s->p, straight, no_u, q, qd, cmd->tau);
        for (int j = 0; j < 2; j++) cmd->tau[j] = clamp(cmd->tau[j], s->p.idle_tau_max);
        return;
    }
    if (s->p.clocked && !s->ck_in_trial && s->p.idle != HRL_SERVO_IDLE_HOLD) {
        s->holding = 0;
        if (s->p.idle == HRL_SERVO_IDLE_ZERO) {
            cmd->mode = HRL_JOINT_COMMAND_T_MODE_ZERO;
        } else {
            cmd->mode = HRL_JOINT_COMMAND_T_MODE_DAMP;
            cmd->kd[0] = cmd->kd[1] = s->p.idle_kd;
        }
        return;
    }
    const double q[2] = {s->st.theta[1], s->st.theta[2]};
    const double qd[2] = {s->st.theta_dot[1], s->st.theta_dot[2]};
    static const double no_u[2] = {0.0, 0.0};
    const double *target, *u;
    if (s->have_out && s->out.active) {
        s->holding = 0;
        target = s->out.theta_hat;
        u = s->out.u;
    } else {
        if (!s->holding) {
            s->hold_pos[0] = q[0];
            s->hold_pos[1] = q[1];
            s->holding = 1;
        }
        target = s->hold_pos;
        u = no_u;
    }
    cmd->mode = HRL_JOINT_COMMAND_T_MODE_TORQUE;
    hrl_servo_law(&s->p, target, u, q, qd, cmd->tau);
}

static void adopt_output(hrl_servo_t *s, const hrl_actor_output_t *a)
{
    s->out = *a;
    s->have_out = 1;
    s->out_bad = !output_finite(a);
    if (s->out_bad) s->rejected++;
}

int hrl_servo_on_state(hrl_servo_t *s, const hrl_robot_state_t *st, hrl_joint_command_t *cmd)
{
    return hrl_servo_on_state_at(s, st, 0, cmd);
}

/* Clocked: the latest measurement is the one to servo on, whatever tick it carries (the driver
 * stamps it with the command it answered, so it lags by design). Its trial can only be one this
 * servo has started; another is foreign (a second stack, a replay) and is rejected. */
static int clocked_state(hrl_servo_t *s, const hrl_robot_state_t *st, int64_t arrival_us)
{
    if (st->trial < 0 || st->trial > s->ck_trial) {
        s->rejected++;
        return -1;
    }
    s->st = *st;
    s->have_state = 1;
    s->state_arrival_us = arrival_us;
    s->state_bad = !state_finite(st);
    if (s->state_bad) s->rejected++;
    return 0;
}

int hrl_servo_on_state_at(hrl_servo_t *s, const hrl_robot_state_t *st, int64_t arrival_us,
                          hrl_joint_command_t *cmd)
{
    if (s->p.clocked) return clocked_state(s, st, arrival_us);
    /* Lockstep: the plant sends exactly one state next, so only that one is taken: tick 0 of the
     * trial whose START was heard last, or tick k + 1 of the current trial once the command of tick
     * k is out (while it waits for the learner, the plant cannot have stepped); before any state and
     * any START, the first state (hrl-sim --start). Adopting any newer
     * (trial, tick) instead let one forged or stray state lock the servo out of the real ones. */
    int started = 0;
    for (int i = 0; i < s->n_restart && st->tick == 0; i++) started |= st->trial == s->restart_trial[i];
    int new_trial = (!s->have_state && !s->restart) || started;
    int next_tick = s->have_state && st->trial == s->st.trial && st->tick == s->st.tick + 1 && !s->pending;
    if (!new_trial && !next_tick) {
        s->rejected++;
        return -1;
    }
    if (s->pending) s->dropped++; /* a newer state supersedes the one still waiting */
    s->pending = 0;
    if (new_trial) {
        s->pending_ended = 0;
        s->restart = 0;
        s->n_restart = 0;
        s->ended = 0;
        s->have_out = 0;
        s->out_bad = 0;
        s->holding = 0;
    }
    s->st = *st;
    s->have_state = 1;
    s->state_arrival_us = arrival_us;
    s->state_bad = !state_finite(st);
    if (s->state_bad) s->rejected++;

    if (s->have_early) {
        int o = order(s->early.trial, s->early.tick, st->trial, st->tick);
        if (s->early.trial == st->trial && o <= 0) {
            adopt_output(s, &s->early);
            s->have_early = 0;
        } else if (o < 0) {
            s->stale_outputs++;
            s->rejected++;
            s->have_early = 0;
        }
    }

    /* The plant waits for this answer (that is lockstep), so nothing moves while the servo waits for
     * the learner: a learner tick waits for its output even when the command will be zero (e-stop,
     * stop, a joint past its limit). Answering a zero at once would let the plant step on before the
     * output came, and the output would arrive stale and be lost, so the ticks after a zero spell
     * would run on an older one, depending on which process the scheduler ran first. Only a
     * non-finite state, which the learner does not answer, is answered at once. */
    int answered = s->have_out && s->out.trial == st->trial && s->out.tick == st->tick;
    if (st->tick % s->p.learner_every == 0 && !answered && !s->state_bad) {
        s->pending = 1;
        s->pending_ended = 0;
        return 0;
    }
    make_cmd(s, st->utime, 0, cmd);
    return 1;
}

int hrl_servo_on_actor(hrl_servo_t *s, const hrl_actor_output_t *a, hrl_joint_command_t *cmd)
{
    if (s->p.clocked) {
        /* The learner lags the state by design: any output of the running trial, computed from a
         * state of a tick this servo has commanded, not older than the one held, is the latest. */
        int ok = s->ck_in_trial && !s->ck_start_pending && a->trial == s->ck_trial &&
                 a->tick >= 0 && a->tick <= s->ck_tick && (!s->have_out || a->tick >= s->out.tick);
        if (!ok) {
            s->stale_outputs++;
            s->rejected++;
            return 0;
        }
        adopt_output(s, a);
        return 0;
    }
    if (!s->have_state) {
        s->early = *a;
        s->have_early = 1;
        return 0;
    }
    int o = order(a->trial, a->tick, s->st.trial, s->st.tick);
    if (o > 0) { /* computed from a state this servo has not seen yet */
        s->early = *a;
        s->have_early = 1;
        return 0;
    }
    /* lockstep: only the output of the current tick is current */
    if (o < 0) {
        s->stale_outputs++;
        s->rejected++;
        return 0;
    }
    adopt_output(s, a);
    if (s->pending) {
        s->pending = 0;
        s->pending_ended = 0;
        make_cmd(s, s->st.utime, 0, cmd);
        return 1;
    }
    return 0;
}

void hrl_servo_on_operator(hrl_servo_t *s, const hrl_operator_t *op)
{
    if (hrl_op_gate_check(&s->op_gate, op) != HRL_OP_ACT) return;
    switch (op->command) {
    case HRL_OPERATOR_T_CMD_ESTOP: s->estop = 1; break;
    case HRL_OPERATOR_T_CMD_CLEAR: s->estop = 0; break;
    case HRL_OPERATOR_T_CMD_STOP: s->stopped = 1; break;
    case HRL_OPERATOR_T_CMD_START:
    case HRL_OPERATOR_T_CMD_RESUME: s->stopped = 0; break;
    case HRL_OPERATOR_T_CMD_QUIT: s->quit = 1; break;
    default: break;
    }
}

/* Clocked: TRIAL owns the trial number. A START of a trial other than the running (or already
 * pending) one makes the next period tick 0 of it; its END returns to between_trials. A state never
 * starts or ends a trial. */
static void clocked_trial(hrl_servo_t *s, const hrl_trial_t *t)
{
    switch (t->phase) {
    case HRL_TRIAL_T_PHASE_START:
        if (t->trial == (s->ck_start_pending ? s->ck_next_trial : s->ck_trial)) break; /* resent */
        s->ck_start_pending = 1;
        s->ck_next_trial = t->trial;
        break;
    case HRL_TRIAL_T_PHASE_END:
        if (t->trial == s->ck_trial && !s->ck_start_pending) {
            s->ck_in_trial = 0;
            s->have_out = 0;
            s->out_bad = 0;
        }
        break;
    case HRL_TRIAL_T_PHASE_DONE:
        s->done = 1;
        s->ck_in_trial = 0;
        s->ck_start_pending = 0;
        s->have_out = 0;
        s->out_bad = 0;
        break;
    default: break;
    }
}

void hrl_servo_on_trial(hrl_servo_t *s, const hrl_trial_t *t)
{
    if (s->p.clocked) {
        clocked_trial(s, t);
        return;
    }
    switch (t->phase) {
    case HRL_TRIAL_T_PHASE_START:
        /* a resent START of the running trial changes nothing; another number makes its tick 0 the
         * one state besides the next tick that is taken (the last 4 numbers heard are kept: one
         * forged START cannot lock the planner's trial out) */
        if (s->have_state && t->trial == s->st.trial) break;
        for (int i = 0; i < s->n_restart; i++)
            if (s->restart_trial[i] == t->trial) return;
        if (s->n_restart == 4) {
            memmove(s->restart_trial, s->restart_trial + 1, 3 * sizeof s->restart_trial[0]);
            s->n_restart = 3;
        }
        s->restart_trial[s->n_restart++] = t->trial;
        s->restart = 1;
        if (s->pending) s->pending_ended = 1;
        break;
    case HRL_TRIAL_T_PHASE_END:
        /* the trial is over, whenever the END comes: a learner tick after it (the plant steps on
         * while the END travels) is not answered by the learner either, so it is not waited on */
        if (s->have_state && t->trial == s->st.trial) s->ended = 1;
        break;
    case HRL_TRIAL_T_PHASE_DONE:
        s->done = 1;
        if (s->pending) s->pending_ended = 1;
        break;
    default: break;
    }
}

void hrl_servo_clocked(hrl_servo_t *s, int64_t now_us, hrl_joint_command_t *cmd)
{
    if (s->ck_start_pending) {
        s->ck_start_pending = 0;
        s->ck_trial = s->ck_next_trial;
        s->ck_tick = 0;
        s->ck_t0_us = now_us;
        s->ck_in_trial = 1;
        s->have_out = 0; /* the last trial's output never drives this one */
        s->out_bad = 0;
        s->holding = 0;
    } else if (s->periods == 0) {
        s->ck_t0_us = now_us; /* before the first trial, ticks count from the first period */
    } else {
        int64_t k = (now_us - s->ck_t0_us + s->p.period_us / 2) / s->p.period_us;
        s->ck_tick = k > s->ck_tick ? k : s->ck_tick + 1;
    }
    int64_t age = s->have_state ? now_us - s->state_arrival_us : 0;
    if (age < 0) age = 0;
    make_cmd(s, now_us, age, cmd);
}

int hrl_servo_waiting(const hrl_servo_t *s) { return s->pending && !s->pending_ended && !s->ended; }

int hrl_servo_in_trial(const hrl_servo_t *s)
{
    return !s->p.clocked && s->have_state && !s->ended && !s->done;
}

void hrl_servo_zero(const hrl_servo_t *s, int64_t utime, hrl_joint_command_t *cmd)
{
    memset(cmd, 0, sizeof *cmd);
    cmd->utime = utime;
    cmd->tick = s->p.clocked ? s->ck_tick : s->st.tick;
    cmd->trial = s->p.clocked ? s->ck_trial : s->st.trial;
    cmd->session = s->p.session;
    cmd->mode = HRL_JOINT_COMMAND_T_MODE_ZERO;
}

void hrl_servo_status(const hrl_servo_t *s, hrl_servo_status_t *st)
{
    memset(st, 0, sizeof *st);
    st->tick = s->p.clocked ? s->ck_tick : s->st.tick;
    st->trial = s->p.clocked ? s->ck_trial : s->st.trial;
    st->mode = s->p.clocked ? HRL_SERVO_STATUS_T_MODE_CLOCKED : HRL_SERVO_STATUS_T_MODE_LOCKSTEP;
    st->safety = (int8_t)s->safety;
    st->periods = s->periods;
    st->rejected = s->rejected;
    st->state_age_us = s->state_age_us;
    int64_t age = s->have_out ? (s->p.clocked ? s->ck_tick : s->st.tick) - s->out.tick : -1;
    st->output_age_ticks = (int32_t)(age > INT32_MAX ? INT32_MAX : age);
}
