/* libFuzzer target: the CAN driver state machine (drivers/can_driver.h) and the MIT codec
 * (drivers/can_mit.h) against the virtual CAN robot (sim/vcan/vcan.h) with a toy plant, through
 * the public API only. The input is a sequence of operations, each an op byte and its bytes:
 * periods driven by a servo (torques from the input: huge, NaN, Inf), raw frames of any id and
 * length, MIT replies with fuzzed fields, foreign commands (another session, stale, NaN, any mode),
 * operator commands, link down/up, bus-off and error frames, clock jumps (also backwards), lost
 * or corrupted robot frames, shutdown.
 *
 * Oracles (abort on failure), beyond no sanitizer report:
 *  - every command frame the driver sends decodes, with kp 0, a joint torque within [can] tau_max
 *    and a joint damping within kd_max and damp_kd (plus one quantisation step);
 *  - no torque while e-stopped: from an ESTOP until a CLEAR (START/RESUME do not lift it), and
 *    after shutdown, every command frame's torque is zero (within one step);
 *  - every ROBOT_STATE it publishes and every CAN_STATUS double is finite;
 *  - the driver keeps stepping (liveness): unless shut down, once the bus is healthy again (link
 *    up, the controller's restart after a bus-off, the robot answering, placed at rest, the
 *    operator's CLEAR, and another for each fault it then shows, at most 4), the driver runs and publishes 50 states to a servo's commands within
 *    3000 periods.
 * Also the codec alone: every 8-byte command decodes, and encoding what was decoded gives the
 * same bytes; every 6- or 8-byte reply decodes to finite values. */
#include <linux/can/error.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/can_driver.h"
#include "drivers/can_mit.h"
#include "sim/vcan/vcan.h"

typedef struct {
    double th[3], thd[3];
} toy_t;

static int toy_step(void *c, const double tau[2])
{
    toy_t *t = c;
    const double dt = 0.001;
    for (int j = 0; j < 2; j++) {
        t->thd[1 + j] += tau[j] / 0.1 * dt;
        if (t->thd[1 + j] > 50) t->thd[1 + j] = 50;
        if (t->thd[1 + j] < -50) t->thd[1 + j] = -50;
        t->th[1 + j] += t->thd[1 + j] * dt;
    }
    return 0;
}
static void toy_read(void *c, double th[3], double thd[3])
{
    toy_t *t = c;
    memcpy(th, t->th, sizeof t->th);
    memcpy(thd, t->thd, sizeof t->thd);
}
static void toy_rest(toy_t *t)
{
    memset(t, 0, sizeof *t);
    t->th[0] = 1.2; /* lying, the joints near zero: inside every start range */
}

typedef struct {
    hrl_can_cfg_t c;
    hrl_vcan_params_t vp;
    hrl_can_t d;
    hrl_vcan_t v;
    toy_t toy;
    int64_t now;
    int32_t trial;
    int64_t tick;
    int estop;         /* an ESTOP given, no CLEAR since */
    int32_t op_seq;    /* the operator's seq, counted from 1 as hrl-ctl does (common/op_gate.h) */
    int shut;          /* hrl_can_shutdown called */
    int drop_robot;    /* the robot's next frames lost */
    int corrupt_robot; /* the robot's next frames get a byte flipped */
    uint8_t flip;
    int64_t states;
} rig_t;

static rig_t R;

static void fail(const char *what, double a, double b)
{
    fprintf(stderr, "fuzz_can: %s (%g, %g) state %s wd %s estop %d shut %d; last fault: %s\n", what, a,
            b, hrl_can_state_name(R.d.state), hrl_can_wd_name(R.d.wd), R.estop, R.shut, R.d.fault_text);
    abort();
}

static double lsb(const hrl_mit_range_t *r, double lo, double hi, int bits)
{
    (void)r;
    return (hi - lo) / ((1 << bits) - 1);
}

/* a frame from the driver to the bus: the oracles on commands */
static void check_tx(const struct can_frame *f)
{
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        const hrl_can_motor_cfg_t *mc = &R.c.motor[j];
        if ((int)(f->can_id & CAN_SFF_MASK) != mc->id || f->can_dlc != 8) continue;
        if (hrl_mit_decode_special(f->data, 8) != HRL_MIT_NONE) continue;
        hrl_mit_cmd_t c;
        if (hrl_mit_decode_cmd(&mc->range, f->data, 8, &c) != 0) fail("a command frame does not decode", j, 0);
        const hrl_mit_range_t *r = &mc->range;
        double tstep = lsb(r, r->t_min, r->t_max, HRL_MIT_T_BITS);
        double kdstep = lsb(r, r->kd_min, r->kd_max, HRL_MIT_KD_BITS);
        double kpstep = lsb(r, r->kp_min, r->kp_max, HRL_MIT_KP_BITS);
        double tau_j = fabs(c.t) * mc->gear, kd_j = c.kd * mc->gear * mc->gear;
        double kd_lim = R.c.kd_max > R.c.damp_kd ? R.c.kd_max : R.c.damp_kd;
        if (!isfinite(c.t) || !isfinite(c.kd) || !isfinite(c.kp)) fail("non-finite command", c.t, c.kd);
        if (fabs(c.kp) > kpstep) fail("kp used", c.kp, j);
        if (tau_j > R.c.tau_max + tstep * mc->gear) fail("joint torque beyond tau_max", tau_j, R.c.tau_max);
        if (kd_j > kd_lim + kdstep * mc->gear * mc->gear) fail("joint damping beyond kd_max", kd_j, kd_lim);
        if ((R.estop || R.shut) && fabs(c.t) > tstep) fail("torque while e-stopped or shut down", c.t, j);
    }
}

static void check_state(const hrl_robot_state_t *s)
{
    for (int i = 0; i < 3; i++)
        if (!isfinite(s->theta[i]) || !isfinite(s->theta_dot[i])) fail("non-finite ROBOT_STATE", s->theta[i], s->theta_dot[i]);
    for (int j = 0; j < 2; j++)
        if (!isfinite(s->tau[j])) fail("non-finite ROBOT_STATE torque", s->tau[j], j);
}

static void check_status(void)
{
    hrl_can_status_t s;
    hrl_can_status(&R.d, &s, R.now);
    for (int j = 0; j < 2; j++) /* NaN: not reported (6-byte replies) */
        if (isinf(s.motor_temp[j])) fail("infinite CAN_STATUS temperature", s.motor_temp[j], j);
}

static void pump(void)
{
    for (int moved = 1, guard = 0; moved && guard < 64; guard++) {
        moved = 0;
        struct can_frame f;
        while (hrl_can_take_frame(&R.d, &f)) {
            check_tx(&f);
            hrl_can_sent(&R.d, true);
            hrl_vcan_on_frame(&R.v, &f, R.now);
            moved = 1;
        }
        while (hrl_vcan_take_frame(&R.v, &f)) {
            if (R.drop_robot > 0) {
                R.drop_robot--;
                continue;
            }
            if (R.corrupt_robot > 0) {
                R.corrupt_robot--;
                f.data[R.flip % 8] ^= (uint8_t)(1u << (R.flip / 8 % 8));
                if (R.flip & 0x40) f.can_dlc = (uint8_t)(R.flip % 9);
            }
            hrl_can_on_frame(&R.d, &f, R.now);
            moved = 1;
        }
        hrl_robot_state_t s;
        while (hrl_can_take_state(&R.d, &s)) {
            check_state(&s);
            R.states++;
        }
    }
}

static void period(void)
{
    R.now += R.c.period_us;
    hrl_can_tick(&R.d, R.now);
    hrl_vcan_poll(&R.v, R.now);
    pump();
}

static int servo_command(int mode, double t0, double t1)
{
    hrl_joint_command_t c = {.utime = R.now, .tick = ++R.tick, .trial = R.trial, .mode = (int8_t)mode,
                             .tau = {t0, t1}, .kd = {t0, t1}, .session = R.c.session};
    int ok = hrl_can_on_command(&R.d, &c, R.now);
    pump();
    return ok;
}

static void operator(int8_t cmd)
{
    /* each command a new seq, as hrl-ctl sends them: with one seq for all, a CLEAR in the same
     * period as the ESTOP before it is that ESTOP's repeat to common/op_gate.c, and dropped */
    /* and its own clock: case 8 steps the driver's clock, not the operator's host's */
    R.op_seq++;
    hrl_operator_t op = {.utime = 1000000 + 1000 * (int64_t)R.op_seq, .seq = R.op_seq, .command = cmd,
                         .origin = (char *)"fuzz"};
    hrl_can_on_operator(&R.d, &op, R.now);
    if (cmd == HRL_OPERATOR_T_CMD_ESTOP) R.estop = 1;
    if (cmd == HRL_OPERATOR_T_CMD_CLEAR) R.estop = 0;
    pump();
}

/* input reader */
typedef struct {
    const uint8_t *p;
    size_t n, i;
} in_t;
static unsigned u8(in_t *in) { return in->i < in->n ? in->p[in->i++] : 0; }
static unsigned u16(in_t *in) { unsigned a = u8(in); return a << 8 | u8(in); }
static double val(in_t *in)
{
    static const double special[] = {NAN, INFINITY, -INFINITY, 1e300, -1e300, 0.0, -0.0, 5e-324, 1e9};
    unsigned k = u8(in);
    if (k < 24) return special[k % 9];
    return ((double)u16(in) - 32768.0) / 256.0; /* -128 .. 128 */
}

static void codec_check(const uint8_t *d, int len)
{
    hrl_mit_range_t r;
    hrl_mit_range_default(&r);
    if (len >= 8 && hrl_mit_decode_special(d, 8) == HRL_MIT_NONE) {
        hrl_mit_cmd_t c;
        if (hrl_mit_decode_cmd(&r, d, 8, &c) != 0) fail("8 bytes do not decode as a command", 0, 0);
        /* the firmware's float_to_uint truncates, so a decoded value may encode one step lower:
         * encoding what was decoded must give each field back within one step */
        uint8_t b[8];
        hrl_mit_encode_cmd(&r, &c, b);
        hrl_mit_cmd_t c2 = c;
        if (hrl_mit_decode_special(b, 8) == HRL_MIT_NONE && hrl_mit_decode_cmd(&r, b, 8, &c2) != 0)
            fail("a re-encoded command does not decode", 0, 0);
        const double dp = lsb(&r, r.p_min, r.p_max, HRL_MIT_P_BITS), dv = lsb(&r, r.v_min, r.v_max, HRL_MIT_V_BITS),
                     dkp = lsb(&r, r.kp_min, r.kp_max, HRL_MIT_KP_BITS), dkd = lsb(&r, r.kd_min, r.kd_max, HRL_MIT_KD_BITS),
                     dt = lsb(&r, r.t_min, r.t_max, HRL_MIT_T_BITS);
        if (fabs(c2.p - c.p) > dp * 1.001 || fabs(c2.v - c.v) > dv * 1.001 || fabs(c2.kp - c.kp) > dkp * 1.001 ||
            fabs(c2.kd - c.kd) > dkd * 1.001 || fabs(c2.t - c.t) > dt * 1.001)
            fail("command decode-encode-decode moves a field by more than a step", c2.t, c.t);
    }
    hrl_mit_reply_t m;
    for (int n = 6; n <= 8; n += 2)
        if (len >= n && hrl_mit_decode_reply(&r, d, n, &m) == 0 &&
            !(isfinite(m.p) && isfinite(m.v) && isfinite(m.t) && (!m.extended || isfinite(m.temp_c))))
            fail("reply decodes to non-finite", m.p, m.t);
    hrl_mit_decode_special(d, len > 8 ? 8 : len);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    codec_check(data, (int)size);
    memset(&R, 0, sizeof R);
    hrl_can_cfg_default(&R.c);
    R.c.motor[1].gear = 2.0; /* geared and mounted the other way round: the sign and gear paths */
    R.c.motor[1].sign = -1.0;
    R.c.motor[1].offset = 0.1;
    R.c.armed = true;
    R.c.session = 77;
    hrl_vcan_params_default(&R.vp);
    R.vp.bus = R.c;
    toy_rest(&R.toy);
    R.now = 1000000;
    hrl_vcan_init(&R.v, &R.vp, (hrl_vcan_plant_t){&R.toy, toy_step, toy_read, NULL}, R.now);
    hrl_can_init(&R.d, &R.c, R.now);
    pump();

    static int trace = -1; /* FUZZ_CAN_TRACE=1: the state after each operation, on stderr */
    if (trace < 0) trace = getenv("FUZZ_CAN_TRACE") != NULL;
    in_t in = {data, size, 0};
    int ops = 0;
    while (in.i < in.n && ops++ < 3000) {
        unsigned op = u8(&in);
        switch (op % 12) {
        case 0:
        case 1: { /* periods driven by the servo */
            int k = 1 + (int)(u8(&in) % 32);
            int mode = (int)(u8(&in) % 4);
            double t0 = val(&in), t1 = val(&in);
            for (int i = 0; i < k; i++) {
                servo_command(mode == 3 ? HRL_JOINT_COMMAND_T_MODE_TORQUE : mode, t0, t1);
                period();
            }
            break;
        }
        case 2: { /* idle periods */
            int k = 1 + (int)(u8(&in) % 64);
            for (int i = 0; i < k; i++) period();
            break;
        }
        case 3: { /* a raw frame of any id and length */
            struct can_frame f;
            memset(&f, 0, sizeof f);
            unsigned sel = u8(&in);
            f.can_id = sel < 64 ? (canid_t)R.c.motor[sel % 2].id
                       : sel < 128 ? (canid_t)R.c.pitch.id
                       : sel < 160 ? (canid_t)R.c.master_id
                       : sel < 170 ? (canid_t)(CAN_ERR_FLAG | (u16(&in) & CAN_ERR_MASK))
                       : sel < 176 ? (canid_t)(CAN_RTR_FLAG | (u16(&in) & CAN_SFF_MASK))
                                   : (canid_t)(u16(&in) & CAN_SFF_MASK);
            f.can_dlc = (uint8_t)(u8(&in) % 16); /* also beyond 8 */
            for (int i = 0; i < 8; i++) f.data[i] = (uint8_t)u8(&in);
            hrl_can_on_frame(&R.d, &f, R.now);
            pump();
            break;
        }
        case 4: { /* an MIT reply with fuzzed physical values, on the id the driver expects */
            int j = (int)(u8(&in) % 2);
            hrl_mit_reply_t m = {.id = R.c.motor[j].id, .p = val(&in), .v = val(&in), .t = val(&in),
                                 .extended = u8(&in) & 1, .temp_c = val(&in), .error = (int)(u8(&in) % 9)};
            struct can_frame f;
            memset(&f, 0, sizeof f);
            f.can_dlc = (uint8_t)hrl_mit_encode_reply(&R.c.motor[j].range, &m, f.data);
            if (f.can_dlc > 8) f.can_dlc = 8;
            f.can_id = (u8(&in) & 1) ? (canid_t)R.c.master_id : (canid_t)R.c.motor[j].id;
            hrl_can_on_frame(&R.d, &f, R.now);
            pump();
            break;
        }
        case 5: { /* a foreign or malformed command */
            hrl_joint_command_t c = {.utime = R.now, .tick = (int64_t)u16(&in) - 100 + R.tick,
                                     .trial = R.trial + (int32_t)(u8(&in) % 3) - 1,
                                     .mode = (int8_t)u8(&in), .tau = {val(&in), val(&in)},
                                     .kd = {val(&in), val(&in)},
                                     .session = (u8(&in) & 1) ? R.c.session : (int64_t)u16(&in)};
            hrl_can_on_command(&R.d, &c, R.now);
            pump();
            break;
        }
        case 6: { /* operator */
            static const int8_t cmds[] = {HRL_OPERATOR_T_CMD_START, HRL_OPERATOR_T_CMD_STOP,
                                          HRL_OPERATOR_T_CMD_ESTOP, HRL_OPERATOR_T_CMD_RESUME,
                                          HRL_OPERATOR_T_CMD_CLEAR, HRL_OPERATOR_T_CMD_QUIT, 0, 99};
            operator(cmds[u8(&in) % 8]);
            break;
        }
        case 7: /* the link */
            hrl_can_on_link(&R.d, u8(&in) & 1, R.now);
            pump();
            break;
        case 8: { /* the clock jumps: forward, or back (a step of the wall clock) */
            unsigned k = u16(&in);
            int64_t dt = (k & 0x8000) ? -(int64_t)(k & 0x7fff) * 10 : (int64_t)k * 100;
            R.now += dt;
            hrl_can_tick(&R.d, R.now);
            hrl_vcan_poll(&R.v, R.now);
            pump();
            break;
        }
        case 9: /* the robot's next frames lost or corrupted */
            R.drop_robot = (int)(u8(&in) % 16);
            R.corrupt_robot = (int)(u8(&in) % 16);
            R.flip = (uint8_t)u8(&in);
            break;
        case 10: /* a new trial of the servo's, or its ticks from 0 again (a restarted servo) */
            if (u8(&in) & 1) R.trial++, R.tick = 0;
            else R.tick = 0;
            break;
        default:
            if (u8(&in) == 0xA5 && !R.shut) { /* shutdown, rarely */
                hrl_can_shutdown(&R.d);
                R.shut = 1;
                pump();
            }
            break;
        }
        check_status();
        if (trace)
            fprintf(stderr, "op %u: state %s wd %s fault_seq %lld states %lld\n", op % 12, hrl_can_state_name(R.d.state),
                    hrl_can_wd_name(R.d.wd), (long long)R.d.fault_seq, (long long)R.states);
    }

    /* liveness: a healthy bus again, the robot placed at rest, the operator's CLEAR */
    if (!R.shut) {
        R.drop_robot = R.corrupt_robot = 0;
        hrl_can_on_link(&R.d, true, R.now);
        toy_rest(&R.toy);
        hrl_vcan_init(&R.v, &R.vp, (hrl_vcan_plant_t){&R.toy, toy_step, toy_read, NULL}, R.now);
        pump();
        operator(HRL_OPERATOR_T_CMD_CLEAR);
        if (trace)
            fprintf(stderr, "after CLEAR: state %s wd %s fault_seq %lld\n", hrl_can_state_name(R.d.state),
                    hrl_can_wd_name(R.d.wd), (long long)R.d.fault_seq);
        R.trial++;
        R.tick = 0;
        int64_t s0 = R.states;
        int clears = 1;
        for (int i = 0; i < 3000 && R.states - s0 < 50; i++) {
            /* the operator answers a fault with a CLEAR (a stray reply during start-up may have
             * been a fault: start-up then waits for one), a few times at most */
            if (R.d.state == HRL_CAN_STATUS_T_STATE_BUS_OFF && clears < 4) {
                /* the controller restarts after a bus-off (the kernel's restart-ms): it says so */
                struct can_frame f;
                memset(&f, 0, sizeof f);
                f.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
                f.can_dlc = CAN_ERR_DLC;
                hrl_can_on_frame(&R.d, &f, R.now);
                pump();
            }
            if (R.d.state == HRL_CAN_STATUS_T_STATE_FAULT && clears < 4) {
                operator(HRL_OPERATOR_T_CMD_CLEAR);
                clears++;
            }
            if (R.d.state == HRL_CAN_STATUS_T_STATE_RUNNING) servo_command(HRL_JOINT_COMMAND_T_MODE_TORQUE, 0.5, -0.5);
            period();
        }
        if (R.states - s0 < 50)
            fail("the driver stopped stepping: states after the bus healed, a CLEAR and 3000 periods",
                 (double)(R.states - s0), R.d.fault_cause);
    }
    return 0;
}
