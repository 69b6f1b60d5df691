/* hrl-can-probe's motion and measurement logic, pure (no I/O, no clock of its own), so the unit
 * tests drive it with made-up times and postures:
 *   the dead-man: motion is allowed only while the operator's key keeps coming;
 *   hold / jog: a PD to a posture captured when the dead-man is taken (hold), the same with one
 *     joint's target ramped at a bounded rate over a bounded travel, never past the soft limits
 *     (jog); the torque is clamped to a small limit and is zero whenever motion is not allowed;
 *   measure: a joint's sign, gear and offset ([motorN] sign, gear, offset_deg) from two motor
 *     readings taken before and after a known rotation of the joint.
 * Every angle and torque here is joint side (rad, N m) unless it says motor. */
#ifndef HRL_DRIVERS_PROBE_MOTION_H
#define HRL_DRIVERS_PROBE_MOTION_H

#include <stdbool.h>
#include <stdint.h>

/* True while the dead-man key counts as held: a key event came (last_key_us >= 0; a negative
 * value means none yet) at most timeout_us before now_us. A time earlier than the key (a clock
 * that went back), a timeout <= 0 or no key at all: false. */
bool hrl_probe_deadman_ok(int64_t last_key_us, int64_t now_us, int64_t timeout_us);

/* The dead-man key (a space: it auto-repeats when held) refreshes; any other byte stops. */
#define HRL_PROBE_DEADMAN_KEY ' '
enum { HRL_PROBE_KEY_DEADMAN = 0, HRL_PROBE_KEY_STOP = 1 };
int hrl_probe_key_class(int byte);

typedef struct {
    double kp, kd;       /* N m/rad, N m s/rad: the PD to the target */
    double tau_max;      /* N m: |torque| clamp (> 0) */
    double rate;         /* rad/s: the jog's target speed (> 0) */
    double travel;       /* rad, signed: the jog's whole travel from where it starts; 0: hold */
    int joint;           /* the jogged joint (0 hip, 1 knee), -1: hold only */
    double lo[2], hi[2]; /* soft limits (may be -/+INFINITY): no target beyond, no torque further out */
} hrl_probe_motion_cfg_t;

typedef struct {
    hrl_probe_motion_cfg_t c;
    bool active;         /* the last step was allowed (torque on) */
    double target[2];    /* rad */
    double start, end;   /* rad: the jogged joint's travel, end = start + travel within the limits */
    int64_t last_us;
    int64_t takes;       /* times the dead-man was taken (a hold captured) */
} hrl_probe_motion_t;

/* 0, or -1 when the config is unusable (no positive finite tau_max or rate, kp or kd negative, a
 * joint other than -1, 0, 1, NaN positions). pos: where the joints are now. */
int hrl_probe_motion_init(hrl_probe_motion_t *m, const hrl_probe_motion_cfg_t *c, const double pos[2]);
/* One control step at now_us. allowed: the dead-man is held and the motors are answering. Out:
 * joint torques, always finite, |tau| <= tau_max, both zero when not allowed (or a position is
 * not finite). When the dead-man is taken again after a lapse, the targets are captured afresh
 * where the joints are (no jump back); the jog's end stays where init put it, so the travel is
 * bounded over all the takes. Returns 1 when the jog's target has reached its end (hold: 0). */
int hrl_probe_motion_step(hrl_probe_motion_t *m, int64_t now_us, bool allowed, const double pos[2],
                          const double vel[2], double tau[2]);

/* A step while the dead-man is held but the motors' answers are late (no PD on an old position):
 * zero torque, the targets kept (no re-capture, as after a lapse of the dead-man: the joints go
 * back to them once the answers come again) and the jog's ramp stopped where it is. */
void hrl_probe_motion_pause(hrl_probe_motion_t *m, int64_t now_us, double tau[2]);

/* joint = sign * (motor / gear - offset), as hrl-can converts (drivers/can_driver.c). */
double hrl_probe_joint_from_motor(double motor, double sign, double gear, double offset);
/* The motor's torque for a joint torque: sign * tau / gear (tau_joint = sign * gear * t_motor). */
double hrl_probe_motor_torque(double tau_joint, double sign, double gear);

typedef struct {
    double sign;   /* +1 or -1 */
    double gear;   /* motor rad per joint rad */
    double offset; /* rad; NaN unless the joint's angle at the first reading was given */
} hrl_probe_measure_t;

/* From motor positions m0 (first mark) and m1 (second), unwrapped motor rad, and the known joint
 * rotation turn (rad, signed, the joint's own convention) in between; from = the joint's angle at
 * the first mark (rad) or NaN. 0, or -1 when turn is 0 or not finite, or the motor moved less than
 * min_motor (rad: the joint was not turned, or the encoder saw nothing). */
int hrl_probe_measure(double m0, double m1, double turn, double from, double min_motor,
                      hrl_probe_measure_t *out);

#endif
