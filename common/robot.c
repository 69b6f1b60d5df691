/* Robot model (Table 3) and planar kinematics. */
#include "common/robot.h"

#include <math.h>
#include <stdio.h>

void hrl_robot_default(hrl_robot_t *r)
{
    /* Table 3. Centres of mass at mid-link; inertias read as about the centre of mass. */
    r->link[HRL_TRUNK] = (hrl_link_t){0.40, 0.85, 0.064, 0.20, 0.03};
    r->link[HRL_THIGH] = (hrl_link_t){0.15, 3.5, 0.11, 0.075, 0.04};
    r->link[HRL_SHANK] = (hrl_link_t){0.15, 0.46, 0.011, 0.075, 0.03};
    r->foot_toe = 0.10;
    r->foot_heel = 0.03;
    r->foot_thick = 0.02;
    r->foot_mass = 0.0;
    r->friction = 1.0;
    r->restitution = 0.0;
    r->joint_damping = 0.0;
    r->joint_min[0] = -160 * HRL_DEG; /* hip: folds far forward, the stand-up uses down to -150 */
    r->joint_max[0] = 160 * HRL_DEG;
    r->joint_min[1] = -160 * HRL_DEG; /* knee */
    r->joint_max[1] = 160 * HRL_DEG;
    r->gravity = 9.81;
}

static void read_link(hrl_cfg_t *cfg, const char *name, hrl_link_t *l)
{
    char k[64];
#define KEY(s) (snprintf(k, sizeof k, "%s_%s", name, s), k)
    l->length = hrl_cfg_double(cfg, "robot", KEY("length"), l->length, 0.01, 5.0);
    l->mass = hrl_cfg_double(cfg, "robot", KEY("mass"), l->mass, 0.001, 100.0);
    l->inertia = hrl_cfg_double(cfg, "robot", KEY("inertia"), l->inertia, 1e-6, 10.0);
    l->com = hrl_cfg_double(cfg, "robot", KEY("com"), l->com, 0.0, 5.0);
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
    r->joint_min[0] = hrl_cfg_deg(cfg, "robot", "hip_min_deg", -160, -180, 0);
    r->joint_max[0] = hrl_cfg_deg(cfg, "robot", "hip_max_deg", 160, 0, 180);
    r->joint_min[1] = hrl_cfg_deg(cfg, "robot", "knee_min_deg", -160, -180, 0);
    r->joint_max[1] = hrl_cfg_deg(cfg, "robot", "knee_max_deg", 160, 0, 180);
    r->gravity = hrl_cfg_double(cfg, "robot", "gravity", r->gravity, 0.0, 100.0);
    for (int i = 0; i < 3; i++)
        if (r->link[i].com > r->link[i].length) {
            hrl_cfg_set(cfg, "robot.__invalid=1"); /* keeps the first error path simple */
            return -1;
        }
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

void hrl_kin_pose(const hrl_robot_t *r, const double theta[3], hrl_pose_t *p)
{
    double phi[3];
    hrl_kin_link_angles(theta, phi);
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

double hrl_kin_theta_m(const hrl_robot_t *r, const double theta[3])
{
    hrl_pose_t p;
    hrl_kin_pose(r, theta, &p);
    return atan2(p.com[0] - p.ankle[0], p.com[1] - p.ankle[1]);
}

void hrl_kin_posture(const hrl_robot_t *r, const double theta[3], double X[3])
{
    X[0] = hrl_kin_theta_m(r, theta);
    X[1] = theta[1];
    X[2] = theta[2];
}

double hrl_kin_ankle_height(const hrl_robot_t *r, double theta0)
{
    /* Lowest point of the foot plate (a segment through the ankle, normal to the shank, thickness
     * below) and of the shank capsule, relative to the ankle. The ankle sits that far above ground. */
    double s = sin(theta0), c = cos(theta0);
    /* foot direction toward the toes: the shank's axis rotated -90 deg: (-c, s) */
    double toe_z = s * r->foot_toe, heel_z = -s * r->foot_heel;
    double low_foot = fmin(toe_z, heel_z) - r->foot_thick * fabs(c);
    double rs = r->link[HRL_SHANK].radius;
    double low_shank = fmin(0.0, r->link[HRL_SHANK].length * c) - rs;
    return -fmin(low_foot, low_shank);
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
    tau[0] = -g * m_hip;
    tau[1] = -g * m_knee;
}
