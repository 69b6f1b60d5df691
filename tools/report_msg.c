/* Message type table and CSV rows for the report tools (see report_msg.h). Every field of every
 * type appears, in .lcm order; units follow lcmtypes/ (SI on the wire, as logged). */
#include "tools/report_msg.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/lcm_safe.h"
#include "hrl_actor_output_t.h"
#include "hrl_can_status_t.h"
#include "hrl_joint_command_t.h"
#include "hrl_learner_status_t.h"
#include "hrl_lower_event_t.h"
#include "hrl_operator_t.h"
#include "hrl_robot_state_t.h"
#include "hrl_servo_status_t.h"
#include "hrl_sim_status_t.h"
#include "hrl_subgoal_t.h"
#include "hrl_trial_t.h"
#include "hrl_version_t.h"

static const char *const type_names[HRL_MSG_COUNT] = {
#define NAME_(e, t, c) #t,
    HRL_MSG_TYPES(NAME_)
#undef NAME_
};
static const char *const channels[HRL_MSG_COUNT] = {
#define CHAN_(e, t, c) c,
    HRL_MSG_TYPES(CHAN_)
#undef CHAN_
};

static int64_t type_hash(hrl_msg_type_t t)
{
    switch (t) {
#define HASH_(e, ty, c)                                                                           \
    case HRL_MSG_##e: return __hrl_##ty##_get_hash();
        HRL_MSG_TYPES(HASH_)
#undef HASH_
    default: return 0;
    }
}

hrl_msg_type_t hrl_msg_type_of(const void *data, int len)
{
    if (!data || len < 8) return HRL_MSG_UNKNOWN;
    const uint8_t *b = data;
    uint64_t h = 0;
    for (int i = 0; i < 8; i++) h = (h << 8) | b[i]; /* LCM writes the fingerprint big-endian */
    for (int t = 0; t < HRL_MSG_COUNT; t++)
        if ((uint64_t)type_hash((hrl_msg_type_t)t) == h) return (hrl_msg_type_t)t;
    return HRL_MSG_UNKNOWN;
}

const char *hrl_msg_type_name(hrl_msg_type_t t)
{
    return (t >= 0 && t < HRL_MSG_COUNT) ? type_names[t] : "unknown";
}

const char *hrl_msg_channel(hrl_msg_type_t t)
{
    return (t >= 0 && t < HRL_MSG_COUNT) ? channels[t] : "";
}

hrl_msg_type_t hrl_msg_type_of_channel(const char *channel)
{
    for (int t = 0; channel && t < HRL_MSG_COUNT; t++)
        if (!strcmp(channel, channels[t])) return (hrl_msg_type_t)t;
    return HRL_MSG_UNKNOWN;
}

static uint64_t get_be(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++) v = v << 8 | p[i];
    return v;
}

int hrl_msg_stamp(hrl_msg_type_t t, const void *data, int len, int64_t *utime, int64_t *tick,
                  int32_t *trial)
{
    /* fingerprint (8 bytes), int64 utime, int64 tick, int32 trial: all big-endian */
    /* the types that have the layout, named (a new type without it, such as VERSION, must not be
     * read as one: test_msg_stamp_layout checks every type either way) */
    switch (t) {
    case HRL_MSG_ROBOT_STATE: case HRL_MSG_JOINT_COMMAND: case HRL_MSG_ACTOR_OUTPUT:
    case HRL_MSG_SUBGOAL: case HRL_MSG_LOWER_EVENT: case HRL_MSG_SERVO_STATUS:
    case HRL_MSG_LEARNER_STATUS: case HRL_MSG_SIM_STATUS: case HRL_MSG_TRIAL: break;
    default: return 0;
    }
    if (!data || len < 28) return 0;
    const uint8_t *b = data;
    if (utime) *utime = (int64_t)get_be(b + 8, 8);
    if (tick) *tick = (int64_t)get_be(b + 16, 8);
    if (trial) *trial = (int32_t)(uint32_t)get_be(b + 24, 4);
    return 1;
}

static const char *const headers[HRL_MSG_COUNT] = {
    [HRL_MSG_ROBOT_STATE] =
        "utime[us],tick,trial,theta0[rad],theta1[rad],theta2[rad],theta_dot0[rad/s],"
        "theta_dot1[rad/s],theta_dot2[rad/s],tau0[N*m],tau1[N*m],contacts,source,fault",
    [HRL_MSG_JOINT_COMMAND] =
        "utime[us],tick,trial,mode,tau0[N*m],tau1[N*m],kd0[N*m*s/rad],kd1[N*m*s/rad]",
    [HRL_MSG_ACTOR_OUTPUT] =
        "utime[us],tick,trial,step,active,theta_hat0[rad],theta_hat1[rad],u0[1],u1[1],f0[1],"
        "f1[1],sigma[1],value",
    [HRL_MSG_SUBGOAL] = "utime[us],tick,trial,step,cell,action,posture0[rad],posture1[rad],"
                        "posture2[rad],is_final",
    [HRL_MSG_LOWER_EVENT] =
        "utime[us],tick,trial,step,kind,t_trial[s],posture0[rad],posture1[rad],posture2[rad],"
        "theta0[rad],theta1[rad],theta2[rad],theta_dot0[rad/s],theta_dot1[rad/s],"
        "theta_dot2[rad/s],head_height[m],perf_index[m*s]",
    [HRL_MSG_TRIAL] = "utime[us],tick,trial,phase,result,start_theta0[rad],start_theta1[rad],"
                      "start_theta2[rad],start_theta_dot0[rad/s],start_theta_dot1[rad/s],"
                      "start_theta_dot2[rad/s],duration[s],perf_index[m*s],successes,n_subgoals,"
                      "n_cells,cells",
    [HRL_MSG_OPERATOR] = "utime[us],seq,command,origin",
    [HRL_MSG_SERVO_STATUS] =
        "utime[us],tick,trial,mode,safety,periods,overruns,latency_p50_us[us],"
        "latency_p99_us[us],latency_max_us[us],state_age_us[us],output_age_ticks,rejected",
    [HRL_MSG_LEARNER_STATUS] = "utime[us],tick,trial,step,n_modules,units_critic,units_actor,"
                               "sigma[1],value,td_error,reward,steps",
    [HRL_MSG_CAN_STATUS] =
        "utime[us],state,watchdog,frames_tx,frames_rx,frames_bad,error_frames,bus_off_count,"
        "motor_ok0,motor_ok1,motor_error0,motor_error1,motor_temp0[degC],motor_temp1[degC],"
        "cmd_age_us[us],rejected",
    [HRL_MSG_SIM_STATUS] = "utime[us],tick,trial,steps,resets,rejected,energy[J],"
                           "real_time_factor[1]",
    [HRL_MSG_VERSION] = "utime[us],pid,program,version,commit",
};

const char *hrl_msg_csv_header(hrl_msg_type_t t)
{
    return (t >= 0 && t < HRL_MSG_COUNT) ? headers[t] : "";
}

/* Appends fields to a fixed buffer; remembers overflow instead of failing at each call. */
typedef struct {
    char *buf;
    size_t cap, n;
    int overflow;
} row_t;

static void addf(row_t *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void addf(row_t *r, const char *fmt, ...)
{
    if (r->overflow) return;
    if (r->n) {
        if (r->n + 1 >= r->cap) { r->overflow = 1; return; }
        r->buf[r->n++] = ',';
        r->buf[r->n] = 0;
    }
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(r->buf + r->n, r->cap - r->n, fmt, ap);
    va_end(ap);
    if (k < 0 || (size_t)k >= r->cap - r->n) { r->overflow = 1; return; }
    r->n += (size_t)k;
}
/* %.17g keeps every double exactly, so a CSV row is a faithful copy of the message */
static void addd(row_t *r, double v) { addf(r, "%.17g", v); }
static void addl(row_t *r, int64_t v) { addf(r, "%lld", (long long)v); }
static void addv(row_t *r, const double *v, int n)
{
    for (int i = 0; i < n; i++) addd(r, v[i]);
}

/* A field holding free text: quoted, with inner quotes doubled (RFC 4180). */
static void adds(row_t *r, const char *s)
{
    char tmp[512];
    size_t k = 0;
    tmp[k++] = '"';
    for (; s && *s && k + 3 < sizeof tmp; s++) {
        if (*s == '"') tmp[k++] = '"';
        tmp[k++] = (*s == '\n' || *s == '\r') ? ' ' : *s;
    }
    tmp[k++] = '"';
    tmp[k] = 0;
    addf(r, "%s", tmp);
}

/* A fixed-size text field: up to its first NUL, never past its size. */
static void addn(row_t *r, const int8_t *s, size_t n)
{
    char tmp[64];
    size_t k = 0;
    for (; k < n && k + 1 < sizeof tmp && s[k]; k++) tmp[k] = (char)s[k];
    tmp[k] = 0;
    adds(r, tmp);
}

int hrl_msg_csv_row(hrl_msg_type_t t, const void *data, int len, char *buf, size_t cap)
{
    row_t r = {buf, cap, 0, 0};
    if (!buf || cap == 0) return -2;
    buf[0] = 0;
    switch (t) {
    case HRL_MSG_ROBOT_STATE: {
        hrl_robot_state_t m;
        if (hrl_robot_state_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial);
        addv(&r, m.theta, 3), addv(&r, m.theta_dot, 3), addv(&r, m.tau, 2);
        addl(&r, m.contacts), addl(&r, m.source), addl(&r, m.fault);
        hrl_robot_state_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_JOINT_COMMAND: {
        hrl_joint_command_t m;
        if (hrl_joint_command_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.mode);
        addv(&r, m.tau, 2), addv(&r, m.kd, 2);
        hrl_joint_command_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_ACTOR_OUTPUT: {
        hrl_actor_output_t m;
        if (hrl_actor_output_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.step);
        addl(&r, m.active), addv(&r, m.theta_hat, 2), addv(&r, m.u, 2), addv(&r, m.f, 2);
        addd(&r, m.sigma), addd(&r, m.value);
        hrl_actor_output_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_SUBGOAL: {
        hrl_subgoal_t m;
        if (hrl_subgoal_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.step);
        addl(&r, m.cell), addl(&r, m.action), addv(&r, m.posture, 3), addl(&r, m.is_final);
        hrl_subgoal_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_LOWER_EVENT: {
        hrl_lower_event_t m;
        if (hrl_lower_event_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.step);
        addl(&r, m.kind), addd(&r, m.t_trial), addv(&r, m.posture, 3), addv(&r, m.theta, 3);
        addv(&r, m.theta_dot, 3), addd(&r, m.head_height), addd(&r, m.perf_index);
        hrl_lower_event_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_TRIAL: {
        hrl_trial_t m;
        memset(&m, 0, sizeof m);
        /* lcm-gen's decode allocates whatever n_cells claims before reading the cells, and leaves
         * it on failure: the claim is checked against the payload first */
        if (!hrl_trial_lengths_ok(data, len)) return -1;
        if (hrl_trial_t_decode(data, 0, len, &m) < 0) return free(m.cells), -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.phase);
        addl(&r, m.result), addv(&r, m.start_theta, 3), addv(&r, m.start_theta_dot, 3);
        addd(&r, m.duration), addd(&r, m.perf_index), addl(&r, m.successes);
        addl(&r, m.n_subgoals), addl(&r, m.n_cells);
        addf(&r, "%s", "");
        for (int i = 0; i < m.n_cells && !r.overflow; i++) {
            int k = snprintf(r.buf + r.n, r.cap - r.n, i ? ";%d" : "%d", (int)m.cells[i]);
            if (k < 0 || (size_t)k >= r.cap - r.n) r.overflow = 1;
            else r.n += (size_t)k;
        }
        hrl_trial_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_OPERATOR: {
        hrl_operator_t m;
        memset(&m, 0, sizeof m);
        /* the generated decoder copies origin's bytes as they are: without its NUL the string
         * would be read past the message's end */
        if (!hrl_operator_lengths_ok(data, len)) return -1;
        if (hrl_operator_t_decode(data, 0, len, &m) < 0) return free(m.origin), -1;
        addl(&r, m.utime), addl(&r, m.seq), addl(&r, m.command), adds(&r, m.origin);
        hrl_operator_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_SERVO_STATUS: {
        hrl_servo_status_t m;
        if (hrl_servo_status_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.mode);
        addl(&r, m.safety), addl(&r, m.periods), addl(&r, m.overruns);
        addl(&r, m.latency_p50_us), addl(&r, m.latency_p99_us), addl(&r, m.latency_max_us);
        addl(&r, m.state_age_us), addl(&r, m.output_age_ticks), addl(&r, m.rejected);
        hrl_servo_status_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_LEARNER_STATUS: {
        hrl_learner_status_t m;
        if (hrl_learner_status_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.step);
        addl(&r, m.n_modules), addl(&r, m.units_critic), addl(&r, m.units_actor);
        addd(&r, m.sigma), addd(&r, m.value), addd(&r, m.td_error), addd(&r, m.reward);
        addl(&r, m.steps);
        hrl_learner_status_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_CAN_STATUS: {
        hrl_can_status_t m;
        if (hrl_can_status_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.state), addl(&r, m.watchdog), addl(&r, m.frames_tx);
        addl(&r, m.frames_rx), addl(&r, m.frames_bad), addl(&r, m.error_frames);
        addl(&r, m.bus_off_count), addl(&r, m.motor_ok[0]), addl(&r, m.motor_ok[1]);
        addl(&r, m.motor_error[0]), addl(&r, m.motor_error[1]), addv(&r, m.motor_temp, 2);
        addl(&r, m.cmd_age_us), addl(&r, m.rejected);
        hrl_can_status_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_SIM_STATUS: {
        hrl_sim_status_t m;
        if (hrl_sim_status_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.tick), addl(&r, m.trial), addl(&r, m.steps);
        addl(&r, m.resets), addl(&r, m.rejected), addd(&r, m.energy);
        addd(&r, m.real_time_factor);
        hrl_sim_status_t_decode_cleanup(&m);
        break;
    }
    case HRL_MSG_VERSION: {
        hrl_version_t m;
        if (hrl_version_t_decode(data, 0, len, &m) < 0) return -1;
        addl(&r, m.utime), addl(&r, m.pid);
        addn(&r, m.program, sizeof m.program), addn(&r, m.version, sizeof m.version);
        addn(&r, m.commit, sizeof m.commit);
        break;
    }
    default: return -1;
    }
    if (r.overflow) {
        buf[0] = 0;
        return -2;
    }
    return (int)r.n;
}
