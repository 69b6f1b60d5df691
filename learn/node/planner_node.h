/* The upper level as a node of the stack: the trial lifecycle, the Q(lambda) update and Boltzmann
 * choice of sub-goals, the run's counters. Pure functions that hrl-planner (over LCM) and hrl-train
 * (in one process) both call. */
#ifndef HRL_LEARN_NODE_PLANNER_NODE_H
#define HRL_LEARN_NODE_PLANNER_NODE_H

#include <stdint.h>
#include <stdio.h>

#include "common/op_gate.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"
#include "learn/node/learner_node.h"
#include "learn/qlambda.h"

#define HRL_PN_MAX_CELLS 64

enum { HRL_MOVES_FREE = 0, HRL_MOVES_NO_BACKWARD = 1, HRL_MOVES_FORWARD = 2 };

typedef struct {
    long max_trials;         /* [run] max_trials: the run stops after this many trials */
    int successes_to_stop;   /* [run] successes: ... or at this many successes (paper: 10) */
    double start_theta[3];   /* rad, [planner] start_deg: the lying start (90, 0, 0) */
    int wait_operator;       /* [planner] wait_operator: a trial starts only on OPERATOR START */
    int no_revisit;          /* [upper] no_revisit: never choose a cell already visited in this
                                trial (a deviation from the paper, docs/learning.md) */
    int moves;               /* HRL_MOVES_*: [upper] moves = free (the paper) | no_backward (never a
                                sub-goal with a larger theta_m than the current cell's, i.e. back
                                toward lying) | forward (theta_m must fall by a step, except on
                                the lowest theta_m row); deviations, docs/notebook/standup.md */
    double beta_max;         /* [upper] beta_max: beta = min(beta_scale M(T), beta_max); 0 = no cap
                                (the paper); a deviation, docs/notebook/standup.md */
    int n_oracle;            /* [planner] oracle: a diagnostic, not a learner. The first n_oracle */
    int oracle[16];          /* choices of every trial are forced to these cells (when they are
                                neighbours); Q(lambda) still learns from what happens */
} hrl_planner_params_t;

enum { HRL_PN_IDLE = 0, HRL_PN_RUNNING, HRL_PN_DONE };

typedef struct {
    hrl_planner_params_t pp;
    hrl_trial_params_t tp;
    hrl_robot_t robot;
    hrl_ql_t *ql;            /* NULL for the plain baseline */
    int ndim;

    int phase;
    int32_t trial;           /* trials started so far (the current one's number) */
    int32_t successes;
    int32_t trial_of_10th;   /* counted trials up to the successes_to_stop-th success, 0 before */
    int32_t aborted;         /* trials stopped by the operator: numbered, not counted */
    double sim_time;         /* s, simulated time of all ended trials */
    double sum_subgoals_success; /* sub-goals over successful trials, for the mean */

    /* the current trial */
    int cell, action, next;  /* X(T), the action taken there, the sub-goal U(T) it chose */
    int reached;             /* sub-goals reached so far */
    int final_reached;
    int n_cells;
    int32_t cells[HRL_PN_MAX_CELLS];
    int8_t last_result;
    int64_t ev_utime, ev_tick; /* of the event being answered: stamped on the SUBGOAL */
    char *snap;                /* the checkpoint taken at the last trial's end (see out.snapshot) */
    size_t snap_len;
    unsigned char visited[256]; /* cells visited in this trial (no_revisit) */
    int estop;                  /* OPERATOR ESTOP seen, until CLEAR: no trial starts meanwhile */
    /* which OPERATOR commands act (common/op_gate.h: repeats dropped, a CLEAR older than the
     * newest ESTOP refused); not learned state: not in the checkpoint */
    hrl_op_gate_t op_gate;
    int64_t operator_repeats;   /* repeated OPERATOR commands dropped */
} hrl_planner_t;

typedef struct {
    int has_end, has_start, has_subgoal, has_done;
    hrl_trial_t end, start, done; /* cells of `end` point into the planner: copy before the next call */
    hrl_subgoal_t subgoal;
    /* with has_end: the planner's checkpoint as it was at that trial's end, before the next trial
     * began (its first choice draws from the RNG): what a resume must start from */
    const char *snapshot;
    size_t snapshot_len;
    const char *refused; /* an operator command that was not obeyed: why (for the operator) */
} hrl_planner_out_t;

int hrl_planner_init(hrl_planner_t *pl, hrl_cfg_t *cfg, uint64_t seed);
void hrl_planner_free(hrl_planner_t *pl);

/* Start of the run: the first trial, unless trials wait for the operator. */
void hrl_planner_begin(hrl_planner_t *pl, hrl_planner_out_t *out);
void hrl_planner_on_event(hrl_planner_t *pl, const hrl_lower_event_t *ev, hrl_planner_out_t *out);
/* An OPERATOR command. One with a non-empty origin acts once: a repeat of it, or an older one of
 * the same origin (seq and utime both not newer than the last acted upon from it: a resend, a
 * duplicate datagram, a replayed log), is dropped and counted in operator_repeats, with no answer
 * and no refusal. A later hrl-ctl with the same origin (a reused pid) counts seq from 1 again but
 * with a later utime, so it is obeyed. The last 8 origins are remembered. Commands without an
 * origin carry no identity: each acts. A CLEAR older than the newest ESTOP is refused (out->refused
 * says so). The rules are common/op_gate.h's, which hrl-servo, hrl-sim and hrl-can follow too. */
void hrl_planner_on_operator(hrl_planner_t *pl, const hrl_operator_t *op, hrl_planner_out_t *out);

/* A new run on top of a loaded learned state (the paper's Section 4: hardware learning from a
 * simulated run): the run's counters (trials, successes, simulated time) start again from zero;
 * Q, traces and M(T) stay as learned. */
void hrl_planner_new_run(hrl_planner_t *pl);

int hrl_planner_save(const hrl_planner_t *pl, FILE *f);
/* The trial number a checkpoint file was saved at (its first block), or -1. */
int hrl_planner_ckpt_trial(FILE *f);
int hrl_planner_load(hrl_planner_t *pl, FILE *f, char *err, size_t errlen);



/* summary.ini of a run: seed, trials, successes, trials_to_10th_success (empty if never),
 * simulated_s, subgoals_per_success, wall_s. */
int hrl_planner_write_summary(const hrl_planner_t *pl, FILE *f, unsigned long long seed,
                              double wall_s);
/* trials.csv: the header, and one line per ended trial (exact values: %.17g), the same from
 * hrl-planner and hrl-train, so the two can be compared line for line. */
void hrl_planner_trials_header(FILE *f);
void hrl_planner_trials_line(const hrl_trial_t *end, FILE *f);
/* One progress line: trial, successes, last result, rate, ETA (rate in trials per wall second). */
void hrl_planner_progress(const hrl_planner_t *pl, double wall_s, char *buf, size_t n);
#endif
