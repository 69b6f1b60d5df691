/* One continuous TD actor-critic (Section 2.3, eqs. 11-17): a critic INGnet with one output and an
 * actor INGnet with nu outputs, sharing their units (allocated together, at the same centres), with
 * eligibility traces and low-pass filtered exploration noise, discretised at dt (docs/learning.md).
 *
 * Time semantics. The caller steps at t_k = k dt with the state x_k and the reward r_k of the
 * interval [t_{k-1}, t_k) that just ended. With gamma = 1 - dt/tau and weights as they are now,
 *   delta_k = r_k + (gamma V(x_k) - V(x_{k-1})) / dt        (backward Euler of eq. 12)
 *   e      <- rho e + kappa (1 - rho) b(x_{k-1}),  rho = exp(-dt/kappa)   (eq. 14, exact for b held)
 *   v      += alpha_c delta_k e                 [* dt when rate_per_second]         (eq. 13)
 *   w_j    += alpha_a delta_k sigma_{k-1} n_{j,k-1} b(x_{k-1})   [* dt likewise]    (eq. 17)
 *   (with actor_kappa > 0: z_j <- rho_a z_j + (1 - rho_a) sigma_{k-1} n_{j,k-1} b(x_{k-1}),
 *    w_j += alpha_a delta_k z_j, z cleared by hrl_ac_begin)
 * then the allocation rule is tried at x_{k-1} (the state delta_k is about) with error |delta_k| dt,
 * and the outputs for the coming interval are formed at x_k with the updated weights:
 *   V_k = V(x_k), f_k = f(x_k), n_k = rho_n n_{k-1} + sqrt(1 - rho_n^2) N(0,1) (unit variance),
 *   sigma_k = sigma_s min(1, max(0, V1 - V_k))   (or sigma_s when modulation is off; with
 *   sigma_normalised, sigma_s min(1, max(0, (V1 - V_k) / (V1 - V0)))).
 * The command applied over [t_k, t_{k+1}) is f_k + sigma_k n_k (eq. 16). A module's first step after
 * hrl_ac_begin only forms outputs (its noise n_0 is the one hrl_ac_begin drew). hrl_ac_end closes the last interval instead of a step:
 *   delta = r + (r_final - V(x_{k-1})) / dt   (r_final a lump reward; the value after the end is 0)
 * or makes no update at all (time-out). Nothing here allocates or prints after hrl_ac_new. */
#ifndef HRL_LEARN_ACTOR_CRITIC_H
#define HRL_LEARN_ACTOR_CRITIC_H

#include <stdio.h>

#include "common/config.h"
#include "common/rng.h"
#include "learn/ingnet.h"
#include "learn/serial.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HRL_AC_MAX_NU 4

enum { HRL_AC_INIT_TARGET = 0, HRL_AC_INIT_VALUE = 1 }; /* a new critic unit's weight */

typedef struct {
    double alpha_c, alpha_a; /* learning rates (13), (17) */
    double tau;              /* s, value time constant (12) */
    double kappa;            /* s, trace time constant (14) */
    double tau_n;            /* s, noise low-pass time constant */
    double V1;               /* sigma = sigma_s min(1, max(0, V1 - V)) */
    int sigma_modulate;      /* 0: sigma = sigma_s (Section 3.4's fixed noise) */
    int sigma_normalised;    /* 1 (ours, sigma_modulation = normalised): Doya (2000)'s
                                sigma = sigma_s min(1, max(0, (V1 - V) / (V1 - V0))); 0: the paper's */
    double V0;               /* the value at which the normalised modulation reaches 1; < V1 */
    double actor_kappa;      /* s; > 0 (ours): the actor learns through an eligibility trace
                                z <- rho_a z + (1 - rho_a) sigma n b, rho_a = exp(-dt/actor_kappa),
                                w += alpha_a delta z; 0: the paper's w += alpha_a delta sigma n b */
    double dt;               /* s, learner step */
    int rate_per_second;     /* 0 (default): rates per step, the paper's reading; 1: times dt */
    int critic_init;         /* HRL_AC_INIT_TARGET: the TD target (A.3's desired output); VALUE */
    int capacity;            /* units per network */
    double mu_angle, mu_rate; /* 1/deg and s/deg, as the paper gives them: inverse widths for the
                                 angle and rate inputs (converted to 1/rad, s/rad inside) */
    double e_max, a_min;     /* allocation thresholds (A.3); e_max in value units */
    int noise_scale;         /* HRL_AC_NOISE_*: the stationary size of n (docs/learning.md) */
} hrl_ac_params_t;

/* n's stationary standard deviation: 1 (UNIT), or that of the continuous-time filter
 * tau_n dn/dt = -n + N driven by unit white noise, sqrt(1 / (2 tau_n)) = 2.24 at tau_n = 0.1 s
 * (WHITE). */
enum { HRL_AC_NOISE_UNIT = 0, HRL_AC_NOISE_WHITE = 1 };

/* The paper's values (Section 2.3, Appendix A, Section 3.1). */
void hrl_ac_params_default(hrl_ac_params_t *p);
/* Reads the actor-critic keys of section `sec` over the values already in *p (so the caller's
 * defaults stand when a key is absent). 0, or -1 with the error in cfg. Keys: alpha_c alpha_a tau
 * kappa tau_n V1 sigma_modulate sigma_modulation (paper|normalised) V0 actor_kappa dt rate_per (step|second)
 * critic_init (target|value) capacity mu_angle (1/deg) mu_rate (s/deg) e_max a_min noise_scale. */
int hrl_ac_params_read(hrl_ac_params_t *p, hrl_cfg_t *cfg, const char *sec);

typedef struct {
    double f[HRL_AC_MAX_NU];     /* actor output f_j(x_k), before the servo's sigmoid */
    double n[HRL_AC_MAX_NU];     /* low-pass noise n_j(t_k), unit stationary variance */
    double sigma;                /* noise size for the coming interval */
    double V;                    /* critic V(x_k) */
    double delta;                /* TD error of the interval just ended (0 when not updated) */
    int updated;                 /* 1 when this call made a TD update */
    int allocated;               /* 1 when a unit was added (at x_{k-1}) */
} hrl_ac_out_t;

typedef struct hrl_ac hrl_ac_t;

/* nx inputs: the first nx/2 are angles (rad), the rest rates (rad/s). NULL on bad params. */
hrl_ac_t *hrl_ac_new(const hrl_ac_params_t *p, int nx, int nu);
void hrl_ac_free(hrl_ac_t *ac);
/* Start of control by this module: traces to zero, no previous state, and the noise drawn from its
 * stationary law N(0, 1), so exploration has the same size from the first interval on. */
void hrl_ac_begin(hrl_ac_t *ac, hrl_rng_t *rng);
void hrl_ac_step(hrl_ac_t *ac, const double *x, double r, double sigma_s, hrl_rng_t *rng,
                 hrl_ac_out_t *out);
/* End of control: r the running reward of the last interval, r_final the terminal reward;
 * update = 0 for a time-out (no update). Does nothing when no step was taken since begin. */
void hrl_ac_end(hrl_ac_t *ac, double r, double r_final, int update);

/* Learning parameters of a loaded module replaced (a transfer: the learned nets stay). The sizes
 * (capacity, the input widths mu) are kept from the module: they shape what was learned. */
void hrl_ac_set_params(hrl_ac_t *ac, const hrl_ac_params_t *p);

int hrl_ac_nx(const hrl_ac_t *ac);
int hrl_ac_nu(const hrl_ac_t *ac);
int hrl_ac_units(const hrl_ac_t *ac);
long hrl_ac_refused(const hrl_ac_t *ac); /* allocations refused at capacity */
long hrl_ac_updates(const hrl_ac_t *ac); /* TD updates made so far */
const hrl_ac_params_t *hrl_ac_params(const hrl_ac_t *ac);
hrl_ingnet_t *hrl_ac_critic(hrl_ac_t *ac);
hrl_ingnet_t *hrl_ac_actor(hrl_ac_t *ac);
/* Pure evaluation without touching the learning state: V(x) and f(x) (f may be NULL). */
double hrl_ac_value(hrl_ac_t *ac, const double *x, double *f);

/* The whole state (params, both nets, traces, noise, previous-step memory): a resumed module
 * continues exactly where it was saved, mid-episode included. */
void hrl_ac_write(const hrl_ac_t *ac, hrl_wbuf_t *w);
/* Every field of the params, for the containers' own records. */
void hrl_ac_params_write(const hrl_ac_params_t *p, hrl_wbuf_t *w);
void hrl_ac_params_readbuf(hrl_ac_params_t *p, hrl_rbuf_t *r);
/* Refuses (NULL, err) a record with a non-finite value, a flag not 0/1, or a capacity whose
 * preallocation would exceed HRL_SER_MAX_STATE. */
hrl_ac_t *hrl_ac_read(hrl_rbuf_t *r, char *err, size_t errlen);
/* What a module with these parameters preallocates, in bytes (for the loaders' HRL_SER_MAX_STATE). */
uint64_t hrl_ac_state_bytes(const hrl_ac_params_t *p, int nx, int nu);

#ifdef __cplusplus
}
#endif
#endif
