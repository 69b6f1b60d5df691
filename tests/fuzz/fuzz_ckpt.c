/* libFuzzer target: the checkpoint loaders. The first byte picks hrl_lower_load, hrl_ql_load,
 * hrl_learner_load or hrl_planner_load; the rest is the file, read through fmemopen. A damaged file
 * must be one clean error: no crash, no leak, no sanitizer report. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "common/config.h"
#include "learn/lower.h"
#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"
#include "learn/qlambda.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    FILE *f = fmemopen((void *)(data + 1), size - 1 ? size - 1 : 1, "rb");
    if (!f) return 0;
    char err[512];
    switch (data[0] % 4) {
    case 0: {
        hrl_lower_t *l = hrl_lower_load(f, err, sizeof err);
        if (l) hrl_lower_free(l);
        break;
    }
    case 1: {
        hrl_ql_t *q = hrl_ql_load(f, err, sizeof err);
        if (q) hrl_ql_free(q);
        break;
    }
    case 2: {
        hrl_cfg_t *cfg = hrl_cfg_new();
        static hrl_learner_t ln;
        if (hrl_learner_init(&ln, cfg, 1) == 0) {
            hrl_learner_load(&ln, f, err, sizeof err);
            hrl_learner_free(&ln);
        }
        hrl_cfg_free(cfg);
        break;
    }
    default: {
        hrl_cfg_t *cfg = hrl_cfg_new();
        static hrl_planner_t pl;
        if (hrl_planner_init(&pl, cfg, 1) == 0) {
            hrl_planner_load(&pl, f, err, sizeof err);
            hrl_planner_free(&pl);
        }
        hrl_cfg_free(cfg);
        break;
    }
    }
    fclose(f);
    return 0;
}
