/* forge_once: one forged datagram of each kind into a running lockstep stack (issue 17), for
 * tests/integration/stack_forged.sh. It listens to ROBOT_STATE; from trial FIRST on, in each trial
 * it waits for a state at tick >= 300 and sends the next kind once, made from that real state:
 *   ahead     the same state with tick + 100 (the servo used to adopt it and refuse the real ones)
 *   next      a state of trial + 1, tick 500 (no START of it was heard)
 *   start     TRIAL START with trial = INT32_MAX (the sim used to reset to it)
 *   huge      the state with tick + 100 and theta_dot = 1e200 (poisoned the learner's INGnets)
 *   hugesub   a SUBGOAL of this trial and its current step with posture 1e200
 * then exits 0 once all kinds are sent (exit 1 if the stack ended first). Counts to stdout.
 * --end instead sends one TRIAL END of the running trial (a residue: the stack stops, and only the
 * planner's silence warning says so). */
#include <getopt.h>
#include <lcm/lcm.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/proc.h"
#include "hrl_robot_state_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"

static const char *const KINDS[] = {"ahead", "next", "start", "huge", "hugesub"};
enum { NKINDS = 5 };

typedef struct {
    lcm_t *lcm;
    int32_t first;
    int32_t last_trial; /* one kind per trial */
    int sent;
    int end_only;
} app_t;

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hrl_robot_state_t *m, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    if (a->sent >= NKINDS || m->trial < a->first || m->trial == a->last_trial || m->tick < 300) return;
    a->last_trial = m->trial;
    hrl_robot_state_t f = *m;
    hrl_trial_t t;
    hrl_subgoal_t sg;
    if (a->end_only) {
        memset(&t, 0, sizeof t);
        t.trial = m->trial;
        t.phase = HRL_TRIAL_T_PHASE_END;
        t.result = HRL_TRIAL_T_RESULT_ABORT;
        hrl_trial_t_publish(a->lcm, "TRIAL", &t);
        printf("forge_once: end sent in trial %d at tick %lld\n", (int)m->trial, (long long)m->tick);
        fflush(stdout);
        a->sent = NKINDS;
        return;
    }
    switch (a->sent) {
    case 0: f.tick += 100; hrl_robot_state_t_publish(a->lcm, "ROBOT_STATE", &f); break;
    case 1: f.trial += 1; f.tick = 500; hrl_robot_state_t_publish(a->lcm, "ROBOT_STATE", &f); break;
    case 2:
        memset(&t, 0, sizeof t);
        t.trial = INT32_MAX;
        t.phase = HRL_TRIAL_T_PHASE_START;
        t.start_theta[0] = 1.0;
        hrl_trial_t_publish(a->lcm, "TRIAL", &t);
        break;
    case 3: f.tick += 100; f.theta_dot[1] = 1e200; hrl_robot_state_t_publish(a->lcm, "ROBOT_STATE", &f); break;
    case 4:
        memset(&sg, 0, sizeof sg);
        sg.trial = m->trial;
        sg.cell = 3;
        sg.posture[0] = sg.posture[1] = sg.posture[2] = 1e200;
        for (int step = 0; step < 8; step++) { /* whichever step the learner waits for */
            sg.step = step;
            hrl_subgoal_t_publish(a->lcm, "SUBGOAL", &sg);
        }
        break;
    }
    printf("forge_once: %s sent in trial %d at tick %lld\n", KINDS[a->sent], (int)m->trial, (long long)m->tick);
    fflush(stdout);
    a->sent++;
}

int main(int argc, char **argv)
{
    const char *url = NULL;
    app_t a = {.first = 3};
    int o;
    static const struct option opts[] = {{"lcm", required_argument, NULL, 'L'},
                                         {"first", required_argument, NULL, 'f'},
                                         {"end", no_argument, NULL, 'e'},
                                         {NULL, 0, NULL, 0}};
    while ((o = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        if (o == 'L') url = optarg;
        else if (o == 'f') a.first = atoi(optarg);
        else if (o == 'e') a.end_only = 1;
        else {
            fprintf(stderr, "usage: forge_once [--lcm URL] [--first TRIAL] [--end]\n");
            return 2;
        }
    }
    a.lcm = lcm_create(hrl_lcm_url(url, NULL));
    if (!a.lcm) return 2;
    hrl_robot_state_t_subscribe(a.lcm, "ROBOT_STATE", on_state, &a);
    hrl_proc_signals();
    int fd = lcm_get_fileno(a.lcm);
    while (hrl_running && a.sent < NKINDS) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) > 0) lcm_handle_timeout(a.lcm, 0);
    }
    printf("forge_once: %d of %d kinds sent\n", a.sent, NKINDS);
    lcm_destroy(a.lcm);
    return a.sent == NKINDS ? 0 : 1;
}
