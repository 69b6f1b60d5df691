/* libFuzzer target: hrl-report's log parser (tools/report_log.h) and run summary
 * (tools/report_run.h). The input is an LCM log file, written to a temporary file; every event read
 * goes through hrl_report_add and hrl_msg_csv_row as hrl-report does.
 *
 * Oracles (abort on failure), beyond no crash, leak, hang or sanitizer report:
 *  - the log is read completely or refused with one line naming the file and the offset: a count
 *    >= 0 is the number of events handed on, -1 comes with a one-line reason;
 *  - reading is deterministic, and a log compares equal to itself (hrl_log_compare 0), or both
 *    reads refuse it;
 *  - every event's length is within the file, and the report's counters add up to the events;
 *  - the kept trace holds no more samples than states were read, and at most
 *    HRL_REPORT_MAX_SAMPLES. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tools/report_log.h"
#include "tools/report_msg.h"
#include "tools/report_run.h"

typedef struct {
    hrl_report_t rep;
    long events;
    size_t size;
    uint64_t sum; /* of lengths, for the determinism check */
} ctx_t;

static void fail(const char *what, long a, long b)
{
    fprintf(stderr, "fuzz_report: %s (%ld, %ld)\n", what, a, b);
    abort();
}

static int on_event(void *u, const char *ch, const void *data, int len, int64_t ts)
{
    (void)ts;
    ctx_t *c = u;
    if (!ch || len < 0 || (size_t)len > c->size) fail("event length beyond the file", len, (long)c->size);
    c->events++;
    c->sum = c->sum * 31 + (uint64_t)len + strlen(ch);
    hrl_report_add(&c->rep, data, len);
    hrl_msg_type_t t = hrl_msg_type_of(data, len);
    if (t >= 0) {
        static char row[1 << 16];
        int r = hrl_msg_csv_row(t, data, len, row, sizeof row);
        if (r >= 0 && (size_t)r != strlen(row)) fail("csv row length", r, (long)strlen(row));
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char path[64];
    if (!path[0]) snprintf(path, sizeof path, "/tmp/fuzz_report.%d.lcm", (int)getpid());
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    if (size && fwrite(data, 1, size, f) != size) abort();
    fclose(f);

    long got[2];
    uint64_t sum[2];
    for (int pass = 0; pass < 2; pass++) {
        ctx_t c;
        memset(&c, 0, sizeof c);
        c.size = size;
        hrl_report_init(&c.rep, pass ? 0 : 1);
        char why[512] = "";
        long n = hrl_log_read(path, on_event, &c, why, sizeof why);
        if (n >= 0 && n != c.events) fail("count differs from the events handed on", n, c.events);
        if (n < 0 && (!why[0] || strchr(why, '\n'))) fail("refused without a one-line reason", n, 0);
        int64_t total = c.rep.unknown + c.rep.undecodable;
        for (int t = 0; t < HRL_MSG_COUNT; t++) total += c.rep.count[t];
        if (total != c.events) fail("report counters do not add up", (long)total, c.events);
        const hrl_report_trace_t *tr = hrl_report_finish(&c.rep);
        if (tr && (tr->n > (size_t)c.rep.count[HRL_MSG_ROBOT_STATE] || tr->n > HRL_REPORT_MAX_SAMPLES))
            fail("kept trace larger than the states read", (long)tr->n, (long)c.rep.count[HRL_MSG_ROBOT_STATE]);
        hrl_report_blocks(&c.rep, 10, NULL, 0);
        hrl_report_free(&c.rep);
        got[pass] = n;
        sum[pass] = c.sum;
    }
    if (got[0] != got[1] || sum[0] != sum[1]) fail("two reads differ", got[0], got[1]);
    char why[512];
    int cmp = hrl_log_compare(path, path, why, sizeof why);
    if (got[0] >= 0 && cmp != 0) fail("a readable log differs from itself", cmp, got[0]);
    if (got[0] < 0 && cmp != -1) fail("a refused log compares", cmp, got[0]);
    return 0;
}
