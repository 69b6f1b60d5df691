/* The ODE model of the planar robot. Model frame (x forward, z up) maps to ODE's (x, y); ODE's z is
 * the lateral axis, so every body turns about z and a link's angle from vertical phi (robot.h) is
 * minus its ODE rotation angle. Each link is a body at its centre of mass whose local +y runs from
 * its lower joint to its upper end; the foot plate is a second geom on the shank body. */
#include "sim/sim.h"

#include <math.h>
#include <ode/ode.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#define MAXC_GEOM 4
#define MAXC (4 * MAXC_GEOM)

struct hrl_sim {
    hrl_sim_params_t p;
    dWorldID world;
    dJointGroupID cgroup;
    dGeomID plane;
    dBodyID body[3];      /* HRL_TRUNK, HRL_THIGH, HRL_SHANK */
    dGeomID geom[3], foot;
    dJointID joint[2];    /* hip, knee: hinge, or fixed when locked */
    dJointID fixture, plane2d;
    double com_local[3];  /* m, each body's centre of mass from the link's lower joint */
    double mass[3], inertia[3];
    /* each body's phi and its sine and cosine, for the state the bodies are in now: computed once
     * after every place and step (pose()), so the sensors, contacts and truth take no atan2 */
    double phi[3], sphi[3], cphi[3];

    dContactGeom contact[MAXC]; /* found after the last step, used by the next one */
    int ncontact;
    int32_t contact_bits;

    double tau[2]; /* last applied */
    int64_t steps;
    bool faulted;

    /* sensors */
    hrl_rng_t rng;
    uint64_t stream;
    double hist[4][HRL_SIM_MAX_DELAY + 1]; /* pitch, gyro, hip, knee samples, ring */
    int head;                              /* index of the newest sample */
    double enc_prev[2], rate[2];           /* last delivered encoder angles, filtered rates */
    double out_theta[3], out_theta_dot[3]; /* what hrl_sim_read reports */
};

/* ---- parameters -------------------------------------------------------------------------- */

void hrl_sim_params_default(hrl_sim_params_t *p)
{
    memset(p, 0, sizeof *p);
    hrl_robot_default(&p->robot);
    p->dt = 0.001;
    p->stepper = HRL_SIM_STEP_DIRECT;
    p->quick_iters = 50;
    p->erp = 0.2;
    p->cfm = 1e-6;
    p->contact_kp = 2e5;
    p->contact_kd = 2e3;
    p->stop_kp = 2000.0;
    p->stop_kd = 20.0;
    p->tau_limit = 24.0;
    p->kd_limit = 10.0;
    p->contact_margin = 0.001;
    p->ground = true;
    p->fixture = HRL_FIX_FREE;
    p->status_every_ms = 100;
    p->seed = 1;
}

int hrl_sim_params_from_config(hrl_sim_params_t *p, hrl_cfg_t *cfg)
{
    hrl_sim_params_default(p);
    if (hrl_robot_from_config(&p->robot, cfg) < 0) return -1;
    static const char *const steppers[] = {"direct", "quick", NULL};
    static const char *const fixtures[] = {"free", "pin_ankle", "weld_shank", NULL};
    p->dt = hrl_cfg_double(cfg, "sim", "dt", p->dt, 1e-5, 0.01);
    p->stepper = hrl_cfg_choice(cfg, "sim", "stepper", steppers, p->stepper);
    p->quick_iters = (int)hrl_cfg_int(cfg, "sim", "quick_iters", p->quick_iters, 1, 10000);
    p->erp = hrl_cfg_double(cfg, "sim", "erp", p->erp, 0.0, 1.0);
    p->cfm = hrl_cfg_double(cfg, "sim", "cfm", p->cfm, 0.0, 1.0);
    p->contact_kp = hrl_cfg_double(cfg, "sim", "contact_kp", p->contact_kp, 1.0, 1e9);
    p->contact_kd = hrl_cfg_double(cfg, "sim", "contact_kd", p->contact_kd, 0.0, 1e7);
    p->stop_kp = hrl_cfg_double(cfg, "sim", "stop_kp", p->stop_kp, 1.0, 1e8);
    p->stop_kd = hrl_cfg_double(cfg, "sim", "stop_kd", p->stop_kd, 0.0, 1e6);
    p->tau_limit = hrl_cfg_double(cfg, "sim", "tau_limit", p->tau_limit, 0.0, 1000.0);
    p->kd_limit = hrl_cfg_double(cfg, "sim", "kd_limit", p->kd_limit, 0.0, 1000.0);
    p->contact_margin = hrl_cfg_double(cfg, "sim", "contact_margin", p->contact_margin, 0.0, 0.1);
    p->ground = hrl_cfg_bool(cfg, "sim", "ground", p->ground);
    p->fixture = hrl_cfg_choice(cfg, "sim", "fixture", fixtures, p->fixture);
    p->lock_hip = hrl_cfg_bool(cfg, "sim", "lock_hip", p->lock_hip);
    p->lock_knee = hrl_cfg_bool(cfg, "sim", "lock_knee", p->lock_knee);
    p->status_every_ms = (int)hrl_cfg_int(cfg, "sim", "status_every_ms", p->status_every_ms, 1, 1000000);

    static const char *const name[4] = {"pitch", "gyro", "hip", "knee"};
    static const char *const unit[4] = {"deg", "deg_s", "deg", "deg"};
    char k[64];
    for (int i = 0; i < 4; i++) {
        snprintf(k, sizeof k, "%s_noise_%s", name[i], unit[i]);
        p->noise[i] = hrl_cfg_deg(cfg, "sensors", k, 0.0, 0.0, 1000.0);
        snprintf(k, sizeof k, "%s_delay", name[i]);
        p->delay[i] = (int)hrl_cfg_int(cfg, "sensors", k, 0, 0, HRL_SIM_MAX_DELAY);
    }
    p->enc_resolution = hrl_cfg_deg(cfg, "sensors", "encoder_resolution_deg", 0.0, 0.0, 10.0);
    p->rate_tau = hrl_cfg_double(cfg, "sensors", "rate_filter_tau", 0.0, 0.0, 1.0);
    p->seed = (uint64_t)hrl_cfg_int(cfg, "sensors", "seed", 1, 0, 0x7fffffffffffffffL);
    return hrl_cfg_error(cfg) ? -1 : 0;
}

/* ---- geometry helpers ---------------------------------------------------------------------- */

static double wrap(double a) { return a - 2.0 * M_PI * floor((a + M_PI) / (2.0 * M_PI)); }

/* Angle phi from vertical (positive toward +x) of a body, and its rate. */
static double body_phi(dBodyID b)
{
    const dReal *R = dBodyGetRotation(b);
    return atan2(R[1], R[0]);
}
static double body_phidot(dBodyID b) { return -dBodyGetAngularVel(b)[2]; }

/* The pose cache (phi, sin, cos per body) for the bodies' state now. */
static void pose(hrl_sim_t *s)
{
    for (int i = 0; i < 3; i++) {
        s->phi[i] = body_phi(s->body[i]);
        s->sphi[i] = sin(s->phi[i]);
        s->cphi[i] = cos(s->phi[i]);
    }
}

static void set_body_phi(dBodyID b, double phi)
{
    dQuaternion q = {cos(-phi / 2), 0, 0, sin(-phi / 2)};
    dBodySetQuaternion(b, q);
}

/* Puts the three bodies in joint state (theta, theta_dot) with the ankle at `ankle`, moving at va. */
static void place(hrl_sim_t *s, const double theta[3], const double theta_dot[3],
                  const double ankle[2], const double va[2])
{
    double phi[3], phid[3];
    hrl_kin_link_angles_r(&s->p.robot, theta, phi);
    hrl_kin_link_angles_r(&s->p.robot, theta_dot, phid);
    static const int order[3] = {HRL_SHANK, HRL_THIGH, HRL_TRUNK};
    double base[2] = {ankle[0], ankle[1]}, vb[2] = {va[0], va[1]};
    for (int k = 0; k < 3; k++) {
        int i = order[k];
        double sn = sin(phi[i]), cs = cos(phi[i]), c = s->com_local[i];
        double L = s->p.robot.link[i].length;
        dBodySetPosition(s->body[i], base[0] + c * sn, base[1] + c * cs, 0.0);
        set_body_phi(s->body[i], phi[i]);
        /* d/dt (sin, cos) = phidot (cos, -sin) */
        dBodySetLinearVel(s->body[i], vb[0] + phid[i] * c * cs, vb[1] - phid[i] * c * sn, 0.0);
        dBodySetAngularVel(s->body[i], 0.0, 0.0, -phid[i]);
        base[0] += L * sn, base[1] += L * cs;
        vb[0] += phid[i] * L * cs, vb[1] -= phid[i] * L * sn;
    }
    pose(s);
}

/* A point of link i at distance d from its lower joint, world (x, z). */
static void link_point(const hrl_sim_t *s, int i, double d, double out[2])
{
    const dReal *P = dBodyGetPosition(s->body[i]);
    double e = d - s->com_local[i];
    out[0] = P[0] + e * s->sphi[i];
    out[1] = P[1] + e * s->cphi[i];
}

static void destroy_world(hrl_sim_t *s)
{
    for (int i = 0; i < 3; i++)
        if (s->geom[i]) dGeomDestroy(s->geom[i]), s->geom[i] = NULL;
    if (s->foot) dGeomDestroy(s->foot), s->foot = NULL;
    if (s->plane) dGeomDestroy(s->plane), s->plane = NULL;
    if (s->cgroup) dJointGroupDestroy(s->cgroup), s->cgroup = NULL;
    if (s->world) dWorldDestroy(s->world), s->world = NULL; /* its bodies and joints with it */
}

/* ---- contacts ------------------------------------------------------------------------------ */

/* Lowest z of the half of capsule i nearer its lower joint (half 0) or its upper end (half 1). */
static double half_low(const hrl_sim_t *s, int i, int half)
{
    double a[2], b[2], L = s->p.robot.link[i].length;
    link_point(s, i, half ? 0.5 * L : 0.0, a);
    link_point(s, i, half ? L : 0.5 * L, b);
    return fmin(a[1], b[1]) - s->p.robot.link[i].radius;
}

/* The contact bits come from the geometry, not from ODE's contact list: a shape resting exactly on
 * the ground has zero depth, which ODE may or may not report. A half link within contact_margin of
 * the ground touches it, and is named after the nearer joint (or the foot, or the head). */
static int32_t contact_bits(const hrl_sim_t *s)
{
    if (!s->p.ground) return 0;
    const double m = s->p.contact_margin;
    double foot = half_low(s, HRL_SHANK, 0);
    if (s->foot) {
        const dReal *P = dBodyGetPosition(s->body[HRL_SHANK]);
        double c[4][2], phi = s->phi[HRL_SHANK], az = P[1] - s->com_local[HRL_SHANK] * s->cphi[HRL_SHANK];
        hrl_kin_foot_corners(&s->p.robot, phi, c);
        for (int k = 0; k < 4; k++) foot = fmin(foot, az + c[k][1]);
    }
    int32_t bits = 0;
    if (foot <= m) bits |= HRL_ROBOT_STATE_T_CONTACT_FOOT;
    if (fmin(half_low(s, HRL_SHANK, 1), half_low(s, HRL_THIGH, 0)) <= m) bits |= HRL_ROBOT_STATE_T_CONTACT_KNEE;
    if (fmin(half_low(s, HRL_THIGH, 1), half_low(s, HRL_TRUNK, 0)) <= m) bits |= HRL_ROBOT_STATE_T_CONTACT_HIP;
    if (half_low(s, HRL_TRUNK, 1) <= m) bits |= HRL_ROBOT_STATE_T_CONTACT_HEAD;
    return bits;
}

static void collide(hrl_sim_t *s)
{
    s->ncontact = 0;
    s->contact_bits = contact_bits(s);
    if (!s->p.ground) return;
    const dGeomID g[4] = {s->foot, s->geom[HRL_SHANK], s->geom[HRL_THIGH], s->geom[HRL_TRUNK]};
    for (int k = 0; k < 4; k++) {
        if (!g[k]) continue;
        s->ncontact += dCollide(g[k], s->plane, MAXC_GEOM, &s->contact[s->ncontact], sizeof(dContactGeom));
    }
}

/* ---- sensors ------------------------------------------------------------------------------- */

static void truth_joints(const hrl_sim_t *s, double th[3], double thd[3])
{
    double phi[3], phid[3];
    for (int i = 0; i < 3; i++) phi[i] = s->phi[i], phid[i] = body_phidot(s->body[i]);
    const double *sg = s->p.robot.joint_sign;
    th[0] = phi[HRL_SHANK];
    th[2] = sg[1] * wrap(phi[HRL_THIGH] - phi[HRL_SHANK]);
    th[1] = sg[0] * wrap(phi[HRL_TRUNK] - phi[HRL_THIGH]);
    thd[0] = phid[HRL_SHANK];
    thd[2] = sg[1] * (phid[HRL_THIGH] - phid[HRL_SHANK]);
    thd[1] = sg[0] * (phid[HRL_TRUNK] - phid[HRL_THIGH]);
}

/* Takes one sample of every sensor (noise, quantum), stores it, and forms the delayed outputs.
 * `first`: after a reset, fill the history and start the rate filter at the true rates. */
static void sense(hrl_sim_t *s, bool first)
{
    double th[3], thd[3];
    truth_joints(s, th, thd);
    double v[4] = {th[0], thd[0], th[1], th[2]};
    for (int i = 0; i < 4; i++) {
        if (s->p.noise[i] > 0) v[i] += s->p.noise[i] * hrl_rng_gauss(&s->rng);
        if (i >= HRL_SENSOR_HIP && s->p.enc_resolution > 0)
            v[i] = s->p.enc_resolution * floor(v[i] / s->p.enc_resolution + 0.5);
    }
    if (first) {
        for (int i = 0; i < 4; i++)
            for (int k = 0; k <= HRL_SIM_MAX_DELAY; k++) s->hist[i][k] = v[i];
        s->head = 0;
    } else {
        s->head = (s->head + 1) % (HRL_SIM_MAX_DELAY + 1);
        for (int i = 0; i < 4; i++) s->hist[i][s->head] = v[i];
    }
    double out[4];
    for (int i = 0; i < 4; i++) {
        int k = (s->head - s->p.delay[i] + HRL_SIM_MAX_DELAY + 1) % (HRL_SIM_MAX_DELAY + 1);
        out[i] = s->hist[i][k];
    }
    s->out_theta[0] = wrap(out[HRL_SENSOR_PITCH]);
    s->out_theta_dot[0] = out[HRL_SENSOR_GYRO];
    for (int j = 0; j < 2; j++) {
        double enc = out[HRL_SENSOR_HIP + j];
        /* the paper differentiates the encoders; a reset has no previous sample, so the filter
         * starts from the true rate */
        double raw = first ? thd[1 + j] : (enc - s->enc_prev[j]) / s->p.dt;
        if (first || s->p.rate_tau <= 0)
            s->rate[j] = raw;
        else
            s->rate[j] += s->p.dt / (s->p.rate_tau + s->p.dt) * (raw - s->rate[j]);
        s->enc_prev[j] = enc;
        s->out_theta[1 + j] = enc;
        s->out_theta_dot[1 + j] = s->rate[j];
    }
}

/* ---- life cycle ---------------------------------------------------------------------------- */

static void make_world(hrl_sim_t *s, const double theta[3], const double theta_dot[3],
                       double height, const double v[2])
{
    const hrl_sim_params_t *p = &s->p;
    const hrl_robot_t *r = &p->robot;
    destroy_world(s);
    s->world = dWorldCreate();
    dWorldSetGravity(s->world, 0, -r->gravity, 0);
    dWorldSetERP(s->world, p->erp);
    dWorldSetCFM(s->world, p->cfm);
    dWorldSetAutoDisableFlag(s->world, 0);
    dWorldSetQuickStepNumIterations(s->world, p->quick_iters);
    s->cgroup = dJointGroupCreate(0);
    s->plane = dCreatePlane(NULL, 0, 1, 0, 0);

    for (int i = 0; i < 3; i++) {
        s->body[i] = dBodyCreate(s->world);
        dMass m;
        dMassSetZero(&m);
        /* planar motion only uses I about z; the other two axes get the same so the matrix is
         * positive definite and no out-of-plane mode is stiffer than the in-plane one */
        dMassSetParameters(&m, s->mass[i], 0, 0, 0, s->inertia[i], s->inertia[i], s->inertia[i], 0,
                           0, 0);
        dBodySetMass(s->body[i], &m);
        const hrl_link_t *l = &r->link[i];
        s->geom[i] = dCreateCapsule(NULL, l->radius, l->length);
        dGeomSetBody(s->geom[i], s->body[i]);
        dGeomSetOffsetPosition(s->geom[i], 0, 0.5 * l->length - s->com_local[i], 0);
        dMatrix3 R;
        dRFromAxisAndAngle(R, 1, 0, 0, -M_PI / 2); /* capsule axis (local z) onto the link's +y */
        dGeomSetOffsetRotation(s->geom[i], R);
    }
    /* Foot plate: toward the toes is the body's -x; the sole is below the ankle along -y. */
    double flen = r->foot_toe + r->foot_heel;
    if (flen > 0) {
        s->foot = dCreateBox(NULL, flen, r->foot_thick, 0.1);
        dGeomSetBody(s->foot, s->body[HRL_SHANK]);
        dGeomSetOffsetPosition(s->foot, -0.5 * (r->foot_toe - r->foot_heel),
                               -s->com_local[HRL_SHANK] - 0.5 * r->foot_thick, 0);
    }

    /* without a ground there is nothing to rest on: the ankle itself goes to `height` */
    double lowest = p->ground ? hrl_kin_ankle_height(r, theta) : 0.0;
    const double ankle[2] = {0.0, lowest + height}, zero3[3] = {0, 0, 0};
    /* Hinges measure their angle from the relative pose at creation: build them with the links
     * aligned (joint angles 0), then move the bodies to the requested pose. */
    const double straight[3] = {theta[0], 0, 0};
    place(s, straight, zero3, ankle, v);
    const int distal[2] = {HRL_TRUNK, HRL_THIGH}, proximal[2] = {HRL_THIGH, HRL_SHANK};
    const bool lock[2] = {p->lock_hip, p->lock_knee};
    for (int j = 0; j < 2; j++) {
        if (lock[j]) continue;
        s->joint[j] = dJointCreateHinge(s->world, 0);
        dJointAttach(s->joint[j], s->body[distal[j]], s->body[proximal[j]]);
        double a[2];
        link_point(s, distal[j], 0.0, a);
        dJointSetHingeAnchor(s->joint[j], a[0], a[1], 0);
        /* axis -z: positive torque turns the distal link toward +phi; a flipped joint sign flips
         * the axis, so the hinge angle, its stops and a positive torque all follow theta_j */
        dJointSetHingeAxis(s->joint[j], 0, 0, -r->joint_sign[j]);
        /* soft stops: ERP and CFM of a spring-damper (kp, kd) integrated with step dt */
        double hk = p->dt * p->stop_kp + p->stop_kd;
        dJointSetHingeParam(s->joint[j], dParamLoStop, r->joint_min[j]);
        dJointSetHingeParam(s->joint[j], dParamHiStop, r->joint_max[j]);
        dJointSetHingeParam(s->joint[j], dParamStopERP, p->dt * p->stop_kp / hk);
        dJointSetHingeParam(s->joint[j], dParamStopCFM, 1.0 / hk);
        dJointSetHingeParam(s->joint[j], dParamBounce, 0.0);
    }
    place(s, theta, theta_dot, ankle, v);
    for (int j = 0; j < 2; j++) {
        if (!lock[j]) continue;
        s->joint[j] = dJointCreateFixed(s->world, 0);
        dJointAttach(s->joint[j], s->body[distal[j]], s->body[proximal[j]]);
        dJointSetFixed(s->joint[j]);
    }
    s->fixture = s->plane2d = NULL;
    if (p->fixture == HRL_FIX_PIN_ANKLE) {
        s->fixture = dJointCreateHinge(s->world, 0);
        dJointAttach(s->fixture, s->body[HRL_SHANK], 0);
        dJointSetHingeAnchor(s->fixture, ankle[0], ankle[1], 0);
        dJointSetHingeAxis(s->fixture, 0, 0, -1);
    } else if (p->fixture == HRL_FIX_WELD_SHANK) {
        s->fixture = dJointCreateFixed(s->world, 0);
        dJointAttach(s->fixture, s->body[HRL_SHANK], 0);
        dJointSetFixed(s->fixture);
    } else {
        /* the hinges keep the other links in the shank's plane */
        s->plane2d = dJointCreatePlane2D(s->world, 0);
        dJointAttach(s->plane2d, s->body[HRL_SHANK], 0);
    }
}

/* ODE's message handler is process-wide; its messages (the Dantzig solver's rare "LCP internal
 * error" on a degenerate pivot, after which it carries on) are counted instead of printed. */
static atomic_long ode_messages;
static void on_ode_message(int num, const char *msg, va_list ap)
{
    (void)num, (void)msg, (void)ap;
    atomic_fetch_add(&ode_messages, 1);
}
long hrl_sim_ode_messages(void) { return atomic_load(&ode_messages); }

hrl_sim_t *hrl_sim_new(const hrl_sim_params_t *p)
{
    if (!dInitODE2(0)) return NULL;
    dSetMessageHandler(on_ode_message);
    dAllocateODEDataForThread(dAllocateMaskAll);
    hrl_sim_t *s = calloc(1, sizeof *s);
    if (!s) {
        dCloseODE();
        return NULL;
    }
    s->p = *p;
    const hrl_robot_t *r = &p->robot;
    for (int i = 0; i < 3; i++) {
        s->mass[i] = r->link[i].mass;
        s->inertia[i] = r->link[i].inertia;
        s->com_local[i] = r->link[i].com;
    }
    /* a foot mass sits at the ankle: it moves the shank body's centre of mass down and adds to its
     * inertia about the new centre (parallel axes), as the kinematics assume */
    double ms = r->link[HRL_SHANK].mass, mf = r->foot_mass, cs = r->link[HRL_SHANK].com;
    if (mf > 0) {
        double c = ms * cs / (ms + mf);
        s->com_local[HRL_SHANK] = c;
        s->mass[HRL_SHANK] = ms + mf;
        s->inertia[HRL_SHANK] = r->link[HRL_SHANK].inertia + ms * (cs - c) * (cs - c) + mf * c * c;
    }
    const double lying[3] = {M_PI / 2, 0, 0}, zero[3] = {0, 0, 0};
    hrl_sim_reset(s, lying, zero);
    return s;
}

void hrl_sim_free(hrl_sim_t *s)
{
    if (!s) return;
    destroy_world(s);
    free(s);
    dCloseODE();
}

void hrl_sim_set_noise_stream(hrl_sim_t *s, uint64_t stream) { s->stream = stream; }

void hrl_sim_reset_at(hrl_sim_t *s, const double theta[3], const double theta_dot[3], double height,
                      const double v[2])
{
    make_world(s, theta, theta_dot, height, v);
    hrl_rng_seed(&s->rng, s->p.seed);
    if (s->stream) {
        hrl_rng_t parent = s->rng;
        hrl_rng_split(&parent, s->stream, &s->rng);
    }
    s->tau[0] = s->tau[1] = 0.0;
    s->steps = 0;
    s->faulted = false;
    collide(s);
    sense(s, true);
}

void hrl_sim_reset(hrl_sim_t *s, const double theta[3], const double theta_dot[3])
{
    const double v[2] = {0, 0};
    hrl_sim_reset_at(s, theta, theta_dot, 0.0, v);
}

/* Removes what numerical error leaves out of the plane (there is no force out of it). */
static void project_planar(hrl_sim_t *s)
{
    for (int i = 0; i < 3; i++) {
        dBodyID b = s->body[i];
        const dReal *P = dBodyGetPosition(b), *Q = dBodyGetQuaternion(b);
        const dReal *V = dBodyGetLinearVel(b), *W = dBodyGetAngularVel(b);
        double n = hypot(Q[0], Q[3]);
        dQuaternion q = {Q[0] / n, 0, 0, Q[3] / n};
        dBodySetPosition(b, P[0], P[1], 0.0);
        dBodySetQuaternion(b, q);
        dBodySetLinearVel(b, V[0], V[1], 0.0);
        dBodySetAngularVel(b, 0.0, 0.0, W[2]);
    }
    pose(s);
}

int hrl_sim_step(hrl_sim_t *s, const double tau_in[2])
{
    if (s->faulted) return -2;
    int rc = 0;
    double tau[2] = {tau_in[0], tau_in[1]};
    if (!isfinite(tau[0]) || !isfinite(tau[1])) tau[0] = tau[1] = 0.0, rc = -1;
    const hrl_sim_params_t *p = &s->p;

    /* contacts found at the end of the last step (the state the step starts from) */
    dSurfaceParameters surf;
    memset(&surf, 0, sizeof surf);
    /* Friction only along x: a second friction row along ODE's z (lateral) would duplicate the
     * planar constraint, which leaves the LCP singular. */
    surf.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM | dContactMu2 | dContactFDir1;
    surf.mu2 = 0.0;
    if (p->robot.restitution > 0) {
        surf.mode |= dContactBounce;
        surf.bounce = p->robot.restitution;
        surf.bounce_vel = 0.01;
    }
    surf.mu = p->robot.friction;
    double hk = p->dt * p->contact_kp + p->contact_kd;
    surf.soft_erp = p->dt * p->contact_kp / hk;
    surf.soft_cfm = 1.0 / hk;
    for (int k = 0; k < s->ncontact; k++) {
        dContact c;
        memset(&c, 0, sizeof c);
        c.surface = surf;
        c.geom = s->contact[k];
        c.fdir1[0] = 1.0;
        dJointID j = dJointCreateContact(s->world, s->cgroup, &c);
        dJointAttach(j, dGeomGetBody(c.geom.g1), dGeomGetBody(c.geom.g2));
    }

    double th[3], thd[3];
    truth_joints(s, th, thd);
    for (int j = 0; j < 2; j++) {
        s->tau[j] = tau[j];
        double t = tau[j] - p->robot.joint_damping * thd[1 + j];
        if (s->joint[j] && !(j == 0 ? p->lock_hip : p->lock_knee)) dJointAddHingeTorque(s->joint[j], t);
    }
    if (p->stepper == HRL_SIM_STEP_QUICK)
        dWorldQuickStep(s->world, p->dt);
    else
        dWorldStep(s->world, p->dt);
    dJointGroupEmpty(s->cgroup);
    project_planar(s);
    s->steps++;

    for (int i = 0; i < 3; i++) {
        const dReal *P = dBodyGetPosition(s->body[i]), *V = dBodyGetLinearVel(s->body[i]);
        if (!isfinite(P[0]) || !isfinite(P[1]) || !isfinite(V[0]) || !isfinite(V[1]) ||
            !isfinite(dBodyGetAngularVel(s->body[i])[2])) {
            s->faulted = true;
            return -2;
        }
    }
    collide(s);
    sense(s, false);
    return rc;
}

void hrl_sim_read(hrl_sim_t *s, hrl_robot_state_t *out)
{
    for (int i = 0; i < 3; i++) out->theta[i] = s->out_theta[i], out->theta_dot[i] = s->out_theta_dot[i];
    out->tau[0] = s->tau[0];
    out->tau[1] = s->tau[1];
    out->contacts = s->contact_bits;
    out->source = HRL_ROBOT_STATE_T_SOURCE_SIM;
}

void hrl_sim_truth(const hrl_sim_t *s, hrl_sim_truth_t *t)
{
    memset(t, 0, sizeof *t);
    truth_joints(s, t->theta, t->theta_dot);
    link_point(s, HRL_SHANK, 0.0, t->ankle);
    double M = 0, head[2], hip[2];
    for (int i = 0; i < 3; i++) {
        const dReal *P = dBodyGetPosition(s->body[i]), *V = dBodyGetLinearVel(s->body[i]);
        double w = dBodyGetAngularVel(s->body[i])[2], m = s->mass[i];
        M += m;
        t->com[0] += m * P[0], t->com[1] += m * P[1];
        t->com_vel[0] += m * V[0], t->com_vel[1] += m * V[1];
        t->kinetic += 0.5 * m * (V[0] * V[0] + V[1] * V[1]) + 0.5 * s->inertia[i] * w * w;
        t->potential += m * s->p.robot.gravity * P[1];
    }
    for (int k = 0; k < 2; k++) t->com[k] /= M, t->com_vel[k] /= M;
    link_point(s, HRL_TRUNK, s->p.robot.link[HRL_TRUNK].length, head);
    link_point(s, HRL_TRUNK, 0.0, hip);
    t->head_z = head[1];
    t->hip_z = hip[1];
    t->contacts = s->contact_bits;
    t->n_contacts = s->ncontact;
    for (int j = 0; j < 2; j++)
        if (s->joint[j] && dJointGetType(s->joint[j]) == dJointTypeHinge)
            t->hinge_angle[j] = dJointGetHingeAngle(s->joint[j]);
    t->faulted = s->faulted;
}

double hrl_sim_energy(const hrl_sim_t *s)
{
    hrl_sim_truth_t t;
    hrl_sim_truth(s, &t);
    return t.kinetic + t.potential;
}

int64_t hrl_sim_steps(const hrl_sim_t *s) { return s->steps; }
bool hrl_sim_faulted(const hrl_sim_t *s) { return s->faulted; }
const hrl_sim_params_t *hrl_sim_params(const hrl_sim_t *s) { return &s->p; }
