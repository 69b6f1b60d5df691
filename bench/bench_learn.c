/* Cost of the learning core on this machine: one 100 Hz actor-critic step (two-joint: 6 inputs,
 * 2 outputs) and one step that allocates a unit, at 50, 200 and 800 units; and the INGnet
 * evaluation and update in Eigen beside the same maths in plain C loops; and, for the open points
 * of docs/learning.md, episodes to learn the point-mass task of test_actor_critic over 10 seeds
 * for each reading (critic_init target/value, rates per step/second). Prints figures only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/rng.h"
#include "learn/actor_critic.h"
#include "learn/ingnet.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

#define REPS 7
static double median(double *v)
{
    qsort(v, REPS, sizeof *v, cmp);
    return v[REPS / 2];
}

static void random_state(hrl_rng_t *r, double *x)
{
    for (int i = 0; i < 6; i++) x[i] = (i < 3 ? 1.5 : 6.0) * (2 * hrl_rng_uniform(r) - 1);
}

/* A two-joint module with K units spread over the state space. */
static hrl_ac_t *module_with(int K, double a_min, int capacity, hrl_rng_t *r)
{
    hrl_ac_params_t p;
    hrl_ac_params_default(&p);
    p.capacity = capacity;
    p.a_min = a_min;
    hrl_ac_t *ac = hrl_ac_new(&p, 6, 2);
    for (int k = 0; k < K; k++) {
        double x[6], v = hrl_rng_gauss(r), w[2] = {hrl_rng_gauss(r), hrl_rng_gauss(r)};
        random_state(r, x);
        hrl_ingnet_add(hrl_ac_critic(ac), x, &v);
        hrl_ingnet_add(hrl_ac_actor(ac), x, w);
    }
    return ac;
}

static volatile double sink;

/* The point mass of tests/unit/test_actor_critic.c: reach |p| < 0.05 from p = -1. */
static double h(double u) { return (2.0 / M_PI) * atan((M_PI / 2.0) * u); }
static void pm_move(double *x, double u)
{
    for (int i = 0; i < 10; i++) {
        x[1] += (2.0 * u - 0.5 * x[1]) * 0.001;
        x[0] += x[1] * 0.001;
    }
}
static int pm_episode(hrl_ac_t *ac, hrl_rng_t *rng, int learn, int *steps)
{
    double x[2] = {-1.0, 0.0}, r = 0.0;
    hrl_ac_out_t o;
    if (learn) hrl_ac_begin(ac, rng);
    for (int k = 0; k < 1000; k++) {
        *steps = k;
        if (k) r = exp(-x[0] * x[0]) - 1.0;
        if (fabs(x[0]) < 0.05 || fabs(x[0]) > 2.5) {
            int ok = fabs(x[0]) < 0.05;
            if (learn) hrl_ac_end(ac, r, ok ? exp(-x[1] * x[1] / 0.25) : -1.5, 1);
            return ok;
        }
        double u, f;
        if (learn) {
            hrl_ac_step(ac, x, r, 0.5, rng, &o);
            u = h(o.f[0] + o.sigma * o.n[0]);
        } else {
            hrl_ac_value(ac, x, &f);
            u = h(f);
        }
        pm_move(x, u);
    }
    if (learn) hrl_ac_end(ac, r, 0, 0);
    return 0;
}
/* Episodes until the noiseless policy reaches within 1.5 s, or -1 within 1000. */
static int pm_learn(int critic_init, int per_second, uint64_t seed)
{
    hrl_ac_params_t p;
    hrl_ac_params_default(&p);
    p.critic_init = critic_init;
    p.rate_per_second = per_second;
    p.capacity = 500;
    hrl_ac_t *ac = hrl_ac_new(&p, 2, 1);
    hrl_rng_t rng;
    hrl_rng_seed(&rng, seed);
    int first = -1, steps;
    for (int ep = 1; ep <= 1000 && first < 0; ep++) {
        pm_episode(ac, &rng, 1, &steps);
        if (ep % 5 == 0 && pm_episode(ac, &rng, 0, &steps) && steps <= 150) first = ep;
    }
    hrl_ac_free(ac);
    return first;
}

int main(void)
{
    static const int Ks[3] = {50, 200, 800};
    double step_us[3], alloc_us[3];
    hrl_rng_t r;
    hrl_rng_seed(&r, 1);
    printf("bench_learn: median of %d repeats; CLOCK_MONOTONIC; 2-core shared machine\n", REPS);
    printf("%-7s %14s %16s %14s\n", "units", "ac step us", "alloc step us", "ingnet_add us");
    for (int i = 0; i < 3; i++) {
        const int K = Ks[i];
        /* plain steps: a_min = 0 so nothing is allocated and K stays fixed */
        hrl_ac_t *ac = module_with(K, 0.0, K + 1, &r);
        hrl_ac_begin(ac, &r);
        double t[REPS], x[6];
        hrl_ac_out_t o;
        const int N = 20000 / (1 + K / 200);
        for (int rep = 0; rep < REPS; rep++) {
            double t0 = now_s();
            for (int n = 0; n < N; n++) {
                random_state(&r, x);
                hrl_ac_step(ac, x, -0.5, 0.5, &r, &o);
            }
            t[rep] = (now_s() - t0) / N * 1e6;
        }
        step_us[i] = median(t);
        hrl_ac_free(ac);
        /* allocating steps: a_min above 1 makes every step add a unit (at x_{k-1}); 20 steps
         * move K by 20, so each batch starts again from K units */
        double ta[REPS], tadd[REPS];
        for (int rep = 0; rep < REPS; rep++) {
            ac = module_with(K, 1.01, K + 32, &r);
            hrl_ac_begin(ac, &r);
            random_state(&r, x);
            hrl_ac_step(ac, x, -0.5, 0.5, &r, &o);
            double t0 = now_s();
            for (int n = 0; n < 20; n++) {
                random_state(&r, x);
                hrl_ac_step(ac, x, -0.5, 0.5, &r, &o);
            }
            ta[rep] = (now_s() - t0) / 20 * 1e6;
            if (hrl_ac_units(ac) != K + 20) fprintf(stderr, "bench: allocation did not happen\n");
            /* the bare insertion, for scale */
            double w[2] = {0, 0};
            t0 = now_s();
            for (int n = 0; n < 10; n++) hrl_ingnet_add(hrl_ac_actor(ac), x, w);
            tadd[rep] = (now_s() - t0) / 10 * 1e6;
            hrl_ac_free(ac);
        }
        alloc_us[i] = median(ta);
        printf("%-7d %14.2f %16.2f %14.3f\n", K, step_us[i], alloc_us[i], median(tadd));
    }
    printf("growth 50 -> 800 units (16x): step x%.1f, allocating step x%.1f; "
           "per unit %.1f ns/step\n", step_us[2] / step_us[0], alloc_us[2] / alloc_us[0],
           (step_us[2] - step_us[0]) / 750 * 1e3);
    printf("budget: a 100 Hz step has 10000 us; at 800 units the step uses %.2f%% of it\n",
           step_us[2] / 100.0);

    printf("\nINGnet, 6 inputs: ingnet.cpp (kernel %s) beside plain C loops (ingnet_ref.c)\n",
           hrl_ingnet_kernel_name(hrl_ingnet_kernel()));
    printf("%-7s %12s %12s %14s %14s\n", "units", "eval lib", "eval C", "update lib",
           "update C");
    for (int i = 0; i < 3; i++) {
        const int K = Ks[i], m = 2;
        hrl_ac_t *ac = module_with(K, 0.0, K, &r);
        hrl_ingnet_t *net = hrl_ac_actor(ac);
        double *b = malloc(sizeof(double) * K), *w = malloc(sizeof(double) * K * m);
        memcpy(w, hrl_ingnet_weights_c(net), sizeof(double) * K * m);
        const double *mu = hrl_ingnet_params(net)->mu, *C = hrl_ingnet_centers(net);
        const int N = 40000 / (1 + K / 100);
        double te[REPS], tc[REPS], ue[REPS], uc[REPS], x[6], y[2], g[2] = {0.1, -0.1};
        for (int rep = 0; rep < REPS; rep++) {
            random_state(&r, x);
            double t0 = now_s();
            for (int n = 0; n < N; n++) {
                x[n % 6] += 1e-3;
                hrl_ingnet_eval(net, x, y, b);
                sink = y[0];
            }
            te[rep] = (now_s() - t0) / N * 1e6;
            t0 = now_s();
            for (int n = 0; n < N; n++) {
                x[n % 6] += 1e-3;
                hrl_ingnet_ref_basis(C, mu, K, 6, x, b);
                hrl_ingnet_ref_output(w, K, m, b, y);
                sink = y[0];
            }
            tc[rep] = (now_s() - t0) / N * 1e6;
            t0 = now_s();
            for (int n = 0; n < N; n++) hrl_ingnet_update(net, b, g, 1e-6);
            ue[rep] = (now_s() - t0) / N * 1e6;
            t0 = now_s();
            for (int n = 0; n < N; n++) hrl_ingnet_ref_update(w, K, m, b, g, 1e-6);
            uc[rep] = (now_s() - t0) / N * 1e6;
        }
        printf("%-7d %10.2fus %10.2fus %12.3fus %12.3fus\n", K, median(te), median(tc),
               median(ue), median(uc));
        free(b);
        free(w);
        hrl_ac_free(ac);
    }

    /* the kernels of hrl_ingnet_basis and hrl_ingnet_update (issue 19): all give the same bits
     * (test_ingnet); here their cost, interleaved rep by rep, as ratios to the Eigen reference */
    printf("\nINGnet kernels, 6 inputs, 2 outputs: us per basis+output and per update; ratio to "
           "eigen in the same run (in use: %s)\n", hrl_ingnet_kernel_name(hrl_ingnet_kernel()));
    static const int kern[3] = {HRL_INGNET_KERNEL_EIGEN, HRL_INGNET_KERNEL_PLAIN,
                                HRL_INGNET_KERNEL_AVX2};
    printf("%-7s %-6s %12s %8s %12s %8s\n", "units", "kernel", "eval", "/eigen", "update",
           "/eigen");
    for (int i = 0; i < 3; i++) {
        const int K = Ks[i];
        hrl_ac_t *ac = module_with(K, 0.0, K, &r);
        hrl_ingnet_t *net = hrl_ac_actor(ac);
        double *b = malloc(sizeof(double) * K), x[6], y[2], g[2] = {0.1, -0.1};
        const int N = 40000 / (1 + K / 100);
        double te[3][REPS], tu[3][REPS];
        int have[3];
        for (int k = 0; k < 3; k++) have[k] = hrl_ingnet_set_kernel(kern[k]) == 0;
        for (int rep = 0; rep < REPS; rep++)
            for (int k = 0; k < 3; k++) {
                if (!have[k]) continue;
                hrl_ingnet_set_kernel(kern[k]);
                random_state(&r, x);
                double t0 = now_s();
                for (int n = 0; n < N; n++) {
                    x[n % 6] += 1e-3;
                    hrl_ingnet_eval(net, x, y, b);
                    sink = y[0];
                }
                te[k][rep] = (now_s() - t0) / N * 1e6;
                t0 = now_s();
                for (int n = 0; n < N; n++) hrl_ingnet_update(net, b, g, 1e-9);
                tu[k][rep] = (now_s() - t0) / N * 1e6;
            }
        double e0 = median(te[0]), u0 = median(tu[0]);
        for (int k = 0; k < 3; k++) {
            if (!have[k]) {
                printf("%-7d %-6s %12s (not on this CPU)\n", K, hrl_ingnet_kernel_name(kern[k]), "-");
                continue;
            }
            double e = median(te[k]), u = median(tu[k]);
            printf("%-7d %-6s %10.2fus %8.2f %10.3fus %8.2f\n", K, hrl_ingnet_kernel_name(kern[k]),
                   e, e / e0, u, u / u0);
        }
        free(b);
        hrl_ac_free(ac);
    }
    hrl_ingnet_set_kernel(HRL_INGNET_KERNEL_AUTO);

    printf("\npoint mass, episodes to learn (seeds 1..10; -1: not within 1000)\n");
    static const struct { int init, per_s; const char *name; } v[3] = {
        {HRL_AC_INIT_TARGET, 0, "critic_init=target rate_per=step  "},
        {HRL_AC_INIT_VALUE, 0, "critic_init=value  rate_per=step  "},
        {HRL_AC_INIT_TARGET, 1, "critic_init=target rate_per=second"}};
    for (int i = 0; i < 3; i++) {
        int ok = 0;
        double sum = 0;
        printf("%s:", v[i].name);
        for (uint64_t seed = 1; seed <= 10; seed++) {
            int e = pm_learn(v[i].init, v[i].per_s, seed);
            printf(" %d", e);
            if (e > 0) ok++, sum += e;
        }
        printf("  | learnt %d/10, mean %.0f episodes\n", ok, ok ? sum / ok : 0.0);
    }
    return 0;
}
