/* Q(lambda) and its posture grid: cells and neighbour actions at the edges, the update sequence
 * (1)-(6) against numbers computed by hand, Boltzmann probabilities and M(T), the rewards (8)-(10)
 * at their edges, shortest-path learning on a small grid with failure cells, save/load. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "learn/qlambda.h"

#define D HRL_DEG

static hrl_ql_params_t two_by_two(void)
{
    hrl_ql_params_t p;
    hrl_ql_params_default(&p);
    p.dims = 2;
    p.lo[0] = 0, p.hi[0] = 30 * D, p.step[0] = 30 * D;
    p.lo[1] = -50 * D, p.hi[1] = 0, p.step[1] = 50 * D;
    p.start[0] = 30 * D;
    return p;
}

START_TEST(q_init_sets_every_valid_pair)
{
    hrl_ql_params_t p = two_by_two();
    p.q_init = 0.75;
    hrl_ql_t *q = hrl_ql_new(&p, 1);
    ck_assert_ptr_nonnull(q);
    int n = 0;
    for (int c = 0; c < hrl_ql_cells(q); c++) {
        int acts[8], to[8];
        int k = hrl_ql_actions(q, c, acts, to);
        for (int i = 0; i < k; i++, n++) ck_assert_double_eq(hrl_ql_Q(q, c, acts[i]), 0.75);
    }
    ck_assert_int_eq(n, 4 * 3); /* 2 x 2 grid: every cell has 3 neighbours */
    /* the update moves from there as from any value: Q += alpha_q (R - Q) on a first visit */
    int c0 = hrl_ql_start_cell(q), acts[8], to[8];
    hrl_ql_actions(q, c0, acts, to);
    hrl_ql_begin_trial(q);
    hrl_ql_update(q, c0, acts[0], 0.0, -1);
    ck_assert_double_eq_tol(hrl_ql_Q(q, c0, acts[0]), 0.75 - 0.1 * 0.75, 1e-12);
    hrl_ql_free(q);
}
END_TEST

START_TEST(grid_two_joint)
{
    hrl_ql_params_t p;
    hrl_ql_params_default(&p);
    hrl_ql_t *q = hrl_ql_new(&p, 1);
    ck_assert_ptr_nonnull(q);
    ck_assert_int_eq(hrl_ql_cells(q), 4 * 4 * 2);
    double X[3];
    hrl_ql_posture(q, hrl_ql_start_cell(q), X);
    ck_assert_double_eq_tol(X[0], 90 * D, 1e-12);
    ck_assert_double_eq_tol(X[1], 0, 1e-12);
    ck_assert_double_eq_tol(X[2], 0, 1e-12);
    hrl_ql_posture(q, hrl_ql_goal_cell(q), X);
    ck_assert(fabs(X[0]) + fabs(X[1]) + fabs(X[2]) < 1e-12);
    for (int c = 0; c < hrl_ql_cells(q); c++) {
        hrl_ql_posture(q, c, X);
        ck_assert_int_eq(hrl_ql_cell_of(q, X), c);
    }
    /* the start is a corner in theta_m (max), theta1 (max), theta2 (min): 2*2*2 - 1 moves */
    int acts[27], next[27];
    ck_assert_int_eq(hrl_ql_actions(q, hrl_ql_start_cell(q), acts, next), 7);
    for (int i = 0; i < 7; i++) {
        int off[3];
        hrl_ql_action_offsets(q, acts[i], off);
        ck_assert(off[0] <= 0 && off[1] <= 0 && off[2] >= 0);
        ck_assert(off[0] || off[1] || off[2]);
        double Y[3];
        hrl_ql_posture(q, next[i], Y);
        hrl_ql_posture(q, hrl_ql_start_cell(q), X);
        ck_assert_double_eq_tol(Y[0] - X[0], off[0] * 30 * D, 1e-12);
        ck_assert_double_eq_tol(Y[1] - X[1], off[1] * 50 * D, 1e-12);
        ck_assert_double_eq_tol(Y[2] - X[2], off[2] * 25 * D, 1e-12);
    }
    /* inside in theta_m and theta1, theta2 always at an edge: 3*3*2 - 1 */
    double in[3] = {30 * D, -100 * D, 25 * D};
    ck_assert_int_eq(hrl_ql_actions(q, hrl_ql_cell_of(q, in), NULL, NULL), 17);
    /* "stay" is never an action */
    ck_assert_int_eq(hrl_ql_apply(q, 0, 13), -1);
    /* off the grid, clamped to the nearest point */
    double far[3] = {200 * D, 50 * D, -30 * D}, Xc[3];
    hrl_ql_posture(q, hrl_ql_cell_of(q, far), Xc);
    ck_assert_double_eq_tol(Xc[0], 90 * D, 1e-12);
    ck_assert_double_eq_tol(Xc[1], 0, 1e-12);
    ck_assert_double_eq_tol(Xc[2], 0, 1e-12);
    hrl_ql_free(q);
}
END_TEST

START_TEST(grid_one_joint_and_bad_ranges)
{
    hrl_ql_params_t p;
    hrl_ql_params_default(&p);
    p.dims = 2;
    p.step[1] = 25 * D;
    hrl_ql_t *q = hrl_ql_new(&p, 1);
    ck_assert_int_eq(hrl_ql_cells(q), 4 * 7);
    ck_assert_int_eq(hrl_ql_actions(q, hrl_ql_start_cell(q), NULL, NULL), 3);
    double in[2] = {60 * D, -75 * D};
    ck_assert_int_eq(hrl_ql_actions(q, hrl_ql_cell_of(q, in), NULL, NULL), 8);
    hrl_ql_free(q);
    p.step[1] = 40 * D; /* 150 is not a whole number of 40 deg steps */
    ck_assert_ptr_null(hrl_ql_new(&p, 1));
    p.step[1] = 30 * D;
    q = hrl_ql_new(&p, 1);
    ck_assert_int_eq(hrl_ql_cells(q), 4 * 6);
    hrl_ql_free(q);
    p.dims = 4;
    ck_assert_ptr_null(hrl_ql_new(&p, 1));
}
END_TEST

START_TEST(update_sequence_by_hand)
{
    hrl_ql_params_t p = two_by_two();
    hrl_ql_t *q = hrl_ql_new(&p, 1);
    int acts[8], next[8];
    int c0 = 0, n0 = hrl_ql_actions(q, c0, acts, next);
    ck_assert_int_eq(n0, 3);
    int a0 = acts[0], c1 = next[0];
    hrl_ql_actions(q, c1, acts, next);
    int a1 = acts[0];
    hrl_ql_begin_trial(q);
    /* 1: R = 0.5, all zero before: delta = delta' = 0.5; Q(c0,a0) = 0.05; e(c0,a0) = 1 */
    hrl_ql_update(q, c0, a0, 0.5, c1);
    ck_assert_double_eq_tol(hrl_ql_Q(q, c0, a0), 0.05, 1e-15);
    ck_assert_double_eq(hrl_ql_trace(q, c0, a0), 1.0);
    /* 2: terminal, R = 1: delta = delta' = 1; e(c0,a0) = 0.45, Q(c0,a0) += 0.1*0.45 -> 0.095;
     * Q(c1,a1) = 0.1; e(c1,a1) = 1 */
    hrl_ql_update(q, c1, a1, 1.0, -1);
    ck_assert_double_eq_tol(hrl_ql_trace(q, c0, a0), 0.45, 1e-15);
    ck_assert_double_eq_tol(hrl_ql_Q(q, c0, a0), 0.095, 1e-15);
    ck_assert_double_eq_tol(hrl_ql_Q(q, c1, a1), 0.1, 1e-15);
    /* 3: back at (c0,a0), R = 0: V(c1) = 0.1, V(c0) = Q(c0,a0) = 0.095:
     * delta = delta' = 0.05 - 0.095 = -0.045; e = (0.2025, 0.45);
     * Q(c0,a0) = 0.095 + 0.1*0.2025*(-0.045) + 0.1*(-0.045) = 0.08958875;
     * Q(c1,a1) = 0.1 + 0.1*0.45*(-0.045) = 0.097975; e(c0,a0) = 1.2025 */
    hrl_ql_update(q, c0, a0, 0.0, c1);
    ck_assert_double_eq_tol(hrl_ql_Q(q, c0, a0), 0.08958875, 1e-15);
    ck_assert_double_eq_tol(hrl_ql_Q(q, c1, a1), 0.097975, 1e-15);
    ck_assert_double_eq_tol(hrl_ql_trace(q, c0, a0), 1.2025, 1e-15);
    ck_assert_double_eq_tol(hrl_ql_trace(q, c1, a1), 0.45, 1e-15);
    /* the other actions were never touched */
    ck_assert_double_eq(hrl_ql_Q(q, c0, acts[1] == a0 ? acts[2] : acts[1]), 0.0);
    /* a new trial forgets the traces, not Q */
    hrl_ql_begin_trial(q);
    ck_assert_double_eq(hrl_ql_trace(q, c0, a0), 0.0);
    ck_assert_double_eq_tol(hrl_ql_Q(q, c0, a0), 0.08958875, 1e-15);
    hrl_ql_free(q);
}
END_TEST

START_TEST(boltzmann_and_M)
{
    hrl_ql_params_t p = two_by_two();
    hrl_ql_t *q = hrl_ql_new(&p, 3);
    int acts[8];
    int k = hrl_ql_actions(q, 0, acts, NULL);
    ck_assert_int_eq(k, 3);
    for (int i = 0; i < 3; i++) hrl_ql_set_Q(q, 0, acts[i], (double)i);
    double pr[8];
    int a2[8];
    hrl_ql_probs(q, 0, 1.0, a2, pr);
    double z = 1 + exp(1) + exp(2);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(pr[i], exp(i) / z, 1e-15);
    /* no trials yet: beta = 0, uniform */
    ck_assert_double_eq(hrl_ql_beta(q, 0), 0.0);
    hrl_ql_probs(q, 0, hrl_ql_beta(q, 0), a2, pr);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(pr[i], 1.0 / 3, 1e-15);
    /* M(T): trials lasting at least T steps */
    hrl_ql_end_trial(q, 0);
    hrl_ql_end_trial(q, 2);
    hrl_ql_end_trial(q, 5);
    ck_assert_int_eq(hrl_ql_M(q, 0), 3);
    ck_assert_int_eq(hrl_ql_M(q, 1), 2);
    ck_assert_int_eq(hrl_ql_M(q, 2), 2);
    ck_assert_int_eq(hrl_ql_M(q, 3), 1);
    ck_assert_int_eq(hrl_ql_M(q, 5), 1);
    ck_assert_int_eq(hrl_ql_M(q, 6), 0);
    ck_assert_double_eq_tol(hrl_ql_beta(q, 2), 0.4, 1e-15);
    /* sampling follows (7): beta(T=0) = 0.6 */
    hrl_ql_probs(q, 0, 0.6, a2, pr);
    long cnt[3] = {0, 0, 0};
    const int N = 60000;
    for (int t = 0; t < N; t++) {
        int a, nc = hrl_ql_choose(q, 0, 0, &a);
        ck_assert_int_eq(nc, hrl_ql_apply(q, 0, a));
        for (int i = 0; i < 3; i++) cnt[i] += a == a2[i];
    }
    for (int i = 0; i < 3; i++)
        ck_assert_double_eq_tol((double)cnt[i] / N, pr[i], 0.01); /* > 4 standard errors */
    hrl_ql_free(q);
}
END_TEST

START_TEST(rewards_at_edges)
{
    hrl_ql_params_t p;
    hrl_ql_params_default(&p);
    hrl_ql_t *q = hrl_ql_new(&p, 1);
    const double L = 0.7;
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_FAIL, 0.3, L), 0.0);
    ck_assert_double_eq_tol(hrl_ql_reward(q, HRL_EV_SUBGOAL, 0.0, L), 0.25, 1e-15);
    ck_assert_double_eq_tol(hrl_ql_reward(q, HRL_EV_SUBGOAL, 0.35, L), 0.375, 1e-15);
    ck_assert_double_eq_tol(hrl_ql_reward(q, HRL_EV_SUBGOAL, L, L), 0.5, 1e-15);
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_GOAL, L, L), 1.0);
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_GOAL | HRL_EV_SUBGOAL, 0.1, L), 1.0);
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_GOAL | HRL_EV_STOOD_UP, L, L), 2.0);
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_STOOD_UP, L, L), 1.0);
    hrl_ql_free(q);
    p.use_rsub = 0;
    q = hrl_ql_new(&p, 1);
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_SUBGOAL, L, L), 0.0);
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_GOAL, L, L), 0.0);
    ck_assert_double_eq(hrl_ql_reward(q, HRL_EV_GOAL | HRL_EV_STOOD_UP, L, L), 1.0);
    hrl_ql_free(q);
}
END_TEST

/* A 4x4 one-joint grid: start (90, 0), goal (0, 0); (30, 0) and (60, 0) are falls. Every sub-goal
 * chosen is reached. The shortest safe path is 3 moves: (60,-50), (30,-50), (0,0). */
static int is_fall(const hrl_ql_t *q, int c)
{
    double X[2];
    hrl_ql_posture(q, c, X);
    return fabs(X[1]) < 1e-9 && (fabs(X[0] - 30 * D) < 1e-9 || fabs(X[0] - 60 * D) < 1e-9);
}

static void run_trial(hrl_ql_t *q)
{
    int c = hrl_ql_start_cell(q), T = 0;
    hrl_ql_begin_trial(q);
    for (; T < 12; T++) {
        int a, nc = hrl_ql_choose(q, c, T, &a);
        if (nc == hrl_ql_goal_cell(q)) {
            hrl_ql_update(q, c, a, 1.0, -1);
            T++;
            break;
        }
        if (is_fall(q, nc)) {
            hrl_ql_update(q, c, a, 0.0, -1);
            break;
        }
        hrl_ql_update(q, c, a, 0.0, nc);
        c = nc;
    }
    hrl_ql_end_trial(q, T);
}

static int greedy_len(const hrl_ql_t *q)
{
    int c = hrl_ql_start_cell(q);
    for (int s = 1; s <= 10; s++) {
        c = hrl_ql_apply(q, c, hrl_ql_greedy(q, c));
        if (is_fall(q, c)) return -1;
        if (c == hrl_ql_goal_cell(q)) return s;
    }
    return -1;
}

static hrl_ql_t *path_learner(uint64_t seed)
{
    hrl_ql_params_t p;
    hrl_ql_params_default(&p);
    p.dims = 2;
    return hrl_ql_new(&p, seed);
}

START_TEST(learns_shortest_path)
{
    hrl_ql_t *q = path_learner(2024);
    ck_assert_int_ne(greedy_len(q), 3); /* all zero: the lowest-code action, not the path */
    int first = -1;
    for (int t = 1; t <= 300; t++) {
        run_trial(q);
        if (first < 0 && greedy_len(q) == 3) first = t;
    }
    fprintf(stderr, "Q(lambda): greedy path is the shortest (3) after %d trials\n", first);
    ck_assert_msg(first > 0 && first <= 150, "shortest path not found in 150 trials");
    ck_assert_int_eq(greedy_len(q), 3); /* and still so at the end */
    hrl_ql_free(q);
}
END_TEST

static unsigned char *ql_bytes(const hrl_ql_t *q, size_t *n)
{
    char *b = NULL;
    FILE *f = open_memstream(&b, n);
    ck_assert_int_eq(hrl_ql_save(q, f), 0);
    fclose(f);
    return (unsigned char *)b;
}

static hrl_ql_t *ql_from(unsigned char *b, size_t n, char *err, size_t errlen)
{
    FILE *f = fmemopen(b, n, "rb");
    hrl_ql_t *q = hrl_ql_load(f, err, errlen);
    fclose(f);
    return q;
}

START_TEST(save_load_continues_exactly)
{
    hrl_ql_t *q = path_learner(5);
    for (int t = 0; t < 30; t++) run_trial(q);
    /* mid-trial: traces are part of the state */
    hrl_ql_begin_trial(q);
    hrl_ql_update(q, hrl_ql_start_cell(q), hrl_ql_greedy(q, hrl_ql_start_cell(q)), 0.3, 2);
    size_t n1, n2;
    unsigned char *b1 = ql_bytes(q, &n1);
    char err[200];
    hrl_ql_t *c = ql_from(b1, n1, err, sizeof err);
    ck_assert_msg(c != NULL, "%s", err);
    unsigned char *b2 = ql_bytes(c, &n2);
    ck_assert(n1 == n2 && memcmp(b1, b2, n1) == 0);
    free(b2);
    for (int t = 0; t < 30; t++) {
        run_trial(q);
        run_trial(c);
    }
    free(b1);
    b1 = ql_bytes(q, &n1);
    b2 = ql_bytes(c, &n2);
    ck_assert(n1 == n2 && memcmp(b1, b2, n1) == 0);
    b1[n1 - 10] ^= 4;
    ck_assert_ptr_null(ql_from(b1, n1, err, sizeof err));
    ck_assert_msg(strstr(err, "checksum") != NULL, "%s", err);
    free(b1);
    free(b2);
    hrl_ql_free(c);
    hrl_ql_free(q);
}
END_TEST
START_TEST(masked_choice_at_a_large_beta)
{
    /* the forbidden move has the best Q by far: at beta 500 (M(T) = 2500 trials of the paper's 0.2
     * M(T)) the allowed moves' weights, relative to the best of all, are e^-5000 = 0 in double. The
     * choice must still be among the allowed ones, by their own Boltzmann weights. */
    hrl_ql_params_t p = two_by_two();
    hrl_ql_t *q = hrl_ql_new(&p, 3);
    int acts[8], next[8];
    int k = hrl_ql_actions(q, 0, acts, next);
    ck_assert_int_eq(k, 3);
    unsigned char forbid[16] = {0};
    forbid[next[0]] = 1;
    hrl_ql_set_Q(q, 0, acts[0], 10.0);
    hrl_ql_set_Q(q, 0, acts[1], 0.0);
    hrl_ql_set_Q(q, 0, acts[2], 0.01);
    long cnt[3] = {0, 0, 0};
    const int N = 20000;
    for (int t = 0; t < N; t++) {
        int a, nc = hrl_ql_choose_beta(q, 0, 500.0, forbid, &a);
        ck_assert_int_eq(nc, hrl_ql_apply(q, 0, a));
        for (int i = 0; i < 3; i++) cnt[i] += a == acts[i];
    }
    ck_assert_msg(cnt[0] == 0, "the forbidden move was chosen %ld of %d times", cnt[0], N);
    /* between the two allowed: P(acts[2]) = 1 / (1 + e^-5) = 0.9933 */
    ck_assert_double_eq_tol((double)cnt[2] / N, 1.0 / (1.0 + exp(-5.0)), 0.003);
    /* every move forbidden: all are allowed again, and the best is taken */
    memset(forbid, 1, sizeof forbid);
    int a;
    hrl_ql_choose_beta(q, 0, 500.0, forbid, &a);
    ck_assert_int_eq(a, acts[0]);
    hrl_ql_free(q);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("qlambda");
    TCase *tc = tcase_create("qlambda");
    tcase_add_test(tc, grid_two_joint);
    tcase_add_test(tc, q_init_sets_every_valid_pair);
    tcase_add_test(tc, grid_one_joint_and_bad_ranges);
    tcase_add_test(tc, update_sequence_by_hand);
    tcase_add_test(tc, boltzmann_and_M);
    tcase_add_test(tc, masked_choice_at_a_large_beta);
    tcase_add_test(tc, rewards_at_edges);
    tcase_add_test(tc, learns_shortest_path);
    tcase_add_test(tc, save_load_continues_exactly);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
