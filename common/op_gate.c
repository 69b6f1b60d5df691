/* The e-stop latch's guard over OPERATOR commands: see op_gate.h. */
#include "op_gate.h"

#include <string.h>

void hrl_op_gate_init(hrl_op_gate_t *g) { memset(g, 0, sizeof *g); }

/* The slot of op's origin, or -1 (then *oldest is the one to replace). */
static int find_origin(const hrl_op_gate_t *g, const char *origin, size_t len, int *oldest)
{
    *oldest = 0;
    for (int i = 0; i < HRL_OP_GATE_ORIGINS; i++) {
        if (g->seen[i].used && len < sizeof g->seen[i].origin && !strcmp(g->seen[i].origin, origin))
            return i;
        if (g->seen[i].used < g->seen[*oldest].used) *oldest = i;
    }
    return -1;
}

int hrl_op_gate_check(hrl_op_gate_t *g, const hrl_operator_t *op)
{
    const size_t cap = sizeof g->seen[0].origin;
    int slot = -1, oldest = 0;
    size_t len = 0;
    if (op->origin && op->origin[0] && op->seq > 0) { /* hrl-ctl counts from 1 */
        len = strnlen(op->origin, cap);
        slot = find_origin(g, op->origin, len, &oldest);
        if (slot >= 0 && op->seq <= g->seen[slot].seq && op->utime <= g->seen[slot].utime) {
            g->repeats++;
            return HRL_OP_REPEAT;
        }
    }
    int verdict = HRL_OP_ACT;
    if (op->command == HRL_OPERATOR_T_CMD_CLEAR && g->have_estop && op->utime < g->estop_utime &&
        g->estop_utime - op->utime <= HRL_OP_GATE_STALE_WINDOW_US) {
        g->stale_clears++;
        verdict = HRL_OP_STALE_CLEAR;
    }
    if (op->command == HRL_OPERATOR_T_CMD_ESTOP && (!g->have_estop || op->utime > g->estop_utime)) {
        g->have_estop = 1;
        g->estop_utime = op->utime;
    }
    /* remembered, a refused CLEAR too (its resends are then repeats, refused once); a longer
     * origin than host:pid could be is not */
    if (len > 0 && len < cap && op->seq > 0) {
        if (slot < 0) {
            slot = oldest;
            memcpy(g->seen[slot].origin, op->origin, len + 1);
        }
        g->seen[slot].seq = op->seq;
        g->seen[slot].utime = op->utime;
        g->seen[slot].used = ++g->clock;
    }
    return verdict;
}
