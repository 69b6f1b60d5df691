/* hrl-train: the stand-up learning experiment in one process, as fast as the CPU goes. The same
 * nodes as the LCM stack, called in the same order, so for one seed both give the same trials. */
#include <getopt.h>
#include <lcm/eventlog.h>
#include <stdio.h>
#include <stdlib.h>
#include <errno.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/cli.h"
#include "common/proc.h"
#include "tools/train/train.h"

static const char *prog = "hrl-train";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-train [-c FILE] -s SEED -o DIR [--set section.key=value ...] [--resume CKPT_DIR]\n"
            "Runs a stand-up learning experiment in one process: simulator, servo, lower and upper\n"
            "level called in the same order as the LCM stack in lockstep, with no sockets. Without -c it\n"
            "runs the paper's Section 3.1 two-joint experiment (config/experiments/ has the others).\n"
            "DIR receives log.lcm (LCM eventlog of the messages the stack would send: replay it with\n"
            "lcm-logplayer), checkpoints/, trials.csv (one line per trial), config.ini (every value used),\n"
            "commit (the git commit built from), command (this command line) and summary.ini (seed, trials, successes, trials_to_10th_success, simulated_s,\n"
            "subgoals_per_success, wall_s).\n"
            "Checkpoints (learner.ckpt, planner.ckpt, each with its .prev.ckpt) are written at the end\n"
            "of every trial numbered a multiple of [run] checkpoint_every (default 50), at the run's end,\n"
            "and on SIGINT/SIGTERM at the end of the trial under way (then exit 1); fsync'd only with\n"
            "[run] checkpoint_fsync = true (a run can be made again; the stack always fsyncs).\n"
            "\nOptions:\n" HRL_CFG_USAGE
            "  -s, --seed N           random seed (required)\n"
            "  -o, --out DIR          run folder (required)\n"
            "      --resume DIR       continue from DIR/learner.ckpt and DIR/planner.ckpt; into an -o\n"
            "                         folder that holds a run, its log.lcm, trials.csv, summary.ini and\n"
            "                         config.ini are first moved into -o DIR/previous-N/\n"
            "      --force            write into an -o folder that already holds a run (log.lcm,\n"
            "                         checkpoints/, trials.csv or summary.ini), overwriting it;\n"
            "                         without --force or --resume such a folder is refused\n"
            "      --new-run          with --resume: keep the learned state, count trials and successes\n"
            "                         from zero\n"
            "      --transfer DIR     the learned state of DIR's checkpoints with this run's learning\n"
            "                         parameters (the config's), counted from zero: Section 4's transfer\n"
            "      --log-every N      log every N-th ROBOT_STATE and JOINT_COMMAND (default 10: 100 Hz;\n"
            "                         1 logs all of the 1 kHz traffic); other channels are all logged\n"
            "      --no-log           no log.lcm\n"
            "  -q, --quiet            no progress line\n"
            "  -h, --help             this text\n" HRL_CLI_USAGE
            "      (--print-config needs neither -s nor -o)\n"
            "Exit status: 0 when the run ended (the trial limit or 10 stand-ups), 1 on bad input or a\n"
            "failure to read or write, " HRL_CLI_EXIT_USAGE ".\n");
}

/* A run folder: what an earlier hrl-train or run-sim.sh left, which a new run would overwrite. */
static const char *const run_files[] = {"log.lcm", "trials.csv", "summary.ini", "config.ini"};
static int holds_run(const char *dir)
{
    char p[4200];
    for (size_t i = 0; i < sizeof run_files / sizeof *run_files; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, run_files[i]);
        if (i < 3 && access(p, F_OK) == 0) return 1;
    }
    snprintf(p, sizeof p, "%s/checkpoints", dir);
    return access(p, F_OK) == 0;
}

/* --resume into a run folder: its record goes to DIR/previous-N/ (the first free N); the
 * checkpoints stay, the run continues from them. */
static void move_aside(const char *dir)
{
    char sub[4200], from[4300], to[4400];
    for (int n = 1;; n++) {
        snprintf(sub, sizeof sub, "%s/previous-%d", dir, n);
        if (mkdir(sub, 0777) == 0) break;
        if (errno != EEXIST || n > 10000) hrl_die(prog, "%s: cannot create: %s", sub, strerror(errno));
    }
    for (size_t i = 0; i < sizeof run_files / sizeof *run_files; i++) {
        snprintf(from, sizeof from, "%s/%s", dir, run_files[i]);
        snprintf(to, sizeof to, "%s/%s", sub, run_files[i]);
        if (rename(from, to) < 0 && errno != ENOENT)
            hrl_die(prog, "cannot move %s to %s: %s", from, to, strerror(errno));
    }
}

typedef struct {
    int64_t t0;
    int tty, quiet;
} prog_ctx_t;

static void on_trial_end(hrl_train_t *t, void *ctx)
{
    prog_ctx_t *p = ctx;
    if (p->quiet) return;
    char line[256];
    hrl_planner_progress(&t->pl, (hrl_now_us() - p->t0) * 1e-6, line, sizeof line);
    if (p->tty)
        fprintf(stderr, "\r%s", line);
    else if (t->pl.trial % 50 == 0 || t->pl.last_result == HRL_TRIAL_T_RESULT_SUCCESS)
        fprintf(stderr, "%s\n", line);
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {HRL_CFG_LONG_OPTIONS, HRL_CLI_LONG_OPTIONS,
                                         {"seed", required_argument, NULL, 's'},
                                         {"out", required_argument, NULL, 'o'},
                                         {"resume", required_argument, NULL, 'R'},
                                         {"force", no_argument, NULL, 'F'},
                                         {"new-run", no_argument, NULL, 'W'},
                                         {"transfer", required_argument, NULL, 'T'},
                                         {"log-every", required_argument, NULL, 'E'},
                                         {"no-log", no_argument, NULL, 'N'},
                                         {"quiet", no_argument, NULL, 'q'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(prog, "out of memory");
    unsigned long long seed = 0;
    int have_seed = 0, log_every = 10, no_log = 0, new_run = 0, force = 0, print_config = 0;
    const char *out = NULL, *resume = NULL, *transfer = NULL;
    prog_ctx_t pc = {0, isatty(2), 0};
    int c;
    while ((c = hrl_cli_getopt(prog, argc, argv, "c:s:o:qh", opts)) != -1) {
        int r = hrl_cfg_option(cfg, c, optarg);
        if (r < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (c) {
        case 's':
            seed = hrl_cli_seed(prog, "--seed", optarg);
            have_seed = 1;
            break;
        case 'o': out = optarg; break;
        case 'R': resume = optarg; break;
        case 'W': new_run = 1; break;
        case 'F': force = 1; break;
        case 'T': transfer = optarg; break;
        case 'E': log_every = (int)hrl_cli_integer(prog, "--log-every", optarg, 1, 1000000); break;
        case 'N': no_log = 1; break;
        case 'q': pc.quiet = 1; break;
        case 'h': usage(stdout); return 0;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(prog, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(prog, "unexpected argument '%s'", argv[optind]);
    static hrl_train_t t;
    static const char *const owned[] = {"run", "trial", "robot", "sim", "sensors", "servo",
                                        "lower", "upper", "plain", "planner", NULL};
    if (print_config) { /* the configuration alone: no run folder is made */
        if (hrl_train_init(&t, cfg, seed, NULL, log_every) < 0)
            hrl_die(prog, "%s", hrl_cfg_error(cfg) ? hrl_cfg_error(cfg) : t.err);
        if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
        return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;
    }
    if (!have_seed) hrl_cli_usage_error(prog, "-s SEED is required");
    if (!out) hrl_cli_usage_error(prog, "-o DIR is required");
    if (force && resume) hrl_cli_usage_error(prog, "--force and --resume exclude each other");
    if (new_run && !resume) hrl_cli_usage_error(prog, "--new-run needs --resume");
    if (resume && transfer) hrl_cli_usage_error(prog, "--resume and --transfer exclude each other");
    if (holds_run(out) && !force) {
        if (!resume)
            hrl_die(prog, "%s already holds a run (log.lcm, checkpoints/, trials.csv or summary.ini): "
                          "another -o, --resume to continue it, or --force to overwrite it", out);
        move_aside(out);
    }

    if (hrl_train_init(&t, cfg, seed, out, log_every) < 0)
        hrl_die(prog, "%s", hrl_cfg_error(cfg) ? hrl_cfg_error(cfg) : t.err);
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
    if (no_log && t.log) {
        lcm_eventlog_destroy(t.log);
        t.log = NULL;
        char p[4200];
        snprintf(p, sizeof p, "%s/log.lcm", out);
        unlink(p);
    }
    char p[4200];
    snprintf(p, sizeof p, "%s/config.ini", out);
    if (hrl_cfg_dump(cfg, p) < 0) hrl_die(prog, "%s: cannot write", p);
    if (hrl_cli_record_run(out, argc, argv) < 0)
        hrl_die(prog, "%s/commit, %s/command: cannot write: %s", out, out, strerror(errno));
    if (resume && hrl_train_resume(&t, resume, 0) < 0) hrl_die(prog, "%s", t.err);
    if (transfer && hrl_train_resume(&t, transfer, 1) < 0) hrl_die(prog, "%s", t.err);
    if (new_run) hrl_planner_new_run(&t.pl);

    hrl_proc_signals();
    if (!pc.quiet) hrl_cli_banner(prog);
    pc.t0 = hrl_now_us();
    int rc = hrl_train_run(&t, 0, on_trial_end, &pc);
    double wall = (hrl_now_us() - pc.t0) * 1e-6;
    if (!pc.quiet) {
        char line[256];
        hrl_planner_progress(&t.pl, wall, line, sizeof line);
        fprintf(stderr, "%s%s\n", pc.tty ? "\r" : "", line);
    }
    /* the run's own error first: on a full disk the summary fails too, and would hide the cause */
    if (rc < 0) fprintf(stderr, "%s: %s\n", prog, t.err);
    if (hrl_train_write_summary(&t, wall) < 0) hrl_die(prog, "%s/summary.ini: cannot write", out);
    if (rc < 0) {
        hrl_train_free(&t);
        return 1;
    }
    hrl_train_free(&t);
    hrl_cfg_free(cfg);
    return 0;
}
