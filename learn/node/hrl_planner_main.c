/* hrl-planner: the upper level over LCM. Owns the trial lifecycle: starts each trial (in simulation
 * it resets the plant itself; on hardware it waits for the operator), picks sub-goals by Q(lambda),
 * publishes each trial's result, checkpoints, and ends the run. */
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/atomic_file.h"
#include "common/lcm_safe.h"
#include "common/proc.h"
#include "common/ratelimit.h"
#include "common/resend.h"
#include "hrl_learner_status_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "learn/node/ckpt.h"
#include "common/cli.h"
#include "learn/serial.h"
#include "learn/node/planner_node.h"

static const char *prog = "hrl-planner";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-planner [options]\n"
            "The upper level of the stand-up learner: Q(lambda) over the posture grid picks sub-goals,\n"
            "and the trial lifecycle (start, sub-goals, end, reset, the run's end) lives here.\n"
            "Subscribes LOWER_EVENT, OPERATOR; publishes TRIAL, SUBGOAL. Before the first trial it waits\n"
            "until every process named by --wait-for has been heard from.\n"
            "\nOptions:\n" HRL_CFG_USAGE
            "  -s, --seed N           random seed (default 1)\n"
            "  -o, --out DIR          checkpoints in DIR/checkpoints/planner.ckpt, DIR/summary.ini at the end\n"
            "      --resume PATH      start from this planner checkpoint, or from a checkpoints folder\n"
            "                         (the newest planner checkpoint that pairs with a learner one)\n"
            "      --new-run          with --resume: keep the learned state, count trials and successes\n"
            "                         from zero (learning on the robot from a simulated run)\n"
            "      --wait-for LIST    comma list of sim,servo,learner to hear before starting\n"
            "                         (default sim,servo,learner; 'none' starts at once)\n"
            "      --wait-s S         give up waiting after S seconds (default 30, above 0, at most 1e6)\n"
            "      --progress         a progress line on stderr (a refreshing one on a terminal)\n"
            "      --lcm URL          LCM URL (default [lcm] url, $LCM_DEFAULT_URL, or " HRL_LCM_DEFAULT_URL ")\n"
            "  -h, --help             this text\n" HRL_CLI_USAGE
            "\nConfig sections read: [run] [trial] [robot] [upper] [planner] [lcm].\n"
            "Exit status: 0 at the run's end (or on a signal), 1 on bad input, a process not heard\n"
            "within --wait-s or an LCM or file failure, " HRL_CLI_EXIT_USAGE ".\n");
}

typedef struct {
    lcm_t *lcm;
    hrl_planner_t pl;
    char dir[4096];
    unsigned long long seed;
    int heard_sim, heard_servo, heard_learner;
    int done, fatal, progress, tty;
    int64_t t0_us;
    FILE *trials;
    /* the last event answered and the answer, to give it again when the event is resent */
    hrl_lower_event_t last_ev;
    int have_ev;
    hrl_planner_out_t last_out;
    int32_t last_cells[HRL_PN_MAX_CELLS];
    int have_out;
    hrl_resend_timer_t silence; /* since the last LOWER_EVENT (common/resend.h): a long silence may
                                 * mean our last answer was lost */
    int64_t resends;
    int silent_resends;   /* resends since the last LOWER_EVENT (the operator's word resets it) */
    int32_t warned_trial; /* the trial of the last silence warning */
    int64_t first_start_us; /* when the run's first trial started (progress rate) */
    int ready;              /* every process --wait-for names has been heard */
    hrl_ratelimit_t refuse_rl; /* the "start refused" lines: a flood of valid STARTs prints few */
} app_t;


/* The state at the trial's end (o->snapshot), not the live one: the next trial has begun. */
static void checkpoint(app_t *a, const hrl_planner_out_t *o)
{
    if (!a->dir[0]) return;
    char path[4200], err[512];
    snprintf(path, sizeof path, "%s/checkpoints", a->dir);
    hrl_ckpt_bytes_t b = {o->snapshot, o->snapshot_len};
    if (!o->snapshot) /* the state could not be serialised (a non-finite value): say which */
        snprintf(err, sizeof err, "planner: %s",
                 hrl_ser_refusal()[0] ? hrl_ser_refusal() : "cannot serialise the planner");
    if (!o->snapshot || hrl_ckpt_write(path, "planner", hrl_ckpt_write_bytes, &b, err, sizeof err) < 0) {
        fprintf(stderr, "%s: checkpoint: %s\n", prog, err);
        a->fatal = 1;
    }
}

typedef struct {
    app_t *a;
    double wall;
} sum_ctx_t;

static int write_sum(FILE *f, void *ctx)
{
    sum_ctx_t *s = ctx;
    return hrl_planner_write_summary(&s->a->pl, f, s->a->seed, s->wall);
}

static void progress(app_t *a, int final)
{
    if (!a->progress) return;
    char line[256];
    /* the rate counts from the first trial's start: an operator's wait before it is no trial's */
    int64_t since = a->first_start_us ? a->first_start_us : a->t0_us;
    hrl_planner_progress(&a->pl, (hrl_now_us() - since) * 1e-6, line, sizeof line);
    if (a->tty)
        fprintf(stderr, "\r%s%s", line, final ? "\n" : "");
    else if (final || a->pl.pp.wait_operator || a->pl.trial % 50 == 0 ||
             a->pl.last_result == HRL_TRIAL_T_RESULT_SUCCESS)
        fprintf(stderr, "%s\n", line); /* operator-paced trials: every one */
}

static void send_trial(app_t *a, const hrl_trial_t *t)
{
    if (!hrl_test_drop("TRIAL")) hrl_trial_t_publish(a->lcm, "TRIAL", t);
}

static void send_subgoal(app_t *a, const hrl_subgoal_t *s)
{
    if (!hrl_test_drop("SUBGOAL")) hrl_subgoal_t_publish(a->lcm, "SUBGOAL", s);
}

/* The answer again, as it was: no checkpoint, no progress, no counting. */
static void publish_again(app_t *a, const hrl_planner_out_t *o)
{
    a->resends++;
    if (o->has_end) send_trial(a, &o->end);
    if (o->has_done) send_trial(a, &o->done);
    if (o->has_start) send_trial(a, &o->start);
    if (o->has_subgoal) send_subgoal(a, &o->subgoal);
}

static void publish(app_t *a, const hrl_planner_out_t *o)
{
    if (o->has_end) {
        send_trial(a, &o->end);
        checkpoint(a, o);
        if (a->trials) {
            hrl_planner_trials_line(&o->end, a->trials);
            fflush(a->trials);
        }
        progress(a, 0);
    }
    if (o->has_done) {
        /* the last word of the run: said three times, since nobody answers it */
        for (int i = 0; i < 3; i++) send_trial(a, &o->done);
        a->done = 1;
    }
    if (o->has_start) {
        if (!a->first_start_us) a->first_start_us = hrl_now_us();
        send_trial(a, &o->start);
    }
    if (o->has_subgoal) send_subgoal(a, &o->subgoal);
}

/* Keeps what was just said, to say it again (see on_event and the main loop). */
static void remember(app_t *a, const hrl_planner_out_t *o)
{
    if (!(o->has_end || o->has_subgoal || o->has_start || o->has_done)) return;
    a->last_out = *o;
    a->have_out = 1;
    if (o->has_end) { /* its cells point into the planner, which moves on */
        int n = o->end.n_cells < HRL_PN_MAX_CELLS ? o->end.n_cells : HRL_PN_MAX_CELLS;
        memcpy(a->last_cells, o->end.cells, n * sizeof(int32_t));
        a->last_out.end.cells = a->last_cells;
        a->last_out.end.n_cells = n;
    }
}

static int same_event(const hrl_lower_event_t *x, const hrl_lower_event_t *y)
{
    return x->trial == y->trial && x->step == y->step && x->kind == y->kind && x->tick == y->tick;
}

static void on_event(const lcm_recv_buf_t *rb, const char *ch, const hrl_lower_event_t *m, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    hrl_resend_timer_sent(&a->silence, hrl_now_us());
    a->silent_resends = 0;
    if (a->have_ev && same_event(&a->last_ev, m)) {
        if (a->have_out) publish_again(a, &a->last_out);
        return;
    }
    hrl_planner_out_t o;
    hrl_planner_on_event(&a->pl, m, &o);
    if (o.has_end || o.has_subgoal || o.has_start || o.has_done) {
        a->last_ev = *m;
        a->have_ev = 1;
        remember(a, &o);
    }
    publish(a, &o);
}

static void on_operator(const lcm_recv_buf_t *rb, const char *ch, const hrl_operator_t *m, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    if (m->command == HRL_OPERATOR_T_CMD_QUIT) {
        a->done = 1;
        return;
    }
    hrl_planner_out_t o;
    int lift = m->command == HRL_OPERATOR_T_CMD_START || m->command == HRL_OPERATOR_T_CMD_RESUME;
    if (!a->ready && lift) { /* the processes --wait-for names have not all been heard yet */
        memset(&o, 0, sizeof o);
        o.refused = "the stack is not up yet (waiting for --wait-for's processes)";
    } else {
        hrl_planner_on_operator(&a->pl, m, &o);
    }
    int64_t k;
    if (o.refused && hrl_ratelimit_allow(&a->refuse_rl, hrl_now_us(), &k)) {
        if (k > 0) fprintf(stderr, "%s: %lld more refused starts not shown\n", prog, (long long)k);
        fprintf(stderr, "%s%s: %s refused (from %.64s): %s\n", a->tty && a->progress ? "\n" : "", prog,
                m->command == HRL_OPERATOR_T_CMD_START ? "start" : "resume", m->origin ? m->origin : "?",
                o.refused);
    }
    /* the operator's trial start or abort is the last word now: a resend after a silence must
     * repeat it, not the answer to the event before it (an older trial's START would reset the sim) */
    remember(a, &o);
    if (o.has_start || o.has_end) hrl_resend_timer_sent(&a->silence, hrl_now_us()), a->silent_resends = 0;
    publish(a, &o);
}

static void on_sim(const lcm_recv_buf_t *rb, const char *ch, const hrl_sim_status_t *m, void *u)
{
    (void)rb, (void)ch, (void)m;
    ((app_t *)u)->heard_sim = 1;
}
static void on_servo(const lcm_recv_buf_t *rb, const char *ch, const hrl_servo_status_t *m, void *u)
{
    (void)rb, (void)ch, (void)m;
    ((app_t *)u)->heard_servo = 1;
}
static void on_learner(const lcm_recv_buf_t *rb, const char *ch, const hrl_learner_status_t *m,
                       void *u)
{
    (void)rb, (void)ch, (void)m;
    ((app_t *)u)->heard_learner = 1;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {HRL_CFG_LONG_OPTIONS, HRL_CLI_LONG_OPTIONS,
                                         {"seed", required_argument, NULL, 's'},
                                         {"out", required_argument, NULL, 'o'},
                                         {"resume", required_argument, NULL, 'R'},
                                         {"new-run", no_argument, NULL, 'N'},
                                         {"wait-for", required_argument, NULL, 'W'},
                                         {"wait-s", required_argument, NULL, 'T'},
                                         {"progress", no_argument, NULL, 'P'},
                                         {"lcm", required_argument, NULL, 'L'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(prog, "out of memory");
    static app_t a;
    a.seed = 1;
    hrl_resend_timer_init(&a.silence, 2000001); /* more than 2 s */
    hrl_ratelimit_init(&a.refuse_rl, HRL_LCM_SAFE_BURST, (int64_t)HRL_LCM_SAFE_INTERVAL_S * 1000000);
    const char *out_dir = NULL, *resume = NULL, *url = NULL, *wait_for = "sim,servo,learner";
    double wait_s = 30;
    int new_run = 0, print_config = 0;
    int c;
    while ((c = hrl_cli_getopt(prog, argc, argv, "c:s:o:h", opts)) != -1) {
        int r = hrl_cfg_option(cfg, c, optarg);
        if (r < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (c) {
        case 's': a.seed = hrl_cli_seed(prog, "--seed", optarg); break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        case 'o': out_dir = optarg; break;
        case 'R': resume = optarg; break;
        case 'N': new_run = 1; break;
        case 'W': wait_for = optarg; break;
        case 'T': wait_s = hrl_cli_duration(prog, "--wait-s", optarg, 1e6); break;
        case 'P': a.progress = 1; break;
        case 'L': url = optarg; break;
        case 'h': usage(stdout); return 0;
        default: hrl_cli_usage_error(prog, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(prog, "unexpected argument '%s'", argv[optind]);
    if (new_run && !resume) hrl_cli_usage_error(prog, "--new-run needs --resume");
    int need_sim = 0, need_servo = 0, need_learner = 0;
    if (strcmp(wait_for, "none")) {
        char buf[256];
        snprintf(buf, sizeof buf, "%s", wait_for);
        for (char *sv = NULL, *t = strtok_r(buf, ",", &sv); t; t = strtok_r(NULL, ",", &sv)) {
            if (!strcmp(t, "sim")) need_sim = 1;
            else if (!strcmp(t, "servo")) need_servo = 1;
            else if (!strcmp(t, "learner")) need_learner = 1;
            else hrl_cli_usage_error(prog, "--wait-for: unknown process '%s' (sim, servo, learner, none)", t);
        }
    }

    if (hrl_planner_init(&a.pl, cfg, a.seed) < 0)
        hrl_die(prog, "%s", hrl_cfg_error(cfg) ? hrl_cfg_error(cfg) : "cannot create the planner");
    const char *lcm_url = hrl_cli_lcm_url(prog, cfg, url);
    static const char *const owned[] = {"run", "trial", "upper", "planner", "lcm", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;
    char err[512];
    if (resume) {
        char path[4200];
        FILE *f = hrl_ckpt_open(resume, 1, path, sizeof path, err, sizeof err);
        if (!f) hrl_die(prog, "%s", err);
        int rc = hrl_planner_load(&a.pl, f, err, sizeof err);
        fclose(f);
        if (rc < 0) hrl_die(prog, "%s: %s", path, err);
        if (new_run) hrl_planner_new_run(&a.pl);
    }
    if (out_dir) {
        snprintf(a.dir, sizeof a.dir, "%s", out_dir);
        char ck[4200];
        if (hrl_ckpt_mkdir(out_dir, ck, sizeof ck, err, sizeof err) < 0) hrl_die(prog, "%s", err);
        snprintf(ck, sizeof ck, "%s/trials.csv", out_dir);
        a.trials = fopen(ck, resume ? "a" : "w");
        if (!a.trials) hrl_die(prog, "%s: cannot create: %s", ck, strerror(errno));
        /* a resumed run appends to its own trials.csv; a new file (a new run folder) gets a header */
        if (ftell(a.trials) == 0) hrl_planner_trials_header(a.trials);
    }
    a.tty = isatty(2);
    a.lcm = lcm_create(lcm_url);
    if (!a.lcm) hrl_die(prog, "cannot open LCM at %s", lcm_url);
    lcm_subscription_t *s1 = hrl_subscribe_lower_event(a.lcm, "LOWER_EVENT", on_event, &a);
    lcm_subscription_t *s2 = hrl_subscribe_operator(a.lcm, "OPERATOR", on_operator, &a);
    lcm_subscription_set_queue_capacity(s1, 1000);
    lcm_subscription_t *w1 = hrl_subscribe_sim_status(a.lcm, "SIM_STATUS", on_sim, &a);
    lcm_subscription_t *w2 = hrl_subscribe_servo_status(a.lcm, "SERVO_STATUS", on_servo, &a);
    lcm_subscription_t *w3 =
        hrl_subscribe_learner_status(a.lcm, "LEARNER_STATUS", on_learner, &a);

    hrl_proc_signals();
    hrl_cli_banner(prog);
    hrl_cli_publish_version(a.lcm, prog);
    int64_t deadline = hrl_now_us() + (int64_t)(wait_s * 1e6);
    while (hrl_running && ((need_sim && !a.heard_sim) || (need_servo && !a.heard_servo) ||
                           (need_learner && !a.heard_learner))) {
        if (hrl_now_us() > deadline) {
            fprintf(stderr, "%s: gave up after %.0f s waiting for:%s%s%s\n", prog, wait_s,
                    need_sim && !a.heard_sim ? " hrl-sim" : "",
                    need_servo && !a.heard_servo ? " hrl-servo" : "",
                    need_learner && !a.heard_learner ? " hrl-learner" : "");
            hrl_lcm_safe_flush();
            return 1;
        }
        hrl_lcm_wait(a.lcm, 50);
    }
    /* the status channels are not needed once the run is going */
    lcm_unsubscribe(a.lcm, w1);
    lcm_unsubscribe(a.lcm, w2);
    lcm_unsubscribe(a.lcm, w3);

    a.t0_us = hrl_now_us();
    a.ready = 1;
    if (hrl_running) {
        hrl_planner_out_t o;
        hrl_planner_begin(&a.pl, &o);
        remember(&a, &o);
        publish(&a, &o);
    }
    hrl_resend_timer_sent(&a.silence, hrl_now_us());
    while (hrl_running && !a.done && !a.fatal) {
        if (hrl_lcm_wait(a.lcm, 100) < 0) {
            fprintf(stderr, "%s: LCM receive failed\n", prog);
            a.fatal = 1;
        }
        /* nothing heard for a while during a trial: our last word may have been lost (its
         * repetition is ignored by everyone who had it) */
        if (hrl_resend_timer_due(&a.silence, hrl_now_us(), a.have_out && a.pl.phase == HRL_PN_RUNNING)) {
            publish_again(&a, &a.last_out);
            /* a long silence during a trial: say it once (not an error: a slow machine's long
             * trial is silent too; but a stack that stopped, e.g. after a forged TRIAL END, is
             * otherwise silent for ever) */
            if (++a.silent_resends == 5 && a.warned_trial != a.pl.trial) {
                a.warned_trial = a.pl.trial;
                fprintf(stderr, "%s: warning: no LOWER_EVENT of trial %d for 10 s (the last answer resent 5 times): is the stack still stepping?\n",
                        prog, (int)a.pl.trial);
            }
        }
    }
    progress(&a, 1);
    int64_t nr = hrl_ratelimit_take(&a.refuse_rl);
    if (nr > 0) fprintf(stderr, "%s: %lld more refused starts not shown\n", prog, (long long)nr);
    hrl_lcm_safe_flush();
    if (a.resends) fprintf(stderr, "%s: %lld answers resent\n", prog, (long long)a.resends);
    if (!a.done && !a.fatal) {
        /* interrupted: tell the others the run is over, so nothing waits on us */
        hrl_trial_t t;
        memset(&t, 0, sizeof t);
        t.trial = a.pl.trial;
        t.phase = HRL_TRIAL_T_PHASE_DONE;
        t.successes = a.pl.successes;
        hrl_trial_t_publish(a.lcm, "TRIAL", &t);
    }
    if (a.dir[0]) {
        char path[4200], err[512];
        snprintf(path, sizeof path, "%s/summary.ini", a.dir);
        sum_ctx_t sc = {&a, (hrl_now_us() - a.t0_us) * 1e-6};
        if (hrl_atomic_write(path, write_sum, &sc, err, sizeof err) < 0)
            fprintf(stderr, "%s: summary: %s\n", prog, err);
    }
    if (a.trials) fclose(a.trials);
    lcm_unsubscribe(a.lcm, s1);
    lcm_unsubscribe(a.lcm, s2);
    lcm_destroy(a.lcm);
    hrl_planner_free(&a.pl);
    hrl_cfg_free(cfg);
    return a.fatal ? 1 : 0;
}
