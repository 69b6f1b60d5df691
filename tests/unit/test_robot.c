/* Unit tests of the robot model (common/robot.c): kinematics of the lying, upright and folded
 * postures, theta_m, head and hip heights, the resting ankle height and gravity torques, each against
 * values worked out by hand from Table 3 (the arithmetic is written beside each number). */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "common/robot.h"

#define D HRL_DEG
#define TOL 1e-12
/* Table 3 total mass: 0.85 + 3.5 + 0.46 */
#define M_TOT 4.81

static hrl_robot_t R;
static void setup(void) { hrl_robot_supine(&R); }

START_TEST(table3_defaults)
{
    ck_assert_double_eq_tol(R.link[HRL_TRUNK].length, 0.40, TOL);
    ck_assert_double_eq_tol(R.link[HRL_THIGH].mass, 3.5, TOL);
    ck_assert_double_eq_tol(R.link[HRL_SHANK].inertia, 0.011, TOL);
    ck_assert_double_eq_tol(hrl_robot_total_length(&R), 0.70, TOL);
    ck_assert_double_eq_tol(hrl_robot_total_mass(&R), M_TOT, TOL);
}
END_TEST

START_TEST(lying_pose)
{
    const double th[3] = {90 * D, 0, 0};
    hrl_pose_t p;
    hrl_kin_pose(&R, th, &p);
    ck_assert_double_eq_tol(p.knee[0], 0.15, TOL);
    ck_assert_double_eq_tol(p.hip[0], 0.30, TOL);
    ck_assert_double_eq_tol(p.head[0], 0.70, TOL);
    ck_assert_double_eq_tol(p.head[1], 0.0, TOL);
    /* (0.46*0.075 + 3.5*0.225 + 0.85*0.50) / 4.81 = 1.247 / 4.81 */
    ck_assert_double_eq_tol(p.com[0], 1.247 / M_TOT, TOL);
    ck_assert_double_eq_tol(p.com[1], 0.0, TOL);
    ck_assert_double_eq_tol(hrl_kin_theta_m(&R, th), M_PI / 2, TOL);
    /* lying on capsules of radius 0.03 and on the heel (0.03 below the ankle) */
    double a = hrl_kin_ankle_height(&R, th);
    ck_assert_double_eq_tol(a, 0.03, TOL);
    ck_assert_double_eq_tol(hrl_kin_head_height(&R, th, a), 0.03, TOL);
    ck_assert_double_eq_tol(hrl_kin_hip_height(&R, th, a), 0.03, TOL);
}
END_TEST

START_TEST(upright_pose)
{
    const double th[3] = {0, 0, 0};
    hrl_pose_t p;
    hrl_kin_pose(&R, th, &p);
    ck_assert_double_eq_tol(p.head[0], 0.0, TOL);
    ck_assert_double_eq_tol(p.head[1], 0.70, TOL);
    ck_assert_double_eq_tol(p.com[1], 1.247 / M_TOT, TOL);
    ck_assert_double_eq_tol(hrl_kin_theta_m(&R, th), 0.0, TOL);
    /* standing on the 0.03 m sole */
    double a = hrl_kin_ankle_height(&R, th);
    ck_assert_double_eq_tol(a, 0.03, TOL);
    ck_assert_double_eq_tol(hrl_kin_head_height(&R, th, a), 0.73, TOL);
    ck_assert_double_eq_tol(hrl_kin_hip_height(&R, th, a), 0.33, TOL);
    double X[3];
    hrl_kin_posture(&R, th, X);
    ck_assert_double_eq_tol(X[0], 0.0, TOL);
}
END_TEST

START_TEST(folded_pose)
{
    /* Lying with the hip folded 90 deg: the trunk stands vertical on the hip at x = 0.30. */
    const double th[3] = {90 * D, -90 * D, 0};
    hrl_pose_t p;
    hrl_kin_pose(&R, th, &p);
    ck_assert_double_eq_tol(p.head[0], 0.30, TOL);
    ck_assert_double_eq_tol(p.head[1], 0.40, TOL);
    /* x: (0.0345 + 0.7875 + 0.85*0.30) / 4.81 = 1.077/4.81; z: 0.85*0.20/4.81 = 0.17/4.81 */
    ck_assert_double_eq_tol(p.com[0], 1.077 / M_TOT, TOL);
    ck_assert_double_eq_tol(p.com[1], 0.17 / M_TOT, TOL);
    ck_assert_double_eq_tol(hrl_kin_theta_m(&R, th), atan2(1.077, 0.17), TOL); /* 81.03 deg */
    double a = hrl_kin_ankle_height(&R, th);
    ck_assert_double_eq_tol(a, 0.03, TOL);
    ck_assert_double_eq_tol(hrl_kin_head_height(&R, th, a), 0.43, TOL);
    double X[3];
    hrl_kin_posture(&R, th, X);
    ck_assert_double_eq_tol(X[1], -90 * D, TOL);
    ck_assert_double_eq_tol(X[2], 0.0, TOL);
    /* Folded the other way (theta1 > 0) the trunk would stand up into the ground: the lowest
     * point is the head end, 0.40 below the hip, so the ankle rests 0.43 up. */
    const double bad[3] = {90 * D, 90 * D, 0};
    ck_assert_double_eq_tol(hrl_kin_ankle_height(&R, bad), 0.43, TOL);
}
END_TEST

START_TEST(knee_and_foot)
{
    /* Knee bent 90 deg while upright: thigh and trunk point along +x from the knee at (0, 0.15). */
    const double th[3] = {0, 0, 90 * D};
    hrl_pose_t p;
    hrl_kin_pose(&R, th, &p);
    ck_assert_double_eq_tol(p.hip[0], 0.15, TOL);
    ck_assert_double_eq_tol(p.hip[1], 0.15, TOL);
    ck_assert_double_eq_tol(p.head[0], 0.55, TOL);
    /* foot upright: sole 0.03 below the ankle, toes 0.10 toward -x, heel 0.03 toward +x */
    double c[4][2];
    hrl_kin_foot_corners(&R, 0.0, c);
    ck_assert_double_eq_tol(c[0][0], 0.03, TOL);
    ck_assert_double_eq_tol(c[0][1], -0.03, TOL);
    ck_assert_double_eq_tol(c[1][0], -0.10, TOL);
    ck_assert_double_eq_tol(c[1][1], -0.03, TOL);
    /* lying: the toes point up, the heel down */
    hrl_kin_foot_corners(&R, 90 * D, c);
    ck_assert_double_eq_tol(c[0][1], -0.03, TOL);
    ck_assert_double_eq_tol(c[2][1], 0.10, TOL);
    /* tilted 45 deg toward +x the heel's sole corner is lowest:
     * heel at -0.03*(-cos45, sin45), sole -0.03*(sin45, cos45): z = -0.03*0.7071 - 0.03*0.7071 */
    const double tilt[3] = {45 * D, 0, 0};
    ck_assert_double_eq_tol(hrl_kin_ankle_height(&R, tilt), 0.06 * sqrt(0.5), TOL);
}
END_TEST

START_TEST(theta_m_rotates_with_theta0)
{
    const double a[3] = {10 * D, -60 * D, 20 * D};
    const double b[3] = {35 * D, -60 * D, 20 * D};
    ck_assert_double_eq_tol(hrl_kin_theta_m(&R, b) - hrl_kin_theta_m(&R, a), 25 * D, 1e-12);
    double X[3], back[3];
    hrl_kin_posture(&R, b, X);
    hrl_kin_theta_from_posture(&R, X, back);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(back[i], b[i], 1e-12);
    /* upright goal posture X = (0, 0, 0) is theta = 0 */
    const double X0[3] = {0, 0, 0};
    hrl_kin_theta_from_posture(&R, X0, back);
    ck_assert_double_eq_tol(back[0], 0.0, 1e-12);
}
END_TEST

START_TEST(gravity_torques_by_hand)
{
    double tau[2];
    const double up[3] = {0, 0, 0};
    hrl_kin_gravity_torques(&R, up, tau);
    ck_assert_double_eq_tol(tau[0], 0.0, TOL);
    ck_assert_double_eq_tol(tau[1], 0.0, TOL);
    /* trunk horizontal toward +x: gravity turns it toward +phi, the hip holds with -m1 g d1 =
     * -0.85*9.81*0.20 = -1.6677; the knee carries the same moment (hip right above it) */
    const double t1[3] = {0, 90 * D, 0};
    hrl_kin_gravity_torques(&R, t1, tau);
    ck_assert_double_eq_tol(tau[0], -1.6677, 1e-12);
    ck_assert_double_eq_tol(tau[1], -1.6677, 1e-12);
    /* thigh and trunk horizontal from the knee: -9.81 (3.5*0.075 + 0.85*0.35) = -5.4936 */
    const double t2[3] = {0, 0, 90 * D};
    hrl_kin_gravity_torques(&R, t2, tau);
    ck_assert_double_eq_tol(tau[0], -1.6677, 1e-12);
    ck_assert_double_eq_tol(tau[1], -5.4936, 1e-12);
    /* lying folded: trunk vertical (hip 0), thigh horizontal, trunk 0.15 from the knee:
     * -9.81 (3.5*0.075 + 0.85*0.15) = -3.8259 */
    const double t3[3] = {90 * D, -90 * D, 0};
    hrl_kin_gravity_torques(&R, t3, tau);
    ck_assert_double_eq_tol(tau[0], 0.0, 1e-12);
    ck_assert_double_eq_tol(tau[1], -3.8259, 1e-12);
    /* mirror posture gives the opposite torques */
    const double t4[3] = {0, -90 * D, 0};
    hrl_kin_gravity_torques(&R, t4, tau);
    ck_assert_double_eq_tol(tau[0], 1.6677, 1e-12);
}
END_TEST

START_TEST(link_angles)
{
    const double th[3] = {0.1, 0.2, 0.3};
    double phi[3];
    hrl_kin_link_angles(th, phi);
    ck_assert_double_eq_tol(phi[HRL_SHANK], 0.1, TOL);
    ck_assert_double_eq_tol(phi[HRL_THIGH], 0.4, TOL);
    ck_assert_double_eq_tol(phi[HRL_TRUNK], 0.6, TOL);
}
END_TEST

START_TEST(config_overrides)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    ck_assert_int_eq(hrl_cfg_set(cfg, "robot.trunk_mass=1.25"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "robot.foot_toe=0.12"), 0);
    ck_assert_int_eq(hrl_cfg_set(cfg, "robot.hip_min_deg=-150"), 0);
    hrl_robot_t r;
    ck_assert_int_eq(hrl_robot_from_config(&r, cfg), 0);
    ck_assert_double_eq_tol(r.link[HRL_TRUNK].mass, 1.25, TOL);
    ck_assert_double_eq_tol(r.foot_toe, 0.12, TOL);
    ck_assert_double_eq_tol(r.joint_min[0], -150 * D, TOL);
    ck_assert_double_eq_tol(r.joint_max[1], 160 * D, TOL);
    const char *const owned[] = {"robot", NULL};
    ck_assert_int_eq(hrl_cfg_finish(cfg, owned), 0);
    hrl_cfg_free(cfg);
}
END_TEST

START_TEST(config_errors_name_the_key)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "robot.thigh_length=0.10");
    hrl_cfg_set(cfg, "robot.thigh_com=0.12"); /* beyond the 0.10 m link */
    hrl_robot_t r;
    ck_assert_int_eq(hrl_robot_from_config(&r, cfg), -1);
    ck_assert_ptr_nonnull(hrl_cfg_error(cfg));
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(cfg), "robot.thigh_com"));
    hrl_cfg_free(cfg);

    cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "robot.frction=0.5");
    ck_assert_int_eq(hrl_robot_from_config(&r, cfg), 0);
    const char *const owned[] = {"robot", NULL};
    ck_assert_int_eq(hrl_cfg_finish(cfg, owned), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(cfg), "frction"));
    hrl_cfg_free(cfg);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("robot");
    TCase *k = tcase_create("kinematics");
    tcase_add_checked_fixture(k, setup, NULL);
    tcase_add_test(k, table3_defaults);
    tcase_add_test(k, lying_pose);
    tcase_add_test(k, upright_pose);
    tcase_add_test(k, folded_pose);
    tcase_add_test(k, knee_and_foot);
    tcase_add_test(k, theta_m_rotates_with_theta0);
    tcase_add_test(k, gravity_torques_by_hand);
    tcase_add_test(k, link_angles);
    suite_add_tcase(s, k);
    TCase *c = tcase_create("config");
    tcase_add_test(c, config_overrides);
    tcase_add_test(c, config_errors_name_the_key);
    suite_add_tcase(s, c);
    SRunner *r = srunner_create(s);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
