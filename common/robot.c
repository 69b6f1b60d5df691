/* Robot model (Table 3 of the paper plus the contact geometry chosen in docs/model.md) and its planar
 * kinematics as pure functions. */
#include "common/robot.h"

#include <math.h>
#include <stdio.h>

void hrl_robot_default(hrl_robot_t *r)
{
    /* Table 3. Centres of mass at mid-link; inertias read as about the centre of mass. One capsule
     * radius for all links. The robot lies face down and stands up through a pike (hip_sign -1), on
     * a foot 0.20 m long centred at the ankle (docs/model.md, docs/notebook/standup.md). */
    r->link[HRL_TRUNK] = (hrl_link_t){0.40, 0.85, 0.064, 0.20, 0.03};
    r->link[HRL_THIGH] = (hrl_link_t){0.15, 3.5, 0.11, 0.075, 0.03};
    r->link[HRL_SHANK] = (hrl_link_t){0.15, 0.46, 0.011, 0.075, 0.03};
    r->foot_toe = 0.10;
    r->foot_heel = 0.10;
    r->foot_thick = 0.03; /* not thinner than the shank radius, or the capsule pokes through the sole */
    r->foot_mass = 0.0;
    r->friction = 1.0;
    r->restitution = 0.0;
    r->joint_damping = 0.0;
    r->joint_min[0] = -160 * HRL_DEG; /* hip: folds far forward, the stand-up uses down to -150 */
    r->joint_max[0] = 160 * HRL_DEG;
    r->joint_min[1] = -160 * HRL_DEG; /* knee */
    r->joint_max[1] = 160 * HRL_DEG;
    r->gravity = 9.81;
    r->joint_sign[0] = -1.0; /* the hip folds toward the ground side: lying face down */
    r->joint_sign[1] = 1.0;
    /* the rest state of this model lying face down under the servo's hold of (0, 0): measured
     * (tests/unit/test_sim.c checks that it stays put) */
    r->lying[0] = 106.9 * HRL_DEG;
    r->lying[1] = 8.5 * HRL_DEG;
    r->lying[2] = -8.4 * HRL_DEG;
}

void hrl_robot_supine(hrl_robot_t *r)
{
    hrl_robot_default(r);
    r->foot_heel = 0.03; /* = the capsule radius: lying rests on every link and the heel at once */
    r->joint_sign[0] = 1.0;
    r->lying[0] = 90 * HRL_DEG;
    r->lying[1] = r->lying[2] = 0.0;
}

static void read_link(hrl_cfg_t *cfg, const char *name, hrl_link_t *l)
{
    char k[64];
#define KEY(s) (snprintf(k, sizeof k, "%s_%s", name, s), k)
    l->length = hrl_cfg_double(cfg, "robot", KEY("length"), l->length, 0.01, 5.0);
    l->mass = hrl_cfg_double(cfg, "robot", KEY("mass"), l->mass, 0.001, 100.0);
    l->inertia = hrl_cfg_double(cfg, "robot", KEY("inertia"), l->inertia, 1e-6, 10.0);
    /* the centre of mass lies on the link: its range is the link just read */
    l->com = hrl_cfg_double(cfg, "robot", KEY("com"), l->com, 0.0, l->length);
    l->radius = hrl_cfg_double(cfg, "robot", KEY("radius"), l->radius, 0.001, 0.5);
#undef KEY
}

int hrl_robot_from_config(hrl_robot_t *r, hrl_cfg_t *cfg)
{
    hrl_robot_default(r);
    read_link(cfg, "trunk", &r->link[HRL_TRUNK]);
    read_link(cfg, "thigh", &r->link[HRL_THIGH]);
    read_link(cfg, "shank", &r->link[HRL_SHANK]);
    r->foot_toe = hrl_cfg_double(cfg, "robot", "foot_toe", r->foot_toe, 0.0, 1.0);
    r->foot_heel = hrl_cfg_double(cfg, "robot", "foot_heel", r->foot_heel, 0.0, 1.0);
    r->foot_thick = hrl_cfg_double(cfg, "robot", "foot_thick", r->foot_thick, 0.001, 0.2);
    r->foot_mass = hrl_cfg_double(cfg, "robot", "foot_mass", r->foot_mass, 0.0, 10.0);
    r->friction = hrl_cfg_double(cfg, "robot", "friction", r->friction, 0.0, 10.0);
    r->restitution = hrl_cfg_double(cfg, "robot", "restitution", r->restitution, 0.0, 1.0);
    r->joint_damping = hrl_cfg_double(cfg, "robot", "joint_damping", r->joint_damping, 0.0, 10.0);
    r->joint_min[0] = hrl_cfg_deg(cfg, "robot", "hip_min_deg", r->joint_min[0] / HRL_DEG, -180, 0);
    r->joint_max[0] = hrl_cfg_deg(cfg, "robot", "hip_max_deg", r->joint_max[0] / HRL_DEG, 0, 180);
    r->joint_min[1] = hrl_cfg_deg(cfg, "robot", "knee_min_deg", r->joint_min[1] / HRL_DEG, -180, 0);
    r->joint_max[1] = hrl_cfg_deg(cfg, "robot", "knee_max_deg", r->joint_max[1] / HRL_DEG, 0, 180);
    r->gravity = hrl_cfg_double(cfg, "robot", "gravity", r->gravity, 0.0, 100.0);
    /* a reading of the paper's joint signs (docs/notebook/feasibility-standup.md), not a hardware choice */
    static const char *const sk[2] = {"hip_sign", "knee_sign"};
    for (int j = 0; j < 2; j++) {
        long v = hrl_cfg_int(cfg, "robot", sk[j], (long)r->joint_sign[j], -1, 1);
        if (v == 0) hrl_cfg_fail(cfg, "[robot] %s must be 1 or -1", sk[j]);
        r->joint_sign[j] = v < 0 ? -1.0 : 1.0;
    }
    double ly[3] = {r->lying[0] / HRL_DEG, r->lying[1] / HRL_DEG, r->lying[2] / HRL_DEG};
    if (hrl_cfg_doubles(cfg, "robot", "lying_deg", ly, 3, ly, 3) != 3 && !hrl_cfg_error(cfg))
        hrl_cfg_fail(cfg, "[robot] lying_deg needs 3 values (theta0, theta1, theta2 in deg)");
    for (int i = 0; i < 3; i++) r->lying[i] = ly[i] * HRL_DEG;
    return hrl_cfg_error(cfg) ? -1 : 0;
}

double hrl_robot_total_length(const hrl_robot_t *r)
{
    return r->link[0].length + r->link[1].length + r->link[2].length;
}

double hrl_robot_total_mass(const hrl_robot_t *r)
{
    return r->link[0].mass + r->link[1].mass + r->link[2].mass + r->foot_mass;
}

void hrl_kin_link_angles(const double theta[3], double phi[3])
{
    phi[HRL_SHANK] = theta[0];
    phi[HRL_THIGH] = theta[0] + theta[2];
    phi[HRL_TRUNK] = theta[0] + theta[2] + theta[1];
}

void hrl_kin_link_angles_r(const hrl_robot_t *r, const double theta[3], double phi[3])
{
    phi[HRL_SHANK] = theta[0];
    phi[HRL_THIGH] = theta[0] + r->joint_sign[1] * theta[2];
    phi[HRL_TRUNK] = phi[HRL_THIGH] + r->joint_sign[0] * theta[1];
}

void hrl_kin_pose(const hrl_robot_t *r, const double theta[3], hrl_pose_t *p)
{
    double phi[3];
    hrl_kin_link_angles_r(r, theta, phi);
    const double *base[3];
    double *tip[3];
    p->ankle[0] = p->ankle[1] = 0.0;
    base[HRL_SHANK] = p->ankle, tip[HRL_SHANK] = p->knee;
    base[HRL_THIGH] = p->knee, tip[HRL_THIGH] = p->hip;
    base[HRL_TRUNK] = p->hip, tip[HRL_TRUNK] = p->head;
    static const int order[3] = {HRL_SHANK, HRL_THIGH, HRL_TRUNK};
    double m = 0, cx = 0, cz = 0;
    for (int k = 0; k < 3; k++) {
        int i = order[k];
        const hrl_link_t *l = &r->link[i];
        double s = sin(phi[i]), c = cos(phi[i]);
        tip[i][0] = base[i][0] + l->length * s;
        tip[i][1] = base[i][1] + l->length * c;
        p->com_link[i][0] = base[i][0] + l->com * s;
        p->com_link[i][1] = base[i][1] + l->com * c;
        m += l->mass;
        cx += l->mass * p->com_link[i][0];
        cz += l->mass * p->com_link[i][1];
    }
    /* the foot's mass sits at the ankle */
    m += r->foot_mass;
    p->com[0] = cx / m;
    p->com[1] = cz / m;
}

double hrl_kin_pose_theta_m(const hrl_pose_t *p)
{
    return atan2(p->com[0] - p->ankle[0], p->com[1] - p->ankle[1]);
}

double hrl_kin_theta_m(const hrl_robot_t *r, const double theta[3])
{
    hrl_pose_t p;
    hrl_kin_pose(r, theta, &p);
    return hrl_kin_pose_theta_m(&p);
}

void hrl_kin_posture(const hrl_robot_t *r, const double theta[3], double X[3])
{
    X[0] = hrl_kin_theta_m(r, theta);
    X[1] = theta[1];
    X[2] = theta[2];
}

void hrl_kin_foot_corners(const hrl_robot_t *r, double theta0, double c[4][2])
{
    double ax = sin(theta0), az = cos(theta0); /* shank axis, ankle to knee */
    double tx = -az, tz = ax;                  /* toward the toes */
    const double u[4] = {-r->foot_heel, r->foot_toe, r->foot_toe, -r->foot_heel};
    const double w[4] = {-r->foot_thick, -r->foot_thick, 0.0, 0.0};
    for (int i = 0; i < 4; i++) {
        c[i][0] = u[i] * tx + w[i] * ax;
        c[i][1] = u[i] * tz + w[i] * az;
    }
}

double hrl_kin_ankle_height(const hrl_robot_t *r, const double theta[3])
{
    /* The lowest point, relative to the ankle, of every contact shape the simulator has. */
    hrl_pose_t p;
    hrl_kin_pose(r, theta, &p);
    const double *base[3] = {p.hip, p.knee, p.ankle}, *tip[3] = {p.head, p.hip, p.knee};
    double low = INFINITY;
    for (int i = 0; i < 3; i++)
        low = fmin(low, fmin(base[i][1], tip[i][1]) - r->link[i].radius);
    double c[4][2];
    hrl_kin_foot_corners(r, theta[0], c);
    for (int i = 0; i < 4; i++) low = fmin(low, c[i][1]);
    return -low;
}

void hrl_kin_theta_from_posture(const hrl_robot_t *r, const double X[3], double theta[3])
{
    double t0[3] = {0.0, X[1], X[2]};
    theta[0] = X[0] - hrl_kin_theta_m(r, t0);
    theta[1] = X[1];
    theta[2] = X[2];
}

double hrl_kin_head_height(const hrl_robot_t *r, const double theta[3], double ankle_z)
{
    hrl_pose_t p;
    hrl_kin_pose(r, theta, &p);
    return ankle_z + p.head[1];
}

double hrl_kin_hip_height(const hrl_robot_t *r, const double theta[3], double ankle_z)
{
    hrl_pose_t p;
    hrl_kin_pose(r, theta, &p);
    return ankle_z + p.hip[1];
}

void hrl_kin_gravity_torques(const hrl_robot_t *r, const double theta[3], double tau[2])
{
    /* Static torque the joint must apply on its distal part: gravity moment of everything above it
     * about the joint, in the plane. Positive torque turns the distal link toward +phi (+x). A mass at
     * horizontal offset dx from the joint gives moment  m g dx  turning it toward +x; the joint holds it
     * with the opposite torque. */
    hrl_pose_t p;
    hrl_kin_pose(r, theta, &p);
    const hrl_link_t *tr = &r->link[HRL_TRUNK], *th = &r->link[HRL_THIGH];
    double g = r->gravity;
    double m_hip = tr->mass * (p.com_link[HRL_TRUNK][0] - p.hip[0]);
    double m_knee = m_hip + tr->mass * (p.hip[0] - p.knee[0]) +
                    th->mass * (p.com_link[HRL_THIGH][0] - p.knee[0]);
    /* a flipped joint raises its angle by turning the distal link toward -phi */
    tau[0] = -g * m_hip * r->joint_sign[0];
    tau[1] = -g * m_knee * r->joint_sign[1];
}
