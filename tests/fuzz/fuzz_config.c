/* libFuzzer target: the config loader (common/config.c). The input up to its first NUL is INI text,
 * loaded through a temporary file; each further NUL-separated piece is a --set assignment. Then the
 * sections every process reads are parsed from it, and the result is dumped.
 * Oracle: every value a typed getter returns is finite and within the range it was asked for,
 * whatever the text (an error returns the default, which is in range); [fuzz] keys d0-d3, i0-i3, a0,
 * l0 are read with ranges for that (tests/fuzz/corpus/fuzz_config has seeds that set them).
 * The CAN driver's, the virtual robot's and the real-time sections too ([can], [motor0], [motor1],
 * [pitch], [vrobot], [rt]): a config is either refused with a one-line reason or every value is
 * in the range its reader documents, the ids are distinct 11-bit ids, the motors' ranges and
 * limits are ordered; and a driver started with an accepted config runs 200 periods with every
 * command frame within tau_max. */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common/config.h"
#include "common/rt.h"
#include "drivers/can_driver.h"
#include "sim/vcan/vcan.h"
#include "control/servo.h"
#include "learn/node/learner_node.h"
#include "sim/sim.h"

/* The reference reading of an integer the getter accepted: decimal without leading zeros, or 0x hex;
 * 1 and the value in *v when the text is one, else 0. */
static int ref_long(const char *s, long *v)
{
    const char *q = s;
    int neg = 0;
    if (*q == '+' || *q == '-') neg = *q++ == '-';
    int base = 10;
    if (q[0] == '0' && (q[1] == 'x' || q[1] == 'X')) base = 16, q += 2;
    else if (q[0] == '0' && q[1] >= '0' && q[1] <= '9') return 0;
    __int128 x = 0;
    int nd = 0;
    for (; *q; q++, nd++) {
        int d = *q >= '0' && *q <= '9' ? *q - '0'
                : base == 16 && *q >= 'a' && *q <= 'f' ? *q - 'a' + 10
                : base == 16 && *q >= 'A' && *q <= 'F' ? *q - 'A' + 10 : -1;
        if (d < 0) break;
        x = x * base + d;
        if (x > ((__int128)1 << 64)) return 0;
    }
    while (*q == ' ' || *q == '\t') q++;
    if (!nd || *q) return 0;
    x = neg ? -x : x;
    if (x > LONG_MAX || x < LONG_MIN) return 0;
    *v = (long)x;
    return 1;
}

static void cfail(const char *what, double a)
{
    fprintf(stderr, "fuzz_config: %s (%g)\n", what, a);
    abort();
}

static int toy_step(void *c, const double tau[2]) { return (void)c, (void)tau, 0; }
static void toy_read(void *c, double th[3], double thd[3])
{
    (void)c;
    th[0] = 1.2, th[1] = th[2] = 0.0;
    thd[0] = thd[1] = thd[2] = 0.0;
}

static void check_can(hrl_cfg_t *cfg)
{
    static hrl_can_cfg_t c;
    hrl_can_cfg_default(&c);
    char err[512] = "";
    if (hrl_can_cfg_read(&c, cfg, err, sizeof err) < 0) {
        if (!err[0] || strchr(err, '\n')) {
            fprintf(stderr, "fuzz_config: [can] refused with '%s'\n", err);
            cfail("CAN config refused without a one-line reason", 0);
        }
        return;
    }
    if (c.master_id < 0 || c.master_id > 0x7FF || c.pitch.id < 1 || c.pitch.id > 0x7FF) cfail("id out of 11 bits", c.master_id);
    if (c.period_us < 100 || c.period_us > 100000) cfail("period_us", c.period_us);
    if (!(c.tau_max >= 0 && c.tau_max <= 1000) || !(c.kd_max >= 0) || !(c.damp_kd >= 0)) cfail("tau_max/kd", c.tau_max);
    if (c.pitch.dlc < 1 || c.pitch.dlc > 8 || c.pitch.timeout_periods < 1) cfail("pitch dlc", c.pitch.dlc);
    for (int j = 0; j < HRL_CAN_MOTORS; j++) {
        const hrl_can_motor_cfg_t *m = &c.motor[j];
        const hrl_mit_range_t *r = &m->range;
        if (m->id < 1 || m->id > 0x7FF || m->id == c.master_id || m->id == c.pitch.id) cfail("motor id", m->id);
        if (j && m->id == c.motor[0].id) cfail("motor ids equal", m->id);
        if (!(r->p_min < r->p_max && r->v_min < r->v_max && r->kp_min < r->kp_max && r->kd_min < r->kd_max &&
              r->t_min < r->t_max))
            cfail("a motor range is empty", j);
        if (!(isfinite(m->gear) && m->gear > 0) || !(m->sign == 1 || m->sign == -1) || !isfinite(m->offset))
            cfail("gear/sign/offset", m->gear);
        if (!(m->start_min < m->start_max) || !(m->joint_min < m->joint_max)) cfail("start/joint limits", j);
    }
    if (c.pitch.id == c.master_id) cfail("pitch id clashes", c.pitch.id);
    /* the driver runs with it, against the virtual robot of the same bus config (lying still) */
    static hrl_can_t d;
    static hrl_vcan_t v;
    static hrl_vcan_params_t vp;
    hrl_vcan_params_default(&vp);
    vp.bus = c;
    int64_t now = 1000000;
    hrl_vcan_init(&v, &vp, (hrl_vcan_plant_t){NULL, toy_step, toy_read, NULL}, now);
    hrl_can_init(&d, &c, now);
    for (int k = 0; k < 200; k++) {
        now += c.period_us;
        if (k == 100) { /* unarmed ([can] armed = false): motor mode waits for the operator's CLEAR */
            hrl_operator_t op = {.utime = now, .seq = 1, .command = HRL_OPERATOR_T_CMD_CLEAR, .origin = (char *)"f"};
            hrl_can_on_operator(&d, &op, now);
        }
        hrl_joint_command_t cmd = {.utime = now, .tick = k + 1, .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE,
                                   .tau = {1e9, -1e9}, .session = c.session};
        hrl_can_on_command(&d, &cmd, now);
        hrl_can_tick(&d, now);
        hrl_vcan_poll(&v, now);
        struct can_frame f;
        while (hrl_vcan_take_frame(&v, &f)) hrl_can_on_frame(&d, &f, now);
        while (hrl_can_take_frame(&d, &f)) {
            hrl_can_sent(&d, true);
            hrl_vcan_on_frame(&v, &f, now);
            for (int j = 0; j < HRL_CAN_MOTORS; j++) {
                hrl_mit_cmd_t mc;
                if ((int)f.can_id != c.motor[j].id || hrl_mit_decode_cmd(&c.motor[j].range, f.data, f.can_dlc, &mc) < 0)
                    continue;
                const hrl_mit_range_t *r = &c.motor[j].range;
                double step = (r->t_max - r->t_min) / 4095.0;
                if (!isfinite(mc.t) || fabs(mc.t) * c.motor[j].gear > c.tau_max + step * c.motor[j].gear)
                    cfail("a command frame beyond tau_max", mc.t);
            }
        }
        hrl_robot_state_t st;
        hrl_can_take_state(&d, &st);
    }
    hrl_can_status_t cs;
    hrl_can_status(&d, &cs, now);
    hrl_vcan_params_default(&vp);
    err[0] = 0;
    if (hrl_vcan_params_read(&vp, cfg, err, sizeof err) < 0 && (!err[0] || strchr(err, '\n')))
        cfail("vrobot config refused without a one-line reason", 0);
}

static void check_rt(hrl_cfg_t *cfg)
{
    hrl_rt_opts_t o;
    hrl_rt_opts_default(&o);
    if (hrl_rt_opts_from_config(&o, cfg) < 0) return;
    if (o.priority < 1 || o.priority > HRL_RT_PRIO_MAX || o.cpu < -1 || o.prefault_kb < 0)
        cfail("rt options out of range", o.priority);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char path[64], dump[64];
    if (!path[0]) {
        snprintf(path, sizeof path, "/tmp/fuzz_config.%d.ini", (int)getpid());
        snprintf(dump, sizeof dump, "/tmp/fuzz_config.%d.dump", (int)getpid());
    }
    const uint8_t *nul = memchr(data, 0, size);
    size_t ini_len = nul ? (size_t)(nul - data) : size;
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    fwrite(data, 1, ini_len, f);
    fclose(f);
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) abort();
    hrl_cfg_load_file(cfg, path);
    size_t i = nul ? ini_len + 1 : size;
    char set[512];
    while (i < size) {
        const uint8_t *e = memchr(data + i, 0, size - i);
        size_t n = e ? (size_t)(e - (data + i)) : size - i;
        size_t m = n < sizeof set - 1 ? n : sizeof set - 1;
        memcpy(set, data + i, m);
        set[m] = 0;
        hrl_cfg_set(cfg, set);
        i += n + 1;
    }
    /* what the processes read: every typed getter over the real sections */
    hrl_sim_params_t sp;
    hrl_sim_params_from_config(&sp, cfg);
    hrl_servo_params_t vp;
    hrl_servo_params_from_config(&vp, cfg);
    hrl_trial_params_t tp;
    hrl_trial_params_from_config(&tp, cfg);
    double v[4];
    static const double def3[3] = {90, 0, 0};
    hrl_cfg_doubles(cfg, "planner", "start_deg", v, 3, def3, 3);
    hrl_cfg_deg(cfg, "fuzz", "angle", 10, -180, 180);
    static const double dr[4][2] = {{0, 1}, {-1e6, 1e6}, {1e-3, 1e4}, {-100, -1}};
    static const long ir[4][2] = {{1, 100000}, {0, 0x7FF}, {-5, 5}, {1, 1L << 24}};
    for (int k = 0; k < 4; k++) {
        char key[8];
        snprintf(key, sizeof key, "d%d", k);
        double d = hrl_cfg_double(cfg, "fuzz", key, dr[k][0], dr[k][0], dr[k][1]);
        if (!isfinite(d) || d < dr[k][0] || d > dr[k][1]) {
            fprintf(stderr, "fuzz_config: fuzz.%s = %g outside [%g, %g]\n", key, d, dr[k][0], dr[k][1]);
            abort();
        }
        snprintf(key, sizeof key, "i%d", k);
        long i = hrl_cfg_int(cfg, "fuzz", key, ir[k][0], ir[k][0], ir[k][1]);
        if (i < ir[k][0] || i > ir[k][1]) {
            fprintf(stderr, "fuzz_config: fuzz.%s = %ld outside [%ld, %ld]\n", key, i, ir[k][0], ir[k][1]);
            abort();
        }
        /* accepted (not the default): the text must read as that integer, decimal or 0x hex */
        const char *txt = hrl_cfg_string(cfg, "fuzz", key, NULL);
        long want;
        if (txt && i != ir[k][0] && !(ref_long(txt, &want) && want == i)) {
            fprintf(stderr, "fuzz_config: fuzz.%s = '%s' read as %ld\n", key, txt, i);
            abort();
        }
    }
    double a = hrl_cfg_deg(cfg, "fuzz", "a0", 0, -90, 90);
    if (!isfinite(a) || fabs(a) > 90 * HRL_DEG * (1 + 1e-15)) abort();
    double l[4];
    int nl = hrl_cfg_doubles(cfg, "fuzz", "l0", l, 4, NULL, 0);
    for (int k = 0; k < nl; k++)
        if (!isfinite(l[k])) {
            fprintf(stderr, "fuzz_config: fuzz.l0[%d] = %g\n", k, l[k]);
            abort();
        }
    hrl_cfg_bool(cfg, "fuzz", "flag", false);
    hrl_cfg_string(cfg, "lcm", "url", "x");
    static const char *const choices[] = {"a", "b", NULL};
    hrl_cfg_choice(cfg, "fuzz", "choice", choices, 0);
    hrl_cfg_error(cfg);
    hrl_cfg_dump(cfg, dump);
    check_rt(cfg);
    check_can(cfg);
    static const char *const owned[] = {"run", "trial", "robot", "sim", "sensors", "servo", "fuzz", NULL};
    hrl_cfg_finish(cfg, owned);
    hrl_cfg_free(cfg);
    return 0;
}
