/* Benchmark of the simulator: 1 ms steps per second and the real-time factor on one core, for the
 * two-joint robot lying on the ground under a sinusoidal PD torque pattern (contacts come and go),
 * with each ODE stepper; then the peak resident memory. Prints figures, asserts nothing. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

#include "sim/sim.h"

static double now(clockid_t c)
{
    struct timespec t;
    clock_gettime(c, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void run(int stepper, const char *name, int steps)
{
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    p.stepper = stepper;
    hrl_sim_t *s = hrl_sim_new(&p);
    const double lying[3] = {M_PI / 2, 0, 0}, zero[3] = {0, 0, 0};
    hrl_sim_reset(s, lying, zero);
    hrl_robot_state_t m;
    double w0 = now(CLOCK_MONOTONIC), c0 = now(CLOCK_PROCESS_CPUTIME_ID);
    int contacts_changed = 0, last = -1;
    for (int k = 0; k < steps; k++) {
        double t = k * 1e-3;
        /* a PD servo (the paper's gains) to targets that sweep the hip and knee */
        double h = -1.2 + 1.0 * sin(2 * M_PI * 0.5 * t), kn = 0.2 + 0.2 * sin(2 * M_PI * 0.8 * t);
        hrl_sim_read(s, &m);
        double tau[2] = {14.9 * (h - m.theta[1]) - 0.97 * m.theta_dot[1],
                         14.9 * (kn - m.theta[2]) - 0.97 * m.theta_dot[2]};
        for (int j = 0; j < 2; j++) tau[j] = fmax(-24, fmin(24, tau[j]));
        hrl_sim_step(s, tau);
        if (m.contacts != last) contacts_changed++, last = m.contacts;
    }
    double wall = now(CLOCK_MONOTONIC) - w0, cpu = now(CLOCK_PROCESS_CPUTIME_ID) - c0;
    printf("bench_sim: %-6s %d steps: %.0f steps/s (CPU), real-time factor %.1f (CPU) / %.1f (wall); "
           "%.2f us per step; contact set changed %d times\n",
           name, steps, steps / cpu, steps * 1e-3 / cpu, steps * 1e-3 / wall, 1e6 * cpu / steps,
           contacts_changed);
    hrl_sim_free(s);
}

int main(int argc, char **argv)
{
    int steps = argc > 1 ? atoi(argv[1]) : 60000;
    run(HRL_SIM_STEP_DIRECT, "direct", steps);
    run(HRL_SIM_STEP_QUICK, "quick", steps);
    double r0 = now(CLOCK_PROCESS_CPUTIME_ID);
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    hrl_sim_t *s = hrl_sim_new(&p);
    const double lying[3] = {M_PI / 2, 0, 0}, zero[3] = {0, 0, 0};
    for (int i = 0; i < 1000; i++) hrl_sim_reset(s, lying, zero);
    printf("bench_sim: reset (world rebuilt) %.1f us\n", 1e6 * (now(CLOCK_PROCESS_CPUTIME_ID) - r0) / 1000);
    hrl_sim_free(s);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("bench_sim: peak RSS %ld KiB\n", ru.ru_maxrss);
    return 0;
}
