/* The e-stop latch against OPERATOR copies in any order: one scenario for every node that obeys
 * OPERATOR (hrl-servo, hrl-sim's node, hrl-can's driver, the planner), so they are held to the same
 * oracle. A node is given through two callbacks. Included by each node's test file. */
#ifndef HRL_TESTS_OP_SCENARIO_H
#define HRL_TESTS_OP_SCENARIO_H

#include <check.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "hrl_operator_t.h"

typedef void (*op_send_fn)(void *node, const hrl_operator_t *op);
typedef int (*op_latched_fn)(void *node);
typedef void (*op_reset_fn)(void *node);

static void op_scn_send(void *node, op_send_fn send, const char *origin, int32_t seq, int64_t utime,
                        int8_t cmd)
{
    hrl_operator_t op;
    memset(&op, 0, sizeof op);
    op.origin = (char *)origin;
    op.seq = seq;
    op.utime = utime;
    op.command = cmd;
    send(node, &op);
}

/* The case found by reading the nodes (session 7): operator A's `hrl-ctl clear` is still resending
 * its CLEAR when operator B presses the e-stop; A's next copy, and a CLEAR older than the e-stop
 * arriving late, must not lift it; a CLEAR made after it does. */
static void op_scenario_fixed(void *node, op_send_fn send, op_latched_fn latched)
{
    op_scn_send(node, send, "hostA:10", 1, 1000, HRL_OPERATOR_T_CMD_CLEAR);
    ck_assert_int_eq(latched(node), 0);
    op_scn_send(node, send, "hostB:20", 1, 2000, HRL_OPERATOR_T_CMD_ESTOP);
    ck_assert_int_eq(latched(node), 1);
    op_scn_send(node, send, "hostA:10", 1, 1000, HRL_OPERATOR_T_CMD_CLEAR); /* A's resend */
    ck_assert_msg(latched(node) == 1, "a resent CLEAR older than the e-stop lifted it");
    op_scn_send(node, send, "hostC:30", 1, 1500, HRL_OPERATOR_T_CMD_CLEAR); /* late, first copy */
    ck_assert_msg(latched(node) == 1, "a CLEAR sent before the e-stop lifted it");
    op_scn_send(node, send, "hostB:20", 1, 2000, HRL_OPERATOR_T_CMD_ESTOP); /* B's resend */
    op_scn_send(node, send, "hostD:40", 1, 3000, HRL_OPERATOR_T_CMD_CLEAR);
    ck_assert_msg(latched(node) == 0, "a CLEAR made after the e-stop did not lift it");
    op_scn_send(node, send, "hostB:20", 1, 2000, HRL_OPERATOR_T_CMD_ESTOP); /* B's resend, late */
    ck_assert_msg(latched(node) == 0, "a repeated ESTOP copy latched again after its CLEAR");
    /* a clock stepped back: within hrl-ctl's longest resend a CLEAR older than the e-stop is
     * refused; beyond it, it is no copy of an earlier one and lifts the e-stop (fuzz_can's clock
     * steps found a latch held for good before the window) */
    op_scn_send(node, send, "hostE:50", 1, 200000000, HRL_OPERATOR_T_CMD_ESTOP);
    op_scn_send(node, send, "hostF:60", 1, 200000000 - 30000000, HRL_OPERATOR_T_CMD_CLEAR);
    ck_assert_msg(latched(node) == 1, "a CLEAR 30 s older than the e-stop lifted it");
    op_scn_send(node, send, "hostF:60", 2, 200000000 - 90000000, HRL_OPERATOR_T_CMD_CLEAR);
    ck_assert_msg(latched(node) == 0, "a CLEAR 90 s older than the e-stop (a stepped clock) held it");
}

/* Random interleavings: a few operators each press ESTOP or CLEAR (increasing utimes overall, each
 * with its own seq), every message is delivered 1-3 times, copies shuffled within a window (late
 * and early copies). Oracle after every delivery: if the newest press delivered so far is an
 * ESTOP, the latch is on. And at the end a fresh CLEAR, newer than all, lifts it. */
static void op_scenario_random(void *node, op_send_fn send, op_latched_fn latched, op_reset_fn reset)
{
    uint64_t rng = 0x9e3779b97f4a7c15ull;
#define OP_RND() (rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17, rng)
    for (int run = 0; run < 200; run++) {
        reset(node);
        enum { N = 24, COPIES = 3 * N };
        struct { int origin; int32_t seq; int64_t utime; int8_t cmd; } press[N], q[COPIES];
        int32_t seqs[4] = {0, 0, 0, 0};
        int nq = 0;
        for (int i = 0; i < N; i++) {
            int o = (int)(OP_RND() % 4);
            press[i].origin = o;
            press[i].seq = ++seqs[o];
            press[i].utime = 1000 + 10 * i;
            press[i].cmd = OP_RND() % 2 ? HRL_OPERATOR_T_CMD_ESTOP : HRL_OPERATOR_T_CMD_CLEAR;
            int k = 1 + (int)(OP_RND() % 3);
            for (int c = 0; c < k; c++) {
                q[nq].origin = press[i].origin;
                q[nq].seq = press[i].seq;
                q[nq].utime = press[i].utime;
                q[nq].cmd = press[i].cmd;
                nq++;
            }
        }
        for (int i = 0; i < nq; i++) { /* shuffle within a window of 6 */
            int j = i + (int)(OP_RND() % 6);
            if (j >= nq) j = nq - 1;
            __typeof__(q[0]) t = q[i];
            q[i] = q[j];
            q[j] = t;
        }
        int64_t newest = -1;
        int8_t newest_cmd = 0;
        for (int i = 0; i < nq; i++) {
            char origin[32];
            snprintf(origin, sizeof origin, "host%d:%d", q[i].origin, 100 + q[i].origin);
            op_scn_send(node, send, origin, q[i].seq, q[i].utime, q[i].cmd);
            if (q[i].utime > newest) {
                newest = q[i].utime;
                newest_cmd = q[i].cmd;
            }
            if (newest_cmd == HRL_OPERATOR_T_CMD_ESTOP)
                ck_assert_msg(latched(node) == 1,
                              "run %d, copy %d: the newest press is an ESTOP but the latch is off", run, i);
        }
        op_scn_send(node, send, "hostZ:999", 1, 1000 + 10 * N + 5, HRL_OPERATOR_T_CMD_CLEAR);
        ck_assert_msg(latched(node) == 0, "run %d: a CLEAR newer than every press did not lift", run);
    }
#undef OP_RND
}

#endif
