/* hrl-can: the SocketCAN driver process. A thin main over drivers/can_driver: one poll() over the
 * CAN socket and LCM, the driver's period clock on CLOCK_MONOTONIC, JOINT_COMMAND and OPERATOR in,
 * ROBOT_STATE and CAN_STATUS out. */
#define _GNU_SOURCE /* ppoll */
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <linux/can/error.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/lcm_safe.h"
#include "common/proc.h"
#include "common/rt.h"
#include "drivers/can_driver.h"
#include "drivers/can_transport.h"

static const char *PROG = "hrl-can";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-can [OPTIONS]\n"
            "SocketCAN driver for the two MIT-mode joint motors and the pitch sensor. Start-up: probes\n"
            "every device until each has answered, then waits for the operator's CLEAR (unless\n"
            "--armed), then motor mode, then zero torque until the first fresh JOINT_COMMAND. Each\n"
            "fresh command becomes one frame per motor (torque mode: kp = kd = 0, t_ff = tau clamped\n"
            "to [can] tau_max; damping mode: kd); each complete set of replies\n"
            "and the latest pitch becomes one ROBOT_STATE (source CAN). No fresh command for\n"
            "[can] wd_zero_periods -> zero torque, wd_damp_periods later -> damping, wd_disable_periods\n"
            "later -> motors disabled; OPERATOR ESTOP starts that sequence at once (CLEAR lifts it).\n"
            "A lost reply (none a period after the request) re-sends the current command; more than\n"
            "[can] max_lost_replies in a row, a silent motor, a motor error code or over-temperature,\n"
            "or the pitch sensor's silence is\n"
            "a FAULT with the same sequence (CLEAR re-probes); bus-off or the interface down (ENETDOWN)\n"
            "sends nothing until the controller's restart or the interface up again, then disables\n"
            "the motors and waits in FAULT for CLEAR. Frames of\n"
            "unknown id or wrong length are counted.\n"
            "\n"
            "A command is fresh when its (trial, tick), which the clocked servo owns, comes after the\n"
            "last command taken (any command once the watchdog has left ok: a restarted servo);\n"
            "a second publisher repeating them is a duplicate and is rejected (CAN_STATUS rejected).\n"
            "Each ROBOT_STATE carries the trial and tick of the command its replies answer.\n"
            "Before that, a command must carry [can] session, the token the start script gave this\n"
            "driver and hrl-servo: commands of another session (a replayed log, a second stack, a test\n"
            "tool) are rejected and counted, whatever they hold. Default 0: it matches a servo with no\n"
            "session configured (a warning says so). OPERATOR has no session: ESTOP from anyone, at\n"
            "any time, is obeyed. docs/security.md says what this does and does not protect against.\n"
            "\n"
            "Options:\n"
            "  -h, --help             this text\n" HRL_CLI_USAGE HRL_CFG_USAGE
            "      --lcm URL          LCM URL (default: [lcm] url, $LCM_DEFAULT_URL, %s)\n"
            "  -i, --interface IF     CAN interface, or unix:PATH for the virtual robot's socket\n"
            "                         (default: [can] interface, can0)\n"
            "      --armed            enter motor mode after the probe ([can] armed = true); without\n"
            "                         it hrl-can holds as under an e-stop until the operator's CLEAR,\n"
            "                         so a restarted driver never drives the motors by itself\n"
            "      --realtime         SCHED_FIFO and mlockall (a warning, not a failure, if refused)\n"
            "      --priority N       SCHED_FIFO priority 1..%d (default: [rt] priority)\n"
            "  -v, --verbose          one line on stderr at each state or watchdog change\n"
            "\n"
            "Channels: reads JOINT_COMMAND, OPERATOR; writes ROBOT_STATE, CAN_STATUS (at [can]\n"
            "status_hz and at every state or watchdog change).\n"
            "Config sections: [can], [motor0] (hip), [motor1] (knee), [pitch]; see config/can.ini and\n"
            "docs/can.md. [can] motors must be 2 (the robot's joints); [motorN] type = mit (the\n"
            "actuator protocol, drivers/actuator.h), id 1..255. [pitch] rate_id: the rate in a frame\n"
            "of its own. SIGINT/SIGTERM: zero torque, then exit motor mode, then exit.\n"
            "Exit status: 0 after a signal, 1 on bad input or a bus or LCM failure,\n"
            HRL_CLI_EXIT_USAGE ".\n",
            HRL_LCM_DEFAULT_URL, HRL_RT_PRIO_MAX);
}

typedef struct {
    lcm_t *lcm;
    hrl_can_t d;
    hrl_can_tp_t tp;
    int64_t send_errors;
    int last_errno;
    uint8_t buf[1024];
} app_t;

static app_t A; /* the driver's state is large: static, not on the stack */

static void on_command(const lcm_recv_buf_t *rb, const char *ch, const hrl_joint_command_t *msg, void *u)
{
    (void)rb;
    (void)ch;
    app_t *a = u;
    hrl_can_on_command(&a->d, msg, hrl_now_us());
}

static void on_operator(const lcm_recv_buf_t *rb, const char *ch, const hrl_operator_t *msg, void *u)
{
    (void)rb;
    (void)ch;
    app_t *a = u;
    hrl_can_on_operator(&a->d, msg, hrl_now_us());
}

/* Encoded into our own buffer: the generated _publish allocates on every call. */
static void publish_state(app_t *a, const hrl_robot_state_t *s)
{
    int n = hrl_robot_state_t_encode(a->buf, 0, sizeof a->buf, s);
    if (n > 0) lcm_publish(a->lcm, "ROBOT_STATE", a->buf, (unsigned)n);
}

static void publish_status(app_t *a, int64_t now)
{
    hrl_can_status_t s;
    hrl_can_status(&a->d, &s, now);
    int n = hrl_can_status_t_encode(a->buf, 0, sizeof a->buf, &s);
    if (n > 0) lcm_publish(a->lcm, "CAN_STATUS", a->buf, (unsigned)n);
}

static void flush(app_t *a)
{
    struct can_frame f;
    while (hrl_can_take_frame(&a->d, &f)) {
        int r = hrl_can_tp_send(&a->tp, &f);
        hrl_can_sent(&a->d, r == 1);
        if (r < 0) {
            a->send_errors++;
            a->last_errno = errno;
            /* `ip link set can0 down`: as bus-off, until the interface is up again */
            if (errno == ENETDOWN) hrl_can_on_link(&a->d, false, hrl_now_us());
        }
    }
    hrl_robot_state_t s;
    while (hrl_can_take_state(&a->d, &s)) publish_state(a, &s);
}

/* Reads every frame waiting. -1 when the transport failed (peer gone, interface down for good). */
static int receive(app_t *a)
{
    struct can_frame f;
    for (int n = 0; n < 256; n++) {
        int r = hrl_can_tp_recv(&a->tp, &f);
        if (r == 0) return 0;
        if (r < 0) {
            if (errno == ENETDOWN) { /* the interface went down: as bus-off until it is up again */
                hrl_can_on_link(&a->d, false, hrl_now_us());
                return 0;
            }
            return -1;
        }
        hrl_can_on_frame(&a->d, &f, hrl_now_us());
    }
    return 0;
}

int main(int argc, char **argv)
{
    enum { OPT_LCM = 2000, OPT_RT, OPT_PRIO, OPT_ARMED };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},   HRL_CFG_LONG_OPTIONS, HRL_CLI_LONG_OPTIONS,
        {"lcm", required_argument, NULL, OPT_LCM},
        {"interface", required_argument, NULL, 'i'},
        {"realtime", no_argument, NULL, OPT_RT},
        {"priority", required_argument, NULL, OPT_PRIO},
        {"verbose", no_argument, NULL, 'v'},
        {"armed", no_argument, NULL, OPT_ARMED},
        {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *lcm_cli = NULL, *if_cli = NULL, *prio_cli = NULL;
    int realtime = 0, verbose = 0, armed = 0, print_config = 0, opt;
    while ((opt = hrl_cli_getopt(PROG, argc, argv, "hc:i:v", longopts)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'h': usage(stdout); return 0;
        case OPT_LCM: lcm_cli = optarg; break;
        case 'i': if_cli = optarg; break;
        case OPT_RT: realtime = 1; break;
        case OPT_PRIO:
            hrl_cli_integer(PROG, "--priority", optarg, 1, HRL_RT_PRIO_MAX);
            prio_cli = optarg;
            break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        case 'v': verbose = 1; break;
        case OPT_ARMED: armed = 1; break;
        default: hrl_cli_usage_error(PROG, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(PROG, "unexpected argument '%s'", argv[optind]);
    if (if_cli) {
        char a[200];
        snprintf(a, sizeof a, "can.interface=%s", if_cli);
        if (hrl_cfg_set_as(cfg, a, "--interface") < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    }
    if (armed && hrl_cfg_set_as(cfg, "can.armed=true", "--armed") < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    if (realtime && hrl_cfg_set_as(cfg, "rt.realtime=true", "--realtime") < 0)
        hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    if (prio_cli) {
        char a[64];
        snprintf(a, sizeof a, "rt.priority=%s", prio_cli);
        if (hrl_cfg_set_as(cfg, a, "--priority") < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    }

    hrl_can_cfg_t c;
    char err[512];
    if (hrl_can_cfg_read(&c, cfg, err, sizeof err) < 0 || hrl_can_cfg_check_robot(&c, err, sizeof err) < 0)
        hrl_die(PROG, "%s", err);
    double status_hz = hrl_cfg_double(cfg, "can", "status_hz", 10.0, 0.1, 1000.0);
    hrl_rt_opts_t rt;
    if (hrl_rt_opts_from_config(&rt, cfg) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    const char *url = hrl_cli_lcm_url(PROG, cfg, lcm_cli);
    char msec[HRL_CAN_MAX_MOTORS][16];
    const char *owned[HRL_CAN_MAX_MOTORS + 4] = {"can", "pitch"};
    for (int j = 0; j < c.motors; j++) {
        snprintf(msec[j], sizeof msec[j], "motor%d", j);
        owned[2 + j] = msec[j];
    }
    owned[2 + c.motors] = NULL;
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;

    app_t *a = &A;
    /* the ids to hear: each motor's replies (its actuator type says which: MIT, by [can] reply_id,
     * the master id, the motor's own or both for auto) and the pitch sensor's frame(s) */
    int ids[2 + HRL_CAN_MAX_MOTORS * 4], nids = 0;
    for (int j = 0; j < c.motors; j++) {
        int mine[4];
        const hrl_actuator_ops_t *ops = hrl_actuator_ops(c.motor[j].type);
        int n = ops->rx_ids(&c.motor[j], c.master_id, c.reply_id, mine, 4);
        for (int i = 0; i < n; i++) {
            bool have = false;
            for (int k = 0; k < nids; k++) have = have || ids[k] == mine[i];
            if (!have) ids[nids++] = mine[i];
        }
    }
    ids[nids++] = c.pitch.id;
    if (c.pitch.rate_id) ids[nids++] = c.pitch.rate_id;
    unsigned errmask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |
                       CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
    if (hrl_can_tp_open_spec(&a->tp, c.ifname, ids, nids, errmask, err, sizeof err) < 0)
        hrl_die(PROG, "%s", err);
    a->lcm = lcm_create(url);
    if (!a->lcm) hrl_die(PROG, "cannot open LCM at %s", url);
    lcm_subscription_t *s_cmd =
        hrl_subscribe_joint_command(a->lcm, "JOINT_COMMAND", on_command, a);
    lcm_subscription_t *s_op = hrl_subscribe_operator(a->lcm, "OPERATOR", on_operator, a);
    if (!s_cmd || !s_op) hrl_die(PROG, "LCM subscribe failed");
    /* only the latest command matters; an older one queued behind it is stale by definition */
    lcm_subscription_set_queue_capacity(s_cmd, 1);

    char warn[256] = "";
    if (hrl_rt_setup(&rt, warn, sizeof warn) < 0) hrl_die(PROG, "%s", warn);
    if (warn[0]) hrl_warn(PROG, "%s", warn);
    hrl_proc_signals();
    hrl_cli_banner(PROG);
    hrl_cli_publish_version(a->lcm, PROG);

    const int64_t period = c.period_us;
    const int64_t status_every = (int64_t)(1e6 / status_hz);
    int64_t now = hrl_now_us();
    hrl_can_init(&a->d, &c, now);
    int64_t next = now + period, next_status = now;
    int8_t last_state = -1, last_wd = -1;
    int lcm_fd = lcm_get_fileno(a->lcm), rc = 0;
    if (verbose) fprintf(stderr, "%s: on %s, LCM %s\n", PROG, c.ifname, url);
    if (!c.armed)
        fprintf(stderr, "%s: not armed: the devices are probed, motor mode waits for the operator's "
                        "CLEAR (hrl-ctl clear; --armed or [can] armed = true starts armed)\n", PROG);
    if (c.session == 0)
        hrl_warn(PROG, "[can] session is 0: any publisher of session-0 commands drives the motors "
                       "(scripts/run-robot.sh sets a random one; docs/security.md)");

    int8_t said_reply[HRL_CAN_MAX_MOTORS] = {0};
    int64_t said_fault = 0, next_link = 0;
    bool said_temp[HRL_CAN_MAX_MOTORS] = {false};
    while (hrl_running) {
        flush(a);
        now = hrl_now_us();
        for (int j = 0; j < c.motors; j++) /* which reply id each motor was found on */
            if (a->d.m[j].reply_id != said_reply[j] && a->d.m[j].answered) {
                said_reply[j] = a->d.m[j].reply_id;
                fprintf(stderr, "%s: motor%d (id %d) replies on %s (reply_id %s)\n", PROG, j,
                        c.motor[j].id,
                        said_reply[j] == HRL_CAN_REPLY_MOTOR ? "its own id (CubeMars AK V1.x)"
                                                             : "the master id (bgkatz firmware)",
                        c.reply_id == HRL_CAN_REPLY_AUTO ? "auto: learnt at the probe" : "as configured");
            }
        for (int j = 0; j < c.motors; j++)
            if (a->d.m[j].temp_unmonitored && !said_temp[j]) {
                said_temp[j] = true;
                hrl_warn(PROG, "motor%d (id %d) replies in 6 bytes: its temperature and error code are "
                               "NOT monitored (temp_max_c does not act; CAN_STATUS motor_temp is NaN)",
                         j, c.motor[j].id);
            }
        if (a->d.fault_seq != said_fault) { /* each fault's account, verbose or not */
            said_fault = a->d.fault_seq;
            fprintf(stderr, "%s: FAULT: %s\n", PROG, a->d.fault_text);
        }
        if (a->d.state != last_state || a->d.wd != last_wd) {
            if (verbose)
                fprintf(stderr, "%s: %s, watchdog %s%s%s\n", PROG, hrl_can_state_name(a->d.state),
                        hrl_can_wd_name(a->d.wd), a->d.state == HRL_CAN_STATUS_T_STATE_FAULT ? ": " : "",
                        a->d.state == HRL_CAN_STATUS_T_STATE_FAULT ? hrl_can_fault_name(a->d.fault_cause) : "");
            last_state = a->d.state;
            last_wd = a->d.wd;
            publish_status(a, now);
        }
        if (now >= next_status) {
            publish_status(a, now);
            next_status += status_every;
            if (next_status < now) next_status = now + status_every;
        }
        int64_t wait = next - now;
        struct timespec ts = {0, 0};
        if (wait > 0) ts = (struct timespec){.tv_sec = wait / 1000000, .tv_nsec = (wait % 1000000) * 1000};
        struct pollfd p[2] = {{.fd = a->tp.fd, .events = POLLIN}, {.fd = lcm_fd, .events = POLLIN}};
        int r = ppoll(p, 2, &ts, NULL);
        if (r < 0 && errno != EINTR) {
            hrl_warn(PROG, "poll: %s", strerror(errno));
            rc = 1;
            break;
        }
        if (r > 0 && (p[0].revents & (POLLIN | POLLERR | POLLHUP)) && receive(a) < 0) {
            hrl_warn(PROG, "CAN receive on %s: %s", c.ifname, errno ? strerror(errno) : "peer closed");
            rc = 1;
            break;
        }
        if (r > 0 && (p[1].revents & POLLIN) && lcm_handle_timeout(a->lcm, 0) < 0) {
            hrl_warn(PROG, "LCM receive failed");
            rc = 1;
            break;
        }
        now = hrl_now_us();
        if (a->d.link_down && now >= next_link) { /* no RESTARTED comes after a down/up: look */
            next_link = now + 100000;
            if (hrl_can_tp_link_up(&a->tp, c.ifname) == 1) {
                hrl_can_on_link(&a->d, true, now);
                fprintf(stderr, "%s: CAN interface %s is up again: motors told to leave motor mode, "
                                "%s\n", PROG, c.ifname,
                        a->d.estop ? "probing, then holding for CLEAR (e-stop)" : "waiting for CLEAR");
            }
        }
        if (now >= next) {
            hrl_can_tick(&a->d, now);
            next += period;
            /* late by a whole period or more: skip the missed ones rather than burst through them
             * (the driver's timeouts count time, so nothing is lost) */
            if (next <= now) next = now + period;
        }
    }

    /* zero torque, then exit motor mode; give the motors a moment to answer the last frames */
    hrl_can_shutdown(&a->d);
    flush(a);
    int64_t until = hrl_now_us() + 20000;
    while (hrl_now_us() < until) {
        struct pollfd p = {.fd = a->tp.fd, .events = POLLIN};
        if (poll(&p, 1, 2) > 0 && receive(a) < 0) break;
    }
    publish_status(a, hrl_now_us());
    hrl_can_status_t s;
    hrl_can_status(&a->d, &s, hrl_now_us());
    printf("%s: frames tx %lld rx %lld bad %lld, error frames %lld, bus-off %d, rejected %lld "
           "(of another session %lld), tx dropped %lld, send errors %lld, lost replies %lld/%lld%s%s\n",
           PROG, (long long)s.frames_tx, (long long)s.frames_rx, (long long)s.frames_bad,
           (long long)s.error_frames, (int)s.bus_off_count, (long long)s.rejected,
           (long long)a->d.rejected_session,
           (long long)a->d.tx_dropped, (long long)a->send_errors, (long long)s.lost_replies[0],
           (long long)s.lost_replies[1], a->send_errors ? ", last: " : "",
           a->send_errors ? strerror(a->last_errno) : "");
    lcm_unsubscribe(a->lcm, s_cmd);
    lcm_unsubscribe(a->lcm, s_op);
    hrl_lcm_safe_flush();
    lcm_destroy(a->lcm);
    hrl_can_tp_close(&a->tp);
    hrl_cfg_free(cfg);
    return rc;
}
