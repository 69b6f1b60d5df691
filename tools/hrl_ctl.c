/* hrl-ctl: the operator's console. Sends start, stop, e-stop, resume, clear and quit on OPERATOR,
 * and shows the stack's state (trial, sub-goal, successes, servo, learner, CAN and sim health) from
 * the status channels: once, or refreshing on a terminal (where keys send the commands too). */
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/lcm_safe.h"
#include "common/msg_names.h"
#include "common/proc.h"
#include "tools/ctl_logic.h"
#include "hrl_can_status_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"

static const char *prog = "hrl-ctl";

static void usage(FILE *out)
{
    fprintf(out,
            "Usage: hrl-ctl [options] COMMAND\n"
            "Commands (operator_t on OPERATOR, seq increasing, origin host:pid):\n"
            "  start     start the next trial (on hardware: after the robot is placed)\n"
            "  stop      end the current trial; the robot is held limp or damped\n"
            "  estop     emergency stop: the servo and the CAN driver go to zero torque at once,\n"
            "            not through the learner; nothing but clear lifts it. Resent every 30 ms\n"
            "            (same seq) until the latch is reported, for at most --timeout seconds:\n"
            "            by hrl-servo (SERVO_STATUS safety ESTOP) and by the plant's driver\n"
            "            (CAN_STATUS state ESTOP). hrl-sim reports no latch (SIM_STATUS has no such\n"
            "            field): in simulation the servo's report is taken for it. Says which\n"
            "            confirmed; exit 3 when not all did in time\n"
            "  resume    go on after a stop (the planner starts trials again)\n"
            "  clear     lift an e-stop (the operator has checked the robot); resent like estop\n"
            "            until hrl-can (state no longer ESTOP) and a clocked hrl-servo (safety no\n"
            "            longer ESTOP) report it lifted. A lockstep servo keeps the safety of its\n"
            "            last state until the next trial's first, so it cannot confirm a clear;\n"
            "            with nothing else that can (simulation), clear says so and exits 0\n"
            "  quit      ask every process of the stack to shut down cleanly\n"
            "  status    show the stack's state: listen --wait seconds, print it once, exit\n"
            "            (exit 4 when nothing was heard)\n"
            "  status --watch   refresh every --period seconds until Ctrl-C or a closed output:\n"
            "            a full screen on a terminal, where keys send commands too (s start,\n"
            "            o stop, e or space e-stop, r resume, C clear, Q quit the stack, q leave\n"
            "            the view; e-stop and clear resent as above, the outcome shown); one line\n"
            "            per refresh when the output is not a terminal\n"
            "start, stop, resume and quit are published once (or --repeat times): hrl-planner\n"
            "acts once on repeats of a command (the same origin, seq and utime), so a repeated\n"
            "start cannot start a second trial. estop and clear only set or lift a latch.\n"
            "The status view reads TRIAL, SUBGOAL, LOWER_EVENT, SERVO_STATUS, LEARNER_STATUS,\n"
            "CAN_STATUS and SIM_STATUS; a line older than --stale seconds is marked stale. TRIAL\n"
            "messages whose lengths do not fit them are dropped, not decoded.\n"
            "Options:\n"
            "      --lcm URL          LCM URL (default: [lcm] url, $LCM_DEFAULT_URL, else\n"
            "                         " HRL_LCM_DEFAULT_URL ")\n"
            "      --timeout S        estop, clear: how long to resend and wait for the\n"
            "                         confirmations (default 2, at most 60)\n"
            "      --watch            with status: keep refreshing\n"
            "      --period S         refresh period of --watch (default 0.5)\n"
            "      --wait S           how long status listens before printing (default 1.5)\n"
            "      --stale S          age after which a channel is shown as stale (default 2)\n"
            "      --repeat N         stop and quit: send N times with the same seq, 20 ms apart,\n"
            "                         for a lossy network (default 1)\n" HRL_CFG_USAGE HRL_CLI_USAGE
            "  -h, --help             this text\n"
            "Exit status: 0 sent (estop, clear: and confirmed) or shown, 1 bad input or LCM\n"
            "unavailable, " HRL_CLI_EXIT_USAGE ",\n"
            "3 estop or clear not confirmed in time (the line on stderr says by whom), 4 status\n"
            "heard nothing.\n");
}

/* ---- sending ----------------------------------------------------------------------------------- */

static const struct {
    const char *name;
    int8_t cmd;
} commands[] = {{"start", HRL_OPERATOR_T_CMD_START}, {"stop", HRL_OPERATOR_T_CMD_STOP},
                {"estop", HRL_OPERATOR_T_CMD_ESTOP}, {"resume", HRL_OPERATOR_T_CMD_RESUME},
                {"clear", HRL_OPERATOR_T_CMD_CLEAR}, {"quit", HRL_OPERATOR_T_CMD_QUIT}};
#define N_COMMANDS (int)(sizeof commands / sizeof commands[0])

static const char *command_name(int8_t cmd)
{
    for (int i = 0; i < N_COMMANDS; i++)
        if (commands[i].cmd == cmd) return commands[i].name;
    return "?";
}

typedef struct {
    lcm_t *lcm;
    char origin[300];
    int32_t seq;
    int repeat;
} sender_t;

static int send_command(sender_t *s, int8_t cmd)
{
    hrl_operator_t m = {hrl_wall_us(), ++s->seq, cmd, s->origin};
    for (int i = 0; i < s->repeat; i++) {
        if (i) {
            struct timespec ts = {0, 20 * 1000 * 1000};
            nanosleep(&ts, NULL);
        }
        if (hrl_operator_t_publish(s->lcm, "OPERATOR", &m) != 0) return -1;
    }
    return 0;
}

/* ---- status: the logic is tools/ctl_logic.c; here the LCM handlers around it ------------------ */

typedef hrl_ctl_seen_t seen_t;
typedef hrl_ctl_status_t status_t;
typedef hrl_ctl_confirm_t confirm_t;

#define ON(fn, type, kind)                                                                        \
    static void fn(const lcm_recv_buf_t *rb, const char *ch, const type *m, void *u)             \
    {                                                                                             \
        (void)rb, (void)ch;                                                                       \
        hrl_ctl_on_##kind(u, m, hrl_now_us());                                                    \
    }
ON(on_trial, hrl_trial_t, trial)
ON(on_subgoal, hrl_subgoal_t, subgoal)
ON(on_event, hrl_lower_event_t, event)
ON(on_servo, hrl_servo_status_t, servo)
ON(on_learner, hrl_learner_status_t, learner)
ON(on_can, hrl_can_status_t, can)
ON(on_sim, hrl_sim_status_t, sim)

/* ---- confirming estop and clear ---------------------------------------------------------------- */

#define confirm_update hrl_ctl_confirm_update
#define confirm_done hrl_ctl_confirm_done
#define confirm_say hrl_ctl_confirm_say

static void confirm_start(confirm_t *c, int8_t cmd, double timeout_s)
{
    hrl_ctl_confirm_start(c, cmd, timeout_s, hrl_now_us());
}

/* Sends when due. -1 when publishing failed. */
static int confirm_send(confirm_t *c, sender_t *snd, const hrl_operator_t *m)
{
    if (!hrl_ctl_confirm_due(c, hrl_now_us())) return 0;
    return hrl_operator_t_publish(snd->lcm, "OPERATOR", m) != 0 ? -1 : 0;
}

static void subscribe_status(lcm_t *lcm, status_t *st)
{
    hrl_subscribe_trial(lcm, "TRIAL", on_trial, st);
    hrl_subscribe_subgoal(lcm, "SUBGOAL", on_subgoal, st);
    hrl_subscribe_lower_event(lcm, "LOWER_EVENT", on_event, st);
    hrl_subscribe_servo_status(lcm, "SERVO_STATUS", on_servo, st);
    hrl_subscribe_learner_status(lcm, "LEARNER_STATUS", on_learner, st);
    hrl_subscribe_can_status(lcm, "CAN_STATUS", on_can, st);
    hrl_subscribe_sim_status(lcm, "SIM_STATUS", on_sim, st);
}

/* hrl-ctl estop / clear: resend until confirmed or the deadline. 0 confirmed, 3 not, 1 LCM. */
static int confirmed_command(sender_t *snd, status_t *st, int8_t cmd, double timeout_s)
{
    hrl_operator_t m = {hrl_wall_us(), ++snd->seq, cmd, snd->origin};
    confirm_t c;
    confirm_start(&c, cmd, timeout_s);
    int fd = lcm_get_fileno(snd->lcm);
    while (hrl_running) {
        if (confirm_send(&c, snd, &m) < 0) hrl_die(prog, "cannot publish on OPERATOR");
        int64_t now = hrl_now_us();
        if (now >= c.deadline) break;
        int64_t until = c.next_send < c.deadline ? c.next_send : c.deadline;
        struct pollfd p = {fd, POLLIN, 0};
        /* a resend already due (a late wake-up on a loaded machine) polls without waiting: a
         * negative timeout would wait for ever */
        int64_t wait_ms = until > now ? (until - now) / 1000 + 1 : 0;
        int k = poll(&p, 1, (int)wait_ms);
        if (k < 0 && errno != EINTR) hrl_die(prog, "poll: %s", strerror(errno));
        if (k > 0 && lcm_handle(snd->lcm) != 0) hrl_die(prog, "LCM receive failed");
        confirm_update(&c, st);
        if (confirm_done(&c)) break;
    }
    char line[1024];
    int ok = confirm_done(&c);
    confirm_say(&c, ok, line, sizeof line);
    if (ok) printf("%s (seq %d, origin %s)\n", line, m.seq, snd->origin);
    else fprintf(stderr, "%s: %s (seq %d)\n", prog, line, m.seq);
    return ok ? 0 : 3;
}


/* "", " (stale 3.1 s)" or NULL when never heard */
static const char *age(const seen_t *v, double stale_s, char *buf, size_t cap)
{
    if (!v->rx_us) return NULL;
    double a = (hrl_now_us() - v->rx_us) * 1e-6;
    if (a > stale_s) snprintf(buf, cap, "  (stale %.1f s)", a);
    else buf[0] = 0;
    return buf;
}

/* The full view, one line per subsystem. */
static void print_view(FILE *o, const status_t *s, const char *url, double stale, int tty)
{
    char a[64];
    const char *eol = tty ? "\033[K\n" : "\n"; /* clear the rest of a redrawn line */
    time_t now = time(NULL);
    char clock[32];
    strftime(clock, sizeof clock, "%H:%M:%S", localtime(&now));
    fprintf(o, "hrl-ctl status   %s   %s%s", url, clock, eol);
    if (!age(&s->trial, stale, a, sizeof a)) {
        int fresh_servo = s->sv.rx_us && (hrl_now_us() - s->sv.rx_us) * 1e-6 <= stale;
        if (s->cur_trial > 0 && fresh_servo && s->servo.trial == s->cur_trial)
            fprintf(o, "trial     %d (nothing on TRIAL yet; tick %.1f s by the servo's clock)%s",
                    s->cur_trial, s->servo.tick * 1e-3, eol);
        else if (s->cur_trial > 0)
            fprintf(o, "trial     %d (nothing on TRIAL yet)%s", s->cur_trial, eol);
        else
            fprintf(o, "trial     -- nothing on TRIAL yet%s", eol);
    } else {
        const hrl_trial_t *t = &s->trial_start;
        /* the servo's tick is the running trial's time in ms (lockstep and clocked alike) */
        int servo_clock = s->sv.rx_us && (hrl_now_us() - s->sv.rx_us) * 1e-6 <= stale &&
                          s->servo.trial == t->trial;
        if (s->have_end && s->trial_end.trial == s->cur_trial)
            fprintf(o, "trial     %d ended", s->cur_trial);
        else if (s->have_start && t->phase == HRL_TRIAL_T_PHASE_DONE)
            fprintf(o, "trial     %d: the run is over", t->trial);
        else if (s->have_start && t->trial == s->cur_trial)
            fprintf(o, "trial     %d %s (%.1f s %s)", t->trial, hrl_name_phase(t->phase),
                    servo_clock ? s->servo.tick * 1e-3 : (hrl_now_us() - s->start_rx_us) * 1e-6,
                    servo_clock ? "by the servo's clock" : "since its START was heard");
        else if (s->cur_trial > 0)
            fprintf(o, "trial     %d (started before this view)", s->cur_trial);
        else
            fprintf(o, "trial     --");
        if (s->have_end) {
            const hrl_trial_t *e = &s->trial_end;
            fprintf(o, "   successes %d   last ended: trial %d %s, %.2f s, perf %.3f m s, %d "
                       "sub-goals",
                    e->successes, e->trial, hrl_name_result(e->result), e->duration, e->perf_index,
                    e->n_subgoals);
        }
        fprintf(o, "%s%s", a, eol);
    }
    if (age(&s->sg, stale, a, sizeof a)) {
        const hrl_subgoal_t *g = &s->subgoal;
        fprintf(o, "sub-goal  trial %d step %d cell %d  posture (%.1f, %.1f, %.1f) deg%s%s%s",
                g->trial, g->step, g->cell, g->posture[0] / HRL_DEG, g->posture[1] / HRL_DEG,
                g->posture[2] / HRL_DEG, g->is_final ? "  final" : "", a, eol);
    } else
        fprintf(o, "sub-goal  --%s", eol);
    if (age(&s->ev, stale, a, sizeof a)) {
        const hrl_lower_event_t *e = &s->event;
        fprintf(o, "event     %s at %.2f s (trial %d step %d), head %.2f m%s%s",
                hrl_name_event(e->kind), e->t_trial, e->trial, e->step, e->head_height, a, eol);
    } else
        fprintf(o, "event     --%s", eol);
    if (age(&s->sv, stale, a, sizeof a)) {
        const hrl_servo_status_t *v = &s->servo;
        fprintf(o, "servo     %s  %s  periods %lld overruns %lld  latency p50/p99/max "
                   "%d/%d/%d us  state age %d us  rejected %lld%s%s",
                v->mode == HRL_SERVO_STATUS_T_MODE_CLOCKED ? "clocked" : "lockstep",
                hrl_name_safety(v->safety), (long long)v->periods, (long long)v->overruns,
                v->latency_p50_us, v->latency_p99_us, v->latency_max_us, v->state_age_us,
                (long long)v->rejected, a, eol);
    } else
        fprintf(o, "servo     -- nothing on SERVO_STATUS%s", eol);
    if (age(&s->ln, stale, a, sizeof a)) {
        const hrl_learner_status_t *l = &s->learner;
        fprintf(o, "learner   modules %d  units critic/actor %d/%d  sigma %.3f  V %.3f  td %.3f  "
                   "steps %lld%s%s",
                l->n_modules, l->units_critic, l->units_actor, l->sigma, l->value, l->td_error,
                (long long)l->steps, a, eol);
    } else
        fprintf(o, "learner   --%s", eol);
    if (age(&s->cn, stale, a, sizeof a)) {
        const hrl_can_status_t *c = &s->can;
        fprintf(o, "can       %s  watchdog %s  motors %s/%s  errors %d/%d  temp %.1f/%.1f C  "
                   "bus-off %d  tx %lld rx %lld bad %lld err-frames %lld  cmd age %d us  fault %s  "
                   "reply-id %s/%s  lost %lld/%lld  tx-dropped %lld%s%s",
                hrl_name_can_state(c->state), hrl_name_watchdog(c->watchdog), c->motor_ok[0] ? "ok" : "SILENT",
                c->motor_ok[1] ? "ok" : "SILENT", c->motor_error[0], c->motor_error[1],
                c->motor_temp[0], c->motor_temp[1], c->bus_off_count, (long long)c->frames_tx,
                (long long)c->frames_rx, (long long)c->frames_bad, (long long)c->error_frames,
                c->cmd_age_us, hrl_name_can_fault(c->fault_cause), hrl_name_reply_id(c->reply_id[0]),
                hrl_name_reply_id(c->reply_id[1]), (long long)c->lost_replies[0],
                (long long)c->lost_replies[1], (long long)c->tx_dropped, a, eol);
    } else
        fprintf(o, "can       -- (no CAN_STATUS: simulation, or hrl-can not running)%s", eol);
    if (age(&s->sm, stale, a, sizeof a)) {
        const hrl_sim_status_t *m = &s->sim;
        fprintf(o, "sim       steps %lld  resets %lld  rejected %lld  energy %.2f J  real-time "
                   "factor %.2f%s%s",
                (long long)m->steps, (long long)m->resets, (long long)m->rejected, m->energy,
                m->real_time_factor, a, eol);
    } else
        fprintf(o, "sim       -- (no SIM_STATUS: hardware, or hrl-sim not running)%s", eol);
}

/* One line per refresh, for logs and pipes. */
static void print_line(FILE *o, const status_t *s, double stale)
{
    char a[64];
    fprintf(o, "%.1f", hrl_wall_us() * 1e-6);
    const char *phase = "?";
    if (s->have_end && s->trial_end.trial == s->cur_trial) phase = "ended";
    else if (s->have_start && s->trial_start.trial == s->cur_trial)
        phase = hrl_name_phase(s->trial_start.phase);
    if (s->cur_trial > 0) fprintf(o, " trial=%d phase=%s", s->cur_trial, phase);
    else fprintf(o, " trial=- phase=%s", phase);
    fprintf(o, " successes=%d", s->have_end ? s->trial_end.successes : 0);
    if (s->sg.rx_us) fprintf(o, " step=%d cell=%d", s->subgoal.step, s->subgoal.cell);
    fprintf(o, " servo=%s", age(&s->sv, stale, a, sizeof a) ? (a[0] ? "stale" : hrl_name_safety(s->servo.safety)) : "-");
    fprintf(o, " can=%s", age(&s->cn, stale, a, sizeof a)
                              ? (a[0] ? "stale" : hrl_name_can_state(s->can.state)) : "-");
    fprintf(o, " learner=%s", age(&s->ln, stale, a, sizeof a) ? (a[0] ? "stale" : "ok") : "-");
    fprintf(o, " sim=%s\n", age(&s->sm, stale, a, sizeof a) ? (a[0] ? "stale" : "ok") : "-");
    fflush(o);
}

static struct termios saved_tio;
static int tio_saved;
static void restore_tty(void)
{
    if (tio_saved) tcsetattr(STDIN_FILENO, TCSANOW, &saved_tio);
    tio_saved = 0;
    fputs("\033[?25h", stdout); /* cursor back */
    fflush(stdout);
}

static double parse_double(const char *s, const char *what, double min, double max)
{
    return hrl_cli_number(prog, what, s, min, max);
}

enum { OPT_LCM = 2000, OPT_WATCH, OPT_PERIOD, OPT_WAIT, OPT_STALE, OPT_REPEAT, OPT_TIMEOUT };

int main(int argc, char **argv)
{
    static const struct option longopts[] = {{"lcm", required_argument, NULL, OPT_LCM},
                                             {"watch", no_argument, NULL, OPT_WATCH},
                                             {"period", required_argument, NULL, OPT_PERIOD},
                                             {"wait", required_argument, NULL, OPT_WAIT},
                                             {"stale", required_argument, NULL, OPT_STALE},
                                             {"repeat", required_argument, NULL, OPT_REPEAT},
                                             {"timeout", required_argument, NULL, OPT_TIMEOUT},
                                             {"help", no_argument, NULL, 'h'},
                                             HRL_CFG_LONG_OPTIONS,
                                             HRL_CLI_LONG_OPTIONS,
                                             {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(prog, "out of memory");
    const char *lcm_cli = NULL;
    int watch = 0, repeat = 1, print_config = 0;
    double period = 0.5, wait_s = 1.5, stale = 2.0, timeout_s = 2.0;
    int opt;
    while ((opt = hrl_cli_getopt(prog, argc, argv, "c:h", longopts)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case OPT_LCM: lcm_cli = optarg; break;
        case OPT_WATCH: watch = 1; break;
        case OPT_PERIOD: period = parse_double(optarg, "--period", 0.05, 60); break;
        case OPT_WAIT: wait_s = parse_double(optarg, "--wait", 0, 3600); break;
        case OPT_STALE: stale = parse_double(optarg, "--stale", 0.01, 3600); break;
        case OPT_REPEAT: repeat = (int)hrl_cli_integer(prog, "--repeat", optarg, 1, 100); break;
        case OPT_TIMEOUT: timeout_s = parse_double(optarg, "--timeout", 0.05, 60); break;
        case 'h': usage(stdout); return 0;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(prog, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    const char *url = hrl_cli_lcm_url(prog, cfg, lcm_cli);
    static const char *const owned[] = {NULL};
    if (hrl_cfg_finish(cfg, owned)) hrl_die(prog, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;
    if (optind >= argc) hrl_cli_usage_error(prog, "no command given");
    if (argc - optind > 1) hrl_cli_usage_error(prog, "one command at a time: unexpected '%s'", argv[optind + 1]);
    const char *command = argv[optind];
    int8_t cmd = 0;
    for (int i = 0; i < N_COMMANDS; i++)
        if (!strcmp(command, commands[i].name)) cmd = commands[i].cmd;
    if (!cmd && strcmp(command, "status"))
        hrl_cli_usage_error(prog, "unknown command '%s' (start, stop, estop, resume, clear, quit, status)",
                            command);
    if (watch && cmd) hrl_cli_usage_error(prog, "--watch goes with status only");
    if (repeat > 1 && cmd != HRL_OPERATOR_T_CMD_STOP && cmd != HRL_OPERATOR_T_CMD_QUIT)
        hrl_cli_usage_error(prog, "--repeat is for stop and quit only: estop and clear resend until "
                                  "confirmed, start and resume must not be repeated");

    sender_t snd = {0};
    snd.repeat = repeat;
    char host[256] = "localhost";
    gethostname(host, sizeof host - 1);
    snprintf(snd.origin, sizeof snd.origin, "%s:%ld", host, (long)getpid());
    snd.lcm = lcm_create(url);
    if (!snd.lcm) hrl_die(prog, "cannot open LCM at %s", url);

    status_t *st = calloc(1, sizeof *st);
    if (!st) hrl_die(prog, "out of memory");
    subscribe_status(snd.lcm, st);
    hrl_proc_signals();

    if (cmd == HRL_OPERATOR_T_CMD_ESTOP || cmd == HRL_OPERATOR_T_CMD_CLEAR) {
        int rc = confirmed_command(&snd, st, cmd, timeout_s);
        hrl_lcm_safe_flush();
        lcm_destroy(snd.lcm);
        free(st);
        hrl_cfg_free(cfg);
        return rc;
    }
    if (cmd) {
        if (send_command(&snd, cmd)) hrl_die(prog, "cannot publish on OPERATOR at %s", url);
        printf("sent %s (seq %d, origin %s) on OPERATOR\n", command, snd.seq, snd.origin);
        hrl_lcm_safe_flush();
        lcm_destroy(snd.lcm);
        free(st);
        hrl_cfg_free(cfg);
        return 0;
    }

    const int tty = watch && isatty(STDOUT_FILENO);
    const int keys = tty && isatty(STDIN_FILENO);
    if (keys && tcgetattr(STDIN_FILENO, &saved_tio) == 0) {
        struct termios raw = saved_tio;
        raw.c_lflag &= ~(tcflag_t)(ICANON | ECHO);
        raw.c_cc[VMIN] = 0;
        raw.c_cc[VTIME] = 0;
        tio_saved = 1;
        atexit(restore_tty);
        tcsetattr(STDIN_FILENO, TCSANOW, &raw);
    }
    if (tty) fputs("\033[2J\033[?25l", stdout);

    int fd = lcm_get_fileno(snd.lcm);
    int64_t t0 = hrl_now_us(), next_draw = t0 + (int64_t)((watch ? period : wait_s) * 1e6);
    int rc = 0;
    confirm_t pend = {0}; /* an e-stop or clear sent from the keys, resent until confirmed */
    hrl_operator_t pend_msg = {0};
    while (hrl_running) {
        if (pend.cmd) {
            confirm_update(&pend, st);
            int done = confirm_done(&pend);
            if (done || hrl_now_us() >= pend.deadline) {
                char line[1024];
                confirm_say(&pend, done, line, sizeof line);
                snprintf(st->last_sent, sizeof st->last_sent, "%s", line);
                pend.cmd = 0;
                next_draw = hrl_now_us();
            } else if (confirm_send(&pend, &snd, &pend_msg) < 0) {
                snprintf(st->last_sent, sizeof st->last_sent, "%s FAILED", command_name(pend.cmd));
                pend.cmd = 0;
            }
        }
        int64_t now = hrl_now_us();
        if (now >= next_draw) {
            if (!watch) break;
            if (tty) {
                fputs("\033[H", stdout);
                print_view(stdout, st, url, stale, 1);
                printf("\033[Kkeys: s start  o stop  e/space E-STOP  r resume  C clear  Q quit "
                       "stack  q leave%s%s\033[K\n\033[J",
                       st->last_sent[0] ? "   last sent: " : "", st->last_sent);
                fflush(stdout);
            } else {
                print_line(stdout, st, stale);
            }
            /* a closed pipe (| head -1) or a full disk: nobody reads the view any more */
            if (ferror(stdout)) break;
            next_draw += (int64_t)(period * 1e6);
            if (next_draw < now) next_draw = now + (int64_t)(period * 1e6);
        }
        struct pollfd p[2] = {{fd, POLLIN, 0}, {STDIN_FILENO, POLLIN, 0}};
        int64_t until = next_draw;
        if (pend.cmd && pend.next_send < until) until = pend.next_send;
        int timeout_ms = until > now ? (int)((until - now) / 1000) + 1 : 0;
        int k = poll(p, keys ? 2 : 1, timeout_ms);
        if (k < 0) {
            if (errno == EINTR) continue;
            hrl_die(prog, "poll: %s", strerror(errno));
        }
        if (p[0].revents & POLLIN) lcm_handle(snd.lcm);
        if (keys && (p[1].revents & POLLIN)) {
            char c;
            if (read(STDIN_FILENO, &c, 1) != 1) continue;
            int8_t kc = 0;
            switch (c) {
            case 's': kc = HRL_OPERATOR_T_CMD_START; break;
            case 'o': kc = HRL_OPERATOR_T_CMD_STOP; break;
            case 'e':
            case ' ': kc = HRL_OPERATOR_T_CMD_ESTOP; break;
            case 'r': kc = HRL_OPERATOR_T_CMD_RESUME; break;
            case 'C': kc = HRL_OPERATOR_T_CMD_CLEAR; break;
            case 'Q': kc = HRL_OPERATOR_T_CMD_QUIT; break;
            case 'q': hrl_running = 0; break;
            default: break;
            }
            if (kc == HRL_OPERATOR_T_CMD_ESTOP || kc == HRL_OPERATOR_T_CMD_CLEAR) {
                /* a new e-stop replaces a pending clear (and the other way round) */
                pend_msg = (hrl_operator_t){hrl_wall_us(), ++snd.seq, kc, snd.origin};
                confirm_start(&pend, kc, timeout_s);
                snprintf(st->last_sent, sizeof st->last_sent, "%s (seq %d) sent, waiting for "
                         "the confirmation", command_name(kc), snd.seq);
                next_draw = hrl_now_us();
            } else if (kc) {
                if (send_command(&snd, kc))
                    snprintf(st->last_sent, sizeof st->last_sent, "%s FAILED", command_name(kc));
                else
                    snprintf(st->last_sent, sizeof st->last_sent, "%s (seq %d)", command_name(kc),
                             snd.seq);
                next_draw = hrl_now_us(); /* show it at once */
            }
        }
    }
    if (tty) restore_tty();
    if (!watch) {
        print_view(stdout, st, url, stale, 0);
        if (!st->heard) {
            fprintf(stderr, "%s: nothing heard on %s in %.1f s\n", prog, url, wait_s);
            rc = 4;
        }
    }
    hrl_lcm_safe_flush();
    lcm_destroy(snd.lcm);
    free(st);
    hrl_cfg_free(cfg);
    return rc;
}
