#include "common/resend.h"

#include <string.h>

void hrl_resend_timer_init(hrl_resend_timer_t *t, int64_t period_us)
{
    memset(t, 0, sizeof *t);
    t->period_us = period_us < 1 ? 1 : period_us;
}

void hrl_resend_timer_sent(hrl_resend_timer_t *t, int64_t now_us)
{
    t->have = 1;
    t->last_us = now_us;
}

void hrl_resend_timer_touch(hrl_resend_timer_t *t, int64_t now_us) { t->last_us = now_us; }

void hrl_resend_timer_clear(hrl_resend_timer_t *t) { t->have = 0; }

int hrl_resend_timer_due(hrl_resend_timer_t *t, int64_t now_us, int armed)
{
    if (!t->have || !armed) return 0;
    /* the clock went back: not yet. (now - last) would overflow only when far more than any
     * period has passed: due. */
    if (now_us < t->last_us) return 0;
    if (!(t->last_us < 0 && now_us > INT64_MAX + t->last_us) && now_us - t->last_us < t->period_us)
        return 0;
    t->last_us = now_us;
    t->count++;
    return 1;
}

void hrl_resend_key_set(hrl_resend_key_t *k, int32_t trial, int64_t tick)
{
    k->have = 1;
    k->trial = trial;
    k->tick = tick;
}

void hrl_resend_key_clear(hrl_resend_key_t *k) { memset(k, 0, sizeof *k); }

int hrl_resend_key_matches(const hrl_resend_key_t *k, int32_t trial, int64_t tick)
{
    return k->have && k->trial == trial && k->tick == tick;
}

int hrl_resend_learner_pick(const hrl_resend_key_t *output, const hrl_resend_key_t *event,
                            int32_t trial, int64_t tick, int repeat, int waiting_event)
{
    if (hrl_resend_key_matches(output, trial, tick)) return HRL_RESEND_OUTPUT;
    if (hrl_resend_key_matches(event, trial, tick)) return HRL_RESEND_EVENT;
    if (repeat && waiting_event && event->have) return HRL_RESEND_EVENT_STUCK;
    return HRL_RESEND_NONE;
}
