#define _GNU_SOURCE
/* ctl_peer: stand-ins for the receivers of hrl-ctl's commands, for tests/integration/tools_ctl.sh.
 * Latches ESTOP / CLEAR like hrl-servo and hrl-can and reports it at 10 Hz on SERVO_STATUS and
 * CAN_STATUS (and a plain SIM_STATUS), after ignoring the first --drop OPERATOR datagrams (a lossy
 * network). At exit it prints what it heard: "operator datagrams N seqs K latched L". Or floods TRIAL
 * with messages whose n_cells claims 2^27 cells that are not there (--flood-trial). */
#include <getopt.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/lcm_safe.h"
#include "common/proc.h"
#include "hrl_can_status_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_trial_t.h"

typedef struct {
    int drop, servo, can, can_stuck, sim, clocked;
    long datagrams, seqs;
    int32_t last_seq;
    int latched;
} peer_t;

static void on_op(const lcm_recv_buf_t *rb, const char *ch, const hrl_operator_t *m, void *u)
{
    (void)rb, (void)ch;
    peer_t *p = u;
    p->datagrams++;
    if (p->datagrams <= p->drop) return;
    if (p->seqs == 0 || m->seq != p->last_seq) p->seqs++;
    p->last_seq = m->seq;
    if (m->command == HRL_OPERATOR_T_CMD_ESTOP) p->latched = 1;
    if (m->command == HRL_OPERATOR_T_CMD_CLEAR) p->latched = 0;
}

int main(int argc, char **argv)
{
    static const struct option o[] = {{"drop", required_argument, NULL, 'd'},
                                      {"servo", no_argument, NULL, 's'},
                                      {"clocked", no_argument, NULL, 'k'},
                                      {"can", no_argument, NULL, 'c'},
                                      {"can-stuck", no_argument, NULL, 'x'},
                                      {"sim", no_argument, NULL, 'm'},
                                      {"latched", no_argument, NULL, 'l'},
                                      {"flood-trial", no_argument, NULL, 'f'},
                                      {"for", required_argument, NULL, 't'},
                                      {NULL, 0, NULL, 0}};
    peer_t p = {0};
    int flood = 0;
    double for_s = 5;
    int c;
    while ((c = getopt_long(argc, argv, "", o, NULL)) != -1) {
        switch (c) {
        case 'd': p.drop = atoi(optarg); break;
        case 's': p.servo = 1; break;
        case 'k': p.clocked = 1; break;
        case 'c': p.can = 1; break;
        case 'x': p.can = p.can_stuck = 1; break;
        case 'm': p.sim = 1; break;
        case 'l': p.latched = 1; break;
        case 'f': flood = 1; break;
        case 't': for_s = atof(optarg); break;
        default: fprintf(stderr, "ctl_peer: see the comment at the top of ctl_peer.c\n"); return 1;
        }
    }
    lcm_t *lcm = lcm_create(getenv("LCM_DEFAULT_URL"));
    if (!lcm) return 1;
    hrl_subscribe_operator(lcm, "OPERATOR", on_op, &p);
    hrl_proc_signals();
    int fd = lcm_get_fileno(lcm);
    int64_t t0 = hrl_now_us(), next = t0;
    uint8_t junk[256];
    while (hrl_running && hrl_now_us() - t0 < (int64_t)(for_s * 1e6)) {
        struct pollfd pf = {fd, POLLIN, 0};
        if (poll(&pf, 1, flood ? 0 : 10) > 0) lcm_handle(lcm);
        if (flood) {
            /* a real TRIAL's fixed part, then n_cells = 2^27 and no cells */
            hrl_trial_t t;
            memset(&t, 0, sizeof t);
            t.trial = 7;
            t.phase = HRL_TRIAL_T_PHASE_END;
            int n = hrl_trial_t_encode(junk, 0, sizeof junk, &t);
            junk[n - 4] = 0x08, junk[n - 3] = junk[n - 2] = junk[n - 1] = 0;
            lcm_publish(lcm, "TRIAL", junk, n);
            struct timespec ts = {0, 200000};
            nanosleep(&ts, NULL);
            continue;
        }
        if (hrl_now_us() < next) continue;
        next += 100000;
        if (p.servo) {
            hrl_servo_status_t s;
            memset(&s, 0, sizeof s);
            s.utime = hrl_wall_us();
            s.mode = p.clocked ? HRL_SERVO_STATUS_T_MODE_CLOCKED : HRL_SERVO_STATUS_T_MODE_LOCKSTEP;
            s.safety = p.latched ? HRL_SERVO_STATUS_T_SAFE_ESTOP : HRL_SERVO_STATUS_T_SAFE_OK;
            hrl_servo_status_t_publish(lcm, "SERVO_STATUS", &s);
        }
        if (p.can) {
            hrl_can_status_t s;
            memset(&s, 0, sizeof s);
            s.utime = hrl_wall_us();
            s.state = p.can_stuck ? HRL_CAN_STATUS_T_STATE_FAULT
                      : p.latched ? HRL_CAN_STATUS_T_STATE_ESTOP
                                  : HRL_CAN_STATUS_T_STATE_RUNNING;
            hrl_can_status_t_publish(lcm, "CAN_STATUS", &s);
        }
        if (p.sim) {
            hrl_sim_status_t s;
            memset(&s, 0, sizeof s);
            s.utime = hrl_wall_us();
            hrl_sim_status_t_publish(lcm, "SIM_STATUS", &s);
        }
    }
    printf("operator datagrams %ld seqs %ld latched %d\n", p.datagrams, p.seqs, p.latched);
    lcm_destroy(lcm);
    return 0;
}
