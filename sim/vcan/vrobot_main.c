/* hrl-vrobot: the virtual CAN robot process. The ODE sim (sim/) behind the MIT motor and pitch-sensor
 * protocol (sim/vcan) on a CAN interface of its own, or on a unix seqpacket socket where the kernel
 * has no CAN. One sim step per bus cycle, so the stack runs the CAN path without hardware. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/lcm_safe.h"
#include "common/proc.h"
#include "drivers/can_transport.h"
#include "sim/sim.h"
#include "sim/vcan/vcan.h"
#include "hrl_can_status_t.h"
#include "hrl_operator_t.h"
#include "hrl_trial_t.h"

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
            "  -h, --help             this text\n" HRL_CLI_USAGE HRL_CFG_USAGE
            "  -i, --interface IF     SocketCAN interface, or unix:PATH to listen on a seqpacket\n"
            "                         socket hrl-can connects to (default: [vrobot] interface, can1)\n"
            "      --truth CHANNEL    also publish the sim's exact state as robot_state_t on this LCM\n"
            "                         channel after every step (for the tests; off by default)\n"
            "      --lcm URL          LCM URL for --truth (default: [lcm] url, $LCM_DEFAULT_URL, %s)\n"
            "      --control FIFO     test-only fault injection at run time: reads command lines from\n"
            "                         this FIFO (made if missing): 'motor J silent 0|1', 'motor J error\n"
            "                         CODE' (the 8-byte reply's error code, 0 clears), 'motor J short\n"
            "                         0|1' (5-byte replies), 'motor J drop N' (the next N\n"
            "                         replies lost), 'motor J reset 1' (a brown-out), 'pitch silent 0|1', 'rate silent 0|1'\n"
            "                         ([pitch] rate_id: the rate's own frame), 'temp DEG_C'; J = 0 hip,\n"
            "                         1 knee; 'turn J DEG' (the operator's hand turns joint J by DEG\n"
            "                         over place_s and holds it there: hrl-can-probe measure's test).\n"
            "                         Each applied line is echoed on stderr with its wall time.\n"
            "      --auto-place       the bench operator of an unattended run: after each trial's\n"
            "                         TRIAL END, wait [vrobot] place_delay_s, place the robot, let it\n"
            "                         settle_s, then publish OPERATOR START (origin hrl-vrobot:auto-\n"
            "                         place), the first one as soon as hrl-can is running (it arms a\n"
            "                         disarmed hrl-can with one CLEAR at the start); never while\n"
            "                         an e-stop is latched or after TRIAL DONE (needs LCM: --lcm)\n"
            "      --auto-clear       with --auto-place, for unattended demos of the virtual robot\n"
            "                         only: a FAULT of hrl-can (never an e-stop) is cleared after 1 s\n"
            "                         with OPERATOR CLEAR, as the bench operator would after a look;\n"
            "                         each one is said on stderr and counted at exit\n"
            "  -v, --verbose          a line on stderr when a peer connects or leaves, and at exit\n"
            "\n"
            "The operator's act, on the --control FIFO: 'place' puts the robot back lying at rest at\n"
            "start_deg over [vrobot] place_s along a smooth path (the motors as they were: their modes,\n"
            "commands and zeros are untouched).\n"
            "As the MIT firmware, each motor packs its reply before the new command acts; the pitch\n"
            "sensor reports the sim's pitch and gyro channels ([sensors]: noise, delay), the motors\n"
            "their encoders. The model is any robot config: -c config/vrobot.ini -c\n"
            "config/experiments/hardware-model.ini for Section 4's.\n"
            "\n"
            "Config sections: [vrobot] (interface, start_deg (default: [robot] lying_deg, the\n"
            "planner's start posture), can_timeout_us, extended_reply, reply_id (master: replies on [can]\n"
            "master_id, as the bgkatz firmware; motor: on the motor's own id, as CubeMars AK V1.x),\n"
            "temp_c, pitch_idle_us, place_s,\n"
            "place_delay_s, settle_s), the bus as hrl-can reads it ([can] master_id, [motor0],\n"
            "[motor1], [pitch]), and the sim's [robot], [sim], [sensors]; see config/vrobot.ini.\n"
            "SIGINT/SIGTERM: exit.\n"
            "Exit status: 0 after a signal, 1 on bad input or a bus failure, " HRL_CLI_EXIT_USAGE ".\n",
            HRL_LCM_DEFAULT_URL);
}

/* The --control FIFO: opened read-write, so it never reports end-of-file while no writer has it
 * open (a poll loop would spin on POLLHUP otherwise); lines may arrive in pieces. */
typedef struct {
    int fd;
    char line[256];
    size_t len;
} control_t;

static int turn_start(void *plant, const char *line, char *err, size_t errlen);

static void control_read(control_t *c, hrl_vcan_t *v, void *plant)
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
        int tr = turn_start(plant, c->line, err, sizeof err);
        if (tr < 0 || (tr == 0 && hrl_vcan_control(v, c->line, err, sizeof err) < 0))
            hrl_warn(PROG, "%s", err);
        else
            fprintf(stderr, "%s: control at %lld.%06lld: %s\n", PROG, (long long)(t / 1000000),
                    (long long)(t % 1000000), c->line);
    }
}

/* The plant: the ODE sim, read as the robot's sensors are. The pitch sensor reports the sim's
 * pitch and gyro channels ([sensors] pitch_* and gyro_*: noise, delay); the motors their own
 * encoders, exact here (the MIT codec quantises them, and hrl-can differentiates the rates).
 * `place` is the operator's act: over place_s the robot is moved back to start_deg along a smooth
 * path (hands, not a teleport: positions stay continuous for the encoders), then left at rest. */
typedef struct {
    hrl_sim_t *sim;
    double th[3], thd[3];
    double start[3];           /* rad: lying, start_deg */
    double from[3];            /* rad: where a placing began */
    int place_steps, place_left;
    /* the operator's hand turning one joint (control 'turn J DEG'), in wall time: it moves the
     * joint whether or not the motors step the plant (disabled motors do not) */
    int turn_joint;            /* -1: none */
    double turn_from[3], turn_by;
    int64_t turn_t0;
} plant_t;

static void plant_cache(plant_t *p)
{
    hrl_sim_truth_t t;
    hrl_sim_truth(p->sim, &t);
    hrl_robot_state_t sensed;
    memset(&sensed, 0, sizeof sensed);
    hrl_sim_read(p->sim, &sensed);
    memcpy(p->th, t.theta, sizeof p->th);
    memcpy(p->thd, t.theta_dot, sizeof p->thd);
    p->th[0] = sensed.theta[0];
    p->thd[0] = sensed.theta_dot[0];
}

static int plant_step(void *c, const double tau[2])
{
    plant_t *p = c;
    if (p->place_left > 0) {
        /* s(f) = (1 - cos(pi f)) / 2: from rest to rest */
        p->place_left--;
        double f = 1.0 - (double)p->place_left / p->place_steps;
        double ds = 0.5 * M_PI * sin(M_PI * f) / (p->place_steps * 0.001);
        double th[3], thd[3];
        for (int i = 0; i < 3; i++) {
            double d = p->start[i] - p->from[i];
            th[i] = p->from[i] + d * 0.5 * (1.0 - cos(M_PI * f));
            thd[i] = p->place_left ? d * ds : 0.0;
        }
        hrl_sim_reset(p->sim, th, thd);
        plant_cache(p);
        return 0;
    }
    int r = hrl_sim_step(p->sim, tau);
    plant_cache(p);
    return r;
}

static int plant_place(void *c)
{
    plant_t *p = c;
    hrl_sim_truth_t t;
    hrl_sim_truth(p->sim, &t);
    memcpy(p->from, t.theta, sizeof p->from);
    p->place_left = p->place_steps;
    return 0;
}

/* 'turn J DEG': 1 started, 0 not a turn line, -1 a bad one (err). */
static int turn_start(void *c, const char *line, char *err, size_t errlen)
{
    plant_t *p = c;
    int j, n = 0;
    double deg;
    if (strncmp(line, "turn", 4)) return 0;
    if (sscanf(line, "turn %d %lf %n", &j, &deg, &n) != 2 || line[n] || j < 0 || j > 1 || !isfinite(deg) ||
        fabs(deg) > 360) {
        snprintf(err, errlen, "control '%s': want 'turn J DEG' (J = 0 hip, 1 knee; |DEG| <= 360)", line);
        return -1;
    }
    hrl_sim_truth_t t;
    hrl_sim_truth(p->sim, &t);
    memcpy(p->turn_from, t.theta, sizeof p->turn_from);
    p->turn_joint = j;
    p->turn_by = deg * HRL_DEG;
    p->turn_t0 = hrl_now_us();
    return 1;
}

/* Called every loop: the hand's smooth path (rest to rest over place_s), then held there. */
static void turn_poll(plant_t *p, int64_t now)
{
    if (p->turn_joint < 0) return;
    double f = (now - p->turn_t0) / (p->place_steps * 1000.0);
    if (f > 1.0) f = 1.0;
    double th[3], thd[3] = {0, 0, 0};
    memcpy(th, p->turn_from, sizeof th);
    th[1 + p->turn_joint] += p->turn_by * 0.5 * (1.0 - cos(M_PI * f));
    hrl_sim_reset(p->sim, th, thd);
    plant_cache(p);
    if (f >= 1.0) { /* there; the plant goes on from rest */
        fprintf(stderr, "%s: turn of joint %d by %.2f deg done\n", PROG, p->turn_joint, p->turn_by / HRL_DEG);
        p->turn_joint = -1;
    }
}

/* --auto-place: the bench operator of an unattended run. After each trial's END it waits
 * place_delay_s, places the robot (place_s), lets it settle (settle_s), and then, as the operator
 * would, sends OPERATOR START, unless the e-stop is latched, the run is over or hrl-can is not
 * running. A START that no TRIAL START follows within 2 s is sent again. */
typedef struct {
    bool on;
    bool clear_faults;  /* --auto-clear: a fault of hrl-can (never an e-stop) is cleared too */
    lcm_t *lcm;
    double delay_s, settle_s;
    int64_t place_at, start_at, resend_at; /* us, 0: nothing due */
    int32_t seq, trial_started;
    bool estop, done, can_running, can_fault, can_held, armed, in_trial;
    int64_t places, starts, clears, clear_at;
} autop_t;

static autop_t AP;

static void ap_on_trial(const lcm_recv_buf_t *rb, const char *ch, const hrl_trial_t *t, void *u)
{
    (void)rb, (void)ch, (void)u;
    int64_t now = hrl_now_us();
    if (t->phase == HRL_TRIAL_T_PHASE_START) {
        AP.in_trial = true;
        AP.trial_started = t->trial;
        AP.start_at = AP.resend_at = 0;
    } else if (t->phase == HRL_TRIAL_T_PHASE_END && AP.in_trial) {
        AP.in_trial = false;
        AP.place_at = now + (int64_t)(AP.delay_s * 1e6);
    } else if (t->phase == HRL_TRIAL_T_PHASE_DONE) {
        AP.done = true;
        AP.place_at = AP.start_at = AP.resend_at = 0;
    }
}

static void ap_on_operator(const lcm_recv_buf_t *rb, const char *ch, const hrl_operator_t *o, void *u)
{
    (void)rb, (void)ch, (void)u;
    if (o->command == HRL_OPERATOR_T_CMD_ESTOP) AP.estop = true;
    if (o->command == HRL_OPERATOR_T_CMD_CLEAR) AP.estop = false;
}

static void ap_on_can(const lcm_recv_buf_t *rb, const char *ch, const hrl_can_status_t *s, void *u)
{
    (void)rb, (void)ch, (void)u;
    AP.can_running = s->state == HRL_CAN_STATUS_T_STATE_RUNNING;
    AP.can_fault = s->state == HRL_CAN_STATUS_T_STATE_FAULT;
    AP.can_held = s->state == HRL_CAN_STATUS_T_STATE_ESTOP;
}

static void ap_send(int8_t command)
{
    hrl_operator_t o;
    memset(&o, 0, sizeof o);
    o.utime = hrl_wall_us();
    o.seq = ++AP.seq;
    o.command = command;
    char origin[64];
    snprintf(origin, sizeof origin, "hrl-vrobot:auto-place:%d", (int)getpid());
    o.origin = origin;
    hrl_operator_t_publish(AP.lcm, "OPERATOR", &o);
}

/* Called every loop: the placing and the start, when due. */
static void ap_poll(hrl_vcan_t *v, plant_t *plant, int64_t now)
{
    if (!AP.on || AP.done) return;
    /* hrl-can starts disarmed, held as under an e-stop until the operator's CLEAR: the bench
     * operator gives it once, at the start (never after an OPERATOR ESTOP: only a person lifts that) */
    if (!AP.armed && AP.can_held && !AP.estop) {
        fprintf(stderr, "%s: auto-place: arming hrl-can (CLEAR), as the operator does after starting the stack\n", PROG);
        ap_send(HRL_OPERATOR_T_CMD_CLEAR);
        AP.armed = true;
    }
    if (AP.place_at && now >= AP.place_at) {
        AP.place_at = 0;
        char err[128];
        if (hrl_vcan_control(v, "place", err, sizeof err) == 0) AP.places++;
        AP.start_at = now + (int64_t)((plant->place_steps * 0.001 + AP.settle_s) * 1e6);
    }
    int64_t due = AP.start_at ? AP.start_at : AP.resend_at;
    /* --auto-clear: hrl-can in a fault (a motor silent on a loaded machine, say) is cleared after 1 s,
     * as the bench operator would after a look; never an e-stop, which only a person lifts */
    if (AP.clear_faults && AP.can_fault && !AP.estop && !AP.in_trial) {
        if (!AP.clear_at) AP.clear_at = now + 1000000;
        if (now >= AP.clear_at) {
            fprintf(stderr, "%s: auto-place: hrl-can is in a fault: sending CLEAR (--auto-clear)\n", PROG);
            ap_send(HRL_OPERATOR_T_CMD_CLEAR);
            AP.clears++;
            AP.clear_at = now + 3000000; /* again if it stays in the fault */
            if (!AP.start_at) AP.start_at = now; /* and the next trial once it runs */
        }
    } else {
        AP.clear_at = 0;
    }
    if (due && now >= due && !AP.in_trial && !AP.estop && AP.can_running && plant->place_left == 0) {
        ap_send(HRL_OPERATOR_T_CMD_START);
        AP.starts++;
        AP.start_at = 0;
        AP.resend_at = now + 2000000;
    }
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
    enum { OPT_LCM = 2000, OPT_TRUTH, OPT_CONTROL, OPT_AUTO, OPT_CLEAR };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'}, HRL_CFG_LONG_OPTIONS, HRL_CLI_LONG_OPTIONS,
        {"interface", required_argument, NULL, 'i'},
        {"truth", required_argument, NULL, OPT_TRUTH},
        {"lcm", required_argument, NULL, OPT_LCM},
        {"control", required_argument, NULL, OPT_CONTROL},
        {"auto-place", no_argument, NULL, OPT_AUTO},
        {"auto-clear", no_argument, NULL, OPT_CLEAR},
        {"verbose", no_argument, NULL, 'v'},
        {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *if_cli = NULL, *truth = NULL, *lcm_cli = NULL, *control = NULL;
    int verbose = 0, print_config = 0, opt;
    while ((opt = hrl_cli_getopt(PROG, argc, argv, "hc:i:v", longopts)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'h': usage(stdout); return 0;
        case 'i': if_cli = optarg; break;
        case OPT_TRUTH: truth = optarg; break;
        case OPT_LCM: lcm_cli = optarg; break;
        case OPT_CONTROL: control = optarg; break;
        case OPT_AUTO: AP.on = true; break;
        case OPT_CLEAR: AP.clear_faults = true; break;
        case 'v': verbose = 1; break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(PROG, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(PROG, "unexpected argument '%s'", argv[optind]);
    if (AP.clear_faults && !AP.on) hrl_cli_usage_error(PROG, "--auto-clear goes with --auto-place");
    if (if_cli) {
        char a[300];
        snprintf(a, sizeof a, "vrobot.interface=%s", if_cli);
        if (hrl_cfg_set_as(cfg, a, "--interface") < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    }

    char err[512];
    hrl_vcan_params_t vp;
    if (hrl_vcan_params_read(&vp, cfg, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    const char *ifname = hrl_cfg_string(cfg, "vrobot", "interface", "can1");
    hrl_sim_params_t sp;
    if (hrl_sim_params_from_config(&sp, cfg) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    /* lying, as every trial starts: the model's [robot] lying_deg, the planner's start posture */
    double start_deg[3];
    for (int i = 0; i < 3; i++) start_deg[i] = sp.robot.lying[i] / HRL_DEG;
    if (hrl_cfg_doubles(cfg, "vrobot", "start_deg", start_deg, 3, start_deg, 3) != 3 && !hrl_cfg_error(cfg))
        hrl_die(PROG, "vrobot.start_deg: expected 3 values (theta0, theta1, theta2 in deg)");
    double place_s = hrl_cfg_double(cfg, "vrobot", "place_s", 0.5, 0.001, 60.0);
    AP.delay_s = hrl_cfg_double(cfg, "vrobot", "place_delay_s", 0.5, 0.0, 60.0);
    AP.settle_s = hrl_cfg_double(cfg, "vrobot", "settle_s", 0.5, 0.0, 60.0);
    const char *url = truth || AP.on ? hrl_cli_lcm_url(PROG, cfg, lcm_cli) : NULL;
    static const char *const owned[] = {"vrobot", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;

    plant_t plant = {.sim = hrl_sim_new(&sp), .place_steps = (int)lround(place_s * 1000), .turn_joint = -1};
    if (!plant.sim) hrl_die(PROG, "cannot set up the ODE simulation");
    double zero[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++) plant.start[i] = start_deg[i] * HRL_DEG;
    hrl_sim_reset(plant.sim, plant.start, zero);
    plant_cache(&plant);

    lcm_t *lcm = NULL;
    if (url && !(lcm = lcm_create(url))) hrl_die(PROG, "cannot open LCM at %s", url);
    if (AP.on) {
        AP.lcm = lcm;
        if (!hrl_subscribe_trial(lcm, "TRIAL", ap_on_trial, NULL) ||
            !hrl_subscribe_operator(lcm, "OPERATOR", ap_on_operator, NULL) ||
            !hrl_subscribe_can_status(lcm, "CAN_STATUS", ap_on_can, NULL))
            hrl_die(PROG, "LCM subscribe failed");
        AP.start_at = 1; /* the first trial: as soon as hrl-can is running */
    }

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
    hrl_cli_banner(PROG);
    if (lcm) hrl_cli_publish_version(lcm, PROG);
    hrl_vcan_init(&V, &vp, (hrl_vcan_plant_t){&plant, plant_step, plant_read, plant_place}, hrl_now_us());
    int64_t steps_seen = 0, send_fail = 0, seq = 0;
    int rc = 0;
    uint8_t buf[512];

    while (hrl_running) {
        struct pollfd p[4];
        int n = 0;
        if (ctl.fd >= 0) p[n++] = (struct pollfd){.fd = ctl.fd, .events = POLLIN};
        int lcm_i = -1;
        if (AP.on) {
            lcm_i = n;
            p[n++] = (struct pollfd){.fd = lcm_get_fileno(lcm), .events = POLLIN};
        }
        if (tp.fd >= 0) p[n++] = (struct pollfd){.fd = tp.fd, .events = POLLIN};
        if (listen_fd >= 0 && tp.fd < 0) p[n++] = (struct pollfd){.fd = listen_fd, .events = POLLIN};
        int r = poll(p, (nfds_t)n, 1);
        if (r < 0 && errno != EINTR) {
            hrl_warn(PROG, "poll: %s", strerror(errno));
            rc = 1;
            break;
        }
        int64_t now = hrl_now_us();
        if (ctl.fd >= 0 && r > 0 && (p[0].revents & POLLIN)) control_read(&ctl, &V, &plant);
        if (lcm_i >= 0 && r > 0 && (p[lcm_i].revents & POLLIN) && lcm_handle_timeout(lcm, 0) < 0) {
            hrl_warn(PROG, "LCM receive failed");
            rc = 1;
            break;
        }
        ap_poll(&V, &plant, now);
        turn_poll(&plant, now);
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
        if (truth && V.steps != steps_seen) {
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
    if (AP.on || V.placed)
        fprintf(stderr, "%s: placed %lld times, auto-place sent %lld starts and %lld clears\n", PROG,
                (long long)V.placed, (long long)AP.starts, (long long)AP.clears);
    hrl_can_tp_close(&tp);
    if (ctl.fd >= 0) close(ctl.fd);
    if (made_fifo) unlink(control);
    if (listen_fd >= 0) {
        close(listen_fd);
        unlink(ifname + 5);
    }
    hrl_lcm_safe_flush();
    if (lcm) lcm_destroy(lcm);
    hrl_sim_free(plant.sim);
    hrl_cfg_free(cfg);
    return rc;
}
