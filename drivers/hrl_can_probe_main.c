/* hrl-can-probe: the bring-up tool (issue 18 item 8).
 *   scan (the default): sends "exit motor mode" (FD, harmless to a disabled motor) to each id of a
 *     range and reports who answers: the reply id convention, the reply length, position, velocity,
 *     torque, temperature and error code;
 *   hold / jog JOINT: holds the posture, or moves one joint slowly, only while the dead-man key
 *     keeps coming (drivers/probe_motion.h has the logic, pure);
 *   measure JOINT: the joint's sign, gear and offset from a known rotation by hand, printed as the
 *     config lines to paste. */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/proc.h"
#include "drivers/can_driver.h"
#include "drivers/can_probe.h"
#include "drivers/can_transport.h"
#include "drivers/probe_motion.h"

static const char *PROG = "hrl-can-probe";
#define R2D (180.0 / 3.14159265358979323846)

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: hrl-can-probe [OPTIONS] [scan]\n"
            "       hrl-can-probe [OPTIONS] hold\n"
            "       hrl-can-probe [OPTIONS] jog hip|knee [--travel DEG] [--rate DEG/S]\n"
            "       hrl-can-probe [OPTIONS] measure hip|knee --turn DEG [--from DEG]\n"
            "The bring-up tool (docs/operating.md section 1).\n"
            "scan: sends FD (exit motor mode) to each id A..B (--ids, default 1-16) in turn and reports\n"
            "  each answer: the id it came on ([can] master_id: the bgkatz firmware; the motor's own id:\n"
            "  CubeMars AK V1.x MIT mode), its length (6 bytes, or 8 with temperature and error code),\n"
            "  position, velocity and torque (decoded with the ranges of the [motorN] of that id, else\n"
            "  [motor0]'s), temperature and error code. Ids that say nothing within --wait-ms (default\n"
            "  20) are listed as silent (hold, jog and measure ask both motors every --wait-ms for 1 s\n"
            "  before they give up). FD takes a motor out of motor mode: do not run any mode while\n"
            "  hrl-can drives the motors.\n"
            "hold: both motors ([motor0] hip, [motor1] knee) go to motor mode when the dead-man key is\n"
            "  first pressed (till then: disabled, polled with FD); while it is held, a PD ([probe] hold_kp, hold_kd, at the joint) holds the posture the joints had when\n"
            "  it was taken, the torque clamped to [probe] tau_max; otherwise zero torque (limp).\n"
            "jog JOINT: as hold, and JOINT's target moves at --rate ([probe] jog_rate_deg_s, at most\n"
            "  jog_rate_max_deg_s) by --travel ([probe] jog_travel_deg, signed, at most\n"
            "  jog_travel_max_deg) in all, never past JOINT's soft limits ([motorN] joint_min_deg,\n"
            "  joint_max_deg); then it holds there. A lapse of the dead-man keeps the travel's end.\n"
            "The dead-man: SPACE. Keep it held (the terminal's auto-repeat) or press it again and again:\n"
            "  with no key for [probe] deadman_timeout_s (0.2 s) the motors get zero torque until it\n"
            "  comes again (re-taken where the joints are then: no jump back). Any other key, end of\n"
            "  input, SIGINT or SIGTERM ends the mode, as does a motor silent for [probe] silent_s (1 s;\n"
            "  an answer older than [can] reply_timeout_periods, at least 50 ms, means zero torque until\n"
            "  a fresh one) or reporting an error or more than [can] temp_max_c: zero torque to each\n"
            "  motor, then FD (exit motor mode). The\n"
            "  keys come from stdin (a terminal is put in raw mode and restored), or from --deadman-fd\n"
            "  N; a pipe, a FIFO or a pty works as well (each byte is a key: the tests use this).\n"
            "measure JOINT: the motors stay disabled (polled with FD every 10 ms). Keep JOINT still and\n"
            "  press Enter; turn it by hand by --turn DEG (signed, in the joint's own convention: the\n"
            "  angle the robot model uses, docs/can.md) and hold it there; press Enter again. It prints\n"
            "  the [motorN] sign and gear lines (joint = sign * (motor / gear - offset)) and, with --from\n"
            "  DEG (the joint's angle at the first Enter: a known posture), offset_deg, to paste into\n"
            "  config/can.ini. 'q' or end of input aborts.\n"
            "\n"
            "Options:\n"
            "  -h, --help             this text\n" HRL_CLI_USAGE HRL_CFG_USAGE
            "  -i, --interface IF     SocketCAN interface or unix:PATH (default: [can] interface)\n"
            "      --ids A-B          scan: the id range (1..2047)\n"
            "      --wait-ms N        how long to wait for each answer (1..10000)\n"
            "      --deadman-fd N     hold/jog: read the keys from file descriptor N (default 0)\n"
            "      --timeout S        the dead-man timeout ([probe] deadman_timeout_s, 0.02..1)\n"
            "      --tau-max NM       the torque clamp at the joint ([probe] tau_max, at most [can] tau_max)\n"
            "      --travel DEG       jog: the whole travel, signed\n"
            "      --rate DEG/S       jog: the target's speed\n"
            "      --turn DEG         measure: the known rotation, signed\n"
            "      --from DEG         measure: the joint's angle at the first mark (gives offset_deg)\n"
            "Config: [can], [motor0], [motor1] as hrl-can reads them (config/can.ini), and [probe]\n"
            "(config/probe.ini: deadman_timeout_s, silent_s, tau_max, hold_kp, hold_kd, jog_rate_deg_s,\n"
            "jog_rate_max_deg_s, jog_travel_deg, jog_travel_max_deg).\n"
            "Exit status: scan: 0 when at least one motor answered, 3 when none did; hold/jog/measure:\n"
            "0 when the operator ended it (key, end of input, signal; measure: printed), 3 when a motor\n"
            "was silent or at fault, or measure saw no motion; 1 on bad input or a bus failure;\n"
            HRL_CLI_EXIT_USAGE ".\n");
}

/* ---- the bus -------------------------------------------------------------------------------- */

typedef struct {
    const hrl_can_motor_cfg_t *mc;
    hrl_mit_unwrap_t uw;
    bool have;
    int64_t reply_us;
    double motor_p;     /* unwrapped motor rad */
    double pos, vel;    /* joint side */
    double temp_c;
    int error, dlc;
} motor_t;

static hrl_can_cfg_t C;
static hrl_can_tp_t TP;
static motor_t M[HRL_CAN_MOTORS];

/* A full queue (the bus busy, a slow peer) is waited out for up to 100 ms: the last frames of a
 * mode (zero torque, FD) must not be dropped. */
static void send_frame(int id, const uint8_t d[8])
{
    struct can_frame f = {.can_id = (canid_t)id, .can_dlc = 8};
    memcpy(f.data, d, 8);
    int64_t until = hrl_now_us() + 100000;
    int r;
    while ((r = hrl_can_tp_send(&TP, &f)) == 0 && hrl_now_us() < until) {
        struct pollfd p = {.fd = TP.fd, .events = POLLOUT};
        poll(&p, 1, 5);
    }
    if (r < 0) hrl_warn(PROG, "send to id %d on %s: %s", id, C.ifname, strerror(errno));
    else if (r == 0) hrl_warn(PROG, "send to id %d on %s: the queue stayed full for 100 ms: frame dropped", id, C.ifname);
}

static void send_special(int j, hrl_mit_special_t s)
{
    uint8_t d[8];
    hrl_mit_encode_special(s, d);
    send_frame(M[j].mc->id, d);
}

/* A command with only a feed-forward torque (kp = kd = 0 in the motor: the PD runs here, so its
 * torque is the clamped one). */
static void send_torque(int j, double tau_joint)
{
    hrl_mit_cmd_t cmd = {.t = hrl_probe_motor_torque(tau_joint, M[j].mc->sign, M[j].mc->gear)};
    uint8_t d[8];
    hrl_mit_encode_cmd(&M[j].mc->range, &cmd, d);
    send_frame(M[j].mc->id, d);
}

/* Reads every waiting frame; the replies of the two motors update M. -1 on a bus failure. */
static int read_bus(int64_t now)
{
    struct can_frame f;
    int g;
    while ((g = hrl_can_tp_recv(&TP, &f)) == 1) {
        for (int j = 0; j < HRL_CAN_MOTORS; j++) {
            hrl_can_probe_t q;
            motor_t *m = &M[j];
            if (!hrl_can_probe_match(&f, m->mc->id, C.master_id, &m->mc->range, &q)) continue;
            m->motor_p = hrl_mit_unwrap(&m->uw, &m->mc->range, q.p);
            m->pos = hrl_probe_joint_from_motor(m->motor_p, m->mc->sign, m->mc->gear, m->mc->offset);
            m->vel = m->mc->sign * q.v / m->mc->gear;
            m->temp_c = q.temp_c;
            m->error = q.dlc == 8 ? q.error : 0;
            m->dlc = q.dlc;
            m->have = true;
            m->reply_us = now;
        }
    }
    if (g < 0) {
        hrl_warn(PROG, "receive on %s: %s", C.ifname, errno ? strerror(errno) : "peer closed");
        return -1;
    }
    return 0;
}

/* Waits up to ms for the bus; reads what came. */
static int wait_bus(int ms)
{
    int64_t until = hrl_now_us() + (int64_t)ms * 1000;
    while (hrl_running) {
        int64_t now = hrl_now_us();
        if (now >= until) return 0;
        struct pollfd p = {.fd = TP.fd, .events = POLLIN};
        int r = poll(&p, 1, (int)((until - now) / 1000) + 1);
        if (r < 0 && errno != EINTR) return -1;
        if (r > 0 && read_bus(hrl_now_us()) < 0) return -1;
    }
    return 0;
}

static const char *joint_name(int j) { return j ? "knee" : "hip"; }

static int parse_joint(const char *s)
{
    if (!strcmp(s, "hip") || !strcmp(s, "0")) return 0;
    if (!strcmp(s, "knee") || !strcmp(s, "1")) return 1;
    hrl_die(PROG, "joint '%s': want hip (motor0) or knee (motor1)", s);
}

/* FD to each motor, every wait_ms for up to 1 s, until both answered (a motor out of motor mode
 * answers and stays disabled). */
static int find_motors(int wait_ms)
{
    int64_t until = hrl_now_us() + 1000000;
    while (hrl_running && hrl_now_us() < until) {
        for (int j = 0; j < HRL_CAN_MOTORS; j++)
            if (!M[j].have) send_special(j, HRL_MIT_EXIT);
        if (wait_bus(wait_ms) < 0) return -1;
        if (M[0].have && M[1].have) return 0;
    }
    for (int j = 0; j < HRL_CAN_MOTORS; j++)
        if (!M[j].have)
            fprintf(stderr, "%s: %s ([motor%d] id %d) is silent: run 'hrl-can-probe scan' first\n", PROG,
                    joint_name(j), j, M[j].mc->id);
    return 1;
}

/* ---- the keys ------------------------------------------------------------------------------- */

static struct termios saved_tio;
static int tio_fd = -1;
static void restore_tty(void)
{
    if (tio_fd >= 0) tcsetattr(tio_fd, TCSANOW, &saved_tio);
}

/* A terminal goes to raw mode (each key at once, no echo; Ctrl-C still a signal). */
static void keys_raw(int fd)
{
    if (!isatty(fd) || tcgetattr(fd, &saved_tio) < 0) return;
    struct termios raw = saved_tio;
    raw.c_lflag &= ~(tcflag_t)(ICANON | ECHO);
    raw.c_cc[VMIN] = 1;
    raw.c_cc[VTIME] = 0;
    tio_fd = fd;
    atexit(restore_tty);
    tcsetattr(fd, TCSANOW, &raw);
}

/* ---- hold / jog ----------------------------------------------------------------------------- */

typedef struct {
    double timeout_s, silent_s, tau_max, kp, kd, rate, travel;
    int joint; /* jog; -1 hold */
    int key_fd, wait_ms;
} motion_opts_t;

static void motors_off(void)
{
    /* zero torque first, then out of motor mode; their answers are read and dropped */
    for (int j = 0; j < HRL_CAN_MOTORS; j++) send_torque(j, 0.0);
    wait_bus(5);
    for (int j = 0; j < HRL_CAN_MOTORS; j++) send_special(j, HRL_MIT_EXIT);
    wait_bus(20);
}

static int run_motion(const motion_opts_t *o)
{
    int r = find_motors(o->wait_ms);
    if (r) return r < 0 ? 1 : 3;
    hrl_probe_motion_cfg_t mc = {.kp = o->kp, .kd = o->kd, .tau_max = o->tau_max, .rate = o->rate,
                                 .travel = o->joint >= 0 ? o->travel : 0.0, .joint = o->joint};
    for (int j = 0; j < HRL_CAN_MOTORS; j++) mc.lo[j] = C.motor[j].joint_min, mc.hi[j] = C.motor[j].joint_max;
    double pos[2] = {M[0].pos, M[1].pos}, vel[2];
    hrl_probe_motion_t mo;
    if (hrl_probe_motion_init(&mo, &mc, pos) < 0) {
        fprintf(stderr, "%s: cannot start: a position is not finite, or the limits are crossed\n", PROG);
        return 1;
    }
    const char *mode = o->joint >= 0 ? "jog" : "hold";
    printf("%s: hip %.2f deg, knee %.2f deg", mode, pos[0] * R2D, pos[1] * R2D);
    if (o->joint >= 0)
        printf("; %s from %.2f to %.2f deg at %.1f deg/s", joint_name(o->joint), mo.start * R2D,
               mo.end * R2D, o->rate * R2D);
    printf("; torque at most %.2f N m\n", o->tau_max);
    printf("%s: hold SPACE to move (dead-man, %.2f s); any other key, end of input or Ctrl-C ends\n",
           mode, o->timeout_s);
    fflush(stdout);
    keys_raw(o->key_fd);
    int fl = fcntl(o->key_fd, F_GETFL);
    if (fl >= 0) fcntl(o->key_fd, F_SETFL, fl | O_NONBLOCK);

    /* motor mode only once the dead-man is first taken; until then the motors stay disabled and
     * are polled with FD (their answers keep the positions fresh) */
    bool entered = false;
    int64_t poll_at = 0, last_cmd_us = 0;
    const int64_t period = C.period_us, timeout = (int64_t)(o->timeout_s * 1e6);
    /* a motor's answer older than stale_us ([can] reply_timeout_periods, at least 50 ms): zero
     * torque until a fresh one (no PD on an old position); none for o->silent_s: the end */
    int64_t stale_us = (int64_t)C.reply_timeout_periods * period;
    if (stale_us < 50000) stale_us = 50000;
    const int64_t silent_us = (int64_t)(o->silent_s * 1e6);
    int64_t now = hrl_now_us(), next = now, last_key = -1;
    for (int j = 0; j < HRL_CAN_MOTORS; j++) M[j].reply_us = now;
    bool was = false, said_end = false;
    int rc = 0;
    char why[160] = "SIGINT/SIGTERM";
    while (hrl_running) {
        struct pollfd p[2] = {{.fd = TP.fd, .events = POLLIN}, {.fd = o->key_fd, .events = POLLIN}};
        int wait = (int)((next - hrl_now_us()) / 1000);
        int pr = poll(p, 2, wait > 0 ? wait : 0);
        if (pr < 0 && errno != EINTR) {
            snprintf(why, sizeof why, "poll: %s", strerror(errno));
            rc = 1;
            break;
        }
        now = hrl_now_us();
        if (pr > 0 && (p[1].revents & (POLLIN | POLLHUP | POLLERR))) {
            unsigned char k[64];
            ssize_t n = read(o->key_fd, k, sizeof k);
            if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
                snprintf(why, sizeof why, "end of input");
                break;
            }
            bool stop = false;
            for (ssize_t i = 0; i < n && !stop; i++) {
                if (hrl_probe_key_class(k[i]) == HRL_PROBE_KEY_DEADMAN) {
                    last_key = now;
                } else {
                    snprintf(why, sizeof why, "key 0x%02x", k[i]);
                    stop = true;
                }
            }
            if (stop) break;
        }
        if (pr > 0 && (p[0].revents & POLLIN) && read_bus(now) < 0) {
            snprintf(why, sizeof why, "bus failure");
            rc = 1;
            break;
        }
        if (now < next) continue;
        next += period;
        if (next < now - 10 * period) next = now + period; /* after a stall: no burst */
        int bad = -1;
        for (int j = 0; j < HRL_CAN_MOTORS && bad < 0; j++) {
            if (now - M[j].reply_us > silent_us) {
                snprintf(why, sizeof why, "%s ([motor%d] id %d) silent for %.0f ms", joint_name(j), j,
                         M[j].mc->id, (now - M[j].reply_us) / 1000.0);
                bad = j;
            } else if (M[j].error) {
                snprintf(why, sizeof why, "%s reports error %d (%s)", joint_name(j), M[j].error,
                         hrl_mit_error_name(M[j].error));
                bad = j;
            } else if (M[j].dlc == 8 && M[j].temp_c > C.temp_max_c) {
                snprintf(why, sizeof why, "%s at %.0f deg C (over [can] temp_max_c %.0f)", joint_name(j),
                         M[j].temp_c, C.temp_max_c);
                bad = j;
            }
        }
        if (bad >= 0) {
            rc = 3;
            break;
        }
        bool fresh = now - M[0].reply_us <= stale_us && now - M[1].reply_us <= stale_us;
        bool held = hrl_probe_deadman_ok(last_key, now, timeout), allowed = held && fresh;
        double tau[2];
        for (int j = 0; j < HRL_CAN_MOTORS; j++) pos[j] = M[j].pos, vel[j] = M[j].vel;
        int done = 0;
        if (!entered && !held) {
            if (now >= poll_at) {
                for (int j = 0; j < HRL_CAN_MOTORS; j++) send_special(j, HRL_MIT_EXIT);
                poll_at = now + 10000;
            }
            continue;
        }
        if (!entered) { /* the firmware starts from a zero command; the first PD command next period */
            for (int j = 0; j < HRL_CAN_MOTORS; j++) send_special(j, HRL_MIT_ENTER);
            entered = true;
            continue;
        }
        /* one command per answer: the next one once both motors answered the last (a real motor
         * does within a period; a slow peer is not buried under a backlog of old commands), or
         * again after stale_us (an answer lost) */
        bool answered = M[0].reply_us >= last_cmd_us && M[1].reply_us >= last_cmd_us;
        if (!answered && now - last_cmd_us < stale_us) continue;
        if (held && !fresh && mo.active) hrl_probe_motion_pause(&mo, now, tau); /* late: targets kept */
        else done = hrl_probe_motion_step(&mo, now, allowed, pos, vel, tau);
        last_cmd_us = now;
        for (int j = 0; j < HRL_CAN_MOTORS; j++) send_torque(j, tau[j]);
        if (allowed != was) {
            if (allowed)
                printf("%s: moving (dead-man held): hip %.2f deg, knee %.2f deg\n", mode, pos[0] * R2D,
                       pos[1] * R2D);
            else if (!fresh)
                printf("%s: stopped, zero torque (a motor's answer is late): hip %.2f deg, knee %.2f deg\n",
                       mode, pos[0] * R2D, pos[1] * R2D);
            else
                printf("%s: stopped, zero torque (no key for %.2f s): hip %.2f deg, knee %.2f deg\n", mode,
                       o->timeout_s, pos[0] * R2D, pos[1] * R2D);
            fflush(stdout);
            was = allowed;
        }
        if (done && !said_end) {
            printf("%s: %s at the end of its travel (%.2f deg): holding\n", mode, joint_name(o->joint),
                   mo.end * R2D);
            fflush(stdout);
            said_end = true;
        }
    }
    motors_off();
    restore_tty();
    printf("%s: ended (%s): zero torque, then motor mode exited: hip %.2f deg, knee %.2f deg\n", mode, why,
           M[0].pos * R2D, M[1].pos * R2D);
    if (rc) fprintf(stderr, "%s: %s\n", PROG, why);
    return rc;
}

/* ---- measure -------------------------------------------------------------------------------- */

/* Polls the motor with FD until a mark (Enter) or an abort (q, end of input, a signal): 1 mark, 0
 * abort, -1 bus failure. */
static int until_mark(int j, int key_fd)
{
    int64_t next = 0;
    while (hrl_running) {
        int64_t now = hrl_now_us();
        if (now >= next) {
            send_special(j, HRL_MIT_EXIT);
            next = now + 10000;
        }
        struct pollfd p[2] = {{.fd = TP.fd, .events = POLLIN}, {.fd = key_fd, .events = POLLIN}};
        int wait = (int)((next - now) / 1000) + 1;
        if (poll(p, 2, wait) < 0 && errno != EINTR) return -1;
        if ((p[0].revents & POLLIN) && read_bus(hrl_now_us()) < 0) return -1;
        if (p[1].revents & (POLLIN | POLLHUP | POLLERR)) {
            unsigned char k[64];
            ssize_t n = read(key_fd, k, sizeof k);
            if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return 0;
            for (ssize_t i = 0; i < n; i++) {
                if (k[i] == 'q' || k[i] == 'Q' || k[i] == 3 || k[i] == 4) return 0;
                if (k[i] == '\n' || k[i] == '\r') {
                    /* a fresh reading: the next answer after the mark */
                    int64_t t = hrl_now_us();
                    send_special(j, HRL_MIT_EXIT);
                    while (hrl_running && M[j].reply_us < t && hrl_now_us() - t < 200000)
                        if (wait_bus(5) < 0) return -1;
                    return M[j].reply_us >= t ? 1 : -2;
                }
            }
        }
    }
    return 0;
}

static int run_measure(int j, double turn, double from, int key_fd, int wait_ms)
{
    int r = find_motors(wait_ms);
    if (r) return r < 0 ? 1 : 3;
    int fl = fcntl(key_fd, F_GETFL);
    if (fl >= 0) fcntl(key_fd, F_SETFL, fl | O_NONBLOCK);
    printf("measure %s ([motor%d] id %d): the motors stay disabled. Keep the %s still and press Enter\n",
           joint_name(j), j, M[j].mc->id, joint_name(j));
    fflush(stdout);
    int k = until_mark(j, key_fd);
    if (k == 1) {
        double m0 = M[j].motor_p;
        printf("measure: first mark: motor %.4f rad. Now turn the %s by %+.1f deg, hold it there and press "
               "Enter\n",
               m0, joint_name(j), turn * R2D);
        fflush(stdout);
        k = until_mark(j, key_fd);
        if (k == 1) {
            double m1 = M[j].motor_p;
            hrl_probe_measure_t q;
            /* the encoder's resolution is 25 rad / 65535 for an AK70-10: ask for 20 of its steps */
            const hrl_mit_range_t *rg = &M[j].mc->range;
            double lsb = (rg->p_max - rg->p_min) / 65535.0;
            if (hrl_probe_measure(m0, m1, turn, from, 20 * lsb, &q) < 0) {
                fprintf(stderr, "%s: measure: the motor moved %.4f rad (less than %.4f): was the %s turned?\n",
                        PROG, m1 - m0, 20 * lsb, joint_name(j));
                return 3;
            }
            printf("measure: second mark: motor %.4f rad: %+.4f rad of the motor for %+.2f deg of the %s\n", m1,
                   m1 - m0, turn * R2D, joint_name(j));
            printf("measure: paste into config/can.ini:\n");
            printf("[motor%d]\n", j);
            printf("sign = %d\n", q.sign > 0 ? 1 : -1);
            printf("gear = %.4f\n", q.gear);
            if (isfinite(q.offset)) printf("offset_deg = %.2f\n", q.offset * R2D);
            fflush(stdout);
            return 0;
        }
    }
    if (k == -2) {
        fprintf(stderr, "%s: measure: %s silent at the mark\n", PROG, joint_name(j));
        return 3;
    }
    if (k < 0) {
        fprintf(stderr, "%s: measure: bus failure\n", PROG);
        return 1;
    }
    printf("measure: aborted (q, end of input or a signal): nothing measured\n");
    return 0;
}

/* ---- scan ----------------------------------------------------------------------------------- */

static int run_scan(int lo, int hi, int wait_ms)
{
    int found = 0;
    for (int id = lo; id <= hi && hrl_running; id++) {
        if (id == C.master_id) continue;
        const hrl_mit_range_t *r = &C.motor[0].range;
        char sec[16] = "motor0";
        for (int j = 0; j < C.motors; j++)
            if (C.motor[j].id == id) r = &C.motor[j].range, snprintf(sec, sizeof sec, "motor%d", j);
        struct can_frame f = {.can_id = (canid_t)id, .can_dlc = 8};
        hrl_mit_encode_special(HRL_MIT_EXIT, f.data);
        if (hrl_can_tp_send(&TP, &f) != 1) hrl_die(PROG, "send to id %d on %s: %s", id, C.ifname, strerror(errno));
        int64_t until = hrl_now_us() + (int64_t)wait_ms * 1000;
        bool answered = false;
        while (!answered && hrl_now_us() < until) {
            struct pollfd p = {.fd = TP.fd, .events = POLLIN};
            int left = (int)((until - hrl_now_us()) / 1000) + 1;
            if (poll(&p, 1, left) <= 0) continue;
            int g;
            while (!answered && (g = hrl_can_tp_recv(&TP, &f)) == 1) {
                hrl_can_probe_t q;
                if (!hrl_can_probe_match(&f, id, C.master_id, r, &q)) continue;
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
            if (g < 0) hrl_die(PROG, "receive on %s: %s", C.ifname, errno ? strerror(errno) : "peer closed");
        }
        if (!answered) printf("id %d: silent within %d ms\n", id, wait_ms);
    }
    printf("%s: %d motor(s) answered of ids %d-%d on %s\n", PROG, found, lo, hi, C.ifname);
    return found ? 0 : 3;
}

static double num(const char *opt, const char *s, double lo, double hi)
{
    return hrl_cli_number(PROG, opt, s, lo, hi);
}

int main(int argc, char **argv)
{
    enum { OPT_IDS = 2000, OPT_WAIT, OPT_FD, OPT_TIMEOUT, OPT_TAU, OPT_TRAVEL, OPT_RATE, OPT_TURN, OPT_FROM };
    static const struct option longopts[] = {{"help", no_argument, NULL, 'h'}, HRL_CFG_LONG_OPTIONS,
                                             HRL_CLI_LONG_OPTIONS,
                                             {"interface", required_argument, NULL, 'i'},
                                             {"ids", required_argument, NULL, OPT_IDS},
                                             {"wait-ms", required_argument, NULL, OPT_WAIT},
                                             {"deadman-fd", required_argument, NULL, OPT_FD},
                                             {"timeout", required_argument, NULL, OPT_TIMEOUT},
                                             {"tau-max", required_argument, NULL, OPT_TAU},
                                             {"travel", required_argument, NULL, OPT_TRAVEL},
                                             {"rate", required_argument, NULL, OPT_RATE},
                                             {"turn", required_argument, NULL, OPT_TURN},
                                             {"from", required_argument, NULL, OPT_FROM},
                                             {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(PROG, "out of memory");
    const char *if_cli = NULL, *timeout_cli = NULL, *tau_cli = NULL, *travel_cli = NULL, *rate_cli = NULL;
    double turn = NAN, from = NAN;
    int lo = 1, hi = 16, wait_ms = 20, key_fd = 0, print_config = 0, opt;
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
        case OPT_WAIT: wait_ms = (int)num("--wait-ms", optarg, 1, 10000); break;
        case OPT_FD: key_fd = (int)hrl_cli_integer(PROG, "--deadman-fd", optarg, 0, 1023); break;
        case OPT_TIMEOUT: timeout_cli = optarg; break;
        case OPT_TAU: tau_cli = optarg; break;
        case OPT_TRAVEL: travel_cli = optarg; break;
        case OPT_RATE: rate_cli = optarg; break;
        case OPT_TURN: turn = num("--turn", optarg, -360, 360) / R2D; break;
        case OPT_FROM: from = num("--from", optarg, -360, 360) / R2D; break;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(PROG, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    const char *cmd = optind < argc ? argv[optind++] : "scan";
    int joint = -1;
    if (!strcmp(cmd, "jog") || !strcmp(cmd, "measure")) {
        if (optind >= argc) hrl_cli_usage_error(PROG, "%s: which joint? (hip or knee)", cmd);
        joint = parse_joint(argv[optind++]);
    } else if (strcmp(cmd, "scan") && strcmp(cmd, "hold")) {
        hrl_cli_usage_error(PROG, "unknown mode '%s': want scan, hold, jog or measure", cmd);
    }
    if (optind < argc) hrl_cli_usage_error(PROG, "unexpected argument '%s'", argv[optind]);
    if (!strcmp(cmd, "measure") && isnan(turn))
        hrl_cli_usage_error(PROG, "measure: --turn DEG is needed (the known rotation)");
    if (!isnan(turn) && fabs(turn) < 1.0 / R2D) hrl_cli_usage_error(PROG, "--turn: at least 1 deg either way");
    if (fcntl(key_fd, F_GETFD) < 0) hrl_die(PROG, "--deadman-fd %d: not an open file descriptor", key_fd);
    if (if_cli) {
        char a[200];
        snprintf(a, sizeof a, "can.interface=%s", if_cli);
        if (hrl_cfg_set_as(cfg, a, "--interface") < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    }
    char err[512];
    if (hrl_can_cfg_read(&C, cfg, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    motion_opts_t mo = {.joint = !strcmp(cmd, "jog") ? joint : -1, .key_fd = key_fd, .wait_ms = wait_ms};
    mo.timeout_s = hrl_cfg_double(cfg, "probe", "deadman_timeout_s", 0.2, 0.02, 1.0);
    mo.silent_s = hrl_cfg_double(cfg, "probe", "silent_s", 1.0, 0.01, 10.0);
    mo.tau_max = hrl_cfg_double(cfg, "probe", "tau_max", 3.0, 0.01, 1000.0);
    mo.kp = hrl_cfg_double(cfg, "probe", "hold_kp", 20.0, 0.0, 10000.0);
    mo.kd = hrl_cfg_double(cfg, "probe", "hold_kd", 1.0, 0.0, 1000.0);
    double rate_deg = hrl_cfg_double(cfg, "probe", "jog_rate_deg_s", 10.0, 0.1, 360.0);
    double rate_max = hrl_cfg_double(cfg, "probe", "jog_rate_max_deg_s", 30.0, 0.1, 360.0);
    double travel_deg = hrl_cfg_double(cfg, "probe", "jog_travel_deg", 10.0, -360.0, 360.0);
    double travel_max = hrl_cfg_double(cfg, "probe", "jog_travel_max_deg", 30.0, 0.1, 360.0);
    static const char *const owned[] = {"probe", NULL};
    if (hrl_cfg_finish(cfg, owned) < 0) hrl_die(PROG, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;
    if (timeout_cli) mo.timeout_s = num("--timeout", timeout_cli, 0.02, 1.0);
    if (tau_cli) mo.tau_max = num("--tau-max", tau_cli, 0.01, 1000.0);
    if (rate_cli) rate_deg = num("--rate", rate_cli, 0.1, 360.0);
    if (travel_cli) travel_deg = num("--travel", travel_cli, -360.0, 360.0);
    if (mo.tau_max > C.tau_max) hrl_die(PROG, "tau_max %.3g N m: over [can] tau_max %.3g", mo.tau_max, C.tau_max);
    if (rate_deg > rate_max) hrl_die(PROG, "jog rate %.3g deg/s: over [probe] jog_rate_max_deg_s %.3g", rate_deg, rate_max);
    if (fabs(travel_deg) > travel_max)
        hrl_die(PROG, "jog travel %.3g deg: over [probe] jog_travel_max_deg %.3g", travel_deg, travel_max);
    if (!strcmp(cmd, "jog") && travel_deg == 0) hrl_die(PROG, "jog: a travel of 0 deg (use hold)");
    mo.rate = rate_deg / R2D;
    mo.travel = travel_deg / R2D;

    /* hold, jog and measure drive the two-joint robot's hip and knee: [motor0] and [motor1] */
    if (strcmp(cmd, "scan") && C.motors < HRL_CAN_MOTORS)
        hrl_die(PROG, "%s: needs [motor0] (hip) and [motor1] (knee): [can] motors is %d", cmd, C.motors);
    for (int j = 0; j < HRL_CAN_MOTORS; j++) M[j].mc = &C.motor[j];
    /* no filter: every standard data frame (ids == NULL) */
    if (hrl_can_tp_open_spec(&TP, C.ifname, NULL, 0, 0, err, sizeof err) < 0) hrl_die(PROG, "%s", err);
    hrl_proc_signals();
    int rc;
    if (!strcmp(cmd, "scan")) rc = run_scan(lo, hi, wait_ms);
    else if (!strcmp(cmd, "measure")) rc = run_measure(joint, turn, from, key_fd, wait_ms);
    else rc = run_motion(&mo);
    hrl_can_tp_close(&TP);
    hrl_cfg_free(cfg);
    return rc;
}
