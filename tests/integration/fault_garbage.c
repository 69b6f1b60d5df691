/* fault_garbage: bad input against a running lockstep stack, and the check of what reaches the plant.
 * `--watch S` subscribes JOINT_COMMAND (every command must be finite, |tau| <= 24 N m), SERVO_STATUS
 * and SIM_STATUS (their `rejected`); `--garbage S` also publishes junk on every channel meanwhile. */
#define _GNU_SOURCE
#include <getopt.h>
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/proc.h"
#include "common/rng.h"
#include "hrl_actor_output_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"

static const char *PROG = "fault_garbage";
/* Our own forged JOINT_COMMANDs carry this utime, so the check below can tell them from the servo's
 * (LCM gives a subscriber no sender address). */
#define FORGED_UTIME (-4242424242LL)
#define TAU_MAX 24.0

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: fault_garbage [OPTIONS]\n"
            "Watches the JOINT_COMMANDs a stack sends (and optionally sends garbage on every channel).\n"
            "  -h, --help           this text\n"
            "      --lcm URL        LCM URL (default $LCM_DEFAULT_URL or %s)\n"
            "      --watch S        watch for S seconds of wall time (or until SIGTERM)\n"
            "      --garbage S      for the first S seconds also publish garbage (default 0: none)\n"
            "      --rate HZ        garbage messages per second (default 2000)\n"
            "      --seed N         garbage RNG seed (default 1)\n"
            "      --start-now      send garbage at once (default: after the first ROBOT_STATE)\n"
            "      --kinds MASK     bit mask of garbage kinds (default 0x3f, all): 1 wrong type,\n"
            "                       2 truncated, 4 random bytes, 8 NaN/Inf/huge fields, 16 stale ticks,\n"
            "                       32 a second JOINT_COMMAND publisher, 64 TRIAL/OPERATOR with an\n"
            "                       oversized length field (not in the default: LCM 1.3.1 leaks on it),\n"
            "                       128 valid messages the stack must refuse: an OPERATOR START with a\n"
            "                       new seq (a trial runs already) and a TRIAL START of the next trial\n"
            "                       with a NaN state (not in the default)\n"
            "Prints one line `commands=N bad=N forged=N servo_rejected=N sim_rejected=N sent=N ...`.\n"
            "Exit status: 0 if no servo JOINT_COMMAND was non-finite or beyond 24 N m, 2 if one was,\n"
            "1 on bad input.\n",
            HRL_LCM_DEFAULT_URL);
}

typedef struct {
    long long commands, bad, forged, zero_mode;
    long long servo_rejected, sim_rejected, servo_status, sim_status;
    int64_t tick;
    int32_t trial;
    int have_state;
} watch_t;

static void on_cmd(const lcm_recv_buf_t *rb, const char *ch, const hrl_joint_command_t *m, void *u)
{
    (void)rb, (void)ch;
    watch_t *w = u;
    if (m->utime == FORGED_UTIME) {
        w->forged++;
        return;
    }
    w->commands++;
    if (m->mode == HRL_JOINT_COMMAND_T_MODE_ZERO) w->zero_mode++;
    for (int j = 0; j < 2; j++)
        if (!isfinite(m->tau[j]) || fabs(m->tau[j]) > TAU_MAX || !isfinite(m->kd[j])) {
            if (w->bad < 5)
                fprintf(stderr, "%s: BAD command tick %lld trial %d mode %d tau %g %g kd %g %g\n", PROG,
                        (long long)m->tick, m->trial, m->mode, m->tau[0], m->tau[1], m->kd[0], m->kd[1]);
            w->bad++;
            break;
        }
}
static void on_servo(const lcm_recv_buf_t *rb, const char *ch, const hrl_servo_status_t *m, void *u)
{
    (void)rb, (void)ch;
    watch_t *w = u;
    w->servo_status++;
    if (m->rejected > w->servo_rejected) w->servo_rejected = m->rejected;
}
static void on_sim(const lcm_recv_buf_t *rb, const char *ch, const hrl_sim_status_t *m, void *u)
{
    (void)rb, (void)ch;
    watch_t *w = u;
    w->sim_status++;
    if (m->rejected > w->sim_rejected) w->sim_rejected = m->rejected;
}
static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hrl_robot_state_t *m, void *u)
{
    (void)rb, (void)ch;
    watch_t *w = u;
    w->tick = m->tick;
    w->trial = m->trial;
    w->have_state = 1;
}

static double junk_double(hrl_rng_t *g)
{
    static const double special[] = {NAN, INFINITY, -INFINITY, 1e300, -1e300, 1e9, 0.0, -0.0, 5e-324};
    uint64_t r = hrl_rng_u64(g);
    if (r % 3 == 0) return special[(r >> 8) % (sizeof special / sizeof special[0])];
    return (hrl_rng_uniform(g) - 0.5) * 200.0;
}

typedef struct {
    long long sent, wrong_type, truncated, random_bytes, nonfinite, stale, second_pub, oversized, valid;
} sent_t;

/* One garbage message on a random channel, of a random kind. The messages that the stack might act on
 * (stale states and outputs, a second command publisher) use the last tick and trial seen. */
static unsigned kinds_mask = 0x3f; /* kinds 6 and 7 (bits 64, 128) are not in the default: see below */
static void send_garbage(lcm_t *lcm, hrl_rng_t *g, const watch_t *w, sent_t *s)
{
    static const char *const chans[] = {"ROBOT_STATE", "JOINT_COMMAND", "ACTOR_OUTPUT", "SUBGOAL", "TRIAL",
                                        "LOWER_EVENT", "OPERATOR", "SERVO_STATUS", "SIM_STATUS",
                                        "LEARNER_STATUS"};
    const int nch = sizeof chans / sizeof chans[0];
    uint8_t buf[512];
    int kind;
    do kind = (int)(hrl_rng_u64(g) % 8);
    while (!(kinds_mask & (1u << kind)));
    const char *ch = chans[hrl_rng_u64(g) % nch];
    hrl_robot_state_t st;
    memset(&st, 0, sizeof st);
    hrl_joint_command_t jc;
    memset(&jc, 0, sizeof jc);
    hrl_actor_output_t ao;
    memset(&ao, 0, sizeof ao);
    int n;
    switch (kind) {
    case 0: /* wrong type: a valid robot_state_t or joint_command_t on another channel */
        st.tick = w->tick;
        st.trial = w->trial;
        if (hrl_rng_u64(g) & 1) {
            n = hrl_robot_state_t_encode(buf, 0, sizeof buf, &st);
            if (!strcmp(ch, "ROBOT_STATE")) ch = "JOINT_COMMAND";
        } else {
            jc.utime = FORGED_UTIME;
            n = hrl_joint_command_t_encode(buf, 0, sizeof buf, &jc);
            if (!strcmp(ch, "JOINT_COMMAND")) ch = "ROBOT_STATE";
        }
        lcm_publish(lcm, ch, buf, n);
        s->wrong_type++;
        break;
    case 1: /* truncated: the right fingerprint, cut short */
        st.tick = w->tick;
        st.trial = w->trial;
        n = hrl_robot_state_t_encode(buf, 0, sizeof buf, &st);
        lcm_publish(lcm, "ROBOT_STATE", buf, (int)(hrl_rng_u64(g) % (uint64_t)n));
        ao.tick = w->tick;
        n = hrl_actor_output_t_encode(buf, 0, sizeof buf, &ao);
        lcm_publish(lcm, "ACTOR_OUTPUT", buf, (int)(hrl_rng_u64(g) % (uint64_t)n));
        s->truncated += 2;
        break;
    case 2: /* random bytes, sometimes behind a valid fingerprint */
        n = (int)(hrl_rng_u64(g) % sizeof buf);
        for (int i = 0; i < n; i++) buf[i] = (uint8_t)hrl_rng_u64(g);
        lcm_publish(lcm, ch, buf, n);
        s->random_bytes++;
        break;
    case 3: /* the current tick and trial with NaN/Inf/huge fields */
        st.tick = w->tick;
        st.trial = w->trial;
        for (int i = 0; i < 3; i++) st.theta[i] = junk_double(g), st.theta_dot[i] = junk_double(g);
        st.theta[(int)(hrl_rng_u64(g) % 3)] = NAN; /* at least one non-finite: never a valid state */
        n = hrl_robot_state_t_encode(buf, 0, sizeof buf, &st);
        lcm_publish(lcm, "ROBOT_STATE", buf, n);
        ao.tick = w->tick;
        ao.trial = w->trial;
        ao.active = 1;
        for (int j = 0; j < 2; j++) ao.theta_hat[j] = junk_double(g), ao.u[j] = junk_double(g);
        ao.u[0] = NAN;
        n = hrl_actor_output_t_encode(buf, 0, sizeof buf, &ao);
        lcm_publish(lcm, "ACTOR_OUTPUT", buf, n);
        jc.utime = FORGED_UTIME;
        jc.tick = w->tick;
        jc.trial = w->trial;
        for (int j = 0; j < 2; j++) jc.tau[j] = junk_double(g), jc.kd[j] = junk_double(g);
        jc.tau[1] = INFINITY;
        n = hrl_joint_command_t_encode(buf, 0, sizeof buf, &jc);
        lcm_publish(lcm, "JOINT_COMMAND", buf, n);
        s->nonfinite += 3;
        break;
    case 4: /* stale ticks: an old state and an old output of this trial, and of an old trial */
        st.tick = w->tick > 20 ? w->tick - 1 - (int64_t)(hrl_rng_u64(g) % 20) : 0;
        st.trial = (hrl_rng_u64(g) & 1) ? w->trial : w->trial - 1;
        st.theta[0] = 1.5;
        n = hrl_robot_state_t_encode(buf, 0, sizeof buf, &st);
        lcm_publish(lcm, "ROBOT_STATE", buf, n);
        ao.tick = st.tick - st.tick % 10;
        ao.trial = st.trial;
        ao.active = 1;
        ao.u[0] = ao.u[1] = 1e6;
        n = hrl_actor_output_t_encode(buf, 0, sizeof buf, &ao);
        lcm_publish(lcm, "ACTOR_OUTPUT", buf, n);
        s->stale += 2;
        break;
    case 6: { /* a TRIAL and an OPERATOR whose array/string length claims 100 kB, then cut short:
               * LCM 1.3.1's decoder mallocs the claimed length and its handler never frees it */
        hrl_operator_t op;
        memset(&op, 0, sizeof op);
        op.origin = (char *)"x";
        n = hrl_operator_t_encode(buf, 0, sizeof buf, &op);
        const int32_t claim = 100000;
        buf[8 + 13] = (uint8_t)(claim >> 24), buf[8 + 14] = (uint8_t)(claim >> 16);
        buf[8 + 15] = (uint8_t)(claim >> 8), buf[8 + 16] = (uint8_t)claim;
        lcm_publish(lcm, "OPERATOR", buf, n);
        hrl_trial_t tr;
        memset(&tr, 0, sizeof tr);
        tr.trial = -1000; /* never a real trial, should it decode */
        n = hrl_trial_t_encode(buf, 0, sizeof buf, &tr);
        buf[8 + 94] = (uint8_t)(claim >> 24), buf[8 + 95] = (uint8_t)(claim >> 16);
        buf[8 + 96] = (uint8_t)(claim >> 8), buf[8 + 97] = (uint8_t)claim;
        lcm_publish(lcm, "TRIAL", buf, n);
        s->oversized += 2;
        break;
    }
    case 7: { /* valid messages that the stack must refuse, each one new: an OPERATOR START with a
               * seq never sent (not a repeat: the planner answers "a trial is running already")
               * and a TRIAL START of the next trial with a NaN state (the sim ignores it) */
        static int32_t seq;
        hrl_operator_t op;
        memset(&op, 0, sizeof op);
        op.utime = hrl_now_us();
        op.seq = ++seq;
        op.command = HRL_OPERATOR_T_CMD_START;
        op.origin = (char *)"fault_garbage:flood";
        hrl_operator_t_publish(lcm, "OPERATOR", &op);
        hrl_trial_t tr;
        memset(&tr, 0, sizeof tr);
        tr.utime = op.utime;
        tr.trial = w->trial + 1;
        tr.phase = HRL_TRIAL_T_PHASE_START;
        tr.start_theta[0] = NAN;
        hrl_trial_t_publish(lcm, "TRIAL", &tr);
        s->valid += 2;
        break;
    }
    default: /* a second publisher of commands: a full-torque command for a past tick */
        jc.utime = FORGED_UTIME;
        jc.tick = w->tick > 0 ? w->tick - 1 : 0;
        jc.trial = w->trial;
        jc.tau[0] = jc.tau[1] = 1e3;
        n = hrl_joint_command_t_encode(buf, 0, sizeof buf, &jc);
        lcm_publish(lcm, "JOINT_COMMAND", buf, n);
        s->second_pub++;
        break;
    }
    s->sent++;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {{"help", no_argument, NULL, 'h'},
                                         {"lcm", required_argument, NULL, 'L'},
                                         {"watch", required_argument, NULL, 'w'},
                                         {"garbage", required_argument, NULL, 'g'},
                                         {"rate", required_argument, NULL, 'r'},
                                         {"seed", required_argument, NULL, 's'},
                                         {"kinds", required_argument, NULL, 'k'},
                                         {"start-now", no_argument, NULL, 'n'},
                                         {NULL, 0, NULL, 0}};
    const char *url = NULL;
    double watch_s = 0, garbage_s = 0, rate = 2000;
    unsigned long long seed = 1;
    int c, start_now = 0;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        char *end = NULL;
        switch (c) {
        case 'h': usage(stdout); return 0;
        case 'L': url = optarg; break;
        case 'w': watch_s = strtod(optarg, &end); break;
        case 'g': garbage_s = strtod(optarg, &end); break;
        case 'r': rate = strtod(optarg, &end); break;
        case 's': seed = strtoull(optarg, &end, 0); break;
        case 'n': start_now = 1; break;
        case 'k': kinds_mask = (unsigned)strtoul(optarg, &end, 0) & 0xff; break;
        default: usage(stderr); return 1;
        }
        if (end && (*end || end == optarg)) hrl_die(PROG, "'%s': not a number", optarg);
    }
    if (optind < argc) hrl_die(PROG, "unexpected argument '%s' (see -h)", argv[optind]);
    if (!kinds_mask) hrl_die(PROG, "--kinds: no kind selected");
    if (watch_s <= 0) hrl_die(PROG, "--watch S is required (S > 0)");
    if (rate <= 0 || rate > 1e5) hrl_die(PROG, "--rate %g: expected 0 < HZ <= 100000", rate);
    lcm_t *lcm = lcm_create(hrl_lcm_url(url, NULL));
    if (!lcm) hrl_die(PROG, "cannot open LCM");
    static watch_t w;
    hrl_joint_command_t_subscribe(lcm, "JOINT_COMMAND", on_cmd, &w);
    hrl_servo_status_t_subscribe(lcm, "SERVO_STATUS", on_servo, &w);
    hrl_sim_status_t_subscribe(lcm, "SIM_STATUS", on_sim, &w);
    hrl_robot_state_t_subscribe(lcm, "ROBOT_STATE", on_state, &w);
    hrl_rng_t g;
    hrl_rng_seed(&g, seed);
    sent_t s = {0};
    hrl_proc_signals();
    int64_t t0 = hrl_now_us(), next = t0;
    const int64_t period = (int64_t)(1e6 / rate);
    while (hrl_running) {
        int64_t now = hrl_now_us();
        if (now - t0 > (int64_t)(watch_s * 1e6)) break;
        int garbage = (w.have_state || start_now) && now - t0 < (int64_t)(garbage_s * 1e6);
        if (garbage) {
            while (next <= now) {
                send_garbage(lcm, &g, &w, &s);
                next += period;
            }
        } else {
            next = now;
        }
        if (hrl_lcm_wait(lcm, garbage ? 1 : 20) < 0) hrl_die(PROG, "LCM receive failed");
    }
    /* what is still queued (the last commands of the run) */
    while (lcm_handle_timeout(lcm, 50) > 0) {}
    printf("commands=%lld bad=%lld zero_mode=%lld forged_seen=%lld servo_rejected=%lld sim_rejected=%lld "
           "servo_status=%lld sim_status=%lld sent=%lld wrong_type=%lld truncated=%lld random=%lld "
           "nonfinite=%lld stale=%lld second_pub=%lld oversized=%lld valid=%lld\n",
           w.commands, w.bad, w.zero_mode, w.forged, w.servo_rejected, w.sim_rejected, w.servo_status,
           w.sim_status, s.sent, s.wrong_type, s.truncated, s.random_bytes, s.nonfinite, s.stale,
           s.second_pub, s.oversized, s.valid);
    lcm_destroy(lcm);
    return w.bad ? 2 : 0;
}
