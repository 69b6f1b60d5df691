/* hrl-ctl's logic, pure (the caller passes the time; no I/O): what the status view keeps of each
 * status channel, and the confirmation of an estop or clear (when to resend, when the latch is
 * confirmed, the one line that says so). tools/hrl_ctl.c is the thin main over LCM around it;
 * tests/fuzz/fuzz_ctl.c drives it with any messages and clock. */
#ifndef HRL_TOOLS_CTL_LOGIC_H
#define HRL_TOOLS_CTL_LOGIC_H

#include <stddef.h>
#include <stdint.h>

#include "hrl_can_status_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"

#define HRL_CTL_RESEND_US 30000 /* estop/clear resend period */
#define HRL_CTL_MIN_SENDS 3     /* even when a status confirms at once: it may predate our command */

typedef struct {
    int64_t rx_us; /* monotonic time of the last message, 0: never */
} hrl_ctl_seen_t;

typedef struct {
    hrl_trial_t trial_start, trial_end; /* their cells[] dropped: the copies own no memory */
    int have_start, have_end;
    int64_t start_rx_us;
    hrl_ctl_seen_t trial;
    hrl_subgoal_t subgoal;
    hrl_ctl_seen_t sg;
    hrl_lower_event_t event;
    hrl_ctl_seen_t ev;
    hrl_servo_status_t servo;
    hrl_ctl_seen_t sv;
    hrl_learner_status_t learner;
    hrl_ctl_seen_t ln;
    hrl_can_status_t can;
    hrl_ctl_seen_t cn;
    hrl_sim_status_t sim;
    hrl_ctl_seen_t sm;
    long heard;
    int32_t cur_trial; /* from the latest message that names one: the view may start mid-trial */
    char last_sent[1024];
} hrl_ctl_status_t;

/* A message heard at now_us (monotonic). */
void hrl_ctl_on_trial(hrl_ctl_status_t *s, const hrl_trial_t *m, int64_t now_us);
void hrl_ctl_on_subgoal(hrl_ctl_status_t *s, const hrl_subgoal_t *m, int64_t now_us);
void hrl_ctl_on_event(hrl_ctl_status_t *s, const hrl_lower_event_t *m, int64_t now_us);
void hrl_ctl_on_servo(hrl_ctl_status_t *s, const hrl_servo_status_t *m, int64_t now_us);
void hrl_ctl_on_learner(hrl_ctl_status_t *s, const hrl_learner_status_t *m, int64_t now_us);
void hrl_ctl_on_can(hrl_ctl_status_t *s, const hrl_can_status_t *m, int64_t now_us);
void hrl_ctl_on_sim(hrl_ctl_status_t *s, const hrl_sim_status_t *m, int64_t now_us);

typedef struct {
    int8_t cmd;           /* 0: nothing pending */
    int64_t t0, deadline, next_send;
    int sends;
    int servo_ok, can_ok; /* a report of the wanted latch state heard after t0 */
    int8_t servo_safety, servo_mode, can_state;
    int servo_heard, can_heard, sim_heard; /* after t0 */
} hrl_ctl_confirm_t;

/* An estop or clear (cmd) first sent at now_us, confirmed within timeout_s or not. */
void hrl_ctl_confirm_start(hrl_ctl_confirm_t *c, int8_t cmd, double timeout_s, int64_t now_us);
/* 1: send the command (again) now; counted, the next send is HRL_CTL_RESEND_US later. */
int hrl_ctl_confirm_due(hrl_ctl_confirm_t *c, int64_t now_us);
/* Takes in what the status channels said since the command was first sent. */
void hrl_ctl_confirm_update(hrl_ctl_confirm_t *c, const hrl_ctl_status_t *s);
/* 1 when everything that can confirm has. */
int hrl_ctl_confirm_done(const hrl_ctl_confirm_t *c);
/* What confirmed (ok) or what is missing (!ok), as one line (NUL-terminated, cut to cap). */
void hrl_ctl_confirm_say(const hrl_ctl_confirm_t *c, int ok, char *buf, size_t cap);

#endif
