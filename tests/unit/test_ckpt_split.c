/* The stack learner's split checkpoint (learn/node/ckpt.h): a checkpoint rewrites only the module
 * files whose module changed (the others keep inode, mtime and bytes), learner.ckpt and
 * learner.prev.ckpt each load back to the exact state they were written from (compared as the
 * whole-state form hrl-train writes), a module file no longer named by either is removed, and a
 * damaged module file is refused, not loaded. */
#include <check.h>
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/config.h"
#include "learn/node/ckpt.h"
#include "learn/node/learner_node.h"

static const int cells[3] = {3, 7, 11};

/* The whole state as bytes (hrl_learner_save: the form hrl-train writes). */
static char *full_bytes(const hrl_learner_t *ln, size_t *n)
{
    char *p = NULL;
    FILE *f = open_memstream(&p, n);
    ck_assert_ptr_nonnull(f);
    ck_assert_int_eq(hrl_learner_save(ln, f), 0);
    fclose(f);
    return p;
}

/* A few steps of the module of `cell`: it takes control, moves, allocates units. */
static void use_module(hrl_learner_t *ln, int cell, double shift)
{
    hrl_ac_t *ac = hrl_lower_module(ln->lower, cell);
    ck_assert_ptr_nonnull(ac);
    hrl_rng_t *rng = hrl_lower_rng(ln->lower);
    hrl_ac_begin(ac, rng);
    hrl_lower_begin(ln->lower, cell);
    for (int k = 0; k < 30; k++) {
        double x[6] = {0.1 * k + shift, -0.05 * k, 0.3 + shift, 1.0, -2.0 + 0.1 * k, 0.5};
        hrl_ac_out_t o;
        hrl_ac_step(ac, x, -0.1, 0.5, rng, &o);
    }
    hrl_ac_end(ac, -0.1, 0.2, 1);
}

typedef struct {
    char name[128];
    ino_t ino;
    struct timespec mtime;
    char *bytes;
    size_t len;
} seen_t;

static int module_files(const char *dir, seen_t *s, int max)
{
    DIR *d = opendir(dir);
    ck_assert_ptr_nonnull(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (!strncmp(e->d_name, "learner-c", 9) && n < max) {
            seen_t *x = &s[n++];
            snprintf(x->name, sizeof x->name, "%s", e->d_name);
            char path[4400];
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            struct stat sb;
            ck_assert_int_eq(stat(path, &sb), 0);
            x->ino = sb.st_ino;
            x->mtime = sb.st_mtim;
            FILE *f = fopen(path, "rb");
            x->len = (size_t)sb.st_size;
            x->bytes = malloc(x->len + 1);
            ck_assert_uint_eq(fread(x->bytes, 1, x->len, f), x->len);
            fclose(f);
        }
    closedir(d);
    return n;
}

static const seen_t *find_cell(const seen_t *s, int n, int cell, int trial)
{
    char pre[64];
    snprintf(pre, sizeof pre, "learner-c%d-t%d-", cell, trial);
    for (int i = 0; i < n; i++)
        if (!strncmp(s[i].name, pre, strlen(pre))) return &s[i];
    return NULL;
}

static void free_seen(seen_t *s, int n)
{
    for (int i = 0; i < n; i++) free(s[i].bytes);
}

static void load_equals(hrl_cfg_t *cfg, const char *path, const char *want, size_t wn)
{
    hrl_learner_t ln2;
    char err[512];
    ck_assert_int_eq(hrl_learner_init(&ln2, cfg, 99), 0);
    FILE *f = fopen(path, "rb");
    ck_assert_ptr_nonnull(f);
    int rc = hrl_ckpt_learner_load(&ln2, f, path, 0, NULL, err, sizeof err);
    fclose(f);
    ck_assert_msg(rc == 0, "%s: %s", path, err);
    size_t n;
    char *got = full_bytes(&ln2, &n);
    ck_assert_uint_eq(n, wn);
    ck_assert_msg(memcmp(got, want, n) == 0, "%s does not load back to the state saved", path);
    free(got);
    hrl_learner_free(&ln2);
}

START_TEST(only_changed_modules_rewritten)
{
    char dir[] = "/tmp/test_ckpt_split.XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    hrl_cfg_t *cfg = hrl_cfg_new();
    hrl_learner_t ln;
    ck_assert_int_eq(hrl_learner_init(&ln, cfg, 5), 0);
    hrl_ckpt_split_t *sp = hrl_ckpt_split_new();
    char err[512], lpath[4200], ppath[4200];
    snprintf(lpath, sizeof lpath, "%s/learner.ckpt", dir);
    snprintf(ppath, sizeof ppath, "%s/learner.prev.ckpt", dir);
    int written = -1;

    for (int i = 0; i < 3; i++) use_module(&ln, cells[i], 0.1 * i);
    ln.trial = 1;
    ck_assert_int_eq(hrl_ckpt_learner_split(dir, &ln, sp, 0, &written, err, sizeof err), 0);
    ck_assert_int_eq(written, 3);
    seen_t s1[16], s2[16], s3[16];
    int n1 = module_files(dir, s1, 16);
    ck_assert_int_eq(n1, 3);
    size_t w1n;
    char *w1 = full_bytes(&ln, &w1n);
    load_equals(cfg, lpath, w1, w1n);
    sleep(1); /* so that a rewrite would show in the mtime even on a coarse clock */

    use_module(&ln, 7, 0.5); /* trial 2 used only the module of cell 7 */
    ln.trial = 2;
    ck_assert_int_eq(hrl_ckpt_learner_split(dir, &ln, sp, 0, &written, err, sizeof err), 0);
    ck_assert_int_eq(written, 1);
    int n2 = module_files(dir, s2, 16);
    ck_assert_int_eq(n2, 4); /* cell 7's file of trial 1 is still named by learner.prev.ckpt */
    for (int i = 0; i < 3; i += 2) { /* cells 3 and 11: untouched */
        const seen_t *a = find_cell(s1, n1, cells[i], 1), *b = find_cell(s2, n2, cells[i], 1);
        ck_assert_ptr_nonnull(a);
        ck_assert_ptr_nonnull(b);
        ck_assert(a->ino == b->ino);
        ck_assert(a->mtime.tv_sec == b->mtime.tv_sec && a->mtime.tv_nsec == b->mtime.tv_nsec);
        ck_assert(a->len == b->len && memcmp(a->bytes, b->bytes, a->len) == 0);
    }
    ck_assert_ptr_nonnull(find_cell(s2, n2, 7, 2));
    size_t w2n;
    char *w2 = full_bytes(&ln, &w2n);
    load_equals(cfg, lpath, w2, w2n);
    load_equals(cfg, ppath, w1, w1n); /* a kill now: the pair before is whole too */

    use_module(&ln, 3, 0.7); /* trial 3: cell 3 only */
    ln.trial = 3;
    ck_assert_int_eq(hrl_ckpt_learner_split(dir, &ln, sp, 0, &written, err, sizeof err), 0);
    ck_assert_int_eq(written, 1);
    int n3 = module_files(dir, s3, 16);
    ck_assert_ptr_null(find_cell(s3, n3, 7, 1)); /* named by neither file now: removed */
    ck_assert_ptr_nonnull(find_cell(s3, n3, 3, 1)); /* learner.prev.ckpt names it */
    ck_assert_int_eq(n3, 4);
    size_t w3n;
    char *w3 = full_bytes(&ln, &w3n);
    load_equals(cfg, lpath, w3, w3n);
    load_equals(cfg, ppath, w2, w2n);

    /* a checkpoint with nothing changed writes no module file */
    ck_assert_int_eq(hrl_ckpt_learner_split(dir, &ln, sp, 0, &written, err, sizeof err), 0);
    ck_assert_int_eq(written, 0);

    /* the whole state at a clean exit: learner.ckpt as hrl-train's, in its place */
    ck_assert_int_eq(hrl_ckpt_learner_full(dir, &ln, sp, 0, err, sizeof err), 0);
    FILE *f = fopen(lpath, "rb");
    fseek(f, 0, SEEK_END);
    ck_assert_uint_eq((size_t)ftell(f), w3n);
    fclose(f);
    load_equals(cfg, lpath, w3, w3n);
    load_equals(cfg, ppath, w3, w3n); /* kept, with the module files it names */

    /* a damaged module file (one learner.prev.ckpt names): refused with the reason, never loaded */
    const seen_t *c11 = find_cell(s3, n3, 11, 1);
    ck_assert_ptr_nonnull(c11);
    char path[4400];
    snprintf(path, sizeof path, "%s/%s", dir, c11->name);
    f = fopen(path, "r+b");
    fseek(f, 40, SEEK_SET);
    fputc(c11->bytes[40] ^ 1, f);
    fclose(f);
    hrl_learner_t ln3;
    ck_assert_int_eq(hrl_learner_init(&ln3, cfg, 1), 0);
    f = fopen(ppath, "rb");
    ck_assert_int_eq(hrl_ckpt_learner_load(&ln3, f, ppath, 0, NULL, err, sizeof err), -1);
    fclose(f);
    ck_assert_msg(strstr(err, "CRC") != NULL, "%s", err);
    /* ... and hrl_learner_load (no folder) refuses the split form with a clear line */
    f = fopen(ppath, "rb");
    ck_assert_int_eq(hrl_learner_load(&ln3, f, err, sizeof err), -1);
    fclose(f);
    ck_assert_msg(strstr(err, "files of their own") != NULL, "%s", err);
    hrl_learner_free(&ln3);

    free_seen(s1, n1);
    free_seen(s2, n2);
    free_seen(s3, n3);
    free(w1);
    free(w2);
    free(w3);
    hrl_ckpt_split_free(sp);
    hrl_learner_free(&ln);
    hrl_cfg_free(cfg);
    char cmd[4300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    ck_assert_int_eq(system(cmd), 0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("ckpt_split");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, only_changed_modules_rewritten);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
