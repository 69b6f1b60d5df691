/* The lower level's trial logic: one module per sub-goal, rewards (19)-(20), event detection. */
#include "learn/node/learner_node.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "learn/serial.h"

int hrl_trial_params_from_config(hrl_trial_params_t *p, hrl_cfg_t *cfg)
{
    static const char *const variants[] = {"two_joint", "one_joint", "plain", NULL};
    static const char *const falls[] = {"kinematic", "contact", NULL};
    p->variant = hrl_cfg_choice(cfg, "run", "variant", variants, HRL_VARIANT_TWO_JOINT);
    p->learner_every = (int)hrl_cfg_int(cfg, "trial", "learner_every", 10, 1, 1000);
    p->dt = p->learner_every * 0.001;
    p->time_base = hrl_cfg_double(cfg, "trial", "time_base_s", 2.0, 0.1, 100.0);
    p->stand_hold = hrl_cfg_double(cfg, "trial", "stand_hold_s", -1.0, -1.0, 100.0);
    p->upright_theta_m = hrl_cfg_deg(cfg, "trial", "upright_theta_m_deg", 45.0, 1.0, 90.0);
    p->fall_detect = hrl_cfg_choice(cfg, "trial", "fall_detect", falls, HRL_FALL_KINEMATIC);
    p->h_ground = hrl_cfg_double(cfg, "trial", "h_ground_m", 0.05, 0.0, 1.0);
    p->h_leave = hrl_cfg_double(cfg, "trial", "h_leave_m", 0.10, 0.0, 1.0);
    static const char *const fall_by[] = {"head_or_hip", "head", NULL};
    p->fall_by = hrl_cfg_choice(cfg, "trial", "fall_by", fall_by, HRL_FALL_BY_HEAD_OR_HIP);
    p->plain_time = hrl_cfg_double(cfg, "trial", "plain_time_s", 6.0, 0.1, 100.0);
    p->plain_reach = hrl_cfg_deg(cfg, "trial", "plain_reach_deg", 10.0, 0.1, 90.0);
    p->status_every = (int)hrl_cfg_int(cfg, "trial", "status_every", 10, 1, 100000);
    p->max_trials = hrl_cfg_int(cfg, "run", "max_trials", 1000, 1, 100000000);
    p->successes_to_stop = (int)hrl_cfg_int(cfg, "run", "successes", 10, 1, 1000000);
    p->start_tol = hrl_cfg_deg(cfg, "trial", "start_tol_deg", 20.0, 0.0, 180.0);
    p->start_rate_tol = hrl_cfg_deg(cfg, "trial", "start_rate_tol_deg_s", 30.0, 0.0, 10000.0);
    p->state_timeout = hrl_cfg_double(cfg, "trial", "state_timeout_s", 0.0, 0.0, 3600.0);
    if (p->h_leave < p->h_ground)
        hrl_cfg_fail(cfg, "[trial] h_leave_m = %g is below h_ground_m = %g", p->h_leave, p->h_ground);
    return hrl_cfg_error(cfg) ? -1 : 0;
}

static void set_dims(hrl_learner_t *ln)
{
    if (ln->tp.variant == HRL_VARIANT_TWO_JOINT) {
        ln->nx = 6, ln->nu = 2, ln->ndim = 3;
    } else {
        ln->nx = 4, ln->nu = 1, ln->ndim = 2;
    }
}

int hrl_learner_init(hrl_learner_t *ln, hrl_cfg_t *cfg, uint64_t seed)
{
    memset(ln, 0, sizeof *ln);
    if (hrl_trial_params_from_config(&ln->tp, cfg) < 0) return -1;
    if (hrl_robot_from_config(&ln->robot, cfg) < 0) return -1;
    set_dims(ln);
    uint64_t s = seed * 0x9e3779b97f4a7c15ULL + 0x4c4f574552ULL; /* the learner's own stream */
    if (ln->tp.variant == HRL_VARIANT_PLAIN) {
        hrl_plain_params_t pp;
        if (hrl_plain_params_from_config(&pp, cfg) < 0) return -1;
        ln->plain = hrl_plain_new(&pp, ln->nx, ln->nu, s);
        if (!ln->plain) return -1;
    } else {
        hrl_lower_params_t lp;
        if (hrl_lower_params_from_config(&lp, cfg) < 0) return -1;
        ln->lower = hrl_lower_new(&lp, ln->nx, ln->nu, s);
        if (!ln->lower) return -1;
    }
    ln->phase = HRL_LN_IDLE;
    return 0;
}

void hrl_learner_free(hrl_learner_t *ln)
{
    hrl_lower_free(ln->lower);
    hrl_plain_free(ln->plain);
    ln->lower = NULL;
    ln->plain = NULL;
}

void hrl_learner_posture(const hrl_learner_t *ln, const double theta[3], double *X)
{
    double full[3];
    hrl_kin_posture(&ln->robot, theta, full);
    for (int i = 0; i < ln->ndim; i++) X[i] = full[i];
}

static void state_vector(const hrl_learner_t *ln, const hrl_robot_state_t *st, double *x)
{
    int na = ln->nx / 2;
    for (int i = 0; i < na; i++) {
        x[i] = st->theta[i];
        x[na + i] = st->theta_dot[i];
    }
}

static hrl_rng_t *rng_of(hrl_learner_t *ln)
{
    return ln->lower ? hrl_lower_rng(ln->lower) : hrl_plain_rng(ln->plain);
}

static void fill_event(const hrl_learner_t *ln, const hrl_robot_state_t *st, int kind,
                       double head_h, hrl_learner_out_t *out)
{
    hrl_lower_event_t *e = &out->event;
    memset(e, 0, sizeof *e);
    e->utime = st->utime;
    e->tick = st->tick;
    e->trial = ln->trial;
    e->step = ln->step;
    e->kind = (int8_t)kind;
    e->t_trial = st->tick * 0.001;
    hrl_kin_posture(&ln->robot, st->theta, e->posture);
    for (int i = 0; i < 3; i++) {
        e->theta[i] = st->theta[i];
        e->theta_dot[i] = st->theta_dot[i];
    }
    e->head_height = head_h;
    e->perf_index = ln->perf;
    out->has_event = 1;
}

static void end_trial(hrl_learner_t *ln, hrl_learner_out_t *out)
{
    ln->phase = HRL_LN_ENDED;
    ln->ac = NULL;
    ln->has_pending = 0;
    out->ended = 1;
}

/* [lower] chain_values: the waiting arrival update, paid `v` (the next module's value there, or 0
 * when the trial ends first). */
static void chain_resolve(hrl_learner_t *ln, double v)
{
    if (!ln->chain_ac) return;
    hrl_ac_end(ln->chain_ac, ln->chain_r, v, 1);
    ln->chain_ac = NULL;
}

void hrl_learner_on_trial(hrl_learner_t *ln, const hrl_trial_t *t, hrl_learner_out_t *out)
{
    memset(out, 0, sizeof *out);
    if (t->phase == HRL_TRIAL_T_PHASE_START) {
        /* The planner numbers its trials 1, 2, 3, ...: while a trial goes on only the next is taken
         * (a resent or older START changes nothing, and so does any other number: one forged START
         * of INT32_MAX moved the learner off the planner's trial for good). Idle, up to the next:
         * an older number too (a planner started with --new-run counts from 1 again while this
         * learner resumed at N), any before the first trial (trial 0: a fresh or transferred one). */
        if (ln->phase != HRL_LN_IDLE ? t->trial != ln->trial + 1
                                     : ln->trial > 0 && t->trial > ln->trial + 1)
            return;
        int keep = ln->has_pending && ln->pending.trial == t->trial;
        chain_resolve(ln, 0.0);
        ln->phase = HRL_LN_WAIT_SUBGOAL;
        ln->trial = t->trial;
        ln->step = 0;
        ln->cell = -1;
        ln->is_final = ln->holding = 0;
        ln->ac = NULL;
        ln->t_final = 0;
        ln->head_left = ln->hip_left = 0;
        ln->perf = 0;
        ln->n_reached = 0;
        ln->has_pending = keep;
        ln->last_tick = keep ? ln->pending.tick : -1;
        ln->last_step_tick = -1;
        ln->begin_due = 0;
        for (int i = 0; i < 3; i++) ln->start_theta[i] = t->start_theta[i];
        return;
    }
    if (t->trial != ln->trial) return;
    chain_resolve(ln, 0.0);
    if (ln->phase == HRL_LN_RUNNING || ln->phase == HRL_LN_WAIT_SUBGOAL) {
        /* stopped from outside (operator, planner abort): no update, like a time-out */
        if (ln->ac) hrl_ac_end(ln->ac, 0.0, 0.0, 0);
        end_trial(ln, out);
    }
    ln->phase = HRL_LN_IDLE;
}

/* The physical inputs' plausible range: a finite but huge value (theta_dot = 1e200) makes the
 * INGnet compute inf - inf, and the NaN spreads through the weights for good. Angles of this robot
 * stay within +-pi (pitch) and its stops (+-160 deg); rates seen in training stay below 130 rad/s
 * (falls included): anything beyond these is a broken sensor or a forged message. */
#define LN_MAX_ANGLE (4.0 * 3.14159265358979323846) /* rad */
#define LN_MAX_RATE 1000.0                          /* rad/s */

static int plausible_state(const hrl_robot_state_t *st)
{
    for (int i = 0; i < 3; i++)
        if (!(fabs(st->theta[i]) <= LN_MAX_ANGLE) || !(fabs(st->theta_dot[i]) <= LN_MAX_RATE)) return 0;
    return 1;
}

/* A sub-goal the planner can send: finite, theta_m within +-pi, the joints within the robot's stops. */
static int plausible_subgoal(const hrl_learner_t *ln, const hrl_subgoal_t *sg)
{
    if (sg->cell < 0 || !(fabs(sg->posture[0]) <= 3.14159265358979323846 + 1e-9)) return 0;
    for (int j = 0; j < ln->ndim - 1; j++) {
        double q = sg->posture[1 + j];
        if (!(q >= ln->robot.joint_min[j] - 1e-9 && q <= ln->robot.joint_max[j] + 1e-9)) return 0;
    }
    return 1;
}

/* What the learner publishes must be finite: else no learned output (the servo holds with PD). */
static int finite_output(const hrl_actor_output_t *a)
{
    return isfinite(a->theta_hat[0]) && isfinite(a->theta_hat[1]) && isfinite(a->u[0]) &&
           isfinite(a->u[1]) && isfinite(a->f[0]) && isfinite(a->f[1]) && isfinite(a->sigma) &&
           isfinite(a->value);
}

/* The module acts on state st: one actor-critic step and the output for the next 10 ms. */
static void act(hrl_learner_t *ln, const hrl_robot_state_t *st, double r, hrl_learner_out_t *out)
{
    double x[6];
    state_vector(ln, st, x);
    double sigma_s;
    if (ln->plain)
        sigma_s = hrl_plain_sigma_s(ln->plain, ln->trial);
    else
        sigma_s = hrl_lower_sigma_at(ln->lower, ln->cell, ln->trial, ln->is_final);
    hrl_ac_out_t o;
    hrl_ac_step(ln->ac, x, r, sigma_s, rng_of(ln), &o);
    ln->steps++;
    ln->last_r = r;
    ln->last_V = o.V;
    ln->last_sigma = o.sigma;
    if (o.updated) ln->last_delta = o.delta;

    hrl_actor_output_t *a = &out->output;
    memset(a, 0, sizeof *a);
    a->utime = st->utime;
    a->tick = st->tick;
    a->trial = ln->trial;
    a->step = ln->step;
    a->active = 1;
    a->theta_hat[0] = ln->theta_hat[0];
    a->theta_hat[1] = ln->theta_hat[1];
    for (int j = 0; j < ln->nu; j++) {
        a->f[j] = o.f[j];
        a->u[j] = o.f[j] + o.sigma * o.n[j];
    }
    a->sigma = o.sigma;
    a->value = o.V;
    if (!finite_output(a)) {
        ln->rejected++;
        memset(a->theta_hat, 0, sizeof a->theta_hat);
        memset(a->u, 0, sizeof a->u);
        memset(a->f, 0, sizeof a->f);
        a->sigma = a->value = 0.0;
        a->active = 0;
    }
    out->has_output = 1;
}

static double hold_time(const hrl_learner_t *ln)
{
    return ln->tp.stand_hold >= 0 ? ln->tp.stand_hold : ln->tp.time_base * (ln->step + 1);
}


/* The trial's first state: lying still at the start posture? In simulation the plant is reset
 * there, so it always is; on the robot the operator places it. */
static int lying_still(const hrl_learner_t *ln, const hrl_robot_state_t *st)
{
    for (int i = 0; i < 3; i++) {
        if (ln->tp.start_tol > 0 && fabs(st->theta[i] - ln->start_theta[i]) > ln->tp.start_tol) return 0;
        if (ln->tp.start_rate_tol > 0 && fabs(st->theta_dot[i]) > ln->tp.start_rate_tol) return 0;
    }
    return 1;
}

/* The first sub-goal's module begins here, on the trial's first state, unless the robot is not
 * lying still: then the trial ends at once (KIND_NOT_READY), nothing learnt. 1 to go on. */
static int begin_first(hrl_learner_t *ln, const hrl_robot_state_t *st, hrl_learner_out_t *out)
{
    ln->begin_due = 0;
    if (!lying_still(ln, st)) {
        fill_event(ln, st, HRL_LOWER_EVENT_T_KIND_NOT_READY, 0.0, out);
        end_trial(ln, out);
        return 0;
    }
    hrl_ac_begin(ln->ac, rng_of(ln));
    if (!ln->plain) hrl_lower_begin(ln->lower, ln->cell);
    return 1;
}

/* Observes one 10 ms state of the running trial: the integral, the events, the reward. */
static void observe(hrl_learner_t *ln, const hrl_robot_state_t *st, hrl_learner_out_t *out)
{
    const hrl_trial_params_t *tp = &ln->tp;
    ln->last_step_tick = st->tick;
    if (ln->begin_due && !begin_first(ln, st, out)) return;
    double t = st->tick * 0.001;
    double X[3], x[6];
    hrl_pose_t pose; /* once per step: the posture and both heights come from it */
    hrl_kin_pose(&ln->robot, st->theta, &pose);
    X[0] = hrl_kin_pose_theta_m(&pose);
    X[1] = st->theta[1];
    X[2] = st->theta[2]; /* unused one-joint (ndim 2) */
    state_vector(ln, st, x);
    double ankle = hrl_kin_ankle_height(&ln->robot, st->theta);
    double head_h = ankle + pose.head[1];
    double hip_h = ankle + pose.hip[1];
    if (st->tick > 0) ln->perf += head_h * tp->dt;

    int head_down, hip_down;
    if (tp->fall_detect == HRL_FALL_CONTACT) {
        head_down = (st->contacts & HRL_ROBOT_STATE_T_CONTACT_HEAD) != 0;
        hip_down = (st->contacts & HRL_ROBOT_STATE_T_CONTACT_HIP) != 0;
        ln->head_left |= !head_down && head_h > tp->h_leave;
        ln->hip_left |= !hip_down && hip_h > tp->h_leave;
    } else {
        head_down = head_h < tp->h_ground;
        hip_down = hip_h < tp->h_ground;
        ln->head_left |= head_h > tp->h_leave;
        ln->hip_left |= hip_h > tp->h_leave;
    }
    int hip_counts = tp->fall_by == HRL_FALL_BY_HEAD_OR_HIP;
    int fell = (ln->head_left && head_down) || (hip_counts && ln->hip_left && hip_down) ||
               (ln->holding && fabs(X[0]) > tp->upright_theta_m);

    /* reward of the interval that just ended */
    double r;
    if (ln->plain) {
        double th01[2] = {st->theta[0], st->theta[1]};
        double thd01[2] = {st->theta_dot[0], st->theta_dot[1]};
        r = hrl_plain_reward(ln->plain, head_h, hrl_robot_total_length(&ln->robot), X[0], th01,
                             thd01);
    } else {
        r = hrl_lower_reward_track(ln->lower, X, ln->Xhat, ln->ndim);
    }

    if (fell) {
        double rf = ln->plain ? hrl_plain_reward_fall(ln->plain) : hrl_lower_reward_fall(ln->lower);
        hrl_ac_end(ln->ac, r, rf, 1);
        fill_event(ln, st, HRL_LOWER_EVENT_T_KIND_FALL, head_h, out);
        end_trial(ln, out);
        return;
    }
    if (ln->holding && t - ln->t_final >= hold_time(ln)) {
        hrl_ac_end(ln->ac, r, 0.0, 0);
        if (ln->lower) hrl_lower_on_success(ln->lower, ln->n_reached, ln->cells, ln->thetadot);
        fill_event(ln, st, HRL_LOWER_EVENT_T_KIND_STOOD, head_h, out);
        end_trial(ln, out);
        return;
    }
    if (!ln->holding) {
        int reached;
        if (ln->plain) {
            double d2 = 0;
            for (int i = 0; i < ln->ndim; i++) d2 += X[i] * X[i];
            reached = sqrt(d2) < tp->plain_reach;
        } else {
            reached = hrl_lower_reached(ln->lower, X, ln->Xhat, ln->ndim);
        }
        if (reached && ln->plain) {
            /* the baseline has no sub-goals: it only starts holding */
            ln->holding = 1;
            ln->t_final = t;
        } else if (reached) {
            double hat[3];
            if (hrl_lower_params(ln->lower)->chain_values && !ln->is_final &&
                !hrl_lower_thetadot_hat(ln->lower, ln->cell, hat)) {
                ln->chain_ac = ln->ac; /* paid at the next SUBGOAL, V_next(x) instead of 0 */
                ln->chain_r = r;
                memcpy(ln->chain_x, x, sizeof ln->chain_x);
            } else {
                double rr = hrl_lower_reward_reached(ln->lower, ln->cell, &x[ln->nx / 2]);
                hrl_ac_end(ln->ac, r, rr, 1);
            }
            if (ln->n_reached < HRL_LN_MAX_REACHED) {
                ln->cells[ln->n_reached] = ln->cell;
                for (int i = 0; i < 3; i++) ln->thetadot[ln->n_reached][i] = st->theta_dot[i];
                ln->n_reached++;
            }
            fill_event(ln, st, HRL_LOWER_EVENT_T_KIND_REACHED, head_h, out);
            if (ln->is_final) ln->t_final = t;
            ln->step++;
            ln->ac = NULL;
            ln->phase = HRL_LN_WAIT_SUBGOAL;
            ln->pending = *st;
            ln->has_pending = 1;
            return;
        }
        double limit = ln->plain ? tp->plain_time : tp->time_base * (ln->step + 1);
        if (!ln->holding && t >= limit) {
            hrl_ac_end(ln->ac, r, 0.0, 0);
            fill_event(ln, st, HRL_LOWER_EVENT_T_KIND_TIMEOUT, head_h, out);
            end_trial(ln, out);
            return;
        }
    }
    act(ln, st, r, out);
}

void hrl_learner_on_subgoal(hrl_learner_t *ln, const hrl_subgoal_t *sg, hrl_learner_out_t *out)
{
    memset(out, 0, sizeof *out);
    if (sg->trial != ln->trial || ln->phase != HRL_LN_WAIT_SUBGOAL || sg->step != ln->step ||
        !plausible_subgoal(ln, sg)) {
        ln->rejected++;
        return;
    }
    /* reaching the upright goal is followed by the same goal again: hold it */
    ln->holding = sg->is_final && ln->n_reached > 0 && ln->cells[ln->n_reached - 1] == sg->cell &&
                  ln->is_final;
    ln->cell = sg->cell;
    ln->is_final = sg->is_final;
    for (int i = 0; i < ln->ndim; i++) ln->Xhat[i] = sg->posture[i];
    ln->theta_hat[0] = sg->posture[1];
    ln->theta_hat[1] = ln->ndim == 3 ? sg->posture[2] : 0.0;
    ln->ac = ln->plain ? hrl_plain_ac(ln->plain) : hrl_lower_module(ln->lower, sg->cell);
    chain_resolve(ln, ln->ac && ln->chain_ac ? hrl_ac_value(ln->ac, ln->chain_x, NULL) : 0.0);
    if (!ln->ac) { /* module pool exhausted: the trial cannot go on */
        ln->rejected++;
        return;
    }
    if (ln->step == 0) {
        ln->begin_due = 1; /* on the first state (observe): it must be lying still */
    } else {
        hrl_ac_begin(ln->ac, rng_of(ln));
        if (!ln->plain && !ln->holding) hrl_lower_begin(ln->lower, sg->cell);
    }
    ln->phase = HRL_LN_RUNNING;
    if (ln->has_pending && ln->pending.trial == ln->trial) {
        ln->has_pending = 0;
        const hrl_robot_state_t *st = &ln->pending;
        if (st->tick == 0 || ln->step == 0) {
            observe(ln, st, out); /* a state that came before the trial's first sub-goal */
        } else {
            act(ln, st, 0.0, out); /* already observed when the sub-goal was reached */
        }
    }
}

/* A learner step's state: a multiple of learner_every ticks, or the first state after one that
 * never came. In lockstep every tick comes in order, so only the multiples act. */
static int step_tick(const hrl_learner_t *ln, const hrl_robot_state_t *st)
{
    int64_t every = ln->tp.learner_every;
    if (st->tick % every == 0) return 1;
    int this_trial = st->trial == ln->trial && ln->phase == HRL_LN_RUNNING;
    return this_trial && ln->last_step_tick >= 0 && st->tick / every > ln->last_step_tick / every;
}

void hrl_learner_on_state(hrl_learner_t *ln, const hrl_robot_state_t *st, hrl_learner_out_t *out)
{
    memset(out, 0, sizeof *out);
    if (st->tick < 0 || !step_tick(ln, st)) return;
    if (!plausible_state(st)) {
        ln->rejected++;
        return;
    }
    /* A second publisher or a duplicated packet must not give the learner an extra step (or a false
     * fall) from an old state: within a trial only a newer tick is taken. */
    int this_trial = st->trial == ln->trial &&
                     (ln->phase == HRL_LN_RUNNING || ln->phase == HRL_LN_WAIT_SUBGOAL);
    if (this_trial && st->tick <= ln->last_tick) {
        ln->rejected++;
        return;
    }
    if (ln->phase == HRL_LN_RUNNING && st->trial == ln->trial) {
        ln->last_tick = st->tick;
        observe(ln, st, out);
        return;
    }
    /* a state of this trial before its first sub-goal, or of the next trial before its start */
    if ((ln->phase == HRL_LN_WAIT_SUBGOAL && st->trial == ln->trial && ln->step == 0) ||
        st->trial > ln->trial) {
        if (st->trial == ln->trial) ln->last_tick = st->tick;
        ln->pending = *st;
        ln->has_pending = 1;
    }
}

int hrl_learner_in_trial(const hrl_learner_t *ln)
{
    return ln->phase == HRL_LN_RUNNING || ln->phase == HRL_LN_WAIT_SUBGOAL;
}

void hrl_learner_states_lost(hrl_learner_t *ln, hrl_learner_out_t *out)
{
    memset(out, 0, sizeof *out);
    if (!hrl_learner_in_trial(ln)) return;
    hrl_robot_state_t st;
    memset(&st, 0, sizeof st);
    st.trial = ln->trial;
    st.tick = ln->last_tick > 0 ? ln->last_tick : 0;
    if (ln->has_pending) st = ln->pending;
    chain_resolve(ln, 0.0);
    if (ln->ac && !ln->begin_due) hrl_ac_end(ln->ac, 0.0, 0.0, 0); /* no update, like a stop */
    fill_event(ln, &st, HRL_LOWER_EVENT_T_KIND_ABORT, 0.0, out);
    end_trial(ln, out);
}

void hrl_learner_status(const hrl_learner_t *ln, hrl_learner_status_t *s)
{
    memset(s, 0, sizeof *s);
    s->trial = ln->trial;
    s->step = ln->step;
    s->tick = ln->pending.tick;
    if (ln->lower) {
        s->n_modules = hrl_lower_modules(ln->lower);
    } else {
        s->n_modules = 1;
    }
    if (ln->ac) {
        s->units_critic = hrl_ac_units(ln->ac);
        s->units_actor = hrl_ac_units(ln->ac);
    }
    s->sigma = ln->last_sigma;
    s->value = ln->last_V;
    s->td_error = ln->last_delta;
    s->reward = ln->last_r;
    s->steps = ln->steps;
}

#define LN_MAGIC "HRLN"
#define LN_VERSION 2 /* 2: no transport counters (rejected) in the learned state */

static int write_header(const hrl_learner_t *ln, FILE *f)
{
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_wbuf_i32(&w, ln->tp.variant);
    hrl_wbuf_i32(&w, ln->trial);
    hrl_wbuf_i64(&w, ln->steps);
    int rc = hrl_ser_write_block(f, LN_MAGIC, LN_VERSION, &w);
    hrl_wbuf_free(&w);
    return rc;
}

int hrl_learner_save(const hrl_learner_t *ln, FILE *f)
{
    if (write_header(ln, f) < 0) return -1;
    return ln->lower ? hrl_lower_save(ln->lower, f) : hrl_plain_save(ln->plain, f);
}

int hrl_learner_save_split(const hrl_learner_t *ln, FILE *f, hrl_lower_put_fn put, void *ctx)
{
    if (!ln->lower) return hrl_learner_save(ln, f);
    if (write_header(ln, f) < 0) return -1;
    return hrl_lower_save_split(ln->lower, f, put, ctx);
}

int hrl_learner_load_transfer(hrl_learner_t *ln, FILE *f, char *err, size_t errlen)
{
    return hrl_learner_load_with(ln, f, 1, NULL, NULL, err, errlen);
}

int hrl_learner_load(hrl_learner_t *ln, FILE *f, char *err, size_t errlen)
{
    return hrl_learner_load_with(ln, f, 0, NULL, NULL, err, errlen);
}

/* The magic of the next block of f, the position left as it was. 0, or -1. */
static int peek_magic(FILE *f, char magic[4])
{
    long at = ftell(f);
    if (at < 0 || fread(magic, 1, 4, f) != 4) return -1;
    return fseek(f, at, SEEK_SET) == 0 ? 0 : -1;
}

static int load_state(hrl_learner_t *ln, FILE *f, hrl_lower_get_fn get, void *ctx, char *err,
                      size_t errlen)
{
    uint8_t *buf;
    size_t len;
    if (hrl_ser_read_block(f, LN_MAGIC, LN_VERSION, &buf, &len, err, errlen) < 0) return -1;
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, buf, len);
    int variant = hrl_rbuf_i32(&r);
    int32_t trial = hrl_rbuf_i32(&r);
    int64_t steps = hrl_rbuf_i64(&r);
    int bad = r.err || r.pos != len;
    free(buf);
    if (bad) {
        snprintf(err, errlen, "learner checkpoint: truncated or overlong header");
        return -1;
    }
    if (variant != ln->tp.variant) {
        snprintf(err, errlen, "learner checkpoint is of variant %d, config says %d", variant,
                 ln->tp.variant);
        return -1;
    }
    if (ln->lower) {
        char magic[4];
        int split = peek_magic(f, magic) == 0 && memcmp(magic, "HRLK", 4) == 0;
        if (split && !get) {
            snprintf(err, errlen, "learner checkpoint: its modules are in files of their own (the "
                                  "stack's checkpoint): open it by its path");
            return -1;
        }
        hrl_lower_t *l = split ? hrl_lower_load_split(f, get, ctx, err, errlen)
                               : hrl_lower_load(f, err, errlen);
        if (!l) return -1;
        if (hrl_ser_expect_end(f, "learner", err, errlen) < 0) {
            hrl_lower_free(l);
            return -1;
        }
        hrl_lower_free(ln->lower);
        ln->lower = l;
    } else {
        hrl_plain_t *p = hrl_plain_load(f, err, errlen);
        if (!p) return -1;
        if (hrl_ser_expect_end(f, "learner", err, errlen) < 0) {
            hrl_plain_free(p);
            return -1;
        }
        hrl_plain_free(ln->plain);
        ln->plain = p;
    }
    ln->trial = trial;
    ln->steps = steps;
    ln->phase = HRL_LN_IDLE;
    return 0;
}

int hrl_learner_load_with(hrl_learner_t *ln, FILE *f, int transfer, hrl_lower_get_fn get,
                          void *ctx, char *err, size_t errlen)
{
    hrl_lower_params_t lp;
    hrl_plain_params_t pp;
    if (transfer) {
        if (ln->lower) lp = *hrl_lower_params(ln->lower);
        if (ln->plain) pp = *hrl_plain_params(ln->plain);
    }
    if (load_state(ln, f, get, ctx, err, errlen) < 0) return -1;
    if (!transfer) return 0;
    if (ln->lower) hrl_lower_set_params(ln->lower, &lp);
    if (ln->plain) hrl_plain_set_params(ln->plain, &pp);
    ln->steps = 0;
    ln->trial = 0; /* a new run: LEARNER_STATUS says trial 0 until its first START, not the old count */
    return 0;
}

int hrl_learner_ckpt_trial(FILE *f)
{
    /* the header's second field, after the variant */
    int64_t t = hrl_ser_peek_i32(f, LN_MAGIC, LN_VERSION, 1);
    return t < 0 ? -1 : (int)t;
}
