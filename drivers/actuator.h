/* The actuator interface of hrl-can: what the driver's state machine asks of one motor on the bus,
 * as a small table of operations per actuator type, so that a second protocol is a new file
 * (drivers/actuator_<type>.c and one line in drivers/actuator.c) and not edits across the state
 * machine. Pure functions over frames: no I/O, no state but what the caller passes in.
 *
 * Every value is on the motor's side (motor rad, rad/s, N m, N m s/rad): the driver owns the
 * joint <-> motor mapping (gear, sign, offset), the timing, the watchdog and the faults. A frame
 * that an operation writes asks the motor for one reply (the MIT firmware answers every frame);
 * docs/can.md, "Adding an actuator type", says what a protocol that does not must add. */
#ifndef HRL_DRIVERS_ACTUATOR_H
#define HRL_DRIVERS_ACTUATOR_H

#include <linux/can.h>
#include <stdbool.h>

#include "drivers/can_mit.h"

struct hrl_can_motor_cfg; /* drivers/can_driver.h: id, type, ranges, gear, sign, offset, limits */

/* [motorN] type: the implementations. 0 is MIT, so a zeroed motor config is an MIT motor. */
enum { HRL_ACT_MIT = 0, HRL_ACT_TYPES };

/* Frames one operation may write (MIT: one). */
#define HRL_ACT_MAX_TX 2

typedef struct hrl_actuator_ops {
    const char *name; /* the [motorN] type value */
    int id_min, id_max; /* the motor ids the protocol can address and name in its replies */
    /* Each returns the number of frames written to out (0 .. HRL_ACT_MAX_TX). */
    /* start-up: a frame every motor answers in any state, without driving it */
    int (*probe)(const struct hrl_can_motor_cfg *mc, struct can_frame *out);
    /* into the mode that takes torque commands; the motor starts from a zero command */
    int (*enable)(const struct hrl_can_motor_cfg *mc, struct can_frame *out);
    /* out of it (limp) */
    int (*disable)(const struct hrl_can_motor_cfg *mc, struct can_frame *out);
    /* the command frames for torque t (N m) and damping kd (N m s/rad) about zero velocity; *as_read
     * is the command as the motor will read it (quantised), for the driver's reset check.
     * zero_torque is command(0, 0) and damp command(0, kd) where the protocol has no mode of its
     * own for them. */
    int (*zero_torque)(const struct hrl_can_motor_cfg *mc, struct can_frame *out, hrl_mit_cmd_t *as_read);
    int (*damp)(const struct hrl_can_motor_cfg *mc, double kd, struct can_frame *out,
                hrl_mit_cmd_t *as_read);
    int (*command)(const struct hrl_can_motor_cfg *mc, double t, double kd, struct can_frame *out,
                   hrl_mit_cmd_t *as_read);
    /* Is f (a standard data frame) a reply of this motor? HRL_CAN_REPLY_MASTER or _MOTOR: yes, and
     * the convention it came in (the id it came on); 0: not this motor's. Length is decode's. */
    int (*match)(const struct hrl_can_motor_cfg *mc, int master_id, const struct can_frame *f);
    /* A matched reply to motor-side values; the position continuous (turns tracked in *track, only
     * on success). 0, or -1 when the frame is malformed (length). */
    int (*decode)(const struct hrl_can_motor_cfg *mc, const struct can_frame *f, hrl_mit_unwrap_t *track,
                  hrl_mit_reply_t *r);
    /* the name of an error code decode reported (0 = none) */
    const char *(*error_name)(int code);
    /* The ids this motor's replies may come on, for the receive filter (reply_id: HRL_CAN_REPLY_*).
     * Returns how many were written (at most max). */
    int (*rx_ids)(const struct hrl_can_motor_cfg *mc, int master_id, int reply_id, int *ids, int max);
} hrl_actuator_ops_t;

/* The table of a type; NULL for an unknown one. */
const hrl_actuator_ops_t *hrl_actuator_ops(int type);
/* The type of a name ("mit"), or -1. */
int hrl_actuator_type(const char *name);
/* NULL-terminated names in type order (a config choice list). */
const char *const *hrl_actuator_names(void);

/* drivers/actuator_mit.c: the MIT mini-cheetah protocol, replies on the master id (bgkatz firmware)
 * or on the motor's own id (CubeMars AK V1.x), byte 0 naming the motor in both. */
extern const hrl_actuator_ops_t hrl_actuator_mit;

#endif
