/* hrl-report's output files and plots (see report_out.h). */
#include "tools/report_out.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "hrl_lower_event_t.h"
#include "hrl_trial_t.h"

#define MAX_CHANNELS 128
#define ROW_CAP 65536

typedef struct {
    char *channel;
    FILE *f;             /* NULL for a channel of unknown type */
    hrl_msg_type_t type; /* of its first message */
    long msgs, rows, bad;
} chan_t;

struct hrl_report_csv {
    char *dir;
    int every;
    int nch;
    int write_failed;
    char failed_name[4400];
    chan_t ch[MAX_CHANNELS];
    long other_channels; /* messages on channels past MAX_CHANNELS */
    char row[ROW_CAP];
};

static int mkdir_p(const char *dir)
{
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s", dir) >= (int)sizeof tmp) return errno = ENAMETOOLONG, -1;
    for (char *p = tmp + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            if (mkdir(tmp, 0777) && errno != EEXIST) return -1;
            *p = '/';
        }
    if (mkdir(tmp, 0777) && errno != EEXIST) return -1;
    struct stat st;
    if (stat(tmp, &st) || !S_ISDIR(st.st_mode)) return errno = ENOTDIR, -1;
    return 0;
}

static FILE *open_in(const char *dir, const char *name, char *path, size_t cap)
{
    snprintf(path, cap, "%s/%s", dir, name);
    return fopen(path, "w");
}

hrl_report_csv_t *hrl_report_csv_open(const char *dir, int every, char *err, size_t cap)
{
    if (mkdir_p(dir)) {
        snprintf(err, cap, "cannot create output folder %s: %s", dir, strerror(errno));
        return NULL;
    }
    hrl_report_csv_t *c = calloc(1, sizeof *c);
    if (!c || !(c->dir = strdup(dir))) {
        free(c);
        snprintf(err, cap, "out of memory");
        return NULL;
    }
    c->every = every < 1 ? 1 : every;
    return c;
}

static chan_t *channel_entry(hrl_report_csv_t *c, const char *channel, hrl_msg_type_t type)
{
    for (int i = 0; i < c->nch; i++)
        if (!strcmp(c->ch[i].channel, channel)) return &c->ch[i];
    if (c->nch == MAX_CHANNELS) return NULL;
    chan_t *e = &c->ch[c->nch];
    if (!(e->channel = strdup(channel))) return NULL;
    c->nch++;
    e->type = type;
    if (type == HRL_MSG_UNKNOWN) return e;
    /* the file is named after the channel, with anything unusual in a name replaced */
    char name[200], path[4096];
    size_t k = 0;
    for (const char *s = channel; *s && k + 5 < sizeof name; s++)
        name[k++] = (isalnum((unsigned char)*s) || *s == '_' || *s == '-' || *s == '.') ? *s : '_';
    memcpy(name + k, ".csv", 5);
    e->f = open_in(c->dir, name, path, sizeof path);
    if (!e->f || fprintf(e->f, "%s\n", hrl_msg_csv_header(type)) < 0) {
        c->write_failed = 1;
        snprintf(c->failed_name, sizeof c->failed_name, "%s", path);
        if (e->f) fclose(e->f);
        e->f = NULL;
    }
    return e;
}

int hrl_report_csv_event(hrl_report_csv_t *c, const char *channel, const void *data, int len)
{
    hrl_msg_type_t type = hrl_msg_type_of(data, len);
    chan_t *e = channel_entry(c, channel, type);
    if (!e) {
        c->other_channels++;
        return 0;
    }
    e->msgs++;
    if (!e->f) return c->write_failed ? -1 : 0;
    if (type != e->type) { /* another type on the same channel: its rows would not fit the header */
        e->bad++;
        return 0;
    }
    int fast = type == HRL_MSG_ROBOT_STATE || type == HRL_MSG_JOINT_COMMAND;
    if (fast && (e->msgs - 1) % c->every) return 0;
    int n = hrl_msg_csv_row(type, data, len, c->row, sizeof c->row);
    if (n < 0) {
        e->bad++;
        return 0;
    }
    c->row[n] = '\n';
    if (fwrite(c->row, 1, (size_t)n + 1, e->f) != (size_t)n + 1) {
        c->write_failed = 1;
        snprintf(c->failed_name, sizeof c->failed_name, "%s/%s.csv", c->dir, e->channel);
        return -1;
    }
    e->rows++;
    return 0;
}

int hrl_report_csv_close(hrl_report_csv_t *c, FILE *summary, char *err, size_t cap)
{
    int rc = 0;
    if (summary) {
        fprintf(summary, "%-16s %-18s %10s %10s %8s\n", "channel", "type", "messages", "csv_rows",
                "bad");
        for (int i = 0; i < c->nch; i++)
            fprintf(summary, "%-16s %-18s %10ld %10ld %8ld\n", c->ch[i].channel,
                    hrl_msg_type_name(c->ch[i].type), c->ch[i].msgs, c->ch[i].rows, c->ch[i].bad);
        if (c->other_channels)
            fprintf(summary, "(%ld messages on channels past the first %d not written)\n",
                    c->other_channels, MAX_CHANNELS);
    }
    for (int i = 0; i < c->nch; i++) {
        if (c->ch[i].f && fclose(c->ch[i].f) && !c->write_failed) {
            c->write_failed = 1;
            snprintf(c->failed_name, sizeof c->failed_name, "%s/%s.csv", c->dir, c->ch[i].channel);
        }
        free(c->ch[i].channel);
    }
    if (c->write_failed) {
        snprintf(err, cap, "cannot write %s: %s", c->failed_name, strerror(errno ? errno : EIO));
        rc = -1;
    }
    free(c->dir);
    free(c);
    return rc;
}

/* ---- derived tables and plots ----------------------------------------------------------------- */

static const char *result_name(int r)
{
    switch (r) {
    case HRL_TRIAL_T_RESULT_SUCCESS: return "success";
    case HRL_TRIAL_T_RESULT_FALL: return "fall";
    case HRL_TRIAL_T_RESULT_TIMEOUT: return "timeout";
    case HRL_TRIAL_T_RESULT_ABORT: return "abort";
    default: return "none";
    }
}

static const char *event_name(int k)
{
    switch (k) {
    case HRL_LOWER_EVENT_T_KIND_REACHED: return "reached";
    case HRL_LOWER_EVENT_T_KIND_FALL: return "fall";
    case HRL_LOWER_EVENT_T_KIND_TIMEOUT: return "timeout";
    case HRL_LOWER_EVENT_T_KIND_STOOD: return "stood";
    case HRL_LOWER_EVENT_T_KIND_ABORT: return "abort";
    case HRL_LOWER_EVENT_T_KIND_NOT_READY: return "not-ready";
    default: return "event";
    }
}

typedef struct {
    const char *dir;
    char path[4096];
    char *err;
    size_t cap;
    int failed;
} files_t;

static FILE *out_open(files_t *fs, const char *name)
{
    if (fs->failed) return NULL;
    FILE *f = open_in(fs->dir, name, fs->path, sizeof fs->path);
    if (!f) {
        snprintf(fs->err, fs->cap, "cannot write %s: %s", fs->path, strerror(errno));
        fs->failed = 1;
    }
    return f;
}

static void out_close(files_t *fs, FILE *f, const char *name)
{
    if (!f) return;
    int bad = ferror(f);
    if (fclose(f) || bad) {
        if (!fs->failed)
            snprintf(fs->err, fs->cap, "cannot write %s/%s: %s", fs->dir, name,
                     strerror(errno ? errno : EIO));
        fs->failed = 1;
    }
}

static double deg(double rad) { return rad / HRL_DEG; }

void hrl_report_label_rows(hrl_report_label_t *l, size_t n, double span, double px, double char_px)
{
    enum { ROWS = 6 };
    double last_right[ROWS];
    for (int k = 0; k < ROWS; k++) last_right[k] = -1e300;
    const double per_px = span / px;
    for (size_t i = 0; i < n; i++) {
        double half = 0.5 * ((double)strlen(l[i].text) * char_px + 6) * per_px;
        int row = ROWS - 1;
        for (int k = 0; k < ROWS; k++)
            if (l[i].x - half >= last_right[k]) {
                row = k;
                break;
            }
        l[i].row = row;
        if (l[i].x + half > last_right[row]) last_right[row] = l[i].x + half;
        l[i].xd = l[i].x < half ? half : l[i].x; /* not across the left edge */
    }
}

static int run_gnuplot(const char *prog, const char *dir, char *err, size_t cap)
{
    pid_t pid = fork();
    if (pid < 0) {
        snprintf(err, cap, "fork: %s", strerror(errno));
        return -1;
    }
    if (pid == 0) {
        if (chdir(dir)) _exit(126);
        execlp(prog, prog, "plots.gp", (char *)NULL);
        _exit(127);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) {
            snprintf(err, cap, "waitpid: %s", strerror(errno));
            return -1;
        }
    if (WIFEXITED(st) && WEXITSTATUS(st) == 0) return 0;
    if (WIFEXITED(st) && WEXITSTATUS(st) == 127)
        snprintf(err, cap, "cannot run '%s' (install gnuplot-nox, or use --no-plots)", prog);
    else
        snprintf(err, cap, "%s failed on %s/plots.gp (status %d)", prog, dir,
                 WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st));
    return -1;
}

int hrl_report_write_derived(const hrl_report_t *r, const hrl_report_trace_t *kept,
                             const hrl_robot_t *robot, const char *dir,
                             const hrl_report_plot_opts_t *opts, char *err, size_t cap)
{
    files_t fs = {dir, {0}, err, cap, 0};
    if (mkdir_p(dir)) {
        snprintf(err, cap, "cannot create output folder %s: %s", dir, strerror(errno));
        return -1;
    }
    FILE *f = out_open(&fs, "trials.csv");
    if (f) {
        fprintf(f, "trial,result,success,perf_index[m*s],duration[s],n_subgoals,successes,"
                   "state_gaps,states_missing\n");
        for (size_t i = 0; i < r->ntrials; i++) {
            const hrl_report_trial_t *t = &r->trials[i];
            fprintf(f, "%d,%s,%d,%.9g,%.9g,%d,%d,%d,%lld\n", t->trial, result_name(t->result),
                    t->result == HRL_TRIAL_T_RESULT_SUCCESS, t->perf_index, t->duration,
                    t->n_subgoals, t->successes, t->state_gaps, (long long)t->states_missing);
        }
    }
    out_close(&fs, f, "trials.csv");

    int block = opts->block < 1 ? 1 : opts->block;
    size_t nb = hrl_report_blocks(r, block, NULL, 0);
    hrl_report_block_t *bl = nb ? calloc(nb, sizeof *bl) : NULL;
    if (nb && !bl) return snprintf(err, cap, "out of memory"), -1;
    hrl_report_blocks(r, block, bl, nb);
    f = out_open(&fs, "subgoal_blocks.csv");
    if (f) {
        fprintf(f, "first_trial,last_trial,trials,mid_trial,mean_subgoals,success_rate\n");
        for (size_t b = 0; b < nb; b++)
            fprintf(f, "%d,%d,%d,%.1f,%.9g,%.9g\n", bl[b].first_trial, bl[b].last_trial, bl[b].n,
                    0.5 * (bl[b].first_trial + bl[b].last_trial), bl[b].mean_subgoals,
                    bl[b].success_rate);
    }
    out_close(&fs, f, "subgoal_blocks.csv");
    free(bl);
    /* sub-goals per trial as a centred moving mean: one bar per trial is a grey block at 1000 */
    const int win = HRL_REPORT_MA_TRIALS;
    f = out_open(&fs, "subgoals_avg.csv");
    if (f) {
        fprintf(f, "trial,mean_subgoals_%d,success_rate_%d\n", win, win);
        for (size_t i = 0; i < r->ntrials; i++) {
            size_t lo = i >= (size_t)win / 2 ? i - (size_t)win / 2 : 0, hi = i + (size_t)win / 2;
            if (hi >= r->ntrials) hi = r->ntrials - 1;
            double sum = 0, ok = 0;
            for (size_t j = lo; j <= hi; j++) {
                sum += r->trials[j].n_subgoals;
                ok += r->trials[j].result == HRL_TRIAL_T_RESULT_SUCCESS;
            }
            fprintf(f, "%d,%.6g,%.6g\n", r->trials[i].trial, sum / (double)(hi - lo + 1),
                    ok / (double)(hi - lo + 1));
        }
    }
    out_close(&fs, f, "subgoals_avg.csv");

    /* the chosen trial: joint angles in degrees (as the paper plots them), time from its start */
    const int have_trace = kept && kept->n > 0;
    double t_end = have_trace ? kept->s[kept->n - 1].tick * 1e-3 : 0;
    f = out_open(&fs, "trace.csv");
    if (f) {
        fprintf(f, "t[s],tick,theta0[deg],theta1[deg],theta2[deg],theta_dot0[deg/s],"
                   "theta_dot1[deg/s],theta_dot2[deg/s]\n");
        for (size_t i = 0; have_trace && i < kept->n; i++) {
            const hrl_report_sample_t *s = &kept->s[i];
            fprintf(f, "%.3f,%lld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", s->tick * 1e-3,
                    (long long)s->tick, deg(s->theta[0]), deg(s->theta[1]), deg(s->theta[2]),
                    deg(s->theta_dot[0]), deg(s->theta_dot[1]), deg(s->theta_dot[2]));
        }
    }
    out_close(&fs, f, "trace.csv");
    f = out_open(&fs, "trace_subgoals.csv");
    if (f) {
        fprintf(f, "t[s],step,cell,is_final,theta_m[deg],theta0[deg],theta1[deg],theta2[deg]\n");
        for (size_t i = 0; kept && i <= kept->nsg && kept->nsg; i++) {
            /* a last row at the trial's end carries the final target to the right edge */
            const hrl_report_subgoal_t *g = &kept->sg[i < kept->nsg ? i : kept->nsg - 1];
            double th[3];
            hrl_kin_theta_from_posture(robot, g->posture, th);
            double t = i < kept->nsg ? g->tick * 1e-3 : fmax(t_end, g->tick * 1e-3);
            fprintf(f, "%.3f,%d,%d,%d,%.6g,%.6g,%.6g,%.6g\n", t, g->step, g->cell, g->is_final,
                    deg(g->posture[0]), deg(th[0]), deg(th[1]), deg(th[2]));
        }
    }
    out_close(&fs, f, "trace_subgoals.csv");
    f = out_open(&fs, "trace_events.csv");
    if (f) {
        fprintf(f, "t[s],step,kind\n");
        for (size_t i = 0; kept && i < kept->nev; i++)
            fprintf(f, "%.3f,%d,%s\n", kept->ev[i].tick * 1e-3, kept->ev[i].step,
                    event_name(kept->ev[i].kind));
    }
    out_close(&fs, f, "trace_events.csv");

    /* stick figures: the motion on top, the sub-goal postures in a row below */
    const double L = hrl_robot_total_length(robot), dx = 1.1 * L, row2 = -(L + 0.35);
    int nframes = opts->frames < 1 ? 1 : opts->frames;
    size_t *idx = calloc((size_t)nframes, sizeof *idx);
    if (!idx) return snprintf(err, cap, "out of memory"), -1;
    /* A success holds the upright goal for 2 (T + 1) s after reaching it (the last SUBGOAL, the
     * goal held): the strip shows the motion up to 0.5 s past that, not the hold. */
    int64_t until = -1;
    if (have_trace && kept->result == HRL_TRIAL_T_RESULT_SUCCESS && kept->nsg)
        until = kept->sg[kept->nsg - 1].tick + 500;
    size_t nf = have_trace ? hrl_report_frame_indices_until(kept, (size_t)nframes, until, idx) : 0;
    /* the posture row: each sub-goal once (the goal held after reaching it repeats the goal) */
    size_t nsg = 0, *gi = kept && kept->nsg ? calloc(kept->nsg, sizeof *gi) : NULL;
    if (kept && kept->nsg && !gi) return free(idx), snprintf(err, cap, "out of memory"), -1;
    for (size_t i = 0; kept && i < kept->nsg; i++)
        if (i == 0 || kept->sg[i].cell != kept->sg[i - 1].cell) gi[nsg++] = i;
    f = out_open(&fs, "standup.dat");
    if (f) {
        /* index 0: bodies, 1: feet, 2: heads; the sub-goal postures follow as 3, 4, 5 */
        for (int set = 0; set < 6; set++) {
            int sub = set >= 3;
            size_t count = sub ? nsg : nf;
            fprintf(f, "# %s %s\n", sub ? "subgoal" : "motion",
                    (const char *[]){"body", "foot", "head"}[set % 3]);
            for (size_t i = 0; i < count; i++) {
                double th[3];
                if (sub) hrl_kin_theta_from_posture(robot, kept->sg[gi[i]].posture, th);
                else memcpy(th, kept->s[idx[i]].theta, sizeof th);
                hrl_report_stick_t st;
                hrl_report_stick(robot, th, (double)i * dx, &st);
                double dz = sub ? row2 : 0;
                if (set % 3 == 0)
                    for (int k = 0; k < 4; k++)
                        fprintf(f, "%.5f %.5f\n", st.chain[k][0], st.chain[k][1] + dz);
                else if (set % 3 == 1)
                    for (int k = 0; k < 5; k++)
                        fprintf(f, "%.5f %.5f\n", st.foot[k][0], st.foot[k][1] + dz);
                else
                    fprintf(f, "%.5f %.5f\n", st.chain[3][0], st.chain[3][1] + dz);
                fprintf(f, "\n");
            }
            if (count == 0) fprintf(f, "nan nan\n"); /* keeps the data set's index in place */
            fprintf(f, "\n\n");
        }
    }
    out_close(&fs, f, "standup.dat");

    f = out_open(&fs, "plots.gp");
    if (f) {
        fprintf(f, "# Written by hrl-report; run `gnuplot plots.gp` in this folder to redraw.\n"
                   "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { TERM = 'pngcairo' } "
                   "else { TERM = 'png' }\n"
                   "set datafile separator ','\nset grid\nset key outside right top\n");
        if (r->ntrials) {
            fprintf(f, "eval sprintf('set terminal %%s size 1000,500', TERM)\n"
                       "set output 'learning_curve.png'\n"
                       "set title 'Learning curve (%zu trials, successes filled)'\n"
                       "set xlabel 'trial'\nset ylabel 'performance index (m s)'\n"
                       "plot 'trials.csv' skip 1 using 1:4 with linespoints pt 6 lc rgb '#4060a0' "
                       "title 'trial', \\\n"
                       "     '' skip 1 using 1:($3 == 1 ? $4 : 1/0) with points pt 7 ps 1.3 "
                       "lc rgb '#c03020' title 'success'\n",
                    r->ntrials);
            fprintf(f, "set output 'subgoals.png'\n"
                       "set title 'Sub-goals reached per trial: moving mean (%d trials), block mean "
                       "(%d)'\nset key inside left top opaque box\nset offsets 0, 0, 0.4, 0\n"
                       "set xlabel 'trial'\nset ylabel 'sub-goals reached'\nset yrange [0:*]\n"
                       "plot 'subgoals_avg.csv' skip 1 using 1:2 with lines lw 2 "
                       "lc rgb '#4060a0' title 'moving mean, %d trials', \\\n"
                       "     'subgoal_blocks.csv' skip 1 using 4:5 with linespoints lw 2 pt 7 "
                       "lc rgb '#c03020' title 'mean per %d', \\\n"
                       "     'trials.csv' skip 1 using 1:($3 == 1 ? $6 : 1/0) with points pt 9 "
                       "ps 1.2 lc rgb '#208020' title 'a success (its sub-goals)'\n"
                       "set yrange [*:*]\nset offsets 0, 0, 0, 0\nset key outside right top\n",
                    win, block, win, block);
        }
        if (have_trace) {
            const char *res = result_name(kept->result);
            fprintf(f, "unset grid\nset key off\n"
                       "eval sprintf('set terminal %%s size 1800,560', TERM)\n"
                       "set output 'standup.png'\n"
                       "set title 'Trial %d (%s): the motion (top) and its sub-goal postures "
                       "(bottom)'\n"
                       "set datafile separator whitespace\nset size ratio -1\n"
                       "unset xlabel\nunset ylabel\nunset xtics\nunset ytics\n",
                    kept->trial, res);
            for (size_t i = 0; i < nf; i++)
                fprintf(f, "set label 't = %.2f s' at %.4f,%.4f center font ',10'\n",
                        kept->s[idx[i]].tick * 1e-3, i * dx + 0.3 * L, L + 0.1);
            for (size_t i = 0; i < nsg; i++)
                fprintf(f, "set label 'sub-goal %d%s' at %.4f,%.4f center font ',10'\n",
                        kept->sg[gi[i]].step, kept->sg[gi[i]].is_final ? " (final)" : "",
                        i * dx + 0.3 * L, row2 + L + 0.1);
            double xmax = (double)(nf > nsg ? nf : nsg) * dx;
            fprintf(f, "set xrange [%.3f:%.3f]\nset yrange [%.3f:%.3f]\n", -0.25 * L, xmax,
                    nsg ? row2 - 0.05 : -0.05, L + 0.2);
            fprintf(f, "set arrow 1 from %.3f,0 to %.3f,0 nohead lc rgb '#806040' lw 2\n",
                    -0.25 * L, xmax);
            if (nsg)
                fprintf(f, "set arrow 2 from %.3f,%.3f to %.3f,%.3f nohead lc rgb '#806040' "
                           "lw 2\n",
                        -0.25 * L, row2, xmax, row2);
            fprintf(f, "plot 'standup.dat' index 0 with lines lw 3 lc rgb '#303030', \\\n"
                       "     '' index 1 with lines lw 2 lc rgb '#606060', \\\n"
                       "     '' index 2 with points pt 7 ps 2 lc rgb '#c03020'");
            if (nsg)
                fprintf(f, ", \\\n     '' index 3 with lines lw 3 lc rgb '#3060c0', \\\n"
                           "     '' index 4 with lines lw 2 lc rgb '#6080c0', \\\n"
                           "     '' index 5 with points pt 7 ps 2 lc rgb '#3060c0'");
            fprintf(f, "\nunset label\nunset arrow\nset size noratio\nset xtics\nset ytics\n"
                       "set xrange [*:*]\nset yrange [*:*]\nset grid\nset key outside right top\n"
                       "set datafile separator ','\n");

            /* the stand-up, not the whole trial: a success holds the goal for 2 (T + 1) s after
             * its last sub-goal, so the window ends 2 s after the last switch */
            double t_win = hrl_report_standup_s(kept);
            fprintf(f, "eval sprintf('set terminal %%s size 1200,560', TERM)\n"
                       "set output 'joints.png'\n"
                       "set title 'Trial %d (%s): joint angles, %s'\n"
                       "set xlabel 'time in trial (s)'\nset ylabel 'angle (deg)'\n"
                       "set xrange [0:%.3f]\nset yrange [-180:180]\nset ytics 45\n",
                    kept->trial, res,
                    t_win < t_end - 1e-6 ? "the stand-up (held until the trial ends)"
                                         : "the whole trial",
                    t_win);
            hrl_report_label_t *lab = calloc(kept->nsg + kept->nev + 1, sizeof *lab);
            if (!lab) return free(idx), free(gi), snprintf(err, cap, "out of memory"), -1;
            size_t nl = 0;
            for (size_t i = 0; i < kept->nsg; i++) {
                lab[nl] = (hrl_report_label_t){.x = kept->sg[i].tick * 1e-3, .bottom = 0};
                snprintf(lab[nl].text, sizeof lab[nl].text, "sg %d%s", kept->sg[i].step,
                         kept->sg[i].is_final ? " (final)" : "");
                nl++;
            }
            size_t nsgl = nl;
            for (size_t i = 0; i < kept->nev; i++) {
                lab[nl] = (hrl_report_label_t){.x = kept->ev[i].tick * 1e-3, .bottom = 1};
                snprintf(lab[nl].text, sizeof lab[nl].text, "%s", event_name(kept->ev[i].kind));
                nl++;
            }
            /* 850 px of plot at about 6 px a character (font 9): rows so that none overlap */
            hrl_report_label_rows(lab, nsgl, t_win, 850, 6.5);
            hrl_report_label_rows(lab + nsgl, nl - nsgl, t_win, 850, 6.5);
            int a = 1;
            for (size_t i = 0; i < kept->nsg; i++) {
                double x = kept->sg[i].tick * 1e-3;
                if (x > t_win) continue;
                fprintf(f, "set arrow %d from %.3f, graph 0 to %.3f, graph 1 nohead dt 2 lw 1.5 "
                           "lc rgb '#707070'\n", a, x, x);
                a++;
            }
            for (size_t i = 0; i < nl; i++) {
                if (lab[i].x > t_win) continue;
                double y = lab[i].bottom ? 0.03 + 0.05 * lab[i].row : 0.96 - 0.05 * lab[i].row;
                fprintf(f, "set label %d '%s' at %.4f, graph %.3f center font ',9' tc rgb '%s' "
                           "front\n",
                        a++, lab[i].text, lab[i].xd, y, lab[i].bottom ? "#c03020" : "#303030");
            }
            free(lab);
            fprintf(f, "plot 'trace.csv' skip 1 using 1:3 with lines lw 2 lc rgb '#208020' "
                       "title 'theta0 pitch', \\\n"
                       "     '' skip 1 using 1:4 with lines lw 2 lc rgb '#c03020' "
                       "title 'theta1 hip', \\\n"
                       "     '' skip 1 using 1:5 with lines lw 2 lc rgb '#3060c0' "
                       "title 'theta2 knee'");
            if (nsg)
                fprintf(f, ", \\\n     'trace_subgoals.csv' skip 1 using 1:6 with steps dt 2 "
                           "lw 2 lc rgb '#208020' title 'theta0 of sub-goal', \\\n"
                           "     '' skip 1 using 1:7 with steps dt 2 lw 2 lc rgb '#c03020' "
                           "title 'hip sub-goal', \\\n"
                           "     '' skip 1 using 1:8 with steps dt 2 lw 2 lc rgb '#3060c0' "
                           "title 'knee sub-goal'");
            fprintf(f, "\nunset label\nunset arrow\nset xrange [*:*]\nset yrange [*:*]\n"
                       "set ytics autofreq\n");
        }
    }
    out_close(&fs, f, "plots.gp");
    free(idx);
    free(gi);
    if (fs.failed) return -1;
    if (opts->gnuplot && (r->ntrials || have_trace))
        return run_gnuplot(opts->gnuplot, dir, err, cap);
    return 0;
}
