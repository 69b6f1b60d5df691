/* bench_can: how many CAN frames per second the driver logic handles. (1) The state machine alone:
 * a command -> two frames, two replies and a pitch frame -> one state, in memory. (2) The same bus
 * cycle through the socketpair transport against the virtual CAN robot with a toy plant. Prints
 * figures; asserts nothing about time. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "common/proc.h"
#include "drivers/can_driver.h"
#include "drivers/can_transport.h"
#include "sim/vcan/vcan.h"

typedef struct { double th[3], thd[3]; } toy_t;
static int toy_step(void *c, const double tau[2])
{
    toy_t *t = c;
    for (int j = 0; j < 2; j++) {
        t->thd[1 + j] += tau[j] * 0.01;
        t->th[1 + j] += t->thd[1 + j] * 0.001;
    }
    return 0;
}
static void toy_read(void *c, double th[3], double thd[3])
{
    toy_t *t = c;
    memcpy(th, t->th, sizeof t->th);
    memcpy(thd, t->thd, sizeof t->thd);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static hrl_can_t D;
static hrl_vcan_t V;

/* the driver through start-up, directly wired to the robot (no sockets) */
static void start(hrl_can_cfg_t *c, hrl_vcan_params_t *vp, toy_t *toy, int64_t *now)
{
    hrl_vcan_init(&V, vp, (hrl_vcan_plant_t){toy, toy_step, toy_read, NULL}, *now);
    hrl_can_init(&D, c, *now);
    for (int i = 0; i < 100 && D.state != HRL_CAN_STATUS_T_STATE_RUNNING; i++) {
        struct can_frame f;
        while (hrl_can_take_frame(&D, &f)) {
            hrl_can_sent(&D, true);
            hrl_vcan_on_frame(&V, &f, *now);
        }
        while (hrl_vcan_take_frame(&V, &f)) hrl_can_on_frame(&D, &f, *now);
        *now += 1000;
        hrl_can_tick(&D, *now);
        hrl_vcan_poll(&V, *now);
    }
}

int main(void)
{
    hrl_can_cfg_t c;
    hrl_can_cfg_default(&c);
    c.armed = true; /* motor mode after the probe, as hrl-can --armed */
    hrl_vcan_params_t vp;
    hrl_vcan_params_default(&vp);
    vp.bus = c;
    toy_t toy = {{0.2, 0, 0}, {0, 0, 0}};
    int64_t now = 1000000;

    /* (1) logic only: the robot's answer frames are precomputed, so only the driver is timed */
    start(&c, &vp, &toy, &now);
    struct can_frame replies[3];
    int nrep = 0;
    {
        hrl_robot_state_t s;
        while (hrl_can_take_state(&D, &s)) {}
        hrl_joint_command_t cmd = {.tick = D.states, .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE, .tau = {1, -1}};
        hrl_can_on_command(&D, &cmd, now);
        struct can_frame f;
        while (hrl_can_take_frame(&D, &f)) {
            hrl_can_sent(&D, true);
            hrl_vcan_on_frame(&V, &f, now);
        }
        while (nrep < 3 && hrl_vcan_take_frame(&V, &replies[nrep])) nrep++;
        for (int k = 0; k < nrep; k++) hrl_can_on_frame(&D, &replies[k], now);
    }
    const long N = 2000000;
    long frames = 0, states = 0;
    double t0 = now_s();
    for (long i = 0; i < N; i++) {
        hrl_joint_command_t cmd = {.tick = D.states, .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE,
                                   .tau = {sin(i * 1e-3), cos(i * 1e-3)}};
        hrl_can_on_command(&D, &cmd, now);
        struct can_frame f;
        while (hrl_can_take_frame(&D, &f)) {
            hrl_can_sent(&D, true);
            frames++;
        }
        for (int k = 0; k < nrep; k++) hrl_can_on_frame(&D, &replies[k], now);
        frames += nrep;
        hrl_robot_state_t s;
        states += hrl_can_take_state(&D, &s);
        if (i % 1000 == 0) hrl_can_tick(&D, now += 1000);
    }
    double dt = now_s() - t0;
    printf("bench_can: driver logic alone: %ld bus cycles (%d frames each) in %.3f s: %.2f M frames/s, "
           "%.0f k states/s (%.0f ns a cycle), rejected %lld\n",
           N, 2 + nrep, dt, frames / dt / 1e6, states / dt / 1e3, dt / N * 1e9, (long long)D.rejected);

    /* (2) through the socketpair: driver and robot in one thread, each frame a real send and read */
    hrl_can_tp_t a, b;
    if (hrl_can_tp_pair(&a, &b) < 0) {
        perror("socketpair");
        return 1;
    }
    now = 1000000;
    start(&c, &vp, &toy, &now);
    const long M = 200000;
    frames = states = 0;
    t0 = now_s();
    for (long i = 0; i < M; i++) {
        hrl_robot_state_t s;
        hrl_joint_command_t cmd = {.tick = D.states, .mode = HRL_JOINT_COMMAND_T_MODE_TORQUE,
                                   .tau = {0.1 * sin(i * 1e-3), 0.1 * cos(i * 1e-3)}};
        hrl_can_on_command(&D, &cmd, now);
        struct can_frame f;
        while (hrl_can_take_frame(&D, &f)) hrl_can_sent(&D, hrl_can_tp_send(&a, &f) == 1);
        while (hrl_can_tp_recv(&b, &f) == 1) {
            frames++;
            hrl_vcan_on_frame(&V, &f, now);
        }
        while (hrl_vcan_take_frame(&V, &f)) hrl_can_tp_send(&b, &f);
        while (hrl_can_tp_recv(&a, &f) == 1) {
            frames++;
            hrl_can_on_frame(&D, &f, now);
        }
        states += hrl_can_take_state(&D, &s);
        if (i % 1000 == 0) hrl_can_tick(&D, now += 1000);
    }
    dt = now_s() - t0;
    printf("bench_can: socketpair + virtual robot (toy plant): %ld bus cycles in %.3f s: %.0f k frames/s, "
           "%.0f k cycles/s (%.1f us a cycle), states %ld\n",
           M, dt, frames / dt / 1e3, M / dt / 1e3, dt / M * 1e6, states);
    printf("bench_can: watchdog by construction: zero torque %d periods (%.1f ms) after the last fresh "
           "command, damping %d periods later, disabled %d periods after that\n",
           c.wd_zero_periods, c.wd_zero_periods * c.period_us / 1e3, c.wd_damp_periods, c.wd_disable_periods);
    hrl_can_tp_close(&a);
    hrl_can_tp_close(&b);
    return states == M ? 0 : 1;
}
