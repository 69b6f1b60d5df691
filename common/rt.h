/* Real-time loop helpers written once for every periodic process (hrl-servo, hrl-can): the
 * absolute-deadline periodic timer, SCHED_FIFO / mlockall / prefaulted stack / CPU pinning that warn
 * instead of failing when not permitted, and a fixed-size latency histogram (no allocation). */
#ifndef HRL_COMMON_RT_H
#define HRL_COMMON_RT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include "common/config.h"

/* Above 89 the loop would compete with the kernel's own threaded IRQ and watchdog priorities. */
#define HRL_RT_PRIO_MAX 89

typedef struct {
    bool realtime;   /* try SCHED_FIFO and mlockall */
    int priority;    /* SCHED_FIFO priority, 1..HRL_RT_PRIO_MAX */
    int cpu;         /* pin to this CPU, -1 for any */
    int prefault_kb; /* stack touched up front so the loop takes no page faults */
} hrl_rt_opts_t;

void hrl_rt_opts_default(hrl_rt_opts_t *o);
/* Section [rt]: realtime, priority, cpu, prefault_kb. 0, or -1 with the error recorded in cfg. */
int hrl_rt_opts_from_config(hrl_rt_opts_t *o, hrl_cfg_t *cfg);

enum { HRL_RT_GOT_FIFO = 1, HRL_RT_GOT_MLOCK = 2, HRL_RT_GOT_CPU = 4 };

/* Applies the options. Lack of permission is not an error: the return value is the HRL_RT_GOT_*
 * set actually granted and `warning` (may be NULL) says what was refused and why. Returns -1 only
 * for invalid options (priority out of range, no such CPU), with the reason in `warning`. */
int hrl_rt_setup(const hrl_rt_opts_t *o, char *warning, size_t warning_len);
/* Touches `bytes` of stack below the caller so those pages are resident (and locked by mlockall). */
void hrl_rt_prefault_stack(size_t bytes);

/* ---- periodic timer on CLOCK_MONOTONIC absolute deadlines -------------------------------------- */
typedef struct {
    struct timespec next; /* the deadline the next wait sleeps to */
    int64_t period_ns;
    int64_t periods;      /* waits completed */
    int64_t overruns;     /* periods whose work ended after the following deadline */
    int64_t missed;       /* deadlines skipped entirely because a wake-up came later than them */
} hrl_rt_timer_t;

/* First deadline one period from now. */
void hrl_rt_timer_start(hrl_rt_timer_t *t, int64_t period_ns);
/* Sleeps to the deadline; returns the wake-up latency in ns (>= 0), or -1 when a signal interrupted
 * the sleep (the deadline is kept, so the caller checks its flag and waits again). After a wake-up
 * later than the following deadline, the schedule skips ahead to keep its phase (counted in
 * `missed`) instead of bursting through the late periods. */
int64_t hrl_rt_timer_wait(hrl_rt_timer_t *t);
/* Call when the period's work is done: 1 (and counted) if it ended after the next deadline. */
int hrl_rt_timer_done(hrl_rt_timer_t *t);

/* ---- latency histogram: 1 us bins to 2 ms, 64 us bins to ~67.5 ms, one overflow bin --------- */
#define HRL_LAT_FINE 2048
#define HRL_LAT_COARSE 1024
#define HRL_LAT_COARSE_US 64

typedef struct {
    uint32_t fine[HRL_LAT_FINE];
    uint32_t coarse[HRL_LAT_COARSE];
    uint32_t overflow;
    int64_t count;
    int64_t min_us, max_us;
    double sum_us;
} hrl_lat_hist_t;

void hrl_lat_reset(hrl_lat_hist_t *h);
void hrl_lat_add(hrl_lat_hist_t *h, int64_t us); /* negative values count as 0 */
void hrl_lat_merge(hrl_lat_hist_t *dst, const hrl_lat_hist_t *src);
/* The smallest bin value v with at least ceil(q * count) samples <= v (q in [0, 1]); exact to 1 us
 * below 2 ms, the bin's upper edge above, never more than the exact maximum; 0 when empty. */
int64_t hrl_lat_percentile(const hrl_lat_hist_t *h, double q);
double hrl_lat_mean(const hrl_lat_hist_t *h);

#endif
