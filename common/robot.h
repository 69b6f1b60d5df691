/* The robot: three links in the sagittal plane, Table 3 of the paper, and its kinematics as pure
 * functions. Frame: x forward along the ground (the robot lies along +x), z up, foot's ankle at the
 * origin of the kinematic chain. Angles from vertical, positive tilting toward +x:
 *   shank (link3) absolute angle = theta0            (the pitch sensor)
 *   thigh (link2) absolute angle = theta0 + theta2   (knee theta2)
 *   trunk (link1) absolute angle = theta0 + theta2 + theta1 (hip theta1)
 * Lying: theta = (90, 0, 0) deg; upright: (0, 0, 0). A stand-up folds the hip (theta1 < 0), so the
 * trunk swings up and back over the legs. docs/model.md gives the reasons for this reading. */
#ifndef HRL_COMMON_ROBOT_H
#define HRL_COMMON_ROBOT_H

#include "common/config.h"

enum { HRL_TRUNK = 0, HRL_THIGH = 1, HRL_SHANK = 2 }; /* paper's link1, link2, link3 */

typedef struct {
    double length;  /* m, joint to joint (or joint to free end) */
    double mass;    /* kg */
    double inertia; /* kg m^2, about the centre of mass, axis normal to the plane */
    double com;     /* m, centre of mass from the link's lower joint (ankle, knee, hip) */
    double radius;  /* m, contact capsule radius */
} hrl_link_t;

typedef struct {
    hrl_link_t link[3]; /* indexed HRL_TRUNK, HRL_THIGH, HRL_SHANK */
    double foot_toe;    /* m, foot plate length from the ankle toward the toes (-x when upright) */
    double foot_heel;   /* m, foot plate length from the ankle toward the heel (+x when upright) */
    double foot_thick;  /* m, foot plate thickness */
    double foot_mass;   /* kg, point mass at the ankle, added to the shank (default 0: Table 3's
                           shank mass is read as including the foot) */
    double friction;    /* Coulomb friction coefficient with the ground */
    double restitution; /* ground bounce, 0..1 */
    double joint_damping; /* N m s/rad, viscous friction in each joint */
    double joint_min[2];  /* rad, hip and knee limits (mechanical stops in the sim) */
    double joint_max[2];
    double gravity;       /* m/s^2 */
    double joint_sign[2]; /* hip, knee: +1 the convention above; -1 reads that joint the other way
                             (e.g. knee: thigh = theta0 - theta2), kinematics and sim alike */
    double lying[3];      /* rad, (theta0, theta1, theta2) of the robot lying at rest, where every
                             trial starts: the paper's (90, 0, 0) deg, moved by the foot it rests on
                             and the servo's hold of the straight joints (docs/model.md) */
} hrl_robot_t;

/* Table 3 defaults and the geometry chosen here (docs/model.md). */
void hrl_robot_default(hrl_robot_t *r);
/* The first reading (docs/notebook/standup.md): lying on the back (hip_sign 1), heel 0.03 m, lying at
 * (90, 0, 0) deg. Kept for comparison; the geometry tests' hand-computed values use it. */
void hrl_robot_supine(hrl_robot_t *r);
/* Reads section [robot] over the defaults. Returns 0, or -1 with the error recorded in cfg. */
int hrl_robot_from_config(hrl_robot_t *r, hrl_cfg_t *cfg);

double hrl_robot_total_length(const hrl_robot_t *r); /* L, m */
double hrl_robot_total_mass(const hrl_robot_t *r);

/* Positions in the plane, relative to the ankle (so the ground is at z = -ankle height). */
typedef struct {
    double ankle[2], knee[2], hip[2], head[2]; /* (x, z), m */
    double com_link[3][2];                     /* each link's centre of mass */
    double com[2];                             /* whole robot */
} hrl_pose_t;

/* theta = (theta0, theta1, theta2), rad. */
void hrl_kin_pose(const hrl_robot_t *r, const double theta[3], hrl_pose_t *p);
/* theta_m of a pose already computed (the same value as hrl_kin_theta_m). */
double hrl_kin_pose_theta_m(const hrl_pose_t *p);
/* theta_m: angle from vertical of the ankle-to-centre-of-mass line, rad (lying pi/2, upright 0). */
double hrl_kin_theta_m(const hrl_robot_t *r, const double theta[3]);
/* The upper-level posture X = (theta_m, theta1, theta2), rad. */
void hrl_kin_posture(const hrl_robot_t *r, const double theta[3], double X[3]);
/* Heights above the ground of the head and hip, m, given the ankle's height above the ground. */
double hrl_kin_head_height(const hrl_robot_t *r, const double theta[3], double ankle_z);
double hrl_kin_hip_height(const hrl_robot_t *r, const double theta[3], double ankle_z);
/* Height of the ankle above the ground when the robot, in posture theta, rests with its lowest point
 * (any link capsule or a corner of the foot plate) on z = 0. Lying with the default geometry it is
 * the capsule radius (shank, thigh, trunk and heel all touch); upright it is the foot thickness. */
double hrl_kin_ankle_height(const hrl_robot_t *r, const double theta[3]);
/* theta0 that gives the upper-level posture X = (theta_m, theta1, theta2): rotating the whole robot
 * about the ankle turns theta_m by the same angle, so theta0 = theta_m - theta_m(0, theta1, theta2).
 * Fills theta = (theta0, X[1], X[2]). */
void hrl_kin_theta_from_posture(const hrl_robot_t *r, const double X[3], double theta[3]);
/* The foot plate's corners relative to the ankle, (x, z): heel-sole, toe-sole, toe-top, heel-top.
 * Sole = the face away from the shank. Toe direction: the shank axis turned +90 deg, -x upright. */
void hrl_kin_foot_corners(const hrl_robot_t *r, double theta0, double c[4][2]);
/* Gravity torques at hip and knee (N m) that hold `theta` still with the foot fixed: the joint
 * torques a static posture needs, from the model's own kinematics. Sign: torque on the distal link. */
void hrl_kin_gravity_torques(const hrl_robot_t *r, const double theta[3], double tau[2]);
/* Joint angles from the shank angle out: absolute link angles (trunk, thigh, shank), rad, with the
 * default joint signs (+1, +1). */
void hrl_kin_link_angles(const double theta[3], double phi[3]);
/* The same with the model's joint_sign: thigh = theta0 + s2 theta2, trunk = thigh + s1 theta1. Also
 * maps joint rates to link rates. */
void hrl_kin_link_angles_r(const hrl_robot_t *r, const double theta[3], double phi[3]);

#endif
