/* libFuzzer target: the checkpoint loaders. The first byte picks hrl_lower_load, hrl_ql_load,
 * hrl_learner_load or hrl_planner_load (bits 0-1); the rest is the file, read through fmemopen.
 *
 * Mutated blocks are resealed: every whole framed block (magic, version, u64 length, payload, CRC32)
 * gets its CRC recomputed before loading, so mutations reach the parsers instead of all stopping
 * at the checksum (before: 0 of 14,002 inputs got past the framing). Bit 7 of the first byte set
 * keeps the input as it is, so the framing and checksum paths are fuzzed too.
 *
 * The oracle, beyond no crash, no leak, no sanitizer report, no hang (libFuzzer's -timeout):
 *  - a checkpoint either loads exactly, or is refused with a one-line reason: when it loads, saving
 *    what was loaded gives the bytes read, byte for byte (for the whole learner and planner files:
 *    the whole input, as trailing bytes are refused);
 *  - what a load allocates in all stays below 16 x the input plus HRL_SER_MAX_STATE, the documented
 *    bound on the learner state that a checkpoint's parameters may preallocate (the module pool);
 *    before, a 25-byte file made the reader allocate the 2 GiB its length field claimed. */
#include <sanitizer/allocator_interface.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "learn/lower.h"
#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"
#include "learn/qlambda.h"
#include "learn/serial.h"

static volatile int counting;
static volatile uint64_t allocated;

static void on_malloc(const volatile void *p, size_t n)
{
    (void)p;
    if (counting) allocated += n;
}
static void on_free(const volatile void *p) { (void)p; }

static void fail(const char *what, size_t size)
{
    fprintf(stderr, "fuzz_ckpt: %s (input %zu bytes)\n", what, size);
    abort();
}

/* recomputes the CRC of every whole block */
static void reseal(uint8_t *b, size_t n)
{
    size_t o = 0;
    while (n - o >= 16) {
        uint64_t len = 0;
        for (int i = 0; i < 8; i++) len |= (uint64_t)b[o + 8 + i] << (8 * i);
        if (len > n - o - 16 || n - o - 16 - len < 4) return;
        uint32_t c = hrl_crc32(0, b + o, 16 + len);
        for (int i = 0; i < 4; i++) b[o + 16 + len + i] = (uint8_t)(c >> (8 * i));
        o += 16 + len + 4;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int hooked;
    if (!hooked) {
        __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
        hooked = 1;
    }
    if (size < 2) return 0;
    size_t n = size - 1;
    uint8_t *file = malloc(n);
    if (!file) return 0;
    memcpy(file, data + 1, n);
    if (!(data[0] & 0x80)) reseal(file, n);
    int which = data[0] % 4;

    /* the nodes are set up outside the allocation count: that is configuration, not the file */
    hrl_cfg_t *cfg = NULL;
    static hrl_learner_t ln;
    static hrl_planner_t pl;
    if (which >= 2) {
        cfg = hrl_cfg_new();
        if (which == 2 ? hrl_learner_init(&ln, cfg, 1) : hrl_planner_init(&pl, cfg, 1)) abort();
    }
    FILE *f = fmemopen(file, n, "rb");
    if (!f) abort();
    char err[512] = "";
    hrl_lower_t *l = NULL;
    hrl_ql_t *q = NULL;
    int ok = 0;
    allocated = 0;
    counting = 1;
    switch (which) {
    case 0: ok = (l = hrl_lower_load(f, err, sizeof err)) != NULL; break;
    case 1: ok = (q = hrl_ql_load(f, err, sizeof err)) != NULL; break;
    case 2: ok = hrl_learner_load(&ln, f, err, sizeof err) == 0; break;
    default: ok = hrl_planner_load(&pl, f, err, sizeof err) == 0; break;
    }
    counting = 0;
    if (allocated > 16 * (uint64_t)size + HRL_SER_MAX_STATE) fail("allocated beyond the bound", size);
    long used = ftell(f);
    fclose(f);
    if (!ok && (!err[0] || strchr(err, '\n'))) fail("refused without a one-line reason", size);
    if (ok) {
        /* exactly: the same bytes again (lower and Q(lambda) are one block: what they read) */
        size_t want = which >= 2 ? n : (size_t)used;
        if (which >= 2 && (size_t)used != n) fail("a whole checkpoint loaded short of its end", size);
        char *out = NULL;
        size_t outn = 0;
        FILE *o = open_memstream(&out, &outn);
        if (!o) abort();
        int rc = which == 0   ? hrl_lower_save(l, o)
                 : which == 1 ? hrl_ql_save(q, o)
                 : which == 2 ? hrl_learner_save(&ln, o)
                              : hrl_planner_save(&pl, o);
        fclose(o);
        if (rc != 0) fail("loaded but cannot be saved again", size);
        if (outn != want || memcmp(out, file, want) != 0) fail("loaded but re-saves differently", size);
        free(out);
    }
    if (l) hrl_lower_free(l);
    if (q) hrl_ql_free(q);
    if (which == 2) hrl_learner_free(&ln);
    if (which == 3) hrl_planner_free(&pl);
    hrl_cfg_free(cfg);
    free(file);
    return 0;
}
