/* The MIT mini-cheetah actuator protocol as an hrl-can actuator type: special frames FC/FD for
 * motor mode (FD is also the probe: harmless in any state, and answered), one 8-byte command frame
 * (kp = 0 always: torque and damping about zero velocity) on the motor's id, and replies that name
 * the motor in byte 0, on the master id (bgkatz firmware) or on the motor's own id (CubeMars AK
 * V1.x). The bit packing is drivers/can_mit.c. */
#include "drivers/actuator.h"

#include <string.h>

#include "drivers/can_driver.h"

static int special(const hrl_can_motor_cfg_t *mc, hrl_mit_special_t s, struct can_frame *out)
{
    memset(out, 0, sizeof *out);
    out->can_id = (canid_t)mc->id;
    out->can_dlc = 8;
    hrl_mit_encode_special(s, out->data);
    return 1;
}

static int mit_probe(const hrl_can_motor_cfg_t *mc, struct can_frame *out)
{
    return special(mc, HRL_MIT_EXIT, out);
}

static int mit_enable(const hrl_can_motor_cfg_t *mc, struct can_frame *out)
{
    return special(mc, HRL_MIT_ENTER, out);
}

static int mit_disable(const hrl_can_motor_cfg_t *mc, struct can_frame *out)
{
    return special(mc, HRL_MIT_EXIT, out);
}

static int mit_command(const hrl_can_motor_cfg_t *mc, double t, double kd, struct can_frame *out,
                       hrl_mit_cmd_t *as_read)
{
    hrl_mit_cmd_t c = {.p = 0.0, .v = 0.0, .kp = 0.0, .kd = kd, .t = t};
    memset(out, 0, sizeof *out);
    out->can_id = (canid_t)mc->id;
    out->can_dlc = 8;
    hrl_mit_encode_cmd(&mc->range, &c, out->data);
    /* an all-ones command would read as a special frame: nudge the lowest torque bit */
    if (hrl_mit_decode_special(out->data, 8) != HRL_MIT_NONE) out->data[7] ^= 1;
    if (as_read) hrl_mit_decode_cmd(&mc->range, out->data, 8, as_read);
    return 1;
}

static int mit_zero(const hrl_can_motor_cfg_t *mc, struct can_frame *out, hrl_mit_cmd_t *as_read)
{
    return mit_command(mc, 0.0, 0.0, out, as_read);
}

static int mit_damp(const hrl_can_motor_cfg_t *mc, double kd, struct can_frame *out, hrl_mit_cmd_t *as_read)
{
    return mit_command(mc, 0.0, kd, out, as_read);
}

/* Byte 0 names the motor in both conventions; on the motor's own id anything else there (another
 * master's command to it) is not a reply. */
static int mit_match(const hrl_can_motor_cfg_t *mc, int master_id, const struct can_frame *f)
{
    if (f->can_dlc < 1 || f->data[0] != mc->id) return 0;
    int on = (int)(f->can_id & CAN_SFF_MASK);
    if (on == master_id) return HRL_CAN_REPLY_MASTER;
    if (on == mc->id) return HRL_CAN_REPLY_MOTOR;
    return 0;
}

static int mit_decode(const hrl_can_motor_cfg_t *mc, const struct can_frame *f, hrl_mit_unwrap_t *track,
                      hrl_mit_reply_t *r)
{
    if (hrl_mit_decode_reply(&mc->range, f->data, f->can_dlc, r) < 0) return -1;
    /* the motor reports p modulo its span: the host counts the turns */
    if (track) r->p = hrl_mit_unwrap(track, &mc->range, r->p);
    return 0;
}

static int mit_rx_ids(const hrl_can_motor_cfg_t *mc, int master_id, int reply_id, int *ids, int max)
{
    int n = 0;
    if (reply_id != HRL_CAN_REPLY_MOTOR && n < max) ids[n++] = master_id;
    if (reply_id != HRL_CAN_REPLY_MASTER && n < max) ids[n++] = mc->id;
    return n;
}

const hrl_actuator_ops_t hrl_actuator_mit = {
    .name = "mit",
    .id_min = 1,
    .id_max = 255, /* the reply's byte 0 */
    .probe = mit_probe,
    .enable = mit_enable,
    .disable = mit_disable,
    .zero_torque = mit_zero,
    .damp = mit_damp,
    .command = mit_command,
    .match = mit_match,
    .decode = mit_decode,
    .error_name = hrl_mit_error_name,
    .rx_ids = mit_rx_ids,
};
