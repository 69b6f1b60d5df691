/* hrl-can-probe: the bring-up tool. Sends "exit motor mode" (FD, harmless to a disabled motor) to
 * each id of a range and reports who answers: the reply id convention, the reply length, position,
 * velocity, torque, temperature and error code. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/proc.h"
#include "drivers/can_driver.h"
#include "drivers/can_probe.h"
#include "drivers/can_transport.h"

static const char *PROG = "hrl-can-probe";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-can-probe [-c FILE] [-i IF] [--ids A-B] [--wait-ms N]\n"
            "Bring-up: sends FD (exit motor mode) to each id A..B (default 1-16) in turn and reports\n"
            "each answer: the id it came on ([can] master_id: the bgkatz firmware; the motor's own id:\n"
            "CubeMars AK V1.x MIT mode), its length (6 bytes, or 8 with temperature and error code),\n"
            "position, velocity and torque (decoded with the ranges of the [motorN] of that id, else\n"
            "[motor0]'s), temperature and error code. Ids that say nothing within --wait-ms (default\n"
            "20) are listed as silent.\n"
            "FD takes a motor out of motor mode: do not run it while hrl-can drives the motors.\n"
            "\n"
            "Options:\n"
            "  -h, --help        this text\n" HRL_CLI_USAGE HRL_CFG_USAGE
            "  -i, --interface IF  SocketCAN interface or unix:PATH (default: [can] interface)\n"
            "      --ids A-B     the id range to probe (1..2047)\n"
            "      --wait-ms N   how long to wait for each answer\n"
            "Exit status: 0 when at least one motor answered, 3 when none did, 1 on bad input or a bus\n"
            "failure, " HRL_CLI_EXIT_USAGE ".\n");
}

int main(int argc, char **argv)
{
    enum { OPT_IDS = 2000, OPT_WAIT };
    static const struct option longopts[] = {{"help", no_argument, NULL, 'h'}, HRL_CFG_LONG_OPTIONS,
                                             HRL_CLI_LONG_OPTIONS,
                                             {"interface", required_argument, NULL, 'i'},
                                             {"ids", required_argument, NULL, OPT_IDS},
                                             {"wait-ms", required_argument, NULL, OPT_WAIT},
                                             {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *if_cli = NULL;
    int lo = 1, hi = 16, wait_ms = 20, print_config = 0, opt;
    while ((opt = hrl_cli_getopt(PROG, argc, argv, "hc:i:", longopts)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'h': usage(stdout); return 0;
        case 'i': if_cli = optarg; break;
        case OPT_IDS: {
            char a[24], b[24];
            long l, h;
            const char *dash = strchr(optarg, '-');
            if (!dash || dash == optarg || (size_t)(dash - optarg) >= sizeof a || strlen(dash + 1) >= sizeof b)
                hrl_cli_usage_error(PROG, "--ids '%.40s': expected A-B within 1-2047", optarg);
            snprintf(a, sizeof a, "%.*s", (int)(dash - optarg), optarg);
            snprintf(b, sizeof b, "%s", dash + 1);
            if (hrl_parse_integer(a, &l) < 0 || hrl_parse_integer(b, &h) < 0 || l < 1 || h > 0x7FF || l > h)
                hrl_cli_usage_error(PROG, "--ids '%.40s': expected A-B within 1-2047", optarg);
            lo = (int)l, hi = (int)h;
            break;
        }
        case OPT_WAIT: wait_ms = (int)hrl_cli_integer(PROG, "--wait-ms", optarg, 1, 10000); break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(PROG, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(PROG, "unexpected argument '%s'", argv[optind]);
    if (if_cli) {
        char a[200];
        snprintf(a, sizeof a, "can.interface=%s", if_cli);
        if (hrl_cfg_set_as(cfg, a, "--interface") < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    }
    hrl_can_cfg_t c;
    char err[512];
    if (hrl_can_cfg_read(&c, cfg, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;

    hrl_can_tp_t tp;
    /* no filter: every standard data frame (ids == NULL) */
    if (hrl_can_tp_open_spec(&tp, c.ifname, NULL, 0, 0, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    int found = 0;
    for (int id = lo; id <= hi; id++) {
        if (id == c.master_id) continue;
        const hrl_mit_range_t *r = &c.motor[0].range;
        const char *sec = "motor0";
        for (int j = 0; j < HRL_CAN_MOTORS; j++)
            if (c.motor[j].id == id) r = &c.motor[j].range, sec = j ? "motor1" : "motor0";
        struct can_frame f = {.can_id = (canid_t)id, .can_dlc = 8};
        hrl_mit_encode_special(HRL_MIT_EXIT, f.data);
        if (hrl_can_tp_send(&tp, &f) != 1) hrl_die(PROG, "send to id %d on %s: %s", id, c.ifname, strerror(errno));
        int64_t until = hrl_now_us() + (int64_t)wait_ms * 1000;
        bool answered = false;
        while (!answered && hrl_now_us() < until) {
            struct pollfd p = {.fd = tp.fd, .events = POLLIN};
            int left = (int)((until - hrl_now_us()) / 1000) + 1;
            if (poll(&p, 1, left) <= 0) continue;
            int g;
            while (!answered && (g = hrl_can_tp_recv(&tp, &f)) == 1) {
                hrl_can_probe_t q;
                if (!hrl_can_probe_match(&f, id, c.master_id, r, &q)) continue;
                answered = true;
                found++;
                char temp[48] = "no temperature (6-byte reply: unmonitored)";
                if (q.dlc == 8)
                    snprintf(temp, sizeof temp, "%.0f deg C, error %d (%s)", q.temp_c, q.error,
                             hrl_mit_error_name(q.error));
                printf("id %d: replies on %s, %d bytes, p %.4f rad v %.3f rad/s t %.3f N m (ranges of "
                       "[%s]), %s\n",
                       id, q.reply_id == HRL_CAN_REPLY_MASTER ? "the master id (bgkatz: reply_id master)"
                                                             : "its own id (CubeMars AK V1.x: reply_id motor)",
                       q.dlc, q.p, q.v, q.t, sec, temp);
            }
            if (g < 0) hrl_die(PROG, "receive on %s: %s", c.ifname, errno ? strerror(errno) : "peer closed");
        }
        if (!answered) printf("id %d: silent within %d ms\n", id, wait_ms);
    }
    printf("%s: %d motor(s) answered of ids %d-%d on %s\n", PROG, found, lo, hi, c.ifname);
    hrl_can_tp_close(&tp);
    hrl_cfg_free(cfg);
    return found ? 0 : 3;
}
