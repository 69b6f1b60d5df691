/* Length-checked decoding of trial_t and operator_t (see lcm_safe.h). */
#include "common/lcm_safe.h"

#include <string.h>

static int64_t rejected;

int64_t hrl_lcm_safe_rejected(void) { return rejected; }

static int32_t be32(const uint8_t *p)
{
    return (int32_t)((uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]);
}

/* Offsets follow the field order of lcmtypes/trial_t.lcm and operator_t.lcm after the 8-byte
 * fingerprint; test_lcm_safe checks them against real encodings. */
enum { TRIAL_NCELLS_AT = 8 + 8 + 8 + 4 + 1 + 1 + 24 + 24 + 8 + 8 + 4 + 4 };
enum { OPERATOR_STRLEN_AT = 8 + 8 + 4 + 1 };

int hrl_trial_lengths_ok(const uint8_t *d, int len)
{
    if (len < TRIAL_NCELLS_AT + 4) return 0;
    int32_t n = be32(d + TRIAL_NCELLS_AT);
    return n >= 0 && (int64_t)TRIAL_NCELLS_AT + 4 + 4 * (int64_t)n <= len;
}

int hrl_operator_lengths_ok(const uint8_t *d, int len)
{
    if (len < OPERATOR_STRLEN_AT + 4) return 0;
    int32_t n = be32(d + OPERATOR_STRLEN_AT); /* includes the NUL */
    if (n < 1 || (int64_t)OPERATOR_STRLEN_AT + 4 + n > len) return 0;
    return d[OPERATOR_STRLEN_AT + 4 + n - 1] == 0;
}

typedef struct {
    void *handler;
    void *user;
} slot_t;
static slot_t trial_slots[8], op_slots[8];
static int n_trial, n_op;

static void on_trial_raw(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    slot_t *s = u;
    hrl_trial_t m;
    memset(&m, 0, sizeof m);
    if (!hrl_trial_lengths_ok(rb->data, (int)rb->data_size) ||
        hrl_trial_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) {
        hrl_trial_t_decode_cleanup(&m);
        rejected++;
        return;
    }
    ((hrl_trial_handler_t)s->handler)(rb, ch, &m, s->user);
    hrl_trial_t_decode_cleanup(&m);
}

static void on_operator_raw(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    slot_t *s = u;
    hrl_operator_t m;
    memset(&m, 0, sizeof m);
    if (!hrl_operator_lengths_ok(rb->data, (int)rb->data_size) ||
        hrl_operator_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) {
        hrl_operator_t_decode_cleanup(&m);
        rejected++;
        return;
    }
    ((hrl_operator_handler_t)s->handler)(rb, ch, &m, s->user);
    hrl_operator_t_decode_cleanup(&m);
}

lcm_subscription_t *hrl_subscribe_trial(lcm_t *lcm, const char *channel, hrl_trial_handler_t h,
                                        void *user)
{
    if (n_trial >= 8) return NULL;
    slot_t *s = &trial_slots[n_trial++];
    s->handler = (void *)h;
    s->user = user;
    return lcm_subscribe(lcm, channel, on_trial_raw, s);
}

lcm_subscription_t *hrl_subscribe_operator(lcm_t *lcm, const char *channel,
                                           hrl_operator_handler_t h, void *user)
{
    if (n_op >= 8) return NULL;
    slot_t *s = &op_slots[n_op++];
    s->handler = (void *)h;
    s->user = user;
    return lcm_subscribe(lcm, channel, on_operator_raw, s);
}
