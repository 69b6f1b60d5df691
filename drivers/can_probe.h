/* hrl-can-probe's matcher: is a received frame motor `id`'s answer to a probe, and what does it
 * say (which id it came on, its length, position, temperature, error code)? Pure, so the unit tests
 * run it against the virtual robot in both reply conventions. */
#ifndef HRL_DRIVERS_CAN_PROBE_H
#define HRL_DRIVERS_CAN_PROBE_H

#include <linux/can.h>
#include <stdbool.h>

#include "drivers/can_mit.h"

typedef struct {
    int reply_id;  /* HRL_CAN_REPLY_MASTER (on master_id) or HRL_CAN_REPLY_MOTOR (on its own id) */
    int dlc;       /* 6, or 8 with temperature and error code */
    double p, v, t; /* motor side, decoded with the ranges given */
    double temp_c; /* NaN for a 6-byte reply */
    int error;
} hrl_can_probe_t;

/* 1 when f is a reply of motor `id` (byte 0 = id, 6 or 8 bytes, a standard data frame on master_id
 * or on id itself), filling *out; 0 otherwise. */
int hrl_can_probe_match(const struct can_frame *f, int id, int master_id, const hrl_mit_range_t *r,
                        hrl_can_probe_t *out);

#endif
