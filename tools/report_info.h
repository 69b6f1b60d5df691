/* hrl-report --info and --extract: what a log holds (channels, counts, rates, trials and their
 * outcomes) and what it lost (every gap in a trial's ROBOT_STATE ticks, every TRIAL message that
 * is missing), and which events belong to one trial. Pure: fed events one at a time, in log
 * order; the text is written to a caller's FILE. */
#ifndef HRL_TOOLS_REPORT_INFO_H
#define HRL_TOOLS_REPORT_INFO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "tools/report_msg.h"

typedef enum {
    HRL_LOSS_STATES,      /* ROBOT_STATE ticks first..last of a trial missing */
    HRL_LOSS_TRIAL_START, /* a trial's TRIAL PHASE_START missing (its messages are there) */
    HRL_LOSS_TRIAL_END,   /* a trial's TRIAL PHASE_END missing (a later trial follows it) */
    HRL_LOSS_TRIAL_ALL    /* a trial number with no message at all between two others */
} hrl_loss_kind_t;

typedef struct {
    hrl_loss_kind_t kind;
    int32_t trial;
    int64_t first, last; /* STATES: the first and last missing tick; TRIAL_ALL: trials */
    int64_t stride;      /* STATES: the log's tick stride (1, or 10 for hrl-train's logs) */
    long event;          /* index of the event where it shows (the first after the loss) */
    int64_t ts_us;       /* that event's log timestamp */
} hrl_loss_t;

typedef struct {
    char *name;
    hrl_msg_type_t type; /* of its first message */
    long msgs;
    int64_t bytes;
    int64_t first_us, last_us;
} hrl_info_channel_t;

typedef struct {
    int32_t trial;
    int start_seen, end_seen;
    int8_t result;      /* trial_t RESULT_*, from the END */
    double duration;    /* s, from the END */
    int32_t n_subgoals; /* from the END */
    int64_t first_us, last_us; /* log timestamps of its first and last message */
    long states;
    int64_t last_tick;  /* newest ROBOT_STATE tick (-1: none) */
    int32_t gaps;
    int64_t missing;
} hrl_info_trial_t;

/* The stride of a log's ROBOT_STATE ticks within a trial: the greatest common divisor of the steps
 * between consecutive states (1 for the stack's log, 10 for hrl-train's --log-every 10). A first
 * pass over the log, so that a state missing at that stride is told from the states not logged. */
typedef struct {
    int32_t trial;
    int64_t last_tick, stride; /* stride 0: no two states yet */
} hrl_stride_t;
void hrl_stride_init(hrl_stride_t *s);
void hrl_stride_add(hrl_stride_t *s, const void *data, int len);
int64_t hrl_stride_get(const hrl_stride_t *s); /* 1 when there were not two states */

typedef struct {
    int64_t stride; /* of the ROBOT_STATE ticks (hrl_stride_get), 1 after init */
    long events;
    int64_t bytes; /* payload and channel bytes */
    int64_t first_us, last_us;
    hrl_info_channel_t *ch;
    size_t nch, capch;
    hrl_info_trial_t *tr;
    size_t ntr, captr;
    hrl_loss_t *loss;
    size_t nloss, caploss;
    int oom;
} hrl_info_t;

void hrl_info_init(hrl_info_t *in);
void hrl_info_free(hrl_info_t *in);
/* Set in->stride before the first event when the log keeps one state in N. */
/* One event of the log, in order (LCM_SELF_TEST included: it is a channel like the others). */
void hrl_info_add(hrl_info_t *in, const char *channel, const void *data, int len, int64_t ts_us);
/* After the last event. */
void hrl_info_finish(hrl_info_t *in);
/* The report, as `hrl-report --info` prints it; `source` names the file. */
void hrl_info_print(const hrl_info_t *in, const char *source, int64_t file_bytes, FILE *out);
/* One line naming a loss ("TRIAL PHASE_END of trial 3 missing ..."), no newline. */
void hrl_loss_describe(const hrl_loss_t *l, char *buf, size_t cap);

/* Which events belong to one trial: those that carry its number (late ones included), and the
 * events without a trial number (OPERATOR, CAN_STATUS) between its first message and its END.
 * LCM's own LCM_SELF_TEST probes are never kept. */
typedef struct {
    int32_t trial;
    int entered, ended, left; /* its first message seen; its END seen; a later trial began */
    long kept;
} hrl_trial_filter_t;

void hrl_trial_filter_init(hrl_trial_filter_t *f, int32_t trial);
/* 1: keep this event, 0: leave it out. */
int hrl_trial_filter(hrl_trial_filter_t *f, const char *channel, const void *data, int len);

#endif
