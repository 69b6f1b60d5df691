/* LCM log reading and comparison (see report_log.h), over lcm/eventlog.h. */
#include "tools/report_log.h"

#include <errno.h>
#include <lcm/eventlog.h>
#include <stdio.h>
#include <string.h>

long hrl_log_each(const char *path, hrl_log_fn fn, void *user)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (!log) {
        if (!errno) errno = ENOENT;
        return -1;
    }
    long n = 0;
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log))) {
        n++;
        int stop = fn(user, ev->channel, ev->data, (int)ev->datalen, ev->timestamp);
        lcm_eventlog_free_event(ev);
        if (stop) break;
    }
    lcm_eventlog_destroy(log);
    return n;
}

/* The next event that is part of the run: LCM_SELF_TEST is LCM's own start-up probe, published
 * by every process that opens udpm://, so a recorder sees as many as processes started. */
static lcm_eventlog_event_t *next_run_event(lcm_eventlog_t *log)
{
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log)) && !strcmp(ev->channel, "LCM_SELF_TEST"))
        lcm_eventlog_free_event(ev);
    return ev;
}

int hrl_log_compare(const char *a, const char *b, char *why, size_t cap)
{
    lcm_eventlog_t *la = lcm_eventlog_create(a, "r");
    lcm_eventlog_t *lb = la ? lcm_eventlog_create(b, "r") : NULL;
    if (!la || !lb) {
        snprintf(why, cap, "%s: %s", la ? b : a, strerror(errno ? errno : ENOENT));
        if (la) lcm_eventlog_destroy(la);
        return -1;
    }
    int rc = 0;
    for (long i = 0;; i++) {
        lcm_eventlog_event_t *ea = next_run_event(la);
        lcm_eventlog_event_t *eb = next_run_event(lb);
        if (!ea || !eb) {
            if (ea || eb)
                snprintf(why, cap, "event %ld: %s ends first (%s has more, next on %s)", i,
                         ea ? b : a, ea ? a : b, (ea ? ea : eb)->channel), rc = 1;
            else
                snprintf(why, cap, "%ld events, same channels and payloads", i);
            if (ea) lcm_eventlog_free_event(ea);
            if (eb) lcm_eventlog_free_event(eb);
            break;
        }
        if (strcmp(ea->channel, eb->channel))
            snprintf(why, cap, "event %ld: channel %s in %s, %s in %s", i, ea->channel, a,
                     eb->channel, b), rc = 1;
        else if (ea->datalen != eb->datalen || memcmp(ea->data, eb->data, ea->datalen))
            snprintf(why, cap, "event %ld on %s: payloads differ (%d and %d bytes)", i,
                     ea->channel, (int)ea->datalen, (int)eb->datalen), rc = 1;
        lcm_eventlog_free_event(ea);
        lcm_eventlog_free_event(eb);
        if (rc) break;
    }
    lcm_eventlog_destroy(la);
    lcm_eventlog_destroy(lb);
    return rc;
}
