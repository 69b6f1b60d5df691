#include "tools/ctl_logic.h"

#include <stdio.h>
#include <string.h>

void hrl_ctl_on_trial(hrl_ctl_status_t *s, const hrl_trial_t *m, int64_t now_us)
{
    s->trial.rx_us = now_us;
    s->heard++;
    hrl_trial_t *dst = m->phase == HRL_TRIAL_T_PHASE_END ? &s->trial_end : &s->trial_start;
    /* the planner resends its last answer: only a new trial's START starts the clock */
    if (m->phase == HRL_TRIAL_T_PHASE_START &&
        !(s->have_start && s->trial_start.phase == HRL_TRIAL_T_PHASE_START && s->trial_start.trial == m->trial))
        s->start_rx_us = s->trial.rx_us;
    if (m->phase == HRL_TRIAL_T_PHASE_END) s->have_end = 1;
    else s->have_start = 1;
    if (m->trial > 0) s->cur_trial = m->trial;
    /* only the fixed part is shown: drop the variable cells[] so the copy owns no memory */
    *dst = *m;
    dst->n_cells = 0;
    dst->cells = NULL;
}
#define KEEP(kind, type, field, seen, trial_of)                                                   \
    void hrl_ctl_on_##kind(hrl_ctl_status_t *s, const type *m, int64_t now_us)                    \
    {                                                                                             \
        s->field = *m;                                                                            \
        s->seen.rx_us = now_us;                                                                   \
        s->heard++;                                                                               \
        if ((trial_of) > 0) s->cur_trial = (trial_of);                                            \
    }
KEEP(subgoal, hrl_subgoal_t, subgoal, sg, m->trial)
KEEP(event, hrl_lower_event_t, event, ev, m->trial)
KEEP(servo, hrl_servo_status_t, servo, sv, m->trial)
KEEP(learner, hrl_learner_status_t, learner, ln, m->trial)
KEEP(can, hrl_can_status_t, can, cn, 0)
KEEP(sim, hrl_sim_status_t, sim, sm, m->trial)

/* ---- confirming estop and clear ---------------------------------------------------------------- */



static int latch_wanted(const hrl_ctl_confirm_t *c) { return c->cmd == HRL_OPERATOR_T_CMD_ESTOP; }

void hrl_ctl_confirm_update(hrl_ctl_confirm_t *c, const hrl_ctl_status_t *s)
{
    if (!c->cmd) return;
    int want = latch_wanted(c);
    if (s->sv.rx_us > c->t0) {
        c->servo_heard = 1;
        c->servo_safety = s->servo.safety;
        c->servo_mode = s->servo.mode;
        if ((s->servo.safety == HRL_SERVO_STATUS_T_SAFE_ESTOP) == want) c->servo_ok = 1;
    }
    if (s->cn.rx_us > c->t0) {
        c->can_heard = 1;
        c->can_state = s->can.state;
        if ((s->can.state == HRL_CAN_STATUS_T_STATE_ESTOP) == want) c->can_ok = 1;
    }
    if (s->sm.rx_us > c->t0) c->sim_heard = 1;
}

/* Whether the servo's report is needed: for a clear, a lockstep servo cannot give it (its safety
 * is that of its last state, and a stopped lockstep has none after the clear). */
static int servo_needed(const hrl_ctl_confirm_t *c)
{
    return latch_wanted(c) || !c->servo_heard || c->servo_mode != HRL_SERVO_STATUS_T_MODE_LOCKSTEP;
}

int hrl_ctl_confirm_done(const hrl_ctl_confirm_t *c)
{
    if (c->sends < HRL_CTL_MIN_SENDS) return 0;
    int servo = c->servo_ok || (!servo_needed(c) && c->servo_heard);
    int plant = c->can_heard ? c->can_ok : c->sim_heard;
    return servo && plant;
}

void hrl_ctl_confirm_say(const hrl_ctl_confirm_t *c, int ok, char *buf, size_t cap)
{
    int want = latch_wanted(c);
    const char *name = want ? "estop" : "clear";
    size_t n = 0;
#define SAY(...) (n += (size_t)snprintf(buf + n, n < cap ? cap - n : 0, __VA_ARGS__))
    if (ok && !c->servo_ok && !c->can_ok) /* a clear in simulation: nobody can report it */
        SAY("%s sent %d times, nothing here can confirm it:", name, c->sends);
    else if (ok) SAY("%s confirmed (seq sent %d times):", name, c->sends);
    else SAY("%s NOT confirmed within %.1f s (%d sends):", name, (c->deadline - c->t0) * 1e-6, c->sends);
    if (c->servo_ok)
        SAY(" hrl-servo reports %s;", want ? "safety ESTOP" : "the latch lifted");
    else if (!c->servo_heard)
        SAY(" hrl-servo: no SERVO_STATUS heard;");
    else if (!servo_needed(c))
        SAY(" hrl-servo (lockstep) still reports ESTOP: it keeps its last state's safety until the "
            "next trial's first state;");
    else
        SAY(" hrl-servo reports safety %d, not %s;", c->servo_safety, want ? "ESTOP" : "lifted");
    if (c->can_heard) {
        if (c->can_ok) SAY(" hrl-can reports %s", want ? "state ESTOP" : "the latch lifted");
        else SAY(" hrl-can reports state %d, %s", c->can_state, want ? "not ESTOP" : "still ESTOP");
    } else if (c->sim_heard) {
        SAY(" hrl-sim reports no e-stop latch (SIM_STATUS has no such field): the servo's report "
            "stands for it");
    } else {
        SAY(" the plant: no CAN_STATUS or SIM_STATUS heard");
    }
#undef SAY
}

void hrl_ctl_confirm_start(hrl_ctl_confirm_t *c, int8_t cmd, double timeout_s, int64_t now_us)
{
    memset(c, 0, sizeof *c);
    c->cmd = cmd;
    c->t0 = now_us;
    c->deadline = c->t0 + (int64_t)(timeout_s * 1e6);
    c->next_send = c->t0;
}

int hrl_ctl_confirm_due(hrl_ctl_confirm_t *c, int64_t now_us)
{
    if (now_us < c->next_send) return 0;
    c->sends++;
    c->next_send = now_us + HRL_CTL_RESEND_US;
    return 1;
}
