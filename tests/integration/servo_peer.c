/* servo_peer: the other end of hrl-servo for its integration tests and benchmark. It plays the plant
 * (and, in lockstep, the learner), checks every JOINT_COMMAND and SERVO_STATUS it gets, and measures
 * the state-to-command latency through LCM. Its exit status is the verdict: 0 only if every check held. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/proc.h"
#include "common/rt.h"
#include "control/servo.h"

static const char *PROG = "servo_peer";
#define RING 4096
#define D (3.14159265358979323846 / 180.0)

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: servo_peer [OPTIONS]\n"
            "Plays the plant (and learner) for hrl-servo and checks what comes back.\n"
            "  -h, --help            this text\n"
            "      --lcm URL         LCM URL (default $LCM_DEFAULT_URL or %s)\n"
            "      --mode MODE       clocked: publish ROBOT_STATE at --rate for --states states;\n"
            "                        lockstep: one state per tick, answer as the learner every 10th\n"
            "                        tick (after checking the servo waits), check each command;\n"
            "                        timeout: one state whose 10th tick is never answered\n"
            "      --rate HZ         clocked state rate (default 1000)\n"
            "      --states N        clocked: states to publish (default 500)\n"
            "      --trials N        lockstep: trials (default 3)\n"
            "      --ticks N         lockstep: ticks per trial, the last one left unanswered (default 41)\n"
            "      --holdoff-ms MS   lockstep: how long to watch for a premature answer (default 3)\n"
            "      --estop           clocked: ESTOP mid-run, expect zero torque and SAFE_ESTOP, CLEAR\n"
            "      --min-status N    fail if fewer SERVO_STATUS reports arrive (default 1)\n"
            "      --kill PID        at the end send SIGTERM to PID (hrl-servo) and expect its\n"
            "                        zero-torque commands and final SERVO_STATUS\n"
            "      --tag NAME        prefix of the summary line\n",
            HRL_LCM_DEFAULT_URL);
}

typedef struct {
    lcm_t *lcm;
    int fd;
    int clocked;
    int64_t pub_us[RING];
    int64_t pub_tick[RING];
    int32_t pub_trial[RING];
    char answered[RING];
    hrl_lat_hist_t lat;
    int64_t cmds, zero_cmds, torque_cmds, bad_cmds, dup_cmds;
    hrl_joint_command_t last;
    /* lockstep: the one command awaited */
    int64_t want_tick;
    int32_t want_trial;
    int got;
    hrl_joint_command_t got_cmd;
    /* status */
    int64_t statuses, last_periods, last_overruns;
    int last_safety;
    int saw_estop_status;
    int errors;
    /* clocked: the peer plays hrl-can, which stamps each state with the (trial, tick) of the last
     * command taken; the servo owns both (docs/stack.md) */
    int32_t ck_trial;
    int64_t ck_tick;
    int have_ck;
    int state_waiting;     /* a state published, no command with a newer tick since */
    int64_t state_us;
} peer_t;

static peer_t P;

static void fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void fail(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: FAIL: ", PROG);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    P.errors++;
}

static void on_cmd(const lcm_recv_buf_t *rb, const char *ch, const hrl_joint_command_t *m, void *u)
{
    (void)rb, (void)ch, (void)u;
    int64_t now = hrl_now_us();
    P.cmds++;
    P.last = *m;
    if (m->mode == HRL_JOINT_COMMAND_T_MODE_ZERO) {
        P.zero_cmds++;
        if (m->tau[0] != 0.0 || m->tau[1] != 0.0) {
            fail("MODE_ZERO command with torque %g %g", m->tau[0], m->tau[1]);
            P.bad_cmds++;
        }
    } else if (m->mode == HRL_JOINT_COMMAND_T_MODE_TORQUE) {
        P.torque_cmds++;
    } else if (m->mode == HRL_JOINT_COMMAND_T_MODE_DAMP && P.clocked) {
        /* clocked, between trials: damping ([servo] between_trials) */
        if (!(m->kd[0] >= 0 && m->kd[0] <= 50 && m->kd[1] >= 0 && m->kd[1] <= 50)) {
            fail("MODE_DAMP command with kd %g %g", m->kd[0], m->kd[1]);
            P.bad_cmds++;
        }
    } else {
        fail("unexpected command mode %d", m->mode);
        P.bad_cmds++;
    }
    for (int j = 0; j < 2; j++)
        if (!isfinite(m->tau[j]) || fabs(m->tau[j]) > 24.0) {
            fail("tick %lld: torque %g outside [-24, 24]", (long long)m->tick, m->tau[j]);
            P.bad_cmds++;
        }
    if (P.clocked) {
        /* the servo's clock: within a trial every period is a new tick (the shutdown zeros repeat
         * the last one) */
        int newer = !P.have_ck || m->trial != P.ck_trial || m->tick > P.ck_tick;
        if (!newer && m->mode == HRL_JOINT_COMMAND_T_MODE_TORQUE)
            fail("trial %d tick %lld commanded again", m->trial, (long long)m->tick);
        if (newer && P.state_waiting) {
            P.state_waiting = 0;
            hrl_lat_add(&P.lat, now - P.state_us);
        }
        P.ck_trial = m->trial;
        P.ck_tick = m->tick;
        P.have_ck = 1;
        return;
    }
    int i = (int)(m->tick % RING);
    if (m->tick >= 0 && P.pub_tick[i] == m->tick && P.pub_trial[i] == m->trial) {
        if (!P.answered[i]) {
            P.answered[i] = 1;
            hrl_lat_add(&P.lat, now - P.pub_us[i]);
        } else if (!P.clocked && m->mode == HRL_JOINT_COMMAND_T_MODE_TORQUE) {
            P.dup_cmds++; /* lockstep answers each tick once (the shutdown zeros repeat it) */
            fail("tick %lld of trial %d answered twice", (long long)m->tick, m->trial);
        }
    }
    if (m->tick == P.want_tick && m->trial == P.want_trial) {
        P.got = 1;
        P.got_cmd = *m;
    }
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const hrl_servo_status_t *m, void *u)
{
    (void)rb, (void)ch, (void)u;
    P.statuses++;
    int want_mode = P.clocked ? HRL_SERVO_STATUS_T_MODE_CLOCKED : HRL_SERVO_STATUS_T_MODE_LOCKSTEP;
    if (m->mode != want_mode) fail("status mode %d, expected %d", m->mode, want_mode);
    if (!(m->latency_p50_us <= m->latency_p99_us && m->latency_p99_us <= m->latency_max_us))
        fail("status latency not ordered: p50 %d p99 %d max %d", m->latency_p50_us, m->latency_p99_us,
             m->latency_max_us);
    if (m->latency_p50_us < 0) fail("negative latency %d", m->latency_p50_us);
    if (m->overruns < 0 || m->overruns > m->periods)
        fail("overruns %lld not within 0..periods %lld", (long long)m->overruns, (long long)m->periods);
    if (m->periods < P.last_periods)
        fail("periods went back: %lld after %lld", (long long)m->periods, (long long)P.last_periods);
    if (m->overruns < P.last_overruns) fail("overruns went back");
    if (m->safety < HRL_SERVO_STATUS_T_SAFE_OK || m->safety > HRL_SERVO_STATUS_T_SAFE_STOPPED)
        fail("unknown safety %d", m->safety);
    P.last_periods = m->periods;
    P.last_overruns = m->overruns;
    P.last_safety = m->safety;
    if (m->safety == HRL_SERVO_STATUS_T_SAFE_ESTOP) P.saw_estop_status = 1;
}

static int64_t mono_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* Receives until the monotonic deadline (ns), or until *flag becomes non-zero. */
static void pump_until(int64_t deadline_ns, const int *flag)
{
    while (hrl_running && !(flag && *flag)) {
        int64_t left = deadline_ns - mono_ns();
        if (left <= 0) return;
        struct pollfd p = {.fd = P.fd, .events = POLLIN};
        struct timespec ts = {.tv_sec = left / 1000000000LL, .tv_nsec = left % 1000000000LL};
        int r = ppoll(&p, 1, &ts, NULL);
        if (r < 0 && errno != EINTR) return;
        if (r > 0) lcm_handle_timeout(P.lcm, 0);
    }
}

static void publish_state(int32_t trial, int64_t tick, double hip_deg, double knee_deg)
{
    hrl_robot_state_t st;
    memset(&st, 0, sizeof st);
    st.utime = tick * 1000;
    st.trial = trial;
    st.tick = tick;
    if (P.clocked) { /* as hrl-can: the numbers of the last command */
        st.trial = P.ck_trial;
        st.tick = P.ck_tick;
        P.state_waiting = 1;
        P.state_us = hrl_now_us();
    }
    st.theta[0] = 90 * D;
    st.theta[1] = hip_deg * D;
    st.theta[2] = knee_deg * D;
    int i = (int)(tick % RING);
    P.pub_tick[i] = tick;
    P.pub_trial[i] = trial;
    P.answered[i] = 0;
    P.pub_us[i] = hrl_now_us();
    hrl_robot_state_t_publish(P.lcm, "ROBOT_STATE", &st);
}

static void publish_output(int32_t trial, int64_t tick, double hat_deg, double u)
{
    hrl_actor_output_t a;
    memset(&a, 0, sizeof a);
    a.trial = trial;
    a.tick = tick;
    a.active = 1;
    a.theta_hat[0] = -hat_deg * D;
    a.theta_hat[1] = 0.5 * hat_deg * D;
    a.u[0] = u;
    a.u[1] = -u;
    a.f[0] = u;
    a.f[1] = -u;
    hrl_actor_output_t_publish(P.lcm, "ACTOR_OUTPUT", &a);
}

static void publish_trial(int32_t trial, int8_t phase)
{
    hrl_trial_t t;
    memset(&t, 0, sizeof t);
    t.trial = trial;
    t.phase = phase;
    t.cells = NULL;
    hrl_trial_t_publish(P.lcm, "TRIAL", &t);
}

static void publish_operator(int8_t command)
{
    hrl_operator_t o;
    memset(&o, 0, sizeof o);
    o.command = command;
    o.origin = (char *)"servo_peer";
    hrl_operator_t_publish(P.lcm, "OPERATOR", &o);
}

static void wait_for(int *flag, double seconds, const char *what)
{
    pump_until(mono_ns() + (int64_t)(seconds * 1e9), flag);
    if (!*flag && hrl_running) fail("no %s within %g s", what, seconds);
}

/* ---- clocked: a 1 kHz state source -------------------------------------------------------------- */
static void run_clocked(double rate, long states, int estop)
{
    hrl_rt_timer_t tm;
    hrl_rt_timer_start(&tm, (int64_t)(1e9 / rate));
    int64_t tick = 0;
    /* wait until the servo is up: its first status */
    int up = 0;
    int64_t deadline = mono_ns() + 5000000000LL;
    while (hrl_running && !up && mono_ns() < deadline) {
        pump_until(mono_ns() + 20000000, NULL);
        up = P.statuses > 0 || P.cmds > 0;
    }
    if (!up) fail("hrl-servo did not come up within 5 s");
    /* a trial, as the planner starts it: the servo drives only within one */
    publish_trial(1, HRL_TRIAL_T_PHASE_START);
    pump_until(mono_ns() + 20000000, NULL);
    if (P.ck_trial != 1) fail("the servo's commands do not carry the trial the planner started");
    hrl_rt_timer_start(&tm, (int64_t)(1e9 / rate));
    for (long n = 0; n < states && hrl_running; n++) {
        int64_t deadline_ns = (int64_t)tm.next.tv_sec * 1000000000LL + tm.next.tv_nsec;
        pump_until(deadline_ns, NULL);
        hrl_rt_timer_wait(&tm);
        publish_state(0, tick++, -20.0, 10.0);
        if (estop && n == states / 2) {
            /* the e-stop must zero the torque and say so, and stay until CLEAR */
            publish_operator(HRL_OPERATOR_T_CMD_ESTOP);
            int64_t zeros = P.zero_cmds;
            int seen = 0;
            int64_t until = mono_ns() + 5000000000LL;
            while (hrl_running && mono_ns() < until && !(seen = P.zero_cmds > zeros && P.saw_estop_status)) {
                pump_until(mono_ns() + (int64_t)(1e9 / rate), NULL);
                publish_state(0, tick++, -20.0, 10.0);
            }
            if (!seen) fail("ESTOP: no zero-torque command with SAFE_ESTOP status within 5 s");
            int64_t torques = P.torque_cmds;
            pump_until(mono_ns() + 20000000, NULL);
            if (P.torque_cmds != torques) fail("torque commanded during ESTOP before CLEAR");
            publish_operator(HRL_OPERATOR_T_CMD_CLEAR);
            until = mono_ns() + 5000000000LL;
            while (hrl_running && mono_ns() < until && P.torque_cmds == torques) {
                pump_until(mono_ns() + (int64_t)(1e9 / rate), NULL);
                publish_state(0, tick++, -20.0, 10.0);
            }
            if (P.torque_cmds == torques) fail("CLEAR did not release the ESTOP within 5 s");
            hrl_rt_timer_start(&tm, (int64_t)(1e9 / rate));
        }
    }
    pump_until(mono_ns() + 200000000, NULL); /* the last commands and a status */
}

/* ---- lockstep: plant and learner in turn -------------------------------------------------------- */
static void run_lockstep(int trials, int ticks, double holdoff_ms)
{
    hrl_servo_params_t p;
    hrl_servo_params_default(&p);
    int64_t checked = 0;
    for (int trial = 1; trial <= trials && hrl_running; trial++) {
        publish_trial(trial, HRL_TRIAL_T_PHASE_START);
        double hat[2] = {0, 0}, u[2] = {0, 0};
        for (int tick = 0; tick < ticks && hrl_running; tick++) {
            double hip = -0.5 * tick, knee = 0.1 * tick;
            P.want_tick = tick;
            P.want_trial = trial;
            P.got = 0;
            publish_state(trial, tick, hip, knee);
            if (tick % p.learner_every == 0) {
                if (tick == ticks - 1) break; /* an ended trial's last tick: the learner never answers */
                pump_until(mono_ns() + (int64_t)(holdoff_ms * 1e6), &P.got);
                if (P.got) fail("trial %d tick %d answered before its ACTOR_OUTPUT", trial, tick);
                if (tick > 0) publish_output(trial, tick - 1, 99, 0.9); /* stale: must be ignored */
                double hat_deg = 5.0 + tick, uu = 0.01 * tick;
                publish_output(trial, tick, hat_deg, uu);
                hat[0] = -hat_deg * D, hat[1] = 0.5 * hat_deg * D, u[0] = uu, u[1] = -uu;
            }
            wait_for(&P.got, 5.0, "JOINT_COMMAND");
            if (!P.got) return;
            const hrl_joint_command_t *c = &P.got_cmd;
            const double q[2] = {hip * D, knee * D}, qd[2] = {0, 0};
            double tau[2];
            hrl_servo_law(&p, hat, u, q, qd, tau);
            if (c->mode != HRL_JOINT_COMMAND_T_MODE_TORQUE || c->tau[0] != tau[0] || c->tau[1] != tau[1])
                fail("trial %d tick %d: command mode %d tau %.17g %.17g, expected %.17g %.17g", trial,
                     tick, c->mode, c->tau[0], c->tau[1], tau[0], tau[1]);
            checked++;
        }
        publish_trial(trial, HRL_TRIAL_T_PHASE_END);
    }
    publish_trial(trials, HRL_TRIAL_T_PHASE_DONE);
    pump_until(mono_ns() + 100000000, NULL);
    printf("%s: lockstep commands_checked %lld\n", PROG, (long long)checked);
}

/* ---- timeout: the learner never answers --------------------------------------------------------- */
static void run_timeout(void)
{
    /* the one state must not be lost to a servo still starting: wait for its first status */
    int64_t deadline = mono_ns() + 5000000000LL;
    while (hrl_running && P.statuses == 0 && mono_ns() < deadline) pump_until(mono_ns() + 20000000, NULL);
    if (P.statuses == 0) fail("hrl-servo did not come up within 5 s");
    publish_trial(1, HRL_TRIAL_T_PHASE_START);
    P.want_tick = 0;
    P.want_trial = 1;
    P.got = 0;
    publish_state(1, 0, 0, 0);
    wait_for(&P.got, 30.0, "zero command after the servo's timeout");
    if (P.got && P.got_cmd.mode != HRL_JOINT_COMMAND_T_MODE_ZERO)
        fail("after the timeout the command was mode %d, not MODE_ZERO", P.got_cmd.mode);
}

int main(int argc, char **argv)
{
    enum { O_LCM = 1000, O_MODE, O_RATE, O_STATES, O_TRIALS, O_TICKS, O_HOLD, O_ESTOP, O_MINST, O_TAG, O_KILL };
    static const struct option lo[] = {
        {"help", no_argument, NULL, 'h'},       {"lcm", required_argument, NULL, O_LCM},
        {"mode", required_argument, NULL, O_MODE}, {"rate", required_argument, NULL, O_RATE},
        {"states", required_argument, NULL, O_STATES}, {"trials", required_argument, NULL, O_TRIALS},
        {"ticks", required_argument, NULL, O_TICKS}, {"holdoff-ms", required_argument, NULL, O_HOLD},
        {"estop", no_argument, NULL, O_ESTOP},  {"min-status", required_argument, NULL, O_MINST},
        {"tag", required_argument, NULL, O_TAG}, {"kill", required_argument, NULL, O_KILL},
        {NULL, 0, NULL, 0}};
    const char *url = NULL, *mode = "clocked", *tag = "servo_peer";
    double rate = 1000, holdoff = 3;
    long states = 500, min_status = 1;
    int trials = 3, ticks = 41, estop = 0, opt;
    long kill_pid = 0;
    while ((opt = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
        switch (opt) {
        case 'h': usage(stdout); return 0;
        case O_LCM: url = optarg; break;
        case O_MODE: mode = optarg; break;
        case O_RATE: rate = atof(optarg); break;
        case O_STATES: states = atol(optarg); break;
        case O_TRIALS: trials = atoi(optarg); break;
        case O_TICKS: ticks = atoi(optarg); break;
        case O_HOLD: holdoff = atof(optarg); break;
        case O_ESTOP: estop = 1; break;
        case O_MINST: min_status = atol(optarg); break;
        case O_TAG: tag = optarg; break;
        case O_KILL: kill_pid = atol(optarg); break;
        default: usage(stderr); return 1;
        }
    }
    if (rate <= 0 || rate > 100000 || states < 1 || trials < 1 || ticks < 2 || holdoff < 0)
        hrl_die(PROG, "bad numeric option (see -h)");
    if (strcmp(mode, "clocked") && strcmp(mode, "lockstep") && strcmp(mode, "timeout"))
        hrl_die(PROG, "--mode %s: expected clocked, lockstep or timeout", mode);
    url = hrl_lcm_url(url, NULL);
    P.lcm = lcm_create(url);
    if (!P.lcm) hrl_die(PROG, "cannot open LCM at '%s'", url);
    P.fd = lcm_get_fileno(P.lcm);
    P.clocked = !strcmp(mode, "clocked");
    P.want_tick = -1;
    for (int i = 0; i < RING; i++) P.pub_tick[i] = -1;
    hrl_lat_reset(&P.lat);
    hrl_joint_command_t_subscribe(P.lcm, "JOINT_COMMAND", on_cmd, NULL);
    hrl_servo_status_t_subscribe(P.lcm, "SERVO_STATUS", on_status, NULL);
    hrl_proc_signals();

    if (P.clocked) {
        run_clocked(rate, states, estop);
    } else if (!strcmp(mode, "lockstep")) {
        /* the servo is up once it answers a state that needs no learner */
        int64_t deadline = mono_ns() + 5000000000LL;
        P.want_tick = 1;
        P.want_trial = 0;
        P.got = 0;
        while (hrl_running && !P.got && mono_ns() < deadline) {
            publish_state(0, 1, 0, 0);
            pump_until(mono_ns() + 50000000, &P.got);
        }
        if (!P.got) fail("hrl-servo did not answer within 5 s");
        run_lockstep(trials, ticks, holdoff);
    } else {
        run_timeout();
    }
    if (kill_pid > 0) {
        int64_t zeros = P.zero_cmds, statuses = P.statuses;
        if (kill((pid_t)kill_pid, SIGTERM) != 0) fail("kill %ld: %s", kill_pid, strerror(errno));
        /* after the signal: zero torque, and the last status; then silence */
        pump_until(mono_ns() + 1500000000LL, NULL);
        if (P.zero_cmds < zeros + 1) fail("no zero-torque command after SIGTERM");
        if (P.last.mode != HRL_JOINT_COMMAND_T_MODE_ZERO) fail("last command after SIGTERM not MODE_ZERO");
        if (P.statuses == statuses) fail("no final SERVO_STATUS after SIGTERM");
    }
    if (P.statuses < min_status)
        fail("%lld SERVO_STATUS reports, expected at least %ld", (long long)P.statuses, min_status);
    printf("%s: states_answered %lld commands %lld torque %lld zero %lld bad %lld "
           "latency_us p50 %lld p99 %lld max %lld statuses %lld last_periods %lld last_overruns %lld "
           "last_safety %d last_mode %d errors %d\n",
           tag, (long long)P.lat.count, (long long)P.cmds, (long long)P.torque_cmds,
           (long long)P.zero_cmds, (long long)P.bad_cmds, (long long)hrl_lat_percentile(&P.lat, 0.5),
           (long long)hrl_lat_percentile(&P.lat, 0.99), (long long)(P.lat.count ? P.lat.max_us : 0),
           (long long)P.statuses, (long long)P.last_periods, (long long)P.last_overruns, P.last_safety,
           P.last.mode, P.errors);
    lcm_destroy(P.lcm);
    return P.errors ? 1 : 0;
}
