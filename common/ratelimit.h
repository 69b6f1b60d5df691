/* A rate limiter for log lines: at most `burst` lines per window of `interval_us`, the rest counted
 * and reported in one summary line when the next window's first line is printed. Pure: the caller
 * passes the time, so tests drive it with their own clock.
 *
 * Bound: a window holds at most burst + 1 lines (the summary and the burst), and a window opens
 * only at an event at least interval_us after the last one opened, so any span of interval_us
 * holds at most 2 (burst + 1) lines, however many events come. */
#ifndef HRL_COMMON_RATELIMIT_H
#define HRL_COMMON_RATELIMIT_H

#include <stdint.h>

typedef struct {
    int burst;            /* lines per window (>= 1) */
    int64_t interval_us;  /* window length (>= 1) */
    int64_t window_start; /* us, when the current window opened */
    int used;             /* lines printed in it */
    int started;          /* a window has opened */
    int64_t suppressed;   /* events not printed and not yet reported */
    int64_t events;       /* all events so far */
} hrl_ratelimit_t;

/* burst < 1 is taken as 1, interval_us < 1 as 1. */
void hrl_ratelimit_init(hrl_ratelimit_t *r, int burst, int64_t interval_us);

/* One event at now_us. 1: print its line; 0: suppressed (counted). When it returns 1, *report is
 * the number of events suppressed before it and not reported yet (print a summary line for them
 * first, when > 0), and the count starts again; when it returns 0, *report is 0. */
int hrl_ratelimit_allow(hrl_ratelimit_t *r, int64_t now_us, int64_t *report);

/* The suppressed events not reported yet (e.g. for a last line at exit); the count starts again. */
int64_t hrl_ratelimit_take(hrl_ratelimit_t *r);

#endif
