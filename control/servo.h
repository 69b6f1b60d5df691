/* The servo: paper eq. 18 as a pure function, and the servo node's logic (lockstep protocol, clocked
 * latest-value mode, safety rules) as a state struct with step functions and no I/O. hrl-servo wires
 * it to LCM; hrl-train calls the same functions in the same order, so both give bit-identical
 * commands. Joint order everywhere: [0] hip theta1, [1] knee theta2. */
#ifndef HRL_CONTROL_SERVO_H
#define HRL_CONTROL_SERVO_H

#include <stdint.h>

#include "common/config.h"
#include "common/op_gate.h"
#include "hrl_actor_output_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_trial_t.h"

enum { HRL_SERVO_HOLD_NONE = -1, HRL_SERVO_HOLD_HIP = 0, HRL_SERVO_HOLD_KNEE = 1 };
/* Clocked, between trials (before the first START, after a trial's END): what the motors get. */
enum { HRL_SERVO_IDLE_DAMP = 0, HRL_SERVO_IDLE_ZERO = 1, HRL_SERVO_IDLE_HOLD = 2,
       HRL_SERVO_IDLE_STRAIGHT = 3 };

typedef struct {
    double k;                  /* N m/rad   (config k_deg, N m/deg: 0.26) */
    double b;                  /* N m s/rad (config b_deg, N m s/deg: 0.017) */
    double u_max;              /* N m, the saturation of h */
    double tau_limit;          /* N m, clamp applied after the law, always */
    double tau_sign[2];        /* +1 or -1: law torque (positive raises theta_j) to command torque */
    int hold_joint;            /* HRL_SERVO_HOLD_*: this joint is servoed to hold_angle */
    double hold_angle;         /* rad */
    double joint_min[2];       /* rad: a state beyond these gives zero torque */
    double joint_max[2];
    int64_t max_state_age_us;  /* clocked: a state older than this gives zero torque */
    int learner_every;         /* ticks between ACTOR_OUTPUTs (10: 10 ms learner, 1 ms servo) */
    double lockstep_timeout_s; /* process: longest wall wait for an ACTOR_OUTPUT */
    double stall_timeout_s;    /* process, lockstep: longest wall wait for the next ROBOT_STATE while a
                                  trial runs (the stack stopped stepping); longer than the LCM
                                  outages the resend rules recover from */
    int clocked;               /* 0 lockstep, 1 clocked */
    int64_t period_us;         /* clocked period */
    double status_hz;          /* SERVO_STATUS rate */
    int64_t session;           /* written into every JOINT_COMMAND; the plant obeys only its own
                                  session (0: none configured, matches an unconfigured plant) */
    int idle;                  /* clocked: HRL_SERVO_IDLE_*, [servo] between_trials */
    double idle_kd;            /* N m s/rad at the joint: MODE_DAMP between trials */
    double idle_tau_max;       /* N m: straight, the law's PD to straight joints clamped to this */
} hrl_servo_params_t;

void hrl_servo_params_default(hrl_servo_params_t *p);
/* Section [servo] over the defaults. 0, or -1 with the error recorded in cfg. */
int hrl_servo_params_from_config(hrl_servo_params_t *p, hrl_cfg_t *cfg);

/* h(x) = (2/pi) atan((pi/2) x): saturates at +-1, slope 1 at 0. */
double hrl_servo_h(double x);
/* Eq. 18 for one joint, before sign and clamp: u_max h((k (theta_hat - theta) - b theta_dot) / u_max + u). */
double hrl_servo_law1(const hrl_servo_params_t *p, double theta_hat, double theta, double theta_dot,
                      double u);
/* Both joints: eq. 18, the hold mode (that joint PD to hold_angle, its u ignored), the sign, and the
 * clamp to tau_limit. theta, theta_dot are the joint angles (hip, knee), not robot_state's theta[3]. */
void hrl_servo_law(const hrl_servo_params_t *p, const double theta_hat[2], const double u[2],
                   const double theta[2], const double theta_dot[2], double tau[2]);

typedef struct {
    hrl_servo_params_t p;

    hrl_robot_state_t st;      /* latest accepted state */
    int have_state;
    int state_bad;             /* it held a NaN/Inf */
    int64_t state_arrival_us;  /* clocked: wall (monotonic) time it was received */

    hrl_actor_output_t out;    /* latest output of the current trial (zero-order hold) */
    int have_out;
    int out_bad;
    hrl_actor_output_t early;  /* an output that arrived before the state it belongs to */
    int have_early;

    int pending;               /* lockstep: the state's command waits for its ACTOR_OUTPUT */
    int pending_ended;         /* ... but its trial ended, so no answer is expected */
    int restart;               /* TRIAL PHASE_START seen: tick 0 of one of restart_trial[] starts
                                  it: the last 4 numbers heard since this trial began,
                                  so that one forged START cannot push the planner's out */
    int32_t restart_trial[4];
    int n_restart;
    int ended;                 /* TRIAL PHASE_END of the current state's trial heard: nothing more
                                  is expected in it (no ACTOR_OUTPUT; the stack waits for a START) */

    int holding;               /* PD-only hold of the posture captured when holding began */
    double hold_pos[2];

    int estop;                 /* latched until CLEAR */
    hrl_op_gate_t op_gate;     /* which OPERATOR commands act (common/op_gate.h) */
    int stopped;               /* STOP until START or RESUME */
    int quit;                  /* operator QUIT */
    int done;                  /* TRIAL PHASE_DONE: the run is over */

    int safety;                /* SAFE_* of the last command */
    int32_t state_age_us;      /* of the last command */
    int64_t periods;           /* commands made */
    int64_t rejected;          /* inputs rejected: NaN/Inf, old or duplicate states, stale outputs */
    int64_t stale_outputs;     /* ACTOR_OUTPUTs for an old tick or trial */
    int64_t dropped;           /* pending states dropped by a new trial */

    /* Clocked: the servo owns the tick, the planner's TRIAL START the trial (docs/stack.md, "Who
     * numbers what"). Every command carries (ck_trial, ck_tick); the driver stamps them on the state
     * it reads after that command. */
    int32_t ck_trial;          /* the trial of the last START taken (0 before the first) */
    int64_t ck_tick;           /* periods since that trial's first period */
    int64_t ck_t0_us;          /* monotonic time of that first period */
    int ck_in_trial;           /* between its START and its END */
    int ck_start_pending;      /* a START came: the next period is tick 0 of ck_next_trial */
    int32_t ck_next_trial;
} hrl_servo_t;

void hrl_servo_init(hrl_servo_t *s, const hrl_servo_params_t *p);

/* Lockstep: returns 1 and fills cmd when the command for this state can go out now; 0 when it must
 * wait for the ACTOR_OUTPUT of this tick (every learner_every-th tick); -1 when the state is ignored.
 * Lockstep takes only the state the plant can send next: tick k + 1 of the current trial once the
 * command of tick k is out, or tick 0 of the trial of the latest TRIAL START heard (or, before any
 * state, the first one). Anything else (a forged or replayed state, another stack's) is rejected
 * and changes nothing. Clocked: stores the state and returns 0 (or -1). */
int hrl_servo_on_state(hrl_servo_t *s, const hrl_robot_state_t *st, hrl_joint_command_t *cmd);
/* The same, with the wall time the state arrived (clocked mode measures state age from it). */
int hrl_servo_on_state_at(hrl_servo_t *s, const hrl_robot_state_t *st, int64_t arrival_us,
                          hrl_joint_command_t *cmd);
/* Returns 1 and fills cmd when this output completes the pending state of its tick and trial. */
int hrl_servo_on_actor(hrl_servo_t *s, const hrl_actor_output_t *a, hrl_joint_command_t *cmd);
/* ESTOP latches until CLEAR; STOP holds until START or RESUME; QUIT sets s->quit. */
void hrl_servo_on_operator(hrl_servo_t *s, const hrl_operator_t *op);
/* PHASE_START: the next tick-0 state starts a trial; PHASE_END: no answer is expected for a pending
 * state of that trial; PHASE_DONE: s->done. */
void hrl_servo_on_trial(hrl_servo_t *s, const hrl_trial_t *t);
/* Clocked: one command from the latest state and the latest output at monotonic time now_us,
 * stamped with the servo's own (trial, tick): tick = periods of period_us since the trial's first
 * period (a missed period is skipped, so tick stays the trial's time in ms). Between trials the
 * command is [servo] between_trials (damping by default), never the last trial's output. */
void hrl_servo_clocked(hrl_servo_t *s, int64_t now_us, hrl_joint_command_t *cmd);
/* Lockstep: 1 while a pending state waits for an answer that is expected. */
int hrl_servo_waiting(const hrl_servo_t *s);
/* Lockstep: 1 while a trial runs (a state of it taken, its END not heard, the run not DONE): the
 * stack must step, so a new tick answered is expected soon; the process times it (its watchdog). */
int hrl_servo_in_trial(const hrl_servo_t *s);
/* The command a safe shutdown sends: MODE_ZERO for the last state's tick and trial. */
void hrl_servo_zero(const hrl_servo_t *s, int64_t utime, hrl_joint_command_t *cmd);
/* Node fields of SERVO_STATUS; utime, overruns and latencies are the caller's (it owns the clock). */
void hrl_servo_status(const hrl_servo_t *s, hrl_servo_status_t *st);

#endif
