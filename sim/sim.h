/* The simulated robot: an ODE world of the planar three-link robot on a ground plane, stepped 1 ms
 * per call with the two joint torques, read through sensors like the real robot's (pitch and gyro of
 * the shank, two encoders, joint rates by differentiating the encoders). Pure: no I/O, no globals
 * of its own; each hrl_sim_t is independent. docs/model.md explains the choices. */
#ifndef HRL_SIM_SIM_H
#define HRL_SIM_SIM_H

#include <stdbool.h>
#include <stdint.h>

#include "common/config.h"
#include "common/rng.h"
#include "common/robot.h"
#include "hrl_robot_state_t.h"

#define HRL_SIM_MAX_DELAY 100 /* ticks a sensor may lag behind */

enum { HRL_SIM_STEP_DIRECT = 0, HRL_SIM_STEP_QUICK = 1 };         /* dWorldStep, dWorldQuickStep */
enum { HRL_FIX_FREE = 0, HRL_FIX_PIN_ANKLE = 1, HRL_FIX_WELD_SHANK = 2 }; /* test rigs */
enum { HRL_SENSOR_PITCH = 0, HRL_SENSOR_GYRO = 1, HRL_SENSOR_HIP = 2, HRL_SENSOR_KNEE = 3 };

typedef struct {
    hrl_robot_t robot;  /* [robot] */

    /* [sim] */
    double dt;          /* s, one step (the paper's 0.001) */
    int stepper;        /* HRL_SIM_STEP_* */
    int quick_iters;    /* iterations of QuickStep */
    double erp, cfm;    /* ODE's global joint error reduction and constraint force mixing */
    double contact_kp;  /* N/m, ground stiffness per contact point */
    double contact_kd;  /* N s/m, ground damping per contact point */
    double stop_kp;     /* N m/rad, joint-limit stop stiffness */
    double stop_kd;     /* N m s/rad, joint-limit stop damping */
    double tau_limit;   /* N m, a commanded |tau| beyond this is rejected (the node checks) */
    double kd_limit;    /* N m s/rad, largest damping gain a MODE_DAMP command may carry */
    double contact_margin; /* m, a part this close to the ground counts as touching (contact bits) */
    bool ground;        /* false: no ground at all (test rigs) */
    int fixture;        /* HRL_FIX_*: the ankle free, pinned to the world, or the shank welded */
    bool lock_hip, lock_knee; /* rigid joints (test rigs): held at their reset angle */
    int status_every_ms; /* simulated ms between SIM_STATUS messages of hrl-sim */

    /* [sensors]: per sensor (HRL_SENSOR_*) Gaussian noise std (rad or rad/s) and delay (ticks) */
    double noise[4];
    int delay[4];
    double enc_resolution; /* rad, encoder quantum (0: ideal) */
    double rate_tau;       /* s, first-order low-pass on the differentiated encoder rates (0: raw) */
    uint64_t seed;         /* noise stream seed */
} hrl_sim_params_t;

typedef struct hrl_sim hrl_sim_t;

/* Defaults: hrl_robot_default and the [sim]/[sensors] defaults (noise and delay off). */
void hrl_sim_params_default(hrl_sim_params_t *p);
/* Reads [robot], [sim], [sensors] over the defaults; 0, or -1 with the error recorded in cfg. */
int hrl_sim_params_from_config(hrl_sim_params_t *p, hrl_cfg_t *cfg);

/* NULL if ODE cannot be set up. The new sim is lying at rest, as after hrl_sim_reset(lying). */
hrl_sim_t *hrl_sim_new(const hrl_sim_params_t *p);
void hrl_sim_free(hrl_sim_t *s);

/* Places the robot in joint state (theta, theta_dot) with its lowest point on z = 0 (without a ground:
 * the ankle at z = 0) and the ankle at x = 0, not moving (the whole robot turns about the ankle at theta_dot[0]). Rebuilds the ODE world,
 * so the trajectory after a reset depends on nothing that came before it. */
void hrl_sim_reset(hrl_sim_t *s, const double theta[3], const double theta_dot[3]);
/* The same with the lowest point (the ankle, without a ground) `height` m above z = 0 and the ankle moving at v (x, z) m/s. */
void hrl_sim_reset_at(hrl_sim_t *s, const double theta[3], const double theta_dot[3], double height,
                      const double v[2]);
/* The noise stream that the next reset starts (e.g. the trial number), so that noisy runs repeat. */
void hrl_sim_set_noise_stream(hrl_sim_t *s, uint64_t stream);

/* One step of dt with joint torques tau = (hip, knee), N m, positive turning the distal link toward
 * +phi (robot.h). Non-finite torques are not applied (zero instead) and return -1. Returns -2 if the
 * state became non-finite (the sim is then faulted until the next reset), else 0. */
int hrl_sim_step(hrl_sim_t *s, const double tau[2]);

/* Sensors -> message fields: theta, theta_dot, tau (last applied), contacts, source. Leaves utime,
 * tick, trial and fault to the caller. */
void hrl_sim_read(hrl_sim_t *s, hrl_robot_state_t *out);

/* Ground truth, for tests and status. */
typedef struct {
    double theta[3], theta_dot[3]; /* exact, from the bodies */
    double ankle[2];               /* (x, z) m, world */
    double com[2], com_vel[2];     /* whole robot */
    double head_z, hip_z;          /* m above ground */
    double kinetic, potential;     /* J (potential: m g z of each body's centre of mass) */
    int32_t contacts;              /* CONTACT_* bits of the contacts found after the last step */
    int n_contacts;
    double hinge_angle[2];         /* ODE's own hip and knee hinge angles (0 when locked) */
    bool faulted;
} hrl_sim_truth_t;
void hrl_sim_truth(const hrl_sim_t *s, hrl_sim_truth_t *t);
double hrl_sim_energy(const hrl_sim_t *s); /* kinetic + potential, J */
int64_t hrl_sim_steps(const hrl_sim_t *s); /* since the last reset */
bool hrl_sim_faulted(const hrl_sim_t *s);  /* hrl_sim_truth's faulted, without the rest of it */
const hrl_sim_params_t *hrl_sim_params(const hrl_sim_t *s);
/* ODE warnings in this process so far (counted, never printed: see sim.c). */
long hrl_sim_ode_messages(void);

#endif
