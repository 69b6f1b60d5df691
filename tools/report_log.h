/* LCM log files for the report tools: read every event in order, and compare two logs event by
 * event (channel and payload; the receive timestamps may differ, and LCM's own LCM_SELF_TEST
 * probes, which every process opening udpm:// publishes, are not part of a run). */
#ifndef HRL_TOOLS_REPORT_LOG_H
#define HRL_TOOLS_REPORT_LOG_H

#include <stddef.h>
#include <stdint.h>

/* Called for each event; a non-zero return stops the reading. */
typedef int (*hrl_log_fn)(void *user, const char *channel, const void *data, int len,
                          int64_t timestamp_us);

/* Reads `path` to its end. Returns the number of events read, or -1 (errno set) when the file
 * cannot be opened. A truncated last event (a log still being written) ends the reading. */
long hrl_log_each(const char *path, hrl_log_fn fn, void *user);

/* 0: same channels and payloads in the same order; 1: they differ, `why` says where (event
 * number, channel); -1: a file cannot be read, `why` says which. */
int hrl_log_compare(const char *a, const char *b, char *why, size_t cap);

#endif
