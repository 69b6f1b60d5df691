/* Deterministic random numbers: xoshiro256** with a splitmix64 seed, Gaussian by the polar method.
 * The whole state is this plain struct, so it is saved in checkpoints and restored bit for bit. */
#ifndef HRL_COMMON_RNG_H
#define HRL_COMMON_RNG_H

#include <stdint.h>

typedef struct {
    uint64_t s[4];
    double spare;      /* second Gaussian of the last pair */
    int32_t has_spare;
    int32_t pad_;
} hrl_rng_t;

void hrl_rng_seed(hrl_rng_t *r, uint64_t seed);
uint64_t hrl_rng_u64(hrl_rng_t *r);
double hrl_rng_uniform(hrl_rng_t *r);  /* [0, 1) */
double hrl_rng_gauss(hrl_rng_t *r);    /* N(0, 1) */
/* An independent stream for a sub-component: seeded from the parent's next output and a tag. */
void hrl_rng_split(hrl_rng_t *parent, uint64_t tag, hrl_rng_t *child);

#endif
