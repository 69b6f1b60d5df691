/* libFuzzer target: hrl-ctl's logic (tools/ctl_logic.h), the status view's handlers and the
 * confirmation of an estop or clear, over a sequence read from the input. The first byte picks the
 * command (estop or clear) and the timeout (0.05..60 s, as --timeout allows); then each record of
 * 4 bytes is an opcode (low 3 bits), a clock step (0..65535 ms: hrl-ctl's clock is CLOCK_MONOTONIC)
 * and a value: a SERVO_STATUS (safety, mode), a CAN_STATUS (state), a SIM_STATUS, a TRIAL (any
 * phase and trial, with cells), a SUBGOAL or LOWER_EVENT, a poll of the resend ("due"), or the
 * check that hrl-ctl makes after each receive (update, done, say).
 *
 * Oracles (abort on failure), beyond no crash, leak or sanitizer report:
 *  - never confirms a latch that no status reported: when done, the command was sent at least
 *    HRL_CTL_MIN_SENDS times, and a SERVO_STATUS heard after the first send reported the wanted
 *    state (ESTOP for an estop; for a clear, not ESTOP, or the lockstep servo that cannot say),
 *    and the plant too: a CAN_STATUS after the first send with the wanted state when any CAN_STATUS
 *    came after it, else a SIM_STATUS after it;
 *  - resends bounded per interval: two sends at least HRL_CTL_RESEND_US apart, and at most
 *    1 + (latest clock - first send) / HRL_CTL_RESEND_US in all;
 *  - the output line is one line, NUL-terminated within any buffer size (1..1024), and prints no
 *    nan or inf; "confirmed" only when done says so;
 *  - bounded memory: the kept TRIAL copies own no cells, whatever the message held. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tools/ctl_logic.h"

static void fail(const char *what, size_t at, const char *line)
{
    fprintf(stderr, "fuzz_ctl: %s (record %zu)%s%s\n", what, at, line ? ": " : "", line ? line : "");
    abort();
}

static hrl_ctl_status_t st;

int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n)
{
    if (n < 1) return 0;
    int8_t cmd = (d[0] & 1) ? HRL_OPERATOR_T_CMD_ESTOP : HRL_OPERATOR_T_CMD_CLEAR;
    int want = cmd == HRL_OPERATOR_T_CMD_ESTOP;
    double timeout = 0.05 + (d[0] >> 1) * (60.0 - 0.05) / 127.0;
    memset(&st, 0, sizeof st);
    int64_t now = 1000000000; /* monotonic us, as hrl_now_us */
    /* messages heard before the command: they must not confirm it */
    hrl_ctl_confirm_t c;
    int started = 0;
    int64_t t0 = 0, last_send = 0, max_now = now;
    int sends = 0;
    int servo_ok = 0, servo_lockstep_clear = 0, can_heard = 0, can_ok = 0, sim_heard = 0;
    int32_t cells[64];
    for (int i = 0; i < 64; i++) cells[i] = i;
    for (size_t i = 1, r = 0; i + 4 <= n; i += 4, r++) {
        int op = d[i] & 7;
        uint16_t step = (uint16_t)((uint16_t)d[i + 1] << 8 | d[i + 2]);
        now += (int64_t)step * 1000;
        if (now > max_now) max_now = now;
        uint8_t v = d[i + 3];
        int after = started && now > t0;
        switch (op) {
        case 0: { /* SERVO_STATUS */
            hrl_servo_status_t m;
            memset(&m, 0, sizeof m);
            m.safety = (int8_t)(v & 7);
            m.mode = (int8_t)((v >> 3) & 1);
            m.trial = (int32_t)(v >> 4) - 2;
            hrl_ctl_on_servo(&st, &m, now);
            if (after && (m.safety == HRL_SERVO_STATUS_T_SAFE_ESTOP) == want) servo_ok = 1;
            if (after && !want && m.mode == HRL_SERVO_STATUS_T_MODE_LOCKSTEP) servo_lockstep_clear = 1;
            break;
        }
        case 1: { /* CAN_STATUS */
            hrl_can_status_t m;
            memset(&m, 0, sizeof m);
            m.state = (int8_t)(v & 7);
            hrl_ctl_on_can(&st, &m, now);
            if (after) can_heard = 1;
            if (after && (m.state == HRL_CAN_STATUS_T_STATE_ESTOP) == want) can_ok = 1;
            break;
        }
        case 2: { /* SIM_STATUS */
            hrl_sim_status_t m;
            memset(&m, 0, sizeof m);
            m.trial = (int32_t)v - 100;
            hrl_ctl_on_sim(&st, &m, now);
            if (after) sim_heard = 1;
            break;
        }
        case 3: { /* TRIAL, with cells that the copy must not keep */
            hrl_trial_t m;
            memset(&m, 0, sizeof m);
            m.phase = (int8_t)(v & 3);
            m.trial = (int32_t)(v >> 2) - 8;
            m.n_cells = v & 63;
            m.cells = cells;
            hrl_ctl_on_trial(&st, &m, now);
            if (st.trial_start.cells || st.trial_start.n_cells || st.trial_end.cells || st.trial_end.n_cells)
                fail("a kept TRIAL owns cells", r, NULL);
            break;
        }
        case 4: { /* SUBGOAL or LOWER_EVENT */
            if (v & 1) {
                hrl_subgoal_t m;
                memset(&m, 0, sizeof m);
                m.trial = (int32_t)(v >> 1) - 10;
                hrl_ctl_on_subgoal(&st, &m, now);
            } else {
                hrl_lower_event_t m;
                memset(&m, 0, sizeof m);
                m.trial = (int32_t)(v >> 1) - 10;
                hrl_ctl_on_event(&st, &m, now);
            }
            break;
        }
        case 5: /* the command is (first) sent here */
            if (!started) {
                hrl_ctl_confirm_start(&c, cmd, timeout, now);
                started = 1, t0 = now, max_now = now;
            }
            __attribute__((fallthrough));
        case 6: /* the loop polls the resend */
            if (started && hrl_ctl_confirm_due(&c, now)) {
                if (sends && now - last_send < HRL_CTL_RESEND_US) fail("two sends less than a period apart", r, NULL);
                sends++, last_send = now;
                if (sends > 1 + (max_now - t0) / HRL_CTL_RESEND_US) fail("more sends than periods", r, NULL);
            }
            if (started && c.sends != sends) fail("the send count is not the sends made", r, NULL);
            break;
        default: { /* after a receive: update, done, say */
            if (!started) break;
            hrl_ctl_confirm_update(&c, &st);
            int done = hrl_ctl_confirm_done(&c);
            if (done) {
                if (sends < HRL_CTL_MIN_SENDS) fail("confirmed before the minimum sends", r, NULL);
                if (!servo_ok && !servo_lockstep_clear) fail("confirmed with no servo report of it", r, NULL);
                if (can_heard ? !can_ok : !sim_heard) fail("confirmed with no plant report of it", r, NULL);
            }
            char line[1024 + 8];
            size_t cap = 1 + (size_t)(v * 4 + (d[i + 2] & 3)); /* 1..1024 */
            memset(line, 'X', sizeof line);
            hrl_ctl_confirm_say(&c, done, line, cap);
            if (!memchr(line, 0, cap)) fail("the line is not NUL-terminated within its buffer", r, NULL);
            for (size_t k = cap; k < sizeof line; k++)
                if (line[k] != 'X') fail("the line was written beyond its buffer", r, NULL);
            if (strchr(line, '\n')) fail("the line is more than one line", r, line);
            if (strstr(line, "nan") || strstr(line, "inf")) fail("the line prints a non-finite number", r, line);
            if (!done && strstr(line, "confirmed (")) fail("says confirmed when not done", r, line);
            if (done && strstr(line, "NOT confirmed")) fail("says not confirmed when done", r, line);
            break;
        }
        }
    }
    return 0;
}
