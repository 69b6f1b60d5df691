/* What hrl-report learns from a run's messages, in memory: the trials' results (TRIAL PHASE_END),
 * and for one chosen trial (default: the last successful one) its joint trajectory, its sub-goals
 * and lower-level events. Pure: fed decoded payloads one at a time, in log order; no I/O. */
#ifndef HRL_TOOLS_REPORT_RUN_H
#define HRL_TOOLS_REPORT_RUN_H

#include <stddef.h>
#include <stdint.h>

#include "common/robot.h"
#include "tools/report_msg.h"

typedef struct {
    int32_t trial;
    int8_t result;      /* trial_t RESULT_* */
    int64_t end_tick;
    double duration;    /* s */
    double perf_index;  /* m s */
    int32_t successes;
    int32_t n_subgoals;
    int32_t state_gaps;     /* runs of ROBOT_STATE ticks missing between two states of it */
    int64_t states_missing; /* ticks missing in them */
} hrl_report_trial_t;

typedef struct {
    int64_t tick;
    double theta[3];     /* rad */
    double theta_dot[3]; /* rad/s */
} hrl_report_sample_t;

typedef struct {
    int64_t tick; /* of the event that led to it (0 at trial start) */
    int32_t step, cell;
    double posture[3]; /* rad: theta_m, theta1, theta2 */
    int8_t is_final;
} hrl_report_subgoal_t;

typedef struct {
    int64_t tick;
    int32_t step;
    int8_t kind; /* lower_event_t KIND_* */
} hrl_report_event_t;

/* One trial's trajectory and sub-goal switches. */
typedef struct {
    int32_t trial;   /* 0: empty */
    int8_t result;   /* as far as known */
    int ended;       /* its PHASE_END was seen: later states of it are not part of the motion */
    int truncated;   /* more than HRL_REPORT_MAX_SAMPLES states: the rest was dropped */
    hrl_report_sample_t *s;
    size_t n, cap;
    hrl_report_subgoal_t *sg;
    size_t nsg, capsg;
    hrl_report_event_t *ev;
    size_t nev, capev;
} hrl_report_trace_t;

#define HRL_REPORT_MAX_SAMPLES (10 * 60 * 1000) /* ten minutes at 1 kHz */

typedef struct {
    int32_t want_trial;          /* > 0: that trial; 0: the last successful one */
    hrl_report_trial_t *trials;  /* PHASE_END of each trial, in log order */
    size_t ntrials, cap;
    hrl_report_trace_t cur;      /* the trial being read */
    hrl_report_trace_t kept;     /* the chosen one so far */
    hrl_report_trace_t first_ok, last_ok; /* the first and the last successful trial (copies) */
    int64_t count[HRL_MSG_COUNT];
    int64_t undecodable;         /* known fingerprint, payload did not decode */
    int64_t unknown;             /* fingerprint of no hrl type */
    int oom;                     /* an allocation failed: results are incomplete */
    /* Lost states: gaps in the ROBOT_STATE ticks between consecutive states of one trial (until
     * its PHASE_END). A repeated or older tick (a resend) and a later trial's restart are none.
     * A log that keeps one state in N (hrl-train's --log-every) has no gap at that stride: the
     * stride is the trial's greatest common divisor of its steps, the gaps are the steps above
     * it, settled when the trial ends (its END, the next trial, or hrl_report_finish). */
    int64_t state_gaps, states_missing;
    int32_t gap_trials;          /* trials with at least one gap */
    struct {
        int32_t trial;           /* 0: none yet */
        int64_t last_tick;
        int ended;
        int64_t stride;          /* gcd of the steps so far (0: none) */
        int nsteps;              /* distinct steps kept in step[] */
        struct { int64_t step; int64_t count; } step[16];
        int64_t other_sum, other_count; /* steps past the 16 distinct ones */
    } gap;
} hrl_report_t;

/* want_trial: > 0 keeps that trial's trace, 0 the last successful one (or, when no trial
 * succeeded, the last trial). */
void hrl_report_init(hrl_report_t *r, int32_t want_trial);
void hrl_report_free(hrl_report_t *r);

/* One message payload, in log order. Returns its type, or HRL_MSG_UNKNOWN (counted in r->unknown),
 * or -2 when the fingerprint is known but the payload does not decode (counted in undecodable). */
int hrl_report_add(hrl_report_t *r, const void *data, int len);

/* After the last message: settles which trace is kept. Returns the kept trace (n == 0 and
 * trial == 0 when there is none). */
const hrl_report_trace_t *hrl_report_finish(hrl_report_t *r);

/* How much of a trial shows its stand-up (s from its start): a success holds the upright goal for
 * 2 (T + 1) s after its last sub-goal switch, so up to 2 s after that switch; a trial that did not
 * succeed, all of it. At least one sample's worth. */
double hrl_report_standup_s(const hrl_report_trace_t *t);

/* Mean of n_subgoals and the success rate over consecutive blocks of `block` trials (the last
 * block may be shorter). Writes up to max blocks; returns how many there are. */
typedef struct {
    int32_t first_trial, last_trial;
    int n;
    double mean_subgoals, success_rate;
} hrl_report_block_t;
size_t hrl_report_blocks(const hrl_report_t *r, int block, hrl_report_block_t *out, size_t max);

/* A stick figure in the ground frame: x along the ground, z up, the body's lowest point on z = 0
 * (hrl_kin_ankle_height). foot: the foot plate's outline, closed (heel-sole, toe-sole, toe-top,
 * heel-top, heel-sole); chain: ankle, knee, hip, head. */
typedef struct {
    double foot[5][2]; /* (x, z), m */
    double chain[4][2];
} hrl_report_stick_t;
void hrl_report_stick(const hrl_robot_t *robot, const double theta[3], double x_offset,
                      hrl_report_stick_t *out);

/* Indices of n samples evenly spread over the trace's time (first and last included). Returns
 * how many were written (fewer when the trace is short). */
size_t hrl_report_frame_indices(const hrl_report_trace_t *t, size_t n, size_t *idx);
/* The same over the samples up to until_tick (the whole trace when until_tick < 0). */
size_t hrl_report_frame_indices_until(const hrl_report_trace_t *t, size_t n, int64_t until_tick,
                                      size_t *idx);

#endif
