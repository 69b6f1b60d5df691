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

/* Reads `path` to its end (or until fn returns non-zero). Returns the number of events read, or -1
 * when the file is not a complete LCM log: it cannot be opened, is not a regular file (a device, a
 * FIFO), does not start with an event marker, has anything but whole events in it (garbage, or a
 * last event cut short: a crashed recorder or a log still being written), or claims an event
 * larger than 64 MB. `why` (may be NULL) gets one line naming the file and the byte offset. Events
 * before the fault have been passed to fn by then. Reads are bounded by the file's size. */
long hrl_log_read(const char *path, hrl_log_fn fn, void *user, char *why, size_t cap);
/* The same without the reason. */
long hrl_log_each(const char *path, hrl_log_fn fn, void *user);

/* 0: same channels and payloads in the same order; 1: they differ, `why` says where (event
 * number, channel); -1: a file cannot be read or is not a complete log, `why` says which. */
int hrl_log_compare(const char *a, const char *b, char *why, size_t cap);

#endif
