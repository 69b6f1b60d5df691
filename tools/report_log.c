/* LCM log reading and comparison (see report_log.h). Our own reader of lcm-logger's format rather
 * than lcm/eventlog.h's: that one skips anything that is not an event marker without saying so (a
 * text file reads as an empty run, /dev/zero is scanned forever) and allocates whatever length an
 * event header claims. Format, big-endian: magic 0xEDA1DA01, int64 event number, int64 timestamp
 * (us), int32 channel length, int32 data length, the channel (no NUL), the data. */
#include "tools/report_log.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tools/report_msg.h"

#define LOG_MAGIC 0xEDA1DA01u
#define HEADER_LEN 28
#define MAX_CHANNEL 255          /* LCM's own limit is 63; a longer name is not a log */
#define MAX_DATA (64 << 20)      /* an LCM message is at most 4 GB in theory; ours are < 1 kB */

typedef struct {
    FILE *f;
    const char *path;
    long long size, pos; /* file size, offset of the next event */
    long n;              /* events read */
    char channel[MAX_CHANNEL + 1];
    uint8_t *data;
    size_t cap;
    int32_t datalen;
    int64_t timestamp;
} reader_t;

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}
static int64_t be64(const uint8_t *p) { return (int64_t)((uint64_t)be32(p) << 32 | be32(p + 4)); }

static void say(char *why, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void say(char *why, size_t cap, const char *fmt, ...)
{
    if (!why || !cap) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, cap, fmt, ap);
    va_end(ap);
}

/* Opens a regular, non-empty file that starts with an event marker. 0, or -1 and why. */
static int reader_open(reader_t *r, const char *path, char *why, size_t cap)
{
    memset(r, 0, sizeof *r);
    r->path = path;
    /* O_NONBLOCK: a FIFO must not block the open; it is refused below anyway */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return say(why, cap, "%s: %s", path, strerror(errno)), -1;
    struct stat st;
    if (fstat(fd, &st) < 0 || !S_ISREG(st.st_mode)) {
        say(why, cap, "%s: not a regular file (a log is a file lcm-logger wrote)", path);
        close(fd);
        return -1;
    }
    if (!(r->f = fdopen(fd, "rb"))) {
        say(why, cap, "%s: %s", path, strerror(errno));
        close(fd);
        return -1;
    }
    r->size = (long long)st.st_size;
    uint8_t m[4];
    if (r->size < HEADER_LEN || fread(m, 1, 4, r->f) != 4 || be32(m) != LOG_MAGIC) {
        say(why, cap, "%s: not an LCM log (%s)", path,
            r->size == 0 ? "empty file" : "no event marker at its start");
        fclose(r->f);
        r->f = NULL;
        return -1;
    }
    rewind(r->f);
    return 0;
}

static void reader_close(reader_t *r)
{
    if (r->f) fclose(r->f);
    free(r->data);
    r->f = NULL;
    r->data = NULL;
}

/* 1: an event read; 0: the clean end of the file; -1: not a complete log (why says where). */
static int reader_next(reader_t *r, char *why, size_t cap)
{
    if (r->pos == r->size) return 0;
    uint8_t h[HEADER_LEN];
    if (r->size - r->pos < HEADER_LEN || fread(h, 1, HEADER_LEN, r->f) != HEADER_LEN)
        return say(why, cap, "%s: truncated: %lld bytes at byte %lld after event %ld are not a "
                             "whole event", r->path, r->size - r->pos, r->pos, r->n), -1;
    if (be32(h) != LOG_MAGIC)
        return say(why, cap, "%s: corrupt: no event marker at byte %lld (after event %ld)", r->path,
                   r->pos, r->n), -1;
    int32_t chlen = (int32_t)be32(h + 20), dlen = (int32_t)be32(h + 24);
    if (chlen <= 0 || chlen > MAX_CHANNEL || dlen < 0 || dlen > MAX_DATA)
        return say(why, cap, "%s: corrupt: event %ld at byte %lld claims a %d-byte channel and "
                             "%d bytes of data", r->path, r->n, r->pos, (int)chlen, (int)dlen), -1;
    if ((long long)HEADER_LEN + chlen + dlen > r->size - r->pos)
        return say(why, cap, "%s: truncated: event %ld at byte %lld needs %lld bytes, the file "
                             "ends after %lld", r->path, r->n, r->pos,
                   (long long)HEADER_LEN + chlen + dlen, r->size - r->pos), -1;
    if ((size_t)dlen > r->cap) {
        size_t nc = (size_t)dlen < 4096 ? 4096 : (size_t)dlen;
        uint8_t *d = realloc(r->data, nc);
        if (!d) return say(why, cap, "%s: out of memory at event %ld", r->path, r->n), -1;
        r->data = d;
        r->cap = nc;
    }
    if (fread(r->channel, 1, (size_t)chlen, r->f) != (size_t)chlen ||
        fread(r->data, 1, (size_t)dlen, r->f) != (size_t)dlen)
        return say(why, cap, "%s: read error at event %ld: %s", r->path, r->n,
                   ferror(r->f) ? strerror(errno) : "file shrank while read"), -1;
    r->channel[chlen] = 0;
    if (memchr(r->channel, 0, (size_t)chlen))
        return say(why, cap, "%s: corrupt: event %ld at byte %lld has a NUL in its channel name",
                   r->path, r->n, r->pos), -1;
    r->datalen = dlen;
    r->timestamp = be64(h + 12);
    r->pos += HEADER_LEN + chlen + dlen;
    r->n++;
    return 1;
}

long hrl_log_read(const char *path, hrl_log_fn fn, void *user, char *why, size_t cap)
{
    reader_t r;
    if (reader_open(&r, path, why, cap) < 0) return -1;
    int k;
    while ((k = reader_next(&r, why, cap)) == 1)
        if (fn(user, r.channel, r.data ? r.data : (const uint8_t *)"", r.datalen, r.timestamp))
            break;
    long n = r.n;
    reader_close(&r);
    return k < 0 ? -1 : n;
}

long hrl_log_each(const char *path, hrl_log_fn fn, void *user)
{
    return hrl_log_read(path, fn, user, NULL, 0);
}

/* The next event that is part of the run: LCM_SELF_TEST is LCM's own start-up probe, published
 * by every process that opens udpm://, so a recorder sees as many as processes started. */
static int next_run_event(reader_t *r, char *why, size_t cap)
{
    int k;
    while ((k = reader_next(r, why, cap)) == 1 && !strcmp(r->channel, "LCM_SELF_TEST")) {
    }
    return k;
}

/* "ROBOT_STATE trial 2 tick 100" (the message's own trial and tick; TRIAL adds its phase) */
static void describe(const reader_t *r, char *buf, size_t cap)
{
    hrl_msg_type_t t = hrl_msg_type_of(r->data, r->datalen);
    int64_t tick;
    int32_t trial;
    if (!hrl_msg_stamp(t, r->data, r->datalen, NULL, &tick, &trial)) {
        snprintf(buf, cap, "%s (%s)", r->channel, hrl_msg_type_name(t));
        return;
    }
    const char *phase = "";
    if (t == HRL_MSG_TRIAL && r->datalen > 28) /* phase follows utime, tick, trial */
        phase = r->data[28] == 1 ? " PHASE_START" : r->data[28] == 2 ? " PHASE_END" : " phase";
    snprintf(buf, cap, "%s trial %d tick %lld%s", r->channel, (int)trial, (long long)tick, phase);
}

/* How many events after r's current one (reading on from r->pos in a reader of its own) the event
 * (channel, data, len) comes: 1 for the next one; 0 when not within `max` (LCM_SELF_TEST skipped). */
static long find_ahead(const reader_t *r, const char *channel, const uint8_t *data, int32_t len,
                       long max)
{
    reader_t s;
    if (reader_open(&s, r->path, NULL, 0) < 0) return 0;
    long found = 0;
    if (fseeko(s.f, (off_t)r->pos, SEEK_SET) == 0) {
        s.pos = r->pos;
        for (long d = 1; d <= max; d++) {
            int k;
            while ((k = reader_next(&s, NULL, 0)) == 1 && !strcmp(s.channel, "LCM_SELF_TEST")) {
            }
            if (k != 1) break;
            if (s.datalen == len && !strcmp(s.channel, channel) && !memcmp(s.data, data, (size_t)len)) {
                found = d;
                break;
            }
        }
    }
    reader_close(&s);
    return found;
}

/* Two events that differ: what each is, and which log lacks messages when the other log's event
 * comes a little later in it (a lost message is named, not just "payloads differ"). */
static void say_differ(const reader_t *la, const reader_t *lb, const char *a, const char *b,
                       long i, char *why, size_t cap)
{
    char da[160], db[160];
    describe(la, da, sizeof da);
    describe(lb, db, sizeof db);
    const long max = 100000;
    long in_a = find_ahead(la, lb->channel, lb->data, lb->datalen, max); /* b lacks a's */
    long in_b = in_a ? 0 : find_ahead(lb, la->channel, la->data, la->datalen, max);
    if (in_a || in_b) {
        long d = in_a ? in_a : in_b;
        say(why, cap, "event %ld: %s lacks %ld message%s that %s has, the first %s (then %s's "
                      "event %ld is %s's event %ld)", i, in_a ? b : a, d, d == 1 ? "" : "s",
            in_a ? a : b, in_a ? da : db, in_a ? b : a, i, in_a ? a : b, i + d);
    } else if (!strcmp(la->channel, lb->channel)) {
        say(why, cap, "event %ld on %s: payloads differ (%d and %d bytes): %s in %s, %s in %s", i,
            la->channel, (int)la->datalen, (int)lb->datalen, da, a, db, b);
    } else {
        say(why, cap, "event %ld: %s in %s, %s in %s", i, da, a, db, b);
    }
}

int hrl_log_compare(const char *a, const char *b, char *why, size_t cap)
{
    reader_t la, lb;
    if (reader_open(&la, a, why, cap) < 0) return -1;
    if (reader_open(&lb, b, why, cap) < 0) {
        reader_close(&la);
        return -1;
    }
    int rc = 0;
    for (long i = 0;; i++) {
        int ka = next_run_event(&la, why, cap);
        int kb = ka < 0 ? 0 : next_run_event(&lb, why, cap);
        if (ka < 0 || kb < 0) {
            rc = -1;
            break;
        }
        if (!ka || !kb) {
            if (ka || kb) {
                char d[160];
                describe(ka ? &la : &lb, d, sizeof d);
                say(why, cap, "event %ld: %s ends first (%s has more, next %s)", i, ka ? b : a,
                    ka ? a : b, d);
                rc = 1;
            } else
                say(why, cap, "%ld events, same channels and payloads", i);
            break;
        }
        if (strcmp(la.channel, lb.channel) || la.datalen != lb.datalen ||
            memcmp(la.data, lb.data, (size_t)la.datalen)) {
            say_differ(&la, &lb, a, b, i, why, cap);
            rc = 1;
            break;
        }
    }
    reader_close(&la);
    reader_close(&lb);
    return rc;
}
