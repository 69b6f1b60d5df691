/* The simulator's message logic, shared by the hrl-sim process and the one-process trainer hrl-train
 * so that both behave identically: a TRIAL start resets, each valid JOINT_COMMAND of its session for
 * the current tick steps 1 ms, bad commands are counted and never applied, OPERATOR e-stop (from
 * anyone: it carries no session) zeroes the torque. */
#ifndef HRL_SIM_SIM_NODE_H
#define HRL_SIM_SIM_NODE_H

#include "common/config.h"
#include "common/op_gate.h"
#include "hrl_joint_command_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_trial_t.h"
#include "sim/sim.h"

typedef struct {
    hrl_sim_t *sim;
    hrl_sim_params_t p;
    bool active;       /* a trial (or --start) has reset the sim; commands are accepted */
    bool estop;        /* latched by CMD_ESTOP until CMD_CLEAR: every step applies zero torque */
    hrl_op_gate_t op_gate; /* which OPERATOR commands act (common/op_gate.h) */
    int64_t tick;      /* tick of the last state published */
    int32_t trial;
    int64_t sim_us;    /* simulated time since the node began, us (the utime of every message) */
    int64_t session;   /* the only JOINT_COMMAND session obeyed ([sim] session; 0: none configured) */
    int64_t steps, resets, rejected;
    int64_t rejected_session; /* of `rejected`: commands of another session (replay, second stack) */
    int32_t last_reject; /* HRL_SIM_REJECT_* of the last rejected command */
} hrl_sim_node_t;

enum {
    HRL_SIM_REJECT_NONE = 0,
    HRL_SIM_REJECT_INACTIVE = 1, /* no trial started yet */
    HRL_SIM_REJECT_TRIAL = 2,    /* command for another trial */
    HRL_SIM_REJECT_TICK = 3,     /* command for another tick (stale or early) */
    HRL_SIM_REJECT_VALUE = 4,    /* NaN/Inf, |tau| > tau_limit, kd out of [0, kd_limit], bad mode */
    HRL_SIM_REJECT_FAULT = 5,    /* the simulation blew up; waits for a reset */
    HRL_SIM_REJECT_START = 6,    /* a TRIAL start with a non-finite state */
    HRL_SIM_REJECT_SESSION = 7   /* a command of another session: checked first, whatever it holds */
};

/* 0, or -1 if the sim cannot be created. The session starts at 0. */
int hrl_sim_node_init(hrl_sim_node_t *n, const hrl_sim_params_t *p);
/* [sim] session (0..LONG_MAX, default 0), for n->session; a bad value is recorded in cfg. */
int64_t hrl_sim_node_session_from_config(hrl_cfg_t *cfg);
void hrl_sim_node_free(hrl_sim_node_t *n);

/* PHASE_START: reset to t->start_theta/start_theta_dot (noise stream = trial number), out = state of
 * tick 0 of trial t->trial, returns 1 (publish it). Other phases return 0 and change nothing
 * (PHASE_DONE ends the run: the caller exits). A start with a non-finite state is rejected: -1. */
int hrl_sim_node_on_trial(hrl_sim_node_t *n, const hrl_trial_t *t, hrl_robot_state_t *out);
/* Resets to `theta` at rest as trial `trial` (hrl-sim --start uses the lying state, trial 0). */
void hrl_sim_node_start(hrl_sim_node_t *n, const double theta[3], int32_t trial, hrl_robot_state_t *out);
/* A command of n->session for the current tick and trial: steps 1 ms, out = state of tick + 1, returns 1.
 * MODE_TORQUE applies c->tau, MODE_ZERO zero, MODE_DAMP -kd * theta_dot (measured rates).
 * A bad command is counted and not applied: returns -1 (last_reject says why). */
int hrl_sim_node_on_command(hrl_sim_node_t *n, const hrl_joint_command_t *c, hrl_robot_state_t *out);
/* CMD_ESTOP latches zero torque, CMD_CLEAR lifts it. Returns 1 on CMD_QUIT (the caller exits). */
int hrl_sim_node_on_operator(hrl_sim_node_t *n, const hrl_operator_t *o);
/* SIM_STATUS now; the caller measures the real-time factor (wall time is not the node's). */
void hrl_sim_node_status(const hrl_sim_node_t *n, double real_time_factor, hrl_sim_status_t *st);

#endif
