/* Validation of the ODE model (sim/sim.c), each against a number worked out without the simulator:
 * free fall z0 - g t^2/2, pendulum periods from Table 3's inertias, static joint torques from the
 * model's own kinematics, energy over 10 s without contact or damping, the lying robot at rest,
 * contact bits, joint signs and stops, sensors, and bit-for-bit determinism after a reset. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/robot.h"
#include "sim/sim.h"

#define D HRL_DEG
static const double ZERO3[3] = {0, 0, 0}, ZERO2[2] = {0, 0};

static hrl_sim_params_t P;
static void setup(void)
{
    hrl_sim_params_default(&P);
    hrl_robot_supine(&P.robot); /* the hand-computed values below are for this reading */
}

static void run(hrl_sim_t *s, int n, const double tau[2])
{
    for (int k = 0; k < n; k++) ck_assert_int_eq(hrl_sim_step(s, tau), 0);
}

START_TEST(free_fall)
{
    /* Upright, 0.5 m up: every body falls alike, so no joint moves until the sole lands at
     * t_c = sqrt(2 * 0.5 / 9.81) = 0.3193 s. ODE's semi-implicit Euler lands each step
     * g dt t / 2 below the exact parabola; that is the whole tolerance. */
    hrl_sim_t *s = hrl_sim_new(&P);
    const double up[3] = {0, 0, 0}, h = 0.5, g = 9.81, dt = 0.001;
    hrl_sim_reset_at(s, up, ZERO3, h, ZERO2);
    hrl_sim_truth_t t;
    hrl_sim_truth(s, &t);
    const double z0 = t.ankle[1];
    ck_assert_double_eq_tol(z0, 0.03 + h, 1e-12);
    ck_assert_int_eq(t.contacts, 0);
    int k;
    for (k = 1; k * dt < 0.31; k++) {
        ck_assert_int_eq(hrl_sim_step(s, ZERO2), 0);
        hrl_sim_truth(s, &t);
        double tt = k * dt, exact = z0 - 0.5 * g * tt * tt;
        ck_assert_double_le(fabs(t.ankle[1] - exact), 0.5 * g * dt * tt + 1e-9);
        ck_assert_double_eq_tol(t.ankle[1] - exact, -0.5 * g * dt * tt, 1e-6);
        ck_assert_int_eq(t.contacts, 0);
        for (int i = 0; i < 3; i++) ck_assert_double_le(fabs(t.theta[i]), 1e-9);
    }
    /* lands within a few steps of t_c, on the foot */
    for (; k * dt < 0.33; k++) hrl_sim_step(s, ZERO2);
    hrl_sim_truth(s, &t);
    ck_assert(t.contacts & HRL_ROBOT_STATE_T_CONTACT_FOOT);
    ck_assert(!(t.contacts & HRL_ROBOT_STATE_T_CONTACT_HEAD));
    hrl_sim_free(s);
}
END_TEST

/* Period from upward zero crossings of x(t) - mean, linearly interpolated. */
static double period_of(hrl_sim_t *s, int joint, double seconds)
{
    int n = (int)(seconds / 0.001);
    double *x = malloc(sizeof(double) * n), mean = 0;
    hrl_sim_truth_t t;
    for (int k = 0; k < n; k++) {
        hrl_sim_step(s, ZERO2);
        hrl_sim_truth(s, &t);
        x[k] = joint < 0 ? t.theta[0] : t.theta[joint];
        mean += x[k] / n;
    }
    double first = -1, last = -1;
    int crossings = 0;
    for (int k = 1; k < n; k++) {
        double a = x[k - 1] - mean, b = x[k] - mean;
        if (a < 0 && b >= 0) {
            double tc = (k - 1 + a / (a - b)) * 0.001;
            if (first < 0) first = tc;
            last = tc;
            crossings++;
        }
    }
    free(x);
    return crossings > 1 ? (last - first) / (crossings - 1) : NAN;
}

START_TEST(pendulum_trunk)
{
    /* Shank welded upside down, knee locked: the trunk hangs from the hip, 3 deg out.
     * I_hip = I_cm + m d^2 = 0.064 + 0.85*0.2^2 = 0.098; T = 2 pi sqrt(0.098 / (0.85*9.81*0.2))
     * = 1.5231 s. (Reading 0.064 as about the hip would give 1.231 s.) */
    P.ground = false;
    P.fixture = HRL_FIX_WELD_SHANK;
    P.lock_knee = true;
    hrl_sim_t *s = hrl_sim_new(&P);
    const double th[3] = {M_PI, 3 * D, 0};
    hrl_sim_reset(s, th, ZERO3);
    double T = period_of(s, 1, 8.0);
    double expect = 2 * M_PI * sqrt(0.098 / (0.85 * 9.81 * 0.2));
    ck_assert_double_eq_tol(expect, 1.5231, 1e-4);
    ck_assert_double_eq_tol(T, expect, 2e-3 * expect);
    hrl_sim_free(s);
}
END_TEST

START_TEST(pendulum_whole_robot)
{
    /* Ankle pinned, both joints locked, hanging straight down, 2 deg out. About the ankle:
     * I = 0.011 + 0.46*0.075^2 + 0.11 + 3.5*0.225^2 + 0.064 + 0.85*0.5^2 = 0.577275,
     * m g d = 9.81 * (0.46*0.075 + 3.5*0.225 + 0.85*0.5) = 9.81 * 1.247; T = 1.3649 s. */
    P.ground = false;
    P.fixture = HRL_FIX_PIN_ANKLE;
    P.lock_knee = P.lock_hip = true;
    hrl_sim_t *s = hrl_sim_new(&P);
    const double th[3] = {M_PI - 2 * D, 0, 0};
    hrl_sim_reset(s, th, ZERO3);
    double T = period_of(s, -1, 8.0);
    double expect = 2 * M_PI * sqrt(0.577275 / (9.81 * 1.247));
    ck_assert_double_eq_tol(expect, 1.3649, 1e-4);
    ck_assert_double_eq_tol(T, expect, 2e-3 * expect);
    hrl_sim_free(s);
}
END_TEST

/* max |theta - theta_start| over `n` steps holding tau */
static double drift(const hrl_sim_params_t *p, const double th[3], const double tau[2], int n)
{
    hrl_sim_t *s = hrl_sim_new(p);
    hrl_sim_reset(s, th, ZERO3);
    hrl_sim_truth_t t;
    double worst = 0;
    for (int k = 0; k < n; k++) {
        hrl_sim_step(s, tau);
        hrl_sim_truth(s, &t);
        for (int i = 1; i < 3; i++) worst = fmax(worst, fabs(t.theta[i] - th[i]));
    }
    hrl_sim_free(s);
    return worst;
}

START_TEST(static_torques_hold_posture)
{
    /* Ankle welded to the world: the gravity torques of robot.c (worked by hand in test_robot)
     * must hold each posture still; 3 % more or less must not. */
    P.ground = false;
    P.fixture = HRL_FIX_WELD_SHANK;
    static const double postures[][3] = {
        {20 * D, -70 * D, 15 * D}, {0, 45 * D, -30 * D}, {60 * D, -120 * D, 25 * D}, {-10 * D, 30 * D, 60 * D}};
    for (unsigned i = 0; i < sizeof postures / sizeof postures[0]; i++) {
        double tau[2];
        hrl_kin_gravity_torques(&P.robot, postures[i], tau);
        ck_assert_double_le(drift(&P, postures[i], tau, 500), 1e-5);
        double more[2] = {1.03 * tau[0], 1.03 * tau[1]}, less[2] = {0.97 * tau[0], 0.97 * tau[1]};
        ck_assert_double_ge(drift(&P, postures[i], more, 500), 1e-3);
        ck_assert_double_ge(drift(&P, postures[i], less, 500), 1e-3);
    }
}
END_TEST

START_TEST(energy_without_contact_or_damping)
{
    /* A triple pendulum pinned at the ankle, no ground, no joint damping, never reaching a stop:
     * its energy must stay within 1 % of the swing energy (E0 - E at rest hanging) over 10 s. */
    P.ground = false;
    P.fixture = HRL_FIX_PIN_ANKLE;
    hrl_sim_t *s = hrl_sim_new(&P);
    const double th[3] = {150 * D, 10 * D, -10 * D};
    hrl_sim_reset(s, th, ZERO3);
    double e0 = hrl_sim_energy(s);
    const double down[3] = {M_PI, 0, 0};
    hrl_sim_reset(s, down, ZERO3);
    double e_rest = hrl_sim_energy(s);
    hrl_sim_reset(s, th, ZERO3);
    double worst = 0, max_joint = 0, max_rate = 0;
    hrl_sim_truth_t t;
    for (int k = 0; k < 10000; k++) {
        hrl_sim_step(s, ZERO2);
        worst = fmax(worst, fabs(hrl_sim_energy(s) - e0));
        hrl_sim_truth(s, &t);
        max_joint = fmax(max_joint, fmax(fabs(t.theta[1]), fabs(t.theta[2])));
        max_rate = fmax(max_rate, fabs(t.theta_dot[0]));
    }
    ck_assert_double_gt(e0 - e_rest, 1.5);      /* a real swing, not a test of nothing */
    ck_assert_double_gt(max_rate, 3.0);
    /* measured: swing 2.02 J, worst deviation 0.0048 J (0.24 %), first order in dt */
    ck_assert_double_lt(max_joint, 160 * D);    /* stops never touched */
    ck_assert_double_le(worst, 0.01 * (e0 - e_rest));
    hrl_sim_free(s);
}
END_TEST

/* The default model (docs/notebook/standup.md): lying face down on the 0.10 m heel, standing up through a
 * pike. These use hrl_sim_params_default as it is, not the supine reading of the tests above. */
static void pd_run(hrl_sim_t *s, const double target[2], int steps, hrl_sim_truth_t *max_dev_from,
                   double *max_dev)
{
    const double k = 0.26 / D, b = 0.017 / D;
    hrl_robot_state_t m;
    hrl_sim_truth_t t;
    if (max_dev) *max_dev = 0;
    for (int n = 0; n < steps; n++) {
        hrl_sim_read(s, &m);
        /* the servo law of eq. 18 with u = 0: the PD through the saturating sigmoid */
        double tau[2];
        for (int j = 0; j < 2; j++) {
            double pd = k * (target[j] - m.theta[1 + j]) - b * m.theta_dot[1 + j];
            tau[j] = 24.0 * (2 / M_PI) * atan(M_PI / 2 * pd / 24.0);
        }
        hrl_sim_step(s, tau);
        if (max_dev) {
            hrl_sim_truth(s, &t);
            for (int i = 0; i < 3; i++)
                if (fabs(t.theta[i] - max_dev_from->theta[i]) > *max_dev)
                    *max_dev = fabs(t.theta[i] - max_dev_from->theta[i]);
        }
    }
}

START_TEST(default_lying_is_a_rest_state)
{
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    hrl_sim_t *s = hrl_sim_new(&p);
    hrl_sim_reset(s, p.robot.lying, ZERO3);
    hrl_sim_truth_t t0, t;
    hrl_sim_truth(s, &t0);
    /* on the heel (foot) and the head at once */
    ck_assert(t0.contacts & HRL_ROBOT_STATE_T_CONTACT_FOOT);
    ck_assert(t0.contacts & HRL_ROBOT_STATE_T_CONTACT_HEAD);
    const double straight[2] = {0, 0};
    double dev;
    pd_run(s, straight, 2000, &t0, &dev);
    hrl_sim_truth(s, &t);
    ck_assert_double_lt(dev, 0.3 * D); /* the servo's hold of (0, 0) keeps it where it is */
    ck_assert_double_lt(t.head_z, 0.05);
    ck_assert_double_lt(t.hip_z, 0.05);
    /* the paper's nominal (90, 0, 0) is not at rest on this foot: it drops onto it */
    const double nominal[3] = {90 * D, 0, 0};
    hrl_sim_reset(s, nominal, ZERO3);
    hrl_sim_truth(s, &t0);
    pd_run(s, straight, 1000, &t0, &dev);
    ck_assert_double_gt(dev, 5 * D);
    hrl_sim_free(s);
}
END_TEST

START_TEST(default_upright_holds_both_ways)
{
    /* The 0.10 m heel: leaning 8 deg toward +x (where the supine reading's 0.03 m heel let it fall
     * back) it now stays up, and so it does leaning 8 deg toward the toes; at 25 deg it falls. */
    hrl_sim_params_t p;
    hrl_sim_params_default(&p);
    hrl_sim_t *s = hrl_sim_new(&p);
    const double leans[4] = {8, -8, 25, -25};
    const double straight[2] = {0, 0};
    for (int i = 0; i < 4; i++) {
        const double th[3] = {leans[i] * D, 0, 0};
        hrl_sim_reset(s, th, ZERO3);
        pd_run(s, straight, 3000, NULL, NULL);
        hrl_sim_truth_t t;
        hrl_sim_truth(s, &t);
        if (i < 2)
            ck_assert_double_gt(t.head_z, 0.7);
        else
            ck_assert_double_lt(t.head_z, 0.2);
    }
    hrl_sim_free(s);
}
END_TEST

START_TEST(default_pike_unfolds_with_pd)
{
    /* Standing in the pike (shank vertical, hip folded -150 deg, head on the ground) the servo's PD
     * alone towards (-50, 0) lifts the head and stands balanced with the foot flat; with the supine
     * reading's short heel the same falls back to lying (docs/notebook/standup.md). */
    for (int model = 0; model < 2; model++) {
        hrl_sim_params_t p;
        hrl_sim_params_default(&p);
        if (model) p.robot.foot_heel = 0.03;
        hrl_sim_t *s = hrl_sim_new(&p);
        const double pike[3] = {0, -150 * D, 0};
        hrl_sim_reset(s, pike, ZERO3);
        const double half[2] = {-50 * D, 0};
        pd_run(s, half, 2000, NULL, NULL);
        hrl_sim_truth_t t;
        hrl_sim_truth(s, &t);
        if (!model) {
            ck_assert_double_gt(t.head_z, 0.4);
            ck_assert_double_lt(fabs(t.theta[0]), 1 * D);
        } else {
            ck_assert_double_lt(t.head_z, 0.05);
        }
        hrl_sim_free(s);
    }
}
END_TEST

START_TEST(lying_stays_at_rest)
{
    hrl_sim_t *s = hrl_sim_new(&P);
    const double lying[3] = {90 * D, 0, 0};
    hrl_sim_reset(s, lying, ZERO3);
    hrl_sim_truth_t t0, t;
    hrl_sim_truth(s, &t0);
    ck_assert_int_eq(t0.contacts, 15); /* foot, knee, hip and head all on the ground */
    run(s, 2000, ZERO2);
    hrl_sim_truth(s, &t);
    for (int i = 0; i < 3; i++) {
        ck_assert_double_eq_tol(t.theta[i], lying[i], 0.05 * D);
        ck_assert_double_le(fabs(t.theta_dot[i]), 1e-3);
    }
    ck_assert_double_le(fabs(t.ankle[0] - t0.ankle[0]), 1e-4);
    ck_assert_double_le(fabs(t.ankle[1] - t0.ankle[1]), 1e-3); /* settles into the soft ground */
    ck_assert_int_eq(t.contacts, 15);
    hrl_robot_state_t m;
    hrl_sim_read(s, &m);
    ck_assert_int_eq(m.contacts, 15);
    ck_assert_double_eq_tol(m.theta[0], 90 * D, 0.05 * D);
    hrl_sim_free(s);
}
END_TEST

START_TEST(joint_signs_and_stops)
{
    /* ODE's own hinge angle agrees with the angle read from the bodies */
    P.ground = false;
    P.fixture = HRL_FIX_WELD_SHANK;
    hrl_sim_t *s = hrl_sim_new(&P);
    const double th[3] = {0.2, 0.3, -0.4};
    hrl_sim_reset(s, th, ZERO3);
    hrl_sim_truth_t t;
    hrl_sim_truth(s, &t);
    ck_assert_double_eq_tol(t.theta[1], 0.3, 1e-12);
    ck_assert_double_eq_tol(t.theta[2], -0.4, 1e-12);
    ck_assert_double_eq_tol(t.hinge_angle[0], 0.3, 1e-9);
    ck_assert_double_eq_tol(t.hinge_angle[1], -0.4, 1e-9);
    /* a positive hip torque turns the trunk toward +phi: theta1 grows */
    const double up[3] = {0, 0, 0}, push[2] = {2.0, 0};
    hrl_sim_reset(s, up, ZERO3);
    run(s, 50, push);
    hrl_sim_truth(s, &t);
    ck_assert_double_gt(t.theta[1], 0.0);
    ck_assert_double_gt(t.theta_dot[1], 0.0);
    hrl_sim_free(s);

    /* asymmetric limits: the hip stops near -30 deg under a hard negative torque */
    P.robot.joint_min[0] = -30 * D;
    P.robot.joint_max[0] = 100 * D;
    s = hrl_sim_new(&P);
    hrl_sim_reset(s, up, ZERO3);
    const double pull[2] = {-10.0, 0};
    run(s, 1500, pull);
    hrl_sim_truth(s, &t);
    /* soft stop: 10 N m over 2000 N m/rad sinks 0.005 rad past it */
    ck_assert_double_eq_tol(t.theta[1], -30 * D - 10.0 / P.stop_kp, 0.5 * D);
    const double pushup[2] = {10.0, 0};
    run(s, 2000, pushup);
    hrl_sim_truth(s, &t);
    ck_assert_double_eq_tol(t.theta[1], 100 * D, 1.0 * D);
    hrl_sim_free(s);
}
END_TEST

START_TEST(contacts_when_dropped_and_folded)
{
    hrl_sim_t *s = hrl_sim_new(&P);
    const double lying[3] = {90 * D, 0, 0};
    hrl_sim_reset_at(s, lying, ZERO3, 0.2, ZERO2);
    hrl_robot_state_t m;
    hrl_sim_read(s, &m);
    ck_assert_int_eq(m.contacts, 0);
    /* lying with the trunk folded up to vertical: the head is off the ground, the hip on it */
    const double fold[3] = {90 * D, -90 * D, 0};
    hrl_sim_reset(s, fold, ZERO3);
    hrl_sim_read(s, &m);
    ck_assert(m.contacts & HRL_ROBOT_STATE_T_CONTACT_HIP);
    ck_assert(m.contacts & HRL_ROBOT_STATE_T_CONTACT_FOOT);
    ck_assert(!(m.contacts & HRL_ROBOT_STATE_T_CONTACT_HEAD));
    /* upright on the foot plate only */
    const double up[3] = {0, 0, 0};
    hrl_sim_reset(s, up, ZERO3);
    hrl_sim_read(s, &m);
    ck_assert_int_eq(m.contacts, HRL_ROBOT_STATE_T_CONTACT_FOOT);
    hrl_sim_free(s);
}
END_TEST

START_TEST(upright_holds_with_pd)
{
    /* Standing on the foot with the joints held stiff (the paper's servo gains, k = 0.26 N m/deg,
     * b = 0.017 N m s/deg, to 0) the robot stays up: the foot makes balance possible. Leaning
     * 8 deg toward +x puts the centre of mass beyond the 0.03 m heel: it must fall back. */
    hrl_sim_t *s = hrl_sim_new(&P);
    const double k = 0.26 / D, b = 0.017 / D;
    for (int lean = 0; lean < 2; lean++) {
        const double th[3] = {lean ? 8 * D : 2 * D, 0, 0};
        hrl_sim_reset(s, th, ZERO3);
        hrl_robot_state_t m;
        for (int n = 0; n < 3000; n++) {
            hrl_sim_read(s, &m);
            double tau[2] = {-k * m.theta[1] - b * m.theta_dot[1], -k * m.theta[2] - b * m.theta_dot[2]};
            hrl_sim_step(s, tau);
        }
        hrl_sim_truth_t t;
        hrl_sim_truth(s, &t);
        if (!lean) {
            ck_assert_double_le(fabs(t.theta[0]), 1 * D);
            ck_assert_double_gt(t.head_z, 0.7);
        } else {
            ck_assert_double_lt(t.head_z, 0.2);
            ck_assert(t.contacts & HRL_ROBOT_STATE_T_CONTACT_HEAD);
        }
    }
    hrl_sim_free(s);
}
END_TEST

START_TEST(full_torque_fold_rolls_up)
{
    /* The stand-up needs momentum: a hand policy (hip -24 N m, knee free, for 0.32 s; then the
     * paper's PD to upright) swings the trunk over the legs, the robot rolls onto its foot and
     * comes to theta_m ~ 8 deg with the head above 0.6 m, then falls back: possible within
     * 24 N m, not trivial. Slow folding (PD to -150 deg) never gets theta_m below 75 deg. */
    hrl_sim_t *s = hrl_sim_new(&P);
    const double lying[3] = {90 * D, 0, 0}, k = 0.26 / D, b = 0.017 / D;
    for (int slow = 0; slow < 2; slow++) {
        hrl_sim_reset(s, lying, ZERO3);
        double min_thm = 10, max_head = 0;
        hrl_sim_truth_t t;
        for (int n = 0; n < 2000; n++) {
            hrl_sim_truth(s, &t);
            double tau[2];
            if (slow) {
                tau[0] = fmax(-24, fmin(24, k * (-150 * D - t.theta[1]) - b * t.theta_dot[1]));
                tau[1] = fmax(-24, fmin(24, -k * t.theta[2] - b * t.theta_dot[2]));
            } else if (n < 320) {
                tau[0] = -24, tau[1] = 0;
            } else {
                tau[0] = fmax(-24, fmin(24, -k * t.theta[1] - b * t.theta_dot[1]));
                tau[1] = fmax(-24, fmin(24, -k * t.theta[2] - b * t.theta_dot[2]));
            }
            hrl_sim_step(s, tau);
            if (n > 200) min_thm = fmin(min_thm, hrl_kin_theta_m(&P.robot, t.theta));
            max_head = fmax(max_head, t.head_z);
        }
        if (slow) {
            ck_assert_double_gt(min_thm, 75 * D);
        } else {
            ck_assert_double_lt(min_thm, 15 * D);
            ck_assert_double_gt(max_head, 0.6);
        }
    }
    hrl_sim_free(s);
}
END_TEST

START_TEST(sensors_noise_delay_rates)
{
    /* off by default: reported = truth, rates = encoder differences over one step */
    P.ground = false;
    P.fixture = HRL_FIX_WELD_SHANK;
    hrl_sim_t *s = hrl_sim_new(&P);
    const double th[3] = {0, 60 * D, 0};
    hrl_sim_reset(s, th, ZERO3);
    hrl_robot_state_t m, prev;
    hrl_sim_read(s, &prev);
    hrl_sim_step(s, ZERO2);
    hrl_sim_read(s, &m);
    hrl_sim_truth_t t;
    hrl_sim_truth(s, &t);
    ck_assert(m.theta[1] == t.theta[1]);
    ck_assert_double_eq_tol(m.theta_dot[1], (m.theta[1] - prev.theta[1]) / 0.001, 1e-9);
    hrl_sim_free(s);

    /* a 5-tick delay on the hip encoder: the reading is the truth of 5 steps ago */
    P.delay[HRL_SENSOR_HIP] = 5;
    s = hrl_sim_new(&P);
    hrl_sim_reset(s, th, ZERO3);
    double hist[20];
    for (int k = 0; k < 20; k++) {
        hrl_sim_step(s, ZERO2);
        hrl_sim_truth(s, &t);
        hist[k] = t.theta[1];
        hrl_sim_read(s, &m);
        if (k >= 5) ck_assert(m.theta[1] == hist[k - 5]);
    }
    hrl_sim_free(s);

    /* Gaussian noise of 0.5 deg on the pitch: sample std within 5 % over 4000 readings */
    P.delay[HRL_SENSOR_HIP] = 0;
    P.noise[HRL_SENSOR_PITCH] = 0.5 * D;
    P.fixture = HRL_FIX_WELD_SHANK;
    s = hrl_sim_new(&P);
    hrl_sim_reset(s, th, ZERO3);
    double sum = 0, sq = 0;
    for (int k = 0; k < 4000; k++) {
        hrl_sim_step(s, ZERO2);
        hrl_sim_read(s, &m);
        double e = m.theta[0] - 0.0; /* the shank is welded at 0 */
        sum += e, sq += e * e;
    }
    double sd = sqrt(sq / 4000 - (sum / 4000) * (sum / 4000));
    ck_assert_double_eq_tol(sd, 0.5 * D, 0.05 * 0.5 * D);
    hrl_sim_free(s);
}
END_TEST

/* ---- determinism -------------------------------------------------------------------------- */

static void pattern(int k, double tau[2])
{
    double t = k * 0.001;
    tau[0] = -20.0 * sin(2 * M_PI * 0.7 * t) - 6.0;
    tau[1] = 12.0 * sin(2 * M_PI * 1.3 * t + 0.4);
}

static void record(hrl_sim_t *s, int n, hrl_robot_state_t *out)
{
    for (int k = 0; k < n; k++) {
        double tau[2];
        pattern(k, tau);
        hrl_sim_step(s, tau);
        memset(&out[k], 0, sizeof out[k]);
        hrl_sim_read(s, &out[k]);
    }
}

START_TEST(deterministic_after_reset)
{
    enum { N = 3000 };
    P.noise[HRL_SENSOR_GYRO] = 1.0 * D; /* the noise stream must repeat too */
    hrl_robot_state_t *a = calloc(N, sizeof *a), *b = calloc(N, sizeof *b), *c = calloc(N, sizeof *c);
    hrl_sim_t *s1 = hrl_sim_new(&P), *s2 = hrl_sim_new(&P);
    const double lying[3] = {90 * D, 0, 0};
    hrl_sim_reset(s1, lying, ZERO3);
    /* s2 has a different past before its reset */
    const double other[3] = {0, 0.4, 0.1}, jolt[2] = {5, -5};
    hrl_sim_reset(s2, other, ZERO3);
    run(s2, 700, jolt);
    hrl_sim_reset(s2, lying, ZERO3);
    /* interleaved, so shared global state in ODE would show */
    for (int k = 0; k < N; k++) {
        double tau[2];
        pattern(k, tau);
        hrl_sim_step(s1, tau);
        hrl_sim_step(s2, tau);
        memset(&a[k], 0, sizeof a[k]);
        memset(&b[k], 0, sizeof b[k]);
        hrl_sim_read(s1, &a[k]);
        hrl_sim_read(s2, &b[k]);
    }
    ck_assert_int_eq(memcmp(a, b, N * sizeof *a), 0);
    /* reset, run, reset, run on one sim */
    hrl_sim_reset(s1, lying, ZERO3);
    record(s1, N, c);
    ck_assert_int_eq(memcmp(a, c, N * sizeof *a), 0);
    /* and the run did something: the hip moved by tens of degrees, contacts changed */
    double span = 0;
    for (int k = 0; k < N; k++) span = fmax(span, fabs(a[k].theta[1]));
    ck_assert_double_gt(span, 20 * D);
    /* a different noise stream gives a different run */
    hrl_sim_set_noise_stream(s1, 7);
    hrl_sim_reset(s1, lying, ZERO3);
    record(s1, N, c);
    ck_assert_int_ne(memcmp(a, c, N * sizeof *a), 0);
    hrl_sim_free(s1);
    hrl_sim_free(s2);
    free(a);
    free(b);
    free(c);
}
END_TEST

START_TEST(bad_torque_not_applied)
{
    hrl_sim_t *s = hrl_sim_new(&P);
    const double nan2[2] = {NAN, 1.0};
    ck_assert_int_eq(hrl_sim_step(s, nan2), -1);
    hrl_robot_state_t m;
    hrl_sim_read(s, &m);
    ck_assert(m.tau[0] == 0.0 && m.tau[1] == 0.0);
    hrl_sim_free(s);
}
END_TEST

START_TEST(params_from_config)
{
    hrl_cfg_t *cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "sim.stepper=quick");
    hrl_cfg_set(cfg, "sim.fixture=pin_ankle");
    hrl_cfg_set(cfg, "sensors.hip_delay=3");
    hrl_cfg_set(cfg, "sensors.gyro_noise_deg_s=2");
    hrl_cfg_set(cfg, "robot.friction=0.6");
    hrl_sim_params_t p;
    ck_assert_int_eq(hrl_sim_params_from_config(&p, cfg), 0);
    ck_assert_int_eq(p.stepper, HRL_SIM_STEP_QUICK);
    ck_assert_int_eq(p.fixture, HRL_FIX_PIN_ANKLE);
    ck_assert_int_eq(p.delay[HRL_SENSOR_HIP], 3);
    ck_assert_double_eq_tol(p.noise[HRL_SENSOR_GYRO], 2 * D, 1e-15);
    ck_assert_double_eq_tol(p.robot.friction, 0.6, 1e-15);
    ck_assert(p.dt == 0.001);
    const char *const owned[] = {"robot", "sim", "sensors", NULL};
    ck_assert_int_eq(hrl_cfg_finish(cfg, owned), 0);
    hrl_cfg_free(cfg);

    cfg = hrl_cfg_new();
    hrl_cfg_set(cfg, "sensors.knee_delay=1000");
    ck_assert_int_eq(hrl_sim_params_from_config(&p, cfg), -1);
    ck_assert_ptr_nonnull(strstr(hrl_cfg_error(cfg), "sensors.knee_delay"));
    hrl_cfg_free(cfg);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("sim");
    TCase *v = tcase_create("validation");
    tcase_add_checked_fixture(v, setup, NULL);
    tcase_set_timeout(v, 120);
    tcase_add_test(v, free_fall);
    tcase_add_test(v, pendulum_trunk);
    tcase_add_test(v, pendulum_whole_robot);
    tcase_add_test(v, static_torques_hold_posture);
    tcase_add_test(v, energy_without_contact_or_damping);
    tcase_add_test(v, lying_stays_at_rest);
    tcase_add_test(v, joint_signs_and_stops);
    tcase_add_test(v, contacts_when_dropped_and_folded);
    tcase_add_test(v, upright_holds_with_pd);
    tcase_add_test(v, default_lying_is_a_rest_state);
    tcase_add_test(v, default_upright_holds_both_ways);
    tcase_add_test(v, default_pike_unfolds_with_pd);
    tcase_add_test(v, full_torque_fold_rolls_up);
    tcase_add_test(v, sensors_noise_delay_rates);
    suite_add_tcase(su, v);
    TCase *d = tcase_create("determinism");
    tcase_add_checked_fixture(d, setup, NULL);
    tcase_set_timeout(d, 120);
    tcase_add_test(d, deterministic_after_reset);
    tcase_add_test(d, bad_torque_not_applied);
    tcase_add_test(d, params_from_config);
    suite_add_tcase(su, d);
    SRunner *r = srunner_create(su);
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
