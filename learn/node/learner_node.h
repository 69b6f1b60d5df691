/* The lower level as a node of the stack: what hrl-learner does with each message, as pure functions
 * that hrl-learner (over LCM) and hrl-train (in one process) both call, so both give the same trials
 * bit for bit. Runs the module of the current sub-goal every 10th tick, computes the rewards, and
 * detects sub-goal reached, fall, time-out and a completed stand-up. */
#ifndef HRL_LEARN_NODE_LEARNER_NODE_H
#define HRL_LEARN_NODE_LEARNER_NODE_H

#include <stdint.h>
#include <stdio.h>

#include "common/config.h"
#include "common/robot.h"
#include "hrl_actor_output_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"
#include "learn/lower.h"
#include "learn/plain.h"

enum { HRL_VARIANT_TWO_JOINT = 0, HRL_VARIANT_ONE_JOINT = 1, HRL_VARIANT_PLAIN = 2 };
enum { HRL_FALL_KINEMATIC = 0, HRL_FALL_CONTACT = 1 };
enum { HRL_FALL_BY_HEAD_OR_HIP = 0, HRL_FALL_BY_HEAD = 1 };

/* [run] and [trial] (both read whole by the learner and the planner): what a trial is, shared by the learner and the planner. */
typedef struct {
    int variant;            /* HRL_VARIANT_*: [run] variant = two_joint | one_joint | plain */
    int learner_every;      /* ticks per learner step (10 ms at 1 kHz) */
    double dt;              /* s, learner step */
    double time_base;       /* s: a trial runs while t < time_base (T + 1) (paper: 2) */
    double stand_hold;      /* s after reaching the upright goal to count a success; < 0: time_base (T + 1) */
    double upright_theta_m; /* rad: while holding, |theta_m| beyond this is a fall */
    int fall_detect;        /* HRL_FALL_*: heights from the kinematics (hardware too) or sim contacts */
    double h_ground;        /* m: head or hip below this height touches the ground */
    double h_leave;         /* m: ... and has left it once above this */
    int fall_by;            /* HRL_FALL_BY_*: [trial] fall_by = head_or_hip (default) | head (the hip
                               coming down while the head is still on the ground is no fall) */
    double plain_time;      /* s: the plain baseline's time limit per trial */
    double plain_reach;     /* rad: the plain baseline is upright when ||X - goal|| < this */
    int status_every;       /* learner steps between LEARNER_STATUS */
    long max_trials;        /* [run] max_trials: the run stops after this many trials */
    int successes_to_stop;  /* [run] successes: ... or at this many successes (paper: 10) */
    double start_tol;       /* rad, [trial] start_tol_deg: a trial begins only on a robot within
                               this of TRIAL's start posture, every angle (0: not checked) */
    double start_rate_tol;  /* rad/s, [trial] start_rate_tol_deg_s: ... and this still (0: not
                               checked); else the trial ends at once with KIND_NOT_READY */
    double state_timeout;   /* s, [trial] state_timeout_s: a running trial with no state for this
                               long (wall time: hrl-learner measures it) ends with KIND_ABORT
                               (0: never; the robot config sets it: a driver fault stops states) */
} hrl_trial_params_t;

int hrl_trial_params_from_config(hrl_trial_params_t *p, hrl_cfg_t *cfg);

enum { HRL_LN_IDLE = 0, HRL_LN_WAIT_SUBGOAL, HRL_LN_RUNNING, HRL_LN_ENDED };

#define HRL_LN_MAX_REACHED 64

typedef struct {
    hrl_trial_params_t tp;
    hrl_robot_t robot;
    hrl_lower_t *lower; /* hierarchical variants */
    hrl_plain_t *plain; /* plain variant */
    int nx, nu, ndim;   /* state, action, upper-level posture dimensions */

    /* the current trial */
    int phase;
    int32_t trial;
    int32_t step;       /* index of the current sub-goal = sub-goals reached so far */
    int cell, is_final, holding;
    double Xhat[3];     /* rad, the sub-goal in upper-level coordinates */
    double theta_hat[2];
    hrl_ac_t *ac;
    double t_final;     /* s, when the upright goal was reached */
    int head_left, hip_left;
    double perf;        /* m s, integral of head height */
    int n_reached;
    int cells[HRL_LN_MAX_REACHED];
    double thetadot[HRL_LN_MAX_REACHED][3];
    int64_t last_tick;  /* of the last state of this trial taken: older or repeated ticks are rejected */
    int64_t last_step_tick; /* of the last state the module acted on or observed (-1: none) */
    double start_theta[3];  /* rad, TRIAL START's start posture */
    int begin_due;      /* the first sub-goal's module begins on the trial's first state, once that
                           state is found lying still (the robot is placed by hand on hardware) */
    hrl_robot_state_t pending; /* a state that waits for the planner's answer */
    int has_pending;
    /* [lower] chain_values: the module that reached its sub-goal, its update waiting for the next
     * module's value at the arrival state (the next SUBGOAL), with its last reward and that state */
    hrl_ac_t *chain_ac;
    double chain_r, chain_x[6];

    /* counters and the last step, for status */
    int64_t steps;
    double last_r, last_delta, last_V, last_sigma;
    int64_t rejected;
} hrl_learner_t;

/* Reads [run], [trial], [robot], [lower] or [plain]; seed for the RNG. 0, or -1 (error in cfg). */
int hrl_learner_init(hrl_learner_t *ln, hrl_cfg_t *cfg, uint64_t seed);
void hrl_learner_free(hrl_learner_t *ln);

/* What a call produced: at most one ACTOR_OUTPUT and one LOWER_EVENT. `ended` is set when the
 * trial's learning is over (the moment to checkpoint). */
typedef struct {
    int has_output, has_event, ended;
    hrl_actor_output_t output;
    hrl_lower_event_t event;
} hrl_learner_out_t;

void hrl_learner_on_trial(hrl_learner_t *ln, const hrl_trial_t *t, hrl_learner_out_t *out);
void hrl_learner_on_subgoal(hrl_learner_t *ln, const hrl_subgoal_t *sg, hrl_learner_out_t *out);
/* Every ROBOT_STATE; acts on ticks that are multiples of learner_every, or, where that state never
 * came (a lost reply on the robot), on the first state of the next learner_every ticks. */
void hrl_learner_on_state(hrl_learner_t *ln, const hrl_robot_state_t *st, hrl_learner_out_t *out);
void hrl_learner_status(const hrl_learner_t *ln, hrl_learner_status_t *s);
/* The states stopped during a trial (the caller timed [trial] state_timeout_s): the trial ends with
 * KIND_ABORT, nothing learnt from it. No output when no trial runs. */
void hrl_learner_states_lost(hrl_learner_t *ln, hrl_learner_out_t *out);
/* 1 while a trial runs (waiting for its sub-goal or running its module). */
int hrl_learner_in_trial(const hrl_learner_t *ln);

/* The whole learned state (lower level or plain learner) to/from a checkpoint file. */
int hrl_learner_save(const hrl_learner_t *ln, FILE *f);
int hrl_learner_load(hrl_learner_t *ln, FILE *f, char *err, size_t errlen);
/* The same for a transfer (the paper's Section 4): the learned state from the file, every learning
 * parameter (rates, noise schedule, rewards) from the configuration this learner was made with. */
/* The stack's form (learn/node/ckpt.h): the header and the lower level with each module written by
 * put (a reference to its own file); the plain variant as hrl_learner_save. */
int hrl_learner_save_split(const hrl_learner_t *ln, FILE *f, hrl_lower_put_fn put, void *ctx);
/* Either form: a split one needs get (which reads a module's reference and its file); transfer as
 * hrl_learner_load_transfer. hrl_learner_load and _transfer refuse the split form. */
int hrl_learner_load_with(hrl_learner_t *ln, FILE *f, int transfer, hrl_lower_get_fn get,
                          void *ctx, char *err, size_t errlen);
/* The trial number a learner checkpoint was saved at, or -1. */
int hrl_learner_ckpt_trial(FILE *f);
int hrl_learner_load_transfer(hrl_learner_t *ln, FILE *f, char *err, size_t errlen);

/* Upper-level posture from a state: (theta_m, theta1, theta2), or 2 coordinates one-joint. */
void hrl_learner_posture(const hrl_learner_t *ln, const double theta[3], double *X);

#endif
