/* Checkpoint pairs: rotation on write, the matching pair on resume. */
#include "learn/node/ckpt.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/atomic_file.h"
#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"
#include "learn/serial.h"

int hrl_ckpt_write(const char *dir, const char *name, int (*write)(FILE *f, void *ctx), void *ctx,
                   char *err, size_t errlen)
{
    return hrl_ckpt_write_opt(dir, name, 1, write, ctx, err, errlen);
}

int hrl_ckpt_write_opt(const char *dir, const char *name, int durable,
                       int (*write)(FILE *f, void *ctx), void *ctx, char *err, size_t errlen)
{
    char path[4200], keep[4200];
    snprintf(path, sizeof path, "%s/%s.ckpt", dir, name);
    snprintf(keep, sizeof keep, "%s/%s.prev.ckpt", dir, name);
    hrl_ser_refusal_clear();
    int rc = hrl_atomic_write_opt(path, keep, durable, write, ctx, err, errlen);
    if (rc < 0 && hrl_ser_refusal()[0]) /* the state itself was refused (non-finite): say which */
        snprintf(err, errlen, "%s: %s (the last good checkpoint is kept)", path, hrl_ser_refusal());
    return rc;
}

/* fopen(path, "rb") for a regular file only: a FIFO would block in open() and then never end, a
 * directory or device is no checkpoint. NULL with errno set (EINVAL: not a regular file). */
static FILE *open_regular(const char *path)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) return NULL;
    struct stat sb;
    if (fstat(fd, &sb) < 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        errno = EINVAL;
        return NULL;
    }
    int fl = fcntl(fd, F_GETFL);
    if (fl >= 0) fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    FILE *f = fdopen(fd, "rb");
    if (!f) close(fd);
    return f;
}

int hrl_ckpt_write_bytes(FILE *f, void *ctx)
{
    const hrl_ckpt_bytes_t *b = ctx;
    return b->n && fwrite(b->p, 1, b->n, f) != b->n ? -1 : 0;
}

static int trial_of(const char *path, int planner)
{
    FILE *f = open_regular(path);
    if (!f) return -1;
    int t = planner ? hrl_planner_ckpt_trial(f) : hrl_learner_ckpt_trial(f);
    fclose(f);
    return t;
}

int hrl_ckpt_pick(const char *dir, char *learner, char *planner, size_t n, char *err, size_t errlen)
{
    static const char *const L[2] = {"learner.ckpt", "learner.prev.ckpt"};
    static const char *const P[2] = {"planner.ckpt", "planner.prev.ckpt"};
    char lp[2][4200], pp[2][4200];
    int lt[2], pt[2];
    for (int i = 0; i < 2; i++) {
        snprintf(lp[i], sizeof lp[i], "%s/%s", dir, L[i]);
        snprintf(pp[i], sizeof pp[i], "%s/%s", dir, P[i]);
        lt[i] = trial_of(lp[i], 0);
        pt[i] = trial_of(pp[i], 1);
    }
    int best = -1, bi = 0, bj = 0;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            if (lt[i] >= 0 && lt[i] == pt[j] && lt[i] > best) best = lt[i], bi = i, bj = j;
    if (best < 0) {
        snprintf(err, errlen,
                 "%s: no learner and planner checkpoints of the same trial (learner %d/%d, planner "
                 "%d/%d; -1: missing or unreadable)",
                 dir, lt[0], lt[1], pt[0], pt[1]);
        return -1;
    }
    snprintf(learner, n, "%s", lp[bi]);
    snprintf(planner, n, "%s", pp[bj]);
    return 0;
}

int hrl_ckpt_mkdir(const char *dir, char *ckdir, size_t n, char *err, size_t errlen)
{
    snprintf(ckdir, n, "%s/checkpoints", dir);
    const char *steps[2] = {dir, ckdir};
    for (int i = 0; i < 2; i++)
        if (mkdir(steps[i], 0777) < 0 && errno != EEXIST) {
            snprintf(err, errlen, "%s: cannot create: %s", steps[i], strerror(errno));
            return -1;
        }
    return 0;
}

FILE *hrl_ckpt_open(const char *resume, int planner, char *path, size_t n, char *err, size_t errlen)
{
    struct stat sb;
    if (stat(resume, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        char lp[4200], pp[4200];
        if (hrl_ckpt_pick(resume, lp, pp, sizeof lp, err, errlen) < 0) return NULL;
        snprintf(path, n, "%s", planner ? pp : lp);
    } else {
        snprintf(path, n, "%s", resume);
    }
    FILE *f = open_regular(path);
    if (!f)
        snprintf(err, errlen, "--resume %s: cannot open: %s", path,
                 errno == EINVAL ? "not a regular file" : strerror(errno));
    return f;
}

/* ---- the stack learner's split checkpoint ---------------------------------------------------- */

#define MOD_MAGIC "HRLM"
#define MOD_VERSION 1
#define MOD_NAME_MAX 96

typedef struct {
    int cell;
    uint8_t *bytes; /* the module file's bytes as last written (or loaded) */
    size_t len;
    uint32_t crc;
    char cur[MOD_NAME_MAX];  /* the file the newest learner.ckpt names */
    char prev[MOD_NAME_MAX]; /* the file the learner.ckpt before it named ("" unknown) */
    char next[MOD_NAME_MAX]; /* being written */
} split_mod_t;

struct hrl_ckpt_split {
    split_mod_t *m;
    int n, cap;
    const char *dir;
    int durable, written, trial;
    long saves; /* checkpoints written through this state */
    char *err;
    size_t errlen;
};

hrl_ckpt_split_t *hrl_ckpt_split_new(void) { return calloc(1, sizeof(hrl_ckpt_split_t)); }

void hrl_ckpt_split_free(hrl_ckpt_split_t *s)
{
    if (!s) return;
    for (int i = 0; i < s->n; i++) free(s->m[i].bytes);
    free(s->m);
    free(s);
}

static split_mod_t *mod_of(hrl_ckpt_split_t *s, int cell)
{
    for (int i = 0; i < s->n; i++)
        if (s->m[i].cell == cell) return &s->m[i];
    if (s->n == s->cap) {
        int cap = s->cap ? 2 * s->cap : 16;
        split_mod_t *m = realloc(s->m, sizeof *m * (size_t)cap);
        if (!m) return NULL;
        s->m = m;
        s->cap = cap;
    }
    split_mod_t *m = &s->m[s->n++];
    memset(m, 0, sizeof *m);
    m->cell = cell;
    return m;
}

/* The module's file as bytes: one framed block of its record. */
static int module_bytes(const hrl_ac_t *ac, uint8_t **p, size_t *n)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f) return -1;
    hrl_wbuf_t w;
    hrl_wbuf_init(&w);
    hrl_ac_write(ac, &w);
    int rc = hrl_ser_write_block(f, MOD_MAGIC, MOD_VERSION, &w);
    hrl_wbuf_free(&w);
    if (fclose(f) != 0) rc = -1;
    if (rc < 0) {
        free(buf);
        return -1;
    }
    *p = (uint8_t *)buf;
    *n = len;
    return 0;
}

static void put_ref(hrl_wbuf_t *w, const char *name, size_t len, uint32_t crc)
{
    char fixed[MOD_NAME_MAX];
    memset(fixed, 0, sizeof fixed);
    snprintf(fixed, sizeof fixed, "%s", name);
    w->at.part = "module file";
    hrl_wbuf_bytes(w, fixed, sizeof fixed);
    hrl_wbuf_u64(w, (uint64_t)len);
    hrl_wbuf_u32(w, crc);
    w->at.part = NULL;
}

/* hrl_lower_put_fn: the module's file (written now if its bytes changed), its reference into w */
static int put_module(void *ctx, int i, int cell, const hrl_ac_t *ac, hrl_wbuf_t *w)
{
    (void)i;
    hrl_ckpt_split_t *s = ctx;
    split_mod_t *m = mod_of(s, cell);
    uint8_t *p;
    size_t n;
    if (!m || module_bytes(ac, &p, &n) < 0) {
        snprintf(s->err, s->errlen, "module of cell %d: cannot serialise it%s%s", cell,
                 hrl_ser_refusal()[0] ? ": " : "", hrl_ser_refusal());
        return -1;
    }
    if (m->cur[0] && n == m->len && memcmp(p, m->bytes, n) == 0) { /* unchanged: its file stays */
        free(p);
        snprintf(m->next, sizeof m->next, "%s", m->cur);
        put_ref(w, m->cur, m->len, m->crc);
        return 0;
    }
    /* a new name every time (the save's count in this process too: two checkpoints of one trial
     * never share a name), so no file a checkpoint names is ever overwritten */
    snprintf(m->next, sizeof m->next, "learner-c%d-t%d-p%ld-s%ld.ckpt", cell, s->trial,
             (long)getpid(), s->saves);
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", s->dir, m->next);
    hrl_ckpt_bytes_t b = {p, n};
    if (hrl_atomic_write_opt(path, NULL, s->durable, hrl_ckpt_write_bytes, &b, s->err, s->errlen) <
        0) {
        free(p);
        return -1;
    }
    free(m->bytes);
    m->bytes = p;
    m->len = n;
    m->crc = hrl_crc32(0, p, n);
    s->written++;
    put_ref(w, m->next, m->len, m->crc);
    return 0;
}

typedef struct {
    const hrl_learner_t *ln;
    hrl_ckpt_split_t *s;
} manifest_ctx_t;

static int write_manifest(FILE *f, void *ctx)
{
    manifest_ctx_t *c = ctx;
    return hrl_learner_save_split(c->ln, f, put_module, c->s);
}

static void remove_module(const char *dir, const char *name)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    unlink(path); /* a file already gone is fine */
}

/* After learner.ckpt names `next` of every module (and learner.prev.ckpt their `cur`): the files
 * of `prev` named by neither go. */
static void rotate(hrl_ckpt_split_t *s, const char *dir)
{
    for (int i = 0; i < s->n; i++) {
        split_mod_t *m = &s->m[i];
        if (m->prev[0] && strcmp(m->prev, m->cur) != 0 && strcmp(m->prev, m->next) != 0)
            remove_module(dir, m->prev);
        snprintf(m->prev, sizeof m->prev, "%s", m->cur);
        snprintf(m->cur, sizeof m->cur, "%s", m->next);
    }
}

int hrl_ckpt_learner_split(const char *dir, const hrl_learner_t *ln, hrl_ckpt_split_t *s,
                           int durable, int *written, char *err, size_t errlen)
{
    s->dir = dir;
    s->saves++;
    s->durable = durable;
    s->written = 0;
    s->trial = ln->trial;
    s->err = err;
    s->errlen = errlen;
    err[0] = 0;
    manifest_ctx_t c = {ln, s};
    /* a module's record refused (non-finite) says so through put_module's err */
    int rc = hrl_ckpt_write_opt(dir, "learner", durable, write_manifest, &c, err, errlen);
    if (written) *written = s->written;
    if (rc < 0) { /* learner.ckpt is the old one: the bytes remembered may be newer than the
                   * files it names, so every module is written again next time */
        for (int i = 0; i < s->n; i++) {
            s->m[i].next[0] = 0;
            free(s->m[i].bytes);
            s->m[i].bytes = NULL;
            s->m[i].len = 0;
        }
        return -1;
    }
    rotate(s, dir);
    return 0;
}

static int write_full(FILE *f, void *ctx) { return hrl_learner_save(ctx, f); }

int hrl_ckpt_learner_full(const char *dir, const hrl_learner_t *ln, hrl_ckpt_split_t *s,
                          int durable, char *err, size_t errlen)
{
    /* in place of learner.ckpt, not rotated: the same state at the same trial, and
     * learner.prev.ckpt stays the other half of an older pair */
    char path[4200];
    snprintf(path, sizeof path, "%s/learner.ckpt", dir);
    hrl_ser_refusal_clear();
    if (hrl_atomic_write_opt(path, NULL, durable, write_full, (void *)ln, err, errlen) < 0)
        return -1;
    if (s)
        for (int i = 0; i < s->n; i++) { /* learner.ckpt names no module file now */
            split_mod_t *m = &s->m[i];
            if (m->cur[0] && strcmp(m->cur, m->prev) != 0) remove_module(dir, m->cur);
            m->cur[0] = 0;
        }
    return 0;
}

typedef struct {
    char dir[4200];
    hrl_ckpt_split_t *s;
} load_ctx_t;

/* hrl_lower_get_fn: the reference, then the module's file, checked against it */
static hrl_ac_t *get_module(void *ctx, int i, int cell, hrl_rbuf_t *r, char *err, size_t errlen)
{
    load_ctx_t *c = ctx;
    char name[MOD_NAME_MAX];
    hrl_rbuf_bytes(r, name, sizeof name);
    uint64_t len = hrl_rbuf_u64(r);
    uint32_t crc = hrl_rbuf_u32(r);
    if (r->err || name[sizeof name - 1] || !name[0] || strchr(name, '/') || len > HRL_SER_MAX_STATE) {
        snprintf(err, errlen, "module %d: damaged reference to its file", i);
        return NULL;
    }
    char path[4400];
    snprintf(path, sizeof path, "%s/%s", c->dir, name);
    FILE *f = open_regular(path);
    if (!f) {
        snprintf(err, errlen, "module %d (cell %d): %s: %s", i, cell, path, strerror(errno));
        return NULL;
    }
    uint8_t *p = malloc(len ? (size_t)len : 1);
    size_t got = p ? fread(p, 1, (size_t)len, f) : 0;
    int extra = fgetc(f) != EOF;
    fclose(f);
    if (!p || got != len || extra || hrl_crc32(0, p, (size_t)len) != crc) {
        free(p);
        snprintf(err, errlen, "module %d (cell %d): %s is not the file its checkpoint names "
                              "(length or CRC)", i, cell, path);
        return NULL;
    }
    FILE *m = fmemopen(p, (size_t)len, "rb");
    uint8_t *buf = NULL;
    size_t blen = 0;
    hrl_ac_t *ac = NULL;
    if (m && hrl_ser_read_block(m, MOD_MAGIC, MOD_VERSION, &buf, &blen, err, errlen) == 0) {
        hrl_rbuf_t rb;
        hrl_rbuf_init(&rb, buf, blen);
        ac = hrl_ac_read(&rb, err, errlen);
        if (ac && rb.pos != blen) {
            hrl_ac_free(ac);
            ac = NULL;
            snprintf(err, errlen, "module %d: %s has trailing bytes", i, path);
        }
        free(buf);
    }
    if (m) fclose(m);
    split_mod_t *sm = ac && c->s ? mod_of(c->s, cell) : NULL;
    if (sm) {
        free(sm->bytes);
        sm->bytes = p;
        sm->len = (size_t)len;
        sm->crc = crc;
        snprintf(sm->cur, sizeof sm->cur, "%s", name);
        sm->prev[0] = 0;
    } else {
        free(p);
    }
    return ac;
}

int hrl_ckpt_learner_load(hrl_learner_t *ln, FILE *f, const char *path, int transfer,
                          hrl_ckpt_split_t *s, char *err, size_t errlen)
{
    load_ctx_t c;
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s", path);
    snprintf(c.dir, sizeof c.dir, "%s", dirname(tmp));
    c.s = s;
    return hrl_learner_load_with(ln, f, transfer, get_module, &c, err, errlen);
}
