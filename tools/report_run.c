/* The run accumulator of hrl-report (see report_run.h): trial results and one kept trial trace. */
#include "tools/report_run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/lcm_safe.h"
#include "hrl_lower_event_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"

void hrl_report_init(hrl_report_t *r, int32_t want_trial)
{
    memset(r, 0, sizeof *r);
    r->want_trial = want_trial > 0 ? want_trial : 0;
}

static void trace_free(hrl_report_trace_t *t)
{
    free(t->s);
    free(t->sg);
    free(t->ev);
    memset(t, 0, sizeof *t);
}

void hrl_report_free(hrl_report_t *r)
{
    free(r->trials);
    trace_free(&r->cur);
    trace_free(&r->kept);
    trace_free(&r->first_ok);
    trace_free(&r->last_ok);
    memset(r, 0, sizeof *r);
}

/* Grows *p (elements of size sz) to hold one more; 0 or -1. */
static int grow(void **p, size_t *cap, size_t n, size_t sz)
{
    if (n < *cap) return 0;
    size_t nc = *cap ? *cap * 2 : 256;
    void *q = realloc(*p, nc * sz);
    if (!q) return -1;
    *p = q;
    *cap = nc;
    return 0;
}

static void trace_reset(hrl_report_trace_t *t, int32_t trial)
{
    t->trial = trial;
    t->result = HRL_TRIAL_T_RESULT_NONE;
    t->ended = t->truncated = 0;
    t->n = t->nsg = t->nev = 0;
}

static int is_success(const hrl_report_trace_t *t)
{
    return t->trial > 0 && t->result == HRL_TRIAL_T_RESULT_SUCCESS;
}

/* *dst becomes a copy of *src (its buffers reused); -1 when out of memory (dst emptied). */
static int trace_copy(hrl_report_trace_t *dst, const hrl_report_trace_t *src)
{
    hrl_report_trace_t d = *dst;
    if (src->n > d.cap) {
        void *q = realloc(d.s, src->n * sizeof *d.s);
        if (!q) return trace_free(dst), -1;
        d.s = q;
        d.cap = src->n;
    }
    if (src->nsg > d.capsg) {
        void *q = realloc(d.sg, src->nsg * sizeof *d.sg);
        if (!q) return *dst = d, trace_free(dst), -1;
        d.sg = q;
        d.capsg = src->nsg;
    }
    if (src->nev > d.capev) {
        void *q = realloc(d.ev, src->nev * sizeof *d.ev);
        if (!q) return *dst = d, trace_free(dst), -1;
        d.ev = q;
        d.capev = src->nev;
    }
    if (src->n) memcpy(d.s, src->s, src->n * sizeof *d.s);
    if (src->nsg) memcpy(d.sg, src->sg, src->nsg * sizeof *d.sg);
    if (src->nev) memcpy(d.ev, src->ev, src->nev * sizeof *d.ev);
    d.trial = src->trial;
    d.result = src->result;
    d.ended = src->ended;
    d.truncated = src->truncated;
    d.n = src->n;
    d.nsg = src->nsg;
    d.nev = src->nev;
    *dst = d;
    return 0;
}

/* The trial being read is complete: keep it if it is the one asked for. Swapping (not copying)
 * the two traces reuses their buffers. */
static void settle(hrl_report_t *r)
{
    hrl_report_trace_t *c = &r->cur;
    if (c->trial <= 0) return;
    if (is_success(c) && c->n) {
        if (!r->first_ok.trial && trace_copy(&r->first_ok, c)) r->oom = 1;
        if (trace_copy(&r->last_ok, c)) r->oom = 1;
    }
    int keep = r->want_trial > 0 ? c->trial == r->want_trial
                                 : (is_success(c) || !is_success(&r->kept));
    if (keep) {
        hrl_report_trace_t tmp = r->kept;
        r->kept = *c;
        *c = tmp;
    }
    trace_reset(c, 0);
}

/* Messages of a later trial start a new trace; earlier ones (late packets of a finished trial)
 * are ignored, except that `force` (a PHASE_START) begins any trial, e.g. a second run. */
static int enter(hrl_report_t *r, int32_t trial, int force)
{
    if (trial <= 0) return 0;
    if (trial == r->cur.trial) return 1;
    if (trial < r->cur.trial && !force) return 0;
    settle(r);
    trace_reset(&r->cur, trial);
    return 1;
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

/* The trial being tracked is over: its steps above its stride are its gaps. Returns them, and
 * the states missing in *missing; adds both to the run's totals. Once per trial. */
static int gap_settle(hrl_report_t *r, int64_t *missing)
{
    int gaps = 0;
    int64_t miss = 0, k = r->gap.stride;
    if (k > 0) {
        for (int i = 0; i < r->gap.nsteps; i++)
            if (r->gap.step[i].step > k) {
                gaps += (int)r->gap.step[i].count;
                miss += r->gap.step[i].count * (r->gap.step[i].step / k - 1);
            }
        if (r->gap.other_count) {
            gaps += (int)r->gap.other_count;
            miss += r->gap.other_sum / k - r->gap.other_count;
        }
    }
    r->state_gaps += gaps;
    r->states_missing += miss;
    r->gap_trials += gaps > 0;
    r->gap.nsteps = 0;
    r->gap.other_sum = r->gap.other_count = 0;
    r->gap.stride = 0;
    r->gap.ended = 1;
    if (missing) *missing = miss;
    return gaps;
}

/* The tick gap tracker follows the newest trial; a START begins any trial (as enter()'s force). */
static void gap_begin(hrl_report_t *r, int32_t trial)
{
    if (r->gap.trial > 0 && !r->gap.ended) gap_settle(r, NULL); /* a trial without its END */
    memset(&r->gap, 0, sizeof r->gap);
    r->gap.trial = trial;
    r->gap.last_tick = -1;
}

static void gap_state(hrl_report_t *r, int32_t trial, int64_t tick)
{
    if (trial <= 0 || trial < r->gap.trial) return; /* before the first trial, or a late packet */
    if (trial > r->gap.trial) gap_begin(r, trial);
    if (r->gap.ended) return;
    if (r->gap.last_tick >= 0 && tick > r->gap.last_tick) {
        int64_t d = tick - r->gap.last_tick;
        r->gap.stride = gcd64(r->gap.stride, d);
        int i = 0;
        while (i < r->gap.nsteps && r->gap.step[i].step != d) i++;
        if (i < r->gap.nsteps) {
            r->gap.step[i].count++;
        } else if (i < (int)(sizeof r->gap.step / sizeof r->gap.step[0])) {
            r->gap.step[i].step = d;
            r->gap.step[i].count = 1;
            r->gap.nsteps++;
        } else {
            r->gap.other_sum += d;
            r->gap.other_count++;
        }
    }
    if (tick > r->gap.last_tick) r->gap.last_tick = tick;
}

static void add_state(hrl_report_t *r, const hrl_robot_state_t *m)
{
    gap_state(r, m->trial, m->tick);
    hrl_report_trace_t *t = &r->cur;
    if (!enter(r, m->trial, 0) || t->ended) return;
    if (t->n >= HRL_REPORT_MAX_SAMPLES) {
        t->truncated = 1;
        return;
    }
    if (grow((void **)&t->s, &t->cap, t->n, sizeof *t->s)) {
        r->oom = 1;
        return;
    }
    hrl_report_sample_t *s = &t->s[t->n++];
    s->tick = m->tick;
    memcpy(s->theta, m->theta, sizeof s->theta);
    memcpy(s->theta_dot, m->theta_dot, sizeof s->theta_dot);
}

static void add_subgoal(hrl_report_t *r, const hrl_subgoal_t *m)
{
    hrl_report_trace_t *t = &r->cur;
    if (!enter(r, m->trial, 0)) return;
    if (grow((void **)&t->sg, &t->capsg, t->nsg, sizeof *t->sg)) {
        r->oom = 1;
        return;
    }
    hrl_report_subgoal_t *g = &t->sg[t->nsg++];
    g->tick = m->tick;
    /* a later sub-goal follows the lower-level event that ended the one before; a planner that
     * leaves the tick at 0 would otherwise draw every switch at the trial's start */
    if (m->step > 0 && t->nev && g->tick < t->ev[t->nev - 1].tick) g->tick = t->ev[t->nev - 1].tick;
    g->step = m->step;
    g->cell = m->cell;
    memcpy(g->posture, m->posture, sizeof g->posture);
    g->is_final = m->is_final;
}

static void add_event(hrl_report_t *r, const hrl_lower_event_t *m)
{
    hrl_report_trace_t *t = &r->cur;
    if (!enter(r, m->trial, 0)) return;
    if (grow((void **)&t->ev, &t->capev, t->nev, sizeof *t->ev)) {
        r->oom = 1;
        return;
    }
    t->ev[t->nev++] = (hrl_report_event_t){m->tick, m->step, m->kind};
}

static void add_trial(hrl_report_t *r, const hrl_trial_t *m)
{
    if (m->phase == HRL_TRIAL_T_PHASE_START) {
        enter(r, m->trial, 1);
        if (m->trial > 0 && m->trial != r->gap.trial) gap_begin(r, m->trial);
        return;
    }
    if (m->phase != HRL_TRIAL_T_PHASE_END) return;
    if (grow((void **)&r->trials, &r->cap, r->ntrials, sizeof *r->trials)) {
        r->oom = 1;
        return;
    }
    r->trials[r->ntrials++] = (hrl_report_trial_t){m->trial,      m->result,
                                                   m->tick,       m->duration,
                                                   m->perf_index, m->successes,
                                                   m->n_subgoals, 0, 0};
    if (m->trial == r->gap.trial && !r->gap.ended) {
        int64_t missing;
        r->trials[r->ntrials - 1].state_gaps = gap_settle(r, &missing);
        r->trials[r->ntrials - 1].states_missing = missing;
    }
    hrl_report_trace_t *t = &r->cur;
    if (m->trial == t->trial) {
        t->result = m->result;
        t->ended = 1;
        /* states the plant sent past the end, before the END reached the log */
        while (t->n > 0 && t->s[t->n - 1].tick > m->tick) t->n--;
    }
}

int hrl_report_add(hrl_report_t *r, const void *data, int len)
{
    hrl_msg_type_t type = hrl_msg_type_of(data, len);
    int bad = 0;
    switch (type) {
    case HRL_MSG_UNKNOWN: r->unknown++; return HRL_MSG_UNKNOWN;
    case HRL_MSG_ROBOT_STATE: {
        hrl_robot_state_t m;
        if ((bad = hrl_robot_state_t_decode(data, 0, len, &m) < 0)) break;
        add_state(r, &m);
        hrl_robot_state_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_SUBGOAL: {
        hrl_subgoal_t m;
        if ((bad = hrl_subgoal_t_decode(data, 0, len, &m) < 0)) break;
        add_subgoal(r, &m);
        hrl_subgoal_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_LOWER_EVENT: {
        hrl_lower_event_t m;
        if ((bad = hrl_lower_event_t_decode(data, 0, len, &m) < 0)) break;
        add_event(r, &m);
        hrl_lower_event_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_TRIAL: {
        hrl_trial_t m;
        memset(&m, 0, sizeof m);
        /* lcm-gen's decode allocates whatever n_cells claims before reading it, and leaves it on
         * failure: the claim is checked against the payload first */
        if (!hrl_trial_lengths_ok(data, len)) {
            bad = 1;
            break;
        }
        if ((bad = hrl_trial_t_decode(data, 0, len, &m) < 0)) {
            free(m.cells);
            break;
        }
        add_trial(r, &m);
        hrl_trial_t_decode_cleanup(&m);
        break;
    }
    default: {
        /* the other types are not used here, but a payload that does not decode is still counted */
        char row[4096];
        bad = hrl_msg_csv_row(type, data, len, row, sizeof row) == -1;
        break;
    }
    }
    if (bad) {
        r->undecodable++;
        return -2;
    }
    r->count[type]++;
    return type;
}

const hrl_report_trace_t *hrl_report_finish(hrl_report_t *r)
{
    if (r->gap.trial > 0 && !r->gap.ended) gap_settle(r, NULL);
    settle(r);
    return &r->kept;
}

double hrl_report_standup_s(const hrl_report_trace_t *t)
{
    if (!t->n) return 0;
    double end = t->s[t->n - 1].tick * 1e-3;
    if (t->result == HRL_TRIAL_T_RESULT_SUCCESS && t->nsg)
        end = fmin(end, t->sg[t->nsg - 1].tick * 1e-3 + 2.0);
    return end > 0 ? end : 1e-3;
}

size_t hrl_report_blocks(const hrl_report_t *r, int block, hrl_report_block_t *out, size_t max)
{
    if (block < 1) block = 1;
    size_t nb = (r->ntrials + (size_t)block - 1) / (size_t)block;
    for (size_t b = 0; b < nb && b < max; b++) {
        size_t i0 = b * (size_t)block, i1 = i0 + (size_t)block;
        if (i1 > r->ntrials) i1 = r->ntrials;
        double sum = 0;
        int ok = 0;
        for (size_t i = i0; i < i1; i++) {
            sum += r->trials[i].n_subgoals;
            ok += r->trials[i].result == HRL_TRIAL_T_RESULT_SUCCESS;
        }
        int n = (int)(i1 - i0);
        out[b] = (hrl_report_block_t){r->trials[i0].trial, r->trials[i1 - 1].trial, n, sum / n,
                                      (double)ok / n};
    }
    return nb;
}

void hrl_report_stick(const hrl_robot_t *robot, const double theta[3], double x_offset,
                      hrl_report_stick_t *out)
{
    hrl_pose_t p;
    hrl_kin_pose(robot, theta, &p);
    double c[4][2];
    hrl_kin_foot_corners(robot, theta[0], c);
    double lift = hrl_kin_ankle_height(robot, theta);
    for (int i = 0; i < 5; i++) {
        out->foot[i][0] = c[i % 4][0] + x_offset;
        out->foot[i][1] = c[i % 4][1] + lift;
    }
    const double *chain[4] = {p.ankle, p.knee, p.hip, p.head};
    for (int i = 0; i < 4; i++) {
        out->chain[i][0] = chain[i][0] + x_offset;
        out->chain[i][1] = chain[i][1] + lift;
    }
}

size_t hrl_report_frame_indices(const hrl_report_trace_t *t, size_t n, size_t *idx)
{
    return hrl_report_frame_indices_until(t, n, -1, idx);
}

size_t hrl_report_frame_indices_until(const hrl_report_trace_t *t, size_t n, int64_t until_tick,
                                      size_t *idx)
{
    if (t->n == 0 || n == 0) return 0;
    size_t last = t->n - 1;
    while (until_tick >= 0 && last > 0 && t->s[last].tick > until_tick) last--;
    if (n == 1 || last == 0) {
        idx[0] = last;
        return 1;
    }
    int64_t t0 = t->s[0].tick, t1 = t->s[last].tick;
    size_t k = 0, j = 0;
    for (size_t i = 0; i < n; i++) {
        int64_t target = t0 + (int64_t)((double)(t1 - t0) * (double)i / (double)(n - 1) + 0.5);
        while (j + 1 <= last && t->s[j].tick < target) j++;
        if (k == 0 || idx[k - 1] != j) idx[k++] = j;
    }
    return k;
}
