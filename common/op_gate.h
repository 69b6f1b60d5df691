/* Which OPERATOR commands a node acts upon: the e-stop latch's guard, shared by every node that
 * obeys OPERATOR (hrl-servo, hrl-sim, hrl-can, the planner) so they all agree.
 *
 * - A repeat is dropped: a command whose seq and utime are both not newer than the last one acted
 *   upon from the same origin (hrl-ctl resends one message, same seq and utime, until the latch is
 *   reported; a duplicated datagram; a replayed log). The last 8 origins are remembered; commands
 *   without an origin or with seq <= 0 (hrl-ctl counts from 1) carry no identity: never repeats.
 * - An ESTOP that is not a repeat always acts, however old (re-latching is the safe direction).
 * - A CLEAR older (utime) than the newest ESTOP acted upon, by at most HRL_OP_GATE_STALE_WINDOW_US,
 *   is refused: a CLEAR still in flight, or resent by an hrl-ctl that has not yet seen its
 *   confirmation (it resends one message for at most --timeout, 60 s at most), must not lift an
 *   e-stop that was pressed after it. An equal utime is not older (tests and tools that send
 *   utime 0). A CLEAR older than that window cannot be such a copy: it is a clock stepped back
 *   (NTP) or a replay, and is obeyed as a new one (a replay of a known origin is a repeat anyway),
 *   so a stepped clock holds the e-stop for at most the window, never for good. A refused CLEAR
 *   is remembered like an acted one, so its resends are dropped as repeats.
 * Consequence (tests/unit/test_op_gate.c checks it over random interleavings): when the newest
 * ESTOP or CLEAR delivered is an ESTOP, the latch is on, whatever order the copies came in.
 * The utimes of different hosts are compared: a CLEAR from a host whose clock is behind the
 * e-stopping host's by more than the time between the two presses is refused (the safe side; say
 * so in docs/security.md). Pure: no I/O. */
#ifndef HRL_COMMON_OP_GATE_H
#define HRL_COMMON_OP_GATE_H

#include <stdint.h>

#include "hrl_operator_t.h"

#define HRL_OP_GATE_ORIGINS 8
/* hrl-ctl's longest resend (--timeout 60) and a second: a CLEAR this much older than the newest
 * ESTOP can be no copy of one sent before it */
#define HRL_OP_GATE_STALE_WINDOW_US 61000000LL

typedef struct {
    struct {
        char origin[128]; /* hrl-ctl's host:pid (a longer one is not remembered) */
        int32_t seq;
        int64_t utime;
        uint64_t used; /* when last acted upon (a counter), for replacing the oldest */
    } seen[HRL_OP_GATE_ORIGINS];
    uint64_t clock;
    int have_estop;
    int64_t estop_utime;  /* the newest ESTOP acted upon */
    int64_t repeats;      /* commands dropped as repeats */
    int64_t stale_clears; /* CLEARs refused as older than the newest ESTOP */
} hrl_op_gate_t;

enum { HRL_OP_ACT = 0, HRL_OP_REPEAT = 1, HRL_OP_STALE_CLEAR = 2 };

void hrl_op_gate_init(hrl_op_gate_t *g);
/* HRL_OP_ACT when the node should act upon op (and then it is remembered), else why not. */
int hrl_op_gate_check(hrl_op_gate_t *g, const hrl_operator_t *op);

#endif
