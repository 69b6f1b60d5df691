/* can_vmtool: the helper of the CAN integration and VM tests. `posture` plays the learner for
 * hrl-servo (an ACTOR_OUTPUT holding one posture); `check` reads the session's LCM log and candump
 * log and prints, then checks, what the tests claim: the posture reached, the driver's state against
 * the virtual robot's truth, the watchdog's steps and its time to zero torque, and the latencies
 * command-to-bus and bus-to-state. Exit status 0 only if every requested check held. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/proc.h"
#include "drivers/can_mit.h"
#include "hrl_actor_output_t.h"
#include "hrl_can_status_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_trial_t.h"

static const char *PROG = "can_vmtool";
#define D2R (3.14159265358979323846 / 180.0)

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: can_vmtool posture --hip DEG --knee DEG [--until-states N] [--lcm URL]\n"
            "       can_vmtool check --lcm-log FILE [--candump FILE] [checks]\n"
            "posture: answers every 10th ROBOT_STATE with an active ACTOR_OUTPUT whose theta_hat is\n"
            "         the posture (u = 0), so hrl-servo drives the robot there; until SIGINT/SIGTERM or\n"
            "         N states were seen (the sim steps 1 ms a bus cycle: N ms of simulated time)\n"
            "check:   prints figures from the logs; checks, each optional:\n"
            "  --hip DEG --knee DEG --tol DEG   the mean ROBOT_STATE over the last --settle-states (500)\n"
            "                     before the last command taken is within DEG of the posture\n"
            "  --truth-tol DEG    every ROBOT_STATE within DEG of the VROBOT_TRUTH nearest in time\n"
            "  --watchdog         after the last JOINT_COMMAND: CAN_STATUS shows zero, damp, disabled\n"
            "                     in that order, and (with --candump) zero-torque frames on the bus\n"
            "  --min-states N     at least N ROBOT_STATE from the CAN driver\n"
            "  --ids A,B          motor ids (default 1,2) and --master ID (default 0) in the candump log\n");
}

/* ---- posture ---------------------------------------------------------------------------------- */
typedef struct {
    lcm_t *lcm;
    double hat[2];
    long sent, states, until;
    int32_t trial; /* of the last state */
} posture_t;

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hrl_robot_state_t *s, void *u)
{
    (void)rb;
    (void)ch;
    posture_t *p = u;
    p->states++;
    p->trial = s->trial;
    if (s->tick % 10) return;
    hrl_actor_output_t a;
    memset(&a, 0, sizeof a);
    a.utime = hrl_now_us();
    a.tick = s->tick;
    a.trial = s->trial;
    a.active = 1;
    a.theta_hat[0] = p->hat[0];
    a.theta_hat[1] = p->hat[1];
    hrl_actor_output_t_publish(p->lcm, "ACTOR_OUTPUT", &a);
    p->sent++;
}

static int run_posture(double hip, double knee, const char *url, long until)
{
    posture_t p = {.lcm = lcm_create(hrl_lcm_url(url, NULL)), .hat = {hip * D2R, knee * D2R}, .until = until};
    if (!p.lcm) hrl_die(PROG, "cannot open LCM");
    hrl_robot_state_t_subscribe(p.lcm, "ROBOT_STATE", on_state, &p);
    hrl_proc_signals();
    int fd = lcm_get_fileno(p.lcm);
    /* as the planner: a clocked servo drives only within a trial (TRIAL START, trial 1), said
     * every 0.5 s until the states carry it (hrl-servo may not be listening yet) */
    int64_t next_start = 0;
    while (hrl_running && (p.until <= 0 || p.states < p.until)) {
        if (p.trial != 1 && hrl_now_us() >= next_start) {
            hrl_trial_t t;
            memset(&t, 0, sizeof t);
            t.trial = 1;
            t.phase = HRL_TRIAL_T_PHASE_START;
            hrl_trial_t_publish(p.lcm, "TRIAL", &t);
            next_start = hrl_now_us() + 500000;
        }
        struct pollfd q = {.fd = fd, .events = POLLIN};
        if (poll(&q, 1, 100) > 0) lcm_handle_timeout(p.lcm, 0);
    }
    fprintf(stderr, "%s: posture: %ld states seen, %ld outputs sent\n", PROG, p.states, p.sent);
    lcm_destroy(p.lcm);
    return 0;
}

/* ---- check ------------------------------------------------------------------------------------- */
typedef struct {
    int64_t t;          /* log time, us (wall clock of the logger) */
    hrl_robot_state_t s;
} state_rec_t;

typedef struct {
    int64_t t;          /* candump time, us */
    int id, dlc;
    uint8_t d[8];
} frame_rec_t;

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return x < y ? -1 : x > y;
}

static int64_t pct(int64_t *v, int n, double q)
{
    if (n == 0) return -1;
    qsort(v, (size_t)n, sizeof v[0], cmp_i64);
    int k = (int)ceil(q * n) - 1;
    return v[k < 0 ? 0 : k >= n ? n - 1 : k];
}

static void *grow(void *p, int *cap, size_t el)
{
    *cap = *cap ? 2 * *cap : 1024;
    void *q = realloc(p, (size_t)*cap * el);
    if (!q) hrl_die(PROG, "out of memory");
    return q;
}

static frame_rec_t *read_candump(const char *path, int *nout)
{
    FILE *f = fopen(path, "r");
    if (!f) hrl_die(PROG, "%s: %s", path, strerror(errno));
    frame_rec_t *v = NULL;
    int n = 0, cap = 0;
    char line[256];
    while (fgets(line, sizeof line, f)) {
        /* candump -L: (1700000000.123456) vxcan1 001#7FFF7FF000007FF */
        double ts;
        char ifn[32], frame[64];
        if (sscanf(line, " (%lf) %31s %63s", &ts, ifn, frame) != 3) continue;
        char *hash = strchr(frame, '#');
        if (!hash) continue;
        *hash = 0;
        if (n == cap) v = grow(v, &cap, sizeof *v);
        frame_rec_t *r = &v[n];
        r->t = (int64_t)llround(ts * 1e6);
        r->id = (int)strtol(frame, NULL, 16);
        if (strlen(frame) > 3) r->id = -1; /* error or extended frame */
        r->dlc = 0;
        for (const char *h = hash + 1; h[0] && h[1] && r->dlc < 8; h += 2) {
            unsigned b;
            if (sscanf(h, "%2x", &b) != 1) break;
            r->d[r->dlc++] = (uint8_t)b;
        }
        n++;
    }
    fclose(f);
    *nout = n;
    return v;
}

int main(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2;
    }
    const char *mode = argv[1];
    enum { O_HIP = 1000, O_KNEE, O_TOL, O_TRUTH, O_WD, O_MIN, O_LOG, O_DUMP, O_LCM, O_IDS, O_MASTER, O_SETTLE, O_UNTIL };
    static const struct option lo[] = {
        {"hip", required_argument, NULL, O_HIP},       {"knee", required_argument, NULL, O_KNEE},
        {"tol", required_argument, NULL, O_TOL},       {"truth-tol", required_argument, NULL, O_TRUTH},
        {"watchdog", no_argument, NULL, O_WD},         {"min-states", required_argument, NULL, O_MIN},
        {"lcm-log", required_argument, NULL, O_LOG},   {"candump", required_argument, NULL, O_DUMP},
        {"lcm", required_argument, NULL, O_LCM},       {"ids", required_argument, NULL, O_IDS},
        {"master", required_argument, NULL, O_MASTER}, {"settle-states", required_argument, NULL, O_SETTLE},
        {"until-states", required_argument, NULL, O_UNTIL},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    double hip = NAN, knee = NAN, tol = 5, truth_tol = -1;
    long until_states = 0, settle_states = 500;
    int want_wd = 0, min_states = 0, ids[2] = {1, 2}, master = 0, opt;
    const char *log = NULL, *dump = NULL, *url = NULL;
    optind = 2;
    while ((opt = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
        switch (opt) {
        case O_HIP: hip = atof(optarg); break;
        case O_KNEE: knee = atof(optarg); break;
        case O_TOL: tol = atof(optarg); break;
        case O_TRUTH: truth_tol = atof(optarg); break;
        case O_WD: want_wd = 1; break;
        case O_MIN: min_states = atoi(optarg); break;
        case O_LOG: log = optarg; break;
        case O_DUMP: dump = optarg; break;
        case O_LCM: url = optarg; break;
        case O_IDS:
            if (sscanf(optarg, "%d,%d", &ids[0], &ids[1]) != 2) hrl_die(PROG, "--ids A,B");
            break;
        case O_MASTER: master = atoi(optarg); break;
        case O_SETTLE: settle_states = atol(optarg); break;
        case O_UNTIL: until_states = atol(optarg); break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 1;
        }
    }
    if (!strcmp(mode, "posture")) {
        if (isnan(hip) || isnan(knee)) hrl_die(PROG, "posture needs --hip and --knee");
        return run_posture(hip, knee, url, until_states);
    }
    if (strcmp(mode, "check")) hrl_die(PROG, "unknown mode '%s' (see -h)", mode);
    if (!log) hrl_die(PROG, "check needs --lcm-log");

    lcm_eventlog_t *el = lcm_eventlog_create(log, "r");
    if (!el) hrl_die(PROG, "%s: cannot open LCM log", log);
    state_rec_t *st = NULL, *tr = NULL;
    int nst = 0, cst = 0, ntr = 0, ctr = 0;
    int64_t *cmd_t = NULL;
    int ncmd = 0, ccmd = 0;
    int64_t last_cmd_t = 0, wd_t[4] = {0, 0, 0, 0};
    int last_wd = -1;
    long statuses = 0;
    hrl_can_status_t last_status;
    memset(&last_status, 0, sizeof last_status);
    lcm_eventlog_event_t *ev;
    /* two passes are not needed: CAN_STATUS after the last command is judged at the end */
    typedef struct { int64_t t; int wd; } wd_rec_t;
    wd_rec_t *wds = NULL;
    int nwd = 0, cwd = 0;
    while ((ev = lcm_eventlog_read_next_event(el))) {
        if (!strcmp(ev->channel, "ROBOT_STATE") || !strcmp(ev->channel, "VROBOT_TRUTH")) {
            hrl_robot_state_t s;
            if (hrl_robot_state_t_decode(ev->data, 0, ev->datalen, &s) >= 0) {
                int truth = ev->channel[0] == 'V';
                if (truth || s.source == HRL_ROBOT_STATE_T_SOURCE_CAN) {
                    state_rec_t **v = truth ? &tr : &st;
                    int *n = truth ? &ntr : &nst, *c = truth ? &ctr : &cst;
                    if (*n == *c) *v = grow(*v, c, sizeof **v);
                    (*v)[(*n)++] = (state_rec_t){ev->timestamp, s};
                }
                hrl_robot_state_t_decode_cleanup(&s);
            }
        } else if (!strcmp(ev->channel, "JOINT_COMMAND")) {
            if (ncmd == ccmd) cmd_t = grow(cmd_t, &ccmd, sizeof *cmd_t);
            cmd_t[ncmd++] = ev->timestamp;
            last_cmd_t = ev->timestamp;
        } else if (!strcmp(ev->channel, "CAN_STATUS")) {
            hrl_can_status_t s;
            if (hrl_can_status_t_decode(ev->data, 0, ev->datalen, &s) >= 0) {
                statuses++;
                last_status = s;
                if (s.watchdog != last_wd) {
                    if (nwd == cwd) wds = grow(wds, &cwd, sizeof *wds);
                    wds[nwd++] = (wd_rec_t){ev->timestamp, s.watchdog};
                    last_wd = s.watchdog;
                }
                hrl_can_status_t_decode_cleanup(&s);
            }
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(el);
    int fail = 0;
    printf("%s: log %s: %d ROBOT_STATE (CAN), %d VROBOT_TRUTH, %d JOINT_COMMAND, %ld CAN_STATUS\n",
           PROG, log, nst, ntr, ncmd, statuses);
    printf("%s: last CAN_STATUS: state %d watchdog %d, frames tx %lld rx %lld bad %lld, error frames "
           "%lld, rejected %lld\n",
           PROG, last_status.state, last_status.watchdog, (long long)last_status.frames_tx,
           (long long)last_status.frames_rx, (long long)last_status.frames_bad,
           (long long)last_status.error_frames, (long long)last_status.rejected);
    if (nst < min_states) {
        printf("%s: FAIL: %d states, wanted at least %d\n", PROG, nst, min_states);
        fail = 1;
    }

    if (truth_tol >= 0) {
        /* Each state answers one sim step, whose truth the robot published just before its replies;
         * the logger may drop or reorder a message, so the best match among the nearest truths in
         * time is taken and the 99th percentile of the error is what is checked. */
        int64_t *err_udeg = malloc(sizeof(int64_t) * (size_t)(nst + 1));
        double worst = 0;
        int compared = 0;
        for (int i = 0, k = 0; i < nst; i++) {
            while (k + 1 < ntr && tr[k + 1].t <= st[i].t) k++;
            double best = INFINITY;
            for (int m = k - 8; m <= k + 8; m++) {
                if (m < 0 || m >= ntr) continue;
                double e = 0;
                for (int a = 0; a < 3; a++) e = fmax(e, fabs(st[i].s.theta[a] - tr[m].s.theta[a]));
                best = fmin(best, e);
            }
            if (isfinite(best)) {
                worst = fmax(worst, best);
                err_udeg[compared++] = (int64_t)llround(best / D2R * 1e6);
            }
        }
        double p99 = compared ? (double)pct(err_udeg, compared, 0.99) / 1e6 : NAN;
        printf("%s: state vs virtual robot: %d states compared, angle error p50 %.4f p99 %.4f worst %.4f deg\n",
               PROG, compared, compared ? (double)pct(err_udeg, compared, 0.5) / 1e6 : NAN, p99, worst / D2R);
        if (compared == 0 || !(p99 <= truth_tol)) {
            printf("%s: FAIL: state differs from the virtual robot by more than %.3f deg (p99)\n", PROG, truth_tol);
            fail = 1;
        }
        free(err_udeg);
    }

    /* The watchdog's reference: the last command before the final zero step, the one that damp and
     * disabled follow (a servo may send a few late, rejected commands as it dies). */
    int64_t ref_t = last_cmd_t;
    if (want_wd) {
        int z = -1;
        for (int i = 0; i < nwd; i++)
            if (wds[i].wd == HRL_CAN_STATUS_T_WD_ZERO) z = i;
        int ok = z >= 0 && z + 2 < nwd && wds[z + 1].wd == HRL_CAN_STATUS_T_WD_DAMP &&
                 wds[z + 2].wd == HRL_CAN_STATUS_T_WD_DISABLED;
        if (ok) {
            ref_t = 0;
            for (int i = 0; i < ncmd; i++)
                if (cmd_t[i] <= wds[z].t) ref_t = cmd_t[i];
            for (int k = 1; k <= 3; k++) wd_t[k] = wds[z + k - 1].t;
        }
        printf("%s: watchdog after the last command taken: zero %+.1f ms, damp %+.1f ms, disabled %+.1f ms "
               "(CAN_STATUS as logged)\n",
               PROG, ok ? (wd_t[1] - ref_t) / 1e3 : NAN, ok ? (wd_t[2] - ref_t) / 1e3 : NAN,
               ok ? (wd_t[3] - ref_t) / 1e3 : NAN);
        if (!ok || ref_t == 0) {
            printf("%s: FAIL: the watchdog did not end zero -> damp -> disabled after a command\n", PROG);
            fail = 1;
        }
    }

    if (!isnan(hip) && !isnan(knee)) {
        /* the posture where the servo still drove it: the mean over the last --settle-states before
         * the last command taken (simulated time: a slow VM gets fewer states a wall second) */
        double sum[3] = {0, 0, 0}, lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        int last = -1;
        for (int i = 0; i < nst; i++)
            if (st[i].t <= ref_t) last = i;
        int n = 0;
        for (int i = last; i >= 0 && n < settle_states; i--, n++) {
            for (int a = 0; a < 3; a++) sum[a] += st[i].s.theta[a];
            for (int j = 0; j < 2; j++) {
                lo[j] = fmin(lo[j], st[i].s.theta[1 + j]);
                hi[j] = fmax(hi[j], st[i].s.theta[1 + j]);
            }
        }
        if (n == 0) {
            printf("%s: FAIL: no state before the last command\n", PROG);
            fail = 1;
        } else {
            double mh = sum[1] / n / D2R, mk = sum[2] / n / D2R;
            printf("%s: posture over the last %d states of the hold: hip %.2f deg [%.2f, %.2f] "
                   "(target %.2f), knee %.2f deg [%.2f, %.2f] (target %.2f), pitch %.2f deg\n",
                   PROG, n, mh, lo[0] / D2R, hi[0] / D2R, hip, mk, lo[1] / D2R, hi[1] / D2R, knee,
                   sum[0] / n / D2R);
            if (fabs(mh - hip) > tol || fabs(mk - knee) > tol) {
                printf("%s: FAIL: posture off by more than %.1f deg\n", PROG, tol);
                fail = 1;
            }
        }
    }

    if (dump) {
        int nf;
        frame_rec_t *fr = read_candump(dump, &nf);
        hrl_mit_range_t R;
        hrl_mit_range_default(&R);
        /* command-to-bus: each JOINT_COMMAND (as the logger received it) to the next frame for the
         * first motor, if it comes before the next command; bus-to-state: the last motor reply before each ROBOT_STATE to that state */
        int64_t *c2b = malloc(sizeof(int64_t) * (size_t)(ncmd + 1));
        int64_t *b2s = malloc(sizeof(int64_t) * (size_t)(nst + 1));
        int nc2b = 0, nb2s = 0;
        for (int i = 0, k = 0; i < ncmd; i++) {
            while (k < nf && (fr[k].t < cmd_t[i] || fr[k].id != ids[0])) k++;
            /* a command answered by no frame before the next command was rejected (a duplicate) */
            if (k < nf && (i + 1 == ncmd || fr[k].t < cmd_t[i + 1]) && fr[k].t - cmd_t[i] < 100000)
                c2b[nc2b++] = fr[k].t - cmd_t[i];
        }
        for (int i = 0, k = -1; i < nst; i++) {
            int m = k;
            for (int q = k + 1; q < nf && fr[q].t <= st[i].t; q++)
                if (fr[q].id == master) m = q;
            if (m > k) {
                b2s[nb2s++] = st[i].t - fr[m].t;
                k = m;
            }
        }
        printf("%s: candump %s: %d frames\n", PROG, dump, nf);
        printf("%s: command-to-bus latency: n %d, p50 %lld us, p99 %lld us\n", PROG, nc2b,
               (long long)pct(c2b, nc2b, 0.5), (long long)pct(c2b, nc2b, 0.99));
        printf("%s: bus-to-state latency: n %d, p50 %lld us, p99 %lld us\n", PROG, nb2s,
               (long long)pct(b2s, nb2s, 0.5), (long long)pct(b2s, nb2s, 0.99));
        if (want_wd) {
            /* Measured on the bus alone: the last frame that carried torque to the first motor (the
             * servo's last command taken) to the first zero-torque frame after it. */
            double lsb = (R.t_max - R.t_min) / 4095;
            int last_torque = -1;
            for (int k = 0; k < nf; k++) {
                hrl_mit_cmd_t c;
                if (fr[k].id != ids[0] || fr[k].dlc != 8 || hrl_mit_decode_cmd(&R, fr[k].d, 8, &c) < 0) continue;
                if (fabs(c.t) > lsb) last_torque = k;
            }
            int64_t t_zero = 0;
            for (int k = last_torque + 1; last_torque >= 0 && k < nf; k++) {
                hrl_mit_cmd_t c;
                if (fr[k].id != ids[0] || fr[k].dlc != 8 || hrl_mit_decode_cmd(&R, fr[k].d, 8, &c) < 0) continue;
                if (fabs(c.t) <= lsb && c.kd == 0 && c.kp == 0) {
                    t_zero = fr[k].t;
                    break;
                }
            }
            if (!t_zero) {
                printf("%s: FAIL: no zero-torque frame on the bus after the last torque\n", PROG);
                fail = 1;
            } else {
                printf("%s: watchdog time to zero torque on the bus (last torque frame to the first "
                       "zero-torque frame): %.2f ms\n", PROG, (t_zero - fr[last_torque].t) / 1e3);
            }
        }
        free(c2b);
        free(b2s);
        free(fr);
    }
    free(st);
    free(tr);
    free(cmd_t);
    free(wds);
    printf("%s: %s\n", PROG, fail ? "FAILED" : "all checks held");
    return fail;
}
