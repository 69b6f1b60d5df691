/* libFuzzer target: every LCM message handler of the nodes. The input is a sequence of records
 * (channel byte, length byte, payload); each payload goes behind its type's fingerprint through the
 * generated hrl_*_t_decode and into the nodes that subscribe to that channel, and what the nodes
 * answer is fed back as the stack would, for a bounded number of rounds.
 * Oracles (abort), beyond any sanitizer report:
 *  - every JOINT_COMMAND the servo makes is finite and within tau_limit;
 *  - every output of every node is finite (the sim's states, the learner's outputs and events,
 *    the planner's sub-goals and trials);
 *  - no torque while e-stopped: from an OPERATOR ESTOP until a CLEAR, every servo command carries
 *    zero torque and every state of the sim says it applied none;
 *  - the stack keeps stepping (liveness): after the input, the operator's CLEAR and START (a fresh
 *    origin) must get the sim stepping again within the round limit, unless the run is over. Not
 *    checked when the input held a TRIAL message (a forged START of exactly the next trial, or END
 *    of the running one, stops a run: the documented residue, docs/security.md section 7) or when
 *    the harness's queue dropped a message (the processes' resend is not modelled here). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "control/servo.h"
#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"
#include "sim/sim_node.h"

static hrl_sim_node_t sim;
static int sim_ready;
static hrl_servo_params_t sp;

static int estopped;      /* an ESTOP delivered, no CLEAR since */
static int dropped;       /* the queue was full once */
static int64_t sim_steps; /* states the sim made */

static void bad(const char *what, double a, double b)
{
    fprintf(stderr, "fuzz_nodes: %s (%g, %g)\n", what, a, b);
    abort();
}
static void finite_n(const char *what, const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) bad(what, x[i], i);
}

static void check_cmd(const hrl_joint_command_t *c)
{
    if (estopped && (c->tau[0] != 0.0 || c->tau[1] != 0.0)) bad("torque while e-stopped", c->tau[0], c->tau[1]);
    for (int j = 0; j < 2; j++) {
        if (!isfinite(c->tau[j]) || fabs(c->tau[j]) > sp.tau_limit || !isfinite(c->kd[j])) {
            fprintf(stderr, "fuzz_nodes: bad JOINT_COMMAND tick %lld mode %d tau %g %g kd %g %g\n",
                    (long long)c->tick, c->mode, c->tau[0], c->tau[1], c->kd[0], c->kd[1]);
            abort();
        }
    }
}

/* a fixed-capacity queue of decoded messages, the in-process stand-in for LCM */
enum { M_STATE, M_ACTOR, M_CMD, M_TRIAL, M_SUBGOAL, M_EVENT, M_OPERATOR, M_N };
typedef struct {
    int type;
    union {
        hrl_robot_state_t st;
        hrl_actor_output_t ao;
        hrl_joint_command_t jc;
        hrl_trial_t tr;
        hrl_subgoal_t sg;
        hrl_lower_event_t ev;
        hrl_operator_t op;
    } u;
} msg_t;
#define QN 64
typedef struct {
    msg_t m[QN];
    int head, n;
    int32_t cells[QN][HRL_PN_MAX_CELLS]; /* trial_t cells copied out of the planner */
} queue_t;

static void check_out(const msg_t *m)
{
    switch (m->type) {
    case M_STATE:
        finite_n("non-finite sim state", m->u.st.theta, 3);
        finite_n("non-finite sim state rate", m->u.st.theta_dot, 3);
        finite_n("non-finite sim state torque", m->u.st.tau, 2);
        if (estopped && (m->u.st.tau[0] != 0.0 || m->u.st.tau[1] != 0.0))
            bad("the sim applied torque while e-stopped", m->u.st.tau[0], m->u.st.tau[1]);
        break;
    case M_ACTOR:
        finite_n("non-finite actor output", m->u.ao.theta_hat, 2);
        finite_n("non-finite actor output u", m->u.ao.u, 2);
        finite_n("non-finite actor output f", m->u.ao.f, 2);
        finite_n("non-finite actor sigma/value", &m->u.ao.sigma, 1);
        finite_n("non-finite actor value", &m->u.ao.value, 1);
        break;
    case M_EVENT:
        finite_n("non-finite event posture", m->u.ev.posture, 3);
        finite_n("non-finite event theta", m->u.ev.theta, 3);
        finite_n("non-finite event theta_dot", m->u.ev.theta_dot, 3);
        finite_n("non-finite event head/perf", &m->u.ev.head_height, 1);
        finite_n("non-finite event perf", &m->u.ev.perf_index, 1);
        finite_n("non-finite event time", &m->u.ev.t_trial, 1);
        break;
    case M_SUBGOAL:
        finite_n("non-finite sub-goal", m->u.sg.posture, 3);
        break;
    case M_TRIAL:
        finite_n("non-finite trial start", m->u.tr.start_theta, 3);
        finite_n("non-finite trial start rate", m->u.tr.start_theta_dot, 3);
        finite_n("non-finite trial duration", &m->u.tr.duration, 1);
        finite_n("non-finite trial perf", &m->u.tr.perf_index, 1);
        break;
    default:
        break;
    }
}

static void push(queue_t *q, const msg_t *m)
{
    check_out(m);
    if (q->n == QN) { /* dropped, as a full LCM queue would */
        dropped = 1;
        return;
    }
    int i = (q->head + q->n) % QN;
    q->m[i] = *m;
    if (m->type == M_TRIAL) {
        int n = m->u.tr.n_cells;
        if (n < 0 || n > HRL_PN_MAX_CELLS) n = 0;
        if (n) memcpy(q->cells[i], m->u.tr.cells, (size_t)n * sizeof(int32_t));
        q->m[i].u.tr.n_cells = n;
        q->m[i].u.tr.cells = q->cells[i];
    }
    q->n++;
}

static void push_planner(queue_t *q, const hrl_planner_out_t *o)
{
    msg_t m;
    if (o->has_end) { m.type = M_TRIAL; m.u.tr = o->end; push(q, &m); }
    if (o->has_done) { m.type = M_TRIAL; m.u.tr = o->done; push(q, &m); }
    if (o->has_start) { m.type = M_TRIAL; m.u.tr = o->start; push(q, &m); }
    if (o->has_subgoal) { m.type = M_SUBGOAL; m.u.sg = o->subgoal; push(q, &m); }
}
static void push_learner(queue_t *q, const hrl_learner_out_t *o)
{
    msg_t m;
    if (o->has_event) { m.type = M_EVENT; m.u.ev = o->event; push(q, &m); }
    if (o->has_output) { m.type = M_ACTOR; m.u.ao = o->output; push(q, &m); }
}

static void deliver(queue_t *q, const msg_t *m, hrl_servo_t *sv, hrl_learner_t *ln, hrl_planner_t *pl)
{
    hrl_joint_command_t c;
    hrl_robot_state_t st;
    hrl_learner_out_t lo;
    hrl_planner_out_t po;
    msg_t o;
    switch (m->type) {
    case M_STATE:
        if (hrl_servo_on_state(sv, &m->u.st, &c) == 1) {
            check_cmd(&c);
            o.type = M_CMD; o.u.jc = c; push(q, &o);
        }
        hrl_learner_on_state(ln, &m->u.st, &lo);
        push_learner(q, &lo);
        break;
    case M_ACTOR:
        if (hrl_servo_on_actor(sv, &m->u.ao, &c) == 1) {
            check_cmd(&c);
            o.type = M_CMD; o.u.jc = c; push(q, &o);
        }
        break;
    case M_CMD:
        if (hrl_sim_node_on_command(&sim, &m->u.jc, &st) == 1) {
            sim_steps++;
            o.type = M_STATE; o.u.st = st; push(q, &o);
        }
        break;
    case M_TRIAL:
        hrl_servo_on_trial(sv, &m->u.tr);
        hrl_learner_on_trial(ln, &m->u.tr, &lo);
        push_learner(q, &lo);
        if (hrl_sim_node_on_trial(&sim, &m->u.tr, &st) == 1) {
            o.type = M_STATE; o.u.st = st; push(q, &o);
        }
        break;
    case M_SUBGOAL:
        hrl_learner_on_subgoal(ln, &m->u.sg, &lo);
        push_learner(q, &lo);
        break;
    case M_EVENT:
        hrl_planner_on_event(pl, &m->u.ev, &po);
        push_planner(q, &po);
        break;
    case M_OPERATOR:
        if (m->u.op.command == HRL_OPERATOR_T_CMD_ESTOP) estopped = 1;
        if (m->u.op.command == HRL_OPERATOR_T_CMD_CLEAR) estopped = 0;
        hrl_servo_on_operator(sv, &m->u.op);
        hrl_sim_node_on_operator(&sim, &m->u.op);
        hrl_planner_on_operator(pl, &m->u.op, &po);
        push_planner(q, &po);
        break;
    }
}

/* LCM 1.3.1's generated decoders malloc an array or string of the length the message claims before
 * checking it against the bytes there, and the generated subscription handler does not free it when
 * the decode then fails: a leak per message (docs/reliability.md). That is the library, not the
 * nodes, so such inputs are skipped here, as a fixed decoder would reject them. */
static int32_t be32(const uint8_t *p) { return (int32_t)((uint32_t)p[0] << 24 | p[1] << 16 | p[2] << 8 | p[3]); }
static int length_ok(const uint8_t *p, size_t n, size_t at, size_t elem)
{
    if (n < at + 4) return 1; /* fails before the length is read */
    int32_t len = be32(p + at);
    return len >= 0 && (size_t)len * elem <= n - at - 4;
}

/* payload behind the type's fingerprint, decoded by the generated code; 0 if it does not decode */
static int decode(int type, const uint8_t *p, size_t n, msg_t *m, char *strbuf)
{
    uint8_t buf[8 + 256];
    memset(m, 0, sizeof *m);
    m->type = type;
    /* the fingerprint: the first 8 bytes of any encoded message of the type */
    int r = -1;
#define FP(T, field)                                                                   \
    do {                                                                               \
        T z;                                                                           \
        memset(&z, 0, sizeof z);                                                       \
        if (T##_encode(buf, 0, sizeof buf, &z) < 8) return 0;                          \
        memcpy(buf + 8, p, n);                                                         \
        r = T##_decode(buf, 0, (int)(8 + n), &m->u.field);                             \
    } while (0)
    switch (type) {
    case M_STATE: FP(hrl_robot_state_t, st); break;
    case M_ACTOR: FP(hrl_actor_output_t, ao); break;
    case M_CMD: FP(hrl_joint_command_t, jc); break;
    case M_SUBGOAL: FP(hrl_subgoal_t, sg); break;
    case M_EVENT: FP(hrl_lower_event_t, ev); break;
    case M_TRIAL: {
        if (!length_ok(p, n, 94, 4)) return 0; /* n_cells after 94 bytes of fixed fields */
        hrl_trial_t z;
        memset(&z, 0, sizeof z);
        if (hrl_trial_t_encode(buf, 0, sizeof buf, &z) < 8) return 0;
        memcpy(buf + 8, p, n);
        hrl_trial_t t;
        r = hrl_trial_t_decode(buf, 0, (int)(8 + n), &t);
        if (r < 0) return 0;
        m->u.tr = t;
        int k = t.n_cells > 0 && t.n_cells <= 64 ? t.n_cells : 0;
        static int32_t cells[64];
        if (k) memcpy(cells, t.cells, (size_t)k * sizeof(int32_t));
        m->u.tr.n_cells = k;
        m->u.tr.cells = cells;
        hrl_trial_t_decode_cleanup(&t);
        return 1;
    }
    case M_OPERATOR: {
        if (!length_ok(p, n, 13, 1)) return 0; /* origin's length after utime, seq, command */
        hrl_operator_t z;
        memset(&z, 0, sizeof z);
        z.origin = (char *)"";
        if (hrl_operator_t_encode(buf, 0, sizeof buf, &z) < 8) return 0;
        memcpy(buf + 8, p, n);
        hrl_operator_t o;
        r = hrl_operator_t_decode(buf, 0, (int)(8 + n), &o);
        if (r < 0) return 0;
        m->u.op = o;
        /* LCM does not check that a decoded string ends in NUL: copy by its length field */
        int32_t sl = be32(p + 13);
        size_t k = o.origin ? strnlen(o.origin, sl < 63 ? (size_t)sl : 63) : 0;
        memcpy(strbuf, o.origin ? o.origin : "", k);
        strbuf[k] = 0;
        m->u.op.origin = strbuf;
        hrl_operator_t_decode_cleanup(&o);
        return 1;
    }
    }
#undef FP
    return r >= 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    /* a fresh sim for every input, like the other nodes: one that kept the last input's trial
     * refuses this input's first START (found by the liveness oracle: every input after the first
     * ran a stalled stack, and no input could be replayed alone) */
    if (sim_ready) hrl_sim_node_free(&sim);
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    if (hrl_sim_node_init(&sim, &p) < 0) abort();
    sim_ready = 1;
    hrl_servo_params_default(&sp);
    static hrl_servo_t sv;
    hrl_servo_init(&sv, &sp);
    static hrl_learner_t ln;
    static hrl_planner_t pl;
    if (hrl_learner_init(&ln, cfg, 1) < 0 || hrl_planner_init(&pl, cfg, 1) < 0) abort();
    static queue_t q;
    memset(&q, 0, sizeof q);
    /* the run begins as in the stack: the planner's first trial */
    hrl_planner_out_t po;
    hrl_planner_begin(&pl, &po);
    push_planner(&q, &po);
    static char strbuf[64];
    size_t i = 0;
    int rounds = 0, had_trial = 0;
    estopped = dropped = 0;
    sim_steps = 0;
    while (i + 2 <= size || q.n) {
        /* interleave: a few of the stack's own messages, then one from the input */
        for (int k = 0; k < 8 && q.n && rounds < 4000; k++, rounds++) {
            msg_t m = q.m[q.head];
            q.head = (q.head + 1) % QN;
            q.n--;
            deliver(&q, &m, &sv, &ln, &pl);
        }
        if (i + 2 <= size) {
            int type = data[i] % M_N;
            size_t n = data[i + 1];
            i += 2;
            if (n > size - i) n = size - i;
            msg_t m;
            if (decode(type, data + i, n, &m, strbuf)) {
                had_trial |= type == M_TRIAL;
                deliver(&q, &m, &sv, &ln, &pl);
            }
            i += n;
        } else if (rounds >= 4000) {
            break;
        }
    }
    /* liveness: the operator clears and starts; the sim must step again */
    if (!had_trial && !dropped && pl.phase != HRL_PN_DONE) {
        static const int8_t cmds[] = {HRL_OPERATOR_T_CMD_CLEAR, HRL_OPERATOR_T_CMD_START};
        for (int k = 0; k < 2; k++) {
            msg_t m;
            memset(&m, 0, sizeof m);
            m.type = M_OPERATOR;
            m.u.op.utime = INT64_MAX - 2 + k;
            m.u.op.seq = INT32_MAX - 2 + k;
            m.u.op.command = cmds[k];
            m.u.op.origin = (char *)"fuzz-operator:1";
            deliver(&q, &m, &sv, &ln, &pl);
        }
        int64_t s0 = sim_steps;
        for (int r = 0; r < 4000 && q.n && sim_steps - s0 < 50; r++) {
            msg_t m = q.m[q.head];
            q.head = (q.head + 1) % QN;
            q.n--;
            deliver(&q, &m, &sv, &ln, &pl);
        }
        if (!dropped && pl.phase != HRL_PN_DONE && sim_steps - s0 < 50)
            bad("the stack stopped stepping after the operator's clear and start: sim steps",
                (double)(sim_steps - s0), pl.phase);
    }
    hrl_learner_free(&ln);
    hrl_planner_free(&pl);
    hrl_cfg_free(cfg);
    return 0;
}
