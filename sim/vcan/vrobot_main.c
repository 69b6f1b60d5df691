/* hrl-vrobot: the virtual CAN robot process. The ODE sim (sim/) behind the MIT motor and pitch-sensor
 * protocol (sim/vcan) on a CAN interface of its own, or on a unix seqpacket socket where the kernel
 * has no CAN. One sim step per bus cycle, so the stack runs the CAN path without hardware. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/config.h"
#include "common/proc.h"
#include "drivers/can_transport.h"
#include "sim/sim.h"
#include "sim/vcan/vcan.h"

static const char *PROG = "hrl-vrobot";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-vrobot [OPTIONS]\n"
            "The simulated robot behind the CAN protocol of the real one: two MIT-mode motors\n"
            "([motor0] hip, [motor1] knee: they apply kp (p_des - p) + kd (v_des - v) + t_ff clamped\n"
            "to their torque range, answer every frame, enter/exit motor mode on FC/FD, zero on FE\n"
            "while disabled, and zero their command after [vrobot] can_timeout_us without one) and\n"
            "the pitch sensor ([pitch] frame after every step, and every [vrobot] pitch_idle_us\n"
            "otherwise). The ODE sim steps 1 ms when every motor in motor mode has a new command.\n"
            "\n"
            "Options:\n"
            "  -h, --help             this text\n" HRL_CFG_USAGE
            "  -i, --interface IF     SocketCAN interface, or unix:PATH to listen on a seqpacket\n"
            "                         socket hrl-can connects to (default: [vrobot] interface, can1)\n"
            "      --truth CHANNEL    also publish the sim's exact state as robot_state_t on this LCM\n"
            "                         channel after every step (for the tests; off by default)\n"
            "      --lcm URL          LCM URL for --truth (default: [lcm] url, $LCM_DEFAULT_URL, %s)\n"
            "      --control FIFO     test-only fault injection at run time: reads command lines from\n"
            "                         this FIFO (made if missing): 'motor J silent 0|1', 'motor J error\n"
            "                         CODE' (the 8-byte reply's error code, 0 clears), 'motor J short\n"
            "                         0|1' (5-byte replies), 'pitch silent 0|1', 'temp DEG_C'; J = 0 hip,\n"
            "                         1 knee. Each applied line is echoed on stderr with its wall time.\n"
            "  -v, --verbose          a line on stderr when a peer connects or leaves, and at exit\n"
            "\n"
            "Config sections: [vrobot] (interface, start_deg, can_timeout_us, extended_reply, temp_c,\n"
            "pitch_idle_us), the bus as hrl-can reads it ([can] master_id, [motor0], [motor1],\n"
            "[pitch]), and the sim's [robot], [sim], [sensors]; see config/vrobot.ini.\n"
            "SIGINT/SIGTERM: exit. Exit status: 0 after a signal, 1 on bad input or a bus failure.\n",
            HRL_LCM_DEFAULT_URL);
}

/* The --control FIFO: opened read-write, so it never reports end-of-file while no writer has it
 * open (a poll loop would spin on POLLHUP otherwise); lines may arrive in pieces. */
typedef struct {
    int fd;
    char line[256];
    size_t len;
} control_t;

static void control_read(control_t *c, hrl_vcan_t *v)
{
    char buf[256];
    ssize_t n = read(c->fd, buf, sizeof buf);
    for (ssize_t i = 0; i < n; i++) {
        if (buf[i] != '\n') {
            if (c->len + 1 < sizeof c->line) c->line[c->len++] = buf[i];
            continue;
        }
        c->line[c->len] = 0;
        c->len = 0;
        char err[256];
        int64_t t = hrl_wall_us();
        if (hrl_vcan_control(v, c->line, err, sizeof err) < 0)
            hrl_warn(PROG, "%s", err);
        else
            fprintf(stderr, "%s: control at %lld.%06lld: %s\n", PROG, (long long)(t / 1000000),
                    (long long)(t % 1000000), c->line);
    }
}

typedef struct {
    hrl_sim_t *sim;
    double th[3], thd[3];
} plant_t;

static void plant_cache(plant_t *p)
{
    hrl_sim_truth_t t;
    hrl_sim_truth(p->sim, &t);
    memcpy(p->th, t.theta, sizeof p->th);
    memcpy(p->thd, t.theta_dot, sizeof p->thd);
}

static int plant_step(void *c, const double tau[2])
{
    plant_t *p = c;
    int r = hrl_sim_step(p->sim, tau);
    plant_cache(p);
    return r;
}

static void plant_read(void *c, double th[3], double thd[3])
{
    plant_t *p = c;
    memcpy(th, p->th, sizeof p->th);
    memcpy(thd, p->thd, sizeof p->thd);
}

static hrl_vcan_t V; /* large: static */

int main(int argc, char **argv)
{
    enum { OPT_LCM = 2000, OPT_TRUTH, OPT_CONTROL };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'}, HRL_CFG_LONG_OPTIONS,
        {"interface", required_argument, NULL, 'i'},
        {"truth", required_argument, NULL, OPT_TRUTH},
        {"lcm", required_argument, NULL, OPT_LCM},
        {"control", required_argument, NULL, OPT_CONTROL},
        {"verbose", no_argument, NULL, 'v'},
        {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *if_cli = NULL, *truth = NULL, *lcm_cli = NULL, *control = NULL;
    int verbose = 0, opt;
    while ((opt = getopt_long(argc, argv, "hc:i:v", longopts, NULL)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'h': usage(stdout); return 0;
        case 'i': if_cli = optarg; break;
        case OPT_TRUTH: truth = optarg; break;
        case OPT_LCM: lcm_cli = optarg; break;
        case OPT_CONTROL: control = optarg; break;
        case 'v': verbose = 1; break;
        default: usage(stderr); return 1;
        }
    }
    if (optind < argc) hrl_die(PROG, "unexpected argument '%s' (see -h)", argv[optind]);

    char err[512];
    hrl_vcan_params_t vp;
    if (hrl_vcan_params_read(&vp, cfg, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    const char *ifname = hrl_cfg_string(cfg, "vrobot", "interface", "can1");
    if (if_cli) ifname = if_cli;
    double start_deg[3] = {90, 0, 0};
    if (hrl_cfg_doubles(cfg, "vrobot", "start_deg", start_deg, 3, start_deg, 3) != 3 && !hrl_cfg_error(cfg))
        hrl_die(PROG, "vrobot.start_deg: expected 3 values (theta0, theta1, theta2 in deg)");
    hrl_sim_params_t sp;
    if (hrl_sim_params_from_config(&sp, cfg) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    const char *url = truth ? hrl_lcm_url(lcm_cli, hrl_cfg_string(cfg, "lcm", "url", NULL)) : NULL;
    static const char *const owned[] = {"vrobot", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));

    plant_t plant = {.sim = hrl_sim_new(&sp)};
    if (!plant.sim) hrl_die(PROG, "cannot set up the ODE simulation");
    double th0[3], zero[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++) th0[i] = start_deg[i] * HRL_DEG;
    hrl_sim_reset(plant.sim, th0, zero);
    plant_cache(&plant);

    lcm_t *lcm = NULL;
    if (truth && !(lcm = lcm_create(url))) hrl_die(PROG, "cannot open LCM at %s", url);

    /* the bus: a CAN socket hearing the motors' ids, or a unix socket waiting for hrl-can */
    hrl_can_tp_t tp = {.fd = -1};
    int listen_fd = -1;
    if (!strncmp(ifname, "unix:", 5)) {
        if (hrl_can_tp_listen_unix(&listen_fd, ifname + 5, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    } else {
        int ids[HRL_CAN_MOTORS];
        for (int j = 0; j < HRL_CAN_MOTORS; j++) ids[j] = vp.bus.motor[j].id;
        if (hrl_can_tp_open(&tp, ifname, ids, HRL_CAN_MOTORS, 0, 0, err, sizeof err) < 0)
            hrl_die(PROG, "%s", err);
    }
    control_t ctl = {.fd = -1};
    bool made_fifo = false;
    if (control) {
        struct stat st;
        if (stat(control, &st) < 0) {
            if (mkfifo(control, 0600) < 0) hrl_die(PROG, "--control %s: mkfifo: %s", control, strerror(errno));
            made_fifo = true;
        } else if (!S_ISFIFO(st.st_mode)) {
            hrl_die(PROG, "--control %s: not a FIFO", control);
        }
        ctl.fd = open(control, O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (ctl.fd < 0) hrl_die(PROG, "--control %s: %s", control, strerror(errno));
    }
    hrl_proc_signals();
    hrl_vcan_init(&V, &vp, (hrl_vcan_plant_t){&plant, plant_step, plant_read}, hrl_now_us());
    int64_t steps_seen = 0, send_fail = 0, seq = 0;
    int rc = 0;
    uint8_t buf[512];

    while (hrl_running) {
        struct pollfd p[3];
        int n = 0;
        if (ctl.fd >= 0) p[n++] = (struct pollfd){.fd = ctl.fd, .events = POLLIN};
        if (tp.fd >= 0) p[n++] = (struct pollfd){.fd = tp.fd, .events = POLLIN};
        if (listen_fd >= 0 && tp.fd < 0) p[n++] = (struct pollfd){.fd = listen_fd, .events = POLLIN};
        int r = poll(p, (nfds_t)n, 1);
        if (r < 0 && errno != EINTR) {
            hrl_warn(PROG, "poll: %s", strerror(errno));
            rc = 1;
            break;
        }
        int64_t now = hrl_now_us();
        if (ctl.fd >= 0 && r > 0 && (p[0].revents & POLLIN)) control_read(&ctl, &V);
        if (listen_fd >= 0 && tp.fd < 0) {
            if (hrl_can_tp_accept_unix(&tp, listen_fd) > 0 && verbose)
                fprintf(stderr, "%s: a driver connected\n", PROG);
            continue;
        }
        struct can_frame f;
        int got;
        /* answer each frame before reading the next: a burst must not overflow the robot's queue */
        while ((got = hrl_can_tp_recv(&tp, &f)) == 1) {
            hrl_vcan_on_frame(&V, &f, now);
            struct can_frame o;
            while (hrl_vcan_take_frame(&V, &o))
                if (hrl_can_tp_send(&tp, &o) != 1) send_fail++;
        }
        if (got < 0) {
            if (listen_fd >= 0) { /* the driver left: wait for the next one */
                if (verbose) fprintf(stderr, "%s: the driver left\n", PROG);
                hrl_can_tp_close(&tp);
                continue;
            }
            if (errno != ENETDOWN) {
                hrl_warn(PROG, "CAN receive on %s: %s", ifname, strerror(errno));
                rc = 1;
                break;
            }
        }
        hrl_vcan_poll(&V, now);
        while (hrl_vcan_take_frame(&V, &f))
            if (hrl_can_tp_send(&tp, &f) != 1) send_fail++;
        if (lcm && V.steps != steps_seen) {
            steps_seen = V.steps;
            hrl_robot_state_t s;
            memset(&s, 0, sizeof s);
            hrl_sim_read(plant.sim, &s);
            s.utime = now;
            s.tick = ++seq;
            memcpy(s.theta, plant.th, sizeof s.theta);
            memcpy(s.theta_dot, plant.thd, sizeof s.theta_dot);
            s.tau[0] = V.tau[0];
            s.tau[1] = V.tau[1];
            s.source = HRL_ROBOT_STATE_T_SOURCE_SIM;
            int len = hrl_robot_state_t_encode(buf, 0, sizeof buf, &s);
            if (len > 0) lcm_publish(lcm, truth, buf, (unsigned)len);
        }
    }
    if (verbose || rc)
        fprintf(stderr,
                "%s: steps %lld, frames rx %lld tx %lld bad %lld, queue drops %lld, motor timeouts %lld, "
                "send failures %lld\n",
                PROG, (long long)V.steps, (long long)V.frames_rx, (long long)V.frames_tx,
                (long long)V.frames_bad, (long long)V.tx_dropped, (long long)V.timeouts, (long long)send_fail);
    hrl_can_tp_close(&tp);
    if (ctl.fd >= 0) close(ctl.fd);
    if (made_fifo) unlink(control);
    if (listen_fd >= 0) {
        close(listen_fd);
        unlink(ifname + 5);
    }
    if (lcm) lcm_destroy(lcm);
    hrl_sim_free(plant.sim);
    hrl_cfg_free(cfg);
    return rc;
}
