/* Upper level (Section 2.2): the coarse posture grid X = (theta_m, theta1, theta2) (or (theta_m,
 * theta1) for the one-joint robot), neighbour actions U = X + dX, and the Q(lambda) learner with
 * the two-step update (1)-(6), Boltzmann choice (7) with beta = beta_scale M(T), rewards (8)-(10).
 * Pure: its own RNG, no I/O except save/load. Postures in rad. */
#ifndef HRL_LEARN_QLAMBDA_H
#define HRL_LEARN_QLAMBDA_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "common/config.h"
#include "learn/rewards.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HRL_QL_MAX_DIMS 3
#define HRL_QL_MAX_ACTIONS 27 /* 3^dims action codes; code (1,1,1) = "stay" is never valid */
#define HRL_QL_MAX_STEPS 256  /* M(T) is tracked for T up to this; longer trials count as this */

typedef struct {
    int dims;                     /* 3 (two-joint) or 2 (one-joint: theta_m, theta1) */
    double lo[HRL_QL_MAX_DIMS];   /* rad: grid ranges and steps dX */
    double hi[HRL_QL_MAX_DIMS];
    double step[HRL_QL_MAX_DIMS];
    double gamma, lambda, alpha_q;
    double beta_scale;            /* beta = beta_scale * M(T) */
    double q_init;                /* ours: Q of every valid pair before learning (paper: 0); only
                                     hrl_ql_new uses it, a loaded table keeps its values */
    int use_rsub;                 /* 0 drops Rsub (Section 3.4) */
    double start[HRL_QL_MAX_DIMS]; /* rad: the lying posture (90, 0, 0) deg */
    double goal[HRL_QL_MAX_DIMS];  /* rad: upright (0, 0, 0) */
} hrl_ql_params_t;

/* Section 3.1's values (two-joint grid). */
void hrl_ql_params_default(hrl_ql_params_t *p);
/* Section [upper]: dims gamma lambda alpha_q beta_scale rsub, theta_m_min/max/step,
 * theta1_min/max/step, theta2_min/max/step (deg; theta2 ignored with dims = 2). 0 or -1. */
int hrl_ql_params_from_config(hrl_ql_params_t *p, hrl_cfg_t *cfg);

typedef struct hrl_ql hrl_ql_t;

/* NULL on bad params (a range not a whole number of steps, dims not 2 or 3, ...). */
hrl_ql_t *hrl_ql_new(const hrl_ql_params_t *p, uint64_t seed);
void hrl_ql_free(hrl_ql_t *q);
const hrl_ql_params_t *hrl_ql_params(const hrl_ql_t *q);

/* Grid. Cells are 0..cells-1; coordinate i of a cell counts steps from lo. */
int hrl_ql_cells(const hrl_ql_t *q);
int hrl_ql_dims(const hrl_ql_t *q);
void hrl_ql_posture(const hrl_ql_t *q, int cell, double *X);   /* the grid point, rad */
int hrl_ql_cell_of(const hrl_ql_t *q, const double *X);        /* nearest grid point (clamped) */
int hrl_ql_start_cell(const hrl_ql_t *q);
int hrl_ql_goal_cell(const hrl_ql_t *q);
/* The cell that action code `a` leads to from `cell`, or -1 when it leaves the grid or is "stay". */
int hrl_ql_apply(const hrl_ql_t *q, int cell, int action);
/* A(X): the valid actions at `cell` and where they lead; returns how many (<= 3^dims - 1). */
int hrl_ql_actions(const hrl_ql_t *q, int cell, int *actions, int *next_cells);
/* Offsets (-1, 0, +1) of action code a, per coordinate. */
void hrl_ql_action_offsets(const hrl_ql_t *q, int action, int *off);

/* Learning. */
void hrl_ql_begin_trial(hrl_ql_t *q);                     /* all traces to zero */
/* Boltzmann choice (7) at `cell`, T upper-level steps into the trial (0 for the first choice):
 * beta = beta_scale M(T). Writes the action, returns the next sub-goal cell (-1 if none valid). */
int hrl_ql_choose(hrl_ql_t *q, int cell, int T, int *action);
/* The same choice among the moves whose target cell is not marked in forbid[cells] (NULL: none);
 * when all are forbidden, among all. */
int hrl_ql_choose_masked(hrl_ql_t *q, int cell, int T, const unsigned char *forbid, int *action);
/* The same at a given inverse temperature beta instead of beta_scale M(T). */
int hrl_ql_choose_beta(hrl_ql_t *q, int cell, double beta, const unsigned char *forbid, int *action);
/* P(a | cell) for each valid action, in hrl_ql_actions order, at inverse temperature beta. */
int hrl_ql_probs(const hrl_ql_t *q, int cell, double beta, int *actions, double *p);
double hrl_ql_beta(const hrl_ql_t *q, int T);
/* (1)-(6) for the transition cell --action--> next_cell with reward R; next_cell = -1: terminal,
 * V(X') = 0. As in Peng and Williams' Q(lambda), which the paper cites, both errors delta (1) and
 * delta' (4) are formed from Q before this update; then (2), (3), (5), (6) in order. */
void hrl_ql_update(hrl_ql_t *q, int cell, int action, double R, int next_cell);
void hrl_ql_end_trial(hrl_ql_t *q, int steps);            /* counts the trial in M(T) */
long hrl_ql_M(const hrl_ql_t *q, int T);                  /* trials so far lasting >= T steps */
long hrl_ql_trials(const hrl_ql_t *q);

double hrl_ql_Q(const hrl_ql_t *q, int cell, int action);
void hrl_ql_set_Q(hrl_ql_t *q, int cell, int action, double v); /* tests, warm starts */
double hrl_ql_trace(const hrl_ql_t *q, int cell, int action);
double hrl_ql_V(const hrl_ql_t *q, int cell);             /* max over valid actions */
int hrl_ql_greedy(const hrl_ql_t *q, int cell);           /* an argmax action, lowest code on ties */

/* (8)-(10) with this learner's Rsub switch; events are HRL_EV_* bits (rewards.h). */
double hrl_ql_reward(const hrl_ql_t *q, int events, double head_height_at_subgoal, double L);

/* The whole state: params, Q, traces, M(T) counts, RNG. */
int hrl_ql_save(const hrl_ql_t *q, FILE *f);
hrl_ql_t *hrl_ql_load(FILE *f, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
