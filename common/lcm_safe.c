/* Checked subscriptions for every message type (see lcm_safe.h). */
#define _GNU_SOURCE
#include "common/lcm_safe.h"

#include <errno.h>
#include <string.h>

#include "common/proc.h"
#include "common/ratelimit.h"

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
    /* its one NUL is the last byte: a NUL inside would decode to a shorter origin than was sent */
    return memchr(d + OPERATOR_STRLEN_AT + 4, 0, (size_t)n) == d + OPERATOR_STRLEN_AT + 4 + n - 1;
}

static int no_check(const uint8_t *d, int len) { return (void)d, (void)len, 1; }

/* ---- the types ---------------------------------------------------------------------------------- */

typedef struct {
    const char *name;
    int (*check)(const uint8_t *, int);
    int (*decode)(const uint8_t *, int, void *);
    void (*cleanup)(void *);
} type_t;

#define THUNKS(T)                                                                                  \
    static int dec_##T(const uint8_t *d, int n, void *m) { return T##_decode(d, 0, n, m); }     \
    static void clean_##T(void *m) { T##_decode_cleanup(m); }                                     \
    _Static_assert(sizeof(T) <= HRL_LCM_SAFE_MSG_MAX, #T " fits HRL_LCM_SAFE_MSG_MAX");
THUNKS(hrl_actor_output_t)
THUNKS(hrl_can_status_t)
THUNKS(hrl_joint_command_t)
THUNKS(hrl_learner_status_t)
THUNKS(hrl_lower_event_t)
THUNKS(hrl_operator_t)
THUNKS(hrl_robot_state_t)
THUNKS(hrl_servo_status_t)
THUNKS(hrl_sim_status_t)
THUNKS(hrl_subgoal_t)
THUNKS(hrl_trial_t)
#undef THUNKS

enum { T_ACTOR, T_CAN, T_CMD, T_LEARNER, T_EVENT, T_OPERATOR, T_STATE, T_SERVO, T_SIM, T_SUBGOAL, T_TRIAL };
#define TYPE(T, check) {#T, check, dec_##T, clean_##T}
static const type_t types[HRL_LCM_SAFE_NTYPES] = {
    TYPE(hrl_actor_output_t, no_check),   TYPE(hrl_can_status_t, no_check),
    TYPE(hrl_joint_command_t, no_check),  TYPE(hrl_learner_status_t, no_check),
    TYPE(hrl_lower_event_t, no_check),    TYPE(hrl_operator_t, hrl_operator_lengths_ok),
    TYPE(hrl_robot_state_t, no_check),    TYPE(hrl_servo_status_t, no_check),
    TYPE(hrl_sim_status_t, no_check),     TYPE(hrl_subgoal_t, no_check),
    TYPE(hrl_trial_t, hrl_trial_lengths_ok),
};
#undef TYPE

const char *hrl_lcm_safe_type_name(int t)
{
    return t >= 0 && t < HRL_LCM_SAFE_NTYPES ? types[t].name : NULL;
}

int hrl_lcm_safe_decode(int t, const uint8_t *data, int len, void *msg)
{
    if (t < 0 || t >= HRL_LCM_SAFE_NTYPES || !data || len < 0) return -1;
    const type_t *ty = &types[t];
    if (!ty->check(data, len)) return -1;
    if (ty->decode(data, len, msg) < 0) {
        ty->cleanup(msg); /* whatever the decoder allocated before it failed */
        return -1;
    }
    return 0;
}

void hrl_lcm_safe_cleanup(int t, void *msg)
{
    if (t >= 0 && t < HRL_LCM_SAFE_NTYPES) types[t].cleanup(msg);
}

/* ---- the counts and the log --------------------------------------------------------------------- */

static int64_t rejected, rejected_type[HRL_LCM_SAFE_NTYPES];
static hrl_ratelimit_t limiter;
static int limiter_ready;
static int log_set;
static FILE *log_f;
static const char *log_prog;
static int64_t (*clock_fn)(void) = hrl_now_us;

int64_t hrl_lcm_safe_rejected(void) { return rejected; }

int64_t hrl_lcm_safe_rejected_of(const char *type)
{
    for (int t = 0; t < HRL_LCM_SAFE_NTYPES; t++)
        if (type && !strcmp(type, types[t].name)) return rejected_type[t];
    return -1;
}

void hrl_lcm_safe_log_to(FILE *f, const char *prog)
{
    log_set = 1;
    log_f = f;
    log_prog = prog;
}

void hrl_lcm_safe_clock(int64_t (*now_us)(void)) { clock_fn = now_us ? now_us : hrl_now_us; }

void hrl_lcm_safe_limit(int burst, int64_t interval_us)
{
    hrl_ratelimit_init(&limiter, burst, interval_us);
    limiter_ready = 1;
}

static FILE *out(void) { return log_set ? log_f : stderr; }
static const char *prog(void) { return log_prog ? log_prog : program_invocation_short_name; }

static void say_suppressed(int64_t k)
{
    FILE *f = out();
    if (f && k > 0)
        fprintf(f, "%s: LCM: %lld more undecodable messages not shown (%lld refused in all)\n", prog(),
                (long long)k, (long long)rejected);
}

void hrl_lcm_safe_flush(void)
{
    if (limiter_ready) say_suppressed(hrl_ratelimit_take(&limiter));
}

static void refuse(int t, const char *channel, int size)
{
    rejected++;
    rejected_type[t]++;
    if (!limiter_ready) hrl_lcm_safe_limit(HRL_LCM_SAFE_BURST, (int64_t)HRL_LCM_SAFE_INTERVAL_S * 1000000);
    int64_t k;
    if (!hrl_ratelimit_allow(&limiter, clock_fn(), &k)) return;
    say_suppressed(k);
    FILE *f = out();
    if (f)
        fprintf(f, "%s: LCM: refused a message on %.64s that is not a valid %s (%d bytes; %lld refused "
                "in all; at most %d such lines per %lld s)\n", prog(), channel ? channel : "?",
                types[t].name, size, (long long)rejected, limiter.burst,
                (long long)(limiter.interval_us / 1000000));
}

/* ---- the subscriptions -------------------------------------------------------------------------- */

typedef void (*any_fn)(void);
typedef struct {
    int type;
    any_fn handler;
    void *user;
} slot_t;
static slot_t slots[HRL_LCM_SAFE_SLOTS];
static int n_slots;

static void deliver(int t, const slot_t *s, const lcm_recv_buf_t *rb, const char *ch, void *m);

static void on_raw(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    const slot_t *s = u;
    hrl_lcm_any_t m;
    memset(&m, 0, sizeof m);
    int len = rb->data_size > (uint32_t)INT32_MAX ? -1 : (int)rb->data_size;
    if (hrl_lcm_safe_decode(s->type, rb->data, len, &m) < 0) {
        refuse(s->type, ch, len);
        return;
    }
    deliver(s->type, s, rb, ch, &m);
    hrl_lcm_safe_cleanup(s->type, &m);
}

/* each handler called through its own type */
static void deliver(int t, const slot_t *s, const lcm_recv_buf_t *rb, const char *ch, void *m)
{
#define CALL(T) ((T##_handler_t)s->handler)(rb, ch, m, s->user)
    switch (t) {
    case T_ACTOR: CALL(hrl_actor_output_t); break;
    case T_CAN: CALL(hrl_can_status_t); break;
    case T_CMD: CALL(hrl_joint_command_t); break;
    case T_LEARNER: CALL(hrl_learner_status_t); break;
    case T_EVENT: CALL(hrl_lower_event_t); break;
    case T_OPERATOR: CALL(hrl_operator_t); break;
    case T_STATE: CALL(hrl_robot_state_t); break;
    case T_SERVO: CALL(hrl_servo_status_t); break;
    case T_SIM: CALL(hrl_sim_status_t); break;
    case T_SUBGOAL: CALL(hrl_subgoal_t); break;
    case T_TRIAL: CALL(hrl_trial_t); break;
    }
#undef CALL
}

static lcm_subscription_t *subscribe(lcm_t *lcm, const char *channel, int t, any_fn h, void *user)
{
    if (!lcm || !channel || !h || n_slots >= HRL_LCM_SAFE_SLOTS) return NULL;
    slot_t *s = &slots[n_slots];
    s->type = t;
    s->handler = h;
    s->user = user;
    lcm_subscription_t *sub = lcm_subscribe(lcm, channel, on_raw, s);
    if (sub) n_slots++;
    return sub;
}

#define SUBSCRIBE(name, T, t)                                                                      \
    lcm_subscription_t *hrl_subscribe_##name(lcm_t *lcm, const char *channel, T##_handler_t h,    \
                                             void *user)                                          \
    {                                                                                              \
        return subscribe(lcm, channel, t, (any_fn)h, user);                                        \
    }
SUBSCRIBE(actor_output, hrl_actor_output_t, T_ACTOR)
SUBSCRIBE(can_status, hrl_can_status_t, T_CAN)
SUBSCRIBE(joint_command, hrl_joint_command_t, T_CMD)
SUBSCRIBE(learner_status, hrl_learner_status_t, T_LEARNER)
SUBSCRIBE(lower_event, hrl_lower_event_t, T_EVENT)
SUBSCRIBE(operator, hrl_operator_t, T_OPERATOR)
SUBSCRIBE(robot_state, hrl_robot_state_t, T_STATE)
SUBSCRIBE(servo_status, hrl_servo_status_t, T_SERVO)
SUBSCRIBE(sim_status, hrl_sim_status_t, T_SIM)
SUBSCRIBE(subgoal, hrl_subgoal_t, T_SUBGOAL)
SUBSCRIBE(trial, hrl_trial_t, T_TRIAL)
#undef SUBSCRIBE
