/* hrl-report --info and --extract (see report_info.h). */
#include "tools/report_info.h"

#include <inttypes.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/lcm_safe.h"
#include "hrl_trial_t.h"

void hrl_info_init(hrl_info_t *in)
{
    memset(in, 0, sizeof *in);
    in->stride = 1;
}

static int64_t gcd64(int64_t a, int64_t b)
{
    while (b) {
        int64_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

void hrl_stride_init(hrl_stride_t *s) { memset(s, 0, sizeof *s); }

void hrl_stride_add(hrl_stride_t *s, const void *data, int len)
{
    int64_t tick;
    int32_t trial;
    if (hrl_msg_type_of(data, len) != HRL_MSG_ROBOT_STATE ||
        !hrl_msg_stamp(HRL_MSG_ROBOT_STATE, data, len, NULL, &tick, &trial) || trial <= 0 ||
        trial < s->trial)
        return;
    if (trial != s->trial) {
        s->trial = trial;
        s->last_tick = tick;
        return;
    }
    if (tick > s->last_tick) {
        s->stride = gcd64(s->stride, tick - s->last_tick);
        s->last_tick = tick;
    }
}

int64_t hrl_stride_get(const hrl_stride_t *s) { return s->stride > 0 ? s->stride : 1; }

void hrl_info_free(hrl_info_t *in)
{
    for (size_t i = 0; i < in->nch; i++) free(in->ch[i].name);
    free(in->ch);
    free(in->tr);
    free(in->loss);
    memset(in, 0, sizeof *in);
}

/* Room for one more element in *p; 0 or -1. */
static int grow(void **p, size_t *cap, size_t n, size_t sz)
{
    if (n < *cap) return 0;
    size_t nc = *cap ? *cap * 2 : 64;
    void *q = realloc(*p, nc * sz);
    if (!q) return -1;
    *p = q;
    *cap = nc;
    return 0;
}

static void add_loss(hrl_info_t *in, hrl_loss_kind_t kind, int32_t trial, int64_t first,
                     int64_t last, int64_t ts)
{
    if (grow((void **)&in->loss, &in->caploss, in->nloss, sizeof *in->loss)) {
        in->oom = 1;
        return;
    }
    in->loss[in->nloss++] = (hrl_loss_t){kind, trial, first, last, in->stride, in->events - 1, ts};
}

static hrl_info_channel_t *channel_of(hrl_info_t *in, const char *name, hrl_msg_type_t type)
{
    for (size_t i = in->nch; i-- > 0;)
        if (!strcmp(in->ch[i].name, name)) return &in->ch[i];
    if (grow((void **)&in->ch, &in->capch, in->nch, sizeof *in->ch)) return NULL;
    hrl_info_channel_t *c = &in->ch[in->nch];
    memset(c, 0, sizeof *c);
    if (!(c->name = strdup(name))) return NULL;
    c->type = type;
    in->nch++;
    return c;
}

/* A new trial record; the trial before it (if any) is settled: a missing END, skipped numbers. */
static hrl_info_trial_t *begin_trial(hrl_info_t *in, int32_t trial, int is_start, int64_t ts)
{
    if (in->ntr) {
        hrl_info_trial_t *p = &in->tr[in->ntr - 1];
        if (!p->end_seen) add_loss(in, HRL_LOSS_TRIAL_END, p->trial, 0, 0, ts);
        if (trial > p->trial + 1)
            add_loss(in, HRL_LOSS_TRIAL_ALL, p->trial + 1, p->trial + 1, trial - 1, ts);
    }
    if (!is_start) add_loss(in, HRL_LOSS_TRIAL_START, trial, 0, 0, ts);
    if (grow((void **)&in->tr, &in->captr, in->ntr, sizeof *in->tr)) {
        in->oom = 1;
        return NULL;
    }
    hrl_info_trial_t *t = &in->tr[in->ntr++];
    memset(t, 0, sizeof *t);
    t->trial = trial;
    t->first_us = ts;
    t->last_tick = -1;
    return t;
}

void hrl_info_add(hrl_info_t *in, const char *channel, const void *data, int len, int64_t ts)
{
    in->events++;
    in->bytes += len + (int64_t)strlen(channel);
    if (in->events == 1) in->first_us = ts;
    in->last_us = ts;
    hrl_msg_type_t type = hrl_msg_type_of(data, len);
    hrl_info_channel_t *c = channel_of(in, channel, type);
    if (!c) {
        in->oom = 1;
        return;
    }
    if (!c->msgs) c->first_us = ts;
    c->msgs++;
    c->bytes += len;
    c->last_us = ts;

    int64_t tick;
    int32_t trial;
    if (!hrl_msg_stamp(type, data, len, NULL, &tick, &trial) || trial <= 0) return;
    int8_t phase = 0;
    hrl_trial_t m;
    memset(&m, 0, sizeof m);
    if (type == HRL_MSG_TRIAL) {
        if (!hrl_trial_lengths_ok(data, len) || hrl_trial_t_decode(data, 0, len, &m) < 0) {
            free(m.cells);
            return;
        }
        phase = m.phase;
    }
    hrl_info_trial_t *t = in->ntr ? &in->tr[in->ntr - 1] : NULL;
    int start = phase == HRL_TRIAL_T_PHASE_START;
    if (!t || trial > t->trial || (start && trial < t->trial))
        t = begin_trial(in, trial, start, ts); /* a later trial, or a new run's first */
    else if (trial < t->trial)
        t = NULL; /* a late packet of an earlier trial */
    if (t) {
        t->last_us = ts;
        if (start) t->start_seen = 1;
        if (phase == HRL_TRIAL_T_PHASE_END && !t->end_seen) {
            t->end_seen = 1;
            t->result = m.result;
            t->duration = m.duration;
            t->n_subgoals = m.n_subgoals;
        }
        if (type == HRL_MSG_ROBOT_STATE && !t->end_seen) {
            t->states++;
            const int64_t k = in->stride;
            if (t->last_tick >= 0 && tick > t->last_tick + k) {
                add_loss(in, HRL_LOSS_STATES, trial, t->last_tick + k, tick - k, ts);
                t->gaps++;
                t->missing += (tick - t->last_tick) / k - 1;
            }
            if (tick > t->last_tick) t->last_tick = tick;
        }
    }
    if (type == HRL_MSG_TRIAL) hrl_trial_t_decode_cleanup(&m);
}

void hrl_info_finish(hrl_info_t *in) { (void)in; }

static double rel_s(const hrl_info_t *in, int64_t ts) { return (double)(ts - in->first_us) * 1e-6; }

void hrl_loss_describe(const hrl_loss_t *l, char *buf, size_t cap)
{
    switch (l->kind) {
    case HRL_LOSS_STATES: {
        int64_t k = l->stride > 0 ? l->stride : 1, n = (l->last - l->first) / k + 1;
        char every[64] = "";
        if (k > 1) snprintf(every, sizeof every, "; the log keeps every %" PRId64 "th tick", k);
        if (n == 1)
            snprintf(buf, cap, "ROBOT_STATE of trial %d: tick %" PRId64 " missing (1 state%s)",
                     l->trial, l->first, every);
        else
            snprintf(buf, cap,
                     "ROBOT_STATE of trial %d: ticks %" PRId64 "-%" PRId64 " missing (%" PRId64
                     " states%s)",
                     l->trial, l->first, l->last, n, every);
        break;
    }
    case HRL_LOSS_TRIAL_START:
        snprintf(buf, cap, "TRIAL PHASE_START of trial %d missing (its messages are there)",
                 l->trial);
        break;
    case HRL_LOSS_TRIAL_END:
        snprintf(buf, cap, "TRIAL PHASE_END of trial %d missing (a later trial follows it)",
                 l->trial);
        break;
    case HRL_LOSS_TRIAL_ALL:
        if (l->first == l->last)
            snprintf(buf, cap, "trial %" PRId64 " missing: not one message of it", l->first);
        else
            snprintf(buf, cap, "trials %" PRId64 "-%" PRId64 " missing: not one message of them",
                     l->first, l->last);
        break;
    }
}

static const char *result_word(int r, int ended)
{
    if (!ended) return "no END";
    switch (r) {
    case HRL_TRIAL_T_RESULT_SUCCESS: return "success";
    case HRL_TRIAL_T_RESULT_FALL: return "fall";
    case HRL_TRIAL_T_RESULT_TIMEOUT: return "timeout";
    case HRL_TRIAL_T_RESULT_ABORT: return "abort";
    default: return "none";
    }
}

static void utc(int64_t us, char *buf, size_t cap)
{
    time_t s = (time_t)(us / 1000000);
    struct tm tm;
    if (us < 0 || !gmtime_r(&s, &tm)) {
        snprintf(buf, cap, "?");
        return;
    }
    size_t n = strftime(buf, cap, "%Y-%m-%d %H:%M:%S", &tm);
    snprintf(buf + n, cap - n, ".%03d UTC", (int)(us % 1000000 / 1000));
}

void hrl_info_print(const hrl_info_t *in, const char *source, int64_t file_bytes, FILE *out)
{
    char a[64], b[64];
    utc(in->first_us, a, sizeof a);
    utc(in->last_us, b, sizeof b);
    fprintf(out, "file:      %s (%" PRId64 " bytes)\n", source, file_bytes);
    fprintf(out, "duration:  %.3f s (%s to %s)\n", rel_s(in, in->last_us), a, b);
    fprintf(out, "messages:  %ld\n", in->events);
    if (in->stride > 1)
        fprintf(out, "states:    one ROBOT_STATE in %" PRId64 " ticks logged (as hrl-train's "
                     "--log-every); that is no loss\n", in->stride);
    fprintf(out, "channels:  %zu\n", in->nch);
    fprintf(out, "  %-18s %-18s %10s %10s %12s\n", "channel", "type", "messages", "rate[Hz]",
            "bytes");
    for (size_t i = 0; i < in->nch; i++) {
        const hrl_info_channel_t *c = &in->ch[i];
        char rate[32] = "-";
        if (c->msgs > 1 && c->last_us > c->first_us)
            snprintf(rate, sizeof rate, "%.1f",
                     (double)(c->msgs - 1) / ((double)(c->last_us - c->first_us) * 1e-6));
        fprintf(out, "  %-18s %-18s %10ld %10s %12" PRId64 "\n", c->name,
                hrl_msg_type_name(c->type), c->msgs, rate, c->bytes);
    }
    int count[5] = {0}, open = 0;
    for (size_t i = 0; i < in->ntr; i++) {
        if (!in->tr[i].end_seen) open++;
        else if (in->tr[i].result >= 0 && in->tr[i].result <= 4) count[in->tr[i].result]++;
    }
    fprintf(out, "trials:    %zu (%d success, %d fall, %d timeout, %d abort, %d other, %d without "
                 "an END)\n",
            in->ntr, count[HRL_TRIAL_T_RESULT_SUCCESS], count[HRL_TRIAL_T_RESULT_FALL],
            count[HRL_TRIAL_T_RESULT_TIMEOUT], count[HRL_TRIAL_T_RESULT_ABORT],
            count[HRL_TRIAL_T_RESULT_NONE], open);
    if (in->ntr)
        fprintf(out, "  %7s %10s %12s %-8s %9s %8s %12s\n", "trial", "start[s]", "duration[s]",
                "result", "sub-goals", "states", "lost_states");
    for (size_t i = 0; i < in->ntr; i++) {
        const hrl_info_trial_t *t = &in->tr[i];
        char dur[32] = "-", sg[16] = "-";
        if (t->end_seen) {
            snprintf(dur, sizeof dur, "%.3f", t->duration);
            snprintf(sg, sizeof sg, "%d", t->n_subgoals);
        }
        fprintf(out, "  %7d %10.3f %12s %-8s %9s %8ld %12" PRId64 "\n", t->trial,
                rel_s(in, t->first_us), dur, result_word(t->result, t->end_seen), sg, t->states,
                t->missing);
    }
    int64_t gaps = 0, missing = 0, trial_msgs = 0;
    for (size_t i = 0; i < in->nloss; i++) {
        if (in->loss[i].kind == HRL_LOSS_STATES) {
            gaps++;
            missing += (in->loss[i].last - in->loss[i].first) / in->loss[i].stride + 1;
        } else {
            trial_msgs++;
        }
    }
    if (!in->nloss)
        fprintf(out, "lost:      none (no gap in the ROBOT_STATE ticks of a trial, no TRIAL "
                     "message missing)\n");
    else
        fprintf(out, "lost:      %" PRId64 " gaps in ROBOT_STATE ticks (%" PRId64 " states), %"
                     PRId64 " missing TRIAL messages or trials\n",
                gaps, missing, trial_msgs);
    for (size_t i = 0; i < in->nloss; i++) {
        char line[256];
        hrl_loss_describe(&in->loss[i], line, sizeof line);
        fprintf(out, "  %s; seen at event %ld (%.3f s)\n", line, in->loss[i].event,
                rel_s(in, in->loss[i].ts_us));
    }
    if (in->ntr && !in->tr[in->ntr - 1].end_seen)
        fprintf(out, "note:      the log ends inside trial %d (no END yet)\n",
                in->tr[in->ntr - 1].trial);
    if (in->oom) fprintf(out, "out of memory: this report is incomplete\n");
}

void hrl_trial_filter_init(hrl_trial_filter_t *f, int32_t trial)
{
    memset(f, 0, sizeof *f);
    f->trial = trial;
}

int hrl_trial_filter(hrl_trial_filter_t *f, const char *channel, const void *data, int len)
{
    if (!strcmp(channel, "LCM_SELF_TEST")) return 0;
    hrl_msg_type_t type = hrl_msg_type_of(data, len);
    int32_t trial;
    int keep;
    if (hrl_msg_stamp(type, data, len, NULL, NULL, &trial)) {
        keep = trial == f->trial;
        if (keep) {
            f->entered = 1;
            /* trial_t's phase follows utime, tick and trial (the layout hrl_msg_stamp reads) */
            if (type == HRL_MSG_TRIAL && len > 28 &&
                ((const uint8_t *)data)[28] == (uint8_t)HRL_TRIAL_T_PHASE_END)
                f->ended = 1;
        } else if (trial > f->trial && f->entered) {
            f->left = 1;
        }
    } else {
        keep = f->entered && !f->ended && !f->left;
    }
    f->kept += keep;
    return keep;
}
