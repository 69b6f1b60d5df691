/* libFuzzer target: the config loader (common/config.c). The input up to its first NUL is INI text,
 * loaded through a temporary file; each further NUL-separated piece is a --set assignment. Then the
 * sections every process reads are parsed from it, and the result is dumped. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common/config.h"
#include "control/servo.h"
#include "learn/node/learner_node.h"
#include "sim/sim.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char path[64], dump[64];
    if (!path[0]) {
        snprintf(path, sizeof path, "/tmp/fuzz_config.%d.ini", (int)getpid());
        snprintf(dump, sizeof dump, "/tmp/fuzz_config.%d.dump", (int)getpid());
    }
    const uint8_t *nul = memchr(data, 0, size);
    size_t ini_len = nul ? (size_t)(nul - data) : size;
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    fwrite(data, 1, ini_len, f);
    fclose(f);
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) abort();
    hrl_cfg_load_file(cfg, path);
    size_t i = nul ? ini_len + 1 : size;
    char set[512];
    while (i < size) {
        const uint8_t *e = memchr(data + i, 0, size - i);
        size_t n = e ? (size_t)(e - (data + i)) : size - i;
        size_t m = n < sizeof set - 1 ? n : sizeof set - 1;
        memcpy(set, data + i, m);
        set[m] = 0;
        hrl_cfg_set(cfg, set);
        i += n + 1;
    }
    /* what the processes read: every typed getter over the real sections */
    hrl_sim_params_t sp;
    hrl_sim_params_from_config(&sp, cfg);
    hrl_servo_params_t vp;
    hrl_servo_params_from_config(&vp, cfg);
    hrl_trial_params_t tp;
    hrl_trial_params_from_config(&tp, cfg);
    double v[4];
    static const double def3[3] = {90, 0, 0};
    hrl_cfg_doubles(cfg, "planner", "start_deg", v, 3, def3, 3);
    hrl_cfg_deg(cfg, "fuzz", "angle", 10, -180, 180);
    hrl_cfg_bool(cfg, "fuzz", "flag", false);
    hrl_cfg_string(cfg, "lcm", "url", "x");
    static const char *const choices[] = {"a", "b", NULL};
    hrl_cfg_choice(cfg, "fuzz", "choice", choices, 0);
    hrl_cfg_error(cfg);
    hrl_cfg_dump(cfg, dump);
    static const char *const owned[] = {"run", "trial", "robot", "sim", "sensors", "servo", "fuzz", NULL};
    hrl_cfg_finish(cfg, owned);
    hrl_cfg_free(cfg);
    return 0;
}
