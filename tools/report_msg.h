/* The project's message types as the report tools see them: which type an LCM payload is (by the
 * fingerprint in its first 8 bytes, so any channel name works), and one CSV row per message with a
 * header naming every field and its unit. Pure: bytes in, text in a caller's buffer out. */
#ifndef HRL_TOOLS_REPORT_MSG_H
#define HRL_TOOLS_REPORT_MSG_H

#include <stddef.h>
#include <stdint.h>

/* X(enum suffix, type name, usual channel) for every type in lcmtypes/. */
#define HRL_MSG_TYPES(X)                                   \
    X(ROBOT_STATE, robot_state_t, "ROBOT_STATE")           \
    X(JOINT_COMMAND, joint_command_t, "JOINT_COMMAND")     \
    X(ACTOR_OUTPUT, actor_output_t, "ACTOR_OUTPUT")        \
    X(SUBGOAL, subgoal_t, "SUBGOAL")                       \
    X(LOWER_EVENT, lower_event_t, "LOWER_EVENT")           \
    X(TRIAL, trial_t, "TRIAL")                             \
    X(OPERATOR, operator_t, "OPERATOR")                    \
    X(SERVO_STATUS, servo_status_t, "SERVO_STATUS")        \
    X(LEARNER_STATUS, learner_status_t, "LEARNER_STATUS")  \
    X(CAN_STATUS, can_status_t, "CAN_STATUS")              \
    X(SIM_STATUS, sim_status_t, "SIM_STATUS")              \
    X(VERSION, version_t, "VERSION")

typedef enum {
    HRL_MSG_UNKNOWN = -1,
#define HRL_MSG_ENUM_(e, t, c) HRL_MSG_##e,
    HRL_MSG_TYPES(HRL_MSG_ENUM_)
#undef HRL_MSG_ENUM_
    HRL_MSG_COUNT
} hrl_msg_type_t;

/* The type whose fingerprint starts `data`, or HRL_MSG_UNKNOWN (also for len < 8). */
hrl_msg_type_t hrl_msg_type_of(const void *data, int len);
/* "robot_state_t"; "unknown" for HRL_MSG_UNKNOWN. */
const char *hrl_msg_type_name(hrl_msg_type_t t);
/* The channel the stack publishes this type on ("ROBOT_STATE"). */
const char *hrl_msg_channel(hrl_msg_type_t t);
/* The type usually on `channel`, or HRL_MSG_UNKNOWN. */
hrl_msg_type_t hrl_msg_type_of_channel(const char *channel);

/* The fields utime, tick and trial that every type but operator_t and can_status_t starts with,
 * read at their fixed offsets (a unit test holds every type to that layout): 1 and the values
 * (any pointer may be NULL), or 0 when t has no such fields or the payload is too short. */
int hrl_msg_stamp(hrl_msg_type_t t, const void *data, int len, int64_t *utime, int64_t *tick,
                  int32_t *trial);

/* CSV header: field names with units in brackets, e.g. "utime[us],tick,trial,theta0[rad],...".
 * Arrays are flattened with the index appended (theta0, theta1, theta2). No trailing newline. */
const char *hrl_msg_csv_header(hrl_msg_type_t t);

/* Decodes one payload of type t and writes its CSV row (no newline, NUL-terminated) into buf.
 * Returns the row length, -1 when the payload does not decode as t, -2 when cap is too small.
 * trial_t's variable cells[] list is written as one field of ';'-separated cell indices. */
int hrl_msg_csv_row(hrl_msg_type_t t, const void *data, int len, char *buf, size_t cap);

#endif
