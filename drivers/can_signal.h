/* DBC-style signals: a value packed in whole bytes of a CAN frame, physical = raw * scale + offset.
 * The pitch sensor is described this way in config, so a real inclinometer or IMU is a config change. */
#ifndef HRL_DRIVERS_CAN_SIGNAL_H
#define HRL_DRIVERS_CAN_SIGNAL_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    int start;        /* first byte, 0..7 */
    int length;       /* bytes, 1..4; 0 = the signal is absent */
    bool big_endian;  /* Motorola order (most significant byte first); else Intel */
    bool is_signed;   /* two's complement */
    double scale;     /* physical units per raw count */
    double offset;    /* physical = raw * scale + offset */
} hrl_can_signal_t;

/* 0 when the signal fits in dlc bytes, -1 otherwise (or when length is out of 1..4, scale 0). */
int hrl_can_signal_check(const hrl_can_signal_t *s, int dlc);
/* Physical value of the signal in data (the caller has checked the frame's length). */
double hrl_can_signal_decode(const hrl_can_signal_t *s, const uint8_t *data);
/* Writes the raw value nearest to `value`, saturated to the signal's raw range. */
void hrl_can_signal_encode(const hrl_can_signal_t *s, double value, uint8_t *data);

#endif
