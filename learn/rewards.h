/* The paper's reward functions as pure functions of their arguments: the lower level's (19) and
 * (20), the upper level's (8)-(10), the plain baseline's (22). Angles in rad, rates in rad/s. */
#ifndef HRL_LEARN_REWARDS_H
#define HRL_LEARN_REWARDS_H

#ifdef __cplusplus
extern "C" {
#endif

/* (19): exp(-||X - Xhat||^2 / s^2) - 1 over n coordinates; 0 at the sub-goal, -> -1 far away. */
double hrl_reward_track(const double *X, const double *Xhat, int n, double s_theta);
/* (20), sub-goal reached: exp(-||v - vhat||^2 / s^2) over n rates. */
double hrl_reward_reached(const double *v, const double *vhat, int n, double s_thetadot);

/* Upper-level events, combined as bits: what the interval ending this update achieved. */
enum {
    HRL_EV_FAIL = 0,        /* the lower level fell or timed out: Rmain = Rsub = 0 */
    HRL_EV_SUBGOAL = 1,     /* an intermediate sub-goal reached: Rsub = 0.25 (Y/L + 1) */
    HRL_EV_GOAL = 2,        /* the final (upright) sub-goal reached: Rsub = 1 */
    HRL_EV_STOOD_UP = 4,    /* the stand-up succeeded: Rmain = 1 */
};
/* (8)-(10): Rmain + (use_rsub ? Rsub : 0); Y the head height (m) at the sub-goal posture, L the
 * robot's length (m). GOAL takes precedence over SUBGOAL when both bits are set. */
double hrl_reward_upper(int events, double Y, double L, int use_rsub);

/* (22) during a trial: 0.3 y/L + 0.3 g(theta_m) + 0.4 exp(-((th0^2 + th1^2)/s_th^2
 * + (thd0^2 + thd1^2)/s_thd^2)) - 1, with g = cos (use_sin = 0; upright scores) or sin as printed. */
double hrl_reward_plain(double y, double L, double theta_m, const double theta01[2],
                        const double thetadot01[2], double s_theta, double s_thetadot, int use_sin);

#ifdef __cplusplus
}
#endif
#endif
