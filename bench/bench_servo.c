/* bench_servo: what the servo costs per 1 ms tick in-process, with no LCM: the law alone, the
 * lockstep node path (state, and the learner's output on every 10th tick), and the clocked path.
 * Prints figures; asserts nothing about time. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "common/proc.h"
#include "control/servo.h"

static volatile double sink; /* keeps the results live */

int main(void)
{
    hrl_servo_params_t p;
    hrl_servo_params_default(&p);
    const long N = 2000000;

    double th[2] = {0.1, -0.2}, u[2] = {0.05, -0.03}, q[2], qd[2] = {0.3, -0.1}, tau[2];
    int64_t t0 = hrl_now_us();
    for (long i = 0; i < N; i++) {
        q[0] = 1e-7 * (double)i;
        q[1] = -q[0];
        hrl_servo_law(&p, th, u, q, qd, tau);
        sink += tau[0] + tau[1];
    }
    double law_ns = 1e3 * (double)(hrl_now_us() - t0) / (double)N;

    hrl_servo_t s;
    hrl_servo_init(&s, &p);
    hrl_robot_state_t st;
    memset(&st, 0, sizeof st);
    hrl_actor_output_t a;
    memset(&a, 0, sizeof a);
    a.active = 1;
    hrl_joint_command_t cmd;
    t0 = hrl_now_us();
    for (long k = 0; k < N; k++) {
        st.tick = k;
        st.theta[1] = 1e-7 * (double)k;
        if (hrl_servo_on_state(&s, &st, &cmd) == 0) {
            a.tick = k;
            hrl_servo_on_actor(&s, &a, &cmd);
        }
        sink += cmd.tau[0];
    }
    double lock_ns = 1e3 * (double)(hrl_now_us() - t0) / (double)N;

    p.clocked = 1;
    hrl_servo_init(&s, &p);
    t0 = hrl_now_us();
    for (long k = 0; k < N; k++) {
        st.tick = k;
        hrl_servo_on_state_at(&s, &st, k, &cmd);
        hrl_servo_clocked(&s, k + 100, &cmd);
        sink += cmd.tau[1];
    }
    double clk_ns = 1e3 * (double)(hrl_now_us() - t0) / (double)N;

    printf("bench_servo: law (both joints) %.1f ns; lockstep tick (state + output every 10th) %.1f ns;"
           " clocked period (state + command) %.1f ns; %ld iterations each\n",
           law_ns, lock_ns, clk_ns, N);
    printf("bench_servo: that is %.4f %% of a 1 ms period for a clocked tick\n", clk_ns / 1e4);
    return isfinite(sink) ? 0 : 1;
}
