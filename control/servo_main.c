/* hrl-servo: the 1 kHz servo process. A thin main over control/servo: lockstep answers each
 * ROBOT_STATE with its JOINT_COMMAND (waiting for the learner on every 10th tick); clocked owns the
 * clock, sleeping to absolute deadlines and commanding from the latest state and output. */
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/lcm_safe.h"
#include "common/resend.h"
#include "common/proc.h"
#include "common/rt.h"
#include "control/servo.h"

static const char *PROG = "hrl-servo";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-servo [OPTIONS]\n"
            "The servo of paper eq. 18: tau_j = u_max h((k (theta_hat_j - theta_j) - b theta_dot_j)\n"
            "/ u_max + u_j), h(x) = (2/pi) atan((pi/2) x), from ROBOT_STATE and the learner's\n"
            "ACTOR_OUTPUT to JOINT_COMMAND. Zero torque (and the reason in SERVO_STATUS) on a stale or\n"
            "non-finite state, a joint past its limit, operator ESTOP (latched until CLEAR) or STOP.\n"
            "\n"
            "Modes:\n"
            "  lockstep  answer each ROBOT_STATE with the command of its tick; on every learner_every-th\n"
            "            tick wait for the ACTOR_OUTPUT of that tick first. Takes only the state the\n"
            "            plant sends next (tick k + 1, or tick 0 of a trial whose TRIAL START it heard).\n"
            "            While a trial runs (until its TRIAL END), no ACTOR_OUTPUT for [servo]\n"
            "            lockstep_timeout_s (10) or no next ROBOT_STATE for stall_timeout_s (30) is an\n"
            "            error: zero torque, one line, exit 1. Between\n"
            "            trials (an operator's e-stop or stop) it waits as long as it takes. Exits on\n"
            "            TRIAL PHASE_DONE.\n"
            "  clocked   own the clock: one command every [servo] period_us from the latest state and\n"
            "            output, sleeping to absolute deadlines; wake-up latency and overruns in\n"
            "            SERVO_STATUS and, at exit, on stdout.\n"
            "\n"
            "Options:\n"
            "  -h, --help             this text\n" HRL_CLI_USAGE HRL_CFG_USAGE
            "      --lcm URL          LCM URL (default: [lcm] url, $LCM_DEFAULT_URL, %s)\n"
            "      --mode MODE        lockstep or clocked (default: [servo] mode, lockstep)\n"
            "      --realtime         SCHED_FIFO and mlockall (a warning, not a failure, if refused)\n"
            "      --priority N       SCHED_FIFO priority 1..%d (default: [rt] priority, 80)\n"
            "      --cpu N            pin to CPU N (default: [rt] cpu, -1 = any)\n"
            "\n"
            "Channels: reads ROBOT_STATE, ACTOR_OUTPUT, OPERATOR, TRIAL; writes JOINT_COMMAND and\n"
            "SERVO_STATUS (at [servo] status_hz). SIGINT/SIGTERM: a few zero-torque commands, then exit.\n"
            "Every JOINT_COMMAND carries [servo] session (default 0), the token the start scripts also\n"
            "give hrl-sim / hrl-can: they obey no command of another session (docs/security.md).\n"
            "Config sections: [servo] (gains k_deg, b_deg, u_max, tau_limit, hold_joint, limits,\n"
            "session, ...),\n"
            "[rt] (realtime, priority, cpu, prefault_kb); see config/servo.ini and docs/servo.md.\n"
            "Exit status: 0 on a normal end, 1 on bad input or a protocol timeout, " HRL_CLI_EXIT_USAGE
            ".\n",
            HRL_LCM_DEFAULT_URL, HRL_RT_PRIO_MAX);
}

typedef struct {
    lcm_t *lcm;
    hrl_servo_t servo;
    int publish_fail;
    hrl_joint_command_t last; /* lockstep: a repeated state gets this again */
    int have_last;
    int64_t resends;
} app_t;

/* Histograms live here, not on the stack: 12 KB each, reset in place. */
static hrl_lat_hist_t lat_interval, lat_total;

static void publish_cmd(app_t *a, const hrl_joint_command_t *cmd)
{
    if (cmd != &a->last) {
        a->last = *cmd;
        a->have_last = 1;
    }
    if (hrl_test_drop("JOINT_COMMAND")) return;
    if (hrl_joint_command_t_publish(a->lcm, "JOINT_COMMAND", cmd) != 0) a->publish_fail++;
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hrl_robot_state_t *msg, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    hrl_joint_command_t cmd;
    int r = hrl_servo_on_state_at(&a->servo, msg, hrl_now_us(), &cmd);
    if (r == 1) {
        publish_cmd(a, &cmd);
    } else if (r < 0 && !a->servo.p.clocked && a->have_last &&
               hrl_resend_key_matches(&(hrl_resend_key_t){1, a->last.trial, a->last.tick}, msg->trial,
                                      msg->tick)) {
        /* the plant resent a state we answered: our command was lost on the way */
        a->resends++;
        publish_cmd(a, &a->last);
    }
}

static void on_actor(const lcm_recv_buf_t *rb, const char *ch, const hrl_actor_output_t *msg, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    hrl_joint_command_t cmd;
    if (hrl_servo_on_actor(&a->servo, msg, &cmd) == 1) publish_cmd(a, &cmd);
}

static void on_operator(const lcm_recv_buf_t *rb, const char *ch, const hrl_operator_t *msg, void *u)
{
    (void)rb, (void)ch;
    hrl_servo_on_operator(&((app_t *)u)->servo, msg);
}

static void on_trial(const lcm_recv_buf_t *rb, const char *ch, const hrl_trial_t *msg, void *u)
{
    (void)rb, (void)ch;
    hrl_servo_on_trial(&((app_t *)u)->servo, msg);
}

static void publish_status(app_t *a, const hrl_rt_timer_t *tm)
{
    hrl_servo_status_t st;
    hrl_servo_status(&a->servo, &st);
    st.utime = hrl_wall_us();
    if (tm) {
        st.overruns = tm->overruns;
        st.latency_p50_us = (int32_t)hrl_lat_percentile(&lat_interval, 0.50);
        st.latency_p99_us = (int32_t)hrl_lat_percentile(&lat_interval, 0.99);
        st.latency_max_us = (int32_t)(lat_interval.count ? lat_interval.max_us : 0);
        hrl_lat_reset(&lat_interval);
    }
    hrl_servo_status_t_publish(a->lcm, "SERVO_STATUS", &st);
}

/* Handles what is readable now, bounded so a flood cannot eat the period. <0 on an LCM error. */
static int drain(lcm_t *lcm, int fd)
{
    for (int n = 0; n < 64; n++) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        int r = poll(&p, 1, 0);
        if (r < 0) return errno == EINTR ? 0 : -1;
        if (r == 0 || !(p.revents & POLLIN)) return 0;
        r = lcm_handle_timeout(lcm, 0);
        if (r < 0) return -1;
        if (r == 0) return 0;
    }
    return 0;
}

/* The plant may be mid-motion: several zero commands, in case one is lost. */
static void shutdown_zero(app_t *a)
{
    for (int i = 0; i < 3; i++) {
        hrl_joint_command_t z;
        hrl_servo_zero(&a->servo, a->servo.p.clocked ? hrl_now_us() : a->servo.st.utime, &z);
        publish_cmd(a, &z);
    }
}

static int run_lockstep(app_t *a, int fd)
{
    const int64_t status_every_us = (int64_t)(1e6 / a->servo.p.status_hz);
    int64_t next_status = hrl_now_us() + status_every_us, wait_since = 0, last_periods = -1;
    while (hrl_running && !a->servo.done && !a->servo.quit) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        int r = poll(&p, 1, 20);
        if (r < 0 && errno != EINTR) {
            hrl_warn(PROG, "poll: %s", strerror(errno));
            return 1;
        }
        if (r > 0 && drain(a->lcm, fd) < 0) {
            hrl_warn(PROG, "LCM receive failed");
            return 1;
        }
        int64_t now = hrl_now_us();
        /* The watchdog: while a trial runs the stack must step, so a new tick answered must come.
         * It does not run between trials (after the trial's END: an operator's e-stop or stop
         * waits for the operator as long as it takes) nor before the first. */
        if (hrl_servo_in_trial(&a->servo) && a->servo.periods == last_periods) {
            if (!wait_since) wait_since = now;
            double limit = a->servo.pending ? a->servo.p.lockstep_timeout_s : a->servo.p.stall_timeout_s;
            if (now - wait_since > (int64_t)(limit * 1e6)) {
                shutdown_zero(a);
                if (a->servo.pending)
                    hrl_warn(PROG, "the stack stopped stepping: no ACTOR_OUTPUT for tick %lld of trial %d within %g s (is hrl-learner running?)",
                             (long long)a->servo.st.tick, (int)a->servo.st.trial, a->servo.p.lockstep_timeout_s);
                else
                    hrl_warn(PROG, "the stack stopped stepping: no ROBOT_STATE tick %lld of trial %d within %g s after its command (%lld states rejected; is hrl-sim running and taking the commands?)",
                             (long long)a->servo.st.tick + 1, (int)a->servo.st.trial, a->servo.p.stall_timeout_s,
                             (long long)a->servo.rejected);
                return 1;
            }
        } else {
            wait_since = 0;
            last_periods = a->servo.periods;
        }
        if (now >= next_status) {
            publish_status(a, NULL);
            next_status = now + status_every_us;
        }
    }
    return 0;
}

static int run_clocked(app_t *a, int fd, hrl_rt_timer_t *tm)
{
    int64_t status_every = (int64_t)(1e6 / a->servo.p.status_hz) / a->servo.p.period_us;
    if (status_every < 1) status_every = 1;
    hrl_rt_timer_start(tm, a->servo.p.period_us * 1000);
    while (hrl_running && !a->servo.quit) {
        int64_t lat = hrl_rt_timer_wait(tm);
        if (lat < 0) continue; /* a signal: the flag decides */
        hrl_lat_add(&lat_interval, lat / 1000);
        hrl_lat_add(&lat_total, lat / 1000);
        if (drain(a->lcm, fd) < 0) {
            shutdown_zero(a);
            hrl_warn(PROG, "LCM receive failed");
            return 1;
        }
        hrl_joint_command_t cmd;
        hrl_servo_clocked(&a->servo, hrl_now_us(), &cmd);
        publish_cmd(a, &cmd);
        if (tm->periods % status_every == 0) publish_status(a, tm);
        hrl_rt_timer_done(tm);
    }
    return 0;
}

int main(int argc, char **argv)
{
    enum { OPT_LCM = 2000, OPT_MODE, OPT_RT, OPT_PRIO, OPT_CPU };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        HRL_CFG_LONG_OPTIONS,
        HRL_CLI_LONG_OPTIONS,
        {"lcm", required_argument, NULL, OPT_LCM},
        {"mode", required_argument, NULL, OPT_MODE},
        {"realtime", no_argument, NULL, OPT_RT},
        {"priority", required_argument, NULL, OPT_PRIO},
        {"cpu", required_argument, NULL, OPT_CPU},
        {NULL, 0, NULL, 0},
    };
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *lcm_cli = NULL;
    /* command-line choices become config overrides applied after every -c, so the CLI wins */
    char over[16][64];
    const char *over_opt[16];
    int nover = 0, print_config = 0;
#define OVER(OPTNAME, ...)                                                                        \
    do {                                                                                          \
        if (nover == 16) hrl_cli_usage_error(PROG, "too many options");                           \
        over_opt[nover] = OPTNAME;                                                                \
        snprintf(over[nover++], sizeof over[0], __VA_ARGS__);                                     \
    } while (0)
    int opt;
    while ((opt = hrl_cli_getopt(PROG, argc, argv, "hc:", longopts)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'h': usage(stdout); return 0;
        case OPT_LCM: lcm_cli = optarg; break;
        case OPT_MODE:
            if (strcmp(optarg, "lockstep") && strcmp(optarg, "clocked"))
                hrl_cli_usage_error(PROG, "--mode '%.40s': expected lockstep or clocked", optarg);
            OVER("--mode", "servo.mode=%s", optarg);
            break;
        case OPT_RT: OVER("--realtime", "rt.realtime=true"); break;
        case OPT_PRIO:
            OVER("--priority", "rt.priority=%ld",
                 hrl_cli_integer(PROG, "--priority", optarg, 1, HRL_RT_PRIO_MAX));
            break;
        case OPT_CPU: OVER("--cpu", "rt.cpu=%ld", hrl_cli_integer(PROG, "--cpu", optarg, -1, 1023)); break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(PROG, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(PROG, "unexpected argument '%s'", argv[optind]);
    for (int i = 0; i < nover; i++)
        if (hrl_cfg_set_as(cfg, over[i], over_opt[i]) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));

    static app_t app; /* static: the servo struct stays off the stack that the loop prefaults */
    hrl_servo_params_t params;
    hrl_rt_opts_t rt;
    if (hrl_servo_params_from_config(&params, cfg) < 0 || hrl_rt_opts_from_config(&rt, cfg) < 0)
        hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    const char *url = hrl_cli_lcm_url(PROG, cfg, lcm_cli);
    static const char *const owned[] = {"servo", "rt", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;

    hrl_servo_init(&app.servo, &params);
    app.lcm = lcm_create(url);
    if (!app.lcm) hrl_die(PROG, "cannot open LCM at '%s'", url);
    lcm_subscription_t *s_state =
        hrl_subscribe_robot_state(app.lcm, "ROBOT_STATE", on_state, &app);
    lcm_subscription_t *s_actor =
        hrl_subscribe_actor_output(app.lcm, "ACTOR_OUTPUT", on_actor, &app);
    lcm_subscription_t *s_op = hrl_subscribe_operator(app.lcm, "OPERATOR", on_operator, &app);
    lcm_subscription_t *s_trial = hrl_subscribe_trial(app.lcm, "TRIAL", on_trial, &app);
    if (!s_state || !s_actor || !s_op || !s_trial) hrl_die(PROG, "LCM subscribe failed");
    if (params.clocked) {
        /* latest value only: a queued old state is a stale state */
        lcm_subscription_set_queue_capacity(s_state, 1);
        lcm_subscription_set_queue_capacity(s_actor, 1);
    }
    int fd = lcm_get_fileno(app.lcm);
    hrl_proc_signals();
    hrl_cli_banner(PROG);
    hrl_cli_publish_version(app.lcm, PROG);

    int got = 0;
    if (params.clocked || rt.realtime || rt.cpu >= 0) {
        char warn[512];
        got = hrl_rt_setup(&rt, warn, sizeof warn);
        if (got < 0) hrl_die(PROG, "%s", warn);
        if (warn[0]) hrl_warn(PROG, "%s", warn);
    }
    hrl_lat_reset(&lat_interval);
    hrl_lat_reset(&lat_total);

    hrl_rt_timer_t tm;
    memset(&tm, 0, sizeof tm);
    int rc = params.clocked ? run_clocked(&app, fd, &tm) : run_lockstep(&app, fd);
    if (rc == 0) shutdown_zero(&app);
    publish_status(&app, params.clocked ? &tm : NULL);

    if (params.clocked)
        printf("%s: clocked period_us %lld periods %lld overruns %lld missed %lld latency_us p50 %lld "
               "p99 %lld max %lld mean %.1f fifo %d mlock %d rejected %lld\n",
               PROG, (long long)params.period_us, (long long)tm.periods, (long long)tm.overruns,
               (long long)tm.missed, (long long)hrl_lat_percentile(&lat_total, 0.5),
               (long long)hrl_lat_percentile(&lat_total, 0.99), (long long)lat_total.max_us,
               hrl_lat_mean(&lat_total), !!(got & HRL_RT_GOT_FIFO), !!(got & HRL_RT_GOT_MLOCK),
               (long long)app.servo.rejected);
    else
        printf("%s: lockstep commands %lld rejected %lld stale_outputs %lld dropped %lld resent %lld\n",
               PROG, (long long)app.servo.periods, (long long)app.servo.rejected,
               (long long)app.servo.stale_outputs, (long long)app.servo.dropped, (long long)app.resends);
    fflush(stdout);
    if (app.publish_fail) hrl_warn(PROG, "%d publishes failed", app.publish_fail);

    lcm_unsubscribe(app.lcm, s_state);
    lcm_unsubscribe(app.lcm, s_actor);
    lcm_unsubscribe(app.lcm, s_op);
    lcm_unsubscribe(app.lcm, s_trial);
    hrl_lcm_safe_flush();
    lcm_destroy(app.lcm);
    hrl_cfg_free(cfg);
    return rc;
}
