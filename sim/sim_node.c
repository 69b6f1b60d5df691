/* The simulator's message logic (sim_node.h): validation, lockstep tick bookkeeping, e-stop. No I/O. */
#include "sim/sim_node.h"

#include <limits.h>
#include <math.h>
#include <string.h>

int hrl_sim_node_init(hrl_sim_node_t *n, const hrl_sim_params_t *p)
{
    memset(n, 0, sizeof *n);
    n->p = *p;
    n->sim = hrl_sim_new(p);
    return n->sim ? 0 : -1;
}

int64_t hrl_sim_node_session_from_config(hrl_cfg_t *cfg)
{
    return hrl_cfg_int(cfg, "sim", "session", 0, 0, LONG_MAX);
}

void hrl_sim_node_free(hrl_sim_node_t *n)
{
    hrl_sim_free(n->sim);
    n->sim = NULL;
}

static void fill(hrl_sim_node_t *n, hrl_robot_state_t *out)
{
    memset(out, 0, sizeof *out);
    hrl_sim_read(n->sim, out);
    out->utime = n->sim_us;
    out->tick = n->tick;
    out->trial = n->trial;
    out->fault = (hrl_sim_faulted(n->sim) || n->estop) ? 1 : 0;
}

static void reset(hrl_sim_node_t *n, const double th[3], const double thd[3], int32_t trial,
                  hrl_robot_state_t *out)
{
    hrl_sim_set_noise_stream(n->sim, (uint64_t)(uint32_t)trial);
    hrl_sim_reset(n->sim, th, thd);
    n->active = true;
    n->tick = 0;
    n->trial = trial;
    n->resets++;
    fill(n, out);
}

void hrl_sim_node_start(hrl_sim_node_t *n, const double theta[3], int32_t trial, hrl_robot_state_t *out)
{
    const double zero[3] = {0, 0, 0};
    reset(n, theta, zero, trial, out);
}

int hrl_sim_node_on_trial(hrl_sim_node_t *n, const hrl_trial_t *t, hrl_robot_state_t *out)
{
    if (t->phase != HRL_TRIAL_T_PHASE_START) return 0;
    /* Once a trial runs, only the planner's next one starts: it numbers its trials 1, 2, 3, ...
     * (an aborted trial keeps its number). A resent START of the running trial, an older one's,
     * and any other number (a forged START, another stack's) change nothing; the latter counted.
     * Before the first trial any number is taken (a resumed run starts at its checkpoint's). */
    if (n->active && t->trial != n->trial + 1) {
        if (t->trial > n->trial + 1 || t->trial < 0) {
            n->rejected++;
            n->last_reject = HRL_SIM_REJECT_TRIAL;
        }
        return 0;
    }
    for (int i = 0; i < 3; i++)
        if (!isfinite(t->start_theta[i]) || !isfinite(t->start_theta_dot[i])) {
            n->rejected++;
            n->last_reject = HRL_SIM_REJECT_START;
            return -1;
        }
    reset(n, t->start_theta, t->start_theta_dot, t->trial, out);
    return 1;
}

static int reject(hrl_sim_node_t *n, int why)
{
    n->rejected++;
    n->last_reject = why;
    return -1;
}

int hrl_sim_node_on_command(hrl_sim_node_t *n, const hrl_joint_command_t *c, hrl_robot_state_t *out)
{
    /* first, so that every foreign command is counted as such, whatever its tick says */
    if (c->session != n->session) {
        n->rejected_session++;
        return reject(n, HRL_SIM_REJECT_SESSION);
    }
    if (!n->active) return reject(n, HRL_SIM_REJECT_INACTIVE);
    if (c->trial != n->trial) return reject(n, HRL_SIM_REJECT_TRIAL);
    if (c->tick != n->tick) return reject(n, HRL_SIM_REJECT_TICK);
    double tau[2] = {0, 0};
    switch (c->mode) {
    case HRL_JOINT_COMMAND_T_MODE_TORQUE:
        for (int j = 0; j < 2; j++) {
            if (!isfinite(c->tau[j]) || fabs(c->tau[j]) > n->p.tau_limit)
                return reject(n, HRL_SIM_REJECT_VALUE);
            tau[j] = c->tau[j];
        }
        break;
    case HRL_JOINT_COMMAND_T_MODE_ZERO:
        break;
    case HRL_JOINT_COMMAND_T_MODE_DAMP: {
        hrl_robot_state_t now;
        hrl_sim_read(n->sim, &now);
        for (int j = 0; j < 2; j++) {
            if (!isfinite(c->kd[j]) || c->kd[j] < 0 || c->kd[j] > n->p.kd_limit)
                return reject(n, HRL_SIM_REJECT_VALUE);
            /* the motor damps on the measured rate, and never beyond its torque limit */
            tau[j] = fmax(-n->p.tau_limit, fmin(n->p.tau_limit, -c->kd[j] * now.theta_dot[1 + j]));
        }
        break;
    }
    default:
        return reject(n, HRL_SIM_REJECT_VALUE);
    }
    if (n->estop) tau[0] = tau[1] = 0.0;
    if (hrl_sim_step(n->sim, tau) == -2) {
        /* the state is not finite any more: nothing to step; the state shows the fault */
        fill(n, out);
        return reject(n, HRL_SIM_REJECT_FAULT);
    }
    n->steps++;
    n->tick++;
    n->sim_us += (int64_t)llround(n->p.dt * 1e6);
    fill(n, out);
    return 1;
}

int hrl_sim_node_on_operator(hrl_sim_node_t *n, const hrl_operator_t *o)
{
    if (hrl_op_gate_check(&n->op_gate, o) != HRL_OP_ACT) return 0;
    if (o->command == HRL_OPERATOR_T_CMD_ESTOP) n->estop = true;
    if (o->command == HRL_OPERATOR_T_CMD_CLEAR) n->estop = false;
    return o->command == HRL_OPERATOR_T_CMD_QUIT ? 1 : 0;
}

void hrl_sim_node_status(const hrl_sim_node_t *n, double real_time_factor, hrl_sim_status_t *st)
{
    memset(st, 0, sizeof *st);
    st->utime = n->sim_us;
    st->tick = n->tick;
    st->trial = n->trial;
    st->steps = n->steps;
    st->resets = n->resets;
    st->rejected = n->rejected;
    st->energy = hrl_sim_energy(n->sim);
    st->real_time_factor = real_time_factor;
}
