/* Rewards (8)-(10), (19), (20), (22) of the paper. */
#include "learn/rewards.h"

#include <math.h>

static double sqdist(const double *a, const double *b, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++) s += (a[i] - b[i]) * (a[i] - b[i]);
    return s;
}

double hrl_reward_track(const double *X, const double *Xhat, int n, double s_theta)
{
    return exp(-sqdist(X, Xhat, n) / (s_theta * s_theta)) - 1.0;
}

double hrl_reward_reached(const double *v, const double *vhat, int n, double s_thetadot)
{
    return exp(-sqdist(v, vhat, n) / (s_thetadot * s_thetadot));
}

double hrl_reward_upper(int events, double Y, double L, int use_rsub)
{
    double rmain = (events & HRL_EV_STOOD_UP) ? 1.0 : 0.0;
    double rsub = 0.0;
    if (events & HRL_EV_GOAL)
        rsub = 1.0;
    else if (events & HRL_EV_SUBGOAL)
        rsub = 0.25 * (Y / L + 1.0);
    return rmain + (use_rsub ? rsub : 0.0);
}

double hrl_reward_plain(double y, double L, double theta_m, const double theta01[2],
                        const double thetadot01[2], double s_theta, double s_thetadot, int use_sin)
{
    double g = use_sin ? sin(theta_m) : cos(theta_m);
    double q = (theta01[0] * theta01[0] + theta01[1] * theta01[1]) / (s_theta * s_theta) +
               (thetadot01[0] * thetadot01[0] + thetadot01[1] * thetadot01[1]) /
                   (s_thetadot * s_thetadot);
    return 0.3 * (y / L) + 0.3 * g + 0.4 * exp(-q) - 1.0;
}
