/* hrl-report's output folder: one CSV per channel as messages arrive, then the derived tables
 * (trials, sub-goals per block, the chosen trial's trajectory and stick figures) and the gnuplot
 * script that draws them. File I/O lives here, the parsing in report_msg/report_run. */
#ifndef HRL_TOOLS_REPORT_OUT_H
#define HRL_TOOLS_REPORT_OUT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "common/robot.h"
#include "tools/report_run.h"

typedef struct hrl_report_csv hrl_report_csv_t;

/* Creates `dir` (and parents) if needed. every >= 1: keep one in `every` rows of the 1 kHz types
 * (robot_state_t, joint_command_t) in their CSVs. NULL with the reason in err on failure. */
hrl_report_csv_t *hrl_report_csv_open(const char *dir, int every, char *err, size_t cap);
/* One event. Unknown types get no CSV (counted in the summary). 0, or -1 on a write error. */
int hrl_report_csv_event(hrl_report_csv_t *c, const char *channel, const void *data, int len);
/* Writes summary lines (channel, type, messages, rows) to `summary` (may be NULL), closes all
 * files. 0, or -1 if any write failed (err says which). */
int hrl_report_csv_close(hrl_report_csv_t *c, FILE *summary, char *err, size_t cap);

typedef struct {
    int frames;          /* stick figures in the stand-up strip */
    int block;           /* trials per block in the sub-goal plot (the paper uses 50) */
    const char *gnuplot; /* program; NULL: no plots, only the tables and the script */
} hrl_report_plot_opts_t;

/* Writes trials.csv, subgoal_blocks.csv, trace.csv, trace_subgoals.csv, standup.dat and
 * plots.gp into dir, then runs gnuplot on plots.gp there (unless opts->gnuplot is NULL), which
 * draws learning_curve.png, subgoals.png, standup.png and joints.png. 0, or -1 with err. */
int hrl_report_write_derived(const hrl_report_t *r, const hrl_report_trace_t *kept,
                             const hrl_robot_t *robot, const char *dir,
                             const hrl_report_plot_opts_t *opts, char *err, size_t cap);

/* A text label on a time axis (the joint plot's sub-goals and lower-level events). */
typedef struct {
    double x;       /* s */
    double xd;      /* where it is drawn: x, or moved right off the left edge */
    int bottom;     /* 0: the sub-goal row at the top, 1: the events at the bottom */
    int row;        /* set by hrl_report_label_rows: 0 nearest the edge */
    char text[32];
} hrl_report_label_t;
/* Rows for n labels, sorted by x, so that no two in one row overlap: `span` seconds drawn over
 * `px` pixels, `char_px` pixels a character; a label goes into the first row with room (up to 6,
 * the last takes the rest). */
void hrl_report_label_rows(hrl_report_label_t *l, size_t n, double span, double px, double char_px);

/* Sub-goals per trial in subgoals.png: a moving mean over this many trials, centred. */
#define HRL_REPORT_MA_TRIALS 21

#endif
