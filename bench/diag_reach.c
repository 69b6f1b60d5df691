/* Diagnostic for docs/notebook/investigation-standup.md: from lying, what the servo's PD law (eq. 18) plus a
 * given learned term u (or low-pass noise like the actor's) reaches in the simulator, and when the
 * learner's kinematic fall rule would end the trial. Not a test; prints a table. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "common/rng.h"
#include "common/robot.h"
#include "control/servo.h"
#include "sim/sim.h"

typedef struct {
    double min_d[32];     /* deg, closest approach to each cell in upper coordinates */
    double t_reach[32];   /* s, first time within `reach` of the cell (-1 never) */
    double min_thm;       /* deg */
    double max_head;      /* m */
    double t_fall;        /* s, first time the kinematic fall rule fires (-1 never) */
    double t_fall_c;      /* s, the same with the contact rule */
} run_t;

static double cellX[32][3];
static hrl_robot_t robot;
static int open_loop; /* u0 are raw torques (N m) for t < T0, then the PD law with u = 0 */
static double h_ground = 0.05, h_leave = 0.10, reach = 10.0;

static void cells_init(void)
{
    for (int c = 0; c < 32; c++) {
        int im = c % 4, i1 = (c / 4) % 4, i2 = c / 16;
        cellX[c][0] = 30.0 * im;
        cellX[c][1] = -150.0 + 50.0 * i1;
        cellX[c][2] = 25.0 * i2;
    }
}

/* u_fn gives the learned term for joint j at time t (held over 10 ms like the learner's output). */
typedef struct {
    int mode;            /* 0: constant u0 for t < T0 then 0; 1: low-pass noise of std sig */
    double u0[2], T0;
    double sig, tau_n;
    hrl_rng_t rng;
    double n[2];
} ugen_t;

static void simulate(hrl_sim_t *sim, const hrl_servo_params_t *sp, const double th_hat[2], ugen_t *g,
                     double T, run_t *r)
{
    static const double zero[3] = {0, 0, 0};
    double lying[3] = {90 * HRL_DEG, 0, 0};
    /* DIAG_START="theta0 theta1 theta2" (deg) starts elsewhere, e.g. upright, to test holding */
    const char *env = getenv("DIAG_START");
    if (env && sscanf(env, "%lf %lf %lf", &lying[0], &lying[1], &lying[2]) == 3)
        for (int i = 0; i < 3; i++) lying[i] *= HRL_DEG;
    hrl_sim_reset(sim, lying, zero);
    for (int c = 0; c < 32; c++) r->min_d[c] = 1e9, r->t_reach[c] = -1;
    r->min_thm = 1e9, r->max_head = 0, r->t_fall = r->t_fall_c = -1;
    int head_left = 0, hip_left = 0, head_left_c = 0, hip_left_c = 0;
    double u[2] = {0, 0};
    double rho = exp(-0.01 / g->tau_n), gain = sqrt(1 - rho * rho);
    if (g->mode == 1)
        for (int j = 0; j < 2; j++) g->n[j] = hrl_rng_gauss(&g->rng);
    int nt = (int)(T / 0.001 + 0.5);
    for (int k = 0; k <= nt; k++) {
        hrl_robot_state_t st;
        memset(&st, 0, sizeof st);
        hrl_sim_read(sim, &st);
        double t = k * 0.001;
        if (k % 10 == 0) {
            double X[3];
            hrl_kin_posture(&robot, st.theta, X);
            for (int i = 0; i < 3; i++) X[i] /= HRL_DEG;
            double ankle = hrl_kin_ankle_height(&robot, st.theta);
            double head = hrl_kin_head_height(&robot, st.theta, ankle);
            double hip = hrl_kin_hip_height(&robot, st.theta, ankle);
            if (fabs(X[0]) < r->min_thm) r->min_thm = fabs(X[0]); /* |theta_m|: it wraps past 180 */
            if (head > r->max_head) r->max_head = head;
            head_left |= head > h_leave;
            hip_left |= hip > h_leave;
            if (r->t_fall < 0 && ((head_left && head < h_ground) || (hip_left && hip < h_ground)))
                r->t_fall = t;
            int hd = (st.contacts & HRL_ROBOT_STATE_T_CONTACT_HEAD) != 0;
            int hp = (st.contacts & HRL_ROBOT_STATE_T_CONTACT_HIP) != 0;
            head_left_c |= !hd && head > h_leave;
            hip_left_c |= !hp && hip > h_leave;
            if (r->t_fall_c < 0 && ((head_left_c && hd) || (hip_left_c && hp))) r->t_fall_c = t;
            for (int c = 0; c < 32; c++) {
                double d = 0;
                for (int i = 0; i < 3; i++) d += (X[i] - cellX[c][i]) * (X[i] - cellX[c][i]);
                d = sqrt(d);
                if (d < r->min_d[c]) r->min_d[c] = d;
                if (d < reach && r->t_reach[c] < 0) r->t_reach[c] = t;
            }
            if (g->mode == 0) {
                for (int j = 0; j < 2; j++) u[j] = t < g->T0 ? g->u0[j] : 0.0;
            } else {
                for (int j = 0; j < 2; j++) {
                    g->n[j] = rho * g->n[j] + gain * hrl_rng_gauss(&g->rng);
                    u[j] = g->sig * g->n[j];
                }
            }
        }
        if (k == nt) break;
        double q[2] = {st.theta[1], st.theta[2]}, qd[2] = {st.theta_dot[1], st.theta_dot[2]};
        double tau[2];
        hrl_servo_law(sp, th_hat, u, q, qd, tau);
        if (open_loop && k * 0.001 < g->T0) {
            tau[0] = g->u0[0], tau[1] = g->u0[1];
        } else if (open_loop) {
            double z[2] = {0, 0};
            hrl_servo_law(sp, th_hat, z, q, qd, tau);
        }
        hrl_sim_step(sim, tau);
    }
}

static void usage(void)
{
    fprintf(stderr,
            "Usage: diag_reach pd [T]                      PD alone to every cell, T s (2)\n"
            "       diag_reach u CELL UHIP UKNEE T0 [T]    u held for T0 s, then 0; target CELL\n"
            "       diag_reach noise CELL SIG N [T] [TAU_N] N episodes of low-pass noise u\n"
            "       diag_reach step CELL UHIP UKNEE T0 [T] time series every 20 ms\n"
            "       diag_reach open CELL TAUHIP TAUKNEE T0 [T] raw torques for T0, then PD to CELL\n"
            "Extra: --set sec.key=val (servo, robot, sim keys)\n");
    exit(1);
}

int main(int argc, char **argv)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    char *pos[16];
    int np = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--set") && i + 1 < argc) {
            if (hrl_cfg_set(cfg, argv[++i]) < 0) usage();
        } else if (np < 16) {
            pos[np++] = argv[i];
        }
    }
    if (np < 1) usage();
    hrl_sim_params_t simp;
    hrl_servo_params_t sp;
    if (hrl_sim_params_from_config(&simp, cfg) < 0 || hrl_servo_params_from_config(&sp, cfg) < 0) {
        fprintf(stderr, "diag_reach: bad config\n");
        return 1;
    }
    h_ground = hrl_cfg_double(cfg, "trial", "h_ground_m", 0.05, 0, 1);
    h_leave = hrl_cfg_double(cfg, "trial", "h_leave_m", 0.10, 0, 1);
    robot = simp.robot;
    cells_init();
    hrl_sim_t *sim = hrl_sim_new(&simp);
    if (!sim) return 1;
    run_t r;
    ugen_t g;
    memset(&g, 0, sizeof g);
    g.tau_n = 0.1;
    if (!strcmp(pos[0], "pd")) {
        double T = np > 1 ? atof(pos[1]) : 2.0;
        printf("target  theta_m th1 th2 | min_dist_deg t_reach_s | min_theta_m max_head_m "
               "t_fall_kin t_fall_contact | reached_cells(theta_m)\n");
        for (int c = 0; c < 32; c++) {
            double th[2] = {cellX[c][1] * HRL_DEG, cellX[c][2] * HRL_DEG};
            simulate(sim, &sp, th, &g, T, &r);
            printf("%2d  %4.0f %5.0f %3.0f | %6.1f %6.2f | %6.1f %5.3f %6.2f %6.2f |", c, cellX[c][0],
                   cellX[c][1], cellX[c][2], r.min_d[c], r.t_reach[c], r.min_thm, r.max_head,
                   r.t_fall, r.t_fall_c);
            for (int d = 0; d < 32; d++)
                if (r.t_reach[d] >= 0 && d != 15) printf(" %d(%.0f)", d, cellX[d][0]);
            printf("\n");
        }
    } else if (!strcmp(pos[0], "u") || !strcmp(pos[0], "step") || !strcmp(pos[0], "open")) {
        open_loop = !strcmp(pos[0], "open");
        if (np < 5) usage();
        int c = atoi(pos[1]);
        g.u0[0] = atof(pos[2]), g.u0[1] = atof(pos[3]), g.T0 = atof(pos[4]);
        double T = np > 5 ? atof(pos[5]) : 2.0;
        double th[2] = {cellX[c][1] * HRL_DEG, cellX[c][2] * HRL_DEG};
        if (strcmp(pos[0], "u")) {
            /* time series: rerun with growing horizons is wasteful but simple enough here */
            for (double Tk = 0.02; Tk <= T + 1e-9; Tk += 0.02) {
                simulate(sim, &sp, th, &g, Tk, &r);
                hrl_sim_truth_t tr;
                hrl_sim_truth(sim, &tr);
                double X[3];
                hrl_kin_posture(&robot, tr.theta, X);
                double tau[2], q[2] = {tr.theta[1], tr.theta[2]}, qd[2] = {tr.theta_dot[1], tr.theta_dot[2]};
                double uu[2] = {Tk < g.T0 ? g.u0[0] : 0, Tk < g.T0 ? g.u0[1] : 0};
                hrl_servo_law(&sp, th, uu, q, qd, tau);
                if (open_loop && Tk < g.T0) tau[0] = uu[0], tau[1] = uu[1];
                printf("t=%.2f theta_m=%6.1f th0=%6.1f th1=%7.1f th2=%6.1f head=%.3f hip=%.3f tau=(%6.1f,%6.1f)\n",
                       Tk, X[0] / HRL_DEG, tr.theta[0] / HRL_DEG, X[1] / HRL_DEG, X[2] / HRL_DEG, tr.head_z, tr.hip_z, tau[0],
                       tau[1]);
            }
            printf("over %g s: min |theta_m| %.1f, t_fall_kin %.2f, closest approach (deg) to cells:", T,
                   r.min_thm, r.t_fall);
            for (int d = 0; d < 32; d++) printf(" %d:%.1f", d, r.min_d[d]);
            printf("\n");
            return 0;
        }
        simulate(sim, &sp, th, &g, T, &r);
        printf("u=(%g,%g) for %g s, target %d: min_theta_m %.1f max_head %.3f t_fall_kin %.2f "
               "t_fall_contact %.2f\n  reached:",
               g.u0[0], g.u0[1], g.T0, c, r.min_thm, r.max_head, r.t_fall, r.t_fall_c);
        for (int d = 0; d < 32; d++)
            if (r.t_reach[d] >= 0 && d != 15) printf(" %d(%.0f,%.0f,%.0f)@%.2f", d, cellX[d][0], cellX[d][1], cellX[d][2], r.t_reach[d]);
        printf("\n");
    } else if (!strcmp(pos[0], "noise")) {
        if (np < 4) usage();
        int c = atoi(pos[1]);
        g.mode = 1;
        g.sig = atof(pos[2]);
        int n = atoi(pos[3]);
        double T = np > 4 ? atof(pos[4]) : 2.0;
        if (np > 5) g.tau_n = atof(pos[5]);
        hrl_rng_seed(&g.rng, 12345);
        double th[2] = {cellX[c][1] * HRL_DEG, cellX[c][2] * HRL_DEG};
        int cnt[32] = {0}, n60_before = 0, ntarget = 0, n60 = 0, n30 = 0, nfall = 0, nfall_before = 0;
        double best = 1e9;
        for (int e = 0; e < n; e++) {
            simulate(sim, &sp, th, &g, T, &r);
            int any60 = 0, any30 = 0, b60 = 0;
            double tf = r.t_fall < 0 ? 1e9 : r.t_fall;
            double first_reach = 1e9;
            for (int d = 0; d < 32; d++)
                if (r.t_reach[d] >= 0 && d != 15) {
                    cnt[d]++;
                    if (cellX[d][0] <= 60) any60 = 1;
                    if (cellX[d][0] <= 30) any30 = 1;
                    if (r.t_reach[d] < first_reach) first_reach = r.t_reach[d];
                    if (cellX[d][0] <= 60 && r.t_reach[d] < tf) b60 = 1;
                }
            n60 += any60, n30 += any30, n60_before += b60;
            if (r.t_reach[c] >= 0 && r.t_reach[c] < tf) ntarget++;
            if (r.t_fall >= 0) nfall++;
            if (r.t_fall >= 0 && r.t_fall < first_reach) nfall_before++;
            if (r.min_thm < best) best = r.min_thm;
        }
        printf("noise sig=%g tau_n=%g target %d, %d episodes of %g s: any theta_m<=60 cell %d, <=30 %d, "
               "best theta_m %.1f, kin-fall %d (before any cell %d); "
               "before the fall: a theta_m<=60 cell %d, the target %d\n  cells:",
               g.sig, g.tau_n, c, n, T, n60, n30, best, nfall, nfall_before, n60_before, ntarget);
        for (int d = 0; d < 32; d++)
            if (cnt[d]) printf(" %d(%.0f):%d", d, cellX[d][0], cnt[d]);
        printf("\n");
    } else {
        usage();
    }
    hrl_sim_free(sim);
    hrl_cfg_free(cfg);
    return 0;
}
