/* Lower level (Section 2.3): one actor-critic module per sub-goal (keyed by its grid cell, taken from
 * a preallocated pool on first use), the remembered sub-goal velocities thetadot_hat, the sigma_s
 * schedule (21), the rewards (19)-(20), and the RNG of all its noise. Pure; save/load to a FILE*. */
#ifndef HRL_LEARN_LOWER_H
#define HRL_LEARN_LOWER_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "common/config.h"
#include "common/rng.h"
#include "learn/actor_critic.h"
#include "learn/serial.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    hrl_ac_params_t ac;   /* per-module actor-critic (alpha_c, ..., capacity) */
    double sigma0, sigma1, sigma2; /* (21): final sub-goal; before m1; from m2 on */
    long m1, m2;          /* trials */
    double sigma_fixed;   /* > 0: sigma = sigma_fixed always, no schedule nor V modulation (3.4) */
    int sigma_per_module; /* ours (sigma_schedule = module): m in (21) counts the trials in which
                             that module took control, not the run's trials (paper: trials) */
    int sigma_standups;   /* ours: sigma_schedule = standups (1): sigma_s falls with the successful
                             stand-ups through the module, sigma1 up to standups1 of them, linear to
                             sigma2 at standups2, whatever the trial; trials_standups (2): the
                             smaller of that and (21) on the trial clock; 0: (21) only (paper) */
    long standups1, standups2;
    int chain_values;     /* ours (chain_values = true): a module reaching its sub-goal before any
                             stand-up went through it is paid the next module's value at the arrival
                             state instead of (20)'s 0 (learn/node/learner_node.c) */
    double s_theta;       /* rad, width of (19) */
    double s_thetadot;    /* rad/s, width of (20) */
    double eta;           /* thetadot_hat <- eta thetadot_hat + (1 - eta) thetadot */
    double fall_reward;   /* (20) on a fall */
    double reach;         /* rad: sub-goal reached when ||X - Xhat|| < reach (upper coordinates) */
    int max_modules;      /* pool size: modules (sub-goals) there can ever be */
} hrl_lower_params_t;

void hrl_lower_params_default(hrl_lower_params_t *p);
/* Section [lower] over the paper's defaults. 0, or -1 with the error in cfg. */
int hrl_lower_params_from_config(hrl_lower_params_t *p, hrl_cfg_t *cfg);

typedef struct hrl_lower hrl_lower_t;

/* nx = 6 (two-joint: theta0..2, rates) or 4 (one-joint); nu = 2 or 1. Allocates the whole pool. */
hrl_lower_t *hrl_lower_new(const hrl_lower_params_t *p, int nx, int nu, uint64_t seed);
void hrl_lower_free(hrl_lower_t *l);
const hrl_lower_params_t *hrl_lower_params(const hrl_lower_t *l);

/* The module for sub-goal `cell` (>= 0), taken from the pool on first use; NULL when the pool is
 * exhausted (counted). No allocation. */
hrl_ac_t *hrl_lower_module(hrl_lower_t *l, int cell);
hrl_ac_t *hrl_lower_find(const hrl_lower_t *l, int cell); /* NULL if not created */
int hrl_lower_modules(const hrl_lower_t *l);               /* modules in use */
int hrl_lower_module_cell(const hrl_lower_t *l, int i);    /* cell of the i-th module in use */
hrl_rng_t *hrl_lower_rng(hrl_lower_t *l);                  /* pass this to hrl_ac_begin/step */

/* (21) at trial m (the caller's count, first trial 1); is_final: the sub-goal is the upright goal.
 * With sigma_fixed > 0 returns sigma_fixed (and modules then do not modulate by V). */
double hrl_lower_sigma_s(const hrl_lower_t *l, long trial, int is_final);
/* A module takes control (once per sub-goal of a trial): counts its uses. */
void hrl_lower_begin(hrl_lower_t *l, int cell);
long hrl_lower_uses(const hrl_lower_t *l, int cell);
/* Successful stand-ups that passed through the module of `cell` (once per stand-up). */
long hrl_lower_standups(const hrl_lower_t *l, int cell);
/* (21) for the module of `cell` at the run's trial `trial`: m is the trial, or the module's uses
 * with sigma_schedule = module; with standups, the ramp over the module's stand-ups (its minimum
 * with (21) for trials_standups). */
double hrl_lower_sigma_at(const hrl_lower_t *l, int cell, long trial, int is_final);
/* (19) in upper-level coordinates X = (theta_m, theta1[, theta2]), ndim 3 or 2. */
double hrl_lower_reward_track(const hrl_lower_t *l, const double *X, const double *Xhat, int ndim);
/* (20) on reaching `cell` with joint-space rates thetadot[nx/2]; 0 before that cell's first
 * remembered velocity (i.e. before the first successful stand-up through it). */
double hrl_lower_reward_reached(const hrl_lower_t *l, int cell, const double *thetadot);
double hrl_lower_reward_fall(const hrl_lower_t *l);
/* ||X - Xhat|| < reach. */
int hrl_lower_reached(const hrl_lower_t *l, const double *X, const double *Xhat, int ndim);

/* A successful stand-up passed the sub-goals cells[0..n-1] with rates thetadot[i] (first nx/2 used)
 * on reaching each: the first success initialises each thetadot_hat, later ones eta-average it. */
void hrl_lower_on_success(hrl_lower_t *l, int n, const int *cells, const double (*thetadot)[3]);
/* 1 and the remembered rates, or 0 when none yet. */
int hrl_lower_thetadot_hat(const hrl_lower_t *l, int cell, double *thetadot);

typedef struct {
    long successes;       /* hrl_lower_on_success calls */
    long pool_refused;    /* hrl_lower_module calls refused: pool exhausted */
    long units;           /* units over all modules */
    long units_refused;   /* allocations refused at capacity, over all modules */
} hrl_lower_counters_t;
void hrl_lower_counters(const hrl_lower_t *l, hrl_lower_counters_t *c);

/* A transfer: the schedule, rewards and every module's learning parameters from p; the modules'
 * nets, the remembered velocities and the RNG stay; the pool size and net sizes are kept. */
void hrl_lower_set_params(hrl_lower_t *l, const hrl_lower_params_t *p);

/* Whole state: params, every module (nets, traces, noise), thetadot_hat, RNG, counters. */
int hrl_lower_save(const hrl_lower_t *l, FILE *f);
hrl_lower_t *hrl_lower_load(FILE *f, char *err, size_t errlen);

/* The same record with each module replaced by what put writes (the stack's checkpoint: a reference
 * to the module's own file, learn/node/ckpt.h); put returns 0 or -1 (then nothing is written).
 * get reads that back and returns the module (NULL with err). Magic "HRLK" instead of "HRLL". */
typedef int (*hrl_lower_put_fn)(void *ctx, int i, int cell, const hrl_ac_t *ac, hrl_wbuf_t *w);
typedef hrl_ac_t *(*hrl_lower_get_fn)(void *ctx, int i, int cell, hrl_rbuf_t *r, char *err,
                                      size_t errlen);
int hrl_lower_save_split(const hrl_lower_t *l, FILE *f, hrl_lower_put_fn put, void *ctx);
hrl_lower_t *hrl_lower_load_split(FILE *f, hrl_lower_get_fn get, void *ctx, char *err,
                                  size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
