/* Q(lambda) over the coarse posture grid: the grid arithmetic (cells, neighbour actions), Peng and
 * Williams' two-step update as the paper writes it (1)-(6), Boltzmann selection (7), M(T). */
#include "learn/qlambda.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "learn/serial.h"

#define QL_MAGIC "HRLQ"
#define QL_VERSION 1

struct hrl_ql {
    hrl_ql_params_t p;
    int n[HRL_QL_MAX_DIMS];      /* grid points per coordinate */
    int stride[HRL_QL_MAX_DIMS];
    int ncells, nact;            /* nact = 3^dims action codes per cell */
    double *Q, *e;               /* [ncells][nact]; entries of invalid actions stay 0 */
    long hist[HRL_QL_MAX_STEPS + 1]; /* finished trials by their length in steps (capped) */
    long trials;
    hrl_rng_t rng;
};

void hrl_ql_params_default(hrl_ql_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->dims = 3;
    p->lo[0] = 0.0, p->hi[0] = 90.0 * HRL_DEG, p->step[0] = 30.0 * HRL_DEG;
    p->lo[1] = -150.0 * HRL_DEG, p->hi[1] = 0.0, p->step[1] = 50.0 * HRL_DEG;
    p->lo[2] = 0.0, p->hi[2] = 25.0 * HRL_DEG, p->step[2] = 25.0 * HRL_DEG;
    p->gamma = 0.5;
    p->lambda = 0.9;
    p->alpha_q = 0.1;
    p->beta_scale = 0.2;
    p->q_init = 0.0;
    p->use_rsub = 1;
    p->start[0] = 90.0 * HRL_DEG; /* lying; the other coordinates 0 */
}

int hrl_ql_params_from_config(hrl_ql_params_t *p, hrl_cfg_t *cfg)
{
    const char *s = "upper";
    hrl_ql_params_default(p);
    p->dims = (int)hrl_cfg_int(cfg, s, "dims", 3, 2, 3);
    p->gamma = hrl_cfg_double(cfg, s, "gamma", p->gamma, 0.0, 1.0);
    p->lambda = hrl_cfg_double(cfg, s, "lambda", p->lambda, 0.0, 1.0);
    p->alpha_q = hrl_cfg_double(cfg, s, "alpha_q", p->alpha_q, 0.0, 1.0);
    p->beta_scale = hrl_cfg_double(cfg, s, "beta_scale", p->beta_scale, 0.0, 1e6);
    p->q_init = hrl_cfg_double(cfg, s, "q_init", p->q_init, -1e6, 1e6);
    p->use_rsub = hrl_cfg_bool(cfg, s, "rsub", true);
    static const char *const nm[3] = {"theta_m", "theta1", "theta2"};
    static const double def[3][3] = {{0, 90, 30}, {-150, 0, 50}, {0, 25, 25}};
    char k[3][32];
    for (int d = 0; d < 3; d++) { /* theta2's keys are read (and ignored) with dims = 2 too */
        snprintf(k[0], sizeof k[0], "%s_min", nm[d]);
        snprintf(k[1], sizeof k[1], "%s_max", nm[d]);
        snprintf(k[2], sizeof k[2], "%s_step", nm[d]);
        p->lo[d] = hrl_cfg_deg(cfg, s, k[0], def[d][0], -360, 360);
        p->hi[d] = hrl_cfg_deg(cfg, s, k[1], def[d][1], -360, 360);
        p->step[d] = hrl_cfg_deg(cfg, s, k[2], def[d][2], 0.01, 720);
    }
    if (p->dims == 2) p->lo[2] = p->hi[2] = p->step[2] = 0.0;
    return hrl_cfg_error(cfg) ? -1 : 0;
}

static int grid_setup(hrl_ql_t *q)
{
    const hrl_ql_params_t *p = &q->p;
    if (p->dims < 2 || p->dims > 3) return -1;
    if (!(p->gamma >= 0 && p->gamma <= 1 && p->lambda >= 0 && p->lambda <= 1)) return -1;
    long cells = 1;
    q->nact = 1;
    for (int d = 0; d < p->dims; d++) {
        if (!(p->step[d] > 0) || !(p->hi[d] >= p->lo[d])) return -1;
        double k = (p->hi[d] - p->lo[d]) / p->step[d];
        if (fabs(k - floor(k + 0.5)) > 1e-6 || k > 1000) return -1; /* whole steps only */
        q->n[d] = (int)floor(k + 0.5) + 1;
        q->stride[d] = (int)cells;
        cells *= q->n[d];
        q->nact *= 3;
    }
    if (cells > 1000000) return -1;
    q->ncells = (int)cells;
    return 0;
}

static hrl_ql_t *alloc_ql(const hrl_ql_params_t *p)
{
    if (!p) return NULL;
    hrl_ql_t *q = calloc(1, sizeof *q);
    if (!q) return NULL;
    q->p = *p;
    if (grid_setup(q) < 0) {
        free(q);
        return NULL;
    }
    size_t n = (size_t)q->ncells * q->nact;
    q->Q = calloc(n, sizeof(double));
    q->e = calloc(n, sizeof(double));
    if (!q->Q || !q->e) {
        hrl_ql_free(q);
        return NULL;
    }
    return q;
}

hrl_ql_t *hrl_ql_new(const hrl_ql_params_t *p, uint64_t seed)
{
    hrl_ql_t *q = alloc_ql(p);
    if (!q) return NULL;
    hrl_rng_seed(&q->rng, seed);
    for (int c = 0; c < q->ncells; c++)
        for (int a = 0; a < q->nact; a++)
            if (hrl_ql_apply(q, c, a) >= 0) q->Q[(size_t)c * q->nact + a] = p->q_init;
    return q;
}

void hrl_ql_free(hrl_ql_t *q)
{
    if (!q) return;
    free(q->Q);
    free(q->e);
    free(q);
}

const hrl_ql_params_t *hrl_ql_params(const hrl_ql_t *q) { return &q->p; }
int hrl_ql_cells(const hrl_ql_t *q) { return q->ncells; }
int hrl_ql_dims(const hrl_ql_t *q) { return q->p.dims; }

static void coords(const hrl_ql_t *q, int cell, int *i)
{
    for (int d = 0; d < q->p.dims; d++) i[d] = (cell / q->stride[d]) % q->n[d];
}

void hrl_ql_posture(const hrl_ql_t *q, int cell, double *X)
{
    int i[HRL_QL_MAX_DIMS];
    coords(q, cell, i);
    for (int d = 0; d < q->p.dims; d++) X[d] = q->p.lo[d] + i[d] * q->p.step[d];
}

int hrl_ql_cell_of(const hrl_ql_t *q, const double *X)
{
    int cell = 0;
    for (int d = 0; d < q->p.dims; d++) {
        double k = floor((X[d] - q->p.lo[d]) / q->p.step[d] + 0.5);
        int i = k < 0 ? 0 : k > q->n[d] - 1 ? q->n[d] - 1 : (int)k;
        cell += i * q->stride[d];
    }
    return cell;
}

int hrl_ql_start_cell(const hrl_ql_t *q) { return hrl_ql_cell_of(q, q->p.start); }
int hrl_ql_goal_cell(const hrl_ql_t *q) { return hrl_ql_cell_of(q, q->p.goal); }

void hrl_ql_action_offsets(const hrl_ql_t *q, int a, int *off)
{
    for (int d = 0; d < q->p.dims; d++) {
        off[d] = a % 3 - 1;
        a /= 3;
    }
}

int hrl_ql_apply(const hrl_ql_t *q, int cell, int a)
{
    if (cell < 0 || cell >= q->ncells || a < 0 || a >= q->nact) return -1;
    int i[HRL_QL_MAX_DIMS], off[HRL_QL_MAX_DIMS], moved = 0, next = 0;
    coords(q, cell, i);
    hrl_ql_action_offsets(q, a, off);
    for (int d = 0; d < q->p.dims; d++) {
        int j = i[d] + off[d];
        if (j < 0 || j >= q->n[d]) return -1;
        moved |= off[d] != 0;
        next += j * q->stride[d];
    }
    return moved ? next : -1;
}

int hrl_ql_actions(const hrl_ql_t *q, int cell, int *actions, int *next_cells)
{
    int k = 0;
    for (int a = 0; a < q->nact; a++) {
        int nc = hrl_ql_apply(q, cell, a);
        if (nc < 0) continue;
        if (actions) actions[k] = a;
        if (next_cells) next_cells[k] = nc;
        k++;
    }
    return k;
}

void hrl_ql_begin_trial(hrl_ql_t *q)
{
    memset(q->e, 0, sizeof(double) * (size_t)q->ncells * q->nact);
}

double hrl_ql_Q(const hrl_ql_t *q, int cell, int a) { return q->Q[(size_t)cell * q->nact + a]; }
double hrl_ql_trace(const hrl_ql_t *q, int cell, int a)
{
    return q->e[(size_t)cell * q->nact + a];
}
void hrl_ql_set_Q(hrl_ql_t *q, int cell, int a, double v)
{
    if (hrl_ql_apply(q, cell, a) >= 0) q->Q[(size_t)cell * q->nact + a] = v;
}

int hrl_ql_greedy(const hrl_ql_t *q, int cell)
{
    int best = -1;
    double bv = -INFINITY;
    for (int a = 0; a < q->nact; a++) {
        if (hrl_ql_apply(q, cell, a) < 0) continue;
        double v = hrl_ql_Q(q, cell, a);
        if (v > bv) bv = v, best = a;
    }
    return best;
}

double hrl_ql_V(const hrl_ql_t *q, int cell)
{
    int a = hrl_ql_greedy(q, cell);
    return a < 0 ? 0.0 : hrl_ql_Q(q, cell, a);
}

long hrl_ql_M(const hrl_ql_t *q, int T)
{
    if (T < 0) T = 0;
    if (T > HRL_QL_MAX_STEPS) T = HRL_QL_MAX_STEPS;
    long m = 0;
    for (int s = T; s <= HRL_QL_MAX_STEPS; s++) m += q->hist[s];
    return m;
}

long hrl_ql_trials(const hrl_ql_t *q) { return q->trials; }
double hrl_ql_beta(const hrl_ql_t *q, int T) { return q->p.beta_scale * (double)hrl_ql_M(q, T); }

/* P(a | cell) of (7) among the moves whose target is not marked in forbid (NULL: none; all marked:
 * all allowed, as if none were), shifted by the best allowed Q: shifted by the best of all, a
 * forbidden move far ahead at a large beta would round every allowed weight to 0. Forbidden moves
 * get 0. Writes the actions, their target cells (next may be NULL) and p; returns how many. */
static int masked_probs(const hrl_ql_t *q, int cell, double beta, const unsigned char *forbid,
                        int *actions, int *next, double *p)
{
    int nx[HRL_QL_MAX_ACTIONS];
    int k = hrl_ql_actions(q, cell, actions, nx);
    if (k == 0) return 0;
    int allowed[HRL_QL_MAX_ACTIONS], n_allowed = 0;
    for (int i = 0; i < k; i++) n_allowed += allowed[i] = !forbid || !forbid[nx[i]];
    if (n_allowed == 0)
        for (int i = 0; i < k; i++) allowed[i] = 1;
    double qmax = -INFINITY, s = 0.0;
    for (int i = 0; i < k; i++)
        if (allowed[i] && hrl_ql_Q(q, cell, actions[i]) > qmax) qmax = hrl_ql_Q(q, cell, actions[i]);
    for (int i = 0; i < k; i++) {
        p[i] = allowed[i] ? exp(beta * (hrl_ql_Q(q, cell, actions[i]) - qmax)) : 0.0;
        s += p[i];
    }
    for (int i = 0; i < k; i++) p[i] /= s; /* s >= 1: the best allowed move weighs exp(0) */
    if (next)
        for (int i = 0; i < k; i++) next[i] = nx[i];
    return k;
}

int hrl_ql_probs(const hrl_ql_t *q, int cell, double beta, int *actions, double *p)
{
    return masked_probs(q, cell, beta, NULL, actions, NULL, p);
}

int hrl_ql_choose(hrl_ql_t *q, int cell, int T, int *action)
{
    return hrl_ql_choose_masked(q, cell, T, NULL, action);
}

int hrl_ql_choose_masked(hrl_ql_t *q, int cell, int T, const unsigned char *forbid, int *action)
{
    return hrl_ql_choose_beta(q, cell, hrl_ql_beta(q, T), forbid, action);
}

int hrl_ql_choose_beta(hrl_ql_t *q, int cell, double beta, const unsigned char *forbid, int *action)
{
    int acts[HRL_QL_MAX_ACTIONS], next[HRL_QL_MAX_ACTIONS];
    double p[HRL_QL_MAX_ACTIONS];
    int k = masked_probs(q, cell, beta, forbid, acts, next, p);
    if (k == 0) {
        if (action) *action = -1;
        return -1;
    }
    double u = hrl_rng_uniform(&q->rng), c = 0.0;
    int pick = -1;
    for (int i = 0; i < k; i++) {
        c += p[i];
        if (p[i] > 0.0) pick = i; /* the last allowed one takes what rounding leaves */
        if (u < c && p[i] > 0.0) break;
    }
    if (pick < 0) pick = k - 1;
    if (action) *action = acts[pick];
    return next[pick];
}

void hrl_ql_update(hrl_ql_t *q, int cell, int a, double R, int next_cell)
{
    if (hrl_ql_apply(q, cell, a) < 0) return;
    const hrl_ql_params_t *p = &q->p;
    double Vn = next_cell < 0 ? 0.0 : hrl_ql_V(q, next_cell);
    double delta = R + p->gamma * Vn - hrl_ql_V(q, cell);             /* (1) */
    double delta2 = R + p->gamma * Vn - hrl_ql_Q(q, cell, a);         /* (4) */
    const size_t n = (size_t)q->ncells * q->nact;
    const double gl = p->gamma * p->lambda;
    for (size_t i = 0; i < n; i++) {
        q->e[i] *= gl;                                                 /* (2) */
        q->Q[i] += p->alpha_q * q->e[i] * delta;                       /* (3) */
    }
    size_t j = (size_t)cell * q->nact + a;
    q->Q[j] += p->alpha_q * delta2;                                    /* (5) */
    q->e[j] += 1.0;                                                    /* (6) */
}

void hrl_ql_end_trial(hrl_ql_t *q, int steps)
{
    if (steps < 0) steps = 0;
    if (steps > HRL_QL_MAX_STEPS) steps = HRL_QL_MAX_STEPS;
    q->hist[steps]++;
    q->trials++;
}

double hrl_ql_reward(const hrl_ql_t *q, int events, double Y, double L)
{
    return hrl_reward_upper(events, Y, L, q->p.use_rsub);
}

int hrl_ql_save(const hrl_ql_t *q, FILE *f)
{
    const hrl_ql_params_t *p = &q->p;
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_ser_at(&w.at, -1, "Q(lambda)", "parameters");
    hrl_wbuf_i32(&w, p->dims);
    hrl_wbuf_f64s(&w, p->lo, HRL_QL_MAX_DIMS);
    hrl_wbuf_f64s(&w, p->hi, HRL_QL_MAX_DIMS);
    hrl_wbuf_f64s(&w, p->step, HRL_QL_MAX_DIMS);
    hrl_wbuf_f64(&w, p->gamma);
    hrl_wbuf_f64(&w, p->lambda);
    hrl_wbuf_f64(&w, p->alpha_q);
    hrl_wbuf_f64(&w, p->beta_scale);
    hrl_wbuf_i32(&w, p->use_rsub);
    hrl_wbuf_f64s(&w, p->start, HRL_QL_MAX_DIMS);
    hrl_wbuf_f64s(&w, p->goal, HRL_QL_MAX_DIMS);
    hrl_wbuf_i32(&w, q->ncells);
    hrl_wbuf_i32(&w, q->nact);
    size_t n = (size_t)q->ncells * q->nact;
    w.at.field = "Q values";
    hrl_wbuf_f64s(&w, q->Q, n);
    w.at.field = "traces";
    hrl_wbuf_f64s(&w, q->e, n);
    w.at.field = "RNG";
    for (int s = 0; s <= HRL_QL_MAX_STEPS; s++) hrl_wbuf_i64(&w, q->hist[s]);
    hrl_wbuf_i64(&w, q->trials);
    hrl_wbuf_rng(&w, &q->rng);
    int rc = hrl_ser_write_block(f, QL_MAGIC, QL_VERSION, &w);
    hrl_wbuf_free(&w);
    return rc;
}

hrl_ql_t *hrl_ql_load(FILE *f, char *err, size_t errlen)
{
    uint8_t *buf;
    size_t len;
    if (hrl_ser_read_block(f, QL_MAGIC, QL_VERSION, &buf, &len, err, errlen) != 0) return NULL;
    hrl_rbuf_t r;
    hrl_rbuf_init(&r, buf, len);
    hrl_ql_params_t p;
    memset(&p, 0, sizeof p);
    hrl_ser_at(&r.at, -1, "Q(lambda)", "parameters");
    p.dims = hrl_rbuf_i32(&r);
    hrl_rbuf_f64s(&r, p.lo, HRL_QL_MAX_DIMS);
    hrl_rbuf_f64s(&r, p.hi, HRL_QL_MAX_DIMS);
    hrl_rbuf_f64s(&r, p.step, HRL_QL_MAX_DIMS);
    p.gamma = hrl_rbuf_f64(&r);
    p.lambda = hrl_rbuf_f64(&r);
    p.alpha_q = hrl_rbuf_f64(&r);
    p.beta_scale = hrl_rbuf_f64(&r);
    p.use_rsub = hrl_rbuf_i32(&r);
    hrl_rbuf_f64s(&r, p.start, HRL_QL_MAX_DIMS);
    hrl_rbuf_f64s(&r, p.goal, HRL_QL_MAX_DIMS);
    int ncells = hrl_rbuf_i32(&r), nact = hrl_rbuf_i32(&r);
    /* Q and the traces are stored whole: the grid must fit in what is left before it is allocated */
    int fits = ncells > 0 && nact > 0 &&
               (uint64_t)ncells * (uint64_t)nact * 16u <= hrl_rbuf_left(&r);
    hrl_ql_t *q = r.err || r.bad[0] || !fits ? NULL : alloc_ql(&p);
    if (!q || q->ncells != ncells || q->nact != nact) {
        if (r.bad[0])
            snprintf(err, errlen, "Q(lambda) checkpoint refused: non-finite value in %s", r.bad);
        else
            snprintf(err, errlen, "Q(lambda) checkpoint damaged (grid)");
        hrl_ql_free(q);
        free(buf);
        return NULL;
    }
    size_t n = (size_t)ncells * nact;
    r.at.field = "Q values";
    hrl_rbuf_f64s(&r, q->Q, n);
    r.at.field = "traces";
    hrl_rbuf_f64s(&r, q->e, n);
    r.at.field = "RNG";
    for (int s = 0; s <= HRL_QL_MAX_STEPS; s++) q->hist[s] = (long)hrl_rbuf_i64(&r);
    q->trials = (long)hrl_rbuf_i64(&r);
    hrl_rbuf_rng(&r, &q->rng);
    if (r.err || r.pos != len) {
        snprintf(err, errlen, "Q(lambda) checkpoint damaged (length, or a flag not 0/1)");
        hrl_ql_free(q);
        q = NULL;
    } else if (r.bad[0]) {
        snprintf(err, errlen, "Q(lambda) checkpoint refused: non-finite value in %s", r.bad);
        hrl_ql_free(q);
        q = NULL;
    }
    free(buf);
    return q;
}
