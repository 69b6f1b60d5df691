/* The virtual CAN robot: a plant behind the bus protocol of the real one. Two MIT-mode motors (they
 * apply kp (p_des - p) + kd (v_des - v) + t_ff, clamped, as the firmware does, and zero their
 * command after their own CAN timeout) and the pitch sensor, with frames in and frames out and no
 * I/O. The plant is a small interface, so hrl-vrobot puts the ODE sim behind it and the tests a
 * toy one. One plant step (1 ms) per bus cycle: when every motor in motor mode has a new command.
 * As the MIT firmware does, a motor packs its reply before it applies the new command: the reply
 * describes the robot as the command found it. */
#ifndef HRL_SIM_VCAN_H
#define HRL_SIM_VCAN_H

#include <linux/can.h>
#include <stdbool.h>
#include <stdint.h>

#include "drivers/can_driver.h"

typedef struct {
    void *ctx;
    /* one step with joint torques (hip, knee), N m; non-zero on a plant fault */
    int (*step)(void *ctx, const double tau[2]);
    /* what the robot's sensors measure: theta = (pitch, hip, knee) rad, theta_dot rad/s */
    void (*read)(void *ctx, double theta[3], double theta_dot[3]);
    /* the operator puts the robot back lying at rest (hrl_vcan_control "place"); NULL: cannot */
    int (*place)(void *ctx);
} hrl_vcan_plant_t;

typedef struct {
    hrl_can_cfg_t bus;     /* the same [can], [motor*], [pitch] as hrl-can: ids, ranges, gear... */
    int can_timeout_us;    /* a motor in motor mode with no command this long zeroes it */
    bool extended_reply;   /* 8-byte replies with temperature and error code */
    double temp_c;         /* temperature the motors report */
    int pitch_idle_us;     /* the pitch sensor also sends this often when no step happens */
    int reply_id;          /* HRL_CAN_REPLY_MASTER (bgkatz) or _MOTOR (CubeMars AK V1.x) */
} hrl_vcan_params_t;

/* Reads [vrobot] (and the bus sections through hrl_can_cfg_read). 0, or -1 with err. */
int hrl_vcan_params_read(hrl_vcan_params_t *p, hrl_cfg_t *cfg, char *err, size_t errlen);
void hrl_vcan_params_default(hrl_vcan_params_t *p);

#define HRL_VCAN_TXQ 64
/* Motor rad per rotor turn: what a motor reads within after a reset (about an AK80-9's 2 pi / 9). */
#define HRL_VCAN_ROTOR_TURN (2.0 * M_PI / 9.0)

typedef struct {
    bool motor_mode;
    bool fresh;          /* a command since the last step */
    hrl_mit_cmd_t cmd;
    int64_t last_cmd_us;
    double zero;         /* motor rad subtracted from the position (set by FE) */
    double torque;       /* motor N m applied in the last step (what the next reply reports) */
    /* fault injection for tests and demos */
    bool silent;         /* receives but never answers */
    int error;           /* HRL_MIT_ERR_* reported in 8-byte replies */
    bool short_reply;    /* answers with a 5-byte frame (wrong length) */
    int drop;            /* the next this many replies are lost (a bus glitch) */
    int64_t resets;      /* brown-outs injected (`motor J reset 1`) */
} hrl_vcan_motor_t;

typedef struct {
    hrl_vcan_params_t p;
    hrl_vcan_plant_t plant;
    hrl_vcan_motor_t m[HRL_CAN_MOTORS];
    bool cycle_open;     /* some motor has a command the plant has not stepped on yet */
    int64_t first_fresh_us;
    int64_t last_pitch_us;
    bool pitch_silent;   /* fault injection: no pitch frame (nor rate frame) */
    bool rate_silent;    /* fault injection: no rate frame ([pitch] rate_id) */
    double tau[2];       /* joint torques of the last step */
    struct can_frame txq[HRL_VCAN_TXQ];
    int tx_head, tx_n;
    int64_t steps, frames_rx, frames_tx, frames_bad, tx_dropped, timeouts, plant_faults, placed;
} hrl_vcan_t;

void hrl_vcan_init(hrl_vcan_t *v, const hrl_vcan_params_t *p, hrl_vcan_plant_t plant,
                   int64_t now_us);
void hrl_vcan_on_frame(hrl_vcan_t *v, const struct can_frame *f, int64_t now_us);
/* The motors' CAN timeouts and the idle pitch frames; call at least every millisecond. */
void hrl_vcan_poll(hrl_vcan_t *v, int64_t now_us);
int hrl_vcan_take_frame(hrl_vcan_t *v, struct can_frame *f);
/* The joint state the motors and sensor would report now (from the plant): motor side. */
void hrl_vcan_motor_state(const hrl_vcan_t *v, int j, double *p, double *vel);
/* Runtime control (hrl-vrobot --control): one command line,
 *   place   (the operator's act: the robot back lying at rest, the motors as they were)
 *   motor J silent 0|1    motor J error CODE    motor J short 0|1    motor J drop N (the next N
 *   replies lost)    motor J reset 1 (a brown-out: idle mode, command and turn count lost)
 *   pitch silent 0|1    rate silent 0|1 (the rate's own frame, [pitch] rate_id)    temp DEG_C
 * (J = 0 hip, 1 knee; CODE = HRL_MIT_ERR_*). 0 when applied, -1 with a one-line reason in err. */
int hrl_vcan_control(hrl_vcan_t *v, const char *line, char *err, size_t errlen);

#endif
