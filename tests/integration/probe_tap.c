/* probe_tap: the bus between hrl-can-probe and hrl-vrobot for tests/integration/can_probe_*.sh. It
 * forwards the unix seqpacket records both ways and writes one line per frame, decoded with the
 * robot's own [motorN] (its true sign, gear and offset: the joint angle is the robot's, not what
 * the probe believes):
 *   > ID FC|FD|FE                   a special frame to motor ID
 *   > ID cmd P V KP KD T            a command to motor ID (motor side, its ranges)
 *   < ID reply P V T JOINT_DEG      a reply of motor ID (byte 0), and the joint's true angle
 * Nothing is judged here: the scripts read the log. Ends when the probe leaves, or on a signal. */
#include <errno.h>
#include <getopt.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common/config.h"
#include "common/proc.h"
#include "drivers/can_driver.h"
#include "drivers/can_transport.h"

static const char *PROG = "probe_tap";

static int motor_of(const hrl_can_cfg_t *c, int id)
{
    for (int j = 0; j < HRL_CAN_MOTORS; j++)
        if (c->motor[j].id == id) return j;
    return -1;
}

static void log_frame(FILE *o, const hrl_can_cfg_t *c, const struct can_frame *f, bool to_robot)
{
    if (to_robot) {
        int j = motor_of(c, (int)f->can_id);
        hrl_mit_special_t s = hrl_mit_decode_special(f->data, f->can_dlc);
        hrl_mit_cmd_t m;
        if (s != HRL_MIT_NONE)
            fprintf(o, "> %d %s\n", (int)f->can_id, s == HRL_MIT_ENTER ? "FC" : s == HRL_MIT_EXIT ? "FD" : "FE");
        else if (j >= 0 && hrl_mit_decode_cmd(&c->motor[j].range, f->data, f->can_dlc, &m) == 0)
            fprintf(o, "> %d cmd %.5f %.4f %.4f %.4f %.5f\n", (int)f->can_id, m.p, m.v, m.kp, m.kd, m.t);
        else
            fprintf(o, "> %d other %d\n", (int)f->can_id, f->can_dlc);
        return;
    }
    int j = f->can_dlc >= 6 ? motor_of(c, f->data[0]) : -1;
    hrl_mit_reply_t r;
    if (j >= 0 && (int)f->can_id != c->pitch.id && hrl_mit_decode_reply(&c->motor[j].range, f->data, f->can_dlc, &r) == 0) {
        const hrl_can_motor_cfg_t *mc = &c->motor[j];
        double joint = mc->sign * (r.p / mc->gear - mc->offset);
        fprintf(o, "< %d reply %.5f %.4f %.5f %.3f\n", r.id, r.p, r.v, r.t, joint / HRL_DEG);
    }
}

int main(int argc, char **argv)
{
    enum { OPT_LISTEN = 2000, OPT_ROBOT, OPT_LOG };
    static const struct option longopts[] = {{"help", no_argument, NULL, 'h'}, HRL_CFG_LONG_OPTIONS,
                                             {"listen", required_argument, NULL, OPT_LISTEN},
                                             {"robot", required_argument, NULL, OPT_ROBOT},
                                             {"log", required_argument, NULL, OPT_LOG},
                                             {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    const char *listen_path = NULL, *robot = NULL, *logp = NULL;
    int opt;
    while ((opt = getopt_long(argc, argv, "hc:", longopts, NULL)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'h':
            printf("Usage: probe_tap -c ROBOT-CONFIG [--set ...] --listen PATH --robot PATH --log FILE\n"
                   "Forwards frames between the probe (connects to --listen) and hrl-vrobot (listening on\n"
                   "--robot), one decoded line per frame in --log (see the source's head).\n");
            return 0;
        case OPT_LISTEN: listen_path = optarg; break;
        case OPT_ROBOT: robot = optarg; break;
        case OPT_LOG: logp = optarg; break;
        default: return 1;
        }
    }
    if (!listen_path || !robot || !logp) hrl_die(PROG, "--listen, --robot and --log are needed");
    hrl_can_cfg_t c;
    char err[512];
    if (hrl_can_cfg_read(&c, cfg, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    FILE *o = fopen(logp, "w");
    if (!o) hrl_die(PROG, "%s: %s", logp, strerror(errno));
    setvbuf(o, NULL, _IOLBF, 0);
    int lfd;
    if (hrl_can_tp_listen_unix(&lfd, listen_path, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    hrl_proc_signals();
    hrl_can_tp_t a = {.fd = -1}, b = {.fd = -1};
    while (hrl_running && a.fd < 0) {
        struct pollfd p = {.fd = lfd, .events = POLLIN};
        if (poll(&p, 1, 100) > 0 && hrl_can_tp_accept_unix(&a, lfd) < 0) hrl_die(PROG, "accept failed");
    }
    if (a.fd >= 0 && hrl_can_tp_connect_unix(&b, robot, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    while (hrl_running && a.fd >= 0) {
        struct pollfd p[2] = {{.fd = a.fd, .events = POLLIN}, {.fd = b.fd, .events = POLLIN}};
        if (poll(p, 2, 100) < 0 && errno != EINTR) break;
        struct can_frame f;
        int g, h;
        /* a peer that closes with frames unread makes the next read ECONNRESET (once) ahead of
         * the frames it sent last: read on till the end, so its last frames are logged too */
        int resets = 0;
        do {
            errno = 0;
            while ((g = hrl_can_tp_recv(&a, &f)) == 1) {
                log_frame(o, &c, &f, true);
                hrl_can_tp_send(&b, &f);
            }
        } while (g < 0 && errno == ECONNRESET && ++resets < 2);
        while ((h = hrl_can_tp_recv(&b, &f)) == 1) {
            log_frame(o, &c, &f, false);
            hrl_can_tp_send(&a, &f);
        }
        if (g < 0 || h < 0) break; /* one side left */
    }
    fclose(o);
    hrl_can_tp_close(&a);
    hrl_can_tp_close(&b);
    close(lfd);
    unlink(listen_path);
    hrl_cfg_free(cfg);
    return 0;
}
