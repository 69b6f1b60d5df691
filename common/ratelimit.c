/* Rate limiter for log lines (see ratelimit.h). */
#include "common/ratelimit.h"

#include <string.h>

void hrl_ratelimit_init(hrl_ratelimit_t *r, int burst, int64_t interval_us)
{
    memset(r, 0, sizeof *r);
    r->burst = burst < 1 ? 1 : burst;
    r->interval_us = interval_us < 1 ? 1 : interval_us;
}

int hrl_ratelimit_allow(hrl_ratelimit_t *r, int64_t now_us, int64_t *report)
{
    r->events++;
    *report = 0;
    /* a new window: the first event, or one a whole interval after the window opened (a clock
     * that went back keeps the window: it opens again once the clock has passed it) */
    if (!r->started || (now_us >= r->window_start && now_us - r->window_start >= r->interval_us)) {
        r->started = 1;
        r->window_start = now_us;
        r->used = 0;
    }
    if (r->used >= r->burst) {
        r->suppressed++;
        return 0;
    }
    r->used++;
    *report = r->suppressed;
    r->suppressed = 0;
    return 1;
}

int64_t hrl_ratelimit_take(hrl_ratelimit_t *r)
{
    int64_t k = r->suppressed;
    r->suppressed = 0;
    return k;
}
