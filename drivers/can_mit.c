/* MIT mini-cheetah actuator protocol codec: bit packing of the command and reply frames, the
 * special mode frames, and host-side turn tracking. Written from the protocol description in
 * docs/can.md. */
#include "drivers/can_mit.h"

#include <math.h>
#include <string.h>

void hrl_mit_range_default(hrl_mit_range_t *r)
{
    *r = (hrl_mit_range_t){.p_min = -12.5, .p_max = 12.5, .v_min = -50.0, .v_max = 50.0,
                           .kp_min = 0.0, .kp_max = 500.0, .kd_min = 0.0, .kd_max = 5.0,
                           .t_min = -25.0, .t_max = 25.0};
}

unsigned hrl_mit_to_uint(double x, double min, double max, int bits)
{
    unsigned top = (1u << bits) - 1u;
    if (!(x > min)) return 0; /* also NaN: the lowest code is the firmware's own floor */
    if (x >= max) return top;
    double u = (x - min) * (double)top / (max - min);
    unsigned k = (unsigned)u; /* truncation, as the firmware */
    return k > top ? top : k;
}

double hrl_mit_from_uint(unsigned u, double min, double max, int bits)
{
    unsigned top = (1u << bits) - 1u;
    return (double)u * (max - min) / (double)top + min;
}

void hrl_mit_encode_cmd(const hrl_mit_range_t *r, const hrl_mit_cmd_t *c, uint8_t out[8])
{
    unsigned p = hrl_mit_to_uint(c->p, r->p_min, r->p_max, HRL_MIT_P_BITS);
    unsigned v = hrl_mit_to_uint(c->v, r->v_min, r->v_max, HRL_MIT_V_BITS);
    unsigned kp = hrl_mit_to_uint(c->kp, r->kp_min, r->kp_max, HRL_MIT_KP_BITS);
    unsigned kd = hrl_mit_to_uint(c->kd, r->kd_min, r->kd_max, HRL_MIT_KD_BITS);
    unsigned t = hrl_mit_to_uint(c->t, r->t_min, r->t_max, HRL_MIT_T_BITS);
    out[0] = (uint8_t)(p >> 8);
    out[1] = (uint8_t)(p & 0xFF);
    out[2] = (uint8_t)(v >> 4);
    out[3] = (uint8_t)(((v & 0xF) << 4) | (kp >> 8));
    out[4] = (uint8_t)(kp & 0xFF);
    out[5] = (uint8_t)(kd >> 4);
    out[6] = (uint8_t)(((kd & 0xF) << 4) | (t >> 8));
    out[7] = (uint8_t)(t & 0xFF);
}

int hrl_mit_decode_cmd(const hrl_mit_range_t *r, const uint8_t *d, int len, hrl_mit_cmd_t *c)
{
    if (len != 8 || hrl_mit_decode_special(d, len) != HRL_MIT_NONE) return -1;
    unsigned p = ((unsigned)d[0] << 8) | d[1];
    unsigned v = ((unsigned)d[2] << 4) | (d[3] >> 4);
    unsigned kp = ((unsigned)(d[3] & 0xF) << 8) | d[4];
    unsigned kd = ((unsigned)d[5] << 4) | (d[6] >> 4);
    unsigned t = ((unsigned)(d[6] & 0xF) << 8) | d[7];
    c->p = hrl_mit_from_uint(p, r->p_min, r->p_max, HRL_MIT_P_BITS);
    c->v = hrl_mit_from_uint(v, r->v_min, r->v_max, HRL_MIT_V_BITS);
    c->kp = hrl_mit_from_uint(kp, r->kp_min, r->kp_max, HRL_MIT_KP_BITS);
    c->kd = hrl_mit_from_uint(kd, r->kd_min, r->kd_max, HRL_MIT_KD_BITS);
    c->t = hrl_mit_from_uint(t, r->t_min, r->t_max, HRL_MIT_T_BITS);
    return 0;
}

int hrl_mit_encode_reply(const hrl_mit_range_t *r, const hrl_mit_reply_t *m, uint8_t out[8])
{
    /* The firmware reports position modulo its span rather than saturating it. */
    double span = r->p_max - r->p_min;
    double p = m->p;
    if (isfinite(p) && (p < r->p_min || p > r->p_max)) p = r->p_min + fmod(fmod(p - r->p_min, span) + span, span);
    unsigned pu = hrl_mit_to_uint(p, r->p_min, r->p_max, HRL_MIT_P_BITS);
    unsigned v = hrl_mit_to_uint(m->v, r->v_min, r->v_max, HRL_MIT_V_BITS);
    unsigned t = hrl_mit_to_uint(m->t, r->t_min, r->t_max, HRL_MIT_T_BITS);
    out[0] = (uint8_t)m->id;
    out[1] = (uint8_t)(pu >> 8);
    out[2] = (uint8_t)(pu & 0xFF);
    out[3] = (uint8_t)(v >> 4);
    out[4] = (uint8_t)(((v & 0xF) << 4) | (t >> 8));
    out[5] = (uint8_t)(t & 0xFF);
    if (!m->extended) return 6;
    double tc = m->temp_c + HRL_MIT_TEMP_OFFSET;
    out[6] = (uint8_t)(tc < 0 ? 0 : tc > 255 ? 255 : lround(tc));
    out[7] = (uint8_t)m->error;
    return 8;
}

int hrl_mit_decode_reply(const hrl_mit_range_t *r, const uint8_t *d, int len, hrl_mit_reply_t *m)
{
    if (len != 6 && len != 8) return -1;
    unsigned p = ((unsigned)d[1] << 8) | d[2];
    unsigned v = ((unsigned)d[3] << 4) | (d[4] >> 4);
    unsigned t = ((unsigned)(d[4] & 0xF) << 8) | d[5];
    m->id = d[0];
    m->p = hrl_mit_from_uint(p, r->p_min, r->p_max, HRL_MIT_P_BITS);
    m->v = hrl_mit_from_uint(v, r->v_min, r->v_max, HRL_MIT_V_BITS);
    m->t = hrl_mit_from_uint(t, r->t_min, r->t_max, HRL_MIT_T_BITS);
    m->extended = len == 8;
    m->temp_c = m->extended ? (double)d[6] - HRL_MIT_TEMP_OFFSET : NAN;
    m->error = m->extended ? d[7] : HRL_MIT_ERR_NONE;
    return 0;
}

void hrl_mit_encode_special(hrl_mit_special_t s, uint8_t out[8])
{
    memset(out, 0xFF, 7);
    out[7] = (uint8_t)s;
}

hrl_mit_special_t hrl_mit_decode_special(const uint8_t *d, int len)
{
    if (len != 8) return HRL_MIT_NONE;
    for (int i = 0; i < 7; i++)
        if (d[i] != 0xFF) return HRL_MIT_NONE;
    if (d[7] == HRL_MIT_ENTER || d[7] == HRL_MIT_EXIT || d[7] == HRL_MIT_ZERO)
        return (hrl_mit_special_t)d[7];
    return HRL_MIT_NONE;
}

double hrl_mit_unwrap(hrl_mit_unwrap_t *u, const hrl_mit_range_t *r, double raw)
{
    double span = r->p_max - r->p_min;
    if (u->have) {
        double d = raw - u->last_raw;
        if (d > 0.5 * span) u->turns--;
        else if (d < -0.5 * span) u->turns++;
    }
    u->have = true;
    u->last_raw = raw;
    return raw + (double)u->turns * span;
}

const char *hrl_mit_error_name(int code)
{
    static const char *const n[] = {"none", "over-temperature", "over-current", "over-voltage",
                                    "under-voltage", "encoder", "MOSFET over-temperature", "locked"};
    return code >= 0 && code < (int)(sizeof n / sizeof n[0]) ? n[code] : "unknown";
}
