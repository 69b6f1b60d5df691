/* hrl-train's core: the sim, servo, learner and planner nodes in one process, joined by an
 * in-process message queue that delivers each message to the nodes that subscribe to its channel,
 * in the order published, as the LCM stack does. Every message goes to an LCM log (eventlog), so a
 * training run replays like a stack run. No sockets. */
#ifndef HRL_TOOLS_TRAIN_H
#define HRL_TOOLS_TRAIN_H

#include <stdint.h>
#include <stdio.h>

#include "common/config.h"
#include "control/servo.h"
#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"
#include "sim/sim_node.h"

#define HRL_TRAIN_QUEUE 256

typedef struct {
    int type; /* HRL_TM_* */
    union {
        hrl_robot_state_t state;
        hrl_joint_command_t cmd;
        hrl_actor_output_t actor;
        hrl_subgoal_t subgoal;
        hrl_lower_event_t event;
        hrl_trial_t trial;
        hrl_learner_status_t lstatus;
    } u;
    int32_t cells[HRL_PN_MAX_CELLS]; /* storage for trial_t.cells */
} hrl_train_msg_t;

typedef struct {
    hrl_sim_node_t sim;
    hrl_servo_t servo;
    hrl_learner_t ln;
    hrl_planner_t pl;

    hrl_train_msg_t q[HRL_TRAIN_QUEUE];
    int q_head, q_len;

    void *log;          /* lcm_eventlog_t *, NULL: no log */
    int log_every;      /* 1 kHz channels (ROBOT_STATE, JOINT_COMMAND): every n-th tick is logged */
    int64_t t_base_us;  /* log clock: simulated time of the trials before this one */
    int64_t t_last_us;
    char dir[4096];     /* run folder, "" for none */
    FILE *trials;
    int done, fatal;
    char err[512];
    int64_t messages;   /* delivered */
    int64_t ticks;      /* simulated 1 ms steps */
    unsigned long long seed;
    /* checkpoints ([run] checkpoint_every, checkpoint_fsync): the pair is written at the end of
     * every trial whose number is a multiple of ckpt_every, at the run's end, and at the end of the
     * trial under way when SIGINT/SIGTERM came; fsync only with ckpt_durable */
    int ckpt_every, ckpt_durable;
    int ckpt_due;       /* the trial whose learner was saved at its end (the planner's follows) */
    int ckpt_last;      /* the last trial whose pair was written (0: none yet) */
    int ended_trial;    /* the last trial the planner ended */
    int stopping;       /* a signal came: stop at the end of the trial under way */
} hrl_train_t;

/* Reads every section, opens DIR (creates it; log.lcm, checkpoints/, trials.csv, config.ini) when
 * dir is not NULL. 0, or -1 with the reason in t->err (or in cfg). */
int hrl_train_init(hrl_train_t *t, hrl_cfg_t *cfg, unsigned long long seed, const char *dir,
                   int log_every);
/* Loads learner.ckpt and planner.ckpt from a checkpoint folder. transfer: keep this run's learning
 * parameters (from its config) and count the run from zero (the paper's Section 4). */
int hrl_train_resume(hrl_train_t *t, const char *ckpt_dir, int transfer);
/* Runs until the planner ends the run, or max_trials_now more trials (0: no limit) have ended.
 * progress(ctx) is called at every trial end. On SIGINT/SIGTERM (hrl_running cleared) the trial
 * under way is finished and checkpointed, then it returns -1 ("interrupted"). The last trial ended
 * is checkpointed before it returns (unless a checkpoint itself failed). Returns 0, or -1 (t->err). */
int hrl_train_run(hrl_train_t *t, long max_trials_now, void (*progress)(hrl_train_t *, void *),
                  void *ctx);
int hrl_train_write_summary(hrl_train_t *t, double wall_s);
void hrl_train_free(hrl_train_t *t);

#endif
