/* The upper level's trial logic: sub-goal choice and the Q(lambda) update on each lower event. */
#include "learn/node/planner_node.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "learn/serial.h"

int hrl_planner_init(hrl_planner_t *pl, hrl_cfg_t *cfg, uint64_t seed)
{
    memset(pl, 0, sizeof *pl);
    if (hrl_trial_params_from_config(&pl->tp, cfg) < 0) return -1;
    if (hrl_robot_from_config(&pl->robot, cfg) < 0) return -1;
    pl->pp.max_trials = pl->tp.max_trials;
    pl->pp.successes_to_stop = pl->tp.successes_to_stop;
    const double start_deg[3] = {pl->robot.lying[0] / HRL_DEG, pl->robot.lying[1] / HRL_DEG,
                                 pl->robot.lying[2] / HRL_DEG};
    double s[3];
    int n = hrl_cfg_doubles(cfg, "planner", "start_deg", s, 3, start_deg, 3);
    if (n != 3 && !hrl_cfg_error(cfg)) hrl_cfg_fail(cfg, "[planner] start_deg needs 3 values");
    for (int i = 0; i < 3; i++) pl->pp.start_theta[i] = s[i] * HRL_DEG;
    pl->pp.wait_operator = hrl_cfg_bool(cfg, "planner", "wait_operator", false);
    pl->pp.no_revisit = hrl_cfg_bool(cfg, "upper", "no_revisit", true);
    static const char *const moves[] = {"free", "no_backward", "forward", NULL};
    pl->pp.moves = hrl_cfg_choice(cfg, "upper", "moves", moves, HRL_MOVES_FREE);
    pl->pp.beta_max = hrl_cfg_double(cfg, "upper", "beta_max", 0.0, 0.0, 1e6);
    double oc[16];
    pl->pp.n_oracle = hrl_cfg_doubles(cfg, "planner", "oracle", oc, 16, NULL, 0);
    for (int i = 0; i < pl->pp.n_oracle; i++) pl->pp.oracle[i] = (int)oc[i];
    if (hrl_cfg_error(cfg)) return -1;
    if (pl->tp.variant != HRL_VARIANT_PLAIN) {
        hrl_ql_params_t qp;
        if (hrl_ql_params_from_config(&qp, cfg) < 0) return -1;
        int want = pl->tp.variant == HRL_VARIANT_TWO_JOINT ? 3 : 2;
        if (qp.dims != want) {
            hrl_cfg_fail(cfg, "[upper] dims = %d but [run] variant needs %d", qp.dims, want);
            return -1;
        }
        pl->ql = hrl_ql_new(&qp, seed * 0x9e3779b97f4a7c15ULL + 0x5550504552ULL);
        if (!pl->ql) {
            hrl_cfg_fail(cfg, "[upper]: the grid's ranges are not whole numbers of steps");
            return -1;
        }
        pl->ndim = qp.dims;
        if (hrl_ql_cells(pl->ql) > (int)sizeof pl->visited) {
            hrl_cfg_fail(cfg, "[upper]: the grid has %d cells, at most %d are supported",
                         hrl_ql_cells(pl->ql), (int)sizeof pl->visited);
            return -1;
        }
    } else {
        pl->ndim = 2;
    }
    pl->phase = HRL_PN_IDLE;
    return 0;
}

void hrl_planner_free(hrl_planner_t *pl)
{
    free(pl->snap);
    pl->snap = NULL;
    hrl_ql_free(pl->ql);
    pl->ql = NULL;
}

/* The Boltzmann choice (7), or the oracle's cell for step T when one is configured and legal. */
static int choose(hrl_planner_t *pl, int T)
{
    const unsigned char *forbid = pl->pp.no_revisit ? pl->visited : NULL;
    unsigned char only[256];
    if (pl->pp.moves != HRL_MOVES_FREE) {
        /* the cells back toward lying (and with `forward` the level ones, but on the lowest theta_m
         * row) are forbidden as well; theta_m is the first coordinate. When that leaves nothing,
         * revisits are allowed again, but never such a move. */
        double here[3], there[3];
        int acts[HRL_QL_MAX_ACTIONS], next[HRL_QL_MAX_ACTIONS];
        int k = hrl_ql_actions(pl->ql, pl->cell, acts, next), left = 0;
        hrl_ql_posture(pl->ql, pl->cell, here);
        const double eps = 1e-9;
        int level_ok = pl->pp.moves == HRL_MOVES_NO_BACKWARD ||
                       here[0] < hrl_ql_params(pl->ql)->lo[0] + eps;
        for (int c = 0; c < hrl_ql_cells(pl->ql); c++) {
            hrl_ql_posture(pl->ql, c, there);
            only[c] = there[0] > here[0] + eps || (!level_ok && there[0] > here[0] - eps);
        }
        for (int i = 0; i < k; i++) left += !only[next[i]] && !(forbid && forbid[next[i]]);
        for (int c = 0; left > 0 && forbid && c < hrl_ql_cells(pl->ql); c++) only[c] |= forbid[c];
        forbid = only;
    }
    if (T < pl->pp.n_oracle) {
        int want = pl->pp.oracle[T];
        for (int c = 0; c < (int)sizeof only; c++) only[c] = c != want;
        forbid = only;
    }
    double beta = hrl_ql_beta(pl->ql, T);
    if (pl->pp.beta_max > 0.0 && beta > pl->pp.beta_max) beta = pl->pp.beta_max;
    return hrl_ql_choose_beta(pl->ql, pl->cell, beta, forbid, &pl->action);
}

/* Trials that count for the run's measures: an aborted one keeps its number (every trial number is
 * used once, so a repeated TRIAL start is recognisably a repeat) but does not count. */
static long counted(const hrl_planner_t *pl) { return (long)pl->trial - pl->aborted; }

static void make_subgoal(hrl_planner_t *pl, int cell, int action, int is_final, hrl_subgoal_t *sg)
{
    memset(sg, 0, sizeof *sg);
    sg->utime = pl->ev_utime;
    sg->tick = pl->ev_tick;
    sg->trial = pl->trial;
    sg->step = pl->reached;
    sg->cell = cell;
    sg->action = action;
    sg->is_final = (int8_t)is_final;
    if (pl->ql) {
        double X[3] = {0, 0, 0};
        hrl_ql_posture(pl->ql, cell, X);
        for (int i = 0; i < 3; i++) sg->posture[i] = X[i];
    } /* plain: the upright goal, all zero */
}

static void start_trial(hrl_planner_t *pl, hrl_planner_out_t *out)
{
    pl->trial++;
    pl->phase = HRL_PN_RUNNING;
    pl->ev_tick = 0; /* the first sub-goal belongs to tick 0 */
    pl->reached = 0;
    pl->final_reached = 0;
    pl->n_cells = 0;
    hrl_trial_t *t = &out->start;
    memset(t, 0, sizeof *t);
    t->trial = pl->trial;
    t->phase = HRL_TRIAL_T_PHASE_START;
    for (int i = 0; i < 3; i++) t->start_theta[i] = pl->pp.start_theta[i];
    t->successes = pl->successes;
    out->has_start = 1;

    if (pl->ql) {
        hrl_ql_begin_trial(pl->ql);
        pl->cell = hrl_ql_start_cell(pl->ql);
        memset(pl->visited, 0, sizeof pl->visited);
        pl->visited[pl->cell] = 1;
        pl->next = choose(pl, 0);
        make_subgoal(pl, pl->next, pl->action, pl->next == hrl_ql_goal_cell(pl->ql), &out->subgoal);
        pl->cells[pl->n_cells++] = pl->next;
    } else {
        pl->cell = pl->next = -1;
        make_subgoal(pl, 0, -1, 1, &out->subgoal);
    }
    out->has_subgoal = 1;
}

void hrl_planner_begin(hrl_planner_t *pl, hrl_planner_out_t *out)
{
    memset(out, 0, sizeof *out);
    if (pl->phase != HRL_PN_IDLE) return;
    if (counted(pl) >= pl->pp.max_trials || pl->successes >= pl->pp.successes_to_stop) {
        pl->phase = HRL_PN_DONE; /* resumed from a finished run */
        memset(&out->done, 0, sizeof out->done);
        out->done.trial = pl->trial;
        out->done.phase = HRL_TRIAL_T_PHASE_DONE;
        out->done.successes = pl->successes;
        out->has_done = 1;
        return;
    }
    if (!pl->pp.wait_operator) start_trial(pl, out);
}

static void snapshot(hrl_planner_t *pl, hrl_planner_out_t *out)
{
    free(pl->snap);
    pl->snap = NULL;
    pl->snap_len = 0;
    FILE *f = open_memstream(&pl->snap, &pl->snap_len);
    if (f) {
        int rc = hrl_planner_save(pl, f);
        fclose(f);
        if (rc < 0) {
            free(pl->snap);
            pl->snap = NULL;
            pl->snap_len = 0;
        }
    }
    out->snapshot = pl->snap;
    out->snapshot_len = pl->snap_len;
}

static void end_trial(hrl_planner_t *pl, const hrl_lower_event_t *ev, int result,
                      hrl_planner_out_t *out)
{
    if (pl->ql && result != HRL_TRIAL_T_RESULT_ABORT) hrl_ql_end_trial(pl->ql, pl->reached);
    if (result == HRL_TRIAL_T_RESULT_ABORT) pl->aborted++;
    if (result == HRL_TRIAL_T_RESULT_SUCCESS) {
        pl->successes++;
        pl->sum_subgoals_success += pl->reached;
        if (pl->successes == pl->pp.successes_to_stop) pl->trial_of_10th = counted(pl);
    }
    pl->sim_time += ev ? ev->t_trial : 0.0;
    pl->last_result = (int8_t)result;
    hrl_trial_t *t = &out->end;
    memset(t, 0, sizeof *t);
    t->utime = ev ? ev->utime : 0;
    t->tick = ev ? ev->tick : 0;
    t->trial = pl->trial;
    t->phase = HRL_TRIAL_T_PHASE_END;
    t->result = (int8_t)result;
    t->duration = ev ? ev->t_trial : 0.0;
    t->perf_index = ev ? ev->perf_index : 0.0;
    t->successes = pl->successes;
    t->n_subgoals = pl->reached;
    t->n_cells = pl->n_cells;
    t->cells = pl->cells;
    out->has_end = 1;
    pl->phase = HRL_PN_IDLE;
    snapshot(pl, out);

    if (counted(pl) >= pl->pp.max_trials || pl->successes >= pl->pp.successes_to_stop) {
        pl->phase = HRL_PN_DONE;
        memset(&out->done, 0, sizeof out->done);
        out->done.utime = t->utime;
        out->done.trial = pl->trial;
        out->done.phase = HRL_TRIAL_T_PHASE_DONE;
        out->done.successes = pl->successes;
        out->has_done = 1;
        return;
    }
    if (!pl->pp.wait_operator) start_trial(pl, out);
}

void hrl_planner_on_event(hrl_planner_t *pl, const hrl_lower_event_t *ev, hrl_planner_out_t *out)
{
    memset(out, 0, sizeof *out);
    if (pl->phase != HRL_PN_RUNNING || ev->trial != pl->trial) return;
    pl->ev_utime = ev->utime;
    pl->ev_tick = ev->tick;
    double L = hrl_robot_total_length(&pl->robot);
    switch (ev->kind) {
    case HRL_LOWER_EVENT_T_KIND_REACHED:
        if (ev->step != pl->reached) return; /* a duplicate */
        pl->reached++;
        if (!pl->ql) return;
        if (pl->next == hrl_ql_goal_cell(pl->ql)) {
            /* the upright goal: its update waits for the outcome (stood up, or fell after it);
             * the lower level holds the same goal meanwhile */
            pl->final_reached = 1;
            make_subgoal(pl, pl->next, pl->action, 1, &out->subgoal);
            out->has_subgoal = 1;
            return;
        }
        hrl_ql_update(pl->ql, pl->cell, pl->action,
                      hrl_ql_reward(pl->ql, HRL_EV_SUBGOAL, ev->head_height, L), pl->next);
        pl->cell = pl->next;
        pl->visited[pl->cell] = 1;
        pl->next = choose(pl, pl->reached);
        if (pl->next < 0) { /* nowhere to go: cannot happen on a grid of two or more points */
            end_trial(pl, ev, HRL_TRIAL_T_RESULT_ABORT, out);
            return;
        }
        if (pl->n_cells < HRL_PN_MAX_CELLS) pl->cells[pl->n_cells++] = pl->next;
        make_subgoal(pl, pl->next, pl->action, pl->next == hrl_ql_goal_cell(pl->ql), &out->subgoal);
        out->has_subgoal = 1;
        return;
    case HRL_LOWER_EVENT_T_KIND_STOOD:
        if (pl->ql)
            hrl_ql_update(pl->ql, pl->cell, pl->action,
                          hrl_ql_reward(pl->ql, HRL_EV_GOAL | HRL_EV_STOOD_UP, ev->head_height, L),
                          -1);
        end_trial(pl, ev, HRL_TRIAL_T_RESULT_SUCCESS, out);
        return;
    case HRL_LOWER_EVENT_T_KIND_FALL:
    case HRL_LOWER_EVENT_T_KIND_TIMEOUT:
        if (pl->ql)
            hrl_ql_update(pl->ql, pl->cell, pl->action,
                          hrl_ql_reward(pl->ql, pl->final_reached ? HRL_EV_GOAL : HRL_EV_FAIL,
                                        ev->head_height, L),
                          -1);
        end_trial(pl, ev,
                  ev->kind == HRL_LOWER_EVENT_T_KIND_FALL ? HRL_TRIAL_T_RESULT_FALL
                                                          : HRL_TRIAL_T_RESULT_TIMEOUT,
                  out);
        return;
    default:
        end_trial(pl, ev, HRL_TRIAL_T_RESULT_ABORT, out);
        return;
    }
}

void hrl_planner_on_operator(hrl_planner_t *pl, const hrl_operator_t *op, hrl_planner_out_t *out)
{
    memset(out, 0, sizeof *out);
    int gate = hrl_op_gate_check(&pl->op_gate, op);
    if (gate == HRL_OP_REPEAT) {
        pl->operator_repeats++;
        return;
    }
    if (gate == HRL_OP_STALE_CLEAR) {
        out->refused = "a CLEAR older than the latest ESTOP: the e-stop stays latched (send clear again)";
        return;
    }
    switch (op->command) {
    case HRL_OPERATOR_T_CMD_START:
    case HRL_OPERATOR_T_CMD_RESUME:
        if (pl->estop) {
            out->refused = "the e-stop is latched: no trial starts until `hrl-ctl clear`";
            return;
        }
        if (pl->phase == HRL_PN_IDLE) start_trial(pl, out);
        else if (pl->phase == HRL_PN_RUNNING) out->refused = "a trial is running already";
        else out->refused = "the run is over";
        return;
    case HRL_OPERATOR_T_CMD_CLEAR:
        pl->estop = 0;
        return;
    case HRL_OPERATOR_T_CMD_ESTOP:
        pl->estop = 1;
        /* the running trial is aborted as by STOP */
        __attribute__((fallthrough));
    case HRL_OPERATOR_T_CMD_STOP:
        if (pl->phase == HRL_PN_RUNNING) {
            int wait = pl->pp.wait_operator;
            pl->pp.wait_operator = 1; /* after a stop, the next trial waits for the operator */
            end_trial(pl, NULL, HRL_TRIAL_T_RESULT_ABORT, out);
            pl->pp.wait_operator = wait;
        }
        return;
    default:
        return;
    }
}

#define PN_MAGIC "HRLU" /* "HRLP" is the plain learner's */
#define PN_VERSION 2 /* 2: aborted trials */

int hrl_planner_save(const hrl_planner_t *pl, FILE *f)
{
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_wbuf_i32(&w, pl->tp.variant);
    hrl_wbuf_i32(&w, pl->trial);
    hrl_wbuf_i32(&w, pl->successes);
    hrl_wbuf_i32(&w, pl->trial_of_10th);
    hrl_wbuf_i32(&w, pl->aborted);
    hrl_wbuf_f64(&w, pl->sim_time);
    hrl_wbuf_f64(&w, pl->sum_subgoals_success);
    int rc = hrl_ser_write_block(f, PN_MAGIC, PN_VERSION, &w);
    hrl_wbuf_free(&w);
    if (rc < 0) return -1;
    return pl->ql ? hrl_ql_save(pl->ql, f) : 0;
}

int hrl_planner_load(hrl_planner_t *pl, FILE *f, char *err, size_t errlen)
{
    uint8_t *buf;
    size_t len;
    if (hrl_ser_read_block(f, PN_MAGIC, PN_VERSION, &buf, &len, err, errlen) < 0) return -1;
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, buf, len);
    int variant = hrl_rbuf_i32(&r);
    int32_t trial = hrl_rbuf_i32(&r), successes = hrl_rbuf_i32(&r), t10 = hrl_rbuf_i32(&r);
    int32_t aborted = hrl_rbuf_i32(&r);
    double sim_time = hrl_rbuf_f64(&r), sum_sg = hrl_rbuf_f64(&r);
    int bad = r.err || r.pos != len, nonfinite = r.bad[0] != 0;
    free(buf);
    if (bad || nonfinite) {
        snprintf(err, errlen, "planner checkpoint: %s header",
                 bad ? "truncated or overlong" : "non-finite value in its");
        return -1;
    }
    if (variant != pl->tp.variant) {
        snprintf(err, errlen, "planner checkpoint is of variant %d, config says %d", variant,
                 pl->tp.variant);
        return -1;
    }
    if (pl->ql) {
        hrl_ql_t *q = hrl_ql_load(f, err, errlen);
        if (!q) return -1;
        if (hrl_ser_expect_end(f, "planner", err, errlen) < 0) {
            hrl_ql_free(q);
            return -1;
        }
        hrl_ql_free(pl->ql);
        pl->ql = q;
    } else if (hrl_ser_expect_end(f, "planner", err, errlen) < 0) {
        return -1;
    }
    pl->trial = trial;
    pl->successes = successes;
    pl->trial_of_10th = t10;
    pl->aborted = aborted;
    pl->sim_time = sim_time;
    pl->sum_subgoals_success = sum_sg;
    pl->phase = HRL_PN_IDLE;
    return 0;
}

int hrl_planner_write_summary(const hrl_planner_t *pl, FILE *f, unsigned long long seed,
                              double wall_s)
{
    static const char *const variants[] = {"two_joint", "one_joint", "plain"};
    fprintf(f, "[summary]\n");
    fprintf(f, "variant = %s\n", variants[pl->tp.variant]);
    fprintf(f, "seed = %llu\n", seed);
    fprintf(f, "trials = %ld\n", counted(pl));
    fprintf(f, "aborted = %d\n", pl->aborted);
    fprintf(f, "successes = %d\n", pl->successes);
    if (pl->trial_of_10th > 0)
        fprintf(f, "trials_to_10th_success = %d\n", pl->trial_of_10th);
    else
        fprintf(f, "trials_to_10th_success =\n");
    fprintf(f, "simulated_s = %.3f\n", pl->sim_time);
    if (pl->successes > 0)
        fprintf(f, "subgoals_per_success = %.3f\n", pl->sum_subgoals_success / pl->successes);
    else
        fprintf(f, "subgoals_per_success =\n");
    fprintf(f, "wall_s = %.3f\n", wall_s);
    return ferror(f) ? -1 : 0;
}

void hrl_planner_progress(const hrl_planner_t *pl, double wall_s, char *buf, size_t n)
{
    static const char *const results[] = {"-", "success", "fall", "time-out", "abort"};
    double rate = wall_s > 0 ? counted(pl) / wall_s : 0;
    long left = pl->pp.max_trials - counted(pl);
    int r = pl->last_result >= 0 && pl->last_result <= 4 ? pl->last_result : 0;
    char eta[32] = "ETA      -";
    if (rate > 0) snprintf(eta, sizeof eta, "ETA <= %4.0f s", left / rate);
    snprintf(buf, n, "trial %5d  successes %2d/%d  last %-8s  sim %6.0f s  %5.2f trials/s  %s",
             (int)counted(pl), pl->successes, pl->pp.successes_to_stop, results[r], pl->sim_time, rate,
             eta);
}

void hrl_planner_trials_header(FILE *f)
{
    fprintf(f, "trial,result,duration_s,perf_index_ms,n_subgoals,successes,cells\n");
}

void hrl_planner_trials_line(const hrl_trial_t *end, FILE *f)
{
    static const char *const results[] = {"none", "success", "fall", "timeout", "abort"};
    int r = end->result >= 0 && end->result <= 4 ? end->result : 0;
    fprintf(f, "%d,%s,%.17g,%.17g,%d,%d,", end->trial, results[r], end->duration, end->perf_index,
            end->n_subgoals, end->successes);
    for (int i = 0; i < end->n_cells; i++) fprintf(f, "%s%d", i ? " " : "", end->cells[i]);
    fputc('\n', f);
}

void hrl_planner_new_run(hrl_planner_t *pl)
{
    pl->trial = 0;
    pl->successes = 0;
    pl->trial_of_10th = 0;
    pl->aborted = 0;
    pl->sim_time = 0.0;
    pl->sum_subgoals_success = 0.0;
    pl->phase = HRL_PN_IDLE;
}

int hrl_planner_ckpt_trial(FILE *f)
{
    /* the header's second field, after the variant */
    int64_t t = hrl_ser_peek_i32(f, PN_MAGIC, PN_VERSION, 1);
    return t < 0 ? -1 : (int)t;
}
