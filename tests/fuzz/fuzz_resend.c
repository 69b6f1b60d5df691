/* libFuzzer target: the resend decisions of the process mains (common/resend.h), driven by a
 * sequence of operations read from the input, each 4 bytes: an opcode (low 3 bits) and a signed
 * clock step (the other 3 bytes; the clock may go back, and jump to near either end of int64 with bit 3). The
 * first 4 bytes give the timer's period (0 included: taken as 1).
 *
 * Oracles (abort on failure), beyond no crash or sanitizer report:
 *  - the timer agrees with a reference model computed in 128-bit arithmetic: it resends exactly
 *    when something was sent since the init or the last clear, the caller arms it, and at least a
 *    period has passed since the last send, touch or resend; the clock going back never resends;
 *  - it never resends what it was not given: no resend before the first send or after a clear
 *    until the next send (each send gives a new message id; a resend is of the last id given);
 *  - resends are bounded per interval: two resends with no send or touch between are at least a
 *    period apart, and its count is the number of resends it returned;
 *  - the echo keys: a key matches only the (trial, tick) last set, never after a clear; the
 *    learner's pick resends its output only for the state that output answered, its event only
 *    for that event's state or, stuck before a sub-goal, for a repeated state with an event given,
 *    and nothing else. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/resend.h"

static void fail(const char *what, size_t at)
{
    fprintf(stderr, "fuzz_resend: %s (operation %zu)\n", what, at);
    abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n)
{
    if (n < 4) return 0;
    int64_t period = (int64_t)((uint32_t)d[0] << 24 | (uint32_t)d[1] << 16 | (uint32_t)d[2] << 8 | d[3]);
    if (d[0] & 0x80) period = -period; /* negative periods are taken as 1 */
    hrl_resend_timer_t t;
    hrl_resend_timer_init(&t, period);
    const int64_t P = period < 1 ? 1 : period;
    int64_t now = 0, last = 0, count = 0, last_resend = 0;
    int have = 0, resent_since_touch = 0;
    int64_t msg = 0, given = 0; /* the id of the last message sent (0: none since the clear) */
    hrl_resend_key_t out, ev;
    hrl_resend_key_clear(&out);
    hrl_resend_key_clear(&ev);
    int32_t out_trial = 0, ev_trial = 0;
    int64_t out_tick = 0, ev_tick = 0;
    int have_out = 0, have_ev = 0;
    for (size_t i = 4, op_i = 0; i + 4 <= n; i += 4, op_i++) {
        int op = d[i] & 7;
        int32_t step = (int32_t)((uint32_t)d[i + 1] << 16 | (uint32_t)d[i + 2] << 8 | d[i + 3]);
        if (step & 0x800000) step -= 0x1000000; /* 24-bit signed */
        /* a jump near either end of the clock (step within 2^23 of it), else a step */
        __int128 next = (d[i] & 8) ? ((d[i] & 16) ? (__int128)INT64_MAX - 0x1000000 + step
                                                  : (__int128)INT64_MIN + 0x1000000 + step)
                                   : (__int128)now + step;
        now = next > INT64_MAX ? INT64_MAX : next < INT64_MIN ? INT64_MIN : (int64_t)next;
        int armed = (d[i] >> 5) & 1;
        int32_t trial = (int32_t)(d[i + 1] & 3);
        int64_t tick = d[i + 2] & 7;
        switch (op) {
        case 0: /* a new message sent */
            hrl_resend_timer_sent(&t, now);
            have = 1, last = now, given = ++msg, resent_since_touch = 0;
            break;
        case 1:
            hrl_resend_timer_touch(&t, now);
            last = now, resent_since_touch = 0;
            break;
        case 2:
            hrl_resend_timer_clear(&t);
            have = 0, given = 0;
            break;
        case 3: case 4: { /* the main's loop asks */
            int expect = have && armed && (__int128)now - (__int128)last >= (__int128)P;
            int got = hrl_resend_timer_due(&t, now, armed);
            if (got != expect) fail(got ? "resent when the model does not" : "did not resend when due", op_i);
            if (got) {
                if (!given) fail("resent a message it was not given", op_i);
                if (resent_since_touch && (__int128)now - (__int128)last_resend < (__int128)P)
                    fail("two resends less than a period apart", op_i);
                last = last_resend = now, count++, resent_since_touch = 1;
            }
            if (t.count != count) fail("count is not the resends returned", op_i);
            break;
        }
        case 5: /* an answer given: set its key */
            if (d[i + 3] & 1) hrl_resend_key_set(&out, trial, tick), out_trial = trial, out_tick = tick, have_out = 1;
            else hrl_resend_key_set(&ev, trial, tick), ev_trial = trial, ev_tick = tick, have_ev = 1;
            break;
        case 6:
            if (d[i + 3] & 1) hrl_resend_key_clear(&out), have_out = 0;
            else hrl_resend_key_clear(&ev), have_ev = 0;
            break;
        default: { /* a state (trial, tick) came */
            int repeat = (d[i + 3] >> 1) & 1, waiting = (d[i + 3] >> 2) & 1;
            int mo = have_out && out_trial == trial && out_tick == tick;
            int me = have_ev && ev_trial == trial && ev_tick == tick;
            if (hrl_resend_key_matches(&out, trial, tick) != mo || hrl_resend_key_matches(&ev, trial, tick) != me)
                fail("a key matched a state it was not set for (or missed its own)", op_i);
            int pick = hrl_resend_learner_pick(&out, &ev, trial, tick, repeat, waiting);
            int expect = mo ? HRL_RESEND_OUTPUT
                         : me ? HRL_RESEND_EVENT
                         : (repeat && waiting && have_ev) ? HRL_RESEND_EVENT_STUCK : HRL_RESEND_NONE;
            if (pick != expect) fail("the learner's pick differs from its rule", op_i);
            break;
        }
        }
    }
    return 0;
}
