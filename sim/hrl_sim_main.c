/* hrl-sim: the simulated robot as a process. A thin main over sim/sim_node: steps 1 ms for each
 * JOINT_COMMAND and publishes ROBOT_STATE after each step and after each TRIAL reset, SIM_STATUS at
 * a low rate. Single-threaded: one poll() over the LCM socket. */
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/lcm_safe.h"
#include "common/proc.h"
#include "common/ratelimit.h"
#include "common/resend.h"
#include "sim/sim_node.h"

static const char *PROG = "hrl-sim";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-sim [OPTIONS]\n"
            "The ODE simulation of the two-joint, three-link robot (docs/model.md). It steps 1 ms for\n"
            "each JOINT_COMMAND of the current tick and trial and publishes the ROBOT_STATE of the next\n"
            "tick; a TRIAL PHASE_START resets it to the message's state and publishes tick 0. Commands\n"
            "with NaN/Inf, |tau| > [sim] tau_limit, damping outside [0, kd_limit], another tick or\n"
            "trial are counted in SIM_STATUS and not applied; so are commands whose session is not\n"
            "[sim] session (default 0; the start scripts give hrl-servo and hrl-sim one random token, so\n"
            "a replayed log or a second stack cannot drive this sim; docs/security.md). Before the\n"
            "first TRIAL it publishes only SIM_STATUS (about once a second), unless --start is given.\n"
            "\n"
            "Options:\n"
            "  -h, --help             this text\n" HRL_CLI_USAGE HRL_CFG_USAGE
            "      --lcm URL          LCM URL (default: [lcm] url, $LCM_DEFAULT_URL, %s)\n"
            "      --start            reset to lying (90, 0, 0) deg as trial 0 and publish tick 0 at once\n"
            "\n"
            "Channels: reads JOINT_COMMAND, TRIAL, OPERATOR; writes ROBOT_STATE and SIM_STATUS (every\n"
            "[sim] status_every_ms of simulated time, and once a second of wall time when idle).\n"
            "OPERATOR ESTOP makes every step apply zero torque (fault set in ROBOT_STATE) until CLEAR;\n"
            "QUIT, TRIAL PHASE_DONE, SIGINT and SIGTERM end the process.\n"
            "Config sections: [robot] (masses, lengths, inertias, foot, friction, limits), [sim] (step,\n"
            "contact and stop softness, limits, test rigs, session), [sensors] (noise, delay, encoder rate\n"
            "filter, seed); see config/robot.ini, config/sim.ini.\n"
            "Exit status: 0 on a normal end, 1 on bad input or an LCM failure, " HRL_CLI_EXIT_USAGE
            ".\n",
            HRL_LCM_DEFAULT_URL);
}

typedef struct {
    lcm_t *lcm;
    hrl_sim_node_t node;
    bool done;
    bool fatal; /* a configuration error found on the way: exit 1, fatal_msg the last line */
    char fatal_msg[256];
    int64_t next_status_us; /* simulated time of the next SIM_STATUS */
    int64_t last_wall_us, last_sim_us; /* for the real-time factor */
    int64_t last_status_wall_us;
    uint8_t buf[1024];
    int publish_fail;
    hrl_robot_state_t last;  /* the last state published: resent while its command does not come */
    int have_last;
    hrl_resend_timer_t resend; /* common/resend.h: the last state again after HRL_RESEND_US */
    hrl_ratelimit_t nan_rl; /* the "non-finite state" lines: a flood of such STARTs prints few */
} app_t;

/* Encodes into a buffer of our own: no allocation per published state. */
static void publish_state(app_t *a, const hrl_robot_state_t *s)
{
    if (s != &a->last) {
        a->last = *s;
        a->have_last = 1;
    }
    hrl_resend_timer_sent(&a->resend, hrl_now_us());
    if (hrl_test_drop("ROBOT_STATE")) return;
    int n = hrl_robot_state_t_encode(a->buf, 0, sizeof a->buf, s);
    if (n < 0 || lcm_publish(a->lcm, "ROBOT_STATE", a->buf, n) != 0) a->publish_fail++;
}

static void publish_status(app_t *a)
{
    int64_t wall = hrl_now_us();
    double dw = (double)(wall - a->last_wall_us), ds = (double)(a->node.sim_us - a->last_sim_us);
    hrl_sim_status_t st;
    hrl_sim_node_status(&a->node, dw > 0 ? ds / dw : 0.0, &st);
    a->last_wall_us = wall;
    a->last_sim_us = a->node.sim_us;
    a->last_status_wall_us = wall;
    int n = hrl_sim_status_t_encode(a->buf, 0, sizeof a->buf, &st);
    if (n < 0 || lcm_publish(a->lcm, "SIM_STATUS", a->buf, n) != 0) a->publish_fail++;
}

static void on_command(const lcm_recv_buf_t *rb, const char *ch, const hrl_joint_command_t *msg, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    hrl_robot_state_t s;
    int r = hrl_sim_node_on_command(&a->node, msg, &s);
    if (r == 1) publish_state(a, &s);
    if (r < 0 && a->node.last_reject == HRL_SIM_REJECT_VALUE && msg->mode == HRL_JOINT_COMMAND_T_MODE_TORQUE) {
        /* The command of our session for this very tick, finite but beyond our limit: the servo's
         * own limit is above ours. It would send the same again for every resent state, and the
         * lockstep would stop for good (issue 17): say so and end, naming both values. */
        for (int j = 0; j < 2; j++)
            if (isfinite(msg->tau[j]) && fabs(msg->tau[j]) > a->node.p.tau_limit) {
                snprintf(a->fatal_msg, sizeof a->fatal_msg,
                         "the servo commands %s torque %g N m at tick %lld of trial %d, beyond [sim] tau_limit = %g N m: "
                         "its [servo] tau_limit must not exceed the sim's; stopping",
                         j ? "knee" : "hip", msg->tau[j], (long long)msg->tick, (int)msg->trial, a->node.p.tau_limit);
                a->done = true;
                a->fatal = true;
                return;
            }
    }
    if (a->node.sim_us >= a->next_status_us) {
        publish_status(a);
        a->next_status_us = a->node.sim_us + (int64_t)a->node.p.status_every_ms * 1000;
    }
}

static void on_trial(const lcm_recv_buf_t *rb, const char *ch, const hrl_trial_t *msg, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    hrl_robot_state_t s;
    if (msg->phase == HRL_TRIAL_T_PHASE_DONE) {
        a->done = true;
        return;
    }
    int r = hrl_sim_node_on_trial(&a->node, msg, &s);
    if (r == 1) publish_state(a, &s);
    int64_t k;
    if (r < 0 && hrl_ratelimit_allow(&a->nan_rl, hrl_now_us(), &k)) {
        if (k > 0) hrl_warn(PROG, "%lld more TRIAL STARTs with a non-finite state not shown", (long long)k);
        hrl_warn(PROG, "TRIAL %d start with a non-finite state: ignored", (int)msg->trial);
    }
}

static void on_operator(const lcm_recv_buf_t *rb, const char *ch, const hrl_operator_t *msg, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    if (hrl_sim_node_on_operator(&a->node, msg) == 1) a->done = true;
}

int main(int argc, char **argv)
{
    enum { OPT_LCM = 2000, OPT_START };
    static const struct option opts[] = {
        {"help", no_argument, NULL, 'h'}, HRL_CFG_LONG_OPTIONS, HRL_CLI_LONG_OPTIONS,
        {"lcm", required_argument, NULL, OPT_LCM}, {"start", no_argument, NULL, OPT_START},
        {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *url_cli = NULL;
    bool start = false, print_config = false;
    int o;
    while ((o = hrl_cli_getopt(PROG, argc, argv, "hc:", opts)) != -1) {
        int r = hrl_cfg_option(cfg, o, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (o) {
        case 'h': usage(stdout); return 0;
        case OPT_LCM: url_cli = optarg; break;
        case OPT_START: start = true; break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = true; break;
        default: hrl_cli_usage_error(PROG, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(PROG, "unexpected argument '%s'", argv[optind]);

    static app_t a; /* the encode buffer lives here, not on the stack */
    hrl_resend_timer_init(&a.resend, HRL_RESEND_US);
    hrl_ratelimit_init(&a.nan_rl, HRL_LCM_SAFE_BURST, (int64_t)HRL_LCM_SAFE_INTERVAL_S * 1000000);
    hrl_sim_params_t p;
    if (hrl_sim_params_from_config(&p, cfg) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    int64_t session = hrl_sim_node_session_from_config(cfg);
    if (hrl_cfg_error(cfg)) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    const char *url = hrl_cli_lcm_url(PROG, cfg, url_cli);
    static const char *const owned[] = {"robot", "sim", "sensors", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;

    if (hrl_sim_node_init(&a.node, &p) < 0) hrl_die(PROG, "cannot set up the ODE world");
    a.node.session = session;
    a.lcm = lcm_create(url);
    if (!a.lcm) hrl_die(PROG, "cannot open LCM at '%s'", url);
    lcm_subscription_t *sc =
        hrl_subscribe_joint_command(a.lcm, "JOINT_COMMAND", on_command, &a);
    /* Not capacity 1: LCM drops the arriving message when the queue is full, so one foreign or
     * undecodable message on JOINT_COMMAND would make the servo's real command be lost and the
     * lockstep stall. Commands for another tick are rejected by the node, so queueing loses nothing. */
    lcm_subscription_set_queue_capacity(sc, 256);
    hrl_subscribe_trial(a.lcm, "TRIAL", on_trial, &a);
    hrl_subscribe_operator(a.lcm, "OPERATOR", on_operator, &a);
    hrl_proc_signals();
    hrl_cli_banner(PROG);
    hrl_cli_publish_version(a.lcm, PROG);

    a.last_wall_us = a.last_status_wall_us = hrl_now_us();
    a.next_status_us = (int64_t)p.status_every_ms * 1000;
    publish_status(&a);
    if (start) {
        hrl_robot_state_t s;
        hrl_sim_node_start(&a.node, p.robot.lying, 0, &s);
        publish_state(&a, &s);
    }

    int fd = lcm_get_fileno(a.lcm), rc = 0;
    while (hrl_running && !a.done) {
        struct pollfd pf = {.fd = fd, .events = POLLIN};
        int r = poll(&pf, 1, 20);
        if (r < 0) {
            if (errno == EINTR) continue;
            hrl_warn(PROG, "poll: %s", strerror(errno));
            rc = 1;
            break;
        }
        if (r > 0 && (pf.revents & POLLIN) && lcm_handle_timeout(a.lcm, 0) < 0) {
            hrl_warn(PROG, "LCM receive failed");
            rc = 1;
            break;
        }
        /* lockstep over UDP: a state whose command does not come was perhaps lost on the way */
        if (hrl_resend_timer_due(&a.resend, hrl_now_us(), a.have_last && a.node.active))
            publish_state(&a, &a.last);
        /* idle (no commands): still say we are alive, once a second of wall time */
        if (hrl_now_us() - a.last_status_wall_us >= 1000000) publish_status(&a);
    }
    if (a.fatal) rc = 1;
    publish_status(&a);
    int64_t nk = hrl_ratelimit_take(&a.nan_rl);
    if (nk > 0) hrl_warn(PROG, "%lld more TRIAL STARTs with a non-finite state not shown", (long long)nk);
    hrl_lcm_safe_flush();
    /* one line for the logs and the tests: what was refused, and how much of it was foreign */
    fprintf(stderr, "%s: commands rejected %lld, of another session %lld (session %s)\n", PROG,
            (long long)a.node.rejected, (long long)a.node.rejected_session, session ? "set" : "0, none");
    if (a.resend.count) fprintf(stderr, "%s: %lld states resent (no command within %d ms)\n", PROG,
                           (long long)a.resend.count, HRL_RESEND_US / 1000);
    if (a.publish_fail) hrl_warn(PROG, "%d messages could not be published", a.publish_fail);
    if (a.fatal) hrl_warn(PROG, "%s", a.fatal_msg);
    lcm_destroy(a.lcm);
    hrl_sim_node_free(&a.node);
    hrl_cfg_free(cfg);
    return rc;
}
