/* hrl-learner: the lower level over LCM. Every 10th ROBOT_STATE runs the current sub-goal's
 * actor-critic and answers ACTOR_OUTPUT; reports reached / fall / time-out / stood as LOWER_EVENT;
 * checkpoints its learned state at every trial's end. */
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/lcm_safe.h"
#include "common/resend.h"
#include "common/proc.h"
#include "learn/node/ckpt.h"
#include "learn/node/learner_node.h"

static const char *prog = "hrl-learner";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-learner [options]\n"
            "The lower level of the stand-up learner (100 Hz): one continuous actor-critic per\n"
            "sub-goal. Subscribes ROBOT_STATE, SUBGOAL, TRIAL; publishes ACTOR_OUTPUT, LOWER_EVENT,\n"
            "LEARNER_STATUS. Exits when the planner ends the run (TRIAL PHASE_DONE) or on SIGINT/SIGTERM.\n"
            "\nOptions:\n" HRL_CFG_USAGE
            "  -s, --seed N           random seed (default 1)\n"
            "  -o, --out DIR          write checkpoints to DIR/checkpoints/learner.ckpt (default: none)\n"
            "      --resume PATH      start from this learner checkpoint, or from a checkpoints folder\n"
            "                         (the newest learner checkpoint that pairs with a planner one)\n"
            "      --transfer FILE    its learned state with this run's learning parameters (the config's):\n"
            "                         learning on the robot from a simulated run (paper Section 4)\n"
            "      --lcm URL          LCM URL (default [lcm] url, $LCM_DEFAULT_URL, or " HRL_LCM_DEFAULT_URL ")\n"
            "      --lockstep         the plant steps in lockstep (hrl-sim; run-sim.sh gives it): within a\n"
            "                         trial only the next learner tick is taken (tick 0 first), and a\n"
            "                         state of a later trial only at tick 0, so that one forged or stray\n"
            "                         state ahead cannot make the real ones look old (default: off, the\n"
            "                         robot, where a lost state is skipped)\n"
            "  -h, --help             this text\n" HRL_CLI_USAGE
            "\nConfig sections read: [run] [trial] [robot] [lower] (or [plain]) [lcm].\n"
            "Exit status: 0 when the planner ended the run or on a signal, 1 on bad input or an LCM\n"
            "or checkpoint failure, " HRL_CLI_EXIT_USAGE ".\n");
}

typedef struct {
    lcm_t *lcm;
    hrl_learner_t ln;
    char ckpt[4096];
    int done;
    int64_t last_status_us;
    int64_t last_state_us; /* a state of the current trial, or its START */
    int fatal;
    /* what we last said, to say it again when the plant resends the state it answered */
    hrl_lower_event_t last_event;
    hrl_actor_output_t last_output;
    int have_event, have_output;
    int64_t resends;
    int32_t prev_trial; /* the last state received: the same one again is the plant resending */
    int64_t prev_tick;
    int lockstep;       /* --lockstep */
} app_t;

/* Lockstep (--lockstep): the plant sends every tick once, in order, so the learner's next state is
 * known: in its trial, learner tick 0 first, then the one after the last taken; of a later trial,
 * only tick 0 (and of the planner's next trial only). Anything else is not the plant's (issue 17:
 * one state of tick + 100 made the learner refuse the real ones as older, for good). */
static int not_next(const app_t *a, const hrl_robot_state_t *m)
{
    const hrl_learner_t *ln = &a->ln;
    int64_t every = ln->tp.learner_every;
    if (!a->lockstep || m->tick < 0) return 0;
    int running = ln->phase == HRL_LN_RUNNING || ln->phase == HRL_LN_WAIT_SUBGOAL;
    if (m->trial == ln->trial && running) {
        /* the ticks between two learner ticks pass (the node does not act on them in lockstep) */
        int64_t next = ln->last_tick < 0 ? 0 : ln->last_tick + every;
        return m->tick > next;
    }
    if (m->trial > ln->trial) return m->tick != 0 || (ln->trial > 0 && m->trial != ln->trial + 1);
    return 0;
}

static void send_event(app_t *a, const hrl_lower_event_t *e)
{
    if (!hrl_test_drop("LOWER_EVENT")) hrl_lower_event_t_publish(a->lcm, "LOWER_EVENT", e);
}

static void send_output(app_t *a, const hrl_actor_output_t *o)
{
    if (!hrl_test_drop("ACTOR_OUTPUT")) hrl_actor_output_t_publish(a->lcm, "ACTOR_OUTPUT", o);
}

static void publish(app_t *a, const hrl_learner_out_t *o)
{
    if (o->has_event) {
        a->last_event = o->event;
        a->have_event = 1;
        send_event(a, &o->event);
    }
    if (o->has_output) {
        a->last_output = o->output;
        a->have_output = 1;
        send_output(a, &o->output);
    }
}

/* A repeated state means the plant did not get its command: our answer may have been lost; or,
 * stuck before a sub-goal that never came, the planner may not have had our last event
 * (common/resend.h). 1: answered again. */
static int answer_again(app_t *a, const hrl_robot_state_t *m, int repeat)
{
    const hrl_resend_key_t out = {a->have_output, a->last_output.trial, a->last_output.tick};
    const hrl_resend_key_t ev = {a->have_event, a->last_event.trial, a->last_event.tick};
    int r = hrl_resend_learner_pick(&out, &ev, m->trial, m->tick, repeat,
                                    a->ln.phase == HRL_LN_WAIT_SUBGOAL);
    if (r == HRL_RESEND_NONE) return 0;
    if (r == HRL_RESEND_OUTPUT) send_output(a, &a->last_output);
    else send_event(a, &a->last_event);
    a->resends++;
    return 1;
}

/* At a trial's end, the whole state in one file (fsync'd). The split form of learn/node/ckpt.h
 * (only the modules a trial changed) is not used here: with it robot_stack.sh passed in 3 of 8
 * runs, with this form in 9 of 10 (docs/speed.md section 3). */
static int write_ckpt(FILE *f, void *ctx) { return hrl_learner_save(ctx, f); }

static void checkpoint(app_t *a)
{
    if (!a->ckpt[0]) return;
    char err[512];
    if (hrl_ckpt_write(a->ckpt, "learner", write_ckpt, &a->ln, err, sizeof err) < 0) {
        /* learning must not go on unsaved: stop, the planner's safe state follows */
        fprintf(stderr, "%s: checkpoint: %s\n", prog, err);
        a->fatal = 1;
    }
}

static void status(app_t *a)
{
    hrl_learner_status_t s;
    hrl_learner_status(&a->ln, &s);
    s.utime = hrl_wall_us();
    hrl_learner_status_t_publish(a->lcm, "LEARNER_STATUS", &s);
    a->last_status_us = hrl_now_us();
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hrl_robot_state_t *m, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    if (not_next(a, m)) {
        a->ln.rejected++;
        return;
    }
    if (m->trial == a->ln.trial) a->last_state_us = hrl_now_us();
    int repeat = m->trial == a->prev_trial && m->tick == a->prev_tick;
    a->prev_trial = m->trial;
    a->prev_tick = m->tick;
    if (answer_again(a, m, repeat)) return;
    hrl_learner_out_t o;
    hrl_learner_on_state(&a->ln, m, &o);
    publish(a, &o);
    if (o.ended) checkpoint(a);
    if (o.has_output && a->ln.steps % a->ln.tp.status_every == 0) status(a);
}

static void on_subgoal(const lcm_recv_buf_t *rb, const char *ch, const hrl_subgoal_t *m, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    hrl_learner_out_t o;
    hrl_learner_on_subgoal(&a->ln, m, &o);
    publish(a, &o);
    if (o.ended) checkpoint(a);
}

static void on_trial(const lcm_recv_buf_t *rb, const char *ch, const hrl_trial_t *m, void *u)
{
    (void)rb, (void)ch;
    app_t *a = u;
    hrl_learner_out_t o;
    hrl_learner_on_trial(&a->ln, m, &o);
    publish(a, &o);
    if (o.ended) checkpoint(a);
    if (m->phase == HRL_TRIAL_T_PHASE_START) a->last_state_us = hrl_now_us();
    if (m->phase == HRL_TRIAL_T_PHASE_DONE) a->done = 1;
}

/* A running trial whose states stopped (hrl-can in a fault, the servo gone): it cannot end by its
 * own rules, so it ends aborted, and the planner waits for the operator. */
static void watch_states(app_t *a)
{
    double limit = a->ln.tp.state_timeout;
    if (limit <= 0 || !hrl_learner_in_trial(&a->ln)) return;
    if (hrl_now_us() - a->last_state_us < (int64_t)(limit * 1e6)) return;
    fprintf(stderr, "%s: trial %d: no ROBOT_STATE for %g s ([trial] state_timeout_s): aborted "
                    "(the driver in a fault? hrl-ctl status)\n",
            prog, (int)a->ln.trial, limit);
    hrl_learner_out_t o;
    hrl_learner_states_lost(&a->ln, &o);
    publish(a, &o);
    if (o.ended) checkpoint(a);
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {HRL_CFG_LONG_OPTIONS, HRL_CLI_LONG_OPTIONS,
                                         {"seed", required_argument, NULL, 's'},
                                         {"out", required_argument, NULL, 'o'},
                                         {"resume", required_argument, NULL, 'R'},
                                         {"transfer", required_argument, NULL, 'T'},
                                         {"lcm", required_argument, NULL, 'L'},
                                         {"lockstep", no_argument, NULL, 'K'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    static app_t a;
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(prog, "out of memory");
    unsigned long long seed = 1;
    const char *out_dir = NULL, *resume = NULL, *url = NULL;
    int transfer = 0, print_config = 0;
    int c;
    while ((c = hrl_cli_getopt(prog, argc, argv, "c:s:o:h", opts)) != -1) {
        int r = hrl_cfg_option(cfg, c, optarg);
        if (r < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (c) {
        case 's': seed = hrl_cli_seed(prog, "--seed", optarg); break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        case 'o': out_dir = optarg; break;
        case 'R': resume = optarg; break;
        case 'T': resume = optarg, transfer = 1; break;
        case 'L': url = optarg; break;
        case 'K': a.lockstep = 1; break;
        case 'h': usage(stdout); return 0;
        default: hrl_cli_usage_error(prog, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(prog, "unexpected argument '%s'", argv[optind]);

    a.prev_trial = -1;
    if (hrl_learner_init(&a.ln, cfg, seed) < 0)
        hrl_die(prog, "%s", hrl_cfg_error(cfg) ? hrl_cfg_error(cfg) : "cannot create the learner");
    const char *lcm_url = hrl_cli_lcm_url(prog, cfg, url);
    static const char *const owned[] = {"run", "trial", "lower", "plain", "lcm", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;
    char err[512];
    if (resume) {
        char path[4200];
        FILE *f = hrl_ckpt_open(resume, 0, path, sizeof path, err, sizeof err);
        if (!f) hrl_die(prog, "%s", err);
        /* either form: one file, or a split checkpoint's learner.ckpt and its module files */
        int rc = hrl_ckpt_learner_load(&a.ln, f, path, transfer, NULL, err, sizeof err);
        fclose(f);
        if (rc < 0) hrl_die(prog, "%s: %s", path, err);
    }
    if (out_dir && hrl_ckpt_mkdir(out_dir, a.ckpt, sizeof a.ckpt, err, sizeof err) < 0)
        hrl_die(prog, "%s", err);
    a.lcm = lcm_create(lcm_url);
    if (!a.lcm) hrl_die(prog, "cannot open LCM at %s", lcm_url);
    lcm_subscription_t *s1 = hrl_subscribe_robot_state(a.lcm, "ROBOT_STATE", on_state, &a);
    lcm_subscription_t *s2 = hrl_subscribe_subgoal(a.lcm, "SUBGOAL", on_subgoal, &a);
    lcm_subscription_t *s3 = hrl_subscribe_trial(a.lcm, "TRIAL", on_trial, &a);
    /* lockstep: every message counts, none may be dropped by a short queue */
    lcm_subscription_set_queue_capacity(s1, 10000);
    lcm_subscription_set_queue_capacity(s2, 1000);
    lcm_subscription_set_queue_capacity(s3, 1000);

    hrl_proc_signals();
    hrl_cli_banner(prog);
    hrl_cli_publish_version(a.lcm, prog);
    while (hrl_running && !a.done && !a.fatal) {
        if (hrl_lcm_wait(a.lcm, 100) < 0) {
            fprintf(stderr, "%s: LCM receive failed\n", prog);
            a.fatal = 1;
            break;
        }
        /* idle heartbeat so the planner knows we are here before the run starts */
        if (hrl_now_us() - a.last_status_us > 200000) status(&a);
        watch_states(&a);
    }
    status(&a);
    if (a.resends) fprintf(stderr, "%s: %lld answers resent\n", prog, (long long)a.resends);
    /* what was refused: stale or repeated ticks, non-finite or implausible states and sub-goals,
     * outputs that came out non-finite (published as no learned output) */
    if (a.ln.rejected) fprintf(stderr, "%s: rejected %lld\n", prog, (long long)a.ln.rejected);
    lcm_unsubscribe(a.lcm, s1);
    lcm_unsubscribe(a.lcm, s2);
    lcm_unsubscribe(a.lcm, s3);
    hrl_lcm_safe_flush();
    lcm_destroy(a.lcm);
    hrl_learner_free(&a.ln);
    hrl_cfg_free(cfg);
    return a.fatal ? 1 : 0;
}
