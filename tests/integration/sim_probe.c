/* Test peer of hrl-sim for tests/integration/sim_smoke.sh: waits for the tick-0 state of
 * `hrl-sim --start`, answers each ROBOT_STATE with a JOINT_COMMAND of its tick (lockstep), slips in a
 * NaN command that must be rejected, restarts with a TRIAL, and ends the run with PHASE_DONE.
 * Exit 0 when every check held, 1 with the reason otherwise. */
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/proc.h"
#include "hrl_joint_command_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_trial_t.h"

static hrl_robot_state_t last;
static int n_states;
static hrl_sim_status_t status;
static int n_status;

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hrl_robot_state_t *m, void *u)
{
    (void)rb, (void)ch, (void)u;
    last = *m;
    n_states++;
}
static void on_status(const lcm_recv_buf_t *rb, const char *ch, const hrl_sim_status_t *m, void *u)
{
    (void)rb, (void)ch, (void)u;
    status = *m;
    n_status++;
}

/* Handles messages until `*count` grows past `from`, at most `ms` of wall time. */
static int wait_for(lcm_t *l, int *count, int from, int ms)
{
    int64_t end = hrl_now_us() + (int64_t)ms * 1000;
    while (*count <= from) {
        int64_t left = (end - hrl_now_us()) / 1000;
        if (left <= 0) return -1;
        struct pollfd p = {.fd = lcm_get_fileno(l), .events = POLLIN};
        if (poll(&p, 1, (int)left) > 0) lcm_handle(l);
    }
    return 0;
}

#define FAIL(...) do { fprintf(stderr, "sim_probe: " __VA_ARGS__); fputc('\n', stderr); return 1; } while (0)

int main(void)
{
    lcm_t *l = lcm_create(NULL);
    if (!l) FAIL("cannot open LCM");
    hrl_robot_state_t_subscribe(l, "ROBOT_STATE", on_state, NULL);
    hrl_sim_status_t_subscribe(l, "SIM_STATUS", on_status, NULL);
    printf("ready\n");
    fflush(stdout);

    if (wait_for(l, &n_states, 0, 10000) < 0) FAIL("no tick-0 state from hrl-sim --start");
    if (last.tick != 0 || last.trial != 0) FAIL("first state is tick %ld trial %d", (long)last.tick, last.trial);
    if (fabs(last.theta[0] - M_PI / 2) > 1e-9 || last.contacts != 15) FAIL("--start is not lying");

    hrl_joint_command_t c;
    memset(&c, 0, sizeof c);
    for (int k = 0; k < 200; k++) {
        c.tick = last.tick;
        c.trial = last.trial;
        c.tau[0] = -10.0; /* fold the hip */
        c.tau[1] = 0.0;
        if (k == 100) { /* a NaN for this tick: rejected, no state comes back; then the real one */
            c.tau[1] = NAN;
            hrl_joint_command_t_publish(l, "JOINT_COMMAND", &c);
            c.tau[1] = 0.0;
        }
        int before = n_states;
        hrl_joint_command_t_publish(l, "JOINT_COMMAND", &c);
        if (wait_for(l, &n_states, before, 5000) < 0) FAIL("no state for the command of tick %d", k);
        if (last.tick != k + 1) FAIL("state tick %ld after command %d", (long)last.tick, k);
    }
    if (!(last.theta[1] < -5 * M_PI / 180)) FAIL("hip did not fold: theta1 = %g", last.theta[1]);
    if (last.utime != 200 * 1000) FAIL("utime %ld, expected 200000", (long)last.utime);

    int st = n_status;
    if (wait_for(l, &n_status, st, 3000) < 0) FAIL("no SIM_STATUS");
    if (status.rejected != 1) FAIL("SIM_STATUS rejected = %ld, expected 1", (long)status.rejected);
    if (status.steps != 200) FAIL("SIM_STATUS steps = %ld, expected 200", (long)status.steps);

    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = 1;
    t.phase = HRL_TRIAL_T_PHASE_START;
    t.start_theta[0] = 0.3;
    int before = n_states;
    hrl_trial_t_publish(l, "TRIAL", &t);
    if (wait_for(l, &n_states, before, 5000) < 0) FAIL("no state after TRIAL start");
    if (last.tick != 0 || last.trial != 1 || fabs(last.theta[0] - 0.3) > 1e-9) FAIL("TRIAL start not obeyed");

    t.phase = HRL_TRIAL_T_PHASE_DONE;
    hrl_trial_t_publish(l, "TRIAL", &t);
    lcm_destroy(l);
    printf("sim_probe: ok (%d states)\n", n_states);
    return 0;
}
