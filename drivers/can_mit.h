/* The MIT mini-cheetah actuator protocol ("MIT mode" of T-Motor AK and CubeMars motors) as pure
 * functions: command and reply frames to and from physical values, and the special mode frames.
 * Nothing here knows about sockets; the driver and the virtual CAN robot share it. */
#ifndef HRL_DRIVERS_CAN_MIT_H
#define HRL_DRIVERS_CAN_MIT_H

#include <stdbool.h>
#include <stdint.h>

/* Field widths on the wire. */
enum { HRL_MIT_P_BITS = 16, HRL_MIT_V_BITS = 12, HRL_MIT_KP_BITS = 12, HRL_MIT_KD_BITS = 12,
       HRL_MIT_T_BITS = 12 };

/* Encoding ranges of one motor model (firmware constants P_MIN ... T_MAX). Units are the motor's:
 * rad, rad/s, N m/rad, N m s/rad, N m. */
typedef struct {
    double p_min, p_max, v_min, v_max, kp_min, kp_max, kd_min, kd_max, t_min, t_max;
} hrl_mit_range_t;

/* AK70-10-like defaults: P +-12.5 rad, V +-50 rad/s, KP 0..500, KD 0..5, T +-25 N m. */
void hrl_mit_range_default(hrl_mit_range_t *r);

typedef struct {
    double p, v, kp, kd, t; /* desired position, velocity, gains, feed-forward torque */
} hrl_mit_cmd_t;

typedef struct {
    int id;          /* motor id in byte 0 */
    double p, v, t;  /* position (wraps within [p_min, p_max]), velocity, torque */
    bool extended;   /* the 8-byte form: temperature and error code present */
    double temp_c;   /* deg C (extended only) */
    int error;       /* HRL_MIT_ERR_* (extended only) */
} hrl_mit_reply_t;

/* Error codes of the 8-byte reply (byte 7), as CubeMars documents them. */
enum { HRL_MIT_ERR_NONE = 0, HRL_MIT_ERR_OVER_TEMP = 1, HRL_MIT_ERR_OVER_CURRENT = 2,
       HRL_MIT_ERR_OVER_VOLTAGE = 3, HRL_MIT_ERR_UNDER_VOLTAGE = 4, HRL_MIT_ERR_ENCODER = 5,
       HRL_MIT_ERR_MOSFET_TEMP = 6, HRL_MIT_ERR_LOCKED = 7 };
const char *hrl_mit_error_name(int code);
/* Byte 6 of the 8-byte reply carries temperature + this offset (so -40..215 deg C fit a byte). */
#define HRL_MIT_TEMP_OFFSET 40

/* Saturates x to [min, max] and maps it onto 0 .. 2^bits - 1 by truncation, as the firmware's
 * float_to_uint does (so 0 in a symmetric range lands half a step below the middle). NaN -> min. */
unsigned hrl_mit_to_uint(double x, double min, double max, int bits);
double hrl_mit_from_uint(unsigned u, double min, double max, int bits);

/* Command: 8 bytes, p16 v12 kp12 kd12 t12, big-endian bit fields. */
void hrl_mit_encode_cmd(const hrl_mit_range_t *r, const hrl_mit_cmd_t *c, uint8_t out[8]);
/* Returns 0, or -1 when len != 8 or the frame is a special frame. */
int hrl_mit_decode_cmd(const hrl_mit_range_t *r, const uint8_t *d, int len, hrl_mit_cmd_t *c);

/* Reply: id, p16, v12, t12 (6 bytes), optionally temperature and error (8 bytes). Returns the
 * length written (6 or 8). */
int hrl_mit_encode_reply(const hrl_mit_range_t *r, const hrl_mit_reply_t *m, uint8_t out[8]);
/* Accepts 6 or 8 bytes; returns 0, or -1 on any other length. */
int hrl_mit_decode_reply(const hrl_mit_range_t *r, const uint8_t *d, int len, hrl_mit_reply_t *m);

/* Special frames: FF x7 then FC (enter motor mode), FD (exit), FE (set zero, only while disabled). */
typedef enum { HRL_MIT_NONE = 0, HRL_MIT_ENTER = 0xFC, HRL_MIT_EXIT = 0xFD, HRL_MIT_ZERO = 0xFE }
    hrl_mit_special_t;
void hrl_mit_encode_special(hrl_mit_special_t s, uint8_t out[8]);
hrl_mit_special_t hrl_mit_decode_special(const uint8_t *d, int len);

/* Position unwrapping on the host: the motor reports p modulo the span of [p_min, p_max]; a jump
 * of more than half the span between two readings is a wrap. */
typedef struct {
    bool have;
    double last_raw;
    int64_t turns; /* spans added */
} hrl_mit_unwrap_t;
double hrl_mit_unwrap(hrl_mit_unwrap_t *u, const hrl_mit_range_t *r, double raw);

#endif
