/* hrl-report: turns a run's LCM log (a file, or live traffic such as an lcm-logplayer replay) into
 * an output folder of one CSV per channel, the derived tables and the plots of a run: learning
 * curve, sub-goals per trial, the stand-up as stick figures, joint angles with sub-goal switches. */
#include <errno.h>
#include <lcm/eventlog.h>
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
#include "common/proc.h"
#include "common/robot.h"
#include "tools/report_anim.h"
#include "tools/report_info.h"
#include "tools/report_log.h"
#include "tools/report_msg.h"
#include "tools/report_out.h"
#include "tools/report_run.h"
#include "tools/report_synth.h"

static const char *prog = "hrl-report";

static void usage(FILE *out)
{
    fprintf(out,
            "Usage: hrl-report -i LOG [-o DIR] [options]\n"
            "       hrl-report --live [-o DIR] [options]       (until Ctrl-C or --idle-exit)\n"
            "       hrl-report --compare LOG_A LOG_B\n"
            "       hrl-report --info LOG                       (what the log holds and lost)\n"
            "       hrl-report -i LOG --trial N --extract OUT   (trial N alone, as a log)\n"
            "       hrl-report --demo-log LOG [--demo-trials N] [--demo-seconds S]\n"
            "Reads every message of a run (LCM eventlog file, or live over LCM) and writes into DIR:\n"
            "  <CHANNEL>.csv       every message of that channel, one row each; the header names\n"
            "                      each field with its unit (SI as on the wire, e.g. theta1[rad])\n"
            "  trials.csv          one row per finished trial (TRIAL PHASE_END): result, perf index,\n"
            "                      and the gaps in its ROBOT_STATE ticks (states lost on the way)\n"
            "  subgoal_blocks.csv  mean sub-goals reached and success rate per block of trials\n"
            "  subgoals_avg.csv    the same as a moving mean over 21 trials, one row per trial\n"
            "  trace*.csv          the chosen trial: joint angles (deg), sub-goals, lower events\n"
            "  standup.dat, plots.gp and the plots learning_curve.png, subgoals.png,\n"
            "  standup.png (stick figures of the chosen trial with its sub-goal postures) and\n"
            "  joints.png (joint angles with the sub-goal switches; a success's stand-up)\n"
            "  standup_first.gif, standup_last.gif\n"
            "                      the first and the last successful trial's stand-up, animated\n"
            "                      at real speed (--fps frames a second, 480 x 320): the robot,\n"
            "                      its current sub-goal as a blue ghost (its number under the\n"
            "                      time), the trial number and a progress bar; up to 2 s after\n"
            "                      the last sub-goal switch, as joints.png\n"
            "  summary.txt         messages and rows per channel, trials, what was chosen, tick gaps\n"
            "Options:\n"
            "  -i, --input LOG        LCM log file to read (lcm-logger's format)\n"
            "      --live             listen on LCM instead (e.g. while lcm-logplayer replays)\n"
            "      --idle-exit S      with --live: stop S seconds after the last message (0: only\n"
            "                         on SIGINT/SIGTERM; default 0)\n"
            "      --lcm URL          LCM URL for --live (default: [lcm] url, $LCM_DEFAULT_URL,\n"
            "                         else " HRL_LCM_DEFAULT_URL ")\n"
            "  -o, --output DIR       output folder, created if needed (default: report)\n"
            "      --trial N          trial for the stick figures and joint plot (default: the\n"
            "                         last successful one, else the last trial), and for --extract\n"
            "      --every N          keep one in N rows of ROBOT_STATE and JOINT_COMMAND (1 kHz)\n"
            "                         in their CSVs ([report] every, default 10)\n"
            "      --frames N         stick figures in the strip ([report] frames, default 8)\n"
            "      --block N          trials per block for the sub-goal means ([report] block,\n"
            "                         default 50, as in the paper's figures)\n"
            "      --no-plots         write the tables and plots.gp, do not run gnuplot\n"
            "      --no-anim          do not write the animations\n"
            "      --fps N            animation frames per second, a divisor of 100 ([report] fps,\n"
            "                         default 25: 4/100 s a frame, so the GIF plays at real speed)\n"
            "      --compare A B      exit 0 if two logs hold the same channels and payloads in\n"
            "                         the same order (timestamps and LCM's own LCM_SELF_TEST probes\n"
            "                         aside), else 1 and say where: the first event that differs,\n"
            "                         and which log lacks a message (channel, trial, tick)\n"
            "      --info LOG         print what LOG holds: duration, channels with their types,\n"
            "                         counts and rates, the trials with their outcomes, and every\n"
            "                         loss by name (a gap in a trial's ROBOT_STATE ticks, a missing\n"
            "                         TRIAL PHASE_START or PHASE_END, a trial number with no\n"
            "                         message); writes nothing\n"
            "      --extract OUT      with -i LOG and --trial N: write trial N's messages (those\n"
            "                         carrying its number, and OPERATOR/CAN_STATUS between its\n"
            "                         first message and its END) to OUT, an LCM log lcm-logplayer\n"
            "                         plays; LCM_SELF_TEST probes are left out\n"
            "      --demo-log LOG     write a synthetic log (scripted motions, every message type,\n"
            "                         not a simulation) to try the tools without the stack\n"
            "      --demo-trials N    trials in the demo log (default 4; even ones succeed)\n"
            "      --demo-seconds S   seconds per demo trial (default 2)\n" HRL_CFG_USAGE HRL_CLI_USAGE
            "  -h, --help             this text\n"
            "Config: [report] every, frames, block, fps; [robot] (kinematics for the stick figures).\n"
            "A LOG that is not a whole LCM log (not a regular file, no event marker, garbage, a last\n"
            "event cut short) is refused with one line naming the byte, before anything is written;\n"
            "--info and --extract refuse it the same way.\n"
            "Exit status: 0 done (--compare: the same), 1 bad input (such a LOG), an output that could\n"
            "not be written or (--compare) logs that differ, " HRL_CLI_EXIT_USAGE ".\n");
}

typedef struct {
    hrl_report_t run;
    hrl_report_csv_t *csv;
    long events;
    long self_tests; /* LCM's own start-up probes on LCM_SELF_TEST, not part of the run */
    int write_error;
    int64_t last_rx_us;
} ctx_t;

static int on_event(void *user, const char *channel, const void *data, int len, int64_t ts)
{
    (void)ts;
    ctx_t *c = user;
    if (!strcmp(channel, "LCM_SELF_TEST")) {
        c->self_tests++;
        return !hrl_running;
    }
    c->events++;
    hrl_report_add(&c->run, data, len);
    if (hrl_report_csv_event(c->csv, channel, data, len)) c->write_error = 1;
    return c->write_error || !hrl_running;
}

static int count_only(void *user, const char *channel, const void *data, int len, int64_t ts)
{
    (void)user, (void)channel, (void)data, (void)len, (void)ts;
    return !hrl_running;
}

static void on_lcm(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    ctx_t *c = user;
    c->last_rx_us = hrl_now_us();
    on_event(user, channel, rbuf->data, (int)rbuf->data_size, rbuf->recv_utime);
}

static long parse_long(const char *s, const char *what, long min, long max)
{
    return hrl_cli_integer(prog, what, s, min, max);
}

static double parse_double(const char *s, const char *what, double min, double max)
{
    return hrl_cli_number(prog, what, s, min, max);
}

enum {
    OPT_LIVE = 2000, OPT_IDLE, OPT_LCM, OPT_TRIAL, OPT_EVERY, OPT_FRAMES, OPT_BLOCK, OPT_NOPLOTS,
    OPT_COMPARE, OPT_DEMO, OPT_DEMO_TRIALS, OPT_DEMO_SECONDS, OPT_INFO, OPT_EXTRACT, OPT_NOANIM, OPT_FPS
};

static int info_event(void *user, const char *channel, const void *data, int len, int64_t ts)
{
    hrl_info_add(user, channel, data, len, ts);
    return !hrl_running;
}

typedef struct {
    hrl_trial_filter_t f;
    lcm_eventlog_t *log;
    int failed;
} extract_t;

static int extract_event(void *user, const char *channel, const void *data, int len, int64_t ts)
{
    extract_t *x = user;
    if (!hrl_trial_filter(&x->f, channel, data, len)) return !hrl_running;
    lcm_eventlog_event_t ev = {.eventnum = x->f.kept - 1, .timestamp = ts,
                               .channellen = (int32_t)strlen(channel), .datalen = len,
                               .channel = (char *)channel, .data = (void *)data};
    if (lcm_eventlog_write_event(x->log, &ev) != 0) x->failed = 1;
    return x->failed || !hrl_running;
}

static int stride_event(void *user, const char *channel, const void *data, int len, int64_t ts)
{
    (void)channel, (void)ts;
    hrl_stride_add(user, data, len);
    return !hrl_running;
}

/* --info LOG: the report on stdout. A first pass checks the file and finds the tick stride. */
static int run_info(const char *path)
{
    char why[4600];
    hrl_stride_t st;
    hrl_stride_init(&st);
    if (hrl_log_read(path, stride_event, &st, why, sizeof why) < 0) hrl_die(prog, "%s", why);
    hrl_info_t *in = malloc(sizeof *in);
    if (!in) hrl_die(prog, "out of memory");
    hrl_info_init(in);
    in->stride = hrl_stride_get(&st);
    if (hrl_log_read(path, info_event, in, why, sizeof why) < 0) hrl_die(prog, "%s", why);
    hrl_info_finish(in);
    struct stat fs;
    hrl_info_print(in, path, stat(path, &fs) ? -1 : (int64_t)fs.st_size, stdout);
    int rc = fflush(stdout) ? 1 : 0;
    hrl_info_free(in);
    free(in);
    return rc;
}

/* -i LOG --trial N --extract OUT: written to OUT.part, renamed when whole. */
static int run_extract(const char *in, long trial, const char *out)
{
    char why[4600], part[4200];
    if (hrl_log_read(in, count_only, NULL, why, sizeof why) < 0) hrl_die(prog, "%s", why);
    struct stat a, b;
    if (!stat(in, &a) && !stat(out, &b) && a.st_dev == b.st_dev && a.st_ino == b.st_ino)
        hrl_die(prog, "--extract %s: that is the log being read", out);
    if (snprintf(part, sizeof part, "%s.part", out) >= (int)sizeof part)
        hrl_die(prog, "--extract: path too long");
    extract_t x = {.log = lcm_eventlog_create(part, "w")};
    if (!x.log) hrl_die(prog, "cannot write %s: %s", part, strerror(errno));
    hrl_trial_filter_init(&x.f, (int32_t)trial);
    long n = hrl_log_read(in, extract_event, &x, why, sizeof why);
    lcm_eventlog_destroy(x.log);
    if (n < 0 || x.failed || !x.f.entered || !hrl_running) {
        unlink(part);
        if (n < 0) hrl_die(prog, "%s", why);
        if (x.failed) hrl_die(prog, "cannot write %s: %s", part, strerror(errno));
        if (!hrl_running) hrl_die(prog, "interrupted; nothing written");
        hrl_die(prog, "trial %ld is not in %s; nothing written", trial, in);
    }
    if (rename(part, out)) {
        unlink(part);
        hrl_die(prog, "cannot write %s: %s", out, strerror(errno));
    }
    fprintf(stderr, "%s: trial %ld: %ld of %ld events -> %s%s\n", prog, trial, x.f.kept, n, out,
            x.f.ended ? "" : " (the log has no END of it)");
    return 0;
}

int main(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"input", required_argument, NULL, 'i'},
        {"output", required_argument, NULL, 'o'},
        {"live", no_argument, NULL, OPT_LIVE},
        {"idle-exit", required_argument, NULL, OPT_IDLE},
        {"lcm", required_argument, NULL, OPT_LCM},
        {"trial", required_argument, NULL, OPT_TRIAL},
        {"every", required_argument, NULL, OPT_EVERY},
        {"frames", required_argument, NULL, OPT_FRAMES},
        {"block", required_argument, NULL, OPT_BLOCK},
        {"no-plots", no_argument, NULL, OPT_NOPLOTS},
        {"no-anim", no_argument, NULL, OPT_NOANIM},
        {"fps", required_argument, NULL, OPT_FPS},
        {"compare", no_argument, NULL, OPT_COMPARE},
        {"demo-log", required_argument, NULL, OPT_DEMO},
        {"info", required_argument, NULL, OPT_INFO},
        {"extract", required_argument, NULL, OPT_EXTRACT},
        {"demo-trials", required_argument, NULL, OPT_DEMO_TRIALS},
        {"demo-seconds", required_argument, NULL, OPT_DEMO_SECONDS},
        {"help", no_argument, NULL, 'h'},
        HRL_CFG_LONG_OPTIONS,
        HRL_CLI_LONG_OPTIONS,
        {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(prog, "out of memory");
    const char *input = NULL, *outdir = "report", *lcm_cli = NULL, *demo = NULL, *info = NULL,
               *extract = NULL;
    int live = 0, compare = 0, plots = 1, anim = 1, print_config = 0;
    double idle_s = 0;
    long trial = 0, every = -1, frames = -1, block = -1, fps = -1;
    hrl_synth_opts_t synth;
    hrl_synth_defaults(&synth);
    int opt;
    while ((opt = hrl_cli_getopt(prog, argc, argv, "i:o:c:h", longopts)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'i': input = optarg; break;
        case 'o': outdir = optarg; break;
        case OPT_LIVE: live = 1; break;
        case OPT_IDLE: idle_s = parse_double(optarg, "--idle-exit", 0, 1e6); break;
        case OPT_LCM: lcm_cli = optarg; break;
        case OPT_TRIAL: trial = parse_long(optarg, "--trial", 1, INT32_MAX); break;
        case OPT_EVERY: every = parse_long(optarg, "--every", 1, 1000000); break;
        case OPT_FRAMES: frames = parse_long(optarg, "--frames", 1, 100); break;
        case OPT_BLOCK: block = parse_long(optarg, "--block", 1, 100000); break;
        case OPT_NOPLOTS: plots = 0; break;
        case OPT_NOANIM: anim = 0; break;
        case OPT_FPS: fps = parse_long(optarg, "--fps", 1, 100); break;
        case OPT_COMPARE: compare = 1; break;
        case OPT_DEMO: demo = optarg; break;
        case OPT_INFO: info = optarg; break;
        case OPT_EXTRACT: extract = optarg; break;
        case OPT_DEMO_TRIALS:
            synth.trials = (int)parse_long(optarg, "--demo-trials", 1, 100000);
            break;
        case OPT_DEMO_SECONDS:
            synth.trial_s = parse_double(optarg, "--demo-seconds", 0.05, 3600);
            break;
        case 'h': usage(stdout); return 0;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(prog, "option '%s' is not handled", argv[optind - 1]);
        }
    }

    hrl_robot_t robot;
    long cfg_every = hrl_cfg_int(cfg, "report", "every", 10, 1, 1000000);
    long cfg_frames = hrl_cfg_int(cfg, "report", "frames", 8, 1, 100);
    long cfg_block = hrl_cfg_int(cfg, "report", "block", 50, 1, 100000);
    long cfg_fps = hrl_cfg_int(cfg, "report", "fps", 25, 1, 100);
    const char *url = live ? hrl_cli_lcm_url(prog, cfg, lcm_cli) : NULL;
    static const char *const owned[] = {"report", "robot", NULL};
    if (hrl_robot_from_config(&robot, cfg) || hrl_cfg_finish(cfg, owned))
        hrl_die(prog, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;
    if (every < 0) every = cfg_every;
    if (frames < 0) frames = cfg_frames;
    if (block < 0) block = cfg_block;
    if (fps < 0) fps = cfg_fps;
    if (100 % fps) hrl_cli_usage_error(prog, "--fps %ld: not a divisor of 100 (a GIF frame lasts whole 1/100 s)", fps);

    if (compare) {
        if (argc - optind != 2) hrl_cli_usage_error(prog, "--compare needs two log files");
        char why[512];
        int rc = hrl_log_compare(argv[optind], argv[optind + 1], why, sizeof why);
        if (rc < 0) hrl_die(prog, "%s", why);
        printf("%s: %s\n", rc ? "differ" : "same", why);
        hrl_cfg_free(cfg);
        return rc ? 1 : 0;
    }
    if (optind < argc) hrl_cli_usage_error(prog, "unexpected argument '%s'", argv[optind]);
    if (info) {
        if (input || live || extract || demo)
            hrl_cli_usage_error(prog, "--info LOG takes no -i, --live, --extract or --demo-log");
        hrl_proc_signals();
        int rc = run_info(info);
        hrl_cfg_free(cfg);
        return rc;
    }
    if (extract) {
        if (!input || !trial) hrl_cli_usage_error(prog, "--extract OUT needs -i LOG and --trial N");
        hrl_proc_signals();
        int rc = run_extract(input, trial, extract);
        hrl_cfg_free(cfg);
        return rc;
    }
    if (demo) {
        long n = hrl_synth_write(demo, &synth, &robot);
        if (n < 0) hrl_die(prog, "cannot write %s: %s", demo, strerror(errno));
        printf("%s: %ld events, %d trials of %.2f s\n", demo, n, synth.trials, synth.trial_s);
        hrl_cfg_free(cfg);
        return 0;
    }
    if (!!input == live) hrl_cli_usage_error(prog, "give either -i LOG or --live");

    char why[4600];
    /* a file that is not a whole LCM log is refused before any output is written */
    if (input && hrl_log_read(input, count_only, NULL, why, sizeof why) < 0) hrl_die(prog, "%s", why);

    ctx_t *c = calloc(1, sizeof *c);
    if (!c) hrl_die(prog, "out of memory");
    hrl_report_init(&c->run, (int32_t)trial);
    char err[4600];
    if (!(c->csv = hrl_report_csv_open(outdir, (int)every, err, sizeof err))) hrl_die(prog, "%s", err);
    hrl_proc_signals();

    if (input) {
        if (hrl_log_read(input, on_event, c, why, sizeof why) < 0) hrl_die(prog, "%s", why);
    } else {
        lcm_t *lcm = lcm_create(url);
        if (!lcm) hrl_die(prog, "cannot open LCM at %s", url);
        lcm_subscription_t *sub = lcm_subscribe(lcm, ".*", on_lcm, c);
        /* a recorder queues rather than drops (LCM's default is 30 messages, 15 ms of a run) */
        if (!sub || lcm_subscription_set_queue_capacity(sub, 1000000))
            hrl_die(prog, "cannot subscribe on %s", url);
        int fd = lcm_get_fileno(lcm);
        fprintf(stderr, "%s: listening on %s%s\n", prog, url,
                idle_s > 0 ? "" : " until Ctrl-C");
        while (hrl_running && !c->write_error) {
            struct pollfd p = {fd, POLLIN, 0};
            int k = poll(&p, 1, 100);
            if (k < 0 && errno != EINTR) hrl_die(prog, "poll: %s", strerror(errno));
            if (k > 0 && lcm_handle(lcm) != 0) hrl_die(prog, "LCM receive failed");
            if (idle_s > 0 && c->events && hrl_now_us() - c->last_rx_us > idle_s * 1e6) break;
        }
        lcm_destroy(lcm);
    }

    const hrl_report_trace_t *kept = hrl_report_finish(&c->run);
    char path[4200];
    snprintf(path, sizeof path, "%s/summary.txt", outdir);
    FILE *sum = fopen(path, "w");
    if (!sum) hrl_die(prog, "cannot write %s: %s", path, strerror(errno));
    fprintf(sum, "source: %s\nevents: %ld\n", input ? input : "live", c->events);
    int rc = hrl_report_csv_close(c->csv, sum, err, sizeof err);
    if (rc) hrl_warn(prog, "%s", err);
    int successes = 0;
    for (size_t i = 0; i < c->run.ntrials; i++) successes += c->run.trials[i].result == 1;
    fprintf(sum, "LCM self-test messages (skipped): %ld\n", c->self_tests);
    fprintf(sum, "unknown type: %lld\nundecodable: %lld\ntrials ended: %zu\nsuccesses: %d\n",
            (long long)c->run.unknown, (long long)c->run.undecodable, c->run.ntrials, successes);
    if (kept->trial > 0)
        fprintf(sum, "chosen trial: %d (%s%s), %zu states, %zu sub-goals, %zu lower events%s\n",
                kept->trial, kept->result == 1 ? "success" : "not a success",
                trial ? ", asked for" : "", kept->n, kept->nsg, kept->nev,
                kept->truncated ? " (truncated)" : "");
    else
        fprintf(sum, "chosen trial: none%s\n", trial ? " (the asked-for trial is not in the log)" : "");
    fprintf(sum, "ROBOT_STATE tick gaps: %lld (%lld states missing, in %d trials)\n",
            (long long)c->run.state_gaps, (long long)c->run.states_missing, (int)c->run.gap_trials);
    if (c->run.oom) fprintf(sum, "out of memory: the tables are incomplete\n");
    /* the first and the last successful stand-up, animated */
    const hrl_report_trace_t *ok[2] = {&c->run.first_ok, &c->run.last_ok};
    const char *gif[2] = {"standup_first.gif", "standup_last.gif"};
    for (int k = 0; anim && k < 2; k++) {
        char gp[4200];
        snprintf(gp, sizeof gp, "%s/%s", outdir, gif[k]);
        if (!ok[k]->trial) {
            fprintf(sum, "animation %s: none (no successful trial)\n", gif[k]);
            continue;
        }
        hrl_anim_map_t m;
        double win = hrl_report_standup_s(ok[k]);
        long nf = hrl_anim_write_gif(gp, &robot, ok[k], win, (int)fps, 480, 320, &m);
        if (nf < 0) {
            hrl_warn(prog, "cannot write %s: %s", gp, strerror(errno));
            rc = -1;
            continue;
        }
        fprintf(sum, "animation %s: trial %d, %.3f s, %ld frames at %ld fps (%ld/100 s each); "
                     "480x320, x0 %.2f ground %.2f scale %.3f px/m\n",
                gif[k], ok[k]->trial, win, nf, fps, 100 / fps, m.x0, m.ground, m.scale);
    }
    if (fclose(sum)) rc = -1, hrl_warn(prog, "cannot write %s", path);

    hrl_report_plot_opts_t po = {(int)frames, (int)block, plots ? "gnuplot" : NULL};
    const char *gp = getenv("HRL_GNUPLOT");
    if (plots && gp && *gp) po.gnuplot = gp;
    if (hrl_report_write_derived(&c->run, kept, &robot, outdir, &po, err, sizeof err)) {
        hrl_warn(prog, "%s", err);
        rc = -1;
    }
    if (trial && kept->trial != trial) hrl_warn(prog, "trial %ld is not in the log", trial);
    if (c->run.unknown || c->run.undecodable)
        hrl_warn(prog, "%lld messages of unknown type, %lld undecodable (see %s)",
                 (long long)c->run.unknown, (long long)c->run.undecodable, path);
    if (c->run.state_gaps)
        hrl_warn(prog, "messages were lost: %lld gaps in ROBOT_STATE ticks, %lld states missing, in "
                       "%d trials (per trial in trials.csv)",
                 (long long)c->run.state_gaps, (long long)c->run.states_missing,
                 (int)c->run.gap_trials);
    fprintf(stderr, "%s: %ld events, %zu trials (%d successes) -> %s/\n", prog, c->events,
            c->run.ntrials, successes, outdir);
    hrl_report_free(&c->run);
    free(c);
    hrl_cfg_free(cfg);
    return rc ? 1 : 0;
}
