/* libFuzzer target: the config loader (common/config.c). The input up to its first NUL is INI text,
 * loaded through a temporary file; each further NUL-separated piece is a --set assignment. Then the
 * sections every process reads are parsed from it, and the result is dumped.
 * Oracle: every value a typed getter returns is finite and within the range it was asked for,
 * whatever the text (an error returns the default, which is in range); [fuzz] keys d0-d3, i0-i3, a0,
 * l0 are read with ranges for that (tests/fuzz/corpus/fuzz_config has seeds that set them). */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common/config.h"
#include "control/servo.h"
#include "learn/node/learner_node.h"
#include "sim/sim.h"

/* The reference reading of an integer the getter accepted: decimal without leading zeros, or 0x hex;
 * 1 and the value in *v when the text is one, else 0. */
static int ref_long(const char *s, long *v)
{
    const char *q = s;
    int neg = 0;
    if (*q == '+' || *q == '-') neg = *q++ == '-';
    int base = 10;
    if (q[0] == '0' && (q[1] == 'x' || q[1] == 'X')) base = 16, q += 2;
    else if (q[0] == '0' && q[1] >= '0' && q[1] <= '9') return 0;
    __int128 x = 0;
    int nd = 0;
    for (; *q; q++, nd++) {
        int d = *q >= '0' && *q <= '9' ? *q - '0'
                : base == 16 && *q >= 'a' && *q <= 'f' ? *q - 'a' + 10
                : base == 16 && *q >= 'A' && *q <= 'F' ? *q - 'A' + 10 : -1;
        if (d < 0) break;
        x = x * base + d;
        if (x > ((__int128)1 << 64)) return 0;
    }
    while (*q == ' ' || *q == '\t') q++;
    if (!nd || *q) return 0;
    x = neg ? -x : x;
    if (x > LONG_MAX || x < LONG_MIN) return 0;
    *v = (long)x;
    return 1;
}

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
    static const double dr[4][2] = {{0, 1}, {-1e6, 1e6}, {1e-3, 1e4}, {-100, -1}};
    static const long ir[4][2] = {{1, 100000}, {0, 0x7FF}, {-5, 5}, {1, 1L << 24}};
    for (int k = 0; k < 4; k++) {
        char key[8];
        snprintf(key, sizeof key, "d%d", k);
        double d = hrl_cfg_double(cfg, "fuzz", key, dr[k][0], dr[k][0], dr[k][1]);
        if (!isfinite(d) || d < dr[k][0] || d > dr[k][1]) {
            fprintf(stderr, "fuzz_config: fuzz.%s = %g outside [%g, %g]\n", key, d, dr[k][0], dr[k][1]);
            abort();
        }
        snprintf(key, sizeof key, "i%d", k);
        long i = hrl_cfg_int(cfg, "fuzz", key, ir[k][0], ir[k][0], ir[k][1]);
        if (i < ir[k][0] || i > ir[k][1]) {
            fprintf(stderr, "fuzz_config: fuzz.%s = %ld outside [%ld, %ld]\n", key, i, ir[k][0], ir[k][1]);
            abort();
        }
        /* accepted (not the default): the text must read as that integer, decimal or 0x hex */
        const char *txt = hrl_cfg_string(cfg, "fuzz", key, NULL);
        long want;
        if (txt && i != ir[k][0] && !(ref_long(txt, &want) && want == i)) {
            fprintf(stderr, "fuzz_config: fuzz.%s = '%s' read as %ld\n", key, txt, i);
            abort();
        }
    }
    double a = hrl_cfg_deg(cfg, "fuzz", "a0", 0, -90, 90);
    if (!isfinite(a) || fabs(a) > 90 * HRL_DEG * (1 + 1e-15)) abort();
    double l[4];
    int nl = hrl_cfg_doubles(cfg, "fuzz", "l0", l, 4, NULL, 0);
    for (int k = 0; k < nl; k++)
        if (!isfinite(l[k])) {
            fprintf(stderr, "fuzz_config: fuzz.l0[%d] = %g\n", k, l[k]);
            abort();
        }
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
