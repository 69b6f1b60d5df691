/* Feasibility study for docs/notebook/feasibility-standup.md: is there a chain of the paper's grid sub-goals
 * (neighbour moves from (90,0,0) to (0,0,0)) that the eq. 18 servo, with one constant learned term u
 * per sub-goal, follows from lying and then holds upright for 4 s? Beam search over (cell, u) with the
 * simulator's state restored between branches; the best chains are re-run from the start to confirm. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "common/robot.h"
#include "control/servo.h"
#include "sim/sim.h"

#define NCELL 32
#define MAXD 8
#define MAXU 64
#define MAXBEAM 256

static double cellX[NCELL][3]; /* deg */
static hrl_robot_t robot;
static hrl_servo_params_t sp;
static hrl_sim_t *sim;
static double h_ground = 0.05, h_leave = 0.10, reach = 10.0, tbase = 2.0, hold_s = 4.0, up_thm = 45.0;
static double ugrid[MAXU][2];
static int nu;
static long nsims;
static int verbose; /* -c: print the state every 50 ms */
static double best_thm = 1e9; /* smallest |theta_m| seen before any fall with the head > 0.3 m, deg */

typedef struct { /* what restores the sim where a sub-goal was reached */
    double theta[3], theta_dot[3], height, v[2];
    int head_left, hip_left;
    double t;
} snap_t;

typedef struct {
    int n;                 /* sub-goals reached */
    int cell[MAXD];
    int ui[MAXD];          /* index into ugrid */
    double t_reach[MAXD];
    snap_t s;
    double score;
} node_t;

static void cells_init(void)
{
    for (int c = 0; c < NCELL; c++) {
        cellX[c][0] = 30.0 * (c % 4);
        cellX[c][1] = -150.0 + 50.0 * ((c / 4) % 4);
        cellX[c][2] = 25.0 * (c / 16);
    }
}

static int neighbours(int c, int out[26])
{
    int im = c % 4, i1 = (c / 4) % 4, i2 = c / 16, n = 0;
    for (int a = -1; a <= 1; a++)
        for (int b = -1; b <= 1; b++)
            for (int d = -1; d <= 1; d++) {
                if (!a && !b && !d) continue;
                int m = im + a, p = i1 + b, q = i2 + d;
                if (m < 0 || m > 3 || p < 0 || p > 3 || q < 0 || q > 1) continue;
                out[n++] = m + 4 * p + 16 * q;
            }
    return n;
}

static void take_snap(snap_t *s, int head_left, int hip_left, double t)
{
    hrl_sim_truth_t tr;
    hrl_sim_truth(sim, &tr);
    memcpy(s->theta, tr.theta, sizeof s->theta);
    memcpy(s->theta_dot, tr.theta_dot, sizeof s->theta_dot);
    s->height = tr.ankle[1] - hrl_kin_ankle_height(&robot, tr.theta);
    /* the ankle's velocity = com velocity - d/dt (com relative to the ankle) */
    hrl_pose_t p0, p1;
    double eps = 1e-6, th1[3];
    for (int i = 0; i < 3; i++) th1[i] = tr.theta[i] + eps * tr.theta_dot[i];
    hrl_kin_pose(&robot, tr.theta, &p0);
    hrl_kin_pose(&robot, th1, &p1);
    for (int i = 0; i < 2; i++) s->v[i] = tr.com_vel[i] - (p1.com[i] - p0.com[i]) / eps;
    s->head_left = head_left, s->hip_left = hip_left, s->t = t;
}

static void start_snap(snap_t *s)
{
    memset(s, 0, sizeof *s);
    s->theta[0] = 90 * HRL_DEG;
}

/* Runs the servo towards `cell` with constant u from state s. Returns 1 reached (s updated), 0 time
 * out, -1 fall. `deadline` is the trial time limit. exact: s is the true start (no restore). */
static int segment(snap_t *s, int cell, const double u[2], double deadline, int restore, double *min_thm)
{
    if (restore) hrl_sim_reset_at(sim, s->theta, s->theta_dot, s->height, s->v);
    nsims++;
    double th_hat[2] = {cellX[cell][1] * HRL_DEG, cellX[cell][2] * HRL_DEG};
    int head_left = s->head_left, hip_left = s->hip_left;
    double t = s->t;
    for (long k = 0;; k++) {
        hrl_robot_state_t st;
        memset(&st, 0, sizeof st);
        hrl_sim_read(sim, &st);
        if (k % 10 == 0) {
            double X[3];
            hrl_kin_posture(&robot, st.theta, X);
            for (int i = 0; i < 3; i++) X[i] /= HRL_DEG;
            double ankle = hrl_kin_ankle_height(&robot, st.theta);
            double head = hrl_kin_head_height(&robot, st.theta, ankle);
            double hip = hrl_kin_hip_height(&robot, st.theta, ankle);
            head_left |= head > h_leave;
            hip_left |= hip > h_leave;
            if ((head_left && head < h_ground) || (hip_left && hip < h_ground)) return -1;
            if (verbose && k % 50 == 0)
                printf("  t=%.2f goal %2d X=(%6.1f,%7.1f,%6.1f) head %.3f hip %.3f\n", t, cell, X[0], X[1],
                       X[2], head, hip);
            if (fabs(X[0]) < *min_thm) *min_thm = fabs(X[0]);
            /* folded heaps (knee at its stop, head on the ground) also have theta_m ~ 0: count
             * only postures with the head up */
            if (head > 0.3 && fabs(X[0]) < best_thm) {
                best_thm = fabs(X[0]);
                if (getenv("DIAG_DEBUG"))
                    printf("  best |theta_m| %.1f at t %.2f: cell %d u (%g,%g) X (%.1f,%.1f,%.1f) head %.3f\n",
                           best_thm, t, cell, u[0], u[1], X[0], X[1], X[2], head);
            }
            double d = 0;
            for (int i = 0; i < 3; i++) d += (X[i] - cellX[cell][i]) * (X[i] - cellX[cell][i]);
            if (sqrt(d) < reach) {
                take_snap(s, head_left, hip_left, t);
                return 1;
            }
            if (t >= deadline) return 0;
        }
        double q[2] = {st.theta[1], st.theta[2]}, qd[2] = {st.theta_dot[1], st.theta_dot[2]};
        double tau[2];
        hrl_servo_law(&sp, th_hat, u, q, qd, tau);
        hrl_sim_step(sim, tau);
        t += 0.001;
    }
}

/* After the final sub-goal: servo to (0,0) with constant u for hold_s; 1 if it stays upright (no
 * head/hip contact, no kinematic fall, |theta_m| < up_thm throughout). */
static int hold(snap_t *s, const double u[2], int restore, double *t_up)
{
    if (restore) hrl_sim_reset_at(sim, s->theta, s->theta_dot, s->height, s->v);
    nsims++;
    double th_hat[2] = {0, 0};
    int head_left = s->head_left, hip_left = s->hip_left;
    int nt = (int)(hold_s / 0.001 + 0.5);
    for (int k = 0; k < nt; k++) {
        hrl_robot_state_t st;
        memset(&st, 0, sizeof st);
        hrl_sim_read(sim, &st);
        double X[3];
        hrl_kin_posture(&robot, st.theta, X);
        double ankle = hrl_kin_ankle_height(&robot, st.theta);
        double head = hrl_kin_head_height(&robot, st.theta, ankle);
        double hip = hrl_kin_hip_height(&robot, st.theta, ankle);
        head_left |= head > h_leave;
        hip_left |= hip > h_leave;
        *t_up = k * 0.001;
        if (verbose && k % 250 == 0)
            printf("  hold t+%.2f X=(%6.1f,%7.1f,%6.1f) head %.3f hip %.3f contacts 0x%x\n", k * 0.001,
                   X[0] / HRL_DEG, X[1] / HRL_DEG, X[2] / HRL_DEG, head, hip, (unsigned)st.contacts);
        if ((head_left && head < h_ground) || (hip_left && hip < h_ground)) return 0;
        if (st.contacts & (HRL_ROBOT_STATE_T_CONTACT_HEAD | HRL_ROBOT_STATE_T_CONTACT_HIP)) return 0;
        if (fabs(X[0]) >= up_thm * HRL_DEG) return 0;
        double q[2] = {st.theta[1], st.theta[2]}, qd[2] = {st.theta_dot[1], st.theta_dot[2]};
        double tau[2];
        hrl_servo_law(&sp, th_hat, u, q, qd, tau);
        hrl_sim_step(sim, tau);
    }
    *t_up = hold_s;
    return 1;
}

/* Re-runs a chain from the start without any restore; returns the number of sub-goals reached in
 * order, and whether the hold with ugrid[hu] succeeded (hu < 0: no hold). */
static int replay(const node_t *nd, int hu, int *stood, double *t_up)
{
    double z[3] = {0, 0, 0}, lying[3] = {90 * HRL_DEG, 0, 0}, m = 1e9;
    hrl_sim_reset(sim, lying, z);
    snap_t s;
    start_snap(&s);
    int k;
    for (k = 0; k < nd->n; k++)
        if (segment(&s, nd->cell[k], ugrid[nd->ui[k]], tbase * (k + 1), 0, &m) != 1) break;
    *stood = 0;
    if (k == nd->n && hu >= 0) *stood = hold(&s, ugrid[hu], 0, t_up);
    return k;
}

static void print_chain(const node_t *nd)
{
    for (int k = 0; k < nd->n; k++) {
        int c = nd->cell[k];
        printf(" %d(%.0f,%.0f,%.0f)u=(%g,%g)@%.2f", c, cellX[c][0], cellX[c][1], cellX[c][2],
               ugrid[nd->ui[k]][0], ugrid[nd->ui[k]][1], nd->t_reach[k]);
    }
}

static int cmp_node(const void *a, const void *b)
{
    double x = ((const node_t *)a)->score, y = ((const node_t *)b)->score;
    return (x > y) - (x < y);
}

static int visited(const node_t *nd, int c)
{
    if (c == 15) return 1;
    for (int k = 0; k < nd->n; k++)
        if (nd->cell[k] == c) return 1;
    return 0;
}

static void usage(void)
{
    fprintf(stderr,
            "Usage: diag_feasible [-d DEPTH] [-b BEAM] [-p PER_CELL] [-S] [-V] [-u HIPVALS] [-k KNEEVALS]\n"
            "                     [--set sec.key=val ...]\n"
            "  beam search for a grid sub-goal chain (90,0,0) -> (0,0,0) that the eq. 18 servo with a\n"
            "  constant u per sub-goal follows and then holds upright for 4 s.\n"
            "  -d max sub-goals (6), -b beam width per depth (16), -p at most this many beam nodes per\n"
            "  cell (2), -S rank beam nodes by grid moves left to the goal first (default: by the\n"
            "  cell's theta_m, then arrival time, then speed), -V rank slow arrivals (joint-rate norm)\n"
            "  before the cell's theta_m, -c CELL:UH:UK,...[,:UH:UK] replays one chain (last: the hold\n"
            "  u) printing the state every 50 ms, -u/-k comma lists of u values per joint (-2,-1,0,1,2 and -2,-1,0,1,2).\n");
    exit(1);
}

static int parse_list(const char *s, double *v, int max)
{
    int n = 0;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", s);
    for (char *tok = strtok(buf, ","); tok && n < max; tok = strtok(NULL, ",")) v[n++] = atof(tok);
    return n;
}

int main(int argc, char **argv)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    int depth = 6, beam = 16, per_cell = 2, score_dist = 0, score_slow = 0;
    const char *chain = NULL;
    double uh[16] = {-2, -1, 0, 1, 2}, uk[16] = {-2, -1, 0, 1, 2};
    int nuh = 5, nuk = 5;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--set") && i + 1 < argc) {
            if (hrl_cfg_set(cfg, argv[++i]) < 0) usage();
        } else if (!strcmp(argv[i], "-d") && i + 1 < argc) {
            depth = atoi(argv[++i]);
        } else if (!strcmp(argv[i], "-b") && i + 1 < argc) {
            beam = atoi(argv[++i]);
        } else if (!strcmp(argv[i], "-c") && i + 1 < argc) {
            chain = argv[++i];
        } else if (!strcmp(argv[i], "-V")) {
            score_slow = 1;
        } else if (!strcmp(argv[i], "-S")) {
            score_dist = 1;
        } else if (!strcmp(argv[i], "-p") && i + 1 < argc) {
            per_cell = atoi(argv[++i]);
        } else if (!strcmp(argv[i], "-u") && i + 1 < argc) {
            nuh = parse_list(argv[++i], uh, 16);
        } else if (!strcmp(argv[i], "-k") && i + 1 < argc) {
            nuk = parse_list(argv[++i], uk, 16);
        } else {
            usage();
        }
    }
    if (depth < 1 || depth > MAXD || beam < 1 || beam > MAXBEAM / 2 || nuh < 1 || nuk < 1) usage();
    hrl_sim_params_t simp;
    if (hrl_sim_params_from_config(&simp, cfg) < 0 || hrl_servo_params_from_config(&sp, cfg) < 0) {
        fprintf(stderr, "diag_feasible: bad config\n");
        return 1;
    }
    h_ground = hrl_cfg_double(cfg, "trial", "h_ground_m", 0.05, 0, 1);
    h_leave = hrl_cfg_double(cfg, "trial", "h_leave_m", 0.10, 0, 1);
    tbase = hrl_cfg_double(cfg, "trial", "time_base_s", 2.0, 0.1, 100);
    robot = simp.robot;
    for (int a = 0; a < nuh; a++)
        for (int b = 0; b < nuk; b++) ugrid[nu][0] = uh[a], ugrid[nu][1] = uk[b], nu++;
    cells_init();
    sim = hrl_sim_new(&simp);
    if (!sim) return 1;

    /* the model reading: the sim's hinge angles must be the kinematic joint angles */
    {
        double th[3] = {30 * HRL_DEG, -40 * HRL_DEG, 20 * HRL_DEG}, z[3] = {0, 0, 0};
        hrl_sim_reset(sim, th, z);
        hrl_sim_truth_t tr;
        hrl_sim_truth(sim, &tr);
        printf("reading: hip_sign %+g knee_sign %+g foot_toe %g foot_heel %g; check hinge (%.2f, %.2f) "
               "truth (%.2f, %.2f) deg for (-40, 20)\n",
               robot.joint_sign[0], robot.joint_sign[1], robot.foot_toe, robot.foot_heel,
               tr.hinge_angle[0] / HRL_DEG, tr.hinge_angle[1] / HRL_DEG, tr.theta[1] / HRL_DEG,
               tr.theta[2] / HRL_DEG);
    }

    /* ... and the kinematic gravity torques must hold a posture in the sim (shank welded, no ground) */
    {
        hrl_sim_params_t wp = simp;
        wp.ground = false;
        wp.fixture = HRL_FIX_WELD_SHANK;
        hrl_sim_t *w = hrl_sim_new(&wp);
        double th[3] = {20 * HRL_DEG, -70 * HRL_DEG, 15 * HRL_DEG}, z[3] = {0, 0, 0}, tau[2], worst = 0;
        hrl_kin_gravity_torques(&robot, th, tau);
        hrl_sim_reset(w, th, z);
        for (int k = 0; k < 500; k++) {
            hrl_sim_step(w, tau);
            hrl_sim_truth_t tr;
            hrl_sim_truth(w, &tr);
            for (int j = 1; j < 3; j++) worst = fmax(worst, fabs(tr.theta[j] - th[j]));
        }
        printf("check: gravity torques (%.2f, %.2f) N m hold (20,-70,15) deg: drift %.2g rad in 0.5 s\n",
               tau[0], tau[1], worst);
        hrl_sim_free(w);
    }

    if (chain) { /* "CELL:UHIP:UKNEE,..." then the hold u as a last ":UHIP:UKNEE" entry */
        node_t nd;
        memset(&nd, 0, sizeof nd);
        char buf[512];
        snprintf(buf, sizeof buf, "%s", chain);
        double hu[2] = {0, 0};
        for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
            int c;
            double a, b;
            if (tok[0] == ':' && sscanf(tok, ":%lf:%lf", &a, &b) == 2) {
                hu[0] = a, hu[1] = b;
            } else if (sscanf(tok, "%d:%lf:%lf", &c, &a, &b) == 3 && c >= 0 && c < NCELL && nd.n < MAXD &&
                       nu < MAXU) {
                ugrid[nu][0] = a, ugrid[nu][1] = b;
                nd.cell[nd.n] = c, nd.ui[nd.n] = nu++, nd.n++;
            } else {
                usage();
            }
        }
        ugrid[nu][0] = hu[0], ugrid[nu][1] = hu[1];
        verbose = 1;
        int stood;
        double tup = 0;
        int k = replay(&nd, nu, &stood, &tup);
        printf("chain: %d/%d sub-goals reached, stood %d (upright %.2f s of %.0f)\n", k, nd.n, stood, tup,
               hold_s);
        return 0;
    }

    static node_t cur[MAXBEAM], next[MAXBEAM * 26 * 4];
    int ncur = 1;
    memset(&cur[0], 0, sizeof cur[0]);
    start_snap(&cur[0].s);
    double z3[3] = {0, 0, 0};
    node_t best_chain = cur[0];
    best_chain.score = 1e18;
    double best_cell_thm = 90;
    int found = 0;
    for (int d = 0; d < depth && ncur > 0 && !found; d++) {
        int nnext = 0;
        long cnt_reach = 0, cnt_fall = 0, cnt_to = 0;
        for (int b = 0; b < ncur && !found; b++) {
            const node_t *nd = &cur[b];
            int nb[26], nn = neighbours(nd->n ? nd->cell[nd->n - 1] : 15, nb);
            for (int a = 0; a < nn && !found; a++) {
                if (visited(nd, nb[a])) continue;
                for (int ui = 0; ui < nu; ui++) {
                    node_t ch = *nd;
                    double m = 1e9;
                    int r = segment(&ch.s, nb[a], ugrid[ui], tbase * (nd->n + 1), 1, &m);
                    if (r < 0) cnt_fall++;
                    if (r == 0) cnt_to++;
                    if (r != 1) continue;
                    cnt_reach++;
                    ch.cell[ch.n] = nb[a], ch.ui[ch.n] = ui, ch.t_reach[ch.n] = ch.s.t, ch.n++;
                    /* lower theta_m first, then an earlier arrival, then less speed */
                    double sp2 = 0;
                    for (int i = 0; i < 3; i++) sp2 += ch.s.theta_dot[i] * ch.s.theta_dot[i];
                    ch.score = cellX[nb[a]][0] * 1000 + ch.s.t * 10 + sqrt(sp2) * 0.01;
                    if (score_slow) ch.score += sqrt(sp2) * 1000; /* slow arrivals first */
                    if (score_dist) { /* moves still needed to the goal first */
                        int c = nb[a], rem = c % 4;
                        if (3 - (c / 4) % 4 > rem) rem = 3 - (c / 4) % 4;
                        if (c / 16 > rem) rem = c / 16;
                        ch.score += rem * 1e6;
                    }
                    if (cellX[nb[a]][0] < best_cell_thm ||
                        (cellX[nb[a]][0] == best_cell_thm && ch.score < best_chain.score))
                        best_cell_thm = cellX[nb[a]][0], best_chain = ch;
                    if (nb[a] == 12) {
                        for (int hu = 0; hu < nu; hu++) {
                            double tup;
                            if (hold(&ch.s, ugrid[hu], 1, &tup)) {
                                int stood;
                                int k = replay(&ch, hu, &stood, &tup);
                                printf("STANDS (search) depth %d hold u=(%g,%g); exact replay: %d/%d "
                                       "sub-goals, stood %d (%.2f s):",
                                       ch.n, ugrid[hu][0], ugrid[hu][1], k, ch.n, stood, tup);
                                print_chain(&ch);
                                printf("\n");
                                if (stood) found = 1;
                                break;
                            }
                        }
                        continue; /* the final sub-goal ends the chain */
                    }
                    if (nnext < (int)(sizeof next / sizeof next[0])) next[nnext++] = ch;
                }
            }
        }
        qsort(next, nnext, sizeof next[0], cmp_node);
        /* beam: the best nodes, at most per_cell of them ending at the same cell */
        int percount[NCELL] = {0};
        ncur = 0;
        for (int i = 0; i < nnext && ncur < beam; i++) {
            int c = next[i].cell[next[i].n - 1];
            if (percount[c] >= per_cell) continue;
            percount[c]++;
            cur[ncur++] = next[i];
        }
        int cm[4] = {0};
        for (int i = 0; i < nnext; i++) cm[(int)(cellX[next[i].cell[next[i].n - 1]][0] / 30)]++;
        printf("depth %d: %ld segments reached, %ld fell, %ld timed out; reached theta_m 0/30/60/90: "
               "%d/%d/%d/%d; beam %d; best |theta_m| so far %.1f deg; sims %ld\n",
               d + 1, cnt_reach, cnt_fall, cnt_to, cm[0], cm[1], cm[2], cm[3], ncur, best_thm, nsims);
        for (int i = 0; i < ncur && i < 3; i++) {
            printf("   beam[%d]:", i);
            print_chain(&cur[i]);
            printf("\n");
        }
        fflush(stdout);
    }
    int stood;
    double tup = 0;
    int k = replay(&best_chain, -1, &stood, &tup);
    printf("RESULT %s; lowest cell theta_m reached %.0f deg; best chain (exact replay reaches %d/%d):",
           found ? "a standing chain exists" : "no standing chain found", best_cell_thm, k, best_chain.n);
    print_chain(&best_chain);
    printf("\nsmallest |theta_m| before any fall (head > 0.3 m) %.1f deg; %ld segment simulations\n", best_thm, nsims);
    (void)z3;
    hrl_sim_free(sim);
    hrl_cfg_free(cfg);
    return 0;
}
