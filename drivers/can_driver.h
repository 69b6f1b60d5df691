/* The hrl-can driver logic as a pure state machine: frames, commands, operator messages and the
 * period clock go in; frames to send, ROBOT_STATE and CAN_STATUS come out. No I/O, no allocation
 * after init, so the same code runs in hrl-can, in the tests over a socketpair and in the benches.
 *   start-up: probe every device (FD frames) until each motor and the pitch sensor has answered,
 *             then FC (motor mode), then zero torque each period until the first fresh command;
 *   running:  each fresh JOINT_COMMAND -> one frame per motor; each complete set of replies and the
 *             latest pitch -> one ROBOT_STATE;
 *   safe:     watchdog (no fresh command), e-stop or a fault -> zero torque, then damping, then
 *             motors disabled (FD), each step shown in CAN_STATUS. */
#ifndef HRL_DRIVERS_CAN_DRIVER_H
#define HRL_DRIVERS_CAN_DRIVER_H

#include <linux/can.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "common/config.h"
#include "common/op_gate.h"
#include "drivers/actuator.h"
#include "drivers/can_mit.h"
#include "drivers/can_signal.h"
#include "hrl_can_status_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"

/* The robot's joint motors: motor0 = hip (theta1), motor1 = knee (theta2). The default of [can]
 * motors, and the only count hrl-can and hrl-vrobot run with (hrl_can_cfg_check_robot): ROBOT_STATE,
 * JOINT_COMMAND and CAN_STATUS carry two joints. */
#define HRL_CAN_MOTORS 2
/* The most motors one driver handles ([can] motors, 1 ..). The arrays are this long; the bus is the
 * real limit: at 1 Mbit/s and a 1 kHz period a command and its 8-byte reply take some 270 bits of
 * the 1000 a period has, so three motors and the pitch sensor fill it (docs/can.md). */
#define HRL_CAN_MAX_MOTORS 8
/* The joints the robot model has (ROBOT_STATE's tau, common/robot.h's hip and knee). */
#define HRL_CAN_ROBOT_JOINTS ((int)(sizeof((hrl_robot_state_t *)0)->tau / sizeof(double)))

typedef struct hrl_can_motor_cfg {
    int type;              /* HRL_ACT_* ([motorN] type): the protocol (0, the default: MIT) */
    int id;                /* its CAN id (MIT: 1..255, the reply names it in byte 0) */
    hrl_mit_range_t range; /* the motor model's encoding ranges */
    double gear;           /* motor radians per joint radian */
    double sign;           /* +1 or -1 */
    double offset;         /* rad: joint = sign * (motor / gear - offset) */
    double start_min, start_max; /* rad, joint side: where the joint may read at start-up */
    double joint_min, joint_max; /* rad, joint side: soft limits (no torque further out past them) */
} hrl_can_motor_cfg_t;

typedef struct {
    int id;                 /* 11-bit CAN id of the sensor's frame */
    int dlc;                /* its expected length */
    hrl_can_signal_t pitch; /* link3's pitch from vertical */
    hrl_can_signal_t rate;  /* its rate; length 0: differentiated from the pitch */
    int rate_id;            /* 0: the rate is in the pitch's frame; else its own frame's 11-bit id */
    int rate_dlc;           /* that frame's expected length (rate_id only) */
    bool deg;               /* signals in deg and deg/s (else rad, rad/s) */
    int timeout_periods;    /* no frame for this long -> fault */
} hrl_can_pitch_cfg_t;

enum { HRL_CAN_RATE_DIFF = 0, HRL_CAN_RATE_MOTOR = 1 };
/* Which id the motors reply on ([can] reply_id): the master id (bgkatz firmware), the motor's own
 * (CubeMars AK V1.x MIT mode), or either, learnt per motor from its first answer at the probe.
 * Byte 0 names the motor in both. The values are CAN_STATUS's REPLY_* (auto = unknown). */
enum { HRL_CAN_REPLY_AUTO = 0, HRL_CAN_REPLY_MASTER = 1, HRL_CAN_REPLY_MOTOR = 2 };

typedef struct {
    char ifname[128];       /* SocketCAN interface, or unix:PATH (the virtual robot's socket) */
    int master_id;          /* the master id (the bgkatz firmware replies on it) */
    int reply_id;           /* HRL_CAN_REPLY_*: the id the replies come on */
    int period_us;          /* the driver's period */
    int motors;             /* [can] motors: motor[0 .. motors-1] are on the bus (0 in a config
                               made without hrl_can_cfg_default: HRL_CAN_MOTORS) */
    hrl_can_motor_cfg_t motor[HRL_CAN_MAX_MOTORS];
    hrl_can_pitch_cfg_t pitch;
    double tau_max;         /* N m at the joint, clamp */
    double damp_kd;         /* N m s/rad at the joint, watchdog and e-stop damping */
    double kd_max;          /* N m s/rad at the joint, clamp of MODE_DAMP commands */
    double temp_max_c;      /* motor temperature fault */
    int wd_zero_periods;    /* no fresh command this long -> zero torque */
    int wd_damp_periods;    /* then this long at zero -> damping */
    int wd_disable_periods; /* then this long damping -> motors disabled */
    int reply_timeout_periods; /* a motor silent this long while asked -> fault */
    int max_lost_replies;   /* replies of a motor lost in a row that are tolerated; one more: fault */
    int lost_after_periods; /* a reply not come this long after its request is lost */
    double reset_jump_rad;  /* motor rad: a position step beyond what the velocity allows -> reset */
    double reset_torque_nm; /* N m at the joint: reported torque this far from the commanded -> reset */
    int probe_periods;      /* start-up: probe unanswered devices this often */
    int rate_source;        /* HRL_CAN_RATE_* */
    double rate_cutoff_hz;  /* first-order low-pass on the joint rates; 0 = none */
    bool armed;             /* start into motor mode after the probe (else wait for CLEAR) */
    int64_t session;        /* the only JOINT_COMMAND session obeyed ([can] session; 0: none
                               configured, matches a servo with none configured) */
} hrl_can_cfg_t;

void hrl_can_cfg_default(hrl_can_cfg_t *c);
/* Reads [can], [motor0], [motor1], [pitch] over the defaults. 0, or -1 with a one-line reason in
 * err (a config error names its origin, file:line or --set). */
int hrl_can_cfg_read(hrl_can_cfg_t *c, hrl_cfg_t *cfg, char *err, size_t errlen);
/* The processes' check at start: the motor count is the robot model's joints (two). 0, or -1 with
 * a one-line reason naming can.motors. */
int hrl_can_cfg_check_robot(const hrl_can_cfg_t *c, char *err, size_t errlen);

#define HRL_CAN_TXQ 64

typedef struct {
    bool answered;   /* since the last start-up began */
    int8_t reply_id; /* HRL_CAN_REPLY_MASTER or _MOTOR: the id its replies come on; AUTO: not yet */
    bool fresh;      /* replied since the last published state */
    bool pending;    /* asked and not yet answered */
    int64_t pending_since;  /* us, time of the oldest unanswered request */
    int64_t req_us;  /* time of the latest request */
    int64_t ans_req_us; /* time of the request the previous reply answered (0: none yet) */
    bool lost_counted; /* the latest request's reply has been counted lost */
    int lost_run;    /* replies lost in a row */
    int64_t lost;    /* replies lost, in all (CAN_STATUS lost_replies) */
    uint8_t last_cmd[8]; /* the data of the last command frame sent (its first frame) */
    bool have_cmd;
    struct can_frame cmd_tx[HRL_ACT_MAX_TX]; /* the last command's frames (re-sent when its reply
                                                was lost) */
    int cmd_ntx;
    /* brown-out detection: the motor's own position and velocity at its last reply, and the last
     * commands sent (kp is never used, so torque = t - kd v). A reply reports the torque of the
     * command before the one it answers, and with replies late (a slow robot: the VM test saw
     * them 5 periods late, and after a stall of the robot's process a backlog of them) it may
     * answer an older one than the latest: any command of the last max_lost_replies + 2 periods
     * (a later reply is counted lost) may be the one in force. A ring of the latest commands; when
     * it does not reach back that far the torque is not judged (ambiguous). */
    bool driven;     /* in motor mode (FC sent, no FD since) */
    bool have_raw;
    double raw_p, raw_v;
#define HRL_CAN_CMD_HIST 256
    hrl_mit_cmd_t hist[HRL_CAN_CMD_HIST];
    int64_t hist_us[HRL_CAN_CMD_HIST];
    int hist_head, nhist; /* hist[hist_head] the latest */
    int torque_off_run; /* replies in a row whose torque was not the commanded */
    bool temp_unmonitored; /* its replies are 6 bytes: no temperature, no error code */
    hrl_mit_unwrap_t uw;
    bool have_pos;
    double pos, rate, torque; /* joint side: rad, rad/s, N m */
    int error;
    double temp_c;
} hrl_can_motor_t;

typedef struct {
    hrl_can_cfg_t c;
    int8_t state;    /* HRL_CAN_STATUS_T_STATE_* */
    int8_t wd;       /* HRL_CAN_STATUS_T_WD_* */
    int64_t period;  /* tick calls since init (the start-up probes' rhythm) */
    int64_t now;     /* us, the latest time any input carried (monotonic in hrl-can) */
    int64_t safe_since;   /* us, when the current safe sequence (zero/damp/disable) began */
    bool first_cmd_seen;  /* since motor mode was entered */
    bool estop;
    hrl_op_gate_t op_gate; /* which OPERATOR commands act (common/op_gate.h) */
    bool shutting_down;
    bool sent_this_period;
    bool step_due;        /* a new watchdog step (zero, damp) whose frames have not gone out yet */
    int8_t fault_cause;   /* HRL_CAN_FAULT_* (CAN_STATUS FAULT_*) of the latest fault */
    char fault_text[200]; /* its account: the cause, which motor, which value */
    int64_t fault_seq;    /* faults noted so far (hrl-can logs each new one) */

    const hrl_actuator_ops_t *ops[HRL_CAN_MAX_MOTORS]; /* each motor's type */
    hrl_can_motor_t m[HRL_CAN_MAX_MOTORS];
    bool pitch_seen;
    int64_t pitch_us;     /* time of the last pitch frame */
    bool rate_seen;       /* [pitch] rate_id: its frame came (since the last start-up) */
    int64_t rate_us;      /* time of the last rate frame */
    double pitch, pitch_rate, pitch_prev;
    bool have_pitch_prev;
    int pitch_since_state;

    /* commands */
    int64_t last_cmd_us;
    int64_t last_cmd_tick;
    int32_t trial;   /* of the last command taken (the servo's numbers) */
    int64_t states;  /* ROBOT_STATEs published */

    /* outputs */
    struct can_frame txq[HRL_CAN_TXQ];
    int tx_head, tx_n;
    bool state_ready;
    hrl_robot_state_t out;

    /* counters (CAN_STATUS) */
    int64_t frames_tx, frames_rx, frames_bad, error_frames, rejected, tx_dropped;
    int64_t rejected_session; /* of `rejected`: commands of another session (replay, second stack) */
    int32_t bus_off_count;
    bool link_down;       /* the interface is down (hrl_can_on_link) */
    int64_t limited;      /* motor commands whose torque a soft limit cut to zero */
} hrl_can_t;

enum { HRL_CAN_FAULT_NONE = 0, HRL_CAN_FAULT_SILENT = 1, HRL_CAN_FAULT_MOTOR_ERROR = 2,
       HRL_CAN_FAULT_OVER_TEMP = 3, HRL_CAN_FAULT_PITCH = 4, HRL_CAN_FAULT_BUS_OFF = 5,
       HRL_CAN_FAULT_MOTOR_RESET = 6, HRL_CAN_FAULT_START_POSE = 7, HRL_CAN_FAULT_LINK_DOWN = 8 };

/* Starts in WAIT_DEVICES and queues the first probes. c->motors outside 1 .. HRL_CAN_MAX_MOTORS
 * (a config not made by hrl_can_cfg_default / _read) is taken as HRL_CAN_MOTORS, an unknown motor
 * type as MIT. Motors past the two JOINT_COMMAND carries get zero torque (a bench's spare motor). */
void hrl_can_init(hrl_can_t *d, const hrl_can_cfg_t *c, int64_t now_us);
/* One received frame (data, error or remote). */
void hrl_can_on_frame(hrl_can_t *d, const struct can_frame *f, int64_t now_us);
/* Returns 1 when the command was taken as fresh, 0 when rejected (another session, stale,
 * duplicate, NaN/Inf, or not running). A command of another session changes nothing at all. */
int hrl_can_on_command(hrl_can_t *d, const hrl_joint_command_t *cmd, int64_t now_us);
/* The interface went down (ENETDOWN: `ip link set can0 down`, a USB adapter unplugged) or came up
 * again. Down: as bus-off, nothing is sent (the motors' own CAN timeouts zero them), cause
 * link-down. Up: as the controller's restart after a bus-off, the motors are told to leave motor
 * mode and the driver waits in FAULT for the operator's CLEAR (under an e-stop: re-probes, holds). */
void hrl_can_on_link(hrl_can_t *d, bool up, int64_t now_us);
/* OPERATOR carries no session: ESTOP is taken from anyone, in any state (the e-stop always wins). */
void hrl_can_on_operator(hrl_can_t *d, const hrl_operator_t *op, int64_t now_us);
/* The period clock: call once per period. Watchdog, start-up probes, reply and pitch timeouts; the
 * timeouts compare times (n periods = n * period_us), so a late call does not shorten them. */
void hrl_can_tick(hrl_can_t *d, int64_t now_us);
/* Queues zero torque then exit motor mode for every motor; further commands are rejected. */
void hrl_can_shutdown(hrl_can_t *d);

/* Outputs. take_frame pops the next frame to send (1) or says there is none (0); the caller counts
 * a frame as sent with hrl_can_sent(d, ok) so the driver's counters match the bus. */
int hrl_can_take_frame(hrl_can_t *d, struct can_frame *f);
void hrl_can_sent(hrl_can_t *d, bool ok);
/* 1 and the state when a new ROBOT_STATE is ready (once per complete set of replies). */
int hrl_can_take_state(hrl_can_t *d, hrl_robot_state_t *s);
void hrl_can_status(const hrl_can_t *d, hrl_can_status_t *s, int64_t now_us);

const char *hrl_can_state_name(int state);
const char *hrl_can_wd_name(int wd);
const char *hrl_can_fault_name(int cause);

#endif
