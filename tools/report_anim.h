/* hrl-report's animations: a trial's stand-up drawn frame by frame at real speed (the robot as a
 * stick figure, its current sub-goal as a blue ghost, the time, a progress bar) into a paletted
 * picture, and an animated GIF89a written from such pictures. GIF because it plays everywhere
 * docs are read (a browser, GitHub's markdown) and needs no encoder package: LZW over 16 colours
 * is a page of C; cairo would draw nicer lines but add a dependency to a command-line tool that
 * also runs on headless Slurm nodes and the robot's computer. Pure: no I/O but the FILE given. */
#ifndef HRL_TOOLS_REPORT_ANIM_H
#define HRL_TOOLS_REPORT_ANIM_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "common/robot.h"
#include "tools/report_run.h"

/* Palette indices of the pictures. */
enum {
    HRL_ANIM_BG,         /* white */
    HRL_ANIM_GROUND,     /* brown */
    HRL_ANIM_BODY,       /* dark grey */
    HRL_ANIM_FOOT,       /* grey */
    HRL_ANIM_HEAD,       /* red */
    HRL_ANIM_GHOST,      /* light blue: the sub-goal posture */
    HRL_ANIM_GHOST_HEAD, /* blue */
    HRL_ANIM_TEXT,       /* black */
    HRL_ANIM_BAR,        /* grey-blue: time so far */
    HRL_ANIM_COLOURS = 16
};
extern const uint8_t hrl_anim_palette[HRL_ANIM_COLOURS][3];

typedef struct {
    int w, h;
    uint8_t *px; /* w * h palette indices, row by row */
} hrl_canvas_t;

/* Ground frame (m) to pixels: px = x0 + scale x, py = ground - scale z. */
typedef struct {
    double x0, ground, scale;
} hrl_anim_map_t;

int hrl_canvas_init(hrl_canvas_t *c, int w, int h); /* 0 or -1 (out of memory) */
void hrl_canvas_free(hrl_canvas_t *c);

/* The mapping that fits every posture of the trace's first `window_s` seconds and its sub-goal
 * postures into a w x h picture (a margin around, room for the text at the top). */
void hrl_anim_fit(const hrl_robot_t *robot, const hrl_report_trace_t *t, double window_s, int w,
                  int h, hrl_anim_map_t *m);

/* Frames at `fps` over the first window_s seconds of the trace: frame k shows time k / fps.
 * The number of frames: floor(window_s * fps + 1e-9) + 1. */
size_t hrl_anim_frame_count(double window_s, int fps);
/* The sample shown at time t (s): the last one at or before it (the first if none). */
size_t hrl_anim_sample_at(const hrl_report_trace_t *tr, double t);
/* The sub-goal being pursued at time t: the last switch at or before it; -1 when none. */
long hrl_anim_subgoal_at(const hrl_report_trace_t *tr, double t);

/* Draws the picture of time t: ground, the sub-goal ghost, the robot, the time and the bar. */
void hrl_anim_draw(hrl_canvas_t *c, const hrl_anim_map_t *m, const hrl_robot_t *robot,
                   const hrl_report_trace_t *tr, double t, double window_s);

/* An animated GIF, frame by frame. delay_cs: each frame's time in 1/100 s. */
typedef struct hrl_gif hrl_gif_t;
hrl_gif_t *hrl_gif_begin(FILE *f, int w, int h, const uint8_t palette[][3], int ncolours);
int hrl_gif_frame(hrl_gif_t *g, const uint8_t *px, int delay_cs); /* 0 or -1 */
int hrl_gif_end(hrl_gif_t *g); /* writes the trailer and frees g; 0 or -1 (a write failed) */

/* The whole animation of one trial into `path`: window_s seconds at fps (a divisor of 100, so
 * that every frame lasts exactly 100 / fps centiseconds and the GIF plays at real speed).
 * Returns the number of frames, or -1 (errno set). `map` (may be NULL) gets the mapping. */
long hrl_anim_write_gif(const char *path, const hrl_robot_t *robot, const hrl_report_trace_t *tr,
                        double window_s, int fps, int w, int h, hrl_anim_map_t *map);

#endif
