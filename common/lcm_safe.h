/* Checked LCM subscriptions for every message type of the stack (lcmtypes/): every process main
 * subscribes through these instead of the generated hrl_*_t_subscribe.
 *
 * Why. LCM 1.3.1's generated handler prints "error -1 decoding hrl_X_t!!!" to stderr for every
 * message that does not decode: a flood of garbage on a channel (anyone on the group can send it)
 * writes a line per datagram, thousands a second, into the process logs, on the disk that holds
 * the run's checkpoints. Its decoders also allocate whatever length a variable-length field
 * (trial_t's cells, operator_t's origin) claims before checking it, and the handler never frees
 * it when decoding then fails: anyone on the network could grow a process by gigabytes (found by
 * tests/fuzz, docs/reliability.md).
 *
 * What these do. Decode with the generated decoder into a zeroed message (trial_t and operator_t
 * after checking their claimed lengths against the payload, and that origin's one NUL ends it),
 * always clean it up, hand a message that decoded to the handler, and count one that did not
 * (process-wide and per type) and log it through a rate limiter (common/ratelimit.h): at most
 * HRL_LCM_SAFE_BURST lines per HRL_LCM_SAFE_INTERVAL_S, then one line saying how many were not
 * shown, so a flood gives a bounded number of lines whatever its rate.
 *
 * Each returns NULL when LCM refuses the subscription or out of slots (64 per process).
 * Unsubscribe with lcm_unsubscribe, set a queue with lcm_subscription_set_queue_capacity. */
#ifndef HRL_COMMON_LCM_SAFE_H
#define HRL_COMMON_LCM_SAFE_H

#include <lcm/lcm.h>
#include <stdint.h>
#include <stdio.h>

#include "hrl_actor_output_t.h"
#include "hrl_can_status_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"

#define HRL_LCM_SAFE_BURST 5        /* lines about bad messages per interval ... */
#define HRL_LCM_SAFE_INTERVAL_S 60  /* ... of this many seconds */
#define HRL_LCM_SAFE_SLOTS 64

/* the generated handler types, under the names these wrappers used before */
typedef hrl_trial_t_handler_t hrl_trial_handler_t;
typedef hrl_operator_t_handler_t hrl_operator_handler_t;

lcm_subscription_t *hrl_subscribe_actor_output(lcm_t *lcm, const char *channel,
                                               hrl_actor_output_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_can_status(lcm_t *lcm, const char *channel,
                                             hrl_can_status_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_joint_command(lcm_t *lcm, const char *channel,
                                                hrl_joint_command_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_learner_status(lcm_t *lcm, const char *channel,
                                                 hrl_learner_status_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_lower_event(lcm_t *lcm, const char *channel,
                                              hrl_lower_event_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_operator(lcm_t *lcm, const char *channel,
                                           hrl_operator_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_robot_state(lcm_t *lcm, const char *channel,
                                              hrl_robot_state_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_servo_status(lcm_t *lcm, const char *channel,
                                               hrl_servo_status_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_sim_status(lcm_t *lcm, const char *channel,
                                             hrl_sim_status_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_subgoal(lcm_t *lcm, const char *channel,
                                          hrl_subgoal_t_handler_t h, void *user);
lcm_subscription_t *hrl_subscribe_trial(lcm_t *lcm, const char *channel, hrl_trial_t_handler_t h,
                                        void *user);

/* Messages these subscriptions refused (bad lengths, failed decodes), process-wide, and of one
 * type by its name ("hrl_robot_state_t"; -1 for a name that is not one of the types). */
int64_t hrl_lcm_safe_rejected(void);
int64_t hrl_lcm_safe_rejected_of(const char *type);

/* For tests and tools: where the lines go (default stderr; NULL: nowhere), the program name that
 * starts them (default: program_invocation_short_name), the clock (default hrl_now_us), and the
 * limit (default HRL_LCM_SAFE_BURST per HRL_LCM_SAFE_INTERVAL_S; resets the limiter). */
void hrl_lcm_safe_log_to(FILE *f, const char *prog);
void hrl_lcm_safe_clock(int64_t (*now_us)(void));
void hrl_lcm_safe_limit(int burst, int64_t interval_us);
/* Prints the summary line of bad messages not shown yet, if any (e.g. at exit). */
void hrl_lcm_safe_flush(void);

/* The one check behind every subscription (for fuzzing and tests): decodes data as the type
 * (by index 0..HRL_LCM_SAFE_NTYPES-1, in the order of hrl_lcm_safe_type_name) into msg, a zeroed
 * buffer of at least HRL_LCM_SAFE_MSG_MAX bytes. 0 when it decoded (the caller then runs
 * hrl_lcm_safe_cleanup), -1 when refused (nothing to clean up). */
#define HRL_LCM_SAFE_NTYPES 11
#define HRL_LCM_SAFE_MSG_MAX 512
/* A buffer any of the types decodes into (the msg of hrl_lcm_safe_decode). */
typedef union {
    hrl_actor_output_t ao;
    hrl_can_status_t cs;
    hrl_joint_command_t jc;
    hrl_learner_status_t ls;
    hrl_lower_event_t ev;
    hrl_operator_t op;
    hrl_robot_state_t st;
    hrl_servo_status_t sv;
    hrl_sim_status_t sm;
    hrl_subgoal_t sg;
    hrl_trial_t tr;
    unsigned char max[HRL_LCM_SAFE_MSG_MAX];
} hrl_lcm_any_t;
const char *hrl_lcm_safe_type_name(int type);
int hrl_lcm_safe_decode(int type, const uint8_t *data, int len, void *msg);
void hrl_lcm_safe_cleanup(int type, void *msg);

/* The length checks alone (for tests): 1 when the message's claimed sizes fit in it. */
int hrl_trial_lengths_ok(const uint8_t *data, int len);
int hrl_operator_lengths_ok(const uint8_t *data, int len);

#endif
