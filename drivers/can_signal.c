/* DBC-style signal codec over whole bytes: byte order, sign extension, scale and offset. */
#include "drivers/can_signal.h"

#include <math.h>

int hrl_can_signal_check(const hrl_can_signal_t *s, int dlc)
{
    if (s->length < 1 || s->length > 4 || s->start < 0 || !(s->scale != 0.0) || !isfinite(s->scale))
        return -1;
    return s->start + s->length <= dlc && dlc <= 8 ? 0 : -1;
}

double hrl_can_signal_decode(const hrl_can_signal_t *s, const uint8_t *data)
{
    uint32_t raw = 0;
    for (int i = 0; i < s->length; i++) {
        int b = s->big_endian ? s->start + i : s->start + s->length - 1 - i;
        raw = (raw << 8) | data[b];
    }
    int bits = 8 * s->length;
    double v;
    if (s->is_signed && bits < 32 && (raw & (1u << (bits - 1))))
        v = (double)raw - (double)(1ull << bits);
    else if (s->is_signed && bits == 32)
        v = (double)(int32_t)raw;
    else
        v = (double)raw;
    return v * s->scale + s->offset;
}

void hrl_can_signal_encode(const hrl_can_signal_t *s, double value, uint8_t *data)
{
    int bits = 8 * s->length;
    double lo = s->is_signed ? -(double)(1ull << (bits - 1)) : 0.0;
    double hi = s->is_signed ? (double)(1ull << (bits - 1)) - 1.0 : (double)(1ull << bits) - 1.0;
    double r = (value - s->offset) / s->scale;
    r = isnan(r) ? 0.0 : nearbyint(r);
    if (r < lo) r = lo;
    if (r > hi) r = hi;
    int64_t ri = (int64_t)r;
    uint32_t raw = (uint32_t)(ri & (int64_t)((1ull << bits) - 1));
    for (int i = 0; i < s->length; i++) {
        int b = s->big_endian ? s->start + s->length - 1 - i : s->start + i;
        data[b] = (uint8_t)(raw & 0xFF);
        raw >>= 8;
    }
}
