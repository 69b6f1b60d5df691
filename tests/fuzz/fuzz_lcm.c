/* libFuzzer target: the checked LCM subscriptions (common/lcm_safe.h) and the report tools' message
 * parser (tools/report_msg.h), on one datagram. The first byte picks the type (its low bits) and
 * whether the type's own fingerprint is put in front of the rest (bit 7), so mutations reach the
 * fields; the rest is the datagram.
 *
 * Oracles (abort on failure), beyond no crash, leak or sanitizer report:
 *  - a datagram either decodes exactly or is refused: when hrl_lcm_safe_decode takes it, encoding
 *    the decoded message gives the datagram's bytes back (its first encoded_size bytes);
 *  - what a decode allocates stays below the datagram's size plus 64 bytes (no claimed length
 *    is believed before it is checked);
 *  - over LCM itself (memq://, the in-process provider), a subscription of every type hands the
 *    datagram to its handler exactly when hrl_lcm_safe_decode takes it, and otherwise counts it
 *    as refused; no line is printed per message (the rate limiter allows 5 per run here);
 *  - hrl_msg_csv_row (hrl-report) accepts exactly what lcm_safe accepts, writes a NUL-terminated
 *    row within its buffer, and its type detection agrees with the fingerprint. */
#include <lcm/lcm.h>
#include <sanitizer/allocator_interface.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/lcm_safe.h"
#include "tools/report_msg.h"

static volatile int counting;
static volatile uint64_t allocated;
static void on_malloc(const volatile void *p, size_t n)
{
    (void)p;
    if (counting) allocated += n;
}
static void on_free(const volatile void *p) { (void)p; }

static void fail(const char *what, int type, size_t n)
{
    fprintf(stderr, "fuzz_lcm: %s (type %s, %zu bytes)\n", what, hrl_lcm_safe_type_name(type), n);
    abort();
}

typedef hrl_lcm_any_t any_t;

/* encode by type index (the order of lcm_safe's table: hrl_lcm_safe_type_name) */
static int encode(int t, uint8_t *b, int cap, const any_t *m)
{
    switch (t) {
    case 0: return hrl_actor_output_t_encode(b, 0, cap, &m->ao);
    case 1: return hrl_can_status_t_encode(b, 0, cap, &m->cs);
    case 2: return hrl_joint_command_t_encode(b, 0, cap, &m->jc);
    case 3: return hrl_learner_status_t_encode(b, 0, cap, &m->ls);
    case 4: return hrl_lower_event_t_encode(b, 0, cap, &m->ev);
    case 5: return hrl_operator_t_encode(b, 0, cap, &m->op);
    case 6: return hrl_robot_state_t_encode(b, 0, cap, &m->st);
    case 7: return hrl_servo_status_t_encode(b, 0, cap, &m->sv);
    case 8: return hrl_sim_status_t_encode(b, 0, cap, &m->sm);
    case 9: return hrl_subgoal_t_encode(b, 0, cap, &m->sg);
    default: return hrl_trial_t_encode(b, 0, cap, &m->tr);
    }
}

static const char *const report_name[HRL_LCM_SAFE_NTYPES] = {
    "actor_output_t", "can_status_t", "joint_command_t", "learner_status_t", "lower_event_t",
    "operator_t", "robot_state_t", "servo_status_t", "sim_status_t", "subgoal_t", "trial_t"};

static int handed[HRL_LCM_SAFE_NTYPES];
#define H(T, i)                                                                                    \
    static void on_##i(const lcm_recv_buf_t *rb, const char *ch, const T *m, void *u)             \
    {                                                                                              \
        (void)rb, (void)ch, (void)m, (void)u;                                                      \
        handed[i]++;                                                                               \
    }
H(hrl_actor_output_t, 0)
H(hrl_can_status_t, 1)
H(hrl_joint_command_t, 2)
H(hrl_learner_status_t, 3)
H(hrl_lower_event_t, 4)
H(hrl_operator_t, 5)
H(hrl_robot_state_t, 6)
H(hrl_servo_status_t, 7)
H(hrl_sim_status_t, 8)
H(hrl_subgoal_t, 9)
H(hrl_trial_t, 10)
#undef H

static lcm_t *lcm;
static const char *const chans[HRL_LCM_SAFE_NTYPES] = {"T0", "T1", "T2", "T3", "T4", "T5",
                                                        "T6", "T7", "T8", "T9", "T10"};

static void setup(void)
{
    __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
    hrl_lcm_safe_log_to(NULL, "fuzz_lcm"); /* the lines are tested in test_lcm_safe */
    lcm = lcm_create("memq://");
    if (!lcm) abort();
    if (!hrl_subscribe_actor_output(lcm, chans[0], on_0, NULL) ||
        !hrl_subscribe_can_status(lcm, chans[1], on_1, NULL) ||
        !hrl_subscribe_joint_command(lcm, chans[2], on_2, NULL) ||
        !hrl_subscribe_learner_status(lcm, chans[3], on_3, NULL) ||
        !hrl_subscribe_lower_event(lcm, chans[4], on_4, NULL) ||
        !hrl_subscribe_operator(lcm, chans[5], on_5, NULL) ||
        !hrl_subscribe_robot_state(lcm, chans[6], on_6, NULL) ||
        !hrl_subscribe_servo_status(lcm, chans[7], on_7, NULL) ||
        !hrl_subscribe_sim_status(lcm, chans[8], on_8, NULL) ||
        !hrl_subscribe_subgoal(lcm, chans[9], on_9, NULL) ||
        !hrl_subscribe_trial(lcm, chans[10], on_10, NULL))
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!lcm) setup();
    if (size < 1 || size > 65536) return 0;
    int t = data[0] % HRL_LCM_SAFE_NTYPES;
    /* the datagram: the rest, behind the type's fingerprint when bit 7 is set */
    size_t n = size - 1;
    uint8_t *d = malloc(n + 8 + 1);
    if (!d) abort();
    size_t len = 0;
    if (data[0] & 0x80) {
        any_t z;
        memset(&z, 0, sizeof z);
        z.op.origin = NULL;
        uint8_t fp[600];
        if (t == 5) { /* operator_t: encoding needs a string */
            hrl_operator_t o = {0};
            o.origin = (char *)"";
            if (hrl_operator_t_encode(fp, 0, sizeof fp, &o) < 8) abort();
        } else if (encode(t, fp, sizeof fp, &z) < 8) {
            abort();
        }
        memcpy(d, fp, 8);
        len = 8;
    }
    memcpy(d + len, data + 1, n);
    len += n;

    /* decode: exactly or refused, and bounded allocation */
    any_t m;
    memset(&m, 0, sizeof m);
    allocated = 0;
    counting = 1;
    int ok = hrl_lcm_safe_decode(t, d, (int)len, &m) == 0;
    counting = 0;
    if (allocated > len + 64) fail("decode allocated beyond the datagram's size", t, len);
    if (ok) {
        uint8_t *e = malloc(len + 64);
        if (!e) abort();
        int k = encode(t, e, (int)len + 64, &m);
        if (k < 8 || (size_t)k > len) fail("decoded, but does not encode again within its bytes", t, len);
        if (memcmp(e, d, (size_t)k) != 0) fail("decoded, but encodes to other bytes", t, len);
        free(e);
        hrl_lcm_safe_cleanup(t, &m);
    }

    /* the subscription: handed on exactly when the decode takes it */
    int before = handed[t];
    int64_t rej = hrl_lcm_safe_rejected();
    if (lcm_publish(lcm, chans[t], d, (unsigned)len) != 0) abort();
    while (lcm_handle_timeout(lcm, 0) > 0) {}
    if (handed[t] - before != ok) fail(ok ? "decoded but not handed on" : "refused but handed on", t, len);
    if (hrl_lcm_safe_rejected() - rej != !ok) fail("refusal not counted", t, len);

    /* the report's parser */
    hrl_msg_type_t rt = hrl_msg_type_of(d, (int)len);
    if (len >= 8 && (data[0] & 0x80) && (rt < 0 || strcmp(hrl_msg_type_name(rt), report_name[t])))
        fail("hrl_msg_type_of does not see the type's fingerprint", t, len);
    if (rt >= 0 && !strcmp(hrl_msg_type_name(rt), report_name[t])) {
        static char row[1 << 17];
        row[sizeof row - 1] = 'x';
        int r = hrl_msg_csv_row(rt, d, (int)len, row, sizeof row - 1);
        if (r == -1 && ok) fail("hrl-report refuses what lcm_safe takes", t, len);
        if (r >= 0 && !ok) fail("hrl-report takes what lcm_safe refuses", t, len);
        if (r >= 0 && ((size_t)r != strlen(row) || (size_t)r >= sizeof row - 1)) fail("report row length", t, len);
        if (row[sizeof row - 1] != 'x') fail("report row overran its buffer", t, len);
        static char tiny[8];
        hrl_msg_csv_row(rt, d, (int)len, tiny, sizeof tiny);
    }
    free(d);
    return 0;
}
