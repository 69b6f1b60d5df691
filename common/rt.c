/* Real-time loop helpers: the absolute-deadline timer, the scheduling/memory setup that degrades to
 * a warning, and the latency histogram the periodic processes report from. */
#define _GNU_SOURCE
#include "common/rt.h"

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

void hrl_rt_opts_default(hrl_rt_opts_t *o)
{
    o->realtime = false;
    o->priority = 80;
    o->cpu = -1;
    o->prefault_kb = 256;
}

int hrl_rt_opts_from_config(hrl_rt_opts_t *o, hrl_cfg_t *cfg)
{
    hrl_rt_opts_default(o);
    o->realtime = hrl_cfg_bool(cfg, "rt", "realtime", o->realtime);
    o->priority = (int)hrl_cfg_int(cfg, "rt", "priority", o->priority, 1, HRL_RT_PRIO_MAX);
    o->cpu = (int)hrl_cfg_int(cfg, "rt", "cpu", o->cpu, -1, 1023);
    o->prefault_kb = (int)hrl_cfg_int(cfg, "rt", "prefault_kb", o->prefault_kb, 0, 4096);
    return hrl_cfg_error(cfg) ? -1 : 0;
}

static void add_warning(char *w, size_t n, const char *what, int err)
{
    if (!w || !n) return;
    size_t len = strlen(w);
    snprintf(w + len, n - len, "%s%s: %s", len ? "; " : "", what, strerror(err));
}

/* noinline so the array really lives in this frame, below the caller's */
__attribute__((noinline)) void hrl_rt_prefault_stack(size_t bytes)
{
    if (bytes == 0) return;
    unsigned char buf[bytes];
    memset(buf, 0, bytes);
    /* the empty asm makes the stores observable, so they are not optimised away */
    __asm__ volatile("" : : "r"(buf) : "memory");
}

int hrl_rt_setup(const hrl_rt_opts_t *o, char *warning, size_t warning_len)
{
    if (warning && warning_len) warning[0] = 0;
    int got = 0;
    if (o->priority < 1 || o->priority > HRL_RT_PRIO_MAX) {
        if (warning) snprintf(warning, warning_len, "priority %d not in 1..%d", o->priority, HRL_RT_PRIO_MAX);
        return -1;
    }
    if (o->cpu >= 0) {
        long ncpu = sysconf(_SC_NPROCESSORS_CONF);
        if (o->cpu >= ncpu || o->cpu >= CPU_SETSIZE) {
            if (warning) snprintf(warning, warning_len, "no CPU %d (this machine has %ld)", o->cpu, ncpu);
            return -1;
        }
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(o->cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set) == 0)
            got |= HRL_RT_GOT_CPU;
        else
            add_warning(warning, warning_len, "sched_setaffinity", errno);
    }
    if (o->realtime) {
        if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
            got |= HRL_RT_GOT_MLOCK;
        else
            add_warning(warning, warning_len, "mlockall (memory not locked)", errno);
        struct sched_param sp = {.sched_priority = o->priority};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
            got |= HRL_RT_GOT_FIFO;
        else
            add_warning(warning, warning_len, "SCHED_FIFO (running SCHED_OTHER)", errno);
    }
    hrl_rt_prefault_stack((size_t)o->prefault_kb * 1024);
    return got;
}

/* ---- timer ------------------------------------------------------------------------------------ */
#define NS 1000000000LL

static int64_t ts_ns(const struct timespec *t) { return (int64_t)t->tv_sec * NS + t->tv_nsec; }
static struct timespec ns_ts(int64_t ns)
{
    struct timespec t = {.tv_sec = ns / NS, .tv_nsec = ns % NS};
    return t;
}
static int64_t mono_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return ts_ns(&t);
}

void hrl_rt_timer_start(hrl_rt_timer_t *t, int64_t period_ns)
{
    memset(t, 0, sizeof *t);
    t->period_ns = period_ns > 0 ? period_ns : 1;
    t->next = ns_ts(mono_ns() + t->period_ns);
}

int64_t hrl_rt_timer_wait(hrl_rt_timer_t *t)
{
    int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t->next, NULL);
    if (rc == EINTR) return -1;
    int64_t now = mono_ns();
    int64_t deadline = ts_ns(&t->next);
    int64_t lat = now - deadline;
    if (lat < 0) lat = 0; /* only if the clock call failed; never report negative lateness */
    int64_t next = deadline + t->period_ns;
    if (now >= next) {
        int64_t skip = (now - next) / t->period_ns + 1;
        t->missed += skip;
        next += skip * t->period_ns;
    }
    t->next = ns_ts(next);
    t->periods++;
    return lat;
}

int hrl_rt_timer_done(hrl_rt_timer_t *t)
{
    if (mono_ns() > ts_ns(&t->next)) {
        t->overruns++;
        return 1;
    }
    return 0;
}

/* ---- latency histogram ------------------------------------------------------------------------ */
void hrl_lat_reset(hrl_lat_hist_t *h)
{
    memset(h, 0, sizeof *h);
    h->min_us = INT64_MAX;
}

void hrl_lat_add(hrl_lat_hist_t *h, int64_t us)
{
    if (us < 0) us = 0;
    if (us < HRL_LAT_FINE)
        h->fine[us]++;
    else if (us < HRL_LAT_FINE + (int64_t)HRL_LAT_COARSE * HRL_LAT_COARSE_US)
        h->coarse[(us - HRL_LAT_FINE) / HRL_LAT_COARSE_US]++;
    else
        h->overflow++;
    h->count++;
    h->sum_us += (double)us;
    if (us > h->max_us) h->max_us = us;
    if (us < h->min_us) h->min_us = us;
}

void hrl_lat_merge(hrl_lat_hist_t *dst, const hrl_lat_hist_t *src)
{
    for (int i = 0; i < HRL_LAT_FINE; i++) dst->fine[i] += src->fine[i];
    for (int i = 0; i < HRL_LAT_COARSE; i++) dst->coarse[i] += src->coarse[i];
    dst->overflow += src->overflow;
    dst->count += src->count;
    dst->sum_us += src->sum_us;
    if (src->max_us > dst->max_us) dst->max_us = src->max_us;
    if (src->min_us < dst->min_us) dst->min_us = src->min_us;
}

int64_t hrl_lat_percentile(const hrl_lat_hist_t *h, double q)
{
    if (h->count == 0) return 0;
    if (q < 0) q = 0;
    if (q > 1) q = 1;
    int64_t rank = (int64_t)ceil(q * (double)h->count - 1e-9);
    if (rank < 1) rank = 1;
    int64_t cum = 0, v = h->max_us;
    int found = 0;
    for (int i = 0; i < HRL_LAT_FINE && !found; i++)
        if ((cum += h->fine[i]) >= rank) v = i, found = 1;
    for (int i = 0; i < HRL_LAT_COARSE && !found; i++)
        if ((cum += h->coarse[i]) >= rank)
            v = HRL_LAT_FINE + (int64_t)(i + 1) * HRL_LAT_COARSE_US - 1, found = 1;
    return v < h->max_us ? v : h->max_us;
}

double hrl_lat_mean(const hrl_lat_hist_t *h) { return h->count ? h->sum_us / (double)h->count : 0.0; }
