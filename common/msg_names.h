/* Short names of the message types' constants, for the operator's views (hrl-ctl status, hrl-view):
 * one table each, so both say the same. "?" for a value the type does not define. */
#ifndef HRL_COMMON_MSG_NAMES_H
#define HRL_COMMON_MSG_NAMES_H

const char *hrl_name_phase(int phase);      /* trial_t PHASE_*: running, ended, idle, done */
const char *hrl_name_result(int result);    /* trial_t RESULT_*: none, success, fall, timeout, abort */
const char *hrl_name_event(int kind);       /* lower_event_t KIND_*: reached ... not-ready */
const char *hrl_name_safety(int safety);    /* servo_status_t SAFE_* */
const char *hrl_name_can_state(int state);  /* can_status_t STATE_* */
const char *hrl_name_watchdog(int wd);      /* can_status_t WD_* */
const char *hrl_name_can_fault(int cause);  /* can_status_t FAULT_*: none, silent ... link-down */
const char *hrl_name_reply_id(int r);       /* can_status_t REPLY_*: unknown, master, motor */

#endif
