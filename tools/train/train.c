/* The one-process trainer: nodes and an in-order message queue standing in for LCM. */
#include "tools/train/train.h"

#include <errno.h>
#include <lcm/eventlog.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "common/atomic_file.h"
#include "learn/node/ckpt.h"
#include "learn/serial.h"
#include "common/proc.h"

enum {
    HRL_TM_STATE = 1, HRL_TM_CMD, HRL_TM_ACTOR, HRL_TM_SUBGOAL, HRL_TM_EVENT, HRL_TM_TRIAL,
    HRL_TM_LSTATUS
};

static const char *channel_of(int type)
{
    switch (type) {
    case HRL_TM_STATE: return "ROBOT_STATE";
    case HRL_TM_CMD: return "JOINT_COMMAND";
    case HRL_TM_ACTOR: return "ACTOR_OUTPUT";
    case HRL_TM_SUBGOAL: return "SUBGOAL";
    case HRL_TM_EVENT: return "LOWER_EVENT";
    case HRL_TM_TRIAL: return "TRIAL";
    case HRL_TM_LSTATUS: return "LEARNER_STATUS";
    default: return "?";
    }
}

static hrl_train_msg_t *push(hrl_train_t *t, int type)
{
    if (t->q_len >= HRL_TRAIN_QUEUE) {
        snprintf(t->err, sizeof t->err, "internal: message queue overflow");
        t->fatal = 1;
        return NULL;
    }
    hrl_train_msg_t *m = &t->q[(t->q_head + t->q_len++) % HRL_TRAIN_QUEUE];
    m->type = type;
    return m;
}

static void push_trial(hrl_train_t *t, const hrl_trial_t *tr)
{
    hrl_train_msg_t *m = push(t, HRL_TM_TRIAL);
    if (!m) return;
    m->u.trial = *tr;
    int n = tr->n_cells < HRL_PN_MAX_CELLS ? tr->n_cells : HRL_PN_MAX_CELLS;
    if (n > 0) memcpy(m->cells, tr->cells, n * sizeof(int32_t));
    m->u.trial.n_cells = n;
    m->u.trial.cells = m->cells;
}

static int save_learner(FILE *f, void *ctx) { return hrl_learner_save(ctx, f); }

static void checkpoint(hrl_train_t *t, const char *name, int (*w)(FILE *, void *), void *ctx)
{
    if (!t->dir[0] || t->fatal) return;
    char path[4200], err[512];
    snprintf(path, sizeof path, "%s/checkpoints", t->dir);
    if (hrl_ckpt_write_opt(path, name, t->ckpt_durable, w, ctx, err, sizeof err) < 0) {
        snprintf(t->err, sizeof t->err, "checkpoint: %s", err);
        t->fatal = 1;
    }
}

/* The learner saves at its trial's end (as hrl-learner does) when that trial is one to checkpoint;
 * the planner's state of the same trial follows when the planner ends it. */
static int ckpt_wanted(const hrl_train_t *t, int trial)
{
    return t->dir[0] && (t->stopping || !hrl_running || trial % t->ckpt_every == 0);
}

static void planner_ckpt(hrl_train_t *t)
{
    hrl_ckpt_bytes_t b = {t->pl.snap, t->pl.snap_len};
    checkpoint(t, "planner", hrl_ckpt_write_bytes, &b);
    if (!t->fatal) t->ckpt_last = t->ended_trial;
}

/* The pair of the last trial ended, unless written already: the learner's state is still the one
 * of that trial's end (it changes only while a trial runs) and the planner's snapshot is kept. */
static void final_ckpt(hrl_train_t *t)
{
    if (!t->dir[0] || t->fatal || t->ended_trial <= 0 || t->ckpt_last == t->ended_trial) return;
    if (t->ckpt_due != t->ended_trial) checkpoint(t, "learner", save_learner, &t->ln);
    t->ckpt_due = t->ended_trial;
    if (t->pl.snap) planner_ckpt(t);
}

static void planner_out(hrl_train_t *t, const hrl_planner_out_t *o)
{
    /* the same publication order as hrl-planner */
    if (o->has_end) {
        push_trial(t, &o->end);
        t->ended_trial = o->end.trial;
        /* the state at the trial's end, as hrl-planner saves it (its snapshot is kept until the
         * next trial's end) */
        if (o->snapshot) {
            if (t->ckpt_due == o->end.trial) planner_ckpt(t);
        } else if (t->dir[0]) { /* the state could not be saved (non-finite): never go on unsaved */
            snprintf(t->err, sizeof t->err, "checkpoint: planner: %s",
                     hrl_ser_refusal()[0] ? hrl_ser_refusal() : "cannot serialise the planner");
            t->fatal = 1;
        }
        if (t->trials) {
            hrl_planner_trials_line(&o->end, t->trials);
            fflush(t->trials);
        }
    }
    if (o->has_done) push_trial(t, &o->done);
    if (o->has_start) push_trial(t, &o->start);
    if (o->has_subgoal) {
        hrl_train_msg_t *m = push(t, HRL_TM_SUBGOAL);
        if (m) m->u.subgoal = o->subgoal;
    }
}

static void learner_out(hrl_train_t *t, const hrl_learner_out_t *o)
{
    /* the same publication order as hrl-learner */
    if (o->has_event) {
        hrl_train_msg_t *m = push(t, HRL_TM_EVENT);
        if (m) m->u.event = o->event;
    }
    if (o->has_output) {
        hrl_train_msg_t *m = push(t, HRL_TM_ACTOR);
        if (m) m->u.actor = o->output;
    }
    if (o->ended && ckpt_wanted(t, t->ln.trial)) {
        checkpoint(t, "learner", save_learner, &t->ln);
        t->ckpt_due = t->ln.trial;
    }
    if (o->has_output && t->ln.steps % t->ln.tp.status_every == 0) {
        hrl_train_msg_t *m = push(t, HRL_TM_LSTATUS);
        if (m) hrl_learner_status(&t->ln, &m->u.lstatus);
    }
}

static void push_cmd(hrl_train_t *t, const hrl_joint_command_t *c)
{
    hrl_train_msg_t *m = push(t, HRL_TM_CMD);
    if (m) m->u.cmd = *c;
}

static void push_state(hrl_train_t *t, const hrl_robot_state_t *s)
{
    hrl_train_msg_t *m = push(t, HRL_TM_STATE);
    if (m) m->u.state = *s;
}

static void log_msg(hrl_train_t *t, const hrl_train_msg_t *m)
{
    if (!t->log) return;
    int64_t tick = -1;
    if (m->type == HRL_TM_STATE) tick = m->u.state.tick;
    if (m->type == HRL_TM_CMD) tick = m->u.cmd.tick;
    if (tick >= 0 && tick % t->log_every != 0) return;
    uint8_t buf[4096];
    int n = -1;
    switch (m->type) {
    case HRL_TM_STATE: n = hrl_robot_state_t_encode(buf, 0, sizeof buf, &m->u.state); break;
    case HRL_TM_CMD: n = hrl_joint_command_t_encode(buf, 0, sizeof buf, &m->u.cmd); break;
    case HRL_TM_ACTOR: n = hrl_actor_output_t_encode(buf, 0, sizeof buf, &m->u.actor); break;
    case HRL_TM_SUBGOAL: n = hrl_subgoal_t_encode(buf, 0, sizeof buf, &m->u.subgoal); break;
    case HRL_TM_EVENT: n = hrl_lower_event_t_encode(buf, 0, sizeof buf, &m->u.event); break;
    case HRL_TM_TRIAL: n = hrl_trial_t_encode(buf, 0, sizeof buf, &m->u.trial); break;
    case HRL_TM_LSTATUS: n = hrl_learner_status_t_encode(buf, 0, sizeof buf, &m->u.lstatus); break;
    }
    if (n < 0) return;
    lcm_eventlog_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.timestamp = t->t_last_us;
    ev.channel = (char *)channel_of(m->type);
    ev.channellen = (int32_t)strlen(ev.channel);
    ev.datalen = n;
    ev.data = buf;
    if (lcm_eventlog_write_event(t->log, &ev) != 0) {
        snprintf(t->err, sizeof t->err, "%s/log.lcm: write failed: %s", t->dir, strerror(errno));
        t->fatal = 1;
    }
}

/* Delivers one message to every node that subscribes to its channel. */
static void deliver(hrl_train_t *t, hrl_train_msg_t *m)
{
    hrl_learner_out_t lo;
    hrl_planner_out_t po;
    hrl_joint_command_t cmd;
    hrl_robot_state_t st;
    switch (m->type) {
    case HRL_TM_TRIAL: {
        const hrl_trial_t *tr = &m->u.trial;
        if (tr->phase == HRL_TRIAL_T_PHASE_START) {
            t->t_base_us = t->t_last_us + 1000;
            t->t_last_us = t->t_base_us;
        }
        if (hrl_sim_node_on_trial(&t->sim, tr, &st) > 0) push_state(t, &st);
        hrl_servo_on_trial(&t->servo, tr);
        hrl_learner_on_trial(&t->ln, tr, &lo);
        learner_out(t, &lo);
        if (tr->phase == HRL_TRIAL_T_PHASE_DONE) t->done = 1;
        break;
    }
    case HRL_TM_SUBGOAL:
        hrl_learner_on_subgoal(&t->ln, &m->u.subgoal, &lo);
        learner_out(t, &lo);
        break;
    case HRL_TM_STATE:
        t->t_last_us = t->t_base_us + m->u.state.tick * 1000;
        hrl_learner_on_state(&t->ln, &m->u.state, &lo);
        learner_out(t, &lo);
        if (hrl_servo_on_state(&t->servo, &m->u.state, &cmd) == 1) push_cmd(t, &cmd);
        break;
    case HRL_TM_ACTOR:
        if (hrl_servo_on_actor(&t->servo, &m->u.actor, &cmd) == 1) push_cmd(t, &cmd);
        break;
    case HRL_TM_CMD:
        if (hrl_sim_node_on_command(&t->sim, &m->u.cmd, &st) > 0) {
            t->ticks++;
            push_state(t, &st);
        }
        break;
    case HRL_TM_EVENT:
        hrl_planner_on_event(&t->pl, &m->u.event, &po);
        planner_out(t, &po);
        break;
    default:
        break;
    }
}

int hrl_train_init(hrl_train_t *t, hrl_cfg_t *cfg, unsigned long long seed, const char *dir,
                   int log_every)
{
    memset(t, 0, sizeof *t);
    t->seed = seed;
    t->log_every = log_every > 0 ? log_every : 1;
    hrl_sim_params_t sp;
    if (hrl_sim_params_from_config(&sp, cfg) < 0) return -1;
    if (hrl_sim_node_init(&t->sim, &sp) < 0) {
        snprintf(t->err, sizeof t->err, "cannot create the simulator");
        return -1;
    }
    hrl_servo_params_t vp;
    if (hrl_servo_params_from_config(&vp, cfg) < 0) return -1;
    vp.clocked = 0;
    hrl_servo_init(&t->servo, &vp);
    /* one process, one session: the keys are read so a config written for the stack loads here,
     * and they must agree, or the sim would refuse every command, as hrl-sim would */
    t->sim.session = hrl_sim_node_session_from_config(cfg);
    if (hrl_cfg_error(cfg)) return -1;
    if (t->sim.session != vp.session) {
        hrl_cfg_fail(cfg, "[servo] session and [sim] session differ: the sim would obey no command");
        return -1;
    }
    if (hrl_learner_init(&t->ln, cfg, seed) < 0) return -1;
    if (hrl_planner_init(&t->pl, cfg, seed) < 0) return -1;
    if (vp.learner_every != t->ln.tp.learner_every) {
        hrl_cfg_fail(cfg, "[servo] learner_every = %d but [trial] learner_every = %d",
                     vp.learner_every, t->ln.tp.learner_every);
        return -1;
    }
    t->ckpt_every = (int)hrl_cfg_int(cfg, "run", "checkpoint_every", 50, 1, 1000000);
    t->ckpt_durable = hrl_cfg_bool(cfg, "run", "checkpoint_fsync", false);
    if (hrl_cfg_error(cfg)) return -1;
    if (dir) {
        snprintf(t->dir, sizeof t->dir, "%s", dir);
        char p[4200];
        if (hrl_ckpt_mkdir(dir, p, sizeof p, t->err, sizeof t->err) < 0) return -1;
        snprintf(p, sizeof p, "%s/log.lcm", dir);
        t->log = lcm_eventlog_create(p, "w");
        if (!t->log) {
            snprintf(t->err, sizeof t->err, "%s: cannot create: %s", p, strerror(errno));
            return -1;
        }
        snprintf(p, sizeof p, "%s/trials.csv", dir);
        t->trials = fopen(p, "w");
        if (!t->trials) {
            snprintf(t->err, sizeof t->err, "%s: cannot create: %s", p, strerror(errno));
            return -1;
        }
        hrl_planner_trials_header(t->trials);
    }
    return 0;
}

static int load_one(const char *path, hrl_train_t *t, int planner, int transfer)
{
    char err[512];
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(t->err, sizeof t->err, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    int rc = planner    ? hrl_planner_load(&t->pl, f, err, sizeof err)
             : hrl_ckpt_learner_load(&t->ln, f, path, transfer, NULL, err, sizeof err);
    fclose(f);
    if (rc < 0) snprintf(t->err, sizeof t->err, "%s: %s", path, err);
    return rc;
}

int hrl_train_resume(hrl_train_t *t, const char *ckpt_dir, int transfer)
{
    char lp[4200], pp[4200];
    if (hrl_ckpt_pick(ckpt_dir, lp, pp, sizeof lp, t->err, sizeof t->err) < 0) return -1;
    if (load_one(lp, t, 0, transfer) < 0) return -1;
    if (load_one(pp, t, 1, transfer) < 0) return -1;
    if (transfer) hrl_planner_new_run(&t->pl);
    return 0;
}

int hrl_train_run(hrl_train_t *t, long max_trials_now, void (*progress)(hrl_train_t *, void *),
                  void *ctx)
{
    hrl_planner_out_t po;
    hrl_planner_begin(&t->pl, &po);
    planner_out(t, &po);
    long ended = 0;
    while (t->q_len > 0 && !t->done && !t->fatal) {
        if (!hrl_running) t->stopping = 1; /* SIGINT/SIGTERM: stop at this trial's end */
        hrl_train_msg_t *m = &t->q[t->q_head];
        t->q_head = (t->q_head + 1) % HRL_TRAIN_QUEUE;
        t->q_len--;
        t->messages++;
        log_msg(t, m);
        int end = m->type == HRL_TM_TRIAL && m->u.trial.phase == HRL_TRIAL_T_PHASE_END;
        /* copy out: delivering may push into the slot just freed */
        hrl_train_msg_t cur = *m;
        if (cur.type == HRL_TM_TRIAL) cur.u.trial.cells = cur.cells;
        deliver(t, &cur);
        if (end) {
            ended++;
            if (progress) progress(t, ctx);
            if (max_trials_now > 0 && ended >= max_trials_now) break;
            if (t->stopping) break;
        }
    }
    final_ckpt(t);
    if (t->stopping && !t->fatal) {
        snprintf(t->err, sizeof t->err, "interrupted after %d trials (checkpointed)", t->ended_trial);
        t->fatal = 1;
    }
    /* log what remains queued at the end (the DONE message) */
    while (t->q_len > 0 && !t->fatal) {
        log_msg(t, &t->q[t->q_head]);
        t->q_head = (t->q_head + 1) % HRL_TRAIN_QUEUE;
        t->q_len--;
    }
    if (!t->fatal && !t->done && max_trials_now == 0) {
        snprintf(t->err, sizeof t->err, "internal: the run stalled (no message to deliver)");
        t->fatal = 1;
    }
    return t->fatal ? -1 : 0;
}

int hrl_train_write_summary(hrl_train_t *t, double wall_s)
{
    if (!t->dir[0]) return 0;
    char path[4200];
    snprintf(path, sizeof path, "%s/summary.ini", t->dir);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    hrl_planner_write_summary(&t->pl, f, t->seed, wall_s);
    fprintf(f, "messages = %lld\n", (long long)t->messages);
    fprintf(f, "real_time_factor = %.2f\n", wall_s > 0 ? t->ticks * 1e-3 / wall_s : 0.0);
    return fclose(f);
}

void hrl_train_free(hrl_train_t *t)
{
    if (t->log) lcm_eventlog_destroy(t->log);
    if (t->trials) fclose(t->trials);
    hrl_sim_node_free(&t->sim);
    hrl_learner_free(&t->ln);
    hrl_planner_free(&t->pl);
    t->log = NULL;
    t->trials = NULL;
}
