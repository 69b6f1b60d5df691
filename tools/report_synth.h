/* A synthetic run log: a few trials of a scripted stand-up (or fall) with every message type of
 * the stack on its usual channel, written with the LCM eventlog API. It lets the report, the
 * replay tests and lcm-spy be tried before (or without) the learning stack; the motion is a
 * smooth interpolation between fixed postures, not a simulation. */
#ifndef HRL_TOOLS_REPORT_SYNTH_H
#define HRL_TOOLS_REPORT_SYNTH_H

#include <stdint.h>

#include "common/robot.h"

typedef struct {
    int trials;       /* trials written; every second one (2, 4, ...) stands up, the others fall */
    double trial_s;   /* s of motion per trial */
    int state_hz;     /* ROBOT_STATE and JOINT_COMMAND rate, Hz (divides 1000) */
    int status_hz;    /* *_STATUS rate, Hz */
    int64_t t0_us;    /* timestamp of the first event (log time, us since the epoch) */
} hrl_synth_opts_t;

void hrl_synth_defaults(hrl_synth_opts_t *o); /* 4 trials of 2 s, 1000 Hz, 10 Hz status */

/* Writes the log (the file is replaced). Returns the number of events, or -1 (errno set) when
 * the file cannot be written or the options are out of range (EINVAL). */
long hrl_synth_write(const char *path, const hrl_synth_opts_t *o, const hrl_robot_t *robot);

#endif
