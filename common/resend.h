/* The resend decisions of the process mains, pure (the caller passes the time; no I/O), so that
 * tests and tests/fuzz/fuzz_resend.c drive them with their own clock and messages.
 *
 * Two kinds of resend exist in the stack:
 *  - by timer (hrl-sim's last ROBOT_STATE after HRL_RESEND_US without a command, hrl-planner's last
 *    answer after 2 s without a LOWER_EVENT during a trial): hrl_resend_timer_t. Its bound: once
 *    something was sent, at most one resend per period (each restarts the clock), none while not
 *    armed, none before the first send or after a clear, none when the clock goes back.
 *  - by echo (hrl-servo's last JOINT_COMMAND when the plant sends again the state it answered,
 *    hrl-learner's last ACTOR_OUTPUT or LOWER_EVENT when the same state comes again): the answer is
 *    resent only for the (trial, tick) it was given for; hrl_resend_key_t. */
#ifndef HRL_COMMON_RESEND_H
#define HRL_COMMON_RESEND_H

#include <stdint.h>

typedef struct {
    int64_t period_us; /* >= 1 */
    int64_t last_us;   /* the last send or resend */
    int have;          /* something was sent since init or the last clear */
    int64_t count;     /* resends so far */
} hrl_resend_timer_t;

/* period_us < 1 is taken as 1. Nothing sent yet. */
void hrl_resend_timer_init(hrl_resend_timer_t *t, int64_t period_us);
/* A message was sent (or heard, for a timer of silence) at now_us: the clock restarts. */
void hrl_resend_timer_sent(hrl_resend_timer_t *t, int64_t now_us);
/* Restart the clock without saying anything was sent (e.g. the other side was heard). */
void hrl_resend_timer_touch(hrl_resend_timer_t *t, int64_t now_us);
/* Forget what was sent: no resend until the next hrl_resend_timer_sent. */
void hrl_resend_timer_clear(hrl_resend_timer_t *t);
/* 1: resend the last message now (armed: the caller's condition, e.g. a trial runs); the clock
 * restarts and the resend is counted. 0: not yet, or nothing to resend. */
int hrl_resend_timer_due(hrl_resend_timer_t *t, int64_t now_us, int armed);

/* The (trial, tick) an answer was given for. */
typedef struct {
    int have;
    int32_t trial;
    int64_t tick;
} hrl_resend_key_t;

void hrl_resend_key_set(hrl_resend_key_t *k, int32_t trial, int64_t tick);
void hrl_resend_key_clear(hrl_resend_key_t *k);
/* 1 when an answer was given and for exactly this (trial, tick). */
int hrl_resend_key_matches(const hrl_resend_key_t *k, int32_t trial, int64_t tick);

/* hrl-learner's choice for a state that came (trial, tick): HRL_RESEND_OUTPUT when its last output
 * answered exactly that state, else HRL_RESEND_EVENT when its last event did; else, when the state
 * is the one received just before (repeat) and the learner waits for a sub-goal with an event
 * given (waiting_event), HRL_RESEND_EVENT_STUCK: the planner may not have had the event;
 * else HRL_RESEND_NONE (handle the state as new). */
enum { HRL_RESEND_NONE = 0, HRL_RESEND_OUTPUT = 1, HRL_RESEND_EVENT = 2, HRL_RESEND_EVENT_STUCK = 3 };
int hrl_resend_learner_pick(const hrl_resend_key_t *output, const hrl_resend_key_t *event,
                            int32_t trial, int64_t tick, int repeat, int waiting_event);

#endif
