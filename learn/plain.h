/* The plain baseline (Section 3.3): one actor-critic on the full state, reward (22), no sub-goals.
 * Own section [plain]: the actor-critic keys, m1 1000, m2 1500, V1 0, the theta1 range, the reward's
 * widths and whether (22) uses cos(theta_m) (default: upright scores) or sin as printed. */
#ifndef HRL_LEARN_PLAIN_H
#define HRL_LEARN_PLAIN_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "common/config.h"
#include "common/rng.h"
#include "learn/actor_critic.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    hrl_ac_params_t ac;
    double sigma1, sigma2;  /* (21) without a final sub-goal */
    long m1, m2;
    double s_theta;         /* rad, 60 deg */
    double s_thetadot;      /* rad/s, 240 deg/s */
    double fall_reward;     /* -1 */
    int reward_sin;         /* 0: cos(theta_m) (default), 1: sin(theta_m) as printed */
    double theta1_min, theta1_max; /* rad: the joint range the baseline is limited to (servo/sim) */
} hrl_plain_params_t;

void hrl_plain_params_default(hrl_plain_params_t *p);
int hrl_plain_params_from_config(hrl_plain_params_t *p, hrl_cfg_t *cfg);

typedef struct hrl_plain hrl_plain_t;

hrl_plain_t *hrl_plain_new(const hrl_plain_params_t *p, int nx, int nu, uint64_t seed);
void hrl_plain_free(hrl_plain_t *pl);
const hrl_plain_params_t *hrl_plain_params(const hrl_plain_t *pl);
hrl_ac_t *hrl_plain_ac(hrl_plain_t *pl);
hrl_rng_t *hrl_plain_rng(hrl_plain_t *pl);

double hrl_plain_sigma_s(const hrl_plain_t *pl, long trial);
/* (22): y head height (m), L length (m), theta_m, theta01 = (theta0, theta1), rates (rad, rad/s). */
double hrl_plain_reward(const hrl_plain_t *pl, double y, double L, double theta_m,
                        const double theta01[2], const double thetadot01[2]);
double hrl_plain_reward_fall(const hrl_plain_t *pl);

/* A transfer: learning parameters from p, the learned nets and the RNG stay. */
void hrl_plain_set_params(hrl_plain_t *pl, const hrl_plain_params_t *p);

int hrl_plain_save(const hrl_plain_t *pl, FILE *f);
hrl_plain_t *hrl_plain_load(FILE *f, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
