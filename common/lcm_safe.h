/* Subscriptions to the two message types with variable-length fields (trial_t's cells, operator_t's
 * origin) that check a message's claimed lengths against its size before decoding. LCM 1.3.1's
 * generated decoders allocate whatever length a message claims before checking it, and the generated
 * handler never frees it when decoding then fails: anyone on the network could grow a process by
 * gigabytes (found by tests/fuzz, docs/reliability.md). Rejected messages are counted, not printed. */
#ifndef HRL_COMMON_LCM_SAFE_H
#define HRL_COMMON_LCM_SAFE_H

#include <lcm/lcm.h>
#include <stdint.h>

#include "hrl_operator_t.h"
#include "hrl_trial_t.h"

typedef void (*hrl_trial_handler_t)(const lcm_recv_buf_t *rb, const char *ch, const hrl_trial_t *m,
                                    void *user);
typedef void (*hrl_operator_handler_t)(const lcm_recv_buf_t *rb, const char *ch,
                                       const hrl_operator_t *m, void *user);

/* NULL when out of subscriptions (8 of each per process). Unsubscribe with lcm_unsubscribe. */
lcm_subscription_t *hrl_subscribe_trial(lcm_t *lcm, const char *channel, hrl_trial_handler_t h,
                                        void *user);
lcm_subscription_t *hrl_subscribe_operator(lcm_t *lcm, const char *channel,
                                           hrl_operator_handler_t h, void *user);
/* Messages these subscriptions refused (bad lengths, failed decodes), process-wide. */
int64_t hrl_lcm_safe_rejected(void);

/* The length checks alone (for tests): 1 when the message's claimed sizes fit in it. */
int hrl_trial_lengths_ok(const uint8_t *data, int len);
int hrl_operator_lengths_ok(const uint8_t *data, int len);

#endif
