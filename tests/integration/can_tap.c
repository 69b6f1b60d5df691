/* can_tap: the bus between hrl-can and hrl-vrobot for tests/integration/fault_can.sh. It forwards
 * the unix seqpacket records both ways, sorts every frame the driver sends (torque, zero, damping,
 * motor mode), floods the driver with foreign frames at a set rate, injects error frames as the
 * kernel delivers them, drives hrl-vrobot's --control FIFO, publishes OPERATOR and forged commands,
 * and hears ROBOT_STATE, JOINT_COMMAND, CAN_STATUS and OPERATOR. A scenario file says what to do
 * when and what must hold; times are measured here, on one clock, and printed, never asserted. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <linux/can/error.h>
#include <math.h>
#include <poll.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "common/config.h"
#include "common/lcm_safe.h"
#include "common/proc.h"
#include "drivers/can_driver.h"
#include "drivers/can_mit.h"
#include "drivers/can_transport.h"
#include "hrl_can_status_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"

extern char **environ;
static const char *PROG = "can_tap";
#define R2D (180.0 / 3.14159265358979323846)

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: can_tap --listen PATH --robot PATH --scenario FILE [OPTIONS]\n"
            "Sits between hrl-can (which connects to unix:PATH of --listen) and hrl-vrobot (listening\n"
            "on --robot PATH), forwards every frame both ways and runs the scenario: one command a line\n"
            "('#' comments), each done in turn while the frames keep flowing:\n"
            "  sleep S                      wait S seconds\n"
            "  mark                         the reference time of the next measurement is now\n"
            "  flood RATE                   foreign frames to the driver at RATE frames/s (0 stops):\n"
            "                               unknown ids, the reply id with a wrong motor byte or a short\n"
            "                               length, remote, extended, a pitch frame of the wrong length,\n"
            "                               error frames (controller warning, bus error)\n"
            "  vrobot LINE                  LINE to hrl-vrobot's --control FIFO (marks)\n"
            "  errframe busoff|restarted    an error frame to the driver as the kernel sends it (marks)\n"
            "  operator CMD                 publish OPERATOR CMD (estop, clear, start, stop, resume; marks)\n"
            "  spawn SHELL-COMMAND          run it (sh -c) without waiting\n"
            "  wait-operator CMD S          until an OPERATOR CMD is heard (from anyone); marks then\n"
            "  forge N                      answer the next N ROBOT_STATEs with a JOINT_COMMAND of 5 N m\n"
            "                               per joint, as a second publisher would\n"
            "  expect-status FIELD VALUE S  until CAN_STATUS FIELD is VALUE (S = 0: it is now); fields\n"
            "                               state (init wait-devices running safe fault estop bus-off),\n"
            "                               watchdog (ok zero damp disabled), motor_ok0/1, motor_error0/1,\n"
            "                               bus_off_count; prints the time since the mark\n"
            "  expect-zero S                until each motor got a frame without torque since the mark\n"
            "                               (kp = 0, |t| <= 1 LSB: zero, or damping if the watchdog was\n"
            "                               there already); prints the time, periods and which it was\n"
            "  expect-torque S              until a torque frame (|t| > 1 LSB or kp > 0) since the mark\n"
            "  expect-forged S              until every command of the last 'forge N' is published (one\n"
            "                               a state heard, so how long it takes depends on the state rate)\n"
            "  window-begin NAME / window-end NAME   count what happens in between; a NAME used again\n"
            "                               adds to its counts (alternate stretches compare fairly)\n"
            "  check NAME FIELD OP VALUE    OP is <=, >= or ==; fields: see the window-end line\n"
            "  check-ratio A B FIELD MIN    window B's FIELD / window A's FIELD >= MIN\n"
            "  check-posture NAME HIP KNEE TOL   the window's mean joint angles within TOL deg\n"
            "  check-flood S                until CAN_STATUS has counted every foreign frame sent since\n"
            "                               the first 'flood' after the last check-flood (frames_bad\n"
            "                               and error_frames, exactly)\n"
            "A failed expectation ends the scenario. Then (or when every line held) the result goes to\n"
            "stdout and to --done FILE, and the frames keep flowing until SIGINT/SIGTERM, so hrl-can can\n"
            "be stopped first (its last frames are printed at exit). Exit status 0 when every line held.\n"
            "Options:\n"
            "  -h, --help             this text\n" HRL_CFG_USAGE
            "      --listen PATH      unix seqpacket socket hrl-can connects to\n"
            "      --robot PATH       hrl-vrobot's socket\n"
            "      --vrobot-ctl FIFO  hrl-vrobot's --control FIFO\n"
            "      --scenario FILE    the scenario\n"
            "      --done FILE        written (0 or 1) when the scenario has ended\n"
            "      --lcm URL          LCM URL (default: [lcm] url, $LCM_DEFAULT_URL, %s)\n"
            "Config: [can], [motor0], [motor1], [pitch] as hrl-can reads them (ids, ranges, period).\n",
            HRL_LCM_DEFAULT_URL);
}

/* ---- counters: cumulative, a window is the difference of two snapshots --------------------- */
typedef struct {
    int64_t t;
    int64_t states, lcm_cmds, forged;
    int64_t drv_frames, drv_cmd0, torque, zero, damp, enter, exit_, other;
    int64_t flood_sent, flood_bad, flood_err, flood_drop, fwd_drop;
    int64_t st_bad, st_err, st_rejected, st_rx; /* latest CAN_STATUS */
    double hip_sum, knee_sum;
} counts_t;

typedef struct {
    char name[32];
    double seconds;
    int parts;
    int64_t max_gap;
    counts_t d; /* the sum of its parts' differences */
} window_t;

static const char *const WFIELDS[] = {"seconds",   "states_hz",  "lcm_cmd_hz", "cmd_frames_hz",
                                      "drv_frames", "torque",     "zero",       "damp",
                                      "enter",      "exit",       "flood_sent", "flood_hz",
                                      "flood_drop", "fwd_drop",   "max_gap_ms", "hip_deg",
                                      "knee_deg",   "frames_bad", "error_frames", "rejected",
                                      "forged",     NULL};

typedef struct {
    hrl_can_cfg_t c;
    double lsb[HRL_CAN_MOTORS];
    lcm_t *lcm;
    hrl_can_tp_t drv, rob;
    int listen_fd, ctl_fd;
    counts_t n;
    /* the latest CAN_STATUS */
    hrl_can_status_t st;
    bool have_st;
    int64_t st_t;
    /* measurement since the mark */
    int64_t mark;
    int64_t zero_at[HRL_CAN_MOTORS], torque_at; /* the first frame without torque, the first with */
    bool zero_damped[HRL_CAN_MOTORS];           /* that first frame was damping, not zero */
    int64_t last_cmd0_t, max_gap;
    int64_t op_heard_t;
    int op_heard_cmd;
    int64_t last_tick;
    int32_t last_trial;
    /* flood */
    double flood_rate;
    int64_t flood_t0, flood_n0;
    counts_t flood_base;
    bool flood_base_set;
    uint32_t rng;
    int forge_left;
    const char *last_kind[4]; /* the driver's last frames, oldest first from nlast */
    int nlast;
    int32_t op_seq;
    /* windows */
    counts_t win_base;
    char win_open[32];
    window_t win[16];
    int nwin;
} tap_t;

static tap_t T;

static int64_t now_us(void) { return hrl_now_us(); }

static uint32_t rnd(tap_t *t)
{
    t->rng ^= t->rng << 13;
    t->rng ^= t->rng >> 17;
    t->rng ^= t->rng << 5;
    return t->rng;
}

/* ---- frames from the driver ------------------------------------------------------------------ */
static void on_driver_frame_kind(tap_t *t, const struct can_frame *f, int64_t now);

static void on_driver_frame(tap_t *t, const struct can_frame *f, int64_t now)
{
    int64_t before[6] = {t->n.torque, t->n.zero, t->n.damp, t->n.enter, t->n.exit_, t->n.other};
    on_driver_frame_kind(t, f, now);
    int64_t after[6] = {t->n.torque, t->n.zero, t->n.damp, t->n.enter, t->n.exit_, t->n.other};
    static const char *const kinds[6] = {"torque", "zero", "damp", "enter", "exit", "other"};
    for (int i = 0; i < 6; i++)
        if (after[i] != before[i]) {
            t->last_kind[t->nlast] = kinds[i];
            t->nlast = (t->nlast + 1) % 4;
        }
}

static void on_driver_frame_kind(tap_t *t, const struct can_frame *f, int64_t now)
{
    t->n.drv_frames++;
    int j = -1;
    for (int k = 0; k < HRL_CAN_MOTORS; k++)
        if ((int)f->can_id == t->c.motor[k].id) j = k;
    if (j < 0 || f->can_dlc != 8) {
        t->n.other++;
        return;
    }
    hrl_mit_special_t s = hrl_mit_decode_special(f->data, 8);
    if (s == HRL_MIT_ENTER) t->n.enter++;
    if (s == HRL_MIT_EXIT) t->n.exit_++;
    if (s != HRL_MIT_NONE) return;
    hrl_mit_cmd_t c;
    if (hrl_mit_decode_cmd(&t->c.motor[j].range, f->data, 8, &c) < 0) {
        t->n.other++;
        return;
    }
    if (j == 0) {
        t->n.drv_cmd0++;
        if (t->last_cmd0_t && now - t->last_cmd0_t > t->max_gap) t->max_gap = now - t->last_cmd0_t;
        t->last_cmd0_t = now;
    }
    bool no_t = fabs(c.t) <= t->lsb[j];
    if (c.kp > 0 || !no_t) {
        t->n.torque++;
        if (!t->torque_at) t->torque_at = now;
    } else if (c.kd > 0) {
        t->n.damp++;
        if (!t->zero_at[j]) t->zero_at[j] = now, t->zero_damped[j] = true;
    } else {
        t->n.zero++;
        if (!t->zero_at[j]) t->zero_at[j] = now, t->zero_damped[j] = false;
    }
}

static void send_drv(tap_t *t, const struct can_frame *f)
{
    if (t->drv.fd < 0 || hrl_can_tp_send(&t->drv, f) != 1) t->n.fwd_drop++;
}

/* ---- the flood ---------------------------------------------------------------------------------- */
static bool own_id(const tap_t *t, int id)
{
    if (id == t->c.master_id || id == t->c.pitch.id) return true;
    for (int j = 0; j < HRL_CAN_MOTORS; j++)
        if (id == t->c.motor[j].id) return true;
    return false;
}

/* One foreign frame of kind k: none of them may read as a reply or a pitch frame, and the error
 * frames are warnings the driver must count and ignore (never bus-off or restarted). */
static void foreign(tap_t *t, int k, struct can_frame *f, bool *is_err)
{
    memset(f, 0, sizeof *f);
    *is_err = false;
    for (int i = 0; i < 8; i++) f->data[i] = (uint8_t)rnd(t);
    f->can_dlc = 8;
    switch (k % 8) {
    case 0:
    case 7: {
        int id;
        do id = 0x100 + (int)(rnd(t) % 0x700);
        while (own_id(t, id));
        f->can_id = (canid_t)id;
        if (k % 8 == 7) f->can_dlc = 0;
        break;
    }
    case 1: /* the reply id, a motor byte no motor has */
        f->can_id = (canid_t)t->c.master_id;
        do f->data[0] = (uint8_t)rnd(t);
        while (own_id(t, f->data[0]));
        break;
    case 2: /* the reply id, a real motor's byte, too short to be a reply */
        f->can_id = (canid_t)t->c.master_id;
        f->data[0] = (uint8_t)t->c.motor[rnd(t) % HRL_CAN_MOTORS].id;
        f->can_dlc = (uint8_t)(1 + rnd(t) % 5);
        break;
    case 3: /* a remote request on the reply id */
        f->can_id = (canid_t)t->c.master_id | CAN_RTR_FLAG;
        break;
    case 4: f->can_id = CAN_EFF_FLAG | (rnd(t) & CAN_EFF_MASK); break;
    case 5: /* the pitch sensor's id with the wrong length */
        f->can_id = (canid_t)t->c.pitch.id;
        f->can_dlc = (uint8_t)(t->c.pitch.dlc == 8 ? 2 : 8);
        break;
    case 6: /* as the kernel reports them: controller warnings and protocol errors */
        memset(f->data, 0, 8);
        *is_err = true;
        if (rnd(t) & 1) {
            f->can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
            f->data[1] = CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING;
        } else {
            f->can_id = CAN_ERR_FLAG | CAN_ERR_PROT | CAN_ERR_BUSERROR;
            f->data[2] = CAN_ERR_PROT_FORM;
        }
        f->can_dlc = CAN_ERR_DLC;
        break;
    }
}

static void flood(tap_t *t, int64_t now)
{
    if (t->flood_rate <= 0 || t->drv.fd < 0) return;
    int64_t due = (int64_t)((double)(now - t->flood_t0) * 1e-6 * t->flood_rate);
    while (t->flood_n0 < due) {
        struct can_frame f;
        bool err;
        foreign(t, (int)(t->flood_n0 % 8), &f, &err);
        t->flood_n0++;
        if (hrl_can_tp_send(&t->drv, &f) != 1) {
            t->n.flood_drop++;
            continue;
        }
        t->n.flood_sent++;
        if (err) t->n.flood_err++;
        else t->n.flood_bad++;
    }
}

/* ---- LCM ------------------------------------------------------------------------------------------ */
static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hrl_robot_state_t *s, void *u)
{
    (void)rb;
    (void)ch;
    tap_t *t = u;
    if (s->source != HRL_ROBOT_STATE_T_SOURCE_CAN) return;
    t->n.states++;
    t->n.hip_sum += s->theta[1] * R2D;
    t->n.knee_sum += s->theta[2] * R2D;
    t->last_tick = s->tick;
    t->last_trial = s->trial;
    if (t->forge_left > 0) {
        hrl_joint_command_t c = {.utime = now_us(), .tick = s->tick, .trial = s->trial,
                                 .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE, .tau = {5.0, 5.0}};
        hrl_joint_command_t_publish(t->lcm, "JOINT_COMMAND", &c);
        t->forge_left--;
        t->n.forged++;
    }
}

static void on_cmd(const lcm_recv_buf_t *rb, const char *ch, const hrl_joint_command_t *c, void *u)
{
    (void)rb;
    (void)ch;
    (void)c;
    ((tap_t *)u)->n.lcm_cmds++;
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const hrl_can_status_t *s, void *u)
{
    (void)rb;
    (void)ch;
    tap_t *t = u;
    t->st = *s;
    t->have_st = true;
    t->st_t = now_us();
    t->n.st_bad = s->frames_bad;
    t->n.st_err = s->error_frames;
    t->n.st_rejected = s->rejected;
    t->n.st_rx = s->frames_rx;
}

static void on_operator(const lcm_recv_buf_t *rb, const char *ch, const hrl_operator_t *op, void *u)
{
    (void)rb;
    (void)ch;
    tap_t *t = u;
    t->op_heard_t = now_us();
    t->op_heard_cmd = op->command;
}

/* ---- the scenario ------------------------------------------------------------------------------ */
static const char *const STATES[] = {"init", "wait-devices", "running", "safe", "fault", "estop", "bus-off", NULL};
static const char *const WDS[] = {"ok", "zero", "damp", "disabled", NULL};
static const char *const OPS[] = {"", "start", "stop", "estop", "resume", "clear", "quit", NULL};

static int lookup(const char *const *names, const char *s)
{
    for (int i = 0; names[i]; i++)
        if (!strcmp(names[i], s)) return i;
    return -1;
}

static void mark(tap_t *t, int64_t now)
{
    t->mark = now;
    for (int j = 0; j < HRL_CAN_MOTORS; j++) t->zero_at[j] = 0;
    t->torque_at = 0;
}

static double ms_since_mark(const tap_t *t, int64_t at) { return (double)(at - t->mark) / 1e3; }

static int status_field(const tap_t *t, const char *field, const char *value, long *have, long *want)
{
    const hrl_can_status_t *s = &t->st;
    char *end;
    if (!strcmp(field, "state")) *have = s->state, *want = lookup(STATES, value);
    else if (!strcmp(field, "watchdog")) *have = s->watchdog, *want = lookup(WDS, value);
    else {
        *want = strtol(value, &end, 10);
        if (*end) return -1;
        if (!strcmp(field, "motor_ok0")) *have = s->motor_ok[0];
        else if (!strcmp(field, "motor_ok1")) *have = s->motor_ok[1];
        else if (!strcmp(field, "motor_error0")) *have = s->motor_error[0];
        else if (!strcmp(field, "motor_error1")) *have = s->motor_error[1];
        else if (!strcmp(field, "bus_off_count")) *have = s->bus_off_count;
        else return -1;
    }
    return *want < 0 ? -1 : 0;
}

/* A window may be opened and closed several times under one name: its counts add up, so flooded
 * and quiet stretches can alternate and the machine's slow moments fall on both alike. */
static double wfield(const window_t *w, int i)
{
    const counts_t *d = &w->d;
    double s = w->seconds, nst = (double)d->states;
    switch (i) {
    case 0: return s;
    case 1: return nst / s;
    case 2: return (double)d->lcm_cmds / s;
    case 3: return (double)d->drv_cmd0 / s;
    case 4: return (double)d->drv_frames;
    case 5: return (double)d->torque;
    case 6: return (double)d->zero;
    case 7: return (double)d->damp;
    case 8: return (double)d->enter;
    case 9: return (double)d->exit_;
    case 10: return (double)d->flood_sent;
    case 11: return (double)d->flood_sent / s;
    case 12: return (double)d->flood_drop;
    case 13: return (double)d->fwd_drop;
    case 14: return (double)w->max_gap / 1e3;
    case 15: return nst > 0 ? d->hip_sum / nst : NAN;
    case 16: return nst > 0 ? d->knee_sum / nst : NAN;
    case 17: return (double)d->st_bad;
    case 18: return (double)d->st_err;
    case 19: return (double)d->st_rejected;
    case 20: return (double)d->forged;
    default: return NAN;
    }
}

static void window_end(tap_t *t, const char *name, int64_t now)
{
    const counts_t *a = &t->win_base, *b = &t->n;
    window_t *w = NULL;
    for (int i = 0; i < t->nwin && !w; i++)
        if (!strcmp(t->win[i].name, name)) w = &t->win[i];
    if (!w) {
        w = &t->win[t->nwin < 16 ? t->nwin++ : 15];
        memset(w, 0, sizeof *w);
        snprintf(w->name, sizeof w->name, "%s", name);
    }
    counts_t *d = &w->d;
    w->seconds += (double)(now - a->t) * 1e-6;
    w->parts++;
    if (t->max_gap > w->max_gap) w->max_gap = t->max_gap;
#define ADD(f) d->f += b->f - a->f
    ADD(states); ADD(lcm_cmds); ADD(forged); ADD(drv_frames); ADD(drv_cmd0); ADD(torque); ADD(zero);
    ADD(damp); ADD(enter); ADD(exit_); ADD(other); ADD(flood_sent); ADD(flood_bad); ADD(flood_err);
    ADD(flood_drop); ADD(fwd_drop); ADD(st_bad); ADD(st_err); ADD(st_rejected); ADD(st_rx);
    ADD(hip_sum); ADD(knee_sum);
#undef ADD
    printf("%s: window %s (%d part%s):", PROG, name, w->parts, w->parts > 1 ? "s" : "");
    for (int i = 0; WFIELDS[i]; i++) printf(" %s %.6g", WFIELDS[i], wfield(w, i));
    printf("\n");
    t->win_open[0] = 0;
}

static const window_t *window(const tap_t *t, const char *name)
{
    for (int i = t->nwin - 1; i >= 0; i--)
        if (!strcmp(t->win[i].name, name)) return &t->win[i];
    return NULL;
}

static int publish_operator(tap_t *t, int cmd)
{
    char origin[64];
    snprintf(origin, sizeof origin, "can_tap:%d", (int)getpid());
    hrl_operator_t op = {.utime = hrl_wall_us(), .seq = ++t->op_seq, .command = (int8_t)cmd, .origin = origin};
    return hrl_operator_t_publish(t->lcm, "OPERATOR", &op);
}

typedef struct {
    char **lines;
    int n, pc;
    int64_t started; /* when the current line began (its timeout counts from here) */
    bool began;
    int fail;
} script_t;

#define FAIL(...)                                                                                  \
    do {                                                                                           \
        printf("%s: FAIL: line %d: ", PROG, sc->pc + 1);                                           \
        printf(__VA_ARGS__);                                                                       \
        printf("\n");                                                                              \
        sc->fail = 1;                                                                              \
        return 1;                                                                                  \
    } while (0)

/* Runs the current line: 1 when it is done (go to the next), 0 when it waits. */
static int step_line(tap_t *t, script_t *sc, int64_t now)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", sc->lines[sc->pc]);
    char *save = NULL, *cmd = strtok_r(buf, " \t", &save);
    if (!cmd || cmd[0] == '#') return 1;
    char *a[6] = {0};
    for (int i = 0; i < 6; i++) a[i] = strtok_r(NULL, " \t", &save);
    const char *rest = sc->lines[sc->pc] + (size_t)(cmd - buf) + strlen(cmd);
    while (*rest == ' ' || *rest == '\t') rest++;
    double waited = (double)(now - sc->started) * 1e-6;
    double limit = 0;

    if (!strcmp(cmd, "sleep") && a[0]) return waited >= atof(a[0]);
    if (!strcmp(cmd, "mark")) {
        mark(t, now);
        return 1;
    }
    if (!strcmp(cmd, "flood") && a[0]) {
        t->flood_rate = atof(a[0]);
        t->flood_t0 = now;
        t->flood_n0 = 0;
        /* check-flood counts from the first flood after the last check-flood */
        if (t->flood_rate > 0 && !t->flood_base_set) {
            t->flood_base = t->n;
            t->flood_base_set = true;
        }
        printf("%s: flood %.0f frames/s\n", PROG, t->flood_rate);
        return 1;
    }
    if (!strcmp(cmd, "vrobot") && *rest) {
        char l[300];
        int len = snprintf(l, sizeof l, "%s\n", rest);
        if (t->ctl_fd < 0 || write(t->ctl_fd, l, (size_t)len) != len) FAIL("cannot write to hrl-vrobot's FIFO");
        mark(t, now);
        printf("%s: vrobot: %s\n", PROG, rest);
        return 1;
    }
    if (!strcmp(cmd, "errframe") && a[0]) {
        struct can_frame f;
        memset(&f, 0, sizeof f);
        f.can_dlc = CAN_ERR_DLC;
        if (!strcmp(a[0], "busoff")) f.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
        else if (!strcmp(a[0], "restarted")) f.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
        else FAIL("errframe busoff|restarted");
        if (t->drv.fd < 0 || hrl_can_tp_send(&t->drv, &f) != 1) FAIL("cannot send the error frame");
        mark(t, now);
        printf("%s: error frame %s sent\n", PROG, a[0]);
        return 1;
    }
    if (!strcmp(cmd, "operator") && a[0]) {
        int c = lookup(OPS, a[0]);
        if (c <= 0) FAIL("unknown operator command %s", a[0]);
        if (publish_operator(t, c) != 0) FAIL("OPERATOR publish failed");
        mark(t, now_us());
        printf("%s: OPERATOR %s published\n", PROG, a[0]);
        return 1;
    }
    if (!strcmp(cmd, "spawn") && *rest) {
        pid_t pid;
        fflush(stdout);
        char *argv[] = {(char *)"sh", (char *)"-c", (char *)rest, NULL};
        if (posix_spawn(&pid, "/bin/sh", NULL, NULL, argv, environ) != 0) FAIL("cannot spawn %s", rest);
        printf("%s: spawned: %s\n", PROG, rest);
        return 1;
    }
    if (!strcmp(cmd, "wait-operator") && a[0] && a[1]) {
        int c = lookup(OPS, a[0]);
        if (!sc->began) t->op_heard_t = 0;
        sc->began = true;
        if (t->op_heard_t && t->op_heard_cmd == c) {
            mark(t, t->op_heard_t);
            printf("%s: OPERATOR %s heard\n", PROG, a[0]);
            return 1;
        }
        if (waited > atof(a[1])) FAIL("no OPERATOR %s within %s s", a[0], a[1]);
        return 0;
    }
    if (!strcmp(cmd, "forge") && a[0]) {
        t->forge_left = atoi(a[0]);
        return 1;
    }
    if (!strcmp(cmd, "expect-forged") && a[0]) {
        if (t->forge_left == 0) return 1;
        if (waited > atof(a[0])) FAIL("%d forged commands not sent within %s s (too few states heard)",
                                      t->forge_left, a[0]);
        return 0;
    }
    if (!strcmp(cmd, "expect-status") && a[0] && a[1] && a[2]) {
        long have, want;
        if (!t->have_st) {
            if (waited > atof(a[2])) FAIL("no CAN_STATUS heard");
            return 0;
        }
        if (status_field(t, a[0], a[1], &have, &want) < 0) FAIL("unknown field or value: %s %s", a[0], a[1]);
        if (have == want) {
            printf("%s: ok: CAN_STATUS %s %s, %.1f ms after the mark\n", PROG, a[0], a[1], ms_since_mark(t, t->st_t));
            return 1;
        }
        if (waited > atof(a[2])) FAIL("CAN_STATUS %s is %ld, wanted %s (%ld)", a[0], have, a[1], want);
        return 0;
    }
    if (!strcmp(cmd, "expect-zero") && a[0]) {
        limit = atof(a[0]);
        bool all = true;
        int64_t last = 0;
        for (int j = 0; j < HRL_CAN_MOTORS; j++) {
            all = all && t->zero_at[j];
            if (t->zero_at[j] > last) last = t->zero_at[j];
        }
        if (all) {
            double ms = ms_since_mark(t, last);
            printf("%s: ok: no torque to any motor on the transport %.2f ms after the mark (%.1f periods; "
                   "first frames: %s, %s)\n", PROG, ms, ms * 1e3 / t->c.period_us,
                   t->zero_damped[0] ? "damping" : "zero", t->zero_damped[1] ? "damping" : "zero");
            return 1;
        }
        if (waited > limit) FAIL("no frame without torque to every motor within %.1f s of the mark", limit);
        return 0;
    }
    if (!strcmp(cmd, "expect-torque") && a[0]) {
        if (t->torque_at) {
            printf("%s: ok: torque frames again %.2f ms after the mark\n", PROG, ms_since_mark(t, t->torque_at));
            return 1;
        }
        if (waited > atof(a[0])) FAIL("no torque frame within %s s of the mark", a[0]);
        return 0;
    }
    if (!strcmp(cmd, "window-begin") && a[0]) {
        t->win_base = t->n;
        t->win_base.t = now;
        t->max_gap = 0;
        t->last_cmd0_t = 0;
        snprintf(t->win_open, sizeof t->win_open, "%s", a[0]);
        return 1;
    }
    if (!strcmp(cmd, "window-end") && a[0]) {
        if (strcmp(t->win_open, a[0])) FAIL("window %s is not open", a[0]);
        window_end(t, a[0], now);
        return 1;
    }
    if ((!strcmp(cmd, "check") && a[3]) || (!strcmp(cmd, "check-ratio") && a[3])) {
        bool ratio = cmd[5] == '-';
        const window_t *w = window(t, a[0]), *w2 = ratio ? window(t, a[1]) : NULL;
        const char *field = ratio ? a[2] : a[1];
        int fi = lookup(WFIELDS, field);
        if (!w || (ratio && !w2) || fi < 0) FAIL("no such window or field");
        double x = ratio ? wfield(w2, fi) / wfield(w, fi) : wfield(w, fi), v = atof(a[3]);
        const char *op = ratio ? ">=" : a[2];
        bool ok = !strcmp(op, "<=") ? x <= v : !strcmp(op, ">=") ? x >= v : !strcmp(op, "==") ? x == v : false;
        if (ratio)
            printf("%s: %s: %s %s / %s = %.3f (at least %g)\n", PROG, ok ? "ok" : "FAIL", field, a[1], a[0], x, v);
        else
            printf("%s: %s: window %s %s %.6g %s %g\n", PROG, ok ? "ok" : "FAIL", a[0], field, x, op, v);
        if (!ok) FAIL("check does not hold");
        return 1;
    }
    if (!strcmp(cmd, "check-posture") && a[3]) {
        const window_t *w = window(t, a[0]);
        if (!w) FAIL("no window %s", a[0]);
        double hip = wfield(w, lookup(WFIELDS, "hip_deg")), knee = wfield(w, lookup(WFIELDS, "knee_deg"));
        bool ok = fabs(hip - atof(a[1])) <= atof(a[3]) && fabs(knee - atof(a[2])) <= atof(a[3]);
        printf("%s: %s: window %s posture hip %.2f knee %.2f deg (target %s, %s within %s)\n", PROG,
               ok ? "ok" : "FAIL", a[0], hip, knee, a[1], a[2], a[3]);
        if (!ok) FAIL("posture not held");
        return 1;
    }
    if (!strcmp(cmd, "check-flood") && a[0]) {
        int64_t bad = t->n.st_bad - t->flood_base.st_bad, err = t->n.st_err - t->flood_base.st_err;
        int64_t sb = t->n.flood_bad - t->flood_base.flood_bad, se = t->n.flood_err - t->flood_base.flood_err;
        if (bad == sb && err == se) {
            t->flood_base_set = false;
            printf("%s: ok: CAN_STATUS counted every foreign frame: frames_bad +%lld, error_frames +%lld "
                   "(%lld dropped by the socket, not sent)\n",
                   PROG, (long long)bad, (long long)err, (long long)(t->n.flood_drop - t->flood_base.flood_drop));
            return 1;
        }
        if (waited > atof(a[0]))
            FAIL("CAN_STATUS frames_bad +%lld error_frames +%lld, sent %lld bad and %lld error frames",
                 (long long)bad, (long long)err, (long long)sb, (long long)se);
        return 0;
    }
    FAIL("cannot read: %s", sc->lines[sc->pc]);
}

static void run_script(tap_t *t, script_t *sc, int64_t now)
{
    while (sc->pc < sc->n && !sc->fail) {
        if (!sc->began) sc->started = now;
        int done = step_line(t, sc, now);
        if (sc->fail) return;
        if (!done) {
            sc->began = true;
            return;
        }
        sc->pc++;
        sc->began = false;
    }
}

static void load_script(script_t *sc, const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) hrl_die(PROG, "%s: %s", path, strerror(errno));
    char line[512];
    int cap = 0;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = 0;
        if (sc->n == cap) {
            cap = cap ? 2 * cap : 64;
            sc->lines = realloc(sc->lines, (size_t)cap * sizeof *sc->lines);
            if (!sc->lines) hrl_die(PROG, "out of memory");
        }
        sc->lines[sc->n++] = strdup(line);
    }
    fclose(f);
}

/* A socket queue of a few hundred records would drop real frames whenever hrl-can stalls for a few
 * ms under the flood; the test is about the driver, not about this queue, so it is made large
 * (SO_SNDBUFFORCE works as root in the test's namespace; otherwise the default stays). */
static void big_buffer(int fd)
{
    int sz = 8 << 20;
    if (setsockopt(fd, SOL_SOCKET, SO_SNDBUFFORCE, &sz, sizeof sz) < 0)
        (void)setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sz, sizeof sz);
}

int main(int argc, char **argv)
{
    enum { O_LISTEN = 2000, O_ROBOT, O_CTL, O_SCEN, O_LCM, O_DONE };
    static const struct option lo[] = {{"help", no_argument, NULL, 'h'}, HRL_CFG_LONG_OPTIONS,
                                       {"listen", required_argument, NULL, O_LISTEN},
                                       {"robot", required_argument, NULL, O_ROBOT},
                                       {"vrobot-ctl", required_argument, NULL, O_CTL},
                                       {"scenario", required_argument, NULL, O_SCEN},
                                       {"lcm", required_argument, NULL, O_LCM},
                                       {"done", required_argument, NULL, O_DONE},
                                       {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *listen_path = NULL, *robot = NULL, *ctl = NULL, *scen = NULL, *url_cli = NULL, *done = NULL;
    int opt;
    while ((opt = getopt_long(argc, argv, "hc:", lo, NULL)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case 'h': usage(stdout); return 0;
        case O_LISTEN: listen_path = optarg; break;
        case O_ROBOT: robot = optarg; break;
        case O_CTL: ctl = optarg; break;
        case O_SCEN: scen = optarg; break;
        case O_LCM: url_cli = optarg; break;
        case O_DONE: done = optarg; break;
        default: usage(stderr); return 1;
        }
    }
    if (optind < argc) hrl_die(PROG, "unexpected argument '%s' (see -h)", argv[optind]);
    if (!listen_path || !robot || !scen) hrl_die(PROG, "--listen, --robot and --scenario are needed (see -h)");
    tap_t *t = &T;
    char err[512];
    if (hrl_can_cfg_read(&t->c, cfg, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    (void)hrl_cfg_double(cfg, "can", "status_hz", 10.0, 0.1, 1000.0); /* hrl-can's, known here too */
    const char *url = hrl_lcm_url(url_cli, hrl_cfg_string(cfg, "lcm", "url", NULL));
    static const char *const owned[] = {"can", "motor0", "motor1", "pitch", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    for (int j = 0; j < HRL_CAN_MOTORS; j++)
        t->lsb[j] = (t->c.motor[j].range.t_max - t->c.motor[j].range.t_min) / ((1 << HRL_MIT_T_BITS) - 1);
    t->rng = 0x9e3779b9u;
    t->drv.fd = -1;
    t->ctl_fd = -1;
    script_t sc = {0};
    load_script(&sc, scen);

    if (hrl_can_tp_connect_unix(&t->rob, robot, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    big_buffer(t->rob.fd);
    if (hrl_can_tp_listen_unix(&t->listen_fd, listen_path, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    if (ctl && (t->ctl_fd = open(ctl, O_WRONLY | O_NONBLOCK | O_CLOEXEC)) < 0)
        hrl_die(PROG, "--vrobot-ctl %s: %s", ctl, strerror(errno));
    t->lcm = lcm_create(url);
    if (!t->lcm) hrl_die(PROG, "cannot open LCM at %s", url);
    hrl_robot_state_t_subscribe(t->lcm, "ROBOT_STATE", on_state, t);
    hrl_joint_command_t_subscribe(t->lcm, "JOINT_COMMAND", on_cmd, t);
    hrl_can_status_t_subscribe(t->lcm, "CAN_STATUS", on_status, t);
    if (!hrl_subscribe_operator(t->lcm, "OPERATOR", on_operator, t)) hrl_die(PROG, "LCM subscribe failed");
    hrl_proc_signals();
    setvbuf(stdout, NULL, _IOLBF, 0); /* spawned tools write to the same file */
    int lcm_fd = lcm_get_fileno(t->lcm), rc = 0;
    mark(t, now_us());

    bool ended = false;
    while (hrl_running) {
        struct pollfd p[3] = {{.fd = t->rob.fd, .events = POLLIN},
                              {.fd = lcm_fd, .events = POLLIN},
                              {.fd = t->drv.fd >= 0 ? t->drv.fd : t->listen_fd, .events = POLLIN}};
        /* 0.2 ms: the flood's pacing and the scenario's timeouts need no finer grain */
        struct timespec ts = {0, 200000};
        int r = ppoll(p, 3, &ts, NULL);
        if (r < 0 && errno != EINTR) hrl_die(PROG, "poll: %s", strerror(errno));
        int64_t now = now_us();
        struct can_frame f;
        int got;
        if (t->drv.fd < 0) {
            if ((p[2].revents & POLLIN) && hrl_can_tp_accept_unix(&t->drv, t->listen_fd) > 0) big_buffer(t->drv.fd);
        } else {
            while ((got = hrl_can_tp_recv(&t->drv, &f)) == 1) {
                on_driver_frame(t, &f, now);
                if (hrl_can_tp_send(&t->rob, &f) != 1) t->n.fwd_drop++;
            }
            if (got < 0) {
                printf("%s: the driver left\n", PROG);
                hrl_can_tp_close(&t->drv);
            }
        }
        while ((got = hrl_can_tp_recv(&t->rob, &f)) == 1) send_drv(t, &f);
        if (got < 0) hrl_die(PROG, "the robot's socket: %s", errno ? strerror(errno) : "closed");
        if (p[1].revents & POLLIN) lcm_handle_timeout(t->lcm, 0);
        flood(t, now);
        run_script(t, &sc, now_us());
        while (waitpid(-1, NULL, WNOHANG) > 0) {}
        if (!ended && (sc.pc >= sc.n || sc.fail)) {
            ended = true;
            rc = sc.fail;
            printf("%s: scenario %s\n", PROG, rc ? "FAILED" : "done, every line held");
            fflush(stdout);
            FILE *df = done ? fopen(done, "w") : NULL;
            if (df) {
                fprintf(df, "%d\n", rc);
                fclose(df);
            }
        }
    }
    if (!ended) {
        printf("%s: FAIL: stopped by a signal at line %d\n", PROG, sc.pc + 1);
        rc = 1;
    }
    printf("%s: driver frames %lld (torque %lld, zero %lld, damp %lld, enter %lld, exit %lld, other %lld), "
           "foreign frames sent %lld (dropped %lld), forwarding drops %lld\n",
           PROG, (long long)t->n.drv_frames, (long long)t->n.torque, (long long)t->n.zero,
           (long long)t->n.damp, (long long)t->n.enter, (long long)t->n.exit_, (long long)t->n.other,
           (long long)t->n.flood_sent, (long long)t->n.flood_drop, (long long)t->n.fwd_drop);
    printf("%s: the driver's last frames:", PROG);
    for (int i = 0; i < 4; i++) printf(" %s", t->last_kind[(t->nlast + i) % 4] ? t->last_kind[(t->nlast + i) % 4] : "-");
    printf("\n%s: %s\n", PROG, rc ? "FAILED" : "every line held");
    hrl_can_tp_close(&t->drv);
    hrl_can_tp_close(&t->rob);
    close(t->listen_fd);
    unlink(listen_path);
    if (t->ctl_fd >= 0) close(t->ctl_fd);
    lcm_destroy(t->lcm);
    for (int i = 0; i < sc.n; i++) free(sc.lines[i]);
    free(sc.lines);
    hrl_cfg_free(cfg);
    return rc;
}
