/* hrl-can-probe's matcher: a reply of one motor, on either id convention. */
#include "drivers/can_probe.h"

#include "drivers/can_driver.h"

int hrl_can_probe_match(const struct can_frame *f, int id, int master_id, const hrl_mit_range_t *r,
                        hrl_can_probe_t *out)
{
    if (f->can_id & (CAN_ERR_FLAG | CAN_EFF_FLAG | CAN_RTR_FLAG)) return 0;
    int on = (int)(f->can_id & CAN_SFF_MASK);
    if ((on != master_id && on != id) || (f->can_dlc != 6 && f->can_dlc != 8) || f->data[0] != id) return 0;
    /* on its own id an 8-byte frame may be another master's command to it: a command's byte 0 is
     * the position's high byte; only a frame that decodes as a reply naming it counts, as hrl-can */
    hrl_mit_reply_t m;
    if (hrl_mit_decode_reply(r, f->data, f->can_dlc, &m) < 0) return 0;
    *out = (hrl_can_probe_t){.reply_id = on == master_id ? HRL_CAN_REPLY_MASTER : HRL_CAN_REPLY_MOTOR,
                             .dlc = f->can_dlc, .p = m.p, .v = m.v, .t = m.t, .temp_c = m.temp_c,
                             .error = m.error};
    return 1;
}
